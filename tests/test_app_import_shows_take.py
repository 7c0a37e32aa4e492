"""Issue 27 item 15 (pytest-qt): after an import starts the timeline over, the viewport is not
an empty stage behind the import panel: it plays the first take the import brought, as read,
with a line naming it, and bar 1 is selected so the cards show the new moves, until Generate makes a dance (which then takes the viewport back)."""
from __future__ import annotations

import pytest

from test_app_support import close_window, demo_paths, home, shown_window  # noqa: F401  (sets QT_QPA_PLATFORM)

from app import i18n, wording  # noqa: E402


@pytest.fixture
def demo(qtbot, home):
    win = shown_window(qtbot)
    win.document.load_demo()
    assert win.wait_idle(300)
    qtbot.waitUntil(lambda: any(c.seg_id is not None for c in win.panel.cells), timeout=60000)
    yield win
    close_window(win)


def _import_two(qtbot, win):
    files = sorted(demo_paths().moves_dir.glob("*.bvh"))[:2]
    win.document.import_bvh([str(p) for p in files])
    assert win.wait_idle(300)
    qtbot.waitUntil(lambda: win.model.library is not None and len(win.model.library.takes) == 2, timeout=60000)
    qtbot.wait(50)
    return files


def test_the_first_imported_take_plays_in_the_viewport_until_a_dance_is_made(qtbot, demo):
    files = _import_two(qtbot, demo)
    m = demo.model
    assert m.dance is None  # the user's moves went into their own library; the timeline started over
    first = next(t for t in m.library.takes if t.path.endswith(files[0].name))
    shown = demo.viewport.motion()
    assert shown is not None, "the viewport is an empty stage after the import"
    assert shown.n_frames == first.n_frames
    assert demo.viewport.loop() == pytest.approx((0.0, first.n_frames / first.fps))
    name = wording.take_name(m.library, first.path)  # the take as the editor names it everywhere
    assert demo.viewport.label().startswith(name + ",") and "Generate" in demo.viewport.label()
    assert m.selection() == (0, 0)  # and the cards show the new moves, not empty floors
    qtbot.waitUntil(lambda: any(c.seg_id is not None for c in demo.panel.cells), timeout=60000)
    demo.document.generate()
    assert demo.wait_idle(300)
    qtbot.waitUntil(lambda: m.dance is not None, timeout=60000)
    assert demo.viewport.motion() is m.dance.motion
    assert demo.viewport.loop() is None and demo.viewport.label() == ""


def test_the_line_over_the_take_follows_a_language_switch(qtbot, demo):
    _import_two(qtbot, demo)
    try:
        i18n.switch("ja")
        qtbot.wait(50)
        label = demo.viewport.label()
        assert "Generate" not in label and "生成" in label and any(
            wording.take_name(demo.model.library, t.path) in label for t in demo.model.library.takes), label
    finally:
        i18n.switch("en")
    assert "Generate" in demo.viewport.label()
