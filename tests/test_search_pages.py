"""engine.search.pages: the bars' live searches, pressed without JSON, serialised
only when asked, restored bit for bit (no Qt)."""
from __future__ import annotations

import json

from engine.search import session as search
from engine.search.pages import BarSearch, SearchPages
from engine.search.session import SearchSession
from test_search import _assert_same_state, synthetic_library

SETTINGS = dict(rho=0.5, page_size=6, measure="moves", focus="quick")


def _lib(n=300, seed=51):
    return synthetic_library(n, seed=seed, clusters=6, twins=True)


def _cold(entry: BarSearch, lib) -> SearchSession:
    """The entry's session rebuilt from its JSON alone, with a slot of its own."""
    return SearchSession.from_json(json.loads(json.dumps(entry.to_json()["session"])), lib)


def test_a_press_leaves_the_entry_before_it_whole_and_equals_a_cold_press():
    lib = _lib()
    pages = SearchPages()
    first = pages.first(lib, 0.4, **SETTINGS)
    saved_first = first.to_json()
    marked = first.with_marks([first.page[1]], [first.page[4]])
    assert (first.marks, first.bad) == ([], []) and (marked.marks, marked.bad) == ([first.page[1]], [first.page[4]])
    after = pages.press(marked, lib)
    assert after.k == 1 and after.good == [first.page[1]] and (after.marks, after.bad) == ([], [])
    # the value before the press is as it was: an undo puts exactly it back
    assert first.to_json() == saved_first and marked.k == 0 and marked.session(lib).k == 0
    cold = _cold(marked, lib)
    assert cold.search(good=marked.marks, bad=marked.bad) == after.page
    _assert_same_state(cold, after.session(lib))
    # pressing the same value again (undo, then Search) gives the same bits
    again = pages.press(marked, lib)
    assert again.page == after.page and again.to_json() == after.to_json()
    _assert_same_state(again.session(lib), after.session(lib))
    # More like this: that move is the page's temporary focus; the marks stay, the page's own join them
    liked = after.with_marks([after.page[0]], [])
    more = pages.press(liked, lib, more_like=after.page[2])
    assert more.good == [first.page[1], after.page[0]] and more.k == 2 and after.page[2] not in more.good


def test_saved_and_loaded_pages_continue_bit_for_bit_and_restore_once():
    lib = _lib()
    pages = SearchPages()
    e = pages.first(lib, 0.7, **SETTINGS)
    for press in range(3):
        e = pages.press(e.with_marks([e.page[press]], [e.page[5]] if press == 1 else []), lib)
    pages.put(4, e)
    pages.put(9, pages.first(lib, 0.1, **SETTINGS))
    doc = json.loads(json.dumps(pages.to_json()))  # what a project file keeps
    assert list(doc) == ["4", "9"]
    loaded = SearchPages()
    loaded.load_json(doc)
    got = loaded.get(4)
    assert (got.page, got.k, got.good, got.ids()) == (e.page, e.k, e.good, e.ids())
    assert got.reasons() == e.reasons(lib)  # saved with the state: no restore needed
    restored = got.session(lib)
    assert got.session(lib) is restored  # replayed once, then kept
    _assert_same_state(restored, e.session(lib))
    mark = [e.page[0]]
    a, b = pages.press(e.with_marks(mark, []), lib), loaded.press(got.with_marks(mark, []), lib)
    assert a.page == b.page
    _assert_same_state(a.session(lib), b.session(lib))
    assert loaded.to_json() == doc
    # a library re-cut since (new feature arrays) gets the session restored on it
    recut = _lib()
    recut.ids = lib.ids
    assert not got.session(recut).built_on(lib) and got.session(recut).built_on(recut)


def test_the_next_press_is_prepared_in_the_pages_own_slot(monkeypatch):
    lib = _lib()
    pages, other = SearchPages(), SearchPages()
    e = pages.first(lib, 0.3, **SETTINGS)
    e2 = pages.first(lib, 0.8, **SETTINGS)  # another bar shares the slot
    assert pages.columns is not other.columns and other.columns.holding == 0
    assert pages.prepare(e, lib) and pages.columns.holding == len(lib.ids) * len(e.page) * 4
    assert not pages.prepare(e, lib)  # already there
    asked = []
    real = search.similarity_rows
    monkeypatch.setattr(search, "similarity_rows", lambda f, rows, m: asked.append(rows.tolist()) or real(f, rows, m))
    marked = e.with_marks([e.page[0]], [])
    after = pages.press(marked, lib)
    assert asked == [] and pages.columns.holding == 0  # the press took the prepared columns
    monkeypatch.setattr(search, "similarity_rows", real)
    cold = _cold(marked, lib)
    assert cold.search(good=marked.marks) == after.page
    _assert_same_state(cold, after.session(lib))
    # one page's columns at most: preparing another bar's page replaces them
    assert pages.prepare(after, lib) and pages.prepare(e2, lib)
    assert pages.columns.holding == len(lib.ids) * len(e2.page) * 4


def test_put_replace_and_all_hold_values():
    lib = _lib(120, seed=52)
    pages = SearchPages()
    a, b = pages.first(lib, 0.2, **SETTINGS), pages.first(lib, 0.9, **SETTINGS)
    pages.put(1, a)
    pages.put(2, b)
    held = pages.all()
    pages.put(1, None)
    assert pages.get(1) is None and held[1] is a  # all() is a copy of the table
    pages.replace(held)
    assert pages.get(1) is a and pages.get(2) is b
    pages.replace({})
    assert pages.all() == {} and pages.to_json() == {}


def test_only_the_last_values_out_of_the_table_stay_live_and_a_released_one_presses_the_same():
    lib = _lib(200, seed=53)
    pages = SearchPages(keep_live=2)
    e0 = pages.first(lib, 0.5, **SETTINGS)
    pages.put(3, e0.with_marks([e0.page[0]], []))
    history = [pages.get(3)]
    for press in range(4):  # each press replaces bar 3's value, as the Search command does
        pages.put(3, pages.press(pages.get(3).with_marks([pages.get(3).page[1]], []), lib))
        history.append(pages.get(3))
    assert pages.get(3).is_live  # the bar's current value
    assert [e.is_live for e in history[-3:-1]] == [True, True]  # the last keep_live set aside
    assert not history[0].is_live and not e0.is_live  # older ones: their JSON only
    # an undo puts a released value back: it continues exactly as it did live
    old = history[1]
    assert not old.is_live
    expected = _cold(old.with_marks([old.page[2]], []), lib).search(good=[old.page[2]])
    pages.put(3, old)
    again = pages.press(old.with_marks([old.page[2]], []), lib)
    assert again.page == expected
    _assert_same_state(again.session(lib), _cold(again, lib))
    old.session(lib)
    assert old.is_live  # restored on use, then kept
    # a value that is a bar's current one is never released, even when it leaves
    # the last keep_live set aside
    back = history[-1]  # set aside by the put above, still live
    assert back.is_live
    pages.put(3, back)
    for _ in range(3):
        pages.first(lib, 0.2, **SETTINGS)  # first pages are set aside too
    assert pages.get(3) is back and back.is_live and not old.is_live  # old: set aside, then released
