//! Work-precision benchmark of the integration schemes (a bench binary, not a timed test):
//! `cargo bench --bench work_precision`. For four reference paths (oedometric, isotropic,
//! constant-volume shear after isotropic precompression, a random 3D path) and increment
//! sizes from 1e-4 to 2e-2 strain, each scheme's largest error along the path (stress,
//! relative to the path's largest stress; B, absolute) against a 1e-5-step reference, and
//! its time per call with the consistent tangent. The baseline is what hand-written UMATs
//! usually do: plain backward Euler with a forward-difference tangent (7 solves a call).
//! Writes target/work-precision/work_precision.csv, one SVG per path, and a table.

#[path = "shared/mod.rs"]
mod shared;

use breakage::model::{backward_euler, integrate, Params, Scheme, Settings, State, Sym};
use shared::{errors, output_dir, paths, plot, PathDef, SEGMENT};
use std::fmt::Write as _;
use std::time::Instant;

const SIZES: [f64; 8] = [1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 4e-3, 1e-2, 2e-2];
const REF_STEP: f64 = 1e-5;

#[derive(Clone, Copy)]
enum Method {
    Scheme(&'static str, Settings),
    FdBaseline,
}

fn methods() -> Vec<Method> {
    let s = |scheme, accuracy| Settings {
        scheme,
        accuracy,
        ..Settings::default()
    };
    vec![
        Method::Scheme("backward Euler", Settings::backward_euler()),
        Method::Scheme("BE split at onset", s(Scheme::SplitAtOnset, 0.0)),
        Method::Scheme("substepping 1e-2", s(Scheme::Substepping, 1e-2)),
        Method::Scheme("substepping 1e-3", s(Scheme::Substepping, 1e-3)),
        Method::Scheme("Richardson 1e-2", s(Scheme::Richardson, 1e-2)),
        Method::Scheme("Richardson 5e-3", s(Scheme::Richardson, 5e-3)),
        Method::Scheme("Richardson 3e-3", s(Scheme::Richardson, 3e-3)),
        Method::Scheme("Richardson 1e-3", s(Scheme::Richardson, 1e-3)),
        Method::Scheme("Richardson 1e-4", s(Scheme::Richardson, 1e-4)),
        Method::FdBaseline,
    ]
}

fn name(m: &Method) -> &'static str {
    match m {
        Method::Scheme(n, _) => n,
        Method::FdBaseline => "BE + forward-difference tangent",
    }
}

/// One call as a UMAT would make it: the update and a tangent.
fn call(par: &Params, st: &State, d: &Sym, m: &Method) -> State {
    match m {
        Method::Scheme(_, set) => integrate(par, st, d, set, true).unwrap().state,
        Method::FdBaseline => {
            let set = Settings::backward_euler();
            let u = backward_euler(par, st, d, &set, false, false).unwrap();
            let h = 1e-8;
            let mut c = [[0.0; 6]; 6];
            for (j, col) in c.iter_mut().enumerate() {
                let mut dp = *d;
                dp[j] += h;
                let sp = backward_euler(par, st, &dp, &set, false, false)
                    .unwrap()
                    .state
                    .stress;
                for i in 0..6 {
                    col[i] = (sp[i] - u.state.stress[i]) / h;
                }
            }
            std::hint::black_box(c);
            u.state
        }
    }
}

/// Runs a path with increment `h`; returns the (stress, B) after each increment and the
/// number of calls.
fn run(par: &Params, p: &PathDef, h: f64, m: &Method) -> Vec<(Sym, f64)> {
    let mut st = State::virgin();
    st = integrate(par, &st, &p.pre, &Settings::backward_euler(), false)
        .unwrap()
        .state;
    let n = (SEGMENT / h).round() as usize;
    let mut out = Vec::with_capacity(n * p.segments.len());
    for dir in &p.segments {
        let d = dir * (SEGMENT / n as f64);
        for _ in 0..n {
            st = call(par, &st, &d, m);
            out.push((st.stress, st.b));
        }
    }
    out
}

fn main() {
    let par = Params::quartz_sand();
    let dir = output_dir("work-precision");
    let mut csv = String::from("path,scheme,increment,stress_error,b_error,ns_per_call\n");
    let mut table = String::from(
        "| path | scheme | stress error | B error | ns per call |\n|---|---|---|---|---|\n",
    );
    let reference_method = Method::Scheme(
        "reference",
        Settings {
            scheme: Scheme::Richardson,
            accuracy: 1e-7,
            ..Settings::default()
        },
    );
    for p in paths() {
        let reference = run(&par, &p, REF_STEP, &reference_method);
        // The reference's own uncertainty: against plain backward Euler at 1e-6 steps.
        let check = run(
            &par,
            &p,
            1e-6,
            &Method::Scheme("check", Settings::backward_euler()),
        );
        let smax = reference.iter().map(|r| r.0.norm()).fold(0.0, f64::max);
        let ref_err = reference
            .iter()
            .enumerate()
            .map(|(i, r)| (r.0 - check[(i + 1) * 10 - 1].0).norm() / smax)
            .fold(0.0, f64::max);
        println!("{}: reference (Richardson 1e-7, 1e-5 steps) vs backward Euler at 1e-6: {ref_err:.1e}; final B {:.3}", p.name, reference.last().unwrap().1);
        let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
        for m in methods() {
            let mut pts = Vec::new();
            for &h in &SIZES {
                let k = (h / REF_STEP).round() as usize;
                let res = run(&par, &p, h, &m);
                let (es, eb) = errors(&res, &reference, k, smax);
                // Time: repeat the path until 30 ms have passed.
                let (mut calls, t0) = (0usize, Instant::now());
                while t0.elapsed().as_secs_f64() < 0.03 {
                    calls += std::hint::black_box(run(&par, &p, h, &m)).len();
                }
                let ns = t0.elapsed().as_secs_f64() * 1e9 / calls as f64;
                let _ = writeln!(csv, "{},{},{h},{es},{eb},{ns}", p.name, name(&m));
                if h == 4e-3 {
                    let _ = writeln!(
                        table,
                        "| {} | {} | {:.3} % | {:.1e} | {:.0} |",
                        p.name,
                        name(&m),
                        100.0 * es,
                        eb,
                        ns
                    );
                }
                pts.push((ns, es.max(1e-12)));
            }
            series.push((name(&m).to_string(), pts));
        }
        plot(
            &dir.join(format!("{}.svg", p.name.replace(' ', "_"))),
            &format!("work precision, {} path (increments 1e-4 to 2e-2)", p.name),
            "time per call with tangent [ns]",
            &series,
        );
    }
    std::fs::write(dir.join("work_precision.csv"), &csv).unwrap();
    std::fs::write(dir.join("table.md"), &table).unwrap();
    println!("\nat 0.4 % strain increments (4e-3):\n{table}");
    println!("wrote {}", dir.display());
}
