"""Write a canonical dance as VRM Animation (``.vrma``, glTF binary with ``VRMC_vrm_animation`` 1.0).

For VRM avatars (VRoid, three-vrm, UniVRM). The nodes are the humanoid bones
(VRM's names: hips, spine, chest, neck, head, shoulders, upper and lower
arms, hands, upper and lower legs, feet, toes); their rest is the VRM
T-pose, which is our canonical rest (Y up, facing +Z, left at +X, no rest
rotations), so local rotations are written as they are. Only hips carry
translation (the spec forbids it on other bones); 30 fps LINEAR samplers;
``extensionsUsed`` declares the extension. No mesh and no skin: a VRMA is
applied to the user's own avatar.
"""
from __future__ import annotations

from engine.motion.skeleton import CANONICAL
from engine.formats.gltf import FPS, GltfBuilder
from engine.formats.resample import resample
from engine.messages import msg

EXTENSION = "VRMC_vrm_animation"
SPEC_VERSION = "1.0"

VRM_BONE = {
    "Hips": "hips", "Spine": "spine", "Chest": "chest", "Neck": "neck", "Head": "head",
    "LeftShoulder": "leftShoulder", "LeftArm": "leftUpperArm", "LeftForeArm": "leftLowerArm",
    "LeftHand": "leftHand", "RightShoulder": "rightShoulder", "RightArm": "rightUpperArm",
    "RightForeArm": "rightLowerArm", "RightHand": "rightHand",
    "LeftUpLeg": "leftUpperLeg", "LeftLeg": "leftLowerLeg", "LeftFoot": "leftFoot", "LeftToeBase": "leftToes",
    "RightUpLeg": "rightUpperLeg", "RightLeg": "rightLowerLeg", "RightFoot": "rightFoot",
    "RightToeBase": "rightToes",
}
"""Canonical joint -> VRM humanoid bone name."""


def build_vrma(motion) -> GltfBuilder:
    m = resample(motion, FPS)
    g = GltfBuilder()
    nodes = g.skeleton_nodes(names=[VRM_BONE[n] for n in CANONICAL.names])
    g.animation(m, nodes, name="dance")
    g.doc["extensionsUsed"] = [EXTENSION]
    g.doc["extensions"] = {EXTENSION: {
        "specVersion": SPEC_VERSION,
        "humanoid": {"humanBones": {VRM_BONE[n]: {"node": nodes[j]} for j, n in enumerate(CANONICAL.names)}},
    }}
    return g


def write_vrma(path, motion, *, progress=None) -> None:
    """Write canonical ``motion`` (any fps; resampled to 30) as a VRMA at ``path``."""
    if progress:
        progress.update(0.1, msg("progress.building", "{format}: building", format="VRMA"))
    g = build_vrma(motion)
    if progress:
        progress.update(0.8, msg("progress.writing", "{format}: writing", format="VRMA"))
    g.write(path, ".vrma")
