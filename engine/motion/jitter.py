"""Capture jitter added to a take: what a robustness check perturbs a take by.

A mocap system's noise is, to a first approximation, independent per frame: every joint's
measured rotation is off by a small random turn and the root's position by a few millimetres.
:func:`capture_jitter` draws that (seeded) so a figure such as "the tempo moves less than 2 %
under 1° and 5 mm of jitter" can be measured again (``bench/bench_levels.py``,
``tests/test_capture_jitter.py``).
"""
from __future__ import annotations

import numpy as np

from engine.motion import quat
from engine.motion.skeleton import Motion

JOINT_JITTER_DEG = 1.0
ROOT_JITTER_M = 0.005


def capture_jitter(motion: Motion, seed: int, *, joint_deg: float = JOINT_JITTER_DEG,
                   root_m: float = ROOT_JITTER_M) -> Motion:
    """``motion`` with capture jitter, independent per frame: every joint's local rotation
    turned about a random axis by a rotation vector of ``joint_deg`` degrees RMS (angle), the
    root moved by ``root_m`` metres standard deviation per axis. Seeded by ``seed``."""
    rng = np.random.default_rng(seed)
    F, J = motion.local_rot.shape[:2]
    v = rng.normal(0.0, np.radians(joint_deg) / np.sqrt(3.0), (F, J, 3))
    a = np.linalg.norm(v, axis=-1, keepdims=True)
    turn = np.concatenate([np.sinc(a / (2 * np.pi)) * v / 2.0, np.cos(a / 2.0)], axis=-1)
    return Motion(motion.skeleton, motion.root_pos + rng.normal(0.0, root_m, motion.root_pos.shape),
                  quat.mul(motion.local_rot, turn), motion.fps)
