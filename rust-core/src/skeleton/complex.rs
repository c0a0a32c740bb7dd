//! The non-manifold simplicial complex the shrunk mesh degenerates in:
//! triangles (duplicates allowed — that is how a pillow exists), edges with
//! their GF(2) cocycle words, the tabu set of removed edges, and the exact
//! Betti numbers used by the tests.

use crate::mesh::Vec3;
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};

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

#[derive(Clone, Debug, Default)]
pub struct Complex {
    pub pos: Vec<Vec3>,
    tris: Vec<[u32; 3]>,
    tri_alive: Vec<bool>,
    tkey: HashMap<[u32; 3], u8>,
    etri: HashMap<u64, Vec<u32>>,
    /// Every present edge (with or without triangles) → its cocycle word.
    pub words: HashMap<u64, u64>,
    vtri: Vec<Vec<u32>>,
    pub tabu: HashSet<u64>,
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
            pos,
            ..Default::default()
        };
        for t in triangles {
            for i in 0..3 {
                c.words.entry(key(t[i], t[(i + 1) % 3])).or_insert(0);
            }
            c.add_tri(t[0], t[1], t[2]);
        }
        c
    }

    pub fn n_vertices(&self) -> usize {
        self.pos.len()
    }

    pub fn has_edge(&self, a: u32, b: u32) -> bool {
        self.words.contains_key(&key(a, b))
    }

    pub fn word(&self, a: u32, b: u32) -> u64 {
        self.words.get(&key(a, b)).copied().unwrap_or(0)
    }

    pub fn has_tri(&self, a: u32, b: u32, c: u32) -> bool {
        self.tkey.get(&sorted([a, b, c])).is_some_and(|&m| m > 0)
    }

    /// Alive triangles on edge ab.
    pub fn edge_tris(&self, a: u32, b: u32) -> &[u32] {
        self.etri.get(&key(a, b)).map_or(&[], |v| v.as_slice())
    }

    pub fn tri(&self, t: u32) -> [u32; 3] {
        self.tris[t as usize]
    }

    pub fn vertex_tris(&self, v: u32) -> &[u32] {
        &self.vtri[v as usize]
    }

    pub fn add_tri(&mut self, a: u32, b: u32, c: u32) -> u32 {
        let t = sorted([a, b, c]);
        let id = self.tris.len() as u32;
        self.tris.push(t);
        self.tri_alive.push(true);
        *self.tkey.entry(t).or_insert(0) += 1;
        for i in 0..3 {
            self.etri
                .entry(key(t[i], t[(i + 1) % 3]))
                .or_default()
                .push(id);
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
        if let Some(m) = self.tkey.get_mut(&t) {
            *m -= 1;
            if *m == 0 {
                self.tkey.remove(&t);
            }
        }
        for i in 0..3 {
            let k = key(t[i], t[(i + 1) % 3]);
            if let Some(v) = self.etri.get_mut(&k) {
                v.retain(|&x| x != id);
                if v.is_empty() {
                    self.etri.remove(&k);
                }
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
        self.words.remove(&k);
        if let Some(c) = self.cochain.as_mut() {
            c.remove(&k);
        }
        self.tabu.insert(k);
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

    pub fn add_edge(&mut self, a: u32, b: u32, word: u64) {
        self.words.insert(key(a, b), word);
    }

    /// The present edges, as pairs.
    pub fn edges(&self) -> Vec<(u32, u32)> {
        let mut e: Vec<(u32, u32)> = self.words.keys().map(|&k| unkey(k)).collect();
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
