#!/usr/bin/env bash
# Builds the C ABI and runs the C test: plain, under valgrind (no leaks, no
# invalid accesses) and with AddressSanitizer; compiles the C++ wrapper test.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -q -p slicekit-ffi -p slicekit-core
lib=target/release
out=target/c-tests
mkdir -p "$out"
mesh=rust-core/assets/triceratops.off
"$lib/slicekit" msp "$mesh" -o "$out/msp.csv"
"$lib/slicekit" segment "$mesh" -o "$out/seg.seg"
"$lib/slicekit" skeleton "$mesh" --json > "$out/skel.json"
"$lib/slicekit" simplify "$mesh" --faces 500 -o "$out/simp.off"
# Every segmentation switch away from its default (test_ffi sets the same).
"$lib/slicekit" segment "$mesh" --no-limbs --coarse-step 0.3 --no-slice-closing \
  --keep-thickness-step 0.4 --min-thickness-step 0 --min-part-width 1.5 \
  --min-boundary-concavity 2 --retry-area-fraction 0.35 --all-levels "$out/seg-options"
cc=${CC:-cc}
$cc -std=c99 -O1 -g -Wall -Wextra -Werror -Iffi/include tests/c/test_ffi.c -o "$out/test_ffi" \
  -L"$lib" -lslicekit -Wl,-rpath,"$PWD/$lib" -lm
echo "== C test (cdylib)"
"$out/test_ffi" "$mesh" "$out/msp.csv" "$out/seg.seg" "$out/skel.json" "$out/simp.off" "$out/seg-options"
if command -v valgrind >/dev/null; then
  echo "== C test under valgrind"
  SK_SKIP_CANCEL=1 RAYON_NUM_THREADS=2 valgrind -q --error-exitcode=1 --leak-check=full --show-possibly-lost=no --errors-for-leak-kinds=definite,indirect \
    "$out/test_ffi" "$mesh" "$out/msp.csv" "$out/seg.seg" "$out/skel.json" "$out/simp.off" "$out/seg-options"
else
  echo "SKIP: valgrind not installed"
fi
echo "== C test with AddressSanitizer (static library)"
$cc -std=c99 -O1 -g -fsanitize=address,undefined -fno-omit-frame-pointer -Iffi/include tests/c/test_ffi.c \
  -o "$out/test_ffi_asan" "$lib/libslicekit.a" -lm -lpthread -ldl
ASAN_OPTIONS=detect_leaks=1 "$out/test_ffi_asan" "$mesh" "$out/msp.csv" "$out/seg.seg" "$out/skel.json" "$out/simp.off" "$out/seg-options"
echo "== C++ wrapper (slicekit.hpp)"
${CXX:-c++} -std=c++17 -O1 -Wall -Wextra -Werror -Iffi/include tests/c/test_hpp.cpp -o "$out/test_hpp" \
  -L"$lib" -lslicekit -Wl,-rpath,"$PWD/$lib"
"$out/test_hpp" "$mesh"
echo "== README example (Embedding SliceKit), compiled as shown"
python3 - "$out/example.c" <<'PY'
import re, sys
readme = open("README.md").read()
block = re.search(r"## Embedding SliceKit.*?```c\n(.*?)```", readme, re.S).group(1)
open(sys.argv[1], "w").write(block)
PY
$cc -Iffi/include "$out/example.c" -L"$lib" -lslicekit -Wl,-rpath,"$PWD/$lib" -o "$out/example"
"$out/example" "$mesh"
