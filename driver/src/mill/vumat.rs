//! Calling a VUMAT through its C ABI, as ABAQUS/Explicit does: the built-in library's
//! `vumat_`, any VUMAT shared library loaded at run time, or the linear-elastic reference
//! VUMAT below (same signature) that the solver's verification tests use.

use std::ffi::{c_char, c_int};
use std::path::Path;

/// The ABAQUS/Explicit VUMAT signature (double precision, 33 arguments by reference,
/// CMNAME's hidden length omitted as the library's `vumat_` does).
pub type VumatFn = unsafe extern "C" fn(
    *const c_int,  // nblock
    *const c_int,  // ndir
    *const c_int,  // nshr
    *const c_int,  // nstatev
    *const c_int,  // nfieldv
    *const c_int,  // nprops
    *const c_int,  // lanneal
    *const f64,    // stepTime
    *const f64,    // totalTime
    *const f64,    // dt
    *const c_char, // cmname
    *const f64,    // coordMp
    *const f64,    // charLength
    *const f64,    // props
    *const f64,    // density
    *mut f64,      // strainInc
    *const f64,    // relSpinInc
    *const f64,    // tempOld
    *const f64,    // stretchOld
    *const f64,    // defgradOld
    *const f64,    // fieldOld
    *const f64,    // stressOld
    *const f64,    // stateOld
    *const f64,    // enerInternOld
    *const f64,    // enerInelasOld
    *const f64,    // tempNew
    *const f64,    // stretchNew
    *const f64,    // defgradNew
    *const f64,    // fieldNew
    *mut f64,      // stressNew
    *mut f64,      // stateNew
    *mut f64,      // enerInternNew
    *mut f64,      // enerInelasNew
);

/// The library's VUMAT with a status and a message (`breakage_vumat_f64`): the same 33
/// arguments, then the message buffer and its length.
pub type StatusVumatFn = unsafe extern "C" fn(
    *const c_int,
    *const c_int,
    *const c_int,
    *const c_int,
    *const c_int,
    *const c_int,
    *const c_int,
    *const f64,
    *const f64,
    *const f64,
    *const c_char,
    *const f64,
    *const f64,
    *const f64,
    *const f64,
    *mut f64,
    *const f64,
    *const f64,
    *const f64,
    *const f64,
    *const f64,
    *const f64,
    *const f64,
    *const f64,
    *const f64,
    *const f64,
    *const f64,
    *const f64,
    *const f64,
    *mut f64,
    *mut f64,
    *mut f64,
    *mut f64,
    *mut c_char,
    c_int,
) -> breakage::ffi::BreakageStatus;

/// How the entry point is called.
#[derive(Clone, Copy)]
pub(crate) enum Entry {
    /// The ABAQUS signature (no status: a VUMAT reports nothing back).
    Abaqus(VumatFn),
    /// The library's status entry: points it could not integrate are counted and reported.
    Status(StatusVumatFn),
}

/// A VUMAT entry point and, for one loaded at run time, the library that holds it.
pub struct Vumat {
    pub(crate) f: Entry,
    _lib: Option<libloading::Library>,
    /// Where it comes from, for reports.
    pub origin: String,
}

impl Vumat {
    /// The built-in breakage material, through `breakage_vumat_f64`: `vumat_`'s arguments
    /// and conventions, plus a status, so that a point the material could not integrate is
    /// counted in the report rather than only printed.
    pub fn builtin() -> Self {
        Vumat {
            f: Entry::Status(breakage::ffi::breakage_vumat_f64),
            _lib: None,
            origin: format!(
                "built-in breakage {} (breakage_vumat_f64)",
                breakage::VERSION
            ),
        }
    }

    /// The built-in breakage material through the plain ABAQUS entry `vumat_`.
    pub fn builtin_abaqus() -> Self {
        Vumat {
            f: Entry::Abaqus(breakage::ffi::vumat_),
            _lib: None,
            origin: format!("built-in breakage {} (vumat_)", breakage::VERSION),
        }
    }

    /// The linear-elastic reference VUMAT (PROPS = K, G), for verification.
    pub fn linear_elastic() -> Self {
        Vumat {
            f: Entry::Abaqus(linear_elastic_vumat),
            _lib: None,
            origin: "linear-elastic reference VUMAT".into(),
        }
    }

    /// Loads `symbol` (usually `vumat_`) from the shared library at `path`.
    pub fn load(path: &Path, symbol: &str) -> Result<Self, String> {
        // SAFETY: the symbol is taken to have the ABAQUS VUMAT signature, as documented.
        let (lib, f) = unsafe { crate::umat::load_symbol::<VumatFn>(path, symbol, "VUMAT")? };
        Ok(Vumat {
            f: Entry::Abaqus(f),
            _lib: Some(lib),
            origin: format!("{} ({symbol})", path.display()),
        })
    }
}

/// Linear isotropic elasticity with the VUMAT signature: PROPS(1) = K, PROPS(2) = G (Pa);
/// `stressNew = stressOld + C : strainInc` in the corotational frame, `enerInternNew` the
/// specific internal energy by the trapezoidal rule. Any NDIR/NSHR; tensor shear strains.
///
/// # Safety
/// The pointers must be valid for the sizes nblock, ndir + nshr and nprops give.
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn linear_elastic_vumat(
    nblock: *const c_int,
    ndir: *const c_int,
    nshr: *const c_int,
    _nstatev: *const c_int,
    _nfieldv: *const c_int,
    _nprops: *const c_int,
    _lanneal: *const c_int,
    _step_time: *const f64,
    _total_time: *const f64,
    _dt: *const f64,
    _cmname: *const c_char,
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
    _state_old: *const f64,
    ener_intern_old: *const f64,
    ener_inelas_old: *const f64,
    _temp_new: *const f64,
    _stretch_new: *const f64,
    _defgrad_new: *const f64,
    _field_new: *const f64,
    stress_new: *mut f64,
    _state_new: *mut f64,
    ener_intern_new: *mut f64,
    ener_inelas_new: *mut f64,
) {
    let (n, nd, ns) = (*nblock as usize, *ndir as usize, *nshr as usize);
    let (k, g) = (*props, *props.add(1));
    let lambda = k - 2.0 * g / 3.0;
    for i in 0..n {
        let at = |c: usize| i + c * n;
        let tr: f64 = (0..nd).map(|c| *strain_inc.add(at(c))).sum();
        let mut work = 0.0;
        for c in 0..nd + ns {
            let de = *strain_inc.add(at(c));
            let ds = if c < nd {
                lambda * tr + 2.0 * g * de
            } else {
                2.0 * g * de
            };
            let so = *stress_old.add(at(c));
            let sn = so + ds;
            *stress_new.add(at(c)) = sn;
            let weight = if c < nd { 1.0 } else { 2.0 };
            work += weight * 0.5 * (so + sn) * de;
        }
        *ener_intern_new.add(i) = *ener_intern_old.add(i) + work / *density.add(i);
        *ener_inelas_new.add(i) = *ener_inelas_old.add(i);
    }
}
