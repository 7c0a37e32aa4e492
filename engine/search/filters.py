"""Filters: a bar's search restricted to some of the library (issue 25, item 5).

A :class:`SearchFilter` names which segments a search may offer: those of some
takes (a *routine*, the takes danced together, is given as its takes:
:func:`routines`), of takes whose tempo lies in a range, only the mirrored
copies or only the originals, and (for the move map, a lasso) a set of segment
ids. The conditions combine with *and*; a condition left ``None`` restricts
nothing, so ``SearchFilter()`` is no filter at all.

What a filter changes, and what it does not (choices this module makes):

- It bars moves from *pages*. Marks, the moves shown so far and the evidence
  a press gave are the session's as before: a Good mark on a move the filter
  now leaves out still steers the pages (it says what the creator likes), and
  clearing the filter brings every move back with the marks as they were.
- The tempo is the take's, as the Library panel shows it (``TakeInfo.bpm``),
  inclusive at both ends; a mirrored copy has its original's.
- A filter matching nothing (or nothing unshown) gives an empty page; the
  session says how many segments the filter lets through
  (``SearchSession.filter_matches``), so a program can say why.

The mask is computed once per filter and library (a pass over the segment
table, ~0.1 s at 100,000 segments), never per press.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Iterable, Optional

import numpy as np

MIRROR_CHOICES = {None: "any", True: "mirrored", False: "unmirrored"}


def _ids(values) -> Optional[frozenset]:
    return None if values is None else frozenset(int(v) for v in values)


@dataclass(frozen=True)
class SearchFilter:
    """Which segments a search may offer (all conditions must hold).

    ``takes``: take ids (``TakeInfo.id``) or None for every take; ``bpm_min``,
    ``bpm_max``: the take's tempo range in BPM, inclusive (None: open);
    ``mirrored``: True only mirrored copies, False only originals, None both;
    ``segments``: segment ids (the move map's selection) or None for all."""

    takes: Optional[frozenset] = None
    bpm_min: Optional[float] = None
    bpm_max: Optional[float] = None
    mirrored: Optional[bool] = None
    segments: Optional[frozenset] = None

    def __post_init__(self):
        object.__setattr__(self, "takes", _ids(self.takes))
        object.__setattr__(self, "segments", _ids(self.segments))
        for name in ("bpm_min", "bpm_max"):
            v = getattr(self, name)
            if v is not None:
                v = float(v)
                if not math.isfinite(v) or v <= 0:
                    raise ValueError(f"{name} must be a positive number of BPM, got {v!r}")
                object.__setattr__(self, name, v)
        if self.bpm_min is not None and self.bpm_max is not None and self.bpm_min > self.bpm_max:
            raise ValueError(f"the tempo range is empty: {self.bpm_min:g} > {self.bpm_max:g} BPM")
        if self.mirrored not in MIRROR_CHOICES:
            raise ValueError(f"mirrored must be True, False or None, got {self.mirrored!r}")

    @classmethod
    def only_segments(cls, ids: Iterable[int]) -> "SearchFilter":
        """A filter to exactly these segment ids (the move map's lasso or region)."""
        return cls(segments=frozenset(int(i) for i in ids))

    def with_segments(self, ids: Optional[Iterable[int]]) -> "SearchFilter":
        """This filter, further restricted to segment ``ids`` (None: the segment condition dropped)."""
        return replace(self, segments=None if ids is None else frozenset(int(i) for i in ids))

    @property
    def restricts(self) -> bool:
        """Whether this filter leaves anything out at all (``SearchFilter()`` does not)."""
        return any(v is not None for v in (self.takes, self.bpm_min, self.bpm_max, self.mirrored, self.segments))

    def mask(self, library) -> np.ndarray:
        """``(N,) bool`` over the library's rows (``library.ids`` order): the
        segments this filter lets through. Conditions on takes, tempo and
        mirroring read ``library.segments`` and ``library.takes``; the segment
        condition only ``library.ids``."""
        ids = np.asarray(library.ids, dtype=np.int64).reshape(-1)
        keep = np.ones(len(ids), dtype=bool)
        if self.segments is not None:
            keep &= np.isin(ids, np.fromiter(self.segments, np.int64, len(self.segments)))
        if self.takes is None and self.bpm_min is None and self.bpm_max is None and self.mirrored is None:
            return keep
        segs = library.segments
        take_of = np.fromiter((s.take_id for s in segs), np.int64, len(segs))
        if self.takes is not None:
            keep &= np.isin(take_of, np.fromiter(self.takes, np.int64, len(self.takes)))
        if self.bpm_min is not None or self.bpm_max is not None:
            bpm = {int(t.id): float(t.bpm) for t in library.takes}
            seg_bpm = np.array([bpm.get(int(t), np.nan) for t in take_of], dtype=np.float64)
            if self.bpm_min is not None:
                keep &= seg_bpm >= self.bpm_min
            if self.bpm_max is not None:
                keep &= seg_bpm <= self.bpm_max
        if self.mirrored is not None:
            mirrored = np.fromiter((bool(s.mirrored) for s in segs), bool, len(segs))
            keep &= mirrored == self.mirrored
        return keep

    # ------------------------------------------------------------------ JSON
    def to_json(self) -> Optional[dict]:
        """Plain JSON (sorted id lists), or None for no filter."""
        if not self.restricts:
            return None
        out = {}
        if self.takes is not None:
            out["takes"] = sorted(self.takes)
        if self.bpm_min is not None:
            out["bpm_min"] = self.bpm_min
        if self.bpm_max is not None:
            out["bpm_max"] = self.bpm_max
        if self.mirrored is not None:
            out["mirrored"] = self.mirrored
        if self.segments is not None:
            out["segments"] = sorted(self.segments)
        return out

    @classmethod
    def from_json(cls, d) -> "SearchFilter":
        """What :meth:`to_json` wrote (None or absent keys: no condition).
        ``ValueError`` for anything else."""
        if d is None:
            return cls()
        if not isinstance(d, dict):
            raise ValueError(f"a search filter is an object, got {type(d).__name__}")
        unknown = set(d) - {"takes", "bpm_min", "bpm_max", "mirrored", "segments"}
        if unknown:
            raise ValueError(f"unknown search filter entries: {', '.join(sorted(unknown))}")
        for key in ("takes", "segments"):
            v = d.get(key)
            if v is not None and (not isinstance(v, list) or
                                  not all(isinstance(i, int) and not isinstance(i, bool) for i in v)):
                raise ValueError(f"search filter {key}: a list of ids expected")
        for key in ("bpm_min", "bpm_max"):
            v = d.get(key)
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))):
                raise ValueError(f"search filter {key}: a number expected")
        if d.get("mirrored") is not None and not isinstance(d["mirrored"], bool):
            raise ValueError("search filter mirrored: true, false or null expected")
        return cls(takes=d.get("takes"), bpm_min=d.get("bpm_min"), bpm_max=d.get("bpm_max"),
                   mirrored=d.get("mirrored"), segments=d.get("segments"))


def routines(library) -> list[tuple[int, ...]]:
    """The library's routines: groups of take ids danced together (found at
    import, the take notes' ``danced_with``, joined transitively), each sorted,
    a take danced alone its own group; groups ordered by their first take."""
    takes = list(library.takes)
    by_path = {t.path: int(t.id) for t in takes}
    parent = {int(t.id): int(t.id) for t in takes}

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    notes = library.take_notes() if hasattr(library, "take_notes") else {}
    for take_id, n in notes.items():
        if int(take_id) not in parent:
            continue
        for path in n.get("danced_with") or ():
            other = by_path.get(path)
            if other is not None:
                a, b = root(int(take_id)), root(other)
                parent[max(a, b)] = min(a, b)
    groups: dict[int, list[int]] = {}
    for t in sorted(parent):
        groups.setdefault(root(t), []).append(t)
    return sorted((tuple(g) for g in groups.values()), key=lambda g: g[0])
