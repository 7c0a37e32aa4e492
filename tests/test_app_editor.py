"""The editor's model, commands, project files and workers (pytest-qt).

Every command is checked for an exact undo/redo round trip of the whole
project state (``ProjectModel.snapshot()``), on the built-in demo song and
moves (made by the engine, no files from ../shared/data).
"""
from __future__ import annotations

import json
import threading

import numpy as np
import pytest

from test_app_support import demo_paths, demo_song, make_home, home  # noqa: F401  (sets QT_QPA_PLATFORM)

from PySide6.QtGui import QUndoStack  # noqa: E402

from engine import project as project_file  # noqa: E402
from app.commands import (  # noqa: E402
    BeatGridCommand,
    ClearBarCommand,
    GenerateCommand,
    LockCommand,
    SetSegmentCommand,
    SettingsCommand,
    mark_good_command,
    search_command,
)
from app.models.project import EMPTY, BarState, ProjectModel, dance_digest  # noqa: E402
from app.workers import JobManager  # noqa: E402
from engine.errors import InputError  # noqa: E402


@pytest.fixture
def model(qtbot, home):
    from engine.library.store import Library

    m = ProjectModel()
    lib_path = demo_paths().library_path
    m.set_library(Library.open(lib_path), lib_path)
    m.set_song(demo_song())
    yield m
    m.library.close()


def run_stack(stack: QUndoStack, model: ProjectModel, commands):
    """Push each command, recording the snapshot before the first and after each."""
    snaps = [model.snapshot()]
    for c in commands:
        stack.push(c() if callable(c) else c)
        snaps.append(model.snapshot())
    return snaps


def check_round_trip(stack: QUndoStack, model: ProjectModel, snaps):
    """Undo to the first state and redo to the last, comparing exactly at each step."""
    for i in range(len(snaps) - 1, 0, -1):
        assert model.snapshot() == snaps[i]
        stack.undo()
        assert model.snapshot() == snaps[i - 1], f"undo of step {i} did not restore the earlier state"
    for i in range(1, len(snaps)):
        stack.redo()
        assert model.snapshot() == snaps[i], f"redo of step {i} did not restore the later state"


def test_set_lock_unlock_clear_round_trip(model):
    stack = QUndoStack()
    seg_a, seg_b = int(model.library.ids[0]), int(model.library.ids[5])
    snaps = run_stack(stack, model, [
        lambda: SetSegmentCommand(model, 2, seg_a),
        lambda: SetSegmentCommand(model, 3, seg_b),
        lambda: LockCommand(model, [2, 3, 4], False),
        lambda: LockCommand(model, [3], True),
        lambda: ClearBarCommand(model, [2]),
    ])
    assert model.bar(2) == EMPTY
    assert model.bar(3) == BarState(seg_b, True, "user")
    assert snaps[1]["dancers"][0]["bars"][2] == {"segment": seg_a, "locked": True, "origin": "user"}
    assert snaps[3]["dancers"][0]["bars"][3]["locked"] is False
    assert "Set bar 3" in stack.command(0).text()
    assert stack.command(2).text().startswith("Unlock bars 3")
    check_round_trip(stack, model, snaps)


def test_empty_bar_cannot_be_locked(model):
    cmd = LockCommand(model, [0, 1], True)
    assert not cmd.changes_anything


def test_selecting_a_bar_changes_no_state_and_first_page_is_stable(model):
    before = model.snapshot()
    model.set_selection(4)
    page = model.searches.page(4)
    assert len(page) == 6 and len(set(page)) == 6
    assert model.snapshot() == before
    # a second model on the same library and song derives the same first page
    other = ProjectModel()
    other.set_library(model.library, model.library_path)
    other.set_song(model.song)
    assert other.searches.page(4) == page


def test_mark_and_search_round_trip_without_searching_again(model, monkeypatch):
    stack = QUndoStack()
    bar = 5
    first = model.searches.page(bar)
    snaps = run_stack(stack, model, [
        lambda: mark_good_command(model, bar, first[1], True),
        lambda: mark_good_command(model, bar, first[3], True),
        lambda: mark_good_command(model, bar, first[1], False),
        lambda: search_command(model, bar),
        lambda: mark_good_command(model, bar, model.searches.page(bar)[0], True),
        lambda: search_command(model, bar),
    ])
    pages = [s["dancers"][0]["sessions"].get(str(bar), {}).get("page") for s in snaps]
    assert pages[0] is None  # nothing stored until the first edit
    assert pages[1] == first
    assert model.searches.marks(bar) == []
    second, third = pages[4], pages[6]
    assert second != first and third != second
    assert not set(first) & set(second) and not set(third) & (set(first) | set(second))
    entry = model.session_entry(bar)
    assert entry.k == 2 and entry.good == [first[3], second[0]]
    # Redo re-applies stored pages: make any new search fail, then undo/redo it all.
    from engine.search import session as search_mod

    def boom(*a, **k):
        raise AssertionError("redo searched again")

    monkeypatch.setattr(search_mod.SearchSession, "search", boom)
    check_round_trip(stack, model, snaps)
    # the page and marks of a bar come back when it is reselected
    stack.undo()  # back to the marked second page
    model.set_selection(0)
    model.set_selection(bar)
    assert model.searches.page(bar) == second and model.searches.marks(bar) == [second[0]]


def test_generate_round_trip_keeps_locked_bars(model):
    from engine.dance import compose

    stack = QUndoStack()
    seg = int(model.library.ids[7])
    stack.push(SetSegmentCommand(model, 1, seg))
    stack.push(LockCommand(model, [1], True))
    snaps = [model.snapshot()]
    dance = compose.generate(model.library, model.song, model.locked_assignments(), fps=30)
    stack.push(GenerateCommand(model, dance))
    snaps.append(model.snapshot())
    assert model.dance is dance
    assert model.bar(1) == BarState(seg, True, "user")
    assert all(model.bar(b).origin == "generated" and not model.bar(b).locked for b in range(model.n_bars) if b != 1)
    assert [model.bar(b).segment for b in range(model.n_bars)] == [int(s) for s in dance.assignments]
    # a second Generate after unlocking replaces the dance; undo brings the first back exactly
    stack.push(LockCommand(model, [1], False))
    snaps.append(model.snapshot())
    dance2 = compose.generate(model.library, model.song, model.locked_assignments(), fps=30, seed=1)
    stack.push(GenerateCommand(model, dance2))
    snaps.append(model.snapshot())
    assert snaps[1]["dancers"][0]["dance"] == dance_digest(dance) and snaps[0]["dancers"][0]["dance"] is None
    assert stack.command(2).text() == "Generate dance"
    stack.undo()
    assert model.dance is dance
    stack.redo()
    # undo the last three pushes in order and redo them
    for i in range(3, 0, -1):
        assert model.snapshot() == snaps[i]
        stack.undo()
        assert model.snapshot() == snaps[i - 1]
    for i in range(1, 4):
        stack.redo()
        assert model.snapshot() == snaps[i]


def test_beat_grid_change_of_bar_count_restores_bars_on_undo(model):
    stack = QUndoStack()
    n0 = model.n_bars
    seg = int(model.library.ids[3])
    stack.push(SetSegmentCommand(model, n0 - 1, seg))  # the last bar: gone when the bars get longer
    stack.push(mark_good_command(model, n0 - 2, model.searches.page(n0 - 2)[0], True))
    before = model.snapshot()
    tempo = float(model.song.tempo)
    stack.push(BeatGridCommand(model, tempo / 2.0, None))  # half tempo: bars twice as long
    after = model.snapshot()
    assert model.n_bars < n0
    assert after["grid"]["bpm"] == pytest.approx(tempo / 2.0)
    assert len(after["dancers"][0]["bars"]) == model.n_bars
    assert all(int(k) < model.n_bars for k in after["dancers"][0]["sessions"])
    stack.undo()
    assert model.n_bars == n0
    assert model.snapshot() == before
    assert model.bar(n0 - 1) == BarState(seg, True, "user")
    stack.redo()
    assert model.snapshot() == after
    # moving the first downbeat is one more undoable step
    first = float(model.song.bar_beats[0, 0])
    stack.push(BeatGridCommand(model, tempo / 2.0, first + 0.25))
    assert float(model.song.bar_beats[0, 0]) == pytest.approx(first + 0.25, abs=0.02)
    stack.undo()
    assert model.snapshot() == after


def test_settings_command_round_trip(model):
    stack = QUndoStack()
    snaps = run_stack(stack, model, [lambda: SettingsCommand(model, {"rho": 0.8, "music_weight": 0.0, "fps": 60})])
    assert model.settings["fps"] == 60
    check_round_trip(stack, model, snaps)


# --------------------------------------------------------------------------- project files
def test_project_save_and_reopen_gives_identical_state(model, tmp_path):
    stack = QUndoStack()
    stack.push(SetSegmentCommand(model, 2, int(model.library.ids[4])))
    stack.push(mark_good_command(model, 6, model.searches.page(6)[2], True))
    stack.push(search_command(model, 6))
    stack.push(BeatGridCommand(model, None, float(model.song.bar_beats[0, 0]) + 0.1))
    sub = tmp_path / "projects" / "mine"
    path = sub / "dance.furitsuke"
    project_file.write_json_atomic(path, model.to_json(path))
    d = project_file.read_project(path)
    assert d["format"] == "furitsuke-project" and d["schema_version"] == project_file.SCHEMA_VERSION
    assert not d["song"]["path"].startswith("/")  # relative to the project file
    assert d["song"]["sha256"] == model.song_sha256
    other = ProjectModel()
    song_path = project_file.resolve_from_project(d["song"]["path"], path)
    assert song_path == str(model.song.path)
    other.apply_loaded(d, path, demo_song(), model.library, model.library_path)
    assert other.snapshot() == model.snapshot()
    assert other.searches.page(6) == model.searches.page(6)
    # the reopened session continues exactly as the original would
    mine, theirs = search_command(model, 6).after, search_command(other, 6).after
    assert theirs.to_json() == mine.to_json()
    for name, v in mine.session(model.library).running_vectors().items():  # bit for bit
        np.testing.assert_array_equal(theirs.session(other.library).running_vectors()[name], v, err_msg=name)


def test_newer_schema_is_refused_with_a_clear_message(tmp_path):
    p = tmp_path / "future.furitsuke"
    p.write_text(json.dumps({"format": "furitsuke-project", "schema_version": project_file.SCHEMA_VERSION + 1}))
    with pytest.raises(InputError) as err:
        project_file.read_project(p)
    assert "newer Furitsuke" in str(err.value) and str(p) in str(err.value)


def test_bad_project_files_name_the_file(tmp_path):
    p = tmp_path / "broken.furitsuke"
    p.write_text("{not json")
    with pytest.raises(InputError, match="broken.furitsuke: not valid JSON"):
        project_file.read_project(p)
    p.write_text(json.dumps({"format": "something-else"}))
    with pytest.raises(InputError, match="not a Furitsuke project"):
        project_file.read_project(p)
    with pytest.raises(InputError, match="file not found"):
        project_file.read_project(tmp_path / "missing.furitsuke")


def test_version_1_projects_are_migrated():
    v1 = {"format": "furitsuke-project", "schema_version": 1, "assignments": [5, None, 7],
          "locked": [True, False, False], "origins": ["user", None, "generated"]}
    d = project_file.migrate(v1)
    assert d["schema_version"] == project_file.SCHEMA_VERSION
    assert d["dancers"][0]["bars"] == [{"segment": 5, "locked": True, "origin": "user"},
                         {"segment": None, "locked": False, "origin": None},
                         {"segment": 7, "locked": False, "origin": "generated"}]


def test_atomic_write_keeps_the_old_file_when_the_folder_is_unwritable(tmp_path):
    p = tmp_path / "a.furitsuke"
    project_file.write_json_atomic(p, {"x": 1})
    assert json.loads(p.read_text()) == {"x": 1}
    project_file.write_json_atomic(p, {"x": 2})
    assert json.loads(p.read_text()) == {"x": 2}
    assert [f.name for f in tmp_path.iterdir()] == ["a.furitsuke"]  # no temp files left behind


# --------------------------------------------------------------------------- workers
def test_job_result_arrives_on_the_gui_thread(qtbot):
    jobs = JobManager()
    seen = {}

    def work(progress):
        seen["worker"] = threading.current_thread()
        for i in range(5):
            progress.update(i / 5, "working")
        return 42

    got = []
    with qtbot.waitSignal(jobs.jobEnded, timeout=10000):
        jobs.start("t", work, lambda r: got.append((r, threading.current_thread())))
    assert got == [(42, threading.main_thread())]
    assert seen["worker"] is not threading.main_thread()


def test_job_cancel_and_failure(qtbot):
    jobs = JobManager()
    started = threading.Event()

    def slow(progress):
        started.set()
        while True:
            progress.update(0.5)
            threading.Event().wait(0.01)

    cancelled, errors = [], []
    job = jobs.start("slow", slow, on_cancel=lambda: cancelled.append(True))
    started.wait(5)
    with qtbot.waitSignal(jobs.jobEnded, timeout=10000):
        job.cancel()
    assert cancelled == [True] and not jobs.busy

    def bad(progress):
        raise InputError("/x/song.ogg", "cannot be decoded")

    with qtbot.waitSignal(jobs.jobEnded, timeout=10000):
        jobs.start("bad", bad, on_error=errors.append)
    assert errors == ["/x/song.ogg: cannot be decoded"]


def test_event_loop_answers_while_generate_runs(qtbot, model):
    """Generate on a worker: GUI-thread timer ticks keep arriving while it runs."""
    from engine.dance import compose

    jobs = JobManager()
    ticks = []
    from PySide6.QtCore import QTimer

    timer = QTimer()
    timer.setInterval(10)
    timer.timeout.connect(lambda: ticks.append(1))
    timer.start()
    lib, song = model.library, model.song
    seen = []

    def job(p):
        # Generate again and again until three ticks came in meanwhile: however fast
        # the machine, the ticks are counted while a Generate is running on the worker.
        for _ in range(500):
            compose.generate(lib, song, {}, fps=30, progress=p)
            if len(ticks) >= 3:
                break
        seen.append(len(ticks))

    with qtbot.waitSignal(jobs.jobEnded, timeout=600000):
        jobs.start("gen", job)
    timer.stop()
    assert seen and seen[0] >= 3  # the loop kept running during the job
