//! Figures as a control engineer draws them: stacked panels sharing the time axis, labelled
//! axes with units, a legend, the reference dashed. Each figure is written as PNG and SVG
//! (atomically), and the SVG text is returned for inlining into the HTML report.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;
use rsmc_sim::io::envelope::Envelope;
use rsmc_sim::io::output::{finish_temporary, temporary_for, write_atomic};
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
    /// Not drawn, but part of the axis ranges (to leave room around a box plot).
    Invisible,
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

pub use rsmc_sim::io::envelope::DRAW_LIMIT;

/// Pixel columns a series is decimated to (the plot area of a 960-px figure is narrower).
pub const PIXEL_COLUMNS: usize = 960;

/// The points of a line to draw at `columns` pixel columns over [x0, x1]: in each column the
/// first, the lowest, the highest and the last point, in x order ([`rsmc_sim::io::envelope`]) —
/// so a chattering signal keeps its true envelope (an average would hide it) and a figure's
/// size does not grow with the number of samples. Series at most 4 points per column are
/// returned as they are.
pub fn decimate(points: &[(f64, f64)], x0: f64, x1: f64, columns: usize) -> Vec<(f64, f64)> {
    if points.len() <= 4 * columns || x1.partial_cmp(&x0) != Some(std::cmp::Ordering::Greater) {
        return points.to_vec();
    }
    let mut env = Envelope::<(f64, f64), 1>::fixed(x0, x1, columns);
    for p in points {
        env.push(*p);
    }
    env.samples()
}

/// A point that can be drawn: finite and within [`DRAW_LIMIT`].
pub fn drawable(p: &(f64, f64)) -> bool {
    rsmc_sim::io::envelope::drawable(p.0, p.1)
}

/// An axis range that covers `[lo, hi]` with a margin and is never empty, inverted or too
/// narrow for f64 to resolve (plotters would search forever for tick marks).
pub fn axis_range(lo: f64, hi: f64, pad_fraction: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) || lo > hi {
        return (-1.0, 1.0);
    }
    let magnitude = lo.abs().max(hi.abs());
    let mid = 0.5 * (lo + hi);
    if hi == lo {
        // a constant: half its magnitude either side (or ±1e-9 around zero)
        let half = 0.5 * magnitude.max(2e-9);
        return (mid - half, mid + half);
    }
    let span = (hi - lo).max(1e-9 * magnitude).max(1e-12);
    let half = 0.5 * span * (1.0 + 2.0 * pad_fraction);
    (mid - half, mid + half)
}

/// The axis ranges of a panel and the number of points left out as not drawable.
fn bounds(panel: &Panel) -> ((f64, f64), (f64, f64), usize) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    let mut hidden = 0;
    for s in &panel.series {
        for p in &s.points {
            if drawable(p) {
                x0 = x0.min(p.0);
                x1 = x1.max(p.0);
                y0 = y0.min(p.1);
                y1 = y1.max(p.1);
            } else if !p.1.is_nan() {
                hidden += 1;
            }
        }
    }
    if x0 > x1 {
        return ((0.0, 1.0), (-1.0, 1.0), hidden);
    }
    let (xa, xb) = if x1 > x0 { (x0, x1) } else { (x0, x0 + 1.0) };
    ((xa, xb), axis_range(y0, y1, 0.06), hidden)
}

/// Why a figure was not drawn.
#[derive(Debug)]
enum DrawError {
    /// Ctrl-C or SIGTERM, seen between panels or curves.
    Interrupted,
    /// The drawing backend's own error.
    Backend(String),
}

impl DrawError {
    fn of(e: impl std::fmt::Display) -> Self {
        DrawError::Backend(e.to_string())
    }
}

fn interrupted() -> Result<(), DrawError> {
    if crate::interrupt::stopped() {
        Err(DrawError::Interrupted)
    } else {
        Ok(())
    }
}

/// The abscissa of a figure: simulated time (its unit chosen from the span) or a named
/// quantity drawn as given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Axis<'a> {
    /// Time in seconds in the data; labelled in s, min or h by [`time_unit`].
    Time,
    /// Any other abscissa, with its label.
    Named(&'a str),
}

/// The unit a time axis spanning `span` seconds is labelled in, and seconds per unit: hours
/// from two hours up, minutes from ten minutes up, seconds below (a 10-hour soak reads
/// 0 … 10 h, not 5000.0 … 35000.0 s).
pub fn time_unit(span: f64) -> (&'static str, f64) {
    if span >= 7200.0 {
        ("h", 3600.0)
    } else if span >= 600.0 {
        ("min", 60.0)
    } else {
        ("s", 1.0)
    }
}

/// A tick label with no needless decimals: as many as the tick spacing of an axis spanning
/// `span` needs (about ten ticks), trailing zeros dropped (`5`, `2.5`, `0.25`, never `5.0`).
pub fn tick_label(v: f64, span: f64) -> String {
    let step = (span / 10.0).abs();
    if step > 0.0 && step.is_finite() && (span.abs() < 1e-3 || v.abs() >= 1e6) {
        // exponent form, rounded to a tenth of the tick spacing (no 2.4999999999e-7)
        let q = step / 10.0;
        let r = (v / q).round() * q;
        if r == 0.0 {
            return "0".into();
        }
        let digits = ((r.abs().max(q)).log10().floor() - q.log10().floor()).clamp(0.0, 15.0);
        let t = format!("{r:.*e}", digits as usize);
        return match t.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => t,
        };
    }
    let decimals = if step > 0.0 && step.is_finite() {
        (-step.log10().floor()).clamp(0.0, 12.0) as usize + 1
    } else {
        3
    };
    let mut t = format!("{v:.decimals$}");
    if t.contains('.') {
        t = t.trim_end_matches('0').trim_end_matches('.').to_string();
    }
    if t == "-0" {
        t = "0".into();
    }
    t
}

/// Draws the panels; `joins`: lines as joined paths (SVG, whose renderers bound the mitres)
/// or, for the raster, as separate segments.
fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    axis: Axis<'_>,
    panels: &[Panel],
    joins: bool,
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(DrawError::of)?;
    let root = root
        .titled(title, ("sans-serif", 22))
        .map_err(DrawError::of)?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (area, panel) in areas.into_iter().zip(panels) {
        interrupted()?;
        let ((x0, x1), (y0, y1), hidden) = bounds(panel);
        let (x_label, per) = match axis {
            Axis::Time => {
                let (unit, per) = time_unit(x1 - x0);
                (format!("t ({unit})"), per)
            }
            Axis::Named(l) => (l.to_string(), 1.0),
        };
        let x_span = (x1 - x0) / per;
        let caption = if hidden > 0 {
            format!(
                "{} ({hidden} values beyond ±{DRAW_LIMIT:e} not drawn)",
                panel.title
            )
        } else {
            panel.title.clone()
        };
        let mut chart = ChartBuilder::on(&area)
            .caption(&caption, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(70)
            .build_cartesian_2d(x0 / per..x1 / per, y0..y1)
            .map_err(DrawError::of)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .x_label_formatter(&|v| tick_label(*v, x_span))
            .y_label_formatter(&|v| tick_label(*v, y1 - y0))
            .y_desc(panel.y_label.as_str())
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 14))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(DrawError::of)?;
        for s in panel.series.iter().filter(|s| s.style != Style::Invisible) {
            interrupted()?;
            let color = PALETTE[s.color % PALETTE.len()];
            let kept: Vec<(f64, f64)> = s.points.iter().copied().filter(drawable).collect();
            let pts = decimate(&kept, x0, x1, PIXEL_COLUMNS)
                .into_iter()
                .map(move |(x, y)| (x / per, y));
            let legend_style = match s.style {
                Style::Solid => color.stroke_width(2),
                Style::Dashed => color.stroke_width(2),
                Style::Faint | Style::Invisible => color.mix(0.45).stroke_width(1),
            };
            let anno = match s.style {
                Style::Dashed => chart
                    .draw_series(DashedLineSeries::new(pts, 8, 5, color.stroke_width(2)))
                    .map_err(DrawError::of)?,
                // plotters' raster backend joins wide segments with unbounded mitres, so the
                // sharp turns of a chattering signal shoot spikes out of the chart
                // (plotters-rs/plotters#549, #347): draw the raster's lines as separate
                // segments, which have no joins
                _ if !joins => {
                    let pts: Vec<(f64, f64)> = pts.collect();
                    chart
                        .draw_series(
                            pts.windows(2)
                                .map(|w| PathElement::new(vec![w[0], w[1]], legend_style)),
                        )
                        .map_err(DrawError::of)?
                }
                _ => chart
                    .draw_series(LineSeries::new(pts, legend_style))
                    .map_err(DrawError::of)?,
            };
            // a series without a label (a second whisker, say) has no legend entry
            if !s.label.is_empty() {
                anno.label(s.label.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], legend_style)
                });
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .label_font(("sans-serif", 13))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(DrawError::of)?;
    }
    root.present().map_err(DrawError::of)?;
    Ok(())
}

/// The drawing backends fail on the file they write (the PNG is rendered straight into its
/// temporary), so their errors are the file's I/O errors.
fn draw_error(stem: &Path, e: DrawError) -> Error {
    match e {
        DrawError::Interrupted => Error::Interrupted,
        DrawError::Backend(e) => Error::io(stem, std::io::Error::other(e)),
    }
}

/// Draws one picture twice — SVG in memory, PNG to a registered temporary — and writes
/// `stem.svg` and `stem.png` atomically; returns the SVG text.
fn write_svg_and_png(
    stem: &Path,
    size: (u32, u32),
    svg_draw: impl FnOnce(DrawingArea<SVGBackend<'_>, plotters::coord::Shift>) -> Result<(), DrawError>,
    png_draw: impl FnOnce(
        DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    ) -> Result<(), DrawError>,
) -> Result<String, Error> {
    register_font();
    let mut svg = String::new();
    svg_draw(SVGBackend::with_string(&mut svg, size).into_drawing_area())
        .map_err(|e| draw_error(stem, e))?;
    write_atomic(&stem.with_extension("svg"), svg.as_bytes())?;
    let png_path = stem.with_extension("png");
    let tmp = temporary_for(&png_path);
    let drawn = png_draw(BitMapBackend::new(&tmp, size).into_drawing_area())
        .map_err(|e| draw_error(&png_path, e))
        .and_then(|_| std::fs::rename(&tmp, &png_path).map_err(|e| Error::io(&png_path, e)));
    if drawn.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    finish_temporary(&tmp);
    drawn.map(|_| svg)
}

/// Writes `stem.png` and `stem.svg`; returns the SVG text.
pub fn figure(stem: &Path, title: &str, x: Axis<'_>, panels: &[Panel]) -> Result<String, Error> {
    let height = 260 * panels.len().max(1) as u32 + 50;
    write_svg_and_png(
        stem,
        (960, height),
        |area| draw(area, title, x, panels, true),
        |area| draw(area, title, x, panels, false),
    )
}

/// A heat-map: `z[i][j]` at column `xs[j]`, row `ys[i]` (labels as written), coloured on a
/// blue–yellow ramp between its finite minimum and maximum (log10 of the values when `log` and
/// all are positive), each cell labelled with its value when the grid is small; NaN cells grey.
pub struct Heatmap<'a> {
    /// Title of the figure.
    pub title: &'a str,
    /// Column labels and their axis label.
    pub xs: &'a [String],
    /// x-axis label.
    pub x_label: &'a str,
    /// Row labels.
    pub ys: &'a [String],
    /// y-axis label.
    pub y_label: &'a str,
    /// The values, a row per y.
    pub z: &'a [Vec<f64>],
    /// Colour by log10.
    pub log: bool,
}

fn ramp(t: f64) -> RGBColor {
    // viridis-like: dark blue → teal → yellow, by three linear pieces
    let stops = [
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
    let x = t * (stops.len() - 1) as f64;
    let i = (x.floor() as usize).min(stops.len() - 2);
    let f = x - i as f64;
    let (a, b) = (stops[i], stops[i + 1]);
    let c = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    RGBColor(c(a.0, b.0), c(a.1, b.1), c(a.2, b.2))
}

fn draw_heatmap<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    h: &Heatmap<'_>,
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(DrawError::of)?;
    let root = root
        .titled(h.title, ("sans-serif", 20))
        .map_err(DrawError::of)?;
    let (nx, ny) = (h.xs.len().max(1), h.ys.len().max(1));
    let log = h.log && h.z.iter().flatten().all(|v| !v.is_finite() || *v > 0.0);
    let tf = |v: f64| if log { v.log10() } else { v };
    let finite: Vec<f64> =
        h.z.iter()
            .flatten()
            .map(|&v| tf(v))
            .filter(|v| v.is_finite() && v.abs() <= DRAW_LIMIT)
            .collect();
    let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (main, legend) = root.split_horizontally(root.dim_in_pixel().0.saturating_sub(110));
    let xs = h.xs.to_vec();
    let ys = h.ys.to_vec();
    let mut chart = ChartBuilder::on(&main)
        .margin(8)
        .x_label_area_size(44)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..nx as f64, 0.0..ny as f64)
        .map_err(DrawError::of)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(h.x_label)
        .y_desc(h.y_label)
        .x_labels(nx.min(10))
        .y_labels(ny.min(12))
        .x_label_formatter(&|v| xs.get(v.floor() as usize).cloned().unwrap_or_default())
        .y_label_formatter(&|v| ys.get(v.floor() as usize).cloned().unwrap_or_default())
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 14))
        .draw()
        .map_err(DrawError::of)?;
    let small = nx * ny <= 144;
    for (i, row) in h.z.iter().enumerate() {
        interrupted()?;
        for (j, &v) in row.iter().enumerate() {
            let t = tf(v);
            let color = if t.is_finite() && t.abs() <= DRAW_LIMIT {
                ramp(if hi > lo { (t - lo) / (hi - lo) } else { 0.5 })
            } else {
                RGBColor(200, 200, 200)
            };
            let (x0, y0) = (j as f64, i as f64);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x0, y0), (x0 + 1.0, y0 + 1.0)],
                    color.filled(),
                )))
                .map_err(DrawError::of)?;
            if small {
                let text = if v.is_finite() {
                    crate::plot::short(v)
                } else {
                    "—".into()
                };
                let dark = t.is_finite() && hi > lo && (t - lo) / (hi - lo) < 0.55;
                let style =
                    ("sans-serif", 11)
                        .into_font()
                        .color(if dark { &WHITE } else { &BLACK });
                chart
                    .draw_series(std::iter::once(Text::new(
                        text,
                        (x0 + 0.12, y0 + 0.62),
                        style,
                    )))
                    .map_err(DrawError::of)?;
            }
        }
    }
    // the colour bar
    if lo.is_finite() && hi.is_finite() {
        let (bx, by) = (
            if hi > lo { lo } else { lo - 0.5 },
            if hi > lo { hi } else { hi + 0.5 },
        );
        let mut bar = ChartBuilder::on(&legend)
            .margin_top(20)
            .margin_bottom(50)
            .margin_right(8)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..1.0, bx..by)
            .map_err(DrawError::of)?;
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(if log { "log10" } else { "" })
            .label_style(("sans-serif", 11))
            .draw()
            .map_err(DrawError::of)?;
        let steps = 64;
        for k in 0..steps {
            let a = bx + (by - bx) * k as f64 / steps as f64;
            let b = bx + (by - bx) * (k + 1) as f64 / steps as f64;
            bar.draw_series(std::iter::once(Rectangle::new(
                [(0.0, a), (1.0, b)],
                ramp((k as f64 + 0.5) / steps as f64).filled(),
            )))
            .map_err(DrawError::of)?;
        }
    }
    root.present().map_err(DrawError::of)?;
    Ok(())
}

/// Four significant digits, short.
pub fn short(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.2e}")
    } else {
        format!("{}", (v * 1e4).round() / 1e4)
            .chars()
            .take(7)
            .collect()
    }
}

/// Writes `stem.png` and `stem.svg` of a heat-map; returns the SVG text.
pub fn heatmap(stem: &Path, h: &Heatmap<'_>) -> Result<String, Error> {
    write_svg_and_png(
        stem,
        (900, 620),
        |area| draw_heatmap(area, h),
        |area| draw_heatmap(area, h),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_time_unit_follows_the_span() {
        assert_eq!(time_unit(10.0), ("s", 1.0));
        assert_eq!(time_unit(599.0), ("s", 1.0));
        assert_eq!(time_unit(1000.0), ("min", 60.0));
        assert_eq!(time_unit(36_000.0), ("h", 3600.0));
        assert_eq!(time_unit(86_400.0), ("h", 3600.0));
    }

    #[test]
    fn tick_labels_carry_no_needless_decimals() {
        // plotters' ticks over 0..10 s, 0..10 h (as hours) and 0..0.5 s
        let cases: &[(f64, f64, &str)] = &[
            (5.0, 10.0, "5"),
            (0.0, 10.0, "0"),
            (2.5, 10.0, "2.5"),
            (10.0, 10.0, "10"),
            (0.30000000000000004, 0.5, "0.3"),
            (0.05, 0.5, "0.05"),
            (-0.0, 1.0, "0"),
            (35000.0, 36000.0, "35000"),
            (7.5, 24.0, "7.5"),
            (2.5e-7, 1e-6, "2.5e-7"),
            (2.4999999999e-7, 1e-6, "2.5e-7"),
            (0.0, 1e-6, "0"),
            (3e7, 1e8, "3e7"),
        ];
        for &(v, span, want) in cases {
            assert_eq!(tick_label(v, span), want, "v = {v}, span = {span}");
        }
    }

    #[test]
    fn a_long_run_is_labelled_in_hours() {
        let x: Vec<f64> = (0..=100).map(|i| i as f64 * 360.0).collect();
        let y: Vec<f64> = x.iter().map(|t| t.sin()).collect();
        let panels = [Panel {
            title: "u".into(),
            y_label: "N·m".into(),
            series: vec![Series::new("u", &x, &y, 0, Style::Solid)],
        }];
        register_font();
        let mut svg = String::new();
        draw(
            SVGBackend::with_string(&mut svg, (960, 310)).into_drawing_area(),
            "soak",
            Axis::Time,
            &panels,
            true,
        )
        .unwrap();
        assert!(svg.contains("t (h)"), "the axis is in hours");
        assert!(!svg.contains("t (s)"));
        let texts: Vec<&str> = svg
            .split("<text")
            .skip(1)
            .filter_map(|t| Some(t.split_once('>')?.1.split("</text>").next()?.trim()))
            .collect();
        for tick in ["0", "5", "10", "-1", "1", "0.4", "-0.6"] {
            assert!(texts.contains(&tick), "a tick {tick} in {texts:?}");
        }
        assert!(
            !texts
                .iter()
                .any(|t| t.ends_with(".0") || *t == "-0" || t.contains("000")),
            "no needless decimals, no seconds: {texts:?}"
        );
    }

    /// u chattering between ±1 every sample, with one spike: the decimated line keeps the
    /// envelope and the spike, and the figure's size does not grow with the samples.
    fn chattering(n: usize) -> Vec<(f64, f64)> {
        (0..n)
            .map(|i| {
                let t = 10.0 * i as f64 / (n - 1) as f64;
                let u = if i == n / 3 {
                    7.5
                } else if i % 2 == 0 {
                    1.0
                } else {
                    -1.0
                };
                (t, u)
            })
            .collect()
    }

    #[test]
    fn decimation_keeps_the_envelope_and_bounds_the_points() {
        for n in [10_000, 1_000_000] {
            let p = chattering(n);
            let d = decimate(&p, 0.0, 10.0, PIXEL_COLUMNS);
            assert!(d.len() <= 4 * PIXEL_COLUMNS, "{n}: {}", d.len());
            let max = d.iter().map(|q| q.1).fold(f64::MIN, f64::max);
            let min = d.iter().map(|q| q.1).fold(f64::MAX, f64::min);
            assert_eq!((min, max), (-1.0, 7.5), "{n}");
            // every column keeps both rails: the band is drawn solid, as the trace is
            let cols_with_both = (0..PIXEL_COLUMNS)
                .filter(|&c| {
                    let in_c: Vec<f64> = d
                        .iter()
                        .filter(|q| {
                            ((q.0 / 10.0 * PIXEL_COLUMNS as f64) as usize).min(PIXEL_COLUMNS - 1)
                                == c
                        })
                        .map(|q| q.1)
                        .collect();
                    in_c.contains(&1.0) && in_c.contains(&-1.0)
                })
                .count();
            assert!(cols_with_both >= PIXEL_COLUMNS - 1, "{n}: {cols_with_both}");
            // x stays in order
            assert!(d.windows(2).all(|w| w[0].0 <= w[1].0));
        }
        // short series are drawn as they are
        let p = chattering(100);
        assert_eq!(decimate(&p, 0.0, 10.0, PIXEL_COLUMNS), p);
    }

    #[test]
    fn a_figure_does_not_grow_with_the_samples() {
        let dir = std::env::temp_dir().join(format!("rsmc-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut sizes = Vec::new();
        for n in [20_000, 2_000_000] {
            let p = chattering(n);
            let (x, y): (Vec<f64>, Vec<f64>) = p.into_iter().unzip();
            let svg = figure(
                &dir.join(format!("u{n}")),
                "u",
                Axis::Time,
                &[Panel {
                    title: "u".into(),
                    y_label: "N·m".into(),
                    series: vec![Series::new("u", &x, &y, 0, Style::Solid)],
                }],
            )
            .unwrap();
            sizes.push(svg.len());
        }
        let _ = std::fs::remove_dir_all(&dir);
        assert!(sizes[1] < 1_000_000, "{sizes:?}");
        assert!(
            (sizes[1] as f64) < 1.1 * sizes[0] as f64,
            "100x the samples, {sizes:?} bytes"
        );
    }

    /// The raster's lines stay inside their chart however sharply the signal turns (the mitres
    /// of plotters' joined wide lines shot chattering spikes across the title and the next
    /// panel): every pixel of the series' colour lies within the rows its SVG polyline spans.
    #[test]
    fn raster_lines_of_a_chattering_signal_stay_in_their_chart() {
        let n = 20_000;
        let (x, y): (Vec<f64>, Vec<f64>) = (0..n)
            .map(|k| {
                let rail = if k % 2 == 0 { 35.0 } else { -33.0 };
                (k as f64 * 1e-2, rail + (k % 7) as f64 * 0.3)
            })
            .unzip();
        let panels = [Panel {
            title: "u".into(),
            y_label: "N·m".into(),
            series: vec![Series::new("u", &x, &y, 0, Style::Solid)],
        }];
        let (w, h) = (960usize, 310usize);
        register_font();
        let mut svg = String::new();
        draw(
            SVGBackend::with_string(&mut svg, (w as u32, h as u32)).into_drawing_area(),
            "chatter",
            Axis::Time,
            &panels,
            true,
        )
        .unwrap();
        // the polyline with the most points is the series
        let line = svg
            .split("<polyline")
            .skip(1)
            .max_by_key(|p| p.len())
            .unwrap();
        let pts = line
            .split("points=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        let ys: Vec<f64> = pts
            .split_whitespace()
            .map(|p| p.split(',').nth(1).unwrap().parse().unwrap())
            .collect();
        let (top, bottom) = ys
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        let mut buf = vec![0u8; w * h * 3];
        draw(
            BitMapBackend::with_buffer(&mut buf, (w as u32, h as u32)).into_drawing_area(),
            "chatter",
            Axis::Time,
            &panels,
            false,
        )
        .unwrap();
        let c = PALETTE[0];
        let outside: Vec<(usize, usize)> = (0..h)
            .flat_map(|r| (0..700).map(move |col| (r, col))) // left of the legend
            .filter(|&(r, col)| {
                let i = (r * w + col) * 3;
                buf[i..i + 3] == [c.0, c.1, c.2]
                    && ((r as f64) < top - 2.0 || (r as f64) > bottom + 2.0)
            })
            .collect();
        assert!(
            outside.is_empty(),
            "{} pixels of the line outside rows {top}..{bottom}, e.g. {:?}",
            outside.len(),
            &outside[..outside.len().min(5)]
        );
    }

    #[test]
    fn axis_ranges_are_never_empty_or_unresolvable() {
        for (lo, hi) in [
            (0.0, 0.0),
            (0.1, 0.1 + 1e-17),
            (1e12, 1e12),
            (-1e12, 1e12),
            (f64::NAN, 1.0),
            (3.0, -3.0),
        ] {
            let (a, b) = axis_range(lo, hi, 0.06);
            assert!(
                a.is_finite() && b.is_finite() && b > a,
                "{lo}..{hi} -> {a}..{b}"
            );
            assert!(
                (b - a) >= 1e-9 * a.abs().max(b.abs()),
                "{lo}..{hi} resolvable"
            );
        }
    }
}
