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
``STEP_FLAT`` (a foot near the floor does not slide), and stays where it landed. A foot
the dance lifts steps so too, from where it left the floor (held or not: a foot up as the travel
begins, or lifted right under the body) onto where the carried foot is when the dance sets it down
again (no sooner than a step; never set down in the travel: at its end), so it never touches down at
the body's speed. A foot the dance has up from the travel's start to its end is left as it is.
The legs reach by the engine's two-bone IK (:func:`engine.motion.contacts.two_bone_ik`), the foot
keeping its world rotation; each step ends on the carried foot, so the last frame of a travel is
the placed dance's own.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from engine.dance.compose import frame_ceil
from engine.signal1d import smootherstep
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
RESTEPS = ((0.15, None), (0.08, None), (STRIDE_M, 0), (STRIDE_M, 1), (0.15, 0), (0.15, 1))  # (stride m, the
# foot that steps first) of the step plans tried where steps meet another body, before any is given
# back: the legs nearer under the body, then the feet in turn, each foot leading
GIVE_BACK_STEPS = (0, 1, 3, 1, 3)  # then, around each place that meets, the slide given back over its
# frames and this many steps' time either side (a place that meets again: the next), before the whole
# travel's steps are; in the first LEGS_ONLY only what the steps changed there, the hips' dip and the legs
# that meet (the other foot steps on), then the whole body
LEGS_ONLY = 3
MAX_MENDS = 64  # rounds of keep_apart's fixes, per travel (it ends far sooner; then whatever meets is put back)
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


def _foot_targets(carried, planted, windows, n_step, stride=STRIDE_M, reach=None, first=None):
    """Ankle targets ``(F, 3)`` and the frames they change, for one foot (see the module doc);
    ``reach``: ``(hip (F, 2), metres (F,))``, where on the floor the leg reaches from (the hip
    joint, moved as the target is: by the foot's toe) and how far; ``first``: how far the body
    carries the foot before its first step in each travel (default ``stride``)."""
    flat = int(STEP_FLAT * n_step)  # frames a step's foot stays down before it moves
    target = carried.copy()
    touched = np.zeros(len(carried), dtype=bool)
    for a, b in windows:
        held, step = None, None  # held (x, z); step: (first frame, from (x, z), to (x, z), frames)
        limit = stride if first is None else first  # the first step's, then every step's
        for f in range(a, len(carried)):
            c = carried[f]
            if step is not None:
                s = (f - step[0]) / step[3]
                land = step[2]
                if s < 1.0:
                    h = min(max((s - STEP_FLAT) / (1.0 - 2 * STEP_FLAT), 0.0), 1.0)  # moves only once lifted
                    u = h * h * h * (h * (6 * h - 15) + 10)  # smootherstep of a float, in this per-frame loop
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
                # A foot the dance lifts lands where the dance sets it down again, no sooner than
                # a step (or, never set down in the travel, on the carried foot at its end): carried
                # in the air at the body's speed, it came down sliding. Held or not (a foot up as
                # the travel begins, or lifted right under the body) — it is moving with the body.
                down = np.nonzero(planted[f:b])[0]
                if held is None and not len(down):
                    continue  # up until the travel ends: the dance's own
                start = c[[0, 2]].copy() if held is None else held.copy()
                n_air = max(n_step, int(down[0]) if len(down) else b - f)
                step = (f, start, _landing(carried, f, n_air, b, ahead=False), n_air)
                target[f] = [start[0], c[1], start[1]]
                touched[f] = True
                continue
            if held is None:
                held = c[[0, 2]].copy()
                continue
            ending = f >= b - 2 * n_step
            if far > limit or (ending and far > LAND_M) or _out_of_reach(reach, held, f + flat):
                step = (f, held.copy(), _landing(carried, f, n_step, b, ahead=not ending, stride=stride,
                                                 reach=reach), n_step)
                limit = stride
            target[f] = [held[0], c[1], held[1]]
            touched[f] = True
    return target, touched


def feet_whole(placed: Motion, own: Motion) -> tuple:
    """What :func:`feet_read` reads over the whole song whatever the travels: the placed joints'
    world positions and rotations ``(pos, rot)``, the own dance's joint positions and the feet it
    plants ``(F, 2)``. A caller reading several travels of one dancer computes it once."""
    own_pos = own.world_positions()
    return (forward_kinematics(CANONICAL, placed.root_pos, placed.local_rot), own_pos,
            contacts.planted_feet(own_pos, placed.fps))


def feet_read(placed: Motion, own: Motion, windows, whole=None) -> tuple:
    """What :func:`step_during_travel` reads off ``placed`` and ``own`` for the travel ``windows``:
    the placed joints' world positions and the feet to step ``(F, 2)`` (a caller stepping one
    travel again keeps it). ``whole``: :func:`feet_whole` of the two, when the caller has it."""
    (ref, _), own_pos, planted = feet_whole(placed, own) if whole is None else whole
    planted = planted.copy()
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
                       read=None, lead: int | None = None, back=None) -> Motion:
    """``placed`` with its planted feet stepping through the travel ``windows`` (frames ``[a, b)``);
    ``own`` is the same dance before placing (its planted feet are read there); ``stride``: how
    far the body carries a held foot before it steps (m); ``progress``: cancelled before each foot;
    ``read``: :func:`feet_read` of the two over these windows when the caller has it; ``lead``: the
    foot (an index into :data:`engine.motion.contacts.SIDES`) whose first step in each travel comes
    after half a stride, so that the feet step in turn (by default both after a whole one);
    ``back``: ``(level (F,), slide (F, 2))`` weights in [0, 1], per frame: how much of the hips'
    dip is given back, and of each foot's steps to the slide (the foot then goes where the
    placed dance has it); the steps are planned as without them."""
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
        root[:, 1] -= DIP_M * smootherstep(w)
    # The joints' world frames only near the travels, where a foot may move (frame by frame: the
    # same there as over the song): from the hips' dip before each to its last step after it.
    near = np.zeros(placed.n_frames, dtype=bool)
    for a, b in windows:
        near[max(a - ramp, 0):b + 2 * n_step + 2] = True
    at = np.nonzero(near)[0]
    pos, wrot = forward_kinematics(CANONICAL, root[at], placed.local_rot[at])
    dipped = np.abs(root[:, 1] - placed.root_pos[:, 1]) > 0
    if back is None:
        back = (np.zeros(placed.n_frames), np.zeros((placed.n_frames, 2)))
    level, slide = back[:2]
    rise = (placed.root_pos[:, 1] - root[:, 1]) * level  # the hips back up by this much (m)
    swing = _swing(back[2], n_step) * near[:, None] if len(back) > 2 else np.zeros_like(slide)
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
                                        reach=(hip + toe[:, [0, 2]], metres),
                                        first=0.5 * stride if lead == k else None)
        target -= toe
        target += slide[:, k, None] * (ref[:, ankle] - target)
        target[:, 1] += LIFT_M * swing[:, k]
        touched |= dipped | (slide[:, k] > 0) | (swing[:, k] > 0)  # the feet stay where they were while the hips dip
        idx = np.nonzero(touched)[0]
        if len(idx):
            r = np.searchsorted(at, idx)
            sub = rot[idx]
            hips = pos[r] + rise[idx, None, None] * [0.0, 1.0, 0.0]  # a root moved up moves every joint
            contacts.two_bone_ik(sub, wrot[r], hips, side, target[idx], wrot[r, ankle])
            rot[idx, :] = sub
    root[:, 1] += rise
    return Motion(skeleton=placed.skeleton, root_pos=root, local_rot=rot, fps=fps)


def _swing(lift: np.ndarray, n_step: int) -> np.ndarray:
    """``(F, 2)`` in [0, 1]: how far each foot given back to the slide is lifted, of
    :data:`LIFT_M` (``lift``: weights as :func:`step_during_travel`'s ``back``): from a
    step's time before its slide begins to a step's time after it ends, so it leaves the floor where
    it was held and sets down where its steps go on, instead of sliding along the floor at the
    body's speed; the right foot not while the left swings (both would be in the air)."""
    if not lift.any():
        return np.zeros_like(lift)
    pad = np.pad(lift, ((n_step, n_step), (0, 0)))
    up = np.lib.stride_tricks.sliding_window_view(pad, 2 * n_step + 1, axis=0).max(axis=-1)
    up[:, 1] *= 1.0 - up[:, 0]
    return up


def keep_apart(stepped: list, placed: list, windows: list, contacts_allowed=(), own=None, progress=None,
               wholes=None) -> list:
    """``stepped`` motions with, wherever a dancer's stepping legs overlap another dancer where
    the unstepped ones did not: that travel stepped again by the other plans of
    :data:`RESTEPS` (when ``own``, the dances before placing, are given; the first that meets no
    one new is kept, else the one that meets least), then given back to the slide around each
    place that meets (first only the legs that meet, when nothing else of it does: the other
    foot steps on, and a leg given back swings clear of the floor (:func:`_swing`), or, where that
    meets again, slides; a place that meets again is given back further, as :data:`GIVE_BACK_STEPS`
    says), and at last put back to its unstepped ``placed`` frames. It never adds an overlap.
    ``progress``: cancelled between the bodies and pairs it measures; ``wholes``: dancer →
    :func:`feet_whole` of its ``placed`` and ``own`` dance, for those the caller has it (their placed
    bodies are then built from those joints' world frames, not from another kinematics pass)."""
    out = list(stepped)
    if all(s is p for s, p in zip(stepped, placed)):
        return out
    return _Apart(out, placed, windows, contacts_allowed, own, progress, wholes).run()


@dataclass
class _Mend:
    """What :func:`keep_apart` did so far to one dancer's travel: the step ``plan`` it has
    (stride, leading foot), whether the other plans were tried, each place given back
    (``[first, stop, index into GIVE_BACK_STEPS, whether its legs swing, the legs given back]``),
    how many fixes it took (``fixes``), and where
    the hips' dip and each foot's steps are given back (``level``, ``slide``)."""

    plan: tuple = (STRIDE_M, None)
    restepped: bool = False
    places: list = field(default_factory=list)
    fixes: int = 0
    level: np.ndarray | None = None  # step_during_travel's back=(level, slide), once a place is given back
    slide: np.ndarray | None = None


class _Apart:
    """:func:`keep_apart`'s state: the motions and bodies as they are, and each travel's mends."""

    def __init__(self, out, placed, windows, contacts_allowed, own, progress, wholes=None):
        from engine.group import bodies as bd

        self.bd, self.out, self.placed, self.windows, self.own, self.progress = bd, out, placed, windows, own, progress
        self.wholes = dict(wholes or {})  # dancer → feet_whole of its placed and own dance
        allowed = {bd.pair_key(int(i), int(j)) for i, j in contacts_allowed}
        self.pairs = [(i, j) for i in range(len(out)) for j in range(i + 1, len(out)) if (i, j) not in allowed]
        unstepped = [self.check(bd.body_of_pose(*self.wholes[d][0]) if d in self.wholes and m.skeleton is CANONICAL
                                else bd.body(m))
                     for d, m in enumerate(placed)]
        before = {p: self.check(bd.overlap_frames(unstepped[p[0]], unstepped[p[1]])) for p in self.pairs}
        self.before = {p: set(f.tolist()) for p, f in before.items()}
        # A stepped body is the unstepped one but where the steps changed the dance (a body is
        # frame by frame), and so are the pairs' overlaps: only those frames are measured again.
        changed = [bd.changed_frames(p, m) if m is not p else None for m, p in zip(out, placed)]
        self.bodies = [self.check(bd.body_where(unstepped[d], m, changed[d])) if changed[d] is not None
                       else unstepped[d] for d, m in enumerate(out)]
        self.mends: dict = {}  # (dancer, a, b) → _Mend
        self.reads: dict = {}  # (dancer, a, b) → feet_read of its placed and own dance over that travel
        # each pair's overlap frames, measured again once one of the two changes
        self.now: dict = {p: self.check(set(bd.overlaps_again(self.bodies[p[0]], self.bodies[p[1]], before[p],
                                                              _either(changed, *p)).tolist())) for p in self.pairs}

    def check(self, x=None):
        if self.progress is not None:
            self.progress.check()
        return x

    def new_frames(self, i: int, j: int) -> set:
        if (i, j) not in self.now:
            self.now[(i, j)] = self.check(set(self.bd.overlap_frames(self.bodies[i], self.bodies[j]).tolist()))
        return self.now[(i, j)] - self.before[(i, j)]

    def hit(self, d: int, new) -> list:
        """``d``'s travels, not yet put back, whose frames hold some of ``new``."""
        fps = self.out[d].fps
        return [(a, b) for a, b in self.windows[d] if _holds(_reach(a, b, fps), new)
                and not np.array_equal(self.out[d].local_rot[a:b], self.placed[d].local_rot[a:b])]

    def run(self) -> list:
        for _ in range(MAX_MENDS * (sum(len(w) for w in self.windows) + 1)):
            changed = False
            for i, j in self.pairs:
                new = self.new_frames(i, j)
                if not new:
                    continue
                # One dancer's steps at a time: often the other's alone keep them apart. The one
                # mended less so far goes first, so neither loses all its steps for the other's legs.
                hits = {d: self.hit(d, new) for d in (j, i)}
                tried = {d: max((self.mends.get((d, a, b), _Mend()).fixes for a, b in h), default=-1)
                         for d, h in hits.items()}
                d = min((d for d in hits if hits[d]), key=lambda d: (tried[d], d != j), default=None)
                if d is None:
                    continue
                for a, b in hits[d]:
                    self.mend(d, i if d == j else j, a, b, new)
                changed = True
            if not changed:
                break
        # A guard: whatever still meets is put back to the slide (each pass puts back one travel
        # or more for good, so it ends).
        while back := {(d, a, b): None for i, j in self.pairs for d in (i, j)
                       for a, b in self.hit(d, self.new_frames(i, j))}:
            for d, a, b in back:
                self.put(d, a, b, _restore(self.out[d], self.placed[d], a, b))
        return self.out

    def put(self, d: int, a: int, b: int, motion) -> None:
        """``d``'s travel ``[a, b)`` now ``motion`` (changed only within the travel's reach): its
        body and its pairs' overlaps are measured again there only."""
        lo, hi = _reach(a, b, motion.fps)
        self.out[d] = motion
        self.bodies[d] = self.bd.body_with(self.bodies[d], motion, lo, hi)
        there = np.arange(lo, min(hi, motion.n_frames))
        for p in [p for p in self.now if d in p]:
            self.now[p] = set(self.bd.overlaps_again(self.bodies[p[0]], self.bodies[p[1]],
                                                     np.fromiter(self.now[p], dtype=np.int64), there).tolist())

    def read(self, d: int, a: int, b: int):
        if (d, a, b) not in self.reads:
            if d not in self.wholes:
                self.wholes[d] = feet_whole(self.placed[d], self.own[d])
            self.reads[(d, a, b)] = feet_read(self.placed[d], self.own[d], [(a, b)], whole=self.wholes[d])
        return self.reads[(d, a, b)]

    def stepped(self, d: int, a: int, b: int, plan, back=None):
        return step_during_travel(self.placed[d], self.own[d], [(a, b)], stride=plan[0], lead=plan[1],
                                  progress=self.progress, read=self.read(d, a, b), back=back)

    def meets(self, d: int, motion, lo: int, hi: int) -> int:
        """How many frames ``motion``'s body over ``[lo, hi)`` overlaps another dancer's that the
        unstepped bodies did not."""
        bd = self.bd
        part, n = bd.body(motion.slice(lo, hi)), 0
        for i, j in self.pairs:
            if d in (i, j):
                other = bd.frames_of(self.bodies[j if d == i else i], slice(lo, hi))
                n += len(set((bd.overlap_frames(part, other) + lo).tolist()) - self.before[(i, j)])
        return n

    def mend(self, d: int, other: int, a: int, b: int, new) -> None:
        """One fix of ``d``'s travel ``[a, b)`` for the frames ``new`` that meet ``other``."""
        m = self.mends.setdefault((d, a, b), _Mend())
        m.fixes += 1
        lo, hi = _reach(a, b, self.out[d].fps)
        if not m.restepped and self.own is not None:
            m.restepped = True
            best = None
            for plan in RESTEPS:
                again = _restore(self.out[d], self.stepped(d, a, b, plan), a, b)
                n = self.check(self.meets(d, again, lo, hi))
                if best is None or n < best[0]:
                    best = (n, plan, again)
                if n == 0:
                    break
            m.plan = best[1]
            self.put(d, a, b, best[2])
            return
        n_step = max(2, int(round(STEP_S * self.out[d].fps)))
        meet = sorted(f for f in new if lo <= f < hi)
        for first, stop in _runs(meet, 2 * n_step):
            # the frames a place changes: given back, its blend and the swing's step either side
            place = next((p for p in m.places if first < p[1] + (GIVE_BACK_STEPS[p[2]] + 2) * n_step
                          and stop > p[0] - (GIVE_BACK_STEPS[p[2]] + 2) * n_step), None)
            if place is None:
                place = [first, stop, 0, True, set()]
                m.places.append(place)
            elif place[3] and place[2] < LEGS_ONLY:
                # The legs swung clear there meet again: slid over the same frames, as before the swing.
                place[3] = False
                first = stop  # no new frames, no new legs
            else:  # given back there before, and it meets again: further
                place[:] = [min(place[0], first), max(place[1], stop), place[2] + 1, True, place[4]]
            if place[2] >= len(GIVE_BACK_STEPS):
                self.put(d, a, b, _restore(self.out[d], self.placed[d], a, b))
                return
            w = _back_weights(self.out[d].n_frames, place[0], place[1], (lo, hi), GIVE_BACK_STEPS[place[2]], n_step)
            if place[2] < LEGS_ONLY and self.own is not None:
                # What the steps change is the legs and the hips' height: there the hips do not
                # dip and only the legs that meet slide; the other foot steps on as it does now.
                if m.level is None:
                    m.level, m.slide = np.zeros(len(w)), np.zeros((len(w), 2))
                np.maximum(m.level, w, out=m.level)
                if stop > first:
                    place[4] |= set(_meeting_legs(self.bodies[d], self.bodies[other], list(range(first, stop))))
                for k in place[4]:
                    np.maximum(m.slide[:, k], w, out=m.slide[:, k])
                lift = np.zeros_like(m.slide)  # the legs given back that swing clear of the floor
                for p in m.places:
                    if p[3] and p[2] < LEGS_ONLY:
                        wp = _back_weights(len(w), p[0], p[1], (lo, hi), GIVE_BACK_STEPS[p[2]], n_step)
                        for k in p[4]:
                            np.maximum(lift[:, k], wp, out=lift[:, k])
                motion = self.stepped(d, a, b, m.plan, back=(m.level, m.slide, lift))
                for p in m.places:  # the whole body given back elsewhere in the travel stays so
                    if p[2] >= LEGS_ONLY:
                        motion = _give_back(motion, self.placed[d], p[0], p[1], (lo, hi), GIVE_BACK_STEPS[p[2]])
                self.put(d, a, b, _restore(self.out[d], motion, a, b))
            else:
                self.put(d, a, b, _give_back(self.out[d], self.placed[d], place[0], place[1], (lo, hi),
                                             GIVE_BACK_STEPS[place[2]]))


def _either(changed: list, i: int, j: int) -> np.ndarray:
    """The frames (indices) in which dancer ``i`` or ``j`` changed (``changed[d]``: ``(F,)`` bool,
    or None where it did not)."""
    masks = [changed[d] for d in (i, j) if changed[d] is not None]
    if not masks:
        return np.zeros(0, dtype=np.int64)
    return np.nonzero(np.logical_or.reduce(masks))[0]


def _holds(reach: tuple, frames) -> bool:
    """Whether any of ``frames`` lies in ``reach``'s ``[lo, hi)``."""
    lo, hi = reach
    return any(lo <= f < hi for f in frames)


def _runs(frames, gap: int) -> list[tuple[int, int]]:
    """Sorted ``frames`` as ``[first, stop)`` runs, split where more than ``gap`` frames apart."""
    out = []
    for f in frames:
        if out and f - out[-1][1] < gap:
            out[-1][1] = f + 1
        else:
            out.append([f, f + 1])
    return [tuple(r) for r in out]


def _meeting_legs(body, other, frames) -> list[int]:
    """The feet (indices into :data:`engine.motion.contacts.SIDES`) whose legs' capsules of
    ``body`` meet ``other`` in ``frames``."""
    from engine.group import bodies as bd

    names = {bd.CAPSULES[c][0] for c in bd.meeting_capsules(body, other, frames)}
    return [k for k, side in enumerate(contacts.SIDES) if names & set(LEG_CAPSULES[side])]


def _reach(a: int, b: int, fps: float) -> tuple[int, int]:
    """The frames a travel's steps may change: the hips' dip before it, a last step after it."""
    return max(a - int(round(DIP_RAMP_S * fps)), 0), b + 2 * max(2, int(round(STEP_S * fps)))


def _give_back(m: Motion, original: Motion, first: int, stop: int, reach: tuple, steps: int) -> Motion:
    """``m`` with ``original``'s frames over ``[first, stop)`` and ``steps`` steps' time either side
    (within ``reach``), blended in and out over one step's time, so the feet slide there only."""
    w = _back_weights(m.n_frames, first, stop, reach, steps, max(2, int(round(STEP_S * m.fps))))
    idx = np.nonzero(w > 0)[0]
    rot, root = m.local_rot.copy(), m.root_pos.copy()
    rot[idx] = quat.slerp(m.local_rot[idx], original.local_rot[idx], w[idx, None])
    root[idx] += w[idx, None] * (original.root_pos[idx] - m.root_pos[idx])
    return Motion(skeleton=m.skeleton, root_pos=root, local_rot=rot, fps=m.fps)


def _back_weights(n_frames: int, first: int, stop: int, reach: tuple, steps: int, n_step: int) -> np.ndarray:
    """``(n_frames,)``: 1 over ``[first, stop)`` and ``steps`` steps' time either side, eased to 0
    over one step's time beyond (smootherstep), 0 outside ``reach``."""
    t = np.arange(n_frames)
    lo, hi = first - steps * n_step, stop + steps * n_step
    w = np.clip(np.minimum(t - lo + n_step, hi + n_step - t) / n_step, 0.0, 1.0)
    w[:reach[0]] = 0.0
    w[reach[1]:] = 0.0
    return smootherstep(w)


def _restore(m: Motion, original: Motion, a: int, b: int) -> Motion:
    lo, hi = _reach(a, b, m.fps)
    rot, root = m.local_rot.copy(), m.root_pos.copy()
    rot[lo:hi] = original.local_rot[lo:hi]
    root[lo:hi] = original.root_pos[lo:hi]
    return Motion(skeleton=m.skeleton, root_pos=root, local_rot=rot, fps=m.fps)
