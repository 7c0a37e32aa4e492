"""A search session's state as plain JSON: what a project file keeps of a bar's
search (:class:`engine.search.session.SearchSession` delegates ``to_json`` and
``from_json`` here).

The history of pages and marks is kept so a restored session rebuilds
bit-identical running vectors (by replaying the same folds) and therefore gives
the same next page. The functions take the session as their first argument
(``self``), as the methods they back.
"""
from __future__ import annotations

from engine.errors import InputError
from engine.messages import msg
from engine.search.mark_columns import check_parts, parts_to_json
from engine.search.filters import SearchFilter
from engine.search.similarity import similarity_matrix

FORMAT = "furitsuke-search-session"
SCHEMA_VERSION = 2  # 2: measure, focus, "Not like this" marks; 1 = Eros, paper focus, no bad marks
# Keys added within schema 2, each read with a default so older states still load:
# "filter" (engine.search.filters.SearchFilter JSON; absent or null: no filter).


def state_to_json(self) -> dict:
    """The whole state as plain JSON (ints, floats, lists): what a project
    file keeps of a bar's search (:meth:`from_json` reads it back)."""
    return {
        "format": FORMAT,
        "schema_version": SCHEMA_VERSION,
        "bar_intensity_norm": self.bar_intensity_norm,
        "rho": self.rho,
        "measure": self.measure,
        "focus": self.focus.name,
        "page_size": self.page_size,
        "k": self.k,
        "tau": self.tau,
        "shown": list(self.shown),
        "good": list(self.good),
        "bad": list(self.bad),
        "page": list(self.page),
        "pages": [list(p) for p in self.pages],
        "exclude": list(self.exclude),
        "history": [_history_entry(h) for h in self._history],
        "reasons": [[i, *self.reason(i)] for i in self.page],
        # Marks on one body part, [[id, part], ...]: none in a state written before them (all whole-body).
        "parts": parts_to_json(self.parts),
        "filter": self.filter.to_json(),
    }


def _history_entry(h: dict) -> dict:
    out = {k: list(h[k]) for k in ("good", "unmark", "bad", "unbad", "page")}
    if h.get("parts"):  # the press's marks on one body part (written only when there are any)
        out["parts"] = parts_to_json(h["parts"])
    return out


def session_from_json(cls, d: dict, library, *, columns=None):
    """Rebuild a session saved by :meth:`to_json` on ``library`` (``columns``:
    as for the constructor). The running vectors are replayed from the
    history (a pass over the library per press), so the next page is the
    same as the saved session's, bit for bit. A schema-1
    state (before measures, focus and bad marks) is read as the paper's
    Eros and focus, which is what made it. ``InputError`` if the data is
    not a session or names segments the library does not have."""
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        raise InputError(None, msg("session.not_session", "search session: not a furitsuke search session"))
    version = d.get("schema_version")
    if not isinstance(version, int) or isinstance(version, bool) or version > SCHEMA_VERSION:
        raise InputError(None, msg("session.newer", "search session: schema version {version} is newer than "
                                   "this program understands ({ours})", version=repr(version),
                                   ours=SCHEMA_VERSION))
    if version < 2:
        d = dict(d, measure="eros", focus="paper", bad=[])
    try:
        s = cls(library, d["bar_intensity_norm"], rho=d["rho"], page_size=d["page_size"],
                exclude=d.get("exclude", []), measure=d["measure"], focus=d["focus"], columns=columns,
                filter=SearchFilter.from_json(d.get("filter")))
        for h in d["history"]:
            marks = {k: [int(i) for i in h.get(k, [])] for k in ("good", "unmark", "bad", "unbad")}
            marks = {k: v for k, v in marks.items() if v}
            parts = check_parts(h.get("parts"))
            if parts:
                marks["parts"] = parts
            s._fold(marks)
            s._record(s.rows_of([int(i) for i in h["page"]]), marks)
        s.k = int(d["k"])
        s.tau = float(d["tau"])
        restore_reasons(s, d.get("reasons"))
    except KeyError as err:
        raise InputError(None, msg("session.missing", "search session: missing or unknown entry {entry}",
                                   entry=err)) from None
    except (TypeError, ValueError) as err:
        raise InputError(None, msg("session.bad", "search session: {reason}", reason=err)) from None
    try:
        consistent = (s.shown == [int(i) for i in d.get("shown", s.shown)]
                      and s.good == [int(i) for i in d.get("good", s.good)]
                      and s.bad == [int(i) for i in d.get("bad", s.bad)]
                      and s.parts == check_parts(d.get("parts", parts_to_json(s.parts)))
                      and s.pages == [[int(i) for i in p] for p in d.get("pages", s.pages)])
    except (TypeError, ValueError):
        consistent = False
    if not consistent:
        raise InputError(None, msg("session.inconsistent", "search session: shown/good/pages disagree with "
                               "its history"))
    return s


def restore_reasons(self, saved) -> None:
    """The current page's reasons after a restore: as saved, when the state has
    them for this page; else, for eq. 1, recomputed (the last page's picks are
    still pending, so ``min_D`` is what the page was chosen against, short of
    the page's own earlier picks, which are added here); else, for a guided
    page, "like" the nearest Good mark or "new"."""
    self.reasons = {}
    if not self.page:
        return
    got = parse_reasons(saved, self.page)
    if got is not None:
        self.reasons = got
        return
    if self.focus.guided:
        for r, i in zip(self.rows_of(self.page).tolist(), self.page):
            like = self.good and self._best_l[r] >= 0
            self.reasons[int(i)] = ("like", int(self._best_l[r])) if like else ("new", None)
        return
    rows = self.rows_of(self.page)
    sims = similarity_matrix(self._feats, rows, rows, self.measure)
    for n, r in enumerate(rows):
        page_min = float(self._min_d[r])
        if n:
            page_min = min(page_min, float(1.0 - sims[n, :n].max()))
        self.reasons[int(self._ids[r])] = self._reason_for(r, page_min)

def saved_reasons(state: dict) -> dict | None:
    """The reasons of a saved state's page (``to_json``'s ``"reasons"``) without
    rebuilding the session: ``{id: (kind, good_id | None)}``, or None when the
    state does not have them (older states)."""
    if not isinstance(state, dict):
        return None
    return parse_reasons(state.get("reasons"), state.get("page"))


def parse_reasons(saved, page) -> dict | None:
    kinds = {"like", "music", "new"}
    if not isinstance(saved, list) or not isinstance(page, list):
        return None
    if [e[0] if isinstance(e, list) and e else None for e in saved] != page:
        return None
    if not all(len(e) == 3 and e[1] in kinds and (e[2] is None or isinstance(e[2], int)) for e in saved):
        return None
    return {int(i): (kind, None if good is None else int(good)) for i, kind, good in saved}
