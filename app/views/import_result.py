"""What an import did, in a panel that stays until it is closed: how many files
came in, which were refused and why, or that nothing was found.

``import_summary(report, paths, n_moves)`` is the one line for the status bar;
``needs_attention(report)`` says when the dialog is shown as well (something
refused, or nothing found at all).
"""
from __future__ import annotations

import os

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QDialog,
    QDialogButtonBox,
    QHeaderView,
    QLabel,
    QTreeWidget,
    QTreeWidgetItem,
    QVBoxLayout,
)
from .. import i18n
from .. import engine_text
from ..models.formats import import_kinds, import_suffixes


def nothing_found(report) -> bool:
    return not (report.imported or report.unchanged or report.refused)


def needs_attention(report) -> bool:
    return bool(report.refused) or nothing_found(report)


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
    return text


class ImportResultDialog(QDialog):
    """Non-modal: the editor stays usable while the list is read."""

    def __init__(self, report, paths, n_moves: int, parent=None):
        super().__init__(parent)
        self.setObjectName("importResult")
        self.setWindowTitle(i18n.tr("Import"))
        self.setModal(False)
        self.resize(620, 320)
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
        lay.addWidget(self.advice)
        self.table = QTreeWidget(self)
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
        box = QDialogButtonBox(QDialogButtonBox.Close, self)
        box.rejected.connect(self.close)
        lay.addWidget(box)
        self.setAttribute(Qt.WA_DeleteOnClose, False)

    def refused_rows(self) -> list[tuple[str, str]]:
        return [(self.table.topLevelItem(i).text(0), self.table.topLevelItem(i).text(1))
                for i in range(self.table.topLevelItemCount())]


def present(report, paths, n_moves: int, prompter, shown: "ImportResultDialog | None", parent) -> "ImportResultDialog | None":
    """After an import: the summary in the status bar and, when something needs
    attention, a new panel in place of ``shown`` (the panel now open, if any).
    Returns the panel that is open afterwards."""
    prompter.info(import_summary(report, paths, n_moves))
    if not needs_attention(report):
        return shown
    if report.refused:
        prompter.errors.append(import_summary(report, paths, n_moves))
    if shown is not None:
        shown.close()
    dialog = ImportResultDialog(report, paths, n_moves, parent)
    if prompter.interactive:
        dialog.show()
    return dialog
