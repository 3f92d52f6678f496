//! Material-point scenes: the TOML schema, its validation, and the presets.
//!
//! Inside a [`Scene`] everything is in ABAQUS conventions: tension positive, components in
//! the order 11, 22, 33, 12, 13, 23, engineering shear strains, SI units. A scene written
//! in soil notation (`convention = "soil"`, compression positive) is converted when read.
//! Preset parameters are magnitudes, compression positive, in either convention.

use breakage::gsd::{Fractal, Grading, SieveTable};
use breakage::model::Params;
use serde::Deserialize;
use std::collections::BTreeMap;

/// Component names, ABAQUS order.
pub const STRAIN_NAMES: [&str; 6] = ["e11", "e22", "e33", "e12", "e13", "e23"];
/// Component names, ABAQUS order.
pub const STRESS_NAMES: [&str; 6] = ["s11", "s22", "s33", "s12", "s13", "s23"];

/// Sign convention of a scene's raw values and of the outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Convention {
    /// ABAQUS: tension positive.
    #[default]
    Abaqus,
    /// Soil mechanics: compression positive.
    Soil,
}

impl Convention {
    /// The factor from this convention to ABAQUS's (and back).
    pub fn sign(self) -> f64 {
        match self {
            Convention::Abaqus => 1.0,
            Convention::Soil => -1.0,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    title: Option<String>,
    convention: Option<Convention>,
    material: MaterialSpec,
    gsd: Option<GsdSpec>,
    initial: Option<InitialSpec>,
    control: Option<ControlSpec>,
    #[serde(rename = "stage", default)]
    stages: Vec<StageSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct MaterialSpec {
    K: Option<f64>,
    G: Option<f64>,
    Ec: Option<f64>,
    M: Option<f64>,
    omega: Option<f64>,
    theta: Option<f64>,
    props: Option<Vec<f64>>,
    nstatv: Option<usize>,
    name: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GsdSpec {
    sieve_sizes: Vec<f64>,
    passing: Vec<f64>,
    d_min: f64,
    d_max: f64,
    fractal_dimension: f64,
    solid_density: Option<f64>,
    curves_at: Option<Vec<usize>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct InitialSpec {
    stress: Option<[f64; 6]>,
    B: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ControlSpec {
    stress_tolerance: Option<f64>,
    relative_tolerance: Option<f64>,
    max_iterations: Option<usize>,
    max_cuts: Option<u32>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StageSpec {
    name: Option<String>,
    increments: Option<usize>,
    duration: Option<f64>,
    preset: Option<String>,
    strain: Option<BTreeMap<String, f64>>,
    stress: Option<BTreeMap<String, f64>>,
    axial_strain: Option<f64>,
    axial_stress: Option<f64>,
    volumetric_strain: Option<f64>,
    pressure: Option<f64>,
    cell_pressure: Option<f64>,
    shear_strain: Option<f64>,
    vertical_stress: Option<f64>,
    amplitude: Option<f64>,
    cycles: Option<usize>,
}

/// How one component is driven over a stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Control {
    /// Prescribed strain change over the stage (engineering shear).
    Strain(f64),
    /// Stress reached at the end of the stage, linearly from the stage's start (Pa).
    Stress(f64),
}

/// One stage: `increments` equal increments over `duration` seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct Stage {
    /// Name, for reports.
    pub name: String,
    /// Number of increments.
    pub increments: usize,
    /// Duration (s).
    pub duration: f64,
    /// The control of each component, ABAQUS order and signs.
    pub controls: [Control; 6],
}

/// Tolerances of the mixed-control Newton iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Absolute stress tolerance (Pa). Default 1e-3 Pa.
    pub stress: f64,
    /// Relative stress tolerance (of the largest stress component). Default 1e-10.
    pub relative: f64,
    /// Newton iterations per increment. Default 25.
    pub max_iterations: usize,
    /// Halvings of an increment after a PNEWDT request or a failed iteration. Default 12.
    pub max_cuts: u32,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances {
            stress: 1e-3,
            relative: 1e-10,
            max_iterations: 25,
            max_cuts: 12,
        }
    }
}

/// The GSD part of a scene.
#[derive(Debug, Clone, PartialEq)]
pub struct GsdSetup {
    /// Initial and ultimate GSDs.
    pub grading: Grading,
    /// Density of the solid grains (kg/m³), for surfaces. Default 2650 (quartz).
    pub solid_density: f64,
    /// Increments (counted over the whole run, 0 = initial) at which F(D) is plotted.
    pub curves_at: Option<Vec<usize>>,
}

/// A validated scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Title.
    pub title: String,
    /// Convention of the raw values and of the outputs.
    pub convention: Convention,
    /// PROPS.
    pub props: Vec<f64>,
    /// Validated breakage parameters, when PROPS are the breakage model's.
    pub params: Option<Params>,
    /// NSTATV.
    pub nstatv: usize,
    /// The material name passed as CMNAME (default "BREAKAGE").
    pub material_name: String,
    /// GSDs, when given.
    pub gsd: Option<GsdSetup>,
    /// Initial stress (ABAQUS convention).
    pub initial_stress: [f64; 6],
    /// Initial breakage.
    pub initial_b: f64,
    /// Mixed-control tolerances.
    pub tolerances: Tolerances,
    /// The stages, presets expanded.
    pub stages: Vec<Stage>,
}

fn err<T>(msg: impl Into<String>) -> Result<T, String> {
    Err(msg.into())
}

fn positive(v: f64, key: &str) -> Result<f64, String> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        err(format!("{key} = {v} must be a positive number"))
    }
}

impl Scene {
    /// Parses and validates a scene. Errors name the line (for syntax, unknown keys and
    /// types, as the TOML parser reports them) or the key.
    pub fn from_toml(text: &str) -> Result<Scene, String> {
        let file: SceneFile = toml::from_str(text).map_err(|e| e.to_string())?;
        let convention = file.convention.unwrap_or_default();
        let sign = convention.sign();
        let gsd = match &file.gsd {
            None => None,
            Some(g) => {
                let initial =
                    SieveTable::new(&g.sieve_sizes, &g.passing).map_err(|e| format!("gsd: {e}"))?;
                let ultimate = Fractal::new(g.d_min, g.d_max, g.fractal_dimension)
                    .map_err(|e| format!("gsd: {e}"))?;
                let solid_density =
                    positive(g.solid_density.unwrap_or(2650.0), "gsd.solid_density")?;
                Some(GsdSetup {
                    grading: Grading::new(initial, ultimate),
                    solid_density,
                    curves_at: g.curves_at.clone(),
                })
            }
        };
        let m = &file.material;
        let named = [m.K, m.G, m.Ec, m.M, m.omega, m.theta];
        let (props, params) = match &m.props {
            Some(p) => {
                if named.iter().any(Option::is_some) {
                    return err("material: give either props = [...] or the named properties K, G, Ec, M, omega, theta, not both");
                }
                if p.is_empty() {
                    return err("material.props is empty");
                }
                (p.clone(), Params::from_slice(p).ok())
            }
            None => {
                let names = ["K", "G", "Ec", "M", "omega"];
                let mut v = [0.0; 6];
                for (i, name) in names.iter().enumerate() {
                    v[i] = named[i].ok_or_else(|| {
                        format!("material.{name} is missing (or give material.props)")
                    })?;
                }
                v[5] = match (m.theta, &gsd) {
                    (Some(t), Some(g)) => {
                        let from_gsd = g.grading.grading_index();
                        if (t - from_gsd).abs() > 1e-3 {
                            return err(format!(
                                "material.theta = {t} contradicts the GSDs, whose grading index is {from_gsd:.6}: drop material.theta or the [gsd] table"
                            ));
                        }
                        t
                    }
                    (Some(t), None) => t,
                    (None, Some(g)) => g.grading.grading_index(),
                    (None, None) => {
                        return err("material.theta is missing: give it, or a [gsd] section from which it follows")
                    }
                };
                let p = Params::from_slice(&v).map_err(|e| format!("material.{}", e))?;
                (v.to_vec(), Some(p))
            }
        };
        let nstatv = m.nstatv.unwrap_or(9);
        if !(1..=10_000).contains(&nstatv) {
            return err(format!(
                "material.nstatv = {nstatv} must be between 1 and 10000"
            ));
        }
        let material_name = m.name.clone().unwrap_or_else(|| "BREAKAGE".into());
        if material_name.trim().is_empty() || material_name.len() > 80 || !material_name.is_ascii()
        {
            return err(format!(
                "material.name = {material_name:?} must be 1 to 80 ASCII characters"
            ));
        }
        let init = file.initial.as_ref();
        let initial_stress = init
            .and_then(|i| i.stress)
            .unwrap_or([0.0; 6])
            .map(|v| sign * v);
        if initial_stress.iter().any(|v| !v.is_finite()) {
            return err("initial.stress must be finite");
        }
        let initial_b = init.and_then(|i| i.B).unwrap_or(0.0);
        if !(0.0..1.0).contains(&initial_b) {
            return err(format!("initial.B = {initial_b} must be in [0, 1)"));
        }
        let mut tolerances = Tolerances::default();
        if let Some(c) = &file.control {
            if let Some(v) = c.stress_tolerance {
                tolerances.stress = positive(v, "control.stress_tolerance")?;
            }
            if let Some(v) = c.relative_tolerance {
                tolerances.relative = positive(v, "control.relative_tolerance")?;
            }
            if let Some(v) = c.max_iterations {
                tolerances.max_iterations = v.max(1);
            }
            if let Some(v) = c.max_cuts {
                tolerances.max_cuts = v;
            }
        }
        if file.stages.is_empty() {
            return err("the scene has no [[stage]]");
        }
        let mut stages = Vec::new();
        for (k, s) in file.stages.iter().enumerate() {
            stages.extend(expand(s, k + 1, sign)?);
        }
        Ok(Scene {
            title: file
                .title
                .clone()
                .unwrap_or_else(|| "material point".into()),
            convention,
            props,
            params,
            nstatv,
            material_name,
            gsd,
            initial_stress,
            initial_b,
            tolerances,
            stages,
        })
    }

    /// The built-in default scene: oedometric compression of quartz sand (illustrative
    /// parameters, roller-mill feed GSD) to 20 % axial strain, then unloading by 1 %.
    pub fn builtin_default() -> Scene {
        Scene::from_toml(DEFAULT_SCENE).expect("the built-in scene is valid")
    }

    /// Total number of increments.
    pub fn increments(&self) -> usize {
        self.stages.iter().map(|s| s.increments).sum()
    }
}

/// The built-in default scene (also `examples/point_oedometric.toml`).
pub const DEFAULT_SCENE: &str = include_str!("../../../examples/point_oedometric.toml");

const PRESETS: [&str; 8] = [
    "isotropic",
    "oedometric",
    "drained_triaxial",
    "undrained_triaxial",
    "simple_shear",
    "cyclic",
    "plane_strain",
    "biaxial",
];

/// `[[stage]]` tables alone, for [`Scene::with_stages`].
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StagesOnly {
    #[serde(rename = "stage", default)]
    stages: Vec<StageSpec>,
}

impl Scene {
    /// This scene's material and GSDs with the stages of `toml` (`[[stage]]` tables, in the
    /// scene's convention) instead of its own, from a stress-free, unbroken start.
    pub fn with_stages(&self, toml: &str) -> Result<Scene, String> {
        let file: StagesOnly = toml::from_str(toml).map_err(|e| e.to_string())?;
        let mut stages = Vec::new();
        for (k, s) in file.stages.iter().enumerate() {
            stages.extend(expand(s, k + 1, self.convention.sign())?);
        }
        if stages.is_empty() {
            return err("no stage");
        }
        Ok(Scene {
            initial_stress: [0.0; 6],
            initial_b: 0.0,
            stages,
            ..self.clone()
        })
    }

    /// This scene's material and GSDs with one stage instead of its own: oedometric
    /// (uniaxial-strain) compression to the axial stress `peak` (Pa, compression positive)
    /// in `increments` increments, from a stress-free, unbroken start.
    pub fn piston_die(&self, peak: f64, increments: usize) -> Result<Scene, String> {
        let spec = StageSpec {
            name: Some(format!("piston die to {:.4} MPa", peak / 1e6)),
            increments: Some(increments),
            duration: None,
            preset: Some("oedometric".into()),
            strain: None,
            stress: None,
            axial_strain: None,
            axial_stress: Some(positive(peak, "the peak axial stress")?),
            volumetric_strain: None,
            pressure: None,
            cell_pressure: None,
            shear_strain: None,
            vertical_stress: None,
            amplitude: None,
            cycles: None,
        };
        Ok(Scene {
            title: format!("{}: piston die to {:.4} MPa", self.title, peak / 1e6),
            initial_stress: [0.0; 6],
            initial_b: 0.0,
            // Preset magnitudes are compression positive in either convention.
            stages: expand(&spec, 1, 1.0)?,
            ..self.clone()
        })
    }
}

/// Expands one `[[stage]]` (raw or preset) into stages.
fn expand(s: &StageSpec, k: usize, sign: f64) -> Result<Vec<Stage>, String> {
    let at = format!("stage {k}");
    let increments = s
        .increments
        .ok_or_else(|| format!("{at}: increments is missing"))?;
    if increments == 0 || increments > 10_000_000 {
        return err(format!(
            "{at}: increments = {increments} must be between 1 and 10^7"
        ));
    }
    let duration = positive(s.duration.unwrap_or(1.0), &format!("{at}.duration"))?;
    let name = s
        .name
        .clone()
        .unwrap_or_else(|| s.preset.clone().unwrap_or_else(|| at.clone()));
    let preset_keys: [(&str, Option<f64>); 8] = [
        ("axial_strain", s.axial_strain),
        ("axial_stress", s.axial_stress),
        ("volumetric_strain", s.volumetric_strain),
        ("pressure", s.pressure),
        ("cell_pressure", s.cell_pressure),
        ("shear_strain", s.shear_strain),
        ("vertical_stress", s.vertical_stress),
        ("amplitude", s.amplitude),
    ];
    let given: Vec<&str> = preset_keys
        .iter()
        .filter(|(_, v)| v.is_some())
        .map(|(n, _)| *n)
        .collect();
    let Some(preset) = &s.preset else {
        if !given.is_empty() || s.cycles.is_some() {
            return err(format!(
                "{at}: {} belongs to a preset; give preset = one of {PRESETS:?}",
                given.first().unwrap_or(&"cycles")
            ));
        }
        return raw_stage(s, &at, name, increments, duration, sign).map(|st| vec![st]);
    };
    if s.strain.is_some() || s.stress.is_some() {
        return err(format!(
            "{at}: a preset stage takes no strain/stress tables"
        ));
    }
    let allowed: &[&str] = match preset.as_str() {
        "isotropic" => &["volumetric_strain", "pressure"],
        "oedometric" => &["axial_strain", "axial_stress"],
        "drained_triaxial" => &["axial_strain", "cell_pressure"],
        "undrained_triaxial" => &["axial_strain"],
        "simple_shear" => &["shear_strain", "vertical_stress"],
        "cyclic" => &["amplitude", "cell_pressure"],
        "plane_strain" => &["axial_strain", "cell_pressure"],
        "biaxial" => &["volumetric_strain", "pressure"],
        other => {
            return err(format!(
                "{at}: unknown preset \"{other}\"; the presets are {PRESETS:?}"
            ))
        }
    };
    if let Some(bad) = given.iter().find(|g| !allowed.contains(g)) {
        return err(format!(
            "{at}: {bad} does not apply to preset {preset} (it takes {allowed:?})"
        ));
    }
    if s.cycles.is_some() && preset != "cyclic" {
        return err(format!("{at}: cycles applies to preset cyclic only"));
    }
    let need = |key: &str, v: Option<f64>| -> Result<f64, String> {
        let v = v.ok_or_else(|| format!("{at}: preset {preset} needs {key}"))?;
        if v.is_finite() {
            Ok(v)
        } else {
            err(format!("{at}.{key} = {v} must be finite"))
        }
    };
    use Control::{Strain, Stress};
    let zero_shear = [Strain(0.0), Strain(0.0), Strain(0.0)];
    let with = |normal: [Control; 3], shear: [Control; 3]| {
        [
            normal[0], normal[1], normal[2], shear[0], shear[1], shear[2],
        ]
    };
    let one = |controls: [Control; 6]| {
        Ok(vec![Stage {
            name: name.clone(),
            increments,
            duration,
            controls,
        }])
    };
    // Preset magnitudes are compression positive: negate into ABAQUS signs.
    match preset.as_str() {
        "isotropic" => match (s.volumetric_strain, s.pressure) {
            (Some(ev), None) => one(with([Strain(-ev / 3.0); 3], zero_shear)),
            (None, Some(p)) => one(with(
                [Stress(-positive(p, &format!("{at}.pressure"))?); 3],
                zero_shear,
            )),
            _ => err(format!(
                "{at}: preset isotropic needs exactly one of volumetric_strain, pressure"
            )),
        },
        "oedometric" => {
            let axial = match (s.axial_strain, s.axial_stress) {
                (Some(e), None) => Strain(-e),
                (None, Some(sv)) => Stress(-positive(sv, &format!("{at}.axial_stress"))?),
                _ => {
                    return err(format!(
                        "{at}: preset oedometric needs exactly one of axial_strain, axial_stress"
                    ))
                }
            };
            one(with([axial, Strain(0.0), Strain(0.0)], zero_shear))
        }
        "drained_triaxial" => {
            let e = need("axial_strain", s.axial_strain)?;
            let c = -positive(
                need("cell_pressure", s.cell_pressure)?,
                &format!("{at}.cell_pressure"),
            )?;
            one(with([Strain(-e), Stress(c), Stress(c)], zero_shear))
        }
        // Plane strain (e33 = 0, the FE codes' CPE4 and the mill): compression along 11 at a
        // lateral (22) stress, and the in-plane isotropic (biaxial) compression before it.
        "plane_strain" => {
            let e = need("axial_strain", s.axial_strain)?;
            let c = -positive(
                need("cell_pressure", s.cell_pressure)?,
                &format!("{at}.cell_pressure"),
            )?;
            one(with([Strain(-e), Stress(c), Strain(0.0)], zero_shear))
        }
        "biaxial" => match (s.volumetric_strain, s.pressure) {
            (Some(ev), None) => one(with(
                [Strain(-ev / 2.0), Strain(-ev / 2.0), Strain(0.0)],
                zero_shear,
            )),
            (None, Some(p)) => {
                let p = -positive(p, &format!("{at}.pressure"))?;
                one(with([Stress(p), Stress(p), Strain(0.0)], zero_shear))
            }
            _ => err(format!(
                "{at}: preset biaxial needs exactly one of volumetric_strain, pressure"
            )),
        },
        "undrained_triaxial" => {
            let e = need("axial_strain", s.axial_strain)?;
            // Constant volume: the lateral strains take half the axial strain back each.
            one(with(
                [Strain(-e), Strain(e / 2.0), Strain(e / 2.0)],
                zero_shear,
            ))
        }
        "simple_shear" => {
            let g = need("shear_strain", s.shear_strain)?;
            let vertical = match s.vertical_stress {
                Some(v) => Stress(-positive(v, &format!("{at}.vertical_stress"))?),
                None => Strain(0.0),
            };
            one([
                Strain(0.0),
                vertical,
                Strain(0.0),
                Strain(g),
                Strain(0.0),
                Strain(0.0),
            ])
        }
        "cyclic" => {
            let a = need("amplitude", s.amplitude)?;
            let c = -positive(
                need("cell_pressure", s.cell_pressure)?,
                &format!("{at}.cell_pressure"),
            )?;
            let cycles = s
                .cycles
                .ok_or_else(|| format!("{at}: preset cyclic needs cycles"))?;
            if cycles == 0 || cycles > 10_000 {
                return err(format!(
                    "{at}: cycles = {cycles} must be between 1 and 10000"
                ));
            }
            let mut out = Vec::new();
            for n in 1..=cycles {
                for (half, e) in [("load", -a), ("unload", a)] {
                    out.push(Stage {
                        name: format!("{name} {n} {half}"),
                        increments,
                        duration,
                        controls: with([Strain(e), Stress(c), Stress(c)], zero_shear),
                    });
                }
            }
            Ok(out)
        }
        _ => unreachable!("checked above"),
    }
}

fn raw_stage(
    s: &StageSpec,
    at: &str,
    name: String,
    increments: usize,
    duration: f64,
    sign: f64,
) -> Result<Stage, String> {
    let mut controls: [Option<Control>; 6] = [None; 6];
    for (table, names, is_strain) in [
        (&s.strain, &STRAIN_NAMES, true),
        (&s.stress, &STRESS_NAMES, false),
    ] {
        let Some(table) = table else { continue };
        for (key, &v) in table {
            let which = if is_strain { "strain" } else { "stress" };
            let i = names.iter().position(|n| n == key).ok_or_else(|| {
                format!("{at}.{which}: unknown component \"{key}\" (use {names:?})")
            })?;
            if !v.is_finite() {
                return err(format!("{at}.{which}.{key} = {v} must be finite"));
            }
            if controls[i].is_some() {
                return err(format!(
                    "{at}: component {} is given as both strain ({}) and stress ({}): control each component once",
                    i + 1, STRAIN_NAMES[i], STRESS_NAMES[i]
                ));
            }
            controls[i] = Some(if is_strain {
                Control::Strain(sign * v)
            } else {
                Control::Stress(sign * v)
            });
        }
    }
    let mut out = [Control::Strain(0.0); 6];
    for i in 0..6 {
        out[i] = controls[i].ok_or_else(|| {
            format!(
                "{at}: component {} is not controlled: give strain.{} or stress.{}",
                i + 1,
                STRAIN_NAMES[i],
                STRESS_NAMES[i]
            )
        })?;
    }
    Ok(Stage {
        name,
        increments,
        duration,
        controls: out,
    })
}
