"""``experiment style`` (engine.experiments.style): categories named by the takes' files,
the simulated creator who wants one, and its figures on a library whose answer is known."""
from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from engine.experiments.style import (
    ARMS,
    Category,
    creator_pages,
    default_categories,
    pattern_category,
    run_style,
    score_pages,
)
from engine.library.store import Library
from test_motion_beats import periodic_motion


def two_styles(n=240, share=0.25, seed=0, dim=48):
    """"moves" features in two styles: the majority over 10 moves, the minority
    (``share``) over 3 moves far from them, and quieter than most of the majority."""
    rng = np.random.default_rng(seed)
    m = int(round(n * share))
    major, minor = rng.normal(size=(10, dim)), rng.normal(size=(3, dim)) + 1.5 * rng.normal(size=dim)
    traj = np.concatenate([major[rng.integers(10, size=n - m)] + 0.5 * rng.normal(size=(n - m, dim)),
                           minor[rng.integers(3, size=m)] + 0.5 * rng.normal(size=(m, dim))]).astype(np.float32)
    traj /= np.linalg.norm(traj, axis=1, keepdims=True)
    loud = np.concatenate([rng.random(n - m) * 0.6 + 0.4, rng.random(m) * 0.5])
    feats = SimpleNamespace(traj=traj, intensity_norm=(np.argsort(np.argsort(loud)) / (n - 1)),
                            mirror_row=np.full(n, -1, np.int64), eig_vecs=np.zeros((n, 1, 1), np.float32),
                            eig_vals=np.zeros((n, 1), np.float32))
    return SimpleNamespace(ids=np.arange(1, n + 1, dtype=np.int64), features=feats), np.arange(n) >= n - m


def test_score_pages_counts_the_first_hit_and_the_pages_after_it():
    wanted = np.array([False] * 6 + [True] * 6)
    never = [[0, 1], [2, 3]] * 5
    late = [[0, 1], [2, 3], [6, 0], [7, 8], [1, 2], [3, 4], [9, 10], [11, 5], [0, 1]]
    got = score_pages(wanted, [never, late], seen_pages=6, after=3)
    # seen in one of two; after page 2, pages 3-5 hold 2 wanted moves (7, 8) in 6; of the 6 wanted, 5 were
    # left unshown for those 6 places
    assert got == {"seen_at_5": 0.5, "precision_after_seen": round(2 / 6, 4), "precision_cap": round(5 / 6, 4)}
    assert score_pages(wanted, [never])["precision_after_seen"] is None
    # Mirror twins count as shown: wanted 6-11 are three moves and their twins; page 2 showed 6
    # (and so 7), so two moves are left for the 6 places after it.
    twin = np.array([-1] * 6 + [7, 6, 9, 8, 11, 10])
    assert score_pages(wanted, [late], seen_pages=6, after=3, twin=twin)["precision_cap"] == round(2 / 6, 4)


def test_the_creator_marks_at_most_three_and_random_pages_are_unseen_moves():
    lib, minor = two_styles()
    pages = creator_pages(lib, minor, 0.5, "search", 5)
    assert len(pages) == 5 and all(len(p) == 6 for p in pages)
    flat = [r for p in pages for r in p]
    assert len(set(flat)) == len(flat)  # never the same move twice
    rnd = creator_pages(lib, minor, 0.5, "random", 5, rng=np.random.default_rng(0))
    flat = [r for p in rnd for r in p]
    assert len(set(flat)) == len(flat)


def test_on_a_library_of_two_known_styles_the_marks_find_and_keep_the_minority():
    """The minority is a quarter of the library and sits apart: the creator sees it
    within six pages, and once they mark it the pages stay on it, well above the
    share random pages give."""
    lib, minor = two_styles()
    out = run_style(lib, [Category("minor", "pattern", minor)], sessions=30, seed=1)
    json.dumps(out)
    row = out["categories"][0]
    assert set(row["arms"]) == set(ARMS) and row["share"] == 0.25
    rnd, search = row["arms"]["random"], row["arms"]["search"]
    assert search["seen_at_5"] >= 0.9 and rnd["seen_at_5"] >= 0.9
    assert abs(rnd["precision_after_seen"] - 0.25) < 0.1
    assert search["precision_after_seen"] >= 0.8  # 0.69 before several marks weighed more (guided.marks_weight)
    assert out["summary"]["search"]["seen_at_5_min"] == search["seen_at_5"]
    assert row["neighbours_in_category"] > 0.9  # the two styles are apart under Sim too


@pytest.fixture(scope="module")
def folder_lib(tmp_path_factory):
    path = tmp_path_factory.mktemp("style") / "lib.sqlite"
    with Library.open(path) as lib:
        for i, (name, bpm) in enumerate((("salsa/60_01.bvh", 100.0), ("salsa/61_01.bvh", 110.0),
                                         ("pop/dancer1.bvh", 120.0))):
            lib.add_take(periodic_motion(bpm, seconds=20.0, seed=i), name, bpm=bpm)
    return path


def test_categories_are_named_by_the_files(folder_lib):
    with Library.open(folder_lib) as lib:
        take_of = np.array([s.take_id for s in lib.segments])
        by_name = {t.path: t.id for t in lib.takes}
        cats = {c.name: c for c in default_categories(lib)}
        assert {"salsa/", "60_01", "61_01"} <= set(cats)  # a folder, and each take its own routine
        assert "pop/" not in cats or "dancer1" not in cats  # one folder that is one routine: one category
        np.testing.assert_array_equal(cats["salsa/"].rows, np.isin(take_of, [by_name["salsa/60_01.bvh"],
                                                                            by_name["salsa/61_01.bvh"]]))
        c = pattern_category(lib, "*/6?_01*")
        np.testing.assert_array_equal(c.rows, cats["salsa/"].rows)
        assert pattern_category(lib, "dancer1.bvh").rows.sum() == (take_of == by_name["pop/dancer1.bvh"]).sum()
        assert not pattern_category(lib, "nothing*").rows.any()


def test_style_command_prints_one_json_object_and_a_table(folder_lib, capsys):
    from engine.cli import main

    assert main(["experiment", "style", "--db", str(folder_lib), "--category", "salsa/*", "--sessions", "3",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [c["name"] for c in out["categories"]] == ["salsa/*"] and out["settings"]["sessions"] == 3
    assert main(["experiment", "style", "--db", str(folder_lib), "--category", "pop/*", "--sessions", "2"]) == 0
    text = capsys.readouterr().out
    assert "seen@5" in text and "pop/*" in text and "lowest" in text


def test_the_generated_routine_is_added_to_a_copy_only(folder_lib, capsys):
    from engine.cli import main

    with Library.open(folder_lib) as lib:
        before = len(lib)
    assert main(["experiment", "style", "--db", str(folder_lib), "--generated-routine", "--category",
                 "*/generated_routine/*", "--sessions", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["categories"][0]["segments"] > 0 and out["settings"]["library_segments"] > before
    with Library.open(folder_lib) as lib:
        assert len(lib) == before


def test_the_generated_routine_is_one_routine_of_its_own_style(tmp_path):
    from engine.demo.routine import FOLDER, add_routine
    from engine.search.filters import routines

    with Library.open(tmp_path / "lib.sqlite") as lib:
        other = lib.add_take(periodic_motion(100.0, seconds=20.0), "elsewhere/solo.bvh", bpm=100.0).id
        ids = add_routine(lib, tmp_path / FOLDER)
        assert len(ids) == 3 and routines(lib) == [(other,), tuple(ids)]  # found danced together: one routine
        cats = default_categories(lib, min_share=0.0)
        assert [c.name for c in cats] == ["solo", "dancer1+dancer2+dancer3"]  # each folder: the same category
