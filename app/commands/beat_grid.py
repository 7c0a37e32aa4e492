"""Beat-by-beat grid edits as undoable commands (what app.views.beat_grid_editor pushes).

Each edit (an ``engine.beat_grid`` edit dict) becomes one ``BeatGridCommand``
whose grid is the current one with the edit appended, so it is saved in the
project (``grid.edits``) and undone like any other grid change. Bars keep
their moves by index (a locked bar keeps its move); when the bar count is
unchanged the dance follows at once: its moves re-rendered on the new beats.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from engine.errors import FuritsukeError, InputError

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


def _follow_dance(model, song):
    """The model's dance re-rendered on ``song``'s beats, or None (no dance, or the bar count changed)."""
    dance = model.dance
    if dance is None or song is None or model.library is None or len(dance.assignments) != len(song.bar_beats):
        return None
    from engine import compose

    lib = model.library
    try:
        rows = np.array([lib.row(int(s)) for s in dance.assignments], dtype=np.int64)
    except (KeyError, ValueError, IndexError):
        return None
    plan = compose.Plan(rows=rows, assignments=np.asarray(dance.assignments), locked=np.asarray(dance.locked),
                        total_cost=dance.total_cost, join_costs=np.asarray(dance.join_costs),
                        music_weight=dance.music_weight, exact=True)
    return compose.render(lib, song, plan, fps=dance.fps)


def grid_edit_command(model, edit: dict) -> BeatGridCommand:
    """The command applying one beat-grid ``edit`` (raises ``FuritsukeError`` when it does not fit)."""
    from engine.beat_grid import check_edits

    try:
        edit = check_edits([edit])[0]
    except ValueError as err:
        raise InputError(None, str(err)) from None
    grid = model.grid
    edits = list(grid.get("edits") or []) + [edit]
    new_song = model.song_for_grid({"bpm": grid.get("bpm"), "first_downbeat": grid.get("first_downbeat"),
                                    "edits": edits})
    return BeatGridCommand(model, grid.get("bpm"), grid.get("first_downbeat"), edits=edits,
                           dance=_follow_dance(model, new_song), text=_describe(edit))


def try_grid_edit(model, push, edit: dict) -> Optional[str]:
    """Push the edit's command; the error message instead when the edit does not fit the beats."""
    try:
        cmd = grid_edit_command(model, edit)
    except FuritsukeError as err:
        model.reject_grid(str(err))
        return str(err)
    push(cmd)
    return None
