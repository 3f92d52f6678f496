//! One ABAQUS/Standard (UMAT) material-point update, on safe slices.
//!
//! Everything the UMAT contract asks is decided here: which sizes are acceptable, which
//! inputs are fatal (stop the analysis) and which ask for a smaller increment, plane
//! stress, the open-point stiffness, SSE and SPD. The `extern "C"` layer only turns
//! pointers into slices and copies the result out.

use super::convert::{self, Hypothesis};
use super::layout::{self, NPROPS_REQUIRED, NSTATV_REQUIRED};
use crate::model::{
    self, elastic_tangent, integrate, Drive, ElasticStep, IntegrationError, Outcome, ParamId,
    Params, Scheme, Settings, State, Sym, Tangent, Update,
};
use std::fmt;

/// Stiffness returned in DDSDDE for an open (stress-free) point, as a fraction of its
/// elastic stiffness. The exact tangent there is zero, which would leave the host's global
/// stiffness singular; this keeps it regular without affecting the converged solution.
pub const OPEN_STIFFNESS_RATIO: f64 = 1e-6;

/// Where a material point is, for messages (NOEL, NPT; `None` when the host passed NULL).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Where {
    /// Element number NOEL.
    pub noel: Option<i32>,
    /// Integration point NPT.
    pub npt: Option<i32>,
}

impl fmt::Display for Where {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let show = |v: Option<i32>| v.map_or_else(|| "?".to_string(), |v| v.to_string());
        write!(
            f,
            "element {}, integration point {}",
            show(self.noel),
            show(self.npt)
        )
    }
}

/// Why a call produced no result.
#[derive(Debug, Clone, PartialEq)]
pub enum Failure {
    /// Bad input (properties, sizes, state): the analysis must stop (ABAQUS: XIT).
    Fatal(String),
    /// The increment could not be integrated: ask the host for a smaller one (PNEWDT).
    CutBack(String),
}

impl Failure {
    /// The message.
    pub fn message(&self) -> &str {
        match self {
            Failure::Fatal(m) | Failure::CutBack(m) => m,
        }
    }
}

/// Factor by which PNEWDT asks the host to shrink the increment after a failed local solve.
pub const CUTBACK_FACTOR: f64 = 0.25;

/// The portable PNEWDT update on a failed increment: only ever lowered. ABAQUS starts it
/// large, CalculiX at -1 (where any positive value requests a cut-back).
pub fn lowered_pnewdt(incoming: f64) -> f64 {
    if incoming > 0.0 {
        incoming.min(CUTBACK_FACTOR)
    } else {
        CUTBACK_FACTOR
    }
}

fn fatal<T>(at: Where, msg: String) -> Result<T, Failure> {
    Err(Failure::Fatal(format!("breakage UMAT: {msg} ({at})")))
}

/// Checks NDI, NSHR, NTENS, NSTATV and NPROPS before anything is read.
#[inline]
pub fn check_sizes(
    ndi: i32,
    nshr: i32,
    ntens: i32,
    nstatv: i32,
    nprops: i32,
    at: Where,
) -> Result<Hypothesis, Failure> {
    let Some(h) = Hypothesis::from_ndi_nshr(ndi, nshr) else {
        return fatal(
            at,
            format!(
                "NDI = {ndi}, NSHR = {nshr} is not supported: use (3, 3) for 3D solids, (3, 1) \
                 for plane strain and axisymmetry or (2, 1) for plane stress"
            ),
        );
    };
    if ntens as i64 != (ndi + nshr) as i64 {
        return fatal(
            at,
            format!("NTENS = {ntens} does not equal NDI + NSHR = {}", ndi + nshr),
        );
    }
    if nstatv < NSTATV_REQUIRED as i32 {
        return fatal(
            at,
            format!(
                "NSTATV = {nstatv} is too small: the material needs at least {NSTATV_REQUIRED} \
                 state variables (*DEPVAR, {NSTATV_REQUIRED}; {} with the diagnostics)",
                layout::STATEV.len()
            ),
        );
    }
    if nprops < NPROPS_REQUIRED as i32 {
        return fatal(
            at,
            format!(
                "NPROPS = {nprops} is too small: the material needs {NPROPS_REQUIRED} constants \
                 (*USER MATERIAL, CONSTANTS={NPROPS_REQUIRED}: K, G, Ec, M, omega, theta)"
            ),
        );
    }
    Ok(h)
}

/// Validated material parameters from PROPS.
pub fn params_from_props(props: &[f64], at: Where) -> Result<Params, Failure> {
    Params::from_slice(props).or_else(|e| {
        fatal(
            at,
            format!("PROPS({}) = {}", layout::props_index(e.param) + 1, e),
        )
    })
}

/// The integration settings PROPS(7) asks for, over `base`: absent or 0, the default
/// scheme and accuracy; in (0, 0.1], the accuracy of the error-controlled (Richardson)
/// scheme; negative, plain backward Euler.
#[inline(always)]
pub fn settings_from_props(props: &[f64], base: &Settings, at: Where) -> Result<Settings, Failure> {
    let Some(&v) = props.get(6) else {
        return Ok(*base);
    };
    if v == 0.0 {
        Ok(*base)
    } else if v < 0.0 && v.is_finite() {
        Ok(Settings {
            scheme: Scheme::BackwardEuler,
            ..*base
        })
    } else if v > 0.0 && v <= 0.1 {
        Ok(Settings {
            scheme: Scheme::Richardson,
            accuracy: v,
            ..*base
        })
    } else {
        fatal(
            at,
            format!(
                "PROPS(7) = {v} (integration accuracy) is out of range: valid is 0 (default), \
                 (0, 0.1] (accuracy of the error-controlled scheme) or < 0 (plain backward Euler)"
            ),
        )
    }
}

/// The field variables a call is given, where a non-local material reads its averaged
/// breakage energy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fields<'a> {
    /// The host passes none (NPRED = 0, or the arrays are NULL).
    None,
    /// ABAQUS/Standard: the values at the start of the increment and their increments
    /// (PREDEF and DPRED), as many as the host passes; the material reads the end value
    /// `PREDEF(k) + DPRED(k)`.
    Standard {
        /// PREDEF.
        predef: &'a [f64],
        /// DPRED.
        dpred: &'a [f64],
    },
    /// The averaged breakage energy itself (J/m³): the C API's hosts, which pass no field
    /// variables.
    Average(f64),
}

impl Fields<'_> {
    /// The end value of field variable `k` (0-based), or how many the host passes.
    fn value(&self, k: usize) -> Result<f64, usize> {
        match *self {
            Fields::None => Err(0),
            Fields::Standard { predef, dpred } => match (predef.get(k), dpred.get(k)) {
                (Some(a), Some(d)) => Ok(a + d),
                _ => Err(predef.len().min(dpred.len())),
            },
            Fields::Average(v) => Ok(v),
        }
    }
}

/// The non-local driving force of a call: `None` for a local material (PROPS(8) absent or
/// 0); for a non-local one, PROPS(9)'s `m` and the averaged breakage energy of the field
/// variable PROPS(10) at the end of the increment ([`Fields`]). Fatal: PROPS(8) to
/// PROPS(10) out of range, NSTATV below [`layout::NSTATV_NONLOCAL`] (the material writes its
/// `EB` there for the host to average), no such field variable, or a field value that is not
/// a finite, non-negative energy. `who` names the routine in the message.
pub fn drive_from_field(
    props: &[f64],
    nstatv: usize,
    fields: Fields<'_>,
    who: &str,
    at: Where,
) -> Result<Option<Drive>, Failure> {
    let fatal = |m: String| Err(Failure::Fatal(format!("breakage {who}: {m} ({at})")));
    let nl = match layout::nonlocal_from_props(props) {
        Ok(None) => return Ok(None),
        Ok(Some(nl)) => nl,
        Err(m) => return fatal(m),
    };
    if nstatv < layout::NSTATV_NONLOCAL {
        return fatal(format!(
            "NSTATV = {nstatv} is too small for a non-local material (PROPS(8) = R = {} m): it \
             writes its breakage energy EB to STATEV({}) for the host to average, so it needs \
             *DEPVAR, {}",
            nl.radius,
            layout::NSTATV_NONLOCAL,
            layout::NSTATV_NONLOCAL
        ));
    }
    let average = match fields.value(nl.field) {
        Ok(v) => v,
        Err(count) => {
            return fatal(format!(
                "the material is non-local (PROPS(8) = R = {} m) and reads the averaged breakage \
             energy from field variable {} (PROPS(10)), but the host passes {} field \
             variable(s): define the field (our solvers: the scene's non-local averaging; \
             ABAQUS: a predefined field set by the user's subroutines), or set PROPS(8) = 0 \
             for the local material",
                nl.radius,
                nl.field + 1,
                count
            ))
        }
    };
    match Drive::new(nl.m, average) {
        Ok(d) => Ok(Some(d)),
        Err(m) => fatal(format!("field variable {} (PROPS(10)): {m}", nl.field + 1)),
    }
}

/// The result of one UMAT update, in the host's conventions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StandardResult {
    /// STRESS at the end of the increment (first NTENS entries used).
    pub stress: [f64; 6],
    /// The model state at the end (for STATEV).
    pub state: State,
    /// Whether the point is open (stress free).
    pub open: bool,
    /// Newton iterations (return mapping, summed over the plane-stress iterations).
    pub iterations: usize,
    /// DDSDDE, column-major NTENS × NTENS (first NTENS² entries used).
    pub ddsdde: [f64; 36],
    /// SSE: free energy per unit volume at the end (J/m³).
    pub sse: f64,
    /// SPD: total dissipation per unit volume at the end (J/m³).
    pub spd: f64,
    /// The local breakage energy `E_B` at the end (J/m³), STATEV(10).
    pub eb: f64,
}

impl StandardResult {
    /// Writes STATEV as far as `statev` reaches.
    pub fn write_statev(&self, statev: &mut [f64]) {
        layout::write_statev(&self.state, self.open, self.iterations, self.eb, statev);
    }
}

/// The elastic step of a UMAT call in the host's layout (3D and plane strain): the end
/// stress, the degraded moduli of its isotropic DDSDDE, SSE and SPD. STATEV is unchanged but
/// for the diagnostics (opening flag and iteration count, both zero).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HostElastic {
    /// STRESS at the end (first NTENS entries used).
    pub stress: [f64; 6],
    /// Degraded bulk modulus `(1-ϑB) K` (Pa).
    pub k: f64,
    /// Degraded shear modulus `(1-ϑB) G` (Pa).
    pub g: f64,
    /// SSE: free energy per unit volume at the end (J/m³).
    pub sse: f64,
    /// SPD: total dissipation per unit volume (J/m³), unchanged by the step.
    pub spd: f64,
    /// The local breakage energy `E_B` at the end (J/m³), STATEV(10).
    pub eb: f64,
}

/// Checks everything a UMAT call's arrays must satisfy before a step is taken: PROPS
/// (fatal), plane stress with a small M (fatal), STRESS, STATEV and B (fatal), and DSTRAN
/// (not finite: a cut-back). Returns the integration settings PROPS(7) asks for over `base`.
#[inline(always)]
pub fn check_inputs(
    h: Hypothesis,
    props: &[f64],
    stress: &[f64],
    statev: &[f64],
    dstran: &[f64],
    base: &Settings,
    at: Where,
) -> Result<Settings, Failure> {
    Params::check_slice(props).or_else(|e| {
        fatal(
            at,
            format!("PROPS({}) = {}", layout::props_index(e.param) + 1, e),
        )
    })?;
    let settings = settings_from_props(props, base, at)?;
    let m = props[layout::props_index(ParamId::M)];
    if h == Hypothesis::PlaneStress && m <= 1.5 {
        return fatal(
            at,
            format!(
                "PROPS(4) = M = {m} is too small for plane stress (NDI = 2): with sigma33 = 0 \
                 every compressive state has q/p >= 3/2, so a cohesionless material with \
                 M <= 1.5 carries no load; use plane strain (NDI = 3, NSHR = 1)"
            ),
        );
    }
    match bad_input(stress, statev, dstran) {
        None => Ok(settings),
        Some(BadInput::Stress(i, v)) => fatal(at, format!("STRESS({}) = {v} is not finite", i + 1)),
        Some(BadInput::Statev(i, v)) => fatal(at, format!("STATEV({}) = {v} is not finite", i + 1)),
        Some(BadInput::B(b)) => fatal(
            at,
            format!("STATEV(1) = B = {b} is outside [0, 1): initialise it (0 for unbroken sand)"),
        ),
        Some(BadInput::Dstran(i, v)) => Err(Failure::CutBack(format!(
            "breakage UMAT: DSTRAN({}) = {v} is not finite; asking for a smaller increment ({at})",
            i + 1
        ))),
    }
}

/// A point's input value the UMAT refuses, by array and (0-based) component: what
/// [`check_inputs`] words in ABAQUS's names and another host (the Python module) in its own.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BadInput {
    /// A stress component that is not finite (fatal).
    Stress(usize, f64),
    /// One of the first [`NSTATV_REQUIRED`] state variables that is not finite (fatal).
    Statev(usize, f64),
    /// B (STATEV(1)) outside [0, 1) (fatal).
    B(f64),
    /// A strain increment component that is not finite (a cut-back: a smaller increment).
    Dstran(usize, f64),
}

/// The first input value the UMAT refuses, in the order it checks them: the stress, the
/// state, B, the strain increment. `statev` holds at least [`NSTATV_REQUIRED`] values (the
/// sizes are checked first).
#[inline(always)]
pub fn bad_input(stress: &[f64], statev: &[f64], dstran: &[f64]) -> Option<BadInput> {
    let not_finite = |a: &[f64]| a.iter().position(|v| !v.is_finite()).map(|i| (i, a[i]));
    let statev = &statev[..NSTATV_REQUIRED.min(statev.len())];
    if let Some((i, v)) = not_finite(stress) {
        return Some(BadInput::Stress(i, v));
    }
    if let Some((i, v)) = not_finite(statev) {
        return Some(BadInput::Statev(i, v));
    }
    if let Some(&b) = statev.first().filter(|b| !(0.0..1.0).contains(*b)) {
        return Some(BadInput::B(b));
    }
    not_finite(dstran).map(|(i, v)| BadInput::Dstran(i, v))
}

/// The elastic step of a call whose inputs passed [`check_inputs`] (its PROPS are not checked
/// again: pass only those), worked in the host's
/// layout (tension positive, engineering shear in `dstran`) with no conversion and no
/// trigonometry: `σ_n + (1-ϑB)(λ tr Δε I + 2G Δε)`. `None` where the step is not elastic
/// (crushing, opening, the apex, plane stress, a non-finite result): the full step decides.
#[inline(always)]
pub fn elastic_step(
    h: Hypothesis,
    props: &[f64],
    settings: &Settings,
    stress: &[f64],
    statev: &[f64],
    dstran: &[f64],
) -> Option<HostElastic> {
    // A non-local material's yield function reads the field: the full step decides.
    if h == Hypothesis::PlaneStress || layout::asks_nonlocal(props) {
        return None;
    }
    // PROPS passed check_inputs: not checked twice.
    let es = ElasticStep::from_checked_slice(props, settings);
    let (b, n) = (statev[0], h.ntens());
    let (k, g) = es.moduli(b);
    let lam_tr = (k - 2.0 / 3.0 * g) * (dstran[0] + dstran[1] + dstran[2]);
    let mut out = [0.0; 6];
    for i in 0..3 {
        out[i] = stress[i] + 2.0 * g * dstran[i] + lam_tr;
    }
    for i in 3..n {
        out[i] = stress[i] + g * dstran[i];
    }
    let mean = (out[0] + out[1] + out[2]) / 3.0;
    let dev2 = (out[0] - mean).powi(2) + (out[1] - mean).powi(2) + (out[2] - mean).powi(2);
    let shear2: f64 = out[3..n].iter().map(|v| v * v).sum();
    let q2 = 1.5 * (dev2 + 2.0 * shear2);
    if !es.admits(b, -mean, q2) {
        return None;
    }
    let sse = 0.5 * (mean * mean / k + q2 / (3.0 * g));
    let spd = statev[3] + statev[4] + statev[5] + statev.get(6).copied().unwrap_or(0.0);
    let finite = out[..n].iter().all(|v| v.is_finite()) && sse.is_finite() && spd.is_finite();
    // E_B = ϑ Ψ / (1-ϑB), Ψ = sse.
    let eb = es.breakage_energy(b, sse);
    finite.then_some(HostElastic {
        stress: out,
        k,
        g,
        sse,
        spd,
        eb,
    })
}

/// One UMAT update. `stress` and `dstran` have NTENS entries (host order, tension positive,
/// engineering shear in `dstran`), `statev` at least [`NSTATV_REQUIRED`]. Sizes must have
/// passed [`check_sizes`]. The total strain STRAN is not needed: the elastic strain is
/// recovered from the stress.
#[allow(clippy::too_many_arguments)]
pub fn standard_update(
    h: Hypothesis,
    props: &[f64],
    stress: &[f64],
    statev: &[f64],
    dstran: &[f64],
    fields: Fields<'_>,
    settings: &Settings,
    want_tangent: bool,
    at: Where,
) -> Result<StandardResult, Failure> {
    let settings = &check_inputs(h, props, stress, statev, dstran, settings, at)?;
    let drive = drive_from_field(props, statev.len(), fields, "UMAT", at)?;
    // The elastic fast path: every scheme gives the elastic step where the trial state
    // stays inside the yield surface.
    if let Some(e) = elastic_step(h, props, settings, stress, statev, dstran) {
        let mut out = StandardResult {
            stress: e.stress,
            state: layout::state_from_statev(statev, convert::stress_from_host(h, &e.stress)),
            open: false,
            iterations: 0,
            ddsdde: [0.0; 36],
            sse: e.sse,
            spd: e.spd,
            eb: e.eb,
        };
        if want_tangent {
            convert::isotropic_to_host(h, e.k, e.g, &mut out.ddsdde);
        }
        return Ok(out);
    }
    stepped_update(
        h,
        props,
        stress,
        statev,
        dstran,
        drive,
        settings,
        want_tangent,
        at,
    )
}

/// The update of a call whose inputs passed [`check_inputs`] and whose step is not elastic
/// (or is plane stress, or non-local): the integration with its tangent (for a non-local
/// material, `drive` from [`drive_from_field`], the tangent with the field held fixed).
#[allow(clippy::too_many_arguments)]
pub fn stepped_update(
    h: Hypothesis,
    props: &[f64],
    stress: &[f64],
    statev: &[f64],
    dstran: &[f64],
    drive: Option<Drive>,
    settings: &Settings,
    want_tangent: bool,
    at: Where,
) -> Result<StandardResult, Failure> {
    let par = params_from_props(props, at)?.with_drive(drive);
    let state = layout::state_from_statev(statev, convert::stress_from_host(h, stress));
    let dstrain = convert::strain_from_host(h, dstran);
    let cut = |e: IntegrationError| {
        Failure::CutBack(format!(
            "breakage UMAT: {e}; asking for a smaller increment ({at})"
        ))
    };
    // (end state, outcome, the tangent where the step computed one, iterations).
    let (new, outcome, tangent, iterations) = match h {
        Hypothesis::PlaneStress => {
            let (u, it, _) = plane_stress(&par, &state, dstrain, settings).map_err(cut)?;
            (u.state, u.outcome, u.tangent, it)
        }
        _ => {
            let u = integrate(&par, &state, &dstrain, settings, want_tangent).map_err(cut)?;
            (u.state, u.outcome, u.tangent, u.iterations)
        }
    };

    let mut out = StandardResult {
        stress: [0.0; 6],
        state: new,
        open: outcome == Outcome::Open,
        iterations,
        ddsdde: [0.0; 36],
        sse: model::free_energy(&par, &new.stress, new.b),
        spd: new.dissipation(),
        eb: model::breakage_energy(&par, &new.stress, new.b),
    };
    convert::stress_to_host(h, &new.stress, &mut out.stress);
    if want_tangent {
        let c = match (outcome, tangent) {
            (Outcome::Open, _) | (_, None) => OPEN_STIFFNESS_RATIO * elastic_tangent(&par, new.b),
            (_, Some(c)) => c,
        };
        let written = match h {
            Hypothesis::PlaneStress => convert::plane_stress_tangent(&c, &mut out.ddsdde),
            _ => {
                convert::tangent_to_host(h, &c, &mut out.ddsdde);
                true
            }
        };
        if !written {
            let soft = OPEN_STIFFNESS_RATIO * elastic_tangent(&par, new.b);
            convert::plane_stress_tangent(&soft, &mut out.ddsdde);
        }
    }
    let n = h.ntens();
    let finite = out.stress[..n].iter().all(|v| v.is_finite())
        && out.ddsdde[..n * n].iter().all(|v| v.is_finite())
        && out.sse.is_finite()
        && out.spd.is_finite()
        && out.state.b < 1.0;
    if !finite {
        return Err(Failure::CutBack(format!(
            "breakage UMAT: the update produced a non-finite value; asking for a smaller \
             increment ({at})"
        )));
    }
    Ok(out)
}

/// Plane stress: finds the thickness strain increment `Δε33` that makes `σ33 = 0`
/// (safeguarded Newton on the model's own tangent, bisection when it leaves the bracket;
/// `σ33` is non-decreasing in `ε33`). Returns the update with its full tangent, the
/// Newton iterations summed over the local calls, and the `Δε33` found (model convention).
pub fn plane_stress(
    par: &Params,
    state: &State,
    mut d: Sym,
    settings: &Settings,
) -> Result<(Update, usize, f64), IntegrationError> {
    // Elastic guess: σ33 = 0 with the degraded (ratio-free) Lamé constants.
    let lam = par.k - 2.0 / 3.0 * par.g;
    d[2] = -(state.stress[2] / (1.0 - par.theta * state.b) + lam * (d[0] + d[1]))
        / (lam + 2.0 * par.g);
    let scale = state.stress.norm().max(1e-6 * par.crushing_pressure());
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    let mut total_iter = 0;
    let mut step = d[0].abs().max(d[1].abs()).max(d[5].abs()).max(1e-9);
    for _ in 0..100 {
        let u = integrate(par, state, &d, settings, true)?;
        total_iter += u.iterations;
        let g = u.state.stress[2];
        if g.abs() <= 1e-12 * scale.max(u.state.stress.norm()) {
            return Ok((u, total_iter, d[2]));
        }
        if g > 0.0 {
            hi = hi.min(d[2]);
        } else {
            lo = lo.max(d[2]);
        }
        let slope = u.tangent.map_or(0.0, |c: Tangent| c[(2, 2)]);
        let mut next = if slope > 0.0 {
            d[2] - g / slope
        } else {
            f64::NAN
        };
        if !(next > lo && next < hi) {
            next = match (lo.is_finite(), hi.is_finite()) {
                (true, true) => 0.5 * (lo + hi),
                (true, false) => {
                    step *= 2.0;
                    lo + step
                }
                _ => {
                    step *= 2.0;
                    hi - step
                }
            };
        }
        if lo.is_finite() && hi.is_finite() && (hi - lo) <= 1e-15 * hi.abs().max(lo.abs()) {
            return Ok((u, total_iter, d[2]));
        }
        d[2] = next;
    }
    Err(IntegrationError::NotConverged {
        iterations: total_iter,
        residual: f64::NAN,
    })
}
