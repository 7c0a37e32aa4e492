"""Joint positions as plain CSV, for analysis (pandas, R, a spreadsheet): no rig, no rotations.

One header row, then one row per frame at the dance's own frame rate:

    time,Hips_x,Hips_y,Hips_z,Spine_x,...

``time`` in seconds from the song's start (frame ``i`` at ``i / fps``), then every
joint of the canonical skeleton in its order, ``x, y, z`` of its world position in
metres, Y up (forward kinematics of the motion, root travel included). Six
decimals: a micrometre, far below what a dance moves.
"""
from __future__ import annotations

import numpy as np

from engine.atomic import replacing
from engine.messages import msg

AXES = ("x", "y", "z")


def header(motion) -> list[str]:
    """``["time", "Hips_x", "Hips_y", "Hips_z", ...]``: the columns :func:`write_csv_positions` writes."""
    return ["time"] + [f"{name}_{axis}" for name in motion.skeleton.names for axis in AXES]


def write_csv_positions(path, motion, *, progress=None) -> None:
    """Write ``motion``'s world joint positions ``(F, J, 3)`` metres to ``path`` as CSV (atomically)."""
    if progress:
        progress.update(0.0, msg("progress.writing", "{format}: writing", format="CSV"))
    pos = motion.world_positions()
    frames = pos.shape[0]
    table = np.column_stack([np.arange(frames) / float(motion.fps), pos.reshape(frames, -1)])
    with replacing(path) as tmp, open(tmp, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(",".join(header(motion)) + "\n")
        np.savetxt(fh, table, fmt="%.6f", delimiter=",")
