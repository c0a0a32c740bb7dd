//! Segmentation pairs and their salience (Eq. 4.3, METHOD.md §2).

use super::Field;
use crate::mesh::{Mesh, Topology, NONE};
use std::collections::{HashMap, HashSet};

/// Gaussian curvature per face: angle defect over barycentric area at each
/// vertex, averaged onto the face.
pub(crate) fn face_gaussian_curvature(mesh: &Mesh, area: &[f64]) -> Vec<f64> {
    let nv = mesh.n_vertices();
    let (mut defect, mut varea) = (vec![std::f64::consts::TAU; nv], vec![0.0; nv]);
    for (f, t) in mesh.triangles.iter().enumerate() {
        let p = mesh.corners(f);
        for i in 0..3 {
            let e1 = (p[(i + 1) % 3] - p[i]).normalize_or_zero();
            let e2 = (p[(i + 2) % 3] - p[i]).normalize_or_zero();
            defect[t[i] as usize] -= e1.dot(e2).clamp(-1.0, 1.0).acos();
            varea[t[i] as usize] += area[f] / 3.0;
        }
    }
    let kv: Vec<f64> = (0..nv)
        .map(|v| {
            if varea[v] > 0.0 {
                defect[v] / varea[v]
            } else {
                0.0
            }
        })
        .collect();
    mesh.triangles
        .iter()
        .map(|t| t.iter().map(|&v| kv[v as usize]).sum::<f64>() / 3.0)
        .collect()
}

/// Salience of segmentation pairs (Eq. 4.3) and the largest gap in log S:
/// boundaries between pairs below the gap are removed (their parts merge).
pub(crate) fn drop_weak_boundaries(
    topo: &Topology,
    field: &Field,
    mask: &[bool],
    labels: &[u32],
) -> Vec<u32> {
    let nf = labels.len();
    let k = (0..nf)
        .filter(|&f| mask[f])
        .map(|f| labels[f])
        .max()
        .map_or(0, |m| m as usize + 1);
    if k < 3 {
        return labels.to_vec();
    }
    let (mut area, mut msp_sum, mut sal) = (vec![0.0; k], vec![0.0; k], vec![0.0; k]);
    let mut pairs: HashSet<(u32, u32)> = HashSet::new();
    for f in 0..nf {
        if !mask[f] {
            continue;
        }
        let l = labels[f] as usize;
        area[l] += field.area[f];
        msp_sum[l] += field.area[f] * field.face_msp[f];
        sal[l] += field.area[f] * field.face_k[f].abs().powi(3);
        for &g in &topo.face_neighbors[f] {
            if g != NONE && mask[g as usize] && labels[g as usize] != labels[f] {
                let (a, b) = (
                    labels[f].min(labels[g as usize]),
                    labels[f].max(labels[g as usize]),
                );
                pairs.insert((a, b));
            }
        }
    }
    let rmsp: Vec<f64> = (0..k)
        .map(|i| msp_sum[i] / area[i].max(f64::MIN_POSITIVE))
        .collect();
    let mut scored: Vec<(f64, (u32, u32))> = pairs
        .into_iter()
        .map(|(a, b)| {
            let (a_, b_) = (a as usize, b as usize);
            let s = rmsp[a_].min(rmsp[b_]) * sal[a_].min(sal[b_]) * (rmsp[a_] - rmsp[b_]).abs();
            (s.max(1e-300).ln(), (a, b))
        })
        .collect();
    scored.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
    if scored.len() < 2 {
        return labels.to_vec();
    }
    let (mut gap, mut at) = (0.0, scored.len());
    for i in 0..scored.len() - 1 {
        let d = scored[i].0 - scored[i + 1].0;
        if d > gap {
            gap = d;
            at = i + 1;
        }
    }
    // Merge pairs below the gap (union-find on labels).
    let mut parent: Vec<u32> = (0..k as u32).collect();
    fn find(p: &mut [u32], x: u32) -> u32 {
        if p[x as usize] != x {
            let r = find(p, p[x as usize]);
            p[x as usize] = r;
        }
        p[x as usize]
    }
    for &(_, (a, b)) in &scored[at..] {
        let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
        if ra != rb {
            parent[ra.max(rb) as usize] = ra.min(rb);
        }
    }
    let mut dense: HashMap<u32, u32> = HashMap::new();
    let mut out = labels.to_vec();
    for f in 0..nf {
        if mask[f] {
            let r = find(&mut parent, labels[f]);
            let n = dense.len() as u32;
            out[f] = *dense.entry(r).or_insert(n);
        }
    }
    out
}

/// Merges adjacent parts whose area-weighted mean MSP differ by less than
/// `delta` relative to the larger one, closest pair first (RMSP of a merged
/// part recomputed). Eq. 4.3's salience is proportional to |RMSP(Pa) −
/// RMSP(Pb)|: a boundary without a thickness step is no volume boundary.
pub(crate) fn merge_similar_thickness(
    topo: &Topology,
    field: &Field,
    mask: &[bool],
    labels: &[u32],
    delta: f64,
) -> Vec<u32> {
    let nf = labels.len();
    let k = (0..nf)
        .filter(|&f| mask[f])
        .map(|f| labels[f])
        .max()
        .map_or(0, |m| m as usize + 1);
    if k < 2 || delta <= 0.0 {
        return labels.to_vec();
    }
    let (mut area, mut msp_sum) = (vec![0.0; k], vec![0.0; k]);
    let mut pairs: HashSet<(u32, u32)> = HashSet::new();
    for f in 0..nf {
        if !mask[f] {
            continue;
        }
        let l = labels[f] as usize;
        area[l] += field.area[f];
        msp_sum[l] += field.area[f] * field.face_msp[f];
        for &g in &topo.face_neighbors[f] {
            if g != NONE && mask[g as usize] && labels[g as usize] != labels[f] {
                let (a, b) = (labels[f], labels[g as usize]);
                pairs.insert((a.min(b), a.max(b)));
            }
        }
    }
    let mut parent: Vec<u32> = (0..k as u32).collect();
    fn find(p: &mut [u32], x: u32) -> u32 {
        if p[x as usize] != x {
            let r = find(p, p[x as usize]);
            p[x as usize] = r;
        }
        p[x as usize]
    }
    loop {
        let mut best: Option<(f64, u32, u32)> = None;
        let mut live: Vec<(u32, u32)> = pairs
            .iter()
            .map(|&(a, b)| {
                let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
                (ra.min(rb), ra.max(rb))
            })
            .filter(|(a, b)| a != b)
            .collect();
        live.sort_unstable();
        live.dedup();
        for &(a, b) in &live {
            let (ma, mb) = (
                msp_sum[a as usize] / area[a as usize].max(f64::MIN_POSITIVE),
                msp_sum[b as usize] / area[b as usize].max(f64::MIN_POSITIVE),
            );
            let d = (ma - mb).abs() / ma.max(mb).max(f64::MIN_POSITIVE);
            if d < delta && best.is_none_or(|x| d < x.0) {
                best = Some((d, a, b));
            }
        }
        let Some((_, a, b)) = best else { break };
        parent[b as usize] = a;
        area[a as usize] += area[b as usize];
        msp_sum[a as usize] += msp_sum[b as usize];
    }
    let mut dense: HashMap<u32, u32> = HashMap::new();
    let mut out = labels.to_vec();
    for f in 0..nf {
        if mask[f] {
            let r = find(&mut parent, labels[f]);
            let n = dense.len() as u32;
            out[f] = *dense.entry(r).or_insert(n);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{geometry, shapes};

    /// A torus cut into four quarter bands by angle around the axis; bands 0
    /// and 1 have (nearly) the same MSP, bands 2 and 3 step in thickness.
    #[test]
    fn parts_without_a_thickness_step_merge_closest_first() {
        let m = shapes::torus(3.0, 1.0, 40, 12);
        let topo = Topology::new(&m);
        let nf = m.n_faces();
        let band: Vec<u32> = (0..nf)
            .map(|f| {
                let [a, b, c] = m.corners(f);
                let p = (a + b + c) / 3.0;
                let t = p.y.atan2(p.x).rem_euclid(std::f64::consts::TAU);
                ((t / std::f64::consts::FRAC_PI_2) as u32).min(3)
            })
            .collect();
        let rmsp = [1.0, 1.01, 1.5, 3.0];
        let area = geometry::face_areas(&m);
        let field = Field {
            grad: vec![0.0; nf],
            face_msp: band.iter().map(|&b| rmsp[b as usize]).collect(),
            face_k: vec![0.0; nf],
            normals: geometry::face_normals(&m),
            total_area: area.iter().sum(),
            area,
        };
        let mask = vec![true; nf];
        let count = |l: &[u32]| l.iter().copied().collect::<HashSet<_>>().len();
        // 0 = off; a 2 % step merges bands 0 and 1 only.
        assert_eq!(
            merge_similar_thickness(&topo, &field, &mask, &band, 0.0),
            band
        );
        let merged = merge_similar_thickness(&topo, &field, &mask, &band, 0.02);
        assert_eq!(count(&merged), 3);
        for f in 0..nf {
            for g in 0..nf {
                let same = merged[f] == merged[g];
                let expect = band[f] == band[g] || (band[f] < 2 && band[g] < 2);
                if same != expect {
                    panic!("faces {f} and {g}: bands {} {}", band[f], band[g]);
                }
            }
        }
        // 40 %: 0+1 (RMSP ≈ 1.005) then 1.5 joins (a 33 % step), 3.0 stays.
        assert_eq!(
            count(&merge_similar_thickness(&topo, &field, &mask, &band, 0.4)),
            2
        );
    }
}
