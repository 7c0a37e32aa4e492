"""``experiment taste`` (engine.experiments.taste): the simulated creator's eye and the three arms."""
from __future__ import annotations

import json

import numpy as np
import pytest

from engine.experiments.taste import ARMS, Eye, eye_distance, run_taste
from engine.library.store import Library
from test_motion_beats import periodic_motion


@pytest.fixture(scope="module")
def small_lib(tmp_path_factory):
    path = tmp_path_factory.mktemp("taste") / "lib.sqlite"
    with Library.open(path) as lib:
        for i, bpm in enumerate((100.0, 120.0, 90.0)):
            lib.add_take(periodic_motion(bpm, seconds=14.0, seed=i), f"take{i}-mb.bvh")
        lib.add_take(periodic_motion(100.0, seconds=14.0, seed=0), "take0-daz.bvh")  # a twin export
    return path


def test_eye_distance_is_a_symmetric_shift_tolerant_distance():
    rng = np.random.default_rng(0)
    traj = rng.normal(size=(5, 32, 9, 3))
    traj[1] = np.roll(traj[0], 2, axis=0)  # the same move two samples later
    d = eye_distance(traj)
    np.testing.assert_allclose(d, d.T)
    assert np.all(np.diag(d) == 0)
    assert d[0, 1] < 0.5 * np.median(d[0, 2:])


def test_arms_report_monotone_success_and_twins_count(small_lib):
    with Library.open(small_lib) as lib:
        eye = Eye(lib)
        twins = sum(1 for t in eye.twins if t)
        assert twins >= 2  # take0-mb and take0-daz segments are each other's known twins
        out = run_taste(lib, sessions=12, searches=3, seed=2, eye=eye)
    json.dumps(out)
    assert set(out["arms"]) == set(ARMS)
    for a in out["arms"].values():
        s = a["success_at"]
        assert len(s) == 4 and all(0.0 <= v <= 1.0 for v in s)
        assert all(x <= y for x, y in zip(s, s[1:]))  # success by search k can only grow


def test_two_halves_of_the_targets_split_one_run(small_lib):
    """``targets_from``: the sessions whose target is in the mask, of the same draws;
    two complementary masks together give the whole run's success counts."""
    with Library.open(small_lib) as lib:
        eye = Eye(lib)
        kw = dict(sessions=16, searches=2, seed=1, eye=eye, upper_body=False)
        whole = run_taste(lib, **kw)
        half = np.asarray(lib.features.take) % 2 == 0
        a, b = run_taste(lib, targets_from=half, **kw), run_taste(lib, targets_from=~half, **kw)
        with pytest.raises(ValueError):
            run_taste(lib, targets_from=np.zeros(len(half), bool), **kw)
    na, nb = a["settings"]["sessions"], b["settings"]["sessions"]
    assert na + nb == 16 and na and nb
    for arm in ARMS:
        got = np.array(a["arms"][arm]["success_at"]) * na + np.array(b["arms"][arm]["success_at"]) * nb
        np.testing.assert_allclose(got, np.array(whole["arms"][arm]["success_at"]) * 16, atol=1e-3)


def test_taste_command_prints_one_json_object(small_lib, capsys):
    from engine.cli import main

    assert main(["experiment", "taste", "--db", str(small_lib), "--sessions", "4", "--searches", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["settings"]["measure"] == "moves" and out["settings"]["focus"] == "quick"


@pytest.mark.realdata
def test_marks_find_the_move_on_the_real_library(motions_dir, tmp_path):
    """Issue 12's target, on every take of the shared data: with the default
    settings the simulated creators (whose eye is not ``Sim``) find their move
    within five searches at least 85% of the time, 0.25 above both Search
    without marks and random pages, with a median of at most 2 searches."""
    with Library.open(tmp_path / "real.sqlite") as lib:
        lib.import_paths(sorted(motions_dir.rglob("*.bvh")))
        assert len(lib.ids) > 300
        out = run_taste(lib, sessions=100, searches=5, seed=0)
    arms = {arm: out["arms"][arm]["success_at"][-1] for arm in ARMS}
    assert arms["marks"] >= 0.85, arms
    assert arms["marks"] >= max(arms["no_marks"], arms["random"]) + 0.25, arms
    assert out["arms"]["marks"]["median_searches"] <= 2
    # ≈ on the nearest candidate ranks as a Search with that one mark does (issue 27 item 4): well above
    # random pages and above no marks. Record 032's later unmarked pages (every take reached) lifted
    # Search without marks here from 0.45 to 0.51-0.54 at five searches, ≈'s own figures unchanged
    # (0.74-0.78), so its lead over no marks is 0.20-0.27 where it was 0.33.
    assert arms["more_like"] >= arms["random"] + 0.25 and arms["more_like"] >= arms["no_marks"] + 0.15, arms
