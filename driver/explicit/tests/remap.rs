//! The ALE remap alone (`explicit_fe::remap`): a smooth profile carried through an
//! inflow/outflow strip converges at second order (and donor cell at first), a step keeps its
//! bounds, a uniform state on a distorted mesh under an arbitrary mesh motion stays uniform
//! to rounding, and mass and every mass-weighted quantity are conserved to rounding (what
//! passes the open faces counted).

use explicit_fe::remap::{Cells, Face, Inflow, Order, Remapper, Tally};
use explicit_fe::Mesh;

/// A strip of `nx` x `ny` cells on [0, 1] x [0, 1] fed at its top (y = 1) and drained at
/// its bottom, walls at the sides.
fn strip(nx: usize, ny: usize) -> (Mesh, Cells) {
    let mesh = Mesh::rectangle(0.0, 1.0, 0.0, 1.0, nx, ny);
    let nodes = mesh.nodes.clone();
    let cells = Cells::new(mesh.elements.clone(), |a, b| {
        let (ya, yb) = (nodes[a][1], nodes[b][1]);
        if ya == 1.0 && yb == 1.0 {
            Face::Inflow
        } else if ya == 0.0 && yb == 0.0 {
            Face::Outflow
        } else {
            Face::Wall
        }
    });
    (mesh, cells)
}

/// The profile carried, and its mean over [y0, y1].
fn profile(y: f64) -> f64 {
    (-((y - 0.6) / 0.1).powi(2)).exp()
}
fn mean(y0: f64, y1: f64) -> f64 {
    let k = 64;
    let h = (y1 - y0) / k as f64;
    // Simpson's rule, exact enough for this profile.
    (0..k)
        .map(|i| {
            let a = y0 + i as f64 * h;
            (profile(a) + 4.0 * profile(a + 0.5 * h) + profile(a + h)) * h / 6.0
        })
        .sum::<f64>()
        / (y1 - y0)
}

/// L1 error of the profile carried down by 0.3 at Courant number 0.25 on `ny` rows.
fn carried_error(ny: usize, order: Order) -> f64 {
    let (mesh, cells) = strip(2, ny);
    let h = 1.0 / ny as f64;
    let delta = 0.25 * h;
    let steps = (0.3 / delta).round() as usize;
    let centre_y = |c: usize| {
        let q = mesh.elements[c];
        (mesh.nodes[q[0]][1], mesh.nodes[q[2]][1])
    };
    let n = cells.len();
    let mut mass = vec![h * 0.5; n];
    let mut q: Vec<f64> = (0..n)
        .map(|c| {
            let (a, b) = centre_y(c);
            mean(a, b)
        })
        .collect();
    // The material moves down by delta a step: the Lagrangian nodes are delta below the
    // fixed mesh, which the remap returns them to.
    let old: Vec<[f64; 2]> = mesh.nodes.iter().map(|p| [p[0], p[1] - delta]).collect();
    let mut rm = Remapper::default();
    let mut tally = Tally::default();
    for s in 0..steps {
        // What enters at the top is the profile that stood above it.
        let shift = (s + 1) as f64 * delta;
        let inflow = Inflow {
            density: Some(1.0),
            values: vec![Some(mean(1.0 + shift - delta, 1.0 + shift))],
        };
        rm.remap(
            &cells,
            &old,
            &mesh.nodes,
            &mut mass,
            &mut q,
            1,
            &inflow,
            order,
            &mut tally,
        )
        .unwrap();
    }
    let shift = steps as f64 * delta;
    (0..n)
        .map(|c| {
            let (a, b) = centre_y(c);
            (q[c] - mean(a + shift, b + shift)).abs() * h * 0.5
        })
        .sum()
}

#[test]
fn a_smooth_profile_converges_at_second_order_and_donor_cell_at_first() {
    let e: Vec<f64> = [40, 80, 160]
        .iter()
        .map(|&n| carried_error(n, Order::Second))
        .collect();
    let p1 = (e[0] / e[1]).log2();
    let p2 = (e[1] / e[2]).log2();
    eprintln!("second order: L1 errors {e:?}, observed orders {p1:.2} {p2:.2}");
    assert!(p2 > 1.7 && p1 > 1.5, "second order: {e:?}");
    let f: Vec<f64> = [40, 80, 160]
        .iter()
        .map(|&n| carried_error(n, Order::First))
        .collect();
    let q2 = (f[1] / f[2]).log2();
    eprintln!("donor cell: L1 errors {f:?}, observed order {q2:.2}");
    assert!(q2 > 0.7 && q2 < 1.3, "donor cell: {f:?}");
    assert!(e[2] < 0.1 * f[2]);
}

#[test]
fn a_step_keeps_its_bounds() {
    let (mesh, cells) = strip(3, 60);
    let n = cells.len();
    let h = 1.0 / 60.0;
    let mut mass = vec![h / 3.0; n];
    let centre = |c: usize| {
        0.25 * mesh.elements[c]
            .iter()
            .map(|&i| mesh.nodes[i][1])
            .sum::<f64>()
    };
    // B-like values: 0.7 below y = 0.5, 0 above; a second quantity 0 / 1.
    let mut q: Vec<f64> = (0..n)
        .flat_map(|c| {
            if centre(c) < 0.5 {
                [0.7, 1.0]
            } else {
                [0.0, 0.0]
            }
        })
        .collect();
    // A motion with a shear, not aligned with the mesh.
    let old: Vec<[f64; 2]> = mesh
        .nodes
        .iter()
        .map(|p| [p[0], p[1] - 0.3 * h * (1.0 + 0.5 * p[0])])
        .collect();
    let mut rm = Remapper::default();
    let mut tally = Tally::default();
    let inflow = Inflow {
        density: None,
        values: vec![Some(0.0), Some(0.0)],
    };
    let mut limited = 0;
    for _ in 0..80 {
        let r = rm
            .remap(
                &cells,
                &old,
                &mesh.nodes,
                &mut mass,
                &mut q,
                2,
                &inflow,
                Order::Second,
                &mut tally,
            )
            .unwrap();
        limited += r.limited_cells;
        for c in 0..n {
            assert!(
                (-1e-14..=0.7 + 1e-14).contains(&q[2 * c])
                    && (-1e-14..=1.0 + 1e-14).contains(&q[2 * c + 1]),
                "cell {c}: {} {}",
                q[2 * c],
                q[2 * c + 1]
            );
        }
    }
    eprintln!("cells that fell back to donor cell over 80 remaps: {limited}");
    // The step moved and stayed a step, spread over a few cells only.
    let spread = (0..n)
        .filter(|&c| q[2 * c] > 0.035 && q[2 * c] < 0.665)
        .count()
        / 3;
    assert!(spread <= 8, "the step is smeared over {spread} rows");
}

/// A deterministic pseudo-random number in [-0.5, 0.5).
fn hash(k: usize, salt: f64) -> f64 {
    let s = (k as f64 * salt).sin() * 43_758.545_3;
    s - s.floor() - 0.5
}

#[test]
fn a_uniform_state_stays_uniform_and_every_sum_is_conserved() {
    let mut mesh = Mesh::rectangle(0.0, 1.0, 0.0, 1.0, 12, 10);
    mesh.perturb_interior(0.2);
    let boundary = mesh.boundary_nodes();
    let cells = Cells::new(mesh.elements.clone(), |_, _| Face::Wall);
    let n = cells.len();
    let h = 0.1;
    // Any motion of the interior nodes (walls: the boundary stays).
    let new: Vec<[f64; 2]> = mesh
        .nodes
        .iter()
        .enumerate()
        .map(|(k, p)| {
            if boundary.contains(&k) {
                *p
            } else {
                [
                    p[0] + 0.15 * h * hash(k, 3.1),
                    p[1] + 0.15 * h * hash(k, 7.7),
                ]
            }
        })
        .collect();
    let area = |x: &[[f64; 2]], c: usize| Mesh::area(x, &mesh.elements[c]);
    let rho = 1590.0;
    let stress = [-5e4, -3e4, -4e4, 1.2e4];
    let mut mass: Vec<f64> = (0..n).map(|c| rho * area(&mesh.nodes, c)).collect();
    let mut q: Vec<f64> = (0..n).flat_map(|_| stress).collect();
    let mut rm = Remapper::default();
    let mut tally = Tally::default();
    let r = rm
        .remap(
            &cells,
            &mesh.nodes,
            &new,
            &mut mass,
            &mut q,
            4,
            &Inflow::default(),
            Order::Second,
            &mut tally,
        )
        .unwrap();
    assert!(r.courant > 0.0 && r.courant < 1.0);
    for c in 0..n {
        let d = mass[c] / area(&new, c);
        assert!((d / rho - 1.0).abs() < 1e-12, "density {d}");
        for k in 0..4 {
            assert!((q[4 * c + k] / stress[k] - 1.0).abs() < 1e-12);
        }
    }
    // A field that is not uniform: the sums stay, the values move.
    let mut q: Vec<f64> = (0..n).map(|c| 0.4 + hash(c, 1.7)).collect();
    let mut mass: Vec<f64> = (0..n)
        .map(|c| (1.0 + 0.3 * hash(c, 5.3)) * area(&mesh.nodes, c))
        .collect();
    let m0: f64 = mass.iter().sum();
    let mq0: f64 = mass.iter().zip(&q).map(|(m, q)| m * q).sum();
    let q_before = q.clone();
    rm.remap(
        &cells,
        &mesh.nodes,
        &new,
        &mut mass,
        &mut q,
        1,
        &Inflow::default(),
        Order::Second,
        &mut tally,
    )
    .unwrap();
    let m1: f64 = mass.iter().sum();
    let mq1: f64 = mass.iter().zip(&q).map(|(m, q)| m * q).sum();
    assert!((m1 - m0).abs() < 1e-14 * m0, "{m0} {m1}");
    assert!((mq1 - mq0).abs() < 1e-14 * mq0.abs(), "{mq0} {mq1}");
    assert!(q != q_before);
    assert_eq!(tally.mass_in + tally.mass_out, 0.0);
}

#[test]
fn what_passes_the_open_faces_is_counted() {
    let (mesh, cells) = strip(4, 20);
    let n = cells.len();
    let h = 0.05;
    let mut mass: Vec<f64> = (0..n)
        .map(|c| (1.0 + 0.2 * hash(c, 2.3)) * h * 0.25)
        .collect();
    let mut q: Vec<f64> = (0..n).map(|c| 0.5 + 0.4 * hash(c, 9.1)).collect();
    let old: Vec<[f64; 2]> = mesh.nodes.iter().map(|p| [p[0], p[1] - 0.2 * h]).collect();
    let m0: f64 = mass.iter().sum();
    let mq0: f64 = mass.iter().zip(&q).map(|(m, q)| m * q).sum();
    let mut rm = Remapper::default();
    let mut tally = Tally::default();
    let inflow = Inflow {
        density: Some(0.9),
        values: vec![Some(0.1)],
    };
    for _ in 0..30 {
        rm.remap(
            &cells,
            &old,
            &mesh.nodes,
            &mut mass,
            &mut q,
            1,
            &inflow,
            Order::Second,
            &mut tally,
        )
        .unwrap();
    }
    let m1: f64 = mass.iter().sum();
    let mq1: f64 = mass.iter().zip(&q).map(|(m, q)| m * q).sum();
    // In: 30 remaps x the swept strip 1 x 0.2 h at density 0.9, with the value 0.1.
    let swept = 30.0 * 0.2 * h * 0.9;
    assert!(
        (tally.mass_in / swept - 1.0).abs() < 1e-12,
        "{}",
        tally.mass_in
    );
    assert!((tally.values_in[0] / (0.1 * swept) - 1.0).abs() < 1e-12);
    assert!(tally.mass_out > 0.0);
    assert!((m1 - (m0 + tally.mass_in - tally.mass_out)).abs() < 1e-14 * m0);
    assert!((mq1 - (mq0 + tally.values_in[0] - tally.values_out[0])).abs() < 1e-14 * mq0);
}
