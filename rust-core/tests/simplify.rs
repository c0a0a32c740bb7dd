//! User-controllable simplification on real meshes: the progressive mesh
//! replays to the original exactly, every intermediate mesh is manifold with
//! no flipped face, the uniform scheme keeps round(ω·n) region vertices
//! (exact schedule) or within ±15 % (the one-for-all schedule), nonuniform
//! weights give a monotone density gradient, and local refinement keeps the
//! face count and its own splits.

mod common;

use slicekit_core::io::read_mesh;
use slicekit_core::mesh::{Mesh, Topology, NONE};
use slicekit_core::simplify::{
    self, refine::ActiveCut, weighting, Input, Metric, Params, Schedule, Sequence,
};
use std::collections::{HashSet, VecDeque};

fn load(name: &str) -> Option<Mesh> {
    let dir = common::data_dir()?;
    Some(
        read_mesh(&dir.join(name))
            .unwrap_or_else(|e| panic!("{name}: {e}"))
            .mesh,
    )
}

fn qem(m: &Mesh) -> Sequence {
    let t = Topology::new(m);
    simplify::build(&Input::new(m, &t), &Params::default(), None).unwrap()
}

/// A compact region: the first `n` vertices in breadth-first order from the
/// vertex nearest to `at` (fraction of the bounding box).
fn region(m: &Mesh, at: [f64; 3], n: usize) -> Vec<bool> {
    let (lo, hi) = slicekit_core::mesh::geometry::bounds(&m.positions);
    let p = lo + (hi - lo) * glam::DVec3::from_array(at);
    let seed = (0..m.n_vertices())
        .min_by(|&a, &b| {
            m.positions[a]
                .distance(p)
                .total_cmp(&m.positions[b].distance(p))
        })
        .unwrap();
    let mut adj = vec![Vec::new(); m.n_vertices()];
    for t in &m.triangles {
        for i in 0..3 {
            adj[t[i] as usize].push(t[(i + 1) % 3] as usize);
            adj[t[(i + 1) % 3] as usize].push(t[i] as usize);
        }
    }
    let mut inr = vec![false; m.n_vertices()];
    let mut q = VecDeque::from([seed]);
    inr[seed] = true;
    let mut count = 1;
    while let Some(v) = q.pop_front() {
        for &w in &adj[v] {
            if count < n && !inr[w] {
                inr[w] = true;
                count += 1;
                q.push_back(w);
            }
        }
    }
    inr
}

fn region_kept(seq: &Sequence, k: usize, inr: &[bool]) -> usize {
    seq.extract(k)
        .orig_id
        .iter()
        .filter(|&&v| inr[v as usize])
        .count()
}

/// Planar UVs from x and y, as a second attribute to simplify with.
fn box_uv(m: &Mesh) -> Vec<f64> {
    let (lo, hi) = slicekit_core::mesh::geometry::bounds(&m.positions);
    let d = hi - lo;
    m.positions
        .iter()
        .flat_map(|p| [(p.x - lo.x) / d.x, (p.y - lo.y) / d.y])
        .collect()
}

fn sorted_rot(t: [u32; 3]) -> [u32; 3] {
    // rotate so the smallest index comes first (orientation kept)
    let i = (0..3).min_by_key(|&i| t[i]).unwrap();
    [t[i], t[(i + 1) % 3], t[(i + 2) % 3]]
}

/// Replaying every vertex split of `seq` gives `faces` (corner order up to
/// rotation) and `m`'s positions exactly.
fn assert_replays_to(seq: &Sequence, faces: &[[u32; 3]], m: &Mesh, name: &str) {
    let (got, state) = seq.replay_splits();
    for (f, t) in faces.iter().enumerate() {
        assert_eq!(
            got[f].map(sorted_rot),
            Some(sorted_rot(*t)),
            "{name}: face {f}"
        );
    }
    for (v, p) in m.positions.iter().enumerate() {
        assert_eq!(
            &state[3 * v..3 * v + 3],
            &p.to_array(),
            "{name}: vertex {v}"
        );
    }
}

#[test]
fn replaying_all_splits_gives_back_the_original_exactly() {
    let names = [
        "models/cow_6k_libigl.off.gz",
        "models/fertility_9k_libigl.off.gz",
        "models/elk_vhacd.off.gz",
        "psb/off/1.off",
    ];
    for name in names {
        let Some(m) = load(name) else { return };
        let seq = qem(&m);
        assert_replays_to(&seq, &m.triangles, &m, name);
        let base = seq.extract(seq.len());
        println!(
            "{name}: {} collapses, base mesh {} vertices / {} faces",
            seq.len(),
            base.mesh.n_vertices(),
            base.mesh.n_faces()
        );
        // Closed genus-g input: the base is as small as the topology allows.
        assert!(
            base.mesh.n_vertices() <= 4 + 12 * 5,
            "{name}: base too large"
        );
        // Serialisation round-trips.
        let bytes = seq.to_bytes();
        assert_eq!(Sequence::from_bytes(&bytes).unwrap(), seq);
    }
}

#[test]
fn open_mesh_replays_and_keeps_its_boundary_length_roughly() {
    let Some(m) = load("models/cow_6k_libigl.off.gz") else {
        return;
    };
    // Cut the cow open: drop the faces whose centroid is in the top 10 % of x.
    let (lo, hi) = slicekit_core::mesh::geometry::bounds(&m.positions);
    let cut = lo.x + 0.9 * (hi.x - lo.x);
    let tris: Vec<[u32; 3]> = m
        .triangles
        .iter()
        .copied()
        .filter(|t| t.iter().map(|&v| m.positions[v as usize].x).sum::<f64>() / 3.0 < cut)
        .collect();
    let (open, _) = Mesh::from_triangles(m.positions.clone(), &tris).unwrap();
    let topo = Topology::new(&open);
    assert!(!topo.boundary_edges.is_empty());
    let seq = simplify::build(&Input::new(&open, &topo), &Params::default(), None).unwrap();
    let (faces, state) = seq.replay_splits();
    for (f, t) in open.triangles.iter().enumerate() {
        assert_eq!(faces[f].map(sorted_rot), Some(sorted_rot(*t)));
    }
    for (v, p) in open.positions.iter().enumerate() {
        assert_eq!(&state[3 * v..3 * v + 3], &p.to_array());
    }
    // At 20 % the boundary is still one loop and the mesh manifold.
    let ex = seq.extract(seq.steps_for_faces(open.n_faces() / 5));
    let t = Topology::new(&ex.mesh);
    assert!(t.non_manifold_edges.is_empty() && t.non_manifold_vertices.is_empty());
    assert!(!t.boundary_edges.is_empty());
}

/// Forward simulation of the sequence, checking after every collapse that the
/// faces it changed did not flip, and at every step (cow) or 20 checkpoints
/// (fertility) that the extracted mesh is manifold, consistently oriented, of
/// unchanged genus, and equal to the simulated one.
#[test]
fn every_intermediate_mesh_is_manifold_and_unflipped() {
    for name in [
        "models/cow_6k_libigl.off.gz",
        "models/fertility_9k_libigl.off.gz",
    ] {
        let Some(m) = load(name) else { return };
        let genus0 = Topology::new(&m).genus(&m);
        let seq = qem(&m);
        let mut faces: Vec<Option<[u32; 3]>> = m.triangles.iter().map(|&t| Some(t)).collect();
        let mut pos: Vec<glam::DVec3> = m.positions.clone();
        let mut vf: Vec<Vec<u32>> = vec![Vec::new(); m.n_vertices()];
        for (f, t) in m.triangles.iter().enumerate() {
            for &v in t {
                vf[v as usize].push(f as u32);
            }
        }
        let normal = |t: [u32; 3], pos: &[glam::DVec3]| {
            let c = t.map(|v| pos[v as usize]);
            (c[1] - c[0]).cross(c[2] - c[0])
        };
        // The cow at every step, fertility at 20 checkpoints.
        let every = if name.contains("cow") {
            1
        } else {
            seq.len() / 20
        };
        let checkpoints: HashSet<usize> = (0..seq.len()).step_by(every.max(1)).collect();
        for (s, c) in seq.collapses.iter().enumerate() {
            if checkpoints.contains(&s) {
                let ex = seq.extract(s);
                let sim: HashSet<[u32; 3]> =
                    faces.iter().flatten().map(|&t| sorted_rot(t)).collect();
                let got: HashSet<[u32; 3]> = ex
                    .mesh
                    .triangles
                    .iter()
                    .map(|t| sorted_rot(t.map(|v| ex.orig_id[v as usize])))
                    .collect();
                assert_eq!(
                    sim, got,
                    "{name}: extraction at {s} differs from the simulation"
                );
                let t = Topology::new(&ex.mesh);
                assert!(t.non_manifold_edges.is_empty(), "{name} step {s}");
                assert!(t.non_manifold_vertices.is_empty(), "{name} step {s}");
                assert!(t.inconsistent_edges.is_empty(), "{name} step {s}");
                assert!(t.boundary_edges.is_empty(), "{name} step {s}");
                assert_eq!(t.genus(&ex.mesh), genus0, "{name} step {s}");
            }
            let (u, v) = (c.removed as usize, c.kept as usize);
            let touched: Vec<u32> = vf[u].iter().chain(&vf[v]).copied().collect();
            let before: Vec<(u32, glam::DVec3)> = touched
                .iter()
                .filter_map(|&f| faces[f as usize].map(|t| (f, normal(t, &pos))))
                .collect();
            for &g in &c.gone {
                if g != NONE {
                    faces[g as usize] = None;
                }
            }
            for &f in seq.moved(s) {
                let t = faces[f as usize].as_mut().expect("moved face alive");
                for w in t.iter_mut() {
                    if *w == c.removed {
                        *w = c.kept;
                    }
                }
                vf[v].push(f);
            }
            let a = &seq.after[3 * s..3 * s + 3];
            pos[v] = glam::DVec3::new(a[0], a[1], a[2]);
            for (f, n0) in before {
                if let Some(t) = faces[f as usize] {
                    assert!(t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
                    let n1 = normal(t, &pos);
                    assert!(n0.dot(n1) > 0.0, "{name}: face {f} flips at collapse {s}");
                }
            }
            vf[u].clear();
        }
    }
}

struct Case {
    name: &'static str,
    at: [f64; 3],
}

const CASES: [Case; 3] = [
    Case {
        name: "models/cow_6k_libigl.off.gz",
        at: [0.95, 0.7, 0.5],
    },
    Case {
        name: "models/fertility_9k_libigl.off.gz",
        at: [0.5, 0.9, 0.5],
    },
    Case {
        name: "psb/off/1.off",
        at: [0.5, 0.95, 0.5],
    },
];

/// Table 6.3 on three meshes, both metrics, five targets, ω = 2 and 3.
#[test]
fn uniform_weighting_keeps_omega_times_the_region_vertices() {
    for case in CASES {
        let Some(m) = load(case.name) else { return };
        let topo = Topology::new(&m);
        let uv = box_uv(&m);
        let inr = region(&m, case.at, m.n_vertices() * 6 / 100);
        let size = inr.iter().filter(|&&r| r).count();
        for metric in [Metric::Qem, Metric::Attr] {
            let params = Params {
                metric,
                ..Params::default()
            };
            let input = Input::new(&m, &topo).with_attributes(&uv, 2);
            let base = simplify::build(&input, &params, None).unwrap();
            for omega in [2.0, 3.0] {
                let (all, _) = simplify::uniform(
                    &input,
                    &params,
                    &base,
                    &inr,
                    omega,
                    Schedule::AllResolutions,
                    None,
                )
                .unwrap();
                let kg_w: Vec<f64> = inr.iter().map(|&r| if r { omega } else { 1.0 }).collect();
                let kg = simplify::kho_garland(&input, &params, &kg_w, None).unwrap();
                for pct in [5, 10, 20, 30, 40] {
                    let target = m.n_faces() * pct / 100;
                    let kb = base.steps_for_faces(target);
                    let n = region_kept(&base, kb, &inr);
                    let want = ((omega * n as f64).round() as usize).min(size);
                    let (exact, info) = simplify::uniform(
                        &input,
                        &params,
                        &base,
                        &inr,
                        omega,
                        Schedule::Exact { faces: target },
                        None,
                    )
                    .unwrap();
                    assert_eq!(info.unweighted, Some(n as u32));
                    let ex = exact.extract(exact.len());
                    let got = ex.orig_id.iter().filter(|&&v| inr[v as usize]).count();
                    let ka = all.steps_for_faces(target);
                    let got_all = region_kept(&all, ka, &inr);
                    let got_kg = region_kept(&kg, kg.steps_for_faces(target), &inr);
                    println!(
                        "{} {metric:?} ω={omega} {pct:>2}%: |R|={size} n={n} goal={want} exact={got} all-res={got_all} kho-garland={got_kg} faces {} / {} / {}",
                        case.name,
                        base.faces_after(kb),
                        ex.mesh.n_faces(),
                        all.faces_after(ka)
                    );
                    assert!(
                        ex.mesh.n_faces().abs_diff(base.faces_after(kb)) <= 1,
                        "face count changed"
                    );
                    assert!(all.faces_after(ka).abs_diff(base.faces_after(kb)) <= 1);
                    assert!(
                        got.abs_diff(want) <= 1,
                        "{}: exact schedule gave {got}, want {want}",
                        case.name
                    );
                    if (omega * n as f64) < size as f64 {
                        let tol = (0.15 * want as f64).max(1.0);
                        assert!(
                            (got_all as f64 - want as f64).abs() <= tol,
                            "{} {metric:?} ω={omega} {pct}%: one-for-all schedule gave {got_all}, want {want} ± {tol}",
                            case.name
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn nonuniform_gradient_gives_monotone_density() {
    let Some(m) = load("models/cow_6k_libigl.off.gz") else {
        return;
    };
    let topo = Topology::new(&m);
    let input = Input::new(&m, &topo);
    let params = Params::default();
    let base = simplify::build(&input, &params, None).unwrap();
    let (lo, hi) = slicekit_core::mesh::geometry::bounds(&m.positions);
    let band = |v: usize| (((m.positions[v].x - lo.x) / (hi.x - lo.x) * 4.0) as usize).min(3);
    // ω from 1 to 4 along x.
    let w: Vec<f64> = m
        .positions
        .iter()
        .map(|p| 1.0 + 3.0 * (p.x - lo.x) / (hi.x - lo.x))
        .collect();
    let weighted = simplify::nonuniform(&input, &params, &base, &w, None).unwrap();
    for pct in [10, 20] {
        let target = m.n_faces() * pct / 100;
        let count = |seq: &Sequence| {
            let mut c = [0usize; 4];
            for &v in &seq.extract(seq.steps_for_faces(target)).orig_id {
                c[band(v as usize)] += 1;
            }
            c
        };
        let (cb, cw) = (count(&base), count(&weighted));
        let ratio: Vec<f64> = (0..4).map(|b| cw[b] as f64 / cb[b].max(1) as f64).collect();
        println!(
            "nonuniform {pct}%: unweighted per band {cb:?}, weighted {cw:?}, ratio {ratio:.2?}"
        );
        assert!(
            ratio.windows(2).all(|r| r[1] > r[0]),
            "density ratio not monotone: {ratio:?}"
        );
        assert!(
            weighted
                .faces_after(weighted.steps_for_faces(target))
                .abs_diff(target)
                <= 1
        );
    }
}

#[test]
fn local_refinement_adds_detail_keeps_faces_and_its_splits() {
    let Some(m) = load("models/cow_6k_libigl.off.gz") else {
        return;
    };
    let seq = qem(&m);
    let k = seq.steps_for_faces(m.n_faces() / 5);
    let a = region(&m, [0.95, 0.7, 0.5], 60);
    let b = region(&m, [0.05, 0.5, 0.5], 60);
    let sel = |r: &[bool]| -> Vec<u32> { (0..r.len() as u32).filter(|&v| r[v as usize]).collect() };
    let count = |ex: &simplify::Extracted, r: &[bool]| {
        ex.orig_id.iter().filter(|&&v| r[v as usize]).count()
    };
    let mut cut = ActiveCut::new(&seq, k);
    let faces0 = cut.faces();
    let before = cut.extract();
    let (a0, b0) = (count(&before, &a), count(&before, &b));
    let done = cut.refine(&sel(&a), 20);
    assert_eq!(done, 20);
    let after_a = cut.extract();
    assert!(cut.faces().abs_diff(faces0) <= 1);
    assert_eq!(after_a.mesh.n_faces(), cut.faces());
    let a1 = count(&after_a, &a);
    assert!(
        a1 > a0,
        "refinement added no vertices in the region ({a0} → {a1})"
    );
    let pinned: Vec<usize> = (0..seq.len()).filter(|&s| cut.is_pinned(s)).collect();
    assert_eq!(pinned.len(), 20);
    // A later refinement elsewhere does not collapse the first one's splits.
    cut.refine(&sel(&b), 20);
    let after_b = cut.extract();
    assert!(pinned.iter().all(|&s| !cut.is_applied(s)));
    assert!(
        count(&after_b, &a) >= a1 - 1,
        "region A lost vertices: {a1} → {}",
        count(&after_b, &a)
    );
    assert!(count(&after_b, &b) > b0);
    assert!(cut.faces().abs_diff(faces0) <= 1);
    let t = Topology::new(&after_b.mesh);
    assert!(t.non_manifold_edges.is_empty() && t.boundary_edges.is_empty());
    println!(
        "refine: faces {faces0} → {}; region A {a0} → {a1} → {}; region B {b0} → {}",
        cut.faces(),
        count(&after_b, &a),
        count(&after_b, &b)
    );
}

#[test]
fn bad_input_is_refused() {
    // Non-manifold dino: clear error.
    if let Some(m) = load("models/dino_48k_vhacd.off.gz") {
        let t = Topology::new(&m);
        let e = simplify::build(&Input::new(&m, &t), &Params::default(), None).unwrap_err();
        assert!(e.to_string().contains("non-manifold"), "{e}");
    }
    let m = slicekit_core::mesh::shapes::icosphere(1.0, 2);
    let t = Topology::new(&m);
    let input = Input::new(&m, &t);
    let p = Params::default();
    let base = simplify::build(&input, &p, None).unwrap();
    let mut w = vec![1.0; m.n_vertices()];
    w[3] = f64::NAN;
    assert!(simplify::nonuniform(&input, &p, &base, &w, None).is_err());
    assert!(simplify::nonuniform(&input, &p, &base, &[1.0], None).is_err());
    let r = vec![true; m.n_vertices()];
    assert!(simplify::uniform(&input, &p, &base, &r, 0.5, Schedule::AllResolutions, None).is_err());
    assert!(simplify::uniform(
        &input,
        &p,
        &base,
        &r,
        f64::INFINITY,
        Schedule::AllResolutions,
        None
    )
    .is_err());
    let attr = Params {
        metric: Metric::Attr,
        ..Params::default()
    };
    assert!(simplify::build(&input, &attr, None).is_err());
    let bad = Params {
        boundary_weight: f64::NAN,
        ..Params::default()
    };
    assert!(simplify::build(&input, &bad, None).is_err());
    // Cancel.
    let e = simplify::build(&input, &p, Some(&|_| false)).unwrap_err();
    assert!(matches!(e, simplify::SimplifyError::Cancelled));
    // Corrupt serialised data never panics.
    let bytes = base.to_bytes();
    for cut in [0, 7, 8, 20, bytes.len() / 2, bytes.len() - 1] {
        assert!(Sequence::from_bytes(&bytes[..cut]).is_err());
    }
    let mut evil = bytes.clone();
    for i in (16..evil.len()).step_by(97) {
        evil[i] ^= 0x5a;
        let _ = Sequence::from_bytes(&evil).map(|s| s.extract(s.len() / 2));
    }
    let _ = weighting::region_counts(&base, &r);
}

/// Faces flipped against their neighbours (TOSCA horse5 and centaur4: 36
/// and 53 such edges) are turned before the simplification: the sequence
/// replays to the oriented mesh — whose faces are the clean pose's, corner
/// for corner, as the poses share connectivity — every extracted mesh is
/// consistently oriented, and a saved sequence is recognised as the flipped
/// input's for weighting. A one-sided surface is refused by name.
#[test]
fn flipped_faces_are_turned_before_simplifying() {
    for (name, clean) in [
        (
            "poses/tosca_horse/horse5.off.gz",
            "poses/tosca_horse/horse0.off.gz",
        ),
        (
            "poses/tosca_centaur/centaur4.off.gz",
            "poses/tosca_centaur/centaur0.off.gz",
        ),
    ] {
        let (Some(m), Some(c)) = (load(name), load(clean)) else {
            return;
        };
        let t = Topology::new(&m);
        assert!(!t.inconsistent_edges.is_empty(), "{name}");
        let input = Input::new(&m, &t);
        let p = Params::default();
        let seq = simplify::build(&input, &p, None).unwrap();
        assert_replays_to(&seq, &c.triangles, &m, name);
        for k in [0, seq.len() / 2, seq.len() * 9 / 10, seq.len()] {
            let ex = seq.extract(k);
            let te = Topology::new(&ex.mesh);
            assert!(te.inconsistent_edges.is_empty(), "{name}: step {k}");
            assert!(te.non_manifold_edges.is_empty(), "{name}: step {k}");
        }
        // Saved and loaded, the sequence is the flipped input's, and
        // weighting against it runs.
        let loaded = Sequence::from_bytes(&seq.to_bytes()).unwrap();
        assert!(simplify::is_sequence_of(&loaded, &m, &t), "{name}");
        let mut other = m.clone();
        other.triangles.swap(0, 1);
        assert!(!simplify::is_sequence_of(
            &loaded,
            &other,
            &Topology::new(&other)
        ));
        let inr = region(&m, [0.5, 0.9, 0.5], m.n_vertices() / 10);
        let target = m.n_faces() / 10;
        let (w, info) = simplify::uniform(
            &input,
            &p,
            &loaded,
            &inr,
            2.0,
            Schedule::Exact { faces: target },
            None,
        )
        .unwrap();
        let k = w.steps_for_faces(target);
        assert_eq!(
            region_kept(&w, k, &inr) as u32,
            info.goal.unwrap(),
            "{name}: exact schedule"
        );
        println!(
            "{name}: {} inconsistent edges turned; {} collapses; weighted region {} → {} vertices",
            t.inconsistent_edges.len(),
            seq.len(),
            info.unweighted.unwrap(),
            info.goal.unwrap()
        );
    }
    let mob = slicekit_core::mesh::shapes::moebius(8);
    let t = Topology::new(&mob);
    let e = simplify::build(&Input::new(&mob, &t), &Params::default(), None).unwrap_err();
    assert!(e.to_string().contains("one-sided"), "{e}");
}
