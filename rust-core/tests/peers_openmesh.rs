//! Cross-check with an independent implementation: OpenMesh's Decimater
//! (ModQuadric + ModNormalFlipping, Debian libopenmesh-dev, built by
//! tests/peers/build.sh into target/peers/). At the same face count our QEM
//! mesh must be at least as close to the input (mean two-sided distance
//! ≤ 1.05× OpenMesh's), and OpenMesh's own result must be a valid mesh of
//! that size (so the harness compares like with like).

mod common;

use slicekit_core::io::{read_mesh, write_mesh};
use slicekit_core::mesh::distance::surface_distance;
use slicekit_core::mesh::Topology;
use slicekit_core::simplify::{self, Input, Params};
use std::path::PathBuf;
use std::process::Command;

fn openmesh_peer() -> Option<PathBuf> {
    common::peer("openmesh_peer")
}

#[test]
fn our_qem_is_as_close_as_openmesh_at_the_same_face_count() {
    let Some(peer) = openmesh_peer() else { return };
    let Some(data) = common::data_dir() else {
        return;
    };
    let dir = common::temp_dir("openmesh");
    for (name, ratio) in [
        ("models/cow_6k_libigl.off.gz", 0.1),
        ("models/fertility_9k_libigl.off.gz", 0.05),
        ("psb/off/381.off", 0.02),
        ("models/camel_20k_vhacd.off.gz", 0.01),
    ] {
        let m = read_mesh(&data.join(name)).unwrap().mesh;
        let target = (m.n_faces() as f64 * ratio).round() as usize;
        let inp = dir.join("in.off");
        let out = dir.join("out.off");
        write_mesh(&inp, &m, &Default::default()).unwrap();
        let o = Command::new(&peer)
            .arg("decimate")
            .arg(&inp)
            .arg(target.to_string())
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let om = read_mesh(&out).unwrap().mesh;
        let t = Topology::new(&om);
        assert!(
            t.is_closed_manifold(),
            "{name}: OpenMesh result not closed manifold"
        );
        let topo = Topology::new(&m);
        let seq = simplify::build(&Input::new(&m, &topo), &Params::default(), None).unwrap();
        let ours = seq.extract(seq.steps_for_faces(target)).mesh;
        assert_eq!(ours.n_faces(), om.n_faces(), "{name}: face counts differ");
        let (d_ours, max_ours) = surface_distance(&m, &ours, 50_000);
        let (d_om, max_om) = surface_distance(&m, &om, 50_000);
        println!(
            "{name} → {} faces: mean distance ours {d_ours:.5} / OpenMesh {d_om:.5} (ratio {:.2}); max {max_ours:.4} / {max_om:.4}",
            ours.n_faces(),
            d_ours / d_om
        );
        assert!(
            d_ours <= 1.05 * d_om,
            "{name}: ours {d_ours} vs OpenMesh {d_om}"
        );
    }
}
