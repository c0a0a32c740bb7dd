// C++ wrapper test: RAII, exceptions carrying the library's message.
#include "slicekit.hpp"

#include <cmath>
#include <cstdio>

int main(int argc, char** argv) {
  int failed = 0, passed = 0;
  auto check = [&](bool c, const char* what) {
    if (c) {
      passed++;
    } else {
      failed++;
      std::fprintf(stderr, "FAIL %s\n", what);
    }
  };
  try {
    slicekit::Mesh bad({0, 0, 0, 1, 0, 0, 0, NAN, 0}, {0, 1, 2});
    check(false, "NaN must throw");
  } catch (const slicekit::Error& e) {
    check(e.code() == SK_ERR_INVALID_MESH && std::string(e.what()).find("non-finite") != std::string::npos, "NaN error");
  }
  {
    // A tetrahedron with face 1 flipped: oriented() turns it back.
    std::vector<double> pos{0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
    slicekit::Mesh t(pos, {0, 2, 1, 0, 3, 1, 0, 3, 2, 1, 2, 3});
    std::size_t flipped = 0;
    auto o = t.oriented(false, &flipped);
    auto tri = o.triangles();
    check(t.inconsistent_edges() == 3 && o.inconsistent_edges() == 0 && flipped == 1, "oriented");
    check(tri[3] == 0 && tri[4] == 1 && tri[5] == 3 && o.positions() == pos, "face 1 turned, positions kept");
    // Two tetrahedra sharing vertex 0: the split appends one copy of it.
    slicekit::Mesh bow({0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, -1, 0, 0, 0, -1, 0, 0, 0, -1},
                       {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3, 0, 4, 5, 0, 6, 4, 0, 5, 6, 4, 6, 5});
    std::vector<std::uint32_t> from;
    auto split = bow.split_non_manifold(&from);
    check(split.vertices() == 8 && from.size() == 1 && from[0] == 0, "split_non_manifold");
    // The bow tie's soup (each face its own corners) welds into the two tetrahedra: 8 vertices,
    // as the split made them (their tips only touch, no edge of one lies on the other's).
    std::vector<double> sp;
    std::vector<std::uint32_t> st;
    auto bp = bow.positions();
    for (std::uint32_t v : bow.triangles()) {
      st.push_back(std::uint32_t(st.size()));
      for (int c = 0; c < 3; c++) sp.push_back(bp[3 * v + c]);
    }
    std::vector<std::uint32_t> to;
    auto welded = slicekit::Mesh(sp, st).welded(0, &to);
    check(welded.vertices() == 8 && welded.faces() == 8 && to.size() == 24, "welded");
    // The open tetrahedron (face 1 2 3 missing, 37 % of the area): refused at the default limit,
    // closed without one.
    slicekit::Mesh open({0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 2, 1, 0, 1, 3, 0, 3, 2});
    SkFillParams fp = sk_fill_params_default();
    SkFilled rep{};
    check(open.fill_holes_with(fp, &rep).faces() == 3 && rep.too_large, "fill_holes_with: too large");
    fp.max_area_fraction = 1;
    auto closed = open.fill_holes_with(fp, &rep);
    check(rep.holes == 1 && closed.faces() == 3 + rep.faces_added && [&] { std::size_t b = 9; sk_mesh_topology(closed.get(), nullptr, &b, nullptr, nullptr); return b; }() == 0, "fill_holes_with");
  }
  if (argc > 1) {
    auto m = slicekit::Mesh::load(argv[1]);
    auto v = m.msp();
    auto full = m.msp_full();
    check(v.size() == m.vertices() && v == full.msp, "msp == msp_full.msp");
    auto pts = m.slice(0, {full.normals[0], full.normals[1], full.normals[2]});
    double len = 0;
    for (std::size_t i = 1; i < pts.size(); i++)
      len += std::sqrt(std::pow(pts[i][0] - pts[i - 1][0], 2) + std::pow(pts[i][1] - pts[i - 1][1], 2) +
                       std::pow(pts[i][2] - pts[i - 1][2], 2));
    check(std::fabs(len - v[0]) < 1e-9 * v[0], "slice length = msp");
    auto seg = m.segment();
    check(seg.levels.size() == 3 && seg.levels.back().size() == m.faces() && seg.tree_json.front() == '[', "segment");
    auto sk = m.skeleton();
    check(sk.radius.size() * 3 == sk.positions.size() && sk.edges.size() == 2 * (sk.radius.size() - 1) &&
              sk.vertex_to_node.size() == m.vertices(),
          "skeleton: a tree over the nodes, every vertex mapped");
    std::vector<int> degree(sk.radius.size(), 0);
    for (auto x : sk.edges) degree[x]++;
    bool junctions = sk.node_branches.size() == sk.radius.size();
    for (std::size_t i = 0; junctions && i < degree.size(); i++) junctions = (sk.node_branches[i] == -1) == (degree[i] >= 3);
    check(junctions, "skeleton: each node's branch, -1 exactly at the junctions");
    slicekit::ProgressiveMesh pm(m);
    auto small = pm.extract(500);
    check(small.triangles.size() == 3 * 500 && small.orig_ids.size() * 3 == small.positions.size(), "pm extract");
    auto refined = pm.refine(500, {0, 1, 2, 3}, 4);
    check(refined.triangles.size() == 3 * 500, "pm refine keeps the face count");
    auto s = m.sdf();
    check(s.size() == m.vertices(), "sdf size");
    try {
      SkMspParams p = sk_msp_params_default();
      p.slices = 0;
      m.msp(p);
      check(false, "slices = 0 must throw");
    } catch (const slicekit::Error& e) {
      check(e.code() == SK_ERR_INVALID_ARGUMENT, "bad params error");
    }
  }
  std::printf("c++-wrapper: %d passed, %d failed\n", passed, failed);
  return failed != 0;
}
