//! User-controllable simplification: the progressive mesh as a handle that
//! lives across calls (build once, extract many times), weighting schemes,
//! local refinement, and a binary save/load.

use crate::error::*;
use crate::mesh::mesh_ref;
use crate::msp::{read_params, with_progress, SkProgressFn};
use crate::SkMesh;
use slicekit_core::mesh::{Mesh, Topology};
use slicekit_core::simplify::{
    self, refine::ActiveCut, Extracted, Input, Metric, Schedule, Sequence, SimplifyError,
};
use std::ffi::{c_char, c_int, c_void, CStr};

/// No weighting.
pub const SK_SCHEME_NONE: c_int = 0;
/// A region weighted by `omega` (thesis Eq. 6.1–6.2).
pub const SK_SCHEME_UNIFORM: c_int = 1;
/// Per-vertex weights through the vertex hierarchy (Eq. 6.3).
pub const SK_SCHEME_NONUNIFORM: c_int = 2;
/// Baseline: quadrics multiplied by the weights (Kho & Garland 2003).
pub const SK_SCHEME_KHO_GARLAND: c_int = 3;
/// Uniform scheme: exactly round(ω·n) region vertices at the target.
pub const SK_SCHEDULE_EXACT: c_int = 0;
/// Uniform scheme: one sequence for every size (≈ ω·n).
pub const SK_SCHEDULE_ALL: c_int = 1;

/// Parameters of `sk_pm_build`.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct SkPmParams {
    /// `sizeof(SkPmParams)`, set by the initialiser.
    pub struct_size: u32,
    /// 0: QEM on positions (default); 1: position + UV quadric (needs `uvs`).
    pub metric: c_int,
    /// Nonzero: never move or remove boundary vertices (default 0).
    pub preserve_boundary: c_int,
    pub progress: SkProgressFn,
    pub progress_user: *mut c_void,
}

/// Parameters of `sk_pm_extract`.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct SkPmExtractParams {
    /// `sizeof(SkPmExtractParams)`, set by the initialiser.
    pub struct_size: u32,
    /// Target face count (required, ≥ 1).
    pub target_faces: usize,
    /// `SK_SCHEME_*` (default `SK_SCHEME_NONE`).
    pub scheme: c_int,
    /// `SK_SCHEDULE_*` for the uniform scheme (default exact).
    pub schedule: c_int,
    /// Nonuniform / Kho–Garland: one weight ≥ 1 per vertex (`weights_len` = vertex count).
    pub weights: *const f64,
    pub weights_len: usize,
    /// Uniform / Kho–Garland: the region's vertex indices and its weight.
    pub region: *const u32,
    pub region_len: usize,
    pub omega: f64,
    pub progress: SkProgressFn,
    pub progress_user: *mut c_void,
}

/// A progressive mesh (opaque): the complete collapse sequence, and the
/// input it came from (needed by the weighting schemes).
pub struct SkPm {
    seq: Sequence,
    input: Option<(Mesh, Topology)>,
    uvs: Option<Vec<f64>>,
    params: simplify::Params,
}

/// A mesh taken from a progressive mesh (opaque).
pub struct SkPmMesh {
    ex: Extracted,
}

#[no_mangle]
pub extern "C" fn sk_pm_params_default() -> SkPmParams {
    SkPmParams {
        struct_size: std::mem::size_of::<SkPmParams>() as u32,
        metric: 0,
        preserve_boundary: 0,
        progress: None,
        progress_user: std::ptr::null_mut(),
    }
}

#[no_mangle]
pub extern "C" fn sk_pm_extract_params_default() -> SkPmExtractParams {
    SkPmExtractParams {
        struct_size: std::mem::size_of::<SkPmExtractParams>() as u32,
        target_faces: 0,
        scheme: SK_SCHEME_NONE,
        schedule: SK_SCHEDULE_EXACT,
        weights: std::ptr::null(),
        weights_len: 0,
        region: std::ptr::null(),
        region_len: 0,
        omega: 1.0,
        progress: None,
        progress_user: std::ptr::null_mut(),
    }
}

impl From<SimplifyError> for Error {
    fn from(e: SimplifyError) -> Self {
        let code = match e {
            SimplifyError::NotManifold(_) => SK_ERR_NON_MANIFOLD,
            SimplifyError::Params(_) => SK_ERR_INVALID_ARGUMENT,
            SimplifyError::Cancelled => SK_ERR_CANCELLED,
        };
        Error::new(code, e.to_string())
    }
}

fn pm_ref<'a>(p: *const SkPm) -> Result<&'a SkPm, Error> {
    non_null(p, "pm")?;
    // SAFETY: non-NULL and, by contract, a live handle from sk_pm_build/sk_pm_load; only read.
    Ok(unsafe { &*p })
}

fn pmm_ref<'a>(p: *const SkPmMesh) -> Result<&'a SkPmMesh, Error> {
    non_null(p, "pm mesh")?;
    // SAFETY: non-NULL and, by contract, a live handle from sk_pm_extract/sk_pm_refine; only read.
    Ok(unsafe { &*p })
}

/// `n` values from a caller pointer (NULL only when `n` is 0).
fn slice<'a, T>(p: *const T, n: usize, name: &str) -> Result<&'a [T], Error> {
    if n == 0 {
        return Ok(&[]);
    }
    non_null(p, name)?;
    // SAFETY: non-NULL; the caller provides n values.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// Builds the complete progressive mesh of a manifold mesh (the expensive
/// step). `uvs`: 2 values per vertex (`uv_len` = 2·vertices) or NULL/0; the
/// attribute metric needs them. Free the handle with `sk_pm_free`.
#[no_mangle]
pub unsafe extern "C" fn sk_pm_build(
    mesh: *const SkMesh,
    params: *const SkPmParams,
    uvs: *const f64,
    uv_len: usize,
    out: *mut *mut SkPm,
) -> c_int {
    guard(|| {
        reset_out(out, "out")?;
        let m = mesh_ref(mesh)?;
        let p = read_params(params, sk_pm_params_default(), "SkPmParams", |d| {
            d.struct_size
        })?;
        let uv = slice(uvs, uv_len, "uvs")?;
        if !uv.is_empty() && uv.len() != 2 * m.mesh.n_vertices() {
            return Err(Error::new(
                SK_ERR_INVALID_ARGUMENT,
                format!(
                    "uv_len is {}, expected 2 × {} vertices",
                    uv.len(),
                    m.mesh.n_vertices()
                ),
            ));
        }
        let core = simplify::Params {
            metric: match p.metric {
                0 => Metric::Qem,
                1 => Metric::Attr,
                x => {
                    return Err(Error::new(
                        SK_ERR_INVALID_ARGUMENT,
                        format!("metric {x}: use 0 (QEM) or 1 (attr)"),
                    ))
                }
            },
            preserve_boundary: p.preserve_boundary != 0,
            ..Default::default()
        };
        let uvs = (!uv.is_empty()).then(|| uv.to_vec());
        let mut input = Input::new(&m.mesh, &m.topo);
        if let Some(u) = &uvs {
            input = input.with_attributes(u, 2);
        }
        let seq = with_progress(p.progress, p.progress_user, |prog| {
            simplify::build(&input, &core, prog)
        })?;
        let h = SkPm {
            seq,
            input: Some((m.mesh.clone(), m.topo.clone())),
            uvs,
            params: core,
        };
        // SAFETY: checked non-NULL above.
        unsafe { *out = Box::into_raw(Box::new(h)) };
        Ok(())
    })
}

/// Frees a progressive mesh. NULL is a no-op.
#[no_mangle]
pub unsafe extern "C" fn sk_pm_free(pm: *mut SkPm) {
    free_box(pm)
}

/// Number of collapses in the sequence (0 for NULL).
#[no_mangle]
pub unsafe extern "C" fn sk_pm_collapse_count(pm: *const SkPm) -> usize {
    pm_ref(pm).map_or(0, |p| p.seq.len())
}

fn region_mask(region: &[u32], nv: usize) -> Result<Vec<bool>, Error> {
    let mut r = vec![false; nv];
    for &v in region {
        if v as usize >= nv {
            return Err(Error::new(
                SK_ERR_INVALID_ARGUMENT,
                format!("region vertex {v} ≥ vertex count {nv}"),
            ));
        }
        r[v as usize] = true;
    }
    Ok(r)
}

/// The mesh at `target_faces`, unweighted (a cheap re-extraction) or under a
/// weighting scheme (a re-run of the simplification). Free the result with
/// `sk_pm_mesh_free`.
#[no_mangle]
pub unsafe extern "C" fn sk_pm_extract(
    pm: *const SkPm,
    params: *const SkPmExtractParams,
    out: *mut *mut SkPmMesh,
) -> c_int {
    guard(|| {
        reset_out(out, "out")?;
        let pm = pm_ref(pm)?;
        non_null(params, "params")?;
        let p = read_params(
            params,
            sk_pm_extract_params_default(),
            "SkPmExtractParams",
            |d| d.struct_size,
        )?;
        if p.target_faces == 0 {
            return Err(Error::new(
                SK_ERR_INVALID_ARGUMENT,
                "target_faces must be ≥ 1",
            ));
        }
        let ex = if p.scheme == SK_SCHEME_NONE {
            pm.seq.extract(pm.seq.steps_for_faces(p.target_faces))
        } else {
            let Some((mesh, topo)) = &pm.input else {
                return Err(Error::new(
                    SK_ERR_INVALID_ARGUMENT,
                    "weighting needs the original mesh: pass it to sk_pm_load",
                ));
            };
            let nv = mesh.n_vertices();
            let mut input = Input::new(mesh, topo);
            if let Some(u) = &pm.uvs {
                input = input.with_attributes(u, 2);
            }
            let region = slice(p.region, p.region_len, "region")?;
            let weights = slice(p.weights, p.weights_len, "weights")?;
            let seq = with_progress(
                p.progress,
                p.progress_user,
                |prog| -> Result<Sequence, Error> {
                    Ok(match p.scheme {
                        SK_SCHEME_UNIFORM => {
                            let r = region_mask(region, nv)?;
                            let schedule = match p.schedule {
                                SK_SCHEDULE_EXACT => Schedule::Exact {
                                    faces: p.target_faces,
                                },
                                SK_SCHEDULE_ALL => Schedule::AllResolutions,
                                x => {
                                    return Err(Error::new(
                                        SK_ERR_INVALID_ARGUMENT,
                                        format!(
                                        "schedule {x}: use SK_SCHEDULE_EXACT or SK_SCHEDULE_ALL"
                                    ),
                                    ))
                                }
                            };
                            simplify::uniform(
                                &input, &pm.params, &pm.seq, &r, p.omega, schedule, prog,
                            )?
                            .0
                        }
                        SK_SCHEME_NONUNIFORM => {
                            simplify::nonuniform(&input, &pm.params, &pm.seq, weights, prog)?
                        }
                        SK_SCHEME_KHO_GARLAND => {
                            let w: Vec<f64> = if weights.is_empty() {
                                let r = region_mask(region, nv)?;
                                r.iter().map(|&x| if x { p.omega } else { 1.0 }).collect()
                            } else {
                                weights.to_vec()
                            };
                            simplify::kho_garland(&input, &pm.params, &w, prog)?
                        }
                        x => {
                            return Err(Error::new(
                                SK_ERR_INVALID_ARGUMENT,
                                format!("scheme {x}: use an SK_SCHEME_* value"),
                            ))
                        }
                    })
                },
            )?;
            seq.extract(seq.steps_for_faces(p.target_faces))
        };
        // SAFETY: checked non-NULL above.
        unsafe { *out = Box::into_raw(Box::new(SkPmMesh { ex })) };
        Ok(())
    })
}

/// Local refinement (thesis §6.5): the mesh at `target_faces`, then up to
/// `splits` vertex splits at the selected original vertices, keeping the
/// face count by collapsing elsewhere.
#[no_mangle]
pub unsafe extern "C" fn sk_pm_refine(
    pm: *const SkPm,
    target_faces: usize,
    selected: *const u32,
    n_selected: usize,
    splits: usize,
    out: *mut *mut SkPmMesh,
) -> c_int {
    guard(|| {
        reset_out(out, "out")?;
        let pm = pm_ref(pm)?;
        if target_faces == 0 {
            return Err(Error::new(
                SK_ERR_INVALID_ARGUMENT,
                "target_faces must be ≥ 1",
            ));
        }
        let sel = slice(selected, n_selected, "selected")?;
        let nv = pm.seq.n_vertices();
        if let Some(&v) = sel.iter().find(|&&v| v as usize >= nv) {
            return Err(Error::new(
                SK_ERR_INVALID_ARGUMENT,
                format!("selected vertex {v} ≥ vertex count {nv}"),
            ));
        }
        let mut cut = ActiveCut::new(&pm.seq, pm.seq.steps_for_faces(target_faces));
        cut.refine(sel, splits);
        let ex = cut.extract();
        // SAFETY: checked non-NULL above.
        unsafe { *out = Box::into_raw(Box::new(SkPmMesh { ex })) };
        Ok(())
    })
}

fn path_arg(path: *const c_char) -> Result<std::path::PathBuf, Error> {
    non_null(path, "path")?;
    // SAFETY: non-NULL; by contract a NUL-terminated string.
    let s = unsafe { CStr::from_ptr(path) }
        .to_str()
        .map_err(|_| Error::new(SK_ERR_INVALID_ARGUMENT, "path is not UTF-8"))?;
    Ok(std::path::PathBuf::from(s))
}

/// Saves the sequence (compact binary) to `path`, atomically.
#[no_mangle]
pub unsafe extern "C" fn sk_pm_save(pm: *const SkPm, path: *const c_char) -> c_int {
    guard(|| {
        let pm = pm_ref(pm)?;
        let p = path_arg(path)?;
        slicekit_core::io::write_atomic(&p, &pm.seq.to_bytes())
            .map_err(|e| Error::new(SK_ERR_IO, e.to_string()))
    })
}

/// Loads a sequence saved by `sk_pm_save`. `mesh` (may be NULL) is the
/// original mesh, needed for weighting; it must be the mesh the sequence
/// was built from.
#[no_mangle]
pub unsafe extern "C" fn sk_pm_load(
    path: *const c_char,
    mesh: *const SkMesh,
    out: *mut *mut SkPm,
) -> c_int {
    guard(|| {
        reset_out(out, "out")?;
        let p = path_arg(path)?;
        let bytes = std::fs::read(&p)
            .map_err(|e| Error::new(SK_ERR_IO, format!("{}: {e}", p.display())))?;
        let seq = Sequence::from_bytes(&bytes)
            .map_err(|e| Error::new(SK_ERR_IO, format!("{}: {e}", p.display())))?;
        let input = if mesh.is_null() {
            None
        } else {
            let m = mesh_ref(mesh)?;
            if !simplify::is_sequence_of(&seq, &m.mesh, &m.topo) {
                return Err(Error::new(
                    SK_ERR_INVALID_ARGUMENT,
                    "the mesh is not the one the sequence was built from",
                ));
            }
            Some((m.mesh.clone(), m.topo.clone()))
        };
        let params = simplify::Params {
            metric: if seq.dim > 3 {
                Metric::Attr
            } else {
                Metric::Qem
            },
            ..Default::default()
        };
        // SAFETY: checked non-NULL above.
        unsafe {
            *out = Box::into_raw(Box::new(SkPm {
                seq,
                input,
                uvs: None,
                params,
            }))
        };
        Ok(())
    })
}

/// Frees an extracted mesh. NULL is a no-op.
#[no_mangle]
pub unsafe extern "C" fn sk_pm_mesh_free(m: *mut SkPmMesh) {
    free_box(m)
}

/// Vertex count of an extracted mesh (0 for NULL).
#[no_mangle]
pub unsafe extern "C" fn sk_pm_mesh_vertex_count(m: *const SkPmMesh) -> usize {
    pmm_ref(m).map_or(0, |m| m.ex.mesh.n_vertices())
}

/// Face count of an extracted mesh (0 for NULL).
#[no_mangle]
pub unsafe extern "C" fn sk_pm_mesh_face_count(m: *const SkPmMesh) -> usize {
    pmm_ref(m).map_or(0, |m| m.ex.mesh.n_faces())
}

/// Positions, `out_len` = 3 × vertex count.
#[no_mangle]
pub unsafe extern "C" fn sk_pm_mesh_positions(
    m: *const SkPmMesh,
    out: *mut f64,
    out_len: usize,
) -> c_int {
    guard(|| {
        let m = pmm_ref(m)?;
        copy_out(
            out,
            out_len,
            3 * m.ex.mesh.positions.len(),
            m.ex.mesh.positions.iter().flat_map(|p| p.to_array()),
            "3 × vertices",
        )
    })
}

/// Triangles, `out_len` = 3 × face count.
#[no_mangle]
pub unsafe extern "C" fn sk_pm_mesh_triangles(
    m: *const SkPmMesh,
    out: *mut u32,
    out_len: usize,
) -> c_int {
    guard(|| {
        let m = pmm_ref(m)?;
        copy_out(
            out,
            out_len,
            3 * m.ex.mesh.triangles.len(),
            m.ex.mesh.triangles.iter().flatten().copied(),
            "3 × faces",
        )
    })
}

/// For each output vertex, the original vertex it descends from
/// (`out_len` = vertex count): how hosts carry vertex groups across.
#[no_mangle]
pub unsafe extern "C" fn sk_pm_mesh_orig_ids(
    m: *const SkPmMesh,
    out: *mut u32,
    out_len: usize,
) -> c_int {
    guard(|| {
        let m = pmm_ref(m)?;
        copy_out(
            out,
            out_len,
            m.ex.orig_id.len(),
            m.ex.orig_id.iter().copied(),
            "vertices",
        )
    })
}

/// The UV of every output vertex (`out_len` = 2 × vertex count), carried
/// through the collapses (optimal with the attribute metric). Only for a
/// progressive mesh built with `uvs`; SK_ERR_INVALID_ARGUMENT otherwise.
#[no_mangle]
pub unsafe extern "C" fn sk_pm_mesh_uvs(
    m: *const SkPmMesh,
    out: *mut f64,
    out_len: usize,
) -> c_int {
    guard(|| {
        let m = pmm_ref(m)?;
        if m.ex.attributes.len() != 2 * m.ex.orig_id.len() {
            return Err(Error::new(
                SK_ERR_INVALID_ARGUMENT,
                "this progressive mesh was built without uvs",
            ));
        }
        copy_out(
            out,
            out_len,
            m.ex.attributes.len(),
            m.ex.attributes.iter().copied(),
            "2 × vertices",
        )
    })
}
