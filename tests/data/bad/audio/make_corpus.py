"""Write the bad-audio corpus: small broken or odd files (each < 50 KB) for tests/test_robust_audio.py.

    python tests/data/bad/audio/make_corpus.py [OUT_DIR]     # default: this folder

WAVs and text are built byte by byte here (reproducible); FLAC, Ogg and MP3 start
from libsndfile's encoders and are then cut or overwritten (an Ogg stream gets a
random serial number, so those bytes differ from run to run; what the files test
does not). The music is a click track: 8 kHz mono (one file 4 kHz), 120 BPM, from 0.25 s.
"""
from __future__ import annotations

import io
import struct
import sys
from pathlib import Path

import numpy as np

RATE = 8000
BPM = 120.0
FIRST_BEAT = 0.25
MAX_BYTES = 50_000


def clicks(seconds: float, rate: int = RATE) -> np.ndarray:
    """(n,) float32 in [-0.5, 0.5]: a 1 kHz click on every beat (the downbeat louder)."""
    y = np.zeros(int(seconds * rate), np.float32)
    t = np.arange(int(0.03 * rate)) / rate
    click = np.sin(2 * np.pi * 1000 * t) * np.exp(-t * 150)
    for k, b in enumerate(np.arange(FIRST_BEAT, seconds - 0.1, 60.0 / BPM)):
        i = int(b * rate)
        n = min(len(click), len(y) - i)
        y[i:i + n] += (0.5 if k % 4 == 0 else 0.3) * click[:n]
    return y


def wav_bytes(pcm: bytes, *, channels=1, rate=RATE, bits=16, tag=1, data_size=None, riff_size=None) -> bytes:
    """A canonical 44-byte-header WAV around ``pcm``; every header field can be set to a wrong value."""
    block = channels * bits // 8
    fmt = struct.pack("<HHIIHH", tag, channels, rate, (rate * block) & 0xFFFFFFFF, block & 0xFFFF, bits)
    data_size = len(pcm) if data_size is None else data_size
    body = b"WAVE" + b"fmt " + struct.pack("<I", 16) + fmt + b"data" + struct.pack("<I", data_size) + pcm
    return b"RIFF" + struct.pack("<I", len(body) if riff_size is None else riff_size) + body


def pcm16(y: np.ndarray) -> bytes:
    return (np.clip(y, -1, 1) * 32767).astype("<i2").tobytes()


def pcm_u8(y: np.ndarray) -> bytes:
    return (np.clip(y, -1, 1) * 127 + 128).astype(np.uint8).tobytes()


def encoded(y: np.ndarray, fmt: str) -> bytes:
    import soundfile as sf

    buf = io.BytesIO()
    sf.write(buf, y, RATE, format=fmt)
    return buf.getvalue()


def corpus() -> dict[str, bytes]:
    """File name -> content."""
    rng = np.random.default_rng(8)
    short = pcm16(clicks(0.2))  # 3200 bytes: enough for a decoder to start on
    flac = encoded(clicks(12.0), "FLAC")
    ogg = encoded(clicks(30.0), "OGG")  # Vorbis headers take 7 KB: 30 s leaves whole audio pages in 60 %
    files = {
        "empty.wav": b"",
        "text.wav": b"Notes for the second chorus: arms up on 5, turn on 7, freeze on 8.\n" * 40,
        # a good 8-bit header, then 5 s of random bytes (decodes as noise)
        "wav_header_then_garbage.wav": wav_bytes(rng.integers(0, 256, 5 * RATE, dtype=np.uint8).tobytes(), bits=8),
        # 8 s of clicks (4 kHz, 8-bit) whose data chunk and RIFF size claim 2 GB and 4 GB
        "wav_data_chunk_too_long.wav": wav_bytes(pcm_u8(clicks(8.0, 4000)), rate=4000, bits=8,
                                                 data_size=0x7FFFFFF0, riff_size=0xFFFFFFF0),
        "wav_zero_channels.wav": wav_bytes(short, channels=0),
        "wav_65535_channels.wav": wav_bytes(short, channels=65535),
        "wav_zero_rate.wav": wav_bytes(short, rate=0),
        "wav_rate_1hz.wav": wav_bytes(short, rate=1),
        "wav_zero_bits.wav": wav_bytes(short, bits=0),
        "wav_unknown_encoding.wav": wav_bytes(short, tag=0x1234),
        # fLaC and the STREAMINFO block, then random bytes where the frames should be
        "flac_header_then_garbage.flac": flac[:42] + rng.bytes(8000),
        "flac_truncated.flac": flac[: len(flac) * 6 // 10],
        "flac_truncated_in_header.flac": flac[:30],
        # the first Ogg page (the Vorbis identification header), then random bytes
        "ogg_header_then_garbage.ogg": ogg[:58] + rng.bytes(8000),
        "ogg_truncated.ogg": ogg[: len(ogg) * 6 // 10],
        "ogg_truncated_in_header.ogg": ogg[:60],
    }
    try:
        mp3 = encoded(clicks(12.0), "MP3")
    except Exception:  # libsndfile built without MP3 (before 1.1): leave it out
        mp3 = None
    if mp3:
        # its Xing header still says 12 s
        files["mp3_truncated.mp3"] = mp3[: len(mp3) // 2]
    return files


# the encoders' outputs: same names and kinds everywhere, bytes may differ
ENCODED = {"flac_header_then_garbage.flac", "flac_truncated.flac", "flac_truncated_in_header.flac",
           "ogg_header_then_garbage.ogg", "ogg_truncated.ogg", "ogg_truncated_in_header.ogg", "mp3_truncated.mp3"}


def write(out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, data in corpus().items():
        assert len(data) < MAX_BYTES, f"{name} is {len(data)} bytes"
        (out / name).write_bytes(data)
        written.append(out / name)
    return written


if __name__ == "__main__":
    for p in write(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent):
        print(f"{p.stat().st_size:6d}  {p}")
