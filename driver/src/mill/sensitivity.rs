//! How much each steady figure moves with each parameter: the elasticities
//! d ln(figure) / d ln(parameter) of the eight steady figures ([`Figure::ALL`]), each from
//! runs of the scene with one parameter scaled by 1 + h (forward differences against the
//! base run, or 1 ± h, central), and again with h/2, the check that the step measures a
//! slope rather than the stretch's noise or a curvature.
//!
//! Each entry carries the standard error that the runs' sampling errors give it
//! ([`super::sampling`]): an elasticity below twice its error is noise-dominated (the step
//! moved the figure less than the stretch's own scatter), one whose h and h/2 values differ
//! by more than their errors and a tenth is step-dependent.

use super::figures::Figure;
use super::outcome::Figures;
use super::parameters::{key_of, value_of, PLAN_FILE};
use super::scene::MillScene;
use crate::calibration::Calibration;
use serde::{Deserialize, Serialize};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// The relative step unless told otherwise.
pub const DEFAULT_STEP: f64 = 0.1;

/// The largest relative step (1 - h must stay well away from 0).
pub const MAX_STEP: f64 = 0.5;

/// An elasticity below this many of its standard errors measures nothing.
pub const NOISE_ERRORS: f64 = 2.0;

/// The h and h/2 elasticities may differ by their errors and this fraction.
pub const STEP_TOLERANCE: f64 = 0.1;

/// The scheme of the differences.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scheme {
    /// Against the base run: one run a parameter and step.
    Forward,
    /// 1 + h against 1 - h: two runs a parameter and step, no base run needed.
    Central,
}

/// One run of a study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Case {
    /// Its name, and the name of its directory (`000`, `001`, …).
    pub name: String,
    /// The parameter it varies (an index into [`Plan::parameters`]), none for the base and
    /// the samples.
    pub parameter: Option<usize>,
    /// The sample of the calibration it runs (an index into [`Plan::samples`]), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample: Option<usize>,
    /// The factor on the parameter's key (1 for the base).
    pub factor: f64,
    /// The parameter's value in it (theta as its GSDs give it; NaN, null in the file, for
    /// the base).
    #[serde(deserialize_with = "super::sampling::nan_if_null")]
    pub value: f64,
}

/// What a study runs (`sensitivity.json` beside the runs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The parameters' names, as given.
    pub parameters: Vec<String>,
    /// Their values in the base scene.
    pub base_values: Vec<f64>,
    /// The direction of each one's forward step: +1, or -1 where the scene refuses the
    /// value above (a value at its bound).
    pub directions: Vec<f64>,
    /// The relative step h.
    pub step: f64,
    /// The differences' scheme.
    pub scheme: Scheme,
    /// Whether h/2 is run too.
    pub check: bool,
    /// The runs, the base first (a forward study's).
    pub cases: Vec<Case>,
    /// The calibration's parameters the samples set (their names).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sampled: Vec<String>,
    /// The parameter sets drawn from the calibration's covariance, a run each.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub samples: Vec<Vec<f64>>,
    /// Whether the runs draw their own pictures.
    pub plots: bool,
}

/// The plan of a study of `base` and the scene of each case. Errors name the bad input: no
/// or a repeated parameter, one the scene does not have or whose value is 0 (no relative
/// step), a step outside (0, 0.5], a scaled value the scene refuses (a forward step goes
/// down where the value up is refused).
pub fn plan(
    base: &MillScene,
    parameters: &[String],
    step: f64,
    scheme: Scheme,
    check: bool,
    plots: bool,
) -> Result<(Plan, Vec<MillScene>), String> {
    if parameters.is_empty() {
        return Err("a sensitivity study needs at least one parameter (--params)".into());
    }
    if !(step.is_finite() && step > 0.0 && step <= MAX_STEP) {
        return Err(format!(
            "--step {step} must be a relative step in (0, {MAX_STEP}]: e.g. 0.1 scales each parameter by 1.1"
        ));
    }
    let mut base_values = Vec::new();
    for (k, p) in parameters.iter().enumerate() {
        if parameters[..k].contains(p) {
            return Err(format!("parameter '{p}' is given twice"));
        }
        let v = value_of(base, p).map_err(|e| format!("parameter '{p}': {e}"))?;
        if !(v.is_finite() && v != 0.0) {
            return Err(format!(
                "parameter '{p}' ({}) = {v} in the scene: a relative step needs a finite, nonzero value",
                key_of(p)
            ));
        }
        base_values.push(v);
    }
    let mut cases = Vec::new();
    let mut scenes = Vec::new();
    if scheme == Scheme::Forward {
        cases.push((None, 1.0));
        scenes.push(base.clone());
    }
    let mut directions = Vec::new();
    for (k, p) in parameters.iter().enumerate() {
        let key = key_of(p);
        let v0 = base.get(key)?;
        let scaled = |f: f64| {
            let mut s = base.clone();
            s.set(key, &format!("{:e}", v0 * f)).map(|_| s)
        };
        // A forward step goes down where the scene refuses up (a value at its bound: the
        // fractal dimension 3 that sets theta, for one).
        let sign = match scaled(1.0 + step) {
            Ok(_) => 1.0,
            Err(up) => match (scheme, scaled(1.0 - step)) {
                (Scheme::Forward, Ok(_)) => -1.0,
                _ => return Err(format!("parameter '{p}' scaled by {}: {up}", 1.0 + step)),
            },
        };
        directions.push(sign);
        let mut factors = vec![1.0 + sign * step];
        if scheme == Scheme::Central {
            factors.push(1.0 - step);
        }
        if check {
            factors.push(1.0 + sign * 0.5 * step);
            if scheme == Scheme::Central {
                factors.push(1.0 - 0.5 * step);
            }
        }
        for &f in &factors {
            let mut s = base.clone();
            s.set(key, &format!("{:e}", v0 * f))
                .map_err(|e| format!("parameter '{p}' scaled by {f}: {e}"))?;
            s.title = format!("{} ({key} x {f})", base.title);
            cases.push((Some(k), f));
            scenes.push(s);
        }
    }
    let cases = cases
        .into_iter()
        .zip(&scenes)
        .enumerate()
        .map(|(n, ((parameter, factor), s))| {
            Ok(Case {
                name: format!("{n:03}"),
                parameter,
                sample: None,
                factor,
                value: match parameter {
                    Some(k) => value_of(s, &parameters[k])?,
                    None => f64::NAN,
                },
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    Ok((
        Plan {
            parameters: parameters.to_vec(),
            base_values,
            directions,
            step,
            scheme,
            check,
            cases,
            sampled: Vec::new(),
            samples: Vec::new(),
            plots,
        },
        scenes,
    ))
}

/// Adds `n` runs to a study, each of `base` with the calibration's parameters set to a set
/// drawn from its covariance (seeded by `seed`): the sampled band of each figure is then
/// the spread of ln(figure) over them. An error for n < 2, a parameter the scene does not
/// have, or a drawn value the scene refuses.
pub fn add_samples(
    plan: &mut Plan,
    scenes: &mut Vec<MillScene>,
    base: &MillScene,
    cal: &Calibration,
    n: usize,
    seed: u64,
) -> Result<(), String> {
    let draws = cal.draw(n, seed).map_err(|e| format!("--samples: {e}"))?;
    for (i, values) in draws.iter().enumerate() {
        let mut s = base.clone();
        for (name, v) in cal.names.iter().zip(values) {
            if name == "theta" {
                return Err(
                    "--samples: theta is set by the GSDs, so a calibration of theta cannot be sampled here"
                        .into(),
                );
            }
            s.set(key_of(name), &format!("{v:e}"))
                .map_err(|e| format!("--samples: sample {} sets {name} = {v}: {e}", i + 1))?;
        }
        s.title = format!("{} (calibration sample {})", base.title, i + 1);
        plan.cases.push(Case {
            name: format!("{:03}", plan.cases.len()),
            parameter: None,
            sample: Some(i),
            factor: 1.0,
            value: f64::NAN,
        });
        scenes.push(s);
    }
    plan.sampled = cal.names.clone();
    plan.samples = draws;
    Ok(())
}

/// The sampled band of each figure: the standard deviation of ln(figure) over the sample
/// runs that have it, and how many did (`None` below two).
pub fn sampled_bands(
    plan: &Plan,
    runs: &[Result<Figures, String>],
) -> Vec<(Figure, Option<f64>, usize)> {
    Figure::ALL
        .iter()
        .map(|&f| {
            let logs: Vec<f64> = plan
                .cases
                .iter()
                .zip(runs)
                .filter(|(c, _)| c.sample.is_some())
                .filter_map(|(_, r)| r.as_ref().ok()?.steady(f))
                .filter(|e| e.value > 0.0)
                .map(|e| e.value.ln())
                .collect();
            let n = logs.len();
            let sd = (n >= 2).then(|| {
                let m = logs.iter().sum::<f64>() / n as f64;
                (logs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
            });
            (f, sd, n)
        })
        .collect()
}

/// What an entry's numbers say.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Measured: above its noise, and h and h/2 agree (or h/2 was not run).
    Measured,
    /// Below [`NOISE_ERRORS`] of its standard error: the step's effect is within the
    /// stretch's scatter, so it bounds the elasticity rather than measures it.
    Noise,
    /// h and h/2 disagree beyond their errors and [`STEP_TOLERANCE`]: the figure is not
    /// linear over the step (take a smaller one), or a run was not steady.
    Step,
    /// A run failed or has not the figure (a foreign material's product, no steady state).
    Missing,
}

impl Status {
    /// Its mark in the tables.
    pub fn mark(self) -> &'static str {
        match self {
            Status::Measured => "",
            Status::Noise => " (noise)",
            Status::Step => " (step)",
            Status::Missing => "",
        }
    }
}

/// The elasticity of one figure to one parameter.
#[derive(Debug, Clone, Serialize)]
pub struct Entry {
    /// The parameter's name.
    pub parameter: String,
    /// The figure.
    pub figure: Figure,
    /// d ln(figure) / d ln(parameter) at the step h (NaN when missing).
    pub elasticity: f64,
    /// Its standard error, from the runs' sampling errors.
    pub standard_error: f64,
    /// The same at h/2, when run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub half_step: Option<f64>,
    /// Its standard error.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub half_step_error: Option<f64>,
    /// What the numbers say.
    pub status: Status,
    /// Why it is missing.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub why: Option<String>,
}

/// The elasticity of `figure` between two runs whose parameter values are `x0` and `x1`,
/// and its standard error; `Err` says why there is none.
fn difference(
    figure: Figure,
    (x0, r0): (f64, &Result<Figures, String>),
    (x1, r1): (f64, &Result<Figures, String>),
) -> Result<(f64, f64), String> {
    let get = |r: &Result<Figures, String>| -> Result<(f64, f64), String> {
        let f = r.as_ref().map_err(|e| e.clone())?;
        let e = f
            .steady(figure)
            .ok_or_else(|| format!("a run has no steady {}", figure.label()))?;
        if e.value <= 0.0 {
            return Err(format!("{} = {} is not positive", figure.label(), e.value));
        }
        Ok((e.value, e.relative()))
    };
    let ((f0, s0), (f1, s1)) = (get(r0)?, get(r1)?);
    let dx = (x1 / x0).ln();
    let s = |v: f64| if v.is_finite() { v } else { 0.0 };
    Ok((
        (f1 / f0).ln() / dx,
        (s(s0).powi(2) + s(s1).powi(2)).sqrt() / dx.abs(),
    ))
}

/// The entries of a study from its runs' figures (`runs[k]` of `plan.cases[k]`), every
/// parameter against every figure.
pub fn entries(plan: &Plan, runs: &[Result<Figures, String>]) -> Vec<Entry> {
    let find = |k: usize, f: f64| -> Option<usize> {
        plan.cases
            .iter()
            .position(|c| c.parameter == Some(k) && (c.factor - f).abs() < 1e-12)
    };
    let base = plan
        .cases
        .iter()
        .position(|c| c.parameter.is_none() && c.sample.is_none());
    let mut out = Vec::new();
    for (k, p) in plan.parameters.iter().enumerate() {
        let x0 = plan.base_values[k];
        // The elasticity at step h: forward against the base, or central.
        let at = |h: f64, figure: Figure| -> Result<(f64, f64), String> {
            let up = find(k, 1.0 + plan.directions[k] * h).ok_or("no run up")?;
            let from = match plan.scheme {
                Scheme::Forward => base.map(|b| (x0, b)).ok_or("no base run")?,
                Scheme::Central => {
                    let d = find(k, 1.0 - h).ok_or("no run down")?;
                    (plan.cases[d].value, d)
                }
            };
            difference(
                figure,
                (from.0, &runs[from.1]),
                (plan.cases[up].value, &runs[up]),
            )
        };
        for figure in Figure::ALL {
            let full = at(plan.step, figure);
            let half = plan.check.then(|| at(0.5 * plan.step, figure));
            let entry = match full {
                Err(why) => Entry {
                    parameter: p.clone(),
                    figure,
                    elasticity: f64::NAN,
                    standard_error: f64::NAN,
                    half_step: None,
                    half_step_error: None,
                    status: Status::Missing,
                    why: Some(why),
                },
                Ok((e, se)) => {
                    let half = half.and_then(|h| h.ok());
                    let status = if e.abs() < NOISE_ERRORS * se {
                        Status::Noise
                    } else if half.is_some_and(|(e2, se2)| {
                        let d = (e - e2).abs();
                        d > NOISE_ERRORS * (se * se + se2 * se2).sqrt()
                            && d > STEP_TOLERANCE * e.abs()
                    }) {
                        Status::Step
                    } else {
                        Status::Measured
                    };
                    Entry {
                        parameter: p.clone(),
                        figure,
                        elasticity: e,
                        standard_error: se,
                        half_step: half.map(|h| h.0),
                        half_step_error: half.map(|h| h.1),
                        status,
                        why: None,
                    }
                }
            };
            out.push(entry);
        }
    }
    out
}

/// The entry of `parameter` and `figure`.
pub fn entry<'a>(entries: &'a [Entry], parameter: &str, figure: Figure) -> Option<&'a Entry> {
    entries
        .iter()
        .find(|e| e.parameter == parameter && e.figure == figure)
}

/// The entries as CSV (one line an entry).
pub fn csv(plan: &Plan, entries: &[Entry]) -> String {
    let mut o = String::from(
        "parameter,key,base_value,figure,elasticity,standard_error,elasticity_half_step,standard_error_half_step,status\n",
    );
    for e in entries {
        let k = plan.parameters.iter().position(|p| *p == e.parameter);
        let _ = writeln!(
            o,
            "{},{},{:e},{},{:.6},{:.6},{},{},{}",
            e.parameter,
            key_of(&e.parameter),
            k.map_or(f64::NAN, |k| plan.base_values[k]),
            e.figure.key(),
            e.elasticity,
            e.standard_error,
            e.half_step.map_or(String::new(), |v| format!("{v:.6}")),
            e.half_step_error
                .map_or(String::new(), |v| format!("{v:.6}")),
            match e.status {
                Status::Measured => "measured",
                Status::Noise => "noise",
                Status::Step => "step",
                Status::Missing => "missing",
            }
        );
    }
    o
}

/// Parameter `k` of `plan` with its key and base value, as the tables name it.
pub fn label(plan: &Plan, k: usize) -> String {
    let p = &plan.parameters[k];
    let v = plan.base_values[k];
    if p == "theta" {
        format!("theta = {v:.4} (via {})", key_of(p))
    } else if p == key_of(p) {
        format!("{p} = {v:.4e}")
    } else {
        format!("{p} ({} = {v:.4e})", key_of(p))
    }
}

/// The entries as a Markdown table: a row a parameter, a column a figure, each cell the
/// elasticity and its standard error, marked where noise-dominated or step-dependent.
pub fn markdown(plan: &Plan, entries: &[Entry]) -> String {
    let mut o =
        format!(
        "Elasticities d ln(figure) / d ln(parameter) of the steady figures, {} differences with \
         the step h = {}{}; each with its standard error from the runs' sampling errors. \
         (noise): below {NOISE_ERRORS} standard errors, so the step's effect is within the \
         stretch's scatter and the value only bounds the elasticity; (step): h and h/2 disagree \
         beyond their errors and {:.0} %.\n\n| parameter |",
        match plan.scheme {
            Scheme::Forward => "forward",
            Scheme::Central => "central",
        },
        plan.step,
        if plan.check { " (checked with h/2)" } else { "" },
        100.0 * STEP_TOLERANCE
    );
    for f in Figure::ALL {
        let _ = write!(o, " {} |", f.label());
    }
    o.push_str("\n|---|");
    for _ in Figure::ALL {
        o.push_str("---|");
    }
    o.push('\n');
    for (k, p) in plan.parameters.iter().enumerate() {
        let _ = write!(o, "| {} |", label(plan, k));
        for f in Figure::ALL {
            match entry(entries, p, f) {
                Some(e) if e.status != Status::Missing => {
                    let _ = write!(
                        o,
                        " {:+.3} ± {:.3}{} |",
                        e.elasticity,
                        e.standard_error,
                        e.status.mark()
                    );
                }
                _ => o.push_str(" - |"),
            }
        }
        o.push('\n');
    }
    o
}

/// The parameters that move `figure` most (by |elasticity|, whatever their mark), at most
/// `n`.
pub fn dominant(entries: &[Entry], figure: Figure, n: usize) -> Vec<&Entry> {
    let mut v: Vec<&Entry> = entries
        .iter()
        .filter(|e| e.figure == figure && e.elasticity.is_finite())
        .collect();
    v.sort_by(|a, b| b.elasticity.abs().total_cmp(&a.elasticity.abs()));
    v.truncate(n);
    v
}

/// The elasticities as a grid (`sensitivity.svg`): a row a parameter, a column a figure;
/// a noise-dominated cell grey, a step-dependent one framed, a missing one blank.
fn chart(path: &Path, plan: &Plan, entries: &[Entry]) -> Result<(), String> {
    use crate::charts::GridCell;
    let rows: Vec<String> = (0..plan.parameters.len()).map(|k| label(plan, k)).collect();
    let columns: Vec<(String, String)> = Figure::ALL
        .iter()
        .map(|f| (f.label().to_string(), f.unit().to_string()))
        .collect();
    let cells: Vec<Vec<Option<GridCell>>> = plan
        .parameters
        .iter()
        .map(|p| {
            Figure::ALL
                .iter()
                .map(|&f| {
                    let e = entry(entries, p, f).filter(|e| e.status != Status::Missing)?;
                    Some(GridCell {
                        value: e.elasticity,
                        error: e.standard_error,
                        mark: e.status.mark(),
                        grey: e.status == Status::Noise,
                        framed: e.status == Status::Step,
                    })
                })
                .collect()
        })
        .collect();
    crate::charts::grid_chart(
        path,
        &format!(
            "elasticities d ln(figure) / d ln(parameter), {} step h = {}",
            match plan.scheme {
                Scheme::Forward => "forward",
                Scheme::Central => "central",
            },
            plan.step
        ),
        &rows,
        &columns,
        &cells,
        "grey: below 2 standard errors (noise); framed: h and h/2 disagree (step); red: the figure rises with the parameter, blue: it falls",
    )
}

/// What `sensitivity.json` holds: the plan, and once the runs are in, the entries.
#[derive(Debug, Clone, Serialize)]
struct Written<'a> {
    plan: &'a Plan,
    #[serde(skip_serializing_if = "<[Entry]>::is_empty")]
    entries: &'a [Entry],
    #[serde(skip_serializing_if = "Option::is_none")]
    calibration: Option<&'a CalibrationBands>,
}

/// The calibration's band of each figure (`calibration_bands`).
#[derive(Debug, Clone, Serialize)]
pub struct CalibrationBands {
    /// The calibration (the fit's parameters, standard errors and correlation).
    pub calibration: Calibration,
    /// Each figure's relative band sqrt(gᵀ C g), or why it has none.
    pub bands: Vec<(Figure, Result<f64, String>)>,
    /// The fit's parameters whose value differs from the scene's (the band is of the fit's
    /// material, about the scene's).
    pub differs: Vec<String>,
    /// With samples: each figure's sampled band and the number of sample runs it is over.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub sampled: Vec<(Figure, Option<f64>, usize)>,
}

/// The linearised band of each figure from `cal` and the study's elasticities: each of the
/// calibration's parameters must be among the study's (by name or key).
pub fn calibration_bands(plan: &Plan, entries: &[Entry], cal: &Calibration) -> CalibrationBands {
    let param = |fit_name: &str| {
        plan.parameters
            .iter()
            .position(|p| p == fit_name || key_of(p) == key_of(fit_name))
    };
    let bands = Figure::ALL
        .iter()
        .map(|&f| {
            let band = cal.band(|name| {
                param(name)
                    .and_then(|k| entry(entries, &plan.parameters[k], f))
                    .map(|e| e.elasticity)
            });
            (f, band)
        })
        .collect();
    let differs = cal
        .names
        .iter()
        .zip(&cal.values)
        .filter_map(|(n, &v)| {
            let k = param(n)?;
            let v0 = plan.base_values[k];
            ((v / v0 - 1.0).abs() > 1e-6)
                .then(|| format!("{n}: the fit's {v:.6e}, the scene's {v0:.6e}"))
        })
        .collect();
    CalibrationBands {
        calibration: cal.clone(),
        bands,
        differs,
        sampled: Vec::new(),
    }
}

/// The plan of `sensitivity.json` in `dir` (as `export` or a study here wrote it).
pub fn read_plan(dir: &Path) -> Result<Plan, String> {
    let p = dir.join(PLAN_FILE);
    let text = std::fs::read_to_string(&p).map_err(|e| {
        format!(
            "cannot read {}: {e} (is {} a directory written by breakage sensitivity?)",
            p.display(),
            dir.display()
        )
    })?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))?;
    serde_json::from_value(v["plan"].clone()).map_err(|e| format!("{}: plan: {e}", p.display()))
}

fn write_plan(
    dir: &Path,
    plan: &Plan,
    entries: &[Entry],
    calibration: Option<&CalibrationBands>,
) -> Result<PathBuf, String> {
    let p = dir.join(PLAN_FILE);
    let text = serde_json::to_string_pretty(&Written {
        plan,
        entries,
        calibration,
    })
    .map_err(|e| e.to_string())?;
    crate::files::write_whole(&p, &text)?;
    Ok(p)
}

/// Writes the scenes of `plan` (`000.toml`, …), its Slurm and local runners and its
/// `sensitivity.json` into `dir`, to run elsewhere and gather with `collect`.
pub fn export(dir: &Path, plan: &Plan, scenes: &[MillScene]) -> Result<Vec<PathBuf>, String> {
    let (runs, mut files) = super::sweep::export_scenes(
        dir,
        scenes,
        "The sensitivity study",
        &format!("breakage sensitivity --collect {}", dir.display()),
        plan.plots,
    )?;
    debug_assert!(runs.iter().zip(&plan.cases).all(|(r, c)| *r == c.name));
    files.push(write_plan(dir, plan, &[], None)?);
    Ok(files)
}

/// The figures of every run of the exported study in `dir`, and its plan.
pub fn collect(dir: &Path) -> Result<(Plan, Vec<Result<Figures, String>>), String> {
    let plan = read_plan(dir)?;
    let runs = plan
        .cases
        .iter()
        .map(|c| super::sweep::read_run(dir, &c.name))
        .collect();
    Ok((plan, runs))
}

/// What a study wrote.
pub struct Report {
    /// Its entries.
    pub entries: Vec<Entry>,
    /// The Markdown table (also in `sensitivity.md`).
    pub table: String,
    /// Every file written.
    pub files: Vec<PathBuf>,
}

/// The entries of a study's runs, written into `dir`: `sensitivity.json` (the plan and
/// the entries), `sensitivity.csv`, `sensitivity.md` (the table and which parameters
/// dominate the energy and the product's D50, and with a calibration each figure's band)
/// and `sensitivity.svg`.
pub fn write_report(
    dir: &Path,
    plan: &Plan,
    runs: &[Result<Figures, String>],
    calibration: Option<&Calibration>,
) -> Result<Report, String> {
    let entries = entries(plan, runs);
    let bands = calibration.map(|c| {
        let mut b = calibration_bands(plan, &entries, c);
        if !plan.samples.is_empty() {
            b.sampled = sampled_bands(plan, runs);
        }
        b
    });
    let mut files = vec![write_plan(dir, plan, &entries, bands.as_ref())?];
    let mut table = markdown(plan, &entries);
    if let Some(b) = &bands {
        let _ = writeln!(
            table,
            "\nThe calibration's band of each figure, linearised (sqrt(g^T C g) with the \
             fit's covariance of {}, from {}):\n",
            b.calibration.names.join(", "),
            b.calibration.source
        );
        for (f, band) in &b.bands {
            let sampled =
                b.sampled
                    .iter()
                    .find(|s| s.0 == *f)
                    .map_or(String::new(), |(_, v, n)| match v {
                        Some(v) => format!("; sampled over {n} runs: {:.2} %", 100.0 * v),
                        None => format!("; sampled: - ({n} runs have it)"),
                    });
            let _ = match band {
                Ok(v) => writeln!(table, "- {}: {:.2} %{sampled}", f.label(), 100.0 * v),
                Err(e) => writeln!(table, "- {}: - ({e}){sampled}", f.label()),
            };
        }
        for d in &b.differs {
            let _ = writeln!(
                table,
                "\nWarning: {d}; the band is the fit's, the elasticities the scene's."
            );
        }
    }
    for f in [Figure::SpecificEnergy, Figure::D50] {
        let top: Vec<String> = dominant(&entries, f, 3)
            .iter()
            .map(|e| {
                let mark = e.status.mark().trim().trim_matches(['(', ')']);
                if mark.is_empty() {
                    format!("{} ({:+.3})", e.parameter, e.elasticity)
                } else {
                    format!("{} ({:+.3}, {mark})", e.parameter, e.elasticity)
                }
            })
            .collect();
        let _ = writeln!(
            table,
            "\nThe {} moves most with: {}.",
            f.label(),
            if top.is_empty() {
                "- (no entries)".to_string()
            } else {
                top.join(", ")
            }
        );
    }
    let failed: Vec<String> = plan
        .cases
        .iter()
        .zip(runs)
        .filter_map(|(c, r)| r.as_ref().err().map(|e| format!("run {}: {e}", c.name)))
        .collect();
    if !failed.is_empty() {
        let _ = writeln!(table, "\nRuns without figures:\n");
        for f in &failed {
            let _ = writeln!(table, "- {f}");
        }
    }
    for (name, body) in [
        ("sensitivity.csv", csv(plan, &entries)),
        ("sensitivity.md", table.clone()),
    ] {
        let p = dir.join(name);
        crate::files::write_whole(&p, &body)?;
        files.push(p);
    }
    let svg = dir.join("sensitivity.svg");
    chart(&svg, plan, &entries)?;
    files.push(svg);
    Ok(Report {
        entries,
        table,
        files,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mill::sampling::MeanError;

    /// Figures whose steady energy is `e` (J/kg, relative error `rel`) and the others 1.
    fn figures(e: f64, rel: f64) -> Result<Figures, String> {
        let mut f = Figures::from_json(&serde_json::json!({
            "headline": {"steady": true}, "milled": true
        }))?;
        f.sampling = Figure::ALL
            .iter()
            .map(|&figure| MeanError {
                figure,
                value: if figure == Figure::SpecificEnergy {
                    e
                } else {
                    1.0
                },
                standard_error: if figure == Figure::SpecificEnergy {
                    rel * e
                } else {
                    0.0
                },
                batches: 16,
                lag1: 0.0,
                independent: true,
            })
            .collect();
        Ok(f)
    }

    /// A plan of Ec and theta (forward; theta's step goes down) or M (central: theta's
    /// cannot go up).
    fn plan_of(scheme: Scheme, check: bool) -> (Plan, Vec<MillScene>) {
        let base = MillScene::builtin_default();
        let second = match scheme {
            Scheme::Forward => "theta",
            Scheme::Central => "M",
        };
        plan(
            &base,
            &["Ec".to_string(), second.to_string()],
            0.1,
            scheme,
            check,
            false,
        )
        .unwrap()
    }

    /// A figure that goes as the parameter's square has elasticity 2, forward and central,
    /// checked by h/2; a noisy one is marked; one that bends over the step is marked.
    #[test]
    fn elasticities_of_a_power_law_and_what_marks_them() {
        for scheme in [Scheme::Forward, Scheme::Central] {
            let (p, _) = plan_of(scheme, true);
            let power = |case: &Case, rel: f64, bend: bool| {
                let x = match case.parameter {
                    Some(k) => case.value / p.base_values[k],
                    None => 1.0,
                };
                let bent = if bend {
                    (100.0 * (x - 1.0).powi(2)).exp()
                } else {
                    1.0
                };
                let e = 1000.0 * x * x * bent;
                figures(e, rel)
            };
            let runs: Vec<_> = p.cases.iter().map(|c| power(c, 1e-4, false)).collect();
            let e = entries(&p, &runs);
            let en = entry(&e, "Ec", Figure::SpecificEnergy).unwrap();
            assert!((en.elasticity - 2.0).abs() < 1e-9, "{scheme:?} {en:?}");
            assert_eq!(en.status, Status::Measured);
            assert!(
                en.standard_error > 0.0 && en.standard_error < 0.01,
                "{en:?}"
            );
            // The product figures are 1 in every run: elasticity 0 with no error, not noise.
            let b = entry(&e, "Ec", Figure::ProductB).unwrap();
            assert_eq!(b.elasticity, 0.0);
            // An error of 20 % in each run: 2 is within twice the error.
            let runs: Vec<_> = p.cases.iter().map(|c| power(c, 0.2, false)).collect();
            let en = entries(&p, &runs);
            let en = entry(&en, "Ec", Figure::SpecificEnergy).unwrap();
            assert_eq!(en.status, Status::Noise, "{en:?}");
            // A figure that bends, x² e^(100 (x - 1)²), whose elasticity at x = 1 is 2: the
            // forward step of 0.1 sees 2 + 1/ln 1.1 = 12.5, h/2 2 + 0.25/ln 1.05 = 7.1.
            if scheme == Scheme::Forward {
                let runs: Vec<_> = p.cases.iter().map(|c| power(c, 1e-4, true)).collect();
                let en = entries(&p, &runs);
                let en = entry(&en, "Ec", Figure::SpecificEnergy).unwrap();
                assert_eq!(en.status, Status::Step, "{en:?}");
            }
            // A failed run leaves its entries missing, with the reason.
            let mut runs: Vec<_> = p.cases.iter().map(|c| power(c, 1e-4, false)).collect();
            let up = p
                .cases
                .iter()
                .position(|c| c.parameter == Some(0) && (c.factor - 1.1).abs() < 1e-12)
                .unwrap();
            runs[up] = Err("it diverged".into());
            let en = entries(&p, &runs);
            let en = entry(&en, "Ec", Figure::SpecificEnergy).unwrap();
            assert_eq!(en.status, Status::Missing);
            assert_eq!(en.why.as_deref(), Some("it diverged"));
        }
    }

    /// Forward: the base and two runs a parameter; central: four; theta is measured on the
    /// GSDs, through the fractal dimension.
    #[test]
    fn a_plan_runs_what_its_scheme_needs() {
        let (p, scenes) = plan_of(Scheme::Forward, true);
        assert_eq!(p.cases.len(), 5);
        assert_eq!(scenes.len(), 5);
        assert!(p.cases[0].parameter.is_none());
        let (c, _) = plan_of(Scheme::Central, true);
        assert_eq!(c.cases.len(), 8);
        let (one, _) = plan_of(Scheme::Forward, false);
        assert_eq!(one.cases.len(), 3);
        // Ec's value in its case is the scaled one; theta's follows from the GSDs.
        let ec = &p.cases[1];
        assert_eq!(ec.parameter, Some(0));
        assert!((ec.value / p.base_values[0] - 1.1).abs() < 1e-12);
        let th = p.cases.iter().find(|c| c.parameter == Some(1)).unwrap();
        assert!(th.value != p.base_values[1] && th.value > 0.0 && th.value < 1.0);
        // The fractal dimension is 3, its largest: its step goes down.
        assert_eq!(p.directions, [1.0, -1.0]);
        let alpha = scenes[3].get("gsd.fractal_dimension").unwrap();
        assert!((alpha - 2.7).abs() < 1e-12, "{alpha}");
        assert!(plan(
            &MillScene::builtin_default(),
            &["theta".to_string()],
            0.1,
            Scheme::Central,
            false,
            false
        )
        .unwrap_err()
        .contains("fractal dimension"));
    }

    /// Samples of an Ec calibration known to 1 %: each sample run is the base with Ec
    /// drawn; a figure that goes as Ec² has the sampled band 2 % over 200 samples within
    /// 15 %, and the linearised band 2 % from the elasticity 2.
    #[test]
    fn samples_of_the_calibration_give_the_sampled_band() {
        let base = MillScene::builtin_default();
        let (mut p, mut scenes) = plan(
            &base,
            &["Ec".to_string()],
            0.1,
            Scheme::Forward,
            false,
            false,
        )
        .unwrap();
        let cal = Calibration::new(
            "test".into(),
            vec!["Ec".into()],
            vec![3e5],
            vec![3e3],
            vec![vec![1.0]],
        )
        .unwrap();
        assert!(add_samples(&mut p, &mut scenes, &base, &cal, 1, 1)
            .unwrap_err()
            .contains("at least 2"));
        add_samples(&mut p, &mut scenes, &base, &cal, 200, 1).unwrap();
        assert_eq!(p.cases.len(), 202);
        assert_eq!(scenes.len(), 202);
        assert_eq!(p.cases[2].sample, Some(0));
        assert_eq!(scenes[2].material.Ec, p.samples[0][0]);
        let runs: Vec<_> = scenes
            .iter()
            .map(|s| figures(1000.0 * (s.material.Ec / 3e5).powi(2), 1e-4))
            .collect();
        // The base is the base, not a sample: the elasticity is the base's against 1.1.
        let e = entries(&p, &runs);
        let en = entry(&e, "Ec", Figure::SpecificEnergy).unwrap();
        assert!((en.elasticity - 2.0).abs() < 1e-9, "{en:?}");
        let sampled = sampled_bands(&p, &runs);
        let (_, band, n) = sampled
            .iter()
            .find(|b| b.0 == Figure::SpecificEnergy)
            .unwrap();
        assert_eq!(*n, 200);
        assert!((band.unwrap() / 0.02 - 1.0).abs() < 0.15, "{band:?}");
        let lin = calibration_bands(&p, &e, &cal);
        let l = lin
            .bands
            .iter()
            .find(|b| b.0 == Figure::SpecificEnergy)
            .unwrap();
        assert!((l.1.as_ref().unwrap() - 0.02).abs() < 1e-9);
    }

    #[test]
    fn bad_input_is_named() {
        let base = MillScene::builtin_default();
        let p = |names: &[&str], step: f64| {
            let names: Vec<String> = names.iter().map(|s| s.to_string()).collect();
            plan(&base, &names, step, Scheme::Forward, true, false).map(|_| ())
        };
        let err = |r: Result<(), String>| r.unwrap_err();
        assert!(err(p(&["nonsense.key"], 0.1)).contains("nonsense"));
        assert!(err(p(&["K"], 0.0)).contains("--step 0"));
        assert!(err(p(&["K"], -0.1)).contains("--step -0.1"));
        assert!(err(p(&["K"], 0.9)).contains("(0, 0.5]"));
        assert!(err(p(&[], 0.1)).contains("at least one parameter"));
        assert!(err(p(&["K", "K"], 0.1)).contains("twice"));
        assert!(err(p(&["solver.element"], 0.1)).contains("not a number"));
        let mut resting = base.clone();
        resting.set("mill.friction", "0").unwrap();
        let names = vec!["friction".to_string()];
        let e = plan(&resting, &names, 0.1, Scheme::Forward, false, false).unwrap_err();
        assert!(e.contains("nonzero"), "{e}");
    }
}
