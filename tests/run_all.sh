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
