"""Issue 17 in the whole window (pytest-qt): the demo opens dancing (3), buttons
that agree (9), small windows (8), Export's name (10), Help and words (7), and
the import panel (6)."""
from __future__ import annotations

import pytest

from test_app_support import close_window, home, shown_window  # noqa: F401  (sets QT_QPA_PLATFORM)

from PySide6.QtCore import Qt  # noqa: E402

from app import settings as app_settings  # noqa: E402
from app.views.window_layout import MIN_HEIGHT, MIN_WIDTH  # noqa: E402


def _window(qtbot, size=(1400, 900)):
    return shown_window(qtbot, size)


@pytest.fixture
def demo(qtbot, home):
    win = _window(qtbot)
    win.document.load_demo()
    assert win.panel.title.text() == "Preparing the demo…"  # not "Open a song to start."
    assert win.viewport.label() == "Preparing the demo…"
    assert win.wait_idle(300)
    qtbot.waitUntil(lambda: any(c.seg_id is not None for c in win.panel.cells), timeout=60000)
    yield win
    close_window(win)


def test_the_demo_opens_dancing_with_bar_1_selected_and_a_big_play(qtbot, demo):
    m = demo.model
    assert m.dance is not None and m.dance.motion.n_frames > 0
    assert demo.viewport.motion() is m.dance.motion
    assert m.selection() == (0, 0)
    assert all(c.seg_id is not None for c in demo.panel.cells) and demo.panel.timer.isActive()
    assert all(m.bar(b).origin == "generated" for b in range(m.n_bars))
    # the starting state is not an edit: nothing to undo, nothing unsaved
    assert demo.undo_stack.count() == 0 and not demo.isWindowModified()
    assert demo.play_overlay.isVisible() and "Play" in demo.play_overlay.text()
    assert "Preparing" not in demo.panel.title.text()
    demo.play_overlay.click()
    assert demo.playback.is_playing() and not demo.play_overlay.isVisible()
    demo.playback.pause()


def _figure_pixels(view):
    """The viewport's figure in its own GL pixels: the frame against the same camera with no figure."""
    import numpy as np

    from test_app_gl_view import grab

    with_fig = grab(view)
    motion, t = view.motion(), view.time()
    view.set_motion(None)  # keeps the camera
    empty = grab(view)
    view.set_motion(motion)
    view.set_time(t)
    return np.abs(with_fig - empty).sum(axis=-1) > 60


@pytest.mark.gl
def test_the_big_play_leaves_the_whole_figure_in_view(qtbot, demo):
    """Issue 17 (3): at every window size the Play button sits where no pixel of the figure is."""
    import numpy as np

    view, button = demo.viewport, demo.play_overlay

    def placed_in_view():
        box = button.geometry().translated(-view.pos())  # both are children of the central widget
        return view.rect().contains(box)

    for size in ((1400, 900), (1000, 700), (MIN_WIDTH, MIN_HEIGHT), (1500, 950)):
        demo.resize(*size)
        qtbot.wait(150)
        qtbot.waitUntil(placed_in_view, timeout=5000)  # placed once the view has taken its new size
        assert button.isVisible()
        fig = _figure_pixels(view)
        dpr = view.devicePixelRatioF()
        assert fig.sum() > 500, f"no figure drawn at {size}"
        top_left = view.mapFrom(button.parentWidget(), button.geometry().topLeft())
        x0, y0 = int(top_left.x() * dpr), int(top_left.y() * dpr)
        x1, y1 = int(x0 + button.width() * dpr), int(y0 + button.height() * dpr)
        covered = fig[max(y0, 0):max(y1, 0), max(x0, 0):max(x1, 0)]
        assert covered.sum() == 0, f"the Play button hides {covered.sum()} figure pixels at {size}"
        assert 0 <= x0 and x1 <= fig.shape[1] and 0 <= y0 and y1 <= fig.shape[0], "the button leaves the view"
        ys, xs = np.nonzero(fig)
        assert ys.max() < fig.shape[0] - 2, f"the feet are cut by the view's edge at {size}"
    demo.resize(1400, 900)
    qtbot.wait(150)
    assert "Play" in button.text(), "a large view has room for the words beside the figure"


@pytest.fixture(scope="module")
def real_library_path(tmp_path_factory, motions_dir):
    """The real takes of the label tests (the long Bandai name, the 05_20 pair, mirrored copies)."""
    from conftest import REAL_BVH
    from engine.library.store import Library

    path = tmp_path_factory.mktemp("reallib") / "real.sqlite"
    with Library.open(path) as lib:
        lib.import_paths([motions_dir / p for p in REAL_BVH if (motions_dir / p).is_file()])
    return path


def _settle(win):
    """Let every posted layout pass run: a cell that turns compact on a resize fixes its buttons' widths,
    and the layout places them one event later (under load, later than a fixed wait)."""
    from PySide6.QtWidgets import QApplication

    for _ in range(3):
        QApplication.sendPostedEvents()
        QApplication.processEvents()
    for cell in win.panel.cells:
        cell.layout().activate()


def _check_cell_labels(win, where):
    """Every candidate's label shows its whole tag (move number, ⇋) and fits its row; no button covers it."""
    from app.views.candidate_panel import MIRRORED

    _settle(win)
    for cell in win.panel.cells:
        if cell.seg_id is None:
            continue
        seg = win.model.library.segment(cell.seg_id)
        label, shown = cell.label, cell.label.text()
        tag = f"#{seg.index}" + (f" {MIRRORED}" if seg.mirrored else "")
        assert shown.endswith(tag), f"{where}: {shown!r} lost its tag {tag!r}"
        assert seg.mirrored or MIRRORED not in shown
        assert label.isVisible() and label.fontMetrics().horizontalAdvance(shown) <= label.width(), \
            f"{where}: {shown!r} is cut ({label.width()} px)"
        box = label.geometry()
        assert cell.rect().contains(box), f"{where}: the label leaves its cell"
        for b in (cell.more, cell.bad, cell.good):
            assert b.isVisible() and cell.rect().contains(b.geometry()), f"{where}: {b.objectName()} out of its cell"
            assert not b.geometry().intersects(box), f"{where}: {b.objectName()} covers the label"


@pytest.mark.realdata
def test_candidate_labels_keep_number_and_mirror_in_small_windows(qtbot, demo, real_library_path):
    """Issue 17 (4): with the real library, at 800×550, at the default size and with the
    panel at its narrowest, each label keeps its move number and ⇋, beside the ≈ ✕ ☆ buttons."""
    from engine.library.store import Library

    from app.views.candidate_panel import candidate_labels

    lib = Library.open(real_library_path)
    demo.model.set_library(lib, str(real_library_path))
    demo.model.set_selection(0)
    qtbot.waitUntil(lambda: all(c.seg_id is not None for c in demo.panel.cells), timeout=60000)
    ids = [int(i) for i in lib.ids]
    segs = {i: lib.segment(i) for i in ids}
    pages = [ids[k:k + 6] for k in range(0, len(ids), 6)]
    pages += [[i, segs[i].mirror_of] + ids[:4] for i in ids[:40] if segs[i].mirror_of is not None]
    assert any(segs[i].mirrored for i in ids) and any(len(str(segs[i].source_path)) > 40 for i in ids)
    for size, narrowest in (((1400, 900), False), ((MIN_WIDTH, MIN_HEIGHT), False), ((MIN_WIDTH, MIN_HEIGHT), True)):
        demo.resize(*size)
        if narrowest:
            demo.resizeDocks([demo.panel_dock], [1], Qt.Horizontal)
        qtbot.waitUntil(lambda: (demo.width(), demo.height()) == size, timeout=10000)
        qtbot.wait(120)
        where = f"{size}{' narrowest panel' if narrowest else ''}"
        _check_cell_labels(demo, where + ", the page shown")
        cells = demo.panel.cells
        for page in pages:
            page = list(dict.fromkeys(page))[:6]
            for cell, sid, parts in zip(cells, page, candidate_labels(lib, page)):
                cell.seg_id = sid
                cell.set_name(*parts)
            _check_cell_labels(demo, f"{where}, page {page}")
    lib.close()


def test_lock_is_one_toggle(qtbot, demo):
    m = demo.model
    m.set_selection(3)
    a = demo.act_lock
    assert a.isCheckable() and a.isEnabled() and not a.isChecked() and "Lock" in a.text().replace("&", "")
    a.trigger()
    # the toolbar's button says what it does; the menu keeps "Lock Bar", checked
    assert m.bar(3).locked and a.isChecked() and a.isEnabled() and a.iconText() == "Unlock Bar"
    assert a.text().replace("&", "") == "Lock Bar"
    a.trigger()
    assert not m.bar(3).locked and not a.isChecked() and a.iconText() == "Lock Bar"
    demo.undo_stack.undo()
    assert m.bar(3).locked and a.isChecked()


def _entries(menu):
    return [a.text().replace("&", "") for a in menu.actions() if a.isVisible() and not a.isSeparator()]


@pytest.mark.parametrize("lang", ["en", "ja"])
def test_a_locked_bar_offers_unlock_once_in_each_menu(qtbot, demo, lang):
    from app import i18n
    m = demo.model
    m.set_selection(3)
    demo.act_lock.trigger()
    assert m.bar(3).locked
    i18n.switch(lang)
    try:
        unlock = demo.act_unlock.text().replace("&", "")
        for menu in (demo.edit_menu, demo.bar_menu()):
            entries = _entries(menu)
            assert entries.count(unlock) == 1, (lang, entries)
            assert len(set(entries)) == len(entries), (lang, entries)
    finally:
        i18n.switch("en")


def test_set_agrees_between_toolbar_and_panel_after_undoing_a_search(qtbot, demo):
    m = demo.model
    demo.search()
    assert demo.wait_idle(120)
    m.set_selected_candidate(m.searches.page(0)[0])
    assert demo.act_set.isEnabled() and demo.panel.set_button.isEnabled()
    demo.undo_stack.undo()  # back to the first page: the selected candidate is not on it
    qtbot.wait(20)
    assert demo.act_set.isEnabled() == demo.panel.set_button.isEnabled()
    assert demo.act_set.isEnabled() == (m.selected_candidate in m.searches.page(0))


def test_the_play_button_keeps_its_width(qtbot, demo):
    button = demo.main_toolbar.widgetForAction(demo.act_play)
    w = button.width()
    demo.toggle_play()
    qtbot.wait(30)
    assert button.width() == w and "Pause" in demo.act_play.text()
    demo.toggle_play()
    qtbot.wait(30)
    assert button.width() == w


def test_generate_speaks_of_joins_not_cost(qtbot, demo):
    demo.document.generate()
    assert demo.wait_idle(300)
    msg = demo.statusBar().currentMessage()
    assert msg.startswith("Generated ") and "joins:" in msg and "cost" not in msg


def test_export_suggests_the_projects_name(qtbot, demo, tmp_path):
    assert demo.export_suggestion() == "demo_dance.bvh"
    assert demo.save_project(tmp_path / "Salsa night.furitsuke")
    assert demo.export_suggestion() == str((tmp_path / "Salsa night.bvh").resolve())


def test_help_menu_opens_on_each_part(qtbot, demo):
    titles = [a.text().replace("&", "") for a in demo.menuBar().actions()]
    assert "Help" in titles
    demo.act_help_keys.trigger()
    dlg = demo.help_dialog
    assert dlg.tabs.currentWidget() is dlg.pages["shortcuts"]
    text = dlg.pages["shortcuts"].toPlainText()
    for word in ("Generate", "Ctrl+G", "Undo", "Ctrl+Z", "Play", "Space"):
        assert word in text, (word, text)


def test_small_windows_keep_everything_reachable_and_recover(qtbot, demo):
    assert demo.minimumSize().width() >= MIN_WIDTH and demo.minimumSize().height() >= MIN_HEIGHT
    for size in ((1000, 700), (MIN_WIDTH, MIN_HEIGHT)):
        demo.resize(*size)
        qtbot.wait(80)
        tb = demo.main_toolbar
        for action in (demo.act_search, demo.act_set, demo.act_generate, demo.act_export, demo.act_play):
            button = tb.widgetForAction(action)
            assert button is not None and button.isVisible(), f"{action.text()} in the toolbar's overflow at {size}"
            assert button.geometry().right() <= tb.width()
        for b in (demo.panel.search_button, demo.panel.set_button):
            assert b.isVisible() and not b.visibleRegion().isEmpty(), f"{b.text()} hidden at {size}"
        assert demo.viewport.width() >= 300 and demo.viewport.height() >= 200, (size, demo.viewport.size())
        legend = demo.timeline.legend
        assert legend.mapTo(demo, legend.rect().topLeft()).y() >= demo.panel_dock.geometry().bottom()
    demo.resize(1400, 900)
    qtbot.wait(80)
    assert demo.panel_dock.width() >= 600 and demo.timeline_dock.height() >= 200  # not left squashed


def test_a_squashed_layout_is_never_saved_or_restored(qtbot, home):
    win = _window(qtbot)
    close_window(win)  # a good layout saved
    s = app_settings.settings()
    good = s.value("window/state")
    win = _window(qtbot, (MIN_WIDTH, MIN_HEIGHT))
    win.resizeDocks([win.panel_dock], [10], Qt.Horizontal)
    qtbot.wait(50)
    close_window(win)
    again = _window(qtbot)
    qtbot.wait(80)
    assert again.panel_dock.width() >= 600, again.panel_dock.width()
    assert app_settings.settings().value("window/state") is not None and good is not None
    close_window(again)


def test_an_import_of_nothing_says_so_and_stays(qtbot, demo, tmp_path):
    folder = tmp_path / "photos"
    folder.mkdir()
    (folder / "cat.jpg").write_bytes(b"\xff\xd8")
    demo.document.import_bvh([str(folder)])
    assert demo.wait_idle(120)
    qtbot.wait(50)
    assert demo.import_result is not None
    assert demo.import_result.summary.text().startswith("No motion files (BVH, VMD) in")


SLOW_READ_S = 0.4  # each file's read, slowed on purpose: 4 files make an import of 1.6 s or more


def test_an_import_longer_than_a_second_shows_its_progress(qtbot, demo, monkeypatch):
    """Four of the demo's moves, each read made 0.4 s slower (the import then takes 1.6 s or
    more on any machine, where the real files took under a second on a fast one): the
    progress bar shows while it runs, with what it is doing, and hides after."""
    import time

    from engine.library import importing
    from test_app_support import demo_paths

    read = importing.load_take_with_info

    def slow_read(path, *a, **k):
        time.sleep(SLOW_READ_S)
        return read(path, *a, **k)

    monkeypatch.setattr(importing, "load_take_with_info", slow_read)
    files = sorted(demo_paths().moves_dir.glob("*.bvh"))[:4]
    assert len(files) == 4
    seen = []
    demo.jobs.jobProgress.connect(lambda frac, msg: seen.append((demo.job_progress.isVisible(), frac, msg)))
    t0 = time.monotonic()
    demo.document.import_bvh([str(p) for p in files])
    qtbot.waitUntil(lambda: not demo.jobs.busy, timeout=600000)
    took = time.monotonic() - t0
    assert took >= len(files) * SLOW_READ_S > 1.0
    late = [s for s in seen if s[0]]
    assert late, f"the progress bar never showed during a {took:.1f} s import"
    assert any(msg for _, _, msg in late) and not demo.job_progress.isVisible()
    report, _ = demo.last_import  # and the import was made
    assert len(report.imported) == len(files) and not report.refused
