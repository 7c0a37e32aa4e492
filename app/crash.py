"""What the editor does when something goes wrong that nobody caught.

An uncaught exception anywhere in the editor (a Qt slot, a timer, a virtual
method, a Python thread; a bug in a background job goes the same way through
``JobManager.crash_handler``) first keeps the user's work (the document's
recovery file), then appends the traceback to ``crash.log`` in the user's data
folder, then shows one line saying where that log is. A native crash (a
segmentation fault in Qt or a GL driver) leaves its trace in the same log
through ``faulthandler``, enabled at start.

Nothing here knows the window: the hooks take a function returning the object
to report to (anything with ``save_after_crash()`` and ``show_error()``), so
``app.main`` and the document import this module, and it imports neither.
"""
from __future__ import annotations

import faulthandler
import logging
import sys
import threading
import time
import traceback

from . import settings as app_settings

log = logging.getLogger("furitsuke.app")

_native_log = None  # the open crash log faulthandler writes into (kept open for the whole run)


class Failures:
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


def enable_native_crash_log() -> bool:
    """Let a native crash (SIGSEGV, SIGABRT, SIGBUS, SIGFPE, SIGILL) write every
    thread's Python stack into ``crash.log`` before the process dies, so that
    one always leaves a trace. The log is opened once, for appending, and kept
    open (faulthandler writes to the file descriptor at crash time, when
    nothing may be allocated). Returns whether it is on; never raises."""
    global _native_log
    if _native_log is not None:
        return True
    try:
        _native_log = open(app_settings.crash_log_path(), "a", encoding="utf-8")
        faulthandler.enable(file=_native_log, all_threads=True)
        return True
    except Exception as err:
        log.warning("could not enable the native crash log: %s", err)
        return False


def one_line(value: BaseException) -> str:
    """An exception as one short line for a dialog: its type and the first line of
    its message, never a traceback."""
    lines = [ln.strip() for ln in str(value).splitlines() if ln.strip() and "Traceback" not in ln]
    line = f"{type(value).__name__}: {lines[0]}" if lines else type(value).__name__
    return line if len(line) <= 200 else line[:197] + "..."


def crash_message(line: str) -> str:
    """The one line the user reads after a crash, naming the log."""
    from PySide6.QtCore import QCoreApplication

    text = QCoreApplication.translate("crash", "Something went wrong: %1 (details in %2)")
    return text.replace("%1", line.replace("Traceback", "traceback")).replace("%2", str(app_settings.crash_log_path()))


def report_job_crash(document, title: str, message: str, tb: str) -> str:
    """A background job failed with a bug: as for any uncaught exception, the
    recovery file first (``document.save_after_crash()``), then the traceback to
    the crash log; returns the line for the user."""
    saved = document.save_after_crash()
    log_crash(f"in the background job {title!r}:\n{tb}"
              + ("\n(the recovery file could not be updated)" if saved is False else ""))
    return crash_message(message.splitlines()[0] if message else title)


def make_excepthook(window_ref, failures: Failures, smoke: bool):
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
                message = crash_message(line)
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


def install_hooks(window_ref, failures: Failures, smoke: bool):
    """Route every uncaught exception (Python, Qt, threads) and Qt's warnings;
    returns the object that must stay alive for thread exceptions to arrive."""
    from PySide6.QtCore import QObject, Qt, QtMsgType, Signal, qInstallMessageHandler

    enable_native_crash_log()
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
