//! GF(2) cocycle words for the edges of a closed surface, and the mask of the
//! classes that survive in the solid (skeleton_degeneration.md §2,
//! "Initialisation").
//!
//! Tree–cotree: a BFS spanning tree T of the vertices, a spanning tree C of
//! the dual graph through non-T edges; the 2g leftover edges ℓᵢ give cocycles
//! φᵢ (0 on T, φᵢ(ℓⱼ) = δᵢⱼ, C-edges solved leaf to root) and loops
//! hᵢ = ℓᵢ + tree paths. The loops pushed outwards along the normals give the
//! linking matrix `Lk_ij = lk(h_i, h_j⁺)`, needed mod 2 only: counted as the
//! over-crossings of a projection ([`linking_parity`]), with the
//! Klenin–Langowski Gauss integral ([`linking_number`]) where a projection
//! test is too close to a tie; its columns mod 2 span the image of
//! H¹(solid), and a basis change puts g independent ones in bits `0..g` (the
//! mask `A`).

use super::complex::key;
use crate::mesh::{Mesh, Topology, Vec3};
use rustc_hash::FxHashMap as HashMap;
use std::collections::VecDeque;

/// Words per edge key, the genus, and the mask of solid classes.
pub struct Cocycles {
    pub words: HashMap<u64, u64>,
    pub genus: usize,
    pub solid_mask: u64,
}

/// Linking number of two closed polygons (Klenin & Langowski 2000): the sum
/// over segment pairs of the signed solid angle / 4π, rounded.
pub fn linking_number(p: &[Vec3], q: &[Vec3]) -> i64 {
    let mut total = 0.0;
    let (n, m) = (p.len(), q.len());
    for i in 0..n {
        let (a1, a2) = (p[i], p[(i + 1) % n]);
        for j in 0..m {
            let (b1, b2) = (q[j], q[(j + 1) % m]);
            let r13 = b1 - a1;
            let r14 = b2 - a1;
            let r23 = b1 - a2;
            let r24 = b2 - a2;
            let n1 = r13.cross(r14).normalize_or_zero();
            let n2 = r14.cross(r24).normalize_or_zero();
            let n3 = r24.cross(r23).normalize_or_zero();
            let n4 = r23.cross(r13).normalize_or_zero();
            let s = |x: f64| x.clamp(-1.0, 1.0).asin();
            let omega = s(n1.dot(n2)) + s(n2.dot(n3)) + s(n3.dot(n4)) + s(n4.dot(n1));
            let sign = (b2 - b1).cross(a2 - a1).dot(r13);
            if sign > 0.0 {
                total += omega;
            } else if sign < 0.0 {
                total -= omega;
            }
        }
    }
    (total / (4.0 * std::f64::consts::PI)).round() as i64
}

/// `lk(p, q) mod 2` by counting crossings in a projection: the linking
/// number is the signed count of the crossings where `p` passes over `q`,
/// so its parity is their plain count. No transcendental function, and
/// segment pairs whose projected boxes are apart cost a compare or two.
/// `None` when a test comes too close to a tie to trust (a vertex nearly on
/// a projected segment, or the two curves nearly at one height at a
/// crossing): the caller then uses [`linking_number`].
pub fn linking_parity(p: &[Vec3], q: &[Vec3]) -> Option<i64> {
    // A direction with no special relation to mesh axes.
    let d = Vec3::new(0.372_119_2, 0.614_389_7, 0.695_672_3).normalize();
    let u = d.any_orthonormal_vector();
    let v = d.cross(u);
    let flat = |c: &[Vec3]| -> Vec<(f64, f64, f64)> {
        c.iter().map(|x| (x.dot(u), x.dot(v), x.dot(d))).collect()
    };
    let (a, b) = (flat(p), flat(q));
    let (n, m) = (a.len(), b.len());
    if n < 2 || m < 2 {
        return Some(0);
    }
    let ext = a.iter().chain(&b).fold(0.0f64, |e, x| {
        e.max(x.0.abs()).max(x.1.abs()).max(x.2.abs())
    });
    let tiny = 1e-9 * ext * ext.max(f64::MIN_POSITIVE);
    let orient = |o: (f64, f64, f64), x: (f64, f64, f64), y: (f64, f64, f64)| {
        (x.0 - o.0) * (y.1 - o.1) - (x.1 - o.1) * (y.0 - o.0)
    };
    let mut count = 0i64;
    for i in 0..n {
        let (a1, a2) = (a[i], a[(i + 1) % n]);
        let (ax0, ax1) = (a1.0.min(a2.0), a1.0.max(a2.0));
        let (ay0, ay1) = (a1.1.min(a2.1), a1.1.max(a2.1));
        for j in 0..m {
            let (b1, b2) = (b[j], b[(j + 1) % m]);
            if b1.0.max(b2.0) < ax0
                || b1.0.min(b2.0) > ax1
                || b1.1.max(b2.1) < ay0
                || b1.1.min(b2.1) > ay1
            {
                continue;
            }
            let (o1, o2) = (orient(a1, a2, b1), orient(a1, a2, b2));
            let (o3, o4) = (orient(b1, b2, a1), orient(b1, b2, a2));
            if [o1, o2, o3, o4].iter().any(|o| o.abs() <= tiny) {
                return None;
            }
            if (o1 > 0.0) == (o2 > 0.0) || (o3 > 0.0) == (o4 > 0.0) {
                continue;
            }
            let s = o3 / (o3 - o4);
            let t = o1 / (o1 - o2);
            let (ha, hb) = (a1.2 + s * (a2.2 - a1.2), b1.2 + t * (b2.2 - b1.2));
            if (ha - hb).abs() <= 1e-9 * ext {
                return None;
            }
            if ha > hb {
                count += 1;
            }
        }
    }
    Some(count % 2)
}

/// Tree–cotree words and the solid mask of a closed, connected, manifold,
/// oriented mesh of genus ≤ 32.
pub fn compute(mesh: &Mesh, topo: &Topology) -> Cocycles {
    let nv = mesh.n_vertices();
    let ne = topo.edges.len();
    // Vertex adjacency through edges.
    let mut vadj: Vec<Vec<(u32, u32)>> = vec![Vec::new(); nv];
    for (e, &[a, b]) in topo.edges.iter().enumerate() {
        vadj[a as usize].push((b, e as u32));
        vadj[b as usize].push((a, e as u32));
    }
    // BFS tree T.
    let mut in_t = vec![false; ne];
    let mut parent = vec![(u32::MAX, u32::MAX); nv];
    let mut depth = vec![0usize; nv];
    let mut seen = vec![false; nv];
    let root = mesh.triangles.first().map_or(0, |t| t[0] as usize);
    seen[root] = true;
    let mut q = VecDeque::from([root]);
    while let Some(v) = q.pop_front() {
        for &(w, e) in &vadj[v] {
            if !seen[w as usize] {
                seen[w as usize] = true;
                in_t[e as usize] = true;
                parent[w as usize] = (v as u32, e);
                depth[w as usize] = depth[v] + 1;
                q.push_back(w as usize);
            }
        }
    }
    // Dual tree C through non-T edges: BFS over faces.
    let nf = mesh.n_faces();
    let mut in_c = vec![false; ne];
    let mut fparent = vec![u32::MAX; nf]; // edge to the parent face
    let mut fseen = vec![false; nf];
    let mut order = Vec::with_capacity(nf);
    if nf > 0 {
        fseen[0] = true;
        let mut q = VecDeque::from([0usize]);
        while let Some(f) = q.pop_front() {
            order.push(f);
            for i in 0..3 {
                let e = topo.face_edges[f][i] as usize;
                let g = topo.face_neighbors[f][i];
                if in_t[e] || g == crate::mesh::NONE || fseen[g as usize] {
                    continue;
                }
                fseen[g as usize] = true;
                in_c[e] = true;
                fparent[g as usize] = e as u32;
                q.push_back(g as usize);
            }
        }
    }
    let leftover: Vec<usize> = (0..ne).filter(|&e| !in_t[e] && !in_c[e]).collect();
    let two_g = leftover.len().min(64);
    let genus = two_g / 2;
    let mut w = vec![0u64; ne];
    for (i, &e) in leftover.iter().enumerate().take(64) {
        w[e] = 1 << i;
    }
    // Solve C-edges leaf to root: each face's three words XOR to 0.
    for &f in order.iter().rev() {
        let pe = fparent[f];
        if pe == u32::MAX {
            continue;
        }
        let mut x = 0;
        for i in 0..3 {
            let e = topo.face_edges[f][i];
            if e != pe {
                x ^= w[e as usize];
            }
        }
        w[pe as usize] = x;
    }
    // Loops h_i = ℓ_i + tree paths, pushed-out copies h_i⁺.
    let normals = crate::mesh::geometry::vertex_normals_area(mesh, topo);
    let mut shortest = vec![f64::INFINITY; nv];
    for &[a, b] in &topo.edges {
        let l = mesh.positions[a as usize].distance(mesh.positions[b as usize]);
        shortest[a as usize] = shortest[a as usize].min(l);
        shortest[b as usize] = shortest[b as usize].min(l);
    }
    let loop_of = |e: usize| -> Vec<u32> {
        let [a, b] = topo.edges[e];
        let (mut x, mut y) = (a, b);
        let (mut left, mut right) = (vec![x], vec![y]);
        while x != y {
            if depth[x as usize] >= depth[y as usize] {
                x = parent[x as usize].0;
                left.push(x);
            } else {
                y = parent[y as usize].0;
                right.push(y);
            }
        }
        right.pop();
        right.reverse();
        // a → … → lca → … → b, closed by the edge b–a.
        left.extend(right);
        left
    };
    let loops: Vec<Vec<u32>> = leftover.iter().take(two_g).map(|&e| loop_of(e)).collect();
    let inner: Vec<Vec<Vec3>> = loops
        .iter()
        .map(|l| l.iter().map(|&v| mesh.positions[v as usize]).collect())
        .collect();
    let outer: Vec<Vec<Vec3>> = loops
        .iter()
        .map(|l| {
            l.iter()
                .map(|&v| {
                    mesh.positions[v as usize] + normals[v as usize] * 0.2 * shortest[v as usize]
                })
                .collect()
        })
        .collect();
    // Columns of Lk mod 2 as coefficient vectors over the φ basis.
    let columns: Vec<u64> = outer
        .iter()
        .map(|out_j| {
            inner.iter().enumerate().fold(0u64, |col, (i, in_i)| {
                let odd = linking_parity(in_i, out_j)
                    .unwrap_or_else(|| linking_number(in_i, out_j).rem_euclid(2));
                if odd == 1 {
                    col | 1 << i
                } else {
                    col
                }
            })
        })
        .collect();
    // Independent columns first, then unit vectors to complete the basis.
    let mut basis: Vec<u64> = Vec::new();
    let mut reduced: Vec<u64> = Vec::new(); // echelon copies for independence tests
    let mut try_add = |v: u64, basis: &mut Vec<u64>| -> bool {
        let mut x = v;
        for &r in &reduced {
            let lead = 63 - r.leading_zeros();
            if x >> lead & 1 == 1 {
                x ^= r;
            }
        }
        if x == 0 {
            return false;
        }
        // keep `reduced` in echelon form (distinct leading bits)
        for r in reduced.iter_mut() {
            let lead = 63 - x.leading_zeros();
            if *r >> lead & 1 == 1 {
                *r ^= x;
            }
        }
        reduced.push(x);
        reduced.sort_unstable_by(|a, b| b.cmp(a));
        basis.push(v);
        true
    };
    for &c in &columns {
        if basis.len() < genus {
            try_add(c, &mut basis);
        }
    }
    let n_solid = basis.len();
    for i in 0..two_g {
        if basis.len() == two_g {
            break;
        }
        try_add(1 << i, &mut basis);
    }
    // New word bit k = ψ_k(e) = parity(ψ_k & w(e)).
    let mut words = HashMap::with_capacity_and_hasher(ne, Default::default());
    for (e, &[a, b]) in topo.edges.iter().enumerate() {
        let mut nw = 0u64;
        for (k, &psi) in basis.iter().enumerate() {
            if (psi & w[e]).count_ones() % 2 == 1 {
                nw |= 1 << k;
            }
        }
        words.insert(key(a, b), nw);
    }
    let solid_mask = if n_solid >= 64 {
        u64::MAX
    } else {
        (1u64 << n_solid) - 1
    };
    Cocycles {
        words,
        genus,
        solid_mask,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(c: Vec3, u: Vec3, v: Vec3, n: usize) -> Vec<Vec3> {
        (0..n)
            .map(|i| {
                let t = i as f64 / n as f64 * std::f64::consts::TAU;
                c + u * t.cos() + v * t.sin()
            })
            .collect()
    }

    /// The crossing count's parity equals the Gauss integral's on linked
    /// and unlinked pairs: circles, a (2, q) torus-knot pair, and random
    /// polygons.
    #[test]
    fn crossing_parity_equals_the_gauss_integral() {
        let a = circle(Vec3::ZERO, Vec3::X, Vec3::Y, 40);
        let pairs = [
            circle(Vec3::X, Vec3::X, Vec3::Z, 40),
            circle(Vec3::new(5.0, 0.0, 0.0), Vec3::X, Vec3::Z, 40),
            circle(Vec3::new(0.2, 0.1, 0.0), Vec3::X * 0.5, Vec3::Z * 0.5, 33),
        ];
        for b in &pairs {
            assert_eq!(
                linking_parity(&a, b),
                Some(linking_number(&a, b).rem_euclid(2))
            );
        }
        // A curve winding k times around the circle's core links it k times.
        for k in 1..=4 {
            let wind: Vec<Vec3> = (0..200)
                .map(|i| {
                    let t = i as f64 / 200.0 * std::f64::consts::TAU;
                    let r = 1.0 + 0.3 * (k as f64 * t).cos();
                    Vec3::new(r * t.cos(), r * t.sin(), 0.3 * (k as f64 * t).sin())
                })
                .collect();
            let core = circle(Vec3::ZERO, Vec3::X, Vec3::Y, 64);
            assert_eq!(linking_number(&core, &wind).abs(), k);
            assert_eq!(linking_parity(&core, &wind), Some(k % 2), "k = {k}");
            assert_eq!(linking_parity(&wind, &core), Some(k % 2), "k = {k}");
        }
        let mut raw = crate::xorshift(0x2545_f491_4f6c_dd1d);
        let mut rnd = || (raw() >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        let mut agreed = 0;
        for _ in 0..200 {
            let p: Vec<Vec3> = (0..12).map(|_| Vec3::new(rnd(), rnd(), rnd())).collect();
            let q: Vec<Vec3> = (0..12).map(|_| Vec3::new(rnd(), rnd(), rnd())).collect();
            if let Some(par) = linking_parity(&p, &q) {
                assert_eq!(par, linking_number(&p, &q).rem_euclid(2));
                agreed += 1;
            }
        }
        assert!(agreed > 150, "only {agreed} of 200 decided");
    }

    #[test]
    fn linked_and_unlinked_circles() {
        let a = circle(Vec3::ZERO, Vec3::X, Vec3::Y, 40);
        let b = circle(Vec3::X, Vec3::X, Vec3::Z, 40);
        assert_eq!(linking_number(&a, &b).abs(), 1);
        let c = circle(Vec3::new(5.0, 0.0, 0.0), Vec3::X, Vec3::Z, 40);
        assert_eq!(linking_number(&a, &c), 0);
    }

    #[test]
    fn torus_words_are_cocycles_with_one_solid_class() {
        let m = crate::mesh::shapes::torus(2.0, 0.6, 24, 10);
        let t = Topology::new(&m);
        let c = compute(&m, &t);
        assert_eq!(c.genus, 1);
        assert_eq!(c.solid_mask, 1);
        // The solid class is nonzero on the longitude (around the hole, the
        // cycle that survives in the solid torus) and zero on the meridian.
        let (nu, nv) = (24u32, 10u32);
        let loop_word = |vs: Vec<u32>| {
            (0..vs.len()).fold(0u64, |w, i| {
                w ^ c.words[&key(vs[i], vs[(i + 1) % vs.len()])]
            })
        };
        let longitude = loop_word((0..nu).map(|i| i * nv).collect());
        let meridian = loop_word((0..nv).collect());
        assert_eq!(longitude & c.solid_mask, 1, "longitude {longitude:b}");
        assert_eq!(meridian & c.solid_mask, 0, "meridian {meridian:b}");
        for tri in &m.triangles {
            let x = c.words[&key(tri[0], tri[1])]
                ^ c.words[&key(tri[1], tri[2])]
                ^ c.words[&key(tri[2], tri[0])];
            assert_eq!(x, 0);
        }
    }
}
