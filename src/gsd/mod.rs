//! Grain size distributions (GSD) of the breakage model.
//!
//! Cumulative distributions by mass `F(D)`, density `f = dF/dD`, moments
//! `J_k = ∫ D^k f(D) dD`. The current GSD is `F(D, B) = (1-B) F_0(D) + B F_u(D)`, so every
//! moment is linear in `B`.
//!
//! - [`SieveTable`]: the initial GSD `F_0` as a lab gives it, linear in `log D` between
//!   sieve sizes (the semi-log grading chart), bounded by its smallest and largest sizes.
//! - [`Fractal`]: the ultimate GSD `F_u = (D^(3-a) - D_m^(3-a)) / (D_M^(3-a) - D_m^(3-a))`,
//!   `a` in `[2.5, 3]`, with its logarithmic limit at `a = 3`; every closed form here is
//!   written through `φ(t) = (eᵗ - 1)/t` so that it is continuous (and accurate) as `a → 3`.
//! - [`Grading`]: both together: grading index `ϑ = 1 - J_2u/J_20`, specific surface,
//!   new surface, characteristic sizes `D_x` of `F(D, B)`.
//!
//! Sizes are in metres, densities in kg/m³, surfaces in m²/kg.

use std::fmt;

/// `φ(t) = (eᵗ - 1)/t`, with `φ(0) = 1`, accurate for small `|t|`.
fn phi(t: f64) -> f64 {
    if t.abs() < 1e-300 {
        1.0
    } else {
        t.exp_m1() / t
    }
}

/// An invalid GSD description.
#[derive(Debug, Clone, PartialEq)]
pub struct GsdError(pub String);

impl fmt::Display for GsdError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for GsdError {}

fn err<T>(msg: String) -> Result<T, GsdError> {
    Err(GsdError(msg))
}

/// A cumulative distribution by mass with closed-form moments.
pub trait Distribution {
    /// Passing fraction `F(D)` in `[0, 1]`.
    fn passing(&self, d: f64) -> f64;
    /// Density `f(D) = dF/dD` (1/m).
    fn density(&self, d: f64) -> f64;
    /// Moment `J_k = ∫ D^k f(D) dD` (m^k), any real `k`.
    fn moment(&self, k: f64) -> f64;
    /// Smallest and largest sizes `(D_min, D_max)` (m).
    fn bounds(&self) -> (f64, f64);
}

/// Initial GSD as a sieve table: sizes (m, strictly increasing) and passing fractions
/// (non-decreasing, from 0 at the smallest size to 1 at the largest).
#[derive(Debug, Clone, PartialEq)]
pub struct SieveTable {
    sizes: Vec<f64>,
    passing: Vec<f64>,
}

impl SieveTable {
    /// Validates a sieve table.
    pub fn new(sizes: &[f64], passing: &[f64]) -> Result<Self, GsdError> {
        if sizes.len() != passing.len() {
            return err(format!(
                "sieve table: {} sizes but {} passing fractions",
                sizes.len(),
                passing.len()
            ));
        }
        if sizes.len() < 2 {
            return err("sieve table: at least two sieve sizes are needed".into());
        }
        for (i, (&d, &f)) in sizes.iter().zip(passing).enumerate() {
            if !(d.is_finite() && d > 0.0) {
                return err(format!("sieve table: size {i} = {d} m must be positive"));
            }
            if !(0.0..=1.0).contains(&f) {
                return err(format!(
                    "sieve table: passing fraction {i} = {f} must be in [0, 1] (a fraction, not %)"
                ));
            }
            if i > 0 && d <= sizes[i - 1] {
                return err(format!(
                    "sieve table: sizes must increase (size {i} = {d} m)"
                ));
            }
            if i > 0 && f < passing[i - 1] {
                return err(format!(
                    "sieve table: passing fractions must not decrease (fraction {i} = {f})"
                ));
            }
        }
        if passing[0] != 0.0 || passing[passing.len() - 1] != 1.0 {
            return err(format!(
                "sieve table: the smallest size must pass 0 and the largest 1 (got {} and {})",
                passing[0],
                passing[passing.len() - 1]
            ));
        }
        Ok(SieveTable {
            sizes: sizes.to_vec(),
            passing: passing.to_vec(),
        })
    }

    /// Sizes (m).
    pub fn sizes(&self) -> &[f64] {
        &self.sizes
    }
    /// Passing fractions.
    pub fn passing_fractions(&self) -> &[f64] {
        &self.passing
    }

    fn segments(&self) -> impl Iterator<Item = (f64, f64, f64, f64)> + '_ {
        // (D_i, D_i+1, F_i, F_i+1)
        self.sizes
            .windows(2)
            .zip(self.passing.windows(2))
            .map(|(d, f)| (d[0], d[1], f[0], f[1]))
    }
}

impl Distribution for SieveTable {
    fn passing(&self, d: f64) -> f64 {
        let n = self.sizes.len();
        if d <= self.sizes[0] {
            return 0.0;
        }
        if d >= self.sizes[n - 1] {
            return 1.0;
        }
        let i = self.sizes.partition_point(|&s| s <= d) - 1;
        let (d0, d1, f0, f1) = (
            self.sizes[i],
            self.sizes[i + 1],
            self.passing[i],
            self.passing[i + 1],
        );
        f0 + (f1 - f0) * (d / d0).ln() / (d1 / d0).ln()
    }

    fn density(&self, d: f64) -> f64 {
        let n = self.sizes.len();
        if d < self.sizes[0] || d > self.sizes[n - 1] {
            return 0.0;
        }
        let i = (self.sizes.partition_point(|&s| s <= d).max(1) - 1).min(n - 2);
        let (d0, d1, f0, f1) = (
            self.sizes[i],
            self.sizes[i + 1],
            self.passing[i],
            self.passing[i + 1],
        );
        (f1 - f0) / ((d1 / d0).ln() * d)
    }

    /// `J_k = Σ ΔF_i D_i^k φ(k ln(D_i+1/D_i))`: each segment is uniform in `log D`.
    fn moment(&self, k: f64) -> f64 {
        self.segments()
            .map(|(d0, d1, f0, f1)| (f1 - f0) * d0.powf(k) * phi(k * (d1 / d0).ln()))
            .sum()
    }

    fn bounds(&self) -> (f64, f64) {
        (self.sizes[0], self.sizes[self.sizes.len() - 1])
    }
}

/// Fractal ultimate GSD on `[D_m, D_M]` with fractal dimension `a` in `[2.5, 3]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fractal {
    d_min: f64,
    d_max: f64,
    dimension: f64,
}

impl Fractal {
    /// Validates `0 < D_m < D_M` (m) and `2.5 <= a <= 3`.
    pub fn new(d_min: f64, d_max: f64, dimension: f64) -> Result<Self, GsdError> {
        if !(d_min.is_finite() && d_min > 0.0 && d_max.is_finite() && d_max > d_min) {
            return err(format!(
                "fractal GSD: need 0 < D_m < D_M, got D_m = {d_min} m, D_M = {d_max} m"
            ));
        }
        if !(2.5..=3.0).contains(&dimension) {
            return err(format!(
                "fractal GSD: fractal dimension {dimension} must be in [2.5, 3]"
            ));
        }
        Ok(Fractal {
            d_min,
            d_max,
            dimension,
        })
    }
    /// Fractal dimension `a`.
    pub fn dimension(&self) -> f64 {
        self.dimension
    }
    fn beta(&self) -> f64 {
        3.0 - self.dimension
    }
    fn log_span(&self) -> f64 {
        (self.d_max / self.d_min).ln()
    }
}

impl Distribution for Fractal {
    fn passing(&self, d: f64) -> f64 {
        if d <= self.d_min {
            return 0.0;
        }
        if d >= self.d_max {
            return 1.0;
        }
        let (b, l, s) = (self.beta(), self.log_span(), (d / self.d_min).ln());
        // (e^{βs} - 1)/(e^{βL} - 1) = s φ(βs) / (L φ(βL))
        s * phi(b * s) / (l * phi(b * l))
    }

    fn density(&self, d: f64) -> f64 {
        if d < self.d_min || d > self.d_max {
            return 0.0;
        }
        let (b, l) = (self.beta(), self.log_span());
        // β D^(β-1) / (D_M^β - D_m^β) = (D/D_m)^β / (D L φ(βL))
        (d / self.d_min).powf(b) / (d * l * phi(b * l))
    }

    /// `J_k = D_m^k φ((k+β)L) / φ(βL)`, `β = 3 - a`, `L = ln(D_M/D_m)`.
    fn moment(&self, k: f64) -> f64 {
        let (b, l) = (self.beta(), self.log_span());
        self.d_min.powf(k) * phi((k + b) * l) / phi(b * l)
    }

    fn bounds(&self) -> (f64, f64) {
        (self.d_min, self.d_max)
    }
}

/// The initial and ultimate GSDs of a material: everything the breakage variable tells
/// about grain sizes.
#[derive(Debug, Clone, PartialEq)]
pub struct Grading {
    /// Initial GSD `F_0`.
    pub initial: SieveTable,
    /// Ultimate GSD `F_u`.
    pub ultimate: Fractal,
}

impl Grading {
    /// Combines the two GSDs.
    pub fn new(initial: SieveTable, ultimate: Fractal) -> Self {
        Grading { initial, ultimate }
    }

    /// The roller-mill feed of the specification: quartz sand sieved between 0.6 and
    /// 1.18 mm (uniform in `log D`), ultimate GSD fractal with `a = 3` from 1 µm to 1.18 mm.
    pub fn mill_feed() -> Self {
        Grading {
            initial: SieveTable::new(&[0.6e-3, 1.18e-3], &[0.0, 1.0]).expect("valid table"),
            ultimate: Fractal::new(1e-6, 1.18e-3, 3.0).expect("valid fractal"),
        }
    }

    /// Grading index `ϑ = 1 - J_2u / J_20` (must lie in (0, 1) for the model).
    pub fn grading_index(&self) -> f64 {
        1.0 - self.ultimate.moment(2.0) / self.initial.moment(2.0)
    }

    /// Current passing fraction `F(D, B) = (1-B) F_0(D) + B F_u(D)`.
    pub fn passing(&self, d: f64, b: f64) -> f64 {
        (1.0 - b) * self.initial.passing(d) + b * self.ultimate.passing(d)
    }

    /// Current moment `J_k(B) = (1-B) J_k0 + B J_ku`.
    pub fn moment(&self, k: f64, b: f64) -> f64 {
        (1.0 - b) * self.initial.moment(k) + b * self.ultimate.moment(k)
    }

    /// Specific surface of spheres per unit mass `S = 6 J_-1 / ρ_s` (m²/kg), with `ρ_s` the
    /// density of the solid grains (kg/m³).
    pub fn specific_surface(&self, b: f64, solid_density: f64) -> f64 {
        6.0 * self.moment(-1.0, b) / solid_density
    }

    /// New surface per unit mass created by breakage `B`:
    /// `ΔS = 6 B (J_-1u - J_-10) / ρ_s` (m²/kg).
    pub fn new_surface(&self, b: f64, solid_density: f64) -> f64 {
        6.0 * b * (self.ultimate.moment(-1.0) - self.initial.moment(-1.0)) / solid_density
    }

    /// Characteristic size `D_x` (m): `F(D_x, B) = x/100`, for `x` in `(0, 100)`.
    /// Solved by bisection in `log D` (F is monotone), to a relative size tolerance of 1e-12.
    pub fn characteristic_size(&self, percent: f64, b: f64) -> Option<f64> {
        if !(percent > 0.0 && percent < 100.0 && (0.0..=1.0).contains(&b)) {
            return None;
        }
        let target = percent / 100.0;
        let (i0, i1) = self.initial.bounds();
        let (u0, u1) = self.ultimate.bounds();
        let (mut lo, mut hi) = (i0.min(u0).ln(), i1.max(u1).ln());
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if self.passing(mid.exp(), b) < target {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo < 1e-12 {
                break;
            }
        }
        Some((0.5 * (lo + hi)).exp())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phi_is_smooth_at_zero() {
        assert_eq!(phi(0.0), 1.0);
        assert!((phi(1e-9) - (1.0 + 0.5e-9)).abs() < 1e-15);
        assert!((phi(1.0) - (std::f64::consts::E - 1.0)).abs() < 1e-15);
    }

    #[test]
    fn sieve_table_rejects_bad_tables() {
        assert!(SieveTable::new(&[1e-3], &[0.0]).is_err());
        assert!(SieveTable::new(&[1e-3, 2e-3], &[0.0, 100.0]).is_err());
        assert!(SieveTable::new(&[2e-3, 1e-3], &[0.0, 1.0]).is_err());
        assert!(SieveTable::new(&[1e-3, 2e-3, 3e-3], &[0.0, 0.6, 0.5]).is_err());
        assert!(SieveTable::new(&[1e-3, 2e-3], &[0.1, 1.0]).is_err());
        assert!(Fractal::new(1e-6, 1e-3, 2.4).is_err());
        assert!(Fractal::new(1e-3, 1e-6, 3.0).is_err());
    }
}
