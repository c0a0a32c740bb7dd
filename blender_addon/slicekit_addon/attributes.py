"""Mesh attributes the operators write: colour ramps and palettes, typed attributes,
and the skeleton-to-surface map by branch."""

import numpy as np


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


# The `foreach_set` key of an attribute's values, by data type (the rest: "value").
_VALUE_KEY = {"FLOAT_COLOR": "color", "BYTE_COLOR": "color", "FLOAT_VECTOR": "vector", "FLOAT2": "vector"}


def _set_attr(me, name, kind, domain, values):
    """Writes attribute `name` (`kind` on `domain`), replacing one of another kind or domain
    (an older version's, say)."""
    a = me.attributes.get(name)
    if a is not None and (a.data_type != kind or a.domain != domain):
        me.attributes.remove(a)
        a = None
    if a is None:
        a = me.attributes.new(name, kind, domain)
    a.data.foreach_set(_VALUE_KEY.get(kind, "value"), values)
    return a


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
    _set_attr(me, "skeleton_branch_color", "FLOAT_COLOR", "CORNER", pal[best[poly]].astype(np.float32).ravel())
    me.update()
