#!/usr/bin/env bash
# Builds the Blender add-on: stages blender_addon/slicekit_addon with the
# bundled `slicekit` package and libslicekit.so into target/blender/, then
#   target/blender/dist/slicekit_addon-<version>.zip         extension (Blender 4.2+)
#   target/blender/dist/slicekit_addon-legacy-<version>.zip  legacy add-on (3.4+)
# The extension zip needs Blender's blender_ext.py (from the bpy wheel in
# target/bpyenv, or $BLENDER_EXT); without it only the legacy zip is built.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p slicekit-ffi
stage=target/blender/slicekit_addon
dist=target/blender/dist
rm -rf "$stage" && mkdir -p "$stage" "$dist"
cp blender_addon/slicekit_addon/*.py blender_addon/slicekit_addon/blender_manifest.toml "$stage/"
mkdir -p "$stage/slicekit/_lib"
cp blender_addon/python/slicekit/*.py "$stage/slicekit/"
cp target/release/libslicekit.so "$stage/slicekit/_lib/"
version=$(sed -n 's/^version = "\(.*\)"/\1/p' blender_addon/slicekit_addon/blender_manifest.toml)
(cd target/blender && rm -f "dist/slicekit_addon-legacy-$version.zip" && python3 - "$version" <<'PY'
import sys, zipfile, pathlib
v = sys.argv[1]
with zipfile.ZipFile(f"dist/slicekit_addon-legacy-{v}.zip", "w", zipfile.ZIP_DEFLATED) as z:
    for p in sorted(pathlib.Path("slicekit_addon").rglob("*")):
        if p.is_file() and "__pycache__" not in p.parts and p.name != "blender_manifest.toml":
            z.write(p)
PY
)
ext=${BLENDER_EXT:-$(ls target/bpyenv/lib/python3.*/site-packages/bpy/*/scripts/addons_core/bl_pkg/cli/blender_ext.py 2>/dev/null | head -1)}
if [ -n "$ext" ] && [ -f "$ext" ]; then
  python3 "$ext" build --source-dir "$stage" --output-dir "$dist" > target/blender/ext-build.log \
    || { cat target/blender/ext-build.log >&2; exit 1; }
else
  echo "build.sh: blender_ext.py not found (pip install 'bpy==4.5.*' into target/bpyenv); extension zip not built" >&2
fi
ls "$dist"
