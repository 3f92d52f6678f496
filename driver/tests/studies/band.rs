//! The band problem of non-local breakage, shared by the band test (`driver/tests/band.rs`)
//! and the study `cargo bench -p breakage-driver --bench band`, which include this file.
//!
//! A plane-strain oedometric specimen of the built-in sand (4 x 8 mm, frictionless rigid
//! walls and base, the top platen at 0.5 m/s to 20 % axial strain, mass scaling 100, the
//! fully integrated element with the mean dilatation), a weaker zone (B = 0.05, a square
//! of a twelfth of the width: [`WEAK`]) at mid-height on its left, through the breakage
//! VUMAT in the explicit solver, local and non-local, on a series of meshes. The local model loses ellipticity on this path (see
//! "Where the local model is ill-posed") and its plastic shear strain splits into criss-cross
//! bands that thin with the element.
//!
//! The band's width is measured as the microscale of the plastic shear strain field ESP:
//! `l = sqrt(<e'^2> / <|grad e'|^2>)`, e' = ESP - its mean, the gradient by differences
//! between neighbouring elements. For a pattern of bands of width w it is proportional to
//! w. It is mesh objective where the pattern is. The dissipation is the body's total (DB +
//! DV + DQ over the volume, J/m).
//!

#![allow(dead_code)] // each of the band test and the band bench uses part of it

use breakage_driver::mill::material::Vumat;
use explicit_fe::{Averaging, Formulation, Material, Mesh, Problem, Solver, SolverParams};

/// Specimen width (m).
pub const W: f64 = 4e-3;
/// Specimen height (m).
pub const H: f64 = 8e-3;
/// Speed of the top platen (m/s).
pub const SPEED: f64 = 0.5;
/// Axial strain reached.
pub const STRAIN: f64 = 0.2;
/// The sand: the model's illustrative values (docs/model.md), theta of the mill's feed.
pub const SAND: [f64; 6] = [3.0e8, 2.0e8, 3.0e5, 1.3, 70.0, 0.871];
/// Bulk density (kg/m³).
pub const RHO: f64 = 1590.0;

/// How the material is averaged: the over-non-local factor, the steps between averagings
/// and the solver's threads.
#[derive(Debug, Clone, PartialEq)]
pub struct Averaged {
    /// The over-non-local factor m (PROPS(9)).
    pub m: f64,
    /// Steps between two averagings.
    pub interval: u64,
    /// The solver's threads (0: all).
    pub threads: usize,
    /// Average element by element ([`Averaging::per_element`]).
    pub per_element: bool,
    /// The solver's settings (its stable-step safety, bulk viscosity, ...).
    pub solver: SolverParams,
}

/// The solver's settings of the band runs: its defaults but for the stable step's safety
/// factor, 0.6. With the default 0.9 the non-local band on 48 x 96 (R/h = 10) breaks up into
/// a pattern of the element's size (microscale 0.256 mm against 0.787 mm on 24 x 48), which
/// more bulk viscosity (b1 = 0.19: 0.761 mm) or a shorter step (0.6: 0.798 mm; 0.45: 0.838;
/// 0.3: 0.810) removes: with the field lagging a step behind the strain, the explicit
/// coupling of neighbouring points through the average needs a shorter step than each point
/// alone shows (docs/nonlocal.md).
pub fn solver_default() -> SolverParams {
    SolverParams {
        safety: 0.6,
        ..SolverParams::default()
    }
}

/// What one run gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// The microscale of the plastic shear strain field (m).
    pub microscale: f64,
    /// The body's dissipation DB + DV + DQ (J/m).
    pub dissipation: f64,
    /// The smallest and largest ESP.
    pub esp: (f64, f64),
    /// VUMAT calls in which a point could not be integrated.
    pub failures: u64,
    /// Wall time (s).
    pub wall: f64,
    /// Steps taken.
    pub steps: u64,
}

/// Side of the weaker zone (m): a square at mid-height on the left wall, the same on every
/// mesh (one element of 12 x 24, four of 24 x 48, sixteen of 48 x 96), so that the meshes
/// discretise one problem.
pub const WEAK: f64 = W / 12.0;
/// Breakage of the weaker zone.
pub const WEAK_B: f64 = 0.05;

/// The elements (row-major on `nx` x `ny`) whose centroids lie in the weaker zone
/// `[0, WEAK] x [H/2, H/2 + WEAK]`; the one holding the zone's centre where none does.
pub fn weak_elements(nx: usize, ny: usize) -> Vec<usize> {
    let (hx, hy) = (W / nx as f64, H / ny as f64);
    let inside = |i: usize, j: usize| {
        let (x, y) = ((i as f64 + 0.5) * hx, (j as f64 + 0.5) * hy);
        x < WEAK && y > 0.5 * H && y < 0.5 * H + WEAK
    };
    let mut v: Vec<usize> = (0..ny)
        .flat_map(|j| (0..nx).map(move |i| (i, j)))
        .filter(|&(i, j)| inside(i, j))
        .map(|(i, j)| j * nx + i)
        .collect();
    if v.is_empty() {
        let i = ((0.5 * WEAK / hx) as usize).min(nx - 1);
        let j = (((0.5 * H + 0.5 * WEAK) / hy) as usize).min(ny - 1);
        v.push(j * nx + i);
    }
    v
}

/// The specimen on `n` x `2n` elements with interaction radius `radius` (m; 0: local).
///
/// # Panics
/// If the solver refuses the problem or the run stops (an inverted element, say).
pub fn oedometer(n: usize, radius: f64, set: &Averaged) -> Outcome {
    let t0 = std::time::Instant::now();
    let vumat = Vumat::builtin();
    let (nx, ny) = (n, 2 * n);
    let mesh = Mesh::rectangle(0.0, W, 0.0, H, nx, ny);
    let mut props = SAND.to_vec();
    if radius > 0.0 {
        props.extend([0.0, radius, set.m, 1.0]);
    }
    let mut p = Problem::new(
        mesh.clone(),
        Material {
            vumat: vumat.entry(),
            name: "SAND".into(),
            props,
            state0: vec![0.0; 10],
            density: RHO,
            moduli: (SAND[0], SAND[1]),
            integrated_state: vec![3, 4, 5],
        },
    );
    p.params = set.solver.clone();
    p.params.element = Formulation::Full;
    p.params.threads = set.threads;
    p.mass_scaling = 100.0;
    for j in 0..=ny {
        p.prescribed.push((mesh.node(0, j), 0, 0.0));
        p.prescribed.push((mesh.node(nx, j), 0, 0.0));
    }
    for i in 0..=nx {
        p.prescribed.push((mesh.node(i, 0), 1, 0.0));
        p.prescribed.push((mesh.node(i, ny), 1, -SPEED));
    }
    if radius > 0.0 {
        p.nonlocal = Some(Averaging {
            state: 9,
            field: 0,
            radius,
            interval: set.interval,
            per_element: set.per_element,
        });
    }
    let mut s = Solver::new(p).expect("the band problem");
    let mut weak = vec![0.0; 10];
    weak[0] = WEAK_B;
    for e in weak_elements(nx, ny) {
        s.set_state(e, &weak);
    }
    while s.time < STRAIN * H / SPEED {
        s.step().expect("the band run");
    }
    // ESP per element, row after row (the mesh is structured, elements row-major).
    let e: Vec<f64> = (0..s.num_elements()).map(|k| s.state(k)[2]).collect();
    let mean = e.iter().sum::<f64>() / e.len() as f64;
    let var = e.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / e.len() as f64;
    let h = W / nx as f64;
    let at = |i: usize, j: usize| e[j * nx + i];
    let (mut gx, mut cx, mut gy, mut cy) = (0.0, 0, 0.0, 0);
    for j in 0..ny {
        for i in 0..nx {
            if i + 1 < nx {
                gx += ((at(i + 1, j) - at(i, j)) / h).powi(2);
                cx += 1;
            }
            if j + 1 < ny {
                gy += ((at(i, j + 1) - at(i, j)) / h).powi(2);
                cy += 1;
            }
        }
    }
    let g2 = gx / cx as f64 + gy / cy as f64;
    Outcome {
        microscale: (var / g2).sqrt(),
        dissipation: s.energy.state_integrals.iter().take(3).sum(),
        esp: e
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            }),
        failures: s.material_failures,
        wall: t0.elapsed().as_secs_f64(),
        steps: s.steps,
    }
}
