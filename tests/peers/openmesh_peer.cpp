// OpenMesh reference for SliceKit's simplification benchmark: the Decimater
// with ModQuadric (Garland-Heckbert error, collapses onto an endpoint) and
// ModNormalFlipping (no face normal turns by more than 90 degrees, as in
// SliceKit), decimating to a face count.
//
//   openmesh_peer decimate IN.off FACES OUT.off
// prints "decimate_seconds S", "faces F", "vertices V" (time excludes file I/O).
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModNormalFlippingT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

typedef OpenMesh::TriMesh_ArrayKernelT<> Mesh;

int main(int argc, char** argv) {
  if (argc != 5 || std::string(argv[1]) != "decimate") {
    std::fprintf(stderr, "usage: openmesh_peer decimate IN.off FACES OUT.off\n");
    return 2;
  }
  Mesh mesh;
  if (!OpenMesh::IO::read_mesh(mesh, argv[2])) {
    std::fprintf(stderr, "openmesh_peer: cannot read %s\n", argv[2]);
    return 1;
  }
  const long faces = std::strtol(argv[3], nullptr, 10);
  if (faces <= 0) {
    std::fprintf(stderr, "openmesh_peer: bad face count %s\n", argv[3]);
    return 1;
  }
  auto t0 = std::chrono::steady_clock::now();
  OpenMesh::Decimater::DecimaterT<Mesh> dec(mesh);
  OpenMesh::Decimater::ModQuadricT<Mesh>::Handle quadric;
  OpenMesh::Decimater::ModNormalFlippingT<Mesh>::Handle flipping;
  dec.add(quadric);
  dec.add(flipping);
  dec.module(flipping).set_max_normal_deviation(90.0);
  dec.initialize();
  dec.decimate_to_faces(0, static_cast<size_t>(faces));
  mesh.garbage_collection();
  double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!OpenMesh::IO::write_mesh(mesh, argv[4])) {
    std::fprintf(stderr, "openmesh_peer: cannot write %s\n", argv[4]);
    return 1;
  }
  std::printf("decimate_seconds %.6f\nfaces %zu\nvertices %zu\n", secs, mesh.n_faces(), mesh.n_vertices());
  return 0;
}
