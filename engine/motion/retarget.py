"""Any source humanoid -> Furitsuke's canonical humanoid (SPEC §2).

How (all vectorised over frames):

1. Key joints by name through :mod:`engine.motion.joint_names`, checked against the
   hierarchy (elbow below shoulder, wrist below elbow, ...).
2. Source world positions and rotations by forward kinematics (honouring
   per-joint position channels, :class:`engine.formats.bvh.BvhData`).
3. Up axis: the axis along which the head sits above the ankles in the median
   frame (so a T-pose calibration frame or a bow does not decide it). Units:
   the source is scaled so that its *leg length* (hip-knee-ankle, measured on
   world positions, so pose independent) matches the canonical 0.83 m. Leg
   length rather than standing height because the root travel is copied from
   the source: with matching legs the canonical feet land where the source
   feet did, so the canonical character does not skate or float, whatever the
   source's torso/head proportions.
4. Every canonical joint gets a world rotation from a *primary* direction (its
   bone: where the corresponding source bone points, from world positions of
   key joints) and a *secondary* direction that fixes the twist. Secondary
   directions that cannot be read off positions reliably (a straight elbow or
   knee has no bend plane; a head has no second key joint) are taken from the
   source joint's world rotation applied to a local axis *calibrated on the
   take itself* (:func:`_calibrated`), e.g. the elbow's bend direction
   averaged over the frames where the elbow is bent. Nothing is read from the
   source rest pose, so T-pose, A-pose or Bandai Namco's bones-along-X rest
   all give the same result.
   Two repairs on top: a twist faster than 1500°/s about a bone is a glitch of
   the export and is held (:func:`_hold_twist_jumps`); and each foot is pitched
   by one constant angle so it is flat where the source foot is flat (ankle
   joints sit at different heights above the sole in different skeletons).
   Glitches in the source *positions* (CMU 05_20's left foot at frames
   676-679, 94_01's left hand folding back at 2581-3035) are kept: the
   canonical bones point where the source bones point.
5. Local rotations from world ones; the root follows the source's hip joints;
   a constant vertical offset puts the lowest foot point of the take at the
   canonical rest height of that point (feet on the floor, y = 0).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from engine.motion import quat
from engine.errors import InputError
from engine.motion.joint_names import aliases, normalize
from engine.motion.skeleton import (
    CANONICAL,
    CANONICAL_HIP_HEIGHT,
    KEY_JOINTS,
    J,
    Motion,
    Skeleton,
    forward_kinematics,
)
from engine.messages import msg

# Roles every file must have; spine/chest are found along the hips->neck chain
# when not named, toes are optional.
REQUIRED = [
    "hips", "neck", "head",
    "left_shoulder", "left_elbow", "left_wrist", "right_shoulder", "right_elbow", "right_wrist",
    "left_hip", "left_knee", "left_ankle", "right_hip", "right_knee", "right_ankle",
]
_ROLE_ORDER = list(KEY_JOINTS) + ["left_toe", "right_toe"]

_REST = CANONICAL.rest_positions()
CANONICAL_LEG = float(
    np.linalg.norm(CANONICAL.offsets[J["LeftLeg"]]) + np.linalg.norm(CANONICAL.offsets[J["LeftFoot"]])
)
# Fractions of the hips->neck arc at which the canonical Spine and Chest joints sit.
_TORSO_LEN = _REST[J["Neck"]][1] - _REST[J["Hips"]][1]
_T_SPINE = (_REST[J["Spine"]][1] - _REST[J["Hips"]][1]) / _TORSO_LEN
_T_CHEST = (_REST[J["Chest"]][1] - _REST[J["Hips"]][1]) / _TORSO_LEN


def _descendants(skeleton: Skeleton, j: int) -> set[int]:
    out = set()
    for k in range(j + 1, skeleton.n_joints):
        if skeleton.parents[k] in out or skeleton.parents[k] == j:
            out.add(k)
    return out


def _ancestors(skeleton: Skeleton, j: int) -> list[int]:
    """``j``'s ancestors, nearest first."""
    out = []
    p = int(skeleton.parents[j])
    while p >= 0:
        out.append(p)
        p = int(skeleton.parents[p])
    return out


def clip_name(name: str, n: int = 40) -> str:
    """``name`` fit for a one-line message: control characters escaped, at most ``n`` characters."""
    name = name if len(name) <= n else name[: n - 1] + "…"
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in name)


def find_key_joints(skeleton: Skeleton, path=None) -> dict[str, int]:
    """Source joint index for each role of ``KEY_JOINTS`` (plus ``left_toe``/``right_toe`` if present).

    Raises :class:`InputError` naming ``path`` and every missing joint.
    """
    norm = [normalize(n) for n in skeleton.names]
    by_name: dict[str, list[int]] = {}
    for i, n in enumerate(norm):
        by_name.setdefault(n, []).append(i)

    def candidates(role):
        out = []
        for a in aliases(role):
            for i in by_name.get(normalize(a), []):
                if i not in out:
                    out.append(i)
        return out

    found: dict[str, int] = {}
    missing: list[str] = []
    for side in ("left", "right"):
        # Limbs outward from the middle joint, so the hierarchy can settle name clashes.
        for upper, mid, lower, end in (("shoulder", "elbow", "wrist", None), ("hip", "knee", "ankle", "toe")):
            mids = candidates(f"{side}_{mid}")
            chosen = None
            for m in mids:
                anc = set(_ancestors(skeleton, m))
                ups = [u for u in candidates(f"{side}_{upper}") if u in anc]
                if ups:
                    chosen = (ups[0], m)
                    break
            if chosen is None:
                if not mids:
                    missing.append(f"{side} {mid}")
                if not candidates(f"{side}_{upper}") or mids:
                    missing.append(f"{side} {'upper arm' if upper == 'shoulder' else 'thigh'}")
                continue
            found[f"{side}_{upper}"], found[f"{side}_{mid}"] = chosen
            desc = _descendants(skeleton, chosen[1])
            lows = [c for c in candidates(f"{side}_{lower}") if c in desc]
            if not lows:
                missing.append(f"{side} {lower}")
                continue
            found[f"{side}_{lower}"] = lows[0]
            if end:
                below = _descendants(skeleton, lows[0])
                toes = [c for c in candidates(f"{side}_{end}") + candidates(f"{side}_{lower}") if c in below]
                if toes:
                    found[f"{side}_{end}"] = toes[0]

    head = candidates("head")
    if not head:
        missing.append("head")
    else:
        found["head"] = head[0]
        anc = _ancestors(skeleton, head[0])
        necks = [n for n in candidates("neck") if n in anc]
        if necks:
            found["neck"] = necks[0]
        elif anc:
            found["neck"] = anc[0]  # the head's parent is the best stand-in for the neck base
        else:
            missing.append("neck")

    hips = [h for h in candidates("hips")
            if all(h in _ancestors(skeleton, found[r]) for r in ("left_hip", "right_hip", "neck") if r in found)]
    if hips:
        found["hips"] = hips[0]
    elif "left_hip" in found and "right_hip" in found:
        a = set(_ancestors(skeleton, found["left_hip"]))
        common = [p for p in _ancestors(skeleton, found["right_hip"]) if p in a]
        if common:
            found["hips"] = common[0]  # nearest common ancestor of the thighs
        else:
            missing.append("hips")
    else:
        missing.append("hips")

    if missing:
        raise InputError(path, msg("retarget.key_joints", "key joints not found: {missing} (joint names in the "
                                   "file: {names})", missing=", ".join(missing),
                                   names=", ".join(clip_name(n) for n in skeleton.names[:40])
                                   + (", ..." if skeleton.n_joints > 40 else "")))

    chain = _torso_chain(skeleton, found)
    for role in ("spine", "chest"):
        named = [c for c in candidates(role) if c in chain[1:-1]]
        if named:
            found[role] = named[0]
    if "spine" not in found or "chest" not in found:
        inner = chain[1:-1] or [chain[0]]
        found.setdefault("spine", inner[0])
        found.setdefault("chest", inner[-1] if len(inner) > 1 or chain[1:-1] else chain[-1])
    return {r: found[r] for r in _ROLE_ORDER if r in found}


def _torso_chain(skeleton: Skeleton, keys) -> list[int]:
    """Joints from hips up to the neck base, hips first."""
    chain = [keys["neck"]]
    for a in _ancestors(skeleton, keys["neck"]):
        chain.append(a)
        if a == keys["hips"]:
            break
    return chain[::-1]


# ---------------------------------------------------------------------------
# Geometry helpers, all (F, 3)
# ---------------------------------------------------------------------------
def _unit(v, eps=1e-12):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > eps, n, 1.0), n[..., 0]


def _perp(v, axis):
    """Component of ``v`` perpendicular to unit ``axis``."""
    return v - np.sum(v * axis, axis=-1, keepdims=True) * axis


def _frame(primary, secondary, fallback):
    """Orthonormal bases ``(F, 3, 3)`` (columns: primary, secondary⊥, cross)."""
    e1, n1 = _unit(primary)
    s = _perp(secondary, e1)
    e2, n2 = _unit(s)
    bad = n2 < 1e-6
    if np.any(bad):
        alt, _ = _unit(_perp(np.broadcast_to(fallback, e1.shape), e1))
        e2 = np.where(bad[..., None], alt, e2)
        still = np.linalg.norm(e2, axis=-1) < 0.5
        if np.any(still):
            ref = np.where(np.abs(e1[..., :1]) < 0.9, np.array([1.0, 0, 0]), np.array([0, 0, 1.0]))
            e2 = np.where(still[..., None], _unit(_perp(ref, e1))[0], e2)
    e3 = np.cross(e1, e2)
    return np.stack([e1, e2, e3], axis=-1)


def _rest_frame(primary, secondary):
    return _frame(np.asarray(primary, float)[None], np.asarray(secondary, float)[None], np.array([0, 0, 1.0]))[0]


def _calibrated(src_rot, target, weight, fallback_target=None):
    """World vectors ``(F, 3)``: ``src_rot`` applied to one local axis fitted on the take.

    The local axis is the weighted mean of ``target`` expressed in the source
    joint's frame; so the result follows the source joint's own twist, frame
    by frame, but agrees with ``target`` where ``target`` is well defined.
    """
    inv = quat.conj(src_rot)
    t, _ = _unit(target)
    w = np.asarray(weight, float)
    local = np.sum(quat.apply(inv, t) * w[:, None], axis=0)
    if np.linalg.norm(local) < 1e-3 * max(w.sum(), 1e-12) or w.sum() < 1e-6:
        if fallback_target is None:
            return target
        local = np.sum(quat.apply(inv, _unit(fallback_target)[0]), axis=0)
    local /= max(np.linalg.norm(local), 1e-12)
    return quat.apply(src_rot, local)


def _as_canonical(motion: Motion, local_pos):
    """A take already on the canonical skeleton (any units; Furitsuke's own exports): taken as is.

    Returns ``(Motion, RetargetInfo)`` or None. Re-importing an exported dance
    then gives back exactly what was exported instead of a second retarget.
    """
    sk = motion.skeleton
    if tuple(sk.names) != CANONICAL.names or not np.array_equal(sk.parents, CANONICAL.parents):
        return None
    if local_pos is not None and np.ptp(local_pos[:, 1:], axis=0).max() > 1e-9 * np.abs(sk.offsets).max():
        return None
    ref = np.linalg.norm(CANONICAL.offsets, axis=1)
    ratio = float(np.linalg.norm(sk.offsets, axis=1) @ ref / (ref @ ref))
    if not ratio > 0 or np.abs(sk.offsets - ratio * CANONICAL.offsets).max() > 1e-4 * ratio:
        return None
    out = Motion(skeleton=CANONICAL, root_pos=motion.root_pos / ratio, local_rot=motion.local_rot.copy(), fps=motion.fps)
    pos, rot = forward_kinematics(CANONICAL, out.root_pos, out.local_rot)
    head_top = pos[:, J["Head"]] + quat.apply(rot[:, J["Head"]], CANONICAL.end_sites[J["Head"]])
    if np.median(head_top[:, 1] - pos[:, J["LeftFoot"], 1]) < 0.5:
        return None  # not Y-up after all: let the general path detect the axis
    info = RetargetInfo(up_axis="+Y", scale=1.0 / ratio, source_leg=CANONICAL_LEG * ratio,
                        source_height=float(np.percentile(pos[:, J["Head"], 1] - np.minimum(
                            pos[:, J["LeftFoot"], 1], pos[:, J["RightFoot"], 1]), 95)) * ratio,
                        canonical_height=float(np.percentile(head_top[:, 1], 95)),
                        key_joints={r: n for r, n in KEY_JOINTS.items()})
    return out, info


def _matrix_to_quat(m):
    """Proper rotation matrices ``(..., 3, 3)`` -> unit xyzw quaternions (Shepperd's method).

    Our frames are orthonormal by construction, so scipy's general (and, on
    millions of matrices, slower) ``from_matrix`` is not needed.
    """
    shape = m.shape[:-2]
    m = m.reshape(-1, 3, 3)
    m00, m11, m22 = m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]
    k = np.argmax(np.stack([m00, m11, m22, m00 + m11 + m22], axis=-1), axis=-1)
    q = np.empty((len(m), 4))
    for i in range(4):
        sel = np.nonzero(k == i)[0]
        if not len(sel):
            continue
        a = m[sel]
        d0, d1, d2 = a[:, 0, 0], a[:, 1, 1], a[:, 2, 2]
        xy, yx = a[:, 0, 1], a[:, 1, 0]
        xz, zx = a[:, 0, 2], a[:, 2, 0]
        yz, zy = a[:, 1, 2], a[:, 2, 1]
        if i == 0:
            r = 2.0 * np.sqrt(np.maximum(1.0 + d0 - d1 - d2, 1e-12))
            c = (0.25 * r, (xy + yx) / r, (xz + zx) / r, (zy - yz) / r)
        elif i == 1:
            r = 2.0 * np.sqrt(np.maximum(1.0 - d0 + d1 - d2, 1e-12))
            c = ((xy + yx) / r, 0.25 * r, (yz + zy) / r, (xz - zx) / r)
        elif i == 2:
            r = 2.0 * np.sqrt(np.maximum(1.0 - d0 - d1 + d2, 1e-12))
            c = ((xz + zx) / r, (yz + zy) / r, 0.25 * r, (yx - xy) / r)
        else:
            r = 2.0 * np.sqrt(np.maximum(1.0 + d0 + d1 + d2, 1e-12))
            c = ((zy - yz) / r, (xz - zx) / r, (yx - xy) / r, 0.25 * r)
        q[sel] = np.stack(c, axis=-1)
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return q.reshape(shape + (4,))


def _continuous(q):
    """Sign-flip quaternions ``(F, J, 4)`` so consecutive frames lie in one hemisphere.

    Same as :func:`engine.motion.quat.make_continuous` but without its per-frame Python loop.
    """
    if len(q) < 2:
        return q
    d = np.sum(q[1:] * q[:-1], axis=-1)
    flips = np.concatenate([np.ones((1,) + d.shape[1:]), np.where(d < 0, -1.0, 1.0)], axis=0)
    return q * np.cumprod(flips, axis=0)[..., None]


def _pitch_of(v):
    """Elevation angle (radians) of vectors ``(..., 3)`` above the horizontal."""
    return np.arctan2(v[..., 1], np.hypot(v[..., 0], v[..., 2]))


def _pitch_fix(raw, weight, rest_dir, percentile, limit=np.radians(30.0)):
    """Constant pitch change (radians) taking the weighted ``percentile`` of ``raw``'s pitch to ``rest_dir``'s."""
    w = np.asarray(weight, float)
    if w.sum() < 1.0:
        return 0.0
    p = _pitch_of(raw)
    order = np.argsort(p)
    cw = np.cumsum(w[order])
    ref = p[order][min(np.searchsorted(cw, cw[-1] * percentile / 100.0), len(p) - 1)]
    return float(np.clip(_pitch_of(np.asarray(rest_dir, float)) - ref, -limit, limit))


def _repitch(v, delta, src_rot, weight):
    """Vectors ``v (F, 3)`` raised by ``delta`` radians about their own lateral axis.

    The axis is the one that is horizontal and square to ``v`` on the weighted
    (flat-foot) frames, carried by the source joint's rotation ``src_rot``, so
    the turn stays rigid with the foot even when ``v`` points straight down
    (a pointed foot), where a turn "in the vertical plane" would be undefined.
    """
    if delta == 0.0:
        return v
    lateral = np.cross(v, np.array([0.0, 1.0, 0.0]))
    axis = _calibrated(src_rot, lateral, weight, lateral)
    u, n = _unit(v)
    k, _ = _unit(_perp(axis, u))
    return v * np.cos(delta) + np.cross(k, v) * np.sin(delta)


def _hold_twist_jumps(primary, secondary, fps, max_deg_per_s=1500.0):
    """Unit secondaries ``(F, 3)`` square to ``primary``, with impossible twists removed.

    Real exports contain frames where a limb turns 120-180° about its own axis
    between two frames and back (CMU 05_20's left thigh at frame 676-679) or
    stays turned (94_01's left wrist at frame 2581). A twist faster than
    ``max_deg_per_s`` about the bone is taken as such a glitch: it is undone
    from that frame on, the twist before and after it kept as it was.
    """
    e1, _ = _unit(primary)
    s, _ = _unit(_perp(secondary, e1))
    if len(s) < 2:
        return s
    a, _ = _unit(_perp(s[:-1], e1[1:]))
    b = s[1:]
    delta = np.arctan2(np.sum(e1[1:] * np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))
    jump = np.where(np.abs(delta) > np.radians(max_deg_per_s) / fps, delta, 0.0)
    if not np.any(jump):
        return s
    corr = -np.concatenate([[0.0], np.cumsum(jump)])[:, None]
    return s * np.cos(corr) + np.cross(e1, s) * np.sin(corr)


def _flat_like(direction, rest_dir):
    """``direction`` turned about the vertical so its heading is kept, with the pitch of ``rest_dir``."""
    rest_dir = np.asarray(rest_dir, float) / np.linalg.norm(rest_dir)
    h = direction * np.array([1.0, 0.0, 1.0])
    hu, n = _unit(h)
    hu = np.where((n > 1e-9)[:, None], hu, np.array([0.0, 0.0, 1.0]))
    horiz = np.hypot(rest_dir[0], rest_dir[2])
    return hu * horiz + np.array([0.0, 1.0, 0.0]) * rest_dir[1]


def _near_floor(y):
    """(F,) in [0, 1]: how close ``y`` is to its own lowest level over the take."""
    floor = np.percentile(y, 2)
    scale = max(float(np.percentile(y, 50) - floor), 0.01)
    return np.exp(-(((y - floor) / (0.5 * scale)) ** 2))


def _still(point, fps):
    if len(point) < 2:
        return np.ones(len(point))
    speed = np.linalg.norm(np.gradient(point, axis=0), axis=-1) * fps
    return np.exp(-((speed / 0.5) ** 2))


def _planted_weight(lowest_y, point, fps):
    """(F,) in [0, 1]: how surely a foot is planted (its lowest point near its floor, and still)."""
    return _near_floor(lowest_y) * _still(point, fps)


def _flat_weight(ankle, toe, fps):
    """(F,) in [0, 1]: how surely a foot is flat on the floor: heel *and* toes down, still.

    A foot on its toes (relevé) has its toes down but its ankle up, so it does not count.
    """
    return _near_floor(ankle[:, 1]) * _near_floor(toe[:, 1]) * _still(toe, fps)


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
class RetargetInfo:
    """What retargeting found out about a source file."""

    up_axis: str  # "+Y", "+Z", ...
    scale: float  # metres per source unit
    source_leg: float  # hip-knee-ankle length, source units
    source_height: float  # head joint above the lower ankle in the upright frames, source units
    canonical_height: float  # top of the canonical head above the floor, upright frames, metres
    key_joints: dict[str, str] = field(default_factory=dict)
    # What reading the file repaired (``BvhData.warnings``), one line each naming the file.
    warnings: list[str] = field(default_factory=list)


def _upright_height(y_head, y_floor):
    """Head height above the take's floor in its upright frames (95th percentile)."""
    return float(np.percentile(y_head - y_floor, 95))


def retarget(motion, path=None) -> Motion:
    """Canonical motion (``CANONICAL``, Y-up, metres) of a source ``Motion`` or ``BvhData``."""
    return retarget_with_info(motion, path)[0]


def retarget_with_info(motion, path=None) -> tuple[Motion, RetargetInfo]:
    """:func:`retarget` plus what it found out (:class:`RetargetInfo`).

    Raises :class:`InputError` when key joints are missing or the result is
    not finite (a degenerate skeleton or motion: bones of zero length, legs
    folded onto a point); never returns NaN or infinite values.
    """
    local_pos, notes = None, []
    if not isinstance(motion, Motion):  # a reader's result (engine.formats.bvh.BvhData)
        path = motion.path if path is None else path
        local_pos = motion.local_pos
        notes = list(motion.warnings)
        motion = motion.motion
    with np.errstate(all="ignore"):  # degenerate input is judged on the result, below
        out, info = _retarget(motion, local_pos, path)
    arrays = (out.root_pos, out.local_rot, [info.scale, info.source_leg, info.source_height, info.canonical_height])
    if not all(np.all(np.isfinite(a)) for a in arrays):
        raise InputError(path, msg("retarget.degenerate", "cannot be retargeted: the skeleton or its motion is "
                                   "degenerate (bones of zero length, or joints that coincide), so its pose is "
                                   "undefined"))
    info.warnings = notes
    return out, info


@dataclass
class _SourceRig:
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


class _Frames:
    """The world frame each canonical joint gets (``world[name]`` (F, 3, 3)) and
    its rest frame (``rest[name]`` (3, 3))."""

    def __init__(self):
        self.world: dict[str, np.ndarray] = {}
        self.rest: dict[str, np.ndarray] = {}

    def set(self, name, primary, secondary, rest_primary, rest_secondary, fallback):
        self.world[name] = _frame(primary, secondary, fallback)
        self.rest[name] = _rest_frame(rest_primary, rest_secondary)

    def same_as(self, name, other):
        """``name`` keeps its rest pose relative to ``other``."""
        self.world[name] = self.world[other]
        self.rest[name] = self.rest[other]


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


def _source_rig(motion: Motion, local_pos, path, keys, chain) -> _SourceRig:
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
    return _SourceRig(sk, keys, chain, extra, pos, rot, up_axis, A, quat.from_matrix(A), source_leg,
                      CANONICAL_LEG / source_leg, motion.fps)


def _along_chain(pts, t):
    """The point at fraction ``t`` of the arc length along the polyline ``pts (F, n, 3)`` (F, 3)."""
    F = len(pts)
    if pts.shape[1] == 1:
        return pts[:, 0]
    seg = np.linalg.norm(np.diff(pts, axis=1), axis=-1)  # (F, n-1)
    cum = np.concatenate([np.zeros((F, 1)), np.cumsum(seg, axis=1)], axis=1)
    target = t * cum[:, -1]
    k = np.clip(np.sum(cum[:, 1:-1] <= target[:, None], axis=1), 0, pts.shape[1] - 2)
    fi = np.arange(F)
    a, b = pts[fi, k], pts[fi, k + 1]
    L = seg[fi, k]
    u = np.where(L > 1e-12, (target - cum[fi, k]) / np.where(L > 1e-12, L, 1.0), 0.0)
    return a + (b - a) * u[:, None]


def _torso_frames(rig: _SourceRig, frames: _Frames) -> dict:
    """Hips, Spine, Chest, Neck and Head; returns the directions the limbs lean on
    (``chest_up``, ``chest_fwd``)."""
    keys, F = rig.keys, rig.n_frames
    pts = np.stack([rig.P(j) for j in rig.chain], axis=1)  # (F, n, 3)
    hips_p = rig.key("hips")
    q_spine, q_chest, neck_p = _along_chain(pts, _T_SPINE), _along_chain(pts, _T_CHEST), rig.key("neck")
    head_p = rig.key("head")
    thigh_l, thigh_r = rig.key("left_hip"), rig.key("right_hip")
    arm_l, arm_r = rig.key("left_shoulder"), rig.key("right_shoulder")
    hip_lat = _unit(thigh_l - thigh_r)[0]
    sh_lat = _unit(arm_l - arm_r)[0]
    up = np.array([0.0, 1.0, 0.0])
    X, Y, Z = np.eye(3)
    frames.set("Hips", thigh_l - thigh_r, q_spine - hips_p, X, Y, up)
    frames.set("Spine", q_chest - q_spine, _unit(hip_lat + sh_lat)[0], Y, X, hip_lat)
    frames.set("Chest", neck_p - q_chest, sh_lat, Y, X, hip_lat)
    chest_up = frames.world["Chest"][..., 0]
    chest_fwd = frames.world["Chest"][..., 2] * -1.0  # Y x X = -Z: forward is minus the third column
    frames.set("Neck", head_p - neck_p, sh_lat, Y, X, hip_lat)
    neck_dir = frames.world["Neck"][..., 0]
    hR = rig.R(keys["head"])
    head_fwd = _calibrated(hR, _unit(neck_dir)[0], np.ones(F))
    head_lat = _hold_twist_jumps(head_fwd, _calibrated(hR, sh_lat, np.ones(F)), rig.fps)
    frames.set("Head", head_fwd, head_lat, Y, X, sh_lat)
    return {"chest_up": chest_up, "chest_fwd": chest_fwd}


def _arm_frames(rig: _SourceRig, frames: _Frames, side: str, torso: dict) -> None:
    """Shoulder (clavicle), Arm, ForeArm and Hand of one side."""
    cs, sgn = ("Left", 1.0) if side == "left" else ("Right", -1.0)
    keys, F, fps = rig.keys, rig.n_frames, rig.fps
    X, Y, Z = np.eye(3)
    chest_up, chest_fwd = torso["chest_up"], torso["chest_fwd"]
    S, E, W = (rig.key(f"{side}_{r}") for r in ("shoulder", "elbow", "wrist"))
    clav = rig.extra[f"{side}_clav"]
    if clav is not None:
        frames.set(f"{cs}Shoulder", S - rig.P(clav), chest_up, sgn * X, Y, chest_fwd)
    else:
        frames.same_as(f"{cs}Shoulder", "Chest")
    upper, _ = _unit(E - S)
    fore, _ = _unit(W - E)
    bend = _perp(fore, upper)  # where the forearm folds to: forward (+Z) in the canonical T-pose
    w = np.sum(bend * bend, axis=-1)
    sec_u = _hold_twist_jumps(upper, _calibrated(rig.R(keys[f"{side}_shoulder"]), bend, w, chest_fwd), fps)
    frames.set(f"{cs}Arm", upper, sec_u, sgn * X, Z, chest_fwd)
    sec_f = _hold_twist_jumps(fore, _calibrated(rig.R(keys[f"{side}_elbow"]), _perp(-upper, fore), w, sec_u), fps)
    frames.set(f"{cs}ForeArm", fore, sec_f, sgn * X, Z, sec_u)
    wR = rig.R(keys[f"{side}_wrist"])
    tip = rig.extra[f"{side}_hand_end"]
    hand_dir = rig.Pt(tip) - W if tip is not None else _calibrated(wR, fore, np.ones(F))
    sec_h = _hold_twist_jumps(hand_dir, _calibrated(wR, sec_f, np.ones(F)), fps)
    frames.set(f"{cs}Hand", hand_dir, sec_h, sgn * X, Z, sec_f)


def _leg_frames(rig: _SourceRig, frames: _Frames, side: str) -> None:
    """UpLeg and Leg of one side, then its foot (``_foot_frames``)."""
    cs = "Left" if side == "left" else "Right"
    keys, fps = rig.keys, rig.fps
    Y, Z = np.eye(3)[1:]
    Hp, K, A_ = (rig.key(f"{side}_{r}") for r in ("hip", "knee", "ankle"))
    thigh, _ = _unit(K - Hp)
    shin, _ = _unit(A_ - K)
    fold = _perp(shin, thigh)  # the shin folds backwards; the knee points the other way
    wk = np.sum(fold * fold, axis=-1)
    pelvis_fwd = frames.world["Hips"][..., 2]  # X x Y = +Z: the pelvis faces along its third column
    sec_t = _hold_twist_jumps(thigh, _calibrated(rig.R(keys[f"{side}_hip"]), -fold, wk, pelvis_fwd), fps)
    frames.set(f"{cs}UpLeg", thigh, sec_t, -Y, Z, pelvis_fwd)
    sec_s = _hold_twist_jumps(shin, _calibrated(rig.R(keys[f"{side}_knee"]), _perp(thigh, shin), wk, sec_t), fps)
    frames.set(f"{cs}Leg", shin, sec_s, -Y, Z, sec_t)
    _foot_frames(rig, frames, side, A_, shin, sec_s)


def _foot_frames(rig: _SourceRig, frames: _Frames, side: str, ankle, shin, sec_s) -> None:
    """Foot and ToeBase of one side, each pitched to lie flat where the source foot is flat."""
    cs = "Left" if side == "left" else "Right"
    keys, F, fps = rig.keys, rig.n_frames, rig.fps
    Y = np.eye(3)[1]
    A_ = ankle
    toe_pt = rig.extra[f"{side}_toe_pt"]
    foot_rest = CANONICAL.offsets[J[f"{cs}ToeBase"]]
    aR = rig.R(keys[f"{side}_ankle"])
    if toe_pt is not None:
        toe_p = rig.Pt(toe_pt)
        raw = toe_p - A_
    else:
        toe_p = A_
        raw = _calibrated(aR, sec_s, np.ones(F))
    # Skeletons place the ankle joint at different heights above the sole (Bandai
    # Namco's foot bone dips 40° when flat, CMU's 9-13°, the canonical one 21°):
    # pitch the foot by one constant angle so that it is flat where the source
    # foot is flat: the weighted median pitch over frames where heel and toes are
    # both down and still (a foot on its toes does not count).
    planted = _planted_weight(np.minimum(A_[:, 1], toe_p[:, 1]), toe_p, fps)
    flat = _flat_weight(A_, toe_p, fps)
    foot_dir = _repitch(raw, _pitch_fix(raw, flat, foot_rest, 50.0), aR, flat)
    sec_ft = _hold_twist_jumps(foot_dir, _calibrated(aR, -shin, np.ones(F)), fps)
    frames.set(f"{cs}Foot", foot_dir, sec_ft, foot_rest, Y, -shin)
    toe_end = rig.extra[f"{side}_toe_end"]
    if toe_end is not None and keys.get(f"{side}_toe") is not None:
        raw_t = rig.Pt(toe_end) - rig.P(keys[f"{side}_toe"])
        toe_rest = CANONICAL.end_sites[J[f"{cs}ToeBase"]]
        # Planted toes lie flat whether the heel is down or up: the median.
        toe_dir = _repitch(raw_t, _pitch_fix(raw_t, flat, toe_rest, 50.0), rig.R(keys[f"{side}_toe"]), flat)
        frames.set(f"{cs}ToeBase", toe_dir, frames.world[f"{cs}Foot"][..., 1], toe_rest, Y, Y)
    elif keys.get(f"{side}_toe") is not None:
        # A toe joint without length (Bandai Namco): its rotation still says how the toes bend.
        toe_rest = CANONICAL.end_sites[J[f"{cs}ToeBase"]]
        tR = rig.R(keys[f"{side}_toe"])
        toe_dir = _calibrated(tR, _flat_like(foot_dir, toe_rest), planted, foot_dir)
        frames.set(f"{cs}ToeBase", toe_dir, frames.world[f"{cs}Foot"][..., 1], toe_rest, Y, Y)
    else:
        # No toe bone in the source: the toe keeps its rest pose relative to the foot.
        frames.same_as(f"{cs}ToeBase", f"{cs}Foot")


def _to_local(frames: _Frames) -> tuple[np.ndarray, np.ndarray]:
    """World and local quaternions of every canonical joint, ``(qw, ql)`` (F, 21, 4),
    the local ones made continuous over frames."""
    names = CANONICAL.names
    Rw = np.stack([frames.world[n] for n in names], axis=1) @ np.stack([frames.rest[n].T for n in names])  # (F, 21, 3, 3)
    qw = _matrix_to_quat(Rw)
    par = CANONICAL.parents
    ql = qw.copy()
    ql[:, 1:] = quat.mul(quat.conj(qw[:, par[1:]]), qw[:, 1:])
    return qw, _continuous(ql)


def _grounded_root(rig: _SourceRig, qw, ql):
    """The root between the source thighs, lowered so the feet rest on the floor:
    ``(root (F, 3), shift metres, canonical positions, rotations)``."""
    F = rig.n_frames
    thigh_l, thigh_r = rig.key("left_hip"), rig.key("right_hip")
    mid_thigh_rest = 0.5 * (CANONICAL.offsets[J["LeftUpLeg"]] + CANONICAL.offsets[J["RightUpLeg"]])
    root = 0.5 * (thigh_l + thigh_r) - quat.apply(qw[:, 0], mid_thigh_rest)
    cpos, crot = forward_kinematics(CANONICAL, root, ql)
    lift = _foot_lift(cpos, crot)
    # The lowest foot point of the take rests at its canonical rest height. Judged on
    # the upright frames only (floor work, kneeling on tucked toes or a split would
    # otherwise lift the whole take), and on a low percentile rather than the
    # minimum (5th: CMU 94_01 dips a few centimetres below its usual floor in 4% of
    # its frames; the lower percentile left it floating 6 cm in all the others).
    upright = (cpos[:, J["Head"], 1] - cpos[:, J["Hips"], 1]) > 0.45
    sel = lift[upright] if upright.sum() >= max(10, F // 20) else lift
    shift = float(np.percentile(sel, 5.0) if len(sel) > 100 else sel.min())
    root[:, 1] -= shift
    return root, shift, cpos, crot


def _retarget(motion: Motion, local_pos, path) -> tuple[Motion, RetargetInfo]:
    """The steps: key joints, the source rig in the canonical frame, the torso,
    the limbs per side, world -> local rotations, the root on the floor."""
    sk = motion.skeleton
    keys = find_key_joints(sk, path)
    same = _as_canonical(motion, local_pos)
    if same is not None:
        return same
    rig = _source_rig(motion, local_pos, path, keys, _torso_chain(sk, keys))
    frames = _Frames()
    torso = _torso_frames(rig, frames)
    for side in ("left", "right"):
        _arm_frames(rig, frames, side, torso)
        _leg_frames(rig, frames, side)
    qw, ql = _to_local(frames)
    root, shift, cpos, crot = _grounded_root(rig, qw, ql)
    out = Motion(skeleton=CANONICAL, root_pos=root, local_rot=ql, fps=motion.fps)

    head_top = cpos[:, J["Head"]] + quat.apply(crot[:, J["Head"]], CANONICAL.end_sites[J["Head"]])
    floor_src = np.minimum.reduce([rig.key(f"{s}_ankle")[:, 1] for s in ("left", "right")]) / rig.scale
    info = RetargetInfo(
        up_axis=rig.up_axis,
        scale=float(rig.scale),
        source_leg=rig.source_leg,
        source_height=_upright_height(rig.key("head")[:, 1] / rig.scale, floor_src),
        canonical_height=float(np.percentile(head_top[:, 1] - shift, 95)),
        key_joints={r: sk.names[j] for r, j in keys.items()},
    )
    return out, info


def _foot_lift(cpos, crot):
    """Per frame, how far the lowest foot point is above its own rest height (F,) metres."""
    heights = []
    for side in ("Left", "Right"):
        for name in (f"{side}Foot", f"{side}ToeBase"):
            heights.append(cpos[:, J[name], 1] - _REST_Y[name])
        tj = J[f"{side}ToeBase"]
        tip = cpos[:, tj] + quat.apply(crot[:, tj], CANONICAL.end_sites[tj])
        heights.append(tip[:, 1] - _REST_Y[f"{side}ToeBase"])
    return np.min(np.stack(heights, axis=1), axis=1)


# Rest heights above the floor of the foot points (hips at CANONICAL_HIP_HEIGHT).
_REST_Y = {n: float(_REST[J[n], 1] + CANONICAL_HIP_HEIGHT) for n in CANONICAL.names}
