//! Per-mesh geometric quantities: bounds, face areas and normals, vertex normals.

use super::{Mesh, Topology, Vec3};

/// Axis-aligned bounds `(min, max)`; `(0, 0)` for no points.
pub fn bounds(points: &[Vec3]) -> (Vec3, Vec3) {
    if points.is_empty() {
        return (Vec3::ZERO, Vec3::ZERO);
    }
    points.iter().fold(
        (Vec3::splat(f64::INFINITY), Vec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    )
}

/// Bounding-box diagonal of the mesh (`diag` in METHOD.md).
pub fn bbox_diagonal(mesh: &Mesh) -> f64 {
    let (lo, hi) = bounds(&mesh.positions);
    (hi - lo).length()
}

/// Unnormalised face normal `(b − a) × (c − a)`: its length is twice the area.
#[inline]
pub fn face_normal_raw(mesh: &Mesh, f: usize) -> Vec3 {
    let [a, b, c] = mesh.corners(f);
    (b - a).cross(c - a)
}

/// The zero-area rule of the mesh builder: a triangle over `points` whose
/// `|(b − a) × (c − a)|²` is at most this has zero area (area below
/// 10⁻¹² of the squared bounding-box diagonal, so the rule is scale free).
pub fn zero_area_cross2(points: &[Vec3]) -> f64 {
    let (lo, hi) = bounds(points);
    let diag2 = (hi - lo).length_squared();
    1e-24 * diag2 * diag2
}

/// Whether triangle `a b c` has area by that rule (`min_cross2` from
/// [`zero_area_cross2`]).
pub fn has_area([a, b, c]: [Vec3; 3], min_cross2: f64) -> bool {
    (b - a).cross(c - a).length_squared() > min_cross2
}

/// The smallest interior angle (radians) of triangle `a b c`.
pub fn triangle_smallest_angle([a, b, c]: [Vec3; 3]) -> f64 {
    (b - a)
        .angle_between(c - a)
        .min((a - b).angle_between(c - b))
        .min((a - c).angle_between(b - c))
}

/// The smallest interior angle (radians) of the faces `faces` — a measure of
/// the worst sliver; +∞ for no face.
pub fn smallest_angle(mesh: &Mesh, faces: std::ops::Range<usize>) -> f64 {
    faces
        .map(|f| triangle_smallest_angle(mesh.corners(f)))
        .fold(f64::INFINITY, f64::min)
}

/// Face areas.
pub fn face_areas(mesh: &Mesh) -> Vec<f64> {
    (0..mesh.n_faces())
        .map(|f| 0.5 * face_normal_raw(mesh, f).length())
        .collect()
}

/// Unit face normals.
pub fn face_normals(mesh: &Mesh) -> Vec<Vec3> {
    (0..mesh.n_faces())
        .map(|f| face_normal_raw(mesh, f).normalize_or_zero())
        .collect()
}

/// Area-weighted vertex normals (METHOD.md §1): the normalised sum of the raw
/// normals of the incident faces. Unreferenced vertices get zero.
pub fn vertex_normals_area(mesh: &Mesh, topo: &Topology) -> Vec<Vec3> {
    (0..mesh.n_vertices())
        .map(|v| vertex_normal_area(mesh, topo, v))
        .collect()
}

/// The area-weighted normal of one vertex (see [`vertex_normals_area`]).
pub fn vertex_normal_area(mesh: &Mesh, topo: &Topology, v: usize) -> Vec3 {
    let n: Vec3 = topo
        .vertex_faces(v)
        .iter()
        .map(|&f| face_normal_raw(mesh, f as usize))
        .sum();
    n.normalize_or_zero()
}

/// Angle-weighted vertex normals (Thürmer–Wüthrich): each incident face's
/// unit normal weighted by the corner angle at the vertex.
pub fn vertex_normals_angle(mesh: &Mesh) -> Vec<Vec3> {
    let mut acc = vec![Vec3::ZERO; mesh.n_vertices()];
    for (f, t) in mesh.triangles.iter().enumerate() {
        let n = face_normal_raw(mesh, f).normalize_or_zero();
        let p = mesh.corners(f);
        for i in 0..3 {
            let e1 = (p[(i + 1) % 3] - p[i]).normalize_or_zero();
            let e2 = (p[(i + 2) % 3] - p[i]).normalize_or_zero();
            let angle = e1.dot(e2).clamp(-1.0, 1.0).acos();
            acc[t[i] as usize] += angle * n;
        }
    }
    acc.into_iter().map(|n| n.normalize_or_zero()).collect()
}

/// Mean edge length.
pub fn mean_edge_length(mesh: &Mesh, topo: &Topology) -> f64 {
    if topo.edges.is_empty() {
        return 0.0;
    }
    let sum: f64 = topo
        .edges
        .iter()
        .map(|e| (mesh.positions[e[0] as usize] - mesh.positions[e[1] as usize]).length())
        .sum();
    sum / topo.edges.len() as f64
}

/// Six times the signed volume of the tetrahedron from `about` to face `f`
/// (`a·(b×c)`, corners relative to `about`): summed over a closed surface,
/// six times its volume, positive when the faces face outward. Take `about`
/// near the mesh (its bounding-box centre): far from it the terms cancel.
#[inline]
pub fn face_volume6(mesh: &Mesh, f: usize, about: Vec3) -> f64 {
    let [a, b, c] = mesh.corners(f).map(|p| p - about);
    a.dot(b.cross(c))
}

/// Signed volume enclosed by a closed, consistently oriented mesh (Σ of
/// [`face_volume6`] about the bounding-box centre, / 6): positive when its
/// faces face outward.
pub fn signed_volume(mesh: &Mesh) -> f64 {
    let (lo, hi) = bounds(&mesh.positions);
    let about = (lo + hi) * 0.5;
    (0..mesh.n_faces())
        .map(|f| face_volume6(mesh, f, about))
        .sum::<f64>()
        / 6.0
}

/// Generalised winding number of `p` with respect to the mesh (Jacobson et
/// al. 2013: the sum of signed solid angles / 4π): 1 inside a closed,
/// outward-oriented surface, 0 outside.
pub fn winding_number(mesh: &Mesh, p: Vec3) -> f64 {
    let mut w = 0.0;
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|v| mesh.positions[v as usize] - p);
        let (la, lb, lc) = (a.length(), b.length(), c.length());
        let num = a.dot(b.cross(c));
        let den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
        w += 2.0 * num.atan2(den);
    }
    w / (4.0 * std::f64::consts::PI)
}
