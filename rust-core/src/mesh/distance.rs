//! Two-sided surface distance between meshes, by sampling: area-weighted
//! deterministic samples on each surface, nearest points on the other through
//! a BVH ([`crate::sdf::bvh::Bvh::closest`]). Used to compare simplifications.

use super::{Mesh, Vec3};
use crate::sdf::bvh::Bvh;
use rayon::prelude::*;

/// Area-weighted sample points, deterministic.
pub fn samples(m: &Mesh, n: usize) -> Vec<Vec3> {
    let mut cdf = Vec::with_capacity(m.n_faces());
    let mut acc = 0.0;
    for f in 0..m.n_faces() {
        let c = m.corners(f);
        acc += 0.5 * (c[1] - c[0]).cross(c[2] - c[0]).length();
        cdf.push(acc);
    }
    let mut state = 0x9e3779b97f4a7c15u64;
    let mut rnd = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let x = rnd() * acc;
            let f = cdf.partition_point(|&c| c < x).min(m.n_faces() - 1);
            let (mut u, mut v) = (rnd(), rnd());
            if u + v > 1.0 {
                u = 1.0 - u;
                v = 1.0 - v;
            }
            let c = m.corners(f);
            c[0] + (c[1] - c[0]) * u + (c[2] - c[0]) * v
        })
        .collect()
}

/// Mean and max of the two-sided distance between `a` and `b`, `n` samples a side.
pub fn surface_distance(a: &Mesh, b: &Mesh, n: usize) -> (f64, f64) {
    let one_side = |from: &Mesh, to: &Mesh| -> (f64, f64, usize) {
        let bvh = Bvh::new(to);
        let pts = samples(from, n);
        let d: Vec<f64> = pts
            .par_iter()
            .map(|&p| bvh.closest(p).map_or(f64::INFINITY, |(d2, _)| d2.sqrt()))
            .collect();
        (
            d.iter().sum(),
            d.iter().copied().fold(0.0, f64::max),
            d.len(),
        )
    };
    let (s1, m1, n1) = one_side(a, b);
    let (s2, m2, n2) = one_side(b, a);
    ((s1 + s2) / (n1 + n2).max(1) as f64, m1.max(m2))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;

    #[test]
    fn distance_between_concentric_spheres_is_the_radius_gap() {
        let a = shapes::icosphere(1.0, 4);
        let mut b = a.clone();
        for p in &mut b.positions {
            *p *= 1.1;
        }
        let (mean, max) = surface_distance(&a, &b, 5000);
        assert!((mean - 0.1).abs() < 0.01, "{mean}");
        assert!(max < 0.12);
        let (m0, x0) = surface_distance(&a, &a, 1000);
        assert!(m0 < 1e-12 && x0 < 1e-12);
    }
}
