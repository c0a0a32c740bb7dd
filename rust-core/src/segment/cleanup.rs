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
pub(crate) fn clean_labels(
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
