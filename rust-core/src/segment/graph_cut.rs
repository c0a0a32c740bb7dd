//! Max-flow / min-cut (Dinic) on a small undirected face graph, with the
//! hybrid capacity of Eq. 4.4.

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
        loop {
            // BFS levels
            level.iter_mut().for_each(|l| *l = usize::MAX);
            level[s] = 0;
            let mut q = VecDeque::from([s]);
            while let Some(v) = q.pop_front() {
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
        let mut q = VecDeque::from([s]);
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
