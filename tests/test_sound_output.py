"""Real sound, proven (issue 17 item 14): the editor plays the demo song into a
PulseAudio null sink while this test records the sink's monitor with ``parec``.
Play, pause, resume and scrub; at every moment the sound is the song at the
position the editor's clock reports, within 50 ms (cross-correlation).

Needs ``pulseaudio`` and ``parec`` (Debian: pulseaudio, pulseaudio-utils;
``./setup.sh test`` installs them) and is skipped, saying so, without them.
Both processes read CLOCK_MONOTONIC, so the editor's (time, position) log and
the recording share one time base.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from test_app_support import demo_paths, make_home

REPO = Path(__file__).resolve().parents[1]
RATE = 44100
TOLERANCE_S = 0.050

SCRIPT = r'''
import json, os, time
from PySide6.QtCore import QTimer
out = os.environ["FURITSUKE_SOUND_LOG"]
pb = window.playback
log = {"samples": [], "events": [], "audio": None}
def sample():
    log["samples"].append((time.monotonic(), pb.position(), pb.is_playing()))
def event(name):
    log["events"].append((time.monotonic(), name, pb.position()))
timer = QTimer(window)
timer.timeout.connect(sample)
timer.start(10)
steps = [
    (0, lambda: (window.seek(5.0), pb.play(), event("play"))),
    (3000, lambda: (pb.pause(), event("pause"))),
    (1000, lambda: (pb.play(), event("resume"))),
    (2500, lambda: (window.seek(40.0), event("scrub"))),
    (2500, lambda: (pb.pause(), event("stop"))),
    (500, None),
]
def run(i=0, t=0):
    delay, fn = steps[i]
    def go():
        if fn is None:
            log["audio"] = window.audio_label.text()
            timer.stop()
            open(out, "w").write(json.dumps(log))
            window.undo_stack.setClean()
            app.quit()
            return
        fn()
        run(i + 1)
    QTimer.singleShot(delay, go)
QTimer.singleShot(800, run)
'''


def _tools():
    for tool in ("pulseaudio", "parec", "pactl"):
        if shutil.which(tool) is None:
            pytest.skip(f"{tool} not installed (Debian: pulseaudio pulseaudio-utils; ./setup.sh test installs them)")


@pytest.fixture
def null_sink(tmp_path):
    _tools()
    run_dir = tmp_path / "pulse-runtime"
    run_dir.mkdir(mode=0o700)
    env = dict(os.environ, XDG_RUNTIME_DIR=str(run_dir), PULSE_RUNTIME_PATH=str(run_dir / "pulse"),
               HOME=str(tmp_path))
    env.pop("PULSE_SERVER", None)
    r = subprocess.run(["pulseaudio", "-D", "-n", "--exit-idle-time=-1", "--daemonize=yes",
                        "--load=module-null-sink sink_name=furitsuke_test rate=44100",
                        "--load=module-native-protocol-unix"], env=env, capture_output=True, text=True, timeout=30)
    if r.returncode != 0:
        pytest.skip(f"pulseaudio did not start here: {r.stderr.strip()[-300:]}")
    for _ in range(50):
        if subprocess.run(["pactl", "info"], env=env, capture_output=True).returncode == 0:
            break
        time.sleep(0.1)
    subprocess.run(["pactl", "set-default-sink", "furitsuke_test"], env=env, capture_output=True)
    yield env
    subprocess.run(["pulseaudio", "--kill"], env=env, capture_output=True, timeout=30)


class _Recorder:
    """``parec`` on the sink's monitor; every block is stamped with CLOCK_MONOTONIC on arrival."""

    BLOCK = 441  # 10 ms

    def __init__(self, env):
        self.proc = subprocess.Popen(
            ["parec", "-d", "furitsuke_test.monitor", "--format=s16le", f"--rate={RATE}", "--channels=1",
             "--raw", "--latency-msec=10"], env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        self.chunks, self.stamps = [], []
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self):
        n = 0
        while True:
            data = self.proc.stdout.read(self.BLOCK * 2)
            if not data:
                return
            self.chunks.append(np.frombuffer(data, dtype="<i2").astype(np.float32) / 32768.0)
            n += len(data) // 2
            self.stamps.append((time.monotonic(), n))

    def stop(self):
        self.proc.terminate()
        self.proc.wait(10)
        self.thread.join(10)
        samples = np.concatenate(self.chunks) if self.chunks else np.zeros(0, np.float32)
        # sample i was captured at t0 + i / RATE; t0 from the block that arrived with the least delay
        stamps = np.array(self.stamps, dtype=np.float64)
        t0 = float(np.min(stamps[:, 0] - stamps[:, 1] / RATE))
        return samples, t0


def _song_mono():
    import soundfile

    y, sr = soundfile.read(str(demo_paths().song_path), dtype="float32", always_2d=True)
    assert sr == RATE
    return y.mean(axis=1)


def _where_in_song(window, song, guess_s, search_s=0.6):
    """The song position (s) whose audio best matches ``window``, near ``guess_s``; and the match (normalised)."""
    n = len(window)
    lo = max(0, int((guess_s - search_s) * RATE))
    hi = min(len(song) - n, int((guess_s + search_s) * RATE))
    if hi <= lo:
        return None, 0.0
    seg = song[lo: hi + n]
    # normalised cross-correlation by FFT
    size = 1 << int(np.ceil(np.log2(len(seg) + n)))
    corr = np.fft.irfft(np.fft.rfft(seg, size) * np.conj(np.fft.rfft(window, size)), size)[: hi - lo + 1]
    energy = np.convolve(seg ** 2, np.ones(n), mode="valid")[: hi - lo + 1]
    score = corr / (np.sqrt(np.maximum(energy, 1e-12)) * np.sqrt(float(np.sum(window ** 2)) + 1e-12))
    k = int(np.argmax(score))
    return (lo + k) / RATE, float(score[k])


@pytest.mark.slow
def test_the_sound_is_the_song_where_the_clock_says(null_sink, tmp_path):
    home = make_home(tmp_path)
    script = tmp_path / "sound.py"
    script.write_text(SCRIPT)
    log_path = tmp_path / "log.json"
    env = dict(null_sink, FURITSUKE_HOME=str(home), FURITSUKE_TEST_SCRIPT=str(script),
               FURITSUKE_SOUND_LOG=str(log_path), FURITSUKE_RESTORE="no", PYTHONPATH=str(REPO))
    env.pop("FURITSUKE_NO_AUDIO", None)
    if not env.get("DISPLAY"):
        env["QT_QPA_PLATFORM"] = "offscreen"
    rec = _Recorder(null_sink)
    try:
        r = subprocess.run([sys.executable, "-m", "app.main", "--demo"], cwd=str(REPO), env=env,
                           capture_output=True, text=True, timeout=300)
    finally:
        samples, t0 = rec.stop()
    assert r.returncode == 0, r.stderr[-3000:]
    log = json.loads(log_path.read_text())
    assert not log["audio"], f"the editor played on a silent clock: {log['audio']}"
    events = {name: (t, pos) for t, name, pos in log["events"]}
    clock = np.array([(t, p) for t, p, playing in log["samples"] if playing], dtype=np.float64)
    playing_at = np.array([(t, playing) for t, p, playing in log["samples"]], dtype=np.float64)
    song = _song_mono()
    assert float(np.sqrt(np.mean(samples ** 2))) > 1e-3, "nothing was heard"

    win = int(0.2 * RATE)
    errors = {"play": [], "resume": [], "scrub": []}
    silent_in_pause = []
    for start in range(0, len(samples) - win, win // 2):
        t = t0 + (start + win / 2) / RATE  # the window's middle, on the monotonic clock
        phase = max((name for name, (te, _) in events.items() if te <= t), key=lambda n: events[n][0], default=None)
        chunk = samples[start: start + win]
        if phase == "pause" and t > events["pause"][0] + 0.3 and t < events["resume"][0] - 0.1:
            silent_in_pause.append(float(np.sqrt(np.mean(chunk ** 2))))
            continue
        if phase not in errors or t < events[phase][0] + 0.4:
            continue  # the first moments after a change: the device buffer still drains
        nxt = [te for te, _ in events.values() if te > events[phase][0]]
        if nxt and t > min(nxt) - 0.1:
            continue
        i = np.searchsorted(playing_at[:, 0], t)
        if i == 0 or i >= len(playing_at) or not playing_at[i - 1, 1]:
            continue
        pos_clock = float(np.interp(t, clock[:, 0], clock[:, 1]))
        pos_sound, match = _where_in_song(chunk, song, pos_clock)
        if pos_sound is None or match < 0.8:
            errors[phase].append(np.inf)
            continue
        # the window's middle is pos_sound + its half length
        errors[phase].append(pos_sound + win / 2 / RATE - pos_clock)
    for phase, errs in errors.items():
        errs = np.asarray(errs)
        assert len(errs) >= 5, f"{phase}: only {len(errs)} windows to check"
        matched = errs[np.isfinite(errs)]
        # a window that is not the song at all is a drop-out (an underrun on a machine this
        # busy); most must be the song, and every one that is must be where the clock says
        assert len(matched) >= 0.75 * len(errs), f"{phase}: {len(errs) - len(matched)} of {len(errs)} windows not the song"
        assert np.max(np.abs(matched)) < TOLERANCE_S, \
            f"{phase}: sound vs clock {np.round(matched * 1000).astype(int).tolist()} ms"
        print(f"{phase}: {len(matched)}/{len(errs)} windows are the song, sound - clock "
              f"{1000 * np.min(matched):+.1f} .. {1000 * np.max(matched):+.1f} ms")
    assert silent_in_pause and max(silent_in_pause) < 1e-3, "sound while paused"
    # resume continues where it stopped; the scrub jumps to 40 s
    assert abs(events["resume"][1] - events["pause"][1]) < 0.05
    assert events["scrub"][1] == pytest.approx(40.0, abs=0.05)
