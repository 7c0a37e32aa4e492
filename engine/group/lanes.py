"""Lanes: the travels of one formation change planned on the stage's dots before bodies are checked.

When a whole formation changes at once (a line reversed: six dancers crossing the centre
together), the body solver (:mod:`engine.group.solve`) meets one pair at a time, and a fix for
the first pair can leave the next with nowhere to go. Before it runs, :func:`plan_lanes` looks
at each keyframe's travels as dots on the floor (the spots' paths, as
:func:`engine.group.stage.spot_tracks` eases them): a pair whose dots pass closer than
``LANE_M`` (or than they stand at the travel's ends, when that is less) is given a lane, with
the body solver's own moves in its order — one of the two staggered (60 % of the counts each),
then the paths curved by a half sine (0.4 to 2.2 m, both or one, each side, on their own timing
and then staggered). A lane is kept when the pair's dots are clear and no other pair's dots
come closer than they did, or than its own need; the pair with the least room is served first.
Dots that stay apart keep the creator's straight, simultaneous paths, and what a lane cannot
clear is left to the body solver. Given an :class:`Edge`, no lane takes a dancer's root (its dot
plus its dance's own travel about it) further past the stage's edges, less
:data:`engine.group.stage.EDGE_MARGIN_M`, than the creator's paths had it: a bend off the stage is
refused and the next candidate (the other side, one dancer alone, a larger bulge) tried.
Checking dots is one array operation per candidate, so a six-dancer crossing costs
milliseconds, not the bodies' seconds.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from engine.dance.compose import frame_ceil
from engine.group import stage as st

LANE_M = 1.0  # dots of two travelling dancers stay this far apart (shoulder to shoulder, arms in)
STAGGER_SHARE = 0.6  # as the body solver's
BENDS_M = (0.4, 0.7, 1.0, 1.4, 1.8, 2.2)
REACH_PERCENTILE = 75
SPEED_CAP = 3.0  # m/s at its fastest: a stagger that would make a travel faster than this (or
# than it already was) is not tried; the feet cannot step after a body sprinting across (a
# staggered 8 m diagonal reached 8 m/s and skated in 0.6 of its foot contacts)
MAX_LANES = 30  # fixes per keyframe (six dancers have 15 pairs)


@dataclass(frozen=True)
class Edge:
    """The ``stage``, and each dancer's own root travel about its dot ``offsets (D, F, 2)`` m over
    the song's frames (the root on the floor is the dot plus it)."""

    stage: st.Stage
    offsets: np.ndarray


def dot_paths(trs: list, t: np.ndarray) -> np.ndarray:
    """Each travel's spot on the floor at song times ``t``: ``(len(trs), len(t), 2)`` m, eased
    and bent as :func:`engine.group.stage.spot_tracks` does (the start before, the end after)."""
    out = np.empty((len(trs), len(t), 2))
    for i, tr in enumerate(trs):
        out[i] = st.travel_points(tr, st.travel_progress(tr, t))
    return out


def peak_speed(tr) -> float:
    """A travel's fastest spot speed, m/s (the smootherstep's peak slope is 15/8; a bend ignored)."""
    return 1.875 * float(np.hypot(tr.end.x - tr.start.x, tr.end.z - tr.start.z)) / max(tr.t1 - tr.t0, 1e-9)


def too_fast(old: dict, new: dict) -> bool:
    """Whether a re-timing ``new`` (dancer → travel) makes any travel faster than :data:`SPEED_CAP`
    and than it was in ``old``."""
    return any(peak_speed(tr) > max(SPEED_CAP, peak_speed(old[d])) for d, tr in new.items())


def _closest(paths: np.ndarray, before=None, moved=()) -> np.ndarray:
    """``(n, n)`` the closest two dots come over the frames (the diagonal: inf); ``before``: that
    of paths that differ only in the rows ``moved``, whose pairs alone are measured again."""
    if before is not None:
        near = before.copy()
        for m in moved:
            d = paths[m][None] - paths
            near[m] = near[:, m] = np.sqrt((d * d).sum(axis=-1)).min(axis=1)
            near[m, m] = np.inf
        return near
    d = paths[:, None] - paths[None, :]
    near = np.sqrt((d * d).sum(axis=-1)).min(axis=2)
    np.fill_diagonal(near, np.inf)
    return near


def _candidates(trs: dict, i: int, j: int):
    """The pair's travels as the body solver would try them: ``[(new travels by dancer, params)]``."""
    w0, w1 = trs[i].window
    cut = STAGGER_SHARE * (w1 - w0)
    moving = {d for d in (i, j) if trs[d].changes_spot}
    timings = [({i: trs[i], j: trs[j]}, None)]
    for first, second in ((i, j), (j, i)):
        new = {first: replace(trs[first], t0=w0, t1=w0 + cut), second: replace(trs[second], t0=w1 - cut, t1=w1)}
        if not too_fast(trs, new):
            timings.append((new, first))
    for new, first in timings[1:]:
        yield new, {"first": first, "second": j if first == i else i}
    for b in BENDS_M:
        for new, first in timings:
            for bi, bj in ((b, b), (b, -b), (-b, b), (-b, -b), (b, 0), (-b, 0), (0, b), (0, -b)):
                bends = {d: bend for d, bend in ((i, bi), (j, bj)) if bend and d in moving}
                if len(bends) < sum(1 for v in (bi, bj) if v):
                    continue  # a dancer standing still has no path to bend
                params = {"bends_m": bends}
                if first is not None:
                    params.update(first=first, second=j if first == i else i)
                yield {d: _bent(tr, bends.get(d, 0.0)) for d, tr in new.items()}, params


def _bent(tr: st.Travel, bend: float) -> st.Travel:
    """``tr`` bent ``bend`` m more (``replace(tr, bend_m=...)``, built directly: the candidates make thousands)."""
    return st.Travel(dancer=tr.dancer, keyframe=tr.keyframe, start=tr.start, end=tr.end, t0=tr.t0, t1=tr.t1,
                     window=tr.window, bend_m=tr.bend_m + bend)


def body_reach(local, root_xz: np.ndarray) -> np.ndarray:
    """How far a body reaches on the floor from its root per frame ``(F,)`` m: the farthest
    capsule end's horizontal distance plus its radius (``local``: a :class:`engine.group.bodies.Body`
    in the dance's own frame, ``root_xz (F, 2)``)."""
    ends = np.concatenate([local.a, local.b], axis=1)[..., [0, 2]] - root_xz[:, None]
    r = np.concatenate([local.radius, local.radius])
    return (np.sqrt((ends * ends).sum(axis=-1)) + r).max(axis=1)


def _keyframe_lanes(trs: dict, fps: float, lane_m, reach=None, held=(), skip=(), edge=None):
    """Lanes for one keyframe's travels (dancer → :class:`Travel`): ``(travels, [(pair, params,
    (frames closer than the lane, the first such time s, the lane m))])``. ``held``: dancers whose
    travels stay as they are (a group move's members, ``Formation.held``); ``skip``: pairs left to
    the body solver (allowed to touch); ``edge``: an :class:`Edge`, the stage no lane leaves."""
    dancers = sorted(trs)
    w0, w1 = next(iter(trs.values())).window
    t = np.arange(*frame_ceil(np.array([w0, w1]), fps)) / fps
    if len(t) < 2:
        return trs, []
    paths = dot_paths([trs[d] for d in dancers], t)
    ends = np.stack([paths[:, 0], paths[:, -1]])
    apart = np.sqrt(((ends[:, :, None] - ends[:, None]) ** 2).sum(axis=-1)).min(axis=0)
    f = np.round(t * fps).astype(np.int64)
    if edge is not None:  # the roots on the creator's paths: no lane goes further out
        own = edge.offsets[dancers][:, np.clip(f, 0, edge.offsets.shape[1] - 1)]
        roots = paths + own
    if reach is not None:  # each pair: the two bodies' reach over the travel (REACH_SHARE of its frames)
        r = np.percentile(reach[dancers][:, np.clip(f, 0, reach.shape[1] - 1)], REACH_PERCENTILE, axis=1)
        lane_m = np.maximum(lane_m, r[:, None] + r[None, :])
    need = np.minimum(lane_m, apart - 1e-3)
    near = _closest(paths)
    done, given_up = [], np.zeros(near.shape, dtype=bool)
    seen: dict = {}  # travel → its dots
    for i, j in skip:
        if i in dancers and j in dancers:
            given_up[dancers.index(i), dancers.index(j)] = given_up[dancers.index(j), dancers.index(i)] = True
    for _ in range(MAX_LANES):
        room = np.where(given_up, np.inf, near - need)
        a, b = (int(v) for v in np.unravel_index(np.argmin(room), room.shape))
        if room[a, b] >= 0:
            break
        i, j = dancers[min(a, b)], dancers[max(a, b)]
        close = np.hypot(*(paths[a] - paths[b]).T) < need[a, b]
        before = (int(close.sum()), float(t[int(np.argmax(close))]), float(need[a, b]))
        for new, params in _candidates(trs, i, j):
            if any(d in held and tr != trs[d] for d, tr in new.items()):
                continue
            trial = paths.copy()
            for d, tr in new.items():
                if tr not in seen:  # a candidate's travels recur (each timing under every bend)
                    seen[tr] = dot_paths([tr], t)[0]
                trial[dancers.index(d)] = seen[tr]
            rows = [dancers.index(d) for d in new]
            got = _closest(trial, near, rows)
            if got[a, b] >= need[a, b] and np.all(got >= np.minimum(near, need)) and not (
                    edge is not None and any(edge.stage.pushed_out(roots[m], trial[m] + own[m]) for m in rows)):
                trs = {**trs, **new}
                paths, near = trial, got
                done.append(((i, j), params, before))
                break
        else:
            given_up[a, b] = given_up[b, a] = True
    return trs, done


def plan_lanes(travels: list, fps: float, lane_m: float = LANE_M, reach=None, held=None, skip=(), edge=None):
    """``travels`` with lanes given where dots pass too close (see the module doc; ``edge``: an
    :class:`Edge`, the stage no lane takes a root further off):
    ``(travels, [(keyframe, pair, params, (frames closer than the lane before, the first s, the lane m))])``."""
    by_key: dict = {}
    for tr in travels:
        by_key.setdefault(tr.keyframe, {})[tr.dancer] = tr
    new, lanes = {}, []
    for k, trs in sorted(by_key.items()):
        moving = {d: tr for d, tr in trs.items() if tr.changes_spot or tr.bend_m != 0.0}
        if len(moving) < 1 or len(trs) < 2:
            continue
        got, done = _keyframe_lanes(trs, fps, lane_m, reach, (held or {}).get(k, ()), skip, edge)
        new.update({(d, k): tr for d, tr in got.items()})
        lanes += [(k, pair, params, frames) for pair, params, frames in done]
    return [new.get((tr.dancer, tr.keyframe), tr) for tr in travels], lanes
