//! Calling a UMAT through its C ABI, as ABAQUS/Standard does.

use std::ffi::c_char;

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

/// One material point driven through a UMAT, in ABAQUS conventions (tension positive,
/// order 11, 22, 33, 12, 13, 23, engineering shear).
pub struct MaterialPoint {
    umat: UmatFn,
    /// Material constants (PROPS).
    pub props: Vec<f64>,
    /// Stress (Pa).
    pub stress: Vec<f64>,
    /// Total strain.
    pub strain: Vec<f64>,
    /// State variables (STATEV).
    pub statev: Vec<f64>,
    /// Tangent DDSDDE, column-major.
    pub ddsdde: Vec<f64>,
    /// Specific elastic strain energy SSE (J/m³).
    pub sse: f64,
    /// Specific dissipation SPD (J/m³).
    pub spd: f64,
    ndi: i32,
    nshr: i32,
    time: f64,
    kinc: i32,
}

/// What became of an increment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Increment {
    /// Accepted.
    Done,
    /// The UMAT asked for a smaller increment (PNEWDT < 1); the state was not advanced.
    CutBack(f64),
}

impl MaterialPoint {
    /// A point with zero stress and state, calling `umat` with `ndi` direct and `nshr`
    /// shear components and `nstatv` state variables.
    pub fn new(umat: UmatFn, props: Vec<f64>, ndi: i32, nshr: i32, nstatv: usize) -> Self {
        let n = (ndi + nshr) as usize;
        MaterialPoint {
            umat,
            props,
            stress: vec![0.0; n],
            strain: vec![0.0; n],
            statev: vec![0.0; nstatv],
            ddsdde: vec![0.0; n * n],
            sse: 0.0,
            spd: 0.0,
            ndi,
            nshr,
            time: 0.0,
            kinc: 0,
        }
    }

    /// Calls the UMAT with strain increment `dstran` over `dtime`; the point is advanced
    /// only when the UMAT accepts the increment.
    pub fn increment(&mut self, dstran: &[f64], dtime: f64) -> Increment {
        let n = (self.ndi + self.nshr) as usize;
        assert_eq!(dstran.len(), n);
        let mut stress = self.stress.clone();
        let mut statev = self.statev.clone();
        let (mut sse, mut spd, mut scd, mut rpl, mut drpldt) = (self.sse, self.spd, 0.0, 0.0, 0.0);
        let (mut ddsddt, mut drplde) = (vec![0.0; n], vec![0.0; n]);
        let time = [self.time, self.time];
        let (temp, dtemp, predef, dpred) = (293.15, 0.0, [0.0], [0.0]);
        let mut cmname = [b' ' as c_char; 80];
        for (c, b) in cmname.iter_mut().zip(b"BREAKAGE") {
            *c = *b as c_char;
        }
        let (ntens, nstatv, nprops) = (n as i32, self.statev.len() as i32, self.props.len() as i32);
        let coords = [0.0; 3];
        let eye = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let mut pnewdt = 1.0e36;
        let celent = 1.0;
        let (noel, npt, layer, kspt) = (1, 1, 1, 1);
        let jstep = [1, 1, 0, 0];
        self.kinc += 1;
        let kinc = self.kinc;
        // SAFETY: every array has the size the UMAT contract gives for these dimensions.
        unsafe {
            (self.umat)(
                stress.as_mut_ptr(),
                statev.as_mut_ptr(),
                self.ddsdde.as_mut_ptr(),
                &mut sse,
                &mut spd,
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
                &self.ndi,
                &self.nshr,
                &ntens,
                &nstatv,
                self.props.as_ptr(),
                &nprops,
                coords.as_ptr(),
                eye.as_ptr(),
                &mut pnewdt,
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
        if pnewdt < 1.0 {
            return Increment::CutBack(pnewdt);
        }
        self.stress = stress;
        self.statev = statev;
        self.sse = sse;
        self.spd = spd;
        for (e, d) in self.strain.iter_mut().zip(dstran) {
            *e += d;
        }
        self.time += dtime;
        Increment::Done
    }
}
