"""Project schema 4 without Qt (issue 26, item 1): the dancers and the group in the file.

Every older project opens as one dancer (the migration ``_v3_to_v4``); a
schema-4 project keeps 1 to 6 dancers, each read through ``dancer_document``;
the group settings' dancer indices follow a dancer added, removed or moved.
The damaged-file cases are in tests/data/bad/project (tests/test_robust_project.py).
"""
from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest

from engine import project as project_file
from engine import project_group
from engine.errors import InputError

from test_compose import cli_env, click_song, library  # noqa: F401 (fixtures)

HERE = Path(__file__).resolve().parent
PROJECTS = HERE / "data" / "projects"
BARS = [{"segment": 3, "locked": True, "origin": "user"}, {"segment": None, "locked": False, "origin": None},
        {"segment": 20, "locked": False, "origin": "generated"}]
SESSION = {"session": {"format": "furitsuke-search-session", "schema_version": 2, "page": [4, 5]},
           "page": [4, 5], "marks": [4], "bad": [5]}
DANCE = {"generated": True, "assignments": [3, 7, 20], "fps": 30}


def _old(version: int) -> dict:
    """A project as version ``version`` wrote it (one body's bars at the top level)."""
    d = {"format": "furitsuke-project", "schema_version": version, "song": None, "library": None,
         "grid": {"bpm": None, "first_downbeat": None}, "settings": {"fps": 30}}
    if version == 1:
        d.update(assignments=[3, None, 20], locked=[True, False, False], origins=["user", None, "generated"])
    else:
        d.update(bars=BARS, dance=DANCE)
        d["sessions"] = {"1": dict(SESSION) if version == 3 else {k: v for k, v in SESSION.items() if k != "bad"}}
    return d


@pytest.mark.parametrize("version", [1, 2, 3])
def test_every_older_schema_opens_as_one_dancer(version):
    d = project_file.parse_document(_old(version))
    assert d["schema_version"] == project_file.SCHEMA_VERSION == 4
    assert not {"bars", "sessions", "dance"} & set(d)  # schema 4 keeps none at the top level
    (one,) = d["dancers"]
    assert one["name"] == "Dancer 1" and one["colour"] == project_file.DANCER_COLOURS[0]
    assert one["bars"] == BARS
    assert d["group"] == {"modes": [], "formations": [], "contacts": [], "hold_on_spot": False,
                          "stage_channel": "all_parents"}
    if version > 1:
        assert one["dance"] == {"generated": True, "assignments": [3, 7, 20], "fps": 30.0}
        assert one["sessions"]["1"]["marks"] == [4] and one["sessions"]["1"]["bad"] == ([5] if version == 3 else [])
    view = project_file.dancer_document(d, 0)
    assert view["bars"] == one["bars"] and view["sessions"] == one["sessions"] and view["grid"] == d["grid"]
    assert project_file.validate(d) == d  # what passed is exactly the shape the model reads


def test_the_version_1_fixture_file_opens_as_one_dancer():
    d = project_file.read_project(PROJECTS / "v1_demo.furitsuke")
    assert [x["name"] for x in d["dancers"]] == ["Dancer 1"]
    assert [b["segment"] for b in d["dancers"][0]["bars"]][:4] == [3, 3, None, 17]
    assert project_file._MIGRATIONS[3] is project_file._v3_to_v4


def _group_doc(n=3) -> dict:
    d = project_file.parse_document(_old(3))
    base = d["dancers"][0]
    d["dancers"] = [dict(copy.deepcopy(base), name=f"D{i}", colour=project_file.DANCER_COLOURS[i]) for i in range(n)]
    d["dancers"][2]["bars"] = [{"segment": 9, "locked": True, "origin": "user"}] * 3
    d["group"] = {"modes": [{"first": 0, "last": 2, "mode": "mirror", "dancers": [0, 2], "leader": 2,
                             "mirrored": [0]}],
                  "formations": [{"bar": 1, "spots": [[-1, 0, 0], [0, 1, 10], [1, 0, 0]], "travel_counts": 4}],
                  "contacts": [[2, 1]], "stage_channel": "center"}
    return project_file.validate(d)


def test_a_group_project_keeps_each_dancer_and_its_group_settings():
    d = _group_doc()
    assert [x["name"] for x in d["dancers"]] == ["D0", "D1", "D2"]
    assert d["group"]["contacts"] == [[1, 2]] and d["group"]["stage_channel"] == "center"
    assert d["group"]["modes"][0]["canon_counts"] == 1  # defaults filled in
    assert project_file.dancer_document(d, 2)["bars"][0]["segment"] == 9
    with pytest.raises(IndexError):
        project_file.dancer_document(d, 3)
    # every dancer's moves are named, with the dancer
    where = dict((w, m) for w, m in project_file.segment_ids(d) if m == 9)
    assert set(where) == {"D2: bar 1", "D2: bar 2", "D2: bar 3"}
    assert json.loads(json.dumps(d)) == d


def test_unknown_moves_are_emptied_in_every_dancer():
    d = _group_doc()
    kept, n = project_file.without_unknown_moves(d, [3, 4, 5, 7, 20])
    assert n == 3 and kept["dancers"][2]["bars"] == [{"segment": None, "locked": False, "origin": None}] * 3
    assert kept["dancers"][0]["bars"] == d["dancers"][0]["bars"] and d["dancers"][2]["bars"][0]["segment"] == 9
    with pytest.raises(InputError, match="D2: bar 1 uses move 9"):
        project_file.check_segment_ids(d, [3, 4, 5, 7, 20])


def test_the_group_s_indices_follow_a_dancer_removed_added_or_moved():
    g = _group_doc()["group"]
    gone = project_group.group_without_dancer(g, 2)  # the mirror's leader goes: its first dancer leads
    assert gone["modes"] == [dict(g["modes"][0], dancers=[0], leader=0, mirrored=[0])]
    assert gone["formations"][0]["spots"] == [[-1.0, 0.0, 0.0], [0.0, 1.0, 10.0]] and gone["contacts"] == []
    assert project_group.group_without_dancer(project_group.group_without_dancer(g, 2), 0)["modes"] == []
    added = project_group.group_with_dancer(g, 1)
    assert added["modes"][0]["dancers"] == [0, 3] and added["contacts"] == [[2, 3]]
    assert added["formations"][0]["spots"][1] == [2.0, 0.0, 0.0]  # right of the rightmost spot
    assert project_group.group_without_dancer(added, 1) == g
    moved = project_group.group_reordered(g, [2, 0, 1])  # D2 first
    assert moved["modes"][0]["dancers"] == [1, 0] and moved["modes"][0]["leader"] == 0
    assert moved["modes"][0]["mirrored"] == [1] and moved["contacts"] == [[0, 2]]
    assert moved["formations"][0]["spots"][0] == [1.0, 0.0, 0.0]
    assert project_group.group_reordered(moved, [1, 2, 0]) == g
    # every result is a valid group of its dancer count
    for h, n in ((gone, 2), (added, 4), (moved, 3)):
        assert project_group.check_group(h, n, 3) == h


def test_a_named_dancer_is_found_and_an_unknown_one_refused():
    d = _group_doc()
    assert project_file.dancer_index(d, "D1") == 1 and project_file.dancer_index(d, 2) == 2
    with pytest.raises(InputError, match="no dancer \"Ann\" \\(it has D0, D1, D2\\)"):
        project_file.dancer_index(d, "Ann", "p.furitsuke")


def test_load_dance_rebuilds_the_dancer_asked_for(library, click_song, cli_env, tmp_path):  # noqa: F811
    from engine.dance.compose import generate
    from engine.music.song import Song

    song = Song.load(click_song)
    first = [int(s) for s in generate(library, song, {}, fps=30).assignments]
    second = [int(s) for s in generate(library, song, {}, fps=30, avoid=dict(enumerate([[s] for s in first])))
              .assignments]
    assert all(a != b for a, b in zip(first, second))  # avoided: another move in every bar
    d = {"format": "furitsuke-project", "schema_version": 4, "song": {"path": str(click_song)},
         "library": {"path": str(library.path)},
         "dancers": [{"name": n, "colour": "#112233", "dance": {"generated": True, "assignments": a, "fps": 30}}
                     for n, a in (("Lead", first), ("Second", second))]}
    path = tmp_path / "group.furitsuke"
    path.write_text(json.dumps(d))
    assert list(project_file.load_dance(path).assignments) == first
    assert list(project_file.load_dance(path, dancer="Second").assignments) == second
    assert list(project_file.load_dance(path, dancer=1).assignments) == second
    with pytest.raises(InputError, match="no dancer"):
        project_file.load_dance(path, dancer="Third")


def test_a_move_avoided_in_every_way_is_allowed_again(library, click_song, cli_env):  # noqa: F811
    """``avoid`` is a wish: with every move of a bar avoided, the plan still fills it."""
    from engine.dance.compose import plan
    from engine.music.song import Song

    song = Song.load(click_song)
    everything = {b: [int(i) for i in library.ids] for b in range(len(song.bar_beats))}
    assert np.array_equal(plan(library, song, {}, avoid=everything).assignments, plan(library, song, {}).assignments)
