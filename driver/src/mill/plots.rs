//! SVG pictures of a mill run, of a sweep and of a study's grid of values (plotters).

use super::outcome::Figures;
use super::run::{MillRun, Profile, Snapshot};
use super::summary::Summary;
use crate::charts::{line_chart, log_x_chart, Series};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// A perceptually ordered colour map (viridis anchors), `t` in [0, 1].
fn colour(t: f64) -> RGBColor {
    const A: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * 4.0;
    let i = (x.floor() as usize).min(3);
    let f = x - i as f64;
    let mix = |a: f64, b: f64| (a + f * (b - a)).round() as u8;
    RGBColor(
        mix(A[i].0, A[i + 1].0),
        mix(A[i].1, A[i + 1].1),
        mix(A[i].2, A[i + 1].2),
    )
}

/// The mesh coloured by a field, one panel per snapshot, with the roller and the wall.
fn field_picture(
    path: &Path,
    run: &MillRun,
    title: &str,
    unit: &str,
    field: &dyn Fn(&Snapshot) -> &[f64],
    scale: f64,
    range: (f64, f64),
) -> Result<(), String> {
    let sc = &run.scene;
    let n = run.snapshots.len().max(1);
    let (w, h) = (170 * n as u32 + 150, 980);
    let root = SVGBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let root = root
        .titled(title, ("sans-serif", 20))
        .map_err(|e| e.to_string())?;
    let (panels, bar) = root.split_horizontally(170 * n as u32);
    let cells = panels.split_evenly((1, n));
    let mm = 1e3;
    let x_max = (sc.feed.half_width + 0.6e-3) * mm;
    let y_top = (sc.wall_bottom() + sc.feed.height + 0.5e-3) * mm;
    let y_low = run
        .snapshots
        .iter()
        .flat_map(|sn| sn.x.iter().map(|p| p[1]))
        .fold(0.0f64, f64::min);
    let y_bot = (y_low - 0.5e-3).max(-0.5 * sc.mill.radius) * mm;
    let r = sc.mill.radius;
    let xc = 0.5 * sc.mill.gap + r;
    for (snap, cell) in run.snapshots.iter().zip(cells.iter()) {
        let mut chart = ChartBuilder::on(cell)
            .caption(format!("t = {:.1} ms", snap.time * 1e3), ("sans-serif", 15))
            .margin(6)
            .x_label_area_size(30)
            .y_label_area_size(36)
            .build_cartesian_2d(0.0..x_max, y_bot..y_top)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(3)
            .y_labels(12)
            .x_desc("x [mm]")
            .y_desc("y [mm]")
            .draw()
            .map_err(|e| e.to_string())?;
        let values = field(snap);
        chart
            .draw_series(snap.connectivity.iter().enumerate().map(|(e, conn)| {
                let pts: Vec<(f64, f64)> = conn
                    .iter()
                    .map(|&i| (snap.x[i][0] * mm, snap.x[i][1] * mm))
                    .collect();
                let t = (scale * values[e] - range.0) / (range.1 - range.0);
                Polygon::new(pts, colour(t).filled())
            }))
            .map_err(|e| e.to_string())?;
        // Roller surface and hopper wall.
        let ys: Vec<f64> = (0..=200)
            .map(|k| y_bot + (y_top - y_bot) * k as f64 / 200.0)
            .collect();
        let arc: Vec<(f64, f64)> = ys
            .iter()
            .filter_map(|&y| {
                let yy = y / mm;
                (yy.abs() < r).then(|| ((xc - (r * r - yy * yy).sqrt()) * mm, y))
            })
            .filter(|&(x, _)| x <= x_max)
            .collect();
        chart
            .draw_series(LineSeries::new(arc, BLACK.stroke_width(2)))
            .map_err(|e| e.to_string())?;
        let xw = sc.feed.half_width * mm;
        chart
            .draw_series(LineSeries::new(
                vec![(xw, sc.wall_bottom() * mm), (xw, y_top)],
                RED.stroke_width(2),
            ))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(LineSeries::new(
                vec![(0.0, 0.0), (x_max, 0.0)],
                BLACK.mix(0.4).stroke_width(1),
            ))
            .map_err(|e| e.to_string())?;
    }
    // Colour bar.
    let mut cb = ChartBuilder::on(&bar)
        .margin(30)
        .margin_top(60)
        .y_label_area_size(60)
        .caption(unit, ("sans-serif", 15))
        .build_cartesian_2d(0.0..1.0, range.0..range.1)
        .map_err(|e| e.to_string())?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| e.to_string())?;
    let steps = 100;
    cb.draw_series((0..steps).map(|k| {
        let a = range.0 + (range.1 - range.0) * k as f64 / steps as f64;
        let b = range.0 + (range.1 - range.0) * (k + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            colour(k as f64 / (steps - 1) as f64).filled(),
        )
    }))
    .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

/// Writes the pictures of a run; returns their paths.
pub fn write_run(dir: &Path, run: &MillRun, s: &Summary) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    if !run.snapshots.is_empty() {
        files.extend(field_pictures(dir, run)?);
    }
    line_pictures(dir, run, s, &mut files)?;
    Ok(files)
}

/// `field_B.svg` and `field_p.svg`.
fn field_pictures(dir: &Path, run: &MillRun) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    let ours = run.layout.is_some();
    let b_max = run
        .snapshots
        .iter()
        .flat_map(|sn| sn.b.iter().copied())
        .fold(0.0f64, f64::max)
        .max(1e-3);
    if ours {
        let path = dir.join("field_B.svg");
        field_picture(
            &path,
            run,
            "breakage B (x stretched; black: roller, red: hopper wall, grey: gap line)",
            "B [-]",
            &|sn| &sn.b,
            1.0,
            (0.0, b_max),
        )?;
        files.push(path);
    }
    let mut ps: Vec<f64> = run
        .snapshots
        .iter()
        .flat_map(|sn| sn.p.iter().copied())
        .filter(|v| v.is_finite())
        .collect();
    ps.sort_by(f64::total_cmp);
    // The 99th percentile, so that one contact element does not wash out the picture.
    let p_hi = ps
        .get(((ps.len() as f64) * 0.99) as usize)
        .copied()
        .unwrap_or(1.0)
        .max(1.0);
    let path = dir.join("field_p.svg");
    field_picture(
        &path,
        run,
        "mean stress p, compression positive (x stretched)",
        "p [MPa]",
        &|sn| &sn.p,
        1e-6,
        (0.0, p_hi * 1e-6),
    )?;
    files.push(path);
    Ok(files)
}

/// The moment, energy, throughput and GSD charts.
fn line_pictures(
    dir: &Path,
    run: &MillRun,
    s: &Summary,
    files: &mut Vec<PathBuf>,
) -> Result<(), String> {
    let ms = |t: f64| t * 1e3;
    let series = |f: &dyn Fn(&super::series::Row) -> f64| -> Vec<(f64, f64)> {
        run.rows.iter().map(|r| (ms(r.time), f(r))).collect()
    };
    let mut chart = |name: &str, title: &str, yl: &str, ser: Vec<Series>| -> Result<(), String> {
        let path = dir.join(name);
        line_chart(&path, title, "time [ms]", yl, &ser, false)?;
        files.push(path);
        Ok(())
    };
    chart(
        "moment.svg",
        "drive moment of one roller",
        "moment [N m per m of roller]",
        vec![("moment".into(), series(&|r| r.moment))],
    )?;
    let mut energies = vec![
        (
            "roller work ALLWK".into(),
            series(&|r| r.energy.roller_work),
        ),
        ("internal ALLIE".into(), series(&|r| r.energy.internal)),
    ];
    if run.layout.is_some() {
        // The breakage material's split: its DB, DV, DQ integrated over the volume.
        energies.extend([
            ("breakage".into(), series(&|r| r.energy.state_integrals[0])),
            (
                "compaction".into(),
                series(&|r| r.energy.state_integrals[1]),
            ),
            (
                "friction in sand".into(),
                series(&|r| r.energy.state_integrals[2]),
            ),
        ]);
    } else {
        energies.push((
            "dissipated (enerInelas)".into(),
            series(&|r| r.energy.inelastic),
        ));
    }
    energies.extend([
        (
            "roller friction ALLFD".into(),
            series(&|r| r.energy.friction),
        ),
        (
            "kinetic ALLKE + product".into(),
            series(&|r| r.energy.kinetic + r.energy.kinetic_out),
        ),
        (
            "artificial + viscous".into(),
            series(&|r| r.energy.artificial + r.energy.viscous),
        ),
        ("balance ETOTAL".into(), series(&|r| r.energy.balance())),
    ]);
    chart(
        "energy.svg",
        "energy account (half model)",
        "energy [J per m of roller]",
        energies,
    )?;
    chart(
        "throughput.svg",
        "mass through the gap (half model)",
        "mass passed [g per m of roller]",
        vec![("passed".into(), series(&|r| 1e3 * r.mass_passed))],
    )?;
    if s.product.is_none() {
        return Ok(());
    }
    let g = run.scene.grading()?;
    let (lo, hi) = (
        run.scene.gsd.d_min,
        run.scene
            .gsd
            .d_max
            .max(g.initial.sizes().last().copied().unwrap_or(0.0)),
    );
    let curve = |b: f64| -> Vec<(f64, f64)> {
        (0..=200)
            .map(|k| {
                let d = lo * (hi / lo).powf(k as f64 / 200.0);
                (d * 1e6, g.passing(d, b))
            })
            .collect()
    };
    let path = dir.join("gsd.svg");
    log_x_chart(
        &path,
        &format!(
            "grain size distribution: feed and product (B = {:.3})",
            s.fig(|p| p.product_b)
        ),
        "grain size D [um]",
        "fraction passing [-]",
        &[
            ("feed".into(), curve(0.0)),
            (
                format!("product, B = {:.3}", s.fig(|p| p.product_b)),
                curve(s.fig(|p| p.product_b)),
            ),
            ("ultimate".into(), curve(1.0)),
        ],
    )?;
    files.push(path);
    Ok(())
}

/// Sweep pictures: specific energy, new surface and new surface per unit work against the
/// swept value, the best value marked, and the energy-size relations.
pub fn write_sweep(
    dir: &Path,
    label: &str,
    xs: &[f64],
    sums: &[Figures],
    best: Option<usize>,
) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    let pairs = |f: &dyn Fn(&Figures) -> f64, only_milled: bool| -> Vec<(f64, f64)> {
        xs.iter()
            .zip(sums)
            .filter(|(_, s)| s.milled || !only_milled)
            .map(|(&x, s)| (x, f(s)))
            .collect()
    };
    let mark = |f: &dyn Fn(&Figures) -> f64| -> Series {
        match best {
            Some(i) => (
                format!("optimum {:.4}", xs[i]),
                vec![(xs[i], f(&sums[i])), (xs[i], f(&sums[i]))],
            ),
            None => ("".into(), Vec::new()),
        }
    };
    for (name, title, yl, f, only_milled) in [
        (
            "sweep_specific_energy.svg",
            "specific energy (moment work per passed mass)",
            "specific energy [kWh/t]",
            &(|s: &Figures| s.headline.specific_energy_kwh_per_t) as &dyn Fn(&Figures) -> f64,
            false,
        ),
        (
            "sweep_new_surface.svg",
            "new surface per unit mass",
            "new surface [m2/kg]",
            &|s: &Figures| s.headline.new_surface_m2_per_kg,
            false,
        ),
        (
            "sweep_surface_per_work.svg",
            "new surface per unit moment work (runs the rollers mill)",
            "new surface per work [cm2/J]",
            &|s: &Figures| 1e4 * s.headline.new_surface_per_work_m2_per_j,
            true,
        ),
        (
            "sweep_product_b.svg",
            "product breakage",
            "B [-]",
            &|s: &Figures| s.headline.product_b,
            false,
        ),
    ] {
        let path = dir.join(name);
        marked_chart(&path, title, label, yl, &pairs(f, only_milled), &mark(f))?;
        files.push(path);
    }
    // The energy-size relations across the runs the rollers mill.
    if let Some(f) = sums.iter().find(|s| s.milled) {
        let pts: Vec<_> = sums
            .iter()
            .filter(|s| s.milled)
            .map(|s| s.energy_size())
            .collect();
        files.extend(crate::energy_size::write_charts(
            dir,
            "sweep_",
            "the sweep's runs",
            &pts,
            f.feed_d80_m,
            f.feed_d50_m,
        )?);
    }
    Ok(files)
}

fn marked_chart(
    path: &Path,
    title: &str,
    xl: &str,
    yl: &str,
    pts: &[(f64, f64)],
    mark: &Series,
) -> Result<(), String> {
    let good: Vec<(f64, f64)> = pts
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    if good.is_empty() {
        return Ok(());
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in &good {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let px = 0.05 * (x1 - x0).max(x0.abs() * 0.1 + 1e-12);
    let py = 0.08 * (y1 - y0).max(y0.abs() * 0.1 + 1e-12);
    let root = SVGBackend::new(path, (820, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(80)
        .build_cartesian_2d((x0 - px)..(x1 + px), (y0 - py)..(y1 + py))
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(xl)
        .y_desc(yl)
        .draw()
        .map_err(|e| e.to_string())?;
    let blue = Palette99::pick(0).to_rgba();
    chart
        .draw_series(LineSeries::new(good.iter().copied(), blue.stroke_width(2)))
        .map_err(|e| e.to_string())?;
    chart
        .draw_series(good.iter().map(|&p| Circle::new(p, 4, blue.filled())))
        .map_err(|e| e.to_string())?;
    if let Some(&(x, y)) = mark.1.first() {
        chart
            .draw_series(std::iter::once(Circle::new((x, y), 9, RED.stroke_width(3))))
            .map_err(|e| e.to_string())?
            .label(mark.0.as_str())
            .legend(|(x, y)| Circle::new((x, y), 6, RED.stroke_width(3)));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

/// The fields across the channel of several runs (one per mesh, say) overlaid: a row of
/// panels per height of [`super::run::PROFILE_HEIGHTS`], a column per field (eps_v, the
/// plastic shear strain, B), the elements of each run as points against x (mm).
pub fn profiles_chart(path: &Path, runs: &[(String, Vec<Profile>)]) -> Result<(), String> {
    type Field = fn(&Profile) -> &[f64];
    let fields: [(&str, Field); 3] = [
        ("volumetric strain eps_v [-]", |p| &p.eps_v),
        ("plastic shear strain [-]", |p| &p.plastic_shear),
        ("breakage B [-]", |p| &p.b),
    ];
    let heights: Vec<f64> = runs
        .first()
        .map(|r| r.1.iter().map(|p| p.height_m).collect())
        .unwrap_or_default();
    let (nr, nc) = (heights.len().max(1), fields.len());
    let root = SVGBackend::new(path, (420 * nc as u32, 300 * nr as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let root = root
        .titled(
            "across the channel at the end of the run, by mesh",
            ("sans-serif", 20),
        )
        .map_err(|e| e.to_string())?;
    let cells = root.split_evenly((nr, nc));
    let palette = [BLUE, RED, GREEN, MAGENTA, BLACK, CYAN];
    for (i, &y0) in heights.iter().enumerate() {
        for (j, (name, get)) in fields.iter().enumerate() {
            let series: Vec<(String, Vec<(f64, f64)>)> = runs
                .iter()
                .filter_map(|(label, ps)| {
                    let p = ps.iter().find(|p| p.height_m == y0)?;
                    let pts = p
                        .x_m
                        .iter()
                        .zip(get(p).iter())
                        .filter(|(_, v)| v.is_finite())
                        .map(|(x, v)| (1e3 * x, *v))
                        .collect();
                    Some((label.clone(), pts))
                })
                .collect();
            let all = series.iter().flat_map(|s| s.1.iter());
            let (mut x1, mut v0, mut v1) = (0.0f64, f64::INFINITY, f64::NEG_INFINITY);
            for &(x, v) in all {
                x1 = x1.max(x);
                v0 = v0.min(v);
                v1 = v1.max(v);
            }
            if !v0.is_finite() {
                continue;
            }
            let pad = 0.05 * (v1 - v0).max(1e-6);
            let mut chart = ChartBuilder::on(&cells[i * nc + j])
                .caption(
                    format!("{name}, y = {:.0} mm", 1e3 * y0),
                    ("sans-serif", 15),
                )
                .margin(8)
                .x_label_area_size(32)
                .y_label_area_size(56)
                .build_cartesian_2d(0.0..(1.05 * x1).max(1e-3), (v0 - pad)..(v1 + pad))
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc("x [mm]")
                .draw()
                .map_err(|e| e.to_string())?;
            for (k, (label, pts)) in series.iter().enumerate() {
                let c = palette[k % palette.len()];
                // Points, not a line: where a row is slanted two elements of one column span
                // the height, and a line through both would draw a zigzag between rows.
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))
                    .map_err(|e| e.to_string())?
                    .label(label.as_str())
                    .legend(move |(x, y)| Circle::new((x + 8, y), 3, c.filled()));
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(|e| e.to_string())?;
        }
    }
    root.present().map_err(|e| e.to_string())
}
