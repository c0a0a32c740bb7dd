//! Carrying a skeleton to another pose of the same mesh (rig transfer).
//!
//! The poses of one shape that share their vertices and faces — a pose set,
//! shape keys, the frames of a simulation — get one skeleton: it is computed
//! on one pose ([`skeletonize`](super::skeletonize)) and carried to the
//! others. Skeletonised pose by pose, the junction structure differs between
//! poses (README, Skeleton: *Not met yet*); carried, every pose has the
//! reference's nodes, edges, branches and vertex → node map, so an armature
//! built on one pose fits them all.
//!
//! Each node moves with the slice of the surface around it (thesis Ch. 3:
//! a node stands for cross-sections of its part). In the reference pose, of
//! the planes through the node `p` normal to its skeleton edges, the one
//! whose slice around `p` is shortest gives a closed polygon `q_k` of points
//! on mesh edges (`q_k = (1 − t_k) x_a + t_k x_b`), and `p` is written in its
//! mean value coordinates (Floater 2003; signed angles, so any simple
//! polygon around `p`):
//!
//! ```text
//! λ_k = w_k / Σ w,   w_k = (tan(α_{k−1}/2) + tan(α_k/2)) / |q_k − p|,   Σ λ_k q_k = p
//! ```
//!
//! with `α_k` the angle at `p` from `q_k` to `q_{k+1}`. In the target pose
//! the same edge points `q'_k = (1 − t_k) y_a + t_k y_b` give the node
//! `p' = Σ λ_k q'_k`: exactly `p` carried to itself, exactly the motion for a
//! rigid one (the coordinates are affine), and the slice's own deformation
//! otherwise — a node follows its cross-section wherever the pose bends.
//!
//! A node with no slice around it (outside the surface, or none within
//! reach) moves with its surface region instead: the regions of the nodes
//! within [`Params::reach`] ball radii of it along the skeleton. With `x_i`
//! the region's vertices in the reference pose and `y_i` in the target,
//! `x̄`, `ȳ` their centroids,
//!
//! ```text
//! p' = ȳ + R (p − x̄),   R = argmin over rotations of Σ_i |R (x_i − x̄) − (y_i − ȳ)|²
//! ```
//!
//! (Kabsch: with `H = Σ (x_i − x̄)(y_i − ȳ)ᵀ = U S Vᵀ`,
//! `R = V diag(1, 1, det(V Uᵀ)) Uᵀ`). A region too small or too thin to fix a
//! rotation (fewer than [`Params::min_vertices`] vertices, all nearly on a
//! line, or narrower — the RMS distance from `x̄` — than the lever arm
//! `|p − x̄|`, which scales the fit's error) is gathered again with twice the
//! reach, up to [`Params::max_widenings`] times; past that the widest
//! region's rotation is used all the same, and a region that fixes no
//! rotation at all only lends the node its centroid's move.
//!
//! Radii and MSP stay the reference's: the perimeter of a slice barely
//! changes with an isometric pose change (thesis Fig. 4.12), and one rig
//! keeps one set of bone envelopes.

use super::grid::Cells;
use super::{Node, Skeleton, SkeletonError};
use crate::mesh::{Mesh, Vec3};
use rayon::prelude::*;

/// Parameters of [`transfer`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Params {
    /// A node without a slice around it: its region is the surface regions
    /// of the nodes within this many of its ball radii `r` along the
    /// skeleton (default 1) — about one cross-section of its part.
    pub reach: f64,
    /// A region needs at least this many surface vertices (default 8).
    pub min_vertices: usize,
    /// A region too small, too thin or too narrow for its lever arm is
    /// gathered again with twice the reach, at most this many times (default
    /// 4; see the module doc); the slice search widens as often.
    pub max_widenings: usize,
    /// The shortest slice around a node is looked for within this many of
    /// its ball radii `r` first (default 4: a slice of perimeter `2πr` lies
    /// within `πr`), then within twice that, up to `max_widenings` times.
    pub search: f64,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            reach: 1.0,
            min_vertices: 8,
            max_widenings: 4,
            search: 4.0,
        }
    }
}

/// How [`transfer`] carried the nodes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Report {
    /// Nodes carried by the slice around them (the rest: outside the
    /// surface, or no slice around them within reach).
    pub sliced: usize,
    /// Nodes carried by the rotation of their surface region instead.
    pub fitted: usize,
    /// Nodes whose region fixed no rotation: moved with its centroid only.
    pub translated: usize,
}

/// Checks a skeleton read from elsewhere (a JSON file, a host) against a
/// mesh of `n_vertices` vertices — every index in range, finite positions and
/// radii — and fills each node's [`Node::vertices`] from the vertex → node
/// map (the JSON does not carry them; an [`Node::origin`] not mapped to its
/// node becomes the node's first mapped vertex).
pub fn checked(mut s: Skeleton, n_vertices: usize) -> Result<Skeleton, SkeletonError> {
    let bad = |m: String| Err(SkeletonError::Input(m));
    let n = s.nodes.len();
    if n == 0 {
        return bad("the skeleton has no nodes".into());
    }
    if s.vertex_to_node.len() != n_vertices {
        return bad(format!(
            "the skeleton maps {} vertices, the mesh has {n_vertices}",
            s.vertex_to_node.len()
        ));
    }
    if let Some(k) = s.vertex_to_node.iter().find(|&&k| k as usize >= n) {
        return bad(format!(
            "vertex_to_node names node {k}, the skeleton has {n}"
        ));
    }
    if let Some(e) = s.edges.iter().find(|e| e.iter().any(|&i| i as usize >= n)) {
        return bad(format!("edge {e:?} names a node beyond the {n} nodes"));
    }
    if let Some(b) = s
        .branches
        .iter()
        .find(|b| b.iter().any(|&i| i as usize >= n))
    {
        return bad(format!(
            "a branch names a node beyond the {n} nodes ({b:?})"
        ));
    }
    let finite = |x: &[f64]| x.iter().all(|v| v.is_finite());
    if let Some(i) = s
        .nodes
        .iter()
        .position(|nd| !(finite(&nd.p) && nd.r.is_finite() && nd.r >= 0.0 && nd.msp.is_finite()))
    {
        return bad(format!(
            "node {i}: position, radius and MSP must be finite (radius ≥ 0)"
        ));
    }
    for nd in &mut s.nodes {
        nd.vertices.clear();
    }
    for (v, &k) in s.vertex_to_node.iter().enumerate() {
        s.nodes[k as usize].vertices.push(v as u32);
    }
    for (i, nd) in s.nodes.iter_mut().enumerate() {
        // An origin that maps to its node is kept (a skeleton of this run).
        if s.vertex_to_node.get(nd.origin as usize) != Some(&(i as u32)) {
            nd.origin = nd.vertices.first().copied().unwrap_or(0);
        }
    }
    Ok(s)
}

/// Reads a skeleton JSON (`slicekit skeleton -o`) and [`checked`] it
/// against a mesh of `n_vertices` vertices.
pub fn from_json(text: &str, n_vertices: usize) -> Result<Skeleton, SkeletonError> {
    let s: Skeleton = serde_json::from_str(text).map_err(|e| {
        SkeletonError::Input(format!(
            "not a skeleton JSON (nodes, edges, vertex_to_node, branches): {e}"
        ))
    })?;
    checked(s, n_vertices)
}

/// `from` and `to` are two poses of one mesh: the same number of vertices,
/// the same faces (corner order aside: a pose with flipped faces is still
/// the same mesh), finite positions.
fn same_mesh(from: &Mesh, to: &Mesh) -> Result<(), SkeletonError> {
    let bad = |m: String| Err(SkeletonError::Input(m));
    if from.n_vertices() != to.n_vertices() || from.n_faces() != to.n_faces() {
        return bad(format!(
            "the meshes differ: {} vertices and {} faces against {} and {} — a transfer needs \
             two poses of one mesh (the same vertices and faces)",
            from.n_vertices(),
            from.n_faces(),
            to.n_vertices(),
            to.n_faces()
        ));
    }
    let sorted = |t: &[u32; 3]| {
        let mut t = *t;
        t.sort_unstable();
        t
    };
    if let Some(f) =
        (0..from.n_faces()).find(|&f| sorted(&from.triangles[f]) != sorted(&to.triangles[f]))
    {
        return bad(format!(
            "face {f} differs between the meshes ({:?} against {:?}): a transfer needs two \
             poses of one mesh (the same vertices and faces)",
            from.triangles[f], to.triangles[f]
        ));
    }
    for (name, m) in [("reference", from), ("target", to)] {
        if let Some(v) = m.positions.iter().position(|p| !p.is_finite()) {
            return bad(format!("{name} mesh: vertex {v} has a non-finite position"));
        }
    }
    Ok(())
}

/// The rotation taking the centred points `x` onto the centred points `y`
/// in the least-squares sense (Kabsch), or `None` when the points lie on a
/// line (or a point) and fix no rotation.
fn fit_rotation(x: &[Vec3], y: &[Vec3]) -> Option<glam::DMat3> {
    // H = Σ x yᵀ (column j of x yᵀ is x · y_j).
    let h = (x.iter().zip(y))
        .map(|(a, b)| glam::DMat3::from_cols(*a * b.x, *a * b.y, *a * b.z))
        .fold(glam::DMat3::ZERO, |s, m| s + m);
    let svd = faer::Mat::<f64>::from_fn(3, 3, |r, c| h.col(c)[r])
        .svd()
        .ok()?;
    let s = svd.S().column_vector();
    let (s0, s1) = (s[0].abs(), s[1].abs());
    if !(s0 > 0.0 && s1 > 1e-6 * s0) {
        return None;
    }
    let mat = |m: faer::MatRef<f64>| {
        glam::DMat3::from_cols_array_2d(&std::array::from_fn(|c| {
            std::array::from_fn(|r| m[(r, c)])
        }))
    };
    let (u, v) = (mat(svd.U()), mat(svd.V()));
    // R = V D Uᵀ, D = diag(1, 1, det(V Uᵀ)) keeps it a rotation.
    let d = (v * u.transpose()).determinant().signum();
    Some(v * glam::DMat3::from_diagonal(Vec3::new(1.0, 1.0, d)) * u.transpose())
}

/// Triangles listed in the grid cell of their centroid.
struct Triangles<'a> {
    mesh: &'a Mesh,
    cells: Cells,
    /// The largest distance from a triangle's centroid to its corners: a
    /// triangle with a point within `R` of `p` has its centroid within
    /// `R + slack`.
    slack: f64,
}

impl<'a> Triangles<'a> {
    fn new(mesh: &'a Mesh, cell: f64) -> Self {
        let (lo, hi) = crate::mesh::geometry::bounds(&mesh.positions);
        let centroid = |f: usize| {
            let [a, b, c] = mesh.corners(f);
            (a + b + c) / 3.0
        };
        let mut cells = Cells::new(lo, hi - lo, cell, 4 * mesh.n_faces().max(1));
        let pairs: Vec<(usize, u32)> = (0..mesh.n_faces())
            .map(|f| (cells.index(cells.coord(centroid(f))), f as u32))
            .collect();
        cells.fill(&pairs);
        let slack = (0..mesh.n_faces())
            .map(|f| {
                let c = centroid(f);
                mesh.corners(f)
                    .iter()
                    .map(|x| x.distance(c))
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        Triangles { mesh, cells, slack }
    }

    /// Every triangle with a point within `radius` of `p` on the plane
    /// through `p` normal to `n` (and some more): the cells that may hold
    /// one, those within the ball and the slab around the plane.
    fn near(&self, p: Vec3, n: Vec3, radius: f64, out: &mut Vec<u32>) {
        out.clear();
        let g = &self.cells;
        let reach = Vec3::splat(radius + self.slack);
        let (a, b) = (g.coord(p - reach), g.coord(p + reach));
        let half = 0.5 * 3f64.sqrt() * g.cell;
        let (ball, slab) = (radius + self.slack + half, self.slack + half);
        for z in a[2]..=b[2] {
            for y in a[1]..=b[1] {
                for x in a[0]..=b[0] {
                    let c = g.lo + (Vec3::new(x as f64, y as f64, z as f64) + 0.5) * g.cell;
                    if (c - p).dot(n).abs() > slab || c.distance(p) > ball {
                        continue;
                    }
                    out.extend_from_slice(g.row(y, z, x, x));
                }
            }
        }
    }
}

/// A point of a slice: on the mesh edge `a`–`b` (`a < b`) at `t` from `a`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct EdgePoint {
    a: u32,
    b: u32,
    t: f64,
}

impl EdgePoint {
    fn at(&self, pos: &[Vec3]) -> Vec3 {
        pos[self.a as usize].lerp(pos[self.b as usize], self.t)
    }
}

/// The shortest closed loop of the plane through `p` with normal `n` that
/// goes around `p` (a slice of the surface whose inside, in the plane,
/// holds `p`), found among the loops lying within `radius` of `p`: its
/// points and its perimeter. A loop around `p` of perimeter `P` lies within
/// `P / 2` of it, so a loop found with `P ≤ 2 radius` is the shortest of the
/// whole plane.
fn enclosing_loop(
    tris: &Triangles,
    p: Vec3,
    n: Vec3,
    radius: f64,
    scratch: &mut Vec<u32>,
) -> Option<(Vec<EdgePoint>, f64)> {
    use std::collections::HashMap;
    let mesh = tris.mesh;
    tris.near(p, n, radius, scratch);
    // A corner on the plane counts as above it (the same for every face).
    let d = |v: u32| (mesh.positions[v as usize] - p).dot(n);
    let mut segs: Vec<[EdgePoint; 2]> = Vec::new();
    for &f in scratch.iter() {
        let t = mesh.triangles[f as usize];
        let dd = t.map(d);
        let up = dd.map(|x| x >= 0.0);
        if up[0] == up[1] && up[1] == up[2] {
            continue;
        }
        let mut ends = [EdgePoint { a: 0, b: 0, t: 0.0 }; 2];
        let mut k = 0;
        for i in 0..3 {
            let j = (i + 1) % 3;
            if up[i] != up[j] && k < 2 {
                let (a, b, da, db) = if t[i] < t[j] {
                    (t[i], t[j], dd[i], dd[j])
                } else {
                    (t[j], t[i], dd[j], dd[i])
                };
                ends[k] = EdgePoint {
                    a,
                    b,
                    t: da / (da - db),
                };
                k += 1;
            }
        }
        segs.push(ends);
    }
    // Each edge point joins the (at most two) segments through it.
    let mut at: HashMap<(u32, u32), [u32; 2]> = HashMap::with_capacity(2 * segs.len());
    for (i, s) in segs.iter().enumerate() {
        for e in s {
            let slot = at.entry((e.a, e.b)).or_insert([u32::MAX; 2]);
            if slot[0] == u32::MAX {
                slot[0] = i as u32;
            } else {
                slot[1] = i as u32;
            }
        }
    }
    let (e1, e2) = {
        let e1 = n.any_orthonormal_vector();
        (e1, n.cross(e1))
    };
    let flat = |q: Vec3| glam::DVec2::new((q - p).dot(e1), (q - p).dot(e2));
    let mut used = vec![false; segs.len()];
    let mut best: Option<(Vec<EdgePoint>, f64)> = None;
    for s0 in 0..segs.len() {
        if used[s0] {
            continue;
        }
        // Follow the loop from segment s0's second end until it closes or ends.
        let mut pts = vec![segs[s0][0]];
        let mut cur = s0;
        let mut tail = segs[s0][1];
        used[s0] = true;
        let closed = loop {
            if (tail.a, tail.b) == (pts[0].a, pts[0].b) {
                break true;
            }
            pts.push(tail);
            let slot = at[&(tail.a, tail.b)];
            let next = if slot[0] == cur as u32 {
                slot[1]
            } else {
                slot[0]
            };
            if next == u32::MAX || used[next as usize] {
                break false;
            }
            let ns = &segs[next as usize];
            tail = if (ns[0].a, ns[0].b) == (tail.a, tail.b) {
                ns[1]
            } else {
                ns[0]
            };
            cur = next as usize;
            used[cur] = true;
        };
        if !closed || pts.len() < 3 {
            continue;
        }
        let q: Vec<Vec3> = pts.iter().map(|e| e.at(&mesh.positions)).collect();
        let perimeter: f64 = (0..q.len())
            .map(|i| q[i].distance(q[(i + 1) % q.len()]))
            .sum();
        if best.as_ref().is_some_and(|b| b.1 <= perimeter) {
            continue;
        }
        // Winding number of the loop about p, in the plane.
        let turn: f64 = (0..q.len())
            .map(|i| {
                let (u, v) = (flat(q[i]), flat(q[(i + 1) % q.len()]));
                u.perp_dot(v).atan2(u.dot(v))
            })
            .sum();
        if turn.abs() > std::f64::consts::PI {
            best = Some((pts, perimeter));
        }
    }
    best.filter(|b| b.1 <= 2.0 * radius)
}

/// Mean value coordinates of `p` in the closed planar polygon `q` (Floater;
/// signed angles, so any simple polygon around `p`): weights summing to 1
/// with `Σ λ_k q_k = p`. `None` when `p` lies on the polygon.
fn mean_value_coordinates(q: &[Vec3], p: Vec3, n: Vec3) -> Option<Vec<f64>> {
    let m = q.len();
    let d: Vec<Vec3> = q.iter().map(|x| *x - p).collect();
    let r: Vec<f64> = d.iter().map(|x| x.length()).collect();
    let scale = r.iter().copied().fold(0.0, f64::max);
    if r.iter().any(|&x| x <= 1e-12 * scale) {
        return None;
    }
    // tan(α_k / 2) for the angle at p from q_k to q_{k+1}, signed about n.
    let tan_half: Vec<f64> = (0..m)
        .map(|k| {
            let j = (k + 1) % m;
            // tan(α/2) = sin α / (1 + cos α), both times r_k r_j; infinite
            // (refused below) only when p lies on the segment.
            let sin = d[k].cross(d[j]).dot(n);
            sin / (r[k] * r[j] + d[k].dot(d[j]))
        })
        .collect();
    if tan_half.iter().any(|t| !t.is_finite()) {
        return None;
    }
    let w: Vec<f64> = (0..m)
        .map(|k| (tan_half[(k + m - 1) % m] + tan_half[k]) / r[k])
        .collect();
    let sum: f64 = w.iter().sum();
    if !(sum.is_finite() && sum.abs() > 0.0) {
        return None;
    }
    Some(w.into_iter().map(|x| x / sum).collect())
}

/// A node written as an affine combination of slice points:
/// `p = Σ λ_k q_k` over the shortest slice around it.
type Ring = Vec<(EdgePoint, f64)>;

/// The ring of a node at `p` (radius `r`): among the planes through `p`
/// with the normals `dirs`, the shortest slice around `p`, with `p`'s mean
/// value coordinates in it; `None` when no plane has a slice around `p`
/// within `2^doublings × search × r` (a node outside the surface).
fn ring(
    tris: &Triangles,
    p: Vec3,
    r: f64,
    dirs: &[Vec3],
    params: &Params,
    scratch: &mut Vec<u32>,
) -> Option<Ring> {
    let mut best: Option<(Vec<EdgePoint>, f64, Vec3)> = None;
    for &n in dirs {
        let mut radius = params.search * r;
        for _ in 0..=params.max_widenings {
            if let Some((pts, per)) = enclosing_loop(tris, p, n, radius, scratch) {
                if best.as_ref().is_none_or(|b| per < b.1) {
                    best = Some((pts, per, n));
                }
                break;
            }
            radius *= 2.0;
        }
    }
    let (pts, _, n) = best?;
    let pos = &tris.mesh.positions;
    // Slice points closer than a hair to the previous one (the slice passing
    // through a corner) are one point.
    let mut kept: Vec<EdgePoint> = Vec::with_capacity(pts.len());
    for e in pts {
        let x = e.at(pos);
        let near = |o: &EdgePoint| o.at(pos).distance(x) <= 1e-12 * r.max(1e-300);
        if !kept.last().is_some_and(near) {
            kept.push(e);
        }
    }
    while kept.len() > 3 && kept[0].at(pos).distance(kept[kept.len() - 1].at(pos)) <= 1e-12 * r {
        kept.pop();
    }
    let q: Vec<Vec3> = kept.iter().map(|e| e.at(pos)).collect();
    let lambda = mean_value_coordinates(&q, p, n)?;
    // The coordinates must give p back (they do, up to rounding, for p inside).
    let back: Vec3 = q.iter().zip(&lambda).map(|(x, l)| *x * *l).sum();
    (back.distance(p) <= 1e-6 * r.max(1e-300)).then(|| kept.into_iter().zip(lambda).collect())
}

/// The nodes within `reach` of node `start` along the skeleton (Dijkstra
/// over the edges' lengths), `start` first.
fn within(adj: &[Vec<u32>], pos: &impl Fn(u32) -> Vec3, start: u32, reach: f64) -> Vec<u32> {
    use super::paths::OrdF;
    use std::cmp::Reverse;
    use std::collections::{BinaryHeap, HashMap};
    let mut best: HashMap<u32, f64> = HashMap::from([(start, 0.0)]);
    let mut heap = BinaryHeap::from([(Reverse(OrdF(0.0)), start)]);
    let mut out = Vec::new();
    while let Some((Reverse(OrdF(d)), a)) = heap.pop() {
        if d > best[&a] {
            continue;
        }
        out.push(a);
        for &b in &adj[a as usize] {
            let nd = d + pos(a).distance(pos(b));
            if nd <= reach && best.get(&b).is_none_or(|&o| nd < o) {
                best.insert(b, nd);
                heap.push((Reverse(OrdF(nd)), b));
            }
        }
    }
    out
}

/// The reference skeleton `reference` of mesh `from`, carried to `to`, a
/// second pose of the same mesh (see the module doc). Refuses meshes that
/// differ in vertices or faces and skeletons that do not map `from`'s
/// vertices ([`checked`] first for a skeleton from a file).
pub fn transfer(
    reference: &Skeleton,
    from: &Mesh,
    to: &Mesh,
    params: &Params,
) -> Result<(Skeleton, Report), SkeletonError> {
    same_mesh(from, to)?;
    let reference = checked(reference.clone(), from.n_vertices())?;
    let n = reference.nodes.len();
    let mut adj = vec![Vec::new(); n];
    for &[a, b] in &reference.edges {
        if a != b {
            adj[a as usize].push(b);
            adj[b as usize].push(a);
        }
    }
    let min_vertices = params.min_vertices.max(3);
    let node_p = |i: u32| Vec3::from_array(reference.nodes[i as usize].p);
    // One node: its new position and whether it was widened / translated only.
    let mut radii: Vec<f64> = (reference.nodes.iter())
        .map(|nd| nd.r)
        .filter(|&r| r > 0.0)
        .collect();
    radii.sort_by(f64::total_cmp);
    let median_r = radii.get(radii.len() / 2).copied().unwrap_or(1.0);
    let tris = Triangles::new(from, median_r);
    // The planes tried at a node: normal to its edges.
    let dirs = |i: usize| -> Vec<Vec3> {
        let p = node_p(i as u32);
        let mut d: Vec<Vec3> = match adj[i].as_slice() {
            [a, b] => vec![node_p(*b) - node_p(*a)],
            nb => nb.iter().map(|&b| node_p(b) - p).collect(),
        };
        d.retain(|x| x.length() > 0.0);
        if d.is_empty() {
            d = vec![Vec3::X, Vec3::Y, Vec3::Z];
        }
        d.into_iter().map(|x| x.normalize()).collect()
    };
    // One node: its new position, and 0 (sliced), 1 (fitted) or 2 (translated).
    let place = |i: usize| -> (Vec3, u8) {
        let node = &reference.nodes[i];
        let p = Vec3::from_array(node.p);
        let mut scratch = Vec::new();
        let r = node.r.max(median_r * 1e-3);
        if let Some(ring) = ring(&tris, p, r, &dirs(i), params, &mut scratch) {
            let q = (ring.iter())
                .map(|(e, l)| e.at(&to.positions) * *l)
                .sum::<Vec3>();
            return (q, 0);
        }
        let mut reach = params.reach * node.r;
        let mut region = Vec::new();
        let mut widest = None;
        for _ in 0..=params.max_widenings {
            region.clear();
            for k in within(&adj, &node_p, i as u32, reach) {
                region.extend_from_slice(&reference.nodes[k as usize].vertices);
            }
            if region.len() >= min_vertices {
                let k = region.len() as f64;
                let xc = region
                    .iter()
                    .map(|&v| from.positions[v as usize])
                    .sum::<Vec3>()
                    / k;
                let yc = region
                    .iter()
                    .map(|&v| to.positions[v as usize])
                    .sum::<Vec3>()
                    / k;
                let x: Vec<Vec3> = (region.iter())
                    .map(|&v| from.positions[v as usize] - xc)
                    .collect();
                let y: Vec<Vec3> = (region.iter())
                    .map(|&v| to.positions[v as usize] - yc)
                    .collect();
                // The fit's error grows with the lever arm from the region
                // to the node: a patch on one side of a thick part is
                // widened until it is at least as wide as that arm.
                // The widest region's fit is kept if none is wide enough.
                let spread = (x.iter().map(|d| d.length_squared()).sum::<f64>() / k).sqrt();
                if let Some(r) = fit_rotation(&x, &y) {
                    let q = yc + r * (p - xc);
                    if spread >= p.distance(xc) {
                        return (q, 1);
                    }
                    widest = Some(q);
                }
            }
            // Twice the reach (a node of radius 0 starts from its edges).
            let longest = adj[i]
                .iter()
                .map(|&b| node_p(b).distance(p))
                .fold(0.0, f64::max);
            reach = (2.0 * reach).max(longest);
        }
        if let Some(q) = widest {
            return (q, 1);
        }
        // No rotation: follow the centroid of what was gathered.
        let k = region.len().max(1) as f64;
        let shift = (region.iter())
            .map(|&v| to.positions[v as usize] - from.positions[v as usize])
            .sum::<Vec3>()
            / k;
        (p + shift, 2)
    };
    let placed: Vec<(Vec3, u8)> = (0..n).into_par_iter().map(place).collect();
    let count = |k: u8| placed.iter().filter(|p| p.1 == k).count();
    let report = Report {
        sliced: count(0),
        fitted: count(1),
        translated: count(2),
    };
    let nodes = (reference.nodes.iter())
        .zip(&placed)
        .map(|(nd, (p, _))| Node {
            p: p.to_array(),
            ..nd.clone()
        })
        .collect();
    Ok((Skeleton { nodes, ..reference }, report))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fitted_rotation_is_the_one_applied() {
        let r = glam::DMat3::from_axis_angle(Vec3::new(1.0, 2.0, -0.5).normalize(), 0.9);
        let x: Vec<Vec3> = [
            [1.0, 0.0, 0.0],
            [0.0, 2.0, 0.0],
            [0.0, 0.0, 0.5],
            [-1.0, -2.0, -0.5],
        ]
        .map(Vec3::from_array)
        .to_vec();
        let y: Vec<Vec3> = x.iter().map(|&p| r * p).collect();
        let f = fit_rotation(&x, &y).unwrap();
        assert!((f - r).to_cols_array().iter().all(|e| e.abs() < 1e-12));
        // A mirror image is fitted by a rotation, never a reflection.
        let m: Vec<Vec3> = x.iter().map(|p| Vec3::new(-p.x, p.y, p.z)).collect();
        assert!(fit_rotation(&x, &m).unwrap().determinant() > 0.0);
        // Points on a line fix no rotation.
        let line: Vec<Vec3> = (0..5).map(|i| Vec3::splat(i as f64 - 2.0)).collect();
        assert!(fit_rotation(&line, &line).is_none());
    }
}
