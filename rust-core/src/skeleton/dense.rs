//! Dense nodes: pruned nodes put back along the kept edges they lie along,
//! a given fraction of each edge's candidates, so a node stands for about
//! `1 / fraction` surface vertices at any resolution (METHOD.md §3).

use super::branches::Graph;
use super::grid::EdgeGrid;
use crate::mesh::Vec3;

/// Dense nodes (thesis §5.2.5): pruned nodes that lie along a kept edge —
/// projection inside the segment, within the ball radius interpolated
/// between its ends, the nearest such edge — are put back on that edge, and
/// each added node moves onto its edge (at its own slice centroid the chain
/// zigzagged by up to a ball radius; `pos` is updated). Returns nodes added.
///
/// Of the `n` candidates of an edge, `round(fraction · n)` go back, evenly
/// spread over them in order along the edge, so that a dense node stands for
/// about `1 / fraction` surface vertices at any resolution; none closer than
/// `min_gap` to the previous node or to the edge's far end.
///
/// Any kept edge qualifies, not only the edges of the junction a node was
/// pruned into: a hair's nodes often lie along the core path a few
/// junctions away (the 29 k armadillo keeps 10.5 % of its vertices instead
/// of 6.3 %, README).
pub fn densify(
    g: &mut Graph,
    pos: &mut [Vec3],
    radius: &[f64],
    fraction: f64,
    min_gap: f64,
) -> usize {
    use rayon::prelude::*;
    let n = g.adj.len();
    // Sorted, so that exact ties go to the same edge whatever the set order.
    let kept_edges = g.edges();
    // The nearest kept edge along which each pruned node lies: (t from a,
    // edge); equal distances go to the first edge in sorted order. Only the
    // edges whose inflated boxes meet the node's cell can hold it.
    let grid = EdgeGrid::new(&kept_edges, pos, radius);
    let along: Vec<Option<(f64, (u32, u32))>> = (0..n)
        .into_par_iter()
        .map(|v| {
            if g.alive[v] {
                return None;
            }
            let pv = pos[v];
            let mut best: Option<(f64, u32, f64)> = None;
            for i in grid.candidates(pv) {
                let (a, b) = kept_edges[i as usize];
                let (pa, pb) = (pos[a as usize], pos[b as usize]);
                let d = pb - pa;
                let l2 = d.length_squared();
                if l2 <= 0.0 {
                    continue;
                }
                let t = (pv - pa).dot(d) / l2;
                if t <= 0.0 || t >= 1.0 {
                    continue;
                }
                let dist = pv.distance(pa + d * t);
                let r = (1.0 - t) * radius[a as usize] + t * radius[b as usize];
                if dist <= r && best.is_none_or(|x| (dist, i) < (x.0, x.1)) {
                    best = Some((dist, i, t));
                }
            }
            best.map(|(_, i, t)| (t, kept_edges[i as usize]))
        })
        .collect();
    // Candidates per undirected kept edge (a < b): (t from a, node).
    let mut per_edge: rustc_hash::FxHashMap<(u32, u32), Vec<(f64, u32)>> = Default::default();
    for (v, c) in along.into_iter().enumerate() {
        if let Some((t, ab)) = c {
            per_edge.entry(ab).or_default().push((t, v as u32));
        }
    }
    let mut keys: Vec<(u32, u32)> = per_edge.keys().copied().collect();
    keys.sort_unstable();
    let mut added = 0;
    let mut on_edge = Vec::new();
    for (a, b) in keys {
        let mut c = per_edge.remove(&(a, b)).unwrap_or_default();
        c.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let (pa, pb) = (pos[a as usize], pos[b as usize]);
        let len = pa.distance(pb);
        let mut chosen = Vec::new();
        let mut last = 0.0;
        let k = (fraction * c.len() as f64).round() as usize;
        for i in 0..k {
            let (t, v) = c[((i as f64 + 0.5) * c.len() as f64 / k as f64) as usize];
            if (t - last) * len >= min_gap && (1.0 - t) * len >= min_gap {
                chosen.push((t, v));
                last = t;
            }
        }
        if chosen.is_empty() {
            continue;
        }
        g.adj[a as usize].remove(&b);
        g.adj[b as usize].remove(&a);
        let mut prev = a;
        for &(t, v) in &chosen {
            on_edge.push((v, pa + (pb - pa) * t));
            g.alive[v as usize] = true;
            g.adj[prev as usize].insert(v);
            g.adj[v as usize].insert(prev);
            prev = v;
            added += 1;
        }
        g.adj[prev as usize].insert(b);
        g.adj[b as usize].insert(prev);
    }
    for (v, p) in on_edge {
        pos[v as usize] = p;
    }
    added
}
