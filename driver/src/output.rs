//! What a material-point run writes: the CSV table, the admissibility and energy report.

use crate::run::{Row, RunStats};
use crate::scene::{Convention, Scene};
use breakage::abaqus::convert::stress_from_host;
use breakage::abaqus::Hypothesis;
use std::fmt::Write as _;

/// Derived quantities of one row.
#[derive(Debug, Clone, Copy)]
pub struct Derived {
    /// Mean pressure p = -tr σ / 3 (Pa, compression positive in either convention).
    pub p: f64,
    /// Deviator stress q = sqrt(3/2 s:s) (Pa).
    pub q: f64,
    /// Volumetric strain, compaction positive, -tr ε.
    pub eps_v: f64,
    /// Shear strain sqrt(2/3 e:e).
    pub eps_s: f64,
    /// Axial strain, compression positive, -ε11.
    pub axial: f64,
}

/// p, q, ε_v, ε_s of a row (ABAQUS-convention vectors, engineering shear strains).
pub fn derived(r: &Row) -> Derived {
    let s = &r.stress;
    let p = -(s[0] + s[1] + s[2]) / 3.0;
    let dev = [s[0] + p, s[1] + p, s[2] + p];
    let q = (1.5
        * (dev.iter().map(|v| v * v).sum::<f64>()
            + 2.0 * (s[3] * s[3] + s[4] * s[4] + s[5] * s[5])))
        .sqrt();
    let e = &r.strain;
    let tr = e[0] + e[1] + e[2];
    let de = [e[0] - tr / 3.0, e[1] - tr / 3.0, e[2] - tr / 3.0];
    let ee =
        de.iter().map(|v| v * v).sum::<f64>() + 0.5 * (e[3] * e[3] + e[4] * e[4] + e[5] * e[5]);
    Derived {
        p,
        q,
        eps_v: -tr,
        eps_s: (2.0 / 3.0 * ee).sqrt(),
        axial: -e[0],
    }
}

/// Whether the rows' STATEV follow the breakage layout (B, EVP, ESP, DB, DV, DQ, DT, ...).
pub fn breakage_layout(scene: &Scene) -> bool {
    scene.params.is_some() && scene.nstatv >= 6
}

/// The CSV header.
pub fn csv_header() -> String {
    [
        "time_s",
        "e11",
        "e22",
        "e33",
        "e12",
        "e13",
        "e23",
        "s11_Pa",
        "s22_Pa",
        "s33_Pa",
        "s12_Pa",
        "s13_Pa",
        "s23_Pa",
        "p_Pa",
        "q_Pa",
        "eps_v",
        "eps_s",
        "B",
        "free_energy_J_m3",
        "diss_breakage_J_m3",
        "diss_compaction_J_m3",
        "diss_friction_J_m3",
        "diss_opening_J_m3",
        "external_work_J_m3",
        "D10_m",
        "D50_m",
        "D80_m",
        "specific_surface_m2_kg",
        "new_surface_m2_kg",
        "stage",
        "newton",
    ]
    .join(",")
}

/// The CSV table: one row per accepted increment, full precision (shortest round-trip
/// representation). Strains and stresses in the scene's convention; p and ε_v compression
/// positive. Breakage and GSD columns are empty when the UMAT is not the breakage model.
pub fn csv(scene: &Scene, rows: &[Row]) -> String {
    let sign = scene.convention.sign();
    let layout = breakage_layout(scene);
    let mut out = csv_header();
    out.push('\n');
    let f = |v: f64| {
        if v.is_finite() {
            format!("{v}")
        } else {
            String::new()
        }
    };
    for r in rows {
        let d = derived(r);
        let mut cols: Vec<String> = vec![f(r.time)];
        cols.extend(r.strain.iter().map(|v| f(sign * v)));
        cols.extend(r.stress.iter().map(|v| f(sign * v)));
        cols.extend([f(d.p), f(d.q), f(d.eps_v), f(d.eps_s)]);
        if layout {
            let sv = |i: usize| r.statev.get(i).copied().unwrap_or(0.0);
            cols.extend([f(sv(0)), f(r.sse), f(sv(3)), f(sv(4)), f(sv(5)), f(sv(6))]);
        } else {
            cols.extend([
                String::new(),
                f(r.sse),
                String::new(),
                String::new(),
                String::new(),
                String::new(),
            ]);
        }
        cols.push(f(r.work));
        match (&scene.gsd, layout) {
            (Some(g), true) => {
                let b = r.statev[0].clamp(0.0, 1.0);
                for x in [10.0, 50.0, 80.0] {
                    cols.push(g.grading.characteristic_size(x, b).map_or(String::new(), f));
                }
                cols.push(f(g.grading.specific_surface(b, g.solid_density)));
                cols.push(f(g.grading.new_surface(b, g.solid_density)));
            }
            _ => cols.extend(std::iter::repeat_n(String::new(), 5)),
        }
        cols.push(format!("{}", r.stage + 1));
        cols.push(format!("{}", r.newton));
        out.push_str(&cols.join(","));
        out.push('\n');
    }
    out
}

/// The end-of-run checks: admissibility (breakage layout only) and the energy balance.
#[derive(Debug, Clone, Default)]
pub struct Checks {
    /// Every B in [0, 1) and non-decreasing.
    pub breakage_ok: bool,
    /// Every dissipation non-negative and non-decreasing.
    pub dissipation_ok: bool,
    /// Largest yield function value over the plastic, loaded increments.
    pub worst_yield: f64,
    /// |W - ΔΨ - ΔD| / max |W|.
    pub balance_error: f64,
    /// Final W, ΔΨ, ΔD (J/m³).
    pub energies: (f64, f64, f64),
}

/// Computes [`Checks`]; `None` when the UMAT is not the breakage model.
pub fn checks(scene: &Scene, rows: &[Row]) -> Option<Checks> {
    let par = scene.params.filter(|_| breakage_layout(scene))?;
    let mut c = Checks {
        breakage_ok: true,
        dissipation_ok: true,
        ..Checks::default()
    };
    let diss = |r: &Row| {
        (3..7)
            .map(|i| r.statev.get(i).copied().unwrap_or(0.0))
            .sum::<f64>()
    };
    let mut wmax: f64 = 0.0;
    for (k, r) in rows.iter().enumerate() {
        let b = r.statev[0];
        if !(0.0..1.0).contains(&b) {
            c.breakage_ok = false;
        }
        if k > 0 {
            let prev = &rows[k - 1];
            if b < prev.statev[0] {
                c.breakage_ok = false;
            }
            for i in 3..6.min(r.statev.len()) {
                if r.statev[i] < 0.0 || r.statev[i] < prev.statev[i] {
                    c.dissipation_ok = false;
                }
            }
            let open = r.statev.get(7).copied().unwrap_or(0.0) == 1.0;
            if r.statev[0] > prev.statev[0] && !open {
                let sig = stress_from_host(Hypothesis::Tridimensional, &r.stress);
                c.worst_yield = c
                    .worst_yield
                    .max(breakage::model::yield_value(&par, &sig, b));
            }
        }
        wmax = wmax.max(r.work.abs());
    }
    let (first, last) = (&rows[0], &rows[rows.len() - 1]);
    let w = last.work;
    let dpsi = last.sse - first.sse;
    let dd = diss(last) - diss(first);
    c.balance_error = if wmax > 0.0 {
        (w - dpsi - dd).abs() / wmax
    } else {
        0.0
    };
    c.energies = (w, dpsi, dd);
    Some(c)
}

/// The report printed at the end of a run (and written as report.txt).
pub fn report(scene: &Scene, rows: &[Row], stats: &RunStats, origin: &str, seconds: f64) -> String {
    let mut s = String::new();
    let last = &rows[rows.len() - 1];
    let d = derived(last);
    let conv = match scene.convention {
        Convention::Abaqus => "ABAQUS (tension positive)",
        Convention::Soil => "soil mechanics (compression positive)",
    };
    let _ = writeln!(s, "scene: {}", scene.title);
    let _ = writeln!(
        s,
        "material: {origin}; PROPS = {:?}; NSTATV = {}",
        scene.props, scene.nstatv
    );
    let _ = writeln!(s, "convention of the strain and stress columns: {conv}");
    let _ = writeln!(
        s,
        "{} stages, {} increments accepted in {:.1} ms; {} cut back ({} asked for by the UMAT through PNEWDT)",
        scene.stages.len(), stats.increments, 1e3 * seconds, stats.cuts, stats.pnewdt_cuts
    );
    if let Some((typical, worst)) = stats.newton_summary() {
        let n: usize = stats.newton_histogram.iter().sum();
        let _ = writeln!(s, "mixed control: {n} increments, Newton iterations typical {typical}, worst {worst}; histogram {:?}", stats.newton_histogram);
    }
    if let Some((e, si, t)) = stats.tangent_worst {
        let _ = writeln!(s, "tangent check: worst DDSDDE entry error {e:.3e} of max |DDSDDE| (stage {}, t = {t:.4} s)", si + 1);
    }
    let _ = writeln!(
        s,
        "end state: p = {:.6} MPa, q = {:.6} MPa, eps_v = {:.5}, axial strain = {:.5} (compression positive)",
        d.p / 1e6, d.q / 1e6, d.eps_v, d.axial
    );
    if let Some(c) = checks(scene, rows) {
        let ok = |b: bool| if b { "ok" } else { "VIOLATED" };
        let _ = writeln!(
            s,
            "breakage: B = {:.6} at the end; B in [0, 1) and non-decreasing: {}",
            last.statev[0],
            ok(c.breakage_ok)
        );
        let _ = writeln!(
            s,
            "dissipations non-negative and non-decreasing: {}",
            ok(c.dissipation_ok)
        );
        let _ = writeln!(
            s,
            "yield function after each crushing return: worst y = {:.2e} ({})",
            c.worst_yield,
            ok(c.worst_yield <= 1e-8)
        );
        let (w, dpsi, dd) = c.energies;
        let _ = writeln!(
            s,
            "energy: work {w:.6e} J/m3 = change of free energy {dpsi:.6e} + dissipation {dd:.6e}; balance error {:.2e} of the work",
            c.balance_error
        );
        if let Some(g) = &scene.gsd {
            let b = last.statev[0];
            let size = |x: f64| {
                g.grading
                    .characteristic_size(x, b)
                    .map_or(f64::NAN, |v| v * 1e3)
            };
            let _ = writeln!(
                s,
                "grading: D10 = {:.4} mm, D50 = {:.4} mm, D80 = {:.4} mm; new surface {:.4} m2/kg; breakage share of the dissipation {:.1} %",
                size(10.0), size(50.0), size(80.0), g.grading.new_surface(b, g.solid_density),
                100.0 * last.statev[3] / dd.max(f64::MIN_POSITIVE)
            );
        }
    }
    s
}
