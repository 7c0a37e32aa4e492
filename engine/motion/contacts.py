"""Feet on the floor: foot contacts, two-bone leg IK, foot locking and the floor plane.

- :func:`foot_contacts` finds, per frame and foot, whether the foot is planted:
  its heel (the ankle joint) or its toe is *low* (within ``CONTACT_ON_HEIGHT`` of
  its own rest height above the floor y = 0) and *slow* (horizontal speed below
  ``CONTACT_ON_SPEED``); once planted it stays so until both heel and toe are
  high or fast (``CONTACT_OFF_*``, hysteresis), and contacts shorter than
  ``MIN_CONTACT_S`` are dropped. :func:`take_contacts` caches them per take in
  the library (``store_array``), keyed by the take's content.
- :func:`lock_feet` runs after time warping and joins: each contact interval of
  a foot holds the foot where it was at the interval's first frame (horizontal
  position and heading, the twist about +Y; the heel may still rise and the foot
  pitch), blended in over ``BLEND_S`` and out over at least that (longer when the
  held foot stands far from the motion's at the contact's end, so that letting go
  stays within ``RELEASE_JERK``); then no foot point (ankle, toe) goes below its
  rest height. The legs reach by analytic two-bone IK (:func:`two_bone_ik`): hip and
  knee turn, the foot keeps the world orientation asked for.

Canonical motion in, metres, Y up. The engine's one FK
(``skeleton.forward_kinematics``) is used throughout.
"""
from __future__ import annotations

import numpy as np

from engine.motion import quat
from engine.signal1d import gaussian_smooth, smootherstep
from engine.motion.skeleton import CANONICAL, J, Motion, forward_kinematics

CONTACT_ON_HEIGHT = 0.06  # m above the point's rest height
CONTACT_OFF_HEIGHT = 0.09
CONTACT_ON_SPEED = 0.6  # m/s, horizontal
CONTACT_OFF_SPEED = 1.5
MIN_CONTACT_S = 0.06
SPEED_SMOOTH_S = 0.02  # Gaussian sigma on positions before the speed is taken
BLEND_S = 0.1  # ramp into and out of a lock, seconds
RELEASE_JERK = 4000.0  # m/s³: a ramp out lets go of the held offset no faster than this
MERGE_GAP = 2  # frames: contacts this close are one
SOFT_REACH = 0.97  # share of the leg's length beyond which IK eases toward full extension
SPAN_MAX = 0.12  # m: a contact across a join whose two sides stand farther apart is two contacts
LIFT_M = 0.02  # m: a foot whose heel and toe are both this far above their standing height is in the air
HOLD_REACH = SPAN_MAX  # m: a held ankle is let go of before the motion's is farther than this
HOLD_GROW_S = 0.05  # a contact is held at most this much longer on each side (the beats move with the feet)
STRAIGHT_SIN, STRAIGHT_SPAN = 0.05, 0.15  # sine of the knee's bend: below, a leg bends where its knee points
HEEL_UP_FROM, HEEL_UP_SPAN = 0.01, 0.03  # heel this far up (m): the toe is the planted point
CONTACTS_VERSION = 2  # part of the cache key: bump when the detector changes

SIDES = ("Left", "Right")
_REST = CANONICAL.rest_positions()
_FLOOR_Y = _REST[:, 1].min() - 0.02  # canonical toe joint stands 2 cm above the floor
ANKLE_REST_Y = float(_REST[J["LeftFoot"], 1] - _FLOOR_Y)  # 0.07
TOE_REST_Y = float(_REST[J["LeftToeBase"], 1] - _FLOOR_Y)  # 0.02
TOE_OFFSET = CANONICAL.offsets[J["LeftToeBase"]]  # toe joint in the foot's frame (same both sides)


def _leg(side):
    return J[f"{side}UpLeg"], J[f"{side}Leg"], J[f"{side}Foot"], J[f"{side}ToeBase"]


def _hysteresis(on: np.ndarray, off: np.ndarray) -> np.ndarray:
    """State per frame: enters where ``on``, leaves where ``off`` (on wins when both)."""
    out = np.zeros(len(on), dtype=bool)
    state = False
    for f in range(len(on)):
        if on[f]:
            state = True
        elif off[f]:
            state = False
        out[f] = state
    return out


def intervals(flags: np.ndarray) -> list[tuple[int, int]]:
    """``[(start, stop_exclusive), ...]`` of the runs of True in a bool array."""
    starts, stops = run_bounds(flags)
    return list(zip(starts.tolist(), stops.tolist()))


def run_bounds(flags: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The runs of True in a bool array as int arrays ``(starts, stops_exclusive)``."""
    f = np.concatenate([[False], np.asarray(flags, dtype=bool), [False]])
    d = np.diff(f.astype(np.int8))
    return np.nonzero(d == 1)[0], np.nonzero(d == -1)[0]


def foot_contacts(motion: Motion, positions=None) -> np.ndarray:
    """``(F, 2)`` bool: left and right foot planted, per frame (see the module doc)."""
    pos = motion.world_positions() if positions is None else positions
    return planted_feet(pos, float(motion.fps))


def planted_feet(pos: np.ndarray, fps: float) -> np.ndarray:
    """:func:`foot_contacts` of canonical world positions ``(F, J, 3)`` metres at ``fps``."""
    F = pos.shape[0]
    out = np.zeros((F, 2), dtype=bool)
    if F < 2:
        return out
    sm = gaussian_smooth(pos, SPEED_SMOOTH_S * fps, axis=0) if SPEED_SMOOTH_S * fps > 0.3 else pos
    min_len = max(1, int(round(MIN_CONTACT_S * fps)))
    for k, side in enumerate(SIDES):
        _, _, ankle, toe = _leg(side)
        h_heel = pos[:, ankle, 1] - ANKLE_REST_Y
        h_toe = pos[:, toe, 1] - TOE_REST_Y
        v_heel = np.linalg.norm(np.gradient(sm[:, ankle][:, [0, 2]], axis=0), axis=-1) * fps
        v_toe = np.linalg.norm(np.gradient(sm[:, toe][:, [0, 2]], axis=0), axis=-1) * fps
        on = ((h_heel < CONTACT_ON_HEIGHT) & (v_heel < CONTACT_ON_SPEED)) | (
            (h_toe < CONTACT_ON_HEIGHT) & (v_toe < CONTACT_ON_SPEED))
        off = ((h_heel > CONTACT_OFF_HEIGHT) | (v_heel > CONTACT_OFF_SPEED)) & (
            (h_toe > CONTACT_OFF_HEIGHT) | (v_toe > CONTACT_OFF_SPEED))
        c = _hysteresis(on, off)
        for a, b in intervals(c):
            if b - a < min_len:
                c[a:b] = False
        out[:, k] = c
    return out


def _settings_key() -> str:
    """The detector's version and thresholds, so a cached result never outlives them."""
    vals = (CONTACTS_VERSION, CONTACT_ON_HEIGHT, CONTACT_OFF_HEIGHT, CONTACT_ON_SPEED, CONTACT_OFF_SPEED,
            MIN_CONTACT_S, SPEED_SMOOTH_S)
    return "v" + "-".join(f"{v:g}" for v in vals)


def take_contacts(library, take_id: int, mirrored: bool = False) -> np.ndarray:
    """Contacts ``(F, 2)`` of a library take (left/right swapped for its mirror), computed
    once from the stored take motion and kept in the library's array table."""
    info = library.take(take_id) if hasattr(library, "take") else None
    key = f"{getattr(info, 'sha256', take_id)}-{getattr(info, 'n_frames', '')}-{_settings_key()}"
    c = None
    if hasattr(library, "load_array"):
        try:
            c = library.load_array("foot_contacts", key)
        except Exception:  # a cache, never a reason to fail
            c = None
    if c is None:
        c = foot_contacts(library.take_motion(take_id)).astype(np.uint8)
        if hasattr(library, "store_array"):
            try:
                library.store_array("foot_contacts", key, c)
            except Exception:
                pass
    c = np.asarray(c, dtype=bool)
    return c[:, ::-1].copy() if mirrored else c


def _norm(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 1e-12, n, 1.0), n[..., 0]


def _axis_angle(axis, angle):
    h = 0.5 * np.asarray(angle)[..., None]
    return np.concatenate([axis * np.sin(h), np.cos(h)], axis=-1)


def two_bone_ik(local_rot: np.ndarray, world_rot: np.ndarray, pos: np.ndarray, side: str, target: np.ndarray,
                foot_world: np.ndarray | None = None) -> None:
    """Turn hip and knee of one leg so its ankle reaches ``target (N, 3)``; in place on ``local_rot (N, J, 4)``.

    ``world_rot``/``pos`` ``(N, J, ...)``: the frames' FK before the change. The
    knee stays in its bend plane (the leg's own, or the knee's forward axis when
    the leg is straight); a target out of reach is approached along the line
    from the hip. ``foot_world (N, 4)``: the foot's world rotation to keep
    (default: the one it had).
    """
    hip, knee, ankle, _ = _leg(side)
    parent = CANONICAL.parents[hip]
    if foot_world is None:
        foot_world = world_rot[:, ankle]
    idx = np.nonzero(_bend_leg(local_rot, world_rot, pos, side, target, foot_world))[0]
    if len(idx):  # bent where the knee points, off the plane it was turned in: once more, from there
        sub = local_rot[idx]
        wr, p = world_rot[idx].copy(), pos[idx].copy()
        wr[:, hip] = quat.mul(world_rot[idx, parent], sub[:, hip])
        wr[:, knee] = quat.mul(wr[:, hip], sub[:, knee])
        p[:, knee] = p[:, hip] + quat.apply(wr[:, hip], CANONICAL.offsets[knee])
        p[:, ankle] = p[:, knee] + quat.apply(wr[:, knee], CANONICAL.offsets[ankle])
        _bend_leg(sub, wr, p, side, target[idx], foot_world[idx])
        local_rot[idx] = sub


def _bend_leg(local_rot, world_rot, pos, side, target, foot_world) -> np.ndarray:
    """One pass of :func:`two_bone_ik`, in place; returns ``(N,)`` bool: the frames whose leg was
    nearly straight and was bent (partly) where its knee points, not exactly in its own plane."""
    hip, knee, ankle, _ = _leg(side)
    parent = CANONICAL.parents[hip]
    a, b, c = pos[:, hip], pos[:, knee], pos[:, ankle]
    a_gr, b_gr = world_rot[:, hip], world_rot[:, knee]
    lab = np.linalg.norm(b - a, axis=-1)
    lcb = np.linalg.norm(c - b, axis=-1)
    _, lat = _norm(target - a)
    # Soft reach: beyond SOFT_REACH of the leg's length the distance is eased toward
    # full extension instead of clipped, so a target just out of reach does not snap the knee.
    full = (lab + lcb) * 0.9995
    soft = (lab + lcb) * SOFT_REACH
    over = np.maximum(lat - soft, 0.0)
    lat = np.where(lat > soft, soft + (full - soft) * (1.0 - np.exp(-over / np.maximum(full - soft, 1e-9))), lat)
    lat = np.maximum(lat, np.abs(lab - lcb) + 1e-4)
    ca, _ = _norm(c - a)
    ba, _ = _norm(b - a)
    ta, _ = _norm(target - a)
    ac_ab_0 = np.arccos(np.clip(np.sum(ca * ba, -1), -1, 1))
    ab_n, _ = _norm(a - b)
    cb_n, _ = _norm(c - b)
    ba_bc_0 = np.arccos(np.clip(np.sum(ab_n * cb_n, -1), -1, 1))
    ac_ab_1 = np.arccos(np.clip((lcb ** 2 - lab ** 2 - lat ** 2) / (-2 * lab * lat), -1, 1))
    ba_bc_1 = np.arccos(np.clip((lat ** 2 - lab ** 2 - lcb ** 2) / (-2 * lab * lcb), -1, 1))
    bend, bn = _norm(np.cross(c - a, b - a))
    fwd = quat.apply(b_gr, np.array([0.0, 0.0, 1.0]))
    alt, _ = _norm(np.cross(c - a, fwd))
    # A leg nearly straight bends where its knee points (the knee's +Z, calibrated on the take's
    # bent frames), not in the plane of its few degrees of bend, which turns about freely from frame
    # to frame: a leg the lock bends far from such a pose would swing its knee across (measured: 23 cm
    # in one frame at 50 fps, 68,000 m/s³ at a join). Blended in between, so the plane never jumps.
    sin_bend = bn / np.maximum(np.linalg.norm(c - a, axis=-1) * lab, 1e-9)
    s = smootherstep((sin_bend - STRAIGHT_SIN) / STRAIGHT_SPAN)[:, None]
    axis0, an = _norm(s * bend + (1 - s) * alt)
    axis0 = np.where((an > 1e-6)[:, None] & (bn > 1e-4)[:, None], axis0, alt)
    r0 = _axis_angle(quat.apply(quat.conj(a_gr), axis0), ac_ab_1 - ac_ab_0)
    r1 = _axis_angle(quat.apply(quat.conj(b_gr), axis0), ba_bc_1 - ba_bc_0)
    hip_local = quat.mul(local_rot[:, hip], r0)
    knee_local = quat.normalize(quat.mul(local_rot[:, knee], r1))
    # Bent to the right length; now turn the whole leg about the hip onto the target.
    hip_world = quat.mul(world_rot[:, parent], hip_local)
    knee_world = quat.mul(hip_world, knee_local)
    c1 = a + quat.apply(hip_world, CANONICAL.offsets[knee]) + quat.apply(knee_world, CANONICAL.offsets[ankle])
    hip_world = quat.mul(quat.between(c1 - a, target - a), hip_world)
    local_rot[:, hip] = quat.normalize(quat.mul(quat.conj(world_rot[:, parent]), hip_world))
    local_rot[:, knee] = knee_local
    knee_world = quat.mul(hip_world, knee_local)
    local_rot[:, ankle] = quat.normalize(quat.mul(quat.conj(knee_world), foot_world))
    return s[:, 0] < 1.0


def lock_weights(flags: np.ndarray, fps: float, lo: int = 0, hi: int | None = None, release=None, hold=None,
                 take=None):
    """Per frame lock weight (F,), the interval each frame belongs to (-1 none), and the
    intervals ``[(start, stop)]`` of one foot's contacts inside ``[lo, hi)``.

    Inside a contact interval the weight is 1; it ramps to 0 over ``BLEND_S``
    before and after (smootherstep). Between two contacts closer than two ramps
    the ramps meet at weight 0 in the middle of the gap: the foot never jumps
    from one planted place to the next. Contacts with at most ``MERGE_GAP``
    free frames between them are one contact. ``release``: per contact, the
    frames of its ramp out (at least ``BLEND_S``); two ramps that meet share
    the gap in proportion. ``hold``: ``(starts, stops)`` per merged contact, the frames held at
    full weight (each around its contact; see :func:`held_spans`), the contacts themselves if None;
    ``take``: per contact, the frames of its ramp in (at least ``BLEND_S``).
    """
    F = len(flags)
    hi = F if hi is None else hi
    n = max(1, int(round(BLEND_S * fps)))
    w = np.zeros(F)
    owner = np.full(F, -1)
    a, b = _merged_contacts(flags, lo, hi)
    ha, hb = (a, b) if hold is None else (np.asarray(hold[0], dtype=np.int64), np.asarray(hold[1], dtype=np.int64))
    spans = _ramps(ha, hb, n, lo, hi, release, take)
    if len(a):  # every contact's frames at once
        start, end, out, n = spans
        lens = np.maximum(end - start + 1, 0)
        k = np.repeat(np.arange(len(a)), lens)
        idx = start[k] + np.arange(int(lens.sum())) - np.repeat(np.cumsum(lens) - lens, lens)
        up = np.where(start[k] < ha[k], smootherstep((idx - start[k]) / n[k]), 1.0)
        down = np.where(end[k] >= hb[k], smootherstep((end[k] - idx) / out[k]), 1.0)
        _, first_from_end = np.unique(idx[::-1], return_index=True)
        last = len(idx) - 1 - first_from_end  # where two contacts meet, the later one's frame
        w[idx[last]] = np.minimum(up, down)[last]
        owner[idx[last]] = k[last]
    return w, owner, list(zip(a.tolist(), b.tolist()))


def _merged_contacts(flags, lo: int, hi: int):
    """The contacts' ``(starts, stops)`` (int arrays): the runs of True in ``flags`` cut to
    ``[lo, hi)``, those with at most ``MERGE_GAP`` free frames between them one contact."""
    starts, stops = run_bounds(flags)
    a, b = np.maximum(starts, lo), np.minimum(stops, hi)
    keep = b > a
    a, b = a[keep], b[keep]
    first = np.ones(len(a), dtype=bool)  # each merged contact's first run
    first[1:] = a[1:] - b[:-1] > MERGE_GAP
    last = np.append(first[1:], True)[:len(a)]  # each merged contact's last run
    return a[first], b[last]


def _ramps(a, b, n: int, lo: int, hi: int, release=None, take=None):
    """Each contact's lock ``(start, end, out, into)`` (int arrays): ``into`` frames of ramp before it
    (its ``take``, at least ``n``) and ``out`` (its ``release``, at least ``n``) after it, or, where
    two contacts are closer than two ramps, both ramps meeting at zero in the gap in proportion
    (reaching into the contacts if need be)."""
    def at_least_n(frames):
        return np.full(len(a), n, dtype=np.int64) if frames is None else \
            np.maximum(n, np.asarray(frames, dtype=np.int64))

    out, into = at_least_n(release), at_least_n(take)
    prev = np.concatenate([[n], out[:-1]]).astype(np.int64)  # the ramp out of the contact before
    into_next = np.append(into[1:], n).astype(np.int64)  # the ramp into the contact after
    before = np.concatenate([[np.iinfo(np.int64).max], a[1:] - b[:-1]])  # free frames before each
    after = np.append(before[1:], np.iinfo(np.int64).max)
    b_prev = np.concatenate([[0], b[:-1]])
    a_next = np.append(a[1:], 0)
    meet_in = before < prev + into + 1
    meet_out = after < out + into_next + 1
    start = np.where(meet_in, b_prev + np.where(meet_in, before, 0) * prev // (prev + into), np.maximum(lo, a - into))
    end = np.where(meet_out, b + np.where(meet_out, a_next - b, 0) * out // (out + into_next),
                   np.minimum(hi - 1, b + out - 1))
    return start.astype(np.int64), end.astype(np.int64), out, into


def _yaw_only(q):
    """The heading part of world rotations ``q (..., 4)``: their twist about +Y.

    The swing-twist twist (the quaternion's projection on the Y axis) turns
    smoothly with the foot through any pitch. The heading of the foot's forward
    axis (``quat.yaw_about_y``) does not: as the toe points straight down, as in
    a lift-off, it flips by up to 180° within a frame, and with it the held
    foot, the toe and the planted point during the lock's ramp out (measured:
    a single toe jerk peak 4.4× the mid-bar reference at a join). The twist is
    undefined only for a foot turned upside down (identity then).
    """
    q = np.asarray(q, dtype=np.float64)
    t = np.zeros_like(q)
    t[..., 1], t[..., 3] = q[..., 1], q[..., 3]
    n = np.linalg.norm(t, axis=-1, keepdims=True)
    return np.where(n > 1e-9, t / np.where(n > 1e-9, n, 1.0), quat.IDENTITY)


def _split_far_joins(flags, ankle_pos, joins, fps):
    """Clear a short gap at each join inside a contact whose foot stands more than
    ``SPAN_MAX`` from where it was planted once the join has settled (the next
    piece stands elsewhere): the foot then steps there over the two ramps
    instead of dragging the leg for the rest of the contact."""
    g = max(1, int(round(BLEND_S * fps)))
    for a, b in intervals(flags):
        for j in joins:
            if a <= j < b:  # a contact starting at the join too
                after = ankle_pos[min(j + g, b - 1), [0, 2]]
                if np.linalg.norm(after - ankle_pos[a, [0, 2]]) > SPAN_MAX:
                    flags[max(a, j - g):min(b, j + g)] = False
    return flags


def _held_foot(wrot, ankle, a, frames):
    """World foot rotations at ``frames`` with the heading held at frame ``a``'s (pitch and roll the take's);
    ``a`` is one frame or one per frame of ``frames`` (each frame's contact start)."""
    src = wrot[frames, ankle]
    return quat.mul(quat.mul(_yaw_only(wrot[a, ankle]), quat.conj(_yaw_only(src))), src)


def _planted(pos, foot_world, ankle, toe, a, frames):
    """Ankle XZ ``(n, 2)`` at ``frames`` of a contact planted at frame ``a`` (one, or one per frame),
    for the foot turned ``foot_world (n, 4)``: the heel stays put while it is down, the toe (the
    foot pivoting on it) as the heel rises."""
    heel_up = smootherstep((pos[frames, ankle, 1] - ANKLE_REST_Y - HEEL_UP_FROM) / HEEL_UP_SPAN)[:, None]
    on_toe = pos[a, toe][..., [0, 2]] - quat.apply(foot_world, TOE_OFFSET)[:, [0, 2]]
    return (1 - heel_up) * pos[a, ankle][..., [0, 2]] + heel_up * on_toe


def _jerk_frames(d, fps) -> np.ndarray:
    """Frames a smootherstep needs to move ``d`` metres (peak third derivative 60·d/T³) within
    ``RELEASE_JERK``."""
    return np.ceil((60.0 * np.asarray(d) / RELEASE_JERK) ** (1.0 / 3.0) * fps).astype(np.int64)


def _release_frames(pos, wrot, ankle, toe, a, f, fps) -> np.ndarray:
    """Frames of each contact's ramp out ``(len(a),)``: long enough that letting go of ``d``,
    the ankle held since frame ``a`` away from the motion's at ``f``, the last frame held at full
    weight, over a smootherstep stays within ``RELEASE_JERK`` (:func:`_jerk_frames`). All
    contacts at once; :func:`_take_frames` is the same for a ramp in."""
    if not len(a):
        return np.zeros(0, dtype=np.int64)
    held = _planted(pos, _held_foot(wrot, ankle, a, f), ankle, toe, a, f)
    return _jerk_frames(np.linalg.norm(held - pos[f, ankle][:, [0, 2]], axis=-1), fps)


def _take_frames(pos, wrot, ankle, toe, a, first, fps) -> np.ndarray:
    """Frames of each contact's ramp in: long enough that taking hold of the ankle planted at
    ``a`` from the motion's at ``first - 1``, the frame before the first held at full weight,
    stays within ``RELEASE_JERK``."""
    if not len(a):
        return np.zeros(0, dtype=np.int64)
    f = np.maximum(first - 1, 0)
    held = _planted(pos, _held_foot(wrot, ankle, a, f), ankle, toe, a, f)
    return _jerk_frames(np.linalg.norm(held - pos[f, ankle][:, [0, 2]], axis=-1), fps)


def held_spans(pos, wrot, ankle, toe, a, b, lo: int, hi: int, fps: float):
    """The frames each contact ``[a, b)`` holds its foot at full weight, ``(starts, stops)`` int
    arrays: the contact grown on each side by the frames its foot is still on the floor before it
    goes up in the air, at most ``HOLD_GROW_S``, so that the lock's ramps run in the air rather
    than with the foot sliding along the floor.

    On the floor: the heel (ankle) or the toe within ``LIFT_M`` of its lowest height in the
    contact: each take's own standing height, whatever height its skeleton's foot joints stand
    at. A side grows only if the foot is in the air before the neighbouring contact and before
    the held ankle lies ``HOLD_REACH`` from the motion's; a foot that slides to its next place
    keeps its contacts as they were, their ramps meeting in the gap.
    """
    grow = int(np.ceil(HOLD_GROW_S * fps - 1e-9))
    a, b = np.asarray(a, dtype=np.int64), np.asarray(b, dtype=np.int64)
    lows = np.array([[pos[a[k]:b[k], ankle, 1].min(), pos[a[k]:b[k], toe, 1].min()] for k in range(len(a))])
    lows = lows.reshape(-1, 2)
    nxt = np.append(a[1:], hi).astype(np.int64)
    hb = b + _grown(pos, wrot, ankle, toe, a, b, nxt - b, 1, lows, grow)
    prev = np.concatenate([[lo], hb[:-1]]).astype(np.int64)  # walking back to the last one's held end
    ha = a - _grown(pos, wrot, ankle, toe, a, a - 1, a - prev, -1, lows, grow)
    return ha, hb


def _grown(pos, wrot, ankle, toe, a, first, length, sign, lows, grow) -> np.ndarray:
    """How many frames each contact planted at ``a (K,)`` is held longer on one side (:func:`held_spans`):
    walking from frame ``first`` by ``sign`` over ``length`` free frames, to the first that is not on
    the floor near the held ankle, if the foot is up in the air there (at most ``grow``). Asked of
    every contact at once over the first ``grow + 1`` frames, where nearly every walk ends; a walk
    that goes on past them (the foot on the floor and near all along) is walked whole on its own."""
    k = len(a)
    out = np.zeros(k, dtype=np.int64)
    if not k:
        return out
    length = np.maximum(np.asarray(length, dtype=np.int64), 0)
    window = min(grow + 1, int(length.max()))
    if window <= 0:
        return out
    steps = np.arange(window)
    valid = steps[None, :] < length[:, None]
    rows, cols = np.nonzero(valid)
    frames = first[rows] + sign * cols
    ok, floor = _on_floor_near(pos, wrot, ankle, toe, a[rows], frames, lows[rows])
    fail = np.zeros((k, window), dtype=bool)
    fail[rows, cols] = ~ok
    on_floor = np.ones((k, window), dtype=bool)
    on_floor[rows, cols] = floor
    hit = fail.any(axis=1)
    at = np.argmax(fail, axis=1)
    up = hit & ~on_floor[np.arange(k), at]
    out[up] = np.minimum(at[up], grow)
    for c in np.nonzero(~hit & (length > window))[0]:  # on the floor and near past the window: walk on
        frames = first[c] + sign * np.arange(length[c])
        ok, floor = _on_floor_near(pos, wrot, ankle, toe, np.full(len(frames), a[c]), frames, lows[[c] * len(frames)])
        stop = np.nonzero(~ok)[0]
        if len(stop) and not floor[stop[0]]:
            out[c] = min(int(stop[0]), grow)
    return out


def _on_floor_near(pos, wrot, ankle, toe, a, frames, lows):
    """Per frame: whether the foot is on the floor (heel or toe within ``LIFT_M`` of its contact's
    standing heights ``lows (n, 2)``) and its ankle held since ``a`` within ``HOLD_REACH`` of the
    motion's; and whether it is on the floor."""
    held = _planted(pos, _held_foot(wrot, ankle, a, frames), ankle, toe, a, frames)
    floor = (pos[frames, ankle, 1] < lows[:, 0] + LIFT_M) | (pos[frames, toe, 1] < lows[:, 1] + LIFT_M)
    near = np.linalg.norm(held - pos[frames, ankle][:, [0, 2]], axis=-1) < HOLD_REACH
    return floor & near, floor


def lock_feet(motion: Motion, contacts: np.ndarray, lo: int = 0, hi: int | None = None, joins=()) -> Motion:
    """Hold planted feet still and keep every foot above the floor (see the module doc).

    ``contacts (F, 2)`` bool per frame and foot (left, right) for ``motion``;
    only frames ``[lo, hi)`` change. ``joins``: frames where two different
    pieces meet; a contact across one stays where it was planted unless the
    next piece's foot stands more than ``SPAN_MAX`` away. Returns a new Motion.
    """
    F = motion.n_frames
    hi = F if hi is None else hi
    root = motion.root_pos.copy()
    rot = motion.local_rot.copy()
    pos, wrot = forward_kinematics(CANONICAL, root, rot)
    for k, side in enumerate(SIDES):
        _, _, ankle, toe = _leg(side)
        flags = _split_far_joins(np.asarray(contacts[:, k], dtype=bool).copy(), pos[:, ankle], joins, motion.fps)
        a, b = _merged_contacts(flags, lo, hi)
        hold = held_spans(pos, wrot, ankle, toe, a, b, lo, hi, motion.fps)
        release = _release_frames(pos, wrot, ankle, toe, a, hold[1] - 1, motion.fps)
        take = _take_frames(pos, wrot, ankle, toe, a, hold[0], motion.fps)
        w, owner, ivs = lock_weights(flags, motion.fps, lo, hi, release, hold, take)
        target = pos[:, ankle].copy()
        foot_world = wrot[:, ankle].copy()
        # Every frame a contact owns at once, each held at its own contact's first frame.
        sel = np.nonzero(owner >= 0)[0]
        if len(sel):
            a = np.array([iv[0] for iv in ivs], dtype=np.int64)[owner[sel]]
            ww = w[sel]
            foot_world[sel] = quat.slerp(wrot[sel, ankle], _held_foot(wrot, ankle, a, sel), ww)
            planted = _planted(pos, foot_world[sel], ankle, toe, a, sel)
            target[sel, 0] = (1 - ww) * pos[sel, ankle, 0] + ww * planted[:, 0]
            target[sel, 2] = (1 - ww) * pos[sel, ankle, 2] + ww * planted[:, 1]
        # The floor: neither the ankle nor the toe below its rest height.
        toe_y = target[:, 1] + quat.apply(foot_world, TOE_OFFSET)[:, 1]
        lift = np.maximum(0.0, np.maximum(ANKLE_REST_Y - target[:, 1], TOE_REST_Y - toe_y))
        target[:, 1] += lift
        moved = np.zeros(F, dtype=bool)
        moved[lo:hi] = (np.linalg.norm(target[lo:hi] - pos[lo:hi, ankle], axis=-1) > 1e-7) | (w[lo:hi] > 0)
        idx = np.nonzero(moved)[0]
        if len(idx):
            sub = rot[idx]
            two_bone_ik(sub, wrot[idx], pos[idx], side, target[idx], foot_world[idx])
            rot[idx] = sub
    return Motion(skeleton=motion.skeleton, root_pos=root, local_rot=rot, fps=motion.fps)
