//! Mesh refinement of the default mill scene, on its steady state (docs/convergence.md: the figures
//! converge), with the solver's speed: `cargo bench -p breakage-driver --bench
//! mill_refinement`. Writes `target/mill-refinement/table.md`: per mesh the steady-state
//! figures and the row-to-row banding along the symmetry line, then for every three
//! consecutive meshes, per figure, the observed order, the extrapolated value and the grid
//! convergence index of the finest mesh (Roache; Celik et al. 2008, any refinement ratios:
//! `breakage_driver::convergence`). Optional arguments: the meshes as AxB (default 6x48
//! 9x72 12x96), `--set key=value` (any scene key, repeatable), `--scene FILE`, `--threads N`
//! for the pool size, and `--collect DIR ...` to take the runs from `breakage mill`
//! output directories (their `summary.json` and `scene.toml`) instead of running them.
//! Draws `target/mill-refinement/profiles.svg`: eps_v, the plastic shear strain and B
//! across the channel at the wedge, the nip, the gap line and in the flake, the meshes
//! overlaid.

#[path = "../tests/studies/convergence.rs"]
mod convergence;

use breakage_driver::mill::material::Vumat;
use breakage_driver::mill::plots::profiles_chart;
use breakage_driver::mill::run::{run, Profile};
use breakage_driver::mill::scene::MillScene;
use breakage_driver::mill::summary::summarize;
use convergence::three_grids;
use serde_json::Value;
use std::fmt::Write;

/// The steady-state figures compared across meshes, with their path in `summary.json`
/// and a factor to the unit of the name.
const FIGURES: [(&str, &str, f64); 7] = [
    (
        "specific energy [kWh/t]",
        "steady_product.specific_energy_kwh_per_t",
        1.0,
    ),
    (
        "new surface per work [cm2/J]",
        "steady_product.new_surface_per_work_m2_per_j",
        1e4,
    ),
    ("product B", "steady_product.product_b", 1.0),
    (
        "moment [N m/m]",
        "steady_state.steady.moment_n_m_per_m",
        1.0,
    ),
    (
        "separating force [kN/m]",
        "steady_state.steady.separating_force_n_per_m",
        1e-3,
    ),
    (
        "m-dot [t s/(h m3)]",
        "specific_throughput_constant_t_s_per_h_m3",
        1.0,
    ),
    ("flake density [kg/m3]", "flake_density_kg_per_m3", 1.0),
];

/// A figure of a summary (NaN when absent: the run did not reach steady state).
fn figure(summary: &Value, path: &str, factor: f64) -> f64 {
    let mut v = summary;
    for key in path.split('.') {
        v = &v[key];
    }
    v.as_f64().map_or(f64::NAN, |x| factor * x)
}

/// One mesh's run: its size, what the table prints of it, its summary.
struct Mesh {
    across: usize,
    along: usize,
    rows: usize,
    steps: u64,
    wall: f64,
    summary: Value,
}

impl Mesh {
    fn label(&self) -> String {
        format!("{} x {}", self.across, self.along)
    }
}

fn main() {
    let mut meshes = Vec::new();
    let mut collect: Vec<String> = Vec::new();
    let mut threads = None;
    let mut sets = Vec::new();
    let mut scene = MillScene::builtin_default();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--threads" {
            threads = args.next().and_then(|v| v.parse::<usize>().ok());
        } else if a == "--set" {
            sets.extend(args.next());
        } else if a == "--collect" {
            // The output directories, up to the next flag (cargo bench appends --bench).
            collect.extend(args.by_ref().filter(|d| !d.starts_with("--")));
        } else if a == "--scene" {
            let path = args.next().expect("--scene FILE");
            let text = std::fs::read_to_string(&path).expect("scene file");
            scene = MillScene::from_toml(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
        } else if let Some((x, y)) = a.split_once('x') {
            if let (Ok(x), Ok(y)) = (x.parse::<usize>(), y.parse::<usize>()) {
                meshes.push((x, y));
            }
        }
        // cargo bench passes --bench; anything else is ignored.
    }
    for kv in &sets {
        let (k, v) = kv.split_once('=').expect("--set key=value");
        scene.set(k, v).unwrap_or_else(|e| panic!("{e}"));
    }
    if meshes.is_empty() {
        meshes = vec![(6, 48), (9, 72), (12, 96)];
    }
    if let Some(n) = threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .expect("thread pool");
    }
    let v = Vumat::builtin();
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|c| {
            c.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let mut runs: Vec<Mesh> = Vec::new();
    let mut table = String::new();
    if collect.is_empty() {
        for (nx, ny) in meshes {
            let mut s = scene.clone();
            s.set("mesh.across", &nx.to_string()).unwrap();
            s.set("mesh.along", &ny.to_string()).unwrap();
            eprintln!("running {nx} x {ny} ...");
            match run(&s, &v, &mut |_| {}) {
                Ok(r) if r.failure.is_some() => {
                    let _ = writeln!(table, "- {nx} x {ny}: {}", r.ended);
                }
                Ok(r) => runs.push(Mesh {
                    across: nx,
                    along: ny,
                    rows: s.rows(),
                    steps: r.steps,
                    wall: r.wall,
                    summary: serde_json::to_value(summarize(&r).unwrap()).unwrap(),
                }),
                Err(e) => {
                    let _ = writeln!(table, "- {nx} x {ny} failed: {e}");
                }
            }
        }
    } else {
        for dir in &collect {
            let dir = std::path::Path::new(dir);
            let read = |name: &str| {
                std::fs::read_to_string(dir.join(name))
                    .unwrap_or_else(|e| panic!("{}: {e}", dir.join(name).display()))
            };
            let s = MillScene::from_toml(&read("scene.toml")).unwrap_or_else(|e| panic!("{e}"));
            let summary: Value = serde_json::from_str(&read("summary.json")).unwrap();
            runs.push(Mesh {
                across: s.mesh.across,
                along: s.mesh.along,
                rows: s.rows(),
                steps: summary["steps"].as_u64().unwrap_or(0),
                wall: summary["wall_s"].as_f64().unwrap_or(f64::NAN),
                summary,
            });
        }
        runs.sort_by_key(|m| m.across);
    }
    let names: Vec<&str> = FIGURES.iter().map(|f| f.0).collect();
    let mut head = format!(
        "{}: mesh refinement on the steady state ({cpu}; settings {})\n\n\
         | mesh | rows | elements | steps | wall [s] | steady from [g/m] | {} | banding: eps_v per row, oscillation | stretch: windows' spread, halves' drift | balance error |\n\
         |---|---|---|---|---|---|{}---|---|---|\n",
        scene.title,
        if collect.is_empty() {
            if sets.is_empty() {
                "as the scene".to_string()
            } else {
                sets.join(", ")
            }
        } else {
            format!("collected from {}", collect.join(", "))
        },
        names.join(" | "),
        "---|".repeat(names.len()),
    );
    for m in &runs {
        let sm = &m.summary;
        let _ = writeln!(
            head,
            "| {} | {} | {} | {} | {:.1} | {} | {} | {:.4}, {:.4} | {:.1} %, {:.1} % | {:.1e} |",
            m.label(),
            m.rows,
            m.rows * m.across,
            m.steps,
            m.wall,
            sm["steady_state"]["steady"]["mass_passed_kg_per_m"][0]
                .as_f64()
                .map_or("not steady".to_string(), |v| format!("{:.1}", 1e3 * v)),
            FIGURES
                .iter()
                .map(|&(_, path, f)| format!("{:.4}", figure(sm, path, f)))
                .collect::<Vec<_>>()
                .join(" | "),
            figure(sm, "banding.eps_v_mean_step", 1.0),
            figure(sm, "banding.eps_v_oscillation", 1.0),
            figure(sm, "steady_state.spread", 100.0),
            figure(sm, "steady_state.drift", 100.0),
            figure(sm, "balance_error", 1.0),
        );
    }
    table = head + &table;
    // Every three consecutive meshes, h = 1 / across (the meshes keep their aspect).
    for w in runs.windows(3) {
        let h = [w[2].across, w[1].across, w[0].across].map(|n| 1.0 / n as f64);
        let _ = writeln!(
            table,
            "\nThree meshes {}, {}, {} (ratios {:.3}, {:.3}): per figure the finest value, the observed order, the extrapolated value and the fine-grid GCI (Celik et al. 2008; with a star where the grids are not asymptotic: oscillating, diverging (the finest pair differing more than the coarser) or of an order outside 0.5-4: then Roache's conservative band, order 1 and safety factor 3)\n\n\
             | figure | {} | {} | {} | order | extrapolated | GCI fine | asymptotic ratio | converging |\n|---|---|---|---|---|---|---|---|---|",
            w[0].label(), w[1].label(), w[2].label(), h[1] / h[0], h[2] / h[1],
            w[2].label(), w[1].label(), w[0].label()
        );
        for &(name, path, f) in &FIGURES {
            let phi = [&w[2], &w[1], &w[0]].map(|m| figure(&m.summary, path, f));
            let row = match three_grids(h, phi) {
                Some(g) => format!(
                    "{:.3} | {:.4} | {} | {:.2} | {}",
                    g.order,
                    g.extrapolated,
                    if g.asymptotic {
                        format!("{:.2} %", 100.0 * g.gci_fine)
                    } else {
                        format!("{:.1} % *", 100.0 * g.conservative_gci)
                    },
                    g.asymptotic_ratio,
                    if g.oscillatory {
                        "oscillating"
                    } else if g.diverging {
                        "diverging"
                    } else {
                        "monotone"
                    }
                ),
                None => "- | - | - | - | no estimate".into(),
            };
            let _ = writeln!(
                table,
                "| {name} | {:.4} | {:.4} | {:.4} | {row} |",
                phi[0], phi[1], phi[2]
            );
        }
    }
    println!("{table}");
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/mill-refinement");
    let _ = std::fs::create_dir_all(&dir);
    let _ = std::fs::write(dir.join("table.md"), &table);
    // The fields across the channel, every mesh overlaid (runs from builds before the
    // profiles were kept have none).
    let profiles: Vec<(String, Vec<Profile>)> = runs
        .iter()
        .filter_map(|m| {
            let p: Vec<Profile> = serde_json::from_value(m.summary["profiles"].clone()).ok()?;
            (!p.is_empty()).then(|| (m.label(), p))
        })
        .collect();
    if !profiles.is_empty() {
        let path = dir.join("profiles.svg");
        match profiles_chart(&path, &profiles) {
            Ok(()) => eprintln!("wrote {}", path.display()),
            Err(e) => eprintln!("{}: {e}", path.display()),
        }
    }
}
