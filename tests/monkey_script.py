"""The monkey: random gestures on the running editor (run by tests/test_monkey.py
through ``FURITSUKE_TEST_SCRIPT``; ``window`` and ``app`` are given).

Settings (environment): ``FURITSUKE_MONKEY_SEED``, ``FURITSUKE_MONKEY_GESTURES``
(how many gestures: a count, not a time, so that a seed replays the same run on a
slow machine and a fast one), ``FURITSUKE_MONKEY_LOG`` (each gesture is appended,
so a failure can be read and replayed with the same seed), ``FURITSUKE_MONKEY_FILES``
(JSON: songs, BVH files and folders, junk files to drop). Among the gestures:
adding, removing and moving dancers and clicking their timeline rows, and on View ▸ Stage
dragging formation dots and picking Edit ▸ Group's entries (issue 26).
"""
import json
import os
import random
import time
from pathlib import Path

from PySide6.QtCore import QMimeData, QPoint, QPointF, Qt, QTimer, QUrl
from PySide6.QtGui import QDropEvent, QKeySequence
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QAbstractButton, QApplication, QFileDialog, QWidget

seed = int(os.environ["FURITSUKE_MONKEY_SEED"])
gestures = int(os.environ.get("FURITSUKE_MONKEY_GESTURES", "150"))
log_path = Path(os.environ["FURITSUKE_MONKEY_LOG"])
files = json.loads(os.environ.get("FURITSUKE_MONKEY_FILES", "{}"))
rng = random.Random(seed)
window.prompter.interactive = False  # no modal questions: the monkey answers nothing
# A file dialog is a user pressing Cancel (the monkey drops files instead).
QFileDialog.getOpenFileName = staticmethod(lambda *a, **k: ("", ""))
QFileDialog.getSaveFileName = staticmethod(lambda *a, **k: ("", ""))
QFileDialog.getExistingDirectory = staticmethod(lambda *a, **k: "")
project = str(log_path.with_name("monkey.furitsuke"))

# keys a user presses; not the ones that open a file dialog or quit
KEYS = ["Space", "Shift+Space", "Ctrl+Z", "Ctrl+Shift+Z", "Ctrl+F", "Ctrl+Return", "Ctrl+G", "Delete",
        "Ctrl+L", "Ctrl+Shift+L", "Escape", "1", "2", "3", "4", "5", "6", "Alt+1", "Alt+3", "Left", "Right",
        "Shift+Left", "Shift+Right", "Home", "End", "+", "-", "F"]
SIZES = [(800, 550), (1000, 700), (1400, 900), (900, 620), (1200, 800)]


def note(text):
    with open(log_path, "a", encoding="utf-8") as f:
        f.write(f"{time.monotonic():.3f} {text}\n")


def visible_widgets():
    return [w for w in window.findChildren(QWidget) if w.isVisible() and w.width() > 4 and w.height() > 4
            and w.window() is window]


def random_point(w):
    return QPoint(rng.randrange(1, max(2, w.width() - 1)), rng.randrange(1, max(2, w.height() - 1)))


def click():
    ws = visible_widgets()
    w = rng.choice(ws)
    if isinstance(w, QAbstractButton) and "quit" in w.text().lower():
        return
    p = random_point(w)
    button = rng.choice([Qt.LeftButton, Qt.LeftButton, Qt.LeftButton, Qt.RightButton])
    note(f"click {type(w).__name__} {w.objectName()} {p.x()},{p.y()} {button}")
    if button == Qt.RightButton:
        return  # a context menu would block in its own loop; the bar menu's actions are keys here
    QTest.mouseClick(w, button, Qt.NoModifier, p)


def click_timeline():
    tl = window.timeline
    m = window.model
    if m.song is None:
        return
    t = rng.uniform(0.0, float(m.song.duration))
    where = rng.choice(["strip", "wave", "ruler"])
    p = {"strip": tl.strip_point, "wave": tl.wave_point, "ruler": tl.ruler_point}[where](t)
    target = tl.plot.viewport()
    mods = Qt.ShiftModifier if rng.random() < 0.2 else Qt.NoModifier
    note(f"timeline {where} {t:.2f}")
    QTest.mouseClick(target, Qt.LeftButton, mods, target.mapFrom(tl, p))


def drag():
    w = rng.choice([window.viewport, window.timeline.plot.viewport()] + [c.view for c in window.panel.cells])
    a, b = random_point(w), random_point(w)
    note(f"drag {type(w).__name__} {a.x()},{a.y()} -> {b.x()},{b.y()}")
    QTest.mousePress(w, Qt.LeftButton, Qt.NoModifier, a)
    for i in range(1, 6):
        QTest.mouseMove(w, a + (b - a) * i / 5)
    QTest.mouseRelease(w, Qt.LeftButton, Qt.NoModifier, b)


def key():
    k = rng.choice(KEYS)
    seq = QKeySequence(k)
    combo = seq[0]
    target = QApplication.focusWidget() or window
    note(f"key {k} -> {type(target).__name__}")
    QTest.keyClick(target, combo.key(), combo.keyboardModifiers())


def undo_redo():
    n = rng.randint(1, 4)
    undo = rng.random() < 0.6
    note(f"{'undo' if undo else 'redo'} x{n}")
    for _ in range(n):
        (window.undo_stack.undo if undo else window.undo_stack.redo)()


def drop():
    kinds = [k for k in ("songs", "bvh", "junk") if files.get(k)]
    if os.path.exists(project):
        kinds.append("project")
    if not kinds:
        return
    kind = rng.choice(kinds)
    path = project if kind == "project" else rng.choice(files[kind])
    note(f"drop {kind} {path}")
    mime = QMimeData()
    mime.setUrls([QUrl.fromLocalFile(path)])
    window.dropEvent(QDropEvent(QPointF(300, 300), Qt.CopyAction, mime, Qt.LeftButton, Qt.NoModifier))


def resize():
    size = rng.choice(SIZES)
    note(f"resize {size}")
    window.resize(*size)


def save():
    if window.model.song is None:
        return
    note(f"save {project}")
    window.save_project(project)


def search_set_generate():
    m = window.model
    what = rng.choice(["search", "set", "generate", "mark"])
    note(f"do {what}")
    if what == "search":
        window.search()
    elif what == "set":
        page = m.searches.page(m.selected_bar) if m.selected_bar is not None and m.ready else []
        if page:
            m.set_selected_candidate(rng.choice(page))
        window.document.set_candidate()
    elif what == "generate":
        window.document.generate()
    elif m.selected_bar is not None and m.ready and m.searches.page(m.selected_bar):
        window.document.mark(rng.choice(m.searches.page(m.selected_bar)), rng.random() < 0.7)


def dancers():
    """Edit ▸ Dancers: add, remove or move one (up to six, never none), or click another dancer's row."""
    m = window.model
    what = rng.choice(["add", "add", "remove", "up", "down", "row"])
    note(f"dancers {what} ({m.n_dancers}, current {m.current_dancer})")
    if what == "row":
        if m.song is None:
            return
        tl = window.timeline
        row = rng.randrange(m.n_dancers)
        target = tl.plot.viewport()
        QTest.mouseClick(target, Qt.LeftButton, Qt.NoModifier,
                         target.mapFrom(tl, tl.strip_point(rng.uniform(0.0, float(m.song.duration)), row)))
        return
    action = {"add": window.act_add_dancer, "remove": window.act_remove_dancer, "up": window.act_dancer_up,
              "down": window.act_dancer_down}[what]
    action.trigger()  # a disabled action does nothing, as in the menu


def stage():
    """View ▸ Stage (shown the first time): a formation dot dragged somewhere, or one of Edit ▸
    Group's entries (a preset, a mode, travel counts, hold on spot, remove the keyframe)."""
    dock, view = window.stage_dock, window.stage_view
    if not dock.isVisible():
        note("stage show")
        dock.show()
        QApplication.processEvents()
    if rng.random() < 0.2:
        acts = window.act_presets + window.act_modes + window.act_travel + [window.act_hold_on_spot,
                                                                           window.act_remove_keyframe]
        a = rng.choice(acts)
        note(f"stage menu {a.text()} (enabled {a.isEnabled()})")
        a.trigger()  # a disabled action does nothing, as in the menu
        return
    if not view.spots or not view.isVisible():
        return
    i = rng.randrange(len(view.spots))
    a, b = view.to_pixel(*view.spots[i][:2]).toPoint(), random_point(view)
    note(f"stage drag dancer {i} {a.x()},{a.y()} -> {b.x()},{b.y()}")
    QTest.mousePress(view, Qt.LeftButton, Qt.NoModifier, a)
    for k in range(1, 4):
        QTest.mouseMove(view, a + (b - a) * k / 3)
    QTest.mouseRelease(view, Qt.LeftButton, Qt.NoModifier, b)


GESTURES = [(click, 30), (click_timeline, 12), (drag, 8), (key, 25), (undo_redo, 8), (drop, 3),
            (resize, 3), (save, 2), (search_set_generate, 9), (dancers, 6), (stage, 8)]
choices = [g for g, w in GESTURES for _ in range(w)]


made = 0


def step():
    global made
    if made >= gestures:
        note(f"done: {made} gestures")
        window.jobs.cancel_all()
        window.wait_idle(60)
        window.undo_stack.setClean()
        window.document.set_clean()
        QTimer.singleShot(0, app.quit)
        return
    rng.choice(choices)()
    made += 1
    QTimer.singleShot(rng.choice([5, 20, 60, 150]), step)


note(f"seed {seed}, {gestures} gestures")
QTimer.singleShot(100, step)
