"""Audio playback and the clock everything in the editor follows.

``Playback`` plays a ``engine.music.song.Song`` through ``sounddevice`` (PortAudio)
and reports the position the listener hears: while audio plays, the position
comes from the device clock (the frame being played at the DAC); without an
audio device (tests, CI, Xvfb, a machine with no sound, or
``FURITSUKE_NO_AUDIO=1``) it runs on a silent monotonic clock and says so once
through ``audioUnavailable``. Views connect ``positionChanged`` (about 60 Hz
while playing, and on every seek) to their ``set_time``.

The song's samples are fetched (``song.audio()``) on a background thread so
opening a long song never blocks the GUI; if play starts before they are
ready, the silent clock runs and the audio joins at the current position.
"""
from __future__ import annotations

import os
import threading
import time

import numpy as np
from PySide6.QtCore import QObject, QTimer, Qt, Signal

NO_AUDIO_ENV = "FURITSUKE_NO_AUDIO"
TICK_MS = 16  # ~60 Hz position updates while playing


def _no_audio_reason() -> str | None:
    """Why audio cannot play here (None when a default output device exists)."""
    if os.environ.get(NO_AUDIO_ENV, "").strip() not in ("", "0"):
        return f"audio disabled ({NO_AUDIO_ENV}={os.environ[NO_AUDIO_ENV]})"
    try:
        import sounddevice as sd
    except Exception as exc:  # PortAudio library missing
        return f"no audio library ({' '.join(str(exc).split())})"
    try:
        sd.query_devices(kind="output")
    except Exception:
        return "no audio output device"
    return None


class _AudioOutput:
    """A PortAudio output stream playing ``samples`` from a cursor; thread-safe.

    ``position()`` is the song time at the DAC now, from the last callback's
    buffer start and its scheduled output time on the stream clock.
    """

    def __init__(self, samples: np.ndarray, sample_rate: int):
        import sounddevice as sd

        samples = np.ascontiguousarray(samples, dtype=np.float32)
        if samples.ndim == 1:
            samples = samples[:, None]
        self.samples = samples
        self.sr = int(sample_rate)
        self._lock = threading.Lock()
        self._cursor = 0
        self._stamp = None  # (buffer start frame, dac time, monotonic at callback)
        self._anchor = 0.0  # position reported until the first callback after a start/seek
        # A generous device buffer: the callback needs the GIL, which the GUI
        # thread may hold for a while; the DAC-time position hides the latency.
        self.stream = sd.OutputStream(
            samplerate=self.sr, channels=samples.shape[1], dtype="float32", callback=self._callback,
            latency="high",
        )

    def _callback(self, outdata, frames, time_info, status) -> None:
        with self._lock:
            c = self._cursor
            n = max(0, min(frames, len(self.samples) - c))
            outdata[:n] = self.samples[c: c + n]
            outdata[n:] = 0.0
            self._cursor = c + n
            self._stamp = (c, float(time_info.outputBufferDacTime), float(time_info.currentTime), time.monotonic())

    def start(self, position: float) -> None:
        self.seek(position)
        self.stream.start()

    def stop(self) -> None:
        self.stream.abort()  # drop queued buffers so pause is immediate

    def seek(self, position: float) -> None:
        with self._lock:
            self._cursor = int(round(max(position, 0.0) * self.sr))
            self._stamp = None
            self._anchor = max(position, 0.0)

    def position(self) -> float:
        with self._lock:
            stamp, anchor = self._stamp, self._anchor
        if stamp is None:
            return anchor
        frame, dac, cb_time, cb_mono = stamp
        elapsed = time.monotonic() - cb_mono  # time since that callback
        if dac > 0.0 and cb_time > 0.0:
            # the buffer starting at `frame` reaches the DAC (dac - cb_time) after the callback
            pos = frame / self.sr + elapsed - (dac - cb_time)
        else:  # backends that do not report times: assume the stream's latency
            pos = frame / self.sr + elapsed - float(self.stream.latency)
        return max(pos, anchor)

    def close(self) -> None:
        try:
            self.stream.abort()
        finally:
            self.stream.close()


class Playback(QObject):
    """Play/pause/seek a song; emits the position everything follows.

    Signals: ``positionChanged(float seconds)``, ``stateChanged(bool playing)``,
    ``audioUnavailable(str reason)`` (once per Playback, the first time a song
    is loaded without a usable audio device; the silent clock then runs).
    """

    positionChanged = Signal(float)
    stateChanged = Signal(bool)
    audioUnavailable = Signal(str)

    def __init__(self, parent=None):
        super().__init__(parent)
        self._song = None
        self._duration = 0.0
        self._playing = False
        self._pos = 0.0  # position at _t0 on the silent clock (and while paused)
        self._t0 = time.monotonic()
        self._audio: _AudioOutput | None = None
        self._audio_active = False  # the stream is running and drives the position
        self._load_generation = 0
        self._pending = None  # (generation, _AudioOutput | None, error | None) from the loader thread
        self._pending_lock = threading.Lock()
        self._no_audio: str | None = None
        self._announced = False
        self._timer = QTimer(self)
        self._timer.setInterval(TICK_MS)
        self._timer.setTimerType(Qt.PreciseTimer)
        self._timer.timeout.connect(self._tick)

    # ------------------------------------------------------------------ API
    def load(self, song) -> None:
        """Load ``song`` (an ``engine.music.song.Song``, or None to unload); stops and seeks to 0."""
        self._stop_clock(emit=self._playing)
        self._close_audio()
        self._song = song
        self._duration = float(getattr(song, "duration", 0.0) or 0.0) if song is not None else 0.0
        self._pos = 0.0
        self._load_generation += 1
        if song is not None:
            reason = _no_audio_reason()
            if reason is None:
                self._start_loader(song, self._load_generation)
            else:
                self._set_unavailable(reason)
        self.positionChanged.emit(0.0)

    def song(self):
        return self._song

    def play(self) -> None:
        if self._song is None or self._playing:
            return
        if self._pos >= self._duration - 1e-3:
            self._pos = 0.0  # play at the end starts again from the top
        self._playing = True
        self._t0 = time.monotonic()
        self._adopt_pending_audio()
        self._start_audio()
        self._timer.start()
        self.stateChanged.emit(True)
        self.positionChanged.emit(self._pos)

    def pause(self) -> None:
        if not self._playing:
            return
        self._stop_clock(emit=True)
        self.positionChanged.emit(self._pos)

    def toggle(self) -> None:
        if self._playing:
            self.pause()
        else:
            self.play()

    def seek(self, seconds: float) -> None:
        """Jump to ``seconds`` (clamped to the song); playing continues from there."""
        pos = float(min(max(seconds, 0.0), self._duration))
        self._pos = pos
        self._t0 = time.monotonic()
        if self._audio_active:
            self._audio.seek(pos)
        self.positionChanged.emit(pos)

    def position(self) -> float:
        """Seconds into the song the listener is hearing now."""
        if not self._playing:
            return self._pos
        if self._audio_active:
            pos = self._audio.position()
        else:
            pos = self._pos + (time.monotonic() - self._t0)
        return float(min(max(pos, 0.0), self._duration))

    def duration(self) -> float:
        return self._duration

    def is_playing(self) -> bool:
        return self._playing

    def audio_active(self) -> bool:
        """True while the position comes from a real audio device."""
        return self._audio_active

    def audio_unavailable_reason(self) -> str | None:
        return self._no_audio

    def close(self) -> None:
        """Stop and release the audio device (call when the window closes)."""
        self._stop_clock(emit=self._playing)
        self._close_audio()
        self._load_generation += 1

    # ------------------------------------------------------------------ internals
    def _tick(self) -> None:
        if not self._playing:
            return
        if not self._audio_active and self._pending is not None:
            # audio arrived while the silent clock ran: hand over at the current position
            self._pos = self.position()
            self._t0 = time.monotonic()
            self._adopt_pending_audio()
            self._start_audio()
        pos = self.position()
        if pos >= self._duration:
            self._pos = self._duration
            self._stop_clock(emit=True)
            self.positionChanged.emit(self._duration)
            return
        self.positionChanged.emit(pos)

    def _stop_clock(self, emit: bool) -> None:
        if self._playing:
            self._pos = self.position()
        self._timer.stop()
        if self._audio_active:
            try:
                self._audio.stop()
            except Exception:
                pass
            self._audio_active = False
        was = self._playing
        self._playing = False
        if emit and was:
            self.stateChanged.emit(False)

    def _start_audio(self) -> None:
        if self._audio is None:
            return
        try:
            self._audio.start(self._pos)
            self._audio_active = True
        except Exception as exc:  # device vanished or refused the format
            self._close_audio()
            self._set_unavailable(f"audio output failed ({' '.join(str(exc).split())})")

    def _close_audio(self) -> None:
        if self._audio is not None:
            try:
                self._audio.close()
            except Exception:
                pass
        self._audio = None
        self._audio_active = False
        with self._pending_lock:
            self._pending = None

    def _start_loader(self, song, generation: int) -> None:
        def load():
            output, error = None, None
            try:
                samples, sr = song.audio()
                output = _AudioOutput(samples, sr)
            except Exception as exc:
                error = " ".join(str(exc).split()) or type(exc).__name__
            with self._pending_lock:
                if generation == self._load_generation:
                    self._pending = (generation, output, error)
                elif output is not None:
                    output.stream.close()

        threading.Thread(target=load, name="furitsuke-audio-load", daemon=True).start()

    def _adopt_pending_audio(self) -> None:
        with self._pending_lock:
            pending, self._pending = self._pending, None
        if pending is None:
            return
        generation, output, error = pending
        if generation != self._load_generation:
            if output is not None:
                output.stream.close()
            return
        if output is None:
            self._set_unavailable(f"audio could not be opened ({error})")
            return
        self._audio = output

    def _set_unavailable(self, reason: str) -> None:
        self._no_audio = reason
        if not self._announced:
            self._announced = True
            self.audioUnavailable.emit(reason)
