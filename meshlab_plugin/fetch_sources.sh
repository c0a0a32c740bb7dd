#!/usr/bin/env bash
# Fetches the MeshLab + vcglib source tree the plugin compiles against and
# prints its path. No Debian -dev package ships these headers; the source
# packages do (see ../shared/recipes/meshlab.md):
#   2020.09  Debian 12's meshlab 2020.09+dfsg1 (apt-get source, signed .dsc)
#   2025.07  the orig tarball of Debian sid's meshlab 2025.07~dfsg (pinned by sha256)
# A private apt configuration is used; the system's sources stay untouched.
# Usage: fetch_sources.sh 2020.09|2025.07 [DEST]   (DEST default: target/meshlab-src)
set -euo pipefail

version=${1:?usage: fetch_sources.sh 2020.09|2025.07 [DEST]}
here=$(cd "$(dirname "$0")" && pwd)
dest=${2:-$here/../target/meshlab-src}
mkdir -p "$dest"
dest=$(cd "$dest" && pwd)

SHA_2025=d22c98d362f2a284e481af8dbfc272b2222f5b9c67b3cf8bec57d1c3161886f4
TOP_2025=meshlab-dc48b91ae562756a6988048c5d5c7f1d2b687256

case "$version" in
  2020.09) tree=$dest/meshlab-2020.09+dfsg1 ;;
  2025.07) tree=$dest/$TOP_2025 ;;
  *) echo "fetch_sources: unknown MeshLab version '$version' (2020.09 or 2025.07)" >&2; exit 2 ;;
esac
if [ -f "$tree/.slicekit-ok" ]; then
  echo "$tree"
  exit 0
fi

# The Debian mirror this machine already uses (first URIs line of its sources).
uri=""
for f in /etc/apt/sources.list.d/debian.sources; do
  [ -f "$f" ] && uri=$(awk '/^URIs:/ {print $2; exit}' "$f")
done
if [ -z "$uri" ] && [ -f /etc/apt/sources.list ]; then
  uri=$(awk '$1 == "deb" && $0 !~ /security/ {for (i = 2; i <= NF; i++) if ($i ~ /:\/\//) {print $i; exit}}' /etc/apt/sources.list)
fi
[ -n "$uri" ] || { echo "fetch_sources: no Debian mirror found in /etc/apt sources" >&2; exit 1; }

apt_dir=$dest/apt
mkdir -p "$apt_dir/lists/partial" "$apt_dir/archives/partial"
key=/usr/share/keyrings/debian-archive-keyring.gpg
{
  echo "deb-src [signed-by=$key] $uri bookworm main"
  echo "deb-src [signed-by=$key] $uri sid main"
} > "$apt_dir/sources.list"
A=(-o "Dir::Etc::sourcelist=$apt_dir/sources.list" -o "Dir::Etc::sourceparts=-"
   -o "Dir::State::lists=$apt_dir/lists" -o "Dir::Cache::archives=$apt_dir/archives")
if [ ! -f "$apt_dir/.updated" ]; then
  apt-get "${A[@]}" -qq update >&2
  touch "$apt_dir/.updated"
fi

cd "$dest"
case "$version" in
  2020.09)
    # apt verifies the signed .dsc and every file's checksum.
    apt-get "${A[@]}" -qq source meshlab/bookworm >&2
    [ -d "$tree/vcglib/vcg" ] || { echo "fetch_sources: $tree has no vcglib" >&2; exit 1; }
    ;;
  2025.07)
    tarball=meshlab_2025.07~dfsg.orig.tar.xz
    if [ ! -f "$tarball" ]; then
      # Only the orig tarball is still downloadable (the .dsc 404s, so apt exits 100).
      apt-get "${A[@]}" -qq source --download-only meshlab/sid >&2 || true
    fi
    [ -f "$tarball" ] || { echo "fetch_sources: $tarball did not download (sid moved on?)" >&2; exit 1; }
    got=$(sha256sum "$tarball" | cut -d' ' -f1)
    if [ "$got" != "$SHA_2025" ]; then
      echo "fetch_sources: $tarball has sha256 $got, expected $SHA_2025" >&2
      exit 1
    fi
    tar xf "$tarball"
    [ -d "$tree/src/vcglib/vcg" ] || { echo "fetch_sources: $tree has no src/vcglib" >&2; exit 1; }
    ;;
esac
touch "$tree/.slicekit-ok"
echo "$tree"
