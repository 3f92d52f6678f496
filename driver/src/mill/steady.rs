//! Steady state of a mill run, found on the time series: a stretch of a given passed mass
//! (from a given passed mass on: a continuous feed's start-up column first) that starts with
//! two consecutive windows that agree and in which every window's mean moment, mean
//! separating force, throughput, specific energy and product B stay within a tolerance of
//! their mean. The figures roll-mill and HPGR engineers use are then taken over that steady
//! stretch: the specific throughput constant m-dot = Q / (D L U) and the specific pressing
//! force F / (D L).

use super::series::Row;
use serde::Serialize;

/// How steady state is recognised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadySpec {
    /// Passed mass of one window (kg per m of roller, half model).
    pub window: f64,
    /// Largest relative difference between the two windows' moment, separating force,
    /// throughput and specific energy (-).
    pub tolerance: f64,
    /// Largest difference between the two windows' product B (-).
    pub b_tolerance: f64,
    /// Passed mass the steady figures are taken over, from the start of the first two
    /// windows that agree (kg/m; two windows if less).
    pub mass: f64,
    /// Passed mass before which no stretch starts (kg/m): with a continuous feed, the mass
    /// the column held at the start, so that the steady material is all feed that entered
    /// the running mill, none of the start-up's.
    pub from: f64,
}

impl SteadySpec {
    /// The search a scene asks for, its column having held `initial_mass` kg/m at the start:
    /// with a continuous feed no stretch starts before `run.steady_after` times that much
    /// has passed (`run.start_after` times, started from another run's state).
    pub fn of(scene: &super::scene::MillScene, initial_mass: f64) -> Self {
        let run = &scene.run;
        let after = if scene.starts_from_state() {
            run.start_after
        } else {
            run.steady_after
        };
        SteadySpec {
            window: run.steady_window,
            tolerance: run.steady_tolerance,
            b_tolerance: run.steady_b_tolerance,
            mass: run.steady_mass,
            from: if scene.feed.inflow {
                after * initial_mass
            } else {
                0.0
            },
        }
    }
}

/// The means over one stretch of passed mass.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stretch {
    /// Start and end times (s).
    pub time_s: [f64; 2],
    /// Passed mass at the start and at the end (kg/m, half model).
    pub mass_passed_kg_per_m: [f64; 2],
    /// Time-mean drive moment of one roller (N·m per m).
    pub moment_n_m_per_m: f64,
    /// Time-mean roll separating force (N per m).
    pub separating_force_n_per_m: f64,
    /// Mass through the gap per second (kg/s per m, half model).
    pub throughput_kg_per_s_per_m: f64,
    /// Moment work per passed mass over the stretch (J/kg).
    pub specific_energy_j_per_kg: f64,
    /// Mass-weighted B of the material that passed in the stretch (NaN for a material
    /// without B).
    pub product_b: f64,
}

/// Linear interpolation of `f` at the first row where the passed mass reaches `m`.
fn at_mass(rows: &[Row], m: f64, f: impl Fn(&Row) -> f64) -> Option<f64> {
    if rows.first()?.mass_passed >= m {
        return Some(f(&rows[0]));
    }
    rows.windows(2)
        .find(|w| w[0].mass_passed < m && w[1].mass_passed >= m)
        .map(|w| {
            let t = (m - w[0].mass_passed) / (w[1].mass_passed - w[0].mass_passed);
            f(&w[0]) + t * (f(&w[1]) - f(&w[0]))
        })
}

/// The means over the passed mass from `m0` to `m1` (kg/m); `None` if the run did not pass
/// that much.
pub fn stretch(rows: &[Row], m0: f64, m1: f64) -> Option<Stretch> {
    let t0 = at_mass(rows, m0, |r| r.time)?;
    let t1 = at_mass(rows, m1, |r| r.time)?;
    if t1 <= t0 || m1 <= m0 {
        return None;
    }
    let w0 = at_mass(rows, m0, |r| r.energy.roller_work)?;
    let w1 = at_mass(rows, m1, |r| r.energy.roller_work)?;
    // B of everything passed so far is b_passed; that of the stretch follows by difference.
    let bm = |m: f64| at_mass(rows, m, |r| r.b_passed * r.mass_passed);
    let product_b = match (bm(m0), bm(m1)) {
        (Some(a), Some(b)) => (b - a) / (m1 - m0),
        _ => f64::NAN,
    };
    // Time means by the trapezoidal rule over the rows inside, clipped to [t0, t1].
    let mean = |f: &dyn Fn(&Row) -> f64| {
        let mut integral = 0.0;
        for w in rows.windows(2) {
            let (a, b) = (w[0].time.max(t0), w[1].time.min(t1));
            if b > a {
                let lerp = |t: f64| {
                    let s = (t - w[0].time) / (w[1].time - w[0].time);
                    f(&w[0]) + s * (f(&w[1]) - f(&w[0]))
                };
                integral += 0.5 * (lerp(a) + lerp(b)) * (b - a);
            }
        }
        integral / (t1 - t0)
    };
    Some(Stretch {
        time_s: [t0, t1],
        mass_passed_kg_per_m: [m0, m1],
        moment_n_m_per_m: mean(&|r| r.moment),
        separating_force_n_per_m: mean(&|r| r.separating_force),
        throughput_kg_per_s_per_m: (m1 - m0) / (t1 - t0),
        specific_energy_j_per_kg: (w1 - w0) / (m1 - m0),
        product_b,
    })
}

/// Whether two stretches agree within the tolerances, and the largest relative difference.
fn agree(a: &Stretch, b: &Stretch, spec: &SteadySpec) -> (bool, f64) {
    let rel = |x: f64, y: f64| (x - y).abs() / x.abs().max(y.abs()).max(f64::MIN_POSITIVE);
    let worst = [
        rel(a.moment_n_m_per_m, b.moment_n_m_per_m),
        rel(a.separating_force_n_per_m, b.separating_force_n_per_m),
        rel(a.throughput_kg_per_s_per_m, b.throughput_kg_per_s_per_m),
        rel(a.specific_energy_j_per_kg, b.specific_energy_j_per_kg),
    ]
    .into_iter()
    .fold(0.0, f64::max);
    let db = (a.product_b - b.product_b).abs();
    let b_ok = db <= spec.b_tolerance || (a.product_b.is_nan() && b.product_b.is_nan());
    (
        worst <= spec.tolerance && b_ok && a.moment_n_m_per_m > 0.0,
        worst,
    )
}

/// How far each figure's windows stray from their mean over the steady stretch: the
/// scatter that goes with each steady figure.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Scatter {
    /// Largest relative deviation of a window's mean moment from the windows' mean (-).
    pub moment: f64,
    /// The same of the separating force (-).
    pub separating_force: f64,
    /// The same of the throughput (-).
    pub throughput: f64,
    /// The same of the specific energy (-).
    pub specific_energy: f64,
    /// Largest absolute deviation of a window's product B from the windows' mean (-; NaN for
    /// a material without B).
    pub b: f64,
}

impl Scatter {
    /// The scatter of `windows` (NaN with none).
    pub fn of(windows: &[Stretch]) -> Scatter {
        let n = windows.len() as f64;
        let dev = |f: fn(&Stretch) -> f64, relative: bool| {
            let mean = windows.iter().map(f).sum::<f64>() / n;
            let scale = if relative {
                mean.abs().max(f64::MIN_POSITIVE)
            } else {
                1.0
            };
            windows
                .iter()
                .map(|w| (f(w) - mean).abs() / scale)
                .fold(f64::NAN, f64::max)
        };
        Scatter {
            moment: dev(|s| s.moment_n_m_per_m, true),
            separating_force: dev(|s| s.separating_force_n_per_m, true),
            throughput: dev(|s| s.throughput_kg_per_s_per_m, true),
            specific_energy: dev(|s| s.specific_energy_j_per_kg, true),
            b: dev(|s| s.product_b, false),
        }
    }

    /// The largest relative scatter: of the moment, the force, the throughput and the
    /// specific energy (NaN with no windows).
    pub fn largest(&self) -> f64 {
        self.moment
            .max(self.separating_force)
            .max(self.throughput)
            .max(self.specific_energy)
    }

    /// All NaN: no steady stretch.
    fn none() -> Scatter {
        Scatter {
            moment: f64::NAN,
            separating_force: f64::NAN,
            throughput: f64::NAN,
            specific_energy: f64::NAN,
            b: f64::NAN,
        }
    }
}

/// Whether every one of `windows` agrees with their mean (each figure within the tolerance
/// of the mean, B within the B tolerance), and their scatter.
fn all_agree(windows: &[Stretch], spec: &SteadySpec) -> (bool, Scatter) {
    let sc = Scatter::of(windows);
    let b_ok = sc.b.is_nan() || sc.b <= spec.b_tolerance;
    let moving = windows.iter().all(|s| s.moment_n_m_per_m > 0.0);
    (
        windows.len() >= 2 && sc.largest() <= spec.tolerance && b_ok && moving,
        sc,
    )
}

/// What the search found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SteadyState {
    /// The steady stretch, if the run reached steady state: from the start of the first
    /// two windows that agree over `SteadySpec::mass` passed (or as far as the run got, two
    /// windows at least).
    pub steady: Option<Stretch>,
    /// Over the steady stretch, the largest relative deviation of any window in it from
    /// their mean (moment, separating force, throughput, specific energy): how well the
    /// steady state held (-).
    pub spread: f64,
    /// Over the steady stretch, the largest relative difference between its first and its
    /// second half (moment, separating force, throughput, specific energy): a drift that
    /// the windows' spread would not show (-).
    pub drift: f64,
    /// Over the steady stretch, each figure's windows' largest deviation from their mean.
    pub scatter: Scatter,
    /// The closest the windows came: the smallest largest relative difference seen (-).
    pub closest: f64,
    /// How many window pairs were compared.
    pub pairs: usize,
}

/// Looks for the steady stretch: the first passed mass m0 (on a grid of a quarter window)
/// from which the first two consecutive windows agree and every window up to
/// m0 + `spec.mass` (sliding by a quarter window) agrees with their mean. A run that has not passed that much yet, or never settled, is
/// not steady; `closest` is then the best first pair seen.
pub fn detect(rows: &[Row], spec: &SteadySpec) -> SteadyState {
    let total = rows.last().map_or(0.0, |r| r.mass_passed);
    let w = spec.window;
    let mut out = SteadyState {
        steady: None,
        closest: f64::INFINITY,
        pairs: 0,
        spread: f64::NAN,
        drift: f64::NAN,
        scatter: Scatter::none(),
    };
    if w.is_nan() || w <= 0.0 {
        return out;
    }
    let span = spec.mass.max(2.0 * w);
    let step = 0.25 * w;
    // The largest disagreement of the pair of windows starting at k (None if the rows do
    // not reach it).
    let pair = |k: f64| match (stretch(rows, k, k + w), stretch(rows, k + w, k + 2.0 * w)) {
        (Some(a), Some(b)) => Some(agree(&a, &b, spec)),
        _ => None,
    };
    let mut m0 = spec.from.max(0.0);
    while m0 + 2.0 * w <= total {
        if let Some((ok, worst)) = pair(m0) {
            out.pairs += 1;
            out.closest = out.closest.min(worst);
            if ok && m0 + span <= total * (1.0 + 1e-12) {
                // Every window in the stretch (sliding by a quarter window) against their
                // mean: a slow drift does not pass as steady.
                let mut windows = Vec::new();
                let mut k = m0;
                while k + w <= m0 + span * (1.0 + 1e-12) {
                    match stretch(rows, k, k + w) {
                        Some(s) => windows.push(s),
                        None => break,
                    }
                    k += step;
                }
                let (holds, scatter) = all_agree(&windows, spec);
                if holds {
                    let m1 = (m0 + span).min(total);
                    out.steady = stretch(rows, m0, m1);
                    let mid = 0.5 * (m0 + m1);
                    if let (Some(a), Some(b)) = (stretch(rows, m0, mid), stretch(rows, mid, m1)) {
                        out.drift = agree(&a, &b, spec).1;
                    }
                    out.spread = scatter.largest();
                    out.scatter = scatter;
                    return out;
                }
            }
        }
        m0 += step;
    }
    out
}

/// The specific throughput constant m-dot = Q / (D L U) of the mill (both rollers), in
/// t s / (h m³), from the half model's throughput (kg/s per m), the roller radius (m) and
/// the peripheral speed (m/s).
pub fn specific_throughput_constant(throughput_half: f64, radius: f64, speed: f64) -> f64 {
    let q_t_per_h_per_m = 2.0 * throughput_half * 3.6;
    q_t_per_h_per_m / (2.0 * radius * speed)
}

/// The specific pressing force F / (D L) in N/mm², from the separating force on one roller
/// (N per m of roller) and the roller radius (m).
pub fn specific_pressing_force(force: f64, radius: f64) -> f64 {
    force / (2.0 * radius) / 1e6
}

#[cfg(test)]
mod tests {
    use super::*;
    use explicit_fe::Energy;

    /// A run feeding at 0.3 kg/s after a start-up of 10 ms, with a moment that settles (or
    /// keeps decaying, as a finite column's does), on 1 ms rows.
    fn rows(t_end: f64, settle: bool) -> Vec<Row> {
        (0..=(t_end / 1e-3) as usize)
            .map(|k| {
                let t = k as f64 * 1e-3;
                let rate = 0.3;
                let started = (t - 0.01).max(0.0);
                let moment = if settle {
                    200.0 * (1.0 - (-t / 0.005).exp())
                } else {
                    500.0 * (-t / 0.02).exp()
                };
                let mass = rate * started;
                Row {
                    time: t,
                    dt: 1e-6,
                    omega: 2.5,
                    moment,
                    separating_force: 200.0 * moment,
                    energy: Energy {
                        roller_work: if settle {
                            // ∫ M ω dt of the settled moment, for the rows used.
                            200.0 * 2.5 * (t - 0.005 * (1.0 - (-t / 0.005).exp()))
                        } else {
                            500.0 * 2.5 * 0.02 * (1.0 - (-t / 0.02).exp())
                        },
                        ..Energy::default()
                    },
                    mass_passed: mass,
                    b_passed: if mass > 0.0 { 0.5 } else { 0.0 },
                    penetration: 0.0,
                    active: 1,
                    touching: 1,
                }
            })
            .collect()
    }

    #[test]
    fn a_settled_run_is_found_steady_and_its_means_are_right() {
        let r = rows(0.2, true);
        let spec = SteadySpec {
            window: 0.006,
            tolerance: 0.02,
            b_tolerance: 0.01,
            mass: 0.012,
            from: 0.0,
        };
        let s = detect(&r, &spec);
        let st = s.steady.expect("steady");
        assert!((st.throughput_kg_per_s_per_m - 0.3).abs() < 1e-9);
        assert!((st.moment_n_m_per_m - 200.0).abs() < 4.0, "{st:?}");
        assert!((st.separating_force_n_per_m / st.moment_n_m_per_m - 200.0).abs() < 1e-6);
        assert!((st.product_b - 0.5).abs() < 1e-9);
        // Energy per mass in the steady stretch: M ω / rate.
        assert!((st.specific_energy_j_per_kg - 200.0 * 2.5 / 0.3).abs() < 0.03 * 1667.0);
    }

    #[test]
    fn a_decaying_moment_never_reaches_steady_state() {
        let r = rows(0.1, false);
        let spec = SteadySpec {
            window: 0.003,
            tolerance: 0.05,
            b_tolerance: 0.01,
            mass: 0.006,
            from: 0.0,
        };
        let s = detect(&r, &spec);
        assert!(s.steady.is_none(), "{s:?}");
        assert!(s.pairs > 10 && s.closest > 0.05, "{s:?}");
    }

    /// A moment that settles, then steps up by 20 % at 60 ms and stays there: the first
    /// pair of windows agrees before the step, but the stretch must hold over the whole
    /// steady mass, so steady state is only found after the step.
    #[test]
    fn a_stretch_that_does_not_hold_is_not_steady() {
        let mut r = rows(0.3, true);
        for row in r.iter_mut() {
            if row.time > 0.06 {
                row.moment *= 1.2;
                row.separating_force *= 1.2;
            }
        }
        // The moment work of the rows as the trapezoidal rule of the moment.
        for k in 1..r.len() {
            let dw = 0.5 * (r[k - 1].moment + r[k].moment) * 2.5 * (r[k].time - r[k - 1].time);
            r[k].energy.roller_work = r[k - 1].energy.roller_work + dw;
        }
        let spec = SteadySpec {
            window: 0.006,
            tolerance: 0.05,
            b_tolerance: 0.01,
            mass: 0.024,
            from: 0.0,
        };
        let st = detect(&r, &spec).steady.expect("steady after the step");
        assert!(st.time_s[0] > 0.05, "{st:?}");
        assert!((st.moment_n_m_per_m - 240.0).abs() < 4.0, "{st:?}");
        // Two windows only (the old rule) would have stopped before the step.
        let two = SteadySpec {
            mass: 0.012,
            ..spec
        };
        assert!(detect(&r, &two).steady.expect("steady").time_s[0] < 0.05);
    }

    /// A moment that creeps up by 1 per second (2 % over a 40 ms stretch) passes the
    /// windows' test at 5 %, and the drift says how much its halves differ; a settled one
    /// shows none.
    #[test]
    fn the_drift_is_the_difference_of_the_stretch_halves() {
        let spec = SteadySpec {
            window: 0.003,
            tolerance: 0.05,
            b_tolerance: 0.01,
            mass: 0.012,
            from: 0.015,
        };
        let settled = detect(&rows(0.3, true), &spec);
        assert!(settled.drift < 1e-4, "{settled:?}");
        let mut r = rows(0.3, true);
        for row in r.iter_mut() {
            row.moment *= 1.0 + row.time;
            row.separating_force *= 1.0 + row.time;
        }
        for k in 1..r.len() {
            let dw = 0.5 * (r[k - 1].moment + r[k].moment) * 2.5 * (r[k].time - r[k - 1].time);
            r[k].energy.roller_work = r[k - 1].energy.roller_work + dw;
        }
        let s = detect(&r, &spec);
        let st = s.steady.expect("steady");
        let [t0, t1] = st.time_s;
        // The halves' means lie (t1 - t0) / 2 apart on a line of slope 1 per second.
        let expected = 0.5 * (t1 - t0) / (1.0 + 0.75 * t1 + 0.25 * t0);
        assert!(
            (s.drift - expected).abs() < 0.05 * expected,
            "{s:?} vs {expected}"
        );
        assert!(s.spread < 0.05 && s.drift > 0.015, "{s:?}");
        // The spread is the largest of the figures' scatters; the creeping moment's is about
        // half its change over the stretch, B's none.
        let sc = s.scatter;
        let worst = sc
            .moment
            .max(sc.separating_force)
            .max(sc.throughput)
            .max(sc.specific_energy);
        assert_eq!(worst, s.spread);
        assert!(sc.throughput < 1e-9 && sc.b < 1e-12, "{sc:?}");
        assert!(
            sc.moment > 0.5 * s.drift && sc.moment < 1.5 * s.drift,
            "{sc:?}"
        );
    }

    #[test]
    fn hpgr_units() {
        // Q = 2 x 0.35 kg/s/m = 2.52 t/h per m; D = 0.2 m, U = 0.25 m/s: 50.4 t s/(h m3).
        assert!((specific_throughput_constant(0.35, 0.1, 0.25) - 50.4).abs() < 1e-9);
        // 47 kN/m on a 0.2 m roller: 0.235 N/mm2.
        assert!((specific_pressing_force(47e3, 0.1) - 0.235).abs() < 1e-12);
    }
}
