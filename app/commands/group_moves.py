"""The group move (issue 26 item 4): takes captured together set on some bars, one undo step.

One command holds the whole edit: the group settings before and after (a ``routine`` mode
span, ``engine.project_group``) and, for each dancer of the move, its bars before and after
(each set and locked to its member's moves, so the timeline shows what the dancer dances).
"""
from __future__ import annotations

from PySide6.QtGui import QUndoCommand

from .. import i18n
from ..models.project import BarState, ProjectModel
from .said import said


class SetGroupMoveCommand(QUndoCommand):
    """The group settings ``group`` (with the new group move) and ``bars``: dancer → bar → move id."""

    def __init__(self, model: ProjectModel, group: dict, bars: dict[int, dict[int, int]], first: int, last: int):
        super().__init__()
        self.model = model
        self.old_group, self.new_group = model.group, group
        self.old = {d: {b: model.bar(b, d) for b in row} for d, row in bars.items()}
        self.new = {d: {b: BarState(segment=int(s), locked=True, origin="user") for b, s in row.items()}
                    for d, row in bars.items()}
        count = len(bars)
        said(self, lambda: i18n.tr("Set a group move of {count} dancers on bars {first}–{last}", count=count,
                                   first=first + 1, last=last + 1))

    def redo(self):
        self.model.set_group(self.new_group)
        for d, row in self.new.items():
            self.model.set_bar_states(row, d)

    def undo(self):
        self.model.set_group(self.old_group)
        for d, row in self.old.items():
            self.model.set_bar_states(row, d)
