"""The "moves" signature (engine.library.signatures.trajectory_signature) read back as the
time signal it stands for: mean pose plus harmonics of the bar, scaled so that its length is
the low-passed trajectory's RMS (Parseval). The similarity tests build their vectors at
random; these build them through ``trajectory_signature`` from motions whose answer is known."""
from __future__ import annotations

import numpy as np

from engine.library.features import LINK_WEIGHTS, body_frame_link_dirs
from engine.library.signatures import (TRAJ_DC_WEIGHT, TRAJ_HARMONICS, TRAJ_POSE_DIM, TRAJ_SAMPLES,
                                       trajectory_signature)

from test_similarity import dance

T = TRAJ_SAMPLES
PHASE = 2 * np.pi * np.arange(T) / T  # the samples' phase in the bar


def rebuilt(sig) -> np.ndarray:
    """``(T, 48)``: the time signal a signature stands for, per its docstring: the mean pose
    (divided back by its weight) plus, per harmonic h, √2·(re·cos hφ − im·sin hφ), the real
    signal whose one-sided spectrum is (re, im) once the ×√2 of Parseval is undone."""
    sig = np.asarray(sig, dtype=np.float64)
    mean = sig[:TRAJ_POSE_DIM] / TRAJ_DC_WEIGHT
    harm = sig[TRAJ_POSE_DIM:].reshape(TRAJ_HARMONICS, 2, TRAJ_POSE_DIM)
    y = np.tile(mean, (T, 1))
    for h in range(1, TRAJ_HARMONICS + 1):
        re, im = harm[h - 1]
        y += np.sqrt(2.0) * (np.outer(np.cos(h * PHASE), re) - np.outer(np.sin(h * PHASE), im))
    return y


def low_passed(x) -> np.ndarray:
    """``x (T, 48)`` kept to its mean and first harmonics: least squares onto cos/sin (an
    orthogonal basis over the T samples), written without an FFT."""
    basis = [np.ones(T)] + [f(h * PHASE) for h in range(1, TRAJ_HARMONICS + 1) for f in (np.cos, np.sin)]
    B = np.stack(basis, axis=1)
    coef, *_ = np.linalg.lstsq(B, x, rcond=None)
    return B @ coef


def weighted_rms(x) -> float:
    """The Parseval length: the mean pose weighted by ``TRAJ_DC_WEIGHT``, the movement as it is."""
    mean = x.mean(axis=0)
    return float(np.sqrt(TRAJ_DC_WEIGHT ** 2 * mean @ mean + np.mean(np.sum((x - mean) ** 2, axis=1))))


def check_signature_is_the_trajectory(sig, x_lp):
    """The signature, rebuilt as a signal and scaled by the trajectory's RMS, is the
    low-passed trajectory; and its length is one."""
    assert sig.shape == (TRAJ_POSE_DIM * (1 + 2 * TRAJ_HARMONICS),)
    assert abs(float(np.linalg.norm(sig.astype(np.float64))) - 1.0) < 1e-5
    movement = np.sqrt(np.mean(np.sum((x_lp - x_lp.mean(axis=0)) ** 2, axis=1)))
    assert movement > 0.2 * weighted_rms(x_lp)  # the case has movement to lose against the mean pose
    y = rebuilt(sig) * weighted_rms(x_lp)
    err = np.sqrt(np.mean(np.sum((y - x_lp) ** 2, axis=1))) / weighted_rms(x_lp)
    assert err < 1e-5, f"rebuilt signature differs from the low-passed trajectory by {err:.3f} of its RMS"
    # Parseval, part by part: the movement's share of the signature's length is its share of the RMS.
    share = float(np.sum(sig[TRAJ_POSE_DIM:].astype(np.float64) ** 2))
    assert abs(share - movement ** 2 / weighted_rms(x_lp) ** 2) < 1e-5


def test_a_band_limited_trajectory_comes_back_exactly():
    """Poses made of the mean and harmonics 1..4 of the bar, on an uneven tempo (beats 12,
    16, 16 and 20 frames long, so every sample falls on a frame): the signature rebuilt is
    the weighted trajectory itself over its RMS."""
    rng = np.random.default_rng(3)
    beats = np.array([0, 12, 28, 44, 64])
    F = 64
    frames = np.arange(F)
    phase = 2 * np.pi * np.interp(frames, beats, np.arange(5.0)) / 4.0  # bar phase of every frame
    mean = rng.normal(size=TRAJ_POSE_DIM)
    poses = np.tile(mean, (F, 1))
    for h in range(1, TRAJ_HARMONICS + 1):
        a, b = rng.normal(size=(2, TRAJ_POSE_DIM)) * 0.8 / h
        poses += np.outer(np.cos(h * phase), a) + np.outer(np.sin(h * phase), b)
    poses = poses.reshape(F, 16, 3)
    sig = trajectory_signature(poses, beats, LINK_WEIGHTS)
    at = np.interp(np.arange(T) * 4.0 / T, np.arange(5.0), beats).astype(int)  # the sample frames
    x = (poses[at] * np.sqrt(LINK_WEIGHTS)[None, :, None]).reshape(T, TRAJ_POSE_DIM)
    np.testing.assert_allclose(low_passed(x), x, atol=1e-9)  # band-limited: nothing to low-pass
    check_signature_is_the_trajectory(sig, x)


def test_a_dance_s_link_directions_come_back_low_passed():
    """A generated arm dance's body-frame link directions, beats between frames: the
    signature rebuilt is the sampled (linear interpolation in beats), link-weighted and
    low-passed trajectory over its RMS."""
    dirs = body_frame_link_dirs(dance("arms", n_frames=140, fps=60.0))
    beats = np.array([0.0, 29.6, 61.3, 92.5, 121.0])
    sig = trajectory_signature(dirs[:122], beats, LINK_WEIGHTS)
    at = np.interp(np.arange(T) * 4.0 / T, np.arange(5.0), beats)
    flat = dirs[:122].reshape(122, TRAJ_POSE_DIM)
    x = np.stack([np.interp(at, np.arange(122), flat[:, d]) for d in range(TRAJ_POSE_DIM)], axis=1)
    x = x * np.repeat(np.sqrt(LINK_WEIGHTS), 3)[None, :]
    check_signature_is_the_trajectory(sig, low_passed(x))
