"""Crash recovery.

- kill -9 the running editor after edits; the next start offers to restore
  them, and accepting brings every edit back exactly;
- kill -9 at a random moment during a stream of edits (seeded, the seed is
  printed; ``FURITSUKE_KILL_RUNS`` runs, default 3): the recovery file is always
  whole JSON and the restore brings back exactly some prefix of the edits;
- an uncaught exception (a Qt slot, a timer, the middle of an edit, a
  background job, a Python thread) first writes the recovery file with the
  latest edits, then logs the traceback to crash.log in the user's data folder,
  then shows one line saying where the log is (never a traceback).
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

from test_app_support import close_window, make_home

REPO = Path(__file__).resolve().parents[1]

EDITS = r'''
import json, os
from pathlib import Path
m = window.model
window.wait_idle()
m.set_selection(2)
page = m.searches.page(2)
window.document.mark(page[1], True)
window.search()
window.wait_idle()
m.set_selected_candidate(m.searches.page(2)[3])
window.document.set_candidate()
m.set_selection(5, 7)
m.set_selected_candidate(m.searches.page(5)[0])
window.document.set_candidate()
window.document.lock(False)
window.document.generate()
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
window.document.set_clean()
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


def _run_then_kill(tmp_path: Path, script: str):
    """Start the editor on the demo running ``script``, wait until it writes its
    ``.ready`` mark, then SIGKILL it. ``(home, dump script, before.json path)``."""
    home = make_home(tmp_path)
    run, dump = tmp_path / "script.py", tmp_path / "dump.py"
    run.write_text(script)
    dump.write_text(DUMP)
    before = tmp_path / "before.json"
    proc = _start(home, run, before, None, "--demo")
    _wait_for(before.with_suffix(".ready"), proc)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(30)
    assert proc.returncode == -signal.SIGKILL
    return home, dump, before


@pytest.fixture
def crashed(tmp_path):
    """An editor session on the demo, with edits, killed with SIGKILL."""
    home, dump, before = _run_then_kill(tmp_path, EDITS)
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
    # the demo as it opens: every bar generated, nothing set or locked by hand
    assert all(b["origin"] == "generated" and not b["locked"] for b in after["snapshot"]["dancers"][0]["bars"])
    assert not (home / "recovery.furitsuke.json").exists()


# --------------------------------------------------------------------------- the crash hook, in process
from app import crash  # noqa: E402
from app import settings as app_settings  # noqa: E402


@pytest.fixture
def demo_window(qtbot, tmp_path, monkeypatch):
    from app.views.main_window import MainWindow

    home = make_home(tmp_path)
    monkeypatch.setenv("FURITSUKE_HOME", str(home))
    win = MainWindow(interactive=False)
    qtbot.addWidget(win)
    win.document.load_demo()
    assert win.wait_idle(300) and win.model.ready, win.errors
    yield win
    close_window(win)


@pytest.fixture
def hooked(demo_window, monkeypatch):
    """The editor's excepthook installed, as app.main.run installs it."""
    failures = crash.Failures()
    hook = crash.make_excepthook(lambda: demo_window, failures, smoke=False)
    monkeypatch.setattr(sys, "excepthook", hook)
    return demo_window, failures


def _set(win, bar, seg):
    win.model.set_selection(bar)
    win.model.set_selected_candidate(seg)
    win.document.set_candidate()


def _recovered_bars(home: Path):
    doc = json.loads((home / "recovery.furitsuke.json").read_text())
    assert doc["format"] == "furitsuke-recovery"
    return doc["project"]["dancers"][0]["bars"]


def _check_report(win, home, what):
    """The traceback is in crash.log; the user saw one line naming the log."""
    log = (home / "crash.log").read_text()
    assert "Traceback" in log and what in log
    assert len(win.errors) == 1
    msg = win.errors[0]
    assert msg.startswith("Something went wrong: ") and what in msg and str(home / "crash.log") in msg
    assert "Traceback" not in msg and "\n" not in msg and "File \"" not in msg


def _run_in_timer(qtbot, fn):
    from PySide6.QtCore import QTimer

    done = []
    QTimer.singleShot(0, fn)
    QTimer.singleShot(20, lambda: done.append(True))
    qtbot.waitUntil(lambda: bool(done), timeout=10000)


@pytest.mark.qt_no_exception_capture
def test_exception_in_a_timer_saves_then_logs_then_says_one_line(hooked, qtbot):
    win, failures = hooked
    home = app_settings.data_dir()
    _set(win, 3, 11)
    _set(win, 8, 12)
    expected = [b.to_json() for b in win.model.bars()]
    (home / "recovery.furitsuke.json").unlink()  # so only the hook can have written it

    def explode():
        raise ZeroDivisionError("the timer exploded\nwith a second line")

    _run_in_timer(qtbot, explode)
    assert _recovered_bars(home) == expected
    _check_report(win, home, "the timer exploded")
    assert "second line" not in win.errors[0]
    assert len(failures.items) == 1


@pytest.mark.qt_no_exception_capture
def test_a_repeating_failure_shows_one_dialog_and_logs_each(hooked, qtbot, monkeypatch):
    """A slot failing on every emission (as a 60 Hz timer would) must not stack dialogs."""
    from app.views import prompter as mw

    win, failures = hooked
    dialogs = []
    monkeypatch.setattr(mw.QMessageBox, "warning", staticmethod(lambda parent, title, text: dialogs.append(text)))

    def broken_view():
        raise RuntimeError("a view failed on barsChanged")

    win.model.barsChanged.connect(broken_view)
    win.prompter.interactive = True
    try:
        for bar in (1, 2, 3):
            _run_in_timer(qtbot, lambda bar=bar: _set(win, bar, 5))
    finally:
        win.prompter.interactive = False
        win.model.barsChanged.disconnect(broken_view)
    assert (app_settings.data_dir() / "crash.log").read_text().count("RuntimeError: a view failed on barsChanged") == 3
    assert len(win.errors) == 3 and len(dialogs) == 1 and "a view failed" in dialogs[0]
    assert [b["segment"] for b in _recovered_bars(app_settings.data_dir())[1:4]] == [5, 5, 5]


@pytest.mark.qt_no_exception_capture
def test_exception_in_the_middle_of_an_edit_keeps_the_edit(hooked, qtbot, monkeypatch):
    """The model fails half-way through a range Set (one command over three bars):
    the recovery file has what the model holds, and the undo stack still records
    later edits (they are autosaved)."""
    win, failures = hooked
    home = app_settings.data_dir()
    m = win.model
    _set(win, 1, 5)
    real = m.set_bar_states

    def fails_half_way(changes, dancer=None):
        done = dict(sorted(changes.items())[:2])
        real(done, dancer)
        if len(done) < len(changes):
            raise RuntimeError("the model failed half-way")

    monkeypatch.setattr(m, "set_bar_states", fails_half_way)
    six = m.bar(6).segment  # as the demo opened
    m.set_selection(4, 6)
    m.set_selected_candidate(9)
    _run_in_timer(qtbot, win.document.set_candidate)
    monkeypatch.setattr(m, "set_bar_states", real)
    bars = _recovered_bars(home)
    assert bars == [b.to_json() for b in m.bars()]
    assert [bars[b]["segment"] for b in (1, 4, 5, 6)] == [5, 9, 9, six]  # up to the failure
    _check_report(win, home, "the model failed half-way")
    n = win.undo_stack.count()
    _set(win, 10, 13)
    assert win.undo_stack.count() == n + 1  # a new entry, recorded
    assert _recovered_bars(home)[10]["segment"] == 13


@pytest.mark.qt_no_exception_capture
def test_a_failing_recovery_save_does_not_stop_the_report(hooked, qtbot, monkeypatch):
    win, failures = hooked
    home = app_settings.data_dir()
    _set(win, 2, 7)
    good = (home / "recovery.furitsuke.json").read_bytes()

    def broken_to_json(*a, **k):
        raise ValueError("the model is half-changed")

    monkeypatch.setattr(win.model, "to_json", broken_to_json)
    _run_in_timer(qtbot, lambda: 1 / 0)
    assert (home / "recovery.furitsuke.json").read_bytes() == good  # the last good autosave is kept whole
    _check_report(win, home, "ZeroDivisionError")
    assert "recovery file could not be updated" in (home / "crash.log").read_text()


@pytest.mark.qt_no_exception_capture
def test_a_hook_that_fails_itself_does_not_recurse(hooked, qtbot, monkeypatch, capsys):
    win, failures = hooked
    monkeypatch.setattr(win, "show_error", lambda *a, **k: 1 / 0)
    _run_in_timer(qtbot, lambda: [][1])
    assert "IndexError" in capsys.readouterr().err  # said on stderr instead
    assert "IndexError" in (app_settings.data_dir() / "crash.log").read_text()


def test_a_bug_in_a_background_job_is_reported_like_a_crash(demo_window, qtbot):
    win = demo_window
    home = app_settings.data_dir()
    _set(win, 5, 21)
    expected = [b.to_json() for b in win.model.bars()]
    (home / "recovery.furitsuke.json").unlink()

    def job(progress):
        raise KeyError("a worker bug")

    win.jobs.start("Testing", job, lambda r: None)
    assert win.wait_idle(30)
    assert _recovered_bars(home) == expected
    log = (home / "crash.log").read_text()
    assert "Traceback" in log and "a worker bug" in log and "'Testing'" in log
    assert len(win.errors) == 1 and "a worker bug" in win.errors[0] and str(home / "crash.log") in win.errors[0]
    assert "Traceback" not in win.errors[0]
    # bad input is not a crash: no log entry, the message as it is
    win.errors.clear()
    from engine.errors import InputError

    def bad(progress):
        raise InputError("/x/song.ogg", "cannot be decoded")

    errors = []
    win.jobs.start("Bad", bad, on_error=errors.append)
    assert win.wait_idle(30)
    assert errors == ["/x/song.ogg: cannot be decoded"] and "song.ogg" not in (home / "crash.log").read_text()


# --------------------------------------------------------------------------- the crash hook, end to end
CRASH = r'''
import json, os, threading
from pathlib import Path
from PySide6.QtCore import QTimer
out = Path(os.environ["FURITSUKE_TEST_OUT"])
shown = []
window.show_error = lambda message, *a, **k: shown.append(str(message))
m = window.model
window.wait_idle()
for bar, seg in ((2, 9), (6, 14), (11, 30)):
    m.set_selection(bar)
    m.set_selected_candidate(seg)
    window.document.set_candidate()

def explode():
    raise RuntimeError("a slot exploded")

def in_thread():
    raise OSError("a thread exploded")

def report():
    out.write_text(json.dumps({"snapshot": m.snapshot(), "shown": shown}))
    out.with_suffix(".ready").write_text("ok")

def thread_then_report():
    threading.Thread(target=in_thread).start()
    QTimer.singleShot(500, report)

QTimer.singleShot(0, explode)
QTimer.singleShot(100, thread_then_report)
'''


@pytest.mark.slow
def test_uncaught_exceptions_in_the_running_editor_then_sigkill_restore(tmp_path):
    """The real start-up installs the hooks: a slot's and a thread's exceptions are
    logged and shown as one line each; after a kill the edits come back."""
    home, dump, before = _run_then_kill(tmp_path, CRASH)
    seen = json.loads(before.read_text())
    assert len(seen["shown"]) == 2, seen["shown"]
    assert "a slot exploded" in seen["shown"][0] and "a thread exploded" in seen["shown"][1]
    for msg in seen["shown"]:
        assert str(home / "crash.log") in msg and "Traceback" not in msg and "\n" not in msg
    log = (home / "crash.log").read_text()
    assert log.count("Traceback") == 2 and "a slot exploded" in log and "a thread exploded" in log
    after_path = tmp_path / "after.json"
    proc = _start(home, dump, after_path, "yes")
    proc.wait(240)
    assert proc.returncode == 0, proc.stdout.read().decode(errors="replace")[-3000:]
    after = json.loads(after_path.read_text())
    assert after["snapshot"]["dancers"][0]["bars"] == seen["snapshot"]["dancers"][0]["bars"]
    assert [after["snapshot"]["dancers"][0]["bars"][b]["segment"] for b in (2, 6, 11)] == [9, 14, 30]


# --------------------------------------------------------------------------- SIGKILL at a random moment
def drive_edits(window, seed, limit, report):
    """A seeded stream of edits (Set on a bar or a range, Lock, Unlock, Clear) made
    through the window's own actions; ``report(k)`` after the k-th has returned
    (its autosave is written by then). Also run inside the editor (the source is
    copied into its test script)."""
    import random

    from PySide6.QtWidgets import QApplication

    m = window.model
    ids = [int(i) for i in m.library.ids]
    rng = random.Random(seed)
    for k in range(1, limit + 1):
        op = rng.choice(("set", "set", "set", "lock", "unlock", "clear"))
        a = rng.randrange(m.n_bars)
        b = min(m.n_bars - 1, a + rng.choice((0, 0, 0, 1, 3)))
        seg = ids[rng.randrange(len(ids))]
        m.set_selection(a, b)
        if op == "set":
            m.set_selected_candidate(seg)
            window.document.set_candidate()
        elif op == "lock":
            window.document.lock(True)
        elif op == "unlock":
            window.document.lock(False)
        else:
            window.document.clear()
        report(k)
        if k % 10 == 0:
            QApplication.processEvents()  # the window goes on drawing, as it would


STREAM = r'''
import os, sys
from pathlib import Path
out = Path(os.environ["FURITSUKE_TEST_OUT"])
window.wait_idle()

def report(k):
    print(k, flush=True)
    if k == 5:
        out.with_suffix(".ready").write_text("ok")

window.model.set_song(window.model._base_song)  # from empty bars, as the reference (the demo opens danced)
window.undo_stack.clear()
drive_edits(window, int(os.environ["FURITSUKE_TEST_SEED"]), 100000, report)
out.with_suffix(".finished").write_text("ok")
'''


def _kill_runs() -> int:
    return max(1, int(os.environ.get("FURITSUKE_KILL_RUNS", "3")))


@pytest.mark.slow
def test_sigkill_at_a_random_moment_restores_a_prefix_of_the_edits(tmp_path, qtbot, monkeypatch):
    """Edits stream in; SIGKILL at a random moment; the recovery file read at any
    time is whole JSON; the restore brings back exactly the state after the last
    edit the editor reported (or the one after it, if its autosave had landed)."""
    import inspect
    import random

    from app.views.main_window import MainWindow

    runs = _kill_runs()
    base = int(os.environ.get("FURITSUKE_KILL_SEED", random.SystemRandom().randrange(1 << 30)))
    print(f"\nSIGKILL runs: {runs}, seed {base} (FURITSUKE_KILL_SEED={base} repeats them)")
    script = tmp_path / "stream.py"
    script.write_text(inspect.getsource(drive_edits) + STREAM)
    dump = tmp_path / "dump.py"
    dump.write_text(DUMP)

    # the reference: the same stream in this process, state after each edit
    for sub in ["reference"] + [f"run{i}" for i in range(runs)]:
        (tmp_path / sub).mkdir()
    monkeypatch.setenv("FURITSUKE_HOME", str(make_home(tmp_path / "reference")))
    ref = MainWindow(interactive=False)
    qtbot.addWidget(ref)
    ref.document.load_demo()
    assert ref.wait_idle(300) and ref.model.ready
    ref.model.set_song(ref.model._base_song)  # empty bars, as the stream starts (the demo opens danced)
    initial = ref.model.snapshot()
    opening_bars, opening_dance = ref.model.bars(), ref.model.dance  # the demo opens with its dance

    def states(seed, upto):
        ref.model.set_bar_states(dict(enumerate(opening_bars)))
        ref.model.set_dance(opening_dance)
        ref.undo_stack.clear()
        seen = [ref.model.snapshot()["dancers"][0]["bars"]]
        drive_edits(ref, seed, upto, lambda k: seen.append(ref.model.snapshot()["dancers"][0]["bars"]))
        return seen

    results = []
    try:
        for run in range(runs):
            seed = base + run
            rng = random.Random(seed)
            home = make_home(tmp_path / f"run{run}")
            out = tmp_path / f"run{run}.json"
            log = tmp_path / f"run{run}.log"
            env = dict(os.environ, FURITSUKE_HOME=str(home), FURITSUKE_TEST_SCRIPT=str(script),
                       FURITSUKE_TEST_OUT=str(out), FURITSUKE_TEST_SEED=str(seed), QT_QPA_PLATFORM="offscreen",
                       PYTHONPATH=str(REPO))
            env.pop("FURITSUKE_RESTORE", None)
            with open(log, "wb") as f:  # a file, not a pipe: the stream must never block on its output
                proc = subprocess.Popen([sys.executable, "-m", "app.main", "--demo"], cwd=str(REPO), env=env,
                                        stdout=f, stderr=subprocess.STDOUT)
            try:
                _wait_for(out.with_suffix(".ready"), proc)
                recovery = home / "recovery.furitsuke.json"
                deadline = time.monotonic() + rng.uniform(0.05, 2.5)
                reads = 0
                while time.monotonic() < deadline:  # whenever it is read, the file is whole
                    try:
                        text = recovery.read_text()
                    except FileNotFoundError:  # an undo back to the saved state removes it (nothing unsaved)
                        time.sleep(0.005)
                        continue
                    doc = json.loads(text)
                    assert doc["format"] == "furitsuke-recovery"
                    reads += 1
                    time.sleep(0.005)
                os.kill(proc.pid, signal.SIGKILL)
                proc.wait(30)
            finally:
                if proc.poll() is None:
                    proc.kill()
                    proc.wait(30)
            lines = [ln for ln in log.read_text(errors="replace").split() if ln.isdigit()]
            last = int(lines[-1])
            saved = json.loads((home / "recovery.furitsuke.json").read_text())["project"]["dancers"][0]["bars"]
            after_path = tmp_path / f"run{run}.after.json"
            proc = _start(home, dump, after_path, "yes")
            try:
                proc.wait(240)
            finally:
                if proc.poll() is None:
                    proc.kill()
            assert proc.returncode == 0, proc.stdout.read().decode(errors="replace")[-3000:]
            after = json.loads(after_path.read_text())
            assert after["errors"] == [] and after["modified"]
            restored = after["snapshot"]
            assert restored["dancers"][0]["bars"] == saved
            unchanged = lambda snap: {**{k: v for k, v in snap.items() if k not in ("dancers", "song_path", "library_path")},  # noqa: E731
                                      "dancers": [{k: v for k, v in d.items() if k != "bars"} for d in snap["dancers"]]}
            assert unchanged(restored) == unchanged(initial)  # only bars were edited
            expected = states(seed, last + 1)
            matches = [k for k in (last, last + 1) if expected[k] == restored["dancers"][0]["bars"]]
            assert matches, f"seed {seed}: the restored bars are not the state after edit {last} or {last + 1}"
            results.append((seed, last, matches[0], reads))
    finally:
        ref.undo_stack.setClean()
        ref.close()
    print("SIGKILL runs (seed, last edit reported, edit restored, whole reads of the recovery file): "
          + ", ".join(map(str, results)))
    assert len(results) == runs
