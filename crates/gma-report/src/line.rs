//! Line figures: one panel, or a grid of panels, of named (x, y) series on linear or log axes.
//!
//! Filtering rules, applied to every series before anything is drawn:
//! - a point with a NaN or infinite coordinate is skipped, and the line is broken there rather
//!   than drawn across the gap;
//! - on a log axis, a point with a non-positive coordinate is skipped in the same way, and
//!   automatic ranges are computed from the positive values only;
//! - with a fixed axis range, lines are clipped at the frame and markers outside it are left out.
//!
//! A series given without any point is an error. A series whose points are all filtered out is
//! kept in the legend with the note "(nothing to draw)"; a panel in which this happens to every
//! series is an error ([`ReportError::EmptyFigure`]), never an empty plot.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};

use crate::axis::{Axis, Scale, Ticks, clip_segment, pad_scaled, scaled_extent, ticks};
use crate::error::{ReportError, Result};
use crate::files::FigureFiles;
use crate::render::{self, Drawing, font, msg, text_size};
use crate::style::{LineKind, Marker, Rgb, SeriesStyle, palette};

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

    /// A series from separate x and y columns.
    ///
    /// # Errors
    /// [`ReportError::InvalidData`] naming the series when `x` and `y` differ in length.
    pub fn from_xy(name: impl Into<String>, x: &[f64], y: &[f64]) -> Result<Self> {
        let name = name.into();
        if x.len() != y.len() {
            return Err(ReportError::invalid(
                format!("series \"{name}\""),
                format!("{} x values but {} y values", x.len(), y.len()),
            ));
        }
        Ok(Self::new(name, x.iter().copied().zip(y.iter().copied()).collect::<Vec<_>>()))
    }

    /// Draws the line dashed.
    pub fn dashed(mut self) -> Self {
        self.style.line = LineKind::Dashed;
        self
    }

    /// Adds `marker` at every point, keeping the line.
    pub fn with_markers(mut self, marker: Marker) -> Self {
        self.style.marker = marker;
        self
    }

    /// Shows the points by `marker` only, without a line (e.g. experimental data).
    pub fn markers_only(mut self, marker: Marker) -> Self {
        self.style.marker = marker;
        self.style.line = LineKind::None;
        self
    }

    /// Uses `color` instead of the next palette colour.
    pub fn with_color(mut self, color: Rgb) -> Self {
        self.style.color = Some(color);
        self
    }
}

/// Where the legend of a panel goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPosition {
    /// The corner of the frame that the curves cross least.
    #[default]
    Auto,
    /// Top left corner, inside the frame.
    UpperLeft,
    /// Top right corner, inside the frame.
    UpperRight,
    /// Bottom left corner, inside the frame.
    LowerLeft,
    /// Bottom right corner, inside the frame.
    LowerRight,
    /// No legend.
    Hidden,
}

/// One panel: a frame with two axes and its series.
#[derive(Debug, Clone, PartialEq)]
pub struct LinePanel {
    /// The title above the frame, e.g. `"(a) glass beads"`.
    pub title: String,
    /// The horizontal axis.
    pub x: Axis,
    /// The vertical axis.
    pub y: Axis,
    /// The series; those without a colour take the palette colours in order.
    pub series: Vec<Series>,
    /// Where the legend goes.
    pub legend: LegendPosition,
}

impl LinePanel {
    /// A panel without series.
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

    /// Sets the legend position.
    pub fn legend(mut self, position: LegendPosition) -> Self {
        self.legend = position;
        self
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
    /// The overall title above the panels; [`LineFigure::single`] leaves it empty, so that
    /// only the panel's own title shows.
    pub title: String,
    /// Number of panel rows.
    pub rows: usize,
    /// Number of panel columns.
    pub cols: usize,
    /// The panels, row by row; cells beyond the last panel stay blank.
    pub panels: Vec<LinePanel>,
    /// Image size in pixels; `None` picks 800×600 for one panel and about 520×440 per panel
    /// for grids.
    pub size: Option<(u32, u32)>,
}

impl LineFigure {
    /// A figure made of one panel, titled by the panel's title.
    pub fn single(panel: LinePanel) -> Self {
        Self { title: String::new(), rows: 1, cols: 1, panels: vec![panel], size: None }
    }

    /// An empty `rows` × `cols` grid with an overall title; add panels with
    /// [`LineFigure::panel`].
    pub fn grid(title: impl Into<String>, rows: usize, cols: usize) -> Self {
        Self { title: title.into(), rows, cols, panels: Vec::new(), size: None }
    }

    /// Adds the next panel (row by row).
    pub fn panel(mut self, panel: LinePanel) -> Self {
        self.panels.push(panel);
        self
    }

    /// Sets the image size in pixels.
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = Some((width, height));
        self
    }

    /// Writes `stem.svg` and `stem.png` (see [`FigureFiles::from_stem`]).
    ///
    /// # Errors
    /// [`ReportError::InvalidData`] or [`ReportError::EmptyFigure`] for unusable data (nothing
    /// is written then), [`ReportError::Io`] or [`ReportError::Plot`] naming the file.
    pub fn write(&self, stem: impl AsRef<Path>) -> Result<FigureFiles> {
        render::write_both(&self.prepare()?, stem.as_ref())
    }

    /// Writes the SVG image only.
    ///
    /// # Errors
    /// As [`LineFigure::write`].
    pub fn write_svg(&self, path: impl AsRef<Path>) -> Result<()> {
        render::write_svg(&self.prepare()?, path.as_ref())
    }

    /// Writes the PNG image only.
    ///
    /// # Errors
    /// As [`LineFigure::write`].
    pub fn write_png(&self, path: impl AsRef<Path>) -> Result<()> {
        render::write_png(&self.prepare()?, path.as_ref())
    }

    /// The SVG document as a string.
    ///
    /// # Errors
    /// As [`LineFigure::write`].
    pub fn to_svg_string(&self) -> Result<String> {
        render::svg_string(&self.prepare()?, Path::new("<memory>"))
    }

    /// The name used in error messages: the figure title, or the single panel's.
    fn name(&self) -> &str {
        match (self.title.is_empty(), self.panels.first()) {
            (true, Some(p)) => &p.title,
            _ => &self.title,
        }
    }

    fn prepare(&self) -> Result<PreparedFigure> {
        let name = self.name().to_owned();
        if self.rows == 0 || self.cols == 0 {
            return Err(ReportError::invalid(
                format!("figure \"{name}\""),
                format!("a {}×{} grid has no cell", self.rows, self.cols),
            ));
        }
        if self.panels.is_empty() {
            return Err(ReportError::EmptyFigure {
                figure: name,
                reason: "it has no panel".into(),
            });
        }
        if self.panels.len() > self.rows * self.cols {
            return Err(ReportError::invalid(
                format!("figure \"{name}\""),
                format!(
                    "{} panels do not fit a {}×{} grid",
                    self.panels.len(),
                    self.rows,
                    self.cols
                ),
            ));
        }
        let single = self.rows * self.cols == 1;
        let panels = self
            .panels
            .iter()
            .enumerate()
            .map(|(i, p)| {
                // Errors name the panel too, unless the figure has only one.
                let label = match (single, p.title.is_empty()) {
                    (true, _) => name.clone(),
                    (false, true) => format!("{name}, panel {}", i + 1),
                    (false, false) => format!("{name}, panel {}", p.title),
                };
                prepare_panel(p, &label)
            })
            .collect::<Result<Vec<_>>>()?;
        let size = self.size.unwrap_or(if single {
            (800, 600)
        } else {
            let w = (520 * self.cols as u32).max(800);
            (w, 440 * self.rows as u32 + 50)
        });
        let title = self.title.clone();
        Ok(PreparedFigure { title, rows: self.rows, cols: self.cols, panels, size })
    }
}

/// A series reduced to what will be drawn, in scaled coordinates.
struct PreparedSeries {
    name: String,
    color: Rgb,
    line: LineKind,
    marker: Marker,
    /// Clipped pieces of line, each with at least two points.
    lines: Vec<Vec<(f64, f64)>>,
    /// Points shown by markers (inside the frame).
    markers: Vec<(f64, f64)>,
    /// Points of a line without a neighbour to join (a one-point series, or a point between
    /// two skipped ones), shown as dots so that they do not vanish.
    dots: Vec<(f64, f64)>,
}

impl PreparedSeries {
    fn is_drawn(&self) -> bool {
        !self.lines.is_empty() || !self.markers.is_empty() || !self.dots.is_empty()
    }
}

struct PreparedPanel {
    title: String,
    x_label: String,
    y_label: String,
    x_range: (f64, f64),
    y_range: (f64, f64),
    x_ticks: Ticks,
    y_ticks: Ticks,
    series: Vec<PreparedSeries>,
    legend: LegendPosition,
}

struct PreparedFigure {
    title: String,
    rows: usize,
    cols: usize,
    panels: Vec<PreparedPanel>,
    size: (u32, u32),
}

/// The scaled range of one axis: fixed by the caller, or fitted to the drawable points
/// (`values` are already scaled).
fn axis_range(axis: &Axis, values: impl Iterator<Item = f64>, what: &str) -> Result<(f64, f64)> {
    let bad = |reason: String| ReportError::invalid(what.to_owned(), reason);
    match axis.range {
        Some((a, b)) => {
            let (sa, sb) = match (axis.scale.to_scaled(a), axis.scale.to_scaled(b)) {
                (Some(sa), Some(sb)) => (sa, sb),
                _ => {
                    return Err(bad(format!(
                        "axis range ({a}, {b}) cannot be shown on this scale"
                    )));
                }
            };
            if sa >= sb {
                return Err(bad(format!("axis range ({a}, {b}) is empty or reversed")));
            }
            Ok((sa, sb))
        }
        None => {
            // The values are scaled already, so their extent is taken as plain numbers.
            let (lo, hi) = scaled_extent(Scale::Linear, values).unwrap_or((0.0, 1.0));
            Ok(pad_scaled(axis.scale, lo, hi))
        }
    }
}

fn prepare_panel(panel: &LinePanel, figure: &str) -> Result<PreparedPanel> {
    for s in &panel.series {
        if s.points.is_empty() {
            return Err(ReportError::invalid(
                format!("figure \"{figure}\", series \"{}\"", s.name),
                "the series has no point",
            ));
        }
    }
    if panel.series.is_empty() {
        return Err(ReportError::EmptyFigure {
            figure: figure.to_owned(),
            reason: "the panel has no series".into(),
        });
    }
    let (xs, ys) = (panel.x.scale, panel.y.scale);
    // Only points drawable on both axes decide the automatic ranges, so that a point skipped
    // for its y value cannot stretch the x axis.
    let drawable: Vec<(f64, f64)> = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter_map(|&(x, y)| Some((xs.to_scaled(x)?, ys.to_scaled(y)?)))
        .collect();
    if drawable.is_empty() {
        return Err(ReportError::EmptyFigure {
            figure: figure.to_owned(),
            reason: "every point is non-finite or non-positive on a log axis".into(),
        });
    }
    let what = format!("figure \"{figure}\"");
    // An automatic range fits the points that the other axis shows: with G fixed to
    // [0, 0.08], the stress axis ends at the largest stress reached by G = 0.08.
    let fixed = |axis: &Axis| {
        axis.range.and_then(|(a, b)| Some((axis.scale.to_scaled(a)?, axis.scale.to_scaled(b)?)))
    };
    let within = |v: f64, r: Option<(f64, f64)>| r.is_none_or(|(a, b)| v >= a && v <= b);
    let (fx, fy) = (fixed(&panel.x), fixed(&panel.y));
    let x_range =
        axis_range(&panel.x, drawable.iter().filter(|p| within(p.1, fy)).map(|p| p.0), &what)?;
    let y_range =
        axis_range(&panel.y, drawable.iter().filter(|p| within(p.0, fx)).map(|p| p.1), &what)?;
    let inside =
        |(x, y): (f64, f64)| x >= x_range.0 && x <= x_range.1 && y >= y_range.0 && y <= y_range.1;
    let series: Vec<PreparedSeries> = panel
        .series
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let scaled: Vec<Option<(f64, f64)>> =
                s.points.iter().map(|&(x, y)| Some((xs.to_scaled(x)?, ys.to_scaled(y)?))).collect();
            let lines = if s.style.line == LineKind::None {
                Vec::new()
            } else {
                clipped_lines(&scaled, x_range, y_range)
            };
            let markers = if s.style.marker == Marker::None {
                Vec::new()
            } else {
                scaled.iter().flatten().copied().filter(|&p| inside(p)).collect()
            };
            let dots = if s.style.line == LineKind::None || s.style.marker != Marker::None {
                Vec::new()
            } else {
                isolated_points(&scaled).into_iter().filter(|&p| inside(p)).collect()
            };
            PreparedSeries {
                name: s.name.clone(),
                color: s.style.color.unwrap_or_else(|| palette(i)),
                line: s.style.line,
                marker: s.style.marker,
                lines,
                markers,
                dots,
            }
        })
        .collect();
    if !series.iter().any(PreparedSeries::is_drawn) {
        return Err(ReportError::EmptyFigure {
            figure: figure.to_owned(),
            reason: "no series has a point inside the axis ranges".into(),
        });
    }
    Ok(PreparedPanel {
        title: panel.title.clone(),
        x_label: panel.x.label.clone(),
        y_label: panel.y.label.clone(),
        x_range,
        y_range,
        x_ticks: ticks(xs, x_range.0, x_range.1),
        y_ticks: ticks(ys, y_range.0, y_range.1),
        series,
        legend: panel.legend,
    })
}

/// The points with no drawable neighbour on either side.
fn isolated_points(points: &[Option<(f64, f64)>]) -> Vec<(f64, f64)> {
    (0..points.len())
        .filter_map(|i| {
            let before = i > 0 && points[i - 1].is_some();
            let after = points.get(i + 1).is_some_and(Option::is_some);
            if before || after { None } else { points[i] }
        })
        .collect()
}

/// Splits a series at its skipped points and clips each run to the frame, returning the
/// visible polylines.
fn clipped_lines(
    points: &[Option<(f64, f64)>],
    xr: (f64, f64),
    yr: (f64, f64),
) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let mut flush = |current: &mut Vec<(f64, f64)>| {
        if current.len() >= 2 {
            out.push(std::mem::take(current));
        } else {
            current.clear();
        }
    };
    for pair in points.windows(2) {
        let (Some(a), Some(b)) = (pair[0], pair[1]) else {
            flush(&mut current);
            continue;
        };
        match clip_segment(a, b, xr, yr) {
            Some((ca, cb)) => {
                // A segment continues the current polyline only if it starts where the last
                // one ended, i.e. neither was cut by the frame in between.
                if current.last() != Some(&ca) {
                    flush(&mut current);
                    current.push(ca);
                }
                current.push(cb);
            }
            None => flush(&mut current),
        }
    }
    flush(&mut current);
    out
}

/// Font and stroke sizes of a panel, proportional to its size so that grids stay legible.
#[derive(Clone, Copy)]
struct Metrics {
    s: f64,
}

impl Metrics {
    fn for_area(w: u32, h: u32) -> Self {
        let s = (f64::from(w) / 800.0).min(f64::from(h) / 600.0).clamp(0.8, 2.5);
        Self { s }
    }
    fn px(self, base: f64) -> f64 {
        base * self.s
    }
    fn ipx(self, base: f64) -> i32 {
        (base * self.s).round().max(1.0) as i32
    }
    /// Line width of the curves; never below 2 pixels, because plotters' one-pixel lines on
    /// bitmaps come out dotted where they are nearly horizontal.
    fn stroke(self) -> u32 {
        (2.0 * self.s).round().max(2.0) as u32
    }
}

impl Drawing for PreparedFigure {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (w, h) = root.dim_in_pixel();
        let body = if self.title.is_empty() {
            root.clone()
        } else {
            let m = Metrics::for_area(w, h);
            root.titled(&self.title, font(m.px(24.0).max(18.0))).map_err(msg)?
        };
        let cells = body.split_evenly((self.rows, self.cols));
        for (panel, area) in self.panels.iter().zip(&cells) {
            draw_panel(area, panel)?;
        }
        Ok(())
    }
}

/// A linear coordinate over a scaled range whose grid lines sit at our own ticks.
///
/// plotters' own combinator for custom key points loses the label formatter of `f64` ranges,
/// so this small coordinate maps like plotters' `RangedCoordf64` and hands out the ticks of
/// [`ticks`]: the labelled ones as bold points, the minor ones as light points.
#[derive(Clone)]
struct TickedAxis {
    lo: f64,
    hi: f64,
    major: Vec<f64>,
    minor: Vec<f64>,
}

impl TickedAxis {
    fn new((lo, hi): (f64, f64), ticks: &Ticks) -> Self {
        Self {
            lo,
            hi,
            major: ticks.major.iter().map(|t| t.0).collect(),
            minor: ticks.minor.clone(),
        }
    }
}

impl Ranged for TickedAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let t = (value - self.lo) / (self.hi - self.lo);
        let length = f64::from(limit.1 - limit.0);
        limit.0 + (length * t + 1e-3).floor() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() { self.minor.clone() } else { self.major.clone() }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// The label of the major tick at scaled position `v`, as plotters asks for it.
fn tick_label(ticks: &Ticks, v: f64) -> String {
    ticks
        .major
        .iter()
        .find(|(p, _)| (p - v).abs() <= 1e-9 * (1.0 + p.abs()))
        .map(|(_, l)| l.clone())
        .unwrap_or_default()
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &PreparedPanel,
) -> Result<(), String> {
    let (w, h) = area.dim_in_pixel();
    let m = Metrics::for_area(w, h);
    let label_font = font(m.px(15.0).max(14.0));
    let desc_font = font(m.px(17.0).max(15.0));
    let title_font = font(m.px(21.0).max(17.0));
    // The label areas are sized from the widest tick label, so that long labels such as
    // "1.5e6" are never cut and short ones do not waste room.
    let mut widest = 0;
    for (_, l) in &p.y_ticks.major {
        widest = widest.max(text_size(area, l, &label_font)?.0);
    }
    let label_h = text_size(area, "0.1", &label_font)?.1;
    let desc_h = text_size(area, "Gσ", &desc_font)?.1;
    let y_area = widest + desc_h + m.ipx(22.0) as u32;
    let x_area = label_h + desc_h + m.ipx(24.0) as u32;

    let mut builder = ChartBuilder::on(area);
    builder
        .margin(m.ipx(10.0))
        .margin_right(m.ipx(22.0))
        .x_label_area_size(x_area)
        .y_label_area_size(y_area);
    if !p.title.is_empty() {
        builder.caption(&p.title, title_font);
    }
    let x_coord = TickedAxis::new(p.x_range, &p.x_ticks);
    let y_coord = TickedAxis::new(p.y_range, &p.y_ticks);
    let mut chart = builder.build_cartesian_2d(x_coord, y_coord).map_err(msg)?;

    let x_fmt = |v: &f64| tick_label(&p.x_ticks, *v);
    let y_fmt = |v: &f64| tick_label(&p.y_ticks, *v);
    chart
        .configure_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(label_font.clone())
        .axis_desc_style(desc_font)
        .bold_line_style(RGBColor(222, 222, 222))
        .light_line_style(RGBColor(240, 240, 240))
        .axis_style(RGBColor(90, 90, 90))
        .set_all_tick_mark_size(m.ipx(5.0))
        .draw()
        .map_err(msg)?;
    // A closed frame (plotters only draws the left and bottom axes) reads better in print.
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(p.x_range.0, p.y_range.0), (p.x_range.1, p.y_range.1)],
            RGBColor(90, 90, 90).stroke_width(1),
        )))
        .map_err(msg)?;

    let stroke = m.stroke();
    let dash = (m.px(9.0), m.px(5.0));
    let marker_size = m.ipx(4.5);
    let mut any_legend = false;
    for s in &p.series {
        let color = s.color.to_plotters();
        let line_style = color.stroke_width(stroke);
        for piece in &s.lines {
            match s.line {
                LineKind::Dashed => {
                    chart
                        .draw_series(DashedLineSeries::new(
                            piece.iter().copied(),
                            dash.0,
                            dash.1,
                            line_style,
                        ))
                        .map_err(msg)?;
                }
                _ => {
                    chart
                        .draw_series(std::iter::once(PathElement::new(piece.clone(), line_style)))
                        .map_err(msg)?;
                }
            }
        }
        chart
            .draw_series(s.dots.iter().map(|&at| Circle::new(at, stroke + 1, color.filled())))
            .map_err(msg)?;
        let (fill, outline) = marker_shape(s.marker, marker_size);
        let open = color.stroke_width(2);
        chart
            .draw_series(s.markers.iter().map(|&at| {
                EmptyElement::at(at)
                    + fill_element(fill.clone(), color)
                    + path_element(outline.clone(), open)
            }))
            .map_err(msg)?;
        if s.name.is_empty() || p.legend == LegendPosition::Hidden {
            continue;
        }
        // The legend entry is attached to an empty series so that it appears exactly once,
        // whatever the number of pieces and markers drawn above.
        let label =
            if s.is_drawn() { s.name.clone() } else { format!("{} (nothing to draw)", s.name) };
        // The line sample is three dashes, joined for a solid line and invisible for none,
        // so that every legend entry has the same element type.
        let len = m.ipx(27.0);
        let third = len / 3;
        let dashes: [(i32, i32); 3] = match s.line {
            LineKind::Dashed => [(0, third - 3), (third, 2 * third - 3), (2 * third, len - 3)],
            _ => [(0, third), (third, 2 * third), (2 * third, len)],
        };
        let dash_style = if s.line == LineKind::None {
            ShapeStyle::from(&TRANSPARENT)
        } else {
            color.stroke_width(stroke)
        };
        let centre = len / 2;
        let (fill, outline) = marker_shape(s.marker, marker_size);
        let shift = |pts: &[(i32, i32)]| -> Vec<(i32, i32)> {
            pts.iter().map(|&(x, y)| (x + centre, y)).collect()
        };
        let (fill, outline) = (shift(&fill), shift(&outline));
        chart
            .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
            .map_err(msg)?
            .label(label)
            .legend(move |at| {
                let dash = |(a, b): (i32, i32)| PathElement::new(vec![(a, 0), (b, 0)], dash_style);
                EmptyElement::at(at)
                    + dash(dashes[0])
                    + dash(dashes[1])
                    + dash(dashes[2])
                    + fill_element(fill.clone(), color)
                    + path_element(outline.clone(), open)
            });
        any_legend = true;
    }
    if any_legend {
        let position = match p.legend {
            LegendPosition::Auto => auto_legend_corner(p),
            other => other,
        };
        let position = match position {
            LegendPosition::UpperRight => SeriesLabelPosition::UpperRight,
            LegendPosition::LowerLeft => SeriesLabelPosition::LowerLeft,
            LegendPosition::LowerRight => SeriesLabelPosition::LowerRight,
            _ => SeriesLabelPosition::UpperLeft,
        };
        chart
            .configure_series_labels()
            .position(position)
            .margin(m.ipx(10.0))
            .legend_area_size(m.ipx(34.0))
            .label_font(label_font)
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(170, 170, 170))
            .draw()
            .map_err(msg)?;
    }
    Ok(())
}

/// A list of pixel offsets.
type Pixels = Vec<(i32, i32)>;

/// Pixel offsets of a marker of radius `r`: the outline to fill and the outline to stroke
/// (either may be empty).
///
/// Every marker is made of one polygon and one path so that markers and legend samples have a
/// single element type whatever their kind; a cross is a single path that retraces half of its
/// first diagonal.
fn marker_shape(marker: Marker, r: i32) -> (Pixels, Pixels) {
    match marker {
        Marker::None => (Vec::new(), Vec::new()),
        Marker::Circle => {
            let fill = (0..16)
                .map(|k| {
                    let (sin, cos) = (f64::from(k) * std::f64::consts::PI / 8.0).sin_cos();
                    ((f64::from(r) * cos).round() as i32, (f64::from(r) * sin).round() as i32)
                })
                .collect();
            (fill, Vec::new())
        }
        Marker::Square => (Vec::new(), vec![(-r, -r), (r, -r), (r, r), (-r, r), (-r, -r)]),
        Marker::Triangle => {
            let h = (f64::from(r) * 1.25).round() as i32;
            (Vec::new(), vec![(0, -h), (h, r), (-h, r), (0, -h)])
        }
        Marker::Cross => (Vec::new(), vec![(-r, -r), (r, r), (0, 0), (-r, r), (r, -r)]),
    }
}

/// A polygon with the fill colour, or an invisible one when there is nothing to fill.
fn fill_element(points: Vec<(i32, i32)>, color: RGBColor) -> Polygon<(i32, i32)> {
    if points.is_empty() {
        Polygon::new(vec![(0, 0)], ShapeStyle::from(&TRANSPARENT).filled())
    } else {
        Polygon::new(points, color.filled())
    }
}

/// A path with the given style, or an invisible one when there is nothing to stroke.
fn path_element(points: Vec<(i32, i32)>, style: ShapeStyle) -> PathElement<(i32, i32)> {
    if points.len() < 2 {
        PathElement::new(vec![(0, 0)], ShapeStyle::from(&TRANSPARENT))
    } else {
        PathElement::new(points, style)
    }
}

/// The frame corner least crossed by the curves: each corner box (45 % × 40 % of the frame)
/// is scored by the number of curve samples inside it, preferring the upper corners on ties.
fn auto_legend_corner(p: &PreparedPanel) -> LegendPosition {
    let (xr, yr) = (p.x_range, p.y_range);
    let norm = |(x, y): (f64, f64)| ((x - xr.0) / (xr.1 - xr.0), (y - yr.0) / (yr.1 - yr.0));
    let mut samples: Vec<(f64, f64)> = Vec::new();
    for s in &p.series {
        samples.extend(s.markers.iter().copied().map(norm));
        for piece in &s.lines {
            for pair in piece.windows(2) {
                let (a, b) = (norm(pair[0]), norm(pair[1]));
                // Long segments are sampled along their length so that a straight line across
                // a corner counts even without a vertex there.
                for k in 0..=16 {
                    let t = f64::from(k) / 16.0;
                    samples.push((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
                }
            }
        }
    }
    let corners = [
        (LegendPosition::UpperLeft, (0.0, 0.45), (0.6, 1.0)),
        (LegendPosition::UpperRight, (0.55, 1.0), (0.6, 1.0)),
        (LegendPosition::LowerRight, (0.55, 1.0), (0.0, 0.4)),
        (LegendPosition::LowerLeft, (0.0, 0.45), (0.0, 0.4)),
    ];
    let count = |(x0, x1): (f64, f64), (y0, y1): (f64, f64)| {
        samples.iter().filter(|(x, y)| *x >= x0 && *x <= x1 && *y >= y0 && *y <= y1).count()
    };
    corners
        .iter()
        .map(|&(pos, xb, yb)| (count(xb, yb), pos))
        .min_by_key(|&(n, _)| n)
        .map_or(LegendPosition::UpperLeft, |(_, pos)| pos)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn panel(series: Vec<Series>) -> LinePanel {
        let mut p = LinePanel::new("Fig. T", Axis::log10("σ22 (MPa)"), Axis::linear("e (–)"));
        p.series = series;
        p
    }

    #[test]
    fn lines_break_at_skipped_points_and_are_clipped() {
        let pts = [Some((0.0, 0.0)), Some((2.0, 0.0)), None, Some((0.5, 0.5)), Some((0.6, 0.6))];
        let lines = clipped_lines(&pts, (0.0, 1.0), (0.0, 1.0));
        assert_eq!(lines, vec![vec![(0.0, 0.0), (1.0, 0.0)], vec![(0.5, 0.5), (0.6, 0.6)]]);
    }

    #[test]
    fn automatic_range_fits_the_points_inside_a_fixed_range() {
        let s = Series::new("a", vec![(1.0, 1.0), (10.0, 2.0), (100.0, 50.0)]);
        let mut p = panel(vec![s]);
        p.x = p.x.with_range(1.0, 10.0);
        let prepared = prepare_panel(&p, "t").unwrap();
        assert_eq!(prepared.x_range, (0.0, 1.0));
        assert!(
            (prepared.y_range.0 - 0.95).abs() < 1e-12 && (prepared.y_range.1 - 2.05).abs() < 1e-12
        );
    }

    #[test]
    fn isolated_points_of_a_line_are_kept_as_dots() {
        let pts =
            [Some((0.0, 0.0)), None, Some((1.0, 1.0)), None, Some((2.0, 2.0)), Some((3.0, 3.0))];
        assert_eq!(isolated_points(&pts), vec![(0.0, 0.0), (1.0, 1.0)]);
        let one = Series::new("first step", vec![(1.0, 1.0)]);
        let prepared = prepare_panel(&panel(vec![one]), "t").unwrap();
        assert_eq!(prepared.series[0].dots.len(), 1);
    }

    #[test]
    fn series_without_points_is_an_error_naming_it() {
        let fig = LineFigure::single(panel(vec![Series::new("loose", vec![])]));
        let err = fig.to_svg_string().unwrap_err();
        assert!(matches!(err, ReportError::InvalidData { .. }));
        assert!(err.to_string().contains("loose"), "{err}");
    }

    #[test]
    fn figure_with_nothing_drawable_is_an_error_naming_it() {
        // Every x is non-positive, so nothing can be shown on the log axis.
        let s = Series::new("dense", vec![(0.0, 1.0), (-1.0, 2.0), (f64::NAN, 3.0)]);
        let err = LineFigure::single(panel(vec![s])).to_svg_string().unwrap_err();
        assert!(matches!(err, ReportError::EmptyFigure { ref figure, .. } if figure == "Fig. T"));
        let err = LineFigure::grid("Fig. 7", 1, 3).to_svg_string().unwrap_err();
        assert!(matches!(err, ReportError::EmptyFigure { .. }));
    }

    #[test]
    fn mismatched_xy_and_overfull_grids_are_errors() {
        assert!(Series::from_xy("a", &[1.0, 2.0], &[1.0]).is_err());
        let s = Series::new("a", vec![(1.0, 1.0), (2.0, 2.0)]);
        let fig = LineFigure::grid("g", 1, 1).panel(panel(vec![s.clone()])).panel(panel(vec![s]));
        assert!(matches!(fig.to_svg_string(), Err(ReportError::InvalidData { .. })));
    }

    #[test]
    fn series_skipped_entirely_stays_in_the_legend() {
        let good = Series::new("good", vec![(1.0, 1.0), (10.0, 2.0)]);
        let bad = Series::new("bad", vec![(-1.0, 1.0)]);
        let svg = LineFigure::single(panel(vec![good, bad])).to_svg_string().unwrap();
        assert!(svg.contains("bad (nothing to draw)"));
    }

    #[test]
    fn legend_avoids_the_corner_the_curve_crosses() {
        // A rising diagonal crosses the lower left and upper right corners.
        let s = Series::new("rising", vec![(1.0, 0.0), (100.0, 1.0)]);
        let p = prepare_panel(&panel(vec![s]), "t").unwrap();
        assert_eq!(auto_legend_corner(&p), LegendPosition::UpperLeft);
        let s = Series::new("falling", vec![(1.0, 1.0), (100.0, 0.0)]);
        let p = prepare_panel(&panel(vec![s]), "t").unwrap();
        assert_eq!(auto_legend_corner(&p), LegendPosition::UpperRight);
    }
}
