"""MikuMikuDance's world: axes and units, the standard bones, the rig a VMD plays on, leg IK.

**Axes.** MMD is left-handed: Y up, a model faces -Z, its left hand is at
+X, and one MMD unit is 8 cm. Furitsuke's canonical space is right-handed:
Y up, faces +Z, left at +X, metres. The exact map between them is the mirror
z -> -z (:func:`to_mmd_position`, :func:`to_mmd_rotation`): positions
``(x, y, z) -> (x, y, -z)`` and rotations ``(qx, qy, qz, qw) -> (-qx, -qy,
qz, qw)`` (a mirror turns a rotation axis, a pseudovector, into minus its
mirror image; the angle is kept). The map is its own inverse. three.js's
MMD loader converts with the same formulas, which the tests check against.

**Bones.** Every MMD bone's rest frame is aligned with the world axes. A VMD
key gives a bone's rotation relative to its parent (in those world-aligned
axes) and its translation as an offset from its rest position, in its
parent's frame. So forward kinematics is the usual one with
``offset = rest[j] - rest[parent] + translation``.

**Rig.** :class:`Rig` is a set of MMD bones with rest positions, held in
*our* axes and metres; files are converted at their boundary only. Either
:func:`standard_rig` (built here from the canonical humanoid's proportions,
scaled to a typical MMD model's leg length, arms lowered into MMD's
A-stance by ``arm_angle``), or :func:`rig_from_model` (the bone positions of
a PMX or PMD file the user points to, see :mod:`engine.formats.pmx`).

**Semi-standard bones.** Dances key bones that common models add to the
standard set, and a keyed one moves the figure: 足IK親 is 足ＩＫ's parent
(under 全ての親, on the floor below the foot), so the IK target is 足IK親's
transform composed with 足ＩＫ's key; 肩P is 肩's parent, and 肩C between 肩
and 腕 takes -1 × 肩P's rotation (a grant, 付与), so the arm turns by
``R_P · R_肩 · R_P⁻¹`` (on a model without 肩C it just follows 肩P). The
standard rig carries both, placed as common models place them. A model's
rig keeps its own bones above the standard ones and its grants, whatever
they are named. Keys on bones a rig lacks are ignored, as MMD ignores them
on a model without those bones (the import warns, naming them).

**Pose mapping.** A canonical joint ``c`` and its MMD bone ``j`` point the
same way in the world when ``R_mmd[j] = R_canon[c] · A_j⁻¹``, where ``A_j``
turns the canonical rest direction of the bone into the rig's rest direction
(identity for the spine and legs of the standard rig, the A-stance angle for
its arms). :func:`canonical_to_rig` and :func:`rig_to_canonical`
are the two directions.

**Leg IK.** :func:`solve_leg_ik` is the analytic two-bone solve (thigh and
shin lengths fixed, the knee in the plane of the thigh's own hinge axis, as
MMD's knee may only bend about its X axis), then the ankle turned so the toe
points at つま先ＩＫ.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from engine.motion import quat
from engine.motion.skeleton import CANONICAL, CANONICAL_HIP_HEIGHT, J, Skeleton

MMD_UNIT = 0.08
"""Metres per MMD unit (a 1.58 m model is about 20 units tall)."""

STANDARD_LEG_UNITS = 9.2
"""Hip-knee-ankle length of the standard rig, MMD units: about that of common
models (a 20-unit tall character). Used to scale センター's travel when no model is given."""

DEFAULT_ARM_ANGLE = 37.0
"""Degrees below the horizontal of the standard rig's upper arms (MMD's A-stance)."""

CENTER, GROOVE, ROOT, WAIST = "センター", "グルーブ", "全ての親", "腰"
UPPER, UPPER2, LOWER, NECK, HEAD = "上半身", "上半身2", "下半身", "首", "頭"
SIDES = (("左", "Left"), ("右", "Right"))


def leg_ik_name(side: str) -> str:
    return f"{side}足ＩＫ"


def toe_ik_name(side: str) -> str:
    return f"{side}つま先ＩＫ"


def leg_ik_parent_name(side: str) -> str:
    """足IK親 (semi-standard): the parent of 足ＩＫ, on the floor under it."""
    return f"{side}足IK親"


def spelled_as_standard(name: str) -> str:
    """A bone name as the rig spells it. Models and files write 足ＩＫ and つま先ＩＫ with a plain
    or a full-width "IK"; we use the full-width form, and 足IK親's plain one (as models name them)."""
    return name.replace("IK", "ＩＫ").replace("ＩＫ親", "IK親")


def shoulder_p_name(side: str) -> str:
    """肩P (semi-standard): the parent of 肩, at its pivot; 肩C under 肩 turns back by it."""
    return f"{side}肩P"


def shoulder_c_name(side: str) -> str:
    """肩C: between 肩 and 腕, granted -1 × 肩P's rotation, so 腕 gets ``R_P · R_肩 · R_P⁻¹``."""
    return f"{side}肩C"


# MMD bone -> canonical joint: the bones a VMD export keys.
BONE_TO_CANONICAL = {LOWER: "Hips", UPPER: "Spine", UPPER2: "Chest", NECK: "Neck", HEAD: "Head"}
for _s, _c in SIDES:
    BONE_TO_CANONICAL.update({
        f"{_s}肩": f"{_c}Shoulder", f"{_s}腕": f"{_c}Arm", f"{_s}ひじ": f"{_c}ForeArm", f"{_s}手首": f"{_c}Hand",
        f"{_s}足": f"{_c}UpLeg", f"{_s}ひざ": f"{_c}Leg", f"{_s}足首": f"{_c}Foot", f"{_s}つま先": f"{_c}ToeBase",
    })
CANONICAL_TO_BONE = {c: b for b, c in BONE_TO_CANONICAL.items()}

UPPER3 = "上半身3"  # some models' third spine bone, between 上半身2 and the neck and shoulders

# Every bone the rig knows by name, parent first. A model's rig also keeps every bone above
# these in its hierarchy and every grant source (see build_rig); keys on other bones
# (fingers, eyes, skirts) are ignored, with a warning on the import.
KNOWN_BONES = [ROOT, CENTER, GROOVE, WAIST, UPPER, UPPER2, UPPER3, NECK, HEAD, LOWER]
for _s, _ in SIDES:
    KNOWN_BONES += [shoulder_p_name(_s), f"{_s}肩", shoulder_c_name(_s), f"{_s}腕", f"{_s}腕捩", f"{_s}ひじ",
                    f"{_s}手捩", f"{_s}手首", f"腰キャンセル{_s}", f"{_s}足", f"{_s}ひざ", f"{_s}足首", f"{_s}つま先",
                    leg_ik_parent_name(_s), leg_ik_name(_s), toe_ik_name(_s)]

# Canonical joint whose rest direction from joint c (to that child) defines A_j; None = identity.
_DIRECTION_CHILD = {"Spine": "Chest", "Chest": "Neck", "Neck": "Head"}
for _s, _c in SIDES:
    _DIRECTION_CHILD.update({f"{_c}Shoulder": f"{_c}Arm", f"{_c}Arm": f"{_c}ForeArm", f"{_c}ForeArm": f"{_c}Hand",
                             f"{_c}UpLeg": f"{_c}Leg", f"{_c}Leg": f"{_c}Foot", f"{_c}Foot": f"{_c}ToeBase"})
# Joints that take their parent's correction (a hand continues its forearm, a head its neck).
_INHERIT = {"Head": "Neck", "LeftHand": "LeftForeArm", "RightHand": "RightForeArm"}

CANONICAL_LEG = float(np.linalg.norm(CANONICAL.offsets[J["LeftLeg"]]) + np.linalg.norm(CANONICAL.offsets[J["LeftFoot"]]))
_CANON_REST = CANONICAL.rest_positions() + np.array([0.0, CANONICAL_HIP_HEIGHT, 0.0])


# ---------------------------------------------------------------------------
# Axes
# ---------------------------------------------------------------------------
_MIRROR_POS = np.array([1.0, 1.0, -1.0])
_MIRROR_ROT = np.array([-1.0, -1.0, 1.0, 1.0])


def to_mmd_position(p_metres):
    """Our positions ``(..., 3)`` metres -> MMD's left-handed units."""
    return np.asarray(p_metres, dtype=np.float64) * _MIRROR_POS / MMD_UNIT


def from_mmd_position(p_units):
    """MMD positions ``(..., 3)`` (left-handed units) -> ours, metres."""
    return np.asarray(p_units, dtype=np.float64) * _MIRROR_POS * MMD_UNIT


def to_mmd_rotation(q):
    """Our xyzw quaternions ``(..., 4)`` -> MMD's left-handed xyzw (the same formula both ways)."""
    return np.asarray(q, dtype=np.float64) * _MIRROR_ROT


from_mmd_rotation = to_mmd_rotation


# ---------------------------------------------------------------------------
# The rig
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Rig:
    """MMD bones with world rest positions ``rest (B, 3)`` in our axes, metres.

    ``parents[j] < j`` (-1 for a root). ``grants`` maps a bone to ``(source, ratio)``:
    its rotation is ``ratio`` times the source's (腰キャンセル cancels 腰 with -1).
    ``source`` is the model file it was read from, or None for the standard rig;
    ``model_name`` that model's name (what a VMD made for it carries in its header).
    """

    names: tuple[str, ...]
    parents: np.ndarray
    rest: np.ndarray
    grants: dict[int, tuple[int, float]] = field(default_factory=dict)
    source: str | None = None
    arm_angle: float | None = None
    model_name: str | None = None

    def __post_init__(self):
        object.__setattr__(self, "parents", np.asarray(self.parents, dtype=np.int64))
        object.__setattr__(self, "rest", np.asarray(self.rest, dtype=np.float64).reshape(-1, 3))
        object.__setattr__(self, "_index", {n: i for i, n in enumerate(self.names)})

    def index(self, name: str) -> int | None:
        return self._index.get(name)

    def has(self, name: str) -> bool:
        return name in self._index

    @property
    def n_bones(self) -> int:
        return len(self.names)

    def leg_length(self) -> float:
        """Mean hip-knee-ankle rest length of both legs, metres."""
        out = []
        for s, _ in SIDES:
            h, k, a = (self.rest[self._index[f"{s}{b}"]] for b in ("足", "ひざ", "足首"))
            out.append(np.linalg.norm(k - h) + np.linalg.norm(a - k))
        return float(np.mean(out))

    def offsets(self) -> np.ndarray:
        """Rest offsets ``(B, 3)`` from each bone's parent (roots: their rest position)."""
        off = self.rest.copy()
        has_parent = self.parents >= 0
        off[has_parent] -= self.rest[self.parents[has_parent]]
        return off


REQUIRED_BONES = [LOWER, UPPER, NECK, HEAD] + [f"{s}{b}" for s, _ in SIDES
                                               for b in ("腕", "ひじ", "手首", "足", "ひざ", "足首")]


def standard_rig(arm_angle: float = DEFAULT_ARM_ANGLE, leg_units: float = STANDARD_LEG_UNITS) -> Rig:
    """The standard MMD skeleton: canonical proportions scaled to ``leg_units``, arms ``arm_angle``° down."""
    if not (-10.0 <= arm_angle <= 80.0):
        raise ValueError(f"arm angle {arm_angle:g}° is outside -10..80")
    s = leg_units * MMD_UNIT / CANONICAL_LEG
    P = {n: _CANON_REST[i] * s for i, n in enumerate(CANONICAL.names)}
    a = np.radians(arm_angle)
    pos: dict[str, np.ndarray] = {}
    parent: dict[str, str | None] = {}

    def add(name, p, par):
        pos[name], parent[name] = np.asarray(p, float), par

    add(ROOT, (0.0, 0.0, 0.0), None)
    add(CENTER, (0.0, 0.7 * P["Hips"][1], 0.0), ROOT)
    add(GROOVE, pos[CENTER], CENTER)
    add(WAIST, P["Spine"], GROOVE)
    add(UPPER, P["Spine"], WAIST)
    add(UPPER2, P["Chest"], UPPER)
    add(NECK, P["Neck"], UPPER2)
    add(HEAD, P["Head"], NECK)
    add(LOWER, P["Spine"], WAIST)
    for (s_ja, c), sign in zip(SIDES, (1.0, -1.0)):
        # Lower the arm chain by turning it about the shoulder joint (our +Z axis, sign by side).
        down = quat.from_matrix(_rot_z(-sign * a))
        arm = P[f"{c}Arm"]
        elbow = arm + quat.apply(down, P[f"{c}ForeArm"] - arm)
        wrist = arm + quat.apply(down, P[f"{c}Hand"] - arm)
        # 肩P at the shoulder's pivot, 肩C at the arm's, as the semi-standard bones sit on common models.
        add(shoulder_p_name(s_ja), P[f"{c}Shoulder"], UPPER2)
        add(f"{s_ja}肩", P[f"{c}Shoulder"], shoulder_p_name(s_ja))
        add(shoulder_c_name(s_ja), arm, f"{s_ja}肩")
        add(f"{s_ja}腕", arm, shoulder_c_name(s_ja))
        add(f"{s_ja}腕捩", 0.5 * (arm + elbow), f"{s_ja}腕")
        add(f"{s_ja}ひじ", elbow, f"{s_ja}腕捩")
        add(f"{s_ja}手捩", 0.5 * (elbow + wrist), f"{s_ja}ひじ")
        add(f"{s_ja}手首", wrist, f"{s_ja}手捩")
    for s_ja, c in SIDES:
        add(f"腰キャンセル{s_ja}", P[f"{c}UpLeg"], LOWER)
        add(f"{s_ja}足", P[f"{c}UpLeg"], f"腰キャンセル{s_ja}")
        add(f"{s_ja}ひざ", P[f"{c}Leg"], f"{s_ja}足")
        add(f"{s_ja}足首", P[f"{c}Foot"], f"{s_ja}ひざ")
        add(f"{s_ja}つま先", P[f"{c}ToeBase"], f"{s_ja}足首")
        ankle = P[f"{c}Foot"]
        add(leg_ik_parent_name(s_ja), (ankle[0], 0.0, ankle[2]), ROOT)  # the foot target, on the floor
        add(leg_ik_name(s_ja), ankle, leg_ik_parent_name(s_ja))
        add(toe_ik_name(s_ja), P[f"{c}ToeBase"], leg_ik_name(s_ja))
    grants = {f"腰キャンセル{s}": (WAIST, -1.0) for s, _ in SIDES}
    grants.update({shoulder_c_name(s): (shoulder_p_name(s), -1.0) for s, _ in SIDES})
    return build_rig(pos, parent, grants=grants, arm_angle=arm_angle)


def _rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def build_rig(pos: dict, parent: dict, *, grants=None, source=None, arm_angle=None, model_name=None) -> Rig:
    """A :class:`Rig` of the known bones in ``pos`` (name -> rest position, ours, metres), every
    bone above them in ``parent`` (name -> parent's name or None) and every source of a
    grant among them (``grants``: name -> (source, ratio)), with theirs in turn.

    So a model's own bones in the chain (上半身3, a second センター, whatever its
    maker named them) move the figure when a VMD keys them, as they do in MMD;
    bones off the chain (fingers, skirts, 足D) drop out, and cannot move a kept bone.
    """
    grants = grants or {}
    keep_set: set[str] = set()
    todo = [n for n in KNOWN_BONES if n in pos]
    while todo:
        n = todo.pop()
        if n in keep_set or n not in pos:
            continue
        keep_set.add(n)
        todo += [m for m in (parent.get(n), grants.get(n, (None,))[0]) if m is not None]
    keep = [n for n in KNOWN_BONES if n in keep_set] + [n for n in pos if n in keep_set and n not in KNOWN_BONES]

    def known_parent(n):
        seen = set()
        p = parent.get(n)
        while p is not None and p not in keep:
            if p in seen:
                return None
            seen.add(p)
            p = parent.get(p)
        return p

    par = {n: known_parent(n) for n in keep}
    order: list[str] = []
    placed: set[str] = set()
    todo = list(keep)
    while todo:  # parents before children (a model may list them in any order); cycles are cut
        progressed = False
        for n in list(todo):
            if par[n] is None or par[n] in placed:
                order.append(n)
                placed.add(n)
                todo.remove(n)
                progressed = True
        if not progressed:
            par[todo[0]] = None
    idx = {n: i for i, n in enumerate(order)}
    g = {}
    for n, (src, ratio) in grants.items():
        if n in idx and src in idx:
            g[idx[n]] = (idx[src], float(ratio))
    return Rig(names=tuple(order), parents=np.array([-1 if par[n] is None else idx[par[n]] for n in order]),
               rest=np.array([pos[n] for n in order]), grants=g, source=source, arm_angle=arm_angle,
               model_name=model_name)


def rig_from_model(path) -> Rig:
    """The rig of a PMX or PMD model (its bones' rest positions, its name); raises ``InputError`` naming ``path``."""
    from engine.errors import InputError
    from engine.messages import msg
    from engine.formats.pmx import read_model

    model = read_model(path)
    bones = model.bones
    names = [spelled_as_standard(b.name) for b in bones]
    pos = {n: from_mmd_position(b.position) for n, b in zip(names, bones)}
    parent = {n: (names[b.parent] if 0 <= b.parent < len(bones) else None) for n, b in zip(names, bones)}
    grants = {n: (names[b.grant[0]], b.grant[1]) for n, b in zip(names, bones)
              if b.grant is not None and 0 <= b.grant[0] < len(bones)}
    missing = [n for n in REQUIRED_BONES if n not in pos]
    if missing:
        raise InputError(path, msg("model.not_humanoid", "not a humanoid MMD model: it lacks the standard bones "
                                   "{bones}", bones=", ".join(missing)))
    rig = build_rig(pos, parent, grants=grants, source=str(path), model_name=model.name or None)
    if not rig.leg_length() > 1e-6:
        raise InputError(path, msg("model.zero_legs", "the model's legs have zero length (足, ひざ and 足首 coincide)"))
    return rig


# ---------------------------------------------------------------------------
# Canonical <-> rig
# ---------------------------------------------------------------------------
def rest_corrections(rig: Rig) -> dict[str, np.ndarray]:
    """``A_j`` (xyzw) per mapped bone: canonical rest bone direction -> the rig's."""
    out: dict[str, np.ndarray] = {}
    for c, child in _DIRECTION_CHILD.items():
        b, bc = CANONICAL_TO_BONE[c], CANONICAL_TO_BONE[child]
        if rig.has(b) and rig.has(bc):
            d_c = _CANON_REST[J[child]] - _CANON_REST[J[c]]
            d_m = rig.rest[rig.index(bc)] - rig.rest[rig.index(b)]
            out[b] = quat.between(d_c, d_m)
    for c, src in _INHERIT.items():
        out[CANONICAL_TO_BONE[c]] = out.get(CANONICAL_TO_BONE[src], quat.IDENTITY)
    for b in BONE_TO_CANONICAL:
        out.setdefault(b, quat.IDENTITY.copy())
    return out


def _hips_point(rig: Rig) -> np.ndarray:
    """Where the canonical Hips joint sits on the rig at rest (above the thigh pivots)."""
    s = rig.leg_length() / CANONICAL_LEG
    mid = 0.5 * (rig.rest[rig.index("左足")] + rig.rest[rig.index("右足")])
    return mid + s * (_CANON_REST[J["Hips"]] - 0.5 * (_CANON_REST[J["LeftUpLeg"]] + _CANON_REST[J["RightUpLeg"]]))


@dataclass
class RigPose:
    """Per-frame local pose of a rig, our axes: ``rot (F, B, 4)`` xyzw, ``trans (F, B, 3)`` metres."""

    rig: Rig
    rot: np.ndarray
    trans: np.ndarray
    fps: float

    @property
    def n_frames(self) -> int:
        return self.rot.shape[0]


def canonical_to_rig(motion, rig: Rig) -> RigPose:
    """The local pose on ``rig`` that points every mapped bone where the canonical motion's bones point.

    Unmapped bones keep their rest (identity); センター carries the travel, scaled
    by the ratio of leg lengths, with the offset of the 下半身 pivot from the hips
    point taken into account so the hips land exactly where the (scaled) canonical hips are.
    """
    from engine.motion.skeleton import forward_kinematics

    F = motion.n_frames
    pos_c, rot_c = forward_kinematics(motion.skeleton, motion.root_pos, motion.local_rot)
    A = rest_corrections(rig)
    B = rig.n_bones
    world = np.empty((F, B, 4))
    for j, name in enumerate(rig.names):
        p = rig.parents[j]
        c = BONE_TO_CANONICAL.get(name)
        if c is not None:
            world[:, j] = quat.mul(rot_c[:, J[c]], quat.conj(A[name]))
        elif p >= 0:
            world[:, j] = world[:, p]
        else:
            world[:, j] = quat.IDENTITY
    local = np.empty_like(world)
    for j in range(B):
        p = rig.parents[j]
        local[:, j] = world[:, j] if p < 0 else quat.mul(quat.conj(world[:, p]), world[:, j])
    local = quat.make_continuous(quat.normalize(local), axis=0)
    trans = np.zeros((F, B, 3))
    s = rig.leg_length() / CANONICAL_LEG
    K = rig.rest[rig.index(LOWER)]
    H = _hips_point(rig)
    hips_world = s * pos_c[:, J["Hips"]]
    center = hips_world - quat.apply(rot_c[:, J["Hips"]], H - K) - K
    trans[:, rig.index(CENTER)] = center
    return RigPose(rig=rig, rot=local, trans=trans, fps=motion.fps)


def rig_fk(pose: RigPose, rot=None):
    """World positions ``(F, B, 3)`` and rotations ``(F, B, 4)`` of the rig, honouring grants."""
    from engine.motion.skeleton import forward_kinematics

    rig = pose.rig
    rot = apply_grants(rig, pose.rot if rot is None else rot)
    F, B = rot.shape[:2]
    # One virtual origin above every root of the rig (a model may have several), so one FK call does all.
    parents = np.concatenate([[-1], np.where(rig.parents < 0, 0, rig.parents + 1)])
    offsets = np.concatenate([np.zeros((1, 3)), rig.offsets()])
    sk = Skeleton(names=("origin",) + tuple(rig.names), parents=parents, offsets=offsets)
    local_pos = np.concatenate([np.zeros((F, 1, 3)), offsets[None, 1:] + pose.trans], axis=1)
    local_rot = np.concatenate([np.tile(quat.IDENTITY, (F, 1, 1)), rot], axis=1)
    pos, wrot = forward_kinematics(sk, np.zeros((F, 3)), local_rot, local_pos=local_pos)
    return pos[:, 1:], wrot[:, 1:]


def apply_grants(rig: Rig, rot):
    """Rotations ``(F, B, 4)`` with each granted bone's share of its source bone's rotation added."""
    if not rig.grants:
        return rot
    rot = rot.copy()
    for j, (src, ratio) in rig.grants.items():
        rot[:, j] = quat.mul(rot[:, j], _power(rot[:, src], ratio))
    return rot


def _power(q, t):
    """``q`` raised to ``t`` (a fraction of its rotation; negative turns back)."""
    q = np.where(q[..., 3:4] < 0, -q, q)
    ang = 2.0 * np.arccos(np.clip(q[..., 3], -1.0, 1.0))
    s = np.sin(ang / 2.0)
    axis = np.where((s > 1e-9)[..., None], q[..., :3] / np.where(s > 1e-9, s, 1.0)[..., None], 0.0)
    h = ang * t / 2.0
    return np.concatenate([axis * np.sin(h)[..., None], np.cos(h)[..., None]], axis=-1)


# ---------------------------------------------------------------------------
# Leg IK
# ---------------------------------------------------------------------------
def solve_leg_ik(pose: RigPose, leg_on: dict, toe_on: dict) -> RigPose:
    """``pose`` with 足 and ひざ turned so each ankle reaches its 足ＩＫ, and 足首 so the toe
    points at つま先ＩＫ, on the frames where ``leg_on[side]`` / ``toe_on[side]`` ``(F,) bool`` hold.

    Sides are "左" and "右"; a side missing from ``leg_on`` is left as it is (FK).
    """
    rig = pose.rig
    rot = pose.rot.copy()
    pos, wrot = rig_fk(pose, rot)
    X = np.array([1.0, 0.0, 0.0])
    for s, _ in SIDES:
        ik_on = leg_on.get(s)
        if ik_on is None or not ik_on.any():
            continue
        hip, knee, ankle, toe_b = (rig.index(f"{s}{b}") for b in ("足", "ひざ", "足首", "つま先"))
        ik, tik = rig.index(leg_ik_name(s)), rig.index(toe_ik_name(s))
        if ik is None:
            continue
        a = np.linalg.norm(rig.rest[knee] - rig.rest[hip])
        b = np.linalg.norm(rig.rest[ankle] - rig.rest[knee])
        H, T = pos[:, hip], pos[:, ik]
        d_vec = T - H
        d = np.linalg.norm(d_vec, axis=-1)
        u = d_vec / np.maximum(d, 1e-12)[:, None]
        d = np.clip(d, abs(a - b) + 1e-6, a + b - 1e-6)
        # The knee bends in the plane of the keyed (FK) knee, so a file whose FK legs already
        # reach their IK targets comes back exactly; a straight FK leg bends about its thigh's X axis.
        fk_line = pos[:, ankle] - H
        fk_line /= np.maximum(np.linalg.norm(fk_line, axis=-1, keepdims=True), 1e-12)
        pole = pos[:, knee] - H  # where the FK knee bends, off its own hip-ankle line
        pole -= np.sum(pole * fk_line, axis=-1, keepdims=True) * fk_line
        straight = np.linalg.norm(pole, axis=-1) < 1e-3 * a
        pole -= np.sum(pole * u, axis=-1, keepdims=True) * u
        straight |= np.linalg.norm(pole, axis=-1) < 1e-3 * a
        hinge = quat.apply(wrot[:, hip], X)
        f_hinge = np.cross(u, hinge)
        f_hinge -= np.sum(f_hinge * u, axis=-1, keepdims=True) * u
        f = np.where(straight[:, None], f_hinge, pole)
        f /= np.maximum(np.linalg.norm(f, axis=-1, keepdims=True), 1e-12)
        cos_h = (a * a + d * d - b * b) / (2 * a * d)
        K = H + a * (cos_h[:, None] * u + np.sqrt(np.clip(1 - cos_h ** 2, 0, 1))[:, None] * f)
        A = H + d[:, None] * u
        # Each bone turned by the least rotation from its FK direction, so twists stay as keyed.
        R_thigh = quat.mul(quat.between(pos[:, knee] - H, K - H), wrot[:, hip])
        R_shin = quat.mul(quat.between(pos[:, ankle] - pos[:, knee], A - K), wrot[:, knee])
        R_par = wrot[:, rig.parents[hip]]
        new_hip = quat.mul(quat.conj(R_par), R_thigh)
        new_knee = quat.mul(quat.conj(R_thigh), R_shin)
        m = ik_on[:, None]
        rot[:, hip] = np.where(m, new_hip, rot[:, hip])
        rot[:, knee] = np.where(m, new_knee, rot[:, knee])
        t_on = toe_on.get(s)
        if t_on is not None and t_on.any() and tik is not None and toe_b is not None:
            m = (ik_on & t_on)[:, None]
            R_ankle_fk = quat.mul(R_shin, rot[:, ankle])
            lateral = quat.apply(R_ankle_fk, X)
            R_ankle = _two_vector_rotation(rig.rest[toe_b] - rig.rest[ankle], X, pos[:, tik] - A, lateral)
            rot[:, ankle] = np.where(m, quat.mul(quat.conj(R_shin), R_ankle), rot[:, ankle])
    out = RigPose(rig=rig, rot=quat.normalize(rot), trans=pose.trans, fps=pose.fps)
    return out


def _two_vector_rotation(rest_primary, rest_secondary, primary, secondary):
    """World rotations ``(F, 4)`` taking the rest (primary, secondary) frame to the given one."""
    def frame(p, s):
        p = np.broadcast_to(np.asarray(p, float), np.broadcast_shapes(np.shape(p), np.shape(s)))
        e1 = p / np.maximum(np.linalg.norm(p, axis=-1, keepdims=True), 1e-12)
        s = s - np.sum(s * e1, axis=-1, keepdims=True) * e1
        e2 = s / np.maximum(np.linalg.norm(s, axis=-1, keepdims=True), 1e-12)
        return np.stack([e1, e2, np.cross(e1, e2)], axis=-1)

    rest = frame(np.asarray(rest_primary, float)[None], np.asarray(rest_secondary, float)[None])
    world = frame(primary, np.broadcast_to(secondary, np.shape(primary)))
    return quat.normalize(quat.from_matrix(world @ np.swapaxes(rest, -1, -2)))


# ---------------------------------------------------------------------------
# Rig -> canonical
# ---------------------------------------------------------------------------
def rig_to_canonical(rig: Rig, pos, wrot, fps: float):
    """The canonical ``Motion`` whose bones point where the rig's do: the exact inverse of
    :func:`canonical_to_rig` (``R_canon[c] = R_mmd[j] · A_j``).

    ``pos (F, B, 3)``, ``wrot (F, B, 4)``: the rig's world poses (:func:`rig_fk`).
    全ての親, センター, グルーブ and 腰 are folded into the hips and spine, twist
    bones (捩) into the elbows and wrists: their rotations are in the world poses.
    Lengths are scaled by our leg length over the rig's, so a model's travel
    becomes the canonical figure's.
    """
    from engine.motion.skeleton import Motion

    A = rest_corrections(rig)
    F = pos.shape[0]
    world = np.empty((F, CANONICAL.n_joints, 4))
    for c, j in J.items():
        b = CANONICAL_TO_BONE[c]
        world[:, j] = quat.mul(wrot[:, rig.index(b)], A[b])
    local = world.copy()
    for j in range(1, CANONICAL.n_joints):
        local[:, j] = quat.mul(quat.conj(world[:, CANONICAL.parents[j]]), world[:, j])
    lower = rig.index(LOWER)
    K, H = rig.rest[lower], _hips_point(rig)
    hips = pos[:, lower] + quat.apply(wrot[:, lower], H - K)
    root = hips * (CANONICAL_LEG / rig.leg_length())
    return Motion(skeleton=CANONICAL, root_pos=root, local_rot=quat.make_continuous(quat.normalize(local), axis=0),
                  fps=fps)
