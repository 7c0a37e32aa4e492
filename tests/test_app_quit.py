"""Quitting the editor each way leaves nothing in the crash log.

The editor runs as the user runs it (``python -m app.main``, its own event
loop, its own teardown), makes an edit, then quits with Ctrl+Q and answers the
real "Save changes?" dialog with Save, Discard or Cancel, or is closed by the
window manager (the title bar's close button). Every way must end with exit
status 0, an empty ``crash.log``, and no traceback on the terminal; Discard
must leave no recovery file, Save must leave the edit in the project file, and
Cancel must leave the editor open.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from test_app_support import make_home

REPO = Path(__file__).resolve().parents[1]

SCRIPT = r'''
import json, os
from pathlib import Path
from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QApplication, QMessageBox

out = Path(os.environ["FURITSUKE_TEST_OUT"])
how = os.environ["QUIT_HOW"]
window.wait_idle()
m = window.model
if how == "save":
    assert window.save_project(os.environ["QUIT_PROJECT"]), window.errors
m.set_selection(0)
m.set_selected_candidate(m.searches.page(0)[0])
window.document.set_candidate()
assert window.isWindowModified()
report = {"asked": []}
button = {"save": QMessageBox.Save, "discard": QMessageBox.Discard, "cancel": QMessageBox.Cancel,
          "close": QMessageBox.Discard}[how]

def answer():
    box = QApplication.activeModalWidget()
    if isinstance(box, QMessageBox):
        report["asked"].append(box.text())
        box.button(button).click()
    else:
        QTimer.singleShot(20, answer)

QTimer.singleShot(20, answer)
if how == "close":
    window.windowHandle().close()  # what the window manager's close button does
else:
    window.act_quit.trigger()  # Ctrl+Q
report["open_after"] = window.isVisible()
out.write_text(json.dumps(report))
if how == "cancel":
    window.document.set_clean()
    window.act_quit.trigger()  # nothing unsaved now: it quits without asking
'''


@pytest.mark.parametrize("how", ["save", "discard", "cancel", "close"])
def test_quitting_each_way_leaves_an_empty_crash_log(tmp_path, how):
    home = make_home(tmp_path)
    script, out, project = tmp_path / "quit.py", tmp_path / "out.json", tmp_path / "mine.furitsuke"
    script.write_text(SCRIPT)
    env = dict(os.environ, FURITSUKE_HOME=str(home), FURITSUKE_TEST_SCRIPT=str(script),
               FURITSUKE_TEST_OUT=str(out), QUIT_HOW=how, QUIT_PROJECT=str(project),
               QT_QPA_PLATFORM="offscreen", PYTHONPATH=str(REPO))
    for k in ("FURITSUKE_RESTORE", "FURITSUKE_ANSWER_UNSAVED"):
        env.pop(k, None)
    r = subprocess.run([sys.executable, "-m", "app.main", "--demo"], cwd=str(REPO), env=env,
                       capture_output=True, text=True, timeout=600)
    terminal = r.stdout + r.stderr
    assert r.returncode == 0, terminal[-3000:]
    crash_log = home / "crash.log"
    assert not crash_log.exists() or crash_log.read_text() == "", crash_log.read_text()[-3000:]
    assert "Traceback" not in terminal and "already deleted" not in terminal, terminal[-3000:]
    report = json.loads(out.read_text())
    assert report["asked"] == ["Save changes to this project first?"]
    assert report["open_after"] == (how == "cancel")
    assert not (home / "recovery.furitsuke.json").exists()  # discarded, saved, or clean at the end
    if how == "save":
        saved = json.loads(project.read_text())
        assert saved["dancers"][0]["bars"][0]["segment"] is not None
