//! Max-flow / min-cut (Dinic) on a small undirected face graph, with the
//! hybrid capacity of Eq. 4.4.

use super::Field;
use crate::mesh::{Mesh, Topology, NONE};
use std::collections::VecDeque;

/// An undirected graph with capacities, plus terminal links.
pub struct FlowGraph {
    n: usize,
    head: Vec<usize>,
    next: Vec<usize>,
    to: Vec<usize>,
    cap: Vec<f64>,
}

const NIL: usize = usize::MAX;

impl FlowGraph {
    /// `n` nodes; the source is node `n`, the sink `n + 1`.
    pub fn new(n: usize) -> Self {
        FlowGraph {
            n: n + 2,
            head: vec![NIL; n + 2],
            next: Vec::new(),
            to: Vec::new(),
            cap: Vec::new(),
        }
    }
    pub fn source(&self) -> usize {
        self.n - 2
    }
    pub fn sink(&self) -> usize {
        self.n - 1
    }
    fn arc(&mut self, a: usize, b: usize, c: f64) {
        self.to.push(b);
        self.cap.push(c);
        self.next.push(self.head[a]);
        self.head[a] = self.to.len() - 1;
    }
    /// An undirected edge of capacity `c` (both directions).
    pub fn edge(&mut self, a: usize, b: usize, c: f64) {
        self.arc(a, b, c);
        self.arc(b, a, c);
    }
    /// A directed arc of capacity `c` with its zero-capacity reverse.
    pub fn terminal(&mut self, a: usize, b: usize, c: f64) {
        self.arc(a, b, c);
        self.arc(b, a, 0.0);
    }

    /// Runs max-flow; returns for every node whether it is on the source side
    /// of a minimum cut.
    pub fn min_cut(mut self) -> Vec<bool> {
        let (s, t) = (self.source(), self.sink());
        let mut level = vec![0usize; self.n];
        let mut it = vec![NIL; self.n];
        let mut q = VecDeque::new();
        loop {
            // BFS levels, up to the sink's: a node at or beyond it is a dead
            // end of the level graph either way, so the paths found are the
            // same ones.
            level.iter_mut().for_each(|l| *l = usize::MAX);
            level[s] = 0;
            q.clear();
            q.push_back(s);
            while let Some(v) = q.pop_front() {
                if level[v] >= level[t] {
                    break;
                }
                let mut e = self.head[v];
                while e != NIL {
                    if self.cap[e] > 1e-12 && level[self.to[e]] == usize::MAX {
                        level[self.to[e]] = level[v] + 1;
                        q.push_back(self.to[e]);
                    }
                    e = self.next[e];
                }
            }
            if level[t] == usize::MAX {
                break;
            }
            it.copy_from_slice(&self.head);
            while self.augment(s, t, f64::INFINITY, &level, &mut it) > 0.0 {}
        }
        // Source side: reachable in the residual graph.
        let mut side = vec![false; self.n];
        side[s] = true;
        q.clear();
        q.push_back(s);
        while let Some(v) = q.pop_front() {
            let mut e = self.head[v];
            while e != NIL {
                if self.cap[e] > 1e-12 && !side[self.to[e]] {
                    side[self.to[e]] = true;
                    q.push_back(self.to[e]);
                }
                e = self.next[e];
            }
        }
        side.truncate(self.n - 2);
        side
    }

    fn augment(&mut self, v: usize, t: usize, f: f64, level: &[usize], it: &mut [usize]) -> f64 {
        if v == t {
            return f;
        }
        while it[v] != NIL {
            let e = it[v];
            let u = self.to[e];
            if self.cap[e] > 1e-12 && level[u] == level[v] + 1 {
                let d = self.augment(u, t, f.min(self.cap[e]), level, it);
                if d > 0.0 {
                    self.cap[e] -= d;
                    self.cap[e ^ 1] += d;
                    return d;
                }
            }
            it[v] = self.next[e];
        }
        0.0
    }
}

/// Hybrid capacity between adjacent faces (Eq. 4.4).
fn capacity(
    mesh: &Mesh,
    field: &Field,
    f: usize,
    g: usize,
    edge_len: f64,
    avg: (f64, f64, f64),
) -> f64 {
    let (theta_avg, dmsp_avg, e_avg) = avg;
    let theta = dihedral(mesh, field, f, g);
    let dmsp = (field.face_msp[f] - field.face_msp[g]).abs();
    1.0 / (1.0 + (theta / theta_avg).powi(2) + dmsp / dmsp_avg + 2.0 * edge_len / e_avg)
}

/// Angle between face normals, full for concave edges and damped (×0.2) for
/// convex ones, so cuts prefer concave creases.
fn dihedral(mesh: &Mesh, field: &Field, f: usize, g: usize) -> f64 {
    let (angle, concave) = bend(mesh, field, f, g);
    if concave {
        angle
    } else {
        0.2 * angle
    }
}

/// The angle between the normals of adjacent faces `f` and `g`, and whether
/// the edge between them is concave (`g` bends towards `f`'s outside).
pub(crate) fn bend(mesh: &Mesh, field: &Field, f: usize, g: usize) -> (f64, bool) {
    let (nf, ng) = (field.normals[f], field.normals[g]);
    let angle = nf.dot(ng).clamp(-1.0, 1.0).acos();
    let [a, b, c] = mesh.corners(g);
    let cg = (a + b + c) / 3.0;
    let [p, q, r] = mesh.corners(f);
    let cf = (p + q + r) / 3.0;
    (angle, (cg - cf).dot(nf) > 0.0)
}

pub(crate) fn averages(
    mesh: &Mesh,
    topo: &Topology,
    field: &Field,
    mask: &[bool],
) -> (f64, f64, f64) {
    let (mut t, mut d, mut e, mut n) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (ei, ends) in topo.edges.iter().enumerate() {
        let fs = topo.edge_faces(ei);
        if fs.len() != 2 || !mask[fs[0] as usize] || !mask[fs[1] as usize] {
            continue;
        }
        t += dihedral(mesh, field, fs[0] as usize, fs[1] as usize);
        d += (field.face_msp[fs[0] as usize] - field.face_msp[fs[1] as usize]).abs();
        e += (mesh.positions[ends[0] as usize] - mesh.positions[ends[1] as usize]).length();
        n += 1.0;
    }
    let n = n.max(1.0);
    ((t / n).max(1e-9), (d / n).max(1e-12), (e / n).max(1e-12))
}

/// Min cut of `faces` between part `p` (source) and all other parts (sink).
pub(crate) fn cut(
    mesh: &Mesh,
    topo: &Topology,
    field: &Field,
    faces: &[usize],
    part: &[u32],
    p: u32,
    avg: (f64, f64, f64),
) -> Vec<bool> {
    let index: rustc_hash::FxHashMap<usize, usize> =
        faces.iter().enumerate().map(|(i, &f)| (f, i)).collect();
    let mut g = FlowGraph::new(faces.len());
    let (s, t) = (g.source(), g.sink());
    for (i, &f) in faces.iter().enumerate() {
        for side in 0..3 {
            let nb = topo.face_neighbors[f][side];
            if nb == NONE {
                continue;
            }
            if let Some(&j) = index.get(&(nb as usize)) {
                // Each inner edge once, from its lower end.
                if i < j {
                    let e = topo.edges[topo.face_edges[f][side] as usize];
                    let len =
                        (mesh.positions[e[0] as usize] - mesh.positions[e[1] as usize]).length();
                    g.edge(i, j, capacity(mesh, field, f, nb as usize, len, avg));
                }
            } else if part[nb as usize] == p {
                g.terminal(s, i, f64::INFINITY);
            } else if part[nb as usize] != NONE {
                g.terminal(i, t, f64::INFINITY);
            }
        }
    }
    g.min_cut()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cuts_the_weakest_link_of_a_chain() {
        // s - 0 -(5)- 1 -(1)- 2 -(5)- 3 - t : the cut is between 1 and 2.
        let mut g = FlowGraph::new(4);
        let (s, t) = (g.source(), g.sink());
        g.terminal(s, 0, f64::INFINITY);
        g.terminal(3, t, f64::INFINITY);
        g.edge(0, 1, 5.0);
        g.edge(1, 2, 1.0);
        g.edge(2, 3, 5.0);
        assert_eq!(g.min_cut(), vec![true, true, false, false]);
    }
}
