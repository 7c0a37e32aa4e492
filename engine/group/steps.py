"""Steps while travelling: a placed dancer's planted feet stay put and step after the body.

Placing a dance on a travelling spot carries the whole body along the path, planted feet too,
so they slide (the foot-skating ratio during travel was 0.8-0.9 against the source takes' 0.36).
:func:`step_during_travel` walks the feet instead, over each travel's frames: a foot the dance
has planted (:func:`engine.motion.contacts.planted_feet` of the dance in its own frame), or has
near its floor, is held where it stood — on its ball: the toe joint stays, the heel turns about
it as the dance turns the foot; once the carried foot is ``STRIDE_M`` away from it — or the
leg, from the hip joint, would have to straighten past ``REACH_SHARE`` of its length to hold it
by the time the step lifts it (at speed: a run's short stance), or the dance lifts it, or the
travel is about to end — it steps, over ``STEP_S``, to half a stride ahead of where the carried
foot will be when the step ends, within the leg's reach there (the last step: onto it), lifted by
a half sine of ``LIFT_M`` and moved across by smootherstep only between its first and last
``STEP_FLAT`` (a foot near the floor does not slide), and stays where it landed. A held foot
the dance lifts steps so too, onto where the carried foot is when the dance sets it down again
(no sooner than a step). A foot the dance has in the air is otherwise left as it is. The legs reach by the engine's two-bone IK
(:func:`engine.motion.contacts.two_bone_ik`), the foot keeping its world rotation; each step
ends on the carried foot, so the last frame of a travel is the placed dance's own.
"""
from __future__ import annotations

import numpy as np

from engine.dance.compose import frame_ceil
from engine.motion import contacts, quat
from engine.motion.skeleton import CANONICAL, J, Motion, forward_kinematics

STRIDE_M = 0.25  # a held foot steps once the body has carried it this far
STEP_S = 0.22  # one step's duration
LIFT_M = 0.12  # a step's height at its middle
STEP_FLAT = 0.2  # the share of a step at each end in which the foot only rises or sinks
LAND_M = 0.02  # a held foot this close to the carried one needs no last step
DIP_M = 0.03  # the hips lower this much while travelling: a straight leg reaches ±0.2 m
DIP_RAMP_S = 0.2
REACH_SHARE = 0.99  # a held ankle stays within this share of the leg's length from the hip joint (the
# IK eases past 0.97 and misses by 4 mm here; beyond it the held foot drags with the body)
LEG_M = float(np.linalg.norm(CANONICAL.offsets[J["LeftLeg"]]) + np.linalg.norm(CANONICAL.offsets[J["LeftFoot"]]))
LOW_M = 0.05  # a foot this near its rest height (or its toe this near the dance's floor) is stepped
# whether the dance has it planted or not
FLOOR_PERCENTILE = 1  # a travel's floor: its toes' lowest, glitches aside (as the skating figure's)
NARROW_STRIDES_M = (0.15, 0.08)  # strides tried, legs nearer under the body, before steps are given up
GIVE_BACK_STEPS = (1, 3, 1, 3)  # then the slide given back only around the frames that meet, this many
# steps either side, before the whole travel's steps are; in the first two only to the legs that meet
# when nothing else does, then to the whole body (a leg given back alone still bends to the dipped hips)
LEGS_ONLY = 2
LEG_CAPSULES = {"Left": ("left_thigh", "left_shin"), "Right": ("right_thigh", "right_shin")}  # bodies.CAPSULES'


def travel_windows(travels, dancer: int, fps: float, n_frames: int) -> list[tuple[int, int]]:
    """Frames ``[a, b)`` of each travel of ``dancer`` that moves it (a spot that changes or a bend)."""
    out = []
    for tr in travels:
        moves = tr.changes_spot or tr.bend_m != 0.0
        if tr.dancer == dancer and moves:
            a, b = (int(v) for v in np.clip(frame_ceil(np.array([tr.t0, tr.t1]), fps), 0, n_frames))
            if b > a:
                out.append((a, b))
    return out


def _landing(carried, f: int, n_step: int, b: int, *, ahead: bool, stride: float = STRIDE_M,
             reach=None) -> np.ndarray:
    """Where a step begun at frame ``f`` lands (x, z): the carried foot at the step's end, half a
    stride further along the way it is carried (so the held foot is never more than half a
    stride from under the body) but within the leg's ``reach`` there (:func:`_reach_of`), or
    exactly on it for the travel's last step."""
    end = min(f + n_step, len(carried) - 1)
    land = carried[end, [0, 2]].copy()
    if ahead:
        v = carried[min(end + 1, len(carried) - 1), [0, 2]] - carried[max(end - 1, 0), [0, 2]]
        speed = float(np.hypot(*v))
        if speed > 1e-9:
            land += 0.5 * stride * v / speed
        if reach is not None:
            hip, r = reach[0][end], reach[1][end]
            off = float(np.hypot(*(land - hip)))
            if off > r:
                land = hip + (land - hip) * (r / off)
    return land


def _reach_of(hip: np.ndarray, ankle_y: np.ndarray) -> np.ndarray:
    """How far ``(F,)`` m on the floor from under the hip joint ``hip (F, 3)`` the leg holds its
    ankle at height ``ankle_y (F,)`` without straightening past :data:`REACH_SHARE` of its length."""
    leg = REACH_SHARE * LEG_M
    dy = hip[:, 1] - ankle_y
    return np.sqrt(np.maximum(leg * leg - dy * dy, 0.0))


def _out_of_reach(reach, held, f: int) -> bool:
    if reach is None:
        return False
    f = min(f, len(reach[1]) - 1)
    return float(np.hypot(*(held - reach[0][f]))) > reach[1][f]


def _foot_targets(carried, planted, windows, n_step, stride=STRIDE_M, reach=None):
    """Ankle targets ``(F, 3)`` and the frames they change, for one foot (see the module doc);
    ``reach``: ``(hip (F, 2), metres (F,))``, where on the floor the leg reaches from (the hip
    joint, moved as the target is: by the foot's toe) and how far."""
    flat = int(STEP_FLAT * n_step)  # frames a step's foot stays down before it moves
    target = carried.copy()
    touched = np.zeros(len(carried), dtype=bool)
    for a, b in windows:
        held, step = None, None  # held (x, z); step: (first frame, from (x, z), to (x, z), frames)
        for f in range(a, len(carried)):
            c = carried[f]
            if step is not None:
                s = (f - step[0]) / step[3]
                land = step[2]
                if s < 1.0:
                    h = min(max((s - STEP_FLAT) / (1.0 - 2 * STEP_FLAT), 0.0), 1.0)  # moves only once lifted
                    u = h * h * h * (h * (6 * h - 15) + 10)
                    xz = step[1] + u * (land - step[1])
                    target[f] = [xz[0], c[1] + LIFT_M * np.sin(np.pi * s), xz[1]]
                    touched[f] = True
                    continue
                held, step = land.copy(), None  # landed: it stays where it landed (the last step: on the carried foot)
                if f >= b:
                    break
            if f >= b:
                break
            far = np.inf if held is None else float(np.hypot(*(c[[0, 2]] - held)))
            if not planted[f]:
                if held is not None and far > LAND_M:
                    # It lands where the dance sets it down again, no sooner than a step: carried
                    # in the air at the body's speed, it came down sliding.
                    down = np.nonzero(planted[f:b])[0]
                    n_air = max(n_step, int(down[0]) if len(down) else 0)
                    step = (f, held.copy(), _landing(carried, f, n_air, b, ahead=False), n_air)
                    target[f] = [held[0], c[1], held[1]]
                    touched[f] = True
                else:
                    held = None
                continue
            if held is None:
                held = c[[0, 2]].copy()
                continue
            ending = f >= b - 2 * n_step
            if far > stride or (ending and far > LAND_M) or _out_of_reach(reach, held, f + flat):
                step = (f, held.copy(), _landing(carried, f, n_step, b, ahead=not ending, stride=stride,
                                                 reach=reach), n_step)
            target[f] = [held[0], c[1], held[1]]
            touched[f] = True
    return target, touched


def feet_read(placed: Motion, own: Motion, windows) -> tuple:
    """What :func:`step_during_travel` reads off ``placed`` and ``own`` for the travel ``windows``:
    the placed joints' world positions and the feet to step ``(F, 2)`` (a caller stepping one
    travel again keeps it)."""
    ref = forward_kinematics(CANONICAL, placed.root_pos, placed.local_rot)[0]
    own_pos = own.world_positions()
    planted = contacts.planted_feet(own_pos, placed.fps)
    # A foot near the floor is stepped too, planted or not: carried along low, it would slide.
    # The floor is the dance's own in each travel (its toes' lowest, as the skating figure reads
    # it), at least the rest height: a take standing higher has its feet low higher up.
    toe_floor = np.full(placed.n_frames, contacts.TOE_REST_Y)
    toes = [J[f"{side}ToeBase"] for side in contacts.SIDES]
    for a, b in windows:
        toe_floor[a:b] = max(contacts.TOE_REST_Y, float(np.percentile(own_pos[a:b][:, toes, 1], FLOOR_PERCENTILE)))
    for k, side in enumerate(contacts.SIDES):
        low_heel = own_pos[:, J[f"{side}Foot"], 1] - contacts.ANKLE_REST_Y < LOW_M
        low_toe = own_pos[:, J[f"{side}ToeBase"], 1] - toe_floor < LOW_M
        planted[:, k] |= low_heel | low_toe
    return ref, planted


def step_during_travel(placed: Motion, own: Motion, windows, stride: float = STRIDE_M, progress=None,
                       read=None) -> Motion:
    """``placed`` with its planted feet stepping through the travel ``windows`` (frames ``[a, b)``);
    ``own`` is the same dance before placing (its planted feet are read there); ``stride``: how
    far the body carries a held foot before it steps (m); ``progress``: cancelled before each foot;
    ``read``: :func:`feet_read` of the two over these windows when the caller has it."""
    if progress is not None:
        progress.check()
    if not windows:
        return placed
    fps = placed.fps
    ref, planted = feet_read(placed, own, windows) if read is None else read
    rot = placed.local_rot.copy()
    n_step = max(2, int(round(STEP_S * fps)))
    # The hips dip DIP_M through the travel, eased in and out, so a straight leg can reach a held foot.
    root = placed.root_pos.copy()
    t = np.arange(placed.n_frames)
    ramp = max(1, int(round(DIP_RAMP_S * fps)))
    for a, b in windows:
        w = np.clip(np.minimum(t - a + ramp, b + 2 * n_step - t) / ramp, 0.0, 1.0)
        root[:, 1] -= DIP_M * (w * w * w * (w * (6 * w - 15) + 10))
    # The joints' world frames only near the travels, where a foot may move (frame by frame: the
    # same there as over the song): from the hips' dip before each to its last step after it.
    near = np.zeros(placed.n_frames, dtype=bool)
    for a, b in windows:
        near[max(a - ramp, 0):b + 2 * n_step + 2] = True
    at = np.nonzero(near)[0]
    pos, wrot = forward_kinematics(CANONICAL, root[at], placed.local_rot[at])
    dipped = np.abs(root[:, 1] - placed.root_pos[:, 1]) > 0
    for k, side in enumerate(contacts.SIDES):
        if progress is not None:
            progress.check()
        ankle = J[f"{side}Foot"]
        # A held foot pivots on its ball: the steps are planned for the toe joint's point on the
        # floor (the ankle's height kept), and the ankle follows the foot's own turn about it.
        toe = np.zeros((placed.n_frames, 3))
        toe[at] = quat.apply(wrot[:, ankle], contacts.TOE_OFFSET) * [1.0, 0.0, 1.0]
        # It steps before the leg would have to straighten to hold it (a run's short stance at speed).
        hip = np.zeros((placed.n_frames, 2))
        hip[at] = pos[:, J[f"{side}UpLeg"], [0, 2]]
        metres = np.full(placed.n_frames, np.inf)
        metres[at] = _reach_of(pos[:, J[f"{side}UpLeg"]], ref[at, ankle, 1])
        target, touched = _foot_targets(ref[:, ankle] + toe, planted[:, k], windows, n_step, stride,
                                        reach=(hip + toe[:, [0, 2]], metres))
        target -= toe
        touched |= dipped  # the feet stay where they were while the hips dip
        idx = np.nonzero(touched)[0]
        if len(idx):
            r = np.searchsorted(at, idx)
            sub = rot[idx]
            contacts.two_bone_ik(sub, wrot[r], pos[r], side, target[idx], wrot[r, ankle])
            rot[idx, :] = sub
    return Motion(skeleton=placed.skeleton, root_pos=root, local_rot=rot, fps=fps)


def keep_apart(stepped: list, placed: list, windows: list, contacts_allowed=(), own=None, progress=None) -> list:
    """``stepped`` motions, with a dancer's travel stepped again with shorter strides
    (:data:`NARROW_STRIDES_M`, when ``own``, the dances before placing, are given) — the legs
    nearer under the body — then given back to the slide around the frames that meet (first only
    the legs that meet, when nothing else of it does: the other foot steps on), and at last put back
    to its unstepped ``placed`` frames, wherever its stepping legs would overlap another dancer
    the unstepped ones did not. ``progress``:
    cancelled between the bodies and pairs it measures."""
    from engine.group import bodies as bd

    def check(x=None):
        if progress is not None:
            progress.check()
        return x

    out = list(stepped)
    if all(s is p for s, p in zip(stepped, placed)):
        return out
    allowed = {bd.pair_key(int(i), int(j)) for i, j in contacts_allowed}
    unstepped = [check(bd.body(m)) for m in placed]
    before = {p: check(set(bd.overlap_frames(unstepped[p[0]], unstepped[p[1]]).tolist()))
              for p in _pairs(len(placed), allowed)}
    bodies = [check(bd.body(m)) if m is not p else unstepped[d] for d, (m, p) in enumerate(zip(out, placed))]
    strides = {}  # (dancer, window) → the index in NARROW_STRIDES_M tried last
    narrow = () if own is None else NARROW_STRIDES_M
    now: dict = {}  # each pair's overlap frames, measured again once one of the two changes
    reads: dict = {}  # (dancer, travel) → feet_read of its placed and own dance over that travel
    for _ in range(2 * (len(narrow) + len(GIVE_BACK_STEPS) + 1) * sum(len(w) for w in windows) + 1):
        changed = False
        for i, j in _pairs(len(out), allowed):
            if (i, j) not in now:
                now[(i, j)] = check(set(bd.overlap_frames(bodies[i], bodies[j]).tolist()))
            new = now[(i, j)] - before[(i, j)]
            # One dancer's steps at a time: often the other's alone keep them apart. The one
            # tried less so far goes first, so neither loses all its steps for the other's legs.
            hits = {d: [(a, b) for a, b in windows[d]
                        if any(_reach(a, b, out[d].fps)[0] <= f < _reach(a, b, out[d].fps)[1] for f in new)
                        and not np.array_equal(out[d].local_rot[a:b], placed[d].local_rot[a:b])] for d in (j, i)}
            tried = {d: max((strides.get((d, a, b), -1) for a, b in hit), default=-1) for d, hit in hits.items()}
            for d in sorted(hits, key=lambda d: (tried[d], d != j)):
                hit = hits[d]
                if hit:
                    for a, b in hit:
                        k = strides.get((d, a, b), -1) + 1
                        strides[(d, a, b)] = k
                        if k < len(narrow):
                            if (d, a, b) not in reads:
                                reads[(d, a, b)] = feet_read(placed[d], own[d], [(a, b)])
                            again = step_during_travel(placed[d], own[d], [(a, b)], stride=narrow[k],
                                                       progress=progress, read=reads[(d, a, b)])
                            out[d] = _restore(out[d], again, a, b)
                        elif k < len(narrow) + len(GIVE_BACK_STEPS):
                            lo, hi = _reach(a, b, out[d].fps)
                            meet = sorted(f for f in new if lo <= f < hi)
                            legs = _meeting_legs(bodies[d], bodies[i if d == j else j], meet) \
                                if k - len(narrow) < LEGS_ONLY else []
                            slid = placed[d]
                            if legs and own is not None:  # only the legs that meet slide; the others step on
                                if (d, a, b) not in reads:
                                    reads[(d, a, b)] = feet_read(placed[d], own[d], [(a, b)])
                                ref, planted = reads[(d, a, b)]
                                planted = planted.copy()
                                planted[:, legs] = False
                                slid = step_during_travel(placed[d], own[d], [(a, b)], stride=narrow[-1],
                                                          progress=progress, read=(ref, planted))
                            out[d] = _give_back(out[d], slid, meet[0], meet[-1] + 1, (lo, hi),
                                                GIVE_BACK_STEPS[k - len(narrow)])
                        else:
                            out[d] = _restore(out[d], placed[d], a, b)
                        bodies[d] = bd.body_with(bodies[d], out[d], *_reach(a, b, out[d].fps))
                    now = {p: f for p, f in now.items() if d not in p}
                    changed = True
                    break
        if not changed:
            break
    return out


def _meeting_legs(body, other, frames) -> list[int]:
    """The feet (indices into :data:`engine.motion.contacts.SIDES`) whose legs are all of
    ``body`` that meets ``other`` in ``frames``; empty when anything else of it meets too."""
    from engine.group import bodies as bd

    names = [bd.CAPSULES[c][0] for c in bd.meeting_capsules(body, other, frames)]
    legs = {k for k, side in enumerate(contacts.SIDES) for n in names if n in LEG_CAPSULES[side]}
    return sorted(legs) if names and all(any(n in LEG_CAPSULES[s] for s in contacts.SIDES) for n in names) else []


def _pairs(n, allowed):
    return [(i, j) for i in range(n) for j in range(i + 1, n) if (i, j) not in allowed]


def _reach(a: int, b: int, fps: float) -> tuple[int, int]:
    """The frames a travel's steps may change: the hips' dip before it, a last step after it."""
    return max(a - int(round(DIP_RAMP_S * fps)), 0), b + 2 * max(2, int(round(STEP_S * fps)))


def _give_back(m: Motion, original: Motion, first: int, stop: int, reach: tuple, steps: int) -> Motion:
    """``m`` with ``original``'s frames over ``[first, stop)`` and ``steps`` steps' time either side
    (within ``reach``), blended in and out over one step's time, so the feet slide there only."""
    n_step = max(2, int(round(STEP_S * m.fps)))
    t = np.arange(m.n_frames)
    lo, hi = first - steps * n_step, stop + steps * n_step
    w = np.clip(np.minimum(t - lo + n_step, hi + n_step - t) / n_step, 0.0, 1.0)
    w[:reach[0]] = 0.0
    w[reach[1]:] = 0.0
    w = w * w * w * (w * (6 * w - 15) + 10)
    idx = np.nonzero(w > 0)[0]
    rot, root = m.local_rot.copy(), m.root_pos.copy()
    rot[idx] = quat.slerp(m.local_rot[idx], original.local_rot[idx], w[idx, None])
    root[idx] += w[idx, None] * (original.root_pos[idx] - m.root_pos[idx])
    return Motion(skeleton=m.skeleton, root_pos=root, local_rot=rot, fps=m.fps)


def _restore(m: Motion, original: Motion, a: int, b: int) -> Motion:
    lo, hi = _reach(a, b, m.fps)
    rot, root = m.local_rot.copy(), m.root_pos.copy()
    rot[lo:hi] = original.local_rot[lo:hi]
    root[lo:hi] = original.root_pos[lo:hi]
    return Motion(skeleton=m.skeleton, root_pos=root, local_rot=rot, fps=m.fps)
