// The six SliceKit filters over CMeshO (see slicekit_core.h).
#include "slicekit_core.h"

#include <vcg/complex/algorithms/update/color.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace slicekit_ml {

namespace {

const FilterInfo kInfo[kFilterCount] = {
    {"Compute Minimum Slice Perimeter (MSP)", "compute_minimum_slice_perimeter",
     "SliceKit: the Minimum Slice Perimeter of every vertex (slice-driven shape analysis, Ch. 3): the surface is cut "
     "by <i>k</i> planes through the vertex that contain its normal and the shortest closed slice is kept. "
     "Vertex quality = MSP (in mesh units; a quality colour ramp is applied); the per-vertex attributes "
     "<tt>msp_slice_normal</tt> (the minimal slice's plane normal), <tt>msp_deviation</tt> (slice-deviation error, "
     "radians) and <tt>msp_open</tt> (1 where the slice reached a boundary) are added. "
     "Refined MSP (Eq. 3.3-3.4) is slower and smoother.",
     Kind::Measure},
    {"Shape Diameter Function (SliceKit)", "compute_shape_diameter_function_slicekit",
     "SliceKit's Shape Diameter Function (Shapira et al. 2008: a cone of rays cast inside the surface, the "
     "median-filtered weighted mean of their lengths) per vertex into vertex quality, for side-by-side comparison "
     "with the MSP. Vertices whose rays found no opposite side get 0 (reported as <tt>no_hit</tt>).",
     Kind::Measure},
    {"MSP Hierarchical Segmentation", "msp_hierarchical_segmentation",
     "SliceKit: hierarchical part segmentation from the MSP gradient (Ch. 4): automatic threshold, loop closing, "
     "salience-ranked boundaries and a graph cut along concave creases. The number of parts per level is found "
     "automatically. Face quality = the segment label at the chosen level (0 = the finest), one colour per segment; "
     "per-face attributes <tt>segment_level_1</tt>... hold every level. Needs a manifold mesh.",
     Kind::Segmentation},
    {"MSP Curve Skeleton", "msp_curve_skeleton",
     "SliceKit: the curve skeleton of a closed manifold mesh (Ch. 5), by shrinking to MSP slice centroids and greedy "
     "edge-swap degeneration with salience-based branch removal. A new layer holds the skeleton as an edge mesh "
     "(vertex quality = inscribed radius, vertex colour = its branch's); the input's vertex quality becomes the id of the skeleton node each "
     "vertex maps to, its per-vertex attribute <tt>skeleton_branch</tt> that node's branch (-1 at a junction) and "
     "its vertex colour a colour per branch (junction regions grey). Higher salience removes more branches (0 keeps "
     "every node).",
     Kind::Remeshing},
    {"User-Controllable Simplification", "user_controllable_simplification",
     "SliceKit: QEM simplification steered by weights (Ch. 6). A weight w gives about w times the vertices a region "
     "would get otherwise. Schemes: none (plain QEM progressive mesh); uniform over the selected vertices (weight "
     "Omega); per vertex from vertex quality (mapped linearly onto [1, Omega max]); Kho-Garland (weighted quadrics, "
     "the baseline). The attribute metric also preserves UVs (per vertex or per wedge; seams are not kept).",
     Kind::Remeshing},
    {"Repair for SliceKit (weld seams, split non-manifold, fill holes, orient)", "meshing_repair_for_slicekit",
     "SliceKit's own mesh repairs, in this order, so that the other SliceKit filters accept the mesh: "
     "faces that use a vertex twice and repeats of a face are dropped; open seams are welded (boundary edges that lie "
     "at one place, within <i>Weld distance</i>, are zipped; vertices that only touch stay apart); "
     "sheets that touch at an edge or a vertex get their own vertices (the faces on an edge shared by three or more "
     "are paired across the wedges their orientation makes solid); boundary loops of at most <i>Fill holes</i> edges "
     "are closed (triangulated to continue the surface around the hole, refined to the edge length there and faired, "
     "after Liepa 2003) unless the patches would be over a quarter of the surface; flipped faces are turned and "
     "closed parts face outward. The mesh is rebuilt only when something changed; colour, quality, selection and "
     "UVs follow their vertices and faces.",
     Kind::Cleaning},
};

// An integer parameter as the C field (uint32) takes it. A negative value is
// refused with its name here: clamped to 0 it would reach the core as a value
// the user never gave (or, for MaxParts, mean "no limit").
std::uint32_t count_param(const char* name, int value, const char* expected) {
  if (value < 0) throw std::runtime_error(std::string(name) + " is " + std::to_string(value) + ": " + expected);
  return std::uint32_t(value);
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// SkProgressFn over MeshLab's callback. SliceKit calls it on the calling
// thread; MeshLab's callbacks return "keep going" and are not a cancel
// channel, so this never asks to stop.
int on_progress(void* user, float fraction) {
  auto* p = static_cast<Progress*>(user);
  const int percent = std::min(100, std::max(0, int(100 * fraction)));
  if (p->cb && percent != p->last) p->cb(percent, p->what);
  p->last = percent;
  return 1;
}

template <class Params>
void attach(Params& params, Progress& p) {
  params.progress = &on_progress;
  params.progress_user = &p;
}

// Empties `m` for a rebuild in place; its textures and normal maps stay.
void clear_keeping_textures(CMeshO& m) {
  auto textures = m.textures;
  auto normalmaps = m.normalmaps;
  m.Clear();
  m.textures = textures;
  m.normalmaps = normalmaps;
}

double median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  auto mid = v.begin() + v.size() / 2;
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

void summary(Results& r, const std::vector<double>& x) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : x)
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  r.emplace_back("min", lo);
  r.emplace_back("median", median(x));
  r.emplace_back("max", hi);
}

// Quality ramp over the flat vertices only (unreferenced or deleted vertices
// keep their colour).
void quality_ramp(CMeshO& m, const Flat& f) {
  Scalarm lo = std::numeric_limits<Scalarm>::max(), hi = std::numeric_limits<Scalarm>::lowest();
  for (auto* v : f.verts) lo = std::min(lo, v->Q()), hi = std::max(hi, v->Q());
  if (!(hi > lo)) hi = lo + 1;
  vcg::tri::UpdateColor<CMeshO>::PerVertexQualityRamp(m, lo, hi);
}

}  // namespace

const FilterInfo& info(FilterId id) { return kInfo[id]; }

std::string error_message(const std::exception& e) {
  std::string m = e.what();
  // Where MeshLab mends the two refusals users meet most.
  if (m.find("not manifold") != std::string::npos)
    m += " (Filters > Cleaning and Repairing > Repair for SliceKit splits them, as do Repair non Manifold Edges / "
         "Vertices)";
  else if (m.find("the mesh is open") != std::string::npos)
    m += " (Filters > Cleaning and Repairing > Repair for SliceKit fills small holes; Filters > Remeshing, "
         "Simplification and Reconstruction > Close Holes fills any)";
  return m.rfind("SliceKit", 0) == 0 ? m : "SliceKit: " + m;
}

std::string format(const Results& r) {
  std::ostringstream s;
  for (std::size_t i = 0; i < r.size(); i++) s << (i ? ", " : "") << r[i].first << "=" << r[i].second;
  return s.str();
}

void require_triangles(const CMeshO& m) {
  if (m.vn == 0) throw std::runtime_error("the mesh is empty");
  if (m.fn == 0)
    throw std::runtime_error("the mesh has no faces (a point cloud?); SliceKit needs a triangle mesh");
}

Flat flatten(CMeshO& m) {
  require_triangles(m);
  Flat f;
  // Vertices keep their order (results then match the CLI's on the same
  // file); deleted and unreferenced ones are left out: no surface to slice.
  std::vector<std::uint32_t> remap(m.vert.size(), UINT32_MAX);
  std::size_t n_faces = 0;
  for (auto& face : m.face) {
    if (face.IsD()) continue;
    for (int k = 0; k < 3; k++) {
      std::size_t vi = vcg::tri::Index(m, face.V(k));
      if (vi >= m.vert.size() || face.V(k)->IsD())
        throw std::runtime_error("face " + std::to_string(n_faces) + " references a deleted or invalid vertex");
      remap[vi] = 0;
    }
    n_faces++;
  }
  for (std::size_t vi = 0; vi < m.vert.size(); vi++) {
    if (remap[vi] == UINT32_MAX) continue;
    remap[vi] = std::uint32_t(f.verts.size());
    f.verts.push_back(&m.vert[vi]);
  }
  f.faces.reserve(n_faces);
  f.triangles.reserve(3 * n_faces);
  for (auto& face : m.face) {
    if (face.IsD()) continue;
    f.faces.push_back(&face);
    for (int k = 0; k < 3; k++) f.triangles.push_back(remap[vcg::tri::Index(m, face.V(k))]);
  }
  f.positions.reserve(3 * f.verts.size());
  for (auto* v : f.verts)
    for (int k = 0; k < 3; k++) f.positions.push_back(double(v->P()[k]));
  return f;
}

Results compute_msp(CMeshO& m, const MspOptions& o, Progress p) {
  auto t0 = std::chrono::steady_clock::now();
  Flat f = flatten(m);
  slicekit::Mesh mesh(f.positions, f.triangles);
  SkMspParams params = sk_msp_params_default();
  params.slices = count_param("Slices", o.slices, "must be in 1..64");
  params.refine = o.refine ? 1 : 0;
  params.refine_search = o.scan_search ? SK_REFINE_SCAN : SK_REFINE_BACKTRACK;
  attach(params, p);
  slicekit::MspResult r = mesh.msp_full(params);
  // Computed: now write.
  auto normal = vcg::tri::Allocator<CMeshO>::GetPerVertexAttribute<Point3m>(m, std::string("msp_slice_normal"));
  auto dev = vcg::tri::Allocator<CMeshO>::GetPerVertexAttribute<Scalarm>(m, std::string("msp_deviation"));
  auto open = vcg::tri::Allocator<CMeshO>::GetPerVertexAttribute<Scalarm>(m, std::string("msp_open"));
  std::size_t n_open = 0;
  for (std::size_t i = 0; i < f.verts.size(); i++) {
    CMeshO::VertexPointer v = f.verts[i];
    v->Q() = Scalarm(r.msp[i]);
    normal[v] = Point3m(Scalarm(r.normals[3 * i]), Scalarm(r.normals[3 * i + 1]), Scalarm(r.normals[3 * i + 2]));
    dev[v] = Scalarm(r.deviation[i]);
    open[v] = Scalarm(r.open[i]);
    n_open += r.open[i];
  }
  quality_ramp(m, f);
  Results out{{"vertices", double(f.verts.size())}, {"faces", double(mesh.faces())}};
  summary(out, r.msp);
  out.emplace_back("open_slices", double(n_open));
  out.emplace_back("seconds", seconds_since(t0));
  return out;
}

Results compute_sdf(CMeshO& m, const SdfOptions& o, Progress p) {
  auto t0 = std::chrono::steady_clock::now();
  Flat f = flatten(m);
  slicekit::Mesh mesh(f.positions, f.triangles);
  SkSdfParams params = sk_sdf_params_default();
  params.rays = count_param("Rays", o.rays, "must be in 1..1024");
  params.cone_degrees = o.cone_degrees;
  attach(params, p);
  std::vector<double> sdf = mesh.sdf(params);
  std::size_t no_hit = 0;
  for (std::size_t i = 0; i < f.verts.size(); i++) {
    bool hit = std::isfinite(sdf[i]);
    no_hit += !hit;
    f.verts[i]->Q() = hit ? Scalarm(sdf[i]) : Scalarm(0);
  }
  quality_ramp(m, f);
  Results out{{"vertices", double(f.verts.size())}};
  summary(out, sdf);
  out.emplace_back("no_hit", double(no_hit));
  out.emplace_back("seconds", seconds_since(t0));
  return out;
}

Results compute_segmentation(CMeshO& m, const SegmentOptions& o, Progress p) {
  auto t0 = std::chrono::steady_clock::now();
  if (o.level < 0 || o.level > o.levels)
    throw std::runtime_error("Level must be 0 (the finest) .. Levels (" + std::to_string(o.levels) + ")");
  Flat f = flatten(m);
  slicekit::Mesh mesh(f.positions, f.triangles);
  SkSegmentParams params = sk_segment_params_default();
  params.levels = count_param("Levels", o.levels, "must be in 1..8");
  params.max_parts = count_param("MaxParts", o.max_parts, "must be 0 (no limit) or a number of parts");
  params.core_and_limbs = o.body_and_limbs ? 1 : 0;
  params.coarse_step = o.coarse_step;  // out of range: the core refuses it with a message
  params.coarse_area_fraction = o.coarse_area_fraction;
  params.slice_closing = o.slice_closing ? 1 : 0;
  params.area_fraction = o.area_fraction;
  params.refined_msp = o.refined_msp ? 1 : 0;
  attach(params, p);
  slicekit::SegmentResult seg = mesh.segment(params);
  std::vector<std::uint32_t> origin = mesh.face_origin();
  const std::size_t n_levels = seg.levels.size();
  // The chosen level; the core may return fewer levels than asked for.
  std::size_t shown = o.level == 0 ? n_levels - 1 : std::min<std::size_t>(std::size_t(o.level), n_levels) - 1;
  std::vector<std::uint32_t> parts(n_levels, 0);
  for (std::size_t l = 0; l < n_levels; l++)
    for (std::uint32_t x : seg.levels[l]) parts[l] = std::max(parts[l], x + 1);
  // Computed: now write. Faces the core dropped (zero area) get -1 and grey.
  for (std::size_t l = 0; l < n_levels; l++) {
    auto attr = vcg::tri::Allocator<CMeshO>::GetPerFaceAttribute<Scalarm>(m, "segment_level_" + std::to_string(l + 1));
    for (auto* face : f.faces) attr[face] = Scalarm(-1);
    for (std::size_t t = 0; t < origin.size(); t++) attr[f.faces[origin[t]]] = Scalarm(seg.levels[l][t]);
  }
  for (auto* face : f.faces) {
    face->Q() = Scalarm(-1);
    face->C() = vcg::Color4b::Gray;
  }
  for (std::size_t t = 0; t < origin.size(); t++) {
    std::uint32_t label = seg.levels[shown][t];
    CMeshO::FacePointer face = f.faces[origin[t]];
    face->Q() = Scalarm(label);
    face->C() = vcg::Color4b::Scatter(int(std::max<std::uint32_t>(parts[shown], 2)), int(label));
  }
  Results out{{"parts", double(parts[shown])}, {"levels", double(n_levels)}, {"level_shown", double(shown + 1)}};
  for (std::size_t l = 0; l < n_levels; l++) out.emplace_back("parts_level_" + std::to_string(l + 1), double(parts[l]));
  out.emplace_back("unlabelled_faces", double(f.faces.size() - origin.size()));
  out.emplace_back("seconds", seconds_since(t0));
  return out;
}

/// The colour of branch `b` of a skeleton with `branches` branches (grey for -1, a junction).
static vcg::Color4b branch_colour(int b, std::size_t branches) {
  return b < 0 ? vcg::Color4b::Gray : vcg::Color4b::Scatter(int(std::max<std::size_t>(branches, 2)), b);
}

/// The number of branches in `sk_skeleton_branches_json` (`[[…], …]`).
static std::size_t branch_count(const slicekit::SkeletonResult& s) {
  std::size_t n = 0;
  for (std::size_t i = 1; i < s.branches_json.size(); i++) n += s.branches_json[i] == '[';
  return n;
}

slicekit::SkeletonResult compute_skeleton(CMeshO& m, const SkeletonOptions& o, Progress p, Results& out) {
  auto t0 = std::chrono::steady_clock::now();
  Flat f = flatten(m);
  slicekit::Mesh mesh(f.positions, f.triangles);
  SkSkeletonParams params = sk_skeleton_params_default();
  params.salience = o.salience;
  params.smoothing = o.smoothing ? 1 : 0;
  params.retrace = o.retrace ? 1 : 0;
  params.chord = o.chord;
  params.node_fraction = o.node_fraction;
  params.merge_junctions = o.merge_junctions;
  if (o.tips < 0) throw std::runtime_error("Tips must be 0 (by salience) or a count of tips, not " + std::to_string(o.tips));
  params.tips = uint32_t(o.tips);
  params.parts = o.parts ? 1 : 0;
  attach(params, p);
  slicekit::SkeletonResult s = mesh.skeleton(params);
  // The skeleton-to-surface map: each vertex's node (quality), its node's branch (-1 at a
  // junction) and a colour per branch, junction regions grey.
  const std::size_t branches = branch_count(s);
  auto branch = vcg::tri::Allocator<CMeshO>::GetPerVertexAttribute<Scalarm>(m, std::string("skeleton_branch"));
  for (std::size_t i = 0; i < f.verts.size(); i++) {
    CMeshO::VertexPointer v = f.verts[i];
    const int b = s.node_branches[s.vertex_to_node[i]];
    v->Q() = Scalarm(s.vertex_to_node[i]);
    branch[v] = Scalarm(b);
    v->C() = branch_colour(b, branches);
  }
  out = {{"nodes", double(s.radius.size())},
         {"edges", double(s.edges.size() / 2)},
         {"branches", double(branches)},
         {"seconds", seconds_since(t0)}};
  return s;
}

void fill_edge_mesh(CMeshO& out, const slicekit::SkeletonResult& s) {
  const std::size_t n = s.radius.size(), e = s.edges.size() / 2;
  auto vi = vcg::tri::Allocator<CMeshO>::AddVertices(out, n);
  const std::size_t branches = branch_count(s);
  for (std::size_t i = 0; i < n; i++, ++vi) {
    vi->P() = Point3m(Scalarm(s.positions[3 * i]), Scalarm(s.positions[3 * i + 1]), Scalarm(s.positions[3 * i + 2]));
    vi->Q() = Scalarm(s.radius[i]);
    vi->C() = branch_colour(s.node_branches[i], branches);  // as its region on the surface
  }
  if (e == 0) return;
  auto ei = vcg::tri::Allocator<CMeshO>::AddEdges(out, e);
  for (std::size_t k = 0; k < e; k++, ++ei) {
    ei->V(0) = &out.vert[s.edges[2 * k]];
    ei->V(1) = &out.vert[s.edges[2 * k + 1]];
  }
}

Results simplify(CMeshO& m, const SimplifyOptions& o, Progress p) {
  auto t0 = std::chrono::steady_clock::now();
  Flat f = flatten(m);
  const std::size_t nv = f.verts.size();
  if (o.target_faces < 1) throw std::runtime_error("TargetFaceNum must be at least 1");
  // UVs: per vertex, or the first wedge UV of each vertex.
  const bool vert_uv = vcg::tri::HasPerVertexTexCoord(m), wedge_uv = vcg::tri::HasPerWedgeTexCoord(m);
  std::vector<double> uvs;
  short tex_index = 0;
  if (vert_uv || wedge_uv) {
    uvs.assign(2 * nv, 0.0);
    std::vector<char> seen(nv, 0);
    if (wedge_uv) {
      for (std::size_t t = 0; t < f.faces.size(); t++)
        for (int k = 0; k < 3; k++) {
          std::uint32_t v = f.triangles[3 * t + k];
          if (seen[v]) continue;
          seen[v] = 1;
          uvs[2 * v] = f.faces[t]->WT(k).U();
          uvs[2 * v + 1] = f.faces[t]->WT(k).V();
        }
      tex_index = f.faces.empty() ? 0 : f.faces[0]->WT(0).N();
    } else {
      for (std::size_t i = 0; i < nv; i++) uvs[2 * i] = f.verts[i]->T().U(), uvs[2 * i + 1] = f.verts[i]->T().V();
    }
  }
  if (o.attribute_metric && uvs.empty())
    throw std::runtime_error("the attribute metric needs UVs (per-vertex or per-wedge texture coordinates)");

  slicekit::Mesh mesh(f.positions, f.triangles);
  SkPmParams bp = sk_pm_params_default();
  bp.metric = o.attribute_metric ? 1 : 0;
  bp.preserve_boundary = o.preserve_boundary ? 1 : 0;
  Progress build_p{p.cb, "SliceKit: progressive mesh", -1};
  attach(bp, build_p);
  SkPm* raw = nullptr;
  const bool pass_uvs = o.attribute_metric;
  slicekit::check(sk_pm_build(mesh.get(), &bp, pass_uvs ? uvs.data() : nullptr, pass_uvs ? uvs.size() : 0, &raw));
  std::unique_ptr<SkPm, void (*)(SkPm*)> pm(raw, [](SkPm* x) { sk_pm_free(x); });

  SkPmExtractParams ep = sk_pm_extract_params_default();
  ep.target_faces = std::size_t(o.target_faces);
  std::vector<std::uint32_t> region;
  std::vector<double> weights;
  switch (o.scheme) {
    case Scheme::None:
      break;
    case Scheme::UniformSelected:
      for (std::size_t i = 0; i < nv; i++)
        if (f.verts[i]->IsS()) region.push_back(std::uint32_t(i));
      if (region.empty()) throw std::runtime_error("the uniform scheme weights the selected vertices: select some first");
      ep.scheme = SK_SCHEME_UNIFORM;
      ep.region = region.data();
      ep.region_len = region.size();
      ep.omega = o.omega;
      break;
    case Scheme::PerVertexQuality:
    case Scheme::KhoGarlandQuality: {
      if (!(o.omega_max >= 1) || !std::isfinite(o.omega_max))
        throw std::runtime_error("Omega max must be a finite number >= 1");
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (auto* v : f.verts) {
        double q = v->Q();
        if (!std::isfinite(q)) throw std::runtime_error("vertex quality has NaN or infinite values");
        lo = std::min(lo, q), hi = std::max(hi, q);
      }
      weights.resize(nv);
      for (std::size_t i = 0; i < nv; i++)
        weights[i] = hi > lo ? 1 + (o.omega_max - 1) * (double(f.verts[i]->Q()) - lo) / (hi - lo) : 1;
      ep.scheme = o.scheme == Scheme::PerVertexQuality ? SK_SCHEME_NONUNIFORM : SK_SCHEME_KHO_GARLAND;
      ep.weights = weights.data();
      ep.weights_len = weights.size();
      if (o.scheme == Scheme::KhoGarlandQuality) ep.omega = o.omega_max;
      break;
    }
  }
  Progress ex_p{p.cb, "SliceKit: weighted simplification", -1};
  attach(ep, ex_p);
  SkPmMesh* raw_out = nullptr;
  slicekit::check(sk_pm_extract(pm.get(), &ep, &raw_out));
  std::unique_ptr<SkPmMesh, void (*)(SkPmMesh*)> res(raw_out, [](SkPmMesh* x) { sk_pm_mesh_free(x); });
  const std::size_t ov = sk_pm_mesh_vertex_count(raw_out), of = sk_pm_mesh_face_count(raw_out);
  std::vector<double> pos(3 * ov), ouv;
  std::vector<std::uint32_t> tri(3 * of), ids(ov);
  slicekit::check(sk_pm_mesh_positions(raw_out, pos.data(), pos.size()));
  slicekit::check(sk_pm_mesh_triangles(raw_out, tri.data(), tri.size()));
  slicekit::check(sk_pm_mesh_orig_ids(raw_out, ids.data(), ids.size()));
  if (!uvs.empty()) {
    ouv.resize(2 * ov);
    if (pass_uvs) {
      slicekit::check(sk_pm_mesh_uvs(raw_out, ouv.data(), ouv.size()));
    } else {  // QEM: a surviving vertex keeps its own UV
      for (std::size_t i = 0; i < ov; i++) ouv[2 * i] = uvs[2 * ids[i]], ouv[2 * i + 1] = uvs[2 * ids[i] + 1];
    }
  }
  std::size_t region_kept = 0;
  if (!region.empty())
    for (std::uint32_t id : ids) region_kept += f.verts[id]->IsS();

  // Computed: rebuild the mesh in place (textures and the transform stay).
  struct Keep {
    vcg::Color4b c;
    Scalarm q;
    bool sel;
  };
  std::vector<Keep> keep(ov);
  for (std::size_t i = 0; i < ov; i++) keep[i] = {f.verts[ids[i]]->C(), f.verts[ids[i]]->Q(), f.verts[ids[i]]->IsS()};
  clear_keeping_textures(m);
  auto vi = vcg::tri::Allocator<CMeshO>::AddVertices(m, ov);
  for (std::size_t i = 0; i < ov; i++, ++vi) {
    vi->P() = Point3m(Scalarm(pos[3 * i]), Scalarm(pos[3 * i + 1]), Scalarm(pos[3 * i + 2]));
    vi->C() = keep[i].c;
    vi->Q() = keep[i].q;
    if (keep[i].sel) vi->SetS();
    if (vert_uv) {
      vi->T().U() = ouv[2 * i];
      vi->T().V() = ouv[2 * i + 1];
    }
  }
  auto fi = vcg::tri::Allocator<CMeshO>::AddFaces(m, of);
  for (std::size_t t = 0; t < of; t++, ++fi) {
    for (int k = 0; k < 3; k++) {
      std::uint32_t v = tri[3 * t + k];
      fi->V(k) = &m.vert[v];
      if (wedge_uv) {
        fi->WT(k).U() = ouv[2 * v];
        fi->WT(k).V() = ouv[2 * v + 1];
        fi->WT(k).N() = tex_index;
      }
    }
  }
  Results out{{"vertices", double(ov)}, {"faces", double(of)}, {"input_vertices", double(nv)},
              {"input_faces", double(f.faces.size())}, {"collapses", double(sk_pm_collapse_count(pm.get()))}};
  if (!region.empty()) {
    out.emplace_back("region_vertices", double(region.size()));
    out.emplace_back("region_kept", double(region_kept));
  }
  out.emplace_back("seconds", seconds_since(t0));
  return out;
}

namespace {

struct Topo {
  std::size_t components = 0, boundary_edges = 0, non_manifold_edges = 0, non_manifold_vertices = 0;
  std::int64_t genus = 0;
};

Topo topology(const slicekit::Mesh& mesh) {
  Topo t;
  slicekit::check(sk_mesh_topology(mesh.get(), &t.components, &t.boundary_edges, &t.non_manifold_edges, &t.genus));
  t.non_manifold_vertices = sk_mesh_non_manifold_vertices(mesh.get());
  return t;
}

// Drops the faces that use a vertex twice and the repeats of a face (the same three
// vertices; the first is kept), which the core refuses, then the vertices no face uses.
// Returns (faces with a repeated vertex, repeated faces).
std::pair<std::size_t, std::size_t> drop_bad_faces(Flat& f) {
  std::size_t repeated_vertex = 0, repeated_face = 0, kept = 0;
  std::vector<std::array<std::uint32_t, 3>> keys;
  keys.reserve(f.faces.size());
  for (std::size_t t = 0; t < f.faces.size(); t++) {
    std::array<std::uint32_t, 3> k{f.triangles[3 * t], f.triangles[3 * t + 1], f.triangles[3 * t + 2]};
    std::sort(k.begin(), k.end());
    keys.push_back(k);
  }
  std::vector<std::size_t> order(keys.size());
  for (std::size_t i = 0; i < order.size(); i++) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return keys[a] < keys[b]; });
  std::vector<char> drop(keys.size(), 0);
  for (std::size_t i = 0; i < order.size(); i++) {
    const auto& k = keys[order[i]];
    if (k[0] == k[1] || k[1] == k[2]) {
      drop[order[i]] = 1, repeated_vertex++;
    } else if (i > 0 && keys[order[i - 1]] == k) {
      drop[order[i]] = 1, repeated_face++;  // a later face with the first one's vertices
    }
  }
  if (repeated_vertex + repeated_face == 0) return {0, 0};
  for (std::size_t t = 0; t < keys.size(); t++) {
    if (drop[t]) continue;
    f.faces[kept] = f.faces[t];
    for (int c = 0; c < 3; c++) f.triangles[3 * kept + c] = f.triangles[3 * t + c];
    kept++;
  }
  f.faces.resize(kept);
  f.triangles.resize(3 * kept);
  std::vector<std::uint32_t> remap(f.verts.size(), UINT32_MAX);
  for (std::uint32_t v : f.triangles) remap[v] = 0;
  std::size_t nv = 0;
  for (std::size_t v = 0; v < f.verts.size(); v++) {
    if (remap[v] == UINT32_MAX) continue;
    remap[v] = std::uint32_t(nv);
    f.verts[nv] = f.verts[v];
    for (int c = 0; c < 3; c++) f.positions[3 * nv + c] = f.positions[3 * v + c];
    nv++;
  }
  f.verts.resize(nv);
  f.positions.resize(3 * nv);
  for (std::uint32_t& v : f.triangles) v = remap[v];
  if (f.faces.empty()) throw std::runtime_error("every face uses a vertex twice or repeats another: nothing is left");
  return {repeated_vertex, repeated_face};
}

}  // namespace

Results repair(CMeshO& m, const RepairOptions& o, Progress p) {
  auto t0 = std::chrono::steady_clock::now();
  const std::size_t max_edges = count_param("FillHoles", o.fill_holes, "must be 0 (no filling) or a number of edges");
  Flat f = flatten(m);
  const auto [repeated_vertex, repeated_face] = drop_bad_faces(f);
  if (!(o.weld_distance >= 0) || !std::isfinite(o.weld_distance))
    throw std::runtime_error("WeldDistance must be a finite distance >= 0 (0: exactly coincident vertices)");
  slicekit::Mesh mesh(f.positions, f.triangles);
  const std::size_t dropped = sk_mesh_dropped_faces(mesh.get());
  const std::size_t faces_in = mesh.faces();
  if (p.cb) p.cb(0, p.what);

  // welded_to: flat vertex -> vertex of the welded mesh; kept: the other way (the first).
  std::vector<std::uint32_t> welded_to(f.verts.size());
  for (std::size_t i = 0; i < welded_to.size(); i++) welded_to[i] = std::uint32_t(i);
  if (o.weld) mesh = mesh.welded(o.weld_distance, &welded_to);
  const std::size_t nv0 = mesh.vertices(), welded = f.verts.size() - nv0, weld_dropped = faces_in - mesh.faces();
  std::vector<std::uint32_t> kept(nv0, UINT32_MAX);
  for (std::size_t i = welded_to.size(); i-- > 0;) kept[welded_to[i]] = std::uint32_t(i);
  const Topo before = topology(mesh);

  std::vector<std::uint32_t> copied;  // split copy nv0 + i repeats copied[i]
  if (o.split_non_manifold && (before.non_manifold_edges || before.non_manifold_vertices))
    mesh = mesh.split_non_manifold(&copied);
  std::size_t holes = 0;
  double patch = 0;  // area fraction of the hole patches
  bool holes_not_loops = false;  // non-manifold on the boundary (split off): nothing filled
  if (max_edges > 0 && topology(mesh).boundary_edges) {
    // Patches that are much of the surface (every triangle of a soup, a grid, a half shell)
    // would make flat or doubled volumes: the core then leaves the holes open.
    SkFillParams fp = sk_fill_params_default();
    fp.max_edges = max_edges;
    SkFilled rep{};
    mesh = mesh.fill_holes_with(fp, &rep);
    holes = rep.holes;
    patch = rep.patch_area_fraction;
    holes_not_loops = rep.ambiguous != 0;
  }
  std::size_t flipped = 0;
  const Topo mid = topology(mesh);
  const bool can_orient = mid.non_manifold_edges == 0;  // sk_mesh_orient refuses them
  bool one_sided = false;  // a Möbius-like part: the other repairs still apply
  if (o.orient && can_orient) {
    try {
      mesh = mesh.oriented(true, &flipped);
    } catch (const slicekit::Error& e) {
      if (e.code() != SK_ERR_INVALID_MESH) throw;
      one_sided = true;
    }
  }
  const Topo after = topology(mesh);
  const bool changed = welded > 0 || weld_dropped > 0 || !copied.empty() || holes > 0 || flipped > 0 ||
                       repeated_vertex + repeated_face > 0;

  Results out{{"changed", double(changed)},
              {"vertices_welded", double(welded)},
              {"faces_dropped_by_weld", double(weld_dropped)},
              {"faces_with_a_repeated_vertex_dropped", double(repeated_vertex)},
              {"repeated_faces_dropped", double(repeated_face)},
              {"vertices_split", double(copied.size())},
              {"holes_filled", double(holes)},
              {"hole_patch_area_fraction", patch},
              {"holes_not_separate_loops", double(holes_not_loops)},
              {"faces_flipped", double(flipped)},
              {"non_manifold_edges_before", double(before.non_manifold_edges)},
              {"non_manifold_vertices_before", double(before.non_manifold_vertices)},
              {"boundary_edges_before", double(before.boundary_edges)},
              {"non_manifold_edges", double(after.non_manifold_edges)},
              {"non_manifold_vertices", double(after.non_manifold_vertices)},
              {"boundary_edges", double(after.boundary_edges)},
              {"components", double(after.components)},
              {"genus", double(after.genus)},
              {"oriented", double(o.orient && can_orient && !one_sided)},
              {"one_sided", double(one_sided)},
              {"zero_area_faces_dropped", double(changed ? dropped : 0)}};
  if (!changed) {
    out.emplace_back("vertices", double(m.vn));
    out.emplace_back("faces", double(m.fn));
    out.emplace_back("seconds", seconds_since(t0));
    return out;
  }

  // Computed: rebuild the mesh in place (textures and the transform stay).
  const std::vector<double> pos = mesh.positions();
  const std::vector<std::uint32_t> tri = mesh.triangles();
  const std::vector<std::uint32_t> new_origin = mesh.face_origin();  // output face -> flat face (UINT32_MAX: a patch)
  const std::size_t ov = pos.size() / 3, of = tri.size() / 3;
  // The welded vertex of every output vertex and its flat source (UINT32_MAX: a vertex of a hole's patch).
  std::vector<std::uint32_t> wv(ov, UINT32_MAX), src(ov, UINT32_MAX);
  for (std::size_t i = 0; i < ov; i++) {
    if (i < nv0) wv[i] = std::uint32_t(i);
    else if (i - nv0 < copied.size()) wv[i] = copied[i - nv0];
    if (wv[i] != UINT32_MAX) src[i] = kept[wv[i]];
  }
  const bool face_color = vcg::tri::HasPerFaceColor(m), face_quality = vcg::tri::HasPerFaceQuality(m);
  const bool wedge_uv = vcg::tri::HasPerWedgeTexCoord(m), vert_uv = vcg::tri::HasPerVertexTexCoord(m);
  struct VKeep {
    vcg::Color4b c = vcg::Color4b::White;
    Scalarm q = 0;
    bool sel = false;
    CMeshO::VertexType::TexCoordType uv;
  };
  struct FKeep {
    vcg::Color4b c = vcg::Color4b::White;
    Scalarm q = 0;
    bool sel = false;
    CMeshO::FaceType::TexCoordType wt[3];
  };
  std::vector<VKeep> vk(ov);
  for (std::size_t i = 0; i < ov; i++) {
    if (src[i] == UINT32_MAX) continue;
    CMeshO::VertexPointer v = f.verts[src[i]];
    vk[i] = {v->C(), v->Q(), v->IsS(), vert_uv ? v->T() : CMeshO::VertexType::TexCoordType()};
  }
  std::vector<FKeep> fk(of);
  for (std::size_t t = 0; t < of; t++) {
    if (new_origin[t] == UINT32_MAX) continue;  // a hole's patch
    const std::uint32_t flat = new_origin[t];
    CMeshO::FacePointer face = f.faces[flat];
    FKeep& k = fk[t];
    k.sel = face->IsS();
    if (face_color) k.c = face->C();
    if (face_quality) k.q = face->Q();
    if (wedge_uv)  // by welded vertex: corners may be turned, a split copy stands for its original
      for (int c = 0; c < 3; c++)
        for (int j = 0; j < 3; j++)
          if (welded_to[f.triangles[3 * flat + j]] == wv[tri[3 * t + c]]) k.wt[c] = face->WT(j);
  }
  const short tex_index = wedge_uv && !f.faces.empty() ? f.faces[0]->WT(0).N() : 0;
  clear_keeping_textures(m);
  auto vi = vcg::tri::Allocator<CMeshO>::AddVertices(m, ov);
  for (std::size_t i = 0; i < ov; i++, ++vi) {
    vi->P() = Point3m(Scalarm(pos[3 * i]), Scalarm(pos[3 * i + 1]), Scalarm(pos[3 * i + 2]));
    vi->C() = vk[i].c;
    vi->Q() = vk[i].q;
    if (vk[i].sel) vi->SetS();
    if (vert_uv) vi->T() = vk[i].uv;
  }
  auto fi = vcg::tri::Allocator<CMeshO>::AddFaces(m, of);
  for (std::size_t t = 0; t < of; t++, ++fi) {
    for (int k = 0; k < 3; k++) {
      fi->V(k) = &m.vert[tri[3 * t + k]];
      if (wedge_uv) {
        fi->WT(k) = fk[t].wt[k];
        fi->WT(k).N() = tex_index;
      }
    }
    if (face_color) fi->C() = fk[t].c;
    if (face_quality) fi->Q() = fk[t].q;
    if (fk[t].sel) fi->SetS();
  }
  out.emplace_back("vertices", double(ov));
  out.emplace_back("faces", double(of));
  out.emplace_back("seconds", seconds_since(t0));
  return out;
}

}  // namespace slicekit_ml
