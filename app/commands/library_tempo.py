"""Fix tempo… (issue 15): one take of the library cut again on the creator's beat grid.

The library holds the cut (``Library.recut_take``, written at once, like an
import), so the command keeps the take's cut before and after
(``Library.take_cut``: tempo, segment rows with their ids, features), the bars
and the dance before and after; undo puts the old cut back, ids and all.

A segment whose frames did not change keeps its id, so bars showing it are
untouched. A bar whose segment is gone shows the new segment of that take
(same mirroring) that overlaps its frames most; the dance is re-rendered on
the new cut with those moves.
"""
from __future__ import annotations

from dataclasses import replace

from PySide6.QtGui import QUndoCommand

from .. import i18n, wording
from .said import said


def successors(before: dict, after: dict) -> dict[int, int]:
    """Old segment id -> the new segment of the take (same mirroring) overlapping its
    frames most, for every segment of ``before`` that ``after`` no longer has."""
    kept = {r[0] for r in after["segments"]}
    out = {}
    for sid, _, mirrored, a, b, *_ in before["segments"]:
        if sid in kept:
            continue
        best = max(((min(b, e) - max(a, s), nid) for nid, _, m, s, e, *_ in after["segments"] if m == mirrored),
                   default=(0, None))
        if best[0] > 0:
            out[int(sid)] = int(best[1])
    return out


class FixTempoCommand(QUndoCommand):
    """``bars``: (old, new) bar states, ``dances``: (old, new) dances, each one per dancer."""

    def __init__(self, model, before: dict, after: dict, bars: tuple[list, list], dances: tuple[list, list],
                 name: str):
        super().__init__()
        said(self, lambda: i18n.tr("Fix tempo of {take} ({bpm} BPM)", take=name, bpm=f"{after['tempo'][0]:.1f}"))
        self.model = model
        self.before, self.after = before, after
        self.old_bars, self.new_bars = bars
        self.old_dances, self.new_dances = dances

    def redo(self):
        self.model.apply_take_cut(self.after, self.new_dances)
        for k, changes in enumerate(self.new_bars):
            self.model.set_bar_states(changes, k)

    def undo(self):
        self.model.apply_take_cut(self.before, self.old_dances)
        for k, changes in enumerate(self.old_bars):
            self.model.set_bar_states(changes, k)


def fix_tempo_command(model, take_id: int, bpm: float, first_beat: float) -> FixTempoCommand:
    """The command for one take cut on ``bpm`` from ``first_beat`` (s). The cut is
    computed here (the library then holds it; ``redo`` writes the same rows again).
    Every dancer's bars and dance follow the new cut."""
    lib = model.library
    before = lib.take_cut(take_id)
    after = lib.recut_take(take_id, bpm, first_beat)
    moved = successors(before, after)
    old_bars, new_bars, old_dances, new_dances = [], [], [], []
    for k in range(model.n_dancers):
        old, new = {}, {}
        for b, st in enumerate(model.bars(k)):
            if st.segment is not None and int(st.segment) in moved:
                old[b], new[b] = st, replace(st, segment=moved[int(st.segment)])
        old_bars.append(old)
        new_bars.append(new)
        dance = model.dancer(k).dance
        new_dance = dance
        if dance is not None:
            new_dance = model.dance_on(model.song, [moved.get(int(s), int(s)) for s in dance.assignments],
                                       dancer=k) or dance
        old_dances.append(dance)
        new_dances.append(new_dance)
    return FixTempoCommand(model, before, after, (old_bars, new_bars), (old_dances, new_dances),
                           wording.take_name(model.library, before["path"]))
