//! Wavefront OBJ: `v x y z`, `f a b c …` with `a`, `a/t`, `a//n`, `a/t/n`
//! corners and negative (relative) indices. Other records are skipped.

use super::text::{as_str, lines, parse_f64, push_f64, tokens};
use super::IoError;
use crate::mesh::{Mesh, PolygonSoup, Vec3};
use std::io::Write;

const F: &str = "obj";

pub(crate) fn read(bytes: &[u8]) -> Result<PolygonSoup, IoError> {
    if bytes.contains(&0) {
        return Err(IoError::parse(
            F,
            "",
            "binary data (NUL byte) in a text format",
        ));
    }
    let mut soup = PolygonSoup::new();
    let mut corners: Vec<i64> = Vec::with_capacity(8);
    for (ln, line) in lines(bytes) {
        let mut t = tokens(line);
        match t.next() {
            Some(b"v") => {
                let x = parse_f64(F, ln, t.next())?;
                let y = parse_f64(F, ln, t.next())?;
                let z = parse_f64(F, ln, t.next())?;
                soup.positions.push(Vec3::new(x, y, z));
            }
            Some(b"f") => {
                corners.clear();
                for c in t {
                    let first = c.split(|&b| b == b'/').next().unwrap_or(c);
                    let i: i64 = as_str(first).parse().map_err(|_| {
                        IoError::parse(
                            F,
                            format!("line {ln}"),
                            format!("'{}' is not a vertex index", as_str(c)),
                        )
                    })?;
                    let n = soup.positions.len() as i64;
                    let idx = match i {
                        0 => {
                            return Err(IoError::parse(
                                F,
                                format!("line {ln}"),
                                "vertex index 0 (OBJ indices start at 1)",
                            ))
                        }
                        i if i > 0 => i - 1,
                        i => n + i,
                    };
                    corners.push(idx);
                }
                if corners.len() < 3 {
                    return Err(IoError::parse(
                        F,
                        format!("line {ln}"),
                        format!("a face needs 3 corners, found {}", corners.len()),
                    ));
                }
                soup.push_polygon(corners.iter().copied());
            }
            _ => {}
        }
    }
    Ok(soup)
}

pub(crate) fn write(mesh: &Mesh, out: &mut Vec<u8>) {
    let _ = writeln!(
        out,
        "# slicekit: {} vertices, {} triangles",
        mesh.n_vertices(),
        mesh.n_faces()
    );
    for p in &mesh.positions {
        out.extend_from_slice(b"v ");
        push_f64(out, p.x);
        out.push(b' ');
        push_f64(out, p.y);
        out.push(b' ');
        push_f64(out, p.z);
        out.push(b'\n');
    }
    for t in &mesh.triangles {
        let _ = writeln!(out, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
}
