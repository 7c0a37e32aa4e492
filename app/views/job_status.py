"""The status bar's job display: the running job's title, its progress and Cancel.

``JobStatus(jobs, status_bar)`` puts its three widgets at the right of the
status bar and follows the job manager's signals. They show a quarter of a
second after a job starts, so that a short job (a Search) ends before the
progress bar would flash, and hide once no job is left.
"""
from __future__ import annotations

from PySide6.QtCore import QObject, QTimer
from PySide6.QtWidgets import QLabel, QProgressBar, QPushButton, QStatusBar

from .. import i18n

SHOW_AFTER_MS = 250


class JobStatus(QObject):
    # Three widgets of the status bar's own, not one holding them: a hidden holder
    # keeps the width of an earlier, longer title.
    def __init__(self, jobs, status_bar: QStatusBar):
        super().__init__(status_bar)
        self.jobs = jobs
        self.label = QLabel(status_bar)
        self.progress = QProgressBar(status_bar)
        self.progress.setRange(0, 1000)
        self.progress.setMaximumWidth(220)
        self.cancel = QPushButton(status_bar)
        self.cancel.setObjectName("cancelJobButton")
        self.cancel.clicked.connect(jobs.cancel_all)
        i18n.Texts(self).add(self.cancel.setText, lambda: i18n.tr("Cancel"))
        self.widgets = (self.label, self.progress, self.cancel)
        for w in self.widgets:
            status_bar.addPermanentWidget(w)
            w.hide()
        jobs.jobStarted.connect(self._started)
        jobs.jobProgress.connect(self._progressed)
        jobs.jobEnded.connect(self._ended)

    def _started(self, title: str):
        self.label.setText(title)
        self.progress.setValue(0)
        QTimer.singleShot(SHOW_AFTER_MS, self, self._show_if_busy)  # not after the status bar is gone

    def _show_if_busy(self):
        if self.jobs.busy:
            for w in self.widgets:
                w.show()

    def _progressed(self, frac: float, msg: str):
        self.progress.setValue(int(frac * 1000))
        if msg:
            self.progress.setFormat(f"{msg} %p%")

    def _ended(self, title: str):
        if not self.jobs.busy:
            for w in self.widgets:
                w.hide()
            self.label.clear()  # a finished job's title, in the language of its time
