//! What the benchmarks share: the parameters, the two material-point cases, the 136-point
//! VUMAT blocks built from them, the plain C reference materials, the reference strain
//! paths of the work-precision benchmarks and their log-log plot.

#![allow(dead_code)]

#[path = "../../tests/common/mod.rs"]
mod common;

use abaqus_host::{BlockShape, VumatBlock};
use breakage::model::{tensor, Sym};
use plotters::prelude::*;
use std::path::PathBuf;

/// Strain of each piece of a reference path (every increment size divides it).
pub const SEGMENT: f64 = 0.02;

pub const PROPS: [f64; 6] = [3.0e8, 2.0e8, 3.0e5, 1.3, 70.0, 0.871];
pub const NB: usize = 136;

/// A prestressed state (VUMAT order, tension positive) and an increment: elastic
/// unloading, or further crushing compression.
pub fn case(crushing: bool) -> ([f64; 6], [f64; 9], [f64; 6]) {
    // Isotropic precompression past p_cr (B about 0.1), computed once through the UMAT.
    let (mut s, mut v) = ([0.0; 6], [0.0; 9]);
    for _ in 0..20 {
        umat_call(&mut s, &mut v, &[-3e-3, -3e-3, -3e-3, 0.0, 0.0, 0.0]);
    }
    let d = if crushing {
        [-1e-4, -0.8e-4, -0.9e-4, 2e-5, -1e-5, 1.5e-5]
    } else {
        [1e-5, 0.5e-5, 0.8e-5, 1e-6, 0.0, -1e-6]
    };
    (s, v, d)
}

/// A plain C reference material compiled here with the system's C compiler at -O2: `src`
/// (relative to the crate) into `lib<name>.so`.
pub fn reference_library(src: &str, name: &str) -> abaqus_host::Library {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    let out = dir.join(format!("lib{name}.so"));
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(src);
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let ok = std::process::Command::new(&cc)
        .args([
            "-shared", "-fPIC", "-O2", "-Wall", "-Wextra", "-Werror", "-o",
        ])
        .arg(&out)
        .arg(&src)
        .arg("-lm")
        .status()
        .unwrap_or_else(|e| panic!("{cc}: {e}"))
        .success();
    assert!(ok, "{} did not compile", src.display());
    abaqus_host::Library::open(&out).expect("the reference library loads")
}

pub fn umat_call(s: &mut [f64; 6], v: &mut [f64; 9], d: &[f64; 6]) {
    let mut ddsdde = [0.0; 36];
    common::umat_call(&PROPS, 3, 3, s, v, d, &mut ddsdde);
}

pub fn tile<const N: usize>(x: &[f64; N]) -> Vec<f64> {
    (0..N * NB).map(|j| x[j / NB]).collect()
}

/// The 136-point VUMAT block (3D, 9 state variables) of a case, every point alike, ready to
/// call, and its strain increments (to copy in before each call: a VUMAT may write them).
pub fn vumat_case(crushing: bool) -> (VumatBlock, Vec<f64>) {
    let (s, v, d) = case(crushing);
    let vd = [d[0], d[1], d[2], d[3] / 2.0, d[5] / 2.0, d[4] / 2.0]; // tensor shear, VUMAT order
    let vs = [s[0], s[1], s[2], s[3], s[5], s[4]];
    let (so, vo, dd) = (tile(&vs), tile(&v), tile(&vd));
    let t = 1.0;
    let mut block = VumatBlock::new(BlockShape::three_d(NB, 9), PROPS.to_vec(), "SAND");
    (block.step_time, block.total_time, block.dt) = (t, t, t);
    block.density.fill(1590.0);
    block.stress_old.copy_from_slice(&so);
    block.state_old.copy_from_slice(&vo);
    block.strain_inc.copy_from_slice(&dd);
    (block, dd)
}

/// A reference strain path: an elastic precompression, then pieces of [`SEGMENT`] strain.
pub struct PathDef {
    pub name: &'static str,
    /// Elastic precompression, one step (model convention).
    pub pre: Sym,
    /// Unit directions of the SEGMENT-long pieces.
    pub segments: Vec<Sym>,
}

/// The four reference paths of the work-precision benchmarks: oedometric, isotropic,
/// constant-volume shear after isotropic precompression, a random 3D path; 12 % strain each.
pub fn paths() -> Vec<PathDef> {
    let iso = tensor::identity() / 3.0;
    let mut seed: u64 = 0x9e3779b97f4a7c15;
    let mut rnd = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let random: Vec<Sym> = (0..6)
        .map(|_| {
            let v = Sym::new(rnd(), rnd(), rnd(), rnd(), rnd(), rnd()) + tensor::identity() * 0.8;
            v / v.norm()
        })
        .collect();
    let shear = Sym::new(1.0, -1.0, 0.0, 0.0, 0.0, 0.6);
    vec![
        PathDef {
            name: "oedometric",
            pre: Sym::zeros(),
            segments: vec![Sym::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0); 6],
        },
        PathDef {
            name: "isotropic",
            pre: Sym::zeros(),
            segments: vec![iso * 3.0 / 3f64.sqrt(); 6],
        },
        PathDef {
            name: "constant-volume shear",
            pre: iso * 0.036,
            segments: vec![shear / shear.norm(); 6],
        },
        PathDef {
            name: "random 3D",
            pre: Sym::zeros(),
            segments: random,
        },
    ]
}

/// A log-log SVG of error series against `x_desc`, one line per series.
pub fn plot(
    path: &std::path::Path,
    caption: &str,
    x_desc: &str,
    series: &[(String, Vec<(f64, f64)>)],
) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    for (_, pts) in series {
        for &(x, y) in pts {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    let root = SVGBackend::new(path, (900, 620)).into_drawing_area();
    root.fill(&WHITE).unwrap();
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, ("sans-serif", 20))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(80)
        .build_cartesian_2d(
            (x0 / 1.3..x1 * 1.3).log_scale(),
            (y0 / 2.0..y1 * 2.0).log_scale(),
        )
        .unwrap();
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc("largest stress error along the path (relative)")
        .draw()
        .unwrap();
    for (i, (name, pts)) in series.iter().enumerate() {
        let c = Palette99::pick(i).to_rgba();
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
            .unwrap()
            .label(name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))
            .unwrap();
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .unwrap();
    root.present().unwrap();
}

/// The largest stress error relative to `smax` and B error of `res` (increments `k`
/// reference steps long) against `reference`.
pub fn errors(res: &[(Sym, f64)], reference: &[(Sym, f64)], k: usize, smax: f64) -> (f64, f64) {
    let (mut es, mut eb) = (0.0f64, 0.0f64);
    for (i, (s, b)) in res.iter().enumerate() {
        let (sr, br) = reference[(i + 1) * k - 1];
        es = es.max((s - sr).norm() / smax);
        eb = eb.max((b - br).abs());
    }
    (es, eb)
}

/// `target/<name>/`, created: where a benchmark writes its CSV, table and pictures.
pub fn output_dir(name: &str) -> PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .unwrap()
        .join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
