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
    i0, i1, w = frame_weights(motion.n_frames, motion.fps, fps)
    root = lerp_frames(motion.root_pos, i0, i1, w)
    rot = quat.slerp(motion.local_rot[i0], motion.local_rot[i1], w[:, None])
    return replace(motion, root_pos=root, local_rot=rot, fps=float(fps))


def frame_weights(n_frames: int, src_fps: float, fps: float):
    """``(i0, i1, w)``: frame ``i`` at ``fps`` lies between source frames ``i0[i]`` and ``i1[i]``,
    ``w[i]`` of the way (what :func:`resample` interpolates; other per-frame data retimed with it
    use the same weights)."""
    n = max(1, int(round(n_frames * fps / src_fps)))
    src = np.arange(n) * (src_fps / fps)
    i0 = np.clip(np.floor(src).astype(np.int64), 0, n_frames - 1)
    i1 = np.minimum(i0 + 1, n_frames - 1)
    return i0, i1, np.clip(src - i0, 0.0, 1.0)


def lerp_frames(x: np.ndarray, i0, i1, w) -> np.ndarray:
    """Per-frame values ``x (F, ...)`` linearly interpolated at :func:`frame_weights`' frames."""
    w = np.asarray(w).reshape((-1,) + (1,) * (np.ndim(x) - 1))
    return x[i0] + (x[i1] - x[i0]) * w
