"""Song: decode, beats, bars of 4 beats, per-bar intensity, waveform pyramid, cache.

Analysis runs at 22050 Hz mono on a streamed decode (``engine.music.audio``); the
original file is decoded again only for playback (``Song.audio``).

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
    3. librosa.beat.beat_track(bpm=curve); beats the DP leaves out at the ends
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
Bars
    4 beats a bar. The downbeat phase is the one (of 4) whose beats carry the
    most low-frequency (< 200 Hz, kick and bass) energy plus broadband energy
    (both in the 100 ms after the beat) plus harmonic change (chroma of the beat
    against the beat before: chords change on downbeats, which decides
    four-on-the-floor music), each divided by its mean over the beats.
    Beats in leading/trailing silence are dropped first, so a song that starts
    with silence or a pickup never starts its first bar in the silence. An
    intro with no onsets to track (a pad before the drums) gets no bars either;
    the first-downbeat override can start the grid there (the gap is filled
    with evenly spaced beats).
Overrides (``with_grid``)
    ``bpm``: beats are re-tracked with the tempo curve held within ±10 % of that
    tempo (the beats still follow the music's drift, and single beats may stray
    further where the onsets insist; a constant grid would drift off any live
    recording); ``tempo`` reports the given bpm.
    ``first_downbeat`` (seconds): the tracked beats are kept, the beat nearest to
    it is moved onto it (or it is inserted when no beat is within half a beat)
    and bars are counted from it; earlier beats are a pickup that belongs to no bar.
    When it falls between the beats (over a quarter beat from any) they are
    off-phase: all beats are shifted by that offset, keeping their spacing (and
    the drift they follow). With both overrides this applies to the beats
    re-tracked at ``bpm`` (e.g. bpm 60 on a 120 BPM song picks every other beat;
    the downbeat chooses which).
    A downbeat placed before the first tracked beat (a quiet intro the tracker
    skipped) gets the gap filled with evenly spaced beats.
Intensity (SPEC §3)
    ``bar_intensity`` is the RMS of the mono 22050 Hz signal over each bar;
    ``bar_intensity_norm`` is its **rank** normalisation to [0, 1] over the bars
    of the song (ties share their mean rank; one bar gives 0.5) — the same kind
    of normalisation the motion side uses, so ``rel = 1 - |a - b|`` compares ranks.
Cache
    The analysis (onset envelopes, hop energies, waveform pyramid, tracked beats)
    is stored as one ``.npz`` (no pickle) keyed by the file's SHA-256, the analysis
    settings, ``CODE_VERSION`` and a digest of the analysis source; the grid is rebuilt from it on every load
    (milliseconds). Directory: ``cache_dir`` argument, else :func:`engine.paths.cache_dir`
    (``$FURITSUKE_CACHE``, else ``cache/`` in the user's data folder), subfolder ``songs``.
    ``cache_dir=False`` disables it. Writes are atomic; an unreadable entry is
    ignored and recomputed, and so is a foreign one (arrays of the wrong shape, type
    or size, non-finite values, unsorted beats); it is never unpickled.
"""
from __future__ import annotations

import hashlib
import json
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from engine.music import audio as _audio
from engine import paths
from engine.music.audio import HOP, SR
from engine.errors import InputError
from engine.progress import NULL, Progress
from engine.atomic import replacing
from engine.messages import msg

CODE_VERSION = 2  # bump when the analysis changes (the source digest below also keys the cache)
BEATS_PER_BAR = 4
ONSET_LAG = 0.023  # s the onset-envelope peak lags the true onset (median over generated click/drum tracks, 70-180 BPM)
FRAME = HOP / SR  # seconds per analysis frame


def _source_digest() -> str:
    """Hash of the analysis code (this module and engine/music/audio.py), so that a cache
    written by another version of the tracker is never reused; "" when frozen
    without sources (then CODE_VERSION alone keys it)."""
    h = hashlib.sha256()
    try:
        for mod in (__file__, _audio.__file__):
            with open(mod, "rb") as f:
                h.update(f.read())
    except (OSError, TypeError):
        return ""
    return h.hexdigest()[:16]


ANALYSIS_SETTINGS = {
    "sr": SR,
    "hop": HOP,
    "n_fft": _audio.N_FFT,
    "n_mels": _audio.N_MELS,
    "low_hz": _audio.LOW_HZ,
    "env_levels": list(_audio.ENV_LEVELS),
    "code_version": CODE_VERSION,
    "source": _source_digest(),
}


# ----------------------------------------------------------------------------- data types


class EnvelopeLevel(tuple):
    """One zoom level of the waveform: unpacks as ``(mins, maxs)`` float32 arrays;
    ``samples_per_bin`` (at ``Envelope.sample_rate``) and ``seconds_per_bin``."""

    samples_per_bin: int
    seconds_per_bin: float

    def __new__(cls, mins, maxs, samples_per_bin: int, sample_rate: int):
        obj = super().__new__(cls, (mins, maxs))
        obj.samples_per_bin = int(samples_per_bin)
        obj.seconds_per_bin = samples_per_bin / sample_rate
        return obj

    @property
    def mins(self) -> np.ndarray:
        return self[0]

    @property
    def maxs(self) -> np.ndarray:
        return self[1]


@dataclass
class Envelope:
    """Min/max waveform pyramid of the mono mix, finest level first."""

    levels: list
    sample_rate: int
    duration: float

    @property
    def samples_per_bin(self) -> list[int]:
        return [lv.samples_per_bin for lv in self.levels]

    def level_for(self, seconds_per_pixel: float) -> EnvelopeLevel:
        """The coarsest level still at least as fine as one bin per pixel."""
        best = self.levels[0]
        for lv in self.levels:
            if lv.seconds_per_bin <= seconds_per_pixel:
                best = lv
        return best

    def span(self, t0: float, t1: float, pixels: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """What a view ``pixels`` wide over [t0, t1] s draws: ``(times, mins, maxs)`` of
        the bins of the suitable level inside the span (at most a few per pixel)."""
        lv = self.level_for((t1 - t0) / max(1, pixels))
        a = max(0, int(np.floor(t0 / lv.seconds_per_bin)))
        b = min(len(lv.mins), int(np.ceil(t1 / lv.seconds_per_bin)) + 1)
        times = (np.arange(a, b) + 0.5) * lv.seconds_per_bin
        return times, lv.mins[a:b], lv.maxs[a:b]


@dataclass(frozen=True)
class Bar:
    index: int
    start: float  # seconds (its downbeat)
    end: float  # seconds (the next bar's downbeat)
    beats: np.ndarray  # (4,) seconds
    intensity: float  # RMS of the bar
    intensity_norm: float  # rank-normalised over the song's bars, [0, 1]


@dataclass
class _Analysis:
    """What is cached: everything the grid is rebuilt from, without the audio."""

    duration: float
    sample_rate: int  # original file rate
    channels: int
    decoder: str
    onset: np.ndarray  # (T,) float32
    onset_low: np.ndarray  # (T,) float32
    low_energy: np.ndarray  # (T,) float32
    chroma: np.ndarray  # (T, 12) float32
    hop_sumsq: np.ndarray  # (H,) float64
    env: list  # [(spb, mins, maxs)]
    beats: np.ndarray  # (B,) auto-tracked beat times, seconds
    tempo: float  # auto global tempo (BPM)


# ----------------------------------------------------------------------------- beat tracking


def _peak_near(env: np.ndarray, frames: np.ndarray, radius: int) -> np.ndarray:
    """max of env within ±radius frames of each frame."""
    idx = np.clip(frames[:, None] + np.arange(-radius, radius + 1)[None, :], 0, len(env) - 1)
    return env[idx].max(axis=1)


def _local_autocorr(onset: np.ndarray, win: int, step: int) -> tuple[np.ndarray, np.ndarray]:
    """Autocorrelation of Hann-windowed stretches of the onset envelope, normalised to 1
    at lag 0: ``(ac (W, win), centres (W,) frames)`` — librosa's tempogram, but only
    every ``step`` frames, so a 30-minute song needs a few MB, not hundreds."""
    import scipy.fft

    x = np.pad(onset.astype(np.float64), win // 2)
    centres = np.arange(0, len(onset), step)
    frames = np.lib.stride_tricks.sliding_window_view(x, win)[centres] * np.hanning(win)
    spec = scipy.fft.rfft(frames, n=2 * win, axis=1)
    ac = scipy.fft.irfft(spec.real ** 2 + spec.imag ** 2, n=2 * win, axis=1)[:, :win]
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
    import librosa

    cands = np.arange(60.0, 200.01, 0.5)
    score = _metrical_salience(onset, cands)
    if onset_low is not None and np.any(onset_low > 0):
        score = score + _metrical_salience(onset_low, cands)
    score *= np.exp(-0.5 * np.log2(cands / 120.0) ** 2)
    tempo = float(cands[int(np.argmax(score))])
    if tempo * 2 <= 200:
        _, bf = librosa.beat.beat_track(onset_envelope=onset, sr=SR, hop_length=HOP, bpm=tempo, units="frames")
        if len(bf) >= 8:
            mids = ((bf[:-1] + bf[1:]) // 2).astype(int)
            bf = bf[:-1]
            on = _peak_near(onset, bf, 2).mean()
            onset_ratio = _peak_near(onset, mids, 2).mean() / on if on > 0 else 0.0
            energy_ratio = 0.0
            if low_energy is not None:
                width = max(1, int(round(0.1 / FRAME)))
                at_beats = _window_sum(low_energy, bf - 1, width).mean()
                energy_ratio = _window_sum(low_energy, mids - 1, width).mean() / at_beats if at_beats > 0 else 0.0
            if onset_ratio >= 0.75 or energy_ratio >= 1.5:
                tempo *= 2
    return tempo


def _tempo_curve(onset: np.ndarray, center_bpm: float, spread: float) -> np.ndarray:
    """Per-frame tempo (BPM) held near ``center_bpm``: the best lag of the local
    autocorrelation (4 s windows every 0.5 s) times a log-normal prior (sigma ``spread``),
    median-smoothed over ~6 s, clipped to ±2 sigma and interpolated to every frame."""
    import scipy.ndimage

    win = int(round(4.0 / FRAME))
    ac, centres = _local_autocorr(onset, win, int(round(0.5 / FRAME)))
    lags = np.arange(1, win)
    bpms = 60.0 / (FRAME * lags)
    prior = np.exp(-0.5 * (np.log(bpms / center_bpm) / spread) ** 2)
    local = bpms[np.argmax(ac[:, 1:] * prior[None, :], axis=1)]
    local = scipy.ndimage.median_filter(local, size=13, mode="nearest")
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
    import librosa

    if len(onset) < 8 or not np.any(onset > 0):
        return np.zeros(0), 0.0
    center = float(bpm) if bpm else _global_tempo(onset, onset_low, low_energy)
    spread = 0.05 if bpm else 0.12
    curve = _tempo_curve(onset, center, spread)
    _, frames = librosa.beat.beat_track(onset_envelope=onset, sr=SR, hop_length=HOP, bpm=curve,
                                        units="frames", trim=True)
    frames = _extend_edges(np.asarray(frames, dtype=int), onset)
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


# ----------------------------------------------------------------------------- bars


def _hop_rms(hop_sumsq: np.ndarray) -> np.ndarray:
    return np.sqrt(hop_sumsq / HOP)


def _audible(times: np.ndarray, hop_sumsq: np.ndarray) -> np.ndarray:
    """(len(times),) bool: is there sound in the 150 ms from each time (no more than
    45 dB below the song's loud level, its 95th-percentile hop RMS)?"""
    rms = _hop_rms(hop_sumsq)
    thresh = np.percentile(rms, 95) * 10 ** (-45 / 20)
    w = max(1, int(round(0.15 / FRAME)))
    starts = np.clip((np.asarray(times) / FRAME).astype(int), 0, len(rms) - 1)
    return np.array([rms[s:s + w].max() > thresh for s in starts], dtype=bool)


def _drop_silent_beats(beats: np.ndarray, hop_sumsq: np.ndarray) -> np.ndarray:
    """Remove leading/trailing beats that sit in silence (see ``_audible``)."""
    if len(beats) == 0 or len(hop_sumsq) == 0:
        return beats
    audible = _audible(beats, hop_sumsq)
    if not audible.any():
        return beats[:0]
    first, last = int(np.argmax(audible)), len(audible) - 1 - int(np.argmax(audible[::-1]))
    return beats[first:last + 1]


def _window_sum(x: np.ndarray, starts: np.ndarray, width: int) -> np.ndarray:
    """sum of x[s:s+width] for each start (clipped to the array)."""
    c = np.concatenate([[0.0], np.cumsum(x, dtype=np.float64)])
    a = np.clip(starts, 0, len(x))
    return c[np.clip(a + width, 0, len(x))] - c[a]


def _harmonic_change(beats: np.ndarray, chroma: np.ndarray) -> np.ndarray:
    """(B,) 1 - cosine between the mean chroma of the beat starting at each beat and
    of the beat before it (chords tend to change on downbeats); the first beat gets
    the mean of the others."""
    n = len(beats)
    if n < 3 or len(chroma) == 0:
        return np.ones(n)
    f = np.clip(np.round(beats / FRAME).astype(int), 0, len(chroma) - 1)
    ends = np.r_[f[1:], min(len(chroma), f[-1] + max(1, int(np.median(np.diff(f)))))]
    ends = np.minimum(np.maximum(ends, f + 1), len(chroma))
    c = np.concatenate([np.zeros((1, chroma.shape[1])), np.cumsum(chroma, axis=0, dtype=np.float64)])
    seg = (c[ends] - c[f]) / np.maximum(ends - f, 1)[:, None]
    seg /= np.linalg.norm(seg, axis=1, keepdims=True) + 1e-12
    change = np.empty(n)
    change[1:] = 1.0 - np.sum(seg[1:] * seg[:-1], axis=1)
    change[0] = change[1:].mean()
    return change


def downbeat_phase(beats: np.ndarray, low_energy: np.ndarray, hop_sumsq: np.ndarray,
                   chroma: np.ndarray | None = None) -> int:
    """Index (0..3) of the first downbeat among ``beats``: the phase whose beats carry the
    most low-frequency (< 200 Hz) energy, broadband energy (both over the 100 ms after
    the beat) and harmonic change (chroma), each divided by its mean over all beats."""
    if len(beats) < BEATS_PER_BAR:
        return 0
    starts = np.round(beats / FRAME).astype(int)
    width = max(1, int(round(0.1 / FRAME)))
    cues = [_window_sum(low_energy, starts, width), _window_sum(hop_sumsq, starts, width)]
    if chroma is not None:
        cues.append(_harmonic_change(beats, chroma))
    score = np.zeros(len(beats))
    for v in cues:
        m = v.mean()
        if m > 0:
            score += v / m
    n_bars = len(beats) // BEATS_PER_BAR
    # compare the phases over the same number of whole bars
    usable = (len(beats) - (BEATS_PER_BAR - 1)) // BEATS_PER_BAR
    per_phase = [score[p::BEATS_PER_BAR][:max(1, min(n_bars, usable))].mean() for p in range(BEATS_PER_BAR)]
    return int(np.argmax(per_phase))


def _bar_beats(beats: np.ndarray, first: int, duration: float) -> np.ndarray:
    """(N, 5) beats of each whole bar from beat index ``first`` plus the bar's end."""
    n = (len(beats) - first) // BEATS_PER_BAR
    if n <= 0:
        return np.zeros((0, BEATS_PER_BAR + 1))
    ext = list(beats[first:first + n * BEATS_PER_BAR + 1])
    if len(ext) == n * BEATS_PER_BAR:  # the last bar's end: one more beat interval, within the song
        ext.append(min(ext[-1] + (ext[-1] - ext[-2]), duration))
    ext = np.asarray(ext)
    idx = np.arange(n)[:, None] * BEATS_PER_BAR + np.arange(BEATS_PER_BAR + 1)[None, :]
    bb = ext[idx]
    if bb[-1, -1] <= bb[-1, -2]:  # a last bar with no room left is no bar
        bb = bb[:-1]
    return bb


def _rankdata(x: np.ndarray) -> np.ndarray:
    """Ranks from 1, ties sharing their mean rank (scipy.stats.rankdata's "average",
    without importing scipy.stats, which costs a start-up more than a second)."""
    x = np.asarray(x)
    order = np.argsort(x, kind="mergesort")
    ranks = np.empty(len(x), dtype=np.float64)
    ranks[order] = np.arange(1, len(x) + 1)
    _, inverse, counts = np.unique(x, return_inverse=True, return_counts=True)
    sums = np.bincount(inverse.ravel(), weights=ranks)
    return sums[inverse.ravel()] / counts[inverse.ravel()]


def _rank_norm(x: np.ndarray) -> np.ndarray:
    if len(x) == 0:
        return np.zeros(0)
    if len(x) == 1:
        return np.array([0.5])
    return (_rankdata(x) - 1) / (len(x) - 1)


def _bar_rms(bar_beats: np.ndarray, hop_sumsq: np.ndarray) -> np.ndarray:
    csum = np.concatenate([[0.0], np.cumsum(hop_sumsq)])
    a = np.clip(np.round(bar_beats[:, 0] / FRAME).astype(int), 0, len(hop_sumsq))
    b = np.clip(np.round(bar_beats[:, -1] / FRAME).astype(int), 0, len(hop_sumsq))
    b = np.maximum(b, a + 1)
    b = np.minimum(b, len(hop_sumsq))
    n = np.maximum(b - a, 1) * HOP
    return np.sqrt(np.maximum(csum[b] - csum[a], 0.0) / n)


def _peak(a: _Analysis) -> float:
    """Largest |sample| of the 22050 Hz mono mix (from the finest waveform level)."""
    if not a.env or not len(a.env[0][1]):
        return 0.0
    return float(max(np.max(np.abs(a.env[0][1])), np.max(np.abs(a.env[0][2]))))


NEAR_SILENT = 10 ** (-60 / 20)  # peak below -60 dBFS: nothing a listener would call music


def _too_few_beats(a: _Analysis, beats: np.ndarray) -> str:
    """Why there are not two bars, in plain words: nearly silent, no steady beat, or too short."""
    n, dur = len(beats), a.duration
    peak = _peak(a)
    if peak < NEAR_SILENT:
        return msg("song.almost_silent", "is almost silent (its loudest sample is {db:.0f} dB below full scale): "
                   "there is no beat to find; is it the right file?", db=-20 * np.log10(max(peak, 1e-12)))
    period = float(np.median(np.diff(beats))) if n >= 2 else 0.5
    if n == 1:
        need = msg("song.need_bars_one", "a dance needs at least two bars (8 beats); 1 beat was found in "
                   "{seconds:.1f} s", seconds=dur)
    else:
        need = msg("song.need_bars", "a dance needs at least two bars (8 beats); {beats} beats were found in "
                   "{seconds:.1f} s", beats=n, seconds=dur)
    if dur < (2 * BEATS_PER_BAR + 0.5) * period:
        return msg("song.too_short", "is too short: {need}", need=need)
    if n < BEATS_PER_BAR:
        return msg("song.no_beat", "has no beat Furitsuke can follow (no steady rhythm in {seconds:.1f} s): "
                   "is it silent, a steady tone, or noise?", seconds=dur)
    return msg("song.few_beats", "has too few steady beats: {need}", need=need)


# ----------------------------------------------------------------------------- cache


def _cache_key(sha256: str) -> str:
    blob = json.dumps({"sha256": sha256, **ANALYSIS_SETTINGS}, sort_keys=True).encode()
    return hashlib.sha256(blob).hexdigest()[:40]


def _cache_path(cache_dir, sha256: str) -> Path | None:
    if cache_dir is False:
        return None
    root = Path(cache_dir) if cache_dir else paths.cache_dir()
    return root / "songs" / f"{_cache_key(sha256)}.npz"


def _save_cache(path: Path, a: _Analysis, sha256: str) -> None:
    meta = {"sha256": sha256, "settings": ANALYSIS_SETTINGS, "duration": a.duration,
            "sample_rate": a.sample_rate, "channels": a.channels, "decoder": a.decoder,
            "tempo": a.tempo, "env_spb": [int(s) for s, _, _ in a.env]}
    arrays = {"meta": np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8),
              "onset": a.onset, "onset_low": a.onset_low, "low_energy": a.low_energy, "chroma": a.chroma, "hop_sumsq": a.hop_sumsq, "beats": a.beats}
    for i, (_, lo, hi) in enumerate(a.env):
        arrays[f"env_min_{i}"], arrays[f"env_max_{i}"] = lo, hi
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with replacing(path, suffix=".npz") as tmp:
            np.savez(tmp, **arrays)
    except OSError:
        pass  # a read-only or full cache must not stop the song from opening


class _BadEntry(Exception):
    """A cache entry that is not one this code wrote for this file."""


_ENTRY_BYTES_PER_FRAME = 256  # what an honest entry holds per analysis frame (about 160 B), with room


def _load_cache(path: Path, sha256: str) -> _Analysis | None:
    """The cached analysis, or None when there is none or it is unusable: corrupt,
    truncated, written by other code, or holding arrays of the wrong shape, type or
    size (it is then recomputed and overwritten). Never unpickles (``allow_pickle=False``:
    an object array inside makes the entry unusable)."""
    try:
        z = np.load(path, allow_pickle=False)
    except FileNotFoundError:
        return None
    except (OSError, ValueError, EOFError, zipfile.BadZipFile):
        return None
    if not isinstance(z, np.lib.npyio.NpzFile):  # a bare .npy array
        return None
    try:
        with z:
            return _analysis_from_entry(z, sha256)
    except (_BadEntry, OSError, ValueError, KeyError, TypeError, IndexError, EOFError, zipfile.BadZipFile,
            json.JSONDecodeError, UnicodeDecodeError, zlib.error):
        return None  # recompute (and overwrite)


def _analysis_from_entry(z, sha256: str) -> _Analysis:
    def check(ok: bool) -> None:
        if not ok:
            raise _BadEntry

    meta = json.loads(z["meta"].tobytes().decode())
    check(isinstance(meta, dict) and meta.get("sha256") == sha256 and meta.get("settings") == ANALYSIS_SETTINGS)
    duration, sr, channels, tempo = meta["duration"], meta["sample_rate"], meta["channels"], meta["tempo"]
    check(all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (duration, sr, channels, tempo)))
    check(0 < duration <= _audio.MAX_SECONDS + 1 and np.isfinite(tempo) and tempo >= 0)
    check(isinstance(sr, int) and _audio.MIN_RATE <= sr <= _audio.MAX_RATE and isinstance(channels, int) and channels >= 1)
    check(meta.get("decoder") in ("soundfile", "ffmpeg") and meta.get("env_spb") == list(_audio.ENV_LEVELS))
    # sizes before reading: a foreign entry must not make us allocate gigabytes
    frames = 1 + int(duration * SR) // HOP
    stored = sum(info.file_size for info in z.zip.infolist())
    check(stored <= _ENTRY_BYTES_PER_FRAME * frames + (1 << 20))

    def array(name, dtype, shape):
        a = z[name]
        check(a.dtype == dtype and a.ndim == len(shape))
        check(all(want is None or got == want for got, want in zip(a.shape, shape)))
        check(bool(np.all(np.isfinite(a))))
        return a

    onset = array("onset", np.float32, (None,))
    T = len(onset)
    check(abs(T - frames) <= 4)
    onset_low = array("onset_low", np.float32, (T,))
    low_energy = array("low_energy", np.float32, (T,))
    chroma = array("chroma", np.float32, (T, 12))
    hop_sumsq = array("hop_sumsq", np.float64, (None,))
    check(abs(len(hop_sumsq) - T) <= 4 and bool(np.all(hop_sumsq >= 0)))
    beats = array("beats", np.float64, (None,))
    check(bool(np.all(np.diff(beats) > 0)) and bool(np.all((beats >= 0) & (beats <= duration))))
    env = []
    for i, spb in enumerate(meta["env_spb"]):
        lo = array(f"env_min_{i}", np.float32, (None,))
        hi = array(f"env_max_{i}", np.float32, (len(lo),))
        check(abs(len(lo) - duration * SR / spb) <= 4 and bool(np.all(lo <= hi)))
        env.append((int(spb), lo, hi))
    return _Analysis(float(duration), sr, channels, str(meta["decoder"]), onset, onset_low, low_energy, chroma,
                     hop_sumsq, env, beats, float(tempo))


# ----------------------------------------------------------------------------- analysis


def _analyse(path: Path, progress: Progress, known_beats=None) -> _Analysis:
    """Decode and analyse ``path`` (the slow part; cached). ``known_beats``:
    ``(beat times, tempo)`` of a song whose beats are known, instead of tracking them."""
    feats = _audio.stream_features(path, progress.sub(0.0, 0.85))
    if known_beats is None:
        progress.update(0.9, msg("progress.beats", "tracking beats"))
        beats, tempo = track_beats(feats.onset, feats.onset_low, feats.low_energy)
    else:
        beats = np.asarray(known_beats[0], dtype=np.float64)
        beats = beats[(beats >= 0) & (beats <= feats.duration)]
        tempo = float(known_beats[1])
    env = _audio.envelope_pyramid(feats.env_min, feats.env_max)
    return _Analysis(feats.duration, feats.info.sample_rate, feats.info.channels, feats.info.decoder,
                     feats.onset, feats.onset_low, feats.low_energy, feats.chroma, feats.hop_sumsq, env, beats, tempo)


@dataclass(eq=False, repr=False)
class Song:
    """An analysed song (see the module doc for the method). Times in seconds.
    Compared by identity (it holds arrays)."""

    path: Path
    sha256: str
    duration: float
    tempo: float
    confidence: float
    beats: np.ndarray
    bar_beats: np.ndarray
    bar_intensity: np.ndarray
    bar_intensity_norm: np.ndarray
    envelope: Envelope
    settings: dict
    sample_rate: int  # the file's own rate (playback)
    channels: int
    bars: list = field(default_factory=list)
    _analysis: _Analysis | None = field(default=None, repr=False)

    # -- construction

    @classmethod
    def load(cls, path, *, bpm: float | None = None, first_downbeat: float | None = None,
             cache_dir=None, progress: Progress | None = None, known_beats=None) -> "Song":
        """Analyse ``path`` (wav/flac/ogg/mp3, anything libsndfile or ffmpeg decodes).

        ``bpm`` / ``first_downbeat`` (seconds) override the tracked grid (module doc).
        ``cache_dir``: folder for the analysis cache (None: default, False: no cache).
        Raises InputError naming the file, in plain words, when it is missing, not a
        readable regular file, empty, undecodable or damaged (``engine.music.audio``), silent,
        almost silent, without a steady beat, or shorter than two bars; a file cut short
        is analysed up to where its data ends (docs/robustness/audio.md lists every case).
        ``known_beats``: ``(beat times, tempo)`` when the beats are known (the
        built-in demo's synthesised song): beat tracking is skipped when the
        analysis is not cached yet (it is the slow part on a first start).
        """
        progress = progress or NULL
        path = Path(path)
        _audio.file_is_readable(path)
        sha = _audio.file_sha256(path)
        cpath = _cache_path(cache_dir, sha)
        analysis = _load_cache(cpath, sha) if cpath else None
        if analysis is None:
            try:
                analysis = _analyse(path, progress, known_beats)
            except MemoryError:  # the per-frame arrays are ~150 MB an hour; a small machine may not have it
                raise InputError(path, msg("song.too_large_memory", "is too large to analyse in this "
                                           "computer's memory")) from None
            if cpath:
                _save_cache(cpath, analysis, sha)
        song = cls._from_analysis(path, sha, analysis, bpm, first_downbeat)
        progress.update(1.0, msg("progress.done", "done"))
        return song

    @classmethod
    def _from_analysis(cls, path: Path, sha: str, a: _Analysis, bpm, first_downbeat) -> "Song":
        if bpm is not None and not (20.0 <= float(bpm) <= 400.0):
            raise InputError(path, msg("song.bpm_range", "tempo override {bpm} BPM is outside 20-400", bpm=bpm))
        if first_downbeat is not None and not (0.0 <= float(first_downbeat) < a.duration):
            raise InputError(path, msg("song.downbeat_range", "first downbeat {first} s is outside the song "
                                       "(0-{duration:.2f} s)", first=first_downbeat, duration=a.duration))
        if a.duration <= 0 or len(a.hop_sumsq) == 0:
            raise InputError(path, msg("song.no_audio", "contains no audio"))
        if _peak(a) == 0.0:
            raise InputError(path, msg("song.silent", "is silent (every sample is zero): there is no beat to find"))
        fd = None if first_downbeat is None else float(first_downbeat)
        if bpm is not None:
            beats, tempo = track_beats(a.onset, bpm=float(bpm))
            tempo = float(bpm)
        else:
            beats, tempo = np.asarray(a.beats, dtype=np.float64), a.tempo
        beats = np.asarray(beats, dtype=np.float64)
        if fd is not None and len(beats) > 1:
            ibi = float(np.median(np.diff(beats)))
            k = int(np.argmin(np.abs(beats - fd)))
            if beats[0] - 0.5 * ibi <= fd <= beats[-1] and abs(fd - beats[k]) > 0.25 * ibi:
                # the downbeat falls between the beats: they are off-phase; shift them all
                # by that offset (their spacing, and so the drift they follow, is kept)
                beats = beats + (fd - beats[k])
                beats = beats[(beats >= 0) & (beats < a.duration)]
        beats = _drop_silent_beats(beats, a.hop_sumsq)
        beats = beats[beats < a.duration]
        if fd is not None:
            ibi = float(np.median(np.diff(beats))) if len(beats) > 1 else 60.0 / (tempo or 120.0)
            keep = np.abs(beats - fd) >= 0.5 * ibi
            beats = np.sort(np.concatenate([beats[keep], [fd]]))
            i = int(np.searchsorted(beats, fd))
            if i + 1 < len(beats) and beats[i + 1] - fd > 1.5 * ibi:
                # the user's downbeat is before the music the tracker found (a quiet
                # intro): fill the gap with evenly spaced beats
                n = max(1, int(round((beats[i + 1] - fd) / ibi)))
                fill = fd + (beats[i + 1] - fd) * np.arange(1, n) / n
                beats = np.sort(np.concatenate([beats, fill]))
            first = int(np.searchsorted(beats, fd))
        else:
            first = downbeat_phase(beats, a.low_energy, a.hop_sumsq, a.chroma)
        return cls._with_bars(path, sha, a, beats, first, tempo if bpm is not None else None,
                              {"bpm": None if bpm is None else float(bpm),
                               "first_downbeat": None if first_downbeat is None else float(first_downbeat)})

    @classmethod
    def _with_bars(cls, path, sha, a: _Analysis, beats, first: int, tempo, settings) -> "Song":
        """The song on these beats, bars counted from beat index ``first``; ``tempo`` None = from the bars."""
        beats = np.asarray(beats, dtype=np.float64)
        bar_beats = _bar_beats(beats, first, a.duration)
        if len(bar_beats) < 2:
            raise InputError(path, _too_few_beats(a, beats))
        if tempo is None and len(bar_beats):
            tempo = float(60.0 / np.median(np.diff(bar_beats[:, :BEATS_PER_BAR + 1], axis=1)))
        intensity = _bar_rms(bar_beats, a.hop_sumsq)
        norm = _rank_norm(intensity)
        env = Envelope([EnvelopeLevel(lo, hi, spb, SR) for spb, lo, hi in a.env], SR, a.duration)
        song = cls(path=path, sha256=sha, duration=a.duration, tempo=tempo,
                   confidence=beat_confidence(a.onset, beats), beats=beats, bar_beats=bar_beats,
                   bar_intensity=intensity, bar_intensity_norm=norm, envelope=env, settings=dict(settings),
                   sample_rate=a.sample_rate, channels=a.channels, _analysis=a)
        song.bars = [Bar(i, float(bb[0]), float(bb[-1]), bb[:BEATS_PER_BAR].copy(), float(intensity[i]), float(norm[i]))
                     for i, bb in enumerate(bar_beats)]
        return song

    def with_grid(self, bpm: float | None = None, first_downbeat: float | None = None) -> "Song":
        """The same song with its grid rebuilt from these overrides (None = tracked); no decoding."""
        return Song._from_analysis(self.path, self.sha256, self._analysis, bpm, first_downbeat)

    def with_beats(self, beats, first: int = 0, settings: dict | None = None) -> "Song":
        """The same song on the given beat times (s, sorted), bars counted from beat index
        ``first`` (the beat-by-beat grid of ``engine.music.beat_grid``); no decoding."""
        beats = np.asarray(beats, dtype=np.float64)
        beats = np.sort(beats[(beats >= 0) & (beats < self.duration)])
        return Song._with_bars(self.path, self.sha256, self._analysis, beats, int(first), None,
                               dict(self.settings) if settings is None else settings)

    def __repr__(self) -> str:
        return (f"Song({str(self.path)!r}, {self.duration:.1f} s, {self.tempo:.1f} BPM, "
                f"confidence {self.confidence:.2f}, {len(self.bars)} bars)")

    # -- use

    @property
    def n_bars(self) -> int:
        return len(self.bars)

    def bar_at(self, t: float) -> int | None:
        """Index of the bar containing time ``t`` (s), or None before the first / after the last."""
        if not len(self.bar_beats) or t < self.bar_beats[0, 0] or t >= self.bar_beats[-1, -1]:
            return None
        return int(np.searchsorted(self.bar_beats[:, 0], t, side="right") - 1)

    def audio(self) -> tuple[np.ndarray, int]:
        """The original file decoded for playback: ``(samples (n, channels) float32, sample_rate)``."""
        decoder = self._analysis.decoder if self._analysis else None
        info = _audio.AudioInfo(self.sample_rate, self.channels, decoder) if decoder else None
        return _audio.decode_full(self.path, info)

    def to_json(self) -> dict:
        return {
            "path": str(self.path),
            "sha256": self.sha256,
            "duration": round(self.duration, 6),
            "tempo": round(self.tempo, 3),
            "confidence": round(self.confidence, 4),
            "settings": dict(self.settings),
            "beats": [round(float(t), 4) for t in self.beats],
            "bars": [{"index": b.index, "start": round(b.start, 4), "end": round(b.end, 4),
                      "beats": [round(float(t), 4) for t in b.beats],
                      "intensity": round(b.intensity, 6), "intensity_norm": round(b.intensity_norm, 6)}
                     for b in self.bars],
        }
