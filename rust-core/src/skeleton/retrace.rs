//! Chains re-drawn over the shrunk surface: tree chains retraced by their
//! shortest surface path and smoothed over one ball radius, long edges and
//! cycle edges re-embedded along the surface, the graph's topology and its
//! cycles' homology classes unchanged.

use super::branches::{decompose, Graph};
use super::paths::{OrdF, Search};
use crate::mesh::Vec3;

/// Retraces the tree chains (junction–junction and junction–tip chains that
/// are bridges: no cycle runs through them) along the shrunk surface. The
/// degeneration's flips leave edges between distant vertices, so after
/// branch removal a chain is a few long chords zigzagging across the shape
/// (drawn, a tangle). Each such chain, in decomposition order, is replaced by
/// the shortest path between its ends over the surface edges, measured
/// between shrunk positions (the shrunk surface is curve-like: a limb's
/// cross-sections are at their centroids), through vertices that are not
/// nodes of another chain nor on an earlier new path — when that path is
/// shorter than the chain. The path's vertices become degree-2 nodes, the
/// chain's old interior nodes are pruned. The graph's topology is unchanged
/// (a path replaces a path), so cycle rank and branch structure stay.
/// Returns the number of chains retraced.
pub fn retrace_chains(
    g: &mut Graph,
    pos: &[Vec3],
    radius: &[f64],
    surface_adj: &[Vec<u32>],
) -> usize {
    use std::cmp::Reverse;
    let n = g.adj.len();
    let edges = g.edges();
    let bridge = super::edge_swap::bridges(n, &edges);
    // A chain is a bridge chain when its first edge is a bridge (all its
    // edges then are).
    let is_bridge = |a: u32, b: u32| {
        edges
            .binary_search(&(a.min(b), a.max(b)))
            .is_ok_and(|i| bridge[i])
    };
    let chains: Vec<Vec<u32>> = decompose(g)
        .into_iter()
        .filter(|c| c.len() >= 2 && is_bridge(c[0], c[1]))
        .collect();
    let path_len = |c: &[u32]| -> f64 {
        c.windows(2)
            .map(|w| pos[w[0] as usize].distance(pos[w[1] as usize]))
            .sum()
    };
    let mut used = vec![false; n];
    let mut own = vec![false; n];
    let mut search = Search::new(n);
    let mut done = 0;
    for chain in chains {
        // Still intact: an earlier retrace changed only its own chain and
        // vertices no chain held.
        let (u, v) = (chain[0], chain[chain.len() - 1]);
        // A chain with a chord (an edge longer than its ends' ball
        // diameters: it may cut across the shape) takes any path within 6×
        // its length; any other chain only a shorter one.
        let chord = chain.windows(2).any(|w| {
            let (a, b) = (w[0] as usize, w[1] as usize);
            pos[a].distance(pos[b]) > radius[a] + radius[b]
        });
        let old = path_len(&chain);
        let limit = if chord { 6.0 * old } else { old };
        for &x in &chain[1..chain.len() - 1] {
            own[x as usize] = true;
        }
        search.start(u);
        let pv = pos[v as usize];
        let mut heap = std::collections::BinaryHeap::new();
        heap.push(Reverse((OrdF(pos[u as usize].distance(pv)), OrdF(0.0), u)));
        let mut found = false;
        while let Some(Reverse((_, OrdF(d), x))) = heap.pop() {
            if d > search.dist[x as usize] {
                continue;
            }
            if x == v {
                found = true;
                break;
            }
            for &y in &surface_adj[x as usize] {
                let free = !used[y as usize] && (!g.alive[y as usize] || own[y as usize]);
                if !(y == v || free) {
                    continue;
                }
                let nd = d + pos[x as usize].distance(pos[y as usize]);
                if nd < limit && search.relax(y, nd, x) {
                    heap.push(Reverse((
                        OrdF(nd + pos[y as usize].distance(pv)),
                        OrdF(nd),
                        y,
                    )));
                }
            }
        }
        for &x in &chain[1..chain.len() - 1] {
            own[x as usize] = false;
        }
        let Some(path) = found.then(|| search.path(u, v)).flatten() else {
            continue;
        };
        g.splice(&chain, &path, &mut used);
        done += 1;
    }
    done
}

/// Smooths every chain's interior nodes along the chain: each moves to the
/// mean position of the chain nodes within one ball radius of arc length
/// (its own radius), the chain's ends fixed. The shrunk positions a retraced
/// path runs through jitter across a part's core; this keeps the curve and
/// removes the jitter. Positions of nodes only; the graph is unchanged.
pub fn smooth_chains(g: &Graph, pos: &mut [Vec3], radius: &[f64]) {
    for chain in decompose(g) {
        if chain.len() < 3 {
            continue;
        }
        let p: Vec<Vec3> = chain.iter().map(|&x| pos[x as usize]).collect();
        let mut s = vec![0.0; p.len()];
        for i in 1..p.len() {
            s[i] = s[i - 1] + p[i].distance(p[i - 1]);
        }
        let mut sum = vec![Vec3::ZERO; p.len() + 1];
        for i in 0..p.len() {
            sum[i + 1] = sum[i] + p[i];
        }
        let (mut lo, mut hi) = (0usize, 0usize);
        for i in 1..p.len() - 1 {
            let h = radius[chain[i] as usize];
            while s[lo] < s[i] - h {
                lo += 1;
            }
            hi = hi.max(i);
            while hi + 1 < p.len() && s[hi + 1] <= s[i] + h {
                hi += 1;
            }
            pos[chain[i] as usize] = (sum[hi + 1] - sum[lo]) / (hi + 1 - lo) as f64;
        }
    }
}

/// Re-embeds long edges along the shrunk surface: an edge `uv` longer than
/// `factor` × the mean of its end radii (a flip chord that may cut across the
/// shape) is replaced by the shortest path from `u` to `v` over the surface
/// edges through pruned vertices only (each used once), which then become
/// degree-2 nodes. The graph's topology is unchanged (a path replaces an
/// edge); an edge without such a path within 6× its length stays. Returns
/// the number of edges re-embedded.
pub fn reembed(
    g: &mut Graph,
    pos: &[Vec3],
    radius: &[f64],
    surface_adj: &[Vec<u32>],
    factor: f64,
) -> usize {
    use std::cmp::Reverse;
    let n = g.adj.len();
    let mut long: Vec<(u32, u32)> = Vec::new();
    for u in 0..n as u32 {
        if !g.alive[u as usize] {
            continue;
        }
        for &v in &g.adj[u as usize] {
            if u < v {
                let l = pos[u as usize].distance(pos[v as usize]);
                if l > factor * 0.5 * (radius[u as usize] + radius[v as usize]) {
                    long.push((u, v));
                }
            }
        }
    }
    long.sort_unstable();
    let mut used = vec![false; n];
    let mut search = Search::new(n);
    let mut done = 0;
    for (u, v) in long {
        let budget = 6.0 * pos[u as usize].distance(pos[v as usize]);
        search.start(u);
        let mut heap = std::collections::BinaryHeap::new();
        heap.push(Reverse((OrdF(0.0), u)));
        let mut found = false;
        while let Some(Reverse((OrdF(d), x))) = heap.pop() {
            if d > search.dist[x as usize] || d > budget {
                continue;
            }
            if x == v {
                found = true;
                break;
            }
            for &y in &surface_adj[x as usize] {
                let ok = y == v || (!g.alive[y as usize] && !used[y as usize]);
                if !ok {
                    continue;
                }
                let nd = d + pos[x as usize].distance(pos[y as usize]);
                if search.relax(y, nd, x) {
                    heap.push(Reverse((OrdF(nd), y)));
                }
            }
        }
        let Some(path) = found.then(|| search.path(u, v)).flatten() else {
            continue;
        };
        if path.len() < 3 {
            continue;
        }
        g.splice(&[u, v], &path, &mut used);
        done += 1;
    }
    done
}

/// Re-embeds the cycle edges whose straight segment shows the wrong loop.
///
/// A swap edge `uv` stands for a path in the solid, and on a cycle of the
/// skeleton its homotopy class matters: the GF(2) cocycle word `edge_word(u,
/// v)` (the words the swaps carry, in the basis the cuts left) says which
/// handles it goes around. Where the shrunk surface has collapsed a whole
/// cross-section to one point (fertility 36 k, README), a cycle can consist
/// of short edges between vertices of one collapsed ring whose words go
/// around the handles: drawn straight, the cycle is a dot. Each edge on a
/// cycle (not a bridge) gets the shortest surface path from `u` to `v`
/// through pruned, unused vertices whose word (the sum of `surface_word`
/// over its edges) equals the edge's — the same loop mod 2 — found by
/// A* over (vertex, word) states. For an edge no longer than the sum
/// of its end balls' radii whose path is more than 3× the segment (a loop
/// the segment does not show), the path replaces the edge, its vertices
/// becoming degree-2 nodes. The graph's topology is unchanged.
/// Skipped when the words have more than 10 live bits (1024 states per
/// vertex). Returns the surface edges added.
pub fn reembed_cycles(
    g: &mut Graph,
    pos: &[Vec3],
    radius: &[f64],
    surface_adj: &[Vec<u32>],
    edge_word: impl Fn(u32, u32) -> u64,
    surface_word: impl Fn(u32, u32) -> u64,
) -> Vec<(u32, u32)> {
    use std::cmp::Reverse;
    let n = g.adj.len();
    let edges = g.edges();
    let bridge = super::edge_swap::bridges(n, &edges);
    // Only edges inside their end balls: a longer edge at least shows where
    // it goes, and [`reembed`] treats long chords.
    let short = |&(u, v): &(u32, u32)| {
        pos[u as usize].distance(pos[v as usize]) <= radius[u as usize] + radius[v as usize]
    };
    let cycle: Vec<(u32, u32)> = (edges.iter().zip(&bridge))
        .filter(|(e, b)| !**b && short(e))
        .map(|(e, _)| *e)
        .collect();
    let mut added = Vec::new();
    if cycle.is_empty() {
        return added;
    }
    // Live bits of all words, compacted to 0..bits.
    let raw: Vec<Vec<u64>> = (surface_adj.iter().enumerate())
        .map(|(x, nb)| nb.iter().map(|&y| surface_word(x as u32, y)).collect())
        .collect();
    let mask = (cycle.iter().map(|&(u, v)| edge_word(u, v)))
        .chain(raw.iter().flatten().copied())
        .fold(0u64, |m, w| m | w);
    let bits = mask.count_ones();
    if bits == 0 || bits > 10 {
        return added;
    }
    let compact = |w: u64| {
        let (mut out, mut m, mut i) = (0usize, mask, 0);
        while m != 0 {
            let j = m.trailing_zeros();
            out |= ((w >> j & 1) as usize) << i;
            m &= m - 1;
            i += 1;
        }
        out
    };
    let layers = 1usize << bits;
    let sw: Vec<Vec<usize>> = (raw.iter())
        .map(|ws| ws.iter().map(|&w| compact(w)).collect())
        .collect();
    let mut used = vec![false; n];
    // (distance, previous state) of the states reached: a map, not
    // n × 2^bits arrays (a genus-10 model of 100 k vertices would need GBs).
    let mut state: rustc_hash::FxHashMap<usize, (f64, usize)> = Default::default();
    let dist = |state: &rustc_hash::FxHashMap<usize, (f64, usize)>, k: usize| {
        state.get(&k).map_or(f64::INFINITY, |e| e.0)
    };
    let mut heap = std::collections::BinaryHeap::new();
    for (u, v) in cycle {
        state.clear();
        let target = v as usize * layers + compact(edge_word(u, v));
        let start = u as usize * layers;
        let pv = pos[v as usize];
        let straight = pos[u as usize].distance(pv);
        state.insert(start, (0.0, usize::MAX));
        // A*: the straight distance to v is a consistent lower bound of the
        // rest, so the target pops with its shortest distance, and a path
        // within 3× the segment (no re-embedding) is found early.
        heap.clear();
        // Most searches that find nothing would visit every reachable state
        // first (fertility 36 k: 13 of 22): once a search has reached
        // `DECIDE` states, reachability is decided by linear algebra (a few
        // ms: it walks the whole component), and the search stops if the
        // target cannot be reached. Most searches end before that (with
        // chord deferral a cycle has many short edges, nearly all with a
        // short path: deciding first took neptune's embedding 0.1 → 0.5 s).
        // The result is the same as deciding first.
        const DECIDE: usize = 4096;
        let allowed = |y: u32| !g.alive[y as usize] && !used[y as usize];
        let mut decided = false;
        heap.push(Reverse((OrdF(straight), OrdF(0.0), start)));
        let mut found = false;
        while let Some(Reverse((_, OrdF(d), st))) = heap.pop() {
            if d > dist(&state, st) {
                continue;
            }
            if !decided && state.len() > DECIDE {
                decided = true;
                if !word_reachable(u, v, target % layers, surface_adj, &sw, allowed) {
                    break;
                }
            }
            if st == target {
                found = true;
                break;
            }
            let (x, w) = (st / layers, st % layers);
            if x == v as usize {
                continue; // v in another word: a path ends at v only once
            }
            for (&y, &wy) in surface_adj[x].iter().zip(&sw[x]) {
                if !(y == v || allowed(y)) {
                    continue;
                }
                let next = y as usize * layers + (w ^ wy);
                let nd = d + pos[x].distance(pos[y as usize]);
                if nd < dist(&state, next) {
                    state.insert(next, (nd, st));
                    let f = nd + pos[y as usize].distance(pv);
                    heap.push(Reverse((OrdF(f), OrdF(nd), next)));
                }
            }
        }
        if !found || dist(&state, target) <= 3.0 * straight {
            continue;
        }
        let mut path = vec![target];
        while let Some(&last) = path.last() {
            let p = state.get(&last).map_or(usize::MAX, |e| e.1);
            if last == start || p == usize::MAX {
                break;
            }
            path.push(p);
        }
        let verts: Vec<u32> = path.iter().map(|&st| (st / layers) as u32).collect();
        // A path through a vertex twice (in two words) cannot be a chain.
        let mut seen = std::collections::HashSet::new();
        if path.last() != Some(&start) || !verts.iter().all(|&x| seen.insert(x)) {
            continue;
        }
        g.splice(&[u, v], &verts, &mut used);
        added.extend(verts.windows(2).map(|w| (w[0], w[1])));
    }
    added
}

/// Whether a walk `u → x₁ → … → v` whose inner vertices are all `allowed`
/// (and `u`, `v` not among them) has the GF(2) word `target` (the sum of
/// the compacted surface words `sw` of its edges) — exactly the states
/// [`reembed_cycles`]' search can reach. Within a connected component K of
/// the allowed vertices, with `φ` the word of the BFS-tree path from a root,
/// the walks between two of its vertices x, z have the words
/// `φ(x) ⊕ φ(z) ⊕ span(cycle words of K)`; a walk enters K from u through
/// some edge and leaves it to v through another (or goes u → v directly).
fn word_reachable(
    u: u32,
    v: u32,
    target: usize,
    surface_adj: &[Vec<u32>],
    sw: &[Vec<usize>],
    allowed: impl Fn(u32) -> bool,
) -> bool {
    let edges = |x: u32| {
        surface_adj[x as usize]
            .iter()
            .copied()
            .zip(sw[x as usize].iter().copied())
    };
    if edges(u).any(|(y, w)| y == v && w == target) {
        return true;
    }
    // Per labelled vertex: (component, φ).
    let mut phi: rustc_hash::FxHashMap<u32, (u32, usize)> = Default::default();
    for (cid, (root, _)) in edges(u).enumerate() {
        let cid = cid as u32;
        if !allowed(root) || phi.contains_key(&root) {
            continue;
        }
        // The component of `root`: tree words and a basis of its cycle words
        // (reduced row echelon by leading bit).
        let mut basis: Vec<usize> = Vec::new();
        let reduce = |basis: &[usize], mut w: usize| {
            for &b in basis {
                w = w.min(w ^ b);
            }
            w
        };
        let mut comp = vec![root];
        phi.insert(root, (cid, 0));
        let mut i = 0;
        while i < comp.len() {
            let x = comp[i];
            i += 1;
            let px = phi[&x].1;
            for (y, w) in edges(x) {
                if !allowed(y) {
                    continue;
                }
                match phi.get(&y) {
                    None => {
                        phi.insert(y, (cid, px ^ w));
                        comp.push(y);
                    }
                    Some(&(_, py)) => {
                        let c = reduce(&basis, px ^ py ^ w);
                        if c != 0 {
                            basis.push(c);
                            basis.sort_unstable_by(|a, b| b.cmp(a));
                        }
                    }
                }
            }
        }
        let in_comp = |y: u32| phi.get(&y).filter(|e| e.0 == cid).map(|e| e.1);
        let entries: Vec<usize> = edges(u)
            .filter_map(|(y, w)| in_comp(y).map(|p| p ^ w))
            .collect();
        let exits: Vec<usize> = edges(v)
            .filter_map(|(x, w)| in_comp(x).map(|p| p ^ w))
            .collect();
        for &e in &entries {
            for &x in &exits {
                if reduce(&basis, target ^ e ^ x) == 0 {
                    return true;
                }
            }
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The states a search over (vertex, word) reaches from (u, 0), by
    /// breadth-first search in the product graph: the reference for
    /// [`word_reachable`].
    fn reachable_by_search(
        u: u32,
        v: u32,
        target: usize,
        adj: &[Vec<u32>],
        sw: &[Vec<usize>],
        allowed: &[bool],
        layers: usize,
    ) -> bool {
        let mut seen = vec![false; adj.len() * layers];
        let mut queue = vec![(u, 0usize)];
        seen[u as usize * layers] = true;
        while let Some((x, w)) = queue.pop() {
            if x == v {
                if w == target {
                    return true;
                }
                continue;
            }
            for (&y, &wy) in adj[x as usize].iter().zip(&sw[x as usize]) {
                if y != v && !allowed[y as usize] {
                    continue;
                }
                let s = y as usize * layers + (w ^ wy);
                if !seen[s] {
                    seen[s] = true;
                    queue.push((y, w ^ wy));
                }
            }
        }
        false
    }

    #[test]
    fn word_reachability_equals_the_product_graph_search() {
        let mut raw = crate::xorshift(0x9e37_79b9_7f4a_7c15);
        let mut rnd = move |m: u64| raw() % m;
        let (mut yes, mut no) = (0, 0);
        for _ in 0..400 {
            let n = 4 + rnd(14) as usize;
            let bits = 1 + rnd(4) as u32;
            let layers = 1usize << bits;
            // A random undirected graph with symmetric words.
            let mut adj = vec![Vec::new(); n];
            let mut sw = vec![Vec::new(); n];
            for a in 0..n as u32 {
                for b in a + 1..n as u32 {
                    if rnd(100) < 25 {
                        let w = if rnd(3) == 0 {
                            rnd(layers as u64) as usize
                        } else {
                            0
                        };
                        adj[a as usize].push(b);
                        sw[a as usize].push(w);
                        adj[b as usize].push(a);
                        sw[b as usize].push(w);
                    }
                }
            }
            let allowed: Vec<bool> = (0..n).map(|i| i >= 2 && rnd(5) != 0).collect();
            for target in 0..layers {
                let want = reachable_by_search(0, 1, target, &adj, &sw, &allowed, layers);
                let got = word_reachable(0, 1, target, &adj, &sw, |y| allowed[y as usize]);
                assert_eq!(
                    got, want,
                    "n {n}, target {target}: {adj:?} {sw:?} {allowed:?}"
                );
                if want {
                    yes += 1;
                } else {
                    no += 1;
                }
            }
        }
        assert!(yes > 100 && no > 100, "{yes} reachable, {no} not");
    }
}
