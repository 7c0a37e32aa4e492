"""What an import did, in a panel that stays until it is closed: how many files
came in, which were refused and why, or that nothing was found, and every take
with what was guessed for it (tempo, level, whether it was uncertain, the takes
danced together with it, its song: ``ImportReport.takes``, from
``engine.library.take_listing``). An uncertain take has a **Check tempo…** button
(``checkTempo(take_id)``) that opens the Library's Fix tempo… on it.

``import_summary(report, paths, n_moves)`` is the one line for the status bar;
``needs_attention(report)`` says when the dialog is shown as well (something
refused, nothing found at all, or a take uncertain); any other import with takes
opens it too, to list them.

The panel is as large as what it says: each list as tall as its rows (up to
``MAX_ROWS``, then it scrolls) and as wide as its columns, the text at a
reading width, no empty rows or lines (``ImportResultDialog.sizeHint``).
"""
from __future__ import annotations

import os

from PySide6.QtCore import QSize, Qt, Signal
from PySide6.QtWidgets import (
    QApplication,
    QDialog,
    QDialogButtonBox,
    QHeaderView,
    QLabel,
    QPushButton,
    QTreeWidget,
    QTreeWidgetItem,
    QVBoxLayout,
)
from .. import i18n
from .. import engine_text
from ..models.formats import import_kinds, import_suffixes

MAX_ROWS = 12  # a list longer than this scrolls rather than growing past the screen
READING_CHARS = 64  # the summary and the advice wrap at about this many characters


def nothing_found(report) -> bool:
    return not (report.imported or report.unchanged or report.refused)


def uncertain_takes(report) -> list[dict]:
    return [e for e in getattr(report, "takes", []) if e.get("uncertain")]


def needs_attention(report) -> bool:
    return bool(report.refused) or nothing_found(report) or bool(uncertain_takes(report))


def _where(paths) -> str:
    paths = [str(p) for p in paths]
    return paths[0] if len(paths) == 1 else i18n.tr("%n places", None, len(paths))


def _suffixes() -> str:
    """What the library reads (the format table), as the user reads it: ``.vmd, .bvh``."""
    return ", ".join(import_suffixes())


def import_summary(report, paths, n_moves: int) -> str:
    if nothing_found(report):
        return i18n.tr("No motion files ({kinds}) in {where}", kinds=import_kinds(), where=_where(paths))
    text = i18n.tr("Imported {done} of %n files; the library has {moves} moves", None, len(report.imported) + len(report.unchanged) + len(report.refused), done=len(report.imported) + len(report.unchanged), moves=n_moves)
    if report.unchanged:
        text += i18n.tr(" ({count} already there)", count=len(report.unchanged))
    if report.refused:
        text += i18n.tr("; {count} refused", count=len(report.refused))
    if uncertain_takes(report):
        text += i18n.tr("; the tempo of {count} is uncertain: check it", count=len(uncertain_takes(report)))
    return text


def level_text(e: dict) -> str:
    """The take's metrical level, ``≈0.75 steps per beat``, or '' when the estimate does not say."""
    s = e.get("steps_per_beat")
    return "" if s is None else i18n.tr("≈{steps} steps per beat", steps=f"{s:.2f}")


def danced_with_text(e: dict) -> str:
    if e.get("danced_with"):
        return ", ".join(os.path.basename(p) for p in e["danced_with"])
    others = int(e.get("shared_with") or 1) - 1
    return i18n.tr("tempo shared with %n other takes", None, others) if others > 0 else ""


def tempo_text(e: dict) -> str:
    text = i18n.tr("{bpm} BPM", bpm=f"{e['bpm']:.1f}")
    if e.get("user_given"):
        text += i18n.tr(" (given)")
    if e.get("song"):
        how = i18n.tr("given") if e.get("offset_given") else i18n.tr("found")
        text += i18n.tr(", on its song {song} at {offset} s ({how})", song=os.path.basename(e["song"]),
                        offset=f"{e.get('offset') or 0.0:.3f}", how=how)
    return text


def uncertain_text(e: dict) -> str:
    if not e.get("uncertain"):
        return ""
    reason = e.get("reason")
    return engine_text.stored_text(reason) if reason else i18n.tr("uncertain")


class FittedTree(QTreeWidget):
    """A list whose size hint is its contents: its columns' width, and its header
    and rows' height (``MAX_ROWS`` at most; a longer list scrolls)."""

    def sizeHint(self) -> QSize:
        header = self.header()
        widths = [max(self.sizeHintForColumn(c), header.sectionSizeHint(c)) for c in range(self.columnCount())
                  if not self.isColumnHidden(c)]
        if widths and header.stretchLastSection():
            widths[-1] = max(widths[-1], header.defaultSectionSize())  # a stretched section is never narrower
        width = sum(widths)
        rows = self.topLevelItemCount()
        height = header.sizeHint().height() + sum(self.sizeHintForRow(i) for i in range(min(rows, MAX_ROWS)))
        if rows > MAX_ROWS:
            width += self.verticalScrollBar().sizeHint().width()
        frame = 2 * self.frameWidth()
        return QSize(width + frame, height + frame)

    def showEvent(self, ev):
        # A short list is never shorter than its rows (minimumSizeHint), so it needs no vertical
        # bar; one left on from the list's first, tiny layout would take room and bring a
        # horizontal bar with it, and the two keep each other on.
        self.setVerticalScrollBarPolicy(Qt.ScrollBarAlwaysOff if self.topLevelItemCount() <= MAX_ROWS
                                        else Qt.ScrollBarAsNeeded)
        super().showEvent(ev)

    def minimumSizeHint(self) -> QSize:
        hint = self.sizeHint()
        return QSize(min(hint.width(), 160), hint.height() if self.topLevelItemCount() <= MAX_ROWS else 120)


class TakesTable(FittedTree):
    """Every take of the import: Take, Tempo, Level, Uncertain, Danced with, and a
    Check tempo… button on each uncertain take (``checkTempo(take_id)``)."""

    checkTempo = Signal(int)
    COLUMNS = ("take", "tempo", "level", "uncertain", "danced_with", "check")

    def __init__(self, entries: list[dict], parent=None):
        super().__init__(parent)
        self.setObjectName("importTakes")
        self.setColumnCount(len(self.COLUMNS))
        self.setHeaderLabels([i18n.tr("Take"), i18n.tr("Tempo"), i18n.tr("Level"), i18n.tr("Uncertain"),
                              i18n.tr("Danced with"), ""])
        self.setRootIsDecorated(False)
        self.header().setSectionResizeMode(QHeaderView.ResizeToContents)
        self.header().setStretchLastSection(False)  # a stretched last section keeps 100 px: wider than its contents
        self.buttons: dict[int, QPushButton] = {}
        for e in entries:
            why = uncertain_text(e)
            item = QTreeWidgetItem([os.path.basename(e["path"]) or e["path"], tempo_text(e), level_text(e), why,
                                    danced_with_text(e), ""])
            item.setData(0, Qt.UserRole, int(e["id"]))
            item.setToolTip(0, e["path"])
            item.setToolTip(3, why)
            self.addTopLevelItem(item)
            if e.get("uncertain"):
                button = QPushButton(i18n.tr("Check tempo…"), self)
                button.setToolTip(i18n.tr("Open Fix tempo… on this take: its own beats under a grid you can drag"))
                button.clicked.connect(lambda _=False, tid=int(e["id"]): self.checkTempo.emit(tid))
                self.setItemWidget(item, len(self.COLUMNS) - 1, button)
                self.buttons[int(e["id"])] = button

    def rows(self) -> list[tuple[str, ...]]:
        return [tuple(self.topLevelItem(i).text(c) for c in range(len(self.COLUMNS) - 1))
                for i in range(self.topLevelItemCount())]


class ImportResultDialog(QDialog):
    """Non-modal: the editor stays usable while the list is read. ``checkTempo(take_id)``:
    a take's Check tempo… was pressed."""

    checkTempo = Signal(int)

    def __init__(self, report, paths, n_moves: int, parent=None):
        super().__init__(parent)
        self.setObjectName("importResult")
        self.setWindowTitle(i18n.tr("Import"))
        self.setModal(False)
        lay = QVBoxLayout(self)
        self.summary = QLabel(import_summary(report, paths, n_moves), self)
        self.summary.setObjectName("importSummary")
        self.summary.setWordWrap(True)
        lay.addWidget(self.summary)
        self.advice = QLabel(self)
        self.advice.setWordWrap(True)
        if nothing_found(report):
            self.advice.setText(i18n.tr("Furitsuke imports motion files ending in {suffixes} (motion capture, MMD "
                                        "dances), in the folder and every folder inside it. Pick the folder that "
                                        "holds them.", suffixes=_suffixes()))
        elif report.refused:
            self.advice.setText(i18n.tr("The refused files were not changed. Each line says why:"))
        self.advice.setVisible(bool(self.advice.text()))  # no empty line under the summary
        lay.addWidget(self.advice)
        self.table = FittedTree(self)
        self.table.setObjectName("importRefused")
        self.table.setColumnCount(2)
        self.table.setHeaderLabels([i18n.tr("File"), i18n.tr("Why it was refused")])
        self.table.setRootIsDecorated(False)
        self.table.header().setSectionResizeMode(0, QHeaderView.ResizeToContents)
        self.table.header().setStretchLastSection(True)
        for path, reason in report.refused:
            why = engine_text.text(reason)
            item = QTreeWidgetItem([os.path.basename(str(path)) or str(path), why])
            item.setToolTip(0, str(path))
            item.setToolTip(1, why)
            self.table.addTopLevelItem(item)
        self.table.setVisible(bool(report.refused))
        lay.addWidget(self.table, 1)
        entries = list(getattr(report, "takes", []))
        self.takes_label = QLabel(i18n.tr("What was guessed for each take (check the uncertain ones):"), self)
        self.takes_label.setVisible(bool(entries))
        lay.addWidget(self.takes_label)
        self.takes = TakesTable(entries, self)
        self.takes.checkTempo.connect(self.checkTempo)
        self.takes.setVisible(bool(entries))
        lay.addWidget(self.takes, 2)
        box = QDialogButtonBox(QDialogButtonBox.Close, self)
        box.rejected.connect(self.close)
        lay.addWidget(box)
        self.setAttribute(Qt.WA_DeleteOnClose, False)
        self.resize(self.sizeHint())

    def sizeHint(self) -> QSize:
        """The lists' own size, the words at a reading width, within the screen."""
        hint = super().sizeHint()
        fm = self.fontMetrics()
        lay = self.layout()
        m = lay.contentsMargins()
        words = max([fm.horizontalAdvance(label.text()) for label in (self.summary, self.advice)
                     if label.isVisibleTo(self)] + [0])
        width = max(hint.width(), min(words, READING_CHARS * fm.averageCharWidth()) + m.left() + m.right())
        screen = (self.screen() or QApplication.primaryScreen()).availableGeometry()
        width = min(width, int(0.9 * screen.width()))
        height = lay.totalHeightForWidth(width) if lay.hasHeightForWidth() else hint.height()
        return QSize(width, min(height, int(0.9 * screen.height())))

    def refused_rows(self) -> list[tuple[str, str]]:
        return [(self.table.topLevelItem(i).text(0), self.table.topLevelItem(i).text(1))
                for i in range(self.table.topLevelItemCount())]


def present(report, paths, n_moves: int, prompter, shown: "ImportResultDialog | None", parent) -> "ImportResultDialog | None":
    """After an import: the summary in the status bar and, when something needs
    attention, a new panel in place of ``shown`` (the panel now open, if any).
    Returns the panel that is open afterwards."""
    prompter.info(import_summary(report, paths, n_moves))
    if not needs_attention(report) and not getattr(report, "takes", None):
        return shown
    if report.refused:
        prompter.errors.append(import_summary(report, paths, n_moves))
    if shown is not None:
        shown.close()
    dialog = ImportResultDialog(report, paths, n_moves, parent)
    if prompter.interactive:
        dialog.show()
    return dialog
