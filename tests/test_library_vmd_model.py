"""``library import --model``: a VMD made for a PMX/PMD model is read on that model's rig,
and the model is recorded with the take, so a re-cut or a rebuild reads it the same way."""
from __future__ import annotations

import json
import os

import numpy as np
import pytest

from engine.cli import main
from engine.demo.moves import MOVES, build_motion
from engine.formats.bvh import write_dance_bvh
from engine.formats.takes import load_canonical
from engine.library.rebuild import rebuild
from engine.library.store import Library

from test_export_vmd import _bones_only_pmx


@pytest.fixture(scope="module")
def made_for_a_model(tmp_path_factory):
    """A generated dance exported by the command line to VMD for a generated PMX (long legs,
    arms 30° down): ``(folder, dance BVH, model, VMD)``."""
    d = tmp_path_factory.mktemp("vmdmodel")
    dance = build_motion(MOVES[0])
    for m in MOVES[1:3]:  # a few moves end to end: long enough for several 4-counts
        nxt = build_motion(m)
        dance = type(dance)(skeleton=dance.skeleton, fps=dance.fps,
                            root_pos=np.concatenate([dance.root_pos, nxt.root_pos]),
                            local_rot=np.concatenate([dance.local_rot, nxt.local_rot]))
    write_dance_bvh(d / "dance.bvh", dance)
    model = _bones_only_pmx(d / "model.pmx", arm_angle=30.0, leg_scale=1.25)
    assert main(["export", str(d / "dance.bvh"), "--out", str(d / "dance.vmd"), "--model", str(model)]) == 0
    return d, d / "dance.bvh", model, d / "dance.vmd"


def _error(lib: Library, original) -> np.ndarray:
    """Per frame and joint, metres, between the library's one take and ``original``."""
    (take,) = lib.takes
    got = lib.take_motion(take.id)
    n = min(got.n_frames, original.n_frames)
    assert abs(got.n_frames - original.n_frames) <= 1
    return np.linalg.norm(got.world_positions()[:n] - original.world_positions()[:n], axis=-1)


def _manifest_models(db) -> list:
    doc = json.loads(open(str(db) + ".sources.json", encoding="utf-8").read())
    return [e.get("model") for e in doc["sources"]]


def test_import_with_the_model_gives_the_dance_back_within_1mm(made_for_a_model, tmp_path, capsys):
    d, bvh, model, vmd = made_for_a_model
    original = load_canonical(bvh)
    with_model, without = tmp_path / "with.sqlite", tmp_path / "without.sqlite"
    tempo = ["--bpm", "120", "--first-beat", "0"]
    assert main(["library", "import", "--db", str(with_model), "--model", str(model), str(vmd), *tempo]) == 0
    assert main(["library", "import", "--db", str(without), str(vmd), *tempo]) == 0
    with Library.open(with_model) as lib:
        err_with = _error(lib, original)
    with Library.open(without) as lib:
        err_without = _error(lib, original)
    print(f"with --model: max {err_with.max() * 1000:.3f} mm; without: median {np.median(err_without) * 1000:.1f} mm,"
          f" p95 {np.percentile(err_without, 95) * 1000:.1f} mm, max {err_without.max() * 1000:.1f} mm")
    # On its own model the dance comes back (float32 storage); on the standard skeleton it does
    # not (its legs are 1.25 times the standard rig's: ~1.2 cm median, ~5 cm at worst here).
    assert err_with.max() < 0.001, err_with.max()
    assert np.median(err_without) > 0.005 and err_without.max() > 0.02, (np.median(err_without), err_without.max())
    assert _manifest_models(with_model) == [os.path.abspath(model)]
    assert _manifest_models(without) == [None]


def test_the_model_is_recorded_so_a_recut_and_a_rebuild_read_the_vmd_the_same_way(made_for_a_model, tmp_path):
    d, bvh, model, vmd = made_for_a_model
    original = load_canonical(bvh)
    db = tmp_path / "lib.sqlite"
    assert main(["library", "import", "--db", str(db), "--model", str(model), str(vmd), str(bvh), "--bpm", "120"]) == 0
    with Library.open(db) as lib:
        take = next(t for t in lib.takes if t.path.endswith(".vmd"))
        lib.recut_take(take.id, 100.0, 0.25)  # fixing its tempo keeps the model it was read with
    # The BVH ignores --model: only the VMD's entry names it.
    assert sorted(_manifest_models(db), key=str) == [os.path.abspath(model), None]
    lib, report = rebuild(db)
    with lib:
        assert report.ok, report.refused
        take = next(t for t in lib.takes if t.path.endswith(".vmd"))
        got = lib.take_motion(take.id)
        n = min(got.n_frames, original.n_frames)
        assert np.linalg.norm(got.world_positions()[:n] - original.world_positions()[:n], axis=-1).max() < 0.001
        assert take.bpm == pytest.approx(100.0)
    assert sorted(_manifest_models(db), key=str) == [os.path.abspath(model), None]


def test_importing_again_with_the_model_replaces_the_take_read_without_it(made_for_a_model, tmp_path, capsys):
    d, bvh, model, vmd = made_for_a_model
    db = tmp_path / "lib.sqlite"
    assert main(["library", "import", "--db", str(db), str(vmd), "--bpm", "120"]) == 0
    assert main(["library", "import", "--db", str(db), str(vmd), "--bpm", "120"]) == 0  # the same: unchanged
    with Library.open(db) as lib:
        before = lib.take_motion(lib.takes[0].id).world_positions()
    assert main(["library", "import", "--db", str(db), "--model", str(model), str(vmd), "--bpm", "120"]) == 0
    with Library.open(db) as lib:
        assert len(lib.takes) == 1
        err = _error(lib, load_canonical(bvh))
        assert err.max() < 0.001 and not np.allclose(lib.take_motion(lib.takes[0].id).world_positions(), before)
    assert _manifest_models(db) == [os.path.abspath(model)]
    # Its folder imported again without a model (for new files): it stays read on its model.
    capsys.readouterr()
    assert main(["library", "import", "--db", str(db), str(vmd), "--bpm", "120"]) == 0
    assert "0 imported, 1 already present" in capsys.readouterr().err
    assert _manifest_models(db) == [os.path.abspath(model)]


def test_a_missing_or_unusable_model_is_refused_naming_it(made_for_a_model, tmp_path, capsys):
    d, bvh, model, vmd = made_for_a_model
    db = tmp_path / "lib.sqlite"
    assert main(["library", "import", "--db", str(db), "--model", str(tmp_path / "nope.pmx"), str(vmd)]) == 2
    assert "nope.pmx: no such file" in capsys.readouterr().err
    bad = tmp_path / "bad.pmx"
    bad.write_bytes(b"not a model")
    assert main(["library", "import", "--db", str(db), "--model", str(bad), str(vmd)]) == 1
    assert "bad.pmx" in capsys.readouterr().err
    with Library.open(db) as lib:
        assert len(lib.takes) == 0  # nothing imported on a rig it was not asked for


def test_import_help_says_bvh_ignores_the_model(capsys):
    with pytest.raises(SystemExit):
        main(["library", "import", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "--model MODEL.pmx" in out and "BVH files ignore it" in out


def test_a_rebuild_whose_model_is_gone_refuses_the_vmd_naming_the_model(made_for_a_model, tmp_path):
    d, bvh, model, vmd = made_for_a_model
    moved = tmp_path / "model.pmx"
    moved.write_bytes(model.read_bytes())
    db = tmp_path / "lib.sqlite"
    assert main(["library", "import", "--db", str(db), "--model", str(moved), str(vmd), "--bpm", "120"]) == 0
    moved.unlink()
    lib, report = rebuild(db)
    lib.close()
    ((path, reason),) = report.refused
    assert path == os.path.abspath(vmd) and str(moved) in reason and "model" in reason, reason
