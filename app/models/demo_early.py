"""The demo, started before the window exists.

On a start that will open the built-in demo, ``start(data_dir, cache_dir)``
runs the demo job (:func:`app.models.engine_jobs.demo_job`: made on first use, opened,
its dance generated) on a plain thread at once, while Qt imports and builds
the window. The document's Load Demo then calls ``take(data_dir, cache_dir)``
and gets a job that waits for that run (forwarding its progress, and
cancellable like any job) instead of starting again. ``cancel()`` stops a run
nobody took (the start opened something else, or the editor is quitting).
"""
from __future__ import annotations

import threading
from typing import Callable, Optional

from engine.errors import Cancelled
from engine.progress import Progress

_early: dict = {}  # (data_dir, cache_dir) -> _Run


class _Run:
    def __init__(self, fn: Callable[[Progress], object]):
        self.progress = Progress()
        self.finished = threading.Event()
        self.result = None
        self.error: Optional[BaseException] = None
        threading.Thread(target=self._run, args=(fn,), name="demo-early", daemon=True).start()

    def _run(self, fn):
        try:
            self.result = fn(self.progress)
        except BaseException as err:  # given to the job that takes this run, raised there
            self.error = err
        finally:
            self.finished.set()

    def wait(self, progress: Progress):
        """The run's result, once it has finished; its progress shown on ``progress``."""
        try:
            while not self.finished.wait(0.05):
                progress.update(self.progress.fraction, self.progress.message)  # also the cancel check
        except Cancelled:
            self.progress.cancel()
            raise
        if self.error is not None:
            raise self.error
        return self.result


def _key(data_dir, cache_dir) -> tuple[str, str]:
    return str(data_dir), str(cache_dir)


def start(data_dir, cache_dir) -> None:
    from .engine_jobs import demo_job

    key = _key(data_dir, cache_dir)
    if key not in _early:
        _early[key] = _Run(demo_job(data_dir, cache_dir))


def take(data_dir, cache_dir) -> Optional[Callable[[Progress], object]]:
    """A job that waits for the early run for these folders, or None when there is none."""
    run = _early.pop(_key(data_dir, cache_dir), None)
    return None if run is None else run.wait


def cancel() -> None:
    while _early:
        _, run = _early.popitem()
        run.progress.cancel()
