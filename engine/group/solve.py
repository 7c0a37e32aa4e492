"""No one passes through anyone: placed bodies that overlap are moved apart, and what was done is said.

:func:`solve` places every dancer's motion on its spot track (:mod:`engine.group.stage`),
finds the earliest overlap of two dancers not allowed to touch (:mod:`engine.group.bodies`),
and names its period: a *travel* (either dancer travelling into keyframe ``k``) or a *hold*
(both on the spots of keyframe ``k``). It then tries, in this order, and keeps the first fix
that leaves no overlap of either dancer with anyone in that period:

1. **stagger** (travels): one of the two goes in the first 60 % of the counts, the other in
   the last 60 % (both orders tried), unless that makes a travel faster than
   :data:`engine.group.lanes.SPEED_CAP` (and than it was);
2. **curve** (travels): the paths bent sideways by a half sine, 0.4 to 2.2 m at the middle,
   both dancers or one, each side, on the travels' own timing and then staggered;
3. **widen** (travels and holds): the keyframe's spots spread about their centre by 1.25 to
   2.5 times, while they stay on the stage; when the stage is too small for that, only the
   two dancers' spots moved 0.25 to 1.5 m further apart;
4. **tether** (travels and holds): the two held nearer their spots — 50, 75 or 100 % of their
   dances' own root travel taken out over the period, let go again over the next travel — alone,
   then with the keyframe spread as in 3;
5. **part** (travels and holds; after every fix above, and a trade, failed): the formation
   opened between the two, 0.25 to 1.5 m, every spot beyond each of them moved with it, so no
   two spots come nearer (an ``Action`` of kind widen, ``parted``; record 041).

No fix may take a dancer's root further past the stage's edges than it was, and before any
pair is met a dancer whose own dance carries it off is tethered (:mod:`engine.group.edges`).
When no fix clears the pair (nor a trade or a chain, see :func:`_chain`), the trial that leaves
the period fewest overlap frames in all is kept if that is fewer than now, and the pair is met
again from there (a bend clears a crosser's pass, then a wider spacing its arrival); each such
step lowers the count, so it ends. Where nothing on the stage does any of it, the same order is
tried with its edges let go (record 033). Where that fails too, an overlap that starts within the
period before's checked frames is met in that period (a travel's fixes cannot move anyone in its
first frames; record 035). A conflict nothing lowers is reported as :class:`Unsolved` (bar, pair,
reason) and left as it is; every fix kept is an :class:`Action`. Records are plain (codes, numbers,
an English ``text``) so the editor can show them in its own words. Bodies are computed once per dancer
in the dance's own frame; each candidate only turns and moves them (``bodies.moved``).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from engine.dance.compose import frame_ceil
from engine.group import bodies as bd
from engine.group import edges as eg
from engine.group import lanes as ln
from engine.group.layout import Layout, Periods, periods_of
from engine.group import stage as st
from engine.group.solved import REASONS, Action, Solved, Unsolved, bar_at  # noqa: F401 (REASONS: the editor's codes)
from engine.signal1d import smootherstep

STAGGER_SHARE = 0.6  # each staggered travel takes this share of the counts
BENDS_M = (0.4, 0.7, 1.0, 1.4, 1.8, 2.2)
APART_M = (0.25, 0.5, 0.75, 1.0, 1.5)  # how far a pair's spots may be moved apart (each half of it)
TETHER_SHARES = (0.5, 0.75, 1.0)  # how much of the pair's own travel a tether takes out
WIDEN_FACTORS = (1.25, 1.5, 2.0, 2.5)
CHECK_PAD_S = 0.25  # a period is checked this much beyond its ends
SAME_SPOT_M = 0.05  # two spots closer than this cannot be widened apart
MAX_ROUNDS = 200
# Where no fix on the stage keeps a pair apart, the same fixes are tried with its edges let go: an
# overlap is worse than a dancer past an edge (the fix is then marked "off_stage", and evaluate says how far).
OPEN_STAGE = st.Stage(width=1e6, depth=1e6)
CHAIN_PAIRS = 2  # pairs such a fix may put in the way, each then fixed in turn


def _pad(layout: Layout) -> int:
    """The frames a period is checked beyond each of its ends (:data:`CHECK_PAD_S`)."""
    return int(round(CHECK_PAD_S * layout.fps))


def _check_frames(layout: Layout, span) -> np.ndarray:
    pad = _pad(layout)
    return np.arange(max(span[0] - pad, 0), min(span[1] + pad, layout.n_frames))


def _pairs_with(dancers, n, allowed):
    return [(i, j) for i in range(n) for j in range(i + 1, n)
            if (i in dancers or j in dancers) and (i, j) not in allowed]


def _clears(trial: Layout, base: Layout, pair, dancers, span, rule) -> bool:
    """Whether ``trial`` leaves ``pair`` apart over the period ``span`` without making any other
    pair among ``dancers`` overlap in more of its frames than ``base`` did (or, where ``rule``
    allows a trade, with fewer overlap frames there in all), and without taking anyone further
    off the stage (:func:`engine.group.edges.leaves_stage`). A pair of dancers the trial did not move overlaps as in
    ``base``, so only pairs with a moved dancer are measured."""
    if rule.progress is not None:
        rule.progress.check()
    frames = _check_frames(trial, span)
    pairs = _pairs_with(set(dancers), len(trial.local), rule.allowed)
    involved = sorted({d for p in pairs for d in p} | set(pair))
    moved = {d for d in involved if trial.key(d) != base.key(d)}
    for d in set(involved) - moved:
        base.placement(d)  # placed once over the song, then cut for every trial
    rigid = trial.rigid(pair, frames)  # most trials fail here: the others are placed after
    # ... most of them still overlapping where the pair did: those frames first.
    hits = _meets_where_it_did(trial, base, pair, frames, rigid, rule.allowed) \
        or len(rule.allowed.banned(pair, trial.overlaps_in(pair[0], pair[1], frames, rigid))) > 0
    if hits and rule.alone is None:
        return False
    if eg.leaves_stage(trial, base, sorted(moved), frames):
        return False
    if rule.alone is not None:
        return rule.alone.take(trial, hits)
    rigid.update(trial.rigid([d for d in involved if d not in pair], frames))
    others = [p for p in pairs if p != tuple(pair) and (p[0] in moved or p[1] in moved)]
    now = {p: len(rule.allowed.banned(p, trial.overlaps_in(p[0], p[1], frames, rigid))) for p in others}
    if not any(now.values()):
        return True
    lo, hi = int(frames[0]), int(frames[-1]) + 1

    def was(p):
        f = rule.allowed.banned(p, base.pair_overlaps(*p))
        return int(np.count_nonzero((f >= lo) & (f < hi)))

    before = {p: was(p) for p in now}
    if all(n <= before[p] for p, n in now.items()):
        return True
    # A trade: other pairs may overlap more (or newly) if the period's overlap frames, the
    # pair's own included, come down: each trade lowers that count, so trading ends.
    return rule.trade and sum(now.values()) < sum(before.values()) + was(tuple(pair))


def _meets_where_it_did(trial: Layout, base: Layout, pair, frames, rigid, allowed) -> bool:
    """Whether ``trial`` leaves ``pair`` overlapping (where not allowed) in one of the ``frames``
    (sorted) in which it overlapped in ``base`` (remembered there; none when not), the pair moved
    by ``rigid`` (at ``frames``). Bodies overlap frame by frame, so these frames answer as the
    whole of ``frames`` would at them: a yes is its yes."""
    known = base.known_overlaps(*pair)
    if known is None:
        return False
    at = np.intersect1d(allowed.banned(pair, known), frames, assume_unique=True)
    if len(at) == 0:
        return False
    k = np.searchsorted(frames, at)
    cut = {d: (rigid[d][0][k], rigid[d][1][k]) for d in pair}  # the placed centres computed at these frames
    return len(allowed.banned(pair, trial.overlaps_in(pair[0], pair[1], at, cut))) > 0


def _held(layout: Layout, k: int) -> tuple:
    """The dancers keyframe ``k`` holds on their spots (``Formation.held``)."""
    return sorted(layout.formations, key=lambda f: f.bar)[k].held


def _swap_travels(layout: Layout, new: dict) -> list:
    return [new.get((tr.dancer, tr.keyframe), tr) for tr in layout.travels]


def _try_stagger(layout, pair, k, span, rule):
    i, j = pair
    trs = {tr.dancer: tr for tr in layout.travels if tr.keyframe == k and tr.dancer in pair}
    if len(trs) < 2:
        return None
    w0, w1 = trs[i].window
    cut = STAGGER_SHARE * (w1 - w0)
    for first, second in ((i, j), (j, i)):
        if first in _held(layout, k):  # arriving early would move its anchor (Formation.held)
            continue
        new = {(first, k): replace(trs[first], t0=w0, t1=w0 + cut),
               (second, k): replace(trs[second], t0=w1 - cut, t1=w1)}
        if ln.too_fast(trs, {d: tr for (d, _), tr in new.items()}):
            continue
        trial = replace(layout, travels=_swap_travels(layout, new))
        if _clears(trial, layout, pair, pair, span, rule):
            return trial, {"first": first, "second": second}
    return None


def _timings(layout, pair, k):
    """The pair's travels as they are, then staggered each way: ``[(travels by dancer, first)]``."""
    i, j = pair
    trs = {tr.dancer: tr for tr in layout.travels if tr.keyframe == k and tr.dancer in pair}
    out = [(trs, None)]
    if len(trs) == 2:
        w0, w1 = trs[i].window
        cut = STAGGER_SHARE * (w1 - w0)
        for first, second in ((i, j), (j, i)):
            if first in _held(layout, k):
                continue
            new = {first: replace(trs[first], t0=w0, t1=w0 + cut), second: replace(trs[second], t0=w1 - cut, t1=w1)}
            if not ln.too_fast(trs, new):
                out.append((new, first))
    return out


def _try_curve(layout, pair, k, span, rule):
    """Bend one or both paths (each side, growing bulges), on the travels' own timing first and
    then staggered: ``(layout, params)`` or None."""
    i, j = pair
    for b in BENDS_M:
        for trs, first in _timings(layout, pair, k):
            for bi, bj in ((b, b), (b, -b), (-b, b), (-b, -b), (b, 0), (-b, 0), (0, b), (0, -b)):
                bends = {d: bend for d, bend in ((i, bi), (j, bj)) if bend and d in trs and trs[d].changes_spot}
                if len(bends) < sum(1 for v in (bi, bj) if v):
                    continue  # a dancer standing still has no path to bend (the same trial without it is tried)
                new = {(d, k): replace(tr, bend_m=tr.bend_m + bends.get(d, 0.0)) for d, tr in trs.items()}
                trial = replace(layout, travels=_swap_travels(layout, new))
                if _clears(trial, layout, pair, pair, span, rule):
                    params = {"bends_m": bends}
                    if first is not None:
                        params.update(first=first, second=j if first == i else i)
                    return trial, params
    return None


def _spread(layout: Layout, k: int, factor: float, stage: st.Stage):
    forms = sorted(layout.formations, key=lambda f: f.bar)
    spots = st.widened(forms[k].spots, factor, held=forms[k].held)
    if not stage.holds(spots):
        return None
    return _with_spots(layout, forms, k, spots)


def _with_spots(layout: Layout, forms, k: int, spots):
    forms = list(forms)
    forms[k] = replace(forms[k], spots=spots)
    trs = []
    for tr in layout.travels:
        if tr.keyframe == k:
            tr = replace(tr, end=spots[tr.dancer])
        elif tr.keyframe == k + 1:
            tr = replace(tr, start=spots[tr.dancer])
        trs.append(tr)
    return replace(layout, formations=forms, travels=trs)


def _try_widen(layout, pair, k, span, rule, stage):
    """``(layout, params)``, or ``(None, reason)`` when no spread within the stage clears it."""
    forms = sorted(layout.formations, key=lambda f: f.bar)
    a, b = forms[k].spots[pair[0]], forms[k].spots[pair[1]]
    if np.hypot(a.x - b.x, a.z - b.z) < SAME_SPOT_M:
        return None, "same_spot"
    everyone = range(len(layout.local))
    for factor in WIDEN_FACTORS:
        trial = _spread(layout, k, factor, stage)
        if trial is None:
            break
        if _clears(trial, layout, pair, everyone, span, rule):
            return trial, {"factor": factor}
    got = _try_apart(layout, pair, k, span, rule, stage)  # the formation cannot spread further: only these two
    return got if got is not None else (None, "stage_too_small")


def _try_apart(layout, pair, k, span, rule, stage, parted=False):
    """The pair's spots moved apart (:func:`_apart`, ``parted`` or not): ``(layout, params)`` or None."""
    for apart in APART_M:
        trial = _apart(layout, k, pair, apart, stage, parted)
        if trial is None:
            break
        if _clears(trial, layout, pair, range(len(layout.local)), span, rule):
            return trial, {"apart_m": apart, **({"parted": True} if parted else {})}
    return None


def _apart(layout: Layout, k: int, pair, distance: float, stage: st.Stage, parted: bool = False):
    """The layout with the pair's spots of keyframe ``k`` moved ``distance`` m further apart;
    ``parted``: the formation opened between them, every spot beyond either of the two (along the
    line through them) moved with it, so no two spots come nearer (the pair's neighbours in a
    line are not squeezed)."""
    forms = sorted(layout.formations, key=lambda f: f.bar)
    spots = list(forms[k].spots)
    a, b = spots[pair[0]], spots[pair[1]]
    held = [d in forms[k].held for d in pair]
    if all(held):
        return None
    v = np.array([b.x - a.x, b.z - a.z])
    if np.hypot(*v) < SAME_SPOT_M:
        return None
    v = distance * v / np.hypot(*v) / (1 if any(held) else 2)  # a held spot stays: the other goes all the way
    along = np.array([(s.x - a.x) * v[0] + (s.z - a.z) * v[1] for s in spots])
    beyond_a = along <= 0 if parted else np.arange(len(spots)) == pair[0]
    beyond_b = along >= along[pair[1]] if parted else np.arange(len(spots)) == pair[1]
    for d, s in enumerate(spots):
        if d in forms[k].held:
            continue
        if beyond_a[d] and not held[0]:
            spots[d] = replace(s, x=float(s.x - v[0]), z=float(s.z - v[1]))
        elif beyond_b[d] and not held[1]:
            spots[d] = replace(s, x=float(s.x + v[0]), z=float(s.z + v[1]))
    if not stage.holds(spots):
        return None
    return _with_spots(layout, forms, k, tuple(spots))


def _tethered(layout: Layout, pair, span, share: float, periods) -> Layout:
    """The pair held ``share`` nearer their spots over ``span`` (a period), let go over the next
    travel (the offset is 0 again at its arrival, so nothing jumps)."""
    a, b = span
    after = b
    while after < layout.n_frames and periods.travel[after]:
        after += 1
    tethers = list(layout.tethers)
    held = () if periods.travel[a] else _held(layout, int(periods.keyframe[a]))
    for d in pair:
        if d in held:  # a group move's member dances its capture's own travel
            continue
        w = tethers[d].copy()
        w[a:b] = np.maximum(w[a:b], share)
        if after > b:
            u = (np.arange(b, after) - b + 1) / (after - b + 1)
            fade = share * (1 - smootherstep(u))
            w[b:after] = np.maximum(w[b:after], fade)
        tethers[d] = w
    return replace(layout, tethers=tethers)


def _try_tether(layout, pair, k, span, rule, periods, stage, spread=True):
    """Tether the pair, alone and then (``spread``) with the keyframe spread as in :func:`_try_widen`."""
    everyone = range(len(layout.local))
    for share in TETHER_SHARES:
        trial = _tethered(layout, pair, span, share, periods)
        if _clears(trial, layout, pair, everyone, span, rule):
            return trial, {"share": share}
    if not spread:
        return None
    for share in TETHER_SHARES:
        for factor in WIDEN_FACTORS:
            spread = _spread(layout, k, factor, stage)
            if spread is None:
                break
            trial = _tethered(spread, pair, span, share, periods)
            if _clears(trial, layout, pair, everyone, span, rule):
                return trial, {"share": share, "factor": factor}
    return None


@dataclass(frozen=True)
class _Rule:
    """What a fix must respect: the pairs ``allowed`` to touch, and whether it may ``trade``
    (see :func:`_clears`); ``alone``: when only the pair itself must come clear, what takes
    such a trial (``take(trial, hits)``: a chain's first step, :class:`_Followed`; a count,
    :class:`_Lowest`; the n-th, :class:`_Nth`)."""

    allowed: set
    trade: bool
    progress: object = None  # cancelled before every trial (engine.progress)
    alone: object = None


class _Lowest:
    """Counts every trial's overlap frames in the period (every pair's), none taken: ``best`` the
    index of the trial with the fewest (the first of equals) and ``frames`` its count."""

    def __init__(self, span, allowed):
        self.span, self.allowed, self.seen, self.best, self.frames = span, allowed, 0, None, None

    def take(self, trial, hits: bool) -> bool:
        total = _period_total(trial, self.span, self.allowed)
        if self.frames is None or total < self.frames:
            self.best, self.frames = self.seen, total
        self.seen += 1
        return False


class _Nth:
    """Takes the ``n``-th trial (0 the first)."""

    def __init__(self, n: int):
        self.n = n

    def take(self, trial, hits: bool) -> bool:
        self.n -= 1
        return self.n < 0


def _period_total(layout: Layout, span, allowed) -> int:
    """Every pair's overlap frames (not allowed to touch) in the period ``span``, all together:
    :func:`_period_overlaps` summed, measured at the period's frames alone."""
    frames = _check_frames(layout, span)
    n = len(layout.local)
    rigid = layout.rigid(range(n), frames)
    return sum(len(allowed.banned((i, j), layout.overlaps_in(i, j, frames, rigid)))
               for i in range(n) for j in range(i + 1, n) if (i, j) not in allowed)


def _lower(layout, pair, kind, k, span, allowed, periods, stage, hold_on_spot, progress=None):
    """Where nothing clears the pair, the trial that leaves the period fewest overlap frames in all
    (every pair's), when that is fewer than now: ``(layout, params, kind, frames after)`` or None.
    Each such step lowers the count, so meeting the pair again ends."""
    now = _period_total(layout, span, allowed)
    seen = _Lowest(span, allowed)
    _fix(layout, pair, kind, k, span, _Rule(allowed, False, progress, seen), periods, stage, hold_on_spot)
    if seen.frames is None or seen.frames >= now:
        return None
    got = _fix(layout, pair, kind, k, span, _Rule(allowed, False, progress, _Nth(seen.best)), periods, stage,
               hold_on_spot)
    return got[0], got[1], got[2], seen.frames


def _fix(layout, pair, kind, k, span, rule, periods, stage, hold_on_spot):
    """The first fix in the solver's order (see the module doc): ``(layout, params, kind, reason)``,
    the layout None when nothing clears the pair."""
    fixed, params, kind_done, reason = None, None, None, "no_fix"
    if kind == "travel":
        for name, attempt in (("stagger", _try_stagger), ("curve", _try_curve)):
            got = attempt(layout, pair, k, span, rule)
            if got is not None:
                return got[0], got[1], name, None
    if kind == "hold" and not hold_on_spot:  # dances drifting into each other on their spots
        got = _try_tether(layout, pair, k, span, rule, periods, stage, spread=False)
        if got is not None:
            return got[0], got[1], "tether", None
    trial, out = _try_widen(layout, pair, k, span, rule, stage)
    if trial is not None:
        return trial, out, "widen", None
    if kind == "hold" or out == "same_spot":
        reason = out
    if not hold_on_spot:
        got = _try_tether(layout, pair, k, span, rule, periods, stage)
        if got is not None:
            return got[0], got[1], "tether", None
    return fixed, params, kind_done, reason


def _period_overlaps(layout: Layout, span, allowed) -> dict:
    """Each pair's overlap frames (not allowed to touch) in the period ``span``, checked as a fix is."""
    frames = _check_frames(layout, span)
    lo, hi = int(frames[0]), int(frames[-1]) + 1
    n = len(layout.local)
    out = {}
    for p in ((i, j) for i in range(n) for j in range(i + 1, n) if (i, j) not in allowed):
        f = allowed.banned(p, layout.pair_overlaps(*p))
        out[p] = int(np.count_nonzero((f >= lo) & (f < hi)))
    return out


def _chain(layout, pair, kind, k, span, allowed, periods, stage, hold_on_spot, progress=None):
    """Two pairs in each other's way, where no one fix clears the pair without another pair
    overlapping more: a fix that clears the pair alone (each in the solver's order, every one:
    in a crossing of six the small bends that clear a pair push one of it into a neighbour's
    lane, and the bend that goes round them may be the 15th; record 041), then a fix of each
    pair it made overlap more (at most :data:`CHAIN_PAIRS`), each kept only if the period's overlap frames come down in all.
    ``(layout, [(kind, pair, params, frames before)])`` or None."""
    followed = _Followed(layout, kind, k, span, allowed, periods, stage, hold_on_spot, progress)
    first = _fix(layout, pair, kind, k, span, _Rule(allowed, False, progress, followed), periods, stage, hold_on_spot)
    if first[0] is None:
        return None
    return followed.layout, [(first[2], pair, first[1], followed.before[tuple(pair)])] + followed.done


class _Followed:
    """:func:`_chain`'s first steps, taken in one pass over the solver's order: each trial that clears
    the pair alone is followed by fixes of the pairs it put in the way, and the first whose chain
    lowers the period's overlap frames is taken (``layout`` the chain's end, ``done`` its followers)."""

    def __init__(self, layout, kind, k, span, allowed, periods, stage, hold_on_spot, progress):
        self.args = kind, k, span, allowed, periods, stage, hold_on_spot, progress
        self.before = _period_overlaps(layout, span, allowed)
        self.layout, self.done = None, []

    def take(self, trial, hits: bool) -> bool:
        if hits:
            return False
        kind, k, span, allowed, periods, stage, hold_on_spot, progress = self.args
        now = _period_overlaps(trial, span, allowed)
        worse = sorted((p for p in now if now[p] > self.before[p]), key=lambda p: -now[p])
        if len(worse) > CHAIN_PAIRS:
            return False
        done = []
        for q in worse:
            got = _fix(trial, q, kind, k, span, _Rule(allowed, False, progress), periods, stage, hold_on_spot)
            if got[0] is None:
                return False
            done.append((got[2], q, got[1], now[q]))
            trial = got[0]
            now = _period_overlaps(trial, span, allowed)
        if sum(now.values()) >= sum(self.before.values()):
            return False
        self.layout, self.done = trial, done
        return True


def _first_conflict(layout: Layout, periods: Periods, allowed, given_up, cache: dict, dirty, previous=None,
                    progress=None):
    """The earliest overlap not given up on: ``(frame, pair, kind, keyframe, span, frames in span)``.
    ``cache`` holds each pair's overlapping frames; pairs with a ``dirty`` dancer are measured
    again, where their placement changed since the ``previous`` layout (``progress``: cancelled
    before each)."""
    n = len(layout.local)
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n) if (i, j) not in allowed]
    stale = [p for p in pairs if p not in cache or p[0] in dirty or p[1] in dirty]
    for i, j in stale:
        if progress is not None:
            progress.check()
        cache[(i, j)] = allowed.banned((i, j), layout.pair_overlaps(i, j, since=previous, before=cache.get((i, j))))
    best = None
    for pair in pairs:
        frames = cache[pair]
        if len(frames) == 0:
            continue
        open_ = _not_given_up(pair, frames, periods, given_up)
        if not open_.any():
            continue
        f = int(frames[np.argmax(open_)])
        if best is None or f < best[0]:
            kind, k, span = periods.at(f)
            count = int(np.sum((frames >= span[0]) & (frames < span[1])))
            best = (f, pair, kind, k, span, count)
    return best


def _not_given_up(pair, frames: np.ndarray, periods: Periods, given_up) -> np.ndarray:
    """``(len(frames),)`` bool: whether each of ``pair``'s overlap ``frames`` lies in a period (its
    kind and keyframe) not in ``given_up``: asked once per period the frames cover, not per frame."""
    if not given_up:
        return np.ones(len(frames), dtype=bool)
    travel, key = periods.travel[frames], periods.keyframe[frames]
    found, at = np.unique(np.stack([travel.astype(np.int64), key]), axis=1, return_inverse=True)
    open_ = np.array([(pair, "travel" if t else "hold", int(k)) not in given_up for t, k in found.T], dtype=bool)
    return open_[np.ravel(at)]


def _still_unsolved(layout: Layout, periods: Periods, unsolved, allowed) -> list:
    """The conflicts given up on that a later fix did not clear, with their frames counted again."""
    if not unsolved:
        return []
    out = []
    for u in unsolved:
        frames = allowed.banned(u.pair, layout.pair_overlaps(*u.pair))
        same = (periods.travel[frames] == (u.period == "travel")) & (periods.keyframe[frames] == u.keyframe)
        if same.any():
            out.append(replace(u, frames=int(same.sum())))
    return out


def _meet(layout, pair, kind, k, span, allowed, periods, stage, hold_on_spot, progress):
    """The pair met in the solver's order: a fix, a trade, a parting, a chain, a lowering step (see the module
    doc). ``(layout, params, kind, reason, chained)``: the layout None when nothing clears or lowers
    it; ``chained``: :func:`_chain`'s answer, when a chain did."""
    fixed, params, kind_done, reason = _fix(layout, pair, kind, k, span, _Rule(allowed, False, progress), periods, stage,
                                            hold_on_spot)
    if fixed is None:  # two pairs in each other's way: let one gain what the other loses
        fixed, params, kind_done, _ = _fix(layout, pair, kind, k, span, _Rule(allowed, True, progress), periods, stage,
                                           hold_on_spot)
    if fixed is None:  # the formation opened between the two, its neighbours not squeezed (record 041)
        got = _try_apart(layout, pair, k, span, _Rule(allowed, False, progress), stage, parted=True)
        if got is not None:
            fixed, params, kind_done = got[0], got[1], "widen"
    if fixed is None:  # a fix that clears the pair, then one of the pair it puts in the way
        chained = _chain(layout, pair, kind, k, span, allowed, periods, stage, hold_on_spot, progress)
        if chained is not None:
            return None, None, None, reason, chained
    if fixed is None:  # no fix clears it: the one that leaves fewest frames, the pair met again
        lowered = _lower(layout, pair, kind, k, span, allowed, periods, stage, hold_on_spot, progress)
        if lowered is not None:
            fixed, params, kind_done = lowered[0], {**lowered[1], "frames_left": lowered[3]}, lowered[2]
    return fixed, params, kind_done, reason, None


def _met(layout, pair, kind, k, span, allowed, periods, stage, hold_on_spot, progress):
    """:func:`_meet` (the solver's order) on the stage, then, where nothing on it clears or lowers the
    pair, with its edges let go (:data:`OPEN_STAGE`; the fixes kept marked ``off_stage``, the layout
    put back on the stage)."""
    fixed, params, kind_done, reason, chained = _meet(layout, pair, kind, k, span, allowed, periods, stage,
                                                     hold_on_spot, progress)
    if fixed is not None or chained is not None:
        return fixed, params, kind_done, reason, chained
    fixed, params, kind_done, open_reason, chained = _meet(replace(layout, stage=OPEN_STAGE), pair, kind, k, span,
                                                          allowed, periods, stage, hold_on_spot, progress)
    reason = open_reason or reason  # a pair neither clears keeps the open order's reason
    if fixed is not None:
        fixed, params = replace(fixed, stage=layout.stage), {**params, "off_stage": True}
    if chained is not None:
        chained = (replace(chained[0], stage=layout.stage),
                   [(kd, p, {**pr, "off_stage": True}, fb) for kd, p, pr, fb in chained[1]])
    return fixed, params, kind_done, reason, chained


def _resolve(layout, frame, pair, kind, k, span, allowed, periods, stage, hold_on_spot, progress):
    """The conflict first overlapping at ``frame`` met in turn by the solver's order (:func:`_met`, on
    the stage and off it), in the period before when it starts within that period's checked frames
    (a travel's fixes cannot move anyone in its first frames: the paths leave the spots slowly):
    :func:`_meet`'s answer (the reason its own period's order gave) and the keyframe whose period the
    fix kept is in."""
    fixed, params, kind_done, reason, chained = _met(layout, pair, kind, k, span, allowed, periods, stage,
                                                     hold_on_spot, progress)
    if fixed is not None or chained is not None:
        return fixed, params, kind_done, reason, chained, k
    if span[0] > 0 and frame < span[0] + _pad(layout):
        kind_before, at, span_before = periods.at(span[0] - 1)
        got = _met(layout, pair, kind_before, at, span_before, allowed, periods, stage, hold_on_spot, progress)
        if got[0] is not None or got[4] is not None:
            return (*got[:3], reason, got[4], at)
    return None, None, None, reason, None, k


def _lanes(forms, bar_beats, fps: float, reach=None, allowed=frozenset(), progress=None, edge=None):
    """The travels with lanes planned on the dots (:mod:`engine.group.lanes`), and each lane as an
    :class:`Action`; a keyframe's held dancers keep their travels, pairs ``allowed`` to touch (all
    song or in a window: a group move's members) are left to the body solver, and no lane takes a
    root further off ``edge``'s stage (:class:`engine.group.lanes.Edge`). Planned one keyframe at
    a time (each keyframe's lanes are its own), ``progress`` cancelled between them."""
    skip = set(allowed) | set(getattr(allowed, "windows", {}))
    held = {k: f.held for k, f in enumerate(forms)}
    travels, lanes = st.travels(forms, bar_beats), []
    for k in sorted({tr.keyframe for tr in travels}):
        if progress is not None:
            progress.check()
        got, more = ln.plan_lanes([tr for tr in travels if tr.keyframe == k], fps, reach=reach, held=held, skip=skip,
                                  edge=edge)
        new = {(tr.dancer, tr.keyframe): tr for tr in got}
        travels, lanes = [new.get((tr.dancer, tr.keyframe), tr) for tr in travels], lanes + more
    starts = np.asarray(bar_beats)[:, 0]
    actions = []
    for k, pair, params, (frames, first_s, lane_m) in lanes:
        bar = bar_at(starts, first_s)
        kind = "curve" if "bends_m" in params else "stagger"
        actions.append(Action(kind=kind, bar=bar, pair=pair, keyframe=k, frames_before=frames,
                              params={**params, "lane_m": round(lane_m, 2)}))
    return travels, actions


def solve(motions, formations, bar_beats, fps: float, *, contacts=(), hold_on_spot=False,
          stage: st.Stage | None = None, lanes=True, contact_windows=None, progress=None) -> Solved:
    """Place ``motions`` (canonical, one per dancer, the song's frames) on ``formations`` over the
    song's ``bar_beats (N, 5)`` and keep bodies apart (see the module doc). ``contacts``: pairs
    allowed to touch; ``contact_windows``: pair → frames ``[(first, stop)]`` it may touch in only;
    ``lanes``: plan each formation change's paths on the dots first
    (:mod:`engine.group.lanes`); ``progress``: cancelled between the overlaps it fixes."""
    stage = stage or st.Stage()
    check = progress.check if progress is not None else (lambda: None)
    forms = sorted(formations, key=lambda f: f.bar)
    n_frames = motions[0].n_frames
    once: dict = {}  # dancers on one render (unison, mirror) share its motion: measured once
    for m in motions:
        if id(m) not in once:
            check()
            b = bd.body(m)
            once[id(m)] = b, ln.body_reach(b, m.root_pos[:, [0, 2]])
    local = [once[id(m)][0] for m in motions]
    reach = np.stack([once[id(m)][1] for m in motions])
    allowed = bd.Allowed(contacts, contact_windows)
    check()
    layout = Layout(formations=forms, travels=st.travels(forms, bar_beats), local=local,
                     roots=[m.root_pos[:, [0, 2]] for m in motions], n_frames=n_frames, fps=fps,
                     hold_on_spot=hold_on_spot, tethers=[np.zeros(n_frames) for _ in motions], stage=stage)
    starts = frame_ceil(np.asarray(bar_beats)[:, 0], fps)
    periods = periods_of(layout)  # the keyframes' counts: no lane nor fix moves them
    layout, actions = eg.onto_stage(layout, periods, _tethered, TETHER_SHARES, starts)
    if lanes:
        travels, lane_actions = _lanes(forms, bar_beats, fps, reach, allowed, progress, edge=eg.own_travel(layout))
        layout, actions = replace(layout, travels=travels), actions + lane_actions
    unsolved, given_up, cache, dirty = [], set(), {}, set(range(len(motions)))
    previous = None
    for _ in range(MAX_ROUNDS):
        check()
        c = _first_conflict(layout, periods, allowed, given_up, cache, dirty, previous, progress)
        dirty, previous = set(), layout
        if c is None:
            break
        frame, pair, kind, k, span, count = c
        bar = bar_at(starts, frame)
        fixed, params, kind_done, reason, chained, at = _resolve(layout, frame, pair, kind, k, span, allowed, periods,
                                                                 stage, hold_on_spot, progress)
        if chained is not None:
            layout = chained[0]
            dirty = set(range(len(motions)))
            actions += [Action(kind=kd, bar=bar, pair=p, keyframe=at, frames_before=fb, params=pr)
                        for kd, p, pr, fb in chained[1]]
            continue
        if fixed is None:  # the open order's reason: nothing clears the pair, on the stage or off it
            given_up.add((pair, kind, k))
            unsolved.append(Unsolved(bar=bar, pair=pair, keyframe=k, period=kind, reason=reason, frames=count))
            continue
        layout = fixed
        spread = kind_done == "widen" or "factor" in params  # every dancer's spot may have moved
        dirty = set(range(len(motions))) if spread else set(pair)
        actions.append(Action(kind=kind_done, bar=bar, pair=pair, keyframe=at, frames_before=count, params=params))
    check()
    unsolved = _still_unsolved(layout, periods, unsolved, allowed)
    check()
    tracks = st.spot_tracks(layout.formations, layout.travels, n_frames, fps)
    arrivals = [st.arrival_frames(layout.formations, layout.travels, d, n_frames, fps) for d in range(len(motions))]
    placed = [check() or st.place(m, tracks[d], arrivals[d], hold_on_spot=hold_on_spot, tether=layout.tethers[d])
              for d, m in enumerate(motions)]
    return Solved(motions=placed, formations=layout.formations, travels=layout.travels, tracks=tracks,
                  arrivals=arrivals, actions=actions, unsolved=unsolved, tethers=layout.tethers)
