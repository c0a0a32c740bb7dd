//! Curve skeletons: a result handle with nodes, edges, the vertex → node map
//! and the branches.

use crate::error::*;
use crate::mesh::mesh_ref;
use crate::msp::{read_params, with_progress, SkProgressFn};
use crate::SkMesh;
use slicekit_core::skeleton;
use std::ffi::{c_char, c_int, c_void, CString};

/// Parameters of `sk_skeleton`. Initialise with `sk_skeleton_params_default()`.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct SkSkeletonParams {
    /// `sizeof(SkSkeletonParams)`, set by the initialiser.
    pub struct_size: u32,
    /// Branch-removal salience threshold (Eq. 5.6); 0 keeps every vertex (default 2000).
    pub salience: f64,
    /// Nonzero: path smoothing after each swap (default 0).
    pub smoothing: c_int,
    /// Nonzero: retrace the tree chains along the surface and smooth them —
    /// clean curves instead of zigzagging chords, same topology (default 0).
    pub retrace: c_int,
    /// Chord deferral: a flip whose new edge is longer than this many times
    /// the sum of its ends' ball radii waits behind every other swap, and a
    /// free triangle is collapsed first; 0 = the thesis's order only
    /// (default 1).
    pub chord: f64,
    /// Dense nodes: the fraction of the pruned nodes along each kept edge
    /// put back on it, in (0, 1] (default 0.25: a node for about four
    /// surface vertices).
    pub node_fraction: f64,
    /// Junctions closer than this many ball radii along the skeleton become
    /// one junction (no branch of almost no length between them), in
    /// [0, 10]; 0 = never (default 0.2; ABI version 5).
    pub merge_junctions: f64,
    /// Nonzero: keep this many tips instead of using `salience` — branches
    /// are removed least salient first until `tips` are left (default 0;
    /// ABI version 6).
    pub tips: u32,
    /// Nonzero: one branch per limb of the segmentation (body + limbs, as
    /// `sk_segment`'s level 1) instead of `salience` and `tips` — the same
    /// tip count in every pose of a shape whose limbs the segmentation
    /// finds; the segmentation runs beside the degeneration, and the
    /// skeleton takes 1.1–1.6× as long (default 0; ABI version 7).
    pub parts: c_int,
    pub progress: SkProgressFn,
    pub progress_user: *mut c_void,
}

/// A skeleton (opaque).
pub struct SkSkeleton {
    sk: skeleton::Skeleton,
    branches_json: CString,
}

/// Defaults of `SkSkeletonParams`.
#[no_mangle]
pub extern "C" fn sk_skeleton_params_default() -> SkSkeletonParams {
    let d = skeleton::Params::default();
    SkSkeletonParams {
        struct_size: std::mem::size_of::<SkSkeletonParams>() as u32,
        salience: d.salience,
        smoothing: d.smoothing as c_int,
        retrace: d.retrace as c_int,
        chord: d.chord,
        node_fraction: d.node_fraction,
        merge_junctions: d.merge_junctions,
        tips: d.tips as u32,
        parts: d.parts as c_int,
        progress: None,
        progress_user: std::ptr::null_mut(),
    }
}

fn sk_ref<'a>(s: *const SkSkeleton) -> Result<&'a SkSkeleton, Error> {
    non_null(s, "skeleton")?;
    // SAFETY: non-NULL and, by contract, a live handle from sk_skeleton; only read.
    Ok(unsafe { &*s })
}

/// The curve skeleton of a closed manifold mesh (MSP included). On success
/// `*out` owns a new handle: free it with `sk_skeleton_free`.
#[no_mangle]
pub unsafe extern "C" fn sk_skeleton(
    mesh: *const SkMesh,
    params: *const SkSkeletonParams,
    out: *mut *mut SkSkeleton,
) -> c_int {
    guard(|| {
        reset_out(out, "out")?;
        let m = mesh_ref(mesh)?;
        let p = read_params(
            params,
            sk_skeleton_params_default(),
            "SkSkeletonParams",
            |d| d.struct_size,
        )?;
        let core = skeleton::Params {
            salience: p.salience,
            smoothing: p.smoothing != 0,
            retrace: p.retrace != 0,
            chord: p.chord,
            node_fraction: p.node_fraction,
            merge_junctions: p.merge_junctions,
            tips: p.tips as usize,
            parts: p.parts != 0,
            ..Default::default()
        };
        let sk = with_progress(p.progress, p.progress_user, |prog| {
            skeleton::skeletonize(&m.mesh, &m.topo, &core, prog)
        })
        .map_err(error)?;
        hand_out(sk, out)
    })
}

fn error(e: skeleton::SkeletonError) -> Error {
    match e {
        skeleton::SkeletonError::Mesh(e) => Error::from(e),
        skeleton::SkeletonError::Msp(e) => Error::from(e),
        skeleton::SkeletonError::Input(s) => Error::new(SK_ERR_INVALID_ARGUMENT, s),
        skeleton::SkeletonError::Internal(s) => Error::new(SK_ERR_INTERNAL, s),
        skeleton::SkeletonError::Cancelled => {
            Error::new(SK_ERR_CANCELLED, "cancelled by the progress callback")
        }
    }
}

/// Boxes `sk` into `*out` (checked non-NULL by the caller's `reset_out`).
fn hand_out(sk: skeleton::Skeleton, out: *mut *mut SkSkeleton) -> Result<(), Error> {
    let json = slicekit_core::io::json_string(&sk.branches);
    let branches_json = CString::new(json)
        .map_err(|_| Error::new(SK_ERR_INTERNAL, "branch JSON has a NUL byte"))?;
    // SAFETY: `out` was checked non-NULL (and reset) by the caller.
    unsafe { *out = Box::into_raw(Box::new(SkSkeleton { sk, branches_json })) };
    Ok(())
}

/// A skeleton from its JSON (`slicekit skeleton -o`: `nodes` with `p`, `r`,
/// `msp`; `edges`; `vertex_to_node`; `branches`), checked against a mesh of
/// `n_vertices` vertices: every index in range, finite values. `*out` owns
/// a new handle: free it with `sk_skeleton_free`.
#[no_mangle]
pub unsafe extern "C" fn sk_skeleton_from_json(
    json: *const c_char,
    n_vertices: usize,
    out: *mut *mut SkSkeleton,
) -> c_int {
    guard(|| {
        reset_out(out, "out")?;
        non_null(json, "json")?;
        // SAFETY: non-NULL and, by contract, a NUL-terminated string.
        let text = unsafe { std::ffi::CStr::from_ptr(json) }
            .to_str()
            .map_err(|_| Error::new(SK_ERR_INVALID_ARGUMENT, "json is not UTF-8"))?;
        let sk = skeleton::transfer::from_json(text, n_vertices).map_err(error)?;
        hand_out(sk, out)
    })
}

/// What `sk_skeleton_transfer` did: how many nodes it carried by the slice
/// around them, by the rotation of their surface region, or by its
/// centroid's move alone.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct SkTransferReport {
    pub sliced: usize,
    pub fitted: usize,
    pub translated: usize,
}

/// The skeleton `reference` of mesh `from`, carried to `to`, another pose of
/// the same mesh (the same vertices and faces): the same nodes, edges,
/// branches and vertex → node map, each node moved with the slice of the
/// surface around it. `report` may be NULL. `*out` owns a new handle: free
/// it with `sk_skeleton_free`.
#[no_mangle]
pub unsafe extern "C" fn sk_skeleton_transfer(
    reference: *const SkSkeleton,
    from: *const SkMesh,
    to: *const SkMesh,
    report: *mut SkTransferReport,
    out: *mut *mut SkSkeleton,
) -> c_int {
    guard(|| {
        reset_out(out, "out")?;
        let r = sk_ref(reference)?;
        let (a, b) = (mesh_ref(from)?, mesh_ref(to)?);
        let (sk, rep) = skeleton::transfer::transfer(
            &r.sk,
            &a.mesh,
            &b.mesh,
            &skeleton::transfer::Params::default(),
        )
        .map_err(error)?;
        if !report.is_null() {
            // SAFETY: non-NULL; by contract it points to one SkTransferReport.
            unsafe {
                *report = SkTransferReport {
                    sliced: rep.sliced,
                    fitted: rep.fitted,
                    translated: rep.translated,
                }
            };
        }
        hand_out(sk, out)
    })
}

/// Frees a skeleton. NULL is a no-op.
#[no_mangle]
pub unsafe extern "C" fn sk_skeleton_free(s: *mut SkSkeleton) {
    free_box(s)
}

/// Number of nodes (0 for NULL).
#[no_mangle]
pub unsafe extern "C" fn sk_skeleton_node_count(s: *const SkSkeleton) -> usize {
    sk_ref(s).map_or(0, |s| s.sk.nodes.len())
}

/// Number of edges (0 for NULL).
#[no_mangle]
pub unsafe extern "C" fn sk_skeleton_edge_count(s: *const SkSkeleton) -> usize {
    sk_ref(s).map_or(0, |s| s.sk.edges.len())
}

/// Node positions (`3·n`), radii and MSP (`n` each; either may be NULL);
/// `n` must equal the node count.
#[no_mangle]
pub unsafe extern "C" fn sk_skeleton_nodes(
    s: *const SkSkeleton,
    out_positions: *mut f64,
    out_radius: *mut f64,
    out_msp: *mut f64,
    n: usize,
) -> c_int {
    guard(|| {
        let s = sk_ref(s)?;
        non_null(out_positions, "out_positions")?;
        if n != s.sk.nodes.len() {
            return Err(Error::new(
                SK_ERR_INVALID_ARGUMENT,
                format!("n is {n}, but the skeleton has {} nodes", s.sk.nodes.len()),
            ));
        }
        // SAFETY: non-NULL; the caller provides 3·n doubles.
        let pos = unsafe { std::slice::from_raw_parts_mut(out_positions, 3 * n) };
        for (i, node) in s.sk.nodes.iter().enumerate() {
            pos[3 * i..3 * i + 3].copy_from_slice(&node.p);
        }
        if !out_radius.is_null() {
            // SAFETY: non-NULL; the caller provides n doubles.
            let r = unsafe { std::slice::from_raw_parts_mut(out_radius, n) };
            for (x, node) in r.iter_mut().zip(&s.sk.nodes) {
                *x = node.r;
            }
        }
        if !out_msp.is_null() {
            // SAFETY: non-NULL; the caller provides n doubles.
            let r = unsafe { std::slice::from_raw_parts_mut(out_msp, n) };
            for (x, node) in r.iter_mut().zip(&s.sk.nodes) {
                *x = node.msp;
            }
        }
        Ok(())
    })
}

/// Edges as node-id pairs into `out[0..out_len]`, `out_len` = 2 × edge count.
#[no_mangle]
pub unsafe extern "C" fn sk_skeleton_edges(
    s: *const SkSkeleton,
    out: *mut u32,
    out_len: usize,
) -> c_int {
    guard(|| {
        let s = sk_ref(s)?;
        let e = &s.sk.edges;
        copy_out(
            out,
            out_len,
            2 * e.len(),
            e.iter().flatten().copied(),
            "2 × edges",
        )
    })
}

/// The node of every surface vertex, `out_len` = the mesh's vertex count.
#[no_mangle]
pub unsafe extern "C" fn sk_skeleton_vertex_to_node(
    s: *const SkSkeleton,
    out: *mut u32,
    out_len: usize,
) -> c_int {
    guard(|| {
        let s = sk_ref(s)?;
        copy_out(
            out,
            out_len,
            s.sk.vertex_to_node.len(),
            s.sk.vertex_to_node.iter().copied(),
            "the mesh's vertex count",
        )
    })
}

/// Each node's branch, an index into the branches of
/// `sk_skeleton_branches_json`, or -1 for a junction (a node of degree 3 or
/// more, which ends several branches) and for a node on no branch; `out_len`
/// = the node count. With `sk_skeleton_vertex_to_node`, every branch's region
/// on the surface.
#[no_mangle]
pub unsafe extern "C" fn sk_skeleton_node_branches(
    s: *const SkSkeleton,
    out: *mut i32,
    out_len: usize,
) -> c_int {
    guard(|| {
        let s = sk_ref(s)?;
        let b = s.sk.node_branches();
        copy_out(out, out_len, b.len(), b.iter().copied(), "the node count")
    })
}

/// Branches (junction–junction and junction–tip chains of node ids) as a
/// JSON array of arrays. Owned by the handle.
#[no_mangle]
pub unsafe extern "C" fn sk_skeleton_branches_json(s: *const SkSkeleton) -> *const c_char {
    sk_ref(s).map_or(c"".as_ptr(), |s| s.branches_json.as_ptr())
}
