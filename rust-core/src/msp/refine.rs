//! Refined MSP (Eq. 3.3–3.4, METHOD.md §1): starting from the MSP slice,
//! move the plane normal towards `n_avg = ∫ n_q / (c_dev(q) + ε) dq` while it
//! lowers `O(n) = perimeter/(2π·r_M) + c_dev/(π/2)`. The refined plane passes
//! through `p` but need not contain the surface normal.

use super::deviation::{align, Buffers, PassOne, SliceMeasure};
use super::slice::walk_slice;
use super::surface::SliceSurface;
use super::{Params, VertexMsp};
use crate::mesh::Vec3;
use std::f64::consts::{FRAC_PI_2, TAU};

/// How an iteration of the refinement searches the arc from the current
/// normal `m` towards `n_avg` for a lower `O(n)` (Eq. 3.4).
///
/// Measured against the scan (4 candidates each, 5 iterations, tol 1°;
/// dilo, neptune, the cow and a 60 k-face horse): the backtracking search
/// walks half as many slices (49–51 % fewer, the start slice included) and
/// ends with a mean objective 0.3–0.9 % higher, where the refinement itself
/// lowers it by 16–25 % from the MSP slices'; half the vertices end on
/// another plane, their refined MSP 1.5–3.9 % apart on average (Spearman
/// ρ 0.987–0.994 between the two fields).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RefineSearch {
    /// A backtracking line search: the whole step to `n_avg` first, then
    /// half, a quarter, … (`refine_samples` candidates); the first that
    /// lowers `O` is taken. A candidate that would move the normal less than
    /// `refine_tol_deg` is not walked: taking it would end the loop anyway.
    #[default]
    Backtrack,
    /// `refine_samples` candidates evenly spaced on the arc (`m` excluded,
    /// `n_avg` included); the lowest `O` is taken (METHOD.md §1 suggests
    /// 8 samples).
    Scan,
}

/// Spherical interpolation between unit vectors `a` and `b`.
pub fn slerp(a: Vec3, b: Vec3, t: f64) -> Vec3 {
    let d = a.dot(b).clamp(-1.0, 1.0);
    let w = d.acos();
    if w < 1e-9 {
        return a;
    }
    let s = w.sin();
    (a * ((1.0 - t) * w).sin() / s + b * (t * w).sin() / s).normalize()
}

pub(crate) struct RefineCtx<'a> {
    pub surf: &'a SliceSurface,
    pub normals: &'a [Vec3],
    pub dev: &'a [f64],
    pub r_m: f64,
    pub tiny_area2: f64,
    pub max_steps: usize,
}

struct Eval<'a> {
    m: Vec3,
    objective: f64,
    perimeter: f64,
    open: bool,
    measure: SliceMeasure<'a>,
}

impl<'a> RefineCtx<'a> {
    /// The objective of the slice with normal `m`, `None` when its walk is
    /// cut short. The walk is recorded and measured only when it completes.
    fn eval(
        &self,
        p: u32,
        m: Vec3,
        best_objective: f64,
        eps: f64,
        buf: &mut Buffers,
    ) -> Option<Eval<'a>> {
        // O ≥ perimeter/(2π r_M): the walk can stop once that exceeds the best O.
        let bound = best_objective * TAU * self.r_m;
        buf.rec.clear();
        let out = walk_slice(self.surf, p, m, bound, self.max_steps, &mut buf.rec)?;
        let pass = PassOne {
            normals: self.normals,
            dev: Some(self.dev),
            epsilon: eps,
        };
        let mut meas = SliceMeasure::new(m, pass);
        meas.measure(&buf.rec, &mut buf.scratch);
        let objective = out.perimeter / (TAU * self.r_m) + meas.deviation() / FRAC_PI_2;
        Some(Eval {
            m,
            objective,
            perimeter: out.perimeter,
            open: out.open,
            measure: meas,
        })
    }

    /// Refines vertex `p` from its first-pass result `start`; `buf` holds
    /// reusable buffers.
    pub fn refine(
        &self,
        p: u32,
        start: &VertexMsp,
        params: &Params,
        buf: &mut Buffers,
    ) -> VertexMsp {
        let eps = params.epsilon;
        let Some(mut cur) = self.eval(p, start.normal, f64::INFINITY, eps, buf) else {
            return *start;
        };
        let tol = params.refine_tol_deg.to_radians();
        let k = params.refine_samples;
        for _ in 0..params.refine_iters {
            let Some(n_avg) = align(cur.measure.n_avg, cur.m).try_normalize() else {
                break;
            };
            let arc = cur.m.dot(n_avg).clamp(-1.0, 1.0).acos();
            if arc < tol {
                break;
            }
            let mut best: Option<Eval> = None;
            for j in 0..k {
                let t = match params.refine_search {
                    RefineSearch::Backtrack => 0.5f64.powi(j as i32),
                    RefineSearch::Scan => (j + 1) as f64 / k as f64,
                };
                let backtrack = params.refine_search == RefineSearch::Backtrack;
                if backtrack && t * arc < tol {
                    break;
                }
                let m = slerp(cur.m, n_avg, t);
                let bar = best.as_ref().map_or(cur.objective, |b| b.objective);
                if let Some(e) = self.eval(p, m, bar, eps, buf) {
                    if e.objective < bar {
                        best = Some(e);
                        if backtrack {
                            break;
                        }
                    }
                }
            }
            let Some(b) = best else { break };
            let moved = cur.m.dot(b.m).clamp(-1.0, 1.0).acos();
            cur = b;
            if moved < tol {
                break;
            }
        }
        let pos = self.surf.pos[p as usize];
        VertexMsp {
            msp: cur.perimeter,
            dev: cur.measure.deviation(),
            normal: cur.m,
            centroid: pos + cur.measure.centroid(self.tiny_area2),
            open: cur.open,
        }
    }
}
