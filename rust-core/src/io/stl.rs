//! STL, ASCII and binary. STL stores a triangle soup in f32; corners are
//! welded by exact position, so a written mesh reads back with the same
//! vertices when its coordinates are f32-representable.

use super::text::{as_str, lines, parse_f64, tokens};
use super::IoError;
use crate::mesh::{Mesh, PolygonSoup, Vec3};
use std::collections::HashMap;
use std::io::Write;

const F: &str = "stl";

pub(crate) fn read(bytes: &[u8]) -> Result<PolygonSoup, IoError> {
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        if 84 + 50 * n == bytes.len() as u64 {
            return read_binary(bytes, n as usize);
        }
    }
    let is_text = bytes.iter().take(512).all(|&b| b.is_ascii() && b != 0);
    if bytes.starts_with(b"solid") && is_text {
        return read_ascii(bytes);
    }
    if bytes.len() < 84 {
        return Err(IoError::parse(
            F,
            "",
            format!(
                "{} bytes: too short for a binary STL header (84 bytes)",
                bytes.len()
            ),
        ));
    }
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
    Err(IoError::parse(
        F,
        "",
        format!(
            "binary STL declares {n} triangles ({} bytes) but the file has {} bytes",
            84 + 50 * n,
            bytes.len()
        ),
    ))
}

struct Welder {
    soup: PolygonSoup,
    map: HashMap<[u64; 3], i64>,
}

impl Welder {
    fn new(cap: usize) -> Self {
        Welder {
            soup: PolygonSoup::new(),
            map: HashMap::with_capacity(cap),
        }
    }
    fn vertex(&mut self, p: Vec3) -> i64 {
        let key = [p.x, p.y, p.z].map(|c| if c == 0.0 { 0 } else { c.to_bits() });
        let next = self.soup.positions.len() as i64;
        *self.map.entry(key).or_insert_with(|| {
            self.soup.positions.push(p);
            next
        })
    }
}

fn read_binary(bytes: &[u8], n: usize) -> Result<PolygonSoup, IoError> {
    let mut w = Welder::new(n / 2 + 1);
    let f32_at =
        |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]) as f64;
    for t in 0..n {
        let base = 84 + 50 * t + 12;
        let mut c = [0i64; 3];
        for (k, ck) in c.iter_mut().enumerate() {
            let o = base + 12 * k;
            *ck = w.vertex(Vec3::new(f32_at(o), f32_at(o + 4), f32_at(o + 8)));
        }
        w.soup.push_polygon(c);
    }
    Ok(w.soup)
}

fn read_ascii(bytes: &[u8]) -> Result<PolygonSoup, IoError> {
    let mut w = Welder::new(1024);
    let mut corners: Vec<i64> = Vec::with_capacity(3);
    let mut ended = false;
    for (ln, line) in lines(bytes) {
        let mut t = tokens(line);
        match t.next() {
            Some(b"vertex") => {
                let x = parse_f64(F, ln, t.next())?;
                let y = parse_f64(F, ln, t.next())?;
                let z = parse_f64(F, ln, t.next())?;
                // STL is single precision: round text to the f32 it denotes.
                corners.push(w.vertex(Vec3::new(
                    x as f32 as f64,
                    y as f32 as f64,
                    z as f32 as f64,
                )));
            }
            Some(b"endloop") => {
                if corners.len() != 3 {
                    return Err(IoError::parse(
                        F,
                        format!("line {ln}"),
                        format!("a facet needs 3 vertices, found {}", corners.len()),
                    ));
                }
                w.soup.push_polygon(corners.drain(..));
            }
            Some(b"endsolid") => ended = true,
            Some(b"solid" | b"facet" | b"outer" | b"endfacet") | None => {}
            Some(other) => {
                return Err(IoError::parse(
                    F,
                    format!("line {ln}"),
                    format!("unexpected '{}'", as_str(other)),
                ));
            }
        }
    }
    if !corners.is_empty() || !ended {
        return Err(IoError::parse(
            F,
            "",
            "the file ends inside a solid (no 'endsolid')",
        ));
    }
    Ok(w.soup)
}

pub(crate) fn write(mesh: &Mesh, binary: bool, out: &mut Vec<u8>) {
    if binary {
        let mut header = [b' '; 80];
        let tag = b"slicekit binary STL";
        header[..tag.len()].copy_from_slice(tag);
        out.extend_from_slice(&header);
        out.extend_from_slice(&(mesh.n_faces() as u32).to_le_bytes());
        for f in 0..mesh.n_faces() {
            let n = crate::mesh::geometry::face_normal_raw(mesh, f).normalize_or_zero();
            for v in std::iter::once(n).chain(mesh.corners(f)) {
                for c in [v.x, v.y, v.z] {
                    out.extend_from_slice(&(c as f32).to_le_bytes());
                }
            }
            out.extend_from_slice(&[0, 0]);
        }
    } else {
        let _ = writeln!(out, "solid slicekit");
        for f in 0..mesh.n_faces() {
            let n = crate::mesh::geometry::face_normal_raw(mesh, f).normalize_or_zero();
            let _ = writeln!(
                out,
                "  facet normal {} {} {}\n    outer loop",
                n.x as f32, n.y as f32, n.z as f32
            );
            for p in mesh.corners(f) {
                let _ = writeln!(
                    out,
                    "      vertex {} {} {}",
                    p.x as f32, p.y as f32, p.z as f32
                );
            }
            let _ = writeln!(out, "    endloop\n  endfacet");
        }
        let _ = writeln!(out, "endsolid slicekit");
    }
}
