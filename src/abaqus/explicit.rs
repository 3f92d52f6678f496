//! One ABAQUS/Explicit (VUMAT) block update, on safe slices, in single or double precision.
//!
//! Arrays are Fortran `(nblock, ncomp)`, column-major: point `i`, component `k` at
//! `i + k * nblock`. Stresses and strains are in the corotational frame the host provides;
//! the model's state is scalar, so nothing needs rotating. The packaging call
//! (stepTime = totalTime = 0) answers elastically with the undamaged moduli and leaves the
//! state alone; no tangent is ever computed; elastic points take the model's fast path; no
//! heap allocation happens unless a message is formatted.

use super::convert::ExplicitLayout;
use super::layout::{self, NonLocal, NPROPS_REQUIRED, NSTATV_REQUIRED};
use super::standard::{self, Failure};
use crate::model::return_map::{StepBatch, BATCH};
use crate::model::{
    self, elastic_tangent, integrate_split, Drive, ElasticStep, IntegrationError, Params, Scheme,
    Settings, State, Sym,
};

/// A floating-point type of the host (ABAQUS/Explicit runs in single precision unless the
/// job asks for `double`).
pub trait Real: Copy {
    /// To `f64`.
    fn get(self) -> f64;
    /// From `f64` (rounded for `f32`).
    fn put(v: f64) -> Self;
    /// The largest finite value of the host's precision, as `f64`: `|v| <= LARGEST` is a
    /// branch-free test that `v` stays finite there (a hair stricter than rounding for f32).
    const LARGEST: f64;
}

impl Real for f64 {
    const LARGEST: f64 = f64::MAX;
    #[inline]
    fn get(self) -> f64 {
        self
    }
    #[inline]
    fn put(v: f64) -> Self {
        v
    }
}

impl Real for f32 {
    const LARGEST: f64 = f32::MAX as f64;
    #[inline]
    fn get(self) -> f64 {
        self as f64
    }
    #[inline]
    fn put(v: f64) -> Self {
        v as f32
    }
}

/// Largest number of halvings of a strain increment before a point is given up (at most
/// 127 backward-Euler solves for one point).
pub const MAX_HALVINGS: u32 = 6;

/// The arrays of a VUMAT call that the material reads or writes.
pub struct Block<'a, R: Real> {
    /// Points in the block.
    pub nblock: usize,
    /// Component layout.
    pub layout: ExplicitLayout,
    /// Plane stress (2D layout only): σ33 = 0 enforced, thickness strain written back.
    pub plane_stress: bool,
    /// NSTATEV.
    pub nstatev: usize,
    /// PROPS (at least 6).
    pub props: &'a [R],
    /// fieldNew (nblock, nfieldv): the field variables at the end of the increment, where a
    /// non-local material reads its averaged breakage energy (empty: nfieldv = 0).
    pub field_new: &'a [R],
    /// nfieldv.
    pub nfieldv: usize,
    /// The packaging call (stepTime = totalTime = 0), or annealing: elastic, state kept.
    pub packaging: bool,
    /// Density per point (kg/m³).
    pub density: &'a [R],
    /// Strain increments (tensor shear); in plane stress component 3 is written.
    pub strain_inc: &'a mut [R],
    /// Stresses at the start.
    pub stress_old: &'a [R],
    /// State at the start.
    pub state_old: &'a [R],
    /// Internal energy per unit mass at the start (J/kg).
    pub ener_intern_old: &'a [R],
    /// Dissipated energy per unit mass at the start (J/kg).
    pub ener_inelas_old: &'a [R],
    /// Stresses at the end.
    pub stress_new: &'a mut [R],
    /// State at the end.
    pub state_new: &'a mut [R],
    /// Internal energy per unit mass at the end.
    pub ener_intern_new: &'a mut [R],
    /// Dissipated energy per unit mass at the end.
    pub ener_inelas_new: &'a mut [R],
}

/// What a block update did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BlockReport {
    /// Points whose increment could not be integrated even when split; they kept their old
    /// stress and state.
    pub failed: usize,
    /// The first such point (0-based) and why.
    pub first_failure: Option<(usize, IntegrationError)>,
    /// Points whose increment had to be split.
    pub split: usize,
}

/// Checks the sizes of a VUMAT call.
pub fn check_sizes(
    ndir: i32,
    nshr: i32,
    nstatev: i32,
    nprops: i32,
) -> Result<ExplicitLayout, Failure> {
    let fatal = |m: String| Err(Failure::Fatal(format!("breakage VUMAT: {m}")));
    let Some(layout) = ExplicitLayout::from_ndir_nshr(ndir, nshr) else {
        return fatal(format!(
            "ndir = {ndir}, nshr = {nshr} is not supported: use (3, 3) for 3D solids or (3, 1) \
             for plane strain, axisymmetry and plane stress"
        ));
    };
    if nstatev < NSTATV_REQUIRED as i32 {
        return fatal(format!(
            "nstatev = {nstatev} is too small: the material needs at least {NSTATV_REQUIRED} \
             state variables (*DEPVAR)"
        ));
    }
    if nprops < NPROPS_REQUIRED as i32 {
        return fatal(format!(
            "nprops = {nprops} is too small: the material needs {NPROPS_REQUIRED} constants \
             (*USER MATERIAL, CONSTANTS={NPROPS_REQUIRED})"
        ));
    }
    Ok(layout)
}

/// Whether every point's density is positive, its B in [0, 1) and its old stress and
/// state finite: branch-free column sweeps.
// `(v >= 0.0) & (v < 1.0)`, not `contains`, whose `&&` is a branch.
#[allow(clippy::manual_range_contains)]
fn block_inputs_valid<R: Real>(b: &Block<'_, R>) -> bool {
    let n = b.nblock;
    let finite = |v: f64| v.abs() <= R::LARGEST;
    all(&b.density[..n], |v| (v > 0.0) & v.is_finite())
        && all(&b.state_old[..n], |v| (v >= 0.0) & (v < 1.0))
        && all(&b.stress_old[..n * b.layout.ncomp()], finite)
        && all(&b.state_old[..n * NSTATV_REQUIRED], finite)
}

/// Whether `ok` holds for every value of `col`: the failures counted without a branch, a
/// reduction the compiler vectorises (a fold of `bool`s it does not).
#[inline(always)]
fn all<R: Real>(col: &[R], ok: impl Fn(f64) -> bool) -> bool {
    col.iter().map(|v| usize::from(!ok(v.get()))).sum::<usize>() == 0
}

/// The fatal error naming the first point with bad input (`Ok` if there is none).
fn report_bad_input<R: Real>(b: &Block<'_, R>) -> Result<(), Failure> {
    let (n, nc) = (b.nblock, b.layout.ncomp());
    for i in 0..n {
        let rho = b.density[i].get();
        if !(rho.is_finite() && rho > 0.0) {
            return Err(Failure::Fatal(format!(
                "breakage VUMAT: density({}) = {rho} kg/m^3 must be positive (block point {})",
                i + 1,
                i + 1
            )));
        }
        let bi = b.state_old[i].get();
        if !(0.0..1.0).contains(&bi) {
            return Err(Failure::Fatal(format!(
                "breakage VUMAT: stateOld({}, 1) = B = {bi} is outside [0, 1) (block point {})",
                i + 1,
                i + 1
            )));
        }
        for k in 0..nc {
            if !b.stress_old[i + k * n].get().is_finite() {
                return Err(Failure::Fatal(format!(
                    "breakage VUMAT: stressOld({}, {}) is not finite (block point {})",
                    i + 1,
                    k + 1,
                    i + 1
                )));
            }
        }
        for j in 0..NSTATV_REQUIRED {
            if !b.state_old[i + j * n].get().is_finite() {
                return Err(Failure::Fatal(format!(
                    "breakage VUMAT: stateOld({}, {}) is not finite (block point {})",
                    i + 1,
                    j + 1,
                    i + 1
                )));
            }
        }
    }
    Ok(())
}

/// Whether a material name asks for plane stress: its trimmed, upper-cased form ends in
/// `PSTRESS` (e.g. `SAND_PSTRESS`).
pub fn name_is_plane_stress(name: &[u8]) -> bool {
    let end = name
        .iter()
        .rposition(|&c| c != b' ' && c != 0)
        .map_or(0, |p| p + 1);
    let trimmed = &name[..end];
    trimmed.len() >= 7 && trimmed[end - 7..].eq_ignore_ascii_case(b"PSTRESS")
}

/// Updates a block. Fatal input (parameters, density, a corrupt state) returns
/// `Err(Failure::Fatal)` before anything is written; otherwise every output is written for
/// every point, and points that could not be integrated keep their old stress and state
/// (counted in the report).
pub fn explicit_update<R: Real>(
    b: &mut Block<'_, R>,
    settings: &Settings,
) -> Result<BlockReport, Failure> {
    let n = b.nblock;
    let mut props = [0.0; NPROPS_NONLOCAL];
    for (p, v) in props.iter_mut().zip(b.props) {
        *p = v.get();
    }
    let props = &props[..b.props.len().min(NPROPS_NONLOCAL)];
    let par = Params::from_slice(props).map_err(|e| {
        Failure::Fatal(format!(
            "breakage VUMAT: props({}) = {e}",
            layout::props_index(e.param) + 1
        ))
    })?;
    if b.plane_stress && (b.layout != ExplicitLayout::TwoDimensional || par.m <= 1.5) {
        return Err(Failure::Fatal(format!(
            "breakage VUMAT: plane stress needs the 2D layout (ndir = 3, nshr = 1) and M > 1.5 \
             (got M = {}): with sigma33 = 0 every compressive state has q/p >= 3/2",
            par.m
        )));
    }
    // Validate every point before writing anything: column by column first, and point by
    // point (for the message naming the first bad one) only when something is wrong.
    if !block_inputs_valid(b) {
        report_bad_input(b)?;
    }
    if let Some(nl) = nonlocal(b, props)? {
        return Ok(nonlocal_update(b, &par, nl, settings));
    }

    let c0 = elastic_tangent(&par, 0.0);
    let elastic = ElasticStep::new(&par, settings);
    let mut report = BlockReport::default();
    let mut swept = [false; SWEEP];
    // Crushing points are solved BATCH at a time (the same results, point by point, as
    // alone); the others right away.
    let batching = !b.packaging && !b.plane_stress && settings.scheme == Scheme::BackwardEuler;
    let mut batch = StepBatch::new(&par, settings);
    let mut kept = [(0, PointInput::default()); BATCH];
    for i in 0..n {
        // Every SWEEP points, the elastic ones are done column by column first.
        if i % SWEEP == 0 && !b.packaging && !b.plane_stress {
            let m = SWEEP.min(n - i);
            swept = [false; SWEEP];
            elastic_sweep(b, &elastic, None, i, &mut swept[..m]);
        }
        if swept[i % SWEEP] {
            continue;
        }
        let input = PointInput::read(b, i);
        if batching {
            let slot = batch.len();
            if batch.push(slot, &input.state, &input.d) {
                kept[slot] = (i, input);
                if batch.is_full() {
                    solve_kept(b, &mut batch, &kept, &par, settings, &mut report);
                }
                continue;
            }
        }
        let mut d = input.d;
        let result = if b.packaging {
            let mut s = input.state;
            s.stress = input.sig_old + c0 * d;
            Ok((s, false, 0))
        } else {
            point_update(
                &par,
                &input.state,
                &mut d,
                b.plane_stress,
                settings,
                &mut report,
            )
        };
        finish_point(b, i, &input, &d, result, &par, &mut report);
    }
    solve_kept(b, &mut batch, &kept, &par, settings, &mut report);
    Ok(report)
}

/// PROPS the VUMAT reads: the six of the model, the accuracy (PROPS(7), ignored: explicit
/// increments take plain backward Euler) and PROPS(8) to PROPS(10) of non-local breakage.
const NPROPS_NONLOCAL: usize = 10;

/// The non-local settings of the block's PROPS, checked against its sizes: `None` for a
/// local material. Fatal: PROPS(8) to PROPS(10) out of range, nstatev below 10, or the
/// field variable PROPS(10) missing (nfieldv too small).
fn nonlocal<R: Real>(b: &Block<'_, R>, props: &[f64]) -> Result<Option<NonLocal>, Failure> {
    let fatal = |m: String| Err(Failure::Fatal(format!("breakage VUMAT: {m}")));
    let nl = match layout::nonlocal_from_props(props) {
        Ok(None) => return Ok(None),
        Ok(Some(nl)) => nl,
        Err(m) => return fatal(m),
    };
    if b.nstatev < layout::NSTATV_NONLOCAL {
        return fatal(format!(
            "nstatev = {} is too small for a non-local material (props(8) = R = {} m): it \
             writes its breakage energy EB to stateNew(:, {}) for the host to average \
             (*DEPVAR, {})",
            b.nstatev,
            nl.radius,
            layout::NSTATV_NONLOCAL,
            layout::NSTATV_NONLOCAL
        ));
    }
    if nl.field >= b.nfieldv || b.field_new.len() < b.nblock * (nl.field + 1) {
        return fatal(format!(
            "the material is non-local (props(8) = R = {} m) and reads the averaged breakage \
             energy from fieldNew(:, {}) (props(10)), but nfieldv = {}: define the field (our \
             solver: the scene's non-local averaging; ABAQUS: a field set by the user's \
             subroutines), or set props(8) = 0 for the local material",
            nl.radius,
            nl.field + 1,
            b.nfieldv
        ));
    }
    Ok(Some(nl))
}

/// The block of a non-local material: the elastic sweep with each point's driving force,
/// then the others point by point (no batch: the reduced Newton is the local material's),
/// each with the drive of its `fieldNew(i, PROPS(10))`. A point whose field value is not a
/// finite, non-negative energy keeps its old stress and state, as a point that could not be
/// integrated does.
fn nonlocal_update<R: Real>(
    b: &mut Block<'_, R>,
    par: &Params,
    nl: NonLocal,
    settings: &Settings,
) -> BlockReport {
    let c0 = elastic_tangent(par, 0.0);
    let elastic = ElasticStep::new(par, settings);
    let mut report = BlockReport::default();
    let n = b.nblock;
    let mut swept = [false; SWEEP];
    for i in 0..n {
        if i % SWEEP == 0 && !b.packaging && !b.plane_stress {
            let m = SWEEP.min(n - i);
            swept = [false; SWEEP];
            elastic_sweep(b, &elastic, Some(nl), i, &mut swept[..m]);
        }
        if swept[i % SWEEP] {
            continue;
        }
        let input = PointInput::read(b, i);
        let mut d = input.d;
        let average = b.field_new[i + nl.field * n].get();
        let result = if b.packaging {
            let mut s = input.state;
            s.stress = input.sig_old + c0 * d;
            Ok((s, false, 0))
        } else {
            match Drive::new(nl.m, average) {
                Ok(drive) => point_update(
                    &par.with_drive(Some(drive)),
                    &input.state,
                    &mut d,
                    b.plane_stress,
                    settings,
                    &mut report,
                ),
                Err(_) => Err(IntegrationError::NonFiniteField(average)),
            }
        };
        finish_point(b, i, &input, &d, result, par, &mut report);
    }
    report
}

/// What the update of one point reads from the block, in the model's convention.
#[derive(Clone, Copy, Default)]
struct PointInput {
    sig_old: Sym,
    d: Sym,
    rho: f64,
    state: State,
}

impl PointInput {
    fn read<R: Real>(b: &Block<'_, R>, i: usize) -> PointInput {
        let (n, nc, ns) = (b.nblock, b.layout.ncomp(), b.nstatev);
        let mut buf = [0.0; 6];
        for (k, v) in buf.iter_mut().enumerate().take(nc) {
            *v = b.stress_old[i + k * n].get();
        }
        let sig_old = b.layout.to_model(&buf[..nc]);
        for (k, v) in buf.iter_mut().enumerate().take(nc) {
            *v = b.strain_inc[i + k * n].get();
        }
        let d = b.layout.to_model(&buf[..nc]);
        let mut statev = [0.0; 9];
        for (j, v) in statev.iter_mut().enumerate().take(ns.min(9)) {
            *v = b.state_old[i + j * n].get();
        }
        PointInput {
            sig_old,
            d,
            rho: b.density[i].get(),
            state: layout::state_from_statev(&statev[..ns.min(9)], sig_old),
        }
    }
}

/// Solves the crushing points kept in `batch` (`kept[slot]` is the point and its input) and
/// writes their outputs; a point the batch could not integrate in one step is taken again
/// alone, with its increment split as [`point_update`] does.
fn solve_kept<R: Real>(
    b: &mut Block<'_, R>,
    batch: &mut StepBatch<'_>,
    kept: &[(usize, PointInput); BATCH],
    par: &Params,
    settings: &Settings,
    report: &mut BlockReport,
) {
    batch.solve(|slot, result| {
        let (i, input) = kept[slot];
        let mut d = input.d;
        let result = match result {
            Ok((state, outcome, it)) => Ok((state, outcome == model::Outcome::Open, it)),
            Err(_) => point_update(par, &input.state, &mut d, false, settings, report),
        };
        finish_point(b, i, &input, &d, result, par, report);
    });
}

/// Writes the outputs of point `i` from its update (`d`: its strain increment, with the
/// thickness strain in plane stress); written only if every one is finite in the host's
/// precision, otherwise (or where the update failed) the point keeps its old values (absurd
/// but finite input can overflow, in f64 or on the way back to f32).
fn finish_point<R: Real>(
    b: &mut Block<'_, R>,
    i: usize,
    input: &PointInput,
    d: &Sym,
    result: Result<(State, bool, usize), IntegrationError>,
    par: &Params,
    report: &mut BlockReport,
) {
    let (n, nc, ns) = (b.nblock, b.layout.ncomp(), b.nstatev);
    let (sig_old, state, rho) = (input.sig_old, input.state, input.rho);
    let outputs = result.and_then(|(new, open, iters)| {
        let mut sig = [0.0; 6];
        b.layout.from_model(&new.stress, &mut sig[..nc]);
        // The thickness strain increment, written back in plane stress only.
        let mut eps = [0.0; 6];
        if b.plane_stress {
            b.layout.from_model(d, &mut eps[..nc]);
        }
        let mut sv = [0.0; NSTATV_WRITTEN];
        let eb = if ns > layout::STATEV_EB {
            model::breakage_energy(par, &new.stress, new.b)
        } else {
            0.0
        };
        layout::write_statev(&new, open, iters, eb, &mut sv);
        let work = if b.packaging {
            0.0
        } else {
            0.5 * (sig_old + new.stress).dot(d)
        };
        let ei = b.ener_intern_old[i].get() + work / rho;
        let ed = b.ener_inelas_old[i].get() + (new.dissipation() - state.dissipation()) / rho;
        let fits = |v: &f64| v.abs() <= R::LARGEST;
        let svn = if b.packaging {
            0
        } else {
            ns.min(NSTATV_WRITTEN)
        };
        let ok = sig[..nc].iter().all(fits)
            && (!b.plane_stress || fits(&eps[2]))
            && sv[..svn].iter().all(fits)
            && fits(&ei)
            && fits(&ed);
        if ok {
            Ok((sig, eps[2], sv, svn, ei, ed))
        } else {
            Err(IntegrationError::Overflow)
        }
    });
    match outputs {
        Ok((sig, eps33, sv, svn, ei, ed)) => {
            for (k, v) in sig.iter().enumerate().take(nc) {
                b.stress_new[i + k * n] = R::put(*v);
            }
            if b.plane_stress && !b.packaging {
                b.strain_inc[i + 2 * n] = R::put(eps33);
            }
            for (j, v) in sv.iter().enumerate().take(svn) {
                b.state_new[i + j * n] = R::put(*v);
            }
            // State variables the model does not own are copied through.
            for j in svn..ns {
                b.state_new[i + j * n] = b.state_old[i + j * n];
            }
            b.ener_intern_new[i] = R::put(ei);
            b.ener_inelas_new[i] = R::put(ed);
        }
        Err(e) => {
            // Crushing points finish in batches, not in order: keep the lowest.
            if report.first_failure.map_or(true, |(first, _)| i < first) {
                report.first_failure = Some((i, e));
            }
            report.failed += 1;
            for k in 0..nc {
                b.stress_new[i + k * n] = b.stress_old[i + k * n];
            }
            for j in 0..ns {
                b.state_new[i + j * n] = b.state_old[i + j * n];
            }
            b.ener_intern_new[i] = b.ener_intern_old[i];
            b.ener_inelas_new[i] = b.ener_inelas_old[i];
        }
    }
}

/// The state variables the material writes ([`layout::STATEV`]).
const NSTATV_WRITTEN: usize = layout::STATEV.len();

/// Points per elastic sweep. Its buffers live on the stack and are zeroed whole for every
/// sweep, so a sweep longer than the blocks hosts pass pays for points it does not have
/// (ABAQUS/Explicit passes up to 136, the mill solver 64).
const SWEEP: usize = 64;

/// The elastic points among `done.len()` points from `first`, in the host's layout column by
/// column (no conversion to the model's; contiguous loops the compiler vectorises): the trial
/// stress `σ_n + (1-ϑB)(λ tr Δε I + 2G Δε)` (tension positive, tensor shear: the model's
/// Mandel form with its signs and weights undone), its `p` and `q²` for
/// [`ElasticStep::admits`], and the outputs (the state copied through, the opening flag and
/// iteration count zero). They are written for every point, and the points admitted are
/// marked in `done`; the point-by-point update then overwrites every output of the others.
fn elastic_sweep<R: Real>(
    b: &mut Block<'_, R>,
    es: &ElasticStep,
    drive: Option<NonLocal>,
    first: usize,
    done: &mut [bool],
) {
    let (n, ns, m) = (b.nblock, b.nstatev, done.len());
    let nc = b.layout.ncomp();
    let col = |k: usize| first + k * n..first + k * n + m;
    let mut s = [[0.0f64; SWEEP]; 6];
    let mut work = [0.0f64; SWEEP];
    let mut wk = [0.0f64; SWEEP];
    let mut wg = [0.0f64; SWEEP];
    let bcol = &b.state_old[col(0)];
    for j in 0..m {
        (wk[j], wg[j]) = es.moduli(bcol[j].get());
    }
    let mut tr = [0.0f64; SWEEP];
    for k in 0..3 {
        for (t, d) in tr[..m].iter_mut().zip(&b.strain_inc[col(k)]) {
            *t += d.get();
        }
    }
    for (k, sk) in s.iter_mut().enumerate().take(nc) {
        let (d, so) = (&b.strain_inc[col(k)], &b.stress_old[col(k)]);
        let weight = if k < 3 { 1.0 } else { 2.0 };
        for j in 0..m {
            let lam = if k < 3 {
                (wk[j] - 2.0 / 3.0 * wg[j]) * tr[j]
            } else {
                0.0
            };
            let (dj, oj) = (d[j].get(), so[j].get());
            sk[j] = oj + 2.0 * wg[j] * dj + lam;
            work[j] += weight * 0.5 * (oj + sk[j]) * dj;
        }
    }
    // Finite in the host's precision: column by column, branch-free.
    let fits = |v: f64| v.abs() <= R::LARGEST;
    // Failures as integer masks, which vectorise (`bool`s do not).
    let mut unfit = [0u64; SWEEP];
    let mut shear2 = [0.0f64; SWEEP];
    for sk in s.iter().take(nc) {
        for j in 0..m {
            unfit[j] |= u64::from(!fits(sk[j]));
        }
    }
    for sk in s.iter().take(nc).skip(3) {
        for j in 0..m {
            shear2[j] += sk[j] * sk[j];
        }
    }
    let (eo, rho) = (
        &b.ener_intern_old[first..first + m],
        &b.density[first..first + m],
    );
    // EB for STATEV(10): the non-local admission computes it anyway; the local one leaves it
    // to a loop of its own below.
    let mut eb = [0.0f64; SWEEP];
    match drive {
        None => {
            for j in 0..m {
                let mean = (s[0][j] + s[1][j] + s[2][j]) / 3.0;
                let dev2 =
                    (s[0][j] - mean).powi(2) + (s[1][j] - mean).powi(2) + (s[2][j] - mean).powi(2);
                let ei = eo[j].get() + work[j] / rho[j].get();
                done[j] = es.admits(bcol[j].get(), -mean, 1.5 * (dev2 + 2.0 * shear2[j]))
                    & (unfit[j] == 0)
                    & fits(ei);
                b.ener_intern_new[first + j] = R::put(ei);
            }
        }
        Some(nl) => {
            // A non-local material: each point's yield function reads its own driving force
            // E_B* = max(0, (1-m) E_B + m fieldNew), a field that is not a finite,
            // non-negative energy is left to the point-by-point update (which refuses it).
            let fcol = &b.field_new[nl.field * n + first..nl.field * n + first + m];
            for j in 0..m {
                let mean = (s[0][j] + s[1][j] + s[2][j]) / 3.0;
                let dev2 =
                    (s[0][j] - mean).powi(2) + (s[1][j] - mean).powi(2) + (s[2][j] - mean).powi(2);
                let q2 = 1.5 * (dev2 + 2.0 * shear2[j]);
                let bj = bcol[j].get();
                let psi = 0.5 * (mean * mean / wk[j] + q2 / (3.0 * wg[j]));
                let avg = fcol[j].get();
                eb[j] = es.breakage_energy(bj, psi);
                let e_star = ((1.0 - nl.m) * eb[j] + nl.m * avg).max(0.0);
                let ei = eo[j].get() + work[j] / rho[j].get();
                done[j] = es.admits_driven(bj, -mean, q2, e_star)
                    & (avg >= 0.0)
                    & avg.is_finite()
                    & (unfit[j] == 0)
                    & fits(ei);
                b.ener_intern_new[first + j] = R::put(ei);
            }
        }
    }
    if !done.contains(&true) {
        return; // All crushing or opening: nothing to write.
    }
    // The local material's EB, in a loop of its own, only where NSTATEV has room: its
    // admission loop above stays free of a branch and of the divisions EB needs.
    if drive.is_none() && ns > layout::STATEV_EB {
        for j in 0..m {
            let mean = (s[0][j] + s[1][j] + s[2][j]) / 3.0;
            let dev2 =
                (s[0][j] - mean).powi(2) + (s[1][j] - mean).powi(2) + (s[2][j] - mean).powi(2);
            let q2 = 1.5 * (dev2 + 2.0 * shear2[j]);
            // E_B = ϑ Ψ / (1-ϑB), Ψ = (p²/K' + q²/(3G')) / 2 with the degraded moduli.
            let psi = 0.5 * (mean * mean / wk[j] + q2 / (3.0 * wg[j]));
            eb[j] = es.breakage_energy(bcol[j].get(), psi);
        }
    }
    for (k, sk) in s.iter().enumerate().take(nc) {
        for (out, v) in b.stress_new[col(k)].iter_mut().zip(sk) {
            *out = R::put(*v);
        }
    }
    for v in 0..ns {
        let c = col(v);
        if (7..9).contains(&v) {
            // The opening flag and the iteration count of write_statev.
            b.state_new[c].iter_mut().for_each(|x| *x = R::put(0.0));
        } else if v == layout::STATEV_EB {
            for (out, e) in b.state_new[c].iter_mut().zip(&eb) {
                *out = R::put(*e);
            }
        } else {
            b.state_new[c.clone()].copy_from_slice(&b.state_old[c]);
        }
    }
    b.ener_inelas_new[first..first + m].copy_from_slice(&b.ener_inelas_old[first..first + m]);
}

/// One point: plane stress when asked (its `Δε33` is written into `d`), otherwise the
/// split-increment integration.
fn point_update(
    par: &Params,
    state: &State,
    d: &mut Sym,
    plane_stress: bool,
    settings: &Settings,
    report: &mut BlockReport,
) -> Result<(State, bool, usize), IntegrationError> {
    let (u, iterations) = if plane_stress {
        let (u, it, d33) = standard::plane_stress(par, state, *d, settings)?;
        d[2] = d33;
        (u, it)
    } else {
        let (u, pieces) = integrate_split(par, state, d, settings, MAX_HALVINGS)?;
        if pieces > 1 {
            report.split += 1;
        }
        (u, u.iterations)
    };
    Ok((u.state, u.outcome == model::Outcome::Open, iterations))
}
