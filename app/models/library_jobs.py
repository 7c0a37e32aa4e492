"""The Library panel's long work, on a worker: a take's beat curve for Fix tempo….

Reading a take's motion from the library and analysing it
(``engine.library.motion_curves.beat_curve``) takes a noticeable moment on a long
take, so it never runs on the GUI thread. ``TakeCurves(model, jobs)`` starts it
on the document's ``JobManager`` (``app.workers``: shown in the status bar like
every job) and hands the curve to ``on_curve`` on the GUI thread; the request it
returns is cancelled when the dialog waiting for it goes away, and a cancelled
request calls nothing, however far its job had got. A curve that arrives after
another library was opened is dropped too (``valid_while``), whoever asked for it.
"""
from __future__ import annotations

from typing import Callable, Optional

import numpy as np

from engine.library.motion_curves import beat_curve

from .. import i18n, wording


def beat_curve_job(library, take_id: int):
    """``job(progress)`` for ``app.workers``: the take's beat curve
    ``(times (A,) s from its first frame, key-joint speed (A,))``, read and computed on the worker."""
    take_id = int(take_id)

    def job(progress):
        motion = library.take_motion(take_id)
        progress.check()
        return beat_curve(motion)

    return job


class CurveRequest:
    """One take's curve on its way; ``cancel()`` stops the job and drops its result."""

    def __init__(self):
        self.job = None
        self.cancelled = False
        self.done = False

    def cancel(self) -> None:
        self.cancelled = True
        if self.job is not None:
            self.job.cancel()


class TakeCurves:
    """Beat curves of library takes, computed on ``jobs`` (a ``JobManager``)."""

    def __init__(self, model, jobs):
        self.model = model
        self.jobs = jobs

    def start(self, take_id: int, on_curve: Callable[[np.ndarray, np.ndarray], None],
              on_error: Optional[Callable[[str], None]] = None) -> CurveRequest:
        """Compute take ``take_id``'s curve of the model's library on a worker; then
        ``on_curve(times, speed)`` (or ``on_error(one line)``) on the GUI thread, unless
        the request was cancelled first."""
        library = self.model.library
        request = CurveRequest()

        def arrived(curve):
            request.done = True
            if not request.cancelled:
                on_curve(*curve)

        def failed(message: str):
            request.done = True
            if not request.cancelled and on_error is not None:
                on_error(message)

        def cancelled():  # by the request, or by the status bar's Cancel: the dialog must not wait on
            request.done = True
            if not request.cancelled and on_error is not None:
                on_error(i18n.tr("Cancelled: the beat curve is not drawn; the grid still works."))

        def stale():  # another library was opened meanwhile: the take is not the one asked for
            request.done = True

        name = wording.take_name(library, library.take(take_id).path)
        # id: the library asked of is alive in this closure, so no other can take its id meanwhile
        request.job = self.jobs.start(i18n.tr("Reading the beats of {take}", take=name),
                                      beat_curve_job(library, take_id), arrived, on_error=failed,
                                      on_cancel=cancelled, valid_while=lambda: id(self.model.library),
                                      on_stale=stale)
        return request
