"""Headless Blender test of the SliceKit add-on: install the built zip into a
fresh profile, run every operator from a script, check results and that bad
input is reported and changes nothing.

    HOME=$(mktemp -d) target/bpyenv/bin/python blender_addon/tests/blender_run.py \
        blender_addon/dist/slicekit-0.1.0-linux-x64.zip rust-core/assets/triceratops.off [OUT_DIR]
    blender -b --factory-startup --python-exit-code 1 --python blender_addon/tests/blender_run.py -- \
        blender_addon/dist/slicekit-0.1.0-legacy.zip ../shared/data/psb/off/1.off

Exits nonzero on any failure; prints "blender-addon: N passed, M failed".
"""

import os
import sys
import time

import bpy
from mathutils import Matrix
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from blender_run_util import load_off  # noqa: E402

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
ZIP, MESH = argv[0], argv[1]
OUT = argv[2] if len(argv) > 2 else None
passed = failed = 0


def check(cond, what):
    global passed, failed
    if cond:
        passed += 1
    else:
        failed += 1
        print("FAIL", what, file=sys.stderr)


def install():
    zip_path = os.path.abspath(ZIP)
    if bpy.app.version >= (4, 2, 0) and not ZIP.endswith("-legacy.zip"):
        bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
    else:
        bpy.ops.preferences.addon_install(filepath=zip_path, overwrite=True)
        bpy.ops.preferences.addon_enable(module="slicekit_addon")
    check(hasattr(bpy.ops, "slicekit") and hasattr(bpy.ops.slicekit, "msp"), "operators registered")
    addon = [a for a in bpy.context.preferences.addons if a.module.endswith("slicekit_addon")]
    check(len(addon) == 1 and getattr(addon[0].preferences, "slices", None) == 8, "add-on preferences registered")
    return addon[0].module if addon else None


def activate(ob):
    for o in bpy.context.view_layer.objects:
        o.select_set(False)
    if ob is not None:
        ob.select_set(True)
    bpy.context.view_layer.objects.active = ob


def scene_state():
    return (len(bpy.data.objects), len(bpy.data.armatures), len(bpy.data.meshes))


def run(op, **kw):
    try:
        return op(**kw)
    except RuntimeError as e:  # operator reported an error
        return {"CANCELLED", str(e)}


module = install()
bpy.ops.wm.read_homefile(use_empty=True)
ob = load_off(MESH)
nv, nf = len(ob.data.vertices), len(ob.data.polygons)

# Bad input first: nothing selected, an empty mesh, an open mesh, a missing vertex group.
activate(None)
before = scene_state()
check("CANCELLED" in run(bpy.ops.slicekit.msp), "no active object is refused")
check("CANCELLED" in run(bpy.ops.slicekit.skeleton), "skeleton without an object is refused")
check(scene_state() == before, "scene unchanged after refused calls")
empty = bpy.data.objects.new("empty_mesh", bpy.data.meshes.new("empty_mesh"))
bpy.context.collection.objects.link(empty)
activate(empty)
before = scene_state()
check("CANCELLED" in run(bpy.ops.slicekit.segment), "empty mesh is refused")
check("CANCELLED" in run(bpy.ops.slicekit.simplify, ratio=0.5), "empty mesh simplify is refused")
check(scene_state() == before and len(empty.data.attributes) == 0, "empty mesh unchanged")
bpy.ops.mesh.primitive_grid_add(x_subdivisions=4, y_subdivisions=4)  # open: skeleton needs closed
grid = bpy.context.active_object
before = scene_state()
check("CANCELLED" in run(bpy.ops.slicekit.skeleton, fill_holes=0), "open mesh skeleton is refused (no filling)")
# Filled, the grid would be a flat pillow: its hole is the whole surface, so it stays open.
check("CANCELLED" in run(bpy.ops.slicekit.skeleton), "a grid is not filled into a pillow: refused")
check(scene_state() == before and len(grid.vertex_groups) == 0, "open mesh unchanged")
# A non-manifold mesh: three triangles on one edge.
nm = bpy.data.meshes.new("fin")
nm.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1)], [], [(0, 1, 2), (0, 1, 3), (0, 1, 4)])
nm_ob = bpy.data.objects.new("fin", nm)
bpy.context.collection.objects.link(nm_ob)
activate(nm_ob)
before = scene_state()
prefs = next((a.preferences for a in bpy.context.preferences.addons if a.module.endswith("slicekit_addon")), None)
check(prefs is not None and prefs.split_non_manifold, "split non-manifold is on by default")
prefs.split_non_manifold = False
check("CANCELLED" in run(bpy.ops.slicekit.simplify, ratio=0.5), "non-manifold simplify is refused (split off)")
check("CANCELLED" in run(bpy.ops.slicekit.msp), "non-manifold msp is refused (split off)")
check("CANCELLED" in run(bpy.ops.slicekit.skeleton), "non-manifold skeleton is refused")
check(scene_state() == before and len(nm.attributes) == len(bpy.data.meshes["fin"].attributes), "non-manifold mesh unchanged")
prefs.split_non_manifold = True
# Split on: the fin's odd face gets its own copies of the edge; MSP lands on its 5 vertices.
check("FINISHED" in run(bpy.ops.slicekit.msp, show_slice=False), "non-manifold msp with the split")
a = nm.attributes.get("msp")
check(a is not None and len(a.data) == 5, "msp on the fin's own vertices")
check("CANCELLED" in run(bpy.ops.slicekit.skeleton, fill_holes=0), "the split fin is open: skeleton refused")
# Two cubes sharing one edge (four faces on it): split, each is closed — every operator runs.
cv = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
cv += [(x, y, z) for x in (1, 2) for y in (1, 2) for z in (0, 1) if not (x == 1 and y == 1)]
idx = {c: i for i, c in enumerate(cv)}
quads = []
for ox in (0, 1):
    o = (ox, ox, 0)
    q = lambda *c: tuple(idx[(o[0] + a, o[1] + b, o[2] + d)] for a, b, d in c)
    quads += [q((0, 0, 0), (0, 1, 0), (1, 1, 0), (1, 0, 0)), q((0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)),
              q((0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)), q((0, 1, 0), (0, 1, 1), (1, 1, 1), (1, 1, 0)),
              q((0, 0, 0), (0, 0, 1), (0, 1, 1), (0, 1, 0)), q((1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1))]
cubes = bpy.data.meshes.new("cubes")
cubes.from_pydata(cv, [], quads)
cubes_ob = bpy.data.objects.new("cubes", cubes)
bpy.context.collection.objects.link(cubes_ob)
activate(cubes_ob)
bpy.ops.object.mode_set(mode="EDIT")
bpy.ops.mesh.select_all(action="SELECT")
bpy.ops.mesh.subdivide(number_cuts=3)
bpy.ops.object.mode_set(mode="OBJECT")
nv_cubes = len(cubes.vertices)
check("FINISHED" in run(bpy.ops.slicekit.msp, show_slice=False), "two cubes on an edge: msp")
check(len(cubes.attributes["msp"].data) == nv_cubes, "msp on the cubes' own vertices")
check("FINISHED" in run(bpy.ops.slicekit.skeleton), "two cubes on an edge: skeleton")
check("FINISHED" in run(bpy.ops.slicekit.sdf), "two cubes on an edge: sdf")
check("FINISHED" in run(bpy.ops.slicekit.segment), "two cubes on an edge: segment")
activate(cubes_ob)
cubes_ob.vertex_groups.new(name="detail").add(list(range(20)), 1.0, "REPLACE")
check("FINISHED" in run(bpy.ops.slicekit.simplify, ratio=0.5, vertex_group="detail"), "two cubes on an edge: simplify")
simp = bpy.data.objects["cubes_simplified"]
oid = np.empty(len(simp.data.vertices), dtype=np.int32)
simp.data.attributes["orig_id"].data.foreach_get("value", oid)
check(oid.max() < nv_cubes, "simplified orig_id refers to the cubes' own vertices")
# A ball with two small holes (a scan's eyes): the skeleton runs on a filled copy, its
# armature skins the ball's own vertices, and the mesh keeps its holes.
bpy.ops.mesh.primitive_uv_sphere_add(segments=24, ring_count=12, radius=1.0)
ball = bpy.context.active_object
bpy.ops.object.mode_set(mode="EDIT")
bpy.ops.mesh.select_all(action="DESELECT")
bpy.ops.object.mode_set(mode="OBJECT")
for i in (40, 150):  # two quads away from the poles
    ball.data.polygons[i].select = True
bpy.ops.object.mode_set(mode="EDIT")
bpy.ops.mesh.delete(type="FACE")
bpy.ops.object.mode_set(mode="OBJECT")
nv_ball, nf_ball = len(ball.data.vertices), len(ball.data.polygons)
check("CANCELLED" in run(bpy.ops.slicekit.skeleton, fill_holes=3), "holes longer than Fill Holes Up To: refused")
check("FINISHED" in run(bpy.ops.slicekit.skeleton), "a ball with two holes: skeleton on the filled copy")
check((len(ball.data.vertices), len(ball.data.polygons)) == (nv_ball, nf_ball), "the holed ball is unchanged")
arm = bpy.data.objects.get("Sphere_skeleton")
check(arm is not None and arm.type == "ARMATURE", "the ball's armature")
weighted = {v.index for v in ball.data.vertices if any(g.weight > 0 for g in v.groups)}
check(len(weighted) == nv_ball, f"every vertex of the ball is skinned ({len(weighted)} of {nv_ball})")
# The ball's hard edges split (every vertex on them repeated, as an exporter of split normals
# leaves them): the skeleton welds the seams on its copy and skins every vertex.
activate(ball)
bpy.ops.object.mode_set(mode="EDIT")
bpy.ops.mesh.select_all(action="DESELECT")
bpy.ops.object.mode_set(mode="OBJECT")
for e in ball.data.edges:
    e.select = abs(ball.data.vertices[e.vertices[0]].co.z) < 1e-6 and abs(ball.data.vertices[e.vertices[1]].co.z) < 1e-6
bpy.ops.object.mode_set(mode="EDIT")
bpy.ops.mesh.edge_split(type="EDGE")
bpy.ops.object.mode_set(mode="OBJECT")
check(len(ball.data.vertices) > nv_ball, f"the equator split ({len(ball.data.vertices)} vertices)")
nv_split = len(ball.data.vertices)
for g in list(ball.vertex_groups):
    ball.vertex_groups.remove(g)
check("FINISHED" in run(bpy.ops.slicekit.skeleton), "a ball split at its equator: skeleton on the welded copy")
weighted = {v.index for v in ball.data.vertices if any(g.weight > 0 for g in v.groups)}
check(len(ball.data.vertices) == nv_split and len(weighted) == nv_split, f"every vertex of the split ball skinned ({len(weighted)})")
check("CANCELLED" in run(bpy.ops.slicekit.skeleton, fill_holes=0), "split ball, no filling: refused as open")
# The repaired copy: a new closed object, the ball untouched, its vertex groups carried.
before_objects = len(bpy.data.objects)
check("FINISHED" in run(bpy.ops.slicekit.repair), "repaired copy of the split, holed ball")
fixed = bpy.data.objects.get("Sphere_repaired")
check(fixed is not None and len(bpy.data.objects) == before_objects + 1, "a new object Sphere_repaired")
check(len(ball.data.vertices) == nv_split, "the ball itself unchanged")
fm = sys.modules[module + ".core"].sk
fco, ftr, _ = sys.modules[module + ".core"]._mesh_arrays(fixed)
ftopo = fm.Mesh(fco, ftr).topology()
check((ftopo["boundary_edges"], ftopo["non_manifold_edges"], ftopo["genus"]) == (0, 0, 0), f"repaired copy closed: {ftopo}")
check(len(fixed.vertex_groups) == len(ball.vertex_groups) > 0, "vertex groups carried to the repaired copy")
activate(fixed)
check("FINISHED" in run(bpy.ops.slicekit.skeleton, fill_holes=0), "the repaired copy takes the skeleton as it is")
# A big hole (the top cap gone) gets a refined patch with vertices inside: they take the rim's
# vertex-group weights.
bpy.ops.mesh.primitive_uv_sphere_add(segments=24, ring_count=12, radius=1.0, location=(5, 0, 0))
capless = bpy.context.active_object
capless.name = "Capless"
bpy.ops.object.mode_set(mode="EDIT")
bpy.ops.mesh.select_all(action="DESELECT")
bpy.ops.object.mode_set(mode="OBJECT")
for poly in capless.data.polygons:
    poly.select = poly.center.z > 0.8
bpy.ops.object.mode_set(mode="EDIT")
bpy.ops.mesh.delete(type="FACE")
bpy.ops.object.mode_set(mode="OBJECT")
wg = capless.vertex_groups.new(name="w")
wg.add(list(range(len(capless.data.vertices))), 0.5, "REPLACE")
check("FINISHED" in run(bpy.ops.slicekit.repair), "repaired copy of the capless ball")
fixed2 = bpy.data.objects.get("Capless_repaired")
n_in = len(capless.data.vertices)
check(fixed2 is not None and len(fixed2.data.vertices) > n_in, f"the cap's patch has inner vertices ({n_in} -> {len(fixed2.data.vertices) if fixed2 else None})")
gi = fixed2.vertex_groups["w"].index
ws = [next((g.weight for g in v.groups if g.group == gi), None) for v in fixed2.data.vertices]
check(all(w is not None and abs(w - 0.5) < 1e-6 for w in ws), "every vertex of the patched copy has the rim's weight")
# Corner UVs come across as they were, the sphere's seam included (a vertex there has two UVs).
def corner_pairs(o):
    me = o.data
    uv = np.empty(2 * len(me.loops))
    me.uv_layers.active.data.foreach_get("uv", uv)
    vi = np.empty(len(me.loops), dtype=np.int64)
    me.loops.foreach_get("vertex_index", vi)
    co = np.empty(3 * len(me.vertices))
    me.vertices.foreach_get("co", co)
    return np.round(np.hstack([co.reshape(-1, 3)[vi], uv.reshape(-1, 2)]), 5), vi


capless.data.calc_loop_triangles()
orig_pairs, _ = corner_pairs(capless)
new_pairs, new_vi = corner_pairs(fixed2)
known = {tuple(x) for x in orig_pairs}
n_known = sum(tuple(x) in known for x in new_pairs)
check(n_known >= len(capless.data.loops), f"the object's corner UVs kept ({n_known} of {len(new_pairs)} corners)")
uvs_at = {}
for x, v in zip(new_pairs, new_vi):
    uvs_at.setdefault(int(v), set()).add(tuple(x[3:]))
check(max(len(u) for u in uvs_at.values()) >= 2, "the UV seam is kept (a vertex with two UVs)")
# Hole Patch = Fan: one new vertex at the cap's centre.
activate(capless)
check("FINISHED" in run(bpy.ops.slicekit.repair, hole_patch="FAN"), "repaired copy with a fan patch")
fanned = bpy.data.objects.get("Capless_repaired.001")
check(fanned is not None and len(fanned.data.vertices) == n_in + 1, f"the fan adds one vertex ({len(fanned.data.vertices) if fanned else None} vs {n_in})")
quads_in = sum(len(p.vertices) == 4 for p in capless.data.polygons)
quads_out = sum(len(p.vertices) == 4 for p in fixed2.data.polygons)
check(quads_out == quads_in > 0, f"the capless ball's quads stay quads ({quads_out} of {quads_in})")
# A cube without its top, two faces turned over: its quads come back as quads, turned right.
bpy.ops.mesh.primitive_cube_add(size=2.0, location=(0, 6, 0))
box = bpy.context.active_object
box.name = "Lidless"
top = next(p.index for p in box.data.polygons if p.center.z > 0.9)
bpy.ops.object.mode_set(mode="EDIT")
bpy.ops.mesh.select_all(action="DESELECT")
bpy.ops.object.mode_set(mode="OBJECT")
box.data.polygons[top].select = True
bpy.ops.object.mode_set(mode="EDIT")
bpy.ops.mesh.delete(type="FACE")
bpy.ops.mesh.select_all(action="DESELECT")
bpy.ops.object.mode_set(mode="OBJECT")
for p in box.data.polygons[:2]:
    p.select = True
bpy.ops.object.mode_set(mode="EDIT")
bpy.ops.mesh.flip_normals()
bpy.ops.object.mode_set(mode="OBJECT")
check("FINISHED" in run(bpy.ops.slicekit.repair), "repaired copy of the lidless box")
fixed3 = bpy.data.objects.get("Lidless_repaired")
sizes = sorted(len(p.vertices) for p in fixed3.data.polygons)
check(sizes.count(4) == 5 and all(k == 3 for k in sizes if k != 4), f"five quads kept, the lid's patch in triangles: {sizes}")
outward = all(p.normal.dot(p.center) > 0 for p in fixed3.data.polygons)
check(outward, "every face of the repaired box faces outward (the two turned quads too)")
f3co, f3tr, _ = sys.modules[module + ".core"]._mesh_arrays(fixed3)
f3topo = fm.Mesh(f3co, f3tr).topology()
check((f3topo["boundary_edges"], f3topo["genus"], f3topo["inconsistent_edges"]) == (0, 0, 0), f"repaired box closed: {f3topo}")
f2co, f2tr, _ = sys.modules[module + ".core"]._mesh_arrays(fixed2)
f2topo = fm.Mesh(f2co, f2tr).topology()
check((f2topo["boundary_edges"], f2topo["genus"]) == (0, 0), f"capless copy closed: {f2topo}")
activate(ob)
# The refusal says where Blender shows the elements.
ops_mod = next(m for n, m in list(sys.modules.items()) if n.endswith(".core") and hasattr(m, "_explain"))
try:
    ops_mod.sk.msp(ops_mod.sk.Mesh(*ops_mod._mesh_arrays(nm_ob)[:2]))
    check(False, "non-manifold msp raises")
except ops_mod.sk.SliceKitError as e:
    check("Select All by Trait > Non Manifold" in ops_mod._explain(e), "non-manifold hint: " + ops_mod._explain(e))
activate(ob)
check("CANCELLED" in run(bpy.ops.slicekit.simplify, ratio=0.1, vertex_group="nope"), "missing vertex group is refused")

# Every operator on the triceratops.
t = time.time()
sel = np.zeros(nv, dtype=bool)
sel[10] = True
ob.data.vertices.foreach_set("select", sel)
check(bpy.ops.slicekit.msp() == {"FINISHED"}, "msp")
a = ob.data.attributes.get("msp")
vals = np.empty(nv, dtype=np.float32)
a.data.foreach_get("value", vals)
check(a is not None and a.domain == "POINT" and np.all(vals > 0), "msp attribute, positive")
# The attribute equals the library's MSP on the same arrays, through the package the add-on
# uses (bundled in the legacy zip, installed from the extension's wheel otherwise).
skp = sys.modules[module + ".core"].sk
print("slicekit package:", skp.__file__, "library:", skp.library_path())
co_ = np.empty(3 * nv)
ob.data.vertices.foreach_get("co", co_)
ob.data.calc_loop_triangles()
tr_ = np.empty(3 * len(ob.data.loop_triangles), dtype=np.int32)
ob.data.loop_triangles.foreach_get("vertices", tr_)
ref = skp.msp(skp.Mesh(co_.reshape(-1, 3), tr_.reshape(-1, 3).astype(np.uint32)))["msp"]
check(np.array_equal(vals, ref.astype(np.float32)), "msp attribute equals the C ABI's values")
check(ob.data.color_attributes.get("msp_color") is not None, "msp colour attribute")
# The refined MSP with the scan search reaches the library as such.
check(bpy.ops.slicekit.msp(refine=True, refine_search="scan", show_slice=False) == {"FINISHED"}, "refined msp (scan)")
vals_scan = np.empty(nv, dtype=np.float32)
ob.data.attributes.get("msp").data.foreach_get("value", vals_scan)
ref_scan = skp.msp(skp.Mesh(co_.reshape(-1, 3), tr_.reshape(-1, 3).astype(np.uint32)), refine=True, refine_search="scan")["msp"]
check(np.array_equal(vals_scan, ref_scan.astype(np.float32)) and not np.array_equal(ref_scan, ref), "refined (scan) attribute equals the C ABI's")
check(bpy.ops.slicekit.msp(show_slice=False) == {"FINISHED"}, "msp again (plain)")


def curve_length(name):
    cu = bpy.data.objects[name].data
    sp = cu.splines[0]
    pts = np.empty(4 * len(sp.points))
    sp.points.foreach_get("co", pts)
    pts = pts.reshape(-1, 4)[:, :3]
    if sp.use_cyclic_u:
        pts = np.vstack([pts, pts[:1]])
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()), sp.use_cyclic_u


slice_name = f"{ob.name}_msp_slice"
check(slice_name in bpy.data.objects and bpy.data.objects[slice_name].type == "CURVE", "slice preview curve of the selected vertex")
length, closed = curve_length(slice_name)
check(closed and abs(length - vals[10]) <= 1e-4 * vals[10], f"the preview is the closed minimum slice (length {length:.5g} = MSP {vals[10]:.5g})")
activate(ob)
check(bpy.ops.slicekit.show_slice(vertex=20) == {"FINISHED"}, "show_slice")
length, _ = curve_length(slice_name)
check(abs(length - vals[20]) <= 1e-4 * vals[20] and len([o for o in bpy.data.objects if o.name.startswith(slice_name)]) == 1, "show_slice replaces the preview")
activate(ob)
nrm = np.empty(3 * nv, dtype=np.float32)
ob.data.attributes["msp_slice_normal"].data.foreach_get("vector", nrm)
check(np.allclose(np.linalg.norm(nrm.reshape(-1, 3), axis=1), 1, atol=1e-4), "unit slice normals")
# The worker used from the UI (modal operators): the core runs on a thread and Esc (cancel)
# stops it with SK_ERR_CANCELLED, the scene untouched.
ops_mod = sys.modules[module + ".core"]
mesh_ = skp.Mesh(co_.reshape(-1, 3), tr_.reshape(-1, 3).astype(np.uint32))
job = ops_mod._Job(lambda tick: (time.sleep(0.3), skp.msp(mesh_, progress=tick))[1])
job.cancel = True
job.thread.join(60)
check(isinstance(job.error, skp.SliceKitError) and job.error.code == 5 and job.result is None, f"worker cancels ({job.error!r})")
job = ops_mod._Job(lambda tick: skp.msp(mesh_, progress=tick))
job.thread.join(60)
check(job.error is None and np.array_equal(job.result["msp"], ref) and job.fraction > 0.99, "worker result equals the direct call")
check(bpy.ops.slicekit.sdf("INVOKE_DEFAULT") == {"FINISHED"} and "sdf" in ob.data.attributes, "sdf (invoked: runs in place headless)")
check(bpy.ops.slicekit.segment(levels=3, materials=True) == {"FINISHED"}, "segment")
seg = np.empty(nf, dtype=np.int32)
ob.data.attributes["segment"].data.foreach_get("value", seg)
check(seg.min() == 0 and seg.max() >= 1, f"segments 0..{seg.max()}")
mi = np.empty(nf, dtype=np.int32)
ob.data.polygons.foreach_get("material_index", mi)
check(len(ob.data.materials) == seg.max() + 1 and np.array_equal(mi, seg), "one preview material per segment")
check(all(f"segment_level_{k}" in ob.data.attributes for k in (1, 2, 3)), "segment levels")
if hasattr(ob, "face_maps"):
    check(len(ob.face_maps) == seg.max() + 1, "face maps per segment (3.x)")
else:
    covered = np.zeros(nf, dtype=bool)
    for k in range(seg.max() + 1):
        b = np.empty(nf, dtype=bool)
        ob.data.attributes[f"segment_{k}"].data.foreach_get("value", b)
        covered |= b
    check(covered.all(), "boolean segment attributes cover every face")


def level1_parts():
    a = np.empty(nf, dtype=np.int32)
    ob.data.attributes["segment_level_1"].data.foreach_get("value", a)
    return len(np.unique(a))


n_body = level1_parts()
check(n_body == int(skp.segment(mesh_, levels=3)["levels"][0].max()) + 1, f"level 1: {n_body} parts, as the package's")
check(bpy.ops.slicekit.segment(levels=3, body_and_limbs=False, coarse_step=0.0) == {"FINISHED"}, "segment, level 1 split top-down")
want = int(skp.segment(mesh_, levels=3, core_and_limbs=False, coarse_step=0)["levels"][0].max()) + 1
check(level1_parts() == want, f"level 1 top-down: {level1_parts()} parts (body and limbs: {n_body}), as the package's {want}")
check(bpy.ops.slicekit.skeleton(edge_mesh=True) == {"FINISHED"}, "skeleton")
arm = bpy.data.objects.get(f"{ob.name}_skeleton")
check(arm is not None and arm.type == "ARMATURE" and len(arm.data.bones) > 5, "armature with bones")
check(any(m.type == "ARMATURE" for m in ob.modifiers) and len(ob.vertex_groups) > 0 and ob.parent == arm, "skinned and parented")
edges_ob = bpy.data.objects.get(f"{ob.name}_skeleton_edges")
genus = skp.Mesh(co_.reshape(-1, 3), tr_.reshape(-1, 3).astype(np.uint32)).topology()["genus"]
check(edges_ob is not None and len(edges_ob.data.edges) - len(edges_ob.data.vertices) + 1 == genus and len(edges_ob.data.polygons) == 0,
      f"raw skeleton edge mesh, cycle rank = genus {genus}")
bone_names = {b.name for b in arm.data.bones}


def chain_of(name):
    """A bone's chain: its name without the .001, .002, … of its place along it."""
    import re
    return re.sub(r"\.\d{3}$", "", name)


def chains_named_by_branch(a, want_limbs):
    """Bones are named after their branch (limbNN / trunkNN, mirrored limbs limbNN.L / .R,
    then .001, .002, … outwards): one limb chain per tip of the package's skeleton, as many
    .L as .R; on a tree (genus 0) a suffixed bone's parent lies on the same branch, unless
    the bone starts from the root; one parentless bone, ``root``, deforming nothing.
    Returns the number of mirrored pairs."""
    import re
    pat = re.compile(r"^(limb|trunk)\d{2}(\.[LR])?(\.\d{3})?$")
    roots = [b.name for b in a.data.bones if b.parent is None]
    bad = [b.name for b in a.data.bones if not pat.match(b.name) and b.name != "root"]
    check(roots == ["root"] and not a.data.bones["root"].use_deform, f"one parentless bone, a non-deforming root: {roots[:4]}")
    limbs = {chain_of(b.name) for b in a.data.bones if b.name.startswith("limb")}
    left = {c for c in limbs if c.endswith(".L")}
    right = {c for c in limbs if c.endswith(".R")}
    # Blender's own flip (X-mirror posing, Paste Flipped) takes each .L chain to its .R twin.
    paired = {bpy.utils.flip_name(c) for c in left} == right
    broken = [b.name for b in a.data.bones if genus == 0 and chain_of(b.name) != b.name and b.parent.name != "root"
              and chain_of(b.parent.name) != chain_of(b.name)]
    if hasattr(a.data.bones[0], "color"):  # bone colours: Blender 4.0+
        blue = all(b.color.palette == "THEME04" for b in a.data.bones if chain_of(b.name) in left)
        red = all(b.color.palette == "THEME01" for b in a.data.bones if chain_of(b.name) in right)
        check(blue and red, "mirrored limbs coloured .L blue (THEME04), .R red (THEME01)")
    elif hasattr(a.pose, "bone_groups"):  # 3.x: bone groups
        def group(n):
            g = a.pose.bones[n].bone_group
            return (g.name, g.color_set) if g else None
        blue = all(group(b.name) == ("Left", "THEME04") for b in a.data.bones if chain_of(b.name) in left)
        red = all(group(b.name) == ("Right", "THEME01") for b in a.data.bones if chain_of(b.name) in right)
        check(blue and red, "mirrored limbs in the bone groups Left (THEME04) and Right (THEME01)")
    check(not bad and len(limbs) == want_limbs and paired and not broken,
          f"bones named by branch: {len(limbs)} limb chains for {want_limbs} tips, {len(left)} .L / {len(right)} .R"
          f"{', bad names ' + str(bad[:3]) if bad else ''}{', broken chains ' + str(broken[:3]) if broken else ''}")
    return len(left)


def package_tips(**kw):
    s = skp.skeleton(mesh_, **kw)
    deg = np.bincount(np.asarray(s["edges"]).ravel(), minlength=len(s["positions"]))
    return int((deg == 1).sum())


pairs = chains_named_by_branch(arm, package_tips())


def limb_tips(a):
    """Each limb chain's tip (the tail of its last bone), in the armature's space."""
    return {chain_of(b.name): np.array(b.tail_local) for b in a.data.bones if b.name.startswith("limb") and not b.children}


def symmetrize_moves(a):
    """Blender's Symmetrize on the .L chains (the .R ones rebuilt as their mirror images across
    the armature's X = 0): how far each .R tip moves, at most, in its distance across that
    plane."""
    was = {c: p for c, p in limb_tips(a).items() if c.endswith(".R")}
    activate(a)
    bpy.ops.object.mode_set(mode="EDIT")
    for b in a.data.edit_bones:
        b.select = b.select_head = b.select_tail = chain_of(b.name).endswith(".L")
    bpy.ops.armature.symmetrize()
    bpy.ops.object.mode_set(mode="OBJECT")
    now = limb_tips(a)
    return max(float(np.linalg.norm(now[c] - w)) / (2 * abs(w[0])) for c, w in was.items())


def mirror_aligned(a, s, symmetrize=False):
    """With mirrored limbs the armature's own X = 0 is the mirror plane, X-Axis Mirror on: each
    .L tip lies on +X and mirrors across it onto its .R twin's within their distance across
    the plane, and the bones stay on the package skeleton's nodes `s` in the scene. With
    `symmetrize`, Blender's Symmetrize moves each .R tip by less than that too. Without
    pairs, the armature keeps the mesh's frame."""
    mw = a.matrix_world
    obw = np.asarray(ob.matrix_world)
    nodes = np.asarray(s["positions"], dtype=float) @ obw[:3, :3].T + obw[:3, 3]
    diag = float(np.linalg.norm(nodes.max(0) - nodes.min(0)))
    ends = np.array([list(mw @ b.tail_local) for b in a.data.bones if b.name != "root" and b.length > 1e-3 * diag])
    off = float(np.sqrt(((ends[:, None, :] - nodes[None, :, :]) ** 2).sum(2)).min(1).max())
    check(off < 1e-4 * diag, f"bones on the skeleton's nodes in the scene (worst {off / diag:.1e} of the diagonal)")
    tips = limb_tips(a)
    left = [c for c in tips if c.endswith(".L")]
    if not left:
        check(np.allclose(np.asarray(mw), obw) and not a.data.use_mirror_x, "no mirrored limbs: the armature keeps the mesh's frame")
        return
    worst = 0.0
    for c in left:
        p, q = tips[c], tips[bpy.utils.flip_name(c)]
        worst = max(worst, float(np.linalg.norm(p * [-1, 1, 1] - q)) / (abs(p[0]) + abs(q[0])))
    root_x = a.data.bones["root"].head_local.x
    check(a.data.use_mirror_x and worst < 1.0 and all(tips[c][0] > 0 for c in left) and abs(root_x) < 1e-6 * diag,
          f"the armature's X = 0 is the mirror plane: .L tips on +X mirror onto the .R ones (worst mismatch {worst:.2f} of their distance across it), the root on it")
    if symmetrize:
        moved = symmetrize_moves(a)
        check(moved < 1.0, f"Blender's Symmetrize keeps each .R tip near where it was ({moved:.2f} of its distance across the plane)")


mirror_aligned(arm, skp.skeleton(mesh_))


def surface_map(s):
    """The skeleton-to-surface map on the mesh: ``skeleton_node`` is the package's
    vertex → node map, in which every node has a region, ``skeleton_branch`` each node's
    chain (-1 at junctions), and ``skeleton_branch_color`` one colour per chain."""
    me = ob.data
    node = np.empty(nv, dtype=np.int32)
    branch = np.empty(nv, dtype=np.int32)
    me.attributes["skeleton_node"].data.foreach_get("value", node)
    me.attributes["skeleton_branch"].data.foreach_get("value", branch)
    check(np.array_equal(node, np.asarray(s["vertex_to_node"])), "skeleton_node attribute = the package's vertex → node map")
    # The package's node_branch (its rule is the package tests' business).
    every = len(np.unique(node)) == len(s["positions"])
    check(np.array_equal(branch, s["node_branch"][node]) and every,
          f"skeleton_branch attribute: each vertex its node's chain; every one of the {len(s['positions'])} nodes has a region")
    ca = me.color_attributes["skeleton_branch_color"]
    col = np.empty(4 * len(ca.data), dtype=np.float32)
    ca.data.foreach_get("color", col)
    col = col.reshape(-1, 4)
    # Each face in one colour, that of the chain most of its corners' vertices map to (ties
    # to the lowest chain, -1 the junctions), one colour per chain.
    starts, sizes, loop_vert = sys.modules[module + ".attributes"]._poly_loops(me)
    ok = ca.domain == "CORNER"
    palette = {}  # chain -> the colours of its faces
    for s0, n in zip(starts, sizes):
        labels = branch[loop_vert[s0:s0 + n]]
        votes = np.bincount(labels + 1)
        ok &= bool(np.all(col[s0:s0 + n] == col[s0]))
        palette.setdefault(int(np.argmax(votes)) - 1, set()).add(tuple(col[s0]))
    distinct = all(len(c) == 1 for c in palette.values()) and len(set().union(*palette.values())) == len(palette)
    check(ok and distinct, f"skeleton_branch_color: each face in the colour of its corners' commonest chain, {len(palette)} colours for as many chains")


surface_map(skp.skeleton(mesh_))
# The triceratops is modelled symmetric: its legs (and brow horns) come as .L / .R pairs.
check("triceratops" not in str(MESH) or pairs >= 2, f"mirrored limbs named .L / .R: {pairs} pairs")
bone_groups = {g.index for g in ob.vertex_groups if g.name in bone_names}
sums, multi = np.zeros(nv), 0
for v in ob.data.vertices:
    ws = [g.weight for g in v.groups if g.group in bone_groups]
    sums[v.index] = sum(ws)
    multi += len(ws) > 1
check(np.all(np.abs(sums - 1) <= 0.05), f"bone weights sum to 1 at every vertex (worst {np.abs(sums - 1).max():.3f})")
check(multi > 0.02 * nv, f"weights blend across joints ({multi} of {nv} vertices in two bones)")
# Pose a bone: the evaluated mesh moves.
bone = arm.pose.bones[len(arm.pose.bones) // 2]
bone.rotation_mode = "XYZ"
bone.rotation_euler = (0.8, 0.0, 0.0)
dg = bpy.context.evaluated_depsgraph_get()
dg.update()
ev = ob.evaluated_get(dg).to_mesh()
co0 = np.empty(3 * nv)
co1 = np.empty(3 * nv)
ob.data.vertices.foreach_get("co", co0)
ev.vertices.foreach_get("co", co1)
check(np.abs(co1 - co0).max() > 1e-3, "posing a bone deforms the mesh")
ob.evaluated_get(dg).to_mesh_clear()
bone.rotation_euler = (0.0, 0.0, 0.0)
# Envelopes from the nodes' radii: Blender's own envelope skinning reaches the surface.
env = ob.copy()
env.data = ob.data.copy()
env.parent = None
env.modifiers.clear()
env.vertex_groups.clear()
bpy.context.collection.objects.link(env)
bpy.ops.object.select_all(action="DESELECT")
env.select_set(True)
arm.select_set(True)
bpy.context.view_layer.objects.active = arm
bpy.ops.object.parent_set(type="ARMATURE_ENVELOPE")
covered = sum(1 for v in env.data.vertices if any(g.weight > 0 for g in v.groups))
radii = all(b.head_radius > 0 and b.tail_radius > 0 and b.envelope_distance > 0 for b in arm.data.bones)
check(radii and covered >= 0.9 * len(env.data.vertices),
      f"bone envelopes from the node radii: envelope skinning weights {covered} of {len(env.data.vertices)} vertices")
bpy.data.objects.remove(env)
activate(ob)
# A tip count: fewer branches than the default threshold's, so fewer bones.
n_bones = len(arm.data.bones)
activate(ob)
check(bpy.ops.slicekit.skeleton(tips=4, skin=False) == {"FINISHED"}, "skeleton with 4 tips")
arm4 = [o for o in bpy.data.objects if o.type == "ARMATURE" and o is not arm and o.name.startswith(ob.name)]
check(len(arm4) == 1 and 0 < len(arm4[0].data.bones) < n_bones,
      f"4 tips: {len(arm4[0].data.bones) if arm4 else 0} bones (default {n_bones})")
activate(ob)
# One branch per limb: on the triceratops four legs, head and tail (6 tips, 10 by salience),
# so fewer bones; elsewhere it may keep the threshold's branches (PSB 121: 7 tips both ways).
before = {o.name for o in bpy.data.objects}
check(bpy.ops.slicekit.skeleton(parts=True, skin=False) == {"FINISHED"}, "skeleton by parts")
armp = [o for o in bpy.data.objects if o.type == "ARMATURE" and o.name not in before]
fewer = "triceratops" not in str(MESH) or (armp and len(armp[0].data.bones) < n_bones)
check(len(armp) == 1 and len(armp[0].data.bones) > 0 and fewer,
      f"by parts: {len(armp[0].data.bones) if armp else 0} bones (default {n_bones})")
if armp:
    chains_named_by_branch(armp[0], package_tips(parts=True))
    mirror_aligned(armp[0], skp.skeleton(mesh_, parts=True), symmetrize=True)
activate(ob)
# Align to Mirror Plane off: the armature keeps the mesh's frame (and X-Axis Mirror off).
before = {o.name for o in bpy.data.objects}
check(bpy.ops.slicekit.skeleton(parts=True, skin=False, mirror_align=False) == {"FINISHED"}, "skeleton by parts, not aligned")
arm0 = [o for o in bpy.data.objects if o.type == "ARMATURE" and o.name not in before]
check(len(arm0) == 1 and np.allclose(np.asarray(arm0[0].matrix_world), np.asarray(ob.matrix_world)) and not arm0[0].data.use_mirror_x,
      "not aligned: the armature in the mesh's frame")
if "triceratops" in str(MESH) and arm0:
    # Modelled about Z = 0, not X = 0: Symmetrize then throws the .R legs across the mesh.
    moved = symmetrize_moves(arm0[0])
    check(moved > 1.0, f"not aligned, Symmetrize moves the triceratops's .R tips across the body ({moved:.2f} of their distance across X = 0)")
# Reference Pose: a bent copy of the mesh (another pose: the same vertices and faces) takes
# the mesh's skeleton carried to it — the same bones, names and parents as the mesh's own
# armature (by parts, not aligned; arm0 again, as Symmetrize above changed that one), each on
# the pose's carried node.
activate(ob)
before = {o.name for o in bpy.data.objects}
check(bpy.ops.slicekit.skeleton(parts=True, skin=False, mirror_align=False) == {"FINISHED"}, "skeleton by parts, not aligned, again")
arm0 = [o for o in bpy.data.objects if o.type == "ARMATURE" and o.name not in before]
if arm0:
    pose = bpy.data.objects.new(ob.name + "_pose", ob.data.copy())
    bpy.context.collection.objects.link(pose)
    pco = co_.reshape(-1, 3).copy()
    lo, hi = pco[:, 0].min(), pco[:, 0].max()
    size = float(np.ptp(pco, axis=0).max())
    ang = 0.6 * (pco[:, 0] - lo) / (hi - lo)
    rad = pco[:, 1] + 2.0 * size
    pco[:, 0], pco[:, 1] = lo + rad * np.sin(ang), rad * np.cos(ang) - 2.0 * size
    pose.data.vertices.foreach_set("co", pco.ravel())
    pose.data.update()
    activate(pose)
    before = {o.name for o in bpy.data.objects}
    check(bpy.ops.slicekit.skeleton(parts=True, skin=False, mirror_align=False, reference_pose=ob.name) == {"FINISHED"},
          "skeleton of the bent pose carried from the mesh (Reference Pose)")
    armt = [o for o in bpy.data.objects if o.type == "ARMATURE" and o.name not in before]

    def bones_of(a):
        return {b.name: (b.parent.name if b.parent else None) for b in a.data.bones}

    diff = sorted(set(bones_of(armt[0]).items()) ^ set(bones_of(arm0[0]).items()))[:6] if armt else None
    check(len(armt) == 1 and bones_of(armt[0]) == bones_of(arm0[0]),
          f"Reference Pose: the reference's {len(arm0[0].data.bones)} bones, names and parents (differing: {diff})")
    if armt:
        heads = np.array([b.head_local for b in armt[0].data.bones if b.name != "root"])
        ref_heads = np.array([arm0[0].data.bones[b.name].head_local for b in armt[0].data.bones if b.name != "root"])
        moved = float(np.linalg.norm(heads - ref_heads, axis=1).max())
        inside = bool(np.all((heads >= pco.min(0) - 1e-6 * size) & (heads <= pco.max(0) + 1e-6 * size)))
        check(moved > 0.01 * size and inside, f"Reference Pose: bones moved with the pose ({moved / size:.2f} of the size at most), within its box")
        if "triceratops" in str(MESH):  # closed as it is: the package's transfer gives the nodes
            carried = skp.transfer_skeleton(skp.skeleton(mesh_, parts=True), mesh_, skp.Mesh(pco, tr_.reshape(-1, 3).astype(np.uint32)))
            off = max(float(np.linalg.norm(carried["positions"] - h, axis=1).min()) for h in heads)
            check(off < 1e-6 * size, f"Reference Pose: every bone head on a node of the package's transfer (worst {off / size:.1e})")
    # Not another pose, or no such object: refused, the scene unchanged.
    before_state = scene_state()
    check("CANCELLED" in run(bpy.ops.slicekit.skeleton, reference_pose="cubes"), "Reference Pose with other faces is refused")
    check("CANCELLED" in run(bpy.ops.slicekit.skeleton, reference_pose="no such object"), "Reference Pose that does not exist is refused")
    check(scene_state() == before_state, "refused Reference Pose: scene unchanged")
    # Not remembered: the next Skeleton call computes the active object's own skeleton.
    activate(pose)
    before = {o.name for o in bpy.data.objects}
    check(bpy.ops.slicekit.skeleton(parts=True, skin=False, mirror_align=False) == {"FINISHED"}, "the pose's own skeleton")
    armo = [o for o in bpy.data.objects if o.type == "ARMATURE" and o.name not in before]
    check(len(armo) == 1 and bones_of(armo[0]) != bones_of(arm0[0]) or "triceratops" not in str(MESH),
          "Reference Pose is not remembered: the next call skeletonises the pose itself")
    activate(ob)
# The object turned: the armature's frame follows it (bones on the nodes in the scene, the
# mirror plane at the armature's X = 0). Scaled unevenly, turned or not: a frame on an axis
# plane of the mesh (the triceratops's Z = 0) holds as well, scale and all.
ref_parts = skp.skeleton(mesh_, parts=True)
for rot, scale in (((0.3, -0.5, 0.8), (1.5, 1.5, 1.5)), ((0.0, 0.0, 0.0), (1.0, 2.0, 1.0)), ((0.3, -0.5, 0.8), (0.7, 1.0, 2.5))):
    ob.rotation_euler, ob.scale = rot, scale
    bpy.context.view_layer.update()
    activate(ob)
    before = {o.name for o in bpy.data.objects}
    check(bpy.ops.slicekit.skeleton(parts=True, skin=False) == {"FINISHED"}, f"skeleton by parts, object turned {rot}, scaled {scale}")
    armt = [o for o in bpy.data.objects if o.type == "ARMATURE" and o.name not in before]
    mirror_aligned(armt[0], ref_parts, symmetrize=len(set(scale)) > 1)
ob.rotation_euler, ob.scale = (0.0, 0.0, 0.0), (1.0, 1.0, 1.0)
bpy.context.view_layer.update()
if "triceratops" in str(MESH):
    # The mesh's own data turned 20° about X: its mirror plane (Z = 0) is off every axis plane, so on an
    # unevenly scaled object a frame would shear: none, the armature in the object's frame and
    # X-Axis Mirror off.
    tilted = ob.copy()
    tilted.data = ob.data.copy()
    tilted.data.transform(Matrix.Rotation(np.radians(20.0), 4, "X"))
    bpy.context.collection.objects.link(tilted)
    made = []
    for scale in ((1.0, 1.0, 1.0), (1.0, 2.0, 1.0)):
        tilted.scale = scale
        bpy.context.view_layer.update()
        activate(tilted)
        before = {o.name for o in bpy.data.objects}
        check(bpy.ops.slicekit.skeleton(parts=True, skin=False) == {"FINISHED"}, f"skeleton by parts, tilted data, scaled {scale}")
        armt = [o for o in bpy.data.objects if o.type == "ARMATURE" and o.name not in before]
        made += armt
        same = len(armt) == 1 and np.allclose(np.asarray(armt[0].matrix_world), np.asarray(tilted.matrix_world))
        if len(set(scale)) == 1:
            check(len(armt) == 1 and armt[0].data.use_mirror_x and not same, "tilted data: an aligned frame off the mesh's axes")
        else:
            check(same and not armt[0].data.use_mirror_x, "tilted data, scaled unevenly: the armature in the object's frame, X-Axis Mirror off")
    for o in made + [tilted]:
        bpy.data.objects.remove(o)
activate(ob)
# Weighted simplification from a painted group (front 20 % along x, weight 1).
x = co0.reshape(-1, 3)[:, 0]
vg = ob.vertex_groups.new(name="detail")
vg.add(np.nonzero(x >= np.percentile(x, 80))[0].tolist(), 1.0, "REPLACE")
check(bpy.ops.slicekit.simplify(ratio=0.1) == {"FINISHED"}, "simplify")
plain = bpy.data.objects[f"{ob.name}_simplified"]
activate(ob)
check(bpy.ops.slicekit.simplify(ratio=0.1, vertex_group="detail", omega=3.0, weighting="PAINTED") == {"FINISHED"}, "weighted simplify")
heavy = [o for o in bpy.data.objects if o.name.startswith(f"{ob.name}_simplified") and o != plain][0]
target = round(0.1 * sum(len(p.vertices) - 2 for p in ob.data.polygons))
check(abs(len(plain.data.polygons) - target) <= 1 and abs(len(heavy.data.polygons) - target) <= 1, "target face count")


def in_group(o, name):
    gi = o.vertex_groups[name].index
    return sum(1 for v in o.data.vertices if any(g.group == gi for g in v.groups))


check(in_group(heavy, "detail") > 1.5 * in_group(plain, "detail"), f"weighted keeps more region vertices ({in_group(plain, 'detail')} → {in_group(heavy, 'detail')})")
for wt in ("UNIFORM", "KHO_GARLAND"):
    activate(ob)
    check(bpy.ops.slicekit.simplify(face_count=500, vertex_group="detail", weighting=wt) == {"FINISHED"}, f"simplify {wt}")
activate(ob)
check("CANCELLED" in run(bpy.ops.slicekit.simplify, ratio=0.1, metric="ATTRIBUTE"), "attribute metric without a UV map is refused")
# A UV map holding a linear field (u, v) = (x, y) / size: the attribute metric keeps it.
size = float(np.ptp(co0.reshape(-1, 3), axis=0).max())
uvl = ob.data.uv_layers.new(name="UVMap")
loop_v = np.empty(len(ob.data.loops), dtype=np.int64)
ob.data.loops.foreach_get("vertex_index", loop_v)
uvl.data.foreach_set("uv", (co0.reshape(-1, 3)[loop_v, :2] / size).astype(np.float32).ravel())
for metric in ("ATTRIBUTE", "QEM"):
    activate(ob)
    before_names = set(bpy.data.objects.keys())
    check(bpy.ops.slicekit.simplify(face_count=800, metric=metric) == {"FINISHED"}, f"simplify with UVs ({metric})")
    new_ob = bpy.data.objects[(set(bpy.data.objects.keys()) - before_names).pop()]
    me2 = new_ob.data
    check(me2.uv_layers.get("UVMap") is not None, f"the simplified mesh keeps the UV map ({metric})")
    uv2 = np.empty(2 * len(me2.loops))
    me2.uv_layers["UVMap"].data.foreach_get("uv", uv2)
    lv2 = np.empty(len(me2.loops), dtype=np.int64)
    me2.loops.foreach_get("vertex_index", lv2)
    co2 = np.empty(3 * len(me2.vertices))
    me2.vertices.foreach_get("co", co2)
    err = np.abs(uv2.reshape(-1, 2) - co2.reshape(-1, 3)[lv2, :2] / size).max()
    check(err <= (0.02 if metric == "ATTRIBUTE" else 0.1), f"UVs follow the surface ({metric}: worst {err:.4f})")
sel = np.zeros(nv, dtype=bool)
sel[np.nonzero(x >= np.percentile(x, 90))[0]] = True
ob.data.vertices.foreach_set("select", sel)
check(bpy.ops.slicekit.refine(ratio=0.1, splits=20) == {"FINISHED"}, "refine")
ref = bpy.data.objects[f"{ob.name}_refined"]
check(abs(len(ref.data.polygons) - len(plain.data.polygons)) <= 2, "refine keeps the face count")
print(f"operators took {time.time() - t:.2f} s")

# Undo-safe: the operators are registered with UNDO; save and reload keeps the results.
if OUT:
    os.makedirs(OUT, exist_ok=True)
    path = os.path.join(os.path.abspath(OUT), "slicekit_test.blend")
    ob_name = ob.name
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    check("msp" in bpy.data.objects[ob_name].data.attributes, "attributes survive save/reload")

print(f"blender-addon ({bpy.app.version_string}): {passed} passed, {failed} failed")
sys.exit(1 if failed else 0)
