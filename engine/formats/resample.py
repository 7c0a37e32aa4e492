"""Retime a motion to another frame rate (every export format plays at 30 fps)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from engine.motion import quat


def resample(motion, fps: float):
    """``motion`` at ``fps``: ``round(duration * fps)`` frames, frame ``i`` at ``i / fps`` seconds.

    Root positions are interpolated linearly, rotations by slerp; the last
    source frame is held past the end. The same motion when the rate already matches.
    """
    if abs(motion.fps - fps) < 1e-9:
        return motion
    n = max(1, int(round(motion.n_frames * fps / motion.fps)))
    src = np.arange(n) * (motion.fps / fps)
    i0 = np.clip(np.floor(src).astype(np.int64), 0, motion.n_frames - 1)
    i1 = np.minimum(i0 + 1, motion.n_frames - 1)
    w = np.clip(src - i0, 0.0, 1.0)
    root = motion.root_pos[i0] + (motion.root_pos[i1] - motion.root_pos[i0]) * w[:, None]
    rot = quat.slerp(motion.local_rot[i0], motion.local_rot[i1], w[:, None])
    return replace(motion, root_pos=root, local_rot=rot, fps=float(fps))
