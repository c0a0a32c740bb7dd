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

use super::surface::SliceSurface;
use crate::mesh::{Vec3, NONE};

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
    /// A segment `s0 → s1` of length `len`; `sign` is its orientation within
    /// its closed loop (±1), for signed areas.
    fn segment(&mut self, s0: &Sample, s1: &Sample, len: f64, sign: f64);
    /// The current closed loop is complete.
    fn end_loop(&mut self) {}
}

/// A sink that ignores everything: perimeter only.
pub struct NullSink;
impl SliceSink for NullSink {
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

/// Perimeter and kind of a walked slice.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SliceOutcome {
    pub perimeter: f64,
    /// Reached the mesh boundary (closed with a chord).
    pub open: bool,
}

enum Branch {
    Closed { end_face: u32, len: f64 },
    Boundary { end: Sample, len: f64 },
    Aborted,
}

const MAX_CROSSINGS: usize = 16;

/// Walks the slice of the plane through vertex `p` with unit normal `n`.
///
/// Returns `None` when the walk was cut short (longer than `bound`, more than
/// `max_steps` face steps) or the plane does not enter `p`'s one-ring.
pub fn walk_slice<S: SliceSink>(
    surf: &SliceSurface,
    p: u32,
    n: Vec3,
    bound: f64,
    max_steps: usize,
    sink: &mut S,
) -> Option<SliceOutcome> {
    let pp = surf.pos[p as usize];
    let mut cross = [(0u32, 0u8, false); MAX_CROSSINGS];
    let mut nc = 0;
    for &f in surf.topo.vertex_faces(p as usize) {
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
    let mut total = 0.0;
    let mut open = false;
    let mut pending: Option<Sample> = None;
    let origin = Sample {
        y: Vec3::ZERO,
        a: p,
        b: p,
        t: 0.0,
    };
    let mut steps = 0usize;
    for ci in 0..nc {
        if cross[ci].2 {
            continue;
        }
        cross[ci].2 = true;
        let (anchor, sign) = match &pending {
            Some(b1) => (b1.y, -1.0),
            None => (Vec3::ZERO, 1.0),
        };
        let lim = Limits {
            bound,
            before: total,
            anchor,
            max_steps,
        };
        match branch(
            surf,
            p,
            pp,
            n,
            cross[ci].0,
            cross[ci].1 as usize,
            sign,
            &lim,
            &mut steps,
            sink,
        ) {
            Branch::Aborted => return None,
            Branch::Closed { end_face, len } => {
                total += len;
                if let Some(c) = cross[..nc].iter_mut().find(|c| c.0 == end_face) {
                    c.2 = true;
                }
                sink.end_loop();
            }
            Branch::Boundary { end, len } => {
                total += len;
                open = true;
                if let Some(b1) = pending.take() {
                    let chord = (b1.y - end.y).length();
                    total += chord;
                    sink.segment(&end, &b1, chord, -1.0);
                    sink.end_loop();
                } else {
                    pending = Some(end);
                }
            }
        }
        if total > bound {
            return None;
        }
    }
    if let Some(b1) = pending {
        // Only one branch (p on the boundary): close back to p.
        let chord = b1.y.length();
        total += chord;
        sink.segment(&b1, &origin, chord, 1.0);
        sink.end_loop();
    }
    Some(SliceOutcome {
        perimeter: total,
        open,
    })
}

struct Limits {
    bound: f64,
    before: f64,
    anchor: Vec3,
    max_steps: usize,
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

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn branch<S: SliceSink>(
    surf: &SliceSurface,
    p: u32,
    pp: Vec3,
    n: Vec3,
    mut f: u32,
    mut s: usize,
    sign: f64,
    lim: &Limits,
    steps: &mut usize,
    sink: &mut S,
) -> Branch {
    let mut rec = surf.faces[f as usize];
    let mut u = rec.v[s];
    let mut w = rec.v[(s + 1) % 3];
    let mut du = (surf.pos[u as usize] - pp).dot(n);
    let mut dw = (surf.pos[w as usize] - pp).dot(n);
    let mut prev = Sample {
        y: Vec3::ZERO,
        a: p,
        b: p,
        t: 0.0,
    };
    let mut len = 0.0;
    loop {
        let x = crossing(surf, pp, u, du, w, dw);
        let seg = (x.y - prev.y).length();
        len += seg;
        sink.segment(&prev, &x, seg, sign);
        *steps += 1;
        if lim.before + len + (x.y - lim.anchor).length() > lim.bound || *steps > lim.max_steps {
            return Branch::Aborted;
        }
        let next = rec.adj[s];
        if next == NONE {
            return Branch::Boundary { end: x, len };
        }
        f = next >> 2;
        let t = (next & 3) as usize;
        rec = surf.faces[f as usize];
        let (d0, d1) = if rec.v[t] == u { (du, dw) } else { (dw, du) };
        let c = rec.v[(t + 2) % 3];
        if c == p {
            let seg = x.y.length();
            len += seg;
            let origin = Sample {
                y: Vec3::ZERO,
                a: p,
                b: p,
                t: 0.0,
            };
            sink.segment(&x, &origin, seg, sign);
            return Branch::Closed { end_face: f, len };
        }
        let dc = (surf.pos[c as usize] - pp).dot(n);
        if (dc < 0.0) == (d0 < 0.0) {
            // c on v[t]'s side: leave through side t+1 (v[t+1] → c).
            s = (t + 1) % 3;
            u = rec.v[s];
            du = d1;
            w = c;
            dw = dc;
        } else {
            // leave through side t+2 (c → v[t]).
            s = (t + 2) % 3;
            u = c;
            du = dc;
            w = rec.v[t];
            dw = d0;
        }
        prev = x;
    }
}
