"""OpenGL helpers for the skeleton views: camera maths, shaders, figure geometry.

The camera maths and :class:`FigureGeometry` are plain numpy (testable without
a GL context); :class:`GLRenderer` holds one context's programs and buffers;
``surface_format()`` is the Qt format every view shares.

Conventions: world space is the canonical skeleton's (Y-up, metres, the
figure faces +Z). Matrices are row-major numpy ``(4, 4)`` float arrays acting
on column vectors (``clip = proj @ view @ p``); they are uploaded with
``transpose=GL_TRUE``.
"""
from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass

import numpy as np

from engine import quat
from engine.skeleton import Skeleton

# ---------------------------------------------------------------------------
# Surface format
# ---------------------------------------------------------------------------


from .gl_format import surface_format  # noqa: E402,F401  (the window sets it before numpy and GL are imported)


# ---------------------------------------------------------------------------
# Camera maths
# ---------------------------------------------------------------------------


def perspective(fovy_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    f = 1.0 / math.tan(math.radians(fovy_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = f / max(aspect, 1e-6)
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    eye = np.asarray(eye, dtype=np.float64)
    target = np.asarray(target, dtype=np.float64)
    f = target - eye
    f /= max(np.linalg.norm(f), 1e-12)
    s = np.cross(f, up)
    if np.linalg.norm(s) < 1e-9:  # looking straight up or down
        s = np.cross(f, (0.0, 0.0, 1.0))
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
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


# ---------------------------------------------------------------------------
# Figure geometry: capsule bones and joint spheres built on the CPU with numpy
# ---------------------------------------------------------------------------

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


# ---------------------------------------------------------------------------
# Shaders (one source, compiled as GLSL 3.30 core or 1.20)
# ---------------------------------------------------------------------------

_HEADERS = {
    330: ("#version 330 core\n#define ATTR in\n#define VARYING out\n",
          "#version 330 core\n#define VARYING in\nout vec4 frag_colour;\n#define FRAG_COLOUR frag_colour\n"
          "#define TEXTURE texture\n"),
    120: ("#version 120\n#define ATTR attribute\n#define VARYING varying\n",
          "#version 120\n#define VARYING varying\n#define FRAG_COLOUR gl_FragColor\n#define TEXTURE texture2D\n"),
}

FIGURE_VS = """
ATTR vec3 a_pos;
ATTR vec3 a_normal;
ATTR vec3 a_colour;
uniform mat4 u_mvp;
uniform mat4 u_view;
VARYING vec3 v_normal;
VARYING vec3 v_colour;
VARYING vec3 v_view_pos;
void main() {
    gl_Position = u_mvp * vec4(a_pos, 1.0);
    v_normal = mat3(u_view) * a_normal;
    v_view_pos = (u_view * vec4(a_pos, 1.0)).xyz;
    v_colour = a_colour;
}
"""

# Lights are fixed to the camera (key from upper left, fill from the right),
# so the figure reads well from any orbit; the ambient term is a sky/ground
# hemisphere around world up.
FIGURE_FS = """
VARYING vec3 v_normal;
VARYING vec3 v_colour;
VARYING vec3 v_view_pos;
uniform vec3 u_up_view;
uniform vec3 u_tint;
void main() {
    vec3 n = normalize(v_normal);
    vec3 e = normalize(-v_view_pos);
    if (dot(n, e) < 0.0) n = -n;
    vec3 key = normalize(vec3(-0.45, 0.75, 0.55));
    vec3 fill = normalize(vec3(0.7, 0.15, 0.45));
    float diffuse = 0.72 * max(dot(n, key), 0.0) + 0.22 * max(dot(n, fill), 0.0);
    float hemi = mix(0.20, 0.42, 0.5 + 0.5 * dot(n, u_up_view));
    float spec = 0.28 * pow(max(dot(n, normalize(key + e)), 0.0), 28.0);
    float rim = 0.18 * pow(1.0 - max(dot(n, e), 0.0), 3.0);
    vec3 c = v_colour * (hemi + diffuse) + vec3(spec + rim);
    FRAG_COLOUR = vec4(c * u_tint, 1.0);
}
"""

# The floor: a polar fill fading from the floor colour into the background,
# world-fixed grid lines (0.5 m, major every 2 m, coloured axes) fading with
# distance, and a soft blob shadow under the dancer. All colour work is per
# vertex: per-pixel maths over the floor's large area is what llvmpipe pays for.
FLOOR_VS = """
ATTR vec4 a_pos;          // unit polar floor: xyz, radius fraction in w
uniform mat4 u_mvp;
uniform vec2 u_centre;
uniform float u_extent;
uniform vec3 u_background;
uniform vec3 u_floor;
VARYING vec3 v_colour;
void main() {
    vec3 p = vec3(a_pos.x * u_extent + u_centre.x, 0.0, a_pos.z * u_extent + u_centre.y);
    gl_Position = u_mvp * vec4(p, 1.0);
    v_colour = mix(u_floor, u_background, smoothstep(0.3, 1.0, a_pos.w));
}
"""

LINES_VS = """
ATTR vec4 a_pos;          // xyz around the origin, kind in w (see floor_lines)
uniform mat4 u_mvp;
uniform vec2 u_offset;    // grid shift, a multiple of the major spacing
uniform vec2 u_centre;
uniform float u_extent;
uniform vec3 u_background;
VARYING vec3 v_colour;
void main() {
    vec3 p = vec3(a_pos.x + u_offset.x, 0.0, a_pos.z + u_offset.y);
    gl_Position = u_mvp * vec4(p, 1.0);
    bool along_z = a_pos.w > 9.5;
    float kind = along_z ? a_pos.w - 10.0 : a_pos.w;
    vec3 c = kind > 0.5 ? vec3(0.44, 0.46, 0.54) : vec3(0.31, 0.33, 0.39);
    if (abs(along_z ? p.x : p.z) < 1e-3)
        c = along_z ? vec3(0.36, 0.47, 0.78) : vec3(0.74, 0.37, 0.37);
    float fade = 1.0 - smoothstep(0.3 * u_extent, 0.95 * u_extent, length(p.xz - u_centre));
    v_colour = mix(u_background, c, fade);
}
"""

COLOUR_FS = """
VARYING vec3 v_colour;
void main() {
    FRAG_COLOUR = vec4(v_colour, 1.0);
}
"""

SHADOW_VS = """
ATTR vec4 a_pos;          // unit disc: xyz, centre weight in w
uniform mat4 u_mvp;
uniform vec3 u_shadow;    // x, z, radius
VARYING float v_alpha;
void main() {
    vec3 p = vec3(a_pos.x * u_shadow.z + u_shadow.x, 0.0, a_pos.z * u_shadow.z + u_shadow.y);
    gl_Position = u_mvp * vec4(p, 1.0);
    v_alpha = 0.42 * a_pos.w;
}
"""

SHADOW_FS = """
VARYING float v_alpha;
void main() {
    FRAG_COLOUR = vec4(0.0, 0.0, 0.0, v_alpha * v_alpha / 0.42);
}
"""

# Overlays (the label): a textured quad in normalised device coordinates,
# premultiplied alpha.
OVERLAY_VS = """
ATTR vec4 a_pos;          // x, y in NDC, u, v
VARYING vec2 v_uv;
void main() {
    gl_Position = vec4(a_pos.xy, 0.0, 1.0);
    v_uv = a_pos.zw;
}
"""

OVERLAY_FS = """
VARYING vec2 v_uv;
uniform sampler2D u_texture;
void main() {
    FRAG_COLOUR = TEXTURE(u_texture, v_uv);
}
"""

ATTRIBUTES = {"a_pos": 0, "a_normal": 1, "a_colour": 2}
GRID_EXTENT = 12.0  # metres of grid drawn around the camera target
GRID_MAJOR = 2.0  # metres between major lines (the grid shifts by multiples of this)


class GLRenderer:
    """GL resources for one context: programs and buffers for the floor, figure and overlays.

    Create it inside ``initializeGL`` (the context must be current); it raises
    ``RuntimeError`` with a readable reason if the context cannot run it.
    """

    def __init__(self, grid_extent: float = GRID_EXTENT):
        from OpenGL import GL

        self.GL = GL
        version = GL.glGetString(GL.GL_VERSION)
        if not version:
            raise RuntimeError("no current OpenGL context")
        self.version_string = version.decode(errors="replace")
        self.renderer_string = (GL.glGetString(GL.GL_RENDERER) or b"?").decode(errors="replace")
        major, minor = _parse_version(self.version_string)
        if (major, minor) < (2, 1):
            raise RuntimeError(f"OpenGL 2.1 or newer is needed, this context is {self.version_string}")
        self.glsl = 330 if (major, minor) >= (3, 3) else 120
        self.vao = None
        if major >= 3:
            self.vao = GL.glGenVertexArrays(1)
            GL.glBindVertexArray(self.vao)
        self.progs = {
            "figure": self._program(FIGURE_VS, FIGURE_FS),
            "floor": self._program(FLOOR_VS, COLOUR_FS),
            "lines": self._program(LINES_VS, COLOUR_FS),
            "shadow": self._program(SHADOW_VS, SHADOW_FS),
            "overlay": self._program(OVERLAY_VS, OVERLAY_FS),
        }
        self._uniforms = {}
        (self.figure_vbo, self.figure_ibo, self.floor_vbo, self.lines_vbo,
         self.shadow_vbo, self.overlay_vbo) = GL.glGenBuffers(6)
        self._static = {}
        for name, vbo, data in (("floor", self.floor_vbo, floor_fill()),
                                ("lines", self.lines_vbo, floor_lines(grid_extent, 0.5, int(GRID_MAJOR / 0.5))),
                                ("shadow", self.shadow_vbo, disc())):
            GL.glBindBuffer(GL.GL_ARRAY_BUFFER, vbo)
            GL.glBufferData(GL.GL_ARRAY_BUFFER, data.nbytes, data, GL.GL_STATIC_DRAW)
            self._static[name] = len(data)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, 0)
        self.grid_extent = grid_extent
        self.label_texture = GL.glGenTextures(1)
        self.label_size = None  # (w, h) device pixels of the uploaded label, None when no label
        self.n_indices = 0
        self._index_key = None
        if self.vao is not None:
            GL.glBindVertexArray(0)

    # -- setup -------------------------------------------------------------
    def _program(self, vs_src: str, fs_src: str) -> int:
        GL = self.GL
        vs_head, fs_head = _HEADERS[self.glsl]
        prog = GL.glCreateProgram()
        shaders = []
        for kind, head, src in ((GL.GL_VERTEX_SHADER, vs_head, vs_src), (GL.GL_FRAGMENT_SHADER, fs_head, fs_src)):
            sh = GL.glCreateShader(kind)
            GL.glShaderSource(sh, head + src)
            GL.glCompileShader(sh)
            if not GL.glGetShaderiv(sh, GL.GL_COMPILE_STATUS):
                log = GL.glGetShaderInfoLog(sh)
                raise RuntimeError(f"shader compile failed (GLSL {self.glsl}): {_text(log)}")
            GL.glAttachShader(prog, sh)
            shaders.append(sh)
        for name, loc in ATTRIBUTES.items():
            GL.glBindAttribLocation(prog, loc, name)
        GL.glLinkProgram(prog)
        if not GL.glGetProgramiv(prog, GL.GL_LINK_STATUS):
            raise RuntimeError(f"shader link failed: {_text(GL.glGetProgramInfoLog(prog))}")
        for sh in shaders:
            GL.glDetachShader(prog, sh)
            GL.glDeleteShader(sh)
        return prog

    def _use(self, name: str) -> int:
        prog = self.progs[name]
        self.GL.glUseProgram(prog)
        return prog

    def _u(self, prog: int, name: str) -> int:
        key = (prog, name)
        loc = self._uniforms.get(key)
        if loc is None:
            loc = self._uniforms[key] = self.GL.glGetUniformLocation(prog, name)
        return loc

    def delete(self) -> None:
        """Free the GL objects (context must be current)."""
        GL = self.GL
        GL.glDeleteBuffers(6, [self.figure_vbo, self.figure_ibo, self.floor_vbo, self.lines_vbo,
                               self.shadow_vbo, self.overlay_vbo])
        GL.glDeleteTextures([self.label_texture])
        for prog in self.progs.values():
            GL.glDeleteProgram(prog)
        if self.vao is not None:
            GL.glDeleteVertexArrays(1, [self.vao])

    # -- drawing -------------------------------------------------------------
    def begin(self, background) -> None:
        GL = self.GL
        if self.vao is not None:
            GL.glBindVertexArray(self.vao)
        GL.glDisable(GL.GL_SCISSOR_TEST)
        GL.glDisable(GL.GL_STENCIL_TEST)
        GL.glColorMask(GL.GL_TRUE, GL.GL_TRUE, GL.GL_TRUE, GL.GL_TRUE)
        GL.glDepthMask(GL.GL_TRUE)
        GL.glClearColor(*background, 1.0)
        GL.glClearDepth(1.0)
        GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
        GL.glDisable(GL.GL_BLEND)
        GL.glDisable(GL.GL_CULL_FACE)
        GL.glDepthFunc(GL.GL_LESS)

    def end(self) -> None:
        """Leave the state clean for Qt (and QPainter) after our drawing."""
        GL = self.GL
        GL.glUseProgram(0)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, 0)
        GL.glBindTexture(GL.GL_TEXTURE_2D, 0)
        for loc in ATTRIBUTES.values():
            GL.glDisableVertexAttribArray(loc)
        if self.vao is not None:
            GL.glBindVertexArray(0)
        GL.glDisable(GL.GL_DEPTH_TEST)
        GL.glDisable(GL.GL_BLEND)
        GL.glDisable(GL.GL_SCISSOR_TEST)

    def _attrib4(self, vbo: int) -> None:
        GL = self.GL
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, vbo)
        GL.glEnableVertexAttribArray(0)
        GL.glVertexAttribPointer(0, 4, GL.GL_FLOAT, GL.GL_FALSE, 16, ctypes.c_void_p(0))
        GL.glDisableVertexAttribArray(1)
        GL.glDisableVertexAttribArray(2)

    def draw_floor(self, mvp, centre_xz, extent, background, floor_colour, shadow) -> None:
        """Floor fill, grid and the blob shadow ``(x, z, radius)`` (radius 0: none)."""
        GL = self.GL
        m = mvp.astype(np.float32)
        cx, cz = float(centre_xz[0]), float(centre_xz[1])
        # The fill is drawn without depth: it is the back of the scene.
        GL.glDisable(GL.GL_DEPTH_TEST)
        prog = self._use("floor")
        GL.glUniformMatrix4fv(self._u(prog, "u_mvp"), 1, GL.GL_TRUE, m)
        GL.glUniform2f(self._u(prog, "u_centre"), cx, cz)
        GL.glUniform1f(self._u(prog, "u_extent"), extent)
        GL.glUniform3f(self._u(prog, "u_background"), *background)
        GL.glUniform3f(self._u(prog, "u_floor"), *floor_colour)
        self._attrib4(self.floor_vbo)
        GL.glDrawArrays(GL.GL_TRIANGLES, 0, self._static["floor"])

        prog = self._use("lines")
        GL.glUniformMatrix4fv(self._u(prog, "u_mvp"), 1, GL.GL_TRUE, m)
        GL.glUniform2f(self._u(prog, "u_offset"), round(cx / GRID_MAJOR) * GRID_MAJOR, round(cz / GRID_MAJOR) * GRID_MAJOR)
        GL.glUniform2f(self._u(prog, "u_centre"), cx, cz)
        GL.glUniform1f(self._u(prog, "u_extent"), min(extent, self.grid_extent))
        GL.glUniform3f(self._u(prog, "u_background"), *background)
        self._attrib4(self.lines_vbo)
        GL.glDrawArrays(GL.GL_LINES, 0, self._static["lines"])

        if shadow[2] > 0:
            prog = self._use("shadow")
            GL.glUniformMatrix4fv(self._u(prog, "u_mvp"), 1, GL.GL_TRUE, m)
            GL.glUniform3f(self._u(prog, "u_shadow"), *shadow)
            self._attrib4(self.shadow_vbo)
            GL.glEnable(GL.GL_BLEND)
            # Keep the framebuffer opaque: Qt composes the widget with its alpha.
            GL.glBlendFuncSeparate(GL.GL_SRC_ALPHA, GL.GL_ONE_MINUS_SRC_ALPHA, GL.GL_ZERO, GL.GL_ONE)
            GL.glDrawArrays(GL.GL_TRIANGLE_FAN, 0, self._static["shadow"])
            GL.glDisable(GL.GL_BLEND)
        GL.glEnable(GL.GL_DEPTH_TEST)

    def draw_figure(self, mvp, view, vertices: np.ndarray, indices: np.ndarray, tint=(1.0, 1.0, 1.0)) -> None:
        """One draw call for the whole figure: ``vertices (V, 9)`` float32, ``indices`` uint32."""
        GL = self.GL
        GL.glEnable(GL.GL_DEPTH_TEST)
        prog = self._use("figure")
        GL.glUniformMatrix4fv(self._u(prog, "u_mvp"), 1, GL.GL_TRUE, mvp.astype(np.float32))
        GL.glUniformMatrix4fv(self._u(prog, "u_view"), 1, GL.GL_TRUE, view.astype(np.float32))
        up = view[:3, :3] @ np.array([0.0, 1.0, 0.0])
        GL.glUniform3f(self._u(prog, "u_up_view"), *up)
        GL.glUniform3f(self._u(prog, "u_tint"), *tint)
        GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, self.figure_ibo)
        if self._index_key is not indices:
            GL.glBufferData(GL.GL_ELEMENT_ARRAY_BUFFER, indices.nbytes, indices, GL.GL_STATIC_DRAW)
            self._index_key = indices
            self.n_indices = len(indices)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, self.figure_vbo)
        # Fresh storage every frame ("orphaning"): updating the storage the last
        # frame still reads would make the driver finish that frame first.
        GL.glBufferData(GL.GL_ARRAY_BUFFER, vertices.nbytes, vertices, GL.GL_STREAM_DRAW)
        for i in range(3):
            GL.glEnableVertexAttribArray(i)
            GL.glVertexAttribPointer(i, 3, GL.GL_FLOAT, GL.GL_FALSE, 36, ctypes.c_void_p(12 * i))
        GL.glDrawElements(GL.GL_TRIANGLES, self.n_indices, GL.GL_UNSIGNED_INT, ctypes.c_void_p(0))
        GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, 0)

    def draw_border(self, fb_width: int, fb_height: int, width: int, colour) -> None:
        """A ``width``-pixel frame around the framebuffer (scissored clears: no shading cost)."""
        GL = self.GL
        GL.glEnable(GL.GL_SCISSOR_TEST)
        GL.glClearColor(*colour, 1.0)
        for x, y, w, h in ((0, 0, fb_width, width), (0, fb_height - width, fb_width, width),
                           (0, 0, width, fb_height), (fb_width - width, 0, width, fb_height)):
            GL.glScissor(x, y, w, h)
            GL.glClear(GL.GL_COLOR_BUFFER_BIT)
        GL.glDisable(GL.GL_SCISSOR_TEST)

    def set_label_image(self, rgba: np.ndarray | None) -> None:
        """Upload the label picture ``(h, w, 4)`` uint8 premultiplied RGBA, top row first (None: no label)."""
        GL = self.GL
        if rgba is None:
            self.label_size = None
            return
        h, w = rgba.shape[:2]
        GL.glBindTexture(GL.GL_TEXTURE_2D, self.label_texture)
        GL.glPixelStorei(GL.GL_UNPACK_ALIGNMENT, 1)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MIN_FILTER, GL.GL_NEAREST)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MAG_FILTER, GL.GL_NEAREST)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_WRAP_S, GL.GL_CLAMP_TO_EDGE)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_WRAP_T, GL.GL_CLAMP_TO_EDGE)
        GL.glTexImage2D(GL.GL_TEXTURE_2D, 0, GL.GL_RGBA, w, h, 0, GL.GL_RGBA, GL.GL_UNSIGNED_BYTE,
                        np.ascontiguousarray(rgba[::-1]))
        GL.glBindTexture(GL.GL_TEXTURE_2D, 0)
        self.label_size = (w, h)

    def draw_label(self, fb_width: int, fb_height: int, x: int, y: int) -> None:
        """Draw the uploaded label with its top-left corner at framebuffer pixel (x, y) from the top."""
        if self.label_size is None:
            return
        GL = self.GL
        w, h = self.label_size
        x0, x1 = 2.0 * x / fb_width - 1.0, 2.0 * (x + w) / fb_width - 1.0
        y0, y1 = 1.0 - 2.0 * (y + h) / fb_height, 1.0 - 2.0 * y / fb_height
        quad = np.array([[x0, y0, 0, 0], [x1, y0, 1, 0], [x0, y1, 0, 1], [x1, y1, 1, 1]], dtype=np.float32)
        GL.glDisable(GL.GL_DEPTH_TEST)
        prog = self._use("overlay")
        GL.glActiveTexture(GL.GL_TEXTURE0)
        GL.glBindTexture(GL.GL_TEXTURE_2D, self.label_texture)
        GL.glUniform1i(self._u(prog, "u_texture"), 0)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, self.overlay_vbo)
        GL.glBufferData(GL.GL_ARRAY_BUFFER, quad.nbytes, quad, GL.GL_STREAM_DRAW)
        self._attrib4(self.overlay_vbo)
        GL.glEnable(GL.GL_BLEND)
        GL.glBlendFuncSeparate(GL.GL_ONE, GL.GL_ONE_MINUS_SRC_ALPHA, GL.GL_ZERO, GL.GL_ONE)
        GL.glDrawArrays(GL.GL_TRIANGLE_STRIP, 0, 4)
        GL.glDisable(GL.GL_BLEND)
        GL.glBindTexture(GL.GL_TEXTURE_2D, 0)


def _parse_version(text: str) -> tuple[int, int]:
    import re

    m = re.search(r"(\d+)\.(\d+)", text)
    return (int(m.group(1)), int(m.group(2))) if m else (0, 0)


def _text(log) -> str:
    if isinstance(log, bytes):
        log = log.decode(errors="replace")
    return " ".join(str(log).split())[:400]
