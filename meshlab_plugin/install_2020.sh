#!/usr/bin/env bash
# Makes the 2020.09 plugin (build-2020.09/) visible to Debian 12's MeshLab.
# MeshLab 2020.09 looks for plugins only in <exe dir>/../lib/x86_64-linux-gnu/meshlab/plugins
# (worked out from the resolved executable), so either
#   install_2020.sh --system      copy into /usr/lib/x86_64-linux-gnu/meshlab/plugins (root; the GUI sees it)
#   install_2020.sh --prefix DIR  a private prefix, nothing written to /usr: DIR/bin/meshlab and
#                                 DIR/bin/meshlabserver are copies of the system binaries (a symlink
#                                 would resolve back to /usr), the stock plugins are symlinked.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=$here/build-2020.09
sys_lib=/usr/lib/x86_64-linux-gnu/meshlab
[ -f "$build/libfilter_slicekit.so" ] || { echo "install_2020.sh: run meshlab_plugin/build.sh 2020.09 first" >&2; exit 1; }
[ -d "$sys_lib/plugins" ] || { echo "install_2020.sh: $sys_lib/plugins missing: apt-get install meshlab" >&2; exit 1; }
case "${1:-}" in
  --system)
    install -m 0644 "$build/libfilter_slicekit.so" "$build/libslicekit.so" "$sys_lib/plugins/"
    echo "installed into $sys_lib/plugins (remove libfilter_slicekit.so and libslicekit.so there to uninstall)"
    ;;
  --prefix)
    p=${2:?install_2020.sh --prefix DIR}
    mkdir -p "$p/bin" "$p/lib/x86_64-linux-gnu/meshlab/plugins"
    p=$(cd "$p" && pwd)
    for exe in meshlabserver meshlab; do
      [ -x "/usr/bin/$exe" ] && cp -f "/usr/bin/$exe" "$p/bin/$exe"
    done
    ln -sfn "$sys_lib/libmeshlab-common.so" "$p/lib/x86_64-linux-gnu/meshlab/libmeshlab-common.so"
    for so in "$sys_lib"/plugins/*.so; do
      ln -sfn "$so" "$p/lib/x86_64-linux-gnu/meshlab/plugins/$(basename "$so")"
    done
    # The plugin finds libslicekit.so beside itself ($ORIGIN): copy both.
    cp -f "$build/libfilter_slicekit.so" "$build/libslicekit.so" "$p/lib/x86_64-linux-gnu/meshlab/plugins/"
    echo "$p/bin/meshlabserver"
    ;;
  *)
    echo "usage: install_2020.sh --system | --prefix DIR" >&2
    exit 2
    ;;
esac
