"""Playback: the silent clock (no audio device) and the audio-device clock (faked PortAudio stream).

Behaviour tests on a fake clock (``clock``: the playback module's ``time.monotonic``
moves only when the test says), so no assertion depends on how busy the
machine is; waits for timer ticks are hang guards only. Speed is measured in bench/.
"""
from __future__ import annotations

import types

import numpy as np
import pytest

pytest.importorskip("PySide6")

from app import playback as playback_mod  # noqa: E402
from app.playback import Playback  # noqa: E402


class ToneSong:
    """The part of ``engine.music.song.Song`` that Playback uses: duration, path, audio()."""

    def __init__(self, duration=10.0, sr=8000):
        self.duration = float(duration)
        self.path = "tone.wav"
        self.sr = sr
        self.audio_calls = 0

    def audio(self):
        self.audio_calls += 1
        t = np.arange(int(self.duration * self.sr)) / self.sr
        mono = (0.2 * np.sin(2 * np.pi * 440 * t)).astype(np.float32)
        return np.stack([mono, -mono], axis=1), self.sr


class FakeClock:
    """``time`` for app.playback: ``monotonic()`` moves by ``advance(seconds)`` only."""

    def __init__(self):
        self.now = 1000.0

    def monotonic(self):
        return self.now

    def advance(self, seconds):
        self.now += seconds

    def __getattr__(self, name):  # anything else is the real time module's
        import time

        return getattr(time, name)


@pytest.fixture
def clock(monkeypatch):
    c = FakeClock()
    monkeypatch.setattr(playback_mod, "time", c)
    return c


@pytest.fixture
def silent(monkeypatch):
    monkeypatch.setenv("FURITSUKE_NO_AUDIO", "1")


@pytest.fixture
def pb(qtbot, silent, clock):
    p = Playback()
    yield p
    p.close()


HANG = 30000  # ms: a wait for timer ticks fails only if they stop coming (a hang), never for being slow


def test_audio_unavailable_is_announced_once_and_the_silent_clock_runs(qtbot, silent, clock):
    p = Playback()
    reasons = []
    p.audioUnavailable.connect(reasons.append)
    song = ToneSong()
    p.load(song)
    p.load(ToneSong())
    p.play()
    clock.advance(0.15)
    p.pause()
    assert len(reasons) == 1
    assert "FURITSUKE_NO_AUDIO" in reasons[0]
    assert p.audio_unavailable_reason() == reasons[0]
    assert not p.audio_active()
    assert song.audio_calls == 0  # no audio decoded when it cannot be played
    assert p.position() == pytest.approx(0.15)
    p.close()


def test_play_advances_by_the_elapsed_time(qtbot, pb, clock):
    pb.load(ToneSong(10.0))
    positions, states = [], []
    pb.positionChanged.connect(positions.append)
    pb.stateChanged.connect(states.append)
    assert pb.duration() == pytest.approx(10.0)
    assert pb.position() == 0.0 and not pb.is_playing()
    pb.play()
    assert pb.is_playing() and states == [True]
    clock.advance(0.4)
    pos = pb.position()
    assert pos == pytest.approx(0.4)
    # the position is sent on every timer tick while playing, never going backwards
    for _ in range(6):
        n = len(positions)
        clock.advance(0.01)
        qtbot.waitUntil(lambda: len(positions) > n, timeout=HANG)
    assert all(b >= a for a, b in zip(positions, positions[1:]))
    assert positions[-1] == pytest.approx(0.46)


def test_pause_holds_the_position(qtbot, pb, clock):
    pb.load(ToneSong(10.0))
    states = []
    pb.stateChanged.connect(states.append)
    pb.play()
    clock.advance(0.2)
    pb.pause()
    held = pb.position()
    assert held == pytest.approx(0.2)
    assert not pb.is_playing() and states == [True, False]
    clock.advance(0.25)
    assert pb.position() == held
    pb.toggle()
    assert pb.is_playing()
    clock.advance(0.2)
    assert pb.position() == pytest.approx(held + 0.2)
    pb.toggle()
    assert not pb.is_playing()


def test_seek_jumps_and_clamps(qtbot, pb, clock):
    pb.load(ToneSong(10.0))
    seen = []
    pb.positionChanged.connect(seen.append)
    pb.seek(5.0)
    assert pb.position() == 5.0 and seen[-1] == 5.0
    pb.seek(-3.0)
    assert pb.position() == 0.0
    pb.seek(99.0)
    assert pb.position() == 10.0
    pb.seek(2.0)
    pb.play()
    clock.advance(0.15)
    pb.seek(7.0)
    assert pb.position() == 7.0
    clock.advance(0.15)
    assert pb.position() == pytest.approx(7.15)


def test_stops_at_the_end_and_play_again_restarts(qtbot, pb, clock):
    pb.load(ToneSong(0.3))
    states, positions = [], []
    pb.stateChanged.connect(states.append)
    pb.positionChanged.connect(positions.append)
    pb.play()
    clock.advance(0.5)
    qtbot.waitUntil(lambda: not pb.is_playing(), timeout=HANG)
    assert states == [True, False]
    assert pb.position() == pytest.approx(0.3)
    assert positions[-1] == pytest.approx(0.3)
    clock.advance(0.1)
    assert pb.position() == pytest.approx(0.3)  # stays stopped at the end
    pb.play()
    assert pb.is_playing()
    assert pb.position() < 0.2  # from the top again


def test_without_a_song_nothing_plays(qtbot, pb):
    states = []
    pb.stateChanged.connect(states.append)
    pb.play()
    assert not pb.is_playing() and states == [] and pb.duration() == 0.0
    pb.load(ToneSong(4.0))
    pb.play()
    pb.load(None)  # unloading stops
    assert not pb.is_playing() and states == [True, False] and pb.position() == 0.0


# ---------------------------------------------------------------------------
# The audio-device path, with PortAudio's stream replaced by a fake that the
# test drives: it checks what the callback writes and the DAC-clock position.
# ---------------------------------------------------------------------------


class FakeStream:
    instances: list["FakeStream"] = []

    def __init__(self, samplerate, channels, dtype, callback, latency=None):
        self.samplerate, self.channels, self.callback = samplerate, channels, callback
        self.latency = 0.05
        self.active = False
        self.closed = False
        FakeStream.instances.append(self)

    def start(self):
        self.active = True

    def abort(self):
        self.active = False

    def close(self):
        self.closed = True

    def pull(self, frames, dac_delay=0.04):
        """What PortAudio does each buffer: ask the callback for ``frames`` frames."""
        out = np.full((frames, self.channels), np.nan, dtype=np.float32)
        info = types.SimpleNamespace(currentTime=100.0, outputBufferDacTime=100.0 + dac_delay)
        self.callback(out, frames, info, None)
        return out


@pytest.fixture
def fake_device(monkeypatch):
    sd = pytest.importorskip("sounddevice")
    monkeypatch.delenv("FURITSUKE_NO_AUDIO", raising=False)
    FakeStream.instances = []
    monkeypatch.setattr(sd, "OutputStream", FakeStream)
    monkeypatch.setattr(playback_mod, "_no_audio_reason", lambda: None)
    return FakeStream


def test_audio_callback_plays_from_the_cursor_and_pads_the_end(fake_device):
    song = ToneSong(1.0, sr=8000)
    samples, sr = song.audio()
    out = playback_mod._AudioOutput(samples, sr)
    stream = fake_device.instances[-1]
    assert (stream.samplerate, stream.channels) == (8000, 2)
    out.start(0.5)
    block = stream.pull(256)
    np.testing.assert_array_equal(block, samples[4000:4256])
    out.seek(0.99)  # 80 frames before the end
    block = stream.pull(256)
    np.testing.assert_array_equal(block[:80], samples[7920:8000])
    assert np.all(block[80:] == 0.0)
    out.close()
    assert stream.closed


def test_position_follows_the_device_clock(qtbot, fake_device, clock):
    p = Playback()
    unavailable = []
    p.audioUnavailable.connect(unavailable.append)
    p.load(ToneSong(4.0, sr=8000))
    qtbot.waitUntil(lambda: p._pending is not None, timeout=HANG)
    p.seek(1.0)
    p.play()
    assert p.audio_active() and unavailable == []
    stream = fake_device.instances[-1]
    assert stream.active
    assert p.position() == pytest.approx(1.0)  # before the first buffer: the seek target
    # A buffer starting at 1.0 s that reaches the DAC 0.04 s after the callback:
    # right after the callback the listener still hears ~0.96 s, held at the anchor 1.0.
    stream.pull(400, dac_delay=0.04)
    assert p.position() == pytest.approx(1.0, abs=0.02)
    stream.pull(400, dac_delay=0.04)  # next buffer starts at 1.05 s
    clock.advance(0.1)
    # 1.05 - 0.04 + 0.1 s since the callback
    assert p.position() == pytest.approx(1.11)
    p.pause()
    assert not stream.active and not p.is_playing()
    held = p.position()
    clock.advance(0.1)
    assert p.position() == held
    p.close()
    assert stream.closed


def test_undecodable_audio_falls_back_to_the_silent_clock(qtbot, fake_device, clock):
    class BrokenSong(ToneSong):
        def audio(self):
            raise OSError("song.ogg: not an audio file")

    p = Playback()
    reasons = []
    p.audioUnavailable.connect(reasons.append)
    p.load(BrokenSong(3.0))
    qtbot.waitUntil(lambda: p._pending is not None, timeout=HANG)
    p.play()
    assert p.is_playing() and not p.audio_active()
    assert len(reasons) == 1 and "not an audio file" in reasons[0]
    clock.advance(0.15)
    assert p.position() == pytest.approx(0.15)  # the silent clock runs
    p.close()


def test_audio_that_arrives_after_play_takes_over_at_the_current_position(qtbot, fake_device, clock):
    import threading

    release = threading.Event()

    class SlowSong(ToneSong):
        def audio(self):
            release.wait(5)
            return super().audio()

    p = Playback()
    p.load(SlowSong(4.0, sr=8000))
    p.play()
    assert not p.audio_active()  # still decoding: silent clock
    clock.advance(0.2)
    release.set()
    qtbot.waitUntil(p.audio_active, timeout=HANG)
    stream = fake_device.instances[-1]
    assert stream.active
    # The stream starts where the silent clock had got to, not at 0.
    samples = ToneSong(4.0, sr=8000).audio()[0]
    start = p._audio._cursor
    assert start == round(0.2 * 8000)
    np.testing.assert_array_equal(stream.pull(100), samples[start:start + 100])
    p.close()
