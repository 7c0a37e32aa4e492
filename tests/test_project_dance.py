"""One project, one dance: the editor and the command line rebuild the same frames (issue 22, item 1).

A project with beat-grid edits, locked bars, a search history and a non-default
music weight is saved by the editor, opened again there (the dance rebuilt on
open) and exported by ``furitsuke export``: the motions are equal bit for bit,
and so are the two VRMA files.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from test_app_support import close_window, home  # noqa: F401  (sets QT_QPA_PLATFORM)

from app.views.beat_grid_editor import BeatGridEditor  # noqa: E402
from app.views.main_window import MainWindow  # noqa: E402


def _project_with_everything(win, path, edits):
    """The demo with grid ``edits`` ("move": bar 3's downbeat later; "tempo": a slower tempo from bar 6 on, so
    more bars), a locked user bar, searches with marks, then Generate; saved to ``path``."""
    win.document.load_demo()
    assert win.wait_idle(300) and win.model.ready, win.errors
    m = win.model
    win.document.set_settings({"music_weight": 0.5})
    grid = BeatGridEditor(m, win.undo_stack.push, None, lambda: 0.0)
    b = np.asarray(m.song.beats)
    i = int(np.argmin(np.abs(b - m.song.bar_beats[2, 0])))
    assert grid.move_beat(i, float(b[i] + 0.08))  # bar 3 starts later
    if "tempo" in edits:
        assert grid.tempo_from_bar(5, 96.0)
    m.set_selection(3)
    assert win.wait_idle(60)
    page = m.searches.page(3)
    win.document.mark(page[0], True)
    win.document.mark(page[1], True, "bad")
    win.document.search()
    assert win.wait_idle(60)
    m.set_selected_candidate(m.searches.page(3)[2])
    win.document.set_candidate()
    win.document.lock(True)
    win.document.generate()
    assert win.wait_idle(120) and m.dance is not None, win.errors
    assert win.save_project(path), win.errors
    d = json.loads(path.read_text())
    assert len(d["grid"]["edits"]) == len(edits) and d["dancers"][0]["bars"][3]["locked"] and d["dancers"][0]["sessions"]["3"]["session"]["history"]
    assert d["dancers"][0]["dance"]["generated"]


def _difference(a, b) -> str:
    """How far apart two motions of the same length are: root and joint positions (cm), rotations."""
    from engine.motion.skeleton import forward_kinematics

    pa, _ = forward_kinematics(a.skeleton, a.root_pos, a.local_rot)
    pb, _ = forward_kinematics(b.skeleton, b.root_pos, b.local_rot)
    return (f"root positions differ by up to {np.abs(a.root_pos - b.root_pos).max() * 100:.2f} cm, joints by "
            f"{np.linalg.norm(pa - pb, axis=-1).max() * 100:.2f} cm, quaternion components by "
            f"{np.abs(a.local_rot - b.local_rot).max():.3g}")


@pytest.fixture(params=[("move",), ("move", "tempo")], ids=["moved-beat", "moved-beat-and-tempo"])
def saved_project(request, qtbot, home, tmp_path):
    win = MainWindow(interactive=False)
    qtbot.addWidget(win)
    path = tmp_path / "p.furitsuke"
    try:
        _project_with_everything(win, path, request.param)
        win.document.open_project(str(path))  # the editor's own way in: read, song, library, dance rebuilt
        assert win.wait_idle(120) and win.model.dance is not None and win.errors == [], win.errors
        yield win, path
    finally:
        close_window(win)


def test_the_command_line_exports_the_editor_s_dance_bit_for_bit(saved_project, tmp_path):
    from engine.cli import main
    from engine.cli.export import load_dance

    win, path = saved_project
    ours = win.model.dance.motion
    theirs = load_dance(str(path))
    assert ours.n_frames == theirs.n_frames and ours.fps == theirs.fps
    same = np.array_equal(ours.root_pos, theirs.root_pos) and np.array_equal(ours.local_rot, theirs.local_rot)
    assert same, _difference(ours, theirs)

    editor_file, cli_file = tmp_path / "editor.vrma", tmp_path / "cli.vrma"
    win.document.export_dance(str(editor_file), "vrma", {})
    assert win.wait_idle(60) and win.errors == [], win.errors
    assert main(["export", str(path), "--format", "vrma", "--out", str(cli_file)]) == 0
    assert editor_file.read_bytes() == cli_file.read_bytes()
