"""Fix tempo… (issue 15): one take of the library cut again on the creator's beat grid.

The library holds the cut (``Library.recut_take``, written at once, like an
import), so the command keeps the take's cut before and after
(``Library.take_cut``: tempo, segment rows with their ids, features) and the
dance before and after; undo puts the old cut back, ids and all.
"""
from __future__ import annotations

from PySide6.QtGui import QUndoCommand

from .. import i18n


class FixTempoCommand(QUndoCommand):
    def __init__(self, model, before: dict, after: dict, old_dance, new_dance, name: str):
        bpm = after["tempo"][0]
        super().__init__(i18n.tr("Fix tempo of {take} ({bpm} BPM)", take=name, bpm=f"{bpm:.1f}"))
        self.model = model
        self.before, self.after = before, after
        self.old_dance, self.new_dance = old_dance, new_dance

    def redo(self):
        self.model.apply_take_cut(self.after, self.new_dance)

    def undo(self):
        self.model.apply_take_cut(self.before, self.old_dance)


def fix_tempo_command(model, take_id: int, bpm: float, first_beat: float) -> FixTempoCommand:
    """The command for one take cut on ``bpm`` from ``first_beat`` (s): the cut is
    computed here (the library then holds it; ``redo`` writes the same rows again),
    and the dance is re-rendered on it when its moves are all still there."""
    lib = model.library
    before = lib.take_cut(take_id)
    after = lib.recut_take(take_id, bpm, first_beat)
    new_dance = model.dance_on(model.song) if model.dance is not None else None
    from pathlib import PurePath

    return FixTempoCommand(model, before, after, model.dance, new_dance or model.dance,
                           PurePath(before["path"]).stem)
