"""BVH reading and writing: generated files whose answer is known, and the real files."""
from __future__ import annotations

import dataclasses
import os

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from engine.formats.bvh import BvhData, read_bvh, write_bvh
from engine.errors import InputError
from engine.motion.skeleton import Motion, Skeleton

from conftest import REAL_BVH as REAL  # noqa: E402

# A small tree: root, a spine chain and two arms; one zero-length bone.
_TREE = [
    ("Hips", -1, (0.0, 0.0, 0.0)),
    ("Spine", 0, (0.0, 10.0, 0.0)),
    ("Chest", 1, (0.0, 12.0, 1.0)),
    ("Left Arm", 2, (8.0, 3.0, 0.0)),  # a name with a space
    ("Left Fore Arm", 3, (12.0, 0.0, 0.0)),
    ("RShoulder", 2, (0.0, 0.0, 0.0)),  # zero-length bone
    ("RArm", 5, (-8.0, 3.0, 0.0)),
    ("RLeg", 0, (-4.0, -20.0, 0.0)),
]
_ORDERS = ["ZYX", "ZXY", "XYZ", "YZX", "YXZ", "XZY", "ZXY", "ZYX"]
_POS_CHANNEL_JOINTS = {0, 1, 5}  # joints with 6 channels; 1 and 5 move, as in Bandai Namco's Hips


def _write_generated(path, F=40, seed=0, newline="\n", sep=" ", extra_blank=False, pos_order="XYZ"):
    """A BVH text written by hand (not by write_bvh) and the world positions it must give."""
    rng = np.random.default_rng(seed)
    J = len(_TREE)
    eul = rng.uniform(-170, 170, size=(F, J, 3))
    trans = {j: np.array(_TREE[j][2]) + rng.normal(0, 3, size=(F, 3)) for j in _POS_CHANNEL_JOINTS}
    trans[0] = np.cumsum(rng.normal(0, 1, size=(F, 3)), axis=0)
    lines = ["HIERARCHY"]
    children = {j: [k for k in range(J) if _TREE[k][1] == j] for j in range(J)}

    def emit(j, d):
        ind = sep * d if sep == "\t" else "  " * d
        lines.append(f"{ind}{'ROOT' if j == 0 else 'JOINT'} {_TREE[j][0]}")
        lines.append(f"{ind}{{")
        lines.append(f"{ind}  OFFSET {sep.join(str(v) for v in _TREE[j][2])}")
        rot = " ".join(f"{a}rotation" for a in _ORDERS[j])
        if j in _POS_CHANNEL_JOINTS:
            pos = " ".join(f"{a}position" for a in pos_order)
            lines.append(f"{ind}  CHANNELS 6 {pos} {rot}")
        else:
            lines.append(f"{ind}  CHANNELS 3 {rot}")
        if extra_blank:
            lines.append("")
        for c in children[j]:
            emit(c, d + 1)
        if not children[j]:
            lines.extend([f"{ind}  End Site", f"{ind}  {{", f"{ind}    OFFSET 0 2 0", f"{ind}  }}"])
        lines.append(f"{ind}}}")

    emit(0, 0)
    lines += ["MOTION", f"Frames:{sep}{F}", f"Frame Time:{sep}0.0333333"]
    order_dfs = []
    st = [0]
    while st:
        j = st.pop()
        order_dfs.append(j)
        st.extend(reversed(children[j]))
    for f in range(F):
        row = []
        for j in order_dfs:
            if j in _POS_CHANNEL_JOINTS:
                row += [trans[j][f, "XYZ".index(a)] for a in pos_order]
            row += list(eul[f, j])
        lines.append(sep.join(f"{v:.9f}" for v in row))
        if extra_blank and f % 7 == 0:
            lines.append("")
    with open(path, "w", newline="") as fh:
        fh.write(newline.join(lines) + newline)
    # Independent FK with rotation matrices straight from the Euler angles.
    world = np.zeros((F, J, 3))
    R = np.zeros((F, J, 3, 3))
    for j in range(J):
        Rl = Rotation.from_euler(_ORDERS[j], eul[:, j], degrees=True).as_matrix()
        t = trans[j] if j in _POS_CHANNEL_JOINTS else np.broadcast_to(_TREE[j][2], (F, 3))
        p = _TREE[j][1]
        if p < 0:
            R[:, j] = Rl
            world[:, j] = t
        else:
            R[:, j] = R[:, p] @ Rl
            world[:, j] = world[:, p] + np.einsum("fij,fj->fi", R[:, p], t)
    return world


def _extent(pos):
    return float(np.ptp(pos.reshape(-1, 3), axis=0).max())


@pytest.mark.parametrize("newline,sep,blank", [("\n", " ", False), ("\r\n", "\t", True)])
def test_generated_file_reads_to_known_world_positions(tmp_path, newline, sep, blank):
    path = tmp_path / "gen.bvh"
    world = _write_generated(path, newline=newline, sep=sep, extra_blank=blank, pos_order="ZXY")
    data = read_bvh(path)
    assert data.motion.skeleton.names[3] == "Left Arm"
    assert data.motion.n_frames == 40 and abs(data.motion.fps - 30.0) < 1e-3
    assert data.channels[2] == ("Xrotation", "Yrotation", "Zrotation")
    assert data.channels[1] == ("Zposition", "Xposition", "Yposition", "Zrotation", "Xrotation", "Yrotation")
    assert data.local_pos is not None  # joints 1 and 5 carry their own translation
    np.testing.assert_allclose(data.world_positions(), world, atol=1e-6 * _extent(world))
    # Quaternions are unit and xyzw.
    np.testing.assert_allclose(np.linalg.norm(data.motion.local_rot, axis=-1), 1.0, atol=1e-9)


def test_round_trip_generated_mixed_orders_and_position_channels(tmp_path):
    src = tmp_path / "gen.bvh"
    world = _write_generated(src, seed=3)
    data = read_bvh(src)
    for order in ("ZXY", "XYZ", "YZX"):
        out = tmp_path / f"out_{order}.bvh"
        write_bvh(out, data, rotation_order=order)
        back = read_bvh(out)
        assert back.channels[0][:3] == ("Xposition", "Yposition", "Zposition")
        assert len(back.channels[2]) == 3  # a joint whose translation never moves: 3 channels
        assert len(back.channels[1]) == 6  # a moving joint keeps its position channels
        err = np.abs(back.world_positions() - world).max()
        assert err < 1e-4 * _extent(world)


def test_writer_scale_and_plain_motion(tmp_path):
    rng = np.random.default_rng(1)
    sk = Skeleton(names=("root", "a", "b"), parents=np.array([-1, 0, 1]),
                  offsets=np.array([[0, 0, 0], [0, 0.5, 0], [0.3, 0, 0]]), end_sites={2: np.array([0.1, 0, 0])})
    rot = Rotation.random(30 * 3, random_state=2).as_quat().reshape(30, 3, 4)
    m = Motion(skeleton=sk, root_pos=rng.normal(size=(30, 3)), local_rot=rot, fps=60.0)
    write_bvh(tmp_path / "cm.bvh", m, scale=100.0)
    back = read_bvh(tmp_path / "cm.bvh")
    assert back.local_pos is None
    np.testing.assert_allclose(back.world_positions() / 100.0, m.world_positions(), atol=1e-6)
    np.testing.assert_allclose(back.motion.skeleton.end_sites[2], [10.0, 0, 0], atol=1e-9)
    assert back.motion.fps == 60.0


def test_write_is_atomic_and_leaves_no_temp_files(tmp_path):
    src = tmp_path / "gen.bvh"
    _write_generated(src)
    data = read_bvh(src)
    target = tmp_path / "out.bvh"
    target.write_text("old")
    with pytest.raises(ValueError):
        write_bvh(target, data, rotation_order="XXY")
    assert target.read_text() == "old"
    write_bvh(target, data)
    assert read_bvh(target).motion.n_frames == data.motion.n_frames
    assert sorted(os.listdir(tmp_path)) == ["gen.bvh", "out.bvh"]


def _lines(path):
    return open(path, newline="").read().split("\n")


def test_truncated_file_is_refused_naming_file(tmp_path):
    src = tmp_path / "gen.bvh"
    _write_generated(src)
    lines = _lines(src)
    bad = tmp_path / "cut.bvh"
    bad.write_text("\n".join(lines[:-6]) + "\n")
    with pytest.raises(InputError) as e:
        read_bvh(bad)
    msg = str(e.value)
    assert "cut.bvh" in msg and "truncated" in msg


def test_bad_number_is_refused_with_line_number(tmp_path):
    src = tmp_path / "gen.bvh"
    _write_generated(src)
    lines = _lines(src)
    k = next(i for i, l in enumerate(lines) if l.startswith("Frame Time")) + 5
    toks = lines[k].split(" ")
    toks[3] = "1.#IND"
    lines[k] = " ".join(toks)
    bad = tmp_path / "nan.bvh"
    bad.write_text("\n".join(lines))
    with pytest.raises(InputError) as e:
        read_bvh(bad)
    assert "nan.bvh" in str(e.value) and f"line {k + 1}" in str(e.value)


@pytest.mark.parametrize("text,needle", [
    ("HIERARCHY\nROOT a\n{\n OFFSET 0 0\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0\n", "OFFSET needs 3"),
    ("HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 3 Xrotation Yrotation Qrotation\n}\nMOTION\n", "unknown channel"),
    ("HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 3 Xrotation Yrotation Zrotation\n", "no MOTION"),
    ("HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 3 Xrotation Yrotation Zrotation\n}\nMOTION\nFrames: 2\nFrame Time: 0\n0 0 0\n0 0 0\n", "Frame Time"),
    ("HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 3 Xrotation Yrotation Zrotation\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n0 0 0\n0 0\n", "line 11: frame 1 has 2 values"),
    ("just some text\n", "not a BVH"),
])
def test_malformed_headers_are_refused(tmp_path, text, needle):
    p = tmp_path / "bad.bvh"
    p.write_text(text)
    with pytest.raises(InputError) as e:
        read_bvh(p)
    assert "bad.bvh" in str(e.value) and needle in str(e.value)


def test_missing_file_is_input_error(tmp_path):
    with pytest.raises(InputError, match="nope.bvh"):
        read_bvh(tmp_path / "nope.bvh")


@pytest.mark.realdata
@pytest.mark.parametrize("name", REAL)
def test_real_files_round_trip(motions_dir, tmp_path, name):
    data = read_bvh(motions_dir / name)
    pos = data.world_positions()
    assert np.isfinite(pos).all()
    out = tmp_path / "rt.bvh"
    write_bvh(out, data)
    back = read_bvh(out)
    assert back.motion.skeleton.names == data.motion.skeleton.names
    height = np.ptp(pos[:, :, 1])  # the files are Y-up; this is at least the body height
    assert np.abs(back.world_positions() - pos).max() < 1e-4 * height


@pytest.mark.realdata
def test_bandai_root_stays_put_and_child_travels(motions_dir):
    data = read_bvh(motions_dir / REAL[0])
    sk = data.motion.skeleton
    assert all(len(c) == 6 for c in data.channels)
    assert data.channels[0] == ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")
    pos = data.world_positions()
    hips = sk.index("Hips")
    assert np.abs(pos[:, 0]).max() < 1e-9  # joint_Root stays at the origin
    travel = np.ptp(pos[:, hips, [0, 2]], axis=0).max()
    assert travel > 50.0  # the Hips carry the travel (centimetres)
    # Ignoring its position channels would pin the hips to their offset.
    plain = data.motion.world_positions()
    assert np.abs(plain[:, hips] - pos[:, hips]).max() > 50.0


@pytest.mark.realdata
def test_real_mixed_orders_in_one_file(motions_dir):
    data = read_bvh(motions_dir / "cmu_cgspeed/94_01.bvh")
    orders = {c[-3:] for c in data.channels}
    assert ("Zrotation", "Yrotation", "Xrotation") in orders and ("Zrotation", "Xrotation", "Yrotation") in orders
    assert data.motion.n_frames == 3602 and data.motion.fps == 120.0


@pytest.mark.parametrize("order", ["ZXY", "XYZ", "ZYX", "YZX", "XZY", "YXZ", "ZX", "Y"])
def test_euler_to_quat_matches_scipy_intrinsic(order):
    from engine.formats.bvh import euler_to_quat

    a = np.random.default_rng(5).uniform(-180, 180, size=(200, 3, len(order)))
    q = euler_to_quat(order, a)
    r = Rotation.from_euler(order, a.reshape(-1, len(order)), degrees=True).as_quat().reshape(200, 3, 4)
    np.testing.assert_allclose(np.abs(np.sum(q * r, axis=-1)), 1.0, atol=1e-12)


def test_more_frames_than_declared_are_kept(tmp_path):
    src = tmp_path / "gen.bvh"
    _write_generated(src, F=10)
    text = src.read_text().replace("Frames: 10", "Frames: 8")
    (tmp_path / "more.bvh").write_text(text)
    assert read_bvh(tmp_path / "more.bvh").motion.n_frames == 10


def test_quaternion_kernels_match_scipy_with_broadcasting():
    from scipy.spatial.transform import Rotation

    from engine.motion import quat

    rng = np.random.default_rng(7)
    a = quat.normalize(rng.normal(size=(50, 3, 4)))
    b = quat.normalize(rng.normal(size=(3, 4)))
    v = rng.normal(size=(50, 3, 3))
    ra = Rotation.from_quat(a.reshape(-1, 4))
    rb = Rotation.from_quat(np.broadcast_to(b, a.shape).reshape(-1, 4))
    prod = quat.mul(a, b).reshape(-1, 4)
    want = (ra * rb).as_quat()
    np.testing.assert_allclose(np.abs(np.sum(prod * want, axis=-1)), 1.0, atol=1e-12)  # same rotation, q ~ -q
    np.testing.assert_allclose(quat.apply(a, v).reshape(-1, 3), ra.apply(v.reshape(-1, 3)), atol=1e-12)
    np.testing.assert_allclose(quat.apply(a, v[0, 0]).reshape(-1, 3), ra.apply(v[0, 0]), atol=1e-12)
    # to_matrix is numpy's own (no scipy import at start-up); unnormalised input is normalised, as scipy does
    np.testing.assert_allclose(quat.to_matrix(3.0 * a).reshape(-1, 3, 3), ra.as_matrix(), atol=1e-12)
    back = quat.from_matrix(quat.to_matrix(a))
    np.testing.assert_allclose(np.abs(np.sum(back * a, axis=-1)), 1.0, atol=1e-12)  # q ~ -q


def _bvhio_world(path, frames):
    bvhio = pytest.importorskip("bvhio")  # a published BVH library, when installed (bench extra)
    root = bvhio.readAsHierarchy(str(path))
    joints = {j.Name: j for j, _, _ in root.layout()}
    out = {}
    for f in frames:
        root.loadPose(f)
        out[f] = {n: np.array([j.PositionWorld.x, j.PositionWorld.y, j.PositionWorld.z]) for n, j in joints.items()}
    return out


def test_an_independent_reader_sees_what_we_write(tmp_path):
    """bvhio reads our output (6-channel joints, mixed orders) to the same world positions."""
    src = tmp_path / "gen.bvh"
    world = _write_generated(src, seed=11)
    data = read_bvh(src)
    # bvhio cuts joint names at the first space (Blender and we do not): rename for it.
    names = tuple(n.replace(" ", "_") for n in data.motion.skeleton.names)
    data.motion.skeleton = dataclasses.replace(data.motion.skeleton, names=names)
    out = tmp_path / "ours.bvh"
    write_bvh(out, data, rotation_order="YXZ")
    theirs = _bvhio_world(out, [0, 17, 39])
    for f, by_name in theirs.items():
        for j, name in enumerate(names):
            np.testing.assert_allclose(by_name[name], world[f, j], atol=1e-4 * _extent(world))


@pytest.mark.realdata
def test_an_independent_reader_agrees_on_bandai_position_channels(motions_dir):
    path = motions_dir / REAL[0]
    data = read_bvh(path)
    ours = data.world_positions()
    theirs = _bvhio_world(path, [0, 900])
    for f, by_name in theirs.items():
        for j, name in enumerate(data.motion.skeleton.names):
            np.testing.assert_allclose(by_name[name], ours[f, j], atol=1e-3)  # centimetres
