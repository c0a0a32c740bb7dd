//! Curve skeletons by greedy edge-swap degeneration (thesis Ch. 5,
//! METHOD.md §3, skeleton_degeneration.md).
//!
//! 1. Shrink: every vertex moves to the area centroid of its (unrefined) MSP
//!    slice; connectivity is kept.
//! 2. Degenerate the shrunk mesh to a graph by homotopy-guarded edge swaps,
//!    highest cost C(e) (Eq. 5.3) first, smoothing after each swap (Eq. 5.4–5.5);
//!    see [`edge_swap`] for the rules and why the loop terminates. Every
//!    vertex survives: the graph is dense, and its cycle rank is the genus.
//! 3. Remove hairs and redundant strands (a long strand only when it ends
//!    beside another along the surface too), then branches whose salience
//!    (Eq. 5.6, lengths over `0.67 √area`, which a pose does not change) is
//!    below the one user threshold ([`branches`]); a chain standing for half
//!    its component (the trunk) is never removed.
//! 4. Embed: cycle edges whose segment hides the loop they stand for follow
//!    a surface path with the same cocycle word ([`retrace::reembed_cycles`]);
//!    dense nodes go back along kept edges ([`dense`]); long chords follow the surface
//!    ([`retrace::reembed`]); junctions a sliver apart along the skeleton
//!    become one ([`branches::merge_close_junctions`], a homotopy equivalence).
//! 5. Map: each node's surface region grows from its own vertex over the
//!    surface ([`mapping::grow_regions`]).
//!
//! Each connected component is skeletonised on its own. [`transfer`] carries
//! a skeleton to another pose of the same mesh.

pub mod branches;
pub mod cocycle;
pub mod complex;
pub mod dense;
pub mod edge_swap;
mod grid;
pub mod limbs;
pub mod mapping;
mod paths;
pub mod queue;
pub mod retrace;
pub mod transfer;

use crate::mesh::{Mesh, MeshError, Topology, Vec3};
use crate::msp;

#[derive(Debug, thiserror::Error)]
pub enum SkeletonError {
    #[error(transparent)]
    Mesh(#[from] MeshError),
    #[error("skeleton: {0}")]
    Input(String),
    #[error(transparent)]
    Msp(#[from] msp::MspError),
    #[error("skeleton: internal error: {0}")]
    Internal(String),
    #[error("cancelled")]
    Cancelled,
}

/// Parameters, with documented defaults.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Params {
    /// Salience threshold of branch removal (Eq. 5.6, lengths over the
    /// area-based `r_M` of [`branches::reference_length`]); 0 keeps every node.
    /// Default 2000: with chord deferral, the horse at 40 k and 97 k faces
    /// keeps its four legs, head and ears (7 tips), six TOSCA horse poses
    /// 8–9 tips, the cow 8, the Sumner cat 4–7 in its ten poses (README,
    /// Skeleton: the sweep).
    pub salience: f64,
    /// Keep this many tips instead (0 = off, the default): branches are
    /// removed least salient first (Eq. 5.6) until `tips` are left, and
    /// `salience` is not used. The poses of one shape rank their branches
    /// alike even where the salience values move: with 7 tips eight of the
    /// nine Sumner cat poses keep the reference pose's legs, ears and tail,
    /// with 8 four of the five closed TOSCA horse poses its tips — at the
    /// default threshold the counts are 4–7 and 8–9 (README, Skeleton; test
    /// `a_tip_count_keeps_the_same_limbs_across_poses`). A higher count
    /// never gives fewer branches.
    #[serde(default)]
    pub tips: usize,
    /// One branch per limb of the segmentation instead of a threshold
    /// (default false): the mesh is segmented at the default settings
    /// (issue 4's level 1, body + limbs: the same level-1 count in all 40
    /// poses of the data's five pose sets), and branches are removed least
    /// salient first (Eq. 5.6) while their tip lies in the body or shares
    /// its limb with another tip ([`branches::Cut::Parts`]). The tip count
    /// is then the number of limbs the skeleton reaches, however the
    /// salience values move with the pose. `salience` and `tips` are not
    /// used. The segmentation runs beside the (single-threaded)
    /// degeneration; the skeleton takes 1.1–1.6× as long (README).
    #[serde(default)]
    pub parts: bool,
    /// Path smoothing after each swap (Eq. 5.4–5.5), default false:
    /// smoothing (restricted to swaps within two mean edge lengths) moves
    /// nodes out of the solid — 93–99 % inside with it, 99–100 % without
    /// (README).
    pub smoothing: bool,
    /// MSP slices (default 8).
    pub slices: usize,
    /// Chord deferral (default 1; 0 = off, the swaps in Eq. 5.3 order
    /// only). A flip whose new edge is longer than `chord` × the sum of its
    /// ends' ball radii (MSP / 2π) would join distant parts of the shrunk
    /// mesh; such flips wait until no other swap is legal, and even then a
    /// triangle with a free edge (around the first puncture) is collapsed
    /// first. Limbs then degenerate to chains along their axis instead of
    /// fans of chords into the body (README, Skeleton).
    pub chord: f64,
    /// Put pruned nodes that lie along a kept edge back on it (dense nodes,
    /// thesis §5.2.5), [`Params::node_fraction`] of them; default true.
    pub dense: bool,
    /// Dense nodes per candidate (in (0, 1], default 0.25). The candidates
    /// of a kept edge are the pruned nodes along it (each a surface vertex
    /// whose slice centroid lies there); a quarter of them go back, spread
    /// evenly along the edge, so a dense node stands for about four surface
    /// vertices at any resolution. The spacing once was a fixed 0.25 mean
    /// edge lengths — as many nodes per length at every resolution, so the
    /// kept fraction fell as the resolution rose (armadillo 29 k / 73 k:
    /// 6.9 / 4.3 %); now 10.5–34.6 % on 15 models (README, Skeleton).
    pub node_fraction: f64,
    /// Junctions closer than this many ball radii along the skeleton are one
    /// junction: a junction-to-junction chain shorter than `merge_junctions ×
    /// max(r_a, r_b)` is contracted to its end with the larger radius
    /// ([`branches::merge_close_junctions`]; a homotopy equivalence, so
    /// cycles stay). Default 0.2; 0 = never. Six of eleven test models had
    /// such a chain at 0.01–0.14 r — a bone of nothing between two halves
    /// of one junction in an armature (README, Skeleton).
    pub merge_junctions: f64,
    /// Re-embed cycle edges that hide their loop and long edges (flip
    /// chords) along the shrunk surface, through pruned vertices (default true).
    pub reembed: bool,
    /// Retrace the tree chains along the shrunk surface and smooth them
    /// ([`retrace::retrace_chains`], [`retrace::smooth_chains`]); default
    /// false. The degeneration leaves chains of long chords that zigzag
    /// across the shape; retraced, limbs and spine become clean curves
    /// (README, Skeleton: pictures). Off by default for now: the branch
    /// structure is unchanged (so its errors stay), the dense-node fraction
    /// falls where the chords carried many dense nodes (horse 10.7 → 3.7 %)
    /// and fewer nodes lie within 25 % of r.
    pub retrace: bool,
    /// Exact homology check every this many steps (0 = off; for tests).
    pub check_every: usize,
    /// Tests: a real 1-cochain on the surface edges, `f(p_a, p_b)` for the
    /// edge a → b, carried through the flips; returned per output edge in
    /// [`Skeleton::transported`] (e.g. the angle about an axis, whose sum
    /// over a cycle is 2π × its winding number).
    #[serde(skip)]
    pub transport: Option<fn(Vec3, Vec3) -> f64>,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            salience: 2000.0,
            tips: 0,
            parts: false,
            smoothing: false,
            slices: 8,
            chord: 1.0,
            dense: true,
            node_fraction: 0.25,
            merge_junctions: 0.2,
            reembed: true,
            retrace: false,
            check_every: 0,
            transport: None,
        }
    }
}

/// A skeleton node.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Node {
    /// Position.
    pub p: [f64; 3],
    /// Radius: Eq. 5.6's inscribed-ball estimate capped at `MSP/2π`, which
    /// is always `MSP/2π` ([`branches::ball_radius`]): the radius of a round
    /// section of the node's slice perimeter, an overestimate of the
    /// thickness on flat parts.
    pub r: f64,
    /// The MSP of the node's surface vertex.
    pub msp: f64,
    /// The surface vertices mapped to this node.
    #[serde(skip)]
    pub vertices: Vec<u32>,
    /// The surface vertex this node came from.
    #[serde(skip)]
    pub origin: u32,
}

/// The curve skeleton.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Skeleton {
    pub nodes: Vec<Node>,
    pub edges: Vec<[u32; 2]>,
    /// For each surface vertex, its node.
    pub vertex_to_node: Vec<u32>,
    /// Junction–junction and junction–tip chains of node ids.
    pub branches: Vec<Vec<u32>>,
    #[serde(skip)]
    pub stats: edge_swap::Stats,
    /// Wall-clock seconds per phase.
    #[serde(skip)]
    pub phases: Phases,
    /// With [`Params::transport`]: the carried cochain on each edge `[i, j]`, i → j.
    #[serde(skip)]
    pub transported: Vec<f64>,
}

impl Skeleton {
    /// Each node's number of edges (1: a tip, 3 or more: a junction).
    pub fn degrees(&self) -> Vec<usize> {
        let mut deg = vec![0; self.nodes.len()];
        for e in &self.edges {
            deg[e[0] as usize] += 1;
            deg[e[1] as usize] += 1;
        }
        deg
    }

    /// Each node's branch, an index into [`Skeleton::branches`], or -1 for a
    /// junction (a node of degree 3 or more, which ends several branches) and
    /// for a node on no branch. With [`Skeleton::vertex_to_node`] this gives
    /// the surface region of every branch.
    pub fn node_branches(&self) -> Vec<i32> {
        let deg = self.degrees();
        let mut out = vec![-1; self.nodes.len()];
        for (i, b) in self.branches.iter().enumerate() {
            for &x in b {
                if deg[x as usize] <= 2 {
                    out[x as usize] = i as i32;
                }
            }
        }
        out
    }

    /// The number of tips (nodes of degree 1).
    pub fn tip_count(&self) -> usize {
        self.degrees().iter().filter(|&&d| d == 1).count()
    }

    /// The connected pieces of the graph (one per connected input component).
    pub fn components(&self) -> usize {
        let mut parent: Vec<u32> = (0..self.nodes.len() as u32).collect();
        fn root(p: &mut [u32], mut x: u32) -> u32 {
            while p[x as usize] != x {
                p[x as usize] = p[p[x as usize] as usize];
                x = p[x as usize];
            }
            x
        }
        let mut pieces = self.nodes.len();
        for &[a, b] in &self.edges {
            let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
            if ra != rb {
                parent[ra as usize] = rb;
                pieces -= 1;
            }
        }
        pieces
    }

    /// Independent cycles of the graph, `E − V + components` (the genus
    /// summed over the input's components).
    pub fn cycle_rank(&self) -> i64 {
        self.edges.len() as i64 - self.nodes.len() as i64 + self.components() as i64
    }
}

/// Wall-clock seconds spent in each phase of [`skeletonize`] (for `--json`
/// summaries and benchmarks).
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct Phases {
    /// The MSP with slice centroids and c_dev (the shrinking), and before it
    /// the components' cocycle words and complexes.
    pub msp: f64,
    /// The complex and the edge-swap degeneration.
    pub degenerate: f64,
    /// Branch removal (Eq. 5.6).
    pub prune: f64,
    /// Cycle and branch re-embedding and dense nodes.
    pub embed: f64,
    /// The surface-vertex → node map and the output.
    pub map: f64,
}

/// Progress callback: fraction in [0, 1]; `false` cancels.
pub type Progress<'a> = &'a (dyn Fn(f32) -> bool + Sync);

/// A connected component of the input, in local vertex numbers.
struct Part {
    /// Local → input vertex.
    global: Vec<u32>,
    /// The component in local numbers.
    sub: Mesh,
    cc: cocycle::Cocycles,
    /// The component's complex with its cocycle words; positions are set
    /// once the shrunk positions are known.
    cx: complex::Complex,
}

/// What the degeneration of every component leaves, in input vertex numbers.
struct Degenerated {
    /// The shrunk positions as the swaps left them (moved by smoothing).
    final_pos: Vec<Vec3>,
    edges: Vec<(u32, u32)>,
    stats: edge_swap::Stats,
    /// [`Params::transport`]'s cochain on each edge, keyed a < b, a → b.
    cochain: rustc_hash::FxHashMap<u64, f64>,
    /// The GF(2) word of each graph edge and of each surface edge, in the
    /// basis the cuts left (for `retrace::reembed_cycles`).
    edge_word: rustc_hash::FxHashMap<u64, u64>,
    surface_word: rustc_hash::FxHashMap<u64, u64>,
}

/// Degenerates each component's shrunk complex by the guarded swaps; the
/// inputs are the shrunk positions, `c_dev` and MSP per input vertex.
fn degenerate_parts(
    parts: Vec<Part>,
    (shrunk, dev, mspv): (&[Vec3], &[f64], &[f64]),
    params: &Params,
    pruning: bool,
    progress: Option<Progress>,
) -> Result<Degenerated, SkeletonError> {
    let mut final_pos = shrunk.to_vec();
    let mut edges: Vec<(u32, u32)> = Vec::new();
    let mut stats = edge_swap::Stats::default();
    let mut cochain: rustc_hash::FxHashMap<u64, f64> = Default::default();
    let mut edge_word: rustc_hash::FxHashMap<u64, u64> = Default::default();
    let mut surface_word: rustc_hash::FxHashMap<u64, u64> = Default::default();
    let total_v = shrunk.len().max(1) as f32;
    let mut done_v = 0usize;
    for Part {
        global,
        sub,
        cc,
        mut cx,
    } in parts
    {
        if cc.genus > 32 {
            return Err(SkeletonError::Input(format!(
                "genus {} is above the supported 32",
                cc.genus
            )));
        }
        cx.pos = global.iter().map(|&v| shrunk[v as usize]).collect();
        // The surface edges' words, for `retrace::reembed_cycles` (which
        // runs only with re-embedding and branch removal on).
        let cycles_too = params.reembed && pruning;
        let initial_words = if cycles_too {
            cc.words.clone()
        } else {
            Default::default()
        };
        if let Some(f) = params.transport {
            let ch = cx
                .edges()
                .into_iter()
                .map(|(a, b)| {
                    (
                        complex::key(a, b),
                        f(sub.positions[a as usize], sub.positions[b as usize]),
                    )
                })
                .collect();
            cx.cochain = Some(ch);
        }
        let ldev: Vec<f64> = global.iter().map(|&v| dev[v as usize]).collect();
        let lrad: Vec<f64> = global
            .iter()
            .map(|&v| mspv[v as usize] / std::f64::consts::TAU)
            .collect();
        let inputs = edge_swap::Inputs {
            dev: &ldev,
            radius: &lrad,
            chord: params.chord,
            smoothing: params.smoothing,
            check_every: params.check_every,
        };
        let mut d = edge_swap::Degenerator::new(cx, cc.genus, cc.solid_mask, inputs);
        let n_local = global.len();
        let base = done_v;
        let mut tick = |steps: usize| {
            progress.is_none_or(|cb| {
                let f = (base as f32 + (steps as f32 / 8.0).min(n_local as f32)) / total_v;
                cb(MSP_SHARE + (1.0 - MSP_SHARE) * f.min(1.0))
            })
        };
        d.run(200 * n_local + 1000, &mut tick)?;
        done_v += n_local;
        // ... in the basis the cuts left.
        for (&k, &w) in &initial_words {
            let (a, b) = complex::unkey(k);
            let w = edge_swap::apply_cuts(w, &d.cut_masks);
            surface_word.insert(complex::key(global[a as usize], global[b as usize]), w);
        }
        for (i, &g) in global.iter().enumerate() {
            final_pos[g as usize] = d.c.pos[i];
        }
        for (a, b) in d.c.edges() {
            edges.push((global[a as usize], global[b as usize]));
            if cycles_too {
                edge_word.insert(
                    complex::key(global[a as usize], global[b as usize]),
                    d.c.word(a, b),
                );
            }
            cochain.insert(complex::key(global[a as usize], global[b as usize]), {
                let v = d.c.cochain_at(a, b);
                if global[a as usize] < global[b as usize] {
                    v
                } else {
                    -v
                }
            });
        }
        stats += d.stats;
    }
    Ok(Degenerated {
        final_pos,
        edges,
        stats,
        cochain,
        edge_word,
        surface_word,
    })
}

/// Progress: the MSP's share of the work, the degeneration the rest.
const MSP_SHARE: f32 = 0.35;

/// The connected components with their cocycle words.
///
/// A component's vertices are numbered in the order its faces first use
/// them. Its cocycles and its complex are built side by side.
fn components(mesh: &Mesh, topo: &Topology) -> Vec<Part> {
    let mut comp_faces: Vec<Vec<[u32; 3]>> = vec![Vec::new(); topo.n_components];
    for (f, t) in mesh.triangles.iter().enumerate() {
        comp_faces[topo.face_component[f] as usize].push(*t);
    }
    let mut local = vec![u32::MAX; mesh.n_vertices()];
    comp_faces
        .iter()
        .map(|faces| {
            // Local indices, by first use.
            let mut global = Vec::new();
            for t in faces {
                for &v in t {
                    if local[v as usize] == u32::MAX {
                        local[v as usize] = global.len() as u32;
                        global.push(v);
                    }
                }
            }
            let tris: Vec<[u32; 3]> = faces.iter().map(|t| t.map(|v| local[v as usize])).collect();
            let sub = Mesh {
                positions: global.iter().map(|&v| mesh.positions[v as usize]).collect(),
                face_origin: (0..tris.len() as u32).collect(),
                triangles: tris,
            };
            let (cc, mut cx) = rayon::join(
                || cocycle::compute(&sub, &Topology::new(&sub)),
                || complex::Complex::new(vec![Vec3::ZERO; global.len()], &sub.triangles),
            );
            cx.set_words(&cc.words);
            Part {
                global,
                sub,
                cc,
                cx,
            }
        })
        .collect()
}

/// The skeleton of a closed, manifold, orientable mesh (faces flipped
/// against their neighbours are turned first).
pub fn skeletonize(
    mesh: &Mesh,
    topo: &Topology,
    params: &Params,
    progress: Option<Progress>,
) -> Result<Skeleton, SkeletonError> {
    topo.require_closed_manifold()?;
    // Faces flipped against their neighbours are turned first; a one-sided
    // surface stays refused (it bounds no solid).
    let fixed = crate::mesh::orient::if_inconsistent(mesh, topo);
    let (mesh, topo) = fixed.as_ref().map_or((mesh, topo), |(m, t)| (m, t));
    if !topo.inconsistent_edges.is_empty() {
        return Err(SkeletonError::Input(format!(
            "{} orientation-inconsistent edges and no consistent orientation (a one-sided \
             surface bounds no solid)",
            topo.inconsistent_edges.len()
        )));
    }
    if mesh.n_vertices() >= 1 << 31 {
        return Err(SkeletonError::Input(format!(
            "{} vertices: the skeleton takes at most 2³¹ − 1",
            mesh.n_vertices()
        )));
    }
    if !(params.chord.is_finite() && params.chord >= 0.0) {
        return Err(SkeletonError::Input(format!(
            "chord ratio {} must be finite and ≥ 0",
            params.chord
        )));
    }
    if !(params.node_fraction > 0.0 && params.node_fraction <= 1.0) {
        return Err(SkeletonError::Input(format!(
            "node fraction {} must be in (0, 1]",
            params.node_fraction
        )));
    }
    if !(params.merge_junctions.is_finite() && (0.0..=10.0).contains(&params.merge_junctions)) {
        return Err(SkeletonError::Input(format!(
            "junction merge ratio {} must be in [0, 10]",
            params.merge_junctions
        )));
    }
    if !(params.salience.is_finite() && params.salience >= 0.0) {
        return Err(SkeletonError::Input(format!(
            "salience {} must be finite and ≥ 0",
            params.salience
        )));
    }
    // Branch removal (and what follows it) runs unless both are off.
    let pruning = params.salience > 0.0 || params.tips > 0 || params.parts;
    let mut clock = std::time::Instant::now();
    let mut lap = || {
        let t = clock.elapsed().as_secs_f64();
        clock = std::time::Instant::now();
        t
    };
    let mut phases = Phases::default();
    // The cocycles and the complexes need only the surface. They are built
    // before the MSP, not beside it: on two threads beside the MSP's own
    // batches they made the pair ~10 ms slower on neptune's 30 k faces
    // (0.126 s against 0.116 s; their allocations and the MSP's compete).
    // Progress: the MSP is about a third of the work, the degeneration the rest.
    let msp_progress = |f: f32| progress.is_none_or(|cb| cb(MSP_SHARE * f));
    let parts = components(mesh, topo);
    let field = msp::compute(
        mesh,
        topo,
        &msp::Params {
            slices: params.slices,
            ..Default::default()
        },
        progress.map(|_| &msp_progress as msp::Progress),
    )
    .map_err(|e| match e {
        msp::MspError::Cancelled => SkeletonError::Cancelled,
        e => e.into(),
    })?;
    phases.msp = lap();
    let nv = mesh.n_vertices();
    let mspv: Vec<f64> = field.vertices.iter().map(|v| v.msp).collect();
    let dev: Vec<f64> = field.vertices.iter().map(|v| v.dev).collect();
    let shrunk: Vec<Vec3> = field.vertices.iter().map(|v| v.centroid).collect();
    // With `parts`, the segmentation runs on another thread beside the
    // degeneration (which is sequential); a failed degeneration stops it.
    let stop = std::sync::atomic::AtomicBool::new(false);
    let (degenerated, limbs) = std::thread::scope(|scope| {
        let limbs = params
            .parts
            .then(|| scope.spawn(|| limbs::limb_parts(mesh, topo, &mspv, &stop)));
        let inputs = (&shrunk[..], &dev[..], &mspv[..]);
        let mut r = degenerate_parts(parts, inputs, params, pruning, progress);
        if r.is_err() {
            stop.store(true, std::sync::atomic::Ordering::Relaxed);
        }
        // The segmentation may still run: the host's callback keeps being
        // asked (on this thread, every 20 ms); a cancel makes the result
        // `Cancelled` and stops the segmentation after the part it is
        // splitting (it checks between parts: up to 0.09 s on neptune's 30 k
        // faces, whose level 1 is one split of the whole mesh).
        if let (Some(h), Some(cb)) = (&limbs, progress) {
            while !h.is_finished() && !stop.load(std::sync::atomic::Ordering::Relaxed) {
                if !cb(1.0) {
                    stop.store(true, std::sync::atomic::Ordering::Relaxed);
                    r = Err(SkeletonError::Cancelled);
                }
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
        }
        (r, limbs.map(|h| h.join()))
    });
    let Degenerated {
        mut final_pos,
        edges,
        stats,
        mut cochain,
        edge_word,
        surface_word,
    } = degenerated?;
    let limbs = match limbs {
        None => None,
        Some(Ok(l)) => Some(l?),
        Some(Err(_)) => {
            return Err(SkeletonError::Internal(
                "the segmentation thread panicked".into(),
            ))
        }
    };
    phases.degenerate = lap();
    // Branch removal. Node positions stay fixed from here on, so the
    // inscribed-ball radii are computed once.
    let mut g = branches::Graph::new(nv, &edges);
    let area: f64 = crate::mesh::geometry::face_areas(mesh).iter().sum();
    let radius: Vec<f64> = (0..nv)
        .map(|v| branches::ball_radius(mspv[v], final_pos[v], mesh.positions[v]))
        .collect();
    let sal = branches::Salience {
        pos: &final_pos,
        radius: &radius,
        msp: &mspv,
        dev: &dev,
        scale: branches::reference_length(area).max(f64::MIN_POSITIVE),
    };
    let mut surface_adj: Vec<Vec<u32>> = vec![Vec::new(); nv];
    for &[a, b] in &topo.edges {
        surface_adj[a as usize].push(b);
        surface_adj[b as usize].push(a);
    }
    let surface = branches::SurfaceGraph {
        adj: &surface_adj,
        pos: &mesh.positions,
    };
    let cut = match (&limbs, params.tips) {
        (Some(l), _) => branches::Cut::Parts(l),
        (None, 0) => branches::Cut::Salience(params.salience),
        (None, k) => branches::Cut::Tips(k),
    };
    branches::prune(&mut g, &sal, cut, Some(surface));
    phases.prune = lap();
    // Edges the embedding adds (not carried through the swaps) get the test
    // cochain of the straight segment between their vertices' surface points.
    let transport_added = |cochain: &mut rustc_hash::FxHashMap<u64, f64>, added: &[(u32, u32)]| {
        if let Some(f) = params.transport {
            for &(a, b) in added {
                let (a, b) = (a.min(b), a.max(b));
                let v = f(mesh.positions[a as usize], mesh.positions[b as usize]);
                cochain.insert(complex::key(a, b), v);
            }
        }
    };
    if params.reembed && pruning {
        let word = |m: &rustc_hash::FxHashMap<u64, u64>, a: u32, b: u32| {
            m.get(&complex::key(a, b)).copied().unwrap_or(0)
        };
        let added = retrace::reembed_cycles(
            &mut g,
            &final_pos,
            &radius,
            &surface_adj,
            |a, b| word(&edge_word, a, b),
            |a, b| word(&surface_word, a, b),
        );
        transport_added(&mut cochain, &added);
    }
    if params.retrace && pruning {
        // Retracing a chain frees its old nodes, which may open the way for
        // a chain that was blocked: a few passes.
        for _ in 0..3 {
            if retrace::retrace_chains(&mut g, &final_pos, &radius, &surface_adj) == 0 {
                break;
            }
        }
    }
    if params.dense && pruning {
        let min_gap = 0.05 * crate::mesh::geometry::mean_edge_length(mesh, topo);
        dense::densify(
            &mut g,
            &mut final_pos,
            &radius,
            params.node_fraction,
            min_gap,
        );
    }
    if params.reembed && pruning {
        retrace::reembed(&mut g, &final_pos, &radius, &surface_adj, 2.0);
    }
    if params.merge_junctions > 0.0 && pruning {
        let added =
            branches::merge_close_junctions(&mut g, &final_pos, &radius, params.merge_junctions);
        transport_added(&mut cochain, &added);
    }
    phases.embed = lap();
    if params.retrace && pruning {
        retrace::smooth_chains(&g, &mut final_pos, &radius);
    }
    // Each node's surface region, grown from its own vertex over the
    // surface (connected by construction; a chain node takes the band around it).
    let map = mapping::grow_regions(&g.alive, &final_pos, &surface_adj);
    // Compact node ids.
    let mut id = vec![u32::MAX; nv];
    let mut nodes = Vec::new();
    for v in 0..nv {
        if g.alive[v] {
            id[v] = nodes.len() as u32;
            let p = final_pos[v];
            nodes.push(Node {
                p: p.to_array(),
                r: radius[v],
                msp: mspv[v],
                vertices: Vec::new(),
                origin: v as u32,
            });
        }
    }
    let vertex_to_node: Vec<u32> = map.iter().map(|&m| id[m as usize]).collect();
    for (v, &n) in vertex_to_node.iter().enumerate() {
        nodes[n as usize].vertices.push(v as u32);
    }
    let mut out_edges: Vec<[u32; 2]> = Vec::new();
    for v in 0..nv as u32 {
        for &w in &g.adj[v as usize] {
            if v < w {
                out_edges.push([id[v as usize], id[w as usize]]);
            }
        }
    }
    out_edges.sort_unstable();
    let transported = if params.transport.is_some() {
        let origin: Vec<u32> = nodes.iter().map(|n| n.origin).collect();
        out_edges
            .iter()
            .map(|&[i, j]| {
                let (a, b) = (origin[i as usize], origin[j as usize]);
                let v = cochain.get(&complex::key(a, b)).copied().unwrap_or(0.0);
                if a < b {
                    v
                } else {
                    -v
                }
            })
            .collect()
    } else {
        Vec::new()
    };
    let branches = branches::decompose(&g)
        .into_iter()
        .map(|c| c.into_iter().map(|v| id[v as usize]).collect())
        .collect();
    phases.map = lap();
    Ok(Skeleton {
        nodes,
        edges: out_edges,
        vertex_to_node,
        branches,
        stats,
        phases,
        transported,
    })
}
