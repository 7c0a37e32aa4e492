"""Run inside Blender: import a GLB with Blender's own glTF importer, and write JSON with the
armatures found and the world-space head of every pose bone at the frames asked for (the first
armature's in "frames", every armature's, by name, in "by_armature").

blender -b --factory-startup --python blender_heads.py -- IN.glb OUT.json FRAME [FRAME ...]
Positions are Blender's (Z up); the test converts them back to glTF's Y-up axes.
"""
import json
import sys

import bpy

args = sys.argv[sys.argv.index("--") + 1:]
src, out, frames = args[0], args[1], [int(f) for f in args[2:]]
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = 30  # the importer turns glTF seconds into frames at the scene's rate
bpy.ops.import_scene.gltf(filepath=src)
arms = [o for o in scene.objects if o.type == "ARMATURE"]
result = {"armatures": [a.name for a in arms], "empties": sum(o.type == "EMPTY" for o in scene.objects),
          "meshes": sum(o.type == "MESH" for o in scene.objects), "frames": {}}
actions = [a.name for a in bpy.data.actions]
result["actions"] = actions
result["by_armature"] = {a.name: {} for a in arms}
result["parents"] = {a.name: (a.parent.name if a.parent else None) for a in arms}
if arms:
    arm = arms[0]
    result["frame_range"] = list(arm.animation_data.action.frame_range) if arm.animation_data and arm.animation_data.action else None
    for f in frames:
        scene.frame_set(f)
        bpy.context.view_layer.update()
        result["frames"][str(f)] = {pb.name: list(arm.matrix_world @ pb.head) for pb in arm.pose.bones}
        for a in arms:
            result["by_armature"][a.name][str(f)] = {pb.name: list(a.matrix_world @ pb.head) for pb in a.pose.bones}
with open(out, "w") as fh:
    json.dump(result, fh)
