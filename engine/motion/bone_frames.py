"""The world frame of every canonical bone, from where the source's bones point (SPEC §2).

Step 4 of :mod:`engine.motion.retarget`: every canonical joint gets a world rotation
from a *primary* direction (its bone) and a *secondary* one that fixes the twist,
read off the source rig (:mod:`engine.motion.rig`) or calibrated on the take
(``_calibrated``); then the local rotations (``to_local``, step 5).
"""
from __future__ import annotations

import numpy as np

from engine.motion import quat
from engine.motion.rig import SourceRig
from engine.motion.skeleton import CANONICAL, J

_REST = CANONICAL.rest_positions()
# Fractions of the hips->neck arc at which the canonical Spine and Chest joints sit.
_TORSO_LEN = _REST[J["Neck"]][1] - _REST[J["Hips"]][1]
_T_SPINE = (_REST[J["Spine"]][1] - _REST[J["Hips"]][1]) / _TORSO_LEN
_T_CHEST = (_REST[J["Chest"]][1] - _REST[J["Hips"]][1]) / _TORSO_LEN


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


class BoneFrames:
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


def torso_frames(rig: SourceRig, frames: BoneFrames) -> dict:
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


def arm_frames(rig: SourceRig, frames: BoneFrames, side: str, torso: dict) -> None:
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


def leg_frames(rig: SourceRig, frames: BoneFrames, side: str) -> None:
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


def _foot_frames(rig: SourceRig, frames: BoneFrames, side: str, ankle, shin, sec_s) -> None:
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


def to_local(frames: BoneFrames) -> tuple[np.ndarray, np.ndarray]:
    """World and local quaternions of every canonical joint, ``(qw, ql)`` (F, 21, 4),
    the local ones made continuous over frames."""
    names = CANONICAL.names
    Rw = np.stack([frames.world[n] for n in names], axis=1) @ np.stack([frames.rest[n].T for n in names])  # (F, 21, 3, 3)
    qw = _matrix_to_quat(Rw)
    par = CANONICAL.parents
    ql = qw.copy()
    ql[:, 1:] = quat.mul(quat.conj(qw[:, par[1:]]), qw[:, 1:])
    return qw, _continuous(ql)
