"""The editor's group playback (issue 26; pytest-qt, on the built-in demo song and moves):
Generate of a group goes through ``engine.group.group.generate_group`` with the model's modes,
formations and locked bars; the staged group (``model.staged``) follows the group settings and
the dances, on a worker, stale results dropped; a saved group opens staged; the unsolved
overlaps are red on the timeline with their reason, translated; File ▸ Export writes the
current dancer or every one, as ``furitsuke export --dancer`` does.
"""
from __future__ import annotations

import pytest

from test_app_support import home  # noqa: F401

from PySide6.QtGui import QUndoStack  # noqa: E402

from app import i18n  # noqa: E402
from app.commands import AddDancerCommand, SetSegmentCommand  # noqa: E402
from app.models.engine_jobs import generate_job  # noqa: E402
from engine.group.group import GroupDance  # noqa: E402
from engine.progress import Progress  # noqa: E402
from test_app_editor import model  # noqa: E402,F401  (the demo's library and song in a model)
from test_app_dancers import demo_window  # noqa: E402,F401  (the demo in a shown window)


def _line(n, spacing=1.6):
    return [[(i - (n - 1) / 2) * spacing, 0.0, 0.0] for i in range(n)]


def _three(m, stack=None) -> None:
    stack = stack or QUndoStack()
    for _ in range(2):
        stack.push(AddDancerCommand(m))


def test_generate_of_a_group_follows_the_modes_formations_and_locked_bars(model):
    m = model
    _three(m)
    seg = int(m.library.ids[11])
    m.set_current_dancer(2)
    QUndoStack().push(SetSegmentCommand(m, 12, seg))  # dancer 3's bar 13, outside the unison: kept
    m.set_group({"modes": [{"first": 0, "last": 7, "dancers": [0, 1, 2], "mode": "unison", "leader": 0}],
                 "formations": [{"bar": 0, "spots": _line(3)},
                                {"bar": 8, "spots": [[0.0, -1.5, 0.0], [-1.5, 1.0, 0.0], [1.5, 1.0, 0.0]]}]})
    (_lib, _song, locked), job = generate_job(m)
    group = job(Progress())
    assert isinstance(group, GroupDance) and [x.name for x in group.dancers] == m.dancer_names()
    rows = [[int(s) for s in x.dance.assignments] for x in group.dancers]
    assert rows[1][:8] == rows[0][:8] and rows[2][:8] == rows[0][:8]  # unison: the leader's moves
    assert rows[1][8:] != rows[0][8:]  # each their own after it
    assert rows[2][12] == seg and locked[2] == {12: seg}
    assert [f.bar for f in group.formations] == [0, 8]
    # the spots the dancers stand on at the start and after the formation change
    fps = group.fps
    after = int(round(m.bar_time(10)[0] * fps))
    hips = [x.motion.root_pos for x in group.dancers]
    assert hips[0][after, 2] < hips[1][after, 2] - 1.0  # dancer 1 went upstage (-z), the others to the front


def _generated_trio(win):
    win.document.dancers.add()
    win.document.dancers.add()
    win.document.generate()
    assert win.wait_idle(300) and win.errors == []
    return win.model


def test_generate_stages_the_group_and_the_viewport_plays_every_dancer(demo_window):
    win = demo_window
    said = []
    win.prompter.info = said.append
    m = _generated_trio(win)
    g = m.staged
    assert isinstance(g, GroupDance) and [x.name for x in g.dancers] == m.dancer_names()
    assert [x.dance for x in g.dancers] == [m.dancer(k).dance for k in range(3)]  # the dances Generate set
    assert win.document.group_play.is_current()
    assert said[-1].startswith("3 dancers generated;"), said
    # the current dancer (the last added) is the main figure; the others are companions in their colours
    v = win.viewport
    assert v.motion() is g.dancers[2].motion and len(v.companions) == 2
    assert v.names() == [(g.dancers[k].name, g.dancers[k].colour) for k in (2, 0, 1)]
    m.set_current_dancer(0)
    assert v.motion() is g.dancers[0].motion and [n for n, _ in v.names()] == ["Dancer 1", "Dancer 2", "Dancer 3"]
    assert win.act_dancer_names in win.view_menu.actions() and win.act_dancer_names.isChecked()
    win.act_dancer_names.trigger()  # View ▸ Dancer Names off
    assert v.names() == [] and len(v.companions) == 2
    from app import settings as app_settings

    assert not app_settings.dancer_names_shown()
    # Generate undone: the dances go, and with them the group
    win.undo_stack.undo()
    assert win.wait_idle(60) and m.staged is None and len(v.companions) == 0


def test_a_formation_change_stages_again_on_the_same_moves_and_stale_stagings_are_dropped(demo_window, qtbot):
    win = demo_window
    m = _generated_trio(win)
    first, edits = m.staged, win.undo_stack.count()
    moves = [[int(s) for s in m.dancer(k).dance.assignments] for k in range(3)]
    seen = []
    m.stagedChanged.connect(lambda: seen.append(m.staged))
    wide = {"formations": [{"bar": 0, "spots": _line(3, 3.0)}]}
    m.set_group(wide)
    qtbot.waitUntil(lambda: win.jobs.busy, timeout=5000)  # the staging of `wide` is running
    narrow = {"formations": [{"bar": 0, "spots": _line(3, 2.0)}]}
    m.set_group(narrow)  # before it is done: its result is stale
    assert win.wait_idle(120) and win.errors == []
    assert seen and all(s is not None for s in seen)
    xs = [float(s[0].motion.root_pos[0, 0] - s[2].motion.root_pos[0, 0]) for s in [x.dancers for x in seen]]
    assert len(seen) == 1 and xs[0] == pytest.approx(-4.0, abs=0.5), xs  # only the last settings were staged
    again = m.staged
    assert again is not first
    assert [[int(s) for s in x.dance.assignments] for x in again.dancers] == moves  # nothing planned again
    assert win.undo_stack.count() == edits  # staging is no edit


def test_one_dancer_is_not_staged_and_plays_as_before(demo_window):
    win = demo_window
    win.document.generate()
    assert win.wait_idle(120)
    assert win.model.staged is None and len(win.viewport.companions) == 0
    assert win.viewport.motion() is win.model.dance.motion


def test_a_saved_group_opens_staged(demo_window, tmp_path):
    win = demo_window
    m = _generated_trio(win)
    path = tmp_path / "trio.furitsuke"
    assert win.save_project(path)
    win.document.load_demo()
    assert win.wait_idle(300) and m.n_dancers == 1 and m.staged is None
    win.document.open_project(str(path))
    assert win.wait_idle(300) and win.errors == []
    assert m.n_dancers == 3 and isinstance(m.staged, GroupDance) and win.document.group_play.is_current()
    assert len(win.viewport.companions) == 2


def test_an_overlap_left_is_red_in_both_rows_with_its_reason_in_the_language(demo_window):
    win = demo_window
    m = _generated_trio(win)
    assert win.timeline.unsolved.items == []
    same = {"formations": [{"bar": 0, "spots": [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [2.0, 0.0, 0.0]]}]}
    said = []
    win.prompter.info = said.append
    m.set_group(same)  # dancers 1 and 2 given one spot: nothing keeps them apart
    assert win.wait_idle(120) and win.errors == []
    assert said and said[-1].endswith("left, red on the timeline"), said  # the re-staging says what stayed
    unsolved = m.staged.solved.unsolved
    assert unsolved and {tuple(u.pair) for u in unsolved} == {(0, 1)} and unsolved[0].reason == "same_spot"
    marks = win.timeline.unsolved.marks()
    assert {d for d, _b, _t in marks} == {0, 1}
    # red wherever their bodies touch, measured here on the staged motions, frame by frame
    import numpy as np
    from engine.group import bodies as bd

    g = m.staged
    frames = bd.overlap_frames(bd.body(g.dancers[0].motion), bd.body(g.dancers[1].motion))
    touching = set((np.searchsorted(m.song.bar_beats[:, 0], frames / g.fps, side="right") - 1).tolist()) - {-1}
    red = {b for _d, b, _t in marks}
    assert red == touching | {u.bar for u in unsolved} and len(red) > 10, (sorted(red), sorted(touching))
    assert {b for d, b, _t in marks if d == 0} == {b for d, b, _t in marks if d == 1} == red
    items = win.timeline.unsolved.items
    assert len(items) == len(marks) and all(it.brush().color().red() > 200 for it in items)
    tip = items[0].toolTip()
    assert "Dancer 1 and Dancer 2 overlap in" in tip and "the two dancers are given one spot" in tip
    win.set_language("ja")
    try:
        tip = win.timeline.unsolved.items[0].toolTip()
        assert "同じ立ち位置" in tip and "given one spot" not in tip and tip.startswith("小節 1: Dancer 1 と Dancer 2 が"), tip
    finally:
        win.set_language("en")


def _files(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_export_writes_the_current_dancer_or_every_one_as_the_command_line_does(demo_window, tmp_path, capsys):
    from engine.cli import main as cli_main

    win = demo_window
    m = _generated_trio(win)
    project = tmp_path / "trio.furitsuke"
    assert win.save_project(project)
    win.export_dance(str(tmp_path / "dance.vmd"), "vmd", {}, "all")
    assert win.wait_idle(120) and win.errors == []
    ours = _files(tmp_path / "dance")
    assert sorted(ours) == ["Dancer 1.vmd", "Dancer 2.vmd", "Dancer 3.vmd"]
    assert cli_main(["export", str(project), "--dancer", "all", "--format", "vmd", "--out", str(tmp_path / "cli")]) == 0
    assert ours == _files(tmp_path / "cli")  # the same bytes as furitsuke export
    win.export_dance(str(tmp_path / "scene.glb"), "glb", {}, "all")
    win.export_dance(str(tmp_path / "one.bvh"), "bvh", {}, "current")
    assert win.wait_idle(120) and win.errors == []
    assert (tmp_path / "scene.glb").read_bytes()[:4] == b"glTF"
    assert cli_main(["export", str(project), "--dancer", m.dancer(m.current_dancer).name, "--format", "bvh",
                     "--out", str(tmp_path / "cli.bvh")]) == 0
    assert (tmp_path / "one.bvh").read_bytes() == (tmp_path / "cli.bvh").read_bytes()
    # a bad path: said in one line, nothing half-written
    (tmp_path / "taken").write_text("a file")
    win.export_dance(str(tmp_path / "taken.vmd"), "vmd", {}, "all")
    win.export_dance(str(tmp_path / "nowhere" / "folder.bvh"), "bvh", {}, "current")
    assert win.wait_idle(120)
    assert any("taken: cannot write one file per dancer in it: it is a file" in e for e in win.errors), win.errors
    assert any("folder.bvh: cannot write: the folder does not exist" in e for e in win.errors), win.errors
    assert (tmp_path / "taken").read_text() == "a file"


def test_the_export_dialog_offers_the_current_dancer_or_every_one(demo_window):
    from app import settings as app_settings
    from app.views.export_dialog import ExportDialog

    win = demo_window
    solo = ExportDialog(app_settings.settings(), "/tmp/x/dance.vmd", win)
    assert solo.dancer is None and solo.choice().dancer is None
    m = _generated_trio(win)
    d = ExportDialog(app_settings.settings(), "/tmp/x/dance.vmd", win, current_dancer=m.dancer(2).name)
    assert [d.dancer.itemText(i) for i in range(2)] == ["Dancer 3", "Every dancer"]
    d.format.setCurrentIndex(d.format.findData("vmd"))
    d.dancer.setCurrentIndex(1)
    assert "One file per dancer" in d.hint.text() and "dance" in d.hint.text()
    d.path.setText("/tmp/x/trio")  # typing: the folder in the hint follows, the text is left as typed
    assert d.path.text() == "/tmp/x/trio" and "/tmp/x/trio." in d.hint.text()
    c = d.choice()
    assert c.dancer == "all" and c.fmt == "vmd"
    again = ExportDialog(app_settings.settings(), "/tmp/x/dance.vmd", win, current_dancer="Dancer 3")
    assert again.dancer.currentData() == "all"  # remembered


def test_the_solvers_records_are_said_from_their_codes(qtbot):
    from app.group_words import solved_summary, unsolved_text
    from engine.group.solve import Action, Solved, Unsolved

    acts = [Action("stagger", 3, (0, 1), 1, 12, {"first": 0, "second": 1}),
            Action("stagger", 5, (1, 2), 2, 4, {"first": 2, "second": 1}),
            Action("curve", 7, (0, 2), 3, 8, {"bends_m": {0: 0.4}}),
            Action("widen", 9, (0, 1), 4, 2, {"factor": 1.5})]
    left = [Unsolved(bar=10, pair=(0, 2), keyframe=4, period="hold", reason="no_fix", frames=9)]
    i18n.switch("en")  # the English translator (its plurals) installed, whatever this process ran before
    solved = Solved(motions=[], formations=[], travels=[], tracks=[], arrivals=[], actions=acts, unsolved=left)
    text = solved_summary(solved)
    assert text == "Dancers kept apart: 2 staggered, 1 curved, 1 widened; 1 overlap left, red on the timeline"
    assert solved_summary(Solved([], [], [], [], [], [], [])) == ""
    names = ["Aoi", "Rin", "Mio"]
    assert unsolved_text(left[0], names) == ("Bar 11: Aoi and Mio overlap in 9 frames: no staggered start, curved "
                                            "path or wider spacing keeps them apart")
    i18n.switch("ja")
    try:
        ja = solved_summary(solved)
        assert ja.startswith("ダンサー同士がぶつからないようにしました: 開始をずらして 2 件、") and "staggered" not in ja, ja
        assert "Aoi" in unsolved_text(left[0], names) and "frames" not in unsolved_text(left[0], names)
        from app.group_words import reason_text
        from engine.group.solved import REASONS
        assert all(reason_text(c) not in (c, english) for c, english in REASONS.items())
    finally:
        i18n.switch("en")


def test_generate_says_what_the_solver_did_and_a_group_change_meanwhile_voids_it(demo_window, qtbot):
    win = demo_window
    m = win.model
    win.document.dancers.add()
    win.document.dancers.add()
    line = _line(3, 1.8)
    swapped = {"formations": [{"bar": 0, "spots": line}, {"bar": 8, "spots": line[::-1], "travel_counts": 4}]}
    said = []
    win.prompter.info = said.append
    edits = win.undo_stack.count()
    win.document.generate()
    m.set_group(swapped)  # while it generates: its result no longer fits the group
    assert win.wait_idle(300) and win.errors == []
    assert win.undo_stack.count() == edits and "press Generate again" in said[-1], said
    win.document.generate()
    assert win.wait_idle(300) and win.errors == []
    kinds = {a.kind for a in m.staged.solved.actions}
    assert kinds, "dancers 1 and 3 trade places through dancer 2: the solver has work"
    words = {"stagger": "staggered", "curve": "curved", "widen": "widened", "tether": "tethered"}
    assert "Dancers kept apart: " in said[-1] and all(words[k] in said[-1] for k in kinds), said[-1]
