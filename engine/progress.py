"""The small progress/cancel object every long engine job takes.

Engine functions call ``progress.update(fraction, message)`` now and then and
``progress.check()`` at safe points; ``check`` raises :class:`Cancelled` once
``cancel()`` was called (from any thread). The editor's worker subclasses or
wraps it to forward updates as Qt signals; the command line prints a bar.
"""
from __future__ import annotations

import threading
from typing import Callable, Optional

from engine.errors import Cancelled


class Progress:
    def __init__(self, callback: Optional[Callable[[float, str], None]] = None):
        self._callback = callback
        self._cancel = threading.Event()
        self.fraction = 0.0
        self.message = ""

    def update(self, fraction: float, message: str = "") -> None:
        """Report ``fraction`` in [0, 1] done; also a cancellation point."""
        self.fraction = min(max(float(fraction), 0.0), 1.0)
        if message:
            self.message = message
        if self._callback is not None:
            self._callback(self.fraction, self.message)
        self.check()

    def check(self) -> None:
        if self._cancel.is_set():
            raise Cancelled("cancelled")

    def cancel(self) -> None:
        self._cancel.set()

    @property
    def cancelled(self) -> bool:
        return self._cancel.is_set()

    def sub(self, start: float, stop: float) -> "SubProgress":
        """A view reporting into ``[start, stop]`` of this progress."""
        return SubProgress(self, start, stop)


class SubProgress(Progress):
    def __init__(self, parent: Progress, start: float, stop: float):
        super().__init__()
        self._parent, self._start, self._stop = parent, start, stop
        self._cancel = parent._cancel

    def update(self, fraction: float, message: str = "") -> None:
        self._parent.update(self._start + (self._stop - self._start) * min(max(fraction, 0.0), 1.0), message)


NULL = Progress()
