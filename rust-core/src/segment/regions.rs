//! Segmentation regions (§4.2.1): faces of large MSP gradient, loop closing,
//! and the parts they separate — all within a face mask (the current part).

use crate::mesh::{Mesh, Topology, NONE};
use crate::msp;
use std::collections::BinaryHeap;

/// Connected components of the faces where `inside[f]`; `NONE` elsewhere.
pub fn components(topo: &Topology, inside: &[bool]) -> (Vec<u32>, usize) {
    pieces(topo, inside, |_, _| true)
}

/// Connected pieces of the faces where `inside[f]`, neighbours `f`, `g`
/// joining where `same(f, g)`; numbered in face order of their first face,
/// `NONE` outside.
pub(crate) fn pieces(
    topo: &Topology,
    inside: &[bool],
    same: impl Fn(usize, usize) -> bool,
) -> (Vec<u32>, usize) {
    let mut comp = vec![NONE; inside.len()];
    let mut n = 0u32;
    let mut stack = Vec::new();
    for s in 0..inside.len() {
        if !inside[s] || comp[s] != NONE {
            continue;
        }
        comp[s] = n;
        stack.push(s);
        while let Some(f) = stack.pop() {
            for &g in &topo.face_neighbors[f] {
                let g = g as usize;
                if g != NONE as usize && inside[g] && comp[g] == NONE && same(f, g) {
                    comp[g] = n;
                    stack.push(g);
                }
            }
        }
        n += 1;
    }
    (comp, n as usize)
}

/// The threshold τ (Eq. 4.2, METHOD.md §2): the gradient value above which
/// `fraction` of the masked area lies, ignoring faces where `ignore[f]`.
pub fn threshold(grad: &[f64], area: &[f64], mask: &[bool], ignore: &[bool], fraction: f64) -> f64 {
    let mut faces: Vec<usize> = (0..grad.len()).filter(|&f| mask[f] && !ignore[f]).collect();
    faces.sort_by(|&a, &b| grad[b].total_cmp(&grad[a]));
    let total: f64 = faces.iter().map(|&f| area[f]).sum();
    let mut acc = 0.0;
    for &f in &faces {
        acc += area[f];
        if acc >= fraction * total {
            return grad[f];
        }
    }
    f64::INFINITY
}

/// Regions: connected faces above τ inside the mask, pieces under
/// `min_area` dropped, then grown by loop closing: each region takes its
/// neighbouring face of largest gradient until it touches another region or
/// has grown by `cap` faces. Returns a region id per face (`NONE` = none).
pub fn regions(
    topo: &Topology,
    grad: &[f64],
    area: &[f64],
    mask: &[bool],
    tau: f64,
    min_area: f64,
    cap: usize,
) -> Vec<u32> {
    let nf = grad.len();
    let above: Vec<bool> = (0..nf).map(|f| mask[f] && grad[f] > tau).collect();
    let (comp, n) = components(topo, &above);
    let mut sizes = vec![0.0; n];
    for f in 0..nf {
        if comp[f] != NONE {
            sizes[comp[f] as usize] += area[f];
        }
    }
    let mut region: Vec<u32> = comp
        .iter()
        .map(|&c| {
            if c != NONE && sizes[c as usize] >= min_area {
                c
            } else {
                NONE
            }
        })
        .collect();
    // Loop closing: grow every region from its boundary by the largest gradient.
    struct Cand(f64, u32);
    crate::order_from_cmp!(Cand);
    impl Ord for Cand {
        fn cmp(&self, o: &Self) -> std::cmp::Ordering {
            self.0.total_cmp(&o.0).then(o.1.cmp(&self.1))
        }
    }
    for r in 0..n as u32 {
        if sizes[r as usize] < min_area {
            continue;
        }
        let mut heap = BinaryHeap::new();
        for f in 0..nf {
            if region[f] == r {
                for &g in &topo.face_neighbors[f] {
                    if g != NONE && mask[g as usize] && region[g as usize] == NONE {
                        heap.push(Cand(grad[g as usize], g));
                    }
                }
            }
        }
        let mut grown = 0;
        'grow: while let Some(Cand(_, g)) = heap.pop() {
            if region[g as usize] != NONE || grown >= cap {
                if grown >= cap {
                    break;
                }
                continue;
            }
            region[g as usize] = r;
            grown += 1;
            for &h in &topo.face_neighbors[g as usize] {
                if h == NONE || !mask[h as usize] {
                    continue;
                }
                let rh = region[h as usize];
                if rh != NONE && rh != r {
                    break 'grow; // touched another region
                }
                if rh == NONE {
                    heap.push(Cand(grad[h as usize], h));
                }
            }
        }
    }
    // Regions that touch merge.
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn find(p: &mut [u32], x: u32) -> u32 {
        let mut r = x;
        while p[r as usize] != r {
            r = p[r as usize];
        }
        let mut y = x;
        while p[y as usize] != r {
            let nx = p[y as usize];
            p[y as usize] = r;
            y = nx;
        }
        r
    }
    for f in 0..nf {
        if region[f] == NONE {
            continue;
        }
        for &g in &topo.face_neighbors[f] {
            if g != NONE && region[g as usize] != NONE && region[g as usize] != region[f] {
                let (a, b) = (
                    find(&mut parent, region[f]),
                    find(&mut parent, region[g as usize]),
                );
                if a != b {
                    parent[a.max(b) as usize] = a.min(b);
                }
            }
        }
    }
    for r in region.iter_mut() {
        if *r != NONE {
            *r = find(&mut parent, *r);
        }
    }
    region
}

/// Slice closing — see [`close_with_slices`]: the smallest fraction of a
/// slice's faces that must lie in the region for it to count as completing
/// the region's band.
pub(crate) const MIN_SLICE_IN_BAND: f64 = 0.25;

/// See [`close_with_slices`]: the largest MSP, relative to the mask's median
/// vertex MSP, at which a slice outside the band is still taken.
pub(crate) const MAX_NECK_RATIO: f64 = 0.5;

/// The median MSP over the vertices of the masked faces.
fn median_vertex_msp(mesh: &Mesh, field: &super::Field, mask: &[bool]) -> f64 {
    let mut seen = vec![false; field.vertex_msp.len()];
    let mut values = Vec::new();
    for (f, _) in mask.iter().enumerate().filter(|(_, &m)| m) {
        for &v in &mesh.triangles[f] {
            if !std::mem::replace(&mut seen[v as usize], true) {
                values.push(field.vertex_msp[v as usize]);
            }
        }
    }
    if values.is_empty() {
        return 0.0;
    }
    let mid = values.len() / 2;
    *values.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// Slice closing: every region that touches fewer than two parts (the
/// components of the masked faces outside all regions with at least
/// `min_area`) gets the faces of the minimum slice
/// ([`msp::min_slice_faces`], `k` planes) through its vertex of smallest MSP,
/// inside the mask. A partial band of large gradient around a neck then
/// becomes a cut around it.
///
/// A slice with fewer than [`MIN_SLICE_IN_BAND`] of its faces in the region
/// does not complete the band but cuts elsewhere; it is kept only where the
/// vertex is a neck, its MSP at most [`MAX_NECK_RATIO`] times the median
/// vertex MSP of the mask. (Without these two rules, mechanical parts were cut
/// across their flat plates: PSB 321 and 323, 1 − RI 0.011 / 0.044 → 0.11.)
pub(crate) fn close_with_slices(
    mesh: &Mesh,
    topo: &Topology,
    field: &super::Field,
    mask: &[bool],
    region: &mut [u32],
    min_area: f64,
    k: usize,
) {
    let surf = field
        .slice_surface
        .get_or_init(|| msp::SliceSurface::identity(mesh, topo));
    let nf = region.len();
    let outside: Vec<bool> = (0..nf).map(|f| mask[f] && region[f] == NONE).collect();
    let (part, np) = components(topo, &outside);
    let mut area = vec![0.0; np];
    for f in 0..nf {
        if part[f] != NONE {
            area[part[f] as usize] += field.area[f];
        }
    }
    let nr = region
        .iter()
        .filter(|&&r| r != NONE)
        .map(|&r| r as usize + 1)
        .max()
        .unwrap_or(0);
    let mut touched: Vec<Vec<u32>> = vec![Vec::new(); nr];
    let mut thinnest: Vec<(f64, u32)> = vec![(f64::INFINITY, NONE); nr];
    for (f, &r) in region.iter().enumerate() {
        if r == NONE {
            continue;
        }
        for &g in &topo.face_neighbors[f] {
            if g != NONE {
                let p = part[g as usize];
                if p != NONE && area[p as usize] >= min_area && !touched[r as usize].contains(&p) {
                    touched[r as usize].push(p);
                }
            }
        }
        for &v in &mesh.triangles[f] {
            let m = field.vertex_msp[v as usize];
            let t = &mut thinnest[r as usize];
            if m < t.0 || (m == t.0 && v < t.1) {
                *t = (m, v);
            }
        }
    }
    let mut median_msp = None;
    for r in 0..nr {
        if touched[r].len() >= 2 || thinnest[r].1 == NONE {
            continue;
        }
        let Some((_, open, faces)) = msp::min_slice_faces(
            mesh,
            topo,
            surf,
            thinnest[r].1 as usize,
            k,
            16.0 * field.mean_edge,
        ) else {
            continue;
        };
        if open {
            continue;
        }
        // A slice mostly outside the band is taken only across a neck.
        let in_band = faces
            .iter()
            .filter(|&&f| region[f as usize] == r as u32)
            .count();
        if (in_band as f64) < MIN_SLICE_IN_BAND * faces.len() as f64 {
            let median = *median_msp.get_or_insert_with(|| median_vertex_msp(mesh, field, mask));
            if thinnest[r].0 > MAX_NECK_RATIO * median {
                continue;
            }
        }
        for f in faces {
            if mask[f as usize] && region[f as usize] == NONE {
                region[f as usize] = r as u32;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;
    use crate::segment::salience::tests::plain_field;

    #[test]
    fn a_partial_band_is_closed_along_a_slice() {
        // A cylinder; a region = the faces of a half ring at mid-height.
        let m = shapes::cylinder(1.0, 4.0, 32, 16);
        let topo = Topology::new(&m);
        let mut field = plain_field(&m, &topo);
        // The thinnest vertex: on the band, so its slice runs around there.
        let nf = m.n_faces();
        let band = |f: usize| {
            let [a, b, c] = m.corners(f);
            let p = (a + b + c) / 3.0;
            p.z.abs() < 0.2 && p.y > 0.0 && p.x.abs() < 0.99
        };
        let v0 = (0..m.n_vertices())
            .min_by(|&a, &b| {
                let d = |v: usize| m.positions[v].z.abs() + (m.positions[v].y - 1.0).abs();
                d(a).total_cmp(&d(b))
            })
            .unwrap();
        field.vertex_msp[v0] = 0.5;
        let mut region: Vec<u32> = (0..nf).map(|f| if band(f) { 0 } else { NONE }).collect();
        let mask = vec![true; nf];
        let outside = |r: &[u32]| (0..nf).map(|f| r[f] == NONE).collect::<Vec<_>>();
        assert_eq!(
            components(&topo, &outside(&region)).1,
            1,
            "half a ring splits nothing"
        );
        let close = |region: &mut [u32]| {
            close_with_slices(&m, &topo, &field, &mask, region, 0.01 * field.total_area, 8)
        };
        close(&mut region);
        let (_, n) = components(&topo, &outside(&region));
        assert_eq!(n, 2, "closed along the slice: two parts");
        // Only faces the slice crosses were added: a thin ring.
        let added = (0..nf).filter(|&f| region[f] == 0 && !band(f)).count();
        assert!(added > 0 && added <= 4 * 32, "{added} faces added");
        // A region that already separates is left alone.
        let before = region.clone();
        close(&mut region);
        assert_eq!(region, before);
    }

    #[test]
    fn a_slice_outside_a_small_patch_is_taken_only_across_a_neck() {
        // A patch of a few faces: the ring through its vertex lies mostly
        // outside it, so it is taken only if that vertex is a neck.
        let m = shapes::cylinder(1.0, 4.0, 32, 16);
        let topo = Topology::new(&m);
        let nf = m.n_faces();
        let patch = |f: usize| {
            let [a, b, c] = m.corners(f);
            let p = (a + b + c) / 3.0;
            p.z.abs() < 0.2 && p.y > 0.95
        };
        let v0 = (0..m.n_vertices())
            .min_by(|&a, &b| {
                let d = |v: usize| m.positions[v].z.abs() + (m.positions[v].y - 1.0).abs();
                d(a).total_cmp(&d(b))
            })
            .unwrap();
        let mask = vec![true; nf];
        let run = |msp_v0: f64| {
            let mut field = plain_field(&m, &topo);
            field.vertex_msp[v0] = msp_v0;
            let mut region: Vec<u32> = (0..nf).map(|f| if patch(f) { 0 } else { NONE }).collect();
            close_with_slices(
                &m,
                &topo,
                &field,
                &mask,
                &mut region,
                0.01 * field.total_area,
                8,
            );
            (0..nf).filter(|&f| region[f] == 0 && !patch(f)).count()
        };
        let patch_faces = (0..nf).filter(|&f| patch(f)).count();
        assert!(
            patch_faces > 0 && (patch_faces as f64) < 0.25 * 64.0,
            "{patch_faces}"
        );
        assert!(run(0.4) > 0, "a neck (0.4 × the median MSP): closed");
        assert_eq!(run(0.8), 0, "not a neck: left alone");
    }
}
