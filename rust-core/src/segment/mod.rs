//! Hierarchical part segmentation from the MSP (thesis Ch. 4, METHOD.md §2),
//! and the benchmark metrics to judge it ([`metrics`]).
//!
//! One level, inside a part (a face mask): smooth the vertex MSP (3 Laplacian
//! iterations), take the face gradient magnitude (Eq. 4.1, radius ρ), the
//! threshold τ with a fixed area fraction above it (Eq. 4.2 as decided in
//! METHOD.md), the regions above τ with loop closing ([`regions`]), and a
//! region that still separates nothing closed along the minimum slice of its
//! thinnest vertex ([`Params::slice_closing`]: the MSP's own closed curve
//! around the thinner side); the faces
//! outside the regions fall into connected parts; each region touching
//! several parts is cut between them by max-flow with the hybrid capacity of
//! Eq. 4.4 ([`graph_cut`]); finally neighbouring parts merge where their
//! boundary is no part boundary: no thickness step (Eq. 4.3's |ΔRMSP|,
//! [`Params::min_thickness_step`]), a strip narrower than a few edges
//! ([`Params::min_part_width`]), a flat or convex boundary
//! ([`Params::min_boundary_concavity_deg`]); optionally the pairs below the
//! largest gap in log-salience (Eq. 4.3) are dropped too
//! ([`Params::salience_gap`]). Level k+1 runs the same inside every part
//! of level k, ignoring faces near earlier cuts when choosing τ, so levels
//! nest by construction and the number of parts is found automatically.
//! Last, level 1 is rebuilt from the finest level: its parts merged below a
//! large thickness step ([`Params::coarse_step`]; limbs stay: parts with a
//! single neighbour, and thinner parts attached to the rest along one
//! boundary loop, the others leading to limbs), so level 1 holds the
//! strongest volume boundaries found at any level (a leg found only at
//! level 2 in one pose is still a level-1 part); its parts that are patches
//! of the body, not limbs — the minimum slices of their vertices do not
//! close inside them — join the body; then read as a core and
//! its limbs ([`Params::core_and_limbs`]: the bulkiest part, grown by its
//! thicker neighbours, and each connected group of the other parts as one
//! part, so a leg cut at the knee is one level-1 part); the levels between
//! are intersected with it.

mod cleanup;
pub mod graph_cut;
mod level_one;
pub mod metrics;
pub mod regions;
mod salience;

use crate::mesh::{geometry, Mesh, MeshError, Topology, Vec3, NONE};
use crate::msp;
use level_one::{clean_within, coarsen_first_level, DETECT_SECOND};
use std::collections::HashSet;

/// Parameters, with the defaults of METHOD.md §2.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Params {
    /// Levels of the hierarchy (default 3).
    pub levels: usize,
    /// Gradient radius ρ in mean edge lengths (default 3).
    pub radius: f64,
    /// Area fraction above the threshold τ (default 0.25; with the merges
    /// below it scores 0.146 for 1 − RI on the benchmark against 0.148 at
    /// 0.20, and the pose sets match better: 0.853 vs 0.796, see README).
    pub area_fraction: f64,
    /// Parts smaller than this fraction of the mesh area merge into a
    /// neighbour (default 0.005).
    pub min_part: f64,
    /// A level that would exceed this many parts is not added.
    pub max_parts: Option<usize>,
    /// MSP slices (default 8).
    pub slices: usize,
    /// Drop boundaries below the largest gap in log-salience (default false:
    /// keeping all pairs and letting the levels set the granularity scored
    /// better on the benchmark, 0.225 vs 0.244 for 1 − RI at 0.15).
    pub salience_gap: bool,
    /// When the finest level has fewer than [`RETRY_BELOW_PARTS`] parts, the
    /// levels are built again with this (larger) area fraction and kept if
    /// they have more parts: shapes whose MSP steps are weak (bearings, fish,
    /// busts on the benchmark) then still get their boundaries. `None` = off.
    /// Default 0.30 (the area fraction + 0.05, see README).
    pub retry_area_fraction: Option<f64>,
    /// Adjacent parts whose RMSP (area-weighted mean MSP) differ by less than
    /// this fraction of the larger one merge, closest first: Eq. 4.3's
    /// salience is proportional to |RMSP(Pa) − RMSP(Pb)|, and a boundary
    /// without a thickness step is no volume boundary. Default 0.03; 0 = off.
    /// On the benchmark (README): 1 − RI 0.184 → 0.176, the parts of a plier's
    /// handle no longer split at every bump.
    pub min_thickness_step: f64,
    /// Segment the refined MSP (Eq. 3.3–3.4) instead of the plain one
    /// (default false). On the benchmark it gives part counts nearer the
    /// humans' and is less sensitive to `area_fraction`, but it is about 3×
    /// slower and less pose-consistent (README, Segmentation). Ignored when
    /// the MSP values are passed in.
    pub refined_msp: bool,
    /// Parts narrower than this many mean edge lengths (mean width =
    /// 2·area / boundary length) join the neighbour they share the longest
    /// border with: the strips a cut leaves are no parts. Default 2; 0 = off.
    pub min_part_width: f64,
    /// Adjacent parts whose shared boundary is flat or convex — a mean concave
    /// dihedral angle along it below this many degrees, convex edges counting
    /// 0 — merge, flattest first: parts meet at concave creases (the minima
    /// rule behind Eq. 4.4's dihedral term). Default 3°; 0 = off. It reads
    /// per-edge angles, so it depends on the mesh resolution (README).
    pub min_boundary_concavity_deg: f64,
    /// The exception to [`Params::min_boundary_concavity_deg`]: neighbours
    /// whose mean MSP differ by at least this fraction of the larger stay
    /// apart however flat their boundary (a leg cut at the elbow rather than
    /// at the shoulder is still a leg). Default 0.5; 0 = no exception.
    pub keep_thickness_step: f64,
    /// Slice closing: a region that separates no two parts is closed along
    /// the minimum slice of its thinnest vertex (a closed slice of a genus-0
    /// part always separates it). Default true.
    pub slice_closing: bool,
    /// Level 1 rebuilt from the finest level (with two or more levels): its
    /// parts merged where their thickness step (as in
    /// [`Params::min_thickness_step`]) is below this, closest first — except
    /// limbs, which stay: parts with a single neighbour (a head, a paw), and
    /// parts at least 15 % thinner than the rest that are attached to it
    /// along one boundary loop, the others leading to limbs only — so level
    /// 1 keeps the strongest volume boundaries found at any level; the levels
    /// between are cut by it (their parts intersected with level 1's), so
    /// they still nest. Default 0.25; 0 = off (level 1 as split top-down).
    pub coarse_step: f64,
    /// Level 1 as a core and its limbs (with two or more levels): the
    /// bulkiest part (largest Σ area · MSP), grown by every neighbour at
    /// least as thick as itself,
    /// is the core, and each connected group of the other parts (a limb with
    /// all its pieces) becomes one part. A leg cut in two by a bent knee is
    /// still one level-1 part; two legs folded against each other, each
    /// bordering the core and holding its own slices, stay two. Before
    /// that, a part whose vertices' minimum slices do not close inside it (a
    /// patch of the body's surface, not a limb) joins its bulkiest
    /// neighbour. Default true.
    pub core_and_limbs: bool,
    /// Level 1's boundaries found with this (larger) area fraction: with two
    /// or more levels and [`Params::coarse_step`] on, the levels are also
    /// built at this fraction and at 0.05 more (each on its own thread), and
    /// level 1 is made from *their* finest levels' boundaries and the finest
    /// level's own together (coarse merge, patches, core and limbs); every
    /// finer level is
    /// intersected with it (pieces below 2 % of the area snapped back, see
    /// `snap_small_pieces`). A larger fraction finds the weak necks of bent
    /// poses (a cat's lowered or turned head), the coarse merge drops what is
    /// no volume boundary. Default 0.35; 0 = off (level 1 from the finest
    /// level itself). On the pose sets (README): level-1 counts as the
    /// reference's in 39 of 40 poses (37 with 0.35 alone); benchmark 1 − RI
    /// 0.129 (0.134 with 0.35 alone), no model over twice its humans' part
    /// count.
    pub coarse_area_fraction: f64,
}

/// See [`Params::retry_area_fraction`].
pub const RETRY_BELOW_PARTS: usize = 3;

impl Params {
    /// Checks every field against its documented range; the error names the
    /// first field out of range, its range and the value given.
    pub fn validate(&self) -> Result<(), SegError> {
        let real = |name: &str, v: f64, ok: bool, range: &str| {
            if ok {
                Ok(())
            } else {
                Err(SegError::InvalidParams(format!(
                    "{name} must be {range}, got {v}"
                )))
            }
        };
        let count = |name: &str, v: usize, max: usize| {
            if (1..=max).contains(&v) {
                Ok(())
            } else {
                Err(SegError::InvalidParams(format!(
                    "{name} must be in 1..={max}, got {v}"
                )))
            }
        };
        let unit = |v: f64| (0.0..1.0).contains(&v);
        count("levels", self.levels, 8)?;
        count("slices", self.slices, 64)?;
        let r = self.radius;
        real(
            "radius",
            r,
            r > 0.0 && r <= 50.0,
            "in (0, 50] mean edge lengths",
        )?;
        let a = self.area_fraction;
        real("area_fraction", a, a > 0.0 && a < 1.0, "in (0, 1)")?;
        let m = self.min_part;
        real("min_part", m, (0.0..0.5).contains(&m), "in [0, 0.5)")?;
        if let Some(r) = self.retry_area_fraction {
            real("retry_area_fraction", r, r > 0.0 && r < 1.0, "in (0, 1)")?;
        }
        for (name, v) in [
            ("min_thickness_step", self.min_thickness_step),
            ("keep_thickness_step", self.keep_thickness_step),
            ("coarse_step", self.coarse_step),
            ("coarse_area_fraction", self.coarse_area_fraction),
        ] {
            real(name, v, unit(v), "in [0, 1)")?;
        }
        let w = self.min_part_width;
        real(
            "min_part_width",
            w,
            (0.0..=100.0).contains(&w),
            "in [0, 100]",
        )?;
        let c = self.min_boundary_concavity_deg;
        let ok = (0.0..=90.0).contains(&c);
        real("min_boundary_concavity_deg", c, ok, "in [0, 90] degrees")
    }
}

impl Default for Params {
    fn default() -> Self {
        Params {
            levels: 3,
            radius: 3.0,
            area_fraction: 0.25,
            min_part: 0.005,
            max_parts: None,
            slices: 8,
            salience_gap: false,
            retry_area_fraction: Some(0.30),
            min_thickness_step: 0.03,
            refined_msp: false,
            min_part_width: 2.0,
            min_boundary_concavity_deg: 3.0,
            keep_thickness_step: 0.5,
            slice_closing: true,
            coarse_step: 0.25,
            core_and_limbs: true,
            coarse_area_fraction: 0.35,
        }
    }
}

/// A node of the part tree.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PartNode {
    /// Label of this part in its level.
    pub label: u32,
    pub level: usize,
    /// Index in `tree` of the parent (level − 1), `None` at level 1.
    pub parent: Option<usize>,
    pub faces: usize,
    pub area: f64,
    /// Area-weighted mean MSP.
    pub rmsp: f64,
    /// Σ area·|K|³ (Eq. 4.3's Sal).
    pub salience: f64,
}

/// The hierarchy: per level a label per face (`0..n`, every label one
/// connected patch), and the part tree.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Segmentation {
    pub levels: Vec<Vec<u32>>,
    pub tree: Vec<PartNode>,
}

impl Segmentation {
    /// The finest level.
    pub fn finest(&self) -> &[u32] {
        self.levels.last().map(|v| v.as_slice()).unwrap_or(&[])
    }
    pub fn parts(&self, level: usize) -> usize {
        self.levels[level]
            .iter()
            .copied()
            .max()
            .map_or(0, |m| m as usize + 1)
    }
}

#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum SegError {
    #[error(transparent)]
    Mesh(#[from] MeshError),
    #[error(transparent)]
    Msp(#[from] msp::MspError),
    #[error("invalid segmentation parameters: {0}")]
    InvalidParams(String),
    #[error("cancelled")]
    Cancelled,
}

/// Per-face quantities shared by all levels.
pub(crate) struct Field {
    pub(crate) grad: Vec<f64>,
    pub(crate) area: Vec<f64>,
    pub(crate) face_msp: Vec<f64>,
    /// The smoothed MSP per vertex.
    pub(crate) vertex_msp: Vec<f64>,
    /// For walking slices (slice closing), built on first use.
    pub(crate) slice_surface: std::sync::OnceLock<msp::SliceSurface>,
    pub(crate) face_k: Vec<f64>,
    pub(crate) normals: Vec<Vec3>,
    pub(crate) total_area: f64,
    /// Mean edge length of the mesh.
    pub(crate) mean_edge: f64,
}

fn laplacian_smooth(mesh: &Mesh, topo: &Topology, v: &[f64], iterations: usize) -> Vec<f64> {
    let mut cur = v.to_vec();
    let mut nb: Vec<Vec<u32>> = vec![Vec::new(); mesh.n_vertices()];
    for e in &topo.edges {
        nb[e[0] as usize].push(e[1]);
        nb[e[1] as usize].push(e[0]);
    }
    for _ in 0..iterations {
        cur = (0..cur.len())
            .map(|i| {
                if nb[i].is_empty() {
                    cur[i]
                } else {
                    nb[i].iter().map(|&j| cur[j as usize]).sum::<f64>() / nb[i].len() as f64
                }
            })
            .collect();
    }
    cur
}

/// Segments the mesh. `msp_values` = the MSP per vertex (computed when `None`).
pub fn segment(
    mesh: &Mesh,
    topo: &Topology,
    msp_values: Option<&[f64]>,
    params: &Params,
) -> Result<Segmentation, SegError> {
    segment_with_progress(mesh, topo, msp_values, params, None)
}

/// [`segment`] with a progress callback (fraction done; `false` cancels):
/// the MSP takes the first 60 %, the levels the rest, reported part by part.
pub fn segment_with_progress(
    mesh: &Mesh,
    topo: &Topology,
    msp_values: Option<&[f64]>,
    params: &Params,
    progress: Option<msp::Progress>,
) -> Result<Segmentation, SegError> {
    params.validate()?;
    topo.require_manifold()?;
    // The dihedral angles of Eq. 4.4 and the concavity rule read face
    // normals: flipped faces are turned first (labels stay per face id).
    let fixed = crate::mesh::orient::if_inconsistent(mesh, topo);
    let (mesh, topo) = fixed.as_ref().map_or((mesh, topo), |(m, t)| (m, t));
    let owned;
    let values = match msp_values {
        Some(v) => v,
        None => {
            let scaled = |f: f32| progress.is_none_or(|p| p(0.6 * f));
            let prog: Option<msp::Progress> = progress.map(|_| &scaled as msp::Progress);
            // Only the perimeters are read (plus c_dev for the refinement).
            let mp = msp::Params {
                slices: params.slices,
                refine: params.refined_msp,
                slice_stats: params.refined_msp,
                ..Default::default()
            };
            owned = msp::compute(mesh, topo, &mp, prog)
                .map_err(|e| {
                    if e == msp::MspError::Cancelled {
                        SegError::Cancelled
                    } else {
                        e.into()
                    }
                })?
                .values();
            &owned
        }
    };
    let smooth = laplacian_smooth(mesh, topo, values, 3);
    let mean_edge = geometry::mean_edge_length(mesh, topo);
    let area = geometry::face_areas(mesh);
    let field = Field {
        grad: msp::gradient::face_gradient_magnitude(
            mesh,
            topo,
            &smooth,
            params.radius * mean_edge,
        ),
        face_msp: mesh
            .triangles
            .iter()
            .map(|t| t.iter().map(|&v| smooth[v as usize]).sum::<f64>() / 3.0)
            .collect(),
        face_k: salience::face_gaussian_curvature(mesh, &area),
        vertex_msp: smooth,
        slice_surface: std::sync::OnceLock::new(),
        normals: geometry::face_normals(mesh),
        total_area: area.iter().sum(),
        area,
        mean_edge,
    };
    let caf = params.coarse_area_fraction;
    // Level 1's boundaries: the finest levels at the coarse area fraction and
    // at DETECT_SECOND more, each on its own thread.
    let detect_params: Vec<Params> =
        if params.levels >= 2 && params.coarse_step > 0.0 && caf > params.area_fraction {
            [caf, caf + DETECT_SECOND]
                .into_iter()
                .filter(|&af| af < 1.0)
                .map(|af| Params {
                    area_fraction: af,
                    ..params.clone()
                })
                .collect()
        } else {
            Vec::new()
        };
    // The levels on this thread (progress is reported from it: hosts' callbacks
    // stay on their thread), level 1's own boundaries beside them.
    // A cancel seen here stops the other threads too (they never call the host).
    let cancelled = std::sync::atomic::AtomicBool::new(false);
    let relay = |f: f32| {
        let go = progress.is_none_or(|p| p(f));
        if !go {
            cancelled.store(true, std::sync::atomic::Ordering::Relaxed);
        }
        go
    };
    let watch = |_: f32| !cancelled.load(std::sync::atomic::Ordering::Relaxed);
    let main_progress: Option<msp::Progress> = progress.map(|_| &relay as msp::Progress);
    let side_progress: Option<msp::Progress> = progress.map(|_| &watch as msp::Progress);
    let (seg, detect) = std::thread::scope(|scope| {
        let sides: Vec<_> = detect_params
            .iter()
            .map(|p| {
                let field = &field;
                scope.spawn(move || build_levels(mesh, topo, field, p, mean_edge, side_progress))
            })
            .collect();
        let seg =
            build_levels(mesh, topo, &field, params, mean_edge, main_progress).and_then(|first| {
                choose_retry(mesh, topo, &field, params, mean_edge, main_progress, first)
            });
        // A panic there is passed on as it is (the C ABI's guard catches it).
        let detect: Vec<_> = sides
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect();
        (seg, detect)
    });
    let seg = seg?;
    // Level 1's boundaries: those of the finest level and of the coarse
    // fractions' finest levels together (the pieces of their intersection,
    // cleaned as a split is).
    let mut finest = Vec::new();
    if !detect.is_empty() {
        finest.extend(seg.levels.last().cloned());
    }
    for d in detect {
        finest.extend(d?.levels.pop());
    }
    let detect = finest.into_iter().reduce(|a, b| {
        let cut = intersect(topo, &a, &b);
        clean_within(mesh, topo, &field, params, &vec![0; cut.len()], &cut)
    });
    Ok(coarsen_first_level(
        mesh,
        topo,
        &field,
        seg,
        params,
        detect.as_deref(),
    ))
}

/// [`Params::retry_area_fraction`]: the levels built again when too few parts.
fn choose_retry(
    mesh: &Mesh,
    topo: &Topology,
    field: &Field,
    params: &Params,
    mean_edge: f64,
    progress: Option<msp::Progress>,
    first: Segmentation,
) -> Result<Segmentation, SegError> {
    let finest = |s: &Segmentation| {
        s.levels
            .last()
            .and_then(|l| l.iter().max())
            .map_or(0, |&m| m as usize + 1)
    };
    if let Some(retry) = params.retry_area_fraction {
        if finest(&first) < RETRY_BELOW_PARTS && retry > params.area_fraction {
            let again = Params {
                area_fraction: retry,
                ..params.clone()
            };
            let second = build_levels(mesh, topo, field, &again, mean_edge, progress)?;
            if finest(&second) > finest(&first) {
                return Ok(second);
            }
        }
    }
    Ok(first)
}

/// The part tree of nested levels: per level and label, the part's size,
/// RMSP and salience (Eq. 4.3's Sal), and its parent in the level above.
fn part_tree(levels: &[Vec<u32>], field: &Field) -> Vec<PartNode> {
    let mut tree = Vec::new();
    let mut prev_first = 0;
    for (li, labels) in levels.iter().enumerate() {
        let k = labels.iter().copied().max().map_or(0, |m| m as usize + 1);
        let mut nodes: Vec<PartNode> = (0..k)
            .map(|l| PartNode {
                label: l as u32,
                level: li + 1,
                parent: None,
                faces: 0,
                area: 0.0,
                rmsp: 0.0,
                salience: 0.0,
            })
            .collect();
        for (f, &l) in labels.iter().enumerate() {
            let n = &mut nodes[l as usize];
            n.faces += 1;
            n.area += field.area[f];
            n.rmsp += field.area[f] * field.face_msp[f];
            n.salience += field.area[f] * field.face_k[f].abs().powi(3);
            if li > 0 {
                n.parent = Some(prev_first + levels[li - 1][f] as usize);
            }
        }
        for n in &mut nodes {
            n.rmsp /= n.area.max(f64::MIN_POSITIVE);
        }
        prev_first = tree.len();
        tree.extend(nodes);
    }
    tree
}

/// The connected pieces of the faces with the same label in both `a` and `b`,
/// numbered in face order.
fn intersect(topo: &Topology, a: &[u32], b: &[u32]) -> Vec<u32> {
    let all = vec![true; a.len()];
    regions::pieces(topo, &all, |f, g| a[f] == a[g] && b[f] == b[g]).0
}

/// The levels (§4.3) on a prepared field.
fn build_levels(
    mesh: &Mesh,
    topo: &Topology,
    field: &Field,
    params: &Params,
    mean_edge: f64,
    progress: Option<msp::Progress>,
) -> Result<Segmentation, SegError> {
    let nf = mesh.n_faces();
    let mut levels: Vec<Vec<u32>> = Vec::new();
    // Level 1 starts from the connected components: each is split on its own.
    let mut prev: Vec<u32> = topo.face_component.clone();
    for level in 1..=params.levels {
        let near_cut = if level == 1 {
            vec![false; nf]
        } else {
            near_boundaries(mesh, topo, &prev, params.radius * mean_edge)
        };
        let mut labels = vec![NONE; nf];
        let mut next = 0u32;
        let nparts = prev.iter().copied().max().map_or(0, |m| m as usize + 1);
        for part in 0..nparts as u32 {
            let mask: Vec<bool> = prev.iter().map(|&l| l == part).collect();
            let sub = split_part(mesh, topo, field, &mask, &near_cut, params);
            let done =
                ((level - 1) as f32 + (part + 1) as f32 / nparts as f32) / params.levels as f32;
            if progress.is_some_and(|p| !p(0.6 + 0.4 * done)) {
                return Err(SegError::Cancelled);
            }
            let base = next;
            for f in 0..nf {
                if mask[f] {
                    labels[f] = base + sub[f];
                }
            }
            next += sub
                .iter()
                .zip(&mask)
                .filter(|(_, m)| **m)
                .map(|(s, _)| *s)
                .max()
                .map_or(0, |m| m + 1);
        }
        if level > 1 && params.max_parts.is_some_and(|m| next as usize > m) {
            break;
        }
        levels.push(labels.clone());
        prev = labels;
    }
    let tree = part_tree(&levels, field);
    Ok(Segmentation { levels, tree })
}

/// Faces within `radius` (by centroid) of a face on a label boundary.
fn near_boundaries(mesh: &Mesh, topo: &Topology, labels: &[u32], radius: f64) -> Vec<bool> {
    let nf = mesh.n_faces();
    let cen: Vec<Vec3> = (0..nf)
        .map(|f| {
            let [a, b, c] = mesh.corners(f);
            (a + b + c) / 3.0
        })
        .collect();
    let mut near = vec![false; nf];
    let seeds: Vec<usize> = (0..nf)
        .filter(|&f| {
            topo.face_neighbors[f]
                .iter()
                .any(|&g| g != NONE && labels[g as usize] != labels[f])
        })
        .collect();
    let mut stack = Vec::new();
    // The faces each seed's fill has met: `seen[f] == seed index + 1`.
    let mut seen = vec![0u32; nf];
    for (k, &s) in seeds.iter().enumerate() {
        let stamp = k as u32 + 1;
        stack.clear();
        stack.push(s);
        near[s] = true;
        seen[s] = stamp;
        while let Some(f) = stack.pop() {
            for &g in &topo.face_neighbors[f] {
                if g != NONE
                    && seen[g as usize] != stamp
                    && (cen[g as usize] - cen[s]).length() <= radius
                {
                    near[g as usize] = true;
                    seen[g as usize] = stamp;
                    stack.push(g as usize);
                }
            }
        }
    }
    near
}

/// Splits one part (the faces where `mask`) into sub-parts; returns a dense
/// sub-label per face (meaningful where `mask`).
fn split_part(
    mesh: &Mesh,
    topo: &Topology,
    field: &Field,
    mask: &[bool],
    ignore: &[bool],
    params: &Params,
) -> Vec<u32> {
    let nf = mesh.n_faces();
    let mut out = vec![0u32; nf];
    let part_faces = mask.iter().filter(|m| **m).count();
    let min_area = params.min_part * field.total_area;
    if part_faces < 20 {
        return out;
    }
    let tau = regions::threshold(&field.grad, &field.area, mask, ignore, params.area_fraction);
    let cap = (nf as f64 * 0.03) as usize + 1;
    let mut region = regions::regions(
        topo,
        &field.grad,
        &field.area,
        mask,
        tau,
        0.002 * field.total_area,
        cap,
    );
    if params.slice_closing {
        regions::close_with_slices(
            mesh,
            topo,
            field,
            mask,
            &mut region,
            min_area,
            params.slices,
        );
    }
    // Parts: components of the masked faces outside every region; small ones
    // become region faces.
    let outside: Vec<bool> = (0..nf).map(|f| mask[f] && region[f] == NONE).collect();
    let (mut part, np) = regions::components(topo, &outside);
    let mut part_area = vec![0.0; np];
    for f in 0..nf {
        if part[f] != NONE {
            part_area[part[f] as usize] += field.area[f];
        }
    }
    let big: Vec<bool> = part_area.iter().map(|&a| a >= min_area).collect();
    if big.iter().filter(|b| **b).count() < 2 {
        return out;
    }
    for f in 0..nf {
        if part[f] != NONE && !big[part[f] as usize] {
            part[f] = NONE;
            region[f] = u32::MAX - 1; // a leftover: assigned like region faces
        }
    }
    // Assign region faces to parts: per connected set of unassigned faces,
    // cut it between the parts it touches, smallest part first.
    let unassigned: Vec<bool> = (0..nf).map(|f| mask[f] && part[f] == NONE).collect();
    let (blob, nb) = regions::components(topo, &unassigned);
    let avg = graph_cut::averages(mesh, topo, field, mask);
    for b in 0..nb as u32 {
        let faces: Vec<usize> = (0..nf).filter(|&f| blob[f] == b).collect();
        let mut touching: Vec<u32> = faces
            .iter()
            .flat_map(|&f| {
                topo.face_neighbors[f]
                    .iter()
                    .filter(|&&g| g != NONE && part[g as usize] != NONE)
                    .map(|&g| part[g as usize])
            })
            .collect::<HashSet<_>>()
            .into_iter()
            .collect();
        touching.sort_by(|a, b| {
            part_area[*a as usize]
                .total_cmp(&part_area[*b as usize])
                .then(a.cmp(b))
        });
        if touching.is_empty() {
            continue;
        }
        let mut remaining: Vec<usize> = faces.clone();
        for (k, &p) in touching.iter().enumerate() {
            if k + 1 == touching.len() {
                for &f in &remaining {
                    part[f] = p;
                }
                break;
            }
            let side = graph_cut::cut(mesh, topo, field, &remaining, &part, p, avg);
            let mut rest = Vec::new();
            for (i, &f) in remaining.iter().enumerate() {
                if side[i] {
                    part[f] = p;
                } else {
                    rest.push(f);
                }
            }
            remaining = rest;
        }
    }
    // Faces still unassigned (a blob touching no part): nearest labelled neighbour.
    cleanup::fill_unassigned(topo, mask, &mut part);
    let labels = cleanup::clean_labels(topo, field, mask, &part, min_area);
    let labels =
        salience::merge_similar_thickness(topo, field, mask, &labels, params.min_thickness_step);
    let labels = cleanup::merge_slivers(
        mesh,
        topo,
        field,
        mask,
        &labels,
        params.min_part_width * field.mean_edge,
    );
    let labels = salience::merge_flat_boundaries(
        mesh,
        topo,
        field,
        mask,
        &labels,
        params.min_boundary_concavity_deg.to_radians(),
        params.keep_thickness_step,
    );
    let labels = if params.salience_gap {
        salience::drop_weak_boundaries(topo, field, mask, &labels)
    } else {
        labels
    };
    for f in 0..nf {
        if mask[f] {
            out[f] = labels[f];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::level_one::*;
    use super::*;
    use crate::mesh::shapes;
    use crate::segment::salience::tests::plain_field;
    use std::collections::HashMap;

    /// A cylinder cut by height into a chain of bands A–B–C–D–E (labels
    /// 0..5); B is the largest.
    fn banded_cylinder() -> (Mesh, Topology, Vec<u32>) {
        let m = shapes::cylinder(1.0, 10.0, 16, 40);
        let topo = Topology::new(&m);
        let labels = (0..m.n_faces())
            .map(|f| {
                let [a, b, c] = m.corners(f);
                let z = (a.z + b.z + c.z) / 3.0;
                [-3.0, 1.0, 2.0, 3.5].iter().filter(|&&t| z > t).count() as u32
            })
            .collect();
        (m, topo, labels)
    }

    /// The new label of each of the five bands (each band must be uniform).
    fn of_band(labels: &[u32], out: &[u32]) -> [u32; 5] {
        let mut of_band = [NONE; 5];
        for (f, &l) in labels.iter().enumerate() {
            assert!(of_band[l as usize] == NONE || of_band[l as usize] == out[f]);
            of_band[l as usize] = out[f];
        }
        of_band
    }

    #[test]
    fn a_parameter_out_of_range_is_named_in_the_error() {
        assert_eq!(Params::default().validate(), Ok(()));
        type Spoil = fn(&mut Params);
        let cases: [(&str, Spoil); 8] = [
            ("levels must be in 1..=8, got 9", |p| p.levels = 9),
            ("slices must be in 1..=64, got 0", |p| p.slices = 0),
            (
                "radius must be in (0, 50] mean edge lengths, got NaN",
                |p| p.radius = f64::NAN,
            ),
            ("area_fraction must be in (0, 1), got 1", |p| {
                p.area_fraction = 1.0
            }),
            ("min_part must be in [0, 0.5), got -1", |p| {
                p.min_part = -1.0
            }),
            ("retry_area_fraction must be in (0, 1), got 0", |p| {
                p.retry_area_fraction = Some(0.0)
            }),
            ("coarse_area_fraction must be in [0, 1), got inf", |p| {
                p.coarse_area_fraction = f64::INFINITY
            }),
            (
                "min_boundary_concavity_deg must be in [0, 90] degrees, got 91",
                |p| p.min_boundary_concavity_deg = 91.0,
            ),
        ];
        for (message, spoil) in cases {
            let mut p = Params::default();
            spoil(&mut p);
            assert_eq!(p.validate(), Err(SegError::InvalidParams(message.into())));
        }
    }

    #[test]
    fn the_coarse_merge_keeps_the_tips() {
        // Equal thickness everywhere: the inner bands B–C–D merge, the tips
        // A and E (one neighbour each) stay.
        let (m, topo, labels) = banded_cylinder();
        let field = plain_field(&m, &topo);
        let g = of_band(&labels, &merge_all_but_tips(&topo, &field, &labels, 0.25));
        assert!(
            g[1] == g[2] && g[2] == g[3] && g[0] != g[1] && g[4] != g[1] && g[0] != g[4],
            "{g:?}"
        );
        let mut out = merge_all_but_tips(&topo, &field, &labels, 0.25);
        out.sort_unstable();
        out.dedup();
        assert_eq!(out, [0, 1, 2], "dense labels");
    }

    #[test]
    fn limbs_are_found_by_boundary_loops_and_thickness() {
        // Bands A–B–C–D–E with D cut in two halves (label 5 for x > 0), so
        // that E borders two parts along its one boundary loop.
        let (m, topo, bands) = banded_cylinder();
        let labels: Vec<u32> = (0..m.n_faces())
            .map(|f| {
                let [a, b, c] = m.corners(f);
                if bands[f] == 3 && a.x + b.x + c.x > 0.0 {
                    5
                } else {
                    bands[f]
                }
            })
            .collect();
        let limbs = |thick: [f64; 6]| {
            let mut field = plain_field(&m, &topo);
            for (f, &l) in labels.iter().enumerate() {
                field.face_msp[f] = thick[l as usize];
            }
            limb_parts(&topo, &labels, &PartGraph::new(&topo, &field, &labels))
        };
        // E 35 % thinner than D: a limb; then D (both halves) with E is 37 %
        // thinner than B–C: a limb too. A has one neighbour. B–C never.
        assert_eq!(
            limbs([0.5, 1.0, 0.9, 0.6, 0.4, 0.62]),
            [true, false, false, true, true, true]
        );
        // E about as thick as D: one cluster, thinner than B–C, one limb.
        assert_eq!(
            limbs([0.5, 1.0, 0.9, 0.6, 0.58, 0.62]),
            [true, false, false, true, true, true]
        );
        // E thicker than D (a bulb beyond a neck): E is no limb, so D has
        // two open loops and is none either.
        assert_eq!(
            limbs([0.5, 1.0, 0.9, 0.6, 0.9, 0.62]),
            [true, false, false, false, false, false]
        );
    }

    #[test]
    fn a_patch_of_the_body_joins_it_and_a_limb_stays() {
        // A cylinder: the body (z < 2.5), a half-ring patch on its side
        // (|z| < 1.5, x > 0) and the top end (z > 2.5) as a limb. The ring
        // slices of the patch's vertices run half outside it; the end's stay
        // inside it.
        let m = shapes::cylinder(1.0, 10.0, 24, 40);
        let topo = Topology::new(&m);
        let labels: Vec<u32> = (0..m.n_faces())
            .map(|f| {
                let [a, b, c] = m.corners(f);
                let (x, z) = ((a.x + b.x + c.x) / 3.0, (a.z + b.z + c.z) / 3.0);
                if z > 2.5 {
                    2
                } else if z.abs() < 1.5 && x > 0.0 {
                    1
                } else {
                    0
                }
            })
            .collect();
        let field = plain_field(&m, &topo);
        let out = merge_patches(&m, &topo, &field, &labels, 8);
        for (f, &l) in labels.iter().enumerate() {
            assert_eq!(out[f], u32::from(l == 2), "face {f} (label {l})");
        }
    }

    #[test]
    fn core_and_limbs_merge_each_limb_and_grow_the_core_by_thicker_parts() {
        // Band thickness (face MSP) is given.
        let (m, topo, labels) = banded_cylinder();
        let groups = |thick: [f64; 5]| {
            let mut field = plain_field(&m, &topo);
            for (f, &l) in labels.iter().enumerate() {
                field.face_msp[f] = thick[l as usize];
            }
            of_band(&labels, &core_and_limbs(&m, &topo, &field, &labels, 8))
        };
        // B thickest: the core is B; A is one limb, C–D–E another.
        let g = groups([0.5, 1.0, 0.5, 0.4, 0.3]);
        assert!(
            g[0] != g[1] && g[1] != g[2] && g[2] == g[3] && g[3] == g[4],
            "{g:?}"
        );
        // C thicker than B: it joins the core; D–E stay one limb.
        let g = groups([0.5, 1.0, 1.2, 0.4, 0.3]);
        assert!(
            g[0] != g[1] && g[1] == g[2] && g[2] != g[3] && g[3] == g[4],
            "{g:?}"
        );
        // Fewer than three parts: unchanged.
        let two: Vec<u32> = labels.iter().map(|&l| u32::from(l > 1)).collect();
        let field = plain_field(&m, &topo);
        assert_eq!(core_and_limbs(&m, &topo, &field, &two, 8), two);
    }

    #[test]
    fn a_part_with_over_half_the_cores_bulk_takes_no_limb() {
        // Bands along a tube: A (z < -3), the core B (-3..-1, thickest), C
        // (-1..3) and D (z > 3) hanging from C.
        let m = shapes::cylinder(1.0, 10.0, 16, 40);
        let topo = Topology::new(&m);
        let labels: Vec<u32> = (0..m.n_faces())
            .map(|f| {
                let [a, b, c] = m.corners(f);
                let z = (a.z + b.z + c.z) / 3.0;
                [-3.0, -1.0, 3.0].iter().filter(|&&t| z > t).count() as u32
            })
            .collect();
        let parts = |c_thick: f64| {
            let mut field = plain_field(&m, &topo);
            for (f, &l) in labels.iter().enumerate() {
                field.face_msp[f] = [0.5, 1.0, c_thick, 0.05][l as usize];
            }
            let out = core_and_limbs(&m, &topo, &field, &labels, 8);
            out.iter().copied().max().map_or(0, |x| x + 1)
        };
        // C twice B's length at 0.4 of its thickness: 0.8 × B's bulk, no
        // limb of B — D stays apart (A, B, C, D).
        assert_eq!(parts(0.4), 4);
        // C at 0.15 of B's thickness: 0.3 × its bulk, a limb; D joins it.
        assert_eq!(parts(0.15), 3);
    }

    #[test]
    fn limbs_side_by_side_stay_apart_but_halves_of_one_limb_join() {
        // A tube of radius 1 along z; its slices are rings around it.
        let m = shapes::cylinder(1.0, 10.0, 16, 40);
        let topo = Topology::new(&m);
        let centre = |f: usize| {
            let [a, b, c] = m.corners(f);
            (a + b + c) / 3.0
        };
        let parts = |labels: &[u32]| {
            let mut field = plain_field(&m, &topo);
            for (f, &l) in labels.iter().enumerate() {
                // The core (label 0) is far the thickest.
                field.face_msp[f] = if l == 0 { 10.0 } else { 1.0 };
            }
            let out = core_and_limbs(&m, &topo, &field, labels, 8);
            out.iter().copied().max().map_or(0, |x| x + 1)
        };
        // Two bands, z < 1 and z > 1, meeting each other and a core patch
        // on one side (x > 0.5, 0 < z < 2): each holds the rings of its
        // vertices (all but those through the patch) — two limbs.
        let bands: Vec<u32> = (0..m.n_faces())
            .map(|f| {
                let c = centre(f);
                if c.x > 0.5 && c.z > 0.0 && c.z < 2.0 {
                    0
                } else {
                    1 + u32::from(c.z > 1.0)
                }
            })
            .collect();
        assert_eq!(parts(&bands), 3);
        // The tube above a core band, cut lengthwise into two halves: every
        // ring runs through both, so they are one limb.
        let halves: Vec<u32> = (0..m.n_faces())
            .map(|f| {
                let c = centre(f);
                if c.z < -2.0 {
                    0
                } else {
                    1 + u32::from(c.x > 0.0)
                }
            })
            .collect();
        assert_eq!(parts(&halves), 2);
    }

    /// `a` and `b` are the same partition (labels renamed).
    fn same_partition(a: &[u32], b: &[u32]) -> bool {
        let (mut ab, mut ba) = (HashMap::new(), HashMap::new());
        a.iter()
            .zip(b)
            .all(|(&x, &y)| *ab.entry(x).or_insert(y) == y && *ba.entry(y).or_insert(x) == x)
    }

    #[test]
    fn small_pieces_of_a_finest_part_follow_the_rest_of_it() {
        // Rows 0.1 high on a cylinder of height 10: one row is 1 % of the area.
        let m = shapes::cylinder(1.0, 10.0, 16, 100);
        let topo = Topology::new(&m);
        let field = plain_field(&m, &topo);
        let z = |f: usize| {
            let [a, b, c] = m.corners(f);
            (a.z + b.z + c.z) / 3.0
        };
        let split =
            |t: f64| -> Vec<u32> { (0..m.n_faces()).map(|f| u32::from(z(f) > t)).collect() };
        let finest = split(0.0);
        // Level 1 a row above the finest boundary: the row follows its finest part.
        let snapped = snap_small_pieces(&field, &split(0.1), &finest);
        assert!(same_partition(&snapped, &finest));
        // Two units above: a fifth of the area, a real level-1 boundary, kept.
        let far = split(2.0);
        assert!(same_partition(
            &snap_small_pieces(&field, &far, &finest),
            &far
        ));
    }
}
