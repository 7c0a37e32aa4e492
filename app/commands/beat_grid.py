"""Beat-by-beat grid edits as undoable commands (what app.views.beat_grid_editor pushes).

Each edit (an ``engine.music.beat_grid`` edit dict) becomes one ``BeatGridCommand``
whose grid is the current one with the edit appended, so it is saved in the
project (``grid.edits``) and undone like any other grid change. Bars keep
their moves by index (a locked bar keeps its move) and the dance follows at
once, whatever the bar count (``BeatGridCommand``).
"""
from __future__ import annotations

from typing import Optional

from .. import i18n
from .edits import BeatGridCommand


def _describe(edit: dict) -> str:
    op = edit["op"]
    if op == "move":
        return i18n.tr("Move beat {beat}", beat=int(edit["beat"]) + 1)
    if op == "insert":
        return i18n.tr("Insert beat at {seconds} s", seconds=f"{float(edit['time']):.2f}")
    if op == "delete":
        return i18n.tr("Delete beat {beat}", beat=int(edit["beat"]) + 1)
    if op == "tempo":
        return i18n.tr("Tempo {bpm} BPM from bar {bar}", bpm=f"{float(edit['bpm']):g}", bar=int(edit["bar"]) + 1)
    if op == "scale":
        return i18n.tr("Double tempo") if float(edit["factor"]) == 2.0 else i18n.tr("Halve tempo")
    if op == "taps":
        return i18n.tr("Tap tempo ({number} taps)", number=len(edit["times"]))
    return i18n.tr("Change beat grid")


def grid_edit_command(model, edit: dict) -> BeatGridCommand:
    """The command applying one beat-grid ``edit``; ``ValueError`` (the problem, in
    words) when it is malformed or the beats cannot take it."""
    plan, problem = model.plan_grid_edit(edit)
    if problem is not None:
        raise ValueError(problem)
    grid, done = model.grid, plan["edit"]
    return BeatGridCommand(model, grid.get("bpm"), grid.get("first_downbeat"), edits=plan["edits"],
                           say=lambda: _describe(done))


def try_grid_edit(model, push, edit: dict) -> Optional[str]:
    """Push the edit's command; the error message instead when the edit does not fit the beats."""
    try:
        cmd = grid_edit_command(model, edit)
    except ValueError as err:
        model.reject_grid(str(err))
        return str(err)
    push(cmd)
    return None
