"""A song's beats from its onset envelope, and how sure they are (SPEC §2).

Onset envelopes come from :mod:`engine.music.audio` (22050 Hz mono, ``HOP`` samples a frame).

Beat tracking (``track_beats``)
    librosa's dynamic-programming tracker driven by a *time-varying* tempo curve,
    so that tempo drift is followed, not averaged away:
    1. global tempo: candidates 60-200 BPM scored by metrical salience (local
       onset autocorrelation at T plus half of it at 2T and T/2, full band plus
       low band) times librosa's log-normal prior (120 BPM, one octave); then an
       octave check doubles it when the half-beat points carry nearly as much
       onset as the beats, or 1.5 times their low-frequency energy (backbeat
       patterns at fast tempi, where the slow reading puts beats on the snare);
    2. a local tempo every 0.5 s (best autocorrelation lag in 4 s windows under a
       prior held within about ±25 % of the global tempo), median-smoothed over 6 s;
    3. the dynamic programme of librosa.beat.beat_track(bpm=curve), ported to numpy
       (:mod:`engine.music.beat_dp`: librosa's numba kernels cost seconds to compile
       in every new process); beats the DP leaves out at the ends
       are recovered by stepping one beat period outwards while an onset peak is
       found there; each beat is refined to the onset peak within ±2 frames
       (parabolic, sub-frame) and moved earlier by ONSET_LAG, the onset
       detector's latency measured on generated click and drum tracks.
Confidence (0–1)
    ``sqrt(periodicity * agreement)``: periodicity is the normalised onset
    autocorrelation at the local beat period in 8 s windows, averaged (a
    followed tempo ramp is not penalised); agreement is the fraction of beats
    with an onset peak above the envelope's mean within ±70 ms. Generated click
    and drum tracks score about 0.7-0.95, the real test songs 0.37 (the Brahms,
    rubato) to 0.71; it ranks songs, it is not a probability.
"""
from __future__ import annotations

import numpy as np

from engine.music.audio import HOP, SR
from engine.music.beat_dp import beat_frames

ONSET_LAG = 0.023  # s the onset-envelope peak lags the true onset (median over generated click/drum tracks, 70-180 BPM)
FRAME = HOP / SR  # seconds per analysis frame


def _peak_near(env: np.ndarray, frames: np.ndarray, radius: int) -> np.ndarray:
    """max of env within ±radius frames of each frame."""
    idx = np.clip(frames[:, None] + np.arange(-radius, radius + 1)[None, :], 0, len(env) - 1)
    return env[idx].max(axis=1)


def _local_autocorr(onset: np.ndarray, win: int, step: int) -> tuple[np.ndarray, np.ndarray]:
    """Autocorrelation of Hann-windowed stretches of the onset envelope, normalised to 1
    at lag 0: ``(ac (W, win), centres (W,) frames)`` — librosa's tempogram, but only
    every ``step`` frames, so a 30-minute song needs a few MB, not hundreds."""
    x = np.pad(onset.astype(np.float64), win // 2)
    centres = np.arange(0, len(onset), step)
    frames = np.lib.stride_tricks.sliding_window_view(x, win)[centres] * np.hanning(win)
    spec = np.fft.rfft(frames, n=2 * win, axis=1)  # numpy's: no scipy import for a song (0.35 s of CPU)
    ac = np.fft.irfft(spec.real ** 2 + spec.imag ** 2, n=2 * win, axis=1)[:, :win]
    ac /= np.maximum(ac[:, :1], 1e-12)
    return ac, centres


def _metrical_salience(onset: np.ndarray, cands: np.ndarray) -> np.ndarray:
    """For each candidate tempo (BPM): G(T) + (G(2T) + G(T/2)) / 2, G the time-averaged
    local autocorrelation (8.9 s windows). A tempo whose half and double are also
    periodic (a binary metre) beats a dotted (3:2) pulse of equal strength."""
    ac, _ = _local_autocorr(onset, 384, 43)
    g = ac.mean(axis=0)

    def G(bpm):
        return np.interp(60.0 / FRAME / bpm, np.arange(len(g)), g, right=0.0)

    return G(cands) + 0.5 * (G(2 * cands) + G(cands / 2))


def _global_tempo(onset: np.ndarray, onset_low: np.ndarray | None = None,
                  low_energy: np.ndarray | None = None) -> float:
    """The song's main tempo (BPM), 60-200.

    Candidates every 0.5 BPM are scored by metrical salience of the full-band plus the
    low-band (kick/bass) onset envelope, times librosa's log-normal prior (120 BPM, one
    octave). Then an octave check doubles the tempo (if it stays <= 200) when the
    points half-way between the beats carry nearly as much onset as the beats (>= 75 %:
    backbeat patterns at fast tempi), or 1.5 times the low-frequency energy (the kick
    falls between the tracked beats, so they sit on the snare of a fast tempo; an
    off-beat bass line under a kick on the beat stays below that).
    """
    cands = np.arange(60.0, 200.01, 0.5)
    score = _metrical_salience(onset, cands)
    if onset_low is not None and np.any(onset_low > 0):
        score = score + _metrical_salience(onset_low, cands)
    score *= np.exp(-0.5 * np.log2(cands / 120.0) ** 2)
    tempo = float(cands[int(np.argmax(score))])
    if tempo * 2 <= 200:
        bf = beat_frames(onset, tempo, 1.0 / FRAME)
        if len(bf) >= 8:
            mids = ((bf[:-1] + bf[1:]) // 2).astype(int)
            bf = bf[:-1]
            on = _peak_near(onset, bf, 2).mean()
            onset_ratio = _peak_near(onset, mids, 2).mean() / on if on > 0 else 0.0
            energy_ratio = 0.0
            if low_energy is not None:
                width = max(1, int(round(0.1 / FRAME)))
                at_beats = window_sum(low_energy, bf - 1, width).mean()
                energy_ratio = window_sum(low_energy, mids - 1, width).mean() / at_beats if at_beats > 0 else 0.0
            if onset_ratio >= 0.75 or energy_ratio >= 1.5:
                tempo *= 2
    return tempo


def _tempo_curve(onset: np.ndarray, center_bpm: float, spread: float) -> np.ndarray:
    """Per-frame tempo (BPM) held near ``center_bpm``: the best lag of the local
    autocorrelation (4 s windows every 0.5 s) times a log-normal prior (sigma ``spread``),
    median-smoothed over ~6 s (13 values, the ends repeated), clipped to ±2 sigma and interpolated to every frame."""
    win = int(round(4.0 / FRAME))
    ac, centres = _local_autocorr(onset, win, int(round(0.5 / FRAME)))
    lags = np.arange(1, win)
    bpms = 60.0 / (FRAME * lags)
    prior = np.exp(-0.5 * (np.log(bpms / center_bpm) / spread) ** 2)
    local = bpms[np.argmax(ac[:, 1:] * prior[None, :], axis=1)]
    local = np.median(np.lib.stride_tricks.sliding_window_view(np.pad(local, 6, mode="edge"), 13), axis=1)
    local = np.clip(local, center_bpm * np.exp(-2 * spread), center_bpm * np.exp(2 * spread))
    return np.interp(np.arange(len(onset)), centres, local)


def _extend_edges(frames: np.ndarray, onset: np.ndarray) -> np.ndarray:
    """Add beats the DP missed at either end: step one period outwards while an onset
    peak at least 30 % of the median beat strength is found within ±15 % of a period."""
    if len(frames) < 4:
        return frames
    strength = np.median(_peak_near(onset, frames, 2))
    out = list(frames)
    for direction in (-1, 1):
        for _ in range(64):
            ref = out[0] if direction < 0 else out[-1]
            nbr = out[1] if direction < 0 else out[-2]
            period = abs(ref - nbr)
            guess = ref + direction * period
            r = max(2, int(round(0.15 * period)))
            a, b = max(0, int(guess - r)), min(len(onset), int(guess + r + 1))
            if b - a <= r:
                break
            k = a + int(np.argmax(onset[a:b]))
            if onset[k] < 0.3 * strength:
                break
            if direction < 0:
                out.insert(0, k)
            else:
                out.append(k)
    return np.asarray(out, dtype=int)


def _refine(frames: np.ndarray, onset: np.ndarray) -> np.ndarray:
    """Beat frames -> seconds at the onset peak within ±2 frames (parabolic sub-frame)."""
    idx = np.clip(frames[:, None] + np.arange(-2, 3)[None, :], 1, len(onset) - 2)
    k = idx[np.arange(len(frames)), np.argmax(onset[idx], axis=1)]
    y0, y1, y2 = onset[k - 1], onset[k], onset[k + 1]
    den = y0 - 2 * y1 + y2
    off = np.where(np.abs(den) > 1e-9, 0.5 * (y0 - y2) / np.where(den == 0, 1, den), 0.0)
    t = (k + np.clip(off, -0.5, 0.5)) * FRAME - ONSET_LAG
    t = np.maximum(t, 0.0)
    return np.unique(np.round(t, 6))


def track_beats(onset: np.ndarray, onset_low: np.ndarray | None = None,
                low_energy: np.ndarray | None = None, *, bpm: float | None = None) -> tuple[np.ndarray, float]:
    """Beat times (B,) seconds and the global tempo (BPM) from an onset envelope at SR/HOP.

    With ``bpm`` the tempo curve is held within about ±10 % of it instead of being estimated.
    """
    if len(onset) < 8 or not np.any(onset > 0):
        return np.zeros(0), 0.0
    center = float(bpm) if bpm else _global_tempo(onset, onset_low, low_energy)
    spread = 0.05 if bpm else 0.12
    curve = _tempo_curve(onset, center, spread)
    frames = _extend_edges(beat_frames(onset, curve, 1.0 / FRAME, trim=True), onset)
    if len(frames) == 0:
        return np.zeros(0), center
    return _refine(frames, onset), center


def beat_confidence(onset: np.ndarray, beats: np.ndarray) -> float:
    """0–1: sqrt(periodicity * agreement).

    periodicity: the onset envelope's normalised autocorrelation at the local beat
    period, in 8 s windows (so a tempo ramp that is followed is not penalised),
    averaged; agreement: fraction of beats with an onset peak above the envelope's
    mean within ±70 ms.
    """
    if len(beats) < 3 or len(onset) < 8:
        return 0.0
    x = onset.astype(np.float64)
    win, step = int(round(8.0 / FRAME)), int(round(4.0 / FRAME))
    bframes = (beats + ONSET_LAG) / FRAME
    acs = []
    for a in range(0, max(1, len(x) - win // 2), step):
        seg = x[a:a + win]
        inside = bframes[(bframes >= a) & (bframes < a + len(seg))]
        if len(inside) < 3:
            continue
        seg = seg - seg.mean()
        denom = float(np.dot(seg, seg))
        lag = int(round(float(np.median(np.diff(inside)))))
        if denom <= 0 or not 0 < lag < len(seg) - 1:
            continue
        acs.append(max(float(np.dot(seg[:-L], seg[L:])) / denom for L in (lag - 1, lag, lag + 1) if L > 0))
    periodicity = float(np.clip(np.mean(acs), 0.0, 1.0)) if acs else 0.0
    frames = np.round(bframes).astype(int)
    r = int(round(0.07 / FRAME))
    idx = np.clip(frames[:, None] + np.arange(-r, r + 1)[None, :], 1, len(onset) - 2)
    vals = onset[idx]
    is_peak = (vals >= onset[idx - 1]) & (vals >= onset[idx + 1]) & (vals > onset.mean())
    agreement = float(np.mean(is_peak.any(axis=1)))
    return float(np.sqrt(periodicity * agreement))


def window_sum(x: np.ndarray, starts: np.ndarray, width: int) -> np.ndarray:
    """sum of x[s:s+width] for each start (clipped to the array)."""
    c = np.concatenate([[0.0], np.cumsum(x, dtype=np.float64)])
    a = np.clip(starts, 0, len(x))
    return c[np.clip(a + width, 0, len(x))] - c[a]
