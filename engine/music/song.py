"""Song: decode, beats, bars of 4 beats, per-bar intensity, waveform pyramid, cache.

Analysis runs at 22050 Hz mono on a streamed decode (``engine.music.audio``); the
original file is decoded again only for playback (``Song.audio``).

The steps live in their own modules: the decoding, the beat tracking and the
cache in :mod:`engine.music.song_analysis` and :mod:`engine.music.beat_tracking`,
the bars and their intensity in :mod:`engine.music.bars`.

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
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from engine.errors import InputError
from engine.messages import msg
from engine.music import audio as _audio
from engine.music import song_analysis
from engine.music.audio import SR
from engine.music.bars import BEATS_PER_BAR, bar_rms, downbeat_phase, drop_silent_beats, rank_norm, split_bars
from engine.music.beat_tracking import beat_confidence, track_beats
from engine.music.song_analysis import SongAnalysis, cache_path, load_cache, peak_sample, save_cache
from engine.progress import NULL, Progress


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


NEAR_SILENT = 10 ** (-60 / 20)  # peak below -60 dBFS: nothing a listener would call music


def _too_few_beats(a: SongAnalysis, beats: np.ndarray) -> str:
    """Why there are not two bars, in plain words: nearly silent, no steady beat, or too short."""
    n, dur = len(beats), a.duration
    peak = peak_sample(a)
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
    _analysis: SongAnalysis | None = field(default=None, repr=False)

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
        cpath = cache_path(cache_dir, sha)
        analysis = load_cache(cpath, sha) if cpath else None
        if analysis is None:
            try:
                analysis = song_analysis.analyse(path, progress, known_beats)
            except MemoryError:  # the per-frame arrays are ~150 MB an hour; a small machine may not have it
                raise InputError(path, msg("song.too_large_memory", "is too large to analyse in this "
                                           "computer's memory")) from None
            if cpath:
                save_cache(cpath, analysis, sha)
        progress.update(0.99, msg("progress.bars", "finding the bars"))
        song = cls._from_analysis(path, sha, analysis, bpm, first_downbeat)
        progress.update(1.0, msg("progress.done", "done"))
        return song

    @classmethod
    def _from_analysis(cls, path: Path, sha: str, a: SongAnalysis, bpm, first_downbeat) -> "Song":
        if bpm is not None and not (20.0 <= float(bpm) <= 400.0):
            raise InputError(path, msg("song.bpm_range", "tempo override {bpm} BPM is outside 20-400", bpm=bpm))
        if first_downbeat is not None and not (0.0 <= float(first_downbeat) < a.duration):
            raise InputError(path, msg("song.downbeat_range", "first downbeat {first} s is outside the song "
                                       "(0-{duration:.2f} s)", first=first_downbeat, duration=a.duration))
        if a.duration <= 0 or len(a.hop_sumsq) == 0:
            raise InputError(path, msg("song.no_audio", "contains no audio"))
        if peak_sample(a) == 0.0:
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
        beats = drop_silent_beats(beats, a.hop_sumsq)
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
    def _with_bars(cls, path, sha, a: SongAnalysis, beats, first: int, tempo, settings) -> "Song":
        """The song on these beats, bars counted from beat index ``first``; ``tempo`` None = from the bars."""
        beats = np.asarray(beats, dtype=np.float64)
        bar_beats = split_bars(beats, first, a.duration)
        if len(bar_beats) < 2:
            raise InputError(path, _too_few_beats(a, beats))
        if tempo is None and len(bar_beats):
            tempo = float(60.0 / np.median(np.diff(bar_beats[:, :BEATS_PER_BAR + 1], axis=1)))
        intensity = bar_rms(bar_beats, a.hop_sumsq)
        norm = rank_norm(intensity)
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
