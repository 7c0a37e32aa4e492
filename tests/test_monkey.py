"""The monkey test (issue 17 item 1): random clicks, keys, drags, undo/redo,
song/BVH/project drops and window resizes on the running editor under Xvfb,
with faulthandler on. Zero crashes and zero tracebacks.

    FURITSUKE_MONKEY_SECONDS=600 FURITSUKE_MONKEY_SEED=1234 \\
        xvfb-run -a -s "-screen 0 1600x1000x24" python -m pytest tests/test_monkey.py -s

runs it for ten minutes with that seed (the default is a short run, and a
seed from the clock, printed so that a failure can be replayed).
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from test_app_support import demo_paths, make_home
from conftest import DATA_DIR, real_data_available

REPO = Path(__file__).resolve().parents[1]
SECONDS = float(os.environ.get("FURITSUKE_MONKEY_SECONDS", "25"))


def _files(tmp_path) -> dict:
    demo = demo_paths()
    junk = tmp_path / "junk"
    junk.mkdir()
    (junk / "notes.txt").write_text("not a song")
    (junk / "broken.bvh").write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    (junk / "noise.wav").write_bytes(b"RIFF\x00\x00\x00\x00WAVEfmt ")
    songs = [str(demo.song_path)]
    bvh = [str(demo.moves_dir), str(sorted(demo.moves_dir.glob("*.bvh"))[0])]
    if real_data_available():
        songs += [str(p) for p in sorted((DATA_DIR / "music").glob("*.ogg"))[:1]]
        bvh += [str(DATA_DIR / "motions" / "cmu_cgspeed" / "05_20-mb.bvh")]
    return {"songs": songs, "bvh": bvh, "junk": [str(p) for p in junk.iterdir()] + [str(junk)]}


@pytest.mark.skipif(not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")),
                    reason='the monkey needs a display: run under xvfb-run -a -s "-screen 0 1600x1000x24"')
def test_the_monkey_finds_no_crash_and_no_traceback(tmp_path):
    seed = int(os.environ.get("FURITSUKE_MONKEY_SEED") or time.time_ns() % 1_000_000)
    print(f"monkey seed: {seed}  (replay: FURITSUKE_MONKEY_SEED={seed} FURITSUKE_MONKEY_SECONDS={SECONDS:.0f})")
    home = make_home(tmp_path)
    log = tmp_path / "monkey.log"
    env = dict(os.environ, FURITSUKE_HOME=str(home), FURITSUKE_RESTORE="no", PYTHONPATH=str(REPO),
               FURITSUKE_TEST_SCRIPT=str(REPO / "tests" / "monkey_script.py"), FURITSUKE_MONKEY_SEED=str(seed),
               FURITSUKE_MONKEY_SECONDS=str(SECONDS), FURITSUKE_MONKEY_LOG=str(log),
               FURITSUKE_MONKEY_FILES=json.dumps(_files(tmp_path)), PYTHONFAULTHANDLER="1",
               FURITSUKE_NO_AUDIO="1")
    proc = subprocess.run([sys.executable, "-X", "faulthandler", "-m", "app.main", "--demo"], cwd=str(REPO),
                          env=env, capture_output=True, text=True, timeout=SECONDS + 600)
    gestures = log.read_text(encoding="utf-8").splitlines() if log.exists() else []
    tail = "\n".join(gestures[-25:])
    crash_log = home / "crash.log"
    crashes = crash_log.read_text(encoding="utf-8") if crash_log.exists() else ""
    where = f"seed {seed}; last gestures:\n{tail}\nstderr:\n{proc.stderr[-3000:]}"
    assert proc.returncode >= 0, f"killed by signal {signal.Signals(-proc.returncode).name}; {where}"
    assert "Fatal Python error" not in proc.stderr, where
    assert proc.returncode == 0, f"exit {proc.returncode}; {where}"
    assert "Traceback" not in proc.stderr, where
    assert crashes == "", f"crash.log:\n{crashes[-3000:]}\n{where}"
    assert gestures and gestures[-1].endswith("done"), f"the monkey did not finish; {where}"
    assert len(gestures) > 20, f"only {len(gestures)} gestures in {SECONDS} s"
