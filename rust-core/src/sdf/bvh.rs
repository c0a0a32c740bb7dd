//! A compact bounding-volume hierarchy over triangles for ray queries and
//! closest-point queries: binned-SAH build (12 bins per axis), flat node
//! array, stack traversal, Möller–Trumbore intersection, Ericson's
//! closest point on a triangle.

use crate::mesh::{Mesh, Vec3};

#[derive(Clone, Copy, Debug)]
struct Node {
    lo: Vec3,
    hi: Vec3,
    /// Leaf: first triangle in `order`; inner: index of the left child (the
    /// right child follows the whole left subtree at `right`).
    start: u32,
    /// Leaf: triangle count (> 0); inner: 0.
    count: u32,
    right: u32,
}

/// A BVH over a mesh's triangles.
pub struct Bvh {
    nodes: Vec<Node>,
    order: Vec<u32>,
    tris: Vec<[Vec3; 3]>,
}

/// The nearest hit of a ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f64,
    pub face: u32,
}

const BINS: usize = 12;
const LEAF: usize = 4;

fn area(lo: Vec3, hi: Vec3) -> f64 {
    let d = (hi - lo).max(Vec3::ZERO);
    2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
}

impl Bvh {
    pub fn new(mesh: &Mesh) -> Bvh {
        let tris: Vec<[Vec3; 3]> = (0..mesh.n_faces()).map(|f| mesh.corners(f)).collect();
        let cent: Vec<Vec3> = tris.iter().map(|t| (t[0] + t[1] + t[2]) / 3.0).collect();
        let mut order: Vec<u32> = (0..tris.len() as u32).collect();
        let mut nodes = Vec::with_capacity(2 * tris.len() / LEAF + 1);
        build(&tris, &cent, &mut order, 0, tris.len(), &mut nodes);
        Bvh { nodes, order, tris }
    }

    /// Nearest hit with `t ∈ (t_min, t_max)` accepted by `accept(face, t)`.
    pub fn nearest(
        &self,
        o: Vec3,
        d: Vec3,
        t_min: f64,
        t_max: f64,
        accept: impl Fn(u32, f64) -> bool,
    ) -> Option<Hit> {
        if self.nodes.is_empty() {
            return None;
        }
        // No zero components: 0·∞ would be NaN in the slab test.
        let safe = |c: f64| {
            if c.abs() < 1e-300 {
                1e-300f64.copysign(c)
            } else {
                c
            }
        };
        let inv = Vec3::ONE / Vec3::new(safe(d.x), safe(d.y), safe(d.z));
        let mut best: Option<Hit> = None;
        let mut t_far = t_max;
        let mut stack = [0u32; 64];
        let mut sp = 1;
        while sp > 0 {
            sp -= 1;
            let node = &self.nodes[stack[sp] as usize];
            if !slab(node.lo, node.hi, o, inv, t_min, t_far) {
                continue;
            }
            if node.count > 0 {
                for &f in &self.order[node.start as usize..(node.start + node.count) as usize] {
                    if let Some(t) = intersect(&self.tris[f as usize], o, d) {
                        if t > t_min && t < t_far && accept(f, t) {
                            t_far = t;
                            best = Some(Hit { t, face: f });
                        }
                    }
                }
            } else if sp + 2 <= stack.len() {
                stack[sp] = node.right;
                stack[sp + 1] = node.start;
                sp += 2;
            }
        }
        best
    }
}

impl Bvh {
    /// The squared distance from `p` to the nearest triangle and that
    /// triangle (nearest child first, pruned by box distance).
    pub fn closest(&self, p: Vec3) -> Option<(f64, u32)> {
        if self.nodes.is_empty() {
            return None;
        }
        let box_d2 = |n: &Node| (n.lo - p).max(p - n.hi).max(Vec3::ZERO).length_squared();
        let mut best = (f64::INFINITY, u32::MAX);
        let mut stack = [0u32; 64];
        let mut sp = 1;
        while sp > 0 {
            sp -= 1;
            let node = &self.nodes[stack[sp] as usize];
            if box_d2(node) >= best.0 {
                continue;
            }
            if node.count > 0 {
                for &f in &self.order[node.start as usize..(node.start + node.count) as usize] {
                    let d2 = closest_on_triangle(&self.tris[f as usize], p).distance_squared(p);
                    if d2 < best.0 {
                        best = (d2, f);
                    }
                }
            } else if sp + 2 <= stack.len() {
                let (l, r) = (node.start, node.right);
                let (dl, dr) = (
                    box_d2(&self.nodes[l as usize]),
                    box_d2(&self.nodes[r as usize]),
                );
                // Push the farther child first so the nearer is popped first.
                let (first, second) = if dl <= dr { (r, l) } else { (l, r) };
                stack[sp] = first;
                stack[sp + 1] = second;
                sp += 2;
            }
        }
        (best.1 != u32::MAX).then_some(best)
    }
}

/// The point of triangle `t` closest to `p` (Ericson, Real-Time Collision
/// Detection §5.1.5).
pub fn closest_on_triangle(t: &[Vec3; 3], p: Vec3) -> Vec3 {
    let (a, b, c) = (t[0], t[1], t[2]);
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    a + ab * v + ac * w
}

#[inline]
fn slab(lo: Vec3, hi: Vec3, o: Vec3, inv: Vec3, t0: f64, t1: f64) -> bool {
    let a = (lo - o) * inv;
    let b = (hi - o) * inv;
    let tmin = a.min(b).max_element().max(t0);
    let tmax = a.max(b).min_element().min(t1);
    tmin <= tmax
}

/// Möller–Trumbore; both sides count.
#[inline]
fn intersect(t: &[Vec3; 3], o: Vec3, d: Vec3) -> Option<f64> {
    let e1 = t[1] - t[0];
    let e2 = t[2] - t[0];
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-300 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - t[0];
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    Some(e2.dot(q) * inv)
}

fn build(
    tris: &[[Vec3; 3]],
    cent: &[Vec3],
    order: &mut [u32],
    start: usize,
    end: usize,
    nodes: &mut Vec<Node>,
) -> u32 {
    let idx = nodes.len() as u32;
    let (mut lo, mut hi) = (Vec3::splat(f64::INFINITY), Vec3::splat(f64::NEG_INFINITY));
    let (mut clo, mut chi) = (lo, hi);
    for &f in &order[start..end] {
        for v in tris[f as usize] {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        clo = clo.min(cent[f as usize]);
        chi = chi.max(cent[f as usize]);
    }
    nodes.push(Node {
        lo,
        hi,
        start: start as u32,
        count: (end - start) as u32,
        right: 0,
    });
    let n = end - start;
    if n <= LEAF {
        return idx;
    }
    // Binned SAH over the centroid bounds' longest axis.
    let ext = chi - clo;
    let axis = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    let (c0, span) = (clo[axis], ext[axis]);
    let mid = if span <= 0.0 {
        start + n / 2
    } else {
        let bin =
            |f: u32| (((cent[f as usize][axis] - c0) / span * BINS as f64) as usize).min(BINS - 1);
        let mut cnt = [0usize; BINS];
        let mut blo = [Vec3::splat(f64::INFINITY); BINS];
        let mut bhi = [Vec3::splat(f64::NEG_INFINITY); BINS];
        for &f in &order[start..end] {
            let b = bin(f);
            cnt[b] += 1;
            for v in tris[f as usize] {
                blo[b] = blo[b].min(v);
                bhi[b] = bhi[b].max(v);
            }
        }
        let mut best = (f64::INFINITY, BINS / 2);
        for split in 1..BINS {
            let (mut l, mut h, mut nl) = (
                Vec3::splat(f64::INFINITY),
                Vec3::splat(f64::NEG_INFINITY),
                0,
            );
            for b in 0..split {
                l = l.min(blo[b]);
                h = h.max(bhi[b]);
                nl += cnt[b];
            }
            let (mut l2, mut h2, mut nr) = (
                Vec3::splat(f64::INFINITY),
                Vec3::splat(f64::NEG_INFINITY),
                0,
            );
            for b in split..BINS {
                l2 = l2.min(blo[b]);
                h2 = h2.max(bhi[b]);
                nr += cnt[b];
            }
            if nl == 0 || nr == 0 {
                continue;
            }
            let cost = area(l, h) * nl as f64 + area(l2, h2) * nr as f64;
            if cost < best.0 {
                best = (cost, split);
            }
        }
        let split = best.1;
        let slice = &mut order[start..end];
        let mut i = 0;
        for j in 0..slice.len() {
            if bin(slice[j]) < split {
                slice.swap(i, j);
                i += 1;
            }
        }
        if i == 0 || i == n {
            start + n / 2
        } else {
            start + i
        }
    };
    let left = build(tris, cent, order, start, mid, nodes);
    let right = build(tris, cent, order, mid, end, nodes);
    let node = &mut nodes[idx as usize];
    node.count = 0;
    node.start = left;
    node.right = right;
    idx
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;

    #[test]
    fn closest_point_matches_brute_force() {
        let m = shapes::torus(2.0, 0.5, 40, 16);
        let bvh = Bvh::new(&m);
        for i in 0..300 {
            let a = i as f64 * 0.377;
            let p = Vec3::new(3.0 * a.cos(), 2.5 * (1.3 * a).sin(), (0.7 * a).cos());
            let brute = (0..m.n_faces())
                .map(|f| closest_on_triangle(&m.corners(f), p).distance_squared(p))
                .fold(f64::INFINITY, f64::min);
            let (d2, f) = bvh.closest(p).unwrap();
            assert!(
                (d2 - brute).abs() <= 1e-12 * (1.0 + brute),
                "{d2} vs {brute}"
            );
            assert!(
                (closest_on_triangle(&m.corners(f as usize), p).distance_squared(p) - d2).abs()
                    < 1e-15
            );
        }
    }

    #[test]
    fn rays_from_the_centre_hit_the_sphere_at_its_radius() {
        let m = shapes::icosphere(2.0, 4);
        let bvh = Bvh::new(&m);
        for i in 0..200 {
            let a = i as f64 * 0.731;
            let d = Vec3::new(
                a.cos() * (a * 0.3).sin(),
                a.sin() * (a * 0.3).sin(),
                (a * 0.3).cos(),
            )
            .normalize();
            let h = bvh
                .nearest(Vec3::ZERO, d, 0.0, f64::INFINITY, |_, _| true)
                .unwrap();
            assert!((h.t - 2.0).abs() < 0.01, "{}", h.t);
            // brute force agrees
            let brute = (0..m.n_faces())
                .filter_map(|f| intersect(&m.corners(f), Vec3::ZERO, d).filter(|&t| t > 0.0))
                .fold(f64::INFINITY, f64::min);
            assert_eq!(h.t, brute);
        }
    }
}
