"""A take's tempo and beats from its own kinematics, and 4-count cutting (SPEC §2).

Kinematic beats are the local minima of the key joints' speed (the moments a
dancer "hits" a pose). The method, per take:

1. Every key joint's speed (body heights/s) from lightly smoothed positions of
   the take seen at ``VIEW_RATE`` (30 Hz: a 120 or 60 fps take's frames on that
   clock are its 30 fps export's), resampled onto fixed clocks (``ANALYSIS_RATE``,
   ``ENV_RATE``), so the same take at 120, 60 or 30 fps gives the same numbers.
2. The *active* part: a leading T-pose calibration frame (a pose jump no body
   can make in one frame) and leading/trailing stillness are left out.
3. Periodicity ``r(τ)``: per key joint, the normalised autocorrelation of its
   speed and of its deceleration (an onset-like curve), pooled with the eq. 2
   weights α (``_joint_periodicity``).
4. Tempo: a beat period ``T`` scores the mean of ``r`` at the metrical lags
   ``T, 2T, 4T, 8T`` (beat, half bar, bar, two bars), times an octave prior
   (below). The best BPM on a fine log grid (0.07% steps) wins.
5. Beats: on an envelope with an impulse at every minimum of the α-weighted
   speed (as tall as the minimum is deep), the beat sequence that collects most
   envelope less a cost for every interval off the period (dynamic programming,
   ``_track_beats``).

**Octave choice.** Kinematic minima may come on every beat, on every other
beat, or on half-beats, and the metrical score alone cannot tell a beat from
its double (both see the bar). The prior decides: a log-normal bump centred
on ``PRIOR_CENTER_BPM`` = 127 BPM (the geometric centre of the 90–180 BPM
range most dance music sits in) with a width of ``PRIOR_OCTAVES`` = 0.75
octave. Minima every 0.5 s give 120, not 60 or 240; minima every 1 s give
120 too (60 would need the prior's support far out). When the best score at
half or double the winner comes within ``OCTAVE_TIE`` of it the octave is
"too close to call" and the take is marked uncertain; so is a take whose
periodicity is below ``MIN_PERIODICITY``. A user who knows better gives
``bpm`` and ``first_beat``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from engine.library.features import JOINT_WEIGHTS
from engine.messages import msg
from engine.signal1d import find_peaks, gaussian_smooth, relative_minima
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
MIN_BPM, MAX_BPM = 40.0, 320.0  # candidate grid (kinematic periods)
PRIOR_CENTER_BPM = 127.0
PRIOR_OCTAVES = 0.75
METRICAL_MULTIPLES = (1, 2, 4, 8)  # beat, half bar, bar, two bars
# The beat tracker (:func:`_track_beats`): an interval r periods long costs
# BEAT_TIGHTNESS · ln(r)² against the envelope scaled to a tallest minimum of 1, so a
# minimum half as deep as the take's deepest pulls a beat up to 17 % off the period
# (about the ±15 % the tracker searched beat by beat before), a full one 25 %, a
# fifth of one 10 %. BEAT_FLOOR: the least envelope (same scale) that holds a beat.
BEAT_TIGHTNESS = 20.0
BEAT_FLOOR = 0.05
OCTAVE_TIE = 0.85  # second octave scoring above this fraction of the best: uncertain
# Pooled periodicity below this is what aperiodic (smoothed random) motion of
# 20 s reaches (0.01–0.04); real dance takes measure 0.05–0.2, clean generated
# rhythms 0.4–0.9. FULL_PERIODICITY maps to confidence 1.
MIN_PERIODICITY = 0.06
FULL_PERIODICITY = 0.3
BEATS_PER_SEGMENT = 4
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
# Where a take's bars start (:func:`_calm_downbeats`): the beat phase, of the four,
# whose beats are calmest (least peak jerk within ±ACCENT_WINDOW_S, seen at
# ACCENT_FPS), unless the first beat is within CALM_MARGIN of it. Segments are cut
# there, so joins fall where the mocap itself does not jerk (05_20 jerks 2.5×
# more on its tracked "1" than mid-bar; cut there, every join looked rough).
ACCENT_FPS = VIEW_RATE
ACCENT_WINDOW_S = 1.0 / 6.0
CALM_MARGIN = 0.9
CALM_TIE = 0.05
# Group estimates (:func:`estimate_tempi`). Takes of one style may dance faster or
# slower than each other, but not at another metrical level: within one style
# group, every take's tempo is its own best within ±LEVEL_WINDOW of the level that
# the group's takes together support best. A take whose own evidence there is below
# LEVEL_MIN_SUPPORT of its best keeps its own estimate.
LEVEL_WINDOW = 0.12
LEVEL_MIN_SUPPORT = 0.5
# Metrical relations between a take's level and its style's (salsa's 3 steps in 4
# beats make 3:4 errors, 125 BPM for 165): a take at one of these ratios, within
# LEVEL_RATIO_TOL, of the style's level is moved to it.
LEVEL_RATIOS = (0.5, 2.0 / 3.0, 0.75, 1.0, 4.0 / 3.0, 1.5, 2.0)
LEVEL_RATIO_TOL = LEVEL_WINDOW
# Takes of one routine (danced together: same length, tempi close) share one tempo
# from their pooled periodicity when their own estimates lie within ROUTINE_CLOSE
# of each other and their durations within ROUTINE_LENGTH.
ROUTINE_CLOSE = 0.08
ROUTINE_LENGTH = 0.005
_BPM_GRID = np.exp(np.linspace(np.log(MIN_BPM), np.log(MAX_BPM), 3000))  # 0.07% steps


@dataclass
class MotionTempo:
    """Tempo of one take.

    ``bpm``; ``confidence`` in [0, 1]; ``uncertain``; ``beat_frames (B,)``
    float frame positions in the take; ``warning`` (str or None);
    ``fps``, ``n_frames``; ``active`` ``(start, stop)`` frames of the part
    that was analysed (calibration frame and stillness excluded);
    ``user_given`` when ``bpm`` came from the caller.
    """

    bpm: float
    confidence: float
    uncertain: bool
    beat_frames: np.ndarray
    warning: Optional[str]
    fps: float
    n_frames: int
    active: tuple[int, int]
    user_given: bool = False
    candidates: dict = field(default_factory=dict)
    # Evidence for group decisions (None when the tempo was given or not measurable):
    # ``periodicity_curve`` r(τ) on the ENV_RATE clock and ``score`` on ``_BPM_GRID``.
    periodicity_curve: Optional[np.ndarray] = field(default=None, repr=False)
    score: Optional[np.ndarray] = field(default=None, repr=False)
    shared_with: int = 1  # takes whose pooled periodicity gave this tempo (1 = this take alone)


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


def _joint_periodicity(speeds: np.ndarray, fps: float) -> np.ndarray:
    """Autocorrelation ``r(τ)`` (envelope samples) pooled over the key joints.

    Each key joint contributes, weighted by its eq. 2 weight α, the mean of
    the normalised autocorrelations of its speed curve and of its
    deceleration (rectified negative derivative, the onset-like curve that
    peaks as the joint brakes into a minimum). Pooling per joint keeps a
    hand's rhythm from being masked by the feet moving out of phase with it.
    """
    n = speeds.shape[0]
    t_src = np.arange(n) / fps
    t_env = np.arange(int(np.floor(t_src[-1] * ENV_RATE)) + 1) / ENV_RATE
    joints = np.nonzero(JOINT_WEIGHTS)[0]
    s = np.stack([np.interp(t_env, t_src, speeds[:, j]) for j in joints])  # (Jk, n)
    decel = gaussian_filter1d(np.maximum(0.0, -np.gradient(s, axis=1)), IMPULSE_SIGMA_S * ENV_RATE, axis=1)
    ac = _autocorrelation(np.concatenate([s, decel]))  # one batched FFT
    k = len(joints)
    r = JOINT_WEIGHTS[joints] @ (0.5 * (ac[:k] + ac[k:]))
    return r / JOINT_WEIGHTS[joints].sum()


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


def _autocorrelation(x: np.ndarray) -> np.ndarray:
    """Unbiased, mean-removed autocorrelation normalised to ``r(0) = 1``, along the last axis.

    ``x (..., n)``; a flat signal gives zeros.
    """
    x = x - x.mean(axis=-1, keepdims=True)
    n = x.shape[-1]
    size = 1 << int(np.ceil(np.log2(2 * n)))
    spec = np.fft.rfft(x, size, axis=-1)
    ac = np.fft.irfft(spec.real ** 2 + spec.imag ** 2, size, axis=-1)[..., :n]
    ac /= np.arange(n, 0, -1)  # unbiased: each lag by its overlap
    zero = ac[..., :1]
    return np.where(zero > 0, ac / np.where(zero > 0, zero, 1.0), 0.0)


def _prior(bpm):
    return np.exp(-0.5 * (np.log2(np.asarray(bpm) / PRIOR_CENTER_BPM) / PRIOR_OCTAVES) ** 2)


def _score_grid(r: np.ndarray):
    """BPM grid, metrical periodicity per BPM, and prior-weighted score.

    A beat period ``T`` scores the mean of ``r`` at ``T, 2T, 4T, 8T``: dance
    repeats at the beat, the half bar, the bar and the two bars, so the true
    beat collects all four, a half-beat candidate loses the first and a
    double-beat candidate is no better than the beat (the prior then decides).
    """
    bpms = _BPM_GRID
    lags = 60.0 / bpms * ENV_RATE  # envelope samples
    max_lag = 0.6 * (len(r) - 1)  # longer lags have too little overlap to trust
    per = np.zeros(len(bpms))
    count = np.zeros(len(bpms))
    for m in METRICAL_MULTIPLES:
        ml = m * lags
        ok = ml <= max_lag
        per[ok] += np.interp(ml[ok], np.arange(len(r)), r)
        count[ok] += 1
    per = np.where(count > 0, per / np.maximum(count, 1), 0.0)
    score = np.clip(per, 0.0, None) * _prior(bpms)
    return bpms, per, score


def _local_best(bpms, score, target, rel=0.04):
    sel = (bpms > target * (1 - rel)) & (bpms < target * (1 + rel))
    return float(score[sel].max()) if np.any(sel) else 0.0


def _track_beats(env: np.ndarray, period: float, path: Optional[np.ndarray] = None) -> np.ndarray:
    """Beat positions (envelope samples) at a known period: the whole sequence that
    collects most envelope, less ``BEAT_TIGHTNESS · ln(interval / period)²`` for every
    interval (dynamic programming, as Ellis 2007 tracks music beats; :func:`_beat_sequence`),
    each beat then on its own minimum (:func:`_place_beats`). ``path``: the sequence
    decided already (a routine's, on its dancers' pooled envelope).

    The sequence is chosen as a whole, so a stretch where the minima come early or
    late, or not at all, costs a few off-period intervals and the beats are back on
    the minima after it. Beat by beat (each snapped to the strongest minimum within
    ±15 % of its prediction), one weak bump taken or missed left every later beat
    coasting a third of a beat off the minima (60_07 from 11.5 s on), and which one
    it was turned on the frame rate the take came at.
    """
    if len(env) == 0 or period <= 0 or float(env.max()) <= 0:
        return np.zeros(0)
    return _place_beats(env, _beat_sequence(env, period) if path is None else path, period)


def _beat_sequence(env: np.ndarray, period: float) -> np.ndarray:
    """The best beat sequence (envelope sample indices) of :func:`_track_beats`."""
    n = len(env)
    e = env / float(env.max())
    gaps = np.arange(max(1, int(np.floor(0.5 * period))), int(np.ceil(2.0 * period)) + 1)
    penalty = BEAT_TIGHTNESS * np.log(gaps / period) ** 2
    score = e.copy()  # best total of a sequence whose last beat is at t
    back = np.full(n, -1)  # the beat before it (-1: t is the first beat)
    # A beat's predecessor lies at least gaps[0] samples before it, so each block of
    # gaps[0] samples depends only on the scores before the block.
    step = int(gaps[0])
    for t0 in range(step, n, step):
        t = np.arange(t0, min(n, t0 + step))
        tau = t[:, None] - gaps[None, :]
        cand = np.where(tau >= 0, score[np.maximum(tau, 0)] - penalty[None, :], -np.inf)
        j = np.argmax(cand, axis=1)
        score[t] = e[t] + cand[np.arange(len(t)), j]
        back[t] = tau[np.arange(len(t)), j]
    last = max(0, int(np.floor(n - 1 - period)))
    t = last + int(np.argmax(score[last:]))  # the best sequence ends within the last period
    path = []
    while t >= 0:
        path.append(t)
        t = int(back[t])
    return np.asarray(path[::-1], dtype=int)


def _place_beats(env: np.ndarray, path: np.ndarray, period: float) -> np.ndarray:
    """Beats (envelope samples) of a sequence ``path``: the sequence says which minimum
    each beat is, and the beat is then that minimum's own time (the peak of its impulse
    within an impulse's width; parabolic), not the compromise with the period. A beat
    with no peak above ``BEAT_FLOOR`` there is not held (the grid run on through a held
    pose) and stays where the sequence put it."""
    n = len(env)
    e = env / float(env.max())
    reach = max(1, int(round(IMPULSE_SIGMA_S * ENV_RATE)))
    beats, held = [], []
    for b in path:
        b = int(b)
        lo, hi = max(1, b - reach), min(n - 2, b + reach)
        x, h = float(b), False
        if hi >= lo:
            k = np.arange(lo, hi + 1)
            peaks = k[(e[k] > BEAT_FLOOR) & (e[k] >= e[k - 1]) & (e[k] >= e[k + 1])]
            if len(peaks):
                c = int(peaks[np.argmax(e[peaks])])
                h, x = True, float(c)
                den = e[c - 1] - 2.0 * e[c] + e[c + 1]
                if den < 0:
                    x += float(np.clip(0.5 * (e[c - 1] - e[c + 1]) / den, -0.5, 0.5))
        beats.append(x)
        held.append(h)
    # A beat within half a period of either end of the envelope that no minimum
    # holds is only the grid run on to the edge: whether it exists depends on the
    # frame the take happens to end on (a resampled copy ends a frame earlier or
    # later), so it is dropped and the same take at any frame rate gives the same
    # beats and segments.
    a, z = 0, len(beats)
    while z > a and not held[z - 1] and beats[z - 1] > n - 1 - 0.5 * period:
        z -= 1
    while a < z and not held[a] and beats[a] < 0.5 * period:
        a += 1
    return np.asarray(beats[a:z])


def _active_envelope(an: "_Analysis") -> tuple[Optional[np.ndarray], float]:
    """The minima envelope of a take's active part and the time (s from the take's first
    frame) of its sample 0; None when the active part is too short to track."""
    if an.stop - an.start < max(4, int(0.5 * ANALYSIS_RATE)):
        return None, 0.0
    return _envelope(an.speed[an.start:an.stop], ANALYSIS_RATE), an.t0 + an.start / ANALYSIS_RATE


def _routine_sequence(analyses: list, bpm: float) -> Optional[np.ndarray]:
    """One beat sequence (times, s from the takes' first frame) for the dancers of one
    routine: :func:`_beat_sequence` on their envelopes pooled on one clock (each scaled
    to its own deepest minimum), so they count the same beats; each dancer's beats are
    then placed on its own minima. Decided take by take, two exports of one capture
    (05_20) took different paths through a stretch of weak, irregular minima and their
    first bars began 19 frames apart."""
    envs = [_active_envelope(an) for an in analyses]
    envs = [(e, o) for e, o in envs if e is not None and float(e.max()) > 0]
    if not envs:
        return None
    origin = min(o for _, o in envs)
    end = max(o + (len(e) - 1) / ENV_RATE for e, o in envs)
    t = origin + np.arange(int(np.floor((end - origin) * ENV_RATE + 1e-9)) + 1) / ENV_RATE
    on_clock = [np.interp(t, o + np.arange(len(e)) / ENV_RATE, e / float(e.max()), left=0.0, right=0.0)
                for e, o in envs]
    period = 60.0 / bpm * ENV_RATE
    # Only dancers captured together: a minimum of one must be a minimum of the others
    # within two impulse widths (the salsa pairs lag 10-30 ms), else (takes of one routine
    # captured apart, or one dancer a fraction of a beat behind) each keeps its own sequence.
    reach = int(round(2 * IMPULSE_SIGMA_S * ENV_RATE))
    if any(abs(_best_lag(on_clock[0], e, int(0.5 * period))) > reach for e in on_clock[1:]):
        return None
    return origin + _beat_sequence(np.mean(on_clock, axis=0), period) / ENV_RATE


def _best_lag(a: np.ndarray, b: np.ndarray, max_lag: int) -> int:
    """The shift (samples, within ±``max_lag``) of ``b`` that best matches ``a`` (cross-correlation)."""
    n = len(a)
    lags = np.arange(-max_lag, max_lag + 1)
    cc = [float(np.dot(a[max(0, k):n + min(0, k)], b[max(0, -k):n - max(0, k)])) for k in lags]
    return int(lags[int(np.argmax(cc))])


def _warning(source, bpm, reason):
    if source:
        return msg("tempo.uncertain", "{path}: motion tempo uncertain ({reason}); using {bpm:.1f} BPM. If that is "
                   "wrong, give it with --bpm N --first-beat SECONDS.", path=source, reason=reason, bpm=bpm)
    return msg("tempo.uncertain_take", "this take: motion tempo uncertain ({reason}); using {bpm:.1f} BPM. If that "
               "is wrong, give it with --bpm N --first-beat SECONDS.", reason=reason, bpm=bpm)


@dataclass
class _Analysis:
    """A take's kinematic curves on the ANALYSIS_RATE clock (see :func:`_analyse`)."""

    fps: float
    n_frames: int
    t0: float  # seconds of analysis frame 0 (the first frame after a calibration pose)
    joint_speeds: np.ndarray  # (A, J) body heights/s
    speed: np.ndarray  # (A,) α-weighted
    start: int  # active part, analysis frames [start, stop)
    stop: int
    accent: Optional[np.ndarray] = None  # peak jerk over the joints on the ACCENT_FPS clock from source time 0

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


def _analyse(pos: np.ndarray, fps: float) -> _Analysis:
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
    return _Analysis(fps=float(fps), n_frames=F, t0=t0, joint_speeds=joint_speeds, speed=speed,
                     start=int(start), stop=int(stop), accent=_accent(view, VIEW_RATE))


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


def beat_curve(motion: Motion) -> tuple[np.ndarray, np.ndarray]:
    """The curve a take's beats are read from, for a person to check them by eye:
    ``(times (A,) s from the take's first frame, α-weighted key-joint speed (A,))``
    on the ``ANALYSIS_RATE`` clock; the beats sit at its dips."""
    an = _analyse(motion.world_positions(), float(motion.fps))
    return an.t0 + np.arange(len(an.speed)) / ANALYSIS_RATE, an.speed


def _best_near(score: np.ndarray, target: float, rel: float) -> int:
    """Index of the best score on ``_BPM_GRID`` within ``target·(1 ± rel)``."""
    sel = np.nonzero((_BPM_GRID >= target / (1 + rel)) & (_BPM_GRID <= target * (1 + rel)))[0]
    if len(sel) == 0:
        return int(np.argmin(np.abs(np.log(_BPM_GRID / target))))
    return int(sel[np.argmax(score[sel])])


def estimate_tempo(
    motion: Motion,
    *,
    bpm: Optional[float] = None,
    first_beat: Optional[float] = None,
    source: Optional[str] = None,
    positions: Optional[np.ndarray] = None,
) -> MotionTempo:
    """Tempo and beats of a canonical take from its kinematics.

    ``bpm`` (beats per minute) and ``first_beat`` (seconds from the take's
    first frame) override the estimate; with both given the beats are a
    regular grid. ``source`` names the file in the warning. ``positions``
    (F, J, 3) may be passed when the caller already ran forward kinematics.
    Everything is measured on the ``ANALYSIS_RATE`` clock, so the result does
    not depend on the file's frame rate (24–240 fps).
    """
    if bpm is not None and bpm <= 0:
        raise ValueError("bpm must be positive")
    pos = motion.world_positions() if positions is None else positions
    return _estimate(_analyse(pos, float(motion.fps)), bpm=bpm, first_beat=first_beat, source=source)


def _estimate(an: _Analysis, *, bpm=None, first_beat=None, source=None, near=None, curve=None,
              shared_with=1, sequence=None) -> MotionTempo:
    """:func:`estimate_tempo` on an analysed take. ``near`` = (bpm, rel): the estimate is the best
    tempo in that window (a group's decision); ``curve``: a pooled periodicity used instead of the
    take's own (a routine's); ``sequence``: the routine's beat sequence (s, :func:`_routine_sequence`)."""
    fps, F = an.fps, an.n_frames
    start, stop = an.start, an.stop
    est_bpm, periodicity, octave_ratio, candidates = None, 1.0, 0.0, {}
    r = score = None
    env, env_origin = _active_envelope(an)
    if bpm is None:
        if env is None or len(env) < 2 * ENV_RATE or not np.any(env > 0):
            # Too short or too still to measure: the prior's centre, marked uncertain.
            est_bpm, periodicity, octave_ratio = PRIOR_CENTER_BPM, 0.0, 0.0
        else:
            r = _joint_periodicity(an.joint_speeds[start:stop], ANALYSIS_RATE) if curve is None else curve
            bpms, per, score = _score_grid(r)
            i = int(np.argmax(score)) if near is None else _best_near(score, *near)
            est_bpm = float(bpms[i])
            periodicity = float(max(per[i], 0.0))
            best = float(score[i])
            others = {"half": _local_best(bpms, score, est_bpm / 2), "double": _local_best(bpms, score, est_bpm * 2)}
            octave_ratio = max(others.values()) / best if best > 0 else 1.0
            if near is not None:  # the group chose the level: the other octave is not this take's call
                octave_ratio = min(octave_ratio, OCTAVE_TIE)
            candidates = {"bpm": est_bpm, "periodicity": periodicity, **{k: v / best if best > 0 else 0.0 for k, v in others.items()}}
        tempo_bpm = est_bpm
    else:
        tempo_bpm = float(bpm)

    period_frames = 60.0 / tempo_bpm * fps
    a_src, b_src = an.active_source
    first = int(np.ceil(an.t0 * fps - 1e-6))
    if first_beat is not None:
        f0 = float(first_beat) * fps
        # The user's grid is kept as given; only a calibration frame is skipped.
        k0 = int(np.ceil((first - f0) / period_frames - 1e-9)) if f0 < first else 0
        beat_frames = f0 + period_frames * np.arange(k0, int((F - 1 - f0) / period_frames) + 1)
        beat_frames = beat_frames[(beat_frames >= 0) & (beat_frames <= F - 1)]
    elif env is not None and np.any(env > 0):
        path = None
        if sequence is not None:
            path = np.round((np.asarray(sequence) - env_origin) * ENV_RATE).astype(int)
            path = path[(path >= 0) & (path < len(env))]
        beats = _track_beats(env, 60.0 / tempo_bpm * ENV_RATE, path) / ENV_RATE  # s from the active start
        beat_frames = an.to_source(start + beats * ANALYSIS_RATE)
        last = float(an.to_source(stop - 1))
        beat_frames = beat_frames[(beat_frames >= float(an.to_source(start)) - 1e-6) & (beat_frames <= last + 1e-6)]
        beat_frames = np.clip(beat_frames, 0.0, F - 1)
    else:
        beat_frames = a_src + period_frames * np.arange(int(max(b_src - 1 - a_src, 0) / period_frames) + 1)

    if bpm is not None:
        return MotionTempo(
            bpm=tempo_bpm, confidence=1.0, uncertain=False, beat_frames=beat_frames, warning=None,
            fps=fps, n_frames=F, active=(a_src, b_src), user_given=True,
        )

    # Confidence: how periodic the take is, halved when the other octave ties
    # (margin 0 at OCTAVE_TIE, 1 when the other octave scores 15 points less).
    margin = float(np.clip((OCTAVE_TIE - octave_ratio) / (1.0 - OCTAVE_TIE), 0.0, 1.0))
    confidence = float(np.clip(periodicity / FULL_PERIODICITY, 0.0, 1.0) * (0.5 + 0.5 * margin))
    reasons = []
    if periodicity < MIN_PERIODICITY:
        reasons.append(msg("tempo.no_periodicity", "no clear periodicity in the movement"))
    if octave_ratio > OCTAVE_TIE:
        rival = max(("half", "double"), key=lambda k: candidates.get(k, 0.0))
        rival_bpm = est_bpm / 2 if rival == "half" else est_bpm * 2
        reasons.append(msg("tempo.octave", "{rival:.0f} BPM fits almost as well as {bpm:.0f} BPM",
                           rival=rival_bpm, bpm=est_bpm))
    uncertain = bool(reasons)
    return MotionTempo(
        bpm=tempo_bpm,
        confidence=confidence,
        uncertain=uncertain,
        beat_frames=beat_frames,
        warning=_warning(source, tempo_bpm, msg("list", "{a}; {b}", a=reasons[0], b=reasons[1]) if len(reasons) > 1
                         else reasons[0]) if uncertain else None,
        fps=fps,
        n_frames=F,
        active=(a_src, b_src),
        candidates=candidates,
        periodicity_curve=r,
        score=score,
        shared_with=shared_with,
    )


def _normalised(score):
    m = float(np.max(score)) if score is not None and len(score) else 0.0
    return score / m if m > 0 else None


def choose_level(scores: list, anchors=()) -> Optional[float]:
    """The tempo level a group of takes of one style supports best, or None.

    Each take's normalised score (best = 1) supports a level ``H`` by its best
    value within ±``LEVEL_WINDOW`` of ``H``; candidate levels are every take's own
    best times the simple metrical ratios (½, ⅔, 1, 3⁄2, 2). The level with the
    largest total support wins; ties go to the one nearest the prior's centre.
    **The other octave.** When the best level's double or half (the best-supported
    candidate within ±``LEVEL_WINDOW`` of it) is supported within ``OCTAVE_TIE`` of
    it, the group cannot tell the two apart any more than a take alone can, and
    the prior decides as it does for a take: the one nearer its centre wins. (The
    salsa takes support ~165 and ~84 BPM within 6-7 %: which of the two came out
    on top turned on the first second of stillness being analysed or not.)
    ``anchors``: tempi (BPM) of takes of the style already decided (e.g. in the
    library); each supports the levels within the window around it fully.
    """
    norm = [n for n in (_normalised(s) for s in scores) if n is not None]
    anchors = [float(a) for a in anchors]
    if len(norm) + len(anchors) < 2 or not norm:
        return None
    cands = sorted({float(_BPM_GRID[int(np.argmax(n))]) * k for n in norm for k in LEVEL_RATIOS} | set(anchors))
    cands = [c for c in cands if MIN_BPM <= c <= MAX_BPM]

    def support(h):
        near = sum(1.0 for a in anchors if abs(np.log(a / h)) <= np.log(1 + LEVEL_WINDOW))
        return near + sum(float(n[_best_near(n, h, LEVEL_WINDOW)]) for n in norm)

    sup = {h: round(support(h), 6) for h in cands}

    def rank(h):  # more support first; on a tie, nearer the prior's centre
        return sup[h], -abs(np.log(h / PRIOR_CENTER_BPM))

    best = max(cands, key=rank)
    for k in (0.5, 2.0):
        octave = [h for h in cands if abs(np.log(h / (k * best))) <= np.log(1 + LEVEL_WINDOW)]
        if octave:
            other = max(octave, key=rank)
            if sup[other] >= OCTAVE_TIE * sup[best] and rank(other)[1] > rank(best)[1]:
                return other
    return best


def estimate_tempi(
    motions: list,
    *,
    sources: Optional[list] = None,
    styles: Optional[list] = None,
    routine: Optional[bool] = None,
    positions: Optional[list] = None,
    anchors: Optional[dict] = None,
) -> list[MotionTempo]:
    """Tempi of several takes decided together (one import).

    - **One level per style.** Takes with the same ``styles`` key (default: all
      one style) get their tempo at one metrical level (:func:`choose_level`):
      each take's own best within ±``LEVEL_WINDOW`` of it, unless its evidence
      there is below ``LEVEL_MIN_SUPPORT`` of its best (then it keeps its own,
      and its warning says so).
    - **One tempo per routine.** ``routine=True``: all the takes are dancers of
      one routine and share one tempo from their pooled periodicity (each
      take's beats still follow its own minima). ``None`` (default): takes of
      one style whose durations agree within ``ROUTINE_LENGTH`` and whose
      tempi (after the level choice) agree within ``ROUTINE_CLOSE`` are treated
      so automatically. ``False``: never. The dancers of a routine also count the
      same beats when they were captured together: one beat sequence from their
      pooled envelopes (:func:`_routine_sequence`), each beat placed on the take's
      own minimum.

    ``anchors``: style key -> tempi of takes of that style decided before (see
    :func:`choose_level`); they are not changed.

    **Where bars start.** Each take's bars (a routine's: all its takes together,
    after :func:`_align_downbeats`) start on its calmest beat phase
    (:func:`_calm_downbeats`), so segments are cut, and joined, where the motion
    is smooth.
    """
    n = len(motions)
    sources = list(sources) if sources is not None else [None] * n
    styles = list(styles) if styles is not None else [0] * n
    analyses = [_analyse(motions[i].world_positions() if positions is None or positions[i] is None
                         else positions[i], float(motions[i].fps)) for i in range(n)]
    out = [_estimate(a, source=s) for a, s in zip(analyses, sources)]
    for style in dict.fromkeys(styles):
        idx = [i for i in range(n) if styles[i] == style and out[i].score is not None]
        # Only takes with a clear periodicity of their own vote for the level.
        voters = [i for i in idx if out[i].candidates.get("periodicity", 0.0) >= MIN_PERIODICITY]
        level = choose_level([out[i].score for i in voters], (anchors or {}).get(style, ()))
        if level is None:
            continue
        for i in idx:
            if _metrical_ratio(out[i].bpm / level) in (None, 1.0):
                continue  # at the level already, or a tempo of its own (not a level error)
            norm = _normalised(out[i].score)
            j = _best_near(norm, level, LEVEL_WINDOW)
            inner = abs(np.log(_BPM_GRID[j] / level)) < 0.9 * np.log(1 + LEVEL_WINDOW)
            if norm[j] >= LEVEL_MIN_SUPPORT and inner:  # a peak of its own near the level, not the window's edge
                out[i] = _estimate(analyses[i], source=sources[i], near=(level, LEVEL_WINDOW))
            else:
                t = out[i]
                t.uncertain = True
                t.warning = _warning(sources[i], t.bpm, msg("tempo.style_level", "the other takes of its style "
                                                             "dance at about {bpm:.0f} BPM", bpm=level))
    groups = [] if routine is False else _routines(out, analyses, styles, forced=bool(routine))
    for group in groups:
        curves = [out[i].periodicity_curve for i in group]
        m = min(len(c) for c in curves)
        pooled = np.mean([c[:m] for c in curves], axis=0)
        _, _, score = _score_grid(pooled)
        shared = float(_BPM_GRID[int(np.argmax(score))])
        if routine is None:  # keep the group's level: pooled evidence near the takes' own tempi
            shared = float(_BPM_GRID[_best_near(score, float(np.median([out[i].bpm for i in group])), ROUTINE_CLOSE)])
        for i in group:
            out[i] = _estimate(analyses[i], source=sources[i], near=(shared, 0.001), curve=pooled,
                               shared_with=len(group))
        sequence = _routine_sequence([analyses[i] for i in group], float(np.median([out[i].bpm for i in group])))
        if sequence is not None:
            for i in group:
                out[i] = _estimate(analyses[i], source=sources[i], near=(shared, 0.001), curve=pooled,
                                   shared_with=len(group), sequence=sequence)
        _align_downbeats([out[i] for i in group])
    grouped = {i for g in groups for i in g}
    for grid in groups + [[i] for i in range(n) if i not in grouped]:
        _calm_downbeats([out[i] for i in grid], [analyses[i] for i in grid])
    return out


def _align_downbeats(tempi: list) -> None:
    """The dancers of one routine count "1" on the same beat: each take's beats
    are shifted by whole beats (see :func:`_start_bars_at`) so that its downbeats
    fall on the bar grid of the take whose beats start first. Without this two
    exports of one take were cut a beat apart, so segment i of one was not segment
    i of the other."""
    counted = [t for t in tempi if len(t.beat_frames) >= 2]
    if len(counted) < 2:
        return
    ref = min(counted, key=lambda t: float(t.beat_frames[0]) / t.fps)  # the take whose beats start first
    rb = np.asarray(ref.beat_frames, dtype=np.float64)
    for t in counted:
        if t is ref:
            continue
        b = np.asarray(t.beat_frames, dtype=np.float64)
        # seconds -> the reference's beat index of this take's first beat, mod 4
        t0 = b[0] / t.fps * ref.fps
        m = int(round((t0 - rb[0]) / (np.median(np.diff(rb))))) % BEATS_PER_SEGMENT
        _start_bars_at(t, (BEATS_PER_SEGMENT - m) % BEATS_PER_SEGMENT)


def _start_bars_at(t: MotionTempo, k: int) -> None:
    """Make beat ``k`` (0-3) of ``t`` a downbeat: ``4 - k`` beats extrapolated one
    period back where the take has room, else the first ``k`` beats dropped."""
    if k == 0:
        return
    b = np.asarray(t.beat_frames, dtype=np.float64)
    period = float(np.median(np.diff(b)))
    m = BEATS_PER_SEGMENT - k
    if b[0] - m * period >= (t.active[0] if t.active else 0):
        t.beat_frames = np.concatenate([b[0] - period * np.arange(m, 0, -1), b])
    else:
        t.beat_frames = b[k:]


def _calm_downbeats(tempi: list, analyses: list) -> None:
    """Start the bars of these takes (one bar grid: one take, or the dancers of one
    routine after :func:`_align_downbeats`) on their calmest beat phase: the phase
    whose beats have the least peak jerk (``_Analysis.accent`` within
    ±``ACCENT_WINDOW_S``), over all the takes; of phases within ``CALM_TIE`` of the
    calmest the first, and the first beat kept unless that phase is below ``CALM_MARGIN``
    of it (near ties must not flip between frame rates)."""
    cost = np.zeros(BEATS_PER_SEGMENT)
    w = int(round(ACCENT_WINDOW_S * ACCENT_FPS))
    for t, an in zip(tempi, analyses):
        b = np.asarray(t.beat_frames, dtype=np.float64)
        if len(b) < 2 * BEATS_PER_SEGMENT or an.accent is None or len(an.accent) == 0:
            return
        a = np.round(b / an.fps * ACCENT_FPS).astype(int)
        peaks = np.array([an.accent[max(0, c - w):max(1, c + w + 1)].max() if c - w < len(an.accent) else 0.0
                          for c in a])
        for k in range(BEATS_PER_SEGMENT):
            cost[k] += peaks[k::BEATS_PER_SEGMENT].mean() / max(peaks.mean(), 1e-12)
    # The first phase within CALM_TIE of the calmest: two phases about as calm must not
    # flip between frame rates (the beats' few-ms differences move the peaks a little).
    k = next(k for k in range(BEATS_PER_SEGMENT) if cost[k] <= cost.min() * (1 + CALM_TIE))
    if k and cost[k] < CALM_MARGIN * cost[0]:
        for t in tempi:
            _start_bars_at(t, k)


def _metrical_ratio(q: float) -> Optional[float]:
    """The simple metrical ratio (``LEVEL_RATIOS``) nearest ``q`` if within ``LEVEL_RATIO_TOL``
    (1.0 within ``LEVEL_WINDOW``: tempo variation inside one level), else None."""
    if abs(np.log(q)) <= np.log(1 + LEVEL_WINDOW):
        return 1.0
    k = min(LEVEL_RATIOS, key=lambda k: abs(np.log(q / k)))
    return k if abs(np.log(q / k)) <= np.log(1 + LEVEL_RATIO_TOL) else None


def _routines(tempi, analyses, styles, forced) -> list[list[int]]:
    """Groups of takes (indices) that share one tempo; see :func:`estimate_tempi`."""
    ok = [i for i, t in enumerate(tempi) if t.periodicity_curve is not None]
    if forced:
        return [ok] if len(ok) > 1 else []
    groups, used = [], set()
    for i in ok:
        if i in used:
            continue
        di = analyses[i].n_frames / analyses[i].fps
        g = [i] + [j for j in ok if j > i and j not in used and styles[j] == styles[i]
                   and abs(analyses[j].n_frames / analyses[j].fps - di) <= ROUTINE_LENGTH * di
                   and abs(np.log(tempi[j].bpm / tempi[i].bpm)) <= np.log(1 + ROUTINE_CLOSE)]
        if len(g) > 1:
            groups.append(g)
            used.update(g)
    return groups


def cut_segments(tempo: MotionTempo) -> list[tuple[int, int, np.ndarray]]:
    """4-beat segments ``(start_frame, end_frame, beat_frames (5,))``.

    ``end_frame`` is exclusive and equals the next segment's ``start_frame``
    (segments of a take tile it). ``beat_frames`` are take frame positions;
    the first and last (the segment's downbeat and the next one's) are the
    integer frames ``start_frame`` and ``end_frame``, the three inner beats
    stay fractional. Beats left over at the end of a take (fewer than 4) are
    not a segment.
    """
    b = np.asarray(tempo.beat_frames, dtype=np.float64)
    out = []
    for k in range((len(b) - 1) // BEATS_PER_SEGMENT):
        beats = b[k * BEATS_PER_SEGMENT : (k + 1) * BEATS_PER_SEGMENT + 1].copy()
        a, e = int(round(beats[0])), int(round(beats[-1]))
        e = min(e, tempo.n_frames)
        if e - a < 2:
            continue
        beats[0], beats[-1] = a, e
        out.append((a, e, beats))
    return out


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
