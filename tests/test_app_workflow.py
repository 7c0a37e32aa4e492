"""The whole editor workflow through the main window (pytest-qt).

On real data (../shared/data via the conftest fixtures): import two BVH takes
into a fresh library, open a song, click a bar, mark good, Search twice, Set,
Generate, play for a second, undo everything back to the first state and redo
to the last (exact state at each step), save, reopen, same state. Under a
display with OpenGL (xvfb-run) it also checks the viewport's and a preview's
framebuffers. Also: the timeline's gestures and the window's smaller duties
on the built-in demo.

Run the GL part as:  xvfb-run -a -s "-screen 0 1600x1000x24" python -m pytest tests/test_app_workflow.py
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from test_app_support import HAS_DISPLAY, demo_paths, make_home, home  # noqa: F401  (sets QT_QPA_PLATFORM)

from PySide6.QtCore import QMimeData, QPoint, QPointF, Qt, QUrl  # noqa: E402
from PySide6.QtGui import QDropEvent, QImage  # noqa: E402

from app.views.main_window import MainWindow  # noqa: E402
from app.views.timeline_view import STRIP_BOTTOM, STRIP_TOP  # noqa: E402

SONG = "Kevin_MacLeod_-_Vibe_Ace.hq.ogg"
TAKES = ["bandai_namco/dataset-1_dance-short_normal_001.bvh", "cmu_cgspeed/94_01.bvh"]


@pytest.fixture
def window(qtbot, home):
    win = MainWindow(interactive=False)
    qtbot.addWidget(win)
    win.resize(1400, 900)
    win.show()
    qtbot.waitExposed(win)
    yield win
    win.undo_stack.setClean()
    win.close()


def pixels(img: QImage) -> np.ndarray:
    img = img.convertToFormat(QImage.Format_RGBA8888)
    h, w = img.height(), img.width()
    buf = np.frombuffer(img.constBits(), dtype=np.uint8, count=img.sizeInBytes())
    return buf.reshape(h, img.bytesPerLine())[:, : w * 4].reshape(h, w, 4)[:, :, :3].astype(int).copy()


def click_bar(qtbot, win, bar, modifier=Qt.NoModifier, button=Qt.LeftButton):
    tl = win.timeline
    s, e = win.model.bar_time(bar)
    tl.ensure_visible(bar)
    vb = tl.plot.getViewBox()
    scene = vb.mapViewToScene(QPointF((s + e) / 2, (STRIP_TOP + STRIP_BOTTOM) / 2))
    pos = tl.plot.mapFromScene(scene)
    qtbot.mouseClick(tl.plot.viewport(), button, modifier, QPoint(int(pos.x()), int(pos.y())))
    assert win.wait_idle(60)  # the bar's candidates are found in the background


def open_demo(win):
    win.document.load_demo()
    assert win.wait_idle(300)
    assert win.model.ready, win.errors


def figure_drawn(view, grab_a, grab_b=None):
    """Pixels at the drawn joints differ from the same view with no figure."""
    pts = view.pose_points()
    xy = view.project(pts)
    motion, t = view.motion(), view.time()
    view.set_motion(None)
    empty = pixels(view.grabFramebuffer())
    view.set_motion(motion)
    view.set_time(t)
    h, w = empty.shape[:2]
    inside = [(int(x), int(y)) for x, y in xy if 2 <= x < w - 2 and 2 <= y < h - 2]
    assert len(inside) >= len(xy) // 2, "most joints should project inside the view"
    hits = sum(bool(np.any(np.abs(grab_a[y - 2:y + 3, x - 2:x + 3] - empty[y - 2:y + 3, x - 2:x + 3]).sum(-1) > 40))
               for x, y in inside)
    assert hits >= 0.7 * len(inside), f"figure pixels at only {hits} of {len(inside)} joints"
    if grab_b is not None:
        assert np.abs(grab_a - grab_b).sum(-1).max() > 40, "the picture did not change between two frames"


@pytest.mark.realdata
@pytest.mark.slow
def test_whole_workflow_on_real_data(qtbot, window, music_dir, motions_dir, tmp_path):
    win, m = window, window.model
    win.document.import_bvh([str(motions_dir / t) for t in TAKES])
    assert win.wait_idle(300)
    assert m.library is not None and len(m.library) > 12, win.errors
    assert Path(m.library_path).parent == Path(os.environ["FURITSUKE_HOME"]).resolve()
    win.document.open_song(str(music_dir / SONG))
    assert win.wait_idle(300)
    assert m.song is not None and m.n_bars > 8, win.errors
    assert win.undo_stack.count() == 0 and not win.isWindowModified()
    snaps = [m.snapshot()]

    def step(action):
        n = win.undo_stack.count()
        action()
        assert win.undo_stack.count() == n + 1, "each edit is one undo step"
        snaps.append(m.snapshot())

    # select a bar on the timeline: six candidates appear (found on a worker), nothing is an edit yet
    click_bar(qtbot, win, 4)
    assert m.selection() == (4, 4)
    page0 = m.searches.page(4)
    assert win.panel.page_ids() == page0 and m.snapshot() == snaps[0]
    # mark good, Search twice
    step(lambda: qtbot.mouseClick(win.panel.cells[2].good, Qt.LeftButton))
    assert m.searches.marks(4) == [page0[2]]
    assert win.isWindowModified()
    step(lambda: (qtbot.mouseClick(win.panel.search_button, Qt.LeftButton), win.wait_idle(60)))
    page1 = m.searches.page(4)
    assert win.panel.page_ids() == page1 and not set(page0) & set(page1)
    step(lambda: (qtbot.mouseClick(win.panel.search_button, Qt.LeftButton), win.wait_idle(60)))
    page2 = m.searches.page(4)
    assert not set(page2) & (set(page0) | set(page1))
    # select a candidate by clicking its preview, Set it
    qtbot.mouseClick(win.panel.cells[1].view, Qt.LeftButton)
    assert m.selected_candidate == page2[1]
    step(lambda: qtbot.mouseClick(win.panel.set_button, Qt.LeftButton))
    assert m.bar(4).segment == page2[1] and m.bar(4).locked and m.bar(4).origin == "user"
    # Generate in the background
    step(lambda: (win.act_generate.trigger(), win.wait_idle(300)))
    assert m.dance is not None and m.dance.assignments[4] == page2[1]
    assert all(m.bar(b).segment is not None for b in range(m.n_bars))
    # play for a second
    win.act_play.trigger()
    grab1 = pixels(win.viewport.grabFramebuffer()) if HAS_DISPLAY else None
    qtbot.wait(1000)
    win.act_play.trigger()
    assert win.playback.position() > 0.5
    assert win.viewport.current_frame() > 0
    if HAS_DISPLAY:
        grab2 = pixels(win.viewport.grabFramebuffer())
        figure_drawn(win.viewport, grab2, grab1)
        prev = win.panel.cells[0].view
        prev.set_time(0.0)
        p1 = pixels(prev.grabFramebuffer())
        prev.set_time(0.5 * win.panel._loop)
        p2 = pixels(prev.grabFramebuffer())
        figure_drawn(prev, p2, p1)
    # undo everything back to the first state, redo to the last, exactly
    assert win.undo_stack.count() == len(snaps) - 1
    for i in range(len(snaps) - 1, 0, -1):
        assert m.snapshot() == snaps[i]
        win.act_undo.trigger()
        assert m.snapshot() == snaps[i - 1], f"undo of step {i}"
    assert win.undo_stack.isClean() and not win.isWindowModified()
    assert m.dance is None and win.panel.page_ids() == page0
    for i in range(1, len(snaps)):
        win.act_redo.trigger()
        assert m.snapshot() == snaps[i], f"redo of step {i}"
    # save, reopen in a new window, same state
    path = tmp_path / "work" / "real.furitsuke"
    assert win.save_project(path)
    assert not win.isWindowModified()
    final = m.snapshot()
    win2 = MainWindow(interactive=False)
    qtbot.addWidget(win2)
    win2.document.open_project(str(path))
    assert win2.wait_idle(300)
    assert win2.model.snapshot() == final, win2.errors
    assert win2.model.searches.page(4) == page2
    win2.close()


def test_timeline_click_shift_click_keys_and_downbeat_drag(qtbot, window):
    win, m = window, window.model
    open_demo(win)
    click_bar(qtbot, win, 2)
    assert m.selection() == (2, 2)
    click_bar(qtbot, win, 5, Qt.ShiftModifier)
    assert m.selected_bars() == [2, 3, 4, 5]
    qtbot.keyClick(win.timeline.plot, Qt.Key_Right)
    assert m.selection() == (6, 6)
    qtbot.keyClick(win.timeline.plot, Qt.Key_Left)
    qtbot.keyClick(win.timeline.plot, Qt.Key_Left)
    assert m.selection() == (4, 4)
    # a right-click on a bar outside the selection selects it and asks for the bar menu
    asked = []
    win.timeline.menuRequested.disconnect()
    win.timeline.menuRequested.connect(asked.append)
    click_bar(qtbot, win, 9, button=Qt.RightButton)
    assert m.selection() == (9, 9) and len(asked) == 1
    texts = [a.text() for a in win.bar_menu().actions()]
    assert win.act_lock.text() in texts and win.act_clear.text() in texts
    qtbot.keyClick(win.timeline.plot, Qt.Key_Left)
    qtbot.keyClick(win.timeline.plot, Qt.Key_Left)
    qtbot.keyClick(win.timeline.plot, Qt.Key_Left)
    qtbot.keyClick(win.timeline.plot, Qt.Key_Left)
    qtbot.keyClick(win.timeline.plot, Qt.Key_Left)
    assert m.selection() == (4, 4)
    # Space plays and pauses from the timeline too (shortcuts need the active window)
    win.activateWindow()
    qtbot.waitUntil(win.isActiveWindow, timeout=5000)
    qtbot.keyClick(win.timeline.plot, Qt.Key_Space)
    assert win.playback.is_playing()
    qtbot.keyClick(win.timeline.plot, Qt.Key_Space)
    assert not win.playback.is_playing()
    (x0, x1), _ = win.timeline.plot.getViewBox().viewRange()
    qtbot.keyClick(win.timeline.plot, Qt.Key_Plus)
    (y0, y1), _ = win.timeline.plot.getViewBox().viewRange()
    assert (y1 - y0) < 0.9 * (x1 - x0)
    # dragging the first downbeat is one undoable beat-grid change
    first = float(m.song.bar_beats[0, 0])
    before = m.snapshot()
    win.timeline.downbeat.setValue(first + 0.3)
    win.timeline.downbeat.sigPositionChangeFinished.emit(win.timeline.downbeat)
    assert win.undo_stack.count() == 1 and "beat grid" in win.undo_stack.undoText()
    assert float(m.song.bar_beats[0, 0]) == pytest.approx(first + 0.3, abs=0.02)
    win.act_undo.trigger()
    assert m.snapshot() == before
    assert win.timeline.downbeat.value() == pytest.approx(first)


def test_waveform_uses_the_envelope_level_for_the_view(qtbot, window):
    win, m = window, window.model
    open_demo(win)
    vb = win.timeline.plot.getViewBox()
    vb.setXRange(0, float(m.song.duration), padding=0)
    n_wide = len(win.timeline.wave_hi.xData)
    vb.setXRange(10, 12, padding=0)
    n_narrow = len(win.timeline.wave_hi.xData)
    width = win.timeline.plot.width()
    assert n_wide <= 4 * width and n_narrow <= 4 * width  # never the raw samples
    xs = win.timeline.wave_hi.xData
    assert xs[0] <= 10.05 and xs[-1] >= 11.95 and np.all(np.diff(xs) > 0)
    assert n_narrow > 0.25 * width  # zoomed in, a finer level is drawn, not a stretched coarse one


def test_candidate_marks_and_page_come_back_and_status_follows_undo(qtbot, window):
    win, m = window, window.model
    open_demo(win)
    click_bar(qtbot, win, 3)
    qtbot.mouseClick(win.panel.cells[0].good, Qt.LeftButton)
    qtbot.mouseClick(win.panel.search_button, Qt.LeftButton)
    assert win.wait_idle(60)
    page = m.searches.page(3)
    qtbot.mouseClick(win.panel.cells[4].good, Qt.LeftButton)
    click_bar(qtbot, win, 8)
    assert win.panel.page_ids() == m.searches.page(8) != page
    assert not any(c.good.isChecked() for c in win.panel.cells)
    click_bar(qtbot, win, 3)
    assert win.panel.page_ids() == page
    assert [c.good.isChecked() for c in win.panel.cells] == [i == 4 for i in range(6)]
    assert win.undo_stack.undoText().startswith("Mark segment")
    assert win.isWindowModified() and "[*]" in win.windowTitle()
    # the keyboard does the same: 2 marks candidate 2, again unmarks it; Alt+3 selects candidate 3
    win.act_marks[1].trigger()
    assert win.panel.cells[1].good.isChecked()
    win.act_marks[1].trigger()
    assert not win.panel.cells[1].good.isChecked()
    win.act_undo.trigger()
    win.act_undo.trigger()
    win.act_picks[2].trigger()
    assert m.selected_candidate == page[2]
    win.act_undo.trigger()
    assert not win.panel.cells[4].good.isChecked()
    win.act_undo.trigger()
    win.act_undo.trigger()
    assert win.undo_stack.isClean() and not win.isWindowModified()


def test_drop_a_bvh_folder_imports_it_and_a_project_file_opens(qtbot, window, tmp_path):
    from engine.library.store import Library

    win, m = window, window.model
    open_demo(win)
    lib_path = tmp_path / "mine.sqlite"
    m.set_library(Library.open(lib_path), lib_path)
    m.set_song(m.analysed_song, m.grid)  # the timeline starts over, as an import onto the demo does
    assert len(m.library) == 0
    moves = demo_paths().moves_dir
    mime = QMimeData()
    mime.setUrls([QUrl.fromLocalFile(str(moves))])
    ev = QDropEvent(QPointF(200, 200), Qt.CopyAction, mime, Qt.LeftButton, Qt.NoModifier)
    win.dropEvent(ev)
    assert win.wait_idle(300)
    assert len(m.library) > 20, win.errors
    # a saved project dropped on the window opens
    path = tmp_path / "p.furitsuke"
    m.set_selection(1)
    win.document.mark(m.searches.page(1)[0], True)
    assert win.save_project(path)
    snap = m.snapshot()
    win.document.new_project()
    assert m.song is None
    mime = QMimeData()
    mime.setUrls([QUrl.fromLocalFile(str(path))])
    win.dropEvent(QDropEvent(QPointF(200, 200), Qt.CopyAction, mime, Qt.LeftButton, Qt.NoModifier))
    assert win.wait_idle(300)
    assert m.snapshot() == snap


def test_importing_onto_the_demo_goes_into_the_users_own_library(qtbot, window, home):
    win, m = window, window.model
    open_demo(win)
    demo_lib = m.library_path
    n_demo = len(m.library)
    m.set_selection(0)
    win.document.mark(m.searches.page(0)[0], True)
    moves = sorted(demo_paths().moves_dir.glob("*.bvh"))[:2]
    win.document.import_bvh([str(p) for p in moves])
    assert win.wait_idle(300)
    assert m.library_path == str((home / "library.sqlite").resolve()) != demo_lib
    assert 0 < len(m.library) < n_demo
    assert not m.is_demo and m.n_bars > 0 and m.sessions() == {} and win.undo_stack.count() == 0


def test_a_bars_first_page_is_found_off_the_gui_thread(qtbot, window):
    win, m = window, window.model
    open_demo(win)
    m.set_selection(9)
    assert m.searches.cached_page(9) is None and win.panel.page_ids() == [None] * 6
    assert "finding candidates" in win.panel.title.text()
    assert win.wait_idle(60)
    assert win.panel.page_ids() == m.searches.cached_page(9) == m.searches.page(9)
    # a page found for an older library is not kept
    key, job = m.searches.first_entry_job(11)
    entry = job()
    m.set_library(m.library, m.library_path)  # same file, caches dropped: still the same object
    m.searches.put_first_entry(11, ("stale", None, 0.5, "moves", "quick"), entry)
    assert m.searches.cached_page(11) is None
    m.searches.put_first_entry(11, key, entry)
    assert m.searches.cached_page(11) == entry.page


def test_search_result_is_dropped_if_the_bar_changed_meanwhile(qtbot, window):
    win, m = window, window.model
    open_demo(win)
    m.set_selection(2)
    win.search()
    win.search()  # a double press: both computed from the same state
    assert win.wait_idle(60)
    assert win.undo_stack.count() == 1 and m.session_entry(2).k == 1


def test_cancel_a_generate_leaves_the_project_as_it_was(qtbot, window):
    win, m = window, window.model
    open_demo(win)
    before, opening_dance = m.snapshot(), m.dance  # the demo opens with its dance
    win.document.generate()
    assert win.jobs.busy
    win.job_cancel.click()
    assert win.wait_idle(120)
    assert m.snapshot() == before and win.undo_stack.count() == 0 and m.dance is opening_dance
    assert not win.job_progress.isVisible()
    win.document.generate()
    assert win.wait_idle(120)
    assert m.dance is not None and win.undo_stack.count() == 1


def test_a_dance_made_with_old_settings_is_not_pushed(qtbot, window):
    from app.commands import SettingsCommand

    win, m = window, window.model
    open_demo(win)
    opening_dance = m.dance
    win.document.generate()
    assert win.jobs.busy
    win.document.push(SettingsCommand(m, {**m.settings, "music_weight": float(m.settings["music_weight"]) + 0.5}))
    assert win.wait_idle(120)
    assert m.dance is opening_dance and win.undo_stack.count() == 1  # only the settings change
    assert "settings changed while generating" in win.statusBar().currentMessage()
    win.document.generate()
    assert win.wait_idle(120)
    assert m.dance is not None and win.undo_stack.count() == 2


def test_recent_projects_and_window_state_are_remembered(qtbot, window, tmp_path):
    from app import settings

    win, m = window, window.model
    open_demo(win)
    a, b = tmp_path / "a.furitsuke", tmp_path / "b.furitsuke"
    assert win.save_project(a) and win.save_project(b)
    assert settings.recent_projects()[:2] == [str(b.resolve()), str(a.resolve())]
    assert settings.last_project() == str(b.resolve())
    win._fill_recent()
    assert [act.text() for act in win.recent_menu.actions()][:2] == [str(b.resolve()), str(a.resolve())]
    win.timeline_dock.hide()
    win.close()
    again = MainWindow(interactive=False)
    qtbot.addWidget(again)
    again.show()
    assert not again.timeline_dock.isVisible() and again.panel_dock.isVisible()
    again.close()


def test_play_selected_bar_loops_it_and_the_previews_follow_the_song(qtbot, window):
    win, m = window, window.model
    open_demo(win)
    m.set_selection(5)
    assert win.wait_idle(60)
    assert win.panel.page_ids() == m.searches.page(5)
    start, end = m.bar_time(5)
    win.act_play_bar.trigger()
    assert win.playback.is_playing()
    seen = []
    win.playback.positionChanged.connect(seen.append)
    qtbot.waitUntil(lambda: any(t < start + 0.2 for t in seen[3:]) and max(seen, default=0) > end - 0.3,
                    timeout=int((end - start) * 1000) + 8000)
    # it came back to the bar's start after reaching its end, and never went far past it
    assert max(seen) < end + 0.3 and min(seen) >= start - 0.05
    # the previews show the song's time within the bar
    pos = win.playback.position()
    win.panel._tick()
    t = win.panel.cells[0].view.time()
    assert abs(((pos - start) % (end - start)) - t) < 0.1
    win.act_play_bar.trigger()
    assert not win.playback.is_playing()


def test_errors_are_one_line_messages(qtbot, window, tmp_path):
    win = window
    bad = tmp_path / "noise.ogg"
    bad.write_bytes(b"not audio at all")
    win.document.open_song(str(bad))
    assert win.wait_idle(60)
    assert len(win.errors) == 1 and "noise.ogg" in win.errors[0] and "\n" not in win.errors[0]
    lost = tmp_path / "lost.furitsuke"
    lost.write_text('{"format": "furitsuke-project", "schema_version": 2, "library": {"path": "gone.sqlite"}}')
    win.document.open_project(str(lost))
    assert win.errors[-1].endswith("gone.sqlite: the project's motion library was not found")
    assert not (tmp_path / "gone.sqlite").exists()
    future = tmp_path / "future.furitsuke"
    future.write_text('{"format": "furitsuke-project", "schema_version": 999}')
    win.document.open_project(str(future))
    assert "newer Furitsuke" in win.errors[-1]


def test_song_hash_change_is_reported_on_open(qtbot, window, tmp_path):
    import shutil

    win, m = window, window.model
    song = tmp_path / "song.wav"
    shutil.copy(demo_paths().song_path, song)
    from engine.library.store import Library

    m.set_library(Library.open(demo_paths().library_path), demo_paths().library_path)
    win.document.open_song(str(song))
    assert win.wait_idle(120)
    path = tmp_path / "p.furitsuke"
    assert win.save_project(path)
    data = bytearray(song.read_bytes())
    data[-2000:] = bytes(2000)  # silence the last samples: same length, other content
    song.write_bytes(bytes(data))
    win.document.open_project(str(path))
    assert win.wait_idle(120)
    assert any("has changed since the project was saved" in e for e in win.errors)
    assert m.n_bars > 0
