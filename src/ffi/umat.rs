//! `umat_` (the exact ABAQUS/Standard argument list) and `breakage_umat` (the same list for
//! the Fortran shim, with a status and a message).

use super::boundary::{guard, read_int, slice, slice_mut, write_message, BreakageStatus};
use crate::abaqus::standard::{self, check_sizes, lowered_pnewdt, Failure, Where};
use crate::abaqus::{convert, layout};
use crate::model::Settings;
use std::ffi::{c_char, c_int};

/// The pointers of a UMAT call that the material reads or writes.
struct UmatArgs {
    stress: *mut f64,
    statev: *mut f64,
    ddsdde: *mut f64,
    sse: *mut f64,
    spd: *mut f64,
    dstran: *const f64,
    ndi: *const c_int,
    nshr: *const c_int,
    ntens: *const c_int,
    nstatv: *const c_int,
    props: *const f64,
    nprops: *const c_int,
    pnewdt: *mut f64,
    noel: *const c_int,
    npt: *const c_int,
    predef: *const f64,
    dpred: *const f64,
}

/// The whole UMAT call on raw pointers. Outputs are written only on success; on a cut-back
/// only PNEWDT is written.
///
/// # Safety
/// Every non-NULL pointer must be valid for the sizes that NTENS, NSTATV and NPROPS give.
unsafe fn umat_call(a: &UmatArgs) -> Result<(), Failure> {
    let at = Where {
        noel: (!a.noel.is_null()).then(|| *a.noel),
        npt: (!a.npt.is_null()).then(|| *a.npt),
    };
    let fatal = |m: String| Failure::Fatal(format!("breakage UMAT: {m} ({at})"));
    let ndi = read_int(a.ndi, "NDI").map_err(fatal)?;
    let nshr = read_int(a.nshr, "NSHR").map_err(fatal)?;
    let ntens = read_int(a.ntens, "NTENS").map_err(fatal)?;
    let nstatv = read_int(a.nstatv, "NSTATV").map_err(fatal)?;
    let nprops = read_int(a.nprops, "NPROPS").map_err(fatal)?;
    let h = check_sizes(ndi, nshr, ntens, nstatv, nprops, at)?;
    let props = slice(a.props, nprops, "PROPS").map_err(fatal)?;
    let stress_in = slice(a.stress, ntens, "STRESS").map_err(fatal)?;
    let statev_in = slice(a.statev, nstatv, "STATEV").map_err(fatal)?;
    let dstran = slice(a.dstran, ntens, "DSTRAN").map_err(fatal)?;
    for (p, name) in [(a.ddsdde, "DDSDDE"), (a.sse, "SSE"), (a.spd, "SPD")] {
        if p.is_null() {
            return Err(fatal(format!("{name} is NULL")));
        }
    }
    let settings = standard::check_inputs(
        h,
        props,
        stress_in,
        statev_in,
        dstran,
        &Settings::default(),
        at,
    )
    .map_err(|f| cut_back(a, f))?;
    // PREDEF and DPRED: the UMAT is not told NPRED, so a non-local material reads the
    // PROPS(10) entries it was told to (NULL arrays are no field at all).
    let fields = match layout::nonlocal_from_props(props) {
        Ok(Some(nl)) if !a.predef.is_null() && !a.dpred.is_null() => {
            let n = nl.field as c_int + 1;
            standard::Fields::Standard {
                predef: slice(a.predef, n, "PREDEF").map_err(fatal)?,
                dpred: slice(a.dpred, n, "DPRED").map_err(fatal)?,
            }
        }
        _ => standard::Fields::None,
    };
    let drive = standard::drive_from_field(props, statev_in.len(), fields, "UMAT", at)?;
    let n = h.ntens();
    if let Some(e) = standard::elastic_step(h, props, &settings, stress_in, statev_in, dstran) {
        // Elastic: straight into the host's arrays (STATEV changes only in its diagnostics).
        let stress = slice_mut(a.stress, ntens, "STRESS").map_err(fatal)?;
        // Element by element: a memcpy call costs more than these few stores.
        stress.iter_mut().zip(e.stress).for_each(|(o, v)| *o = v);
        let statev = slice_mut(a.statev, nstatv, "STATEV").map_err(fatal)?;
        statev.iter_mut().take(9).skip(7).for_each(|v| *v = 0.0);
        if let Some(v) = statev.get_mut(layout::STATEV_EB) {
            *v = e.eb;
        }
        let ddsdde = slice_mut(a.ddsdde, ntens * ntens, "DDSDDE").map_err(fatal)?;
        convert::isotropic_to_host(h, e.k, e.g, ddsdde);
        *a.sse = e.sse;
        *a.spd = e.spd;
        return Ok(());
    }
    let r = standard::stepped_update(
        h, props, stress_in, statev_in, dstran, drive, &settings, true, at,
    )
    .map_err(|f| cut_back(a, f))?;
    slice_mut(a.stress, ntens, "STRESS")
        .map_err(fatal)?
        .copy_from_slice(&r.stress[..n]);
    r.write_statev(slice_mut(a.statev, nstatv, "STATEV").map_err(fatal)?);
    slice_mut(a.ddsdde, ntens * ntens, "DDSDDE")
        .map_err(fatal)?
        .copy_from_slice(&r.ddsdde[..n * n]);
    *a.sse = r.sse;
    *a.spd = r.spd;
    Ok(())
}

/// A failure passed on; a cut-back first lowers PNEWDT (the only output it writes).
///
/// # Safety
/// `a.pnewdt` must be NULL or valid.
unsafe fn cut_back(a: &UmatArgs, f: Failure) -> Failure {
    if matches!(f, Failure::CutBack(_)) && !a.pnewdt.is_null() {
        *a.pnewdt = lowered_pnewdt(*a.pnewdt);
    }
    f
}

macro_rules! umat_args {
    ($($name:ident),*) => { UmatArgs { $($name),* } };
}

/// ABAQUS/Standard UMAT with the exact argument list (37 arguments by reference), then the
/// hidden length of CMNAME that Fortran callers append (`size_t` with gfortran 8 and
/// later). It is declared so that the type is the host's (`abaqus_host::UmatFn`), and
/// never read: a host that passes an `int`, or nothing (MOOSE), is served the same. Exported with the
/// `direct-abi` feature (on by default); the ABAQUS kit builds without it, since there the
/// Fortran shim's `UMAT` owns this symbol.
///
/// On success STRESS, STATEV, DDSDDE (full NTENS², non-symmetric: use `UNSYMM`), SSE and
/// SPD are written. A local solve that fails, or a non-finite DSTRAN, lowers PNEWDT and
/// leaves everything else untouched. Fatal input (bad PROPS, NSTATV < 6, NPROPS < 6,
/// unsupported NDI/NSHR, NTENS != NDI + NSHR, a corrupt state, a NULL array) prints a
/// message naming the argument, the element and the point on standard error and stops the
/// process with exit status 2, as ABAQUS's XIT does.
///
/// # Safety
/// The pointers must be valid for the sizes the call declares, as in any UMAT call; NULL is
/// accepted for every argument the material does not use.
#[cfg(feature = "direct-abi")]
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn umat_(
    stress: *mut f64,
    statev: *mut f64,
    ddsdde: *mut f64,
    sse: *mut f64,
    spd: *mut f64,
    _scd: *mut f64,
    _rpl: *mut f64,
    _ddsddt: *mut f64,
    _drplde: *mut f64,
    _drpldt: *mut f64,
    _stran: *const f64,
    dstran: *const f64,
    _time: *const f64,
    _dtime: *const f64,
    _temp: *const f64,
    _dtemp: *const f64,
    predef: *const f64,
    dpred: *const f64,
    _cmname: *const c_char,
    ndi: *const c_int,
    nshr: *const c_int,
    ntens: *const c_int,
    nstatv: *const c_int,
    props: *const f64,
    nprops: *const c_int,
    _coords: *const f64,
    _drot: *const f64,
    pnewdt: *mut f64,
    _celent: *const f64,
    _dfgrd0: *const f64,
    _dfgrd1: *const f64,
    noel: *const c_int,
    npt: *const c_int,
    _layer: *const c_int,
    _kspt: *const c_int,
    _jstep: *const c_int,
    _kinc: *const c_int,
    _cmname_len: usize,
) {
    let args = umat_args!(
        stress, statev, ddsdde, sse, spd, dstran, ndi, nshr, ntens, nstatv, props, nprops, pnewdt,
        noel, npt, predef, dpred
    );
    match guard(|| umat_call(&args)) {
        Ok(Ok(())) | Ok(Err(Failure::CutBack(_))) => {}
        Ok(Err(Failure::Fatal(m))) => {
            eprintln!("{m}");
            eprintln!("breakage UMAT: stopping the analysis (fatal input)");
            std::process::exit(2);
        }
        Err(panic) => {
            // A bug of ours: keep the host alive, ask for a smaller increment.
            eprintln!("{panic}");
            if !pnewdt.is_null() {
                *pnewdt = lowered_pnewdt(*pnewdt);
            }
        }
    }
}

/// The UMAT for the Fortran shim: the same 37 arguments (CMNAME as 80 bytes, never read),
/// then a message buffer and its length (by value). Returns the status instead of stopping:
/// `BREAKAGE_OK`, `BREAKAGE_CUT_BACK` (PNEWDT lowered, nothing else written),
/// `BREAKAGE_INVALID_INPUT` (the shim calls STDB_ABQERR and XIT with the message) or
/// `BREAKAGE_INTERNAL_ERROR` (PNEWDT lowered, nothing else written).
///
/// # Safety
/// As for `umat_`; `msg` must be NULL or hold `msg_len` writable bytes.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn breakage_umat(
    stress: *mut f64,
    statev: *mut f64,
    ddsdde: *mut f64,
    sse: *mut f64,
    spd: *mut f64,
    _scd: *mut f64,
    _rpl: *mut f64,
    _ddsddt: *mut f64,
    _drplde: *mut f64,
    _drpldt: *mut f64,
    _stran: *const f64,
    dstran: *const f64,
    _time: *const f64,
    _dtime: *const f64,
    _temp: *const f64,
    _dtemp: *const f64,
    predef: *const f64,
    dpred: *const f64,
    _cmname: *const c_char,
    ndi: *const c_int,
    nshr: *const c_int,
    ntens: *const c_int,
    nstatv: *const c_int,
    props: *const f64,
    nprops: *const c_int,
    _coords: *const f64,
    _drot: *const f64,
    pnewdt: *mut f64,
    _celent: *const f64,
    _dfgrd0: *const f64,
    _dfgrd1: *const f64,
    noel: *const c_int,
    npt: *const c_int,
    _layer: *const c_int,
    _kspt: *const c_int,
    _jstep: *const c_int,
    _kinc: *const c_int,
    msg: *mut c_char,
    msg_len: c_int,
) -> BreakageStatus {
    let args = umat_args!(
        stress, statev, ddsdde, sse, spd, dstran, ndi, nshr, ntens, nstatv, props, nprops, pnewdt,
        noel, npt, predef, dpred
    );
    let (status, text) = match guard(|| umat_call(&args)) {
        Ok(Ok(())) => (BreakageStatus::BreakageOk, String::new()),
        Ok(Err(Failure::CutBack(m))) => (BreakageStatus::BreakageCutBack, m),
        Ok(Err(Failure::Fatal(m))) => (BreakageStatus::BreakageInvalidInput, m),
        Err(panic) => {
            if !pnewdt.is_null() {
                *pnewdt = lowered_pnewdt(*pnewdt);
            }
            (BreakageStatus::BreakageInternalError, panic)
        }
    };
    write_message(msg, msg_len.max(0) as usize, &text);
    status
}
