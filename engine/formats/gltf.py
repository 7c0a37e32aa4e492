"""Write a canonical dance as glTF 2.0 binary (GLB) for Blender, Unity, Godot and three.js.

glTF's axes are ours (right-handed, Y up, metres, the asset faces +Z), so no
conversion is needed. The file holds:

- one node per canonical joint, in a hierarchy, each at its rest offset;
- a skin over all the joints (inverse bind matrices of the T-pose), so
  Blender's importer makes an armature rather than empties;
- with ``mesh=True`` a simple figure: a capsule per bone, each skinned
  rigidly to the bone's parent joint, so plain viewers show a figure;
- one animation: a rotation channel per joint and the hips' translation,
  30 fps (resampled), LINEAR samplers, times strictly increasing, every
  accessor with its ``min``/``max``.

:class:`GltfBuilder` is shared with :mod:`engine.formats.vrma`.
"""
from __future__ import annotations

import json
import struct

import numpy as np

from engine.motion import quat
from engine.atomic import replacing
from engine.motion.skeleton import CANONICAL, CANONICAL_HIP_HEIGHT, Motion
from engine.formats.resample import resample
from engine.messages import msg

FPS = 30.0
FLOAT, USHORT, UBYTE, UINT = 5126, 5123, 5121, 5125
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963
_TYPES = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4", 16: "MAT4"}


class GltfBuilder:
    """Accumulates a glTF JSON document and its one binary buffer."""

    def __init__(self):
        self.doc: dict = {"asset": {"version": "2.0", "generator": "Furitsuke"}, "scene": 0,
                          "scenes": [{"nodes": []}], "nodes": [], "buffers": [], "bufferViews": [],
                          "accessors": []}
        self.chunks: list[bytes] = []
        self.offset = 0

    def accessor(self, array, *, component=FLOAT, target=None, minmax=True, normalized=False) -> int:
        """Add ``array (count, n)`` (or ``(count,)``) as its own buffer view; the accessor index."""
        a = np.asarray(array)
        count = a.shape[0]
        width = 1 if a.ndim == 1 else int(np.prod(a.shape[1:]))
        dtype = {FLOAT: "<f4", USHORT: "<u2", UBYTE: "u1", UINT: "<u4"}[component]
        flat = np.ascontiguousarray(a.reshape(count, width).astype(dtype))
        raw = flat.tobytes()
        view = {"buffer": 0, "byteOffset": self.offset, "byteLength": len(raw)}
        if target is not None:
            view["target"] = target
        pad = (-len(raw)) % 4
        self.chunks.append(raw + b"\0" * pad)
        self.offset += len(raw) + pad
        self.doc["bufferViews"].append(view)
        acc = {"bufferView": len(self.doc["bufferViews"]) - 1, "componentType": component, "count": count,
               "type": _TYPES[width]}
        if normalized:
            acc["normalized"] = True
        if minmax:
            acc["min"] = [_num(v) for v in flat.min(axis=0)]
            acc["max"] = [_num(v) for v in flat.max(axis=0)]
        self.doc["accessors"].append(acc)
        return len(self.doc["accessors"]) - 1

    def skeleton_nodes(self, names=None, parent: int | None = None) -> list[int]:
        """One node per canonical joint (rest offsets, T-pose), hips at its rest height; node indices.
        The hips hang from the scene, or from the node ``parent``."""
        names = names or CANONICAL.names
        base = len(self.doc["nodes"])
        for j, name in enumerate(CANONICAL.names):
            t = CANONICAL.offsets[j] + (np.array([0.0, CANONICAL_HIP_HEIGHT, 0.0]) if j == 0 else 0.0)
            node = {"name": names[j], "translation": [float(v) for v in t]}
            kids = CANONICAL.children(j)
            if kids:
                node["children"] = [base + c for c in kids]
            self.doc["nodes"].append(node)
        if parent is None:
            self.doc["scenes"][0]["nodes"].append(base)
        else:
            self.doc["nodes"][parent].setdefault("children", []).append(base)
        return list(range(base, base + CANONICAL.n_joints))

    def animation(self, motion, joint_nodes: list[int], name: str = "dance") -> None:
        """Rotation channels for every joint, translation for the root; ``motion`` at 30 fps."""
        self.animations([(motion, joint_nodes)], name)

    def animations(self, figures, name: str = "dance") -> None:
        """One animation driving several figures together: ``figures`` = ``[(motion, joint_nodes)]``,
        every motion at 30 fps and as long as the first (one time accessor for all)."""
        F = figures[0][0].n_frames
        times = np.arange(F, dtype=np.float64) / FPS
        t_acc = self.accessor(times.astype(np.float32))
        samplers, channels = [], []

        def channel(node, path, values):
            samplers.append({"input": t_acc, "output": self.accessor(values), "interpolation": "LINEAR"})
            channels.append({"sampler": len(samplers) - 1, "target": {"node": node, "path": path}})

        for motion, joint_nodes in figures:
            if motion.n_frames != F:
                raise ValueError(f"the figures of one animation have {F} and {motion.n_frames} frames")
            channel(joint_nodes[0], "translation", motion.root_pos)
            rot = quat.make_continuous(quat.normalize(motion.local_rot), axis=0)
            for j, node in enumerate(joint_nodes):
                channel(node, "rotation", quat.normalize(rot[:, j].astype(np.float32).astype(np.float64)))
        self.doc.setdefault("animations", []).append({"name": name, "samplers": samplers, "channels": channels})

    def glb(self) -> bytes:
        binary = b"".join(self.chunks)
        self.doc["buffers"] = [{"byteLength": len(binary)}]
        js = json.dumps(self.doc, separators=(",", ":"), ensure_ascii=False).encode("utf-8")
        js += b" " * ((-len(js)) % 4)
        total = 12 + 8 + len(js) + 8 + len(binary)
        return (struct.pack("<4sII", b"glTF", 2, total) + struct.pack("<I4s", len(js), b"JSON") + js
                + struct.pack("<I4s", len(binary), b"BIN\0") + binary)

    def write(self, path, suffix: str) -> None:
        data = self.glb()
        with replacing(path, suffix=suffix) as tmp:
            with open(tmp, "wb") as f:
                f.write(data)


def _num(v):
    v = v.item()
    return float(v) if isinstance(v, float) else int(v)


def _capsules(rest_world: np.ndarray, parents, radius=0.035, sides=8, rings=3):
    """A capsule per bone (parent joint -> joint): positions, normals, joints, indices (bind pose)."""
    P, N, Jn, I = [], [], [], []
    for j in range(1, len(parents)):
        p = parents[j]
        a, b = rest_world[p], rest_world[j]
        axis = b - a
        L = np.linalg.norm(axis)
        if L < 1e-6:
            continue
        e1 = axis / L
        ref = np.array([1.0, 0, 0]) if abs(e1[0]) < 0.9 else np.array([0, 0, 1.0])
        e2 = np.cross(e1, ref)
        e2 /= np.linalg.norm(e2)
        e3 = np.cross(e1, e2)
        r = min(radius, 0.3 * L)
        start = len(P)
        # Rings from the cap at a (hemisphere) along the shaft to the cap at b.
        profile = []
        for k in range(rings, 0, -1):
            t = k / rings * np.pi / 2
            profile.append((-np.sin(t) * r, np.cos(t) * r, -np.sin(t)))
        profile += [(0.0, r, 0.0), (L, r, 0.0)]
        for k in range(1, rings + 1):
            t = k / rings * np.pi / 2
            profile.append((L + np.sin(t) * r, np.cos(t) * r, np.sin(t)))
        for along, rad, nz in profile:
            for s in range(sides):
                ang = 2 * np.pi * s / sides
                radial = np.cos(ang) * e2 + np.sin(ang) * e3
                P.append(a + e1 * along + radial * rad)
                n = radial * np.sqrt(max(0.0, 1 - nz * nz)) + e1 * nz
                N.append(n / max(np.linalg.norm(n), 1e-9))
                Jn.append(p)
        n_rings = len(profile)
        for ring in range(n_rings - 1):
            for s in range(sides):
                a0 = start + ring * sides + s
                a1 = start + ring * sides + (s + 1) % sides
                b0, b1 = a0 + sides, a1 + sides
                # Counter-clockwise seen from outside (glTF's front face): around the ring
                # (e2 -> e3) first, then along the bone (e1), as the outward normal has it.
                # The first and last rings are the caps' poles, a point: skip the triangle
                # with two corners there, which has no area (and so no facing).
                if ring > 0:
                    I += [a0, a1, b0]
                if ring < n_rings - 2:
                    I += [a1, b1, b0]
    return (np.array(P), np.array(N), np.array(Jn), np.array(I))


DEFAULT_MESH = True
"""A figure mesh by default: plain viewers show a person, not an invisible armature."""


FIGURE_RGBA = [0.85, 0.55, 0.35, 1.0]  # the one-figure GLB's figure (linear base colour)


def _rgba(colour: str) -> list[float]:
    """``"#rrggbb"`` as glTF's linear base colour factor (sRGB decoded), opaque."""
    srgb = np.array([int(colour[i:i + 2], 16) for i in (1, 3, 5)]) / 255.0
    linear = np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)
    return [round(float(v), 4) for v in linear] + [1.0]


def _add_figure(g: GltfBuilder, *, mesh: bool, name: str, rgba: list, parent: int | None) -> list[int]:
    """One figure: its joints (under ``parent``, or the scene), its skin and, with ``mesh``, its
    capsule mesh in the linear colour ``rgba`` (at the scene's root); the joint nodes."""
    nodes = g.skeleton_nodes(parent=parent)
    rest_world = CANONICAL.rest_positions() + np.array([0.0, CANONICAL_HIP_HEIGHT, 0.0])
    ibm = np.tile(np.eye(4), (CANONICAL.n_joints, 1, 1))
    ibm[:, :3, 3] = -rest_world
    # glTF matrices are column-major: the transpose of each row-major matrix, flattened.
    skins = g.doc.setdefault("skins", [])
    skins.append({"joints": nodes, "skeleton": nodes[0],
                  "inverseBindMatrices": g.accessor(np.transpose(ibm, (0, 2, 1)).reshape(-1, 16), minmax=False)})
    if mesh:
        P, N, Jn, I = _capsules(rest_world, CANONICAL.parents)
        joints = np.zeros((len(P), 4), np.uint8)
        joints[:, 0] = Jn
        weights = np.zeros((len(P), 4), np.float32)
        weights[:, 0] = 1.0
        materials, meshes = g.doc.setdefault("materials", []), g.doc.setdefault("meshes", [])
        prim = {"attributes": {
            "POSITION": g.accessor(P.astype(np.float32), target=ARRAY_BUFFER),
            "NORMAL": g.accessor(N.astype(np.float32), target=ARRAY_BUFFER, minmax=False),
            "JOINTS_0": g.accessor(joints, component=UBYTE, target=ARRAY_BUFFER, minmax=False),
            "WEIGHTS_0": g.accessor(weights, target=ARRAY_BUFFER, minmax=False)},
            "indices": g.accessor(I.astype(np.uint16 if len(P) < 65535 else np.uint32),
                                  component=USHORT if len(P) < 65535 else UINT,
                                  target=ELEMENT_ARRAY_BUFFER, minmax=False),
            "material": len(materials)}
        materials.append({"name": name, "pbrMetallicRoughness": {
            "baseColorFactor": rgba, "metallicFactor": 0.0, "roughnessFactor": 0.8}})
        meshes.append({"name": name, "primitives": [prim]})
        # at the scene's root: a skinned mesh follows its joints, never a parent's transform
        g.doc["nodes"].append({"name": name, "mesh": len(meshes) - 1, "skin": len(skins) - 1})
        g.doc["scenes"][0]["nodes"].append(len(g.doc["nodes"]) - 1)
    return nodes


def build_glb(motion, *, mesh: bool = DEFAULT_MESH) -> GltfBuilder:
    g = GltfBuilder()
    nodes = _add_figure(g, mesh=mesh, name="figure", rgba=FIGURE_RGBA, parent=None)
    g.animation(resample(motion, FPS), nodes)
    return g


def build_glb_scene(motions, names, colours, *, mesh: bool = DEFAULT_MESH) -> GltfBuilder:
    """Several figures on one stage (a group's dancers, each already placed): one node per dancer,
    named by it, holding its armature, and its figure in its colour; one animation drives them all."""
    if not (len(motions) == len(names) == len(colours)) or not motions:
        raise ValueError("a scene needs one name and one colour per motion, and at least one motion")
    g = GltfBuilder()
    figures = []
    for motion, name, colour in zip(motions, names, colours):
        g.doc["nodes"].append({"name": str(name), "children": []})
        holder = len(g.doc["nodes"]) - 1
        g.doc["scenes"][0]["nodes"].append(holder)
        figures.append((resample(motion, FPS), _add_figure(g, mesh=mesh, name=str(name), rgba=_rgba(colour),
                                                             parent=holder)))
    frames = min(m.n_frames for m, _ in figures)
    g.animations([(_first_frames(m, frames), nodes) for m, nodes in figures])
    return g


def _first_frames(motion, n: int):
    if motion.n_frames == n:
        return motion
    return Motion(skeleton=motion.skeleton, root_pos=motion.root_pos[:n], local_rot=motion.local_rot[:n], fps=motion.fps)


def write_glb_scene(path, motions, names, colours, *, mesh: bool = DEFAULT_MESH) -> None:
    """Write a group's placed dancers as one GLB scene at ``path`` (:func:`build_glb_scene`)."""
    build_glb_scene(motions, names, colours, mesh=mesh).write(path, ".glb")


def write_glb(path, motion, *, mesh: bool = DEFAULT_MESH, progress=None) -> None:
    """Write canonical ``motion`` (any fps; resampled to 30) as a GLB at ``path``."""
    if progress:
        progress.update(0.1, msg("progress.building", "{format}: building", format="GLB"))
    g = build_glb(motion, mesh=mesh)
    if progress:
        progress.update(0.8, msg("progress.writing", "{format}: writing", format="GLB"))
    g.write(path, ".glb")
