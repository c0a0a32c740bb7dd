"""The bridge to the SliceKit core: the ``slicekit`` package, mesh data in and out,
errors explained for the UI, and the worker that runs the core off the main thread
(progress in the status bar, Esc cancels)."""

import bpy
import numpy as np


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


def _same_polygons(a, b):
    """Whether mesh objects `a` and `b` have the same vertex count and the same polygons (two
    poses of one mesh)."""
    ma, mb = a.data, b.data
    if len(ma.vertices) != len(mb.vertices) or len(ma.polygons) != len(mb.polygons) or len(ma.loops) != len(mb.loops):
        return False

    def arrays(me):
        loops = np.empty(len(me.loops), dtype=np.int32)
        me.loops.foreach_get("vertex_index", loops)
        start = np.empty(len(me.polygons), dtype=np.int32)
        me.polygons.foreach_get("loop_start", start)
        return loops, start

    (la, sa), (lb, sb) = arrays(ma), arrays(mb)
    return np.array_equal(la, lb) and np.array_equal(sa, sb)


def _core_mesh(op, ob, tris=None):
    """The core's mesh for `ob`, or None after reporting why not. `tris`: triangles to use
    instead of the object's own triangulation (another pose's, whose polygons are the same:
    Blender may split a quad along the other diagonal in another pose)."""
    if ob is None or ob.type != "MESH":
        op.report({"ERROR"}, "SliceKit: select a mesh object")
        return None
    if len(ob.data.polygons) == 0:
        op.report({"ERROR"}, f"SliceKit: {ob.name} has no faces")
        return None
    co, own, poly = _mesh_arrays(ob)
    tris = own if tris is None else tris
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
