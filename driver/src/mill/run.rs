//! Running a mill scene: the problem it defines, the time loop, the time series and the
//! field snapshots.

use super::fields::eps_v;
use super::material::Vumat;
use super::scene::{Frame, MillScene};
use super::series::Row;
use super::window::Window;
use crate::library::BreakageLayout;
use explicit_fe::{
    Ale, Averaging, ColumnInflow, Energy, Hooks, Material, Mesh, Problem, Roller, SolveError,
    Solver,
};

/// The mesh and two fields at one time.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Snapshot {
    /// Time (s).
    pub time: f64,
    /// Nodal coordinates (m).
    pub x: Vec<[f64; 2]>,
    /// Element connectivity then (a continuous feed moves rows from the bottom to the top).
    pub connectivity: Vec<[usize; 4]>,
    /// Breakage per element (empty unless the material is the breakage material).
    pub b: Vec<f64>,
    /// Mean stress per element, compression positive (Pa).
    pub p: Vec<f64>,
}

/// Final per-element data.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ElementResult {
    /// Physical mass (kg/m).
    pub mass: f64,
    /// Breakage (NaN unless the material is the breakage material).
    pub b: f64,
    /// When the centroid crossed the gap line, and the density then (s, kg/m³).
    pub crossing: Option<(f64, f64)>,
}

/// The window's element fields at one passed mass: what the steady search compares over
/// one transit of the window ([`FieldChange`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct FieldSnap {
    /// Passed mass then (kg/m).
    mass_passed: f64,
    /// The mass the window held then (kg/m): one transit.
    held: f64,
    /// Per element: B (NaN without it) and the mean stress (Pa).
    b: Vec<f64>,
    p: Vec<f64>,
}

/// Mean stress of element `e`, compression positive (Pa).
fn mean_stress(s: &Solver<'_>, e: usize) -> f64 {
    let st = s.stress(e);
    -(st[0] + st[1] + st[2]) / 3.0
}

/// The element masses now (kg/m), which weigh a [`FieldChange`].
fn element_masses(s: &Solver<'_>) -> Vec<f64> {
    (0..s.num_elements()).map(|e| s.element_mass(e)).collect()
}

fn field_snap(
    s: &Solver<'_>,
    layout: Option<BreakageLayout>,
    mass_passed: f64,
    mass: &[f64],
) -> FieldSnap {
    let n = s.num_elements();
    FieldSnap {
        mass_passed,
        held: mass.iter().sum(),
        b: (0..n)
            .map(|e| layout.map_or(f64::NAN, |l| s.state(e)[l.b]))
            .collect(),
        p: (0..n).map(|e| mean_stress(s, e)).collect(),
    }
}

/// How much the window's fields changed over the last transit: from the latest field
/// snapshot at least one transit (the mass the window holds now) before, to now.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FieldChange {
    /// Passed mass the change is over (kg/m): one transit once the run has passed that
    /// much, less before.
    pub over_kg_per_m: f64,
    /// One transit: the mass the window holds now (kg/m).
    pub transit_kg_per_m: f64,
    /// Mass-weighted RMS of the elements' change of B (-; NaN without B).
    pub b_rms: f64,
    /// Mass-weighted RMS of the elements' change of the mean stress over the
    /// mass-weighted RMS of the mean stress now (-).
    pub p_rms: f64,
}

impl FieldChange {
    /// From `old` to `now`, weighed by the element masses now, `mass`.
    fn between(old: &FieldSnap, now: &FieldSnap, mass: &[f64]) -> FieldChange {
        let rms = |f: &dyn Fn(usize) -> f64| {
            ((0..mass.len()).map(|e| mass[e] * f(e).powi(2)).sum::<f64>() / now.held).sqrt()
        };
        FieldChange {
            over_kg_per_m: now.mass_passed - old.mass_passed,
            transit_kg_per_m: now.held,
            b_rms: rms(&|e| now.b[e] - old.b[e]),
            p_rms: rms(&|e| now.p[e] - old.p[e]) / rms(&|e| now.p[e]).max(f64::MIN_POSITIVE),
        }
    }

    /// Whether it spans a transit and stays within the steady search's tolerances (B's
    /// absolute, the mean stress's relative).
    pub fn steady(&self, tolerance: f64, b_tolerance: f64) -> bool {
        self.over_kg_per_m >= self.transit_kg_per_m * (1.0 - 1e-9)
            && self.p_rms <= tolerance
            && (self.b_rms.is_nan() || self.b_rms <= b_tolerance)
    }
}

/// The state another run left that this one started from (`run.start_from`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Started {
    /// The file read (`DIR/end_state.bin`).
    pub file: String,
    /// The title of that run's scene.
    pub title: String,
    /// What the mapping did.
    pub report: explicit_fe::StartReport,
}

/// The name of the file a window run leaves its last state in, for `run.start_from`.
pub const END_STATE: &str = "end_state.bin";

/// Progress of a run, for a progress bar.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    /// Simulated time (s).
    pub time: f64,
    /// Fraction done (0..1), the larger of time / end_time and the frozen fraction.
    pub fraction: f64,
    /// Time steps taken.
    pub steps: u64,
}

/// Everything a mill run produced.
#[derive(Debug, Clone)]
pub struct MillRun {
    /// The scene.
    pub scene: MillScene,
    /// Time series.
    pub rows: Vec<Row>,
    /// Field snapshots.
    pub snapshots: Vec<Snapshot>,
    /// The ParaView frames (empty unless `run.vtk`).
    pub frames: Vec<super::vtk::Frame>,
    /// Per element: those that left the computation (continuous feed: their rows were
    /// born again at the top), then every element at the end.
    pub elements: Vec<ElementResult>,
    /// Rows born again at the top (continuous feed).
    pub births: u64,
    /// Mass of the column, or of the ALE window, at the start (kg/m).
    pub initial_mass: f64,
    /// Final energy account.
    pub energy: Energy,
    /// Steps.
    pub steps: u64,
    /// Element updates (active elements summed over steps).
    pub element_updates: u64,
    /// First and last stable time steps (s).
    pub dt_first: f64,
    /// See `dt_first`.
    pub dt_last: f64,
    /// Variable mass scaling (`mass_scaling.variable_dt`): the mass it added (kg/m) and the
    /// largest density factor it gave an element (scaled over physical density).
    pub variable_mass: (f64, f64),
    /// Wall time (s).
    pub wall: f64,
    /// Its split by stage of the step.
    pub timers: explicit_fe::Timers,
    /// Where the material came from.
    pub vumat: String,
    /// Where the breakage material keeps B and its dissipations; `None` for a foreign
    /// material, whose breakage figures are not reported.
    pub layout: Option<BreakageLayout>,
    /// Whether the library says it is the breakage material (its layout may still be
    /// `None` when NSTATEV is too small).
    pub breakage_library: bool,
    /// Wave speed of the undamaged feed with the mass scaling (m/s).
    pub wave_speed: f64,
    /// Why the run ended.
    pub ended: String,
    /// The solver's error when the run stopped on one (an element inverted, the material
    /// failed): everything else holds the run up to then.
    pub failure: Option<String>,
    /// VUMAT calls in which some point kept its old stress and state, and the first
    /// message.
    pub material_failures: u64,
    /// See `material_failures`.
    pub material_message: Option<String>,
    /// The element whose stable step set the last step, and its centroid then (m): where
    /// the mesh is most distorted or most compressed.
    pub limiting_element: (usize, [f64; 2]),
    /// The elements' effective dilatational moduli for the stable step at the end, over the
    /// first (the packaging call's): smallest, median, largest.
    pub modulus_ratio: [f64; 3],
    /// Row-to-row banding at the end, along the symmetry line through the nip.
    pub banding: Banding,
    /// The fields across the channel at [`PROFILE_HEIGHTS`] at the end.
    pub profiles: Vec<Profile>,
    /// The simulated time at which the run was interrupted (a stop request: a signal), if
    /// it was: then it did not reach its end, and its checkpoint continues it.
    pub interrupted: Option<f64>,
    /// Checkpoints written over the run (those of the runs it continues included).
    pub checkpoints: u64,
    /// Wall time spent writing them (s).
    pub checkpoint_seconds: f64,
    /// What the ALE window's remaps did (`None` for a Lagrangian column).
    pub ale: Option<explicit_fe::AleCount>,
    /// The window's fields' change over the last transit at the end (`None` for a column).
    pub field_change: Option<FieldChange>,
    /// Where the run found its steady stretch and stopped, the passed mass before which
    /// the stretch could not start (kg/m): `run.steady_after` (or `run.start_after`) times
    /// the start-up's mass, and in the window no earlier than the transit over which the
    /// fields held. `None` where the run did not stop on its steady state.
    pub steady_from: Option<f64>,
    /// The state the run started from (`run.start_from`), if any.
    pub started: Option<Started>,
    /// The window's last state, for another run's `run.start_from`: the header and the
    /// payload of [`END_STATE`] (`None` for a column).
    pub end_state: Option<(super::checkpoint::Header, Vec<u8>)>,
}

/// The heights of the profiles across the channel (m above the gap line): the wedge, the
/// nip, the gap line and the flake.
pub const PROFILE_HEIGHTS: [f64; 4] = [6.0e-3, 2.0e-3, 0.0, -2.0e-3];

/// The fields across the channel at one height at the end of the run: every active element
/// whose nodes span the height, by the x of its centroid (from the symmetry line out to the
/// roller).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Profile {
    /// Height above the gap line (m).
    pub height_m: f64,
    /// The elements' centroids' x (m).
    pub x_m: Vec<f64>,
    /// Logarithmic volumetric strain from the feed's density, compression positive (-).
    pub eps_v: Vec<f64>,
    /// Accumulated plastic shear strain (-; NaN where the material does not name one).
    pub plastic_shear: Vec<f64>,
    /// Breakage B (-; NaN for a foreign material).
    pub b: Vec<f64>,
}

/// The profiles of the solver's state now at [`PROFILE_HEIGHTS`].
fn profiles(s: &Solver<'_>, layout: Option<BreakageLayout>, density: f64) -> Vec<Profile> {
    PROFILE_HEIGHTS
        .iter()
        .map(|&y0| {
            let mut row: Vec<(f64, f64, f64, f64)> = (0..s.num_elements())
                .filter(|&e| !s.frozen(e))
                .filter(|&e| {
                    let ys = s.connectivity(e).map(|n| s.x[n][1]);
                    let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
                    let hi = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    lo <= y0 && y0 < hi
                })
                .map(|e| {
                    let st = s.state(e);
                    let pick = |i: Option<usize>| i.map_or(f64::NAN, |i| st[i]);
                    (
                        s.centroid(e)[0],
                        eps_v(s, e, density),
                        pick(layout.and_then(|l| l.shear)),
                        pick(layout.map(|l| l.b)),
                    )
                })
                .collect();
            row.sort_by(|a, b| a.0.total_cmp(&b.0));
            Profile {
                height_m: y0,
                x_m: row.iter().map(|r| r.0).collect(),
                eps_v: row.iter().map(|r| r.1).collect(),
                plastic_shear: row.iter().map(|r| r.2).collect(),
                b: row.iter().map(|r| r.3).collect(),
            }
        })
        .collect()
}

/// How much a field changes from one element row to the next along the symmetry line,
/// over the elements of the first column whose centroid lies between the gap line and
/// [`BANDING_HEIGHT`] above it, at the end of the run: a smooth field changes by its
/// gradient times the row height, and less on a finer mesh; a field that alternates row by
/// row (an element mode, not the material's) changes by twice its amplitude whatever the
/// mesh. `oscillation` separates the two: the mean of |f(j+1) - 2 f(j) + f(j-1)| / 4, which
/// is the amplitude of an alternation and a quarter of h² f'' for a smooth field.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Banding {
    /// Rows compared.
    pub rows: usize,
    /// Logarithmic volumetric strain (compression positive): mean and largest change
    /// between neighbouring rows, and the oscillation.
    pub eps_v_mean_step: f64,
    /// See `eps_v_mean_step`.
    pub eps_v_max_step: f64,
    /// See `eps_v_mean_step`.
    pub eps_v_oscillation: f64,
    /// The same of B (NaN for a foreign material).
    pub b_mean_step: f64,
    /// See `b_mean_step`.
    pub b_oscillation: f64,
}

/// How far above the gap line the banding measure reaches (m).
pub const BANDING_HEIGHT: f64 = 3.0e-3;

/// Row-to-row changes of a field sampled along a line: (mean |step|, max |step|,
/// oscillation); NaN with fewer than three samples.
pub fn row_steps(f: &[f64]) -> (f64, f64, f64) {
    if f.len() < 3 {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let steps: Vec<f64> = f.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    let mean = steps.iter().sum::<f64>() / steps.len() as f64;
    let max = steps.iter().copied().fold(0.0, f64::max);
    let osc = f
        .windows(3)
        .map(|w| (w[2] - 2.0 * w[1] + w[0]).abs() / 4.0)
        .sum::<f64>()
        / (f.len() - 2) as f64;
    (mean, max, osc)
}

/// The banding measure of the solver's state now: the active elements with two nodes on
/// the symmetry line x = 0, centroid between y = 0 and [`BANDING_HEIGHT`], bottom to top.
fn banding(s: &Solver<'_>, layout: Option<BreakageLayout>, density: f64) -> Banding {
    let mut col: Vec<(f64, f64, f64)> = (0..s.num_elements())
        .filter(|&e| !s.frozen(e))
        .filter(|&e| {
            s.connectivity(e)
                .iter()
                .filter(|&&n| s.x[n][0] == 0.0)
                .count()
                >= 2
        })
        .filter_map(|e| {
            let y = s.centroid(e)[1];
            (y > 0.0 && y < BANDING_HEIGHT).then(|| {
                let b = layout.map_or(f64::NAN, |l| s.state(e)[l.b]);
                (y, eps_v(s, e, density), b)
            })
        })
        .collect();
    col.sort_by(|a, b| a.0.total_cmp(&b.0));
    let eps: Vec<f64> = col.iter().map(|c| c.1).collect();
    let b: Vec<f64> = col.iter().map(|c| c.2).collect();
    let (em, ex, eo) = row_steps(&eps);
    let (bm, _, bo) = row_steps(&b);
    Banding {
        rows: col.len(),
        eps_v_mean_step: em,
        eps_v_max_step: ex,
        eps_v_oscillation: eo,
        b_mean_step: bm,
        b_oscillation: bo,
    }
}

/// What the mill adds to the solver: the gap line y = 0 marks the material that passed,
/// material `freeze_depth` below it and out of contact is frozen, and frozen material is
/// conveyed at the roller's peripheral speed.
pub struct MillHooks {
    /// Frozen below this height (m).
    pub freeze_below: f64,
    /// The roller, for the conveying speed.
    pub roller: Roller,
    /// The ALE window, where the mesh stands in the mill's frame (then nothing is marked or
    /// frozen: the sand leaves through the outflow edge).
    pub window: Option<Window>,
}

impl Hooks for MillHooks {
    fn marks(&self, centroid: [f64; 2]) -> bool {
        self.window.is_none() && centroid[1] < 0.0
    }
    fn freezes(&self, centroid: [f64; 2], touching: bool) -> bool {
        self.window.is_none() && !touching && centroid[1] < self.freeze_below
    }
    fn carry_velocity(&self, t: f64) -> [f64; 2] {
        [0.0, -self.roller.omega(t) * self.roller.radius]
    }
    fn relocate(&self, x: &[[f64; 2]], _reference: &[[f64; 2]], target: &mut [[f64; 2]]) {
        if let Some(w) = &self.window {
            w.relocate(x, target);
        }
    }
}

/// The roller and the hooks of a scene.
pub fn hooks(scene: &MillScene) -> MillHooks {
    MillHooks {
        freeze_below: -scene.run.freeze_depth,
        roller: scene.roller(),
        window: (scene.mill.frame == Frame::Window).then(|| Window::of(scene)),
    }
}

/// The breakage layout of `vumat` with the scene's NSTATEV, if it is the breakage material.
pub fn layout(scene: &MillScene, vumat: &Vumat) -> Option<BreakageLayout> {
    vumat
        .breakage
        .as_ref()
        .and_then(|b| b.layout(scene.material.nstatev()))
}

/// The solver problem of a scene (half model, per unit depth).
pub fn problem<'a>(
    scene: &MillScene,
    vumat: &'a Vumat,
    hooks: &'a MillHooks,
) -> Result<Problem<'a>, String> {
    let f = &scene.feed;
    let y0 = scene.wall_bottom();
    let yb = scene.feed_bottom();
    let mut mesh = match &hooks.window {
        Some(w) => w.mesh(),
        None => Mesh::rectangle(
            0.0,
            f.half_width,
            yb,
            y0 + f.height,
            scene.mesh.across,
            scene.rows(),
        ),
    };
    if yb < y0 && hooks.window.is_none() {
        // Choke feed: the columns follow the channel down into the wedge.
        for node in mesh.nodes.iter_mut() {
            node[0] *= scene.channel_half_width(node[1]) / f.half_width;
        }
    }
    let props = scene.props()?;
    let mut prescribed = Vec::new();
    for j in 0..=mesh.ny {
        prescribed.push((mesh.node(0, j), 0, 0.0));
    }
    let contact_nodes = mesh
        .boundary_nodes()
        .into_iter()
        .filter(|&n| mesh.nodes[n][0] > 0.0)
        .collect();
    let m = &scene.material;
    // Non-local breakage: the solver averages the material's EB into field variable 1.
    let nonlocal = if m.is_nonlocal() {
        let eb = vumat
            .breakage
            .as_ref()
            .and_then(|b| b.index("EB"))
            .filter(|&i| i < m.nstatev())
            .ok_or_else(|| {
                "material.nonlocal_radius > 0 needs the breakage material, which names its \
                 state variable EB"
                    .to_string()
            })?;
        Some(Averaging {
            state: eb,
            field: 0,
            radius: m.nonlocal_radius,
            interval: m.nonlocal_interval,
            per_element: m.nonlocal_per_element,
        })
    } else {
        None
    };
    let ale = hooks.window.as_ref().map(|w| Ale {
        inflow_state: Some(vec![0.0; m.nstatev()]),
        ..Ale::new(
            scene.window.remap_interval,
            w.inflow_edges(),
            w.outflow_edges(),
        )
    });
    Ok(Problem {
        nonlocal,
        ale,
        pressure_edges: mesh.top_edges(),
        mesh,
        material: Material {
            vumat: vumat.entry(),
            name: m.name.clone(),
            props,
            state0: vec![0.0; m.nstatev()],
            density: f.density,
            moduli: (m.K, m.G),
            // In the order DB, DV, DQ, DT of `summary::DissipationSplit`.
            integrated_state: layout(scene, vumat)
                .map_or_else(Vec::new, |l| l.all_dissipations().collect()),
        },
        mass_scaling: scene.mass_scaling.factor,
        target_dt: scene.mass_scaling.target_dt,
        variable_dt: scene.mass_scaling.variable_dt,
        gravity: [0.0, -f.gravity],
        prescribed,
        pressure: f.pressure,
        // Started from another run's steady state: the feed pressure is on from the start.
        pressure_ramp: if scene.starts_from_state() {
            0.0
        } else {
            f.pressure_ramp
        },
        roller: Some(hooks.roller),
        wall: Some(scene.wall()),
        contact_nodes,
        initial_velocity: None,
        params: scene.solver_params(),
        hooks,
    })
}

/// The continuous feed of a scene with `feed.inflow`: the column's row ring, born rows as
/// high as the column's first rows.
pub fn inflow(scene: &MillScene, mesh: &Mesh) -> Option<ColumnInflow> {
    let h = scene.column_height();
    (scene.feed.inflow && scene.mill.frame == Frame::Lagrangian)
        .then(|| ColumnInflow::new(mesh, h / mesh.ny as f64))
}

/// What left the computation (rows born again at the top): their per-element results, and
/// the sum of mass × B over those that had passed the gap line (kg/m).
#[derive(Default, serde::Serialize, serde::Deserialize)]
struct Left {
    elements: Vec<ElementResult>,
    mass_b: f64,
}

/// Element `e` as it is now.
fn element_result(s: &Solver<'_>, layout: Option<BreakageLayout>, e: usize) -> ElementResult {
    ElementResult {
        mass: s.element_mass(e),
        b: layout.map_or(f64::NAN, |l| s.state(e)[l.b]),
        crossing: s.marked(e),
    }
}

fn snapshot(s: &Solver<'_>, layout: Option<BreakageLayout>) -> Snapshot {
    let n = s.num_elements();
    Snapshot {
        time: s.time,
        x: s.x.clone(),
        connectivity: (0..n).map(|e| s.connectivity(e)).collect(),
        b: layout.map_or_else(Vec::new, |l| (0..n).map(|e| s.state(e)[l.b]).collect()),
        p: (0..n).map(|e| mean_stress(s, e)).collect(),
    }
}

fn row(s: &Solver<'_>, layout: Option<BreakageLayout>, left: &Left) -> Row {
    // The window: what left through its outflow edge.
    let out = s.ale_count();
    let mass = out.map_or(s.mass_marked, |c| c.mass_out());
    let mb: f64 = match layout {
        Some(l) if out.is_some() => out.map_or(0.0, |c| c.state_out(l.b)),
        Some(l) => {
            left.mass_b
                + (0..s.num_elements())
                    .filter(|&e| s.marked(e).is_some())
                    .map(|e| s.element_mass(e) * s.state(e)[l.b])
                    .sum::<f64>()
        }
        None => f64::NAN,
    };
    Row {
        time: s.time,
        dt: s.dt,
        omega: s.problem.roller.map_or(0.0, |r| r.omega(s.time)),
        moment: s.moment,
        separating_force: s.separating_force,
        energy: s.energy,
        mass_passed: mass,
        b_passed: if mass > 0.0 || mb.is_nan() {
            mb / mass
        } else {
            0.0
        },
        penetration: s.penetration,
        active: s.active_elements(),
        touching: s.touching(),
    }
}

/// Runs a scene. `progress` is called now and then. Field snapshots are kept at 1/400 of the
/// end time and those nearest the scene's fractions of the run's duration returned; none
/// when `run.snapshots` is empty.
pub fn run(
    scene: &MillScene,
    vumat: &Vumat,
    progress: &mut (dyn FnMut(Progress) + Send),
) -> Result<MillRun, String> {
    run_kept(scene, vumat, progress, &Keeping::default())
}

/// How a run is kept through an interruption: where its checkpoints go, the flag that asks
/// it to stop (a signal handler sets it), and the checkpoint it continues from.
#[derive(Default)]
pub struct Keeping<'k> {
    /// The checkpoint file to write (every `run.checkpoint_interval` of simulated time and
    /// `run.checkpoint_wall` of wall time, and when the run is stopped); none if `None`.
    pub checkpoint: Option<std::path::PathBuf>,
    /// Once set, the run writes its checkpoint (if it keeps one) and ends as interrupted.
    pub stop: Option<&'k std::sync::atomic::AtomicBool>,
    /// Continue from this checkpoint's payload ([`super::checkpoint::read`]).
    pub resume: Option<Vec<u8>>,
    /// Whether the run's pictures are written (recorded in the checkpoint, so that a
    /// restart writes the same files).
    pub pictures: bool,
}

/// The run's own state between two steps, besides the solver's: the feed's ring, what left,
/// the series and pictures so far, and when the next of each is due. The time loop works on
/// it, and a checkpoint writes it as it is (no copy).
#[derive(serde::Serialize, serde::Deserialize)]
struct Carried {
    feed: Option<ColumnInflow>,
    left: Left,
    rows: Vec<Row>,
    snaps: Vec<Snapshot>,
    next_row: f64,
    next_snap: f64,
    frames: Vec<super::vtk::Frame>,
    next_frame: f64,
    next_checkpoint: f64,
    /// The window's field snapshots, every half window of passed mass, back to one transit.
    fields: Vec<FieldSnap>,
    next_field: f64,
    started: Option<Started>,
}

/// A checkpoint's payload (postcard writes a struct as the sequence of its fields, so the
/// file is what the tuple of these five was before they had names).
#[derive(serde::Serialize, serde::Deserialize)]
struct Payload<S, C> {
    /// The solver's state.
    solver: S,
    /// The run's own state: its series, snapshots, feed and what is due next.
    run: C,
    /// Wall time spent on the run so far (s).
    wall_s: f64,
    /// Checkpoints written so far.
    checkpoints: u64,
    /// Wall time spent writing them (s).
    checkpoint_s: f64,
}

/// The header of a checkpoint of `scene` run with `vumat`, at the solver's state now.
pub fn checkpoint_header(
    scene: &MillScene,
    vumat: &Vumat,
    time: f64,
    steps: u64,
) -> Result<super::checkpoint::Header, String> {
    let text = toml::to_string(scene).map_err(|e| e.to_string())?;
    Ok(super::checkpoint::Header {
        program: format!("breakage {}", env!("CARGO_PKG_VERSION")),
        scene_hash: super::checkpoint::hash(&text),
        scene: text,
        library: vumat.origin.clone(),
        props: scene.props()?,
        pictures: false,
        time,
        steps,
    })
}

/// Why a checkpoint does not belong to `scene` run with `vumat`, if it does not.
pub fn checkpoint_mismatch(
    header: &super::checkpoint::Header,
    scene: &MillScene,
    vumat: &Vumat,
) -> Option<String> {
    let want = checkpoint_header(scene, vumat, 0.0, 0).ok()?;
    if header.scene_hash != want.scene_hash {
        Some(format!(
            "the checkpoint is of another scene (its SHA-256 {}…, this scene's {}…)",
            &header.scene_hash[..12.min(header.scene_hash.len())],
            &want.scene_hash[..12]
        ))
    } else if header.library != want.library {
        Some(format!(
            "the checkpoint was written with the material {}, this run calls {}",
            header.library, want.library
        ))
    } else if header.props.len() != want.props.len()
        || header
            .props
            .iter()
            .zip(&want.props)
            .any(|(a, b)| a.to_bits() != b.to_bits())
    {
        Some(format!(
            "the checkpoint's PROPS {:?} are not this run's {:?}",
            header.props, want.props
        ))
    } else {
        None
    }
}

/// [`run`], kept through interruptions as `keeping` says: with checkpoints, a stop request
/// and a checkpoint to continue from. A continued run gives what the uninterrupted one
/// would have, bit for bit (but the wall times).
pub fn run_kept(
    scene: &MillScene,
    vumat: &Vumat,
    progress: &mut (dyn FnMut(Progress) + Send),
    keeping: &Keeping<'_>,
) -> Result<MillRun, String> {
    let t0 = std::time::Instant::now();
    let hooks = hooks(scene);
    let layout = layout(scene, vumat);
    let p = problem(scene, vumat, &hooks)?;
    // Errors name the element by its place in the column as well (with a continuous feed,
    // the rows' places now: they move up the ring as rows are born).
    let (nx, ny) = match scene.mill.frame {
        Frame::Window => (scene.window.across, scene.window.rows),
        Frame::Lagrangian => (scene.mesh.across, scene.rows()),
    };
    let fail = |e: SolveError, feed: Option<&ColumnInflow>| match e {
        SolveError::Inverted { element, .. } | SolveError::Collapsed { element, .. } => {
            let row = feed.map_or(element / nx, |f| f.row_position(element));
            format!(
                "{e} [element {} is in row {} of {} from the bottom, column {} of {} from the symmetry line]",
                element + 1,
                row + 1,
                ny,
                element % nx + 1,
                nx
            )
        }
        e => e.to_string(),
    };
    let feed = inflow(scene, &p.mesh);
    let mut s = Solver::new(p).map_err(|e| fail(e, None))?;
    // The start-up's material: what the column, or the window, held at the start (at the
    // feed density, also where the run starts from another run's state).
    let feed_mass: f64 = (0..s.num_elements()).map(|e| s.element_mass(e)).sum();
    let started = if scene.starts_from_state() && keeping.resume.is_none() {
        let dir = std::path::Path::new(&scene.run.start_from);
        Some(start_from(&mut s, vumat, dir)?)
    } else {
        None
    };
    let kept: Option<Payload<explicit_fe::Saved, Carried>> = match &keeping.resume {
        Some(bytes) => Some(
            postcard::from_bytes(bytes)
                .map_err(|e| format!("the checkpoint's state does not read: {e}"))?,
        ),
        None => None,
    };
    let wave_speed =
        (s.initial_modulus() / (scene.feed.density * scene.mass_scaling.factor)).sqrt();
    let end = scene.run.end_time;
    let left = Left::default();
    let rows = vec![row(&s, layout, &left)];
    // Snapshots are kept at a fixed interval and the pictures' times chosen at the end, as
    // fractions of the run's actual duration.
    // None at all when no picture is asked for (run.snapshots empty).
    let want_snaps = !scene.run.snapshots.is_empty();
    let snap_every = end / 400.0;
    let ne = s.num_elements() as f64;
    // In the window all of the start-up's material matters, the upper wedge's too: the roller drags on it at full slip,
    // and the moment and the throughput settle only once the material that started there
    // at rest has left (default scene: steady from 25 g/m passed, the window's 25.9 g/m;
    // the crushing zone's fill below 6 mm, 7.8 g/m, let a stretch start at 14.7 g/m whose
    // throughput was 7 % high).
    let steady_spec = super::steady::SteadySpec::of(scene, feed_mass);
    let mut last_report = std::time::Instant::now();
    // ParaView frames: at t = 0, every vtk interval and at the end; none at all when off.
    let vtk_every = scene.vtk_every();
    let statev = super::vtk::statev_names(
        vumat.breakage.as_ref().map(|b| b.statev.as_slice()),
        scene.material.nstatev(),
    );
    let mut frames = Vec::new();
    let mut next_frame = 0.0;
    if let Some(every) = vtk_every {
        frames.push(super::vtk::frame(&s, &statev, scene.feed.density));
        next_frame = every;
    }
    let ck_every = scene.run.checkpoint_interval;
    let fresh = Carried {
        feed,
        left,
        rows,
        snaps: Vec::new(),
        next_row: scene.run.output_interval,
        next_snap: snap_every,
        frames,
        next_frame,
        next_checkpoint: if ck_every > 0.0 {
            ck_every
        } else {
            f64::INFINITY
        },
        fields: Vec::new(),
        next_field: 0.0,
        started,
    };
    let window = s.ale_count().is_some();
    let (mut c, wall_before, mut checkpoints, mut checkpoint_seconds) = match kept {
        Some(Payload {
            solver,
            run: c,
            wall_s,
            checkpoints,
            checkpoint_s,
        }) => {
            s.restore(solver).map_err(|e| fail(e, None))?;
            if c.feed.is_some() != fresh.feed.is_some() {
                return Err("the checkpoint's feed is not this scene's".into());
            }
            (c, wall_s, checkpoints, checkpoint_s)
        }
        None => (fresh, 0.0, 0, 0.0),
    };
    let mut last_checkpoint = std::time::Instant::now();
    let mut interrupted = None;
    let mut steady_from = None;
    let outcome = (|| -> Result<String, String> {
        loop {
            s.step().map_err(|e| fail(e, c.feed.as_ref()))?;
            if let Some(feed) = c.feed.as_mut() {
                let left = &mut c.left;
                feed.cycle(&mut s, |s, e| {
                    let el = element_result(s, layout, e);
                    if el.crossing.is_some() {
                        left.mass_b += el.mass * el.b;
                    }
                    left.elements.push(el);
                })
                .map_err(|e| fail(e, None))?;
            }
            if s.time >= c.next_row {
                let r = row(&s, layout, &c.left);
                let passed = r.mass_passed;
                c.rows.push(r);
                c.next_row += scene.run.output_interval;
                if window && passed >= c.next_field {
                    c.next_field = passed + 0.5 * scene.run.steady_window;
                    let mass = element_masses(&s);
                    keep_fields(&mut c.fields, field_snap(&s, layout, passed, &mass));
                }
                // A continuous feed (a column's or the window's) stops once the steady
                // stretch is complete, and in the window once its fields have held over
                // the last transit.
                let continuous = c.feed.is_some() || window;
                // In the window the stretch lies within the last transit, over which the
                // fields held, and is the latest one (no earlier than a window before the
                // last run.steady_mass): a run from rest stops as its first stretch ends, so
                // that is the same; one started from another run's state stops on its
                // fields, a transit on, and the stretch is then the most settled.
                let held_from = || {
                    if !window {
                        return Some(steady_spec.from);
                    }
                    let late = passed - scene.run.steady_mass - scene.run.steady_window;
                    c.fields.first().and_then(|old| {
                        let mass = element_masses(&s);
                        FieldChange::between(old, &field_snap(&s, layout, passed, &mass), &mass)
                            .steady(scene.run.steady_tolerance, scene.run.steady_b_tolerance)
                            .then_some(old.mass_passed.max(late))
                    })
                };
                // No stretch before two windows past the start-up's: nothing to look at yet.
                let due = continuous
                    && c.rows.len().is_multiple_of(10)
                    && passed >= steady_spec.from + 2.0 * steady_spec.window;
                if let Some(from) = due.then(held_from).flatten() {
                    let spec = super::steady::SteadySpec {
                        from: steady_spec.from.max(from),
                        ..steady_spec
                    };
                    if let Some(st) = super::steady::detect(&c.rows, &spec).steady {
                        if st.mass_passed_kg_per_m[1] - st.mass_passed_kg_per_m[0]
                            >= scene.run.steady_mass * (1.0 - 1e-9)
                        {
                            steady_from = Some(spec.from);
                            return Ok(format!(
                                "steady state from {:.2} g/m passed, held for run.steady_mass = {} g/m, at t = {:.4} s ({:.0} % of run.end_time = {} s)",
                                1e3 * st.mass_passed_kg_per_m[0],
                                1e3 * scene.run.steady_mass,
                                s.time,
                                100.0 * s.time / scene.run.end_time,
                                scene.run.end_time
                            ));
                        }
                    }
                }
            }
            if let Some(every) = vtk_every.filter(|_| s.time >= c.next_frame) {
                c.frames
                    .push(super::vtk::frame(&s, &statev, scene.feed.density));
                c.next_frame += every;
            }
            if want_snaps && s.time >= c.next_snap {
                c.snaps.push(snapshot(&s, layout));
                c.next_snap += snap_every;
            }
            if last_report.elapsed().as_millis() >= 100 {
                last_report = std::time::Instant::now();
                let frozen = 1.0 - s.active_elements() as f64 / ne;
                progress(Progress {
                    time: s.time,
                    fraction: if c.feed.is_some() {
                        s.time / end
                    } else {
                        (s.time / end).max(frozen)
                    }
                    .min(1.0),
                    steps: s.steps,
                });
            }
            if scene.run.stop_fraction < 1.0 && s.mass_marked >= scene.run.stop_fraction * feed_mass
            {
                return Ok(format!(
                    "run.stop_fraction = {} of the feed passed at t = {:.4} s",
                    scene.run.stop_fraction, s.time
                ));
            }
            if s.all_frozen() {
                return Ok(format!(
                    "all material passed the nip and was frozen at t = {:.4} s",
                    s.time
                ));
            }
            if s.time >= end {
                return Ok(format!("run.end_time = {end} s reached"));
            }
            let stop = keeping
                .stop
                .is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed));
            if let Some(path) = keeping.checkpoint.as_ref() {
                // The clock is read only where checkpoints are kept.
                let wall_due = scene.run.checkpoint_wall > 0.0
                    && last_checkpoint.elapsed().as_secs_f64() >= scene.run.checkpoint_wall;
                if stop || wall_due || s.time >= c.next_checkpoint {
                    let t_ck = std::time::Instant::now();
                    while c.next_checkpoint <= s.time {
                        c.next_checkpoint += ck_every;
                    }
                    checkpoints += 1;
                    let payload: Payload<_, &Carried> = Payload {
                        solver: s.save(),
                        run: &c,
                        wall_s: wall_before + t0.elapsed().as_secs_f64(),
                        checkpoints,
                        checkpoint_s: checkpoint_seconds,
                    };
                    let bytes = postcard::to_stdvec(&payload).map_err(|e| e.to_string())?;
                    let mut header = checkpoint_header(scene, vumat, s.time, s.steps)?;
                    header.pictures = keeping.pictures;
                    super::checkpoint::write(path, &header, &bytes)?;
                    last_checkpoint = std::time::Instant::now();
                    checkpoint_seconds += t_ck.elapsed().as_secs_f64();
                }
            }
            if stop {
                interrupted = Some(s.time);
                return Ok(format!(
                    "interrupted at t = {:.4} s ({:.0} % of run.end_time = {} s){}",
                    s.time,
                    100.0 * s.time / end,
                    end,
                    if keeping.checkpoint.is_some() {
                        "; the checkpoint was written: --restart continues the run"
                    } else {
                        ""
                    }
                ));
            }
        }
    })();
    // A run stopped by an error keeps what it had: the time series, the product so far and
    // the last state, for the report and the pictures; the caller says it failed.
    let (ended, failure) = match outcome {
        Ok(ended) => (ended, None),
        Err(e) => (
            format!("stopped at t = {:.4} s by an error: {e}", s.time),
            Some(e),
        ),
    };
    let Carried {
        feed,
        left,
        mut rows,
        mut snaps,
        mut frames,
        fields,
        started,
        ..
    } = c;
    rows.push(row(&s, layout, &left));
    let field_change = fields.first().map(|old| {
        let passed = rows.last().map_or(0.0, |r| r.mass_passed);
        let mass = element_masses(&s);
        FieldChange::between(old, &field_snap(&s, layout, passed, &mass), &mass)
    });
    let end_state = if window {
        let mut header = checkpoint_header(scene, vumat, s.time, s.steps)?;
        header.pictures = false;
        // The same run leaves the same bytes: no wall times in it.
        let bytes = postcard::to_stdvec(&s.save().without_timers()).map_err(|e| e.to_string())?;
        Some((header, bytes))
    } else {
        None
    };
    let modulus_ratio = {
        let m0 = s.initial_modulus();
        let mut r: Vec<f64> = (0..s.num_elements()).map(|e| s.modulus(e) / m0).collect();
        r.sort_by(f64::total_cmp);
        [r[0], r[r.len() / 2], r[r.len() - 1]]
    };
    if want_snaps {
        snaps.push(snapshot(&s, layout));
    }
    if vtk_every.is_some() && frames.last().is_none_or(|f| f.time < s.time) {
        frames.push(super::vtk::frame(&s, &statev, scene.feed.density));
    }
    let duration = s.time;
    let mut chosen = Vec::new();
    let mut fractions = scene.run.snapshots.clone();
    fractions.sort_by(f64::total_cmp);
    for f in fractions {
        let t = f * duration;
        if let Some(k) = (0..snaps.len()).min_by(|&a, &b| {
            (snaps[a].time - t)
                .abs()
                .total_cmp(&(snaps[b].time - t).abs())
        }) {
            chosen.push(snaps[k].clone());
        }
    }
    let snaps = chosen;
    progress(Progress {
        time: s.time,
        fraction: 1.0,
        steps: s.steps,
    });
    let births = feed.as_ref().map_or(0, |f| f.births);
    let mut elements = left.elements;
    if let Some(out) = s.ale_count() {
        // The window: all that left through the outflow edge as one product, at the density
        // the sand has on the gap line now.
        let (mut m, mut mrho) = (0.0, 0.0);
        for e in 0..s.num_elements() {
            let ys = s.connectivity(e).map(|n| s.x[n][1]);
            if ys.iter().any(|&y| y <= 0.0) && ys.iter().any(|&y| y > 0.0) {
                let me = s.element_mass(e);
                m += me;
                mrho += me * me / s.element_area(e);
            }
        }
        let mass = out.mass_out();
        elements.push(ElementResult {
            mass,
            b: layout.map_or(f64::NAN, |l| out.state_out(l.b) / mass),
            crossing: (mass > 0.0).then_some((s.time, mrho / m)),
        });
    }
    elements.extend((0..s.num_elements()).map(|e| element_result(&s, layout, e)));
    Ok(MillRun {
        scene: scene.clone(),
        rows,
        snapshots: snaps,
        frames,
        elements,
        births,
        initial_mass: feed_mass,
        energy: s.energy,
        steps: s.steps,
        element_updates: s.element_updates,
        dt_first: s.dt0,
        dt_last: s.dt,
        variable_mass: (s.mass_added, s.variable_factor),
        wall: wall_before + t0.elapsed().as_secs_f64(),
        timers: s.timers,
        interrupted,
        checkpoints,
        checkpoint_seconds,
        vumat: vumat.origin.clone(),
        layout,
        breakage_library: vumat.breakage.is_some(),
        wave_speed,
        ended,
        failure,
        material_failures: s.material_failures,
        material_message: s.material_message.clone(),
        modulus_ratio,
        limiting_element: (s.dt_element(), s.centroid(s.dt_element())),
        banding: banding(&s, layout, scene.feed.density),
        profiles: profiles(&s, layout, scene.feed.density),
        ale: s.ale_count().cloned(),
        field_change,
        steady_from,
        started,
        end_state,
    })
}

/// Adds `now` to the window's field snapshots and drops those the next comparison no longer
/// needs: it compares with the latest one at least a transit (the mass the window holds)
/// back.
fn keep_fields(fields: &mut Vec<FieldSnap>, now: FieldSnap) {
    let back = now.mass_passed - now.held;
    fields.push(now);
    let drop = fields
        .iter()
        .skip(1)
        .take_while(|f| f.mass_passed <= back)
        .count();
    fields.drain(..drop);
}

/// Maps the state `dir` holds ([`END_STATE`], another window run's last) onto the window
/// of `s`, which has not stepped yet.
fn start_from(s: &mut Solver<'_>, vumat: &Vumat, dir: &std::path::Path) -> Result<Started, String> {
    let path = dir.join(END_STATE);
    let (header, payload) = super::checkpoint::read(&path).map_err(|e| {
        format!("run.start_from: {e} (a window run's output directory holds its {END_STATE})")
    })?;
    if header.library != vumat.origin {
        return Err(format!(
            "run.start_from: {} was written with the material {}, this run calls {}",
            path.display(),
            header.library,
            vumat.origin
        ));
    }
    let saved: explicit_fe::Saved = postcard::from_bytes(&payload)
        .map_err(|e| format!("run.start_from: {} does not read: {e}", path.display()))?;
    // Its penetrations are measured against its own roller and wall (another gap's).
    let theirs = MillScene::from_toml(&header.scene)
        .map_err(|e| format!("run.start_from: {}: its scene: {e}", path.display()))?;
    let surfaces = explicit_fe::SavedSurfaces {
        roller: Some(theirs.roller()),
        wall: Some(theirs.wall()),
    };
    let report = s
        .start_from(&saved, surfaces)
        .map_err(|e| format!("run.start_from: {}: {e}", path.display()))?;
    // A state that covers less than half of the window is no start: the nearest saved cells
    // stand for too much of it (a gap of 2.5 mm from 1 mm's state: 55 % outside, and the
    // first remap failed).
    let cells = report.located + report.nearest;
    if 2 * report.nearest > cells {
        return Err(format!(
            "run.start_from: {} covers only {} of this window's {cells} points ({} lie outside its mesh): start from rest or from a state closer to this scene",
            path.display(),
            report.located,
            report.nearest
        ));
    }
    let title = theirs.title;
    Ok(Started {
        file: path.display().to_string(),
        title,
        report,
    })
}

#[cfg(test)]
mod tests {
    use super::{keep_fields, row_steps, FieldChange, FieldSnap};

    /// Two elements of 1 and 3 kg/m: a window of 4 (round numbers, exact in binary).
    const MASS: [f64; 2] = [1.0, 3.0];

    fn snap(passed: f64, b: f64, p: f64) -> FieldSnap {
        FieldSnap {
            mass_passed: passed,
            held: 4.0,
            b: vec![b, b + 0.1],
            p: vec![p, 2.0 * p],
        }
    }

    #[test]
    fn the_fields_are_compared_over_one_transit_back() {
        let mut fields = Vec::new();
        for k in 0..12 {
            keep_fields(&mut fields, snap(k as f64, 0.5, 1e6));
        }
        // Passed 11, a transit of 4: the latest snapshot at or before 7 first.
        assert_eq!(fields.first().unwrap().mass_passed, 7.0);
        assert_eq!(fields.len(), 5);
        // The change is the mass-weighted RMS: B up 0.02 everywhere, the mean stress 3 %.
        let old = fields.first().unwrap();
        let now = snap(11.0, 0.52, 1.03e6);
        let c = FieldChange::between(old, &now, &MASS);
        assert!(c.over_kg_per_m == 4.0 && c.transit_kg_per_m == 4.0, "{c:?}");
        assert!((c.b_rms - 0.02).abs() < 1e-12, "{c:?}");
        assert!((c.p_rms - 0.03 / 1.03).abs() < 1e-12, "{c:?}");
        assert!(c.steady(0.05, 0.03));
        assert!(!c.steady(0.02, 0.03) && !c.steady(0.05, 0.01));
        // Less than a transit back is not enough, however still.
        let short = FieldChange::between(&snap(8.0, 0.52, 1.03e6), &now, &MASS);
        assert!(!short.steady(0.05, 0.03), "{short:?}");
    }

    #[test]
    fn row_steps_tell_an_alternation_from_a_gradient() {
        // A linear field: steps of its slope times the spacing, no oscillation.
        let lin: Vec<f64> = (0..20).map(|j| 0.3 + 0.01 * j as f64).collect();
        let (m, x, o) = row_steps(&lin);
        assert!((m - 0.01).abs() < 1e-12 && (x - 0.01).abs() < 1e-12 && o < 1e-12);
        // An alternation of amplitude 0.005 on it: steps of 0.01 ± 0.01, oscillation 0.005.
        let alt: Vec<f64> = lin
            .iter()
            .enumerate()
            .map(|(j, v)| v + if j % 2 == 0 { 0.005 } else { -0.005 })
            .collect();
        let (m, x, o) = row_steps(&alt);
        assert!((o - 0.005).abs() < 1e-12, "{o}");
        assert!((x - 0.02).abs() < 1e-12 && m > 0.009, "{m} {x}");
        assert!(row_steps(&[1.0, 2.0]).0.is_nan());
    }
}
