"""Start the editor: ``run(argv) -> exit status``.

``furitsuke [PATH]`` opens PATH (a project, a song, a BVH file or folder);
with no argument the last project, else the built-in demo. After a crash
(a recovery file newer than the last save) it offers to restore the unsaved
changes. ``--smoke-test`` is the packaged build's self-check: demo, Search,
Generate, export a BVH, exit 0; any traceback or Qt plugin warning exits 1.

An uncaught exception anywhere in the editor (a Qt slot, a timer, a virtual
method, a Python thread; a bug in a background job goes the same way through
``JobManager.crash_handler``) first writes the recovery file, then appends the
traceback to ``crash.log`` in the user's data folder, then shows one line
saying where that log is.

Test hooks (environment): ``FURITSUKE_RESTORE=yes|no`` answers the restore
offer; ``FURITSUKE_TEST_SCRIPT=file.py`` runs that file (with ``window`` and
``app`` in its globals) once start-up has finished loading (the one ``exec``
in the program, for tests only); the window's own questions are answered by
``FURITSUKE_ANSWER_<KEY>`` and ``FURITSUKE_LOCATE_SONG|LIBRARY`` (see
``MainWindow.ask`` and ``MainWindow.locate_file``).
"""
from __future__ import annotations

import argparse
import logging
import os
import sys
import tempfile
import threading
import time
import traceback
from pathlib import Path

from . import settings as app_settings
from . import i18n

log = logging.getLogger("furitsuke.app")


# Qt's own command-line options that take a value (kept away from argparse).
_QT_VALUE_OPTIONS = {"-platform", "-platformpluginpath", "-platformtheme", "-plugin", "-style", "-stylesheet",
                     "-display", "-geometry", "-qwindowgeometry", "-qwindowicon", "-qwindowtitle", "-session"}


def _parse(argv):
    argv, qt_args = list(argv), []
    i = 0
    while i < len(argv):
        if argv[i] in _QT_VALUE_OPTIONS and i + 1 < len(argv):
            qt_args += argv[i:i + 2]
            del argv[i:i + 2]
        else:
            i += 1
    p = argparse.ArgumentParser(prog="furitsuke", description="Furitsuke: choreograph a 3D dance to any song.")
    p.add_argument("path", nargs="?", help="a project (.furitsuke), a song, or a BVH file/folder to open")
    p.add_argument("--smoke-test", action="store_true", help="open the demo, Search, Generate, export, exit 0 if all worked")
    p.add_argument("--demo", action="store_true", help="open the built-in demo even if there is a last project")
    args, unknown = p.parse_known_args(argv)
    args.qt_args = qt_args + unknown  # e.g. -platform offscreen, -reverse: for Qt
    return args


def _setup_logging():
    path = app_settings.data_dir() / "furitsuke.log"
    handler = logging.FileHandler(path, encoding="utf-8")
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    root = logging.getLogger("furitsuke")
    if not any(isinstance(h, logging.FileHandler) for h in root.handlers):
        root.addHandler(handler)
    root.setLevel(logging.INFO)


class _Failures:
    """What the smoke test counts as failure: tracebacks and Qt plugin warnings."""

    def __init__(self):
        self.items: list[str] = []


def log_crash(text: str) -> bool:
    """Append a traceback to ``crash.log`` in the user's data folder (never raises)."""
    try:
        with open(app_settings.crash_log_path(), "a", encoding="utf-8") as f:
            f.write(f"--- {time.strftime('%Y-%m-%d %H:%M:%S')}\n{text.rstrip()}\n\n")
        return True
    except Exception:  # a full disk must not turn one crash into two
        return False


def one_line(value: BaseException) -> str:
    """An exception as one short line for a dialog: its type and the first line of
    its message, never a traceback."""
    lines = [ln.strip() for ln in str(value).splitlines() if ln.strip() and "Traceback" not in ln]
    line = f"{type(value).__name__}: {lines[0]}" if lines else type(value).__name__
    return line if len(line) <= 200 else line[:197] + "..."


def crash_message(win, line: str) -> str:
    return (i18n.tr("Something went wrong: {problem} (details in {log})", problem=line.replace("Traceback", "traceback"), log=app_settings.crash_log_path()))


def make_excepthook(window_ref, failures: _Failures, smoke: bool):
    """Uncaught exceptions (in Python code, Qt slots, timers and virtual methods):
    first the window's autosave document is written (the user's work is safe even
    if what failed was an edit), then the traceback goes to the crash log, then
    one line to the user. Each step is guarded so that a failing step cannot stop
    the next, and an exception inside the hook does not recurse. A dialog is
    shown once per distinct message and never on top of another crash dialog
    (a timer failing 60 times a second would otherwise stack dialogs); repeats
    go to the status bar and the log."""
    state = {"busy": False, "dialog": False, "shown": set()}

    def excepthook(etype, value, tb):
        if state["busy"]:  # the hook itself failed: say so plainly and stop
            sys.stderr.write("".join(traceback.format_exception(etype, value, tb)))
            return
        state["busy"] = True
        try:
            win = window_ref()
            saved = None
            if win is not None:
                try:
                    saved = win.save_after_crash()
                except Exception:
                    saved = False
                    sys.stderr.write("could not write the recovery file:\n" + traceback.format_exc())
            try:
                text = "".join(traceback.format_exception(etype, value, tb))
            except Exception:
                text = f"{etype!r}: {value!r} (the traceback could not be formatted)"
            if saved is False:
                text += "\n(the recovery file could not be updated; the previous one was kept)"
            log_crash(text)
            try:
                log.error("uncaught exception\n%s", text)
            except Exception:
                pass
            failures.items.append(text)
            if smoke or win is None:
                sys.stderr.write(text)
                return
            try:
                line = one_line(value)
                message = crash_message(win, line)
            except Exception:
                line = message = "Something went wrong (details in the crash log)"
        finally:
            state["busy"] = False
        dialog = not state["dialog"] and line not in state["shown"]
        state["shown"].add(line)
        state["dialog"] = state["dialog"] or dialog
        try:
            win.show_error(message, dialog=dialog)
        except Exception:
            sys.stderr.write(text)
        finally:
            if dialog:
                state["dialog"] = False

    return excepthook


def _install_hooks(window_ref, failures: _Failures, smoke: bool):
    from PySide6.QtCore import QObject, Qt, QtMsgType, Signal, qInstallMessageHandler

    excepthook = make_excepthook(window_ref, failures, smoke)
    sys.excepthook = excepthook

    class _ToGuiThread(QObject):
        raised = Signal(object)

    # Exceptions in Python threads (e.g. audio decoding) are reported on the GUI
    # thread, where the window may be touched.
    bridge = _ToGuiThread()
    bridge.raised.connect(lambda info: excepthook(*info), Qt.QueuedConnection)

    def thread_hook(args):
        if args.exc_type is SystemExit:
            return
        info = (args.exc_type, args.exc_value, args.exc_traceback)
        if threading.current_thread() is threading.main_thread():
            excepthook(*info)
        else:
            bridge.raised.emit(info)

    threading.excepthook = thread_hook

    def qt_messages(mode, context, message):
        if mode in (QtMsgType.QtWarningMsg, QtMsgType.QtCriticalMsg, QtMsgType.QtFatalMsg):
            log.warning("Qt: %s", message)
            low = message.lower()
            if "plugin" in low and any(w in low for w in ("could not", "cannot", "failed", "not found", "no such", "unable")):
                failures.items.append(f"Qt warning: {message}")
        if smoke or mode != QtMsgType.QtDebugMsg:
            sys.stderr.write(f"Qt: {message}\n")

    qInstallMessageHandler(qt_messages)
    return bridge


def _ask_restore(win) -> bool:
    answer = os.environ.get("FURITSUKE_RESTORE", "").lower()
    if answer in ("yes", "no", "1", "0", "true", "false"):
        return answer in ("yes", "1", "true")
    from PySide6.QtWidgets import QMessageBox

    r = QMessageBox.question(
        win,
        i18n.tr("Restore unsaved changes?"),
        i18n.tr("Furitsuke did not close properly last time. Restore the unsaved changes?"),
        QMessageBox.Yes | QMessageBox.No,
        QMessageBox.Yes,
    )
    return r == QMessageBox.Yes


def startup(win, path=None, demo=False):
    """What opens first: a recovery offer, the given path, the last project, or the demo."""
    doc = win.pending_recovery()
    if doc is not None:
        if _ask_restore(win):
            win.restore_recovery(doc)
            return
        win._clear_recovery()
    if path:
        win.open_path(path)
        return
    last = app_settings.last_project()
    if last and not demo and os.path.exists(last):
        win.open_project(last)
    else:
        win.load_demo()


def _run_test_script(win, app):
    script = os.environ.get("FURITSUKE_TEST_SCRIPT")
    if not script:
        return
    done = {"ran": False}

    def go():
        if done["ran"]:
            return
        done["ran"] = True
        code = Path(script).read_text(encoding="utf-8")
        exec(compile(code, script, "exec"), {"window": win, "app": app, "__name__": "__furitsuke_test__"})

    from PySide6.QtCore import QTimer

    # after the loading job's own bookkeeping has finished
    win.projectLoaded.connect(lambda: QTimer.singleShot(0, go))


def smoke_test(app, win, failures: _Failures) -> int:
    """Demo → Search → Generate → export a BVH; 0 when everything worked."""
    try:
        win.load_demo()
        if not win.wait_idle(600):
            raise RuntimeError("the demo did not load in time")
        m = win.model
        if not m.ready:
            raise RuntimeError(f"demo not ready: {win.errors or 'no song or library'}")
        m.set_selection(0)
        app.processEvents()
        first = m.page(0)
        win.do_search()
        win.wait_idle(120)
        if m.page(0) == first or not m.page(0):
            raise RuntimeError("Search did not show a new page")
        m.set_selected_candidate(m.page(0)[0])
        win.do_set()
        win.do_generate()
        if not win.wait_idle(600):
            raise RuntimeError("Generate did not finish in time")
        if m.dance is None:
            raise RuntimeError(f"Generate made no dance: {win.errors}")
        out = Path(tempfile.mkdtemp(prefix="furitsuke-smoke-")) / "dance.bvh"
        if not win.export_bvh(out) or out.stat().st_size == 0:
            raise RuntimeError("export failed")
        for _ in range(20):
            app.processEvents()
        print(f"smoke test: {m.n_bars} bars, {len(m.library)} moves, exported {out} ({out.stat().st_size} bytes)")
    except Exception:
        traceback.print_exc()
        if win.errors:
            print("smoke test: errors shown: " + "; ".join(win.errors), file=sys.stderr)
        return 1
    finally:
        win.undo_stack.setClean()
        win.close()
    if win.errors:
        print("smoke test: errors shown: " + "; ".join(win.errors), file=sys.stderr)
        return 1
    if failures.items:
        print("smoke test: failures:\n" + "\n".join(failures.items), file=sys.stderr)
        return 1
    print("smoke test: OK")
    return 0


def run(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = _parse(argv)
    from PySide6.QtCore import QCoreApplication, Qt, QTimer
    from PySide6.QtGui import QSurfaceFormat
    from PySide6.QtWidgets import QApplication

    from .views.gl_utils import surface_format

    _setup_logging()
    failures = _Failures()
    app = QApplication.instance()
    if app is None:
        QSurfaceFormat.setDefaultFormat(surface_format())
        QCoreApplication.setAttribute(Qt.AA_ShareOpenGLContexts)
        app = QApplication([sys.argv[0]] + list(args.qt_args))
    app.setOrganizationName(app_settings.ORGANIZATION)
    app.setApplicationName(app_settings.APPLICATION)
    app.setApplicationDisplayName("Furitsuke")
    i18n.install(app)  # the saved choice (View ▸ Language), else the system locale's language

    from .views.main_window import MainWindow

    holder = {}
    holder["bridge"] = _install_hooks(lambda: holder.get("win"), failures, args.smoke_test)
    win = MainWindow(interactive=not args.smoke_test)
    holder["win"] = win
    win.show()
    if args.smoke_test:
        return smoke_test(app, win, failures)
    _run_test_script(win, app)
    QTimer.singleShot(0, lambda: startup(win, args.path, args.demo))
    return app.exec()


if __name__ == "__main__":
    sys.exit(run())
