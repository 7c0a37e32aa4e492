"""The numpy beat tracker (engine.music.beat_dp) against librosa's own, which stays a
test-only reference, and the song analysis without librosa or numba (issue 27 item 1)."""
from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import mir_eval
import numpy as np
import pytest
import soundfile as sf

from engine.music import beat_tracking
from engine.music.audio import HOP, SR, stream_features
from engine.music.beat_dp import beat_frames

librosa = pytest.importorskip("librosa")  # the reference; installed with the project's packages

FRAME_RATE = SR / HOP
REPO = Path(__file__).resolve().parents[1]


def librosas(onset, bpm, trim=True) -> np.ndarray:
    _, frames = librosa.beat.beat_track(onset_envelope=onset, sr=SR, hop_length=HOP, bpm=bpm,
                                        units="frames", trim=trim)
    return np.asarray(frames)


def pulses(bpm_start: float, bpm_end: float, seconds: float, seed: int, jitter: float = 0.0) -> np.ndarray:
    """An onset envelope (float32, like the analysis's): decaying pulses on a tempo ramp,
    with a weaker off-beat, noise and, with ``jitter``, beats off the grid by up to that (s)."""
    rng = np.random.default_rng(seed)
    T = int(seconds * FRAME_RATE)
    t, beats = 0.7, []
    while t < seconds - 0.5:
        beats.append(t + jitter * rng.uniform(-1, 1))
        t += 60.0 / (bpm_start + (bpm_end - bpm_start) * t / seconds)
    env = 0.3 * rng.random(T) ** 3
    for k, b in enumerate(beats):
        i = int(b * FRAME_RATE)
        env[i:i + 6] += (1.0 if k % 2 == 0 else 0.7) * np.exp(-np.arange(len(env[i:i + 6])))
        m = int((b + 30.0 / bpm_start) * FRAME_RATE)
        if m < T:
            env[m] += 0.35
    return env.astype(np.float32)


@pytest.mark.parametrize("seed", range(4))
def test_a_constant_tempo_gives_librosas_beats(seed):
    onset = pulses(100 + 20 * seed, 100 + 20 * seed, 40.0, seed, jitter=0.02)
    for bpm in (100.0 + 20 * seed, 97.0, 180.0):
        np.testing.assert_array_equal(beat_frames(onset, bpm, FRAME_RATE), librosas(onset, bpm))


@pytest.mark.parametrize("seed", range(4))
def test_a_tempo_curve_gives_librosas_beats(seed):
    """One tempo a frame (the tracker follows a drift): the per-frame windows and predecessors."""
    onset = pulses(90, 150, 45.0, seed, jitter=0.015)
    frames = np.arange(len(onset))
    curve = np.interp(frames, [0, len(onset) - 1], [90.0, 150.0]) * (1 + 0.05 * np.sin(seed + frames / 200))
    np.testing.assert_array_equal(beat_frames(onset, curve, FRAME_RATE), librosas(onset, curve))
    rough = 60 + 140 * np.random.default_rng(seed).random(len(onset))  # a tempo jumping every frame
    np.testing.assert_array_equal(beat_frames(onset, rough, FRAME_RATE), librosas(onset, rough))


def test_untrimmed_noise_and_float64_give_librosas_beats():
    rng = np.random.default_rng(7)
    for onset in (rng.random(3000).astype(np.float32) ** 4, rng.random(2000) ** 2):
        for trim in (True, False):
            np.testing.assert_array_equal(beat_frames(onset, 128.0, FRAME_RATE, trim=trim),
                                          librosas(onset, 128.0, trim=trim))


def test_quiet_start_and_end_are_trimmed_as_librosa_does():
    onset = pulses(120, 120, 30.0, 3)
    onset[:300] *= 0.001  # a near-silent intro: no predecessor until the onsets reach 1 % of the peak
    onset[-200:] = 0.0
    got = beat_frames(onset, 120.0, FRAME_RATE)
    np.testing.assert_array_equal(got, librosas(onset, 120.0))
    assert got[0] > 250 and got[-1] < len(onset) - 150
    # untrimmed, the intro's beats are kept only from where the local score first reaches 1 % of its peak
    onset[:300] = 0.0005 * pulses(120, 120, 30.0, 4)[:300] + 1e-6
    got = beat_frames(onset, 120.0, FRAME_RATE, trim=False)
    np.testing.assert_array_equal(got, librosas(onset, 120.0, trim=False))
    assert got[0] > 250


def test_each_step_is_librosas_kernel():
    """The local score, the last beat and the trimming against librosa's own kernels
    (private to librosa 0.11: skipped when they move), on inputs where the steps' details
    decide: the tail of the smoothing, ties of local maxima, weak ends."""
    from engine.music import beat_dp

    kernels = [getattr(librosa.beat, n, None) for n in ("__beat_local_score", "__last_beat", "__trim_beats")]
    if any(k is None for k in kernels):
        pytest.skip("librosa's beat kernels are not where librosa 0.11 has them")
    local_score, last_beat, trim_beats = kernels
    rng = np.random.default_rng(11)
    for _ in range(300):
        T = int(rng.integers(20, 120))
        x = rng.random(T) ** 3
        fpb = np.round(rng.uniform(3, 25, size=int(rng.choice([1, T]))))
        ours = beat_dp._local_score(x, np.broadcast_to(fpb, x.shape))
        np.testing.assert_allclose(ours, local_score(x, fpb), rtol=1e-12, atol=1e-15)
        cum = np.round(rng.random(T) * 4) / 4  # coarse values: plateaus and ties
        assert beat_dp._last_beat(cum) == int(last_beat(cum))
        beats = rng.random(T) < 0.3
        beats[int(rng.integers(T))] = True
        for trim in (True, False):
            np.testing.assert_array_equal(beat_dp._trimmed(x, beats, trim), trim_beats(x, beats, trim))


def test_edge_cases():
    assert beat_frames(np.zeros(500, np.float32), 120.0, FRAME_RATE).size == 0
    with pytest.raises(ValueError):
        beat_frames(np.ones(100, np.float32), 0.0, FRAME_RATE)
    with pytest.raises(ValueError):
        beat_frames(np.ones(100, np.float32), np.full(99, 120.0), FRAME_RATE)


def _librosa_beat_frames(onset, bpm, frame_rate, *, tightness=100.0, trim=True):
    assert frame_rate == FRAME_RATE
    return librosas(onset, bpm, trim=trim)


@pytest.mark.realdata
def test_real_songs_track_the_same_beats_as_with_librosa(music_dir, monkeypatch):
    """Every shared song: the whole tracker (tempo, octave check, tempo curve, the programme,
    edges, refinement) with the port and with librosa: the same beats (F-measure 1 at 70 ms;
    0.99 is the bar) and the same frames from each programme run."""
    songs = sorted(p for p in music_dir.iterdir() if p.suffix.lower() in {".ogg", ".mp3", ".wav", ".flac"})
    assert songs
    for path in songs:
        f = stream_features(path)
        ours, tempo = beat_tracking.track_beats(f.onset, f.onset_low, f.low_energy)
        with monkeypatch.context() as m:
            m.setattr(beat_tracking, "beat_frames", _librosa_beat_frames)
            ref, ref_tempo = beat_tracking.track_beats(f.onset, f.onset_low, f.low_energy)
        assert tempo == ref_tempo, path.name
        assert mir_eval.beat.f_measure(ref, ours, 0.07) >= 0.99, path.name
        np.testing.assert_array_equal(ours, ref, err_msg=path.name)
        curve = beat_tracking._tempo_curve(f.onset, tempo, 0.12)
        np.testing.assert_array_equal(beat_frames(f.onset, curve, FRAME_RATE), librosas(f.onset, curve),
                                      err_msg=path.name)


_CHILD = textwrap.dedent("""
    import json, sys
    sys.path.insert(0, {repo!r})
    from engine.music.song import Song
    s = Song.load({path!r}, cache_dir=False)
    print(json.dumps({{"bars": len(s.bars), "modules": sorted(m for m in sys.modules
                      if m.split(".")[0] in ("librosa", "numba", "scipy"))}}))
""")


def test_a_song_is_analysed_without_importing_librosa_numba_or_scipy(tmp_path):
    """The cause of a 7-38 s first song: librosa's numba kernels compiled in every new process;
    and scipy.fft's import alone was a third of what is left (0.35 s of CPU)."""
    t = np.arange(int(12.0 * 44100)) / 44100
    y = np.zeros_like(t)
    for b in np.arange(0.5, 11.5, 0.5):
        i = int(b * 44100)
        y[i:i + 2000] += np.sin(2 * np.pi * 60 * t[:2000]) * np.exp(-t[:2000] * 30)
    path = tmp_path / "clicks.wav"
    sf.write(path, (0.5 * y).astype(np.float32), 44100)
    out = subprocess.run([sys.executable, "-c", _CHILD.format(repo=str(REPO), path=str(path))],
                         capture_output=True, text=True, timeout=300, check=True)
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["bars"] >= 4
    assert got["modules"] == []


def test_the_song_cache_is_keyed_by_this_code_too(tmp_path, monkeypatch):
    """A song cached by another version of the programme is analysed again."""
    from engine.music import beat_dp, song_analysis

    before = song_analysis._source_digest()
    changed = tmp_path / "beat_dp.py"
    changed.write_text(Path(beat_dp.__file__).read_text() + "\n# another version\n")
    monkeypatch.setattr(beat_dp, "__file__", str(changed))
    assert song_analysis._source_digest() != before
