"""Group modes over a span of bars: each dancer's moves, and the canon's delayed motion.

A :class:`ModeSpan` covers bars ``first..last`` for some ``dancers``, one of them the ``leader``:

- **own**: every dancer has its own search and its own moves. Planned one dancer after the
  other, each with the others' moves (and their mirrored twins) in the same bar made dear
  (``compose.plan(avoid=...)``), so the path of one dancer is not the next one's too;
- **unison**: every dancer's bars are locked to the leader's moves;
- **mirror**: the ``mirrored`` dancers' bars to the mirrored twins of the leader's moves (the
  library's twin rows, ``Segment.mirror_of``), the others' to the leader's;
- **canon**: dancer ``r`` of the span (the leader is 0, then the others in order) dances the
  leader's rendered motion ``r × canon_counts`` counts later. The delayed motion starts at the
  span's first bar with the leader's frames from that many counts *before* it (at the song's
  start, the leader's held first pose), so the fill is the leader's own material and each edge
  of the span is one join like any other: the delayed piece is turned and moved to continue
  the dancer's heading and position there, the rest of the dance continues from its end, and
  both seams are blended as bar joins are (``compose.smooth_join``, C2 over 1/6 s). Its bars
  are planned as unison (the leader's moves), which the document shows;
- **routine**: a group move (:mod:`engine.group.routine`): each dancer dances one member of takes
  captured together, ``members[i]`` the segment of ``dancers[i]`` at the span's first bar, its
  natural successors after it; the members stay at their captured places relative to each other.

Leaders are planned first, so a span's follower can be locked to its leader's moves; a leader that
follows another leader on other bars, planned before it, is planned again once every leader is, the
bars it leads kept (its own followers were locked to them).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from engine.dance import compose, connect
from engine.messages import msg
from engine.motion import quat
from engine.motion.skeleton import Motion, mirror

MODES = ("own", "unison", "mirror", "canon", "routine")
CANON_COUNTS = (1, 2, 4)


@dataclass(frozen=True)
class ModeSpan:
    """``mode`` over bars ``first..last`` (inclusive) for ``dancers`` (indices), led by ``leader``;
    ``members`` (routine only): the segment id each of ``dancers`` dances at bar ``first``."""

    first: int
    last: int
    dancers: tuple
    mode: str
    leader: int = 0
    mirrored: tuple = ()
    canon_counts: int = 1
    members: tuple = ()

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f"unknown mode {self.mode!r} (one of {', '.join(MODES)})")
        if self.mode == "canon" and self.canon_counts not in CANON_COUNTS:
            raise ValueError(f"a canon is by 1, 2 or 4 counts, not {self.canon_counts}")
        if self.mode != "own" and self.leader not in self.dancers:
            raise ValueError("the leader must dance in the span")
        object.__setattr__(self, "dancers", tuple(int(d) for d in self.dancers))
        object.__setattr__(self, "mirrored", tuple(int(d) for d in self.mirrored))
        object.__setattr__(self, "members", tuple(int(s) for s in self.members))
        if (self.mode == "routine") != bool(self.members) or len(self.members) not in (0, len(self.dancers)):
            raise ValueError("a group move names one member's segment per dancer, and only a group move does")

    def bars(self) -> range:
        return range(self.first, self.last + 1)

    def to_json(self) -> dict:
        """A project's ``modes`` entry (a group move's ``members`` only on it, so others read as before)."""
        return {"first": self.first, "last": self.last, "dancers": list(self.dancers), "mode": self.mode,
                "leader": self.leader, "mirrored": list(self.mirrored), "canon_counts": self.canon_counts} \
            | ({"members": list(self.members)} if self.mode == "routine" else {})

    def followers(self) -> tuple:
        """The dancers after the leader, in the span's order (canon: 1 count-step each)."""
        return tuple(d for d in self.dancers if d != self.leader)


def whole_song(mode: str, n_dancers: int, n_bars: int) -> ModeSpan:
    """One span over the whole song from a command-line mode: ``own``, ``unison``, ``mirror``
    (every second dancer mirrored) or ``canon:K`` (K = 1, 2 or 4; ``canon`` is 1)."""
    name, _, k = mode.partition(":")
    dancers = tuple(range(n_dancers))
    mirrored = tuple(range(1, n_dancers, 2)) if name == "mirror" else ()
    return ModeSpan(first=0, last=n_bars - 1, dancers=dancers, mode=name, leader=0, mirrored=mirrored,
                    canon_counts=int(k) if k else 1)


def twin_id(library, seg_id: int, twins: dict | None = None) -> int:
    """The mirrored twin of a segment (the original of a mirrored one); ``twins``: each segment's
    ``mirror_of`` looked up already (filled in here)."""
    seg_id, twins = int(seg_id), {} if twins is None else twins
    if seg_id not in twins:
        twins[seg_id] = library.segment(seg_id).mirror_of
    twin = twins[seg_id]
    if twin is None:
        raise ValueError(f"segment {seg_id} has no mirrored twin (its take was imported without mirroring)")
    return int(twin)


def _follows(spans, dancer: int) -> set:
    """The leaders whose moves ``dancer`` dances somewhere (unison, mirror, canon; a group move's
    bars come from its takes, not from a plan)."""
    return {s.leader for s in spans if s.mode not in ("own", "routine") and dancer in s.dancers and dancer != s.leader}


def planning_order(n_dancers: int, spans) -> list[int]:
    """Every dancer after the leaders it follows; of those ready, leaders first (in index order),
    then everyone else. Two dancers who each follow the other somewhere (a unison led by one, a
    mirror by the other) are a loop: the first of them left is planned first, and again at the end
    (:func:`plan_group`)."""
    leaders = {s.leader for s in spans if s.mode not in ("own", "routine")}
    order: list[int] = []
    while len(order) < n_dancers:
        left = [d for d in range(n_dancers) if d not in order]
        ready = [d for d in left if _follows(spans, d) <= set(order)] or left[:1]
        order.append(min(ready, key=lambda d: (d not in leaders, d)))
    return order


def locked_by_spans(library, dancer: int, spans, plans, twins: dict | None = None) -> dict[int, int]:
    """Bar → segment id the spans lock for ``dancer``, from the leaders' ``plans`` (those not made
    yet lock nothing); a group move's bars last, over any other span's (its members dance them
    whatever the others say). ``twins`` as in :func:`twin_id`."""
    out = {}
    for s in spans:
        if s.mode in ("own", "routine") or dancer not in s.dancers or dancer == s.leader or plans[s.leader] is None:
            continue
        leader = plans[s.leader].assignments
        for b in s.bars():
            seg = int(leader[b])
            out[b] = twin_id(library, seg, twins) if s.mode == "mirror" and dancer in s.mirrored else seg
    for s in spans:
        if s.mode == "routine" and dancer in s.dancers:
            out.update(member_bars(library, s, dancer))
    return out


def _led_bars(spans, dancer: int, plan) -> dict[int, int]:
    """Bar → the move ``dancer``'s ``plan`` has on the bars it leads (what its followers copied)."""
    return {b: int(plan.assignments[b]) for s in spans if s.mode not in ("own", "routine") and s.leader == dancer
            for b in s.bars()}


def member_chain(library, seg_id: int, n: int) -> list[int]:
    """``seg_id`` and its natural successors, ``n`` segments; ``ValueError`` when the take ends first."""
    out = [int(seg_id)]
    while len(out) < n:
        nxt = library.segment(out[-1]).next_id
        if nxt is None:
            raise ValueError(msg("routine.take_ends", "{take} ends {bars} bar(s) before the group move does",
                                 take=Path(str(library.segment(int(seg_id)).source_path)).stem, bars=n - len(out)))
        out.append(int(nxt))
    return out


def successor(library, seg_id: int, k: int) -> int | None:
    """The move ``k`` bars after ``seg_id`` in its take (its ``k``-th natural successor), or None
    when the take ends first: the ``chain`` a group move cut in parts reads its members with
    (``engine.project_group``)."""
    try:
        return member_chain(library, seg_id, int(k) + 1)[-1]
    except ValueError:
        return None


def member_bars(library, span: ModeSpan, dancer: int) -> dict[int, int]:
    """Bar → segment id the group move ``span`` gives ``dancer`` (one of its dancers): its
    member's segment at the first bar and that take's next ones."""
    seg = span.members[span.dancers.index(dancer)]
    return dict(zip(span.bars(), member_chain(library, seg, span.last - span.first + 1)))


def _avoided(library, dancer: int, bars, plans, twins=None) -> dict[int, list[int]]:
    """Bar → the moves (and their twins) other dancers already dance there; ``twins``: a dict of
    each segment's twin already looked up (filled in here)."""
    twins = {} if twins is None else twins
    others = [p for other, p in enumerate(plans) if p is not None and other != dancer]
    new = sorted({int(p.assignments[b]) for p in others for b in bars} - twins.keys())
    segments = library.segments
    twins.update({s: segments[r].mirror_of for s, r in zip(new, library.rows(new))})  # one lookup
    out: dict[int, list[int]] = {}
    for p in others:
        for b in bars:
            seg = int(p.assignments[b])
            twin = twins[seg]
            out.setdefault(b, []).extend([seg] + ([int(twin)] if twin is not None else []))
    return out


def plan_group(library, song, n_dancers: int, spans, *, locked=None, music_weight=compose.DEFAULT_MUSIC_WEIGHT,
               seed=0, progress=None) -> list:
    """One :class:`engine.dance.compose.Plan` per dancer: ``locked[d]`` (bar → segment id, the
    dancer's own set bars) kept, the spans' locks applied, own bars distinct from the others'.
    ``progress`` (:class:`engine.progress.Progress`): one equal share per plan made, cancelled
    between dancers and inside each plan."""
    locked = locked or [{} for _ in range(n_dancers)]
    plans = [None] * n_dancers
    # The exact programme's N×N join costs, once for every dancer (large libraries use the
    # successor table, which the library keeps anyway).
    dense = connect.join_cost(library.features) if len(library) <= compose.EXACT_LIMIT and n_dancers > 1 else None
    twins: dict = {}
    order = planning_order(n_dancers, spans)
    early = [d for i, d in enumerate(order)  # planned before a leader they follow (a loop): again at the end
             if any(leader not in order[:i] for leader in _follows(spans, d))]
    shares = _shares(progress, len(order) + len(early), n_dancers)
    for d in order:
        plans[d] = _plan_one(library, song, d, locked[d], spans, plans, music_weight, seed, dense, twins,
                             next(shares)(d))
    for d in early:  # its followers copied its led bars: those kept, its own follows now locked
        plans[d] = _plan_one(library, song, d, {**_led_bars(spans, d, plans[d]), **locked[d]}, spans, plans,
                             music_weight, seed, dense, twins, next(shares)(d))
    return plans


def _shares(progress, n: int, n_dancers: int):
    """``n`` equal sub-ranges of ``progress`` in turn, each a function of the dancer it plans for
    that starts it (a cancellation point between dancers); None each without ``progress``."""
    for i in range(n):
        def start(d, i=i):
            if progress is None:
                return None
            share = progress.sub(i / n, (i + 1) / n)
            share.update(0.0, msg("progress.planning_dancer", "planning dancer {number} of {count}",
                                  number=d + 1, count=n_dancers))
            return share
        yield start


def _plan_one(library, song, d: int, locked: dict, spans, plans, music_weight, seed, dense, twins=None,
              progress=None):
    """Dancer ``d``'s plan: ``locked`` kept, the spans' locks from the leaders planned so far
    (``twins``: each segment's twin looked up already, filled in)."""
    lk = dict(locked)
    lk.update(locked_by_spans(library, d, spans, plans, twins))
    free = [b for b in range(len(song.bar_beats)) if b not in lk]
    return compose.plan(library, song, lk, music_weight=music_weight, seed=seed,
                        avoid=_avoided(library, d, free, plans, twins), dense_cost=dense, progress=progress)


def render_group(library, song, plans, *, fps=compose.DEFAULT_FPS, progress=None) -> list:
    """Each dancer's :class:`engine.dance.compose.Dance`; dancers on the same moves share one render,
    and dancers on the mirrored twins of rendered moves dance that render mirrored
    (:func:`mirrored_render`) (``progress``: one equal share per render, cancelled between and inside them)."""
    done: dict = {}
    out = []
    shared: dict = {}  # per-take work, once for every dancer
    twins: dict = {}
    n = len({tuple(int(i) for i in p.assignments) for p in plans})
    for p in plans:
        key = tuple(int(i) for i in p.assignments)
        if key not in done:
            share = progress.sub(len(done) / n, (len(done) + 1) / n) if progress is not None else None
            twin = _twin_key(library, key, twins)
            done[key] = mirrored_render(library, done[twin], p) if twin in done and \
                _mirrors(library, key, twin) else compose.render(library, song, p, fps=fps, shared=shared,
                                                                 progress=share)
        out.append(done[key])
    return out


def _twin_key(library, key: tuple, twins: dict):
    """The twins of the moves ``key`` (segment ids), None when one has none."""
    try:
        return tuple(twin_id(library, s, twins) for s in key)
    except ValueError:
        return None


def _mirrors(library, key: tuple, twin: tuple) -> bool:
    """Whether moves ``key`` are danced as their twins ``twin`` mirrored: each twin cut on the
    same frames and beats of the same take, and the same bars natural successors."""
    segs = library.segments
    rows, other = library.rows(key), library.rows(twin)
    for r, o in zip(rows, other):
        a, b = segs[r], segs[o]
        if (a.take_id, a.start_frame, a.end_frame, a.fps, a.mirrored) != (b.take_id, b.start_frame, b.end_frame,
                                                                           b.fps, not b.mirrored) \
                or not np.array_equal(a.beat_frames, b.beat_frames):
            return False
    nxt = np.asarray(library.features.next_row)
    return all((nxt[rows[b - 1]] == rows[b]) == (nxt[other[b - 1]] == other[b]) for b in range(1, len(rows)))


def mirrored_render(library, dance, the_plan) -> compose.Dance:
    """``the_plan``'s dance when its moves are the mirrored twins of ``dance``'s (:func:`_mirrors`):
    ``dance``'s motion mirrored. Every step of a render treats left and right alike (the twins
    are the takes mirrored, the beats and contacts theirs), so this is the render of
    ``the_plan`` itself, bit for bit (``tests/test_group.py`` holds the two together), for the
    cost of one mirroring."""
    return compose.Dance(motion=mirror(dance.motion), fps=dance.fps, assignments=np.asarray(the_plan.assignments),
                         locked=np.asarray(the_plan.locked), bar_start_frames=dance.bar_start_frames,
                         total_cost=the_plan.total_cost, join_costs=the_plan.join_costs,
                         music_weight=the_plan.music_weight)


def _heading(motion: Motion, f: int) -> float:
    return float(quat.yaw_about_y(motion.local_rot[f, 0]))


def _continue_from(root, rot, at: int, src_root, src_rot, src_from: int) -> float:
    """Write ``src`` frames (from ``src_from``) into ``root``/``rot`` from frame ``at`` on, turned
    and moved so they continue the heading and position of frame ``at - 1`` (in place); the turn, rad."""
    n = min(len(root) - at, len(src_root) - src_from)
    if n <= 0:
        return 0.0
    seg_root = src_root[src_from:src_from + n].copy()
    seg_rot = src_rot[src_from:src_from + n].copy()
    prev = max(at - 1, 0)
    angle = float(quat.yaw_about_y(rot[prev, 0]) - quat.yaw_about_y(seg_rot[0, 0]))
    q = quat.from_yaw(angle)
    rel = seg_root - seg_root[0]
    rel[:, 1] = 0.0
    moved = quat.apply(q, rel)
    root[at:at + n, 0] = root[prev, 0] + moved[:, 0]
    root[at:at + n, 2] = root[prev, 2] + moved[:, 2]
    root[at:at + n, 1] = seg_root[:, 1]
    seg_rot[:, 0] = quat.mul(q, seg_rot[:, 0])
    rot[at:at + n] = seg_rot
    return angle


def splice(own: Motion, src_root, src_rot, first: int, stop: int) -> tuple[Motion, float]:
    """``own`` with frames ``[first, stop)`` replaced by ``src`` (``(stop - first, 3)`` roots and
    ``(stop - first, J, 4)`` rotations), turned and moved to continue ``own`` at ``first``, the rest
    of ``own`` continuing from its end, both seams blended as bar joins are (``compose.smooth_join``);
    and the turn given to ``src``, rad (about +Y)."""
    fps = own.fps
    root, rot = own.root_pos.copy(), own.local_rot.copy()
    angle = _continue_from(root, rot, first, src_root, src_rot, 0)
    if stop < own.n_frames:
        _continue_from(root, rot, stop, own.root_pos, own.local_rot, stop)
    n = compose.join_frames(fps)
    for j in (first, stop):
        if 0 < j < own.n_frames:
            compose.smooth_join(root, rot, j, 0, own.n_frames, n=n)
    return Motion(skeleton=own.skeleton, root_pos=root, local_rot=rot, fps=fps), angle


def canon_motion(own: Motion, leader: Motion, first: int, stop: int, delay: int) -> Motion:
    """``own`` with frames ``[first, stop)`` replaced by ``leader``'s from ``first - delay`` on
    (frame 0 held before the leader's start), joined smoothly at both ends (see the module doc)."""
    if delay <= 0 or first >= stop:
        return own
    src = np.clip(np.arange(first - delay, stop - delay), 0, leader.n_frames - 1)
    return splice(own, leader.root_pos[src], leader.local_rot[src], first, stop)[0]


def canon_delay_frames(song, span: ModeSpan, rank: int, fps: float) -> int:
    """Frames by which the ``rank``-th dancer of a canon span is late: ``rank × k`` counts from the
    span's first downbeat on the song's beats."""
    return _late_frames(song.bar_beats, span.first, rank * span.canon_counts, fps)


def _late_frames(bar_beats, first: int, counts: int, fps: float) -> int:
    from engine.group.stage import song_beats

    beats = song_beats(bar_beats)
    i0 = 4 * first
    i1 = min(i0 + counts, len(beats) - 1)
    return int(compose.frame_ceil(beats[i1], fps) - compose.frame_ceil(beats[i0], fps))


def canon_late_bar(bar_beats, first: int, counts: int, bar: int, fps: float) -> int:
    """The leader's bar a canon's dancer ``counts`` counts late (in a span from bar ``first``)
    dances on most of its ``bar``'s frames, as :func:`mode_motions` stages it (the delay is the
    span's first counts, in frames; of two bars on as many frames, the later; before the song's
    first bar, that bar): what the timeline shows (``engine.project_group.danced_moves``)."""
    bb = np.asarray(bar_beats, dtype=np.float64)
    starts = compose.frame_ceil(np.append(bb[:, 0], bb[-1, 4]), fps).astype(np.int64)
    late = _late_frames(bb, first, counts, fps)
    a, b = starts[bar] - late, starts[bar + 1] - late
    lo, hi = starts[:-1].copy(), starts[1:]
    lo[0] = min(lo[0], a)  # the leader's first pose held before the song
    shared = np.clip(np.minimum(hi, b) - np.maximum(lo, a), 0, None)
    return int(len(shared) - 1 - np.argmax(shared[::-1]))


def mode_motions(dances, spans, song, fps: float) -> list[Motion]:
    """Each dancer's motion once the canons are applied (others: the dance's own motion)."""
    motions = [d.motion for d in dances]
    for s in spans:
        if s.mode != "canon":
            continue
        first = int(compose.frame_ceil(song.bar_beats[s.first][0], fps))
        stop = int(compose.frame_ceil(song.bar_beats[s.last][4], fps))
        for rank, d in enumerate(s.followers(), start=1):
            delay = canon_delay_frames(song, s, rank, fps)
            motions[d] = canon_motion(motions[d], dances[s.leader].motion, first, stop, delay)
    return motions
