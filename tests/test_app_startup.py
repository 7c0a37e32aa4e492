"""Start-up: the smoke test, what opens first, the crash hook."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from test_app_support import demo_paths, make_home

from app import crash  # noqa: E402
from app import main as app_main  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def home(tmp_path, monkeypatch):
    h = make_home(tmp_path)
    monkeypatch.setenv("FURITSUKE_HOME", str(h))
    return h


def _env(home, **extra):
    env = dict(os.environ, FURITSUKE_HOME=str(home), QT_QPA_PLATFORM="offscreen", PYTHONPATH=str(REPO))
    env.pop("FURITSUKE_RESTORE", None)
    env.update(extra)
    return env


def test_smoke_test_passes_and_exports_a_bvh(home):
    r = subprocess.run([sys.executable, "-m", "app.main", "--smoke-test"], cwd=str(REPO), env=_env(home),
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    assert "smoke test: OK" in r.stdout
    exported = r.stdout.split("exported ")[1].split(" (")[0]
    assert Path(exported).read_text().startswith("HIERARCHY")


def test_smoke_test_fails_on_an_exception(home, tmp_path):
    # A sitecustomize that breaks Search: the smoke test must notice and exit 1.
    hook = tmp_path / "hook"
    hook.mkdir()
    (hook / "sitecustomize.py").write_text(
        "import app.models.search as s\n"
        "assert callable(s.BarSearches.search_job)  # what Search calls: a rename must fail here, not pass\n"
        "def broken(self, bar, **press):\n"
        "    def job(progress=None):\n        raise RuntimeError('search exploded')\n"
        "    return None, job\n"
        "s.BarSearches.search_job = broken\n")
    env = _env(home, PYTHONPATH=f"{hook}{os.pathsep}{REPO}")
    r = subprocess.run([sys.executable, "-m", "app.main", "--smoke-test"], cwd=str(REPO), env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 1
    assert "search exploded" in r.stdout + r.stderr


SCRIPT = r'''
import json, os
from pathlib import Path
window.wait_idle()
m = window.model
Path(os.environ["FURITSUKE_TEST_OUT"]).write_text(json.dumps({
    "demo": m.is_demo, "song": m.song_path, "project": m.project_path, "hint": window.hint.isVisible(),
    "bars": m.n_bars, "title": window.windowTitle()}))
window.undo_stack.setClean()
app.quit()
'''


def _start_and_report(home, tmp_path, *args):
    script = tmp_path / "report.py"
    script.write_text(SCRIPT)
    out = tmp_path / "out.json"
    r = subprocess.run([sys.executable, "-m", "app.main", *args], cwd=str(REPO),
                       env=_env(home, FURITSUKE_TEST_SCRIPT=str(script), FURITSUKE_TEST_OUT=str(out)),
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(out.read_text())


@pytest.mark.slow
def test_first_start_opens_the_demo_with_the_hint_then_the_last_project(home, tmp_path):
    first = _start_and_report(home, tmp_path)
    assert first["demo"] and first["hint"] and first["bars"] > 8 and first["project"] is None
    # after a project was saved, the next start opens it
    from app import settings
    from engine.project import write_json_atomic

    proj = tmp_path / "mine.furitsuke"
    write_json_atomic(proj, {"format": "furitsuke-project", "schema_version": 2,
                             "song": {"path": str(demo_paths().song_path)},
                             "library": {"path": str(demo_paths().library_path)}, "bars": []})
    settings.add_recent_project(str(proj))
    second = _start_and_report(home, tmp_path)
    assert second["project"] == str(proj.resolve()) and not second["demo"]
    assert second["title"].startswith("mine.furitsuke")
    # a song given on the command line wins
    third = _start_and_report(home, tmp_path, str(demo_paths().song_path))
    assert third["song"] == str(demo_paths().song_path) and third["project"] is None


def test_qt_options_go_to_qt_and_the_path_to_the_editor():
    args = app_main._parse(["-platform", "offscreen", "song.ogg", "-style", "fusion", "--demo"])
    assert args.path == "song.ogg" and args.demo and not args.smoke_test
    assert args.qt_args == ["-platform", "offscreen", "-style", "fusion"]


def test_excepthook_logs_the_traceback_and_shows_one_line(home, qtbot):
    from app.views.main_window import MainWindow

    win = MainWindow(interactive=False)
    qtbot.addWidget(win)
    failures = crash.Failures()
    hook = crash.make_excepthook(lambda: win, failures, smoke=False)
    try:
        raise ValueError("boom\nsecond line")
    except ValueError as err:
        hook(type(err), err, err.__traceback__)
    log = (home / "crash.log").read_text()
    assert "Traceback" in log and "boom" in log
    assert len(win.errors) == 1 and win.errors[0].startswith("Something went wrong: ValueError: boom")
    assert "\n" not in win.errors[0]
    win.undo_stack.setClean()
    win.close()
