//! Driving a material point through a scene: mixed strain/stress control, PNEWDT
//! cut-backs, and the optional tangent check.

use crate::point::material::{MaterialPoint, Trial, Umat};
use crate::point::scene::{Control, Scene, Stage};
use nalgebra::{DMatrix, DVector};

/// One accepted (sub-)increment.
#[derive(Debug, Clone)]
pub struct Row {
    /// Time at the end (s).
    pub time: f64,
    /// Stage index (0-based, after preset expansion).
    pub stage: usize,
    /// Total strain (ABAQUS convention, engineering shear).
    pub strain: [f64; 6],
    /// Stress (Pa, ABAQUS convention).
    pub stress: [f64; 6],
    /// STATEV.
    pub statev: Vec<f64>,
    /// SSE (J/m³).
    pub sse: f64,
    /// SPD (J/m³).
    pub spd: f64,
    /// External work per unit volume since the start (J/m³), trapezoidal.
    pub work: f64,
    /// Mixed-control Newton iterations of this increment.
    pub newton: usize,
}

/// Options of a run.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunOptions {
    /// Check DDSDDE against finite differences at every increment.
    pub check_tangent: bool,
    /// The tangent check's tolerance, relative to max |DDSDDE| (0: the default 1e-3).
    pub tangent_tolerance: f64,
}

/// The default tolerance of the tangent check, relative to max |DDSDDE|.
pub const TANGENT_TOLERANCE: f64 = 1e-3;

/// What the tangent check found over a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TangentCheck {
    /// Worst entry error over the run, relative to that increment's max |DDSDDE|.
    pub worst: f64,
    /// Its entry (row i = stress component, column j = strain component; 0-based, ABAQUS
    /// order 11, 22, 33, 12, 13, 23).
    pub component: (usize, usize),
    /// Its stage (0-based) and the time at the end of its increment (s).
    pub stage: usize,
    /// See `stage`.
    pub time: f64,
    /// Its increment (1-based, over the run's accepted increments).
    pub increment: usize,
    /// Increments checked, and how many had an error above the tolerance.
    pub checked: usize,
    /// See `checked`.
    pub exceeding: usize,
    /// The tolerance used.
    pub tolerance: f64,
}

/// Counts a run reports.
#[derive(Debug, Clone, Default)]
pub struct RunStats {
    /// Accepted increments (sub-increments after cuts count one each).
    pub increments: usize,
    /// Increments cut (halved) after a PNEWDT request or a failed mixed-control iteration.
    pub cuts: usize,
    /// Of which asked for by the UMAT through PNEWDT.
    pub pnewdt_cuts: usize,
    /// Histogram of mixed-control Newton iterations per increment (index = iterations),
    /// over increments with at least one stress-controlled component.
    pub newton_histogram: Vec<usize>,
    /// The tangent check, when asked for.
    pub tangent: Option<TangentCheck>,
    /// Increments on which Newton's method on DDSDDE contracted too slowly (the tangent is
    /// inconsistent with the stress update) and secant (Broyden) updates took over.
    pub secant_increments: usize,
    /// Increments on which a Jacobian from finite differences of the UMAT took over.
    pub difference_increments: usize,
    /// The slowest contraction seen with DDSDDE (residual ratio per iteration).
    pub worst_contraction: f64,
}

impl RunStats {
    /// (typical, worst) Newton iterations per mixed-control increment.
    pub fn newton_summary(&self) -> Option<(usize, usize)> {
        let worst = self.newton_histogram.iter().rposition(|&c| c > 0)?;
        let typical = (0..self.newton_histogram.len()).max_by_key(|&i| self.newton_histogram[i])?;
        Some((typical, worst))
    }
}

enum StepError {
    /// The UMAT asked for a smaller increment.
    PnewDt(f64),
    /// The mixed-control iteration failed.
    Mixed(String),
    /// The UMAT returned something no material can: stop.
    Fatal(String),
}

/// Stresses beyond this (Pa) are taken as garbage: no material carries them, and a
/// single-precision library called with double-precision arrays returns values like 1e37.
pub const IMPLAUSIBLE_STRESS: f64 = 1e20;

/// Tangent entries beyond this (Pa) are taken as garbage: diamond's moduli are about 1e12 Pa.
pub const IMPLAUSIBLE_MODULUS: f64 = 1e18;

/// Why a trial cannot be accepted at all, if it cannot: a non-finite or implausible value.
fn garbage(t: &Trial) -> Option<String> {
    const NAMES: [&str; 6] = ["11", "22", "33", "12", "13", "23"];
    const PRECISION: &str = "(a UMAT built in single precision, REAL*4, returns such values: \
        hosts pass double-precision arrays)";
    if let Some(i) = t.stress.iter().position(|v| !v.is_finite()) {
        return Some(format!(
            "the UMAT returned a non-finite stress: STRESS({}) (s{}) = {} {PRECISION}",
            i + 1,
            NAMES[i],
            t.stress[i]
        ));
    }
    if let Some(k) = t
        .ddsdde
        .iter()
        .position(|v| !v.is_finite() || v.abs() > IMPLAUSIBLE_MODULUS)
    {
        return Some(format!(
            "the UMAT returned an impossible tangent: DDSDDE({}, {}) = {:e} Pa {PRECISION}",
            k % 6 + 1,
            k / 6 + 1,
            t.ddsdde[k]
        ));
    }
    if let Some(i) = t.statev.iter().position(|v| !v.is_finite()) {
        return Some(format!(
            "the UMAT returned a non-finite state variable: STATEV({}) = {}",
            i + 1,
            t.statev[i]
        ));
    }
    if let Some(i) = t.stress.iter().position(|v| v.abs() > IMPLAUSIBLE_STRESS) {
        return Some(format!(
            "the UMAT returned an implausible stress: STRESS({}) = {:e} Pa (> {:e} Pa) {PRECISION}",
            i + 1,
            t.stress[i],
            IMPLAUSIBLE_STRESS
        ));
    }
    None
}

/// Runs `scene` through `umat`. `progress(done, total)` is called after each increment.
pub fn run(
    scene: &Scene,
    umat: &Umat,
    opts: &RunOptions,
    mut progress: impl FnMut(usize, usize),
) -> Result<(Vec<Row>, RunStats), String> {
    let mut statev = vec![0.0; scene.nstatv];
    match umat.breakage_layout(scene) {
        Some(l) => statev[l.b] = scene.initial_b,
        None if scene.initial_b != 0.0 => {
            return Err(format!(
                "initial.B = {} is for the breakage material, and {} is not it",
                scene.initial_b, umat.origin
            ))
        }
        None => {}
    }
    let mut point = MaterialPoint::new(
        umat,
        scene.props.clone(),
        scene.initial_stress,
        statev,
        &scene.material_name,
    );
    let mut rows = vec![Row {
        time: 0.0,
        stage: 0,
        strain: [0.0; 6],
        stress: point.stress,
        statev: point.statev.clone(),
        sse: f64::NAN,
        spd: f64::NAN,
        work: 0.0,
        newton: 0,
    }];
    // SSE/SPD of the initial state: a zero increment.
    let t0 = point.trial(&[0.0; 6], 0.0);
    if t0.pnewdt >= 1.0 {
        rows[0].sse = t0.sse;
        rows[0].spd = t0.spd;
    }
    let mut stats = RunStats::default();
    let total = scene.increments();
    let mut done = 0;
    for (si, stage) in scene.stages.iter().enumerate() {
        let start = point.stress;
        for inc in 1..=stage.increments {
            let f0 = (inc - 1) as f64 / stage.increments as f64;
            let f1 = inc as f64 / stage.increments as f64;
            advance(
                scene, opts, &mut point, &mut rows, &mut stats, si, stage, &start, f0, f1, 0,
            )
            .map_err(|e| format!("stage {} ({}), increment {inc}: {e}", si + 1, stage.name))?;
            done += 1;
            progress(done, total);
        }
    }
    Ok((rows, stats))
}

#[allow(clippy::too_many_arguments)]
fn advance(
    scene: &Scene,
    opts: &RunOptions,
    point: &mut MaterialPoint,
    rows: &mut Vec<Row>,
    stats: &mut RunStats,
    si: usize,
    stage: &Stage,
    start: &[f64; 6],
    f0: f64,
    f1: f64,
    depth: u32,
) -> Result<(), String> {
    let dt = stage.duration * (f1 - f0);
    match solve_increment(scene, point, stage, start, f0, f1, stats) {
        Err(StepError::Fatal(m)) => Err(m),
        Ok((trial, de, newton)) => {
            if stage
                .controls
                .iter()
                .any(|c| matches!(c, Control::Stress(_)))
            {
                if stats.newton_histogram.len() <= newton {
                    stats.newton_histogram.resize(newton + 1, 0);
                }
                stats.newton_histogram[newton] += 1;
            }
            if opts.check_tangent {
                let tol = if opts.tangent_tolerance > 0.0 {
                    opts.tangent_tolerance
                } else {
                    TANGENT_TOLERANCE
                };
                let (e, component) = tangent_error(point, &trial, &de, dt);
                let increment = stats.increments + 1;
                let c = stats.tangent.get_or_insert(TangentCheck {
                    worst: -1.0,
                    component,
                    stage: si,
                    time: 0.0,
                    increment,
                    checked: 0,
                    exceeding: 0,
                    tolerance: tol,
                });
                c.checked += 1;
                if e > tol {
                    c.exceeding += 1;
                }
                if e > c.worst {
                    (c.worst, c.component, c.stage) = (e, component, si);
                    (c.time, c.increment) = (point.time + dt, increment);
                }
            }
            let old = point.stress;
            point.commit(trial, &de, dt);
            let work = rows.last().map_or(0.0, |r| r.work)
                + (0..6)
                    .map(|i| 0.5 * (old[i] + point.stress[i]) * de[i])
                    .sum::<f64>();
            rows.push(Row {
                time: point.time,
                stage: si,
                strain: point.strain,
                stress: point.stress,
                statev: point.statev.clone(),
                sse: point.sse,
                spd: point.spd,
                work,
                newton,
            });
            stats.increments += 1;
            Ok(())
        }
        Err(e) if depth < scene.tolerances.max_cuts => {
            stats.cuts += 1;
            if matches!(e, StepError::PnewDt(_)) {
                stats.pnewdt_cuts += 1;
            }
            let fm = 0.5 * (f0 + f1);
            advance(
                scene,
                opts,
                point,
                rows,
                stats,
                si,
                stage,
                start,
                f0,
                fm,
                depth + 1,
            )?;
            advance(
                scene,
                opts,
                point,
                rows,
                stats,
                si,
                stage,
                start,
                fm,
                f1,
                depth + 1,
            )
        }
        Err(StepError::PnewDt(p)) => Err(format!(
            "the UMAT still asks for a smaller increment (PNEWDT = {p}) after {} halvings; \
             use more increments",
            scene.tolerances.max_cuts
        )),
        Err(StepError::Mixed(m)) => Err(format!(
            "{m} (after {} halvings); check that the stress targets are reachable",
            scene.tolerances.max_cuts
        )),
    }
}

/// Solves one increment from fraction `f0` to `f1` of the stage: the strain-controlled
/// components take their share of the stage's strain change; the stress-controlled ones
/// are found so that their stress reaches the stage's linear path to its targets. Returns
/// the accepted trial, the strain increment and the iterations.
///
/// The iteration is Newton's method on the UMAT's DDSDDE (the stress-controlled block).
/// Where DDSDDE is inconsistent with the stress update (too stiff, as hypoplastic UMATs
/// often return) Newton contracts only linearly; after an iteration that reduces the
/// residual by less than half, secant (Broyden) updates correct the Jacobian, and if that
/// does not converge within half the iterations either, a Jacobian from finite differences
/// of the UMAT's stress takes over.
fn solve_increment(
    scene: &Scene,
    point: &MaterialPoint,
    stage: &Stage,
    start: &[f64; 6],
    f0: f64,
    f1: f64,
    stats: &mut RunStats,
) -> Result<(Trial, [f64; 6], usize), StepError> {
    let dt = stage.duration * (f1 - f0);
    let mut de = [0.0; 6];
    let mut target = [0.0; 6];
    let mut unknown = Vec::with_capacity(6);
    for (i, c) in stage.controls.iter().enumerate() {
        match *c {
            Control::Strain(v) => de[i] = v * (f1 - f0),
            Control::Stress(s) => {
                target[i] = start[i] + f1 * (s - start[i]);
                unknown.push(i);
            }
        }
    }
    let tol = &scene.tolerances;
    let n = unknown.len();
    let mut residual = f64::INFINITY;
    // The Jacobian in use, how it was obtained, and the last step and residual (for the
    // secant update).
    #[derive(PartialEq, Clone, Copy)]
    enum Jacobian {
        Tangent,
        Secant,
        Differences,
    }
    let mut mode = Jacobian::Tangent;
    let mut jac = DMatrix::<f64>::zeros(n, n);
    let mut last: Option<(DVector<f64>, DVector<f64>)> = None;
    let block = |t: &Trial| DMatrix::from_fn(n, n, |a, b| t.ddsdde[unknown[b] * 6 + unknown[a]]);
    for it in 0..=tol.max_iterations {
        let trial = point.trial(&de, dt);
        if let Some(m) = garbage(&trial) {
            return Err(StepError::Fatal(m));
        }
        if trial.pnewdt < 1.0 {
            return Err(StepError::PnewDt(trial.pnewdt));
        }
        if unknown.is_empty() {
            return Ok((trial, de, 0));
        }
        let scale = trial
            .stress
            .iter()
            .chain(target.iter())
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let r = DVector::from_iterator(n, unknown.iter().map(|&i| trial.stress[i] - target[i]));
        let r_norm = r.amax();
        if !r_norm.is_finite() {
            break;
        }
        if r_norm <= tol.stress + tol.relative * scale {
            return Ok((trial, de, it));
        }
        if it > 0 && mode == Jacobian::Tangent {
            let ratio = r_norm / residual;
            stats.worst_contraction = stats.worst_contraction.max(ratio);
            if ratio > 0.5 {
                mode = Jacobian::Secant;
                stats.secant_increments += 1;
            }
        }
        if mode == Jacobian::Secant && it > tol.max_iterations / 2 {
            mode = Jacobian::Differences;
            stats.difference_increments += 1;
        }
        residual = r_norm;
        match mode {
            Jacobian::Tangent => jac = block(&trial),
            Jacobian::Secant => {
                if let Some((dx, r_old)) = &last {
                    // Broyden's good update: J += (Δr - J Δx) Δxᵀ / (Δxᵀ Δx).
                    let dr = &r - r_old;
                    let denom = dx.dot(dx);
                    if denom > 0.0 {
                        let u = (dr - &jac * dx) / denom;
                        jac += u * dx.transpose();
                    }
                }
            }
            Jacobian::Differences => {
                let h = 1e-6 * de.iter().fold(1e-8f64, |m, v| m.max(v.abs()));
                for (b, &j) in unknown.iter().enumerate() {
                    let mut dp = de;
                    dp[j] += h;
                    let tp = point.trial(&dp, dt);
                    for (a, &i) in unknown.iter().enumerate() {
                        jac[(a, b)] = (tp.stress[i] - trial.stress[i]) / h;
                    }
                }
            }
        }
        let Some(delta) = jac.clone().lu().solve(&(-&r)) else {
            return Err(StepError::Mixed(
                "the stress-controlled block of the Jacobian is singular".into(),
            ));
        };
        for (k, &i) in unknown.iter().enumerate() {
            de[i] += delta[k];
        }
        last = Some((delta, r));
    }
    Err(StepError::Mixed(format!(
        "mixed control did not converge in {} iterations (stress residual {residual:e} Pa), \
         with DDSDDE, secant updates and a difference Jacobian",
        tol.max_iterations
    )))
}

/// Worst entry error of the trial's DDSDDE against finite differences of the UMAT's
/// stress with respect to the strain increment, relative to max |DDSDDE|, and its entry
/// (stress component, strain component). The step is relative to the scales of the
/// problem: 1e-3 of the largest strain increment component, but never so small that it
/// moves the stress by less than 1e-6 of its magnitude (below that a plasticity UMAT's own
/// convergence tolerance shows as a tangent error). For each column the best of the
/// central, forward and backward differences counts: at a kink of the stress update (an
/// increment ending exactly on the yield surface) the central difference straddles two
/// branches, while a wrong tangent disagrees with all three.
fn tangent_error(
    point: &MaterialPoint,
    trial: &Trial,
    de: &[f64; 6],
    dt: f64,
) -> (f64, (usize, usize)) {
    let amax = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let scale = amax(&trial.ddsdde);
    let sigma = amax(&trial.stress).max(amax(&point.stress));
    let mut h = 1e-3 * amax(de);
    if scale > 0.0 {
        h = h.max(1e-6 * sigma / scale);
    }
    let h = h.max(1e-12);
    let s0 = trial.stress;
    let mut worst: f64 = 0.0;
    let mut at = (0, 0);
    for j in 0..6 {
        let (mut p, mut m) = (*de, *de);
        p[j] += h;
        m[j] -= h;
        let (sp, sm) = (point.trial(&p, dt).stress, point.trial(&m, dt).stress);
        for i in 0..6 {
            let d = trial.ddsdde[j * 6 + i];
            let central = ((sp[i] - sm[i]) / (2.0 * h) - d).abs();
            let forward = ((sp[i] - s0[i]) / h - d).abs();
            let backward = ((s0[i] - sm[i]) / h - d).abs();
            let e = central.min(forward).min(backward);
            if e > worst {
                (worst, at) = (e, (i, j));
            }
        }
    }
    (if scale > 0.0 { worst / scale } else { worst }, at)
}
