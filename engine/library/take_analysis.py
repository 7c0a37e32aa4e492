"""The analysis of one take, before any SQL: its tempo, 4-count cuts and features, packed.

``analyse_take`` is pure (no database); ``Library.add_take`` stores what it returns.
A take's features are kept as one float32 matrix ``(n, FEATURE_WIDTH)`` per take,
with the columns of ``FEATURE_COLUMNS`` (derived from ``features.FEATURE_SHAPES``):
``pack_features`` builds it, ``Library`` reads it back column by column.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Optional

import numpy as np

from engine.errors import InputError
from engine.library import features as feat
from engine.library.cutting import cut_segments
from engine.library.motion_tempo import MotionTempo, estimate_tempo
from engine.messages import msg
from engine.motion.skeleton import Motion


# Column layout of a take's feature matrix (float32), derived from features.FEATURE_SHAPES.
FEATURE_COLUMNS: dict[str, tuple[int, int, tuple[int, ...]]] = {}
_w = 0
for _name, _shape in feat.FEATURE_SHAPES.items():
    _size = int(np.prod(_shape)) if _shape else 1
    FEATURE_COLUMNS[_name] = (_w, _w + _size, _shape)
    _w += _size
FEATURE_WIDTH = _w


@dataclass(frozen=True)
class TakeAnalysis:
    """What ``add_take`` stores for one take, before any SQL.

    ``cuts``: ``(start_frame, end_frame, beat_frames (5,))`` per segment;
    ``features (n, FEATURE_WIDTH) float32`` and ``intensity (n,)``: one row
    per segment, the originals in ``cuts`` order, then (``mirrored``) their
    mirrored twins in the same order, so ``n`` is ``len(cuts)`` or twice it.
    """

    tempo: MotionTempo
    cuts: list
    features: np.ndarray
    intensity: np.ndarray
    mirrored: bool
    tempo_seconds: float = 0.0  # time spent on the tempo, for bench/bench_import.py


def analyse_take(motion: Motion, *, bpm: Optional[float] = None, first_beat: Optional[float] = None,
                 mirror: bool = True, source: Optional[str] = None, tempo: Optional[MotionTempo] = None) -> TakeAnalysis:
    """The tempo, 4-count cuts and features of one canonical take (no database).

    ``bpm``/``first_beat`` (seconds) override the motion tempo; ``mirror`` adds
    each segment's mirrored twin; ``source`` names the file in messages;
    ``tempo``: one already decided for this take (an import's shared tempi).
    Raises ``InputError`` when the take is too short for one 4-beat segment.
    """
    t0 = time.perf_counter()
    pos = motion.world_positions()
    if tempo is None:
        tempo = estimate_tempo(motion, bpm=bpm, first_beat=first_beat, source=source, positions=pos)
    cuts = cut_segments(tempo)
    t1 = time.perf_counter()
    if not cuts:
        raise InputError(
            source,
            msg("library.take_too_short", "too short for one 4-beat segment at {bpm:.0f} BPM "
                "({frames} frames at {fps:g} fps)", bpm=tempo.bpm, frames=motion.n_frames, fps=motion.fps),
        )
    spans = [(a, b) for a, b, _ in cuts]
    parts = [feat.take_features(motion, spans, positions=pos, beats=[b for _, _, b in cuts])]
    if mirror:
        parts.append(feat.mirror_features(parts[0]))
    matrix = np.concatenate([pack_features(p) for p in parts], axis=0)
    intensities = np.concatenate([p["intensity"] for p in parts])
    return TakeAnalysis(tempo, cuts, matrix, intensities, bool(mirror), t1 - t0)


def pack_features(parts: dict[str, np.ndarray]) -> np.ndarray:
    """Features of n segments as one ``(n, FEATURE_WIDTH)`` float32 matrix."""
    n = len(parts["intensity"])
    out = np.empty((n, FEATURE_WIDTH), dtype=np.float32)
    for name, (a, b, _) in FEATURE_COLUMNS.items():
        out[:, a:b] = np.asarray(parts[name], dtype=np.float32).reshape(n, b - a)
    return out
