//! Walking one slice: the connected curve of `plane ∩ M` through vertex `p`
//! (METHOD.md §1), found face to face from `p`'s one-ring.
//!
//! Side rule: a vertex `q` is on the negative side when `(q − p)·n < 0`, else
//! positive (distance 0 counts as positive), so every edge is either crossed
//! or not and walks never stall. The crossing point of an edge is always
//! computed from its negative end, so both walking directions give the same
//! bits. A walk leaves `p` through a crossed edge opposite `p` in a fan face
//! and closes when it enters a face whose third corner is `p`. A walk that
//! reaches a boundary edge is an *open* branch: the other branch from `p` is
//! walked too and the two ends are joined by the straight chord. Saddles give
//! more than two crossed fan edges: every loop through `p` is walked and
//! their lengths add up.
//!
//! Early exit (exact): a walk stops as soon as its length so far plus the
//! straight distance back to its anchor exceeds `bound`, since the slice can
//! then no longer be shorter than the best one found.

use super::surface::{FaceRec, SliceSurface};
use crate::mesh::{Vec3, NONE};

/// `NEXT[i] = (i + 1) % 3`, `PREV[i] = (i + 2) % 3`: corners of a triangle.
const NEXT: [usize; 3] = [1, 2, 0];
const PREV: [usize; 3] = [2, 0, 1];

/// A point of a slice, relative to `p` (`y = x − p`), with where it lies: on
/// edge `(a, b)` at `x = (1 − t)·a + t·b` (`a` the negative end). `p` itself
/// has `a = b = p`, `t = 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub y: Vec3,
    pub a: u32,
    pub b: u32,
    pub t: f64,
}

/// Receives the segments of a slice as they are walked.
pub trait SliceSink {
    /// The sink ignores segments: walks may then take the square roots of
    /// their segment lengths in batches and test their bounds every few
    /// steps ([`Walker::run_to`]).
    const IGNORES_SEGMENTS: bool = false;
    /// A segment `s0 → s1` of length `len`; `sign` is its orientation within
    /// its closed loop (±1), for signed areas.
    fn segment(&mut self, s0: &Sample, s1: &Sample, len: f64, sign: f64);
    /// The current closed loop is complete.
    fn end_loop(&mut self) {}
}

/// A sink that ignores everything: perimeter only.
pub struct NullSink;
impl SliceSink for NullSink {
    const IGNORES_SEGMENTS: bool = true;
    #[inline(always)]
    fn segment(&mut self, _: &Sample, _: &Sample, _: f64, _: f64) {}
}

/// Collects the slice as polylines (one per loop), in world coordinates.
pub struct PolylineSink {
    pub origin: Vec3,
    pub loops: Vec<Vec<Vec3>>,
    current: Vec<Vec3>,
}

impl PolylineSink {
    pub fn new(origin: Vec3) -> Self {
        PolylineSink {
            origin,
            loops: Vec::new(),
            current: Vec::new(),
        }
    }
}

impl SliceSink for PolylineSink {
    fn segment(&mut self, s0: &Sample, s1: &Sample, _: f64, _: f64) {
        if self.current.is_empty() {
            self.current.push(self.origin + s0.y);
        }
        self.current.push(self.origin + s1.y);
    }
    fn end_loop(&mut self) {
        if !self.current.is_empty() {
            self.loops.push(std::mem::take(&mut self.current));
        }
    }
}

/// Records the segments of a walk, to be replayed into another sink after
/// the walk: the walk's unpredictable branches then no longer interleave
/// with (and flush) that sink's arithmetic. The replay makes the same calls
/// in the same order, so the other sink's results are the same bits.
#[derive(Default)]
pub struct Recorder {
    segments: Vec<(Sample, Sample, f64, f64)>,
    /// `segments.len()` at each `end_loop`.
    ends: Vec<usize>,
}

impl Recorder {
    pub fn clear(&mut self) {
        self.segments.clear();
        self.ends.clear();
    }

    /// The recorded segments `(s0, s1, len, sign)` and the loop ends.
    #[allow(clippy::type_complexity)]
    pub fn parts(&self) -> (&[(Sample, Sample, f64, f64)], &[usize]) {
        (&self.segments, &self.ends)
    }

    /// Makes the recorded calls on `sink`.
    pub fn replay<S: SliceSink>(&self, sink: &mut S) {
        let mut from = 0;
        for &end in &self.ends {
            for (s0, s1, len, sign) in &self.segments[from..end] {
                sink.segment(s0, s1, *len, *sign);
            }
            sink.end_loop();
            from = end;
        }
        for (s0, s1, len, sign) in &self.segments[from..] {
            sink.segment(s0, s1, *len, *sign);
        }
    }
}

impl SliceSink for Recorder {
    #[inline(always)]
    fn segment(&mut self, s0: &Sample, s1: &Sample, len: f64, sign: f64) {
        self.segments.push((*s0, *s1, len, sign));
    }
    fn end_loop(&mut self) {
        self.ends.push(self.segments.len());
    }
}

/// Perimeter and kind of a walked slice.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SliceOutcome {
    pub perimeter: f64,
    /// Reached the mesh boundary (closed with a chord).
    pub open: bool,
}

const MAX_CROSSINGS: usize = 16;

/// One step of a [`Walker`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Step {
    /// Still walking; the slice is at least this long.
    Continue(f64),
    /// Finished.
    Done(SliceOutcome),
    /// Cut short: longer than the bound, over the step limit.
    Failed,
}

/// A resumable slice walk — one face step per [`Walker::step`], or a burst
/// up to a lower-bound limit per [`Walker::run_to`] — so that several planes
/// can be walked in turns (and each cut short as soon as another has closed
/// shorter).
#[derive(Clone, Copy, Debug)]
pub struct Walker {
    p: u32,
    pp: Vec3,
    n: Vec3,
    cross: [(u32, u8, bool); MAX_CROSSINGS],
    nc: usize,
    next_cross: usize,
    in_branch: bool,
    rec: FaceRec,
    s: usize,
    u: u32,
    w: u32,
    du: f64,
    dw: f64,
    prev: Sample,
    len: f64,
    sign: f64,
    anchor: Vec3,
    before: f64,
    total: f64,
    open: bool,
    pending: Option<Sample>,
    steps: usize,
}

impl Walker {
    /// Starts the slice of the plane through vertex `p` with unit normal `n`;
    /// `None` when the plane does not enter `p`'s one-ring.
    #[inline]
    pub fn start(surf: &SliceSurface, p: u32, n: Vec3) -> Option<Walker> {
        let pp = surf.pos[p as usize];
        let mut cross = [(0u32, 0u8, false); MAX_CROSSINGS];
        let mut nc = 0;
        for &f in surf.vertex_faces(p) {
            let r = &surf.faces[f as usize];
            let i = (0..3).find(|&i| r.v[i] == p).unwrap_or(0);
            let s = (i + 1) % 3;
            let du = (surf.pos[r.v[s] as usize] - pp).dot(n);
            let dw = (surf.pos[r.v[(s + 1) % 3] as usize] - pp).dot(n);
            if (du < 0.0) != (dw < 0.0) && nc < MAX_CROSSINGS {
                cross[nc] = (f, s as u8, false);
                nc += 1;
            }
        }
        if nc == 0 {
            return None;
        }
        // Start from the crossing of the lowest *input* face: walks do not
        // depend on how the surface is numbered in memory.
        cross[..nc].sort_unstable_by_key(|c| surf.input_face(c.0));
        let origin = Sample {
            y: Vec3::ZERO,
            a: p,
            b: p,
            t: 0.0,
        };
        Some(Walker {
            p,
            pp,
            n,
            cross,
            nc,
            next_cross: 0,
            in_branch: false,
            rec: surf.faces[cross[0].0 as usize],
            s: 0,
            u: 0,
            w: 0,
            du: 0.0,
            dw: 0.0,
            prev: origin,
            len: 0.0,
            sign: 1.0,
            anchor: Vec3::ZERO,
            before: 0.0,
            total: 0.0,
            open: false,
            pending: None,
            steps: 0,
        })
    }

    /// The plane normal.
    pub fn normal(&self) -> Vec3 {
        self.n
    }

    fn origin(&self) -> Sample {
        Sample {
            y: Vec3::ZERO,
            a: self.p,
            b: self.p,
            t: 0.0,
        }
    }

    /// Opens the next branch from an unused crossing; `false` when none is left.
    #[inline]
    fn begin_branch(&mut self, surf: &SliceSurface) -> bool {
        while self.next_cross < self.nc && self.cross[self.next_cross].2 {
            self.next_cross += 1;
        }
        if self.next_cross == self.nc {
            return false;
        }
        let (f, s, _) = self.cross[self.next_cross];
        self.cross[self.next_cross].2 = true;
        let (anchor, sign) = match &self.pending {
            Some(b1) => (b1.y, -1.0),
            None => (Vec3::ZERO, 1.0),
        };
        self.anchor = anchor;
        self.sign = sign;
        self.before = self.total;
        self.rec = surf.faces[f as usize];
        self.s = s as usize;
        self.u = self.rec.v[self.s];
        self.w = self.rec.v[(self.s + 1) % 3];
        self.du = (surf.pos[self.u as usize] - self.pp).dot(self.n);
        self.dw = (surf.pos[self.w as usize] - self.pp).dot(self.n);
        self.prev = self.origin();
        self.len = 0.0;
        self.in_branch = true;
        true
    }

    /// Closes the slice: joins a lone open branch back to `p`.
    fn finish<S: SliceSink>(&mut self, sink: &mut S) -> Step {
        if let Some(b1) = self.pending.take() {
            let chord = b1.y.length();
            self.total += chord;
            sink.segment(&b1, &self.origin(), chord, 1.0);
            sink.end_loop();
        }
        Step::Done(SliceOutcome {
            perimeter: self.total,
            open: self.open,
        })
    }

    /// After a branch ended: the next branch, or the end of the slice.
    #[inline]
    fn after_branch<S: SliceSink>(
        &mut self,
        surf: &SliceSurface,
        bound: f64,
        sink: &mut S,
    ) -> Step {
        self.in_branch = false;
        if self.total > bound {
            return Step::Failed;
        }
        if self.begin_branch(surf) {
            Step::Continue(self.total)
        } else {
            self.finish(sink)
        }
    }

    /// Steps until the lower bound exceeds `limit` or the walk ends. Plain
    /// steps through interior faces run on local copies of the walk state
    /// (kept in registers); anything else — a branch to begin, the boundary,
    /// the return to `p`, the cut — is left to [`Walker::step`], which redoes
    /// that step's arithmetic in the same order (same bits).
    #[inline]
    pub fn run_to<S: SliceSink>(
        &mut self,
        surf: &SliceSurface,
        bound: f64,
        limit: f64,
        max_steps: usize,
        sink: &mut S,
    ) -> Step {
        loop {
            if self.in_branch {
                if let Some(lb) = self.plain_steps(surf, bound, limit, max_steps, sink) {
                    return Step::Continue(lb);
                }
            }
            match self.step(surf, bound, max_steps, sink) {
                Step::Continue(b) if b <= limit => {}
                r => return r,
            }
        }
    }

    /// The plain steps of [`Walker::run_to`]: `Some(lb)` after the step whose
    /// lower bound passed `limit`, `None` before a step that is not plain.
    ///
    /// The lower bound is tested after every fourth step only. It never
    /// decreases along a walk (triangle inequality: a segment is at least as
    /// long as the change of the straight way back to the anchor), so a
    /// bound passed between two tests is still passed at the next one, or at
    /// the next step [`Walker::step`] takes: the walk stops at most three
    /// steps later and ends the same way (short of a test that rounding
    /// alone decides: the MSP and refined-MSP outputs of dilo, neptune, cow
    /// and the 29 k armadillo are bit-identical). For a sink that ignores segments
    /// the square roots of the four segment lengths are taken together.
    /// `len` adds the same terms in the same order: the same bits.
    #[inline(always)]
    fn plain_steps<S: SliceSink>(
        &mut self,
        surf: &SliceSurface,
        bound: f64,
        limit: f64,
        max_steps: usize,
        sink: &mut S,
    ) -> Option<f64> {
        const K: usize = 4;
        let (p, pp, n) = (self.p, self.pp, self.n);
        let (before, anchor, sign) = (self.before, self.anchor, self.sign);
        let mut next = self.rec.adj[self.s];
        let mut s = self.s;
        let (mut u, mut w, mut du, mut dw) = (self.u, self.w, self.du, self.dw);
        let (mut prev, mut len, mut steps) = (self.prev, self.len, self.steps);
        let mut moved = None;
        let mut sq = [0.0f64; K];
        let mut k = 0;
        let out = loop {
            if steps + 1 > max_steps || next == NONE {
                break None;
            }
            let t = (next & 3) as usize;
            let r = &surf.faces[(next >> 2) as usize];
            let c = r.v[PREV[t]];
            if c == p {
                break None;
            }
            let x = crossing(surf, pp, u, du, w, dw);
            if S::IGNORES_SEGMENTS {
                sq[k] = (x.y - prev.y).length_squared();
            } else {
                let seg = (x.y - prev.y).length();
                sink.segment(&prev, &x, seg, sign);
                len += seg;
            }
            k += 1;
            steps += 1;
            let dc = (surf.pos[c as usize] - pp).dot(n);
            (s, u, du, w, dw) = exit_edge(r, t, c, dc, (u, du, dw));
            next = r.adj[s];
            moved = Some(r);
            prev = x;
            if k == K {
                k = 0;
                if S::IGNORES_SEGMENTS {
                    for q in sq {
                        len += q.sqrt();
                    }
                }
                let lb = before + len + (prev.y - anchor).length();
                if lb > bound {
                    break None;
                }
                if lb > limit {
                    break Some(lb);
                }
            }
        };
        if S::IGNORES_SEGMENTS {
            for q in &sq[..k] {
                len += q.sqrt();
            }
        }
        if let Some(r) = moved {
            (self.rec, self.s) = (*r, s);
            (self.u, self.w, self.du, self.dw) = (u, w, du, dw);
            (self.prev, self.len, self.steps) = (prev, len, steps);
        }
        out
    }

    /// Walks one face further. `bound`: give up once the slice is certainly
    /// longer; `max_steps`: give up after this many face steps in all.
    #[inline]
    pub fn step<S: SliceSink>(
        &mut self,
        surf: &SliceSurface,
        bound: f64,
        max_steps: usize,
        sink: &mut S,
    ) -> Step {
        if !self.in_branch && !self.begin_branch(surf) {
            return self.finish(sink);
        }
        let x = crossing(surf, self.pp, self.u, self.du, self.w, self.dw);
        let seg = (x.y - self.prev.y).length();
        self.len += seg;
        sink.segment(&self.prev, &x, seg, self.sign);
        self.steps += 1;
        let lb = self.before + self.len + (x.y - self.anchor).length();
        if lb > bound || self.steps > max_steps {
            return Step::Failed;
        }
        let next = self.rec.adj[self.s];
        if next == NONE {
            self.total += self.len;
            self.open = true;
            if let Some(b1) = self.pending.take() {
                let chord = (b1.y - x.y).length();
                self.total += chord;
                sink.segment(&x, &b1, chord, -1.0);
                sink.end_loop();
            } else {
                self.pending = Some(x);
            }
            return self.after_branch(surf, bound, sink);
        }
        let f = next >> 2;
        let t = (next & 3) as usize;
        self.rec = surf.faces[f as usize];
        let c = self.rec.v[PREV[t]];
        if c == self.p {
            let seg = x.y.length();
            self.len += seg;
            sink.segment(&x, &self.origin(), seg, self.sign);
            self.total += self.len;
            if let Some(k) = self.cross[..self.nc].iter_mut().find(|k| k.0 == f) {
                k.2 = true;
            }
            sink.end_loop();
            return self.after_branch(surf, bound, sink);
        }
        let dc = (surf.pos[c as usize] - self.pp).dot(self.n);
        (self.s, self.u, self.du, self.w, self.dw) =
            exit_edge(&self.rec, t, c, dc, (self.u, self.du, self.dw));
        self.prev = x;
        Step::Continue(lb)
    }
}

/// The edge a walk leaves face `r` through, having entered it through its
/// side `t` from the edge `(u, w)` (signed distances `du`, `dw`), when the
/// third corner `c` has signed distance `dc`: c on `v[t]`'s side → side t+1
/// (`v[t+1]` → c), else side t+2 (c → `v[t]`). Returns (side, u, du, w, dw).
#[inline(always)]
fn exit_edge(
    r: &FaceRec,
    t: usize,
    c: u32,
    dc: f64,
    (u, du, dw): (u32, f64, f64),
) -> (usize, u32, f64, u32, f64) {
    let vt = r.v[t];
    let first = vt == u;
    let d0 = select_f64(first, du, dw);
    let d1 = select_f64(first, dw, du);
    let keep = (dc < 0.0) == (d0 < 0.0);
    (
        select_usize(keep, NEXT[t], PREV[t]),
        select_u32(keep, r.v[NEXT[t]], c),
        select_f64(keep, d1, dc),
        select_u32(keep, c, vt),
        select_f64(keep, dc, d0),
    )
}

/// `if c { a } else { b }` written with masks. LLVM still picks, per use,
/// a branch or a conditional move; written as an `if`, the whole exit choice
/// was one branch. On neptune (one thread, MSP k = 8, min of 10 alternating
/// runs) this form is 2–7 % faster, the same bits; every select forced to a
/// conditional move (`-x86-cmov-converter=false`) is 25 % slower: the walk
/// then waits for each step's distances before loading the next face.
#[inline(always)]
fn select_f64(c: bool, a: f64, b: f64) -> f64 {
    let m = (c as u64).wrapping_neg();
    f64::from_bits((a.to_bits() & m) | (b.to_bits() & !m))
}

#[inline(always)]
fn select_u32(c: bool, a: u32, b: u32) -> u32 {
    let m = (c as u32).wrapping_neg();
    (a & m) | (b & !m)
}

#[inline(always)]
fn select_usize(c: bool, a: usize, b: usize) -> usize {
    let m = (c as usize).wrapping_neg();
    (a & m) | (b & !m)
}

/// Walks the slice of the plane through vertex `p` with unit normal `n` to
/// its end. `None` when cut short (longer than `bound`, more than
/// `max_steps` face steps) or the plane does not enter `p`'s one-ring.
pub fn walk_slice<S: SliceSink>(
    surf: &SliceSurface,
    p: u32,
    n: Vec3,
    bound: f64,
    max_steps: usize,
    sink: &mut S,
) -> Option<SliceOutcome> {
    let mut w = Walker::start(surf, p, n)?;
    loop {
        match w.run_to(surf, bound, f64::INFINITY, max_steps, sink) {
            Step::Continue(_) => {}
            Step::Done(o) => return Some(o),
            Step::Failed => return None,
        }
    }
}

#[inline(always)]
fn crossing(surf: &SliceSurface, pp: Vec3, u: u32, du: f64, w: u32, dw: f64) -> Sample {
    let (a, da, b, db) = if du < 0.0 {
        (u, du, w, dw)
    } else {
        (w, dw, u, du)
    };
    let pa = surf.pos[a as usize];
    let pb = surf.pos[b as usize];
    let t = da / (da - db);
    Sample {
        y: (pa - pp) + (pb - pa) * t,
        a,
        b,
        t,
    }
}
