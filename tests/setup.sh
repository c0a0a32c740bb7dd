#!/usr/bin/env bash
# Installs what SliceKit's build and tests need on Debian 12 (run as root, or
# with the packages already present). Idempotent; prints what it does.
set -euo pipefail

need_apt=()
# Packages the build and the cross-check harnesses use (grows with issues).
for pkg in build-essential pkg-config valgrind libcgal-dev libcgal-demo libeigen3-dev libgmp-dev libmpfr-dev libopenmesh-dev blender python3-numpy \
  meshlab qtbase5-dev libqt5opengl5-dev libglew-dev libglu1-mesa-dev cmake xvfb xauth dpkg-dev; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || need_apt+=("$pkg")
done
if [ ${#need_apt[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "setup: missing Debian packages: ${need_apt[*]} (run as root or install them)" >&2
    exit 1
  fi
  echo "setup: apt-get install ${need_apt[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get -o DPkg::Lock::Timeout=600 update -qq
  apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends "${need_apt[@]}"
fi

if ! command -v cargo >/dev/null 2>&1; then
  echo "setup: cargo not found. Install Rust >= 1.84 (rustup), then rerun." >&2
  exit 1
fi
for comp in rustfmt clippy; do
  if ! cargo "${comp/rustfmt/fmt}" --version >/dev/null 2>&1; then
    rustup component add "$comp" 2>/dev/null || { echo "setup: cargo $comp missing" >&2; exit 1; }
  fi
done
echo "setup: ok ($(cargo --version))"
