//! What a mill run reports: the energy account, throughput, the product GSD, the
//! energy–size figures and comparisons with the classical comminution laws; as a text report,
//! a CSV time series and a JSON summary.

use super::outcome::Headline;
use super::run::MillRun;
use serde::Serialize;

/// Bond work index of quartz (kWh/t), DyssolTEC/Dyssol-open `unit_crusher.rst`.
pub const BOND_WORK_INDEX_QUARTZ: f64 = 14.93;
/// Rittinger numbers of quartz, new surface per unit energy (m²/J): the range of
/// `research/roller_mill.md` (10–100 cm²/J).
pub const RITTINGER_NUMBER_QUARTZ: (f64, f64) = (1e-3, 1e-2);
pub use super::figures::J_PER_KG_PER_KWH_PER_T;

/// The summary of a run (written as `summary.json`). Half model, per metre of roller
/// length, unless a name says `mill` (both rollers: twice the half model).
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Scene title.
    pub title: String,
    /// Gap (m).
    pub gap_m: f64,
    /// Peripheral speed (m/s).
    pub speed_m_per_s: f64,
    /// Mass-scaling factor.
    pub mass_scaling: f64,
    /// U / c with c the (mass-scaled) dilatational wave speed of the feed.
    pub speed_over_wave_speed: f64,
    /// Simulated time (s).
    pub time_s: f64,
    /// Why the run ended.
    pub ended: String,
    /// The simulated time at which the run was interrupted (SIGINT, SIGTERM), if it was:
    /// its figures are those of the run so far, and `breakage mill --restart` continues it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub interrupted_at_s: Option<f64>,
    /// Feed mass of the half model (kg/m): the column at the start plus what was born on
    /// its top (continuous feed).
    pub feed_mass_kg_per_m: f64,
    /// Whether the mill was fed continuously (rows that passed born again on top).
    pub continuous_feed: bool,
    /// Rows born again on top of the column (continuous feed).
    pub rows_born: u64,
    /// Mass of the column at the start (kg/m): a continuous feed's steady stretch starts
    /// after this much has passed.
    pub initial_mass_kg_per_m: f64,
    /// Mass that passed the gap (kg/m).
    pub mass_passed_kg_per_m: f64,
    /// Throughput of the half model, measured (kg/s per m).
    pub throughput_kg_per_s_per_m: f64,
    /// The classical estimate rho_flake (s/2) U for the half model (kg/s per m).
    pub throughput_classical_kg_per_s_per_m: f64,
    /// Mean density of the material as it crossed the gap line (kg/m³).
    pub flake_density_kg_per_m3: f64,
    /// The breakage figures (product GSD, surfaces, comminution laws): absent unless the
    /// material is the breakage material.
    #[serde(flatten)]
    pub product: Option<Product>,
    /// Why `product` is absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub product_missing: Option<String>,
    /// Moment work of the roller on the half model (J/m); the mill's is twice it.
    pub moment_work_j_per_m: f64,
    /// Mean drive moment while material was in the nip (N·m/m, one roller).
    pub mean_moment_n_m_per_m: f64,
    /// Peak drive moment (N·m/m, one roller).
    pub peak_moment_n_m_per_m: f64,
    /// Mean and peak roll separating force (N/m).
    pub mean_separating_force_n_per_m: f64,
    /// See `mean_separating_force_n_per_m`.
    pub peak_separating_force_n_per_m: f64,
    /// Specific energy: moment work per passed mass (J/kg).
    pub specific_energy_j_per_kg: f64,
    /// The same in kWh/t.
    pub specific_energy_kwh_per_t: f64,
    /// Marginal specific energy: the slope dW/dm of the moment work against the passed mass
    /// between 25 % and 75 % of the final passed mass (kWh/t), free of the start-up and of the
    /// work on material still in the nip when a run stops early. Not the steady state's
    /// figure: that is `steady_product`'s, over the detected stretch.
    pub marginal_specific_energy_kwh_per_t: f64,
    /// The steady-state search (two consecutive windows of `run.steady_window` passed mass
    /// that agree), and the steady stretch when found.
    pub steady_state: super::steady::SteadyState,
    /// The window's fields' change over the last transit at the end (the steady search's
    /// field criterion; absent for a column).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub field_change: Option<super::run::FieldChange>,
    /// The other run's state this one started from (`run.start_from`), if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub started_from: Option<super::run::Started>,
    /// Row-to-row banding along the symmetry line through the nip at the end (the element,
    /// not the material, when the field alternates row by row).
    pub banding: super::run::Banding,
    /// The fields across the channel at the wedge, the nip, the gap line and in the flake at
    /// the end (`run::PROFILE_HEIGHTS`).
    pub profiles: Vec<super::run::Profile>,
    /// Over the steady stretch: the mill's specific throughput constant m-dot = Q / (D L U)
    /// (t s / (h m³)); absent when the run never reached steady state.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub specific_throughput_constant_t_s_per_h_m3: Option<f64>,
    /// Over the steady stretch: the product of the material that passed in it (breakage
    /// material only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steady_product: Option<SteadyProduct>,
    /// Over the steady stretch: the specific pressing force F / (D L) (N/mm²).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub specific_pressing_force_n_per_mm2: Option<f64>,
    /// Over the steady stretch: each steady figure's value and the standard error of that
    /// mean, by batch means (`sampling`); empty without a steady stretch.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub sampling_error: Vec<super::sampling::MeanError>,
    /// Whether the rollers did more work than the feed pressure and gravity: otherwise
    /// the material is pushed through rather than milled, and the figures per unit moment
    /// work mean little.
    pub milled: bool,
    /// The energy account at the end (J/m): see `explicit_fe::Energy`.
    pub energy: explicit_fe::Energy,
    /// The split of the material's dissipation (J/m), breakage material only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dissipation_split: Option<DissipationSplit>,
    /// Elastic energy still stored, ALLSE (J/m).
    pub stored_energy: f64,
    /// ETOTAL, what the account misses (J/m).
    pub energy_balance: f64,
    /// Balance error (fraction of the largest energy).
    pub balance_error: f64,
    /// Largest contact penetration over the run, as a fraction of the half gap.
    pub max_penetration_over_half_gap: f64,
    /// Steps, element updates, wall time (s), element updates per second.
    pub steps: u64,
    /// See `steps`.
    pub element_updates: u64,
    /// See `steps`.
    pub wall_s: f64,
    /// See `steps`.
    pub element_updates_per_s: f64,
    /// Warnings.
    pub warnings: Vec<String>,
    /// The energy-size figures a study compares: the steady stretch's where the run
    /// reached steady state, otherwise the whole run's (see [`Headline`]).
    pub headline: Headline,
    /// Each steady figure's error budget, where the scene names its bands
    /// (`run.bands`, `run.calibration`) and the run reached steady state.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub budget: Option<super::budget::Budget>,
}

/// The figures that need the breakage material: the product's GSD from its B, new surface,
/// the energy-size figures and the classical comminution laws.
#[derive(Debug, Clone, Serialize)]
pub struct Product {
    /// Mass-weighted breakage of the product.
    pub product_b: f64,
    /// Feed and product characteristic sizes D10, D50, D80 (m).
    pub feed_d10_d50_d80_m: [f64; 3],
    /// See `feed_d10_d50_d80_m`.
    pub product_d10_d50_d80_m: [f64; 3],
    /// D80 feed / D80 product.
    pub reduction_ratio: f64,
    /// Specific surface of feed and product (m²/kg).
    pub feed_specific_surface_m2_per_kg: f64,
    /// See `feed_specific_surface_m2_per_kg`.
    pub product_specific_surface_m2_per_kg: f64,
    /// New surface per unit mass (m²/kg).
    pub new_surface_m2_per_kg: f64,
    /// New surface per unit moment work (m²/J).
    pub new_surface_per_work_m2_per_j: f64,
    /// New surface per unit of all the work put in: rollers, feed pressure and gravity
    /// (m²/J).
    pub new_surface_per_total_work_m2_per_j: f64,
    /// Breakage dissipation over the moment work (NaN, null in summary.json, where the
    /// rollers did no work).
    pub breakage_share_of_work: f64,
    /// Breakage dissipation over all material dissipation.
    pub breakage_share_of_dissipation: f64,
    /// Bond's estimate with the quartz work index for the same F80 → P80 (kWh/t).
    pub bond_kwh_per_t: f64,
    /// The work index this run implies (kWh/t).
    pub bond_work_index_implied_kwh_per_t: f64,
    /// Rittinger's estimate from the new surface with the quartz Rittinger numbers
    /// (kWh/t, low and high).
    pub rittinger_kwh_per_t: [f64; 2],
    /// The Rittinger constant this run implies, E / (1/P80 - 1/F80) (J·m/kg).
    pub rittinger_constant_implied_j_m_per_kg: f64,
    /// The Kick constant this run implies, E / ln(F80/P80) (J/kg).
    pub kick_constant_implied_j_per_kg: f64,
}

/// The report warns when more of a started window's points than this lay outside the saved
/// mesh (the start is then far from the scene's steady state).
pub const START_OUTSIDE_WARNING: f64 = 0.1;

impl Summary {
    /// The figures a study compares (see [`Headline`]); also in summary.json as `headline`.
    pub fn headline(&self) -> Headline {
        self.headline
    }

    fn compute_headline(&self) -> Headline {
        match (&self.steady_product, &self.steady_state.steady) {
            (Some(p), _) => Headline {
                steady: true,
                specific_energy_kwh_per_t: p.specific_energy_kwh_per_t,
                product_b: p.product_b,
                d50_m: p.d10_d50_d80_m[1],
                d80_m: p.d10_d50_d80_m[2],
                new_surface_m2_per_kg: p.new_surface_m2_per_kg,
                new_surface_per_work_m2_per_j: p.new_surface_per_work_m2_per_j,
            },
            (None, Some(st)) => Headline {
                steady: true,
                specific_energy_kwh_per_t: st.specific_energy_j_per_kg / J_PER_KG_PER_KWH_PER_T,
                product_b: f64::NAN,
                d50_m: f64::NAN,
                d80_m: f64::NAN,
                new_surface_m2_per_kg: f64::NAN,
                new_surface_per_work_m2_per_j: f64::NAN,
            },
            (None, None) => Headline {
                steady: false,
                specific_energy_kwh_per_t: self.specific_energy_kwh_per_t,
                product_b: self.fig(|p| p.product_b),
                d50_m: self.fig(|p| p.product_d10_d50_d80_m[1]),
                d80_m: self.fig(|p| p.product_d10_d50_d80_m[2]),
                new_surface_m2_per_kg: self.fig(|p| p.new_surface_m2_per_kg),
                new_surface_per_work_m2_per_j: self.fig(|p| p.new_surface_per_work_m2_per_j),
            },
        }
    }

    /// A breakage figure of the product, NaN when the material is not the breakage material.
    pub fn fig(&self, f: impl Fn(&Product) -> f64) -> f64 {
        self.product.as_ref().map_or(f64::NAN, f)
    }
}

/// The product of the material that passed the gap in the steady stretch, and what it cost.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct SteadyProduct {
    /// Its mass-weighted breakage.
    pub product_b: f64,
    /// Its characteristic sizes D10, D50, D80 (m).
    pub d10_d50_d80_m: [f64; 3],
    /// Its new surface per unit mass (m²/kg).
    pub new_surface_m2_per_kg: f64,
    /// Moment work per passed mass over the stretch (J/kg).
    pub specific_energy_j_per_kg: f64,
    /// The same in kWh/t.
    pub specific_energy_kwh_per_t: f64,
    /// New surface per unit moment work over the stretch (m²/J).
    pub new_surface_per_work_m2_per_j: f64,
}

/// The breakage material's dissipation, by mechanism (J/m): the volume integrals of its
/// STATEV DB, DV, DQ and DT.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct DissipationSplit {
    /// Breakage (the energy that makes new surface).
    pub breakage: f64,
    /// Compaction.
    pub compaction: f64,
    /// Friction (shear) in the sand.
    pub shear: f64,
    /// Elastic energy released at tension cut-off.
    pub tension: f64,
}

impl DissipationSplit {
    /// From the solver's state integrals (in the order DB, DV, DQ, DT).
    pub fn of(e: &explicit_fe::Energy) -> Self {
        let [breakage, compaction, shear, tension] = e.state_integrals;
        DissipationSplit {
            breakage,
            compaction,
            shear,
            tension,
        }
    }
    /// The three mechanisms of the model (without the opening release).
    pub fn material(&self) -> f64 {
        self.breakage + self.compaction + self.shear
    }
}

fn sizes(g: &breakage::gsd::Grading, b: f64) -> [f64; 3] {
    [10.0, 50.0, 80.0].map(|x| g.characteristic_size(x, b).unwrap_or(f64::NAN))
}

/// Computes the summary of a run.
pub fn summarize(r: &MillRun) -> Result<Summary, String> {
    let sc = &r.scene;
    let g = sc.grading()?;
    let rho_s = sc.gsd.solid_density;
    let feed_mass: f64 = r.elements.iter().map(|e| e.mass).sum();
    let (mut mp, mut mb, mut mrho) = (0.0, 0.0, 0.0);
    for e in &r.elements {
        if let Some((_, rho)) = e.crossing {
            mp += e.mass;
            mb += e.mass * e.b;
            mrho += e.mass * rho;
        }
    }
    // NaN for a foreign material (its elements carry no B).
    let b = if mp > 0.0 { mb / mp } else { 0.0 };
    let rho_flake = if mp > 0.0 { mrho / mp } else { f64::NAN };
    // Throughput: slope of the passed mass between 20 % and 80 % of its final value.
    let last = r.rows.last().ok_or("no rows")?;
    let (lo, hi) = (0.2 * last.mass_passed, 0.8 * last.mass_passed);
    // Any row quantity where the passed mass first reaches `m`, interpolated linearly.
    let at_mass = |m: f64, f: &dyn Fn(&super::series::Row) -> f64| {
        r.rows
            .windows(2)
            .find(|w| w[0].mass_passed < m && w[1].mass_passed >= m)
            .map(|w| {
                let t = (m - w[0].mass_passed) / (w[1].mass_passed - w[0].mass_passed);
                f(&w[0]) + t * (f(&w[1]) - f(&w[0]))
            })
    };
    let t_at = |m: f64| at_mass(m, &|row| row.time);
    let row_at = |m: f64| at_mass(m, &|row| row.energy.roller_work);
    let (m25, m75) = (0.25 * last.mass_passed, 0.75 * last.mass_passed);
    let steady = match (row_at(m25), row_at(m75)) {
        (Some(a), Some(c)) => (c - a) / (m75 - m25) / J_PER_KG_PER_KWH_PER_T,
        _ => f64::NAN,
    };
    let throughput = match (t_at(lo), t_at(hi)) {
        (Some(a), Some(c)) if c > a => (hi - lo) / (c - a),
        _ => f64::NAN,
    };
    let classical = rho_flake * 0.5 * sc.mill.gap * sc.mill.speed;
    let e = &r.energy;
    let w = e.roller_work;
    let spec = if mp > 0.0 { w / mp } else { f64::NAN };
    let spec_kwh = spec / J_PER_KG_PER_KWH_PER_T;
    let split = r.layout.map(|_| DissipationSplit::of(e));
    let product = match (r.layout, split) {
        (Some(_), Some(split)) => {
            let feed = sizes(&g, 0.0);
            let prod = sizes(&g, b);
            let ds = g.new_surface(b, rho_s);
            let (f80, p80) = (feed[2], prod[2]);
            let um = |d: f64| d * 1e6;
            let bond_term = 10.0 * (1.0 / um(p80).sqrt() - 1.0 / um(f80).sqrt());
            Some(Product {
                product_b: b,
                feed_d10_d50_d80_m: feed,
                product_d10_d50_d80_m: prod,
                reduction_ratio: f80 / p80,
                feed_specific_surface_m2_per_kg: g.specific_surface(0.0, rho_s),
                product_specific_surface_m2_per_kg: g.specific_surface(b, rho_s),
                new_surface_m2_per_kg: ds,
                new_surface_per_work_m2_per_j: ds * mp / w,
                new_surface_per_total_work_m2_per_j: ds * mp / (w + e.external_work),
                breakage_share_of_work: if w > 0.0 {
                    split.breakage / w
                } else {
                    f64::NAN
                },
                breakage_share_of_dissipation: split.breakage / split.material(),
                bond_kwh_per_t: BOND_WORK_INDEX_QUARTZ * bond_term,
                bond_work_index_implied_kwh_per_t: spec_kwh / bond_term,
                rittinger_kwh_per_t: [
                    ds / RITTINGER_NUMBER_QUARTZ.1 / J_PER_KG_PER_KWH_PER_T,
                    ds / RITTINGER_NUMBER_QUARTZ.0 / J_PER_KG_PER_KWH_PER_T,
                ],
                rittinger_constant_implied_j_m_per_kg: spec / (1.0 / p80 - 1.0 / f80),
                kick_constant_implied_j_per_kg: spec / (f80 / p80).ln(),
            })
        }
        _ => None,
    };
    let mut steady_spec = super::steady::SteadySpec::of(sc, r.initial_mass);
    if let Some(from) = r.steady_from {
        // The stretch the run stopped on (in the window, within the transit its fields
        // held over).
        steady_spec.from = steady_spec.from.max(from);
    }
    let mut steady_state = super::steady::detect(&r.rows, &steady_spec);
    // An interrupted run claims no steady state it had not held for run.steady_mass.
    if r.interrupted.is_some()
        && steady_state.steady.as_ref().is_some_and(|st| {
            st.mass_passed_kg_per_m[1] - st.mass_passed_kg_per_m[0]
                < sc.run.steady_mass * (1.0 - 1e-9)
        })
    {
        steady_state.steady = None;
    }
    let (r_mill, u) = (sc.mill.radius, sc.mill.speed);
    let specific_throughput_constant_t_s_per_h_m3 = steady_state.steady.map(|st| {
        super::steady::specific_throughput_constant(st.throughput_kg_per_s_per_m, r_mill, u)
    });
    let specific_pressing_force_n_per_mm2 = steady_state
        .steady
        .map(|st| super::steady::specific_pressing_force(st.separating_force_n_per_m, r_mill));
    let steady_product = match (&product, steady_state.steady) {
        (Some(_), Some(st)) => {
            let ds = g.new_surface(st.product_b, rho_s);
            Some(SteadyProduct {
                product_b: st.product_b,
                d10_d50_d80_m: sizes(&g, st.product_b),
                new_surface_m2_per_kg: ds,
                specific_energy_j_per_kg: st.specific_energy_j_per_kg,
                specific_energy_kwh_per_t: st.specific_energy_j_per_kg / J_PER_KG_PER_KWH_PER_T,
                new_surface_per_work_m2_per_j: ds / st.specific_energy_j_per_kg,
            })
        }
        _ => None,
    };
    let sampling_error = match steady_state.steady {
        Some(st) => super::sampling::errors(
            &r.rows,
            &st,
            product.as_ref().map(|_| super::figures::ProductOf {
                grading: &g,
                solid_density: rho_s,
            }),
        ),
        None => Vec::new(),
    };
    let product_missing = product.is_none().then(|| match r.breakage_library {
        true => format!(
            "the product GSD, new surface, breakage split and comminution-law figures need B and the dissipations in STATEV, and material.nstatev = {} leaves no room for them",
            sc.material.nstatev
        ),
        false => format!(
            "the product GSD, new surface, breakage split and comminution-law figures need the breakage material; {} is not it",
            r.vumat
        ),
    });
    // Moments while material is in the nip: rows with contact and some mass not yet through.
    let nip: Vec<_> = r
        .rows
        .iter()
        .filter(|row| row.mass_passed > 0.02 * feed_mass && row.mass_passed < 0.98 * feed_mass)
        .collect();
    let mean = |f: &dyn Fn(&super::series::Row) -> f64| {
        if nip.is_empty() {
            f64::NAN
        } else {
            nip.iter().map(|r| f(r)).sum::<f64>() / nip.len() as f64
        }
    };
    let peak = |f: &dyn Fn(&super::series::Row) -> f64| r.rows.iter().map(f).fold(0.0, f64::max);
    let max_pen = peak(&|row| row.penetration) / (0.5 * sc.mill.gap);
    let mut warnings = sc.pre_run_warnings();
    if let Some(t) = r.interrupted {
        warnings.push(format!(
            "the run was interrupted at t = {t:.4} s: these are the figures so far \
             (`breakage mill --restart DIR` continues it)"
        ));
    }
    if let Some(st) = &r.started {
        let m = &st.report;
        let outside = m.nearest as f64 / (m.located + m.nearest).max(1) as f64;
        if outside > START_OUTSIDE_WARNING {
            warnings.push(format!(
                "{:.0} % of this window's points lay outside the mesh of the state it started from ({}) and took the nearest saved cell: the start is far from this scene's steady state",
                100.0 * outside,
                st.file
            ));
        }
    }
    if let Some(f) = r
        .field_change
        .filter(|f| !f.steady(sc.run.steady_tolerance, sc.run.steady_b_tolerance))
    {
        warnings.push(format!(
            "the window's fields did not hold over the last transit ({:.2} of {:.2} g/m passed: B changed by {:.4}, the mean stress by {:.1} %): not steady",
            1e3 * f.over_kg_per_m,
            1e3 * f.transit_kg_per_m,
            f.b_rms,
            100.0 * f.p_rms
        ));
    }
    if e.artificial > 0.05 * e.internal {
        warnings.push(format!(
            "artificial (hourglass) energy is {:.1} % of the internal energy (> 5 %): refine the mesh or raise solver.hourglass_stiffness",
            100.0 * e.artificial / e.internal
        ));
    }
    if sc.mass_scaling.factor > 1.0 || sc.mass_scaling.target_dt > 0.0 {
        let ke_nip = mean(&|row| row.energy.kinetic);
        let ie_nip = mean(&|row| row.energy.internal);
        if ke_nip > 0.05 * ie_nip {
            warnings.push(format!(
                "kinetic energy while material is in the nip is {:.1} % of the internal energy (> 5 %) in a mass-scaled run: not quasi-static; lower mass_scaling.factor",
                100.0 * ke_nip / ie_nip
            ));
        }
    }
    let milled = w > e.external_work.abs();
    if !milled {
        warnings.push(format!(
            "the rollers did less work ({:.3e} J/m) than the feed pressure and gravity ({:.3e} J/m): the material is pushed through, not milled",
            w, e.external_work
        ));
    }
    if r.material_failures > 0 {
        warnings.push(format!(
            "in {} VUMAT calls some point could not be integrated and kept its stress and state; first: {}",
            r.material_failures,
            r.material_message.as_deref().unwrap_or("?")
        ));
    }
    if sc.feed.inflow {
        if steady_state.steady.is_none() {
            warnings.push(format!(
                "the continuously fed mill did not reach steady state by t = {:.4} s ({:.2} g/m passed, {:.2} g/m of them the start-up's column): raise run.end_time",
                r.rows.last().map_or(0.0, |row| row.time),
                1e3 * mp,
                1e3 * r.initial_mass
            ));
        }
    } else if mp < 0.99 * sc.run.stop_fraction * feed_mass {
        warnings.push(format!(
            "only {:.1} % of the feed passed the gap by t = {:.4} s: raise run.end_time",
            100.0 * mp / feed_mass,
            last.time
        ));
    }
    if e.balance_error() > 0.01 {
        warnings.push(format!(
            "energy balance error {:.2} % (> 1 %)",
            100.0 * e.balance_error()
        ));
    }
    if max_pen > 0.1 {
        warnings.push(format!(
            "contact penetration reached {:.1} % of the half gap: raise solver.contact_stiffness",
            100.0 * max_pen
        ));
    }
    let mut summary = Summary {
        title: sc.title.clone(),
        gap_m: sc.mill.gap,
        speed_m_per_s: sc.mill.speed,
        mass_scaling: sc.mass_scaling.factor,
        speed_over_wave_speed: sc.mill.speed / r.wave_speed,
        time_s: last.time,
        ended: r.ended.clone(),
        interrupted_at_s: r.interrupted,
        feed_mass_kg_per_m: feed_mass,
        continuous_feed: sc.feed.inflow,
        rows_born: r.births,
        initial_mass_kg_per_m: r.initial_mass,
        mass_passed_kg_per_m: mp,
        throughput_kg_per_s_per_m: throughput,
        throughput_classical_kg_per_s_per_m: classical,
        flake_density_kg_per_m3: rho_flake,
        product,
        product_missing,
        moment_work_j_per_m: w,
        mean_moment_n_m_per_m: mean(&|row| row.moment),
        peak_moment_n_m_per_m: peak(&|row| row.moment),
        mean_separating_force_n_per_m: mean(&|row| row.separating_force),
        peak_separating_force_n_per_m: peak(&|row| row.separating_force),
        specific_energy_j_per_kg: spec,
        specific_energy_kwh_per_t: spec_kwh,
        marginal_specific_energy_kwh_per_t: steady,
        milled,
        steady_state,
        field_change: r.field_change,
        started_from: r.started.clone(),
        banding: r.banding,
        profiles: r.profiles.clone(),
        steady_product,
        specific_throughput_constant_t_s_per_h_m3,
        specific_pressing_force_n_per_mm2,
        sampling_error,
        energy: *e,
        dissipation_split: split,
        stored_energy: e.stored(),
        energy_balance: e.balance(),
        balance_error: e.balance_error(),
        max_penetration_over_half_gap: max_pen,
        steps: r.steps,
        element_updates: r.element_updates,
        wall_s: r.wall,
        element_updates_per_s: r.element_updates as f64 / r.wall,
        warnings,
        headline: Headline {
            steady: false,
            specific_energy_kwh_per_t: f64::NAN,
            product_b: f64::NAN,
            d50_m: f64::NAN,
            d80_m: f64::NAN,
            new_surface_m2_per_kg: f64::NAN,
            new_surface_per_work_m2_per_j: f64::NAN,
        },
        budget: None,
    };
    summary.headline = summary.compute_headline();
    let run = &sc.run;
    if (!run.bands.is_empty() || !run.calibration.is_empty())
        && summary.steady_state.steady.is_some()
    {
        let bands = (!run.bands.is_empty())
            .then(|| super::budget::Bands::read(std::path::Path::new(&run.bands)))
            .transpose();
        let study = (!run.calibration.is_empty()).then(|| std::path::Path::new(&run.calibration));
        match bands.and_then(|b| {
            super::budget::budget_of(sc, &summary.sampling_error, "this run", b.as_ref(), study)
        }) {
            Ok(b) => summary.budget = Some(b),
            Err(e) => summary.warnings.push(format!("no error budget: {e}")),
        }
    }
    Ok(summary)
}

/// What the energy account's shares are shares of, and its name: the roller moment work
/// where the rollers do work (at least 1e-6 of all work put in); otherwise all work put in
/// (rollers, feed pressure and gravity: a resting roller, `mill.speed = 0`); `None` (a
/// dash) when no work went in at all.
pub fn share_reference(e: &explicit_fe::Energy) -> (Option<f64>, &'static str) {
    let all = e.roller_work + e.external_work;
    if e.roller_work > 0.0 && e.roller_work >= 1e-6 * all.abs() {
        (Some(e.roller_work), "in % of the roller moment work")
    } else if all > 0.0 {
        (
            Some(all),
            "in % of all work put in (feed pressure and gravity: the rollers did no work)",
        )
    } else {
        (None, "none: no work was put in")
    }
}

/// The text report.
pub fn text(r: &MillRun, s: &Summary) -> String {
    let mut o = String::new();
    heading(&mut o, r, s);
    energy_account(&mut o, r, s);
    throughput_and_steady_state(&mut o, r, s);
    product(&mut o, r, s);
    cost(&mut o, r, s);
    warnings(&mut o, s);
    o
}

/// The run's title, scene, material and mesh, how it ended, and where it started from.
fn heading(o: &mut String, r: &MillRun, s: &Summary) {
    use std::fmt::Write;
    let mm = |v: f64| v * 1e3;
    let _ = writeln!(o, "breakage mill: {}", s.title);
    let _ = writeln!(
        o,
        "  gap {:.3} mm, U {} m/s, roller R {} m, mu {}; feed {} x {} mm (half width x height) at {} kg/m3, {} kPa",
        mm(s.gap_m),
        s.speed_m_per_s,
        r.scene.mill.radius,
        r.scene.mill.friction,
        mm(r.scene.feed.half_width),
        mm(r.scene.feed.height),
        r.scene.feed.density,
        r.scene.feed.pressure / 1e3
    );
    let _ = writeln!(
        o,
        "  material: {}; mesh {}; mass scaling {}; U/c = {:.3e}",
        r.vumat,
        match r.scene.mill.frame {
            super::scene::Frame::Window => {
                let (w, a) = (&r.scene.window, &r.ale);
                format!(
                    "an ALE window fixed in the mill's frame, {} x {} ({} elements, {:.1} mm above to {:.1} mm below the gap line, rows graded {}, columns {}), remapped every {} steps ({} remaps, {} points limited to first order, largest Courant number {:.3})",
                    w.across,
                    w.rows,
                    w.across * w.rows,
                    1e3 * (r.scene.wall_bottom() + w.top),
                    1e3 * w.bottom,
                    w.row_grading,
                    w.column_grading,
                    w.remap_interval,
                    a.as_ref().map_or(0, |a| a.remaps),
                    a.as_ref().map_or(0, |a| a.limited),
                    a.as_ref().map_or(0.0, |a| a.courant)
                )
            }
            super::scene::Frame::Lagrangian => format!(
                "{} x {} ({} rows, {} elements{})",
                r.scene.mesh.across,
                r.scene.mesh.along,
                r.scene.rows(),
                r.scene.rows() * r.scene.mesh.across,
                if r.scene.feed.inflow {
                    format!(", continuous feed: {} rows born again", r.births)
                } else {
                    String::new()
                }
            ),
        },
        s.mass_scaling,
        s.speed_over_wave_speed
    );
    let _ = writeln!(o, "  ended: {}", s.ended);
    if let Some(st) = &s.started_from {
        let m = &st.report;
        let _ = writeln!(
            o,
            "  started from {} (\"{}\" at t = {:.4} s): {} points in its mesh, {} outside it (the nearest taken), {} nodes outside; it held {:.3} g/m, this window {:.3} g/m",
            st.file,
            st.title,
            m.saved_time,
            m.located,
            m.nearest,
            m.nodes_nearest,
            1e3 * m.saved_mass,
            1e3 * m.mass
        );
    }
    if let Some(f) = &s.field_change {
        let _ = writeln!(
            o,
            "  the window's fields over the last {:.2} g/m passed (a transit: {:.2} g/m): B changed by {:.4} (RMS), the mean stress by {:.1} % (RMS; tolerances {} and {:.0} %)",
            1e3 * f.over_kg_per_m,
            1e3 * f.transit_kg_per_m,
            f.b_rms,
            100.0 * f.p_rms,
            r.scene.run.steady_b_tolerance,
            100.0 * r.scene.run.steady_tolerance
        );
    }
}

/// The energy account, each term with its share.
fn energy_account(o: &mut String, r: &MillRun, s: &Summary) {
    use std::fmt::Write;
    let e = &s.energy;
    let (reference, of) = share_reference(&s.energy);
    let pc = |v: f64| match reference {
        Some(r) => format!("{:>7.2} %", 100.0 * v / r),
        None => format!("{:>7}  ", "-"),
    };
    let (stored, balance) = (s.stored_energy, s.energy_balance);
    let _ = writeln!(o);
    let _ = writeln!(
        o,
        "Energy account (J per m of roller, half model; the mill is twice; shares {of}):"
    );
    let mut lines = vec![
        ("roller moment work  ALLWK", e.roller_work),
        ("feed pressure + gravity", e.external_work),
        ("internal energy     ALLIE", e.internal),
        ("  stored elastic    ALLSE", stored),
        ("  dissipated (enerInelas)", e.inelastic),
    ];
    if let Some(d) = &s.dissipation_split {
        lines.extend([
            ("    breakage", d.breakage),
            ("    compaction", d.compaction),
            ("    friction in the sand", d.shear),
            ("    released in tension", d.tension),
        ]);
    }
    lines.extend([
        ("kinetic             ALLKE", e.kinetic),
        ("kinetic of product", e.kinetic_out),
        ("kinetic of the feed born", e.kinetic_in),
    ]);
    if r.scene.mass_scaling.variable_dt > 0.0 {
        lines.push(("kinetic of mass scaled in", e.kinetic_scaled));
    }
    if r.ale.is_some() {
        lines.push(("kinetic the remaps moved", e.remap_kinetic));
        lines.push(("penalty the remaps moved", e.remap_contact));
    }
    if r.started.is_some() {
        lines.push(("kinetic at the start", e.initial_kinetic));
        lines.push(("penalty at the start", e.initial_penalty));
    }
    lines.extend([
        ("viscous             ALLVD", e.viscous),
        ("hourglass           ALLAE", e.artificial),
        ("roller friction     ALLFD", e.friction),
        ("contact penalty", e.penalty),
        ("balance            ETOTAL", balance),
    ]);
    for (name, v) in lines {
        let _ = writeln!(o, "  {name:<28} {v:>12.5e}   {}", pc(v));
    }
    let _ = writeln!(
        o,
        "  balance error {:.3e} of the largest energy",
        s.balance_error
    );
}

/// Throughput, and the steady state with its figures, sampling errors and budget.
fn throughput_and_steady_state(o: &mut String, r: &MillRun, s: &Summary) {
    use std::fmt::Write;
    let _ = writeln!(o);
    let _ = writeln!(o, "Throughput (half model, per m of roller):");
    let _ = writeln!(
        o,
        "  passed {:.5} of {:.5} kg/m; measured {:.4} kg/s/m; rho_flake (s/2) U = {:.4} kg/s/m (rho_flake {:.0} kg/m3); ratio {:.3}",
        s.mass_passed_kg_per_m,
        s.feed_mass_kg_per_m,
        s.throughput_kg_per_s_per_m,
        s.throughput_classical_kg_per_s_per_m,
        s.flake_density_kg_per_m3,
        s.throughput_kg_per_s_per_m / s.throughput_classical_kg_per_s_per_m
    );
    let _ = writeln!(
        o,
        "  mill (both rollers): {:.4} kg/s per m, {:.3} t/h per m",
        2.0 * s.throughput_kg_per_s_per_m,
        2.0 * s.throughput_kg_per_s_per_m * 3.6
    );
    let _ = writeln!(
        o,
        "  moment: mean {:.4} N m/m, peak {:.4} N m/m; separating force: mean {:.1} N/m, peak {:.1} N/m",
        s.mean_moment_n_m_per_m,
        s.peak_moment_n_m_per_m,
        s.mean_separating_force_n_per_m,
        s.peak_separating_force_n_per_m
    );
    match &s.steady_state.steady {
        Some(st) => {
            let _ = writeln!(
                o,
                "  steady state from {:.3} to {:.3} g/m passed (t = {:.4} to {:.4} s): moment {:.2} N m/m, separating force {:.1} N/m, throughput {:.4} kg/s/m, {:.3} kWh/t, product B {}",
                1e3 * st.mass_passed_kg_per_m[0],
                1e3 * st.mass_passed_kg_per_m[1],
                st.time_s[0],
                st.time_s[1],
                st.moment_n_m_per_m,
                st.separating_force_n_per_m,
                st.throughput_kg_per_s_per_m,
                st.specific_energy_j_per_kg / J_PER_KG_PER_KWH_PER_T,
                if st.product_b.is_nan() {
                    "- (not the breakage material)".to_string()
                } else {
                    format!("{:.4}", st.product_b)
                }
            );
            let _ = writeln!(
                o,
                "  windows of {:.3} g/m in it agree within {:.1} % (tolerance {:.0} %); its two halves differ by {:.1} % at most",
                1e3 * r.scene.run.steady_window,
                100.0 * s.steady_state.spread,
                100.0 * r.scene.run.steady_tolerance,
                100.0 * s.steady_state.drift
            );
            let sc = &s.steady_state.scatter;
            let _ = writeln!(
                o,
                "  the windows' largest deviations from their mean: moment {:.1} %, separating force {:.1} %, throughput {:.1} %, specific energy {:.1} %, B {:.4}",
                100.0 * sc.moment,
                100.0 * sc.separating_force,
                100.0 * sc.throughput,
                100.0 * sc.specific_energy,
                sc.b
            );
            if !s.sampling_error.is_empty() {
                let _ = writeln!(
                    o,
                    "  standard errors of the stretch's means (batch means; * correlation between batches not ruled out):"
                );
                for e in &s.sampling_error {
                    if e.value.is_nan() {
                        continue;
                    }
                    let f = e.figure;
                    let _ = writeln!(
                        o,
                        "    {:<28} {:>22} {:<9} ({:.2} %, {} batches, lag-1 {:+.2}){}",
                        f.label(),
                        f.with_error(e.value, e.standard_error),
                        f.unit(),
                        100.0 * e.relative(),
                        e.batches,
                        e.lag1,
                        if e.independent { "" } else { " *" }
                    );
                }
            }
            if let Some(b) = &s.budget {
                let _ = writeln!(
                    o,
                    "  error budget (run.bands, run.calibration; relative, combined as independent, summed in brackets; also budget.md):"
                );
                for line in super::budget::table(b).lines() {
                    let _ = writeln!(o, "    {line}");
                }
                for src in &b.sources {
                    let _ = writeln!(o, "    {src}");
                }
            }
            let _ = writeln!(
                o,
                "  specific throughput constant m-dot = Q/(D L U) {:.2} t s/(h m3); specific pressing force F/(D L) {:.3} N/mm2",
                s.specific_throughput_constant_t_s_per_h_m3.unwrap_or(f64::NAN),
                s.specific_pressing_force_n_per_mm2.unwrap_or(f64::NAN)
            );
            if let Some(p) = &s.steady_product {
                let um = |v: f64| v * 1e6;
                let _ = writeln!(
                    o,
                    "  steady product: B {:.4}, D10 / D50 / D80 {:.1} / {:.1} / {:.1} um, new surface {:.2} m2/kg, {:.4} kWh/t, new surface per moment work {:.1} cm2/J",
                    p.product_b,
                    um(p.d10_d50_d80_m[0]),
                    um(p.d10_d50_d80_m[1]),
                    um(p.d10_d50_d80_m[2]),
                    p.new_surface_m2_per_kg,
                    p.specific_energy_kwh_per_t,
                    1e4 * p.new_surface_per_work_m2_per_j
                );
            }
        }
        None => {
            let _ = writeln!(
                o,
                "  never reached steady state: no stretch of {:.3} g/m passed{} whose windows of {:.3} g/m agree within {:.0} % ({})",
                1e3 * r.scene.run.steady_mass,
                if r.scene.feed.inflow {
                    format!(
                        " after {} times the start-up's {:.2} g/m",
                        r.scene.run.steady_after,
                        1e3 * r.initial_mass
                    )
                } else {
                    String::new()
                },
                1e3 * r.scene.run.steady_window,
                100.0 * r.scene.run.steady_tolerance,
                if s.steady_state.pairs == 0 {
                    "not even two windows passed to compare".to_string()
                } else {
                    format!(
                        "the closest first pair: {:.0} % over {} pairs",
                        100.0 * s.steady_state.closest,
                        s.steady_state.pairs
                    )
                }
            );
        }
    }
}

/// The product's GSD and the energy-size figures.
fn product(o: &mut String, r: &MillRun, s: &Summary) {
    use std::fmt::Write;
    let (reference, of) = share_reference(&s.energy);
    let _ = writeln!(o);
    let whole = if r.scene.feed.inflow {
        " of the whole run (the start-up's column included; the steady product is above)"
    } else {
        ""
    };
    let _ = writeln!(o, "Product{whole}:");
    match &s.product {
        Some(p) => {
            let um = |v: f64| v * 1e6;
            let _ = writeln!(o, "  breakage B = {:.4}", p.product_b);
            let _ = writeln!(
                o,
                "  D10 / D50 / D80: feed {:.1} / {:.1} / {:.1} um, product {:.1} / {:.1} / {:.1} um; reduction ratio D80 {:.2}",
                um(p.feed_d10_d50_d80_m[0]),
                um(p.feed_d10_d50_d80_m[1]),
                um(p.feed_d10_d50_d80_m[2]),
                um(p.product_d10_d50_d80_m[0]),
                um(p.product_d10_d50_d80_m[1]),
                um(p.product_d10_d50_d80_m[2]),
                p.reduction_ratio
            );
            let _ = writeln!(
                o,
                "  specific surface {:.3} -> {:.3} m2/kg; new surface {:.3} m2/kg",
                p.feed_specific_surface_m2_per_kg,
                p.product_specific_surface_m2_per_kg,
                p.new_surface_m2_per_kg
            );
            let _ = writeln!(o);
        }
        None => {
            let _ = writeln!(
                o,
                "  {}",
                s.product_missing
                    .as_deref()
                    .unwrap_or("no breakage figures")
            );
            let _ = writeln!(o);
        }
    }
    let _ = writeln!(o, "Energy and size{whole}:");
    let _ = writeln!(
        o,
        "  specific energy {:.1} J/kg = {:.3} kWh/t (moment work / passed mass); marginal {:.3} kWh/t (dW/dm over 25-75 % of the passed mass)",
        s.specific_energy_j_per_kg, s.specific_energy_kwh_per_t, s.marginal_specific_energy_kwh_per_t
    );
    if let Some(p) = &s.product {
        let _ = writeln!(
                o,
                "  new surface per unit moment work {:.4e} m2/J ({:.2} cm2/J); per unit of all work in (rollers + feed) {:.2} cm2/J",
                p.new_surface_per_work_m2_per_j,
                1e4 * p.new_surface_per_work_m2_per_j,
                1e4 * p.new_surface_per_total_work_m2_per_j
            );
        let breakage = s
            .dissipation_split
            .as_ref()
            .map_or(f64::NAN, |d| d.breakage);
        let _ = writeln!(
            o,
            "  breakage dissipation: {}, {:.2} % of the material dissipation",
            match reference {
                Some(r) if breakage.is_finite() =>
                    format!("{:.2} % {of}", 100.0 * breakage / r).replacen("in % ", "", 1),
                _ => "- of the work (none was put in)".into(),
            },
            100.0 * p.breakage_share_of_dissipation
        );
        let _ = writeln!(
                o,
                "  Bond (Wi {} kWh/t, quartz): {:.3} kWh/t for this F80 -> P80; implied work index {:.2} kWh/t",
                BOND_WORK_INDEX_QUARTZ, p.bond_kwh_per_t, p.bond_work_index_implied_kwh_per_t
            );
        let _ = writeln!(
                o,
                "  Rittinger (10-100 cm2/J, quartz): {:.3}-{:.3} kWh/t for this new surface; implied C_R {:.4e} J m/kg",
                p.rittinger_kwh_per_t[0], p.rittinger_kwh_per_t[1], p.rittinger_constant_implied_j_m_per_kg
            );
        let _ = writeln!(
                o,
                "  Kick: implied C_K {:.1} J/kg per unit ln(F80/P80) (Kick has no tabulated constant for quartz)",
                p.kick_constant_implied_j_per_kg
            );
    }
}

/// What the run cost: steps, wall time and where it went, the stable step and the settings.
fn cost(o: &mut String, r: &MillRun, s: &Summary) {
    use std::fmt::Write;
    let mm = |v: f64| v * 1e3;
    let _ = writeln!(o);
    let _ = writeln!(
        o,
        "Run: {} steps, dt {:.3e} -> {:.3e} s, {} element updates{} in {:.2} s wall = {:.3e} element updates/s",
        s.steps,
        r.dt_first,
        r.dt_last,
        s.element_updates,
        match r.scene.solver.element.points() {
            1 => String::new(),
            n => format!(" ({} material point updates, {n} an element)", n as u64 * s.element_updates),
        },
        s.wall_s,
        s.element_updates_per_s
    );
    let t = [
        r.timers.element_pass,
        r.timers.contact,
        r.timers.nodal_update,
        r.timers.averaging,
        r.timers.remap,
    ];
    let total = r.wall.max(1e-12);
    let _ = writeln!(
        o,
        "  time: element pass (kinematics + VUMAT + forces) {:.1} %, contact {:.1} %, nodal update {:.1} %,{}{}{} rest (output, freezing) {:.1} %",
        100.0 * t[0] / total,
        100.0 * t[1] / total,
        100.0 * t[2] / total,
        if r.ale.is_some() {
            format!(" ALE remaps {:.1} %,", 100.0 * t[4] / total)
        } else {
            String::new()
        },
        if r.scene.material.is_nonlocal() {
            format!(" non-local averaging {:.1} %,", 100.0 * t[3] / total)
        } else {
            String::new()
        },
        if r.checkpoints > 0 {
            format!(
                " {} checkpoint(s) {:.2} %,",
                r.checkpoints,
                100.0 * r.checkpoint_seconds / total
            )
        } else {
            String::new()
        },
        100.0 * (total - t.iter().sum::<f64>() - r.checkpoint_seconds) / total
    );
    let m = &r.scene.material;
    if m.is_nonlocal() {
        let d50 = r
            .scene
            .grading()
            .ok()
            .and_then(|g| g.characteristic_size(50.0, 0.0));
        let _ = writeln!(
            o,
            "  non-local breakage: R = {:.3} mm{}, m = {}, EB averaged every {} step(s){} (bell weight, current configuration)",
            1e3 * m.nonlocal_radius,
            d50.map_or(String::new(), |d| format!(" = {:.2} d50 of the feed", m.nonlocal_radius / d)),
            m.nonlocal_m,
            m.nonlocal_interval,
            if m.nonlocal_per_element { ", element by element" } else { "" }
        );
    }
    let _ = writeln!(
        o,
        "  stable step from the material's response: effective moduli at the end {:.3} / {:.3} / {:.3} x the first (smallest / median / largest); the contact springs of the nodes near the surfaces count",
        r.modulus_ratio[0], r.modulus_ratio[1], r.modulus_ratio[2]
    );
    let (e, c) = r.limiting_element;
    let _ = writeln!(
        o,
        "  the last step was set by element {} at x = {:.3} mm, y = {:.3} mm",
        e + 1,
        mm(c[0]),
        mm(c[1])
    );
    if r.scene.mass_scaling.variable_dt > 0.0 {
        let (added, factor) = r.variable_mass;
        let _ = writeln!(
            o,
            "  variable mass scaling below dt {:.3e} s: {:.4e} kg/m of mass added (the feed's {:.4e} kg/m physical, {:.4e} scaled), largest density factor of an element {:.1} (the scene's {})",
            r.scene.mass_scaling.variable_dt,
            added,
            s.feed_mass_kg_per_m,
            s.feed_mass_kg_per_m * r.scene.mass_scaling.factor,
            factor,
            r.scene.mass_scaling.factor
        );
    }
    let _ = writeln!(
        o,
        "  largest contact penetration {:.2} % of the half gap",
        100.0 * s.max_penetration_over_half_gap
    );
    let sp = &r.scene.solver;
    let _ = writeln!(
        o,
        "  element: {}",
        match (sp.element, sp.hourglass) {
            (explicit_fe::Formulation::Full, _) =>
                "fully integrated (2 x 2 points, mean dilatation), no hourglass control".into(),
            (explicit_fe::Formulation::FullPlain, _) =>
                "fully integrated (2 x 2 points, each its own dilatation), no hourglass control"
                    .into(),
            (_, explicit_fe::HourglassForm::FlanaganBelytschko) => format!(
                "one point, Flanagan-Belytschko hourglass control {} of the modulus",
                sp.hourglass_stiffness
            ),
            (_, explicit_fe::HourglassForm::Physical) => format!(
                "one point, physical (assumed-strain) hourglass control x {}",
                sp.hourglass_scale
            ),
            (_, explicit_fe::HourglassForm::PhysicalTotal) => format!(
                "one point, physical (assumed-strain) hourglass control in total form x {}",
                sp.hourglass_scale
            ),
        }
    );
    let bd = &s.banding;
    let _ = writeln!(
        o,
        "  banding along the symmetry line, 0-{:.0} mm above the gap ({} rows): eps_v changes {:.4} per row on average, {:.4} at most, oscillation {:.4}; B {:.4} per row, oscillation {:.4}",
        mm(super::run::BANDING_HEIGHT),
        bd.rows,
        bd.eps_v_mean_step,
        bd.eps_v_max_step,
        bd.eps_v_oscillation,
        bd.b_mean_step,
        bd.b_oscillation
    );
}

/// The warnings, or that there are none.
fn warnings(o: &mut String, s: &Summary) {
    use std::fmt::Write;
    if s.warnings.is_empty() {
        let _ = writeln!(o, "No warnings.");
    } else {
        for w in &s.warnings {
            let _ = writeln!(o, "WARNING: {w}");
        }
    }
}

/// The time series as CSV (SI units in the header).
pub fn csv(r: &MillRun) -> String {
    use std::fmt::Write;
    let mut o = String::from(
        "time_s,dt_s,omega_rad_per_s,moment_N_m_per_m,separating_force_N_per_m,roller_work_J_per_m,external_work_J_per_m,internal_J_per_m,stored_J_per_m,breakage_J_per_m,compaction_J_per_m,shear_J_per_m,kinetic_J_per_m,kinetic_out_J_per_m,viscous_J_per_m,artificial_J_per_m,friction_J_per_m,penalty_J_per_m,balance_J_per_m,mass_passed_kg_per_m,B_passed,penetration_m,active_elements,touching_nodes\n",
    );
    for row in &r.rows {
        let e = &row.energy;
        let split = r.layout.map(|_| DissipationSplit::of(e));
        let _ = writeln!(
            o,
            "{:.9e},{:.6e},{:.6e},{:.6e},{:.6e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.6e},{:.9e},{:.6e},{:.6e},{},{}",
            row.time,
            row.dt,
            row.omega,
            row.moment,
            row.separating_force,
            e.roller_work,
            e.external_work,
            e.internal,
            e.stored(),
            split.map_or(f64::NAN, |d| d.breakage),
            split.map_or(f64::NAN, |d| d.compaction),
            split.map_or(f64::NAN, |d| d.shear),
            e.kinetic,
            e.kinetic_out,
            e.viscous,
            e.artificial,
            e.friction,
            e.penalty,
            e.balance(),
            row.mass_passed,
            row.b_passed,
            row.penetration,
            row.active,
            row.touching
        );
    }
    o
}
