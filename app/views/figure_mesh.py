"""The figure and the floor as numpy meshes (no GL context needed).

:class:`FigureGeometry` builds capsule bones and joint spheres on the CPU for
one pose at a time; ``floor_lines``, ``floor_fill`` and ``disc`` are the static
floor grid, floor fill and blob-shadow meshes the renderer uploads once.
World space is the canonical skeleton's (Y-up, metres, the figure faces +Z).
"""
from __future__ import annotations

import math

import numpy as np

from engine.motion import quat
from engine.motion.skeleton import Skeleton

CENTER_COLOUR = (0.86, 0.87, 0.91)
LEFT_COLOUR = (0.96, 0.56, 0.34)  # character's left: warm coral
RIGHT_COLOUR = (0.30, 0.70, 0.88)  # character's right: teal
FACE_COLOUR = (0.20, 0.22, 0.28)

# Bone radii (metres) at the parent and child end, by the parent joint's name
# with its Left/Right prefix removed; the child name disambiguates Hips/Chest.
_BONE_RADII = {
    ("Hips", "Spine"): (0.085, 0.080),
    ("Spine", "Chest"): (0.080, 0.095),
    ("Chest", "Neck"): (0.095, 0.060),
    ("Neck", "Head"): (0.040, 0.040),
    ("Chest", "Shoulder"): (0.045, 0.045),
    ("Shoulder", "Arm"): (0.045, 0.048),
    ("Arm", "ForeArm"): (0.048, 0.038),
    ("ForeArm", "Hand"): (0.036, 0.028),
    ("Hand", None): (0.030, 0.020),
    ("Hips", "UpLeg"): (0.065, 0.068),
    ("UpLeg", "Leg"): (0.070, 0.050),
    ("Leg", "Foot"): (0.050, 0.038),
    ("Foot", "ToeBase"): (0.038, 0.030),
    ("ToeBase", None): (0.030, 0.022),
}
_DEFAULT_RADII = (0.04, 0.035)
HEAD_RADIUS = 0.105


def _side(name: str) -> str:
    return "L" if name.startswith("Left") else "R" if name.startswith("Right") else "C"


def _base(name: str) -> str:
    for prefix in ("Left", "Right"):
        if name.startswith(prefix):
            return name[len(prefix):]
    return name


def _colour(name: str):
    return {"L": LEFT_COLOUR, "R": RIGHT_COLOUR, "C": CENTER_COLOUR}[_side(name)]


def _unit_sphere(stacks: int = 10, slices: int = 16):
    """Vertices ``(V, 3)`` on the unit sphere and triangle indices ``(T*3,)``."""
    phi = np.linspace(0.0, math.pi, stacks + 1)
    theta = np.linspace(0.0, 2.0 * math.pi, slices + 1)
    st, ct = np.sin(theta), np.cos(theta)
    verts = np.stack(
        [np.outer(np.sin(phi), ct), np.repeat(np.cos(phi)[:, None], slices + 1, axis=1), np.outer(np.sin(phi), st)],
        axis=-1,
    ).reshape(-1, 3)
    idx = []
    w = slices + 1
    for i in range(stacks):
        for k in range(slices):
            a, b, c, d = i * w + k, i * w + k + 1, (i + 1) * w + k, (i + 1) * w + k + 1
            idx += [a, c, b, b, c, d]
    return verts, np.array(idx, dtype=np.uint32)


class FigureGeometry:
    """Turns joint positions into one lit triangle mesh (bones as tapered capsules).

    ``points(pos, rot)`` maps FK output ``(F, J, 3)``/``(F, J, 4)`` to the
    figure's key points ``(F, P, 3)`` (joints, end sites, head centre, eyes);
    ``build(points (P, 3))`` returns the vertex array ``(V, 9)`` float32
    (position, normal, colour) for ``indices`` (static per skeleton). The
    returned array is reused between calls (only positions and bone normals
    change per frame). ``detail="low"`` tessellates less, for small previews.
    """

    # bone ring vertices, joint sphere (stacks, slices), head sphere (stacks, slices)
    DETAIL = {"high": (16, (6, 12), (12, 20)), "low": (8, (3, 6), (8, 12))}

    def __init__(self, skeleton: Skeleton, detail: str = "high"):
        self.skeleton = skeleton
        self.detail = detail
        self.RING, joint_res, head_res = self.DETAIL[detail]
        names = skeleton.names
        J = skeleton.n_joints
        # Extra points, each (joint, local offset): end sites, head centre, eyes.
        extras: list[tuple[int, np.ndarray]] = []
        end_point = {}
        for j, off in sorted(skeleton.end_sites.items()):
            end_point[j] = J + len(extras)
            extras.append((j, np.asarray(off, dtype=np.float64)))
        head = names.index("Head") if "Head" in names else None
        self.head_centre = None
        self.face_points = []
        if head is not None:
            top = np.asarray(skeleton.end_sites.get(head, (0.0, 0.18, 0.0)), dtype=np.float64)
            self.head_centre = J + len(extras)
            extras.append((head, top * 0.5))
            # Two eyes on the face side (+Z) show which way the dancer looks.
            for x in (-0.036, 0.036):
                self.face_points.append(J + len(extras))
                extras.append((head, top * 0.55 + np.array([x, 0.0, HEAD_RADIUS * 0.88])))
        self.extra_joint = np.array([e[0] for e in extras], dtype=np.int64)
        self.extra_offset = np.array([e[1] for e in extras], dtype=np.float64).reshape(-1, 3)
        self.n_points = J + len(extras)

        bones = []  # (a, b, r0, r1, colour)
        for j in range(1, J):
            p = int(skeleton.parents[j])
            if head is not None and p == head:
                continue
            pb, cb = _base(names[p]), _base(names[j])
            key = (pb, cb) if (pb, cb) in _BONE_RADII else (pb, "Shoulder" if "Shoulder" in cb else "UpLeg" if "UpLeg" in cb else cb)
            r = _BONE_RADII.get(key, _DEFAULT_RADII)
            colour = _colour(names[j]) if _side(names[p]) == "C" else _colour(names[p])
            bones.append((p, j, r[0], r[1], colour))
        for j, pt in end_point.items():
            if j == head:
                continue
            r = _BONE_RADII.get((_base(names[j]), None), _DEFAULT_RADII)
            bones.append((j, pt, r[0], r[1], _colour(names[j])))
        # A pelvis bar between the hip joints gives the figure a readable waist.
        if "LeftUpLeg" in names and "RightUpLeg" in names:
            bones.append((names.index("LeftUpLeg"), names.index("RightUpLeg"), 0.068, 0.068, CENTER_COLOUR))
        self.bone_a = np.array([b[0] for b in bones], dtype=np.int64)
        self.bone_b = np.array([b[1] for b in bones], dtype=np.int64)
        self.bone_r0 = np.array([b[2] for b in bones])
        self.bone_r1 = np.array([b[3] for b in bones])
        self.bone_colour = np.array([b[4] for b in bones], dtype=np.float64)

        # Joint spheres, as wide as the widest bone end meeting there, so chains read as capsules.
        radius = np.zeros(self.n_points)
        for a, b, r0, r1 in zip(self.bone_a, self.bone_b, self.bone_r0, self.bone_r1):
            radius[a] = max(radius[a], r0)
            radius[b] = max(radius[b], r1)
        joints = [(i, radius[i], _colour(names[i]) if i < J else _colour(names[self.extra_joint[i - J]]))
                  for i in range(self.n_points) if radius[i] > 0]
        joints += [(i, 0.02, FACE_COLOUR) for i in self.face_points]
        head_sphere = [(self.head_centre, HEAD_RADIUS, CENTER_COLOUR)] if self.head_centre is not None else []
        theta = np.linspace(0.0, 2.0 * math.pi, self.RING, endpoint=False)
        self._cos, self._sin = np.cos(theta), np.sin(theta)
        B = len(bones)
        self.n_bone_vertices = B * 2 * self.RING
        # Sphere groups share a tessellation: the joints (mostly hidden in the
        # capsules, so coarse) and the head (large on screen, so finer).
        self._groups = []
        start = self.n_bone_vertices
        for spheres, (stacks, slices) in ((joints, joint_res), (head_sphere, head_res)):
            if not spheres:
                continue
            unit, unit_idx = _unit_sphere(stacks, slices)
            point = np.array([q[0] for q in spheres], dtype=np.int64)
            # Keep the sphere's corners just inside the bone's flat faces: a sphere
            # as wide as the bone pokes its vertices through them as bright specks.
            shrink = math.cos(math.pi / self.RING) * 0.995
            r = np.array([q[1] for q in spheres]) * (shrink if spheres is joints else 1.0)
            colour = np.array([q[2] for q in spheres], dtype=np.float64)
            self._groups.append(dict(point=point, radius=r, colour=colour, unit=unit, unit_idx=unit_idx, start=start,
                                     offsets=(r[:, None, None] * unit[None]).astype(np.float32)))
            start += len(point) * len(unit)
        self.n_vertices = start
        self.sphere_point = np.concatenate([g["point"] for g in self._groups]) if self._groups else np.zeros(0, int)
        self.sphere_r = np.concatenate([g["radius"] for g in self._groups]) if self._groups else np.zeros(0)
        self.indices = self._build_indices()
        # The vertex buffer, with everything that never changes filled in once.
        self._buf = np.zeros((self.n_vertices, 9), dtype=np.float32)
        bone_view = self._buf[: self.n_bone_vertices].reshape(B, 2, self.RING, 9)
        bone_view[..., 6:9] = self.bone_colour[:, None, None, :]
        for g in self._groups:
            view = self._group_view(g)
            view[..., 3:6] = g["unit"][None]
            view[..., 6:9] = g["colour"][:, None, :]
        self._dr = (self.bone_r0 - self.bone_r1)[:, None, None]
        self._r0 = self.bone_r0[:, None, None]
        self._r1 = self.bone_r1[:, None, None]

    def _group_view(self, g) -> np.ndarray:
        n, vs = len(g["point"]), len(g["unit"])
        return self._buf[g["start"]: g["start"] + n * vs].reshape(n, vs, 9)

    def _build_indices(self) -> np.ndarray:
        K = self.RING
        k = np.arange(K)
        k1 = (k + 1) % K
        quad = np.stack([k, K + k, k1, k1, K + k, K + k1], axis=1).reshape(-1)
        B = len(self.bone_a)
        parts = [(quad[None, :] + (np.arange(B) * 2 * K)[:, None]).reshape(-1)]
        for g in self._groups:
            vs = len(g["unit"])
            parts.append((g["unit_idx"][None, :] + (g["start"] + np.arange(len(g["point"])) * vs)[:, None]).reshape(-1))
        return np.concatenate(parts).astype(np.uint32)

    def points(self, pos: np.ndarray, rot: np.ndarray) -> np.ndarray:
        """Key points ``(F, P, 3)`` float32 from FK world positions and rotations."""
        if len(self.extra_joint):
            ex = pos[:, self.extra_joint] + quat.apply(rot[:, self.extra_joint], self.extra_offset[None])
            pts = np.concatenate([pos, ex], axis=1)
        else:
            pts = pos
        return np.ascontiguousarray(pts, dtype=np.float32)

    def build(self, pts: np.ndarray) -> np.ndarray:
        """Vertex array ``(V, 9)`` float32 (xyz, normal, rgb) for one pose ``(P, 3)`` metres."""
        pts = np.asarray(pts, dtype=np.float64)
        pa, pb = pts[self.bone_a], pts[self.bone_b]
        d = pb - pa
        length = np.sqrt(np.einsum("ij,ij->i", d, d))[:, None]
        axis = np.where(length > 1e-9, d / np.maximum(length, 1e-9), np.array([0.0, 1.0, 0.0]))
        ref = np.where(np.abs(axis[:, :1]) < 0.9, np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))
        u = np.cross(axis, ref)
        u /= np.sqrt(np.einsum("ij,ij->i", u, u))[:, None]
        v = np.cross(axis, u)
        radial = self._cos[None, :, None] * u[:, None, :] + self._sin[None, :, None] * v[:, None, :]  # (B, K, 3)
        normal = radial * length[:, None, :] + axis[:, None, :] * self._dr
        normal /= np.sqrt(np.einsum("ijk,ijk->ij", normal, normal))[:, :, None]
        B, K = len(pa), self.RING
        bone = self._buf[: self.n_bone_vertices].reshape(B, 2, K, 9)
        bone[:, 0, :, 0:3] = pa[:, None, :] + self._r0 * radial
        bone[:, 1, :, 0:3] = pb[:, None, :] + self._r1 * radial
        bone[:, 0, :, 3:6] = normal
        bone[:, 1, :, 3:6] = normal
        for g in self._groups:
            self._group_view(g)[:, :, 0:3] = pts[g["point"]].astype(np.float32)[:, None, :] + g["offsets"]
        return self._buf


def floor_lines(extent: float, spacing: float = 0.5, major_every: int = 4, piece: float = 2.0) -> np.ndarray:
    """Grid line segments on y = 0 around the origin: ``(V, 4)`` float32 (x, y, z, kind), GL_LINES.

    kind: 0 minor / 1 major for lines of constant z (running along x), 10 / 11
    for lines of constant x (running along z); the vertex shader shifts the
    grid by a multiple of the major spacing and colours the world axes. Lines
    are cut into ``piece``-long segments so the per-vertex distance fade is
    smooth enough; every segment costs llvmpipe a setup, so they stay long.
    """
    n = int(math.ceil(extent / spacing))
    n += (-n) % major_every
    idx = np.arange(-n, n + 1)
    coord = idx * spacing
    kind = np.where(idx % major_every == 0, 1.0, 0.0)
    half = n * spacing
    start = np.arange(-half, half - 1e-9, piece)
    L = len(coord)
    c = np.broadcast_to(coord[:, None, None], (L, len(start), 2))
    run = np.stack([start, np.minimum(start + piece, half)], axis=-1)[None].repeat(L, axis=0)  # (L, S, 2)
    k = np.broadcast_to(kind[:, None, None], c.shape)
    zero = np.zeros(c.shape)
    along_x = np.stack([run, zero, c, k], axis=-1).reshape(-1, 4)
    along_z = np.stack([c, zero, run, k + 10.0], axis=-1).reshape(-1, 4)
    return np.concatenate([along_x, along_z]).astype(np.float32)


def floor_fill(rings=(0.0, 0.25, 0.5, 0.75, 1.0), segments: int = 48) -> np.ndarray:
    """A unit polar floor on y = 0: triangles ``(V, 4)`` float32 (x, y, z, radius fraction)."""
    a = np.linspace(0.0, 2.0 * math.pi, segments + 1)
    r = np.asarray(rings)
    pts = np.stack([np.cos(a)[None, :] * r[:, None], np.zeros((len(r), len(a))),
                    np.sin(a)[None, :] * r[:, None], np.broadcast_to(r[:, None], (len(r), len(a)))], axis=-1)
    tris = []
    for i in range(len(r) - 1):
        for k in range(segments):
            p00, p01, p10, p11 = pts[i, k], pts[i, k + 1], pts[i + 1, k], pts[i + 1, k + 1]
            tris += [p00, p10, p01, p01, p10, p11]
    return np.array(tris, dtype=np.float32)


def disc(segments: int = 32):
    """A unit disc on y = 0 as a triangle fan: ``(V, 4)`` float32 (x, y, z, centre weight)."""
    a = np.linspace(0.0, 2.0 * math.pi, segments + 1)
    ring = np.stack([np.cos(a), np.zeros_like(a), np.sin(a), np.zeros_like(a)], 1)
    return np.concatenate([[[0.0, 0.0, 0.0, 1.0]], ring]).astype(np.float32)
