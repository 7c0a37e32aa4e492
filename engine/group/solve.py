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
   then with the keyframe spread as in 3.

No fix may take a dancer's root further past the stage's edges than it was, and before any
pair is met a dancer whose own dance carries it off is tethered (:mod:`engine.group.edges`).
When no fix clears the pair (nor a trade or a chain, see :func:`_chain`), the trial that leaves
the period fewest overlap frames in all is kept if that is fewer than now, and the pair is met
again from there (a bend clears a crosser's pass, then a wider spacing its arrival); each such
step lowers the count, so it ends. A conflict nothing lowers is reported as :class:`Unsolved`
(bar, pair, reason) and left as it is; every fix kept is an :class:`Action`. Records are plain (codes, numbers, an English
``text``) so the editor can show them in its own words. Bodies are computed once per dancer
in the dance's own frame; each candidate only turns and moves them (``bodies.moved``).
"""
from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field, replace

import numpy as np

from engine.dance.compose import frame_ceil
from engine.group import bodies as bd
from engine.group import edges as eg
from engine.group import lanes as ln
from engine.group import stage as st
from engine.group.solved import REASONS, Action, Solved, Unsolved  # noqa: F401 (REASONS: the editor's codes)

STAGGER_SHARE = 0.6  # each staggered travel takes this share of the counts
BENDS_M = (0.4, 0.7, 1.0, 1.4, 1.8, 2.2)
APART_M = (0.25, 0.5, 0.75, 1.0, 1.5)  # how far a pair's spots may be moved apart (each half of it)
TETHER_SHARES = (0.5, 0.75, 1.0)  # how much of the pair's own travel a tether takes out
WIDEN_FACTORS = (1.25, 1.5, 2.0, 2.5)
CHECK_PAD_S = 0.25  # a period is checked this much beyond its ends
SAME_SPOT_M = 0.05  # two spots closer than this cannot be widened apart
MAX_ROUNDS = 200
CHAIN_TRIES = 6  # fixes that clear a pair alone tried as a chain's first step (see _chain)
CHAIN_PAIRS = 2  # pairs such a fix may put in the way, each then fixed in turn
MEMO_PLACEMENTS = 256  # whole-song placements a solve keeps (3 min at 30 fps: 130 kB each)
MEMO_PAIRS = 4096
ENVELOPE_MARGIN_M = 1e-6  # two envelopes this much farther apart than the reaches are culled


@dataclass
class _Layout:
    """The mutable state of the solver: formations and travels, with the placed bodies they give."""

    formations: list
    travels: list
    local: list  # Body per dancer, in the dance's own frame
    roots: list  # (F, 2) root xz per dancer
    n_frames: int
    fps: float
    hold_on_spot: bool
    tethers: list  # (F,) per dancer: the share of its own travel taken out (see stage.placement)
    stage: st.Stage = field(default_factory=st.Stage)
    # Pairs a trial cleared but was refused for taking a dancer off the stage (:func:`_clears`),
    # shared by every layout of one solve and emptied for each conflict: its reason if it is left.
    refused: set = field(default_factory=set, repr=False, compare=False)

    # Whole-song placements and pair overlaps, shared by every layout of one solve and keyed by
    # what places a dancer (``key``): a trial places again only the dancers it changed.
    memo: dict = field(default_factory=dict, repr=False, compare=False)
    _keys: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def key(self, d: int) -> "_Key":
        """What places dancer ``d``: its first spot, its travels and its tether."""
        if not self._keys:  # every dancer's at once: one pass over the travels
            first = min(self.formations, key=lambda f: f.bar).spots
            trs = [[] for _ in self.local]
            for tr in self.travels:  # spots as their numbers: equal as the Spots are, hashed in C
                trs[tr.dancer].append((tr.keyframe, _spot(tr.start), _spot(tr.end), tr.t0, tr.t1, tr.bend_m))
            for i in range(len(self.local)):
                self._keys[i] = _Key((i, _spot(first[i]), tuple(trs[i]), self._tether_bytes(i)))
        return self._keys[d]

    def _tether_bytes(self, d: int) -> bytes:
        """Dancer ``d``'s tether as bytes, once per array: a trial shares the arrays of the
        dancers it does not tether (:func:`_tethered` copies, never writes in place), so its key
        reuses their bytes (and their hash, which bytes keep) instead of copying 43 kB a dancer."""
        w = self.tethers[d]
        got = self.memo.get("tether", {}).get(id(w))
        if got is not None and got[0] is w:
            return got[1]
        return self._remember("tether", id(w), (w, w.tobytes()), MEMO_PLACEMENTS)[1]

    def _remember(self, kind: str, key, value, limit: int):
        store = self.memo.setdefault(kind, OrderedDict())
        store[key] = value
        while len(store) > limit:
            store.popitem(last=False)
        return value

    def placement(self, d: int):
        """Dancer ``d``'s rigid move per frame over the whole song: ``(yaw (F,), shift (F, 2))``."""
        k = self.key(d)
        got = self.memo.get("place", {}).get(k)
        if got is None:
            track = st.spot_tracks(self.formations, self.travels, self.n_frames, self.fps, dancers=[d])[d]
            arr = st.arrival_frames(self.formations, self.travels, d, self.n_frames, self.fps)
            got = st.placement(track, self.roots[d], arr, hold_on_spot=self.hold_on_spot, tether=self.tethers[d])
            self._remember("place", k, got, MEMO_PLACEMENTS)
        return got

    def root_path(self, d: int) -> np.ndarray:
        """Dancer ``d``'s placed root on the floor over the whole song ``(F, 2)`` m."""
        k = self.key(d)
        got = self.memo.get("root", {}).get(k)
        if got is None:
            yaw, shift = self.placement(d)
            r, c, s = self.roots[d], np.cos(yaw), np.sin(yaw)
            got = np.stack([c * r[:, 0] + s * r[:, 1], -s * r[:, 0] + c * r[:, 1]], axis=1) + shift
            self._remember("root", k, got, MEMO_PLACEMENTS)
        return got

    def rigid(self, dancers, frames) -> dict:
        """Each dancer's rigid move at ``frames`` (indices): ``{d: (yaw (n,), shift (n, 2))}``, cut
        from its remembered whole-song placement, or computed at those frames alone."""
        frames = np.asarray(frames, dtype=np.int64)
        cut = slice(int(frames[0]), int(frames[-1]) + 1) if _contiguous(frames) else frames
        out, todo = _Rigid(), []
        for d in dancers:
            got = self.memo.get("place", {}).get(self.key(d))
            if got is not None:
                out[d] = (got[0][cut], got[1][cut])
                out.whole[d] = cut
            else:
                todo.append(d)
        if todo:
            tracks = st.spot_tracks(self.formations, self.travels, self.n_frames, self.fps, dancers=todo,
                                    frames=frames)
            for d in todo:
                arr = st.arrival_frames(self.formations, self.travels, d, self.n_frames, self.fps)
                root = self.roots[d]
                out[d] = st.placement(tracks[d], root[frames], arr, hold_on_spot=self.hold_on_spot, root_at=root,
                                      tether=self.tethers[d][frames])
        return out

    def overlaps_in(self, i: int, j: int, frames, rigid: dict) -> np.ndarray:
        """The ``frames`` (indices) in which ``i`` and ``j``, moved by ``rigid`` (:meth:`rigid` at
        those frames), overlap: the bodies' bounding spheres placed first (a point each), the
        capsules only where the spheres meet."""
        frames = np.asarray(frames, dtype=np.int64)
        if len(frames) == 0:
            return frames
        whole = getattr(rigid, "whole", {})
        if i in whole and j in whole and self._apart_all_song(i, j):
            return frames[:0]

        def centre(d):
            if d in whole:  # cut from the dancer's placed centres over the song, computed once
                return self.placed_centres(d)[whole[d]]
            return _placed_centres(self.local[d].centre[frames], *rigid[d])

        gap = np.linalg.norm(centre(i) - centre(j), axis=1)
        near = np.nonzero(gap < self.local[i].reach[frames] + self.local[j].reach[frames])[0]
        if len(near) == 0:
            return frames[near]
        bi = bd.moved(bd.frames_of(self.local[i], frames[near]), rigid[i][0][near], rigid[i][1][near])
        bj = bd.moved(bd.frames_of(self.local[j], frames[near]), rigid[j][0][near], rigid[j][1][near])
        return frames[near[bd.overlap_frames(bi, bj)]]

    def placed_centres(self, d: int) -> np.ndarray:
        """Dancer ``d``'s bounding-sphere centres placed on the stage over the whole song ``(F, 3)``
        m (by :meth:`placement`), once per placement: each pair it is in cuts them."""
        k = self.key(d)
        got = self.memo.get("centre", {}).get(k)
        if got is None:
            got = _placed_centres(self.local[d].centre, *self.placement(d))
            self._remember("centre", k, got, MEMO_PLACEMENTS)
        return got

    def envelope(self, d: int) -> tuple:
        """Where dancer ``d``'s body can be over the whole song: ``(lo (2,), hi (2,), reach)``, the
        floor box of its placed centres and its largest reach, m."""
        k = self.key(d)
        got = self.memo.get("envelope", {}).get(k)
        if got is None:
            c = self.placed_centres(d)[:, [0, 2]]
            got = (c.min(axis=0), c.max(axis=0), float(self.local[d].reach.max()))
            self._remember("envelope", k, got, MEMO_PLACEMENTS)
        return got

    def _apart_all_song(self, i: int, j: int) -> bool:
        """Whether ``i`` and ``j`` can never touch: their envelopes' boxes are farther apart than
        the two largest reaches (a frame's centres are in the boxes, so their distance is at least
        the boxes', and the bounding spheres then never meet). ``ENVELOPE_MARGIN_M`` keeps
        rounding on the uncut side."""
        (lo_i, hi_i, r_i), (lo_j, hi_j, r_j) = self.envelope(i), self.envelope(j)
        gap = np.maximum(np.maximum(lo_j - hi_i, lo_i - hi_j), 0.0)
        return float(np.hypot(gap[0], gap[1])) > r_i + r_j + ENVELOPE_MARGIN_M

    def changed_frames(self, d: int, other: "_Layout") -> np.ndarray:
        """``(F,)`` bool: the frames in which dancer ``d`` stands otherwise than in ``other``."""
        if self.key(d) == other.key(d):
            return np.zeros(self.n_frames, dtype=bool)
        (y0, s0), (y1, s1) = other.placement(d), self.placement(d)
        return (y0 != y1) | np.any(s0 != s1, axis=1)

    def pair_overlaps(self, i: int, j: int, since: "_Layout | None" = None, before=None) -> np.ndarray:
        """Frames in which dancers ``i`` and ``j`` overlap over the whole song. ``since``: an
        earlier layout in which they overlapped in ``before``: only the frames in which either
        dancer stands otherwise are measured again (bodies overlap frame by frame)."""
        k = (self.key(i), self.key(j))
        got = self.memo.get("pair", {}).get(k)
        if got is not None:
            return got
        if since is None or before is None:
            got = self._overlaps_at(i, j, np.arange(self.n_frames))
        else:
            changed = self.changed_frames(i, since) | self.changed_frames(j, since)
            got = np.union1d(before[~changed[before]], self._overlaps_at(i, j, np.nonzero(changed)[0]))
        return self._remember("pair", k, got, MEMO_PAIRS)

    def _overlaps_at(self, i: int, j: int, frames: np.ndarray) -> np.ndarray:
        """The ``frames`` in which ``i`` and ``j`` overlap, from their whole-song placements."""
        if len(frames) == 0:
            return frames
        self.placement(i), self.placement(j)
        return self.overlaps_in(i, j, frames, self.rigid([i, j], frames))


def _spot(s: st.Spot) -> tuple:
    return (s.x, s.z, s.facing_deg)


def _placed_centres(c: np.ndarray, yaw: np.ndarray, shift: np.ndarray) -> np.ndarray:
    """Centres ``c (n, 3)`` in a dance's own frame turned by ``yaw (n,)`` and moved by ``shift (n, 2)``
    (as :func:`engine.group.bodies.moved` turns a body), frame by frame."""
    cs, sn = np.cos(yaw), np.sin(yaw)
    return np.stack([cs * c[:, 0] + sn * c[:, 2] + shift[:, 0], c[:, 1],
                     -sn * c[:, 0] + cs * c[:, 2] + shift[:, 1]], axis=1)


class _Rigid(dict):
    """:meth:`_Layout.rigid`'s answer, dancer → ``(yaw (n,), shift (n, 2))``; ``whole``: the dancers
    cut from their whole-song placement, each with its cut (a slice or the frames), whose placed
    centres and envelope are then read from the layout's memo."""

    def __init__(self):
        super().__init__()
        self.whole = {}

    def update(self, other):
        super().update(other)
        for d in other:
            self.whole.pop(d, None)
        self.whole.update(getattr(other, "whole", {}))


class _Key:
    """A dictionary key over a tuple whose hash is computed once (the travels of a dancer)."""

    __slots__ = ("value", "_hash")

    def __init__(self, value: tuple):
        self.value, self._hash = value, hash(value)

    def __hash__(self) -> int:
        return self._hash

    def __eq__(self, other) -> bool:
        return isinstance(other, _Key) and self._hash == other._hash and self.value == other.value


def _contiguous(frames: np.ndarray) -> bool:
    return len(frames) > 0 and int(frames[-1]) - int(frames[0]) + 1 == len(frames)


@dataclass(frozen=True)
class _Periods:
    """Each frame's period: ``travel (F,)`` bool, ``keyframe (F,)`` int, ``first``/``stop (F,)`` its frames.
    Travel windows are the keyframes' counts, the same for every dancer, and no fix moves them."""

    travel: np.ndarray
    keyframe: np.ndarray
    first: np.ndarray
    stop: np.ndarray

    def at(self, f: int):
        return ("travel" if self.travel[f] else "hold"), int(self.keyframe[f]), (int(self.first[f]), int(self.stop[f]))


def _periods(layout: _Layout) -> _Periods:
    n = layout.n_frames
    windows = sorted({(tr.keyframe, tr.window) for tr in layout.travels})
    travel = np.zeros(n, dtype=bool)
    key = np.zeros(n, dtype=np.int64)
    first = np.zeros(n, dtype=np.int64)
    stop = np.full(n, n, dtype=np.int64)
    hold_from, hold_key = 0, 0
    for k, (t0, t1) in windows:
        a, b = (int(v) for v in np.clip(frame_ceil(np.array([t0, t1]), layout.fps), 0, n))
        key[hold_from:a], first[hold_from:a], stop[hold_from:a] = hold_key, hold_from, a
        travel[a:b], key[a:b], first[a:b], stop[a:b] = True, k, a, b
        hold_from, hold_key = b, k
    key[hold_from:], first[hold_from:], stop[hold_from:] = hold_key, hold_from, n
    return _Periods(travel=travel, keyframe=key, first=first, stop=stop)


def _check_frames(layout: _Layout, span) -> np.ndarray:
    pad = int(round(CHECK_PAD_S * layout.fps))
    return np.arange(max(span[0] - pad, 0), min(span[1] + pad, layout.n_frames))


def _pairs_with(dancers, n, allowed):
    return [(i, j) for i in range(n) for j in range(i + 1, n)
            if (i in dancers or j in dancers) and (i, j) not in allowed]


def _clears(trial: _Layout, base: _Layout, pair, dancers, span, rule) -> bool:
    """Whether ``trial`` leaves ``pair`` apart over the period ``span`` without making any other
    pair among ``dancers`` overlap in more of its frames than ``base`` did (or, where ``rule``
    allows a trade, with fewer overlap frames there in all), and without taking anyone further
    off the stage (:func:`engine.group.edges.leaves_stage`; a trial that cleared the pair but
    would is noted in ``trial.refused``). A pair of dancers the trial did not move overlaps as in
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
    hits = len(rule.allowed.banned(pair, trial.overlaps_in(pair[0], pair[1], frames, rigid)))
    if hits and rule.alone is None:
        return False
    if eg.leaves_stage(trial, base, sorted(moved), frames):
        if not hits:
            trial.refused.add(tuple(pair))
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


def _held(layout: _Layout, k: int) -> tuple:
    """The dancers keyframe ``k`` holds on their spots (``Formation.held``)."""
    return sorted(layout.formations, key=lambda f: f.bar)[k].held


def _swap_travels(layout: _Layout, new: dict) -> list:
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


def _spread(layout: _Layout, k: int, factor: float, stage: st.Stage):
    forms = sorted(layout.formations, key=lambda f: f.bar)
    spots = st.widened(forms[k].spots, factor, held=forms[k].held)
    if not stage.holds(spots):
        return None
    return _with_spots(layout, forms, k, spots)


def _with_spots(layout: _Layout, forms, k: int, spots):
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
    for apart in APART_M:  # the formation cannot spread further: only these two move apart
        trial = _apart(layout, k, pair, apart, stage)
        if trial is None:
            break
        if _clears(trial, layout, pair, everyone, span, rule):
            return trial, {"apart_m": apart}
    return None, "stage_too_small"


def _apart(layout: _Layout, k: int, pair, distance: float, stage: st.Stage):
    """The layout with the pair's spots of keyframe ``k`` moved ``distance`` m further apart."""
    forms = sorted(layout.formations, key=lambda f: f.bar)
    spots = list(forms[k].spots)
    a, b = spots[pair[0]], spots[pair[1]]
    held = [d in forms[k].held for d in pair]
    if all(held):
        return None
    v = np.array([b.x - a.x, b.z - a.z])
    v = distance * v / np.hypot(*v) / (1 if any(held) else 2)  # a held spot stays: the other goes all the way
    if not held[0]:
        spots[pair[0]] = replace(a, x=float(a.x - v[0]), z=float(a.z - v[1]))
    if not held[1]:
        spots[pair[1]] = replace(b, x=float(b.x + v[0]), z=float(b.z + v[1]))
    if not stage.holds(spots):
        return None
    return _with_spots(layout, forms, k, tuple(spots))


def _tethered(layout: _Layout, pair, span, share: float, periods) -> _Layout:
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
            fade = share * (1 - u * u * u * (u * (6 * u - 15) + 10))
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
    (see :func:`_clears`); ``alone``: a :class:`_Pass`, when only the pair itself must come
    clear (the first step of a chain, :func:`_chain`)."""

    allowed: set
    trade: bool
    progress: object = None  # cancelled before every trial (engine.progress)
    alone: "_Pass | None" = None


class _Pass:
    """Passes over the first ``n`` trials that clear the pair alone: :func:`_fix` then returns the next."""

    def __init__(self, n: int):
        self.n = n

    def take(self, trial, hits: int) -> bool:
        if hits:
            return False
        self.n -= 1
        return self.n < 0


class _Lowest:
    """Counts every trial's overlap frames in the period (every pair's), none taken: ``best`` the
    index of the trial with the fewest (the first of equals) and ``frames`` its count."""

    def __init__(self, span, allowed):
        self.span, self.allowed, self.seen, self.best, self.frames = span, allowed, 0, None, None

    def take(self, trial, hits: int) -> bool:
        total = _period_total(trial, self.span, self.allowed)
        if self.frames is None or total < self.frames:
            self.best, self.frames = self.seen, total
        self.seen += 1
        return False


class _Nth:
    """Takes the ``n``-th trial (0 the first)."""

    def __init__(self, n: int):
        self.n = n

    def take(self, trial, hits: int) -> bool:
        self.n -= 1
        return self.n < 0


def _period_total(layout: _Layout, span, allowed) -> int:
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


def _period_overlaps(layout: _Layout, span, allowed) -> dict:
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
    overlapping more: a fix that clears the pair alone (the solver's order, the first
    :data:`CHAIN_TRIES`), then a fix of each pair it made overlap more (at most
    :data:`CHAIN_PAIRS`), each kept only if the period's overlap frames come down in all.
    ``(layout, [(kind, pair, params, frames before)])`` or None."""
    before = _period_overlaps(layout, span, allowed)
    for n in range(CHAIN_TRIES):
        first = _fix(layout, pair, kind, k, span, _Rule(allowed, False, progress, _Pass(n)), periods, stage, hold_on_spot)
        if first[0] is None:
            return None  # fewer trials clear the pair alone than n
        trial, done = first[0], [(first[2], pair, first[1], before[tuple(pair)])]
        now = _period_overlaps(trial, span, allowed)
        worse = sorted((p for p in now if now[p] > before[p]), key=lambda p: -now[p])
        if len(worse) > CHAIN_PAIRS:
            continue
        for q in worse:
            got = _fix(trial, q, kind, k, span, _Rule(allowed, False, progress), periods, stage, hold_on_spot)
            if got[0] is None:
                break
            done.append((got[2], q, got[1], now[q]))
            trial = got[0]
            now = _period_overlaps(trial, span, allowed)
        else:
            if sum(now.values()) < sum(before.values()):
                return trial, done
    return None


def _first_conflict(layout: _Layout, periods: _Periods, allowed, given_up, cache: dict, dirty, previous=None,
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
        kinds = np.where(periods.travel[frames], "travel", "hold")
        open_ = np.array([(pair, kd, int(k)) not in given_up for kd, k in zip(kinds, periods.keyframe[frames])])
        if not open_.any():
            continue
        f = int(frames[np.argmax(open_)])
        if best is None or f < best[0]:
            kind, k, span = periods.at(f)
            count = int(np.sum((frames >= span[0]) & (frames < span[1])))
            best = (f, pair, kind, k, span, count)
    return best


def _still_unsolved(layout: _Layout, periods: _Periods, unsolved, allowed) -> list:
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
        bar = int(np.clip(np.searchsorted(starts, first_s, side="right") - 1, 0, len(starts) - 1))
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
    layout = _Layout(formations=forms, travels=st.travels(forms, bar_beats), local=local,
                     roots=[m.root_pos[:, [0, 2]] for m in motions], n_frames=n_frames, fps=fps,
                     hold_on_spot=hold_on_spot, tethers=[np.zeros(n_frames) for _ in motions], stage=stage)
    starts = frame_ceil(np.asarray(bar_beats)[:, 0], fps)
    periods = _periods(layout)  # the keyframes' counts: no lane nor fix moves them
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
        bar = int(np.clip(np.searchsorted(starts, frame, side="right") - 1, 0, len(starts) - 1))
        layout.refused.clear()
        fixed, params, kind_done, reason = _fix(layout, pair, kind, k, span, _Rule(allowed, False, progress), periods, stage,
                                                hold_on_spot)
        if fixed is None:  # two pairs in each other's way: let one gain what the other loses
            fixed, params, kind_done, _ = _fix(layout, pair, kind, k, span, _Rule(allowed, True, progress), periods, stage,
                                               hold_on_spot)
        if fixed is None:  # a fix that clears the pair, then one of the pair it puts in the way
            chained = _chain(layout, pair, kind, k, span, allowed, periods, stage, hold_on_spot, progress)
            if chained is not None:
                layout = chained[0]
                dirty = set(range(len(motions)))
                actions += [Action(kind=kd, bar=bar, pair=p, keyframe=k, frames_before=fb, params=pr)
                            for kd, p, pr, fb in chained[1]]
                continue
        if fixed is None:  # no fix clears it: the one that leaves fewest frames, the pair met again
            lowered = _lower(layout, pair, kind, k, span, allowed, periods, stage, hold_on_spot, progress)
            if lowered is not None:
                fixed, params, kind_done = lowered[0], {**lowered[1], "frames_left": lowered[3]}, lowered[2]
        if fixed is None:
            if tuple(pair) in layout.refused and reason != "same_spot":
                reason = "off_stage"  # what would have kept them apart leaves the stage
            given_up.add((pair, kind, k))
            unsolved.append(Unsolved(bar=bar, pair=pair, keyframe=k, period=kind, reason=reason, frames=count))
            continue
        layout = fixed
        spread = kind_done == "widen" or "factor" in params  # every dancer's spot may have moved
        dirty = set(range(len(motions))) if spread else set(pair)
        actions.append(Action(kind=kind_done, bar=bar, pair=pair, keyframe=k, frames_before=count, params=params))
    check()
    unsolved = _still_unsolved(layout, periods, unsolved, allowed)
    check()
    tracks = st.spot_tracks(layout.formations, layout.travels, n_frames, fps)
    arrivals = [st.arrival_frames(layout.formations, layout.travels, d, n_frames, fps) for d in range(len(motions))]
    placed = [check() or st.place(m, tracks[d], arrivals[d], hold_on_spot=hold_on_spot, tether=layout.tethers[d])
              for d, m in enumerate(motions)]
    return Solved(motions=placed, formations=layout.formations, travels=layout.travels, tracks=tracks,
                  arrivals=arrivals, actions=actions, unsolved=unsolved, tethers=layout.tethers)
