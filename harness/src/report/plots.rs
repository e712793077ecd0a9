//! SVG plots (plotters' SVG backend): time series of both protocols overlaid, and the bar chart
//! of relative fuel per map and traffic level.

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::series::Points;

/// Plot geometry and palette.
#[derive(Debug, Clone)]
pub struct PlotParams {
    /// Size of a time-series plot [px].
    pub line_size_px: (u32, u32),
    /// Size of the bar chart [px].
    pub bar_size_px: (u32, u32),
    /// Font size of titles [px].
    pub title_px: u32,
    /// Font size of axis labels and legends [px].
    pub label_px: u32,
    /// Space added above the data for the legend, as a fraction of the data's range.
    pub legend_headroom_frac: f64,
}

impl Default for PlotParams {
    fn default() -> Self {
        Self {
            line_size_px: (560, 330),
            bar_size_px: (760, 360),
            title_px: 17,
            label_px: 13,
            legend_headroom_frac: 0.3,
        }
    }
}

/// Colour of MultiCruise's curves.
pub const MULTICRUISE_COLOR: RGBColor = RGBColor(31, 103, 179);
/// Colour of the baseline's curves.
pub const BASELINE_COLOR: RGBColor = RGBColor(214, 104, 18);
/// Colours of the traffic levels' bars, in order.
pub const TRAFFIC_COLORS: [RGBColor; 3] = [
    RGBColor(77, 148, 212),
    RGBColor(160, 60, 40),
    RGBColor(110, 110, 110),
];

/// One curve of a line plot.
#[derive(Debug, Clone)]
pub struct Curve<'a> {
    pub label: String,
    pub color: RGBColor,
    /// Dashed (for the second curve, so overlaid curves stay distinguishable in grey print).
    pub dashed: bool,
    pub points: &'a Points,
}

fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("plot: {e:?}")
}

/// Decimals of axis tick labels for an axis spanning `span`.
fn tick_decimals(span: f64) -> usize {
    match span.abs() {
        s if s >= 20.0 => 0,
        s if s >= 2.0 => 1,
        _ => 2,
    }
}

fn range(values: impl Iterator<Item = f64>, pad_frac: f64, min_span: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < min_span {
        let mid = 0.5 * (hi + lo);
        lo = mid - 0.5 * min_span;
        hi = mid + 0.5 * min_span;
    }
    let pad = (hi - lo) * pad_frac;
    (lo - pad, hi + pad)
}

/// A line plot of `curves` against time: title, axis labels with units, legend.
pub fn line_plot(
    title: &str,
    y_label: &str,
    curves: &[Curve],
    y_min_span: f64,
    p: &PlotParams,
) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, p.line_size_px).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let axes = Axes {
            title,
            x_label: "time [s]",
            y_label,
            y_min_span,
            markers: false,
        };
        draw_lines(&root, &axes, curves, p)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// What a line plot's axes show.
struct Axes<'a> {
    title: &'a str,
    /// Axis labels with their units.
    x_label: &'a str,
    y_label: &'a str,
    /// Smallest y span drawn, in the y unit.
    y_min_span: f64,
    /// A dot at every point and a grey line at y = 0 (for curves of a few points).
    markers: bool,
}

/// A line plot of `curves` of a few points each against `x_label` (x from 0): a dot at every
/// point, a grey line at y = 0; title, axis labels with units, legend.
pub fn points_plot(
    title: &str,
    x_label: &str,
    y_label: &str,
    curves: &[Curve],
    y_min_span: f64,
    p: &PlotParams,
) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, p.line_size_px).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let axes = Axes {
            title,
            x_label,
            y_label,
            y_min_span,
            markers: true,
        };
        draw_lines(&root, &axes, curves, p)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

fn draw_lines(
    root: &DrawingArea<SVGBackend, Shift>,
    axes: &Axes,
    curves: &[Curve],
    p: &PlotParams,
) -> Result<(), String> {
    let Axes {
        title,
        x_label,
        y_label,
        y_min_span,
        markers,
    } = *axes;
    let all = || curves.iter().flat_map(|c| c.points.iter());
    let (_, x_hi) = range(all().map(|q| q.0), 0.0, 1.0);
    let (y_lo, y_hi) = range(all().map(|q| q.1), 0.05, y_min_span);
    // Headroom above the data for the legend, so that it never hides a curve.
    let y_hi = y_hi + p.legend_headroom_frac * (y_hi - y_lo);
    let x_hi = x_hi.max(1.0);
    // Room for the dots at the last x.
    let x_hi = if markers { x_hi * 1.06 } else { x_hi };
    let (x_prec, y_prec) = (tick_decimals(x_hi), tick_decimals(y_hi - y_lo));
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", p.title_px))
        .margin(8)
        .x_label_area_size(40)
        .y_label_area_size(62)
        .build_cartesian_2d(0.0..x_hi, y_lo..y_hi)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_label_formatter(&|x| format!("{x:.x_prec$}"))
        .y_label_formatter(&|y| format!("{y:.y_prec$}"))
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", p.label_px))
        .axis_desc_style(("sans-serif", p.label_px))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(err)?;
    if markers && y_lo < 0.0 && y_hi > 0.0 {
        let grey = ShapeStyle::from(&RGBColor(120, 120, 120)).stroke_width(1);
        chart
            .draw_series(LineSeries::new([(0.0, 0.0), (x_hi, 0.0)], grey))
            .map_err(err)?;
    }
    for c in curves {
        let style = ShapeStyle::from(&c.color).stroke_width(2);
        let pts = c.points.iter().copied();
        if markers {
            chart
                .draw_series(c.points.iter().map(|q| Circle::new(*q, 4, style.filled())))
                .map_err(err)?;
        }
        if c.dashed {
            chart
                .draw_series(DashedLineSeries::new(pts, 7, 4, style))
                .map_err(err)?
                .label(c.label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        } else {
            chart
                .draw_series(LineSeries::new(pts, style))
                .map_err(err)?
                .label(c.label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font(("sans-serif", p.label_px))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .draw()
        .map_err(err)?;
    Ok(())
}

/// One bar: value with an optional ± spread.
#[derive(Debug, Clone, Copy)]
pub struct Bar {
    pub value: f64,
    pub spread: Option<f64>,
}

/// Data of the grouped bar chart: one group per category (map), one bar per series (traffic).
#[derive(Debug, Clone)]
pub struct BarChart {
    pub title: String,
    pub y_label: String,
    pub categories: Vec<String>,
    /// Series name and one optional bar per category.
    pub series: Vec<(String, Vec<Option<Bar>>)>,
    /// Reference markers (e.g. the paper's figures): label and one optional value per category
    /// and series.
    pub markers: Option<(String, Vec<Vec<Option<f64>>>)>,
}

/// The grouped bar chart as SVG.
pub fn bar_chart(c: &BarChart, p: &PlotParams) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, p.bar_size_px).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        draw_bars(&root, c, p)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

fn draw_bars(
    root: &DrawingArea<SVGBackend, Shift>,
    c: &BarChart,
    p: &PlotParams,
) -> Result<(), String> {
    let n_cat = c.categories.len().max(1);
    let (y_lo, y_hi) = bar_y_range(c, p);
    let y_prec = tick_decimals(y_hi - y_lo);
    let mut chart = ChartBuilder::on(root)
        .caption(&c.title, ("sans-serif", p.title_px))
        .margin(8)
        .x_label_area_size(34)
        .y_label_area_size(62)
        .build_cartesian_2d(0.0..n_cat as f64, y_lo..y_hi)
        .map_err(err)?;
    let cats = c.categories.clone();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .y_label_formatter(&|y| format!("{y:.y_prec$}"))
        .y_desc(c.y_label.as_str())
        .label_style(("sans-serif", p.label_px))
        .axis_desc_style(("sans-serif", p.label_px))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(err)?;
    // Category names under each group.
    let label_style = TextStyle::from(("sans-serif", p.label_px).into_font())
        .pos(Pos::new(HPos::Center, VPos::Top));
    chart
        .draw_series(
            cats.iter().enumerate().map(|(i, name)| {
                Text::new(name.clone(), (i as f64 + 0.5, y_lo), label_style.clone())
            }),
        )
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(0.0, 0.0), (n_cat as f64, 0.0)],
            BLACK,
        )))
        .map_err(err)?;
    let bar_w = GROUP_WIDTH / c.series.len().max(1) as f64;
    draw_bar_series(&mut chart, c, bar_w)?;
    if let Some((label, values)) = &c.markers {
        draw_markers(&mut chart, label, values, bar_w)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", p.label_px))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .draw()
        .map_err(err)?;
    Ok(())
}

/// The y range of the bar chart: zero, every bar ± its spread and every marker, padded, with
/// headroom for the legend.
fn bar_y_range(c: &BarChart, p: &PlotParams) -> (f64, f64) {
    let mut ys: Vec<f64> = vec![0.0];
    for (_, bars) in &c.series {
        for b in bars.iter().flatten() {
            let s = b.spread.unwrap_or(0.0);
            ys.extend([b.value - s, b.value + s]);
        }
    }
    if let Some((_, m)) = &c.markers {
        ys.extend(m.iter().flatten().flatten().copied());
    }
    let (y_lo, y_hi) = range(ys.into_iter(), 0.08, 2.0);
    let y_hi = y_hi + p.legend_headroom_frac * (y_hi - y_lo);
    (y_lo, y_hi)
}

type BarCoords = Cartesian2d<RangedCoordf64, RangedCoordf64>;

/// Share of a category's width taken by its group of bars.
const GROUP_WIDTH: f64 = 0.8;
/// Gap before a category's group of bars, as a share of the category's width.
const GROUP_OFFSET: f64 = 0.1;

/// Left edge of bar `j` of category `i`, bars `bar_w` wide.
fn bar_x0(i: usize, j: usize, bar_w: f64) -> f64 {
    i as f64 + GROUP_OFFSET + j as f64 * bar_w
}

/// The bars of every series with their ± spread whiskers, and the series' legend entries.
fn draw_bar_series(
    chart: &mut ChartContext<SVGBackend, BarCoords>,
    c: &BarChart,
    bar_w: f64,
) -> Result<(), String> {
    let x0 = |i: usize, j: usize| bar_x0(i, j, bar_w);
    for (j, (name, bars)) in c.series.iter().enumerate() {
        let color = TRAFFIC_COLORS[j % TRAFFIC_COLORS.len()];
        let rects = bars.iter().enumerate().filter_map(|(i, b)| {
            b.map(|b| {
                Rectangle::new(
                    [(x0(i, j) + 0.02, 0.0), (x0(i, j) + bar_w - 0.02, b.value)],
                    color.filled(),
                )
            })
        });
        chart
            .draw_series(rects)
            .map_err(err)?
            .label(name.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], color.filled()));
        let whiskers = bars.iter().enumerate().filter_map(|(i, b)| {
            let b = (*b)?;
            let s = b.spread?;
            let xm = x0(i, j) + 0.5 * bar_w;
            Some(PathElement::new(
                vec![(xm, b.value - s), (xm, b.value + s)],
                BLACK.stroke_width(1),
            ))
        });
        chart.draw_series(whiskers).map_err(err)?;
    }
    Ok(())
}

/// The reference markers (the paper's figures) at the middle of their bars.
fn draw_markers(
    chart: &mut ChartContext<SVGBackend, BarCoords>,
    label: &str,
    values: &[Vec<Option<f64>>],
    bar_w: f64,
) -> Result<(), String> {
    let x0 = |i: usize, j: usize| bar_x0(i, j, bar_w);
    let pts: Vec<(f64, f64)> = values
        .iter()
        .enumerate()
        .flat_map(|(i, per_series)| {
            per_series
                .iter()
                .enumerate()
                .filter_map(move |(j, v)| v.map(|v| (x0(i, j) + 0.5 * bar_w, v)))
        })
        .collect();
    chart
        .draw_series(
            pts.iter()
                .map(|&q| TriangleMarker::new(q, 7, BLACK.filled())),
        )
        .map_err(err)?
        .label(label)
        .legend(|(x, y)| TriangleMarker::new((x + 7, y), 6, BLACK.filled()));
    Ok(())
}
