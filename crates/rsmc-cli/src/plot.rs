//! Figures as a control engineer draws them: stacked panels sharing the time axis, labelled
//! axes with units, a legend, the reference dashed. Each figure is written as PNG and SVG
//! (atomically), and the SVG text is returned for inlining into the HTML report.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;
use rsmc_sim::output::write_atomic;
use rsmc_sim::Error;

/// Line styles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Style {
    /// Solid line.
    Solid,
    /// Dashed line (references).
    Dashed,
    /// Thin faint line (noisy measurements).
    Faint,
}

/// One curve.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
    /// Colour index into the palette.
    pub color: usize,
    /// Line style.
    pub style: Style,
}

impl Series {
    /// A series from parallel slices.
    pub fn new(label: &str, x: &[f64], y: &[f64], color: usize, style: Style) -> Self {
        Self {
            label: label.to_string(),
            points: x.iter().copied().zip(y.iter().copied()).collect(),
            color,
            style,
        }
    }

    /// Keeps the points with `lo <= x <= hi`.
    pub fn window(mut self, lo: f64, hi: f64) -> Self {
        self.points.retain(|p| p.0 >= lo && p.0 <= hi);
        self
    }
}

/// One panel of a figure.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Panel caption.
    pub title: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Curves.
    pub series: Vec<Series>,
}

/// Palette: blue, orange, green, red, purple, grey (reference).
const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(60, 60, 60),
];

/// The reference colour index.
pub const REF: usize = 5;

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        // The DejaVu Sans of the `dejavu` crate: no system font libraries needed.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

fn bounds(panel: &Panel) -> (f64, f64, f64, f64) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for s in &panel.series {
        for &(x, y) in &s.points {
            if x.is_finite() && y.is_finite() {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    if x0 > x1 {
        return (0.0, 1.0, -1.0, 1.0);
    }
    if x1 - x0 <= 0.0 {
        x1 = x0 + 1.0;
    }
    let span = y1 - y0;
    let pad = if span > 0.0 {
        0.06 * span
    } else {
        0.5 * y0.abs().max(1e-9)
    };
    (x0, x1, y0 - pad, y1 + pad)
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    panels: &[Panel],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let root = root
        .titled(title, ("sans-serif", 22))
        .map_err(|e| e.to_string())?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (area, panel) in areas.into_iter().zip(panels) {
        let (x0, x1, y0, y1) = bounds(panel);
        let mut chart = ChartBuilder::on(&area)
            .caption(&panel.title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(panel.y_label.as_str())
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 14))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| e.to_string())?;
        for s in &panel.series {
            let color = PALETTE[s.color % PALETTE.len()];
            let pts = s.points.iter().copied().filter(|p| p.1.is_finite());
            let legend_style = match s.style {
                Style::Solid => color.stroke_width(2),
                Style::Dashed => color.stroke_width(2),
                Style::Faint => color.mix(0.45).stroke_width(1),
            };
            let anno = match s.style {
                Style::Dashed => chart
                    .draw_series(DashedLineSeries::new(pts, 8, 5, color.stroke_width(2)))
                    .map_err(|e| e.to_string())?,
                _ => chart
                    .draw_series(LineSeries::new(pts, legend_style))
                    .map_err(|e| e.to_string())?,
            };
            anno.label(s.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], legend_style));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .label_font(("sans-serif", 13))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

/// Writes `stem.png` and `stem.svg`; returns the SVG text.
pub fn figure(stem: &Path, title: &str, x_label: &str, panels: &[Panel]) -> Result<String, Error> {
    register_font();
    let height = 260 * panels.len().max(1) as u32 + 50;
    let size = (960u32, height);
    let mut svg = String::new();
    draw(
        SVGBackend::with_string(&mut svg, size).into_drawing_area(),
        title,
        x_label,
        panels,
    )
    .map_err(|e| Error::io(stem, std::io::Error::other(e)))?;
    let svg_path = stem.with_extension("svg");
    write_atomic(&svg_path, svg.as_bytes())?;

    // PNG: drawn to a temporary file beside the target, then renamed into place.
    let png_path = stem.with_extension("png");
    let tmp = stem.with_extension(format!("png.tmp-{}.png", std::process::id()));
    let drawn = draw(
        BitMapBackend::new(&tmp, size).into_drawing_area(),
        title,
        x_label,
        panels,
    );
    if let Err(e) = drawn {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(&png_path, std::io::Error::other(e)));
    }
    std::fs::rename(&tmp, &png_path).map_err(|e| Error::io(&png_path, e))?;
    Ok(svg)
}
