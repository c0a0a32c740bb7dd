#!/usr/bin/env bash
# Screenshots of the plugin inside Debian 12's MeshLab 2020.09 GUI for the README
# (docs/meshlab_*.png). Not part of CI: needs xdotool and imagemagick besides
# Xvfb, and clicks at fixed positions of MeshLab's default layout.
# Usage: meshlab_plugin/tests/meshlab_shots.sh MESH.off   (after build.sh 2020.09)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
root=$(cd "$here/.." && pwd)
mesh=${1:?usage: meshlab_shots.sh MESH}
prefix=$root/target/ml-shots
bash "$here/install_2020.sh" --prefix "$prefix" >/dev/null
export DISPLAY=:77
Xvfb "$DISPLAY" -screen 0 1400x900x24 >/dev/null 2>&1 &
xvfb=$!
trap 'kill $xvfb 2>/dev/null || true; pkill -f "$prefix/bin/meshlab" || true' EXIT
sleep 1
"$prefix/bin/meshlab" "$mesh" >/dev/null 2>&1 &
sleep 6
win=$(xdotool search --name "MeshLab 2020" | head -1)
xdotool windowsize --sync "$win" 1400 900
sleep 2
shot() { import -window root "$1"; }
# Filters ▸ Quality Measure and Computations: the SliceKit entries.
xdotool mousemove 120 10 click 1
sleep 1
xdotool mousemove 240 262 click 1
sleep 1
shot "$root/docs/meshlab_menu.png"
# Its MSP Hierarchical Segmentation entry, applied with the defaults.
xdotool mousemove 640 512 click 1
sleep 2
xdotool mousemove 220 370 click 1
sleep 3
shot "$root/docs/meshlab_segmentation.png"
convert "$root/docs/meshlab_menu.png" -crop 980x900+0+0 +repage "$root/docs/meshlab_menu.png"
echo "wrote docs/meshlab_menu.png docs/meshlab_segmentation.png"
