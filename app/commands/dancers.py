"""The dancer edits (issue 26): add, remove, rename and move a dancer, one undo step each.

Each command keeps what its undo needs whole: the removed ``Dancer`` itself
(bars, searches and dance), the group settings before and after (their dancer
indices follow the edit: ``ProjectModel.group_with_dancer`` and the like), and which dancer was
current, so an undo gives back exactly the project before it.
"""
from __future__ import annotations

from typing import Optional

from PySide6.QtGui import QUndoCommand

from .. import i18n
from ..models.dancers import MAX_DANCERS, Dancer
from ..models.project import ProjectModel
from .said import said


class AddDancerCommand(QUndoCommand):
    """A new dancer (the next free name and colour, empty bars) after the last one; it becomes current."""

    def __init__(self, model: ProjectModel, dancer: Optional[Dancer] = None):
        super().__init__()
        if model.n_dancers >= MAX_DANCERS:
            raise ValueError(f"a project has at most {MAX_DANCERS} dancers")
        self.model, self.dancer = model, dancer or model.new_dancer()
        self.at, self.was_current = model.n_dancers, model.current_dancer
        self.old_group = model.group
        self.new_group = model.group_with_dancer(self.at)
        name = self.dancer.name
        said(self, lambda: i18n.tr("Add dancer {name}", name=name))

    def redo(self):
        self.model.insert_dancer(self.at, self.dancer, self.new_group)

    def undo(self):
        self.model.remove_dancer(self.at, self.old_group)
        self.model.set_current_dancer(self.was_current)


class RemoveDancerCommand(QUndoCommand):
    """Dancer ``i`` taken out with its bars, searches and dance (kept here for the undo)."""

    def __init__(self, model: ProjectModel, i: int):
        super().__init__()
        if model.n_dancers < 2:
            raise ValueError("a project keeps at least one dancer")
        self.model, self.i, self.dancer = model, int(i), model.dancer(i)
        self.was_current = model.current_dancer
        self.old_group = model.group
        self.new_group = model.group_without_dancer(self.i)
        name = self.dancer.name
        said(self, lambda: i18n.tr("Remove dancer {name}", name=name))

    def redo(self):
        self.model.remove_dancer(self.i, self.new_group)

    def undo(self):
        self.model.insert_dancer(self.i, self.dancer, self.old_group)
        self.model.set_current_dancer(self.was_current)


class RenameDancerCommand(QUndoCommand):
    """Dancer ``i`` named ``name`` (already checked: ``app.models.dancers.usable_name``)."""

    def __init__(self, model: ProjectModel, i: int, name: str):
        super().__init__()
        self.model, self.i = model, int(i)
        self.old, self.new = model.dancer(i).name, str(name)
        old, new = self.old, self.new
        said(self, lambda: i18n.tr("Rename dancer {old} to {new}", old=old, new=new))

    @property
    def changes_anything(self) -> bool:
        return self.old != self.new

    def redo(self):
        self.model.rename_dancer(self.i, self.new)

    def undo(self):
        self.model.rename_dancer(self.i, self.old)


class MoveDancerCommand(QUndoCommand):
    """Dancer ``i`` moved to place ``to`` in the dancers' order (the timeline's rows)."""

    def __init__(self, model: ProjectModel, i: int, to: int):
        super().__init__()
        n = model.n_dancers
        if not (0 <= i < n and 0 <= to < n):
            raise ValueError(f"no move of dancer {i} to {to} among {n} dancers")
        order = list(range(n))
        order.insert(int(to), order.pop(int(i)))
        self.model, self.order = model, order
        self.back = [order.index(k) for k in range(n)]  # the order that undoes it
        self.old_group = model.group
        self.new_group = model.group_reordered(order)
        name = model.dancer(i).name
        said(self, lambda: i18n.tr("Move dancer {name} to place {place}", name=name, place=int(to) + 1))

    @property
    def changes_anything(self) -> bool:
        return self.order != sorted(self.order)

    def redo(self):
        self.model.reorder_dancers(self.order, self.new_group)

    def undo(self):
        self.model.reorder_dancers(self.back, self.old_group)
