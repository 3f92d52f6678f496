//! The piston-die series of comminution testing: oedometric compression of the same feed to
//! a list of peak stresses, each from a fresh sample, through the material-point driver (any
//! UMAT), and the energy-size charts of its products.

use crate::energy_size::{write_charts, EnergySize, Law};
use crate::point::material::Umat;
use crate::point::run::{run, RunOptions};
use crate::point::scene::Scene;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The default peak stresses (Pa): 12 to 18 MPa, where the built-in quartz sand crushes in
/// oedometric compression (onset near 10 MPa, 24 % axial strain at 18 MPa).
pub const PEAKS: [f64; 6] = [12e6, 14e6, 15e6, 16e6, 17e6, 18e6];

/// Axial strain beyond which a test is flagged: the model is a small-strain one.
pub const LARGE_STRAIN: f64 = 0.25;

/// One test of the series, at its peak.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Test {
    /// Peak axial stress (Pa).
    pub peak_pa: f64,
    /// Axial strain at the peak (-, compression positive).
    pub axial_strain: f64,
    /// Breakage at the peak.
    pub b: f64,
    /// Work put in per unit (initial) volume (J/m³).
    pub work_j_per_m3: f64,
    /// The energy-size point: work per unit mass and the product.
    pub point: EnergySize,
}

/// Runs the series: the scene's material and GSDs compressed oedometrically to each of
/// `peaks` (Pa) in `increments` increments. `density` (kg/m³) is the sample's bulk
/// density, which turns work per volume into work per mass.
pub fn series(
    scene: &Scene,
    umat: &Umat,
    peaks: &[f64],
    density: f64,
    increments: usize,
) -> Result<Vec<Test>, String> {
    if !(density.is_finite() && density > 0.0) {
        return Err(format!("--density = {density} must be positive (kg/m3)"));
    }
    let g = scene
        .gsd
        .as_ref()
        .ok_or("the piston-die series needs the scene's [gsd] (the feed's and the ultimate GSD)")?;
    let layout = umat
        .breakage_layout(scene)
        .ok_or("the piston-die series needs the breakage material (its B gives the product)")?;
    peaks
        .iter()
        .map(|&peak| {
            let s = scene.piston_die(peak, increments)?;
            let (rows, _) = run(&s, umat, &RunOptions::default(), |_, _| {})
                .map_err(|e| format!("piston die to {:.4} MPa: {e}", peak / 1e6))?;
            let end = rows.last().ok_or("no increment")?;
            let b = end.statev[layout.b];
            let size = |percent: f64| {
                g.grading
                    .characteristic_size(percent, b)
                    .unwrap_or(f64::NAN)
            };
            Ok(Test {
                peak_pa: peak,
                axial_strain: -end.strain[0],
                b,
                work_j_per_m3: end.work,
                point: EnergySize {
                    specific_energy_kwh_per_t: end.work
                        / density
                        / crate::mill::figures::J_PER_KG_PER_KWH_PER_T,
                    p80_m: size(80.0),
                    p50_m: size(50.0),
                    new_surface_m2_per_kg: g.grading.new_surface(b, g.solid_density),
                },
            })
        })
        .collect()
}

/// Writes `piston_die.csv` and the energy-size charts (`piston_die_energy_size_p80.svg`,
/// `…_p50.svg`, `piston_die_new_surface_energy.svg`) into `dir`; returns the files and the
/// table as text.
pub fn write(dir: &Path, scene: &Scene, tests: &[Test]) -> Result<(Vec<PathBuf>, String), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let g = scene.gsd.as_ref().ok_or("no [gsd]")?;
    let feed = |percent: f64| {
        g.grading
            .characteristic_size(percent, 0.0)
            .unwrap_or(f64::NAN)
    };
    let (f80, f50) = (feed(80.0), feed(50.0));
    let mut csv = String::from(
        "peak_stress_MPa,axial_strain,B,work_J_per_m3,specific_energy_kWh_per_t,P80_um,P50_um,\
         new_surface_m2_per_kg,bond_work_index_kWh_per_t\n",
    );
    let mut text = format!(
        "piston-die series of {} (feed F80 {:.1} um, F50 {:.1} um)\n\
         {:>10} {:>9} {:>7} {:>11} {:>9} {:>9} {:>11} {:>10}\n",
        scene.title,
        f80 * 1e6,
        f50 * 1e6,
        "peak [MPa]",
        "eps_a [%]",
        "B",
        "E [kWh/t]",
        "P80 [um]",
        "P50 [um]",
        "dS [m2/kg]",
        "Wi [kWh/t]"
    );
    for t in tests {
        let p = &t.point;
        let wi = Law::Bond.constant_through(f80 * 1e6, p.p80_m * 1e6, p.specific_energy_kwh_per_t);
        let _ = writeln!(
            csv,
            "{},{:.6},{:.6},{:.6e},{:.6},{:.3},{:.3},{:.4},{:.4}",
            t.peak_pa / 1e6,
            t.axial_strain,
            t.b,
            t.work_j_per_m3,
            p.specific_energy_kwh_per_t,
            p.p80_m * 1e6,
            p.p50_m * 1e6,
            p.new_surface_m2_per_kg,
            wi
        );
        let _ = writeln!(
            text,
            "{:>10.1} {:>9.2} {:>7.4} {:>11.4} {:>9.1} {:>9.1} {:>11.2} {:>10.2}",
            t.peak_pa / 1e6,
            100.0 * t.axial_strain,
            t.b,
            p.specific_energy_kwh_per_t,
            p.p80_m * 1e6,
            p.p50_m * 1e6,
            p.new_surface_m2_per_kg,
            wi
        );
    }
    for t in tests.iter().filter(|t| t.axial_strain > LARGE_STRAIN) {
        let _ = writeln!(
            text,
            "WARNING: the test to {:.1} MPa reached {:.0} % axial strain, beyond the \
             small-strain range of the model ({:.0} %)",
            t.peak_pa / 1e6,
            100.0 * t.axial_strain,
            100.0 * LARGE_STRAIN
        );
    }
    let mut files = vec![dir.join("piston_die.csv")];
    crate::files::write_whole(&files[0], &csv)?;
    let pts: Vec<EnergySize> = tests.iter().map(|t| t.point).collect();
    files.extend(write_charts(
        dir,
        "piston_die_",
        "piston-die tests",
        &pts,
        f80,
        f50,
    )?);
    Ok((files, text))
}
