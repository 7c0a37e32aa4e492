"""Quaternion helpers, vectorised over any leading shape.

Convention, everywhere in Furitsuke: quaternions are ``(..., 4)`` arrays in
**xyzw** order (scipy's ``Rotation.as_quat()`` order), unit length, and a
rotation ``q`` maps a vector ``v`` to ``q * v * q⁻¹`` (active rotation).
``mul(a, b)`` applies ``b`` first, then ``a`` (like matrices: ``A @ B``).
"""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])


def identity(shape=()) -> np.ndarray:
    """Identity quaternions of the given leading shape: ``shape + (4,)``."""
    q = np.zeros(tuple(np.atleast_1d(shape)) + (4,) if shape != () else (4,))
    q[..., 3] = 1.0
    return q


def mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` (xyzw), broadcast over leading axes."""
    ax, ay, az, aw = np.moveaxis(np.asarray(a, dtype=np.float64), -1, 0)
    bx, by, bz, bw = np.moveaxis(np.asarray(b, dtype=np.float64), -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def conj(q: np.ndarray) -> np.ndarray:
    """Inverse of a unit quaternion."""
    q = np.asarray(q, dtype=np.float64)
    return q * np.array([-1.0, -1.0, -1.0, 1.0])


def apply(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors ``v (..., 3)`` by quaternions ``q (..., 4)``."""
    q = np.asarray(q, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    u = q[..., :3]
    w = q[..., 3:4]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def normalize(q: np.ndarray) -> np.ndarray:
    q = np.asarray(q, dtype=np.float64)
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    return q / np.where(n > 0, n, 1.0)


def make_continuous(q: np.ndarray, axis: int = 0) -> np.ndarray:
    """Flip signs along ``axis`` so consecutive quaternions lie in one hemisphere.

    Needed before any linear blend or spline of quaternion components.
    """
    q = np.array(q, dtype=np.float64, copy=True)
    q = np.moveaxis(q, axis, 0)
    for i in range(1, q.shape[0]):
        d = np.sum(q[i] * q[i - 1], axis=-1)
        q[i][d < 0] *= -1.0
    return np.moveaxis(q, 0, axis)


def slerp(a: np.ndarray, b: np.ndarray, t) -> np.ndarray:
    """Spherical interpolation from ``a`` to ``b`` at ``t`` in [0, 1], broadcast."""
    a = normalize(a)
    b = normalize(b)
    t = np.asarray(t, dtype=np.float64)[..., None]
    d = np.sum(a * b, axis=-1, keepdims=True)
    b = np.where(d < 0, -b, b)
    d = np.abs(d)
    theta = np.arccos(np.clip(d, -1.0, 1.0))
    s = np.sin(theta)
    small = s < 1e-6
    s_safe = np.where(small, 1.0, s)
    wa = np.where(small, 1.0 - t, np.sin((1.0 - t) * theta) / s_safe)
    wb = np.where(small, t, np.sin(t * theta) / s_safe)
    return normalize(wa * a + wb * b)


def between(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Shortest-arc rotation taking direction ``u`` onto ``v`` (both ``(..., 3)``).

    Zero-length inputs give the identity; opposite vectors turn about an
    arbitrary perpendicular axis.
    """
    u = np.asarray(u, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    nu = np.linalg.norm(u, axis=-1, keepdims=True)
    nv = np.linalg.norm(v, axis=-1, keepdims=True)
    ok = (nu[..., 0] > 1e-12) & (nv[..., 0] > 1e-12)
    u = u / np.where(nu > 1e-12, nu, 1.0)
    v = v / np.where(nv > 1e-12, nv, 1.0)
    d = np.sum(u * v, axis=-1)
    axis = np.cross(u, v)
    q = np.concatenate([axis, (1.0 + d)[..., None]], axis=-1)
    opposite = d < -1.0 + 1e-9
    if np.any(opposite):
        ref = np.where(np.abs(u[..., :1]) < 0.9, np.array([1.0, 0, 0]), np.array([0, 1.0, 0]))
        perp = np.cross(u, ref)
        perp /= np.linalg.norm(perp, axis=-1, keepdims=True)
        q = np.where(opposite[..., None], np.concatenate([perp, np.zeros_like(d)[..., None]], axis=-1), q)
    q = normalize(q)
    return np.where(ok[..., None], q, IDENTITY)


def from_matrix(m: np.ndarray) -> np.ndarray:
    """Rotation matrices ``(..., 3, 3)`` to quaternions ``(..., 4)``."""
    m = np.asarray(m, dtype=np.float64)
    shape = m.shape[:-2]
    return Rotation.from_matrix(m.reshape(-1, 3, 3)).as_quat().reshape(shape + (4,))


def to_matrix(q: np.ndarray) -> np.ndarray:
    q = np.asarray(q, dtype=np.float64)
    shape = q.shape[:-1]
    return Rotation.from_quat(q.reshape(-1, 4)).as_matrix().reshape(shape + (3, 3))


def yaw_about_y(q: np.ndarray, forward=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Heading angle (radians, about +Y) of the ``forward`` axis rotated by ``q``."""
    f = apply(q, np.broadcast_to(np.asarray(forward, dtype=np.float64), np.shape(q)[:-1] + (3,)))
    return np.arctan2(f[..., 0], f[..., 2])


def from_yaw(angle) -> np.ndarray:
    """Rotation about +Y by ``angle`` radians, as quaternions ``(..., 4)``."""
    a = np.asarray(angle, dtype=np.float64) * 0.5
    z = np.zeros_like(a)
    return np.stack([z, np.sin(a), z, np.cos(a)], axis=-1)
