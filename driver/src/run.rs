//! Driving a material point through a scene: mixed strain/stress control, PNEWDT
//! cut-backs, and the optional tangent check.

use crate::scene::{Control, Scene, Stage};
use crate::umat::{MaterialPoint, Trial, Umat};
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
    /// Check DDSDDE against central differences at every increment.
    pub check_tangent: bool,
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
    /// Worst tangent error (max entry error / max |DDSDDE|), with the stage and the time.
    pub tangent_worst: Option<(f64, usize, f64)>,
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
}

/// Runs `scene` through `umat`. `progress(done, total)` is called after each increment.
pub fn run(
    scene: &Scene,
    umat: &Umat,
    opts: &RunOptions,
    mut progress: impl FnMut(usize, usize),
) -> Result<(Vec<Row>, RunStats), String> {
    let mut statev = vec![0.0; scene.nstatv];
    statev[0] = scene.initial_b;
    let mut point = MaterialPoint::new(umat, scene.props.clone(), scene.initial_stress, statev);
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
    match solve_increment(scene, point, stage, start, f0, f1) {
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
                let e = tangent_error(point, &trial, &de, dt);
                if stats.tangent_worst.is_none_or(|(w, _, _)| e > w) {
                    stats.tangent_worst = Some((e, si, point.time + dt));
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
/// are found by Newton's method on the UMAT's DDSDDE so that their stress reaches the
/// stage's linear path to its targets. Returns the accepted trial, the strain increment
/// and the Newton iterations.
fn solve_increment(
    scene: &Scene,
    point: &MaterialPoint,
    stage: &Stage,
    start: &[f64; 6],
    f0: f64,
    f1: f64,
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
    let mut residual = f64::INFINITY;
    for it in 0..=tol.max_iterations {
        let trial = point.trial(&de, dt);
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
        let r = DVector::from_iterator(
            unknown.len(),
            unknown.iter().map(|&i| trial.stress[i] - target[i]),
        );
        residual = r.amax();
        if !residual.is_finite() {
            break;
        }
        if residual <= tol.stress + tol.relative * scale {
            return Ok((trial, de, it));
        }
        let d = DMatrix::from_fn(unknown.len(), unknown.len(), |a, b| {
            trial.ddsdde[unknown[b] * 6 + unknown[a]]
        });
        let Some(delta) = d.lu().solve(&(-r)) else {
            return Err(StepError::Mixed(
                "the stress-controlled block of DDSDDE is singular".into(),
            ));
        };
        for (k, &i) in unknown.iter().enumerate() {
            de[i] += delta[k];
        }
    }
    Err(StepError::Mixed(format!(
        "mixed control did not converge in {} iterations (stress residual {residual:e} Pa)",
        tol.max_iterations
    )))
}

/// Worst entry error of the trial's DDSDDE against finite differences of the UMAT's
/// stress with respect to the strain increment, relative to max |DDSDDE|. For each column
/// the best of the central, forward and backward differences counts: at a kink of the
/// stress update (an increment ending exactly on the yield surface, as when reloading to a
/// previous peak) the central difference straddles two branches, while a wrong tangent
/// disagrees with all three.
fn tangent_error(point: &MaterialPoint, trial: &Trial, de: &[f64; 6], dt: f64) -> f64 {
    let h = 1e-6 * de.iter().fold(1e-6f64, |m, v| m.max(v.abs()));
    let scale = trial.ddsdde.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let s0 = trial.stress;
    let mut worst: f64 = 0.0;
    for j in 0..6 {
        let (mut p, mut m) = (*de, *de);
        p[j] += h;
        m[j] -= h;
        let (sp, sm) = (point.trial(&p, dt).stress, point.trial(&m, dt).stress);
        let col = |fd: &dyn Fn(usize) -> f64| {
            (0..6)
                .map(|i| (fd(i) - trial.ddsdde[j * 6 + i]).abs())
                .fold(0.0f64, f64::max)
        };
        let central = col(&|i| (sp[i] - sm[i]) / (2.0 * h));
        let forward = col(&|i| (sp[i] - s0[i]) / h);
        let backward = col(&|i| (s0[i] - sm[i]) / h);
        worst = worst.max(central.min(forward).min(backward));
    }
    if scale > 0.0 {
        worst / scale
    } else {
        worst
    }
}
