"""What the editor says about its results, in a creator's words instead of the engine's numbers."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from . import i18n

# Join cost C = 1 / S with S = S_pose + S_move in [0, 2] (engine/dance/connect.py):
# S >= 1 (C <= 1) the two poses and movements agree well; S < 0.5 (C > 2) they clearly do not.
SMOOTH_COST = 1.0
ABRUPT_COST = 2.0


def joins_word(join_costs) -> str:
    """"smooth", "mostly smooth", or "N abrupt" for a dance's joins."""
    c = np.asarray(join_costs, dtype=np.float64)
    c = c[np.isfinite(c)]
    if len(c) == 0:
        return i18n.tr("smooth")
    abrupt = int(np.sum(c > ABRUPT_COST))
    if abrupt:
        return i18n.tr("{count} abrupt", count=abrupt)
    return i18n.tr("smooth") if np.mean(c <= SMOOTH_COST) >= 0.9 else i18n.tr("mostly smooth")


def generated_message(dance) -> str:
    """"Generated 34 bars (joins: smooth)"."""
    return i18n.tr("Generated %n bars (joins: {joins})", None, len(dance.assignments),
                   joins=joins_word(getattr(dance, "join_costs", ())))


def move_label(library, seg_id: int) -> str:
    """A move as the editor names it: its take's file name and its index in the take
    ("salsa #3", "salsa #3 mirrored"); the bare id when the library lacks it."""
    try:
        s = library.segment(int(seg_id))
    except Exception:
        return str(seg_id)
    label = f"{Path(str(s.source_path)).stem} #{s.index}"
    return i18n.tr("{move} mirrored", move=label) if s.mirrored else label
