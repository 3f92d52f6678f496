//! The small C API for hosts other than ABAQUS: one material point, metadata, GSD helpers.
//!
//! Every function returns a `BreakageStatus` (or a plain value that cannot fail), writes
//! its outputs only on success, and writes a NUL-terminated message into the caller's
//! buffer (which may be NULL) when it fails.

use super::boundary::{guard, slice, slice_mut, write_message, BreakageStatus};
use crate::abaqus::layout::{self, Entry, NPROPS_REQUIRED, NSTATV_REQUIRED, PROPS, STATEV};
use crate::abaqus::standard::{self, check_sizes, Failure, Fields, Where};
use crate::gsd::{Fractal, Grading, SieveTable};
use crate::model::Settings;
use std::ffi::{c_char, c_int, CStr};

/// The library version, e.g. `"0.1.0"` (static, NUL-terminated).
#[no_mangle]
pub extern "C" fn breakage_version() -> *const c_char {
    const V: &CStr =
        match CStr::from_bytes_with_nul(concat!(env!("CARGO_PKG_VERSION"), "\0").as_bytes()) {
            Ok(v) => v,
            Err(_) => c"unknown",
        };
    V.as_ptr()
}

/// Number of material properties (PROPS) the model requires (6).
#[no_mangle]
pub extern "C" fn breakage_nprops() -> c_int {
    NPROPS_REQUIRED as c_int
}

/// Number of state variables the model requires (6).
#[no_mangle]
pub extern "C" fn breakage_nstatev_required() -> c_int {
    NSTATV_REQUIRED as c_int
}

/// Number of state variables the model writes when given room (the required ones plus the
/// diagnostics).
#[no_mangle]
pub extern "C" fn breakage_nstatev() -> c_int {
    STATEV.len() as c_int
}

/// A field of table entry `i`, or NULL when `i` is out of range.
fn table_field(
    table: &[Entry],
    i: c_int,
    field: impl Fn(&Entry) -> &'static CStr,
) -> *const c_char {
    usize::try_from(i)
        .ok()
        .and_then(|i| table.get(i))
        .map_or(std::ptr::null(), |e| field(e).as_ptr())
}

/// Name of property `i` (0-based), or NULL when out of range.
#[no_mangle]
pub extern "C" fn breakage_prop_name(i: c_int) -> *const c_char {
    table_field(&PROPS, i, |e| e.name)
}

/// SI unit of property `i` (0-based), or NULL when out of range.
#[no_mangle]
pub extern "C" fn breakage_prop_unit(i: c_int) -> *const c_char {
    table_field(&PROPS, i, |e| e.unit)
}

/// Name of state variable `i` (0-based), or NULL when out of range.
#[no_mangle]
pub extern "C" fn breakage_statev_name(i: c_int) -> *const c_char {
    table_field(&STATEV, i, |e| e.name)
}

/// SI unit of state variable `i` (0-based), or NULL when out of range.
#[no_mangle]
pub extern "C" fn breakage_statev_unit(i: c_int) -> *const c_char {
    table_field(&STATEV, i, |e| e.unit)
}

macro_rules! point {
    ($($name:ident),*) => { Point { $($name),* } };
}

/// Integrates one material point over one strain increment, in the ABAQUS/Standard
/// conventions (tension positive; order 11, 22, 33, 12, 13, 23 cut to NDI + NSHR
/// components; engineering shear strains).
///
/// - `props[nprops]`: K, G, Ec, M, omega, theta (nprops >= 6), then the optional PROPS(7)
///   to PROPS(10) of the UMAT; a non-local material (PROPS(8) = R > 0) is refused here: use
///   `breakage_integrate_nonlocal`;
/// - `stress[ndi + nshr]` and `statev[nstatv]` (nstatv >= 6): updated in place on success;
/// - `dstrain[ndi + nshr]`: the strain increment;
/// - `ddsdde`: NULL to skip the tangent, or room for (ndi + nshr)² values, column-major;
/// - `free_energy`, `dissipation`: NULL, or where to put Ψ and the total dissipation
///   (J/m³) at the end of the increment;
/// - `message[message_len]`: NULL, or a buffer for the reason of a failure.
///
/// Returns `BREAKAGE_OK`, `BREAKAGE_CUT_BACK` (the local solve failed: retry with a smaller
/// increment), `BREAKAGE_INVALID_INPUT` or `BREAKAGE_INTERNAL_ERROR`.
///
/// # Safety
/// Non-NULL pointers must be valid for the sizes given.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn breakage_integrate(
    props: *const f64,
    nprops: c_int,
    ndi: c_int,
    nshr: c_int,
    stress: *mut f64,
    statev: *mut f64,
    nstatv: c_int,
    dstrain: *const f64,
    ddsdde: *mut f64,
    free_energy: *mut f64,
    dissipation: *mut f64,
    message: *mut c_char,
    message_len: usize,
) -> BreakageStatus {
    let point = point!(
        props,
        nprops,
        ndi,
        nshr,
        stress,
        statev,
        nstatv,
        dstrain,
        ddsdde,
        free_energy,
        dissipation
    );
    integrate_point(
        &point,
        Fields::None,
        "breakage_integrate",
        message,
        message_len,
    )
}

/// `breakage_integrate` for a non-local material (PROPS(8) = R > 0, PROPS(9) = m; PROPS(10)
/// is not read): `eb_average` is the averaged breakage energy `E_B_bar` (J/m³) of the
/// point's neighbourhood for this increment, held fixed, which the host computes from the
/// points' STATEV(10) = EB (so nstatv >= 10). The tangent is consistent with the average
/// held fixed. A local material (PROPS(8) absent or 0) ignores `eb_average` and gives what
/// `breakage_integrate` gives.
///
/// # Safety
/// As for `breakage_integrate`.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn breakage_integrate_nonlocal(
    props: *const f64,
    nprops: c_int,
    ndi: c_int,
    nshr: c_int,
    stress: *mut f64,
    statev: *mut f64,
    nstatv: c_int,
    dstrain: *const f64,
    eb_average: f64,
    ddsdde: *mut f64,
    free_energy: *mut f64,
    dissipation: *mut f64,
    message: *mut c_char,
    message_len: usize,
) -> BreakageStatus {
    let point = point!(
        props,
        nprops,
        ndi,
        nshr,
        stress,
        statev,
        nstatv,
        dstrain,
        ddsdde,
        free_energy,
        dissipation
    );
    let fields = Fields::Average(eb_average);
    integrate_point(
        &point,
        fields,
        "breakage_integrate_nonlocal",
        message,
        message_len,
    )
}

/// The pointers of one point's integration through the C API.
struct Point {
    props: *const f64,
    nprops: c_int,
    ndi: c_int,
    nshr: c_int,
    stress: *mut f64,
    statev: *mut f64,
    nstatv: c_int,
    dstrain: *const f64,
    ddsdde: *mut f64,
    free_energy: *mut f64,
    dissipation: *mut f64,
}

/// The integration of `breakage_integrate` and `breakage_integrate_nonlocal` (named `who`).
///
/// # Safety
/// As for `breakage_integrate`.
unsafe fn integrate_point(
    a: &Point,
    fields: Fields<'_>,
    who: &str,
    message: *mut c_char,
    message_len: usize,
) -> BreakageStatus {
    let run = || -> Result<(), Failure> {
        let bad = |m: String| Failure::Fatal(format!("{who}: {m}"));
        let ntens = a.ndi.saturating_add(a.nshr);
        let h = check_sizes(a.ndi, a.nshr, ntens, a.nstatv, a.nprops, Where::default())?;
        let n = h.ntens() as c_int;
        let props = slice(a.props, a.nprops, "props").map_err(bad)?;
        if matches!(fields, Fields::None) && layout::asks_nonlocal(props) {
            return Err(bad(format!(
                "props[7] = R = {} makes the material non-local: call \
                 breakage_integrate_nonlocal with the averaged breakage energy",
                props[7]
            )));
        }
        let stress_in = slice(a.stress, n, "stress").map_err(bad)?;
        let statev_in = slice(a.statev, a.nstatv, "statev").map_err(bad)?;
        let dstrain = slice(a.dstrain, n, "dstrain").map_err(bad)?;
        let r = standard::standard_update(
            h,
            props,
            stress_in,
            statev_in,
            dstrain,
            fields,
            &Settings::default(),
            !a.ddsdde.is_null(),
            Where::default(),
        )?;
        let n = n as usize;
        slice_mut(a.stress, n as c_int, "stress")
            .map_err(bad)?
            .copy_from_slice(&r.stress[..n]);
        r.write_statev(slice_mut(a.statev, a.nstatv, "statev").map_err(bad)?);
        if !a.ddsdde.is_null() {
            std::slice::from_raw_parts_mut(a.ddsdde, n * n).copy_from_slice(&r.ddsdde[..n * n]);
        }
        if !a.free_energy.is_null() {
            *a.free_energy = r.sse;
        }
        if !a.dissipation.is_null() {
            *a.dissipation = r.spd;
        }
        Ok(())
    };
    let (status, text) = match guard(run) {
        Ok(Ok(())) => return BreakageStatus::BreakageOk,
        Ok(Err(Failure::CutBack(m))) => (BreakageStatus::BreakageCutBack, m),
        Ok(Err(Failure::Fatal(m))) => (BreakageStatus::BreakageInvalidInput, m),
        Err(p) => (BreakageStatus::BreakageInternalError, p),
    };
    write_message(message, message_len, &text);
    status
}

/// An initial GSD (sieve table) with a fractal ultimate GSD. Opaque to C.
pub struct BreakageGrading(Grading);

/// Creates a grading from a sieve table (`sizes[n]` in m, increasing; `passing[n]`
/// fractions from 0 to 1) and a fractal ultimate GSD on `[d_min, d_max]` (m) with fractal
/// dimension in [2.5, 3]. Returns NULL (and a message) on invalid input. Free it with
/// `breakage_grading_free`.
///
/// # Safety
/// `sizes` and `passing` must hold `n` values; `message` NULL or `message_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn breakage_grading_new(
    sizes: *const f64,
    passing: *const f64,
    n: c_int,
    d_min: f64,
    d_max: f64,
    fractal_dimension: f64,
    message: *mut c_char,
    message_len: usize,
) -> *mut BreakageGrading {
    let run = || -> Result<Box<BreakageGrading>, String> {
        let sizes = slice(sizes, n, "sizes")?;
        let passing = slice(passing, n, "passing")?;
        let initial = SieveTable::new(sizes, passing).map_err(|e| e.to_string())?;
        let ultimate = Fractal::new(d_min, d_max, fractal_dimension).map_err(|e| e.to_string())?;
        Ok(Box::new(BreakageGrading(Grading::new(initial, ultimate))))
    };
    match guard(run) {
        Ok(Ok(g)) => Box::into_raw(g),
        Ok(Err(m)) | Err(m) => {
            write_message(message, message_len, &format!("breakage_grading_new: {m}"));
            std::ptr::null_mut()
        }
    }
}

/// Frees a grading (NULL is fine).
///
/// # Safety
/// `g` must come from `breakage_grading_new` and not be used afterwards.
#[no_mangle]
pub unsafe extern "C" fn breakage_grading_free(g: *mut BreakageGrading) {
    if !g.is_null() {
        drop(Box::from_raw(g));
    }
}

/// Reads a grading, returning `BREAKAGE_INVALID_INPUT` for NULL pointers or a value that
/// is not finite.
unsafe fn with_grading(
    g: *const BreakageGrading,
    out: *mut f64,
    f: impl FnOnce(&Grading) -> Option<f64>,
) -> BreakageStatus {
    if g.is_null() || out.is_null() {
        return BreakageStatus::BreakageInvalidInput;
    }
    let grading = &(*g).0;
    match guard(|| f(grading)) {
        Ok(Some(v)) if v.is_finite() => {
            *out = v;
            BreakageStatus::BreakageOk
        }
        Ok(_) => BreakageStatus::BreakageInvalidInput,
        Err(_) => BreakageStatus::BreakageInternalError,
    }
}

/// Grading index `theta = 1 - J2u / J20` into `*theta`.
///
/// # Safety
/// `g` from `breakage_grading_new`; `theta` writable.
#[no_mangle]
pub unsafe extern "C" fn breakage_grading_index(
    g: *const BreakageGrading,
    theta: *mut f64,
) -> BreakageStatus {
    with_grading(g, theta, |g| Some(g.grading_index()))
}

/// Passing fraction `F(D, B)` of the current GSD into `*passing`.
///
/// # Safety
/// `g` from `breakage_grading_new`; `passing` writable.
#[no_mangle]
pub unsafe extern "C" fn breakage_grading_passing(
    g: *const BreakageGrading,
    d: f64,
    b: f64,
    passing: *mut f64,
) -> BreakageStatus {
    with_grading(g, passing, |g| {
        (d.is_finite() && d > 0.0 && (0.0..=1.0).contains(&b)).then(|| g.passing(d, b))
    })
}

/// Characteristic size `D_x` (m) with `F(D_x, B) = percent / 100` into `*size`
/// (e.g. percent = 50 for D50).
///
/// # Safety
/// `g` from `breakage_grading_new`; `size` writable.
#[no_mangle]
pub unsafe extern "C" fn breakage_grading_size(
    g: *const BreakageGrading,
    percent: f64,
    b: f64,
    size: *mut f64,
) -> BreakageStatus {
    with_grading(g, size, |g| g.characteristic_size(percent, b))
}

/// Specific surface `S = 6 J_-1 / rho_s` (m²/kg) of the current GSD into `*surface`, and
/// the new surface `6 B (J_-1u - J_-10) / rho_s` into `*new_surface` (either may be NULL
/// but not both); `solid_density` is the grains' density (kg/m³).
///
/// # Safety
/// `g` from `breakage_grading_new`; outputs NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn breakage_grading_surface(
    g: *const BreakageGrading,
    b: f64,
    solid_density: f64,
    surface: *mut f64,
    new_surface: *mut f64,
) -> BreakageStatus {
    let ok = (0.0..=1.0).contains(&b) && solid_density.is_finite() && solid_density > 0.0;
    if g.is_null() || (surface.is_null() && new_surface.is_null()) || !ok {
        return BreakageStatus::BreakageInvalidInput;
    }
    let grading = &(*g).0;
    match guard(|| {
        (
            grading.specific_surface(b, solid_density),
            grading.new_surface(b, solid_density),
        )
    }) {
        Ok((s, ds)) if s.is_finite() && ds.is_finite() => {
            if !surface.is_null() {
                *surface = s;
            }
            if !new_surface.is_null() {
                *new_surface = ds;
            }
            BreakageStatus::BreakageOk
        }
        Ok(_) => BreakageStatus::BreakageInvalidInput,
        Err(_) => BreakageStatus::BreakageInternalError,
    }
}
