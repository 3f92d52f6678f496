//! The sampling error of the steady figures. Each is a mean over the steady stretch, whose
//! windows scatter by 1-5 %; the scatter says how far one window strays, not how well the
//! stretch's mean is known. That is the standard error, taken here by non-overlapping batch
//! means (e.g. Law and Kelton, *Simulation Modeling and Analysis*, ch. 9): the stretch is cut
//! into batches of equal passed mass, each batch's figure computed as the stretch's is, and
//! the standard error is their standard deviation over √(batches), with the neighbouring
//! batches' covariance (a negative one is where the batches end, not noise: the mass passes
//! the gap in rows of elements, and a long batch is followed by a short one; where that is
//! all there is, the error errs on the safe side, by up to some 2.5 times). The series' correlation
//! is accounted for by the batches' length: of 32 and 16 batches the most whose neighbours
//! are not correlated (lag-1 autocorrelation below 2/√n, the white-noise bound at about
//! 95 %) is taken, else 4, and the error then says that correlation was not ruled out. Fewer
//! than 16 batches are not tested: the lag-1 estimate of so few is biased low (eight batch
//! means of a straight line give 0.63, below the bound of 0.71).

use super::figures::{Figure, ProductOf};
use super::series::Row;
use super::steady::{stretch, Stretch};
use serde::{Deserialize, Serialize};

/// The batch counts tried, most first.
pub const BATCHES: [usize; 3] = [32, 16, 4];

/// A batch spans at least this many rows of the series (fewer batches otherwise).
pub const MIN_ROWS_PER_BATCH: usize = 4;

/// Batch counts below this are taken without the test of their correlation.
pub const MIN_TESTED: usize = 16;

/// The standard error of one steady figure's mean (NaN is written as null in summary.json
/// and read back as NaN).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanError {
    /// The figure.
    pub figure: Figure,
    /// Its value over the stretch (SI).
    #[serde(deserialize_with = "nan_if_null")]
    pub value: f64,
    /// The standard error of that value (SI).
    #[serde(deserialize_with = "nan_if_null")]
    pub standard_error: f64,
    /// The batches it was taken over.
    pub batches: usize,
    /// The lag-1 autocorrelation of the batches' values (0 for values all the same).
    #[serde(deserialize_with = "nan_if_null")]
    pub lag1: f64,
    /// Whether the batches were tested and showed no correlation: otherwise the error may
    /// be too small.
    pub independent: bool,
}

/// A number that summary.json may hold as null (serde_json writes NaN so).
pub(crate) fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

impl MeanError {
    /// The standard error over the value's magnitude.
    pub fn relative(&self) -> f64 {
        self.standard_error / self.value.abs()
    }
}

/// The mean, the sample standard deviation and the lag-1 autocorrelation of `x`.
fn moments(x: &[f64]) -> (f64, f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let ss: f64 = x.iter().map(|v| (v - mean).powi(2)).sum();
    let cross: f64 = x.windows(2).map(|w| (w[0] - mean) * (w[1] - mean)).sum();
    let lag1 = if ss > 0.0 { cross / ss } else { 0.0 };
    (mean, (ss / (n - 1.0)).sqrt(), lag1)
}

/// The standard errors of every figure of [`Figure::ALL`] over `st`, a stretch of `rows`;
/// the product's figures need `product`. Empty when the stretch spans too few rows for two
/// batches of [`MIN_ROWS_PER_BATCH`].
pub fn errors(rows: &[Row], st: &Stretch, product: Option<ProductOf<'_>>) -> Vec<MeanError> {
    let [t0, t1] = st.time_s;
    let [m0, m1] = st.mass_passed_kg_per_m;
    let inside = rows.iter().filter(|r| r.time >= t0 && r.time <= t1).count();
    // The batches of every count that fits, each batch a stretch of equal passed mass.
    let cuts: Vec<(usize, Vec<Stretch>)> = BATCHES
        .iter()
        .filter(|&&n| inside >= n * MIN_ROWS_PER_BATCH)
        .filter_map(|&n| {
            let h = (m1 - m0) / n as f64;
            let b: Option<Vec<Stretch>> = (0..n)
                .map(|k| stretch(rows, m0 + k as f64 * h, m0 + (k + 1) as f64 * h))
                .collect();
            b.map(|b| (n, b))
        })
        .collect();
    if cuts.is_empty() {
        return Vec::new();
    }
    Figure::ALL
        .iter()
        .map(|&figure| {
            let value = figure.of(st, product);
            let mut taken = None;
            for (n, batches) in &cuts {
                let x: Vec<f64> = batches.iter().map(|b| figure.of(b, product)).collect();
                let (_, sd, lag1) = moments(&x);
                let nf = *n as f64;
                let independent = *n >= MIN_TESTED && lag1 < 2.0 / nf.sqrt();
                // Var(mean) = s²/n (1 + 2 ρ₁ (n - 1)/n) with the batches' lag-1
                // correlation: a negative one is the jitter of where the batches end (the
                // mass passes the gap in rows, so a long batch is followed by a short one),
                // which cancels in the stretch's sum; never below one batch end's share.
                let factor = (1.0 + 2.0 * lag1 * (nf - 1.0) / nf).max(1.0 / nf);
                taken = Some((*n, sd * (factor / nf).sqrt(), lag1, independent));
                if independent {
                    break;
                }
            }
            let (batches, standard_error, lag1, independent) =
                taken.expect("at least one batch count");
            MeanError {
                figure,
                value,
                standard_error,
                batches,
                lag1,
                independent,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::Normal;
    use explicit_fe::Energy;

    /// A steady feed of 0.3 kg/s per m on rows every 0.1 ms, the roller at 2.5 rad/s, and a
    /// moment of 200 N m/m plus `noise(k)` at row k; the roller work is its trapezoidal
    /// integral, so the specific energy carries the moment's noise.
    fn rows(n: usize, mut noise: impl FnMut(usize) -> f64) -> Vec<Row> {
        let dt = 1e-4;
        let mut work = 0.0;
        let mut prev: Option<(f64, f64)> = None;
        (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                let moment = 200.0 + noise(k);
                if let Some((tp, mp)) = prev {
                    work += 0.5 * (moment + mp) * 2.5 * (t - tp);
                }
                prev = Some((t, moment));
                Row {
                    time: t,
                    dt: 1e-6,
                    omega: 2.5,
                    moment,
                    separating_force: 200.0 * moment,
                    energy: Energy {
                        roller_work: work,
                        ..Energy::default()
                    },
                    mass_passed: 0.3 * t,
                    b_passed: 0.5,
                    penetration: 0.0,
                    active: 1,
                    touching: 1,
                }
            })
            .collect()
    }

    fn whole(r: &[Row]) -> Stretch {
        let m1 = r.last().unwrap().mass_passed;
        stretch(r, 0.0, m1).unwrap()
    }

    fn moment_error(e: &[MeanError]) -> MeanError {
        *e.iter().find(|e| e.figure == Figure::Moment).unwrap()
    }

    /// Over 200 series of an AR(1) moment, the mean of the batch-means error is the true
    /// standard deviation of the stretch's mean moment within 20 %, for white noise and for
    /// a correlation of 0.9 from row to row, where the error taken as if the rows were
    /// independent is 4.4 times too small.
    #[test]
    fn the_batch_means_error_is_the_spread_of_the_mean_over_repeated_runs() {
        for phi in [0.0f64, 0.9] {
            let mut g = Normal::new(1);
            let (mut means, mut estimates, mut naive) = (Vec::new(), Vec::new(), Vec::new());
            let mut independent = 0;
            for _ in 0..200 {
                let mut x = 0.0;
                let innovation = 10.0 * (1.0 - phi * phi).sqrt();
                // Start in the stationary distribution.
                x += 10.0 * g.next();
                let first = x;
                let r = rows(2000, |k| {
                    if k > 0 {
                        x = phi * x + innovation * g.next();
                        x
                    } else {
                        first
                    }
                });
                let st = whole(&r);
                let e = moment_error(&errors(&r, &st, None));
                means.push(st.moment_n_m_per_m);
                estimates.push(e.standard_error);
                independent += usize::from(e.independent);
                let m: Vec<f64> = r.iter().map(|row| row.moment).collect();
                naive.push(moments(&m).1 / (m.len() as f64).sqrt());
            }
            let truth = moments(&means).1;
            let estimate = estimates.iter().sum::<f64>() / 200.0;
            let naive = naive.iter().sum::<f64>() / 200.0;
            assert!(
                (estimate / truth - 1.0).abs() < 0.2,
                "phi {phi}: batch means {estimate} against the spread of the means {truth}"
            );
            assert!(
                independent > 150,
                "phi {phi}: {independent} of 200 tested independent"
            );
            if phi > 0.0 {
                assert!(truth > 3.5 * naive, "{truth} {naive}");
            }
        }
    }

    /// The specific energy's error follows the moment's (the throughput is steady), the
    /// throughput's and B's are nil, and the product figures need the GSDs.
    #[test]
    fn each_figure_is_batched_as_the_stretch_computes_it() {
        let mut g = Normal::new(7);
        let r = rows(2000, |_| 10.0 * g.next());
        let e = errors(&r, &whole(&r), None);
        let rel = |f: Figure| e.iter().find(|e| e.figure == f).unwrap().relative();
        let (m, en) = (rel(Figure::Moment), rel(Figure::SpecificEnergy));
        assert!((en / m - 1.0).abs() < 0.1, "{en} {m}");
        assert!(
            rel(Figure::Throughput) < 1e-12,
            "{}",
            rel(Figure::Throughput)
        );
        assert!(rel(Figure::ProductB).is_nan() && rel(Figure::D50).is_nan());
        assert_eq!(e.len(), Figure::ALL.len());
    }

    /// The mass passes the gap in rows of elements, so the passed mass of the series is a
    /// staircase and where a batch ends in it jitters: neighbouring batches' throughputs
    /// are anticorrelated, and that cancels in the stretch. Over 200 series of such a
    /// staircase, each step early or late at random, the error errs on the safe side by at
    /// most 3 times the true spread of the stretch's throughput (2.4: the lag-1 estimate of
    /// 32 batches scatters by some 0.18 about -0.5, and the error's floor is one batch
    /// end's); without the batches' covariance it is 7 times the spread.
    #[test]
    fn the_jitter_of_where_batches_end_is_not_taken_for_noise() {
        let mut g = Normal::new(11);
        let (mut values, mut errs, mut plain) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..200 {
            let mut r = rows(3000, |_| 0.0);
            // Quanta of 0.3 kg/s x 0.23 ms, each passed up to 0.4 of the period early or
            // late.
            let tau = 2.3e-4;
            let times: Vec<f64> = (0..1400)
                .map(|k| (k as f64 + 0.8 * (g.uniform() - 0.5)) * tau)
                .collect();
            for row in r.iter_mut() {
                let passed = times.iter().filter(|&&t| t <= row.time).count();
                row.mass_passed = 0.3 * tau * passed as f64;
            }
            let st = stretch(&r, 0.01, 0.08).unwrap();
            let e = *errors(&r, &st, None)
                .iter()
                .find(|e| e.figure == Figure::Throughput)
                .unwrap();
            values.push(st.throughput_kg_per_s_per_m);
            errs.push(e.standard_error);
            let factor = 1.0 + 2.0 * e.lag1 * (e.batches as f64 - 1.0) / e.batches as f64;
            plain.push(e.standard_error / factor.max(1.0 / e.batches as f64).sqrt());
        }
        let truth = moments(&values).1;
        let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len() as f64;
        let (est, without) = (mean(&errs), mean(&plain));
        assert!(
            est > truth && est < 3.0 * truth,
            "the error {est} against the spread {truth}"
        );
        assert!(without > 5.0 * truth, "{without} {truth}");
    }

    /// A moment that swings once over the stretch is correlated at every batch count: the
    /// error is taken over the fewest batches and says so; a stretch of six rows has none.
    #[test]
    fn a_slow_swing_is_not_taken_for_independent_batches() {
        let r = rows(2000, |k| {
            20.0 * (std::f64::consts::TAU * k as f64 / 2000.0).sin()
        });
        let e = moment_error(&errors(&r, &whole(&r), None));
        assert_eq!(e.batches, 4);
        assert!(!e.independent && e.lag1 > 0.0, "{e:?}");
        let short = rows(6, |_| 0.0);
        assert!(errors(&short, &whole(&short), None).is_empty());
    }
}
