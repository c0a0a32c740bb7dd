#!/usr/bin/env bash
# Builds the reference peers into target/peers/ (skipped, with a message, when
# a library is missing; tests/setup.sh installs them on Debian 12).
set -euo pipefail
cd "$(dirname "$0")/../.."
out=target/peers
mkdir -p "$out"
CXX=${CXX:-g++}
if [ -f /usr/include/CGAL/mesh_segmentation.h ]; then
  flags="-O2 -DNDEBUG -std=c++17 -DCGAL_DISABLE_GMP=0"
  extra=""
  if [ -d /usr/include/eigen3 ]; then flags="$flags -DSLICEKIT_WITH_SKELETON -DCGAL_EIGEN3_ENABLED -I/usr/include/eigen3"; fi
  if [ ! -x "$out/cgal_peer" ] || [ tests/peers/cgal_peer.cpp -nt "$out/cgal_peer" ]; then
    echo "peers: building cgal_peer (CGAL $(dpkg-query -W -f='${Version}' libcgal-dev 2>/dev/null || echo '?'))"
    $CXX $flags tests/peers/cgal_peer.cpp -o "$out/cgal_peer" -lgmp -lmpfr $extra
  fi
else
  echo "peers: CGAL headers not found, cgal_peer not built (apt-get install libcgal-dev libeigen3-dev)"
fi
if [ -f /usr/include/OpenMesh/Tools/Decimater/DecimaterT.hh ]; then
  if [ ! -x "$out/openmesh_peer" ] || [ tests/peers/openmesh_peer.cpp -nt "$out/openmesh_peer" ]; then
    echo "peers: building openmesh_peer (OpenMesh $(dpkg-query -W -f='${Version}' libopenmesh-dev 2>/dev/null || echo '?'))"
    $CXX -O2 -DNDEBUG -std=c++17 tests/peers/openmesh_peer.cpp -o "$out/openmesh_peer" -lOpenMeshTools -lOpenMeshCore
  fi
else
  echo "peers: OpenMesh headers not found, openmesh_peer not built (apt-get install libopenmesh-dev)"
fi
