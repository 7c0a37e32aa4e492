"""The independent-player harness (three.js r160 in node, tests/readers/mmd_play.mjs) checked against
answers worked out by hand, so that the tests built on it cannot pass for an empty reason: a rest
pose, one rotated bone with its interpolation, leg IK reaching its target (and not, with IK off or
switched off by the IK record), 肩P cancelled below 肩C by its grant, 足IK親 carrying the foot."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from engine.formats import mmd

from export_readers import three_bone_positions
from mmd_models import bones_only_pmx, hand_vmd

ENDS = ["左足首", "右足首", "左手首", "右手首"]
IDENTITY = (0.0, 0.0, 0.0, 1.0)
ZERO = (0.0, 0.0, 0.0)


def _mmd_rest(rig: mmd.Rig, name: str) -> np.ndarray:
    """A bone's rest position in MMD's own (left-handed) units, where the hand-worked answers live."""
    return mmd.to_mmd_position(rig.rest[rig.index(name)])


def _quat_z(degrees: float) -> tuple:
    return tuple(Rotation.from_euler("z", degrees, degrees=True).as_quat())


@pytest.fixture
def model(tmp_path):
    return bones_only_pmx(tmp_path / "model.pmx", arm_angle=30.0, leg_scale=1.1)


def test_the_rest_pose_plays_at_the_models_rest(tmp_path, model):
    rig = mmd.rig_from_model(model)
    vmd = hand_vmd(tmp_path / "rest.vmd", [("センター", 0, ZERO, IDENTITY), ("センター", 4, ZERO, IDENTITY)])
    got = three_bone_positions(model, vmd, ENDS + ["頭"], 5)
    for b, p in got.items():
        assert p.shape == (5, 3)
        assert np.abs(p - rig.rest[rig.index(b)]).max() < 1e-5, b


def test_one_rotated_bone_moves_the_wrist_as_forward_kinematics_by_hand(tmp_path, model):
    """左腕 keyed at rest on frame 0 and 40° about MMD's Z on frame 10 (linear curve): the wrist
    turns about the shoulder joint by 0°, 20°, 40°, and holds after the last key; the other wrist stays."""
    rig = mmd.rig_from_model(model)
    vmd = hand_vmd(tmp_path / "arm.vmd", [("左腕", 0, ZERO, IDENTITY), ("左腕", 10, ZERO, _quat_z(40.0))])
    got = three_bone_positions(model, vmd, ["左手首", "右手首"], [0, 5, 10, 12])
    arm, wrist = _mmd_rest(rig, "左腕"), _mmd_rest(rig, "左手首")
    for row, angle in enumerate((0.0, 20.0, 40.0, 40.0)):
        want = mmd.from_mmd_position(arm + Rotation.from_euler("z", angle, degrees=True).apply(wrist - arm))
        assert np.linalg.norm(got["左手首"][row] - want) < 5e-4, angle  # three.js's Bézier solve is approximate
    assert np.linalg.norm(got["左手首"][2] - got["左手首"][0]) > 0.2  # it did move
    assert np.abs(got["右手首"] - rig.rest[rig.index("右手首")]).max() < 1e-5


RIGHT_FORWARD = (0.0, 0.0, -1.0)


def _crouch_keys(foot_bone: str):
    """センター 24 cm down; ``foot_bone`` 16 cm forward (MMD's -Z, our +Z), 右足ＩＫ 8 cm forward.

    (Not straight below the hip: CCD cannot bend a straight leg towards a target on its own line,
    docs/three-mmd-quirks.md.)"""
    return [("センター", 0, (0.0, -3.0, 0.0), IDENTITY), (foot_bone, 0, (0.0, 0.0, -2.0), IDENTITY),
            ("右足ＩＫ", 0, RIGHT_FORWARD, IDENTITY)]


def _check_leg_reaches(rig, pos, side: str, target):
    ankle, knee, hip = (pos[f"{side}{b}"][0] for b in ("足首", "ひざ", "足"))
    assert np.linalg.norm(ankle - target) < 1e-3, side
    for a, b, upper, lower in ((hip, knee, "足", "ひざ"), (knee, ankle, "ひざ", "足首")):
        rest = np.linalg.norm(rig.rest[rig.index(f"{side}{lower}")] - rig.rest[rig.index(f"{side}{upper}")])
        assert abs(np.linalg.norm(a - b) - rest) < 1e-5
    assert knee[2] > 0.5 * (hip[2] + ankle[2]) + 0.02, side  # bent forward (our +Z), as a knee bends


LEG_BONES = [f"{s}{b}" for s in ("左", "右") for b in ("足", "ひざ", "足首")]


def test_leg_ik_reaches_its_target_and_ik_off_or_the_ik_record_leaves_fk(tmp_path, model):
    rig = mmd.rig_from_model(model)
    drop = mmd.from_mmd_position((0.0, -3.0, 0.0))
    left_target = rig.rest[rig.index("左足ＩＫ")] + mmd.from_mmd_position((0.0, 0.0, -2.0))
    vmd = hand_vmd(tmp_path / "ik.vmd", _crouch_keys("左足ＩＫ"))
    pos = three_bone_positions(model, vmd, LEG_BONES, 1)
    _check_leg_reaches(rig, pos, "左", left_target)
    _check_leg_reaches(rig, pos, "右", rig.rest[rig.index("右足ＩＫ")] + mmd.from_mmd_position(RIGHT_FORWARD))
    fk = three_bone_positions(model, vmd, LEG_BONES, 1, ik="off")
    for side in ("左", "右"):  # no IK: the straight legs went down with the hips
        assert np.linalg.norm(fk[f"{side}足首"][0] - (rig.rest[rig.index(f"{side}足首")] + drop)) < 1e-5
    # The IK record switches the left leg's IK off: MMD's reading (ik="record") leaves that leg FK,
    # three.js as it is (ik="solver") does not read the record and still solves it.
    off_left = hand_vmd(tmp_path / "ik_off.vmd", _crouch_keys("左足ＩＫ"), [(0, {"左足ＩＫ": False, "右足ＩＫ": True})])
    rec = three_bone_positions(model, off_left, LEG_BONES, 1, ik="record")
    assert np.linalg.norm(rec["左足首"][0] - (rig.rest[rig.index("左足首")] + drop)) < 1e-5
    _check_leg_reaches(rig, rec, "右", rig.rest[rig.index("右足ＩＫ")] + mmd.from_mmd_position(RIGHT_FORWARD))
    ignored = three_bone_positions(model, off_left, LEG_BONES, 1)
    _check_leg_reaches(rig, ignored, "左", left_target)


def test_leg_ik_parent_carries_the_foot(tmp_path):
    model = bones_only_pmx(tmp_path / "ikp.pmx", arm_angle=30.0, ik_parents=True)
    rig = mmd.rig_from_model(model)
    vmd = hand_vmd(tmp_path / "ikp.vmd", _crouch_keys("左足IK親"))
    pos = three_bone_positions(model, vmd, LEG_BONES, 1)
    _check_leg_reaches(rig, pos, "左", rig.rest[rig.index("左足ＩＫ")] + mmd.from_mmd_position((0.0, 0.0, -2.0)))


def test_shoulder_p_turns_the_shoulder_and_shoulder_c_cancels_it_below(tmp_path):
    """左肩P turned 30° about MMD's Z: the arm joint swings about the shoulder, but 肩C's grant (-1 of
    肩P) takes the turn back out, so the arm below keeps its rest direction and the wrist is only carried."""
    model = bones_only_pmx(tmp_path / "shp.pmx", arm_angle=30.0, shoulder_p=True)
    rig = mmd.rig_from_model(model)
    vmd = hand_vmd(tmp_path / "shp.vmd", [("左肩P", 0, ZERO, _quat_z(30.0))])
    got = three_bone_positions(model, vmd, ["左腕", "左手首"], 1)
    sh, arm, wrist = (_mmd_rest(rig, b) for b in ("左肩", "左腕", "左手首"))
    arm_now = sh + Rotation.from_euler("z", 30.0, degrees=True).apply(arm - sh)
    assert np.linalg.norm(got["左腕"][0] - mmd.from_mmd_position(arm_now)) < 1e-4
    assert np.linalg.norm(got["左手首"][0] - mmd.from_mmd_position(arm_now + wrist - arm)) < 1e-4
    assert np.linalg.norm(got["左手首"][0] - rig.rest[rig.index("左手首")]) > 0.01  # it did move
