//! Malformed input through the real binary: each case exits 1 with one
//! specific `error: …` line and leaves no output file behind.

mod common;

use std::path::Path;
use std::process::Command;

fn slicekit() -> Command {
    Command::new(env!("CARGO_BIN_EXE_slicekit"))
}

/// Asserts a run exited 0, showing its stderr when not; returns its stdout.
fn succeeded(o: &std::process::Output) -> &[u8] {
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    &o.stdout
}

/// Runs `slicekit CMD INPUT -o OUT`.
fn run_to(cmd: &str, input: &Path, out: &Path) -> std::process::Output {
    slicekit()
        .arg(cmd)
        .arg(input)
        .arg("-o")
        .arg(out)
        .output()
        .unwrap()
}

fn ply_header(format: &str, nv: u64, nf: u64) -> Vec<u8> {
    format!(
        "ply\nformat {format} 1.0\nelement vertex {nv}\nproperty float x\nproperty float y\nproperty float z\n\
element face {nf}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    .into_bytes()
}

fn binary_tetra_ply() -> Vec<u8> {
    let mut b = ply_header("binary_little_endian", 4, 4);
    for p in [[0f32, 0., 0.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.]] {
        for c in p {
            b.extend_from_slice(&c.to_le_bytes());
        }
    }
    for t in [[0i32, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]] {
        b.push(3);
        for i in t {
            b.extend_from_slice(&i.to_le_bytes());
        }
    }
    b
}

const TETRA_OFF: &str =
    "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";

/// Two tetrahedra sharing vertex 0 (a bow tie): one non-manifold vertex.
const BOW_TIE_OFF: &str = "OFF\n7 8 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n-1 0 0\n0 -1 0\n0 0 -1\n\
     3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n3 0 4 5\n3 0 6 4\n3 0 5 6\n3 4 6 5\n";

/// (file name, contents, extra args, expected message fragment)
fn cases() -> Vec<(&'static str, Vec<u8>, Vec<&'static str>, &'static str)> {
    let tetra = binary_tetra_ply();
    let mut truncated = tetra.clone();
    truncated.truncate(tetra.len() - 7);
    let mut huge = ply_header("binary_little_endian", 4_000_000_000, 1);
    huge.extend_from_slice(&[0u8; 64]);
    let mut garbage = Vec::new();
    let mut x: u32 = 12345;
    for _ in 0..777 {
        x = x.wrapping_mul(1_103_515_245).wrapping_add(12345);
        garbage.push((x >> 16) as u8);
    }
    let mut bad_gz = vec![0x1f, 0x8b, 8, 0, 0, 0, 0, 0];
    bad_gz.extend_from_slice(b"not really deflate data");
    let mut ascii_bad = ply_header("ascii", 4, 1);
    ascii_bad.extend_from_slice(b"0 0 0\n1 0 0\n0 1 x\n0 0 1\n3 0 1 2\n");
    let mut ply_oob = ply_header("ascii", 3, 1);
    ply_oob.extend_from_slice(b"0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n");
    vec![
        ("empty.off", vec![], vec![], "empty file"),
        ("empty.ply", vec![], vec![], "does not start with 'ply'"),
        ("empty.stl", vec![], vec![], "too short for a binary STL"),
        ("empty.obj", vec![], vec![], "the mesh is empty"),
        ("truncated.ply", truncated, vec![], "truncated"),
        ("huge.ply", huge, vec![], "declares 4000000000 records"),
        ("huge.off", b"OFF\n1000000000000000 1 0\n0 0 0\n".to_vec(), vec![], "declares 1000000000000000 vertices but the file ends after 1"),
        ("counts.off", b"OFF\n10 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n".to_vec(), vec![], "declares 10 vertices but the file ends after"),
        ("faces.off", TETRA_OFF.replace("4 4 0", "4 9 0").into_bytes(), vec![], "declares 9 faces but the file ends after 4"),
        ("oob.off", TETRA_OFF.replace("3 1 2 3", "3 1 2 7").into_bytes(), vec![], "face 3 references vertex 7, but the mesh has only 4 vertices"),
        ("oob.ply", ply_oob, vec![], "references vertex 9"),
        ("negative.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -9\n".to_vec(), vec![], "references vertex -6"),
        ("zero.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n".to_vec(), vec![], "vertex index 0"),
        ("nan.obj", b"v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n".to_vec(), vec![], "vertex 1 has a non-finite coordinate"),
        ("inf.off", TETRA_OFF.replace("0 0 1\n3", "0 0 inf\n3").into_bytes(), vec![], "vertex 3 has a non-finite coordinate"),
        ("far.off", TETRA_OFF.replace("0 0 1\n3", "0 0 1e308\n3").into_bytes(), vec![], "the coordinates reach 1e308"),
        ("speck.off", TETRA_OFF.replace("1 0 0\n", "1e-90 0 0\n").replace("0 1 0\n", "0 1e-90 0\n").replace("0 0 1\n", "0 0 1e-90\n").into_bytes(), vec![], "span 1e-90"),
        ("word.obj", b"v 0 0 zero\n".to_vec(), vec![], "line 1: 'zero' is not a number"),
        ("notnum.ply", ascii_bad, vec![], "'x' is not a number"),
        ("garbage.stl", garbage.clone(), vec![], "binary STL declares"),
        ("garbage.ply", garbage.clone(), vec![], "does not start with 'ply'"),
        ("garbage.off", garbage, vec![], "binary data"),
        ("bad.off.gz", bad_gz, vec![], "gzip"),
        ("noend.ply", b"ply\nformat ascii 1.0\nelement vertex 3\n".to_vec(), vec![], "no 'end_header'"),
        ("noend.stl", b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n".to_vec(), vec![], "endsolid"),
        ("twocorners.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n".to_vec(), vec![], "3 or more corners"),
        ("repeat.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 2\n".to_vec(), vec![], "face 0 uses vertex 1 more than once"),
        ("dup.off", format!("{}3 2 0 1\n", TETRA_OFF.replace("4 4 0", "4 5 0")).into_bytes(), vec![], "1 duplicate face(s): 4 repeats 0"),
        ("flat.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n".to_vec(), vec![], "every face has zero area"),
        ("nofaces.off", b"OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n".to_vec(), vec![], "the mesh is empty (3 vertices, 0 faces)"),
        ("bowtie.obj", b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv -1 0 0\nv -1 -1 0\nf 1 2 3\nf 1 4 5\n".to_vec(), vec!["--strict"], "non-manifold vertex/vertices (0)"),
        ("open.off", TETRA_OFF.replace("4 4 0", "4 3 0").into_bytes(), vec!["--strict"], "the mesh is open: 3 boundary edge(s)"),
        ("mesh.xyz", TETRA_OFF.as_bytes().to_vec(), vec![], "unknown mesh format"),
    ]
}

fn leftovers(dir: &Path, input: &str) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != input)
        .collect()
}

#[test]
fn malformed_files_exit_1_with_a_specific_message_and_no_output() {
    let cases = cases();
    assert!(cases.len() >= 15);
    for (name, bytes, extra, expect) in cases {
        let dir = common::temp_dir(&format!("bad-{name}"));
        let input = dir.join(name);
        std::fs::write(&input, &bytes).unwrap();
        for out in ["out.ply", "out.obj"] {
            let o = slicekit()
                .arg("convert")
                .arg(&input)
                .arg("-o")
                .arg(dir.join(out))
                .args(&extra)
                .output()
                .unwrap();
            let stderr = String::from_utf8_lossy(&o.stderr);
            assert_eq!(
                o.status.code(),
                Some(1),
                "{name}: exit code; stderr: {stderr}"
            );
            assert!(stderr.starts_with("error: "), "{name}: {stderr}");
            assert_eq!(
                stderr.trim_end().lines().count(),
                1,
                "{name}: one line: {stderr}"
            );
            assert!(
                stderr.contains(expect),
                "{name}: expected '{expect}' in: {stderr}"
            );
            assert!(o.stdout.is_empty(), "{name}: nothing on stdout");
            assert!(
                leftovers(&dir, name).is_empty(),
                "{name}: left {:?}",
                leftovers(&dir, name)
            );
        }
        let o = slicekit()
            .arg("info")
            .arg(&input)
            .args(&extra)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{name}: info exit code");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
fn missing_file_directory_and_unwritable_output() {
    let dir = common::temp_dir("misc");
    let o = slicekit()
        .args(["info"])
        .arg(dir.join("nope.off"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nope.off"));
    let d = dir.join("adir.off");
    std::fs::create_dir(&d).unwrap();
    let o = slicekit().arg("info").arg(&d).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is a directory"));
    let good = dir.join("t.off");
    std::fs::write(&good, TETRA_OFF).unwrap();
    let o = run_to("convert", &good, &dir.join("missing/sub/out.ply"));
    assert_eq!(o.status.code(), Some(1));
    let o = run_to("convert", &good, &dir.join("out.txt"));
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown mesh format"));
}

#[test]
fn value_outputs_name_the_formats_that_keep_the_values() {
    let dir = common::temp_dir("value_outputs");
    let good = dir.join("t.off");
    std::fs::write(&good, TETRA_OFF).unwrap();
    for (cmd, table) in [("msp", "csv"), ("sdf", "csv"), ("segment", "seg")] {
        // An unknown extension fails before any work, naming the table too.
        let o = run_to(cmd, &good, &dir.join("out.xyz"));
        assert_eq!(o.status.code(), Some(1));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(&format!("unknown output format (use .{table}")),
            "{err}"
        );
        assert!(!dir.join("out.xyz").exists());
        // A mesh format without vertex properties works, with a note.
        let o = run_to(cmd, &good, &dir.join(format!("{cmd}.obj")));
        succeeded(&o);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("geometry only"), "{err}");
        // PLY and the table keep the values: no note (any case).
        for ext in ["ply", table, &table.to_uppercase()] {
            let o = run_to(cmd, &good, &dir.join(format!("{cmd}.{ext}")));
            succeeded(&o);
            assert!(!String::from_utf8_lossy(&o.stderr).contains("geometry only"));
        }
    }
}

#[test]
fn ply_outputs_carry_the_values_as_a_finite_quality() {
    // One triangle: every SDF ray misses (NaN), and quality says 0 there.
    let dir = common::temp_dir("quality");
    let tri = dir.join("tri.off");
    std::fs::write(&tri, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").unwrap();
    let out = dir.join("sdf.ply");
    succeeded(&run_to("sdf", &tri, &out));
    let l = slicekit_core::io::read_mesh(&out).unwrap();
    let sdf = &l.attributes.vertex_property("sdf").unwrap().values;
    let q = &l.attributes.vertex_property("quality").unwrap().values;
    assert!(sdf.iter().all(|v| v.is_nan()), "{sdf:?}");
    assert_eq!(q, &vec![0.0; 3]);
    // Where the values are finite, quality is them (as f32).
    let good = dir.join("t.off");
    std::fs::write(&good, TETRA_OFF).unwrap();
    let out = dir.join("msp.ply");
    succeeded(&run_to("msp", &good, &out));
    let l = slicekit_core::io::read_mesh(&out).unwrap();
    let msp = &l.attributes.vertex_property("msp").unwrap().values;
    let q = &l.attributes.vertex_property("quality").unwrap().values;
    assert!(msp
        .iter()
        .zip(q)
        .all(|(m, q)| (*m as f32) as f64 == *q && *m > 0.0));
}

/// A name ending in `.gz` is written gzip-compressed, mesh or table, and
/// read back (by the magic bytes) to the same content.
#[test]
fn gz_names_are_written_compressed_and_read_back() {
    let dir = common::temp_dir("gz_outputs");
    let mesh = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/triceratops.off");
    let gunzip = |p: &Path| {
        let raw = std::fs::read(p).unwrap();
        assert!(
            raw.starts_with(&[0x1f, 0x8b]),
            "{} is not gzip",
            p.display()
        );
        slicekit_core::io::read_file_bytes(p).unwrap()
    };
    let plain_and_gz = |cmd: &str, name: &str| {
        let (plain, gz) = (dir.join(name), dir.join(format!("{name}.GZ")));
        succeeded(&run_to(cmd, &mesh, &plain));
        succeeded(&run_to(cmd, &mesh, &gz));
        assert_eq!(gunzip(&gz), std::fs::read(&plain).unwrap(), "{cmd} {name}");
    };
    plain_and_gz("convert", "t.off");
    plain_and_gz("msp", "m.csv");
    plain_and_gz("segment", "s.seg");
    // The compressed mesh reads back as the mesh; the compressed labels
    // judge as the plain ones.
    let back = slicekit_core::io::read_mesh(&dir.join("t.off.GZ")).unwrap();
    let orig = slicekit_core::io::read_mesh(&dir.join("t.off")).unwrap();
    assert_eq!(back.mesh.triangles, orig.mesh.triangles);
    let judge = |pred: &str| {
        let o = slicekit()
            .args(["eval-seg", "--mesh"])
            .arg(&mesh)
            .arg("--pred")
            .arg(dir.join(pred))
            .arg(dir.join("s.seg"))
            .output()
            .unwrap();
        succeeded(&o).to_vec()
    };
    assert_eq!(judge("s.seg.GZ"), judge("s.seg"));
    // The skeleton's JSON and OBJ too.
    let o = slicekit()
        .arg("skeleton")
        .arg(&mesh)
        .arg("-o")
        .arg(dir.join("k.json.gz"))
        .arg("--obj")
        .arg(dir.join("k.obj.gz"))
        .output()
        .unwrap();
    succeeded(&o);
    gunzip(&dir.join("k.json.gz"));
    gunzip(&dir.join("k.obj.gz"));
    obj_has_the_json_edges(&dir.join("k.obj.gz"), &dir.join("k.json.gz"));
}

/// The skeleton OBJ has an `l` per edge of the skeleton JSON (either may be
/// gzipped).
fn obj_has_the_json_edges(obj: &Path, json: &Path) {
    let read = |p: &Path| slicekit_core::io::read_file_bytes(p).unwrap();
    let s: serde_json::Value = serde_json::from_slice(&read(json)).unwrap();
    let obj = String::from_utf8(read(obj)).unwrap();
    let lines = obj.lines().filter(|l| l.starts_with("l ")).count();
    assert_eq!(lines, s["edges"].as_array().unwrap().len());
}

#[test]
fn skeleton_text_outputs_refuse_mesh_names() {
    let dir = common::temp_dir("skeleton_outputs");
    let good = dir.join("t.off");
    std::fs::write(&good, TETRA_OFF).unwrap();
    // JSON named as a mesh, OBJ text named as another format.
    for (flag, name, says) in [
        ("-o", "s.obj", "name it .json"),
        ("--obj", "s.ply", "name it .obj"),
        ("--obj", "s.ply.gz", "name it .obj"),
        ("--regions", "r.xyz", "unknown output format"),
    ] {
        let o = slicekit()
            .arg("skeleton")
            .arg(&good)
            .arg(flag)
            .arg(dir.join(name))
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{flag} {name}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(says), "{flag} {name}: {err}");
        assert!(!dir.join(name).exists());
    }
    // Any other name for the JSON, .obj in any case, and a mesh for the
    // regions (a note when it cannot keep the properties).
    let o = slicekit()
        .arg("skeleton")
        .arg(&good)
        .args(["-o"])
        .arg(dir.join("s.txt"))
        .arg("--obj")
        .arg(dir.join("s.OBJ"))
        .arg("--regions")
        .arg(dir.join("r.off"))
        .output()
        .unwrap();
    succeeded(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("geometry only"));
    let json = std::fs::read_to_string(dir.join("s.txt")).unwrap();
    assert!(json.trim_start().starts_with('{'));
}

#[test]
fn usage_errors_exit_2_and_good_input_exits_0() {
    assert_eq!(
        slicekit().arg("frobnicate").output().unwrap().status.code(),
        Some(2)
    );
    assert_eq!(
        slicekit().arg("info").output().unwrap().status.code(),
        Some(2)
    );
    let dir = common::temp_dir("ok");
    let good = dir.join("t.ply");
    std::fs::write(&good, binary_tetra_ply()).unwrap();
    let o = slicekit().arg("info").arg(&good).output().unwrap();
    assert_eq!(o.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["vertices"], 4);
    assert_eq!(v["faces"], 4);
    assert_eq!(v["genus"], 0);
    assert_eq!(v["components"], 1);
    let o = slicekit()
        .arg("convert")
        .arg(&good)
        .arg("-o")
        .arg(dir.join("t.stl"))
        .arg("--strict")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    assert!(dir.join("t.stl").exists());
    // `convert --orient`: a tetrahedron with one face flipped comes out
    // consistent (3 inconsistent edges before, none after).
    let flipped = dir.join("flipped.off");
    std::fs::write(&flipped, TETRA_OFF.replace("3 0 1 3", "3 0 3 1")).unwrap();
    let info = |p: &Path| {
        let o = slicekit().arg("info").arg(p).output().unwrap();
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let inconsistent = |p: &Path| info(p)["inconsistently_oriented_edges"].as_u64().unwrap();
    // `slicekit <command> <input> <flags> -o <output>` succeeds; its stderr.
    let repair = |command: &str, input: &Path, flags: &[&str], output: &Path| {
        let o = slicekit()
            .arg(command)
            .arg(input)
            .args(flags)
            .arg("-o")
            .arg(output)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(0), "{command} {flags:?}: {stderr}");
        stderr
    };
    assert_eq!(inconsistent(&flipped), 3);
    let fixed = dir.join("fixed.off");
    assert!(repair("convert", &flipped, &["--orient"], &fixed).contains("1 face(s) turned"));
    assert_eq!(inconsistent(&fixed), 0);
    // `convert --split-non-manifold`: two tetrahedra sharing a vertex
    // (a bow tie) get a copy of it; `--strict` then passes.
    let bow = dir.join("bow.off");
    std::fs::write(&bow, BOW_TIE_OFF).unwrap();
    assert_eq!(info(&bow)["non_manifold_vertices"], 1);
    let split = dir.join("split.off");
    let stderr = repair(
        "convert",
        &bow,
        &["--split-non-manifold", "--strict"],
        &split,
    );
    assert!(stderr.contains("1 vertex copies appended"), "{stderr}");
    let v = info(&split);
    assert_eq!(
        (v["non_manifold_vertices"].as_u64(), v["vertices"].as_u64()),
        (Some(0), Some(8))
    );
    assert_eq!(v["components"], 2);
    // `convert --fill-holes 3`: a tetrahedron without one face is closed again.
    let open = dir.join("open.off");
    std::fs::write(
        &open,
        TETRA_OFF.replace("4 4 0", "4 3 0").replace("3 1 2 3\n", ""),
    )
    .unwrap();
    assert_eq!(info(&open)["boundary_edges"], 3);
    assert_eq!(info(&open)["boundary_loops"], serde_json::json!([3]));
    // The missing face is 37 % of the surface: over the default patch
    // limit (a quarter), so the hole stays open and --strict fails; with no
    // limit it is closed.
    let closed = dir.join("closed.off");
    // `convert <open> <flags> -o closed.off` fails (exit 1) with `message`
    // and writes nothing.
    let convert_fails = |flags: &[&str], message: &str| {
        let o = slicekit()
            .arg("convert")
            .arg(&open)
            .args(flags)
            .arg("-o")
            .arg(&closed)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(
            o.status.code() == Some(1) && stderr.contains(message),
            "{flags:?}: {stderr}"
        );
        assert!(!closed.exists());
    };
    convert_fails(
        &["--fill-holes", "3", "--strict"],
        "not filled: the patches would be 37 % of the surface",
    );
    convert_fails(
        &["--fill-holes", "3", "--max-patch-area=-1"],
        "--max-patch-area must be a fraction",
    );
    // Two triangles sharing a corner: their rims are not separate loops.
    let bow = dir.join("bow.off");
    std::fs::write(
        &bow,
        "OFF\n5 2 0\n0 0 0\n1 0 0\n0 1 0\n-1 0 0\n0 -1 0\n3 0 1 2\n3 0 3 4\n",
    )
    .unwrap();
    let stderr = repair(
        "convert",
        &bow,
        &["--fill-holes", "3"],
        &dir.join("bow_out.off"),
    );
    assert!(
        stderr.contains("not filled: the boundary is not a set of separate loops"),
        "{stderr}"
    );
    repair(
        "convert",
        &open,
        &["--fill-holes", "3", "--max-patch-area", "1", "--strict"],
        &closed,
    );
    let v = info(&closed);
    assert_eq!(
        (v["boundary_edges"].as_u64(), v["genus"].as_i64()),
        (Some(0), Some(0))
    );
    assert_eq!(v["inconsistently_oriented_edges"], 0);
    // `convert --weld`: the tetrahedron as a triangle soup (every face its
    // own corners) welds back into a closed one.
    let soup = dir.join("soup.off");
    std::fs::write(
        &soup,
        "OFF\n12 4 0\n0 0 0\n0 1 0\n1 0 0\n0 0 0\n1 0 0\n0 0 1\n0 0 0\n0 0 1\n0 1 0\n\
         1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 3 4 5\n3 6 7 8\n3 9 10 11\n",
    )
    .unwrap();
    assert_eq!(info(&soup)["boundary_edges"], 12);
    assert_eq!(info(&soup)["open_seam_vertices"], 8);
    let welded = dir.join("welded.off");
    let stderr = repair("convert", &soup, &["--weld", "--strict"], &welded);
    assert!(stderr.contains("welded: 8 vertices merged"), "{stderr}");
    assert_eq!(info(&welded)["vertices"], 4);
    let o = slicekit()
        .args(["convert", "--weld=-1", "-o"])
        .arg(dir.join("never.off"))
        .arg(&soup)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.code() == Some(1) && stderr.contains("finite and ≥ 0"),
        "{stderr}"
    );
    assert!(!dir.join("never.off").exists());
    // `skeleton` refuses a box without its lid, naming `--fill-holes`; with
    // it, the skeleton of the closed copy (a fan around an appended centre)
    // maps the input's eight vertices.
    let open = dir.join("box.off");
    std::fs::write(
        &open,
        "OFF\n8 10 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n\
         3 0 2 1\n3 0 3 2\n3 0 1 5\n3 0 5 4\n3 1 2 6\n3 1 6 5\n3 2 3 7\n3 2 7 6\n3 3 0 4\n3 3 4 7\n",
    )
    .unwrap();
    assert_eq!(info(&open)["boundary_loops"], serde_json::json!([4]));
    let o = slicekit()
        .args(["skeleton", "--json"])
        .arg(&open)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("the mesh is open") && stderr.contains("--fill-holes N"),
        "{stderr}"
    );
    let sk = dir.join("sk.json");
    let stderr = repair("skeleton", &open, &["--fill-holes", "4"], &sk);
    assert!(stderr.contains("filled: 1 hole(s)"), "{stderr}");
    let s: serde_json::Value = serde_json::from_slice(&std::fs::read(&sk).unwrap()).unwrap();
    assert_eq!(s["vertex_to_node"].as_array().unwrap().len(), 8);
    // The lidless box as a soup: its seams are zipped first, and the map
    // covers the soup's 30 corners.
    let text = std::fs::read_to_string(&open).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let (v, f) = (&lines[2..10], &lines[10..20]);
    let mut soup_box = String::from("OFF\n30 10 0\n");
    for t in f {
        for i in t.split_whitespace().skip(1) {
            soup_box.push_str(v[i.parse::<usize>().unwrap()]);
            soup_box.push('\n');
        }
    }
    for k in 0..10 {
        soup_box.push_str(&format!("3 {} {} {}\n", 3 * k, 3 * k + 1, 3 * k + 2));
    }
    let soup_path = dir.join("box_soup.off");
    std::fs::write(&soup_path, soup_box).unwrap();
    let stderr = repair("skeleton", &soup_path, &["--fill-holes", "4"], &sk);
    assert!(
        stderr.contains("welded: 22 vertices on open seams"),
        "{stderr}"
    );
    let t: serde_json::Value = serde_json::from_slice(&std::fs::read(&sk).unwrap()).unwrap();
    let map = t["vertex_to_node"].as_array().unwrap();
    assert_eq!(map.len(), 30);
    // Corners at one place map to one node, as the box's vertices did.
    assert_eq!(
        t["nodes"].as_array().unwrap().len(),
        s["nodes"].as_array().unwrap().len()
    );
    // `simplify` turns the flipped face itself: its output is consistent.
    let simple = dir.join("simple.off");
    repair("simplify", &flipped, &["--faces", "4"], &simple);
    assert_eq!(inconsistent(&simple), 0);
    // A value out of range is refused with the message `refused` (exit 1), a
    // sensible one accepted (exit 0).
    let refuses = |args: &[&str], bad: &str, refused: &str, ok: &str| {
        let run = |v: &str| slicekit().args(args).arg(v).arg(&good).output().unwrap();
        let o = run(bad);
        assert_eq!(o.status.code(), Some(1), "{args:?} {bad}");
        assert!(String::from_utf8_lossy(&o.stderr).contains(refused));
        succeeded(&run(ok));
    };
    // The skeleton benchmark's repetition count (run without the peer).
    refuses(
        &["bench", "skeleton", "--no-peer", "--json", "--reps"],
        "0",
        "--reps must be in 1..=100",
        "2",
    );
    // The dense-node fraction, in (0, 1].
    refuses(
        &["skeleton", "--json", "--node-fraction"],
        "0",
        "node fraction 0 must be in (0, 1]",
        "0.5",
    );
    // One branch per limb replaces the threshold and the tip count: asking
    // for both is a usage error (exit 2), naming the clash.
    for other in [["--salience", "5"], ["--tips", "3"]] {
        let o = slicekit()
            .args(["skeleton", "--json", "--parts"])
            .args(other)
            .arg(&good)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "--parts {other:?}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("cannot be used with"));
    }
    // The skeleton benchmark by parts (without the peer) says so in its JSON.
    let o = slicekit()
        .args(["bench", "skeleton", "--no-peer", "--parts", "--json"])
        .arg(&good)
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(succeeded(&o)).unwrap();
    assert_eq!(v["parts"], true);
    // A segmentation parameter: the error names it, its range and the value.
    refuses(
        &["segment", "--json", "--levels"],
        "0",
        "invalid segmentation parameters: levels must be in 1..=8, got 0",
        "1",
    );
    let o = slicekit().arg("demo").output().unwrap();
    // The demo's hole: the refined patch has no sliver the fan has.
    let d: serde_json::Value = serde_json::from_slice(succeeded(&o)).unwrap();
    let h = &d["hole_filling"]["triceratops"];
    let angle = |k: &str| h[k]["min_angle_deg"].as_f64().unwrap();
    assert!(angle("refined") > 10.0 && angle("fan") < 5.0, "{h}");
    for case in ["triceratops", "sphere"] {
        for k in ["fan", "refined"] {
            let h = &d["hole_filling"][case];
            assert!(Path::new(h[k]["picture"].as_str().unwrap()).exists(), "{h}");
        }
    }
    // The skeleton also as OBJ, an l per edge.
    let path = |k: &str| Path::new(d["skeleton"][k].as_str().unwrap()).to_path_buf();
    obj_has_the_json_edges(&path("obj"), &path("file"));
}

#[test]
fn split_non_manifold_computes_on_a_split_copy_and_answers_for_the_input() {
    // Two tetrahedra sharing vertex 0 (a bow tie): refused with the repair
    // named; with --split-non-manifold every command answers for the 7 input
    // vertices and 8 faces, and msp's rows are those of the mesh that
    // `convert --split-non-manifold` writes (8 vertices, the copy last).
    let dir = common::temp_dir("split");
    let bow = dir.join("bow.off");
    std::fs::write(&bow, BOW_TIE_OFF).unwrap();
    let lines = |p: &Path| std::fs::read_to_string(p).unwrap().lines().count();
    for (command, out, rows) in [
        ("msp", "m.csv", 8),
        ("sdf", "s.csv", 8),
        ("segment", "p.seg", 8),
        ("skeleton", "k.json", 0),
    ] {
        let out = dir.join(out);
        let o = run_to(command, &bow, &out);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{command}: {err}");
        assert!(err.contains("--split-non-manifold"), "{command}: {err}");
        assert!(!out.exists());
        let o = slicekit()
            .arg(command)
            .arg(&bow)
            .arg("--split-non-manifold")
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        succeeded(&o);
        assert!(String::from_utf8_lossy(&o.stderr).contains("1 vertex copies"));
        if command == "skeleton" {
            let v: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
            assert_eq!(v["vertex_to_node"].as_array().unwrap().len(), 7);
        } else {
            assert_eq!(lines(&out), rows, "{command}");
        }
    }
    let split = dir.join("split.off");
    let o = slicekit()
        .args([
            "convert",
            bow.to_str().unwrap(),
            "--split-non-manifold",
            "-o",
        ])
        .arg(&split)
        .output()
        .unwrap();
    succeeded(&o);
    let whole = dir.join("whole.csv");
    succeeded(&run_to("msp", &split, &whole));
    let whole = std::fs::read_to_string(&whole).unwrap();
    let direct = std::fs::read_to_string(dir.join("m.csv")).unwrap();
    assert_eq!(whole.lines().count(), 9);
    assert!(whole.lines().take(8).eq(direct.lines()));
}

#[test]
fn negative_numbers_are_read_as_values_and_refused_by_name() {
    // `--salience -1` is a value, not an unknown flag `-1`: the refusal
    // names the option (or the parameter) and nothing is written.
    let dir = common::temp_dir("negative");
    let good = dir.join("t.ply");
    std::fs::write(&good, binary_tetra_ply()).unwrap();
    let out = dir.join("out.off");
    let cases: [(&[&str], &str); 7] = [
        (&["skeleton", "--salience", "-1", "--json"], "salience -1"),
        (&["skeleton", "--chord", "-2", "--json"], "chord ratio -2"),
        (&["skeleton", "--tips", "-3", "--json"], "'--tips <N>'"),
        (&["msp", "--slices", "-8", "--json"], "'--slices <SLICES>'"),
        (
            &["segment", "--area-fraction", "-0.1", "--json"],
            "area_fraction",
        ),
        (&["simplify", "--ratio", "-0.5", "-o"], "--ratio -0.5"),
        (&["convert", "--weld", "-1", "-o"], "--weld -1"),
    ];
    for (args, says) in cases {
        let mut c = slicekit();
        c.arg(args[0]).arg(&good).args(&args[1..]);
        if args.last() == Some(&"-o") {
            c.arg(&out);
        }
        let o = c.output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            matches!(o.status.code(), Some(1 | 2)),
            "{args:?}: exit {:?}",
            o.status.code()
        );
        assert!(!err.contains("unexpected argument"), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
    // And a view axis may start with a minus too.
    let png = dir.join("t.png");
    let o = slicekit()
        .arg("render")
        .arg(&good)
        .args(["--view", "-y", "-o"])
        .arg(&png)
        .output()
        .unwrap();
    succeeded(&o);
    assert!(png.exists());
}

#[test]
fn render_refuses_other_picture_names_and_names_a_missing_skeleton() {
    let dir = common::temp_dir("render_names");
    let good = dir.join("t.off");
    std::fs::write(&good, TETRA_OFF).unwrap();
    let render = |out: &str, skeleton: Option<&str>| {
        let mut c = slicekit();
        c.arg("render").arg(&good).arg("-o").arg(dir.join(out));
        if let Some(s) = skeleton {
            c.arg("--skeleton").arg(dir.join(s));
        }
        c.output().unwrap()
    };
    let o = render("t.jpg", None);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("name it .png"));
    assert!(!dir.join("t.jpg").exists());
    let o = render("t.png", Some("missing.json"));
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing.json"));
    assert!(!dir.join("t.png").exists());
    succeeded(&render("t.PNG", None));
    assert!(dir.join("t.PNG").exists());
    // The skeleton as `skeleton -o` writes it, gzipped too.
    succeeded(&run_to("skeleton", &good, &dir.join("k.json.gz")));
    succeeded(&render("k.png", Some("k.json.gz")));
}

/// Output to a closed pipe (`slicekit … --json | head -1`) ends the process
/// quietly with exit 0 — not the panic a plain `println!` gives.
#[test]
fn a_closed_stdout_is_a_quiet_exit() {
    use std::process::Stdio;
    let mesh = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/triceratops.off");
    let mut child = slicekit()
        .args(["skeleton", "--json"])
        .arg(&mesh)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Close the reading end before the skeleton (a tenth of a second) is printed.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "exit {:?}: {err}", out.status);
    assert!(!err.contains("panicked"), "{err}");
}
