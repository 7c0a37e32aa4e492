"""A take's tempo and beats from its own kinematics, and 4-count cutting (SPEC §2).

Kinematic beats are the local minima of the key joints' speed (the moments a
dancer "hits" a pose). The method, per take:

1. Every key joint's speed (body heights/s) from lightly smoothed positions,
   resampled onto a fixed envelope clock (``ENV_RATE`` Hz) so the result does
   not depend on the file's frame rate.
2. The *active* part: a leading T-pose calibration frame (a pose jump no body
   can make in one frame) and leading/trailing stillness are left out.
3. Periodicity ``r(τ)``: per key joint, the normalised autocorrelation of its
   speed and of its deceleration (an onset-like curve), pooled with the eq. 2
   weights α (``_joint_periodicity``).
4. Tempo: a beat period ``T`` scores the mean of ``r`` at the metrical lags
   ``T, 2T, 4T, 8T`` (beat, half bar, bar, two bars), times an octave prior
   (below). The best BPM on a fine log grid (0.07% steps) wins.
5. Beats: on an envelope with an impulse at every minimum of the α-weighted
   speed (as tall as the minimum is deep), the grid phase that collects most
   envelope, then beat by beat one period on, snapped to the nearest strong
   minimum (``_track_beats``).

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
from scipy.ndimage import gaussian_filter1d
from scipy.signal import find_peaks

from .features import JOINT_WEIGHTS
from .messages import msg
from .skeleton import CANONICAL_HEIGHT, Motion

ENV_RATE = 100.0  # Hz: the envelope clock, independent of the file's fps
SPEED_SMOOTH_S = 0.04  # Gaussian sigma applied to the speed curve, seconds
IMPULSE_SIGMA_S = 0.03  # Gaussian sigma of each minimum's impulse, seconds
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
BEATS_PER_SEGMENT = 4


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


def _calibration_frames(pos: np.ndarray) -> int:
    """Number of leading frames that are a calibration pose (e.g. a T-pose frame 0).

    Such a frame jumps to the dance pose in one frame: its per-frame
    displacement is many times the take's typical one and large in absolute
    terms (> 0.05 body heights). At most 5 frames are dropped.
    """
    if pos.shape[0] < 10:
        return 0
    disp = np.linalg.norm(np.diff(pos, axis=0), axis=-1).max(axis=1) / CANONICAL_HEIGHT  # (F-1,)
    typical = np.median(disp) + 1e-9
    skip = 0
    for i in range(min(5, len(disp) - 1)):
        if disp[i] > 0.05 and disp[i] > 8.0 * typical:
            skip = i + 1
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

    Still means the speed, smoothed over 0.1 s (capture jitter averages out),
    stays below 20% of the take's median.
    """
    s = speed[first:]
    if len(s) == 0:
        return first, first
    s = gaussian_filter1d(s, 0.1 * fps, mode="nearest")
    thr = 0.2 * np.median(s)
    moving = np.nonzero(s > thr)[0]
    if len(moving) == 0:
        return first, len(speed)
    return first + int(moving[0]), first + int(moving[-1]) + 1


def _envelope(speed: np.ndarray, fps: float) -> np.ndarray:
    """Minima-impulse envelope on the ``ENV_RATE`` clock, starting at the speed curve's frame 0."""
    n = len(speed)
    t_src = np.arange(n) / fps
    n_env = max(int(np.floor(t_src[-1] * ENV_RATE)) + 1, 1)
    t_env = np.arange(n_env) / ENV_RATE
    s = np.interp(t_env, t_src, speed)
    # Minima at least 0.1 s apart: faster than 600 "beats" per minute is jitter.
    idx, props = find_peaks(-s, prominence=0.02 * (np.median(s) + 1e-9), distance=max(1, int(0.1 * ENV_RATE)))
    env = np.zeros(n_env)
    env[idx] = props["prominences"]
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
    bpms = np.exp(np.linspace(np.log(MIN_BPM), np.log(MAX_BPM), 3000))  # 0.07% steps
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


def _track_beats(env: np.ndarray, period: float) -> np.ndarray:
    """Beat positions (envelope samples) at a known period, following the minima.

    The phase is the one whose regular grid collects most envelope; from the
    first grid beat on, each next beat is predicted one period after the last
    and snapped to the strongest envelope within ±15% of a period (weighted
    towards the prediction), so slow drift in the dancer's tempo is followed
    while a missing minimum keeps the predicted beat.
    """
    n = len(env)
    if n == 0 or period <= 0:
        return np.zeros(0)
    k = np.arange(int(n / period) + 1)
    phases = np.arange(int(np.ceil(period)))
    grid = phases[:, None] + k[None, :] * period
    idx = np.clip(np.round(grid).astype(int), 0, n - 1)
    valid = grid <= n - 1
    score = np.where(valid, env[idx], 0.0).sum(axis=1)
    b = float(phases[int(np.argmax(score))])
    half = 0.15 * period
    floor = 0.05 * float(env.max())
    beats = []
    while b <= n - 1:
        lo, hi = int(max(0, np.floor(b - half))), int(min(n - 1, np.ceil(b + half)))
        if hi > lo:
            w = env[lo : hi + 1] * np.exp(-0.5 * ((np.arange(lo, hi + 1) - b) / (0.1 * period)) ** 2)
            j = int(np.argmax(w))
            if w[j] > floor:
                b = float(lo + j)
                if 0 < j < len(w) - 1:  # parabolic peak: beats finer than the envelope clock
                    den = w[j - 1] - 2.0 * w[j] + w[j + 1]
                    if den < 0:
                        b += float(np.clip(0.5 * (w[j - 1] - w[j + 1]) / den, -0.5, 0.5))
        beats.append(b)
        b += period
    return np.asarray(beats)


def _warning(source, bpm, reason):
    if source:
        return msg("tempo.uncertain", "{path}: motion tempo uncertain ({reason}); using {bpm:.1f} BPM. If that is "
                   "wrong, give it with --bpm N --first-beat SECONDS.", path=source, reason=reason, bpm=bpm)
    return msg("tempo.uncertain_take", "this take: motion tempo uncertain ({reason}); using {bpm:.1f} BPM. If that "
               "is wrong, give it with --bpm N --first-beat SECONDS.", reason=reason, bpm=bpm)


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
    """
    fps = float(motion.fps)
    F = motion.n_frames
    pos = motion.world_positions() if positions is None else positions
    first = _calibration_frames(pos)
    joint_speeds = _smoothed_joint_speeds(pos, first, fps)
    speed = joint_speeds @ JOINT_WEIGHTS
    start, stop = _active_range(speed, first, fps)

    if bpm is not None and bpm <= 0:
        raise ValueError("bpm must be positive")

    est_bpm, periodicity, octave_ratio, candidates = None, 1.0, 0.0, {}
    env = None
    if stop - start >= max(4, int(0.5 * fps)):
        env = _envelope(speed[start:stop], fps)
    if bpm is None:
        if env is None or len(env) < 2 * ENV_RATE or not np.any(env > 0):
            # Too short or too still to measure: the prior's centre, marked uncertain.
            est_bpm, periodicity, octave_ratio = PRIOR_CENTER_BPM, 0.0, 0.0
        else:
            r = _joint_periodicity(joint_speeds[start:stop], fps)
            bpms, per, score = _score_grid(r)
            i = int(np.argmax(score))
            est_bpm = float(bpms[i])
            periodicity = float(max(per[i], 0.0))
            best = float(score[i])
            others = {"half": _local_best(bpms, score, est_bpm / 2), "double": _local_best(bpms, score, est_bpm * 2)}
            octave_ratio = max(others.values()) / best if best > 0 else 1.0
            candidates = {"bpm": est_bpm, "periodicity": periodicity, **{k: v / best if best > 0 else 0.0 for k, v in others.items()}}
        tempo_bpm = est_bpm
    else:
        tempo_bpm = float(bpm)

    period_frames = 60.0 / tempo_bpm * fps
    if first_beat is not None:
        f0 = float(first_beat) * fps
        # The user's grid is kept as given; only a calibration frame is skipped.
        k0 = int(np.ceil((first - f0) / period_frames - 1e-9)) if f0 < first else 0
        beat_frames = f0 + period_frames * np.arange(k0, int((F - 1 - f0) / period_frames) + 1)
        beat_frames = beat_frames[(beat_frames >= 0) & (beat_frames <= F - 1)]
    elif env is not None and np.any(env > 0):
        beats = _track_beats(env, 60.0 / tempo_bpm * ENV_RATE) / ENV_RATE
        beat_frames = start + beats * fps
        beat_frames = beat_frames[(beat_frames >= start) & (beat_frames <= stop - 1)]
    else:
        beat_frames = start + period_frames * np.arange(int((stop - 1 - start) / period_frames) + 1)

    if bpm is not None:
        return MotionTempo(
            bpm=tempo_bpm, confidence=1.0, uncertain=False, beat_frames=beat_frames, warning=None,
            fps=fps, n_frames=F, active=(start, stop), user_given=True,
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
        active=(start, stop),
        candidates=candidates,
    )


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
