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
    /// MSP slice planes per vertex, 1..=64 (default 8).
    pub slices: u32,
    /// When the finest level has fewer than 3 parts, rebuild with this area
    /// fraction; 0 = never (default 0.30).
    pub retry_area_fraction: f64,
    /// Adjacent parts whose mean MSP differ by less than this fraction merge;
    /// 0 = never (default 0.03).
    pub min_thickness_step: f64,
    /// Nonzero: segment the refined MSP (Eq. 3.3–3.4), about 1.5× the time (default 0).
    pub refined_msp: c_int,
    /// Parts narrower than this many mean edge lengths join a neighbour;
    /// 0 = never (default 2).
    pub min_part_width: f64,
    /// Parts whose shared boundary is less concave than this (mean dihedral,
    /// degrees) merge; 0 = never (default 3).
    pub min_boundary_concavity_deg: f64,
    /// … except parts whose mean MSP differ by at least this fraction; 0 = no
    /// exception (default 0.5).
    pub keep_thickness_step: f64,
    /// Nonzero: a region that separates nothing is closed along the minimum
    /// slice of its thinnest vertex (default 1).
    pub slice_closing: c_int,
    /// Level 1 = the finest level's parts merged below this thickness step
    /// (tips kept); 0 = level 1 as split top-down (default 0.25).
    pub coarse_step: f64,
    /// Nonzero: level 1 as a core (the body) and its limbs (default 1).
    pub core_and_limbs: c_int,
    /// Level 1's boundaries from the levels built at this larger area
    /// fraction and 0.05 above it; 0 = from the finest level (default 0.35).
    pub coarse_area_fraction: f64,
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
        slices: d.slices as u32,
        retry_area_fraction: d.retry_area_fraction.unwrap_or(0.0),
        min_thickness_step: d.min_thickness_step,
        refined_msp: d.refined_msp as c_int,
        min_part_width: d.min_part_width,
        min_boundary_concavity_deg: d.min_boundary_concavity_deg,
        keep_thickness_step: d.keep_thickness_step,
        slice_closing: d.slice_closing as c_int,
        coarse_step: d.coarse_step,
        core_and_limbs: d.core_and_limbs as c_int,
        coarse_area_fraction: d.coarse_area_fraction,
        progress: None,
        progress_user: std::ptr::null_mut(),
    }
}

fn seg_ref<'a>(s: *const SkSegmentation) -> Result<&'a SkSegmentation, Error> {
    non_null(s, "segmentation")?;
    // SAFETY: non-NULL and, by contract, a live handle from sk_segment; only read.
    Ok(unsafe { &*s })
}

/// The core's parameters from the C struct (the fields map one to one;
/// `max_parts` 0 and `retry_area_fraction` 0 mean off).
fn core_params(p: &SkSegmentParams) -> segment::Params {
    segment::Params {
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
        slices: p.slices as usize,
        // NaN is passed on as Some(NaN): the core rejects it.
        retry_area_fraction: if p.retry_area_fraction == 0.0 {
            None
        } else {
            Some(p.retry_area_fraction)
        },
        min_thickness_step: p.min_thickness_step,
        refined_msp: p.refined_msp != 0,
        min_part_width: p.min_part_width,
        min_boundary_concavity_deg: p.min_boundary_concavity_deg,
        keep_thickness_step: p.keep_thickness_step,
        slice_closing: p.slice_closing != 0,
        coarse_step: p.coarse_step,
        core_and_limbs: p.core_and_limbs != 0,
        coarse_area_fraction: p.coarse_area_fraction,
    }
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
        let core = core_params(&p);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_every_field_reach_the_core() {
        let d = sk_segment_params_default();
        assert_eq!(core_params(&d), segment::Params::default());
        let mut p = d;
        p.levels = 2;
        p.max_parts = 9;
        p.area_fraction = 0.2;
        p.min_part = 0.01;
        p.radius = 4.0;
        p.salience_gap = 1;
        p.slices = 12;
        p.retry_area_fraction = 0.0;
        p.min_thickness_step = 0.05;
        p.refined_msp = 1;
        p.min_part_width = 1.5;
        p.min_boundary_concavity_deg = 2.0;
        p.keep_thickness_step = 0.4;
        p.slice_closing = 0;
        p.coarse_step = 0.3;
        p.core_and_limbs = 0;
        p.coarse_area_fraction = 0.4;
        let want = segment::Params {
            levels: 2,
            max_parts: Some(9),
            area_fraction: 0.2,
            min_part: 0.01,
            radius: 4.0,
            salience_gap: true,
            slices: 12,
            retry_area_fraction: None,
            min_thickness_step: 0.05,
            refined_msp: true,
            min_part_width: 1.5,
            min_boundary_concavity_deg: 2.0,
            keep_thickness_step: 0.4,
            slice_closing: false,
            coarse_step: 0.3,
            core_and_limbs: false,
            coarse_area_fraction: 0.4,
        };
        assert_eq!(core_params(&p), want);
    }
}
