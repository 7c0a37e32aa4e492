"""Takes danced together (one capture of several dancers), found from the motion and the files.

Dancers captured together share the capture's clock: their files have the same frame
rate and (up to a few trimmed frames) the same length, and the moments each one's
body slows into a pose fall at the same instants, a few tens of milliseconds apart.
Takes of one style danced apart (other takes of the same song, the same steps) reach
the same tempo but not the same instants: over a take their phases drift.

**The evidence**, per pair of takes (:func:`pair_score`):

1. *Files*: the same frame rate, durations within ``PAIR_LENGTH_S`` (trimmed captures
   differ by a few frames). Takes that fail this are never scored.
2. *Motion*: the log of each take's α-weighted key-joint speed (the curve the beats
   are read from, :class:`engine.library.motion_curves.TakeCurves`) on one clock from
   the file's first frame, cut into ``PAIR_WINDOW_S`` windows; the score is the mean,
   over the windows, of their normalised cross-correlation at one lag, the best within
   ``±PAIR_LAG_S`` of what trimming the longer take's extra frames off its start or end
   explains. Windowed, so a stretch where the two
   drift in and out of phase counts as much as it lasts; at one small lag, so two
   takes of one tempo cannot line up by choosing their own phase (within ±0.1 s
   cross pairs of the salsa takes reach 0.42, within ±0.05 s 0.30; danced together 0.44-0.67).
   The score does not look at the takes' tempo estimates: a calm dancer's own
   estimate may be at another level and still its body moves with the others'.
3. *Names*: ``60_04`` and ``61_04`` (one take number, another subject prefix) are
   the CMU convention for the dancers of one take; a pair so named needs
   ``PAIR_MIN_SCORE - PAIR_NAME_BONUS`` instead of ``PAIR_MIN_SCORE``.

Takes linked by pairs are one group (connected components), see :func:`find_danced_together`.
The thresholds and the figures they came from: docs/decisions/015-takes-danced-together.md.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from engine.library.motion_curves import ANALYSIS_RATE, ENV_RATE, TakeCurves
from engine.motion.skeleton import Motion

# Files (step 1): durations within PAIR_LENGTH_S (12 frames at 120 fps, 4 at 40, 3 at 30).
PAIR_LENGTH_S = 0.1
# Motion (step 2): windows of PAIR_WINDOW_S every half window, at one lag within ±PAIR_LAG_S
# (the salsa pairs lag 10-30 ms) plus the difference of the durations (a capture trimmed
# at its start is shifted by what was trimmed).
PAIR_WINDOW_S = 3.0
PAIR_LAG_S = 0.05
# The pair threshold: 0.8 of the weakest pair danced together among salsa takes 01-03 (0.44;
# the best cross pair of them, 60_k against 61_j, 0.18), checked on 04-07 (together at least
# 0.46, the best cross pair 0.29; see the decision record).
PAIR_MIN_SCORE = 0.35
PAIR_NAME_BONUS = 0.05
SPEED_FLOOR = 0.02  # body heights/s added before the log: stillness is not -inf
_TAKE_NAME = re.compile(r"^(?P<subject>[A-Za-z0-9]+)[_-](?P<take>\d+)")


@dataclass(frozen=True)
class LibraryPartner:
    """A take already in the library that a take being imported may have been danced with:
    its stored ``motion``, ``source`` path, ``bpm`` and ``beat_frames (B,)`` (its cut: the
    first is a downbeat). A new take found danced with it joins its beat sequence; it is
    not re-cut (docs/decisions/015-takes-danced-together.md)."""

    motion: Motion
    source: str
    bpm: float
    beat_frames: np.ndarray


def speed_on_clock(an: TakeCurves) -> tuple[np.ndarray, float]:
    """``(log speed (N,), origin s)``: the take's α-weighted key-joint speed on the ``ENV_RATE``
    clock, sample 0 at ``origin`` seconds from the file's first frame."""
    t = np.arange(len(an.speed)) / ANALYSIS_RATE
    if len(t) == 0:
        return np.zeros(0), an.t0
    n = int(np.floor(t[-1] * ENV_RATE + 1e-9)) + 1
    return np.log(np.interp(np.arange(n) / ENV_RATE, t, an.speed) + SPEED_FLOOR), an.t0


def same_take_names(a: Optional[str], b: Optional[str]) -> bool:
    """Whether two file names are the CMU-style names of the dancers of one take: another
    subject prefix, the same take number (``60_04_scaled`` and ``61_04_scaled``)."""
    if not a or not b:
        return False
    ma, mb = _TAKE_NAME.match(Path(a).stem), _TAKE_NAME.match(Path(b).stem)
    return bool(ma and mb and ma["subject"] != mb["subject"] and int(ma["take"]) == int(mb["take"]))


def files_match(fps_a: float, frames_a: int, fps_b: float, frames_b: int) -> bool:
    """Step 1: the same frame rate and durations within ``PAIR_LENGTH_S``."""
    return (abs(fps_a - fps_b) <= 1e-6 * max(fps_a, fps_b)
            and abs(frames_a / fps_a - frames_b / fps_b) <= PAIR_LENGTH_S + 1e-9)


def pair_score(a: TakeCurves, b: TakeCurves, max_lag: Optional[float] = None) -> tuple[float, float]:
    """``(score, lag s)`` of step 2: the mean windowed normalised cross-correlation of the two
    takes' log speeds at the best common lag (one instant is ``lag`` s later in ``b``'s file
    than in ``a``'s). The lag is searched within ``±max_lag`` s when given; by default within
    ``±PAIR_LAG_S`` of the lags a trim explains: when ``b`` is ``D`` s shorter, its first
    ``0..D`` s may have been cut off (an instant then comes ``0..D`` s earlier in its file),
    and the same with ``a``. ``(-1, 0)`` when they overlap by less than one window."""
    x, ox = speed_on_clock(a)
    y, oy = speed_on_clock(b)
    shift = int(round((oy - ox) * ENV_RATE))  # sample i of x and i - shift of y are one file time
    if max_lag is None:
        trim = int(round((a.n_frames / a.fps - b.n_frames / b.fps) * ENV_RATE))  # > 0: b shorter
        pad = int(round(PAIR_LAG_S * ENV_RATE))
        k_lo, k_hi = min(0, -trim) - pad, max(0, -trim) + pad
    else:
        k_hi = int(round(max_lag * ENV_RATE))
        k_lo = -k_hi
    w = int(round(PAIR_WINDOW_S * ENV_RATE))
    lo, hi = max(0, shift - k_lo, shift - k_hi), min(len(x), len(y) + shift - k_hi, len(y) + shift - k_lo)
    starts = np.arange(lo, hi - w + 1, max(1, w // 2))
    if len(starts) == 0:
        return -1.0, 0.0
    xs = _standardised(np.stack([x[s:s + w] for s in starts]))
    best, lag = -np.inf, 0
    for k in range(k_lo, k_hi + 1):  # y index s - shift + k for x index s
        ys = _standardised(np.stack([y[s - shift + k:s - shift + k + w] for s in starts]))
        c = float(np.mean(np.sum(xs * ys, axis=1)))
        if c > best:
            best, lag = c, k
    return best, lag / ENV_RATE


def _standardised(rows: np.ndarray) -> np.ndarray:
    """Rows mean-removed and scaled to unit norm (a flat row stays zero)."""
    r = rows - rows.mean(axis=1, keepdims=True)
    norm = np.linalg.norm(r, axis=1, keepdims=True)
    return np.where(norm > 0, r / np.where(norm > 0, norm, 1.0), 0.0)


def danced_together(a: TakeCurves, b: TakeCurves, name_a: Optional[str] = None,
                    name_b: Optional[str] = None) -> bool:
    """Whether two takes are dancers of one capture (steps 1-3 above)."""
    if not files_match(a.fps, a.n_frames, b.fps, b.n_frames):
        return False
    need = PAIR_MIN_SCORE - (PAIR_NAME_BONUS if same_take_names(name_a, name_b) else 0.0)
    return pair_score(a, b)[0] >= need


def find_danced_together(analyses: Sequence[TakeCurves], sources: Optional[Sequence] = None,
                         candidates: Optional[Sequence[int]] = None) -> list[list[int]]:
    """Groups (sorted index lists, each of two takes or more) of takes danced together.

    ``analyses``: the takes' curves; ``sources``: their file names (for step 3);
    ``candidates``: the indices that may be grouped (default: all). Pairs are linked
    into groups by connected components, so a dancer that lines up with one of a
    trio joins the trio.
    """
    n = len(analyses)
    idx = list(range(n)) if candidates is None else list(candidates)
    names = list(sources) if sources is not None else [None] * n
    parent = {i: i for i in idx}

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for p, i in enumerate(idx):
        for j in idx[p + 1:]:
            if root(i) != root(j) and danced_together(analyses[i], analyses[j], names[i], names[j]):
                parent[root(j)] = root(i)
    groups: dict = {}
    for i in idx:
        groups.setdefault(root(i), []).append(i)
    return sorted((sorted(g) for g in groups.values() if len(g) > 1), key=lambda g: g[0])
