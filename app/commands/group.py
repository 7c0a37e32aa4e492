"""The group edits (issue 26): formations, modes, contacts and hold on spot, one undo step each.

Every group edit replaces the whole group settings (``model.group``, a small dict): the
command keeps the group before and after, worked out once by ``app.group_edits`` with the pure
functions of ``engine.project_group``, and ``redo``/``undo`` install one or the other through
``ProjectModel.set_group`` (which checks it). Nothing is merged: a dragged dot is one step on
release.
"""
from __future__ import annotations

import copy
from typing import Callable

from PySide6.QtGui import QUndoCommand

from ..models.project import ProjectModel
from .said import said


class GroupCommand(QUndoCommand):
    """The group settings ``before`` → ``after``, worded by ``say()``."""

    def __init__(self, model: ProjectModel, before: dict, after: dict, say: Callable[[], str]):
        super().__init__()
        self.model, self.before, self.after = model, copy.deepcopy(before), copy.deepcopy(after)
        said(self, say)

    @property
    def changes_anything(self) -> bool:
        return self.before != self.after

    def redo(self):
        self.model.set_group(self.after)

    def undo(self):
        self.model.set_group(self.before)
