//! A mill run's summary (`summary.json`): the energy account, throughput, the product's
//! GSD, the steady stretch's figures with their sampling errors and budget, and the
//! energy-size figures with the classical comminution laws, computed from the run. The text
//! report and the CSV series that show it are [`super::report`]'s.

use super::outcome::Headline;
use super::run::MillRun;
use serde::Serialize;

/// Bond work index of quartz (kWh/t), DyssolTEC/Dyssol-open `unit_crusher.rst`.
pub const BOND_WORK_INDEX_QUARTZ: f64 = 14.93;
/// Rittinger numbers of quartz, new surface per unit energy (m²/J): the range of
/// `research/roller_mill.md` (10–100 cm²/J).
pub const RITTINGER_NUMBER_QUARTZ: (f64, f64) = (1e-3, 1e-2);
use super::figures::J_PER_KG_PER_KWH_PER_T;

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
    let milled = w > e.external_work.abs();
    let warnings = warnings(
        r,
        &Passed {
            mass: mp,
            feed: feed_mass,
            steady: steady_state.steady.is_some(),
            milled,
            max_penetration: max_pen,
            kinetic_in_nip: mean(&|row| row.energy.kinetic),
            internal_in_nip: mean(&|row| row.energy.internal),
        },
    );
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

/// What [`warnings`] reads of a finished run beyond the run itself.
struct Passed {
    /// Mass passed through the gap (kg/m).
    mass: f64,
    /// The feed's mass (kg/m).
    feed: f64,
    /// Whether the run reached steady state.
    steady: bool,
    /// Whether the rollers did more work than the feed pressure and gravity.
    milled: bool,
    /// The largest contact penetration over the half gap (-).
    max_penetration: f64,
    /// Mean kinetic and internal energy while material is in the nip (J/m).
    kinetic_in_nip: f64,
    /// See `kinetic_in_nip`.
    internal_in_nip: f64,
}

/// What a finished run warns of, in the order the report lists them: the scene's own
/// warnings, then the run's (interrupted, a far start, fields that did not hold, hourglass
/// or kinetic energy too large, no milling, points not integrated, no steady state, the
/// balance, the penetration).
fn warnings(r: &MillRun, p: &Passed) -> Vec<String> {
    let sc = &r.scene;
    let e = &r.energy;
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
        let (ke_nip, ie_nip) = (p.kinetic_in_nip, p.internal_in_nip);
        if ke_nip > 0.05 * ie_nip {
            warnings.push(format!(
                "kinetic energy while material is in the nip is {:.1} % of the internal energy (> 5 %) in a mass-scaled run: not quasi-static; lower mass_scaling.factor",
                100.0 * ke_nip / ie_nip
            ));
        }
    }
    if !p.milled {
        warnings.push(format!(
            "the rollers did less work ({:.3e} J/m) than the feed pressure and gravity ({:.3e} J/m): the material is pushed through, not milled",
            e.roller_work, e.external_work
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
        if !p.steady {
            warnings.push(format!(
                "the continuously fed mill did not reach steady state by t = {:.4} s ({:.2} g/m passed, {:.2} g/m of them the start-up's column): raise run.end_time",
                r.rows.last().map_or(0.0, |row| row.time),
                1e3 * p.mass,
                1e3 * r.initial_mass
            ));
        }
    } else if p.mass < 0.99 * sc.run.stop_fraction * p.feed {
        warnings.push(format!(
            "only {:.1} % of the feed passed the gap by t = {:.4} s: raise run.end_time",
            100.0 * p.mass / p.feed,
            r.rows.last().map_or(0.0, |row| row.time)
        ));
    }
    if e.balance_error() > 0.01 {
        warnings.push(format!(
            "energy balance error {:.2} % (> 1 %)",
            100.0 * e.balance_error()
        ));
    }
    if p.max_penetration > 0.1 {
        warnings.push(format!(
            "contact penetration reached {:.1} % of the half gap: raise solver.contact_stiffness",
            100.0 * p.max_penetration
        ));
    }
    warnings
}
