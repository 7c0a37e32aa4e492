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

Bad files (docs/robustness/audio.md): the file's content decides how it is read,
not its extension. Blocks are read until the decoder has no more (a header that
claims more or less than the data is not believed). When libsndfile stops part-way
(a cut-off or damaged FLAC) ffmpeg decodes what is there. Refused with plain words:
what no decoder opens (named by what its first bytes look like), sample rates outside
4-768 kHz and more than ``MAX_SECONDS`` of audio (absurd headers must not allocate or
resample for hours). NaN/Inf samples read as 0; float samples beyond ±1e6 are clipped.
"""
from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from engine.messages import msg
from engine.errors import InputError
from engine.progress import NULL, Progress
from engine.music.quiet import decoder_quiet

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
    seconds: float | None = None  # what ffprobe says the file lasts (for progress only; never trusted for limits)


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

MIN_RATE, MAX_RATE = 4000, 768000  # Hz; outside this a header is damaged (1 Hz would mean hours to resample)
MAX_SECONDS = 2 * 3600  # longest song analysed: the per-frame arrays grow ~150 MB an hour
SAMPLE_LIMIT = 1e6  # float files: |samples| beyond this (120 dB over full scale) are clipped (float32 power overflows near 1e15)
_BLOCK_BYTES = 4 << 20  # decoded bytes per block at most, whatever the channel count
# libsndfile's MP3 reader stops at damage without an error: a file that ends before this share of its
# header's length goes to ffmpeg (when there is one: a VBR file's length may be only an estimate).
SILENT_STOP = 0.8
_TRUSTED_LENGTH = {"WAV", "WAVEX", "RF64", "W64", "AIFF"}  # libsndfile formats whose frame count comes from the data size


class _DecodeStopped(Exception):
    """libsndfile failed part-way through a file it had opened (damaged data, or a header it cannot follow)."""

    def __init__(self, seconds: float, total: float | None, empty: bool = False):
        super().__init__(seconds)
        self.seconds, self.total = seconds, total
        self.empty = empty  # no error, just no samples (a cut-off Ogg, a WAV with no frames)


def _ffmpeg() -> str | None:
    return shutil.which("ffmpeg")


def _ffprobe_bin() -> str | None:
    return shutil.which("ffprobe") if _ffmpeg() else None


def _ff_input(path: Path) -> str:
    # "file:" keeps ffmpeg from reading a name such as "pipe:1" or "-x.mp3" as a protocol or option
    return "file:" + os.fspath(Path(path).absolute())


def probe(path: Path) -> AudioInfo:
    """Original sample rate and channels. Raises InputError (plain words: what the file
    looks like and what is wrong) when nothing can decode it or its header gives an
    impossible sample rate or channel count."""
    import soundfile as sf

    path = Path(path)
    try:
        with decoder_quiet():
            i = sf.info(str(path))
        info = AudioInfo(int(i.samplerate), int(i.channels), "soundfile")
    except Exception as err:  # libsndfile's errors are not one class across versions
        info = _ffprobe(path)
        if info is None:
            raise InputError(path, _undecodable(path)) from err
    _check_format(path, info)
    return info


def _ffprobe(path: Path) -> AudioInfo | None:
    """What ffprobe says of the first audio stream, or None (no ffmpeg, or no audio stream)."""
    probe_bin = _ffprobe_bin()
    if probe_bin is None:
        return None
    try:
        out = subprocess.run(
            [probe_bin, "-v", "error", "-select_streams", "a:0", "-show_entries",
             "stream=sample_rate,channels:format=duration", "-of", "json", _ff_input(path)],
            capture_output=True, timeout=60, check=False, stdin=subprocess.DEVNULL,
        )
        streams = json.loads(out.stdout or b"{}").get("streams") or []
        if out.returncode != 0 or not streams:
            return None
        info = AudioInfo(int(streams[0]["sample_rate"]), int(streams[0]["channels"]), "ffmpeg",
                         _seconds((json.loads(out.stdout).get("format") or {}).get("duration")))
        # ffprobe guesses a stream in some garbage (0 Hz, 0 channels): that is no audio
        return info if info.sample_rate > 0 and info.channels > 0 else None
    except (ValueError, KeyError, TypeError, AttributeError, IndexError, subprocess.SubprocessError, OSError):
        return None


def _seconds(text) -> float | None:
    """ffprobe's duration ("61.500000", or "N/A") as seconds, None when it gives none."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        return None
    return value if 0 < value < 1e7 else None


def _check_format(path: Path, info: AudioInfo) -> None:
    if not 1 <= info.channels <= 1024:
        raise InputError(path, msg("audio.bad_channels", "cannot be decoded: its header says it has {channels} "
                                   "channels (is it damaged?)", channels=info.channels))
    if not MIN_RATE <= info.sample_rate <= MAX_RATE:
        raise InputError(path, msg("audio.bad_rate", "cannot be used: its header gives a sample rate of {rate} Hz "
                                   "(audio files use {low}-{high} Hz; is the header damaged?)",
                                   rate=info.sample_rate, low=MIN_RATE, high=MAX_RATE))


def _sniff(head: bytes) -> str | None:
    """The container a file's first bytes announce ("WAV", "FLAC", ...), or None."""
    if head[:4] in (b"RIFF", b"RIFX", b"RF64") and head[8:12] == b"WAVE":
        return "WAV"
    if head[:4] == b"fLaC":
        return "FLAC"
    if head[:4] == b"OggS":
        return "Ogg"
    if head[:4] == b"FORM" and head[8:12] in (b"AIFF", b"AIFC"):
        return "AIFF"
    if head[:3] == b"ID3" or (len(head) > 1 and head[0] == 0xFF and head[1] & 0xE0 == 0xE0):
        return "MP3"
    return None


def _wav_problem(head: bytes) -> str:
    """What is wrong with a WAV header that libsndfile and ffmpeg both refused."""
    import struct

    end = ">" if head[:4] == b"RIFX" else "<"
    pos = 12
    while pos + 8 <= len(head):
        cid, size = head[pos:pos + 4], struct.unpack(end + "I", head[pos + 4:pos + 8])[0]
        if cid == b"fmt ":
            if size < 16 or pos + 24 > len(head):
                return msg("audio.wav_fmt_short", "its format header is cut short")
            tag, ch, rate, _, _, bits = struct.unpack(end + "HHIIHH", head[pos + 8:pos + 24])
            if ch == 0 or ch > 1024:
                return msg("audio.wav_channels", "its header says it has {channels} channels", channels=ch)
            if rate == 0:
                return msg("audio.wav_rate_zero", "its header gives a sample rate of 0 Hz")
            if bits == 0 or bits > 64:
                return msg("audio.wav_bits", "its header says {bits} bits per sample", bits=bits)
            if tag not in (0x0001, 0x0002, 0x0003, 0x0006, 0x0007, 0x0011, 0x0031, 0x0055, 0xFFFE):
                return msg("audio.wav_encoding", "it uses an encoding Furitsuke cannot decode "
                           "(WAV format code 0x{tag:04X})", tag=tag)
            return msg("audio.wav_damaged", "its header or its audio data is damaged")
        pos += 8 + size + (size & 1)
    return msg("audio.wav_no_fmt", "its header is damaged (no format chunk where one should be)")


def _looks_like_text(head: bytes) -> bool:
    if not head or b"\x00" in head:
        return False
    try:
        head[:-4].decode("utf-8") if len(head) > 8 else head.decode("utf-8")
        return True
    except UnicodeDecodeError:
        printable = sum(32 <= b < 127 or b in b"\t\r\n" for b in head)
        return printable >= 0.95 * len(head)


def _undecodable(path: Path) -> str:
    """Plain words for a file no decoder can read, from what its first bytes look like."""
    try:
        with open(path, "rb") as f:
            head = f.read(4096)
    except OSError:
        head = b""
    kind = _sniff(head)
    if kind == "WAV":
        return msg("audio.bad_wav", "cannot be decoded: it looks like a WAV file, but {why}", why=_wav_problem(head))
    if kind:
        return msg("audio.damaged_kind", "cannot be decoded: it looks like {a} {kind} file, but it is damaged "
                   "or cut short", a="an" if kind[0] in "AEIOUM" else "a", kind=kind)
    if _looks_like_text(head):
        return msg("audio.text", "cannot be decoded: it contains text, not audio")
    if _ffprobe_bin():
        return msg("audio.unknown_format_ffmpeg", "cannot be decoded: it is not in an audio format Furitsuke "
                   "or ffmpeg can read")
    return msg("audio.unknown_format", "cannot be decoded: it is not in an audio format Furitsuke reads "
               "(WAV, FLAC, Ogg, MP3); installing ffmpeg adds more formats")


def _stopped_problem(path: Path, stop: _DecodeStopped) -> str:
    if stop.empty:
        return msg("audio.no_samples", "contains no audio (0 samples): is it cut short?")
    if stop.seconds <= 0:
        return _undecodable(path)
    if stop.total and stop.total > stop.seconds:
        return msg("audio.stopped_of", "is damaged: decoding stopped at {seconds:.1f} s of {total:.1f} s; "
                   "re-export or re-download it", seconds=stop.seconds, total=stop.total)
    return msg("audio.stopped", "is damaged: decoding stopped at {seconds:.1f} s; re-export or re-download it",
               seconds=stop.seconds)


def _block_frames(channels: int) -> int:
    return max(1024, min(BLOCK, _BLOCK_BYTES // (4 * max(1, channels))))


# what libsndfile raises on damaged data (LibsndfileError is a RuntimeError)
_SF_ERRORS = (RuntimeError, ValueError, OverflowError, OSError)


def _reached(f, read: int) -> int:
    """Frames decoded before a failed read (libsndfile's position counts the part of the
    failed block it got through)."""
    try:
        return max(read, int(f.tell()))
    except Exception:
        return read


def _check_silent_stop(read: int, frames: int, info: AudioInfo, total) -> None:
    """``_DecodeStopped`` when libsndfile ended at ``read`` frames, short of ``SILENT_STOP`` of the
    header's ``frames``, and ffmpeg is there: libmpg123 gives up at damage without an error,
    ffmpeg decodes past it."""
    if total and read < SILENT_STOP * frames and _ffmpeg():
        raise _DecodeStopped(read / info.sample_rate, total)


def _sf_blocks(path: Path, info: AudioInfo):
    """Yield float32 mono blocks at the file's own rate, read by libsndfile until it
    returns no more (``SoundFile.blocks`` trusts the header's length and repeats its
    last block when a file holds less, e.g. a cut-off MP3); ``_DecodeStopped`` when
    libsndfile fails part-way."""
    import soundfile as sf

    read, total = 0, None
    try:
        with decoder_quiet():
            f = sf.SoundFile(str(path))
        with f:
            total = f.frames / info.sample_rate if 0 < f.frames < 2**62 else None
            size, ch = _block_frames(f.channels), f.channels
            while True:
                try:
                    # into a buffer of our own: read() alone stops where the header says the file ends
                    with decoder_quiet():  # per read: a generator must not hold fd 2 while its caller works
                        block = f.read(size, dtype="float32", always_2d=True, out=np.empty((size, ch), np.float32))
                except _SF_ERRORS:
                    read = _reached(f, read)
                    raise
                if not len(block):
                    _check_silent_stop(read, f.frames, info, total)
                    return
                read += len(block)
                yield block.mean(axis=1, dtype=np.float32) if block.shape[1] > 1 else block[:, 0]
    except _SF_ERRORS:
        raise _DecodeStopped(read / info.sample_rate, total) from None


def _ff_blocks(path: Path, info: AudioInfo):
    """Yield float32 mono blocks at the file's own rate decoded by ffmpeg."""
    with tempfile.TemporaryFile() as errors:  # a file, not a pipe: a chatty ffmpeg must not fill it and stall
        proc = subprocess.Popen(
            [_ffmpeg(), "-v", "error", "-nostdin", "-i", _ff_input(path), "-f", "f32le", "-ac", "1",
             "-ar", str(info.sample_rate), "-"],
            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=errors,
        )
        finished = False
        try:
            while True:
                raw = proc.stdout.read(BLOCK * 4)
                if len(raw) < 4:
                    break
                yield np.frombuffer(raw[: len(raw) // 4 * 4], dtype="<f4").astype(np.float32)
            finished = True
        finally:
            proc.stdout.close()
            if not finished:  # the caller stopped early (cancelled, too long): do not wait for the rest
                proc.kill()
            rc = proc.wait()
    if rc != 0:
        raise InputError(path, _undecodable(path))


def _sanitised(block: np.ndarray) -> np.ndarray:
    """NaN and infinite samples (float files) read as 0; samples beyond ±SAMPLE_LIMIT clipped."""
    if not len(block):
        return block
    peak = float(np.max(np.abs(block)))
    if not np.isfinite(peak):
        block = np.nan_to_num(block, nan=0.0, posinf=0.0, neginf=0.0)
        peak = float(np.max(np.abs(block)))
    if peak > SAMPLE_LIMIT:
        block = np.clip(block, -SAMPLE_LIMIT, SAMPLE_LIMIT)
    return block


def decode_full(path: Path, info: AudioInfo | None = None) -> tuple[np.ndarray, int]:
    """The whole file at its own rate for playback: ``(samples (n, channels) float32, sample_rate)``.
    NaN/infinite samples are 0. Raises InputError as ``probe`` does, or when the data is damaged."""
    path = Path(path)
    info = info or probe(path)
    try:
        if info.decoder == "soundfile":
            try:
                return _sf_full(path, info), info.sample_rate
            except _DecodeStopped as stop:
                ff = _ffprobe(path)  # ffmpeg decodes past damage that stops libsndfile
                if ff is None:
                    raise InputError(path, _stopped_problem(path, stop)) from None
                _check_format(path, ff)
                info = ff
        return _ff_full(path, info), info.sample_rate
    except MemoryError:
        raise InputError(path, msg("audio.too_large_playback", "is too large to hold in this computer's memory "
                                   "for playback")) from None


def _sf_full(path: Path, info: AudioInfo) -> np.ndarray:
    with decoder_quiet():
        return _sf_full_read(path, info)


def _sf_full_read(path: Path, info: AudioInfo) -> np.ndarray:
    import soundfile as sf

    read, total = 0, None
    try:
        with sf.SoundFile(str(path)) as f:
            ch = f.channels
            total = f.frames / info.sample_rate if 0 < f.frames < 2**62 else None
            # the header's length sizes the buffer, but a header can lie: never more than
            # 32 decoded bytes per byte of file up front (more is appended as it comes)
            limit = max(BLOCK, os.path.getsize(path) * 32 // (4 * ch))
            buf = np.empty((min(f.frames, limit) if f.frames > 0 else BLOCK, ch), np.float32)
            done, pos, size = [], 0, _block_frames(ch)
            while True:
                if pos == len(buf):
                    done.append(buf)
                    buf, pos = np.empty((max(BLOCK, len(buf)), ch), np.float32), 0
                try:
                    got = f.read(min(size, len(buf) - pos), dtype="float32", always_2d=True, out=buf[pos:])
                except _SF_ERRORS:
                    read = _reached(f, read)
                    raise
                if not len(got):
                    _check_silent_stop(read, f.frames, info, total)
                    break
                if not np.all(np.isfinite(got)):
                    np.nan_to_num(got, copy=False, nan=0.0, posinf=0.0, neginf=0.0)
                pos += len(got)
                read += len(got)
    except _SF_ERRORS:
        raise _DecodeStopped(read / info.sample_rate, total) from None
    # the unused tail of an over-sized buffer was never touched, so it costs no memory
    return np.concatenate(done + [buf[:pos]]) if done else buf[:pos]


def _ff_full(path: Path, info: AudioInfo) -> np.ndarray:
    with tempfile.TemporaryFile() as errors:
        proc = subprocess.Popen(
            [_ffmpeg(), "-v", "error", "-nostdin", "-i", _ff_input(path), "-f", "f32le", "-ac",
             str(info.channels), "-ar", str(info.sample_rate), "-"],
            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=errors,
        )
        raw = bytearray()
        with proc.stdout:
            while chunk := proc.stdout.read(1 << 22):
                raw += chunk
        rc = proc.wait()
    if rc != 0:
        raise InputError(path, _undecodable(path))
    frame = 4 * info.channels
    del raw[len(raw) // frame * frame:]
    data = np.frombuffer(raw, dtype="<f4").reshape(-1, info.channels)  # a writable view of raw (no copy)
    if not np.all(np.isfinite(data)):
        np.nan_to_num(data, copy=False, nan=0.0, posinf=0.0, neginf=0.0)
    return data


# ----------------------------------------------------------------------------- streaming features


# The filter banks, written out in numpy: librosa.filters (its defaults: Slaney mel
# scale and area normalisation; STFT chroma with tuning 0, centre octave 5, width 2,
# L2-normalised columns, C first), equal to librosa's to float32 rounding (tested).
# Importing librosa.filters compiles numba code and imports scipy.signal: a first
# start spends several seconds there for what is two small matrices.

def _hz_to_mel(hz):
    hz = np.asarray(hz, dtype=np.float64)
    f_sp, min_log_hz = 200.0 / 3, 1000.0
    min_log_mel, logstep = min_log_hz / f_sp, np.log(6.4) / 27.0
    mel = hz / f_sp
    return np.where(hz >= min_log_hz, min_log_mel + np.log(np.maximum(hz, 1e-12) / min_log_hz) / logstep, mel)


def _mel_to_hz(mel):
    mel = np.asarray(mel, dtype=np.float64)
    f_sp, min_log_hz = 200.0 / 3, 1000.0
    min_log_mel, logstep = min_log_hz / f_sp, np.log(6.4) / 27.0
    return np.where(mel >= min_log_mel, min_log_hz * np.exp(logstep * (mel - min_log_mel)), f_sp * mel)


def mel_frequencies(n_mels: int, fmin: float = 0.0, fmax: float = SR / 2) -> np.ndarray:
    """``librosa.mel_frequencies(n_mels, fmin=fmin, fmax=fmax)`` (Slaney scale), Hz."""
    return _mel_to_hz(np.linspace(_hz_to_mel(fmin), _hz_to_mel(fmax), n_mels))


def mel_filters(sr: int = SR, n_fft: int = N_FFT, n_mels: int = N_MELS) -> np.ndarray:
    """``librosa.filters.mel(sr=sr, n_fft=n_fft, n_mels=n_mels)``: (n_mels, 1 + n_fft // 2) float32."""
    fftfreqs = np.fft.rfftfreq(n=n_fft, d=1.0 / sr)
    mel_f = mel_frequencies(n_mels + 2, 0.0, sr / 2.0)
    fdiff = np.diff(mel_f)
    ramps = np.subtract.outer(mel_f, fftfreqs)
    lower = -ramps[:-2] / fdiff[:-1, None]
    upper = ramps[2:] / fdiff[1:, None]
    weights = np.maximum(0.0, np.minimum(lower, upper)).astype(np.float32)
    weights *= (2.0 / (mel_f[2:n_mels + 2] - mel_f[:n_mels]))[:, None].astype(np.float32)
    return weights


def chroma_filters(sr: int = SR, n_fft: int = N_FFT, n_chroma: int = 12) -> np.ndarray:
    """``librosa.filters.chroma(sr=sr, n_fft=n_fft)``: (12, 1 + n_fft // 2) float32."""
    frequencies = np.linspace(0, sr, n_fft, endpoint=False)[1:]
    frqbins = n_chroma * np.log2(frequencies / (440.0 / 16))
    frqbins = np.concatenate(([frqbins[0] - 1.5 * n_chroma], frqbins))  # the 0 Hz bin: 1.5 octaves below bin 1
    binwidthbins = np.concatenate((np.maximum(frqbins[1:] - frqbins[:-1], 1.0), [1]))
    d = np.subtract.outer(frqbins, np.arange(0, n_chroma, dtype="d")).T
    half = np.round(float(n_chroma) / 2)
    d = np.remainder(d + half + 10 * n_chroma, n_chroma) - half
    wts = np.exp(-0.5 * (2 * d / np.tile(binwidthbins, (n_chroma, 1))) ** 2)
    length = np.sqrt(np.sum(wts ** 2, axis=0))
    wts = wts / np.where(length < np.finfo(wts.dtype).tiny, 1.0, length)
    wts *= np.tile(np.exp(-0.5 * (((frqbins / n_chroma - 5.0) / 2.0) ** 2)), (n_chroma, 1))
    wts = np.roll(wts, -3 * (n_chroma // 12), axis=0)
    return np.ascontiguousarray(wts[:, : int(1 + n_fft / 2)], dtype=np.float32)


def _bands(basis: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A filter bank (M, bins) whose rows are each one run of non-zero weights, as
    ``(bins, weights, starts)``: ``np.add.reduceat(power[:, bins] * weights, starts, axis=1)``
    is ``power @ basis.T``."""
    bins, weights, starts = [], [], []
    for row in basis:
        nz = np.flatnonzero(row)
        if not len(nz) or not np.all(np.diff(nz) == 1):
            raise ValueError("each filter must be one run of non-zero weights")
        starts.append(len(bins))
        bins.extend(nz)
        weights.extend(row[nz])
    return np.asarray(bins), np.asarray(weights, np.float32), np.asarray(starts)


class _Accumulator:
    """Turns a stream of mono SR samples into the per-frame arrays of ``Features``."""

    def __init__(self):
        # the mel filters are sparse (each band a run of a few bins): their product is a
        # gather and a segmented sum, no BLAS threads on a busy machine and no scipy.sparse
        self.mel_bins, self.mel_weights, self.mel_starts = _bands(mel_filters())
        self.chroma_basis = chroma_filters().T  # (bins, 12)
        self.chromas: list[np.ndarray] = []
        freqs = mel_frequencies(N_MELS + 2, fmax=SR / 2)[1:-1]
        self.n_low = max(2, int(np.sum(freqs < LOW_HZ)))
        self.window64 = np.hanning(N_FFT + 1)[:-1].astype(np.float32).astype(np.float64)  # periodic Hann, as librosa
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
            # numpy's FFT, not scipy's: importing scipy.fft costs a new process 0.35 s of CPU,
            # a third of a one-minute song's analysis; in float64, where numpy's is the fastest
            frames = np.lib.stride_tricks.sliding_window_view(buf, N_FFT)[::HOP][:n] * self.window64
            spec = np.fft.rfft(frames, axis=1)
            power = (spec.real**2 + spec.imag**2).astype(np.float32)
            mel = np.add.reduceat(power[:, self.mel_bins] * self.mel_weights, self.mel_starts, axis=1)
            self.mels.append(mel.astype(np.float32, copy=False))
            self.chromas.append(power @ self.chroma_basis)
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
    shift = 1 + N_FFT // (2 * HOP)
    if T < shift:  # under ~70 ms: no onset lands inside the envelope
        return np.zeros(T, np.float32), np.zeros(T, np.float32)
    np.maximum(mel, 1e-10, out=mel)
    np.log10(mel, out=mel)
    mel *= 10.0
    top = float(mel.max())
    np.maximum(mel, top - 80.0, out=mel)
    onset = np.zeros(T, np.float32)
    low = np.zeros(T, np.float32)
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
    """Decode ``path`` block by block and reduce it to ``Features`` (see module doc).

    What libsndfile cannot decode goes to ffmpeg, also when libsndfile stops part-way
    (damaged data, a cut-off FLAC): ffmpeg decodes what is there. Raises InputError
    (plain words) for anything that cannot be analysed, including more than
    ``MAX_SECONDS`` of audio.
    """
    path = Path(path)
    info = probe(path)
    try:
        return _stream_features(path, info, progress)
    except _DecodeStopped as stop:
        ff = _ffprobe(path)
        if ff is None:
            raise InputError(path, _stopped_problem(path, stop)) from None
        _check_format(path, ff)
        return _stream_features(path, ff, progress)


def _too_long(path: Path, seconds: float | None = None) -> InputError:
    if seconds:
        return InputError(path, msg("audio.too_long", "is too long ({minutes:.0f} minutes): Furitsuke analyses "
                                    "songs up to {limit} minutes; cut out the part to dance to",
                                    minutes=seconds / 60, limit=MAX_SECONDS // 60))
    return InputError(path, msg("audio.too_long_unknown", "is too long (more than {limit} minutes): Furitsuke "
                                "analyses songs up to {limit} minutes; cut out the part to dance to",
                                limit=MAX_SECONDS // 60))


def _stream_features(path: Path, info: AudioInfo, progress: Progress) -> Features:
    import soxr

    total = None
    if info.decoder == "soundfile":
        import soundfile as sf

        try:
            with decoder_quiet():
                i = sf.info(str(path))
            total = i.frames if 0 < i.frames < 2**62 else None
            if total and i.format in _TRUSTED_LENGTH and total > MAX_SECONDS * info.sample_rate:
                raise _too_long(path, total / info.sample_rate)
        except InputError:
            raise
        except Exception:
            total = None
    elif info.seconds:
        total = int(info.seconds * info.sample_rate)
    progress.update(0.0, msg("progress.decoding", "decoding"))
    acc = _Accumulator()
    rs = None if info.sample_rate == SR else soxr.ResampleStream(info.sample_rate, SR, 1, dtype="float32")
    blocks = _sf_blocks(path, info) if info.decoder == "soundfile" else _ff_blocks(path, info)
    read = bad = 0
    try:
        for i, block in enumerate(blocks):
            read += len(block)
            if read > MAX_SECONDS * info.sample_rate:
                raise _too_long(path)
            clean = _sanitised(block)
            if clean is not block:
                bad += int(np.count_nonzero(~np.isfinite(block)))
            block = clean
            acc.feed(block if rs is None else rs.resample_chunk(block))
            # the decoded share of the file (decoding and its spectra are nearly all of an analysis's work);
            # a file of unknown length stays at half way
            progress.update(min(1.0, read / total) if total else 0.5, msg("progress.decoding", "decoding"))
    finally:
        blocks.close()  # stops ffmpeg at once when we stop early
    if read == 0 and info.decoder == "soundfile":
        raise _DecodeStopped(0.0, None, empty=True)  # ffmpeg may find what libsndfile did not
    if rs is not None:
        acc.feed(rs.resample_chunk(np.zeros(0, np.float32), last=True))
    if read == 0 or acc.n_samples == 0:
        raise InputError(path, msg("audio.no_samples", "contains no audio (0 samples): is it cut short?"))
    if bad == read:
        raise InputError(path, msg("audio.all_nan", "contains no usable audio: every sample is NaN or infinite "
                                   "(a damaged float file?)"))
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


def _os_problem(err: OSError) -> str:
    if isinstance(err, PermissionError):
        return msg("file.permission", "cannot be read: permission denied (check the file's permissions)")
    words = (err.strerror or type(err).__name__).rstrip(".")
    return msg("file.unreadable", "cannot be read ({reason})", reason=words[0].lower() + words[1:])


def file_sha256(path: Path) -> str:
    """The file's SHA-256; a read error is the user's ``InputError``."""
    from engine.hashing import file_sha256 as digest

    try:
        return digest(path)
    except OSError as err:
        raise InputError(path, _os_problem(err)) from err


def file_is_readable(path: Path) -> None:
    """InputError unless ``path`` is a non-empty regular file this process may read."""
    path = Path(path)
    try:
        st = path.stat()
    except (FileNotFoundError, NotADirectoryError):
        raise InputError(path, msg("file.not_found", "file not found")) from None
    except ValueError:  # a NUL in the name
        raise InputError(path, msg("file.bad_name", "is not a valid file name")) from None
    except OSError as err:
        raise InputError(path, _os_problem(err)) from err
    if stat.S_ISDIR(st.st_mode):
        raise InputError(path, msg("audio.folder", "is a folder, not an audio file"))
    if not stat.S_ISREG(st.st_mode):  # a pipe or device: opening it could block for ever
        raise InputError(path, msg("audio.not_regular", "is not a regular file (a device, pipe or socket), "
                                   "not an audio file"))
    if st.st_size == 0:
        raise InputError(path, msg("file.empty", "is empty (0 bytes)"))
    try:
        with open(path, "rb") as f:
            f.read(1)
    except OSError as err:
        raise InputError(path, _os_problem(err)) from err
