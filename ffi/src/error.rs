//! Status codes, the thread-local error message, and the panic boundary.

use std::cell::RefCell;
use std::ffi::{c_char, c_int, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Success.
pub const SK_OK: c_int = 0;
/// A required pointer was NULL.
pub const SK_ERR_NULL_POINTER: c_int = 1;
/// An argument is out of range (lengths, parameters, indices into results).
pub const SK_ERR_INVALID_ARGUMENT: c_int = 2;
/// The mesh was refused: empty, non-finite coordinates or coordinates out of
/// range (beyond ±1e75, or spanning less than 1e-75), indices out of range,
/// repeated or duplicate faces, all faces degenerate.
pub const SK_ERR_INVALID_MESH: c_int = 3;
/// The algorithm needs a manifold (or closed manifold) mesh.
pub const SK_ERR_NON_MANIFOLD: c_int = 4;
/// The progress callback asked to stop.
pub const SK_ERR_CANCELLED: c_int = 5;
/// An output buffer is too small; the needed size was reported.
pub const SK_ERR_BUFFER_TOO_SMALL: c_int = 6;
/// A file could not be read or parsed.
pub const SK_ERR_IO: c_int = 7;
/// A bug in SliceKit (a caught panic); the message says where.
pub const SK_ERR_INTERNAL: c_int = 99;

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

/// An error crossing the boundary: a code and a message.
pub(crate) struct Error(pub c_int, pub String);

impl Error {
    pub(crate) fn new(code: c_int, msg: impl Into<String>) -> Self {
        Error(code, msg.into())
    }
}

impl From<slicekit_core::MeshError> for Error {
    fn from(e: slicekit_core::MeshError) -> Self {
        use slicekit_core::MeshError as M;
        let code = match e {
            M::NonManifold { .. } | M::Open { .. } => SK_ERR_NON_MANIFOLD,
            _ => SK_ERR_INVALID_MESH,
        };
        Error(code, e.to_string())
    }
}

impl From<slicekit_core::msp::MspError> for Error {
    fn from(e: slicekit_core::msp::MspError) -> Self {
        use slicekit_core::msp::MspError as E;
        match e {
            E::Mesh(m) => m.into(),
            E::InvalidParams(m) => Error(SK_ERR_INVALID_ARGUMENT, m),
            E::Cancelled => Error(
                SK_ERR_CANCELLED,
                "cancelled by the progress callback".into(),
            ),
        }
    }
}

fn set_last_error(msg: &str) {
    let c = CString::new(msg.replace('\0', " ")).unwrap_or_default();
    LAST_ERROR.with(|e| *e.borrow_mut() = c);
}

/// Runs `f` behind the panic boundary: its error (or a caught panic) becomes
/// a status code and the thread's last-error message.
pub(crate) fn guard(f: impl FnOnce() -> Result<(), Error>) -> c_int {
    set_last_error("");
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => SK_OK,
        Ok(Err(Error(code, msg))) => {
            set_last_error(&msg);
            code
        }
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            set_last_error(&format!("internal error (please report): {what}"));
            SK_ERR_INTERNAL
        }
    }
}

/// Checks that a pointer argument is not NULL.
pub(crate) fn non_null<T>(p: *const T, name: &str) -> Result<(), Error> {
    if p.is_null() {
        Err(Error::new(SK_ERR_NULL_POINTER, format!("{name} is NULL")))
    } else {
        Ok(())
    }
}

/// The message of the last failed call on this thread ("" after a success).
/// Valid until the next SliceKit call on this thread; never NULL.
#[no_mangle]
pub extern "C" fn sk_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

/// Frees a handle made by `Box::into_raw`; NULL is a no-op.
pub(crate) fn free_box<T>(p: *mut T) {
    if !p.is_null() {
        // SAFETY: non-NULL and, by the caller's contract, a handle this
        // library made with Box::into_raw and has not freed yet.
        drop(unsafe { Box::from_raw(p) });
    }
}

/// Copies `src` into the caller's buffer `out[0..out_len]`, which must hold
/// exactly `len` values (`src` yields that many: flattened arrays need no
/// intermediate collection).
pub(crate) fn copy_out<T>(
    out: *mut T,
    out_len: usize,
    len: usize,
    src: impl IntoIterator<Item = T>,
    what: &str,
) -> Result<(), Error> {
    non_null(out, "out")?;
    if out_len != len {
        return Err(Error::new(
            SK_ERR_INVALID_ARGUMENT,
            format!("out_len is {out_len}, expected {len} ({what})"),
        ));
    }
    // SAFETY: non-NULL; the caller provides out_len values.
    let o = unsafe { std::slice::from_raw_parts_mut(out, out_len) };
    for (d, s) in o.iter_mut().zip(src) {
        *d = s;
    }
    Ok(())
}

/// Writes `v` to an optional out-parameter: nothing when `out` is NULL.
///
/// # Safety
/// A non-NULL `out` must point to writable storage for one `T` (the C
/// functions' contract for their optional counts).
pub(crate) unsafe fn write_optional<T>(out: *mut T, v: T) {
    if !out.is_null() {
        // SAFETY: non-NULL; the caller guarantees storage for one value.
        unsafe { *out = v };
    }
}

/// Checks a result out-pointer and sets `*out` to NULL, so the caller sees
/// NULL whenever the call then fails.
pub(crate) fn reset_out<T>(out: *mut *mut T, name: &str) -> Result<(), Error> {
    non_null(out, name)?;
    // SAFETY: checked non-NULL just above; the caller provides the storage.
    unsafe { *out = std::ptr::null_mut() };
    Ok(())
}
