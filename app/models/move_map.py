"""The Move Map panel's side of the document: the library's map, what its points
are coloured by, what is marked on it, and the search's preference as a heat.

``MoveMapModel(model, jobs)`` keeps the map of the model's library
(``engine.search.move_map.move_map``: laid out once per library revision and
stored with the library, new takes placed against the old layout), computed on
a worker when a view asks for it (``ensure()``), dropped when another library
arrives, asked for again when the library's segments change (an import), and
announced by ``mapChanged``. A layout cancelled or failed is announced by
``layoutStateChanged`` (``cancelled``, ``error``), so that the view says so
instead of "Laying out…"; ``ensure()`` asks again (and announces it).
Everything else is read from the model when a view asks: nothing here is
project state.
"""
from __future__ import annotations

from typing import Optional

import numpy as np
from PySide6.QtCore import QObject, Signal

from engine.search.move_map import MoveMap, move_map

from .. import i18n, wording

COLOURINGS = ("take", "routine", "tempo", "loudness")
STEPS = 16  # a continuous colouring (tempo, loudness) in this many steps: few brushes draw fast
HEAT_BINS = 96


def map_job(library):
    """``job(progress) -> MoveMap`` for ``app.workers``: the library's map, read or made."""

    def job(progress):
        return move_map(library, progress=progress)

    return job


def colour_names(kind: str) -> str:
    """The words for a colouring (the panel's box)."""
    return {"take": i18n.tr("Take"), "routine": i18n.tr("Routine"), "tempo": i18n.tr("Tempo"),
            "loudness": i18n.tr("Loudness")}[kind]


def heat_image(xy, values, bins: int = HEAT_BINS) -> tuple[np.ndarray, tuple[float, float, float, float]]:
    """``(image (bins, bins) float32 in [0, 1], (x0, y0, width, height))``: the
    largest of ``values`` in each cell of the map's bounding box, blurred over
    two cells (a soft heat); the image's first axis is x."""
    from scipy.ndimage import gaussian_filter

    xy = np.asarray(xy, dtype=np.float64)
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    span = np.maximum(hi - lo, 1e-9)
    lo, span = lo - 0.02 * span, span * 1.04
    cell = np.minimum(((xy - lo) / span * bins).astype(np.int64), bins - 1)
    img = np.zeros((bins, bins), dtype=np.float64)
    np.maximum.at(img, (cell[:, 0], cell[:, 1]), np.asarray(values, dtype=np.float64))
    img = gaussian_filter(img, 1.5)
    top = img.max()
    return (img / top if top > 0 else img).astype(np.float32), (float(lo[0]), float(lo[1]), float(span[0]),
                                                                float(span[1]))


class MoveMapModel(QObject):
    """The library's move map and what the panel draws on it (see the module docstring)."""

    mapChanged = Signal()
    failed = Signal(str)
    layoutStateChanged = Signal()  # a layout was asked for, or ended without a map (cancelled, failed)

    def __init__(self, model, jobs, parent=None):
        super().__init__(parent)
        self.model = model
        self.jobs = jobs
        self.map: Optional[MoveMap] = None
        self._made_for = None  # (library, revision) the map is for
        self._asked = None  # (library, revision) a job is computing
        self._wanted = False  # a view is showing the map: keep it up to date
        self.cancelled = False  # the last layout asked for was cancelled (no map until asked again)
        self.error: Optional[str] = None  # the last layout asked for failed with this message
        self._codes: dict = {}
        model.libraryChanged.connect(self._library_changed)

    # ------------------------------------------------------------------ the map
    def _key(self):
        lib = self.model.library
        return None if lib is None else (lib, lib.revision)

    def ready(self) -> bool:
        """Whether the map on hand is the current library's."""
        key = self._key()
        return key is not None and self._made_for == key and self.map is not None

    def ensure(self) -> None:
        """Have the current library's map: computed on a worker unless it is on hand
        or on its way (a stored map is read in a moment; a new library of 100,000
        segments takes minutes, shown with progress and Cancel)."""
        self._wanted = True
        key = self._key()
        if key is None or self.ready() or self._asked == key:
            return
        self._asked = key
        was_stopped = self.stopped()
        self.cancelled, self.error = False, None
        if was_stopped:
            self.layoutStateChanged.emit()  # "Laying out…" again
        library = key[0]

        def done(m: MoveMap):
            if self._key() == key:
                self._set(m, key)

        def stopped(cancelled: bool, message: Optional[str] = None):
            if self._key() == key and not self.ready():
                self.cancelled, self.error = cancelled, message
                if message is not None:
                    self.failed.emit(message)
                self.layoutStateChanged.emit()

        def ended():
            if self._asked == key:
                self._asked = None

        self.jobs.start(i18n.tr("Laying out the move map"), map_job(library), done,
                        on_error=lambda message: stopped(False, message), on_cancel=lambda: stopped(True),
                        on_end=ended, valid_while=lambda: self.model.revision("library"))

    def stopped(self) -> bool:
        """Whether the layout last asked for ended without a map (cancelled or
        failed) and has not been asked for again."""
        return self.map is None and (self.cancelled or self.error is not None)

    def set_map(self, m: MoveMap) -> None:
        """Use ``m`` as the current library's map (tests; a map computed elsewhere)."""
        self._set(m, self._key())

    def _set(self, m: MoveMap, key) -> None:
        self.map, self._made_for, self._codes = m, key, {}
        self.mapChanged.emit()

    def _library_changed(self) -> None:
        if self._made_for is not None and self._key() != self._made_for:
            self.map, self._made_for, self._codes = None, None, {}
            self.mapChanged.emit()
        if self._wanted:
            self.ensure()

    # ------------------------------------------------------------------ reading
    def ids_of(self, rows) -> list[int]:
        return [int(i) for i in self.map.ids[np.asarray(rows, dtype=np.int64)]]

    def rows_of(self, ids) -> np.ndarray:
        """Rows of the map for segment ids (ids it does not hold left out)."""
        if self.map is None:
            return np.zeros(0, dtype=np.int64)
        ids = np.asarray([int(i) for i in ids], dtype=np.int64)
        order = np.argsort(self.map.ids)
        pos = np.searchsorted(self.map.ids, ids, sorter=order)
        pos = np.clip(pos, 0, max(len(order) - 1, 0))
        ok = (len(order) > 0) & (self.map.ids[order[pos]] == ids)
        return order[pos[ok]]

    def colours(self, kind: str) -> tuple[np.ndarray, int, list[str]]:
        """``(codes (N,) int, number of codes, labels)`` of the colouring ``kind``
        (``COLOURINGS``): one code per take or routine (labels their names), or
        one of ``STEPS`` steps of tempo or loudness (labels the two ends)."""
        if kind not in COLOURINGS:
            raise ValueError(f"unknown colouring {kind!r}")
        if kind not in self._codes:
            self._codes[kind] = self._colour_codes(kind)
        return self._codes[kind]

    def _colour_codes(self, kind: str):
        lib = self.model.library
        feats = lib.features
        take = np.asarray(feats.take, dtype=np.int64)
        if kind in ("take", "routine"):
            takes = lib.takes
            group = {t.id: n for n, t in enumerate(takes)}
            names = [wording.take_name(lib, t.path) for t in takes]
            if kind == "routine":
                group, names = self._routines(lib, takes, names)
            codes = np.array([group.get(int(t), 0) for t in take], dtype=np.int64)
            return codes, max(len(names), 1), names
        if kind == "tempo":
            bpm = {t.id: float(t.bpm) for t in lib.takes}
            values = np.array([bpm.get(int(t), 0.0) for t in take])
            ends = [i18n.tr("{bpm} BPM", bpm=f"{values.min():.0f}"), i18n.tr("{bpm} BPM", bpm=f"{values.max():.0f}")]
        else:
            values = np.asarray(feats.intensity_norm, dtype=np.float64)
            ends = [i18n.tr("quiet"), i18n.tr("loud")]
        lo, hi = values.min(), values.max()
        codes = np.zeros(len(values), dtype=np.int64) if hi <= lo else \
            np.minimum(((values - lo) / (hi - lo) * STEPS).astype(np.int64), STEPS - 1)
        return codes, STEPS, ends

    @staticmethod
    def _routines(lib, takes, names):
        """Takes danced together (the import's ``danced_with``) as one routine each."""
        notes = lib.take_notes()
        by_path = {t.path: t.id for t in takes}
        parent = {t.id: t.id for t in takes}

        def root(i):
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        for t in takes:
            for p in (notes.get(t.id) or {}).get("danced_with", []) or []:
                if p in by_path:
                    parent[root(by_path[p])] = root(t.id)
        roots = list(dict.fromkeys(root(t.id) for t in takes))
        group = {t.id: roots.index(root(t.id)) for t in takes}
        label = {}
        for t, name in zip(takes, names):
            label.setdefault(group[t.id], []).append(name)
        return group, [" + ".join(label[g][:3]) + (" …" if len(label[g]) > 3 else "") for g in range(len(roots))]

    def marked(self, bar: Optional[int]) -> dict[str, np.ndarray]:
        """Map rows of what the panel marks: ``"page"`` (the six on screen), ``"good"``,
        ``"bad"`` (the bar's marks), ``"dance"`` (every move the current dancer dances)."""
        m = self.model
        out = {k: np.zeros(0, dtype=np.int64) for k in ("page", "good", "bad", "dance")}
        if self.map is None:
            return out
        danced = m.danced_bars()[m.current_dancer]  # in a group mode: the leader's moves, as danced
        out["dance"] = self.rows_of(sorted({b.segment for b in danced if b.segment is not None}))
        if bar is not None and m.ready:
            out["page"] = self.rows_of(m.searches.cached_page(bar) or [])
            out["good"] = self.rows_of(m.searches.marks(bar))
            out["bad"] = self.rows_of(m.searches.bad_marks(bar))
        return out

    def preference(self, bar: Optional[int]) -> Optional[np.ndarray]:
        """The bar's search's preference for each map row (``SearchSession.preference``:
        the score ranking its next page, in [0, 1]), or None when there is none yet."""
        m = self.model
        if bar is None or self.map is None or not m.ready:
            return None
        entry = m.searches.live(bar)
        if entry is None:
            if m.searches.cached_page(bar) is None:
                return None  # the first page is still being found: no session yet
            entry = m.searches.first_entry(bar)
        pref = entry.session(m.library, m.searches.pages.columns).preference()
        if len(pref) != len(self.map.ids):
            return None
        return pref

    def region_near(self, point, count: int = 24) -> list[int]:
        """Segment ids of the ``count`` points nearest ``point`` (a click)."""
        return [] if self.map is None else self.ids_of(self.map.rows_near(point, count))

    def region_in(self, polygon) -> list[int]:
        """Segment ids of the points inside ``polygon`` (a lasso)."""
        return [] if self.map is None else self.ids_of(self.map.rows_in(polygon))
