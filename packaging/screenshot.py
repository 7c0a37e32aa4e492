"""Take docs/screenshot.png of the editor on the demo (run by the app itself).

    FURITSUKE_HOME=$(mktemp -d) FURITSUKE_TEST_SCRIPT=packaging/screenshot.py \
        xvfb-run -a -s "-screen 0 1600x1000x24" furitsuke --demo

Selects a chorus bar, runs a Search, sets a candidate, generates the dance,
moves the play head into the chorus, and saves the window.
"""
import os
import time
from pathlib import Path

from PySide6.QtCore import QTimer

OUT = Path(os.environ.get("FURITSUKE_SCREENSHOT", "docs/screenshot.png"))  # run from the repository root

win, qapp = window, app  # noqa: F821 - provided by app/main.py's test-script hook
win.resize(1500, 920)
m = win.model
m.set_selection(14)
qapp.processEvents()
win.search()
page = m.searches.page(14)
if page:
    win.document.mark(page[1], True)
    win.search()
    m.set_selected_candidate(m.searches.page(14)[0])
    win.document.set_candidate()
win.document.generate()
win.wait_idle(300)
m.set_selection(15)
win.seek(31.3)


def pump(seconds):
    end = time.time() + seconds
    while time.time() < end:
        qapp.processEvents()
        time.sleep(0.02)


def shoot():
    pump(1.5)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    win.grab().save(str(OUT))
    print(f"saved {OUT}", flush=True)
    win.undo_stack.setClean()
    qapp.quit()


QTimer.singleShot(500, shoot)
