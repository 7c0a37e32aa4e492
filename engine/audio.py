"""Decoding audio files and streaming the per-frame features song analysis needs.

A song is read block by block (``soundfile.SoundFile.blocks``; ``ffmpeg`` only for
what libsndfile cannot decode), mixed to mono, resampled to 22050 Hz with a
streaming resampler (soxr) and reduced on the fly to small per-frame arrays:

- a mel power spectrogram (n_fft 2048, hop 512, 128 bands, the same framing as
  ``librosa.feature.melspectrogram(center=True)``) from which the onset envelope
  is made exactly as ``librosa.onset.onset_strength`` makes it;
- the sum of squared samples per 512-sample hop (for RMS over any span);
- the min/max waveform envelope in bins of 64 samples (the base of the pyramid).

Raw samples are never kept: a 30-minute song needs tens of MB, not gigabytes.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputError
from .progress import NULL, Progress

SR = 22050  # analysis sample rate (Hz), mono
HOP = 512  # analysis hop (samples at SR) -> one frame = 23.2 ms
N_FFT = 2048
N_MELS = 128
LOW_HZ = 200.0  # mel bands whose centre is below this form the "low" (kick / bass) onset channel
ENV_BASE = 64  # samples per bin of the finest waveform envelope level (at SR)
ENV_LEVELS = (64, 256, 1024, 4096, 16384)
BLOCK = 1 << 16  # frames read from the file per block


@dataclass
class AudioInfo:
    """What the decoder reports: original rate and channel count, and how it was read."""

    sample_rate: int
    channels: int
    decoder: str  # "soundfile" or "ffmpeg"


@dataclass
class Features:
    """Per-frame arrays of one song at SR/HOP (frame t is centred on sample t*HOP).

    ``onset (T,)`` and ``onset_low (T,)`` float32 onset strength (all bands /
    bands under LOW_HZ), ``low_energy (T,)`` float32 mel power under LOW_HZ (linear),
    ``chroma (T, 12)`` float32 power per pitch class (librosa's STFT chroma filters),
    ``hop_sumsq (H,)`` float64 sum of squared mono samples
    of each 512-sample hop, ``env_min/env_max (E,)`` float32 over 64-sample bins,
    ``n_samples`` mono samples at SR, ``duration`` seconds.
    """

    onset: np.ndarray
    onset_low: np.ndarray
    low_energy: np.ndarray
    chroma: np.ndarray
    hop_sumsq: np.ndarray
    env_min: np.ndarray
    env_max: np.ndarray
    n_samples: int
    duration: float
    info: AudioInfo


# ----------------------------------------------------------------------------- decoding


def _ffmpeg() -> str | None:
    return shutil.which("ffmpeg")


def probe(path: Path) -> AudioInfo:
    """Original sample rate and channels; raises InputError when nothing can decode it."""
    import soundfile as sf

    try:
        i = sf.info(str(path))
        return AudioInfo(int(i.samplerate), int(i.channels), "soundfile")
    except Exception as err:  # libsndfile's errors are not one class across versions
        sf_problem = str(err).splitlines()[0] if str(err) else type(err).__name__
        if "does not exist or is not a regular file" in sf_problem and Path(path).is_file():
            # libsndfile says this of any file it cannot parse; the file is there
            sf_problem = "not a wav, flac, ogg or mp3 file that libsndfile can read"
    ff = _ffmpeg()
    probe_bin = shutil.which("ffprobe")
    if ff is None or probe_bin is None:
        raise InputError(path, f"cannot decode as audio ({sf_problem}; ffmpeg not available)")
    try:
        out = subprocess.run(
            [probe_bin, "-v", "error", "-select_streams", "a:0", "-show_entries",
             "stream=sample_rate,channels", "-of", "json", str(path)],
            capture_output=True, timeout=60, check=False,
        )
        streams = json.loads(out.stdout or b"{}").get("streams") or []
        if out.returncode != 0 or not streams:
            raise ValueError("no audio stream")
        return AudioInfo(int(streams[0]["sample_rate"]), int(streams[0]["channels"]), "ffmpeg")
    except (ValueError, KeyError, subprocess.SubprocessError, OSError):
        raise InputError(path, f"cannot decode as audio ({sf_problem}; ffmpeg found no audio stream)") from None


def _mono_blocks(path: Path, info: AudioInfo):
    """Yield float32 mono blocks at the file's own rate."""
    if info.decoder == "soundfile":
        import soundfile as sf

        try:
            with sf.SoundFile(str(path)) as f:
                for block in f.blocks(blocksize=BLOCK, dtype="float32", always_2d=True):
                    yield block.mean(axis=1, dtype=np.float32) if block.shape[1] > 1 else block[:, 0]
        except (RuntimeError, sf.LibsndfileError) as err:
            raise InputError(path, f"decoding failed ({err})") from None
        return
    proc = subprocess.Popen(
        [_ffmpeg(), "-v", "error", "-nostdin", "-i", str(path), "-f", "f32le", "-ac", "1",
         "-ar", str(info.sample_rate), "-"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )
    try:
        while True:
            raw = proc.stdout.read(BLOCK * 4)
            if not raw:
                break
            raw = raw[: len(raw) // 4 * 4]
            yield np.frombuffer(raw, dtype="<f4").astype(np.float32)
    finally:
        proc.stdout.close()
        err = proc.stderr.read().decode(errors="replace").strip()
        proc.stderr.close()
        if proc.wait() != 0:
            raise InputError(path, f"ffmpeg could not decode it ({err.splitlines()[-1] if err else 'error'})")


def decode_full(path: Path, info: AudioInfo | None = None) -> tuple[np.ndarray, int]:
    """The whole file at its own rate: ``(samples (n, channels) float32, sample_rate)``."""
    path = Path(path)
    info = info or probe(path)
    if info.decoder == "soundfile":
        import soundfile as sf

        try:
            data, sr = sf.read(str(path), dtype="float32", always_2d=True)
        except (RuntimeError, sf.LibsndfileError) as err:
            raise InputError(path, f"decoding failed ({err})") from None
        return data, int(sr)
    out = subprocess.run(
        [_ffmpeg(), "-v", "error", "-nostdin", "-i", str(path), "-f", "f32le", "-ac",
         str(info.channels), "-ar", str(info.sample_rate), "-"],
        capture_output=True, check=False,
    )
    if out.returncode != 0:
        raise InputError(path, "ffmpeg could not decode it")
    data = np.frombuffer(out.stdout[: len(out.stdout) // (4 * info.channels) * 4 * info.channels], dtype="<f4")
    return data.reshape(-1, info.channels).astype(np.float32), info.sample_rate


# ----------------------------------------------------------------------------- streaming features


class _Accumulator:
    """Turns a stream of mono SR samples into the per-frame arrays of ``Features``."""

    def __init__(self):
        import librosa

        import scipy.sparse

        # the mel filters are sparse; a sparse product avoids BLAS threads on a busy machine
        self.mel_basis = scipy.sparse.csr_matrix(librosa.filters.mel(sr=SR, n_fft=N_FFT, n_mels=N_MELS).astype(np.float32))
        self.chroma_basis = librosa.filters.chroma(sr=SR, n_fft=N_FFT).astype(np.float32).T  # (bins, 12)
        self.chromas: list[np.ndarray] = []
        freqs = librosa.mel_frequencies(n_mels=N_MELS + 2, fmax=SR / 2)[1:-1]
        self.n_low = max(2, int(np.sum(freqs < LOW_HZ)))
        self.window = np.hanning(N_FFT + 1)[:-1].astype(np.float32)  # periodic Hann, as librosa
        self.frame_buf = np.zeros(N_FFT // 2, np.float32)  # centre padding, as librosa (constant)
        self.raw_buf = np.zeros(0, np.float32)
        self.mels: list[np.ndarray] = []
        self.sumsq: list[np.ndarray] = []
        self.mins: list[np.ndarray] = []
        self.maxs: list[np.ndarray] = []
        self.n_samples = 0
        self.peak = 0.0

    def _frames(self, buf: np.ndarray) -> int:
        n = 1 + (len(buf) - N_FFT) // HOP if len(buf) >= N_FFT else 0
        if n:
            import scipy.fft

            frames = np.lib.stride_tricks.sliding_window_view(buf, N_FFT)[::HOP][:n] * self.window
            spec = scipy.fft.rfft(frames, axis=1, workers=1)
            power = spec.real**2 + spec.imag**2
            self.mels.append(np.asarray((self.mel_basis @ power.T).T, dtype=np.float32))
            self.chromas.append(power.astype(np.float32) @ self.chroma_basis)
        return n

    def feed(self, x: np.ndarray) -> None:
        if not len(x):
            return
        self.n_samples += len(x)
        self.peak = max(self.peak, float(np.max(np.abs(x))))
        buf = np.concatenate([self.frame_buf, x])
        n = self._frames(buf)
        self.frame_buf = buf[n * HOP:]
        raw = np.concatenate([self.raw_buf, x])
        whole = len(raw) // HOP * HOP
        if whole:
            chunk = raw[:whole].astype(np.float64)
            self.sumsq.append(np.sum((chunk * chunk).reshape(-1, HOP), axis=1))
            bins = raw[:whole].reshape(-1, ENV_BASE)
            self.mins.append(bins.min(axis=1))
            self.maxs.append(bins.max(axis=1))
        self.raw_buf = raw[whole:]

    def finish(self) -> tuple[np.ndarray, ...]:
        # librosa frames a centred signal into 1 + n // HOP frames
        n_total = 1 + self.n_samples // HOP
        done = sum(len(m) for m in self.mels)
        buf = np.concatenate([self.frame_buf, np.zeros(N_FFT, np.float32)])
        need = n_total - done
        if need > 0:
            buf = buf[: N_FFT + (need - 1) * HOP]
            self._frames(buf)
        mel = np.concatenate(self.mels) if self.mels else np.zeros((0, N_MELS), np.float32)
        mel = mel[:n_total]
        self.mels = []
        r = self.raw_buf.astype(np.float64)
        sumsq = self.sumsq + ([np.array([np.sum(r * r)])] if len(r) else [])
        nb = -(-len(r) // ENV_BASE)
        mins, maxs = list(self.mins), list(self.maxs)
        for i in range(nb):
            part = self.raw_buf[i * ENV_BASE:(i + 1) * ENV_BASE]
            mins.append(np.array([part.min()], np.float32))
            maxs.append(np.array([part.max()], np.float32))
        cat = lambda xs, dt: np.concatenate(xs).astype(dt) if xs else np.zeros(0, dt)  # noqa: E731
        low_energy = mel[:, :self.n_low].sum(axis=1).astype(np.float32)
        chroma = np.concatenate(self.chromas)[:n_total] if self.chromas else np.zeros((0, 12), np.float32)
        self.chromas = []
        onset, onset_low = _onset_from_mel(mel, self.n_low)
        return onset, onset_low, low_energy, chroma, cat(sumsq, np.float64), cat(mins, np.float32), cat(maxs, np.float32)


def _onset_from_mel(mel: np.ndarray, n_low: int) -> tuple[np.ndarray, np.ndarray]:
    """librosa.onset.onset_strength on a mel power spectrogram (T, M), in place to save memory.

    dB with ref = the global max and top_db 80 (librosa.power_to_db defaults), first
    difference, half-wave rectified, mean over bands, shifted by lag + n_fft/(2 hop) = 3
    frames and trimmed to T (librosa's centre compensation). Identical to librosa from
    frame 3 on; frame 2 holds the first frame's rise from silence.
    """
    T = mel.shape[0]
    if T < 2:
        return np.zeros(T, np.float32), np.zeros(T, np.float32)
    np.maximum(mel, 1e-10, out=mel)
    np.log10(mel, out=mel)
    mel *= 10.0
    top = float(mel.max())
    np.maximum(mel, top - 80.0, out=mel)
    onset = np.zeros(T, np.float32)
    low = np.zeros(T, np.float32)
    shift = 1 + N_FFT // (2 * HOP)
    # one addition to librosa: the first frame is compared with silence (the dB floor),
    # so a song that starts on a hit at t = 0 has an onset there
    d0 = mel[0] - (top - 80.0)
    onset[shift - 1], low[shift - 1] = d0.mean(), d0[:n_low].mean()
    step = 4096
    for a in range(1, T, step):
        b = min(T, a + step)
        d = mel[a:b] - mel[a - 1:b - 1]
        np.maximum(d, 0.0, out=d)
        # frame t of the diff (t >= 1) lands at t - 1 + shift
        lo, hi = a - 1 + shift, b - 1 + shift
        keep = max(0, min(hi, T) - lo)
        if keep:
            onset[lo:lo + keep] = d[:keep].mean(axis=1)
            low[lo:lo + keep] = d[:keep, :n_low].mean(axis=1)
    return onset, low


def stream_features(path: Path, progress: Progress = NULL) -> Features:
    """Decode ``path`` block by block and reduce it to ``Features`` (see module doc)."""
    import soxr

    path = Path(path)
    info = probe(path)
    total = None
    if info.decoder == "soundfile":
        import soundfile as sf

        try:
            total = sf.info(str(path)).frames
        except Exception:
            total = None
    acc = _Accumulator()
    rs = None if info.sample_rate == SR else soxr.ResampleStream(info.sample_rate, SR, 1, dtype="float32")
    read = 0
    for i, block in enumerate(_mono_blocks(path, info)):
        read += len(block)
        if not np.all(np.isfinite(block)):
            block = np.nan_to_num(block, nan=0.0, posinf=0.0, neginf=0.0)
        acc.feed(block if rs is None else rs.resample_chunk(block))
        if i % 8 == 0:
            progress.update(0.9 * min(1.0, read / total) if total else 0.5, "decoding")
    if rs is not None:
        acc.feed(rs.resample_chunk(np.zeros(0, np.float32), last=True))
    if read == 0 or acc.n_samples == 0:
        raise InputError(path, "contains no audio (0 samples)")
    onset, onset_low, low_energy, chroma, sumsq, mins, maxs = acc.finish()
    return Features(onset, onset_low, low_energy, chroma, sumsq, mins, maxs, acc.n_samples, read / info.sample_rate, info)


def envelope_pyramid(mins: np.ndarray, maxs: np.ndarray, levels=ENV_LEVELS) -> list[tuple[int, np.ndarray, np.ndarray]]:
    """Min/max pyramid from the finest (ENV_BASE-sample) bins: [(samples_per_bin, mins, maxs)]."""
    out = []
    for spb in levels:
        k = spb // ENV_BASE
        if k == 1:
            out.append((spb, mins.astype(np.float32), maxs.astype(np.float32)))
            continue
        n = -(-len(mins) // k)
        pad = n * k - len(mins)
        lo = np.concatenate([mins, np.full(pad, np.inf, np.float32)]).reshape(n, k).min(axis=1)
        hi = np.concatenate([maxs, np.full(pad, -np.inf, np.float32)]).reshape(n, k).max(axis=1)
        out.append((spb, lo.astype(np.float32), hi.astype(np.float32)))
    return out


def file_sha256(path: Path) -> str:
    import hashlib

    h = hashlib.sha256()
    with open(path, "rb") as f:
        while True:
            chunk = f.read(1 << 20)
            if not chunk:
                break
            h.update(chunk)
    return h.hexdigest()


def file_is_readable(path: Path) -> None:
    path = Path(path)
    if not path.exists():
        raise InputError(path, "file not found")
    if path.is_dir():
        raise InputError(path, "is a folder, not an audio file")
    if os.path.getsize(path) == 0:
        raise InputError(path, "is empty (0 bytes)")
