//! `vumat_` (the exact ABAQUS/Explicit argument list, double precision) and
//! `breakage_vumat_f64` / `breakage_vumat_f32` (the same list for the Fortran shim, in
//! either precision, with a status and a message).

use super::boundary::{guard, read_int, slice, slice_mut, write_message, BreakageStatus, MAX_LEN};
use crate::abaqus::explicit::{self, name_is_plane_stress, Block, BlockReport, Real};
use crate::abaqus::standard::Failure;
use crate::model::Settings;
use std::ffi::{c_char, c_int};

/// The pointers of a VUMAT call that the material reads or writes.
struct VumatArgs<R> {
    nblock: *const c_int,
    ndir: *const c_int,
    nshr: *const c_int,
    nstatev: *const c_int,
    nfieldv: *const c_int,
    nprops: *const c_int,
    lanneal: *const c_int,
    step_time: *const R,
    total_time: *const R,
    cmname: *const c_char,
    props: *const R,
    density: *const R,
    strain_inc: *mut R,
    field_new: *const R,
    stress_old: *const R,
    state_old: *const R,
    ener_intern_old: *const R,
    ener_inelas_old: *const R,
    stress_new: *mut R,
    state_new: *mut R,
    ener_intern_new: *mut R,
    ener_inelas_new: *mut R,
}

/// Reads CMNAME: at most 80 bytes, stopping at a NUL (C hosts) or the end (Fortran).
unsafe fn read_name(p: *const c_char, buf: &mut [u8; 80]) -> &[u8] {
    if p.is_null() {
        return &buf[..0];
    }
    let mut n = 0;
    while n < 80 {
        let c = *p.add(n) as u8;
        if c == 0 {
            break;
        }
        buf[n] = c;
        n += 1;
    }
    &buf[..n]
}

/// The whole VUMAT call on raw pointers.
///
/// # Safety
/// Every non-NULL pointer must be valid for the sizes that nblock, ndir + nshr, nstatev and
/// nprops give; old and new arrays must not overlap.
unsafe fn vumat_call<R: Real>(a: &VumatArgs<R>) -> Result<BlockReport, Failure> {
    let fatal = |m: String| Failure::Fatal(format!("breakage VUMAT: {m}"));
    let nblock = read_int(a.nblock, "nblock").map_err(fatal)?;
    let ndir = read_int(a.ndir, "ndir").map_err(fatal)?;
    let nshr = read_int(a.nshr, "nshr").map_err(fatal)?;
    let nstatev = read_int(a.nstatev, "nstatev").map_err(fatal)?;
    let nprops = read_int(a.nprops, "nprops").map_err(fatal)?;
    // nfieldv: NULL is no field variable (a host that passes none).
    let nfieldv = if a.nfieldv.is_null() { 0 } else { *a.nfieldv };
    if !(0..=MAX_LEN).contains(&nfieldv) {
        return Err(fatal(format!("nfieldv = {nfieldv} is not plausible")));
    }
    let layout = explicit::check_sizes(ndir, nshr, nstatev, nprops)?;
    if !(0..=MAX_LEN).contains(&nblock) {
        return Err(fatal(format!("nblock = {nblock} is not plausible")));
    }
    if nblock == 0 {
        return Ok(BlockReport::default());
    }
    let lanneal = if a.lanneal.is_null() { 0 } else { *a.lanneal };
    if a.step_time.is_null() || a.total_time.is_null() {
        return Err(fatal("stepTime or totalTime is NULL".into()));
    }
    let packaging = ((*a.step_time).get() == 0.0 && (*a.total_time).get() == 0.0) || lanneal == 1;
    let mut name = [0u8; 80];
    let plane_stress = layout == crate::abaqus::ExplicitLayout::TwoDimensional
        && name_is_plane_stress(read_name(a.cmname, &mut name));
    let nc = layout.ncomp() as i32;
    let len = |per: i32| {
        nblock
            .checked_mul(per)
            .filter(|&v| v <= MAX_LEN)
            .unwrap_or(-1)
    };
    for (old, new, what) in [
        (
            a.stress_old as usize,
            a.stress_new as usize,
            "stressOld and stressNew",
        ),
        (
            a.state_old as usize,
            a.state_new as usize,
            "stateOld and stateNew",
        ),
        (
            a.ener_intern_old as usize,
            a.ener_intern_new as usize,
            "enerInternOld and enerInternNew",
        ),
        (
            a.ener_inelas_old as usize,
            a.ener_inelas_new as usize,
            "enerInelasOld and enerInelasNew",
        ),
    ] {
        if old == new && old != 0 {
            return Err(fatal(format!("{what} must be distinct arrays")));
        }
    }
    let mut block = Block {
        nblock: nblock as usize,
        layout,
        plane_stress,
        nstatev: nstatev as usize,
        props: slice(a.props, nprops, "props").map_err(fatal)?,
        // Read only by a non-local material (which checks nfieldv): NULL with nfieldv = 0
        // is the host that passes none.
        field_new: if nfieldv == 0 || a.field_new.is_null() {
            &[]
        } else {
            slice(a.field_new, len(nfieldv), "fieldNew").map_err(fatal)?
        },
        nfieldv: if a.field_new.is_null() {
            0
        } else {
            nfieldv as usize
        },
        packaging,
        density: slice(a.density, nblock, "density").map_err(fatal)?,
        strain_inc: slice_mut(a.strain_inc, len(nc), "strainInc").map_err(fatal)?,
        stress_old: slice(a.stress_old, len(nc), "stressOld").map_err(fatal)?,
        state_old: slice(a.state_old, len(nstatev), "stateOld").map_err(fatal)?,
        ener_intern_old: slice(a.ener_intern_old, nblock, "enerInternOld").map_err(fatal)?,
        ener_inelas_old: slice(a.ener_inelas_old, nblock, "enerInelasOld").map_err(fatal)?,
        stress_new: slice_mut(a.stress_new, len(nc), "stressNew").map_err(fatal)?,
        state_new: slice_mut(a.state_new, len(nstatev), "stateNew").map_err(fatal)?,
        ener_intern_new: slice_mut(a.ener_intern_new, nblock, "enerInternNew").map_err(fatal)?,
        ener_inelas_new: slice_mut(a.ener_inelas_new, nblock, "enerInelasNew").map_err(fatal)?,
    };
    // Explicit increments are tiny (the stable time step), where plain backward Euler is
    // as accurate as any scheme and cheapest; no tangent is needed.
    explicit::explicit_update(&mut block, &Settings::backward_euler())
}

/// The message for points that could not be integrated, if any.
fn failure_message(r: &BlockReport, nblock: *const c_int) -> Option<String> {
    let (i, e) = r.first_failure?;
    let n = if nblock.is_null() {
        0
    } else {
        unsafe { *nblock }
    };
    Some(format!(
        "breakage VUMAT: {} of {n} points could not be integrated and keep their stress and \
         state (first: block point {}: {e})",
        r.failed,
        i + 1
    ))
}

unsafe fn status_of<R: Real>(a: &VumatArgs<R>, msg: *mut c_char, msg_len: c_int) -> BreakageStatus {
    let (status, text) = match guard(|| vumat_call(a)) {
        Ok(Ok(r)) => match failure_message(&r, a.nblock) {
            None => (BreakageStatus::BreakageOk, String::new()),
            Some(m) => (BreakageStatus::BreakageCutBack, m),
        },
        Ok(Err(Failure::CutBack(m))) => (BreakageStatus::BreakageCutBack, m),
        Ok(Err(Failure::Fatal(m))) => (BreakageStatus::BreakageInvalidInput, m),
        Err(p) => (BreakageStatus::BreakageInternalError, p),
    };
    write_message(msg, msg_len.max(0) as usize, &text);
    status
}

macro_rules! vumat_args {
    ($($name:ident),*) => { VumatArgs { $($name),* } };
}

/// ABAQUS/Explicit VUMAT with the exact argument list, double precision (33 arguments by
/// reference, then the hidden length of cmname, declared as `size_t` so that the type is
/// the host's `abaqus_host::VumatFn`, and never read: a host may pass an `int` or
/// nothing.) CMNAME is read up to 80 bytes or a NUL. A material name ending in `PSTRESS` makes 2D calls plane stress. Every output is written for every point.
/// Fatal input (bad props, nstatev < 6, nprops < 6, unsupported ndir/nshr, a non-positive
/// density, a corrupt state, a NULL array) prints a message on standard error and stops the
/// process with exit status 2, as XPLB_EXIT does. A point that cannot be integrated keeps
/// its stress and state, with a warning on standard error. Exported with the `direct-abi`
/// feature (on by default).
///
/// # Safety
/// The pointers must be valid for the sizes the call declares, as in any VUMAT call; NULL
/// is accepted for every argument the material does not use.
#[cfg(feature = "direct-abi")]
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn vumat_(
    nblock: *const c_int,
    ndir: *const c_int,
    nshr: *const c_int,
    nstatev: *const c_int,
    nfieldv: *const c_int,
    nprops: *const c_int,
    lanneal: *const c_int,
    step_time: *const f64,
    total_time: *const f64,
    _dt: *const f64,
    cmname: *const c_char,
    _coord_mp: *const f64,
    _char_length: *const f64,
    props: *const f64,
    density: *const f64,
    strain_inc: *mut f64,
    _rel_spin_inc: *const f64,
    _temp_old: *const f64,
    _stretch_old: *const f64,
    _defgrad_old: *const f64,
    _field_old: *const f64,
    stress_old: *const f64,
    state_old: *const f64,
    ener_intern_old: *const f64,
    ener_inelas_old: *const f64,
    _temp_new: *const f64,
    _stretch_new: *const f64,
    _defgrad_new: *const f64,
    field_new: *const f64,
    stress_new: *mut f64,
    state_new: *mut f64,
    ener_intern_new: *mut f64,
    ener_inelas_new: *mut f64,
    _cmname_len: usize,
) {
    let args = vumat_args!(
        nblock,
        ndir,
        nshr,
        nstatev,
        nfieldv,
        nprops,
        lanneal,
        step_time,
        total_time,
        cmname,
        props,
        density,
        strain_inc,
        field_new,
        stress_old,
        state_old,
        ener_intern_old,
        ener_inelas_old,
        stress_new,
        state_new,
        ener_intern_new,
        ener_inelas_new
    );
    match guard(|| vumat_call(&args)) {
        Ok(Ok(r)) => {
            if let Some(m) = failure_message(&r, nblock) {
                eprintln!("{m}");
            }
        }
        Ok(Err(f)) => {
            eprintln!("{}", f.message());
            eprintln!("breakage VUMAT: stopping the analysis (fatal input)");
            std::process::exit(2);
        }
        Err(panic) => eprintln!("{panic}"),
    }
}

/// The VUMAT for the Fortran shim compiled in double precision: the same 33 arguments, then
/// a message buffer and its length (by value). Returns `BREAKAGE_OK`, `BREAKAGE_CUT_BACK`
/// (some points kept their old stress and state: warn), `BREAKAGE_INVALID_INPUT` (call
/// XPLB_ABQERR and XPLB_EXIT with the message) or `BREAKAGE_INTERNAL_ERROR`.
///
/// # Safety
/// As for `vumat_`; `msg` must be NULL or hold `msg_len` writable bytes.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn breakage_vumat_f64(
    nblock: *const c_int,
    ndir: *const c_int,
    nshr: *const c_int,
    nstatev: *const c_int,
    nfieldv: *const c_int,
    nprops: *const c_int,
    lanneal: *const c_int,
    step_time: *const f64,
    total_time: *const f64,
    _dt: *const f64,
    cmname: *const c_char,
    _coord_mp: *const f64,
    _char_length: *const f64,
    props: *const f64,
    density: *const f64,
    strain_inc: *mut f64,
    _rel_spin_inc: *const f64,
    _temp_old: *const f64,
    _stretch_old: *const f64,
    _defgrad_old: *const f64,
    _field_old: *const f64,
    stress_old: *const f64,
    state_old: *const f64,
    ener_intern_old: *const f64,
    ener_inelas_old: *const f64,
    _temp_new: *const f64,
    _stretch_new: *const f64,
    _defgrad_new: *const f64,
    field_new: *const f64,
    stress_new: *mut f64,
    state_new: *mut f64,
    ener_intern_new: *mut f64,
    ener_inelas_new: *mut f64,
    msg: *mut c_char,
    msg_len: c_int,
) -> BreakageStatus {
    let args = vumat_args!(
        nblock,
        ndir,
        nshr,
        nstatev,
        nfieldv,
        nprops,
        lanneal,
        step_time,
        total_time,
        cmname,
        props,
        density,
        strain_inc,
        field_new,
        stress_old,
        state_old,
        ener_intern_old,
        ener_inelas_old,
        stress_new,
        state_new,
        ener_intern_new,
        ener_inelas_new
    );
    status_of(&args, msg, msg_len)
}

/// The VUMAT for the Fortran shim compiled in single precision (ABAQUS/Explicit's default):
/// as `breakage_vumat_f64` with `float` reals. The kernel computes in double precision.
///
/// # Safety
/// As for `vumat_`; `msg` must be NULL or hold `msg_len` writable bytes.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn breakage_vumat_f32(
    nblock: *const c_int,
    ndir: *const c_int,
    nshr: *const c_int,
    nstatev: *const c_int,
    nfieldv: *const c_int,
    nprops: *const c_int,
    lanneal: *const c_int,
    step_time: *const f32,
    total_time: *const f32,
    _dt: *const f32,
    cmname: *const c_char,
    _coord_mp: *const f32,
    _char_length: *const f32,
    props: *const f32,
    density: *const f32,
    strain_inc: *mut f32,
    _rel_spin_inc: *const f32,
    _temp_old: *const f32,
    _stretch_old: *const f32,
    _defgrad_old: *const f32,
    _field_old: *const f32,
    stress_old: *const f32,
    state_old: *const f32,
    ener_intern_old: *const f32,
    ener_inelas_old: *const f32,
    _temp_new: *const f32,
    _stretch_new: *const f32,
    _defgrad_new: *const f32,
    field_new: *const f32,
    stress_new: *mut f32,
    state_new: *mut f32,
    ener_intern_new: *mut f32,
    ener_inelas_new: *mut f32,
    msg: *mut c_char,
    msg_len: c_int,
) -> BreakageStatus {
    let args = vumat_args!(
        nblock,
        ndir,
        nshr,
        nstatev,
        nfieldv,
        nprops,
        lanneal,
        step_time,
        total_time,
        cmname,
        props,
        density,
        strain_inc,
        field_new,
        stress_old,
        state_old,
        ener_intern_old,
        ener_inelas_old,
        stress_new,
        state_new,
        ener_intern_new,
        ener_inelas_new
    );
    status_of(&args, msg, msg_len)
}
