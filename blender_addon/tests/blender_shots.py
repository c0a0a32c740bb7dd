"""Renders the README screenshots headless (Workbench): MSP colours, segments,
the skeleton's surface regions, and the armature with a posed bone (bones drawn as geometry, since renders
do not show overlays). Needs the add-on installed (run after blender_run.py
in the same HOME, or pass the zip).

    HOME=$(mktemp -d) target/bpyenv/bin/python blender_addon/tests/blender_shots.py ZIP MESH OUT_DIR
"""

import math
import os
import sys

import bpy
import numpy as np
from mathutils import Vector

ZIP, MESH, OUT = sys.argv[1], sys.argv[2], sys.argv[3]
os.makedirs(OUT, exist_ok=True)
bpy.ops.extensions.package_install_files(filepath=os.path.abspath(ZIP), repo="user_default", enable_on_install=True)
bpy.ops.wm.read_homefile(use_empty=True)

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from blender_run_util import load_off  # noqa: E402

ob = load_off(MESH)
bpy.context.view_layer.objects.active = ob
ob.select_set(True)

scene = bpy.context.scene
scene.render.engine = "BLENDER_WORKBENCH"
scene.render.resolution_x, scene.render.resolution_y = 900, 480
scene.render.film_transparent = True
shading = scene.display.shading
shading.light = "STUDIO"
shading.color_type = "VERTEX"

# Camera along the mesh's thinnest axis (the triceratops' side view).
co = np.empty(3 * len(ob.data.vertices))
ob.data.vertices.foreach_get("co", co)
co = co.reshape(-1, 3)
lo, hi = co.min(0), co.max(0)
centre, ext = (lo + hi) / 2, hi - lo
axis = int(np.argmin(ext))
cam_data = bpy.data.cameras.new("cam")
cam_data.type = "ORTHO"
cam_data.ortho_scale = float(ext.max()) * 1.1
cam = bpy.data.objects.new("cam", cam_data)
scene.collection.objects.link(cam)
d = np.zeros(3)
d[axis] = 1
cam.location = Vector(centre + d * ext.max() * 3)
cam.rotation_euler = (Vector(centre) - cam.location).to_track_quat("-Z", "Y").to_euler()
scene.camera = cam


def shot(name):
    scene.render.filepath = os.path.join(os.path.abspath(OUT), name)
    bpy.ops.render.render(write_still=True)
    print("wrote", scene.render.filepath)


bpy.ops.slicekit.msp()
ob.data.color_attributes.active_color = ob.data.color_attributes["msp_color"]
shot("blender_msp.png")
bpy.ops.slicekit.segment()
ob.data.color_attributes.active_color = ob.data.color_attributes["segment_color"]
shot("blender_segments.png")

bpy.ops.slicekit.skeleton()
# The skeleton-to-surface map: a colour per chain, junction regions grey.
ob.data.color_attributes.active_color = ob.data.color_attributes["skeleton_branch_color"]
shot("blender_skeleton_regions.png")
arm = bpy.data.objects[ob.name + "_skeleton"]
# Pose: bend the bone nearest the front 15 % (a leg or the head) by 50°.
xs = [(arm.matrix_world @ b.head_local) for b in arm.data.bones]
front = max(range(len(xs)), key=lambda i: xs[i][0 if axis != 0 else 1])
pb = arm.pose.bones[front]
pb.rotation_mode = "XYZ"
pb.rotation_euler = (math.radians(50), 0, 0)
bpy.context.view_layer.update()
# Bones as thin tubes so the render shows them.
dg = bpy.context.evaluated_depsgraph_get()
mat = bpy.data.materials.new("bones")
mat.diffuse_color = (1.0, 0.55, 0.1, 1.0)
r = float(ext.max()) * 0.006
ORANGE = (1.0, 0.55, 0.1, 1.0)


def tubes(arm, radius, colour=lambda name: ORANGE):
    """Each (posed) bone of `arm` as a thin cylinder coloured `colour(bone name)`."""
    for b in arm.pose.bones:
        h, t = arm.matrix_world @ b.head, arm.matrix_world @ b.tail
        L = (t - h).length
        if L < 1e-9:
            continue
        bpy.ops.mesh.primitive_cylinder_add(vertices=6, radius=radius, depth=L, location=(h + t) / 2)
        c = bpy.context.active_object
        c.rotation_euler = (t - h).to_track_quat("Z", "Y").to_euler()
        c.data.materials.append(mat)
        c.color = colour(b.name)


tubes(arm, r)
shading.color_type = "OBJECT"
ob.color = (0.75, 0.75, 0.78, 0.35)
shading.show_xray = True
shading.xray_alpha = 0.35
shot("blender_armature_posed.png")

# One branch per limb, seen from above: mirrored limbs .L (blue) and .R (red), single ones
# (head, tail) and the trunk orange.
for o in list(bpy.data.objects):
    if o.type in ("MESH", "CURVE") and o is not ob:
        bpy.data.objects.remove(o)
bpy.context.view_layer.objects.active = ob
ob.select_set(True)
bpy.ops.slicekit.skeleton(parts=True, skin=False)
arm = [o for o in bpy.data.objects if o.type == "ARMATURE"][-1]
paint = {".L": (0.15, 0.4, 1.0, 1.0), ".R": (1.0, 0.15, 0.15, 1.0)}
tubes(arm, 2 * r, lambda name: next((c for side, c in paint.items() if side in name), ORANGE))
vertical = [i for i in range(3) if i != axis and i != int(np.argmax(ext))][0]
d = np.zeros(3)
d[vertical] = 1
cam.location = Vector(centre + d * ext.max() * 3)
# Looking down, the mirror axis up the picture (the length across it).
cam.rotation_euler = (Vector(centre) - cam.location).to_track_quat("-Z", "Y").to_euler()
shot("blender_armature_mirror.png")
