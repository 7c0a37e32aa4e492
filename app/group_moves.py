"""Edit ▸ Set Group Move from Routine: the takes danced together with the current dancer's move
on the selected bars, one member per dancer from the current one on, as one undo step.

``GroupMoveEdits`` works for a ``DocumentController`` (its ``model``, ``prompter`` and
``push``). The move on the first selected bar of the current dancer names the routine and the
moment of it (``engine.group.routine.group_move``); the current dancer dances that take, the
next dancers its partners in the routine's order. The spans already on those bars lose those
dancers there (``engine.project_group.group_with_group_move``): a mode or another group move
over more bars keeps its parts before and after, so no dancer is in two spans on one bar.
"""
from __future__ import annotations

from dataclasses import replace

from engine.group.modes import member_bars
from engine.group.routine import group_move
from engine.project_group import group_with_group_move

from . import engine_text, i18n
from .commands.group_moves import SetGroupMoveCommand
from .group_edits import takes_chain


class GroupMoveEdits:
    """Set a group move on the selected bars."""

    def __init__(self, doc):
        self.doc = doc  # the DocumentController

    def can_set(self) -> bool:
        """Whether the current dancer's first selected bar holds a move to start a group move from."""
        m = self.doc.model
        bars = m.selected_bars()
        return bool(m.ready and m.n_dancers > 1 and bars and m.bar(bars[0]).segment is not None)

    def set_from_routine(self) -> bool:
        """Set it (see the module doc); False, and why in a message, when it cannot be."""
        m = self.doc.model
        bars = m.selected_bars()
        if not self.can_set():
            self.doc.prompter.info(i18n.tr("Select the bars of a dancer whose first bar has a move of a take "
                                           "danced together with others."))
            return False
        first, last, cur = bars[0], bars[-1], m.current_dancer
        try:
            span = group_move(m.library, m.bar(first).segment, first, last)
        except ValueError as err:
            # the engine's reason by its code (engine.messages), in the editor's language
            self.doc.prompter.info(i18n.tr("No group move from this bar's move: {reason}",
                                           reason=engine_text.text(err.args[0] if err.args else str(err))))
            return False
        n = len(span.members)
        if cur + n > m.n_dancers:
            self.doc.prompter.info(i18n.tr("The routine has {count} dancers: from {name} on the project has only "
                                           "{have}. Add dancers first.", count=n, name=m.dancer(cur).name,
                                           have=m.n_dancers - cur))
            return False
        span = replace(span, dancers=tuple(range(cur, cur + n)), leader=cur)  # the same members, from the current dancer on
        group = group_with_group_move(m.group, span.to_json(), chain=takes_chain(m))
        rows = {d: member_bars(m.library, span, d) for d in span.dancers}
        self.doc.push(SetGroupMoveCommand(m, group, rows, first, last))
        return True

