"""VMD export and import, checked by readers we did not write (three.js's mmd-parser,
PyPI pypmxvmd) and by geometry whose answer is known."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from engine.formats import mmd
from engine.motion import quat
from engine.demo.moves import MOVES, build_motion
from engine.formats.resample import resample
from engine.formats.table import export_motion
from engine.formats.vmd_write import IK_BONES, KEYED, linear_interpolation, write_vmd
from engine.motion.skeleton import CANONICAL, CANONICAL_HIP_HEIGHT, J, Motion
from engine.formats.vmd import load_vmd_canonical_with_info, read_vmd, sample_track

from export_readers import mmd_parser
from mmd_models import bones_only_pmd as _bones_only_pmd, bones_only_pmx as _bones_only_pmx


def wild_motion(n=90, fps=30.0, seed=1, amplitude=60.0) -> Motion:
    """Every joint turning smoothly about all three axes (up to ``amplitude``°), the root travelling."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / fps
    J_ = CANONICAL.n_joints
    phase = rng.uniform(0, 2 * np.pi, (J_, 3))
    freq = rng.uniform(0.3, 1.5, (J_, 3))
    amp = np.radians(amplitude) * rng.uniform(0.2, 1.0, (J_, 3))
    angles = amp[None] * np.sin(2 * np.pi * freq[None] * t[:, None, None] + phase[None])
    rot = Rotation.from_rotvec(angles.reshape(-1, 3)).as_quat().reshape(n, J_, 4)
    root = np.stack([0.4 * np.sin(t), CANONICAL_HIP_HEIGHT + 0.05 * np.sin(3 * t), 0.3 * t], axis=1)
    return Motion(skeleton=CANONICAL, root_pos=root, local_rot=rot, fps=fps)


def positions_error(a: Motion, b: Motion) -> np.ndarray:
    """Per frame and joint, metres, between two canonical motions of the same length."""
    assert a.n_frames == b.n_frames, (a.n_frames, b.n_frames)
    return np.linalg.norm(a.world_positions() - b.world_positions(), axis=-1)


def test_axes_convert_exactly_in_both_directions():
    """The z-mirror commutes with rotation: turning a mirrored vector by the converted quaternion
    gives the mirror of the turned vector, both ways; positions map metres to 8 cm units."""
    rng = np.random.default_rng(0)
    q = Rotation.random(200, random_state=1).as_quat()
    v = rng.normal(size=(200, 3))
    M = np.array([1.0, 1.0, -1.0])
    assert np.allclose(quat.apply(mmd.to_mmd_rotation(q), v * M), quat.apply(q, v) * M)
    assert np.allclose(quat.apply(mmd.from_mmd_rotation(q), v * M), quat.apply(q, v) * M)
    assert np.allclose(mmd.from_mmd_rotation(mmd.to_mmd_rotation(q)), q)
    assert np.allclose(mmd.to_mmd_position([0.08, 0.16, 0.8]), [1.0, 2.0, -10.0])
    assert np.allclose(mmd.from_mmd_position(mmd.to_mmd_position(v)), v)
    # A character facing our +Z faces MMD's -Z (towards MMD's default camera).
    assert mmd.to_mmd_position([0, 0, 1.0])[2] < 0


def test_rig_reproduces_the_canonical_pose_exactly():
    """On the standard rig every mapped MMD bone sits where its canonical joint is (scaled)."""
    m = wild_motion()
    for angle in (37.0, 0.0, 50.0):
        rig = mmd.standard_rig(angle)
        pose = mmd.canonical_to_rig(m, rig)
        pos, _ = mmd.rig_fk(pose)
        s = rig.leg_length() / mmd.CANONICAL_LEG
        want = m.world_positions() * s
        for c, b in mmd.CANONICAL_TO_BONE.items():
            if c != "Hips":
                assert np.abs(pos[:, rig.index(b)] - want[:, J[c]]).max() < 1e-9, (angle, b)


@pytest.mark.parametrize("leg_ik", ["off", "baked"])
def test_mmd_parser_reads_what_we_wrote_frame_for_frame(tmp_path, leg_ik):
    m = build_motion(MOVES[5])
    path = tmp_path / "dance.vmd"
    write_vmd(path, m, leg_ik=leg_ik)
    parsed = mmd_parser(path)
    meta = parsed["metadata"]
    assert meta["magic"] == "Vocaloid Motion Data 0002"
    assert meta["name"] == "Furitsuke"
    assert meta["morphCount"] == 0 and meta["cameraCount"] == 0
    F = m.n_frames
    want_bones = set(KEYED) | (set(IK_BONES) if leg_ik == "baked" else set())
    by_bone: dict[str, list] = {}
    for name, frame, pos, rot, interp in parsed["motions"]:
        by_bone.setdefault(name, []).append((frame, pos, rot, interp))
    assert set(by_bone) == want_bones
    rig = mmd.standard_rig()
    pose = mmd.canonical_to_rig(m, rig)
    world, _ = mmd.rig_fk(pose)
    for name, keys in by_bone.items():
        frames = np.array([k[0] for k in keys])
        assert np.array_equal(frames, np.arange(F)), name  # 30 fps, every frame, frame 0 first
        pos = np.array([k[1] for k in keys])  # right-handed MMD units
        rot = np.array([k[2] for k in keys])
        assert all(k[3] == list(linear_interpolation()) for k in keys)
        j = rig.index(name)
        if name in KEYED:
            want_rot = pose.rot[:, j]
            dots = np.abs(np.sum(rot * want_rot, axis=1))
            assert dots.min() > 1 - 1e-6, name
            assert np.allclose(pos * mmd.MMD_UNIT, pose.trans[:, j], atol=1e-5), name
    if leg_ik == "baked":
        # The parser's right-handed 足ＩＫ offsets put the IK bone on our ankle, every frame.
        for side, cs in (("左", "Left"), ("右", "Right")):
            ik = np.array([k[1] for k in by_bone[mmd.leg_ik_name(side)]]) * mmd.MMD_UNIT
            ankle = world[:, rig.index(f"{side}足首")]
            assert np.abs(rig.rest[rig.index(mmd.leg_ik_name(side))] + ik - ankle).max() < 1e-5


def test_mmd_parser_sees_the_arms_lowered_into_the_a_stance(tmp_path):
    """A canonical T-pose written for a 37° rig: the parser's 左腕 rotation lifts the
    rig's A-stance arm back to horizontal (ours: +X); 右腕 to -X."""
    from engine.motion.skeleton import rest_motion

    path = tmp_path / "tpose.vmd"
    write_vmd(path, rest_motion(3), arm_angle=37.0)
    rot = {name: np.array(r) for name, frame, p, r, _ in mmd_parser(path)["motions"] if frame == 0}
    for side, sign in (("左", 1.0), ("右", -1.0)):
        a_stance = np.array([sign * np.cos(np.radians(37)), -np.sin(np.radians(37)), 0.0])
        up = quat.apply(rot[f"{side}腕"], a_stance)
        assert np.allclose(up, [sign, 0, 0], atol=1e-6), (side, up)
        assert abs(2 * np.degrees(np.arccos(min(1.0, abs(rot[f"{side}腕"][3])))) - 37.0) < 1e-3


@pytest.mark.parametrize("leg_ik", ["off", "baked"])
def test_round_trip_within_1cm(tmp_path, leg_ik):
    """Export, import: world joint positions of the canonical figure agree within 1 cm, every frame."""
    for m in (wild_motion(), build_motion(MOVES[0]), build_motion(MOVES[11])):
        path = tmp_path / "rt.vmd"
        write_vmd(path, m, leg_ik=leg_ik)
        back, info = load_vmd_canonical_with_info(path)
        assert back.fps == 30.0
        assert positions_error(resample(m, 30), back).max() < 0.01


@pytest.mark.realdata
@pytest.mark.parametrize("take", ["cmu_cgspeed/05_20-daz.bvh", "bandai_namco/dataset-1_dance-short_normal_001.bvh"])
@pytest.mark.parametrize("leg_ik", ["off", "baked"])
def test_round_trip_within_1cm_on_real_takes(tmp_path, motions_dir, take, leg_ik):
    from engine.formats.takes import load_canonical

    m = load_canonical(motions_dir / take)  # 120 fps (CMU) and 30 fps (Bandai Namco)
    path = tmp_path / "rt.vmd"
    write_vmd(path, m, leg_ik=leg_ik)
    back, _ = load_vmd_canonical_with_info(path)
    assert back.n_frames == round(m.n_frames * 30 / m.fps)  # played at 30, not 120 frames to the second
    assert positions_error(resample(m, 30), back).max() < 0.01


def test_high_frame_rates_are_retimed_not_played_slow(tmp_path):
    m = wild_motion(n=240, fps=120.0)
    path = tmp_path / "fast.vmd"
    write_vmd(path, m)
    data = read_vmd(path)
    assert data.n_frames == 60  # 2 s at 30 fps
    back, _ = load_vmd_canonical_with_info(path)
    assert abs(back.duration - m.duration) < 1e-9


def test_sections_and_ik_record_read_by_pypmxvmd(tmp_path):
    """An independent reader finds the zero morph/camera/light/shadow sections and, for
    leg IK off, one record at frame 0 turning the four leg IK bones off (on when baked)."""
    pypmxvmd = pytest.importorskip("pypmxvmd", reason="pip install pypmxvmd (in the test extras)")
    for leg_ik, state in (("off", False), ("baked", True)):
        path = tmp_path / f"{leg_ik}.vmd"
        write_vmd(path, build_motion(MOVES[2]), leg_ik=leg_ik)
        v = pypmxvmd.load_vmd(str(path))
        assert len(v.morph_frames) == len(v.camera_frames) == len(v.light_frames) == len(v.shadow_frames) == 0
        assert len(v.ik_frames) == 1 and v.ik_frames[0].frame_number == 0
        assert {b.bone_name: b.ik_enabled for b in v.ik_frames[0].ik_bones} == {n: state for n in IK_BONES}
        assert {f.bone_name for f in v.bone_frames} >= set(KEYED)


def _independent_vmd(path, frames):
    """A VMD written by PyPI pypmxvmd: ``frames`` = [(bone, frame, position (units), euler degrees xyz)]."""
    pypmxvmd = pytest.importorskip("pypmxvmd", reason="pip install pypmxvmd (in the test extras)")
    from pypmxvmd.common.models.vmd import VmdBoneFrame, VmdMotion

    v = VmdMotion()
    v.header.version = 2
    v.header.model_name = "test"
    v.bone_frames = [VmdBoneFrame(bone_name=b, frame_number=f, position=list(p), rotation=list(e))
                     for b, f, p, e in frames]
    pypmxvmd.save_vmd(v, str(path))


def test_a_vmd_from_an_independent_writer_imports_correctly(tmp_path):
    """pypmxvmd writes: センター 10 units towards MMD's -Z (the model's front) over 30 frames,
    and 左ひじ turned 90° about MMD's +Y from frame 0. Expected, worked out here in MMD's own
    axes with scipy: the hips travel 0.8 m × (our leg / the rig's leg) forward (our +Z), and the
    left forearm points where R_y(90°) takes the rig's rest forearm, mirrored into our axes."""
    path = tmp_path / "independent.vmd"
    _independent_vmd(path, [
        ("センター", 0, (0, 0, 0), (0, 0, 0)), ("センター", 30, (0, 0, -10), (0, 0, 0)),
        ("左ひじ", 0, (0, 0, 0), (0, 90, 0)), ("左ひじ", 30, (0, 0, 0), (0, 90, 0)),
    ])
    back, _ = load_vmd_canonical_with_info(path)
    assert back.n_frames == 31
    pos = back.world_positions()
    rig = mmd.standard_rig()
    s = mmd.CANONICAL_LEG / rig.leg_length()
    travel = pos[30, J["Hips"]] - pos[0, J["Hips"]]
    assert np.allclose(travel, [0, 0, 10 * 0.08 * s], atol=1e-5)
    assert np.allclose(pos[15, J["Hips"]] - pos[0, J["Hips"]], travel / 2, atol=1e-5)  # linear curve
    rest_m = {n: rig.rest[rig.index(n)] * np.array([1, 1, -1]) / mmd.MMD_UNIT for n in ("左ひじ", "左手首")}
    fore_m = Rotation.from_euler("y", 90, degrees=True).apply(rest_m["左手首"] - rest_m["左ひじ"])
    want = fore_m * np.array([1, 1, -1])
    got = pos[:, J["LeftHand"]] - pos[:, J["LeftForeArm"]]
    got /= np.linalg.norm(got, axis=1, keepdims=True)
    assert np.allclose(got, want / np.linalg.norm(want), atol=1e-5)
    assert got[0, 2] > 0.7  # the hand came forward, in front of the elbow


def test_leg_ik_puts_the_ankles_on_their_targets(tmp_path):
    """A VMD driving the legs by 足ＩＫ only (FK legs at rest): after import each ankle is on
    its target, the knee bends forward, and the thigh and shin keep their lengths."""
    path = tmp_path / "ik.vmd"
    _independent_vmd(path, [
        ("センター", 0, (0, -3, 0), (0, 0, 0)),  # crouch 24 cm
        ("左足ＩＫ", 0, (0, 0, -2), (0, 0, 0)),  # left foot 16 cm forward
        ("右足ＩＫ", 0, (0, 0, 0), (0, 0, 0)),
    ])
    rig = mmd.standard_rig()
    data = read_vmd(path)
    pose = data.pose(rig)
    pos, _ = mmd.rig_fk(pose)
    for side, off in (("左", (0, 0, -2)), ("右", (0, 0, 0))):
        target = rig.rest[rig.index(mmd.leg_ik_name(side))] + mmd.from_mmd_position(off)
        ankle, knee, hip = (pos[0, rig.index(f"{side}{b}")] for b in ("足首", "ひざ", "足"))
        assert np.linalg.norm(ankle - target) < 1e-6, side
        for a, b, upper, lower in ((hip, knee, "足", "ひざ"), (knee, ankle, "ひざ", "足首")):
            rest_len = np.linalg.norm(rig.rest[rig.index(f"{side}{lower}")] - rig.rest[rig.index(f"{side}{upper}")])
            assert abs(np.linalg.norm(a - b) - rest_len) < 1e-6
        mid = 0.5 * (hip + ankle)
        assert knee[2] > mid[2] + 0.02, side  # bent forward (our +Z), not backward
    # The same file with IK switched off is FK: ankles stay under the crouched hips.
    pose_fk = mmd.RigPose(rig=rig, rot=pose.rot * 0 + quat.IDENTITY, trans=pose.trans, fps=30.0)
    pos_fk, _ = mmd.rig_fk(pose_fk)
    assert pos_fk[0, rig.index("左足首"), 1] < rig.rest[rig.index("左足首"), 1]


def test_bezier_interpolation_follows_the_curve_on_the_later_key():
    from engine.formats.vmd import BoneTrack, bezier_factor

    # Linear control points give t back; an ease-in curve stays below the line.
    t = np.linspace(0, 1, 11)
    assert np.allclose(bezier_factor(np.array([20, 20, 107, 107.0]), t), t, atol=2e-3)
    ease_in = bezier_factor(np.array([127, 0, 127, 127.0]), t)
    assert np.all(ease_in[1:-1] < t[1:-1])
    curves = np.zeros((2, 4, 4))
    curves[1] = [127, 0, 127, 127]
    track = BoneTrack(frames=np.array([0, 10]), pos=np.array([[0, 0, 0], [10.0, 0, 0]]),
                      rot=np.tile(quat.IDENTITY, (2, 1)), curves=curves)
    p, _ = sample_track(track, 12)
    assert np.allclose(p[[0, 10, 11], 0], [0, 10, 10], atol=1e-9)  # holds the last key after it
    assert 0 < p[5, 0] < 5


def test_a_model_gives_the_rest_pose_and_leg_length(tmp_path):
    """A PMX with longer legs and arms 30° down: the VMD keys are relative to that rest (the
    T-pose lifts the arms 30°, as the parser reads it), and the round trip on it is within 1 cm."""
    pmx_path = _bones_only_pmx(tmp_path / "model.pmx", arm_angle=30.0, leg_scale=1.2)
    rig = mmd.rig_from_model(pmx_path)
    assert abs(rig.leg_length() - 1.2 * mmd.standard_rig().leg_length()) < 1e-4
    m = wild_motion()
    path = tmp_path / "model.vmd"
    write_vmd(path, m, model=pmx_path)
    back, _ = load_vmd_canonical_with_info(path, model=pmx_path)
    assert positions_error(m, back).max() < 0.01
    from engine.motion.skeleton import rest_motion

    write_vmd(path, rest_motion(2), model=pmx_path)
    keys = {(n, f): r for n, f, p, r, _ in mmd_parser(path)["motions"]}
    lift = 2 * np.degrees(np.arccos(min(1.0, abs(keys[("左腕", 0)][3]))))
    assert abs(lift - 30.0) < 0.05


def test_a_pmd_model_reads_like_the_rig_it_was_made_from(tmp_path):
    path = _bones_only_pmd(tmp_path / "model.pmd", arm_angle=25.0)
    rig, want = mmd.rig_from_model(path), mmd.standard_rig(25.0)
    assert rig.names == want.names and np.array_equal(rig.parents, want.parents)
    assert np.abs(rig.rest - want.rest).max() < 1e-6


def test_a_pmd_models_rotation_grants_are_read_as_pmx_writes_them(tmp_path):
    """PMD keeps a grant in the bone's kind: 5 (回転影響下) turns with the bone in its IK field, 9
    (回転連動) with the one in its tail field by the IK field's percent. A bone in the figure's chain
    granted so moves with its source, as in MMD; before, a PMD model had no grants at all."""
    from engine.formats.pmx import read_model

    path = _bones_only_pmd(tmp_path / "model.pmd", arm_angle=25.0,
                           grants={"上半身2": ("上半身", 1.0), "右ひじ": ("右腕", 0.5)})
    bones = {b.name: b for b in read_model(path).bones}
    names = [b.name for b in read_model(path).bones]
    assert bones["上半身2"].grant == (names.index("上半身"), 1.0)
    assert bones["右ひじ"].grant == (names.index("右腕"), 0.5)
    assert bones["左ひじ"].grant is None
    rig = mmd.rig_from_model(path)
    at = {n: i for i, n in enumerate(rig.names)}
    assert rig.grants[at["上半身2"]] == (at["上半身"], 1.0)
    assert rig.grants[at["右ひじ"]] == (at["右腕"], 0.5)


def _header_model_name(path) -> bytes:
    return Path(path).read_bytes()[30:50]


@pytest.mark.parametrize("name, want", [("初音ミク", "初音ミク"),
                                        # 25 bytes in Shift-JIS: 19 fit, the 20th is half of テ
                                        ("aＰＭＸモデル改変版テスト", "aＰＭＸモデル改変版")])
def test_the_vmd_carries_the_models_name(tmp_path, name, want):
    """MMD expects a VMD to name the model it was made for: with ``model=`` the header's 20-byte
    Shift-JIS field holds the PMX's Japanese name (cut at a character, never inside one), as
    three.js's parser reads it; without a model it stays "Furitsuke"."""
    pmx_path = _bones_only_pmx(tmp_path / "model.pmx", arm_angle=30.0, leg_scale=1.0, name=name, name_en="Miku")
    path = tmp_path / "dance.vmd"
    export_motion(path, build_motion(MOVES[2]), "vmd", model=str(pmx_path))
    assert _header_model_name(path) == want.encode("cp932").ljust(20, b"\0")
    assert mmd_parser(path)["metadata"]["name"] == want
    assert read_vmd(path).model_name == want and not read_vmd(path).warnings

    pmd_path = _bones_only_pmd(tmp_path / "model.pmd", arm_angle=30.0, name="鏡音リン")
    write_vmd(path, build_motion(MOVES[2]), model=pmd_path)
    assert _header_model_name(path).rstrip(b"\0").decode("cp932") == "鏡音リン"
    write_vmd(path, build_motion(MOVES[2]), model=pmd_path, model_name="指定")  # given: it wins
    assert _header_model_name(path).rstrip(b"\0").decode("cp932") == "指定"
    write_vmd(path, build_motion(MOVES[2]))
    assert _header_model_name(path).rstrip(b"\0") == b"Furitsuke"
