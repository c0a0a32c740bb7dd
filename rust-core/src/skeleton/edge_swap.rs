//! Degeneration of the shrunk mesh to a 1-D graph by greedy, homotopy-guarded
//! edge swaps (skeleton_degeneration.md §2, the validated rule set; thesis
//! §5.2.2–5.2.4).
//!
//! The rules. A swap of edge ab needs exactly two triangles abc, abd on it,
//! c ≠ d, and cd never removed before (not tabu). It is
//! - a FLIP when cd is not an edge: abc, abd, ab → cd, acd, bcd, with
//!   `w(cd) = w(ca) ⊕ w(ad)` (a homotopy equivalence);
//! - a PEEL when cd exists and exactly one of acd / bcd exists, say xcd, and
//!   one of xc / xd has no other triangle: abc, abd, xcd, ab and that edge go,
//!   ycd appears (swap, then cancel the pillow; homotopy equivalence);
//! - a CUT when cd exists, neither acd nor bcd exists, the loop a–c–d has a
//!   nonzero word `s` with no solid bit (`s & A = 0`: it dies in the solid)
//!   and more than g classes are alive: the class is killed in every word,
//!   then the swap is made (b1 − 1, at most g times);
//! - anything else is illegal (it would create a bubble, kill a handle
//!   cycle, or leave a pillow with no free edge).
//!
//! We use the "puncture first" variant: one input triangle is deleted before
//! the loop (b2: 1 → 0), so no PUNCTURE or DELETE is ever needed. When no
//! swap is legal a triangle with a free edge is collapsed through it.
//!
//! Why it terminates: every move removes at least one edge, which becomes
//! tabu; only FLIP creates an edge, and only one that never existed. So the
//! number of moves is at most C(V, 2) + 1. Every vertex is kept, and the
//! result has cycle rank g with the handle (not tube) cycles surviving.
//!
//! Priority: the highest cost C(e) of Eq. 5.3 first, PEEL/CUT ahead of FLIP
//! (tiering, which halves the step count in the prototype), and *chord*
//! flips — whose new edge cd is longer than `chord` × (r_c + r_d), the ball
//! radii MSP / 2π — behind every other flip; when one is next, a triangle
//! with a free edge (there are some around the first puncture) is
//! collapsed instead while one exists. Each vertex leaves the surface
//! hanging on a neighbour it has then, so the graph is as local as the
//! surface is when it leaves: in the plain order the surface coarsens like
//! a decimation and late vertices hang on far ones (fans of chords from a
//! tail into the body); deferred, no chord flip was needed on the test
//! models and limbs degenerate to chains along their axis. Any order keeps
//! the rules' guarantees, and a collapse is an elementary collapse (the
//! homotopy type is kept), so termination and topology are unchanged.
//! After each swap
//! the new edge's end vertices are smoothed towards the swapped edge
//! (Eq. 5.4–5.5).

use super::complex::{key, unkey, Complex};
use super::queue::SlotHeap;
use super::SkeletonError;
use crate::mesh::Vec3;
use std::cmp::Ordering;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Move {
    Flip,
    /// The endpoint whose triangle with cd exists.
    Peel {
        x: u32,
    },
    Cut {
        s: u64,
    },
}

impl std::ops::AddAssign for Stats {
    fn add_assign(&mut self, o: Stats) {
        self.steps += o.steps;
        self.flips += o.flips;
        self.peels += o.peels;
        self.cuts += o.cuts;
        self.collapses += o.collapses;
        self.punctures += o.punctures;
        self.rescans += o.rescans;
        self.chord_flips += o.chord_flips;
    }
}

/// Counts of what the loop did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Stats {
    pub steps: usize,
    pub flips: usize,
    pub peels: usize,
    pub cuts: usize,
    pub collapses: usize,
    pub punctures: usize,
    /// Full re-examinations of every edge (after a CUT or when the heap ran dry).
    pub rescans: usize,
    /// Flips with a chord for their new edge (no free triangle was left).
    pub chord_flips: usize,
}

/// A candidate's priority, packed so that one integer compare orders it:
/// tier (2 bits), then the cost C(e) (63 bits: a non-negative float's bits
/// order as the float does), then the lower edge key first (63 bits: vertex
/// ids below 2³¹). The same order as comparing (tier, cost, reversed key).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord)]
struct Entry(u128);

const KEY_BITS: u32 = 63;
const KEY_MASK: u64 = (1 << KEY_BITS) - 1;

impl Entry {
    fn new(tier: u8, cost: f64, edge: u64) -> Entry {
        debug_assert!(tier < 4 && edge <= KEY_MASK);
        // C(e) ≥ 0 (a −0.0 or a NaN would not come out of Eq. 5.3).
        let cost = if cost > 0.0 { cost.to_bits() } else { 0 };
        Entry(
            (tier as u128) << 126
                | ((cost & KEY_MASK) as u128) << KEY_BITS
                | (KEY_MASK - (edge & KEY_MASK)) as u128,
        )
    }

    fn tier(self) -> u8 {
        (self.0 >> 126) as u8
    }

    fn edge(self) -> u64 {
        KEY_MASK - (self.0 as u64 & KEY_MASK)
    }
}

/// A free edge (one triangle) waiting to be collapsed, longest first.
#[derive(Clone, Copy, Debug)]
struct Free {
    len: f64,
    key: u64,
    slot: u32,
}
crate::order_from_cmp!(Free);
impl Ord for Free {
    fn cmp(&self, o: &Self) -> Ordering {
        self.len.total_cmp(&o.len).then(o.key.cmp(&self.key))
    }
}

/// Per-vertex inputs of the cost and the smoothing.
pub struct Inputs<'a> {
    /// Slice-deviation error c_dev per vertex (radians).
    pub dev: &'a [f64],
    /// Ball radius MSP/(2π) per vertex.
    pub radius: &'a [f64],
    /// A flip is a chord when its new edge is longer than this many times
    /// the sum of its ends' ball radii (0 = no flip is one).
    pub chord: f64,
    /// Smooth after each swap (Eq. 5.4–5.5).
    pub smoothing: bool,
    /// Run an exact Betti check every this many steps (0 = never; tests).
    pub check_every: usize,
}

pub struct Degenerator<'a> {
    pub c: Complex,
    genus: usize,
    solid: u64,
    alive_bits: usize,
    inputs: Inputs<'a>,
    e_max: f64,
    e_mean: f64,
    /// The candidates, one entry per edge slot.
    heap: SlotHeap<Entry>,
    /// Free edges, for collapses.
    free: std::collections::BinaryHeap<Free>,
    /// Reused buffers: neighbours in `protrusion`, edge slots in `dirty`.
    scratch: Vec<u32>,
    scratch_slots: Vec<u32>,
    /// `seen[v] == stamp`: vertex `v` (or, in `dirty`, slot `v`) is already
    /// collected — deduplication without sorting.
    seen: Vec<u32>,
    stamp: u32,
    /// [`corner_dists`] per triangle id (NaN until first needed).
    tri_dists: Vec<[f64; 3]>,
    /// c_s and c_p per vertex (Eq. 5.1–5.2), refreshed for the vertices a move touches.
    shape: Vec<(f64, f64)>,
    pub stats: Stats,
    /// The word of every CUT in order: a cut with word `s` maps every word
    /// `w` with bit `j = s.trailing_zeros()` set to `w ^ s` ([`apply_cuts`]).
    pub cut_masks: Vec<u64>,
}

/// The change of basis of a CUT with word `s`: the cocycle `j` of the
/// lowest bit of `s` dies, and every word with that bit set becomes `w ^ s`.
#[inline]
fn after_cut(w: u64, s: u64) -> u64 {
    if w >> s.trailing_zeros() & 1 == 1 {
        w ^ s
    } else {
        w
    }
}

/// A word of the initial cocycle basis in the basis left after `cuts`.
pub fn apply_cuts(w: u64, cuts: &[u64]) -> u64 {
    cuts.iter().fold(w, |w, &s| after_cut(w, s))
}

/// The corner of triangle `t` other than `a` and `b` (both corners of it).
#[inline]
fn third(t: [u32; 3], a: u32, b: u32) -> u32 {
    debug_assert!(t.contains(&a) && t.contains(&b) && a != b);
    t[0] ^ t[1] ^ t[2] ^ a ^ b
}

/// The distance from `p` to the segment `ab`.
pub(super) fn seg_dist(p: Vec3, a: Vec3, b: Vec3) -> f64 {
    let ab = b - a;
    let l2 = ab.length_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + ab * t)
}

/// The distance from each corner of a triangle to its opposite edge (corner
/// `i` to the edge from corner `i + 1` to `i + 2`).
fn corner_dists(c: &Complex, tr: [u32; 3]) -> [f64; 3] {
    let p = |i: usize| c.pos[tr[i % 3] as usize];
    [0, 1, 2].map(|i| seg_dist(p(i), p(i + 1), p(i + 2)))
}

/// Eq. 5.1's c_s of `v`: the mean over its triangles of the distance from
/// `v` to the opposite edge, `dists(t)` giving triangle `t`'s
/// [`corner_dists`]; summed in the triangle list's order.
fn sparseness(c: &Complex, v: u32, mut dists: impl FnMut(u32) -> [f64; 3]) -> f64 {
    let ts = c.vertex_tris(v);
    if ts.is_empty() {
        return 0.0;
    }
    let s: f64 = ts.iter().map(|&t| dists(t)[corner_of(c.tri(t), v)]).sum();
    s / ts.len() as f64
}

/// The index of corner `v` in triangle `tr`.
#[inline]
fn corner_of(tr: [u32; 3], v: u32) -> usize {
    tr.iter().position(|&w| w == v).unwrap_or(0)
}

/// Eq. 5.2's c_p: the distance from `v` to the mean of its neighbours `nb`.
fn protrusion(c: &Complex, v: u32, nb: &[u32]) -> f64 {
    if nb.is_empty() {
        return 0.0;
    }
    let mean = nb.iter().map(|&w| c.pos[w as usize]).sum::<Vec3>() / nb.len() as f64;
    c.pos[v as usize].distance(mean)
}

fn area(a: Vec3, b: Vec3, c: Vec3) -> f64 {
    0.5 * (b - a).cross(c - a).length()
}

impl<'a> Degenerator<'a> {
    pub fn new(c: Complex, genus: usize, solid: u64, inputs: Inputs<'a>) -> Self {
        let e_max = c
            .edges()
            .iter()
            .map(|&(a, b)| c.pos[a as usize].distance(c.pos[b as usize]))
            .fold(0.0, f64::max)
            .max(f64::MIN_POSITIVE);
        let all = c.edges();
        let e_mean = all
            .iter()
            .map(|&(a, b)| c.pos[a as usize].distance(c.pos[b as usize]))
            .sum::<f64>()
            / all.len().max(1) as f64;
        let mut d = Degenerator {
            e_mean,
            shape: vec![(0.0, 0.0); c.n_vertices()],
            c,
            genus,
            solid,
            alive_bits: 2 * genus,
            inputs,
            e_max,
            heap: SlotHeap::new(),
            free: Default::default(),
            scratch: Vec::new(),
            scratch_slots: Vec::new(),
            seen: Vec::new(),
            stamp: 0,
            tri_dists: Vec::new(),
            stats: Stats::default(),
            cut_masks: Vec::new(),
        };
        // Every vertex's c_s and c_p, in parallel: the values `refresh`
        // computes, summed in the same order.
        use rayon::prelude::*;
        let c = &d.c;
        d.shape = (0..c.n_vertices() as u32)
            .into_par_iter()
            .map_init(Vec::new, |nb, v| {
                // The one-ring by sorting (the stamps of `neighbours` are
                // one array for one thread): the same sorted list.
                nb.clear();
                nb.extend(
                    c.vertex_tris(v)
                        .iter()
                        .flat_map(|&t| c.tri(t))
                        .filter(|&w| w != v),
                );
                nb.sort_unstable();
                nb.dedup();
                (
                    sparseness(c, v, |t| corner_dists(c, c.tri(t))),
                    protrusion(c, v, nb),
                )
            })
            .collect();
        d
    }

    fn refresh(&mut self, v: u32) {
        let mut nb = std::mem::take(&mut self.scratch);
        self.neighbours(v, &mut nb);
        let cs = self.sparseness(v);
        let cp = self.protrusion(v, &nb);
        self.shape[v as usize] = (cs, cp);
        self.scratch = nb;
    }

    /// A new stamp for [`Degenerator::seen`], which grows to hold index `n - 1`.
    fn next_stamp(&mut self, n: usize) -> u32 {
        if self.seen.len() < n {
            self.seen.resize(n, 0);
        }
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.seen.fill(0);
            self.stamp = 1;
        }
        self.stamp
    }

    /// The corners of the triangles at `v` other than `v`, each once, in
    /// increasing order (so that the sum in `protrusion` has a fixed order).
    fn neighbours(&mut self, v: u32, nb: &mut Vec<u32>) {
        let stamp = self.next_stamp(self.c.n_vertices());
        nb.clear();
        for &t in self.c.vertex_tris(v) {
            for w in self.c.tri(t) {
                if w != v && self.seen[w as usize] != stamp {
                    self.seen[w as usize] = stamp;
                    nb.push(w);
                }
            }
        }
        nb.sort_unstable();
    }

    /// The swap's apexes c, d (and ab's two triangles), if ab has exactly
    /// two triangles with different third corners.
    fn apexes(&self, a: u32, b: u32) -> Option<(u32, u32, u32, u32)> {
        self.apexes_at(a, b, self.c.slot(a, b)?)
    }

    /// [`Degenerator::apexes`] with the slot of ab known.
    #[inline]
    fn apexes_at(&self, a: u32, b: u32, slot: u32) -> Option<(u32, u32, u32, u32)> {
        let ts = self.c.slot_tris(slot);
        if ts.len() != 2 {
            return None;
        }
        let (t1, t2) = (ts[0], ts[1]);
        let c = third(self.c.tri(t1), a, b);
        let d = third(self.c.tri(t2), a, b);
        if c == d {
            return None;
        }
        Some((c, d, t1, t2))
    }

    pub fn classify(&self, a: u32, b: u32) -> Option<Move> {
        let (c, d, _, _) = self.apexes(a, b)?;
        self.classify_at(a, b, c, d)
    }

    /// [`Degenerator::classify`] with the apexes `c`, `d` of ab known.
    fn classify_at(&self, a: u32, b: u32, c: u32, d: u32) -> Option<Move> {
        let cd = match self.c.slot(c, d) {
            // Never an edge: a flip creates it.
            None => return Some(Move::Flip),
            // Removed: never created again (tabu).
            Some(s) if !self.c.slot_present(s) => return None,
            Some(s) => s,
        };
        let (acd, bcd) = (
            self.c.tri_on_slot_with(cd, a),
            self.c.tri_on_slot_with(cd, b),
        );
        match (acd, bcd) {
            (true, true) => None,
            (true, false) | (false, true) => {
                let x = if acd { a } else { b };
                let free = |y: u32| self.c.edge_tris(x, y).len() == 2;
                (free(c) || free(d)).then_some(Move::Peel { x })
            }
            (false, false) => {
                let s = self.c.word(a, c) ^ self.c.word(c, d) ^ self.c.word(a, d);
                (s != 0 && s & self.solid == 0 && self.alive_bits > self.genus)
                    .then_some(Move::Cut { s })
            }
        }
    }

    /// Eq. 5.1's c_s: the mean distance from `v` to the opposite edges of
    /// its triangles. Without smoothing positions never move, so each
    /// triangle's three corner distances are computed once ([`corner_dists`]).
    fn sparseness(&mut self, v: u32) -> f64 {
        let c = &self.c;
        if self.inputs.smoothing {
            return sparseness(c, v, |t| corner_dists(c, c.tri(t)));
        }
        if self.tri_dists.len() < c.n_tri_ids() {
            self.tri_dists.resize(c.n_tri_ids(), [f64::NAN; 3]);
        }
        let cache = &mut self.tri_dists;
        sparseness(c, v, |t| {
            let d = &mut cache[t as usize];
            if d[0].is_nan() {
                *d = corner_dists(c, c.tri(t));
            }
            *d
        })
    }

    /// Distance from `v` to the mean of its neighbours `nb` ([`Degenerator::neighbours`]).
    fn protrusion(&self, v: u32, nb: &[u32]) -> f64 {
        protrusion(&self.c, v, nb)
    }

    /// The heap tier of a legal move: PEEL and CUT first, then the flips
    /// whose new edge cd stays within the balls of its ends, then the
    /// *chord* flips (`|cd| > chord × (r_c + r_d)`), which are only taken
    /// when no free triangle can be collapsed instead ([`Degenerator::run`]).
    fn tier(&self, m: Move, c: u32, d: u32) -> u8 {
        match m {
            Move::Flip => {
                let r = &self.inputs.radius;
                let rr = r[c as usize] + r[d as usize];
                let cd = self.c.pos[c as usize].distance(self.c.pos[d as usize]);
                if self.inputs.chord > 0.0 && cd > self.inputs.chord * rr {
                    0
                } else {
                    1
                }
            }
            _ => 2,
        }
    }

    /// Eq. 5.3: `C(e) = c_dev(e)/π + (c_s(e) + c_p(e) + c_A(e)) / (3·|e_max|)`.
    fn cost(&self, a: u32, b: u32, c: u32, d: u32) -> f64 {
        let p = |v: u32| self.c.pos[v as usize];
        let dev = 0.5 * (self.inputs.dev[a as usize] + self.inputs.dev[b as usize]);
        let (sa, sb) = (self.shape[a as usize], self.shape[b as usize]);
        let cs = 0.5 * (sa.0 + sb.0);
        let cp = 0.5 * (sa.1 + sb.1);
        let ca = (area(p(a), p(b), p(c)) + area(p(a), p(b), p(d))
            - area(p(a), p(c), p(d))
            - area(p(b), p(c), p(d)))
        .abs();
        dev / std::f64::consts::PI + (cs + cp + ca) / (3.0 * self.e_max)
    }

    /// A CUT with word `s` kills one cocycle: every edge word changes basis
    /// ([`after_cut`]), and `s` is recorded for [`apply_cuts`].
    fn cut_words(&mut self, s: u64) {
        self.c.map_words(|w| after_cut(w, s));
        self.cut_masks.push(s);
        self.alive_bits -= 1;
    }

    fn push(&mut self, a: u32, b: u32) {
        if let Some(slot) = self.c.slot(a, b) {
            self.push_slot(slot);
        }
    }

    /// [`Degenerator::push`] by slot.
    fn push_slot(&mut self, slot: u32) {
        // An edge left with one triangle is a collapse candidate. Every
        // edge whose triangles change is a spoke of a moved vertex, so
        // `dirty` offers each such edge here.
        self.push_free(slot);
        if let Some(e) = self.entry(slot) {
            self.heap.set(slot, e);
        }
    }

    /// The queue entry of a slot's edge, if its swap is legal.
    fn entry(&self, slot: u32) -> Option<Entry> {
        let (a, b) = unkey(self.c.slot_key(slot));
        let (c, d, _, _) = self.apexes_at(a, b, slot)?;
        let m = self.classify_at(a, b, c, d)?;
        let tier = self.tier(m, c, d);
        let cost = self.cost(a, b, c, d);
        Some(Entry::new(tier, cost, self.c.slot_key(slot)))
    }

    /// Re-examines every edge at the given vertices.
    fn dirty(&mut self, vs: &[u32]) {
        for &v in vs {
            self.refresh(v);
        }
        // The spokes of the moved vertices: their cost terms changed, and
        // every edge whose triangle set changed is one of them (a triangle
        // added or removed has two of the moved vertices). The rim edges of
        // the fans keep their classification except in rare cases, which
        // the rescan finds when the heap runs dry. Each edge once, in any
        // order: the heap pops the same sequence whatever the push order
        // (its keys are distinct per edge).
        let mut slots = std::mem::take(&mut self.scratch_slots);
        slots.clear();
        for &v in vs {
            slots.extend_from_slice(self.c.vertex_edges(v));
        }
        self.push_each_once(&slots);
        self.scratch_slots = slots;
    }

    /// Offers each slot of `slots` to the queues once, in first-seen order.
    fn push_each_once(&mut self, slots: &[u32]) {
        let stamp = self.next_stamp(self.c.n_slots());
        for &s in slots {
            if self.seen[s as usize] != stamp {
                self.seen[s as usize] = stamp;
                self.push_slot(s);
            }
        }
    }

    /// Offers the edges of the live triangles: the only ones that can be
    /// candidates, free or swappable.
    fn push_live_triangle_edges(&mut self) {
        let mut slots = std::mem::take(&mut self.scratch_slots);
        slots.clear();
        for v in 0..self.c.n_vertices() as u32 {
            for &t in self.c.vertex_tris(v) {
                // Each triangle once: at its lowest corner.
                let [x, y, z] = self.c.tri(t);
                if x == v {
                    let c = &self.c;
                    slots.extend(
                        [(x, y), (y, z), (x, z)]
                            .into_iter()
                            .filter_map(|(p, q)| c.slot(p, q)),
                    );
                }
            }
        }
        self.push_each_once(&slots);
        self.scratch_slots = slots;
    }

    fn push_all(&mut self) {
        self.stats.rescans += 1;
        // Every legal candidate is pushed again: the old entries are redundant.
        // The entries are computed in parallel, then queued in slot order
        // (the heap pops the same sequence whatever the order).
        use rayon::prelude::*;
        self.heap.clear();
        if self.c.n_tris * 48 < self.c.n_slots() {
            // Few triangles left (the end of the run, where the heap runs dry
            // before each last collapse).
            self.push_live_triangle_edges();
            return;
        }
        let this = &*self;
        let entries: Vec<(u32, Option<Entry>)> = (0..this.c.n_slots() as u32)
            .into_par_iter()
            .filter(|&s| this.c.slot_present(s))
            .map(|s| (s, this.entry(s)))
            .collect();
        for (slot, e) in entries {
            self.push_free(slot);
            if let Some(e) = e {
                self.heap.set(slot, e);
            }
        }
    }

    /// Eq. 5.4–5.5: c and d move towards the weighted point v' of ab.
    fn smooth(&mut self, a: u32, b: u32, c: u32, d: u32) {
        const EPS: f64 = 1e-3;
        let dev = |v: u32| self.inputs.dev[v as usize] + EPS;
        let (da, db) = (dev(a), dev(b));
        let (pa, pb) = (self.c.pos[a as usize], self.c.pos[b as usize]);
        let vp = (pa * db + pb * da) / (da + db);
        let dvp = 2.0 * da * db / (da + db);
        for t in [c, d] {
            let dt = dev(t);
            let pt = self.c.pos[t as usize];
            // Only a local swap smooths: flips far across the shape would
            // drag vertices out of the solid.
            if pt.distance(vp) > 2.0 * self.e_mean {
                continue;
            }
            self.c.pos[t as usize] = (vp * dt + pt * dvp) / (dvp + dt);
        }
    }

    fn apply(&mut self, a: u32, b: u32, m: Move) {
        let Some((c, d, t1, t2)) = self.apexes(a, b) else {
            return;
        };
        match m {
            Move::Flip => {
                let w = self.c.word(c, a) ^ self.c.word(a, d);
                let theta = self.c.cochain_at(c, a) + self.c.cochain_at(a, d);
                self.c.remove_tri(t1);
                self.c.remove_tri(t2);
                self.c.remove_edge(a, b);
                self.c.add_edge(c, d, w);
                if let Some(ch) = self.c.cochain.as_mut() {
                    ch.insert(key(c, d), if c < d { theta } else { -theta });
                }
                self.c.add_tri(a, c, d);
                self.c.add_tri(b, c, d);
                self.stats.flips += 1;
            }
            Move::Peel { x } => {
                let y = if x == a { b } else { a };
                self.c.remove_tri(t1);
                self.c.remove_tri(t2);
                self.c.remove_edge(a, b);
                self.c.remove_tri_by_corners(x, c, d);
                self.c.add_tri(y, c, d);
                // Drop the longer of xc / xd that no triangle uses now.
                let free: Vec<u32> = [c, d]
                    .into_iter()
                    .filter(|&z| self.c.edge_tris(x, z).is_empty())
                    .collect();
                let len = |z: u32| self.c.pos[x as usize].distance(self.c.pos[z as usize]);
                if let Some(&z) = free
                    .iter()
                    .max_by(|&&p, &&q| len(p).total_cmp(&len(q)).then(p.cmp(&q)))
                {
                    self.c.remove_edge(x, z);
                }
                self.stats.peels += 1;
            }
            Move::Cut { s } => {
                self.cut_words(s);
                self.c.remove_tri(t1);
                self.c.remove_tri(t2);
                self.c.remove_edge(a, b);
                self.c.add_tri(a, c, d);
                self.c.add_tri(b, c, d);
                self.stats.cuts += 1;
            }
        }
        if self.inputs.smoothing {
            self.smooth(a, b, c, d);
        }
        self.stats.steps += 1;
        if matches!(m, Move::Cut { .. }) {
            self.push_all();
        } else {
            self.dirty(&[a, b, c, d]);
        }
    }

    /// Collapses the triangle of the longest free edge (an edge with one
    /// triangle: elementary collapse, the homotopy type is kept), if any.
    fn collapse_free(&mut self) -> bool {
        while let Some(f) = self.free.pop() {
            let s = f.slot;
            if !self.c.slot_present(s) || self.c.slot_tris(s).len() != 1 {
                continue;
            }
            let (a, b) = unkey(self.c.slot_key(s));
            if self.c.pos[a as usize].distance(self.c.pos[b as usize]) != f.len {
                // Smoothing moved an end: queue it at its length now.
                self.push_free(s);
                continue;
            }
            let t = self.c.slot_tris(s)[0];
            let tr = self.c.tri(t);
            self.c.remove_tri(t);
            self.c.remove_edge(a, b);
            self.stats.collapses += 1;
            self.stats.steps += 1;
            self.dirty(&tr);
            return true;
        }
        false
    }

    fn push_free(&mut self, s: u32) {
        if self.c.slot_present(s) && self.c.slot_tris(s).len() == 1 {
            let (a, b) = unkey(self.c.slot_key(s));
            self.free.push(Free {
                len: self.c.pos[a as usize].distance(self.c.pos[b as usize]),
                key: self.c.slot_key(s),
                slot: s,
            });
        }
    }

    fn check(&self) -> Result<(), SkeletonError> {
        for t in self.c.triangles() {
            if self.c.word(t[0], t[1]) ^ self.c.word(t[1], t[2]) ^ self.c.word(t[0], t[2]) != 0 {
                return Err(SkeletonError::Internal(format!(
                    "cocycle condition fails on triangle {t:?} after step {}",
                    self.stats.steps
                )));
            }
        }
        let (b0, b1, b2) = self.c.betti();
        if b0 != 1 || b1 != self.alive_bits || b2 != 0 {
            return Err(SkeletonError::Internal(format!(
                "homology check failed after step {}: (b0, b1, b2) = ({b0}, {b1}, {b2}), expected (1, {}, 0)",
                self.stats.steps, self.alive_bits
            )));
        }
        Ok(())
    }

    /// Runs to a graph. `max_steps` guards against pathological inputs.
    pub fn run(
        &mut self,
        max_steps: usize,
        progress: &mut dyn FnMut(usize) -> bool,
    ) -> Result<(), SkeletonError> {
        // Puncture first: delete the largest triangle.
        let first = self
            .c
            .triangles()
            .iter()
            .map(|t| {
                let p = |v: u32| self.c.pos[v as usize];
                (area(p(t[0]), p(t[1]), p(t[2])), *t)
            })
            .max_by(|x, y| x.0.total_cmp(&y.0))
            .map(|x| x.1);
        if let Some(t) = first {
            self.c.remove_tri_by_corners(t[0], t[1], t[2]);
            self.stats.punctures = 1;
        }
        self.push_all();
        while self.c.n_tris > 0 {
            if self.stats.steps >= max_steps {
                return Err(SkeletonError::Internal(format!(
                    "no convergence after {max_steps} steps"
                )));
            }
            if self.stats.steps % 1024 == 0 && !progress(self.stats.steps) {
                return Err(SkeletonError::Cancelled);
            }
            let mut moved = false;
            while let Some((e, slot)) = self.heap.pop() {
                let (a, b) = unkey(e.edge());
                let Some((m, tier)) = self.apexes_at(a, b, slot).and_then(|(c, d, _, _)| {
                    self.classify_at(a, b, c, d)
                        .map(|m| (m, self.tier(m, c, d)))
                }) else {
                    continue;
                };
                if tier != e.tier() {
                    self.push(a, b);
                    continue;
                }
                if tier == 0 {
                    // A chord flip would join distant parts of the shrunk
                    // mesh: collapse a free triangle instead while there is
                    // one (and keep the flip a candidate).
                    if self.collapse_free() {
                        self.push_slot(slot);
                        moved = true;
                        break;
                    }
                    self.stats.chord_flips += 1;
                }
                self.apply(a, b, m);
                moved = true;
                break;
            }
            if !moved {
                self.push_all();
                if self.heap.is_empty() && !self.collapse_free() {
                    return Err(SkeletonError::Internal(format!(
                        "stuck with {} triangles and no legal move",
                        self.c.n_tris
                    )));
                }
            }
            if self.inputs.check_every > 0 && self.stats.steps % self.inputs.check_every == 0 {
                self.check()?;
            }
        }
        self.finish_cuts();
        if self.inputs.check_every > 0 {
            self.check()?;
        }
        Ok(())
    }

    /// The safety net of skeleton_degeneration.md §4, gap 1: the rules allow
    /// g cuts but do not force them. While more than g classes are alive,
    /// remove the longest non-bridge graph edge that carries a non-solid class
    /// and no solid one, and kill that class.
    fn finish_cuts(&mut self) {
        while self.alive_bits > self.genus {
            let edges = self.c.edges();
            let bridges = bridges(self.c.n_vertices(), &edges);
            let best = edges
                .iter()
                .zip(&bridges)
                .filter(|&(&(a, b), &br)| {
                    let w = self.c.word(a, b);
                    !br && w != 0 && w & self.solid == 0
                })
                .map(|(&(a, b), _)| {
                    (
                        self.c.pos[a as usize].distance(self.c.pos[b as usize]),
                        a,
                        b,
                    )
                })
                .max_by(|x, y| x.0.total_cmp(&y.0).then((y.1, y.2).cmp(&(x.1, x.2))));
            let Some((_, a, b)) = best else { break };
            let s = self.c.word(a, b);
            self.c.remove_edge(a, b);
            self.cut_words(s);
            self.stats.cuts += 1;
        }
    }
}

/// Which edges of a graph are bridges (Tarjan's low-link, iterative).
pub fn bridges(n: usize, edges: &[(u32, u32)]) -> Vec<bool> {
    let mut adj: Vec<Vec<(u32, u32)>> = vec![Vec::new(); n];
    for (i, &(a, b)) in edges.iter().enumerate() {
        adj[a as usize].push((b, i as u32));
        adj[b as usize].push((a, i as u32));
    }
    let mut disc = vec![u32::MAX; n];
    let mut low = vec![0u32; n];
    let mut out = vec![false; edges.len()];
    let mut time = 0u32;
    for root in 0..n {
        if disc[root] != u32::MAX {
            continue;
        }
        // (vertex, edge it was reached by, next neighbour index)
        let mut stack: Vec<(u32, u32, usize)> = vec![(root as u32, u32::MAX, 0)];
        disc[root] = time;
        low[root] = time;
        time += 1;
        while let Some(top) = stack.last_mut() {
            let (v, pe) = (top.0, top.1);
            if top.2 < adj[v as usize].len() {
                let (w, e) = adj[v as usize][top.2];
                top.2 += 1;
                if e == pe {
                    continue;
                }
                if disc[w as usize] == u32::MAX {
                    disc[w as usize] = time;
                    low[w as usize] = time;
                    time += 1;
                    stack.push((w, e, 0));
                } else {
                    low[v as usize] = low[v as usize].min(disc[w as usize]);
                }
            } else {
                stack.pop();
                if let Some(&(u, _, _)) = stack.last() {
                    low[u as usize] = low[u as usize].min(low[v as usize]);
                    if low[v as usize] > disc[u as usize] {
                        out[pe as usize] = true;
                    }
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::Entry;
    use std::cmp::Ordering;

    /// The packed key orders as (tier, cost by `total_cmp`, lower edge
    /// first) does, ties of cost included.
    #[test]
    fn packed_entries_order_as_tier_cost_edge() {
        let mut rnd = crate::xorshift(0x9e37_79b9_7f4a_7c15);
        let costs = [
            0.0,
            1e-300,
            0.1,
            0.1 + 1e-17,
            0.5,
            1.0,
            2.5,
            1e6,
            f64::INFINITY,
        ];
        let mut all = Vec::new();
        for _ in 0..400 {
            let tier = (rnd() % 3) as u8;
            let cost = costs[(rnd() % costs.len() as u64) as usize] * (1.0 + (rnd() % 3) as f64);
            let (a, b) = ((rnd() % 50) as u32, (rnd() as u32) >> 1);
            all.push((tier, cost, super::key(a, b)));
        }
        for p in &all {
            for q in &all {
                let want = p.0.cmp(&q.0).then(p.1.total_cmp(&q.1)).then(q.2.cmp(&p.2));
                let (ep, eq) = (Entry::new(p.0, p.1, p.2), Entry::new(q.0, q.1, q.2));
                assert_eq!(ep.cmp(&eq), want, "{p:?} vs {q:?}");
                assert_eq!((ep.tier(), ep.edge()), (p.0, p.2));
            }
        }
        assert_eq!(
            Entry::new(1, 0.5, 7).cmp(&Entry::new(1, 0.5, 7)),
            Ordering::Equal
        );
    }

    #[test]
    fn bridges_of_a_cycle_with_a_tail() {
        // 0-1-2-0 cycle, 2-3 tail.
        let b = super::bridges(4, &[(0, 1), (1, 2), (0, 2), (2, 3)]);
        assert_eq!(b, vec![false, false, false, true]);
    }
}
