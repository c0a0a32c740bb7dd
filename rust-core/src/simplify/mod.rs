//! User-controllable simplification (thesis Ch. 6, METHOD.md §4).
//!
//! 1. [`build`]: Garland–Heckbert QEM edge collapse run to exhaustion once,
//!    recorded as a progressive-mesh [`Sequence`] (the expensive step); then
//!    [`Sequence::extract`] gives the mesh at any size in O(V + F).
//! 2. Weighting a region `R` by `ω` so the simplified mesh keeps ≈ `ω·n` of
//!    its vertices where it kept `n`: [`uniform`] re-runs the simplification
//!    under the schedule of Eq. 6.1–6.2 — rescaled to be exact for a known
//!    target ([`Schedule::Exact`]) or as printed, serving every resolution
//!    ([`Schedule::AllResolutions`]); [`nonuniform`] does the same with a
//!    per-vertex weight through the vertex hierarchy (Eq. 6.3);
//!    [`kho_garland`] is the quadric-scaling baseline hosts use today.
//! 3. [`refine::ActiveCut`]: local refinement by vertex splits (§6.5, Eq. 6.4).
//!
//! Two metrics ([`Metric`]): plain QEM on positions, and the attribute-aware
//! quadric of Garland & Heckbert 1998 over position + per-vertex attributes
//! (UVs), which shows the weighting is metric independent.

mod collapse;
pub mod progressive;
pub mod quadric;
pub mod refine;
pub mod weighting;

pub use progressive::{Extracted, Sequence};

use crate::mesh::{orient, Mesh, Topology};
use collapse::{Engine, Policy, Settings};
use quadric::Quadric;

/// Progress callback: fraction done in [0, 1]; return `false` to cancel.
pub type Progress<'a> = &'a (dyn Fn(f32) -> bool + Sync);

#[derive(Debug, thiserror::Error)]
pub enum SimplifyError {
    #[error("cannot simplify: {0}")]
    NotManifold(String),
    #[error("invalid simplification parameters: {0}")]
    Params(String),
    #[error("cancelled")]
    Cancelled,
}

/// The error metric.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Metric {
    /// Garland & Heckbert 1997: squared distance to the face planes.
    Qem,
    /// Garland & Heckbert 1998: squared distance in position + attribute space.
    Attr,
}

/// Parameters, with documented defaults.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Params {
    /// Error metric (default [`Metric::Qem`]).
    pub metric: Metric,
    /// Weight of the boundary-constraint planes relative to the face planes
    /// (default 100).
    pub boundary_weight: f64,
    /// Never move or remove boundary vertices (default false).
    pub preserve_boundary: bool,
    /// Attribute scale for [`Metric::Attr`]: one attribute unit counts as this
    /// fraction of the bounding-box diagonal (default 0.1).
    pub attr_scale: f64,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            metric: Metric::Qem,
            boundary_weight: 100.0,
            preserve_boundary: false,
            attr_scale: 0.1,
        }
    }
}

/// The mesh data a run reads: the mesh, its topology, and for
/// [`Metric::Attr`] `dim` attributes per vertex.
#[derive(Clone, Copy)]
pub struct Input<'a> {
    pub mesh: &'a Mesh,
    pub topo: &'a Topology,
    pub attributes: Option<(&'a [f64], usize)>,
}

impl<'a> Input<'a> {
    pub fn new(mesh: &'a Mesh, topo: &'a Topology) -> Self {
        Input {
            mesh,
            topo,
            attributes: None,
        }
    }

    pub fn with_attributes(mut self, values: &'a [f64], dim: usize) -> Self {
        self.attributes = Some((values, dim));
        self
    }
}

fn check(input: &Input, params: &Params) -> Result<(), SimplifyError> {
    let t = input.topo;
    // The same message (with the element ids) as the other algorithms'.
    t.require_manifold()
        .map_err(|e| SimplifyError::NotManifold(e.to_string()))?;
    if !t.inconsistent_edges.is_empty() {
        // What is left after `oriented`: no turning of faces mends it.
        return Err(SimplifyError::NotManifold(format!(
            "the surface is one-sided: no turning of faces mends its {} orientation-inconsistent edges",
            t.inconsistent_edges.len()
        )));
    }
    if input.mesh.n_faces() == 0 {
        return Err(SimplifyError::NotManifold("the mesh has no faces".into()));
    }
    if !(params.boundary_weight.is_finite() && params.boundary_weight >= 0.0) {
        return Err(SimplifyError::Params(
            "boundary_weight must be finite and ≥ 0".into(),
        ));
    }
    if !(params.attr_scale.is_finite() && params.attr_scale > 0.0) {
        return Err(SimplifyError::Params(
            "attr_scale must be finite and > 0".into(),
        ));
    }
    if params.metric == Metric::Attr {
        match input.attributes {
            None => {
                return Err(SimplifyError::Params(
                    "the attr metric needs per-vertex attributes (UVs)".into(),
                ))
            }
            Some((v, d)) => {
                if !(1..=3).contains(&d) || v.len() != d * input.mesh.n_vertices() {
                    return Err(SimplifyError::Params(format!(
                        "attributes: expected 1–3 values per vertex for {} vertices, got {} values of dimension {d}",
                        input.mesh.n_vertices(),
                        v.len()
                    )));
                }
                if v.iter().any(|x| !x.is_finite()) {
                    return Err(SimplifyError::Params("attributes must be finite".into()));
                }
            }
        }
    }
    Ok(())
}

/// Per-vertex weights must be finite and in [1, 2^20].
fn check_weights(w: &[f64], nv: usize) -> Result<(), SimplifyError> {
    if w.len() != nv {
        return Err(SimplifyError::Params(format!(
            "{} weights for {nv} vertices",
            w.len()
        )));
    }
    if let Some((i, x)) = w
        .iter()
        .enumerate()
        .find(|(_, x)| !(x.is_finite() && (1.0..=1048576.0).contains(*x)))
    {
        return Err(SimplifyError::Params(format!(
            "weight of vertex {i} is {x}; weights must be finite and in [1, 2^20] (1 = no change)"
        )));
    }
    Ok(())
}

/// States and initial quadrics (faces by area, boundary edges by
/// perpendicular planes), quadrics of vertex `v` multiplied by `scale[v]`.
fn setup<const N: usize>(
    input: &Input,
    params: &Params,
    scale: Option<&[f64]>,
) -> (Vec<[f64; N]>, Vec<Quadric<N>>, Vec<bool>, f64) {
    let mesh = input.mesh;
    let nv = mesh.n_vertices();
    let attr_scale =
        crate::mesh::geometry::bbox_diagonal(mesh).max(f64::MIN_POSITIVE) * params.attr_scale;
    let states: Vec<[f64; N]> = (0..nv)
        .map(|v| {
            let p = mesh.positions[v];
            std::array::from_fn(|i| match i {
                0 => p.x,
                1 => p.y,
                2 => p.z,
                _ => input
                    .attributes
                    .map_or(0.0, |(a, d)| a[v * d + i - 3] * attr_scale),
            })
        })
        .collect();
    let mut q = vec![Quadric::<N>::default(); nv];
    for t in &mesh.triangles {
        let c = t.map(|v| mesh.positions[v as usize]);
        let area = 0.5 * (c[1] - c[0]).cross(c[2] - c[0]).length();
        if let Some(fq) = Quadric::from_triangle(t.map(|v| states[v as usize]), area) {
            for &v in t {
                q[v as usize] = q[v as usize].add(&fq);
            }
        }
    }
    let topo = input.topo;
    let mut on_boundary = vec![false; nv];
    for &e in &topo.boundary_edges {
        let [a, b] = topo.edges[e as usize];
        on_boundary[a as usize] = true;
        on_boundary[b as usize] = true;
        let f = topo.ef[topo.ef_start[e as usize] as usize] as usize;
        let c = mesh.corners(f);
        let n = (c[1] - c[0]).cross(c[2] - c[0]).normalize_or_zero();
        let (pa, pb) = (mesh.positions[a as usize], mesh.positions[b as usize]);
        let m = (pb - pa).cross(n).normalize_or_zero();
        if m == glam::DVec3::ZERO {
            continue;
        }
        let w = params.boundary_weight * (pb - pa).length_squared();
        let bq = Quadric::<N>::from_plane(m.to_array(), -m.dot(pa), w);
        q[a as usize] = q[a as usize].add(&bq);
        q[b as usize] = q[b as usize].add(&bq);
    }
    if let Some(s) = scale {
        for (qv, &w) in q.iter_mut().zip(s) {
            if w != 1.0 {
                *qv = qv.scale(w);
            }
        }
    }
    (states, q, on_boundary, attr_scale)
}

fn run_dim<const N: usize>(
    input: &Input,
    params: &Params,
    scale: Option<&[f64]>,
    policy: Policy,
    (max_collapses, stop_faces): (usize, usize),
    progress: Option<Progress>,
) -> Result<Sequence, SimplifyError> {
    let (states, q, on_boundary, attr_scale) = setup::<N>(input, params, scale);
    let settings = Settings {
        preserve_boundary: params.preserve_boundary,
        max_collapses,
        stop_faces,
    };
    let mut seq = Engine::new(
        &input.mesh.triangles,
        states,
        q,
        on_boundary,
        settings,
        policy,
    )
    .run(progress)?;
    seq.attr_scale = attr_scale;
    Ok(seq)
}

/// Runs `f` on `input` with its faces oriented consistently
/// ([`orient::if_inconsistent`]): a face flipped against its neighbours is
/// turned, as its component's majority has it. Vertex and face ids do not
/// change, so the sequence keeps its meaning per id; its faces (and every
/// extracted mesh) are the oriented ones.
fn oriented<R>(input: &Input, f: impl FnOnce(&Input) -> R) -> R {
    match &orient::if_inconsistent(input.mesh, input.topo) {
        Some((mesh, topo)) => f(&Input {
            mesh,
            topo,
            ..*input
        }),
        None => f(input),
    }
}

/// Whether `seq` was built from `mesh` (as [`build`] sees it: oriented).
pub fn is_sequence_of(seq: &Sequence, mesh: &Mesh, topo: &Topology) -> bool {
    seq.n_vertices() == mesh.n_vertices()
        && (seq.faces == mesh.triangles
            || orient::if_inconsistent(mesh, topo).is_some_and(|(m, _)| m.triangles == seq.faces))
}

fn run(
    input: &Input,
    params: &Params,
    scale: Option<&[f64]>,
    policy: Policy,
    limits: (usize, usize),
    progress: Option<Progress>,
) -> Result<Sequence, SimplifyError> {
    oriented(input, |input| {
        run_oriented(input, params, (scale, policy, limits), progress)
    })
}

/// [`run`] on the oriented input.
fn run_oriented(
    input: &Input,
    params: &Params,
    (scale, policy, limits): (Option<&[f64]>, Policy, (usize, usize)),
    progress: Option<Progress>,
) -> Result<Sequence, SimplifyError> {
    check(input, params)?;
    let dim = match params.metric {
        Metric::Qem => 0,
        Metric::Attr => input.attributes.map_or(0, |a| a.1),
    };
    let input = if dim == 0 {
        Input {
            attributes: None,
            ..*input
        }
    } else {
        *input
    };
    match dim {
        0 => run_dim::<3>(&input, params, scale, policy, limits, progress),
        1 => run_dim::<4>(&input, params, scale, policy, limits, progress),
        2 => run_dim::<5>(&input, params, scale, policy, limits, progress),
        _ => run_dim::<6>(&input, params, scale, policy, limits, progress),
    }
}

/// The complete unweighted progressive-mesh sequence (QEM to exhaustion).
pub fn build(
    input: &Input,
    params: &Params,
    progress: Option<Progress>,
) -> Result<Sequence, SimplifyError> {
    decimate(input, params, 0, progress)
}

/// A plain decimation that stops at `faces` faces (what a one-off
/// simplifier does; [`build`] + [`Sequence::extract`] serves every target).
pub fn decimate(
    input: &Input,
    params: &Params,
    faces: usize,
    progress: Option<Progress>,
) -> Result<Sequence, SimplifyError> {
    run(
        input,
        params,
        None,
        Policy::Plain,
        (usize::MAX, faces),
        progress,
    )
}

/// Kho & Garland 2003: the quadrics of vertex `v` multiplied by `weights[v]`.
pub fn kho_garland(
    input: &Input,
    params: &Params,
    weights: &[f64],
    progress: Option<Progress>,
) -> Result<Sequence, SimplifyError> {
    check_weights(weights, input.mesh.n_vertices())?;
    run(
        input,
        params,
        Some(weights),
        Policy::Plain,
        (usize::MAX, 0),
        progress,
    )
}

/// The uniform scheme's schedule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Schedule {
    /// Exact for the mesh with this many faces (METHOD.md §4, steps 1–3);
    /// the returned sequence ends there.
    Exact { faces: usize },
    /// Eq. 6.1–6.2 as printed: one sequence for every resolution.
    AllResolutions,
}

/// What a uniform run aimed for.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct UniformInfo {
    /// Region vertices.
    pub region: usize,
    /// Region vertices the unweighted sequence keeps at the target (exact schedule).
    pub unweighted: Option<u32>,
    /// The goal `min(|R|, round(ω·n))` (exact schedule).
    pub goal: Option<u32>,
}

fn check_region(in_region: &[bool], nv: usize, omega: f64) -> Result<(), SimplifyError> {
    if in_region.len() != nv {
        return Err(SimplifyError::Params(format!(
            "region mask of {} for {nv} vertices",
            in_region.len()
        )));
    }
    if !(omega.is_finite() && (1.0..=1048576.0).contains(&omega)) {
        return Err(SimplifyError::Params(format!(
            "ω = {omega}: must be finite and in [1, 2^20]"
        )));
    }
    Ok(())
}

fn check_base(input: &Input, base: &Sequence) -> Result<(), SimplifyError> {
    if !is_sequence_of(base, input.mesh, input.topo) {
        return Err(SimplifyError::Params(
            "the base sequence is of another mesh".into(),
        ));
    }
    Ok(())
}

/// The uniform weighting scheme: region `in_region` weighted by `omega`,
/// re-running the simplification of `base` (the unweighted sequence of the
/// same input and metric) under the schedule.
pub fn uniform(
    input: &Input,
    params: &Params,
    base: &Sequence,
    in_region: &[bool],
    omega: f64,
    schedule: Schedule,
    progress: Option<Progress>,
) -> Result<(Sequence, UniformInfo), SimplifyError> {
    check_region(in_region, input.mesh.n_vertices(), omega)?;
    // Oriented once here: the base comparison and the re-run both see it.
    oriented(input, |input| {
        uniform_oriented(input, params, base, (in_region, omega, schedule), progress)
    })
}

fn uniform_oriented(
    input: &Input,
    params: &Params,
    base: &Sequence,
    (in_region, omega, schedule): (&[bool], f64, Schedule),
    progress: Option<Progress>,
) -> Result<(Sequence, UniformInfo), SimplifyError> {
    check_base(input, base)?;
    let orders = weighting::uniform_orders(base, in_region, omega);
    let q = weighting::quota_from_orders(&orders, base.len());
    let region = in_region.iter().filter(|&&r| r).count();
    match schedule {
        Schedule::AllResolutions => {
            let policy = Policy::Classes {
                in_region,
                quota: &q,
            };
            let seq = run_oriented(input, params, (None, policy, (usize::MAX, 0)), progress)?;
            Ok((
                seq,
                UniformInfo {
                    region,
                    unweighted: None,
                    goal: None,
                },
            ))
        }
        Schedule::Exact { faces } => {
            let counts = weighting::region_counts(base, in_region);
            let t_end = base.steps_for_faces(faces);
            let (quota, n, goal) = weighting::exact_quota(&q, &counts, t_end, omega);
            let policy = Policy::Classes {
                in_region,
                quota: &quota,
            };
            let seq = run_oriented(input, params, (None, policy, (t_end, 0)), progress)?;
            Ok((
                seq,
                UniformInfo {
                    region,
                    unweighted: Some(n),
                    goal: Some(goal),
                },
            ))
        }
    }
}

/// The nonuniform scheme (Eq. 6.3): per-vertex weights, through the vertex
/// hierarchy of `base`.
pub fn nonuniform(
    input: &Input,
    params: &Params,
    base: &Sequence,
    weights: &[f64],
    progress: Option<Progress>,
) -> Result<Sequence, SimplifyError> {
    check_weights(weights, input.mesh.n_vertices())?;
    oriented(input, |input| {
        check_base(input, base)?;
        let release = weighting::nonuniform_release(base, weights);
        let policy = Policy::Release { release: &release };
        run_oriented(input, params, (None, policy, (usize::MAX, 0)), progress)
    })
}
