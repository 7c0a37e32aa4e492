"""A group's jobs behave like every other job (issue 26; pytest-qt, on the built-in demo):
Generate of a group moves the progress bar and stops when cancelled, not only drops its result
at the end; an export asked while the dancers are being placed waits for them; the bars a
Generate left overlapping are measured in the job, not on the GUI thread.
"""
from __future__ import annotations

import pytest

from test_app_support import home  # noqa: F401

from app.models.engine_jobs import generate_job  # noqa: E402
from engine.errors import Cancelled  # noqa: E402
from engine.progress import Progress  # noqa: E402
from test_app_editor import model  # noqa: E402,F401  (the demo's library and song in a model)
from test_app_dancers import demo_window  # noqa: E402,F401  (the demo in a shown window)
from test_app_group_play import _three  # noqa: E402


def test_cancel_stops_a_group_generate_between_its_dancers(model):
    _three(model)
    _inputs, job = generate_job(model)
    codes = []

    def seen(fraction, message):
        codes.append(getattr(message, "code", message))
        if codes.count("progress.planning_dancer") == 2:
            progress.cancel()  # what the status bar's Cancel does, from the GUI thread

    progress = Progress(seen)
    with pytest.raises(Cancelled):
        job(progress)
    assert codes.count("progress.planning_dancer") == 2 and "progress.placing" not in codes


def test_the_progress_bar_moves_while_a_group_generates(demo_window):
    win = demo_window
    win.document.dancers.add()
    win.document.dancers.add()
    fractions = []
    win.document.jobs.jobProgress.connect(lambda f, _m: fractions.append(f))
    win.document.generate()
    assert win.wait_idle(300) and win.errors == []
    assert len(set(fractions)) >= 4 and fractions[-1] == 1.0, fractions
    assert any(0.0 < f < 0.5 for f in fractions) and any(0.5 < f < 1.0 for f in fractions)


def test_the_bars_a_generate_left_overlapping_are_measured_in_the_job(demo_window, monkeypatch):
    import threading

    from engine.group import evaluate

    win = demo_window
    win.document.dancers.add()
    win.document.dancers.add()
    assert win.wait_idle(120)
    m = win.model
    m.set_group({"formations": [{"bar": 0, "spots": [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [2.0, 0.0, 0.0]]}]})
    assert win.wait_idle(120)
    measured = []
    real = evaluate.overlap_bars

    def on_which_thread(group, bar_beats):
        measured.append(threading.current_thread() is threading.main_thread())
        return real(group, bar_beats)

    monkeypatch.setattr(evaluate, "overlap_bars", on_which_thread)
    win.document.generate()  # dancers 1 and 2 on one spot: an overlap left, its bars red
    assert win.wait_idle(300) and win.errors == []
    assert m.staged is not None and m.staged.solved.unsolved
    assert measured and not any(measured), measured  # never on the GUI thread
    assert m.staged_overlaps == m.staged.overlaps and m.staged_overlaps[(0, 1)]
    assert win.timeline.unsolved.marks()


def test_an_export_asked_while_the_dancers_are_placed_waits_for_them(demo_window, tmp_path):
    from test_app_group_play import _generated_trio, _line

    win = demo_window
    m = _generated_trio(win)
    said = []
    win.prompter.info = said.append
    m.set_group({"formations": [{"bar": 0, "spots": _line(3, spacing=2.4)}]})  # a staging asked for
    assert not win.document.group_play.is_current()
    win.export_dance(str(tmp_path / "dance.vmd"), "vmd", {}, "all")  # before the dancers are placed again
    assert win.wait_idle(300) and win.errors == [], win.errors
    assert said[0] == "Exporting once the dancers are placed on the stage…", said
    assert said[-1] == f"Exported {tmp_path / 'dance'}", said
    assert sorted(p.name for p in (tmp_path / "dance").iterdir()) == ["Dancer 1.vmd", "Dancer 2.vmd", "Dancer 3.vmd"]
    ours = {p.name: p.read_bytes() for p in (tmp_path / "dance").iterdir()}
    from engine.cli import main as cli_main

    assert win.save_project(tmp_path / "trio.furitsuke")  # the new formation's, as furitsuke export writes it
    assert cli_main(["export", str(tmp_path / "trio.furitsuke"), "--dancer", "all", "--format", "vmd",
                     "--out", str(tmp_path / "cli")]) == 0
    assert ours == {p.name: p.read_bytes() for p in (tmp_path / "cli").iterdir()}
