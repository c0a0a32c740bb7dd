"""SliceKit for Blender: MSP colours, part segments, a skeleton armature and
weight-painted simplification, from the SliceKit Rust core (bundled
``slicekit`` package + ``libslicekit.so``).

Works as an extension (Blender 4.2+) and as a legacy add-on (3.4+); every
operator is undo-safe, reports bad input in the UI, and changes nothing when
it fails.
"""

bl_info = {
    "name": "SliceKit",
    "author": "SliceKit developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > SliceKit, and Object menu",
    "description": "Slice-driven shape analysis: MSP, segments, skeleton, weighted simplification",
    "category": "Mesh",
}

from . import operators  # noqa: E402  (relative: the extension package is bl_ext.<repo>.slicekit_addon)


def register():
    operators.register()


def unregister():
    operators.unregister()
