//! Mesh refinement of the default mill scene, on its steady state (MILL.md: the figures
//! converge), with the solver's speed: `cargo bench -p breakage-driver --bench
//! mill_refinement`. Writes `target/mill-refinement/table.md`: per mesh the steady-state
//! figures, then for every three meshes refined by the same ratio the Richardson-extrapolated
//! values and the observed order. Optional arguments: the meshes as AxB (default 3x24 6x48
//! 12x96), `--set key=value` (any scene key, repeatable), `--scene FILE` and
//! `--threads N` for the pool size.

use breakage_driver::mill::report::{summarize, Summary};
use breakage_driver::mill::run::run;
use breakage_driver::mill::scene::MillScene;
use breakage_driver::mill::vumat::Vumat;
use std::fmt::Write;

/// The steady-state figures compared across meshes.
const NAMES: [&str; 6] = [
    "specific energy [kWh/t]",
    "new surface per work [cm2/J]",
    "product B",
    "moment [N m/m]",
    "separating force [kN/m]",
    "m-dot [t s/(h m3)]",
];

/// Their values (NaN when the run did not reach steady state).
fn figures(m: &Summary) -> [f64; 6] {
    let nan = f64::NAN;
    let st = m.steady_state.steady;
    let p = m.steady_product;
    [
        p.map_or(nan, |p| p.specific_energy_kwh_per_t),
        p.map_or(nan, |p| 1e4 * p.new_surface_per_work_m2_per_j),
        p.map_or(nan, |p| p.product_b),
        st.map_or(nan, |s| s.moment_n_m_per_m),
        st.map_or(nan, |s| 1e-3 * s.separating_force_n_per_m),
        m.specific_throughput_constant_t_s_per_h_m3.unwrap_or(nan),
    ]
}

/// Richardson extrapolation from three meshes refined by `ratio`: the observed order and
/// the extrapolated value; `None` when the differences change sign or grow with refinement
/// (no asymptotic range).
fn richardson(f: [f64; 3], ratio: f64) -> Option<(f64, f64)> {
    let (d1, d2) = (f[1] - f[0], f[2] - f[1]);
    if d1 == 0.0 || d2 == 0.0 || d1.signum() != d2.signum() || !(d1 / d2).is_finite() {
        return None;
    }
    let p = (d1 / d2).ln() / ratio.ln();
    (p > 0.0).then(|| (p, f[2] + d2 / (ratio.powf(p) - 1.0)))
}

fn main() {
    let mut meshes = Vec::new();
    let mut threads = None;
    let mut sets = Vec::new();
    let mut scene = MillScene::builtin_default();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--threads" {
            threads = args.next().and_then(|v| v.parse::<usize>().ok());
        } else if a == "--set" {
            sets.extend(args.next());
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
        meshes = vec![(3, 24), (6, 48), (12, 96)];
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
    let names = NAMES;
    let mut table = format!(
        "{}: mesh refinement on the steady state ({} threads, {cpu}; settings {})\n\n\
         | mesh | rows | elements | steps | wall [s] | steady from [g/m] | {} | balance error |\n\
         |---|---|---|---|---|---|{}---|\n",
        scene.title,
        rayon::current_num_threads(),
        if sets.is_empty() {
            "as the scene".to_string()
        } else {
            sets.join(", ")
        },
        names.join(" | "),
        "---|".repeat(names.len()),
    );
    let mut rows: Vec<((usize, usize), Vec<f64>)> = Vec::new();
    for (nx, ny) in meshes {
        let mut s = scene.clone();
        s.set("mesh.across", &nx.to_string()).unwrap();
        s.set("mesh.along", &ny.to_string()).unwrap();
        eprintln!("running {nx} x {ny} ...");
        let r = match run(&s, &v, &mut |_| {}) {
            Ok(r) => r,
            Err(e) => {
                let _ = writeln!(table, "| {nx} x {ny} | {} | failed: {e} |", s.rows());
                continue;
            }
        };
        let m = summarize(&r).unwrap();
        let f = figures(&m);
        let _ = writeln!(
            table,
            "| {nx} x {ny} | {} | {} | {} | {:.1} | {} | {} | {:.1e} |",
            s.rows(),
            s.rows() * nx,
            r.steps,
            r.wall,
            m.steady_state
                .steady
                .map_or("not steady".to_string(), |st| format!(
                    "{:.1}",
                    1e3 * st.mass_passed_kg_per_m[0]
                )),
            f.iter()
                .map(|v| format!("{v:.4}"))
                .collect::<Vec<_>>()
                .join(" | "),
            m.balance_error
        );
        eprintln!("{}", table.lines().last().unwrap_or(""));
        rows.push(((nx, ny), f.to_vec()));
    }
    // Every three consecutive meshes refined by one ratio.
    for w in rows.windows(3) {
        let ratios = [
            w[1].0 .0 as f64 / w[0].0 .0 as f64,
            w[2].0 .0 as f64 / w[1].0 .0 as f64,
        ];
        if (ratios[0] - ratios[1]).abs() > 1e-9 {
            continue;
        }
        let _ = writeln!(
            table,
            "\nRichardson from {}x{}, {}x{}, {}x{} (ratio {}): extrapolated value (observed order); change of the finest pair\n",
            w[0].0 .0, w[0].0 .1, w[1].0 .0, w[1].0 .1, w[2].0 .0, w[2].0 .1, ratios[0]
        );
        for (k, name) in names.iter().enumerate() {
            let f = [w[0].1[k], w[1].1[k], w[2].1[k]];
            let change = (f[2] - f[1]) / f[2].abs().max(f64::MIN_POSITIVE);
            let _ = writeln!(
                table,
                "- {name}: {}; finest pair {:+.2} %",
                match richardson(f, ratios[0]) {
                    _ if f.iter().any(|v| v.is_nan()) => {
                        "no value: a mesh did not reach steady state".into()
                    }
                    Some((p, x)) => format!("{x:.4} (order {p:.2})"),
                    None => {
                        "no convergence (the differences change sign or grow)".into()
                    }
                },
                100.0 * change
            );
        }
    }
    println!("{table}");
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/mill-refinement");
    let _ = std::fs::create_dir_all(&dir);
    let _ = std::fs::write(dir.join("table.md"), &table);
}
