"""The dancer edits the views ask for (Edit ▸ Dancers, the timeline row's menu), as undo commands.

``DancerEdits`` works for a ``DocumentController`` (its ``model``, ``prompter``
and ``push``): it checks what is asked (at most six dancers, never none, a name
that can be one) and pushes one command per edit (``app.commands.dancers``).
"""
from __future__ import annotations

from typing import Optional

from . import i18n
from .commands import AddDancerCommand, MoveDancerCommand, RemoveDancerCommand, RenameDancerCommand
from .models.dancers import MAX_DANCERS, MAX_NAME, usable_name


class DancerEdits:
    """Add, remove, rename and move the document's dancers."""

    def __init__(self, doc):
        self.doc = doc  # the DocumentController

    def add(self) -> None:
        """Edit ▸ Dancers ▸ Add Dancer: one more dancer (at most six), the current one from now."""
        if self.doc.model.n_dancers >= MAX_DANCERS:
            self.doc.prompter.info(i18n.tr("A project has at most {count} dancers.", count=MAX_DANCERS))
            return
        self.doc.push(AddDancerCommand(self.doc.model))

    def remove(self, i: Optional[int] = None) -> None:
        """Take dancer ``i`` (default the current one) out, with its bars; undo brings it back."""
        m = self.doc.model
        i = m.current_dancer if i is None else int(i)
        if m.n_dancers < 2 or not 0 <= i < m.n_dancers:
            return
        cmd = RemoveDancerCommand(m, i)
        gone = [s for s in m.group.get("modes", []) if s["mode"] == "routine" and i in s["dancers"]
                and len(s["dancers"]) < 3]  # a pair's group move: one member left is no group move
        self.doc.push(cmd)
        for s in gone:
            self.doc.prompter.info(i18n.tr("The group move on bars {first}–{last} went with {name}: a group move "
                                           "needs two dancers. Their bars keep their moves.",
                                           first=s["first"] + 1, last=s["last"] + 1, name=cmd.dancer.name))

    def rename(self, i: int, name: str) -> bool:
        """Name dancer ``i`` ``name``; False (and why, in the status bar) when it cannot be a name."""
        m = self.doc.model
        usable = usable_name(name, m.dancers(), i)
        if usable is None:
            self.doc.prompter.show_error(i18n.tr("“{name}” cannot be a dancer's name: it must be 1 to {count} characters and "
                                                 "not another dancer's.", name=str(name).strip(), count=MAX_NAME))
            return False
        cmd = RenameDancerCommand(m, i, usable)
        if cmd.changes_anything:
            self.doc.push(cmd)
        return True

    def move(self, i: int, to: int) -> None:
        """Dancer ``i`` to place ``to`` among the timeline's rows (nothing when out of range)."""
        m = self.doc.model
        if 0 <= i < m.n_dancers and 0 <= to < m.n_dancers and i != to:
            self.doc.push(MoveDancerCommand(m, i, to))

    def select(self, i: int) -> None:
        """Edit dancer ``i`` from now on (a click on its timeline row; not an edit)."""
        self.doc.model.set_current_dancer(int(i))
