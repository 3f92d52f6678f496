//! Generic SVG charts (plotters) that every tool draws with: line charts on linear or
//! logarithmic axes, and a grid of values with their errors.

use plotters::prelude::*;
use std::path::Path;

pub type Series = (String, Vec<(f64, f64)>);

fn bounds(series: &[Series], log_y: bool) -> Option<(f64, f64, f64, f64)> {
    let pts = series
        .iter()
        .flat_map(|(_, p)| p.iter())
        .filter(|(x, y)| x.is_finite() && y.is_finite() && (!log_y || *y > 0.0));
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if !x0.is_finite() || !y0.is_finite() {
        return None;
    }
    let pad = |a: f64, b: f64| {
        if b > a {
            0.03 * (b - a)
        } else {
            a.abs().max(1.0) * 0.05
        }
    };
    let (px, py) = (pad(x0, x1), pad(y0, y1));
    if log_y {
        Some((x0 - px, x1 + px, y0 / 1.2, y1 * 1.2))
    } else {
        Some((x0 - px, x1 + px, y0 - py, y1 + py))
    }
}

macro_rules! draw {
    ($root:expr, $title:expr, $xl:expr, $yl:expr, $series:expr, $xr:expr, $yr:expr) => {{
        let mut chart = ChartBuilder::on(&$root)
            .caption($title, ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(80)
            .build_cartesian_2d($xr, $yr)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc($xl)
            .y_desc($yl)
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, (name, pts)) in $series.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))
                .map_err(|e| e.to_string())?
                .label(name.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        if $series.len() > 1 {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperLeft)
                .draw()
                .map_err(|e| e.to_string())?;
        }
        $root.present().map_err(|e| e.to_string())?;
    }};
}

/// A line chart with one or more series, written as SVG; the y axis on a log scale when
/// asked (non-positive values are left out).
pub fn line_chart(
    path: &Path,
    title: &str,
    xl: &str,
    yl: &str,
    series: &[Series],
    log_y: bool,
) -> Result<(), String> {
    let series: Vec<Series> = series
        .iter()
        .map(|(n, p)| {
            (
                n.clone(),
                p.iter()
                    .copied()
                    .filter(|&(x, y)| x.is_finite() && y.is_finite() && (!log_y || y > 0.0))
                    .collect(),
            )
        })
        .collect();
    let Some((x0, x1, y0, y1)) = bounds(&series, log_y) else {
        return Ok(());
    };
    let root = SVGBackend::new(path, (820, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    if log_y {
        draw!(root, title, xl, yl, series, x0..x1, (y0..y1).log_scale());
    } else {
        draw!(root, title, xl, yl, series, x0..x1, y0..y1);
    }
    Ok(())
}

/// A chart with a log x axis (for grain sizes).
pub fn log_x_chart(
    path: &Path,
    title: &str,
    xl: &str,
    yl: &str,
    series: &[Series],
) -> Result<(), String> {
    let Some((_, _, _, _)) = bounds(series, false) else {
        return Ok(());
    };
    let (mut x0, mut x1) = (f64::INFINITY, 0.0f64);
    for (_, p) in series {
        for &(x, _) in p {
            x0 = x0.min(x);
            x1 = x1.max(x);
        }
    }
    let root = SVGBackend::new(path, (820, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    draw!(root, title, xl, yl, series, (x0..x1).log_scale(), 0.0..1.0);
    Ok(())
}

/// One cell of [`grid_chart`].
pub struct GridCell {
    /// The value (the cell is coloured by it, saturated at |1|: red up, blue down).
    pub value: f64,
    /// Its error, printed below it.
    pub error: f64,
    /// A mark printed after the error.
    pub mark: &'static str,
    /// Grey instead of the colour (a value that measures nothing).
    pub grey: bool,
    /// Framed (a value to read with care).
    pub framed: bool,
}

/// A grid of values with their errors (`sensitivity.svg`): a row a label, a column a
/// (name, unit), each cell coloured by its value and labelled with it and its error; a
/// missing cell blank; `legend` under the grid.
pub fn grid_chart(
    path: &Path,
    title: &str,
    rows: &[String],
    columns: &[(String, String)],
    cells: &[Vec<Option<GridCell>>],
    legend: &str,
) -> Result<(), String> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let (label_w, cell_w, cell_h, top) = (260i32, 122i32, 46i32, 96i32);
    let (nr, nc) = (rows.len() as i32, columns.len() as i32);
    let (w, h) = (label_w + nc * cell_w + 16, top + nr * cell_h + 56);
    let root = SVGBackend::new(path, (w as u32, h as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let err = |e: DrawingAreaErrorKind<_>| e.to_string();
    let text = |s: &str, size: i32, (x, y): (i32, i32), anchor: Pos| {
        Text::new(
            s.to_string(),
            (x, y),
            TextStyle::from(("sans-serif", size).into_font()).pos(anchor),
        )
    };
    let centre = Pos::new(HPos::Center, VPos::Center);
    let left = Pos::new(HPos::Left, VPos::Center);
    root.draw(&text(title, 18, (w / 2, 20), centre))
        .map_err(err)?;
    for (c, (name, unit)) in columns.iter().enumerate() {
        let x = label_w + c as i32 * cell_w + cell_w / 2;
        root.draw(&text(name, 12, (x, top - 32), centre))
            .map_err(err)?;
        root.draw(&text(&format!("[{unit}]"), 11, (x, top - 16), centre))
            .map_err(err)?;
    }
    for (r, label) in rows.iter().enumerate() {
        let y0 = top + r as i32 * cell_h;
        root.draw(&text(label, 12, (8, y0 + cell_h / 2), left))
            .map_err(err)?;
        for c in 0..columns.len() {
            let x0 = label_w + c as i32 * cell_w;
            let rect = [(x0 + 1, y0 + 1), (x0 + cell_w - 1, y0 + cell_h - 1)];
            let Some(cell) = cells
                .get(r)
                .and_then(|row| row.get(c))
                .and_then(|x| x.as_ref())
            else {
                root.draw(&Rectangle::new(
                    rect,
                    RGBColor(235, 235, 235).stroke_width(1),
                ))
                .map_err(err)?;
                continue;
            };
            let t = cell.value.clamp(-1.0, 1.0);
            let fill = if cell.grey {
                RGBColor(225, 225, 225)
            } else if t >= 0.0 {
                let k = (255.0 * (1.0 - 0.75 * t)) as u8;
                RGBColor(255, k, k)
            } else {
                let k = (255.0 * (1.0 + 0.75 * t)) as u8;
                RGBColor(k, k, 255)
            };
            root.draw(&Rectangle::new(rect, fill.filled()))
                .map_err(err)?;
            if cell.framed {
                root.draw(&Rectangle::new(rect, BLACK.stroke_width(2)))
                    .map_err(err)?;
            }
            let cx = x0 + cell_w / 2;
            root.draw(&text(
                &format!("{:+.3}", cell.value),
                14,
                (cx, y0 + cell_h / 2 - 8),
                centre,
            ))
            .map_err(err)?;
            root.draw(&text(
                &format!("± {:.3}{}", cell.error, cell.mark),
                11,
                (cx, y0 + cell_h / 2 + 10),
                centre,
            ))
            .map_err(err)?;
        }
    }
    root.draw(&text(legend, 11, (8, h - 24), left))
        .map_err(err)?;
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}
