//! `slicekit skeleton --regions`: the skeleton-to-surface map written on the
//! input mesh, checked against the JSON of the same run — on a closed mesh and
//! on an open one that the skeleton takes on a filled copy.

mod common;

use slicekit_core::io::{read_mesh, write_mesh, Loaded};
use std::path::Path;
use std::process::Command;

fn slicekit() -> Command {
    Command::new(env!("CARGO_BIN_EXE_slicekit"))
}

/// Runs `slicekit skeleton MESH -o J --regions R [extra]`; returns the JSON and the regions mesh.
fn skeleton_with_regions(mesh: &Path, dir: &Path, extra: &[&str]) -> (serde_json::Value, Loaded) {
    let (json, ply) = (dir.join("s.json"), dir.join("regions.ply"));
    let o = slicekit()
        .arg("skeleton")
        .arg(mesh)
        .arg("-o")
        .arg(&json)
        .arg("--regions")
        .arg(&ply)
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    (s, read_mesh(&ply).unwrap())
}

/// The regions mesh is the input (same vertices and faces); `skeleton_node` is
/// the JSON's vertex → node map, `skeleton_branch` each node's branch (-1 at a
/// junction), the colour one per branch and grey at the junctions; every
/// branch that has a node of its own has a region.
fn check_regions(input: &Path, s: &serde_json::Value, r: &Loaded) {
    let m = read_mesh(input).unwrap().mesh;
    assert_eq!(r.mesh.positions, m.positions);
    assert_eq!(r.mesh.triangles, m.triangles);
    let prop = |name: &str| -> Vec<i64> {
        r.attributes
            .vertex_property(name)
            .unwrap_or_else(|| panic!("no {name}"))
            .values
            .iter()
            .map(|&x| x as i64)
            .collect()
    };
    let v2n: Vec<i64> = s["vertex_to_node"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_i64().unwrap())
        .collect();
    assert_eq!(prop("skeleton_node"), v2n);
    let n_nodes = s["nodes"].as_array().unwrap().len();
    let mut deg = vec![0; n_nodes];
    for e in s["edges"].as_array().unwrap() {
        deg[e[0].as_u64().unwrap() as usize] += 1;
        deg[e[1].as_u64().unwrap() as usize] += 1;
    }
    let branches = s["branches"].as_array().unwrap();
    let mut node_branch = vec![-1i64; n_nodes];
    for (i, b) in branches.iter().enumerate() {
        for x in b.as_array().unwrap() {
            let x = x.as_u64().unwrap() as usize;
            if deg[x] <= 2 {
                node_branch[x] = i as i64;
            }
        }
    }
    let branch = prop("skeleton_branch");
    let want: Vec<i64> = v2n.iter().map(|&n| node_branch[n as usize]).collect();
    assert_eq!(branch, want);
    let owning: std::collections::BTreeSet<i64> =
        node_branch.iter().copied().filter(|&b| b >= 0).collect();
    let shown: std::collections::BTreeSet<i64> =
        branch.iter().copied().filter(|&b| b >= 0).collect();
    assert_eq!(
        shown, owning,
        "every branch with a node of its own has a region"
    );
    let (red, green, blue) = (prop("red"), prop("green"), prop("blue"));
    let mut colour: std::collections::BTreeMap<i64, std::collections::BTreeSet<(i64, i64, i64)>> =
        Default::default();
    for v in 0..branch.len() {
        colour
            .entry(branch[v])
            .or_default()
            .insert((red[v], green[v], blue[v]));
    }
    assert!(
        colour.values().all(|c| c.len() == 1),
        "one colour per branch"
    );
    if let Some(grey) = colour.get(&-1) {
        assert_eq!(
            grey.iter().next(),
            Some(&(128, 128, 128)),
            "junction regions grey"
        );
    }
    let distinct: std::collections::BTreeSet<_> = colour.values().flatten().collect();
    assert!(
        distinct.len() * 10 >= colour.len() * 8,
        "colours mostly distinct: {} for {} branches",
        distinct.len(),
        colour.len()
    );
}

#[test]
fn regions_of_a_closed_mesh_match_the_json() {
    let dir = common::temp_dir("cli-skeleton-closed");
    let mesh = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/triceratops.off");
    let (s, r) = skeleton_with_regions(&mesh, &dir, &[]);
    check_regions(&mesh, &s, &r);
    assert!(s["branches"].as_array().unwrap().len() > 5);
}

#[test]
fn regions_of_an_open_mesh_are_written_on_the_input() {
    let dir = common::temp_dir("cli-skeleton-open");
    let mut m = read_mesh(&Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/triceratops.off"))
        .unwrap()
        .mesh;
    m.triangles.remove(100);
    let input = dir.join("open.ply");
    write_mesh(&input, &m, &Default::default()).unwrap();
    let (s, r) = skeleton_with_regions(&input, &dir, &["--fill-holes", "8"]);
    check_regions(&input, &s, &r);
}

#[test]
fn a_regions_file_of_an_unknown_format_is_refused_before_any_work() {
    let dir = common::temp_dir("cli-skeleton-format");
    let out = dir.join("regions.xyz");
    let mesh = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/triceratops.off");
    let o = slicekit()
        .arg("skeleton")
        .arg(&mesh)
        .arg("--regions")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("xyz"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!out.exists());
}

/// `--obj`: every node a `v`, every edge its own two-vertex `l` (MeshLab reads
/// only the first two vertices of a longer one), grouped per branch in the
/// branch's order — the JSON's edges exactly.
#[test]
fn the_obj_has_every_edge_as_a_two_vertex_line_grouped_by_branch() {
    let dir = common::temp_dir("cli-skeleton-obj");
    let mesh = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/triceratops.off");
    let (json, obj) = (dir.join("s.json"), dir.join("s.obj"));
    let o = slicekit()
        .arg("skeleton")
        .arg(&mesh)
        .arg("-o")
        .arg(&json)
        .arg("--obj")
        .arg(&obj)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let ids = |v: &serde_json::Value| -> Vec<u64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_u64().unwrap())
            .collect()
    };
    let key = |a: u64, b: u64| (a.min(b), a.max(b));
    let text = std::fs::read_to_string(&obj).unwrap();
    let mut groups: Vec<(String, Vec<(u64, u64)>)> = Vec::new();
    let mut n_v = 0;
    for line in text.lines() {
        let mut w = line.split_whitespace();
        match w.next() {
            Some("v") => n_v += 1,
            Some("g") => groups.push((w.next().unwrap().to_string(), Vec::new())),
            Some("l") => {
                let l: Vec<u64> = w.map(|x| x.parse().unwrap()).collect();
                assert_eq!(l.len(), 2, "{line}");
                groups.last_mut().unwrap().1.push((l[0] - 1, l[1] - 1));
            }
            _ => {}
        }
    }
    assert_eq!(n_v, s["nodes"].as_array().unwrap().len());
    let branches = s["branches"].as_array().unwrap();
    assert!(branches.len() > 5);
    for (k, b) in branches.iter().enumerate() {
        let b = ids(b);
        let want: Vec<_> = b.windows(2).map(|w| (w[0], w[1])).collect();
        assert_eq!(groups[k].0, format!("branch{:02}", k + 1));
        assert_eq!(groups[k].1, want, "branch {k}");
    }
    let mut got: Vec<_> = groups
        .iter()
        .flat_map(|g| &g.1)
        .map(|&(a, b)| key(a, b))
        .collect();
    let mut edges: Vec<_> = s["edges"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| key(e[0].as_u64().unwrap(), e[1].as_u64().unwrap()))
        .collect();
    got.sort_unstable();
    edges.sort_unstable();
    assert_eq!(got, edges);
}

/// `skeleton POSE --transfer REF_MESH REF_JSON` writes the reference's
/// skeleton carried to the pose: the same edges, branches and vertex map in
/// the JSON, the OBJ and the regions; carried to the reference itself it is
/// the reference. A mesh with other faces and a JSON that is no skeleton of
/// the reference are refused with a message naming them, and no file is written.
#[test]
fn a_transferred_skeleton_keeps_the_reference_structure() {
    let dir = common::temp_dir("skeleton-transfer");
    let tri = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/triceratops.off");
    let (reference, _) = skeleton_with_regions(&tri, &dir, &[]);
    let ref_json = dir.join("ref.json");
    std::fs::rename(dir.join("s.json"), &ref_json).unwrap();
    // The pose: the triceratops bent about z (an angle growing along x).
    let mut m = read_mesh(&tri).unwrap().mesh;
    let (lo, hi) = slicekit_core::mesh::geometry::bounds(&m.positions);
    for p in &mut m.positions {
        let a = 0.6 * (p.x - lo.x) / (hi.x - lo.x);
        let r = p.y + 20.0;
        (p.x, p.y) = (lo.x + r * a.sin(), r * a.cos() - 20.0);
    }
    let pose = dir.join("pose.ply");
    write_mesh(&pose, &m, &Default::default()).unwrap();
    let (refm, refj) = (tri.to_str().unwrap(), ref_json.to_str().unwrap());
    let (s, r) = skeleton_with_regions(&pose, &dir, &["--transfer", refm, refj]);
    check_regions(&pose, &s, &r);
    for key in ["edges", "branches", "vertex_to_node"] {
        assert_eq!(s[key], reference[key], "{key}");
    }
    let (moved, same) = (
        s["nodes"].as_array().unwrap(),
        reference["nodes"].as_array().unwrap(),
    );
    assert!(moved.iter().zip(same).any(|(a, b)| a["p"] != b["p"]));
    let (back, _) = skeleton_with_regions(&tri, &dir, &["--transfer", refm, refj]);
    for (a, b) in back["nodes"].as_array().unwrap().iter().zip(same) {
        for c in 0..3 {
            let (x, y) = (a["p"][c].as_f64().unwrap(), b["p"][c].as_f64().unwrap());
            assert!((x - y).abs() <= 1e-9, "carried to itself: {x} vs {y}");
        }
    }
    // Refusals: a mesh with other faces, a JSON that is no skeleton.
    let other = dir.join("sphere.off");
    let sphere = slicekit_core::mesh::shapes::icosphere(1.0, 3);
    write_mesh(&other, &sphere, &Default::default()).unwrap();
    let out = dir.join("never.json");
    for (mesh, json, want) in [
        (other.as_path(), refj, "two poses of one mesh"),
        (pose.as_path(), tri.to_str().unwrap(), "not a skeleton JSON"),
    ] {
        let o = slicekit()
            .args([
                "skeleton",
                mesh.to_str().unwrap(),
                "--transfer",
                refm,
                json,
                "-o",
            ])
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(want), "{err}");
        assert!(!out.exists());
    }
    let o = slicekit()
        .args([
            "skeleton",
            refm,
            "--transfer",
            refm,
            refj,
            "--parts",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(!o.status.success(), "--transfer with --parts is refused");
}
