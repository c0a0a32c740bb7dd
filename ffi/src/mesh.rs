//! Mesh handles.

use crate::error::*;
use slicekit_core::mesh::{orient, Mesh, Report, Topology, Vec3};
use std::ffi::{c_char, c_int, CStr};

/// An immutable, validated triangle mesh with its connectivity (opaque).
pub struct SkMesh {
    pub(crate) mesh: Mesh,
    pub(crate) topo: Topology,
    pub(crate) report: Report,
    /// For a mesh made by `sk_mesh_split_non_manifold`: the source vertex of
    /// each appended copy (empty otherwise).
    pub(crate) copied_from: Vec<u32>,
}

fn into_handle(mesh: Mesh, report: Report, out: *mut *mut SkMesh) {
    into_handle_with(mesh, report, Vec::new(), out)
}

fn into_handle_with(mesh: Mesh, report: Report, copied_from: Vec<u32>, out: *mut *mut SkMesh) {
    let topo = Topology::new(&mesh);
    let h = Box::new(SkMesh {
        mesh,
        topo,
        report,
        copied_from,
    });
    // SAFETY: `out` was checked non-NULL by the caller of this function and
    // points to writable storage for one pointer (the function's contract).
    unsafe { *out = Box::into_raw(h) };
}

/// Builds a mesh from `n_vertices` xyz triples and `n_triangles` index
/// triples. The input is validated (empty, NaN/inf, indices ≥ n_vertices,
/// repeated or duplicate faces → SK_ERR_INVALID_MESH; zero-area faces are
/// dropped). On success `*out_mesh` owns a new handle: free it with
/// `sk_mesh_free`. On error `*out_mesh` is set to NULL.
#[no_mangle]
pub unsafe extern "C" fn sk_mesh_from_arrays(
    positions: *const f64,
    n_vertices: usize,
    triangles: *const u32,
    n_triangles: usize,
    out_mesh: *mut *mut SkMesh,
) -> c_int {
    guard(|| {
        reset_out(out_mesh, "out_mesh")?;
        if n_vertices == 0 || n_triangles == 0 {
            return Err(Error::new(
                SK_ERR_INVALID_MESH,
                format!("the mesh is empty ({n_vertices} vertices, {n_triangles} triangles)"),
            ));
        }
        non_null(positions, "positions")?;
        non_null(triangles, "triangles")?;
        let limit = u32::MAX as usize / 4;
        if n_vertices > limit || n_triangles > limit {
            return Err(Error::new(
                SK_ERR_INVALID_MESH,
                format!("too large: at most {limit} vertices and triangles"),
            ));
        }
        // SAFETY: non-NULL, and the caller guarantees 3*n_vertices doubles and
        // 3*n_triangles indices (the documented lengths; no overflow after the
        // limit check above).
        let (p, t) = unsafe {
            (
                std::slice::from_raw_parts(positions, 3 * n_vertices),
                std::slice::from_raw_parts(triangles, 3 * n_triangles),
            )
        };
        let pos: Vec<Vec3> = p
            .chunks_exact(3)
            .map(|c| Vec3::new(c[0], c[1], c[2]))
            .collect();
        let tris: Vec<[u32; 3]> = t.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let (mesh, report) = Mesh::from_triangles(pos, &tris)?;
        into_handle(mesh, report, out_mesh);
        Ok(())
    })
}

/// Reads a mesh file (.obj .ply .off .stl, optionally .gz) into a new handle.
#[no_mangle]
pub unsafe extern "C" fn sk_mesh_load(path: *const c_char, out_mesh: *mut *mut SkMesh) -> c_int {
    guard(|| {
        reset_out(out_mesh, "out_mesh")?;
        non_null(path, "path")?;
        // SAFETY: non-NULL; the caller passes a NUL-terminated string.
        let path = unsafe { CStr::from_ptr(path) }
            .to_str()
            .map_err(|_| Error::new(SK_ERR_INVALID_ARGUMENT, "path is not UTF-8"))?;
        let l = slicekit_core::io::read_mesh(std::path::Path::new(path)).map_err(|e| match e {
            slicekit_core::io::IoError::Mesh(m) => Error::from(m),
            other => Error::new(SK_ERR_IO, format!("{path}: {other}")),
        })?;
        into_handle(l.mesh, l.report, out_mesh);
        Ok(())
    })
}

/// Frees a mesh handle. NULL is a no-op. Using a handle after freeing it is
/// undefined behaviour.
#[no_mangle]
pub unsafe extern "C" fn sk_mesh_free(mesh: *mut SkMesh) {
    free_box(mesh)
}

/// The mesh behind a handle, or SK_ERR_NULL_POINTER.
pub(crate) fn mesh_ref<'a>(mesh: *const SkMesh) -> Result<&'a SkMesh, Error> {
    non_null(mesh, "mesh")?;
    // SAFETY: non-NULL and, by contract, a live handle; it is only read.
    Ok(unsafe { &*mesh })
}

/// Number of vertices (0 for NULL).
#[no_mangle]
pub unsafe extern "C" fn sk_mesh_vertex_count(mesh: *const SkMesh) -> usize {
    mesh_ref(mesh).map_or(0, |m| m.mesh.n_vertices())
}

/// Number of triangles after triangulation and repairs (0 for NULL).
#[no_mangle]
pub unsafe extern "C" fn sk_mesh_face_count(mesh: *const SkMesh) -> usize {
    mesh_ref(mesh).map_or(0, |m| m.mesh.n_faces())
}

/// Topology summary: components, boundary edges, non-manifold edges, and the
/// genus (-1 when the mesh is open or non-manifold). Any output may be NULL.
#[no_mangle]
pub unsafe extern "C" fn sk_mesh_topology(
    mesh: *const SkMesh,
    out_components: *mut usize,
    out_boundary_edges: *mut usize,
    out_non_manifold_edges: *mut usize,
    out_genus: *mut i64,
) -> c_int {
    guard(|| {
        let m = mesh_ref(mesh)?;
        let genus = m.topo.genus(&m.mesh).unwrap_or(-1);
        // SAFETY: the caller provides storage for one value behind each
        // non-NULL pointer (NULL ones are skipped).
        unsafe {
            write_optional(out_components, m.topo.n_components);
            write_optional(out_boundary_edges, m.topo.boundary_edges.len());
            write_optional(out_non_manifold_edges, m.topo.non_manifold_edges.len());
            write_optional(out_genus, genus);
        }
        Ok(())
    })
}

/// Zero-area triangles dropped while building the mesh.
#[no_mangle]
pub unsafe extern "C" fn sk_mesh_dropped_faces(mesh: *const SkMesh) -> usize {
    mesh_ref(mesh).map_or(0, |m| m.report.zero_area_faces_dropped)
}

/// For each of the mesh's triangles, the input face it came from
/// (`out_len` = `sk_mesh_face_count`): how hosts map per-face results back
/// when zero-area faces were dropped or polygons triangulated.
#[no_mangle]
pub unsafe extern "C" fn sk_mesh_face_origin(
    mesh: *const SkMesh,
    out: *mut u32,
    out_len: usize,
) -> c_int {
    guard(|| {
        let m = mesh_ref(mesh)?;
        copy_out(
            out,
            out_len,
            m.mesh.face_origin.len(),
            m.mesh.face_origin.iter().copied(),
            "the mesh's face count",
        )
    })
}

/// Edges two faces traverse the same way — faces flipped against their
/// neighbours (0 for NULL). The algorithms turn such faces on a copy
/// themselves; `sk_mesh_orient` gives hosts the oriented mesh.
#[no_mangle]
pub unsafe extern "C" fn sk_mesh_inconsistent_edges(mesh: *const SkMesh) -> usize {
    mesh_ref(mesh).map_or(0, |m| m.topo.inconsistent_edges.len())
}

/// Vertices whose faces form more than one fan (sheets touching at a point;
/// 0 for NULL). With `sk_mesh_topology`'s non-manifold edges: whether
/// `sk_mesh_split_non_manifold` has anything to do.
#[no_mangle]
pub unsafe extern "C" fn sk_mesh_non_manifold_vertices(mesh: *const SkMesh) -> usize {
    mesh_ref(mesh).map_or(0, |m| m.topo.non_manifold_vertices.len())
}

/// Copies the vertex coordinates, xyz per vertex
/// (`out_len` = 3 × `sk_mesh_vertex_count`).
#[no_mangle]
pub unsafe extern "C" fn sk_mesh_positions(
    mesh: *const SkMesh,
    out: *mut f64,
    out_len: usize,
) -> c_int {
    guard(|| {
        let m = mesh_ref(mesh)?;
        copy_out(
            out,
            out_len,
            3 * m.mesh.n_vertices(),
            m.mesh.positions.iter().flat_map(|p| p.to_array()),
            "3 × the mesh's vertex count",
        )
    })
}

/// Copies the triangles, three vertex indices each
/// (`out_len` = 3 × `sk_mesh_face_count`).
#[no_mangle]
pub unsafe extern "C" fn sk_mesh_triangles(
    mesh: *const SkMesh,
    out: *mut u32,
    out_len: usize,
) -> c_int {
    guard(|| {
        let m = mesh_ref(mesh)?;
        copy_out(
            out,
            out_len,
            3 * m.mesh.n_faces(),
            m.mesh.triangles.iter().flatten().copied(),
            "3 × the mesh's face count",
        )
    })
}

/// A new handle with the faces oriented consistently: in each
/// edge-connected component a face flipped against its neighbours is turned
/// (`[a, b, c]` → `[a, c, b]`) the way most of the component's faces go; with
/// `outward` ≠ 0 a closed component that faces inward as a whole is turned
/// too. Vertex and face ids (and `sk_mesh_face_origin`) are unchanged.
/// `*out_flipped` (may be NULL) gets the number of faces turned. Errors:
/// non-manifold edges (SK_ERR_NON_MANIFOLD), a one-sided (Möbius-like)
/// component (SK_ERR_INVALID_MESH). Free the result with `sk_mesh_free`.
#[no_mangle]
pub unsafe extern "C" fn sk_mesh_orient(
    mesh: *const SkMesh,
    outward: c_int,
    out_mesh: *mut *mut SkMesh,
    out_flipped: *mut usize,
) -> c_int {
    guard(|| {
        reset_out(out_mesh, "out_mesh")?;
        let m = mesh_ref(mesh)?;
        let sense = if outward != 0 {
            orient::Sense::Outward
        } else {
            orient::Sense::Majority
        };
        let (oriented, r) = orient::orient(&m.mesh, &m.topo, sense)?;
        // SAFETY: the caller provides storage for one value when non-NULL.
        unsafe { write_optional(out_flipped, r.flipped_faces) };
        into_handle(oriented, m.report.clone(), out_mesh);
        Ok(())
    })
}

/// A new handle with non-manifold edges and vertices split: the faces on
/// an edge with three or more are paired across the wedges their
/// orientation makes solid, and each extra fan of faces around a vertex gets
/// a copy of it appended after the input's vertices (input vertex and face
/// ids and corner order kept). `sk_mesh_copied_from` of the result gives the
/// source vertex of each copy. A manifold mesh comes back as an equal copy.
/// The result may still be non-manifold where the sheets share fans at both
/// ends of an edge (check `sk_mesh_topology`). Free it with `sk_mesh_free`.
#[no_mangle]
pub unsafe extern "C" fn sk_mesh_split_non_manifold(
    mesh: *const SkMesh,
    out_mesh: *mut *mut SkMesh,
) -> c_int {
    guard(|| {
        reset_out(out_mesh, "out_mesh")?;
        let m = mesh_ref(mesh)?;
        let (split, r) = slicekit_core::mesh::split_non_manifold(&m.mesh, &m.topo);
        into_handle_with(split, m.report.clone(), r.copied_from, out_mesh);
        Ok(())
    })
}

/// For a mesh from `sk_mesh_split_non_manifold`, the input vertex each
/// appended copy repeats: vertex `n + i` copies `out[i]`, with `out_len` =
/// the number of copies (`sk_mesh_copied_count`).
#[no_mangle]
pub unsafe extern "C" fn sk_mesh_copied_from(
    mesh: *const SkMesh,
    out: *mut u32,
    out_len: usize,
) -> c_int {
    guard(|| {
        let m = mesh_ref(mesh)?;
        if m.copied_from.is_empty() && out_len == 0 {
            return Ok(()); // nothing to copy: `out` may be NULL
        }
        copy_out(
            out,
            out_len,
            m.copied_from.len(),
            m.copied_from.iter().copied(),
            "the number of vertex copies",
        )
    })
}

/// Number of vertex copies `sk_mesh_split_non_manifold` appended (0 for
/// other meshes and NULL).
#[no_mangle]
pub unsafe extern "C" fn sk_mesh_copied_count(mesh: *const SkMesh) -> usize {
    mesh_ref(mesh).map_or(0, |m| m.copied_from.len())
}

/// A new handle with its open seams welded, for meshes whose vertices are
/// repeated per face or along seams: boundary edges whose ends lie at the
/// same place (within `tolerance`, mesh units; 0: exactly) have their ends
/// merged. Vertices that only coincide (sheets touching at a point, the
/// copies of `sk_mesh_split_non_manifold`) stay apart. Kept vertices stay in
/// input order; a face that loses a corner or repeats an earlier face is
/// dropped (the rest keep their order and `sk_mesh_face_origin`).
/// `out_welded_to` gets the result's vertex of every input vertex
/// (`welded_to_len` = the input's vertex count), or is NULL with
/// `welded_to_len` 0. Errors: a negative or non-finite tolerance
/// (SK_ERR_INVALID_ARGUMENT), no face left (SK_ERR_INVALID_MESH). Free the
/// result with `sk_mesh_free`.
#[no_mangle]
pub unsafe extern "C" fn sk_mesh_weld(
    mesh: *const SkMesh,
    tolerance: f64,
    out_mesh: *mut *mut SkMesh,
    out_welded_to: *mut u32,
    welded_to_len: usize,
) -> c_int {
    guard(|| {
        reset_out(out_mesh, "out_mesh")?;
        let m = mesh_ref(mesh)?;
        let bad = |msg: String| Error::new(SK_ERR_INVALID_ARGUMENT, msg);
        if !(out_welded_to.is_null() && welded_to_len == 0) && welded_to_len != m.mesh.n_vertices()
        {
            return Err(bad(format!(
                "welded_to_len is {welded_to_len}, expected {} (the input's vertex count) or 0 with NULL",
                m.mesh.n_vertices()
            )));
        }
        let (welded, r) = slicekit_core::mesh::weld(&m.mesh, &m.topo, tolerance)
            .ok_or_else(|| bad(format!("tolerance {tolerance} must be finite and >= 0")))?;
        if welded.n_faces() == 0 {
            return Err(Error::new(
                SK_ERR_INVALID_MESH,
                format!("welding within {tolerance} leaves no face"),
            ));
        }
        if welded_to_len > 0 {
            copy_out(
                out_welded_to,
                welded_to_len,
                r.welded_to.len(),
                r.welded_to,
                "the input's vertex count",
            )?;
        }
        into_handle(welded, m.report.clone(), out_mesh);
        Ok(())
    })
}

/// `SkFillParams.patch`: the loop triangulated to continue the surface
/// around it, refined to the edge length there and faired (after Liepa
/// 2003; the default).
pub const SK_PATCH_REFINED: c_int = 0;
/// `SkFillParams.patch`: a fan around the loop's centroid (one face for a
/// triangle hole), as `sk_mesh_fill_holes`.
pub const SK_PATCH_FAN: c_int = 1;

/// Parameters of `sk_mesh_fill_holes_with`. Initialise with
/// `sk_fill_params_default()`, then change fields.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct SkFillParams {
    /// `sizeof(SkFillParams)`, set by the initialiser.
    pub struct_size: u32,
    /// `SK_PATCH_REFINED` (default) or `SK_PATCH_FAN`.
    pub patch: c_int,
    /// Close loops of at most this many edges (default 64; 0 = none).
    pub max_edges: usize,
    /// Leave every hole open when the patches would be more than this
    /// fraction of the surface's area (default 0.25; >= 1 = no limit).
    pub max_area_fraction: f64,
}

/// Defaults of `SkFillParams` (refined patches, loops of at most 64 edges,
/// patches at most a quarter of the area).
#[no_mangle]
pub extern "C" fn sk_fill_params_default() -> SkFillParams {
    let d = slicekit_core::mesh::FillParams::default();
    SkFillParams {
        struct_size: std::mem::size_of::<SkFillParams>() as u32,
        patch: SK_PATCH_REFINED,
        max_edges: d.max_edges,
        max_area_fraction: d.max_area_fraction,
    }
}

/// What `sk_mesh_fill_holes_with` did.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct SkFilled {
    /// Boundary loops closed.
    pub holes: usize,
    /// Boundary loops left open (too long; a crack, whose corners lie in a
    /// line, that no face of non-zero area closes; or all when `too_large`).
    pub left: usize,
    /// Faces and vertices appended after the input's.
    pub faces_added: usize,
    pub vertices_added: usize,
    /// The patches' share of the filled surface's area.
    pub patch_area_fraction: f64,
    /// Nonzero: the patches were over `max_area_fraction`, nothing was filled.
    pub too_large: c_int,
    /// Nonzero: the boundary is not a set of separate loops (non-manifold
    /// edges or vertices on it), nothing was filled: split the mesh first.
    pub ambiguous: c_int,
}

/// A new handle with boundary loops closed as `params` says (NULL =
/// defaults): refined patches or fans, new vertices and faces appended
/// (input ids kept; the new faces' `sk_mesh_face_origin` is 0xFFFFFFFF).
/// When the patches would be more than `max_area_fraction` of the surface
/// (a grid, a half shell), the copy is unchanged and `too_large` is set.
/// `*out_report` (may be NULL) gets the counts. A non-manifold mesh comes
/// back unchanged (split it first). Free the result with `sk_mesh_free`.
#[no_mangle]
pub unsafe extern "C" fn sk_mesh_fill_holes_with(
    mesh: *const SkMesh,
    params: *const SkFillParams,
    out_mesh: *mut *mut SkMesh,
    out_report: *mut SkFilled,
) -> c_int {
    guard(|| {
        reset_out(out_mesh, "out_mesh")?;
        let m = mesh_ref(mesh)?;
        let p = crate::msp::read_params(params, sk_fill_params_default(), "SkFillParams", |d| {
            d.struct_size
        })?;
        let patch = match p.patch {
            SK_PATCH_REFINED => slicekit_core::mesh::Patch::Refined,
            SK_PATCH_FAN => slicekit_core::mesh::Patch::Fan,
            other => {
                return Err(Error::new(
                    SK_ERR_INVALID_ARGUMENT,
                    format!(
                        "SkFillParams.patch is {other}: SK_PATCH_REFINED (0) or SK_PATCH_FAN (1)"
                    ),
                ))
            }
        };
        if p.max_area_fraction.is_nan() || p.max_area_fraction < 0.0 {
            return Err(Error::new(
                SK_ERR_INVALID_ARGUMENT,
                format!(
                    "SkFillParams.max_area_fraction is {}: a fraction >= 0 (>= 1: no limit)",
                    p.max_area_fraction
                ),
            ));
        }
        // (A fraction ≥ 1 is no limit as it stands: patches are at most the surface.)
        let core = slicekit_core::mesh::FillParams {
            max_edges: p.max_edges,
            patch,
            max_area_fraction: p.max_area_fraction,
        };
        let (filled, r) = slicekit_core::mesh::fill_holes_with(&m.mesh, &m.topo, &core);
        let report = SkFilled {
            holes: r.holes,
            left: r.left,
            faces_added: r.faces_added,
            vertices_added: r.vertices_added,
            patch_area_fraction: r.patch_area_fraction,
            too_large: r.too_large as c_int,
            ambiguous: r.ambiguous as c_int,
        };
        // SAFETY: the caller provides storage for one SkFilled when non-NULL.
        unsafe { write_optional(out_report, report) };
        into_handle(filled, m.report.clone(), out_mesh);
        Ok(())
    })
}

/// A new handle with boundary loops of at most `max_edges` edges closed: a
/// triangle hole by one face, a longer one by a fan around a vertex at its
/// centroid, whatever their area (`sk_mesh_fill_holes_with` has refined
/// patches and an area limit). The new vertices and faces are appended (input ids kept; the new
/// faces' `sk_mesh_face_origin` is 0xFFFFFFFF). `*out_holes` (may be NULL)
/// gets the number of holes closed. A non-manifold mesh comes back unchanged
/// (split it first). Free the result with `sk_mesh_free`.
#[no_mangle]
pub unsafe extern "C" fn sk_mesh_fill_holes(
    mesh: *const SkMesh,
    max_edges: usize,
    out_mesh: *mut *mut SkMesh,
    out_holes: *mut usize,
) -> c_int {
    guard(|| {
        reset_out(out_mesh, "out_mesh")?;
        let m = mesh_ref(mesh)?;
        let (filled, r) = slicekit_core::mesh::fill_holes(&m.mesh, &m.topo, max_edges);
        // SAFETY: the caller provides storage for one value when non-NULL.
        unsafe { write_optional(out_holes, r.holes) };
        into_handle(filled, m.report.clone(), out_mesh);
        Ok(())
    })
}
