"""The candidate panel's filter line: what the selected bar's search is restricted to, and Clear.

Hidden while the bar has no filter. ``show_summary(summary, library)`` takes
``BarSearches.filter_summary(bar)`` (plain values) and words it: the takes (by
name when there are few), the tempo range, the mirror choice, the moves chosen
on the map, and how many moves the filter lets through. **Clear filter**
emits ``clearRequested``; the window turns it into an undoable command.
"""
from __future__ import annotations

from typing import Optional

from PySide6.QtCore import Signal
from PySide6.QtWidgets import QHBoxLayout, QLabel, QPushButton, QSizePolicy, QWidget

from .. import i18n, wording

NAMED_TAKES = 2  # up to this many takes are named; more are counted


def filter_words(summary: dict, library) -> list[str]:
    """The filter's conditions, each in a few words (the order of the Library panel's controls)."""
    parts = []
    takes = summary.get("takes")
    if takes is not None:
        if len(takes) <= NAMED_TAKES:
            names = ", ".join(wording.take_name(library, p) for p in takes) if library is not None else ""
            parts.append(i18n.tr("takes: {names}", names=names) if names else i18n.tr("no take"))
        else:
            parts.append(i18n.tr("{count} takes", count=len(takes)))
    lo, hi = summary.get("bpm_min"), summary.get("bpm_max")
    if lo is not None and hi is not None:
        parts.append(i18n.tr("{low}–{high} BPM", low=f"{lo:g}", high=f"{hi:g}"))
    elif lo is not None:
        parts.append(i18n.tr("from {low} BPM", low=f"{lo:g}"))
    elif hi is not None:
        parts.append(i18n.tr("up to {high} BPM", high=f"{hi:g}"))
    if summary.get("mirrored") is True:
        parts.append(i18n.tr("mirrored only"))
    elif summary.get("mirrored") is False:
        parts.append(i18n.tr("unmirrored only"))
    if summary.get("segments") is not None:
        parts.append(i18n.tr("{count} moves chosen", count=summary["segments"]))
    return parts


class FilterLine(QWidget):
    clearRequested = Signal()

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setObjectName("filterLine")
        self.label = QLabel(self)
        self.label.setObjectName("filterLabel")
        self.label.setStyleSheet("color: #7fc8ff;")
        self.label.setSizePolicy(QSizePolicy.Ignored, QSizePolicy.Preferred)
        self.clear_button = QPushButton(self)
        self.clear_button.setObjectName("clearFilterButton")
        self.texts = i18n.Texts(self)
        self.texts.add(self.clear_button.setText, lambda: i18n.tr("Clear filter"))
        self.texts.add(self.clear_button.setToolTip,
                       lambda: i18n.tr("Search this bar over the whole library again (undoable)"))
        self.clear_button.clicked.connect(self.clearRequested)
        lay = QHBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(self.label, 1)
        lay.addWidget(self.clear_button)
        self._summary: Optional[dict] = None
        self.hide()

    def show_summary(self, summary: Optional[dict], library=None) -> None:
        """Show the bar's filter (None: hide the line)."""
        self._summary = summary
        if summary is None:
            self.hide()
            return
        text = i18n.tr("Filter: {conditions}", conditions=" · ".join(filter_words(summary, library)))
        text += "  " + i18n.tr("({count} moves)", count=summary.get("matches", 0))
        self.label.setText(text)
        self.label.setToolTip(text)
        self.show()

    def text(self) -> str:
        return self.label.text() if self.isVisible() or self._summary is not None else ""


def empty_page_text(summary: Optional[dict]) -> str:
    """Why a bar's page is empty: nothing the filter lets through, all of it shown, or all of the library."""
    if summary is not None and summary.get("matches", 0) == 0:
        return i18n.tr("no move matches the filter")
    if summary is not None:
        return i18n.tr("every move the filter lets through has been shown")
    return i18n.tr("every candidate has been shown")
