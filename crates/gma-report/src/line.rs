//! Line figures: plotters charts of named (x, y) series on linear or log axes, one or a grid.
//! A point that an axis cannot show (NaN, infinite, non-positive on log) is skipped, breaking
//! the line; a series left with nothing stays in the legend as "(nothing to draw)", and a panel
//! where every series is left with nothing is an [`ReportError::EmptyFigure`].

use std::path::Path;

use plotters::coord::Shift;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use crate::axis::{Axis, Scale, clip_polyline, tick_label};
use crate::error::{ReportError, Result};
use crate::files::FigureFiles;
use crate::render::{Drawing, check_grid, font, msg, panel_name};
use crate::style::{LineKind, Marker, Rgb, SeriesStyle, marker_element, palette};

/// One named series of (x, y) points.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The legend entry; an empty name leaves the series out of the legend.
    pub name: String,
    /// The points, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// How the series is drawn.
    pub style: SeriesStyle,
}

impl Series {
    /// A solid line without markers, in the next palette colour.
    pub fn new(name: impl Into<String>, points: impl Into<Vec<(f64, f64)>>) -> Self {
        Self { name: name.into(), points: points.into(), style: SeriesStyle::default() }
    }

    /// Draws the line dashed.
    pub fn dashed(self) -> Self {
        Self { style: SeriesStyle { line: LineKind::Dashed, ..self.style }, ..self }
    }

    /// Adds `marker` at every point, keeping the line.
    pub fn with_markers(self, marker: Marker) -> Self {
        Self { style: SeriesStyle { marker, ..self.style }, ..self }
    }

    /// Shows the points by `marker` only, without a line (e.g. experimental data).
    pub fn markers_only(self, marker: Marker) -> Self {
        Self { style: SeriesStyle { line: LineKind::None, marker, ..self.style }, ..self }
    }

    /// Uses `color` instead of the next palette colour.
    pub fn with_color(self, color: Rgb) -> Self {
        Self { style: SeriesStyle { color: Some(color), ..self.style }, ..self }
    }
}

/// Where the legend of a panel goes: a corner inside the frame, or nowhere.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPosition {
    /// The corner of the frame that the curves cross least.
    #[default]
    Auto,
    /// Top left.
    UpperLeft,
    /// Top right.
    UpperRight,
    /// Bottom left.
    LowerLeft,
    /// Bottom right.
    LowerRight,
    /// No legend.
    Hidden,
}

/// One panel: a frame with two axes and its series.
#[derive(Debug, Clone, PartialEq)]
pub struct LinePanel {
    title: String,
    x: Axis,
    y: Axis,
    /// The series; those without a colour take the palette colours in order.
    pub series: Vec<Series>,
    legend: LegendPosition,
}

impl LinePanel {
    /// A panel without series, titled e.g. `"(a) glass beads"`.
    pub fn new(title: impl Into<String>, x: Axis, y: Axis) -> Self {
        Self { title: title.into(), x, y, series: Vec::new(), legend: LegendPosition::Auto }
    }

    /// Adds a series (builder form of [`LinePanel::push`]).
    pub fn series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Adds a series.
    pub fn push(&mut self, series: Series) {
        self.series.push(series);
    }

    /// Sets the legend position (by default the corner the curves cross least).
    pub fn legend(self, position: LegendPosition) -> Self {
        Self { legend: position, ..self }
    }
}

/// A figure of one or more line panels laid out on a grid, written as SVG and PNG.
///
/// ```no_run
/// use gma_report::{Axis, LineFigure, LinePanel, Series};
/// let panel = LinePanel::new("Fig. 4", Axis::log10("σ22 (MPa)"), Axis::linear("e (–)"))
///     .series(Series::new("loose", vec![(0.1, 0.9), (1.0, 0.85), (10.0, 0.7)]));
/// LineFigure::single(panel).write("out/fig4")?;
/// # Ok::<(), gma_report::ReportError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct LineFigure {
    title: String,
    rows: usize,
    cols: usize,
    panels: Vec<LinePanel>,
    size: Option<(u32, u32)>,
}

impl LineFigure {
    /// A figure made of one panel, titled by the panel's title only.
    pub fn single(panel: LinePanel) -> Self {
        Self { title: String::new(), rows: 1, cols: 1, panels: vec![panel], size: None }
    }

    /// An empty `rows` × `cols` grid with an overall title, filled by [`LineFigure::panel`].
    pub fn grid(title: impl Into<String>, rows: usize, cols: usize) -> Self {
        Self { title: title.into(), rows, cols, panels: Vec::new(), size: None }
    }

    /// Adds the next panel (row by row); cells beyond the last panel stay blank.
    pub fn panel(mut self, panel: LinePanel) -> Self {
        self.panels.push(panel);
        self
    }

    /// Sets the image size in pixels (by default 800×600 for one panel, about 520×440 a panel
    /// for grids).
    pub fn size(self, width: u32, height: u32) -> Self {
        Self { size: Some((width, height)), ..self }
    }

    crate::render::figure_writers!();

    fn prepare(&self) -> Result<PreparedFigure<'_>> {
        // Errors name the figure (by its single panel's title if it has none) and the panel.
        let single = self.rows * self.cols == 1;
        let name = match (self.title.is_empty(), self.panels.first()) {
            (true, Some(p)) => &p.title,
            _ => &self.title,
        };
        check_grid(name, self.rows, self.cols, self.panels.len())?;
        let label =
            |i, p: &LinePanel| if single { name.clone() } else { panel_name(name, i, &p.title) };
        let panels = self.panels.iter().enumerate().map(|(i, p)| prepare_panel(p, &label(i, p)));
        Ok(PreparedFigure { figure: self, panels: panels.collect::<Result<_>>()? })
    }
}

/// A series reduced to what is drawn (scaled): clipped lines, markers in the frame, and dots
/// for the points of a line with no neighbour to join, lest they vanish.
struct PreparedSeries<'a> {
    series: &'a Series,
    color: Rgb,
    lines: Vec<Vec<(f64, f64)>>,
    markers: Vec<(f64, f64)>,
    dots: Vec<(f64, f64)>,
}

struct PreparedPanel<'a> {
    panel: &'a LinePanel,
    x_range: (f64, f64),
    y_range: (f64, f64),
    series: Vec<PreparedSeries<'a>>,
}

struct PreparedFigure<'a> {
    figure: &'a LineFigure,
    panels: Vec<PreparedPanel<'a>>,
}

fn prepare_panel<'a>(panel: &'a LinePanel, figure: &str) -> Result<PreparedPanel<'a>> {
    if let Some(s) = panel.series.iter().find(|s| s.points.is_empty()) {
        let what = format!("figure \"{figure}\", series \"{}\"", s.name);
        return Err(ReportError::invalid(what, "the series has no point"));
    } else if panel.series.is_empty() {
        return Err(ReportError::empty(figure, "the panel has no series"));
    }
    let (x, y) = (&panel.x, &panel.y);
    let scaled = |&(a, b): &(f64, f64)| Some((x.scale.scaled(a)?, y.scale.scaled(b)?));
    // Only points drawable on both axes decide the automatic ranges.
    let drawable: Vec<(f64, f64)> =
        panel.series.iter().flat_map(|s| &s.points).filter_map(scaled).collect();
    if drawable.is_empty() {
        let reason = "every point is non-finite or non-positive on a log axis";
        return Err(ReportError::empty(figure, reason));
    }
    // An automatic range fits the points the other axis shows: with G fixed to [0, 0.08], the
    // stress axis ends at the stress reached by G = 0.08.
    let within = |v: f64, r: Option<(f64, f64)>| r.is_none_or(|(a, b)| v >= a && v <= b);
    let (fx, fy) = (x.fixed_scaled(), y.fixed_scaled());
    let bad = |reason| ReportError::invalid(format!("figure \"{figure}\""), reason);
    let x_range = x.scaled_range(drawable.iter().filter(|p| within(p.1, fy)).map(|p| p.0));
    let y_range = y.scaled_range(drawable.iter().filter(|p| within(p.0, fx)).map(|p| p.1));
    let (x_range, y_range) = (x_range.map_err(bad)?, y_range.map_err(bad)?);
    let inside = |p: &(f64, f64)| within(p.0, Some(x_range)) && within(p.1, Some(y_range));
    let prepare = |(i, s): (usize, &'a Series)| {
        let pts: Vec<Option<(f64, f64)>> = s.points.iter().map(scaled).collect();
        let (line, marker) = (s.style.line != LineKind::None, s.style.marker != Marker::None);
        let joined =
            |i: usize| i > 0 && pts[i - 1].is_some() || pts.get(i + 1).is_some_and(Option::is_some);
        let dots = (0..pts.len()).filter(|&i| !joined(i)).filter_map(|i| pts[i]);
        PreparedSeries {
            series: s,
            color: s.style.color.unwrap_or_else(|| palette(i)),
            lines: if line { clip_polyline(&pts, x_range, y_range) } else { Vec::new() },
            markers: pts.iter().flatten().copied().filter(|p| marker && inside(p)).collect(),
            dots: dots.filter(|p| line && !marker && inside(p)).collect(),
        }
    };
    let series: Vec<PreparedSeries> = panel.series.iter().enumerate().map(prepare).collect();
    if series.iter().all(|s| s.lines.is_empty() && s.markers.is_empty() && s.dots.is_empty()) {
        return Err(ReportError::empty(figure, "no series has a point inside the axis ranges"));
    }
    Ok(PreparedPanel { panel, x_range, y_range, series })
}

/// Sizes of a panel's fonts and strokes scale with it, so that grids stay legible.
fn scale_of((w, h): (u32, u32)) -> f64 {
    (f64::from(w) / 800.0).min(f64::from(h) / 600.0).clamp(0.8, 2.5)
}

impl Drawing for PreparedFigure<'_> {
    fn size(&self) -> (u32, u32) {
        let (rows, cols) = (self.figure.rows as u32, self.figure.cols as u32);
        let auto =
            if rows * cols == 1 { (800, 600) } else { ((520 * cols).max(800), 440 * rows + 50) };
        self.figure.size.unwrap_or(auto)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let f = self.figure;
        let body = match f.title.as_str() {
            "" => root.clone(),
            title => root
                .titled(title, font((24.0 * scale_of(root.dim_in_pixel())).max(18.0)))
                .map_err(msg)?,
        };
        let lin = |(a, b): (f64, f64)| RangedCoordf64::from(a..b);
        let log = |(a, b): (f64, f64)| LogCoord::from((10f64.powf(a)..10f64.powf(b)).log_scale());
        for (p, area) in self.panels.iter().zip(&body.split_evenly((f.rows, f.cols))) {
            let (x, y) = (p.x_range, p.y_range);
            match (p.panel.x.scale, p.panel.y.scale) {
                (Scale::Linear, Scale::Linear) => draw_panel(area, p, lin(x), lin(y)),
                (Scale::Linear, Scale::Log10) => draw_panel(area, p, lin(x), log(y)),
                (Scale::Log10, Scale::Linear) => draw_panel(area, p, log(x), lin(y)),
                (Scale::Log10, Scale::Log10) => draw_panel(area, p, log(x), log(y)),
            }?;
        }
        Ok(())
    }
}

/// Labelled key points asked of plotters: about six (linear), or every decade (log).
fn max_labels(scale: Scale) -> usize {
    if scale == Scale::Linear { 8 } else { 10 }
}

/// The label formatter of an axis whose labelled key points are `keys`.
fn labeller(scale: Scale, keys: &[f64]) -> impl Fn(&f64) -> String + use<> {
    let step = match keys {
        [a, b, ..] => b - a,
        [a] if *a != 0.0 => a.abs(),
        _ => 1.0,
    };
    let big = keys.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // Under two decades a log axis has a key point at each multiple; 1, 2 and 5 are labelled.
    let mantissa = |v: f64| (v / 10f64.powf((v * (1.0 + 1e-9)).log10().floor())).round();
    move |&v| match scale {
        Scale::Log10 if [1.0, 2.0, 5.0].contains(&mantissa(v)) => tick_label(v, v, v),
        Scale::Log10 => String::new(),
        Scale::Linear => tick_label(v, step, big),
    }
}

fn draw_panel<DB, X, Y>(
    area: &DrawingArea<DB, Shift>,
    p: &PreparedPanel,
    x: X,
    y: Y,
) -> Result<(), String>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let (q, s) = (p.panel, scale_of(area.dim_in_pixel()));
    let px = |base: f64| (base * s).round().max(1.0) as i32;
    let label_font = font((15.0 * s).max(14.0));
    let desc_font = font((17.0 * s).max(15.0));
    let x_fmt = labeller(q.x.scale, &x.key_points(max_labels(q.x.scale)));
    let y_keys = y.key_points(max_labels(q.y.scale));
    let y_fmt = labeller(q.y.scale, &y_keys);
    // The label areas fit the widest tick label, so that "1.5e6" is not cut nor "0" wasteful.
    let text_size = |t: &str, f: &TextStyle| area.estimate_text_size(t, f).map_err(msg);
    let widths = y_keys.iter().map(|v| text_size(&y_fmt(v), &label_font).map(|s| s.0));
    let widest = widths.collect::<Result<Vec<_>, _>>()?.into_iter().max().unwrap_or(0);
    let label_h = text_size("0.1", &label_font)?.1;
    let desc_h = text_size("Gσ", &desc_font)?.1;
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(px(10.0))
        .margin_right(px(22.0))
        .x_label_area_size(label_h + desc_h + px(24.0) as u32)
        .y_label_area_size(widest + desc_h + px(22.0) as u32);
    if !q.title.is_empty() {
        builder.caption(&q.title, font((21.0 * s).max(17.0)));
    }
    let mut chart = builder.build_cartesian_2d(x, y).map_err(msg)?;
    // Light lines at the 2…9 multiples of log axes up to ten decades (as plotters places them).
    let decades = |(a, b): (f64, f64)| (b - a).floor().max(1.0) as usize;
    let light =
        |scale: Scale, r| if scale == Scale::Log10 && decades(r) <= 10 { decades(r) } else { 0 };
    (chart.configure_mesh())
        .x_labels(max_labels(q.x.scale))
        .y_labels(max_labels(q.y.scale))
        .x_max_light_lines(light(q.x.scale, p.x_range))
        .y_max_light_lines(light(q.y.scale, p.y_range))
        .x_desc(q.x.label.as_str())
        .y_desc(q.y.label.as_str())
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(label_font.clone())
        .axis_desc_style(desc_font)
        .bold_line_style(RGBColor(222, 222, 222))
        .light_line_style(RGBColor(240, 240, 240))
        .axis_style(RGBColor(90, 90, 90))
        .set_all_tick_mark_size(px(5.0))
        .draw()
        .map_err(msg)?;
    let data = |(a, b): (f64, f64)| (q.x.scale.unscaled(a), q.y.scale.unscaled(b));
    // A closed frame (plotters only draws the left and bottom axes) reads better in print.
    let frame = [data((p.x_range.0, p.y_range.0)), data((p.x_range.1, p.y_range.1))];
    chart
        .draw_series([Rectangle::new(frame, RGBColor(90, 90, 90).stroke_width(1))])
        .map_err(msg)?;

    // Curves of 2 pixels at least: plotters' one-pixel bitmap lines come out dotted.
    let stroke = (2.0 * s).round().max(2.0) as u32;
    let (marker_r, len, dash, gap) = (px(4.5), px(27.0), 9.0 * s, 5.0 * s);
    let mut any_legend = false;
    for ser in &p.series {
        let (color, SeriesStyle { line, marker, .. }) = (ser.color, ser.series.style);
        let style = color.stroke_width(stroke);
        for pts in ser.lines.iter().map(|piece| piece.iter().map(|&q| data(q))) {
            match line {
                LineKind::Dashed => chart.draw_series(DashedLineSeries::new(pts, dash, gap, style)),
                _ => chart.draw_series(LineSeries::new(pts, style)),
            }
            .map_err(msg)?;
        }
        let dots = ser.dots.iter().map(|&q| data(q));
        let dots = PointSeries::<_, _, Circle<_, _>, _>::new(dots, stroke + 1, color.filled());
        chart.draw_series(dots).map_err(msg)?;
        let markers = ser.markers.iter().map(|&q| data(q));
        let make = |at, r, _| marker_element(marker, at, r, color);
        chart.draw_series(PointSeries::of_element(markers, marker_r, color, &make)).map_err(msg)?;
        if ser.series.name.is_empty() || q.legend == LegendPosition::Hidden {
            continue;
        }
        // The legend entry goes with an empty series, to appear once; as for markers, both
        // line samples are drawn, transparent but the one shown.
        let drawn = !(ser.lines.is_empty() && ser.markers.is_empty() && ser.dots.is_empty());
        let label = ser.series.name.clone() + if drawn { "" } else { " (nothing to draw)" };
        let pick = move |kind| if line == kind { style } else { TRANSPARENT.into() };
        let sample = [(0, 0), (len, 0)];
        (chart.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>()).map_err(msg)?)
            .label(label)
            .legend(move |at| {
                EmptyElement::at(at)
                    + PathElement::new(sample, pick(LineKind::Solid))
                    + DashedPathElement::new(sample, 6.0 * s, 3.0 * s, pick(LineKind::Dashed))
                    + marker_element(marker, (len / 2, 0), marker_r, color)
            });
        any_legend = true;
    }
    if !any_legend {
        return Ok(());
    }
    let corner = if q.legend == LegendPosition::Auto { auto_legend_corner(p) } else { q.legend };
    let position = match corner {
        LegendPosition::UpperRight => SeriesLabelPosition::UpperRight,
        LegendPosition::LowerLeft => SeriesLabelPosition::LowerLeft,
        LegendPosition::LowerRight => SeriesLabelPosition::LowerRight,
        _ => SeriesLabelPosition::UpperLeft,
    };
    (chart.configure_series_labels())
        .position(position)
        .margin(px(10.0))
        .legend_area_size(px(34.0))
        .label_font(label_font)
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(170, 170, 170))
        .draw()
        .map_err(msg)
}

/// The frame corner whose box (45 % × 40 % of the frame) holds the fewest curve samples.
fn auto_legend_corner(p: &PreparedPanel) -> LegendPosition {
    let (xr, yr) = (p.x_range, p.y_range);
    let norm = |(x, y): (f64, f64)| ((x - xr.0) / (xr.1 - xr.0), (y - yr.0) / (yr.1 - yr.0));
    let mut samples: Vec<(f64, f64)> = Vec::new();
    for s in &p.series {
        samples.extend(s.markers.iter().copied().map(norm));
        // Segments are sampled, so that a line across a corner counts without a vertex there.
        for pair in s.lines.iter().flat_map(|piece| piece.windows(2)) {
            let (a, b) = (norm(pair[0]), norm(pair[1]));
            let at = |t: f64| (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            samples.extend((0..=16).map(|k| at(f64::from(k) / 16.0)));
        }
    }
    let count = |(x0, x1): (f64, f64), (y0, y1): (f64, f64)| {
        samples.iter().filter(|(x, y)| *x >= x0 && *x <= x1 && *y >= y0 && *y <= y1).count()
    };
    let corners = [
        (LegendPosition::UpperLeft, (0.0, 0.45), (0.6, 1.0)),
        (LegendPosition::UpperRight, (0.55, 1.0), (0.6, 1.0)),
        (LegendPosition::LowerRight, (0.55, 1.0), (0.0, 0.4)),
        (LegendPosition::LowerLeft, (0.0, 0.45), (0.0, 0.4)),
    ];
    corners
        .into_iter()
        .min_by_key(|&(_, xb, yb)| count(xb, yb))
        .map_or(LegendPosition::Auto, |c| c.0)
}
