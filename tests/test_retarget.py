"""Key joints by alias, up axis and units, and retargeting onto the canonical humanoid."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from engine.motion import quat
from engine.formats.bvh import read_bvh, write_bvh
from engine.errors import InputError
from engine.motion.key_joints import find_key_joints
from engine.motion.retarget import retarget, retarget_with_info
from engine.motion.rig import CANONICAL_LEG
from engine.formats.takes import load_canonical
from engine.motion.skeleton import CANONICAL, J, Motion, Skeleton, forward_kinematics

# Source naming styles, in canonical joint order (CANONICAL.names).
_STYLES = {
    "mb": list(CANONICAL.names),
    "mixamo": ["mixamorig:" + n for n in CANONICAL.names],
    "daz": ["hip", "abdomen", "chest", "neck", "head", "lCollar", "lShldr", "lForeArm", "lHand",
            "rCollar", "rShldr", "rForeArm", "rHand", "lThigh", "lShin", "lFoot", "lToe",
            "rThigh", "rShin", "rFoot", "rToe"],
    "max": ["Hips", "lowerback", "Chest", "lowerneck", "Head", "LeftCollar", "LeftShoulder", "LeftElbow",
            "LeftWrist", "RightCollar", "RightShoulder", "RightElbow", "RightWrist", "LeftHip", "LeftKnee",
            "LeftAnkle", "LeftToe", "RightHip", "RightKnee", "RightAnkle", "RightToe"],
    "bandai": ["Hips", "Spine", "Chest", "Neck", "Head", "Shoulder_L", "UpperArm_L", "LowerArm_L", "Hand_L",
               "Shoulder_R", "UpperArm_R", "LowerArm_R", "Hand_R", "UpperLeg_L", "LowerLeg_L", "Foot_L",
               "Toes_L", "UpperLeg_R", "LowerLeg_R", "Foot_R", "Toes_R"],
    "mmd": ["lower body", "upper body", "upper body2", "neck", "head", "shoulder_L", "arm_L", "elbow_L",
            "wrist_L", "shoulder_R", "arm_R", "elbow_R", "wrist_R", "leg_L", "knee_L", "ankle_L", "toe_L",
            "leg_R", "knee_R", "ankle_R", "toe_R"],
    "smpl": ["pelvis", "spine1", "spine2", "neck", "head", "left_collar", "left_shoulder", "left_elbow",
             "left_wrist", "right_collar", "right_shoulder", "right_elbow", "right_wrist", "left_hip", "left_knee",
             "left_ankle", "left_foot", "right_hip", "right_knee", "right_ankle", "right_foot"],
    "unity": ["Hips", "Spine", "UpperChest", "Neck", "Head", "LeftShoulder", "LeftUpperArm", "LeftLowerArm",
              "LeftHand", "RightShoulder", "RightUpperArm", "RightLowerArm", "RightHand", "LeftUpperLeg",
              "LeftLowerLeg", "LeftFoot", "LeftToes", "RightUpperLeg", "RightLowerLeg", "RightFoot", "RightToes"],
    "mmd_ja": ["下半身", "上半身", "上半身2", "首", "頭", "左肩", "左腕", "左ひじ", "左手首", "右肩", "右腕", "右ひじ",
               "右手首", "左足", "左ひざ", "左足首", "左つま先", "右足", "右ひざ", "右足首", "右つま先"],
    "biped": ["Bip01 Pelvis", "Bip01 Spine", "Bip01 Spine1", "Bip01 Neck", "Bip01 Head", "Bip01 L Clavicle",
              "Bip01 L UpperArm", "Bip01 L Forearm", "Bip01 L Hand", "Bip01 R Clavicle", "Bip01 R UpperArm",
              "Bip01 R Forearm", "Bip01 R Hand", "Bip01 L Thigh", "Bip01 L Calf", "Bip01 L Foot", "Bip01 L Toe0",
              "Bip01 R Thigh", "Bip01 R Calf", "Bip01 R Foot", "Bip01 R Toe0"],
}

# role -> canonical joint the role sits on in these generated skeletons
_ROLE_AT = {
    "hips": "Hips", "spine": "Spine", "chest": "Chest", "neck": "Neck", "head": "Head",
    "left_shoulder": "LeftArm", "left_elbow": "LeftForeArm", "left_wrist": "LeftHand",
    "right_shoulder": "RightArm", "right_elbow": "RightForeArm", "right_wrist": "RightHand",
    "left_hip": "LeftUpLeg", "left_knee": "LeftLeg", "left_ankle": "LeftFoot", "left_toe": "LeftToeBase",
    "right_hip": "RightUpLeg", "right_knee": "RightLeg", "right_ankle": "RightFoot", "right_toe": "RightToeBase",
}

# Bones whose canonical direction must equal the source's: (from, to) canonical names.
_BONES = [("Hips", "Spine"), ("Spine", "Chest"), ("Chest", "Neck"), ("Neck", "Head"),
          ("LeftArm", "LeftForeArm"), ("LeftForeArm", "LeftHand"), ("RightArm", "RightForeArm"),
          ("RightForeArm", "RightHand"), ("LeftUpLeg", "LeftLeg"), ("LeftLeg", "LeftFoot"),
          ("RightUpLeg", "RightLeg"), ("RightLeg", "RightFoot"), ("LeftShoulder", "LeftArm")]

_Z_TO_Y = np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])  # +Z up -> +Y up


def _skeleton(style, offsets=None, end_sites=None):
    return Skeleton(names=tuple(_STYLES[style]), parents=CANONICAL.parents,
                    offsets=CANONICAL.offsets if offsets is None else offsets,
                    end_sites=dict(CANONICAL.end_sites) if end_sites is None else end_sites)


def _dance(F=240, fps=60.0, seed=0):
    """Smooth random local rotations (F, 21, 4) and root path, canonical structure, Y-up metres."""
    rng = np.random.default_rng(seed)
    t = np.arange(F) / fps
    rotvec = np.zeros((F, CANONICAL.n_joints, 3))
    for k in range(3):
        amp = rng.uniform(0.1, 0.45, size=(CANONICAL.n_joints, 3))
        freq = rng.uniform(0.3, 1.5, size=(CANONICAL.n_joints, 3))
        ph = rng.uniform(0, 2 * np.pi, size=(CANONICAL.n_joints, 3))
        rotvec += amp * np.sin(2 * np.pi * freq * t[:, None, None] + ph) / 2
    # Elbows and knees bend one way, as hinges do, so their bend plane is defined.
    for name, axis, sign in (("LeftForeArm", 1, -1), ("RightForeArm", 1, 1), ("LeftLeg", 0, 1), ("RightLeg", 0, 1)):
        rotvec[:, J[name]] = 0.0
        rotvec[:, J[name], axis] = sign * (0.6 + 0.5 * np.sin(2 * np.pi * 0.7 * t + rng.uniform(0, 6)))
    rotvec[:, 0] *= 0.4
    rotvec[:, 0, 1] = 0.8 * t  # keep turning
    rot = Rotation.from_rotvec(rotvec.reshape(-1, 3)).as_quat().reshape(F, -1, 4)
    root = np.stack([0.5 * np.sin(t), 0.95 + 0.03 * np.sin(3 * t), 0.3 * t], axis=1)
    return root, rot, fps


def _source(style="mb", *, up="Y", units=1.0, corrections=None, seed=0, F=240):
    """A source Motion in the given style whose world pose is the canonical-structure dance.

    ``corrections`` {joint name: rotation quat} re-expresses the same world pose on a
    skeleton with a different rest pose (an A-pose, twisted thighs): W' = W C, offsets
    of the children turned by C⁻¹, local rotations recomputed.
    """
    root, rot, fps = _dance(F=F, seed=seed)
    offsets = CANONICAL.offsets.copy()
    ends = {j: v.copy() for j, v in CANONICAL.end_sites.items()}
    if corrections:
        _, W = forward_kinematics(CANONICAL, root, rot)
        C = np.tile(quat.IDENTITY, (CANONICAL.n_joints, 1))
        for name, q in corrections.items():
            C[J[name]] = q
        W = quat.mul(W, C[None])
        for j in range(1, CANONICAL.n_joints):
            offsets[j] = quat.apply(quat.conj(C[CANONICAL.parents[j]]), offsets[j])
        for j in ends:
            ends[j] = quat.apply(quat.conj(C[j]), ends[j])
        rot = W.copy()
        rot[:, 1:] = quat.mul(quat.conj(W[:, CANONICAL.parents[1:]]), W[:, 1:])
    if up == "Z":
        qA = quat.from_matrix(_Z_TO_Y.T)  # world_Z = A^T world_Y
        rot = quat.mul(quat.mul(qA, rot), quat.conj(qA))
        offsets = offsets @ _Z_TO_Y
        ends = {j: v @ _Z_TO_Y for j, v in ends.items()}
        root = root @ _Z_TO_Y
    sk = _skeleton(style, offsets * units, {j: v * units for j, v in ends.items()})
    return Motion(skeleton=sk, root_pos=root * units, local_rot=rot, fps=fps)


def _dirs(pos, bones):
    d = np.stack([pos[:, J[b]] - pos[:, J[a]] for a, b in bones], axis=1)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def _angle_deg(a, b):
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)))


# ---------------------------------------------------------------------------
@pytest.mark.parametrize("style", sorted(_STYLES))
def test_key_joints_by_alias(style):
    keys = find_key_joints(_skeleton(style), "x.bvh")
    names = _STYLES[style]
    for role, at in _ROLE_AT.items():
        assert names[keys[role]] == names[J[at]], role


def test_shift_jis_names_from_mmd_tools(tmp_path):
    """MMD converters write Japanese joint names in Shift-JIS."""
    src = _source("mmd_ja", F=20)
    write_bvh(tmp_path / "utf8.bvh", src)
    text = (tmp_path / "utf8.bvh").read_text(encoding="utf-8")
    (tmp_path / "sjis.bvh").write_bytes(text.encode("cp932"))
    data = read_bvh(tmp_path / "sjis.bvh")
    assert data.motion.skeleton.names == tuple(_STYLES["mmd_ja"])
    keys = find_key_joints(data.motion.skeleton, "sjis.bvh")
    assert data.motion.skeleton.names[keys["left_elbow"]] == "左ひじ"
    out = retarget(data)
    assert _angle_deg(_dirs(out.world_positions(), _BONES), _dirs(src.world_positions(), _BONES)).max() < 0.05


def test_max_shoulder_is_the_upper_arm_but_mb_shoulder_is_the_clavicle():
    mb = find_key_joints(_skeleton("mb"))
    mx = find_key_joints(_skeleton("max"))
    assert _STYLES["mb"][mb["left_shoulder"]] == "LeftArm"
    assert _STYLES["max"][mx["left_shoulder"]] == "LeftShoulder"


def test_missing_key_joints_are_named(tmp_path):
    names = list(_STYLES["mb"])
    names[J["LeftForeArm"]] = "Gizmo"
    names[J["RightFoot"]] = "Thing"
    sk = Skeleton(names=tuple(names), parents=CANONICAL.parents, offsets=CANONICAL.offsets)
    with pytest.raises(InputError) as e:
        find_key_joints(sk, tmp_path / "odd.bvh")
    msg = str(e.value)
    assert "odd.bvh" in msg and "left elbow" in msg and "right ankle" in msg


def test_file_without_key_joints_is_refused_by_load_canonical(tmp_path):
    sk = Skeleton(names=("root", "a", "b"), parents=np.array([-1, 0, 1]),
                  offsets=np.array([[0, 0, 0], [0, 1.0, 0], [0, 1.0, 0]]))
    m = Motion(skeleton=sk, root_pos=np.zeros((3, 3)), local_rot=np.tile(quat.IDENTITY, (3, 3, 1)), fps=30)
    write_bvh(tmp_path / "stick.bvh", m)
    with pytest.raises(InputError) as e:
        load_canonical(tmp_path / "stick.bvh")
    assert "stick.bvh" in str(e.value) and "head" in str(e.value) and "left elbow" in str(e.value)


@pytest.mark.parametrize("style,up,units", [("biped", "Y", 1.0), ("mb", "Z", 2.0), ("daz", "Z", 100.0), ("bandai", "Y", 1 / 0.0254),
                                            ("mixamo", "Z", 1.0), ("max", "Y", 17.7)])
def test_canonical_bones_point_where_source_bones_point(style, up, units):
    src = _source(style, up=up, units=units)
    out, info = retarget_with_info(src, "gen.bvh")
    assert info.up_axis == "+" + up
    assert info.scale == pytest.approx(1.0 / units, rel=1e-6)  # same leg length as the canonical
    assert out.skeleton is CANONICAL and out.n_frames == src.n_frames and out.fps == src.fps
    spos = src.world_positions()
    if up == "Z":
        spos = spos @ _Z_TO_Y.T
    want = _dirs(spos, _BONES)
    got = _dirs(out.world_positions(), _BONES)
    assert _angle_deg(want, got).max() < 0.05
    # Heading and travel are the source's: horizontal hip path is the same, in metres.
    cpos = out.world_positions()
    np.testing.assert_allclose(cpos[:, J["LeftUpLeg"], [0, 2]], spos[:, J["LeftUpLeg"], [0, 2]] / units, atol=1e-6)


def test_rest_pose_does_not_leak():
    """The same world motion on a T-pose and on an A-pose (and twisted-thigh) skeleton."""
    down = Rotation.from_euler("z", 40, degrees=True).as_quat()
    up = Rotation.from_euler("z", -40, degrees=True).as_quat()
    twist = Rotation.from_euler("y", 35, degrees=True).as_quat()
    corr = {"LeftArm": down, "LeftForeArm": down, "LeftHand": down,
            "RightArm": up, "RightForeArm": up, "RightHand": up,
            "LeftUpLeg": twist, "RightLeg": twist, "Head": twist}
    t_pose = _source("mixamo")
    a_pose = _source("daz", corrections=corr)
    # The construction keeps world positions (a check on the test itself).
    np.testing.assert_allclose(a_pose.world_positions(), t_pose.world_positions(), atol=1e-9)
    rest_arm = a_pose.skeleton.offsets[J["LeftForeArm"]]
    assert np.degrees(np.arctan2(-rest_arm[1], rest_arm[0])) == pytest.approx(40.0)
    a, b = retarget(t_pose), retarget(a_pose)
    np.testing.assert_allclose(a.world_positions(), b.world_positions(), atol=1e-6)
    dots = np.abs(np.sum(a.local_rot * b.local_rot, axis=-1))
    assert dots.min() > 1 - 1e-9


def test_up_axis_and_units_do_not_change_the_result():
    a = retarget(_source("mixamo", up="Y", units=1.0))
    b = retarget(_source("mixamo", up="Z", units=100.0))
    np.testing.assert_allclose(a.world_positions(), b.world_positions(), atol=1e-6)


def test_rotating_one_joint_at_a_known_rate():
    """Elbow bending at 1.2 rad/s and the body turning at 0.5 rad/s come out at those rates."""
    F, fps = 61, 30.0
    t = np.arange(F) / fps
    rot = np.tile(quat.IDENTITY, (F, CANONICAL.n_joints, 1))
    bend = 0.2 + 1.2 * t  # forearm swings forward (+Z): about -Y
    rot[:, J["LeftForeArm"]] = Rotation.from_rotvec(np.outer(-bend, [0, 1, 0])).as_quat()
    rot[:, 0] = Rotation.from_rotvec(np.outer(0.5 * t, [0, 1, 0])).as_quat()
    root = np.tile([0.0, 0.95, 0.0], (F, 1))
    src = Motion(skeleton=_skeleton("bandai", CANONICAL.offsets * 90.0,
                                    {j: v * 90.0 for j, v in CANONICAL.end_sites.items()}),
                 root_pos=root * 90.0, local_rot=rot, fps=fps)
    out = retarget(src)
    q = out.local_rot[:, J["LeftForeArm"]]
    angle = 2 * np.arccos(np.clip(np.abs(q[:, 3]), 0, 1))
    np.testing.assert_allclose(np.gradient(angle, 1 / fps)[1:-1], 1.2, atol=1e-6)
    axis = q[:, :3] / np.linalg.norm(q[:, :3], axis=-1, keepdims=True) * np.sign(q[:, 3:4])
    np.testing.assert_allclose(axis, np.tile([0, -1.0, 0], (F, 1)), atol=1e-6)
    yaw = np.unwrap(quat.yaw_about_y(out.local_rot[:, 0]))
    np.testing.assert_allclose(np.diff(yaw) * fps, 0.5, atol=1e-6)
    # Everything else stays in its rest pose.
    others = [j for j in range(1, CANONICAL.n_joints) if j != J["LeftForeArm"]]
    assert np.abs(np.abs(out.local_rot[:, others, 3]) - 1).max() < 1e-9
    # Standing still in a T-pose: feet on the floor, hips at the canonical height.
    pos = out.world_positions()
    assert pos[:, J["LeftToeBase"], 1] == pytest.approx(0.02, abs=1e-6)
    assert pos[:, 0, 1] == pytest.approx(0.95, abs=1e-6)


def test_canonical_take_comes_back_unchanged(tmp_path):
    """A BVH on the canonical skeleton (Furitsuke's own export, here in centimetres) is not retargeted again."""
    root, rot, fps = _dance(F=50)
    m = Motion(skeleton=CANONICAL, root_pos=root, local_rot=rot, fps=fps)
    write_bvh(tmp_path / "dance.bvh", m, scale=100.0)
    back, info = retarget_with_info(read_bvh(tmp_path / "dance.bvh"))
    assert info.scale == pytest.approx(0.01) and back.skeleton is CANONICAL
    np.testing.assert_allclose(back.world_positions(), m.world_positions(), atol=1e-5)
    # The same skeleton under other names goes through the general path and still
    # puts every bone where it was.
    other = retarget(_source("bandai", F=50))
    assert _angle_deg(_dirs(other.world_positions(), _BONES), _dirs(m.world_positions(), _BONES)).max() < 0.05


def test_canonical_leg_length():
    assert CANONICAL_LEG == pytest.approx(0.83)


# ---------------------------------------------------------------------------
# Real files
from conftest import REAL_BVH as REAL  # noqa: E402


@pytest.fixture(scope="module")
def canonical_takes(motions_dir):
    return {name: retarget_with_info(read_bvh(motions_dir / name)) for name in REAL}


@pytest.mark.realdata
@pytest.mark.parametrize("name", REAL)
def test_real_files_retarget_plausibly(canonical_takes, motions_dir, name):
    out, info = canonical_takes[name]
    assert out.skeleton is CANONICAL
    src = read_bvh(motions_dir / name)
    assert out.n_frames == src.motion.n_frames and out.fps == src.motion.fps
    assert info.up_axis == "+Y"  # all six files are Y-up
    pos = out.world_positions()
    assert np.isfinite(pos).all()
    head_over_hips = pos[:, J["Head"], 1] - pos[:, J["Hips"], 1]
    assert np.median(head_over_hips) > 0.45
    assert 0.80 < np.median(pos[:, J["Hips"], 1]) < 1.10
    _, rot = forward_kinematics(CANONICAL, out.root_pos, out.local_rot)
    points = [pos[:, J[n], 1] for n in ("LeftToeBase", "RightToeBase")]
    for n in ("LeftToeBase", "RightToeBase"):
        tip = pos[:, J[n]] + quat.apply(rot[:, J[n]], CANONICAL.end_sites[J[n]])
        points.append(tip[:, 1])
    feet = np.min(points, axis=0)  # lowest of toes and toe tips, per frame
    assert -0.01 < np.percentile(feet, 5) < 0.04  # the lower foot is on the floor (rest: 0.02)
    assert np.median(feet) < 0.10
    assert 1.55 < info.canonical_height < 1.95
    # Every key bone points exactly where the source bone points.
    spos = src.world_positions()
    sk = src.motion.skeleton
    for a, b, ca, cb in (("left_hip", "left_knee", "LeftUpLeg", "LeftLeg"), ("right_knee", "right_ankle", "RightLeg", "RightFoot"),
                         ("left_shoulder", "left_elbow", "LeftArm", "LeftForeArm"),
                         ("right_elbow", "right_wrist", "RightForeArm", "RightHand"), ("neck", "head", "Neck", "Head")):
        s = spos[:, sk.index(info.key_joints[b])] - spos[:, sk.index(info.key_joints[a])]
        c = pos[:, J[cb]] - pos[:, J[ca]]
        s /= np.linalg.norm(s, axis=-1, keepdims=True)
        c /= np.linalg.norm(c, axis=-1, keepdims=True)
        assert _angle_deg(s, c).max() < 0.01, (a, b)


@pytest.mark.realdata
def test_two_skeletons_one_take_give_the_same_canonical_motion(canonical_takes):
    """CMU 05_20 exported for MotionBuilder and for Daz: the same dance.

    Frames 0-3 are skipped: frame 0 is a T-pose calibration frame and the Daz
    export blends out of it over the next three frames (27°, 19°, 11° apart
    there, against about 9° in the rest of the take).
    """
    from engine.library.features import body_frame_link_dirs

    a, _ = canonical_takes["cmu_cgspeed/05_20-mb.bvh"]
    b, _ = canonical_takes["cmu_cgspeed/05_20-daz.bvh"]
    da, db = body_frame_link_dirs(a)[4:], body_frame_link_dirs(b)[4:]
    mean = _angle_deg(da, db).mean()
    assert mean < 10.0
    # And not by accident: a different take on the same skeletons is much farther off.
    c, _ = canonical_takes["cmu_cgspeed/94_01.bvh"]
    n = min(len(da), c.n_frames - 4)
    assert _angle_deg(da[:n], body_frame_link_dirs(c)[4:4 + n]).mean() > 2 * mean


@pytest.mark.realdata
def test_salsa_pair_scale_is_metres(canonical_takes):
    _, info = canonical_takes["cmu_salsa_daz_scaled/60_01_scaled.bvh"]
    assert 1.0 < info.scale < 1.6  # already roughly metres (a small figure)
    _, info = canonical_takes["bandai_namco/dataset-1_dance-short_normal_001.bvh"]
    assert 0.008 < info.scale < 0.013  # centimetres


def test_continuous_matches_quat_make_continuous():
    from engine.motion.bone_frames import _continuous

    q = Rotation.random(50 * 4, random_state=3).as_quat().reshape(50, 4, 4)
    q *= np.where(np.random.default_rng(1).random((50, 4, 1)) < 0.5, -1.0, 1.0)
    np.testing.assert_allclose(_continuous(q), quat.make_continuous(q, axis=0), atol=0)


def test_matrix_to_quat_matches_scipy():
    from engine.motion.bone_frames import _matrix_to_quat

    r = Rotation.random(3000, random_state=4)
    mats = np.concatenate([r.as_matrix(), np.stack([np.eye(3), np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1]),
                                                    np.diag([-1.0, -1, 1])])])
    q = _matrix_to_quat(mats.reshape(-1, 1, 3, 3))[:, 0]
    np.testing.assert_allclose(np.abs(np.sum(q * Rotation.from_matrix(mats).as_quat(), axis=-1)), 1.0, atol=1e-12)


def test_a_twist_glitch_in_the_source_is_held():
    """A thigh that turns 150° about its own axis for three frames (as in CMU 05_20) does not flip the canonical one."""
    src = _source("mixamo", F=120)
    clean = retarget(src)
    spin = Rotation.from_euler("y", 150, degrees=True).as_quat()  # about the thigh's own axis (rest -Y)
    rot = src.local_rot.copy()
    j = J["LeftUpLeg"]
    rot[50:53, j] = quat.mul(rot[50:53, j], spin)
    # undo it below the thigh so that every position stays the same
    rot[50:53, J["LeftLeg"]] = quat.mul(quat.conj(spin), rot[50:53, J["LeftLeg"]])
    glitched = Motion(skeleton=src.skeleton, root_pos=src.root_pos, local_rot=rot, fps=src.fps)
    np.testing.assert_allclose(glitched.world_positions(), src.world_positions(), atol=1e-9)
    out = retarget(glitched)
    _, wa = forward_kinematics(CANONICAL, clean.root_pos, clean.local_rot)
    _, wb = forward_kinematics(CANONICAL, out.root_pos, out.local_rot)
    diff = np.degrees(2 * np.arccos(np.clip(np.abs(np.sum(wa[:, j] * wb[:, j], axis=-1)), 0, 1)))
    assert diff.max() < 2.0  # against 150° without the repair; the jump frames carry a little real twist
