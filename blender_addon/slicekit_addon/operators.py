"""Operators and the sidebar panel. Mesh data goes in and out with
``foreach_get``/``foreach_set``; the only per-element Python loops are the
vertex-group reads and writes, which Blender has no bulk API for."""

import bpy
import numpy as np

from . import slicekit as sk

PREFIX = "slicekit_"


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
    except sk.SliceKitError as e:
        op.report({"ERROR"}, f"SliceKit: {ob.name}: {e}")
        return None
    return m, co, tris, poly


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


def _ramp(values):
    """Blue (low) → red (high) RGBA per value, robust to outliers (2–98 %)."""
    v = np.asarray(values, dtype=np.float64)
    lo, hi = np.percentile(v, [2, 98]) if v.size else (0.0, 1.0)
    t = np.clip((v - lo) / max(hi - lo, 1e-12), 0, 1)
    rgba = np.stack([t, 1 - np.abs(2 * t - 1), 1 - t, np.ones_like(t)], -1)
    return rgba.astype(np.float32).ravel()


def _set_attr(me, name, kind, domain, values, key="value"):
    a = me.attributes.get(name)
    if a is not None and (a.data_type != kind or a.domain != domain):
        me.attributes.remove(a)
        a = None
    if a is None:
        a = me.attributes.new(name, kind, domain)
    a.data.foreach_set(key, values)
    return a


class SLICEKIT_OT_msp(bpy.types.Operator):
    """Minimum slice perimeter per vertex: float attribute slicekit_msp and a blue→red colour"""

    bl_idname = "slicekit.msp"
    bl_label = "SliceKit: MSP"
    bl_options = {"REGISTER", "UNDO"}

    slices: bpy.props.IntProperty(name="Slices", default=8, min=1, max=64)
    refine: bpy.props.BoolProperty(name="Refine", default=False, description="Refined MSP (thesis Eq. 3.3–3.4), slower")

    def execute(self, context):
        got = _core_mesh(self, context.active_object)
        if got is None:
            return {"CANCELLED"}
        m, _, _, _ = got
        tick, end = _progress(context)
        try:
            r = sk.msp(m, slices=self.slices, refine=self.refine, progress=tick)
        except sk.SliceKitError as e:
            self.report({"ERROR"}, f"SliceKit: {e}")
            return {"CANCELLED"}
        finally:
            end()
        me = context.active_object.data
        _set_attr(me, PREFIX + "msp", "FLOAT", "POINT", r["msp"].astype(np.float32))
        _set_attr(me, PREFIX + "msp_dev", "FLOAT", "POINT", r["deviation"].astype(np.float32))
        name = PREFIX + "msp_color"
        ca = me.color_attributes.get(name) or me.color_attributes.new(name, "FLOAT_COLOR", "POINT")
        ca.data.foreach_set("color", _ramp(r["msp"]))
        me.color_attributes.active_color = ca
        me.update()
        self.report({"INFO"}, f"SliceKit: MSP of {len(r['msp'])} vertices")
        return {"FINISHED"}


class SLICEKIT_OT_segment(bpy.types.Operator):
    """Hierarchical part segmentation: integer face attributes slicekit_segment (finest) and _l1…"""

    bl_idname = "slicekit.segment"
    bl_label = "SliceKit: Segment"
    bl_options = {"REGISTER", "UNDO"}

    levels: bpy.props.IntProperty(name="Levels", default=3, min=1, max=8)

    def execute(self, context):
        got = _core_mesh(self, context.active_object)
        if got is None:
            return {"CANCELLED"}
        m, _, _, poly = got
        tick, end = _progress(context)
        try:
            seg = sk.segment(m, levels=self.levels, progress=tick)
        except sk.SliceKitError as e:
            self.report({"ERROR"}, f"SliceKit: {e}")
            return {"CANCELLED"}
        finally:
            end()
        ob = context.active_object
        me = ob.data
        npoly = len(me.polygons)
        for k, labels in enumerate(seg["levels"]):
            per_face = np.zeros(npoly, dtype=np.int32)
            per_face[poly] = labels.astype(np.int32)  # a polygon takes its (last) triangle's label
            _set_attr(me, f"{PREFIX}segment_l{k + 1}", "INT", "FACE", per_face)
        _set_attr(me, PREFIX + "segment", "INT", "FACE", per_face)
        # A colour per segment (face corners), shown by the viewport's Attribute colouring.
        golden = (np.arange(int(per_face.max()) + 1) * 0.61803398875) % 1.0
        pal = np.stack([0.3 + 0.7 * np.abs(np.sin(np.pi * (golden + k / 3))) for k in range(3)] + [np.ones_like(golden)], -1)
        loop_poly = np.repeat(np.arange(npoly), [len(p.vertices) for p in me.polygons])
        name = PREFIX + "segment_color"
        ca = me.color_attributes.get(name) or me.color_attributes.new(name, "FLOAT_COLOR", "CORNER")
        ca.data.foreach_set("color", pal[per_face[loop_poly]].astype(np.float32).ravel())
        if hasattr(ob, "face_maps"):  # Blender 3.x: face maps too
            for fm in [f for f in ob.face_maps if f.name.startswith(PREFIX)]:
                ob.face_maps.remove(fm)
            for s in range(int(per_face.max()) + 1):
                fm = ob.face_maps.new(name=f"{PREFIX}segment_{s}")
                fm.add(np.nonzero(per_face == s)[0].tolist())
        me.update()
        self.report({"INFO"}, f"SliceKit: {int(per_face.max()) + 1} segments")
        return {"FINISHED"}


class SLICEKIT_OT_skeleton(bpy.types.Operator):
    """Curve skeleton as an armature (one bone per skeleton edge), optionally skinning the mesh"""

    bl_idname = "slicekit.skeleton"
    bl_label = "SliceKit: Skeleton → Armature"
    bl_options = {"REGISTER", "UNDO"}

    salience: bpy.props.FloatProperty(name="Salience", default=5000.0, min=0.0, description="Branch removal threshold (Eq. 5.6); 0 keeps every node")
    skin: bpy.props.BoolProperty(name="Skin", default=True, description="Vertex groups from the skeleton-to-surface map and an Armature modifier")

    def execute(self, context):
        ob = context.active_object
        got = _core_mesh(self, ob)
        if got is None:
            return {"CANCELLED"}
        m, _, _, _ = got
        tick, end = _progress(context)
        try:
            s = sk.skeleton(m, salience=self.salience, progress=tick)
        except sk.SliceKitError as e:
            self.report({"ERROR"}, f"SliceKit: {e}")
            return {"CANCELLED"}
        finally:
            end()
        pos, edges = s["positions"], s["edges"]
        # Root the tree at the thickest node; bones point away from it.
        k = len(pos)
        adj = [[] for _ in range(k)]
        for a, b in edges:
            adj[int(a)].append(int(b))
            adj[int(b)].append(int(a))
        root = int(np.argmax(s["radius"])) if k else 0
        parent = [-1] * k
        order, seen = [root], {root}
        for v in order:
            for w in adj[v]:
                if w not in seen:
                    seen.add(w)
                    parent[w] = v
                    order.append(w)
        arm = bpy.data.armatures.new(ob.name + "_skeleton")
        arm_ob = bpy.data.objects.new(ob.name + "_skeleton", arm)
        arm_ob.matrix_world = ob.matrix_world.copy()
        context.collection.objects.link(arm_ob)
        prev_active = context.view_layer.objects.active
        context.view_layer.objects.active = arm_ob
        bpy.ops.object.mode_set(mode="EDIT")
        bone_of_node = {}
        for v in order[1:]:
            p = parent[v]
            eb = arm.edit_bones.new(f"bone_{p}_{v}")
            eb.head = tuple(pos[p])
            eb.tail = tuple(pos[v])
            if eb.length < 1e-9:
                eb.tail = (pos[v][0], pos[v][1], pos[v][2] + 1e-4)
            if p in bone_of_node:
                eb.parent = arm.edit_bones[bone_of_node[p]]
                eb.use_connect = True
            bone_of_node[v] = eb.name
        bpy.ops.object.mode_set(mode="OBJECT")
        if self.skin and bone_of_node:
            v2n = s["vertex_to_node"]
            for node in np.unique(v2n):
                bone = bone_of_node.get(int(node)) or bone_of_node.get(next((w for w in adj[int(node)] if parent[w] == int(node)), -1))
                if bone is None:
                    continue
                vg = ob.vertex_groups.get(bone) or ob.vertex_groups.new(name=bone)
                vg.add(np.nonzero(v2n == node)[0].tolist(), 1.0, "REPLACE")
            mod = ob.modifiers.new("SliceKit skeleton", "ARMATURE")
            mod.object = arm_ob
        context.view_layer.objects.active = prev_active
        self.report({"INFO"}, f"SliceKit: {len(bone_of_node)} bones, {len(s['branches'])} branches")
        return {"FINISHED"}


class SLICEKIT_OT_simplify(bpy.types.Operator):
    """QEM simplification into a new object; a vertex group paints where to keep detail (weight w → 1 + w·(ω−1) times the vertices)"""

    bl_idname = "slicekit.simplify"
    bl_label = "SliceKit: Simplify"
    bl_options = {"REGISTER", "UNDO"}

    ratio: bpy.props.FloatProperty(name="Ratio", default=0.1, min=0.001, max=1.0, description="Target faces / input triangles")
    vertex_group: bpy.props.StringProperty(name="Vertex Group", default="", description="Detail weights (empty: none)")
    omega: bpy.props.FloatProperty(name="ω", default=3.0, min=1.0, max=64.0, description="Weight 1 in the group keeps ω× the vertices")

    def execute(self, context):
        ob = context.active_object
        got = _core_mesh(self, ob)
        if got is None:
            return {"CANCELLED"}
        m, _, tris, _ = got
        weights = None
        if self.vertex_group:
            vg = ob.vertex_groups.get(self.vertex_group)
            if vg is None:
                self.report({"ERROR"}, f"SliceKit: {ob.name} has no vertex group '{self.vertex_group}'")
                return {"CANCELLED"}
            w = np.zeros(len(ob.data.vertices))
            gi = vg.index
            for v in ob.data.vertices:  # no bulk read for vertex groups
                for g in v.groups:
                    if g.group == gi:
                        w[v.index] = g.weight
            weights = 1.0 + np.clip(w, 0, 1) * (self.omega - 1.0)
        target = max(4, int(round(len(tris) * self.ratio)))
        tick, end = _progress(context)
        try:
            pm = sk.ProgressiveMesh(m, progress=tick)
            if weights is None:
                out = pm.extract(target)
            else:
                out = pm.extract(target, scheme="nonuniform", weights=weights)
        except sk.SliceKitError as e:
            self.report({"ERROR"}, f"SliceKit: {e}")
            return {"CANCELLED"}
        finally:
            end()
        me = bpy.data.meshes.new(ob.name + "_simplified")
        verts, faces = out["vertices"], out["faces"]
        me.vertices.add(len(verts))
        me.vertices.foreach_set("co", verts.astype(np.float32).ravel())
        me.loops.add(3 * len(faces))
        me.loops.foreach_set("vertex_index", faces.astype(np.int32).ravel())
        me.polygons.add(len(faces))
        me.polygons.foreach_set("loop_start", np.arange(0, 3 * len(faces), 3, dtype=np.int32))
        me.polygons.foreach_set("loop_total", np.full(len(faces), 3, dtype=np.int32))
        me.update(calc_edges=True)
        me.validate()
        _set_attr(me, PREFIX + "orig_id", "INT", "POINT", out["orig_id"].astype(np.int32))
        new = bpy.data.objects.new(ob.name + "_simplified", me)
        new.matrix_world = ob.matrix_world.copy()
        context.collection.objects.link(new)
        # Carry the vertex groups across through orig_id.
        ids = out["orig_id"]
        for vg in ob.vertex_groups:
            gi = vg.index
            src = {}
            for v in ob.data.vertices:
                for g in v.groups:
                    if g.group == gi:
                        src[v.index] = g.weight
            ng = new.vertex_groups.new(name=vg.name)
            for i, o in enumerate(ids):
                wv = src.get(int(o))
                if wv is not None:
                    ng.add([i], wv, "REPLACE")
        self.report({"INFO"}, f"SliceKit: {len(faces)} faces, {len(verts)} vertices")
        return {"FINISHED"}


class SLICEKIT_PT_panel(bpy.types.Panel):
    bl_label = "SliceKit"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "SliceKit"

    def draw(self, context):
        col = self.layout.column(align=True)
        col.operator(SLICEKIT_OT_msp.bl_idname)
        col.operator(SLICEKIT_OT_segment.bl_idname)
        col.operator(SLICEKIT_OT_skeleton.bl_idname)
        col.operator(SLICEKIT_OT_simplify.bl_idname)


def _menu(self, context):
    self.layout.separator()
    for op in (SLICEKIT_OT_msp, SLICEKIT_OT_segment, SLICEKIT_OT_skeleton, SLICEKIT_OT_simplify):
        self.layout.operator(op.bl_idname)


CLASSES = (SLICEKIT_OT_msp, SLICEKIT_OT_segment, SLICEKIT_OT_skeleton, SLICEKIT_OT_simplify, SLICEKIT_PT_panel)


def register():
    for c in CLASSES:
        bpy.utils.register_class(c)
    bpy.types.VIEW3D_MT_object.append(_menu)


def unregister():
    bpy.types.VIEW3D_MT_object.remove(_menu)
    for c in reversed(CLASSES):
        bpy.utils.unregister_class(c)
