"""The Pythonic layer: Mesh handles and algorithms returning numpy arrays."""

import ctypes
import json
import operator

import numpy as np

from . import _ffi as f


def _dptr(a):
    return a.ctypes.data_as(f.c_double_p)


def _uint(name, value, bits=32):
    """``value`` as an int that fits the C field (ctypes would wrap -1 or 2**32 silently).

    Integers (Python's, numpy's, bool) and integral floats pass; a fraction or a
    string is refused rather than cut to an integer (``slices=2.5`` is not 2).
    """
    try:
        v = operator.index(value)
    except TypeError:
        if not (isinstance(value, (float, np.floating)) and float(value).is_integer()):
            raise ValueError(f"{name} must be an integer in 0 .. 2**{bits} - 1, not {value!r}") from None
        v = int(value)
    if not 0 <= v < 2**bits:
        raise ValueError(f"{name} must be an integer in 0 .. 2**{bits} - 1, not {value!r}")
    return v


def _ids(name, values):
    """Vertex ids as a uint32 array, refusing negative, fractional or too large ones."""
    a = np.asarray(values)
    if a.size == 0:
        return np.empty(0, dtype=np.uint32)
    if a.dtype.kind not in "ui":
        raise ValueError(f"{name} must hold integer vertex ids, not {a.dtype}")
    if a.min() < 0 or a.max() >= 2**32:
        bad = a.min() if a.min() < 0 else a.max()
        raise ValueError(f"{name}: vertex id {bad} is outside 0 .. 2**32 - 1")
    return np.ascontiguousarray(a.ravel(), dtype=np.uint32)


class Mesh:
    """A validated triangle mesh held by the library.

    ``Mesh(vertices, faces)`` takes an (n, 3) array of coordinates and an (m, 3)
    array of vertex indices; ``Mesh.load(path)`` reads .obj/.ply/.off/.stl(.gz).
    Invalid input (empty, NaN, indices out of range, duplicate faces…) raises
    SliceKitError with the element ids in the message.
    """

    def __init__(self, vertices, faces):
        v = np.ascontiguousarray(vertices, dtype=np.float64)
        t = np.asarray(faces)
        if v.ndim != 2 or v.shape[1] != 3 or t.ndim != 2 or t.shape[1] != 3:
            raise f.SliceKitError(f.SK_ERR_INVALID_ARGUMENT, "vertices must be (n, 3) and faces (m, 3)")
        if t.dtype.kind not in "uib":
            # Integral floats (as some loaders give) pass; a fraction, NaN or
            # a non-number is no vertex id (a cast would cut 2.5 to 2).
            bad = ~np.isfinite(t) | (t != np.floor(t)) if t.dtype.kind == "f" else np.ones(t.shape, bool)
            if t.size and bad.any():
                row = int(np.argmax(bad.any(axis=1)))
                raise f.SliceKitError(
                    f.SK_ERR_INVALID_MESH, f"face {row} has an index that is not an integer ({t.dtype})"
                )
        if t.size and (t.min() < 0 or t.max() >= 2**32):
            bad = int(np.argmax((t < 0).any(axis=1) | (t >= 2**32).any(axis=1)))
            raise f.SliceKitError(f.SK_ERR_INVALID_MESH, f"face {bad} has an index outside 0..2^32")
        t = np.ascontiguousarray(t, dtype=np.uint32)
        h = ctypes.c_void_p()
        f.check(f.sk_mesh_from_arrays(_dptr(v), v.shape[0], t.ctypes.data_as(f.c_u32_p), t.shape[0], ctypes.byref(h)))
        self._h = h

    @classmethod
    def _own(cls, h):
        """A Mesh owning the library handle `h` (freed with it)."""
        m = cls.__new__(cls)
        m._h = h
        return m

    @classmethod
    def load(cls, path):
        h = ctypes.c_void_p()
        f.check(f.sk_mesh_load(str(path).encode(), ctypes.byref(h)))
        return cls._own(h)

    def __del__(self):
        h = getattr(self, "_h", None)
        if h:
            f.sk_mesh_free(h)
            self._h = None

    @property
    def n_vertices(self):
        return int(f.sk_mesh_vertex_count(self._h))

    @property
    def n_faces(self):
        return int(f.sk_mesh_face_count(self._h))

    def face_origin(self):
        """For each of the library's triangles, the input face it came from.

        Equal to ``arange(len(faces))`` unless zero-area faces were dropped;
        use it to map per-face results (segment labels) back to the input.
        """
        out = np.empty(self.n_faces, dtype=np.uint32)
        f.check(f.sk_mesh_face_origin(self._h, out.ctypes.data_as(f.c_u32_p), out.size))
        return out

    def topology(self):
        """dict: components, boundary_edges, non_manifold_edges, non_manifold_vertices,
        inconsistent_edges (faces flipped against their neighbours), genus (None if open)."""
        c, b, n = ctypes.c_size_t(), ctypes.c_size_t(), ctypes.c_size_t()
        g = ctypes.c_int64()
        f.check(f.sk_mesh_topology(self._h, ctypes.byref(c), ctypes.byref(b), ctypes.byref(n), ctypes.byref(g)))
        return {
            "components": c.value,
            "boundary_edges": b.value,
            "non_manifold_edges": n.value,
            "non_manifold_vertices": int(f.sk_mesh_non_manifold_vertices(self._h)),
            "inconsistent_edges": int(f.sk_mesh_inconsistent_edges(self._h)),
            "genus": None if g.value < 0 else g.value,
        }

    @property
    def vertices(self):
        """(n, 3) float64 copy of the library's vertex coordinates."""
        out = np.empty((self.n_vertices, 3))
        f.check(f.sk_mesh_positions(self._h, _dptr(out), out.size))
        return out

    @property
    def faces(self):
        """(m, 3) uint32 copy of the library's triangles (after triangulation and repairs)."""
        out = np.empty((self.n_faces, 3), dtype=np.uint32)
        f.check(f.sk_mesh_triangles(self._h, out.ctypes.data_as(f.c_u32_p), out.size))
        return out

    def split_non_manifold(self):
        """``(mesh, copied_from)``: a copy where sheets that touch along an edge or at a vertex
        get their own vertices. Vertices ``n_vertices + i`` are appended copies of input vertex
        ``copied_from[i]``; input vertex and face ids are kept, so per-vertex results of the
        split mesh restricted to ``[:n_vertices]`` belong to the input's vertices."""
        h = ctypes.c_void_p()
        f.check(f.sk_mesh_split_non_manifold(self._h, ctypes.byref(h)))
        m = Mesh._own(h)
        src = np.empty(int(f.sk_mesh_copied_count(h)), dtype=np.uint32)
        f.check(f.sk_mesh_copied_from(h, src.ctypes.data_as(f.c_u32_p), src.size))
        return m, src

    def fill_holes(self, max_edges):
        """``(mesh, holes)``: a copy with boundary loops of at most ``max_edges`` edges closed by
        fans (a triangle by one face, a longer loop by a fan around an appended centroid
        vertex), whatever their area, and how many were closed; :meth:`filled` has refined
        patches and an area limit. Input vertex and face ids are kept; new faces'
        ``face_origin`` is 2**32 - 1. A non-manifold mesh comes back unchanged (split it
        first)."""
        h, n = ctypes.c_void_p(), ctypes.c_size_t()
        f.check(f.sk_mesh_fill_holes(self._h, _uint("max_edges", max_edges, 64), ctypes.byref(h), ctypes.byref(n)))
        return Mesh._own(h), n.value

    def filled(self, max_edges=64, patch="refined", max_area_fraction=0.25):
        """``(mesh, report)``: a copy with boundary loops of at most ``max_edges`` edges closed.
        ``patch="refined"``: each loop triangulated to continue the surface around it, refined
        to the edge length there and faired (after Liepa 2003); ``"fan"``: a fan around its
        centroid. When the patches would be more than ``max_area_fraction`` of the surface (a
        grid, a half shell; ``>= 1``: no limit) nothing is filled and ``report["too_large"]``
        is set; when the boundary is not separate loops (non-manifold there: split first),
        nothing is filled and ``report["ambiguous"]`` is set. New vertices and faces are appended
        (input ids kept). ``report``: ``holes``, ``left``, ``faces_added``, ``vertices_added``,
        ``patch_area_fraction``, ``too_large``, ``ambiguous``."""
        kinds = {"refined": f.SK_PATCH_REFINED, "fan": f.SK_PATCH_FAN}
        if patch not in kinds:
            raise ValueError(f"patch must be 'refined' or 'fan', not {patch!r}")
        frac = float(max_area_fraction)
        if not frac >= 0:
            raise ValueError(f"max_area_fraction must be a fraction >= 0 (>= 1: no limit), not {max_area_fraction!r}")
        p = f.sk_fill_params_default()
        p.patch, p.max_edges, p.max_area_fraction = kinds[patch], _uint("max_edges", max_edges, 64), frac
        h, r = ctypes.c_void_p(), f.Filled()
        f.check(f.sk_mesh_fill_holes_with(self._h, ctypes.byref(p), ctypes.byref(h), ctypes.byref(r)))
        report = {k: getattr(r, k) for k, _ in f.Filled._fields_}
        report["too_large"], report["ambiguous"] = bool(report["too_large"]), bool(report["ambiguous"])
        return Mesh._own(h), report

    def welded(self, tolerance=0.0):
        """``(mesh, welded_to)``: a copy with its open seams welded, for meshes whose vertices
        repeat per face or along seams: boundary edges whose ends lie at the same place (within
        ``tolerance``; 0: exactly) are zipped, while vertices that only coincide stay apart; faces
        that lose a corner or repeat another are dropped. ``welded_to[i]`` is the copy's vertex of
        vertex ``i`` (kept vertices stay in order)."""
        tol = float(tolerance)  # a negative or non-finite one: the library's SliceKitError
        h = ctypes.c_void_p()
        to = np.empty(self.n_vertices, dtype=np.uint32)
        f.check(f.sk_mesh_weld(self._h, tol, ctypes.byref(h), to.ctypes.data_as(f.c_u32_p), to.size))
        return Mesh._own(h), to

    def oriented(self, outward=False):
        """``(mesh, turned)``: a copy whose faces are oriented consistently, and how many faces
        were turned. In each connected part a face flipped against its neighbours is turned the
        way most of the part's faces go; ``outward=True`` also turns a closed part that faces
        inward as a whole. Vertex and face ids are kept. The algorithms do the first by
        themselves; this is for writing the mended mesh out. A one-sided (Möbius-like) or
        non-manifold surface raises SliceKitError."""
        h, n = ctypes.c_void_p(), ctypes.c_size_t()
        f.check(f.sk_mesh_orient(self._h, 1 if outward else 0, ctypes.byref(h), ctypes.byref(n)))
        return Mesh._own(h), n.value


def _progress(callback):
    """A ctypes callback from a Python callable(fraction) -> bool (False cancels)."""
    if callback is None:
        return f.PROGRESS()
    errors = []

    def call(_user, fraction):
        try:
            return 1 if callback(float(fraction)) is not False else 0
        except BaseException as e:  # never unwind into the library
            errors.append(e)
            return 0

    cb = f.PROGRESS(call)
    cb.errors = errors
    return cb


_REFINE_SEARCH = {"backtrack": f.SK_REFINE_BACKTRACK, "scan": f.SK_REFINE_SCAN}


def msp(mesh, slices=8, refine=False, progress=None, refine_search="backtrack"):
    """Minimum slice perimeter per vertex.

    Returns a dict of numpy arrays: ``msp`` (n,), ``deviation`` (n,, radians),
    ``normals`` (n, 3) slice plane normals, ``centroids`` (n, 3), ``open`` (n,) bool.
    ``progress(fraction) -> bool`` may return False to cancel (raises Cancelled).
    ``refine_search`` (with ``refine``): ``"backtrack"`` (default: the whole step,
    then halvings, the first that lowers the objective) or ``"scan"`` (evenly
    spaced steps, the best; twice the slice walks).
    """
    if refine_search not in _REFINE_SEARCH:
        raise ValueError(f"refine_search must be one of {sorted(_REFINE_SEARCH)}, not {refine_search!r}")
    p = f.sk_msp_params_default()
    p.slices = _uint("slices", slices)
    p.refine = 1 if refine else 0
    p.refine_search = _REFINE_SEARCH[refine_search]
    cb = _progress(progress)
    p.progress = cb
    n = mesh.n_vertices
    out = {
        "msp": np.empty(n),
        "deviation": np.empty(n),
        "normals": np.empty((n, 3)),
        "centroids": np.empty((n, 3)),
        "open": np.empty(n, dtype=np.uint8),
    }
    rc = f.sk_msp_full(
        mesh._h,
        ctypes.byref(p),
        n,
        _dptr(out["msp"]),
        _dptr(out["deviation"]),
        _dptr(out["normals"]),
        _dptr(out["centroids"]),
        out["open"].ctypes.data_as(f.c_u8_p),
    )
    if getattr(cb, "errors", None):
        raise cb.errors[0]
    f.check(rc)
    out["open"] = out["open"].astype(bool)
    return out


def sdf(mesh, rays=30, cone_degrees=120.0, progress=None):
    """Shape Diameter Function per vertex (NaN where no ray found the far side)."""
    p = f.sk_sdf_params_default()
    p.rays = _uint("rays", rays)
    p.cone_degrees = float(cone_degrees)
    cb = _progress(progress)
    p.progress = cb
    out = np.empty(mesh.n_vertices)
    rc = f.sk_sdf(mesh._h, ctypes.byref(p), _dptr(out), out.size)
    if getattr(cb, "errors", None):
        raise cb.errors[0]
    f.check(rc)
    return out


def slice_polyline(mesh, vertex, normal):
    """The slice of the plane through ``vertex`` with ``normal``: (k, 3) points,
    starting and ending at the vertex, and whether it was open."""
    nrm = np.ascontiguousarray(normal, dtype=np.float64).reshape(3)
    vertex = _uint("vertex", vertex)
    count = ctypes.c_size_t()
    is_open = ctypes.c_uint8()
    rc = f.sk_slice_polyline(mesh._h, vertex, _dptr(nrm), None, 0, ctypes.byref(count), ctypes.byref(is_open))
    if rc != f.SK_ERR_BUFFER_TOO_SMALL:
        f.check(rc)
    pts = np.empty((count.value, 3))
    f.check(f.sk_slice_polyline(mesh._h, vertex, _dptr(nrm), _dptr(pts), count.value, ctypes.byref(count), ctypes.byref(is_open)))
    return pts, bool(is_open.value)


def _flag(x):
    return int(bool(x))


# segment()'s options: keyword → (SegmentParams field, conversion). None keeps the default.
_SEGMENT_OPTIONS = {
    "area_fraction": ("area_fraction", float),
    "min_part": ("min_part", float),
    "max_parts": ("max_parts", lambda v: _uint("max_parts", v)),
    "radius": ("radius", float),
    "salience_gap": ("salience_gap", _flag),
    "slices": ("slices", lambda v: _uint("slices", v)),
    "retry_area_fraction": ("retry_area_fraction", float),
    "min_thickness_step": ("min_thickness_step", float),
    "refined_msp": ("refined_msp", _flag),
    "min_part_width": ("min_part_width", float),
    "min_boundary_concavity": ("min_boundary_concavity_deg", float),
    "keep_thickness_step": ("keep_thickness_step", float),
    "slice_closing": ("slice_closing", _flag),
    "coarse_step": ("coarse_step", float),
    "core_and_limbs": ("core_and_limbs", _flag),
    "coarse_area_fraction": ("coarse_area_fraction", float),
}


def segment(mesh, levels=3, progress=None, **options):
    """Hierarchical part segmentation: ``{"levels": [labels per face, …], "tree": [part, …]}``
    (labels are uint32 arrays, one per level, coarsest first).

    Options (each as the CLI's ``slicekit segment`` switch of the same name; None or absent =
    the default): ``area_fraction`` (0.25), ``min_part`` (0.005), ``max_parts`` (0 = no limit),
    ``radius`` (3 mean edge lengths), ``salience_gap`` (False), ``slices`` (8),
    ``retry_area_fraction`` (0.30, 0 = never), ``min_thickness_step`` (0.03), ``refined_msp``
    (False), ``min_part_width`` (2), ``min_boundary_concavity`` (3 degrees),
    ``keep_thickness_step`` (0.5), ``slice_closing`` (True), ``coarse_step`` (0.25, 0 = level 1
    as split top-down), ``core_and_limbs`` (True: level 1 = the body and its limbs) and
    ``coarse_area_fraction`` (0.35: level 1's boundaries found at this area fraction and 0.05
    above it; 0 = at ``area_fraction``)."""
    unknown = sorted(set(options) - set(_SEGMENT_OPTIONS))
    if unknown:
        raise TypeError(f"segment() got unknown option(s) {', '.join(unknown)}; known: {', '.join(_SEGMENT_OPTIONS)}")
    p = f.sk_segment_params_default()
    p.levels = _uint("levels", levels)
    for key, value in options.items():
        if value is not None:
            field, conv = _SEGMENT_OPTIONS[key]
            setattr(p, field, conv(value))
    cb = _progress(progress)
    p.progress = cb
    h = ctypes.c_void_p()
    rc = f.sk_segment(mesh._h, ctypes.byref(p), ctypes.byref(h))
    if getattr(cb, "errors", None):
        raise cb.errors[0]
    f.check(rc)
    try:
        out = []
        for level in range(f.sk_segmentation_level_count(h)):
            lab = np.empty(mesh.n_faces, dtype=np.uint32)
            f.check(f.sk_segmentation_labels(h, level, lab.ctypes.data_as(f.c_u32_p), lab.size))
            out.append(lab)
        tree = json.loads(f.sk_segmentation_tree_json(h).decode())
    finally:
        f.sk_segmentation_free(h)
    return {"levels": out, "tree": tree}


def skeleton(
    mesh,
    salience=None,
    smoothing=False,
    progress=None,
    retrace=False,
    chord=None,
    node_fraction=None,
    merge_junctions=None,
    tips=None,
    parts=False,
):
    """Curve skeleton: ``{"positions": (k, 3), "radius": (k,), "msp": (k,), "edges": (e, 2),
    "vertex_to_node": (n,), "branches": [[node ids], …], "node_branch": (k,)}`` — each node's
    branch in ``branches`` (-1 at a junction), so ``node_branch[vertex_to_node]`` is the
    skeleton-to-surface map by branch. ``retrace``: chains retraced along
    the surface and smoothed (clean curves, same topology). ``chord``: chord-deferral ratio
    (default 1; 0 = the thesis's swap order only, the tangled skeleton of earlier versions).
    ``node_fraction``: dense nodes, the fraction of the pruned nodes along each kept edge put
    back on it, in (0, 1] (default 0.25: a node for about four surface vertices).
    ``merge_junctions``: junctions closer than this many ball radii along the skeleton become one
    (default 0.2; 0 = never). ``tips``: keep this many tips instead of using ``salience``
    (branches removed least salient first until ``tips`` are left; 0 or None = off). ``parts``:
    one branch per limb of the segmentation (body + limbs, as :func:`segment`'s level 1) instead
    of ``salience`` and ``tips`` — the same tip count in every pose of a shape; about 1.5× the time."""
    p = f.sk_skeleton_params_default()
    if salience is not None:
        p.salience = float(salience)
    if chord is not None:
        p.chord = float(chord)
    if node_fraction is not None:
        p.node_fraction = float(node_fraction)
    if merge_junctions is not None:
        p.merge_junctions = float(merge_junctions)
    if tips is not None:
        p.tips = _uint("tips", tips)
    p.smoothing = _flag(smoothing)
    p.retrace = _flag(retrace)
    p.parts = _flag(parts)
    cb = _progress(progress)
    p.progress = cb
    h = ctypes.c_void_p()
    rc = f.sk_skeleton(mesh._h, ctypes.byref(p), ctypes.byref(h))
    if getattr(cb, "errors", None):
        raise cb.errors[0]
    f.check(rc)
    return _take_skeleton(h, mesh.n_vertices)


def _take_skeleton(h, n_vertices):
    """The dict of :func:`skeleton` from a skeleton handle, which it frees."""
    try:
        k, e = f.sk_skeleton_node_count(h), f.sk_skeleton_edge_count(h)
        pos, rad, msp_ = np.empty((k, 3)), np.empty(k), np.empty(k)
        f.check(f.sk_skeleton_nodes(h, _dptr(pos), _dptr(rad), _dptr(msp_), k))
        edges = np.empty((e, 2), dtype=np.uint32)
        if e:
            f.check(f.sk_skeleton_edges(h, edges.ctypes.data_as(f.c_u32_p), edges.size))
        v2n = np.empty(n_vertices, dtype=np.uint32)
        f.check(f.sk_skeleton_vertex_to_node(h, v2n.ctypes.data_as(f.c_u32_p), v2n.size))
        branches = json.loads(f.sk_skeleton_branches_json(h).decode())
        node_branch = np.empty(k, dtype=np.int32)
        if k:
            f.check(f.sk_skeleton_node_branches(h, node_branch.ctypes.data_as(ctypes.POINTER(ctypes.c_int32)), k))
    finally:
        f.sk_skeleton_free(h)
    return {
        "positions": pos,
        "radius": rad,
        "msp": msp_,
        "edges": edges,
        "vertex_to_node": v2n,
        "branches": branches,
        "node_branch": node_branch,
    }


def transfer_skeleton(reference, from_mesh, to_mesh):
    """The skeleton ``reference`` of ``from_mesh`` (a :func:`skeleton` dict, or one read from
    ``slicekit skeleton -o`` JSON) carried to ``to_mesh``, another pose of the same mesh (the
    same vertices and faces): the same nodes, edges, branches and vertex map, each node moved
    with the slice of the surface around it — one rig for every pose. Returns a
    :func:`skeleton` dict with ``"report"``: how many nodes were carried by their slice
    (``sliced``), by their region's rotation (``fitted``) or by its move alone
    (``translated``)."""
    if not isinstance(from_mesh, Mesh) or not isinstance(to_mesh, Mesh):
        raise TypeError("from_mesh and to_mesh must be slicekit.Mesh")
    try:
        if "nodes" in reference:  # the CLI's JSON
            nodes = reference["nodes"]
            doc = {
                "nodes": [{"p": [float(c) for c in n["p"]], "r": float(n["r"]), "msp": float(n["msp"])} for n in nodes],
                "edges": [[int(a), int(b)] for a, b in reference["edges"]],
            }
        else:
            pos = np.asarray(reference["positions"], dtype=float).reshape(-1, 3)
            rad = np.asarray(reference["radius"], dtype=float).reshape(-1)
            msp_ = np.asarray(reference["msp"], dtype=float).reshape(-1)
            doc = {
                "nodes": [{"p": p.tolist(), "r": float(r), "msp": float(m)} for p, r, m in zip(pos, rad, msp_)],
                "edges": np.asarray(reference["edges"], dtype=np.int64).reshape(-1, 2).tolist(),
            }
        doc["vertex_to_node"] = np.asarray(reference["vertex_to_node"], dtype=np.int64).reshape(-1).tolist()
        doc["branches"] = [[int(x) for x in b] for b in reference["branches"]]
    except (KeyError, TypeError, ValueError) as e:
        raise ValueError(f"not a skeleton (positions or nodes, edges, vertex_to_node, branches): {e}") from None
    ref = ctypes.c_void_p()
    f.check(f.sk_skeleton_from_json(json.dumps(doc).encode(), from_mesh.n_vertices, ctypes.byref(ref)))
    try:
        rep = f.TransferReport()
        h = ctypes.c_void_p()
        f.check(f.sk_skeleton_transfer(ref, from_mesh._h, to_mesh._h, ctypes.byref(rep), ctypes.byref(h)))
    finally:
        f.sk_skeleton_free(ref)
    out = _take_skeleton(h, to_mesh.n_vertices)
    out["report"] = {"sliced": rep.sliced, "fitted": rep.fitted, "translated": rep.translated}
    return out


def _take_pm_mesh(h, with_uvs):
    try:
        v, n = f.sk_pm_mesh_vertex_count(h), f.sk_pm_mesh_face_count(h)
        pos = np.empty((v, 3))
        tri = np.empty((n, 3), dtype=np.uint32)
        ids = np.empty(v, dtype=np.uint32)
        f.check(f.sk_pm_mesh_positions(h, _dptr(pos), pos.size))
        f.check(f.sk_pm_mesh_triangles(h, tri.ctypes.data_as(f.c_u32_p), tri.size))
        f.check(f.sk_pm_mesh_orig_ids(h, ids.ctypes.data_as(f.c_u32_p), ids.size))
        out = {"vertices": pos, "faces": tri, "orig_id": ids}
        if with_uvs:  # carried through the collapses (the attribute metric)
            uv = np.empty((v, 2))
            f.check(f.sk_pm_mesh_uvs(h, _dptr(uv), uv.size))
            out["uvs"] = uv
    finally:
        f.sk_pm_mesh_free(h)
    return out


class ProgressiveMesh:
    """QEM progressive mesh: build once (``ProgressiveMesh(mesh)``), then extract any size,
    weighted or not, and refine locally. Results are dicts ``{"vertices", "faces", "orig_id"}``;
    ``orig_id[i]`` is the original vertex output vertex ``i`` descends from. With
    ``metric="attr"`` (``uvs``: one (u, v) per vertex) they also hold ``"uvs"``, the UVs
    carried through the collapses."""

    def __init__(self, mesh, progress=None, uvs=None, metric="qem", _handle=None):
        self._mesh = mesh
        self._attr = metric == "attr"  # extracted meshes then carry "uvs"
        if _handle is not None:
            self._h = _handle
            return
        if metric not in ("qem", "attr"):
            raise ValueError("metric must be 'qem' or 'attr'")
        p = f.sk_pm_params_default()
        p.metric = 1 if metric == "attr" else 0
        cb = _progress(progress)
        p.progress = cb
        h = ctypes.c_void_p()
        uv = None if uvs is None else np.ascontiguousarray(uvs, dtype=np.float64).ravel()
        rc = f.sk_pm_build(mesh._h, ctypes.byref(p), None if uv is None else _dptr(uv), 0 if uv is None else uv.size, ctypes.byref(h))
        if getattr(cb, "errors", None):
            raise cb.errors[0]
        f.check(rc)
        self._h = h

    def __del__(self):
        h = getattr(self, "_h", None)
        if h:
            f.sk_pm_free(h)
            self._h = None

    @property
    def collapses(self):
        return int(f.sk_pm_collapse_count(self._h))

    def extract(self, faces, scheme="none", weights=None, region=None, omega=1.0, schedule="exact", progress=None):
        """The mesh with ``faces`` faces. ``scheme``: "none" (cheap re-extraction), "uniform"
        (``region`` vertex ids weighted by ``omega``), "nonuniform" (``weights`` ≥ 1 per vertex)
        or "kho-garland" (the quadric-scaling baseline)."""
        if scheme not in f.SCHEMES or schedule not in f.SCHEDULES:
            raise ValueError(f"scheme must be one of {sorted(f.SCHEMES)}, schedule one of {sorted(f.SCHEDULES)}")
        p = f.sk_pm_extract_params_default()
        p.target_faces = _uint("faces", faces, 64)
        p.scheme = f.SCHEMES[scheme]
        p.schedule = f.SCHEDULES[schedule]
        p.omega = float(omega)
        keep = []
        if weights is not None:
            w = np.ascontiguousarray(weights, dtype=np.float64)
            keep.append(w)
            p.weights, p.weights_len = _dptr(w), w.size
        if region is not None:
            r = _ids("region", region)
            keep.append(r)
            p.region, p.region_len = r.ctypes.data_as(f.c_u32_p), r.size
        cb = _progress(progress)
        p.progress = cb
        h = ctypes.c_void_p()
        rc = f.sk_pm_extract(self._h, ctypes.byref(p), ctypes.byref(h))
        if getattr(cb, "errors", None):
            raise cb.errors[0]
        f.check(rc)
        return _take_pm_mesh(h, self._attr)

    def refine(self, faces, selected, splits=None):
        """Local refinement: the mesh at ``faces`` faces with up to ``splits`` vertex splits at the
        selected original vertices, the face count kept."""
        sel = _ids("selected", selected)
        h = ctypes.c_void_p()
        n = sel.size if splits is None else _uint("splits", splits, 64)
        f.check(f.sk_pm_refine(self._h, _uint("faces", faces, 64), sel.ctypes.data_as(f.c_u32_p), sel.size, n, ctypes.byref(h)))
        return _take_pm_mesh(h, self._attr)

    def save(self, path):
        f.check(f.sk_pm_save(self._h, str(path).encode()))

    @classmethod
    def load(cls, path, mesh):
        """A sequence saved by :meth:`save`; ``mesh`` is the mesh it was built from."""
        h = ctypes.c_void_p()
        f.check(f.sk_pm_load(str(path).encode(), mesh._h, ctypes.byref(h)))
        return cls(mesh, _handle=h)


#: `repair` leaves holes open when their patches would be more than this fraction of the area.
MAX_PATCH_FRACTION = 0.25


def repair(mesh, weld=0.0, split_non_manifold=True, fill_holes=64, orient=True, patch="refined"):
    """``(mesh, report)``: ``mesh`` made usable by every algorithm, as far as the library's
    repairs go, in this order: open seams welded (``weld`` = the distance, 0 exactly, ``None``
    off; see :meth:`Mesh.welded`), non-manifold edges and vertices split, boundary loops of at
    most ``fill_holes`` edges closed by ``patch`` patches (see :meth:`Mesh.filled`; 0 = none;
    left open when the patches would be over ``MAX_PATCH_FRACTION`` of the surface, as for a
    grid), faces oriented, closed parts
    outward (skipped for a one-sided part). ``report["source"][i]`` is the input vertex that
    output vertex ``i`` stands for (-1: a vertex inside a hole's patch), so per-vertex data follow with
    ``data[source]``, and ``report["vertex_of"][v]`` is input vertex ``v``'s output vertex, so
    per-vertex results come back with ``result[vertex_of]``; the rest of ``report`` counts
    what each step did."""
    n_in = mesh.n_vertices
    source = np.arange(n_in, dtype=np.int64)
    vertex_of = np.arange(n_in, dtype=np.int64)
    rep = {"welded": 0, "split_copies": 0, "holes_filled": 0, "patch_fraction": 0.0, "faces_flipped": 0, "one_sided": False}
    m = mesh
    if weld is not None and m.topology()["boundary_edges"]:
        w, to = m.welded(weld)
        kept = np.full(w.n_vertices, n_in, dtype=np.int64)
        np.minimum.at(kept, to.astype(np.int64), np.arange(n_in))  # each output vertex: its lowest input vertex
        rep["welded"], m, source, vertex_of = n_in - w.n_vertices, w, source[kept], to.astype(np.int64)
    topo = m.topology()
    if split_non_manifold and (topo["non_manifold_edges"] or topo["non_manifold_vertices"]):
        m, copied = m.split_non_manifold()
        rep["split_copies"], source = len(copied), np.concatenate([source, source[copied]])
    if fill_holes and m.topology()["boundary_edges"]:
        g, filled = m.filled(fill_holes, patch=patch, max_area_fraction=MAX_PATCH_FRACTION)
        rep["patch_fraction"] = filled["patch_area_fraction"]
        if filled["holes"]:
            rep["holes_filled"], source = filled["holes"], np.concatenate([source, np.full(g.n_vertices - m.n_vertices, -1)])
            m = g
    if orient and not m.topology()["non_manifold_edges"]:
        try:
            m, rep["faces_flipped"] = m.oriented(outward=True)
        except f.SliceKitError as e:  # one-sided (Möbius-like): leave the orientation as it is
            if e.code != f.SK_ERR_INVALID_MESH:
                raise
            rep["one_sided"] = True
    rep["source"], rep["vertex_of"] = source, vertex_of
    rep.update({k: m.topology()[k] for k in ("boundary_edges", "non_manifold_edges", "genus")})
    return m, rep
