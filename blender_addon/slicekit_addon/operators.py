"""Operators and the sidebar panel. Mesh data goes in and out with
``foreach_get``/``foreach_set``; the only per-element Python loops are the
vertex-group reads and writes, which Blender has no bulk API for."""

import bpy
import numpy as np
from .core import _CoreOperator, _apply_prefs, _core_mesh, _explain, _filled, _same_polygons, _ids_to_input, _mesh_arrays, _on_input, _prefs, _run_core, _to_split, sk
from .attributes import _palette, _poly_loops, _ramp, _set_attr
from .rig import build_armature
from .progressive import METRIC, WEIGHTING, _cached_pm, _corner_match, _corner_uvs, _group_weights, _loop_uvs, _new_object, _pm_key, _polygons, _target, _vertex_uvs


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
            _set_attr(me, "msp_slice_normal", "FLOAT_VECTOR", "POINT", r["normals"].astype(np.float32).ravel())
            ca = _set_attr(me, "msp_color", "FLOAT_COLOR", "POINT", _ramp(r["msp"]))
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
            _set_attr(me, "segment_color", "FLOAT_COLOR", "CORNER", pal[per_face[loop_poly]].astype(np.float32).ravel())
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
    reference_pose: bpy.props.StringProperty(
        name="Reference Pose",
        default="",
        options={"SKIP_SAVE"},
        search=lambda self, context, text: [o.name for o in bpy.data.objects if o.type == "MESH" and text.lower() in o.name.lower()],
        description="Another pose of this mesh (an object with the same vertices and faces): compute the skeleton there and carry it "
        "to this one, so that every pose carried from one reference gets the same bones (names, chains, weights); empty = this mesh's own skeleton",
    )

    def plan(self, context):
        _apply_prefs(self, context, ("salience",))
        prefs = _prefs(context)
        fraction = prefs.bone_fraction if prefs is not None else 0.04
        ob = context.active_object
        ref, ref_co, ref_tris = None, None, None
        if self.reference_pose:
            ref_ob = bpy.data.objects.get(self.reference_pose)
            if ref_ob is None or ref_ob.type != "MESH":
                self.report({"ERROR"}, f"SliceKit: no mesh object named {self.reference_pose!r} (Reference Pose)")
                return None
            # A non-mesh active object is reported by _core_mesh below.
            if ob is not None and ob.type == "MESH" and not _same_polygons(ref_ob, ob):
                self.report(
                    {"ERROR"},
                    f"SliceKit: {ref_ob.name} is not another pose of {ob.name}: {len(ref_ob.data.vertices)} vertices and "
                    f"{len(ref_ob.data.polygons)} faces against {len(ob.data.vertices)} and {len(ob.data.polygons)}, or other "
                    "faces (Reference Pose needs the same mesh)",
                )
                return None
            got_ref = _core_mesh(self, ref_ob)
            if got_ref is None:
                return None
            ref, ref_co, ref_tris, _ = got_ref
            ref = _filled(self, ref_ob, ref, self.fill_holes)
            if ref is None:
                return None
        got = _core_mesh(self, ob, tris=ref_tris)  # with a reference, its triangles on this pose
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
                ref if ref is not None else m,
                salience=salience,
                progress=tick,
                retrace=retrace,
                chord=chord,
                node_fraction=dense,
                merge_junctions=merge,
                tips=tips,
                parts=parts,
            )
            if ref is not None:
                ref_pos = s["positions"]
                s = sk.transfer_skeleton(s, ref, m)
                s["reference_positions"] = ref_pos
            s["vertex_to_node"] = _on_input(m, s["vertex_to_node"])
            return s

        def apply(s, context):  # the context of the call that applies
            size_co = co if ref_co is None else ref_co  # bones cut on the reference: the same on every pose
            length = 0.0 if self.bone_per_edge else (self.bone_length or float(np.linalg.norm(size_co.max(0) - size_co.min(0))) * fraction)
            reference = None if ref_co is None else (s["reference_positions"], ref_co)
            bones, n_pairs, aligned = build_armature(
                context, ob, s, co, tris, length, self.mirror_align, self.skin, self.blend, self.edge_mesh, reference=reference
            )
            pairs = f", {n_pairs} mirrored limb pair{'s' if n_pairs != 1 else ''} (.L / .R)" if n_pairs else ""
            if aligned:
                pairs += ", the armature's X = 0 on the mirror plane (X-Axis Mirror on)"
            if ref_co is not None:
                pairs += f", carried from {self.reference_pose}"
            self.report({"INFO"}, f"SliceKit: {bones} bones, {len(s['branches'])} branches{pairs}")
            return {"FINISHED"}

        return work, apply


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
            _set_attr(me, "sdf_color", "FLOAT_COLOR", "POINT", _ramp(v))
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
