//! SVG plots of a material-point run (plotters).

use crate::charts::{line_chart, log_x_chart, Series};
use crate::library::BreakageLayout;
use crate::point::output::{axial_strain, derived, direct_name, loaded_axis};
use crate::point::run::Row;
use crate::point::scene::Scene;
use std::path::{Path, PathBuf};

/// Writes the plots next to the CSV; returns their paths.
pub fn write_all(
    dir: &Path,
    scene: &Scene,
    rows: &[Row],
    layout: Option<BreakageLayout>,
) -> Result<Vec<PathBuf>, String> {
    let d: Vec<_> = rows.iter().map(derived).collect();
    let mut files = Vec::new();
    let mut chart = |name: &str,
                     title: &str,
                     xl: &str,
                     yl: &str,
                     series: Vec<Series>,
                     log_y: bool|
     -> Result<(), String> {
        let path = dir.join(name);
        line_chart(&path, title, xl, yl, &series, log_y)?;
        files.push(path);
        Ok(())
    };
    let pts = |f: &dyn Fn(usize) -> (f64, f64)| (0..rows.len()).map(f).collect::<Vec<_>>();
    // The strain along the loaded direction, whichever a raw stage loads.
    let axis = loaded_axis(rows);
    let axial = |k: usize| axial_strain(&rows[k], axis);
    let axial_label = format!(
        "axial strain {} [%] (the loaded direction; compression positive)",
        direct_name(axis)
    );
    chart(
        "q_axial_strain.svg",
        &format!("{}: deviator stress", scene.title),
        &axial_label,
        "q [MPa]",
        vec![("q".into(), pts(&|k| (100.0 * axial(k), d[k].q / 1e6)))],
        false,
    )?;
    chart(
        "p_eps_v.svg",
        &format!("{}: compression curve", scene.title),
        "volumetric strain [%] (compaction positive)",
        "p [MPa] (log scale)",
        vec![("p".into(), pts(&|k| (100.0 * d[k].eps_v, d[k].p / 1e6)))],
        true,
    )?;
    if let Some(l) = layout {
        chart(
            "B_p.svg",
            &format!("{}: breakage", scene.title),
            "p [MPa]",
            "B [-]",
            vec![("B".into(), pts(&|k| (d[k].p / 1e6, rows[k].statev[l.b])))],
            false,
        )?;
        let sv = |k: usize, i: usize| rows[k].statev.get(i).copied().unwrap_or(0.0) / 1e3;
        let x = |k: usize| 100.0 * axial(k);
        chart(
            "energy_split.svg",
            &format!("{}: where the work goes", scene.title),
            &axial_label,
            "energy per unit volume [kJ/m3]",
            vec![
                ("external work".into(), pts(&|k| (x(k), rows[k].work / 1e3))),
                (
                    "free energy".into(),
                    pts(&|k| (x(k), (rows[k].sse - rows[0].sse) / 1e3)),
                ),
                (
                    "breakage dissipation".into(),
                    pts(&|k| (x(k), sv(k, l.dissipations[0]))),
                ),
                (
                    "compaction dissipation".into(),
                    pts(&|k| (x(k), sv(k, l.dissipations[1]))),
                ),
                (
                    "friction dissipation".into(),
                    pts(&|k| (x(k), sv(k, l.dissipations[2]))),
                ),
            ],
            false,
        )?;
        if let Some(g) = &scene.gsd {
            let n = rows.len() - 1;
            let at: Vec<usize> = match &g.curves_at {
                Some(v) => v.iter().copied().filter(|&k| k <= n).collect(),
                None => vec![0, n / 4, n / 2, 3 * n / 4, n],
            };
            let (i0, i1) = g
                .grading
                .initial
                .sizes()
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(a, b), &s| (a.min(s), b.max(s)));
            use breakage::gsd::Distribution;
            let (u0, u1) = g.grading.ultimate.bounds();
            let (lo, hi) = (i0.min(u0).ln(), i1.max(u1).ln());
            let sizes: Vec<f64> = (0..=200)
                .map(|i| (lo + (hi - lo) * i as f64 / 200.0).exp())
                .collect();
            let series: Vec<Series> = at
                .iter()
                .map(|&k| {
                    let b = rows[k].statev[l.b].clamp(0.0, 1.0);
                    (
                        format!("increment {k}, B = {b:.3}"),
                        sizes
                            .iter()
                            .map(|&s| (s * 1e3, g.grading.passing(s, b)))
                            .collect(),
                    )
                })
                .collect();
            let path = dir.join("gsd.svg");
            log_x_chart(
                &path,
                &format!("{}: grain size distribution", scene.title),
                "grain size D [mm]",
                "passing fraction F(D, B)",
                &series,
            )?;
            files.push(path);
        }
    }
    Ok(files)
}
