"""Bad and odd song files (issue 8, audio input): each one either analyses to a valid
``Song`` or is refused with one line naming the file and the problem in plain words,
through ``Song.load`` and through ``furitsuke song analyze`` (exit status 1, one line
on stderr, no traceback). The table of rows is docs/robustness/audio.md; the small
bad files are tests/data/bad/audio (written by make_corpus.py there); bigger odd
files are generated here into tmp_path.
"""
from __future__ import annotations

import ctypes
import importlib.util
import io
import json
import os
import pickle
import shutil
import struct
import subprocess
import sys
import textwrap
from pathlib import Path

import mir_eval
import numpy as np
import pytest
import soundfile as sf
from hypothesis import given, settings
from hypothesis import strategies as st

from engine import cli
from engine.music import song as song_mod
from engine.music import song_analysis
from engine.music.audio import MAX_SECONDS
from engine.errors import InputError
from engine.music.song import Song

from test_song import beat_times, render

REPO = Path(__file__).resolve().parents[1]
CORPUS = REPO / "tests" / "data" / "bad" / "audio"
HAVE_FFMPEG = bool(shutil.which("ffmpeg") and shutil.which("ffprobe"))
# what libraries say; a user should never read it
LIBRARY_WORDING = ("Error opening", "libsndfile", "Errno", "Traceback", "psf_", "SF_INFO", "Decoder (codec",
                   "Internal error", "Last message repeated", "std::", "LibsndfileError")

_spec = importlib.util.spec_from_file_location("make_corpus", CORPUS / "make_corpus.py")
make_corpus = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(make_corpus)


# ----------------------------------------------------------------------------- helpers


def _examples(n: int) -> int:
    """``n`` examples in CI; the loaded profile's own budget when that is bigger (FURITSUKE_FUZZ=long)."""
    default = settings().max_examples
    return default if default > 60 else min(n, default)


def assert_valid(song: Song) -> None:
    """What every Song handed to the editor must satisfy."""
    assert np.isfinite(song.duration) and song.duration > 0
    b = song.beats
    assert b.ndim == 1 and np.all(np.isfinite(b)) and np.all(np.diff(b) > 0)
    assert np.all((b >= 0) & (b <= song.duration))
    bb = song.bar_beats
    assert bb.ndim == 2 and bb.shape[1] == 5 and len(bb) >= 2 and len(song.bars) == len(bb)
    assert np.all(np.isfinite(bb)) and np.all(np.diff(bb, axis=1) > 0) and np.all(bb[1:, 0] >= bb[:-1, 4] - 1e-9)
    assert bb[0, 0] >= 0 and bb[-1, -1] <= song.duration + 1e-9
    assert np.isfinite(song.tempo) and song.tempo > 0 and 0 <= song.confidence <= 1
    assert np.all(np.isfinite(song.bar_intensity)) and np.all((song.bar_intensity_norm >= 0) & (song.bar_intensity_norm <= 1))
    for lv in song.envelope.levels:
        assert np.all(np.isfinite(lv.mins)) and np.all(np.isfinite(lv.maxs))


def assert_refused(path: Path, words, capsys) -> str:
    """Song.load raises InputError, one plain line naming ``path`` and holding every one of
    ``words``; the command line prints that line on stderr and exits 1."""
    with pytest.raises(InputError) as err:
        Song.load(path, cache_dir=False)
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith(f"{path}: "), msg
    for w in words:
        assert w in msg, msg
    for w in LIBRARY_WORDING:
        assert w not in msg, msg
    capsys.readouterr()
    code = cli.main(["song", "analyze", str(path), "--no-cache"])
    out, err_text = capsys.readouterr()
    assert code == 1, err_text
    assert out == "" and err_text == f"furitsuke: {msg}\n"
    return msg


def write_wav(path: Path, y: np.ndarray, sr: int, subtype: str = "PCM_16", fmt: str = "WAV") -> Path:
    sf.write(str(path), y, sr, subtype=subtype, format=fmt)
    return path


def drums(seconds=12.0, sr=22050, bpm=120.0, start=0.25):
    truth = beat_times(bpm, bpm, seconds, start)
    return render(truth, seconds, "drums", sr=sr).astype(np.float64), truth


def beats_found(song: Song, truth: np.ndarray) -> float:
    return mir_eval.beat.f_measure(truth, song.beats, 0.07)


# ----------------------------------------------------------------------------- refusals


def _sparse_long_wav(path: Path) -> Path:
    """A header and 2 h 1 min of (sparse, so free) silence at 4 kHz 8-bit: too long."""
    n = (MAX_SECONDS + 60) * 4000
    path.write_bytes(make_corpus.wav_bytes(b"", rate=4000, bits=8, data_size=n))
    with open(path, "r+b") as f:
        f.truncate(44 + n)
    return path


def _make(case: str, tmp: Path) -> Path:
    """The input of one refusal row."""
    rng = np.random.default_rng(1)
    sr = 22050
    if case == "missing":
        return tmp / "nope.flac"
    if case == "folder":
        (tmp / "album.wav").mkdir()
        return tmp / "album.wav"
    if case == "pipe":
        if not hasattr(os, "mkfifo"):
            pytest.skip("no named pipes here")
        os.mkfifo(tmp / "stream.wav")
        return tmp / "stream.wav"
    if case == "silence":
        return write_wav(tmp / "silence.wav", np.zeros(10 * sr), sr)
    if case == "near-silence":  # noise 100 dB below full scale, in a float file
        return write_wav(tmp / "hiss.wav", 1e-5 * rng.standard_normal(10 * sr), sr, "FLOAT")
    if case == "dc-offset-only":
        return write_wav(tmp / "dc.wav", np.full(10 * sr, 0.5), sr)
    if case == "white-noise":
        return write_wav(tmp / "noise.wav", 0.3 * rng.standard_normal(10 * sr), sr)
    if case == "steady-tone":
        return write_wav(tmp / "tone.wav", 0.3 * np.sin(2 * np.pi * 440 * np.arange(10 * sr) / sr), sr)
    if case == "45-ms-clip":  # 2 analysis frames: the onset envelope's first value fell outside it
        t = np.arange(1000) / sr
        return write_wav(tmp / "blip.wav", 0.5 * np.sin(2 * np.pi * 1000 * t) * np.exp(-t * 50), sr)
    if case == "3-second-clip":
        return write_wav(tmp / "jingle.wav", drums(3.0)[0], sr)
    if case == "all-nan-float":
        return write_wav(tmp / "nan.wav", np.full(10 * sr, np.nan), sr, "FLOAT")
    if case == "over-2-hours":
        return _sparse_long_wav(tmp / "marathon.wav")
    return CORPUS / case


REFUSED = [
    # id (a corpus file name or a generated case), words the message must hold
    ("empty.wav", ["is empty (0 bytes)"]),
    ("missing", ["file not found"]),
    ("folder", ["is a folder"]),
    ("pipe", ["not a regular file"]),
    ("text.wav", ["cannot be decoded", "contains text"]),
    ("wav_header_then_garbage.wav", ["no beat", "noise"]),
    ("flac_header_then_garbage.flac", ["looks like a FLAC file", "damaged"]),
    ("ogg_header_then_garbage.ogg", ["looks like an Ogg file", "damaged"]),
    ("flac_truncated_in_header.flac", ["looks like a FLAC file", "cut short"]),
    ("ogg_truncated_in_header.ogg", ["looks like an Ogg file", "cut short"]),
    ("wav_zero_channels.wav", ["WAV", "0 channels"]),
    ("wav_65535_channels.wav", ["WAV", "65535 channels"]),
    ("wav_zero_rate.wav", ["WAV", "sample rate of 0 Hz"]),
    ("wav_rate_1hz.wav", ["sample rate of 1 Hz", "4000-768000 Hz"]),
    ("wav_zero_bits.wav", ["WAV", "0 bits per sample"]),
    ("wav_unknown_encoding.wav", ["encoding", "0x1234"]),
    ("silence", ["is silent", "no beat"]),
    ("near-silence", ["almost silent", "dB below full scale"]),
    ("dc-offset-only", ["no beat", "steady tone"]),
    ("white-noise", ["no beat", "noise"]),
    ("steady-tone", ["no beat", "steady tone"]),
    ("3-second-clip", ["is too short", "two bars", "3.0 s"]),
    ("45-ms-clip", ["is too short", "two bars", "0.0 s"]),
    ("all-nan-float", ["NaN or infinite"]),
    ("over-2-hours", ["is too long (121 minutes)", "up to 120 minutes"]),
]


@pytest.mark.parametrize("case,words", REFUSED, ids=[c[0] for c in REFUSED])
def test_refused(tmp_path, capsys, case, words):
    path = _make(case, tmp_path)
    before = path.read_bytes() if path.is_file() else None
    assert_refused(path, words, capsys)
    if before is not None:
        assert path.read_bytes() == before  # reading never writes


def test_damaged_flac_without_ffmpeg_names_where_decoding_stopped(capsys, monkeypatch):
    # libsndfile stops in the cut-off FLAC; without ffmpeg to decode the rest, say where
    monkeypatch.setenv("PATH", "")
    msg = assert_refused(CORPUS / "flac_truncated.flac", ["is damaged", "re-download"], capsys)
    assert "decoding stopped at " in msg and " s of 12.0 s" in msg


def test_too_long_compressed_song_stops_while_decoding(tmp_path, capsys, monkeypatch):
    # a FLAC's header length can lie, so the limit is enforced on the samples decoded
    # (here with the limit lowered to 2 minutes, on a 125-second song)
    from engine.music import audio

    monkeypatch.setattr(audio, "MAX_SECONDS", 120)
    path = write_wav(tmp_path / "long.flac", make_corpus.clicks(125.0), 8000, fmt="FLAC")
    assert_refused(path, ["is too long (more than 2 minutes)", "up to 2 minutes"], capsys)


def test_out_of_memory_is_a_refusal(tmp_path, capsys, monkeypatch):
    # simulated (a real one needs a song longer than this machine's memory): the
    # analysis and the playback decode each turn MemoryError into one line
    from engine.music import audio

    path = write_wav(tmp_path / "big.wav", drums(10.0)[0], 22050)

    def no_memory(*a, **k):
        raise MemoryError

    monkeypatch.setattr(audio._Accumulator, "finish", no_memory)
    assert_refused(path, ["too large to analyse in this computer's memory"], capsys)
    monkeypatch.undo()
    song = Song.load(path, cache_dir=False)
    monkeypatch.setattr(audio, "_sf_full", no_memory)
    with pytest.raises(InputError, match="too large to hold in this computer's memory for playback"):
        song.audio()


def _drop_file_read_override() -> None:
    """In the child (as root): drop CAP_DAC_OVERRIDE and CAP_DAC_READ_SEARCH from the
    bounding set, so that after exec file permissions apply to it as to anyone."""
    libc = ctypes.CDLL(None, use_errno=True)
    PR_CAPBSET_DROP = 24
    for cap in (1, 2):
        if libc.prctl(PR_CAPBSET_DROP, cap, 0, 0, 0) != 0:
            os._exit(97)


def test_unreadable_file(tmp_path, capsys):
    path = write_wav(tmp_path / "locked.wav", drums(10.0)[0], 22050)
    os.chmod(path, 0)
    try:
        if os.geteuid() != 0:
            assert_refused(path, ["cannot be read", "permission denied"], capsys)
            return
        # root reads anything: run the command line in a child that may not
        child = subprocess.run([sys.executable, "-m", "engine", "song", "analyze", str(path), "--no-cache"],
                               cwd=REPO, capture_output=True, text=True, preexec_fn=_drop_file_read_override,
                               timeout=120)
        if child.returncode == 97:
            pytest.skip("running as root and cannot drop the file-permission override (no CAP_SETPCAP)")
        assert child.returncode == 1, child.stderr
        assert child.stdout == ""
        assert child.stderr == f"furitsuke: {path}: cannot be read: permission denied (check the file's permissions)\n"
    finally:
        os.chmod(path, 0o644)


# ----------------------------------------------------------------------------- read anyway (documented results)


@pytest.mark.parametrize("content,name", [("WAV", "song.mp3"), ("WAV", "song.flac"), ("FLAC", "song.wav"),
                                          ("OGG", "song.mp3")],
                         ids=["wav-named-mp3", "wav-named-flac", "flac-named-wav", "ogg-named-mp3"])
def test_wrong_extension_is_read_by_content(tmp_path, content, name):
    y, truth = drums(12.0)
    path = write_wav(tmp_path / name, y, 22050, {"WAV": "PCM_16", "FLAC": "PCM_16", "OGG": "VORBIS"}[content], content)
    song = Song.load(path, cache_dir=False)
    assert_valid(song)
    assert beats_found(song, truth) >= 0.95
    samples, sr = song.audio()
    assert sr == 22050 and abs(len(samples) / sr - song.duration) < 0.05


def _corpus_truth(seconds: float) -> np.ndarray:
    return np.arange(make_corpus.FIRST_BEAT, seconds - 0.1, 60.0 / make_corpus.BPM)


def _mp3_readable() -> bool:
    return "MP3" in sf.available_formats() and (CORPUS / "mp3_truncated.mp3").exists()


CUT_SHORT = [
    # corpus file, (shortest, longest) duration expected, what the header claims (s)
    pytest.param("wav_data_chunk_too_long.wav", (7.99, 8.01), id="wav-data-chunk-claims-2GB"),
    pytest.param("ogg_truncated.ogg", (12.0, 18.0), id="ogg-cut-at-60-percent"),
    pytest.param("flac_truncated.flac", (6.0, 8.0), id="flac-cut-at-60-percent",
                 marks=pytest.mark.skipif(not HAVE_FFMPEG, reason="ffmpeg decodes past where libsndfile stops")),
    pytest.param("mp3_truncated.mp3", (5.0, 6.5), id="mp3-cut-in-half",
                 marks=pytest.mark.skipif(not _mp3_readable(), reason="libsndfile here reads no MP3")),
]


@pytest.mark.parametrize("name,span", CUT_SHORT)
def test_cut_short_file_is_analysed_to_where_its_data_ends(name, span):
    song = Song.load(CORPUS / name, cache_dir=False)
    assert_valid(song)
    assert span[0] <= song.duration <= span[1], song.duration
    assert beats_found(song, _corpus_truth(song.duration)) >= 0.9
    samples, sr = song.audio()  # playback decodes the same audio (not what the header claims)
    assert np.all(np.isfinite(samples)) and abs(len(samples) / sr - song.duration) < 0.05


def _odd(case: str, y: np.ndarray, path: Path) -> Path:
    sr = 22050
    if case == "dc-offset-under-drums":
        return write_wav(path, 0.5 * y + 0.4, sr)
    if case == "extreme-clipping":
        return write_wav(path, np.clip(100 * y, -1, 1), sr)
    if case == "nan-inf-samples":
        y = y.copy()
        y[1000:1100] = np.nan
        y[50000:50010] = np.inf
        y[90000] = -np.inf
        return write_wav(path, y, sr, "FLOAT")
    if case == "float-1e30":  # float32 power of these overflowed to inf (no beat found)
        return write_wav(path, 1e30 * y, sr, "FLOAT")
    if case in ("96khz-6ch-pcm24", "8khz-mono-float"):
        sr, channels, subtype = (96000, 6, "PCM_24") if case.startswith("96") else (8000, 1, "FLOAT")
        y = render(beat_times(120, 120, 12.0, 0.25), 12.0, "drums", sr=sr)
        return write_wav(path, np.stack([y * (1 - 0.1 * c) for c in range(channels)], axis=1), sr, subtype)
    subtype = {"pcm-24bit": "PCM_24", "float32": "FLOAT", "float64": "DOUBLE", "pcm-8bit": "PCM_U8"}[case]
    return write_wav(path, y, sr, subtype)


@pytest.mark.parametrize("case", ["dc-offset-under-drums", "extreme-clipping", "nan-inf-samples", "float-1e30",
                                  "pcm-24bit", "float32", "float64", "pcm-8bit", "96khz-6ch-pcm24", "8khz-mono-float"])
def test_odd_signal_analyses(tmp_path, case):
    y, truth = drums(12.0)
    song = Song.load(_odd(case, y, tmp_path / f"{case}.wav"), cache_dir=False)
    assert_valid(song)
    if case in ("extreme-clipping", "float-1e30"):
        # flattened dynamics: the off-beat hi-hats are as loud as the kick, so the beats may
        # land on the off-beats (same tempo; the first-downbeat override moves the grid back)
        assert max(beats_found(song, truth), beats_found(song, truth + 0.25)) >= 0.9
    else:
        assert beats_found(song, truth) >= 0.95
    assert song.tempo == pytest.approx(120, rel=0.03)
    samples, _ = song.audio()
    assert np.all(np.isfinite(samples))  # NaN/Inf never reach the sound card


# ----------------------------------------------------------------------------- a 30-minute song

_LONG_CHILD = textwrap.dedent("""
    import json, sys, time
    sys.path.insert(0, {repo!r})
    import soundfile, soxr  # imports first: their memory is not the analysis's
    from engine.music.song import Song

    def peak_kb():  # VmHWM: this process's peak resident set (ru_maxrss survives exec)
        with open("/proc/self/status") as f:
            return next(int(l.split()[1]) for l in f if l.startswith("VmHWM:"))

    base = peak_kb()
    t = time.perf_counter()
    s = Song.load({path!r}, cache_dir=False)
    print(json.dumps({{"base_kb": base, "peak_kb": peak_kb(), "seconds": time.perf_counter() - t,
                       "duration": s.duration, "bars": len(s.bars), "tempo": s.tempo,
                       "sorted": bool((s.beats[1:] > s.beats[:-1]).all()), "last_beat": float(s.beats[-1])}}))
""")


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads the peak memory from /proc")
def test_thirty_minute_song_streams_in_bounded_memory(tmp_path):
    sr, minutes = 44100, 30
    path = tmp_path / "thirty_minutes.wav"
    beat = int(round(sr * 60 / 125))  # 125 BPM click track, stereo 16-bit (318 MB)
    t = np.arange(int(0.03 * sr)) / sr
    block = np.zeros((beat * 64, 2), np.float32)
    for k in range(64):
        block[k * beat:k * beat + len(t), :] = (0.5 if k % 4 == 0 else 0.3) * (np.sin(2 * np.pi * 1000 * t) * np.exp(-t * 150))[:, None]
    total = minutes * 60 * sr
    try:
        with sf.SoundFile(str(path), "w", sr, 2, subtype="PCM_16") as f:
            for start in range(0, total, len(block)):
                f.write(block[:min(len(block), total - start)])
        child = subprocess.run([sys.executable, "-c", _LONG_CHILD.format(repo=str(REPO), path=str(path))],
                               capture_output=True, text=True, timeout=600)
        assert child.returncode == 0, child.stderr[-2000:]
        r = json.loads(child.stdout.strip().splitlines()[-1])
    finally:
        path.unlink(missing_ok=True)  # pytest keeps old tmp folders; do not leave 318 MB in them
    raw_mb = total * 2 * 4 / 2**20  # the decoded float32 samples, were they ever held at once
    grew_mb = (r["peak_kb"] - r["base_kb"]) / 1024
    print(f"30-minute song: {r['seconds']:.1f} s to analyse, peak RSS {r['peak_kb'] / 1024:.0f} MB "
          f"({r['base_kb'] / 1024:.0f} MB after imports, +{grew_mb:.0f} MB for the analysis; "
          f"the raw samples would be {raw_mb:.0f} MB)")
    assert r["duration"] == pytest.approx(minutes * 60, abs=0.01)
    assert r["tempo"] == pytest.approx(125, rel=0.01) and r["sorted"]
    assert r["bars"] == pytest.approx(minutes * 125 / 4, rel=0.02)
    assert r["last_beat"] > minutes * 60 - 5
    assert grew_mb < raw_mb / 2


# ----------------------------------------------------------------------------- the song cache


class _Trap:
    """Unpickling this makes a folder: proof that a pickle was loaded."""

    def __init__(self, where):
        self.where = str(where)

    def __reduce__(self):
        return (os.mkdir, (self.where,))


@pytest.fixture(scope="module")
def cached(tmp_path_factory):
    """A short song, its good analysis, and its cache entry's arrays."""
    d = tmp_path_factory.mktemp("cache")
    path = write_wav(d / "s.wav", drums(10.0)[0], 22050)
    cache = d / "cache"
    good = Song.load(path, cache_dir=cache)
    entry = next((cache / "songs").glob("*.npz"))
    with np.load(entry, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    return path, cache, entry, entry.read_bytes(), arrays, good.to_json()


def _npz(arrays, compressed=False, **changes) -> bytes:
    a = {**arrays, **changes}
    a = {k: v for k, v in a.items() if v is not None}
    buf = io.BytesIO()
    (np.savez_compressed if compressed else np.savez)(buf, **a)
    return buf.getvalue()


def _meta(arrays, **changes) -> np.ndarray:
    meta = json.loads(arrays["meta"].tobytes().decode())
    meta.update(changes)
    return np.frombuffer(json.dumps(meta).encode(), np.uint8)


def _foreign(case, arrays, trap):
    """The bytes of one foreign or damaged cache entry."""
    a = arrays
    if case == "bare-npy-array":
        buf = io.BytesIO()
        np.save(buf, a["onset"])
        return buf.getvalue()
    if case == "pickle-file":
        return pickle.dumps(_Trap(trap))
    if case == "pickle-inside":  # an object array: np.savez pickles it
        return _npz(a, onset=np.array([_Trap(trap)], dtype=object))
    if case == "onset-wrong-length":
        return _npz(a, onset=a["onset"][:10])
    if case == "chroma-wrong-shape":
        return _npz(a, chroma=a["chroma"][:, :11])
    if case == "onset-float64":
        return _npz(a, onset=a["onset"].astype(np.float64))
    if case == "hop-sumsq-int":
        return _npz(a, hop_sumsq=a["hop_sumsq"].astype(np.int64))
    if case == "nan-in-onset":
        return _npz(a, onset=np.where(np.arange(len(a["onset"])) == 5, np.nan, a["onset"]).astype(np.float32))
    if case == "beats-unsorted":
        return _npz(a, beats=a["beats"][::-1].copy())
    if case == "beats-beyond-the-end":
        return _npz(a, beats=np.r_[a["beats"], 1e9])
    if case == "waveform-level-missing":
        return _npz(a, env_max_2=None)
    if case == "meta-not-a-dict":
        return _npz(a, meta=np.frombuffer(b"[1, 2, 3]", np.uint8))
    if case == "meta-not-utf8":
        return _npz(a, meta=np.frombuffer(b"\xff\xfe{", np.uint8))
    if case == "meta-negative-duration":
        return _npz(a, meta=_meta(a, duration=-3.0))
    if case == "meta-absurd-sample-rate":
        return _npz(a, meta=_meta(a, sample_rate=0))
    if case == "another-songs-entry":
        return _npz(a, meta=_meta(a, sha256="0" * 64))
    if case == "oversized-member":  # 40 MB of zeros, compressed to 40 KB: never read
        return _npz(a, compressed=True, junk=np.zeros(10_000_000, np.float32))
    raise AssertionError(case)


FOREIGN = ["bare-npy-array", "pickle-file", "pickle-inside", "onset-wrong-length", "chroma-wrong-shape",
           "onset-float64", "hop-sumsq-int", "nan-in-onset", "beats-unsorted", "beats-beyond-the-end",
           "waveform-level-missing", "meta-not-a-dict", "meta-not-utf8", "meta-negative-duration",
           "meta-absurd-sample-rate", "another-songs-entry", "oversized-member"]


@pytest.mark.parametrize("case", FOREIGN)
def test_foreign_cache_entry_is_recomputed(cached, tmp_path, monkeypatch, case):
    path, cache, entry, good_bytes, arrays, good = cached
    trap = tmp_path / "unpickled"
    entry.write_bytes(_foreign(case, arrays, trap))
    calls = []
    real = song_analysis.analyse
    monkeypatch.setattr(song_analysis, "analyse", lambda *a, **k: calls.append(1) or real(*a, **k))
    again = Song.load(path, cache_dir=cache)
    assert not trap.exists(), "a pickle in the cache was loaded"
    assert again.to_json() == good and len(calls) == 1
    with np.load(entry, allow_pickle=False) as z:  # overwritten with a good entry
        assert json.loads(z["meta"].tobytes().decode())["sha256"] == again.sha256


def test_the_pickle_trap_would_spring(tmp_path):
    # the cache test above could not fail if unpickling _Trap did nothing
    pickle.loads(pickle.dumps(_Trap(tmp_path / "sprung")))
    assert (tmp_path / "sprung").is_dir()


def test_cache_entry_that_is_a_folder(cached, tmp_path):
    path, _, entry, _, _, good = cached
    cache = tmp_path / "c"
    (cache / "songs" / entry.name).mkdir(parents=True)
    assert Song.load(path, cache_dir=cache).to_json() == good


@settings(max_examples=_examples(30))
@given(data=st.data())
def test_fuzz_cache_entry_bytes(cached, data):
    """Byte flips and truncation anywhere in a cache entry: the song loads exactly as
    analysed (the zip's CRCs catch changed array bytes), nothing else escapes."""
    path, cache, entry, good_bytes, _, good = cached
    b = bytearray(good_bytes)
    for _ in range(data.draw(st.integers(1, 4), label="flips")):
        i = data.draw(st.integers(0, len(b) - 1), label="offset")
        b[i] ^= data.draw(st.integers(1, 255), label="xor")
    cut = data.draw(st.one_of(st.none(), st.integers(0, len(b))), label="truncate at")
    entry.write_bytes(bytes(b[:cut] if cut is not None else b))
    assert Song.load(path, cache_dir=cache).to_json() == good


# ----------------------------------------------------------------------------- fuzzing the decoders


@pytest.fixture(scope="module")
def fuzz_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


SEED_Y = make_corpus.clicks(6.0)  # 12 beats: analyses (3 bars)
SEED_WAV = make_corpus.wav_bytes(make_corpus.pcm16(SEED_Y))
SEED_FLAC = make_corpus.encoded(SEED_Y, "FLAC")

# (offset, struct format) of the canonical 44-byte header's fields
WAV_FIELDS = {"riff_size": (4, "<I"), "format_tag": (20, "<H"), "channels": (22, "<H"), "sample_rate": (24, "<I"),
              "byte_rate": (28, "<I"), "block_align": (32, "<H"), "bits": (34, "<H"), "data_size": (40, "<I")}
INTERESTING = [0, 1, 2, 3, 4, 6, 7, 8, 12, 16, 24, 32, 64, 255, 256, 4000, 8000, 44100, 65535, 2**31 - 1, 2**32 - 1]


def _load_or_refuse(path: Path) -> None:
    """The one property: a valid Song, or InputError naming the file in one line."""
    try:
        song = Song.load(path, cache_dir=False)
    except InputError as err:
        msg = str(err)
        assert msg.startswith(f"{path}: ") and "\n" not in msg, msg
        return
    assert_valid(song)
    samples, sr = song.audio()
    assert samples.ndim == 2 and samples.shape[1] == song.channels and sr == song.sample_rate
    assert np.all(np.isfinite(samples))


def _field_value(fmt):
    bits = 8 * struct.calcsize(fmt)
    return st.one_of(st.sampled_from([v for v in INTERESTING if v < 2**bits]), st.integers(0, 2**bits - 1))


@settings(max_examples=_examples(40))
@given(data=st.data())
def test_fuzz_wav_header_fields(fuzz_dir, data):
    b = bytearray(SEED_WAV)
    for name in data.draw(st.lists(st.sampled_from(sorted(WAV_FIELDS)), min_size=1, max_size=3, unique=True), label="fields"):
        off, fmt = WAV_FIELDS[name]
        struct.pack_into(fmt, b, off, data.draw(_field_value(fmt), label=name))
    path = fuzz_dir / "header.wav"
    path.write_bytes(bytes(b))
    _load_or_refuse(path)


def _flips_and_cut(data, seed: bytes, head: int) -> bytes:
    b = bytearray(seed)
    for _ in range(data.draw(st.integers(0, 8), label="flips")):
        # half the flips in the header, where they do the most harm
        hi = head if data.draw(st.booleans(), label="in header") else len(b) - 1
        i = data.draw(st.integers(0, hi), label="offset")
        b[i] ^= data.draw(st.integers(1, 255), label="xor")
    cut = data.draw(st.one_of(st.none(), st.integers(0, len(b))), label="truncate at")
    return bytes(b[:cut] if cut is not None else b)


@settings(max_examples=_examples(30))
@given(data=st.data())
def test_fuzz_wav_bytes(fuzz_dir, data):
    path = fuzz_dir / "bytes.wav"
    path.write_bytes(_flips_and_cut(data, SEED_WAV, 44))
    _load_or_refuse(path)


def _streaminfo(seed: bytes, **fields) -> bytes:
    """The FLAC with STREAMINFO fields overwritten (sample_rate 20 bits, channels 1-8, bits 1-32, total 36 bits)."""
    b = bytearray(seed)
    off = 8 + 10  # "fLaC", the block header, min/max block size and frame size
    v = int.from_bytes(b[off:off + 8], "big")
    sr, ch, bps, total = v >> 44 & 0xFFFFF, (v >> 41 & 7) + 1, (v >> 36 & 31) + 1, v & (2**36 - 1)
    sr, ch, bps, total = (fields.get(k, d) for k, d in (("sample_rate", sr), ("channels", ch), ("bits", bps), ("total", total)))
    b[off:off + 8] = (sr << 44 | (ch - 1) << 41 | (bps - 1) << 36 | total).to_bytes(8, "big")
    if "block_sizes" in fields:
        b[8:12] = fields["block_sizes"].to_bytes(4, "big")
    return bytes(b)


@settings(max_examples=_examples(25))  # damaged FLAC goes through ffprobe and ffmpeg: ~0.2-0.5 s an example
@given(fields=st.fixed_dictionaries({}, optional={
    "sample_rate": st.one_of(st.sampled_from([0, 1, 100, 3999, 4000, 8000, 96000, 655350, 2**20 - 1]), st.integers(0, 2**20 - 1)),
    "channels": st.integers(1, 8),
    "bits": st.sampled_from([1, 4, 8, 12, 16, 20, 24, 32]),
    "total": st.one_of(st.sampled_from([0, 1, 1000, 2**36 - 1]), st.integers(0, 2**36 - 1)),
    "block_sizes": st.integers(0, 2**32 - 1),
}).filter(bool))
def test_fuzz_flac_header_fields(fuzz_dir, fields):
    path = fuzz_dir / "header.flac"
    path.write_bytes(_streaminfo(SEED_FLAC, **fields))
    _load_or_refuse(path)


@settings(max_examples=_examples(25))
@given(data=st.data())
def test_fuzz_flac_bytes(fuzz_dir, data):
    path = fuzz_dir / "bytes.flac"
    path.write_bytes(_flips_and_cut(data, SEED_FLAC, 42))
    _load_or_refuse(path)


def test_fuzz_seeds_analyse(fuzz_dir):
    # the fuzzers start from files that analyse, so they also reach the beat tracker
    for name, seed in (("seed.wav", SEED_WAV), ("seed.flac", SEED_FLAC)):
        (fuzz_dir / name).write_bytes(seed)
        assert_valid(Song.load(fuzz_dir / name, cache_dir=False))


# ----------------------------------------------------------------------------- corpus, entry point


def test_corpus_is_what_make_corpus_writes(tmp_path):
    written = {p.name: p for p in make_corpus.write(tmp_path)}
    committed = {p.name for p in CORPUS.iterdir() if p.is_file() and p.suffix != ".py" and not p.name.startswith(".")}
    assert set(written) == committed
    for name, p in written.items():
        data = p.read_bytes()
        assert len(data) < 50_000
        if name not in make_corpus.ENCODED:  # built byte by byte: identical
            assert data == (CORPUS / name).read_bytes(), name
        else:  # encoder output: the same kind of file, cut the same way
            assert data[:4] == (CORPUS / name).read_bytes()[:4], name


@pytest.mark.parametrize("case", ["missing", "flac_header_then_garbage.flac"])
def test_entry_point_prints_one_line(tmp_path, case):
    path = _make(case, tmp_path)
    child = subprocess.run([sys.executable, "-m", "engine", "song", "analyze", str(path)],
                           cwd=REPO, capture_output=True, text=True, timeout=120)
    assert child.returncode == 1 and child.stdout == ""
    lines = child.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"furitsuke: {path}: ") and "Traceback" not in child.stderr


def _damaged_mp3(tmp_path, seconds=24.0):
    """An MP3 of clicks at 120 BPM with bursts of garbage through it (libmpg123 "resyncs" at each)."""
    sr = 22050
    t = np.arange(int(seconds * sr)) / sr
    y = (0.05 * np.sin(2 * np.pi * 220 * t)).astype(np.float32)
    for b in np.arange(0.0, seconds, 0.5):
        i = int(b * sr)
        y[i:i + 400] += np.hanning(400).astype(np.float32) * 0.8
    good = tmp_path / "good.mp3"
    sf.write(str(good), y, sr, format="MP3")
    data = bytearray(good.read_bytes())
    rng = np.random.default_rng(1)
    for i in range(len(data) // 6, len(data), 3000):
        data[i:i + 200] = rng.integers(0, 256, 200, dtype=np.uint8).tobytes()
    bad = tmp_path / "damaged.mp3"
    bad.write_bytes(bytes(data))
    return bad, seconds


def test_a_damaged_mp3_is_analysed_without_the_decoders_notes(tmp_path):
    """libmpg123 printed "Note: Illegal Audio-MPEG-Header ..." lines on fd 2 (below Python) and then stopped
    where the damage began, without an error, so the song came out "too short". Now fd 2 carries none of its
    notes, and ffmpeg decodes past the damage."""
    if "MP3" not in sf.available_formats():
        pytest.skip("this libsndfile writes no MP3")
    path, seconds = _damaged_mp3(tmp_path)
    child = subprocess.run([sys.executable, "-m", "engine", "song", "analyze", str(path)],
                           cwd=REPO, capture_output=True, text=True, timeout=300)
    assert "Note:" not in child.stderr and "mpg123" not in child.stderr and "Illegal" not in child.stderr, child.stderr
    if shutil.which("ffmpeg") is None:
        pytest.skip("no ffmpeg: the damaged part cannot be decoded past (the notes are still silenced)")
    assert child.returncode == 0 and child.stderr == "", child.stderr
    duration = float(child.stdout.split("duration")[1].split()[0])
    assert duration > 0.8 * seconds, child.stdout


def test_other_writes_to_fd2_pass_while_the_decoder_is_quiet():
    from engine.music.quiet import decoder_chatter, decoder_quiet

    assert decoder_chatter(b"Note: Illegal Audio-MPEG-Header 0x0a15222b at offset 26039.\n")
    assert decoder_chatter(b"[src/libmpg123/id3.c:INT123_parse_new_id3():934] warning: ID3v2: ...\n")
    assert not decoder_chatter(b"furitsuke: song.mp3: cannot be decoded\n")
    r, w = os.pipe()
    saved = os.dup(2)
    os.dup2(w, 2)
    try:
        with decoder_quiet():
            os.write(2, b"Note: Trying to resync...\n")
            os.write(2, b"a message of our own\n")
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(w)
    assert os.read(r, 1000) == b"a message of our own\n"
    os.close(r)
