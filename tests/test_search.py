"""Relevance-feedback search (SPEC §4): eq. 1 greedy pages, session state, figure 4."""
from __future__ import annotations

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from engine.library import signatures
from engine.search import guided
from engine.search import similarity as simmod
from engine.errors import InputError
from engine.experiments.figure4 import simulate_figure4
from engine.search.session import FOCUSES, TAU_DECAY, SearchSession
from engine.search.prepared import PreparedColumns
from engine.search.similarity import similarity_matrix


def synthetic_library(n, *, seed=0, clusters=0, spread=0.35, twins=False, k=6, d=42):
    """A duck-typed library: ``ids`` (shuffled, not equal to rows) and ``features``.

    ``clusters``: eigenvectors scattered around that many centre signatures, so
    some segments are much more alike than others (as moves of one style are).
    ``twins``: rows (2i, 2i+1) are mirror twins with the same intensity.
    """
    rng = np.random.default_rng(seed)
    if clusters:
        centres = rng.normal(size=(clusters, k, d))
        raw = centres[rng.integers(clusters, size=n)] + spread * rng.normal(size=(n, k, d))
    else:
        raw = rng.normal(size=(n, k, d))
    q, _ = np.linalg.qr(raw.transpose(0, 2, 1))  # orthonormal columns (n, d, k)
    vecs = np.ascontiguousarray(q.transpose(0, 2, 1), dtype=np.float32)
    vals = np.sort(rng.dirichlet(np.ones(k) * 2, size=n), axis=1)[:, ::-1].astype(np.float32)
    intensity = rng.random(n).astype(np.float32)
    mirror = np.full(n, -1, dtype=np.int64)
    if twins:
        h = n // 2 * 2
        mirror[0:h:2], mirror[1:h:2] = np.arange(1, h, 2), np.arange(0, h, 2)
        intensity[1:h:2] = intensity[0:h:2]
    # "moves" signatures: unit vectors scattered around the same clusters' centres.
    D = signatures.TRAJ_DIM
    if clusters:
        tc = rng.normal(size=(clusters, D))
        traj = tc[rng.integers(clusters, size=n)] + 3 * spread * rng.normal(size=(n, D))
    else:
        traj = rng.normal(size=(n, D))
    traj = (traj / np.linalg.norm(traj, axis=1, keepdims=True)).astype(np.float32)
    feats = SimpleNamespace(eig_vecs=vecs, eig_vals=np.ascontiguousarray(vals), intensity_norm=intensity,
                            mirror_row=mirror, traj=traj)
    ids = (rng.permutation(n) * 7 + 1000).astype(np.int64)
    return SimpleNamespace(ids=ids, features=feats)


_SIGNALS: dict = {}


def naive_sim(f, a, b, measure):
    """Sim straight from its definition, float64 and loops: Eros as SPEC §3 writes it;
    "moves" by rebuilding each low-passed trajectory in time at 32 samples per bar
    and trying every circular shift of up to 4 of them (±½ beat) in the time domain."""
    if a == b:
        return 1.0
    if measure == "eros":
        va, vb = f.eig_vecs[a].astype(float), f.eig_vecs[b].astype(float)
        wa, wb = f.eig_vals[a].astype(float), f.eig_vals[b].astype(float)
        return sum(0.5 * (wa[k] + wb[k]) * abs(float(va[k] @ vb[k])) for k in range(len(wa)))
    M, P, H = 32, signatures.TRAJ_POSE_DIM, signatures.TRAJ_HARMONICS

    def signal(t):
        t = t.astype(float)
        x = np.tile(t[:P], (M, 1))
        for h in range(1, H + 1):
            re, im = t[P + (h - 1) * 2 * P:P + (h - 1) * 2 * P + P], t[P + (h - 1) * 2 * P + P:P + h * 2 * P]
            ang = 2 * np.pi * h * np.arange(M) / M
            x += np.sqrt(2) * (np.outer(np.cos(ang), re) - np.outer(np.sin(ang), im))
        return x

    # Keyed by the array itself (held here), not only its id(): a freed array's
    # id can come back for another library in the same process.
    held, sig = _SIGNALS.get(id(f.traj), (None, None))
    if held is not f.traj:
        sig = {}
        _SIGNALS[id(f.traj)] = (f.traj, sig)
    xa = sig[a] if a in sig else sig.setdefault(a, signal(f.traj[a]))
    xb = sig[b] if b in sig else sig.setdefault(b, signal(f.traj[b]))
    c = max(float((xa * np.roll(xb, s, axis=0)).sum()) / M for s in range(-4, 5))
    return math.exp(-(1.0 - min(c, 1.0)) / simmod.MOVES_SIGMA)


def naive_page(lib, bar, rho, tau, shown, good, exclude=(), page_size=6, measure="eros", bad=()):
    """Eq. 1 straight from SPEC §4, Python loops and float64, every candidate scored;
    with ``bad`` marks Φ's taste term is ``max Sim(L) − max Sim(N)``."""
    f = lib.features
    row = {int(i): r for r, i in enumerate(lib.ids)}
    n = len(lib.ids)
    cache = {}

    def sim(a, b):
        key = (min(a, b), max(a, b))
        if key not in cache:
            cache[key] = naive_sim(f, a, b, measure)
        return cache[key]

    L = [row[i] for i in good]
    Nb = [row[i] for i in bad]
    S = [row[i] for i in shown]
    seen = {row[i] for i in shown}
    X = {row[i] for i in exclude}
    page = []
    for _ in range(page_size):
        barred = {int(f.mirror_row[p]) for p in page}
        best, best_score = None, -math.inf
        for m in range(n):
            if m in seen or m in X or m in barred:
                continue
            min_term = min((1.0 - sim(m, s) for s in S), default=1.0)
            max_term = max((sim(m, l) for l in L), default=0.0) - max((sim(m, l) for l in Nb), default=0.0)
            score = rho * (1.0 - abs(bar - float(f.intensity_norm[m]))) + (1 - rho) * (
                tau * min_term + (1 - tau) * max_term)
            if score > best_score + 1e-9:
                best, best_score = m, score
        if best is None:
            break
        page.append(best)
        S.append(best)
        seen.add(best)
    return [int(lib.ids[r]) for r in page]


class NaiveGuided:
    """Guided pages (``engine.search.guided``'s docstring) straight from their definition:
    Python loops, float64, the reference ``naive_sim``, every unshown move scored.

    ``press(good, unmark, bad, unbad)`` records what the creator did, with the
    page on screen; ``page()`` is the next page."""

    def __init__(self, lib, bar, rho, beta, measure, page_size=6):
        self.lib, self.bar, self.rho, self.beta, self.measure, self.size = lib, bar, rho, beta, measure, page_size
        self.row = {int(i): r for r, i in enumerate(lib.ids)}
        self.L, self.N, self.shown, self.on_screen, self.presses = [], [], [], [], []
        self.S = None
        self.pages = 0

    def sim(self, a, b):
        if self.S is None:  # every pair once, by the reference Sim
            n = len(self.lib.ids)
            self.S = np.array([[naive_sim(self.lib.features, min(x, y), max(x, y), self.measure) for y in range(n)]
                               for x in range(n)])
        return float(self.S[a, b])

    def press(self, good=(), unmark=(), bad=(), unbad=()):
        added_g = [i for i in dict.fromkeys(good) if i not in self.L and i not in unmark]
        added_b = [i for i in dict.fromkeys(bad) if i not in self.N and i not in unbad]
        self.L = [i for i in self.L if i not in set(unmark) | set(bad)] + added_g
        self.N = [i for i in self.N if i not in set(unbad) | set(good)] + added_b
        self.presses.append((list(self.on_screen), added_g, added_b, set(self.L), set(self.N)))

    def page(self, different=False):
        row, f = self.row, self.lib.features
        self.sim(0, 0)
        seen = {row[i] for i in self.shown}
        seen |= {int(f.mirror_row[r]) for r in seen if f.mirror_row[r] >= 0}  # a shown move's twin counts as seen
        avail = [m for m in range(len(self.lib.ids)) if m not in seen]
        beta = self.beta

        def surprise(m, options, kept, none_option=False):
            # -log of choosing ``kept`` from ``options`` under Luce's choice rule
            extra = 1.0 if none_option else 0.0
            return math.log(extra + sum(math.exp(beta * self.sim(m, s)) for s in options)) - math.log(
                extra + sum(math.exp(beta * self.sim(m, s)) for s in kept))

        V = {}
        for m in avail:
            v = 0.0
            for page, g, b, L, Nb in self.presses:
                g = [row[i] for i in g if i in self.L]
                b = [row[i] for i in b if i in self.N]
                others = [row[i] for i in page if i not in L]
                kept = [row[i] for i in page if i not in Nb]
                if g and others:  # n Good marks on one page weigh n^SEVERAL_MARKS_POWER
                    v += max(0.0, surprise(m, set(others) | set(g), g)) * len(g) ** guided.SEVERAL_MARKS_POWER
                if b:
                    v += max(0.0, surprise(m, set(kept) | set(b), kept, none_option=True))
            V[m] = v
        low = min(V.values(), default=0.0)
        p = np.array([math.exp(-(V[m] - low)) for m in avail])
        pages, self.pages = self.pages, self.pages + 1
        if not self.L or different:
            page = self.variety_page(avail, p, pages, different)
            self.shown += page
            self.on_screen = page
            return page
        rho = self.rho * (0.0 if self.L else 1.0)
        dist = 1.0 - self.S[np.ix_(avail, avail)] if avail else np.zeros((0, 0))
        cover = np.ones(len(avail))
        picks = []
        for _ in range(self.size):
            barred = {int(f.mirror_row[x]) for x in picks}
            best, best_score = None, -math.inf
            for j, c in enumerate(avail):
                if c in picks or c in barred:
                    continue
                gain = float(np.sum(p * np.maximum(cover - dist[j], 0.0)) / p.sum())
                score = rho * (1.0 - abs(self.bar - float(f.intensity_norm[c]))) + (1 - rho) * gain
                if score > best_score + 1e-9:
                    best, best_score = j, score
            if best is None:
                break
            picks.append(avail[best])
            cover = np.minimum(cover, dist[best])
        page = [int(self.lib.ids[r]) for r in picks]
        self.shown += page
        self.on_screen = page
        return page


    def variety_page(self, avail, p, pages, different):
        """Nothing marked Good, or Something different: the pool (the best music
        fits, or the far half), then picks: of those at least the pool's median
        nearest-neighbour distance from all shown and picked, the best coverage;
        when none is, the farthest."""
        f = self.lib.features
        shown = [self.row[i] for i in self.shown]
        far = {m: min([1.0] + [1.0 - self.sim(m, s) for s in shown]) for m in avail}
        weight = dict(zip(avail, p))
        pool = list(avail)
        if len(pool) > self.size:
            if different:
                cut = float(np.median([far[m] for m in pool]))
                pool = [m for m in pool if far[m] >= cut]
            else:
                keep = max(self.size, math.ceil(len(pool) * (1.0 - self.rho / 4.0 ** pages)))
                fit = {m: 1.0 - abs(self.bar - float(f.intensity_norm[m])) for m in pool}
                pool = sorted(sorted(pool, key=lambda m: (-fit[m], m))[:keep])
        radius = float(np.median([min(1.0 - self.sim(a, b) for b in pool if b != a) for a in pool])) \
            if len(pool) > 1 else 1.0
        w = np.array([weight[m] for m in pool])
        cover = np.array([far[m] for m in pool])
        picks = []
        for _ in range(self.size):
            barred = {int(f.mirror_row[x]) for x in picks}
            best, best_score = None, -math.inf
            for c in pool:
                if c in picks or c in barred:
                    continue
                d = np.array([1.0 - self.sim(x, c) for x in pool])
                gain = float(np.sum(w * np.maximum(cover - d, 0.0)) / w.sum())
                # a new region (at least the radius from all shown and picked) by its coverage, else the farthest
                score = 2.0 + gain if far[c] >= radius - 1e-6 else far[c]
                if score > best_score:
                    best, best_score = c, score
            if best is None:
                break
            picks.append(best)
            cover = np.minimum(cover, [1.0 - self.sim(x, best) for x in pool])
            far = {m: min(far[m], 1.0 - self.sim(m, best)) for m in far}
        return [int(self.lib.ids[r]) for r in picks]


@pytest.mark.parametrize("seed,rho", [(0, 0.5), (1, 0.3), (2, 0.8)])
def test_pages_equal_brute_force_eq1(seed, rho):
    lib = synthetic_library(36, seed=seed, twins=True, clusters=4)
    exclude = [int(lib.ids[5])]
    s = SearchSession(lib, 0.37, rho=rho, exclude=exclude, measure="eros", focus="paper")
    page = s.first_page()
    assert page == naive_page(lib, 0.37, rho, 1.0, [], [], exclude)
    rng = np.random.default_rng(seed)
    for press in range(4):
        # Mark one or two of this page, sometimes also one from an earlier page.
        marks = list(rng.choice(page, size=min(len(page), 1 + press % 2), replace=False))
        if press >= 2:
            marks.append(s.shown[0])
        good_after = list(dict.fromkeys(s.good + [int(m) for m in marks]))
        expected = naive_page(lib, 0.37, rho, s.tau * TAU_DECAY, s.shown, good_after, exclude)
        page = s.search(good=marks)
        assert page == expected, f"press {press + 1}"
        assert s.good == good_after


@pytest.mark.parametrize("seed,rho,spread", [(7, 0.5, 0.35), (8, 0.2, 0.15), (9, 0.7, 0.6)])
def test_lazy_greedy_equals_eager_on_a_larger_clustered_library(seed, rho, spread):
    lib = synthetic_library(3000, seed=seed, clusters=20, spread=spread, twins=True)
    f = lib.features
    s = SearchSession(lib, 0.6, rho=rho, measure="eros", focus="paper")
    row = {int(i): r for r, i in enumerate(lib.ids)}
    s.first_page()
    for press in range(6):
        marks = [s.page[press % len(s.page)]]
        good_rows = [row[i] for i in dict.fromkeys(s.good + marks)]
        shown_rows = [row[i] for i in s.shown]
        tau = s.tau * TAU_DECAY
        rel = 1.0 - np.abs(0.6 - f.intensity_norm.astype(float))
        max_l = similarity_matrix(f, np.arange(3000), good_rows).max(axis=1)
        expected = []
        for _ in range(6):
            min_d = (1.0 - similarity_matrix(f, np.arange(3000), shown_rows + expected)).min(axis=1)
            score = rho * rel + (1 - rho) * (tau * min_d + (1 - tau) * max_l)
            score[shown_rows + expected] = -np.inf
            score[[f.mirror_row[r] for r in expected]] = -np.inf
            expected.append(int(np.argmax(score)))
        assert s.search(good=marks) == [int(lib.ids[r]) for r in expected]


def test_first_page_uses_tau0_then_tau_decays_by_19_20():
    lib = synthetic_library(80, seed=3)
    s = SearchSession(lib, 0.5, focus="paper")
    assert (s.k, s.tau) == (0, 1.0)
    s.first_page()
    assert (s.k, s.tau) == (0, 1.0)
    assert s.first_page() == s.pages[0]  # computed once
    for k in range(1, 8):
        s.search(good=[s.page[0]])
        assert s.k == k
        assert s.tau == pytest.approx((19 / 20) ** k, rel=1e-12)


def test_no_segment_shown_twice_until_exhaustion():
    lib = synthetic_library(50, seed=4, twins=True)
    s = SearchSession(lib, 0.2, focus="paper")  # eq. 1: a twin stays a candidate for later pages
    pages = [s.first_page()]
    for i in range(10):
        pages.append(s.search(good=[pages[-1][0]] if pages[-1] else []))
    flat = [i for p in pages for i in p]
    assert len(flat) == len(set(flat)) == 50
    # A page is full unless what is left cannot fill it: every unshown segment
    # not on it is the mirror twin of one on it (twins never share a page).
    row = {int(i): r for r, i in enumerate(lib.ids)}
    left = set(row)
    for page in pages:
        left -= set(page)
        if len(page) < 6:
            twins = {int(lib.ids[lib.features.mirror_row[row[i]]]) for i in page}
            assert left <= twins
    assert len(pages[0]) == 6 and pages[-1] == [] and pages[-2] == []
    assert set(flat) == {int(i) for i in lib.ids}
    assert s.remaining == 0


@pytest.mark.parametrize("focus", ["paper", "quick"])
def test_mirrored_twin_never_on_the_same_page(focus):
    # rho = 1 ranks by intensity alone and twins share it: without the rule
    # every page would hold both halves of pairs.
    lib = synthetic_library(40, seed=5, twins=True)
    s = SearchSession(lib, 0.9, rho=1.0, focus=focus)
    row = {int(i): r for r, i in enumerate(lib.ids)}
    pages = [s.first_page()] + [s.search() for _ in range(6)]
    seen_twin_later = False
    for n, page in enumerate(pages):
        rows = {row[i] for i in page}
        assert all(int(lib.features.mirror_row[r]) not in rows for r in rows)
        earlier = {row[j] for p in pages[:n] for j in p}
        if any(int(lib.features.mirror_row[row[i]]) in earlier for i in page):
            seen_twin_later = True
    # eq. 1: twins remain candidates, only not side by side; guided pages count a twin as seen (issue 27
    # item 5: marking 60_03 #4 ⇋ brought back 60_03 #4 on the next page)
    assert seen_twin_later == (focus == "paper")


def test_a_marked_mirror_does_not_bring_back_its_original():
    lib = synthetic_library(60, seed=8, clusters=3, twins=True)
    s = SearchSession(lib, 0.5)
    row = {int(i): r for r, i in enumerate(lib.ids)}
    page = s.first_page()
    for _ in range(5):
        twins = {int(lib.ids[lib.features.mirror_row[row[i]]]) for i in page}
        page = s.search(good=[page[0]])
        assert not twins & set(page), (twins, page)


def test_rho_one_ranks_purely_by_intensity_match():
    lib = synthetic_library(60, seed=6)
    bar = 0.42
    s = SearchSession(lib, bar, rho=1.0, focus="paper")
    rel = 1.0 - np.abs(bar - lib.features.intensity_norm)
    order = [int(lib.ids[r]) for r in np.argsort(-rel, kind="stable")]
    got = s.first_page() + s.search(good=[s.page[0]]) + s.search(good=[s.page[-1]])
    assert got == order[:18]


@pytest.mark.parametrize("how", ["json", "copy"])
def test_restored_session_continues_identically(how):
    """A session rebuilt from its JSON (a replay of the history) and a copy of
    it both continue exactly as the original, bit for bit."""
    lib = synthetic_library(400, seed=8, clusters=6, twins=True)
    a = SearchSession(lib, 0.7, rho=0.4, exclude=[int(lib.ids[3])])
    a.first_page()
    a.search(good=[a.page[1]])
    a.search(good=[a.page[0], a.pages[0][2]])
    a.search(good=[a.page[2]], unmark=[a.pages[0][2]])
    saved = json.loads(json.dumps(a.to_json()))  # plain JSON
    b = SearchSession.from_json(saved, lib) if how == "json" else a.copy()
    assert (b.k, b.tau, b.shown, b.good, b.page, b.pages) == (a.k, a.tau, a.shown, a.good, a.page, a.pages)
    assert b.to_json() == a.to_json()
    _assert_same_state(a, b)
    for press in range(4):
        mark = [a.page[press % len(a.page)]]
        assert a.search(good=mark) == b.search(good=mark)
        _assert_same_state(a, b)


def test_a_copy_shares_no_state_and_a_restore_reads_its_own_library():
    """Pressing a copy leaves the original as it was (and the reverse), and a
    state restored on another library with the same ids is computed on that
    library's features, not the first one's."""
    lib = synthetic_library(200, seed=13, clusters=4)
    a = SearchSession(lib, 0.3)
    a.first_page()
    a.search(good=[a.page[0]])
    saved = a.to_json()
    before = a.running_vectors()
    b, c = a.copy(), a.copy()
    b.search(good=[b.page[1], b.page[2], b.page[3]])  # must not disturb a's nor c's vectors
    for name, v in a.running_vectors().items():
        np.testing.assert_array_equal(v, before[name])
    assert a.to_json() == saved
    c.search(good=[c.page[4]])
    fresh = SearchSession.from_json(saved, lib)
    fresh.search(good=[fresh.page[4]])
    _assert_same_state(c, fresh)
    # Same ids, different features: the replay runs on the new arrays.
    other = synthetic_library(200, seed=14, clusters=4)
    other.ids = lib.ids
    d = SearchSession.from_json(saved, other)
    assert d.built_on(other) and not d.built_on(lib) and a.built_on(lib)
    assert not np.array_equal(d.running_vectors()["min_d"], a.running_vectors()["min_d"])
    _assert_same_state(d, SearchSession.from_json(saved, other))


def expected_weights(focus, rho, k, good_after):
    """(ρ, τ) of the page after press ``k``, from the Focus definition in SPEC terms."""
    tau = focus.tau_decay ** k
    return (rho * focus.music_with_marks if good_after else rho), tau


def test_unmark_removes_from_good_set():
    lib = synthetic_library(100, seed=9, clusters=5)
    s = SearchSession(lib, 0.5)
    p = s.first_page()
    s.search(good=[p[0], p[1]])
    shown_before = list(s.shown)
    s.search(unmark=[p[0]])
    assert s.good == [p[1]]
    # Against the definition by brute force (not against the session itself):
    # the page after the unmark drops the comparison p[0] won.
    ref = NaiveGuided(lib, 0.5, s.rho, s.focus.beta, s.measure)
    assert ref.page() == p
    ref.press(good=[p[0], p[1]])
    ref.page()
    ref.press(unmark=[p[0]])
    assert ref.L == [p[1]]
    assert s.page == ref.page()
    assert shown_before == s.shown[:len(shown_before)]
    # Replayed without the remembered vectors, the restored session continues the same way.
    fresh = SearchSession.from_json(s.to_json(), lib)
    assert fresh.search(good=[]) == s.search(good=[])


@pytest.mark.parametrize("n", [40, 200])
@pytest.mark.parametrize("measure,focus", [("eros", "paper"), ("moves", "paper"), ("moves", "quick"),
                                           ("eros", "gentle"), ("moves", "instant")])
def test_every_press_equals_brute_force_with_unmarks_and_bad_marks(n, measure, focus):
    """Good, unmark, Not like this and its removal, over several presses, on a
    small library and one large enough (> 64 rows) for the lazy greedy path;
    each page equal to eq. 1 scored by brute force, and a replay without
    remembered vectors continuing identically."""
    every_press_against_brute_force(n, measure, focus)


@pytest.mark.parametrize("n", [40, 200])
@pytest.mark.parametrize("measure,focus", [("eros", "paper"), ("moves", "paper"), ("moves", "quick"),
                                           ("eros", "gentle"), ("moves", "instant")])
def test_every_press_equals_brute_force_after_prepare_search(n, measure, focus, monkeypatch):
    """The same presses, each made after ``prepare_search()`` (as the editor does
    while the creator looks at the page), and each using the prepared columns:
    the press computes no column of the page itself."""
    every_press_against_brute_force(n, measure, focus, prepared=monkeypatch)


def every_press_against_brute_force(n, measure, focus, prepared=None):
    """The brute-force press test; ``prepared``: a pytest ``monkeypatch``, to make
    every press after ``prepare_search()`` and check it used the columns."""
    from engine.search import session as search

    f = FOCUSES[focus]
    # guided pages count a shown move's twin as seen: twice the moves keep six presses' pages full (within
    # one population, which the reference scores whole)
    from engine.search import guided

    seed = n + len(focus)
    n = 2 * n if f.guided and 2 * n <= guided.POPULATION else n
    lib = synthetic_library(n, seed=seed, clusters=5, twins=True)
    s = SearchSession(lib, 0.44, rho=0.5, measure=measure, focus=focus)
    s.first_page()
    ref = NaiveGuided(lib, 0.44, 0.5, f.beta, measure) if f.guided else None
    assert s.page == (ref.page() if ref else naive_page(lib, 0.44, 0.5, 1.0, [], [], measure=measure))
    rng = np.random.default_rng(n)
    for press in range(1, 6):
        page = s.page
        good, unmark, bad, unbad = [page[0]], [], [], []
        if press == 2:
            bad = [page[1]]
        if press == 3:
            unmark = [s.good[0]]
        if press == 4:
            unbad = list(s.bad)
            bad = [int(rng.choice(page[1:]))]
        if press == 4:  # a move from elsewhere (More like this from the timeline), still unshown now
            never_shown = next(int(i) for i in lib.ids[::-1] if int(i) not in s.shown)
            good = [page[0], never_shown]
        if press == 5:
            unmark = list(s.good)
            good = []
        good_after = [i for i in s.good if i not in set(unmark) | set(bad)] + [i for i in good if i not in s.good]
        bad_after = [i for i in s.bad if i not in set(unbad) | set(good)] + [i for i in bad if i not in s.bad]
        shown = list(s.shown)
        rho, tau = expected_weights(f, 0.5, press, good_after)
        if ref:
            ref.press(good, unmark, bad, unbad)
            assert (ref.L, ref.N) == (good_after, bad_after)
            expected = ref.page()
        else:
            expected = naive_page(lib, 0.44, rho, tau, shown, good_after, measure=measure, bad=bad_after)
        if prepared is not None:
            on_screen = s.rows_of(s.page)
            assert s.prepare_search() and s.columns.holding == n * len(on_screen) * 4
            assert not s.prepare_search()  # already there: not computed twice
            asked = []
            real = search.similarity_rows
            prepared.setattr(search, "similarity_rows", lambda f, rows, *a, **k: asked.append(list(rows))
                             or real(f, rows, *a, **k))
        got = s.search(good=good, unmark=unmark, bad=bad, unbad=unbad)
        if prepared is not None:
            prepared.setattr(search, "similarity_rows", real)
            assert on_screen.tolist() not in asked, f"press {press}"  # the page's columns were not computed again
            assert s.columns.holding == 0  # used once, then dropped
        assert (s.good, s.bad) == (good_after, bad_after), f"press {press}"
        assert got == expected, f"press {press}"
    replayed = SearchSession.from_json(json.loads(json.dumps(s.to_json())), lib)
    assert replayed.search(good=[s.page[-1]]) == s.search(good=[s.page[-1]])


@pytest.mark.parametrize("focus", ["paper", "quick"])
def test_not_like_this_pushes_the_marked_moves_neighbours_down(focus):
    """The pages after "Not like this" on a move are further from it, and show
    fewer of its 30 nearest, than the pages after a press without the mark."""
    lib = synthetic_library(300, seed=22, clusters=6, spread=0.2)
    f = lib.features
    a = SearchSession(lib, 0.5, focus=focus)
    b = SearchSession(lib, 0.5, focus=focus)
    a.first_page(), b.first_page()
    target = a.page[0]
    row = {int(i): k for k, i in enumerate(lib.ids)}
    sims = similarity_matrix(f, np.arange(300), [row[target]], a.measure)[:, 0]
    near = {int(lib.ids[k]) for k in np.argsort(-sims)[1:31]}  # its 30 nearest
    a.search()
    b.search(bad=[target])
    pa = [a.page] + [a.search() for _ in range(3)]
    pb = [b.page] + [b.search() for _ in range(3)]
    count = lambda pages: sum(len(near & set(p)) for p in pages)
    likeness = lambda pages: np.mean([sims[row[i]] for p in pages for i in p])
    assert count(pb) < count(pa)
    assert likeness(pb) < likeness(pa)
    assert b.bad == [target]


@pytest.mark.parametrize("focus", ["paper", "quick"])
def test_more_like_this_shows_a_search_with_that_one_mark_and_keeps_the_marks(focus):
    """≈ used to make its move the only Good mark, throwing the bar's marks away (5 marked → "1 marked
    good"). Now its page is the page a Search with that one mark shows, the marks stay (and the page's own
    marks join them), and the next Search ranks with all of them, as if the ≈ page had been a Search's;
    a restored session continues the same."""
    lib = synthetic_library(200, seed=22, clusters=5)
    a, b = SearchSession(lib, 0.3, focus=focus), SearchSession(lib, 0.3, focus=focus)
    a.first_page(), b.first_page()
    a.search(good=[a.page[0], a.page[1]])
    b.search(good=[b.page[0], b.page[1]])
    marked, page_mark, page_bad = list(a.good), a.page[0], a.page[1]
    move = int(lib.ids[7])
    probe = b.copy()
    want = probe.search(good=[move], unmark=[i for i in probe.good if i != move], bad=[page_bad])
    got = a.more_like(move, good=[page_mark], bad=[page_bad])
    assert got == want
    assert a.good == marked + [page_mark] and a.bad == [page_bad] and move not in a.good
    restored = SearchSession.from_json(a.to_json(), lib)
    assert restored.search() == a.search() and restored.good == a.good


@pytest.mark.parametrize("focus", ["paper", "quick"])
@pytest.mark.parametrize("prepared", [False, True])
def test_more_like_this_folds_the_page_columns_once(focus, prepared, monkeypatch):
    """≈ folds the page on screen twice, once for its focus page and once for the session it
    continues: the page's ``Sim`` columns (the bulk of a press) were computed twice, or once more
    after ``prepare_search`` had made them. Now once (none after a prepare), with the same pages:
    the focus page a Search with that one mark shows, the state a restored session replays."""
    import engine.search.session as session_mod

    lib = synthetic_library(200, seed=22, clusters=5)
    a = SearchSession(lib, 0.3, focus=focus)
    a.first_page()
    a.search(good=[a.page[0]])
    page_rows = a.rows_of(a.page).tolist()
    move, page_mark, page_bad = int(lib.ids[7]), a.page[1], a.page[2]
    probe = a.copy()
    want = probe.search(good=[move], unmark=[i for i in probe.good if i != move], bad=[page_bad])
    if prepared:
        assert a.prepare_search()
    calls = []
    real = session_mod.similarity_rows

    def counting(feats, rows, measure, **kw):
        calls.append((np.asarray(rows).tolist(), kw.get("part", "whole")))
        return real(feats, rows, measure, **kw)
    monkeypatch.setattr(session_mod, "similarity_rows", counting)
    got = a.more_like(move, good=[page_mark], bad=[page_bad])
    monkeypatch.setattr(session_mod, "similarity_rows", real)
    assert got == want
    assert [c for c in calls if c[0] == page_rows] == ([] if prepared else [(page_rows, "whole")])
    restored = SearchSession.from_json(a.to_json(), lib)
    mine, theirs = a.running_vectors(), restored.running_vectors()
    assert all(np.array_equal(mine[k], theirs[k]) for k in mine)
    assert restored.search() == a.search()


def test_reasons_name_the_mark_a_candidate_is_like():
    lib = synthetic_library(200, seed=23, clusters=5, spread=0.15)
    s = SearchSession(lib, 0.5)
    s.first_page()
    assert {k for k, _ in (s.reason(i) for i in s.page)} <= {"music", "new"}
    mark = s.page[0]
    s.search(good=[mark])
    kinds = [s.reason(i) for i in s.page]
    assert ("like", mark) in kinds
    restored = SearchSession.from_json(s.to_json(), lib)
    assert [restored.reason(i) for i in restored.page] == kinds


def schema_1_state(session: SearchSession) -> dict:
    """``session``'s state as search-state schema 1 wrote it (no measure, focus or bad marks)."""
    d = session.to_json()
    v1 = {k: v for k, v in d.items() if k not in ("measure", "focus", "bad")}
    v1["schema_version"] = 1
    v1["history"] = [{"good": h["good"], "unmark": h["unmark"], "page": h["page"]} for h in d["history"]]
    return v1


def test_schema_1_state_migrates_as_the_paper_setting():
    lib = synthetic_library(60, seed=24, clusters=3)
    s = SearchSession(lib, 0.5, measure="eros", focus="paper")
    s.first_page()
    s.search(good=[s.page[0]])
    v1 = schema_1_state(s)
    old = SearchSession.from_json(v1, lib)
    assert (old.measure, old.focus.name, old.bad) == ("eros", "paper", [])
    assert old.search(good=[old.page[1]]) == s.search(good=[s.page[1]])


def test_bad_ids_and_bad_state_are_refused():
    lib = synthetic_library(20, seed=10)
    s = SearchSession(lib, 0.5)
    with pytest.raises(RuntimeError):
        s.search()
    s.first_page()
    with pytest.raises(KeyError, match="segment 5 is not in the library"):
        s.search(good=[5])
    assert s.k == 0 and s.good == []  # refused before anything changed
    d = s.to_json()
    with pytest.raises(InputError, match="not a furitsuke search session"):
        SearchSession.from_json({"format": "other"}, lib)
    with pytest.raises(InputError, match="newer"):
        SearchSession.from_json(dict(d, schema_version=99), lib)
    bad = json.loads(json.dumps(d))
    bad["history"][0]["page"][0] = 5
    bad["pages"][0][0] = 5
    with pytest.raises(InputError, match="segment 5"):
        SearchSession.from_json(bad, lib)
    tampered = json.loads(json.dumps(d))
    tampered["pages"][0] = tampered["pages"][0][::-1]
    with pytest.raises(InputError, match="disagree"):
        SearchSession.from_json(tampered, lib)
    with pytest.raises(ValueError):
        SearchSession(lib, float("nan"))
    with pytest.raises(ValueError):
        SearchSession(lib, 0.5, rho=1.5)


def test_figure4_mean_dissimilarity_falls_over_the_first_searches():
    lib = synthetic_library(600, seed=11, clusters=12, spread=0.3, twins=True)
    song_bars = np.random.default_rng(0).random(24)
    out = simulate_figure4(lib, song_bars, sessions=24, searches=6, seed=1)
    json.dumps(out)
    curve = [e["mean_dissimilarity"] for e in out["searches"]]
    near = [e["mean_target_similarity"] for e in out["searches"]]
    assert [e["k"] for e in out["searches"]] == list(range(7))
    assert all(e["sessions"] == 24 for e in out["searches"])
    assert all(0.0 <= v <= 1.0 for v in curve)
    assert curve[3] < curve[0] - 0.02
    assert near[3] > near[0]  # the pages close in on the hidden target
    # The first page (tau = 1: pure max-min diversity) is more varied than chance.
    assert curve[0] > out["random_page_dissimilarity"]
    # On clustered moves it is the feedback, not the exclusion of shown
    # segments alone, that narrows the pages: the unmarked control stays varied.
    control = [e["mean_dissimilarity_no_feedback"] for e in out["searches"]]
    assert control[0] == curve[0]
    assert curve[3] < control[3] - 0.1
    again = simulate_figure4(lib, song_bars, sessions=24, searches=6, seed=1)
    assert again == out  # seeded: reproducible


# ---------------------------------------------------------------- real Library
def _canonical_move(kind, seconds=8.0, fps=30.0, bpm=120.0, phase=0.0):
    from engine.motion.skeleton import CANONICAL, J, Motion

    n = int(seconds * fps)
    t = np.arange(n) / fps
    w = 2 * np.pi * bpm / 60.0 / 2  # one cycle every two beats
    rot = np.zeros((n, CANONICAL.n_joints, 4))
    rot[..., 3] = 1.0

    def put(joint, axis, angle):
        rot[:, J[joint]] = Rotation.from_rotvec(np.outer(angle, axis)).as_quat()

    if kind == 0:
        put("LeftArm", [0, 0, 1], -1.0 + 0.7 * np.sin(w * t + phase))
        put("RightArm", [0, 0, 1], 1.0 - 0.7 * np.sin(w * t + phase))
    elif kind == 1:
        put("LeftUpLeg", [1, 0, 0], -0.7 * np.clip(np.sin(w * t + phase), 0, None))
        put("RightUpLeg", [1, 0, 0], -0.7 * np.clip(-np.sin(w * t + phase), 0, None))
        put("LeftLeg", [1, 0, 0], 0.9 * np.clip(np.sin(w * t + phase), 0, None))
    else:
        put("Spine", [0, 1, 0], 0.5 * np.sin(w * t + phase))
        put("LeftForeArm", [0, 1, 0], 0.8 * (1 + np.sin(2 * w * t)))
        put("RightArm", [1, 0, 0], -0.6 * np.sin(w * t))
    root = np.zeros((n, 3))
    root[:, 1] = 0.95 + 0.03 * np.sin(2 * w * t)
    return Motion(CANONICAL, root, rot, fps)


@pytest.fixture(scope="module")
def small_real_library(tmp_path_factory):
    from engine.library.store import Library

    lib = Library.open(tmp_path_factory.mktemp("lib") / "lib.sqlite")
    for i, (kind, phase) in enumerate([(0, 0.0), (1, 0.0), (2, 0.0), (0, 1.3), (1, 2.0), (2, 0.7)]):
        lib.add_take(_canonical_move(kind, phase=phase), f"/generated/move{i}.bvh", bpm=120.0, first_beat=0.0)
    yield lib
    lib.close()


def test_session_on_a_real_library(small_real_library):
    lib = small_real_library
    assert len(lib) >= 24
    s = SearchSession(lib, 0.5)
    pages = [s.first_page()]
    for _ in range(3):
        pages.append(s.search(good=[pages[-1][0]]))
    flat = [i for p in pages for i in p]
    assert len(flat) == len(set(flat)) and set(flat) <= {int(i) for i in lib.ids}
    # a shown move's mirror twin counts as seen: never on a later page either
    twin_of = {int(seg.id): seg.mirror_of for seg in (lib.segment(i) for i in flat) if seg.mirror_of is not None}
    assert not any(t in flat for t in twin_of.values())
    classes = len({min(int(i), int(lib.segment(i).mirror_of or i)) for i in lib.ids})
    assert len(flat) == min(24, classes)
    for page in pages:
        segs = [lib.segment(i) for i in page]
        for a in segs:
            assert not any(a.mirror_of == b.id or b.mirror_of == a.id for b in segs)
    restored = SearchSession.from_json(json.loads(json.dumps(s.to_json())), lib)
    mark = next(p for p in reversed(pages) if p)[0]
    assert restored.search(good=[mark]) == s.search(good=[mark])


# ------------------------------------------------------------- the CLI command
@pytest.fixture(scope="module")
def click_song(tmp_path_factory):
    """12 s of clicks at 120 BPM, louder every other two bars."""
    import soundfile as sf

    sr = 22050
    x = np.zeros(12 * sr)
    n = int(0.05 * sr)
    click = np.sin(2 * np.pi * 1000 * np.arange(n) / sr) * np.exp(-np.arange(n) / (0.01 * sr))
    for i, t in enumerate(np.arange(0.5, 12.0, 0.5)):
        s = int(t * sr)
        x[s:s + n] += (0.3 + 0.7 * (i // 8 % 2)) * click
    path = tmp_path_factory.mktemp("song") / "clicks.wav"
    sf.write(path, x.astype(np.float32), sr)
    return path


def _figure4_cli(argv):
    import argparse

    from engine.cli import figure4

    parser = argparse.ArgumentParser()
    figure4.register(parser.add_subparsers())
    args = parser.parse_args(["figure4"] + [str(a) for a in argv])
    return args.func(args)


def test_figure4_command_prints_one_json_object(small_real_library, click_song, capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("FURITSUKE_CACHE", str(tmp_path / "cache"))
    db = small_real_library.path
    rc = _figure4_cli(["--db", db, "--song", click_song, "--sessions", 5, "--searches", 3, "--seed", 2, "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert [e["k"] for e in out["searches"]] == [0, 1, 2, 3]
    assert all(0.0 <= e["mean_dissimilarity"] <= 1.0 for e in out["searches"])
    assert out["settings"]["sessions"] == 5 and out["settings"]["song"] == str(click_song)
    assert out["settings"]["library_segments"] == len(small_real_library)


def test_figure4_command_plot(small_real_library, click_song, capsys, tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    monkeypatch.setenv("FURITSUKE_CACHE", str(tmp_path / "cache"))
    fig = tmp_path / "fig4.png"
    rc = _figure4_cli(["--db", small_real_library.path, "--song", click_song, "--sessions", 2, "--searches", 2,
                       "--plot", fig])
    assert rc == 0
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "mean D" in capsys.readouterr().out


def test_figure4_command_without_matplotlib(small_real_library, click_song, capsys, tmp_path, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import fails as if not installed
    rc = _figure4_cli(["--db", small_real_library.path, "--song", click_song, "--plot", tmp_path / "no.png"])
    assert rc == 1
    assert "needs matplotlib" in capsys.readouterr().err
    assert not (tmp_path / "no.png").exists()


def test_figure4_command_missing_library(click_song, tmp_path):
    with pytest.raises(InputError, match="no such library file"):
        _figure4_cli(["--db", tmp_path / "absent.sqlite", "--song", click_song])


def test_empty_library_gives_empty_pages():
    lib = synthetic_library(0, seed=12)
    s = SearchSession(lib, 0.5)
    assert s.first_page() == [] and s.search() == []
    with pytest.raises(KeyError):
        s.search(good=[1])


@pytest.mark.realdata
def test_figure4_on_the_real_motions(motions_dir, tmp_path):
    """On the real mocap the page diversity falls over the first searches."""
    from engine.library.store import Library

    with Library.open(tmp_path / "real.sqlite") as lib:
        lib.import_paths([motions_dir])
        if len(lib) < 60:
            pytest.skip(f"only {len(lib)} segments imported from {motions_dir}")
        bars = np.linspace(0.0, 1.0, 32)
        out = simulate_figure4(lib, bars, sessions=60, searches=4, seed=3)
    curve = [e["mean_dissimilarity"] for e in out["searches"]]
    assert curve[3] < curve[0]


_kernel = pytest.mark.skipif(not simmod.moves_kernel.available(), reason="numba cannot compile the moves kernel here")


@_kernel
@pytest.mark.parametrize("R", [1, 6, 7, 13])
def test_compiled_moves_kernel_gives_the_numpy_numbers(R):
    """The kernel large libraries use (engine.search.kernel) against the numpy
    path, on moves near each other and far apart, for fewer and more queries
    than its group of six."""
    lib = synthetic_library(500, seed=R, clusters=8)
    T = lib.features.traj
    Q = T[np.random.default_rng(R).choice(len(T), R, replace=False)]
    got = simmod.moves_kernel.log_sims(T, Q, simmod.MOVES_SIGMA, simmod.KERNEL_TRIG)
    assert got.shape == (500, R)
    np.testing.assert_allclose(np.exp(got), simmod._moves_numpy(T, Q), atol=2e-6)
    assert np.all(got.max(axis=0) > -1e-5)  # each query against itself: Sim 1
    half = simmod.moves_kernel.log_sims(T[:R * 5], None, simmod.MOVES_SIGMA, simmod.KERNEL_TRIG, symmetric=True)  # a sample against itself
    np.testing.assert_allclose(np.exp(half), simmod._moves_numpy(T[:R * 5], T[:R * 5]), atol=2e-6)
    np.testing.assert_array_equal(half, half.T)


@_kernel
@pytest.mark.parametrize("measure,focus", [("moves", "quick"), ("moves", "paper")])
def test_every_press_equals_brute_force_through_the_compiled_kernel(measure, focus, monkeypatch):
    """The brute-force comparison above with every "moves" Sim of the session
    computed by the compiled kernel (as on a library of KERNEL_ROWS or more)."""
    monkeypatch.setattr(simmod, "KERNEL_ROWS", 0)
    every_press_against_brute_force(200, measure, focus)
    every_press_against_brute_force(200, measure, focus, prepared=monkeypatch)


@pytest.mark.parametrize("focus", ["quick", "paper"])
def test_a_first_page_never_waits_for_the_compiled_kernel(focus, monkeypatch):
    """On a library that uses the kernel, a session's first page is made
    without it (its first compile would hold the page up for seconds); the
    first press does use it."""
    monkeypatch.setattr(simmod, "KERNEL_ROWS", 0)
    monkeypatch.setattr(simmod.moves_kernel, "warm", lambda: None)

    def refuse():
        raise AssertionError("asked for the compiled kernel")

    monkeypatch.setattr(simmod.moves_kernel, "available", refuse)
    lib = synthetic_library(300, seed=3, clusters=5, twins=True)  # more than the guided sample and the lazy start
    s = SearchSession(lib, 0.4, measure="moves", focus=focus)
    assert len(s.first_page()) == 6
    with pytest.raises(AssertionError, match="compiled kernel"):
        s.search(good=[s.page[0]])


def test_warming_the_kernel_does_not_wait_for_a_compile_under_way(monkeypatch):
    """A second session's warm() while the first one's compile holds the
    kernel's lock returns at once (it used to wait for the whole compile)."""
    import threading

    mk = simmod.moves_kernel
    monkeypatch.setattr(mk, "_warming", None)
    monkeypatch.setattr(mk, "_kernel", None)
    monkeypatch.setattr(mk, "_get", lambda: None)
    with mk._lock:  # as while another thread compiles
        caller = threading.Thread(target=lambda: (mk.warm(), mk.warm()))
        caller.start()
        caller.join(timeout=30)
        assert not caller.is_alive()
    assert mk._warming is not None


# ------------------------------------------------------------ prepare_search
def _vectors(s):
    return list(s.running_vectors().values())


def _assert_same_state(a, b):
    assert (a.page, a.good, a.bad, a.shown) == (b.page, b.good, b.bad, b.shown)
    for x, y in zip(_vectors(a), _vectors(b)):
        np.testing.assert_array_equal(x, y)  # bit for bit


@pytest.mark.parametrize("kernel", [False, True])
@pytest.mark.parametrize("measure,focus", [("moves", "quick"), ("moves", "paper"), ("eros", "paper"),
                                           ("eros", "gentle")])
def test_a_prepared_press_is_bit_identical_to_a_cold_one(measure, focus, kernel, monkeypatch):
    """Two sessions pressed alike, one always after prepare_search: the same
    pages and bit-identical running vectors after every press, marks on and off
    the page, unmarks and Not like this included."""
    if kernel:
        if not simmod.moves_kernel.available():
            pytest.skip("numba cannot compile the moves kernel here")
        monkeypatch.setattr(simmod, "KERNEL_ROWS", 0)
    lib = synthetic_library(300, seed=41, clusters=6, twins=True)
    cold = SearchSession(lib, 0.6, measure=measure, focus=focus)
    warm = SearchSession(lib, 0.6, measure=measure, focus=focus)
    cold.first_page(), warm.first_page()
    elsewhere = int(lib.ids[-1])
    presses = [dict(good=[0]), dict(good=[1], bad=[2]), dict(good=[elsewhere], unmark=["first good"]),
               dict(unbad=["all bad"], bad=[3]), dict(), dict(good=[4, 5])]
    for press in presses:
        args = {}
        for k, v in press.items():
            if v == ["first good"]:
                args[k] = cold.good[:1]
            elif v == ["all bad"]:
                args[k] = list(cold.bad)
            else:
                args[k] = [cold.page[i] if i < 6 else i for i in v if i >= 6 or i < len(cold.page)]
        assert warm.prepare_search()
        cold.search(**args)
        warm.search(**args)
        _assert_same_state(cold, warm)


def _slow_similarity_rows(monkeypatch, gate_thread_name, *, fail=False):
    """``search.similarity_rows`` that, on the thread named ``gate_thread_name``,
    says it started and then waits for ``release`` (and raises if ``fail``);
    every call is recorded as ``(thread name, rows)``."""
    import threading
    from engine.search import session as search

    real = search.similarity_rows
    started, release, calls = threading.Event(), threading.Event(), []

    def rows_sims(feats, rows, *a, **k):
        name = threading.current_thread().name
        calls.append((name, [int(r) for r in rows]))
        if name == gate_thread_name:
            started.set()
            assert release.wait(30)
            if fail:
                raise RuntimeError("the prepare thread failed")
        return real(feats, rows, *a, **k)

    monkeypatch.setattr(search, "similarity_rows", rows_sims)
    return started, release, calls


@pytest.mark.parametrize("fail", [False, True])
def test_a_press_during_prepare_waits_for_it_and_never_sees_half_a_result(fail, monkeypatch):
    """prepare_search on a worker, held half-way; a press on another thread
    waits for it (it does not compute the page again, nor read the unfinished
    array), then gives exactly the cold press's page. If the preparation fails,
    the press computes the columns itself."""
    import threading
    import time

    lib = synthetic_library(300, seed=42, clusters=6, twins=True)
    cold = SearchSession(lib, 0.5)
    s = SearchSession(lib, 0.5)
    cold.first_page(), s.first_page()
    mark = [s.page[2]]
    cold.search(good=mark)
    started, release, calls = _slow_similarity_rows(monkeypatch, "prepare", fail=fail)
    errors = []

    def prepare():
        try:
            s.prepare_search()
        except RuntimeError as err:
            errors.append(err)

    worker = threading.Thread(target=prepare, name="prepare")
    worker.start()
    assert started.wait(30)
    presser = threading.Thread(target=lambda: s.search(good=mark), name="press")
    presser.start()
    try:
        time.sleep(0.3)
        assert presser.is_alive()  # waiting for the prepared columns
    finally:
        release.set()
    worker.join(30), presser.join(30)
    assert not worker.is_alive() and not presser.is_alive()
    page_rows = [int(r) for r in s.rows_of(s.pages[-2])]
    by_press = [rows for name, rows in calls if name == "press"]
    assert (page_rows in by_press) == fail  # computed by the press only when the preparation failed
    assert bool(errors) == fail
    _assert_same_state(cold, s)


def test_prepared_columns_never_serve_another_page_or_library():
    """What could make prepared columns wrong: an undo (the state before the
    last press restored from JSON), a redo, a session restored on another
    library with the same ids, another page prepared meanwhile. Each press
    equals the same press made cold, and the columns are used exactly when
    they are the page's."""
    lib = synthetic_library(300, seed=43, clusters=6, twins=True)
    other = synthetic_library(300, seed=44, clusters=6, twins=True)
    other.ids = lib.ids  # the same ids and states fit it; its features differ
    slot = PreparedColumns()  # shared by every session here, as SearchPages shares one
    s = SearchSession(lib, 0.4, columns=slot)
    s.first_page()
    s.search(good=[s.page[1]])
    before = s.to_json()  # the page an undo goes back to
    s.search(good=[s.page[0]])
    after = s.to_json()

    def press(state, library=lib):
        """The press with the page's 4th move marked, on ``state`` restored."""
        c = SearchSession.from_json(state, library, columns=slot)
        c.search(good=[c.page[3]])
        return c

    slot.clear()
    cold = {"before": press(before), "after": press(after), "other": press(after, other)}
    assert slot.holding == 0
    assert s.prepare_search()  # the page of ``after``
    _assert_same_state(press(before), cold["before"])  # undo: another page
    assert slot.holding > 0  # not used, left for its page
    _assert_same_state(press(after, other), cold["other"])  # the same rows on another library
    assert slot.holding > 0
    _assert_same_state(press(after), cold["after"])  # redo: its own page's columns
    assert slot.holding == 0  # used, then dropped
    # Another page prepared meanwhile takes the slot: one page's columns at most.
    a = SearchSession.from_json(after, lib, columns=slot)
    b = SearchSession.from_json(before, lib, columns=slot)
    assert a.prepare_search() and b.prepare_search()
    assert slot.holding == 300 * 6 * 4
    a_next = a.copy()  # live, as the editor presses (a replay of ``after`` folds b's page on its way)
    a_next.search(good=[a_next.page[3]])
    _assert_same_state(a_next, cold["after"])
    assert slot.holding == 300 * 6 * 4  # still b's
    _assert_same_state(press(before), cold["before"])
    assert slot.holding == 0
    # A session with a slot of its own neither uses nor takes the shared one's columns.
    assert a.prepare_search()
    alone = SearchSession.from_json(after, lib)
    alone.search(good=[alone.page[3]])
    _assert_same_state(alone, cold["after"])
    assert slot.holding == 300 * 6 * 4 and alone.columns.holding == 0


def test_a_prepare_overtaken_by_another_page_does_not_leave_its_columns(monkeypatch):
    """prepare_search of page A held half-way while page B is prepared: A's
    result, when it comes, is thrown away (B's stays), and A's press computes
    its columns and equals the cold press."""
    import threading

    lib = synthetic_library(300, seed=45, clusters=6, twins=True)
    slot = PreparedColumns()
    a, b = SearchSession(lib, 0.3, columns=slot), SearchSession(lib, 0.8, columns=slot)
    a.first_page(), b.first_page()
    cold = SearchSession.from_json(a.to_json(), lib)
    started, release, _ = _slow_similarity_rows(monkeypatch, "prepare A")
    worker = threading.Thread(target=a.prepare_search, name="prepare A")
    worker.start()
    assert started.wait(30)
    assert b.prepare_search()
    release.set()
    worker.join(30)
    assert slot.holding == 300 * 6 * 4  # B's columns, not A's
    b_cold = SearchSession.from_json(b.to_json(), lib)  # a slot of its own: cold
    b.search(good=[b.page[0]]), b_cold.search(good=[b_cold.page[0]])
    assert slot.holding == 0  # B's press took its own columns
    _assert_same_state(b, b_cold)
    a.search(good=[a.page[0]]), cold.search(good=[cold.page[0]])
    _assert_same_state(a, cold)
