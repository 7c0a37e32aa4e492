"""One QUndoCommand per user edit. Each stores the old and the new value and
calls ProjectModel setters: redo() applies the new, undo() restores the old.
Nothing is recomputed in redo(): a Search or a Generate is computed once,
before the command is pushed, and the command carries the result.
"""
from .edits import (
    BeatGridCommand,
    ClearBarCommand,
    GenerateCommand,
    LockCommand,
    MarkGoodCommand,
    SearchCommand,
    SetSegmentCommand,
    SettingsCommand,
    beat_grid_command,
    clear_command,
    generate_command,
    lock_command,
    mark_good_command,
    search_command,
    set_segment_command,
)

__all__ = [
    "BeatGridCommand",
    "ClearBarCommand",
    "GenerateCommand",
    "LockCommand",
    "MarkGoodCommand",
    "SearchCommand",
    "SetSegmentCommand",
    "SettingsCommand",
    "beat_grid_command",
    "clear_command",
    "generate_command",
    "lock_command",
    "mark_good_command",
    "search_command",
    "set_segment_command",
]
