"""Skeletons, motions, forward kinematics and Furitsuke's canonical humanoid.

Shapes and units, fixed for the whole engine:

- ``Skeleton.offsets (J, 3)``: each joint's rest offset from its parent, in the
  skeleton's own units (metres for the canonical humanoid).
- ``Motion.root_pos (F, 3)``: the root joint's position per frame, same units.
- ``Motion.local_rot (F, J, 4)``: each joint's rotation relative to its
  parent, unit quaternions in **xyzw** order (see :mod:`engine.motion.quat`).
- ``Motion.fps``: frames per second.

The canonical humanoid (``CANONICAL``) is Y-up, metres, facing +Z in its
rest pose, which is a T-pose; the character's left is +X. Every imported
take is retargeted onto it (``engine.motion.retarget``), so features, previews,
joins and export all work on one skeleton.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from engine.motion import quat


@dataclass(frozen=True)
class Skeleton:
    """Joint hierarchy. ``parents[j] < j`` for every non-root joint; root is -1."""

    names: tuple[str, ...]
    parents: np.ndarray  # (J,) int
    offsets: np.ndarray  # (J, 3)
    # End Site offsets per joint that has one (joint index -> (3,)); kept for export.
    end_sites: dict[int, np.ndarray] = field(default_factory=dict)

    def __post_init__(self):
        parents = np.asarray(self.parents, dtype=np.int64)
        if parents.ndim != 1 or len(parents) != len(self.names):
            raise ValueError("parents must be (J,) and match names")
        for j, p in enumerate(parents):
            if j == 0 and p != -1:
                raise ValueError("joint 0 must be the root")
            if j > 0 and not (0 <= p < j):
                raise ValueError(f"joint {self.names[j]!r}: parent must come before it")
        object.__setattr__(self, "parents", parents)
        object.__setattr__(self, "offsets", np.asarray(self.offsets, dtype=np.float64).reshape(-1, 3))

    @property
    def n_joints(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        return self.names.index(name)

    def children(self, j: int) -> list[int]:
        return [int(c) for c in np.nonzero(self.parents == j)[0]]

    def rest_positions(self) -> np.ndarray:
        """World positions ``(J, 3)`` of the rest pose with the root at the origin."""
        pos = np.zeros((self.n_joints, 3))
        for j in range(1, self.n_joints):
            pos[j] = pos[self.parents[j]] + self.offsets[j]
        return pos


@dataclass
class Motion:
    """A take: skeleton plus per-frame root position and local rotations."""

    skeleton: Skeleton
    root_pos: np.ndarray  # (F, 3)
    local_rot: np.ndarray  # (F, J, 4) xyzw
    fps: float

    def __post_init__(self):
        self.root_pos = np.asarray(self.root_pos, dtype=np.float64)
        self.local_rot = np.asarray(self.local_rot, dtype=np.float64)
        F = self.root_pos.shape[0]
        if self.root_pos.shape != (F, 3):
            raise ValueError(f"root_pos must be (F, 3), got {self.root_pos.shape}")
        if self.local_rot.shape != (F, self.skeleton.n_joints, 4):
            raise ValueError(
                f"local_rot must be (F, J, 4) = ({F}, {self.skeleton.n_joints}, 4), got {self.local_rot.shape}"
            )

    @property
    def n_frames(self) -> int:
        return self.root_pos.shape[0]

    @property
    def duration(self) -> float:
        """Seconds, counting each frame as lasting 1/fps."""
        return self.n_frames / self.fps

    def slice(self, start: int, stop: int) -> "Motion":
        return replace(self, root_pos=self.root_pos[start:stop].copy(), local_rot=self.local_rot[start:stop].copy())

    def world_positions(self) -> np.ndarray:
        return forward_kinematics(self.skeleton, self.root_pos, self.local_rot)[0]


def forward_kinematics(skeleton: Skeleton, root_pos, local_rot, local_pos=None, joints=None):
    """World positions ``(F, J, 3)`` and world rotations ``(F, J, 4)``, vectorised over frames.

    ``local_pos (F, J, 3)``: per-joint translations replacing the rest offsets
    (BVH joints with position channels), or None to use ``skeleton.offsets``.
    ``joints``: only these and their ancestors are computed; the rest is NaN.
    """
    F, J = local_rot.shape[:2]
    parents = skeleton.parents
    if joints is None:
        todo = range(J)
    else:
        need = set()
        for j in joints:
            while j >= 0 and j not in need:
                need.add(j)
                j = int(parents[j])
        todo = sorted(need)
    # Joint- and component-major inside (J, 4, F): every product runs over contiguous rows.
    lr = np.ascontiguousarray(np.asarray(local_rot, dtype=np.float64).transpose(1, 2, 0))
    lp = None if local_pos is None else np.ascontiguousarray(np.asarray(local_pos, dtype=np.float64).transpose(1, 2, 0))
    rot = np.full((J, 4, F), np.nan)
    pos = np.full((J, 3, F), np.nan)
    for j in todo:
        p = parents[j]
        if p < 0:
            pos[j] = np.asarray(root_pos, dtype=np.float64).T
            rot[j] = lr[j]
            continue
        x, y, z, w = rot[p]
        bx, by, bz, bw = lr[j]
        rot[j, 0] = w * bx + x * bw + y * bz - z * by
        rot[j, 1] = w * by - x * bz + y * bw + z * bx
        rot[j, 2] = w * bz + x * by - y * bx + z * bw
        rot[j, 3] = w * bw - x * bx - y * by - z * bz
        t = lp[j] if lp is not None else skeleton.offsets[j][:, None]
        tx = 2.0 * (y * t[2] - z * t[1])
        ty = 2.0 * (z * t[0] - x * t[2])
        tz = 2.0 * (x * t[1] - y * t[0])
        pos[j, 0] = pos[p, 0] + t[0] + w * tx + (y * tz - z * ty)
        pos[j, 1] = pos[p, 1] + t[1] + w * ty + (z * tx - x * tz)
        pos[j, 2] = pos[p, 2] + t[2] + w * tz + (x * ty - y * tx)
    return pos.transpose(2, 0, 1), rot.transpose(2, 0, 1)


# ---------------------------------------------------------------------------
# The canonical humanoid
# ---------------------------------------------------------------------------
# (name, parent name, offset in metres). Names follow the CMU/Mixamo style
# that Blender, MotionBuilder and MMD converters all recognise.
_CANONICAL_DEF = [
    ("Hips", None, (0.0, 0.0, 0.0)),
    ("Spine", "Hips", (0.0, 0.10, 0.0)),
    ("Chest", "Spine", (0.0, 0.15, 0.0)),
    ("Neck", "Chest", (0.0, 0.22, 0.0)),
    ("Head", "Neck", (0.0, 0.10, 0.0)),
    ("LeftShoulder", "Chest", (0.03, 0.17, 0.0)),
    ("LeftArm", "LeftShoulder", (0.15, 0.0, 0.0)),
    ("LeftForeArm", "LeftArm", (0.28, 0.0, 0.0)),
    ("LeftHand", "LeftForeArm", (0.25, 0.0, 0.0)),
    ("RightShoulder", "Chest", (-0.03, 0.17, 0.0)),
    ("RightArm", "RightShoulder", (-0.15, 0.0, 0.0)),
    ("RightForeArm", "RightArm", (-0.28, 0.0, 0.0)),
    ("RightHand", "RightForeArm", (-0.25, 0.0, 0.0)),
    ("LeftUpLeg", "Hips", (0.09, -0.05, 0.0)),
    ("LeftLeg", "LeftUpLeg", (0.0, -0.42, 0.0)),
    ("LeftFoot", "LeftLeg", (0.0, -0.41, 0.0)),
    ("LeftToeBase", "LeftFoot", (0.0, -0.05, 0.13)),
    ("RightUpLeg", "Hips", (-0.09, -0.05, 0.0)),
    ("RightLeg", "RightUpLeg", (0.0, -0.42, 0.0)),
    ("RightFoot", "RightLeg", (0.0, -0.41, 0.0)),
    ("RightToeBase", "RightFoot", (0.0, -0.05, 0.13)),
]
_CANONICAL_END_SITES = {
    "Head": (0.0, 0.18, 0.0),
    "LeftHand": (0.18, 0.0, 0.0),
    "RightHand": (-0.18, 0.0, 0.0),
    "LeftToeBase": (0.0, 0.0, 0.06),
    "RightToeBase": (0.0, 0.0, 0.06),
}


def _build_canonical() -> Skeleton:
    names = tuple(n for n, _, _ in _CANONICAL_DEF)
    parents = np.array([-1 if p is None else names.index(p) for _, p, _ in _CANONICAL_DEF])
    offsets = np.array([o for _, _, o in _CANONICAL_DEF], dtype=np.float64)
    ends = {names.index(n): np.array(o) for n, o in _CANONICAL_END_SITES.items()}
    return Skeleton(names=names, parents=parents, offsets=offsets, end_sites=ends)


CANONICAL = _build_canonical()
# Height of the canonical root (hips) above the floor when standing in rest pose, metres.
CANONICAL_HIP_HEIGHT = 0.95
# Canonical standing height (floor to head top), metres.
CANONICAL_HEIGHT = 1.70

J = {name: i for i, name in enumerate(CANONICAL.names)}
"""Canonical joint index by name, e.g. ``J["LeftHand"]``."""

# The key joints of SPEC §2, by role, as canonical joint names.
KEY_JOINTS = {
    "hips": "Hips",
    "spine": "Spine",
    "chest": "Chest",
    "neck": "Neck",
    "head": "Head",
    "left_shoulder": "LeftArm",
    "left_elbow": "LeftForeArm",
    "left_wrist": "LeftHand",
    "right_shoulder": "RightArm",
    "right_elbow": "RightForeArm",
    "right_wrist": "RightHand",
    "left_hip": "LeftUpLeg",
    "left_knee": "LeftLeg",
    "left_ankle": "LeftFoot",
    "right_hip": "RightUpLeg",
    "right_knee": "RightLeg",
    "right_ankle": "RightFoot",
}

# Index of each canonical joint's left/right counterpart (itself on the midline).
MIRROR_INDEX = np.array(
    [
        J[n.replace("Left", "\0").replace("Right", "Left").replace("\0", "Right")]
        for n in CANONICAL.names
    ]
)


def mirror(motion: Motion) -> Motion:
    """Left-right mirror of a canonical motion (reflection through the YZ plane).

    Reflecting x -> -x maps a rotation quaternion (x, y, z, w) to (x, -y, -z, w);
    joints swap with their counterparts. Valid because the canonical rest pose
    is itself symmetric.
    """
    if motion.skeleton is not CANONICAL and motion.skeleton.names != CANONICAL.names:
        raise ValueError("mirror() works on the canonical skeleton only")
    rot = motion.local_rot[:, MIRROR_INDEX] * np.array([1.0, -1.0, -1.0, 1.0])
    root = motion.root_pos * np.array([-1.0, 1.0, 1.0])
    return Motion(skeleton=motion.skeleton, root_pos=root, local_rot=rot, fps=motion.fps)


def rest_motion(n_frames: int = 1, fps: float = 30.0) -> Motion:
    """The canonical humanoid standing in its T-pose at the origin."""
    root = np.tile([0.0, CANONICAL_HIP_HEIGHT, 0.0], (n_frames, 1))
    rot = np.tile(quat.IDENTITY, (n_frames, CANONICAL.n_joints, 1))
    return Motion(skeleton=CANONICAL, root_pos=root, local_rot=rot, fps=fps)
