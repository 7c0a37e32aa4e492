"""``furitsuke export``, ``generate --out`` by extension, and ``library import`` of VMD files."""
from __future__ import annotations

import json

import numpy as np
import pytest

from engine.formats.resample import resample
from engine.formats.takes import load_canonical
from engine.formats.vmd import load_vmd_canonical_with_info, read_vmd

from export_readers import gltf_validator
from test_compose import _run, cli_env, click_song, library  # noqa: F401 (fixtures)
from test_export_gltf import read_glb


def _positions_close(a, b, tol=0.01):
    a, b = resample(a, 30), resample(b, 30)
    n = min(a.n_frames, b.n_frames)
    assert abs(a.n_frames - b.n_frames) <= 1
    return np.linalg.norm(a.world_positions()[:n] - b.world_positions()[:n], axis=-1).max() < tol


@pytest.fixture(scope="module")
def generated(library, click_song, cli_env, tmp_path_factory):  # noqa: F811
    """One dance generated to BVH, plus the assignments (--json), for the module."""
    import contextlib
    import io

    from engine.cli import main

    d = tmp_path_factory.mktemp("gen")
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(["generate", "--db", str(library.path), "--song", str(click_song), "--out", str(d / "dance.bvh"),
                     "--json"])
    assert code == 0
    return d / "dance.bvh", json.loads(out.getvalue())


@pytest.mark.parametrize("ext", ["vmd", "vrma", "glb"])
def test_generate_chooses_the_format_by_extension(library, click_song, cli_env, generated, tmp_path, capsys, ext):  # noqa: F811
    out = tmp_path / f"dance.{ext}"
    code, stdout, err = _run(["generate", "--db", str(library.path), "--song", str(click_song), "--out", str(out)],
                             capsys)
    assert code == 0, err
    bvh = load_canonical(generated[0])
    if ext == "vmd":
        back, _ = load_vmd_canonical_with_info(out)
        assert _positions_close(bvh, back)
    else:
        doc, _ = read_glb(out)
        assert doc["asset"]["version"] == "2.0"
        report = gltf_validator(out)[str(out)]
        assert report["errors"] == 0 and report["warnings"] == 0, report["messages"]


def test_export_a_bvh_dance_to_each_format(generated, tmp_path, capsys):
    bvh_path, _ = generated
    for args, name in ((["--format", "vmd", "--leg-ik", "baked", "--arm-angle", "30"], "d.vmd"),
                       ([], "d.glb"), (["--no-mesh"], "e.glb"), ([], "d.vrma")):
        code, stdout, err = _run(["export", str(bvh_path), "--out", str(tmp_path / name), *args], capsys)
        assert code == 0, err
        assert (tmp_path / name).stat().st_size > 1000
    data = read_vmd(tmp_path / "d.vmd")
    assert data.ik_records == [(0, {"左足ＩＫ": True, "右足ＩＫ": True, "左つま先ＩＫ": True, "右つま先ＩＫ": True})]
    assert "meshes" in read_glb(tmp_path / "d.glb")[0] and "meshes" not in read_glb(tmp_path / "e.glb")[0]


def test_export_a_saved_project_rebuilds_its_dance(library, click_song, generated, tmp_path, capsys):  # noqa: F811
    bvh_path, d = generated
    project = tmp_path / "p.furitsuke"
    project.write_text(json.dumps({
        "format": "furitsuke-project", "schema_version": 2,
        "song": {"path": str(click_song)}, "library": {"path": str(library.path)},
        "grid": {"bpm": None, "first_downbeat": None}, "settings": {"fps": 30},
        "dance": {"generated": True, "assignments": [a["segment"] for a in d["assignments"]], "fps": d["fps"]},
    }))
    out = tmp_path / "p.vmd"
    code, stdout, err = _run(["export", str(project), "--out", str(out)], capsys)
    assert code == 0, err
    back, _ = load_vmd_canonical_with_info(out)
    assert _positions_close(load_canonical(bvh_path), back)


def test_library_import_takes_vmd_beside_bvh(generated, tmp_path, capsys):
    bvh_path, _ = generated
    code, _, err = _run(["export", str(bvh_path), "--out", str(tmp_path / "dance.vmd")], capsys)
    assert code == 0, err
    code, stdout, err = _run(["library", "import", "--db", str(tmp_path / "lib.sqlite"), str(tmp_path / "dance.vmd"),
                              str(bvh_path), "--bpm", "120", "--first-beat", "0.5"], capsys)
    assert code == 0, err
    from engine.library.store import Library

    with Library.open(tmp_path / "lib.sqlite") as lib:
        paths = sorted(t.path.rsplit(".", 1)[-1] for t in lib.takes)
        assert paths == ["bvh", "vmd"]
        vmd_take = next(t for t in lib.takes if t.path.endswith(".vmd"))
        assert vmd_take.fps == 30 and vmd_take.n_segments > 0 and vmd_take.bpm == 120
