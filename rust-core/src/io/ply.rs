//! PLY (Turk 1994): ASCII, binary little and big endian. Reads the `vertex`
//! element (x, y, z plus any scalar properties) and the `face` element
//! (`vertex_indices`/`vertex_index` list plus any scalar properties); other
//! elements and list properties are skipped. Writes positions as `double`.

use super::attributes::{Attributes, Property, ScalarType};
use super::text::{as_str, push_f64};
use super::{IoError, PlyEncoding};
use crate::mesh::{Mesh, PolygonSoup, Vec3};
use std::io::Write;

const F: &str = "ply";

#[derive(Clone, Debug)]
enum Prop {
    Scalar {
        ty: ScalarType,
        name: String,
    },
    List {
        count: ScalarType,
        item: ScalarType,
        name: String,
    },
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Prop>,
}

impl Element {
    fn min_record_bytes(&self) -> usize {
        self.props
            .iter()
            .map(|p| match p {
                Prop::Scalar { ty, .. } => ty.size(),
                Prop::List { count, .. } => count.size(),
            })
            .sum()
    }
}

fn header(bytes: &[u8]) -> Result<(PlyEncoding, Vec<Element>, usize), IoError> {
    if !bytes.starts_with(b"ply") {
        return Err(IoError::parse(F, "", "the file does not start with 'ply'"));
    }
    let end =
        find(bytes, b"end_header").ok_or_else(|| IoError::parse(F, "", "no 'end_header' line"))?;
    let mut body = end + b"end_header".len();
    if bytes.get(body) == Some(&b'\r') {
        body += 1;
    }
    if bytes.get(body) == Some(&b'\n') {
        body += 1;
    }
    let text = std::str::from_utf8(&bytes[..end])
        .map_err(|_| IoError::parse(F, "header", "not valid text"))?;
    let mut enc = None;
    let mut elements: Vec<Element> = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let at = format!("header line {}", i + 1);
        let t: Vec<&str> = line.split_whitespace().collect();
        match t.first().copied() {
            Some("format") => {
                enc = Some(match t.get(1).copied() {
                    Some("ascii") => PlyEncoding::Ascii,
                    Some("binary_little_endian") => PlyEncoding::BinaryLittleEndian,
                    Some("binary_big_endian") => PlyEncoding::BinaryBigEndian,
                    other => {
                        return Err(IoError::parse(
                            F,
                            at,
                            format!("unknown format {:?}", other.unwrap_or("")),
                        ))
                    }
                });
            }
            Some("element") => {
                let (Some(name), Some(count)) = (t.get(1), t.get(2)) else {
                    return Err(IoError::parse(F, at, "expected 'element NAME COUNT'"));
                };
                let count: usize = count.parse().map_err(|_| {
                    IoError::parse(F, at.clone(), format!("bad element count '{count}'"))
                })?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    props: Vec::new(),
                });
            }
            Some("property") => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| IoError::parse(F, at.clone(), "property before any element"))?;
                let ty = |s: Option<&&str>| {
                    s.and_then(|s| ScalarType::from_ply_name(s)).ok_or_else(|| {
                        IoError::parse(F, at.clone(), format!("unknown property type in '{line}'"))
                    })
                };
                if t.get(1) == Some(&"list") {
                    let count = ty(t.get(2))?;
                    let item = ty(t.get(3))?;
                    let name = t.get(4).ok_or_else(|| {
                        IoError::parse(F, at.clone(), "list property without a name")
                    })?;
                    if !count.is_integer() {
                        return Err(IoError::parse(
                            F,
                            at,
                            "a list count must have an integer type",
                        ));
                    }
                    el.props.push(Prop::List {
                        count,
                        item,
                        name: name.to_string(),
                    });
                } else {
                    let ty = ty(t.get(1))?;
                    let name = t
                        .get(2)
                        .ok_or_else(|| IoError::parse(F, at.clone(), "property without a name"))?;
                    el.props.push(Prop::Scalar {
                        ty,
                        name: name.to_string(),
                    });
                }
            }
            Some("comment" | "obj_info") | None => {}
            Some(other) => return Err(IoError::parse(F, at, format!("unexpected '{other}'"))),
        }
    }
    let enc = enc.ok_or_else(|| IoError::parse(F, "header", "no 'format' line"))?;
    Ok((enc, elements, body))
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

/// A source of scalar values: binary (either endianness) or ASCII tokens.
trait Values {
    fn next(&mut self, ty: ScalarType) -> Result<f64, IoError>;
    fn remaining(&self) -> usize;
    /// Whether `n` more values of type `ty` can still fit in the data.
    fn can_hold(&self, n: f64, ty: ScalarType) -> bool;
}

struct Binary<'a> {
    b: &'a [u8],
    pos: usize,
    big: bool,
}

impl Binary<'_> {
    #[inline]
    fn take<const N: usize>(&mut self) -> Result<[u8; N], IoError> {
        let s = self.b.get(self.pos..self.pos + N).ok_or_else(|| {
            IoError::parse(
                F,
                format!("byte {}", self.pos),
                "the file is truncated (data ends early)",
            )
        })?;
        self.pos += N;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        if self.big {
            a.reverse();
        }
        Ok(a)
    }
}

impl Values for Binary<'_> {
    #[inline]
    fn next(&mut self, ty: ScalarType) -> Result<f64, IoError> {
        Ok(match ty {
            ScalarType::I8 => i8::from_le_bytes(self.take()?) as f64,
            ScalarType::U8 => u8::from_le_bytes(self.take()?) as f64,
            ScalarType::I16 => i16::from_le_bytes(self.take()?) as f64,
            ScalarType::U16 => u16::from_le_bytes(self.take()?) as f64,
            ScalarType::I32 => i32::from_le_bytes(self.take()?) as f64,
            ScalarType::U32 => u32::from_le_bytes(self.take()?) as f64,
            ScalarType::F32 => f32::from_le_bytes(self.take()?) as f64,
            ScalarType::F64 => f64::from_le_bytes(self.take()?),
        })
    }
    fn remaining(&self) -> usize {
        self.b.len().saturating_sub(self.pos)
    }
    fn can_hold(&self, n: f64, ty: ScalarType) -> bool {
        n >= 0.0 && n * ty.size() as f64 <= self.remaining() as f64
    }
}

struct Ascii<'a> {
    toks: std::iter::Peekable<Box<dyn Iterator<Item = &'a [u8]> + 'a>>,
    left: usize,
    index: usize,
}

impl Values for Ascii<'_> {
    fn next(&mut self, ty: ScalarType) -> Result<f64, IoError> {
        let tok = self.toks.next().ok_or_else(|| {
            IoError::parse(
                F,
                "",
                "the file is truncated (fewer values than the header declares)",
            )
        })?;
        self.left = self.left.saturating_sub(tok.len() + 1);
        self.index += 1;
        let s = as_str(tok);
        let v: f64 = s.parse().map_err(|_| {
            IoError::parse(
                F,
                format!("value {}", self.index),
                format!("'{s}' is not a number"),
            )
        })?;
        // Text of an f32 value reads back exactly only when rounded to f32.
        let v = if ty == ScalarType::F32 {
            v as f32 as f64
        } else {
            v
        };
        if ty.is_integer() && v.fract() != 0.0 {
            return Err(IoError::parse(
                F,
                format!("value {}", self.index),
                format!("'{s}' is not an integer"),
            ));
        }
        Ok(v)
    }
    fn remaining(&self) -> usize {
        self.left
    }
    fn can_hold(&self, n: f64, _ty: ScalarType) -> bool {
        n >= 0.0 && 2.0 * n <= self.left as f64 + 1.0
    }
}

pub(crate) fn read(bytes: &[u8]) -> Result<(PolygonSoup, Attributes), IoError> {
    let (enc, elements, body) = header(bytes)?;
    let data = &bytes[body..];
    match enc {
        PlyEncoding::Ascii => {
            if data.contains(&0) {
                return Err(IoError::parse(F, "", "binary data in an ASCII PLY"));
            }
            let it: Box<dyn Iterator<Item = &[u8]>> = Box::new(
                data.split(|b| b.is_ascii_whitespace())
                    .filter(|t| !t.is_empty()),
            );
            read_elements(
                &elements,
                &mut Ascii {
                    toks: it.peekable(),
                    left: data.len(),
                    index: 0,
                },
                true,
            )
        }
        PlyEncoding::BinaryLittleEndian | PlyEncoding::BinaryBigEndian => {
            let mut v = Binary {
                b: data,
                pos: 0,
                big: enc == PlyEncoding::BinaryBigEndian,
            };
            read_elements(&elements, &mut v, false)
        }
    }
}

fn read_elements(
    elements: &[Element],
    src: &mut dyn Values,
    ascii: bool,
) -> Result<(PolygonSoup, Attributes), IoError> {
    let mut soup = PolygonSoup::new();
    let mut attrs = Attributes::default();
    let mut saw_vertex = false;
    for el in elements {
        // A count the rest of the file cannot hold is an error before any allocation.
        // (ASCII: every value takes at least one character and one separator.)
        let min = if ascii {
            2 * el.props.len()
        } else {
            el.min_record_bytes()
        }
        .max(1);
        if el.count as u128 * min as u128 > src.remaining() as u128 + 1 {
            return Err(IoError::parse(
                F,
                format!("element {}", el.name),
                format!("declares {} records (≥ {} bytes) but only {} bytes follow: truncated or corrupt", el.count, el.count as u128 * min as u128, src.remaining()),
            ));
        }
        match el.name.as_str() {
            "vertex" => {
                saw_vertex = true;
                let find = |n: &str| {
                    el.props
                        .iter()
                        .position(|p| matches!(p, Prop::Scalar { name, .. } if name == n))
                };
                let (Some(ix), Some(iy), Some(iz)) = (find("x"), find("y"), find("z")) else {
                    return Err(IoError::parse(
                        F,
                        "element vertex",
                        "needs scalar properties x, y and z",
                    ));
                };
                let mut extra: Vec<(usize, Property)> = el
                    .props
                    .iter()
                    .enumerate()
                    .filter_map(|(i, p)| match p {
                        Prop::Scalar { ty, name } if i != ix && i != iy && i != iz => Some((
                            i,
                            Property::new(name.clone(), *ty, Vec::with_capacity(el.count)),
                        )),
                        _ => None,
                    })
                    .collect();
                soup.positions.reserve(el.count);
                let mut row = vec![0f64; el.props.len()];
                for _ in 0..el.count {
                    for (i, p) in el.props.iter().enumerate() {
                        row[i] = match p {
                            Prop::Scalar { ty, .. } => src.next(*ty)?,
                            Prop::List { count, item, .. } => {
                                skip_list(src, *count, *item)?;
                                0.0
                            }
                        };
                    }
                    soup.positions.push(Vec3::new(row[ix], row[iy], row[iz]));
                    for (i, p) in &mut extra {
                        p.values.push(row[*i]);
                    }
                }
                attrs.vertex = extra.into_iter().map(|(_, p)| p).collect();
            }
            "face" => {
                let li = el
                    .props
                    .iter()
                    .position(|p| matches!(p, Prop::List { name, .. } if name == "vertex_indices" || name == "vertex_index"))
                    .ok_or_else(|| IoError::parse(F, "element face", "needs a list property 'vertex_indices'"))?;
                let mut extra: Vec<(usize, Property)> = el
                    .props
                    .iter()
                    .enumerate()
                    .filter_map(|(i, p)| match p {
                        Prop::Scalar { ty, name } => Some((
                            i,
                            Property::new(name.clone(), *ty, Vec::with_capacity(el.count)),
                        )),
                        _ => None,
                    })
                    .collect();
                soup.offsets.reserve(el.count);
                soup.indices.reserve(3 * el.count);
                let mut row = vec![0f64; el.props.len()];
                for k in 0..el.count {
                    for (i, p) in el.props.iter().enumerate() {
                        match p {
                            Prop::Scalar { ty, .. } => row[i] = src.next(*ty)?,
                            Prop::List { count, item, .. } if i == li => {
                                let n = src.next(*count)?;
                                if !src.can_hold(n, *item) {
                                    return Err(IoError::parse(
                                        F,
                                        format!("face {k}"),
                                        format!("corner count {n} is impossible here"),
                                    ));
                                }
                                for _ in 0..n as usize {
                                    let idx = src.next(*item)?;
                                    soup.indices.push(idx as i64);
                                }
                                soup.offsets.push(soup.indices.len());
                            }
                            Prop::List { count, item, .. } => skip_list(src, *count, *item)?,
                        }
                    }
                    for (i, p) in &mut extra {
                        p.values.push(row[*i]);
                    }
                }
                attrs.face = extra.into_iter().map(|(_, p)| p).collect();
            }
            _ => {
                for _ in 0..el.count {
                    for p in &el.props {
                        match p {
                            Prop::Scalar { ty, .. } => {
                                src.next(*ty)?;
                            }
                            Prop::List { count, item, .. } => skip_list(src, *count, *item)?,
                        }
                    }
                }
            }
        }
    }
    if !saw_vertex {
        return Err(IoError::parse(F, "header", "no 'vertex' element"));
    }
    Ok((soup, attrs))
}

fn skip_list(src: &mut dyn Values, count: ScalarType, item: ScalarType) -> Result<(), IoError> {
    let n = src.next(count)?;
    if !src.can_hold(n, item) {
        return Err(IoError::parse(
            F,
            "",
            format!("list length {n} is impossible here"),
        ));
    }
    for _ in 0..n as usize {
        src.next(item)?;
    }
    Ok(())
}

fn put(out: &mut Vec<u8>, ty: ScalarType, v: f64, enc: PlyEncoding) {
    macro_rules! bin {
        ($t:ty) => {{
            let x = v as $t;
            if enc == PlyEncoding::BinaryBigEndian {
                out.extend_from_slice(&x.to_be_bytes())
            } else {
                out.extend_from_slice(&x.to_le_bytes())
            }
        }};
    }
    if enc == PlyEncoding::Ascii {
        match ty {
            ScalarType::F64 => push_f64(out, v),
            ScalarType::F32 => {
                let _ = write!(out, "{}", v as f32);
            }
            _ => {
                let _ = write!(out, "{}", v as i64);
            }
        }
        return;
    }
    match ty {
        ScalarType::I8 => bin!(i8),
        ScalarType::U8 => bin!(u8),
        ScalarType::I16 => bin!(i16),
        ScalarType::U16 => bin!(u16),
        ScalarType::I32 => bin!(i32),
        ScalarType::U32 => bin!(u32),
        ScalarType::F32 => bin!(f32),
        ScalarType::F64 => bin!(f64),
    }
}

pub(crate) fn write(mesh: &Mesh, attrs: &Attributes, enc: PlyEncoding, out: &mut Vec<u8>) {
    let fmt = match enc {
        PlyEncoding::Ascii => "ascii",
        PlyEncoding::BinaryLittleEndian => "binary_little_endian",
        PlyEncoding::BinaryBigEndian => "binary_big_endian",
    };
    let _ = writeln!(out, "ply\nformat {fmt} 1.0\ncomment written by slicekit");
    let _ = writeln!(out, "element vertex {}", mesh.n_vertices());
    let _ = writeln!(
        out,
        "property double x\nproperty double y\nproperty double z"
    );
    for p in &attrs.vertex {
        let _ = writeln!(out, "property {} {}", p.ty.ply_name(), p.name);
    }
    let _ = writeln!(out, "element face {}", mesh.n_faces());
    let _ = writeln!(out, "property list uchar int vertex_indices");
    for p in &attrs.face {
        let _ = writeln!(out, "property {} {}", p.ty.ply_name(), p.name);
    }
    let _ = writeln!(out, "end_header");
    let sep = |out: &mut Vec<u8>| {
        if enc == PlyEncoding::Ascii {
            out.push(b' ')
        }
    };
    let eol = |out: &mut Vec<u8>| {
        if enc == PlyEncoding::Ascii {
            out.push(b'\n')
        }
    };
    for (i, p) in mesh.positions.iter().enumerate() {
        put(out, ScalarType::F64, p.x, enc);
        sep(out);
        put(out, ScalarType::F64, p.y, enc);
        sep(out);
        put(out, ScalarType::F64, p.z, enc);
        for a in &attrs.vertex {
            sep(out);
            put(out, a.ty, a.values[i], enc);
        }
        eol(out);
    }
    for (f, t) in mesh.triangles.iter().enumerate() {
        put(out, ScalarType::U8, 3.0, enc);
        for &v in t {
            sep(out);
            put(out, ScalarType::I32, v as f64, enc);
        }
        for a in &attrs.face {
            sep(out);
            put(out, a.ty, a.values[f], enc);
        }
        eol(out);
    }
}
