"""A take's kinematic curves, on clocks that do not depend on its frame rate (SPEC §2).

Steps 1 and 2 of :mod:`engine.library.motion_tempo`'s method: every key joint's speed
on fixed clocks (``VIEW_RATE``, ``ANALYSIS_RATE``, ``ENV_RATE``), so the same take at 120,
60 or 30 fps gives the same numbers, and the take's *active* part (a leading T-pose
frame and leading/trailing stillness left out).

Also here: the minima envelope the beats are tracked on (``active_envelope``), the
peak-jerk accent curve bars are started by, the curve shown to a person checking a
take's beats (``beat_curve``) and the kinematic minima a dance lands on
(``kinematic_minima``).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from engine.library.features import JOINT_WEIGHTS
from engine.signal1d import find_peaks, gaussian_smooth, relative_minima
from engine.motion.contacts import intervals, planted_feet
from engine.motion.skeleton import CANONICAL_HEIGHT, Motion


def gaussian_filter1d(*args, **kwargs):
    """scipy's, imported on first use: scipy.ndimage costs a start-up (which analyses no take) 0.4 s."""
    from scipy.ndimage import gaussian_filter1d as smooth

    return smooth(*args, **kwargs)


ENV_RATE = 100.0  # Hz: the envelope clock, independent of the file's fps
# Positions are resampled (cubic) onto this clock before anything is measured, so
# the same take at 24, 30, 60, 120 or 240 fps gives the same curves, beats and
# segment count (94_01 gave 42 segments at 30 fps against 44 at 120 fps when the
# speeds were taken at the file's own rate).
ANALYSIS_RATE = 120.0
# ...from the take as seen at VIEW_RATE (:func:`_view`): a 120 or 60 fps take's frames on
# that clock are exactly its 30 fps export's, so every decision (active part, tempo,
# beats, calm phase) is made on the same numbers at 120, 60 and 30 fps (a calibration
# pose is looked for in the file's own frames, and the analysis starts at the next
# view sample).
# Seen at their own rate the copies differed by what the 30 fps one cannot hold, and a
# weak minimum then held a beat at 120 fps but not at 30 (60_07 alone: 6 segments, 5).
# The tempo lives far below 15 Hz (speeds are smoothed over SPEED_SMOOTH_S = 40 ms).
VIEW_RATE = 30.0
SPEED_SMOOTH_S = 0.04  # Gaussian sigma applied to the speed curve, seconds
IMPULSE_SIGMA_S = 0.03  # Gaussian sigma of each minimum's impulse, seconds
# A calibration pose (:func:`_calibration_frames`): leading frames (within the first
# 0.1 s) from which some joint moves faster than 5 body heights/s (8.5 m/s; dance
# reaches 4-7 at its very fastest, 1-2 typically) and twice the take's median.
CALIBRATION_SPEED = 5.0
CALIBRATION_FACTOR = 2.0
CALIBRATION_MAX_S = 0.1
# The active part (:func:`_active_range`): from where the smoothed speed first rises
# above ACTIVE_HIGH of the take's median (back to where it was still, below
# STILL_LOW of it) to the same on the way out.
ACTIVE_HIGH = 0.5
STILL_LOW = 0.2
ACCENT_FPS = VIEW_RATE  # the clock of a take's peak jerk (:func:`_accent`)


def _calibration_frames(pos: np.ndarray, fps: float) -> int:
    """Number of leading frames that are a calibration pose (e.g. a T-pose frame 0).

    Such frames jump to the dance pose faster than a body can move: some joint's
    speed from one frame to the next is above ``CALIBRATION_SPEED`` body heights/s
    and ``CALIBRATION_FACTOR`` times the take's median (the fastest joint's, frame
    to frame). Only frames within the first ``CALIBRATION_MAX_S`` count. Both are
    in seconds, not frames: the salsa takes blend from their T-pose over 1/30 s,
    four frames at 120 fps but one at 30, and counting frames made the analysis of
    one take start 17 ms later at 120 fps than at 30 (and its beats differ).
    """
    if pos.shape[0] < 10:
        return 0
    speed = np.linalg.norm(np.diff(pos, axis=0), axis=-1).max(axis=1) * fps / CANONICAL_HEIGHT  # (F-1,)
    limit = max(CALIBRATION_SPEED, CALIBRATION_FACTOR * float(np.median(speed)))
    skip = 0
    while skip < len(speed) - 1 and skip / fps < CALIBRATION_MAX_S and speed[skip] > limit:
        skip += 1
    return skip


def _smoothed_joint_speeds(pos: np.ndarray, first: int, fps: float) -> np.ndarray:
    """Speed ``(F, J)`` in body heights/s of every joint, from positions smoothed over
    ``SPEED_SMOOTH_S`` (so capture jitter does not make false minima). Frames before
    ``first`` (calibration) copy the first real frame's speeds."""
    speed = np.zeros(pos.shape[:2])
    p = pos[first:]
    if len(p) < 3:
        return speed
    p = gaussian_filter1d(p, SPEED_SMOOTH_S * fps, axis=0, mode="nearest")
    speed[first:] = np.linalg.norm(np.gradient(p, axis=0), axis=-1) * fps / CANONICAL_HEIGHT
    speed[:first] = speed[first]
    return speed


def _active_range(speed: np.ndarray, first: int, fps: float) -> tuple[int, int]:
    """Frames ``[start, stop)`` between leading and trailing stillness.

    The speed is smoothed over 0.1 s (capture jitter averages out). The active
    part runs from the first to the last frame at which it exceeds
    ``ACTIVE_HIGH`` times the take's median (dancing), widened on each side to
    where it falls to ``STILL_LOW`` of the median (still). Two thresholds, not
    one: a take that ends (or starts) slowly hovers about a single threshold,
    and whether a resampled copy crossed it a frame or two from the end decided
    where the active part ended (61_04 at 30 fps lost its last half second and
    two beats); a blip left at the start by a calibration pose was "moving".
    """
    s = speed[first:]
    if len(s) == 0:
        return first, first
    s = gaussian_filter1d(s, 0.1 * fps, mode="nearest")
    med = np.median(s)
    dancing = np.nonzero(s > ACTIVE_HIGH * med)[0]
    if len(dancing) == 0:
        return first, len(speed)
    still = np.nonzero(s <= STILL_LOW * med)[0]
    before = still[still < dancing[0]]
    after = still[still > dancing[-1]]
    a = int(before[-1]) + 1 if len(before) else 0
    b = int(after[0]) if len(after) else len(s)
    return first + a, first + b


def _envelope(speed: np.ndarray, fps: float) -> np.ndarray:
    """Minima-impulse envelope on the ``ENV_RATE`` clock, starting at the speed curve's frame 0."""
    n = len(speed)
    t_src = np.arange(n) / fps
    n_env = max(int(np.floor(t_src[-1] * ENV_RATE)) + 1, 1)
    t_env = np.arange(n_env) / ENV_RATE
    s = np.interp(t_env, t_src, speed)
    # Minima at least 0.1 s apart: faster than 600 "beats" per minute is jitter.
    # (signal1d's find_peaks is scipy's, without importing scipy.signal: 1.5 s of a first start.)
    idx, prominence = find_peaks(-s, min_prominence=0.02 * (np.median(s) + 1e-9), distance=max(1, int(0.1 * ENV_RATE)))
    env = np.zeros(n_env)
    env[idx] = prominence
    return gaussian_filter1d(env, IMPULSE_SIGMA_S * ENV_RATE, mode="constant")


@dataclass
class TakeCurves:
    """A take's kinematic curves on the ANALYSIS_RATE clock (see :func:`analyse_curves`)."""

    fps: float
    n_frames: int
    t0: float  # seconds of analysis frame 0 (the first frame after a calibration pose)
    joint_speeds: np.ndarray  # (A, J) body heights/s
    speed: np.ndarray  # (A,) α-weighted
    start: int  # active part, analysis frames [start, stop)
    stop: int
    accent: Optional[np.ndarray] = None  # peak jerk over the joints on the ACCENT_FPS clock from source time 0
    # Steps: times (s from the take's first frame) at which a foot plants again after
    # lifting (:func:`_foot_plants`), both feet, sorted; the body's count (motion_tempo).
    plants: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def steps_within(self, a: float, b: float) -> int:
        """Steps (foot plants) between ``a`` and ``b`` seconds from the take's first frame."""
        return int(np.count_nonzero((self.plants >= a) & (self.plants < b)))

    def to_source(self, a):
        """Analysis frame(s) -> fractional source frame(s)."""
        return (self.t0 + np.asarray(a, dtype=np.float64) / ANALYSIS_RATE) * self.fps

    @property
    def active_source(self) -> tuple[int, int]:
        if self.stop <= self.start:
            s = int(np.clip(round(float(self.to_source(self.start))), 0, self.n_frames))
            return s, s
        a = int(np.clip(np.ceil(float(self.to_source(self.start)) - 1e-6), 0, self.n_frames))
        b = int(np.clip(np.floor(float(self.to_source(self.stop - 1)) + 1e-6) + 1, a, self.n_frames))
        return a, b


def _resample(pos: np.ndarray, fps: float, t_out: np.ndarray) -> np.ndarray:
    """Positions ``(F, J, 3)`` at ``fps`` (frame 0 at time 0) at times ``t_out``: cubic, joint by joint
    (so an hour of mocap never needs one spline of all joints at once)."""
    t_src = np.arange(pos.shape[0]) / fps
    if pos.shape[0] < 4:
        return np.stack([np.stack([np.interp(t_out, t_src, pos[:, j, k]) for k in range(3)], -1)
                         for j in range(pos.shape[1])], axis=1)
    from scipy.interpolate import CubicSpline  # here: scipy.interpolate costs a start-up 0.6 s

    out = np.empty((len(t_out),) + pos.shape[1:])
    for j in range(pos.shape[1]):
        out[:, j] = CubicSpline(t_src, pos[:, j], axis=0)(t_out)
    return out


def _view(pos: np.ndarray, fps: float) -> np.ndarray:
    """The take as ``VIEW_RATE`` samples ``(V, J, 3)``, sample k at time k / VIEW_RATE: the
    file's own frames when its rate is a whole multiple of it (a 120 fps take's every 4th
    frame is exactly what its 30 fps export holds), cubic between frames otherwise."""
    step = fps / VIEW_RATE
    if step >= 1.0 and abs(step - round(step)) < 1e-6:
        return pos[:: int(round(step))]
    t = np.arange(int(np.floor((pos.shape[0] - 1) / fps * VIEW_RATE + 1e-9)) + 1) / VIEW_RATE
    return _resample(pos, fps, t)


def analyse_curves(pos: np.ndarray, fps: float) -> TakeCurves:
    """Calibration frame, speeds and active part of a take, on the ANALYSIS_RATE clock.

    Everything is measured on the take seen at ``VIEW_RATE`` (:func:`_view`), so the
    same take at 120, 60 or 30 fps gives the very same samples, curves and decisions
    (unless only its faster copies show a calibration pose, see below).
    Only the key joints (α > 0) are resampled; the others stay zero (their weight is 0
    everywhere below).
    """
    F = pos.shape[0]
    view = _view(pos, fps)
    # The calibration pose is found on the file's own frames (a jump that is impossible
    # in 1/120 s may be a fast hand in 1/30 s) and the analysis starts at the first view
    # sample after it: 3 frames at 120 fps, 2 at 60 and 1 at 30 all start at 1/30 s.
    first = int(np.ceil(_calibration_frames(pos, fps) / fps * VIEW_RATE - 1e-6))
    t0 = first / VIEW_RATE
    t_end = (len(view) - 1) / VIEW_RATE
    n = int(np.floor((t_end - t0) * ANALYSIS_RATE + 1e-9)) + 1 if len(view) > first else 0
    keys = np.nonzero(JOINT_WEIGHTS)[0]
    pa = np.zeros((n, pos.shape[1], 3))
    if n > 0:
        pa[:, keys] = _resample(view[first:, keys], VIEW_RATE, np.arange(n) / ANALYSIS_RATE)
    joint_speeds = _smoothed_joint_speeds(pa, 0, ANALYSIS_RATE) if n else np.zeros((0, pos.shape[1]))
    speed = joint_speeds @ JOINT_WEIGHTS
    start, stop = _active_range(speed, 0, ANALYSIS_RATE) if n else (0, 0)
    return TakeCurves(fps=float(fps), n_frames=F, t0=t0, joint_speeds=joint_speeds, speed=speed,
                     start=int(start), stop=int(stop), accent=_accent(view, VIEW_RATE),
                     plants=_foot_plants(view[first:], VIEW_RATE) + t0)


def _foot_plants(view: np.ndarray, rate: float) -> np.ndarray:
    """Times (s from ``view``'s sample 0) of the steps of positions ``(V, J, 3)`` at ``rate``:
    every contact of a foot (``contacts.planted_feet``) that follows a lift of that foot,
    both feet, sorted. Seen at ``VIEW_RATE`` like every other curve, so a take's steps are
    the same at 120, 60 and 30 fps."""
    if view.shape[0] < 4:
        return np.zeros(0)
    flags = planted_feet(view, rate)
    starts = [a for k in range(flags.shape[1]) for a, _ in intervals(flags[:, k]) if a > 0]
    return np.sort(np.asarray(starts, dtype=np.float64)) / rate


def _accent(pos: np.ndarray, fps: float) -> np.ndarray:
    """Peak jerk over all joints (m/s³) of positions ``(F, J, 3)`` at ``fps``, seen at
    ``ACCENT_FPS`` (resampled, cubic; frame k at time k / ACCENT_FPS): the measure
    a dance's joins are judged by (``evaluate.join_figures``)."""
    t = np.arange(int(np.floor((pos.shape[0] - 1) / fps * ACCENT_FPS + 1e-9)) + 1) / ACCENT_FPS
    if len(t) < 4:
        return np.zeros(len(t))
    # Cubic, as the analysis clock: at 120, 60 or 30 fps the samples are the file's own
    # frames, at 40 or 24 fps a linear blend of two frames had jerk of its own (the
    # calm phase of 60_03 flipped at 40 fps).
    p = pos if fps == ACCENT_FPS else _resample(pos, fps, t)
    jerk = np.linalg.norm(p[3:] - 3 * p[2:-1] + 3 * p[1:-2] - p[:-3], axis=-1).max(axis=1) * ACCENT_FPS ** 3
    return np.concatenate([[jerk[0], jerk[0]], jerk, [jerk[-1]]])  # frame f = k + 2 (as the evaluation)


def active_envelope(an: "TakeCurves") -> tuple[Optional[np.ndarray], float]:
    """The minima envelope of a take's active part and the time (s from the take's first
    frame) of its sample 0; None when the active part is too short to track."""
    if an.stop - an.start < max(4, int(0.5 * ANALYSIS_RATE)):
        return None, 0.0
    return _envelope(an.speed[an.start:an.stop], ANALYSIS_RATE), an.t0 + an.start / ANALYSIS_RATE


def beat_curve(motion: Motion) -> tuple[np.ndarray, np.ndarray]:
    """The curve a take's beats are read from, for a person to check them by eye:
    ``(times (A,) s from the take's first frame, α-weighted key-joint speed (A,))``
    on the ``ANALYSIS_RATE`` clock; the beats sit at its dips."""
    an = analyse_curves(motion.world_positions(), float(motion.fps))
    return an.t0 + np.arange(len(an.speed)) / ANALYSIS_RATE, an.speed


# Landing on the beat (``compose.render``): the motion's own kinematic beats, the
# local minima of the summed joint speed (the measure ``evaluate.beat_align_aist``
# reads), at least KINEMATIC_ORDER_S apart, after smoothing over KINEMATIC_SMOOTH_S.
KINEMATIC_ORDER_S = 0.15
KINEMATIC_SMOOTH_S = 0.02


def kinematic_minima(motion: Motion, positions: Optional[np.ndarray] = None) -> np.ndarray:
    """Times (s, from frame 0) of the local minima of the summed joint speed of ``motion``."""
    pos = motion.world_positions() if positions is None else positions
    fps = float(motion.fps)
    if pos.shape[0] < 5:
        return np.zeros(0)
    speed = np.linalg.norm(np.gradient(pos, axis=0), axis=-1).sum(axis=1) * fps
    if KINEMATIC_SMOOTH_S * fps > 0.3:
        speed = gaussian_smooth(speed, KINEMATIC_SMOOTH_S * fps)
    order = max(1, int(round(KINEMATIC_ORDER_S * fps)))
    return relative_minima(speed, order) / fps  # numpy, not scipy.signal: Generate runs at a start
