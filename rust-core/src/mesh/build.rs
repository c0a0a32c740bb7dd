use super::{triangulate_polygon, Mesh, MeshError, Report, Vec3};
use std::collections::HashMap;

/// Faces and vertices as read from a file, before validation: polygons of any
/// size, indices unchecked (they may be negative or out of range).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PolygonSoup {
    pub positions: Vec<Vec3>,
    /// Corner indices of all polygons, concatenated.
    pub indices: Vec<i64>,
    /// `offsets[i]..offsets[i+1]` are polygon `i`'s corners; `offsets[0] == 0`.
    pub offsets: Vec<usize>,
}

impl PolygonSoup {
    pub fn new() -> Self {
        PolygonSoup {
            positions: Vec::new(),
            indices: Vec::new(),
            offsets: vec![0],
        }
    }

    pub fn from_triangles(positions: Vec<Vec3>, triangles: &[[u32; 3]]) -> Self {
        let mut s = PolygonSoup::new();
        s.positions = positions;
        for t in triangles {
            s.push_polygon(t.iter().map(|&i| i as i64));
        }
        s
    }

    /// Appends one polygon.
    pub fn push_polygon<I: IntoIterator<Item = i64>>(&mut self, corners: I) {
        self.indices.extend(corners);
        self.offsets.push(self.indices.len());
    }

    pub fn n_polygons(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    pub fn polygon(&self, i: usize) -> &[i64] {
        &self.indices[self.offsets[i]..self.offsets[i + 1]]
    }
}

/// The largest mesh accepted (indices are `u32`).
pub const MAX_ELEMENTS: usize = u32::MAX as usize - 1;

/// Validates a polygon soup and turns it into a triangle [`Mesh`].
///
/// Errors (nothing is built): an empty mesh, a non-finite coordinate, a
/// coordinate beyond ±[`MAX_COORDINATE`](super::error::MAX_COORDINATE) or an extent under
/// [`MIN_EXTENT`](super::error::MIN_EXTENT), an index
/// out of range, a face with fewer than 3 corners or a repeated corner, duplicate
/// faces (the same vertex set twice, either orientation). Repairs (counted in the
/// [`Report`]): polygons are triangulated (fan when convex, ear clipping
/// otherwise; `face_origin` keeps the source polygon), zero-area triangles are
/// dropped. Manifoldness is checked by [`Topology`](super::Topology), since
/// only some algorithms need it.
/// The soup is consumed: its positions move into the mesh without a copy.
pub fn build(soup: PolygonSoup) -> Result<(Mesh, Report), MeshError> {
    let nv = soup.positions.len();
    let np = soup.n_polygons();
    if nv == 0 || np == 0 {
        return Err(MeshError::Empty {
            vertices: nv,
            faces: np,
        });
    }
    if nv > MAX_ELEMENTS {
        return Err(MeshError::TooLarge {
            what: "vertices",
            count: nv,
            limit: MAX_ELEMENTS,
        });
    }
    if let Some((i, p)) = soup
        .positions
        .iter()
        .enumerate()
        .find(|(_, p)| !p.is_finite())
    {
        return Err(MeshError::NonFinite {
            vertex: i,
            x: p.x,
            y: p.y,
            z: p.z,
        });
    }
    // Coordinates so large (or a mesh so small) that squared lengths leave
    // the range of f64 are refused rather than read as degenerate faces.
    let (lo, hi) = super::geometry::bounds(&soup.positions);
    let magnitude = lo.abs().max(hi.abs()).max_element();
    let extent = (hi - lo).max_element();
    if magnitude > super::error::MAX_COORDINATE
        || (extent > 0.0 && extent < super::error::MIN_EXTENT)
    {
        return Err(MeshError::CoordinateRange { magnitude, extent });
    }
    let mut report = Report::default();
    let mut triangles: Vec<[u32; 3]> = Vec::with_capacity(np);
    let mut face_origin: Vec<u32> = Vec::with_capacity(np);
    let mut scratch: Vec<[u32; 3]> = Vec::new();
    let mut corners: Vec<u32> = Vec::new();
    for f in 0..np {
        let poly = soup.polygon(f);
        if poly.len() < 3 {
            return Err(MeshError::TooFewCorners {
                face: f,
                corners: poly.len(),
            });
        }
        corners.clear();
        for &i in poly {
            if i < 0 || i as u64 >= nv as u64 {
                return Err(MeshError::IndexOutOfRange {
                    face: f,
                    index: i,
                    n_vertices: nv,
                });
            }
            let i = i as u32;
            if corners.contains(&i) {
                return Err(MeshError::RepeatedIndex { face: f, vertex: i });
            }
            corners.push(i);
        }
        if corners.len() == 3 {
            triangles.push([corners[0], corners[1], corners[2]]);
            face_origin.push(f as u32);
        } else {
            report.polygons_triangulated += 1;
            scratch.clear();
            triangulate_polygon(&soup.positions, &corners, &mut scratch);
            for t in &scratch {
                triangles.push(*t);
                face_origin.push(f as u32);
            }
        }
    }
    if triangles.len() > MAX_ELEMENTS {
        return Err(MeshError::TooLarge {
            what: "triangles",
            count: triangles.len(),
            limit: MAX_ELEMENTS,
        });
    }

    // Zero-area faces: relative to the bounding box, so the rule is scale free.
    let eps = super::geometry::zero_area_cross2(&soup.positions);
    let mut keep = 0;
    for i in 0..triangles.len() {
        let t = triangles[i];
        if !super::geometry::has_area(t.map(|v| soup.positions[v as usize]), eps) {
            report.zero_area_faces_dropped += 1;
            continue;
        }
        triangles[keep] = t;
        face_origin[keep] = face_origin[i];
        keep += 1;
    }
    triangles.truncate(keep);
    face_origin.truncate(keep);
    if triangles.is_empty() {
        return Err(MeshError::AllFacesDegenerate {
            dropped: report.zero_area_faces_dropped,
        });
    }

    // Duplicate faces: same vertex set.
    let mut seen: HashMap<[u32; 3], usize> = HashMap::with_capacity(triangles.len());
    let mut pairs = Vec::new();
    for (f, t) in triangles.iter().enumerate() {
        let mut key = *t;
        key.sort_unstable();
        if let Some(&g) = seen.get(&key) {
            pairs.push((face_origin[g] as usize, face_origin[f] as usize));
        } else {
            seen.insert(key, f);
        }
    }
    if !pairs.is_empty() {
        return Err(MeshError::DuplicateFaces {
            count: pairs.len(),
            pairs,
        });
    }

    let mut used = vec![false; nv];
    for t in &triangles {
        for &v in t {
            used[v as usize] = true;
        }
    }
    report.unreferenced_vertices = used.iter().filter(|u| !**u).count();

    Ok((
        Mesh {
            positions: soup.positions,
            triangles,
            face_origin,
        },
        report,
    ))
}
