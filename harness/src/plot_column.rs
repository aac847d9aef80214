//! Figures of the sand-column report (plotters, PNG, written to a temporary name then renamed):
//! [`column_figure`] draws D_h(t) and D99(t) of every run with the experiment's final diameter
//! marked, and a side view and a top view of one final pile rendered from its particles;
//! [`runout_figure`] the normalised runout against the aspect ratio with the experimental
//! scaling law.

use anyhow::Context;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One diameter curve.
#[derive(Clone, Debug)]
pub struct Curve {
    /// Legend label (only the first curve of a group is labelled).
    pub label: Option<String>,
    /// Colour group (parameter set).
    pub group: usize,
    /// (t (s), D_h (m), D99 (m)).
    pub points: Vec<(f64, f64, f64)>,
}

/// The final pile to draw: (x, y, z, R) per sphere (m).
#[derive(Clone, Debug, Default)]
pub struct PileView {
    /// Title of the two views.
    pub title: String,
    /// Spheres.
    pub spheres: Vec<[f64; 4]>,
    /// Half width of the views (m).
    pub half_width: f64,
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(200, 30, 30),
    RGBColor(30, 90, 200),
    RGBColor(20, 150, 60),
    RGBColor(150, 60, 170),
    RGBColor(230, 140, 0),
    RGBColor(90, 90, 90),
];

/// The legend box of a chart's labelled series, at `pos`.
fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    pos: SeriesLabelPosition,
) -> anyhow::Result<()> {
    chart
        .configure_series_labels()
        .position(pos)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(err)
}

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow::anyhow!("{e:?}")
}

/// Writes `<stem>.png`: D_h(t) and D99(t) (top), side and top view of `pile` (bottom).
pub fn column_figure(
    stem: &Path,
    curves: &[Curve],
    experiment: f64,
    t_end: f64,
    pile: &PileView,
) -> anyhow::Result<()> {
    let png = stem.with_extension("png");
    let tmp = stem.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, (1400, 1100)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (top, bottom) = root.split_vertically(520);
        let halves = top.split_evenly((1, 2));
        let d_top = curves
            .iter()
            .flat_map(|c| c.points.iter().map(|p| p.1.max(p.2)))
            .fold(experiment, f64::max)
            * 1.1
            * 100.0;
        for (k, area) in halves.iter().enumerate() {
            let name = if k == 0 { "D_h" } else { "D99" };
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!("{name}(t); dashed: experiment's final diameter"),
                    ("sans-serif", 18),
                )
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(50)
                .build_cartesian_2d(0.0..t_end, 0.0..d_top)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("t (s)")
                .y_desc(format!("{name} (cm)"))
                .draw()
                .map_err(err)?;
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(0.0, experiment * 100.0), (t_end, experiment * 100.0)],
                    8,
                    5,
                    BLACK.stroke_width(2),
                ))
                .map_err(err)?;
            for c in curves {
                let colour = COLOURS[c.group % COLOURS.len()];
                let s = chart
                    .draw_series(LineSeries::new(
                        c.points
                            .iter()
                            .map(|p| (p.0, 100.0 * if k == 0 { p.1 } else { p.2 })),
                        colour.stroke_width(2),
                    ))
                    .map_err(err)?;
                if let Some(label) = &c.label {
                    s.label(label.as_str()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
                }
            }
            legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        }
        let views = bottom.split_evenly((1, 2));
        draw_view(&views[0], pile, true)?;
        draw_view(&views[1], pile, false)?;
        root.present().context("writing the PNG")?;
    }
    std::fs::rename(&tmp, &png)?;
    Ok(())
}

/// Height colour map (blue low → red high).
fn height_colour(f: f64) -> RGBColor {
    let f = f.clamp(0.0, 1.0);
    let r = (255.0 * f.min(0.5) * 2.0) as u8;
    let b = (255.0 * (1.0 - f).min(0.5) * 2.0) as u8;
    let g = (200.0 * (1.0 - (2.0 * f - 1.0).abs())) as u8;
    RGBColor(r, g, b)
}

fn draw_view<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    pile: &PileView,
    side: bool,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let w = pile.half_width;
    let z_top = pile.spheres.iter().map(|s| s[2] + s[3]).fold(0.0, f64::max);
    let (aw, ah) = area.dim_in_pixel();
    let (plot_w, plot_h) = ((aw as f64 - 80.0).max(1.0), (ah as f64 - 85.0).max(1.0));
    let (y_range, caption) = if side {
        let z_hi = (0.2 * w).max(1.3 * z_top);
        let exaggeration = (plot_h / z_hi) / (plot_w / (2.0 * w));
        (
            0.0..z_hi,
            format!(
                "{}: side view (x–z), vertical scale ×{:.1}",
                pile.title, exaggeration
            ),
        )
    } else {
        (
            -w..w,
            format!("{}: top view (x–y), colour = height", pile.title),
        )
    };
    let z_end = y_range.end;
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(50)
        .build_cartesian_2d(
            (-w * 100.0)..(w * 100.0),
            (y_range.start * 100.0)..(y_range.end * 100.0),
        )
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("x (cm)")
        .y_desc(if side { "z (cm)" } else { "y (cm)" })
        .disable_mesh()
        .draw()
        .map_err(err)?;
    let (px, _) = chart.plotting_area().get_pixel_range();
    let scale = (px.end - px.start) as f64 / (2.0 * w * 100.0);
    // Painter's order: far to near (side view: by y, top view: by z).
    // Only what lies inside the view (plotters does not clip elements to the plotting area).
    let inside =
        |s: &[f64; 4]| s[0].abs() <= w && if side { s[2] <= z_end } else { s[1].abs() <= w };
    let mut order: Vec<usize> = (0..pile.spheres.len())
        .filter(|&k| inside(&pile.spheres[k]))
        .collect();
    if side {
        order.sort_by(|&a, &b| pile.spheres[b][1].total_cmp(&pile.spheres[a][1]));
    } else {
        order.sort_by(|&a, &b| pile.spheres[a][2].total_cmp(&pile.spheres[b][2]));
    }
    let h = z_top.max(f64::MIN_POSITIVE);
    chart
        .draw_series(order.iter().map(|&k| {
            let s = pile.spheres[k];
            let r = ((s[3] * 100.0 * scale).round() as i32).max(1);
            let c = height_colour(s[2] / h);
            let pos = if side {
                (s[0] * 100.0, s[2] * 100.0)
            } else {
                (s[0] * 100.0, s[1] * 100.0)
            };
            Circle::new(pos, r, c.filled())
        }))
        .map_err(err)?;
    Ok(())
}

/// One series of the runout figure: (a, (R∞ − R₀)/R₀ mean, spread).
#[derive(Clone, Debug)]
pub struct RunoutSeries {
    /// Legend label.
    pub label: String,
    /// Points (aspect ratio, normalised runout, ± spread).
    pub points: Vec<(f64, f64, f64)>,
}

/// Writes `<stem>.png`: normalised runout against aspect ratio, with the Lube et al. (2004)
/// scaling for axisymmetric columns, 1.24 a (a < 1.7) and 1.6 a^(1/2) (a > 1.7).
pub fn runout_figure(stem: &Path, series: &[RunoutSeries]) -> anyhow::Result<()> {
    let png = stem.with_extension("png");
    let tmp = stem.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, (800, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let a_max = series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0))
            .fold(3.0, f64::max)
            * 1.1;
        let y_max = series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1 + p.2))
            .fold(1.6 * a_max.sqrt(), f64::max)
            * 1.1;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "normalised runout (R∞ − R₀)/R₀ against a = h₀/R₀",
                ("sans-serif", 18),
            )
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..a_max, 0.0..y_max)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("a")
            .y_desc("(R∞ − R₀)/R₀")
            .draw()
            .map_err(err)?;
        let law: Vec<(f64, f64)> = (1..=100)
            .map(|k| {
                let a = a_max * k as f64 / 100.0;
                (a, if a < 1.7 { 1.24 * a } else { 1.6 * a.sqrt() })
            })
            .collect();
        chart
            .draw_series(LineSeries::new(law, BLACK.stroke_width(2)))
            .map_err(err)?
            .label("Lube et al. 2004 (experiments)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        for (k, s) in series.iter().enumerate() {
            let c = COLOURS[k % COLOURS.len()];
            chart
                .draw_series(
                    s.points.iter().map(|&(a, y, e)| {
                        ErrorBar::new_vertical(a, y - e, y, y + e, c.filled(), 8)
                    }),
                )
                .map_err(err)?;
            chart
                .draw_series(
                    s.points
                        .iter()
                        .map(|&(a, y, _)| Circle::new((a, y), 5, c.filled())),
                )
                .map_err(err)?
                .label(s.label.as_str())
                .legend(move |(x, y)| Circle::new((x + 10, y), 5, c.filled()));
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        root.present().context("writing the PNG")?;
    }
    std::fs::rename(&tmp, &png)?;
    Ok(())
}

/// One line of [`peers_figure`]: label (empty: none), colour group (even: geoflow, solid; odd:
/// a peer, dashed), (t (s), D99 (m)).
pub type PeerCurve = (String, usize, Vec<(f64, f64)>);

/// Writes `<stem>.png`: D99(t) of geoflow and each peer, one line per code and seed
/// (`curves`: label — empty for all but the first seed —, colour group, (t (s), D99 (m))).
/// geoflow's lines are solid, the peers' dashed.
pub fn peers_figure(stem: &Path, curves: &[PeerCurve]) -> anyhow::Result<()> {
    let png = stem.with_extension("png");
    let tmp = stem.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, (900, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let t_end = curves
            .iter()
            .flat_map(|c| c.2.iter().map(|p| p.0))
            .fold(0.1, f64::max);
        let d_top = curves
            .iter()
            .flat_map(|c| c.2.iter().map(|p| p.1))
            .fold(0.1, f64::max)
            * 110.0;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "D99(t): geoflow (solid) and the peers (dashed), every seed",
                ("sans-serif", 18),
            )
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..t_end, 0.0..d_top)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc("D99 (cm)")
            .draw()
            .map_err(err)?;
        for (label, group, pts) in curves {
            let colour = COLOURS[group % COLOURS.len()];
            let line: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, 100.0 * p.1)).collect();
            let style = colour.stroke_width(2);
            let anno = if group % 2 == 0 {
                chart
                    .draw_series(LineSeries::new(line, style))
                    .map_err(err)?
            } else {
                chart
                    .draw_series(DashedLineSeries::new(line, 6, 4, style))
                    .map_err(err)?
            };
            if !label.is_empty() {
                anno.label(label.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            }
        }
        legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        root.present().context("writing the PNG")?;
    }
    std::fs::rename(&tmp, &png)?;
    Ok(())
}
