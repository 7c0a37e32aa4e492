"""Crash recovery: kill -9 the running editor after edits; the next start offers
to restore them, and accepting brings every edit back exactly."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from test_app_support import make_home

REPO = Path(__file__).resolve().parents[1]

EDITS = r'''
import json, os
from pathlib import Path
m = window.model
window.wait_idle()
m.set_selection(2)
page = m.page(2)
window.do_mark(page[1], True)
window.do_search()
window.wait_idle()
m.set_selected_candidate(m.page(2)[3])
window.do_set()
m.set_selection(5, 7)
m.set_selected_candidate(m.page(5)[0])
window.do_set()
window.do_lock(False)
window.do_generate()
window.wait_idle()
assert m.dance is not None, window.errors
out = Path(os.environ["FURITSUKE_TEST_OUT"])
out.write_text(json.dumps({"snapshot": m.snapshot(), "steps": window.undo_stack.count()}))
out.with_suffix(".ready").write_text("ok")
'''

DUMP = r'''
import json, os
from pathlib import Path
window.wait_idle()
out = Path(os.environ["FURITSUKE_TEST_OUT"])
out.write_text(json.dumps({"snapshot": window.model.snapshot(), "modified": window.isWindowModified(),
                           "demo": window.model.is_demo, "errors": window.errors}))
window.undo_stack.setClean()
window._restored_dirty = False
app.quit()
'''


def _start(home: Path, script: Path, out: Path, restore: str | None, *args):
    env = dict(os.environ)
    env.update({"FURITSUKE_HOME": str(home), "FURITSUKE_TEST_SCRIPT": str(script), "FURITSUKE_TEST_OUT": str(out),
                "QT_QPA_PLATFORM": "offscreen", "PYTHONPATH": str(REPO)})
    env.pop("FURITSUKE_RESTORE", None)
    if restore is not None:
        env["FURITSUKE_RESTORE"] = restore
    return subprocess.Popen([sys.executable, "-m", "app.main", *args], cwd=str(REPO), env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)


def _wait_for(path: Path, proc, timeout=240.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if path.exists():
            return
        if proc.poll() is not None:
            out = proc.stdout.read().decode(errors="replace")
            pytest.fail(f"the editor exited early ({proc.returncode}):\n{out[-3000:]}")
        time.sleep(0.1)
    proc.kill()
    pytest.fail(f"timed out waiting for {path.name}")


@pytest.fixture
def crashed(tmp_path):
    """An editor session on the demo, with edits, killed with SIGKILL."""
    home = make_home(tmp_path)
    edits, dump = tmp_path / "edits.py", tmp_path / "dump.py"
    edits.write_text(EDITS)
    dump.write_text(DUMP)
    before = tmp_path / "before.json"
    proc = _start(home, edits, before, None, "--demo")
    _wait_for(before.with_suffix(".ready"), proc)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(30)
    assert proc.returncode == -signal.SIGKILL
    assert (home / "recovery.furitsuke.json").exists()
    return home, dump, json.loads(before.read_text())


@pytest.mark.slow
def test_sigkill_then_restore_brings_every_edit_back(crashed, tmp_path):
    home, dump, before = crashed
    after_path = tmp_path / "after.json"
    proc = _start(home, dump, after_path, "yes")
    proc.wait(240)
    assert proc.returncode == 0, proc.stdout.read().decode(errors="replace")[-3000:]
    after = json.loads(after_path.read_text())
    assert after["errors"] == []
    assert before["steps"] >= 6
    assert after["snapshot"] == before["snapshot"]  # bars, locks, sessions, grid, settings and the dance
    assert after["modified"]  # restored changes are unsaved changes


@pytest.mark.slow
def test_declining_the_restore_starts_clean(crashed, tmp_path):
    home, dump, before = crashed
    after_path = tmp_path / "after.json"
    proc = _start(home, dump, after_path, "no", "--demo")
    proc.wait(240)
    assert proc.returncode == 0, proc.stdout.read().decode(errors="replace")[-3000:]
    after = json.loads(after_path.read_text())
    assert after["demo"] and not after["modified"]
    assert all(b["segment"] is None for b in after["snapshot"]["bars"])
    assert not (home / "recovery.furitsuke.json").exists()
