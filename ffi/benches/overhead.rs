//! FFI overhead: `sk_msp` against `slicekit_core::msp::compute` on the same
//! 100 k-face mesh in the same run. `cargo bench -p slicekit-ffi`.

use slicekit::*;
use slicekit_core::mesh::{shapes, Topology};
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let m = shapes::torus(3.0, 1.0, 250, 200); // 100 000 faces
    let reps = 11;
    let positions: Vec<f64> = m.positions.iter().flat_map(|p| p.to_array()).collect();
    let tris: Vec<u32> = m.triangles.iter().flatten().copied().collect();
    let mut h: *mut SkMesh = std::ptr::null_mut();
    // SAFETY: valid arrays of the stated lengths and an out pointer.
    assert_eq!(
        unsafe {
            sk_mesh_from_arrays(
                positions.as_ptr(),
                m.n_vertices(),
                tris.as_ptr(),
                m.n_faces(),
                &mut h,
            )
        },
        SK_OK
    );
    let topo = Topology::new(&m);
    let mut out = vec![0.0; m.n_vertices()];
    let (mut rust, mut c) = (Vec::new(), Vec::new());
    for _ in 0..reps {
        let t = Instant::now();
        let f = slicekit_core::msp::compute(&m, &topo, &Default::default(), None).unwrap();
        rust.push(t.elapsed().as_secs_f64());
        std::hint::black_box(f);
        let t = Instant::now();
        // SAFETY: live handle, buffer of n_vertices doubles.
        let rc = unsafe { sk_msp(h, std::ptr::null(), out.as_mut_ptr(), out.len()) };
        c.push(t.elapsed().as_secs_f64());
        assert_eq!(rc, SK_OK);
    }
    // SAFETY: handle from sk_mesh_from_arrays, freed once.
    unsafe { sk_mesh_free(h) };
    let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let (r, cc) = (median(rust.clone()), median(c.clone()));
    println!(
        "faces {}  rust msp::compute {:.4} s  C sk_msp {:.4} s  overhead {:+.2} % (medians of {reps}, interleaved); minima {:.4} / {:.4} s: {:+.2} %",
        m.n_faces(),
        r,
        cc,
        100.0 * (cc / r - 1.0),
        min(&rust),
        min(&c),
        100.0 * (min(&c) / min(&rust) - 1.0)
    );
}
