//! The energy-size relations of comminution, and the charts a comminution engineer reads
//! them from: specific energy against the product's P80 and P50 on log-log axes with the
//! Bond, Rittinger and Kick laws drawn through a reference point, and new surface against
//! specific energy (Rittinger's law is a line through the origin there).
//!
//! With F the feed's and P the product's size of the same measure (80 % or 50 % passing),
//! the laws give the specific energy E as
//! - Bond: `E = 10 Wi (1/√P − 1/√F)`, sizes in µm, E and the work index Wi in kWh/t;
//! - Rittinger: `E = C_R (1/P − 1/F)`;
//! - Kick: `E = C_K ln(F/P)`.

use crate::charts::Series;
use plotters::coord::combinators::BindKeyPoints;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// One test or run: its specific energy and its product.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergySize {
    /// Specific energy (kWh/t).
    pub specific_energy_kwh_per_t: f64,
    /// Product P80 (m).
    pub p80_m: f64,
    /// Product P50 (m).
    pub p50_m: f64,
    /// New surface per unit mass (m²/kg).
    pub new_surface_m2_per_kg: f64,
}

impl EnergySize {
    fn finite(&self) -> bool {
        [
            self.specific_energy_kwh_per_t,
            self.p80_m,
            self.p50_m,
            self.new_surface_m2_per_kg,
        ]
        .iter()
        .all(|v| v.is_finite())
            && self.p80_m > 0.0
            && self.p50_m > 0.0
            && self.specific_energy_kwh_per_t > 0.0
    }
}

/// A classical energy-size law.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Law {
    /// Bond (1952), `E ∝ 1/√P − 1/√F`.
    Bond,
    /// Rittinger (1867), `E ∝ 1/P − 1/F`.
    Rittinger,
    /// Kick (1885), `E ∝ ln(F/P)`.
    Kick,
}

impl Law {
    /// The three, in the order they are drawn.
    pub const ALL: [Law; 3] = [Law::Bond, Law::Rittinger, Law::Kick];

    /// The law's size function of feed `f` and product `p` (µm): E is its constant times it.
    pub fn shape(self, f_um: f64, p_um: f64) -> f64 {
        match self {
            Law::Bond => 10.0 * (1.0 / p_um.sqrt() - 1.0 / f_um.sqrt()),
            Law::Rittinger => 1.0 / p_um - 1.0 / f_um,
            Law::Kick => (f_um / p_um).ln(),
        }
    }

    /// The law's constant that puts it through `(p_um, e)` for feed `f_um`: Bond's work
    /// index Wi (kWh/t), Rittinger's C_R (kWh/t µm), Kick's C_K (kWh/t). NaN where the
    /// product is not finer than the feed.
    pub fn constant_through(self, f_um: f64, p_um: f64, e: f64) -> f64 {
        let s = self.shape(f_um, p_um);
        if s > 0.0 {
            e / s
        } else {
            f64::NAN
        }
    }

    /// The legend: the law's name and its constant.
    pub fn label(self, c: f64) -> String {
        match self {
            Law::Bond => format!("Bond, Wi = {c:.3} kWh/t"),
            Law::Rittinger => format!("Rittinger, C_R = {c:.4e} kWh/t um"),
            Law::Kick => format!("Kick, C_K = {c:.4} kWh/t"),
        }
    }
}

/// The reference point the laws are drawn through: the middle one by product size.
fn middle(points: &[EnergySize], size: impl Fn(&EnergySize) -> f64) -> Option<EnergySize> {
    let mut p: Vec<EnergySize> = points.iter().copied().filter(|p| p.finite()).collect();
    p.sort_by(|a, b| size(a).total_cmp(&size(b)));
    p.get(p.len() / 2).copied()
}

/// The charts of `points` into `dir`, named `{prefix}energy_size_p80.svg`,
/// `{prefix}energy_size_p50.svg` and `{prefix}new_surface_energy.svg`. `feed80_m` and
/// `feed50_m` are the feed's sizes. Points that are not finite (no B) are left out; with
/// none left nothing is drawn.
pub fn write_charts(
    dir: &Path,
    prefix: &str,
    what: &str,
    points: &[EnergySize],
    feed80_m: f64,
    feed50_m: f64,
) -> Result<Vec<PathBuf>, String> {
    let good: Vec<EnergySize> = points.iter().copied().filter(|p| p.finite()).collect();
    if good.is_empty() {
        return Ok(Vec::new());
    }
    let mut files = Vec::new();
    for (name, measure, feed, size) in [
        (
            "energy_size_p80.svg",
            "P80",
            feed80_m,
            (|p: &EnergySize| p.p80_m) as fn(&EnergySize) -> f64,
        ),
        ("energy_size_p50.svg", "P50", feed50_m, |p: &EnergySize| {
            p.p50_m
        }),
    ] {
        let f_um = feed * 1e6;
        let mut data: Vec<(f64, f64)> = good
            .iter()
            .map(|p| (size(p) * 1e6, p.specific_energy_kwh_per_t))
            .collect();
        data.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mid = middle(&good, size).expect("at least one point");
        let (pm, em) = (size(&mid) * 1e6, mid.specific_energy_kwh_per_t);
        // The laws over the data's size range, widened by half on each side, but finer
        // than the feed.
        let lo = data[0].0 / 1.5;
        let hi = (data[data.len() - 1].0 * 1.5).min(0.999 * f_um);
        let mut lines = Vec::new();
        for law in Law::ALL {
            let c = law.constant_through(f_um, pm, em);
            if !c.is_finite() || hi <= lo {
                continue;
            }
            let pts = (0..=100)
                .map(|i| {
                    let p = lo * (hi / lo).powf(i as f64 / 100.0);
                    (p, c * law.shape(f_um, p))
                })
                .filter(|&(_, e)| e > 0.0)
                .collect();
            lines.push((law.label(c), pts));
        }
        let path = dir.join(format!("{prefix}{name}"));
        chart(
            &path,
            &format!("energy-size, {what}: specific energy against product {measure}"),
            &format!("product {measure} [um] (feed {measure} {f_um:.0} um)"),
            "specific energy [kWh/t]",
            &(format!("{what} (laws through the middle one)"), data),
            &lines,
            true,
        )?;
        files.push(path);
    }
    // New surface against specific energy, with Rittinger's proportionality.
    let mut data: Vec<(f64, f64)> = good
        .iter()
        .map(|p| (p.specific_energy_kwh_per_t, p.new_surface_m2_per_kg))
        .collect();
    data.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mid = middle(&good, |p| p.specific_energy_kwh_per_t).expect("a point");
    let slope = mid.new_surface_m2_per_kg / mid.specific_energy_kwh_per_t;
    let e_max = data[data.len() - 1].0 * 1.1;
    let line = (
        format!("Rittinger: new surface proportional to energy, {slope:.4} m2/kg per kWh/t"),
        vec![(0.0, 0.0), (e_max, slope * e_max)],
    );
    let path = dir.join(format!("{prefix}new_surface_energy.svg"));
    chart(
        &path,
        &format!("{what}: new surface against specific energy"),
        "specific energy [kWh/t]",
        "new surface [m2/kg]",
        &(what.to_string(), data),
        &[line],
        false,
    )?;
    files.push(path);
    Ok(files)
}

/// Data points (marked and joined) and lines, on log-log axes or on linear axes from the
/// origin.
fn chart(
    path: &Path,
    title: &str,
    xl: &str,
    yl: &str,
    data: &Series,
    lines: &[Series],
    log: bool,
) -> Result<(), String> {
    let keep =
        |&(x, y): &(f64, f64)| x.is_finite() && y.is_finite() && (!log || (x > 0.0 && y > 0.0));
    let all: Vec<(f64, f64)> = data.1.iter().filter(|p| keep(p)).copied().collect();
    if all.is_empty() {
        return Ok(());
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in all
        .iter()
        .chain(lines.iter().flat_map(|l| l.1.iter()).filter(|p| keep(p)))
    {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let root = SVGBackend::new(path, (820, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    macro_rules! body {
        ($xr:expr, $yr:expr) => {{
            let mut c = ChartBuilder::on(&root)
                .caption(title, ("sans-serif", 20))
                .margin(16)
                .x_label_area_size(48)
                .y_label_area_size(80)
                .build_cartesian_2d($xr, $yr)
                .map_err(|e| e.to_string())?;
            c.configure_mesh()
                .x_desc(xl)
                .y_desc(yl)
                .x_labels(10)
                .x_label_formatter(&|v| short(*v))
                .y_label_formatter(&|v| short(*v))
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .map_err(|e| e.to_string())?;
            for (i, (name, pts)) in lines.iter().enumerate() {
                let color = Palette99::pick(i + 1).to_rgba();
                let pts: Vec<(f64, f64)> = pts.iter().filter(|p| keep(p)).copied().collect();
                c.draw_series(LineSeries::new(pts, color.stroke_width(2)))
                    .map_err(|e| e.to_string())?
                    .label(name.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
            }
            c.draw_series(LineSeries::new(all.iter().copied(), BLACK.stroke_width(1)))
                .map_err(|e| e.to_string())?;
            c.draw_series(all.iter().map(|&p| Circle::new(p, 5, BLACK.filled())))
                .map_err(|e| e.to_string())?
                .label(data.0.as_str())
                .legend(|(x, y)| Circle::new((x + 10, y), 5, BLACK.filled()));
            c.configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(|e| e.to_string())?;
        }};
    }
    if log {
        let (xr, yr) = ((x0 / 1.2, x1 * 1.2), (y0 / 1.3, y1 * 1.3));
        body!(
            (xr.0..xr.1)
                .log_scale()
                .with_key_points(log_ticks(xr.0, xr.1)),
            (yr.0..yr.1)
                .log_scale()
                .with_key_points(log_ticks(yr.0, yr.1))
        );
    } else {
        body!(0.0..x1 * 1.05, 0.0..y1 * 1.1);
    }
    root.present().map_err(|e| e.to_string())
}

/// Ticks for a log axis over `[lo, hi]`: 1-2-5 in each decade, finer where that gives
/// fewer than four.
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let ticks = |mantissas: &[f64]| -> Vec<f64> {
        let (d0, d1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
        (d0..=d1)
            .flat_map(|d| mantissas.iter().map(move |m| m * 10f64.powi(d)))
            .filter(|&t| t >= lo && t <= hi)
            .collect()
    };
    for m in [
        &[1.0, 2.0, 5.0][..],
        &[1.0, 1.5, 2.0, 3.0, 5.0, 7.0],
        &[
            1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.5, 3.0, 3.5, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0,
        ],
    ] {
        let t = ticks(m);
        if t.len() >= 4 {
            return t;
        }
    }
    let m: Vec<f64> = (10..100).map(|k| k as f64 / 10.0).collect();
    ticks(&m)
}

/// A tick label in three significant digits, without the float's noise.
fn short(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_ticks_are_never_too_few() {
        assert_eq!(
            log_ticks(0.9, 110.0),
            [1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0]
        );
        let narrow = log_ticks(850.0, 1100.0);
        assert!(narrow.len() >= 2 && narrow.iter().all(|&t| (850.0..=1100.0).contains(&t)));
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(short(0.7000000000000001), "0.7");
        assert_eq!(short(1000.0), "1000");
        assert_eq!(short(0.123456), "0.123");
        assert_eq!(short(2.5), "2.5");
        assert_eq!(short(0.0), "0");
    }

    #[test]
    fn each_law_goes_through_its_reference_point() {
        let (f, p, e) = (1000.0, 150.0, 1.7);
        for law in Law::ALL {
            let c = law.constant_through(f, p, e);
            assert!((c * law.shape(f, p) - e).abs() < 1e-12, "{law:?}");
        }
        // Bond's work index by hand: E = 10 Wi (1/sqrt(P) - 1/sqrt(F)).
        let wi = e / (10.0 * (1.0 / 150f64.sqrt() - 1.0 / 1000f64.sqrt()));
        assert!((Law::Bond.constant_through(f, p, e) - wi).abs() < 1e-12 * wi);
        // Kick: halving the size twice costs twice the energy of halving it once.
        let k = Law::Kick.constant_through(f, 500.0, 1.0);
        assert!((k * Law::Kick.shape(f, 250.0) - 2.0).abs() < 1e-12);
        // Rittinger: the energy is the new surface's (1/P - 1/F).
        let r = Law::Rittinger.constant_through(f, 500.0, 1.0);
        assert!((r * Law::Rittinger.shape(f, 250.0) - 3.0).abs() < 1e-12);
        // No product finer than the feed: no constant.
        assert!(Law::Bond.constant_through(f, 1200.0, 1.0).is_nan());
    }

    #[test]
    fn the_charts_are_drawn_and_skip_what_has_no_size() {
        let dir = std::env::temp_dir().join(format!("energy_size_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let pts: Vec<EnergySize> = [(0.5, 600e-6, 300e-6, 20.0), (1.0, 300e-6, 120e-6, 60.0)]
            .iter()
            .map(|&(e, p80, p50, s)| EnergySize {
                specific_energy_kwh_per_t: e,
                p80_m: p80,
                p50_m: p50,
                new_surface_m2_per_kg: s,
            })
            .chain([EnergySize {
                specific_energy_kwh_per_t: 1.0,
                p80_m: f64::NAN,
                p50_m: f64::NAN,
                new_surface_m2_per_kg: f64::NAN,
            }])
            .collect();
        let files = write_charts(&dir, "t_", "test", &pts, 1.1e-3, 0.9e-3).unwrap();
        assert_eq!(files.len(), 3);
        for f in &files {
            let svg = std::fs::read_to_string(f).unwrap();
            assert!(
                svg.contains("<svg") && svg.contains("circle"),
                "{}",
                f.display()
            );
        }
        let p80 = std::fs::read_to_string(&files[0]).unwrap();
        assert!(p80.contains("Bond, Wi") && p80.contains("Kick") && p80.contains("Rittinger"));
        let none = write_charts(&dir, "n_", "test", &pts[2..], 1.1e-3, 0.9e-3).unwrap();
        assert!(none.is_empty());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
