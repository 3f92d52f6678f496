//! What a calibration's own uncertainty does to a prediction. A `breakage fit` gives the
//! free parameters' values, standard errors and correlation; with the elasticities
//! g_i = d ln(figure) / d ln(p_i) of a figure (a sensitivity study's), the linearised band of
//! the figure is its relative standard deviation `sqrt(gᵀ C g)`, with C the covariance of
//! ln p: `C_ij = ρ_ij (s_i / p_i)(s_j / p_j)`. The sampled band draws parameter sets from the
//! fit's normal distribution (a run each) and takes the figure's spread.

use serde::Serialize;
use std::path::Path;

/// A calibration's parameters and their uncertainty (from a fit's `summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Calibration {
    /// Where it came from (for reports).
    pub source: String,
    /// The free parameters' names (K, G, Ec, M, omega, theta for the breakage material, or
    /// PROPS(n)).
    pub names: Vec<String>,
    /// Their values.
    pub values: Vec<f64>,
    /// Their standard errors.
    pub std_errors: Vec<f64>,
    /// Their correlation matrix.
    pub correlation: Vec<Vec<f64>>,
}

impl Calibration {
    /// From parts, checked: as many of each as names, standard errors finite and >= 0,
    /// values nonzero, the correlation symmetric with a unit diagonal and entries in
    /// [-1, 1]. A parameter the fit could not identify (a NaN standard error) is named.
    pub fn new(
        source: String,
        names: Vec<String>,
        values: Vec<f64>,
        std_errors: Vec<f64>,
        correlation: Vec<Vec<f64>>,
    ) -> Result<Self, String> {
        let n = names.len();
        let bad = |m: String| Err(format!("{source}: {m}"));
        if n == 0 {
            return bad("the calibration has no free parameters".into());
        }
        if values.len() != n || std_errors.len() != n || correlation.len() != n {
            return bad(format!(
                "{n} parameters but {} values, {} standard errors and a {}-row correlation",
                values.len(),
                std_errors.len(),
                correlation.len()
            ));
        }
        for k in 0..n {
            if !(values[k].is_finite() && values[k] != 0.0) {
                return bad(format!(
                    "{} = {}: a relative band needs a finite, nonzero value",
                    names[k], values[k]
                ));
            }
            if !(std_errors[k].is_finite() && std_errors[k] >= 0.0) {
                return bad(format!(
                    "{}: standard error {} (the fit could not identify it: its band is unbounded)",
                    names[k], std_errors[k]
                ));
            }
            if correlation[k].len() != n {
                return bad(format!(
                    "correlation row {} has {} entries, not {n}",
                    k + 1,
                    correlation[k].len()
                ));
            }
            for j in 0..n {
                let c = correlation[k][j];
                let ok = c.is_finite()
                    && c.abs() <= 1.0 + 1e-9
                    && (c - correlation[j][k]).abs() <= 1e-9
                    && (k != j || (c - 1.0).abs() <= 1e-9);
                if !ok {
                    return bad(format!(
                        "correlation({}, {}) = {c} is not a correlation (symmetric, unit diagonal, within [-1, 1])",
                        names[k], names[j]
                    ));
                }
            }
        }
        Ok(Calibration {
            source,
            names,
            values,
            std_errors,
            correlation,
        })
    }

    /// Reads a fit's `summary.json` (`breakage fit` writes it): `free` (the parameters in
    /// order), `parameters.NAME.value` and `.std_error`, and `correlation`.
    pub fn read(path: &Path) -> Result<Self, String> {
        let source = path.display().to_string();
        let text =
            std::fs::read_to_string(path).map_err(|e| format!("cannot read {source}: {e}"))?;
        let v: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| format!("{source}: {e}"))?;
        let names: Vec<String> = v["free"]
            .as_array()
            .ok_or_else(|| {
                format!(
                    "{source}: no list of free parameters (`free`): is it a breakage fit summary.json (of this version)?"
                )
            })?
            .iter()
            .map(|x| x.as_str().map(String::from).ok_or("a name that is not a string"))
            .collect::<Result<_, _>>()
            .map_err(|e| format!("{source}: free: {e}"))?;
        let num = |x: &serde_json::Value| x.as_f64().unwrap_or(f64::NAN);
        let values = names
            .iter()
            .map(|p| num(&v["parameters"][p]["value"]))
            .collect();
        let std_errors = names
            .iter()
            .map(|p| num(&v["parameters"][p]["std_error"]))
            .collect();
        let correlation = v["correlation"]
            .as_array()
            .filter(|rows| !rows.is_empty())
            .ok_or_else(|| {
                format!("{source}: no correlation matrix: the band needs the fit's covariance")
            })?
            .iter()
            .map(|row| {
                row.as_array()
                    .map_or(Vec::new(), |r| r.iter().map(num).collect())
            })
            .collect();
        Calibration::new(source, names, values, std_errors, correlation)
    }

    /// The covariance of ln p (relative): ρ_ij (s_i / p_i)(s_j / p_j).
    pub fn relative_covariance(&self) -> Vec<Vec<f64>> {
        let rel: Vec<f64> = (0..self.names.len())
            .map(|k| self.std_errors[k] / self.values[k].abs())
            .collect();
        (0..rel.len())
            .map(|i| {
                (0..rel.len())
                    .map(|j| self.correlation[i][j] * rel[i] * rel[j])
                    .collect()
            })
            .collect()
    }

    /// The linearised relative band of a figure, sqrt(gᵀ C g), with its elasticity to each
    /// parameter from `elasticity(name)`: an error names a parameter of the calibration
    /// that has none.
    pub fn band(&self, elasticity: impl Fn(&str) -> Option<f64>) -> Result<f64, String> {
        let g = self
            .names
            .iter()
            .map(|p| {
                elasticity(p).filter(|e| e.is_finite()).ok_or_else(|| {
                    format!(
                        "no elasticity to {p}, a parameter of the calibration {}",
                        self.source
                    )
                })
            })
            .collect::<Result<Vec<f64>, String>>()?;
        let c = self.relative_covariance();
        let mut v = 0.0;
        for i in 0..g.len() {
            for j in 0..g.len() {
                v += g[i] * c[i][j] * g[j];
            }
        }
        Ok(v.max(0.0).sqrt())
    }

    /// `n` parameter sets drawn from the fit's normal distribution (mean the values,
    /// covariance from the standard errors and correlation), by the Cholesky factor and a
    /// seeded generator. An error for n < 2 or a covariance that is not positive
    /// semi-definite.
    pub fn draw(&self, n: usize, seed: u64) -> Result<Vec<Vec<f64>>, String> {
        if n < 2 {
            return Err(format!("{n} samples: a sampled band needs at least 2"));
        }
        let m = self.names.len();
        // The correlation's factor, scaled by the standard errors: the parameters' scales
        // differ by many orders (K in Pa, M about 1). A tiny ridge lets a perfectly
        // correlated pair (semi-definite) factor.
        let corr = nalgebra::DMatrix::from_fn(m, m, |i, j| self.correlation[i][j]);
        let l = (corr + nalgebra::DMatrix::identity(m, m) * 1e-12)
            .cholesky()
            .ok_or_else(|| format!("{}: the correlation is not positive definite", self.source))?
            .l();
        let mut g = Normal::new(seed);
        Ok((0..n)
            .map(|_| {
                let z = nalgebra::DVector::from_fn(m, |_, _| g.next());
                let x = &l * z;
                (0..m)
                    .map(|k| self.values[k] + self.std_errors[k] * x[k])
                    .collect()
            })
            .collect())
    }
}

/// A seeded stream of standard normal numbers (xorshift64*, Box–Muller).
pub struct Normal(u64);

impl Normal {
    /// The stream of `seed`.
    pub fn new(seed: u64) -> Self {
        Normal(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1)
    }
    /// The next number uniform in (0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// The next number.
    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two(rho: f64) -> Calibration {
        Calibration::new(
            "test".into(),
            vec!["K".into(), "Ec".into()],
            vec![3e8, 3e5],
            vec![3e6, 6e3],
            vec![vec![1.0, rho], vec![rho, 1.0]],
        )
        .unwrap()
    }

    /// sqrt(gᵀ C g) by hand: 1 % on K, 2 % on Ec, correlation ρ, elasticities 1 and 0.5.
    #[test]
    fn the_band_is_the_quadratic_form_of_the_relative_covariance() {
        for rho in [-0.9, 0.0, 0.5] {
            let c = two(rho);
            let b = c.band(|p| Some(if p == "K" { 1.0 } else { 0.5 })).unwrap();
            let expected = (1e-4 + 0.25 * 4e-4 + 2.0 * 0.5 * rho * 1e-2 * 2e-2_f64).sqrt();
            assert!((b - expected).abs() < 1e-15, "{rho}: {b} {expected}");
        }
        let e = two(0.0).band(|p| (p == "K").then_some(1.0)).unwrap_err();
        assert!(e.contains("no elasticity to Ec"), "{e}");
    }

    /// The draws have the fit's means, standard errors and correlation (20000 of them).
    #[test]
    fn draws_have_the_fits_covariance() {
        let c = two(-0.8);
        let d = c.draw(20000, 3).unwrap();
        let n = d.len() as f64;
        let mean = |k: usize| d.iter().map(|x| x[k]).sum::<f64>() / n;
        let (m0, m1) = (mean(0), mean(1));
        let sd = |k: usize, m: f64| (d.iter().map(|x| (x[k] - m).powi(2)).sum::<f64>() / n).sqrt();
        let (s0, s1) = (sd(0, m0), sd(1, m1));
        let r = d.iter().map(|x| (x[0] - m0) * (x[1] - m1)).sum::<f64>() / n / (s0 * s1);
        assert!((m0 / 3e8 - 1.0).abs() < 1e-3 && (m1 / 3e5 - 1.0).abs() < 1e-3);
        assert!(
            (s0 / 3e6 - 1.0).abs() < 0.03 && (s1 / 6e3 - 1.0).abs() < 0.03,
            "{s0} {s1}"
        );
        assert!((r + 0.8).abs() < 0.02, "{r}");
        assert!(c.draw(1, 3).unwrap_err().contains("at least 2"));
    }

    #[test]
    fn a_calibration_that_cannot_give_a_band_is_refused() {
        let n = || vec!["K".to_string(), "Ec".to_string()];
        let unit = || vec![vec![1.0, 0.0], vec![0.0, 1.0]];
        let e = Calibration::new("f".into(), n(), vec![1.0, 2.0], vec![0.1, f64::NAN], unit())
            .unwrap_err();
        assert!(e.contains("Ec") && e.contains("unbounded"), "{e}");
        let e = Calibration::new(
            "f".into(),
            n(),
            vec![1.0, 2.0],
            vec![0.1, 0.1],
            vec![vec![1.0, 2.0], vec![2.0, 1.0]],
        )
        .unwrap_err();
        assert!(e.contains("not a correlation"), "{e}");
        let e =
            Calibration::new("f".into(), n(), vec![0.0, 2.0], vec![0.1, 0.1], unit()).unwrap_err();
        assert!(e.contains("nonzero"), "{e}");
    }
}
