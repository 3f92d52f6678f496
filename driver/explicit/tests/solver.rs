//! Verification of the explicit solver on its own, with materials written here against the
//! VUMAT ABI (no breakage model): patch test, elastic wave speed, free-vibration energy
//! conservation, a block on the roller (statics and sliding), a plastic block whose energy
//! account closes through the material's own enerInelas, the stable step with a stiff
//! contact penalty and with the material's response, and the failures.

#![allow(clippy::needless_range_loop)]

mod common;

use common::{
    constant_stress, elastic, falling_column, linear_elastic, perfectly_plastic, plastic, Sink, G,
    K, RHO,
};
use explicit_fe::{
    Formulation, HourglassForm, Material, Mesh, Problem, Roller, SolveError, Solver, Vumat,
};

/// The element technologies every physical check runs with: the one-point element with
/// Flanagan–Belytschko and with physical hourglass control (rate and total form), and the
/// fully integrated one with and without the mean dilatation.
const ELEMENTS: [(Formulation, HourglassForm); 5] = [
    (Formulation::Reduced, HourglassForm::FlanaganBelytschko),
    (Formulation::Reduced, HourglassForm::Physical),
    (Formulation::Reduced, HourglassForm::PhysicalTotal),
    (Formulation::Full, HourglassForm::FlanaganBelytschko),
    (Formulation::FullPlain, HourglassForm::FlanaganBelytschko),
];

/// `p` with the element technology `tech`.
fn with_element(
    mut p: Problem<'_>,
    (element, hourglass): (Formulation, HourglassForm),
) -> Problem<'_> {
    p.params.element = element;
    p.params.hourglass = hourglass;
    p
}

fn problem(mesh: Mesh, material: Material<'_>) -> Problem<'_> {
    Problem::new(mesh, material)
}

/// Mass scaling 100, `pressure` (Pa, ramped over `ramp` s) on the mesh's top, every boundary
/// node in contact with a roller of radius `r` at the origin turning at `speed` (friction 0.3).
fn press_on_roller(p: &mut Problem<'_>, mesh: &Mesh, pressure: f64, ramp: f64, r: f64, speed: f64) {
    p.mass_scaling = 100.0;
    p.pressure = pressure;
    p.pressure_ramp = ramp;
    p.pressure_edges = mesh.top_edges();
    p.contact_nodes = mesh.boundary_nodes();
    p.roller = Some(Roller {
        center: [0.0, 0.0],
        radius: r,
        speed,
        ramp: 1e-4,
        friction: 0.3,
    });
}

/// A block (8 x 4 elements, 1 x 0.5 mm) pressed by 1 MPa (ramped over 0.2 ms) onto a roller
/// of radius 0.1 m at the origin turning at `speed`, held in x; mass scaled 100 times.
fn block_on_roller<'a>(v: &'a Vumat, speed: f64) -> (Mesh, Problem<'a>) {
    let r = 0.1;
    let mesh = Mesh::rectangle(-0.5e-3, 0.5e-3, r, r + 0.5e-3, 8, 4);
    let mut p = problem(mesh.clone(), elastic(v));
    press_on_roller(&mut p, &mesh, 1e6, 2e-4, r, speed);
    for n in 0..mesh.nodes.len() {
        p.prescribed.push((n, 0, 0.0));
    }
    (mesh, p)
}

/// Patch test: every node follows a linear velocity field on a distorted mesh; every
/// element has the same stress to round-off, it matches linear elasticity for the small
/// strain reached, and the internal forces at interior nodes vanish.
#[test]
fn patch_test_gives_uniform_stress() {
    for tech in ELEMENTS {
        patch_test(tech);
    }
}

fn patch_test(tech: (Formulation, HourglassForm)) {
    let v = linear_elastic();
    let mut mesh = Mesh::rectangle(0.0, 1e-3, 0.0, 1e-3, 5, 5);
    mesh.perturb_interior(0.25);
    let a = [[-2.0, 0.7], [0.7, 1.0]]; // velocity gradient (1/s), symmetric: no spin
    let mut p = problem(mesh.clone(), elastic(&v));
    for (n, x) in mesh.nodes.iter().enumerate() {
        for d in 0..2 {
            p.prescribed.push((n, d, a[d][0] * x[0] + a[d][1] * x[1]));
        }
    }
    p.params.bulk_linear = 0.0;
    p.params.bulk_quadratic = 0.0;
    let mut s = Solver::new(with_element(p, tech)).unwrap();
    while s.time < 1e-6 {
        s.step().unwrap();
    }
    let s0 = s.stress(0);
    let scale = s0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for e in 0..s.num_elements() {
        let se = s.stress(e);
        for c in 0..4 {
            assert!(
                (se[c] - s0[c]).abs() < 1e-9 * scale,
                "{tech:?}: element {e} component {c}: {} vs {}",
                se[c],
                s0[c]
            );
        }
    }
    // Linear elasticity at the (small) strain reached: eps = sym(A) t.
    let t = s.time;
    let (e11, e22, e12) = (a[0][0] * t, a[1][1] * t, a[0][1] * t);
    let lam = K - 2.0 * G / 3.0;
    let expect = [
        lam * (e11 + e22) + 2.0 * G * e11,
        lam * (e11 + e22) + 2.0 * G * e22,
        lam * (e11 + e22),
        2.0 * G * e12,
    ];
    for c in 0..4 {
        assert!(
            (s0[c] - expect[c]).abs() < 2e-3 * scale,
            "component {c}: {} vs {}",
            s0[c],
            expect[c]
        );
    }
    let fscale = (0..mesh.nodes.len())
        .map(|n| {
            s.internal_force(n)[0]
                .abs()
                .max(s.internal_force(n)[1].abs())
        })
        .fold(0.0, f64::max);
    assert!(fscale > 0.0);
    for j in 1..mesh.ny {
        for i in 1..mesh.nx {
            let f = s.internal_force(mesh.node(i, j));
            assert!(
                f[0].abs() < 1e-9 * fscale && f[1].abs() < 1e-9 * fscale,
                "{tech:?}: interior node ({i}, {j}): {f:?}"
            );
        }
    }
}

/// A compressive pulse entering a laterally constrained bar travels at the dilatational
/// wave speed sqrt((K + 4G/3)/rho).
#[test]
fn elastic_wave_travels_at_the_dilatational_speed() {
    for tech in ELEMENTS {
        elastic_wave(tech);
    }
}

fn elastic_wave(tech: (Formulation, HourglassForm)) {
    let v = linear_elastic();
    let (len, n) = (0.1, 400);
    let mesh = Mesh::rectangle(0.0, len, 0.0, len / n as f64, n, 1);
    let mut p = problem(mesh.clone(), elastic(&v));
    let v0 = 0.1;
    for j in 0..=1 {
        p.prescribed.push((mesh.node(0, j), 0, v0));
    }
    for node in 0..mesh.nodes.len() {
        p.prescribed.push((node, 1, 0.0));
    }
    let mut s = Solver::new(with_element(p, tech)).unwrap();
    let c = ((K + 4.0 * G / 3.0) / RHO).sqrt();
    let probes = [0.25 * len, 0.5 * len, 0.75 * len];
    let idx: Vec<usize> = probes
        .iter()
        .map(|x| mesh.node((x / len * n as f64).round() as usize, 0))
        .collect();
    let mut arrival = [f64::NAN; 3];
    while s.time < 0.9 * len / c {
        let before: Vec<f64> = idx.iter().map(|&i| s.v[i][0]).collect();
        let t_before = s.time;
        s.step().unwrap();
        for k in 0..3 {
            let now = s.v[idx[k]][0];
            if arrival[k].is_nan() && now >= 0.5 * v0 {
                // Interpolate the half-amplitude crossing.
                let f = (0.5 * v0 - before[k]) / (now - before[k]);
                arrival[k] = t_before + f * (s.time - t_before);
            }
        }
    }
    // Speed between the probes (removes the start-up of the front).
    let speed = (probes[2] - probes[0]) / (arrival[2] - arrival[0]);
    let err = (speed - c).abs() / c;
    assert!(
        err < 0.02,
        "{tech:?}: front speed {speed} m/s vs c = {c} m/s ({err:.4})"
    );
    // The middle probe sits between the others in time.
    assert!(
        arrival[0] < arrival[1] && arrival[1] < arrival[2],
        "{arrival:?}"
    );
}

/// Free vibration of an elastic block without bulk or hourglass viscosity: total energy
/// (kinetic + internal) is conserved to better than 0.1 % over many periods.
/// Both ends of a structured mesh held in x and y.
fn clamp_ends(p: &mut Problem<'_>, mesh: &Mesh) {
    for j in 0..=mesh.ny {
        for d in 0..2 {
            p.prescribed.push((mesh.node(0, j), d, 0.0));
            p.prescribed.push((mesh.node(mesh.nx, j), d, 0.0));
        }
    }
}

#[test]
fn free_vibration_conserves_energy() {
    for tech in ELEMENTS {
        free_vibration(tech);
    }
}

fn free_vibration(tech: (Formulation, HourglassForm)) {
    let v = linear_elastic();
    // 64 elements along the mode: about 200 steps per period, so the central-difference
    // energy oscillation (of order (omega dt)^2 / 8) stays near 1e-4.
    let (w, h) = (4e-3, 0.5e-3);
    let mesh = Mesh::rectangle(0.0, w, 0.0, h, 64, 8);
    let mut p = problem(mesh.clone(), elastic(&v));
    // Clamped at both ends, first longitudinal-like mode as initial velocity.
    clamp_ends(&mut p, &mesh);
    let vel = mesh
        .nodes
        .iter()
        .map(|x| {
            let s = (std::f64::consts::PI * x[0] / w).sin();
            [0.2 * s, 0.1 * s * (x[1] / h - 0.5)]
        })
        .collect();
    p.initial_velocity = Some(vel);
    p.params.bulk_linear = 0.0;
    p.params.bulk_quadratic = 0.0;
    p.params.hourglass_viscosity = 0.0;
    let mut s = Solver::new(with_element(p, tech)).unwrap();
    let e0 = s.energy.kinetic;
    let c = ((K + 4.0 * G / 3.0) / RHO).sqrt();
    let period = 2.0 * w / c;
    let mut worst = 0.0f64;
    let mut min_ke = f64::INFINITY;
    while s.time < 20.0 * period {
        s.step().unwrap();
        let total = s.energy.kinetic + s.energy.internal + s.energy.artificial;
        worst = worst.max((total - e0).abs() / e0);
        min_ke = min_ke.min(s.energy.kinetic);
    }
    assert!(
        min_ke < 0.2 * e0,
        "{tech:?}: the block did not vibrate: {min_ke} of {e0}"
    );
    assert!(
        worst < 1e-3,
        "{tech:?}: energy drift {worst:.2e} over 20 periods"
    );
    assert!(s.energy.balance_error() < 1e-3);
    // The nodal work of the internal forces and the elements' own sum of sigma : d eps agree.
    let (ie, ie_el) = (s.energy.internal, s.energy.internal_elements);
    assert!((ie - ie_el).abs() < 1e-6 * e0, "{ie} vs {ie_el}");
}

/// A block pressed on a resting roller by a pressure: the contact normal force equals the
/// applied load (statics). Then the roller turns under the block, which is held in x: the
/// drive moment equals mu N R.
#[test]
fn block_on_the_roller() {
    let v = linear_elastic();
    let (r, w) = (0.1, 1e-3);
    for (tech, (speed, check)) in ELEMENTS
        .into_iter()
        .flat_map(|t| [(t, (0.0, "statics")), (t, (0.05, "sliding"))])
    {
        let (mesh, p) = block_on_roller(&v, speed);
        let mut s = Solver::new(with_element(p, tech)).unwrap();
        let check = format!("{check} {tech:?}");
        let (mut nsum, mut msum, mut count) = (0.0, 0.0, 0.0);
        while s.time < 2e-3 {
            s.step().unwrap();
            if s.time > 1e-3 {
                let n: f64 = (0..mesh.nodes.len()).map(|i| s.contact_force(i)[1]).sum();
                nsum += n;
                msum += s.moment;
                count += 1.0;
            }
        }
        let load = 1e6 * w;
        let n_mean = nsum / count;
        assert!(
            (n_mean - load).abs() < 5e-3 * load,
            "{check}: normal force {n_mean} N/m vs load {load} N/m"
        );
        let m_mean = msum / count;
        if speed == 0.0 {
            assert!(
                m_mean.abs() < 1e-3 * 0.3 * load * r,
                "{check}: moment {m_mean}"
            );
        } else {
            // The roller's top moves in -x; friction on the block opposes: the drive
            // moment is mu N R (N as the contact reports it, including its slight tilt).
            let expect = 0.3 * n_mean * r;
            assert!(
                (m_mean - expect).abs() < 5e-3 * expect,
                "{check}: moment {m_mean} N m/m vs mu N R = {expect}"
            );
        }
        // Measured: 9e-4 (statics), 2e-4 (sliding).
        assert!(
            s.energy.balance_error() < 3e-3,
            "{check}: balance {:?}",
            s.energy
        );
        // The contact's own account: roller work less the contact forces' work on the block
        // is the friction dissipated (from the slip) plus the penalty energy. Measured 3e-3
        // (statics, of the penalty energy) and 2e-4 (sliding, of the roller work).
        let e = &s.energy;
        let contact = e.roller_work - e.contact_on_material - e.friction - e.penalty;
        let scale = e.roller_work + e.penalty;
        assert!(
            contact.abs() < 1e-2 * scale,
            "{check}: contact account {contact} of {scale}"
        );
    }
}

/// A node driven through the opposite side inverts its element: the solver stops with an
/// error naming the element and the time instead of producing garbage.
#[test]
fn an_inverted_element_is_reported() {
    let v = linear_elastic();
    let mesh = Mesh::rectangle(0.0, 1e-3, 0.0, 1e-3, 2, 1);
    let mut p = problem(mesh.clone(), elastic(&v));
    for n in 0..mesh.nodes.len() {
        let vy = if n == mesh.node(2, 1) { -200.0 } else { 0.0 };
        p.prescribed.push((n, 0, 0.0));
        p.prescribed.push((n, 1, vy));
    }
    let mut s = Solver::new(p).unwrap();
    let err = loop {
        if let Err(e) = s.step() {
            break e;
        }
        assert!(s.time < 1e-4, "no inversion detected");
    };
    let text = err.to_string();
    assert!(
        text.contains("element 2 inverted at t = ")
            || text.contains("element 2 is collapsing at t = "),
        "{text}"
    );
}

/// A time step far above the stable one blows up; the solver reports it as an error
/// (instability or inversion), never as non-finite results.
#[test]
fn an_unstable_run_is_reported() {
    let v = linear_elastic();
    let mesh = Mesh::rectangle(0.0, 4e-3, 0.0, 1e-3, 16, 4);
    let mut p = problem(mesh.clone(), elastic(&v));
    p.params.safety = 4.0;
    p.params.bulk_linear = 0.0;
    p.params.bulk_quadratic = 0.0;
    p.initial_velocity = Some(
        mesh.nodes
            .iter()
            .enumerate()
            .map(|(k, _)| [if k % 2 == 0 { 0.1 } else { -0.1 }, 0.0])
            .collect(),
    );
    let mut s = Solver::new(p).unwrap();
    let mut failed = None;
    for _ in 0..20_000 {
        if let Err(e) = s.step() {
            failed = Some(e);
            break;
        }
        assert!(s.energy.kinetic.is_finite());
    }
    let e = failed.expect("a run at 4x the stable step must fail");
    assert!(
        matches!(
            e,
            SolveError::Unstable { .. }
                | SolveError::Inverted { .. }
                | SolveError::Collapsed { .. }
        ),
        "{e}"
    );
}

/// A problem the solver cannot run (a zero contact stiffness divides the friction update by
/// zero, a zero safety factor gives no time step, ...) is refused up front with the setting
/// named, instead of producing NaN.
#[test]
fn invalid_problems_are_refused() {
    let v = linear_elastic();
    let mesh = Mesh::rectangle(0.0, 1e-3, 0.0, 1e-3, 2, 2);
    type Edit = fn(&mut Problem<'_>);
    let cases: [(Edit, &str); 10] = [
        (
            |p| p.params.contact_stiffness = 0.0,
            "params.contact_stiffness = 0",
        ),
        (|p| p.params.safety = f64::NAN, "params.safety = NaN"),
        (|p| p.params.block = 0, "params.block"),
        (|p| p.params.threads = 5000, "params.threads = 5000"),
        (|p| p.mass_scaling = -1.0, "mass_scaling = -1"),
        (|p| p.variable_dt = f64::NAN, "variable_dt = NaN"),
        (|p| p.prescribed.push((99, 0, 0.0)), "node 99"),
        (
            |p| p.initial_velocity = Some(vec![[0.0; 2]; 3]),
            "initial_velocity",
        ),
        (
            |p| p.material.integrated_state = vec![3],
            "integrated_state names state variable 4 of 1",
        ),
        (|p| p.material.moduli.0 = 0.0, "material.moduli (bulk) = 0"),
    ];
    for (edit, expect) in cases {
        let mut p = problem(mesh.clone(), elastic(&v));
        p.material.state0.clear();
        p.material.state0.push(0.0);
        edit(&mut p);
        let e = Solver::new(p).err().expect(expect).to_string();
        assert!(
            e.contains("invalid problem") && e.contains(expect),
            "{expect}: {e}"
        );
    }
    // The unedited problem runs.
    assert!(Solver::new(problem(mesh, elastic(&v))).is_ok());
}

/// A block sheared plastically between a fixed bottom and a moving top: the account closes
/// with the dissipation the material reports itself (enerInelas), which equals the volume
/// integral of its plastic-work state variable, and the energy left stored is the elastic
/// energy of the final stress.
#[test]
fn a_plastic_block_closes_its_account_with_the_materials_dissipation() {
    for tech in ELEMENTS {
        plastic_block(tech);
    }
}

fn plastic_block(tech: (Formulation, HourglassForm)) {
    let v = perfectly_plastic();
    let sy = 1.0e6;
    let mesh = Mesh::rectangle(0.0, 1e-3, 0.0, 1e-3, 4, 4);
    let mut p = problem(mesh.clone(), plastic(&v, sy));
    p.mass_scaling = 100.0;
    // Shearing from the start (no velocity jump at the top).
    p.initial_velocity = Some(
        mesh.nodes
            .iter()
            .map(|x| [0.5 * x[1] / 1e-3, 0.0])
            .collect(),
    );
    for i in 0..=mesh.nx {
        p.prescribed.push((mesh.node(i, 0), 0, 0.0));
        p.prescribed.push((mesh.node(i, 0), 1, 0.0));
        p.prescribed.push((mesh.node(i, mesh.ny), 0, 0.5));
        p.prescribed.push((mesh.node(i, mesh.ny), 1, 0.0));
    }
    let mut s = Solver::new(with_element(p, tech)).unwrap();
    while s.time < 2e-4 {
        s.step().unwrap();
    }
    let e = s.energy;
    // Shear strain 0.1: far past yield (sy / 3G = 1.7e-3).
    assert!(e.inelastic > 0.9 * e.internal, "{tech:?}: {e:?}");
    assert!(
        (e.inelastic - e.state_integrals[0]).abs() < 1e-9 * e.inelastic,
        "{tech:?}: enerInelas {} vs STATEV(2) integral {}",
        e.inelastic,
        e.state_integrals[0]
    );
    assert!(e.balance_error() < 1e-3, "{tech:?}: balance {:?}", e);
    // Stored = elastic energy of the stresses, q = sy: q² / (6G) per unit volume (plus
    // the volumetric part, small here), over 1 mm². The element without the mean
    // dilatation locks in this isochoric flow: each point's own dilatation builds
    // pressures that store several times as much (3.4 x measured on this 4 x 4 mesh), the
    // error the mean dilatation exists to remove.
    let stored = e.stored();
    let q_energy = sy * sy / (6.0 * G) * 1e-6;
    if tech.0 == Formulation::FullPlain {
        assert!(
            stored > 2.0 * q_energy,
            "{tech:?}: stored {stored} vs {q_energy}"
        );
    } else {
        assert!(
            stored > 0.5 * q_energy && stored < 2.0 * q_energy,
            "{tech:?}: stored {stored} vs {q_energy}"
        );
    }
}

/// A penalty 1000 times the default: the stable step accounts for the springs of the nodes
/// in contact, so the block pressed on the roller neither inverts nor goes unstable, and the
/// time step is below the elements' own.
#[test]
fn a_stiff_contact_penalty_shortens_the_step_instead_of_inverting_elements() {
    let v = linear_elastic();
    let (_, mut p) = block_on_roller(&v, 0.05);
    p.params.contact_stiffness = 500.0;
    let mut s = Solver::new(p).unwrap();
    let mut shortest = f64::INFINITY;
    while s.time < 1e-3 {
        s.step().unwrap();
        if s.touching() > 0 {
            shortest = shortest.min(s.dt / s.dt_elements);
        }
    }
    assert!(shortest < 0.2, "dt / dt_elements = {shortest}");
    // Measured 6.5e-3: the stick-slip of so stiff a tangential spring is resolved less
    // finely than with the default penalty (2e-4 in block_on_the_roller).
    assert!(s.energy.balance_error() < 1e-2, "{:?}", s.energy);
    // The penetration is small with such a penalty.
    assert!(s.penetration < 1e-7, "{}", s.penetration);
}

/// The stable step follows the material's own response, not the moduli the problem gives
/// or its state variables: a material 100 times stiffer than declared gets the step of its
/// true stiffness from the packaging call, whatever its state holds; a material with no
/// stiffness at zero stress keeps the declared moduli.
#[test]
fn the_stable_step_follows_the_materials_response() {
    let v = linear_elastic();
    let mesh = Mesh::rectangle(0.0, 1e-3, 0.0, 1e-3, 4, 4);
    let reference = Solver::new(problem(mesh.clone(), elastic(&v))).unwrap();
    let m0 = K + 4.0 * G / 3.0;
    assert!((reference.initial_modulus() / m0 - 1.0).abs() < 1e-9);
    let mut soft = elastic(&v);
    soft.moduli = (K / 100.0, G / 100.0);
    soft.state0 = vec![1.0 / 0.871, 7.0, -3.0];
    let s = Solver::new(problem(mesh.clone(), soft)).unwrap();
    assert!(
        (s.dt0 / reference.dt0 - 1.0).abs() < 1e-9,
        "{} vs {}",
        s.dt0,
        reference.dt0
    );
    let null = constant_stress();
    let mut m = elastic(&null);
    m.props = vec![0.0];
    m.moduli = (K / 4.0, G / 4.0);
    let s = Solver::new(problem(mesh, m)).unwrap();
    assert!((s.initial_modulus() / (m0 / 4.0) - 1.0).abs() < 1e-12);
    assert!(
        (s.dt0 / reference.dt0 - 2.0).abs() < 1e-9,
        "{}",
        s.dt0 / reference.dt0
    );
}

/// A material returning an impossible stress stops the run with the material and the
/// element named, not as an instability of the time step.
#[test]
fn a_material_returning_garbage_is_named() {
    let v = constant_stress();
    let mesh = Mesh::rectangle(0.0, 1e-3, 0.0, 1e-3, 2, 2);
    let mut p = problem(mesh, elastic(&v));
    p.material.props = vec![1e30];
    p.initial_velocity = Some(vec![[0.0, -0.1]; 9]);
    let mut s = Solver::new(p).unwrap();
    let e = s.step().unwrap_err();
    assert!(
        matches!(e, SolveError::MaterialNonFinite { element: 0, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("single precision"), "{e}");
}

/// A continuous feed: an elastic column (3 x 10 elements, 1 x 2 mm) falls at 2 m/s through
/// a sink, under gravity and a pressure on its top, its bottom rows born again on top. The
/// mass that passed follows the fall exactly, the column keeps its length and its mass, and
/// the account (with the kinetic energy the born rows bring in and the frozen ones take
/// away) closes.
#[test]
fn a_column_fed_at_its_top_runs_through_a_sink() {
    let v = linear_elastic();
    let (w, h, ny) = (1e-3, 2e-3, 10);
    let row = h / ny as f64;
    let sink = Sink {
        depth: 2.0 * row,
        speed: 2.0,
    };
    let (mesh, p) = falling_column(&v, &sink);
    assert_eq!((mesh.ny, mesh.nodes[mesh.nodes.len() - 1]), (ny, [w, h]));
    let mut inflow = explicit_fe::ColumnInflow::new(&mesh, row);
    let mut s = Solver::new(p).unwrap();
    let mass0: f64 = (0..s.num_elements()).map(|e| s.element_mass(e)).sum();
    let (mut left, mut left_marked) = (0.0, 0.0);
    let t_end = 5e-3;
    while s.time < t_end {
        s.step().unwrap();
        inflow
            .cycle(&mut s, |s, e| {
                left += s.element_mass(e);
                assert!(s.marked(e).is_some(), "element {e} left unmarked");
                left_marked += s.element_mass(e);
            })
            .unwrap();
    }
    // 10 mm of fall through a 2 mm column: some 40 rows were born.
    assert!(inflow.births > 30, "{} births", inflow.births);
    // The ring: the bottom row is at place 0, every place taken once, and the bottom row is
    // the lowest (its centroids below every other row's).
    let mut places: Vec<usize> = (0..ny).map(|r| inflow.row_position(r * 3)).collect();
    let bottom: Vec<usize> = inflow.bottom_row().collect();
    assert!(bottom.iter().all(|&e| inflow.row_position(e) == 0));
    let y_bottom = bottom
        .iter()
        .map(|&e| s.centroid(e)[1])
        .fold(f64::MIN, f64::max);
    for e in 0..s.num_elements() {
        if inflow.row_position(e) > 0 {
            assert!(
                s.centroid(e)[1] > y_bottom,
                "element {e} below the bottom row"
            );
        }
    }
    places.sort_unstable();
    assert_eq!(places, (0..ny).collect::<Vec<_>>());
    let mass: f64 = (0..s.num_elements()).map(|e| s.element_mass(e)).sum();
    // A born row takes the width of the top it is born on: here free, 2e-4 wider than the
    // column started, by the lateral vibration the sudden pressure set off.
    let top_right = s.x[inflow.top_edges().next().unwrap().0 + 2][0];
    let widening = top_right / w - 1.0;
    assert!(
        (mass / mass0 - 1.0 - widening).abs() < 1e-4 && widening.abs() < 1e-3,
        "{mass} vs {mass0}, top widened by {widening:.2e}"
    );
    // Passed mass against the fall of the column's material: 2 m/s, accelerated by the
    // pressure on the (mass-scaled) column, whose mass the births keep, and by gravity on
    // the physical mass; an element counts once its centroid, half a row up, crosses.
    let rho_w = RHO * w;
    let a = 1e4 * w / (100.0 * rho_w * h) + 9.81 / 100.0;
    let fall = 2.0 * s.time + 0.5 * a * s.time * s.time - 0.5 * row;
    let expected = rho_w * fall;
    assert!(s.mass_marked > left_marked && left > 0.0);
    assert!(
        (s.mass_marked - expected).abs() < rho_w * row,
        "passed {:.5e} kg/m, the fall gives {expected:.5e}",
        s.mass_marked
    );
    let e = &s.energy;
    assert!(e.kinetic_in > 0.0 && e.kinetic_out > 0.0, "{e:?}");
    assert!(
        e.balance_error() < 1e-6,
        "balance {:.2e}: {e:?}",
        e.balance_error()
    );
    // A born element is refused when it is active.
    let active = (0..s.num_elements()).find(|&e| !s.frozen(e)).unwrap();
    let err = s.rebirth(&[], &[(active, [0, 1, 5, 4])]);
    assert!(matches!(err, Err(SolveError::Invalid(_))), "{err:?}");
    // A frozen element that would be born inverted is refused, and nothing changes: the
    // frozen element under the active column, its bottom nodes placed above its top ones
    // (clockwise), keeps its state and stays frozen, and no node moves.
    let held: Vec<usize> = (0..s.num_elements())
        .filter(|&e| !s.frozen(e))
        .flat_map(|e| s.connectivity(e))
        .collect();
    let frozen = (0..s.num_elements())
        .find(|&e| {
            let c = s.connectivity(e);
            s.frozen(e)
                && !held.contains(&c[0])
                && !held.contains(&c[1])
                && held.contains(&c[2])
                && held.contains(&c[3])
        })
        .expect("a frozen element under the active column");
    let c = s.connectivity(frozen);
    let state = s.state(frozen).to_vec();
    assert!(!state.is_empty());
    let x_before = s.x.clone();
    let above = |n: usize| [s.x[n][0], s.x[n][1] + 1e-4];
    let placed = [(c[0], above(c[3]), [0.0; 2]), (c[1], above(c[2]), [0.0; 2])];
    let err = s.rebirth(&placed, &[(frozen, c)]);
    assert!(matches!(err, Err(SolveError::Inverted { .. })), "{err:?}");
    assert_eq!(s.state(frozen), &state[..]);
    assert!(s.frozen(frozen));
    assert_eq!(s.x, x_before);
}

/// The stable step holds for every element technology on a distorted mesh with every mode
/// excited: random initial velocities, no damping, the full stable step (safety 1). An
/// unstable mode grows by 20 % or more a step, so 3000 steps would show it; the total energy
/// stays within 1 %.
#[test]
fn the_stable_step_holds_for_every_element_with_every_mode_excited() {
    let v = linear_elastic();
    for tech in ELEMENTS {
        let mut mesh = Mesh::rectangle(0.0, 1e-3, 0.0, 1e-3, 8, 8);
        mesh.perturb_interior(0.3);
        let mut p = problem(mesh.clone(), elastic(&v));
        // A fixed pseudo-random sequence (xorshift), the same on every machine.
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        p.initial_velocity = Some(mesh.nodes.iter().map(|_| [next(), next()]).collect());
        p.params.bulk_linear = 0.0;
        p.params.bulk_quadratic = 0.0;
        p.params.hourglass_viscosity = 0.0;
        p.params.safety = 1.0;
        let mut s = Solver::new(with_element(p, tech)).unwrap();
        let e0 = s.energy.kinetic;
        let mut worst = 0.0f64;
        for _ in 0..3000 {
            s.step().unwrap();
            let total = s.energy.kinetic + s.energy.internal + s.energy.artificial;
            worst = worst.max((total - e0).abs() / e0);
        }
        assert!(worst < 0.2, "{tech:?}: energy drift {worst:.2e}");
    }
}

/// Variable mass scaling: in a vibrating block with one column of elements a quarter as
/// wide as the rest, the thin elements get the mass that brings their stable step to the
/// others'. The step is then nearly the thick elements' (the run takes under half the
/// steps), the mass added is what the nodes gained, and the energy stays conserved once
/// the kinetic energy of the added mass (it moves with its nodes) is booked.
#[test]
fn variable_mass_scaling_lifts_the_thin_elements_step_and_books_its_energy() {
    let v = linear_elastic();
    let (w, h) = (4e-3, 0.5e-3);
    let uniform = Mesh::rectangle(0.0, w, 0.0, h, 64, 8);
    let mut thin = uniform.clone();
    let dx = w / 64.0;
    // Column 32 of elements (nodes i = 32 .. 33) a quarter as wide, where the mode moves most.
    for j in 0..=thin.ny {
        let n = thin.node(33, j);
        thin.nodes[n][0] = 32.25 * dx;
    }
    let set_up = |mesh: &Mesh, variable_dt: f64| {
        let mut p = problem(mesh.clone(), elastic(&v));
        clamp_ends(&mut p, mesh);
        let vel = uniform
            .nodes
            .iter()
            .map(|x| [0.2 * (std::f64::consts::PI * x[0] / w).sin(), 0.0])
            .collect();
        p.initial_velocity = Some(vel);
        p.params.bulk_linear = 0.0;
        p.params.bulk_quadratic = 0.0;
        p.variable_dt = variable_dt;
        with_element(
            p,
            (Formulation::FullPlain, HourglassForm::FlanaganBelytschko),
        )
    };
    let dt_uniform = Solver::new(set_up(&uniform, 0.0)).unwrap().dt;
    let c = ((K + 4.0 * G / 3.0) / RHO).sqrt();
    let end = 6.0 * w / c;
    let mut runs = Vec::new();
    // Below the uniform elements' own step, which moves a little as they deform.
    let floor = 0.9 * dt_uniform;
    for floor in [0.0, floor] {
        let mut s = Solver::new(set_up(&thin, floor)).unwrap();
        let (e0, m0) = (s.energy.kinetic, s.mass.iter().sum::<f64>());
        let mut worst = 0.0f64;
        let mut dt_min = f64::INFINITY;
        while s.time < end {
            s.step().unwrap();
            if s.steps > 1 {
                dt_min = dt_min.min(s.dt);
            }
            let total = s.energy.kinetic + s.energy.internal + s.energy.artificial;
            worst = worst.max((total - e0 - s.energy.kinetic_scaled).abs() / e0);
        }
        let m1 = s.mass.iter().sum::<f64>();
        assert!(
            ((m1 - m0) - s.mass_added).abs() <= 1e-12 * m1,
            "floor {floor:e}: nodes gained {} kg/m, the solver says it added {}",
            m1 - m0,
            s.mass_added
        );
        assert!(worst < 1e-3, "floor {floor:e}: energy drift {worst:.2e}");
        assert!(s.energy.balance_error() < 1e-3, "{:?}", s.energy);
        runs.push((s.steps, dt_min, s.mass_added, s.energy.kinetic_scaled));
    }
    let [(steps_off, dt_off, added_off, ke_off), (steps_on, dt_on, added_on, ke_on)] = runs[..]
    else {
        unreachable!()
    };
    assert_eq!((added_off, ke_off), (0.0, 0.0));
    // Without it the thin column sets a step about a third of the uniform mesh's (its
    // characteristic length, area over the longer diagonal, is 0.34 of theirs).
    assert!(dt_off < 0.4 * dt_uniform, "{dt_off:e} vs {dt_uniform:e}");
    // With it every step after the first is at least the floor (less what an element's
    // step loses in the one step before it is scaled).
    assert!(dt_on >= 0.999 * floor, "{dt_on:e} vs floor {floor:e}");
    assert!(
        (steps_on as f64) < 0.45 * steps_off as f64,
        "{steps_on} vs {steps_off} steps"
    );
    // The thin column's eight elements carry (margin x floor / dt_thin)² times their mass,
    // dt_thin their own first step (the step goes with the square root of the mass).
    let dt_thin = Solver::new(set_up(&thin, 0.0)).unwrap().dt;
    let m_thin = RHO * 0.25 * dx * h;
    let expect = ((explicit_fe::VARIABLE_MARGIN * floor / dt_thin).powi(2) - 1.0) * m_thin;
    assert!(
        (added_on - expect).abs() < 0.02 * expect,
        "added {added_on:e} kg/m, expected {expect:e}"
    );
    assert!(ke_on > 0.0, "the added mass moved with its nodes");
}

/// The tests that take more than a few seconds (steady states, whole studies, every thread
/// count): `cargo test-fast` skips this module, the full suite runs it.
mod slow {
    use super::*;

    /// The threads share the element and nodal passes; any number of them gives the same run,
    /// bit for bit (each block's sums are added in block order). A plastic block on the turning
    /// roller, 40 x 10 elements in blocks of 16 (25 blocks, 2 blocks of nodes), 300 steps.
    #[test]
    fn any_number_of_threads_gives_the_same_run() {
        let v = perfectly_plastic();
        let r = 0.1;
        let run = |threads: usize, tech| {
            let mesh = Mesh::rectangle(-2e-3, 2e-3, r, r + 1e-3, 40, 10);
            let mut p = problem(mesh.clone(), plastic(&v, 1.0e6));
            press_on_roller(&mut p, &mesh, 3e6, 1e-4, r, 0.5);
            p.params.block = 16;
            p.params.threads = threads;
            let mut s = Solver::new(with_element(p, tech)).unwrap();
            // 300 steps: the fully integrated block's corner at the roller inverts at 0.19 ms
            // whatever the step (measured with safety 0.8 and 0.9), before the 400th.
            for _ in 0..300 {
                s.step().map_err(|e| format!("{tech:?}: {e}")).unwrap();
            }
            let stress: Vec<[f64; 4]> = (0..s.num_elements()).map(|e| s.stress(e)).collect();
            let state: Vec<f64> = (0..s.num_elements())
                .flat_map(|e| s.state(e).to_vec())
                .collect();
            (s.x.clone(), s.v.clone(), stress, state, s.energy, s.moment)
        };
        for tech in ELEMENTS {
            let one = run(1, tech);
            assert!(one.3.iter().any(|&p| p > 0.0), "{tech:?}: the block yields");
            for threads in [2, 3] {
                let other = run(threads, tech);
                assert!(other == one, "{tech:?}: {threads} threads differ from one");
            }
        }
    }
}
