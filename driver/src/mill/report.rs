//! What a mill run reports, as text (`report.txt`, printed) and as a CSV time series
//! (`mill.csv`): its summary ([`super::summary`]) shown in the units of the trade.

use super::figures::J_PER_KG_PER_KWH_PER_T;
use super::run::MillRun;
use super::summary::{DissipationSplit, Summary, BOND_WORK_INDEX_QUARTZ};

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
