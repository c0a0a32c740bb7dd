//! MSP — the Minimum Slice Perimeter (thesis Ch. 3, METHOD.md §1).
//!
//! For each vertex `p`, `k` planes through `p` that contain its normal cut the
//! surface; each cut is walked from `p` ([`slice`](mod@slice)) and the shortest closed
//! slice wins (Eq. 3.1). Per vertex we keep its perimeter (`msp`), the
//! winning plane normal, the slice's area centroid, whether it was open, and
//! the slice-deviation error `c_dev` (Eq. 3.2, a second pass). [`Params::refine`]
//! adds the refined MSP (Eq. 3.3–3.4, [`refine`]). [`gradient`] is Eq. 4.1.
//!
//! Every vertex is independent: rayon over vertices, results in vertex order,
//! so output bits do not depend on the thread count.

pub mod deviation;
pub mod frame;
pub mod gradient;
pub mod refine;
pub mod slice;
pub mod surface;

use crate::mesh::{geometry, Mesh, MeshError, Topology, Vec3};
use deviation::{Buffers, PassOne, SliceMeasure};
use rayon::prelude::*;
pub use refine::RefineSearch;
use slice::{walk_slice, NullSink, PolylineSink};
pub use surface::SliceSurface;

/// Parameters of [`compute`], with the thesis's defaults.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Params {
    /// Number of slice planes `k` per vertex (1..=64). Default 8: 4 show
    /// noise, ≥ 8 are stable (thesis §3.1).
    pub slices: usize,
    /// Face steps after which a walk gives up; `None` = 4·|F|.
    pub max_steps: Option<usize>,
    /// Also compute the refined MSP (Eq. 3.3–3.4); results then hold it.
    pub refine: bool,
    /// Refinement: at most this many iterations (default 5).
    pub refine_iters: usize,
    /// Refinement stops when the normal moves less than this (degrees, default 1).
    pub refine_tol_deg: f64,
    /// Refinement: candidates on the arc towards `n_avg` per iteration
    /// (default 4): the whole step and its halvings for
    /// [`RefineSearch::Backtrack`], evenly spaced for [`RefineSearch::Scan`].
    /// Measured for the scan on dilo (54 k faces) and neptune (30 k): 4
    /// samples reach a mean objective within 0.4 % of 8 samples' in 58 % of
    /// the time; 2 samples lose 2 %.
    pub refine_samples: usize,
    /// Refinement: how each iteration searches the arc (default
    /// [`RefineSearch::Backtrack`]).
    pub refine_search: RefineSearch,
    /// ε in the weights `1/(c_dev + ε)` of Eq. 3.4 (radians, default 0.01).
    pub epsilon: f64,
    /// Walk each winning slice a second time for its area centroid and its
    /// slice-deviation error `c_dev` (Eq. 3.2). Default true. Off, only the
    /// perimeter, plane normal and open flag are computed (centroid = the
    /// vertex, `dev` = 0) in about three quarters of the time — all the
    /// segmentation reads. The refinement needs it on.
    pub slice_stats: bool,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            slices: 8,
            max_steps: None,
            refine: false,
            refine_iters: 5,
            refine_tol_deg: 1.0,
            refine_samples: 4,
            refine_search: RefineSearch::Backtrack,
            epsilon: 0.01,
            slice_stats: true,
        }
    }
}

impl Params {
    pub fn validate(&self) -> Result<(), MspError> {
        let bad = |m: String| {
            Err(MspError::InvalidParams(format!(
                "invalid MSP parameters: {m}"
            )))
        };
        if !(1..=64).contains(&self.slices) {
            return bad(format!("slices must be in 1..=64, got {}", self.slices));
        }
        if self.max_steps == Some(0) {
            return bad("max_steps must be positive".into());
        }
        if self.refine_iters > 100 || !(1..=64).contains(&self.refine_samples) {
            return bad(format!(
                "refine_iters ≤ 100 and refine_samples in 1..=64 (got {}, {})",
                self.refine_iters, self.refine_samples
            ));
        }
        let ok = self.refine_tol_deg.is_finite()
            && self.refine_tol_deg >= 0.0
            && self.epsilon.is_finite()
            && self.epsilon > 0.0;
        if !ok {
            return bad("refine_tol_deg must be ≥ 0 and epsilon > 0 (finite)".into());
        }
        if self.refine && !self.slice_stats {
            return bad("the refinement needs slice_stats (c_dev of every vertex)".into());
        }
        Ok(())
    }
}

/// The MSP result of one vertex.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct VertexMsp {
    /// Minimum slice perimeter (or the refined slice's perimeter).
    pub msp: f64,
    /// Slice-deviation error `c_dev` of that slice (Eq. 3.2), radians in [0, π/2].
    pub dev: f64,
    /// Unit normal of the slice plane (sign arbitrary).
    pub normal: Vec3,
    /// Area centroid of the slice (world coordinates).
    pub centroid: Vec3,
    /// The slice reached the mesh boundary and was closed with a chord. Also
    /// set, with `msp = 0`, for a vertex no plane could slice (unreferenced).
    pub open: bool,
}

/// MSP of every vertex, in vertex order.
#[derive(Clone, Debug, PartialEq)]
pub struct MspField {
    pub vertices: Vec<VertexMsp>,
    pub refined: bool,
}

impl MspField {
    pub fn values(&self) -> Vec<f64> {
        self.vertices.iter().map(|v| v.msp).collect()
    }
}

#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum MspError {
    #[error(transparent)]
    Mesh(#[from] MeshError),
    #[error("{0}")]
    InvalidParams(String),
    #[error("cancelled")]
    Cancelled,
}

/// Progress callback: fraction done in [0, 1]; return `false` to cancel.
pub type Progress<'a> = &'a (dyn Fn(f32) -> bool + Sync);

/// Calls `run` on `0..n` in one go without `progress`, else on batches of
/// it, calling `progress` on this thread after each (from `base` to
/// `base + span`); `false` from it cancels.
fn in_batches(
    n: usize,
    progress: Option<Progress>,
    base: f32,
    span: f32,
    mut run: impl FnMut(std::ops::Range<usize>),
) -> Result<(), MspError> {
    let Some(cb) = progress else {
        run(0..n);
        return Ok(());
    };
    let batch = (n / 128).clamp(256, 16384);
    let mut start = 0;
    while start < n {
        let end = (start + batch).min(n);
        run(start..end);
        start = end;
        if !cb(base + span * (end as f32 / n.max(1) as f32)) {
            return Err(MspError::Cancelled);
        }
    }
    Ok(())
}

/// Runs `f` over `0..n` in parallel, in batches so that `progress` is called
/// on this thread between batches (from `base` to `base + span`).
pub(crate) fn batched<T: Send>(
    n: usize,
    progress: Option<Progress>,
    base: f32,
    span: f32,
    f: impl Fn(usize) -> T + Sync + Send,
) -> Result<Vec<T>, MspError> {
    let mut out = Vec::with_capacity(n);
    in_batches(n, progress, base, span, |r| {
        out.par_extend(r.into_par_iter().map(&f))
    })?;
    Ok(out)
}

/// Runs `f(state, i, &mut items[i])` over every item in parallel, batched as
/// [`batched`]; one `S::default()` per rayon split, carried from one index
/// to the next within a contiguous run of indices.
pub(crate) fn batched_in_place<T: Send, S: Default>(
    items: &mut [T],
    progress: Option<Progress>,
    base: f32,
    span: f32,
    f: impl Fn(&mut S, usize, &mut T) + Sync + Send,
) -> Result<(), MspError> {
    in_batches(items.len(), progress, base, span, |r| {
        let start = r.start;
        items[r]
            .par_iter_mut()
            .enumerate()
            .for_each_init(S::default, |s, (i, t)| f(s, start + i, t))
    })
}

/// The shortest slice at `p` over the `k` planes of its frame: (perimeter,
/// open, plane normal). Ties go to the lowest plane index.
///
/// Only the planes whose lower bound (length so far plus the straight way
/// back to `p`) lies within `gate` of the smallest one walk, each in one
/// burst up to that limit ([`slice::Walker::run_to`], its state in
/// registers), then the limit moves on. So the walks advance nearly in order
/// of their lower bound: a losing plane stops at about half the winner's
/// length, not at the winner's step count. Once a slice has closed, a plane
/// stops as soon as its bound exceeds it. The result equals walking the
/// planes one after another (see the test below).
fn best_plane(
    surf: &SliceSurface,
    (t1, t2): (Vec3, Vec3),
    p: usize,
    k: usize,
    max_steps: usize,
    gate: f64,
) -> Option<(f64, bool, Vec3)> {
    let mut walkers: [Option<slice::Walker>; 64] = [None; 64];
    let mut lb = [f64::INFINITY; 64];
    for i in 0..k {
        walkers[i] = slice::Walker::start(surf, p as u32, frame::plane_normal(t1, t2, i, k));
        if walkers[i].is_some() {
            lb[i] = 0.0;
        }
    }
    let mut best: Option<(f64, bool, Vec3)> = None;
    let mut best_i = usize::MAX;
    let mut bound = f64::INFINITY;
    let mut limit = gate;
    loop {
        let mut stepped = false;
        for i in 0..k {
            if lb[i] > limit || lb[i] > bound {
                continue;
            }
            let Some(w) = &mut walkers[i] else { continue };
            stepped = true;
            // Walk this plane up to the limit in one go.
            match w.run_to(surf, bound, limit, max_steps, &mut NullSink) {
                slice::Step::Continue(b) => lb[i] = b,
                slice::Step::Done(o) => {
                    if o.perimeter < bound || (o.perimeter == bound && i < best_i) {
                        best = Some((o.perimeter, o.open, w.normal()));
                        best_i = i;
                        bound = o.perimeter;
                    }
                    lb[i] = f64::INFINITY;
                }
                slice::Step::Failed => lb[i] = f64::INFINITY,
            }
        }
        if !stepped {
            let m = lb[..k].iter().copied().fold(f64::INFINITY, f64::min);
            if m > bound || m == f64::INFINITY {
                return best;
            }
            limit = m + gate;
        }
    }
}

/// The same minimum, one plane after another (the reference for tests).
#[cfg(test)]
fn best_plane_sequential(
    surf: &SliceSurface,
    (t1, t2): (Vec3, Vec3),
    p: usize,
    k: usize,
    max_steps: usize,
) -> Option<(f64, bool, Vec3)> {
    let mut best: Option<(f64, bool, Vec3)> = None;
    for i in 0..k {
        let n = frame::plane_normal(t1, t2, i, k);
        let bound = best.map_or(f64::INFINITY, |b| b.0);
        if let Some(o) = walk_slice(surf, p as u32, n, bound, max_steps, &mut NullSink) {
            if o.perimeter < bound {
                best = Some((o.perimeter, o.open, n));
            }
        }
    }
    best
}

/// Computes the MSP field. The mesh must be manifold (boundaries are fine:
/// open slices are flagged). Faces flipped against their neighbours are
/// turned first ([`orient::if_inconsistent`](crate::mesh::orient::if_inconsistent)):
/// the vertex normals, whose lines the planes contain, sum face normals.
pub fn compute(
    mesh: &Mesh,
    topo: &Topology,
    params: &Params,
    progress: Option<Progress>,
) -> Result<MspField, MspError> {
    params.validate()?;
    topo.require_manifold()?;
    let fixed = crate::mesh::orient::if_inconsistent(mesh, topo);
    let (mesh, topo) = fixed.as_ref().map_or((mesh, topo), |(m, t)| (m, t));
    run(mesh, topo, &SliceSurface::new(mesh, topo), params, progress)
}

/// [`compute`] on a prepared walking structure (any numbering), with the
/// mesh taken as it is (no orientation repair: `surf` was built from it).
pub fn compute_on(
    mesh: &Mesh,
    topo: &Topology,
    surf: &SliceSurface,
    params: &Params,
    progress: Option<Progress>,
) -> Result<MspField, MspError> {
    params.validate()?;
    topo.require_manifold()?;
    run(mesh, topo, surf, params, progress)
}

/// The three passes, on validated input.
fn run(
    mesh: &Mesh,
    topo: &Topology,
    surf: &SliceSurface,
    params: &Params,
    progress: Option<Progress>,
) -> Result<MspField, MspError> {
    let normals = geometry::vertex_normals_area(mesh, topo);
    let max_steps = params.max_steps.unwrap_or(4 * mesh.n_faces()).max(1);
    let diag = geometry::bbox_diagonal(mesh);
    let tiny_area2 = 2e-12 * diag * diag;
    let nv = mesh.n_vertices();
    let (s1, s2) = if params.refine {
        (0.3, 0.1)
    } else {
        (0.75, 0.25)
    };
    // Planes within this much of the smallest lower bound walk (in bursts).
    // Cachegrind on the 29 k armadillo: 16 mean edge lengths take 3.7 % fewer
    // instructions and 12 % fewer mispredicted branches than 4 (8: -3.0 %,
    // 32: -2.2 %); the extra steps past the winner stay small.
    let gate = 16.0 * geometry::mean_edge_length(mesh, topo);
    // Everything below runs in walk order (index w = walk id of a vertex).
    let input = |w: usize| surf.input_vertex(w as u32) as usize;

    // Pass 1: the minimum over the k planes. Frames come from the input mesh.
    // One result per vertex from here on, filled in place by the later
    // passes: a vertex no plane slices keeps msp 0, open, a zero normal and
    // its own position as centroid.
    let mut field = batched(nv, progress, 0.0, s1, |w| {
        let v = input(w);
        let best = frame::tangent_frame(mesh, topo, normals[v], v)
            .and_then(|(_, t1, t2)| best_plane(surf, (t1, t2), w, params.slices, max_steps, gate));
        let (msp, open, normal) = best.unwrap_or((0.0, true, Vec3::ZERO));
        VertexMsp {
            msp,
            dev: 0.0,
            normal,
            centroid: surf.pos[w],
            open,
        }
    })?;
    drop(normals);
    // A sliced vertex has a unit plane normal.
    let sliced = |v: &VertexMsp| v.normal != Vec3::ZERO;
    let slice_normals: Vec<Vec3> = field.iter().map(|v| v.normal).collect();

    // Pass 2: walk each winner again for its centroid and c_dev (Eq. 3.2):
    // record the walk, then measure the recorded segments.
    if params.slice_stats {
        batched_in_place(&mut field, progress, s1, s2, |buf: &mut Buffers, w, v| {
            if !sliced(v) {
                return;
            }
            let mut meas = SliceMeasure::new(
                v.normal,
                PassOne {
                    normals: &slice_normals,
                    dev: None,
                    epsilon: params.epsilon,
                },
            );
            buf.rec.clear();
            walk_slice(
                surf,
                w as u32,
                v.normal,
                f64::INFINITY,
                max_steps,
                &mut buf.rec,
            );
            meas.measure(&buf.rec, &mut buf.scratch);
            v.dev = meas.deviation();
            v.centroid = surf.pos[w] + meas.centroid(tiny_area2);
        })?;
    }
    if params.refine {
        // Pass 3: refinement (Eq. 3.3–3.4), from the unrefined slice normals
        // and deviations of the neighbours.
        let dev: Vec<f64> = field.iter().map(|v| v.dev).collect();
        let ctx = refine::RefineCtx {
            surf,
            normals: &slice_normals,
            dev: &dev,
            r_m: diag / 2.0,
            tiny_area2,
            max_steps,
        };
        let span = 1.0 - s1 - s2;
        batched_in_place(&mut field, progress, s1 + s2, span, |buf, w, v| {
            if sliced(v) {
                *v = ctx.refine(w as u32, v, params, buf);
            }
        })?;
    }
    drop(slice_normals);
    // Walk order → input order, in place: walk position w holds input
    // vertex `input(w)`.
    let mut placed = vec![false; nv];
    for start in 0..nv {
        if placed[start] {
            continue;
        }
        // Follow the cycle start → input(start) → …, carrying one value.
        let mut carry = field[start];
        let mut at = input(start);
        while at != start {
            std::mem::swap(&mut carry, &mut field[at]);
            placed[at] = true;
            at = input(at);
        }
        field[start] = carry;
        placed[start] = true;
    }
    let vertices = field;
    Ok(MspField {
        vertices,
        refined: params.refine,
    })
}

/// The slice of the plane through vertex `p` with normal `n`, as polylines in
/// world coordinates (one per loop; an open slice ends with its chord), for
/// display and tests. `None` when the walk fails.
pub fn slice_polyline(
    mesh: &Mesh,
    topo: &Topology,
    p: usize,
    n: Vec3,
) -> Option<(Vec<Vec<Vec3>>, slice::SliceOutcome)> {
    if p >= mesh.n_vertices() || !n.is_finite() || n == Vec3::ZERO {
        return None;
    }
    // Scaled to its largest component first: the length of a huge normal
    // (1e300, 1e300, 0) overflows.
    let n = (n / n.abs().max_element()).normalize();
    let surf = SliceSurface::identity(mesh, topo);
    let mut sink = PolylineSink::new(mesh.positions[p]);
    let out = walk_slice(
        &surf,
        p as u32,
        n,
        f64::INFINITY,
        4 * mesh.n_faces(),
        &mut sink,
    )?;
    Some((sink.loops, out))
}

/// Collects the edges each slice segment runs between, to find its faces.
struct EdgeSink(Vec<[u32; 4]>);
impl slice::SliceSink for EdgeSink {
    fn segment(&mut self, s0: &slice::Sample, s1: &slice::Sample, _: f64, _: f64) {
        self.0.push([s0.a, s0.b, s1.a, s1.b]);
    }
}

/// The minimum slice at vertex `p` over the `k` planes of its frame (the
/// planes [`compute`] tries) and the faces it crosses, in walk order, each
/// once: (perimeter, open, faces). A closed slice of a genus-0 surface
/// separates it, so cutting along these faces splits the surface there.
/// `surf` = [`SliceSurface::identity`] of the mesh (built once by the caller);
/// `gate` as in [`compute`] (16 mean edge lengths): it changes only the cost.
/// `None` for an unreferenced vertex or when no plane slices.
pub fn min_slice_faces(
    mesh: &Mesh,
    topo: &Topology,
    surf: &SliceSurface,
    p: usize,
    k: usize,
    gate: f64,
) -> Option<(f64, bool, Vec<u32>)> {
    if p >= mesh.n_vertices() || !(1..=64).contains(&k) {
        return None;
    }
    let normal = geometry::vertex_normal_area(mesh, topo, p);
    let (_, t1, t2) = frame::tangent_frame(mesh, topo, normal, p)?;
    let max_steps = 4 * mesh.n_faces();
    let (per, open, n) = best_plane(surf, (t1, t2), p, k, max_steps, gate)?;
    let mut sink = EdgeSink(Vec::new());
    walk_slice(surf, p as u32, n, f64::INFINITY, max_steps, &mut sink)?;
    let mut faces: Vec<u32> = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for seg in &sink.0 {
        // The face holding both ends' edges (or vertices).
        let f = topo
            .vertex_faces(seg[2] as usize)
            .iter()
            .copied()
            .find(|&f| {
                let t = mesh.triangles[f as usize];
                seg.iter().all(|v| t.contains(v))
            });
        if let Some(f) = f {
            if seen.insert(f) {
                faces.push(f);
            }
        }
    }
    Some((per, open, faces))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn best_first_equals_sequential_bit_for_bit() {
        // A bumpy torus: many near-ties between planes.
        let mut m = shapes::torus(3.0, 1.0, 40, 20);
        for (i, p) in m.positions.iter_mut().enumerate() {
            *p *= 1.0 + 0.05 * ((i as f64 * 1.7).sin() * (i as f64 * 0.37).cos());
        }
        let topo = Topology::new(&m);
        let surf = SliceSurface::identity(&m, &topo);
        let normals = geometry::vertex_normals_area(&m, &topo);
        for k in [1, 3, 8, 16] {
            for p in 0..m.n_vertices() {
                let (_, t1, t2) = frame::tangent_frame(&m, &topo, normals[p], p).unwrap();
                let a = best_plane(&surf, (t1, t2), p, k, 100_000, 0.3);
                let b = best_plane_sequential(&surf, (t1, t2), p, k, 100_000);
                assert_eq!(a, b, "vertex {p}, k = {k}");
            }
        }
    }

    #[test]
    fn the_minimum_slice_faces_form_a_separating_ring() {
        let (r, h) = (1.0, 6.0);
        let m = shapes::cylinder(r, h, 40, 30);
        let topo = Topology::new(&m);
        let surf = SliceSurface::identity(&m, &topo);
        // Vertices away from the caps: the slice is the ring around the axis.
        for v in (0..m.n_vertices())
            .filter(|&v| m.positions[v].z.abs() < 1.0)
            .step_by(37)
        {
            let (per, open, faces) = min_slice_faces(&m, &topo, &surf, v, 8, 1.0).unwrap();
            assert!(!open);
            let ring = 2.0 * std::f64::consts::PI * r;
            assert!(
                (per - ring).abs() < 0.02 * ring,
                "vertex {v}: {per} vs {ring}"
            );
            let mut cut = vec![false; m.n_faces()];
            for &f in &faces {
                assert!(!cut[f as usize], "face {f} listed twice");
                cut[f as usize] = true;
                let [a, b, c] = m.corners(f as usize);
                let z = (a.z + b.z + c.z) / 3.0;
                assert!(
                    (z - m.positions[v].z).abs() < 0.5,
                    "face {f} far from the ring"
                );
            }
            // The faces outside the ring fall into exactly two components.
            let outside: Vec<bool> = cut.iter().map(|&c| !c).collect();
            let (_, n) = crate::segment::regions::components(&topo, &outside);
            assert_eq!(n, 2, "vertex {v}");
        }
        // The gate changes only the cost.
        let v = (0..m.n_vertices())
            .find(|&v| m.positions[v].z.abs() < 1.0)
            .unwrap();
        assert_eq!(
            min_slice_faces(&m, &topo, &surf, v, 8, 0.05),
            min_slice_faces(&m, &topo, &surf, v, 8, f64::INFINITY)
        );
    }

    /// `walk_slice` with [`slice::Walker::step`] only: no plain-step fast path.
    fn walk_stepwise<S: slice::SliceSink>(
        surf: &SliceSurface,
        p: u32,
        n: Vec3,
        bound: f64,
        sink: &mut S,
    ) -> Option<slice::SliceOutcome> {
        let mut w = slice::Walker::start(surf, p, n)?;
        loop {
            match w.step(surf, bound, 1_000_000, sink) {
                slice::Step::Continue(_) => {}
                slice::Step::Done(o) => return Some(o),
                slice::Step::Failed => return None,
            }
        }
    }

    /// A bumpy torus, closed and with bands of faces removed (open slices).
    pub(super) fn bumpy_tori() -> (Mesh, Mesh) {
        let mut m = shapes::torus(3.0, 1.0, 30, 16);
        for (i, p) in m.positions.iter_mut().enumerate() {
            *p *= 1.0 + 0.05 * ((i as f64 * 1.3).sin());
        }
        let kept: Vec<[u32; 3]> = (m.triangles.iter().enumerate())
            .filter(|(f, _)| f % 97 > 4)
            .map(|(_, t)| *t)
            .collect();
        let (open, _) = Mesh::from_triangles(m.positions.clone(), &kept).unwrap();
        (m, open)
    }

    #[test]
    fn plain_step_fast_path_changes_no_bit() {
        let (m, open) = bumpy_tori();
        for mesh in [&m, &open] {
            let topo = Topology::new(mesh);
            let surf = SliceSurface::new(mesh, &topo);
            let normals = geometry::vertex_normals_area(mesh, &topo);
            let mut n_open = 0;
            for w in 0..mesh.n_vertices() {
                let v = surf.input_vertex(w as u32) as usize;
                let Some((_, t1, t2)) = frame::tangent_frame(mesh, &topo, normals[v], v) else {
                    continue;
                };
                for i in 0..4 {
                    let n = frame::plane_normal(t1, t2, i, 4);
                    for bound in [f64::INFINITY, 4.0] {
                        let (mut a, mut b) =
                            (PolylineSink::new(Vec3::ZERO), PolylineSink::new(Vec3::ZERO));
                        let oa = walk_slice(&surf, w as u32, n, bound, 1_000_000, &mut a);
                        let ob = walk_stepwise(&surf, w as u32, n, bound, &mut b);
                        assert_eq!(oa, ob, "vertex {w}, plane {i}, bound {bound}");
                        assert_eq!(a.loops, b.loops);
                        // Segment roots taken four at a time: the same outcome.
                        let on = walk_slice(&surf, w as u32, n, bound, 1_000_000, &mut NullSink);
                        assert_eq!(on, ob, "NullSink: vertex {w}, plane {i}, bound {bound}");
                        n_open += usize::from(oa.is_some_and(|o| o.open));
                        let pass = || PassOne {
                            normals: &normals,
                            dev: None,
                            epsilon: 0.01,
                        };
                        let (mut ma, mut mb) =
                            (SliceMeasure::new(n, pass()), SliceMeasure::new(n, pass()));
                        walk_slice(&surf, w as u32, n, bound, 1_000_000, &mut ma);
                        walk_stepwise(&surf, w as u32, n, bound, &mut mb);
                        // A cut walk may have fed its sink up to three more
                        // segments (bounds are tested every fourth step);
                        // only a completed walk's measures are used.
                        if oa.is_some() {
                            assert_eq!(ma.deviation().to_bits(), mb.deviation().to_bits());
                            assert_eq!(ma.centroid(1e-12), mb.centroid(1e-12));
                        }
                    }
                }
            }
            assert_eq!(
                n_open > 0,
                !std::ptr::eq(mesh, &m),
                "open slices only on the open mesh"
            );
        }
    }

    #[test]
    fn batch_measure_equals_replay_bit_for_bit() {
        // Pass 2 and refinement sinks (with and without the Eq. 3.4 weights).
        let (m, open) = bumpy_tori();
        for mesh in [&m, &open] {
            let topo = Topology::new(mesh);
            let surf = SliceSurface::new(mesh, &topo);
            let normals = geometry::vertex_normals_area(mesh, &topo);
            let dev: Vec<f64> = (0..mesh.n_vertices())
                .map(|i| 0.1 + 0.01 * (i % 7) as f64)
                .collect();
            let mut buf = Buffers::default();
            for w in 0..mesh.n_vertices() {
                let v = surf.input_vertex(w as u32) as usize;
                let Some((_, t1, t2)) = frame::tangent_frame(mesh, &topo, normals[v], v) else {
                    continue;
                };
                for i in 0..3 {
                    let n = frame::plane_normal(t1, t2, i, 3);
                    buf.rec.clear();
                    if walk_slice(&surf, w as u32, n, f64::INFINITY, 1_000_000, &mut buf.rec)
                        .is_none()
                    {
                        continue;
                    }
                    for d in [None, Some(dev.as_slice())] {
                        let pass = || PassOne {
                            normals: &normals,
                            dev: d,
                            epsilon: 0.01,
                        };
                        let (mut a, mut b) =
                            (SliceMeasure::new(n, pass()), SliceMeasure::new(n, pass()));
                        buf.rec.replay(&mut a);
                        b.measure(&buf.rec, &mut buf.scratch);
                        assert_eq!(a.deviation().to_bits(), b.deviation().to_bits());
                        assert_eq!(a.centroid(1e-12), b.centroid(1e-12));
                        assert_eq!(a.n_avg, b.n_avg);
                        assert_eq!(a.length.to_bits(), b.length.to_bits());
                    }
                }
            }
        }
    }

    #[test]
    fn perimeters_only_are_the_same_perimeters() {
        let m = shapes::torus(3.0, 1.0, 30, 16);
        let topo = Topology::new(&m);
        let full = compute(&m, &topo, &Params::default(), None).unwrap();
        let lean = Params {
            slice_stats: false,
            ..Default::default()
        };
        let part = compute(&m, &topo, &lean, None).unwrap();
        for (v, (a, b)) in full.vertices.iter().zip(&part.vertices).enumerate() {
            assert_eq!((a.msp, a.normal, a.open), (b.msp, b.normal, b.open));
            assert_eq!((b.dev, b.centroid), (0.0, m.positions[v]));
        }
        let bad = Params {
            refine: true,
            ..lean
        };
        assert!(matches!(
            compute(&m, &topo, &bad, None),
            Err(MspError::InvalidParams(_))
        ));
    }

    #[test]
    fn morton_renumbering_changes_no_bit() {
        let mut m = shapes::torus(3.0, 1.0, 30, 16);
        for (i, p) in m.positions.iter_mut().enumerate() {
            *p *= 1.0 + 0.05 * ((i as f64 * 1.3).sin());
        }
        let topo = Topology::new(&m);
        for refine in [false, true] {
            let params = Params {
                refine,
                ..Default::default()
            };
            let a =
                compute_on(&m, &topo, &SliceSurface::identity(&m, &topo), &params, None).unwrap();
            let b = compute_on(&m, &topo, &SliceSurface::new(&m, &topo), &params, None).unwrap();
            assert_eq!(a, b);
        }
    }
}
