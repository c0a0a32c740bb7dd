//! Measuring a walked slice: area centroid, slice-deviation error (Eq. 3.2)
//! and the weighted average normal of Eq. 3.4, in one sink.

use super::slice::{Recorder, Sample, SliceSink};
use crate::mesh::Vec3;

/// Sign-aligns `v` with `r` (plane normals have no sign).
#[inline]
pub fn align(v: Vec3, r: Vec3) -> Vec3 {
    // A multiply by ±1 (exact, the same bits as negating) instead of a
    // branch: plane normals have random signs, so the branch would be
    // mispredicted half the time.
    v * if v.dot(r) < 0.0 { -1.0 } else { 1.0 }
}

/// `acos(x)` for `x ∈ [0, 1]`, Abramowitz & Stegun 4.4.46: absolute error
/// ≤ 2·10⁻⁸ rad, deterministic, several times cheaper than libm's. The
/// polynomial is evaluated by Estrin's scheme (pairs, then `x²`, then `x⁴`):
/// a dependency chain of three levels instead of Horner's seven.
#[inline]
pub fn acos01(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    let x2 = x * x;
    let x4 = x2 * x2;
    let q0 = 1.5707963050 + x * -0.2145988016;
    let q1 = 0.0889789874 + x * -0.0501743046;
    let q2 = 0.0308918810 + x * -0.0170881256;
    let q3 = 0.0066700901 + x * -0.0012624911;
    let p = (q0 + x2 * q1) + x4 * (q2 + x2 * q3);
    (1.0 - x).sqrt() * p
}

/// What [`SliceMeasure`] needs from the first MSP pass.
pub struct PassOne<'a> {
    /// Slice normal per vertex.
    pub normals: &'a [Vec3],
    /// Slice-deviation error per vertex (for Eq. 3.4), if known.
    pub dev: Option<&'a [f64]>,
    /// ε added to `c_dev` in Eq. 3.4's weights.
    pub epsilon: f64,
}

/// Accumulates, along a slice of the plane with normal `m`:
/// - the area centroid (shoelace over each closed loop in its plane, loops
///   made positive, then summed) and the length-weighted centroid as a
///   fallback for near-zero area;
/// - `∫ acos(|m·n_q|) dq` (Eq. 3.2), `n_q` interpolated linearly along the
///   mesh edge `q` lies on and normalised, trapezoid rule per segment;
/// - `∫ n_q / (c_dev(q) + ε) dq` (Eq. 3.4), `n_q` sign-aligned with `m`.
pub struct SliceMeasure<'a> {
    pub m: Vec3,
    pass: PassOne<'a>,
    pub length: f64,
    area2: f64,
    cen: Vec3,
    loop_area2: f64,
    loop_cen: Vec3,
    lcen: Vec3,
    pub dev_integral: f64,
    pub n_avg: Vec3,
    /// The last sample's derived values, reused by the next segment.
    /// (edge `a`, edge `b`, bits of `t`) of that sample; `a = b = u32::MAX`
    /// before the first one.
    last_key: (u32, u32, u64),
    last: SampleValues,
}

/// Per-thread buffers for measuring recorded walks ([`SliceMeasure::measure`]).
#[derive(Default)]
pub struct Buffers {
    pub rec: Recorder,
    pub scratch: MeasureScratch,
}

/// Per-thread scratch of [`SliceMeasure::measure`].
#[derive(Default)]
pub struct MeasureScratch {
    gathered: Vec<Gathered>,
    vals: Vec<SampleValues>,
}

/// [`SliceMeasure::gather`]'s output for one sample.
type Gathered = (Vec3, Vec3, f64, bool);

/// The derived values of one slice sample: interpolated normal, deviation
/// angle, Eq. 3.4 weight.
#[derive(Clone, Copy)]
pub struct SampleValues {
    n: Vec3,
    f: f64,
    w: f64,
}

impl<'a> SliceMeasure<'a> {
    pub fn new(m: Vec3, pass: PassOne<'a>) -> Self {
        SliceMeasure {
            m,
            pass,
            length: 0.0,
            area2: 0.0,
            cen: Vec3::ZERO,
            loop_area2: 0.0,
            loop_cen: Vec3::ZERO,
            lcen: Vec3::ZERO,
            dev_integral: 0.0,
            n_avg: Vec3::ZERO,
            last_key: (u32::MAX, u32::MAX, 0),
            last: SampleValues {
                n: Vec3::ZERO,
                f: 0.0,
                w: 0.0,
            },
        }
    }

    /// The slice normals at the ends of a sample's edge, aligned with `m`
    /// and interpolated linearly (not normalised), and the one at end `a`.
    #[inline(always)]
    fn lerp_normal(&self, s: &Sample) -> (Vec3, Vec3) {
        let na = align(self.pass.normals[s.a as usize], self.m);
        if s.a == s.b {
            return (na, na);
        }
        let nb = align(self.pass.normals[s.b as usize], self.m);
        (na + (nb - na) * s.t, na)
    }

    /// `c_dev(q) + ε`, `c_dev` interpolated along the edge: Eq. 3.4's
    /// weight is its inverse.
    #[inline(always)]
    fn dev_eps(&self, dev: &[f64], s: &Sample) -> f64 {
        let (a, b) = (dev[s.a as usize], dev[s.b as usize]);
        a + (b - a) * s.t + self.pass.epsilon
    }

    /// `|m·n_q|` from the interpolated normal `v` (not normalised) and the
    /// one at end `a`, for pass 2 (which needs only the angle).
    #[inline(always)]
    fn cos_of(&self, v: Vec3, na: Vec3) -> f64 {
        let len = v.length();
        if len > 0.0 && len.is_finite() {
            self.m.dot(v).abs() / len
        } else {
            self.m.dot(na).abs()
        }
    }

    /// Mean slice-deviation error `c_dev` (Eq. 3.2), in `[0, π/2]`.
    pub fn deviation(&self) -> f64 {
        if self.length > 0.0 {
            self.dev_integral / self.length
        } else {
            0.0
        }
    }

    /// Slice centroid relative to `p`; `tiny_area2` is twice the area below
    /// which the length-weighted centroid is used instead. So is it when the
    /// area centroid lies farther from `p` than the slice's length: every
    /// point of a slice through `p` is within its length of `p`, and so is
    /// the centroid of the area a simple slice bounds — farther, the signed
    /// areas of a self-crossing slice cancelled (TOSCA horse10, vertex 17816:
    /// a slice 11 long whose area centroid was 430 away, a spike out of the
    /// shrunk mesh and a skeleton edge across the scene).
    pub fn centroid(&self, tiny_area2: f64) -> Vec3 {
        let area_centroid = (self.area2.abs() > tiny_area2).then(|| self.cen / (3.0 * self.area2));
        if let Some(c) = area_centroid.filter(|c| c.length() <= self.length) {
            c
        } else if self.length > 0.0 {
            self.lcen / self.length
        } else {
            Vec3::ZERO
        }
    }
}

impl SliceMeasure<'_> {
    #[inline(always)]
    fn values(&self, s: &Sample) -> SampleValues {
        // A sample is fixed by its edge and parameter.
        if self.last_key == key(s) {
            return self.last;
        }
        self.values_of(s)
    }

    /// The derived values of a sample (no cache).
    #[inline(always)]
    fn values_of(&self, s: &Sample) -> SampleValues {
        self.finish(self.gather(s))
    }

    /// First stage of [`SliceMeasure::values_of`]: the loads and the
    /// interpolation (normal along the edge, the one at end `a`, `c_dev + ε`
    /// with `PassOne::dev`, whether the sample is a vertex).
    #[inline(always)]
    fn gather(&self, s: &Sample) -> Gathered {
        let (v, na) = self.lerp_normal(s);
        let de = self.pass.dev.map_or(0.0, |dev| self.dev_eps(dev, s));
        (v, na, de, s.a == s.b)
    }

    /// Second stage: the roots, the division and `acos`.
    #[inline(always)]
    fn finish(&self, (v, na, de, vertex): Gathered) -> SampleValues {
        if self.pass.dev.is_none() {
            // Pass 2 needs only acos|m·n_q|: skip normalising n_q itself.
            return SampleValues {
                n: Vec3::ZERO,
                f: acos01(self.cos_of(v, na)),
                w: 0.0,
            };
        }
        let n = if vertex { na } else { v.normalize_or(na) };
        SampleValues {
            n,
            f: acos01(self.m.dot(n).abs()),
            w: 1.0 / de,
        }
    }

    /// Adds segment `s0 → s1` with the derived values of its ends.
    #[inline(always)]
    fn accumulate(
        &mut self,
        s0: &Sample,
        s1: &Sample,
        len: f64,
        sign: f64,
        v0: SampleValues,
        v1: SampleValues,
    ) {
        let a = s0.y.cross(s1.y).dot(self.m) * sign;
        self.loop_area2 += a;
        self.loop_cen += (s0.y + s1.y) * a;
        self.lcen += (s0.y + s1.y) * (0.5 * len);
        self.length += len;
        self.last_key = key(s1);
        self.last = v1;
        self.dev_integral += 0.5 * (v0.f + v1.f) * len;
        if self.pass.dev.is_some() {
            self.n_avg += (v0.n * v0.w + v1.n * v1.w) * (0.5 * len);
        }
    }

    /// Measures a recorded walk: the same sums in the same order as
    /// [`Recorder::replay`] into this sink (same bits), but the derived
    /// values of all samples — independent of each other — are computed
    /// first, in one loop the CPU can overlap, before the sums.
    pub fn measure(&mut self, rec: &Recorder, scratch: &mut MeasureScratch) {
        let (segments, ends) = rec.parts();
        self.values_all(segments, scratch);
        let vals = &scratch.vals;
        let mut e = 0;
        for (i, (s0, s1, len, sign)) in segments.iter().enumerate() {
            while e < ends.len() && ends[e] == i {
                self.end_loop();
                e += 1;
            }
            let v0 = if i > 0 && key(&segments[i - 1].1) == key(s0) {
                vals[i - 1]
            } else {
                self.values_of(s0)
            };
            self.accumulate(s0, s1, *len, *sign, v0, vals[i]);
        }
        for _ in e..ends.len() {
            self.end_loop();
        }
    }
}

impl SliceMeasure<'_> {
    /// [`SliceMeasure::values_of`] of every segment's end, stage by stage:
    /// all the gathers first, then all the roots, divisions and `acos`. In
    /// one loop each sample was a long dependent chain (two square roots and
    /// a division after the loads); split, the short iterations of each loop
    /// overlap. The same operations per sample: the same bits.
    fn values_all(&self, segments: &[(Sample, Sample, f64, f64)], sc: &mut MeasureScratch) {
        sc.gathered.clear();
        sc.gathered
            .extend(segments.iter().map(|(_, s1, _, _)| self.gather(s1)));
        sc.vals.clear();
        sc.vals.extend(sc.gathered.iter().map(|&g| self.finish(g)));
    }
}

/// A sample is fixed by its edge and parameter.
#[inline(always)]
fn key(s: &Sample) -> (u32, u32, u64) {
    (s.a, s.b, s.t.to_bits())
}

impl SliceSink for SliceMeasure<'_> {
    #[inline(always)]
    fn segment(&mut self, s0: &Sample, s1: &Sample, len: f64, sign: f64) {
        let v0 = self.values(s0);
        let v1 = self.values(s1);
        self.accumulate(s0, s1, len, sign, v0, v1);
    }

    fn end_loop(&mut self) {
        if self.loop_area2 < 0.0 {
            self.loop_area2 = -self.loop_area2;
            self.loop_cen = -self.loop_cen;
        }
        self.area2 += self.loop_area2;
        self.cen += self.loop_cen;
        self.loop_area2 = 0.0;
        self.loop_cen = Vec3::ZERO;
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn fast_acos_is_within_2e8() {
        for i in 0..=100_000 {
            let x = i as f64 / 100_000.0;
            assert!((super::acos01(x) - x.acos()).abs() < 2.5e-8, "{x}");
        }
    }
}
