"""Relevance feedback on the tempo (issue 25): a weight learned per session from the Good marks."""
from __future__ import annotations

import numpy as np
import pytest

from engine.search import tempo_feedback as tf
from engine.search.session import SearchSession
from test_part_marks import arms_legs_move

SLOW, FAST = 120.0, 150.0


def test_the_weight_is_learned_only_when_the_marks_share_a_tempo_the_passed_over_moves_do_not():
    z = np.log(np.array([120.0] * 6 + [150.0] * 6))  # rows 0-5 at 120 BPM, 6-11 at 150
    # Two presses, each choosing 120-BPM moves over 150-BPM ones.
    routine = [([0, 1, 6, 7, 8, 9], [0, 1]), ([2, 3, 10, 11, 6, 7], [2, 3])]
    assert tf.learned_weight(z, routine) > 0
    v, gamma = tf.tempo_evidence(z, routine)
    assert gamma > 0 and np.all(v[:6] == 0) and np.all(v[6:] > 5)
    # The same marks, but the moves passed over were at their tempo too: the tempo explains nothing.
    anything = [([0, 1, 4, 5, 6, 7], [0, 6]), ([2, 3, 8, 9, 10, 11], [3, 9])]
    assert tf.learned_weight(z, anything) == 0.0
    assert not tf.tempo_evidence(z, anything)[0].any()
    assert tf.learned_weight(z, [([0, 1, 2, 6, 7, 8], [0, 1, 2])]) > 0  # three marks in one press say it
    assert tf.learned_weight(z, routine[:1]) == 0.0  # two do not (below MIN_MARKS)


def _tempo_library(path, tempi):
    """The same nine figures danced at each of ``tempi``, one take each. ``(lib, fast)``,
    ``fast[row]``: the row is of a ``FAST`` take."""
    from engine.library.store import Library

    lib = Library.open(path)
    for a in range(3):
        for leg in range(3):
            for bpm in tempi:
                lib.add_take(arms_legs_move(a, leg, seed=10 * a + 3 * leg + int(bpm), bpm=bpm),
                             f"/gen/a{a}-l{leg}-{int(bpm)}.bvh", bpm=bpm, first_beat=0.0, mirror=False)
    bpm = {t.id: t.bpm for t in lib.takes}
    return lib, np.array([abs(bpm[s.take_id] - FAST) < 1 for s in lib.segments])


@pytest.fixture(scope="module")
def two_tempo_library(tmp_path_factory):
    """The same nine figures danced at two tempi, one take each: ``Sim`` cannot tell
    the tempi apart (moves are compared in their own beats). ``(lib, fast)``, ``fast[row]``."""
    lib, fast = _tempo_library(tmp_path_factory.mktemp("tempo") / "lib.sqlite", (SLOW, FAST))
    yield lib, fast
    lib.close()


def _share_after_marks(lib, fast, presses=5, bars=(0.2, 0.5, 0.8)):
    """A creator who wants the fast takes: marks up to three fast moves a page and presses
    Search. The fast share of the pages picked once ``MIN_MARKS`` Good marks stood."""
    ids = np.asarray(lib.ids)
    shares = []
    for bar in bars:
        s = SearchSession(lib, bar)
        page = s.first_page()
        for _ in range(presses):
            rows = s.rows_of(page)
            good = [int(ids[r]) for r in rows if fast[r]][:3]
            enough = len(s.good) + len(good) >= 3
            page = s.search(good=good)
            if enough:
                shares.append(float(fast[s.rows_of(page)].mean()))
    return float(np.mean(shares))


def test_a_creator_who_marks_one_tempo_gets_pages_at_that_tempo(two_tempo_library, monkeypatch):
    lib, fast = two_tempo_library
    assert 0.4 < fast.mean() < 0.7
    with_feedback = _share_after_marks(lib, fast)
    monkeypatch.setattr(tf, "MIN_MARKS", 10 ** 9)  # no tempo term: Sim alone
    monkeypatch.setattr(tf, "FIRST_MARK_PLACES", 0)  # and no places at the marks' tempo
    without = _share_after_marks(lib, fast)
    assert with_feedback >= 0.85, (with_feedback, without)
    assert with_feedback > without + 0.2, (with_feedback, without)


def test_a_library_without_tempi_has_no_tempo_term():
    from types import SimpleNamespace

    lib = SimpleNamespace(features=SimpleNamespace(take=np.array([1, 1, 2])))
    assert tf.row_tempi(lib) is None
    lib.takes = [SimpleNamespace(id=1, bpm=120.0), SimpleNamespace(id=2, bpm=0.0)]
    assert tf.row_tempi(lib) is None
    lib.takes[1].bpm = 150.0
    np.testing.assert_allclose(np.exp(tf.row_tempi(lib)), [120.0, 120.0, 150.0])


def test_a_restored_session_gives_the_same_page_with_the_tempo_term(two_tempo_library):
    """The tempo term is read from the history, so a session restored from JSON (or
    copied) picks the same next page as the live one."""
    lib, fast = two_tempo_library
    ids = np.asarray(lib.ids)
    s = SearchSession(lib, 0.5)
    page = s.first_page()
    for _ in range(3):
        page = s.search(good=[int(ids[r]) for r in s.rows_of(page) if fast[r]][:3])
    from engine.search.guided_page import tempo_term

    assert len(s.good) >= tf.MIN_MARKS and tempo_term(s)[1] > 0  # the term is on
    good = [int(ids[r]) for r in s.rows_of(page) if fast[r]][:3]
    twin, copy = SearchSession.from_json(s.to_json(), lib), s.copy()
    assert twin.search(good=good) == copy.search(good=good) == s.search(good=good)


def _fast_share_of_the_answer(lib, fast, bars, most, presses, when) -> list[float]:
    """A creator who wants the fast takes marks up to ``most`` fast moves a page and presses
    Search: per bar, the fast share of the page that answers the first press for which
    ``when(Good marks before it, its new ones)`` holds (within ``presses``)."""
    ids = np.asarray(lib.ids)
    shares = []
    for bar in bars:
        s = SearchSession(lib, float(bar))
        page = s.first_page()
        for _ in range(presses):
            good = [int(ids[r]) for r in s.rows_of(page) if fast[r]][:most]
            answer = when(len(s.good), len(good))
            page = s.search(good=good)
            if answer:
                shares.append(float(fast[s.rows_of(page)].mean()))
                break
    return shares


def test_the_press_that_brings_the_marks_to_min_marks_already_keeps_to_their_tempo(two_tempo_library):
    """The marks of the press being answered count for the tempo at once. On main the
    press was recorded only with the page it got, so its own marks joined the tempo's
    evidence one press later: the page of the press that brought the Good marks to
    ``MIN_MARKS`` was ``Sim``'s alone (on the shared salsa routines, pages 1 2 2 6 of a
    routine after its first move instead of 1 2 6 6, docs/decisions/026)."""
    lib, fast = two_tempo_library
    shares = _fast_share_of_the_answer(lib, fast, np.linspace(0.1, 0.9, 9), 3, 8,
                                       lambda before, new: before < tf.MIN_MARKS <= before + new)
    assert len(shares) >= 6, shares
    assert np.mean(shares) >= 0.75, shares  # main: 0.54; now 0.80


def test_places_at_the_tempo_after_one_mark_or_one_press_of_marks_at_one_tempo():
    """No weight can be learned from one Good mark; after two marks from two presses (taste's
    creators: one mark a page, the move at any tempo) places at the tempo cost more than the
    routines gained; a press that marks several at one tempo says it at once, even when the
    learned weight's test failed (docs/decisions/038)."""
    z = np.log(np.array([120.0] * 6 + [150.0] * 6))
    k = tf.FIRST_MARK_PLACES
    assert 0 < k < 6
    assert [tf.places_at_tempo(z, n, []) for n in range(5)] == [0, k, 0, 0, 0]
    assert tf.places_at_tempo(z, 2, [6]) == 0  # two marks, one a press
    assert tf.places_at_tempo(z, 3, [6, 7, 8]) == k  # one press, one tempo
    assert tf.places_at_tempo(z, 3, [0, 6]) == 0  # one press, 120 and 150 BPM


@pytest.fixture(scope="module")
def three_tempo_library(tmp_path_factory):
    """The same nine figures at three tempi (``Sim`` cannot tell them apart): a routine's
    moves look like the other routines', as the shared salsa routines do. ``(lib, fast)``."""
    lib, fast = _tempo_library(tmp_path_factory.mktemp("tempo3") / "lib.sqlite", (SLOW, 135.0, FAST))
    yield lib, fast
    lib.close()


def test_the_page_right_after_a_first_mark_holds_more_moves_at_its_tempo(three_tempo_library):
    """The page that answers a creator's first Good mark (of a tempo the library holds a
    third of) was at that tempo for 0.32 of its places on main (``Sim`` alone); now 0.61,
    so a creator who wants the routine can mark two or three of it at once."""
    lib, fast = three_tempo_library
    shares = _fast_share_of_the_answer(lib, fast, np.linspace(0.05, 0.95, 12), 1, 6, lambda before, new: new > 0)
    assert len(shares) >= 10, shares
    assert np.mean(shares) >= 0.5, shares
