//! The edge-collapse engine: Garland–Heckbert QEM with optimal placement,
//! run to exhaustion under a selection [`Policy`], recording every collapse
//! into a [`Sequence`].
//!
//! A collapse of edge `ab` moves the kept vertex to the minimiser of
//! `Q_a + Q_b` (fallback: the best of `a`, `b` and the midpoint) and removes
//! the other one. It is legal when (1) the link condition holds — the common
//! neighbours of `a` and `b` are exactly the apexes of the faces on `ab`, and
//! two boundary vertices are joined only along a boundary edge; (2) no face
//! would duplicate an existing one (the tetrahedron case); (3) no face around
//! `a` or `b` flips or degenerates. These keep every intermediate mesh of a
//! manifold input manifold and consistently oriented.
//!
//! Candidates live in lazy-deletion min-heaps keyed by cost (ties by vertex
//! ids, so the run is deterministic). A vertex's stamp changes whenever it
//! moves; an entry with stale stamps is skipped. An entry that is illegal when
//! popped is dropped; when the heaps run dry every live edge is re-examined
//! once more, and the run ends when that finds nothing legal.

use super::progressive::{Collapse, Sequence};
use super::quadric::Quadric;
use super::SimplifyError;
use crate::mesh::NONE;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Which collapse to take next.
pub(crate) enum Policy<'a> {
    /// The cheapest legal collapse (plain QEM).
    Plain,
    /// Two classes of removed vertex (region / not): while fewer than
    /// `quota[t + 1]` region vertices were removed by step `t`, take the
    /// cheapest legal collapse removing a region vertex, else the cheapest
    /// removing a non-region one; fall back to the other class when one has none.
    Classes {
        in_region: &'a [bool],
        quota: &'a [u32],
    },
    /// Vertex `v` may be removed only from step `release[v]` on (the
    /// nonuniform scheme); when nothing released is legal the clock jumps to
    /// the next release.
    Release { release: &'a [f64] },
}

/// Engine settings (a subset of [`super::Params`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Settings {
    pub preserve_boundary: bool,
    pub max_collapses: usize,
    /// Stop once the mesh has at most this many faces (0: never).
    pub stop_faces: usize,
}

#[derive(Clone, Copy, Debug)]
struct Entry {
    cost: f64,
    a: u32,
    b: u32,
    sa: u32,
    sb: u32,
}

crate::order_from_cmp!(Entry);
impl Ord for Entry {
    /// Reversed, so that `BinaryHeap` pops the cheapest first.
    fn cmp(&self, o: &Self) -> Ordering {
        o.cost
            .total_cmp(&self.cost)
            .then(o.a.cmp(&self.a))
            .then(o.b.cmp(&self.b))
    }
}

/// A pending entry of the release policy, keyed by release time.
#[derive(Clone, Copy, Debug)]
struct Pending(f64, Entry);
crate::order_from_cmp!(Pending);
impl Ord for Pending {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(self.1.cmp(&o.1))
    }
}

fn pos<const N: usize>(x: &[f64; N]) -> glam::DVec3 {
    glam::DVec3::new(x[0], x[1], x[2])
}

/// The optimal state for collapsing `a` and `b` and its cost.
fn place<const N: usize>(
    qa: &Quadric<N>,
    qb: &Quadric<N>,
    xa: &[f64; N],
    xb: &[f64; N],
) -> (f64, [f64; N]) {
    let q = qa.add(qb);
    let len2: f64 = (0..3).map(|i| (xa[i] - xb[i]).powi(2)).sum();
    if let Some(x) = q.minimizer() {
        // Guard against near-singular solves far away from the edge.
        let mid: [f64; N] = std::array::from_fn(|i| 0.5 * (xa[i] + xb[i]));
        let d2: f64 = (0..3).map(|i| (x[i] - mid[i]).powi(2)).sum();
        if d2 <= 4.0 * len2 {
            return (q.eval(&x), x);
        }
    }
    let mid: [f64; N] = std::array::from_fn(|i| 0.5 * (xa[i] + xb[i]));
    [*xa, *xb, mid]
        .into_iter()
        .map(|x| (q.eval(&x), x))
        .min_by(|p, r| p.0.total_cmp(&r.0))
        .unwrap_or((0.0, mid))
}

pub(crate) struct Engine<'p, const N: usize> {
    x: Vec<[f64; N]>,
    q: Vec<Quadric<N>>,
    faces: Vec<[u32; 3]>,
    face_alive: Vec<bool>,
    vf: Vec<Vec<u32>>,
    alive: Vec<bool>,
    stamp: Vec<u32>,
    on_boundary: Vec<bool>,
    last_toucher: Vec<u32>,
    settings: Settings,
    policy: Policy<'p>,
    // scratch
    na: Vec<u32>,
    nb: Vec<u32>,
    seq: Sequence,
}

impl<'p, const N: usize> Engine<'p, N> {
    /// `states[v]` = position (first three coordinates) and attributes;
    /// `quadrics[v]` = the vertex quadrics (already weighted, for Kho–Garland).
    pub(crate) fn new(
        triangles: &[[u32; 3]],
        states: Vec<[f64; N]>,
        quadrics: Vec<Quadric<N>>,
        on_boundary: Vec<bool>,
        settings: Settings,
        policy: Policy<'p>,
    ) -> Self {
        let nv = states.len();
        let mut vf = vec![Vec::new(); nv];
        for (f, t) in triangles.iter().enumerate() {
            for &v in t {
                vf[v as usize].push(f as u32);
            }
        }
        let seq = Sequence::new(triangles.to_vec(), &states);
        Engine {
            x: states,
            q: quadrics,
            faces: triangles.to_vec(),
            face_alive: vec![true; triangles.len()],
            vf,
            alive: vec![true; nv],
            stamp: vec![0; nv],
            on_boundary,
            last_toucher: vec![NONE; triangles.len()],
            settings,
            policy,
            na: Vec::new(),
            nb: Vec::new(),
            seq,
        }
    }

    fn entry(&self, a: u32, b: u32) -> Option<Entry> {
        let (a, b) = (a.min(b), a.max(b));
        if self.settings.preserve_boundary
            && (self.on_boundary[a as usize] || self.on_boundary[b as usize])
        {
            return None;
        }
        let (cost, _) = place(
            &self.q[a as usize],
            &self.q[b as usize],
            &self.x[a as usize],
            &self.x[b as usize],
        );
        Some(Entry {
            cost,
            a,
            b,
            sa: self.stamp[a as usize],
            sb: self.stamp[b as usize],
        })
    }

    fn neighbours(&self, v: u32, out: &mut Vec<u32>) {
        out.clear();
        for &f in &self.vf[v as usize] {
            for &w in &self.faces[f as usize] {
                if w != v {
                    out.push(w);
                }
            }
        }
        out.sort_unstable();
        out.dedup();
    }

    /// Conditions (1)–(3) of the module doc for collapsing `a`,`b` to `x`.
    fn legal(&mut self, a: u32, b: u32, x: &[f64; N]) -> bool {
        let (au, bu) = (a as usize, b as usize);
        // Apexes of the faces on ab.
        let mut apex = [NONE; 2];
        let mut k = 0;
        for &f in &self.vf[au] {
            let t = self.faces[f as usize];
            if t.contains(&b) {
                if k == 2 {
                    return false;
                }
                apex[k] = t.into_iter().find(|&w| w != a && w != b).unwrap_or(NONE);
                k += 1;
            }
        }
        if k == 0 || (k == 2 && self.on_boundary[au] && self.on_boundary[bu]) {
            return false;
        }
        let mut na = std::mem::take(&mut self.na);
        let mut nb = std::mem::take(&mut self.nb);
        self.neighbours(a, &mut na);
        self.neighbours(b, &mut nb);
        let mut common = 0;
        let mut ok = true;
        let (mut i, mut j) = (0, 0);
        while i < na.len() && j < nb.len() {
            match na[i].cmp(&nb[j]) {
                Ordering::Less => i += 1,
                Ordering::Greater => j += 1,
                Ordering::Equal => {
                    if !apex[..k].contains(&na[i]) {
                        ok = false;
                        break;
                    }
                    common += 1;
                    i += 1;
                    j += 1;
                }
            }
        }
        self.na = na;
        self.nb = nb;
        if !ok || common != k {
            return false;
        }
        // (2) duplicates: a face (a, y, z) must not become an existing (b, y, z).
        for &f in &self.vf[au] {
            let t = self.faces[f as usize];
            if t.contains(&b) {
                continue;
            }
            let i = t.iter().position(|&w| w == a).unwrap_or(0);
            let (y, z) = (t[(i + 1) % 3], t[(i + 2) % 3]);
            for &g in &self.vf[bu] {
                let s = self.faces[g as usize];
                if s.contains(&y) && s.contains(&z) {
                    return false;
                }
            }
        }
        // (3) flips.
        let p = pos(x);
        for &v in &[a, b] {
            for &f in &self.vf[v as usize] {
                let t = self.faces[f as usize];
                if t.contains(&a) && t.contains(&b) {
                    continue;
                }
                let c = t.map(|w| pos(&self.x[w as usize]));
                let n0 = (c[1] - c[0]).cross(c[2] - c[0]);
                let d = t.map(|w| {
                    if w == a || w == b {
                        p
                    } else {
                        pos(&self.x[w as usize])
                    }
                });
                let n1 = (d[1] - d[0]).cross(d[2] - d[0]);
                let (l0, l1) = (n0.length_squared(), n1.length_squared());
                if n0.dot(n1) <= 0.0 || l1 <= 1e-14 * l0 {
                    return false;
                }
            }
        }
        true
    }

    /// Removes `u`, keeps `v` at `x`, and records the collapse.
    fn collapse(&mut self, u: u32, v: u32, x: [f64; N], cost: f64) {
        let (uu, vu) = (u as usize, v as usize);
        let step = self.seq.collapses.len() as u32;
        let mut gone = [NONE; 2];
        let mut gone_corners = [[NONE; 3]; 2];
        let mut g = 0;
        let dep_start = self.seq.deps.len();
        let faces_u = std::mem::take(&mut self.vf[uu]);
        for &f in &faces_u {
            let lt = self.last_toucher[f as usize];
            if lt != NONE {
                self.seq.deps.push(lt);
            }
            self.last_toucher[f as usize] = step;
            let t = self.faces[f as usize];
            if t.contains(&v) {
                gone[g] = f;
                gone_corners[g] = t;
                g += 1;
                self.face_alive[f as usize] = false;
                for &w in &t {
                    if w != u {
                        self.vf[w as usize].retain(|&h| h != f);
                    }
                }
            } else {
                let t = &mut self.faces[f as usize];
                for w in t.iter_mut() {
                    if *w == u {
                        *w = v;
                    }
                }
                self.vf[vu].push(f);
                self.seq.moved.push(f);
            }
        }
        let deps = &mut self.seq.deps[dep_start..];
        deps.sort_unstable();
        let mut n = 0;
        for i in 0..deps.len() {
            if i == 0 || deps[i] != deps[i - 1] {
                deps[n] = deps[i];
                n += 1;
            }
        }
        self.seq.deps.truncate(dep_start + n);
        self.seq.deps_start.push(self.seq.deps.len() as u32);
        self.seq.moved_start.push(self.seq.moved.len() as u32);
        self.seq.before.extend_from_slice(&self.x[vu]);
        self.seq.before.extend_from_slice(&self.x[uu]);
        self.seq.after.extend_from_slice(&x);
        self.seq.collapses.push(Collapse {
            removed: u,
            kept: v,
            cost,
            gone,
            gone_corners,
        });
        self.x[vu] = x;
        self.q[vu] = self.q[vu].add(&self.q[uu]);
        self.alive[uu] = false;
        self.stamp[vu] = self.stamp[vu].wrapping_add(1);
        self.on_boundary[vu] |= self.on_boundary[uu];
    }

    fn class_of(&self, v: u32) -> usize {
        match &self.policy {
            Policy::Classes { in_region, .. } => in_region[v as usize] as usize,
            _ => 0,
        }
    }

    fn released(&self, v: u32, clock: f64) -> bool {
        match &self.policy {
            Policy::Release { release } => release[v as usize] <= clock,
            _ => true,
        }
    }

    fn push(
        &self,
        e: Entry,
        heaps: &mut [BinaryHeap<Entry>; 2],
        pending: &mut BinaryHeap<Pending>,
        clock: f64,
    ) {
        match &self.policy {
            Policy::Release { release } => {
                let r = release[e.a as usize].min(release[e.b as usize]);
                if r <= clock {
                    heaps[0].push(e);
                } else {
                    pending.push(Pending(r, e));
                }
            }
            Policy::Classes { .. } => {
                let (ca, cb) = (self.class_of(e.a), self.class_of(e.b));
                heaps[ca].push(e);
                if cb != ca {
                    heaps[cb].push(e);
                }
            }
            Policy::Plain => heaps[0].push(e),
        }
    }

    fn push_all(
        &self,
        heaps: &mut [BinaryHeap<Entry>; 2],
        pending: &mut BinaryHeap<Pending>,
        clock: f64,
    ) {
        use rayon::prelude::*;
        let mut edges: Vec<(u32, u32)> = Vec::new();
        for (f, t) in self.faces.iter().enumerate() {
            if !self.face_alive[f] {
                continue;
            }
            for i in 0..3 {
                let (a, b) = (t[i], t[(i + 1) % 3]);
                edges.push((a.min(b), a.max(b)));
            }
        }
        edges.par_sort_unstable();
        edges.dedup();
        let entries: Vec<Option<Entry>> =
            edges.par_iter().map(|&(a, b)| self.entry(a, b)).collect();
        for e in entries.into_iter().flatten() {
            self.push(e, heaps, pending, clock);
        }
    }

    /// Chooses which endpoint of a popped entry to remove, or `None` when the
    /// entry cannot serve `class` (or no endpoint is released).
    fn pick_removed(
        &self,
        e: &Entry,
        x: &[f64; N],
        class: Option<usize>,
        clock: f64,
    ) -> Option<(u32, u32)> {
        let ok = |v: u32| class.is_none_or(|c| self.class_of(v) == c) && self.released(v, clock);
        match (ok(e.a), ok(e.b)) {
            (true, true) => {
                // Remove the endpoint farther from the new position; ties: the higher id.
                let p = pos(x);
                let da = pos(&self.x[e.a as usize]).distance_squared(p);
                let db = pos(&self.x[e.b as usize]).distance_squared(p);
                if da > db {
                    Some((e.a, e.b))
                } else {
                    Some((e.b, e.a))
                }
            }
            (true, false) => Some((e.a, e.b)),
            (false, true) => Some((e.b, e.a)),
            (false, false) => None,
        }
    }

    /// Pops heap `h` until a legal, current entry that can remove a vertex of
    /// `class`; returns (removed, kept, state, cost).
    fn pop_legal(
        &mut self,
        heaps: &mut [BinaryHeap<Entry>; 2],
        h: usize,
        class: Option<usize>,
        clock: f64,
    ) -> Option<(u32, u32, [f64; N], f64)> {
        while let Some(e) = heaps[h].pop() {
            let (a, b) = (e.a as usize, e.b as usize);
            if !self.alive[a] || !self.alive[b] || self.stamp[a] != e.sa || self.stamp[b] != e.sb {
                continue;
            }
            let (cost, x) = place(&self.q[a], &self.q[b], &self.x[a], &self.x[b]);
            let Some((u, v)) = self.pick_removed(&e, &x, class, clock) else {
                continue;
            };
            if self.legal(e.a, e.b, &x) {
                return Some((u, v, x, cost));
            }
        }
        None
    }

    /// Runs to exhaustion (or `max_collapses`) and returns the sequence.
    pub(crate) fn run(
        mut self,
        progress: Option<super::Progress>,
    ) -> Result<Sequence, SimplifyError> {
        let mut heaps: [BinaryHeap<Entry>; 2] = [BinaryHeap::new(), BinaryHeap::new()];
        let mut pending: BinaryHeap<Pending> = BinaryHeap::new();
        let mut clock = 0.0f64;
        self.push_all(&mut heaps, &mut pending, clock);
        let nv = self.x.len().max(1);
        let mut region_done = 0u32;
        let mut since_rescan = 0usize;
        let mut nb = Vec::new();
        let limit = self.settings.max_collapses;
        let mut faces = self.faces.len();
        while self.seq.collapses.len() < limit && faces > self.settings.stop_faces {
            let t = self.seq.collapses.len();
            if t % 4096 == 0 {
                if let Some(cb) = progress {
                    if !cb((t as f32 / nv as f32).min(1.0)) {
                        return Err(SimplifyError::Cancelled);
                    }
                }
            }
            clock = clock.max(t as f64);
            let choice = match self.policy {
                Policy::Plain => self.pop_legal(&mut heaps, 0, None, clock),
                Policy::Classes { quota, .. } => {
                    let want = if (region_done as usize)
                        < quota.get(t + 1).copied().unwrap_or(u32::MAX) as usize
                    {
                        1
                    } else {
                        0
                    };
                    self.pop_legal(&mut heaps, want, Some(want), clock)
                        .or_else(|| self.pop_legal(&mut heaps, 1 - want, Some(1 - want), clock))
                }
                Policy::Release { .. } => loop {
                    while pending.peek().is_some_and(|p| p.0 <= clock) {
                        let Some(Pending(_, e)) = pending.pop() else {
                            break;
                        };
                        heaps[0].push(e);
                    }
                    if let Some(c) = self.pop_legal(&mut heaps, 0, None, clock) {
                        break Some(c);
                    }
                    match pending.peek() {
                        Some(p) => clock = p.0,
                        None => break None,
                    }
                },
            };
            let Some((u, v, x, cost)) = choice else {
                if since_rescan == 0 {
                    break;
                }
                since_rescan = 0;
                self.push_all(&mut heaps, &mut pending, clock);
                continue;
            };
            if let Policy::Classes { in_region, .. } = self.policy {
                region_done += in_region[u as usize] as u32;
            }
            self.collapse(u, v, x, cost);
            faces -= self.seq.faces_removed(self.seq.collapses.len() - 1);
            since_rescan += 1;
            self.neighbours(v, &mut nb);
            for &w in &nb {
                if let Some(e) = self.entry(v, w) {
                    self.push(e, &mut heaps, &mut pending, clock);
                }
            }
        }
        Ok(self.seq)
    }
}
