//! The four segmentation metrics of Chen, Golovinskiy and Funkhouser, "A
//! Benchmark for 3D Mesh Segmentation" (SIGGRAPH 2009), computed between a
//! segmentation `s1` (usually the automatic one) and `s2` (a human one), each a
//! label per face. Region sizes are face *areas*, as in the benchmark.
//!
//! - Cut Discrepancy: `(mean_{p∈C1} d(p, C2) + mean_{p∈C2} d(p, C1)) / avgRadius`,
//!   `C` the cut vertices (on edges between differently labelled faces), `d`
//!   the shortest path along mesh edges, `avgRadius` the area-weighted mean
//!   distance of the surface from its centroid.
//! - Hamming distance: `Rm = D_H(s1 ⇒ s2)/A`, `Rf = D_H(s2 ⇒ s1)/A`,
//!   `HD = (Rm + Rf)/2`, `D_H(s1 ⇒ s2) = Σ_i |R2_i \ R1_{best(i)}|`.
//! - Rand Index, reported as `1 − RI`, over pairs of surface points
//!   (area-weighted): `1 − RI = Σa² + Σb² − 2Σn²` with `n` the contingency table
//!   of area fractions and `a`, `b` its marginals.
//! - Global / Local Consistency Error (Martin et al.), from the refinement
//!   errors `E(s1, s2, f) = |R1(f) \ R2(f)| / |R1(f)|`.

use crate::mesh::{geometry, Mesh, Topology};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

/// The metrics of one comparison (lower is better; 0 = identical).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct SegMetrics {
    /// Cut Discrepancy; `None` when exactly one of the two has no cut.
    pub cut_discrepancy: Option<f64>,
    pub hamming: f64,
    pub hamming_rm: f64,
    pub hamming_rf: f64,
    /// `1 − RI`.
    pub rand_index: f64,
    pub gce: f64,
    pub lce: f64,
}

/// Labels → dense ids `0..k` (in order of first appearance).
fn dense(labels: &[i64]) -> (Vec<usize>, usize) {
    let mut map: HashMap<i64, usize> = HashMap::new();
    let ids = labels
        .iter()
        .map(|l| {
            let n = map.len();
            *map.entry(*l).or_insert(n)
        })
        .collect();
    (ids, map.len())
}

/// Compares two per-face segmentations on `mesh`.
pub fn compare(mesh: &Mesh, topo: &Topology, s1: &[i64], s2: &[i64]) -> SegMetrics {
    assert_eq!(s1.len(), mesh.n_faces());
    assert_eq!(s2.len(), mesh.n_faces());
    let area = geometry::face_areas(mesh);
    let total: f64 = area.iter().sum();
    let w: Vec<f64> = area.iter().map(|a| a / total).collect();
    let (l1, k1) = dense(s1);
    let (l2, k2) = dense(s2);
    // Contingency table of area fractions.
    let mut n = vec![0.0; k1 * k2];
    for f in 0..w.len() {
        n[l1[f] * k2 + l2[f]] += w[f];
    }
    let a: Vec<f64> = (0..k1)
        .map(|i| (0..k2).map(|j| n[i * k2 + j]).sum())
        .collect();
    let b: Vec<f64> = (0..k2)
        .map(|j| (0..k1).map(|i| n[i * k2 + j]).sum())
        .collect();
    let sq = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>();
    let rand_index = (sq(&a) + sq(&b) - 2.0 * sq(&n)).max(0.0);
    // Directional Hamming: for each region of the target, the best-overlapping
    // region of the source (lowest id on ties); what it misses counts.
    let d_h = |rows: usize, cols: usize, cell: &dyn Fn(usize, usize) -> f64, size: &[f64]| -> f64 {
        (0..cols)
            .map(|j| {
                let best = (0..rows).map(|i| cell(i, j)).fold(0.0, f64::max);
                size[j] - best
            })
            .sum()
    };
    let rm = d_h(k1, k2, &|i, j| n[i * k2 + j], &b);
    let rf = d_h(k2, k1, &|j, i| n[i * k2 + j], &a);
    // Consistency errors.
    let (mut e12, mut e21, mut local) = (0.0, 0.0, 0.0);
    for i in 0..k1 {
        for j in 0..k2 {
            let c = n[i * k2 + j];
            if c == 0.0 {
                continue;
            }
            let x = (a[i] - c) / a[i];
            let y = (b[j] - c) / b[j];
            e12 += c * x;
            e21 += c * y;
            local += c * x.min(y);
        }
    }
    SegMetrics {
        cut_discrepancy: cut_discrepancy(mesh, topo, s1, s2),
        hamming: 0.5 * (rm + rf),
        hamming_rm: rm,
        hamming_rf: rf,
        rand_index,
        gce: e12.min(e21),
        lce: local,
    }
}

/// Vertices on edges between differently labelled faces.
fn cut_vertices(topo: &Topology, s: &[i64], nv: usize) -> Vec<bool> {
    let mut cut = vec![false; nv];
    for (e, ends) in topo.edges.iter().enumerate() {
        let f = topo.edge_faces(e);
        if f.iter().any(|&g| s[g as usize] != s[f[0] as usize]) {
            cut[ends[0] as usize] = true;
            cut[ends[1] as usize] = true;
        }
    }
    cut
}

/// Shortest edge-path distance from every vertex to the nearest source.
fn distances_from(mesh: &Mesh, topo: &Topology, sources: &[bool]) -> Vec<f64> {
    let nv = mesh.n_vertices();
    let mut adj: Vec<Vec<(u32, f64)>> = vec![Vec::new(); nv];
    for e in &topo.edges {
        let l = (mesh.positions[e[0] as usize] - mesh.positions[e[1] as usize]).length();
        adj[e[0] as usize].push((e[1], l));
        adj[e[1] as usize].push((e[0], l));
    }
    let mut d = vec![f64::INFINITY; nv];
    let mut heap = BinaryHeap::new();
    for (v, &s) in sources.iter().enumerate() {
        if s {
            d[v] = 0.0;
            heap.push(Reverse((0u64, v as u32)));
        }
    }
    while let Some(Reverse((dk, v))) = heap.pop() {
        let dv = f64::from_bits(dk);
        if dv > d[v as usize] {
            continue;
        }
        for &(u, l) in &adj[v as usize] {
            let nd = dv + l;
            if nd < d[u as usize] {
                d[u as usize] = nd;
                heap.push(Reverse((nd.to_bits(), u)));
            }
        }
    }
    d
}

fn cut_discrepancy(mesh: &Mesh, topo: &Topology, s1: &[i64], s2: &[i64]) -> Option<f64> {
    let nv = mesh.n_vertices();
    let (c1, c2) = (cut_vertices(topo, s1, nv), cut_vertices(topo, s2, nv));
    let (n1, n2) = (
        c1.iter().filter(|x| **x).count(),
        c2.iter().filter(|x| **x).count(),
    );
    if n1 == 0 && n2 == 0 {
        return Some(0.0);
    }
    if n1 == 0 || n2 == 0 {
        return None;
    }
    // Area-weighted mean distance of the surface from its area centroid.
    let area = geometry::face_areas(mesh);
    let total: f64 = area.iter().sum();
    let cen = (0..mesh.n_faces()).map(|f| {
        let [a, b, c] = mesh.corners(f);
        (a + b + c) / 3.0 * area[f]
    });
    let centroid = cen.fold(crate::mesh::Vec3::ZERO, |s, x| s + x) / total;
    let avg_radius = (0..mesh.n_faces())
        .map(|f| {
            let [a, b, c] = mesh.corners(f);
            ((a + b + c) / 3.0 - centroid).length() * area[f]
        })
        .sum::<f64>()
        / total;
    let (d1, d2) = (
        distances_from(mesh, topo, &c2),
        distances_from(mesh, topo, &c1),
    );
    let mean = |cut: &[bool], d: &[f64]| {
        let v: Vec<f64> = (0..nv)
            .filter(|&v| cut[v] && d[v].is_finite())
            .map(|v| d[v])
            .collect();
        if v.is_empty() {
            0.0
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    Some((mean(&c1, &d1) + mean(&c2, &d2)) / avg_radius)
}

/// Averages metrics over several human segmentations (CD over those defined).
pub fn average(all: &[SegMetrics]) -> SegMetrics {
    let n = all.len().max(1) as f64;
    let cds: Vec<f64> = all.iter().filter_map(|m| m.cut_discrepancy).collect();
    let mean = |f: fn(&SegMetrics) -> f64| all.iter().map(f).sum::<f64>() / n;
    SegMetrics {
        cut_discrepancy: if cds.is_empty() {
            None
        } else {
            Some(cds.iter().sum::<f64>() / cds.len() as f64)
        },
        hamming: mean(|m| m.hamming),
        hamming_rm: mean(|m| m.hamming_rm),
        hamming_rf: mean(|m| m.hamming_rf),
        rand_index: mean(|m| m.rand_index),
        gce: mean(|m| m.gce),
        lce: mean(|m| m.lce),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Vec3;

    /// A flat strip of `n` unit squares along x (2n triangles, faces 2i, 2i+1 in square i).
    fn strip(n: usize) -> Mesh {
        let mut pos = Vec::new();
        for i in 0..=n {
            pos.push(Vec3::new(i as f64, 0.0, 0.0));
            pos.push(Vec3::new(i as f64, 1.0, 0.0));
        }
        let mut tris = Vec::new();
        for i in 0..n as u32 {
            let (a, b, c, d) = (2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1);
            tris.push([a, b, c]);
            tris.push([a, c, d]);
        }
        Mesh::from_triangles(pos, &tris).unwrap().0
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn hand_computed_case() {
        // 2 squares = 4 equal-area faces; s1 = [0,0,1,1], s2 = [0,0,0,1].
        let m = strip(2);
        let t = Topology::new(&m);
        let r = compare(&m, &t, &[0, 0, 1, 1], &[0, 0, 0, 1]);
        assert!(close(r.rand_index, 0.375), "{r:?}");
        assert!(
            close(r.hamming_rm, 0.25) && close(r.hamming_rf, 0.25) && close(r.hamming, 0.25),
            "{r:?}"
        );
        assert!(close(r.gce, 0.25), "{r:?}");
        assert!(close(r.lce, 0.125), "{r:?}");
    }

    #[test]
    fn identical_segmentations_score_zero_and_labels_are_ids() {
        let m = strip(6);
        let t = Topology::new(&m);
        let s: Vec<i64> = (0..12).map(|f| (f / 4) as i64).collect();
        let relabelled: Vec<i64> = s.iter().map(|l| 10 - 3 * l).collect();
        for other in [&s, &relabelled] {
            let r = compare(&m, &t, &s, other);
            assert_eq!(
                r,
                SegMetrics {
                    cut_discrepancy: Some(0.0),
                    ..Default::default()
                }
            );
        }
    }

    #[test]
    fn cut_discrepancy_of_two_parallel_cuts() {
        // Strip of 10 squares: s1 cut at x = 3, s2 at x = 5. Cut vertices lie on
        // those lines; edge paths between them have length 2 both ways.
        let m = strip(10);
        let t = Topology::new(&m);
        let s1: Vec<i64> = (0..20).map(|f| (f / 2 >= 3) as i64).collect();
        let s2: Vec<i64> = (0..20).map(|f| (f / 2 >= 5) as i64).collect();
        let r = compare(&m, &t, &s1, &s2);
        // avgRadius of the 10 × 1 strip about its centre, from face centroids
        let area = geometry::face_areas(&m);
        let c = Vec3::new(5.0, 0.5, 0.0);
        let avg: f64 = (0..20)
            .map(|f| {
                let [a, b, d] = m.corners(f);
                ((a + b + d) / 3.0 - c).length() * area[f]
            })
            .sum::<f64>()
            / 10.0;
        assert!(close(r.cut_discrepancy.unwrap(), 4.0 / avg), "{r:?}");
        // one segment vs. a cut: undefined
        assert_eq!(compare(&m, &t, &[0; 20], &s2).cut_discrepancy, None);
    }

    #[test]
    fn one_segment_vs_halves() {
        let m = strip(2);
        let t = Topology::new(&m);
        let r = compare(&m, &t, &[0, 0, 0, 0], &[0, 0, 1, 1]);
        // pairs in different halves (half the mass) disagree
        assert!(close(r.rand_index, 0.5));
        // Rm: each half loses nothing to the single region; Rf: the region misses one half
        assert!(close(r.hamming_rm, 0.0) && close(r.hamming_rf, 0.5));
        // one segment refines nothing: GCE = 0 (the halves refine it), LCE = 0
        assert!(close(r.gce, 0.0) && close(r.lce, 0.0));
    }
}
