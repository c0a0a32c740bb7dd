//! `slicekit bench msp`: the MSP's peak memory is measured in a fresh process
//! per mesh, so a mesh measured after another gets the same figure as when it
//! comes first. (Measured in the bench's own process, memory freed by the
//! runs before was reused and the second figure read as low as 0 B/face.)

use std::path::Path;
use std::process::Command;

fn peaks(meshes: &[&Path]) -> Vec<f64> {
    let o = Command::new(env!("CARGO_BIN_EXE_slicekit"))
        .args([
            "bench",
            "msp",
            "--msp-only",
            "--no-refine",
            "--reps",
            "1",
            "--json",
        ])
        .args(meshes)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    rows.as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r["msp_peak_bytes_per_face"]
                .as_f64()
                .expect("a peak figure")
        })
        .collect()
}

#[test]
fn the_msp_peak_does_not_depend_on_what_ran_before() {
    let tri = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/triceratops.off");
    let p = peaks(&[&tri, &tri, &tri]);
    assert_eq!(p.len(), 3);
    // The triceratops's 5 660 faces: its results and walk structure are
    // ~0.7 MB, about 120 B/face, on top of page-sized noise.
    for &b in &p {
        assert!(b > 60.0, "{p:?}");
    }
    let (lo, hi) = p
        .iter()
        .fold((f64::MAX, 0.0f64), |(l, h), &b| (l.min(b), h.max(b)));
    assert!(hi <= 1.3 * lo, "{p:?}");
}
