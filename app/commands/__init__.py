"""One QUndoCommand per user edit. Each stores the old and the new value and
calls ProjectModel setters: redo() applies the new, undo() restores the old.
Nothing is recomputed in redo(): a Search or a Generate is computed once,
before the command is pushed, and the command carries the result.
Each command keeps the function that words it (``said``), so that its undo
entry is worded again after a language switch (``say_again``).
"""
from .dancers import AddDancerCommand, MoveDancerCommand, RemoveDancerCommand, RenameDancerCommand
from .group import GroupCommand
from .edits import (
    BeatGridCommand,
    ClearBarCommand,
    FilterCommand,
    GenerateCommand,
    LockCommand,
    MarkGoodCommand,
    MarkPartCommand,
    SearchCommand,
    SetBarsCommand,
    SetSegmentCommand,
    SettingsCommand,
    filter_command,
    mark_good_command,
    mark_part_command,
    search_command,
)
from .library_tempo import FixTempoCommand, fix_tempo_command
from .said import said, say_again

__all__ = [
    "AddDancerCommand",
    "MoveDancerCommand",
    "RemoveDancerCommand",
    "RenameDancerCommand",
    "BeatGridCommand",
    "GroupCommand",
    "FixTempoCommand",
    "ClearBarCommand",
    "FilterCommand",
    "GenerateCommand",
    "LockCommand",
    "MarkGoodCommand",
    "MarkPartCommand",
    "SearchCommand",
    "SetBarsCommand",
    "SetSegmentCommand",
    "SettingsCommand",
    "mark_good_command",
    "mark_part_command",
    "search_command",
    "filter_command",
    "fix_tempo_command",
    "said",
    "say_again",
]
