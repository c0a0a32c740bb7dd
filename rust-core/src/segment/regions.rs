//! Segmentation regions (§4.2.1): faces of large MSP gradient, loop closing,
//! and the parts they separate — all within a face mask (the current part).

use crate::mesh::{Topology, NONE};
use std::collections::BinaryHeap;

/// Connected components of the faces where `inside[f]`; `NONE` elsewhere.
pub fn components(topo: &Topology, inside: &[bool]) -> (Vec<u32>, usize) {
    let mut comp = vec![NONE; inside.len()];
    let mut n = 0u32;
    let mut stack = Vec::new();
    for s in 0..inside.len() {
        if !inside[s] || comp[s] != NONE {
            continue;
        }
        comp[s] = n;
        stack.push(s as u32);
        while let Some(f) = stack.pop() {
            for &g in &topo.face_neighbors[f as usize] {
                if g != NONE && inside[g as usize] && comp[g as usize] == NONE {
                    comp[g as usize] = n;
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
