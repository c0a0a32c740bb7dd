"""Loading libslicekit and declaring the C signatures of slicekit.h."""

import ctypes
import os
import sys
from pathlib import Path

ABI_VERSION = 7

SK_OK = 0
SK_ERR_NULL_POINTER = 1
SK_ERR_INVALID_ARGUMENT = 2
SK_ERR_INVALID_MESH = 3
SK_ERR_NON_MANIFOLD = 4
SK_ERR_CANCELLED = 5
SK_ERR_BUFFER_TOO_SMALL = 6
SK_ERR_IO = 7
SK_ERR_INTERNAL = 99

SK_REFINE_BACKTRACK = 0
SK_REFINE_SCAN = 1

SK_PATCH_REFINED = 0
SK_PATCH_FAN = 1


class SliceKitError(RuntimeError):
    """An error reported by the SliceKit library: ``code`` and message."""

    def __init__(self, code, message):
        super().__init__(message)
        self.code = code


class Cancelled(SliceKitError):
    """The progress callback asked to stop."""


PROGRESS = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_float)


class MspParams(ctypes.Structure):
    _fields_ = [
        ("struct_size", ctypes.c_uint32),
        ("slices", ctypes.c_uint32),
        ("refine", ctypes.c_int),
        ("refine_search", ctypes.c_int),
        ("progress", PROGRESS),
        ("progress_user", ctypes.c_void_p),
    ]


class SdfParams(ctypes.Structure):
    _fields_ = [
        ("struct_size", ctypes.c_uint32),
        ("rays", ctypes.c_uint32),
        ("cone_degrees", ctypes.c_double),
        ("progress", PROGRESS),
        ("progress_user", ctypes.c_void_p),
    ]


class SegmentParams(ctypes.Structure):
    _fields_ = [
        ("struct_size", ctypes.c_uint32),
        ("levels", ctypes.c_uint32),
        ("max_parts", ctypes.c_uint32),
        ("area_fraction", ctypes.c_double),
        ("min_part", ctypes.c_double),
        ("radius", ctypes.c_double),
        ("salience_gap", ctypes.c_int),
        ("slices", ctypes.c_uint32),
        ("retry_area_fraction", ctypes.c_double),
        ("min_thickness_step", ctypes.c_double),
        ("refined_msp", ctypes.c_int),
        ("min_part_width", ctypes.c_double),
        ("min_boundary_concavity_deg", ctypes.c_double),
        ("keep_thickness_step", ctypes.c_double),
        ("slice_closing", ctypes.c_int),
        ("coarse_step", ctypes.c_double),
        ("core_and_limbs", ctypes.c_int),
        ("coarse_area_fraction", ctypes.c_double),
        ("progress", PROGRESS),
        ("progress_user", ctypes.c_void_p),
    ]


class SkeletonParams(ctypes.Structure):
    _fields_ = [
        ("struct_size", ctypes.c_uint32),
        ("salience", ctypes.c_double),
        ("smoothing", ctypes.c_int),
        ("retrace", ctypes.c_int),
        ("chord", ctypes.c_double),
        ("node_fraction", ctypes.c_double),
        ("merge_junctions", ctypes.c_double),
        ("tips", ctypes.c_uint32),
        ("parts", ctypes.c_int),
        ("progress", PROGRESS),
        ("progress_user", ctypes.c_void_p),
    ]


class FillParams(ctypes.Structure):
    _fields_ = [
        ("struct_size", ctypes.c_uint32),
        ("patch", ctypes.c_int),
        ("max_edges", ctypes.c_size_t),
        ("max_area_fraction", ctypes.c_double),
    ]


class Filled(ctypes.Structure):
    _fields_ = [
        ("holes", ctypes.c_size_t),
        ("left", ctypes.c_size_t),
        ("faces_added", ctypes.c_size_t),
        ("vertices_added", ctypes.c_size_t),
        ("patch_area_fraction", ctypes.c_double),
        ("too_large", ctypes.c_int),
        ("ambiguous", ctypes.c_int),
    ]


class PmParams(ctypes.Structure):
    _fields_ = [
        ("struct_size", ctypes.c_uint32),
        ("metric", ctypes.c_int),
        ("preserve_boundary", ctypes.c_int),
        ("progress", PROGRESS),
        ("progress_user", ctypes.c_void_p),
    ]


class PmExtractParams(ctypes.Structure):
    _fields_ = [
        ("struct_size", ctypes.c_uint32),
        ("target_faces", ctypes.c_size_t),
        ("scheme", ctypes.c_int),
        ("schedule", ctypes.c_int),
        ("weights", ctypes.POINTER(ctypes.c_double)),
        ("weights_len", ctypes.c_size_t),
        ("region", ctypes.POINTER(ctypes.c_uint32)),
        ("region_len", ctypes.c_size_t),
        ("omega", ctypes.c_double),
        ("progress", PROGRESS),
        ("progress_user", ctypes.c_void_p),
    ]


SCHEMES = {"none": 0, "uniform": 1, "nonuniform": 2, "kho-garland": 3}
SCHEDULES = {"exact": 0, "all": 1}


def _candidates():
    env = os.environ.get("SLICEKIT_LIB")
    if env:
        yield Path(env)
    here = Path(__file__).resolve().parent
    yield here / "_lib" / "libslicekit.so"
    # a source checkout: blender_addon/python/slicekit -> target/release
    for up in here.parents:
        yield up / "target" / "release" / "libslicekit.so"


def _load():
    tried = []
    for p in _candidates():
        if p.is_file():
            lib = ctypes.CDLL(str(p))
            return lib, p
        tried.append(str(p))
    raise ImportError("libslicekit.so not found (set SLICEKIT_LIB); tried: " + ", ".join(tried[:4]))


_lib, _path = _load()

c_double_p = ctypes.POINTER(ctypes.c_double)
c_u32_p = ctypes.POINTER(ctypes.c_uint32)
c_u8_p = ctypes.POINTER(ctypes.c_uint8)
c_size_p = ctypes.POINTER(ctypes.c_size_t)


def _sig(name, restype, *argtypes):
    f = getattr(_lib, name)
    f.restype = restype
    f.argtypes = list(argtypes)
    return f


sk_abi_version = _sig("sk_abi_version", ctypes.c_uint32)
sk_version = _sig("sk_version", ctypes.c_char_p)
sk_last_error = _sig("sk_last_error", ctypes.c_char_p)
sk_mesh_from_arrays = _sig(
    "sk_mesh_from_arrays", ctypes.c_int, c_double_p, ctypes.c_size_t, c_u32_p, ctypes.c_size_t, ctypes.POINTER(ctypes.c_void_p)
)
sk_mesh_load = _sig("sk_mesh_load", ctypes.c_int, ctypes.c_char_p, ctypes.POINTER(ctypes.c_void_p))
sk_mesh_free = _sig("sk_mesh_free", None, ctypes.c_void_p)
sk_mesh_vertex_count = _sig("sk_mesh_vertex_count", ctypes.c_size_t, ctypes.c_void_p)
sk_mesh_face_count = _sig("sk_mesh_face_count", ctypes.c_size_t, ctypes.c_void_p)
sk_mesh_face_origin = _sig("sk_mesh_face_origin", ctypes.c_int, ctypes.c_void_p, c_u32_p, ctypes.c_size_t)
sk_mesh_topology = _sig(
    "sk_mesh_topology", ctypes.c_int, ctypes.c_void_p, c_size_p, c_size_p, c_size_p, ctypes.POINTER(ctypes.c_int64)
)
sk_mesh_non_manifold_vertices = _sig("sk_mesh_non_manifold_vertices", ctypes.c_size_t, ctypes.c_void_p)
sk_mesh_inconsistent_edges = _sig("sk_mesh_inconsistent_edges", ctypes.c_size_t, ctypes.c_void_p)
sk_mesh_positions = _sig("sk_mesh_positions", ctypes.c_int, ctypes.c_void_p, c_double_p, ctypes.c_size_t)
sk_mesh_triangles = _sig("sk_mesh_triangles", ctypes.c_int, ctypes.c_void_p, c_u32_p, ctypes.c_size_t)
sk_mesh_orient = _sig(
    "sk_mesh_orient", ctypes.c_int, ctypes.c_void_p, ctypes.c_int, ctypes.POINTER(ctypes.c_void_p), c_size_p
)
sk_mesh_split_non_manifold = _sig("sk_mesh_split_non_manifold", ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(ctypes.c_void_p))
sk_mesh_copied_count = _sig("sk_mesh_copied_count", ctypes.c_size_t, ctypes.c_void_p)
sk_mesh_copied_from = _sig("sk_mesh_copied_from", ctypes.c_int, ctypes.c_void_p, c_u32_p, ctypes.c_size_t)
sk_mesh_fill_holes = _sig(
    "sk_mesh_fill_holes", ctypes.c_int, ctypes.c_void_p, ctypes.c_size_t, ctypes.POINTER(ctypes.c_void_p), c_size_p
)
sk_fill_params_default = _sig("sk_fill_params_default", FillParams)
sk_mesh_fill_holes_with = _sig(
    "sk_mesh_fill_holes_with",
    ctypes.c_int,
    ctypes.c_void_p,
    ctypes.POINTER(FillParams),
    ctypes.POINTER(ctypes.c_void_p),
    ctypes.POINTER(Filled),
)
sk_mesh_weld = _sig(
    "sk_mesh_weld", ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.POINTER(ctypes.c_void_p), c_u32_p, ctypes.c_size_t
)
sk_msp_params_default = _sig("sk_msp_params_default", MspParams)
sk_sdf_params_default = _sig("sk_sdf_params_default", SdfParams)
sk_msp = _sig("sk_msp", ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(MspParams), c_double_p, ctypes.c_size_t)
sk_msp_full = _sig(
    "sk_msp_full",
    ctypes.c_int,
    ctypes.c_void_p,
    ctypes.POINTER(MspParams),
    ctypes.c_size_t,
    c_double_p,
    c_double_p,
    c_double_p,
    c_double_p,
    c_u8_p,
)
sk_sdf = _sig("sk_sdf", ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(SdfParams), c_double_p, ctypes.c_size_t)
sk_slice_polyline = _sig(
    "sk_slice_polyline", ctypes.c_int, ctypes.c_void_p, ctypes.c_uint32, c_double_p, c_double_p, ctypes.c_size_t, c_size_p, c_u8_p
)

sk_segment_params_default = _sig("sk_segment_params_default", SegmentParams)
sk_segment = _sig("sk_segment", ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(SegmentParams), ctypes.POINTER(ctypes.c_void_p))
sk_segmentation_free = _sig("sk_segmentation_free", None, ctypes.c_void_p)
sk_segmentation_level_count = _sig("sk_segmentation_level_count", ctypes.c_size_t, ctypes.c_void_p)
sk_segmentation_labels = _sig("sk_segmentation_labels", ctypes.c_int, ctypes.c_void_p, ctypes.c_size_t, c_u32_p, ctypes.c_size_t)
sk_segmentation_tree_json = _sig("sk_segmentation_tree_json", ctypes.c_char_p, ctypes.c_void_p)

VP = ctypes.POINTER(ctypes.c_void_p)
sk_skeleton_params_default = _sig("sk_skeleton_params_default", SkeletonParams)
sk_skeleton = _sig("sk_skeleton", ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(SkeletonParams), VP)
sk_skeleton_free = _sig("sk_skeleton_free", None, ctypes.c_void_p)
sk_skeleton_node_count = _sig("sk_skeleton_node_count", ctypes.c_size_t, ctypes.c_void_p)
sk_skeleton_edge_count = _sig("sk_skeleton_edge_count", ctypes.c_size_t, ctypes.c_void_p)
sk_skeleton_nodes = _sig("sk_skeleton_nodes", ctypes.c_int, ctypes.c_void_p, c_double_p, c_double_p, c_double_p, ctypes.c_size_t)
sk_skeleton_edges = _sig("sk_skeleton_edges", ctypes.c_int, ctypes.c_void_p, c_u32_p, ctypes.c_size_t)
sk_skeleton_vertex_to_node = _sig("sk_skeleton_vertex_to_node", ctypes.c_int, ctypes.c_void_p, c_u32_p, ctypes.c_size_t)
sk_skeleton_node_branches = _sig("sk_skeleton_node_branches", ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(ctypes.c_int32), ctypes.c_size_t)
sk_skeleton_branches_json = _sig("sk_skeleton_branches_json", ctypes.c_char_p, ctypes.c_void_p)
sk_skeleton_from_json = _sig("sk_skeleton_from_json", ctypes.c_int, ctypes.c_char_p, ctypes.c_size_t, VP)


class TransferReport(ctypes.Structure):
    _fields_ = [("sliced", ctypes.c_size_t), ("fitted", ctypes.c_size_t), ("translated", ctypes.c_size_t)]


sk_skeleton_transfer = _sig(
    "sk_skeleton_transfer", ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.POINTER(TransferReport), VP
)

sk_pm_params_default = _sig("sk_pm_params_default", PmParams)
sk_pm_extract_params_default = _sig("sk_pm_extract_params_default", PmExtractParams)
sk_pm_build = _sig("sk_pm_build", ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(PmParams), c_double_p, ctypes.c_size_t, VP)
sk_pm_free = _sig("sk_pm_free", None, ctypes.c_void_p)
sk_pm_collapse_count = _sig("sk_pm_collapse_count", ctypes.c_size_t, ctypes.c_void_p)
sk_pm_extract = _sig("sk_pm_extract", ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(PmExtractParams), VP)
sk_pm_refine = _sig("sk_pm_refine", ctypes.c_int, ctypes.c_void_p, ctypes.c_size_t, c_u32_p, ctypes.c_size_t, ctypes.c_size_t, VP)
sk_pm_save = _sig("sk_pm_save", ctypes.c_int, ctypes.c_void_p, ctypes.c_char_p)
sk_pm_load = _sig("sk_pm_load", ctypes.c_int, ctypes.c_char_p, ctypes.c_void_p, VP)
sk_pm_mesh_free = _sig("sk_pm_mesh_free", None, ctypes.c_void_p)
sk_pm_mesh_vertex_count = _sig("sk_pm_mesh_vertex_count", ctypes.c_size_t, ctypes.c_void_p)
sk_pm_mesh_face_count = _sig("sk_pm_mesh_face_count", ctypes.c_size_t, ctypes.c_void_p)
sk_pm_mesh_positions = _sig("sk_pm_mesh_positions", ctypes.c_int, ctypes.c_void_p, c_double_p, ctypes.c_size_t)
sk_pm_mesh_triangles = _sig("sk_pm_mesh_triangles", ctypes.c_int, ctypes.c_void_p, c_u32_p, ctypes.c_size_t)
sk_pm_mesh_orig_ids = _sig("sk_pm_mesh_orig_ids", ctypes.c_int, ctypes.c_void_p, c_u32_p, ctypes.c_size_t)
sk_pm_mesh_uvs = _sig("sk_pm_mesh_uvs", ctypes.c_int, ctypes.c_void_p, c_double_p, ctypes.c_size_t)

if sk_abi_version() != ABI_VERSION:
    raise ImportError(f"{_path}: ABI version {sk_abi_version()}, this package needs {ABI_VERSION}")
# Each parameter struct here must have the library's layout (its size is the first field).
for _default, _cls in (
    (sk_msp_params_default, MspParams),
    (sk_sdf_params_default, SdfParams),
    (sk_segment_params_default, SegmentParams),
    (sk_skeleton_params_default, SkeletonParams),
    (sk_pm_params_default, PmParams),
    (sk_pm_extract_params_default, PmExtractParams),
    (sk_fill_params_default, FillParams),
):
    if _default().struct_size != ctypes.sizeof(_cls):
        raise ImportError(f"{_path}: {_cls.__name__} is {_default().struct_size} bytes in the library, {ctypes.sizeof(_cls)} here")


def check(rc):
    """Raises the library's error for a nonzero status."""
    if rc != SK_OK:
        msg = (sk_last_error() or b"").decode("utf-8", "replace")
        raise (Cancelled if rc == SK_ERR_CANCELLED else SliceKitError)(rc, msg)


def abi_version():
    return int(sk_abi_version())


def version():
    return sk_version().decode()


def library_path():
    return str(_path)


if sys.platform != "linux":  # pragma: no cover
    pass
