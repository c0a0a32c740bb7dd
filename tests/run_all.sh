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
echo "== Blender add-on: extension zip in a fresh bpy 4.5 profile, legacy zip in Debian's Blender 3.4"
[ -x target/bpyenv/bin/python ] || python3 -m venv target/bpyenv
target/bpyenv/bin/pip install -q --disable-pip-version-check 'bpy==4.5.*'
bash blender_addon/build.sh
mesh=rust-core/assets/triceratops.off
HOME=$(mktemp -d) target/bpyenv/bin/python blender_addon/tests/blender_run.py \
  target/blender/dist/slicekit_addon-0.1.0.zip "$mesh" target/blender/out
HOME=$(mktemp -d) target/bpyenv/bin/python blender_addon/cli.py -- segment --blend target/blender/out/slicekit_test.blend \
  --object triceratops --addon-dir target/blender --levels 2 --save target/blender/out/cli.blend
if command -v blender >/dev/null; then
  HOME=$(mktemp -d) blender -b --factory-startup --python-exit-code 1 --python blender_addon/tests/blender_run.py -- \
    target/blender/dist/slicekit_addon-legacy-0.1.0.zip "$mesh" > target/blender/blender34.log 2>&1 \
    || { cat target/blender/blender34.log; exit 1; }
  grep -E "blender-addon" target/blender/blender34.log
else
  echo "SKIP: Debian blender not installed"
fi
echo "== MeshLab plugin: built for 2025.07 and loaded into pymeshlab; built for 2020.09 and run by meshlabserver"
[ -x target/mlenv/bin/python ] || python3 -m venv target/mlenv
target/mlenv/bin/pip install -q --disable-pip-version-check 'pymeshlab==2025.7.post1' numpy pytest
target/mlenv/bin/python -m pytest -q -rs meshlab_plugin/tests
