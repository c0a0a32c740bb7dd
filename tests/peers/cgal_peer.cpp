// CGAL reference harness for SliceKit's benchmarks and cross-checks.
// Built against Debian's libcgal-dev (header-only, CGAL 5.5) by build.sh.
//
//   cgal_peer sdf MESH.off [OUT.txt]            sdf_values (per face), prints sdf_seconds
//   cgal_peer segment MESH.off K [OUT.seg [LAMBDA]]  sdf + segmentation_from_sdf_values, K clusters, smoothing LAMBDA (default 0.26)
//   cgal_peer skeleton MESH.off [OUT.txt]       extract_mean_curvature_flow_skeleton
//   cgal_peer holes MESH.off OUT.off            triangulate_refine_and_fair_hole on every hole
//
// Output: `key value` lines on stdout. Timings cover the computation only.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/mesh_segmentation.h>
#include <CGAL/boost/graph/IO/polygon_mesh_io.h>
#ifdef SLICEKIT_WITH_SKELETON
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/extract_mean_curvature_flow_skeleton.h>
#endif
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <vector>

typedef CGAL::Exact_predicates_inexact_constructions_kernel K;
typedef CGAL::Surface_mesh<K::Point_3> Mesh;
typedef boost::graph_traits<Mesh>::face_descriptor face_descriptor;

static double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: cgal_peer sdf|segment|skeleton MESH.off [...]\n";
    return 2;
  }
  std::string mode = argv[1];
  Mesh mesh;
  if (!CGAL::IO::read_polygon_mesh(argv[2], mesh) || mesh.is_empty() || !CGAL::is_triangle_mesh(mesh)) {
    std::cerr << "cannot read a triangle mesh from " << argv[2] << "\n";
    return 1;
  }
  std::cout << "faces " << num_faces(mesh) << "\n";
  if (mode == "sdf" || mode == "segment") {
    auto sdf = mesh.add_property_map<face_descriptor, double>("f:sdf").first;
    double t0 = now();
    std::pair<double, double> mm = CGAL::sdf_values(mesh, sdf);
    double t1 = now();
    std::cout << "sdf_seconds " << (t1 - t0) << "\n";
    std::cout << "sdf_min " << mm.first << "\nsdf_max " << mm.second << "\n";
    if (mode == "sdf") {
      if (argc > 3) {
        std::ofstream out(argv[3]);
        out.precision(17);
        for (face_descriptor f : faces(mesh)) out << sdf[f] << "\n";
      }
      return 0;
    }
    if (argc < 4) {
      std::cerr << "segment needs K\n";
      return 2;
    }
    std::size_t k = std::strtoul(argv[3], nullptr, 10);
    auto seg = mesh.add_property_map<face_descriptor, std::size_t>("f:sid").first;
    double t2 = now();
    // LAMBDA "match": try a grid of smoothing strengths and keep the one whose
    // segment count is closest to K (CGAL's count depends strongly on it).
    std::string lam = argc > 5 ? argv[5] : "0.26";
    double lambda = 0.26;
    std::size_t n = 0;
    if (lam == "match") {
      const double grid[] = {0.5, 0.4, 0.3, 0.26, 0.22, 0.18, 0.15, 0.12, 0.1, 0.08, 0.06, 0.05, 0.04, 0.03, 0.02};
      std::size_t best = static_cast<std::size_t>(-1);
      for (double g : grid) {
        std::size_t c = CGAL::segmentation_from_sdf_values(mesh, sdf, seg, k, g);
        std::size_t d = c > k ? c - k : k - c;
        if (d < best) best = d, lambda = g;
      }
    } else {
      lambda = std::strtod(lam.c_str(), nullptr);
    }
    n = CGAL::segmentation_from_sdf_values(mesh, sdf, seg, k, lambda);
    std::cout << "lambda " << lambda << "\n";
    double t3 = now();
    std::cout << "segment_seconds " << (t3 - t2) << "\n";
    std::cout << "total_seconds " << (t3 - t0) << "\n";
    std::cout << "segments " << n << "\n";
    if (argc > 4) {
      std::ofstream out(argv[4]);
      for (face_descriptor f : faces(mesh)) out << seg[f] << "\n";
    }
    return 0;
  }
#ifdef SLICEKIT_WITH_SKELETON
  if (mode == "holes" && argc > 3) {
    // One border halfedge per hole, then each hole filled (Liepa's method,
    // CGAL's defaults: fairing with continuity 1); new elements are appended.
    typedef boost::graph_traits<Mesh>::halfedge_descriptor halfedge_descriptor;
    std::vector<halfedge_descriptor> holes;
    std::vector<bool> seen(num_halfedges(mesh), false);
    for (halfedge_descriptor h : halfedges(mesh)) {
      if (!is_border(h, mesh) || seen[h.idx()]) continue;
      holes.push_back(h);
      for (halfedge_descriptor g : CGAL::halfedges_around_face(h, mesh)) seen[g.idx()] = true;
    }
    std::size_t faired = 0, new_faces = 0, new_vertices = 0;
    double t0 = now();
    for (halfedge_descriptor h : holes) {
      std::vector<face_descriptor> fs;
      std::vector<boost::graph_traits<Mesh>::vertex_descriptor> vs;
      bool ok = std::get<0>(CGAL::Polygon_mesh_processing::triangulate_refine_and_fair_hole(
          mesh, h, std::back_inserter(fs), std::back_inserter(vs)));
      faired += ok;
      new_faces += fs.size();
      new_vertices += vs.size();
    }
    double t1 = now();
    std::cout << "holes_seconds " << (t1 - t0) << "\nholes " << holes.size() << "\nfaired " << faired
              << "\nfaces_added " << new_faces << "\nvertices_added " << new_vertices << "\n";
    std::ofstream out(argv[3]);
    out.precision(17);
    return CGAL::IO::write_OFF(out, mesh) ? 0 : 1;
  }
  if (mode == "skeleton") {
    typedef CGAL::Mean_curvature_flow_skeletonization<Mesh> Skeletonization;
    Skeletonization::Skeleton skeleton;
    double t0 = now();
    CGAL::extract_mean_curvature_flow_skeleton(mesh, skeleton);
    double t1 = now();
    std::cout << "skeleton_seconds " << (t1 - t0) << "\n";
    std::cout << "nodes " << num_vertices(skeleton) << "\nedges " << num_edges(skeleton) << "\n";
    if (argc > 3) {
      std::ofstream out(argv[3]);
      out.precision(17);
      for (auto v : CGAL::make_range(vertices(skeleton))) {
        const auto& p = skeleton[v].point;
        out << "v " << p.x() << " " << p.y() << " " << p.z() << "\n";
      }
      for (auto e : CGAL::make_range(edges(skeleton)))
        out << "l " << source(e, skeleton) + 1 << " " << target(e, skeleton) + 1 << "\n";
    }
    return 0;
  }
#endif
  std::cerr << "unknown mode " << mode << "\n";
  return 2;
}
