//! Restart: a solver saved after a step ([`Solver::save`]), written to bytes and read back,
//! and restored into a solver built afresh from the same problem continues as the
//! uninterrupted run, bit for bit, on 1 and 2 threads: a plastic block pressed onto the
//! turning roller with non-local averaging and variable mass scaling, and a column fed at
//! its top through a sink (born rows, frozen ones, the inflow's ring saved beside the
//! solver). A saved state of another mesh is refused.

#![allow(clippy::needless_range_loop)]

mod common;

use common::{falling_column, linear_elastic, perfectly_plastic, plastic, Sink};
use explicit_fe::{
    Averaging, ColumnInflow, Formulation, Mesh, Problem, Roller, Saved, SolveError, Solver, Vumat,
};

/// Everything the public interface shows of a run, as bits.
fn fingerprint(s: &Solver<'_>) -> Vec<u64> {
    let mut out = vec![s.time.to_bits(), s.dt.to_bits(), s.steps, s.element_updates];
    out.extend(s.x.iter().chain(&s.v).flat_map(|p| p.map(f64::to_bits)));
    out.extend(s.mass.iter().map(|m| m.to_bits()));
    for e in 0..s.num_elements() {
        out.extend(s.stress(e).map(f64::to_bits));
        out.extend(s.state(e).iter().map(|v| v.to_bits()));
        out.extend(s.field(e).map(f64::to_bits));
        out.extend(s.connectivity(e).map(|n| n as u64));
        out.push(s.modulus(e).to_bits());
        out.push(s.frozen(e) as u64);
    }
    let en = serde_json::to_string(&s.energy).unwrap();
    out.extend(en.bytes().map(u64::from));
    out.extend([
        s.moment.to_bits(),
        s.separating_force.to_bits(),
        s.penetration.to_bits(),
        s.mass_marked.to_bits(),
        s.mass_added.to_bits(),
        s.averagings(),
        s.material_failures,
    ]);
    out
}

/// A saved state through bytes and back, as a checkpoint file carries it.
fn through_bytes(saved: &Saved) -> Saved {
    let bytes = postcard::to_stdvec(saved).unwrap();
    postcard::from_bytes(&bytes).unwrap()
}

/// A plastic block (20 x 5 elements) pressed by 3 MPa onto a roller turning at 0.5 m/s,
/// its plastic strain averaged every step into field 1, variable mass scaling on.
fn block(v: &Vumat, threads: usize, element: Formulation) -> Problem<'_> {
    let r = 0.1;
    let mesh = Mesh::rectangle(-2e-3, 2e-3, r, r + 1e-3, 20, 5);
    let mut p = Problem::new(mesh.clone(), plastic(v, 1.0e6));
    p.mass_scaling = 100.0;
    p.variable_dt = 1e-7;
    p.pressure = 3e6;
    p.pressure_ramp = 1e-4;
    p.pressure_edges = mesh.top_edges();
    p.contact_nodes = mesh.boundary_nodes();
    p.roller = Some(Roller {
        center: [0.0, 0.0],
        radius: r,
        speed: 0.5,
        ramp: 1e-4,
        friction: 0.3,
    });
    p.nonlocal = Some(Averaging {
        state: 0,
        field: 0,
        radius: 0.5e-3,
        interval: 1,
        per_element: true,
    });
    p.params.element = element;
    p.params.block = 16;
    p.params.threads = threads;
    p
}

#[test]
fn a_restored_block_on_the_roller_continues_bit_for_bit() {
    let v = perfectly_plastic();
    for element in [Formulation::Reduced, Formulation::FullPlain] {
        for threads in [1, 2] {
            // Saved after a step whose averaging the stiffness probe skipped (80 = 10 x 8).
            let (first, then) = (80, 150);
            let mut whole = Solver::new(block(&v, threads, element)).unwrap();
            for _ in 0..first {
                whole.step().unwrap();
            }
            let saved = through_bytes(&whole.save());
            assert_eq!(saved.steps(), first);
            for _ in 0..then {
                whole.step().unwrap();
            }
            let mut resumed = Solver::new(block(&v, threads, element)).unwrap();
            resumed.restore(saved).unwrap();
            for _ in 0..then {
                resumed.step().unwrap();
            }
            let (a, b) = (fingerprint(&whole), fingerprint(&resumed));
            assert!(
                whole.state(0).len() == 2
                    && (0..whole.num_elements()).any(|e| whole.state(e)[0] > 0.0),
                "{element:?}: the block yields"
            );
            assert!(
                a == b,
                "{element:?}, {threads} threads: the resumed run differs"
            );
        }
    }
}

/// The column of `common`, through a sink 0.4 mm below the line, carried at 2 m/s.
const SINK: Sink = Sink {
    depth: 0.4e-3,
    speed: 2.0,
};

fn column(v: &Vumat) -> (Mesh, Problem<'_>) {
    falling_column(v, &SINK)
}

#[test]
fn a_restored_column_fed_at_its_top_continues_bit_for_bit() {
    let v = linear_elastic();
    let row = 0.2e-3;
    let run_to = |s: &mut Solver<'_>, inflow: &mut ColumnInflow, t: f64| {
        while s.time < t {
            s.step().unwrap();
            inflow.cycle(s, |_, _| {}).unwrap();
        }
    };
    let (mesh, p) = column(&v);
    let mut whole = Solver::new(p).unwrap();
    let mut inflow = ColumnInflow::new(&mesh, row);
    run_to(&mut whole, &mut inflow, 1.5e-3);
    assert!(
        inflow.births > 5,
        "{} births before the save",
        inflow.births
    );
    let saved = through_bytes(&whole.save());
    let ring: ColumnInflow = postcard::from_bytes(&postcard::to_stdvec(&inflow).unwrap()).unwrap();
    run_to(&mut whole, &mut inflow, 3e-3);
    let (mesh2, p2) = column(&v);
    let mut resumed = Solver::new(p2).unwrap();
    resumed.restore(saved).unwrap();
    let mut ring = ring;
    run_to(&mut resumed, &mut ring, 3e-3);
    assert_eq!(ring.births, inflow.births);
    assert!(ring.top_edges().eq(inflow.top_edges()));
    assert!(
        fingerprint(&whole) == fingerprint(&resumed),
        "the resumed column differs"
    );
    // A state of another mesh is refused, and the solver is left as it was.
    let before = fingerprint(&resumed);
    let other = Mesh::rectangle(0.0, 1e-3, 0.0, 2e-3, 3, 11);
    let (_, mut p3) = column(&v);
    p3.mesh = other;
    p3.pressure_edges = mesh2.top_edges();
    p3.prescribed.clear();
    p3.initial_velocity = None;
    let alien = Solver::new(p3).unwrap().save();
    let err = resumed.restore(alien);
    assert!(
        matches!(&err, Err(SolveError::Invalid(m)) if m.contains("nodes")),
        "{:?}",
        err.err()
    );
    assert!(before == fingerprint(&resumed));
}
