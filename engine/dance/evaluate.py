"""Measures of a good dance (SPEC §7). Positions are metres, Y up, times seconds.

- **Beat Align Score, AIST++** (Li et al. 2021, the ``calc_ba_score`` of the
  AIST++ API): kinematic beats are the local minima of the summed joint speed,
  ``argrelextrema(np.less, order=10)`` at 60 fps; score = mean over kinematic
  beats of ``exp(-d² / 2σ²)``, ``d`` the distance in frames to the nearest
  music beat, σ = 3 frames at 60 fps (50 ms). Two deviations, both to avoid
  artefacts: speeds by central differences (see :func:`_speed`), and no zero
  velocity forced on frame 0 (the AIST++ code does, making frame 0 a "beat").
- **Beat Align Score, Bailando** (Li et al. 2022, ``metrics_new.BA``): mean
  over music beats of ``exp(-d² / 2σ²)`` to the nearest kinematic beat, the
  speed averaged over joints and Gaussian-smoothed (σ = 5 frames), minima with
  order 1.
- **Control**: the AIST++ score against the song's beats moved by half a beat
  (midpoints of consecutive beats). Chance is high, so only the margin of the
  real score over it means anything.
- **Joins**: see :func:`join_figures`.
- **Feet**: foot-skating ratio (:func:`foot_skating_ratio`) and EDGE's physical
  foot contact score (:func:`pfc`).
- **Music match**: :func:`intensity_correlation`.

Every measure is restricted to the song's bar span (first downbeat to the end
of the last bar) when a song is given: the dance holds still outside it.
"""
from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.ndimage import gaussian_filter1d
from scipy.signal import argrelextrema

from engine.motion.skeleton import CANONICAL, Motion

ANALYSIS_FPS = 60.0
SIGMA_FRAMES = 3.0  # at 60 fps = 50 ms
AIST_ORDER = 10
BAILANDO_SMOOTH = 5.0
JOIN_WINDOW_S = 1.0 / 6.0  # ± seconds around a join (5 frames at 30 fps, 10 at 60, 20 at 120)
JOIN_WINDOW = 5  # ± frames at 30 fps (kept for callers that pass frames)
CONTACT_HEIGHT = 0.05  # m
SKATE_SPEED = 0.5  # m/s
# The skating figure reads every motion at one rate (record 046): a central difference spans two
# frames, 83 ms at 24 fps and 40 ms at 50, so one motion read at its own rate skated more the fewer
# its frames, most where a held foot lets go (the same dance read at 24 fps: 0.59 of its takes', at
# 30: 0.50, at 50: 0.43).
SKATING_FPS = ANALYSIS_FPS
PFC_FPS = 30.0
# Floor penetration: a foot point (ankle, toe joint) more than this far below its
# rest height above the floor plane y = 0 (where retargeting puts the take's feet).
PENETRATION_TOL = 0.01  # m

SETTINGS = {
    "fps": ANALYSIS_FPS,
    "sigma_frames": SIGMA_FRAMES,
    "aist_order": AIST_ORDER,
    "bailando_smooth_sigma": BAILANDO_SMOOTH,
    "join_window_s": JOIN_WINDOW_S,
    "contact_height_m": CONTACT_HEIGHT,
    "skate_speed_mps": SKATE_SPEED,
    "skating_fps": SKATING_FPS,
    "pfc_fps": PFC_FPS,
    "penetration_tol_m": PENETRATION_TOL,
}


def resample_positions(pos: np.ndarray, fps: float, target_fps: float = ANALYSIS_FPS, t0: float = 0.0):
    """Joint positions ``(F, J, 3)`` at ``fps`` → ``(F', J, 3)`` at ``target_fps`` (cubic spline).

    Output frame ``k`` is at time ``t0 + k / target_fps`` (seconds, same clock
    as the input's frame ``f`` at ``f / fps``). Cubic, not linear, so speed
    curves have no artificial plateaus between source frames.
    """
    F = pos.shape[0]
    if F < 2:
        return pos.copy()
    t = np.arange(F) / fps
    if abs(fps - target_fps) < 1e-9 and abs(t0) < 1e-12:
        return pos.copy()
    tt = t0 + np.arange(int(np.floor(((F - 1) / fps - t0) * target_fps + 1e-9)) + 1) / target_fps
    return CubicSpline(t, pos, axis=0)(tt)


def _span_positions(pos, fps, span, target_fps):
    """Positions resampled at ``target_fps`` inside ``span`` (s); returns (pos, t0)."""
    t_end = (pos.shape[0] - 1) / fps
    t0, t1 = (0.0, t_end) if span is None else (max(0.0, span[0]), min(t_end, span[1]))
    t0 = np.ceil(t0 * target_fps - 1e-9) / target_fps
    out = resample_positions(pos, fps, target_fps, t0)
    n = int(np.floor((t1 - t0) * target_fps + 1e-9)) + 1
    return out[:max(n, 0)], t0


def _speed(pos: np.ndarray) -> np.ndarray:
    """Joint speeds per frame ``(F, J)`` from central differences (one-sided at the ends).

    AIST++ and Bailando use forward differences, which put a speed between two
    frames: a minimum exactly on a frame becomes a two-frame plateau that
    ``argrelextrema(np.less)`` misses. Central differences put it on the frame.
    """
    return np.linalg.norm(np.gradient(pos, axis=0), axis=2)


def kinematic_beats_aist(pos60: np.ndarray, order: int = AIST_ORDER) -> np.ndarray:
    """Frame indices of local minima of summed joint speed ``(F, J, 3)`` at 60 fps."""
    if pos60.shape[0] < 3:
        return np.zeros(0, dtype=np.int64)
    speed = _speed(pos60).sum(axis=1)
    return argrelextrema(speed, np.less, order=order)[0]


def kinematic_beats_bailando(pos60: np.ndarray, smooth: float = BAILANDO_SMOOTH) -> np.ndarray:
    if pos60.shape[0] < 3:
        return np.zeros(0, dtype=np.int64)
    speed = gaussian_filter1d(_speed(pos60).mean(axis=1), smooth)
    return argrelextrema(speed, np.less)[0]


def _score(from_frames, to_frames, sigma):
    if len(from_frames) == 0 or len(to_frames) == 0:
        return 0.0
    d = np.abs(np.asarray(from_frames, float)[:, None] - np.asarray(to_frames, float)[None, :]).min(axis=1)
    return float(np.mean(np.exp(-d ** 2 / (2 * sigma ** 2))))


def _music_frames(beats, t0, n_frames, fps):
    f = (np.asarray(beats, dtype=np.float64) - t0) * fps
    return f[(f >= 0) & (f <= n_frames - 1)]


def beat_align_aist(pos, fps, beats, *, span=None, sigma_frames=SIGMA_FRAMES) -> float:
    """AIST++ Beat Align Score of joint positions ``(F, J, 3)`` at ``fps`` against music ``beats`` (s)."""
    p, t0 = _span_positions(pos, fps, span, ANALYSIS_FPS)
    mb = _music_frames(beats, t0, len(p), ANALYSIS_FPS)
    return _score(kinematic_beats_aist(p), mb, sigma_frames)


def beat_align_bailando(pos, fps, beats, *, span=None, sigma_frames=SIGMA_FRAMES) -> float:
    """Bailando's Beat Align Score: mean over music beats of the Gaussian of the nearest kinematic beat."""
    p, t0 = _span_positions(pos, fps, span, ANALYSIS_FPS)
    mb = _music_frames(beats, t0, len(p), ANALYSIS_FPS)
    return _score(mb, kinematic_beats_bailando(p), sigma_frames)


def half_beat_shift(beats) -> np.ndarray:
    """The song's beats moved by half a beat: midpoints of consecutive beats (follows tempo drift)."""
    b = np.asarray(beats, dtype=np.float64)
    return (b[1:] + b[:-1]) / 2 if len(b) > 1 else b.copy()


def beat_align_control(pos, fps, beats, *, span=None, sigma_frames=SIGMA_FRAMES) -> float:
    """AIST++ score against the half-beat-shifted beats: the chance level to judge the margin by."""
    return beat_align_aist(pos, fps, half_beat_shift(beats), span=span, sigma_frames=sigma_frames)


def _windowed_peak(mag: np.ndarray, centres, offset: int, window: int) -> np.ndarray:
    """Max of ``mag`` (per-frame, already max over joints) in ``[c - window, c + window]``."""
    out = []
    for c in centres:
        a = max(0, c - window - offset)
        b = min(len(mag), c + window + 1 - offset)
        if b > a:
            out.append(mag[a:b].max())
    return np.asarray(out)


def join_window_frames(fps: float) -> int:
    """The ±window of :func:`join_figures` in frames at ``fps``: the same time at any rate."""
    return max(1, int(round(JOIN_WINDOW_S * fps)))


def join_figures(pos, fps, join_frames, reference_frames, *, window=None) -> dict:
    """Join smoothness against unbroken mocap, from joint positions ``(F, J, 3)`` (m) at ``fps``.

    Per frame, acceleration ``|x[f+1] − 2x[f] + x[f−1]|·fps²`` (m/s²) and jerk
    (third difference ·fps³, m/s³), each the maximum over joints. A join's
    figure is the peak of that curve within ±``window`` frames of its frame
    (the first frame after the join). The reference is the same windowed peak
    centred on ``reference_frames`` — for a dance, the middle frame of every
    bar, which lies inside one time-fitted source segment (unbroken mocap at
    the same warp). ``window`` defaults to ``JOIN_WINDOW_S`` in frames at
    ``fps`` (a window of fixed frames would shrink in time at higher rates and
    compare a join with less of the mocap around it). ``join_accel_ratio`` = mean join peak / mean reference
    peak; ``join_jerk_ratio`` likewise; ``join_velocity_jump`` is the mean over
    joins of the largest joint speed change across the join, m/s.
    """
    pos = np.asarray(pos, dtype=np.float64)
    window = join_window_frames(fps) if window is None else int(window)
    join_frames = [int(f) for f in join_frames]
    reference_frames = [int(f) for f in reference_frames]
    out = {"joins": len(join_frames)}
    if pos.shape[0] < 5 or not join_frames or not reference_frames:
        out.update(join_accel_ratio=None, join_jerk_ratio=None, join_velocity_jump=None,
                   join_peak_accel=None, reference_peak_accel=None)
        return out
    acc = np.linalg.norm(pos[2:] - 2 * pos[1:-1] + pos[:-2], axis=-1).max(axis=1) * fps ** 2  # frame f = k+1
    jerk = np.linalg.norm(pos[3:] - 3 * pos[2:-1] + 3 * pos[1:-2] - pos[:-3], axis=-1).max(axis=1) * fps ** 3
    ja = _windowed_peak(acc, join_frames, 1, window)
    ra = _windowed_peak(acc, reference_frames, 1, window)
    jj = _windowed_peak(jerk, join_frames, 2, window)
    rj = _windowed_peak(jerk, reference_frames, 2, window)
    vel = np.diff(pos, axis=0) * fps  # vel[k]: frames k -> k+1
    jumps = [np.linalg.norm(vel[j] - vel[j - 2], axis=-1).max() for j in join_frames if 2 <= j < len(vel)]
    out.update(
        join_accel_ratio=float(ja.mean() / ra.mean()) if len(ja) and ra.mean() > 0 else None,
        join_jerk_ratio=float(jj.mean() / rj.mean()) if len(jj) and rj.mean() > 0 else None,
        join_velocity_jump=float(np.mean(jumps)) if jumps else None,
        join_peak_accel=float(ja.mean()) if len(ja) else None,
        reference_peak_accel=float(ra.mean()) if len(ra) else None,
    )
    return out


def _frame_slice(n, fps, span):
    if span is None:
        return slice(0, n)
    a = int(np.clip(np.ceil(span[0] * fps - 1e-6), 0, n))
    b = int(np.clip(np.ceil(span[1] * fps - 1e-6), a, n))
    return slice(a, b)


# The canonical toe joint stands 2 cm above the floor (the lowest joint at rest).
_TOE_REST_Y = 0.02


def _joint(names, *candidates):
    for c in candidates:
        if c in names:
            return names.index(c)
    raise ValueError(f"none of the joints {candidates} is in the skeleton")


def foot_skating_ratio(pos, fps, names=CANONICAL.names, *, span=None) -> float:
    """Share of foot-frames in contact that skate.

    Contact: a toe joint (``LeftToeBase``/``RightToeBase``) less than 5 cm above
    the floor, the floor being the lowest toe height of the motion (1st
    percentile, so a glitch frame does not set it). Skating: in contact yet
    moving horizontally faster than 0.5 m/s (central differences). Both read
    on the toes of the frames in ``span`` resampled to ``SKATING_FPS`` (cubic,
    from the first of them to the last), so a motion's figure is the same at
    whatever rate it is written. Returns skating foot-frames / contact
    foot-frames (0 when never in contact).
    """
    toes = [_joint(names, "LeftToeBase"), _joint(names, "RightToeBase")]
    p = np.asarray(pos)[_frame_slice(len(pos), fps, span)][:, toes]
    if len(p) < 3:
        return 0.0
    p = resample_positions(p, fps, SKATING_FPS)
    floor = np.percentile(p[..., 1], 1)
    contact = p[..., 1] - floor < CONTACT_HEIGHT
    speed = np.linalg.norm(np.gradient(p[..., [0, 2]], axis=0), axis=-1) * SKATING_FPS
    n = contact.sum()
    return float((contact & (speed > SKATE_SPEED)).sum() / n) if n else 0.0


def floor_penetration_frames(pos, fps, names=CANONICAL.names, *, span=None, tol=PENETRATION_TOL) -> int:
    """Frames in which a foot goes through the floor plane y = 0.

    A foot point is the ankle (``LeftFoot``/``RightFoot``) or the toe joint,
    each judged against its own canonical rest height (the height it has
    standing flat on the floor); a frame counts when any of the four is more
    than ``tol`` metres below it.
    """
    rest = CANONICAL.rest_positions()
    rest_y = rest[:, 1] - rest[:, 1].min() + _TOE_REST_Y
    idx = [_joint(names, n) for n in ("LeftFoot", "LeftToeBase", "RightFoot", "RightToeBase")]
    ref = np.array([rest_y[CANONICAL.index(names[i])] for i in idx])
    p = np.asarray(pos)[_frame_slice(len(pos), fps, span)][:, idx, 1]
    return int(np.any(p < ref - tol, axis=1).sum())


def pfc(pos, fps, names=CANONICAL.names, *, span=None) -> float:
    """EDGE's Physical Foot Contact score (Tseng, Castellon, Liu, "EDGE: Editable
    Dance Generation From Music", CVPR 2023, §5 and ``eval/eval_pfc.py``).

    At 30 fps with ``DT = 1/30``: root acceleration ``a = Δ²root / DT²`` with its
    upward component clamped at ≥ 0, its norm normalised by its maximum over
    the sequence; per leg, the smaller horizontal displacement per frame of the
    ankle and the toe; ``PFC = 10⁴ · mean_f(min_left · min_right · |a|)``. Low
    is better: when the body accelerates, some foot should be planted.
    """
    p, _ = _span_positions(np.asarray(pos), fps, span, PFC_FPS)
    if len(p) < 4:
        return 0.0
    dt = 1.0 / PFC_FPS
    root = p[:, 0]
    root_v = (root[1:] - root[:-1]) / dt
    root_a = (root_v[1:] - root_v[:-1]) / dt
    root_a[:, 1] = np.maximum(root_a[:, 1], 0.0)
    root_a = np.linalg.norm(root_a, axis=-1)
    if root_a.max() > 0:
        root_a = root_a / root_a.max()
    idx = [_joint(names, "LeftFoot"), _joint(names, "LeftToeBase"), _joint(names, "RightFoot"), _joint(names, "RightToeBase")]
    feet = p[:, idx][:, :, [0, 2]]
    foot_v = np.linalg.norm(feet[2:] - feet[1:-1], axis=-1)  # (F-2, 4)
    left = np.minimum(foot_v[:, 0], foot_v[:, 1])
    right = np.minimum(foot_v[:, 2], foot_v[:, 3])
    return float(np.mean(left * right * root_a) * 10000)


def bar_motion_intensity(motion: Motion, bar_beats, pos=None) -> np.ndarray:
    """Paper eq. 2 averaged over each bar's frames: ``(N,)`` body heights/s."""
    from engine.library.features import intensity_curve

    w = intensity_curve(motion, pos)
    starts = np.ceil(np.asarray(bar_beats)[:, 0] * motion.fps - 1e-6).astype(int)
    stops = np.ceil(np.asarray(bar_beats)[:, -1] * motion.fps - 1e-6).astype(int)
    out = np.full(len(starts), np.nan)
    for i, (a, b) in enumerate(zip(starts, stops)):
        a, b = max(a, 0), min(b, len(w))
        if b > a:
            out[i] = w[a:b].mean()
    return out


def intensity_correlation(motion: Motion, bar_beats, bar_intensity, pos=None) -> float | None:
    """Pearson correlation between per-bar music intensity (RMS) and per-bar motion intensity.

    Raw values on both sides (Pearson is scale-free). None when either side is
    constant or fewer than 3 bars lie inside the motion.
    """
    m = bar_motion_intensity(motion, bar_beats, pos)
    music = np.asarray(bar_intensity, dtype=np.float64)
    ok = np.isfinite(m) & np.isfinite(music)
    if ok.sum() < 3 or np.std(m[ok]) == 0 or np.std(music[ok]) == 0:
        return None
    return float(np.corrcoef(m[ok], music[ok])[0, 1])


def dance_joins(bar_beats, fps):
    """(join frames, reference frames) of a dance on this bar grid: downbeats of bars 1.., mid-bars."""
    bb = np.asarray(bar_beats, dtype=np.float64)
    starts = np.ceil(bb[:, 0] * fps - 1e-6).astype(int)
    stops = np.ceil(bb[:, -1] * fps - 1e-6).astype(int)
    return starts[1:], (starts + stops) // 2


def evaluate_motion(motion: Motion, beats, bar_beats, bar_intensity, *, join_frames=None) -> dict:
    """All SPEC §7 measures of a canonical-named ``motion`` against a beat grid (arrays, seconds)."""
    pos = motion.world_positions()
    fps = motion.fps
    bar_beats = np.asarray(bar_beats, dtype=np.float64)
    span = (bar_beats[0, 0], bar_beats[-1, -1]) if len(bar_beats) else None
    joins, refs = dance_joins(bar_beats, fps) if len(bar_beats) else ([], [])
    if join_frames is not None:
        joins = join_frames
    out = {
        "beat_align_aist": beat_align_aist(pos, fps, beats, span=span),
        "beat_align_bailando": beat_align_bailando(pos, fps, beats, span=span),
        "beat_align_control": beat_align_control(pos, fps, beats, span=span),
    }
    jf = join_figures(pos, fps, joins, refs)
    out.update({k: jf[k] for k in ("join_accel_ratio", "join_jerk_ratio", "join_velocity_jump")})
    out["foot_skating_ratio"] = foot_skating_ratio(pos, fps, motion.skeleton.names, span=span)
    out["floor_penetration_frames"] = floor_penetration_frames(pos, fps, motion.skeleton.names, span=span)
    out["pfc"] = pfc(pos, fps, motion.skeleton.names, span=span)
    out["intensity_correlation"] = intensity_correlation(motion, bar_beats, bar_intensity, pos)
    out["settings"] = dict(SETTINGS, motion_fps=float(fps), frames=int(motion.n_frames), bars=int(len(bar_beats)))
    return out


def evaluate(motion: Motion, song) -> dict:
    """SPEC §7 measures of a canonical ``motion`` (e.g. ``Dance.motion``) against ``song``."""
    return evaluate_motion(motion, song.beats, song.bar_beats, song.bar_intensity)
