//! The eight steady figures a mill study compares, each a function of a stretch of the time
//! series (and, for the product's, of the scene's GSDs): the one list the sampling error,
//! the sensitivities and the error budget share.

use super::steady::Stretch;
use breakage::gsd::Grading;
use serde::{Deserialize, Serialize};

/// J/kg per kWh/t.
pub const J_PER_KG_PER_KWH_PER_T: f64 = 3600.0;

/// A steady figure. Its value is in SI; [`Figure::shown`] gives it in the units of the trade.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Figure {
    /// Moment work per passed mass (J/kg; shown in kWh/t).
    SpecificEnergy,
    /// New surface per unit moment work (m²/J; shown in cm²/J).
    NewSurfacePerWork,
    /// Mass-weighted breakage of the product (-).
    ProductB,
    /// Product D50 (m; shown in µm).
    D50,
    /// Product D80 (m; shown in µm).
    D80,
    /// Drive moment of one roller (N·m per m).
    Moment,
    /// Roll separating force (N per m; shown in kN/m).
    SeparatingForce,
    /// Mass through the gap of the half model (kg/s per m).
    Throughput,
}

/// What the product figures need: the scene's GSDs and its solid density (kg/m³).
#[derive(Clone, Copy)]
pub struct ProductOf<'a> {
    /// The initial and ultimate GSDs.
    pub grading: &'a Grading,
    /// Solid density (kg/m³).
    pub solid_density: f64,
}

impl Figure {
    /// Every figure, in the order of the tables.
    pub const ALL: [Figure; 8] = [
        Figure::SpecificEnergy,
        Figure::NewSurfacePerWork,
        Figure::ProductB,
        Figure::D50,
        Figure::D80,
        Figure::Moment,
        Figure::SeparatingForce,
        Figure::Throughput,
    ];

    /// Its key in summary.json and the tables' CSV.
    pub fn key(self) -> &'static str {
        match self {
            Figure::SpecificEnergy => "specific_energy",
            Figure::NewSurfacePerWork => "new_surface_per_work",
            Figure::ProductB => "product_b",
            Figure::D50 => "d50",
            Figure::D80 => "d80",
            Figure::Moment => "moment",
            Figure::SeparatingForce => "separating_force",
            Figure::Throughput => "throughput",
        }
    }

    /// Its name in the tables.
    pub fn label(self) -> &'static str {
        match self {
            Figure::SpecificEnergy => "specific energy",
            Figure::NewSurfacePerWork => "new surface per moment work",
            Figure::ProductB => "product B",
            Figure::D50 => "product D50",
            Figure::D80 => "product D80",
            Figure::Moment => "moment",
            Figure::SeparatingForce => "separating force",
            Figure::Throughput => "throughput",
        }
    }

    /// The unit [`Figure::shown`] gives it in.
    pub fn unit(self) -> &'static str {
        match self {
            Figure::SpecificEnergy => "kWh/t",
            Figure::NewSurfacePerWork => "cm2/J",
            Figure::ProductB => "-",
            Figure::D50 | Figure::D80 => "um",
            Figure::Moment => "N m/m",
            Figure::SeparatingForce => "kN/m",
            Figure::Throughput => "kg/(s m)",
        }
    }

    /// An SI value of this figure in the unit of [`Figure::unit`].
    pub fn shown(self, v: f64) -> f64 {
        v * match self {
            Figure::SpecificEnergy => 1.0 / J_PER_KG_PER_KWH_PER_T,
            Figure::NewSurfacePerWork => 1e4,
            Figure::D50 | Figure::D80 => 1e6,
            Figure::SeparatingForce => 1e-3,
            Figure::ProductB | Figure::Moment | Figure::Throughput => 1.0,
        }
    }

    /// Whether it needs the breakage material's product (B and the GSDs).
    pub fn of_product(self) -> bool {
        matches!(
            self,
            Figure::NewSurfacePerWork | Figure::ProductB | Figure::D50 | Figure::D80
        )
    }

    /// Its value over `st` (SI); NaN for a product figure without `product` or a B.
    pub fn of(self, st: &Stretch, product: Option<ProductOf<'_>>) -> f64 {
        let b = st.product_b;
        let size = |percent: f64| {
            product
                .and_then(|p| p.grading.characteristic_size(percent, b))
                .unwrap_or(f64::NAN)
        };
        match self {
            Figure::SpecificEnergy => st.specific_energy_j_per_kg,
            Figure::NewSurfacePerWork => product.map_or(f64::NAN, |p| {
                p.grading.new_surface(b, p.solid_density) / st.specific_energy_j_per_kg
            }),
            Figure::ProductB => {
                if product.is_some() {
                    b
                } else {
                    f64::NAN
                }
            }
            Figure::D50 => size(50.0),
            Figure::D80 => size(80.0),
            Figure::Moment => st.moment_n_m_per_m,
            Figure::SeparatingForce => st.separating_force_n_per_m,
            Figure::Throughput => st.throughput_kg_per_s_per_m,
        }
    }

    /// A value of this figure (SI) and an error of it, as the tables print them: in the
    /// unit of [`Figure::unit`], to the error's second significant digit (four digits at
    /// least), e.g. `1.647 +- 0.011`.
    pub fn with_error(self, value: f64, error: f64) -> String {
        let (v, e) = (self.shown(value), self.shown(error));
        let digits = |x: f64| x.abs().log10().floor();
        let decimals = if e.is_finite() && e > 0.0 {
            (1.0 - digits(e)).max(3.0 - digits(v))
        } else {
            3.0 - digits(v)
        };
        let d = if decimals.is_finite() {
            decimals.clamp(0.0, 12.0) as usize
        } else {
            4
        };
        format!("{v:.d$} +- {e:.d$}")
    }

    /// The figure of `key` (as [`Figure::key`] spells it).
    pub fn from_key(key: &str) -> Option<Figure> {
        Figure::ALL.into_iter().find(|f| f.key() == key)
    }
}
