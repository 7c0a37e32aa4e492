"""A song's analysis: the slow part of opening it (decoding, onset envelopes, tracked beats), and its cache.

``analyse`` decodes a file and tracks its beats (:mod:`engine.music.beat_tracking`);
the result, a ``SongAnalysis``, is everything :class:`engine.music.song.Song` rebuilds
its grid from, without the audio.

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
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from engine import paths
from engine.atomic import replacing
from engine.messages import msg
from engine.music import audio as _audio
from engine.music import beat_dp, beat_tracking
from engine.music.audio import HOP, SR
from engine.music.beat_tracking import track_beats
from engine.progress import Progress

CODE_VERSION = 2  # bump when the analysis changes (the source digest below also keys the cache)


def _source_digest() -> str:
    """Hash of the analysis code (this module, engine/music/beat_tracking.py, beat_dp.py and audio.py), so that a
    cache written by another version of the tracker is never reused; "" when frozen
    without sources (then CODE_VERSION alone keys it)."""
    h = hashlib.sha256()
    try:
        for mod in (__file__, beat_tracking.__file__, beat_dp.__file__, _audio.__file__):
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


@dataclass
class SongAnalysis:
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


def peak_sample(a: SongAnalysis) -> float:
    """Largest |sample| of the 22050 Hz mono mix (from the finest waveform level)."""
    if not a.env or not len(a.env[0][1]):
        return 0.0
    return float(max(np.max(np.abs(a.env[0][1])), np.max(np.abs(a.env[0][2]))))


def _cache_key(sha256: str) -> str:
    blob = json.dumps({"sha256": sha256, **ANALYSIS_SETTINGS}, sort_keys=True).encode()
    return hashlib.sha256(blob).hexdigest()[:40]


def cache_path(cache_dir, sha256: str) -> Path | None:
    if cache_dir is False:
        return None
    root = Path(cache_dir) if cache_dir else paths.cache_dir()
    return root / "songs" / f"{_cache_key(sha256)}.npz"


def save_cache(path: Path, a: SongAnalysis, sha256: str) -> None:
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


def load_cache(path: Path, sha256: str) -> SongAnalysis | None:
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


def _analysis_from_entry(z, sha256: str) -> SongAnalysis:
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
    return SongAnalysis(float(duration), sr, channels, str(meta["decoder"]), onset, onset_low, low_energy, chroma,
                     hop_sumsq, env, beats, float(tempo))


def analyse(path: Path, progress: Progress, known_beats=None) -> SongAnalysis:
    """Decode and analyse ``path`` (the slow part; cached). ``known_beats``:
    ``(beat times, tempo)`` of a song whose beats are known, instead of tracking them."""
    # shares of the work (CPU, a one-minute song): decoding with its spectra about 97 %, the beats 2 %
    feats = _audio.stream_features(path, progress.sub(0.0, 0.96))
    if known_beats is None:
        progress.update(0.96, msg("progress.beats", "tracking beats"))
        beats, tempo = track_beats(feats.onset, feats.onset_low, feats.low_energy)
    else:
        beats = np.asarray(known_beats[0], dtype=np.float64)
        beats = beats[(beats >= 0) & (beats <= feats.duration)]
        tempo = float(known_beats[1])
    env = _audio.envelope_pyramid(feats.env_min, feats.env_max)
    return SongAnalysis(feats.duration, feats.info.sample_rate, feats.info.channels, feats.info.decoder,
                     feats.onset, feats.onset_low, feats.low_energy, feats.chroma, feats.hop_sumsq, env, beats, tempo)
