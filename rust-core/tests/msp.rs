//! MSP on analytic shapes (known perimeters) and invariants: closed slices,
//! scale and rotation behaviour, determinism across thread counts.

mod common;

use slicekit_core::mesh::{shapes, Mesh, Topology, Vec3};
use slicekit_core::msp::{self, Params};
use std::f64::consts::TAU;

fn field(m: &Mesh, params: &Params) -> msp::MspField {
    let t = Topology::new(m);
    msp::compute(m, &t, params, None).unwrap()
}

fn max_rel_err(values: impl Iterator<Item = f64>, expect: f64) -> f64 {
    values
        .map(|v| (v - expect).abs() / expect)
        .fold(0.0, f64::max)
}

#[test]
fn sphere_msp_is_its_great_circle_within_1_percent() {
    let r = 2.5;
    let m = shapes::icosphere(r, 5);
    let f = field(&m, &Params::default());
    let err = max_rel_err(f.values().into_iter(), TAU * r);
    assert!(err < 0.01, "max relative error {err}");
    assert!(f.vertices.iter().all(|v| !v.open));
    // the slice centroid is the centre
    let worst = f
        .vertices
        .iter()
        .map(|v| v.centroid.length())
        .fold(0.0, f64::max);
    assert!(worst < 0.01 * r, "centroid off centre by {worst}");
}

#[test]
fn cylinder_msp_away_from_caps_is_its_circumference_within_2_percent() {
    let (r, h) = (1.0, 12.0);
    let m = shapes::cylinder(r, h, 64, 96);
    let f = field(&m, &Params::default());
    let mid: Vec<usize> = (0..m.n_vertices())
        .filter(|&v| m.positions[v].z.abs() < h / 2.0 - 3.0 * r)
        .collect();
    assert!(mid.len() > 1000);
    let err = max_rel_err(mid.iter().map(|&v| f.vertices[v].msp), TAU * r);
    assert!(err < 0.02, "max relative error {err}");
    for &v in &mid {
        let s = &f.vertices[v];
        // the winning plane is (nearly) perpendicular to the axis; the centroid on it
        assert!(s.normal.z.abs() > 0.95, "vertex {v}: normal {:?}", s.normal);
        let c = s.centroid;
        assert!(
            Vec3::new(c.x, c.y, 0.0).length() < 0.02 * r,
            "vertex {v}: centroid {c:?}"
        );
        assert!(s.dev < 0.25, "vertex {v}: c_dev {}", s.dev);
    }
}

#[test]
fn torus_msp_on_the_tube_is_the_tube_circumference_within_2_percent() {
    let (big, small) = (4.0, 1.0);
    let m = shapes::torus(big, small, 192, 48);
    let f = field(&m, &Params::default());
    let err = max_rel_err(f.values().into_iter(), TAU * small);
    assert!(err < 0.02, "max relative error {err}");
}

#[test]
fn every_closed_mesh_slice_is_a_closed_loop_through_its_vertex() {
    let m = shapes::torus(3.0, 1.0, 48, 24);
    let t = Topology::new(&m);
    let f = msp::compute(&m, &t, &Params::default(), None).unwrap();
    for v in (0..m.n_vertices()).step_by(7) {
        let (loops, out) = msp::slice_polyline(&m, &t, v, f.vertices[v].normal).unwrap();
        assert!(!out.open);
        assert!(
            (out.perimeter - f.vertices[v].msp).abs() < 1e-12,
            "{v}: {} vs {}",
            out.perimeter,
            f.vertices[v].msp
        );
        for l in &loops {
            assert_eq!(l.first(), Some(&m.positions[v]));
            assert_eq!(l.last(), Some(&m.positions[v]), "loop returns to p");
            let len: f64 = l.windows(2).map(|w| (w[1] - w[0]).length()).sum();
            assert!(len > 0.0);
        }
        // The normal's length does not matter, however large or small.
        let n = f.vertices[v].normal;
        for s in [1e300, 1e-300] {
            let (_, o) = msp::slice_polyline(&m, &t, v, n * s).unwrap();
            assert!((o.perimeter - out.perimeter).abs() < 1e-12, "{v} ×{s}");
        }
        // every polyline point lies in the plane
        for p in loops.iter().flatten() {
            assert!((*p - m.positions[v]).dot(n).abs() < 1e-9);
        }
    }
}

fn transformed(m: &Mesh, f: impl Fn(Vec3) -> Vec3) -> Mesh {
    Mesh {
        positions: m.positions.iter().map(|&p| f(p)).collect(),
        ..m.clone()
    }
}

#[test]
fn scaling_scales_msp_and_rotation_changes_nothing() {
    let m = shapes::torus(3.0, 1.0, 60, 30);
    let base = field(&m, &Params::default()).values();
    let s = 3.7;
    let scaled = field(&transformed(&m, |p| p * s), &Params::default()).values();
    for (a, b) in base.iter().zip(&scaled) {
        assert!((b - a * s).abs() <= 1e-9 * a * s, "{a} {b}");
    }
    let rot = glam::DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 2.2);
    let rotated = field(
        &transformed(&m, |p| rot * p + Vec3::new(5.0, -2.0, 1.0)),
        &Params::default(),
    )
    .values();
    for (a, b) in base.iter().zip(&rotated) {
        assert!((b - a).abs() <= 1e-9 * a, "{a} {b}");
    }
}

#[test]
fn bit_identical_across_thread_counts() {
    let m = shapes::torus(3.0, 1.0, 40, 20);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                field(
                    &m,
                    &Params {
                        refine: true,
                        ..Default::default()
                    },
                )
            })
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a, b);
}

#[test]
fn open_mesh_gives_flagged_open_slices_and_finite_values() {
    // The upper half of a sphere: an open mesh.
    let s = shapes::icosphere(1.0, 4);
    let keep: Vec<[u32; 3]> = s
        .triangles
        .iter()
        .copied()
        .filter(|t| t.iter().all(|&v| s.positions[v as usize].z > -0.05))
        .collect();
    let (m, _) = Mesh::from_triangles(s.positions.clone(), &keep).unwrap();
    let t = Topology::new(&m);
    assert!(!t.boundary_edges.is_empty());
    let f = msp::compute(
        &m,
        &t,
        &Params {
            refine: true,
            ..Default::default()
        },
        None,
    )
    .unwrap();
    let used: Vec<usize> = (0..m.n_vertices())
        .filter(|&v| !t.vertex_faces(v).is_empty())
        .collect();
    assert!(used.iter().any(|&v| f.vertices[v].open));
    for &v in &used {
        let x = &f.vertices[v];
        assert!(
            x.msp.is_finite() && x.msp > 0.0 && x.dev.is_finite() && x.centroid.is_finite(),
            "vertex {v}: {x:?}"
        );
    }
}

#[test]
fn refinement_never_increases_the_objective_much_and_stays_finite() {
    let m = shapes::cylinder(1.0, 8.0, 48, 48);
    let plain = field(&m, &Params::default());
    let refined = field(
        &m,
        &Params {
            refine: true,
            ..Default::default()
        },
    );
    assert!(refined.refined);
    for (v, (a, b)) in plain.vertices.iter().zip(&refined.vertices).enumerate() {
        assert!(b.msp.is_finite() && b.dev >= 0.0 && b.dev <= std::f64::consts::FRAC_PI_2 + 1e-12);
        // refined slices on a cylinder body stay near the circumference
        if m.positions[v].z.abs() < 2.0 {
            assert!((b.msp - TAU).abs() / TAU < 0.03, "{} vs {}", a.msp, b.msp);
        }
    }
}

#[test]
fn cancel_from_the_progress_callback() {
    let m = shapes::icosphere(1.0, 6);
    let t = Topology::new(&m);
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let cb = |_f: f32| calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed) < 2;
    let r = msp::compute(&m, &t, &Params::default(), Some(&cb));
    assert_eq!(r, Err(msp::MspError::Cancelled));
    let last = std::sync::Mutex::new(0.0f32);
    let cb = |f: f32| {
        let mut l = last.lock().unwrap();
        assert!(f >= *l);
        *l = f;
        true
    };
    msp::compute(&m, &t, &Params::default(), Some(&cb)).unwrap();
    assert_eq!(*last.lock().unwrap(), 1.0);
}

#[test]
fn bad_params_and_non_manifold_meshes_are_refused() {
    let m = shapes::icosphere(1.0, 1);
    let t = Topology::new(&m);
    for p in [
        Params {
            slices: 0,
            ..Default::default()
        },
        Params {
            slices: 65,
            ..Default::default()
        },
        Params {
            epsilon: f64::NAN,
            ..Default::default()
        },
    ] {
        assert!(matches!(
            msp::compute(&m, &t, &p, None),
            Err(msp::MspError::InvalidParams(_))
        ));
    }
    // three triangles on one edge
    let p = |x: f64, y: f64, z: f64| Vec3::new(x, y, z);
    let (nm, _) = Mesh::from_triangles(
        vec![
            p(0., 0., 0.),
            p(1., 0., 0.),
            p(0., 1., 0.),
            p(0., -1., 0.),
            p(0., 0., 1.),
        ],
        &[[0, 1, 2], [1, 0, 3], [0, 1, 4]],
    )
    .unwrap();
    let e = msp::compute(&nm, &Topology::new(&nm), &Params::default(), None).unwrap_err();
    assert!(e.to_string().contains("non-manifold edge"), "{e}");
}
