"""Camera maths for the skeleton views: projection, view and the orbit camera (plain numpy).

Conventions: world space is the canonical skeleton's (Y-up, metres, the
figure faces +Z). Matrices are row-major numpy ``(4, 4)`` float arrays acting
on column vectors (``clip = proj @ view @ p``); the renderer uploads them with
``transpose=GL_TRUE``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def perspective(fovy_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    f = 1.0 / math.tan(math.radians(fovy_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = f / max(aspect, 1e-6)
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def _cross(a, b) -> np.ndarray:
    """``np.cross`` of two 3-vectors, the same products in the same order (so the same
    bits), without its axis handling: ~50 times faster, and a preview's framing
    asks for several view matrices (``SkeletonView._fit_loop_in_view``)."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    eye = np.asarray(eye, dtype=np.float64)
    target = np.asarray(target, dtype=np.float64)
    f = target - eye
    f /= max(np.linalg.norm(f), 1e-12)
    s = _cross(f, up)
    if np.linalg.norm(s) < 1e-9:  # looking straight up or down
        s = _cross(f, (0.0, 0.0, 1.0))
    s /= np.linalg.norm(s)
    u = _cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


@dataclass
class OrbitCamera:
    """A camera orbiting ``target``: yaw about +Y from +Z, pitch up from the floor, degrees."""

    target: np.ndarray
    yaw: float = 25.0
    pitch: float = 10.0
    distance: float = 4.0
    fovy: float = 35.0

    MIN_PITCH = -20.0
    MAX_PITCH = 89.0
    MIN_DISTANCE = 0.4
    MAX_DISTANCE = 60.0

    def eye(self, target=None) -> np.ndarray:
        t = self.target if target is None else target
        yaw, pitch = math.radians(self.yaw), math.radians(self.pitch)
        d = np.array([math.cos(pitch) * math.sin(yaw), math.sin(pitch), math.cos(pitch) * math.cos(yaw)])
        return np.asarray(t, dtype=np.float64) + self.distance * d

    def view(self, target=None) -> np.ndarray:
        t = self.target if target is None else target
        return look_at(self.eye(t), t)

    def projection(self, aspect: float) -> np.ndarray:
        near = max(0.02, self.distance * 0.01)
        far = self.distance + 80.0
        return perspective(self.fovy, aspect, near, far)

    def orbit(self, dyaw: float, dpitch: float) -> None:
        self.yaw = (self.yaw + dyaw) % 360.0
        self.pitch = float(np.clip(self.pitch + dpitch, self.MIN_PITCH, self.MAX_PITCH))

    def zoom(self, factor: float) -> None:
        self.distance = float(np.clip(self.distance * factor, self.MIN_DISTANCE, self.MAX_DISTANCE))

    def pan_vectors(self) -> tuple[np.ndarray, np.ndarray]:
        """Camera right and up directions in world space."""
        v = self.view(np.zeros(3))
        return v[0, :3].copy(), v[1, :3].copy()

    def fit_distance(self, radius: float, aspect: float, margin: float = 1.08) -> float:
        """Distance at which a sphere of ``radius`` fills the view (both axes)."""
        half_v = math.radians(self.fovy) / 2.0
        half_h = math.atan(math.tan(half_v) * max(aspect, 1e-6))
        half = min(half_v, half_h)
        return radius * margin / math.sin(half)


def project(points, view: np.ndarray, proj: np.ndarray, width: int, height: int) -> np.ndarray:
    """World points ``(N, 3)`` to pixel coordinates ``(N, 2)`` (x right, y down, image space)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    h = np.concatenate([p, np.ones((len(p), 1))], axis=1)
    clip = h @ (proj @ view).T
    ndc = clip[:, :3] / clip[:, 3:4]
    x = (ndc[:, 0] * 0.5 + 0.5) * width
    y = (1.0 - (ndc[:, 1] * 0.5 + 0.5)) * height
    return np.stack([x, y], axis=1)
