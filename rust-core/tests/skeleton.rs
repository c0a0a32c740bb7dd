//! Curve skeleton invariants on synthetic and real meshes: no triangle left,
//! one connected graph per component, cycle rank = genus with the handle
//! cycles surviving (winding around the torus axis), every vertex mapped,
//! mapped regions connected, exact homology after every step on small meshes.

mod common;

use slicekit_core::io::read_mesh;
use slicekit_core::mesh::{shapes, Mesh, Topology};
use slicekit_core::skeleton::{self, Params, Skeleton};
use std::collections::HashSet;

/// A data mesh made fit for the skeleton: non-manifold sheets split
/// (the dino), holes of up to 40 edges filled (the TOSCA cats' eyes).
/// A closed manifold mesh comes back as it is.
fn load_closed(path: &std::path::Path) -> Mesh {
    use slicekit_core::mesh::{fill_holes, split_non_manifold};
    let m = read_mesh(path).unwrap().mesh;
    let t = Topology::new(&m);
    let m = if t.is_manifold() {
        m
    } else {
        split_non_manifold(&m, &t).0
    };
    let t = Topology::new(&m);
    if t.boundary_edges.is_empty() {
        m
    } else {
        fill_holes(&m, &t, 40).0
    }
}

fn skel(m: &Mesh, p: &Params) -> Skeleton {
    skeleton::skeletonize(m, &Topology::new(m), p, None).unwrap()
}

fn components(n: usize, edges: &[[u32; 2]]) -> usize {
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], x: usize) -> usize {
        let mut r = x;
        while p[r] != r {
            r = p[r];
        }
        p[x] = r;
        r
    }
    for e in edges {
        let (a, b) = (
            find(&mut parent, e[0] as usize),
            find(&mut parent, e[1] as usize),
        );
        if a != b {
            parent[a] = b;
        }
    }
    (0..n).filter(|&v| find(&mut parent, v) == v).count()
}

fn cycle_rank(s: &Skeleton) -> i64 {
    s.edges.len() as i64 - s.nodes.len() as i64 + components(s.nodes.len(), &s.edges) as i64
}

/// Every surface vertex maps to a node and each node's vertices are connected on the surface.
fn check_mapping(m: &Mesh, s: &Skeleton) {
    assert_eq!(s.vertex_to_node.len(), m.n_vertices());
    let mut adj = vec![Vec::new(); m.n_vertices()];
    for t in &m.triangles {
        for i in 0..3 {
            adj[t[i] as usize].push(t[(i + 1) % 3]);
            adj[t[(i + 1) % 3] as usize].push(t[i]);
        }
    }
    for (n, node) in s.nodes.iter().enumerate() {
        assert!(!node.vertices.is_empty(), "node {n} has no vertex");
        let set: HashSet<u32> = node.vertices.iter().copied().collect();
        let mut seen = HashSet::from([node.vertices[0]]);
        let mut stack = vec![node.vertices[0]];
        while let Some(v) = stack.pop() {
            for &w in &adj[v as usize] {
                if set.contains(&w) && seen.insert(w) {
                    stack.push(w);
                }
            }
        }
        assert_eq!(
            seen.len(),
            set.len(),
            "node {n}: mapped region not connected"
        );
    }
}

#[test]
fn sphere_and_torus_with_homology_checked_after_every_step() {
    let exact = Params {
        check_every: 1,
        salience: 0.0,
        ..Params::default()
    };
    let sphere = shapes::icosphere(1.0, 2);
    let s = skel(&sphere, &exact);
    assert_eq!(
        s.nodes.len(),
        sphere.n_vertices(),
        "without branch removal every vertex survives"
    );
    assert_eq!(cycle_rank(&s), 0);
    assert_eq!(components(s.nodes.len(), &s.edges), 1);
    println!("icosphere(2): {:?}", s.stats);
    let torus = shapes::torus(2.0, 0.6, 24, 10);
    let t = skel(&torus, &exact);
    assert_eq!(cycle_rank(&t), 1);
    println!("torus: {:?}", t.stats);
}

#[test]
fn a_sphere_beside_a_torus_gives_two_pieces_and_one_cycle() {
    let sphere = shapes::icosphere(1.0, 3);
    let torus = shapes::torus(2.0, 0.6, 32, 12);
    let n = sphere.n_vertices() as u32;
    let positions: Vec<glam::DVec3> = sphere
        .positions
        .iter()
        .copied()
        .chain(
            torus
                .positions
                .iter()
                .map(|p| *p + glam::DVec3::new(6.0, 0.0, 0.0)),
        )
        .collect();
    let triangles: Vec<[u32; 3]> = sphere
        .triangles
        .iter()
        .copied()
        .chain(torus.triangles.iter().map(|t| t.map(|v| v + n)))
        .collect();
    let (both, _) = Mesh::from_triangles(positions, &triangles).unwrap();
    let s = skel(&both, &Params::default());
    // The library's own count and the union-find above agree: two pieces, one cycle.
    assert_eq!(s.components(), 2);
    assert_eq!(components(s.nodes.len(), &s.edges), 2);
    assert_eq!(s.cycle_rank(), 1);
    assert_eq!(cycle_rank(&s), 1);
    check_mapping(&both, &s);
    // One branch per limb: each piece is one part (its own body), so no
    // limb keeps a tip; the trunk rule stops the removals; same topology.
    let p = skel(
        &both,
        &Params {
            parts: true,
            ..Params::default()
        },
    );
    assert_eq!(components(p.nodes.len(), &p.edges), 2);
    assert_eq!(cycle_rank(&p), 1);
    assert!(p.tip_count() <= s.tip_count(), "{} tips", p.tip_count());
    check_mapping(&both, &p);
}

/// The signed angle from a to b about the z axis, in (−π, π].
fn angle_about_z(a: glam::DVec3, b: glam::DVec3) -> f64 {
    let mut d = b.y.atan2(b.x) - a.y.atan2(a.x);
    while d > std::f64::consts::PI {
        d -= std::f64::consts::TAU;
    }
    while d <= -std::f64::consts::PI {
        d += std::f64::consts::TAU;
    }
    d
}

/// The skeleton's adjacency with tips stripped repeatedly: what is left
/// (its 2-core) are the cycles.
fn two_core_adjacency(s: &Skeleton) -> Vec<HashSet<u32>> {
    let n = s.nodes.len();
    let mut adj: Vec<HashSet<u32>> = vec![HashSet::new(); n];
    for e in &s.edges {
        adj[e[0] as usize].insert(e[1]);
        adj[e[1] as usize].insert(e[0]);
    }
    let mut stack: Vec<u32> = (0..n as u32)
        .filter(|&v| adj[v as usize].len() == 1)
        .collect();
    while let Some(v) = stack.pop() {
        if let Some(&w) = adj[v as usize].iter().next() {
            adj[v as usize].clear();
            adj[w as usize].remove(&v);
            if adj[w as usize].len() == 1 {
                stack.push(w);
            }
        }
    }
    adj
}

/// The one cycle of a graph with cycle rank 1, as node ids in order.
fn the_cycle(s: &Skeleton) -> Vec<u32> {
    let n = s.nodes.len();
    let adj = two_core_adjacency(s);
    let start = (0..n as u32)
        .find(|&v| adj[v as usize].len() == 2)
        .expect("a cycle");
    let mut cyc = vec![start];
    let (mut prev, mut cur) = (start, *adj[start as usize].iter().next().unwrap());
    while cur != start {
        cyc.push(cur);
        let next = *adj[cur as usize].iter().find(|&&x| x != prev).unwrap();
        prev = cur;
        cur = next;
    }
    cyc
}

#[test]
fn tori_keep_the_cycle_around_the_hole() {
    // Fat, thin and coarse tori about the z axis: the surviving cycle must
    // wind once around the axis (a longitude), never around the tube.
    for (big, small, nu, nv) in [
        (2.0, 0.6, 24, 10),
        (2.0, 0.25, 40, 12),
        (1.5, 0.9, 16, 8),
        (3.0, 0.5, 48, 8),
    ] {
        let m = shapes::torus(big, small, nu, nv);
        for smoothing in [true, false] {
            let p = Params {
                check_every: 5,
                salience: 0.0,
                smoothing,
                transport: Some(angle_about_z),
                ..Params::default()
            };
            let s = skel(&m, &p);
            assert_eq!(cycle_rank(&s), 1);
            // The angle about z, carried along every flip: its sum over the
            // cycle is 2π × the cycle's winding around the hole.
            let cyc = the_cycle(&s);
            let mut total = 0.0;
            for i in 0..cyc.len() {
                let (a, b) = (cyc[i], cyc[(i + 1) % cyc.len()]);
                let k = s
                    .edges
                    .iter()
                    .position(|e| *e == [a.min(b), a.max(b)])
                    .unwrap();
                total += if a < b {
                    s.transported[k]
                } else {
                    -s.transported[k]
                };
            }
            let w = total / std::f64::consts::TAU;
            assert!(
                (w.abs() - 1.0).abs() < 1e-6,
                "torus {big}/{small} smoothing {smoothing}: winding {w}"
            );
            check_mapping(&m, &s);
        }
    }
}

#[test]
fn real_meshes_give_connected_graphs_of_the_right_cycle_rank() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    for (name, genus) in [
        ("models/cow_6k_libigl.off.gz", 0),
        ("models/fertility_9k_libigl.off.gz", 4),
        ("models/elk_vhacd.off.gz", 1),
        ("models/neptune_30k_vmas.off.gz", 3),
        ("psb/off/107.off", 4),
        ("psb/off/361.off", 5),
        ("models/octopus_14k_vmas.off.gz", 0),
        // Non-manifold at two edges: split first (CGAL's diplodocus.off).
        ("models/dino_48k_vhacd.off.gz", 0),
        // Two 38-edge holes: filled first.
        ("poses/tosca_cat/cat0.off.gz", 0),
    ] {
        let m = load_closed(&dir.join(name));
        let t0 = std::time::Instant::now();
        let raw = skel(
            &m,
            &Params {
                salience: 0.0,
                ..Params::default()
            },
        );
        let secs = t0.elapsed().as_secs_f64();
        assert_eq!(
            raw.nodes.len(),
            m.n_vertices(),
            "{name}: every vertex survives"
        );
        assert_eq!(components(raw.nodes.len(), &raw.edges), 1, "{name}");
        assert_eq!(cycle_rank(&raw), genus, "{name}");
        let s = skel(&m, &Params::default());
        assert_eq!(components(s.nodes.len(), &s.edges), 1, "{name}");
        assert_eq!(cycle_rank(&s), genus, "{name} after branch removal");
        check_mapping(&m, &s);
        let (inside, ratio, within) = centredness(&m, &s);
        let ns = skel(
            &m,
            &Params {
                smoothing: true,
                ..Params::default()
            },
        );
        let (i2, r2, _) = centredness(&m, &ns);
        println!(
            "{name}: with smoothing: {:.1} % inside, ratio {r2:.2}",
            100.0 * i2
        );
        assert!(
            inside >= 0.95,
            "{name}: only {:.1} % of the nodes inside",
            100.0 * inside
        );
        // Averaged over the nodes, a node's mean distance to its mapped
        // vertices is its radius within 25 % (0.87–1.11 on these models);
        // per node it is not (flat parts map a patch near the node's vertex).
        assert!(
            (ratio - 1.0).abs() <= 0.25,
            "{name}: mean |node − mapped vertex| / r = {ratio:.2}"
        );
        // The ceiling the shrink sets: a surface vertex and the centroid of
        // its own MSP slice, where the degeneration starts it, against that
        // slice's MSP/2π — a node's r (non-round sections fall outside).
        let shrink = shrink_within(&m);
        // The nodes are about as centred, per node, as the shrink's own
        // targets: 53–89 % against 50–93 % on these models.
        assert!(
            within >= shrink - 0.12,
            "{name}: {:.1} % of nodes within 25 %, the shrink {:.1} %",
            100.0 * within,
            100.0 * shrink
        );
        println!(
            "{name}: centredness: {:.1} % of nodes inside, mean |node − mapped vertex| / r = {ratio:.2}, {:.1} % of nodes within 25 % ({:.1} % of the surface vertices within 25 % of MSP/2π from their own slice centroid)",
            100.0 * inside,
            100.0 * within,
            100.0 * shrink
        );
        println!(
            "{name}: V {} → {} nodes ({:.1} %), {} branches, {:.1} steps/vertex ({} flips, {} peels, {} cuts, {} collapses), {secs:.2} s",
            m.n_vertices(),
            s.nodes.len(),
            100.0 * s.nodes.len() as f64 / m.n_vertices() as f64,
            s.branches.len(),
            raw.stats.steps as f64 / m.n_vertices() as f64,
            raw.stats.flips,
            raw.stats.peels,
            raw.stats.cuts,
            raw.stats.collapses
        );
    }
}

#[test]
fn higher_threshold_never_gives_more_branches() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    let m = read_mesh(&dir.join("models/cow_6k_libigl.off.gz"))
        .unwrap()
        .mesh;
    let mut last = usize::MAX;
    for sal in [0.0, 10.0, 100.0, 1000.0, 5000.0, 20000.0, 1e6] {
        let s = skel(
            &m,
            &Params {
                salience: sal,
                ..Params::default()
            },
        );
        let tips = s.tip_count();
        println!(
            "cow salience {sal}: {} nodes, {tips} tips, {} branches",
            s.nodes.len(),
            s.branches.len()
        );
        assert!(tips <= last, "salience {sal}: {tips} tips after {last}");
        last = tips;
    }
}

#[test]
fn bad_input_is_refused() {
    let m = shapes::icosphere(1.0, 1);
    let mut open = m.clone();
    open.triangles.pop();
    open.face_origin.pop();
    let t = Topology::new(&open);
    assert!(skeleton::skeletonize(&open, &t, &Params::default(), None).is_err());
    let t = Topology::new(&m);
    let bad = Params {
        salience: f64::NAN,
        ..Params::default()
    };
    assert!(skeleton::skeletonize(&m, &t, &bad, None).is_err());
    assert!(matches!(
        skeleton::skeletonize(&m, &t, &Params::default(), Some(&|_| false)),
        Err(skeleton::SkeletonError::Cancelled)
    ));
}

/// Fraction of nodes inside the surface (generalised winding number > 0.5)
/// and the mean over nodes of (mean distance to its mapped vertices) / r.
fn centredness(m: &Mesh, s: &Skeleton) -> (f64, f64, f64) {
    let winding = |p: glam::DVec3| slicekit_core::mesh::geometry::winding_number(m, p);
    let mut inside = 0;
    let mut ratio = 0.0;
    let mut within = 0;
    for n in &s.nodes {
        let p = glam::DVec3::from_array(n.p);
        if winding(p) > 0.5 {
            inside += 1;
        }
        let d: f64 = n
            .vertices
            .iter()
            .map(|&v| m.positions[v as usize].distance(p))
            .sum::<f64>()
            / n.vertices.len() as f64;
        let q = d / n.r.max(1e-12);
        ratio += q;
        if (q - 1.0).abs() <= 0.25 {
            within += 1;
        }
    }
    let k = s.nodes.len() as f64;
    (inside as f64 / k, ratio / k, within as f64 / k)
}

/// The fraction of surface vertices whose distance to the centroid of their
/// own MSP slice (k = 8, where the shrink puts them) is within 25 % of that
/// slice's MSP/2π.
fn shrink_within(m: &Mesh) -> f64 {
    use slicekit_core::msp;
    let f = msp::compute(m, &Topology::new(m), &msp::Params::default(), None).unwrap();
    let within = (f.vertices.iter().zip(&m.positions))
        .filter(|(v, p)| {
            let q = p.distance(v.centroid) / (v.msp / std::f64::consts::TAU).max(1e-12);
            (q - 1.0).abs() <= 0.25
        })
        .count();
    within as f64 / m.n_vertices().max(1) as f64
}

/// Tips and the sorted degrees of the junctions.
fn structure(s: &Skeleton) -> (usize, Vec<usize>) {
    let deg = s.degrees();
    let mut j: Vec<usize> = deg.iter().copied().filter(|&d| d >= 3).collect();
    j.sort_unstable();
    (deg.iter().filter(|&&d| d == 1).count(), j)
}

#[test]
fn consistency_across_resolutions_and_poses_is_reported() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    // `dense`: assert the kept fraction (models whose limbs are found).
    let report = |label: &str, names: &[&str], dense: bool| {
        let mut tips = Vec::new();
        for n in names {
            // Open poses (the TOSCA cats' eye holes) are filled first.
            let m = load_closed(&dir.join(n));
            let t = Topology::new(&m);
            // Poses with flipped faces (TOSCA horse5/horse6) are oriented
            // by the skeleton itself.
            let s = skeleton::skeletonize(&m, &t, &Params::default(), None).unwrap();
            let (tp, j) = structure(&s);
            let kept = s.nodes.len() as f64 / m.n_vertices() as f64;
            println!(
                "{label}: {n}: {} nodes ({:.1} % of V), {} branches, {tp} tips, junction degrees {j:?}",
                s.nodes.len(),
                100.0 * kept,
                s.branches.len()
            );
            // Dense nodes: the thesis keeps 10–40 % of the vertices (Table 5.1).
            assert!(
                !dense || (0.10..=0.40).contains(&kept),
                "{n}: {:.1} % of the vertices kept",
                100.0 * kept
            );
            tips.push(tp);
        }
        tips
    };
    report(
        "resolution",
        &[
            "models/fertility_9k_libigl.off.gz",
            "models/fertility_36k_vmas.off.gz",
        ],
        true,
    );
    report(
        "resolution",
        &[
            "models/armadillo_29k_odedstein.obj.gz",
            "models/armadillo_73k_vmas.off.gz",
        ],
        true,
    );
    // The horse at 40 k and 97 k faces: four legs, head and ears at both.
    let horse = report(
        "resolution",
        &[
            "models/horse_40k_vhacd.off.gz",
            "models/horse_97k_cyberware.ply.gz",
        ],
        true,
    );
    assert_eq!(
        horse[0], horse[1],
        "horse tips at two resolutions: {horse:?}"
    );
    // Every pose of a set, sorted by name.
    let poses = |name: &str, dense: bool| {
        let mut v: Vec<String> = std::fs::read_dir(dir.join("poses").join(name))
            .unwrap()
            .map(|e| format!("poses/{name}/{}", e.unwrap().file_name().to_string_lossy()))
            .collect();
        v.sort();
        report(
            "poses",
            &v.iter().map(String::as_str).collect::<Vec<_>>(),
            dense,
        );
    };
    // The Sumner cat: with Eq. 5.6 normalised by the diagonal the crouching
    // cats lost their legs (cat-09: 2 tips, 8.3 % kept); with the area-based
    // `r_M` (`branches::reference_length`) every pose keeps 10–40 %.
    poses("sumner_cat", true);
    poses("tosca_horse", true);
    // The lion's short, thick legs score below the default threshold in
    // every pose (3 tips in the reference), but with the trunk at 40 % of
    // the vertices (`branches::TRUNK_SHARE`; lion-06 lost 48 % at a half)
    // every pose keeps 10.4–13.2 %.
    poses("sumner_lion", true);
    poses("tosca_cat", true);
}

#[test]
fn cycles_go_around_the_handles_at_both_resolutions() {
    // Fertility (genus 4): at 36 k faces the shrinking collapses whole
    // cross-sections to one point, and the four cycles were once drawn as a
    // dot 0.015 across there (their edges' words went around the handles,
    // their segments did not); `retrace::reembed_cycles` draws them along
    // surface paths of the right class. The cycles must span the model.
    let Some(dir) = common::data_dir() else {
        return;
    };
    for name in [
        "models/fertility_9k_libigl.off.gz",
        "models/fertility_36k_vmas.off.gz",
    ] {
        let m = read_mesh(&dir.join(name)).unwrap().mesh;
        let t = Topology::new(&m);
        let s = skeleton::skeletonize(&m, &t, &Params::default(), None).unwrap();
        assert_eq!(cycle_rank(&s), 4, "{name}");
        let core: Vec<glam::DVec3> = (two_core_adjacency(&s).iter().enumerate())
            .filter(|(_, a)| !a.is_empty())
            .map(|(v, _)| glam::DVec3::from_array(s.nodes[v].p))
            .collect();
        let (lo, hi) = slicekit_core::mesh::geometry::bounds(&core);
        let diag = slicekit_core::mesh::geometry::bbox_diagonal(&m);
        let span = (hi - lo).length() / diag;
        println!(
            "{name}: {} nodes on cycles, spanning {span:.2} of the diagonal",
            core.len()
        );
        assert!(
            span > 0.5,
            "{name}: the cycles span only {span:.3} of the diagonal"
        );
    }
}

/// The total and the longest edge length.
fn lengths(s: &Skeleton) -> (f64, f64) {
    let mut total = 0.0;
    let mut longest: f64 = 0.0;
    for &[a, b] in &s.edges {
        let (pa, pb) = (s.nodes[a as usize].p, s.nodes[b as usize].p);
        let d = pa
            .iter()
            .zip(&pb)
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>()
            .sqrt();
        total += d;
        longest = longest.max(d);
    }
    (total, longest)
}

/// Retracing replaces the degeneration's chords by surface paths: same
/// topology and branches, a shorter (less zigzagging) skeleton.
#[test]
fn retraced_chains_keep_the_topology_and_get_shorter() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    for name in [
        "models/cow_6k_libigl.off.gz",
        "models/horse_40k_vhacd.off.gz",
        "models/neptune_30k_vmas.off.gz",
    ] {
        let m = read_mesh(&dir.join(name)).unwrap().mesh;
        let plain = skel(&m, &Params::default());
        let re = skel(
            &m,
            &Params {
                retrace: true,
                ..Params::default()
            },
        );
        assert_eq!(components(re.nodes.len(), &re.edges), 1, "{name}");
        assert_eq!(cycle_rank(&re), cycle_rank(&plain), "{name}");
        assert_eq!(re.branches.len(), plain.branches.len(), "{name}");
        check_mapping(&m, &re);
        let (inside, _, within) = centredness(&m, &re);
        let ((l0, e0), (l1, e1)) = (lengths(&plain), lengths(&re));
        println!(
            "{name}: retraced: total edge length {l0:.2} → {l1:.2}, longest edge {e0:.3} → {e1:.3}, \
             nodes {} → {}, {:.1} % inside, {:.1} % within 25 %",
            plain.nodes.len(),
            re.nodes.len(),
            100.0 * inside,
            100.0 * within
        );
        assert!(inside >= 0.95, "{name}: {inside}");
        assert!(l1 < l0, "{name}: total edge length {l0} → {l1}");
    }
}

/// Raw-graph edges (salience 0) that are neither a surface edge nor within
/// the balls of their ends (`|p_i − p_j| ≤ r_i + r_j`, `r = MSP / 2π`).
fn chords(m: &Mesh, s: &Skeleton) -> usize {
    let surface: HashSet<(u32, u32)> = m
        .triangles
        .iter()
        .flat_map(|t| (0..3).map(move |i| (t[i].min(t[(i + 1) % 3]), t[i].max(t[(i + 1) % 3]))))
        .collect();
    s.edges
        .iter()
        .filter(|e| {
            let (a, b) = (&s.nodes[e[0] as usize], &s.nodes[e[1] as usize]);
            let d = glam::DVec3::from_array(a.p).distance(glam::DVec3::from_array(b.p));
            !surface.contains(&(e[0].min(e[1]), e[0].max(e[1])))
                && d > (a.msp + b.msp) / std::f64::consts::TAU
        })
        .count()
}

#[test]
fn deferred_chords_leave_only_local_edges() {
    // With chord deferral (the default) no flip that joins distant parts of
    // the shrunk mesh is needed on these models: a free triangle could
    // always be collapsed instead. Without it (the plain Eq. 5.3 order)
    // hundreds of chords remain, the tangle the README shows.
    let Some(dir) = common::data_dir() else {
        return;
    };
    for name in [
        "models/cow_6k_libigl.off.gz",
        "poses/sumner_cat/cat-reference.obj.gz",
        "models/fertility_9k_libigl.off.gz",
    ] {
        let m = read_mesh(&dir.join(name)).unwrap().mesh;
        let raw = |chord: f64| {
            skel(
                &m,
                &Params {
                    salience: 0.0,
                    chord,
                    ..Params::default()
                },
            )
        };
        let (new, old) = (raw(Params::default().chord), raw(0.0));
        let (cn, co) = (chords(&m, &new), chords(&m, &old));
        println!(
            "{name}: chords {cn} with deferral ({} chord flips, {} collapses), {co} without",
            new.stats.chord_flips, new.stats.collapses
        );
        assert_eq!(new.stats.chord_flips, 0, "{name}");
        assert_eq!(cn, 0, "{name}");
        assert!(co > 100, "{name}: {co}");
        assert_eq!(cycle_rank(&new), cycle_rank(&old), "{name}");
    }
}

/// The tips of a skeleton, each as the centroid of its surface region placed
/// on `on` (a pose with the same connectivity).
fn tip_places(s: &Skeleton, on: &Mesh) -> Vec<glam::DVec3> {
    let deg = s.degrees();
    (0..s.nodes.len())
        .filter(|&x| deg[x] == 1)
        .map(|x| {
            let vs = &s.nodes[x].vertices;
            vs.iter()
                .map(|&v| on.positions[v as usize])
                .sum::<glam::DVec3>()
                / vs.len() as f64
        })
        .collect()
}

/// How many of `a`'s places have a partner in `b` within `tol`, closest
/// pairs first, one to one.
fn matched_places(a: &[glam::DVec3], b: &[glam::DVec3], tol: f64) -> usize {
    let mut pairs: Vec<(f64, usize, usize)> = (a.iter().enumerate())
        .flat_map(|(i, p)| {
            b.iter()
                .enumerate()
                .map(move |(j, q)| (p.distance(*q), i, j))
        })
        .filter(|&(d, _, _)| d <= tol)
        .collect();
    pairs.sort_by(|x, y| x.0.total_cmp(&y.0));
    let (mut ua, mut ub) = (vec![false; a.len()], vec![false; b.len()]);
    let mut n = 0;
    for (_, i, j) in pairs {
        if !ua[i] && !ub[j] {
            (ua[i], ub[j]) = (true, true);
            n += 1;
        }
    }
    n
}

/// The file names in a pose folder but the reference's, sorted.
fn other_poses(folder: &std::path::Path, reference: &str) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(folder)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != reference)
        .collect();
    names.sort();
    names
}

/// With a tip count (`Params::tips`) the poses of one shape keep the same
/// limbs. The pose sets share their connectivity, so each tip's surface
/// region can be placed on the reference pose: a pose keeps the same limbs
/// when its tips and the reference skeleton's pair up one to one within a
/// tenth of the diagonal. At the default threshold the cats have 4–7 tips
/// and the horses 8–10; by count, eight of the nine cat poses (all but the
/// curled cat-07) and five of the seven horse poses (horse5 and horse6,
/// with flipped faces, oriented by the skeleton) keep the reference's tips.
/// The TOSCA cats (holes filled) are reported, not asserted: none of the ten
/// poses keeps all of cat0's 8 tips in place (4–7 do).
#[test]
fn a_tip_count_keeps_the_same_limbs_across_poses() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    for (set, reference, tips, at_least) in [
        ("sumner_cat", "cat-reference.obj.gz", 7, 8),
        ("tosca_horse", "horse0.off.gz", 8, 5),
        ("tosca_cat", "cat0.off.gz", 8, 0),
    ] {
        let params = Params {
            tips,
            ..Params::default()
        };
        let folder = dir.join("poses").join(set);
        // The TOSCA cats are open (two 38-edge holes): filled first, which
        // appends the same two vertices to every pose.
        let load = |n: &str| load_closed(&folder.join(n));
        let rm = load(reference);
        let diag = slicekit_core::mesh::geometry::bbox_diagonal(&rm);
        let want = tip_places(&skel(&rm, &params), &rm);
        assert_eq!(want.len(), tips, "{set}: {reference}");
        let names = other_poses(&folder, reference);
        let (mut same, mut closed) = (0, 0);
        for n in &names {
            let m = load(n);
            assert_eq!(m.n_vertices(), rm.n_vertices(), "{set}: {n}");
            let t = Topology::new(&m);
            if t.require_closed_manifold().is_err() {
                continue;
            }
            closed += 1;
            let s = skeleton::skeletonize(&m, &t, &params, None).unwrap();
            let got = tip_places(&s, &rm);
            let k = matched_places(&want, &got, 0.1 * diag);
            println!(
                "{set}: {n}: {} tips, {k} of the reference's {tips} in place, {} branches, \
                 junction degrees {:?}",
                got.len(),
                s.branches.len(),
                structure(&s).1
            );
            // A set asserted on (`at_least` > 0) reaches the count in every pose.
            assert!(
                got.len() == tips || at_least == 0,
                "{set}: {n}: {} tips",
                got.len()
            );
            if k == tips {
                same += 1;
            }
        }
        println!("{set}: {same} of {closed} poses keep the reference's {tips} tips");
        assert!(
            same >= at_least,
            "{set}: {same} of {closed} poses keep the reference's tips"
        );
    }
}

/// With one branch per limb of the segmentation (`Params::parts`), every
/// pose of the five pose sets and both resolutions of three models get
/// their reference's tip count (the threshold gives the Sumner cats 4–7,
/// the lions 2–4, the TOSCA cats 6–11); the tips' places on the reference
/// pose and the junction degrees are reported. The junction structure
/// still varies: where two limbs join the trunk at one node or at two.
#[test]
fn one_branch_per_limb_gives_every_pose_the_same_tips() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    let params = Params {
        parts: true,
        ..Params::default()
    };
    for (set, reference) in [
        ("sumner_cat", "cat-reference.obj.gz"),
        ("sumner_lion", "lion-reference.obj.gz"),
        ("tosca_cat", "cat0.off.gz"),
        ("tosca_centaur", "centaur0.off.gz"),
        ("tosca_horse", "horse0.off.gz"),
    ] {
        let folder = dir.join("poses").join(set);
        let rm = load_closed(&folder.join(reference));
        let diag = slicekit_core::mesh::geometry::bbox_diagonal(&rm);
        let rs = skel(&rm, &params);
        let want = tip_places(&rs, &rm);
        let names = other_poses(&folder, reference);
        let mut placed = Vec::new();
        for n in &names {
            let m = load_closed(&folder.join(n));
            let t = Topology::new(&m);
            let s = skeleton::skeletonize(&m, &t, &params, None).unwrap();
            let got = tip_places(&s, &rm);
            let k = matched_places(&want, &got, 0.1 * diag);
            println!(
                "parts: {set}: {n}: {} tips ({k} of the reference's {} in place), {} branches, \
                 junction degrees {:?}",
                got.len(),
                want.len(),
                s.branches.len(),
                structure(&s).1
            );
            assert_eq!(got.len(), want.len(), "{set}: {n}: tips");
            placed.push(k);
        }
        println!(
            "parts: {set}: {reference}: {} tips, {} branches, junction degrees {:?}; \
             tips in place per pose {placed:?}",
            want.len(),
            rs.branches.len(),
            structure(&rs).1
        );
    }
    for pair in [
        [
            "models/horse_40k_vhacd.off.gz",
            "models/horse_97k_cyberware.ply.gz",
        ],
        [
            "models/armadillo_29k_odedstein.obj.gz",
            "models/armadillo_73k_vmas.off.gz",
        ],
        [
            "models/fertility_9k_libigl.off.gz",
            "models/fertility_36k_vmas.off.gz",
        ],
    ] {
        let tips: Vec<usize> = pair
            .iter()
            .map(|n| {
                let s = skel(&load_closed(&dir.join(n)), &params);
                println!(
                    "parts: resolution: {n}: {} tips, {} branches, junction degrees {:?}",
                    s.tip_count(),
                    s.branches.len(),
                    structure(&s).1
                );
                s.tip_count()
            })
            .collect();
        assert_eq!(tips[0], tips[1], "{pair:?}");
    }
}

/// With `parts`, the segmentation may outlast the degeneration; the host's
/// callback is still asked while it runs, and a cancel then stops both.
#[test]
fn one_branch_per_limb_is_cancelled_while_the_segmentation_runs() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    let m = load_closed(&dir.join("models/neptune_30k_vmas.off.gz"));
    let t = Topology::new(&m);
    let params = Params {
        parts: true,
        ..Params::default()
    };
    let waited = std::sync::atomic::AtomicBool::new(false);
    let cb = |f: f32| {
        // 1.0 is reported only while the segmentation is waited for.
        if f >= 1.0 {
            waited.store(true, std::sync::atomic::Ordering::Relaxed);
            return false;
        }
        true
    };
    let r = skeleton::skeletonize(&m, &t, &params, Some(&cb));
    if waited.load(std::sync::atomic::Ordering::Relaxed) {
        assert!(matches!(r, Err(skeleton::SkeletonError::Cancelled)));
    } else {
        // The segmentation was done first (a fast machine): nothing to stop.
        assert!(r.is_ok());
    }
    println!(
        "parts: cancelled while segmenting: {}",
        waited.load(std::sync::atomic::Ordering::Relaxed)
    );
}

/// Distance from `p` to the nearest edge of `s`.
fn distance_to_skeleton(s: &Skeleton, p: glam::DVec3) -> f64 {
    s.edges
        .iter()
        .map(|&[a, b]| {
            let (a, b) = (
                glam::DVec3::from_array(s.nodes[a as usize].p),
                glam::DVec3::from_array(s.nodes[b as usize].p),
            );
            let ab = b - a;
            let t = ((p - a).dot(ab) / ab.length_squared().max(1e-300)).clamp(0.0, 1.0);
            p.distance(a + t * ab)
        })
        .fold(f64::INFINITY, f64::min)
}

/// A skeleton carried from a pose set's reference pose to the other poses
/// (`skeleton::transfer`) keeps the reference's nodes, edges, branches and
/// vertex map (one junction structure for every pose), gives the reference
/// back when carried to itself, and fits each pose as the pose's own
/// skeleton does: ≥ 95 % of the nodes inside, the mean distance to the
/// mapped vertices within 25 % of r on average. Compared with the pose's own
/// skeleton (skeletonised independently), the share of carried nodes within
/// one ball radius of it is printed. Returns the last reference.
fn transfer_fits(sets: &[(&str, &str)]) -> Option<(Mesh, Skeleton)> {
    use skeleton::transfer;
    let dir = common::data_dir()?;
    let params = Params::default();
    let tp = transfer::Params::default();
    let mut last = None;
    for &(set, reference) in sets {
        let folder = dir.join("poses").join(set);
        let rm = load_closed(&folder.join(reference));
        let rs = skel(&rm, &params);
        let diag = slicekit_core::mesh::geometry::bbox_diagonal(&rm);
        let (back, _) = transfer::transfer(&rs, &rm, &rm, &tp).unwrap();
        let moved = (rs.nodes.iter().zip(&back.nodes))
            .map(|(a, b)| glam::DVec3::from_array(a.p).distance(glam::DVec3::from_array(b.p)))
            .fold(0.0, f64::max);
        assert!(
            moved <= 1e-9 * diag,
            "{set}: carried to itself, a node moved {moved}"
        );
        for n in other_poses(&folder, reference) {
            let m = load_closed(&folder.join(&n));
            let t0 = std::time::Instant::now();
            let (s, report) = transfer::transfer(&rs, &rm, &m, &tp).unwrap();
            let secs = t0.elapsed().as_secs_f64();
            assert_eq!(s.edges, rs.edges);
            assert_eq!(s.branches, rs.branches);
            assert_eq!(s.vertex_to_node, rs.vertex_to_node);
            let own = skel(&m, &params);
            let (inside, ratio, within) = centredness(&m, &s);
            let near = (s.nodes.iter())
                .filter(|x| distance_to_skeleton(&own, glam::DVec3::from_array(x.p)) <= x.r)
                .count() as f64
                / s.nodes.len() as f64;
            println!(
                "transfer: {set}: {reference} → {n}: {} nodes ({} by slices, {} by rotation, {} \
                 by translation) in {secs:.3} s; inside {:.1} %, distance to mapped vertices / r \
                 {ratio:.3}, within 25 % {:.1} %; {:.1} % of the nodes within r of the pose's own \
                 skeleton ({} tips, {} branches; the reference {} and {})",
                s.nodes.len(),
                report.sliced,
                report.fitted,
                report.translated,
                100.0 * inside,
                100.0 * within,
                100.0 * near,
                own.tip_count(),
                own.branches.len(),
                rs.tip_count(),
                rs.branches.len(),
            );
            assert!(inside >= 0.95, "{set}: {n}: inside {inside}");
            assert!((ratio - 1.0).abs() <= 0.25, "{set}: {n}: ratio {ratio}");
        }
        last = Some((rm, rs));
    }
    last
}

/// [`transfer_fits`] on the TOSCA horses; another shape's mesh is refused.
#[test]
fn a_transferred_skeleton_fits_every_pose() {
    let Some((rm, rs)) = transfer_fits(&[("tosca_horse", "horse0.off.gz")]) else {
        return;
    };
    let dir = common::data_dir().unwrap();
    let lion = load_closed(&dir.join("poses/sumner_lion/lion-reference.obj.gz"));
    let tp = skeleton::transfer::Params::default();
    let e = skeleton::transfer::transfer(&rs, &rm, &lion, &tp)
        .unwrap_err()
        .to_string();
    assert!(e.contains("two poses of one mesh"), "{e}");
}

/// [`transfer_fits`] on all five pose sets (about six minutes on two cores):
/// `cargo test --release -p slicekit-core --test skeleton -- --ignored --nocapture transfer`.
#[test]
#[ignore]
fn a_transferred_skeleton_fits_every_pose_of_every_set() {
    transfer_fits(&[
        ("sumner_cat", "cat-reference.obj.gz"),
        ("sumner_lion", "lion-reference.obj.gz"),
        ("tosca_cat", "cat0.off.gz"),
        ("tosca_centaur", "centaur0.off.gz"),
        ("tosca_horse", "horse0.off.gz"),
    ]);
}
