//! Calling a UMAT through its C ABI, as ABAQUS/Standard does: the built-in library's
//! `umat_`, or any ABAQUS UMAT shared library loaded at run time.

use crate::library::{BreakageInfo, BreakageLayout};
use crate::point::scene::Scene;
use abaqus_host::{Library, UmatCall, UmatFn};
use std::path::Path;

/// A UMAT entry point and, for one loaded at run time, the library that holds it.
pub struct Umat {
    f: UmatFn,
    _lib: Option<Library>,
    /// Where it comes from, for reports.
    pub origin: String,
    /// What it says of itself when it is the breakage material; `None` for a foreign UMAT.
    pub breakage: Option<BreakageInfo>,
}

impl Umat {
    /// Where the breakage material keeps B and its dissipations in the rows' STATEV for
    /// `scene`: `None` unless this UMAT says it is the breakage material (a foreign UMAT is
    /// never read as one, whatever its PROPS), the PROPS are the breakage model's and NSTATV
    /// leaves room.
    pub fn breakage_layout(&self, scene: &Scene) -> Option<BreakageLayout> {
        scene.params?;
        self.breakage.as_ref()?.layout(scene.nstatv)
    }

    /// The built-in breakage material (this build's `umat_`).
    pub fn builtin() -> Self {
        Umat {
            f: breakage::ffi::umat_,
            _lib: None,
            origin: format!("built-in breakage {}", breakage::VERSION),
            breakage: Some(BreakageInfo::builtin()),
        }
    }

    /// Loads `symbol` (usually `umat_`) from the shared library at `path`. The library is
    /// foreign unless it says it is the breakage material.
    pub fn load(path: &Path, symbol: &str) -> Result<Self, String> {
        // SAFETY: the symbol is taken to have the ABAQUS UMAT signature, as documented.
        let (lib, f, breakage, origin) =
            unsafe { crate::library::open_entry::<UmatFn>(path, symbol, "foreign UMAT")? };
        Ok(Umat {
            f,
            origin,
            _lib: Some(lib),
            breakage,
        })
    }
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
    /// The UMAT's arguments, PROPS and CMNAME set once and reused by every trial.
    call: std::cell::RefCell<UmatCall>,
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
    /// A point at `stress` with `statev`, material name `name`.
    pub fn new(
        umat: &'a Umat,
        props: Vec<f64>,
        stress: [f64; 6],
        statev: Vec<f64>,
        name: &str,
    ) -> Self {
        let call = UmatCall::new(3, 3, props, statev.len(), name);
        MaterialPoint {
            umat,
            call: std::cell::RefCell::new(call),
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
        let mut c = self.call.borrow_mut();
        c.stress = self.stress;
        c.statev.copy_from_slice(&self.statev);
        (c.sse, c.spd) = (self.sse, self.spd);
        c.stran = self.strain;
        c.dstran = *dstran;
        c.time = [self.time, self.time];
        c.dtime = dtime;
        c.kinc = self.kinc + 1;
        c.pnewdt = 1.0e36;
        // Outputs start as a fresh call's would: nothing of the last trial leaks in.
        c.ddsdde = [0.0; 36];
        (c.scd, c.rpl, c.drpldt) = (0.0, 0.0, 0.0);
        (c.ddsddt, c.drplde) = ([0.0; 6], [0.0; 6]);
        // SAFETY: `f` is a UMAT; the call owns arrays of the sizes it declares.
        unsafe { c.call(self.umat.f) };
        Trial {
            stress: c.stress,
            statev: c.statev.clone(),
            ddsdde: c.ddsdde,
            sse: c.sse,
            spd: c.spd,
            pnewdt: c.pnewdt,
        }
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
