//! `slicekit simplify` through the real binary: the JSON report, the PLY
//! `orig_id` property, the PM cache, and bad side inputs refused with one
//! clear line and no output file.

mod common;

use slicekit_core::io::read_mesh;
use slicekit_core::mesh::shapes;
use slicekit_core::simplify::Sequence;
use std::process::Command;

fn slicekit() -> Command {
    Command::new(env!("CARGO_BIN_EXE_slicekit"))
}

#[test]
fn region_weighting_through_the_cli() {
    let dir = common::temp_dir("cli-simplify");
    let input = dir.join("sphere.ply");
    let m = shapes::icosphere(1.0, 4);
    slicekit_core::io::write_mesh(&input, &m, &Default::default()).unwrap();
    // Region: the vertices with z > 0.8.
    let region: Vec<String> = (0..m.n_vertices())
        .filter(|&v| m.positions[v].z > 0.8)
        .map(|v| v.to_string())
        .collect();
    std::fs::write(dir.join("r.txt"), region.join("\n")).unwrap();
    let out = dir.join("out.ply");
    let pm = dir.join("seq.skpm");
    let o = slicekit()
        .arg("simplify")
        .arg(&input)
        .args(["--ratio", "0.1", "--omega", "3", "--region"])
        .arg(dir.join("r.txt"))
        .arg("-o")
        .arg(&out)
        .arg("--save-pm")
        .arg(&pm)
        .arg("--json")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let goal = j["region"]["goal"].as_u64().unwrap();
    let kept = j["region_vertices"].as_u64().unwrap();
    assert!(kept.abs_diff(goal) <= 1, "{j}");
    assert_eq!(
        j["faces"].as_u64().unwrap(),
        (m.n_faces() as f64 * 0.1).round() as u64
    );
    let l = read_mesh(&out).unwrap();
    let ids = l
        .attributes
        .vertex_property("orig_id")
        .expect("orig_id property");
    assert_eq!(ids.values.len(), l.mesh.n_vertices());
    for (i, &id) in ids.values.iter().enumerate() {
        let p = m.positions[id as usize];
        assert!(
            p.distance(l.mesh.positions[i]) < 0.5,
            "orig_id {id} far from its vertex"
        );
    }
    let in_region = ids
        .values
        .iter()
        .filter(|&&id| m.positions[id as usize].z > 0.8)
        .count();
    assert_eq!(in_region as u64, kept);
    let seq = Sequence::from_bytes(&std::fs::read(&pm).unwrap()).unwrap();
    assert_eq!(seq.n_vertices(), m.n_vertices());
}

#[test]
fn bad_side_inputs_exit_1_without_output() {
    let dir = common::temp_dir("cli-simplify-bad");
    let input = dir.join("sphere.off");
    let m = shapes::icosphere(1.0, 2);
    slicekit_core::io::write_mesh(&input, &m, &Default::default()).unwrap();
    std::fs::write(dir.join("short.txt"), "1\n2\n").unwrap();
    std::fs::write(dir.join("nan.txt"), vec!["nan"; m.n_vertices()].join("\n")).unwrap();
    std::fs::write(dir.join("oob.txt"), "0\n99999\n").unwrap();
    std::fs::write(dir.join("word.txt"), "0\nseven\n").unwrap();
    std::fs::write(dir.join("ok.txt"), "0\n1\n").unwrap();
    let p = |f: &str| dir.join(f).to_string_lossy().to_string();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["--ratio".into(), "1.5".into()], "--ratio"),
        (vec!["--faces".into(), "0".into()], "--faces"),
        (
            vec![
                "--ratio".into(),
                "0.5".into(),
                "--weights".into(),
                p("short.txt"),
            ],
            "2 weights",
        ),
        (
            vec![
                "--ratio".into(),
                "0.5".into(),
                "--weights".into(),
                p("nan.txt"),
            ],
            "weight of vertex 0",
        ),
        (
            vec![
                "--ratio".into(),
                "0.5".into(),
                "--region".into(),
                p("oob.txt"),
                "--omega".into(),
                "2".into(),
            ],
            "out of range",
        ),
        (
            vec![
                "--ratio".into(),
                "0.5".into(),
                "--region".into(),
                p("word.txt"),
                "--omega".into(),
                "2".into(),
            ],
            "not a number",
        ),
        (
            vec![
                "--ratio".into(),
                "0.5".into(),
                "--region".into(),
                p("ok.txt"),
                "--omega".into(),
                "0.5".into(),
            ],
            "ω",
        ),
        (
            vec![
                "--ratio".into(),
                "0.5".into(),
                "--metric".into(),
                "attr".into(),
            ],
            "needs per-vertex UVs",
        ),
        (
            vec![
                "--ratio".into(),
                "0.5".into(),
                "--refine".into(),
                p("oob.txt"),
            ],
            "out of range",
        ),
        (
            vec![
                "--ratio".into(),
                "0.5".into(),
                "--weights".into(),
                p("missing.txt"),
            ],
            "missing.txt",
        ),
    ];
    for (args, expect) in cases {
        let out = dir.join("out.obj");
        let o = slicekit()
            .arg("simplify")
            .arg(&input)
            .args(&args)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        assert!(
            stderr.contains(expect),
            "{args:?}: expected {expect:?} in {stderr}"
        );
        assert!(!out.exists(), "{args:?} left an output file");
    }
}
