"""``furitsuke export`` (of a BVH, a VMD, a project or a library take), ``generate --out`` by extension,
and ``library import`` of VMD files."""
from __future__ import annotations

import json

import numpy as np
import pytest

from engine.formats.resample import resample
from engine.formats.takes import load_canonical
from engine.formats.vmd import load_vmd_canonical_with_info, read_vmd
from engine.motion.skeleton import CANONICAL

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


# ------------------------------------------------- export converts any motion the product reads
def _bvh_of_a_demo_move(path, fps=30.0, move=3):
    """A demo move (canonical, 30 fps) written as the product's BVH, resampled to ``fps``."""
    from engine.demo.moves import MOVES, build_motion
    from engine.formats.bvh import write_dance_bvh

    motion = resample(build_motion(MOVES[move]), fps)
    write_dance_bvh(path, motion)
    return load_canonical(path)


def _at_common_times(a, b):
    """World joint positions (n, J, 3) of ``a`` and ``b`` at the frames of the coarser (b's 30 fps)."""
    a = resample(a, b.fps)
    n = min(a.n_frames, b.n_frames)
    assert abs(a.n_frames - b.n_frames) <= 1, (a.n_frames, b.n_frames)
    return a.world_positions()[:n], b.world_positions()[:n]


def _gltf_motion(path):
    """The canonical motion a GLB or VRMA holds, read from its nodes and its one animation:
    every joint's node is found by name (canonical, or VRM's for a VRMA), at its canonical rest offset
    under its canonical parent; its rotation keys and the hips' translation keys make the frames."""
    from engine.formats.vrma import VRM_BONE
    from engine.motion.skeleton import Motion
    from test_export_gltf import accessor

    doc, binary = read_glb(path)
    joint = {**{n: j for j, n in enumerate(CANONICAL.names)}, **{VRM_BONE[n]: j for j, n in enumerate(CANONICAL.names)}}
    node_of = {joint[n["name"]]: i for i, n in enumerate(doc["nodes"]) if n.get("name") in joint}
    assert sorted(node_of) == list(range(CANONICAL.n_joints))
    parent = {c: i for i, n in enumerate(doc["nodes"]) for c in n.get("children", [])}
    for j, node in node_of.items():
        up = CANONICAL.parents[j]
        assert parent.get(node) == (node_of[up] if up >= 0 else None), CANONICAL.names[j]
        if up >= 0:
            np.testing.assert_allclose(doc["nodes"][node]["translation"], CANONICAL.offsets[j], atol=1e-6)
    (anim,) = doc["animations"]
    keys = {(c["target"]["node"], c["target"]["path"]): anim["samplers"][c["sampler"]] for c in anim["channels"]}
    times = accessor(doc, binary, keys[(node_of[0], "translation")]["input"])[:, 0]
    rot = np.stack([accessor(doc, binary, keys[(node_of[j], "rotation")]["output"])
                    for j in range(CANONICAL.n_joints)], axis=1).astype(np.float64)
    root = accessor(doc, binary, keys[(node_of[0], "translation")]["output"]).astype(np.float64)
    fps = 1.0 / float(np.median(np.diff(times)))
    return Motion(skeleton=CANONICAL, root_pos=root, local_rot=rot, fps=round(fps, 6))


@pytest.fixture(scope="module")
def vmd_dance(tmp_path_factory):
    """A VMD the product wrote (a demo move exported through the command line), and what it plays."""
    from engine.cli import main

    d = tmp_path_factory.mktemp("vmd-in")
    _bvh_of_a_demo_move(d / "move.bvh")
    assert main(["export", str(d / "move.bvh"), "-o", str(d / "move.vmd")]) == 0
    return d / "move.vmd", load_vmd_canonical_with_info(d / "move.vmd")[0]


def test_a_vmd_becomes_a_bvh_keeping_its_joints(vmd_dance, tmp_path, capsys):
    path, played = vmd_dance
    code, stdout, err = _run(["export", str(path), "-o", str(tmp_path / "back.bvh")], capsys)
    assert code == 0, err
    assert "back.bvh: BVH" in stdout and "move.vmd" in stdout
    back = load_canonical(tmp_path / "back.bvh")
    assert back.fps == played.fps == 30 and back.n_frames == played.n_frames
    # BVH holds the same frames, in centimetres with 6 decimals: a hundredth of a millimetre
    err_m = np.linalg.norm(back.world_positions() - played.world_positions(), axis=-1).max()
    assert err_m < 1e-5, err_m


@pytest.mark.parametrize("ext", ["glb", "vrma"])
def test_a_vmd_becomes_a_glb_or_vrma_keeping_its_joints(vmd_dance, tmp_path, capsys, ext):
    path, played = vmd_dance
    out = tmp_path / f"back.{ext}"
    code, stdout, err = _run(["export", str(path), "-o", str(out)], capsys)
    assert code == 0, err
    report = gltf_validator(out)[str(out)]
    assert report["errors"] == 0 and report["warnings"] == 0, report["messages"]
    ours, theirs = _at_common_times(played, _gltf_motion(out))
    # float32 keys of the 30 fps frames: a tenth of a millimetre
    err_m = np.linalg.norm(ours - theirs, axis=-1).max()
    assert err_m < 1e-4, err_m


def test_a_bvh_at_its_own_rate_becomes_a_vmd_at_30_fps(tmp_path, capsys):
    source = _bvh_of_a_demo_move(tmp_path / "move24.bvh", fps=24.0, move=5)
    assert source.fps == 24
    code, stdout, err = _run(["export", str(tmp_path / "move24.bvh"), "--out", str(tmp_path / "move.vmd")], capsys)
    assert code == 0, err
    back, _ = load_vmd_canonical_with_info(tmp_path / "move.vmd")
    assert back.fps == 30
    ours, theirs = _at_common_times(source, back)
    # at the 30 fps times the VMD is keyed on, only the keys' float32 and the MMD rig's FK: under a millimetre
    err_m = np.linalg.norm(ours - theirs, axis=-1).max()
    assert err_m < 1e-3, err_m
    # and a BVH written from it keeps its 24 fps
    code, _, err = _run(["export", str(tmp_path / "move24.bvh"), "-o", str(tmp_path / "again.bvh")], capsys)
    assert code == 0, err
    again = load_canonical(tmp_path / "again.bvh")
    assert again.fps == 24 and again.n_frames == source.n_frames
    assert np.linalg.norm(again.world_positions() - source.world_positions(), axis=-1).max() < 1e-5


@pytest.fixture(scope="module")
def demo_library(tmp_path_factory):
    """Two demo moves imported into a fresh library through the command line."""
    import contextlib
    import io

    from engine.cli import main

    d = tmp_path_factory.mktemp("takes")
    for move in (0, 5):
        _bvh_of_a_demo_move(d / f"move{move}.bvh", move=move)
    with contextlib.redirect_stderr(io.StringIO()):
        assert main(["library", "import", str(d / "move0.bvh"), str(d / "move5.bvh"), "--db", str(d / "lib.sqlite"),
                     "--bpm", "120", "--first-beat", "0"]) == 0
    return d / "lib.sqlite"


def test_a_library_take_becomes_a_bvh_by_its_id_or_its_file_name(demo_library, tmp_path, capsys):
    from engine.library.store import Library

    code, stdout, err = _run(["library", "info", "--db", str(demo_library)], capsys)
    assert code == 0, err
    with Library.open(demo_library) as lib:
        take = next(t for t in lib.takes if t.path.endswith("move5.bvh"))
        stored = lib.take_motion(take.id)
    assert f"take {take.id}: {take.path}" in stdout  # the id export takes is the one info shows
    for given, name in ((str(take.id), "by_id.bvh"), ("move5.bvh", "by_name.bvh"), (take.path, "by_path.bvh")):
        code, stdout, err = _run(["export", "--db", str(demo_library), "--take", given, "-o", str(tmp_path / name)],
                                 capsys)
        assert code == 0, err
        assert f"take {take.id}" in stdout
        back = load_canonical(tmp_path / name)
        assert back.fps == stored.fps and back.n_frames == stored.n_frames
        err_m = np.linalg.norm(back.world_positions() - stored.world_positions(), axis=-1).max()
        assert err_m < 1e-4, (given, err_m)


def test_an_unknown_take_says_which_takes_there_are(demo_library, tmp_path, capsys):
    code, _, err = _run(["export", "--db", str(demo_library), "--take", "99", "-o", str(tmp_path / "t.bvh")], capsys)
    assert code == 1
    (line,) = err.strip().splitlines()
    assert str(demo_library) in line and "'99'" in line
    assert "move0.bvh" in line and "move5.bvh" in line and "furitsuke library info --db" in line
    assert not (tmp_path / "t.bvh").exists()


def test_a_file_name_two_takes_share_asks_for_the_id(tmp_path, capsys):
    from engine.library.store import Library
    from test_compose import dance_take

    db = tmp_path / "twins.sqlite"
    with Library.open(db) as lib:
        for folder, seed in (("monday", 1), ("tuesday", 2)):
            lib.add_take(dance_take(seed, seconds=4.0), f"/{folder}/take.bvh", bpm=120.0, first_beat=0.0)
        ids = sorted(t.id for t in lib.takes)
    code, _, err = _run(["export", "--db", str(db), "--take", "take.bvh", "-o", str(tmp_path / "t.bvh")], capsys)
    assert code == 1 and "2 takes come from a file named 'take.bvh'" in err and f"ids {ids[0]}, {ids[1]}" in err, err
    code, _, err = _run(["export", "--db", str(db), "--take", "/tuesday/take.bvh", "-o", str(tmp_path / "t.bvh")],
                        capsys)
    assert code == 0, err
    with Library.open(db) as lib:
        tuesday = next(t for t in lib.takes if t.path.startswith("/tuesday")).id
        np.testing.assert_allclose(load_canonical(tmp_path / "t.bvh").world_positions(),
                                   lib.take_motion(tuesday).world_positions(), atol=1e-5)


def test_a_file_export_cannot_read_is_named_with_the_suffixes_it_reads(demo_library, tmp_path, capsys):
    (tmp_path / "notes.xyz").write_text("a shopping list\n", encoding="utf-8")
    code, _, err = _run(["export", str(tmp_path / "notes.xyz"), "-o", str(tmp_path / "o.vrma")], capsys)
    assert code == 1
    (line,) = err.strip().splitlines()
    assert "notes.xyz" in line and "'.xyz'" in line
    for suffix in (*table_suffixes(), ".furitsuke"):
        assert suffix in line
    # a library given as INPUT is pointed at --db/--take
    code, _, err = _run(["export", str(demo_library), "-o", str(tmp_path / "o.vrma")], capsys)
    assert code == 1 and f"--db {demo_library} --take" in err
    # a BVH saved as .txt (as mocap often is) is still read
    _bvh_of_a_demo_move(tmp_path / "mocap.bvh")
    (tmp_path / "mocap.txt").write_bytes((tmp_path / "mocap.bvh").read_bytes())
    code, _, err = _run(["export", str(tmp_path / "mocap.txt"), "-o", str(tmp_path / "o.vrma")], capsys)
    assert code == 0, err
    assert not (tmp_path / "o.bvh").exists()


def table_suffixes():
    from engine.formats.table import motion_suffixes

    return motion_suffixes()


@pytest.mark.parametrize("argv,says", [
    ([], "give the motion to export"),
    (["{lib}", "--db", "{lib}", "--take", "1"], "not both"),
    (["--db", "{lib}"], "--db needs --take"),
    (["--take", "1"], "--take needs --db"),
])
def test_input_and_take_arguments_that_do_not_fit_are_usage_errors(demo_library, tmp_path, capsys, argv, says):
    argv = [a.replace("{lib}", str(demo_library)) for a in argv]
    code, _, err = _run(["export", *argv, "-o", str(tmp_path / "o.bvh")], capsys)
    assert code == 2 and says in err, err
    assert not (tmp_path / "o.bvh").exists()
