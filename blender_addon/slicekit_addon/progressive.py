"""Simplification in Blender: the cached progressive mesh, vertex-group weights, and the
new object with the old polygons, UVs and corners carried over."""

import bpy
import numpy as np
from .core import sk
from .attributes import _poly_loops, _set_attr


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
