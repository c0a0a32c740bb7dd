//! Hierarchical segmentation: a result handle with per-level labels and the
//! part tree as JSON.

use crate::error::*;
use crate::mesh::mesh_ref;
use crate::msp::{with_progress, SkProgressFn};
use crate::SkMesh;
use slicekit_core::segment;
use std::ffi::{c_char, c_int, c_void, CString};

/// Parameters of `sk_segment`. Initialise with `sk_segment_params_default()`.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct SkSegmentParams {
    /// `sizeof(SkSegmentParams)`, set by the initialiser.
    pub struct_size: u32,
    /// Levels of the hierarchy, 1..=8 (default 3).
    pub levels: u32,
    /// Do not add a level with more parts than this; 0 = no limit (default).
    pub max_parts: u32,
    /// Area fraction above the gradient threshold (default 0.25).
    pub area_fraction: f64,
    /// Parts below this fraction of the area merge into a neighbour (default 0.005).
    pub min_part: f64,
    /// Gradient radius in mean edge lengths (default 3).
    pub radius: f64,
    /// Nonzero: drop boundaries below the largest salience gap (default 0).
    pub salience_gap: c_int,
    pub progress: SkProgressFn,
    pub progress_user: *mut c_void,
}

/// A segmentation result (opaque): levels of per-face labels and the part tree.
pub struct SkSegmentation {
    seg: segment::Segmentation,
    tree_json: CString,
}

/// Defaults of `SkSegmentParams`.
#[no_mangle]
pub extern "C" fn sk_segment_params_default() -> SkSegmentParams {
    let d = segment::Params::default();
    SkSegmentParams {
        struct_size: std::mem::size_of::<SkSegmentParams>() as u32,
        levels: d.levels as u32,
        max_parts: 0,
        area_fraction: d.area_fraction,
        min_part: d.min_part,
        radius: d.radius,
        salience_gap: d.salience_gap as c_int,
        progress: None,
        progress_user: std::ptr::null_mut(),
    }
}

fn seg_ref<'a>(s: *const SkSegmentation) -> Result<&'a SkSegmentation, Error> {
    non_null(s, "segmentation")?;
    // SAFETY: non-NULL and, by contract, a live handle from sk_segment; only read.
    Ok(unsafe { &*s })
}

/// Segments a manifold mesh (MSP included). On success `*out` owns a new
/// handle: free it with `sk_segmentation_free`.
#[no_mangle]
pub unsafe extern "C" fn sk_segment(
    mesh: *const SkMesh,
    params: *const SkSegmentParams,
    out: *mut *mut SkSegmentation,
) -> c_int {
    guard(|| {
        reset_out(out, "out")?;
        let m = mesh_ref(mesh)?;
        let p = crate::msp::read_params(
            params,
            sk_segment_params_default(),
            "SkSegmentParams",
            |d| d.struct_size,
        )?;
        let core = segment::Params {
            levels: p.levels as usize,
            max_parts: if p.max_parts == 0 {
                None
            } else {
                Some(p.max_parts as usize)
            },
            area_fraction: p.area_fraction,
            min_part: p.min_part,
            radius: p.radius,
            salience_gap: p.salience_gap != 0,
            ..Default::default()
        };
        let seg = with_progress(p.progress, p.progress_user, |prog| {
            segment::segment_with_progress(&m.mesh, &m.topo, None, &core, prog)
        })
        .map_err(|e| match e {
            segment::SegError::Mesh(e) => Error::from(e),
            segment::SegError::Msp(e) => Error::from(e),
            segment::SegError::InvalidParams(s) => Error::new(SK_ERR_INVALID_ARGUMENT, s),
            segment::SegError::Cancelled => {
                Error::new(SK_ERR_CANCELLED, "cancelled by the progress callback")
            }
        })?;
        let json = slicekit_core::io::json_string(&seg.tree);
        let tree_json = CString::new(json)
            .map_err(|_| Error::new(SK_ERR_INTERNAL, "tree JSON has a NUL byte"))?;
        let h = Box::new(SkSegmentation { seg, tree_json });
        // SAFETY: checked non-NULL above.
        unsafe { *out = Box::into_raw(h) };
        Ok(())
    })
}

/// Frees a segmentation. NULL is a no-op.
#[no_mangle]
pub unsafe extern "C" fn sk_segmentation_free(seg: *mut SkSegmentation) {
    free_box(seg)
}

/// Number of levels (0 for NULL).
#[no_mangle]
pub unsafe extern "C" fn sk_segmentation_level_count(seg: *const SkSegmentation) -> usize {
    seg_ref(seg).map_or(0, |s| s.seg.levels.len())
}

/// Number of parts at `level` (0-based; 0 for NULL or a level out of range).
#[no_mangle]
pub unsafe extern "C" fn sk_segmentation_part_count(
    seg: *const SkSegmentation,
    level: usize,
) -> usize {
    seg_ref(seg)
        .ok()
        .filter(|s| level < s.seg.levels.len())
        .map_or(0, |s| s.seg.parts(level))
}

/// Labels (0..parts−1) of every face at `level` into `out[0..out_len]`;
/// `out_len` must equal the face count.
#[no_mangle]
pub unsafe extern "C" fn sk_segmentation_labels(
    seg: *const SkSegmentation,
    level: usize,
    out: *mut u32,
    out_len: usize,
) -> c_int {
    guard(|| {
        let s = seg_ref(seg)?;
        non_null(out, "out")?;
        let Some(labels) = s.seg.levels.get(level) else {
            return Err(Error::new(
                SK_ERR_INVALID_ARGUMENT,
                format!("level {level} ≥ level count {}", s.seg.levels.len()),
            ));
        };
        if out_len != labels.len() {
            return Err(Error::new(
                SK_ERR_INVALID_ARGUMENT,
                format!(
                    "out_len is {out_len}, but the mesh has {} faces",
                    labels.len()
                ),
            ));
        }
        // SAFETY: non-NULL, and the caller provides out_len (= face count) values.
        unsafe { std::slice::from_raw_parts_mut(out, out_len) }.copy_from_slice(labels);
        Ok(())
    })
}

/// The part tree as a JSON array of {label, level, parent, faces, area, rmsp,
/// salience} (parent = index into the array or null). Owned by the handle.
#[no_mangle]
pub unsafe extern "C" fn sk_segmentation_tree_json(seg: *const SkSegmentation) -> *const c_char {
    seg_ref(seg).map_or(c"".as_ptr(), |s| s.tree_json.as_ptr())
}
