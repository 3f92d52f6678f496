//! Parameter studies: one scene run for several values of one key, in parallel.

use super::report::{summarize, Summary};
use super::run::{run, MillRun, Progress};
use super::scene::MillScene;
use super::vumat::Vumat;
use rayon::prelude::*;

/// Default gap values (m).
pub const GAPS: [f64; 7] = [0.5e-3, 0.75e-3, 1.0e-3, 1.25e-3, 1.5e-3, 2.0e-3, 2.5e-3];
/// Default speed values (m/s).
pub const SPEEDS: [f64; 6] = [0.05, 0.1, 0.25, 0.5, 1.0, 2.0];

/// One point of a sweep.
pub struct Point {
    /// The value of the swept key.
    pub value: f64,
    /// The run, or why it failed.
    pub run: Result<(MillRun, Summary), String>,
}

/// Runs `base` with `key` set to each of `values`, in parallel on rayon's pool.
/// `progress(k, p)` reports on run `k`.
pub fn sweep(
    base: &MillScene,
    key: &str,
    values: &[f64],
    vumat: &Vumat,
    progress: &(dyn Fn(usize, Progress) + Sync),
) -> Result<Vec<Point>, String> {
    let scenes: Vec<MillScene> = values
        .iter()
        .map(|&v| {
            let mut s = base.clone();
            s.set(key, &format!("{v:e}"))?;
            s.title = format!("{} ({key} = {v})", base.title);
            // The runs share the threads: each takes one unless the scene says otherwise
            // (a run's own team would spin against the others).
            if s.solver.threads == 0 && values.len() > 1 {
                s.solver.threads = 1;
            }
            Ok(s)
        })
        .collect::<Result<_, String>>()?;
    Ok(scenes
        .par_iter()
        .enumerate()
        .map(|(k, s)| Point {
            value: values[k],
            run: run(s, vumat, &mut |p| progress(k, p)).and_then(|r| {
                let sum = summarize(&r)?;
                Ok((r, sum))
            }),
        })
        .collect())
}

/// The index of the point with the most new surface per unit moment work, among the runs
/// where the rollers mill (do more work than the feed pressure and gravity): where they do
/// not, the ratio's small denominator is the feed's doing, not the mill's.
pub fn best_surface_per_work(points: &[Point]) -> Option<usize> {
    best_index(points.iter().map(|p| {
        p.run
            .as_ref()
            .ok()
            .map(|(_, s)| (s.milled, s.headline().new_surface_per_work_m2_per_j))
    }))
}

/// The index of the largest finite value among the items marked eligible.
fn best_index(items: impl Iterator<Item = Option<(bool, f64)>>) -> Option<usize> {
    items
        .enumerate()
        .filter_map(|(k, it)| {
            it.filter(|&(ok, v)| ok && v.is_finite())
                .map(|(_, v)| (k, v))
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(k, _)| k)
}

/// The sweep's summary table (CSV).
pub fn table(key: &str, points: &[Point]) -> String {
    use std::fmt::Write;
    let mut o = format!(
        "{key},status,basis,product_B,D50_um,D80_um,reduction_ratio,specific_energy_J_per_kg,specific_energy_kWh_per_t,new_surface_m2_per_kg,new_surface_per_work_cm2_per_J,new_surface_per_total_work_cm2_per_J,milled,breakage_share_of_work,throughput_kg_per_s_per_m,throughput_classical_kg_per_s_per_m,mean_moment_N_m_per_m,speed_over_wave_speed,kinetic_over_internal,balance_error,wall_s\n"
    );
    for p in points {
        match &p.run {
            Ok((r, s)) => {
                let ke = r.energy.kinetic + r.energy.kinetic_out;
                let h = s.headline();
                let _ = writeln!(
                    o,
                    "{:e},ok,{},{:.5},{:.2},{:.2},{:.4},{:.2},{:.5},{:.5},{:.4},{:.4},{},{:.5},{:.5},{:.5},{:.5},{:.4e},{:.4e},{:.3e},{:.2}",
                    p.value,
                    if h.steady { "steady" } else { "whole_run" },
                    h.product_b,
                    h.d50_m * 1e6,
                    h.d80_m * 1e6,
                    s.fig(|p| p.feed_d10_d50_d80_m[2]) / h.d80_m,
                    h.specific_energy_kwh_per_t * super::report::J_PER_KG_PER_KWH_PER_T,
                    h.specific_energy_kwh_per_t,
                    h.new_surface_m2_per_kg,
                    1e4 * h.new_surface_per_work_m2_per_j,
                    1e4 * s.fig(|p| p.new_surface_per_total_work_m2_per_j),
                    s.milled,
                    s.fig(|p| p.breakage_share_of_work),
                    s.throughput_kg_per_s_per_m,
                    s.throughput_classical_kg_per_s_per_m,
                    s.mean_moment_n_m_per_m,
                    s.speed_over_wave_speed,
                    ke / r.energy.internal,
                    s.balance_error,
                    s.wall_s
                );
            }
            Err(e) => {
                let _ = writeln!(o, "{:e},\"failed: {}\"", p.value, e.replace('"', "'"));
            }
        }
    }
    o
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_optimum_ignores_runs_the_rollers_do_not_mill() {
        let items = [
            Some((true, 1.0)),
            Some((true, 3.0)),
            Some((false, 50.0)),
            None,
            Some((true, f64::NAN)),
            Some((true, 2.0)),
        ];
        assert_eq!(super::best_index(items.into_iter()), Some(1));
        assert_eq!(
            super::best_index([Some((false, 1.0)), None].into_iter()),
            None
        );
    }
}
