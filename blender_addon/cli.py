"""Run a SliceKit operator headless on a .blend, then save.

    blender -b in.blend --python-exit-code 1 --python blender_addon/cli.py -- \
        msp --object Suzanne --slices 8 --save out.blend
    blender -b in.blend --python-exit-code 1 --python blender_addon/cli.py -- \
        simplify --ratio 0.1 --vertex-group detail --weighting PAINTED --omega 3 --save out.blend
    python3 blender_addon/cli.py -- segment --blend in.blend --levels 3 --save out.blend   # bpy module

The add-on must be enabled (installed zip) or its folder given with --addon-dir
(a staged build: blender_addon/dist/addon). Options after the operator name are the
operator's properties (dashes or underscores; --no-<name> turns a boolean off); exit code 1
on any error.
"""

import argparse
import os
import sys

import bpy

OPS = ("msp", "sdf", "segment", "skeleton", "simplify", "refine")


def main(argv):
    ap = argparse.ArgumentParser(prog="cli.py")
    ap.add_argument("op", choices=OPS)
    ap.add_argument("--object", help="mesh object (default: the active one, else the first mesh)")
    ap.add_argument("--blend", help="open this .blend first (bpy module; blender -b takes it on its own command line)")
    ap.add_argument("--save", help="save the result to this .blend")
    ap.add_argument("--addon-dir", help="enable slicekit_addon from this folder (its parent is put on sys.path)")
    args, rest = ap.parse_known_args(argv)
    if args.blend:
        bpy.ops.wm.open_mainfile(filepath=os.path.abspath(args.blend))
    if args.addon_dir:
        import addon_utils

        sys.path.insert(0, os.path.abspath(args.addon_dir))
        addon_utils.enable("slicekit_addon", default_set=True)
    if not hasattr(bpy.ops, "slicekit") or not hasattr(bpy.ops.slicekit, args.op):
        print("error: the SliceKit add-on is not enabled (install the zip or pass --addon-dir)", file=sys.stderr)
        return 1
    ob = bpy.data.objects.get(args.object) if args.object else bpy.context.view_layer.objects.active
    if ob is None or ob.type != "MESH":
        ob = next((o for o in bpy.data.objects if o.type == "MESH"), None)
    if ob is None:
        print("error: no mesh object", file=sys.stderr)
        return 1
    for o in bpy.context.view_layer.objects:
        o.select_set(o == ob)
    bpy.context.view_layer.objects.active = ob
    # Remaining "--key value" pairs become operator properties, typed by the operator's RNA.
    op = getattr(bpy.ops.slicekit, args.op)
    props = op.get_rna_type().properties
    kw = {}
    it = iter(rest)
    for tok in it:
        if not tok.startswith("--"):
            print(f"error: unexpected argument {tok!r}", file=sys.stderr)
            return 1
        key = tok[2:].replace("-", "_")
        if key.startswith("no_") and key not in props and key[3:] in props and props[key[3:]].type == "BOOLEAN":
            kw[key[3:]] = False  # --no-body-and-limbs
            continue
        if key not in props:
            print(f"error: slicekit.{args.op} has no property {key!r}", file=sys.stderr)
            return 1
        p = props[key]
        if p.type == "BOOLEAN":
            kw[key] = True
            continue
        raw = next(it, None)
        if raw is None:
            print(f"error: --{key} needs a value", file=sys.stderr)
            return 1
        kw[key] = {"INT": int, "FLOAT": float}.get(p.type, str)(raw)
    try:
        result = op(**kw)
    except RuntimeError as e:
        print(f"error: {e}".strip(), file=sys.stderr)
        return 1
    if "FINISHED" not in result:
        return 1
    if args.save:
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args.save))  # relative paths are refused by 3.4
    print(f"slicekit.{args.op}: done on {ob.name}")
    return 0


if __name__ == "__main__":
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    sys.exit(main(argv))
