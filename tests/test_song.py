"""Song analysis on generated signals with a known answer, refusals, cache, overrides,
and every real song in the data folder."""
from __future__ import annotations

import json

import mir_eval
import numpy as np
import pytest
import soundfile as sf

from engine.music import song as song_mod
from engine.music import song_analysis
from engine.music.audio import ENV_BASE, SR, stream_features
from engine.errors import InputError
from engine.music.song import Song
from engine.progress import Progress

# ----------------------------------------------------------------------------- generated signals


def beat_times(bpm_start: float, bpm_end: float, duration: float, start: float) -> np.ndarray:
    """Beats from ``start`` s, the tempo ramping linearly in time from bpm_start to bpm_end."""
    ts = [start]
    while True:
        frac = min(1.0, (ts[-1] - start) / max(duration - start, 1e-9))
        nxt = ts[-1] + 60.0 / (bpm_start + (bpm_end - bpm_start) * frac)
        if nxt > duration - 0.3:
            return np.array(ts)
        ts.append(nxt)


def _kick(amp, sr):
    t = np.arange(int(0.15 * sr)) / sr
    return amp * np.sin(2 * np.pi * np.cumsum(50 + 100 * np.exp(-t * 30)) / sr) * np.exp(-t * 18)


def _noise(amp, length, decay, sr, rng, highpass=False):
    t = np.arange(int(length * sr)) / sr
    n = rng.standard_normal(len(t))
    if highpass:
        n = np.diff(n, prepend=0.0)
    return amp * n * np.exp(-t * decay)


def _click(amp, freq, sr):
    t = np.arange(int(0.03 * sr)) / sr
    return amp * np.sin(2 * np.pi * freq * t) * np.exp(-t * 150)


def render(beats, duration, kind="drums", swing=0.0, pickup=0, sr=SR, seed=0) -> np.ndarray:
    """A drum pattern (kick on 1 loud and 3 soft, snare on 2 and 4, hi-hat on (swung)
    eighths; "drums+bass" adds a bass note on every off-beat) or a click track (high
    loud click on 1). Beat ``pickup`` is the first downbeat."""
    rng = np.random.default_rng(seed)
    y = np.zeros(int(duration * sr) + sr)

    def add(t, s):
        i = int(round(t * sr))
        if 0 <= i < len(y):
            n = min(len(s), len(y) - i)
            y[i:i + n] += s[:n]

    for k, t in enumerate(beats):
        pos = (k - pickup) % 4
        if kind == "clicks":
            add(t, _click(1.0 if pos == 0 else 0.5, 1500 if pos == 0 else 1000, sr))
            continue
        if pos in (0, 2):
            add(t, _kick(1.0 if pos == 0 else 0.6, sr))
        else:
            add(t, _noise(0.3, 0.12, 30, sr, rng))
        add(t, _noise(0.12, 0.04, 120, sr, rng, highpass=True))
        if k + 1 < len(beats):
            off = t + (beats[k + 1] - t) * (0.5 + swing)
            add(off, _noise(0.075, 0.04, 120, sr, rng, highpass=True))
            if kind == "drums+bass":  # a bass note on every off-beat, walking up and down
                tt = np.arange(int(0.2 * sr)) / sr
                add(off, 0.25 * np.sin(2 * np.pi * 55 * 2 ** ((k % 5) / 12) * tt) * np.exp(-tt * 8))
    return (0.5 * y[:int(duration * sr)]).astype(np.float32)


def write(path, y, sr=SR, **kw):
    sf.write(str(path), y, sr, **kw)
    return path


CASES = [
    # id, kind, bpm_start, bpm_end, swing, pickup beats, silence before (s)
    ("drums70", "drums", 70, 70, 0.0, 0, 1.0),
    ("drums96", "drums", 96, 96, 0.0, 0, 0.0),
    ("drums124", "drums", 124, 124, 0.0, 0, 0.5),
    ("drums150", "drums", 150, 150, 0.0, 0, 0.0),
    ("drums180", "drums", 180, 180, 0.0, 0, 0.3),
    ("clicks76", "clicks", 76, 76, 0.0, 0, 0.0),
    ("clicks132", "clicks", 132, 132, 0.0, 0, 0.7),
    ("clicks174", "clicks", 174, 174, 0.0, 0, 0.0),
    ("swing100", "drums", 100, 100, 0.17, 0, 0.0),
    ("swing142", "drums", 142, 142, 0.17, 0, 0.4),
    ("ramp96-128", "drums", 96, 128, 0.0, 0, 0.0),
    ("ramp150-115", "drums", 150, 115, 0.0, 0, 0.0),
    ("ramp-clicks84-116", "clicks", 84, 116, 0.0, 0, 0.0),
    ("pickup1-110", "drums", 110, 110, 0.0, 1, 2.0),
    ("pickup3-88", "drums", 88, 88, 0.0, 3, 1.5),
    ("pickup2-swing120", "drums", 120, 120, 0.2, 2, 3.0),
    ("offbass86", "drums+bass", 86, 86, 0.0, 0, 0.0),
    ("offbass134", "drums+bass", 134, 134, 0.0, 1, 0.5),
]


# What the tracker achieves on CASES (measured 2026-12-24, every case, each tracked beat against
# its nearest true beat): within 7.4 ms, but for a beat on the file's very first sample, 23.5 ms
# late (its onset peak cannot come before the envelope's second frame); the median signed error
# of a case is -1.7..+2.5 ms. The windows keep a margin over that and no more, so that beats a
# few tens of ms off are caught (50 ms late: F-measure 0, median 50 ms).
BEAT_WINDOW = 0.035  # s: 23.5 ms + 11.5 ms
BEAT_BIAS = 0.006  # s: |median signed error| of a case, 2.5 ms + 3.5 ms


@pytest.mark.parametrize("name,kind,b0,b1,swing,pickup,silence", CASES, ids=[c[0] for c in CASES])
def test_known_beats_and_first_downbeat(tmp_path, name, kind, b0, b1, swing, pickup, silence):
    duration = 24.0 if max(b0, b1) >= 100 else 30.0
    truth = beat_times(b0, b1, duration, silence)
    path = write(tmp_path / f"{name}.wav", render(truth, duration, kind, swing, pickup))
    song = Song.load(path, cache_dir=False)
    f = mir_eval.beat.f_measure(truth, song.beats, f_measure_threshold=BEAT_WINDOW)
    assert f >= 0.95, f"{name}: beat F-measure {f:.3f} within {BEAT_WINDOW * 1e3:.0f} ms"
    err = song.beats - truth[np.argmin(np.abs(song.beats[:, None] - truth[None, :]), axis=1)]
    bias = float(np.median(err))
    assert abs(bias) <= BEAT_BIAS, f"{name}: beats {bias * 1e3:+.1f} ms off the truth (median)"
    assert abs(song.bar_beats[0, 0] - truth[pickup]) <= BEAT_WINDOW, \
        f"{name}: first downbeat {song.bar_beats[0, 0]:.3f} s, truth {truth[pickup]:.3f} s"
    assert song.bar_beats[0, 0] >= silence - BEAT_WINDOW  # never in the leading silence
    if b0 == b1:
        assert song.tempo == pytest.approx(b0, rel=0.03)
    else:  # a ramp is followed: the local beat period tracks the true one at both ends
        ibi = np.diff(song.beats)
        assert 60 / np.median(ibi[:6]) == pytest.approx(b0, rel=0.06)
        assert 60 / np.median(ibi[-6:]) == pytest.approx(b1, rel=0.06)
    assert 0.0 <= song.confidence <= 1.0


@pytest.mark.parametrize("pickup", [0, 1, 3])
def test_downbeat_from_chord_changes_over_four_on_the_floor(tmp_path, pickup):
    # a kick of equal strength on every beat: only the chords (one a bar) show the downbeat
    bpm, duration = 124, 24.0
    truth = beat_times(bpm, bpm, duration, 0.0)
    y = np.zeros(int(duration * SR))
    for t in truth:
        k = _kick(0.8, SR)
        i = int(round(t * SR))
        y[i:i + len(k)] += k[:len(y) - i]
    chords = [[220.0, 261.6, 329.6], [174.6, 220.0, 261.6], [261.6, 329.6, 392.0], [196.0, 246.9, 293.7]]
    t = np.arange(len(y)) / SR
    bar_index = np.clip(np.searchsorted(truth, t, side="right") - 1 - pickup, -1, None) // 4
    for c in range(4):
        on = (bar_index % 4 == c) & (bar_index >= 0) | ((bar_index < 0) & (c == 3))
        y += on * sum(0.08 * np.sin(2 * np.pi * f * t) for f in chords[c])
    song = Song.load(write(tmp_path / f"chords{pickup}.wav", (0.5 * y).astype(np.float32)), cache_dir=False)
    assert abs(song.bar_beats[0, 0] - truth[pickup]) <= 0.07


def test_confidence_separates_clear_pulse_from_noise(tmp_path):
    clear = Song.load(write(tmp_path / "clear.wav", render(beat_times(120, 120, 20, 0), 20, "clicks")), cache_dir=False)
    rng = np.random.default_rng(3)
    # sparse random hits: audible events with no steady pulse
    hits = np.sort(rng.uniform(0, 20, 45))
    noisy = Song.load(write(tmp_path / "random.wav", render(hits, 20, "clicks", seed=3)), cache_dir=False)
    assert clear.confidence > 0.8
    assert noisy.confidence < clear.confidence - 0.2


# ----------------------------------------------------------------------------- structure


@pytest.fixture(scope="module")
def click_song(tmp_path_factory):
    """A 120 BPM click track, 1 s of silence first, at 44.1 kHz stereo (as users' files are)."""
    d = tmp_path_factory.mktemp("click")
    truth = beat_times(120, 120, 20.0, 1.0)
    y = render(truth, 20.0, "drums", sr=44100)
    stereo = np.stack([y, 0.5 * y], axis=1)
    path = write(d / "click120.wav", stereo, sr=44100, subtype="PCM_16")
    return Song.load(path, cache_dir=d / "cache"), truth, path


def test_bar_grid_shapes_and_continuity(click_song):
    song, truth, _ = click_song
    bb = song.bar_beats
    assert bb.shape == (len(song.bars), 5)
    assert np.all(np.diff(bb, axis=1) > 0)
    np.testing.assert_allclose(bb[1:, 0], bb[:-1, 4])  # bars tile the song
    assert bb[-1, 4] <= song.duration + 1e-9
    for i, bar in enumerate(song.bars):
        assert bar.index == i and bar.start == bb[i, 0] and bar.end == bb[i, 4]
        np.testing.assert_array_equal(bar.beats, bb[i, :4])
    # every beat of every bar is one of the song's beats
    assert np.all(np.min(np.abs(bb[:, :4].reshape(-1, 1) - song.beats[None, :]), axis=1) < 1e-9)
    assert song.duration == pytest.approx(20.0, abs=1e-3)
    assert song.sample_rate == 44100 and song.channels == 2


def test_bar_at(click_song):
    song, _, _ = click_song
    bb = song.bar_beats
    assert song.bar_at(bb[0, 0] - 0.01) is None and song.bar_at(bb[-1, 4] + 0.01) is None
    assert song.bar_at(bb[0, 0]) == 0 and song.bar_at(bb[3, 0] - 1e-6) == 2 and song.bar_at(bb[3, 0]) == 3
    assert song.bar_at(bb[-1, 4] - 1e-6) == len(song.bars) - 1 == song.n_bars - 1


def test_last_bar_end_extrapolated_and_capped(tmp_path):
    # exactly 3 bars + 1 beat of 120 BPM clicks, then 0.2 s: the 4th bar has no 5th beat
    truth = np.arange(0.0, 6.0, 0.5)  # 12 beats: 3 bars; a 13th beat would be at 6.0
    y = render(truth, 6.2, "clicks")
    song = Song.load(write(tmp_path / "short.wav", y), cache_dir=False)
    assert len(song.bars) == 3
    assert song.bar_beats[-1, 4] == pytest.approx(min(6.0, song.duration), abs=0.03)
    assert song.bar_beats[-1, 4] <= song.duration


def test_intensity_raw_rms_and_rank_norm(tmp_path):
    # 8 bars of 120 BPM: clicks over a sine whose amplitude doubles every two bars
    truth = beat_times(120, 120, 16.3, 0.0)
    y = render(truth, 16.3, "clicks").astype(np.float64)
    t = np.arange(len(y)) / SR
    amp = 0.05 * 2.0 ** np.floor(t / 4.0)
    y = (y + amp * np.sin(2 * np.pi * 220 * t)).astype(np.float32)
    song = Song.load(write(tmp_path / "cresc.wav", y), cache_dir=False)
    assert len(song.bars) == 8
    for bar in song.bars:  # raw RMS equals the RMS of the samples of the bar
        a, b = int(round(bar.start * SR)), int(round(bar.end * SR))
        assert bar.intensity == pytest.approx(np.sqrt(np.mean(y[a:b].astype(np.float64) ** 2)), rel=0.03)
    norm = song.bar_intensity_norm
    assert norm.min() == 0.0 and norm.max() == 1.0
    assert np.all(np.diff(song.bar_intensity[::2]) > 0)  # louder every two bars
    np.testing.assert_allclose(np.sort(norm), np.arange(8) / 7)  # rank normalisation, no ties
    assert [b.intensity_norm for b in song.bars] == list(norm)


def test_waveform_pyramid(click_song):
    song, _, path = click_song
    env = song.envelope
    assert env.sample_rate == SR
    assert env.samples_per_bin == [64, 256, 1024, 4096, 16384]
    n = int(round(song.duration * SR))
    for lv in env.levels:
        mins, maxs = lv
        assert mins.dtype == np.float32 and maxs.dtype == np.float32
        assert len(mins) == pytest.approx(n / lv.samples_per_bin, abs=2)
        assert np.all(mins <= maxs)
    for fine, coarse in zip(env.levels[:-1], env.levels[1:]):
        k = coarse.samples_per_bin // fine.samples_per_bin
        m = len(fine.mins) // k
        np.testing.assert_array_equal(coarse.maxs[:m], fine.maxs[:m * k].reshape(m, k).max(axis=1))
        np.testing.assert_array_equal(coarse.mins[:m], fine.mins[:m * k].reshape(m, k).min(axis=1))
    # the finest level is the min/max of the mono mix resampled to 22050 Hz, bin by bin
    import soxr

    data, sr = sf.read(str(path), dtype="float32", always_2d=True)
    mono = soxr.resample(data.mean(axis=1), sr, SR)
    m = min(len(mono) // 64, len(env.levels[0].maxs)) - 1
    ref_max = mono[:m * 64].reshape(m, 64).max(axis=1)
    np.testing.assert_allclose(env.levels[0].maxs[:m], ref_max, atol=0.01 * float(np.abs(mono).max()))
    # a view picks a level with about one bin per pixel or finer
    times, lo, hi = env.span(2.0, 12.0, 500)
    assert 500 <= len(times) <= 4 * 500 + 2
    assert times[0] >= 2.0 - 1.0 and times[-1] <= 12.0 + 1.0
    assert env.level_for(1e-6) is env.levels[0] and env.level_for(100.0) is env.levels[-1]


def test_audio_returns_the_original(click_song):
    song, _, path = click_song
    samples, sr = song.audio()
    ref, ref_sr = sf.read(str(path), dtype="float32", always_2d=True)
    assert sr == ref_sr == 44100 and samples.dtype == np.float32
    np.testing.assert_array_equal(samples, ref)


@pytest.mark.parametrize("fmt,ext", [("FLAC", "flac"), ("OGG", "ogg"), ("MP3", "mp3")])
def test_compressed_formats(tmp_path, fmt, ext):
    if fmt not in sf.available_formats():
        pytest.skip(f"libsndfile here cannot write {fmt}")
    truth = beat_times(112, 112, 16.0, 0.5)
    y = render(truth, 16.0, "drums", sr=44100)
    path = tmp_path / f"song.{ext}"
    sf.write(str(path), np.stack([y, y], axis=1), 44100, format=fmt)
    song = Song.load(path, cache_dir=False)
    assert mir_eval.beat.f_measure(truth, song.beats, 0.07) >= 0.95
    assert song.duration == pytest.approx(16.0, abs=0.1)  # mp3 adds encoder padding


@pytest.mark.parametrize("sr,channels", [(8000, 1), (48000, 2), (96000, 6)])
def test_any_rate_and_channel_count(tmp_path, sr, channels):
    truth = beat_times(126, 126, 12.0, 0.25)
    y = render(truth, 12.0, "clicks" if sr == 8000 else "drums", sr=sr)
    path = write(tmp_path / f"r{sr}.wav", np.stack([y] * channels, axis=1) if channels > 1 else y, sr=sr)
    song = Song.load(path, cache_dir=False)
    assert mir_eval.beat.f_measure(truth, song.beats, 0.07) >= 0.95
    assert (song.sample_rate, song.channels) == (sr, channels)
    assert song.duration == pytest.approx(12.0, abs=1e-3)


def test_streamed_onset_matches_librosa(tmp_path):
    import librosa

    y = render(beat_times(128, 128, 8.0, 0.2), 8.0, "drums", sr=44100)
    path = write(tmp_path / "x.wav", y, sr=44100)
    feats = stream_features(path)
    ref_y, _ = librosa.load(str(path), sr=SR)
    ref = librosa.onset.onset_strength(y=ref_y, sr=SR)
    assert len(feats.onset) == len(ref)
    np.testing.assert_allclose(feats.onset[3:], ref[3:], rtol=1e-4, atol=1e-4 * ref.max())
    assert len(feats.env_min) == -(-feats.n_samples // ENV_BASE)


# ----------------------------------------------------------------------------- refusals


def _expect_refusal(path, words):
    with pytest.raises(InputError) as err:
        Song.load(path, cache_dir=False)
    msg = str(err.value)
    assert str(path) in msg and "\n" not in msg
    assert any(w in msg for w in words), msg
    return msg


def test_refuses_missing_file(tmp_path):
    _expect_refusal(tmp_path / "nope.wav", ["not found"])


def test_refuses_non_audio(tmp_path):
    p = tmp_path / "notes.mp3"
    p.write_text("these are not the droids you are looking for\n" * 50)
    msg = _expect_refusal(p, ["cannot decode", "decod"])
    assert "does not exist" not in msg  # libsndfile's wording for any unreadable file; this one exists


def test_refuses_empty_files(tmp_path):
    empty = tmp_path / "empty.wav"
    empty.write_bytes(b"")
    _expect_refusal(empty, ["empty"])
    no_frames = write(tmp_path / "noframes.wav", np.zeros(0, np.float32))
    _expect_refusal(no_frames, ["no audio", "empty"])


def test_refuses_silence_and_too_short(tmp_path):
    _expect_refusal(write(tmp_path / "silent.wav", np.zeros(SR * 10, np.float32)), ["silent"])
    short = render(beat_times(120, 120, 3.2, 0.0), 3.2, "clicks")  # 6 beats: one bar
    _expect_refusal(write(tmp_path / "short.wav", short), ["two bars"])


def test_refuses_bad_overrides(click_song):
    song, _, _ = click_song
    with pytest.raises(InputError, match="outside"):
        song.with_grid(first_downbeat=song.duration + 5)
    with pytest.raises(InputError, match="BPM"):
        song.with_grid(bpm=0.5)


# ----------------------------------------------------------------------------- overrides


def test_first_downbeat_override_rephases_the_tracked_beats(click_song):
    song, truth, _ = click_song
    # the user says the bar starts one beat later than the tracker thinks
    target = float(song.beats[np.searchsorted(song.beats, song.bar_beats[0, 0]) + 1]) + 0.01
    moved = song.with_grid(first_downbeat=target)
    assert moved.bar_beats[0, 0] == pytest.approx(target, abs=1e-9)
    np.testing.assert_allclose(moved.bar_beats[1:, 0] - moved.bar_beats[:-1, 0], 2.0, atol=0.05)
    assert moved.settings == {"bpm": None, "first_downbeat": target}
    # the other tracked beats are kept
    others = moved.beats[np.abs(moved.beats - target) > 1e-9]
    assert np.all(np.min(np.abs(others[:, None] - song.beats[None, :]), axis=1) < 1e-9)
    # back to the tracked grid
    back = moved.with_grid()
    np.testing.assert_array_equal(back.bar_beats, song.bar_beats)


def test_intro_without_beats_gets_no_bars_unless_the_user_says(tmp_path):
    # 4 s of a soft pad (no onsets to track), then 120 BPM drums from 4.0 s
    truth = beat_times(120, 120, 20.0, 4.0)
    y = render(truth, 20.0, "drums").astype(np.float64)
    t = np.arange(len(y)) / SR
    y += np.where(t < 4.0, 0.02 * np.sin(2 * np.pi * 330 * t), 0.0)
    song = Song.load(write(tmp_path / "intro.wav", y.astype(np.float32)), cache_dir=False)
    assert song.bar_beats[0, 0] == pytest.approx(4.0, abs=0.07)
    early = song.with_grid(first_downbeat=0.0)
    np.testing.assert_allclose(early.bar_beats[:3, 0], [0.0, 2.0, 4.0], atol=0.05)
    np.testing.assert_allclose(np.diff(early.bar_beats[:2], axis=1), 0.5, atol=0.03)


def test_first_downbeat_before_the_tracked_music_fills_the_beats(tmp_path):
    truth = beat_times(120, 120, 20.0, 4.0)
    song = Song.load(write(tmp_path / "late.wav", render(truth, 20.0, "drums")), cache_dir=False)
    early = song.with_grid(first_downbeat=2.0)
    assert early.bar_beats[0, 0] == 2.0
    np.testing.assert_allclose(early.bar_beats[0], [2.0, 2.5, 3.0, 3.5, 4.0], atol=0.05)
    assert len(early.bars) == len(song.bars) + 1


def test_with_grid_does_not_decode(click_song, monkeypatch):
    song, _, _ = click_song

    def no_decoding(*a, **k):
        raise AssertionError("with_grid decoded the file")

    monkeypatch.setattr(song_mod._audio, "stream_features", no_decoding)
    monkeypatch.setattr(song_mod._audio, "decode_full", no_decoding)
    regrid = song.with_grid(bpm=60, first_downbeat=float(song.beats[3]))
    assert regrid.tempo == 60 and regrid.bar_beats[0, 0] == song.beats[3]


def test_first_downbeat_between_beats_shifts_the_grid(tmp_path):
    truth = beat_times(120, 120, 24.0, 0.0)
    song = Song.load(write(tmp_path / "d120.wav", render(truth, 24.0, "drums")), cache_dir=False)
    # on the off-beat hi-hat: the user hears the beat there
    off = song.with_grid(first_downbeat=float(truth[2] + 0.25))
    assert off.bar_beats[0, 0] == truth[2] + 0.25
    np.testing.assert_allclose(np.diff(off.bar_beats[:4], axis=1), 0.5, atol=0.03)
    np.testing.assert_allclose(off.bar_beats[:, :4].ravel() % 0.5, 0.25, atol=0.03)
    # half tempo: the downbeat picks which of every other beat the grid uses
    for k in (1, 2):
        half = song.with_grid(bpm=60, first_downbeat=float(truth[k]))
        np.testing.assert_allclose(half.bar_beats[:3, 0], truth[k] + np.array([0.0, 4.0, 8.0]), atol=0.03)
        np.testing.assert_allclose(np.diff(half.bar_beats[:-1], axis=1), 1.0, atol=0.04)


def test_bpm_override_retracks_at_that_tempo(tmp_path):
    truth = beat_times(120, 120, 24.0, 0.0)
    path = write(tmp_path / "d120.wav", render(truth, 24.0, "drums"))
    song = Song.load(path, cache_dir=False)
    half = song.with_grid(bpm=60)
    assert half.tempo == 60.0 and half.settings["bpm"] == 60.0
    np.testing.assert_allclose(np.median(np.diff(half.beats)), 1.0, atol=0.03)
    # every re-tracked beat is still on a true beat (the grid follows the music)
    assert np.max(np.min(np.abs(half.beats[:, None] - truth[None, :]), axis=1)) < 0.07
    assert len(half.bars) == pytest.approx(len(song.bars) / 2, abs=1)
    both = song.with_grid(bpm=60, first_downbeat=float(truth[2]))
    assert both.bar_beats[0, 0] == pytest.approx(truth[2])
    # the same overrides through load give the same grid
    again = Song.load(path, bpm=60, first_downbeat=float(truth[2]), cache_dir=False)
    np.testing.assert_array_equal(again.bar_beats, both.bar_beats)


# ----------------------------------------------------------------------------- cache


def test_cache_hit_is_identical_and_skips_analysis(tmp_path, monkeypatch):
    path = write(tmp_path / "s.wav", render(beat_times(100, 100, 15.0, 0.0), 15.0, "drums"))
    calls = []
    real = song_analysis.analyse
    monkeypatch.setattr(song_analysis, "analyse", lambda *a, **k: calls.append(1) or real(*a, **k))
    cache = tmp_path / "cache"
    first = Song.load(path, cache_dir=cache)
    second = Song.load(path, cache_dir=cache)
    assert len(calls) == 1
    assert second.to_json() == first.to_json()
    for a, b in zip(first.envelope.levels, second.envelope.levels):
        np.testing.assert_array_equal(a.mins, b.mins)
        np.testing.assert_array_equal(a.maxs, b.maxs)
    entries = list((cache / "songs").glob("*.npz"))
    assert len(entries) == 1 and not list((cache / "songs").glob(".*"))
    with np.load(entries[0], allow_pickle=False) as z:  # loads without pickle
        assert "onset" in z.files
    # overrides come from the cached analysis too
    Song.load(path, bpm=100, cache_dir=cache)
    assert len(calls) == 1
    # a copy of the file under another name hits the same entry (content hash)
    other = tmp_path / "renamed.wav"
    other.write_bytes(path.read_bytes())
    Song.load(other, cache_dir=cache)
    assert len(calls) == 1
    # the environment variable picks the folder when no argument does
    monkeypatch.setenv("FURITSUKE_CACHE", str(cache))
    Song.load(path)
    assert len(calls) == 1


def test_corrupt_cache_entry_is_recomputed(tmp_path, monkeypatch):
    path = write(tmp_path / "s.wav", render(beat_times(100, 100, 15.0, 0.0), 15.0, "clicks"))
    cache = tmp_path / "cache"
    good = Song.load(path, cache_dir=cache)
    entry = next((cache / "songs").glob("*.npz"))
    calls = []
    real = song_analysis.analyse
    monkeypatch.setattr(song_analysis, "analyse", lambda *a, **k: calls.append(1) or real(*a, **k))
    for junk in (b"garbage", entry.read_bytes()[:200]):
        entry.write_bytes(junk)
        again = Song.load(path, cache_dir=cache)
        assert again.to_json() == good.to_json()
    assert len(calls) == 2
    # and the rewritten entry is good again
    Song.load(path, cache_dir=cache)
    assert len(calls) == 2


def test_unwritable_cache_does_not_stop_loading(tmp_path):
    path = write(tmp_path / "s.wav", render(beat_times(100, 100, 12.0, 0.0), 12.0, "clicks"))
    blocker = tmp_path / "not_a_dir"
    blocker.write_text("a file where the cache folder would go")
    song = Song.load(path, cache_dir=blocker)
    assert len(song.bars) >= 4 and blocker.read_text().startswith("a file")


def test_changed_content_misses_the_cache(tmp_path):
    path = tmp_path / "s.wav"
    cache = tmp_path / "cache"
    write(path, render(beat_times(100, 100, 15.0, 0.0), 15.0, "clicks"))
    a = Song.load(path, cache_dir=cache)
    write(path, render(beat_times(140, 140, 15.0, 0.0), 15.0, "clicks"))
    b = Song.load(path, cache_dir=cache)
    assert a.sha256 != b.sha256
    assert b.tempo == pytest.approx(140, rel=0.03)


# ----------------------------------------------------------------------------- command line


def _cli(argv):
    from engine.cli import _Parser
    from engine.cli import song as cli_song
    from engine.errors import FuritsukeError

    parser = _Parser(prog="furitsuke")
    cli_song.register(parser.add_subparsers(dest="command", parser_class=_Parser))
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except FuritsukeError as err:  # what engine.cli.main does
        print(f"furitsuke: {err}")
        return 1


def test_cli_json(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("FURITSUKE_CACHE", str(tmp_path / "cache"))
    truth = beat_times(120, 120, 12.0, 0.0)
    path = write(tmp_path / "c.wav", render(truth, 12.0, "clicks"))
    assert _cli(["song", "analyze", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"path", "duration", "tempo", "confidence", "beats", "bars"} <= set(out)
    assert out["tempo"] == pytest.approx(120, rel=0.02)
    assert set(out["bars"][0]) >= {"index", "start", "end", "intensity", "intensity_norm"}
    assert [b["index"] for b in out["bars"]] == list(range(len(out["bars"])))
    assert _cli(["song", "analyze", str(path), "--json", "--bpm", "60", "--first-downbeat", "1.0"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["tempo"] == 60 and out["bars"][0]["start"] == pytest.approx(1.0)


def test_cli_bad_file(tmp_path, capsys):
    bad = tmp_path / "bad.ogg"
    bad.write_bytes(b"\x00\x01nope" * 100)
    assert _cli(["song", "analyze", str(bad), "--json", "--no-cache"]) == 1
    out = capsys.readouterr().out.strip()
    assert len(out.splitlines()) == 1 and str(bad) in out


# ----------------------------------------------------------------------------- real songs


@pytest.mark.realdata
def test_every_real_song_analyses(music_dir, tmp_path):
    songs = sorted(p for p in music_dir.iterdir() if p.suffix.lower() in {".wav", ".flac", ".ogg", ".mp3"})
    assert songs, f"no songs in {music_dir}"
    for p in songs:
        s = Song.load(p, cache_dir=tmp_path)
        print(f"{p.name}: {s.duration:.1f} s, {s.tempo:.1f} BPM, confidence {s.confidence:.2f}, "
              f"{len(s.bars)} bars, first downbeat {s.bar_beats[0, 0]:.2f} s")
        assert 60 <= s.tempo <= 200
        assert len(s.bars) >= 8
        # bars cover most of the song
        assert s.bar_beats[-1, 4] - s.bar_beats[0, 0] > 0.6 * s.duration
        assert 0 <= s.confidence <= 1
        assert np.all(np.isfinite(s.bar_intensity)) and np.all(s.bar_intensity > 0)
        if "Vibe_Ace" in p.name:  # the file's own tag says 130 BPM
            assert s.tempo == pytest.approx(130, rel=0.03)


# ----------------------------------------------------------------------------- decoders, progress


def test_ffmpeg_fallback_for_what_libsndfile_cannot_read(tmp_path):
    import shutil
    import subprocess

    from engine.music.audio import probe

    if not (shutil.which("ffmpeg") and shutil.which("ffprobe")):
        pytest.skip("ffmpeg/ffprobe not on PATH, so the decoder's ffmpeg fallback cannot be tested "
                    "(Debian: apt-get install ffmpeg; ./setup.sh test installs it)")
    truth = beat_times(118, 118, 14.0, 0.5)
    wav = write(tmp_path / "src.wav", np.stack([render(truth, 14.0, "drums", sr=44100)] * 2, axis=1), sr=44100)
    m4a = tmp_path / "song.m4a"
    subprocess.run(["ffmpeg", "-v", "error", "-y", "-i", str(wav), "-c:a", "aac", "-b:a", "128k", str(m4a)], check=True)
    with pytest.raises(Exception):
        sf.info(str(m4a))  # libsndfile cannot: this really goes through ffmpeg
    assert probe(m4a).decoder == "ffmpeg"
    song = Song.load(m4a, cache_dir=False)
    assert mir_eval.beat.f_measure(truth, song.beats, 0.07) >= 0.95
    samples, sr = song.audio()
    assert sr == 44100 and samples.shape[1] == 2
    assert samples.shape[0] == pytest.approx(14.0 * 44100, rel=0.01)
    seen = []
    Song.load(m4a, cache_dir=False, progress=Progress(lambda f, m: seen.append((f, m))))
    decoding = [f for f, m in seen if m == "decoding"]
    assert max(decoding) > 0.8 and len(set(decoding)) >= 5  # its length from ffprobe: not stuck half way


def _stages(seen):
    """The messages in the order they first appear, and the fractions shown while decoding."""
    names = [m for i, (_, m) in enumerate(seen) if i == 0 or m != seen[i - 1][1]]
    return names, [f for f, m in seen if m == "decoding"]


def test_progress_moves_with_the_work_and_names_each_stage(tmp_path):
    """Decoding (with its spectra) is nearly all of an analysis: it fills the bar block by
    block; then the beats and the bars, each under its own name (issue 27: the editor's
    bar stayed at "decoding 75 %" while librosa compiled)."""
    path = write(tmp_path / "p.wav", render(beat_times(120, 120, 60.0, 0.0), 60.0, "clicks", sr=44100), sr=44100)
    seen = []
    Song.load(path, cache_dir=False, progress=Progress(lambda f, m: seen.append((f, m))))
    names, decoding = _stages(seen)
    assert names == ["decoding", "tracking beats", "finding the bars", "done"]
    assert [f for f, _ in seen] == sorted(f for f, _ in seen)
    assert decoding[0] == 0.0 and decoding[-1] >= 0.95 and len(decoding) >= 30
    assert max(np.diff(decoding)) <= 0.05  # one step a block (64k samples), no jump over the work


def test_progress_reaches_one_and_cancel_stops(tmp_path):
    from engine.errors import Cancelled

    path = write(tmp_path / "p.wav", render(beat_times(120, 120, 60.0, 0.0), 60.0, "clicks"))
    seen = []
    Song.load(path, cache_dir=False, progress=Progress(lambda f, m: seen.append(f)))
    assert seen[-1] == 1.0 and seen == sorted(seen)

    cancel_me = Progress(lambda f, m: cancel_me.cancel() if f > 0.1 else None)
    with pytest.raises(Cancelled):
        Song.load(path, cache_dir=False, progress=cancel_me)


@pytest.mark.parametrize("sr, n_fft, n_mels", [(22050, 2048, 128), (44100, 1024, 40), (16000, 512, 64)])
def test_the_filter_banks_are_librosas(sr, n_fft, n_mels):
    """The mel and chroma filters are written out in numpy (a start does not import
    librosa.filters, which compiles numba code): the same matrices as librosa's."""
    import librosa

    from engine.music import audio

    mel, want = audio.mel_filters(sr, n_fft, n_mels), librosa.filters.mel(sr=sr, n_fft=n_fft, n_mels=n_mels)
    assert mel.dtype == want.dtype and mel.shape == want.shape
    np.testing.assert_allclose(mel, want, rtol=1e-5, atol=1e-8)
    chroma, want = audio.chroma_filters(sr, n_fft), librosa.filters.chroma(sr=sr, n_fft=n_fft)
    assert chroma.dtype == want.dtype and chroma.shape == want.shape
    np.testing.assert_allclose(chroma, want, rtol=1e-5, atol=1e-8)
    np.testing.assert_allclose(audio.mel_frequencies(n_mels + 2, fmax=sr / 2),
                               librosa.mel_frequencies(n_mels=n_mels + 2, fmax=sr / 2), rtol=1e-12)
