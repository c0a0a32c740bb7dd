// The MeshLab-version-independent part of the SliceKit filter plugin: the
// six filters as plain functions over CMeshO, calling SliceKit through
// slicekit.hpp. Both adapters (filter_slicekit_2025.cpp for MeshLab 2022+ /
// 2025.07, filter_slicekit_2020.cpp for Debian 12's 2020.09) compile this
// same file against their own MeshLab tree; SLICEKIT_MESHLAB_2020 selects the
// 2020.09 header layout.
//
// Every function validates and computes first, and only then writes into the
// mesh: on an error (a slicekit::Error or std::runtime_error carrying the
// core's message) the mesh is unchanged.
#ifndef SLICEKIT_MESHLAB_CORE_H
#define SLICEKIT_MESHLAB_CORE_H

#ifdef SLICEKIT_MESHLAB_2020
#include <common/ml_mesh_type.h>
#else
#include <common/ml_document/cmesh.h>
#endif
#include <vcg/complex/complex.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "slicekit.hpp"

namespace slicekit_ml {

/// The filters, in menu order. The ids are stored in .mlx scripts: append only.
enum FilterId { MSP = 0, SDF = 1, SEGMENT = 2, SKELETON = 3, SIMPLIFY = 4, REPAIR = 5 };
constexpr int kFilterCount = 6;

/// What a filter is called and where it lives; the adapters map `kind` to
/// their API's FilterClass.
enum class Kind { Measure, Segmentation, Remeshing, Cleaning };
struct FilterInfo {
  const char* name;         // the menu entry and the .mlx filter name
  const char* python_name;  // pymeshlab's name (fixed by the issue)
  const char* info;         // the help text
  Kind kind;
};
const FilterInfo& info(FilterId id);

/// Numbers a filter reports: returned to pymeshlab as a dict, logged by both.
using Results = std::vector<std::pair<std::string, double>>;

/// A mesh as flat arrays (deleted elements skipped), and where each flat
/// element came from.
struct Flat {
  std::vector<double> positions;
  std::vector<std::uint32_t> triangles;
  std::vector<CMeshO::VertexPointer> verts;  // flat vertex -> mesh vertex
  std::vector<CMeshO::FacePointer> faces;    // flat face -> mesh face
};

/// Throws a clear error for an empty mesh or a point cloud (the cheap checks
/// of `flatten`, made before any mesh component is enabled).
void require_triangles(const CMeshO& m);

/// Flattens `m`; throws a clear error for an empty mesh or a point cloud.
Flat flatten(CMeshO& m);

/// Reports progress to MeshLab's callback (which may be null) while the core runs.
struct Progress {
  vcg::CallBackPos* cb;
  const char* what;
  int last = -1;  // the last percentage passed on (each is passed once)
};

struct MspOptions {
  int slices = 8;  // k, slice planes per vertex (thesis §3.1; 1..64)
  bool refine = false;  // refined MSP, thesis Eq. 3.3-3.4
  bool scan_search = false;  // the refinement's evenly spaced arc search instead of backtracking
};
/// MSP per vertex → vertex quality, quality colour ramp, and the per-vertex
/// attributes msp_slice_normal (Point3m), msp_deviation and msp_open (Scalarm).
Results compute_msp(CMeshO& m, const MspOptions& o, Progress p);

struct SdfOptions {
  int rays = 30;
  double cone_degrees = 120;
};
/// Shape Diameter Function per vertex → vertex quality (0 where no ray hit,
/// counted in `no_hit`), quality colour ramp.
Results compute_sdf(CMeshO& m, const SdfOptions& o, Progress p);

struct SegmentOptions {
  int levels = 3;  // hierarchy levels (thesis §4.3)
  int level = 0;   // the level shown: 0 = finest, 1 = coarsest … levels
  int max_parts = 0;  // 0 = no limit
  bool body_and_limbs = true;   // level 1 = a core and its limbs
  double coarse_step = 0.25;    // level 1 merged below this thickness step; 0 = top-down
  double coarse_area_fraction = 0.35;  // level 1's boundaries at this area fraction; 0 = off
  bool slice_closing = true;    // close regions that separate nothing along a minimum slice
  double area_fraction = 0.25;  // area above the gradient threshold
  bool refined_msp = false;     // segment the refined MSP (slower)
};
/// Segments `m` → face quality = label at the chosen level, one colour per
/// segment, per-face attributes segment_level_<n> (Scalarm) for every level.
Results compute_segmentation(CMeshO& m, const SegmentOptions& o, Progress p);

struct SkeletonOptions {
  double salience = 2000;  // Eq. 5.6 threshold; 0 keeps every node
  bool smoothing = false;  // path smoothing, Eq. 5.4-5.5
  double chord = 1;        // chord deferral (0 = the thesis's swap order only)
  double node_fraction = 0.25;  // dense nodes: fraction of the candidates put back
  double merge_junctions = 0.2;  // junctions closer than this many ball radii become one (0 = never)
  bool retrace = false;    // chains retraced along the surface and smoothed
  int tips = 0;            // keep this many tips instead of the threshold (0 = off)
  bool parts = false;      // one branch per limb of the segmentation instead of the threshold
};
/// The curve skeleton of `m`; the input's vertex quality becomes the node id
/// of each vertex, its vertex attribute `skeleton_branch` that node's branch
/// (-1 at a junction) and its vertex colour a colour per branch (junctions
/// grey). Fill a new layer with `fill_edge_mesh`.
slicekit::SkeletonResult compute_skeleton(CMeshO& m, const SkeletonOptions& o, Progress p, Results& out);
/// Writes the skeleton into `out` as an edge mesh (vertex quality = radius,
/// vertex colour = its branch's, as on the surface; per-vertex colour enabled by the caller).
void fill_edge_mesh(CMeshO& out, const slicekit::SkeletonResult& s);

/// Weighting schemes of the simplification filter (thesis Ch. 6), in the
/// order of the filter's enum parameter.
enum class Scheme { None = 0, UniformSelected = 1, PerVertexQuality = 2, KhoGarlandQuality = 3 };
struct SimplifyOptions {
  long target_faces = 0;  // required
  Scheme scheme = Scheme::None;
  double omega = 4;      // uniform scheme: weight of the selected region
  double omega_max = 4;  // per-vertex schemes: quality range → [1, omega_max]
  bool attribute_metric = false;  // QEM on positions + UV (needs UVs)
  bool preserve_boundary = false;
};
/// Replaces `m` by its simplification; vertex colour, quality and selection
/// follow each vertex's original, UVs are carried (optimal with the attribute
/// metric, per wedge where the input had wedge UVs).
Results simplify(CMeshO& m, const SimplifyOptions& o, Progress p);

struct RepairOptions {
  bool weld = true;                // vertices at one place (within weld_distance) become one
  double weld_distance = 0;        // 0: exactly coincident vertices only
  bool split_non_manifold = true;  // sheets touching at an edge or a vertex get their own vertices
  int fill_holes = 64;             // close boundary loops of at most this many edges; 0 = none
  bool orient = true;              // turn flipped faces; closed parts face outward
};
/// Makes `m` usable by the other filters: faces that use a vertex twice and
/// repeats of a face are dropped, then the core's repairs run in this order:
/// weld coincident vertices (a file that repeats them per face or along
/// seams), split non-manifold edges and vertices, fill small holes, orient (skipped,
/// and reported as `one_sided`, for a Möbius-like part). Rebuilds the mesh
/// only when something changed (then zero-area faces are gone too); vertex colour, quality and selection follow
/// each vertex's source (a welded vertex: the first of its group; a split
/// copy: its original; a hole's centre: white, 0), face colour, quality, selection and wedge UVs each face's.
Results repair(CMeshO& m, const RepairOptions& o, Progress p);

/// The message MeshLab shows for a failed filter: "SliceKit: <the core's message>".
std::string error_message(const std::exception& e);

/// "key=value, …" for the log.
std::string format(const Results& r);

}  // namespace slicekit_ml

#endif  // SLICEKIT_MESHLAB_CORE_H
