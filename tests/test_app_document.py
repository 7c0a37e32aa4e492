"""The document controller (app/document.py) and the recovery store (app/recovery.py).

- every way a document arrives (new, open project, open song, import BVH away
  from the demo, the demo, restore after a crash) ends in the same state: an
  empty undo stack, the right modified mark, the recovery file present exactly
  when there are unsaved changes, the right demo flag, one ``projectLoaded``;
- what is left of the previous document after it: no waveform of the old
  song after New Project, no job progress behind a failed song's error;
- the recovery store, without a window.
"""
from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np
import pytest
from PySide6.QtGui import QImage

from test_app_support import close_window, demo_paths, home  # noqa: F401  (sets QT_QPA_PLATFORM)

from app import settings as app_settings  # noqa: E402
from app.recovery import RecoveryStore  # noqa: E402


@pytest.fixture
def win(qtbot, home):  # noqa: F811
    from app.views.main_window import MainWindow

    w = MainWindow(interactive=False)
    qtbot.addWidget(w)
    w.resize(1200, 800)
    w.show()
    w.document.load_demo()
    assert w.wait_idle(300) and w.model.ready, w.errors
    yield w
    close_window(w)


def _edit(win):
    """One undoable edit (a candidate set on bar 1), so there is something to lose."""
    m = win.model
    m.set_selection(0)
    m.set_selected_candidate(m.searches.page(0)[0])
    win.document.set_candidate()
    assert win.undo_stack.count() == 1 and win.is_modified()


def _saved_project(win, tmp_path) -> Path:
    path = tmp_path / "saved.furitsuke"
    assert win.save_project(path), win.errors
    return path


def _a_small_bvh(tmp_path) -> Path:
    """One of the demo's own moves, copied (importing all of them takes a while)."""
    src = sorted(demo_paths().moves_dir.glob("*.bvh"))[0]
    dst = tmp_path / "one" / src.name
    dst.parent.mkdir()
    dst.write_bytes(src.read_bytes())
    return dst.parent


# name: (how it arrives, modified after it, demo after it)
ARRIVALS = {
    "new project": (lambda w, t: w.document.new_project(), False, False),
    "open project": (lambda w, t: w.document.open_project(str(t["project"])), False, False),
    "open song, untitled": (
        lambda w, t: (w.model.set_project_path(None), w.document.open_song(str(demo_paths().song_path))),
        False, False),
    "open song into a saved project": (
        lambda w, t: (w.model.set_project_path(t["project"]), w.document.open_song(str(demo_paths().song_path))),
        True, False),
    "import BVH away from the demo": (lambda w, t: w.document.import_bvh([str(t["bvh"])]), False, False),
    "the demo": (lambda w, t: w.document.load_demo(), False, True),
    "restore after a crash": (lambda w, t: w.document.restore_recovery(t["recovery"]), True, False),
}


@pytest.mark.parametrize("how", list(ARRIVALS))
def test_every_way_a_document_arrives_ends_the_same(win, tmp_path, how):
    arrive, modified, demo = ARRIVALS[how]
    things = {"project": _saved_project(win, tmp_path), "bvh": _a_small_bvh(tmp_path)}
    if how == "import BVH away from the demo":
        win.model.set_project_path(None)  # the demo's own library, unsaved, as after start
        win.model.set_demo(True)
    _edit(win)
    things["recovery"] = json.loads(app_settings.recovery_path().read_text())
    loaded = []
    win.document.projectLoaded.connect(lambda: loaded.append(True))
    arrive(win, things)
    assert win.wait_idle(300), how
    assert win.errors == [], win.errors
    assert loaded == [True]
    assert win.undo_stack.count() == 0
    assert win.is_modified() == modified == win.isWindowModified()
    assert app_settings.recovery_path().exists() == modified
    assert win.model.is_demo == demo
    assert ("Demo" in win.windowTitle()) == (demo and not win.model.project_path)
    assert (win.model.n_bars > 0) == (how != "new project")


def _wave_pixels(timeline) -> int:
    """Pixels of the waveform's green (the axis and labels are grey, the bars other colours)."""
    img = timeline.grab().toImage().convertToFormat(QImage.Format_RGBA8888)
    a = np.frombuffer(img.constBits(), dtype=np.uint8).reshape(img.height(), img.bytesPerLine() // 4, 4)
    r, g, b = (a[..., i].astype(int) for i in range(3))
    return int(((g - r > 15) & (g - b > 10) & (g > 80)).sum())


def test_new_project_leaves_no_waveform_of_the_old_song(win, qtbot):
    qtbot.wait(50)
    assert _wave_pixels(win.timeline) > 2000  # the demo's waveform is drawn
    win.document.new_project()
    qtbot.wait(50)
    assert win.model.song is None
    assert _wave_pixels(win.timeline) < 50


def test_a_failed_song_leaves_no_job_progress_behind_its_error(win, qtbot, monkeypatch):
    import threading

    from PySide6.QtWidgets import QMessageBox

    from app.models import engine_jobs
    from engine.errors import InputError

    release = threading.Event()

    def song_job(path, cache_dir):
        def job(progress):
            release.wait(60)  # fails only once its progress and Cancel are on screen
            raise InputError(path, "cannot be decoded")
        return job

    seen = []

    def warning(parent, title, text):  # what is on screen while the error is read
        seen.append((text, win.job_progress.isVisible(), win.job_cancel.isVisible(), win.jobs.busy))

    monkeypatch.setattr(engine_jobs, "song_job", song_job)
    monkeypatch.setattr(QMessageBox, "warning", staticmethod(warning))
    win.prompter.interactive = True
    win.document.open_song("/x/broken.wav")
    qtbot.waitUntil(lambda: win.job_cancel.isVisible(), timeout=20000)
    release.set()
    qtbot.waitUntil(lambda: bool(seen), timeout=60000)
    win.prompter.interactive = False
    text, progress, cancel, busy = seen[0]
    assert "broken.wav" in text
    assert not progress and not cancel and not busy


# --------------------------------------------------------------------------- the recovery store, no window
@pytest.fixture
def store(tmp_path):
    return RecoveryStore(lambda: tmp_path / "recovery.json", lambda p: tmp_path / "copies" / (Path(p).name + ".json"))


def _project_doc(bars=3):
    return {"format": "furitsuke-project", "schema_version": 2, "song": None, "library": None,
            "bars": [{"segment": None, "locked": False, "origin": None}] * bars}


def test_recovery_is_written_read_and_cleared(store, tmp_path):
    assert store.read() is None and store.pending() is None
    assert store.write(_project_doc(), str(tmp_path / "p.furitsuke"))
    doc = store.pending()
    assert doc["format"] == "furitsuke-recovery" and doc["project_path"] == str(tmp_path / "p.furitsuke")
    assert doc["project"]["bars"] == _project_doc()["bars"]
    store.clear()
    assert not store.path.exists() and store.pending() is None
    store.clear()  # twice is fine


def test_a_recovery_older_than_its_projects_save_is_not_offered(store, tmp_path):
    proj = tmp_path / "p.furitsuke"
    assert store.write(_project_doc(), str(proj))
    proj.write_text("{}")
    later = time.time() + 10
    os.utime(proj, (later, later))
    assert store.pending() is None and store.read() is not None


def test_an_unusable_recovery_is_moved_aside_once(store):
    store.path.write_text('{"format": "furitsuke-recovery", "project": {"bars": "abc"}}')
    assert store.pending() is None
    assert not store.path.exists()
    assert len(list(store.path.parent.glob("recovery.json.unusable-*"))) == 1


def test_saved_copies_are_offered_for_their_own_project_only(store, tmp_path, monkeypatch):
    from app import recovery

    monkeypatch.setattr(recovery, "SAVED_COPIES", 2)
    for i in range(3):
        store.keep_saved_copy(str(tmp_path / f"p{i}.furitsuke"), _project_doc(i + 1))
        os.utime(tmp_path / "copies" / f"p{i}.furitsuke.json", (1000 + i, 1000 + i))
    store.keep_saved_copy(str(tmp_path / "p3.furitsuke"), _project_doc(4))
    assert sorted(p.name for p in (tmp_path / "copies").iterdir()) == ["p2.furitsuke.json", "p3.furitsuke.json"]
    doc = store.autosave_for(tmp_path / "p2.furitsuke")
    assert doc["saved"] and len(doc["project"]["bars"]) == 3
    assert store.autosave_for(tmp_path / "p0.furitsuke") is None  # no longer kept
    # the recovery file wins when it belongs to the project asked for
    store.write(_project_doc(7), str(tmp_path / "p2.furitsuke"))
    assert len(store.autosave_for(tmp_path / "p2.furitsuke")["project"]["bars"]) == 7
    assert len(store.autosave_for(tmp_path / "p3.furitsuke")["project"]["bars"]) == 4


# --------------------------------------------------------------------------- stale results, in one place
def test_a_result_that_no_longer_fits_is_dropped_by_the_job_manager(qtbot):
    import threading

    from app.workers import JobManager

    jobs = JobManager()
    rev = [0]
    release = threading.Event()
    done, stale = [], []

    def job(progress):
        release.wait(60)
        return "result"

    for change in (False, True):
        jobs.start("t", job, done.append, valid_while=lambda: rev[0], on_stale=lambda: stale.append(True))
        if change:
            rev[0] += 1  # what the job was computed from changed while it ran
        release.set()
        assert jobs.wait_idle(60)
        release.clear()
    assert done == ["result"] and stale == [True]


def test_each_stage_of_a_job_reaches_the_status_bar_at_once(qtbot):
    """Progress is forwarded at most 4 times a second, but never a new stage's name:
    dropped, the bar showed the last decoding figure while the beats were tracked."""
    from engine.messages import msg

    from app.workers import JobManager

    jobs = JobManager()
    seen = []
    jobs.jobProgress.connect(lambda f, m: seen.append((f, m)))

    def job(progress):
        for i in range(40):
            progress.update(0.96 * i / 40, msg("progress.decoding", "decoding"))
        progress.update(0.96, msg("progress.beats", "tracking beats"))
        progress.update(0.99, msg("progress.bars", "finding the bars"))
        return "song"

    jobs.start("Opening a song", job)
    assert jobs.wait_idle(60)
    qtbot.waitUntil(lambda: seen and seen[-1][0] == 0.99, timeout=5000)
    assert [m for _, m in seen][-2:] == ["tracking beats", "finding the bars"]
    assert len(seen) < 10  # the 40 decoding figures themselves are still thinned out


def test_a_quiet_job_is_not_shown_not_cancelled_and_its_failure_only_logged(qtbot, caplog):
    """start_quietly (the next press, prepared ahead): no status-bar job, not
    busy, Cancel leaves it alone, wait_idle waits for it, a bug is logged and
    not shown; on_end runs however it ended."""
    import threading

    from app.workers import JobManager

    jobs = JobManager()
    started, failed, ended = [], [], []
    jobs.jobStarted.connect(started.append)
    jobs.jobFailed.connect(lambda *a: failed.append(a))
    release, ran = threading.Event(), []

    def job(progress):
        release.wait(60)
        ran.append(True)

    jobs.start_quietly("ahead", job, on_end=lambda: ended.append("ok"))
    assert not jobs.busy
    jobs.cancel_all()
    release.set()
    assert jobs.wait_idle(60)
    assert ran == [True] and ended == ["ok"]
    with caplog.at_level("ERROR", logger="furitsuke.app"):
        jobs.start_quietly("ahead", lambda progress: 1 / 0, on_end=lambda: ended.append("bug"))
        assert jobs.wait_idle(60)
    assert ended == ["ok", "bug"] and "ZeroDivisionError" in caplog.text
    assert started == [] and failed == []


def test_the_model_revisions_change_with_what_they_name(win):
    m = win.model
    before = m.revision("song", "library", "locks", "settings:rho", "settings:music_weight", "session:2", "dance")
    m.set_settings({**m.settings, "rho": float(m.settings["rho"]) + 0.1})
    after = m.revision("song", "library", "locks", "settings:rho", "settings:music_weight", "session:2", "dance")
    assert [a != b for a, b in zip(before, after)] == [False, False, False, True, False, False, False]
    locks = m.revision("locks")
    _edit(win)  # a Set locks the bar
    assert m.revision("locks") != locks
    s2 = m.revision("session:2")
    m.set_session(3, m.searches.first_entry(3))
    assert m.revision("session:2") == s2 != m.revision("session:3")
    song = m.revision("song", "session:2")
    m.set_song(m.analysed_song)  # a new timeline: every bar's search goes
    assert all(a != b for a, b in zip(song, m.revision("song", "session:2")))
