"""The solver's layout: formations and travels, with the bodies they place, remembered.

:class:`Layout` is the mutable state of :func:`engine.group.solve.solve`: every dancer's
formations, travels and tether, the bodies in each dance's own frame, and what they give on
the stage, computed once and remembered by what places a dancer (``Layout.key``), so a trial
places again only the dancers it changed: the placements, placed roots and bounding-sphere
centres, each dancer's whole-song envelope (two dancers whose envelopes stay farther apart on the
floor than their reaches there are never measured frame by frame) and each pair's overlap frames.
:class:`Periods` names each frame's period (a travel into a keyframe, or a hold), which no fix
moves.
"""
from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from engine.dance.compose import frame_ceil
from engine.group import bodies as bd
from engine.group import stage as st

MEMO_PLACEMENTS = 256  # whole-song placements a solve keeps (3 min at 30 fps: 130 kB each)
MEMO_PAIRS = 4096
ENVELOPE_MARGIN_M = 1e-6  # two envelopes this much farther apart than the reaches are culled


@dataclass
class Layout:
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
        those frames), overlap: the bodies' bounding spheres and cylinders placed first (a point
        each), the capsules only where both meet (``bodies.near_frames``)."""
        frames = np.asarray(frames, dtype=np.int64)
        if len(frames) == 0:
            return frames
        whole = getattr(rigid, "whole", {})
        if i in whole and j in whole and self._apart_all_song(i, j):
            return frames[:0]

        def centre(d):
            if d in whole:  # cut from the dancer's placed centres over the song, computed once
                return self.placed_centres(d)[whole[d]]
            return placed_centres(self.local[d].centre[frames], *rigid[d])

        near = np.nonzero(bd.bounds_meet(centre(i), centre(j), self.local[i], self.local[j], frames))[0]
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
            got = placed_centres(self.local[d].centre, *self.placement(d))
            self._remember("centre", k, got, MEMO_PLACEMENTS)
        return got

    def envelope(self, d: int) -> tuple:
        """Where dancer ``d``'s body can be over the whole song: ``(lo (2,), hi (2,), reach)``, the
        floor box of its placed centres and its largest reach on the floor (``Body.reach_xz``), m."""
        k = self.key(d)
        got = self.memo.get("envelope", {}).get(k)
        if got is None:
            c = self.placed_centres(d)[:, [0, 2]]
            got = (c.min(axis=0), c.max(axis=0), float(self.local[d].reach_xz.max()))
            self._remember("envelope", k, got, MEMO_PLACEMENTS)
        return got

    def _apart_all_song(self, i: int, j: int) -> bool:
        """Whether ``i`` and ``j`` can never touch: their envelopes' boxes are farther apart than
        the two largest reaches on the floor (a frame's centres are in the boxes, so their floor
        distance is at least the boxes', and the bounding cylinders then never meet).
        ``ENVELOPE_MARGIN_M`` keeps rounding on the uncut side."""
        (lo_i, hi_i, r_i), (lo_j, hi_j, r_j) = self.envelope(i), self.envelope(j)
        gap = np.maximum(np.maximum(lo_j - hi_i, lo_i - hi_j), 0.0)
        return float(np.hypot(gap[0], gap[1])) > r_i + r_j + ENVELOPE_MARGIN_M

    def changed_frames(self, d: int, other: "Layout") -> np.ndarray:
        """``(F,)`` bool: the frames in which dancer ``d`` stands otherwise than in ``other``."""
        if self.key(d) == other.key(d):
            return np.zeros(self.n_frames, dtype=bool)
        (y0, s0), (y1, s1) = other.placement(d), self.placement(d)
        return (y0 != y1) | np.any(s0 != s1, axis=1)

    def pair_overlaps(self, i: int, j: int, since: "Layout | None" = None, before=None) -> np.ndarray:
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

    def known_overlaps(self, i: int, j: int) -> np.ndarray | None:
        """:meth:`pair_overlaps` when it is remembered (from this layout or one placing both
        dancers alike), else None: nothing is measured."""
        return self.memo.get("pair", {}).get((self.key(i), self.key(j)))

    def _overlaps_at(self, i: int, j: int, frames: np.ndarray) -> np.ndarray:
        """The ``frames`` in which ``i`` and ``j`` overlap, from their whole-song placements."""
        if len(frames) == 0:
            return frames
        self.placement(i), self.placement(j)
        return self.overlaps_in(i, j, frames, self.rigid([i, j], frames))


def _spot(s: st.Spot) -> tuple:
    return (s.x, s.z, s.facing_deg)


def placed_centres(c: np.ndarray, yaw: np.ndarray, shift: np.ndarray) -> np.ndarray:
    """Centres ``c (n, 3)`` in a dance's own frame turned by ``yaw (n,)`` and moved by ``shift (n, 2)``
    (as :func:`engine.group.bodies.moved` turns a body), frame by frame."""
    cs, sn = np.cos(yaw), np.sin(yaw)
    return np.stack([cs * c[:, 0] + sn * c[:, 2] + shift[:, 0], c[:, 1],
                     -sn * c[:, 0] + cs * c[:, 2] + shift[:, 1]], axis=1)


class _Rigid(dict):
    """:meth:`Layout.rigid`'s answer, dancer → ``(yaw (n,), shift (n, 2))``; ``whole``: the dancers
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
class Periods:
    """Each frame's period: ``travel (F,)`` bool, ``keyframe (F,)`` int, ``first``/``stop (F,)`` its frames.
    Travel windows are the keyframes' counts, the same for every dancer, and no fix moves them."""

    travel: np.ndarray
    keyframe: np.ndarray
    first: np.ndarray
    stop: np.ndarray

    def at(self, f: int):
        return ("travel" if self.travel[f] else "hold"), int(self.keyframe[f]), (int(self.first[f]), int(self.stop[f]))


def periods_of(layout: Layout) -> Periods:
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
    return Periods(travel=travel, keyframe=key, first=first, stop=stop)
