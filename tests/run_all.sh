#!/usr/bin/env bash
# Every check CI runs: setup, formatting, lints, all tests (optimised test profile).
# Tests that need ../shared/data print SKIP lines when it is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tests/setup.sh
echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy --all-targets -- -D warnings"
cargo clippy --workspace --all-targets -q -- -D warnings
echo "== reference peers (CGAL, OpenMesh)"
bash tests/peers/build.sh
echo "== cargo test"
cargo test --workspace -- --show-output
echo "== C ABI: C test (plain, valgrind, ASan), C++ wrapper"
bash tests/c/run.sh
echo "== Python package slicekit (ctypes over the C ABI), pytest"
[ -x target/pyenv/bin/python ] || python3 -m venv target/pyenv
target/pyenv/bin/pip install -q --disable-pip-version-check numpy pytest
(cd blender_addon/python && ../../target/pyenv/bin/python -m pytest -q tests)
echo "== Blender add-on: built for glibc 2.28 (wheel, extension, legacy zip); pytest in bpy 4.5 and 5.x, Debian's Blender 3.4"
[ -x target/bpyenv/bin/python ] || python3 -m venv target/bpyenv
target/bpyenv/bin/pip install -q --disable-pip-version-check 'bpy==4.5.*' pytest
python3 blender_addon/build.py
ver=$(sed -n 's/^version = "\(.*\)"/\1/p' blender_addon/slicekit_addon/blender_manifest.toml)
py313=$(ls -d "${PYENV_ROOT:-$HOME/.pyenv}"/versions/3.13*/bin/python3.13 2>/dev/null | head -1 || true)
echo "== the slicekit wheel on its own ($("${py313:-python3}" -V)): the package tests against the installed wheel"
[ -x target/wheelenv/bin/python ] || "${py313:-python3}" -m venv target/wheelenv
target/wheelenv/bin/pip install -q --disable-pip-version-check --force-reinstall "blender_addon/dist/slicekit-$ver-py3-none-manylinux_2_28_x86_64.whl" pytest
(cd target && SLICEKIT_EXPECT_WHEEL=1 wheelenv/bin/python -m pytest -q -p no:cacheprovider ../blender_addon/python/tests)
export SLICEKIT_ADDON_ZIP=$PWD/blender_addon/dist/slicekit-$ver-linux-x64.zip
target/bpyenv/bin/python -m pytest -q -rs blender_addon/tests/test_in_blender.py
# bpy 5.x: the same wheel serves CPython 3.13 (bpy 5.3) when pyenv has it, else 5.0 on 3.11.
if [ -n "$py313" ]; then bpy5="5.3.*"; else bpy5="5.0.*"; fi
[ -x target/bpy5env/bin/python ] || "${py313:-python3}" -m venv target/bpy5env
target/bpy5env/bin/pip install -q --disable-pip-version-check "bpy==$bpy5" pytest
target/bpy5env/bin/python -m pytest -q -rs blender_addon/tests/test_in_blender.py
mesh=rust-core/assets/triceratops.off
HOME=$(mktemp -d) target/bpyenv/bin/python blender_addon/tests/blender_run.py "$SLICEKIT_ADDON_ZIP" "$mesh" target/blender/out > /dev/null
HOME=$(mktemp -d) target/bpyenv/bin/python blender_addon/cli.py -- segment --blend target/blender/out/slicekit_test.blend \
  --object triceratops --addon-dir blender_addon/dist/addon --levels 2 --no-body-and-limbs --coarse-step 0 --save target/blender/out/cli.blend
if command -v blender >/dev/null; then
  HOME=$(mktemp -d) blender -b --factory-startup --python-exit-code 1 --python blender_addon/tests/blender_run.py -- \
    "blender_addon/dist/slicekit-$ver-legacy.zip" "$mesh" > target/blender/blender34.log 2>&1 \
    || { cat target/blender/blender34.log; exit 1; }
  grep -E "blender-addon" target/blender/blender34.log
  # The extension's own folder also enables as a legacy add-on on 3.4 (its wheel unpacked on first import).
  rm -rf target/blender/ext34 && mkdir -p target/blender/ext34/slicekit_addon
  (cd target/blender/ext34/slicekit_addon && python3 -m zipfile -e "$SLICEKIT_ADDON_ZIP" .)
  HOME=$(mktemp -d) blender -b --factory-startup --python-exit-code 1 --python blender_addon/cli.py -- msp --object Cube \
    --addon-dir target/blender/ext34 --save target/blender/ext34/out.blend > target/blender/ext34.log 2>&1 \
    || { cat target/blender/ext34.log; exit 1; }
  grep -E "slicekit.msp: done" target/blender/ext34.log
  # The UI path: invoked from the 3D view in the 3.4 GUI under Xvfb, modal, Esc cancels.
  HOME=$(mktemp -d) timeout 600 xvfb-run -a -s "-screen 0 1280x720x24" blender --factory-startup --enable-event-simulate \
    --python blender_addon/tests/blender_gui_cancel.py -- "blender_addon/dist/slicekit-$ver-legacy.zip" > target/blender/gui34.log 2>&1 \
    || { cat target/blender/gui34.log; exit 1; }
  grep -E "blender-gui" target/blender/gui34.log
else
  echo "SKIP: Debian blender not installed"
fi
echo "== MeshLab plugin: built for 2025.07 and loaded into pymeshlab; built for 2020.09 and run by meshlabserver"
[ -x target/mlenv/bin/python ] || python3 -m venv target/mlenv
target/mlenv/bin/pip install -q --disable-pip-version-check 'pymeshlab==2025.7.post1' numpy pytest
target/mlenv/bin/python -m pytest -q -rs meshlab_plugin/tests
