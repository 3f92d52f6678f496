//! What a material-point run writes: the CSV table, the admissibility and energy report.

use crate::library::BreakageLayout;
use crate::point::material::Umat;
use crate::point::run::{Row, RunStats};
use crate::point::scene::{Convention, Scene};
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
}

/// The loaded direction of a run (0, 1, 2 for 11, 22, 33): the direct strain that moved
/// most over it, the first of equals (an isotropic path, 11). An oedometric or triaxial
/// preset loads 11; a raw stage may load any.
pub fn loaded_axis(rows: &[Row]) -> usize {
    let most = |i: usize| rows.iter().map(|r| r.strain[i].abs()).fold(0.0, f64::max);
    let m = [most(0), most(1), most(2)];
    let top = m[0].max(m[1]).max(m[2]);
    (0..3).find(|&i| m[i] >= top * (1.0 - 1e-9)).unwrap_or(0)
}

/// The axial strain of a row along `axis` ([`loaded_axis`]), compression positive.
pub fn axial_strain(r: &Row, axis: usize) -> f64 {
    -r.strain[axis]
}

/// The name of a direct component (0, 1, 2: `e11`, `e22`, `e33`).
pub fn direct_name(axis: usize) -> &'static str {
    ["e11", "e22", "e33"][axis.min(2)]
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
    }
}

/// The CSV header; a foreign UMAT's STATEV follow as `statev_1` ... `statev_N`.
pub fn csv_header(foreign_statev: usize) -> String {
    let mut h = [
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
    .join(",");
    for i in 1..=foreign_statev {
        h.push_str(&format!(",statev_{i}"));
    }
    h
}

/// The CSV table: one row per accepted increment, full precision (shortest round-trip
/// representation). Strains and stresses in the scene's convention; p and ε_v compression
/// positive. Breakage and GSD columns are empty when the UMAT is not the breakage model.
pub fn csv(scene: &Scene, rows: &[Row], layout: Option<BreakageLayout>) -> String {
    let sign = scene.convention.sign();
    let foreign = if layout.is_some() { 0 } else { scene.nstatv };
    let mut out = csv_header(foreign);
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
        if let Some(l) = layout {
            let sv = |i: usize| r.statev.get(i).copied().unwrap_or(0.0);
            let [db, dv, dq] = l.dissipations;
            cols.extend([
                f(sv(l.b)),
                f(r.sse),
                f(sv(db)),
                f(sv(dv)),
                f(sv(dq)),
                f(l.opening.map_or(0.0, sv)),
            ]);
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
            (Some(g), Some(l)) => {
                let b = r.statev[l.b].clamp(0.0, 1.0);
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
        if foreign > 0 {
            cols.extend(r.statev.iter().map(|&v| f(v)));
        }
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
pub fn checks(scene: &Scene, rows: &[Row], layout: Option<BreakageLayout>) -> Option<Checks> {
    let l = layout?;
    let par = scene.params?;
    let mut c = Checks {
        breakage_ok: true,
        dissipation_ok: true,
        ..Checks::default()
    };
    let diss = |r: &Row| {
        l.all_dissipations()
            .map(|i| r.statev.get(i).copied().unwrap_or(0.0))
            .sum::<f64>()
    };
    let mut wmax: f64 = 0.0;
    for (k, r) in rows.iter().enumerate() {
        let b = r.statev[l.b];
        if !(0.0..1.0).contains(&b) {
            c.breakage_ok = false;
        }
        if k > 0 {
            let prev = &rows[k - 1];
            if b < prev.statev[l.b] {
                c.breakage_ok = false;
            }
            for i in l.all_dissipations() {
                if r.statev[i] < 0.0 || r.statev[i] < prev.statev[i] {
                    c.dissipation_ok = false;
                }
            }
            let open = l.open.is_some_and(|i| r.statev[i] == 1.0);
            if b > prev.statev[l.b] && !open {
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
pub fn report(scene: &Scene, rows: &[Row], stats: &RunStats, umat: &Umat, seconds: f64) -> String {
    let origin = &umat.origin;
    let layout = umat.breakage_layout(scene);
    let mut s = String::new();
    let last = &rows[rows.len() - 1];
    let d = derived(last);
    let axis = loaded_axis(rows);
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
    if stats.secant_increments > 0 {
        let _ = writeln!(
            s,
            "mixed control: on {} increments Newton on the UMAT's DDSDDE reduced the residual by only {:.3} per iteration at worst (DDSDDE is inconsistent with the stress update, e.g. too stiff); secant (Broyden) updates took over{}",
            stats.secant_increments,
            stats.worst_contraction,
            if stats.difference_increments > 0 {
                format!(", and a difference Jacobian on {} of them", stats.difference_increments)
            } else {
                String::new()
            }
        );
    }
    if let Some(c) = &stats.tangent {
        const NAMES: [&str; 6] = ["11", "22", "33", "12", "13", "23"];
        let (i, j) = c.component;
        let _ = writeln!(
            s,
            "tangent check: worst DDSDDE entry error {:.3e} of max |DDSDDE|, at dS{}/dE{} (DDSDDE({}, {})), increment {} (stage {}, t = {:.4} s); {} of {} increments above {:.0e}",
            c.worst, NAMES[i], NAMES[j], i + 1, j + 1, c.increment, c.stage + 1, c.time, c.exceeding, c.checked, c.tolerance
        );
    }
    let _ = writeln!(
        s,
        "end state: p = {:.6} MPa, q = {:.6} MPa, eps_v = {:.5}, axial strain = {:.5} ({}, the loaded direction; compression positive)",
        d.p / 1e6, d.q / 1e6, d.eps_v, axial_strain(last, axis), direct_name(axis)
    );
    if let Some(c) = checks(scene, rows, layout) {
        let l = layout.expect("checks need the layout");
        let ok = |b: bool| if b { "ok" } else { "VIOLATED" };
        let _ = writeln!(
            s,
            "breakage: B = {:.6} at the end; B in [0, 1) and non-decreasing: {}",
            last.statev[l.b],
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
            let b = last.statev[l.b];
            let size = |x: f64| {
                g.grading
                    .characteristic_size(x, b)
                    .map_or(f64::NAN, |v| v * 1e3)
            };
            let _ = writeln!(
                s,
                "grading: D10 = {:.4} mm, D50 = {:.4} mm, D80 = {:.4} mm; new surface {:.4} m2/kg; breakage share of the dissipation {:.1} %",
                size(10.0), size(50.0), size(80.0), g.grading.new_surface(b, g.solid_density),
                100.0 * last.statev[l.dissipations[0]] / dd.max(f64::MIN_POSITIVE)
            );
        }
    } else {
        let why = if umat.breakage.is_some() {
            "the breakage library, but the scene's PROPS are not its parameters or NSTATV leaves no room for its state"
        } else {
            "not the breakage material (the library does not say it is)"
        };
        let _ = writeln!(
            s,
            "material: {why}: no breakage checks, STATEV written as the columns statev_1 ... statev_{}",
            scene.nstatv
        );
        let (first, last) = (&rows[0], &rows[rows.len() - 1]);
        let first_sse = if first.sse.is_finite() {
            first.sse
        } else {
            0.0
        };
        let first_spd = if first.spd.is_finite() {
            first.spd
        } else {
            0.0
        };
        let (w, dsse, dspd) = (last.work, last.sse - first_sse, last.spd - first_spd);
        if dsse != 0.0 || dspd != 0.0 {
            let wmax = rows.iter().fold(0.0f64, |m, r| m.max(r.work.abs()));
            let _ = writeln!(
                s,
                "energy (from the UMAT's SSE and SPD): work {w:.6e} J/m3 = elastic {dsse:.6e} + dissipated {dspd:.6e}; balance error {:.2e} of the work",
                (w - dsse - dspd).abs() / wmax.max(f64::MIN_POSITIVE)
            );
        } else {
            let _ = writeln!(
                s,
                "energy: work {w:.6e} J/m3 (the UMAT writes no SSE or SPD)"
            );
        }
    }
    s
}
