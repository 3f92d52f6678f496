//! The figures of one finished run, read from its summary as summary.json holds them: what
//! a sweep tabulates and draws, a sensitivity study differentiates and a budget bands, the
//! same for a run made here and one collected from files.

use super::figures::Figure;
use super::sampling::MeanError;
use serde::Serialize;

/// The energy-size figures a study compares: over the steady stretch when the run reached
/// steady state, otherwise over the whole run (NaN where the material has no B).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Headline {
    /// Whether they are the steady stretch's.
    pub steady: bool,
    /// Moment work per passed mass (kWh/t).
    pub specific_energy_kwh_per_t: f64,
    /// Product B.
    #[serde(skip_serializing_if = "is_nan")]
    pub product_b: f64,
    /// Product D50 and D80 (m).
    #[serde(skip_serializing_if = "is_nan")]
    pub d50_m: f64,
    /// See `d50_m`.
    #[serde(skip_serializing_if = "is_nan")]
    pub d80_m: f64,
    /// New surface per unit mass (m²/kg).
    #[serde(skip_serializing_if = "is_nan")]
    pub new_surface_m2_per_kg: f64,
    /// New surface per unit moment work (m²/J).
    #[serde(skip_serializing_if = "is_nan")]
    pub new_surface_per_work_m2_per_j: f64,
}

/// For serde: a figure a run has not (NaN) is left out of summary.json.
fn is_nan(v: &f64) -> bool {
    v.is_nan()
}

/// The figures of one run that a sweep tabulates and draws, read from its summary as
/// summary.json holds it: a sweep run here and one collected from files give the same.
#[derive(Debug, Clone, PartialEq)]
pub struct Figures {
    /// The energy-size figures (see [`Headline`]).
    pub headline: Headline,
    /// Feed D80 (m).
    pub feed_d80_m: f64,
    /// Feed D50 (m).
    pub feed_d50_m: f64,
    /// New surface per unit of all the work put in (m²/J).
    pub new_surface_per_total_work_m2_per_j: f64,
    /// Whether the rollers did more work than the feed pressure and gravity.
    pub milled: bool,
    /// Breakage dissipation over the roller work (-).
    pub breakage_share_of_work: f64,
    /// Throughput, and its classical estimate (kg/s per m, half model).
    pub throughput_kg_per_s_per_m: f64,
    /// See `throughput_kg_per_s_per_m`.
    pub throughput_classical_kg_per_s_per_m: f64,
    /// Mean drive moment (N m per m).
    pub mean_moment_n_m_per_m: f64,
    /// U / c.
    pub speed_over_wave_speed: f64,
    /// Kinetic energy (kept and carried out) over the internal energy at the end (-).
    pub kinetic_over_internal: f64,
    /// Energy balance error (-).
    pub balance_error: f64,
    /// Wall time of the run (s).
    pub wall_s: f64,
    /// The steady figures and their standard errors (empty without a steady stretch).
    pub sampling: Vec<MeanError>,
}

impl Figures {
    /// The energy-size point of the run.
    pub fn energy_size(&self) -> crate::energy_size::EnergySize {
        crate::energy_size::EnergySize {
            specific_energy_kwh_per_t: self.headline.specific_energy_kwh_per_t,
            p80_m: self.headline.d80_m,
            p50_m: self.headline.d50_m,
            new_surface_m2_per_kg: self.headline.new_surface_m2_per_kg,
        }
    }

    /// A steady figure over the stretch and its standard error (SI), if the run reached
    /// steady state and has the figure.
    pub fn steady(&self, f: Figure) -> Option<MeanError> {
        self.sampling
            .iter()
            .find(|e| e.figure == f && e.value.is_finite())
            .copied()
    }

    /// The figures of a run's summary ([`super::summary::Summary`], as it serialises).
    pub fn of(s: &impl Serialize) -> Figures {
        Self::from_json(&serde_json::to_value(s).expect("a summary serialises"))
            .expect("a summary has its figures")
    }

    /// The figures of a summary read from summary.json (null, as NaN is written, and
    /// absent figures of a foreign material read as NaN).
    pub fn from_json(v: &serde_json::Value) -> Result<Figures, String> {
        let num = |path: &[&str]| -> f64 {
            let mut x = v;
            for p in path {
                x = match p.parse::<usize>() {
                    Ok(i) => &x[i],
                    Err(_) => &x[*p],
                };
            }
            x.as_f64().unwrap_or(f64::NAN)
        };
        let flag = |path: &[&str]| -> Result<bool, String> {
            let mut x = v;
            for p in path {
                x = &x[*p];
            }
            x.as_bool()
                .ok_or_else(|| format!("summary: {} is missing", path.join(".")))
        };
        let h = |k: &str| num(&["headline", k]);
        let e = |k: &str| num(&["energy", k]);
        Ok(Figures {
            headline: Headline {
                steady: flag(&["headline", "steady"])?,
                specific_energy_kwh_per_t: h("specific_energy_kwh_per_t"),
                product_b: h("product_b"),
                d50_m: h("d50_m"),
                d80_m: h("d80_m"),
                new_surface_m2_per_kg: h("new_surface_m2_per_kg"),
                new_surface_per_work_m2_per_j: h("new_surface_per_work_m2_per_j"),
            },
            feed_d80_m: num(&["feed_d10_d50_d80_m", "2"]),
            feed_d50_m: num(&["feed_d10_d50_d80_m", "1"]),
            new_surface_per_total_work_m2_per_j: num(&["new_surface_per_total_work_m2_per_j"]),
            milled: flag(&["milled"])?,
            breakage_share_of_work: num(&["breakage_share_of_work"]),
            throughput_kg_per_s_per_m: num(&["throughput_kg_per_s_per_m"]),
            throughput_classical_kg_per_s_per_m: num(&["throughput_classical_kg_per_s_per_m"]),
            mean_moment_n_m_per_m: num(&["mean_moment_n_m_per_m"]),
            speed_over_wave_speed: num(&["speed_over_wave_speed"]),
            kinetic_over_internal: (e("kinetic") + e("kinetic_out")) / e("internal"),
            balance_error: num(&["balance_error"]),
            wall_s: num(&["wall_s"]),
            sampling: match v.get("sampling_error") {
                Some(x) => serde_json::from_value(x.clone())
                    .map_err(|e| format!("summary: sampling_error: {e}"))?,
                None => Vec::new(),
            },
        })
    }
}
