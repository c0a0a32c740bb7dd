"""Operators and the sidebar panel. Mesh data goes in and out with
``foreach_get``/``foreach_set``; the only per-element Python loops are the
vertex-group reads and writes, which Blender has no bulk API for."""

import bpy
import numpy as np
from mathutils import Matrix


def _import_slicekit():
    """The ``slicekit`` package: bundled inside the add-on (legacy zip), installed by Blender
    from the extension's wheel (4.2+), or — the extension folder enabled as a legacy add-on,
    where Blender ignores ``wheels/`` — unpacked from that wheel into ``_vendor/`` once."""
    import importlib

    try:
        return importlib.import_module(__package__ + ".slicekit")
    except ImportError:
        pass
    try:
        return importlib.import_module("slicekit")
    except ImportError:
        pass
    import glob
    import os
    import sys
    import zipfile

    here = os.path.dirname(os.path.abspath(__file__))
    wheels = sorted(glob.glob(os.path.join(here, "wheels", "slicekit-*.whl")))
    if not wheels:
        raise ImportError("SliceKit: the slicekit package is missing (neither bundled nor a wheel in wheels/)")
    vendor = os.path.join(here, "_vendor")
    if not os.path.isdir(os.path.join(vendor, "slicekit")):
        with zipfile.ZipFile(wheels[-1]) as z:
            z.extractall(vendor)
        lib = os.path.join(vendor, "slicekit", "_lib", "libslicekit.so")
        if os.path.exists(lib):
            os.chmod(lib, 0o755)
    sys.path.insert(0, vendor)
    return importlib.import_module("slicekit")


sk = _import_slicekit()

def _mesh_arrays(ob):
    """Vertex positions (object space) and triangles of a mesh object, plus
    each triangle's polygon index (to map per-triangle results to faces)."""
    me = ob.data
    n = len(me.vertices)
    co = np.empty(3 * n, dtype=np.float64)
    me.vertices.foreach_get("co", co)
    me.calc_loop_triangles()
    nt = len(me.loop_triangles)
    tris = np.empty(3 * nt, dtype=np.int32)
    me.loop_triangles.foreach_get("vertices", tris)
    poly = np.empty(nt, dtype=np.int32)
    me.loop_triangles.foreach_get("polygon_index", poly)
    return co.reshape(-1, 3), tris.reshape(-1, 3).astype(np.uint32), poly


def _core_mesh(op, ob):
    """The core's mesh for `ob`, or None after reporting why not."""
    if ob is None or ob.type != "MESH":
        op.report({"ERROR"}, "SliceKit: select a mesh object")
        return None
    if len(ob.data.polygons) == 0:
        op.report({"ERROR"}, f"SliceKit: {ob.name} has no faces")
        return None
    co, tris, poly = _mesh_arrays(ob)
    try:
        m = sk.Mesh(co, tris)
        n = m.n_vertices
        m.input_vertices, m.copied_from = n, np.empty(0, dtype=np.uint32)
        prefs = _prefs(bpy.context)
        topo = m.topology()
        if getattr(prefs, "split_non_manifold", True) and (topo["non_manifold_edges"] or topo["non_manifold_vertices"]):
            split, src = m.split_non_manifold()
            if src.size:
                # Sheets touching at an edge or vertex get their own vertex copies (appended
                # after the object's vertices); results are read back on the object's vertices.
                split.input_vertices, split.copied_from = n, src
                m = split
                op.report(
                    {"WARNING"},
                    f"SliceKit: {ob.name}: non-manifold where sheets touch — computed with {src.size} "
                    "vertex copies there (Preferences: Split Non-Manifold)",
                )
    except sk.SliceKitError as e:
        op.report({"ERROR"}, f"SliceKit: {ob.name}: {e}")
        return None
    return m, co, tris, poly


def _filled(op, ob, m, max_edges):
    """`m` closed for the skeleton (`slicekit.repair` without split or orientation): open seams
    (boundary edges at one place, as a split of normals or UVs leaves them) welded, then
    boundary loops of at most `max_edges` edges closed — unless the patches would be much of the
    surface, as for a grid — with which vertices are the object's; `m` itself when it is closed
    or `max_edges` is 0; None after reporting an error."""
    if not max_edges:
        return m
    try:
        if not m.topology()["boundary_edges"]:
            return m
        # Fans: the patch is only the skeleton's (one vertex per hole, the least change to the
        # surface it shrinks); the Repaired Copy, which the user keeps, gets refined patches.
        r, rep = sk.repair(m, weld=0.0, split_non_manifold=False, fill_holes=max_edges, orient=False, patch="fan")
    except sk.SliceKitError as e:
        op.report({"ERROR"}, f"SliceKit: {ob.name}: {_explain(e)}")
        return None
    if rep["welded"]:
        op.report({"WARNING"}, f"SliceKit: {ob.name}: {rep['welded']} vertices on open seams welded (on a copy; Merge by Distance does it on the mesh)")
    if rep["holes_filled"]:
        op.report(
            {"WARNING"},
            f"SliceKit: {ob.name} is open — computed with {rep['holes_filled']} hole(s) of at most {max_edges} edges "
            "closed (on a copy; the mesh is unchanged)",
        )
    elif rep["patch_fraction"] > 0:
        op.report({"WARNING"}, f"SliceKit: {ob.name}: holes not filled — the patches would be {rep['patch_fraction']:.0%} of the surface")
    r.input_vertices, r.copied_from = m.input_vertices, m.copied_from
    r.object_map = rep["vertex_of"][: m.input_vertices]
    return r


def _on_input(m, a):
    """A per-vertex array of the core's mesh `m` on the object's vertices (drops the copies
    a non-manifold split appended and the vertices inside hole patches; through the weld's map
    when open seams were welded)."""
    om = getattr(m, "object_map", None)
    return a[: m.input_vertices] if om is None else a[om]


def _to_split(m, a):
    """A per-vertex array of the object extended to the copies a non-manifold split appended."""
    return a if a is None or not m.copied_from.size else np.concatenate([a, a[m.copied_from]])


def _ids_to_input(m, out):
    """A progressive-mesh result whose orig_id refers to the object's vertices."""
    if m.copied_from.size:
        ids = out["orig_id"].astype(np.int64)
        n = m.input_vertices
        out["orig_id"] = np.where(ids < n, ids, m.copied_from[np.maximum(ids - n, 0)]).astype(out["orig_id"].dtype)
    return out


def _explain(e):
    """The core's message, with where to look in Blender for the two refusals users meet most."""
    msg = str(e)
    if "not manifold" in msg:
        return msg + " (Edit Mode: Select > Select All by Trait > Non Manifold shows them)"
    if "the mesh is open" in msg:
        return msg + (
            " (the skeleton's Fill Holes Up To closes loops up to that length; or Edit Mode: Select > Select All by "
            "Trait > Non Manifold, then Face > Fill)"
        )
    return msg


def _progress(context):
    wm = context.window_manager
    try:
        wm.progress_begin(0, 1000)
    except Exception:  # headless without a window
        return None, lambda: None

    def tick(f):
        try:
            wm.progress_update(int(f * 1000))
        except Exception:
            pass
        return True

    return tick, wm.progress_end


def _run_core(op, context, fn):
    """Runs `fn(progress)` with the window-manager progress bar; a core error
    is reported in the UI and gives None (the caller then cancels, having
    changed nothing)."""
    tick, end = _progress(context)
    try:
        return fn(tick)
    except sk.SliceKitError as e:
        op.report({"ERROR"}, f"SliceKit: {_explain(e)}")
        return None
    finally:
        end()


class _Job:
    """`work(tick)` on a worker thread. The core releases the GIL while it computes and
    calls `tick` (on that thread) with its progress; `tick` returns False once Esc was
    pressed, which makes the core stop promptly with SK_ERR_CANCELLED."""

    def __init__(self, work):
        import threading

        self.fraction, self.cancel = 0.0, False
        self.result = self.error = None
        self.thread = threading.Thread(target=self._run, args=(work,), daemon=True)
        self.thread.start()

    def _tick(self, fraction):
        self.fraction = fraction
        return not self.cancel

    def _run(self, work):
        try:
            self.result = work(self._tick)
        except Exception as e:  # reported on the main thread
            self.error = e


class _CoreOperator:
    """Operators whose core work can take long. A subclass implements `plan(context)`:
    validate and read everything it needs from bpy, then return `(work, apply)` — or None
    after reporting why not. `work(tick)` calls the core and must not touch bpy; `apply(result)`
    (given the current context) writes into the scene on the main thread and returns {"FINISHED"}.

    From scripts and `blender -b` (`execute`) the work runs in place with the progress bar.
    From the UI (`invoke`) it runs on a worker thread while a modal timer shows progress in the
    status bar and Esc cancels; the scene is changed only after the work succeeded, so a cancel
    or an error leaves it as it was."""

    def execute(self, context):
        plan = self.plan(context)
        if plan is None:
            return {"CANCELLED"}
        work, apply = plan
        result = _run_core(self, context, work)
        return {"CANCELLED"} if result is None else apply(result, context)

    def invoke(self, context, event):
        if bpy.app.background or context.window is None:
            return self.execute(context)
        plan = self.plan(context)
        if plan is None:
            return {"CANCELLED"}
        work, self._apply = plan
        wm = context.window_manager
        self._job = _Job(work)
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.progress_begin(0, 1000)
        _status(context, f"{self.bl_label}: working… (Esc to cancel)")
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        job = self._job
        if event.type == "ESC" and event.value == "PRESS":
            job.cancel = True
            _status(context, f"{self.bl_label}: cancelling…")
        if event.type != "TIMER":
            return {"RUNNING_MODAL"}  # the mesh must not change under the worker
        wm = context.window_manager
        wm.progress_update(int(1000 * min(max(job.fraction, 0.0), 1.0)))
        if job.thread.is_alive():
            return {"RUNNING_MODAL"}
        wm.event_timer_remove(self._timer)
        wm.progress_end()
        _status(context, None)
        if job.error is not None:
            cancelled = isinstance(job.error, sk.SliceKitError) and getattr(job.error, "code", None) == _SK_ERR_CANCELLED
            if cancelled or job.cancel:
                self.report({"WARNING"}, "SliceKit: cancelled, nothing changed")
                _LAST_MODAL["outcome"] = "cancelled"
            else:
                self.report({"ERROR"}, f"SliceKit: {_explain(job.error)}")
                _LAST_MODAL["outcome"] = "error"
            return {"CANCELLED"}
        _LAST_MODAL["outcome"] = "finished"
        return self._apply(job.result, context)


_SK_ERR_CANCELLED = 5
_LAST_MODAL = {"outcome": None}  # how the last modal run ended (for tests and diagnostics)


def _status(context, text):
    try:
        context.workspace.status_text_set(text)
    except Exception:  # no workspace (headless)
        pass


def _ramp(values):
    """Blue (low) → red (high) RGBA per value, robust to outliers (2–98 %)."""
    v = np.asarray(values, dtype=np.float64)
    lo, hi = np.percentile(v, [2, 98]) if v.size else (0.0, 1.0)
    t = np.clip((v - lo) / max(hi - lo, 1e-12), 0, 1)
    rgba = np.stack([t, 1 - np.abs(2 * t - 1), 1 - t, np.ones_like(t)], -1)
    return rgba.astype(np.float32).ravel()


def _palette(n):
    """`n` distinct RGBA colours (golden-ratio hues), one row each."""
    golden = (np.arange(n) * 0.61803398875) % 1.0
    return np.stack([0.3 + 0.7 * np.abs(np.sin(np.pi * (golden + j / 3))) for j in range(3)] + [np.ones_like(golden)], -1)


def _poly_loops(me):
    """``(loop_start, loop_total, loop_vertex)`` of a mesh's polygons and loops (int64)."""
    start = np.empty(len(me.polygons), dtype=np.int64)
    me.polygons.foreach_get("loop_start", start)
    total = np.empty(len(me.polygons), dtype=np.int64)
    me.polygons.foreach_get("loop_total", total)
    vert = np.empty(len(me.loops), dtype=np.int64)
    me.loops.foreach_get("vertex_index", vert)
    return start, total, vert


def _set_attr(me, name, kind, domain, values, key="value"):
    a = me.attributes.get(name)
    if a is not None and (a.data_type != kind or a.domain != domain):
        me.attributes.remove(a)
        a = None
    if a is None:
        a = me.attributes.new(name, kind, domain)
    a.data.foreach_set(key, values)
    return a


class SLICEKIT_AP_preferences(bpy.types.AddonPreferences):
    """Defaults the operators start from (a script that passes a value overrides them)."""

    bl_idname = __package__

    slices: bpy.props.IntProperty(name="MSP Slices", default=8, min=1, max=64, description="Slice planes per vertex (k)")
    show_slice: bpy.props.BoolProperty(
        name="Show Slice Preview", default=True, description="After MSP, show the minimum slice of the active vertex as a curve"
    )
    levels: bpy.props.IntProperty(name="Segment Levels", default=3, min=1, max=8)
    salience: bpy.props.FloatProperty(name="Skeleton Salience", default=2000.0, min=0.0)
    bone_fraction: bpy.props.FloatProperty(
        name="Bone Length (of object size)", default=0.04, min=0.001, max=1.0, description="Default bone length as a fraction of the object's size"
    )
    split_non_manifold: bpy.props.BoolProperty(
        name="Split Non-Manifold",
        default=True,
        description="Where sheets of a mesh touch at an edge or a vertex, compute on a copy with their own vertices there "
        "(results land on the object's vertices); off: such meshes are refused",
    )

    def draw(self, context):
        col = self.layout.column()
        for name in ("slices", "show_slice", "levels", "salience", "bone_fraction", "split_non_manifold"):
            col.prop(self, name)


def _prefs(context):
    addon = context.preferences.addons.get(__package__)
    return getattr(addon, "preferences", None)


def _apply_prefs(op, context, names):
    """Operator properties the caller left unset take the add-on preferences' values."""
    prefs = _prefs(context)
    if prefs is None:
        return
    for name in names:
        if not op.properties.is_property_set(name) and hasattr(prefs, name):
            setattr(op, name, getattr(prefs, name))


def _active_vertex(me):
    """The active vertex (selection history), else the first selected one, else None."""
    import bmesh

    bm = bmesh.new()
    try:
        bm.from_mesh(me)
        act = bm.select_history.active
        if isinstance(act, bmesh.types.BMVert):
            return act.index
    finally:
        bm.free()
    sel = np.empty(len(me.vertices), dtype=bool)
    me.vertices.foreach_get("select", sel)
    hit = np.flatnonzero(sel)
    return int(hit[0]) if hit.size else None


def _slice_curve(context, ob, m, vertex, normal):
    """The slice of `ob` through `vertex` with plane `normal` as a curve object
    `<ob>_msp_slice` (replacing the previous one); returns it and the slice length."""
    pts, is_open = sk.slice_polyline(m, vertex, normal)
    name = ob.name + "_msp_slice"
    old = bpy.data.objects.get(name)
    if old is not None and old.type == "CURVE":
        data = old.data
        bpy.data.objects.remove(old)
        if data.users == 0:
            bpy.data.curves.remove(data)
    cu = bpy.data.curves.new(name, "CURVE")
    cu.dimensions = "3D"
    size = float(np.linalg.norm(np.ptp(pts, axis=0))) if len(pts) else 1.0
    cu.bevel_depth = 0.01 * size
    sp = cu.splines.new("POLY")
    closed = pts if is_open or len(pts) < 2 else pts[:-1]  # the loop ends where it starts
    sp.points.add(len(closed) - 1)
    sp.points.foreach_set("co", np.c_[closed, np.ones(len(closed))].astype(np.float32).ravel())
    sp.use_cyclic_u = not is_open
    co = bpy.data.objects.new(name, cu)
    co.matrix_world = ob.matrix_world.copy()
    context.collection.objects.link(co)
    length = float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()) if len(pts) > 1 else 0.0
    return co, length


class SLICEKIT_OT_show_slice(bpy.types.Operator):
    """Show the minimum slice of the active (or first selected) vertex as a curve object"""

    bl_idname = "slicekit.show_slice"
    bl_label = "SliceKit: Show Minimum Slice"
    bl_options = {"REGISTER", "UNDO"}

    vertex: bpy.props.IntProperty(name="Vertex", default=-1, min=-1, description="Vertex index (-1: the active or first selected vertex)")

    def execute(self, context):
        ob = context.active_object
        if ob is not None and ob.mode == "EDIT":
            bpy.ops.object.mode_set(mode="OBJECT")
        got = _core_mesh(self, ob)
        if got is None:
            return {"CANCELLED"}
        m = got[0]
        v = self.vertex if self.vertex >= 0 else _active_vertex(ob.data)
        if v is None or v >= len(ob.data.vertices):
            self.report({"ERROR"}, "SliceKit: select a vertex (or give its index)")
            return {"CANCELLED"}
        a = ob.data.attributes.get("msp_slice_normal")
        if a is not None and a.domain == "POINT":
            nrm = np.empty(3 * len(ob.data.vertices), dtype=np.float32)
            a.data.foreach_get("vector", nrm)
            normal = nrm.reshape(-1, 3)[v].astype(np.float64)
        else:
            r = _run_core(self, context, lambda tick: sk.msp(m, progress=tick))
            if r is None:
                return {"CANCELLED"}
            normal = r["normals"][v]
        try:
            _, length = _slice_curve(context, ob, m, v, normal)
        except sk.SliceKitError as e:
            self.report({"ERROR"}, f"SliceKit: {_explain(e)}")
            return {"CANCELLED"}
        self.report({"INFO"}, f"SliceKit: minimum slice of vertex {v}, length {length:.4g}")
        return {"FINISHED"}


class SLICEKIT_OT_msp(_CoreOperator, bpy.types.Operator):
    """Minimum slice perimeter per vertex: point attributes msp, msp_deviation, msp_slice_normal and the colour msp_color"""

    bl_idname = "slicekit.msp"
    bl_label = "SliceKit: MSP"
    bl_options = {"REGISTER", "UNDO"}

    slices: bpy.props.IntProperty(name="Slices", default=8, min=1, max=64)
    refine: bpy.props.BoolProperty(name="Refine", default=False, description="Refined MSP (thesis Eq. 3.3–3.4), slower")
    refine_search: bpy.props.EnumProperty(
        name="Refine Search",
        items=(
            ("backtrack", "Backtrack", "The whole step towards the weighted normal, then halvings; the first that lowers the objective"),
            ("scan", "Scan", "Evenly spaced steps, the best taken: twice the slice walks, a 0.3-0.9 % lower objective"),
        ),
        default="backtrack",
        description="How the refinement searches along the arc to the weighted normal (used with Refine)",
    )
    show_slice: bpy.props.BoolProperty(
        name="Show Slice", default=True, description="Show the minimum slice of the active (or first selected) vertex as a curve"
    )

    def draw(self, context):
        col = self.layout.column()
        col.prop(self, "slices")
        col.prop(self, "refine")
        row = col.row()
        row.active = self.refine  # the search only matters with Refine
        row.prop(self, "refine_search")
        col.prop(self, "show_slice")

    def plan(self, context):
        _apply_prefs(self, context, ("slices", "show_slice"))
        got = _core_mesh(self, context.active_object)
        if got is None:
            return None
        m, _, _, _ = got
        # Read here: work() runs off the main thread (no bpy there).
        slices, refine, search = self.slices, self.refine, self.refine_search

        def work(tick):
            r = sk.msp(m, slices=slices, refine=refine, progress=tick, refine_search=search)
            return {k: _on_input(m, v) if k in ("msp", "deviation", "normals", "centroids", "open") else v for k, v in r.items()}

        def apply(r, context):  # the context of the call that applies
            me = context.active_object.data
            _set_attr(me, "msp", "FLOAT", "POINT", r["msp"].astype(np.float32))
            _set_attr(me, "msp_deviation", "FLOAT", "POINT", r["deviation"].astype(np.float32))
            _set_attr(me, "msp_slice_normal", "FLOAT_VECTOR", "POINT", r["normals"].astype(np.float32).ravel(), key="vector")
            ca = me.color_attributes.get("msp_color") or me.color_attributes.new("msp_color", "FLOAT_COLOR", "POINT")
            ca.data.foreach_set("color", _ramp(r["msp"]))
            me.color_attributes.active_color = ca
            me.update()
            ob = context.active_object
            v = _active_vertex(me) if self.show_slice else None
            if v is not None:
                _slice_curve(context, ob, m, v, r["normals"][v])
                context.view_layer.objects.active = ob
            self.report({"INFO"}, f"SliceKit: MSP of {len(r['msp'])} vertices")
            return {"FINISHED"}

        return work, apply


class SLICEKIT_OT_segment(_CoreOperator, bpy.types.Operator):
    """Hierarchical part segmentation: face attributes segment (finest), segment_level_<n>, segment_<k> (face maps on 3.x), face sets"""

    bl_idname = "slicekit.segment"
    bl_label = "SliceKit: Segment"
    bl_options = {"REGISTER", "UNDO"}

    levels: bpy.props.IntProperty(name="Levels", default=3, min=1, max=8)
    body_and_limbs: bpy.props.BoolProperty(
        name="Body and Limbs",
        default=True,
        description="Level 1 = the body (the bulkiest part) and one part per limb, with all its pieces (a leg bent at the knee stays one part)",
    )
    coarse_step: bpy.props.FloatProperty(
        name="Coarse Step",
        default=0.25,
        min=0.0,
        max=0.95,
        description="Level 1 = the finest parts merged where their mean thickness differs by less than this fraction (tips kept); 0 = level 1 as split top-down",
    )
    level1_area_fraction: bpy.props.FloatProperty(
        name="Level 1 Area Fraction",
        default=0.35,
        min=0.0,
        max=0.95,
        description="Level 1's boundaries found with this larger area fraction and 0.05 above it (weak necks of bent poses); 0 = with Area Fraction",
    )
    slice_closing: bpy.props.BoolProperty(
        name="Slice Closing",
        default=True,
        description="Close a region of strong MSP change that separates nothing along the minimum slice of its thinnest vertex",
    )
    area_fraction: bpy.props.FloatProperty(
        name="Area Fraction", default=0.25, min=0.01, max=0.99, description="Fraction of the area above the MSP-gradient threshold (more: more boundaries)"
    )
    refined_msp: bpy.props.BoolProperty(
        name="Refined MSP", default=False, description="Segment the refined MSP (Eq. 3.3-3.4): part counts nearer a human's, about 1.5x the time"
    )
    materials: bpy.props.BoolProperty(
        name="Preview Materials", default=False, description="Replace the mesh's materials by one per segment (in its colour)"
    )

    def plan(self, context):
        _apply_prefs(self, context, ("levels",))
        got = _core_mesh(self, context.active_object)
        if got is None:
            return None
        m, _, _, poly = got
        # Read here: work() runs off the main thread (no bpy there).
        levels = self.levels
        options = dict(
            core_and_limbs=self.body_and_limbs,
            coarse_step=self.coarse_step,
            coarse_area_fraction=self.level1_area_fraction,
            slice_closing=self.slice_closing,
            area_fraction=self.area_fraction,
            refined_msp=self.refined_msp,
        )

        def work(tick):
            return sk.segment(m, levels=levels, progress=tick, **options)

        def apply(seg, context):  # the context of the call that applies
            ob = context.active_object
            me = ob.data
            npoly = len(me.polygons)
            # A polygon takes its (last) triangle's label; zero-area triangles the
            # library dropped keep 0 (face_origin maps its triangles to ours).
            poly_of = poly[m.face_origin()]
            for k, labels in enumerate(seg["levels"]):
                per_face = np.zeros(npoly, dtype=np.int32)
                per_face[poly_of] = labels.astype(np.int32)
                _set_attr(me, f"segment_level_{k + 1}", "INT", "FACE", per_face)
            _set_attr(me, "segment", "INT", "FACE", per_face)
            n_seg = int(per_face.max()) + 1
            # Sculpt face sets (values ≥ 1).
            _set_attr(me, ".sculpt_face_set", "INT", "FACE", per_face + 1)
            if hasattr(ob, "face_maps"):  # Blender 3.x: real face maps segment_<k>
                for fm in [f for f in ob.face_maps if f.name.startswith("segment_")]:
                    ob.face_maps.remove(fm)
                for k in range(n_seg):
                    fm = ob.face_maps.new(name=f"segment_{k}")
                    fm.add(np.nonzero(per_face == k)[0].tolist())
            else:  # 4.0+: one BOOLEAN face attribute per segment (Select ▸ By Attribute)
                for a in [a.name for a in me.attributes if a.name.startswith("segment_") and not a.name.startswith("segment_level_") and a.name != "segment_color"]:
                    me.attributes.remove(me.attributes[a])
                for k in range(n_seg):
                    _set_attr(me, f"segment_{k}", "BOOLEAN", "FACE", per_face == k)
            # A colour per segment (face corners), shown by the viewport's Attribute colouring.
            pal = _palette(n_seg)
            loop_poly = np.repeat(np.arange(npoly), _poly_loops(me)[1])
            ca = me.color_attributes.get("segment_color") or me.color_attributes.new("segment_color", "FLOAT_COLOR", "CORNER")
            ca.data.foreach_set("color", pal[per_face[loop_poly]].astype(np.float32).ravel())
            if self.materials:
                me.materials.clear()
                for k in range(n_seg):
                    name = f"SliceKit segment {k}"
                    mat = bpy.data.materials.get(name) or bpy.data.materials.new(name)
                    mat.diffuse_color = tuple(float(c) for c in pal[k])
                    me.materials.append(mat)
                me.polygons.foreach_set("material_index", per_face.astype(np.int32))
            me.update()
            self.report({"INFO"}, f"SliceKit: {int(per_face.max()) + 1} segments")
            return {"FINISHED"}

        return work, apply


class SLICEKIT_OT_skeleton(_CoreOperator, bpy.types.Operator):
    """Curve skeleton as an armature: each branch a chain of bones of about the bone length, optionally skinning the mesh"""

    bl_idname = "slicekit.skeleton"
    bl_label = "SliceKit: Skeleton → Armature"
    bl_options = {"REGISTER", "UNDO"}

    salience: bpy.props.FloatProperty(name="Salience", default=2000.0, min=0.0, description="Branch removal threshold (Eq. 5.6); 0 keeps every node")
    tips: bpy.props.IntProperty(
        name="Tips",
        default=0,
        min=0,
        soft_max=32,
        description="Keep this many branch tips instead of using the salience: the least salient branches go first, and thin parts (ears, horns) rank before thick legs; 0 = by salience",
    )
    parts: bpy.props.BoolProperty(
        name="One Branch per Limb",
        default=False,
        description="Segment the mesh (body + limbs, as Segment's level 1) and keep each limb's most salient branch instead of using the salience or a tip count: "
        "the same bones in every pose of a character; about 1.5× the time",
    )
    bone_length: bpy.props.FloatProperty(
        name="Bone Length", default=0.0, min=0.0, description="Target bone length (0: the preferences' fraction of the object's size, 4 %); junctions and tips always end a bone"
    )
    bone_per_edge: bpy.props.BoolProperty(name="Bone per Edge", default=False, description="One bone per skeleton edge (the raw skeleton)")
    skin: bpy.props.BoolProperty(name="Skin", default=True, description="Vertex groups from the skeleton-to-surface map and an Armature modifier")
    blend: bpy.props.FloatProperty(
        name="Joint Blend", default=0.25, min=0.0, max=0.5, description="Weights blend across each joint over this fraction of the bone length (0: rigid)"
    )
    edge_mesh: bpy.props.BoolProperty(name="Edge Mesh", default=False, description="Also add the raw skeleton as a mesh of vertices and edges")
    mirror_align: bpy.props.BoolProperty(
        name="Align to Mirror Plane",
        default=True,
        description="When the mesh has a mirror plane and mirrored limbs are found, place the armature so that its own X = 0 is that plane "
        "(its Z the mesh's up) and turn on its X-Axis Mirror: Blender's mirror editing, Symmetrize and Paste Flipped then pair the .L / .R bones "
        "whichever way the mesh was modelled (the bones stay where they are in the scene)",
    )
    retrace: bpy.props.BoolProperty(
        name="Retrace", default=False, description="Retrace the skeleton's chains along the surface and smooth them: clean curves instead of zigzagging chords (same branches)"
    )
    chord: bpy.props.FloatProperty(
        name="Chord Deferral",
        default=1.0,
        min=0.0,
        soft_max=4.0,
        description="A swap whose new edge is longer than this many times its ends' ball radii waits and a free triangle is collapsed first, so limbs become chains; 0 = the thesis's swap order only",
    )
    node_fraction: bpy.props.FloatProperty(
        name="Dense Nodes",
        default=0.25,
        min=0.01,
        max=1.0,
        description="Fraction of the pruned nodes along each kept edge put back on it (0.25: a skeleton node for about four surface vertices)",
    )
    merge_junctions: bpy.props.FloatProperty(
        name="Merge Junctions",
        default=0.2,
        min=0.0,
        max=10.0,
        soft_max=1.0,
        description="Junctions closer than this many ball radii along the skeleton become one joint (no bone of almost no length between them); 0 = never",
    )
    fill_holes: bpy.props.IntProperty(
        name="Fill Holes Up To",
        default=64,
        min=0,
        soft_max=1000,
        description="The skeleton needs a closed mesh: an open one is computed with its open seams welded and its boundary "
        "loops of at most this many edges closed (on a copy: the object is unchanged); 0 = open meshes are refused",
    )

    def plan(self, context):
        _apply_prefs(self, context, ("salience",))
        prefs = _prefs(context)
        fraction = prefs.bone_fraction if prefs is not None else 0.04
        ob = context.active_object
        got = _core_mesh(self, ob)
        if got is None:
            return None
        m, co, tris, _ = got
        m = _filled(self, ob, m, self.fill_holes)
        if m is None:
            return None
        # Read here: work() runs off the main thread (no bpy there).
        salience, retrace, chord, dense = self.salience, self.retrace, self.chord, self.node_fraction
        merge, tips, parts = self.merge_junctions, self.tips, self.parts

        def work(tick):
            s = sk.skeleton(
                m,
                salience=salience,
                progress=tick,
                retrace=retrace,
                chord=chord,
                node_fraction=dense,
                merge_junctions=merge,
                tips=tips,
                parts=parts,
            )
            s["vertex_to_node"] = _on_input(m, s["vertex_to_node"])
            return s

        def apply(s, context):  # the context of the call that applies
            pos, edges, radius = s["positions"], s["edges"], s["radius"]
            k = len(pos)
            adj = [[] for _ in range(k)]
            for a, b in edges:
                adj[int(a)].append(int(b))
                adj[int(b)].append(int(a))
            # Root the tree at the thickest node; bones point away from it. An armature is a
            # tree: of a cycle (genus > 0) one edge stays without a bone.
            root = int(np.argmax(radius)) if k else 0
            parent = [-1] * k
            order, seen = [root], {root}
            for v in order:
                for w in adj[v]:
                    if w not in seen:
                        seen.add(w)
                        parent[w] = v
                        order.append(w)
            # Key nodes end bones: junctions, tips, and every `length` along a chain.
            length = 0.0 if self.bone_per_edge else (self.bone_length or float(np.linalg.norm(co.max(0) - co.min(0))) * fraction)
            is_key, acc, head = [False] * k, [0.0] * k, [-1] * k
            is_key[root] = True
            for v in order[1:]:
                p = parent[v]
                d = float(np.linalg.norm(pos[v] - pos[p]))
                acc[v] = d if is_key[p] else acc[p] + d
                head[v] = p if is_key[p] else head[p]
                # A tree leaf of degree 2 (where a cycle of a genus > 0 skeleton closes) ends a bone too.
                leaf = not any(parent[w] == v for w in adj[v])
                is_key[v] = length == 0.0 or len(adj[v]) != 2 or acc[v] >= length or leaf
            plane = _mirror_plane(co, tris)
            sides = _mirror_sides(co, pos, adj, s["branches"], plane)
            # The armature's frame in the mesh's space: its X = 0 on the mirror plane, or the
            # mesh's own frame. Bones are placed in it (`local`); the scene sees the same bones.
            frame = _mirror_frame(plane, ob.matrix_world) if self.mirror_align and sides else None
            rot, origin = (np.eye(3), np.zeros(3)) if frame is None else frame
            local = (np.asarray(pos, dtype=float).reshape(-1, 3) - origin) @ rot
            arm = bpy.data.armatures.new(ob.name + "_skeleton")
            arm_ob = bpy.data.objects.new(ob.name + "_skeleton", arm)
            to_mesh = np.eye(4)
            to_mesh[:3, :3], to_mesh[:3, 3] = rot, origin
            arm_ob.matrix_world = ob.matrix_world @ Matrix(to_mesh.tolist())
            context.collection.objects.link(arm_ob)
            prev_active = context.view_layer.objects.active
            context.view_layer.objects.active = arm_ob
            bpy.ops.object.mode_set(mode="EDIT")
            bone_at = {}  # key node -> name of the bone ending there
            names = _bone_names(order, is_key, head, adj, s["branches"], sides)
            # One parentless bone, `root`, at the thickest node (moved onto the mirror plane when
            # the armature is aligned to it), pointing up the armature's Z: the chains that start
            # there hang from it, so moving it moves the whole rig (it deforms nothing itself).
            top = arm.edit_bones.new("root")
            at = local[root].copy() if k else np.zeros(3)
            if frame is not None:  # a centre bone: on the mirror plane
                at[0] = 0.0
            top.head = tuple(at)
            up = float(length) if length > 0 else 2.0 * float(radius[root]) if k else 1.0
            top.tail = (top.head[0], top.head[1], top.head[2] + max(up, 1e-4))
            top.use_deform = False
            for v in order[1:]:
                if not is_key[v]:
                    continue
                h = head[v]
                eb = arm.edit_bones.new(names[v])
                eb.head = tuple(local[h])
                eb.tail = tuple(local[v])
                # Envelopes from the nodes' radii (MSP / 2π), for Blender's own envelope skinning
                # (Parent ▸ With Envelope Weights) and the Envelope display.
                eb.head_radius, eb.tail_radius = float(radius[h]), float(radius[v])
                eb.envelope_distance = 0.5 * max(float(radius[h]), float(radius[v]))
                if eb.length < 1e-9:
                    eb.tail = (local[v][0], local[v][1], local[v][2] + 1e-4)
                # Mirrored limbs coloured by side (Blender 4.0+ bone colours).
                side = _side(eb.name)
                if side and hasattr(eb, "color"):
                    eb.color.palette = _SIDE_PALETTE[side]
                if h in bone_at:
                    eb.parent = arm.edit_bones[bone_at[h]]
                    eb.use_connect = True
                else:
                    eb.parent = top
                bone_at[v] = eb.name
            bpy.ops.object.mode_set(mode="OBJECT")
            _surface_map(ob.data, s["vertex_to_node"], s["node_branch"], len(s["branches"]))
            # Only now: with X-Axis Mirror on, placing a .L bone would move its .R twin onto
            # its mirror image.
            arm.use_mirror_x = frame is not None
            _side_groups(arm_ob)
            if self.skin and bone_at:
                _skin(ob, arm_ob, s["vertex_to_node"], order, parent, adj, is_key, acc, head, bone_at, self.blend)
            if self.edge_mesh:
                _edge_mesh_object(context, ob, pos, edges)
            context.view_layer.objects.active = prev_active
            n_pairs = len(sides) // 2
            pairs = f", {n_pairs} mirrored limb pair{'s' if n_pairs != 1 else ''} (.L / .R)" if sides else ""
            if frame is not None:
                pairs += ", the armature's X = 0 on the mirror plane (X-Axis Mirror on)"
            self.report({"INFO"}, f"SliceKit: {len(bone_at)} bones, {len(s['branches'])} branches{pairs}")
            return {"FINISHED"}

        return work, apply


def _surface_map(me, v2n, node_branch, n_branches):
    """The skeleton-to-surface map on the mesh: point attributes ``skeleton_node`` (the node
    each vertex maps to) and ``skeleton_branch`` (that node's branch, `node_branch` of the
    package's skeleton: the index of its chain in the branch list, -1 at a junction), and the
    colour attribute ``skeleton_branch_color``, a colour per branch and grey at the junctions,
    on the face corners: each face in the colour most of its corners' vertices have, so the
    regions show with sharp borders (the viewport's Attribute colouring)."""
    v2n = np.asarray(v2n, dtype=np.int64)
    per_vertex = np.asarray(node_branch, dtype=np.int32)[v2n]
    _set_attr(me, "skeleton_node", "INT", "POINT", v2n.astype(np.int32))
    _set_attr(me, "skeleton_branch", "INT", "POINT", per_vertex)
    pal = np.vstack([_palette(max(n_branches, 1)), [[0.5, 0.5, 0.5, 1.0]]])
    _, sizes, loop_vert = _poly_loops(me)
    poly = np.repeat(np.arange(len(sizes)), sizes)
    # Per face, the label most of its corners have (the lowest such on a tie): count the
    # (face, label) pairs, then take each face's first pair by most corners, lowest label.
    n_labels = n_branches + 1
    pairs, count = np.unique(poly * n_labels + per_vertex[loop_vert] + 1, return_counts=True)
    face, label = pairs // n_labels, pairs % n_labels - 1
    order = np.lexsort((label, -count, face))
    first = order[np.r_[True, face[order][1:] != face[order][:-1]]]
    best = np.empty(len(sizes), dtype=np.int64)
    best[face[first]] = label[first]
    prev = me.color_attributes.get("skeleton_branch_color")
    if prev is not None:  # a point-domain one from an older version, or the last run's
        me.color_attributes.remove(prev)
    ca = me.color_attributes.new("skeleton_branch_color", "FLOAT_COLOR", "CORNER")
    ca.data.foreach_set("color", pal[best[poly]].astype(np.float32).ravel())
    me.update()


# A mirrored limb's colour: .L blue, .R red (Blender's theme colour sets).
_SIDE_PALETTE = {".L": "THEME04", ".R": "THEME01"}


def _side(name):
    """``".L"`` / ``".R"`` for a mirrored limb's bone (`_bone_names`), else None."""
    return next((side for side in _SIDE_PALETTE if side in name), None)


def _side_groups(arm_ob):
    """Blender 3.x (no bone colours): the mirrored limbs' pose bones in the bone groups "Left"
    and "Right", in the colours 4.0+ gives them."""
    pose = arm_ob.pose
    if pose is None or not hasattr(pose, "bone_groups"):
        return
    groups = {}
    for pb in pose.bones:
        side = _side(pb.name)
        if side is None:
            continue
        if side not in groups:
            groups[side] = pose.bone_groups.new(name="Left" if side == ".L" else "Right")
            groups[side].color_set = _SIDE_PALETTE[side]
        pb.bone_group = groups[side]


def _tip(branch, adj):
    """The tip (degree-1 end) of a junction-to-tip branch, else None."""
    return next((int(x) for x in (branch[0], branch[-1]) if len(adj[int(x)]) == 1), None) if len(branch) else None


def _mirror_plane(co, tris):
    """The shape's mirror plane, if it has one (a character modelled in its rest pose):
    ``(point, unit normal)`` of the principal plane through the centroid whose reflection
    maps a sample of the vertices within two mean edge lengths, on average, of the nearest
    vertex — the best of the three — or None; snapped to the axis plane (through the origin
    or the centroid) within 3° of it when that fits within 10 % as well. The normal's
    largest component is positive."""
    from mathutils import kdtree

    if len(co) < 8 or len(tris) == 0:
        return None
    c = co.mean(0)
    x = co - c
    _, _, axes = np.linalg.svd(x[:: max(1, len(x) // 20000)], full_matrices=False)
    e = co[tris[:, [1, 2, 0]]] - co[tris]
    edge = float(np.linalg.norm(e, axis=2).mean())
    # At most 200 k vertices in the tree (every stride-th: their spacing grows as √stride).
    stride = max(1, -(-len(co) // 200_000))
    kept = co[::stride]
    tree = kdtree.KDTree(len(kept))
    for i, q in enumerate(kept):
        tree.insert(q, i)
    tree.balance()
    sample = co[:: max(1, len(co) // 2000)]

    def mismatch(p, n):
        mirrored = sample - 2.0 * np.outer((sample - p) @ n, n)
        return float(np.mean([tree.find(q)[2] for q in mirrored]))

    best = None
    for n in axes:
        d = mismatch(c, n)
        if d < 2.0 * edge * np.sqrt(stride) and (best is None or d < best[0]):
            best = (d, c, n)
    if best is None:
        return None
    d, p, n = best
    n = n if n[np.argmax(np.abs(n))] > 0 else -n
    # A mesh modelled about an axis plane (X = 0, say) keeps it exactly, when it fits as
    # well: within 3° of the found normal, through the origin or the centroid.
    axis = np.eye(3)[int(np.argmax(np.abs(n)))]
    if n @ axis > np.cos(np.radians(3.0)):
        snapped = [(mismatch(q, axis), q, axis) for q in (np.zeros(3), (c @ axis) * axis)]
        fit = min(snapped, key=lambda t: t[0])
        if fit[0] <= 1.1 * d:
            return fit[1], fit[2]
    return p, n


def _mirror_frame(plane, world):
    """The armature's frame for a mirror plane ``(point, unit normal)`` (`_mirror_plane`), in
    the mesh's space: ``(rotation, origin)``, the rotation's columns the frame's X, Y and Z.
    X is the plane's normal (so the ``.L`` side is +X, as Blender names sides), Z the mesh's
    up (its Z, or its Y when the plane is nearly horizontal — a Y-up import) made
    perpendicular to X, the origin the mesh's origin projected onto the plane (a mesh
    modelled about X = 0 keeps its frame). None when the object is scaled unevenly (a
    rotated frame would shear the armature)."""
    scale = np.asarray(world.to_scale(), dtype=float)
    if plane is None or np.ptp(np.abs(scale)) > 1e-6 * np.abs(scale).max():
        return None
    c, n = (np.asarray(v, dtype=float) for v in plane)
    up = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.7 else np.array([0.0, 1.0, 0.0])
    z = up - (up @ n) * n
    z /= np.linalg.norm(z)
    return np.column_stack([n, np.cross(z, n), z]), (c @ n) * n


def _mirror_sides(co, pos, adj, branches, plane):
    """The junction-to-tip branches whose tips mirror each other across the shape's mirror
    plane (`_mirror_plane`): ``{branch: (".L" or ".R", its twin)}`` — two tips on opposite
    sides, each the other's nearest mirror image, the mismatch less than their distance
    across the plane and than a quarter of the bounding-box diagonal, both more than 1 % of
    it off the plane (a head or a tail on the plane stays unpaired); ``.L`` on the side the
    plane's normal points to (Blender's left for a character facing −Y along a normal +X).
    {} when the shape has no mirror plane (`plane` None)."""
    if plane is None:
        return {}
    c, n = plane
    tol = 0.25 * float(np.linalg.norm(co.max(0) - co.min(0)))
    tips = {i: np.asarray(pos[t], dtype=float) for i, b in enumerate(branches) if (t := _tip(b, adj)) is not None}
    side = {i: float((t - c) @ n) for i, t in tips.items()}
    near = {}
    for i, t in tips.items():
        m = t - 2.0 * side[i] * n
        near[i] = min(((float(np.linalg.norm(tips[j] - m)), j) for j in tips if j != i), default=(np.inf, None))
    out = {}
    for i, (d, j) in near.items():
        if j is None or near[j][1] != i or side[i] * side[j] >= 0:
            continue
        if d < min(tol, abs(side[i]) + abs(side[j])) and min(abs(side[i]), abs(side[j])) > 0.04 * tol:
            out[i] = (".L" if side[i] > 0 else ".R", j)
    return out


def _bone_names(order, is_key, head, adj, branches, sides=None):
    """The name of the bone ending at each key node other than the root, after the branch
    (the core's junction-to-tip or junction-to-junction chain) it lies on: ``limb03``,
    ``limb03.001``, ``limb03.002``, … outwards from the root along a junction-to-tip chain,
    ``trunk01``, … along a junction-to-junction one (Rigify's ``spine``, ``spine.001`` style).
    Branches are numbered in the order the armature reaches them from its root (the
    thickest node), limbs and trunks apart. Mirrored limbs (`sides`, `_mirror_sides`) share
    a number and carry ``.L`` / ``.R`` (``limb02.L``, ``limb02.L.001``, …), so that Blender's
    X-mirror posing and Paste Flipped pair them. A bone on no branch keeps its node ids,
    ``bone_<head>_<tail>``."""
    sides = sides or {}
    members = [set(int(x) for x in b) for b in branches]
    tip_chain = [_tip(b, adj) is not None for b in branches]
    interior = {}
    for i, b in enumerate(branches):
        for x in b[1:-1]:
            interior[int(x)] = i
    number, count, seq, names = {}, {"limb": 0, "trunk": 0}, {}, {}
    for v in order[1:]:
        if not is_key[v]:
            continue
        h = head[v]
        i = interior.get(v, interior.get(h))
        if i is None:
            i = next((j for j, m in enumerate(members) if v in m and h in m), None)
        if i is None:
            names[v] = f"bone_{h}_{v}"
            continue
        if i not in number:
            kind = "limb" if tip_chain[i] else "trunk"
            suffix, twin = sides.get(i, ("", None))
            if twin in number:
                number[i] = number[twin][:-2] + suffix
            else:
                count[kind] += 1
                number[i] = f"{kind}{count[kind]:02d}{suffix}"
        k = seq.get(i, 0)
        seq[i] = k + 1
        names[v] = number[i] if k == 0 else f"{number[i]}.{k:03d}"
    return names


def _bone_weights(order, parent, adj, is_key, acc, head, bone_at, blend):
    """Per skeleton node, {bone: weight}: the node's own bone, blended across each joint
    with the neighbouring bone (the parent bone near a bone's head, the single child bone
    near its tail) over `blend` × the bone's length, 0.5 / 0.5 at the joint node itself."""
    k = len(parent)
    own = [None] * k  # the bone a node lies on: its own chain's, ending at the next key below
    for v in reversed(order):
        if is_key[v] and v in bone_at:
            own[v] = bone_at[v]
        else:
            below = [w for w in adj[v] if parent[w] == v]
            own[v] = next((own[w] for w in below if own[w]), None)
    tail_of = {b: v for v, b in bone_at.items()}
    head_of = {b: head[v] for v, b in bone_at.items()}
    length = {b: max(acc[v], 1e-12) for v, b in bone_at.items()}
    children = {}
    for v, b in bone_at.items():
        children.setdefault(head[v], []).append(b)
    weights = []
    for v in range(k):
        b = own[v]
        if b is None:
            weights.append({})
            continue
        w = {b: 1.0}
        if blend > 0:
            L = length[b]
            along = L if v == tail_of[b] else (0.0 if v == head_of[b] else acc[v])
            up = bone_at.get(head_of[b])  # the parent bone, ending where b starts
            if up is not None and along < blend * L:
                t = 0.5 * (1.0 - along / (blend * L))
                w[up] = w.get(up, 0.0) + t
                w[b] -= t
            down = children.get(tail_of[b], [])
            if len(down) == 1 and L - along < blend * L:
                t = 0.5 * (1.0 - (L - along) / (blend * L))
                w[down[0]] = w.get(down[0], 0.0) + t
                w[b] -= t
        weights.append(w)
    return weights


def _skin(ob, arm_ob, v2n, order, parent, adj, is_key, acc, head, bone_at, blend):
    """One vertex group per bone, weights from the skeleton-to-surface map smoothed across
    joints (`_bone_weights`), and an Armature modifier."""
    node_w = _bone_weights(order, parent, adj, is_key, acc, head, bone_at, blend)
    per_bone = {}
    for node in np.unique(v2n):
        verts = np.nonzero(v2n == node)[0]
        for bone, w in node_w[int(node)].items():
            if w > 1e-3:
                q = round(w * 64) / 64  # VertexGroup.add takes one weight per call: bucket them
                per_bone.setdefault(bone, {}).setdefault(q, []).append(verts)
    for bone, buckets in per_bone.items():
        vg = ob.vertex_groups.get(bone) or ob.vertex_groups.new(name=bone)
        for q, parts in buckets.items():
            vg.add(np.concatenate(parts).tolist(), float(q), "REPLACE")
    mod = ob.modifiers.new("SliceKit skeleton", "ARMATURE")
    mod.object = arm_ob
    # Parent the mesh to the armature, keeping where it is.
    world = ob.matrix_world.copy()
    ob.parent = arm_ob
    ob.matrix_parent_inverse = arm_ob.matrix_world.inverted()
    ob.matrix_world = world


def _edge_mesh_object(context, ob, pos, edges):
    """The raw skeleton as a mesh of vertices and edges (no faces)."""
    me = bpy.data.meshes.new(ob.name + "_skeleton_edges")
    me.from_pydata([tuple(p) for p in pos], [tuple(map(int, e)) for e in edges], [])
    me.update()
    eo = bpy.data.objects.new(ob.name + "_skeleton_edges", me)
    eo.matrix_world = ob.matrix_world.copy()
    context.collection.objects.link(eo)
    return eo


_PM_CACHE = {}


def _pm_key(ob, metric, uvs):
    """Identifies `ob`'s current geometry (and UVs) for the progressive-mesh cache."""
    co = np.empty(3 * len(ob.data.vertices))
    ob.data.vertices.foreach_get("co", co)
    uv_hash = None if uvs is None else hash(np.ascontiguousarray(uvs).tobytes())
    return (ob.name, metric, len(ob.data.vertices), len(ob.data.polygons), hash(co.tobytes()), uv_hash)


def _cached_pm(key, m, metric, uvs, progress):
    """The progressive mesh for `key` (built once per geometry and metric; no bpy access,
    so it may run off the main thread)."""
    pm = _PM_CACHE.get(key)
    if pm is None:
        _PM_CACHE.clear()
        pm = sk.ProgressiveMesh(m, progress=progress, uvs=uvs, metric=metric)
        _PM_CACHE[key] = pm
    return pm


def _corner_match(co, tris, r):
    """Which corner of its object triangle each corner of the core mesh `r`'s faces is, by
    position (the repairs move no vertex): ``(own, j)`` — the faces that come from the object
    with all three corners found, and for each the object triangle's corner index per corner."""
    faces = r.faces.astype(np.int64)
    origin = r.face_origin().astype(np.int64)
    own = np.flatnonzero(origin < len(tris))
    p_out = r.vertices[faces[own]]
    p_in = co[tris[origin[own]].astype(np.int64)]
    same = (p_out[:, :, None, :] == p_in[:, None, :, :]).all(-1)
    found = same.any(-1).all(-1)
    return own[found], same.argmax(-1)[found]


def _loop_uvs(me):
    """The active UV map per loop (n_loops x 2), or None."""
    uvl = me.uv_layers.active
    if uvl is None:
        return None
    uv = np.empty(2 * len(me.loops))
    uvl.data.foreach_get("uv", uv)
    return uv.reshape(-1, 2)


def _corner_uvs(ob, uv, r, match, src):
    """UVs `uv` (per loop of `ob`, `_loop_uvs`) for every corner of the core mesh `r` made from
    `ob`'s loop triangles: a face from the object keeps its corners' own UVs — seams stay —
    through `match` (`_corner_match`); a face of a hole's patch takes its vertices' averaged
    UVs through `src` (output vertex → object vertex). None when `uv` is None."""
    me = ob.data
    if uv is None:
        return None
    loops = np.empty(3 * len(me.loop_triangles), dtype=np.int64)
    me.loop_triangles.foreach_get("loops", loops)
    tri_uv = uv[loops.reshape(-1, 3)]
    out = _vertex_uvs(me, uv)[src[r.faces.astype(np.int64)]]
    own, j = match
    origin = r.face_origin().astype(np.int64)
    out[own] = tri_uv[origin[own][:, None], j]
    return out


def _polygons(ob, tris, poly, r, match, uv, corner_uvs):
    """The core mesh `r`'s triangles regrouped into `ob`'s polygons where a polygon came through
    whole — all its triangles kept, turned alike, its vertices mapped to one output vertex each —
    so quads and n-gons stay; the rest (patches, polygons split by a repair) stay triangles.
    `uv`: the object's UVs per loop, `corner_uvs` the core mesh's per corner (both or neither).
    Returns (loop vertex ids, loops per polygon, UV per loop or None)."""
    me = ob.data
    faces = r.faces.astype(np.int64)
    origin = r.face_origin().astype(np.int64)
    own, j = match
    # Turned: the object triangle's corners in the other cyclic order.
    turned = ((j[:, 1] - j[:, 0]) % 3) == 2
    by_poly = {}
    for f, jj, t in zip(own, j, turned):
        by_poly.setdefault(int(poly[origin[f]]), []).append((f, jj, t))
    n_tri = np.bincount(poly, minlength=len(me.polygons))
    loop_start, loop_total, loop_vert = _poly_loops(me)
    merged = np.zeros(len(faces), dtype=bool)
    verts, totals, uvs = [], [], []
    for p, tri_list in by_poly.items():
        if n_tri[p] < 2 or len(tri_list) != n_tri[p] or len({t for _, _, t in tri_list}) != 1:
            continue
        to_out = {}
        ok = True
        for f, jj, _ in tri_list:
            for k in range(3):
                v_in = int(tris[origin[f]][jj[k]])
                if to_out.setdefault(v_in, int(faces[f][k])) != faces[f][k]:
                    ok = False
        loops = np.arange(loop_start[p], loop_start[p] + loop_total[p])
        if not ok or any(int(loop_vert[lp]) not in to_out for lp in loops):
            continue
        if tri_list[0][2]:
            loops = loops[::-1]
        verts.extend(to_out[int(loop_vert[lp])] for lp in loops)
        totals.append(len(loops))
        if uv is not None:
            uvs.append(uv[loops])
        merged[[f for f, _, _ in tri_list]] = True
    rest = np.flatnonzero(~merged)
    verts.extend(faces[rest].ravel().tolist())
    totals.extend([3] * len(rest))
    if uv is not None:
        uvs.append(corner_uvs[rest].reshape(-1, 2))
    return (
        np.asarray(verts, dtype=np.int64),
        np.asarray(totals, dtype=np.int64),
        np.concatenate(uvs) if uv is not None else None,
    )


def _vertex_uvs(me, uv=None):
    """Per-vertex UVs (corner UVs averaged) of the active UV map (or of `uv`, its per-loop UVs
    read already), or None."""
    if uv is None:
        uv = _loop_uvs(me)
    if uv is None:
        return None
    n = len(me.loops)
    vi = np.empty(n, dtype=np.int64)
    me.loops.foreach_get("vertex_index", vi)
    acc = np.zeros((len(me.vertices), 2))
    cnt = np.zeros(len(me.vertices))
    np.add.at(acc, vi, uv)
    np.add.at(cnt, vi, 1)
    return acc / np.maximum(cnt, 1)[:, None]


def _group_weights(ob, name):
    vg = ob.vertex_groups.get(name)
    if vg is None:
        return None
    w = np.zeros(len(ob.data.vertices))
    gi = vg.index
    for v in ob.data.vertices:  # no bulk read for vertex groups
        for g in v.groups:
            if g.group == gi:
                w[v.index] = g.weight
    return w


def _new_object(context, ob, out, suffix):
    """A new object beside `ob` from `out`: ``vertices``, ``faces`` (triangles) or ``polygons``
    (loop vertex ids, loops per polygon), ``orig_id`` (each vertex's vertex of `ob`, for the
    vertex groups and UVs), optionally ``uvs`` per vertex or ``corner_uvs`` per loop."""
    me = bpy.data.meshes.new(ob.name + suffix)
    verts, faces = out["vertices"], out.get("faces")
    if out.get("polygons") is not None:
        loop_verts, totals = out["polygons"]
    else:
        loop_verts, totals = faces.ravel(), np.full(len(faces), 3)
    me.vertices.add(len(verts))
    me.vertices.foreach_set("co", verts.astype(np.float32).ravel())
    me.loops.add(len(loop_verts))
    me.loops.foreach_set("vertex_index", loop_verts.astype(np.int32))
    me.polygons.add(len(totals))
    me.polygons.foreach_set("loop_start", (np.cumsum(totals) - totals).astype(np.int32))
    me.polygons.foreach_set("loop_total", totals.astype(np.int32))
    me.update(calc_edges=True)
    me.validate()
    _set_attr(me, "orig_id", "INT", "POINT", out["orig_id"].astype(np.int32))
    # UVs: per corner when given (the repaired copy), else carried by the collapses (attribute
    # metric), else each vertex keeps its original's (corner UVs averaged per vertex: seams are
    # not kept).
    src = ob.data.uv_layers.active
    if src is not None and out.get("corner_uvs") is not None:
        uvl = me.uv_layers.new(name=src.name)
        uvl.data.foreach_set("uv", out["corner_uvs"].astype(np.float32).ravel())
    elif src is not None:
        per_vertex = out.get("uvs")
        if per_vertex is None:
            per_vertex = _vertex_uvs(ob.data)[out["orig_id"].astype(np.int64)]
        uvl = me.uv_layers.new(name=src.name)
        uvl.data.foreach_set("uv", per_vertex[loop_verts.astype(np.int64)].astype(np.float32).ravel())
    new = bpy.data.objects.new(ob.name + suffix, me)
    new.matrix_world = ob.matrix_world.copy()
    context.collection.objects.link(new)
    # Carry the vertex groups across through orig_id.
    ids = out["orig_id"].astype(np.int64)
    for vg in ob.vertex_groups:
        w = _group_weights(ob, vg.name)
        ng = new.vertex_groups.new(name=vg.name)
        kept = w[ids]
        for value in np.unique(kept[kept > 0]):
            ng.add(np.nonzero(kept == value)[0].tolist(), float(value), "REPLACE")
    return new


WEIGHTING = [
    ("NONE", "None", "Plain QEM"),
    ("UNIFORM", "Uniform", "Group members keep about ω× their vertices (thesis Eq. 6.1–6.2)"),
    ("PAINTED", "Painted", "Weight w keeps about 1 + w·(ω − 1) times the vertices (Eq. 6.3)"),
    ("KHO_GARLAND", "Kho–Garland", "Baseline: quadrics × ω (what Decimate's vertex group does)"),
]
METRIC = [("QEM", "QEM", "Garland–Heckbert quadrics"), ("ATTRIBUTE", "Attribute", "Position + UV quadric (active UV map)")]


def _target(op, tris):
    return op.face_count if op.face_count > 0 else max(4, int(round(len(tris) * op.ratio)))


class SLICEKIT_OT_simplify(_CoreOperator, bpy.types.Operator):
    """QEM simplification into a new object, with predictable detail where a vertex group says"""

    bl_idname = "slicekit.simplify"
    bl_label = "SliceKit: Simplify"
    bl_options = {"REGISTER", "UNDO"}

    ratio: bpy.props.FloatProperty(name="Ratio", default=0.1, min=0.001, max=1.0, description="Target faces / input triangles")
    face_count: bpy.props.IntProperty(name="Face Count", default=0, min=0, description="Target faces (0: use the ratio)")
    vertex_group: bpy.props.StringProperty(name="Vertex Group", default="", description="Where to keep detail")
    weighting: bpy.props.EnumProperty(name="Weighting", items=WEIGHTING, default="PAINTED")
    omega: bpy.props.FloatProperty(name="ω", default=3.0, min=1.0, max=64.0, description="Detail multiple for weight 1")
    metric: bpy.props.EnumProperty(name="Metric", items=METRIC, default="QEM")

    def plan(self, context):
        ob = context.active_object
        got = _core_mesh(self, ob)
        if got is None:
            return None
        m, _, tris, _ = got
        w = None
        if self.vertex_group and self.weighting != "NONE":
            w = _group_weights(ob, self.vertex_group)
            if w is None:
                self.report({"ERROR"}, f"SliceKit: {ob.name} has no vertex group '{self.vertex_group}'")
                return None
        uvs = None
        if self.metric == "ATTRIBUTE":
            uvs = _vertex_uvs(ob.data)
            if uvs is None:
                self.report({"ERROR"}, f"SliceKit: {ob.name} has no UV map (the attribute metric needs one)")
                return None
        target = _target(self, tris)
        w, uvs = _to_split(m, w), _to_split(m, uvs)
        scale = None if w is None else 1.0 + np.clip(w, 0, 1) * (self.omega - 1.0)

        metric = "attr" if uvs is not None else "qem"
        key = _pm_key(ob, metric, uvs) + (m.n_vertices,)
        weighting, omega = self.weighting, self.omega  # read here: work() runs off the main thread

        def work(tick):
            pm = _cached_pm(key, m, metric, uvs, tick)
            if w is None:
                return _ids_to_input(m, pm.extract(target))
            if weighting == "UNIFORM":
                return _ids_to_input(m, pm.extract(target, scheme="uniform", region=np.nonzero(w > 0)[0], omega=omega))
            scheme = "nonuniform" if weighting == "PAINTED" else "kho-garland"
            return _ids_to_input(m, pm.extract(target, scheme=scheme, weights=scale))

        def apply(out, context):  # the context of the call that applies
            _new_object(context, ob, out, "_simplified")
            self.report({"INFO"}, f"SliceKit: {len(out['faces'])} faces, {len(out['vertices'])} vertices")
            return {"FINISHED"}

        return work, apply


class SLICEKIT_OT_refine(_CoreOperator, bpy.types.Operator):
    """Local refinement: the simplified mesh with vertex splits at the selected vertices, same face count"""

    bl_idname = "slicekit.refine"
    bl_label = "SliceKit: Refine Selected"
    bl_options = {"REGISTER", "UNDO"}

    ratio: bpy.props.FloatProperty(name="Ratio", default=0.1, min=0.001, max=1.0)
    face_count: bpy.props.IntProperty(name="Face Count", default=0, min=0)
    splits: bpy.props.IntProperty(name="Splits", default=0, min=0, description="Vertex splits (0: one per selected vertex)")

    def plan(self, context):
        ob = context.active_object
        if ob is not None and ob.mode == "EDIT":
            bpy.ops.object.mode_set(mode="OBJECT")
        got = _core_mesh(self, ob)
        if got is None:
            return None
        m, _, tris, _ = got
        sel = np.empty(len(ob.data.vertices), dtype=bool)
        ob.data.vertices.foreach_get("select", sel)
        idx = np.nonzero(sel)[0]
        if idx.size == 0:
            self.report({"ERROR"}, "SliceKit: select the vertices to refine")
            return None
        key, target, splits = _pm_key(ob, "qem", None) + (m.n_vertices,), _target(self, tris), self.splits or idx.size

        def work(tick):  # off the main thread: no bpy
            return _ids_to_input(m, _cached_pm(key, m, "qem", None, tick).refine(target, idx, splits))

        def apply(out, context):  # the context of the call that applies
            _new_object(context, ob, out, "_refined")
            self.report({"INFO"}, f"SliceKit: refined at {idx.size} vertices, {len(out['faces'])} faces")
            return {"FINISHED"}

        return work, apply


class SLICEKIT_OT_sdf(_CoreOperator, bpy.types.Operator):
    """Shape Diameter Function per vertex (for comparison with the MSP): point attribute sdf and colour sdf_color"""

    bl_idname = "slicekit.sdf"
    bl_label = "SliceKit: SDF"
    bl_options = {"REGISTER", "UNDO"}

    def plan(self, context):
        got = _core_mesh(self, context.active_object)
        if got is None:
            return None
        m, _, _, _ = got
        def work(tick):  # off the main thread: no bpy
            return _on_input(m, sk.sdf(m, progress=tick))

        def apply(v, context):  # the context of the call that applies
            v = np.asarray(v, dtype=np.float64)
            v = np.where(np.isfinite(v), v, np.nanmedian(v) if np.isfinite(v).any() else 0.0)
            me = context.active_object.data
            _set_attr(me, "sdf", "FLOAT", "POINT", v.astype(np.float32))
            ca = me.color_attributes.get("sdf_color") or me.color_attributes.new("sdf_color", "FLOAT_COLOR", "POINT")
            ca.data.foreach_set("color", _ramp(v))
            me.update()
            return {"FINISHED"}

        return work, apply


class SLICEKIT_OT_repair(bpy.types.Operator):
    """A repaired copy of the mesh (what every SliceKit operator accepts, for export or other
    tools): open seams welded, non-manifold edges and vertices split, small holes filled, faces
    oriented with closed parts outward; quads, vertex groups and the active UV map (seams too) kept"""

    bl_idname = "slicekit.repair"
    bl_label = "SliceKit: Repaired Copy"
    bl_options = {"REGISTER", "UNDO"}

    weld: bpy.props.BoolProperty(name="Weld Seams", default=True, description="Zip boundary edges that lie at one place (vertices that only touch stay apart)")
    split_non_manifold: bpy.props.BoolProperty(name="Split Non-Manifold", default=True, description="Sheets touching at an edge or a vertex get their own vertices")
    fill_holes: bpy.props.IntProperty(
        name="Fill Holes Up To", default=64, min=0, soft_max=1000, description="Close boundary loops of at most this many edges (0: none)"
    )
    hole_patch: bpy.props.EnumProperty(
        name="Hole Patch",
        items=[
            ("REFINED", "Refined", "Continue the surface: triangulated, refined to the edge length around the hole, faired"),
            ("FAN", "Fan", "A fan of triangles around one new vertex at the hole's centre"),
        ],
        default="REFINED",
    )
    orient: bpy.props.BoolProperty(name="Orient", default=True, description="Turn flipped faces; closed parts face outward")

    def execute(self, context):
        ob = context.active_object
        if ob is None or ob.type != "MESH" or not len(ob.data.polygons):
            self.report({"ERROR"}, "SliceKit: select a mesh object with faces")
            return {"CANCELLED"}
        co, tris, poly = _mesh_arrays(ob)
        try:
            r, rep = sk.repair(
                sk.Mesh(co, tris),
                weld=0.0 if self.weld else None,
                split_non_manifold=self.split_non_manifold,
                fill_holes=self.fill_holes,
                orient=self.orient,
                patch=self.hole_patch.lower(),
            )
        except sk.SliceKitError as e:
            self.report({"ERROR"}, f"SliceKit: {ob.name}: {_explain(e)}")
            return {"CANCELLED"}
        faces = r.faces.astype(np.int64)
        src = rep["source"].copy()
        # A hole patch's new vertices take their weights and UV from a rim vertex, hop by hop
        # inwards (the vertices next to the rim first).
        edges = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
        edges = np.concatenate([edges, edges[:, ::-1]])
        while (src < 0).any():
            step = edges[(src[edges[:, 0]] < 0) & (src[edges[:, 1]] >= 0)]
            if not len(step):
                break
            src[step[:, 0]] = src[step[:, 1]]
        match = _corner_match(co, tris, r)
        uv = _loop_uvs(ob.data)
        corner_uvs = _corner_uvs(ob, uv, r, match, src)
        polygons = _polygons(ob, tris, poly, r, match, uv, corner_uvs)
        _new_object(
            context, ob, {"vertices": r.vertices, "polygons": polygons[:2], "orig_id": src, "corner_uvs": polygons[2]}, "_repaired"
        )
        self.report(
            {"INFO"},
            f"SliceKit: {ob.name}_repaired: {rep['welded']} welded, {rep['split_copies']} split copies, "
            f"{rep['holes_filled']} holes filled, {rep['faces_flipped']} faces turned; {rep['boundary_edges']} boundary "
            f"and {rep['non_manifold_edges']} non-manifold edges left",
        )
        return {"FINISHED"}


class SLICEKIT_PT_panel(bpy.types.Panel):
    bl_label = "SliceKit"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "SliceKit"

    def draw(self, context):
        col = self.layout.column(align=True)
        col.operator(SLICEKIT_OT_msp.bl_idname)
        col.operator(SLICEKIT_OT_show_slice.bl_idname)
        col.operator(SLICEKIT_OT_segment.bl_idname)
        col.operator(SLICEKIT_OT_skeleton.bl_idname)
        col.operator(SLICEKIT_OT_sdf.bl_idname)
        col.operator(SLICEKIT_OT_simplify.bl_idname)
        col.operator(SLICEKIT_OT_refine.bl_idname)
        col.operator(SLICEKIT_OT_repair.bl_idname)


def _menu(self, context):
    self.layout.separator()
    for op in (SLICEKIT_OT_msp, SLICEKIT_OT_sdf, SLICEKIT_OT_segment, SLICEKIT_OT_skeleton, SLICEKIT_OT_simplify, SLICEKIT_OT_refine, SLICEKIT_OT_repair):
        self.layout.operator(op.bl_idname)


CLASSES = (
    SLICEKIT_AP_preferences,
    SLICEKIT_OT_show_slice,
    SLICEKIT_OT_msp,
    SLICEKIT_OT_sdf,
    SLICEKIT_OT_segment,
    SLICEKIT_OT_skeleton,
    SLICEKIT_OT_simplify,
    SLICEKIT_OT_refine,
    SLICEKIT_OT_repair,
    SLICEKIT_PT_panel,
)


def register():
    for c in CLASSES:
        bpy.utils.register_class(c)
    bpy.types.VIEW3D_MT_object.append(_menu)


def unregister():
    bpy.types.VIEW3D_MT_object.remove(_menu)
    for c in reversed(CLASSES):
        bpy.utils.unregister_class(c)
