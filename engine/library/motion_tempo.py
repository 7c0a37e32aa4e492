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
   ``track_beats``).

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

The steps live in their own modules: the curves (steps 1-2) in
:mod:`engine.library.motion_curves`, the beats (step 5) in
:mod:`engine.library.motion_beats`, the tempi of several takes decided together
in :mod:`engine.library.tempo_groups`, where bars start and the 4-count cuts in
:mod:`engine.library.cutting`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from engine.library.features import JOINT_WEIGHTS
from engine.library.motion_beats import track_beats
from engine.library.motion_curves import (
    ANALYSIS_RATE,
    ENV_RATE,
    IMPULSE_SIGMA_S,
    TakeCurves,
    active_envelope,
    analyse_curves,
    gaussian_filter1d,
)
from engine.messages import msg
from engine.motion.skeleton import Motion

MIN_BPM, MAX_BPM = 40.0, 320.0  # candidate grid (kinematic periods)
PRIOR_CENTER_BPM = 127.0
PRIOR_OCTAVES = 0.75
METRICAL_MULTIPLES = (1, 2, 4, 8)  # beat, half bar, bar, two bars
OCTAVE_TIE = 0.85  # second octave scoring above this fraction of the best: uncertain
# Pooled periodicity below this is what aperiodic (smoothed random) motion of
# 20 s reaches (0.01–0.04); real dance takes measure 0.05–0.2, clean generated
# rhythms 0.4–0.9. FULL_PERIODICITY maps to confidence 1.
MIN_PERIODICITY = 0.06
FULL_PERIODICITY = 0.3
BPM_GRID = np.exp(np.linspace(np.log(MIN_BPM), np.log(MAX_BPM), 3000))  # 0.07% steps
# The metrical level from the body (:func:`_body_level`): a beat is what a dancer counts,
# about one count per step (salsa: 6 steps in 8 counts, and the feet also plant on the
# taps). Of the take's periodicity peaks at the simple ratios BODY_RATIOS of its best
# (each its own best within ±LEVEL_WINDOW, scoring at least LEVEL_MIN_SUPPORT of the
# best and not at the window's edge), the one whose steps per beat come nearest
# COUNT_STEPS_PER_BEAT wins, when nearer by BODY_MARGIN (log) than the best's. The feet
# say something only with MIN_STEPS steps at MIN_STEP_RATE per second or more; else
# (few steps, arms only, a calm dancer) the periodicity and the prior decide.
# Measured (bench/bench_levels.py): the shared salsa steps 1.1-1.2 times per beat at
# its ~165 BPM level (2.2 at ~82, 1.5 at ~125), the Bandai take and 94_01 0.76-0.77.
COUNT_STEPS_PER_BEAT = 1.0
BODY_RATIOS = (0.5, 2.0 / 3.0, 0.75, 4.0 / 3.0, 1.5, 2.0)  # salsa's 3 steps in 4 make 3:4 errors
BODY_MARGIN = float(np.log(1.3))
LEVEL_WINDOW = 0.12
LEVEL_MIN_SUPPORT = 0.5
MIN_STEPS = 12
MIN_STEP_RATE = 1.0  # steps/s
# Capture jitter (:func:`_joint_periodicity`, :func:`_peak_centre`): the deceleration curve
# is taken from the speed smoothed over DECEL_SMOOTH_S, and a tempo is the centre of its
# score's peak (the grid points within PEAK_FLAT of its top), not the one grid point on
# top: a weakly periodic take's peak is flat, and jitter moved its top by 3 %.
DECEL_SMOOTH_S = 0.05
PEAK_FLAT = 0.95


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
    # ``periodicity_curve`` r(τ) on the ENV_RATE clock and ``score`` on ``BPM_GRID``.
    periodicity_curve: Optional[np.ndarray] = field(default=None, repr=False)
    score: Optional[np.ndarray] = field(default=None, repr=False)
    shared_with: int = 1  # takes whose pooled periodicity gave this tempo (1 = this take alone)
    steps_per_beat: Optional[float] = None  # feet steps per beat at the chosen level (the body's evidence)
    danced_with: tuple = ()  # sources of the takes found danced together with this one
    steps_per_beat: Optional[float] = None  # feet steps per beat at the chosen level (the body's evidence)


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
    # The deceleration is the speed's derivative: taken from the speed as it is, it doubles
    # the capture jitter the speed already carries, and 1 deg / 5 mm of it moved 94_01's
    # weak periodicity from 183 to 207 BPM. Taken from the speed smoothed over
    # DECEL_SMOOTH_S it does not (docs/decisions/014).
    smooth = gaussian_filter1d(s, DECEL_SMOOTH_S * ENV_RATE, axis=1, mode="nearest")
    decel = gaussian_filter1d(np.maximum(0.0, -np.gradient(smooth, axis=1)), IMPULSE_SIGMA_S * ENV_RATE, axis=1)
    ac = _autocorrelation(np.concatenate([s, decel]))  # one batched FFT
    k = len(joints)
    r = JOINT_WEIGHTS[joints] @ (0.5 * (ac[:k] + ac[k:]))
    return r / JOINT_WEIGHTS[joints].sum()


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


def score_grid(r: np.ndarray):
    """BPM grid, metrical periodicity per BPM, and prior-weighted score.

    A beat period ``T`` scores the mean of ``r`` at ``T, 2T, 4T, 8T``: dance
    repeats at the beat, the half bar, the bar and the two bars, so the true
    beat collects all four, a half-beat candidate loses the first and a
    double-beat candidate is no better than the beat (the prior then decides).
    """
    bpms = BPM_GRID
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


def tempo_warning(source, bpm, reason):
    if source:
        return msg("tempo.uncertain", "{path}: motion tempo uncertain ({reason}); using {bpm:.1f} BPM. If that is "
                   "wrong, give it with --bpm N --first-beat SECONDS.", path=source, reason=reason, bpm=bpm)
    return msg("tempo.uncertain_take", "this take: motion tempo uncertain ({reason}); using {bpm:.1f} BPM. If that "
               "is wrong, give it with --bpm N --first-beat SECONDS.", reason=reason, bpm=bpm)


def best_near(score: np.ndarray, target: float, rel: float) -> int:
    """Index of the best score on ``BPM_GRID`` within ``target·(1 ± rel)``."""
    sel = np.nonzero((BPM_GRID >= target / (1 + rel)) & (BPM_GRID <= target * (1 + rel)))[0]
    if len(sel) == 0:
        return int(np.argmin(np.abs(np.log(BPM_GRID / target))))
    return int(sel[np.argmax(score[sel])])


def _peak_centre(score: np.ndarray, i: int) -> int:
    """The grid index at the (score-weighted, log-BPM) centre of the run of grid points
    around ``i`` scoring at least ``PEAK_FLAT`` of ``score[i]``."""
    top = float(score[i])
    if top <= 0:
        return i
    a, b = i, i
    while a > 0 and score[a - 1] >= PEAK_FLAT * top:
        a -= 1
    while b < len(score) - 1 and score[b + 1] >= PEAK_FLAT * top:
        b += 1
    w = score[a:b + 1] - PEAK_FLAT * top + 1e-12
    centre = float(np.sum(w * np.log(BPM_GRID[a:b + 1])) / np.sum(w))
    return int(np.argmin(np.abs(np.log(BPM_GRID) - centre)))


def _step_rate(an: TakeCurves) -> Optional[float]:
    """Steps per second over the take's active part, or None when the feet say too little
    (fewer than ``MIN_STEPS``, or slower than ``MIN_STEP_RATE``)."""
    a = an.t0 + an.start / ANALYSIS_RATE
    b = an.t0 + an.stop / ANALYSIS_RATE
    n = an.steps_within(a, b)
    if b <= a or n < MIN_STEPS or n / (b - a) < MIN_STEP_RATE:
        return None
    return n / (b - a)


def _count_distance(rate: float, bpm: float) -> float:
    """How far (log) ``rate`` steps/s at ``bpm`` are from one count per step."""
    return abs(float(np.log(rate * 60.0 / bpm / COUNT_STEPS_PER_BEAT)))


def _body_level(score: np.ndarray, best: int, rate: float) -> tuple[int, bool]:
    """Index on ``BPM_GRID`` of the level the body counts (see ``COUNT_STEPS_PER_BEAT``), and
    whether the feet settle the octave (the other octave is BODY_MARGIN farther from one
    count per step). ``best``: the periodicity's own best; ``rate``: steps/s."""
    top = float(score[best])
    chosen = best
    for k in BODY_RATIOS:
        target = float(BPM_GRID[best]) * k
        j = best_near(score, target, LEVEL_WINDOW)
        inner = abs(np.log(BPM_GRID[j] / target)) < 0.9 * np.log(1 + LEVEL_WINDOW)
        if (inner and score[j] >= LEVEL_MIN_SUPPORT * top
                and _count_distance(rate, BPM_GRID[j]) < _count_distance(rate, BPM_GRID[chosen]) - BODY_MARGIN):
            chosen = j
    here = _count_distance(rate, BPM_GRID[chosen])
    octaves = min(_count_distance(rate, BPM_GRID[chosen] * k) for k in (0.5, 2.0))
    return chosen, octaves - here >= BODY_MARGIN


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
    return estimate_from_curves(analyse_curves(pos, float(motion.fps)), bpm=bpm, first_beat=first_beat, source=source)


def estimate_from_curves(an: TakeCurves, *, bpm=None, first_beat=None, source=None, near=None, curve=None,
              shared_with=1, sequence=None) -> MotionTempo:
    """:func:`estimate_tempo` on an analysed take. ``near`` = (bpm, rel): the estimate is the best
    tempo in that window (a group's decision); ``curve``: a pooled periodicity used instead of the
    take's own (a routine's); ``sequence``: the routine's beat sequence (s, :func:`routine_sequence`)."""
    fps, F = an.fps, an.n_frames
    start, stop = an.start, an.stop
    est_bpm, periodicity, octave_ratio, candidates, steps_per_beat = None, 1.0, 0.0, {}, None
    r = score = None
    env, env_origin = active_envelope(an)
    if bpm is None:
        if env is None or len(env) < 2 * ENV_RATE or not np.any(env > 0):
            # Too short or too still to measure: the prior's centre, marked uncertain.
            est_bpm, periodicity, octave_ratio = PRIOR_CENTER_BPM, 0.0, 0.0
        else:
            r = _joint_periodicity(an.joint_speeds[start:stop], ANALYSIS_RATE) if curve is None else curve
            bpms, per, score = score_grid(r)
            i = int(np.argmax(score)) if near is None else best_near(score, *near)
            rate = _step_rate(an)
            settled = False
            if rate is not None and near is None:
                i, settled = _body_level(score, i, rate)
            if near is None:
                i = _peak_centre(score, i)
            est_bpm = float(bpms[i])
            periodicity = float(max(per[i], 0.0))
            best = float(score[i])
            others = {"half": _local_best(bpms, score, est_bpm / 2), "double": _local_best(bpms, score, est_bpm * 2)}
            octave_ratio = max(others.values()) / best if best > 0 else 1.0
            if near is not None or settled:  # the group or the feet chose the level: not an octave tie
                octave_ratio = min(octave_ratio, OCTAVE_TIE)
            if rate is not None:
                steps_per_beat = rate * 60.0 / est_bpm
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
        beats = track_beats(env, 60.0 / tempo_bpm * ENV_RATE, path) / ENV_RATE  # s from the active start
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
        warning=tempo_warning(source, tempo_bpm, msg("list", "{a}; {b}", a=reasons[0], b=reasons[1]) if len(reasons) > 1
                         else reasons[0]) if uncertain else None,
        fps=fps,
        n_frames=F,
        active=(a_src, b_src),
        candidates=candidates,
        periodicity_curve=r,
        score=score,
        shared_with=shared_with,
        steps_per_beat=steps_per_beat,
    )
