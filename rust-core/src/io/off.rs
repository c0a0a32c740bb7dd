//! Object File Format: `OFF` (also `COFF`/`NOFF`/`CNOFF`, extra per-line
//! values ignored), counts `nV nF nE` on the same or the next line, `#` comments.

use super::text::{lines, parse_f64, parse_i64, push_f64, safe_capacity, tokens};
use super::IoError;
use crate::mesh::{Mesh, PolygonSoup, Vec3};
use std::io::Write;

const F: &str = "off";

pub(crate) fn read(bytes: &[u8]) -> Result<PolygonSoup, IoError> {
    if bytes.contains(&0) {
        return Err(IoError::parse(
            F,
            "",
            "binary data (NUL byte); binary OFF is not supported",
        ));
    }
    // Non-empty lines with comments stripped.
    let mut it = lines(bytes).filter_map(|(n, l)| {
        let l = match l.iter().position(|&b| b == b'#') {
            Some(p) => &l[..p],
            None => l,
        };
        if tokens(l).next().is_none() {
            None
        } else {
            Some((n, l))
        }
    });
    let (ln, first) = it
        .next()
        .ok_or_else(|| IoError::parse(F, "", "empty file"))?;
    let mut t = tokens(first);
    let magic = t.next().unwrap_or_default();
    if !matches!(magic, b"OFF" | b"COFF" | b"NOFF" | b"CNOFF" | b"STOFF") {
        return Err(IoError::parse(
            F,
            format!("line {ln}"),
            "the file does not start with 'OFF'",
        ));
    }
    let mut counts: Vec<i64> = Vec::new();
    for tok in t {
        counts.push(parse_i64(F, ln, Some(tok))?);
    }
    let mut ln_counts = ln;
    if counts.is_empty() {
        let (l2, line) = it
            .next()
            .ok_or_else(|| IoError::parse(F, "", "missing the 'nV nF nE' line"))?;
        ln_counts = l2;
        for tok in tokens(line) {
            counts.push(parse_i64(F, l2, Some(tok))?);
        }
    }
    if counts.len() < 2 || counts[0] < 0 || counts[1] < 0 {
        return Err(IoError::parse(
            F,
            format!("line {ln_counts}"),
            "expected non-negative vertex and face counts",
        ));
    }
    let (nv, nf) = (counts[0] as usize, counts[1] as usize);
    let mut soup = PolygonSoup::new();
    soup.positions.reserve(safe_capacity(nv, bytes.len(), 6));
    for k in 0..nv {
        let (ln, line) = it.next().ok_or_else(|| {
            IoError::parse(
                F,
                "",
                format!("the header declares {nv} vertices but the file ends after {k}"),
            )
        })?;
        let mut t = tokens(line);
        let x = parse_f64(F, ln, t.next())?;
        let y = parse_f64(F, ln, t.next())?;
        let z = parse_f64(F, ln, t.next())?;
        soup.positions.push(Vec3::new(x, y, z));
    }
    soup.offsets.reserve(safe_capacity(nf, bytes.len(), 8));
    for k in 0..nf {
        let (ln, line) = it.next().ok_or_else(|| {
            IoError::parse(
                F,
                "",
                format!("the header declares {nf} faces but the file ends after {k}"),
            )
        })?;
        let mut t = tokens(line);
        let n = parse_i64(F, ln, t.next())?;
        if !(3..=1 << 20).contains(&n) {
            return Err(IoError::parse(
                F,
                format!("line {ln}"),
                format!("a face needs 3 or more corners, found {n}"),
            ));
        }
        let start = soup.indices.len();
        for _ in 0..n {
            let i = parse_i64(F, ln, t.next())?;
            soup.indices.push(i);
        }
        debug_assert_eq!(soup.indices.len() - start, n as usize);
        soup.offsets.push(soup.indices.len());
    }
    Ok(soup)
}

pub(crate) fn write(mesh: &Mesh, out: &mut Vec<u8>) {
    let _ = writeln!(out, "OFF\n{} {} 0", mesh.n_vertices(), mesh.n_faces());
    for p in &mesh.positions {
        push_f64(out, p.x);
        out.push(b' ');
        push_f64(out, p.y);
        out.push(b' ');
        push_f64(out, p.z);
        out.push(b'\n');
    }
    for t in &mesh.triangles {
        let _ = writeln!(out, "3 {} {} {}", t[0], t[1], t[2]);
    }
}
