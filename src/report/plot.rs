//! SVG charts for the report, drawn with `plotters`' SVG backend only (no system fonts: text
//! is written as `<text>` elements with a nominal metric). Log axes are drawn by plotting
//! `log₁₀` of the data on linear axes with `10^k` tick labels, so one code path serves all four
//! axis combinations.

use plotters::prelude::*;

use crate::{Error, Result};

/// One line of a chart, with optional symmetric error bars (e.g. standard errors).
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// `(x, y)` points in data units; non-finite points (and non-positive ones on a log axis)
    /// are left out.
    pub points: Vec<(f64, f64)>,
    /// Half-widths of the error bars, one per point.
    pub errors: Option<Vec<f64>>,
}

impl Series {
    /// A series without error bars.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: label.into(),
            points,
            errors: None,
        }
    }
    /// Adds error bars.
    pub fn with_errors(mut self, errors: Vec<f64>) -> Self {
        self.errors = Some(errors);
        self
    }
}

/// Titles and scales of a line chart.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Axes {
    /// Caption above the plot.
    pub title: String,
    /// Horizontal axis description.
    pub x_label: String,
    /// Vertical axis description.
    pub y_label: String,
    /// Logarithmic horizontal axis.
    pub log_x: bool,
    /// Logarithmic vertical axis.
    pub log_y: bool,
    /// Legend in the upper right corner (default: lower right).
    pub legend_top: bool,
}

/// A point in plot coordinates.
type Point = (f64, f64);
/// An error bar in plot coordinates: `(x, low, high)`.
type Bar = (f64, f64, f64);

fn plot_error<E: std::fmt::Display>(e: E) -> Error {
    Error::Format(format!("cannot draw a chart: {e}"))
}

/// A tick label: on a log axis the data value `10^v` to two significant figures.
fn tick(v: f64, log: bool) -> String {
    let x = if log { 10f64.powf(v) } else { v };
    if x == 0.0 || !x.is_finite() {
        return "0".into();
    }
    if x.abs() >= 1e4 || x.abs() < 1e-2 {
        return format!("{x:.1e}");
    }
    if log {
        // Two significant figures.
        let mag = 10f64.powf(x.abs().log10().floor() - 1.0);
        let r = (x / mag).round() * mag;
        return format!("{}", (r * 1e6).round() / 1e6);
    }
    format!("{}", (x * 1000.0).round() / 1000.0)
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 };
    (lo - pad, hi + pad)
}

/// The colour of series `i`.
fn colour(i: usize) -> RGBColor {
    const C: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(255, 127, 14),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(23, 190, 207),
    ];
    C[i % C.len()]
}

/// Draws a line chart (markers, lines, error bars, legend) and returns the SVG text.
///
/// ```
/// use apprentice::report::plot::{line_chart, Axes, Series};
/// let axes = Axes { title: "y = x²".into(), log_x: true, log_y: true, ..Default::default() };
/// let s = Series::new("x²", (1..5).map(|x| (x as f64, (x * x) as f64)).collect());
/// let svg = line_chart(&axes, &[s])?;
/// assert!(svg.starts_with("<svg") && svg.contains("x²"));
/// # Ok::<(), apprentice::Error>(())
/// ```
pub fn line_chart(axes: &Axes, series: &[Series]) -> Result<String> {
    let tx = |v: f64| if axes.log_x { v.log10() } else { v };
    let ty = |v: f64| if axes.log_y { v.log10() } else { v };
    let ok = |x: f64, y: f64| {
        x.is_finite() && y.is_finite() && (!axes.log_x || x > 0.0) && (!axes.log_y || y > 0.0)
    };
    // Transformed points and error bars (bars clipped at the smallest positive y on a log axis).
    let mut lines: Vec<(Vec<Point>, Vec<Bar>)> = Vec::new();
    for s in series {
        let mut pts = Vec::new();
        let mut bars = Vec::new();
        for (i, &(x, y)) in s.points.iter().enumerate() {
            if !ok(x, y) {
                continue;
            }
            pts.push((tx(x), ty(y)));
            if let Some(e) = s
                .errors
                .as_ref()
                .and_then(|e| e.get(i))
                .filter(|e| e.is_finite())
            {
                let lo = if axes.log_y {
                    (y - e).max(y * 1e-3)
                } else {
                    y - e
                };
                bars.push((tx(x), ty(lo), ty(y + e)));
            }
        }
        lines.push((pts, bars));
    }
    let (x0, x1) = range(lines.iter().flat_map(|l| l.0.iter().map(|p| p.0)));
    let (y0, y1) = range(lines.iter().flat_map(|l| {
        l.0.iter()
            .map(|p| p.1)
            .chain(l.1.iter().flat_map(|b| [b.1, b.2]))
    }));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (720, 440)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&axes.title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(plot_error)?;
        let (lx, ly) = (axes.log_x, axes.log_y);
        chart
            .configure_mesh()
            .x_desc(axes.x_label.as_str())
            .y_desc(axes.y_label.as_str())
            .x_label_formatter(&|v| tick(*v, lx))
            .y_label_formatter(&|v| tick(*v, ly))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(plot_error)?;
        for (i, (s, (pts, bars))) in series.iter().zip(&lines).enumerate() {
            let c = colour(i);
            chart
                .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                .map_err(plot_error)?
                .label(s.label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))
                .map_err(plot_error)?;
            chart
                .draw_series(
                    bars.iter()
                        .map(|&(x, lo, hi)| PathElement::new(vec![(x, lo), (x, hi)], c)),
                )
                .map_err(plot_error)?;
        }
        chart
            .configure_series_labels()
            .position(if axes.legend_top {
                SeriesLabelPosition::UpperRight
            } else {
                SeriesLabelPosition::LowerRight
            })
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(plot_error)?;
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}

/// One panel of a heat map: a `side × side` grid of values, state index `x + side·y`.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatPanel {
    /// Panel caption.
    pub label: String,
    /// Grid side.
    pub side: usize,
    /// One value per cell (`side²` entries).
    pub values: Vec<f64>,
}

/// White → red from the minimum to the maximum for non-negative panels; blue (negative) ←
/// white (0) → red (positive) otherwise, so that red is "high reward" in every panel.
fn heat_colour(v: f64, lo: f64, hi: f64) -> RGBColor {
    let mix = |t: f64, c: (f64, f64, f64)| {
        let t = t.clamp(0.0, 1.0);
        RGBColor(
            (255.0 + t * (c.0 - 255.0)) as u8,
            (255.0 + t * (c.1 - 255.0)) as u8,
            (255.0 + t * (c.2 - 255.0)) as u8,
        )
    };
    if !v.is_finite() {
        return RGBColor(200, 200, 200);
    }
    if lo >= 0.0 {
        // Min–max scaled, so that a nearly constant panel still shows its structure.
        mix(
            if hi > lo { (v - lo) / (hi - lo) } else { 0.0 },
            (165.0, 15.0, 21.0),
        )
    } else {
        let m = lo.abs().max(hi.abs());
        if v >= 0.0 {
            mix(v / m, (165.0, 15.0, 21.0))
        } else {
            mix(-v / m, (8.0, 48.0, 107.0))
        }
    }
}

/// Draws heat maps side by side, each scaled to its own range (the caption states the range),
/// and returns the SVG text.
pub fn heat_maps(title: &str, panels: &[HeatPanel]) -> Result<String> {
    for p in panels {
        if p.values.len() != p.side * p.side {
            return Err(Error::Shape {
                what: "heat-map values",
                expected: p.side * p.side,
                found: p.values.len(),
            });
        }
    }
    let k = panels.len().max(1);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (300 * k as u32, 340)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let root = root.titled(title, ("sans-serif", 18)).map_err(plot_error)?;
        for (area, p) in root.split_evenly((1, k)).iter().zip(panels) {
            let (lo, hi) = p
                .values
                .iter()
                .filter(|v| v.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            let n = p.side as i32;
            let caption = format!("{} [{}, {}]", p.label, tick(lo, false), tick(hi, false));
            let mut chart = ChartBuilder::on(area)
                .caption(caption, ("sans-serif", 13))
                .margin(8)
                .build_cartesian_2d(0..n, 0..n)
                .map_err(plot_error)?;
            chart
                .draw_series((0..p.side * p.side).map(|i| {
                    let (x, y) = ((i % p.side) as i32, (i / p.side) as i32);
                    // Row y = 0 at the top, as the grid is printed.
                    Rectangle::new(
                        [(x, n - 1 - y), (x + 1, n - y)],
                        heat_colour(p.values[i], lo, hi).filled(),
                    )
                }))
                .map_err(plot_error)?;
        }
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}
