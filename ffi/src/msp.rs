//! MSP, SDF and slice polylines.

use crate::error::*;
use crate::mesh::{mesh_ref, SkMesh};
use slicekit_core::mesh::Vec3;
use slicekit_core::{msp, sdf};
use std::ffi::{c_int, c_void};

/// Progress callback: `fraction` in [0, 1]; return 0 to cancel (the call then
/// returns SK_ERR_CANCELLED promptly), nonzero to go on. Called on the thread
/// that made the call.
pub type SkProgressFn = Option<unsafe extern "C" fn(user: *mut c_void, fraction: f32) -> c_int>;

/// `SkMspParams.refine_search`: the refinement's arc search tries the whole
/// step to the weighted normal, then halvings, and takes the first that
/// lowers the objective (the default; half the slice walks of the scan).
pub const SK_REFINE_BACKTRACK: c_int = 0;
/// `SkMspParams.refine_search`: evenly spaced candidates along the arc, the
/// best taken (the search before ABI version 5; 0.3–0.9 % lower objective).
pub const SK_REFINE_SCAN: c_int = 1;

/// Parameters of `sk_msp` / `sk_msp_full`. Initialise with
/// `sk_msp_params_default()`, then change fields.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct SkMspParams {
    /// `sizeof(SkMspParams)`, set by the initialiser (lets the struct grow).
    pub struct_size: u32,
    /// Slice planes per vertex, 1..=64 (default 8).
    pub slices: u32,
    /// Nonzero: refined MSP (thesis Eq. 3.3–3.4), slower (default 0).
    pub refine: c_int,
    /// The refinement's arc search: `SK_REFINE_BACKTRACK` (default) or
    /// `SK_REFINE_SCAN`; used when `refine` is nonzero, checked always.
    pub refine_search: c_int,
    /// Optional progress callback (default NULL).
    pub progress: SkProgressFn,
    /// Passed to `progress` unchanged.
    pub progress_user: *mut c_void,
}

/// Parameters of `sk_sdf`.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct SkSdfParams {
    /// `sizeof(SkSdfParams)`, set by the initialiser.
    pub struct_size: u32,
    /// Rays per vertex (default 30).
    pub rays: u32,
    /// Cone opening angle in degrees (default 120).
    pub cone_degrees: f64,
    pub progress: SkProgressFn,
    pub progress_user: *mut c_void,
}

/// Defaults of `SkMspParams` (k = 8, no refinement, no callback).
#[no_mangle]
pub extern "C" fn sk_msp_params_default() -> SkMspParams {
    SkMspParams {
        struct_size: std::mem::size_of::<SkMspParams>() as u32,
        slices: 8,
        refine: 0,
        refine_search: SK_REFINE_BACKTRACK,
        progress: None,
        progress_user: std::ptr::null_mut(),
    }
}

/// Defaults of `SkSdfParams` (30 rays, 120°, no callback).
#[no_mangle]
pub extern "C" fn sk_sdf_params_default() -> SkSdfParams {
    SkSdfParams {
        struct_size: std::mem::size_of::<SkSdfParams>() as u32,
        rays: 30,
        cone_degrees: 120.0,
        progress: None,
        progress_user: std::ptr::null_mut(),
    }
}

/// Reads a params struct (NULL = defaults), checking its size field.
pub(crate) fn read_params<T: Copy>(
    p: *const T,
    default: T,
    name: &str,
    size_of: fn(&T) -> u32,
) -> Result<T, Error> {
    if p.is_null() {
        return Ok(default);
    }
    // SAFETY: non-NULL; by contract it points to a struct initialised by the
    // matching sk_*_params_default(). Its size field is read first, through a
    // u32 read that every version of the struct has.
    let size = unsafe { std::ptr::read_unaligned(p as *const u32) };
    if (size as usize) < std::mem::size_of::<T>() {
        return Err(Error::new(
            SK_ERR_INVALID_ARGUMENT,
            format!("{name}.struct_size is {size}, expected {} (initialise with the _params_default() function)", size_of(&default)),
        ));
    }
    // SAFETY: the struct is at least as large as T (checked above).
    Ok(unsafe { *p })
}

/// A C callback as the core's progress closure.
struct Callback {
    f: SkProgressFn,
    user: *mut c_void,
}

// SAFETY: the core calls progress only on the calling thread (between
// parallel batches), so the callback and its user pointer never cross threads.
unsafe impl Sync for Callback {}

impl Callback {
    fn call(&self, fraction: f32) -> bool {
        match self.f {
            // SAFETY: a function pointer supplied by the caller for this purpose.
            Some(f) => unsafe { f(self.user, fraction) != 0 },
            None => true,
        }
    }
}

/// Runs `run` with the C callback (if any) as the core's progress closure.
pub(crate) fn with_progress<R>(
    f: SkProgressFn,
    user: *mut c_void,
    run: impl FnOnce(Option<msp::Progress>) -> R,
) -> R {
    let cb = Callback { f, user };
    let progress = |x: f32| cb.call(x);
    run(if f.is_some() { Some(&progress) } else { None })
}

fn check_len(len: usize, n: usize, what: &str) -> Result<(), Error> {
    if len != n {
        return Err(Error::new(
            SK_ERR_INVALID_ARGUMENT,
            format!("{what} is {len}, but the mesh has {n} vertices"),
        ));
    }
    Ok(())
}

fn run_msp(m: &SkMesh, params: *const SkMspParams) -> Result<msp::MspField, Error> {
    let p = read_params(params, sk_msp_params_default(), "SkMspParams", |d| {
        d.struct_size
    })?;
    let refine_search = match p.refine_search {
        SK_REFINE_BACKTRACK => msp::RefineSearch::Backtrack,
        SK_REFINE_SCAN => msp::RefineSearch::Scan,
        other => {
            return Err(Error::new(
                SK_ERR_INVALID_ARGUMENT,
                format!("SkMspParams.refine_search is {other}: SK_REFINE_BACKTRACK (0) or SK_REFINE_SCAN (1)"),
            ))
        }
    };
    let core = msp::Params {
        slices: p.slices as usize,
        refine: p.refine != 0,
        refine_search,
        ..Default::default()
    };
    Ok(with_progress(p.progress, p.progress_user, |prog| {
        msp::compute(&m.mesh, &m.topo, &core, prog)
    })?)
}

/// MSP per vertex into `out_msp[0..out_len]`; `out_len` must equal the
/// vertex count. `params` NULL = defaults.
#[no_mangle]
pub unsafe extern "C" fn sk_msp(
    mesh: *const SkMesh,
    params: *const SkMspParams,
    out_msp: *mut f64,
    out_len: usize,
) -> c_int {
    guard(|| {
        let m = mesh_ref(mesh)?;
        non_null(out_msp, "out_msp")?;
        check_len(out_len, m.mesh.n_vertices(), "out_len")?;
        let field = run_msp(m, params)?;
        // SAFETY: non-NULL, and the caller provides out_len (= n_vertices) doubles.
        let out = unsafe { std::slice::from_raw_parts_mut(out_msp, out_len) };
        for (o, v) in out.iter_mut().zip(&field.vertices) {
            *o = v.msp;
        }
        Ok(())
    })
}

/// Full MSP results, `n` = vertex count: `out_msp[n]`, `out_deviation[n]`
/// (c_dev, radians), `out_normals[3n]` (slice plane normals),
/// `out_centroids[3n]`, `out_open[n]` (1 = the slice reached a boundary).
/// Any output may be NULL to skip it.
#[no_mangle]
pub unsafe extern "C" fn sk_msp_full(
    mesh: *const SkMesh,
    params: *const SkMspParams,
    n: usize,
    out_msp: *mut f64,
    out_deviation: *mut f64,
    out_normals: *mut f64,
    out_centroids: *mut f64,
    out_open: *mut u8,
) -> c_int {
    guard(|| {
        let m = mesh_ref(mesh)?;
        check_len(n, m.mesh.n_vertices(), "n")?;
        let field = run_msp(m, params)?;
        let v = &field.vertices;
        // SAFETY: each buffer is written only when non-NULL, with the
        // documented lengths (n or 3n), which the caller provides.
        unsafe {
            if !out_msp.is_null() {
                let o = std::slice::from_raw_parts_mut(out_msp, n);
                o.iter_mut().zip(v).for_each(|(o, v)| *o = v.msp);
            }
            if !out_deviation.is_null() {
                let o = std::slice::from_raw_parts_mut(out_deviation, n);
                o.iter_mut().zip(v).for_each(|(o, v)| *o = v.dev);
            }
            if !out_normals.is_null() {
                let o = std::slice::from_raw_parts_mut(out_normals, 3 * n);
                o.chunks_exact_mut(3)
                    .zip(v)
                    .for_each(|(o, v)| o.copy_from_slice(&v.normal.to_array()));
            }
            if !out_centroids.is_null() {
                let o = std::slice::from_raw_parts_mut(out_centroids, 3 * n);
                o.chunks_exact_mut(3)
                    .zip(v)
                    .for_each(|(o, v)| o.copy_from_slice(&v.centroid.to_array()));
            }
            if !out_open.is_null() {
                let o = std::slice::from_raw_parts_mut(out_open, n);
                o.iter_mut().zip(v).for_each(|(o, v)| *o = v.open as u8);
            }
        }
        Ok(())
    })
}

/// Shape Diameter Function per vertex (NaN where no ray found the opposite
/// side); `out_len` must equal the vertex count.
#[no_mangle]
pub unsafe extern "C" fn sk_sdf(
    mesh: *const SkMesh,
    params: *const SkSdfParams,
    out_sdf: *mut f64,
    out_len: usize,
) -> c_int {
    guard(|| {
        let m = mesh_ref(mesh)?;
        non_null(out_sdf, "out_sdf")?;
        check_len(out_len, m.mesh.n_vertices(), "out_len")?;
        let p = read_params(params, sk_sdf_params_default(), "SkSdfParams", |d| {
            d.struct_size
        })?;
        let core = sdf::Params {
            rays: p.rays as usize,
            cone_deg: p.cone_degrees,
        };
        let values = with_progress(p.progress, p.progress_user, |prog| {
            sdf::compute(&m.mesh, &m.topo, &core, prog)
        })?;
        // SAFETY: non-NULL, and the caller provides out_len (= n_vertices) doubles.
        unsafe { std::slice::from_raw_parts_mut(out_sdf, out_len) }.copy_from_slice(&values);
        Ok(())
    })
}

/// The slice of the plane through `vertex` with normal `normal[3]` (e.g. the
/// MSP slice normal), as points `out_points[3*capacity]` of its first loop,
/// starting and ending at the vertex. `*out_count` receives the number of
/// points; when it exceeds `capacity` the call returns
/// SK_ERR_BUFFER_TOO_SMALL and writes nothing else (call again with more room).
/// `out_open` (may be NULL) receives 1 when the slice reached a boundary.
#[no_mangle]
pub unsafe extern "C" fn sk_slice_polyline(
    mesh: *const SkMesh,
    vertex: u32,
    normal: *const f64,
    out_points: *mut f64,
    capacity: usize,
    out_count: *mut usize,
    out_open: *mut u8,
) -> c_int {
    guard(|| {
        let m = mesh_ref(mesh)?;
        non_null(normal, "normal")?;
        non_null(out_count, "out_count")?;
        if vertex as usize >= m.mesh.n_vertices() {
            return Err(Error::new(
                SK_ERR_INVALID_ARGUMENT,
                format!("vertex {vertex} ≥ vertex count {}", m.mesh.n_vertices()),
            ));
        }
        m.topo.require_manifold()?;
        // SAFETY: non-NULL; the caller provides 3 doubles.
        let n = unsafe { std::slice::from_raw_parts(normal, 3) };
        let n = Vec3::new(n[0], n[1], n[2]);
        if !n.is_finite() || n == Vec3::ZERO {
            return Err(Error::new(
                SK_ERR_INVALID_ARGUMENT,
                "normal must be finite and nonzero",
            ));
        }
        let (loops, outcome) = msp::slice_polyline(&m.mesh, &m.topo, vertex as usize, n)
            .ok_or_else(|| {
                Error::new(
                    SK_ERR_INVALID_ARGUMENT,
                    format!("the plane does not slice the surface at vertex {vertex}"),
                )
            })?;
        let pts = loops.first().cloned().unwrap_or_default();
        // SAFETY: out_count checked non-NULL above.
        unsafe { *out_count = pts.len() };
        if pts.len() > capacity {
            return Err(Error::new(
                SK_ERR_BUFFER_TOO_SMALL,
                format!("{} points needed, capacity is {capacity}", pts.len()),
            ));
        }
        non_null(out_points, "out_points")?;
        // SAFETY: non-NULL with room for 3*capacity ≥ 3*len doubles (checked).
        let out = unsafe { std::slice::from_raw_parts_mut(out_points, 3 * pts.len()) };
        out.chunks_exact_mut(3)
            .zip(&pts)
            .for_each(|(o, p)| o.copy_from_slice(&p.to_array()));
        if !out_open.is_null() {
            // SAFETY: non-NULL; one byte of storage by contract.
            unsafe { *out_open = outcome.open as u8 };
        }
        Ok(())
    })
}
