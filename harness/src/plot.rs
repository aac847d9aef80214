//! Figures for the reports (plotters), written as PNG and SVG side by side, each to a temporary
//! name first and then renamed.
//!
//! [`profile_panels`] draws panels like the paper's Figure 3: DEM particles as red discs at
//! their true size, continuum free surfaces as black lines, axes in metres.

use anyhow::Context;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One panel of a profile figure.
#[derive(Clone, Debug, Default)]
pub struct ProfilePanel {
    /// Title (with the scores, for Figure 3).
    pub title: String,
    /// Particles as (x, y, radius) in metres.
    pub particles: Vec<[f64; 3]>,
    /// Lines as (label, polyline) — drawn black for the first, then blue, green, grey.
    pub lines: Vec<(String, Vec<(f64, f64)>)>,
    /// x range (m).
    pub x: (f64, f64),
    /// y range (m).
    pub y: (f64, f64),
}

/// Writes the panels stacked vertically to `<stem>.png` and `<stem>.svg`.
pub fn profile_panels(stem: &Path, panels: &[ProfilePanel], width: u32) -> anyhow::Result<()> {
    let aspect = panels
        .first()
        .map_or(0.4, |p| (p.y.1 - p.y.0) / (p.x.1 - p.x.0));
    let panel_h = ((width as f64 - 80.0) * aspect + 70.0).round() as u32;
    let size = (width, panel_h * panels.len().max(1) as u32);
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    let tmp_png = stem.with_extension("tmp.png");
    let tmp_svg = stem.with_extension("tmp.svg");
    {
        let root = BitMapBackend::new(&tmp_png, size).into_drawing_area();
        draw(&root, panels)?;
        root.present().context("writing the PNG")?;
    }
    {
        let root = SVGBackend::new(&tmp_svg, size).into_drawing_area();
        draw(&root, panels)?;
        root.present().context("writing the SVG")?;
    }
    std::fs::rename(&tmp_png, &png)?;
    std::fs::rename(&tmp_svg, &svg)?;
    Ok(())
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panels: &[ProfilePanel],
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e:?}"))?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (area, p) in areas.iter().zip(panels) {
        let mut chart = ChartBuilder::on(area)
            .caption(&p.title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(40)
            .build_cartesian_2d(p.x.0..p.x.1, p.y.0..p.y.1)
            .map_err(|e| anyhow::anyhow!("{e:?}"))?;
        chart
            .configure_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .disable_mesh()
            .draw()
            .map_err(|e| anyhow::anyhow!("{e:?}"))?;
        let (px, _) = chart.plotting_area().get_pixel_range();
        let scale = (px.end - px.start) as f64 / (p.x.1 - p.x.0);
        let red = RGBColor(220, 30, 30);
        chart
            .draw_series(p.particles.iter().map(|q| {
                let r = ((q[2] * scale).round() as i32).max(1);
                Circle::new((q[0], q[1]), r, red.filled())
            }))
            .map_err(|e| anyhow::anyhow!("{e:?}"))?;
        for (k, (label, line)) in p.lines.iter().enumerate() {
            // Black (the reference), then blue and green (the peers' surfaces).
            let color = [
                BLACK,
                RGBColor(30, 90, 220),
                RGBColor(20, 150, 60),
                RGBColor(90, 90, 90),
            ][k.min(3)];
            chart
                .draw_series(LineSeries::new(line.iter().copied(), color.stroke_width(2)))
                .map_err(|e| anyhow::anyhow!("{e:?}"))?
                .label(label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
        if !p.lines.is_empty() {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(|e| anyhow::anyhow!("{e:?}"))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_png_and_svg() {
        let dir = std::env::temp_dir().join(format!("geoflow-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let stem = dir.join("panels");
        let panel = ProfilePanel {
            title: "t = 0.1 s".into(),
            particles: (0..50).map(|k| [0.2 * k as f64, 1.0, 0.1]).collect(),
            lines: vec![("CIP φ = 0.5".into(), vec![(0.0, 2.0), (10.0, 0.0)])],
            x: (0.0, 20.0),
            y: (0.0, 8.0),
        };
        profile_panels(&stem, &[panel.clone(), panel], 800).unwrap();
        let png = std::fs::read(stem.with_extension("png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let svg = std::fs::read_to_string(stem.with_extension("svg")).unwrap();
        assert!(svg.contains("<svg") && svg.contains("t = 0.1 s"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
