"""The monkey test (issue 17 item 1): random clicks, keys, drags, undo/redo,
song/BVH/project drops and window resizes on the running editor under Xvfb,
with faulthandler on. Zero crashes and zero tracebacks.

    FURITSUKE_MONKEY_GESTURES=20000 FURITSUKE_MONKEY_SEED=1234 \\
        xvfb-run -a -s "-screen 0 1600x1000x24" python -m pytest tests/test_monkey.py -s

runs one long monkey with that seed. Without them CI runs the same seeds every time
(``SEEDS``, printed), each for ``GESTURES`` gestures: a count, not a time, so that a
run is the same on a slow machine and a fast one and a failure replays.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from test_app_support import demo_paths, make_home
from conftest import DATA_DIR, real_data_available

REPO = Path(__file__).resolve().parents[1]
SEEDS = [int(os.environ["FURITSUKE_MONKEY_SEED"])] if os.environ.get("FURITSUKE_MONKEY_SEED") else [1, 2, 3]
GESTURES = int(os.environ.get("FURITSUKE_MONKEY_GESTURES", "60"))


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


@pytest.mark.realdata
@pytest.mark.skipif(not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")),
                    reason='the monkey needs a display: run under xvfb-run -a -s "-screen 0 1600x1000x24"')
@pytest.mark.parametrize("seed", SEEDS)
def test_the_monkey_finds_no_crash_and_no_traceback(tmp_path, seed):
    print(f"monkey seed: {seed}, {GESTURES} gestures  "
          f"(replay: FURITSUKE_MONKEY_SEED={seed} FURITSUKE_MONKEY_GESTURES={GESTURES})")
    home = make_home(tmp_path)
    log = tmp_path / "monkey.log"
    env = dict(os.environ, FURITSUKE_HOME=str(home), FURITSUKE_RESTORE="no", PYTHONPATH=str(REPO),
               FURITSUKE_TEST_SCRIPT=str(REPO / "tests" / "monkey_script.py"), FURITSUKE_MONKEY_SEED=str(seed),
               FURITSUKE_MONKEY_GESTURES=str(GESTURES), FURITSUKE_MONKEY_LOG=str(log),
               FURITSUKE_MONKEY_FILES=json.dumps(_files(tmp_path)), PYTHONFAULTHANDLER="1",
               FURITSUKE_NO_AUDIO="1")
    proc = subprocess.run([sys.executable, "-X", "faulthandler", "-m", "app.main", "--demo"], cwd=str(REPO),
                          env=env, capture_output=True, text=True, timeout=600 + 3 * GESTURES)  # a hang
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
    assert gestures and gestures[-1].endswith(f"done: {GESTURES} gestures"), f"the monkey did not finish; {where}"
    # Every gesture but a few that find nothing to do (no song yet, the Quit button) is logged.
    acted = len(gestures) - 2
    assert acted >= 0.8 * GESTURES, f"only {acted} of {GESTURES} gestures did something; {where}"
    # the dancers were edited too (add, remove, move, another row): issue 26
    assert any(" dancers " in g for g in gestures), f"no dancer gesture; {where}"
    assert any(" stage drag " in g for g in gestures), f"no formation dot dragged; {where}"
