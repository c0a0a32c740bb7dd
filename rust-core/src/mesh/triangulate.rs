use super::Vec3;
use glam::DVec2;

/// Triangulates one polygon (corner vertex ids, in order) into `out`.
///
/// The polygon is projected onto the plane of its Newell normal. Convex
/// polygons get a fan from the first corner; non-convex ones are ear-clipped
/// (O(n²), fine for the polygon sizes in mesh files). A degenerate polygon
/// (zero Newell normal) gets a fan; its zero-area triangles are then dropped
/// by validation.
pub fn triangulate_polygon(positions: &[Vec3], corners: &[u32], out: &mut Vec<[u32; 3]>) {
    let n = corners.len();
    debug_assert!(n >= 3);
    let p = |i: usize| positions[corners[i] as usize];
    let mut normal = Vec3::ZERO;
    for i in 0..n {
        let (a, b) = (p(i), p((i + 1) % n));
        normal += Vec3::new(
            (a.y - b.y) * (a.z + b.z),
            (a.z - b.z) * (a.x + b.x),
            (a.x - b.x) * (a.y + b.y),
        );
    }
    let fan = |out: &mut Vec<[u32; 3]>| {
        for i in 1..n - 1 {
            out.push([corners[0], corners[i], corners[i + 1]]);
        }
    };
    if n == 3 || normal.length_squared() == 0.0 || !normal.is_finite() {
        fan(out);
        return;
    }
    let nz = normal.normalize();
    let u = nz.any_orthonormal_vector();
    let v = nz.cross(u);
    let pts: Vec<DVec2> = (0..n)
        .map(|i| DVec2::new(p(i).dot(u), p(i).dot(v)))
        .collect();
    let cross = |a: DVec2, b: DVec2, c: DVec2| (b - a).perp_dot(c - a);
    let convex = (0..n).all(|i| cross(pts[i], pts[(i + 1) % n], pts[(i + 2) % n]) > 0.0);
    if convex {
        fan(out);
        return;
    }
    // Ear clipping on the counter-clockwise projected polygon.
    let mut idx: Vec<usize> = (0..n).collect();
    while idx.len() > 3 {
        let m = idx.len();
        let mut clipped = false;
        for k in 0..m {
            let (ia, ib, ic) = (idx[(k + m - 1) % m], idx[k], idx[(k + 1) % m]);
            let (a, b, c) = (pts[ia], pts[ib], pts[ic]);
            if cross(a, b, c) <= 0.0 {
                continue;
            }
            let inside = idx.iter().any(|&j| {
                j != ia
                    && j != ib
                    && j != ic
                    && cross(a, b, pts[j]) >= 0.0
                    && cross(b, c, pts[j]) >= 0.0
                    && cross(c, a, pts[j]) >= 0.0
            });
            if inside {
                continue;
            }
            out.push([corners[ia], corners[ib], corners[ic]]);
            idx.remove(k);
            clipped = true;
            break;
        }
        if !clipped {
            // Self-intersecting or numerically flat: fan the rest.
            for k in 1..idx.len() - 1 {
                out.push([corners[idx[0]], corners[idx[k]], corners[idx[k + 1]]]);
            }
            return;
        }
    }
    out.push([corners[idx[0]], corners[idx[1]], corners[idx[2]]]);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(pos: &[Vec3], tris: &[[u32; 3]]) -> f64 {
        tris.iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| pos[i as usize]);
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }

    #[test]
    fn convex_quad_is_fanned() {
        let pos = vec![
            Vec3::new(0., 0., 0.),
            Vec3::new(1., 0., 0.),
            Vec3::new(1., 1., 0.),
            Vec3::new(0., 1., 0.),
        ];
        let mut out = Vec::new();
        triangulate_polygon(&pos, &[0, 1, 2, 3], &mut out);
        assert_eq!(out, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn concave_l_shape_is_ear_clipped_with_exact_area() {
        // L shape of area 3, the reflex corner at vertex 3.
        let pos: Vec<Vec3> = [(0., 0.), (2., 0.), (2., 1.), (1., 1.), (1., 2.), (0., 2.)]
            .iter()
            .map(|&(x, y)| Vec3::new(x, y, 0.5))
            .collect();
        let mut out = Vec::new();
        triangulate_polygon(&pos, &[0, 1, 2, 3, 4, 5], &mut out);
        assert_eq!(out.len(), 4);
        assert!((area(&pos, &out) - 3.0).abs() < 1e-12);
        // every triangle keeps the polygon's orientation (+z)
        for t in &out {
            let [a, b, c] = t.map(|i| pos[i as usize]);
            assert!((b - a).cross(c - a).z > 0.0);
        }
    }
}
