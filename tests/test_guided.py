"""Guided pages (engine.search.guided): the pieces on their own, and a session on a
library larger than the candidate sample (the brute-force equality on small
libraries is in test_search.py)."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from engine.search import guided
from engine.search.session import SearchSession
from engine.search.similarity import similarity_matrix
from test_search import synthetic_library


def test_choice_evidence_is_the_surprise_of_the_choice_under_luces_rule():
    # Three library moves; the creator chose option 0 of options (0, 1).
    sims = np.array([[0.9, 0.1], [0.1, 0.9], [0.2, 0.2]])
    beta = 5.0
    got = guided.choice_evidence(sims, sims[:, :1], beta)
    want = [math.log(math.exp(beta * a) + math.exp(beta * b)) - beta * a for a, b in sims]
    np.testing.assert_allclose(got, want, rtol=1e-6)
    assert got[0] < got[2] < got[1]  # like the chosen < like neither (log 2) < like the passed-over one
    assert got[2] == pytest.approx(math.log(2.0))
    # Nothing passed over, or nothing kept: no choice, no evidence.
    assert not guided.choice_evidence(sims[:, :1], sims[:, :1], beta).any()
    assert not guided.choice_evidence(sims, sims[:, :0], beta).any()
    # With the virtual "none of these" option, rejecting every option still counts.
    all_rejected = guided.choice_evidence(sims, sims[:, :0], beta, none_option=True)
    want = [math.log(1 + math.exp(beta * a) + math.exp(beta * b)) for a, b in sims]
    np.testing.assert_allclose(all_rejected, want, rtol=1e-6)


def test_plausibility_is_one_for_the_least_contradicted_unshown_move():
    v = np.array([0.0, 0.3, 0.1, 0.5])
    avail = np.array([False, True, True, True])
    p = guided.plausibility(v, avail)
    assert p[0] == 0.0
    np.testing.assert_allclose(p[1:], np.exp(-np.array([0.2, 0.0, 0.4])))
    assert not guided.plausibility(v, np.zeros(4, bool)).any()


def test_a_large_library_is_sampled_by_plausibility_and_the_sample_is_repeatable():
    n = guided.POPULATION * 6
    p = np.full(n, 1e-6)
    plausible = np.arange(0, n, 97)  # fewer than the sample holds
    p[plausible] = 1.0
    avail = np.ones(n, dtype=bool)
    avail[5] = False
    rows, w = guided.population(p, avail, [3, 18, n])
    assert len(rows) == guided.POPULATION and np.all(np.diff(rows) > 0)
    assert set(plausible.tolist()) <= set(rows.tolist())  # every plausible move drawn
    assert 5 not in set(rows.tolist())
    np.testing.assert_array_equal(w, p[rows])  # still weighted: the implausible fill-ins weigh nothing
    again, _ = guided.population(p, avail, [3, 18, n])
    np.testing.assert_array_equal(rows, again)
    other, _ = guided.population(np.ones(n), avail, [4, 18, n])
    assert len(set(other.tolist()) - set(rows.tolist())) > guided.POPULATION // 2  # uniform p: a spread sample


def test_pick_page_covers_the_weighted_moves_and_keeps_twins_apart():
    # Two tight groups of moves and one far move; all the weight on group A.
    pts = np.array([0.0, 0.01, 0.02, 5.0, 5.01, 9.0])
    sims = np.exp(-np.abs(pts[:, None] - pts[None, :]))
    w = np.array([1.0, 1.0, 1.0, 1e-9, 1e-9, 1e-9])
    twin = np.array([1, 0, -1, -1, -1, -1])
    picks, gains = guided.pick_page(sims, w, np.zeros(6), 0.0, 2, twin)
    assert picks[0] in (0, 1, 2) and gains[0] > 0.9
    assert not {0, 1} <= set(picks)  # mirror twins never share a page
    # With the music weight alone the loudest match wins, whatever the cover.
    picks, _ = guided.pick_page(sims, w, np.array([0, 0, 0, 0, 1.0, 0]), 1.0, 1, twin)
    assert picks == [4]


@pytest.mark.parametrize("prepared", [False, True])
def test_marks_steer_a_library_larger_than_the_sample(prepared):
    """On 3,000 moves (six times the sample), a creator who marks the move nearest
    a target cluster sees pages nearer it than a creator who marks nothing, and
    the session replays exactly from its JSON. ``prepared``: every press after
    ``prepare_search()`` (the editor's way), giving the same pages and
    bit-identical evidence as the same presses made cold."""
    n = guided.POPULATION * 6
    lib = synthetic_library(n, seed=31, clusters=30, spread=0.12, twins=True)
    f = lib.features
    row = {int(i): r for r, i in enumerate(lib.ids)}
    target = 17
    to_target = similarity_matrix(f, np.arange(n), [target], "moves")[:, 0]
    marked = SearchSession(lib, 0.5, measure="moves", focus="quick")
    plain = SearchSession(lib, 0.5, measure="moves", focus="quick")
    marked.first_page(), plain.first_page()
    in_cluster = lambda page: sum(to_target[row[i]] > 0.5 for i in page)  # noqa: E731 (its cluster: ~0.65, others ~0.05)
    assert in_cluster(marked.page) <= 1
    found_marked, found_plain = [], []
    twins = [SearchSession.from_json(x.to_json(), lib) for x in (marked, plain)]
    # The first mark is a move of the wanted kind from elsewhere (as ≈ from the timeline gives): without it the
    # test would hang on whether exploration happens to show one of the cluster's 1.5% in four pages.
    elsewhere = int(lib.ids[np.argsort(to_target)[-2]])
    for press in range(4):
        best = elsewhere if press == 0 else max(marked.page, key=lambda i: to_target[row[i]])
        if prepared:
            assert marked.prepare_search()
        marked.search(good=[best])
        if prepared:
            assert plain.prepare_search()
        plain.search()
        if prepared:  # the same presses, cold
            twins[0].search(good=[best])
            twins[1].search()
            for x, y in zip((marked, plain), twins):
                assert x.page == y.page
                for name, v in x.running_vectors().items():
                    np.testing.assert_array_equal(v, y.running_vectors()[name], err_msg=name)
        found_marked.append(in_cluster(marked.page))
        found_plain.append(in_cluster(plain.page))
    assert sum(found_marked) >= sum(found_plain) + 5
    assert found_marked[-1] >= 4  # the pages close in on the wanted move's kind
    replayed = SearchSession.from_json(json.loads(json.dumps(marked.to_json())), lib)
    assert replayed.search(good=[marked.page[0]]) == marked.search(good=[marked.page[0]])
