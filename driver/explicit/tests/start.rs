//! A run started from another run's state on another mesh of the same region
//! ([`Solver::start_from`]): on its own mesh it is that state; on a finer mesh each cell
//! takes the value of the saved cell its centre lies in, within the saved values' bounds and
//! first-order close to the field, with the saved density's mass and a uniform velocity
//! kept; the account starts closed; a state that does not fit, or a solver that has
//! stepped, is refused and the solver left as it was.

#![allow(clippy::needless_range_loop)]

mod common;

use common::{probe, probe_value, G, K, RHO};
use explicit_fe::{Formulation, Material, Mesh, Problem, Saved, SavedSurfaces, Solver, Vumat};

/// STATEV(1) = 1 + 400 x + 900 y (x, y in m): a linear field the probe writes at every
/// point from its position.
const PROPS: [f64; 4] = [1.0, 400.0, 900.0, 0.0];
const VELOCITY: [f64; 2] = [0.3, -0.2];

fn material<'a>(v: &'a Vumat, nsv: usize) -> Material<'a> {
    Material {
        vumat: v,
        name: "PROBE".into(),
        props: PROPS.to_vec(),
        state0: vec![0.0; nsv],
        density: RHO,
        moduli: (K, G),
        integrated_state: Vec::new(),
    }
}

/// A 2 x 1 mm block of `nx` x `ny` elements moving at a uniform velocity, interior nodes
/// shifted by a fifth of an element.
fn block(v: &Vumat, nx: usize, ny: usize, element: Formulation, nsv: usize) -> Solver<'_> {
    let mut mesh = Mesh::rectangle(0.0, 2e-3, 0.0, 1e-3, nx, ny);
    mesh.perturb_interior(0.2);
    let nn = mesh.nodes.len();
    let mut p = Problem::new(mesh, material(v, nsv));
    p.params.element = element;
    p.initial_velocity = Some(vec![VELOCITY; nn]);
    Solver::new(p).unwrap()
}

/// The probe's state after three steps: statev(1) the linear field at each point.
fn saved_after_steps(v: &Vumat, nx: usize, ny: usize, element: Formulation) -> Saved {
    let mut s = block(v, nx, ny, element, 1);
    for _ in 0..3 {
        s.step().unwrap();
    }
    s.save()
}

#[test]
fn a_state_started_on_its_own_mesh_is_that_state() {
    let v = probe();
    for element in [Formulation::Reduced, Formulation::FullPlain] {
        let mut a = block(&v, 8, 4, element, 1);
        for _ in 0..3 {
            a.step().unwrap();
        }
        let saved = a.save();
        // The new mesh is the block's reference; the saved one moved by 3 steps of the
        // velocity, far less than a quarter of an element, so each cell finds its own.
        let mut b = block(&v, 8, 4, element, 1);
        let r = b.start_from(&saved, SavedSurfaces::default()).unwrap();
        let np = if element == Formulation::Reduced {
            1
        } else {
            4
        };
        assert_eq!((r.located, r.nearest), (32 * np, 0), "{element:?}");
        assert!((r.mass / r.saved_mass - 1.0).abs() < 1e-12, "{r:?}");
        for e in 0..a.num_elements() {
            for (x, y) in a.state(e).iter().zip(b.state(e)) {
                assert!(
                    (x - y).abs() <= 1e-14 * x.abs(),
                    "{element:?} element {e}: {x} {y}"
                );
            }
            let m = (b.element_mass(e) / a.element_mass(e) - 1.0).abs();
            assert!(m < 1e-12, "{element:?} element {e}: mass {m:e}");
        }
        for i in 0..a.x.len() {
            for d in 0..2 {
                assert!((b.v[i][d] - VELOCITY[d]).abs() < 1e-14, "{:?}", b.v[i]);
            }
        }
        assert_eq!(b.time, 0.0);
        assert_eq!(b.energy.initial_kinetic, b.energy.kinetic);
        assert!(b.energy.kinetic > 0.0);
    }
}

#[test]
fn a_coarse_state_maps_onto_a_finer_mesh_within_its_bounds() {
    let v = probe();
    for element in [Formulation::Reduced, Formulation::FullPlain] {
        let saved = saved_after_steps(&v, 5, 3, element);
        let coarse = {
            let mut s = block(&v, 5, 3, element, 1);
            s.start_from(&saved, SavedSurfaces::default()).unwrap();
            s
        };
        // The saved values' range: the one-point element's are its elements'; a fully
        // integrated element's points lie within the field's range over the block.
        let (lo, hi) = if element == Formulation::Reduced {
            (0..coarse.num_elements())
                .map(|e| coarse.state(e)[0])
                .fold((f64::MAX, f64::MIN), |(l, h), x| (l.min(x), h.max(x)))
        } else {
            (
                probe_value(&PROPS, 0.0, 0.0),
                probe_value(&PROPS, 2e-3 + 1e-6, 1e-3),
            )
        };
        let mut fine = block(&v, 13, 9, element, 1);
        let r = fine.start_from(&saved, SavedSurfaces::default()).unwrap();
        assert_eq!(r.nearest, 0, "{element:?}: {r:?}");
        assert!(
            (r.mass / r.saved_mass - 1.0).abs() < 1e-12,
            "{element:?} {r:?}"
        );
        // The saved cell's size bounds the first-order error: the field's gradient times
        // the largest saved cell's diagonal (a coarse element's, 0.4 x 0.33 mm shifted by a
        // fifth, or a quarter of it).
        let h = if element == Formulation::Reduced {
            1.4 * (0.4e-3f64.hypot(0.333e-3))
        } else {
            0.7 * (0.4e-3f64.hypot(0.333e-3))
        };
        let slope = PROPS[1].hypot(PROPS[2]);
        let mut worst: f64 = 0.0;
        for e in 0..fine.num_elements() {
            let b = fine.state(e)[0];
            let x = fine.connectivity(e).map(|n| fine.x[n]);
            let c = [
                0.25 * (x[0][0] + x[1][0] + x[2][0] + x[3][0]),
                0.25 * (x[0][1] + x[1][1] + x[2][1] + x[3][1]),
            ];
            assert!(
                b >= lo - 1e-12 && b <= hi + 1e-12,
                "{element:?}: {b} outside [{lo}, {hi}]"
            );
            worst = worst.max((b - probe_value(&PROPS, c[0], c[1])).abs());
            let m = fine.element_mass(e) / (RHO * fine.element_area(e));
            assert!(
                (m - 1.0).abs() < 1e-9,
                "{element:?} element {e}: density ratio {m}"
            );
        }
        assert!(worst <= slope * h, "{element:?}: {worst} > {}", slope * h);
        // Not a copy of one value: the field varies over the fine mesh as the coarse one does.
        let spread = (0..fine.num_elements())
            .map(|e| fine.state(e)[0])
            .fold(f64::MIN, f64::max)
            - (0..fine.num_elements())
                .map(|e| fine.state(e)[0])
                .fold(f64::MAX, f64::min);
        assert!(spread > 0.5 * (hi - lo), "{spread} against {}", hi - lo);
        for i in 0..fine.x.len() {
            for d in 0..2 {
                assert!((fine.v[i][d] - VELOCITY[d]).abs() < 1e-14);
            }
        }
        // The mapped state steps on with its account closed.
        for _ in 0..50 {
            fine.step().unwrap();
        }
        let err = fine.energy.balance_error();
        assert!(err < 1e-9, "{element:?}: balance error {err:e}");
    }
}

#[test]
fn a_state_that_does_not_fit_is_refused_and_the_solver_kept() {
    let v = probe();
    let saved = saved_after_steps(&v, 5, 3, Formulation::Reduced);
    // Another number of state variables.
    let mut s = block(&v, 7, 4, Formulation::Reduced, 2);
    let before: Vec<f64> = (0..s.num_elements()).map(|e| s.element_mass(e)).collect();
    let e = s
        .start_from(&saved, SavedSurfaces::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("1 state variables, this material 2"), "{e}");
    let after: Vec<f64> = (0..s.num_elements()).map(|e| s.element_mass(e)).collect();
    assert_eq!(before, after);
    // A solver that has stepped.
    let mut s = block(&v, 7, 4, Formulation::Reduced, 1);
    s.step().unwrap();
    let e = s
        .start_from(&saved, SavedSurfaces::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("already stepped"), "{e}");
}
