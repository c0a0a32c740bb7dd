//! Final labels: every face labelled, every label one connected patch of
//! at least the minimum size.

use super::Field;
use crate::mesh::{Topology, NONE};
use std::collections::HashMap;

pub(crate) fn fill_unassigned(topo: &Topology, mask: &[bool], part: &mut [u32]) {
    loop {
        let mut changed = false;
        for f in 0..part.len() {
            if !mask[f] || part[f] != NONE {
                continue;
            }
            if let Some(&g) = topo.face_neighbors[f]
                .iter()
                .find(|&&g| g != NONE && mask[g as usize] && part[g as usize] != NONE)
            {
                part[f] = part[g as usize];
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    for f in 0..part.len() {
        if mask[f] && part[f] == NONE {
            part[f] = 0;
        }
    }
}

/// Every label one connected patch of at least `min_area` (and 3 faces):
/// smaller pieces join the neighbour they share the longest border with.
///
/// One piece at a time, the smallest offending first (ties: the piece whose
/// lowest face comes first), into the neighbour with the most shared face
/// sides (ties likewise). The pieces are found once and then merged; a
/// merged piece's area is summed again, in the order a fresh search over it
/// would sum it, only while it may still offend — so the result is the one
/// of searching all pieces again after every merge (a test compares), in
/// one search instead of one per merge (neptune's level 1 made up to 59).
pub(crate) fn clean_labels(
    topo: &Topology,
    field: &Field,
    mask: &[bool],
    part: &[u32],
    min_area: f64,
) -> Vec<u32> {
    let nf = part.len();
    let mut comp = vec![NONE; nf];
    let mut pieces: Vec<Piece> = Vec::new();
    let mut stack = Vec::new();
    // The pieces of equal labels, numbered in face order.
    for s in 0..nf {
        if !mask[s] || comp[s] != NONE {
            continue;
        }
        let n = pieces.len() as u32;
        let mut faces = Vec::new();
        stack.clear();
        stack.push(s);
        comp[s] = n;
        let mut area = 0.0;
        while let Some(f) = stack.pop() {
            area += field.area[f];
            faces.push(f as u32);
            for &g in &topo.face_neighbors[f] {
                if g != NONE
                    && mask[g as usize]
                    && comp[g as usize] == NONE
                    && part[g as usize] == part[f]
                {
                    comp[g as usize] = n;
                    stack.push(g as usize);
                }
            }
        }
        pieces.push(Piece {
            first: s as u32,
            area,
            faces,
        });
    }
    let mut live = pieces.len();
    let offends = |p: &Piece| p.area < min_area || p.faces.len() < 3;
    let mut seen = vec![NONE; nf];
    let mut border: rustc_hash::FxHashMap<u32, usize> = Default::default();
    loop {
        // The smallest offending piece merges into its best neighbour.
        let worst = (0..pieces.len())
            .filter(|&c| pieces[c].is_live() && offends(&pieces[c]))
            .min_by(|&a, &b| {
                (pieces[a].area.total_cmp(&pieces[b].area))
                    .then(pieces[a].first.cmp(&pieces[b].first))
            });
        let Some(w) = worst.filter(|_| live > 1) else {
            break;
        };
        border.clear();
        for &f in &pieces[w].faces {
            for &g in &topo.face_neighbors[f as usize] {
                if g != NONE && mask[g as usize] && comp[g as usize] != w as u32 {
                    *border.entry(comp[g as usize]).or_insert(0) += 1;
                }
            }
        }
        let best = border.iter().max_by(|a, b| {
            a.1.cmp(b.1).then(
                pieces[*b.0 as usize]
                    .first
                    .cmp(&pieces[*a.0 as usize].first),
            )
        });
        let Some((&target, _)) = best else {
            break;
        };
        let t = target as usize;
        let moved = std::mem::take(&mut pieces[w].faces);
        for &f in &moved {
            comp[f as usize] = target;
        }
        live -= 1;
        let first = pieces[w].first.min(pieces[t].first);
        let sum = pieces[t].area + pieces[w].area;
        let p = &mut pieces[t];
        p.faces.extend_from_slice(&moved);
        p.first = first;
        p.area = sum;
        // Far above `min_area`, the sum's order cannot make it offend (and
        // only offending pieces' areas are compared); near it, the area is
        // summed as a search from the piece's first face sums it.
        if p.faces.len() < 3 || sum < min_area * (1.0 + 1e-6) {
            p.area = 0.0;
            stack.clear();
            stack.push(first as usize);
            seen[first as usize] = target;
            while let Some(f) = stack.pop() {
                p.area += field.area[f];
                for &g in &topo.face_neighbors[f] {
                    let g = g as usize;
                    if g != NONE as usize && comp[g] == target && seen[g] != target {
                        seen[g] = target;
                        stack.push(g);
                    }
                }
            }
            for &f in &p.faces {
                seen[f as usize] = NONE;
            }
        }
    }
    // Labels 0.. in the order of each piece's first face.
    let mut order: Vec<usize> = (0..pieces.len()).filter(|&c| pieces[c].is_live()).collect();
    order.sort_unstable_by_key(|&c| pieces[c].first);
    let mut rank = vec![0u32; pieces.len()];
    for (r, &c) in order.iter().enumerate() {
        rank[c] = r as u32;
    }
    (0..nf)
        .map(|f| if mask[f] { rank[comp[f] as usize] } else { 0 })
        .collect()
}

/// A piece of [`clean_labels`]: its lowest face, area and faces (none once
/// it has merged into another).
struct Piece {
    first: u32,
    area: f64,
    faces: Vec<u32>,
}

impl Piece {
    fn is_live(&self) -> bool {
        !self.faces.is_empty()
    }
}

/// Parts narrower than `min_width` — mean width 2·area / boundary length —
/// join the neighbour they share the longest border with, narrowest first:
/// the strips a cut leaves between two parts are no parts (the issue's "no
/// slivers"), however much area they have.
pub(crate) fn merge_slivers(
    mesh: &crate::mesh::Mesh,
    topo: &Topology,
    field: &Field,
    mask: &[bool],
    labels: &[u32],
    min_width: f64,
) -> Vec<u32> {
    use super::salience::{boundary_edges, find, label_count, relabel};
    let k = label_count(mask, labels);
    if k < 2 || min_width <= 0.0 {
        return labels.to_vec();
    }
    let mut area = vec![0.0; k];
    for f in 0..labels.len() {
        if mask[f] {
            area[labels[f] as usize] += field.area[f];
        }
    }
    // Border length per pair of labels.
    let mut border: HashMap<(u32, u32), f64> = HashMap::new();
    for (_, _, len, key) in boundary_edges(mesh, topo, mask, labels) {
        *border.entry(key).or_insert(0.0) += len;
    }
    let mut parent: Vec<u32> = (0..k as u32).collect();
    loop {
        let mut merged: HashMap<(u32, u32), f64> = HashMap::new();
        for (&(a, b), &l) in &border {
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            if ra != rb {
                *merged.entry((ra.min(rb), ra.max(rb))).or_insert(0.0) += l;
            }
        }
        let mut perimeter: HashMap<u32, f64> = HashMap::new();
        for (&(a, b), &l) in &merged {
            *perimeter.entry(a).or_insert(0.0) += l;
            *perimeter.entry(b).or_insert(0.0) += l;
        }
        let narrowest = perimeter
            .iter()
            .map(|(&p, &l)| (2.0 * area[p as usize] / l.max(f64::MIN_POSITIVE), p))
            .filter(|&(w, _)| w < min_width)
            .min_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let Some((_, p)) = narrowest else { break };
        let target = merged
            .iter()
            .filter(|((a, b), _)| *a == p || *b == p)
            .max_by(|x, y| x.1.total_cmp(y.1).then(y.0.cmp(x.0)))
            .map(|(&(a, b), _)| if a == p { b } else { a });
        let Some(t) = target else { break };
        parent[p as usize] = t;
        area[t as usize] += area[p as usize];
        border = merged;
    }
    relabel(mask, labels, &mut parent)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;
    use crate::segment::salience::tests::plain_field;

    /// [`clean_labels`] as first written: every piece searched again after
    /// each merge.
    ///
    /// Every label one connected patch of at least `min_area` (and 3 faces):
    /// smaller pieces join the neighbour they share the longest border with.
    fn clean_labels_reference(
        topo: &Topology,
        field: &Field,
        mask: &[bool],
        part: &[u32],
        min_area: f64,
    ) -> Vec<u32> {
        let nf = part.len();
        let mut lab = part.to_vec();
        loop {
            // components of equal labels
            let mut comp = vec![NONE; nf];
            let mut n = 0u32;
            let mut sizes: Vec<(f64, usize)> = Vec::new();
            for s in 0..nf {
                if !mask[s] || comp[s] != NONE {
                    continue;
                }
                let mut stack = vec![s];
                comp[s] = n;
                let (mut a, mut c) = (0.0, 0);
                while let Some(f) = stack.pop() {
                    a += field.area[f];
                    c += 1;
                    for &g in &topo.face_neighbors[f] {
                        if g != NONE
                            && mask[g as usize]
                            && comp[g as usize] == NONE
                            && lab[g as usize] == lab[f]
                        {
                            comp[g as usize] = n;
                            stack.push(g as usize);
                        }
                    }
                }
                sizes.push((a, c));
                n += 1;
            }
            // the smallest offending component merges into its best neighbour
            let worst = (0..n as usize)
                .filter(|&c| sizes[c].0 < min_area || sizes[c].1 < 3)
                .min_by(|&a, &b| sizes[a].0.total_cmp(&sizes[b].0));
            let Some(w) = worst.filter(|_| n > 1) else {
                let mut dense: HashMap<u32, u32> = HashMap::new();
                let mut out = vec![0u32; nf];
                for f in 0..nf {
                    if mask[f] {
                        let k = dense.len() as u32;
                        out[f] = *dense.entry(comp[f]).or_insert(k);
                    }
                }
                return out;
            };
            let mut border: HashMap<u32, usize> = HashMap::new();
            for f in 0..nf {
                if comp[f] == w as u32 {
                    for &g in &topo.face_neighbors[f] {
                        if g != NONE && mask[g as usize] && comp[g as usize] != w as u32 {
                            *border.entry(comp[g as usize]).or_insert(0) += 1;
                        }
                    }
                }
            }
            let Some((&target, _)) = border.iter().max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))
            else {
                let mut out = vec![0u32; nf];
                for f in 0..nf {
                    if mask[f] {
                        out[f] = comp[f];
                    }
                }
                return out;
            };
            // relabel by component (pieces of one old label stay apart), the
            // offending piece taking its neighbour's
            for f in 0..nf {
                if mask[f] && comp[f] != w as u32 {
                    lab[f] = comp[f];
                }
            }
            for f in 0..nf {
                if comp[f] == w as u32 {
                    lab[f] = target;
                }
            }
        }
    }

    #[test]
    fn merging_found_pieces_equals_searching_again() {
        // Random labels on a bumpy torus: many small pieces, ties of area.
        let mut m = shapes::torus(3.0, 1.0, 48, 24);
        for (i, p) in m.positions.iter_mut().enumerate() {
            *p *= 1.0 + 0.03 * (i as f64 * 0.7).sin();
        }
        let topo = Topology::new(&m);
        let field = plain_field(&m, &topo);
        let nf = m.n_faces();
        let mut rand = crate::xorshift(12345);
        let mut merged_some = false;
        for trial in 0..40 {
            let k = 2 + trial % 7;
            // Blobs: a label per band of faces, with random flips.
            let labels: Vec<u32> = (0..nf)
                .map(|f| {
                    if rand() % 5 == 0 {
                        (rand() % k as u64) as u32
                    } else {
                        ((f * k) / nf) as u32
                    }
                })
                .collect();
            let mask: Vec<bool> = (0..nf).map(|f| trial % 3 != 0 || f % 11 != 0).collect();
            let labels_of = |v: Vec<u32>| v.iter().max().map_or(0, |m| m + 1);
            let pieces = labels_of(clean_labels_reference(&topo, &field, &mask, &labels, -1.0));
            merged_some |= labels_of(clean_labels(&topo, &field, &mask, &labels, 0.4)) < pieces;
            for min_area in [0.0, 0.05, 0.4, 2.0, 1e9] {
                assert_eq!(
                    clean_labels(&topo, &field, &mask, &labels, min_area),
                    clean_labels_reference(&topo, &field, &mask, &labels, min_area),
                    "trial {trial}, min_area {min_area}"
                );
            }
        }
        assert!(merged_some, "no trial merged pieces");
    }

    #[test]
    fn a_strip_between_two_parts_joins_one_of_them() {
        // A cylinder in three bands: below z = 0, the row of faces between
        // z = 0 and 0.25 (a strip one edge wide), and above.
        let m = shapes::cylinder(1.0, 2.0, 32, 8);
        let topo = Topology::new(&m);
        let field = plain_field(&m, &topo);
        let labels: Vec<u32> = (0..m.n_faces())
            .map(|f| {
                let [a, b, c] = m.corners(f);
                let z = (a.z + b.z + c.z) / 3.0;
                if z < 0.0 {
                    0
                } else if z < 0.25 {
                    1
                } else {
                    2
                }
            })
            .collect();
        assert_eq!(labels.iter().filter(|&&l| l == 1).count(), 64);
        let mask = vec![true; m.n_faces()];
        let w = 2.0 * field.mean_edge;
        let out = merge_slivers(&m, &topo, &field, &mask, &labels, w);
        let n = out.iter().copied().max().unwrap() + 1;
        assert_eq!(n, 2, "the strip merges, the halves stay");
        for f in 0..m.n_faces() {
            for g in 0..m.n_faces() {
                if labels[f] != 1 && labels[g] != 1 {
                    assert_eq!(labels[f] == labels[g], out[f] == out[g]);
                }
            }
        }
        assert_eq!(
            merge_slivers(&m, &topo, &field, &mask, &labels, 0.0),
            labels
        );
    }
}
