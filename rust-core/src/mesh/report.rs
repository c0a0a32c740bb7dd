/// What [`build`](super::build) repaired or noticed while turning input into a
/// [`Mesh`](super::Mesh). Returned, never printed by the library.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Report {
    /// Input polygons with more than three corners.
    pub polygons_triangulated: usize,
    /// Zero-area triangles dropped (collinear or coincident corners).
    pub zero_area_faces_dropped: usize,
    /// Vertices that no face references (kept, so vertex ids stay stable).
    pub unreferenced_vertices: usize,
}

impl Report {
    /// True when nothing was repaired.
    pub fn is_clean(&self) -> bool {
        self.zero_area_faces_dropped == 0 && self.polygons_triangulated == 0
    }
}
