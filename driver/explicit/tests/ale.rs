//! The solver's ALE step (`explicit_fe::Ale`): with no mesh motion it reproduces the
//! Lagrangian run (the patch test and the elastic wave, every element technology), a uniform
//! flow through an Eulerian strip keeps its velocity, density and state uniform while a
//! front of fresh material enters at the flow's speed, and the energy account closes with
//! what the remap books.

#![allow(clippy::needless_range_loop)]

mod common;

use common::{elastic, linear_elastic, perfectly_plastic, G, K, RHO};
use explicit_fe::{Ale, Formulation, Hooks, HourglassForm, Material, Mesh, Problem, Solver};

/// Every element technology but the total physical hourglass form, which the ALE step
/// refuses (its energy is tied to the element's birth shape).
const ELEMENTS: [(Formulation, HourglassForm); 4] = [
    (Formulation::Reduced, HourglassForm::FlanaganBelytschko),
    (Formulation::Reduced, HourglassForm::Physical),
    (Formulation::Full, HourglassForm::FlanaganBelytschko),
    (Formulation::FullPlain, HourglassForm::FlanaganBelytschko),
];

/// Relocation that leaves every node where it is (a Lagrangian mesh through the ALE step).
struct Stay;
impl Hooks for Stay {
    fn relocate(&self, x: &[[f64; 2]], _r: &[[f64; 2]], target: &mut [[f64; 2]]) {
        target.copy_from_slice(x);
    }
}

/// Interior nodes back to their reference positions, boundary nodes where they are.
struct InteriorEulerian {
    boundary: Vec<bool>,
}
impl Hooks for InteriorEulerian {
    fn relocate(&self, x: &[[f64; 2]], _r: &[[f64; 2]], target: &mut [[f64; 2]]) {
        for (i, t) in target.iter_mut().enumerate() {
            if self.boundary[i] {
                *t = x[i];
            }
        }
    }
}

/// The patch test's run (a linear velocity field on every node of a distorted mesh) with
/// the ALE step every 3 steps or without; the stresses at the end.
fn patch(tech: (Formulation, HourglassForm), ale: bool, v: &explicit_fe::Vumat) -> Vec<[f64; 4]> {
    let mut mesh = Mesh::rectangle(0.0, 1e-3, 0.0, 1e-3, 5, 5);
    mesh.perturb_interior(0.25);
    let a = [[-2.0, 0.7], [0.3, 1.0]]; // with a spin
    let mut p = Problem::new(mesh.clone(), elastic(v));
    for (n, x) in mesh.nodes.iter().enumerate() {
        for d in 0..2 {
            p.prescribed.push((n, d, a[d][0] * x[0] + a[d][1] * x[1]));
        }
    }
    (p.params.element, p.params.hourglass) = tech;
    p.params.bulk_linear = 0.0;
    p.params.bulk_quadratic = 0.0;
    if ale {
        p.ale = Some(Ale::new(2, Vec::new(), Vec::new()));
        p.hooks = &Stay;
    }
    let mut s = Solver::new(p).unwrap();
    while s.time < 2e-5 {
        s.step().unwrap();
    }
    if ale {
        assert!(s.ale_count().unwrap().remaps > 3);
    }
    (0..s.num_elements()).map(|e| s.stress(e)).collect()
}

#[test]
fn without_mesh_motion_the_ale_step_is_the_lagrangian_run() {
    let v = linear_elastic();
    for tech in ELEMENTS {
        let (lag, ale) = (patch(tech, false, &v), patch(tech, true, &v));
        let scale = lag[0].iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for (e, (a, b)) in lag.iter().zip(&ale).enumerate() {
            for c in 0..4 {
                assert!(
                    (a[c] - b[c]).abs() < 1e-9 * scale,
                    "{tech:?}: element {e} component {c}: {} vs {}",
                    a[c],
                    b[c]
                );
                // Still the patch test: every element the same stress.
                assert!((b[c] - ale[0][c]).abs() < 1e-9 * scale);
            }
        }
    }
}

/// Material fed through a strip at a uniform speed: no loads, no stress.
struct Strip {
    mesh: Mesh,
    top: Vec<(usize, usize)>,
    bottom: Vec<(usize, usize)>,
}
fn strip(nx: usize, ny: usize) -> Strip {
    let mesh = Mesh::rectangle(0.0, 1e-3, 0.0, 2e-3, nx, ny);
    let top = mesh.top_edges();
    let bottom = (0..nx)
        .map(|i| (mesh.node(i, 0), mesh.node(i + 1, 0)))
        .collect();
    Strip { mesh, top, bottom }
}

#[test]
fn a_uniform_flow_through_an_eulerian_strip_stays_uniform_and_fresh_material_enters_at_its_speed() {
    let v = perfectly_plastic();
    for tech in ELEMENTS {
        let st = strip(3, 20);
        let speed = 2.0;
        let mut material: Material<'_> = elastic(&v);
        material.props = vec![K, G, 1e6];
        material.state0 = vec![0.0, 0.0];
        let mut p = Problem::new(st.mesh.clone(), material);
        (p.params.element, p.params.hourglass) = tech;
        p.mass_scaling = 100.0;
        p.initial_velocity = Some(vec![[0.0, -speed]; st.mesh.nodes.len()]);
        let mut ale = Ale::new(10, st.top.clone(), st.bottom.clone());
        ale.inflow_state = Some(vec![0.0, 0.0]);
        ale.inflow_density = Some(RHO);
        p.ale = Some(ale);
        let mut s = Solver::new(p).unwrap();
        // Material that is there at the start is marked: equivalent plastic strain 0.25.
        for e in 0..s.num_elements() {
            s.set_state(e, &[0.25, 0.0]);
        }
        let m0: f64 = (0..s.num_elements()).map(|e| s.element_mass(e)).sum();
        let t_end = 0.5e-3; // the front travels 1 mm, half the strip
        while s.time < t_end {
            s.step().unwrap();
        }
        let count = s.ale_count().unwrap().clone();
        // Mass: what came in went out, at the feed's density.
        let m1: f64 = (0..s.num_elements()).map(|e| s.element_mass(e)).sum();
        assert!((m1 - m0).abs() < 1e-12 * m0, "{tech:?}: mass {m0} -> {m1}");
        // Swept up to the last remap (every 10 steps, the step constant here).
        let swept = RHO * 1e-3 * speed * s.dt * (s.steps / 10 * 10) as f64;
        assert!(
            (count.tally.mass_in / swept - 1.0).abs() < 1e-6,
            "{tech:?}: in {} of {swept}",
            count.tally.mass_in
        );
        assert!((count.tally.mass_out - count.tally.mass_in).abs() < 1e-12 * m0);
        // Velocity, density and stress uniform.
        for n in 0..s.x.len() {
            assert!(
                s.v[n][0].abs() < 1e-12 && (s.v[n][1] + speed).abs() < 1e-12,
                "{tech:?}: node {n}: {:?}",
                s.v[n]
            );
        }
        for e in 0..s.num_elements() {
            let d = s.element_mass(e) / s.element_area(e);
            assert!((d / RHO - 1.0).abs() < 1e-12, "{tech:?}: density {d}");
            assert!(s.stress(e).iter().all(|c| c.abs() < 1e-6));
        }
        // The front: the marked material below, the fresh above, a few rows between.
        let sr = &s;
        let rows = |lo: f64, hi: f64| {
            (0..sr.num_elements()).filter(move |&e| {
                let y = sr.centroid(e)[1];
                y > lo && y < hi
            })
        };
        let y_front = 2e-3 - speed * s.time;
        for e in rows(y_front + 0.5e-3, 2e-3) {
            assert!(s.state(e)[0] < 1e-3, "{tech:?}: fresh {}", s.state(e)[0]);
        }
        for e in rows(0.0, y_front - 0.5e-3) {
            assert!(
                (s.state(e)[0] - 0.25).abs() < 1e-3,
                "{tech:?}: old {}",
                s.state(e)[0]
            );
        }
        for e in 0..s.num_elements() {
            let b = s.state(e)[0];
            assert!((-1e-15..=0.25 + 1e-15).contains(&b), "{tech:?}: {b}");
        }
        // What left is the old material's marking, times its mass.
        let out = count.state_out(0) / count.mass_out();
        assert!((out - 0.25).abs() < 1e-9, "{tech:?}: out {out}");
        // No energy appears or vanishes: kinetic energy in and out balance.
        assert!(s.energy.balance_error() < 1e-9, "{tech:?}: {:?}", s.energy);
    }
}

/// Free vibration of a clamped block, the interior nodes returned to their reference every
/// 10 steps: the remap takes some energy, and the account books it.
#[test]
fn the_account_closes_with_what_the_remap_books() {
    let v = linear_elastic();
    for tech in ELEMENTS {
        let lagrangian = vibration(tech, &v, false);
        let e = vibration(tech, &v, true);
        let e0 = e.initial_kinetic;
        let total = e.kinetic + e.internal + e.artificial;
        eprintln!(
            "{tech:?}: energy now {:.4} of the start, remap's kinetic {:.2e} of it, balance \
             error {:.1e} (Lagrangian {:.1e})",
            total / e0,
            e.remap_kinetic / e0,
            e.balance_error(),
            lagrangian.balance_error()
        );
        // The Lagrangian run of this coarse mesh misses 1-2e-3 (the central differences'
        // own error over 10 periods); the remaps add at most a few 1e-4.
        assert!(
            e.balance_error() < lagrangian.balance_error() + 1e-3,
            "{tech:?}: {e:?}"
        );
        assert!(e.remap_kinetic < 0.0, "{tech:?}: the remap took no energy");
        assert!(
            (total / e0 - 1.0).abs() < 3e-3,
            "{tech:?}: the total energy moved to {total} of {e0}"
        );
    }
}

/// The energy account after 10 periods of the clamped block's free vibration.
fn vibration(
    tech: (Formulation, HourglassForm),
    v: &explicit_fe::Vumat,
    remapped: bool,
) -> explicit_fe::Energy {
    {
        let (w, h) = (4e-3, 0.5e-3);
        let mesh = Mesh::rectangle(0.0, w, 0.0, h, 32, 4);
        let boundary: Vec<bool> = (0..mesh.nodes.len())
            .map(|i| mesh.boundary_nodes().contains(&i))
            .collect();
        let hooks = InteriorEulerian { boundary };
        let mut p = Problem::new(mesh.clone(), elastic(v));
        for j in 0..=mesh.ny {
            for i in [0, mesh.nx] {
                p.prescribed.push((mesh.node(i, j), 0, 0.0));
                p.prescribed.push((mesh.node(i, j), 1, 0.0));
            }
        }
        p.initial_velocity = Some(
            mesh.nodes
                .iter()
                .map(|x| {
                    let s = (std::f64::consts::PI * x[0] / w).sin();
                    [0.2 * s, 0.1 * s * (x[1] / h - 0.5)]
                })
                .collect(),
        );
        (p.params.element, p.params.hourglass) = tech;
        p.params.bulk_linear = 0.0;
        p.params.bulk_quadratic = 0.0;
        p.params.hourglass_viscosity = 0.0;
        if remapped {
            p.ale = Some(Ale::new(10, Vec::new(), Vec::new()));
        }
        p.hooks = &hooks;
        let mut s = Solver::new(p).unwrap();
        let c = ((K + 4.0 * G / 3.0) / RHO).sqrt();
        while s.time < 10.0 * 2.0 * w / c {
            s.step().unwrap();
        }
        s.energy
    }
}
