//! Verification of the explicit solver (MILL.md, "How we know it is right"): patch test,
//! elastic wave speed, free-vibration energy conservation, uniaxial-strain compression
//! against the material-point driver, and a block on the roller (statics and sliding).

#![allow(clippy::needless_range_loop)]

use breakage_driver::mill::mesh::Mesh;
use breakage_driver::mill::solver::{Material, Problem, Roller, Solver, SolverParams};
use breakage_driver::mill::vumat::Vumat;

const K: f64 = 3.0e8;
const G: f64 = 2.0e8;
const RHO: f64 = 1590.0;

fn elastic(v: &Vumat) -> Material<'_> {
    Material {
        vumat: v,
        props: vec![K, G],
        state0: vec![0.0],
        wave_modulus: K + 4.0 * G / 3.0,
        breakage_theta: None,
        density: RHO,
    }
}

fn problem(mesh: Mesh, material: Material<'_>) -> Problem<'_> {
    Problem {
        mesh,
        material,
        mass_scaling: 1.0,
        target_dt: 0.0,
        gravity: [0.0, 0.0],
        prescribed: Vec::new(),
        pressure_edges: Vec::new(),
        pressure: 0.0,
        pressure_ramp: 0.0,
        roller: None,
        wall: None,
        contact_nodes: Vec::new(),
        freeze_below: None,
        initial_velocity: None,
        params: SolverParams::default(),
    }
}

/// Patch test: every node follows a linear velocity field on a distorted mesh; every
/// element has the same stress to round-off, it matches linear elasticity for the small
/// strain reached, and the internal forces at interior nodes vanish.
#[test]
fn patch_test_gives_uniform_stress() {
    let v = Vumat::linear_elastic();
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
    let mut s = Solver::new(p).unwrap();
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
                "element {e} component {c}: {} vs {}",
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
                "interior node ({i}, {j}): {f:?}"
            );
        }
    }
}

/// A compressive pulse entering a laterally constrained bar travels at the dilatational
/// wave speed sqrt((K + 4G/3)/rho).
#[test]
fn elastic_wave_travels_at_the_dilatational_speed() {
    let v = Vumat::linear_elastic();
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
    let mut s = Solver::new(p).unwrap();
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
        "front speed {speed} m/s vs c = {c} m/s ({err:.4})"
    );
    // The middle probe sits between the others in time.
    assert!(
        arrival[0] < arrival[1] && arrival[1] < arrival[2],
        "{arrival:?}"
    );
}

/// Free vibration of an elastic block without bulk or hourglass viscosity: total energy
/// (kinetic + internal) is conserved to better than 0.1 % over many periods.
#[test]
fn free_vibration_conserves_energy() {
    let v = Vumat::linear_elastic();
    // 64 elements along the mode: about 200 steps per period, so the central-difference
    // energy oscillation (of order (omega dt)^2 / 8) stays near 1e-4.
    let (w, h) = (4e-3, 0.5e-3);
    let mesh = Mesh::rectangle(0.0, w, 0.0, h, 64, 8);
    let mut p = problem(mesh.clone(), elastic(&v));
    // Clamped at both ends, first longitudinal-like mode as initial velocity.
    for j in 0..=mesh.ny {
        for d in 0..2 {
            p.prescribed.push((mesh.node(0, j), d, 0.0));
            p.prescribed.push((mesh.node(mesh.nx, j), d, 0.0));
        }
    }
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
    let mut s = Solver::new(p).unwrap();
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
        "the block did not vibrate: {min_ke} of {e0}"
    );
    assert!(worst < 1e-3, "energy drift {worst:.2e} over 20 periods");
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
    let v = Vumat::linear_elastic();
    let r = 0.1;
    let (w, h) = (1e-3, 0.5e-3);
    let mesh = Mesh::rectangle(-0.5 * w, 0.5 * w, r, r + h, 8, 4);
    for (speed, check) in [(0.0, "statics"), (0.05, "sliding")] {
        let mut p = problem(mesh.clone(), elastic(&v));
        p.mass_scaling = 100.0;
        p.pressure = 1e6;
        p.pressure_ramp = 2e-4;
        p.pressure_edges = mesh.top_edges();
        p.contact_nodes = mesh.boundary_nodes();
        p.roller = Some(Roller {
            center: [0.0, 0.0],
            radius: r,
            speed,
            ramp: 1e-4,
            friction: 0.3,
        });
        for n in 0..mesh.nodes.len() {
            p.prescribed.push((n, 0, 0.0));
        }
        let mut s = Solver::new(p).unwrap();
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

/// Uniaxial-strain compression of a block of breakage material, loaded slowly through the
/// solver (log strain 20 %), against the material-point driver's oedometric curve (the
/// UMAT, small increments): axial and lateral stresses and B agree.
#[test]
fn oedometric_block_matches_the_material_point_driver() {
    use breakage_driver::scene::Scene;
    use breakage_driver::umat::Umat;
    let v = Vumat::builtin();
    let grading = breakage::gsd::Grading::mill_feed();
    let theta = grading.grading_index();
    let props = vec![K, G, 3.0e5, 1.3, 70.0, theta];
    let h = 1e-3;
    let mesh = Mesh::rectangle(0.0, 0.5e-3, 0.0, h, 1, 2);
    let material = Material {
        vumat: &v,
        props: props.clone(),
        state0: vec![0.0; 9],
        wave_modulus: K + 4.0 * G / 3.0,
        breakage_theta: Some(theta),
        density: RHO,
    };
    let mut p = problem(mesh.clone(), material);
    let speed = 0.1; // m/s on a 1 mm block: quasi-static (rho c V = 0.1 MPa << p)
    for n in 0..mesh.nodes.len() {
        p.prescribed.push((n, 0, 0.0));
    }
    for i in 0..=1 {
        p.prescribed.push((mesh.node(i, 0), 1, 0.0));
        p.prescribed.push((mesh.node(i, 2), 1, -speed));
    }
    let mut s = Solver::new(p).unwrap();
    // The point driver's curve: axial 11, log strain = the sum of small increments.
    let scene = Scene::from_toml(&format!(
        "[material]\nK = {K}\nG = {G}\nEc = 3.0e5\nM = 1.3\nomega = 70.0\ntheta = {theta}\n\
         [[stage]]\npreset = \"oedometric\"\naxial_strain = 0.2\nincrements = 400\n"
    ))
    .unwrap();
    let (rows, _) =
        breakage_driver::run::run(&scene, &Umat::builtin(), &Default::default(), |_, _| {})
            .unwrap();
    let curve: Vec<(f64, [f64; 3])> = rows
        .iter()
        .map(|r| (-r.strain[0], [-r.stress[0], -r.stress[1], r.statev[0]]))
        .collect();
    let at = |e: f64| -> [f64; 3] {
        let k = curve.partition_point(|c| c.0 < e).clamp(1, curve.len() - 1);
        let (a, b) = (curve[k - 1], curve[k]);
        let f = (e - a.0) / (b.0 - a.0);
        std::array::from_fn(|i| a.1[i] + f * (b.1[i] - a.1[i]))
    };
    let mut worst = [0.0f64; 3];
    let mut checked = 0;
    let p_scale = at(0.2)[0];
    loop {
        s.step().unwrap();
        let top = s.x[mesh.node(0, 2)][1];
        let eps = -(top / h).ln();
        if eps > 0.2 {
            break;
        }
        if s.steps.is_multiple_of(50) && eps > 0.01 {
            let expect = at(eps);
            // Mean over the two elements (the bottom one lags by a wave transit).
            let sy = -0.5 * (s.stress(0)[1] + s.stress(1)[1]);
            let sx = -0.5 * (s.stress(0)[0] + s.stress(1)[0]);
            let b = 0.5 * (s.state(0)[0] + s.state(1)[0]);
            worst[0] = worst[0].max((sy - expect[0]).abs() / p_scale);
            worst[1] = worst[1].max((sx - expect[1]).abs() / p_scale);
            worst[2] = worst[2].max((b - expect[2]).abs());
            checked += 1;
        }
    }
    assert!(checked > 20);
    assert!(at(0.2)[2] > 0.3, "the curve must reach deep crushing");
    assert!(
        // Measured: 1e-4 / 9e-5 / 5e-5.
        worst[0] < 1e-3 && worst[1] < 1e-3 && worst[2] < 5e-4,
        "axial {:.2e}, lateral {:.2e} (of the final axial stress), B {:.2e}",
        worst[0],
        worst[1],
        worst[2]
    );
}

/// A node driven through the opposite side inverts its element: the solver stops with an
/// error naming the element and the time instead of producing garbage.
#[test]
fn an_inverted_element_is_reported() {
    let v = Vumat::linear_elastic();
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
    let v = Vumat::linear_elastic();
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
            breakage_driver::mill::solver::SolveError::Unstable { .. }
                | breakage_driver::mill::solver::SolveError::Inverted { .. }
                | breakage_driver::mill::solver::SolveError::Collapsed { .. }
        ),
        "{e}"
    );
}

/// A problem the solver cannot run (a zero contact stiffness divides the friction update by
/// zero, a zero safety factor gives no time step, ...) is refused up front with the setting
/// named, instead of producing NaN.
#[test]
fn invalid_problems_are_refused() {
    let v = Vumat::linear_elastic();
    let mesh = Mesh::rectangle(0.0, 1e-3, 0.0, 1e-3, 2, 2);
    type Edit = fn(&mut Problem<'_>);
    let cases: [(Edit, &str); 7] = [
        (
            |p| p.params.contact_stiffness = 0.0,
            "params.contact_stiffness = 0",
        ),
        (|p| p.params.safety = f64::NAN, "params.safety = NaN"),
        (|p| p.params.block = 0, "params.block"),
        (|p| p.mass_scaling = -1.0, "mass_scaling = -1"),
        (|p| p.prescribed.push((99, 0, 0.0)), "node 99"),
        (
            |p| p.initial_velocity = Some(vec![[0.0; 2]; 3]),
            "initial_velocity",
        ),
        (
            |p| p.material.breakage_theta = Some(0.9),
            "breakage material",
        ),
    ];
    for (edit, expect) in cases {
        let mut p = problem(mesh.clone(), elastic(&v));
        p.material.state0.clear();
        p.material.state0.push(0.0);
        edit(&mut p);
        if expect == "breakage material" {
            p.material.props.truncate(1);
        }
        let e = Solver::new(p).err().expect(expect).to_string();
        assert!(
            e.contains("invalid problem") && e.contains(expect),
            "{expect}: {e}"
        );
    }
    // The unedited problem runs.
    assert!(Solver::new(problem(mesh, elastic(&v))).is_ok());
}
