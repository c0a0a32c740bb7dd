#!/usr/bin/env bash
# Builds the SliceKit MeshLab plugin:
#   meshlab_plugin/build.sh 2025.07   → build-2025.07/libfilter_slicekit.so (pymeshlab 2025.7, MeshLab 2022+)
#   meshlab_plugin/build.sh 2020.09   → build-2020.09/libfilter_slicekit.so (Debian 12's meshlab / meshlabserver)
# with libslicekit.so beside it (found through $ORIGIN).
# Environment: MESHLAB_SRC_DIR (a MeshLab source tree; fetched from Debian's
# source packages when unset), MESHLAB_COMMON_LIB (the host's libmeshlab-common.so;
# found in /usr/lib for 2020.09 and in pymeshlab for 2025.07), PYTHON (the
# interpreter with pymeshlab; default target/mlenv/bin/python, then python3).
set -euo pipefail
version=${1:?usage: build.sh 2025.07|2020.09}
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
case "$version" in 2025.07 | 2020.09) ;; *) echo "build.sh: unknown MeshLab version '$version' (2025.07 or 2020.09)" >&2; exit 2 ;; esac

for tool in cmake g++; do
  command -v "$tool" >/dev/null || { echo "build.sh: $tool not found (bash tests/setup.sh installs it)" >&2; exit 1; }
done

(cd "$root" && cargo build --release -q -p slicekit-ffi)
src=${MESHLAB_SRC_DIR:-$("$here/fetch_sources.sh" "$version")}

if [ -z "${MESHLAB_COMMON_LIB:-}" ]; then
  if [ "$version" = 2020.09 ]; then
    MESHLAB_COMMON_LIB=/usr/lib/x86_64-linux-gnu/meshlab/libmeshlab-common.so
    [ -f "$MESHLAB_COMMON_LIB" ] || { echo "build.sh: $MESHLAB_COMMON_LIB missing: apt-get install meshlab" >&2; exit 1; }
  else
    py=${PYTHON:-}
    [ -n "$py" ] || { [ -x "$root/target/mlenv/bin/python" ] && py=$root/target/mlenv/bin/python || py=python3; }
    pml=$("$py" -c 'import os, pymeshlab; print(os.path.dirname(pymeshlab.__file__))' 2>/dev/null) ||
      { echo "build.sh: pymeshlab not importable with $py: pip install pymeshlab==2025.7.post1 (or set MESHLAB_COMMON_LIB)" >&2; exit 1; }
    MESHLAB_COMMON_LIB=$pml/lib/libmeshlab-common.so
  fi
fi

out=$here/build-$version
cmake -S "$here/filter_slicekit" -B "$out" -DCMAKE_BUILD_TYPE=Release \
  -DSLICEKIT_MESHLAB_API="$version" -DMESHLAB_SRC_DIR="$src" -DMESHLAB_COMMON_LIB="$MESHLAB_COMMON_LIB" \
  -DSLICEKIT_LIB="$root/target/release/libslicekit.so" -DSLICEKIT_INCLUDE_DIR="$root/ffi/include" >/dev/null
if ! cmake --build "$out" -j"$(nproc)" > "$out/build.log" 2>&1; then
  grep -E "error|Error" "$out/build.log" | head -40 >&2
  echo "build.sh: the build failed (full log: $out/build.log)" >&2
  exit 1
fi
cp "$root/target/release/libslicekit.so" "$out/"
echo "$out/libfilter_slicekit.so"
