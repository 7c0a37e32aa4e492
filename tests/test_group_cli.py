"""Issue 26 from the command line: ``generate --dancers N --formation F --mode M --out P.furitsuke``
writes a group project the project reader accepts; ``evaluate P.furitsuke`` rebuilds the same group
and reports the group figures other tools read (``intersection_frames``, ``formation_error_m``);
``export P.furitsuke --dancer NAME|all`` writes each dancer placed on the stage (generated takes
and a click song: no shared data needed)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from test_compose import _run, cli_env, click_song, library  # noqa: F401 (fixtures)

from engine.formats.bvh import read_bvh
from engine.group.stage import preset
from engine.project import read_project


def _generate(library, click_song, tmp_path, capsys, *extra, name="group.furitsuke"):  # noqa: F811
    out = tmp_path / name
    code, stdout, err = _run(["generate", "--db", str(library.path), "--song", str(click_song), "--out", str(out),
                              "--json", *extra], capsys)
    assert code == 0, err
    return out, json.loads(stdout)


def test_a_group_project_is_written_read_back_and_evaluated_alike(library, click_song, cli_env, tmp_path,  # noqa: F811
                                                                  capsys):
    out, made = _generate(library, click_song, tmp_path, capsys, "--dancers", "3", "--formation", "v")
    d = read_project(out)  # the editor's own reader accepts it
    assert [e["name"] for e in d["dancers"]] == ["Dancer 1", "Dancer 2", "Dancer 3"]
    assert len({e["colour"] for e in d["dancers"]}) == 3
    ids = [e["dance"]["assignments"] for e in d["dancers"]]
    assert ids == [x["assignments"] for x in made["dancers"]]
    assert len({tuple(a) for a in ids}) == 3, "each their own: three dancers on one path"
    assert d["group"]["formations"][0]["spots"] == [[s.x, s.z, s.facing_deg] for s in preset("v", 3)]
    code, stdout, err = _run(["evaluate", str(out), "--json"], capsys)
    assert code == 0, err
    ev = json.loads(stdout)
    assert ev["intersection_frames"] == 0 and ev["formation_error_m"] <= 0.05
    assert len(ev["dancers"]) == 3 and len(ev["pairs"]) == 3
    assert ev["off_stage_m"] == 0.0 and [r["off_stage_m"] for r in ev["dancers"]] == [0.0] * 3  # a V mid-stage
    assert all(p["min_clearance_m"] > 0 for p in ev["pairs"])
    assert ev["solve"] == made["solve"]  # the group rebuilt from the file is the one generated


@pytest.mark.parametrize("mode", ["unison", "mirror", "canon:2"])
def test_the_modes_from_the_command_line(library, click_song, cli_env, tmp_path, capsys, mode):  # noqa: F811
    out, made = _generate(library, click_song, tmp_path, capsys, "--dancers", "3", "--mode", mode)
    lead, second, third = (x["assignments"] for x in made["dancers"])
    if mode == "mirror":  # every second dancer mirrored: its moves are the leader's twins
        assert second == [library.segment(s).mirror_of for s in lead] and third == lead
    else:
        assert second == lead and third == lead
    g = read_project(out)["group"]
    assert g["modes"][0]["mode"] == mode.partition(":")[0]
    assert g["modes"][0]["canon_counts"] == (2 if mode == "canon:2" else 1)


def test_export_writes_each_dancer_on_its_spot(library, click_song, cli_env, tmp_path, capsys):  # noqa: F811
    out, _ = _generate(library, click_song, tmp_path, capsys, "--dancers", "3", "--formation", "line",
                       "--spacing", "2.0")
    folder = tmp_path / "dancers"
    code, _, err = _run(["export", str(out), "--dancer", "all", "--format", "bvh", "-o", str(folder)], capsys)
    assert code == 0, err
    files = sorted(p.name for p in folder.iterdir())
    assert files == ["Dancer 1.bvh", "Dancer 2.bvh", "Dancer 3.bvh"]
    spots = preset("line", 3, 2.0)
    for i, spot in enumerate(spots):
        root = read_bvh(folder / f"Dancer {i + 1}.bvh").motion.root_pos[0] / 100.0  # BVH in centimetres
        assert np.hypot(root[0] - spot.x, root[2] - spot.z) < 0.05, (i, root, spot)
    scene = tmp_path / "stage.glb"
    code, _, err = _run(["export", str(out), "--dancer", "all", "-o", str(scene)], capsys)
    assert code == 0, err
    from test_export_gltf import read_glb

    doc, _ = read_glb(scene)
    assert len(doc["skins"]) == 3 and [doc["nodes"][n]["name"] for n in doc["scenes"][0]["nodes"]
                                       if "mesh" in doc["nodes"][n]] == ["Dancer 1", "Dancer 2", "Dancer 3"]
    one = tmp_path / "two.bvh"
    code, _, err = _run(["export", str(out), "--dancer", "Dancer 2", "-o", str(one)], capsys)
    assert code == 0, err
    assert np.allclose(read_bvh(one).motion.root_pos, read_bvh(folder / "Dancer 2.bvh").motion.root_pos)


def test_export_reads_the_project_once(library, click_song, cli_env, tmp_path, capsys, monkeypatch):  # noqa: F811
    import engine.project as project_file

    group, _ = _generate(library, click_song, tmp_path, capsys, "--dancers", "2")
    one, _ = _generate(library, click_song, tmp_path, capsys, name="one.furitsuke")
    reads = []
    real = project_file.read_project
    monkeypatch.setattr(project_file, "read_project", lambda path: reads.append(path) or real(path))
    for argv in (["export", str(group), "--dancer", "all", "--format", "bvh", "-o", str(tmp_path / "all")],
                 ["export", str(group), "--dancer", "Dancer 1", "-o", str(tmp_path / "d1.bvh")],
                 ["export", str(one), "-o", str(tmp_path / "one.bvh")]):
        reads.clear()
        code, _, err = _run(argv, capsys)
        assert code == 0 and len(reads) == 1, (argv, err, reads)


def test_group_mistakes_are_one_line_each(library, click_song, cli_env, tmp_path, capsys):  # noqa: F811
    out, _ = _generate(library, click_song, tmp_path, capsys, "--dancers", "2")
    for argv, code_wanted, said in [
        (["export", str(out), "-o", str(tmp_path / "x.vmd")], 2, "give --dancer NAME"),
        (["export", str(out), "--dancer", "Nobody", "-o", str(tmp_path / "x.vmd")], 1, "Dancer 1, Dancer 2"),
        (["generate", "--db", str(library.path), "--song", str(click_song), "--dancers", "3", "--out",
          str(tmp_path / "g.bvh")], 2, "written as a project"),
        (["generate", "--db", str(library.path), "--song", str(click_song), "--dancers", "7", "--out",
          str(tmp_path / "g.furitsuke")], 2, "1 to 6 dancers"),
        (["generate", "--db", str(library.path), "--song", str(click_song), "--dancers", "2", "--mode", "canon:3",
          "--out", str(tmp_path / "g.furitsuke")], 2, "canon:K"),
    ]:
        code, _, err = _run(argv, capsys)
        assert code == code_wanted and said in err and err.count("\n") == 1, (argv, code, err)
    assert not (tmp_path / "g.furitsuke").exists() and not (tmp_path / "g.bvh").exists()


def test_one_dancer_project_exports_as_before(library, click_song, cli_env, tmp_path, capsys):  # noqa: F811
    out, made = _generate(library, click_song, tmp_path, capsys)
    assert len(read_project(out)["dancers"]) == 1
    code, _, err = _run(["export", str(out), "-o", str(tmp_path / "one.bvh")], capsys)
    assert code == 0, err
    code, stdout, err = _run(["evaluate", str(out), "--json"], capsys)
    assert code == 0 and json.loads(stdout)["pairs"] == [], err


def test_a_dancer_without_a_dance_is_named(library, click_song, cli_env, tmp_path, capsys):  # noqa: F811
    out, _ = _generate(library, click_song, tmp_path, capsys, "--dancers", "2")
    d = json.loads(out.read_text())
    d["dancers"][1]["dance"] = {"generated": False}
    out.write_text(json.dumps(d))
    code, _, err = _run(["evaluate", str(out)], capsys)
    assert code == 1 and "dancer Dancer 2 has no generated dance" in err and err.count("\n") == 1, err
