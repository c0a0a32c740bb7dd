//! The non-manifold simplicial complex the shrunk mesh degenerates in:
//! triangles (duplicates allowed — that is how a pillow exists), edges with
//! their GF(2) cocycle words, the tabu set of removed edges, and the exact
//! Betti numbers used by the tests.
//!
//! Every edge that ever existed owns a *slot* (found from its vertex pair by
//! one hash lookup) holding its word, whether it is present or removed
//! (tabu: removed edges are never created again) and its alive triangles. A
//! swap looks up a handful of edges, each once, and the degeneration keys
//! its per-edge state by slot.

use crate::mesh::Vec3;
use rustc_hash::FxHashMap as HashMap;

/// An undirected vertex pair as one key.
#[inline]
pub fn key(a: u32, b: u32) -> u64 {
    ((a.min(b) as u64) << 32) | a.max(b) as u64
}

#[inline]
pub fn unkey(k: u64) -> (u32, u32) {
    ((k >> 32) as u32, k as u32)
}

fn sorted(mut t: [u32; 3]) -> [u32; 3] {
    t.sort_unstable();
    t
}

/// One edge, present or removed.
#[derive(Clone, Debug, Default)]
struct Edge {
    key: u64,
    word: u64,
    present: bool,
    /// Alive triangles on the edge (two but for pillows and fins: inline).
    tris: smallvec::SmallVec<[u32; 2]>,
}

#[derive(Clone, Debug, Default)]
pub struct Complex {
    pub pos: Vec<Vec3>,
    tris: Vec<[u32; 3]>,
    tri_alive: Vec<bool>,
    /// Edge key → slot in `edges`, for every edge that ever existed.
    slots: HashMap<u64, u32>,
    edges: Vec<Edge>,
    n_present: usize,
    vtri: Vec<Vec<u32>>,
    /// Slots of the present edges at each vertex.
    vedge: Vec<Vec<u32>>,
    pub n_tris: usize,
    /// An optional real 1-cochain carried along (tests: angle about an axis),
    /// stored for the direction min → max of each key.
    pub cochain: Option<HashMap<u64, f64>>,
}

impl Complex {
    /// The complex of a triangle mesh; edge words start at 0.
    pub fn new(pos: Vec<Vec3>, triangles: &[[u32; 3]]) -> Complex {
        let mut c = Complex {
            vtri: vec![Vec::new(); pos.len()],
            vedge: vec![Vec::new(); pos.len()],
            pos,
            ..Default::default()
        };
        for t in triangles {
            for i in 0..3 {
                c.add_edge(t[i], t[(i + 1) % 3], 0);
            }
            c.add_tri(t[0], t[1], t[2]);
        }
        c
    }

    pub fn n_vertices(&self) -> usize {
        self.pos.len()
    }

    /// The slot of edge ab, present or removed; `None` if it never existed.
    #[inline]
    pub fn slot(&self, a: u32, b: u32) -> Option<u32> {
        self.slots.get(&key(a, b)).copied()
    }

    /// The slot of edge ab, created (not present, no triangles) if new.
    fn slot_or_new(&mut self, k: u64) -> u32 {
        let n = self.edges.len() as u32;
        let s = *self.slots.entry(k).or_insert(n);
        if s == n {
            self.edges.push(Edge {
                key: k,
                ..Default::default()
            });
        }
        s
    }

    /// Number of triangle ids handed out (alive or not).
    #[inline]
    pub fn n_tri_ids(&self) -> usize {
        self.tris.len()
    }

    /// Number of slots (edges that ever existed).
    #[inline]
    pub fn n_slots(&self) -> usize {
        self.edges.len()
    }

    /// The vertex pair key of a slot.
    #[inline]
    pub fn slot_key(&self, s: u32) -> u64 {
        self.edges[s as usize].key
    }

    /// Alive triangles on the edge of a slot.
    #[inline]
    pub fn slot_tris(&self, s: u32) -> &[u32] {
        &self.edges[s as usize].tris
    }

    #[inline]
    pub fn slot_present(&self, s: u32) -> bool {
        self.edges[s as usize].present
    }

    /// The word of a present edge (0 for any other pair).
    pub fn word(&self, a: u32, b: u32) -> u64 {
        match self.slot(a, b) {
            Some(s) if self.slot_present(s) => self.edges[s as usize].word,
            _ => 0,
        }
    }

    /// Sets the words of the given edges (making them present).
    pub fn set_words(&mut self, words: &HashMap<u64, u64>) {
        for (&k, &w) in words {
            let (a, b) = unkey(k);
            self.add_edge(a, b, w);
        }
    }

    /// Applies `f` to every present edge's word.
    pub fn map_words(&mut self, f: impl Fn(u64) -> u64) {
        for e in self.edges.iter_mut().filter(|e| e.present) {
            e.word = f(e.word);
        }
    }

    /// Whether an alive triangle on the edge of slot `s` has corner `a`.
    #[inline]
    pub fn tri_on_slot_with(&self, s: u32, a: u32) -> bool {
        self.slot_tris(s)
            .iter()
            .any(|&t| self.tris[t as usize].contains(&a))
    }

    /// Alive triangles on edge ab.
    pub fn edge_tris(&self, a: u32, b: u32) -> &[u32] {
        self.slot(a, b).map_or(&[], |s| self.slot_tris(s))
    }

    pub fn tri(&self, t: u32) -> [u32; 3] {
        self.tris[t as usize]
    }

    pub fn vertex_tris(&self, v: u32) -> &[u32] {
        &self.vtri[v as usize]
    }

    /// Slots of the present edges at `v`.
    pub fn vertex_edges(&self, v: u32) -> &[u32] {
        &self.vedge[v as usize]
    }

    pub fn add_tri(&mut self, a: u32, b: u32, c: u32) -> u32 {
        let t = sorted([a, b, c]);
        let id = self.tris.len() as u32;
        self.tris.push(t);
        self.tri_alive.push(true);
        for i in 0..3 {
            let k = key(t[i], t[(i + 1) % 3]);
            let s = self.slot_or_new(k);
            debug_assert!(self.edges[s as usize].present, "triangle on a missing edge");
            self.edges[s as usize].tris.push(id);
            self.vtri[t[i] as usize].push(id);
        }
        self.n_tris += 1;
        id
    }

    pub fn remove_tri(&mut self, id: u32) {
        if !self.tri_alive[id as usize] {
            return;
        }
        self.tri_alive[id as usize] = false;
        let t = self.tris[id as usize];
        for i in 0..3 {
            if let Some(s) = self.slot(t[i], t[(i + 1) % 3]) {
                self.edges[s as usize].tris.retain(|x| *x != id);
            }
            self.vtri[t[i] as usize].retain(|&x| x != id);
        }
        self.n_tris -= 1;
    }

    /// Removes a triangle by its corners (one copy).
    pub fn remove_tri_by_corners(&mut self, a: u32, b: u32, c: u32) -> bool {
        let t = sorted([a, b, c]);
        let found = self
            .edge_tris(t[0], t[1])
            .iter()
            .copied()
            .find(|&id| self.tris[id as usize] == t);
        match found {
            Some(id) => {
                self.remove_tri(id);
                true
            }
            None => false,
        }
    }

    /// Removes an edge that no triangle uses and makes it tabu.
    pub fn remove_edge(&mut self, a: u32, b: u32) {
        let k = key(a, b);
        debug_assert!(self.edge_tris(a, b).is_empty());
        let s = self.slot_or_new(k);
        let e = &mut self.edges[s as usize];
        if e.present {
            e.present = false;
            e.word = 0;
            self.n_present -= 1;
            let (a, b) = unkey(k);
            for v in [a, b] {
                self.vedge[v as usize].retain(|&x| x != s);
            }
        }
        if let Some(c) = self.cochain.as_mut() {
            c.remove(&k);
        }
    }

    /// The carried cochain on the oriented edge a → b.
    pub fn cochain_at(&self, a: u32, b: u32) -> f64 {
        let v = self
            .cochain
            .as_ref()
            .and_then(|c| c.get(&key(a, b)).copied())
            .unwrap_or(0.0);
        if a < b {
            v
        } else {
            -v
        }
    }

    /// Makes edge ab present with the given word.
    pub fn add_edge(&mut self, a: u32, b: u32, word: u64) {
        let s = self.slot_or_new(key(a, b));
        let e = &mut self.edges[s as usize];
        e.word = word;
        if !e.present {
            e.present = true;
            self.n_present += 1;
            self.vedge[a as usize].push(s);
            self.vedge[b as usize].push(s);
        }
    }

    /// The present edges, as pairs, sorted.
    pub fn edges(&self) -> Vec<(u32, u32)> {
        let mut e: Vec<(u32, u32)> = Vec::with_capacity(self.n_present);
        e.extend(
            self.edges
                .iter()
                .filter(|e| e.present)
                .map(|e| unkey(e.key)),
        );
        e.sort_unstable();
        e
    }

    /// Alive triangles (sorted corners), in id order.
    pub fn triangles(&self) -> Vec<[u32; 3]> {
        self.tris
            .iter()
            .zip(&self.tri_alive)
            .filter(|(_, &a)| a)
            .map(|(t, _)| *t)
            .collect()
    }

    /// Exact Betti numbers over GF(2): (b0, b1, b2). For tests (O(F·E/64)).
    pub fn betti(&self) -> (usize, usize, usize) {
        let edges = self.edges();
        let index: HashMap<(u32, u32), usize> =
            edges.iter().enumerate().map(|(i, &e)| (e, i)).collect();
        let nv = self.n_vertices();
        // b0 by union-find over the edges.
        let mut parent: Vec<usize> = (0..nv).collect();
        fn find(p: &mut [usize], x: usize) -> usize {
            let mut r = x;
            while p[r] != r {
                r = p[r];
            }
            let mut y = x;
            while p[y] != r {
                let n = p[y];
                p[y] = r;
                y = n;
            }
            r
        }
        for &(a, b) in &edges {
            let (ra, rb) = (find(&mut parent, a as usize), find(&mut parent, b as usize));
            if ra != rb {
                parent[ra] = rb;
            }
        }
        let b0 = (0..nv).filter(|&v| find(&mut parent, v) == v).count();
        // rank of ∂2 by elimination on bitsets of edges.
        let words = edges.len().div_ceil(64);
        let mut pivots: HashMap<usize, Vec<u64>> = HashMap::default();
        let mut rank = 0;
        let tris = self.triangles();
        for t in &tris {
            let mut row = vec![0u64; words];
            for i in 0..3 {
                let (a, b) = (t[i].min(t[(i + 1) % 3]), t[i].max(t[(i + 1) % 3]));
                let j = index[&(a, b)];
                row[j / 64] ^= 1 << (j % 64);
            }
            while let Some(lead) = row
                .iter()
                .enumerate()
                .find(|(_, &w)| w != 0)
                .map(|(i, w)| i * 64 + w.trailing_zeros() as usize)
            {
                match pivots.get(&lead) {
                    Some(p) => {
                        for (x, y) in row.iter_mut().zip(p) {
                            *x ^= y;
                        }
                    }
                    None => {
                        pivots.insert(lead, row);
                        rank += 1;
                        break;
                    }
                }
            }
        }
        let b2 = tris.len() - rank;
        // χ = V − E + F = b0 − b1 + b2
        let b1 = (b0 + b2 + edges.len()) as i64 - nv as i64 - tris.len() as i64;
        (b0, b1.max(0) as usize, b2)
    }
}
