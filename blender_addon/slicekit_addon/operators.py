"""Operators and the sidebar panel. Mesh data goes in and out with
``foreach_get``/``foreach_set``; the only per-element Python loops are the
vertex-group reads and writes, which Blender has no bulk API for."""

import bpy
import numpy as np

from . import slicekit as sk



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


def _run_core(op, context, fn):
    """Runs `fn(progress)` with the window-manager progress bar; a core error
    is reported in the UI and gives None (the caller then cancels, having
    changed nothing)."""
    tick, end = _progress(context)
    try:
        return fn(tick)
    except sk.SliceKitError as e:
        op.report({"ERROR"}, f"SliceKit: {e}")
        return None
    finally:
        end()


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
    """Minimum slice perimeter per vertex: point attributes msp, msp_deviation, msp_slice_normal and the colour msp_color"""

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
        r = _run_core(self, context, lambda tick: sk.msp(m, slices=self.slices, refine=self.refine, progress=tick))
        if r is None:
            return {"CANCELLED"}
        me = context.active_object.data
        _set_attr(me, "msp", "FLOAT", "POINT", r["msp"].astype(np.float32))
        _set_attr(me, "msp_deviation", "FLOAT", "POINT", r["deviation"].astype(np.float32))
        _set_attr(me, "msp_slice_normal", "FLOAT_VECTOR", "POINT", r["normals"].astype(np.float32).ravel(), key="vector")
        ca = me.color_attributes.get("msp_color") or me.color_attributes.new("msp_color", "FLOAT_COLOR", "POINT")
        ca.data.foreach_set("color", _ramp(r["msp"]))
        me.color_attributes.active_color = ca
        me.update()
        self.report({"INFO"}, f"SliceKit: MSP of {len(r['msp'])} vertices")
        return {"FINISHED"}


class SLICEKIT_OT_segment(bpy.types.Operator):
    """Hierarchical part segmentation: face attributes segment (finest), segment_level_<n>, segment_<k> (face maps on 3.x), face sets"""

    bl_idname = "slicekit.segment"
    bl_label = "SliceKit: Segment"
    bl_options = {"REGISTER", "UNDO"}

    levels: bpy.props.IntProperty(name="Levels", default=3, min=1, max=8)

    def execute(self, context):
        got = _core_mesh(self, context.active_object)
        if got is None:
            return {"CANCELLED"}
        m, _, _, poly = got
        seg = _run_core(self, context, lambda tick: sk.segment(m, levels=self.levels, progress=tick))
        if seg is None:
            return {"CANCELLED"}
        ob = context.active_object
        me = ob.data
        npoly = len(me.polygons)
        for k, labels in enumerate(seg["levels"]):
            per_face = np.zeros(npoly, dtype=np.int32)
            # A polygon takes its (last) triangle's label; zero-area triangles the
            # library dropped keep 0 (face_origin maps its triangles to ours).
            per_face[poly[m.face_origin()]] = labels.astype(np.int32)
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
        golden = (np.arange(n_seg) * 0.61803398875) % 1.0
        pal = np.stack([0.3 + 0.7 * np.abs(np.sin(np.pi * (golden + j / 3))) for j in range(3)] + [np.ones_like(golden)], -1)
        loop_poly = np.repeat(np.arange(npoly), [len(p.vertices) for p in me.polygons])
        ca = me.color_attributes.get("segment_color") or me.color_attributes.new("segment_color", "FLOAT_COLOR", "CORNER")
        ca.data.foreach_set("color", pal[per_face[loop_poly]].astype(np.float32).ravel())
        me.update()
        self.report({"INFO"}, f"SliceKit: {int(per_face.max()) + 1} segments")
        return {"FINISHED"}


class SLICEKIT_OT_skeleton(bpy.types.Operator):
    """Curve skeleton as an armature: each branch a chain of bones of about the bone length, optionally skinning the mesh"""

    bl_idname = "slicekit.skeleton"
    bl_label = "SliceKit: Skeleton → Armature"
    bl_options = {"REGISTER", "UNDO"}

    salience: bpy.props.FloatProperty(name="Salience", default=5000.0, min=0.0, description="Branch removal threshold (Eq. 5.6); 0 keeps every node")
    bone_length: bpy.props.FloatProperty(
        name="Bone Length", default=0.0, min=0.0, description="Target bone length (0: a 25th of the object's size); junctions and tips always end a bone"
    )
    bone_per_edge: bpy.props.BoolProperty(name="Bone per Edge", default=False, description="One bone per skeleton edge (the raw skeleton)")
    skin: bpy.props.BoolProperty(name="Skin", default=True, description="Vertex groups from the skeleton-to-surface map and an Armature modifier")

    def execute(self, context):
        ob = context.active_object
        got = _core_mesh(self, ob)
        if got is None:
            return {"CANCELLED"}
        m, co, _, _ = got
        s = _run_core(self, context, lambda tick: sk.skeleton(m, salience=self.salience, progress=tick))
        if s is None:
            return {"CANCELLED"}
        pos, edges = s["positions"], s["edges"]
        k = len(pos)
        adj = [[] for _ in range(k)]
        for a, b in edges:
            adj[int(a)].append(int(b))
            adj[int(b)].append(int(a))
        # Root the tree at the thickest node; bones point away from it.
        root = int(np.argmax(s["radius"])) if k else 0
        parent = [-1] * k
        order, seen = [root], {root}
        for v in order:
            for w in adj[v]:
                if w not in seen:
                    seen.add(w)
                    parent[w] = v
                    order.append(w)
        # Key nodes end bones: junctions, tips, and every `length` along a chain.
        length = 0.0 if self.bone_per_edge else (self.bone_length or float(np.linalg.norm(co.max(0) - co.min(0))) / 25.0)
        is_key, acc, head = [False] * k, [0.0] * k, [-1] * k
        is_key[root] = True
        for v in order[1:]:
            p = parent[v]
            d = float(np.linalg.norm(pos[v] - pos[p]))
            acc[v] = d if is_key[p] else acc[p] + d
            head[v] = p if is_key[p] else head[p]
            is_key[v] = length == 0.0 or len(adj[v]) != 2 or acc[v] >= length
        arm = bpy.data.armatures.new(ob.name + "_skeleton")
        arm_ob = bpy.data.objects.new(ob.name + "_skeleton", arm)
        arm_ob.matrix_world = ob.matrix_world.copy()
        context.collection.objects.link(arm_ob)
        prev_active = context.view_layer.objects.active
        context.view_layer.objects.active = arm_ob
        bpy.ops.object.mode_set(mode="EDIT")
        bone_at = {}  # key node -> name of the bone ending there
        for v in order[1:]:
            if not is_key[v]:
                continue
            h = head[v]
            eb = arm.edit_bones.new(f"bone_{h}_{v}")
            eb.head = tuple(pos[h])
            eb.tail = tuple(pos[v])
            if eb.length < 1e-9:
                eb.tail = (pos[v][0], pos[v][1], pos[v][2] + 1e-4)
            if h in bone_at:
                eb.parent = arm.edit_bones[bone_at[h]]
                eb.use_connect = True
            bone_at[v] = eb.name
        bpy.ops.object.mode_set(mode="OBJECT")
        if self.skin and bone_at:
            # Each node's bone: its own if it ends one, else the bone of the chain below it.
            bone_of = [None] * k
            for v in reversed(order):
                if is_key[v] and v in bone_at:
                    bone_of[v] = bone_at[v]
                else:
                    below = [w for w in adj[v] if parent[w] == v]
                    bone_of[v] = next((bone_of[w] for w in below if bone_of[w]), None)
            v2n = s["vertex_to_node"]
            groups = {}
            for node in np.unique(v2n):
                bone = bone_of[int(node)]
                if bone is not None:
                    groups.setdefault(bone, []).append(np.nonzero(v2n == node)[0])
            for bone, parts in groups.items():
                vg = ob.vertex_groups.get(bone) or ob.vertex_groups.new(name=bone)
                vg.add(np.concatenate(parts).tolist(), 1.0, "REPLACE")
            mod = ob.modifiers.new("SliceKit skeleton", "ARMATURE")
            mod.object = arm_ob
        context.view_layer.objects.active = prev_active
        self.report({"INFO"}, f"SliceKit: {len(bone_at)} bones, {len(s['branches'])} branches")
        return {"FINISHED"}


_PM_CACHE = {}


def _cached_pm(ob, m, metric, uvs, progress):
    """The progressive mesh of `ob`'s current geometry (built once per geometry and metric)."""
    co = np.empty(3 * len(ob.data.vertices))
    ob.data.vertices.foreach_get("co", co)
    key = (ob.name, metric, len(ob.data.vertices), len(ob.data.polygons), hash(co.tobytes()))
    pm = _PM_CACHE.get(key)
    if pm is None:
        _PM_CACHE.clear()
        pm = sk.ProgressiveMesh(m, progress=progress, uvs=uvs, metric=metric)
        _PM_CACHE[key] = pm
    return pm


def _vertex_uvs(me):
    """Per-vertex UVs (corner UVs averaged) of the active UV map, or None."""
    uvl = me.uv_layers.active
    if uvl is None:
        return None
    n = len(me.loops)
    uv = np.empty(2 * n)
    uvl.data.foreach_get("uv", uv)
    vi = np.empty(n, dtype=np.int64)
    me.loops.foreach_get("vertex_index", vi)
    acc = np.zeros((len(me.vertices), 2))
    cnt = np.zeros(len(me.vertices))
    np.add.at(acc, vi, uv.reshape(-1, 2))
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
    me = bpy.data.meshes.new(ob.name + suffix)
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
    _set_attr(me, "orig_id", "INT", "POINT", out["orig_id"].astype(np.int32))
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


class SLICEKIT_OT_simplify(bpy.types.Operator):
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

    def execute(self, context):
        ob = context.active_object
        got = _core_mesh(self, ob)
        if got is None:
            return {"CANCELLED"}
        m, _, tris, _ = got
        w = None
        if self.vertex_group and self.weighting != "NONE":
            w = _group_weights(ob, self.vertex_group)
            if w is None:
                self.report({"ERROR"}, f"SliceKit: {ob.name} has no vertex group '{self.vertex_group}'")
                return {"CANCELLED"}
        uvs = None
        if self.metric == "ATTRIBUTE":
            uvs = _vertex_uvs(ob.data)
            if uvs is None:
                self.report({"ERROR"}, f"SliceKit: {ob.name} has no UV map (the attribute metric needs one)")
                return {"CANCELLED"}
        target = _target(self, tris)
        scale = None if w is None else 1.0 + np.clip(w, 0, 1) * (self.omega - 1.0)

        def work(tick):
            pm = _cached_pm(ob, m, "attr" if uvs is not None else "qem", uvs, tick)
            if w is None:
                return pm.extract(target)
            if self.weighting == "UNIFORM":
                return pm.extract(target, scheme="uniform", region=np.nonzero(w > 0)[0], omega=self.omega)
            scheme = "nonuniform" if self.weighting == "PAINTED" else "kho-garland"
            return pm.extract(target, scheme=scheme, weights=scale)

        out = _run_core(self, context, work)
        if out is None:
            return {"CANCELLED"}
        _new_object(context, ob, out, "_simplified")
        self.report({"INFO"}, f"SliceKit: {len(out['faces'])} faces, {len(out['vertices'])} vertices")
        return {"FINISHED"}


class SLICEKIT_OT_refine(bpy.types.Operator):
    """Local refinement: the simplified mesh with vertex splits at the selected vertices, same face count"""

    bl_idname = "slicekit.refine"
    bl_label = "SliceKit: Refine Selected"
    bl_options = {"REGISTER", "UNDO"}

    ratio: bpy.props.FloatProperty(name="Ratio", default=0.1, min=0.001, max=1.0)
    face_count: bpy.props.IntProperty(name="Face Count", default=0, min=0)
    splits: bpy.props.IntProperty(name="Splits", default=0, min=0, description="Vertex splits (0: one per selected vertex)")

    def execute(self, context):
        ob = context.active_object
        if ob is not None and ob.mode == "EDIT":
            bpy.ops.object.mode_set(mode="OBJECT")
        got = _core_mesh(self, ob)
        if got is None:
            return {"CANCELLED"}
        m, _, tris, _ = got
        sel = np.empty(len(ob.data.vertices), dtype=bool)
        ob.data.vertices.foreach_get("select", sel)
        idx = np.nonzero(sel)[0]
        if idx.size == 0:
            self.report({"ERROR"}, "SliceKit: select the vertices to refine")
            return {"CANCELLED"}
        out = _run_core(
            self, context, lambda tick: _cached_pm(ob, m, "qem", None, tick).refine(_target(self, tris), idx, self.splits or idx.size)
        )
        if out is None:
            return {"CANCELLED"}
        _new_object(context, ob, out, "_refined")
        self.report({"INFO"}, f"SliceKit: refined at {idx.size} vertices, {len(out['faces'])} faces")
        return {"FINISHED"}


class SLICEKIT_OT_sdf(bpy.types.Operator):
    """Shape Diameter Function per vertex (for comparison with the MSP): point attribute sdf and colour sdf_color"""

    bl_idname = "slicekit.sdf"
    bl_label = "SliceKit: SDF"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        got = _core_mesh(self, context.active_object)
        if got is None:
            return {"CANCELLED"}
        m, _, _, _ = got
        v = _run_core(self, context, lambda tick: sk.sdf(m, progress=tick))
        if v is None:
            return {"CANCELLED"}
        v = np.asarray(v, dtype=np.float64)
        v = np.where(np.isfinite(v), v, np.nanmedian(v) if np.isfinite(v).any() else 0.0)
        me = context.active_object.data
        _set_attr(me, "sdf", "FLOAT", "POINT", v.astype(np.float32))
        ca = me.color_attributes.get("sdf_color") or me.color_attributes.new("sdf_color", "FLOAT_COLOR", "POINT")
        ca.data.foreach_set("color", _ramp(v))
        me.update()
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
        col.operator(SLICEKIT_OT_sdf.bl_idname)
        col.operator(SLICEKIT_OT_simplify.bl_idname)
        col.operator(SLICEKIT_OT_refine.bl_idname)


def _menu(self, context):
    self.layout.separator()
    for op in (SLICEKIT_OT_msp, SLICEKIT_OT_sdf, SLICEKIT_OT_segment, SLICEKIT_OT_skeleton, SLICEKIT_OT_simplify, SLICEKIT_OT_refine):
        self.layout.operator(op.bl_idname)


CLASSES = (
    SLICEKIT_OT_msp,
    SLICEKIT_OT_sdf,
    SLICEKIT_OT_segment,
    SLICEKIT_OT_skeleton,
    SLICEKIT_OT_simplify,
    SLICEKIT_OT_refine,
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
