"""Sim and D (SPEC §3): eigen signatures and the Eros measure."""
from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from engine.library.features import POSE_DIM, body_frame_link_dirs
from engine.search.similarity import mean_pairwise_dissimilarity, similarity, similarity_matrix, similarity_rows
from engine.library.signatures import eigen_signature
from engine.motion.skeleton import CANONICAL, J, Motion


def random_feats(n, seed=0, k=6, d=42):
    rng = np.random.default_rng(seed)
    vecs, vals = zip(*(eigen_signature(rng.normal(size=(30, d)) @ rng.normal(size=(d, d)), k) for _ in range(n)))
    return SimpleNamespace(eig_vecs=np.stack(vecs), eig_vals=np.stack(vals))


def feats_of(signatures):
    vecs, vals = zip(*signatures)
    return SimpleNamespace(eig_vecs=np.stack(vecs), eig_vals=np.stack(vals))


def dance(kind, n_frames=200, fps=60.0, shift=0):
    """A generated canonical move: ``arms`` (arm waves) or ``legs`` (knee bends and kicks),
    starting ``shift`` frames later in the same periodic pattern."""
    t = (np.arange(n_frames) + shift) / fps
    rot = np.zeros((n_frames, CANONICAL.n_joints, 4))
    rot[..., 3] = 1.0
    w = 2 * np.pi * 1.0  # one cycle a second

    def set_rot(joint, axis, angle):
        rot[:, J[joint]] = Rotation.from_rotvec(np.outer(angle, axis)).as_quat()

    if kind == "arms":
        set_rot("LeftArm", [0, 0, 1], -1.2 + 0.8 * np.sin(w * t))
        set_rot("RightArm", [0, 0, 1], 1.2 - 0.8 * np.sin(w * t + 1.0))
        set_rot("LeftForeArm", [0, 1, 0], 0.9 * (1 + np.sin(2 * w * t)))
        set_rot("RightForeArm", [0, 1, 0], -0.9 * (1 + np.cos(2 * w * t)))
    elif kind == "legs":
        set_rot("LeftUpLeg", [1, 0, 0], -0.8 * np.clip(np.sin(w * t), 0, None))
        set_rot("RightUpLeg", [1, 0, 0], -0.8 * np.clip(-np.sin(w * t), 0, None))
        set_rot("LeftLeg", [1, 0, 0], 1.0 * np.clip(np.sin(w * t + 0.5), 0, None))
        set_rot("RightLeg", [1, 0, 0], 1.0 * np.clip(-np.sin(w * t + 0.5), 0, None))
        set_rot("Spine", [0, 0, 1], 0.2 * np.sin(2 * w * t))
    else:
        raise ValueError(kind)
    root = np.zeros((n_frames, 3))
    root[:, 1] = 0.95
    return Motion(CANONICAL, root, rot, fps)


def pose_signature(motion):
    dirs = body_frame_link_dirs(motion)
    return eigen_signature(dirs.reshape(len(dirs), POSE_DIM))


def test_eigen_signature_shapes_orthonormal_sorted_and_normalised():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(100, 42)) * np.r_[10.0, np.linspace(1, 0.1, 41)]
    vecs, vals = eigen_signature(X, k=6)
    assert vecs.shape == (6, 42) and vecs.dtype == np.float32
    assert vals.shape == (6,) and vals.dtype == np.float32
    np.testing.assert_allclose(vecs @ vecs.T, np.eye(6), atol=1e-5)
    assert np.all(np.diff(vals) <= 0)
    assert vals.sum() == pytest.approx(1.0, abs=1e-6)
    # The leading direction of a strongly anisotropic cloud is its long axis.
    assert abs(vecs[0, 0]) > 0.9


def test_eigen_signature_sign_is_deterministic():
    rng = np.random.default_rng(2)
    X = rng.normal(size=(50, 10))
    vecs, _ = eigen_signature(X)
    vecs_neg, _ = eigen_signature(-X)  # same covariance, eigh may flip signs
    np.testing.assert_array_equal(vecs, vecs_neg)
    pivot = np.argmax(np.abs(vecs), axis=1)
    assert np.all(vecs[np.arange(6), pivot] > 0)


def test_eigen_signature_pads_when_too_few_frames_or_dims():
    rng = np.random.default_rng(3)
    vecs, vals = eigen_signature(rng.normal(size=(4, 42)), k=6)  # rank F-1 = 3
    assert np.count_nonzero(vals) == 3 and np.all(vecs[3:] == 0)
    assert vals.sum() == pytest.approx(1.0, abs=1e-6)
    vecs, vals = eigen_signature(rng.normal(size=(50, 4)), k=6)  # D = 4 < k
    assert vecs.shape == (6, 4) and np.count_nonzero(vals) == 4 and np.all(vecs[4:] == 0)
    vecs, vals = eigen_signature(np.ones((20, 42)), k=6)  # no movement at all
    assert np.all(vals == 0) and np.all(vecs == 0)


def test_sim_identity_symmetry_and_range():
    feats = random_feats(25)
    S = similarity_matrix(feats, np.arange(25), np.arange(25))
    assert np.all(np.diag(S) == 1.0)
    np.testing.assert_allclose(S, S.T, atol=1e-6)
    assert S.min() >= 0.0 and S.max() <= 1.0
    off = S[~np.eye(25, dtype=bool)]
    assert off.max() < 1.0  # distinct random motions are not identical


def test_one_row_matches_matrix_and_rows_and_a_naive_formula():
    feats = random_feats(30, seed=4)
    row = similarity(feats, 7)
    assert row.shape == (30,) and row[7] == 1.0
    np.testing.assert_allclose(row, similarity_matrix(feats, [7], np.arange(30))[0], atol=1e-6)
    np.testing.assert_allclose(row, similarity_rows(feats, [3, 7])[:, 1], atol=1e-6)
    for b in (0, 12, 29):
        va, vb = feats.eig_vecs[7].astype(float), feats.eig_vecs[b].astype(float)
        wa, wb = feats.eig_vals[7].astype(float), feats.eig_vals[b].astype(float)
        naive = sum(0.5 * (wa[k] + wb[k]) * abs(va[k] @ vb[k]) for k in range(6))
        assert row[b] == pytest.approx(1.0 if b == 7 else naive, abs=1e-5)


def test_sim_ignores_eigenvector_signs():
    feats = random_feats(5, seed=5)
    flipped = SimpleNamespace(eig_vecs=feats.eig_vecs.copy(), eig_vals=feats.eig_vals)
    flipped.eig_vecs[2, [0, 3]] *= -1
    np.testing.assert_allclose(similarity(feats, 2), similarity(flipped, 2), atol=1e-6)


def test_time_shifted_copy_is_more_similar_than_another_move():
    arms = pose_signature(dance("arms"))
    arms_later = pose_signature(dance("arms", shift=17))  # same move, offset by 17 frames
    legs = pose_signature(dance("legs"))
    feats = feats_of([arms, arms_later, legs])
    S = similarity_matrix(feats, [0, 1, 2], [0, 1, 2])
    assert S[0, 1] > 0.95
    assert S[0, 1] > S[0, 2] + 0.2
    assert S[1, 2] < S[0, 1]


def test_mean_pairwise_dissimilarity_is_eq9():
    feats = random_feats(10, seed=6)
    rows = [0, 2, 3, 5, 7, 9]
    S = similarity_matrix(feats, rows, rows)
    naive = sum(1.0 - S[i, j] for i in range(6) for j in range(i + 1, 6)) / 15.0
    assert mean_pairwise_dissimilarity(feats, rows) == pytest.approx(naive, abs=1e-6)
    assert np.isnan(mean_pairwise_dissimilarity(feats, [1]))


@pytest.mark.realdata
def test_one_take_on_two_skeletons_is_cut_alike_and_scores_high(motions_dir, tmp_path):
    """05_20 exported on the MotionBuilder and the Daz skeleton, imported together:
    one routine, so one tempo and the same downbeats (segment i is segment i),
    and the "moves" Sim of each segment with its twin is at least 0.9 (issue 12)."""
    from engine.library.store import Library
    from engine.search.similarity import similarity_matrix

    with Library.open(tmp_path / "lib.sqlite") as lib:
        lib.import_paths([motions_dir / "cmu_cgspeed" / "05_20-mb.bvh", motions_dir / "cmu_cgspeed" / "05_20-daz.bvh"])
        starts = {}
        for t in lib.takes:
            starts[Path(t.path).name] = [s.start_frame for s in lib.segments if s.take_id == t.id and not s.mirrored]
        mb, daz = starts["05_20-mb.bvh"], starts["05_20-daz.bvh"]
        assert len(mb) == len(daz) >= 4
        assert max(abs(a - b) for a, b in zip(mb, daz)) <= 3  # frames (120 fps)
        row = {(Path(s.source_path).name, s.index, s.mirrored): r for r, s in enumerate(lib.segments)}
        pairs = [(r, row[("05_20-daz.bvh", i, m)]) for (f, i, m), r in row.items() if f == "05_20-mb.bvh"]
        sim = similarity_matrix(lib.features, [a for a, _ in pairs], [b for _, b in pairs], "moves")
        assert np.diag(sim).min() >= 0.9
