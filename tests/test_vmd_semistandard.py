"""足IK親 and 肩P, the semi-standard bones real dances key, act on a VMD import, with a model
and on the standard rig; keys for bones the rig lacks are ignored with one warning.

The expected positions are worked out here, in MMD's own axes and units with scipy, from
the rest positions and the keys written into the file: what MMD does with a bone hierarchy
(a child at ``parent position + R_parent · rest offset``), not our forward kinematics.
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from engine.formats import mmd
from engine.formats.vmd import load_vmd_canonical_with_info, read_vmd
from engine.motion.skeleton import J

from mmd_models import bones_only_pmx, hand_vmd

ZERO, IDENT = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)
N = 31  # frames 0..30: rest at 0, the keyed pose at 30, linear between


def _rest_mmd(rig: mmd.Rig) -> dict[str, np.ndarray]:
    return {n: mmd.to_mmd_position(rig.rest[i]) for i, n in enumerate(rig.names)}


def _canonical(motion, joint: str) -> np.ndarray:
    return motion.world_positions()[:, J[joint]]


def _to_canonical(rig: mmd.Rig, p_mmd) -> np.ndarray:
    """MMD units -> our metres, scaled onto the canonical figure (the rig is the standard one's shape)."""
    return mmd.from_mmd_position(p_mmd) * (mmd.CANONICAL_LEG / rig.leg_length())


def _ramp(key_rot: Rotation, key_pos, t: np.ndarray):
    """The linear curve from rest at frame 0 to the key at frame 30: slerp and lerp by ``t``."""
    rots = Rotation.from_rotvec(np.outer(t, key_rot.as_rotvec()))
    return rots, np.outer(t, key_pos)


# 足IK親: moved 2 units up and 3 back (MMD's +Z is behind a model facing -Z), tilted 20° about X,
# and turned 25° about Y: the foot target lifts, steps back and swings about the floor point.
IK_PARENT_POS = np.array([0.0, 2.0, 3.0])
IK_PARENT_ROT = Rotation.from_euler("YX", [25.0, 20.0], degrees=True)
SHOULDER_P_ROT = Rotation.from_euler("Z", 30.0, degrees=True)  # the left shoulder raised 30°


def _dance(path, side: str = "左"):
    """A VMD keying 足IK親 and 肩P of ``side`` (rest at frame 0, the pose at 30), 足ＩＫ at rest."""
    keys = []
    for s, _ in mmd.SIDES:
        keys += [(mmd.leg_ik_name(s), f, ZERO, IDENT) for f in (0, 30)]
    keys += [(f"{side}足IK親", 0, ZERO, IDENT),
             (f"{side}足IK親", 30, tuple(IK_PARENT_POS), tuple(IK_PARENT_ROT.as_quat())),
             (f"{side}肩P", 0, ZERO, IDENT),
             (f"{side}肩P", 30, ZERO, tuple(SHOULDER_P_ROT.as_quat()))]
    return hand_vmd(path, keys)


def _expected_foot(rig: mmd.Rig, side: str):
    """Where MMD puts the ankle (on 足ＩＫ, which 足IK親 carries) and the toe (pointing at
    つま先ＩＫ, carried the same way), per frame, MMD units."""
    r = _rest_mmd(rig)
    t = np.arange(N) / 30.0
    R, T = _ramp(IK_PARENT_ROT, IK_PARENT_POS, np.minimum(t, 1.0))
    P = r[mmd.leg_ik_name(side)] * np.array([1.0, 0.0, 1.0])  # 足IK親: on the floor below 足ＩＫ
    ankle = P + T + R.apply(r[mmd.leg_ik_name(side)] - P)
    toe_target = P + T + R.apply(r[mmd.toe_ik_name(side)] - P)
    toe_len = np.linalg.norm(r[f"{side}つま先"] - r[f"{side}足首"])
    d = toe_target - ankle
    return ankle, ankle + toe_len * d / np.linalg.norm(d, axis=1, keepdims=True)


def _expected_arm(rig: mmd.Rig, side: str, shoulder_c: bool = True):
    """腕 and 手首 per frame, MMD units: 肩P turns 肩 about its pivot; with 肩C (-1 × 肩P) the arm
    keeps its world orientation and only its root moves; without 肩C the whole arm turns."""
    r = _rest_mmd(rig)
    t = np.arange(N) / 30.0
    R, _ = _ramp(SHOULDER_P_ROT, ZERO, t)
    sh, arm, wrist = r[f"{side}肩"], r[f"{side}腕"], r[f"{side}手首"]
    arm_now = sh + R.apply(arm - sh)
    wrist_now = arm_now + (wrist - arm) if shoulder_c else sh + R.apply(wrist - sh)
    return arm_now, wrist_now


def _check(rig, motion, side: str, *, shoulder_c: bool = True, tol: float = 1e-4):
    c = "Left" if side == "左" else "Right"
    ankle, toe = _expected_foot(rig, side)
    arm, wrist = _expected_arm(rig, side, shoulder_c)
    worst = {}
    for joint, want in ((f"{c}Foot", ankle), (f"{c}ToeBase", toe), (f"{c}Arm", arm), (f"{c}Hand", wrist)):
        worst[joint] = float(np.linalg.norm(_canonical(motion, joint) - _to_canonical(rig, want), axis=1).max())
    assert max(worst.values()) < tol, worst  # metres, the worst frame of each joint
    # The keyed movement is large, so following it is not an accident of small numbers.
    moved = np.linalg.norm(_canonical(motion, f"{c}Foot")[30] - _canonical(motion, f"{c}Foot")[0])
    assert moved > 0.2, moved


@pytest.mark.parametrize("side", ["左", "右"])
def test_ik_parent_and_shoulder_p_act_on_the_standard_rig(tmp_path, side):
    """No model: the standard rig carries 足IK親 (under 全ての親, on the floor below the ankle) and
    肩P/肩C, so the ankle lands on the target 足IK親 carries and the arm's root rides the shoulder."""
    rig = mmd.standard_rig()
    motion, info = load_vmd_canonical_with_info(_dance(tmp_path / "d.vmd", side))
    assert motion.n_frames == N
    _check(rig, motion, side)
    assert not [w for w in info.warnings if "ignored" in w], info.warnings


def test_ik_parent_and_shoulder_p_act_on_a_model_that_has_them(tmp_path):
    """A PMX with 足IK親 and 肩P/肩C (肩C granted -1 × 肩P, read from the file's grant data)."""
    pmx = bones_only_pmx(tmp_path / "m.pmx", ik_parents=True, shoulder_p=True)
    rig = mmd.rig_from_model(pmx)
    motion, info = load_vmd_canonical_with_info(_dance(tmp_path / "d.vmd"), model=pmx)
    _check(rig, motion, "左")
    assert rig.grants[rig.index("左肩C")] == (rig.index("左肩P"), -1.0)
    assert not [w for w in info.warnings if "ignored" in w], info.warnings


def test_on_a_model_with_shoulder_p_but_no_shoulder_c_the_arm_follows(tmp_path):
    pmx = bones_only_pmx(tmp_path / "m.pmx", ik_parents=True, shoulder_p=True, shoulder_c=False)
    rig = mmd.rig_from_model(pmx)
    motion, _ = load_vmd_canonical_with_info(_dance(tmp_path / "d.vmd"), model=pmx)
    _check(rig, motion, "左", shoulder_c=False)
    assert not rig.has("左肩C")


def test_a_model_without_them_ignores_their_keys_and_says_so(tmp_path):
    """As MMD does on such a model: the feet stay on the unmoved 足ＩＫ, the arm stays; one warning
    names the two bones and their keys."""
    pmx = bones_only_pmx(tmp_path / "m.pmx", ik_parents=False, shoulder_p=False)
    rig = mmd.rig_from_model(pmx)
    assert not rig.has("左足IK親") and not rig.has("左肩P")
    motion, info = load_vmd_canonical_with_info(_dance(tmp_path / "d.vmd"), model=pmx)
    foot = _canonical(motion, "LeftFoot")
    assert np.abs(foot - foot[0]).max() < 1e-6
    (warning,) = [w for w in info.warnings if w.code == "vmd.dropped_bones"]
    assert warning.params["keys"] == 4 and warning.params["count"] == 2
    assert "左足IK親 (2)" in warning and "左肩P (2)" in warning


def test_keys_for_body_bones_the_rig_lacks_are_named_in_one_warning(tmp_path):
    """Fingers, eyes, hair and the like are what most real dances key for a model's extras: ignored
    without a word. A body bone the rig lacks (上半身3, 腰キャンセル on a rig without it) is named."""
    keys = [("センター", 0, ZERO, IDENT)]
    keys += [("左親指０", f, ZERO, IDENT) for f in range(5)]
    keys += [("上半身3", f, ZERO, IDENT) for f in range(3)]
    keys += [("操作中心", 0, ZERO, IDENT), ("両目", 0, ZERO, IDENT), ("前髪1", 0, ZERO, IDENT)]
    path = hand_vmd(tmp_path / "d.vmd", keys)
    _, info = load_vmd_canonical_with_info(path)
    (warning,) = [w for w in info.warnings if w.code == "vmd.dropped_bones"]
    assert warning.params == {"path": path, "keys": 3, "count": 1, "bones": "上半身3 (3)"}
    assert str(path) in warning


def test_a_dance_keying_only_extras_the_rig_lacks_warns_of_nothing(tmp_path):
    keys = [("センター", 0, ZERO, IDENT), ("左中指１", 0, ZERO, IDENT), ("右目", 3, ZERO, IDENT),
            ("髪_1", 2, ZERO, IDENT), ("スカート前", 1, ZERO, IDENT), ("ネクタイ", 0, ZERO, IDENT)]
    _, info = load_vmd_canonical_with_info(hand_vmd(tmp_path / "d.vmd", keys))
    assert not [w for w in info.warnings if w.code == "vmd.dropped_bones"]


def test_twist_bones_and_the_waist_cancel_act_on_the_standard_rig(tmp_path):
    """The other semi-standard bones dances key and the standard rig carries: 腕捩 twists the
    bent forearm about the upper arm's axis (a fixed-axis bone: dances key it about that axis),
    手捩 the hand about the forearm's, 腰キャンセル turns the (FK) leg about the hip."""
    from engine.motion import quat
    from engine.motion.skeleton import forward_kinematics

    rig = mmd.standard_rig()
    r = _rest_mmd(rig)
    bend = Rotation.from_euler("Y", 60.0, degrees=True)
    arm_twist = Rotation.from_rotvec(np.radians(40.0) * _unit(r["左ひじ"] - r["左腕"]))
    hand_twist = Rotation.from_rotvec(np.radians(50.0) * _unit(r["右手首"] - r["右ひじ"]))
    hip = Rotation.from_euler("XZ", [20.0, 35.0], degrees=True)
    path = hand_vmd(tmp_path / "d.vmd", [("左ひじ", 0, ZERO, tuple(bend.as_quat())),
                                         ("左腕捩", 0, ZERO, tuple(arm_twist.as_quat())),
                                         ("右手捩", 0, ZERO, tuple(hand_twist.as_quat())),
                                         ("腰キャンセル左", 0, ZERO, tuple(hip.as_quat()))])
    motion, info = load_vmd_canonical_with_info(path)
    wrist = r["左ひじ"] + (arm_twist * bend).apply(r["左手首"] - r["左ひじ"])
    ankle = r["左足"] + hip.apply(r["左足首"] - r["左足"])
    for joint, want in (("LeftHand", wrist), ("LeftFoot", ankle)):
        assert np.linalg.norm(_canonical(motion, joint)[0] - _to_canonical(rig, want)) < 1e-6, joint
    moved = np.linalg.norm(_canonical(motion, "LeftHand")[0] - _to_canonical(rig, r["左ひじ"] + bend.apply(
        r["左手首"] - r["左ひじ"])))
    assert moved > 0.05, moved  # the twist, not the bend alone, put the wrist there
    # The hand's world rotation is the twist (in our axes), times its rest correction.
    _, wrot = forward_kinematics(motion.skeleton, motion.root_pos, motion.local_rot)
    hand_rest = mmd.rest_corrections(rig)["右手首"]
    got = quat.mul(wrot[0, J["RightHand"]], quat.conj(hand_rest))
    want_q = mmd.from_mmd_rotation(hand_twist.as_quat())
    assert abs(np.dot(got, want_q)) > 1 - 1e-9
    assert not [w for w in info.warnings if w.code == "vmd.dropped_bones"]


def _unit(v):
    return v / np.linalg.norm(v)


def test_library_import_prints_the_dropped_keys_warning(tmp_path, capsys):
    from engine.cli import main

    keys = [("センター", f, (0.0, 0.0, -0.1 * f), IDENT) for f in range(0, 121, 10)]
    keys += [("上半身3", f, ZERO, IDENT) for f in range(0, 121, 40)]
    path = hand_vmd(tmp_path / "d.vmd", keys)
    assert main(["library", "import", "--db", str(tmp_path / "lib.sqlite"), str(path), "--bpm", "120"]) == 0
    err = capsys.readouterr().err
    assert err.count("were ignored") == 1 and "上半身3 (4)" in err, err


def test_a_models_own_bone_in_the_chain_is_kept_and_plays(tmp_path):
    """A model with 上半身3 between 上半身2 and the neck and shoulders (as some models have): a key
    on it turns the head about its pivot; the rig keeps it (and any bone above a standard one)."""
    std = mmd.standard_rig()
    pos = {n: std.rest[i] for i, n in enumerate(std.names)}
    parent = {n: (std.names[std.parents[i]] if std.parents[i] >= 0 else None) for i, n in enumerate(std.names)}
    pos["上半身3"], parent["上半身3"] = 0.5 * (pos["上半身2"] + pos["首"]), "上半身2"
    pos["センター2"], parent["センター2"] = pos["センター"], "センター"  # a maker's own name
    parent["グルーブ"] = "センター2"
    for child in ("首", "左肩P", "右肩P"):
        parent[child] = "上半身3"
    rig = mmd.build_rig(pos, parent, grants={std.names[j]: (std.names[s], r) for j, (s, r) in std.grants.items()})
    assert rig.has("上半身3") and rig.has("センター2")
    turn = Rotation.from_euler("Z", 40.0, degrees=True)
    path = hand_vmd(tmp_path / "d.vmd", [("上半身3", 0, ZERO, tuple(turn.as_quat())),
                                         ("センター2", 0, (0.0, 0.0, -5.0), IDENT)])
    data = read_vmd(path)
    pose = data.pose(rig)
    world, _ = mmd.rig_fk(pose)
    r = _rest_mmd(rig)
    want_head = r["上半身3"] + turn.apply(r["頭"] - r["上半身3"]) + np.array([0.0, 0.0, -5.0])
    assert np.allclose(mmd.to_mmd_position(world[0, rig.index("頭")]), want_head, atol=1e-6)
    assert data.dropped_keys(rig) == {}


# ---------------------------------------------------------------------------
# Against an independent player: three.js r160 (MMDLoader, CCDIKSolver, grants) in node
# ---------------------------------------------------------------------------
ENDS = {"左足首": "LeftFoot", "右足首": "RightFoot", "左手首": "LeftHand", "右手首": "RightHand"}


def _random_dance(path, seed: int = 7, seconds: int = 6):
    """A dance keying what real ones key, every 10 frames (linear curves): センター travelling and
    bobbing, both 足ＩＫ stepping, both 足IK親 carrying the foot targets (up to 28 cm, turned up to
    30° about Y and 12° about X), both 肩P turning up to 25°, the arms and the upper body turning.

    Kept where any correct IK solver lands on the target: the hips 13-19 cm down, so every target
    is within 85% of the leg's reach (three.js's CCD, its knee clamped to X by Euler angles, stops
    short of targets nearer full stretch: 3.8 cm at 90% with the hips 8 cm higher, where the
    analytic solve is exact), and 腰 unkeyed (three.js solves IK before its
    grants, so a keyed 腰 would move 腰キャンセル's legs off their targets: docs/three-mmd-quirks.md)."""
    rng = np.random.default_rng(seed)
    frames = range(0, 30 * seconds + 1, 10)
    keys = []

    def rot(*degrees_xyz):
        return tuple(Rotation.from_euler("XYZ", degrees_xyz, degrees=True).as_quat())

    for f in frames:
        u = lambda a: float(rng.uniform(-a, a))  # noqa: E731
        keys.append(("センター", f, (u(0.6), -2.0 + u(0.4), u(0.6)), IDENT))
        keys.append(("上半身", f, ZERO, rot(u(10), u(15), u(8))))
        for s in ("左", "右"):
            keys.append((mmd.leg_ik_name(s), f, (u(0.8), abs(u(1.0)), u(0.8)), rot(0, u(15), 0)))
            keys.append((f"{s}足IK親", f, (u(1.5), abs(u(1.2)), u(3.0)), rot(u(12), u(30), 0)))
            keys.append((f"{s}肩P", f, ZERO, rot(u(10), u(10), u(25))))
            keys.append((f"{s}腕", f, ZERO, rot(u(30), u(30), u(40))))
            keys.append((f"{s}ひじ", f, ZERO, rot(0, u(60), 0)))
    return hand_vmd(path, keys)


def _against_three(pmx, vmd, model=None):
    """Per-frame distance, metres, of our imported canonical ankles and wrists (scaled back to the
    rig's size) from three.js's, ``{bone: (F,)}``; prints the median, p95 and max in cm."""
    from export_readers import three_bone_positions

    motion, _ = load_vmd_canonical_with_info(vmd, model=model)
    rig = mmd.rig_from_model(model) if model is not None else mmd.standard_rig()
    played = three_bone_positions(pmx, vmd, list(ENDS), motion.n_frames)
    ours = motion.world_positions() * (rig.leg_length() / mmd.CANONICAL_LEG)
    err = {b: np.linalg.norm(ours[:, J[c]] - played[b], axis=1) for b, c in ENDS.items()}
    for group, bones in (("ankles", ("左足首", "右足首")), ("wrists", ("左手首", "右手首"))):
        e = np.concatenate([err[b] for b in bones]) * 100
        print(f"{'with' if model is not None else 'without'} the model, {group} vs three.js: median "
              f"{np.median(e):.2f} cm, p95 {np.percentile(e, 95):.2f} cm, max {e.max():.2f} cm")
    return err


@pytest.mark.parametrize("with_model", [True, False], ids=["with-model", "standard-rig"])
def test_ik_parent_and_shoulder_p_play_as_three_js_plays_them(tmp_path, with_model):
    """Within 1 cm at every frame. With the model: a PMX with 足IK親 and 肩P/肩C (arms 30° down),
    read by us as the model; without: our standard rig (three.js plays it on a PMX built from it)."""
    pmx = bones_only_pmx(tmp_path / "m.pmx", arm_angle=30.0 if with_model else mmd.DEFAULT_ARM_ANGLE,
                         ik_parents=True, shoulder_p=True)
    err = _against_three(pmx, _random_dance(tmp_path / "d.vmd"), model=pmx if with_model else None)
    worst = {b: (float(e.max()), int(e.argmax())) for b, e in err.items()}
    assert max(w for w, _ in worst.values()) < 0.01, worst
