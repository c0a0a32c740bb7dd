"""Add-on overhead over the raw core on a 100 k-triangle mesh (MSP, k = 8):
the operator (foreach_get marshalling, attribute + colour writes) against the
bundled slicekit package on the same arrays, same process, medians of 3.

    HOME=$(mktemp -d) target/bpyenv/bin/python blender_addon/tests/blender_bench.py blender_addon/dist/slicekit-0.1.0-linux-x64.zip
"""

import importlib
import os
import sys
import time

import bpy
import numpy as np

ZIP = sys.argv[1]
bpy.ops.extensions.package_install_files(filepath=os.path.abspath(ZIP), repo="user_default", enable_on_install=True)
bpy.ops.wm.read_homefile(use_empty=True)
sk = importlib.import_module("bl_ext.user_default.slicekit_addon.core").sk  # the package the add-on uses (its wheel)
bpy.ops.mesh.primitive_uv_sphere_add(segments=320, ring_count=158, radius=1.0)
ob = bpy.context.active_object
me = ob.data
me.calc_loop_triangles()
print("triangles", len(me.loop_triangles))


def median(f, n=3):
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return sorted(ts)[n // 2]


co = np.empty(3 * len(me.vertices))
me.vertices.foreach_get("co", co)
tris = np.empty(3 * len(me.loop_triangles), dtype=np.int32)
me.loop_triangles.foreach_get("vertices", tris)
mesh = sk.Mesh(co.reshape(-1, 3), tris.reshape(-1, 3).astype(np.uint32))
core = median(lambda: sk.msp(mesh))
addon = median(lambda: bpy.ops.slicekit.msp())
print(f"core msp {core:.3f} s, add-on operator {addon:.3f} s, overhead {100 * (addon / core - 1):+.1f} %")
