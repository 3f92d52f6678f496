//! The roller-mill scene: every value a TOML setting, with the defaults of the laboratory
//! mill of docs/mill.md (SI).

use breakage::gsd::{Fractal, Grading, SieveTable};
use breakage::model::Params;
use explicit_fe::{Formulation, SolverKeys, SolverParams};
use serde::{Deserialize, Serialize};

/// The built-in default scene (also `examples/mill_default.toml`).
pub const DEFAULT_SCENE: &str = include_str!("../../../examples/mill_default.toml");
/// The built-in scene of the speed sweep (also `examples/mill_speed.toml`).
pub const SPEED_SCENE: &str = include_str!("../../../examples/mill_speed.toml");

/// The rollers.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct MillSpec {
    /// Roller radius R (m).
    pub radius: f64,
    /// Gap s between the two rollers (m).
    pub gap: f64,
    /// Peripheral speed U (m/s).
    pub speed: f64,
    /// Duration of the linear speed ramp (s).
    pub ramp: f64,
    /// Coulomb friction coefficient between sand and roller (-).
    pub friction: f64,
    /// The discretisation: `"lagrangian"`, a column of feed whose mesh travels with the
    /// sand (rows born again on top), or `"window"`, a mesh fixed in the mill's own frame
    /// through which the sand flows (an ALE window with Eulerian inflow and outflow edges,
    /// `[window]`).
    pub frame: Frame,
}

/// The mesh's frame ([`MillSpec::frame`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Frame {
    /// The mesh travels with the sand.
    Lagrangian,
    /// The mesh stands in the mill's frame; the sand flows through it.
    Window,
}

impl Default for MillSpec {
    fn default() -> Self {
        MillSpec {
            radius: 0.1,
            gap: 1.0e-3,
            speed: 0.25,
            ramp: 2.0e-3,
            friction: 0.3,
            frame: Frame::Lagrangian,
        }
    }
}

/// The ALE window (`mill.frame = "window"`): a mapped mesh of the channel between the
/// symmetry line and the hopper wall or roller, from an inflow edge above the nip to an
/// outflow edge below the gap line, fixed in space; the sand enters at the top as fresh
/// feed under the feed pressure and leaves at the bottom traction free.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct WindowSpec {
    /// Height of the inflow edge above where the hopper wall meets the roller (m): the edge
    /// must stand above the wall's foot, or the roller's drag on the upper wedge is lost.
    pub top: f64,
    /// Depth of the outflow edge below the gap line (m).
    pub bottom: f64,
    /// Element rows from the outflow to the inflow edge.
    pub rows: usize,
    /// Elements across the channel.
    pub across: usize,
    /// The top row's height over the rows' at and below the gap line (-, >= 1): above 1 the
    /// rows grow geometrically above the gap line; 1 (the default) gives rows of one height,
    /// which resolve the upper wedge, where the roller's drag makes the moment.
    pub row_grading: f64,
    /// The column at the symmetry line over the one at the roller, in width (-, >= 1):
    /// the columns narrow geometrically towards the roller.
    pub column_grading: f64,
    /// Steps between two remaps (the nodes back to their places, the state carried over).
    pub remap_interval: u64,
}

impl Default for WindowSpec {
    fn default() -> Self {
        WindowSpec {
            top: 2.0e-3,
            bottom: 3.0e-3,
            rows: 80,
            across: 9,
            row_grading: 1.0,
            column_grading: 1.0,
            remap_interval: 50,
        }
    }
}

/// The feed column above the nip.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct FeedSpec {
    /// Half-width w0 of the column, at the hopper wall (m).
    pub half_width: f64,
    /// Height of the column above where the hopper wall meets the roller (m).
    pub height: f64,
    /// Bulk density of the feed (kg/m³).
    pub density: f64,
    /// Feed pressure on its top (Pa).
    pub pressure: f64,
    /// Duration of the pressure ramp (s).
    pub pressure_ramp: f64,
    /// Gravity (m/s², acting downwards on the physical mass).
    pub gravity: f64,
    /// Height of the feed's lower end above the gap line (m), default 1 mm: the wedge
    /// between the rollers is filled down to here (choke feed: the material touches the
    /// rollers from the start), the column top staying `height` above where the hopper wall
    /// meets the roller. At or above that height (say 1.0): the finite column of the first version,
    /// whose bottom is where the wall meets the roller.
    pub bottom: Option<f64>,
    /// Continuous feed: once the lowest rows of the column have passed the nip and frozen,
    /// they are born again on its top as fresh feed (same density, stress free), so that the
    /// mill runs choke fed to steady state. `false`: one finite column.
    pub inflow: bool,
}

impl Default for FeedSpec {
    fn default() -> Self {
        FeedSpec {
            half_width: 1.5e-3,
            height: 6.0e-3,
            density: 1590.0,
            pressure: 5.0e4,
            pressure_ramp: 1.0e-3,
            gravity: 9.81,
            bottom: Some(1.0e-3),
            inflow: true,
        }
    }
}

/// The material: the breakage material's named properties (PROPS 1–5; theta follows from
/// the GSDs), or any VUMAT's own `props` and `nstatev`. K and G are also the elastic moduli
/// the stable time step and the contact penalty start from, for any material.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
#[allow(non_snake_case)]
pub struct MaterialSpec {
    /// The material name passed to the VUMAT as cmname (default "SAND").
    pub name: String,
    /// PROPS as the VUMAT gets them, for a VUMAT other than the breakage material (`--vumat`);
    /// when given, Ec, M, omega, theta and accuracy are not used.
    pub props: Option<Vec<f64>>,
    /// NSTATEV (default 9, the breakage material's).
    pub nstatev: usize,
    /// Bulk modulus (Pa).
    pub K: f64,
    /// Shear modulus (Pa).
    pub G: f64,
    /// Critical breakage energy (J/m³).
    pub Ec: f64,
    /// Critical state stress ratio (-).
    pub M: f64,
    /// Coupling angle (degrees).
    pub omega: f64,
    /// Grading index; when given it must agree with the GSDs.
    pub theta: Option<f64>,
    /// Accuracy / scheme switch PROPS(7) (see docs/model.md); absent by default.
    pub accuracy: Option<f64>,
    /// Interaction radius R of non-local breakage (m), PROPS(8): 0 (the default) is the
    /// local material. The solver then averages the material's EB (STATEV 10) over R into
    /// field variable 1, and NSTATEV is at least 10.
    pub nonlocal_radius: f64,
    /// Over-non-local factor m, PROPS(9): 1 <= m <= 2 (default 1, plain averaging).
    pub nonlocal_m: f64,
    /// Steps between two non-local averagings (default 1, every step: the band test's width
    /// moves 2.5 % at 2 steps; element by element, every step costs 18 % of the default
    /// scene's wall time at R = d50, every 3rd step 7 %; docs/nonlocal.md).
    pub nonlocal_interval: u64,
    /// Average element by element (each element at its centroid, with its points' mean)
    /// rather than point by point (default true: on the first 10 ms of the default scene at
    /// R = d50 the figures agree within 0.07 % and the averaging's share of the wall time
    /// falls from 66 % to 15 %; docs/nonlocal.md).
    pub nonlocal_per_element: bool,
}

impl Default for MaterialSpec {
    fn default() -> Self {
        MaterialSpec {
            name: "SAND".into(),
            props: None,
            nstatev: 9,
            K: 3.0e8,
            G: 2.0e8,
            Ec: 3.0e5,
            M: 1.3,
            omega: 70.0,
            theta: None,
            accuracy: None,
            nonlocal_radius: 0.0,
            nonlocal_m: 1.0,
            nonlocal_interval: 1,
            nonlocal_per_element: true,
        }
    }
}

impl MaterialSpec {
    /// Whether the material is non-local (`nonlocal_radius > 0`).
    pub fn is_nonlocal(&self) -> bool {
        self.nonlocal_radius > 0.0
    }

    /// NSTATEV as the VUMAT gets it: `nstatev`, raised to 10 for a non-local material
    /// (which writes its EB to STATEV 10).
    pub fn nstatev(&self) -> usize {
        if self.is_nonlocal() {
            self.nstatev.max(breakage::abaqus::layout::NSTATV_NONLOCAL)
        } else {
            self.nstatev
        }
    }
}

/// Initial and ultimate GSDs.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct GsdSpec {
    /// Sieve sizes of the feed (m).
    pub sieve_sizes: Vec<f64>,
    /// Fractions passing them.
    pub passing: Vec<f64>,
    /// Smallest size of the ultimate GSD (m).
    pub d_min: f64,
    /// Largest size of the ultimate GSD (m).
    pub d_max: f64,
    /// Fractal dimension of the ultimate GSD.
    pub fractal_dimension: f64,
    /// Density of the solid grains (kg/m³), for specific surfaces.
    pub solid_density: f64,
}

impl Default for GsdSpec {
    fn default() -> Self {
        GsdSpec {
            sieve_sizes: vec![0.6e-3, 1.18e-3],
            passing: vec![0.0, 1.0],
            d_min: 1.0e-6,
            d_max: 1.18e-3,
            fractal_dimension: 3.0,
            solid_density: 2650.0,
        }
    }
}

/// The mesh of the feed column.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeshSpec {
    /// Elements across the half-width.
    pub across: usize,
    /// Elements per `along_length` of column height: the rows over the whole column, from
    /// `feed.bottom` to its top, are as many as make rows of this height.
    pub along: usize,
    /// The column length `along` counts elements over (m): 6 mm, the height of the first version's
    /// finite column, so that `along` keeps its meaning there (elements along the column)
    /// and means elements per the same length of feed in a longer one.
    pub along_length: f64,
}

impl Default for MeshSpec {
    fn default() -> Self {
        MeshSpec {
            across: 9,
            along: 72,
            along_length: 6.0e-3,
        }
    }
}

/// Mass scaling.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct MassScalingSpec {
    /// Fixed factor on the density (-); 1 turns it off.
    pub factor: f64,
    /// If positive, elements are further scaled so that their stable step is at least this
    /// (s).
    pub target_dt: f64,
    /// If positive, variable mass scaling (s): during the run, every element whose stable
    /// step falls below it gets the mass that brings it back above it (ABAQUS/Explicit's
    /// variable mass scaling, type below min, every increment). In the mill these are the
    /// elements compacted in the nip and the flake.
    pub variable_dt: f64,
}

impl Default for MassScalingSpec {
    fn default() -> Self {
        MassScalingSpec {
            factor: 250.0,
            target_dt: 0.0,
            variable_dt: 0.0,
        }
    }
}

/// How long to run and what to write.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunSpec {
    /// Longest simulated time (s); the run ends earlier once every element is frozen.
    pub end_time: f64,
    /// Material this far below the gap line (m) and out of contact is frozen.
    pub freeze_depth: f64,
    /// Interval of the CSV time series (s).
    pub output_interval: f64,
    /// Times of the field pictures, as fractions of the run (0..1].
    pub snapshots: Vec<f64>,
    /// Stop once this fraction of the feed mass has passed the gap line (0..1]; 1 runs
    /// until everything is through and frozen.
    pub stop_fraction: f64,
    /// Passed mass of one window of the steady-state search (kg per m of roller, half
    /// model): steady state is two consecutive windows that agree.
    pub steady_window: f64,
    /// Largest relative difference of the two windows' moment, separating force,
    /// throughput and specific energy at steady state (-).
    pub steady_tolerance: f64,
    /// Largest difference of the two windows' product B at steady state (-).
    pub steady_b_tolerance: f64,
    /// Passed mass the steady-state figures are taken over, from the start of the first
    /// two windows that agree (kg/m, at least two windows); a continuous-feed run stops
    /// once that much has passed.
    pub steady_mass: f64,
    /// With a continuous feed, no steady stretch starts before this many times the mass the
    /// start-up column (or the ALE window) held has passed (-, at least 1): the separating
    /// force and the flake keep settling for half a column after the start-up's material is
    /// through.
    pub steady_after: f64,
    /// Start the window from another window run's steady state instead of rest: that run's
    /// output directory, which holds its `end_state.bin` (a coarser mesh of the same scene,
    /// or the neighbouring value of a sweep; empty: from rest). `breakage mill
    /// --start-from DIR` sets it.
    pub start_from: String,
    /// Started from another run's state, no steady stretch starts before this many times
    /// the mass the window holds at the feed density has passed (-, in [0, 100]; replaces
    /// `steady_after`).
    pub start_after: f64,
    /// Write the field history for ParaView (`vtk/mill.pvd` and its `.vtu`/`.vtp` files).
    pub vtk: bool,
    /// Interval of the ParaView frames (s); 0 takes a hundredth of `end_time`.
    pub vtk_interval: f64,
    /// Simulated time between two checkpoints (s; 0: by the wall clock only). `breakage
    /// mill` writes them into its output directory (`checkpoint.bin`), and `--restart DIR`
    /// continues from the last one.
    pub checkpoint_interval: f64,
    /// Wall time between two checkpoints (s; 0: by simulated time only).
    pub checkpoint_wall: f64,
    /// A bands file (`breakage budget --bands`; empty: none): the run's report and
    /// summary.json then give each steady figure's error budget, and it writes budget.md.
    pub bands: String,
    /// A sensitivity study run with `--fit` (its directory; empty: none): the budget's
    /// calibration bands.
    pub calibration: String,
}

impl Default for RunSpec {
    fn default() -> Self {
        RunSpec {
            end_time: 0.3,
            freeze_depth: 3.0e-3,
            output_interval: 2.0e-4,
            snapshots: vec![0.15, 0.4, 0.7, 1.0],
            stop_fraction: 1.0,
            steady_window: 2.0e-3,
            steady_tolerance: 0.05,
            steady_b_tolerance: 0.01,
            steady_mass: 6.0e-3,
            steady_after: 1.5,
            start_from: String::new(),
            start_after: 0.5,
            vtk: false,
            vtk_interval: 0.0,
            checkpoint_interval: 0.0,
            checkpoint_wall: 300.0,
            bands: String::new(),
            calibration: String::new(),
        }
    }
}

/// Elements per VUMAT call in the mill: 32 fully integrated elements are 128 material
/// points, about ABAQUS/Explicit's 136. Against 64, the two threads of the element pass
/// wait less for each other at its end (the team's spin 2.6 % of the samples instead of
/// 3.6 % on the default scene); the output is the same bit for bit.
pub const MILL_BLOCK: usize = 32;

/// The mill's solver settings where a scene leaves them out: the solver's own defaults but
/// for the element, the plain fully integrated one (`"full-plain"`: no hourglass control and
/// no coefficient; see docs/convergence.md for why), and the block
/// ([`MILL_BLOCK`]).
pub fn mill_solver_default() -> SolverParams {
    SolverParams {
        element: Formulation::FullPlain,
        block: MILL_BLOCK,
        ..SolverParams::default()
    }
}

/// Sets `key` to `value` (TOML, or a bare word as a string) in a scene's table. A key the
/// scene has not is inserted, and the scene's deserialisation refuses it.
fn set_in(table: &mut toml::Table, key: &str, value: &str) -> Result<(), String> {
    // A bare word (`--set solver.element=full`) is a string, as if quoted.
    let bare = !value.is_empty()
        && value
            .chars()
            .all(|ch| ch.is_ascii_alphabetic() || ch == '-' || ch == '_')
        && !matches!(value, "true" | "false" | "inf" | "nan");
    let parsed: toml::Value = if bare {
        toml::Value::String(value.to_string())
    } else {
        toml::from_str::<toml::Table>(&format!("v = {value}"))
            .map_err(|e| format!("--set {key}={value}: {e}"))?
            .remove("v")
            .ok_or("empty value")?
    };
    let parts: Vec<&str> = key.split('.').collect();
    let (last, path) = parts.split_last().ok_or("empty key")?;
    let mut t = table;
    for p in path {
        t = t
            .get_mut(*p)
            .and_then(|v| v.as_table_mut())
            .ok_or_else(|| format!("unknown scene section '{p}' in '{key}'"))?;
    }
    // Optional keys that are unset are absent from the table: a new key is inserted
    // and the deserialisation below rejects it if the scene has no such key.
    let value = match (t.get(*last), parsed) {
        (Some(toml::Value::Float(_)) | None, toml::Value::Integer(i)) => {
            toml::Value::Float(i as f64)
        }
        (_, v) => v,
    };
    t.insert(last.to_string(), value);
    Ok(())
}

/// A `[solver]` table as a scene gives it, laid over the mill's defaults: the keys it
/// leaves out are [`mill_solver_default`]'s, not the generic solver's (whose element is the
/// one-point one and whose block is 64). A misspelt or mistyped key is refused as the solver
/// names it, at its line.
fn solver_over_mill_defaults<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<SolverParams, D::Error> {
    Ok(SolverKeys::deserialize(d)?.over(mill_solver_default()))
}

/// A mill scene.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct MillScene {
    /// Title.
    pub title: String,
    /// Rollers.
    pub mill: MillSpec,
    /// Feed.
    pub feed: FeedSpec,
    /// Material.
    pub material: MaterialSpec,
    /// GSDs.
    pub gsd: GsdSpec,
    /// Mesh.
    pub mesh: MeshSpec,
    /// The ALE window (`mill.frame = "window"`).
    pub window: WindowSpec,
    /// Mass scaling.
    pub mass_scaling: MassScalingSpec,
    /// Solver: the keys a scene gives over the mill's defaults ([`mill_solver_default`]),
    /// whether it gives a `[solver]` table or not.
    #[serde(deserialize_with = "solver_over_mill_defaults")]
    pub solver: SolverParams,
    /// Run.
    pub run: RunSpec,
}

impl Default for MillScene {
    fn default() -> Self {
        MillScene {
            title: String::new(),
            mill: MillSpec::default(),
            feed: FeedSpec::default(),
            material: MaterialSpec::default(),
            gsd: GsdSpec::default(),
            mesh: MeshSpec::default(),
            window: WindowSpec::default(),
            mass_scaling: MassScalingSpec::default(),
            solver: mill_solver_default(),
            run: RunSpec::default(),
        }
    }
}

fn check(ok: bool, msg: impl FnOnce() -> String) -> Result<(), String> {
    if ok {
        Ok(())
    } else {
        Err(msg())
    }
}

fn positive(v: f64, key: &str, unit: &str) -> Result<(), String> {
    check(v.is_finite() && v > 0.0, || {
        format!("{key} = {v} must be a positive number ({unit})")
    })
}

impl MillScene {
    /// The built-in default scene.
    pub fn builtin_default() -> MillScene {
        MillScene::from_toml(DEFAULT_SCENE).expect("the built-in scene is valid")
    }

    /// Parses and validates a scene; errors name the line (syntax, unknown keys, types) or
    /// the key. Keys a scene leaves out take the mill's defaults ([`MillScene::default`],
    /// the solver's [`mill_solver_default`]).
    pub fn from_toml(text: &str) -> Result<MillScene, String> {
        let s: MillScene = toml::from_str(text).map_err(|e| e.to_string())?;
        s.validate()?;
        Ok(s)
    }

    /// The value at a dotted key (`mill.gap`, `solver.element`), as `set` names keys: an
    /// error for a key the scene does not have (or an optional one left unset).
    pub fn value(&self, key: &str) -> Result<toml::Value, String> {
        let table = toml::Table::try_from(self).map_err(|e| e.to_string())?;
        let parts: Vec<&str> = key.split('.').collect();
        let (last, path) = parts.split_last().ok_or("empty key")?;
        let mut t = &table;
        for p in path {
            t = t
                .get(*p)
                .and_then(|v| v.as_table())
                .ok_or_else(|| format!("unknown scene section '{p}' in '{key}'"))?;
        }
        t.get(*last).cloned().ok_or_else(|| {
            format!("the scene has no value at '{key}' (unknown, or an optional key left unset)")
        })
    }

    /// The number at a dotted key: as [`MillScene::value`], and an error for a value that
    /// is not a number.
    pub fn get(&self, key: &str) -> Result<f64, String> {
        match self.value(key)? {
            toml::Value::Float(v) => Ok(v),
            toml::Value::Integer(i) => Ok(i as f64),
            v => Err(format!("scene key '{key}' = {v} is not a number")),
        }
    }

    /// Sets one value by its dotted key (`mill.gap = 0.8e-3`), as sweeps do.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), String> {
        self.set_all(&[(key, value)])
    }

    /// Sets values by their dotted keys, as `--set` does: all of them in one table, read
    /// and validated once, so that keys which only make sense together (`mill.frame` and
    /// the window's) may be given in any order. On an error the scene is left as it was.
    pub fn set_all(&mut self, pairs: &[(&str, &str)]) -> Result<(), String> {
        let mut table = toml::Table::try_from(&*self).map_err(|e| e.to_string())?;
        for &(key, value) in pairs {
            set_in(&mut table, key, value)?;
        }
        let keys = pairs.iter().map(|p| p.0).collect::<Vec<_>>().join(", ");
        let s: MillScene = toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| {
                if e.to_string().contains("unknown field") {
                    format!("unknown scene key in '{keys}': {e}")
                } else {
                    format!("--set {keys}: {e}")
                }
            })?;
        s.validate()?;
        *self = s;
        Ok(())
    }
    /// The GSDs.
    pub fn grading(&self) -> Result<Grading, String> {
        let g = &self.gsd;
        let initial =
            SieveTable::new(&g.sieve_sizes, &g.passing).map_err(|e| format!("gsd: {e}"))?;
        let ultimate =
            Fractal::new(g.d_min, g.d_max, g.fractal_dimension).map_err(|e| format!("gsd: {e}"))?;
        Ok(Grading::new(initial, ultimate))
    }

    /// PROPS of the VUMAT: `material.props` when given, else the breakage material's.
    pub fn props(&self) -> Result<Vec<f64>, String> {
        let m = &self.material;
        if let Some(p) = &m.props {
            return Ok(p.clone());
        }
        let from_gsd = self.grading()?.grading_index();
        let theta = match m.theta {
            Some(t) if (t - from_gsd).abs() > 1e-3 => {
                return Err(format!(
                    "material.theta = {t} contradicts the GSDs, whose grading index is {from_gsd:.6}: drop material.theta or change [gsd]"
                ))
            }
            Some(t) => t,
            None => from_gsd,
        };
        let mut v = vec![m.K, m.G, m.Ec, m.M, m.omega, theta];
        Params::from_slice(&v).map_err(|e| format!("material.{e}"))?;
        if let Some(a) = m.accuracy {
            v.push(a);
        }
        if m.is_nonlocal() {
            // PROPS(7) (absent: 0, the default), R, m, the field variable 1.
            v.resize(6, 0.0);
            v.push(m.accuracy.unwrap_or(0.0));
            v.extend([m.nonlocal_radius, m.nonlocal_m, 1.0]);
        }
        Ok(v)
    }

    /// Half-width of the channel at height `y`: the hopper wall or the roller (m).
    pub fn channel_half_width(&self, y: f64) -> f64 {
        let r = self.mill.radius;
        let roller = if y.abs() < r {
            0.5 * self.mill.gap + r - (r * r - y * y).sqrt()
        } else {
            f64::INFINITY
        };
        roller.min(self.feed.half_width)
    }

    /// Height of the feed's lower end (m).
    pub fn feed_bottom(&self) -> f64 {
        let wall = self.wall_bottom();
        self.feed.bottom.map_or(wall, |b| b.min(wall))
    }

    /// The peripheral speed over the mass-scaled dilatational wave speed of the material's
    /// first moduli, `U / sqrt((K + 4G/3) / (f rho))` (-), as the scene sets it (a
    /// `mass_scaling.target_dt` may scale more).
    pub fn speed_over_wave_speed(&self) -> f64 {
        let m = &self.material;
        let rho = self.feed.density * self.mass_scaling.factor;
        self.mill.speed / ((m.K + 4.0 / 3.0 * m.G) / rho).sqrt()
    }

    /// What the scene makes doubtful before it runs: a mass-scaling factor that makes the
    /// roller speed more than 1 % of the scaled wave speed (then the kinetic energy is no
    /// longer small: on the default scene, factor 1000 at U/c = 1.3e-2 lowered the steady
    /// moment by 5 % and the separating force by 13 % against factor 30).
    pub fn pre_run_warnings(&self) -> Vec<String> {
        let r = self.speed_over_wave_speed();
        let mut w = Vec::new();
        if self.mass_scaling.factor > 1.0 && r > 1e-2 {
            w.push(format!(
                "mass_scaling.factor = {} makes the roller speed {:.2} % of the scaled wave speed (U/c = {:.2e} > 1e-2): the kinetic energy will not be small and the flow not quasi-static; lower the factor (the default scene's 250 gives U/c = 6.6e-3)",
                self.mass_scaling.factor,
                100.0 * r,
                r
            ));
        }
        w
    }

    /// Rows of elements: `mesh.along` per `mesh.along_length`, rounded, over the whole
    /// column from `feed_bottom` to its top.
    pub fn rows(&self) -> usize {
        ((self.mesh.along as f64 * self.column_height() / self.mesh.along_length).round() as usize)
            .max(1)
    }

    /// Height of the whole column at the start, from `feed_bottom` to its top (m).
    pub fn column_height(&self) -> f64 {
        self.wall_bottom() + self.feed.height - self.feed_bottom()
    }

    /// Whether the run starts from another run's state (`run.start_from`) rather than from
    /// rest: then the roller turns at its speed and the feed pressure is on from the start,
    /// and the steady stretch may start after `run.start_after`.
    pub fn starts_from_state(&self) -> bool {
        !self.run.start_from.is_empty()
    }

    /// The rigid roller of the half model: centred at (s/2 + R, 0), with the scene's speed,
    /// ramp and friction; no ramp where the run starts from another's steady state (a
    /// roller at rest for the ramp would let go of the nip: on the 6 x 54 window the moment
    /// then fell to nothing for 2 ms and took some 20 ms to come back).
    pub fn roller(&self) -> explicit_fe::Roller {
        let m = &self.mill;
        explicit_fe::Roller {
            center: [0.5 * m.gap + m.radius, 0.0],
            radius: m.radius,
            speed: m.speed,
            ramp: if self.starts_from_state() {
                0.0
            } else {
                m.ramp
            },
            friction: m.friction,
        }
    }

    /// The hopper wall of the half model: x = w0 from where it meets the roller up.
    pub fn wall(&self) -> explicit_fe::Wall {
        explicit_fe::Wall {
            x: self.feed.half_width,
            y_min: self.wall_bottom(),
        }
    }

    /// Height where the hopper wall x = w0 meets the roller (m).
    pub fn wall_bottom(&self) -> f64 {
        let (r, w0, s) = (self.mill.radius, self.feed.half_width, self.mill.gap);
        let d = r - (w0 - 0.5 * s);
        (r * r - d * d).max(0.0).sqrt()
    }

    /// Every value in range, section by section: the first error found, naming its key.
    fn validate(&self) -> Result<(), String> {
        self.check_rollers_and_feed()?;
        self.check_material()?;
        self.check_mesh()?;
        self.check_run()?;
        Ok(())
    }

    /// The rollers and the feed: sizes, speeds, friction, pressures, and a feed the rollers touch.
    fn check_rollers_and_feed(&self) -> Result<(), String> {
        let (m, f) = (&self.mill, &self.feed);
        positive(m.radius, "mill.radius", "m")?;
        positive(m.gap, "mill.gap", "m")?;
        check(m.speed.is_finite() && m.speed >= 0.0, || {
            format!("mill.speed = {} must be >= 0 (m/s)", m.speed)
        })?;
        check(m.ramp.is_finite() && m.ramp >= 0.0, || {
            format!("mill.ramp = {} must be >= 0 (s)", m.ramp)
        })?;
        check(m.friction.is_finite() && m.friction >= 0.0, || {
            format!("mill.friction = {} must be >= 0", m.friction)
        })?;
        positive(f.half_width, "feed.half_width", "m")?;
        positive(f.height, "feed.height", "m")?;
        positive(f.density, "feed.density", "kg/m3")?;
        check(f.pressure.is_finite() && f.pressure >= 0.0, || {
            format!("feed.pressure = {} must be >= 0 (Pa)", f.pressure)
        })?;
        check(
            f.pressure_ramp.is_finite() && f.pressure_ramp >= 0.0,
            || format!("feed.pressure_ramp = {} must be >= 0 (s)", f.pressure_ramp),
        )?;
        check(f.bottom.is_none_or(|b| b.is_finite() && b >= 0.0), || {
            format!(
                "feed.bottom = {:?} must be >= 0 (m above the gap line)",
                f.bottom.unwrap_or_default()
            )
        })?;
        check(f.gravity.is_finite(), || {
            "feed.gravity must be finite".into()
        })?;
        check(f.half_width > 0.5 * m.gap, || {
            format!(
                "feed.half_width = {} m must exceed half the gap ({} m), or the rollers do not touch the feed",
                f.half_width,
                0.5 * m.gap
            )
        })?;
        check(f.half_width - 0.5 * m.gap < 0.5 * m.radius, || {
            "feed.half_width - mill.gap/2 must be below half the roller radius".into()
        })?;
        Ok(())
    }

    /// The material: its PROPS (the breakage material's from its keys and the GSDs, or given), state, non-local averaging and name.
    fn check_material(&self) -> Result<(), String> {
        self.props()?;
        let mat = &self.material;
        positive(mat.K, "material.K", "Pa")?;
        positive(mat.G, "material.G", "Pa")?;
        check(
            mat.props
                .as_ref()
                .is_none_or(|p| !p.is_empty() && p.iter().all(|v| v.is_finite())),
            || "material.props must be a non-empty list of finite numbers".into(),
        )?;
        check((1..=10_000).contains(&mat.nstatev), || {
            format!("material.nstatev = {} must be in 1..=10000", mat.nstatev)
        })?;
        check(
            mat.nonlocal_radius.is_finite() && mat.nonlocal_radius >= 0.0,
            || {
                format!(
                    "material.nonlocal_radius = {} m must be 0 (local) or positive",
                    mat.nonlocal_radius
                )
            },
        )?;
        check((1.0..=2.0).contains(&mat.nonlocal_m), || {
            format!("material.nonlocal_m = {} must be in [1, 2]", mat.nonlocal_m)
        })?;
        check(mat.nonlocal_interval >= 1, || {
            "material.nonlocal_interval must be at least 1 step".into()
        })?;
        check(!mat.is_nonlocal() || mat.props.is_none(), || {
            "material.nonlocal_radius is the breakage material's: another VUMAT's props are \
             given as they are (material.props)"
                .into()
        })?;
        check(
            !mat.name.trim().is_empty() && mat.name.len() <= 80 && mat.name.is_ascii(),
            || {
                format!(
                    "material.name = {:?} must be 1 to 80 ASCII characters",
                    mat.name
                )
            },
        )?;
        Ok(())
    }

    /// The column's mesh and the window.
    fn check_mesh(&self) -> Result<(), String> {
        check(
            (1..=400).contains(&self.mesh.across) && (1..=4000).contains(&self.mesh.along),
            || {
                format!(
                    "mesh.across = {} and mesh.along = {} must be in 1..=400 and 1..=4000",
                    self.mesh.across, self.mesh.along
                )
            },
        )?;
        positive(self.mesh.along_length, "mesh.along_length", "m")?;
        let w = &self.window;
        positive(
            w.top,
            "window.top",
            "m above where the hopper wall meets the roller",
        )?;
        positive(w.bottom, "window.bottom", "m below the gap line")?;
        check(w.top < self.feed.height, || {
            format!(
                "window.top = {} m above the hopper wall's foot must lie below the feed's top (feed.height = {} m)",
                w.top, self.feed.height
            )
        })?;
        check(w.bottom < 0.5 * self.mill.radius, || {
            format!(
                "window.bottom = {} m must be below half the roller radius",
                w.bottom
            )
        })?;
        check(
            (2..=20_000).contains(&w.rows) && (1..=400).contains(&w.across),
            || {
                format!(
                    "window.rows = {} and window.across = {} must be in 2..=20000 and 1..=400",
                    w.rows, w.across
                )
            },
        )?;
        check(
            w.row_grading.is_finite()
                && w.row_grading >= 1.0
                && w.column_grading.is_finite()
                && w.column_grading >= 1.0,
            || {
                format!(
                    "window.row_grading = {} and window.column_grading = {} must be >= 1",
                    w.row_grading, w.column_grading
                )
            },
        )?;
        check(w.remap_interval >= 1, || {
            "window.remap_interval must be at least 1 step".into()
        })?;
        check(self.rows() <= 20_000, || {
            format!(
                "mesh.along = {} per mesh.along_length = {} m makes {} rows over the {:.4} m column: at most 20000",
                self.mesh.along,
                self.mesh.along_length,
                self.rows(),
                self.column_height()
            )
        })?;
        Ok(())
    }

    /// The mass scaling, the solver's settings and the run's: times, the steady-state search, a start from another run, pictures, checkpoints and frames.
    fn check_run(&self) -> Result<(), String> {
        positive(self.mass_scaling.factor, "mass_scaling.factor", "-")?;
        check(
            self.mass_scaling.target_dt.is_finite() && self.mass_scaling.target_dt >= 0.0,
            || "mass_scaling.target_dt must be >= 0 (s)".into(),
        )?;
        check(
            self.mass_scaling.variable_dt.is_finite() && self.mass_scaling.variable_dt >= 0.0,
            || "mass_scaling.variable_dt must be >= 0 (s)".into(),
        )?;
        self.solver.check("solver.")?;
        let r = &self.run;
        positive(r.end_time, "run.end_time", "s")?;
        positive(r.freeze_depth, "run.freeze_depth", "m")?;
        positive(r.output_interval, "run.output_interval", "s")?;
        positive(r.steady_window, "run.steady_window", "kg/m")?;
        positive(r.steady_tolerance, "run.steady_tolerance", "-")?;
        positive(r.steady_b_tolerance, "run.steady_b_tolerance", "-")?;
        check(r.steady_mass >= 2.0 * r.steady_window, || {
            format!(
                "run.steady_mass = {} kg/m must be at least two windows (2 x run.steady_window = {} kg/m)",
                r.steady_mass,
                2.0 * r.steady_window
            )
        })?;
        check(r.steady_after >= 1.0 && r.steady_after <= 100.0, || {
            format!(
                "run.steady_after = {} must be in [1, 100] (times the start-up column's or window's mass)",
                r.steady_after
            )
        })?;
        check(r.start_after >= 0.0 && r.start_after <= 100.0, || {
            format!(
                "run.start_after = {} must be in [0, 100] (times the window's mass)",
                r.start_after
            )
        })?;
        check(
            !self.starts_from_state() || self.mill.frame == Frame::Window,
            || {
                format!(
                    "run.start_from = {:?}: only the ALE window (mill.frame = \"window\") starts from another run's state",
                    r.start_from
                )
            },
        )?;
        check(r.stop_fraction > 0.0 && r.stop_fraction <= 1.0, || {
            format!("run.stop_fraction = {} must be in (0, 1]", r.stop_fraction)
        })?;
        check(
            r.snapshots.iter().all(|&t| t > 0.0 && t <= 1.0) && r.snapshots.len() <= 12,
            || "run.snapshots must be at most 12 fractions in (0, 1]".into(),
        )?;
        for (v, key) in [
            (r.checkpoint_interval, "run.checkpoint_interval"),
            (r.checkpoint_wall, "run.checkpoint_wall"),
        ] {
            check(v.is_finite() && v >= 0.0, || {
                format!("{key} = {v} s must be 0 (off) or positive")
            })?;
        }
        check(
            r.vtk_interval.is_finite()
                && r.vtk_interval >= 0.0
                && (r.vtk_interval == 0.0 || r.end_time / r.vtk_interval <= 10_000.0),
            || {
                format!(
                    "run.vtk_interval = {} s must be 0 (a hundredth of run.end_time) or positive \
                     with at most 10,000 frames up to run.end_time = {} s",
                    r.vtk_interval, r.end_time
                )
            },
        )?;
        Ok(())
    }

    /// The interval of the ParaView frames (s), `None` when none are asked for.
    pub fn vtk_every(&self) -> Option<f64> {
        let r = &self.run;
        r.vtk.then(|| {
            if r.vtk_interval > 0.0 {
                r.vtk_interval
            } else {
                r.end_time / 100.0
            }
        })
    }

    /// Solver parameters.
    pub fn solver_params(&self) -> SolverParams {
        self.solver.clone()
    }
}
