//! The figure of `harness cost` (plotters, PNG, written to a temporary name then renamed):
//! error against wall time on log–log axes, the discretisation error (against the finest rung)
//! on the left and the model error (against the reference) on the right, one curve per method
//! and knob through the rung means with the seeds' standard deviation as error bars, and each
//! method's Pareto front (no rung both cheaper and more accurate) as a dashed line.

use crate::cost::{pareto, CaseReport, Knob, Ladder, Method};
use plotters::prelude::*;
use std::path::Path;

const COLOURS: [RGBColor; 4] = [
    RGBColor(200, 30, 30),
    RGBColor(230, 140, 0),
    RGBColor(30, 90, 200),
    RGBColor(20, 150, 60),
];

/// A log-axis tick label: three significant digits, no trailing zeros.
fn tick(v: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return String::new();
    }
    let digits = (2 - v.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow::anyhow!("{e:?}")
}

/// (wall, error, sd) of each rung of `lad` with a positive finite error; `model` picks the error.
fn rung_points(lad: &Ladder, model: bool) -> Vec<(f64, f64, f64)> {
    lad.rungs
        .iter()
        .filter(|r| r.runs > 0)
        .map(|r| {
            let e = if model { r.model } else { r.disc };
            (r.wall.0, e.0, if e.1.is_finite() { e.1 } else { 0.0 })
        })
        .filter(|p| p.0 > 0.0 && p.0.is_finite() && p.1 > 0.0 && p.1.is_finite())
        .collect()
}

fn panel(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    r: &CaseReport,
    model: bool,
    title: &str,
) -> anyhow::Result<()> {
    let ladders: Vec<&Ladder> = r.ladders.iter().filter(|l| l.knob != Knob::Skin).collect();
    let all: Vec<(f64, f64, f64)> = ladders.iter().flat_map(|l| rung_points(l, model)).collect();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    for p in &all {
        x0 = x0.min(p.0);
        x1 = x1.max(p.0);
        y0 = y0.min((p.1 - p.2).max(p.1 * 0.3));
        y1 = y1.max(p.1 + p.2);
    }
    if all.is_empty() {
        (x0, x1, y0, y1) = (0.1, 10.0, 1e-3, 1.0);
    }
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(
            ((x0 / 1.5)..(x1 * 1.5)).log_scale(),
            ((y0 / 1.5)..(y1 * 1.5)).log_scale(),
        )
        .map_err(err)?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(238, 238, 238))
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .x_desc("wall time per run (s)")
        .y_desc(if model {
            "model error (against the reference)"
        } else {
            "discretisation error (against the finest rung)"
        })
        .draw()
        .map_err(err)?;
    for (k, lad) in ladders.iter().enumerate() {
        let c = COLOURS[k % COLOURS.len()];
        let pts = rung_points(lad, model);
        chart
            .draw_series(LineSeries::new(
                pts.iter().map(|p| (p.0, p.1)),
                c.stroke_width(2),
            ))
            .map_err(err)?
            .label(lad.knob.short())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        chart
            .draw_series(pts.iter().map(|p| Circle::new((p.0, p.1), 4, c.filled())))
            .map_err(err)?;
        chart
            .draw_series(pts.iter().filter(|p| p.2 > 0.0).map(|p| {
                let lo = (p.1 - p.2).max(p.1 * 0.3);
                ErrorBar::new_vertical(p.0, lo, p.1, p.1 + p.2, c.stroke_width(1), 6)
            }))
            .map_err(err)?;
    }
    for (method, name) in [(Method::Dem, "DEM"), (Method::Cip, "CIP")] {
        let pts: Vec<(f64, f64)> = ladders
            .iter()
            .filter(|l| l.knob.method() == method)
            .flat_map(|l| rung_points(l, model))
            .map(|p| (p.0, p.1))
            .collect();
        let front: Vec<(f64, f64)> = pareto(&pts).into_iter().map(|i| pts[i]).collect();
        if front.is_empty() {
            continue;
        }
        let style = ShapeStyle {
            color: BLACK.mix(if method == Method::Dem { 0.9 } else { 0.5 }),
            filled: false,
            stroke_width: 1,
        };
        chart
            .draw_series(DashedLineSeries::new(front.iter().copied(), 6, 4, style))
            .map_err(err)?
            .label(format!("Pareto front ({name})"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        chart
            .draw_series(front.iter().map(|&p| Circle::new(p, 8, style)))
            .map_err(err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    Ok(())
}

/// Writes `path` (PNG): the two panels of case `r`.
pub fn figure(path: &Path, r: &CaseReport, title: &str) -> anyhow::Result<()> {
    let tmp = path.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, (1500, 620)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let halves = root.split_evenly((1, 2));
        panel(
            &halves[0],
            r,
            false,
            &format!("{title}: discretisation error"),
        )?;
        panel(&halves[1], r, true, &format!("{title}: model error"))?;
        root.present().map_err(err)?;
    }
    std::fs::rename(&tmp, path)?;
    Ok(())
}
