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
    let k = label_count(mask, labels);
    if k < 3 {
        return labels.to_vec();
    }
    let PartSums {
        area,
        msp: msp_sum,
        pairs,
    } = part_sums(topo, field, mask, labels, k);
    let mut sal = vec![0.0; k];
    for f in (0..labels.len()).filter(|&f| mask[f]) {
        sal[labels[f] as usize] += field.area[f] * field.face_k[f].abs().powi(3);
    }
    let rmsp: Vec<f64> = (0..k).map(|i| rmsp_of(msp_sum[i], area[i])).collect();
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
    for &(_, (a, b)) in &scored[at..] {
        let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
        if ra != rb {
            parent[ra.max(rb) as usize] = ra.min(rb);
        }
    }
    relabel(mask, labels, &mut parent)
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
    let k = label_count(mask, labels);
    if k < 2 || delta <= 0.0 {
        return labels.to_vec();
    }
    let PartSums {
        mut area,
        msp: mut msp_sum,
        pairs,
    } = part_sums(topo, field, mask, labels, k);
    let mut parent: Vec<u32> = (0..k as u32).collect();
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
                rmsp_of(msp_sum[a as usize], area[a as usize]),
                rmsp_of(msp_sum[b as usize], area[b as usize]),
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
    relabel(mask, labels, &mut parent)
}

/// Merges adjacent parts whose shared boundary is flat or convex: the
/// length-weighted mean concave dihedral angle along it (convex edges count
/// 0) below `min_concave` (radians), flattest first. Parts meet at concave
/// creases (the minima rule the dihedral term of Eq. 4.4 follows); a cut
/// across a flat top, along a rim or through the middle of a handle is no
/// part boundary even where the MSP changes — unless the two parts' mean
/// MSP differ by at least `keep_step` of the larger (0 = no exception): a
/// leg cut at its elbow, half as thick as the body, stays a part.
pub(crate) fn merge_flat_boundaries(
    mesh: &Mesh,
    topo: &Topology,
    field: &Field,
    mask: &[bool],
    labels: &[u32],
    min_concave: f64,
    keep_step: f64,
) -> Vec<u32> {
    let k = label_count(mask, labels);
    if k < 2 || min_concave <= 0.0 {
        return labels.to_vec();
    }
    // Per pair of labels: (Σ length · concave angle, Σ length).
    let mut pairs: HashMap<(u32, u32), (f64, f64)> = HashMap::new();
    for (f, g, len, key) in boundary_edges(mesh, topo, mask, labels) {
        let (angle, concave) = super::graph_cut::bend(mesh, field, f, g);
        let e = pairs.entry(key).or_insert((0.0, 0.0));
        e.0 += if concave { len * angle } else { 0.0 };
        e.1 += len;
    }
    let PartSums {
        mut area,
        msp: mut msp_sum,
        ..
    } = part_sums(topo, field, mask, labels, k);
    let mut parent: Vec<u32> = (0..k as u32).collect();
    loop {
        // Boundaries of merged parts: their sums add up.
        let mut merged: HashMap<(u32, u32), (f64, f64)> = HashMap::new();
        for (&(a, b), &(c, l)) in &pairs {
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            if ra != rb {
                let e = merged.entry((ra.min(rb), ra.max(rb))).or_insert((0.0, 0.0));
                e.0 += c;
                e.1 += l;
            }
        }
        let flattest = merged
            .iter()
            .map(|(&ab, &(c, l))| (c / l.max(f64::MIN_POSITIVE), ab))
            .filter(|&(m, _)| m < min_concave)
            .filter(|&(_, (a, b))| {
                let (a, b) = (a as usize, b as usize);
                let (ma, mb) = (rmsp_of(msp_sum[a], area[a]), rmsp_of(msp_sum[b], area[b]));
                keep_step <= 0.0 || (ma - mb).abs() < keep_step * ma.max(mb)
            })
            .min_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let Some((_, (a, b))) = flattest else { break };
        parent[b as usize] = a;
        area[a as usize] += area[b as usize];
        msp_sum[a as usize] += msp_sum[b as usize];
        pairs = merged;
    }
    relabel(mask, labels, &mut parent)
}

/// Per label: area and Σ area·MSP; and the pairs of adjacent labels.
pub(crate) struct PartSums {
    pub(crate) area: Vec<f64>,
    pub(crate) msp: Vec<f64>,
    pub(crate) pairs: HashSet<(u32, u32)>,
}

/// A part's RMSP (Eq. 4.3): its area-weighted mean MSP from the sums.
pub(crate) fn rmsp_of(msp_sum: f64, area: f64) -> f64 {
    msp_sum / area.max(f64::MIN_POSITIVE)
}

pub(crate) fn part_sums(
    topo: &Topology,
    field: &Field,
    mask: &[bool],
    labels: &[u32],
    k: usize,
) -> PartSums {
    let (mut area, mut msp) = (vec![0.0; k], vec![0.0; k]);
    let mut pairs = HashSet::new();
    for f in (0..labels.len()).filter(|&f| mask[f]) {
        let l = labels[f] as usize;
        area[l] += field.area[f];
        msp[l] += field.area[f] * field.face_msp[f];
        for &g in &topo.face_neighbors[f] {
            if g != NONE && mask[g as usize] && labels[g as usize] != labels[f] {
                let (a, b) = (labels[f], labels[g as usize]);
                pairs.insert((a.min(b), a.max(b)));
            }
        }
    }
    PartSums { area, msp, pairs }
}

/// The mesh edges between two different labels inside the mask:
/// (face, other face, edge length, the label pair sorted).
pub(crate) fn boundary_edges<'a>(
    mesh: &'a Mesh,
    topo: &'a Topology,
    mask: &'a [bool],
    labels: &'a [u32],
) -> impl Iterator<Item = (usize, usize, f64, (u32, u32))> + 'a {
    topo.edges.iter().enumerate().filter_map(move |(ei, ends)| {
        let fs = topo.edge_faces(ei);
        if fs.len() != 2 {
            return None;
        }
        let (f, g) = (fs[0] as usize, fs[1] as usize);
        if !mask[f] || !mask[g] || labels[f] == labels[g] {
            return None;
        }
        let len = (mesh.positions[ends[0] as usize] - mesh.positions[ends[1] as usize]).length();
        Some((
            f,
            g,
            len,
            (labels[f].min(labels[g]), labels[f].max(labels[g])),
        ))
    })
}

/// Number of labels (max + 1) over the masked faces.
pub(crate) fn label_count(mask: &[bool], labels: &[u32]) -> usize {
    (0..labels.len())
        .filter(|&f| mask[f])
        .map(|f| labels[f])
        .max()
        .map_or(0, |m| m as usize + 1)
}

/// Union-find root of `x`, with path compression.
pub(crate) fn find(p: &mut [u32], x: u32) -> u32 {
    if p[x as usize] != x {
        let r = find(p, p[x as usize]);
        p[x as usize] = r;
    }
    p[x as usize]
}

/// Dense labels (in face order of first appearance) of the union-find roots
/// of `labels` on the masked faces.
pub(crate) fn relabel(mask: &[bool], labels: &[u32], parent: &mut [u32]) -> Vec<u32> {
    let mut dense: HashMap<u32, u32> = HashMap::new();
    let mut out = labels.to_vec();
    for f in 0..labels.len() {
        if mask[f] {
            let r = find(parent, labels[f]);
            let n = dense.len() as u32;
            out[f] = *dense.entry(r).or_insert(n);
        }
    }
    out
}

#[cfg(test)]
pub(crate) mod tests {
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
            vertex_msp: vec![1.0; m.n_vertices()],
            slice_surface: Default::default(),
            face_k: vec![0.0; nf],
            normals: geometry::face_normals(&m),
            total_area: area.iter().sum(),
            area,
            mean_edge: 1.0,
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

    /// A field for label tests: geometry from the mesh, MSP and curvature unused.
    pub(crate) fn plain_field(m: &Mesh, topo: &Topology) -> Field {
        let area = geometry::face_areas(m);
        Field {
            grad: vec![0.0; m.n_faces()],
            face_msp: vec![1.0; m.n_faces()],
            vertex_msp: vec![1.0; m.n_vertices()],
            slice_surface: Default::default(),
            face_k: vec![0.0; m.n_faces()],
            normals: geometry::face_normals(m),
            total_area: area.iter().sum(),
            area,
            mean_edge: geometry::mean_edge_length(m, topo),
        }
    }

    /// Labels 0 / 1 by the face centroid's z against `z0`.
    pub(crate) fn split_at(m: &Mesh, z0: f64) -> Vec<u32> {
        (0..m.n_faces())
            .map(|f| {
                let [a, b, c] = m.corners(f);
                u32::from((a.z + b.z + c.z) / 3.0 > z0)
            })
            .collect()
    }

    #[test]
    fn only_concave_boundaries_survive_the_flat_boundary_merge() {
        // An hourglass: a cylinder with radius 1 + 0.8|z|, a concave crease
        // at its waist (z = 0), straight cones elsewhere.
        let mut m = shapes::cylinder(1.0, 2.0, 32, 8);
        for p in m.positions.iter_mut() {
            let r = (p.x * p.x + p.y * p.y).sqrt();
            if r > 0.0 {
                let s = (1.0 + 0.8 * p.z.abs()) / r;
                (p.x, p.y) = (p.x * s, p.y * s);
            }
        }
        let topo = Topology::new(&m);
        let field = plain_field(&m, &topo);
        let mask = vec![true; m.n_faces()];
        let deg = 3f64.to_radians();
        let waist = split_at(&m, 0.0);
        assert_eq!(
            merge_flat_boundaries(&m, &topo, &field, &mask, &waist, deg, 0.5),
            waist,
            "the crease at the waist is kept"
        );
        let cone = split_at(&m, 0.5);
        let merged = merge_flat_boundaries(&m, &topo, &field, &mask, &cone, deg, 0.5);
        assert!(merged.iter().all(|&l| l == 0), "a cut across a cone merges");
        assert_eq!(
            merge_flat_boundaries(&m, &topo, &field, &mask, &cone, 0.0, 0.5),
            cone
        );
        // A sphere's equator is convex: merged at any positive threshold.
        let s = shapes::icosphere(1.0, 3);
        let ts = Topology::new(&s);
        let halves = split_at(&s, 0.0);
        let fs = plain_field(&s, &ts);
        let all = vec![true; s.n_faces()];
        let merged = merge_flat_boundaries(&s, &ts, &fs, &all, &halves, 0.1f64.to_radians(), 0.5);
        assert!(merged.iter().all(|&l| l == 0));
        // ... unless the halves differ in thickness by half or more.
        let mut thick = plain_field(&s, &ts);
        for (f, &l) in halves.iter().enumerate() {
            thick.face_msp[f] = if l == 1 { 0.4 } else { 1.0 };
        }
        let deg = 0.1f64.to_radians();
        let kept = merge_flat_boundaries(&s, &ts, &thick, &all, &halves, deg, 0.5);
        let same_split = (0..s.n_faces()).all(|f| (kept[f] == kept[0]) == (halves[f] == halves[0]));
        assert!(same_split, "a 60 % step keeps the halves apart");
        let merged = merge_flat_boundaries(&s, &ts, &thick, &all, &halves, deg, 0.7);
        assert!(
            merged.iter().all(|&l| l == 0),
            "a 60 % step below a 70 % exception"
        );
    }
}
