//! Local refinement (thesis §6.5): move the active cut of the vertex
//! hierarchy down at selected vertices (vertex splits) and up elsewhere
//! (collapses of the cheapest ready pairs), keeping the face count.
//!
//! The cut is the set of applied collapses, kept closed under the
//! dependencies recorded in the [`Sequence`] (Kim & Lee 2001 style): a split
//! first splits every applied collapse that depends on it, a collapse is
//! ready only when all it depends on is applied. Splits the user asked for
//! are pinned, so no later compensation collapses them again, and the
//! children's costs are adjusted with Eq. 6.4 so that a refined subtree keeps
//! the magnitude of its parent when refinement continues there.

use super::progressive::{Extracted, Sequence};
use super::weighting::adjust_split_costs;

/// An active cut over a sequence.
pub struct ActiveCut<'a> {
    seq: &'a Sequence,
    applied: Vec<bool>,
    pinned: Vec<bool>,
    /// Adjusted cost per collapse (Eq. 6.4), initially the recorded cost.
    pub cost: Vec<f64>,
    dependents_start: Vec<u32>,
    dependents: Vec<u32>,
    faces: usize,
}

impl<'a> ActiveCut<'a> {
    /// The cut after the first `k` collapses.
    pub fn new(seq: &'a Sequence, k: usize) -> Self {
        let m = seq.len();
        let mut count = vec![0u32; m + 1];
        for s in 0..m {
            for &d in seq.deps(s) {
                count[d as usize + 1] += 1;
            }
        }
        for i in 0..m {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut dependents = vec![0u32; seq.deps.len()];
        for s in 0..m {
            for &d in seq.deps(s) {
                dependents[fill[d as usize] as usize] = s as u32;
                fill[d as usize] += 1;
            }
        }
        ActiveCut {
            seq,
            applied: (0..m).map(|s| s < k).collect(),
            pinned: vec![false; m],
            cost: seq.collapses.iter().map(|c| c.cost).collect(),
            dependents_start: count,
            dependents,
            faces: seq.faces_after(k),
        }
    }

    pub fn faces(&self) -> usize {
        self.faces
    }

    pub fn is_applied(&self, s: usize) -> bool {
        self.applied[s]
    }

    pub fn is_pinned(&self, s: usize) -> bool {
        self.pinned[s]
    }

    fn dependents(&self, s: usize) -> &[u32] {
        &self.dependents[self.dependents_start[s] as usize..self.dependents_start[s + 1] as usize]
    }

    /// Undoes collapse `s` and, first, everything applied that depends on it.
    /// Returns the number of splits done.
    pub fn split(&mut self, s: usize) -> usize {
        let mut done = 0;
        let mut stack = vec![s];
        while let Some(&x) = stack.last() {
            if !self.applied[x] {
                stack.pop();
                continue;
            }
            let pending = self
                .dependents(x)
                .iter()
                .map(|&d| d as usize)
                .find(|&d| self.applied[d]);
            match pending {
                Some(d) => stack.push(d),
                None => {
                    self.applied[x] = false;
                    self.faces += self.seq.faces_removed(x);
                    done += 1;
                    stack.pop();
                }
            }
        }
        done
    }

    /// Whether collapse `s` can be applied now.
    pub fn ready(&self, s: usize) -> bool {
        !self.applied[s] && self.seq.deps(s).iter().all(|&d| self.applied[d as usize])
    }

    /// The current representative (active vertex) of every original vertex.
    pub fn representatives(&self) -> Vec<u32> {
        let mut rep: Vec<u32> = (0..self.seq.n_vertices() as u32).collect();
        for (s, c) in self.seq.collapses.iter().enumerate().rev() {
            if self.applied[s] {
                rep[c.removed as usize] = rep[c.kept as usize];
            }
        }
        rep
    }

    /// Splits up to `splits` active vertices whose subtree holds a selected
    /// original vertex, most costly first, pinning them and adjusting the
    /// children's costs (Eq. 6.4); then collapses the cheapest ready,
    /// unpinned pairs until the face count is back to at most what it was.
    /// Returns the number of user splits done.
    pub fn refine(&mut self, selected: &[u32], splits: usize) -> usize {
        let target = self.faces;
        let m = self.seq.len();
        let mut done = 0;
        // Index: for each vertex, the collapses that keep it, ascending.
        let mut kept_by: Vec<Vec<u32>> = vec![Vec::new(); self.seq.n_vertices()];
        for (s, c) in self.seq.collapses.iter().enumerate() {
            kept_by[c.kept as usize].push(s as u32);
        }
        let last_applied_into = |cut: &ActiveCut, v: u32| -> Option<usize> {
            kept_by[v as usize]
                .iter()
                .rev()
                .map(|&s| s as usize)
                .find(|&s| cut.applied[s])
        };
        while done < splits {
            let rep = self.representatives();
            let mut best: Option<(f64, usize)> = None;
            let mut seen = std::collections::HashSet::new();
            for &x in selected {
                let a = rep[x as usize];
                if !seen.insert(a) {
                    continue;
                }
                if let Some(s) = last_applied_into(self, a) {
                    if best.is_none_or(|(c, b)| self.cost[s] > c || (self.cost[s] == c && s > b)) {
                        best = Some((self.cost[s], s));
                    }
                }
            }
            let Some((c_v, s)) = best else { break };
            self.split(s);
            self.pinned[s] = true;
            done += 1;
            // Eq. 6.4 on the two children: the next split of `kept` and of `removed`.
            let c = self.seq.collapses[s];
            let s1 = last_applied_into(self, c.kept);
            let s2 = last_applied_into(self, c.removed);
            let c1 = s1.map_or(0.0, |x| self.cost[x]);
            let c2 = s2.map_or(0.0, |x| self.cost[x]);
            let (n1, n2) = adjust_split_costs(c_v, c1, c2);
            if let Some(x) = s1 {
                self.cost[x] = n1;
            }
            if let Some(x) = s2 {
                self.cost[x] = n2;
            }
        }
        // Compensate: cheapest ready unpinned collapses until the face count is back.
        if self.faces > target {
            let mut order: Vec<usize> = (0..m)
                .filter(|&s| !self.applied[s] && !self.pinned[s])
                .collect();
            order.sort_by(|&a, &b| self.cost[a].total_cmp(&self.cost[b]).then(a.cmp(&b)));
            let mut progress = true;
            while self.faces > target && progress {
                progress = false;
                for &s in &order {
                    if self.faces <= target {
                        break;
                    }
                    if self.ready(s) {
                        self.applied[s] = true;
                        self.faces -= self.seq.faces_removed(s);
                        progress = true;
                        break;
                    }
                }
            }
        }
        done
    }

    /// The mesh of the current cut.
    pub fn extract(&self) -> Extracted {
        self.seq.extract_with(|s| self.applied[s as usize])
    }
}
