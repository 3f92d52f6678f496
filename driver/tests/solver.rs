//! The explicit solver with the breakage material (its own verification is in
//! `driver/explicit/tests/`): uniaxial-strain compression through the solver against the
//! material-point driver.

#![allow(clippy::needless_range_loop)]

use breakage_driver::mill::material::Vumat;
use explicit_fe::{Material, Mesh, Problem, Solver};

const K: f64 = 3.0e8;
const G: f64 = 2.0e8;
const RHO: f64 = 1590.0;

fn problem(mesh: Mesh, material: Material<'_>) -> Problem<'_> {
    Problem::new(mesh, material)
}

/// Uniaxial-strain compression of a block of breakage material, loaded slowly through the
/// solver (log strain 20 %), against the material-point driver's oedometric curve (the
/// UMAT, small increments): axial and lateral stresses and B agree.
#[test]
fn oedometric_block_matches_the_material_point_driver() {
    use breakage_driver::point::material::Umat;
    use breakage_driver::point::scene::Scene;
    let v = Vumat::builtin();
    let grading = breakage::gsd::Grading::mill_feed();
    let theta = grading.grading_index();
    let props = vec![K, G, 3.0e5, 1.3, 70.0, theta];
    let h = 1e-3;
    let mesh = Mesh::rectangle(0.0, 0.5e-3, 0.0, h, 1, 2);
    let material = Material {
        vumat: v.entry(),
        name: "SAND".into(),
        props: props.clone(),
        state0: vec![0.0; 9],
        density: RHO,
        moduli: (K, G),
        integrated_state: Vec::new(),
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
        breakage_driver::point::run::run(&scene, &Umat::builtin(), &Default::default(), |_, _| {})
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
