//! The band study of non-local breakage: `cargo bench -p breakage-driver --bench band`, on
//! the specimen of `driver/tests/studies/band.rs`.
//!
//! A plane-strain oedometric specimen of the built-in sand (4 x 8 mm, frictionless rigid
//! walls and base, the top platen at 0.5 m/s to 20 % axial strain, mass scaling 100, the
//! fully integrated element with the mean dilatation), one weaker element (B = 0.05) at
//! mid-height on its left, through the breakage VUMAT in the explicit solver, local and
//! non-local, on a series of meshes. The local model loses ellipticity on this path (see
//! "Where the local model is ill-posed") and its plastic shear strain splits into criss-cross
//! bands that thin with the element.
//!
//! The band's width is measured as the microscale of the plastic shear strain field ESP:
//! `l = sqrt(<e'^2> / <|grad e'|^2>)`, e' = ESP - its mean, the gradient by differences
//! between neighbouring elements. For a pattern of bands of width w it is proportional to
//! w. It is mesh objective where the pattern is. The dissipation is the body's total (DB +
//! DV + DQ over the volume, J/m).
//!
//! Writes `target/band/table.md`: per run the mesh, h, R/h, l, the dissipation, the ESP range,
//! the VUMAT calls with a failed point and the wall time; for every radius with three meshes
//! or more, the three-grid study of l and of the dissipation on its finest three.
//! Arguments: `--meshes 12,24,48` (elements across), `--radii 0,0.84e-3` (m), `--m 1`,
//! `--interval 1` (steps between averagings), `--threads 1`, `--per-element true` (average
//! element by element), `--safety 0.6` and `--bulk-linear 0.06` (the solver's stable-step
//! safety factor and linear bulk viscosity: `band::solver_default`), `--out DIR` (default `target/band`): the
//! defaults are the table of docs/nonlocal.md.

#[path = "../tests/studies/band.rs"]
mod band;

use band::{oedometer, Averaged, W};
#[path = "../tests/studies/convergence.rs"]
mod convergence;

use convergence::three_grids;
use std::fmt::Write;

struct Settings {
    meshes: Vec<usize>,
    radii: Vec<f64>,
    averaged: Averaged,
    out: std::path::PathBuf,
}

fn parse() -> Settings {
    let mut set = Settings {
        meshes: vec![12, 24, 48],
        radii: vec![0.0, 0.84e-3],
        averaged: Averaged {
            m: 1.0,
            interval: 1,
            threads: 1,
            per_element: true,
            solver: band::solver_default(),
        },
        out: std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/band"),
    };
    let args: Vec<String> = std::env::args().skip(1).collect();
    let list =
        |v: &str| -> Vec<f64> { v.split(',').map(|x| x.parse().expect("a number")).collect() };
    let mut k = 0;
    while k < args.len() {
        let value = args.get(k + 1).cloned().unwrap_or_default();
        match args[k].as_str() {
            "--meshes" => set.meshes = list(&value).iter().map(|&v| v as usize).collect(),
            "--radii" => set.radii = list(&value),
            "--m" => set.averaged.m = value.parse().expect("m"),
            "--interval" => set.averaged.interval = value.parse().expect("interval"),
            "--safety" => set.averaged.solver.safety = value.parse().expect("safety"),
            "--bulk-linear" => {
                set.averaged.solver.bulk_linear = value.parse().expect("bulk-linear")
            }
            "--threads" => set.averaged.threads = value.parse().expect("threads"),
            "--out" => set.out = value.into(),
            "--per-element" => set.averaged.per_element = value.parse().expect("true or false"),
            // cargo bench passes --bench
            _ => {
                k += 1;
                continue;
            }
        }
        k += 2;
    }
    set
}

fn main() {
    let set = parse();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Oedometric band study: 4 x 8 mm, 20 % axial strain, m = {}, averaging every {} steps{}, {} thread(s)\n",
        set.averaged.m,
        set.averaged.interval,
        if set.averaged.per_element { " element by element" } else { "" },
        set.averaged.threads
    );
    let _ = writeln!(
        out,
        "| R [mm] | mesh | h [mm] | R/h | microscale l [mm] | dissipation [J/m] | ESP range | calls with a failed point | steps | wall [s] |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|");
    let mut studies = String::new();
    for &r in &set.radii {
        let mut rows = Vec::new();
        for &n in &set.meshes {
            let o = oedometer(n, r, &set.averaged);
            let h = W / n as f64;
            let line = format!(
                "| {:.2} | {} x {} | {:.3} | {} | {:.3} | {:.3} | {:.3}-{:.3} | {} | {} | {:.1} |",
                1e3 * r,
                n,
                2 * n,
                1e3 * h,
                if r > 0.0 {
                    format!("{:.1}", r / h)
                } else {
                    "-".into()
                },
                1e3 * o.microscale,
                o.dissipation,
                o.esp.0,
                o.esp.1,
                o.failures,
                o.steps,
                o.wall
            );
            println!("{line}");
            let _ = writeln!(out, "{line}");
            rows.push((h, o));
        }
        if rows.len() >= 3 {
            let f = &rows[rows.len() - 3..];
            let hs = [f[2].0, f[1].0, f[0].0];
            for (name, v) in [
                (
                    "microscale",
                    [f[2].1.microscale, f[1].1.microscale, f[0].1.microscale],
                ),
                (
                    "dissipation",
                    [f[2].1.dissipation, f[1].1.dissipation, f[0].1.dissipation],
                ),
            ] {
                let _ = match three_grids(hs, v) {
                    Some(g) => writeln!(
                        studies,
                        "- R = {:.2} mm, {name}: finest pair {:.2} %, order {:.2}, extrapolated {:.4e}, GCI {:.2} %{}",
                        1e3 * r,
                        100.0 * g.finest_change,
                        g.order,
                        g.extrapolated,
                        100.0 * if g.asymptotic { g.gci_fine } else { g.conservative_gci },
                        if g.asymptotic { "" } else { " (not asymptotic: Roache's conservative band)" }
                    ),
                    None => writeln!(studies, "- R = {:.2} mm, {name}: no three-grid estimate", 1e3 * r),
                };
            }
        }
    }
    let _ = writeln!(out, "\n{studies}");
    print!("\n{studies}");
    std::fs::create_dir_all(&set.out).expect("the output directory");
    std::fs::write(set.out.join("table.md"), out).expect("table.md");
}
