"""Engine jobs off the GUI thread.

``JobManager.start(title, fn, on_done)`` runs ``fn(progress)`` on a worker
thread (``start_quietly``: work ahead that the user is not told of).
``progress`` is an ``engine.progress.Progress`` whose updates arrive on the
GUI thread as the manager's ``jobProgress`` signal; ``cancel()`` makes the
engine raise ``Cancelled`` at its next check. The result (or the error's
one-line message) is delivered on the GUI thread, where the caller applies it
as an undo command. The worker never touches a widget or a model. A job that
fails with a bug (any exception but ``FuritsukeError``) also goes through
``JobManager.crash_handler`` (the editor's: recovery file, crash log).
"""
from __future__ import annotations

import logging
import threading
import time
import traceback
from typing import Callable, Optional

from PySide6.QtCore import QEventLoop, QObject, QRunnable, QThreadPool, QTimer, Signal

from engine.errors import Cancelled, FuritsukeError
from engine.progress import Progress
from . import engine_text

log = logging.getLogger("furitsuke.app")


class _Signals(QObject):
    progress = Signal(float, str)
    done = Signal(object)
    failed = Signal(str, str)  # one-line message, traceback (for the log)
    cancelled = Signal()


class _SignalProgress(Progress):
    """A Progress that forwards updates as a Qt signal, at most ~4 per second: each
    value shown repaints the window at once (QProgressBar.setValue), tens of ms
    with the GL views on a software renderer, time a first start needs. A new stage
    (a new message) is forwarded at once: dropped, the bar kept the last stage's name
    through the next one (a song stuck at "decoding 75 %" while its beats were tracked)."""

    def __init__(self, signals: _Signals):
        super().__init__()
        self._signals = signals
        self._last = 0.0
        self._shown = None  # the message last forwarded

    def update(self, fraction: float, message: str = "") -> None:
        super().update(fraction, message)
        now = time.monotonic()
        if now - self._last > 0.25 or self.fraction >= 1.0 or self.message != self._shown:
            self._last, self._shown = now, self.message
            # said here, in the editor's language: a signal carries plain text
            self._signals.progress.emit(self.fraction, engine_text.text(self.message))


class Job(QRunnable):
    def __init__(self, title: str, fn: Callable[[Progress], object]):
        super().__init__()
        self.setAutoDelete(False)
        self.title = title
        self.fn = fn
        self.signals = _Signals()
        self.progress = _SignalProgress(self.signals)
        self.finished = threading.Event()
        self.result = None
        self.error: Optional[str] = None

    def run(self):  # worker thread: no widgets, no models
        try:
            result = self.fn(self.progress)
            self.progress.check()
        except Cancelled:
            self.finished.set()
            self.signals.cancelled.emit()
            return
        except FuritsukeError as err:
            self.error = engine_text.error_text(err)
            self.finished.set()
            self.signals.failed.emit(self.error, "")
            return
        except Exception as err:  # a bug: short message for the user, traceback for the log
            self.error = f"{type(err).__name__}: {err}"
            self.finished.set()
            self.signals.failed.emit(self.error, traceback.format_exc())
            return
        self.result = result
        self.finished.set()
        self.signals.done.emit(result)

    def cancel(self):
        self.progress.cancel()


class JobManager(QObject):
    """Runs jobs and reports the newest one's progress to the status bar."""

    jobStarted = Signal(str)
    jobProgress = Signal(float, str)
    jobEnded = Signal(str)  # title; emitted after the job's callback ran
    jobFailed = Signal(str, str, str)  # title, message, traceback

    def __init__(self, parent=None):
        super().__init__(parent)
        self.pool = QThreadPool(self)
        self.pool.setMaxThreadCount(2)
        self.pool.setExpiryTimeout(-1)  # keep the two threads: starting one again cost ~5 ms of a click
        self.jobs: list[Job] = []
        self._quiet: list[Job] = []  # start_quietly's: work ahead the user did not ask for
        # crash_handler(title, message, traceback) -> the message to show, called
        # on the GUI thread when a job fails with a bug (not a FuritsukeError)
        self.crash_handler: Optional[Callable[[str, str, str], Optional[str]]] = None

    @property
    def busy(self) -> bool:
        return bool(self.jobs)

    def start(self, title: str, fn, on_done=None, on_error=None, on_cancel=None, *,
              valid_while: Optional[Callable[[], object]] = None, on_stale=None, on_end=None) -> Job:
        """Run ``fn(progress)`` on a worker; ``on_done(result)`` on the GUI thread.

        ``valid_while()`` (e.g. ``lambda: model.revision("song", "library")``) is
        read when the job starts and again when it is done: if it changed, the
        result no longer fits what it was computed from and ``on_stale()`` is
        called instead of ``on_done`` (the one place stale results are dropped).
        ``on_end()``: after any of those, however the job ended.
        """
        job = Job(title, fn)
        started_at = valid_while() if valid_while is not None else None

        def finish():
            if job in self.jobs:
                self.jobs.remove(job)
            if on_end is not None:
                on_end()
            self.jobEnded.emit(title)

        def done(result):
            try:
                if valid_while is not None and valid_while() != started_at:
                    if on_stale is not None:
                        on_stale()
                elif on_done is not None:
                    on_done(result)
            finally:
                finish()

        def failed(message, tb):
            # The job is over before the error is told: a modal error dialog must
            # not sit in front of the job's progress and Cancel button.
            finish()
            if tb and self.crash_handler is not None:
                # a bug, not bad input: the crash handler keeps the user's work,
                # logs the traceback and gives the line to show
                try:
                    message = self.crash_handler(title, message, tb) or message
                except Exception:
                    pass
            if on_error is not None:
                on_error(message)
            else:
                self.jobFailed.emit(title, message, tb)

        def cancelled():
            try:
                if on_cancel is not None:
                    on_cancel()
            finally:
                finish()

        job.signals.done.connect(done)
        job.signals.failed.connect(failed)
        job.signals.cancelled.connect(cancelled)
        job.signals.progress.connect(lambda f, m: self.jobProgress.emit(f, m))
        self.jobs.append(job)
        self.jobStarted.emit(title)
        self.pool.start(job)
        return job

    def start_quietly(self, title: str, fn, on_end=None) -> Job:
        """Run ``fn(progress)`` on a worker without telling the user: work the
        editor does ahead on its own (the next Search press's columns), whose
        result stays in the engine. Not in the status bar, not ``busy``, not
        stopped by Cancel (it is short); ``wait_idle`` waits for it too. A failure
        is logged, not shown: it only means the work is done later, when asked
        for. ``on_end()`` on the GUI thread however it ended."""
        job = Job(title, fn)

        def end(*_):
            if job in self._quiet:
                self._quiet.remove(job)
            if on_end is not None:
                on_end()

        def failed(message, tb):
            log.error("%s (done in the background, not shown): %s\n%s", title, message, tb)
            end()

        job.signals.done.connect(end)
        job.signals.failed.connect(failed)
        job.signals.cancelled.connect(end)
        self._quiet.append(job)
        self.pool.start(job)
        return job

    def cancel_all(self):
        for job in list(self.jobs):
            job.cancel()

    def wait_idle(self, timeout_s: float = 120.0) -> bool:
        """Spin the event loop until every job's callback ran (tests, smoke test, quit)."""
        deadline = time.monotonic() + timeout_s
        loop = QEventLoop()
        while (self.jobs or self._quiet) and time.monotonic() < deadline:
            QTimer.singleShot(10, loop.quit)
            loop.exec()
        return not (self.jobs or self._quiet)
