"""Per-segment features (engine.library.features, SPEC §3)."""
from __future__ import annotations

import numpy as np
import pytest

from engine.library import features as feat
from engine.motion import quat
from engine.motion.skeleton import CANONICAL, CANONICAL_HEIGHT, CANONICAL_HIP_HEIGHT, J, Motion, mirror, rest_motion

from test_motion_beats import periodic_motion


def _spin_left_arm(omega, *, fps=120.0, seconds=2.0):
    """T-pose with only the left shoulder joint (LeftArm) turning about +Z at ``omega`` rad/s."""
    m = rest_motion(int(seconds * fps), fps)
    t = np.arange(m.n_frames) / fps
    half = 0.5 * omega * t
    rot = m.local_rot.copy()
    rot[:, J["LeftArm"]] = np.stack([np.zeros_like(t), np.zeros_like(t), np.sin(half), np.cos(half)], axis=1)
    return Motion(CANONICAL, m.root_pos, rot, fps)


def test_weights():
    assert feat.LINK_WEIGHTS.shape == (len(feat.LINKS),)
    assert feat.LINK_WEIGHTS.sum() == pytest.approx(1.0)
    assert np.all(feat.LINK_WEIGHTS > 0)
    a = feat.JOINT_WEIGHTS
    for n in ("LeftHand", "RightHand", "LeftFoot", "RightFoot"):
        assert a[J[n]] == 1.0
    for n in ("LeftForeArm", "RightForeArm", "LeftLeg", "RightLeg", "Head"):
        assert a[J[n]] == 0.5
    for n in ("Hips", "Spine", "Chest", "Neck", "LeftArm", "RightUpLeg"):
        assert a[J[n]] == 0.25
    assert a[J["LeftToeBase"]] == 0.0


def test_rotating_one_joint_gives_known_speed_and_intensity():
    omega, fps = 2.0, 120.0  # rad/s
    m = _spin_left_arm(omega, fps=fps)
    h = 1.0 / fps
    # Elbow (LeftForeArm) and wrist (LeftHand) circle the shoulder at radii
    # 0.28 m and 0.28 + 0.25 m. A central difference of a point on a circle
    # measures the chord: r * sin(omega h) / h.
    r_elbow, r_wrist = 0.28, 0.53
    chord = np.sin(omega * h) / h
    speeds = feat.joint_speeds(m)
    inner = slice(1, -1)
    np.testing.assert_allclose(speeds[inner, J["LeftForeArm"]], r_elbow * chord / CANONICAL_HEIGHT, rtol=1e-9)
    np.testing.assert_allclose(speeds[inner, J["LeftHand"]], r_wrist * chord / CANONICAL_HEIGHT, rtol=1e-9)
    assert np.all(speeds[:, J["RightHand"]] < 1e-12)
    # Eq. 2: α = 0.5 for the elbow, 1 for the wrist, nothing else moves.
    expected = (0.5 * r_elbow + 1.0 * r_wrist) * chord / CANONICAL_HEIGHT
    f = feat.segment_features(m, 30, 150)
    assert f["intensity"] == pytest.approx(expected, rel=1e-9)
    # ≈ ω·(0.5·0.28 + 0.53)/1.70 = 0.788 body heights per second.
    assert f["intensity"] == pytest.approx(omega * 0.67 / 1.70, rel=1e-3)
    # Link direction of the upper arm turns at ω: its one-sided difference
    # quotient has the chord length 2 sin(ω h / 2) / h; every other link is still.
    link = feat.LINKS.index(("LeftArm", "LeftForeArm"))
    v = np.linalg.norm(f["first_vel"], axis=-1)
    assert v[link] == pytest.approx(2 * np.sin(omega * h / 2) / h, rel=1e-6)
    fore = feat.LINKS.index(("LeftForeArm", "LeftHand"))
    assert v[fore] == pytest.approx(2 * np.sin(omega * h / 2) / h, rel=1e-6)
    still = [i for i in range(len(feat.LINKS)) if i not in (link, fore)]
    assert np.all(v[still] < 1e-6)
    # Directions at the first frame: the arm points along +X turned by ω·t0 about +Z.
    t0 = 30 / fps
    np.testing.assert_allclose(f["first_dir"][link], [np.cos(omega * t0), np.sin(omega * t0), 0.0], atol=1e-6)


def test_body_frame_removes_translation_and_heading():
    m = periodic_motion(120.0, seconds=4.0, turn_rate=0.0)
    turned = Motion(
        CANONICAL,
        m.root_pos @ np.array([[0, 0, -1], [0, 1, 0], [1, 0, 0]]).T + np.array([3.0, 0.0, -2.0]),
        m.local_rot.copy(),
        m.fps,
    )
    # Turn the whole dancer by 90° about +Y (the root rotation and root path).
    q = quat.from_yaw(np.pi / 2)
    turned.local_rot[:, 0] = quat.mul(q, m.local_rot[:, 0])
    turned.root_pos = quat.apply(q, m.root_pos) + np.array([3.0, 0.0, -2.0])
    a = feat.body_frame_link_dirs(m)
    b = feat.body_frame_link_dirs(turned)
    np.testing.assert_allclose(a, b, atol=1e-9)
    fa = feat.segment_features(m, 10, 200)
    fb = feat.segment_features(turned, 10, 200)
    for name in ("eig_vals", "first_dir", "last_dir", "first_vel", "last_vel"):
        np.testing.assert_allclose(fa[name], fb[name], atol=1e-4)
    assert fa["intensity"] == pytest.approx(fb["intensity"], rel=1e-9)


def test_link_directions_are_unit_vectors():
    m = periodic_motion(100.0, seconds=3.0)
    d = feat.body_frame_link_dirs(m)
    assert d.shape == (m.n_frames, len(feat.LINKS), 3)
    np.testing.assert_allclose(np.linalg.norm(d, axis=-1), 1.0, atol=1e-9)


def test_feature_shapes_and_finite_values():
    m = periodic_motion(110.0, seconds=6.0)
    spans = [(0, 120), (120, 260), (260, m.n_frames)]
    f = feat.take_features(m, spans)
    K, D, L = 6, 3 * len(feat.LINKS), len(feat.LINKS)
    assert f["eig_vecs"].shape == (3, K, D) and f["eig_vecs"].dtype == np.float32
    assert f["eig_vals"].shape == (3, K)
    for name in ("first_dir", "last_dir", "first_vel", "last_vel"):
        assert f[name].shape == (3, L, 3)
    assert f["intensity"].shape == (3,)
    for arr in f.values():
        assert np.all(np.isfinite(arr))
    np.testing.assert_allclose(f["eig_vals"].sum(axis=1), 1.0, atol=1e-5)
    np.testing.assert_allclose(np.linalg.norm(f["eig_vecs"][:, 0], axis=-1), 1.0, atol=1e-5)
    assert np.all(f["intensity"] > 0)
    # The batched and the single-segment paths agree.
    one = feat.segment_features(m, 120, 260)
    np.testing.assert_allclose(one["eig_vals"], f["eig_vals"][1])
    np.testing.assert_allclose(one["last_vel"], f["last_vel"][1])
    with pytest.raises(ValueError):
        feat.take_features(m, [(10, m.n_frames + 5)])


def test_still_segment_has_zero_intensity_and_no_nan():
    m = rest_motion(60, 30.0)
    f = feat.segment_features(m, 0, 60)
    assert f["intensity"] == 0.0
    for arr in f.values():
        assert np.all(np.isfinite(arr))
    assert np.all(f["first_vel"] == 0) and np.all(f["last_vel"] == 0)


def test_mirrored_features():
    m = periodic_motion(120.0, seconds=5.0, seed=5)
    mm = mirror(m)
    back = mirror(mm)
    np.testing.assert_allclose(back.root_pos, m.root_pos)
    np.testing.assert_allclose(back.local_rot, m.local_rot)
    spans = [(0, 240), (240, 480)]
    f, g = feat.take_features(m, spans), feat.take_features(mm, spans)
    np.testing.assert_allclose(g["intensity"], f["intensity"], rtol=1e-9)
    # Mirrored link directions: x flips and left/right links swap.
    swap = [feat.LINKS.index(tuple(n.replace("Left", "\0").replace("Right", "Left").replace("\0", "Right") for n in l))
            for l in feat.LINKS]
    flip = np.array([-1.0, 1.0, 1.0])
    np.testing.assert_allclose(g["first_dir"], f["first_dir"][:, swap] * flip, atol=1e-6)
    np.testing.assert_allclose(g["last_vel"], f["last_vel"][:, swap] * flip, atol=1e-4)
    # The mirrored take is a different move (features differ), its mirror the same one.
    assert not np.allclose(g["first_dir"], f["first_dir"], atol=1e-3)
    h = feat.take_features(back, spans)
    np.testing.assert_allclose(h["first_dir"], f["first_dir"], atol=1e-9)


def test_rank_normalise():
    v = np.array([3.0, 1.0, 2.0, 2.0, 10.0])
    r = feat.rank_normalise(v)
    assert r.min() == 0.0 and r.max() == 1.0
    assert r[2] == r[3]
    assert list(np.argsort(r, kind="stable")) == list(np.argsort(v, kind="stable"))
    assert feat.rank_normalise(np.array([5.0]))[0] == 0.5
    assert feat.rank_normalise(np.zeros(0)).shape == (0,)


def test_segment_features_empty_container():
    e = feat.SegmentFeatures.empty()
    assert len(e) == 0 and e.eig_vecs.shape == (0, 6, 3 * len(feat.LINKS))


def test_mirror_features_equal_features_of_the_mirrored_motion():
    m = periodic_motion(105.0, seconds=6.0, seed=9)
    spans = [(0, 200), (200, 420), (420, 700)]
    f = feat.take_features(m, spans)
    direct = feat.take_features(mirror(m), spans)
    fast = feat.mirror_features(f)
    for name in ("first_dir", "last_dir", "first_vel", "last_vel"):
        np.testing.assert_allclose(fast[name], direct[name], atol=1e-4, err_msg=name)
    np.testing.assert_allclose(fast["intensity"], direct["intensity"], rtol=1e-12)
    np.testing.assert_allclose(fast["eig_vals"], direct["eig_vals"], atol=1e-5)
    # Eigenvectors agree up to sign for the well-separated leading ones.
    dots = np.abs(np.einsum("nkd,nkd->nk", fast["eig_vecs"], direct["eig_vecs"]))
    assert np.all(dots[:, :3] > 0.999)
    assert feat.MIRROR_LINK[feat.MIRROR_LINK].tolist() == list(range(len(feat.LINKS)))
