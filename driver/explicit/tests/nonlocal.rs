//! The solver's non-local averaging (a state variable averaged over a radius into a field
//! variable), checked with the probe material of `common`: it is elastic, sets STATEV(1) to
//! a function of its position (coordMp) and keeps the fieldOld / fieldNew it is given in
//! STATEV(2) and STATEV(3).

#![allow(clippy::needless_range_loop, clippy::too_many_arguments)]

mod common;

use common::{probe, probe_value as value, G, K, RHO};
use explicit_fe::{
    Averaging, Formulation, Material, Mesh, Problem, Solver, Vumat, STIFFNESS_PROBE,
};

/// The probe material with `props` and three state variables.
fn probe_material<'a>(v: &'a Vumat, props: &[f64]) -> Material<'a> {
    Material {
        vumat: v,
        name: "PROBE".into(),
        props: props.to_vec(),
        state0: vec![0.0; 3],
        density: RHO,
        moduli: (K, G),
        integrated_state: Vec::new(),
    }
}

/// A block at rest (2 x 1 mm, `nx` x `ny` elements, interior nodes shifted by `perturb` of
/// an element) of the probe material with `props`, averaged over `radius`.
fn at_rest(
    v: &Vumat,
    props: [f64; 4],
    nx: usize,
    ny: usize,
    perturb: f64,
    element: Formulation,
    radius: f64,
    threads: usize,
    per_element: bool,
) -> Solver<'_> {
    let mut mesh = Mesh::rectangle(0.0, 2e-3, 0.0, 1e-3, nx, ny);
    mesh.perturb_interior(perturb);
    let mut p = Problem::new(mesh, probe_material(v, &props));
    p.params.element = element;
    p.params.threads = threads;
    p.params.block = 7;
    p.nonlocal = Some(Averaging {
        state: 0,
        field: 0,
        radius,
        interval: 1,
        per_element,
    });
    Solver::new(p).unwrap()
}

/// The one-point element's point: the centroid and the area of element `e`.
fn centroid_and_area(s: &Solver<'_>, e: usize) -> ([f64; 2], f64) {
    let x = s.connectivity(e).map(|n| s.x[n]);
    let c = [
        0.25 * (x[0][0] + x[1][0] + x[2][0] + x[3][0]),
        0.25 * (x[0][1] + x[1][1] + x[2][1] + x[3][1]),
    ];
    let a = 0.5
        * ((x[2][0] - x[0][0]) * (x[3][1] - x[1][1]) - (x[3][0] - x[1][0]) * (x[2][1] - x[0][1]));
    (c, a)
}

/// The bell-weighted averages over radius `r` of points `(position, area, value)`, summed
/// over all pairs: the reference the cell grid must reproduce.
fn all_pairs(pts: &[([f64; 2], f64, f64)], r: f64) -> Vec<f64> {
    pts.iter()
        .map(|(ci, _, _)| {
            let (mut num, mut den) = (0.0, 0.0);
            for (cj, aj, vj) in pts {
                let q = ((cj[0] - ci[0]).powi(2) + (cj[1] - ci[1]).powi(2)) / (r * r);
                if q < 1.0 {
                    num += (1.0 - q).powi(2) * aj * vj;
                    den += (1.0 - q).powi(2) * aj;
                }
            }
            num / den
        })
        .collect()
}

/// The averages against the sum over all pairs, on a distorted mesh with a wavy field: the
/// cell grid finds every neighbour within R, and the weights are the bell function times
/// the areas, normalised by the weights present.
#[test]
fn the_average_is_the_bell_weighted_sum_over_all_pairs() {
    let v = probe();
    let props = [2.0, 300.0, -700.0, 0.4];
    let (nx, ny, r) = (24, 12, 0.23e-3);
    let mut s = at_rest(&v, props, nx, ny, 0.3, Formulation::Reduced, r, 1, false);
    s.step().unwrap();
    let pts: Vec<([f64; 2], f64, f64)> = (0..s.num_elements())
        .map(|e| {
            let (c, a) = centroid_and_area(&s, e);
            (c, a, s.state(e)[0])
        })
        .collect();
    let mut worst: f64 = 0.0;
    for (i, want) in all_pairs(&pts, r).into_iter().enumerate() {
        worst = worst.max((s.field(i)[0] - want).abs() / want.abs());
    }
    assert!(worst < 1e-13, "largest relative difference {worst:e}");
    // The field is not trivial: it varies by more than its mean over the block.
    let (lo, hi) = (0..s.num_elements())
        .map(|e| s.field(e)[0])
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    assert!(hi - lo > 0.5, "{lo} .. {hi}");
}

/// Element by element (`per_element`): on the fully integrated element of a distorted mesh,
/// the averages are the all-pairs sum over the elements, each at its centroid with its area
/// and the area-weighted mean of its four Gauss points' values, and each of an element's
/// points is given its element's average.
#[test]
fn per_element_averaging_is_the_sum_over_element_centroids() {
    let v = probe();
    let props = [2.0, 300.0, -700.0, 0.4];
    let (nx, ny, r) = (24, 12, 0.23e-3);
    let mut s = at_rest(&v, props, nx, ny, 0.3, Formulation::Full, r, 1, true);
    s.step().unwrap();
    let g = 1.0 / 3f64.sqrt();
    let pts: Vec<([f64; 2], f64, f64)> = (0..s.num_elements())
        .map(|e| {
            let x = s.connectivity(e).map(|n| s.x[n]);
            let (mut area, mut av) = (0.0, 0.0);
            for (xi, eta) in [(-g, -g), (g, -g), (g, g), (-g, g)] {
                let n = [
                    0.25 * (1.0 - xi) * (1.0 - eta),
                    0.25 * (1.0 + xi) * (1.0 - eta),
                    0.25 * (1.0 + xi) * (1.0 + eta),
                    0.25 * (1.0 - xi) * (1.0 + eta),
                ];
                let dxi = [-(1.0 - eta), 1.0 - eta, 1.0 + eta, -(1.0 + eta)].map(|d| 0.25 * d);
                let deta = [-(1.0 - xi), -(1.0 + xi), 1.0 + xi, 1.0 - xi].map(|d| 0.25 * d);
                let (mut px, mut py, mut j) = (0.0, 0.0, [[0.0; 2]; 2]);
                for i in 0..4 {
                    px += n[i] * x[i][0];
                    py += n[i] * x[i][1];
                    j[0][0] += dxi[i] * x[i][0];
                    j[0][1] += dxi[i] * x[i][1];
                    j[1][0] += deta[i] * x[i][0];
                    j[1][1] += deta[i] * x[i][1];
                }
                let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
                area += det;
                av += det * value(&props, px, py);
            }
            (centroid_and_area(&s, e).0, area, av / area)
        })
        .collect();
    let mut worst: f64 = 0.0;
    for (i, want) in all_pairs(&pts, r).into_iter().enumerate() {
        for gp in 0..4 {
            worst = worst.max((s.field(i)[gp] - want).abs() / want.abs());
        }
    }
    assert!(worst < 1e-12, "largest relative difference {worst:e}");
    // Not the point-by-point average: that differs at the scale of the field's variation.
    let mut p = at_rest(&v, props, nx, ny, 0.3, Formulation::Full, r, 1, false);
    p.step().unwrap();
    let apart = (0..s.num_elements())
        .map(|e| (s.field(e)[0] - p.field(e)[0]).abs())
        .fold(0.0f64, f64::max);
    assert!(apart > 1e-3, "{apart:e}");
}

/// A uniform field stays uniform everywhere, walls and corners included (the weights present
/// normalise); a linear field averages to itself at points more than R from the boundary
/// of a regular mesh (the neighbourhood is symmetric), for both element technologies.
#[test]
fn uniform_and_linear_fields_are_kept() {
    let v = probe();
    for element in [Formulation::Reduced, Formulation::Full] {
        let mut s = at_rest(
            &v,
            [7.0, 0.0, 0.0, 0.0],
            20,
            10,
            0.0,
            element,
            0.25e-3,
            1,
            false,
        );
        s.step().unwrap();
        let np = if element == Formulation::Full { 4 } else { 1 };
        for e in 0..s.num_elements() {
            for g in 0..np {
                let f = s.field(e)[g];
                assert!((f - 7.0).abs() < 1e-14 * 7.0, "{element:?} {e} {g}: {f}");
            }
        }
        let props = [1.0, 2000.0, 500.0, 0.0];
        let mut s = at_rest(&v, props, 20, 10, 0.0, element, 0.25e-3, 1, false);
        s.step().unwrap();
        let mut inside = 0;
        for e in 0..s.num_elements() {
            let (c, _) = centroid_and_area(&s, e);
            if c[0] < 0.3e-3 || c[0] > 1.7e-3 || c[1] < 0.3e-3 || c[1] > 0.7e-3 {
                continue;
            }
            inside += 1;
            // The element's points' mean value is its centroid's (linear field).
            let mean: f64 = (0..np).map(|g| s.field(e)[g]).sum::<f64>() / np as f64;
            let want = value(&props, c[0], c[1]);
            assert!(
                (mean - want).abs() < 1e-12 * want,
                "{element:?} {e}: {mean} vs {want}"
            );
        }
        assert!(inside > 10);
        // Near the boundary the average is not the point's value (the neighbourhood is
        // one-sided): the test above would notice a radius of zero.
        let (c, _) = centroid_and_area(&s, 0);
        assert!((s.field(0)[0] - value(&props, c[0], c[1])).abs() > 1e-3);
    }
}

/// The material gets the average of the last step as fieldNew and the one before as
/// fieldOld; any number of threads gives the same fields bit for bit.
#[test]
fn the_field_reaches_the_material_and_is_the_same_on_any_number_of_threads() {
    let v = probe();
    let props = [2.0, 300.0, -700.0, 0.4];
    let run = |threads: usize| {
        // A regular mesh: its points' shares are a quarter each, so the element's state
        // variables are the plain mean of its points'.
        let mut s = at_rest(
            &v,
            props,
            30,
            15,
            0.0,
            Formulation::Full,
            0.2e-3,
            threads,
            false,
        );
        let mut history = Vec::new();
        for _ in 0..3 {
            let before: Vec<[f64; 4]> = (0..s.num_elements()).map(|e| s.field(e)).collect();
            s.step().unwrap();
            history.push(before);
        }
        let fields: Vec<u64> = (0..s.num_elements())
            .flat_map(|e| s.field(e).map(f64::to_bits))
            .collect();
        (s, history, fields)
    };
    let (s1, history, f1) = run(1);
    let (_, _, f2) = run(2);
    assert_eq!(f1, f2, "1 and 2 threads");
    assert_eq!(
        s1.averagings(),
        4,
        "at the start and after each of the 3 steps"
    );
    // The element's STATEV 3 averages its points' fieldNew of step 3: the field after step
    // 2; STATEV 2 their fieldOld, the field after step 1.
    for e in 0..s1.num_elements() {
        let mean = |f: [f64; 4]| f.iter().sum::<f64>() / 4.0;
        let (st, new, old) = (s1.state(e), mean(history[2][e]), mean(history[1][e]));
        assert!(
            (st[2] - new).abs() <= 1e-14 * new.abs(),
            "{e}: {} vs {new}",
            st[2]
        );
        assert!(
            (st[1] - old).abs() <= 1e-14 * old.abs(),
            "{e}: {} vs {old}",
            st[1]
        );
    }
}

/// With `interval` 3 the field is refreshed every third step and held in between.
#[test]
fn the_interval_holds_the_field_between_averagings() {
    let v = probe();
    let mut mesh = Mesh::rectangle(0.0, 2e-3, 0.0, 1e-3, 8, 4);
    mesh.perturb_interior(0.2);
    let mut p = Problem::new(mesh, probe_material(&v, &[1.0, 0.0, 0.0, 0.0]));
    p.nonlocal = Some(Averaging {
        state: 0,
        field: 2,
        radius: 0.3e-3,
        interval: 3,
        per_element: false,
    });
    let mut s = Solver::new(p).unwrap();
    for _ in 0..7 {
        s.step().unwrap();
    }
    assert_eq!(s.averagings(), 1 + 2);
    // Field index 2: the probe reads column 1, which the solver leaves zero.
    assert_eq!(s.state(0)[2], 0.0);
    assert!((s.field(0)[0] - 1.0).abs() < 1e-15);
}

#[test]
fn a_bad_averaging_is_refused() {
    let v = probe();
    for (a, want) in [
        (
            Averaging {
                state: 0,
                field: 0,
                radius: 0.0,
                interval: 1,
                per_element: false,
            },
            "radius > 0",
        ),
        (
            Averaging {
                state: 0,
                field: 0,
                radius: 1e-3,
                interval: 0,
                per_element: false,
            },
            "interval >= 1",
        ),
        (
            Averaging {
                state: 3,
                field: 0,
                radius: 1e-3,
                interval: 1,
                per_element: false,
            },
            "state variable 4 of 3",
        ),
    ] {
        let mut p = Problem::new(
            Mesh::rectangle(0.0, 1e-3, 0.0, 1e-3, 2, 2),
            probe_material(&v, &[1.0, 0.0, 0.0, 0.0]),
        );
        p.nonlocal = Some(a);
        let e = Solver::new(p).err().expect("refused").to_string();
        assert!(e.contains(want), "{e}");
    }
}

/// The stable step reads the material's stiffness only from increments at a held field: a
/// material whose stress also follows its field (here by a thousand times what its strain
/// gives it per step) keeps its elastic modulus, and with it the step. Averaging every step,
/// one averaging in [`STIFFNESS_PROBE`] is skipped for the measurement; at interval 3 the
/// steps in between serve.
#[test]
fn the_stable_step_ignores_the_stress_the_field_drives() {
    let v = common::field_driven();
    let m0 = K + 4.0 * G / 3.0;
    for interval in [1, 3] {
        let mesh = Mesh::rectangle(0.0, 1e-3, 0.0, 1e-3, 4, 4);
        // Compressed slowly from the top: some 1e-6 strain per step, K 1e-6 Pa of stress
        // from it; the field (the increments counted) moves by 1 a step, and with it the
        // stress by 1e-3 K, compressive, the same sense as the strain (so that the naive
        // estimate would read it as a stiffness).
        let mut p = Problem::new(
            mesh.clone(),
            Material {
                vumat: &v,
                name: "DRIFT".into(),
                props: vec![-1e-3 * K],
                state0: vec![0.0; 2],
                density: RHO,
                moduli: (K, G),
                integrated_state: Vec::new(),
            },
        );
        for i in 0..=mesh.nx {
            p.prescribed.push((mesh.node(i, 0), 1, 0.0));
            p.prescribed.push((mesh.node(i, mesh.ny), 1, -0.05));
        }
        p.nonlocal = Some(Averaging {
            state: 0,
            field: 0,
            radius: 0.3e-3,
            interval,
            per_element: false,
        });
        let mut s = Solver::new(p).unwrap();
        let dt0 = s.dt;
        for _ in 0..3 * STIFFNESS_PROBE {
            s.step().unwrap();
        }
        // The field did move: the counter's average is the step count (or its last refresh).
        assert!(s.field(0)[0] > 10.0, "{interval}: {:?}", s.field(0));
        for e in 0..s.num_elements() {
            let r = s.modulus(e) / m0;
            assert!(
                (r - 1.0).abs() < 0.05,
                "interval {interval}, element {e}: {r}"
            );
        }
        assert!(s.dt > 0.9 * dt0, "interval {interval}: {} from {dt0}", s.dt);
    }
}
