"""The dancers of a project: each one's name, colour, bars, searches and dance.

A project holds 1 to ``MAX_DANCERS`` dancers (``engine.project``, schema 4), in
timeline order. ``ProjectModel`` keeps one ``Dancer`` per dancer and works on
the *current* one (the timeline row last clicked): its bars are
``model.bars()``, its searches ``model.searches``, its dance ``model.dance``,
so a one-dancer project behaves as before groups. What the dancers share (the
song, library, grid and settings) stays on the model, and so do the group
settings (``model.group``, see ``engine.project_group``).

A ``Dancer`` is the document's state, changed only through the model's
setters (undo commands); a removed one is kept whole by its command, so an
undo puts back exactly what it had, searches and dance included.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

from engine.project import DANCER_COLOURS, MAX_DANCERS, MAX_NAME, default_dancer_name
from engine.search.pages import SearchPages

__all__ = ["Dancer", "MAX_DANCERS", "MAX_NAME", "new_dancer", "usable_name"]


@dataclass(eq=False)
class Dancer:
    """One dancer: ``bars`` one ``BarState`` per bar, ``pages`` its bars' searches, ``dance``
    its generated ``engine.dance.compose.Dance`` (or None)."""

    name: str
    colour: str  # "#rrggbb"
    bars: list = field(default_factory=list)
    pages: SearchPages = field(default_factory=SearchPages)
    dance: Optional[object] = None


def new_dancer(dancers: list[Dancer], n_bars: int, empty) -> Dancer:
    """A dancer to add beside ``dancers``: the first free "Dancer N" name, the first
    colour nobody has (the palette again when all six are taken), ``n_bars`` ``empty``
    bars, no searches and no dance."""
    names = {d.name for d in dancers}
    k = len(dancers)
    while default_dancer_name(k) in names:
        k += 1
    taken = {d.colour for d in dancers}
    colour = next((c for c in DANCER_COLOURS if c not in taken), DANCER_COLOURS[len(dancers) % len(DANCER_COLOURS)])
    return Dancer(name=default_dancer_name(k), colour=colour, bars=[empty] * n_bars)


def usable_name(name: str, dancers: list[Dancer], index: Optional[int] = None) -> Optional[str]:
    """``name`` as a dancer's new name (trimmed), or None when it cannot be one: empty,
    longer than ``MAX_NAME``, with a control character, or another dancer's (``index``:
    the dancer being renamed, whose own name it may keep)."""
    name = str(name).strip()
    if not name or len(name) > MAX_NAME or any(ord(c) < 32 for c in name):
        return None
    if any(d.name == name for i, d in enumerate(dancers) if i != index):
        return None
    return name
