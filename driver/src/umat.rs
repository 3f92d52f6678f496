//! Calling a UMAT through its C ABI, as ABAQUS/Standard does: the built-in library's
//! `umat_`, or any ABAQUS UMAT shared library loaded at run time.

use std::ffi::c_char;
use std::path::Path;

/// The ABAQUS/Standard UMAT signature (37 arguments by reference).
pub type UmatFn = unsafe extern "C" fn(
    *mut f64,
    *mut f64,
    *mut f64,
    *mut f64,
    *mut f64,
    *mut f64,
    *mut f64,
    *mut f64,
    *mut f64,
    *mut f64,
    *const f64,
    *const f64,
    *const f64,
    *const f64,
    *const f64,
    *const f64,
    *const f64,
    *const f64,
    *const c_char,
    *const i32,
    *const i32,
    *const i32,
    *const i32,
    *const f64,
    *const i32,
    *const f64,
    *const f64,
    *mut f64,
    *const f64,
    *const f64,
    *const f64,
    *const i32,
    *const i32,
    *const i32,
    *const i32,
    *const i32,
    *const i32,
);

/// A UMAT entry point and, for one loaded at run time, the library that holds it.
pub struct Umat {
    f: UmatFn,
    _lib: Option<libloading::Library>,
    /// Where it comes from, for reports.
    pub origin: String,
}

impl Umat {
    /// The built-in breakage material (this build's `umat_`).
    pub fn builtin() -> Self {
        Umat {
            f: breakage::ffi::umat_,
            _lib: None,
            origin: format!("built-in breakage {}", breakage::VERSION),
        }
    }

    /// Loads `symbol` (usually `umat_`) from the shared library at `path`.
    pub fn load(path: &Path, symbol: &str) -> Result<Self, String> {
        // SAFETY: the symbol is taken to have the ABAQUS UMAT signature, as documented.
        let (lib, f) = unsafe { load_symbol::<UmatFn>(path, symbol, "UMAT")? };
        Ok(Umat {
            f,
            _lib: Some(lib),
            origin: format!("{} ({symbol})", path.display()),
        })
    }
}

/// Loads the shared library at `path` and the function `symbol` from it (`what` names the
/// kind in messages). The library must be kept alive as long as the function is used.
///
/// # Safety
/// Loading a library runs its initialisers, and `T` must be the symbol's true type.
pub unsafe fn load_symbol<T: Copy>(
    path: &Path,
    symbol: &str,
    what: &str,
) -> Result<(libloading::Library, T), String> {
    let lib = libloading::Library::new(path)
        .map_err(|e| format!("cannot load the {what} library {}: {e}", path.display()))?;
    let f = *lib
        .get::<T>(symbol.as_bytes())
        .map_err(|e| format!("{} has no symbol {symbol}: {e}", path.display()))?;
    Ok((lib, f))
}

/// What one UMAT call returned, for a trial strain increment.
#[derive(Debug, Clone)]
pub struct Trial {
    /// STRESS at the end of the increment.
    pub stress: [f64; 6],
    /// STATEV at the end.
    pub statev: Vec<f64>,
    /// DDSDDE, column-major 6×6.
    pub ddsdde: [f64; 36],
    /// SSE (J/m³).
    pub sse: f64,
    /// SPD (J/m³).
    pub spd: f64,
    /// PNEWDT as the UMAT left it (starts at 1e36; below 1 means "cut the increment").
    pub pnewdt: f64,
}

/// One 3D material point driven through a UMAT, in ABAQUS conventions (tension positive,
/// order 11, 22, 33, 12, 13, 23, engineering shear).
pub struct MaterialPoint<'a> {
    umat: &'a Umat,
    /// Material constants (PROPS).
    pub props: Vec<f64>,
    /// Stress (Pa).
    pub stress: [f64; 6],
    /// Total strain.
    pub strain: [f64; 6],
    /// State variables (STATEV).
    pub statev: Vec<f64>,
    /// SSE and SPD of the last accepted increment (J/m³).
    pub sse: f64,
    /// See `sse`.
    pub spd: f64,
    /// Tangent of the last accepted increment (column-major).
    pub ddsdde: [f64; 36],
    /// Time (s).
    pub time: f64,
    kinc: i32,
}

impl<'a> MaterialPoint<'a> {
    /// A point at `stress` with `statev`.
    pub fn new(umat: &'a Umat, props: Vec<f64>, stress: [f64; 6], statev: Vec<f64>) -> Self {
        MaterialPoint {
            umat,
            props,
            stress,
            strain: [0.0; 6],
            statev,
            sse: 0.0,
            spd: 0.0,
            ddsdde: [0.0; 36],
            time: 0.0,
            kinc: 0,
        }
    }

    /// Calls the UMAT for the strain increment `dstran` over `dtime` from the current
    /// state, without changing the point.
    pub fn trial(&self, dstran: &[f64; 6], dtime: f64) -> Trial {
        let mut t = Trial {
            stress: self.stress,
            statev: self.statev.clone(),
            ddsdde: [0.0; 36],
            sse: self.sse,
            spd: self.spd,
            pnewdt: 1.0e36,
        };
        let (mut scd, mut rpl, mut drpldt) = (0.0, 0.0, 0.0);
        let (mut ddsddt, mut drplde) = ([0.0; 6], [0.0; 6]);
        let time = [self.time, self.time];
        let (temp, dtemp, predef, dpred) = (293.15, 0.0, [0.0], [0.0]);
        let mut cmname = [b' ' as c_char; 80];
        for (c, b) in cmname.iter_mut().zip(b"BREAKAGE") {
            *c = *b as c_char;
        }
        let (ndi, nshr, ntens) = (3, 3, 6);
        let (nstatv, nprops) = (self.statev.len() as i32, self.props.len() as i32);
        let coords = [0.0; 3];
        let eye = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let celent = 1.0;
        let (noel, npt, layer, kspt) = (1, 1, 1, 1);
        let jstep = [1, 1, 0, 0];
        let kinc = self.kinc + 1;
        // SAFETY: every array has the size the UMAT contract gives for NTENS = 6.
        unsafe {
            (self.umat.f)(
                t.stress.as_mut_ptr(),
                t.statev.as_mut_ptr(),
                t.ddsdde.as_mut_ptr(),
                &mut t.sse,
                &mut t.spd,
                &mut scd,
                &mut rpl,
                ddsddt.as_mut_ptr(),
                drplde.as_mut_ptr(),
                &mut drpldt,
                self.strain.as_ptr(),
                dstran.as_ptr(),
                time.as_ptr(),
                &dtime,
                &temp,
                &dtemp,
                predef.as_ptr(),
                dpred.as_ptr(),
                cmname.as_ptr(),
                &ndi,
                &nshr,
                &ntens,
                &nstatv,
                self.props.as_ptr(),
                &nprops,
                coords.as_ptr(),
                eye.as_ptr(),
                &mut t.pnewdt,
                &celent,
                eye.as_ptr(),
                eye.as_ptr(),
                &noel,
                &npt,
                &layer,
                &kspt,
                jstep.as_ptr(),
                &kinc,
            );
        }
        t
    }

    /// Accepts a trial: the point moves to its end state.
    pub fn commit(&mut self, t: Trial, dstran: &[f64; 6], dtime: f64) {
        self.stress = t.stress;
        self.statev = t.statev;
        self.sse = t.sse;
        self.spd = t.spd;
        self.ddsdde = t.ddsdde;
        for (e, d) in self.strain.iter_mut().zip(dstran) {
            *e += d;
        }
        self.time += dtime;
        self.kinc += 1;
    }
}
