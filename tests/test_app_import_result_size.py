"""Issue 27 item 15b (pytest-qt): the import panel is as large as what it says —
no empty rows under a few takes, no scroll bar for them, no empty bands between
its lines — and a long list scrolls inside a panel that stays on the screen."""
from __future__ import annotations

from types import SimpleNamespace

import pytest

import test_app_support  # noqa: F401  (sets QT_QPA_PLATFORM)

from PySide6.QtWidgets import QApplication, QLabel, QWidget  # noqa: E402

from app.views.import_result import MAX_ROWS, ImportResultDialog  # noqa: E402

EMPTY_BAND_PX = 4  # more than this between two lines of the panel (beyond its spacing) is an empty area


def _take(i: int, uncertain: bool = False) -> dict:
    return {"id": i, "path": f"/data/takes/take_{i:02d}.bvh", "bpm": 118.0 + i, "uncertain": uncertain,
            "reason": None, "steps_per_beat": 0.5 if i % 2 else None, "shared_with": 1}


def _report(n_takes: int, refused=(), imported=None):
    takes = [_take(i, uncertain=(i == 1)) for i in range(n_takes)]
    paths = [t["path"] for t in takes] if imported is None else imported
    return SimpleNamespace(imported=paths, unchanged=[], refused=list(refused), takes=takes)


def _shown(qtbot, report, where=("/data/takes",)):
    dlg = ImportResultDialog(report, list(where), 12)
    qtbot.addWidget(dlg)
    dlg.show()
    qtbot.waitExposed(dlg)
    qtbot.wait(30)
    return dlg


def _bands(dlg) -> list[int]:
    """The empty vertical bands of the panel: above its first line, between its lines,
    below its last (each less the layout's own margin or spacing), and inside its labels."""
    lay = dlg.layout()
    m = lay.contentsMargins()
    items = sorted((w.geometry() for w in dlg.findChildren(QWidget)
                    if w.parentWidget() is dlg and w.isVisible()), key=lambda r: r.top())
    bands = [items[0].top() - m.top()]
    bands += [b.top() - a.bottom() - 1 - lay.spacing() for a, b in zip(items, items[1:])]
    bands.append(dlg.height() - 1 - items[-1].bottom() - m.bottom())
    for label in dlg.findChildren(QLabel):  # a label taller than its lines: empty above and below them
        if label.parentWidget() is dlg and label.isVisible():
            text_height = label.heightForWidth(label.width()) if label.wordWrap() else label.sizeHint().height()
            bands.append(label.height() - text_height)
    return bands


def _rows_fit(tree):
    """Every row in view, the columns whole, no scroll bar, and no empty rows under the last."""
    vp = tree.viewport()
    assert not tree.verticalScrollBar().isVisible() and not tree.horizontalScrollBar().isVisible()
    assert tree.header().length() <= vp.width(), (tree.header().length(), vp.width())
    last = tree.visualItemRect(tree.topLevelItem(tree.topLevelItemCount() - 1))
    for i in range(tree.topLevelItemCount()):
        assert vp.rect().contains(tree.visualItemRect(tree.topLevelItem(i))), f"row {i} out of view"
    assert vp.height() - 1 - last.bottom() <= EMPTY_BAND_PX, f"{vp.height() - 1 - last.bottom()} px of empty rows"


@pytest.mark.parametrize("n_takes", [1, 3, 6])
def test_a_few_takes_are_shown_whole_in_a_panel_of_their_size(qtbot, n_takes):
    dlg = _shown(qtbot, _report(n_takes))
    _rows_fit(dlg.takes)
    assert max(_bands(dlg)) <= EMPTY_BAND_PX, _bands(dlg)
    hint = dlg.sizeHint()
    assert hint.width() >= dlg.takes.header().length() and dlg.size() == hint
    if n_takes > 1:
        button = next(iter(dlg.takes.buttons.values()))  # Check tempo… whole, not cut at the edge
        assert dlg.takes.viewport().rect().contains(button.geometry())


def test_refused_files_and_takes_together(qtbot):
    refused = [("/data/takes/broken.bvh", "no MOTION section"), ("/data/takes/odd.bvh", "no MOTION section")]
    dlg = _shown(qtbot, _report(3, refused=refused))
    for tree in (dlg.table, dlg.takes):
        _rows_fit(tree)
    assert max(_bands(dlg)) <= EMPTY_BAND_PX, _bands(dlg)


def test_nothing_found_is_two_lines_and_a_button(qtbot):
    dlg = _shown(qtbot, SimpleNamespace(imported=[], unchanged=[], refused=[], takes=[]), ("/data/photos",))
    assert not dlg.takes.isVisible() and not dlg.table.isVisible()
    assert max(_bands(dlg)) <= EMPTY_BAND_PX, _bands(dlg)
    fm = dlg.fontMetrics()
    assert dlg.height() <= 8 * fm.height() + 60, dlg.height()  # two short paragraphs and Close


def test_a_long_list_scrolls_inside_a_panel_on_the_screen(qtbot):
    dlg = _shown(qtbot, _report(40))
    tree = dlg.takes
    screen = (dlg.screen() or QApplication.primaryScreen()).availableGeometry()
    assert dlg.height() <= screen.height() and dlg.width() <= screen.width()
    assert tree.verticalScrollBar().isVisible()
    shown = sum(1 for i in range(40) if tree.viewport().rect().intersects(tree.visualItemRect(tree.topLevelItem(i))))
    assert MAX_ROWS - 1 <= shown <= MAX_ROWS + 1, shown
    assert not tree.horizontalScrollBar().isVisible()
