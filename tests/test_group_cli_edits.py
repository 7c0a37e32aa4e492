"""Issue 26, the command line's parity with the editor's group edits: ``generate``'s repeatable
``--mode MODE[:K]@FIRST-LAST/DANCERS``, ``--formation PRESET@BAR``, ``--travel-counts N@BAR``,
``--contact A,B``, ``--hold-on-spot``, ``--stage-channel`` and ``--names``, made in the order given
with the editor's own functions (``engine.project_group``); ``furitsuke group P`` edits a saved
project and generates it as the editor's Generate does; ``evaluate`` reports every span and
keyframe made so. Generated takes and a click song: no shared data needed. Bars from 0."""
from __future__ import annotations

import json

import pytest

from test_compose import _run, cli_env, click_song, library  # noqa: F401 (fixtures)
from test_group_cli import _generate
from test_group_moves import trio  # noqa: F401 (fixture)

from engine import project_group as pg
from engine.group.stage import Formation, preset
from engine.project import found_files, group_assignments, load_song, read_project, song_on_grid

EDITS = ["--dancers", "3", "--names", "Ann,Ben,Cy", "--mode", "unison@1-3/Ben,Ann,Cy",
         "--mode", "canon:2@2/Cy,1", "--formation", "v", "--formation", "circle@3", "--travel-counts", "2@3",
         "--contact", "Ann,3", "--hold-on-spot", "--stage-channel", "center"]


def _spots(name, bar, n=3):
    return Formation(bar, preset(name, n)).to_json()["spots"]


def _the_editors_group(n_bars):
    """The same edits, made with the editor's functions one after the other."""
    g = pg.check_group(None, 3, n_bars)
    g = pg.group_with_formation(g, 0, _spots("line", 0))  # a new group: a line on bar 0
    g = pg.group_with_mode(g, 1, 3, [1, 0, 2], "unison", leader=1)
    g = pg.group_with_mode(g, 2, 2, [2, 0], "canon", leader=2, canon_counts=2)
    g = pg.group_with_formation(g, 0, _spots("v", 0))
    g = pg.group_with_formation(g, 3, _spots("circle", 3))
    g = pg.group_with_formation(g, 3, _spots("circle", 3), travel_counts=2)
    g = pg.group_with_contact(g, 0, 2)
    return pg.check_group(dict(g, hold_on_spot=True, stage_channel="center"), 3, n_bars)


@pytest.fixture(scope="module")
def edited(library, click_song, cli_env, tmp_path_factory):  # noqa: F811
    """The project ``generate`` writes with :data:`EDITS`, and what it printed."""
    from engine.cli import main

    out = tmp_path_factory.mktemp("edited") / "trio.furitsuke"
    code = main(["generate", "--db", str(library.path), "--song", str(click_song), "--out", str(out), *EDITS])
    assert code == 0
    return out


def _group_of(path, library):
    """The group the editor stages from the project at ``path`` (its reader, then group_from_project)."""
    from engine.group.project import group_from_project

    d = read_project(path)
    song_path, _ = found_files(d, path)
    song = song_on_grid(load_song(d, song_path), d["grid"])
    return d, song, group_from_project(d, library, song, group_assignments(d, len(song.bar_beats), path))


def test_generate_makes_the_edits_in_order_with_the_editors_functions(edited, library):  # noqa: F811
    d, song, group = _group_of(edited, library)
    n_bars = len(song.bar_beats)
    assert n_bars >= 5
    assert [e["name"] for e in d["dancers"]] == ["Ann", "Ben", "Cy"]
    assert d["group"] == _the_editors_group(n_bars)
    ann, ben, cy = (e["dance"]["assignments"] for e in d["dancers"])
    for b in (1, 3):  # unison led by Ben
        assert ann[b] == ben[b] == cy[b], b
    assert ann[2] == cy[2], "bar 2 is Cy's canon, Ann following (planned on Cy's moves)"
    assert [f.bar for f in group.formations][:2] == [0, 3] and group.hold_on_spot
    assert group.contacts == ((0, 2),)


def test_evaluate_reports_the_spans_and_keyframes_the_command_line_made(edited, library, capsys):  # noqa: F811
    code, stdout, err = _run(["evaluate", str(edited), "--json"], capsys)
    assert code == 0, err
    ev = json.loads(stdout)
    assert isinstance(ev["intersection_frames"], int) and isinstance(ev["formation_error_m"], float)
    spans = {(s["mode"], s["first"], s["last"], s["leader"]): s for s in ev["spans"]}
    assert set(spans) == {("unison", 1, 1, 1), ("unison", 3, 3, 1), ("canon", 2, 2, 2)}, ev["spans"]
    assert spans[("canon", 2, 2, 2)]["canon_counts"] == 2 and spans[("canon", 2, 2, 2)]["dancers"] == [2, 0]
    assert [(k["bar"], k["travel_counts"]) for k in ev["keyframes"]][:2] == [(0, None), (3, 2)]
    assert ev["formation_error_m"] == pytest.approx(max(k["formation_error_m"] for k in ev["keyframes"]))
    pair = next(p for p in ev["pairs"] if p["dancers"] == [0, 2])
    assert pair["contact_allowed"]
    code, text, err = _run(["evaluate", str(edited)], capsys)
    assert code == 0 and "canon:2 on bars 2-2 led by Cy" in text and "formation on bar 3" in text, text


def test_group_edits_a_saved_project_and_generates_it_as_the_editor_does(library, click_song, cli_env,  # noqa: F811
                                                                          tmp_path, capsys):
    src, _ = _generate(library, click_song, tmp_path, capsys, "--dancers", "3", name="own.furitsuke")
    d = json.loads(src.read_text())
    kept = int(library.ids[5])
    d["dancers"][2]["bars"][4] = {"segment": kept, "locked": True, "origin": "user"}  # Dancer 3 set bar 4
    src.write_text(json.dumps(d))
    before = src.read_bytes()
    out = tmp_path / "elsewhere" / "edited.furitsuke"
    code, stdout, err = _run(["group", str(src), "--mode", "unison@0-2", "--formation", "rows@2",
                              "--names", "A,B,C", "--contact", "A,C", "--out", str(out), "--json"], capsys)
    assert code == 0, err
    assert src.read_bytes() == before, "--out leaves the project it read alone"
    e, song, group = _group_of(out, library)  # the song and library found from the new folder
    assert e["group"] == json.loads(stdout)["group"]
    a, b, c = (x["dance"]["assignments"] for x in e["dancers"])
    assert a[:3] == b[:3] == c[:3], "unison on bars 0-2, led by the first dancer"
    assert e["dancers"][2]["bars"][4] == {"segment": kept, "locked": True, "origin": "user"} and c[4] == kept
    assert all(x["origin"] == "generated" and not x["locked"] for x in e["dancers"][0]["bars"])
    assert [x["name"] for x in e["dancers"]] == ["A", "B", "C"] and e["group"]["contacts"] == [[0, 2]]
    assert [f["bar"] for f in e["group"]["formations"]] == [0, 2]
    assert group.formations[0].bar == 0 and len(group.dancers) == 3
    # in place: the next edit reads the new names, and the file is whole afterwards
    code, _, err = _run(["group", str(out), "--mode", "own@0-0/A,B", "--no-contact", "1,3"], capsys)
    assert code == 0, err
    again = read_project(out)
    assert again["group"]["contacts"] == [] and pg.mode_at(again["group"], 0, 0) is None
    assert pg.mode_at(again["group"], 1, 0)["mode"] == "unison"


def test_every_bad_value_is_one_line_naming_the_option_and_nothing_is_written(library, click_song, cli_env,  # noqa: F811
                                                                             tmp_path, capsys):
    src, _ = _generate(library, click_song, tmp_path, capsys, "--dancers", "2", name="pair.furitsuke")
    before = src.read_bytes()
    new = tmp_path / "new.furitsuke"
    gen = ["generate", "--db", str(library.path), "--song", str(click_song), "--dancers", "2", "--out", str(new)]
    cases = [
        (gen + ["--mode", "unison@2-40"], "--mode unison@2-40: the song has bars 0-"),
        (gen + ["--mode", "unison@0-1/1,Zed"], "no dancer Zed"),
        (gen + ["--mode", "unison@0-1/2,2"], "names a dancer twice"),
        (gen + ["--mode", "unison@0-1/2"], "two dancers or more"),
        (gen + ["--mode", "bounce@0-1"], "--mode bounce@0-1: the mode must be one of"),
        (gen + ["--mode", "unison@3-1"], "bar 1 is before bar 3"),
        (gen + ["--formation", "star@1"], "--formation star@1: the preset must be one of"),
        (gen + ["--formation", "v@x"], "not a bar number"),
        (gen + ["--travel-counts", "4@3"], "--travel-counts 4@3: there is no formation keyframe on bar 3"),
        (gen + ["--formation", "v@3", "--travel-counts", "99@3"], "1 to 64 counts"),
        (gen + ["--contact", "1,1"], "a contact is between two dancers"),
        (gen + ["--contact", "1"], "--contact 1: needs 2 dancers"),
        (gen + ["--stage-channel", "hips"], "--stage-channel hips: must be one of all_parents, center"),
        (gen + ["--names", "A,A"], "names must differ"),
        (gen + ["--names", "A,B,C"], "3 name(s) for 2 dancers"),
        (["generate", "--db", str(library.path), "--song", str(click_song), "--mode", "unison",
          "--out", str(new)], "two dancers or more (give --dancers)"),
        (["generate", "--db", str(library.path), "--song", str(click_song), "--formation", "v",
          "--out", str(tmp_path / "one.bvh")], "--formation: a group's settings are written in a project"),
        (["group", str(src), "--mode", "unison@0-1/1,9"], "no dancer 9"),
        (["group", str(src), "--remove-formation", "2"], "no formation keyframe on bar 2"),
        (["group", str(src), "--names", "Solo"], "1 name(s) for the project's 2 dancers"),
        (["group", str(src), "--out", str(tmp_path / "x.json")], "ends in .furitsuke"),
    ]
    for argv, said in cases:
        code, _, err = _run(argv, capsys)
        assert code == 2 and said in err and err.count("\n") == 1, (argv, code, err)
    assert not new.exists() and not (tmp_path / "one.bvh").exists() and not (tmp_path / "x.json").exists()
    assert src.read_bytes() == before


def test_group_sets_a_group_move_on_a_saved_project(trio, click_song, cli_env, tmp_path, capsys):  # noqa: F811
    src = tmp_path / "trio.furitsuke"
    code, _, err = _run(["generate", "--db", str(trio.lib.path), "--song", str(click_song), "--out", str(src),
                         "--dancers", "3", "--mode", "unison@0-4"], capsys)
    assert code == 0, err
    code, _, err = _run(["group", str(src), "--group-move", "dancer1:1-3"], capsys)
    assert code == 0, err
    d = read_project(src)
    routine = [m for m in d["group"]["modes"] if m["mode"] == "routine"]
    assert [(m["first"], m["last"], m["dancers"]) for m in routine] == [(1, 3, [0, 1, 2])]
    assert [trio.lib.segment(s).take_id for s in routine[0]["members"]] == trio.takes
    for dancer, take in zip(d["dancers"], trio.takes):  # each dances its member's take on those bars
        assert {trio.lib.segment(s).take_id for s in dancer["dance"]["assignments"][1:4]} == {take}
    code, _, err = _run(["group", str(src), "--group-move", "dancer1:2-4"], capsys)
    assert code == 0, err
    again = read_project(src)["group"]["modes"]
    # as the editor's Set Group Move: the old one gives way on the new one's bars, its bar before stays
    assert [(m["first"], m["last"]) for m in again if m["mode"] == "routine"] == [(1, 1), (2, 4)]
    code, stdout, err = _run(["evaluate", str(src), "--json"], capsys)
    assert code == 0, err
    assert [(m["first"], m["last"]) for m in json.loads(stdout)["group_moves"]] == [(1, 1), (2, 4)]


def test_a_mode_over_part_of_a_group_move_keeps_its_later_part_as_in_the_editor(trio, click_song, cli_env, tmp_path,  # noqa: F811
                                                                               capsys):
    """``furitsuke group --mode`` cuts a group move as the editor's Edit ▸ Group ▸ Mode does: the part
    after the mode keeps its members, the moves its dancers dance on its first bar (read on in their
    takes); before, the command line had no takes to read them in and dropped that part."""
    src = tmp_path / "trio.furitsuke"
    code, _, err = _run(["generate", "--db", str(trio.lib.path), "--song", str(click_song), "--out", str(src),
                         "--dancers", "3", "--group-move", "dancer1:1-3"], capsys)
    assert code == 0, err
    members = [m for m in read_project(src)["group"]["modes"] if m["mode"] == "routine"][0]["members"]
    code, _, err = _run(["group", str(src), "--mode", "unison@2-2"], capsys)
    assert code == 0, err
    routine = [m for m in read_project(src)["group"]["modes"] if m["mode"] == "routine"]
    assert [(m["first"], m["last"]) for m in routine] == [(1, 1), (3, 3)]
    assert routine[0]["members"] == members
    assert routine[1]["members"] == [trio.lib.segment(trio.lib.segment(s).next_id).next_id for s in members]


def test_an_edit_cut_short_leaves_the_project_whole(library, click_song, cli_env, tmp_path, capsys,  # noqa: F811
                                                    monkeypatch):
    src, _ = _generate(library, click_song, tmp_path, capsys, "--dancers", "2", name="whole.furitsuke")
    before, files = src.read_bytes(), sorted(p.name for p in tmp_path.iterdir())
    import engine.project as project

    def disk_full(path, data):  # half the new file written, then the disk is full
        path.write_bytes(data[: len(data) // 2])
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(project, "_write_all", disk_full)
    code, _, err = _run(["group", str(src), "--mode", "unison", "--formation", "circle@2"], capsys)
    assert code == 1 and "No space left" in err and err.count("\n") == 1, err
    assert src.read_bytes() == before and sorted(p.name for p in tmp_path.iterdir()) == files


def test_a_leader_who_follows_another_leader_on_other_bars(library, click_song, cli_env, tmp_path,  # noqa: F811
                                                            capsys):
    """Dancer 1 leads bars 0-1 and follows Dancer 2 on bars 2-4, who follows it on bars 0-1: each
    dances the other's moves where it follows (the planner made Dancer 1's plan before its leader's)."""
    out, made = _generate(library, click_song, tmp_path, capsys, "--dancers", "3", "--mode", "unison@0-1/1,2",
                          "--mode", "mirror@2-4/2,1,3")
    a, b, c = (x["assignments"] for x in made["dancers"])
    assert a[:2] == b[:2]
    # every other dancer from the leader (Dancer 2) mirrored: Dancers 1 and 3
    assert a[2:5] == [library.segment(s).mirror_of for s in b[2:5]] and c[2:5] == a[2:5]
    assert [x["dance"]["assignments"] for x in read_project(out)["dancers"]] == [a, b, c]


def test_a_mirror_of_the_chosen_dancers(library, click_song, cli_env, tmp_path, capsys):  # noqa: F811
    """``mirror@1-3/2,1*,3``: the editor's Mirror These Dancers, led by Dancer 2, Dancer 1 mirrored only."""
    out, made = _generate(library, click_song, tmp_path, capsys, "--dancers", "3", "--mode", "mirror@1-3/2,1*,3")
    a, b, c = (x["assignments"] for x in made["dancers"])
    assert a[1:4] == [library.segment(s).mirror_of for s in b[1:4]] and c[1:4] == b[1:4]
    g = pg.group_with_mode(pg.check_group(None, 3, len(a)), 1, 3, [1, 0, 2], "mirror", leader=1, mirrored=[0])
    assert read_project(out)["group"]["modes"] == g["modes"]
    for bad in ("unison@1-3/2,1*", "mirror@1-3/2*,1"):
        code, _, err = _run(["generate", "--db", str(library.path), "--song", str(click_song), "--dancers", "3",
                             "--mode", bad, "--out", str(tmp_path / "no.furitsuke")], capsys)
        assert code == 2 and "a * marks a dancer mirrored in a mirror" in err and err.count("\n") == 1, err
    assert not (tmp_path / "no.furitsuke").exists()


def test_travel_counts_and_their_default_again():
    from engine.cli.group_edits import apply_edits, parse_edits

    def made(*pairs):
        return apply_edits(pg.check_group(None, 2, 8), parse_edits(pairs), ["A", "B"], 8)

    four = made(("--formation", "v@3"), ("--travel-counts", "4@3"))
    assert pg.formation_at(four, 3)["travel_counts"] == 4
    assert pg.formation_at(made(("--formation", "v@3"), ("--travel-counts", "4@3"), ("--formation", "rows@3")),
                           3)["travel_counts"] == 4, "a preset on a keyframe keeps its travel counts, as in the editor"
    again = made(("--formation", "v@3"), ("--travel-counts", "4@3"), ("--travel-counts", "bar@3"))
    assert pg.formation_at(again, 3)["travel_counts"] is None
    assert made(("--formation", "v@3"), ("--remove-formation", "3"))["formations"] == []
