"""Group moves: takes captured together (a routine) set on a bar range as one move of several dancers.

A :class:`engine.group.modes.ModeSpan` with ``mode="routine"`` over bars ``first..last`` names,
for each of its ``dancers``, the segment of one member's take at bar ``first`` (``members``,
:func:`members_at`: the same moment of one capture); bar ``first + k`` gets each member's
``k``-th natural successor (:func:`engine.group.modes.member_bars`).

- **One clock.** The takes of one capture share one beat sequence (record 015), each beat on
  the take's own minimum, and a moment of the capture is the same take time in every member's
  file (their files start together; the library does not keep the ≤ 50 ms lag it lined them
  up at). So the range is warped once: the first member's beats over the range onto the song's
  beats, one monotone cubic through all of them (the rate runs on across the bars, as in a
  natural run), and every member is read at that take time (:func:`capture`). Warping each
  member on its own beats would put the partners a few frames apart in time.
- **Each dancer's own frame.** Its member's capture replaces its dance over the range, turned
  and moved to continue its heading and position there, the rest of its dance continuing from
  the range's end, both seams blended as the canon's are (:func:`engine.group.modes.splice`).
- **On the stage.** The members keep the positions and facings they were captured at relative
  to each other: one turn ``G`` and one shift for all of them. ``G`` turns the first member's
  captured facing at bar ``first`` to the facing of its dancer's spot there (the formation in
  effect at that bar), and the shift puts the members' captured centroid on their spots'
  centroid. The stage places a dance relative to its spot, turned by the spot's facing and
  anchored where its root was on arriving (:func:`engine.group.stage.place`); so the span's
  dancers get a keyframe on bar ``first`` (travelled into over the bar before it), and every
  keyframe on bars ``first..last + 1`` puts them where ``G`` has them at its arrival, facing
  ``G`` minus their own turn: the placement over the range is then one rigid move, exactly
  (:func:`_staged`). A keyframe on bar ``last + 2`` (added unless the creator set one there)
  takes them back to the creator's formation over bar ``last + 1``; the other dancers' spots on
  the keyframes added are where they would stand anyway.
- **A cut group move.** A mode set over part of a group move cuts it in parts
  (``engine.project_group``), each a routine span whose members read on through their takes. A
  later part takes the turn ``G`` and shift of the last part before it that shares a dancer on the
  same takes (:func:`_continued`), so the parts are one rigid move: right after that part, the very
  same (the members carry on as if never cut); after bars in another mode, shifted so the shared
  members' centroid starts where that part left it (they dance the mode on the formation, then
  travel back over the bar before to where they were). A dancer who left the move for those bars
  comes back to where the move has it.
- **Contact.** The members may touch from the start of the travel into the range to the end of
  the travel out of it (a hold is taken and let go while they travel): ``contact_windows``,
  pair → song frames, which the solver and the figures read (:class:`engine.group.bodies.Allowed`).
  Everyone else is kept apart from them as always.

:func:`figures`: per group move, the members' root positions relative to their centroid
against the capture's (one best turn over the whole range: a pair that drifts apart, or turns
against each other, is measured), their facings likewise, and the join smoothness at the
range's edges (:func:`engine.dance.evaluate.join_figures` against the range's mid-bars).
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from engine.dance import compose
from engine.group import modes as md
from engine.group import stage as st
from engine.group.modes import member_bars, member_chain
from engine.messages import msg
from engine.motion import quat
from engine.motion.skeleton import Motion, mirror

MIN_MEMBERS = 2
# A partner's segment that starts within this share of a beat of the first member's is the same moment.
SAME_MOMENT_BEATS = 0.5
# The members may touch from the travel into the range to the travel out of it (False: over the
# range's own frames only; bench/bench_group_moves.py --window range compares the two).
CONTACT_WITH_TRAVELS = True


def routine_of(library, take_id: int) -> tuple[int, ...]:
    """The take ids of the routine ``take_id`` was captured in (itself alone when danced alone)."""
    from engine.search.filters import routines

    return next((g for g in routines(library) if int(take_id) in g), (int(take_id),))


def _take_name(seg) -> str:
    """A take as a reason names it: its file's name without the folder and suffix."""
    return Path(str(seg.source_path)).stem


def members_at(library, seg_id: int) -> tuple[int, ...]:
    """The segments of one moment of a routine: ``seg_id`` first, then, for every other take of
    its routine (in the routine's order), its segment of the same mirroring starting nearest in
    take time. ``ValueError`` when the take was danced alone or a partner has no segment there."""
    seg = library.segment(int(seg_id))
    takes = routine_of(library, seg.take_id)
    if len(takes) < MIN_MEMBERS:
        raise ValueError(msg("routine.alone", "{take} was danced alone: it is in no routine", take=_take_name(seg)))
    t0 = seg.start_frame / seg.fps
    beat = float(seg.beat_frames[1] - seg.beat_frames[0]) / seg.fps
    others = {}
    for s in library.segments:
        if s.take_id in takes and s.take_id != seg.take_id and bool(s.mirrored) == bool(seg.mirrored):
            others.setdefault(s.take_id, []).append(s)
    out = [int(seg.id)]
    for t in takes:
        if t == seg.take_id:
            continue
        best = min(others.get(t, []), key=lambda s: abs(s.start_frame / s.fps - t0), default=None)
        if best is None or abs(best.start_frame / best.fps - t0) > SAME_MOMENT_BEATS * beat:
            partner = next((s for s in library.segments if s.take_id == t), None)
            raise ValueError(msg("routine.no_partner_move", "{partner}, danced with {take}, has no move at {seconds:.2f} s "
                                 "of the take, where this move starts", take=_take_name(seg), seconds=t0,
                                 partner=_take_name(partner) if partner is not None else f"take {t}"))
        out.append(int(best.id))
    return tuple(out)


def first_moment(library, take_id: int) -> int:
    """The first (unmirrored) segment of take ``take_id`` at which every partner of its routine has
    one too: where a group move "from the routine's start" starts. ``ValueError`` when none."""
    segs = sorted((s for s in library.segments if s.take_id == int(take_id) and not s.mirrored),
                  key=lambda s: s.index)
    problem = f"take {take_id} has no moves"
    for s in segs:
        try:
            members_at(library, s.id)
            return int(s.id)
        except ValueError as err:
            problem = err.args[0]  # the code and words kept (engine.messages)
    raise ValueError(problem)


def group_move(library, seg_id: int, first: int, last: int, dancers=None):
    """The group move (a routine :class:`engine.group.modes.ModeSpan`) on bars ``first..last``
    from the moment of segment ``seg_id``: its routine's members on ``dancers`` (default 0, 1, ...,
    as many as it has), checked to last the range."""
    members = members_at(library, seg_id)
    dancers = tuple(range(len(members))) if dancers is None else tuple(int(d) for d in dancers)
    if len(dancers) != len(members):
        raise ValueError(msg("routine.member_count", "the routine has {members} dancers, not {dancers}",
                             members=len(members), dancers=len(dancers)))
    span = md.ModeSpan(first=int(first), last=int(last), dancers=dancers, mode="routine", leader=dancers[0],
                       members=members)
    for d in dancers:
        member_bars(library, span, d)
    return span


def _range_frames(song, span, fps: float) -> tuple[int, int]:
    bb = np.asarray(song.bar_beats, dtype=np.float64)
    return int(compose.frame_ceil(bb[span.first, 0], fps)), int(compose.frame_ceil(bb[span.last, 4], fps))


def capture(library, song, span, fps: float) -> tuple[int, int, list[Motion]]:
    """``(first, stop, pieces)``: the song frames ``[first, stop)`` of the group move ``span`` and
    each member's take read on them, in the capture's own coordinates (one clock, see the module doc)."""
    bb = np.asarray(song.bar_beats, dtype=np.float64)
    a, b = _range_frames(song, span, fps)
    segs = [library.segment(i) for i in member_chain(library, span.members[0], span.last - span.first + 1)]
    take_s = np.concatenate([np.asarray(s.beat_frames[:4], dtype=np.float64) for s in segs]
                            + [[float(segs[-1].beat_frames[4])]]) / segs[0].fps
    song_s = np.concatenate([bb[span.first:span.last + 1, :4].ravel(), [bb[span.last, 4]]])
    if np.any(np.diff(take_s) <= 0):
        raise ValueError(f"the beats of segment {span.members[0]}'s take do not increase over the group move")
    at = compose.monotone_cubic(song_s, take_s, np.arange(a, b) / fps)  # take seconds per song frame
    pieces, takes = [], {}
    for seg_id in span.members:
        seg = library.segment(seg_id)
        key = (seg.take_id, bool(seg.mirrored))
        if key not in takes:
            m = library.take_motion(seg.take_id)
            takes[key] = mirror(m) if seg.mirrored else m
        pieces.append(compose.sample_frames(takes[key], at * takes[key].fps, fps))
    return a, b, pieces


def _turn(xz, angle: float) -> np.ndarray:
    """Horizontal ``(..., 2)`` vectors turned about +Y by ``angle`` (the sense of ``quat.from_yaw``)."""
    xz = np.asarray(xz, dtype=np.float64)
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * xz[..., 0] + s * xz[..., 1], -s * xz[..., 0] + c * xz[..., 1]], axis=-1)


def _in_effect(forms, bar: int):
    """The keyframe standing at ``bar`` (the last one on or before it; the first before any)."""
    on = [f for f in forms if f.bar <= bar]
    return on[-1] if on else forms[0]


def _wrap_deg(a: float) -> float:
    return float((a + 180.0) % 360.0 - 180.0)


def _placed_at(motion: Motion, forms, bar_beats, dancer: int, frame: int, fps: float) -> st.Spot:
    """Where ``dancer`` stands (root on the floor, facing) at ``frame`` when placed on ``forms``."""
    travels = st.travels(forms, bar_beats)
    track = st.spot_tracks(forms, travels, motion.n_frames, fps, dancers=[dancer])[dancer]
    arrivals = st.arrival_frames(forms, travels, dancer, motion.n_frames, fps)
    yaw, shift = st.placement(track, motion.root_pos[:, [0, 2]], arrivals)
    xz = _turn(motion.root_pos[frame, [0, 2]], yaw[frame]) + shift[frame]
    return st.Spot(float(xz[0]), float(xz[1]), _wrap_deg(np.degrees(yaw[frame])))


def _with_keyframes(forms, bars) -> list:
    """``forms`` with a keyframe (the one standing there, copied) on each of ``bars`` that has none."""
    out = list(forms)
    have = {f.bar for f in forms}
    for bar in bars:
        if bar not in have:
            out.append(st.Formation(int(bar), _in_effect(forms, bar).spots))
    return sorted(out, key=lambda f: f.bar)


def _capture_map(span, pieces, forms):
    """``(g, o)``: the one turn ``g`` (rad about +Y) and shift ``o`` (m) that put the capture's
    floor positions on the stage, ``o + turn(xz, g)``, for a group move starting afresh: its
    first member facing its spot's facing, the members' centroid on their spots' (see the module doc)."""
    start = _in_effect(forms, span.first).spots
    centre = np.mean([[start[d].x, start[d].z] for d in span.dancers], axis=0)
    g = np.radians(start[span.dancers[0]].facing_deg) - float(quat.yaw_about_y(pieces[0].local_rot[0, 0]))
    captured_c = np.mean([p.root_pos[0, [0, 2]] for p in pieces], axis=0)
    return g, centre - _turn(captured_c, g)


def _staged(span, pieces, turns, motions, forms, bar_beats, fps: float, a: int, mapping):
    """The formations that place the span's dancers as captured by ``mapping`` (``(g, o)``, see
    :func:`_capture_map`), and the frames ``(first, stop)`` in which they may touch."""
    n_bars, n = len(bar_beats), motions[0].n_frames
    back = span.last + 2
    new = _with_keyframes(forms, [span.first] + ([back] if back < n_bars else []))
    added = {f.bar for f in new} - {f.bar for f in forms}
    travels = st.travels(new, bar_beats)
    g, o = mapping
    # A frame past the first seam's blend: there the dancer's own frames are the capture's, exactly.
    fm = min(a + compose.join_frames(fps), a + pieces[0].n_frames - 1)
    out = []
    for k, f in enumerate(new):
        spots = list(f.spots)
        for d in range(len(spots)):
            if d in span.dancers and span.first <= f.bar <= span.last + 1:
                i = span.dancers.index(d)
                yaw = g - turns[d]
                arrival = st.arrival_frames(new, travels, d, n, fps)[k]
                own = motions[d].root_pos[:, [0, 2]]
                at = o + _turn(pieces[i].root_pos[fm - a, [0, 2]], g)
                xz = at + _turn(own[arrival] - own[fm], yaw)
                spots[d] = st.Spot(float(xz[0]), float(xz[1]), _wrap_deg(np.degrees(yaw)))
            elif f.bar in added and not (d in span.dancers and f.bar == back):
                arrival = st.arrival_frames(new, travels, d, n, fps)[k]
                spots[d] = _placed_at(motions[d], forms, bar_beats, d, arrival, fps)
        held = tuple(span.dancers) if span.first <= f.bar <= span.last + 1 else ()
        out.append(replace(f, spots=tuple(spots), held=tuple(sorted(set(f.held) | set(held)))))
    k_first = [f.bar for f in out].index(span.first)
    k_back = [f.bar for f in out].index(back) if back < n_bars else None
    t0 = [tr.t0 for tr in travels if tr.keyframe == k_first][:1]
    t1 = [tr.t1 for tr in travels if tr.keyframe == k_back][:1] if k_back is not None else []
    window = (int(compose.frame_ceil(t0[0], fps)) if t0 else 0, int(compose.frame_ceil(t1[0], fps)) if t1 else n)
    if not CONTACT_WITH_TRAVELS:
        window = (a, a + pieces[0].n_frames)
    return out, window


def group_moves(library, song, motions, spans, formations, fps: float):
    """``(motions, formations, contact_windows)`` once every group move of ``spans`` is applied:
    each span dancer's own-frame motion (:func:`engine.group.modes.mode_motions`'s) with its
    member's capture over the range, the formations that place the members as captured, and
    pair → ``[(first, stop)]`` frames the members may touch in. Without group moves, the input."""
    motions = list(motions)
    forms = sorted(formations, key=lambda f: f.bar)
    windows: dict = {}
    done = []  # (span, its capture map, its pieces): the parts staged so far
    for span in sorted((s for s in spans if s.mode == "routine"), key=lambda s: s.first):
        a, b, pieces = capture(library, song, span, fps)
        turns = {}
        for d, piece in zip(span.dancers, pieces):
            motions[d], turns[d] = md.splice(motions[d], piece.root_pos, piece.local_rot, a, b)
        mapping = _continued(library, span, pieces, done) or _capture_map(span, pieces, forms)
        done.append((span, mapping, pieces))
        forms, window = _staged(span, pieces, turns, motions, forms, song.bar_beats, fps, a, mapping)
        for x, i in enumerate(span.dancers):
            for j in span.dancers[x + 1:]:
                windows.setdefault((min(i, j), max(i, j)), []).append(window)
    return motions, forms, windows


def _continued(library, span, pieces, done):
    """The capture map of ``span`` when it is a later part of a group move cut by a mode (the
    parts ``engine.project_group`` keeps): the last part staged before it that shares a dancer
    dancing on through the same take (its member ``span.first - part.first`` moves on) lends its
    turn, so the parts are one rigid move. Right after that part, its very map (the members carry
    on as if never cut); after other bars, shifted so the shared members' centroid starts where
    that part left it (they come back over the bar before to where they were). None: a group move
    of its own."""
    for part, (g, o), before in reversed(done):
        shared = [d for d in span.dancers if d in part.dancers]
        k = span.first - part.first
        if part.last >= span.first or not shared or any(
                md.successor(library, part.members[part.dancers.index(d)], k) != span.members[span.dancers.index(d)]
                for d in shared):
            continue
        if span.first == part.last + 1:
            return g, o
        left = np.mean([before[part.dancers.index(d)].root_pos[-1, [0, 2]] for d in shared], axis=0)
        now = np.mean([pieces[span.dancers.index(d)].root_pos[0, [0, 2]] for d in shared], axis=0)
        return g, o + _turn(left - now, g)
    return None


def _relative(xz: np.ndarray) -> np.ndarray:
    """``(M, F, 2)`` floor positions relative to the members' centroid per frame."""
    return xz - xz.mean(axis=0, keepdims=True)


def figures(group, song, library) -> list[dict]:
    """Per group move of ``group`` (a :class:`engine.group.group.GroupDance`): the members'
    ``formation_error_m`` (mean and max over the range's frames and members: root on the floor,
    relative to their centroid, against the capture's after one best turn), ``facing_error_deg``
    (max), and ``join_accel_ratio`` / ``join_jerk_ratio`` (the worst member's, at the range's two
    edges against its mid-bars)."""
    from engine.dance import evaluate as ev

    out = []
    for span in group.spans:
        if span.mode != "routine":
            continue
        a, b, pieces = capture(library, song, span, group.fps)
        placed = [group.motions[d] for d in span.dancers]
        got = _relative(np.stack([m.root_pos[a:b][:, [0, 2]] for m in placed]))
        want = _relative(np.stack([p.root_pos[:, [0, 2]] for p in pieces]))
        # The one turn that best lays the capture on the dance (2-D Procrustes over every frame and member).
        cross = np.sum(want[..., 1] * got[..., 0] - want[..., 0] * got[..., 1])
        theta = float(np.arctan2(cross, np.sum(want * got)))
        err = np.linalg.norm(got - _turn(want, theta), axis=-1)
        yaw_got = np.stack([quat.yaw_about_y(m.local_rot[a:b, 0]) for m in placed])
        yaw_want = np.stack([quat.yaw_about_y(p.local_rot[:, 0]) for p in pieces])
        facing = np.degrees(np.abs((yaw_got - yaw_want - theta + np.pi) % (2 * np.pi) - np.pi))
        bb = np.asarray(song.bar_beats, dtype=np.float64)[span.first:span.last + 1]
        mids = [int(x) for x in (compose.frame_ceil(bb[:, 0], group.fps) + compose.frame_ceil(bb[:, 4], group.fps)) // 2]
        joins = [f for f in (a, b) if 0 < f < placed[0].n_frames]
        rows = [ev.join_figures(m.world_positions(), group.fps, joins, mids) for m in placed]
        worst = {key: max((r[key] for r in rows if r[key] is not None), default=None)
                 for key in ("join_accel_ratio", "join_jerk_ratio", "join_velocity_jump")}
        out.append({"first": span.first, "last": span.last, "dancers": list(span.dancers),
                    "members": list(span.members), "frames": [a, b],
                    "formation_error_m": {"mean": float(err.mean()), "max": float(err.max())},
                    "facing_error_deg": float(facing.max()), **worst})
    return out
