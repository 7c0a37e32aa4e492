"""Filters on a bar's search (issue 25 item 5, engine.search.filters): takes, routines,
tempo range, mirroring and segment ids; state round trip; empty results."""
from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from engine.library.store import Library
from engine.search.filters import SearchFilter, routines
from engine.search.pages import BarSearch, SearchPages
from engine.search.session import SearchSession
from test_motion_beats import periodic_motion
from test_search import synthetic_library

BPMS = (96.0, 120.0, 140.0)


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    path = tmp_path_factory.mktemp("filters") / "lib.sqlite"
    with Library.open(path) as built:
        for i, bpm in enumerate(BPMS):
            built.add_take(periodic_motion(bpm, seconds=40.0, seed=i), f"take{i}.bvh", bpm=bpm)
    lib = Library.open(path)
    yield lib
    lib.close()


def _pages(s: SearchSession, presses: int = 4) -> list[list[int]]:
    """The first page, then presses marking the first move of each page (a Something different among them)."""
    s.first_page()
    for n in range(presses):
        if n == 2:
            s.something_different()
        else:
            s.search(good=s.page[:1])
    return s.pages


@pytest.mark.parametrize("focus", ["quick", "paper"])
def test_a_take_filter_offers_only_those_takes_and_marks_elsewhere_still_count(lib, focus):
    take_of = {s.id: s.take_id for s in lib.segments}
    first, second = lib.takes[0].id, lib.takes[1].id
    s = SearchSession(lib, 0.5, measure="moves", focus=focus, filter=SearchFilter(takes=[first]))
    s.first_page()
    outside = next(i for i in lib.ids if take_of[int(i)] == second)
    s.search(good=[int(outside)])  # a mark on a move the filter leaves out: taken in, never shown
    assert int(outside) in s.good
    pages = _pages(s, 3)
    assert all(pages[:3]) and {take_of[i] for p in pages for i in p} == {first}  # (the take runs out after)
    free = SearchSession(lib, 0.5, measure="moves", focus=focus)
    assert {take_of[i] for p in _pages(free, 3) for i in p} != {first}  # without it, other takes come


@pytest.mark.parametrize("mirrored", [True, False])
def test_a_mirror_filter_offers_only_mirrored_or_only_original_moves(lib, mirrored):
    is_mirrored = {s.id: s.mirrored for s in lib.segments}
    assert any(is_mirrored.values()) and not all(is_mirrored.values())
    s = SearchSession(lib, 0.3, measure="moves", filter=SearchFilter(mirrored=mirrored))
    shown = [i for p in _pages(s) for i in p]
    assert shown and all(is_mirrored[i] is mirrored for i in shown)
    assert s.filter_matches == sum(1 for v in is_mirrored.values() if v is mirrored)


def test_a_tempo_range_is_the_takes_bpm_inclusive_at_both_ends(lib):
    bpm_of = {t.id: t.bpm for t in lib.takes}
    take_of = {s.id: s.take_id for s in lib.segments}
    lo, mid, hi = sorted(bpm_of.values())
    f = SearchFilter(bpm_min=lo, bpm_max=mid)  # the ends are takes' own tempi: both in
    mask = f.mask(lib)
    got = {take_of[int(i)] for i in np.asarray(lib.ids)[mask]}
    assert got == {t for t, b in bpm_of.items() if lo <= b <= mid} and len(got) == 2
    s = SearchSession(lib, 0.8, measure="moves", filter=SearchFilter(bpm_min=mid + 1e-6))
    assert {bpm_of[take_of[i]] for p in _pages(s) for i in p} == {hi}
    assert not SearchFilter(bpm_min=hi + 1.0).mask(lib).any()
    with pytest.raises(ValueError):
        SearchFilter(bpm_min=130.0, bpm_max=120.0)


def test_conditions_combine_with_and(lib):
    segs = lib.segments
    take = lib.takes[2]
    f = SearchFilter(takes=[take.id], mirrored=False, bpm_max=take.bpm)
    want = {s.id for s in segs if s.take_id == take.id and not s.mirrored}
    assert set(np.asarray(lib.ids)[f.mask(lib)].tolist()) == want
    assert not SearchFilter(takes=[take.id], bpm_max=take.bpm - 1.0).mask(lib).any()


@pytest.mark.parametrize("focus", ["quick", "paper"])
def test_a_segment_filter_gives_the_pages_of_a_search_that_excludes_the_rest(focus):
    """The move map's call: pages under ``only_segments(ids)`` are exactly those of a
    search whose other moves are excluded, press by press (both ways the same rows
    compete; only the filter can be changed or taken away later)."""
    lib = synthetic_library(300, seed=3, clusters=5, twins=True)
    ids = np.asarray(lib.ids)
    keep = ids[np.random.default_rng(1).random(len(ids)) < 0.4]
    a = SearchSession(lib, 0.6, measure="moves", focus=focus, filter=SearchFilter.only_segments(keep))
    b = SearchSession(lib, 0.6, measure="moves", focus=focus, exclude=sorted(set(ids.tolist()) - set(keep.tolist())))
    assert _pages(a) == _pages(b)
    assert set(i for p in a.pages for i in p) <= set(keep.tolist())


def test_clearing_the_filter_brings_the_whole_library_back_with_the_marks():
    lib = synthetic_library(200, seed=4, clusters=4)
    ids = np.asarray(lib.ids)
    some = ids[:20]
    s = SearchSession(lib, 0.5, measure="moves", filter=SearchFilter.only_segments(some))
    s.first_page()
    s.search(good=s.page[:1])
    good = list(s.good)
    s.set_filter(None)
    assert not s.filter.restricts and s.filter_matches == len(ids)
    page = s.search()
    assert s.good == good
    assert set(page) - set(some.tolist())  # moves from outside the old filter now come


def test_an_empty_result_is_an_empty_page_and_the_session_says_why():
    lib = synthetic_library(60, seed=5)
    ids = np.asarray(lib.ids)
    s = SearchSession(lib, 0.5, measure="moves", filter=SearchFilter.only_segments([]))
    assert s.first_page() == [] and s.filter_matches == 0
    t = SearchSession(lib, 0.5, measure="moves", filter=SearchFilter.only_segments(ids[:4]))
    assert sorted(t.first_page()) == sorted(ids[:4].tolist())
    assert t.filter_matches == 4 and t.filter_remaining == 0
    assert t.search() == []
    assert t.remaining == len(ids) - 4  # the rest of the library is still unshown


@pytest.mark.parametrize("focus", ["quick", "paper"])
def test_the_filter_is_saved_with_the_state_and_a_restore_continues_identically(lib, focus):
    f = SearchFilter(takes=[lib.takes[0].id, lib.takes[2].id], bpm_min=90.0, mirrored=False)
    a = SearchSession(lib, 0.4, measure="moves", focus=focus, filter=f)
    a.first_page()
    a.search(good=a.page[:2])
    saved = json.loads(json.dumps(a.to_json()))
    assert saved["filter"] == {"takes": sorted(f.takes), "bpm_min": 90.0, "mirrored": False}
    b = SearchSession.from_json(saved, lib)
    assert b.filter == f and b.to_json() == a.to_json()
    for _ in range(3):
        assert a.search(good=a.page[:1]) == b.search(good=b.page[:1])


def test_a_state_without_a_filter_key_reads_as_no_filter(lib):
    a = SearchSession(lib, 0.4, measure="moves")
    a.first_page()
    a.search(good=a.page[:1])
    saved = a.to_json()
    assert saved["filter"] is None
    del saved["filter"]  # as a project saved before filters has it
    b = SearchSession.from_json(saved, lib)
    assert not b.filter.restricts and b.search() == a.search()


def test_filter_json_is_checked():
    for bad in ([1], {"takes": "1"}, {"bpm_min": True}, {"mirrored": 1}, {"colour": "red"},
                {"bpm_min": 150, "bpm_max": 100}, {"segments": [1.5]}):
        with pytest.raises(ValueError):
            SearchFilter.from_json(bad)
    f = SearchFilter(takes=[3, 1], segments=(7,))
    assert SearchFilter.from_json(json.loads(json.dumps(f.to_json()))) == f
    assert SearchFilter().to_json() is None and SearchFilter.from_json(None) == SearchFilter()


def test_a_press_with_a_filter_sets_it_and_a_saved_bar_keeps_it(lib):
    pages = SearchPages()
    first = pages.first(lib, 0.5, rho=0.5, page_size=6, measure="moves", focus="quick")
    f = SearchFilter(takes=[lib.takes[1].id])
    after = pages.press(first, lib, filter=f)
    take_of = {s.id: s.take_id for s in lib.segments}
    assert after.filter == f and {take_of[i] for i in after.page} == {lib.takes[1].id}
    assert not first.filter.restricts  # the value before the press is untouched (an undo puts it back)
    kept = pages.press(after, lib)  # no filter given: the bar's stays
    assert kept.filter == f and {take_of[i] for i in kept.page} == {lib.takes[1].id}
    restored = BarSearch.from_json(json.loads(json.dumps(kept.to_json())))
    assert restored.filter == f and not restored.is_live
    cleared = pages.press(kept, lib, filter=SearchFilter())
    assert not cleared.filter.restricts


def test_routines_join_the_takes_danced_together():
    takes = [SimpleNamespace(id=i, path=f"/m/{n}.bvh") for i, n in
             ((1, "60_01"), (2, "61_01"), (3, "solo"), (4, "a"), (5, "b"), (6, "c"))]
    notes = {1: {"danced_with": ["/m/61_01.bvh"]}, 2: {"danced_with": ["/m/60_01.bvh"]},
             4: {"danced_with": ["/m/b.bvh"]}, 6: {"danced_with": ["/m/b.bvh", "/m/gone.bvh"]}}
    fake = SimpleNamespace(takes=takes, take_notes=lambda: notes)
    assert routines(fake) == [(1, 2), (3,), (4, 5, 6)]


def test_a_project_with_a_damaged_filter_is_refused_naming_the_bar():
    from engine import project
    from engine.errors import InputError

    session = {"format": "furitsuke-search-session", "schema_version": 2, "filter": {"bpm_min": "fast"}}
    d = {"format": project.FORMAT, "schema_version": project.SCHEMA_VERSION,
         "dancers": [{"name": "Dancer 1", "colour": "#e69f00",
                      "sessions": {"2": {"session": session, "page": [], "marks": []}}}]}
    with pytest.raises(InputError, match="bar 3's filter"):
        project.validate(d)
    session["filter"] = {"takes": [1, 2], "mirrored": True}
    assert project.validate(d)["dancers"][0]["sessions"]["2"]["session"]["filter"] == session["filter"]


def test_the_command_line_searches_a_bar_with_a_filter_marks_and_a_clear(lib, tmp_path, capsys):
    from engine.cli import main

    db, state = str(lib.path), tmp_path / "bar.json"
    take = lib.takes[1]
    segs = {s.id: s for s in lib.segments}
    assert main(["search", "--db", db, "--state", str(state), "--loudness", "0.3", "--take", "take1.bvh",
                 "--unmirrored", "--json"]) == 0
    first = json.loads(capsys.readouterr().out)
    assert first["k"] == 0 and first["filter"] == {"takes": [take.id], "mirrored": False}
    assert first["page"] and all(segs[m["id"]].take_id == take.id and not m["mirrored"] for m in first["page"])
    good = first["page"][0]["id"]
    assert main(["search", "--db", db, "--state", str(state), "--good", str(good), "--json"]) == 0
    second = json.loads(capsys.readouterr().out)
    assert second["k"] == 1 and second["good"] == [good] and second["filter"] == first["filter"]
    assert all(segs[m["id"]].take_id == take.id for m in second["page"])
    assert main(["search", "--db", db, "--state", str(state), "--clear-filter", "--different"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("search 2") and "filter" not in text.splitlines()[0]
    saved = json.loads(state.read_text())
    assert saved["filter"] is None and saved["good"] == [good]
    assert main(["search", "--db", db, "--state", str(tmp_path / "none.json"), "--bpm-min", "500",
                 "--json"]) == 0
    empty = json.loads(capsys.readouterr().out)
    assert empty["page"] == [] and empty["empty"] == "no move matches the filter"
    assert main(["search", "--db", db, "--state", str(state), "--clear-filter", "--mirrored"]) == 2
