// Parameters and the apply step shared by both plugin adapters. MeshLab's
// RichParameterList, MeshModel and MeshDocument have the same calls in 2020.09
// and 2022+ except for the few spelled out by the SK_* macros below. Include
// after the adapter's MeshLab headers.
#ifndef SLICEKIT_PLUGIN_GLUE_H
#define SLICEKIT_PLUGIN_GLUE_H

#include "slicekit_core.h"

#include <QStringList>

#include <algorithm>

#ifdef SLICEKIT_MESHLAB_2020
#define SK_UPDATE_BOX_AND_NORMALS(mm) (mm)->UpdateBoxAndNormals()
#else
#define SK_UPDATE_BOX_AND_NORMALS(mm) (mm)->updateBoxAndNormals()
#endif

namespace slicekit_ml {

/// The parameters of filter `id` (names are what .mlx scripts and pymeshlab
/// use: pymeshlab lower-cases them, e.g. TargetFaceNum → targetfacenum).
inline void add_parameters(FilterId id, const CMeshO& m, RichParameterList& par) {
  switch (id) {
    case MSP:
      par.addParam(RichInt("Slices", 8, "Slices (k)", "Slice planes per vertex, 1..64 (thesis: 8)."));
      par.addParam(RichBool("Refine", false, "Refined MSP", "The refined MSP of thesis Eq. 3.3-3.4 (slower, smoother)."));
      par.addParam(RichEnum("RefineSearch", 0, QStringList() << "Backtrack" << "Scan", "Refine search",
                            "With Refined MSP: how the arc to the weighted normal is searched. Backtrack: the whole step, then halvings, "
                            "the first that lowers the objective. Scan: evenly spaced steps, the best (twice the slice walks, a 0.3-0.9 % lower objective)."));
      break;
    case SDF:
      par.addParam(RichInt("Rays", 30, "Rays", "Rays per vertex in the cone."));
      par.addParam(RichFloat("ConeAngle", 120, "Cone angle (degrees)", "Opening angle of the ray cone."));
      break;
    case SEGMENT:
      par.addParam(RichInt("Levels", 3, "Levels", "Levels of the part hierarchy, 1..8; each level only splits parts of the previous one."));
      par.addParam(RichInt("Level", 0, "Level shown", "The level written to face quality and colour: 0 = the finest, 1 = the coarsest."));
      par.addParam(RichInt("MaxParts", 0, "Max parts", "Do not add a level with more parts than this (0 = no limit)."));
      par.addParam(RichBool("BodyAndLimbs", true, "Body and limbs",
                            "Level 1 = the body (the bulkiest part) and one part per limb with all its pieces (a leg bent at the knee stays one part)."));
      par.addParam(RichFloat("CoarseStep", 0.25, "Coarse step",
                             "Level 1 = the finest parts merged where their mean thickness differs by less than this fraction (tips kept); 0 = level 1 as split top-down."));
      par.addParam(RichFloat("CoarseAreaFraction", 0.35, "Level 1 area fraction",
                             "Level 1's boundaries found with this larger area fraction and 0.05 above it (weak necks of bent poses); 0 = with the area fraction."));
      par.addParam(RichBool("SliceClosing", true, "Slice closing",
                            "Close a region of strong MSP change that separates nothing along the minimum slice of its thinnest vertex."));
      par.addParam(RichFloat("AreaFraction", 0.25, "Area fraction",
                             "Fraction of the area above the MSP-gradient threshold (more: more boundaries), in (0, 1)."));
      par.addParam(RichBool("RefinedMsp", false, "Refined MSP", "Segment the refined MSP (Eq. 3.3-3.4): part counts nearer a human's, about 1.5x the time."));
      break;
    case SKELETON:
      par.addParam(RichFloat("Salience", 2000, "Salience threshold",
                             "Branch-removal threshold (thesis Eq. 5.6): higher gives fewer branches; 0 keeps every node."));
      par.addParam(RichInt("Tips", 0, "Tips (0 = by salience)",
                           "Keep this many branch tips instead of using the salience threshold: the least salient branches are removed first, and thin parts (ears, horns) rank before thick legs."));
      par.addParam(RichBool("Parts", false, "One branch per limb",
                            "Segment the mesh (body + limbs, the segmentation filter's level 1) and keep each limb's most salient branch instead of the threshold or a tip count: the same tips in every pose of a shape; about 1.5× the time."));
      par.addParam(RichBool("Smoothing", false, "Path smoothing", "Path smoothing after each swap (Eq. 5.4-5.5)."));
      par.addParam(RichBool("Retrace", false, "Retrace chains", "Retrace the skeleton's chains along the surface and smooth them: clean curves instead of zigzagging chords, same branches."));
      par.addParam(RichFloat("ChordRatio", 1, "Chord deferral",
                             "A swap whose new edge is longer than this many times its ends' ball radii waits and a free triangle is collapsed first (limbs become chains); 0 = the thesis's swap order only."));
      par.addParam(RichFloat("NodeFraction", 0.25, "Dense nodes",
                             "Fraction of the pruned nodes along each kept edge put back on it, in (0, 1]: 0.25 gives a skeleton node for about four surface vertices."));
      par.addParam(RichFloat("MergeJunctions", 0.2, "Merge junctions",
                             "Junctions closer than this many ball radii along the skeleton become one (no branch of almost no length between them); 0 = never."));
      break;
    case SIMPLIFY: {
      par.addParam(RichInt("TargetFaceNum", std::max(1, m.fn / 2), "Target number of faces", "The face count of the result."));
      par.addParam(RichEnum("Scheme", 0,
                            QStringList() << "None (plain QEM)" << "Uniform over selected vertices" << "Per vertex from quality"
                                          << "Kho-Garland from quality",
                            "Weighting", "How vertex density is steered: by the selection (weight Omega) or by vertex quality "
                                         "mapped linearly onto [1, Omega max]."));
      par.addParam(RichFloat("Omega", 4, "Omega (selection weight)", "Uniform scheme: about Omega times the vertices in the selection."));
      par.addParam(RichFloat("OmegaMax", 4, "Omega max (quality weights)", "Per-vertex schemes: the weight of the highest quality."));
      par.addParam(RichEnum("Metric", 0, QStringList() << "QEM (positions)" << "Attribute (positions + UV)", "Metric",
                            "The attribute metric also keeps UVs in place (needs per-vertex or per-wedge texture coordinates)."));
      par.addParam(RichBool("PreserveBoundary", false, "Preserve boundary", "Never move or remove boundary vertices."));
      break;
    }
    case REPAIR:
      par.addParam(RichBool("Weld", true, "Weld", "Vertices at one place become one (files that repeat vertices per face or along seams)."));
      par.addParam(RichFloat("WeldDistance", 0, "Weld distance", "Weld vertices within this distance (mesh units); 0 = exactly coincident ones only."));
      par.addParam(RichBool("SplitNonManifold", true, "Split non-manifold",
                            "Sheets that touch at an edge or a vertex get their own vertices (copies appended after the mesh's)."));
      par.addParam(RichInt("FillHoles", 64, "Fill holes up to (edges)",
                           "Close boundary loops of at most this many edges (eye holes of scans, small gaps) with patches refined to the edge length around them; 0 = fill none."));
      par.addParam(RichBool("Orient", true, "Orient", "Turn faces flipped against their neighbours; closed parts face outward."));
      break;
  }
}

/// The menu classes of filter `id`, for either plugin API (`Iface` = FilterPlugin or
/// MeshFilterInterface: their FilterClass enums share these names). MeshLab has no
/// segmentation class: the segmentation sits with the quality and colouring filters.
template <class Iface>
typename Iface::FilterClass filter_class(FilterId id) {
  switch (info(id).kind) {
    case Kind::Measure:
      return typename Iface::FilterClass(Iface::Measure | Iface::Quality | Iface::VertexColoring);
    case Kind::Segmentation:
      return typename Iface::FilterClass(Iface::Quality | Iface::FaceColoring);
    case Kind::Cleaning:
      return Iface::Cleaning;
    case Kind::Remeshing:
      break;
  }
  return Iface::Remeshing;
}

/// Mesh components a filter writes (enabled before it runs).
inline int data_mask(FilterId id) {
  switch (id) {
    case MSP:
    case SDF:
      return MeshModel::MM_VERTQUALITY | MeshModel::MM_VERTCOLOR;
    case SEGMENT:
      return MeshModel::MM_FACEQUALITY | MeshModel::MM_FACECOLOR;
    case SKELETON:
      return MeshModel::MM_VERTQUALITY | MeshModel::MM_VERTCOLOR;
    case SIMPLIFY:
    case REPAIR:
      return MeshModel::MM_NONE;
  }
  return MeshModel::MM_NONE;
}

/// What a filter changes (MeshLab's post-condition mask): the components it
/// writes, or everything for the simplification and the repair, which rebuild the mesh.
inline int post_condition(FilterId id) {
  return id == SIMPLIFY || id == REPAIR ? int(MeshModel::MM_ALL) : data_mask(id);
}

/// Runs filter `id` on the current mesh of `md`. Throws on any error, with
/// the mesh unchanged.
inline Results apply(FilterId id, MeshDocument& md, const RichParameterList& par, vcg::CallBackPos* cb) {
  MeshModel* mm = md.mm();
  if (mm == nullptr) throw std::runtime_error("no current mesh");
  Progress p{cb, info(id).name, -1};
  require_triangles(mm->cm);  // refuse an empty mesh or a point cloud before enabling components
  mm->updateDataMask(data_mask(id));
  Results r;
  switch (id) {
    case MSP: {
      MspOptions o;
      o.slices = par.getInt("Slices");
      o.refine = par.getBool("Refine");
      o.scan_search = par.getEnum("RefineSearch") == 1;
      r = compute_msp(mm->cm, o, p);
      break;
    }
    case SDF: {
      SdfOptions o;
      o.rays = par.getInt("Rays");
      o.cone_degrees = par.getFloat("ConeAngle");
      r = compute_sdf(mm->cm, o, p);
      break;
    }
    case SEGMENT: {
      SegmentOptions o;
      o.levels = par.getInt("Levels");
      o.level = par.getInt("Level");
      o.max_parts = par.getInt("MaxParts");
      o.body_and_limbs = par.getBool("BodyAndLimbs");
      o.coarse_step = par.getFloat("CoarseStep");
      o.coarse_area_fraction = par.getFloat("CoarseAreaFraction");
      o.slice_closing = par.getBool("SliceClosing");
      o.area_fraction = par.getFloat("AreaFraction");
      o.refined_msp = par.getBool("RefinedMsp");
      r = compute_segmentation(mm->cm, o, p);
      break;
    }
    case SKELETON: {
      SkeletonOptions o;
      o.salience = par.getFloat("Salience");
      o.smoothing = par.getBool("Smoothing");
      o.retrace = par.getBool("Retrace");
      o.chord = par.getFloat("ChordRatio");
      o.node_fraction = par.getFloat("NodeFraction");
      o.merge_junctions = par.getFloat("MergeJunctions");
      o.tips = par.getInt("Tips");
      o.parts = par.getBool("Parts");
      slicekit::SkeletonResult s = compute_skeleton(mm->cm, o, p, r);
      MeshModel* layer = md.addNewMesh("", "Skeleton of " + mm->label(), false);
      layer->updateDataMask(MeshModel::MM_VERTQUALITY | MeshModel::MM_VERTCOLOR);
      fill_edge_mesh(layer->cm, s);
      SK_UPDATE_BOX_AND_NORMALS(layer);
      r.emplace_back("skeleton_layer", double(layer->id()));
      break;
    }
    case SIMPLIFY: {
      SimplifyOptions o;
      o.target_faces = par.getInt("TargetFaceNum");
      int scheme = par.getEnum("Scheme");
      if (scheme < 0 || scheme > 3) throw std::runtime_error("Scheme must be 0..3");
      o.scheme = Scheme(scheme);
      o.omega = par.getFloat("Omega");
      o.omega_max = par.getFloat("OmegaMax");
      o.attribute_metric = par.getEnum("Metric") == 1;
      o.preserve_boundary = par.getBool("PreserveBoundary");
      r = simplify(mm->cm, o, p);
      SK_UPDATE_BOX_AND_NORMALS(mm);
      break;
    }
    case REPAIR: {
      RepairOptions o;
      o.weld = par.getBool("Weld");
      o.weld_distance = par.getFloat("WeldDistance");
      o.split_non_manifold = par.getBool("SplitNonManifold");
      o.fill_holes = par.getInt("FillHoles");
      o.orient = par.getBool("Orient");
      r = repair(mm->cm, o, p);
      SK_UPDATE_BOX_AND_NORMALS(mm);
      break;
    }
  }
  return r;
}

}  // namespace slicekit_ml

#endif  // SLICEKIT_PLUGIN_GLUE_H
