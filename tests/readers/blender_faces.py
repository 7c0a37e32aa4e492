"""Run inside Blender: import a GLB's figure with Blender's own glTF importer and write JSON about
which way Blender sees its faces.

blender -b --factory-startup --python blender_faces.py -- IN.glb OUT.json SHADING
SHADING is the importer's option: NORMALS (its default, the file's normals as custom split
normals), SMOOTH or FLAT. Written: that option's name and choices as the import dialog shows
them, the importer's result or its error, the objects' types, and for the mesh its polygon count,
its signed volume (positive when the faces wind counter-clockwise seen from outside; Blender's
polygon normals follow the winding) and how many polygons face away from the custom normals the
file brought (those Blender shades black).
"""
import json
import sys
import traceback

import bpy

args = sys.argv[sys.argv.index("--") + 1:]
src, out, shading = args[0], args[1], args[2]
bpy.ops.wm.read_factory_settings(use_empty=True)
result = {"shading": shading}
# The importer's Shading option as its dialog names it, for the test to hold our advice against.
prop = bpy.ops.import_scene.gltf.get_rna_type().properties["import_shading"]
result["shading_option"] = {"name": prop.name, "choices": {e.identifier: e.name for e in prop.enum_items}}
try:
    result["import"] = sorted(bpy.ops.import_scene.gltf(filepath=src, import_shading=shading))
except Exception as e:  # the importer's own failure is what the test reports
    result["import"] = ["FAILED"]
    result["error"] = "".join(traceback.format_exception_only(type(e), e)).strip()
objects = bpy.context.scene.objects
result["types"] = sorted(o.type for o in objects)
meshes = [o for o in objects if o.type == "MESH"]
if meshes:
    me = meshes[0].data
    me.calc_normals_split()
    verts = [v.co for v in me.vertices]
    volume, away = 0.0, 0
    for p in me.polygons:
        ids = list(p.vertices)
        a = verts[ids[0]]
        for i in range(1, len(ids) - 1):
            volume += a.dot(verts[ids[i]].cross(verts[ids[i + 1]])) / 6.0
        split = sum((me.loops[li].normal for li in p.loop_indices), p.normal * 0.0)
        away += p.normal.dot(split) <= 0.0
    result.update(polygons=len(me.polygons), volume=volume, custom_normals=me.has_custom_normals,
                  facing_away=away)
with open(out, "w") as fh:
    json.dump(result, fh)
