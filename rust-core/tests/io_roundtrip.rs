//! Write → read round trips of every format: positions bit-exact for binary
//! encodings and for ASCII (shortest round-trip printing), properties kept.

mod common;

use slicekit_core::io::{
    encode, load_bytes, read_mesh, Attributes, Format, PlyEncoding, Property, ScalarType,
};
use slicekit_core::mesh::{shapes, Mesh, Vec3};

fn formats() -> Vec<Format> {
    vec![
        Format::Obj,
        Format::Off,
        Format::Ply(PlyEncoding::Ascii),
        Format::Ply(PlyEncoding::BinaryLittleEndian),
        Format::Ply(PlyEncoding::BinaryBigEndian),
        Format::Stl { binary: true },
        Format::Stl { binary: false },
    ]
}

/// Round-trip `mesh` through `format`; STL is a soup, so compare as welded.
fn roundtrip(mesh: &Mesh, attrs: &Attributes, format: Format) -> (Mesh, Attributes) {
    let bytes = encode(mesh, attrs, format).unwrap();
    let l = load_bytes(&bytes, format).unwrap_or_else(|e| panic!("{format:?}: {e}"));
    (l.mesh, l.attributes)
}

fn f32_exact(m: &Mesh) -> Mesh {
    let mut m = m.clone();
    for p in &mut m.positions {
        *p = Vec3::new(p.x as f32 as f64, p.y as f32 as f64, p.z as f32 as f64);
    }
    m
}

#[test]
fn every_format_roundtrips_positions_bit_exactly() {
    // Irrational coordinates: exercises the shortest-round-trip text printing.
    let base = shapes::icosphere(1.0 / 3.0, 2);
    for format in formats() {
        let is_stl = matches!(format, Format::Stl { .. });
        let m = if is_stl {
            f32_exact(&base)
        } else {
            base.clone()
        };
        let (back, _) = roundtrip(&m, &Attributes::default(), format);
        assert_eq!(back.n_faces(), m.n_faces(), "{format:?}");
        if is_stl {
            // Welding renumbers vertices in first-use order: compare corner positions.
            for f in 0..m.n_faces() {
                assert_eq!(back.corners(f), m.corners(f), "{format:?} face {f}");
            }
        } else {
            assert_eq!(back.triangles, m.triangles, "{format:?}");
            for (a, b) in back.positions.iter().zip(&m.positions) {
                assert_eq!(
                    a.to_array().map(f64::to_bits),
                    b.to_array().map(f64::to_bits),
                    "{format:?}"
                );
            }
        }
    }
}

#[test]
fn ply_keeps_vertex_and_face_properties_of_every_type() {
    let m = shapes::torus(2.0, 0.5, 12, 8);
    let nv = m.n_vertices();
    let nf = m.n_faces();
    let attrs = Attributes {
        vertex: vec![
            Property::new(
                "msp",
                ScalarType::F64,
                (0..nv).map(|i| (i as f64).sqrt() / 7.0).collect(),
            ),
            Property::new(
                "quality",
                ScalarType::F32,
                (0..nv).map(|i| (i as f32 * 0.25) as f64).collect(),
            ),
            Property::new(
                "red",
                ScalarType::U8,
                (0..nv).map(|i| (i % 256) as f64).collect(),
            ),
            Property::new(
                "orig_id",
                ScalarType::I32,
                (0..nv).map(|i| i as f64 - 5.0).collect(),
            ),
            Property::new(
                "s16",
                ScalarType::I16,
                (0..nv).map(|i| -(i as f64)).collect(),
            ),
        ],
        face: vec![
            Property::new(
                "segment",
                ScalarType::I32,
                (0..nf).map(|f| (f % 7) as f64).collect(),
            ),
            Property::new("u16", ScalarType::U16, (0..nf).map(|f| f as f64).collect()),
            Property::new(
                "w",
                ScalarType::U32,
                (0..nf).map(|f| 3.0 * f as f64).collect(),
            ),
            Property::new(
                "c",
                ScalarType::I8,
                (0..nf).map(|f| (f % 100) as f64 - 50.0).collect(),
            ),
        ],
    };
    for enc in [
        PlyEncoding::Ascii,
        PlyEncoding::BinaryLittleEndian,
        PlyEncoding::BinaryBigEndian,
    ] {
        let (back, battrs) = roundtrip(&m, &attrs, Format::Ply(enc));
        assert_eq!(back, m, "{enc:?}");
        assert_eq!(battrs, attrs, "{enc:?}");
    }
}

#[test]
fn quads_and_ngons_are_triangulated_with_face_origin() {
    let obj = b"v 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\nv 3 0 0\nv 3 1 0\n\
f 1 2 3 4 5 6\nf 2/1/1 7/1/1 8/1/1 3/1/1\n";
    let l = load_bytes(obj, Format::Obj).unwrap();
    assert_eq!(l.report.polygons_triangulated, 2);
    assert_eq!(l.mesh.n_faces(), 4 + 2);
    assert_eq!(l.mesh.face_origin, vec![0, 0, 0, 0, 1, 1]);
    let area: f64 = slicekit_core::mesh::geometry::face_areas(&l.mesh)
        .iter()
        .sum();
    assert!((area - 4.0).abs() < 1e-12);
}

#[test]
fn off_with_polygons_colors_comments_and_inline_counts() {
    let off =
        b"OFF 4 2 0 # comment\n0 0 0\n1 0 0\n1 1 0\n\n0 1 0 # fourth\n3 0 1 2 255 0 0\n3 0 2 3\n";
    let l = load_bytes(off, Format::Off).unwrap();
    assert_eq!(l.mesh.n_faces(), 2);
    assert_eq!(l.mesh.positions[3], Vec3::new(0.0, 1.0, 0.0));
}

#[test]
fn zero_area_faces_are_dropped_and_counted() {
    let off = b"OFF\n4 2 0\n0 0 0\n1 0 0\n2 0 0\n0 1 0\n3 0 1 2\n3 0 1 3\n";
    let l = load_bytes(off, Format::Off).unwrap();
    assert_eq!(l.report.zero_area_faces_dropped, 1);
    assert_eq!(l.mesh.n_faces(), 1);
    assert_eq!(l.mesh.face_origin, vec![1]);
}

#[test]
fn real_meshes_roundtrip_through_every_format() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    for file in [
        "models/cow_6k_libigl.off.gz",
        "models/horse_97k_cyberware.ply.gz",
        "poses/sumner_lion/lion-02.obj.gz",
    ] {
        let l = read_mesh(&dir.join(file)).unwrap();
        for format in formats() {
            if matches!(format, Format::Stl { .. }) {
                continue; // f32 soup: covered above
            }
            let (back, attrs) = roundtrip(&l.mesh, &l.attributes, format);
            assert_eq!(back.triangles, l.mesh.triangles, "{file} {format:?}");
            assert_eq!(back.positions, l.mesh.positions, "{file} {format:?}");
            if matches!(format, Format::Ply(_)) {
                assert_eq!(attrs, l.attributes, "{file} {format:?}");
            }
        }
    }
    // The horse PLY carries normals as vertex properties.
    let l = read_mesh(&dir.join("models/horse_97k_cyberware.ply.gz")).unwrap();
    assert!(l.attributes.vertex_property("nx").is_some());
}
