// SliceKit C++ wrapper: RAII handles and exceptions over slicekit.h.
// Header-only; link against libslicekit. Used by the MeshLab plugin.
#ifndef SLICEKIT_HPP
#define SLICEKIT_HPP

#include "slicekit.h"

#include <array>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace slicekit {

/// A SliceKit error: the status code and the library's message.
class Error : public std::runtime_error {
 public:
  Error(int code, const std::string& msg) : std::runtime_error(msg), code_(code) {}
  int code() const noexcept { return code_; }

 private:
  int code_;
};

inline void check(int rc) {
  if (rc != SK_OK) throw Error(rc, sk_last_error());
}

/// Per-vertex MSP results.
struct MspResult {
  std::vector<double> msp, deviation, normals, centroids;  // normals/centroids: 3 per vertex
  std::vector<std::uint8_t> open;
};

/// A hierarchical segmentation: per level a label per face, and the part tree.
struct SegmentResult {
  std::vector<std::vector<std::uint32_t>> levels;
  std::string tree_json;
};

/// A curve skeleton: nodes (xyz, radius, MSP), edges, vertex → node, branches
/// (JSON) and each node's branch (-1 at a junction).
struct SkeletonResult {
  std::vector<double> positions, radius, msp;
  std::vector<std::uint32_t> edges, vertex_to_node;
  std::string branches_json;
  std::vector<std::int32_t> node_branches;
};

/// A mesh taken from a progressive mesh, with the original vertex of each vertex.
struct SimplifiedMesh {
  std::vector<double> positions;
  std::vector<std::uint32_t> triangles, orig_ids;
};

/// An owned, immutable mesh handle.
class Mesh {
 public:
  Mesh(const std::vector<double>& positions, const std::vector<std::uint32_t>& triangles) {
    if (positions.size() % 3 || triangles.size() % 3) throw Error(SK_ERR_INVALID_ARGUMENT, "array sizes must be multiples of 3");
    SkMesh* m = nullptr;
    check(sk_mesh_from_arrays(positions.data(), positions.size() / 3, triangles.data(), triangles.size() / 3, &m));
    h_.reset(m);
  }
  static Mesh load(const std::string& path) {
    SkMesh* m = nullptr;
    check(sk_mesh_load(path.c_str(), &m));
    return Mesh(m);
  }
  std::size_t vertices() const { return sk_mesh_vertex_count(h_.get()); }
  std::size_t faces() const { return sk_mesh_face_count(h_.get()); }
  /// For each core triangle, the input face it came from (zero-area faces are dropped).
  std::vector<std::uint32_t> face_origin() const {
    std::vector<std::uint32_t> out(faces());
    check(sk_mesh_face_origin(h_.get(), out.data(), out.size()));
    return out;
  }
  std::vector<double> positions() const {
    std::vector<double> out(3 * vertices());
    check(sk_mesh_positions(h_.get(), out.data(), out.size()));
    return out;
  }
  std::vector<std::uint32_t> triangles() const {
    std::vector<std::uint32_t> out(3 * faces());
    check(sk_mesh_triangles(h_.get(), out.data(), out.size()));
    return out;
  }
  /// Edges two faces traverse the same way (faces flipped against their neighbours).
  std::size_t inconsistent_edges() const { return sk_mesh_inconsistent_edges(h_.get()); }
  /// A copy with the faces oriented consistently (`outward`: closed parts face outward);
  /// `flipped`, if given, gets the number of faces turned.
  Mesh oriented(bool outward = false, std::size_t* flipped = nullptr) const {
    SkMesh* m = nullptr;
    check(sk_mesh_orient(h_.get(), outward ? 1 : 0, &m, flipped));
    return Mesh(m);
  }
  /// A copy where sheets that touch at an edge or a vertex get their own vertices (appended);
  /// `copied_from`, if given, gets each copy's source vertex.
  Mesh split_non_manifold(std::vector<std::uint32_t>* copied_from = nullptr) const {
    SkMesh* m = nullptr;
    check(sk_mesh_split_non_manifold(h_.get(), &m));
    Mesh out(m);
    if (copied_from) {
      copied_from->assign(sk_mesh_copied_count(m), 0);
      check(sk_mesh_copied_from(m, copied_from->data(), copied_from->size()));
    }
    return out;
  }
  /// A copy with boundary loops of at most `max_edges` edges closed; `holes`, if given, gets
  /// how many were.
  Mesh fill_holes(std::size_t max_edges, std::size_t* holes = nullptr) const {
    SkMesh* m = nullptr;
    check(sk_mesh_fill_holes(h_.get(), max_edges, &m, holes));
    return Mesh(m);
  }
  /// A copy with boundary loops closed as `params` says (refined patches or fans, an area
  /// limit; see sk_mesh_fill_holes_with); `report`, if given, gets what was done.
  Mesh fill_holes_with(const SkFillParams& params, SkFilled* report = nullptr) const {
    SkMesh* m = nullptr;
    check(sk_mesh_fill_holes_with(h_.get(), &params, &m, report));
    return Mesh(m);
  }
  /// A copy with its open seams welded: boundary edges whose ends lie at the same place (within
  /// `tolerance`; 0: exactly) are zipped; faces that lose a corner or repeat another are dropped.
  /// `welded_to`, if given, gets the result's vertex of every vertex of this mesh.
  Mesh welded(double tolerance = 0, std::vector<std::uint32_t>* welded_to = nullptr) const {
    SkMesh* m = nullptr;
    if (welded_to) welded_to->assign(vertices(), 0);
    check(sk_mesh_weld(h_.get(), tolerance, &m, welded_to ? welded_to->data() : nullptr, welded_to ? welded_to->size() : 0));
    return Mesh(m);
  }
  const SkMesh* get() const { return h_.get(); }

  std::vector<double> msp(const SkMspParams& p = sk_msp_params_default()) const {
    std::vector<double> out(vertices());
    check(sk_msp(h_.get(), &p, out.data(), out.size()));
    return out;
  }
  MspResult msp_full(const SkMspParams& p = sk_msp_params_default()) const {
    std::size_t n = vertices();
    MspResult r{std::vector<double>(n), std::vector<double>(n), std::vector<double>(3 * n), std::vector<double>(3 * n),
                std::vector<std::uint8_t>(n)};
    check(sk_msp_full(h_.get(), &p, n, r.msp.data(), r.deviation.data(), r.normals.data(), r.centroids.data(), r.open.data()));
    return r;
  }
  std::vector<double> sdf(const SkSdfParams& p = sk_sdf_params_default()) const {
    std::vector<double> out(vertices());
    check(sk_sdf(h_.get(), &p, out.data(), out.size()));
    return out;
  }
  SegmentResult segment(const SkSegmentParams& p = sk_segment_params_default()) const {
    SkSegmentation* s = nullptr;
    check(sk_segment(h_.get(), &p, &s));
    std::unique_ptr<SkSegmentation, void (*)(SkSegmentation*)> own(s, [](SkSegmentation* x) { sk_segmentation_free(x); });
    SegmentResult r;
    for (std::size_t l = 0; l < sk_segmentation_level_count(s); l++) {
      std::vector<std::uint32_t> lab(faces());
      check(sk_segmentation_labels(s, l, lab.data(), lab.size()));
      r.levels.push_back(std::move(lab));
    }
    r.tree_json = sk_segmentation_tree_json(s);
    return r;
  }
  SkeletonResult skeleton(const SkSkeletonParams& p = sk_skeleton_params_default()) const {
    SkSkeleton* s = nullptr;
    check(sk_skeleton(h_.get(), &p, &s));
    std::unique_ptr<SkSkeleton, void (*)(SkSkeleton*)> own(s, [](SkSkeleton* x) { sk_skeleton_free(x); });
    std::size_t n = sk_skeleton_node_count(s), e = sk_skeleton_edge_count(s);
    SkeletonResult r{std::vector<double>(3 * n), std::vector<double>(n), std::vector<double>(n),
                     std::vector<std::uint32_t>(2 * e), std::vector<std::uint32_t>(vertices()), "",
                     std::vector<std::int32_t>(n)};
    check(sk_skeleton_nodes(s, r.positions.data(), r.radius.data(), r.msp.data(), n));
    if (e) check(sk_skeleton_edges(s, r.edges.data(), r.edges.size()));
    check(sk_skeleton_vertex_to_node(s, r.vertex_to_node.data(), r.vertex_to_node.size()));
    r.branches_json = sk_skeleton_branches_json(s);
    if (n) check(sk_skeleton_node_branches(s, r.node_branches.data(), n));
    return r;
  }
  /// The slice through `vertex` with plane normal `n`, as xyz points.
  std::vector<std::array<double, 3>> slice(std::uint32_t vertex, const std::array<double, 3>& n) const {
    std::size_t count = 0;
    int rc = sk_slice_polyline(h_.get(), vertex, n.data(), nullptr, 0, &count, nullptr);
    if (rc != SK_ERR_BUFFER_TOO_SMALL) check(rc);
    std::vector<std::array<double, 3>> pts(count);
    check(sk_slice_polyline(h_.get(), vertex, n.data(), pts.empty() ? nullptr : pts[0].data(), count, &count, nullptr));
    return pts;
  }

 private:
  explicit Mesh(SkMesh* m) : h_(m) {}
  struct Free {
    void operator()(SkMesh* m) const noexcept { sk_mesh_free(m); }
  };
  std::unique_ptr<SkMesh, Free> h_;
};

/// A progressive mesh: build once, extract at any size, weight, refine.
class ProgressiveMesh {
 public:
  explicit ProgressiveMesh(const Mesh& m, const SkPmParams& p = sk_pm_params_default()) {
    SkPm* pm = nullptr;
    check(sk_pm_build(m.get(), &p, nullptr, 0, &pm));
    h_.reset(pm);
  }
  std::size_t collapses() const { return sk_pm_collapse_count(h_.get()); }
  /// `p.target_faces` must be set; the scheme fields select the weighting.
  SimplifiedMesh extract(const SkPmExtractParams& p) const {
    SkPmMesh* out = nullptr;
    check(sk_pm_extract(h_.get(), &p, &out));
    return take(out);
  }
  SimplifiedMesh extract(std::size_t target_faces) const {
    SkPmExtractParams p = sk_pm_extract_params_default();
    p.target_faces = target_faces;
    return extract(p);
  }
  SimplifiedMesh refine(std::size_t target_faces, const std::vector<std::uint32_t>& selected, std::size_t splits) const {
    SkPmMesh* out = nullptr;
    check(sk_pm_refine(h_.get(), target_faces, selected.data(), selected.size(), splits, &out));
    return take(out);
  }
  void save(const std::string& path) const { check(sk_pm_save(h_.get(), path.c_str())); }

 private:
  static SimplifiedMesh take(SkPmMesh* out) {
    std::unique_ptr<SkPmMesh, void (*)(SkPmMesh*)> own(out, [](SkPmMesh* x) { sk_pm_mesh_free(x); });
    std::size_t v = sk_pm_mesh_vertex_count(out), f = sk_pm_mesh_face_count(out);
    SimplifiedMesh r{std::vector<double>(3 * v), std::vector<std::uint32_t>(3 * f), std::vector<std::uint32_t>(v)};
    check(sk_pm_mesh_positions(out, r.positions.data(), r.positions.size()));
    check(sk_pm_mesh_triangles(out, r.triangles.data(), r.triangles.size()));
    check(sk_pm_mesh_orig_ids(out, r.orig_ids.data(), r.orig_ids.size()));
    return r;
  }
  struct Free {
    void operator()(SkPm* p) const { sk_pm_free(p); }
  };
  std::unique_ptr<SkPm, Free> h_;
};

}  // namespace slicekit

#endif  // SLICEKIT_HPP
