//! Calibration (`breakage fit`): the free PROPS of any UMAT identified from laboratory test
//! curves by weighted least squares (Levenberg–Marquardt, the `levenberg-marquardt` crate),
//! each test replayed through the material-point driver, with standard errors and the
//! correlation matrix from the Jacobian at the optimum and warnings where the data cannot
//! identify a parameter.
//!
//! The tests' CSV files hold SI values, strains as fractions and stresses in Pa, both
//! compression positive, with a header naming the columns: an isotropic test
//! `volumetric_strain, p_Pa`; an oedometric one `axial_strain, axial_stress_Pa`; a drained
//! triaxial one, sheared from isotropic consolidation at its `cell_pressure`,
//! `axial_strain, q_Pa, volumetric_strain` (strains from the start of shearing). A test may
//! carry a GSD measured after it (`gsd_file`, CSV `size_m, passing`), fitted through the
//! breakage material's B at the test's end.

use crate::point::material::Umat;
use crate::point::run::{run, RunOptions};
use crate::point::scene::Scene;
use breakage::model::ParamId;
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra34::{DMatrix as LmMatrix, DVector as LmVector, Dyn, Owned};
use serde::Deserialize;
use std::cell::Cell;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A kind of laboratory test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    /// Isotropic compression: p against volumetric strain.
    Isotropic,
    /// Oedometric compression: axial stress against axial strain.
    Oedometric,
    /// Drained triaxial compression at a cell pressure (Pa): q and volumetric strain
    /// against axial strain.
    DrainedTriaxial(f64),
}

impl Kind {
    /// The CSV columns: the abscissa, then the fitted ones.
    pub fn columns(self) -> &'static [&'static str] {
        match self {
            Kind::Isotropic => &["volumetric_strain", "p_Pa"],
            Kind::Oedometric => &["axial_strain", "axial_stress_Pa"],
            Kind::DrainedTriaxial(_) => &["axial_strain", "q_Pa", "volumetric_strain"],
        }
    }
}

/// One test's data.
#[derive(Debug, Clone, PartialEq)]
pub struct TestData {
    /// A name for reports (the file's stem).
    pub name: String,
    /// The kind.
    pub kind: Kind,
    /// The abscissa, strictly increasing (from 0 at the start of the test or shearing).
    pub x: Vec<f64>,
    /// The fitted columns, by name.
    pub y: Vec<(String, Vec<f64>)>,
    /// The test's weight in the sum of squares.
    pub weight: f64,
    /// Increments of the replay between two data points.
    pub increments: usize,
    /// Sieve sizes (m) of a GSD measured after the test, whose passing fractions are the
    /// last `y` column, `gsd_passing`; empty without one.
    pub gsd_sizes: Vec<f64>,
}

/// A free parameter: PROPS(index + 1), its start and bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct Free {
    /// Its name for reports (the breakage parameter's, or PROPS(n)).
    pub name: String,
    /// 0-based index into PROPS.
    pub index: usize,
    /// Start.
    pub start: f64,
    /// Bounds.
    pub lower: f64,
    /// See `lower`.
    pub upper: f64,
}

/// A calibration: the material (the scene's PROPS are the starting point and hold the fixed
/// values), the free parameters and the tests.
#[derive(Debug, Clone)]
pub struct Fit {
    /// Title.
    pub title: String,
    /// The material as a point scene (its stages are not used).
    pub scene: Scene,
    /// Free parameters.
    pub free: Vec<Free>,
    /// Tests.
    pub tests: Vec<TestData>,
    /// Each test's replay: the material with the test's stages (PROPS set per evaluation).
    replays: Vec<Scene>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ConfigFile {
    title: Option<String>,
    material: toml::Table,
    gsd: Option<toml::Table>,
    #[serde(rename = "parameter", default)]
    parameters: Vec<ParamSpec>,
    #[serde(rename = "test", default)]
    tests: Vec<TestSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ParamSpec {
    name: Option<String>,
    index: Option<usize>,
    start: Option<f64>,
    lower: f64,
    upper: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TestSpec {
    file: String,
    kind: String,
    cell_pressure: Option<f64>,
    weight: Option<f64>,
    increments: Option<usize>,
    gsd_file: Option<String>,
}

impl Fit {
    /// Reads a calibration file; test files are relative to it. Errors name the file, and
    /// for data the line and column.
    pub fn from_file(path: &Path) -> Result<Fit, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Fit::from_toml(&text, dir).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// Parses a calibration; test files are relative to `dir`.
    pub fn from_toml(text: &str, dir: &Path) -> Result<Fit, String> {
        let c: ConfigFile = toml::from_str(text).map_err(|e| e.to_string())?;
        let mut scene_text = toml::Table::new();
        scene_text.insert("material".into(), toml::Value::Table(c.material.clone()));
        if let Some(g) = &c.gsd {
            scene_text.insert("gsd".into(), toml::Value::Table(g.clone()));
        }
        let stage =
            "\n[[stage]]\npreset = \"isotropic\"\nvolumetric_strain = 0.001\nincrements = 1\n";
        let scene =
            Scene::from_toml(&(toml::to_string(&scene_text).map_err(|e| e.to_string())? + stage))
                .map_err(|e| format!("material: {e}"))?;
        if c.parameters.is_empty() {
            return Err("no [[parameter]]: name the PROPS to fit".into());
        }
        let mut free = Vec::new();
        for (k, p) in c.parameters.iter().enumerate() {
            let at = format!("parameter {}", k + 1);
            let index = match (&p.name, p.index) {
                (Some(n), None) => {
                    let names = ParamId::ALL.map(ParamId::name);
                    let id = ParamId::ALL.into_iter().find(|id| id.name() == n).ok_or_else(|| {
                        format!("{at}: name = \"{n}\" is not a breakage parameter ({names:?}); use index = PROPS number")
                    })?;
                    if scene.params.is_none() {
                        return Err(format!(
                            "{at}: name = \"{n}\" names a breakage parameter, but the material's PROPS are not the breakage model's; use index = PROPS number"
                        ));
                    }
                    breakage::abaqus::layout::props_index(id)
                }
                (None, Some(i)) if i >= 1 && i <= scene.props.len() => i - 1,
                (None, Some(i)) => {
                    return Err(format!(
                        "{at}: index = {i} is not a PROPS number (1 to {})",
                        scene.props.len()
                    ))
                }
                _ => return Err(format!("{at}: give either name or index")),
            };
            let name = p
                .name
                .clone()
                .unwrap_or_else(|| format!("PROPS({})", index + 1));
            let start = p.start.unwrap_or(scene.props[index]);
            if !(p.lower.is_finite() && p.upper.is_finite() && p.lower < p.upper) {
                return Err(format!(
                    "{at} ({name}): lower = {} must be below upper = {}",
                    p.lower, p.upper
                ));
            }
            if !(start > p.lower && start < p.upper) {
                return Err(format!(
                    "{at} ({name}): start = {start} must lie strictly between lower = {} and upper = {}",
                    p.lower, p.upper
                ));
            }
            if free.iter().any(|f: &Free| f.index == index) {
                return Err(format!("{at}: {name} is given twice"));
            }
            free.push(Free {
                name,
                index,
                start,
                lower: p.lower,
                upper: p.upper,
            });
        }
        if c.tests.is_empty() {
            return Err("no [[test]]".into());
        }
        let tests = c
            .tests
            .iter()
            .enumerate()
            .map(|(k, t)| {
                let at = format!("test {}", k + 1);
                let kind = match t.kind.as_str() {
                    "isotropic" => Kind::Isotropic,
                    "oedometric" => Kind::Oedometric,
                    "drained_triaxial" => Kind::DrainedTriaxial(match t.cell_pressure {
                        Some(p) if p.is_finite() && p > 0.0 => p,
                        _ => return Err(format!("{at}: drained_triaxial needs cell_pressure > 0 (Pa)")),
                    }),
                    other => {
                        return Err(format!(
                            "{at}: kind = \"{other}\"; the kinds are isotropic, oedometric, drained_triaxial"
                        ))
                    }
                };
                let path = dir.join(&t.file);
                let text = std::fs::read_to_string(&path)
                    .map_err(|e| format!("{at}: cannot read {}: {e}", path.display()))?;
                let mut d = parse_csv(&text, kind).map_err(|e| format!("{}:{e}", path.display()))?;
                d.name = path
                    .file_stem()
                    .map_or(format!("test{}", k + 1), |s| s.to_string_lossy().into_owned());
                if let Some(g) = &t.gsd_file {
                    if scene.gsd.is_none() {
                        return Err(format!("{at}: gsd_file needs the [gsd] section (the feed's and the ultimate GSD)"));
                    }
                    let gp = dir.join(g);
                    let text = std::fs::read_to_string(&gp)
                        .map_err(|e| format!("{at}: cannot read {}: {e}", gp.display()))?;
                    let (sizes, passing) = parse_gsd_csv(&text).map_err(|e| format!("{}:{e}", gp.display()))?;
                    d.gsd_sizes = sizes;
                    d.y.push(("gsd_passing".into(), passing));
                }
                d.weight = t.weight.unwrap_or(1.0);
                d.increments = t.increments.unwrap_or(4).clamp(1, 1000);
                if !(d.weight.is_finite() && d.weight > 0.0) {
                    return Err(format!("{at}: weight = {} must be positive", d.weight));
                }
                Ok(d)
            })
            .collect::<Result<Vec<_>, String>>()?;
        Fit::new(
            c.title.unwrap_or_else(|| "calibration".into()),
            scene,
            free,
            tests,
        )
    }

    /// A calibration of `scene`'s material (its stages are not used) on `tests`, each
    /// replayed by stages built here once.
    pub fn new(
        title: String,
        scene: Scene,
        free: Vec<Free>,
        tests: Vec<TestData>,
    ) -> Result<Fit, String> {
        let replays = tests
            .iter()
            .map(|t| replay(&scene, t))
            .collect::<Result<_, _>>()?;
        Ok(Fit {
            title,
            scene,
            free,
            tests,
            replays,
        })
    }

    /// The model's values at each test's data points, for PROPS `props`: per test, per
    /// fitted column.
    pub fn simulate(&self, umat: &Umat, props: &[f64]) -> Result<Vec<Vec<Vec<f64>>>, String> {
        self.tests
            .iter()
            .zip(&self.replays)
            .map(|(t, r)| simulate_test(r, umat, props, t))
            .collect()
    }

    /// The PROPS with the free ones set to `values`.
    pub fn props(&self, values: &[f64]) -> Vec<f64> {
        let mut p = self.scene.props.clone();
        for (f, v) in self.free.iter().zip(values) {
            p[f.index] = *v;
        }
        p
    }
}

/// A CSV read by [`csv_columns`]: each wanted column's index, the header's line number and
/// the data lines with their numbers (from 1).
type Columns<'t> = (Vec<usize>, usize, Vec<(usize, &'t str)>);

/// The data lines of a CSV (blank and `#` lines skipped, numbered from 1) and, for each
/// wanted column, its index in the header. Errors start with `line:`.
fn csv_columns<'t>(text: &'t str, want: &[&str], what: &str) -> Result<Columns<'t>, String> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(|(n, l)| (n + 1, l));
    let (hl, header) = lines.next().ok_or("1: the file is empty")?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let cols = want
        .iter()
        .map(|w| {
            names.iter().position(|n| n == w).ok_or_else(|| {
                format!("{hl}: no column \"{w}\" (the header has {names:?}; {what} needs {want:?})")
            })
        })
        .collect::<Result<_, _>>()?;
    Ok((cols, hl, lines.collect()))
}

/// Parses a test's CSV: the header must have the kind's columns (any order, others
/// ignored); every value must be a finite number, strains fractions (|e| <= 1) and stresses in
/// Pa, the abscissa strictly increasing. Errors start with `line:`.
pub fn parse_csv(text: &str, kind: Kind) -> Result<TestData, String> {
    let want = kind.columns();
    let (cols, hl, lines) = csv_columns(text, want, &format!("a {kind:?} test"))?;
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); want.len()];
    let mut rows = 0;
    for (ln, line) in lines {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        for (k, &c) in cols.iter().enumerate() {
            let raw = fields
                .get(c)
                .ok_or_else(|| format!("{}: column {} ({}) is missing", ln, c + 1, want[k]))?;
            let v: f64 = raw.parse().map_err(|_| {
                format!(
                    "{}: column {} ({}): \"{raw}\" is not a number",
                    ln,
                    c + 1,
                    want[k]
                )
            })?;
            if !v.is_finite() {
                return Err(format!(
                    "{}: column {} ({}): {raw} is not finite",
                    ln,
                    c + 1,
                    want[k]
                ));
            }
            if want[k].ends_with("strain") && v.abs() > 1.0 {
                return Err(format!(
                    "{}: column {} ({}): {v} is not a strain as a fraction (percent? give 0.05 for 5 %)",
                    ln,
                    c + 1,
                    want[k]
                ));
            }
            if k == 0 {
                if let Some(&prev) = values[0].last() {
                    if v <= prev {
                        return Err(format!(
                            "{}: column {} ({}): {v} after {prev}: the abscissa must increase (a monotone loading)",
                            ln,
                            c + 1,
                            want[k]
                        ));
                    }
                } else if v < 0.0 {
                    return Err(format!(
                        "{}: column {} ({}): {v} is negative: strains are compression positive",
                        ln,
                        c + 1,
                        want[k]
                    ));
                }
            }
            values[k].push(v);
        }
        rows += 1;
    }
    for (k, w) in want.iter().enumerate().skip(1) {
        if values[k].iter().all(|&v| v == 0.0) {
            return Err(format!(
                "{hl}: column {} ({w}) is zero throughout: nothing to fit",
                cols[k] + 1
            ));
        }
    }
    if rows < 2 {
        return Err(format!("{hl}: fewer than two data rows"));
    }
    for (k, w) in want.iter().enumerate().skip(1) {
        if w.ends_with("_Pa") {
            let m = values[k].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if m < 1e3 {
                return Err(format!(
                    "{hl}: column {} ({w}): the largest value is {m}: stresses are in Pa (kPa or MPa given?)",
                    cols[k] + 1
                ));
            }
        }
    }
    let x = values.remove(0);
    Ok(TestData {
        name: String::new(),
        kind,
        x,
        y: want[1..]
            .iter()
            .map(|s| s.to_string())
            .zip(values)
            .collect(),
        weight: 1.0,
        increments: 4,
        gsd_sizes: Vec::new(),
    })
}

/// Parses a GSD measured after a test (CSV `size_m, passing`): sizes positive and
/// increasing, passing fractions in [0, 1] and non-decreasing. Errors start with `line:`.
pub fn parse_gsd_csv(text: &str) -> Result<(Vec<f64>, Vec<f64>), String> {
    let want = ["size_m", "passing"];
    let (cols, hl, lines) = csv_columns(text, &want, "a GSD")?;
    let (mut sizes, mut passing) = (Vec::new(), Vec::new());
    for (ln, line) in lines {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let mut v = [0.0; 2];
        for (k, &c) in cols.iter().enumerate() {
            let raw = fields
                .get(c)
                .ok_or_else(|| format!("{}: column {} ({}) is missing", ln, c + 1, want[k]))?;
            v[k] = raw
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    format!(
                        "{}: column {} ({}): \"{raw}\" is not a finite number",
                        ln,
                        c + 1,
                        want[k]
                    )
                })?;
        }
        let at = |k: usize| format!("{}: column {} ({})", ln, cols[k] + 1, want[k]);
        if !(v[0] > 0.0 && v[0] < 1.0) {
            return Err(format!(
                "{}: {} is not a size in m (mm or um given?)",
                at(0),
                v[0]
            ));
        }
        if sizes.last().is_some_and(|&s| v[0] <= s) {
            return Err(format!(
                "{}: {} after {}: sizes must increase",
                at(0),
                v[0],
                sizes[sizes.len() - 1]
            ));
        }
        if !(0.0..=1.0).contains(&v[1]) {
            return Err(format!(
                "{}: {} is not a fraction (percent given?)",
                at(1),
                v[1]
            ));
        }
        if passing.last().is_some_and(|&p| v[1] < p) {
            return Err(format!(
                "{}: {} after {}: passing must not decrease",
                at(1),
                v[1],
                passing[passing.len() - 1]
            ));
        }
        sizes.push(v[0]);
        passing.push(v[1]);
    }
    if sizes.is_empty() {
        return Err(format!("{hl}: no sieve"));
    }
    Ok((sizes, passing))
}

/// The scene that replays test `t` on `base`'s material: a stage from each data point to
/// the next (after isotropic consolidation for a triaxial test).
fn replay(base: &Scene, t: &TestData) -> Result<Scene, String> {
    let mut stages = String::new();
    let mut last = 0.0;
    if let Kind::DrainedTriaxial(pc) = t.kind {
        let _ = write!(
            stages,
            "[[stage]]\npreset = \"isotropic\"\npressure = {pc:e}\nincrements = 20\n"
        );
    }
    for &x in &t.x {
        let dx = x - last;
        last = x;
        if dx <= 0.0 {
            continue; // a first point at 0
        }
        let _ = match t.kind {
            Kind::Isotropic => write!(stages, "[[stage]]\npreset = \"isotropic\"\nvolumetric_strain = {dx:e}\nincrements = {}\n", t.increments),
            Kind::Oedometric => write!(stages, "[[stage]]\npreset = \"oedometric\"\naxial_strain = {dx:e}\nincrements = {}\n", t.increments),
            Kind::DrainedTriaxial(pc) => write!(stages, "[[stage]]\npreset = \"drained_triaxial\"\naxial_strain = {dx:e}\ncell_pressure = {pc:e}\nincrements = {}\n", t.increments),
        };
    }
    base.with_stages(&stages)
}

fn simulate_test(
    replay: &Scene,
    umat: &Umat,
    props: &[f64],
    t: &TestData,
) -> Result<Vec<Vec<f64>>, String> {
    let mut scene = replay.clone();
    scene.props = props.to_vec();
    if scene.params.is_some() {
        scene.params = Some(breakage::model::Params::from_slice(props).map_err(|e| e.to_string())?);
    }
    let (rows, _) = run(&scene, umat, &RunOptions::default(), |_, _| {})?;
    // The row at the end of each data point's stage (and at 0 for a first point at 0).
    let mut at = Vec::with_capacity(t.x.len());
    let mut stage_end = std::collections::BTreeMap::new();
    for (k, r) in rows.iter().enumerate() {
        stage_end.insert(r.stage, k);
    }
    let offset = usize::from(matches!(t.kind, Kind::DrainedTriaxial(_)));
    let start = if offset == 1 {
        *stage_end.get(&0).ok_or("the replay ended early")?
    } else {
        0
    };
    let mut stage = offset;
    for &x in &t.x {
        if x <= 0.0 {
            at.push(start);
        } else {
            at.push(*stage_end.get(&stage).ok_or("the replay ended early")?);
            stage += 1;
        }
    }
    let d = |k: usize| crate::point::output::derived(&rows[k]);
    let ev0 = d(start).eps_v;
    let gsd_model = |_: ()| -> Result<Vec<f64>, String> {
        let l = umat
            .breakage_layout(&scene)
            .ok_or("a measured GSD needs the breakage material (its B)")?;
        let g = scene
            .gsd
            .as_ref()
            .ok_or("a measured GSD needs the [gsd] section")?;
        let b = rows.last().ok_or("no increment")?.statev[l.b];
        Ok(t.gsd_sizes
            .iter()
            .map(|&s| g.grading.passing(s, b))
            .collect())
    };
    t.y.iter()
        .map(|(name, _)| {
            if name == "gsd_passing" {
                return gsd_model(());
            }
            Ok(at
                .iter()
                .map(|&k| match name.as_str() {
                    "p_Pa" => d(k).p,
                    "axial_stress_Pa" => -rows[k].stress[0],
                    "q_Pa" => d(k).q,
                    "volumetric_strain" => d(k).eps_v - ev0,
                    _ => f64::NAN,
                })
                .collect())
        })
        .collect()
}

/// The transform between the optimiser's unbounded variable and a bounded parameter: a
/// logistic, in the logarithm where the bounds are positive and span more than a decade.
fn to_param(f: &Free, u: f64) -> f64 {
    let s = 1.0 / (1.0 + (-u).exp());
    if f.lower > 0.0 && f.upper / f.lower > 10.0 {
        (f.lower.ln() + (f.upper.ln() - f.lower.ln()) * s).exp()
    } else {
        f.lower + (f.upper - f.lower) * s
    }
}

fn to_free(f: &Free, p: f64) -> f64 {
    let s = if f.lower > 0.0 && f.upper / f.lower > 10.0 {
        (p.ln() - f.lower.ln()) / (f.upper.ln() - f.lower.ln())
    } else {
        (p - f.lower) / (f.upper - f.lower)
    };
    let s = s.clamp(1e-12, 1.0 - 1e-12);
    (s / (1.0 - s)).ln()
}

/// The weighted residuals of PROPS `props`: per test, column and point,
/// sqrt(weight) (model - data) / max |data| of the column.
fn residuals(fit: &Fit, umat: &Umat, props: &[f64]) -> Result<Vec<f64>, String> {
    let sim = fit.simulate(umat, props)?;
    let mut r = Vec::new();
    for (t, s) in fit.tests.iter().zip(&sim) {
        for ((_, data), model) in t.y.iter().zip(s) {
            let scale = data.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
            for (d, m) in data.iter().zip(model) {
                r.push(t.weight.sqrt() * (m - d) / scale);
            }
        }
    }
    if r.iter().all(|v| v.is_finite()) {
        Ok(r)
    } else {
        Err("the model gave a non-finite value".into())
    }
}

struct Problem<'a> {
    fit: &'a Fit,
    umat: &'a Umat,
    u: LmVector<f64>,
    evaluations: &'a Cell<usize>,
    iterations: &'a Cell<usize>,
    progress: &'a dyn Fn(Progress),
    /// The last evaluation: the optimiser asks for the residuals and then the Jacobian at
    /// the same point, whose residuals are the Jacobian's base.
    last: std::cell::RefCell<Option<(LmVector<f64>, LmVector<f64>)>>,
}

impl Problem<'_> {
    fn eval(&self, u: &LmVector<f64>) -> Option<LmVector<f64>> {
        if let Some((lu, lr)) = self.last.borrow().as_ref() {
            if lu == u {
                return Some(lr.clone());
            }
        }
        let r = self.evaluate(u)?;
        *self.last.borrow_mut() = Some((u.clone(), r.clone()));
        Some(r)
    }

    fn evaluate(&self, u: &LmVector<f64>) -> Option<LmVector<f64>> {
        let values: Vec<f64> = self
            .fit
            .free
            .iter()
            .zip(u.iter())
            .map(|(f, &u)| to_param(f, u))
            .collect();
        let r = residuals(self.fit, self.umat, &self.fit.props(&values)).ok()?;
        let n = self.evaluations.get() + 1;
        self.evaluations.set(n);
        (self.progress)(Progress {
            iterations: self.iterations.get(),
            evaluations: n,
            residual: r.iter().map(|v| v * v).sum::<f64>().sqrt(),
        });
        Some(LmVector::from_vec(r))
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, u: &LmVector<f64>) {
        self.u.copy_from(u);
    }

    fn params(&self) -> LmVector<f64> {
        self.u.clone()
    }

    fn residuals(&self) -> Option<LmVector<f64>> {
        self.eval(&self.u)
    }

    fn jacobian(&self) -> Option<LmMatrix<f64>> {
        // Levenberg–Marquardt asks for the Jacobian once per iteration.
        self.iterations.set(self.iterations.get() + 1);
        let r0 = self.eval(&self.u)?;
        let mut j = LmMatrix::zeros(r0.len(), self.u.len());
        for c in 0..self.u.len() {
            let h = 1e-6 * self.u[c].abs().max(1.0);
            let mut u = self.u.clone();
            u[c] += h;
            let r = self.evaluate(&u)?;
            j.set_column(c, &((r - &r0) / h));
        }
        Some(j)
    }
}

/// The result of a calibration.
#[derive(Debug, Clone)]
pub struct Fitted {
    /// The free parameters' values.
    pub values: Vec<f64>,
    /// Their standard errors (NaN where the data cannot identify them).
    pub std_errors: Vec<f64>,
    /// Their correlation matrix (row-major).
    pub correlation: Vec<Vec<f64>>,
    /// The root-mean-square of the weighted, scaled residuals at the optimum.
    pub rms: f64,
    /// Residuals, and so data points.
    pub points: usize,
    /// Model evaluations.
    pub evaluations: usize,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
    /// Why the optimiser stopped.
    pub termination: String,
    /// What the data cannot tell.
    pub warnings: Vec<String>,
    /// The model at the optimum, per test and column.
    pub model: Vec<Vec<Vec<f64>>>,
}

/// Where a fit is, for a progress line.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    /// Levenberg–Marquardt iterations so far.
    pub iterations: usize,
    /// Model evaluations so far (each replays every test).
    pub evaluations: usize,
    /// The norm of the weighted, scaled residuals of the last evaluation.
    pub residual: f64,
}

/// Fits. `progress` is called on every model evaluation.
pub fn fit(f: &Fit, umat: &Umat, progress: &dyn Fn(Progress)) -> Result<Fitted, String> {
    let start: Vec<f64> = f.free.iter().map(|p| p.start).collect();
    // The start must run.
    residuals(f, umat, &f.props(&start)).map_err(|e| format!("at the start values: {e}"))?;
    let (evaluations, iterations) = (Cell::new(0), Cell::new(0));
    let u0 = LmVector::from_iterator(f.free.len(), f.free.iter().map(|p| to_free(p, p.start)));
    let problem = Problem {
        fit: f,
        umat,
        u: u0,
        evaluations: &evaluations,
        iterations: &iterations,
        progress,
        last: std::cell::RefCell::new(None),
    };
    let (problem, report) = LevenbergMarquardt::new()
        .with_patience(200)
        .minimize(problem);
    let values: Vec<f64> = f
        .free
        .iter()
        .zip(problem.u.iter())
        .map(|(p, &u)| to_param(p, u))
        .collect();
    let props = f.props(&values);
    let r0 = residuals(f, umat, &props)?;
    let (n, p) = (r0.len(), values.len());
    // The Jacobian in the parameters themselves, by central differences.
    let mut j = nalgebra::DMatrix::zeros(n, p);
    for c in 0..p {
        let h = 1e-4 * values[c].abs().max(1e-12);
        let (mut vp, mut vm) = (values.clone(), values.clone());
        vp[c] += h;
        vm[c] -= h;
        let rp = residuals(f, umat, &f.props(&vp))?;
        let rm = residuals(f, umat, &f.props(&vm))?;
        for i in 0..n {
            j[(i, c)] = (rp[i] - rm[i]) / (2.0 * h);
        }
    }
    let rss: f64 = r0.iter().map(|v| v * v).sum();
    let dof = n.saturating_sub(p).max(1) as f64;
    let s2 = rss / dof;
    let mut warnings = Vec::new();
    // Scaled to relative parameter changes, the normal matrix's conditioning says what the
    // data can tell apart.
    let scaled = nalgebra::DMatrix::from_fn(n, p, |i, c| j[(i, c)] * values[c]);
    let norms: Vec<f64> = (0..p).map(|c| scaled.column(c).norm()).collect();
    let top = norms.iter().cloned().fold(0.0, f64::max);
    for (c, nrm) in norms.iter().enumerate() {
        if *nrm <= 1e-8 * top.max(1e-300) {
            warnings.push(format!(
                "{}: the tests do not depend on it; these data cannot identify it",
                f.free[c].name
            ));
        }
    }
    let jtj = scaled.transpose() * &scaled;
    let svd = jtj.clone().svd(false, false);
    let (smax, smin) = (svd.singular_values.max(), svd.singular_values.min());
    let (std_errors, correlation) = match jtj.clone().try_inverse() {
        Some(inv) if smin > 1e-14 * smax => {
            let se: Vec<f64> = (0..p)
                .map(|c| (s2 * inv[(c, c)]).sqrt() * values[c].abs())
                .collect();
            let corr = (0..p)
                .map(|a| {
                    (0..p)
                        .map(|b| inv[(a, b)] / (inv[(a, a)] * inv[(b, b)]).sqrt())
                        .collect()
                })
                .collect();
            (se, corr)
        }
        _ => {
            warnings.push(
                "the normal matrix is singular: some combination of the parameters is not identified by these data"
                    .into(),
            );
            (vec![f64::NAN; p], vec![vec![f64::NAN; p]; p])
        }
    };
    for a in 0..p {
        for (b, &c) in correlation[a].iter().enumerate().skip(a + 1) {
            if c.abs() > 0.95 {
                warnings.push(format!(
                    "{} and {} are correlated ({c:+.3}): these data cannot separate them",
                    f.free[a].name, f.free[b].name
                ));
            }
        }
        let rel = std_errors[a] / values[a].abs();
        if rel > 0.5 && norms[a] > 1e-8 * top {
            warnings.push(format!(
                "{}: standard error {:.0} % of the value: poorly identified by these data",
                f.free[a].name,
                100.0 * rel
            ));
        }
        let fr = &f.free[a];
        let span = fr.upper - fr.lower;
        if (values[a] - fr.lower).abs() < 1e-6 * span || (fr.upper - values[a]).abs() < 1e-6 * span
        {
            warnings.push(format!("{}: ended at a bound ({})", fr.name, values[a]));
        }
    }
    Ok(Fitted {
        model: f.simulate(umat, &props)?,
        values,
        std_errors,
        correlation,
        rms: (rss / n as f64).sqrt(),
        points: n,
        evaluations: evaluations.get(),
        iterations: iterations.get(),
        termination: format!("{:?}", report.termination),
        warnings,
    })
}

/// The `*USER MATERIAL` block of `props` for an ABAQUS or CalculiX deck (`props.inp`): the
/// keyword line with `CONSTANTS` and, for the breakage material, `UNSYMM` (its consistent
/// tangent is not symmetric) and its `*DEPVAR`; then the data lines, eight values a line at
/// most, as ABAQUS reads them. The values are printed to round trip (shortest exact form).
pub fn user_material(scene: &Scene, props: &[f64]) -> String {
    let breakage = scene.params.is_some();
    let mut inp = String::from("** written by breakage fit\n");
    if breakage {
        let _ = writeln!(
            inp,
            "*USER MATERIAL, CONSTANTS={}, UNSYMM\n** PROPS: K, G, Ec, M, omega, theta{}",
            props.len(),
            if props.len() > 6 { ", ..." } else { "" }
        );
    } else {
        let _ = writeln!(
            inp,
            "*USER MATERIAL, CONSTANTS={}\n** add UNSYMM if this UMAT's DDSDDE is not symmetric",
            props.len()
        );
    }
    for chunk in props.chunks(8) {
        let _ = writeln!(
            inp,
            "{}",
            chunk
                .iter()
                .map(|v| format!("{v:e}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if breakage {
        let _ = writeln!(inp, "*DEPVAR\n{}", scene.nstatv);
    }
    inp
}

/// Writes the report (`fit.txt`, also returned), the fitted scene (`fitted.toml`, a point
/// scene), the PROPS line (`props.inp`) and per test and column a picture of data and fit.
pub fn write(dir: &Path, f: &Fit, r: &Fitted) -> Result<(String, Vec<PathBuf>), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let mut text = format!(
        "{}: {} parameters from {} tests ({} points), {} iterations, {} model evaluations, {}\n",
        f.title,
        f.free.len(),
        f.tests.len(),
        r.points,
        r.iterations,
        r.evaluations,
        r.termination
    );
    let _ = writeln!(text, "rms of the scaled residuals {:.4e}\n", r.rms);
    let _ = writeln!(
        text,
        "{:>10} {:>14} {:>14} {:>9} {:>14}",
        "parameter", "value", "std error", "rel [%]", "start"
    );
    for (k, p) in f.free.iter().enumerate() {
        let _ = writeln!(
            text,
            "{:>10} {:>14.6e} {:>14.4e} {:>9.3} {:>14.6e}",
            p.name,
            r.values[k],
            r.std_errors[k],
            100.0 * r.std_errors[k] / r.values[k].abs(),
            p.start
        );
    }
    let _ = writeln!(text, "\ncorrelation matrix:");
    let _ = writeln!(
        text,
        "{:>10} {}",
        "",
        f.free
            .iter()
            .map(|p| format!("{:>9}", p.name))
            .collect::<String>()
    );
    for (k, p) in f.free.iter().enumerate() {
        let _ = writeln!(
            text,
            "{:>10} {}",
            p.name,
            r.correlation[k]
                .iter()
                .map(|c| format!("{c:>9.3}"))
                .collect::<String>()
        );
    }
    for w in &r.warnings {
        let _ = writeln!(text, "WARNING: {w}");
    }
    let props = f.props(&r.values);
    let inp = user_material(&f.scene, &props);
    let _ = write!(text, "\nPROPS:\n{inp}");
    let mut files = Vec::new();
    let mut put = |name: &str, body: &str| -> Result<(), String> {
        let p = dir.join(name);
        crate::files::write_whole(&p, body)?;
        files.push(p);
        Ok(())
    };
    put("fit.txt", &text)?;
    put("props.inp", &inp)?;
    let nan_null = |v: f64| {
        if v.is_finite() {
            serde_json::json!(v)
        } else {
            serde_json::Value::Null
        }
    };
    let parameters: serde_json::Map<String, serde_json::Value> = f
        .free
        .iter()
        .enumerate()
        .map(|(k, p)| {
            (
                p.name.to_string(),
                serde_json::json!({
                    "value": r.values[k],
                    "std_error": nan_null(r.std_errors[k]),
                    "start": p.start,
                }),
            )
        })
        .collect();
    let summary = serde_json::json!({
        "title": f.title,
        // The order of `correlation`'s rows and columns (the map above is by name).
        "free": f.free.iter().map(|p| p.name.clone()).collect::<Vec<_>>(),
        "parameters": parameters,
        "props": props,
        "rms": r.rms,
        "points": r.points,
        "iterations": r.iterations,
        "evaluations": r.evaluations,
        "termination": r.termination,
        "correlation": r.correlation.iter().map(|row| row.iter().map(|&v| nan_null(v)).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "warnings": r.warnings,
    });
    put(
        "summary.json",
        &serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?,
    )?;
    let scene = format!(
        "# {}: the fitted material (breakage fit), with an oedometric stage to run it\n\
         title = \"{} (fitted)\"\n[material]\nprops = [{}]\nnstatv = {}\n\n\
         [[stage]]\npreset = \"oedometric\"\naxial_strain = 0.2\nincrements = 200\n",
        f.title,
        f.title.replace('"', "'"),
        props
            .iter()
            .map(|v| format!("{v:e}"))
            .collect::<Vec<_>>()
            .join(", "),
        f.scene.nstatv
    );
    put("fitted.toml", &scene)?;
    for (t, model) in f.tests.iter().zip(&r.model) {
        for ((name, data), m) in t.y.iter().zip(model) {
            if name == "gsd_passing" {
                let pts = |v: &[f64]| {
                    t.gsd_sizes
                        .iter()
                        .zip(v)
                        .map(|(s, p)| (s * 1e6, *p))
                        .collect::<Vec<_>>()
                };
                let path = dir.join(format!("fit_{}_gsd.svg", t.name));
                crate::charts::log_x_chart(
                    &path,
                    &format!("{}: GSD after the test, data and fit", t.name),
                    "grain size D [um]",
                    "passing fraction [-]",
                    &[("data".into(), pts(data)), ("fit".into(), pts(m))],
                )?;
                files.push(path);
                continue;
            }
            let x_label = t.kind.columns()[0];
            let unit = |n: &str| if n.ends_with("_Pa") { 1e-6 } else { 100.0 };
            let (sx, sy) = (100.0, unit(name));
            let pts = |v: &[f64]| {
                t.x.iter()
                    .zip(v)
                    .map(|(x, y)| (sx * x, sy * y))
                    .collect::<Vec<_>>()
            };
            let path = dir.join(format!("fit_{}_{}.svg", t.name, name));
            crate::charts::line_chart(
                &path,
                &format!("{}: {name}, data and fit", t.name),
                &format!("{x_label} [%]"),
                &if name.ends_with("_Pa") {
                    format!("{} [MPa]", name.trim_end_matches("_Pa"))
                } else {
                    format!("{name} [%]")
                },
                &[("data".into(), pts(data)), ("fit".into(), pts(m))],
                false,
            )?;
            files.push(path);
        }
    }
    Ok((text, files))
}
