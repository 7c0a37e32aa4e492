"""What the group solver (:mod:`engine.group.solve`) did, as plain records: every fix kept is an
:class:`Action`, every conflict left an :class:`Unsolved`, and :class:`Solved` holds them with the
placed motions. Codes and numbers, with an English ``text``, so the editor can say them in its own words.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Action:
    """A fix kept: ``kind`` ``"stagger"`` | ``"curve"`` | ``"widen"`` | ``"tether"``, at ``bar`` for ``pair``
    (keyframe ``keyframe``), ``frames_before`` overlapping frames in the period, 0 after (a
    ``pair`` of one dancer: a tether that keeps its dance on the stage, :mod:`engine.group.edges`,
    ``frames_before`` the frames its root went further out than its spot, ``params`` with
    ``past_edge_m`` and ``margin_m``);
    ``params`` the fix's figures (who goes first, bends in m, the spread factor or metres apart, the tether share;
    ``frames_left``: the period's overlap frames a fix that only lowered them left, for the next)."""

    kind: str
    bar: int
    pair: tuple
    keyframe: int
    frames_before: int
    params: dict = field(default_factory=dict)

    @property
    def text(self) -> str:
        p = self.params
        if len(self.pair) == 1:
            where = (f"{p['past_edge_m']:.2f} m past the stage's edge" if p["past_edge_m"] > 0
                     else f"within {p['margin_m']:.2f} m of the stage's edge")
            return (f"bar {self.bar + 1}: dancer {self.pair[0] + 1}'s own travel took it {where} "
                    f"({self.frames_before} frames); held nearer its spot ({100 * p['share']:.0f} % of its own "
                    "travel taken out)")
        i, j = self.pair
        if self.kind == "stagger":
            how = f"dancer {p['first'] + 1} travels first, dancer {p['second'] + 1} after"
        elif self.kind == "curve":
            how = "paths curved by " + ", ".join(f"dancer {d + 1} {b:+.1f} m" for d, b in p["bends_m"].items())
            if "first" in p:
                how += f", dancer {p['first'] + 1} travelling first"
        elif self.kind == "tether":
            how = f"both held nearer their spots ({100 * p['share']:.0f} % of their own travel taken out)"
            if "factor" in p:
                how += f" and the formation spread {p['factor']:.2f}×"
        elif "factor" in p:
            how = f"the formation spread {p['factor']:.2f}×"
        elif p.get("parted"):
            how = (f"the formation opened {p['apart_m']:.2f} m between them, the dancers beyond each moved "
                   "along with it")
        else:
            how = f"their spots moved {p['apart_m']:.2f} m further apart"
        if "frames_left" in p:
            how += f" ({p['frames_left']} overlap frames left there for the next fix)"
        if p.get("off_stage"):
            how += " (past the stage's edge: nothing on it kept them apart)"
        if "lane_m" in p:
            return (f"bar {self.bar + 1}: dancers {i + 1} and {j + 1} would pass within {p['lane_m']:.1f} m "
                    f"({self.frames_before} frames); {how}")
        return f"bar {self.bar + 1}: dancers {i + 1} and {j + 1} overlapped in {self.frames_before} frames; {how}"

    def to_json(self) -> dict:
        params = dict(self.params)
        if "bends_m" in params:
            params["bends_m"] = {str(d): float(b) for d, b in params["bends_m"].items()}
        return {"kind": self.kind, "bar": int(self.bar), "dancers": [int(d) for d in self.pair],
                "keyframe": int(self.keyframe), "frames_before": int(self.frames_before), "params": params,
                "text": self.text}


REASONS = {
    "same_spot": "the two dancers are given one spot",
    "stage_too_small": "they overlap even at the widest spacing the stage allows",
    "no_fix": "no staggered start, curved path or wider spacing keeps them apart",
}


@dataclass(frozen=True)
class Unsolved:
    """A conflict left as it is: ``bar`` (the first overlapping frame's), ``pair``, ``reason``
    (a key of :data:`REASONS`), ``frames`` overlapping in its period."""

    bar: int
    pair: tuple
    keyframe: int
    period: str
    reason: str
    frames: int

    @property
    def text(self) -> str:
        i, j = self.pair
        return f"bar {self.bar + 1}: dancers {i + 1} and {j + 1} overlap in {self.frames} frames: {REASONS[self.reason]}"

    def to_json(self) -> dict:
        return {"bar": int(self.bar), "dancers": [int(d) for d in self.pair], "keyframe": int(self.keyframe),
                "period": self.period, "reason": self.reason, "frames": int(self.frames), "text": self.text}


@dataclass
class Solved:
    """What :func:`solve` settled on: the placed ``motions``, the ``formations`` (possibly
    spread) and ``travels`` (possibly staggered or curved) that place them, each dancer's
    ``tracks`` and ``arrivals``, the ``actions`` kept and what stayed ``unsolved``."""

    motions: list
    formations: list
    travels: list
    tracks: list
    arrivals: list
    actions: list
    unsolved: list
    tethers: list = field(default_factory=list)

    def report(self) -> dict:
        return {"actions": [a.to_json() for a in self.actions], "unsolved": [u.to_json() for u in self.unsolved]}


def bar_at(starts, at) -> int:
    """The bar a record names for ``at``: the last of ``starts`` (each bar's first frame, or
    second, ascending; ``at`` in the same unit) at or before it, within the bars."""
    return int(np.clip(np.searchsorted(starts, at, side="right") - 1, 0, len(starts) - 1))
