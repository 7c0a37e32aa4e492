"""Quaternion helpers, vectorised over any leading shape.

Convention, everywhere in Furitsuke: quaternions are ``(..., 4)`` arrays in
**xyzw** order (scipy's ``Rotation.as_quat()`` order), unit length, and a
rotation ``q`` maps a vector ``v`` to ``q * v * q⁻¹`` (active rotation).
``mul(a, b)`` applies ``b`` first, then ``a`` (like matrices: ``A @ B``).
"""
from __future__ import annotations

import numpy as np

IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])


def identity(shape=()) -> np.ndarray:
    """Identity quaternions of the given leading shape: ``shape + (4,)``."""
    q = np.zeros(tuple(np.atleast_1d(shape)) + (4,) if shape != () else (4,))
    q[..., 3] = 1.0
    return q


def mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` (xyzw), broadcast over leading axes."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    ax, ay, az, aw = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bx, by, bz, bw = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = aw * bx + ax * bw + ay * bz - az * by
    out[..., 1] = aw * by - ax * bz + ay * bw + az * bx
    out[..., 2] = aw * bz + ax * by - ay * bx + az * bw
    out[..., 3] = aw * bw - ax * bx - ay * by - az * bz
    return out


def conj(q: np.ndarray) -> np.ndarray:
    """Inverse of a unit quaternion."""
    q = np.asarray(q, dtype=np.float64)
    return q * np.array([-1.0, -1.0, -1.0, 1.0])


def apply(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors ``v (..., 3)`` by quaternions ``q (..., 4)``."""
    q = np.asarray(q, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    vx, vy, vz = v[..., 0], v[..., 1], v[..., 2]
    # v + 2w(u x v) + 2u x (u x v), written out per component for speed
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    out = np.empty(np.broadcast_shapes(q.shape[:-1], v.shape[:-1]) + (3,))
    out[..., 0] = vx + w * tx + (y * tz - z * ty)
    out[..., 1] = vy + w * ty + (z * tx - x * tz)
    out[..., 2] = vz + w * tz + (x * ty - y * tx)
    return out


def normalize(q: np.ndarray) -> np.ndarray:
    q = np.asarray(q, dtype=np.float64)
    # np.linalg.norm's own sum (its special case for one axis), without its checks: the same bits
    n = np.sqrt(np.add.reduce(q * q, axis=-1, keepdims=True))
    return q / np.where(n > 0, n, 1.0)


def make_continuous(q: np.ndarray, axis: int = 0) -> np.ndarray:
    """Flip signs along ``axis`` so consecutive quaternions lie in one hemisphere.

    Needed before any linear blend or spline of quaternion components. Loop-free:
    each step's sign is the running product of the neighbour dot-product signs.
    """
    q = np.moveaxis(np.array(q, dtype=np.float64, copy=True), axis, 0)
    if q.shape[0] > 1:
        d = np.sum(q[1:] * q[:-1], axis=-1)
        step = np.where(d < 0, -1.0, 1.0)
        sign = np.concatenate([np.ones((1,) + step.shape[1:]), np.cumprod(step, axis=0)], axis=0)
        q *= sign[..., None]
    return np.moveaxis(q, 0, axis)


def slerp(a: np.ndarray, b: np.ndarray, t) -> np.ndarray:
    """Spherical interpolation from ``a`` to ``b`` at ``t`` in [0, 1], broadcast."""
    a = normalize(a)
    b = normalize(b)
    t = np.asarray(t, dtype=np.float64)[..., None]
    d = np.sum(a * b, axis=-1, keepdims=True)
    b = np.where(d < 0, -b, b)
    d = np.abs(d)
    theta = np.arccos(np.minimum(d, 1.0))  # d >= 0 here: the clip's upper bound alone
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
    from scipy.spatial.transform import Rotation  # here: scipy.spatial costs a start-up about a second

    m = np.asarray(m, dtype=np.float64)
    shape = m.shape[:-2]
    return Rotation.from_matrix(m.reshape(-1, 3, 3)).as_quat().reshape(shape + (4,))


def to_matrix(q: np.ndarray) -> np.ndarray:
    """Quaternions ``(..., 4)`` (normalised here) to rotation matrices ``(..., 3, 3)``."""
    q = normalize(np.asarray(q, dtype=np.float64))
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], axis=-1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], axis=-1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], axis=-1),
    ], axis=-2)


def yaw_about_y(q: np.ndarray, forward=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Heading angle (radians, about +Y) of the ``forward`` axis rotated by ``q``."""
    f = apply(q, np.broadcast_to(np.asarray(forward, dtype=np.float64), np.shape(q)[:-1] + (3,)))
    return np.arctan2(f[..., 0], f[..., 2])


def from_yaw(angle) -> np.ndarray:
    """Rotation about +Y by ``angle`` radians, as quaternions ``(..., 4)``."""
    a = np.asarray(angle, dtype=np.float64) * 0.5
    z = np.zeros_like(a)
    return np.stack([z, np.sin(a), z, np.cos(a)], axis=-1)
