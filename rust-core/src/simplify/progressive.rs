//! The progressive-mesh sequence (Hoppe 1996): the original mesh plus every
//! collapse in order, each invertible as a vertex split. Built once, it gives
//! the mesh at any size by [`Sequence::extract`] in O(V + F), and the vertex
//! hierarchy (each collapse is the parent of its two vertices) that the
//! weighting schemes and local refinement work on.
//!
//! Serialisable (serde); [`Sequence::to_bytes`] / [`Sequence::from_bytes`] give a
//! compact binary form a host can cache.

use crate::mesh::{Mesh, Vec3, NONE};

/// One edge collapse: `removed` merges into `kept`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Collapse {
    pub removed: u32,
    pub kept: u32,
    /// The quadric error of the collapse when it was taken.
    pub cost: f64,
    /// The (one or two) faces the collapse removes, `NONE` if absent...
    pub gone: [u32; 2],
    /// ...and their corners just before it.
    pub gone_corners: [[u32; 3]; 2],
}

/// The complete sequence. Face ids are the original triangle indices; vertex
/// ids are original vertex indices (a kept vertex keeps its id).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sequence {
    /// State dimension: 3 (position) or 3 + attributes.
    pub dim: usize,
    /// The original triangles.
    pub faces: Vec<[u32; 3]>,
    /// The original states, `dim` values per vertex.
    pub states: Vec<f64>,
    pub collapses: Vec<Collapse>,
    /// CSR per collapse: faces whose `removed` corner became `kept`.
    pub moved: Vec<u32>,
    pub moved_start: Vec<u32>,
    /// CSR per collapse: earlier collapses that last changed one of the faces
    /// it touches (it cannot run before them; its split must come first).
    pub deps: Vec<u32>,
    pub deps_start: Vec<u32>,
    /// Per collapse: states of `kept` and `removed` just before it (2·dim).
    pub before: Vec<f64>,
    /// Per collapse: the state of `kept` just after it (dim).
    pub after: Vec<f64>,
    /// Attributes are stored multiplied by this (the metric's scale).
    pub attr_scale: f64,
}

/// A mesh taken from the sequence.
#[derive(Clone, Debug)]
pub struct Extracted {
    pub mesh: Mesh,
    /// For each output vertex, the original vertex it descends from.
    pub orig_id: Vec<u32>,
    /// Attributes per output vertex (`dim − 3` values each).
    pub attributes: Vec<f64>,
    /// For each original vertex, the output vertex that represents it.
    pub representative: Vec<u32>,
}

impl Sequence {
    pub(crate) fn new<const N: usize>(faces: Vec<[u32; 3]>, states: &[[f64; N]]) -> Sequence {
        Sequence {
            dim: N,
            faces,
            states: states.iter().flatten().copied().collect(),
            collapses: Vec::new(),
            moved: Vec::new(),
            moved_start: vec![0],
            deps: Vec::new(),
            deps_start: vec![0],
            before: Vec::new(),
            after: Vec::new(),
            attr_scale: 1.0,
        }
    }

    pub fn n_vertices(&self) -> usize {
        self.states.len() / self.dim.max(1)
    }

    pub fn len(&self) -> usize {
        self.collapses.len()
    }

    pub fn is_empty(&self) -> bool {
        self.collapses.is_empty()
    }

    pub fn moved(&self, s: usize) -> &[u32] {
        &self.moved[self.moved_start[s] as usize..self.moved_start[s + 1] as usize]
    }

    pub fn deps(&self, s: usize) -> &[u32] {
        &self.deps[self.deps_start[s] as usize..self.deps_start[s + 1] as usize]
    }

    /// Faces removed by collapse `s` (1 on a boundary edge, else 2).
    pub fn faces_removed(&self, s: usize) -> usize {
        self.collapses[s]
            .gone
            .iter()
            .filter(|&&f| f != NONE)
            .count()
    }

    /// Face count after the first `k` collapses.
    pub fn faces_after(&self, k: usize) -> usize {
        self.faces.len()
            - (0..k.min(self.len()))
                .map(|s| self.faces_removed(s))
                .sum::<usize>()
    }

    /// The smallest `k` whose mesh has at most `faces` faces (or the whole
    /// sequence if the base mesh is still larger).
    pub fn steps_for_faces(&self, faces: usize) -> usize {
        let mut f = self.faces.len();
        for s in 0..self.len() {
            if f <= faces {
                return s;
            }
            f -= self.faces_removed(s);
        }
        self.len()
    }

    /// The number of collapses that leave `vertices` vertices.
    pub fn steps_for_vertices(&self, vertices: usize) -> usize {
        self.n_vertices().saturating_sub(vertices).min(self.len())
    }

    /// The mesh after the first `k` collapses.
    pub fn extract(&self, k: usize) -> Extracted {
        let k = k.min(self.len());
        self.extract_with(|s| (s as usize) < k)
    }

    /// The mesh with exactly the collapses `applied(s)` done. The set must be
    /// closed under [`Sequence::deps`] (a prefix always is).
    pub fn extract_with(&self, applied: impl Fn(u32) -> bool) -> Extracted {
        let nv = self.n_vertices();
        let d = self.dim;
        let mut rep: Vec<u32> = (0..nv as u32).collect();
        for (s, c) in self.collapses.iter().enumerate().rev() {
            if applied(s as u32) {
                rep[c.removed as usize] = rep[c.kept as usize];
            }
        }
        let mut state = self.states.clone();
        for (s, c) in self.collapses.iter().enumerate() {
            if applied(s as u32) {
                let k = c.kept as usize;
                state[k * d..(k + 1) * d].copy_from_slice(&self.after[s * d..(s + 1) * d]);
            }
        }
        let mut out_id = vec![NONE; nv];
        let mut orig_id = Vec::new();
        let mut positions = Vec::new();
        let mut attributes = Vec::new();
        for v in 0..nv {
            if rep[v] == v as u32 {
                out_id[v] = orig_id.len() as u32;
                orig_id.push(v as u32);
                let x = &state[v * d..(v + 1) * d];
                positions.push(Vec3::new(x[0], x[1], x[2]));
                attributes.extend(x[3..].iter().map(|a| a / self.attr_scale));
            }
        }
        let mut triangles = Vec::new();
        let mut face_origin = Vec::new();
        for (f, t) in self.faces.iter().enumerate() {
            let r = t.map(|v| rep[v as usize]);
            if r[0] != r[1] && r[1] != r[2] && r[0] != r[2] {
                triangles.push(r.map(|v| out_id[v as usize]));
                face_origin.push(f as u32);
            }
        }
        let representative = rep.iter().map(|&r| out_id[r as usize]).collect();
        Extracted {
            mesh: Mesh {
                positions,
                triangles,
                face_origin,
            },
            orig_id,
            attributes,
            representative,
        }
    }

    /// Replays every vertex split from the base mesh, independently of
    /// [`Sequence::extract_with`]: starts from the base (all collapses done),
    /// undoes them last to first with the recorded faces and states, and
    /// returns the faces (by original id; `None` = absent) and states reached.
    /// For a correct sequence this is the original mesh exactly.
    pub fn replay_splits(&self) -> (Vec<Option<[u32; 3]>>, Vec<f64>) {
        let base = self.extract(self.len());
        let d = self.dim;
        let mut faces: Vec<Option<[u32; 3]>> = vec![None; self.faces.len()];
        for (t, &f) in base.mesh.triangles.iter().zip(&base.mesh.face_origin) {
            faces[f as usize] = Some(t.map(|v| base.orig_id[v as usize]));
        }
        let mut state = vec![f64::NAN; self.states.len()];
        for (i, &v) in base.orig_id.iter().enumerate() {
            let v = v as usize;
            state[v * d..v * d + 3].copy_from_slice(&base.mesh.positions[i].to_array());
            for (j, a) in base.attributes[i * (d - 3)..(i + 1) * (d - 3)]
                .iter()
                .enumerate()
            {
                state[v * d + 3 + j] = a * self.attr_scale;
            }
        }
        for (s, c) in self.collapses.iter().enumerate().rev() {
            let (u, v) = (c.removed as usize, c.kept as usize);
            for &f in self.moved(s) {
                if let Some(t) = faces[f as usize].as_mut() {
                    for w in t.iter_mut() {
                        if *w == c.kept {
                            *w = c.removed;
                        }
                    }
                }
            }
            for (g, &f) in c.gone.iter().enumerate() {
                if f != NONE {
                    faces[f as usize] = Some(c.gone_corners[g]);
                }
            }
            let b = &self.before[2 * s * d..2 * (s + 1) * d];
            state[v * d..(v + 1) * d].copy_from_slice(&b[..d]);
            state[u * d..(u + 1) * d].copy_from_slice(&b[d..]);
        }
        (faces, state)
    }

    /// Compact binary form (a little-endian layout of every field).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = Vec::with_capacity(64 + self.faces.len() * 12 + self.collapses.len() * 80);
        w.extend_from_slice(b"SKPM\x01\0\0\0");
        let put_u32s = |w: &mut Vec<u8>, xs: &mut dyn Iterator<Item = u32>, n: usize| {
            w.extend_from_slice(&(n as u64).to_le_bytes());
            for x in xs {
                w.extend_from_slice(&x.to_le_bytes());
            }
        };
        let put_f64s = |w: &mut Vec<u8>, xs: &[f64]| {
            w.extend_from_slice(&(xs.len() as u64).to_le_bytes());
            for x in xs {
                w.extend_from_slice(&x.to_le_bytes());
            }
        };
        w.extend_from_slice(&(self.dim as u64).to_le_bytes());
        put_u32s(
            &mut w,
            &mut self.faces.iter().flatten().copied(),
            3 * self.faces.len(),
        );
        put_f64s(&mut w, &self.states);
        let c = &self.collapses;
        put_u32s(
            &mut w,
            &mut c.iter().flat_map(|c| {
                let g = c.gone_corners;
                [
                    c.removed, c.kept, c.gone[0], c.gone[1], g[0][0], g[0][1], g[0][2], g[1][0],
                    g[1][1], g[1][2],
                ]
            }),
            10 * c.len(),
        );
        put_f64s(&mut w, &c.iter().map(|c| c.cost).collect::<Vec<_>>());
        for v in [&self.moved, &self.moved_start, &self.deps, &self.deps_start] {
            put_u32s(&mut w, &mut v.iter().copied(), v.len());
        }
        put_f64s(&mut w, &self.before);
        put_f64s(&mut w, &self.after);
        w.extend_from_slice(&self.attr_scale.to_le_bytes());
        w
    }

    /// Reads [`Sequence::to_bytes`]; checks every length and index.
    pub fn from_bytes(bytes: &[u8]) -> Result<Sequence, String> {
        struct R<'a>(&'a [u8]);
        impl R<'_> {
            fn take(&mut self, n: usize) -> Result<&[u8], String> {
                if self.0.len() < n {
                    return Err("truncated progressive-mesh data".into());
                }
                let (a, b) = self.0.split_at(n);
                self.0 = b;
                Ok(a)
            }
            fn len(&mut self, elem: usize) -> Result<usize, String> {
                let n = u64::from_le_bytes(self.take(8)?.try_into().map_err(|_| "bad length")?)
                    as usize;
                if n.checked_mul(elem).is_none_or(|b| b > self.0.len()) {
                    return Err("corrupt progressive-mesh data (length)".into());
                }
                Ok(n)
            }
            fn u32s(&mut self) -> Result<Vec<u32>, String> {
                let n = self.len(4)?;
                let b = self.take(4 * n)?;
                Ok(b.chunks_exact(4)
                    .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                    .collect())
            }
            fn f64s(&mut self) -> Result<Vec<f64>, String> {
                let n = self.len(8)?;
                let b = self.take(8 * n)?;
                Ok(b.chunks_exact(8)
                    .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
                    .collect())
            }
        }
        let mut r = R(bytes);
        if r.take(8)? != b"SKPM\x01\0\0\0" {
            return Err("not a SliceKit progressive mesh (bad magic)".into());
        }
        let dim = u64::from_le_bytes(r.take(8)?.try_into().map_err(|_| "bad dim")?) as usize;
        if !(3..=8).contains(&dim) {
            return Err(format!("bad state dimension {dim}"));
        }
        let fl = r.u32s()?;
        if fl.len() % 3 != 0 {
            return Err("corrupt face list".into());
        }
        let faces: Vec<[u32; 3]> = fl.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let states = r.f64s()?;
        if states.len() % dim != 0 {
            return Err("corrupt states".into());
        }
        let cl = r.u32s()?;
        let costs = r.f64s()?;
        if cl.len() != 10 * costs.len() {
            return Err("corrupt collapse list".into());
        }
        let collapses: Vec<Collapse> = cl
            .chunks_exact(10)
            .zip(&costs)
            .map(|(c, &cost)| Collapse {
                removed: c[0],
                kept: c[1],
                cost,
                gone: [c[2], c[3]],
                gone_corners: [[c[4], c[5], c[6]], [c[7], c[8], c[9]]],
            })
            .collect();
        let seq = Sequence {
            dim,
            faces,
            states,
            collapses,
            moved: r.u32s()?,
            moved_start: r.u32s()?,
            deps: r.u32s()?,
            deps_start: r.u32s()?,
            before: r.f64s()?,
            after: r.f64s()?,
            attr_scale: f64::from_le_bytes(r.take(8)?.try_into().map_err(|_| "bad scale")?),
        };
        if !(seq.attr_scale.is_finite() && seq.attr_scale > 0.0 && r.0.is_empty()) {
            return Err("corrupt progressive-mesh data (trailer)".into());
        }
        seq.validate()?;
        Ok(seq)
    }

    /// Checks the internal consistency of (possibly foreign) data: every index
    /// in range, CSR offsets monotone, arrays of matching length.
    pub fn validate(&self) -> Result<(), String> {
        let nv = self.n_vertices() as u32;
        let nf = self.faces.len() as u32;
        let m = self.len();
        let bad = |what: &str| Err(format!("corrupt progressive-mesh data ({what})"));
        if self.faces.iter().flatten().any(|&v| v >= nv) {
            return bad("face index");
        }
        for (name, start, data, bound) in [
            ("moved", &self.moved_start, &self.moved, nf),
            ("deps", &self.deps_start, &self.deps, m as u32),
        ] {
            if start.len() != m + 1 || start[0] != 0 || start.windows(2).any(|w| w[0] > w[1]) {
                return bad(name);
            }
            if start[m] as usize != data.len() || data.iter().any(|&x| x >= bound) {
                return bad(name);
            }
        }
        if self.before.len() != 2 * m * self.dim || self.after.len() != m * self.dim {
            return bad("states");
        }
        for (s, c) in self.collapses.iter().enumerate() {
            if c.removed >= nv || c.kept >= nv || c.removed == c.kept {
                return bad("collapse vertex");
            }
            if self.deps(s).iter().any(|&d| d as usize >= s) {
                return bad("dependency order");
            }
            for g in 0..2 {
                if c.gone[g] != NONE
                    && (c.gone[g] >= nf || c.gone_corners[g].iter().any(|&v| v >= nv))
                {
                    return bad("removed face");
                }
            }
        }
        Ok(())
    }
}
