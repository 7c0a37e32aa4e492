"""A source take as retargeting reads it: its rig, its world positions, its up axis and its units.

Step 2 and 3 of :mod:`engine.motion.retarget`: forward kinematics of the joints the
bone frames need (:mod:`engine.motion.bone_frames`), the up axis (along which the head
sits above the ankles in the median frame) and the scale that gives the source the
canonical leg length.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.errors import InputError
from engine.messages import msg
from engine.motion import quat
from engine.motion.skeleton import CANONICAL, J, Motion, Skeleton, forward_kinematics

CANONICAL_LEG = float(
    np.linalg.norm(CANONICAL.offsets[J["LeftLeg"]]) + np.linalg.norm(CANONICAL.offsets[J["LeftFoot"]])
)


# Z-up and other conventions to Y-up: proper rotations, so handedness is kept.
_UP_TO_Y = {
    "+Y": np.eye(3),
    "-Y": np.diag([1.0, -1.0, -1.0]),
    "+Z": np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]]),
    "-Z": np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]),
    "+X": np.array([[0, -1.0, 0], [1, 0, 0], [0, 0, 1]]),
    "-X": np.array([[0, 1.0, 0], [-1, 0, 0], [0, 0, 1]]),
}


@dataclass
class SourceRig:
    """A source take as the steps below read it: its key joints (``keys``,
    role -> joint), hips->neck ``chain``, what else its rig has (``extra``:
    knuckles, clavicles, toe points), and the world positions ``pos`` /
    rotations ``rot`` of the joints they need, with the change to the
    canonical frame (``A`` rotation to Y-up, ``scale`` metres per source unit)."""

    skeleton: Skeleton
    keys: dict
    chain: list
    extra: dict
    pos: np.ndarray  # (F, J, 3) source units, source axes
    rot: np.ndarray  # (F, J, 4)
    up_axis: str
    A: np.ndarray  # (3, 3)
    qA: np.ndarray  # (4,)
    source_leg: float
    scale: float
    fps: float

    @property
    def n_frames(self) -> int:
        return len(self.pos)

    def P(self, j):
        """Canonical-frame world position of a source joint, metres (F, 3)."""
        return (self.pos[:, j] @ self.A.T) * self.scale

    def Pt(self, ref):
        """Canonical-frame world position of a rig point (see ``_rig_extras``), metres (F, 3)."""
        kind, j = ref
        if kind == "joint":
            p = self.pos[:, j]
        elif kind == "joints":
            p = self.pos[:, list(j)].mean(axis=1)
        else:
            p = self.pos[:, j] + quat.apply(self.rot[:, j], self.skeleton.end_sites[j])
        return (p @ self.A.T) * self.scale

    def R(self, j):
        """Canonical-frame world rotation of a source joint (F, 4)."""
        return quat.mul(self.qA, self.rot[:, j])

    def key(self, role):
        return self.P(self.keys[role])


def _knuckles(sk: Skeleton, kids, rest_pos, tol, j):
    """Points past the wrist along the hand: the first joints with length off the
    wrist, thumb excluded (the knuckles: one for CMU, four for Daz/Mixamo), averaged;
    else the wrist's End Site."""
    found = []
    todo = list(reversed(kids[j]))
    while todo:  # depth first, file order, without recursion (chains may be 100,000 deep)
        c = todo.pop()
        low = sk.names[c].lower()
        if "thumb" in low or "eye" in low:
            continue
        if np.linalg.norm(rest_pos[c] - rest_pos[j]) > tol:
            found.append(c)
        else:
            todo.extend(reversed(kids[c]))
    if found:
        return ("joints", tuple(found))
    if j in sk.end_sites and np.linalg.norm(sk.end_sites[j]) > 1e-9:
        return ("end", j)
    return None


def _rig_extras(sk: Skeleton, keys, chain) -> dict:
    """Per side: the hand's end (``_knuckles``), the clavicle (the shoulder's parent
    when it is not on the torso chain), the toe point (a toe joint, else the
    ankle's End Site) and the toe's End Site, each None when the rig lacks it."""
    rest_pos = sk.rest_positions()
    tol = 1e-6 * max(float(np.ptp(rest_pos, axis=0).max()), 1e-9)
    kids: list[list[int]] = [[] for _ in range(sk.n_joints)]
    for c in range(1, sk.n_joints):
        kids[sk.parents[c]].append(c)

    def clavicle(upper):
        p = int(sk.parents[upper])
        return None if p in chain else p

    extra = {}
    for side in ("left", "right"):
        extra[f"{side}_hand_end"] = _knuckles(sk, kids, rest_pos, tol, keys[f"{side}_wrist"])
        extra[f"{side}_clav"] = clavicle(keys[f"{side}_shoulder"])
        ank = keys[f"{side}_ankle"]
        toe = keys.get(f"{side}_toe")
        if toe is None and ank in sk.end_sites and np.linalg.norm(sk.end_sites[ank]) > 1e-9:
            extra[f"{side}_toe_pt"] = ("end", ank)
        elif toe is not None:
            extra[f"{side}_toe_pt"] = ("joint", toe)
        else:
            extra[f"{side}_toe_pt"] = None
        extra[f"{side}_toe_end"] = (("end", toe) if toe is not None and toe in sk.end_sites
                                    and np.linalg.norm(sk.end_sites[toe]) > 1e-9 else None)
    return extra


def source_rig(motion: Motion, local_pos, path, keys, chain) -> SourceRig:
    """Forward kinematics of the joints the steps need, the up axis and the units."""
    sk = motion.skeleton
    extra = _rig_extras(sk, keys, chain)
    need = set(keys.values()) | set(chain)
    for v in extra.values():
        if isinstance(v, tuple):
            need.update(v[1] if v[0] == "joints" else [v[1]])
        elif isinstance(v, (int, np.integer)):
            need.add(int(v))
    pos, rot = forward_kinematics(sk, motion.root_pos, motion.local_rot, local_pos, joints=need)

    ank_mid = 0.5 * (pos[:, keys["left_ankle"]] + pos[:, keys["right_ankle"]])
    up_vec = np.median(pos[:, keys["head"]] - ank_mid, axis=0)
    ax = int(np.argmax(np.abs(up_vec)))
    up_axis = ("+" if up_vec[ax] > 0 else "-") + "XYZ"[ax]
    A = _UP_TO_Y[up_axis]
    legs = []
    for side in ("left", "right"):
        h, k, a = (pos[:, keys[f"{side}_{r}"]] for r in ("hip", "knee", "ankle"))
        legs.append(np.median(np.linalg.norm(k - h, axis=-1) + np.linalg.norm(a - k, axis=-1)))
    source_leg = float(np.mean(legs))
    if not source_leg > 0:
        raise InputError(path, msg("retarget.zero_legs", "the legs have zero length (hip, knee and ankle "
                                   "coincide)"))
    return SourceRig(sk, keys, chain, extra, pos, rot, up_axis, A, quat.from_matrix(A), source_leg,
                      CANONICAL_LEG / source_leg, motion.fps)
