"""GLB and VRMA export, checked by Khronos's glTF validator, Blender's own glTF importer and the
VRMA JSON schema from the VRM specification (tests/data/vrma_schema, with its provenance)."""
from __future__ import annotations

import json
import os
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from engine.demo.moves import MOVES, build_motion
from engine.formats.gltf import write_glb
from engine.formats.resample import resample
from engine.formats.vrma import EXTENSION, VRM_BONE, write_vrma
from engine.motion.skeleton import CANONICAL

from export_readers import READERS, blender, gltf_validator
from test_export_vmd import wild_motion

TESTS = Path(__file__).resolve().parent
SCHEMAS = TESTS / "data" / "vrma_schema"


def read_glb(path) -> tuple[dict, bytes]:
    data = Path(path).read_bytes()
    magic, version, total = struct.unpack_from("<4sII", data, 0)
    assert magic == b"glTF" and version == 2 and total == len(data)
    jlen, jtype = struct.unpack_from("<I4s", data, 12)
    assert jtype == b"JSON"
    doc = json.loads(data[20:20 + jlen])
    blen, btype = struct.unpack_from("<I4s", data, 20 + jlen)
    assert btype == b"BIN\0"
    return doc, data[28 + jlen:28 + jlen + blen]


def accessor(doc, binary, i) -> np.ndarray:
    a = doc["accessors"][i]
    v = doc["bufferViews"][a["bufferView"]]
    width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4, "MAT4": 16}[a["type"]]
    dtype = {5126: "<f4", 5123: "<u2", 5121: "u1", 5125: "<u4"}[a["componentType"]]
    raw = np.frombuffer(binary, dtype=dtype, count=a["count"] * width, offset=v["byteOffset"] + a.get("byteOffset", 0))
    return raw.reshape(a["count"], width)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    d = tmp_path_factory.mktemp("gltf")
    files = {}
    for name, motion in (("wild", wild_motion()), ("move", build_motion(MOVES[7])),
                         ("fast", wild_motion(n=240, fps=120.0))):
        files[f"{name}.glb"] = d / f"{name}.glb"
        write_glb(files[f"{name}.glb"], motion)
        files[f"{name}-nomesh.glb"] = d / f"{name}-nomesh.glb"
        write_glb(files[f"{name}-nomesh.glb"], motion, mesh=False)
        files[f"{name}.vrma"] = d / f"{name}.vrma"
        write_vrma(files[f"{name}.vrma"], motion)
    return files


def test_gltf_validator_reports_no_errors_and_no_warnings(exported):
    reports = gltf_validator(*exported.values())
    for path, r in reports.items():
        assert r["errors"] == 0 and r["warnings"] == 0, (path, r["messages"])


def test_animation_is_30fps_linear_with_min_max_and_increasing_times(exported):
    for name, path in exported.items():
        doc, binary = read_glb(path)
        (anim,) = doc["animations"]
        for s in anim["samplers"]:
            assert s["interpolation"] == "LINEAR"
            t = accessor(doc, binary, s["input"])[:, 0]
            assert np.all(np.diff(t) > 0)
            assert np.allclose(np.diff(t), 1 / 30, atol=1e-6)
            for i in (s["input"], s["output"]):
                assert "min" in doc["accessors"][i] and "max" in doc["accessors"][i]
        paths = [(c["target"]["node"], c["target"]["path"]) for c in anim["channels"]]
        assert sorted(n for n, p in paths if p == "rotation") == list(range(CANONICAL.n_joints))
        assert [n for n, p in paths if p == "translation"] == [0]  # only the hips travel
        if name.startswith("fast"):
            assert doc["accessors"][anim["samplers"][0]["input"]]["count"] == 60  # 2 s at 30 fps


def test_glb_has_a_skin_over_all_joints_and_optionally_a_mesh(exported):
    doc, _ = read_glb(exported["wild.glb"])
    assert doc["skins"][0]["joints"] == list(range(CANONICAL.n_joints))
    assert [n["name"] for n in doc["nodes"][:CANONICAL.n_joints]] == list(CANONICAL.names)
    assert any("mesh" in n and n.get("skin") == 0 for n in doc["nodes"])
    doc, _ = read_glb(exported["wild-nomesh.glb"])
    assert "meshes" not in doc and doc["skins"][0]["joints"] == list(range(CANONICAL.n_joints))


def _skinned(doc, binary, prim, pose=None) -> np.ndarray:
    """The figure's vertices as a viewer skins them, read from the file alone: every joint's world
    matrix from the nodes' rest TRS (``pose``: ``{node: (path, value)}`` overrides, e.g. an
    animation frame) times its inverse bind matrix, blended by JOINTS_0/WEIGHTS_0."""
    from engine.motion import quat

    parent = {c: i for i, n in enumerate(doc["nodes"]) for c in n.get("children", [])}
    pose = pose or {}

    def local(i):
        n = doc["nodes"][i]
        t = np.asarray(pose.get((i, "translation"), n.get("translation", [0.0, 0.0, 0.0])), float)
        r = np.asarray(pose.get((i, "rotation"), n.get("rotation", [0.0, 0.0, 0.0, 1.0])), float)
        m = np.eye(4)
        m[:3, :3] = quat.to_matrix(r) * np.asarray(n.get("scale", [1.0, 1.0, 1.0]))
        m[:3, 3] = t
        return m

    def world(i):
        return (world(parent[i]) if i in parent else np.eye(4)) @ local(i)

    skin = doc["skins"][0]
    ibm = accessor(doc, binary, skin["inverseBindMatrices"]).reshape(-1, 4, 4).transpose(0, 2, 1)
    joint_m = np.stack([world(n) @ ibm[k] for k, n in enumerate(skin["joints"])])
    P = accessor(doc, binary, prim["attributes"]["POSITION"]).astype(float)
    J = accessor(doc, binary, prim["attributes"]["JOINTS_0"]).astype(int)
    W = accessor(doc, binary, prim["attributes"]["WEIGHTS_0"]).astype(float)
    M = np.einsum("vk,vkij->vij", W, joint_m[J])
    return np.einsum("vij,vj->vi", M, np.c_[P, np.ones(len(P))])[:, :3], M


def _winding(P, N, tris):
    """Per triangle: its doubled area, and its (unit) face normal's agreement with the stored
    vertex normals (cosine), the face normal taken counter-clockwise as glTF's front face is."""
    a, b, c = P[tris[:, 0]], P[tris[:, 1]], P[tris[:, 2]]
    face = np.cross(b - a, c - a)
    area2 = np.linalg.norm(face, axis=1)
    mean_n = N[tris].mean(axis=1)
    cos = np.einsum("ij,ij->i", face, mean_n) / np.maximum(area2 * np.linalg.norm(mean_n, axis=1), 1e-30)
    return area2, cos


@pytest.mark.parametrize("name", ["wild.glb", "move.glb"])
def test_every_figure_triangle_winds_counter_clockwise_about_its_outward_normals(exported, name):
    """glTF's front faces wind counter-clockwise; viewers culling back faces (three.js, Unity,
    Godot) hide the rest, and Blender shades them black. Read from the written file: for every
    triangle, cross(b - a, c - a) points the way its vertices' stored normals do, in the bind
    pose and in a frame of the dance; and the stored normals point out of the figure's bones."""
    doc, binary = read_glb(exported[name])
    (prim,) = doc["meshes"][0]["primitives"]
    assert prim.get("mode", 4) == 4  # TRIANGLES
    P = accessor(doc, binary, prim["attributes"]["POSITION"]).astype(float)
    N = accessor(doc, binary, prim["attributes"]["NORMAL"]).astype(float)
    tris = accessor(doc, binary, prim["indices"])[:, 0].reshape(-1, 3)
    area2, cos = _winding(P, N, tris)
    assert len(tris) > 1000
    against = int(np.sum((cos <= 0.5) & (area2 > 1e-12)))  # more than 60 degrees off, or clockwise
    assert against == 0, f"{against} of {len(tris)} triangles wind against their normals"
    flat = int(np.sum(area2 <= 1e-12))
    assert flat == 0, f"{flat} of {len(tris)} triangles have no area, so no facing"

    # Outward: each capsule (a connected piece) encloses a positive volume with its triangles
    # wound as they are, so normals that agree with that winding point out of it.
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    edges = np.r_[tris[:, [0, 1]], tris[:, [1, 2]]]
    n_parts, part = connected_components(coo_matrix((np.ones(len(edges)), edges.T), shape=(len(P),) * 2))
    volume = np.einsum("ij,ij->i", P[tris[:, 0]], np.cross(P[tris[:, 1]], P[tris[:, 2]])) / 6
    by_part = np.bincount(part[tris[:, 0]], volume, minlength=n_parts)
    assert n_parts > 10 and np.all(by_part > 1e-6), by_part

    skinned, _ = _skinned(doc, binary, prim)
    np.testing.assert_allclose(skinned, P, atol=1e-5)  # the bind pose is the mesh as stored
    anim = doc["animations"][0]
    k = doc["accessors"][anim["samplers"][0]["input"]]["count"] // 2
    pose = {(c["target"]["node"], c["target"]["path"]):
            accessor(doc, binary, anim["samplers"][c["sampler"]]["output"])[k] for c in anim["channels"]}
    posed, M = _skinned(doc, binary, prim, pose)
    posed_n = np.einsum("vij,vj->vi", M[:, :3, :3], N)
    assert not np.allclose(posed, P, atol=1e-3)  # the frame is a pose, not the rest
    area2, cos = _winding(posed, posed_n, tris)
    assert np.all(area2 > 1e-12) and np.all(cos > 0.5)


def _vrma_validator():
    jsonschema = pytest.importorskip("jsonschema", reason="pip install jsonschema (in the test extras)")
    from referencing import Registry, Resource
    from referencing.jsonschema import DRAFT4, DRAFT202012

    resources = []
    for f in SCHEMAS.glob("*.schema.json"):
        s = json.loads(f.read_text(encoding="utf-8"))
        spec = DRAFT4 if "draft-04" in s.get("$schema", "") else DRAFT202012
        resources.append((f.name, Resource.from_contents(s, default_specification=spec)))
    root = json.loads((SCHEMAS / "VRMC_vrm_animation.schema.json").read_text(encoding="utf-8"))
    return jsonschema.Draft4Validator(root, registry=Registry().with_resources(resources)), jsonschema


def test_vrma_passes_the_vrm_specification_schema_and_covers_every_required_bone(exported):
    validator, jsonschema = _vrma_validator()
    required = json.loads((SCHEMAS / "VRMC_vrm_animation.humanoid.humanBones.schema.json")
                          .read_text(encoding="utf-8"))["required"]
    for name, path in exported.items():
        if not name.endswith(".vrma"):
            continue
        doc, _ = read_glb(path)
        assert EXTENSION in doc["extensionsUsed"]
        ext = doc["extensions"][EXTENSION]
        validator.validate(ext)
        assert ext["specVersion"] == "1.0"
        bones = ext["humanoid"]["humanBones"]
        assert set(required) <= set(bones), set(required) - set(bones)
        assert set(bones) == set(VRM_BONE.values())
        nodes = doc["nodes"]
        for bone, ref in bones.items():
            assert nodes[ref["node"]]["name"] == bone
        assert "skins" not in doc and "meshes" not in doc
        for c in doc["animations"][0]["channels"]:  # translation on hips only (the spec forbids others)
            if c["target"]["path"] == "translation":
                assert c["target"]["node"] == bones["hips"]["node"]
    # The schema can fail: a humanoid without humanBones, or a node that is not an index.
    with pytest.raises(jsonschema.ValidationError):
        validator.validate({"specVersion": "1.0", "humanoid": {}})
    with pytest.raises(jsonschema.ValidationError):
        validator.validate({"specVersion": "1.0", "humanoid": {"humanBones": {"hips": {"node": -1}}}})


def test_vrma_rest_is_the_vrm_t_pose(exported):
    """No rest rotations, and the T-pose offsets: arms along ±X, legs straight down, facing +Z."""
    doc, _ = read_glb(exported["wild.vrma"])
    by_name = {n["name"]: n for n in doc["nodes"]}
    assert all("rotation" not in n and "scale" not in n for n in doc["nodes"])
    assert by_name["leftLowerArm"]["translation"][0] > 0.2 and by_name["rightLowerArm"]["translation"][0] < -0.2
    assert by_name["leftLowerLeg"]["translation"][1] < -0.3
    assert by_name["leftToes"]["translation"][2] > 0  # toes forward: the figure faces +Z


# The parent of every humanoid bone, from the VRM 1.0 humanoid specification
# (github.com/vrm-c/vrm-specification, specification/VRMC_vrm-1.0/humanoid.md; three-vrm holds the
# same table as VRMHumanBoneParentMap); fingers and eyes left out (we write none). An optional bone
# we do not write (upperChest) is skipped over: a bone's node hangs from its nearest written ancestor.
VRM_PARENT = {"hips": None, "spine": "hips", "chest": "spine", "upperChest": "chest", "neck": "upperChest",
              "head": "neck", "jaw": "head"}
for _side in ("left", "right"):
    VRM_PARENT.update({f"{_side}{bone}": parent if parent in VRM_PARENT else f"{_side}{parent}" for bone, parent in (
        ("UpperLeg", "hips"), ("LowerLeg", "UpperLeg"), ("Foot", "LowerLeg"), ("Toes", "Foot"),
        ("Shoulder", "upperChest"), ("UpperArm", "Shoulder"), ("LowerArm", "UpperArm"), ("Hand", "LowerArm"))})


def _humanoid(path):
    """``(doc, {bone: node}, {node: parent node}, {bone: rest world position})`` of a VRMA."""
    doc, binary = read_glb(path)
    bones = {b: ref["node"] for b, ref in doc["extensions"][EXTENSION]["humanoid"]["humanBones"].items()}
    parent = {c: i for i, n in enumerate(doc["nodes"]) for c in n.get("children", [])}

    def world(node):
        t = np.asarray(doc["nodes"][node].get("translation", [0.0, 0.0, 0.0]))
        return t + (world(parent[node]) if node in parent else 0.0)

    return doc, binary, bones, parent, {b: world(n) for b, n in bones.items()}


def test_every_vrma_bone_hangs_from_its_vrm_parent_and_left_is_at_plus_x(exported):
    """Each humanoid bone's node is a child of its parent bone's node as the VRM specification
    has it, and in the rest pose every left bone is at +X (VRM's left), its right twin mirrored."""
    doc, _, bones, parent, rest = _humanoid(exported["wild.vrma"])
    for bone, node in bones.items():
        up = VRM_PARENT[bone]
        while up is not None and up not in bones:
            up = VRM_PARENT[up]
        got = doc["nodes"][parent[node]]["name"] if node in parent else None
        assert parent.get(node) == (bones[up] if up else None), f"{bone} hangs from {got}, the VRM parent is {up}"
    sides = [b for b in bones if b.startswith("left")]
    assert len(sides) == 8
    for left in sides:
        right = "right" + left[len("left"):]
        assert rest[left][0] > 0.02, f"{left} at x = {rest[left][0]:.3f} in the rest pose"
        np.testing.assert_allclose(rest[right], rest[left] * [-1.0, 1.0, 1.0], atol=1e-6)
    assert rest["leftFoot"][1] < rest["leftLowerLeg"][1] < rest["leftUpperLeg"][1] < rest["hips"][1]
    assert rest["leftHand"][0] > rest["leftLowerArm"][0] > rest["leftUpperArm"][0] > rest["leftShoulder"][0]


@pytest.mark.parametrize("joint,bone", [("LeftLeg", "leftLowerLeg"), ("RightLeg", "rightLowerLeg"),
                                        ("LeftForeArm", "leftLowerArm"), ("RightUpLeg", "rightUpperLeg")])
def test_a_bend_of_one_joint_plays_on_its_vrm_bone(tmp_path, joint, bone):
    """The left knee bent alone, and nothing else: only leftLowerLeg's rotation channel moves."""
    from engine.motion import quat
    from engine.motion.skeleton import J, rest_motion

    m = rest_motion(40, 30.0)
    m.local_rot[:, J[joint]] = quat.normalize(np.stack([np.linspace(0, 0.5, 40), np.zeros(40), np.zeros(40),
                                                        np.ones(40)], axis=1))
    write_vrma(tmp_path / "bend.vrma", m)
    doc, binary, bones, _, _ = _humanoid(tmp_path / "bend.vrma")
    anim = doc["animations"][0]
    moving = set()
    for c in anim["channels"]:
        if c["target"]["path"] == "rotation":
            q = accessor(doc, binary, anim["samplers"][c["sampler"]]["output"])
            if np.ptp(q, axis=0).max() > 1e-4:
                moving.add(c["target"]["node"])
    assert moving == {bones[bone]}, [doc["nodes"][n]["name"] for n in moving]


def test_blender_imports_the_glb_as_an_armature_with_our_joint_positions(exported, tmp_path):
    """Blender's bundled glTF importer makes an armature (not empties); its world bone heads
    match our world joint positions within 1 mm at frames 0, 17 and 60."""
    exe = blender()
    motion = resample(wild_motion(), 30)
    out = tmp_path / "heads.json"
    frames = [0, 17, 60]
    # Debian's Blender runs the python3.11 first on PATH. Its glTF importer (3.4) uses np.bool,
    # which Debian's numpy 1.24 removed and numpy 2 has again: so run it with this venv's Python.
    env = {**os.environ, "PATH": os.pathsep.join([os.path.dirname(sys.executable), os.environ.get("PATH", "")])}
    r = subprocess.run([exe, "-b", "--factory-startup", "--python", str(READERS / "blender_heads.py"), "--",
                        str(exported["wild.glb"]), str(out), *map(str, frames)],
                       capture_output=True, text=True, timeout=600, env=env)
    assert r.returncode == 0 and out.exists(), r.stdout[-2000:] + r.stderr[-2000:]
    result = json.loads(out.read_text())
    assert result["armatures"] and result["empties"] == 0, result
    ours = motion.world_positions()
    for f in frames:
        heads = result["frames"][str(f)]
        assert set(heads) == set(CANONICAL.names)
        for j, name in enumerate(CANONICAL.names):
            bx, by, bz = heads[name]
            gl = np.array([bx, bz, -by])  # Blender's Z-up back to glTF's Y-up
            assert np.linalg.norm(gl - ours[f, j]) < 1e-3, (f, name, gl, ours[f, j])


def _blender_faces(glb, out, shading, *, venv_numpy: bool) -> dict:
    """tests/readers/blender_faces.py's JSON. ``venv_numpy``: put this venv's Python first on PATH,
    so Blender runs with its numpy 2 (Debian's Blender 3.4 runs the python3.11 first on PATH);
    otherwise take this venv off PATH, so Blender runs as a user's does (Debian: numpy 1.24)."""
    exe = blender()
    here = os.path.dirname(sys.executable)
    path = [d for d in os.environ.get("PATH", "").split(os.pathsep) if d and os.path.abspath(d) != here]
    env = {**os.environ, "PATH": os.pathsep.join([here, *path] if venv_numpy else path)}
    r = subprocess.run([exe, "-b", "--factory-startup", "--python", str(READERS / "blender_faces.py"), "--",
                        str(glb), str(out), shading], capture_output=True, text=True, timeout=600, env=env)
    assert r.returncode == 0 and Path(out).exists(), r.stdout[-2000:] + r.stderr[-2000:]
    return json.loads(Path(out).read_text())


def test_blender_shades_every_figure_face_from_outside(exported, tmp_path):
    """Blender's polygon normals follow the winding; the file's normals become its custom split
    normals. Every polygon agrees with them (none shaded black) and the figure's signed volume is
    positive: Blender sees its faces from outside."""
    r = _blender_faces(exported["wild.glb"], tmp_path / "faces.json", "NORMALS", venv_numpy=True)
    assert r["import"] == ["FINISHED"] and "MESH" in r["types"] and r["custom_normals"], r
    assert r["facing_away"] == 0 and r["volume"] > 0, r


def test_the_readmes_blender_34_workaround_imports_the_figure(exported, tmp_path):
    """Debian's Blender 3.4.1 glTF importer, with its default Shading "Use Normal Data", fails on any
    mesh under numpy 1.24 (``np.bool`` in set_poly_smoothing); the README says to pick Shading
    "Smooth Shading" instead. With Blender's own Python, that imports the armature and the figure,
    facing outward (Blender then takes the normals from the winding alone)."""
    r = _blender_faces(exported["wild.glb"], tmp_path / "smooth.json", "SMOOTH", venv_numpy=False)
    assert r["import"] == ["FINISHED"], r.get("error", r)
    assert sorted(r["types"]) == ["ARMATURE", "MESH"] and r["polygons"] > 1000, r
    assert r["facing_away"] == 0 and r["volume"] > 0, r
    # The advice names the option and the choice as this Blender's import dialog shows them.
    from engine.formats.table import by_name

    option, choice = r["shading_option"]["name"], r["shading_option"]["choices"]["SMOOTH"]
    assert f"set *{option}* to *{choice}*" in (TESTS.parent / "README.md").read_text(encoding="utf-8")
    glb = by_name("glb")
    assert f"set {option} to {choice}" in str(glb.hint)
    assert f"{option}: {choice}" in glb.options[0].help


def test_blender_34s_bvh_importer_failure_is_noted_beside_our_bvh_export(tmp_path):
    """Debian's Blender 3.4 runs Python 3.11, where its BVH importer's ``open(path, 'rU')`` fails.
    Where this Blender fails so on our BVH, the README and the BVH export's hint say so and point
    to the GLB; where it reads the file, it makes an armature."""
    from engine.formats.bvh import write_dance_bvh
    from engine.formats.table import by_name

    exe = blender()
    write_dance_bvh(tmp_path / "dance.bvh", wild_motion())
    script = ("import bpy, json, sys\n"
              "try:\n    r = sorted(bpy.ops.import_anim.bvh(filepath=sys.argv[-2]))\n"
              "except Exception as e:\n    r = [str(e)]\n"
              "r += [o.type for o in bpy.context.scene.objects]\n"
              "json.dump(r, open(sys.argv[-1], 'w'))\n")
    r = subprocess.run([exe, "-b", "--factory-startup", "--python-expr", script, "--",
                        str(tmp_path / "dance.bvh"), str(tmp_path / "bvh.json")],
                       capture_output=True, text=True, timeout=600)
    got = json.loads((tmp_path / "bvh.json").read_text())
    if got[0] == "FINISHED":
        assert "ARMATURE" in got, got
        return
    assert "invalid mode: 'rU'" in got[0], got
    readme = (TESTS.parent / "README.md").read_text(encoding="utf-8")
    row = next(line for line in readme.splitlines() if line.startswith("| **BVH**"))
    assert "Blender 3.4" in row and "`invalid mode: 'rU'`" in row and "GLB" in row
    hint = str(by_name("bvh").hint)
    assert "Blender 3.4" in hint and "invalid mode: 'rU'" in hint and "GLB" in hint


def _dancers(n=3):
    """``n`` dancers a metre and a half apart, each on its own move, turned its own way."""
    from engine.motion import quat
    from engine.motion.skeleton import Motion

    out = []
    for i in range(n):
        m = wild_motion(n=90 + 10 * i)
        turn = quat.from_yaw(0.4 * i)
        rot = m.local_rot.copy()
        rot[:, 0] = quat.mul(np.broadcast_to(turn, rot[:, 0].shape), rot[:, 0])
        root = quat.apply(turn, m.root_pos) + np.array([1.5 * (i - 1), 0.0, -0.5 * i])
        out.append(Motion(skeleton=m.skeleton, root_pos=root, local_rot=rot, fps=m.fps))
    return out


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    from engine.formats.gltf import write_glb_scene

    path = tmp_path_factory.mktemp("scene") / "group.glb"
    motions = _dancers()
    write_glb_scene(path, motions, ["Aoi", "Ben", "Chika"], ["#e69f00", "#56b4e9", "#009e73"])
    return path, motions


def test_a_group_scene_is_valid_glb_with_one_armature_and_figure_per_dancer(scene):
    path, motions = scene
    report = gltf_validator(path)[str(path)]
    assert report["errors"] == 0 and report["warnings"] == 0, report["messages"]
    doc, _ = read_glb(path)
    assert len(doc["skins"]) == 3 and len(doc["meshes"]) == 3 and len(doc["animations"]) == 1
    roots = [doc["nodes"][n] for n in doc["scenes"][0]["nodes"]]
    assert [n["name"] for n in roots if "mesh" not in n] == ["Aoi", "Ben", "Chika"]  # each holds an armature
    assert [n["name"] for n in roots if "mesh" in n] == ["Aoi", "Ben", "Chika"]  # and a figure
    colours = [m["pbrMetallicRoughness"]["baseColorFactor"][:3] for m in doc["materials"]]
    assert len({tuple(c) for c in colours}) == 3
    driven = {c["target"]["node"] for c in doc["animations"][0]["channels"]}
    assert driven == {j for s in doc["skins"] for j in s["joints"]}  # one animation plays every dancer


def test_blender_imports_each_dancer_at_its_place_on_the_stage(scene, tmp_path):
    """Blender's glTF importer makes three armatures; every bone head of each, at frames 0, 17 and
    60, is where that dancer's joint is (the shortest dancer sets the scene's length)."""
    path, motions = scene
    exe = blender()
    out = tmp_path / "heads.json"
    frames = [0, 17, 60]
    env = {**os.environ, "PATH": os.pathsep.join([os.path.dirname(sys.executable), os.environ.get("PATH", "")])}
    r = subprocess.run([exe, "-b", "--factory-startup", "--python", str(READERS / "blender_heads.py"), "--",
                        str(path), str(out), *map(str, frames)], capture_output=True, text=True, timeout=600, env=env)
    assert r.returncode == 0 and out.exists(), r.stdout[-2000:] + r.stderr[-2000:]
    result = json.loads(out.read_text())
    assert len(result["armatures"]) == 3, result["armatures"]
    hips = CANONICAL.names[0]
    found = {}
    for arm, by_frame in result["by_armature"].items():
        bx, by, bz = by_frame["0"][hips]
        found[arm] = np.array([bx, bz, -by])
    worlds = [resample(m, 30).world_positions() for m in motions]
    for i, world in enumerate(worlds):
        (arm,) = [a for a, p in found.items() if np.linalg.norm(p - world[0, 0]) < 1e-3]
        for f in frames:
            heads = result["by_armature"][arm][str(f)]
            for j, name in enumerate(CANONICAL.names):
                bx, by, bz = heads[name]
                assert np.linalg.norm(np.array([bx, bz, -by]) - world[f, j]) < 1e-3, (i, f, name)
