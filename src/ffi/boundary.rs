//! Panic boundary, status codes, and the small pointer helpers every entry point uses.

use std::ffi::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Status returned by the C API and by `breakage_umat`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BreakageStatus {
    /// Success: outputs written.
    BreakageOk = 0,
    /// The increment could not be integrated: outputs untouched, ask for a smaller increment.
    BreakageCutBack = 1,
    /// Bad input (properties, sizes, state, a NULL pointer): outputs untouched; a host
    /// should stop the analysis.
    BreakageInvalidInput = 2,
    /// An internal error (a bug) was caught at the boundary: outputs untouched.
    BreakageInternalError = 3,
}

/// Runs `f`, turning a panic into `Err(message)`.
pub(crate) fn guard<R>(f: impl FnOnce() -> R) -> Result<R, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|payload| {
        let what = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".to_string());
        format!("breakage: internal error caught at the C boundary: {what}")
    })
}

/// Copies `msg` into the caller's buffer, truncated and NUL-terminated. Does nothing for a
/// NULL buffer or a zero length.
///
/// # Safety
/// `buf` must be NULL or point to `len` writable bytes.
pub(crate) unsafe fn write_message(buf: *mut c_char, len: usize, msg: &str) {
    if buf.is_null() || len == 0 {
        return;
    }
    let n = msg.len().min(len - 1);
    std::ptr::copy_nonoverlapping(msg.as_ptr().cast::<c_char>(), buf, n);
    *buf.add(n) = 0;
}

/// Largest array length accepted from a host; anything larger is taken for garbage.
pub(crate) const MAX_LEN: i32 = 1 << 20;

#[cold]
fn null_message(name: &str) -> String {
    format!("{name} is NULL")
}

#[cold]
fn length_message(name: &str, n: i32) -> String {
    format!("{name}: length {n} is not plausible")
}

/// Reads an `int` argument by reference, naming it when NULL.
///
/// # Safety
/// `p` must be NULL or point to a readable `int`.
#[inline]
pub(crate) unsafe fn read_int(p: *const i32, name: &str) -> Result<i32, String> {
    if p.is_null() {
        Err(null_message(name))
    } else {
        Ok(*p)
    }
}

/// A slice of `n` values, or an error naming the argument when NULL or `n` is absurd.
///
/// # Safety
/// `p` must be NULL or point to `n` readable values.
#[inline]
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: i32, name: &str) -> Result<&'a [T], String> {
    if p.is_null() {
        return Err(null_message(name));
    }
    if !(0..=MAX_LEN).contains(&n) {
        return Err(length_message(name, n));
    }
    Ok(std::slice::from_raw_parts(p, n as usize))
}

/// A mutable slice of `n` values, or an error naming the argument.
///
/// # Safety
/// `p` must be NULL or point to `n` writable values not aliased elsewhere.
#[inline]
pub(crate) unsafe fn slice_mut<'a, T>(
    p: *mut T,
    n: i32,
    name: &str,
) -> Result<&'a mut [T], String> {
    if p.is_null() {
        return Err(null_message(name));
    }
    if !(0..=MAX_LEN).contains(&n) {
        return Err(length_message(name, n));
    }
    Ok(std::slice::from_raw_parts_mut(p, n as usize))
}
