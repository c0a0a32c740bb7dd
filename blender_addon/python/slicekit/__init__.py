"""SliceKit for Python: ctypes over the C ABI (``libslicekit``), numpy in and out.

bpy-free: usable from plain Python, trimesh, pymeshlab or Blender.

    import numpy as np, slicekit
    mesh = slicekit.Mesh(vertices, faces)          # (n, 3) float, (m, 3) int
    r = slicekit.msp(mesh, slices=8, refine=False) # dict of numpy arrays
    r["msp"], r["deviation"], r["normals"], r["centroids"], r["open"]

Errors raise :class:`SliceKitError` carrying the library's message and code.
"""

from ._ffi import SliceKitError, abi_version, library_path, version
from ._api import Mesh, ProgressiveMesh, msp, repair, sdf, segment, skeleton, slice_polyline, transfer_skeleton

__all__ = [
    "Mesh",
    "ProgressiveMesh",
    "SliceKitError",
    "abi_version",
    "library_path",
    "msp",
    "repair",
    "sdf",
    "segment",
    "skeleton",
    "slice_polyline",
    "transfer_skeleton",
    "version",
]
__version__ = "0.1.0"
