//! Refined hole patches, after Liepa ("Filling holes in meshes", SGP 2003):
//!
//! 1. **Triangulation** of the boundary loop by dynamic programming over its
//!    sub-polygons `i..=k` (Barequet & Sharir's scheme): the weight of a
//!    triangulation is the pair (largest dihedral angle between adjacent
//!    triangles — the faces beside the hole included —, total area),
//!    compared lexicographically, so the patch continues the surface around
//!    the hole before it is small. A diagonal that is already an edge of the
//!    mesh is never used (it would make a non-manifold edge).
//! 2. **Refinement**: a triangle whose centroid `x` lies farther than
//!    `σ/√2` from each corner (`σ` = the mean length of the edges at a loop
//!    vertex, interpolated inside) is split at `x`; edges are flipped to the
//!    Delaunay condition (the angles facing an edge sum to at most π), until
//!    no triangle splits: the patch's edges match those around the hole.
//! 3. **Fairing**: the new vertices solve the bi-Laplace equation Δ²x = 0
//!    (cotangent weights) with the rim and the ring of mesh vertices around it
//!    fixed, so the patch continues the surface's slope across the rim (a cap
//!    on a sphere's hole bulges like the sphere) — one sparse Cholesky
//!    factorisation (faer, with its fill-reducing ordering), as is the
//!    membrane Δx = 0 (Gauss–Seidel sweeps if that fails); when the solution
//!    folds (a huge patch), the blend of the two with the fewest folds.
//!
//! Everything is sequential and in a fixed order (faer without its rayon
//! feature): the same loop gives the same patch, bit for bit.

use super::{Mesh, Topology, Vec3};
use rustc_hash::FxHashMap;

/// Longer loops are fanned instead: the triangulation takes O(n³) time and
/// O(n²) memory.
pub const MAX_TRIANGULATED: usize = 1000;

/// `√2`: Liepa's density factor α.
const ALPHA: f64 = std::f64::consts::SQRT_2;

/// Membrane sweeps at most (each moves every new vertex once), when the
/// bi-Laplacian cannot be solved or folds.
const FAIR_SWEEPS: usize = 200;

/// The least edge weight of the fairing's Laplacian (an obtuse angle's
/// cotangent is negative).
const MIN_WEIGHT: f64 = 1e-3;

/// The surfaces between the membrane (0) and the bi-Laplacian (1) a patch
/// may take, tried in this order while they fold.
const FOLD_BLENDS: [f64; 5] = [1.0, 0.75, 0.5, 0.25, 0.0];

/// Marks an index into `Local::ring` in `Local::rim_nbrs`.
const OUTSIDE: u32 = 1 << 31;

/// A patch over one loop: new vertex positions and faces, with the loop's
/// own vertex ids and the new ones numbered from `first_new`.
pub(crate) struct Patch {
    pub positions: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
}

/// The refined patch over loop `lp` (vertices in the hole's direction, as
/// [`boundary_loops`](super::holes::boundary_loops) gives them); `None` when
/// the loop cannot be triangulated without reusing an edge of the mesh or
/// without a face of (nearly) zero area (`min_cross2` = the squared length of
/// the smallest cross product a face may have), or is longer than
/// [`MAX_TRIANGULATED`].
pub(crate) fn refined(
    mesh: &Mesh,
    topo: &Topology,
    lp: &[u32],
    first_new: u32,
    min_cross2: f64,
) -> Option<Patch> {
    let n = lp.len();
    if !(3..=MAX_TRIANGULATED).contains(&n) {
        return None;
    }
    let mut p = Local::new(mesh, topo, lp);
    p.triangulate()?;
    p.refine();
    p.fair();
    let ok = p
        .tris
        .iter()
        .all(|t| super::geometry::has_area(t.map(|v| p.pos[v as usize]), min_cross2));
    ok.then(|| Patch {
        positions: p.pos[n..].to_vec(),
        triangles: p
            .tris
            .iter()
            .map(|t| {
                t.map(|v| {
                    if (v as usize) < n {
                        lp[v as usize]
                    } else {
                        first_new + (v - n as u32)
                    }
                })
            })
            .collect(),
    })
}

/// The patch in local ids: `0..n` the loop, then the new vertices.
struct Local {
    n: usize,
    pos: Vec<Vec3>,
    /// Target edge length σ per vertex.
    sigma: Vec<f64>,
    tris: Vec<[u32; 3]>,
    /// Directed patch edge → its triangle.
    edge: FxHashMap<(u32, u32), usize>,
    /// Unit normal of the face beside loop edge `i → i+1`.
    outside: Vec<Vec3>,
    /// Each rim vertex's neighbours in the mesh, sorted: a rim id, or
    /// `OUTSIDE | k` for `ring[k]`.
    rim_nbrs: Vec<Vec<u32>>,
    /// Positions of the mesh vertices next to the rim (not on it).
    ring: Vec<Vec3>,
}

impl Local {
    fn new(mesh: &Mesh, topo: &Topology, lp: &[u32]) -> Local {
        let n = lp.len();
        let index: FxHashMap<u32, u32> =
            lp.iter().enumerate().map(|(i, &v)| (v, i as u32)).collect();
        let mut sigma = Vec::with_capacity(n);
        let mut outside = vec![Vec3::ZERO; n];
        let mut rim_nbrs = vec![Vec::new(); n];
        let mut ring = Vec::new();
        let mut ring_id: FxHashMap<u32, u32> = FxHashMap::default();
        for (i, &v) in lp.iter().enumerate() {
            let (mut sum, mut cnt) = (0.0, 0usize);
            let pv = mesh.positions[v as usize];
            for &f in topo.vertex_faces(v as usize) {
                let t = mesh.triangles[f as usize];
                for &u in &t {
                    if u == v {
                        continue;
                    }
                    sum += (mesh.positions[u as usize] - pv).length();
                    cnt += 1;
                    rim_nbrs[i].push(match index.get(&u) {
                        Some(&j) => j,
                        None => {
                            let k = *ring_id.entry(u).or_insert_with(|| {
                                ring.push(mesh.positions[u as usize]);
                                ring.len() as u32 - 1
                            });
                            OUTSIDE | k
                        }
                    });
                }
                // The face beside loop edge v → next traverses next → v
                // (or, flipped against the others, v → next: its normal
                // turned, as the orientation repair will turn it).
                let next = lp[(i + 1) % n];
                let along = |x: u32, y: u32| (0..3).any(|s| t[s] == x && t[(s + 1) % 3] == y);
                let sense = if along(next, v) {
                    1.0
                } else if along(v, next) {
                    -1.0
                } else {
                    0.0
                };
                if sense != 0.0 {
                    let [a, b, c] = t.map(|x| mesh.positions[x as usize]);
                    outside[i] = sense * (b - a).cross(c - a).normalize_or_zero();
                }
            }
            sigma.push(if cnt > 0 { sum / cnt as f64 } else { 0.0 });
            rim_nbrs[i].sort_unstable();
            rim_nbrs[i].dedup();
        }
        Local {
            n,
            pos: lp.iter().map(|&v| mesh.positions[v as usize]).collect(),
            sigma,
            tris: Vec::new(),
            edge: FxHashMap::default(),
            outside,
            rim_nbrs,
            ring,
        }
    }

    /// Local vertices `a`, `b` are joined by an edge of the mesh (both on
    /// the rim; loop edges included).
    fn is_mesh_edge(&self, a: u32, b: u32) -> bool {
        (a as usize) < self.n && self.rim_nbrs[a as usize].binary_search(&b).is_ok()
    }

    /// Step 1: the minimum-weight triangulation of the loop polygon.
    fn triangulate(&mut self) -> Option<()> {
        let n = self.n;
        let p = &self.pos;
        // Per sub-polygon i..=k (index i·n + k): the smallest cosine of a
        // dihedral angle inside it (larger is better; −2 marks a degenerate
        // triangle), its area, its top triangle's apex and unit normal.
        let mut cos = vec![f64::NEG_INFINITY; n * n];
        let mut area = vec![f64::INFINITY; n * n];
        let mut apex = vec![u32::MAX; n * n];
        let mut normal = vec![Vec3::ZERO; n * n];
        for i in 0..n - 1 {
            cos[i * n + i + 1] = 1.0;
            area[i * n + i + 1] = 0.0;
        }
        let dihedral = |a: Vec3, b: Vec3| {
            if a == Vec3::ZERO || b == Vec3::ZERO {
                -2.0
            } else {
                a.dot(b)
            }
        };
        for d in 2..n {
            for i in 0..n - d {
                let k = i + d;
                let top = i == 0 && k == n - 1;
                if !top && self.is_mesh_edge(i as u32, k as u32) {
                    continue;
                }
                let mut best = (f64::NEG_INFINITY, f64::INFINITY, u32::MAX, Vec3::ZERO);
                for m in i + 1..k {
                    let (l, r) = (i * n + m, m * n + k);
                    if area[l] == f64::INFINITY || area[r] == f64::INFINITY {
                        continue;
                    }
                    let c = (p[m] - p[i]).cross(p[k] - p[i]);
                    let t = c.normalize_or_zero();
                    let left = if m == i + 1 {
                        self.outside[i]
                    } else {
                        normal[l]
                    };
                    let right = if k == m + 1 {
                        self.outside[m]
                    } else {
                        normal[r]
                    };
                    let mut w = cos[l]
                        .min(cos[r])
                        .min(dihedral(t, left))
                        .min(dihedral(t, right));
                    if top {
                        w = w.min(dihedral(t, self.outside[n - 1]));
                    }
                    let a = area[l] + area[r] + 0.5 * c.length();
                    if w > best.0 || (w == best.0 && a < best.1) {
                        best = (w, a, m as u32, t);
                    }
                }
                let at = i * n + k;
                (cos[at], area[at], apex[at], normal[at]) = best;
            }
        }
        if apex[n - 1] == u32::MAX {
            return None;
        }
        let mut stack = vec![(0usize, n - 1)];
        while let Some((i, k)) = stack.pop() {
            let m = apex[i * n + k] as usize;
            self.add_triangle([i as u32, m as u32, k as u32]);
            if m - i >= 2 {
                stack.push((i, m));
            }
            if k - m >= 2 {
                stack.push((m, k));
            }
        }
        Some(())
    }

    fn add_triangle(&mut self, t: [u32; 3]) {
        let at = self.tris.len();
        self.tris.push(t);
        for s in 0..3 {
            self.edge.insert((t[s], t[(s + 1) % 3]), at);
        }
    }

    fn set_triangle(&mut self, at: usize, t: [u32; 3]) {
        self.tris[at] = t;
        for s in 0..3 {
            self.edge.insert((t[s], t[(s + 1) % 3]), at);
        }
    }

    /// Step 2: centroid splits and Delaunay flips until no triangle splits.
    fn refine(&mut self) {
        // A bound on the new vertices, for loops whose σ is tiny next to
        // their span: a round hole of n edges of length σ gets about n²/11.
        let cap = self.n * self.n;
        for _round in 0..64 {
            let mut split = Vec::new();
            for at in 0..self.tris.len() {
                let t = self.tris[at];
                let x = t.iter().map(|&v| self.pos[v as usize]).sum::<Vec3>() / 3.0;
                let sx = t.iter().map(|&v| self.sigma[v as usize]).sum::<f64>() / 3.0;
                let far = t.iter().all(|&v| {
                    let d = ALPHA * (x - self.pos[v as usize]).length();
                    d > sx && d > self.sigma[v as usize]
                });
                if far && self.pos.len() < self.n + cap {
                    let [a, b, c] = t;
                    let xi = self.pos.len() as u32;
                    self.pos.push(x);
                    self.sigma.push(sx);
                    self.set_triangle(at, [a, b, xi]);
                    self.add_triangle([b, c, xi]);
                    self.add_triangle([c, a, xi]);
                    split.extend([(a, b), (b, c), (c, a)]);
                }
            }
            if split.is_empty() {
                break;
            }
            for (a, b) in split {
                self.relax(a, b);
            }
            // Then every edge, until none flips (bounded).
            for _ in 0..16 {
                let mut flipped = false;
                for at in 0..self.tris.len() {
                    for s in 0..3 {
                        let t = self.tris[at];
                        flipped |= self.relax(t[s], t[(s + 1) % 3]);
                    }
                }
                if !flipped {
                    break;
                }
            }
        }
    }

    /// Flips patch edge `a–b` when the angles facing it sum to more than π
    /// and the new edge is not an edge already. Returns whether it flipped.
    fn relax(&mut self, a: u32, b: u32) -> bool {
        let (Some(&t1), Some(&t2)) = (self.edge.get(&(a, b)), self.edge.get(&(b, a))) else {
            return false; // a loop edge
        };
        let third = |t: [u32; 3], x: u32, y: u32| t.into_iter().find(|&v| v != x && v != y);
        let (Some(c), Some(d)) = (third(self.tris[t1], a, b), third(self.tris[t2], a, b)) else {
            return false;
        };
        if c == d
            || self.edge.contains_key(&(c, d))
            || self.edge.contains_key(&(d, c))
            || self.is_mesh_edge(c, d)
        {
            return false;
        }
        let p = |v: u32| self.pos[v as usize];
        let angle = |o: Vec3, x: Vec3, y: Vec3| (x - o).angle_between(y - o);
        // (NaN, from a corner on another, never flips.)
        let facing = angle(p(c), p(a), p(b)) + angle(p(d), p(a), p(b));
        if facing.is_nan() || facing <= std::f64::consts::PI + 1e-12 {
            return false;
        }
        // t1 = a→b→c, t2 = b→a→d → (c, a, d) and (d, b, c).
        let (n1, n2) = (
            (p(a) - p(c)).cross(p(d) - p(c)),
            (p(b) - p(d)).cross(p(c) - p(d)),
        );
        if n1.dot(n2) <= 0.0 {
            return false;
        }
        self.edge.remove(&(a, b));
        self.edge.remove(&(b, a));
        self.set_triangle(t1, [c, a, d]);
        self.set_triangle(t2, [d, b, c]);
        true
    }

    /// Step 3: the bi-Laplacian, or the membrane when it cannot be solved
    /// (see the module docs).
    fn fair(&mut self) {
        let n = self.n;
        let nv = self.pos.len();
        if nv == n {
            return;
        }
        // Neighbours of every patch vertex; ids ≥ nv are ring vertices.
        let mut adj: Vec<Vec<u32>> = vec![Vec::new(); nv];
        for t in &self.tris {
            for s in 0..3 {
                let (u, w) = (t[s], t[(s + 1) % 3]);
                adj[u as usize].push(w);
                adj[w as usize].push(u);
            }
        }
        for (i, l) in self.rim_nbrs.iter().enumerate() {
            adj[i].extend(l.iter().map(|&x| {
                if x & OUTSIDE != 0 {
                    nv as u32 + (x & !OUTSIDE)
                } else {
                    x
                }
            }));
        }
        for l in &mut adj {
            l.sort_unstable();
            l.dedup();
        }
        // The membrane first (the fallback), then the bi-Laplacian.
        let Some(flat) = self.solve(&adj, 1) else {
            self.sweep_membrane(&adj);
            return;
        };
        self.pos[n..].copy_from_slice(&flat);
        let Some(x) = self.solve(&adj, 2) else {
            return;
        };
        // A huge patch's bi-Laplacian can fold (a 698-edge cap: faces turned
        // inwards at its jagged rim, where the membrane folds more): of the
        // surfaces from it towards the membrane, the first with the fewest
        // folds.
        let blend = |t: f64, pos: &mut [Vec3]| {
            for (p, (&f, &b)) in pos.iter_mut().zip(flat.iter().zip(&x)) {
                *p = f + (b - f) * t;
            }
        };
        let mut best = (usize::MAX, 0.0);
        for t in FOLD_BLENDS {
            blend(t, &mut self.pos[n..]);
            let folds = self.folds();
            if folds < best.0 {
                best = (folds, t);
            }
            if folds == 0 {
                return;
            }
        }
        blend(best.1, &mut self.pos[n..]);
    }

    /// How many times a patch triangle's normal is more than 90° from a
    /// neighbour's (a patch triangle's, or across a loop edge the mesh
    /// face's): folds, not creases of a faired surface.
    fn folds(&self) -> usize {
        let normal = |t: [u32; 3]| {
            let [a, b, c] = t.map(|v| self.pos[v as usize]);
            (b - a).cross(c - a)
        };
        let n = self.n as u32;
        self.tris
            .iter()
            .map(|&t| {
                let nt = normal(t);
                (0..3)
                    .filter(|&s| {
                        let (a, b) = (t[s], t[(s + 1) % 3]);
                        match self.edge.get(&(b, a)) {
                            Some(&o) => nt.dot(normal(self.tris[o])) < 0.0,
                            // A loop edge: the face beside it in the mesh.
                            None => {
                                a < n && b == (a + 1) % n && nt.dot(self.outside[a as usize]) < 0.0
                            }
                        }
                    })
                    .count()
            })
            .sum()
    }

    /// The membrane Δx = 0 at the new vertices by Gauss–Seidel sweeps (when
    /// its factorisation fails).
    fn sweep_membrane(&mut self, adj: &[Vec<u32>]) {
        let n = self.n;
        let scale = self.sigma[..n].iter().sum::<f64>() / n as f64;
        for _ in 0..FAIR_SWEEPS {
            let mut moved: f64 = 0.0;
            // (A new vertex's neighbours are all patch vertices.)
            for (i, l) in adj.iter().enumerate().skip(n) {
                let x = l.iter().map(|&v| self.pos[v as usize]).sum::<Vec3>() / l.len() as f64;
                moved = moved.max((x - self.pos[i]).length());
                self.pos[i] = x;
            }
            if moved <= 1e-6 * scale {
                break;
            }
        }
    }

    /// The new vertices of the membrane (`order` 1: (Lx)ᵢ = 0) or of the
    /// bi-Laplacian (`order` 2: (L²x)ᵢ = 0) at the new vertices i, L the
    /// cotangent Laplacian (`(Lx)ⱼ = Σₖ wⱼₖ (xₖ − xⱼ)`, at the patch's vertices),
    /// the rim and the ring fixed. With B = L's columns of the new vertices
    /// (rows: every patch vertex) and x₀ the fixed positions (0 at the new
    /// ones), the bi-Laplacian solves BᵀB x = −Bᵀ L x₀; the membrane solves
    /// −B' x = L x₀ for B' = B's rows of the new vertices (positive definite
    /// itself). One sparse Cholesky factorisation for the three coordinates;
    /// `None` when it fails (not positive definite) or is not finite.
    fn solve(&self, adj: &[Vec<u32>], order: u32) -> Option<Vec<Vec3>> {
        use faer::linalg::solvers::Solve;
        let (n, nv) = (self.n, self.pos.len());
        let m = nv - n;
        let fixed = |k: u32| -> Vec3 {
            let k = k as usize;
            if k < n {
                self.pos[k]
            } else {
                self.ring[k - nv]
            }
        };
        // Edge weights (Botsch & Kobbelt's cotangent Laplacian): on a patch
        // edge ½(cot α + cot β) of the angles facing it, from the positions
        // the solve starts from — the refined patch for the membrane, the
        // membrane for the bi-Laplacian (≥ 0 inside the patch after the
        // Delaunay flips; a rim edge's single angle may be obtuse: floored at
        // MIN_WEIGHT); on the mesh's edges at the rim, the equilateral ⅓√3.
        let mut cot: FxHashMap<(u32, u32), f64> = FxHashMap::default();
        for t in &self.tris {
            for s in 0..3 {
                let (a, b, c) = (t[s], t[(s + 1) % 3], t[(s + 2) % 3]);
                let (u, v) = (
                    self.pos[a as usize] - self.pos[c as usize],
                    self.pos[b as usize] - self.pos[c as usize],
                );
                let w = 0.5 * u.dot(v) / u.cross(v).length().max(f64::MIN_POSITIVE);
                *cot.entry((a.min(b), a.max(b))).or_insert(0.0) += w;
            }
        }
        let weight = |j: u32, k: u32| -> f64 {
            cot.get(&(j.min(k), j.max(k)))
                .copied()
                .unwrap_or(1.0 / 3f64.sqrt())
                .max(MIN_WEIGHT)
        };
        let mut lower = Vec::new();
        let mut rhs = vec![Vec3::ZERO; m];
        let mut row: Vec<(usize, f64)> = Vec::new();
        let first = if order == 1 { n } else { 0 };
        for (j, l) in adj.iter().enumerate().skip(first) {
            // Row j of B (new columns) and (L x₀)ⱼ.
            row.clear();
            let mut l0 = Vec3::ZERO;
            let mut deg = 0.0;
            for &k in l {
                let w = weight(j as u32, k);
                deg += w;
                if (n..nv).contains(&(k as usize)) {
                    row.push((k as usize - n, w));
                } else {
                    l0 += fixed(k) * w;
                }
            }
            if j >= n {
                row.push((j - n, -deg));
            } else {
                l0 -= self.pos[j] * deg;
            }
            if order == 1 {
                // Row j − n of −B' x = L x₀.
                rhs[j - n] = l0;
                for &(a, va) in &row {
                    if a >= j - n {
                        lower.push(faer::sparse::Triplet::new(a, j - n, -va));
                    }
                }
                continue;
            }
            for &(a, va) in &row {
                rhs[a] -= l0 * va;
                for &(b, vb) in &row {
                    if a >= b {
                        lower.push(faer::sparse::Triplet::new(a, b, va * vb));
                    }
                }
            }
        }
        let mat =
            faer::sparse::SparseColMat::<usize, f64>::try_new_from_triplets(m, m, &lower).ok()?;
        let llt = mat.sp_cholesky(faer::Side::Lower).ok()?;
        let mut x = faer::Mat::<f64>::from_fn(m, 3, |i, c| rhs[i][c]);
        llt.solve_in_place(x.as_mut());
        let x: Vec<Vec3> = (0..m)
            .map(|i| Vec3::new(x[(i, 0)], x[(i, 1)], x[(i, 2)]))
            .collect();
        x.iter().all(|v| v.is_finite()).then_some(x)
    }
}
