"""The staged group's unsolved overlaps on the timeline (issue 26): a red bar in both dancers' rows.

Where the solver (``engine.group.solve``) could not keep two dancers apart, every bar in which their
bodies touch turns red in the rows of the two dancers, and its tooltip says who overlaps,
how long and why, in the editor's language (``app.group_words``, from the record's codes and
numbers). Read from ``model.staged``; drawn again whenever it, the song, the dancers or the language
change.
"""
from __future__ import annotations

from PySide6.QtCore import QObject, QRectF
from PySide6.QtGui import QBrush, QColor, QPen
from PySide6.QtWidgets import QGraphicsRectItem

from .. import i18n
from ..group_words import unsolved_text

COLOR_UNSOLVED = QColor(225, 45, 45, 190)
Z_MARKS = 4  # over the bars, under the bar numbers and dancers' names


class UnsolvedMarks(QObject):
    """The red bars of ``model.staged``'s overlaps in ``timeline``'s plot (``row_top``/``STRIP_H``: its rows)."""

    def __init__(self, timeline, row_top, strip_h: float):
        super().__init__(timeline)  # a child: its connections go with the timeline
        self.timeline = timeline
        self.model = timeline.model
        self._row_top, self._strip_h = row_top, strip_h
        self.items: list[QGraphicsRectItem] = []
        m = self.model
        for sig in (m.stagedChanged, m.songChanged, m.dancersChanged, i18n.notifier().languageChanged):
            sig.connect(self.update)
        self.update()

    def marks(self) -> list[tuple[int, int, str]]:
        """``(dancer, bar, tooltip)`` of every red bar: each bar in which a pair the solver left
        overlapping touches (``model.staged_overlaps``; at least the bar each overlap starts in),
        in the rows of its two dancers, said by the overlap of that pair that began last at or
        before it (a bar two pairs share says both)."""
        m, group = self.model, self.model.staged
        if group is None or m.song is None or len(group.dancers) != m.n_dancers:
            return []
        names = [x.name for x in group.dancers]
        by_pair: dict[tuple[int, int], list] = {}
        for u in sorted(group.solved.unsolved, key=lambda u: u.bar):
            by_pair.setdefault(tuple(sorted(int(d) for d in u.pair)), []).append(u)
        said: dict[tuple[int, int], list[str]] = {}
        for pair, records in by_pair.items():
            for b in sorted(set(m.staged_overlaps.get(pair, [])) | {int(u.bar) for u in records}):
                if not 0 <= b < m.n_bars:
                    continue
                u = next((u for u in reversed(records) if u.bar <= b), records[0])
                for d in pair:
                    said.setdefault((d, b), []).append(unsolved_text(u, names))
        return [(d, b, "\n".join(texts)) for (d, b), texts in sorted(said.items())]

    def update(self, *_) -> None:
        plot = self.timeline.plot
        for it in self.items:
            plot.removeItem(it)
        self.items = []
        bb = None if self.model.song is None else self.model.song.bar_beats
        pen = QPen(COLOR_UNSOLVED.darker(130))
        pen.setCosmetic(True)
        pen.setWidth(2)
        for d, b, tip in self.marks():
            x0, x1 = float(bb[b, 0]), float(bb[b, 4])
            top = self._row_top(d)
            it = QGraphicsRectItem(QRectF(x0, top - self._strip_h, x1 - x0, self._strip_h))
            it.setBrush(QBrush(COLOR_UNSOLVED))
            it.setPen(pen)
            it.setZValue(Z_MARKS)
            it.setToolTip(tip)
            plot.addItem(it)
            self.items.append(it)
