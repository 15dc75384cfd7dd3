//! Grids of polar panels (the paper's Figs. 12–16): closed curves r(θ), θ in radians from the
//! 1-axis towards the 2-axis, drawn light to dark over their finite points, a negative r on the
//! opposite side. plotters has no polar layout, so this is the crate's one custom layout: each
//! panel is a square plotters chart, with rings at plotters' key points, spokes and labels.

use std::f64::consts::PI;
use std::path::Path;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::axis::{clip_polyline, tick_label};
use crate::error::{ReportError, Result};
use crate::files::FigureFiles;
use crate::render::{Drawing, check_grid, font, msg, panel_name};
use crate::style::ramp_colors;

/// One polar panel: a title and its curves, drawn light to dark in the given order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PolarPanel {
    title: String,
    curves: Vec<Vec<(f64, f64)>>,
    labels: Vec<Option<String>>,
    note: Option<String>,
}

impl PolarPanel {
    /// A panel without curves, titled e.g. `"1st loading, G ∈ [0, 0.025]"`.
    pub fn new(title: impl Into<String>) -> Self {
        Self { title: title.into(), ..Self::default() }
    }

    /// Marks the panel as deliberately empty (e.g. a strain window a stage never reaches),
    /// showing `text` in place of the plot; without a note a panel without curves is an error.
    pub fn note(self, text: impl Into<String>) -> Self {
        Self { note: Some(text.into()), ..self }
    }

    /// Adds the next curve, (θ in radians, r) over the full circle, darker than the previous.
    pub fn curve(mut self, points: impl Into<Vec<(f64, f64)>>) -> Self {
        self.curves.push(points.into());
        self.labels.push(None);
        self
    }

    /// Adds the next curve with a label (e.g. `"G = 0.05"`): a panel with labelled curves
    /// gets a key under its plot, each label in its curve's colour (the first and the last
    /// two when there are more than six).
    pub fn labelled_curve(
        mut self,
        label: impl Into<String>,
        points: impl Into<Vec<(f64, f64)>>,
    ) -> Self {
        self.curves.push(points.into());
        self.labels.push(Some(label.into()));
        self
    }
}

/// How the radial extent of the panels is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum RadialScale {
    /// The largest |r| of all panels for every panel, so that they can be compared by eye.
    #[default]
    Common,
    /// Each panel fitted to its own largest |r|.
    PerPanel,
    /// A fixed outer radius for every panel; curves beyond it are clipped.
    Fixed(f64),
}

/// A rows × cols grid of polar panels with an overall title, written as SVG and PNG.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PolarGrid {
    title: String,
    rows: usize,
    cols: usize,
    panels: Vec<PolarPanel>,
    radial_scale: RadialScale,
    radial_label: String,
    ramp_label: String,
    size: Option<(u32, u32)>,
}

impl PolarGrid {
    /// An empty grid with a common radial scale.
    pub fn new(title: impl Into<String>, rows: usize, cols: usize) -> Self {
        Self { title: title.into(), rows, cols, ..Self::default() }
    }

    /// Adds the next panel (row by row); cells beyond the last panel stay blank.
    pub fn panel(mut self, panel: PolarPanel) -> Self {
        self.panels.push(panel);
        self
    }

    /// Sets how the radial extent is chosen (by default, common to all panels).
    pub fn radial_scale(self, scale: RadialScale) -> Self {
        Self { radial_scale: scale, ..self }
    }

    /// Sets what r is, with its unit (e.g. `"U (J/m²)"`), shown under the title.
    pub fn radial_label(self, label: impl Into<String>) -> Self {
        Self { radial_label: label.into(), ..self }
    }

    /// Sets what the light-to-dark colour ramp means (e.g. `"G increasing"`), shown with a
    /// colour key at the bottom.
    pub fn ramp_label(self, label: impl Into<String>) -> Self {
        Self { ramp_label: label.into(), ..self }
    }

    /// Sets the image size in pixels (by default 360×360 a panel, plus the header and key,
    /// and at least 480 pixels wide so that the title has room).
    pub fn size(self, width: u32, height: u32) -> Self {
        Self { size: Some((width, height)), ..self }
    }

    crate::render::figure_writers!();

    fn prepare(&self) -> Result<PreparedGrid<'_>> {
        let (title, rows, cols) = (&self.title, self.rows, self.cols);
        check_grid(title, rows, cols, self.panels.len())?;
        let mut panels = Vec::with_capacity(self.panels.len());
        for (i, p) in self.panels.iter().enumerate() {
            let name = panel_name(title, i, &p.title);
            if let Some(j) = p.curves.iter().position(Vec::is_empty) {
                let what = format!("figure \"{name}\", curve {}", j + 1);
                return Err(ReportError::invalid(what, "the curve has no point"));
            }
            let finite = |&(t, r): &(f64, f64)| t.is_finite() && r.is_finite();
            let curves: Vec<Vec<(f64, f64)>> =
                p.curves.iter().map(|c| c.iter().copied().filter(finite).collect()).collect();
            if p.curves.is_empty() && p.note.is_none() {
                return Err(ReportError::empty(name, "the panel has no curve"));
            } else if !p.curves.is_empty() && curves.iter().all(Vec::is_empty) {
                return Err(ReportError::empty(name, "every point is non-finite"));
            }
            let r_max = curves.iter().flatten().fold(0.0f64, |m, (_, r)| m.max(r.abs()));
            let curves = curves.iter().map(|c| c.iter().map(|&(t, r)| cartesian(t, r)).collect());
            panels.push(PreparedPolar { panel: p, curves: curves.collect(), r_max, step: 1.0 });
        }
        if panels.iter().all(|p| p.panel.curves.is_empty()) {
            return Err(ReportError::empty(title, "every panel is a note without curves"));
        }
        let common = panels.iter().fold(0.0f64, |m, p| m.max(p.r_max));
        let drawable = |r: f64| r > 0.0 && (r * 1.04).is_finite();
        for p in &mut panels {
            (p.r_max, p.step) = match self.radial_scale {
                RadialScale::Common => outer_radius(common),
                RadialScale::PerPanel => outer_radius(p.r_max),
                RadialScale::Fixed(r) if drawable(r) => (r, ring_step(r)),
                RadialScale::Fixed(r) => (r, r),
            };
        }
        // A fixed scale must be a positive number, and data radii must leave room to draw.
        if let Some(r) = panels.iter().map(|p| p.r_max).find(|&r| !drawable(r)) {
            let reason = format!("radial scale {r} is not a positive number that can be drawn");
            return Err(ReportError::invalid(format!("figure \"{title}\""), reason));
        }
        let label = &self.radial_label;
        let subtitle =
            if label.is_empty() { String::new() } else { format!("radius: {label} — ") }
                + match self.radial_scale {
                    RadialScale::Common => "same radial scale in all panels",
                    RadialScale::PerPanel => "radial scale fitted to each panel",
                    RadialScale::Fixed(_) => "fixed radial scale",
                };
        Ok(PreparedGrid { grid: self, subtitle, panels })
    }
}

/// Maps the polar point (θ in radians, r) to Cartesian coordinates (r cos θ, r sin θ).
fn cartesian(theta: f64, r: f64) -> (f64, f64) {
    let (sin, cos) = theta.sin_cos();
    (r * cos, r * sin)
}

/// The distance between rings: the step of plotters' key points over [0, r] (up to 6 rings).
fn ring_step(r: f64) -> f64 {
    match RangedCoordf64::from(0.0..r).key_points(6)[..] {
        [a, b, ..] => b - a,
        _ => r,
    }
}

/// The outer radius for data reaching `r`, the next ring (a round value), and the ring step; a
/// field zero everywhere gets a unit scale, its curves at the centre as the data says.
fn outer_radius(r: f64) -> (f64, f64) {
    let r = if r > 0.0 && r.is_finite() { r } else { 1.0 };
    let step = ring_step(r);
    // The tolerance keeps data that sits exactly on a ring from adding a ring beyond it.
    ((r / step * (1.0 - 1e-12)).ceil().max(1.0) * step, step)
}

/// Height of the title and subtitle band at a panel size of 360 pixels.
const HEADER: f64 = 76.0;
/// Height of a panel's key of curve labels at a panel size of 360 pixels.
const PANEL_KEY: f64 = 40.0;

/// `text` broken at spaces into lines no wider than `width` pixels in `style` (a word wider
/// than the line stays whole); at most `max_lines`, the last one ending in `…` if cut.
fn wrap<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    style: &TextStyle,
    width: f64,
    max_lines: usize,
) -> Result<Vec<String>, String> {
    let fits = |t: &str| -> Result<bool, String> {
        Ok(f64::from(area.estimate_text_size(t, style).map_err(msg)?.0) <= width)
    };
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split(' ').filter(|w| !w.is_empty()) {
        let candidate = if line.is_empty() { word.to_owned() } else { format!("{line} {word}") };
        if line.is_empty() || fits(&candidate)? {
            line = candidate;
        } else {
            lines.push(std::mem::replace(&mut line, word.to_owned()));
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    if lines.len() > max_lines {
        lines.truncate(max_lines);
        let last = lines.last_mut().expect("max_lines >= 1");
        while !last.is_empty() && !fits(&format!("{last} …"))? {
            last.pop();
        }
        last.push_str(" …");
    }
    Ok(lines)
}

/// The largest font size up to `size` at which `text` fits `width` pixels (at least `min`).
fn fitting_font<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    size: f64,
    min: f64,
    width: f64,
) -> Result<TextStyle<'static>, String> {
    let w = f64::from(area.estimate_text_size(text, &font(size)).map_err(msg)?.0);
    Ok(font(if w > width { (size * width / w).max(min) } else { size }))
}

/// A panel with its curves in Cartesian coordinates, its outer radius and ring step.
struct PreparedPolar<'a> {
    panel: &'a PolarPanel,
    curves: Vec<Vec<(f64, f64)>>,
    r_max: f64,
    step: f64,
}

struct PreparedGrid<'a> {
    grid: &'a PolarGrid,
    subtitle: String,
    panels: Vec<PreparedPolar<'a>>,
}

/// Draws `text` with its anchor `(h, v)` at `at`.
fn text<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    style: &TextStyle,
    (h, v): (HPos, VPos),
    at: (f64, f64),
) -> Result<(), String> {
    area.draw_text(text, &style.pos(Pos::new(h, v)), (at.0 as i32, at.1 as i32)).map_err(msg)
}

impl Drawing for PreparedGrid<'_> {
    fn size(&self) -> (u32, u32) {
        let (g, key) = (self.grid, if self.grid.ramp_label.is_empty() { 0 } else { 44 });
        let keyed = self.panels.iter().any(|p| p.panel.labels.iter().any(Option::is_some));
        let cell_h = if keyed { 360 + PANEL_KEY as u32 } else { 360 };
        g.size.unwrap_or((
            (360 * g.cols as u32).max(480),
            cell_h * g.rows as u32 + HEADER as u32 + key,
        ))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let g = self.grid;
        let (w, h) = root.dim_in_pixel();
        // Sizes scale with the panels, so that an image keeps its look at any size.
        let keyed = self.panels.iter().any(|p| p.panel.labels.iter().any(Option::is_some));
        let key_h = if keyed { PANEL_KEY } else { 0.0 };
        let cell = (f64::from(w) / g.cols as f64)
            .min((f64::from(h) - HEADER) / g.rows as f64 - key_h)
            .min(f64::from(w) / g.cols as f64);
        let s = (cell.max(60.0) / 360.0).clamp(0.5, 3.0);
        let top = (HPos::Center, VPos::Top);
        // Titles shrink to the width of the image rather than run off its edges.
        let room = f64::from(w) - 16.0;
        let title_font = fitting_font(root, &g.title, (24.0 * s).max(16.0), 10.0, room)?;
        text(root, &g.title, &title_font, top, (f64::from(w) / 2.0, 10.0 * s))?;
        let sub_font = fitting_font(root, &self.subtitle, (15.0 * s).max(12.0), 9.0, room)?
            .color(&RGBColor(70, 70, 70));
        text(root, &self.subtitle, &sub_font, top, (f64::from(w) / 2.0, 46.0 * s))?;
        let (header, key) =
            ((HEADER * s) as u32, if g.ramp_label.is_empty() { 0 } else { (44.0 * s) as u32 });
        let (_, rest) = root.split_vertically(header);
        let (body, footer) = rest.split_vertically(h.saturating_sub(header + key));
        for (panel, area) in self.panels.iter().zip(&body.split_evenly((g.rows, g.cols))) {
            draw_panel(area, panel, s, key_h * s)?;
        }
        if key == 0 {
            return Ok(());
        }
        // The colour key: strokes from the lightest to the darkest colour, and their meaning.
        let (fw, fh) = footer.dim_in_pixel();
        let (n, seg, gap) = (10, (22.0 * s) as i32, (3.0 * s) as i32);
        let label = format!("light → dark: {}", g.ramp_label);
        let key_font = font((14.0 * s).max(12.0));
        let key_w = n * seg + (n - 1) * gap + (12.0 * s) as i32;
        let label_w = footer.estimate_text_size(&label, &key_font).map_err(msg)?.0 as i32;
        let x0 = (fw as i32 - key_w - label_w) / 2;
        let (y, stroke) = (fh as i32 / 2, (4.0 * s).round().max(2.0) as u32);
        for (i, c) in (0..).zip(ramp_colors(n as usize)) {
            let x = x0 + i * (seg + gap);
            let dash = PathElement::new(vec![(x, y), (x + seg, y)], c.stroke_width(stroke));
            footer.draw(&dash).map_err(msg)?;
        }
        let at = (f64::from(x0 + key_w), f64::from(y));
        text(&footer, &label, &key_font, (HPos::Left, VPos::Center), at)
    }
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &PreparedPolar,
    s: f64,
    key_h: f64,
) -> Result<(), String> {
    let (w, full_h) = area.dim_in_pixel();
    let (w, full_h) = (f64::from(w), f64::from(full_h));
    let h = full_h - key_h;
    let title_font = font((14.0 * s).max(12.0));
    let text_size = |t: &str, f: &TextStyle| area.estimate_text_size(t, f).map_err(msg);
    // A long title wraps onto up to three lines within the panel.
    let lines = wrap(area, &p.panel.title, &title_font, w - 12.0 * s, 3)?;
    let line_h = f64::from(text_size("Gg", &title_font)?.1) + 2.0 * s;
    let title_h = line_h * lines.len() as f64 + 8.0 * s;
    for (i, line) in lines.iter().enumerate() {
        let at = (w / 2.0, 4.0 * s + line_h * i as f64);
        text(area, line, &title_font, (HPos::Center, VPos::Top), at)?;
    }
    let grey = RGBColor(110, 110, 110);
    if let (Some(note), true) = (&p.panel.note, p.curves.is_empty()) {
        let note_font = font((13.0 * s).max(11.0)).color(&grey);
        return text(area, note, &note_font, (HPos::Center, VPos::Center), (w / 2.0, h / 2.0));
    }
    // The plot is the largest square below the title leaving room for the angle labels.
    let angle_font = font((11.0 * s).max(10.0)).color(&grey);
    let off = 4.0 * s;
    let (label_w, label_h) = text_size("180°", &angle_font)?;
    let (pad_x, pad_y) = (f64::from(label_w) + off + 2.0, f64::from(label_h) + off + 2.0);
    let radius_px = (w - 2.0 * pad_x).min(h - title_h - 2.0 * pad_y).max(10.0) / 2.0;
    let (cx, cy) = (w / 2.0, title_h + pad_y + radius_px);
    // The chart spans a little beyond the outer ring, and curves are clipped to it.
    let (r_max, lim, half) = (p.r_max, p.r_max * 1.04, radius_px * 1.04);
    let corner = ((cx - half) as i32, (cy - half) as i32);
    let square = area.clone().shrink(corner, ((2.0 * half) as u32, (2.0 * half) as u32));
    let mut chart =
        ChartBuilder::on(&square).build_cartesian_2d(-lim..lim, -lim..lim).map_err(msg)?;
    // Pixels per unit of r, as plotters maps the chart.
    let unit =
        f64::from(chart.backend_coord(&(lim, 0.0)).0 - chart.backend_coord(&(0.0, 0.0)).0) / lim;

    let grey_line = |v: u8| RGBColor(v, v, v).stroke_width(1);
    let (ring_style, frame_style) = (grey_line(205), grey_line(150));
    // Spokes every 45° give the eye the principal (0°, 90°) and diagonal directions.
    let end = |k: i32| cartesian(f64::from(k) * PI / 4.0, r_max);
    let spoke = |k: i32| PathElement::new([(0.0, 0.0), end(k)], ring_style);
    chart.draw_series((0..8).map(spoke)).map_err(msg)?;
    let rings: Vec<f64> = (1..=10)
        .map(|k| f64::from(k) * p.step)
        .take_while(|&r| r <= r_max * (1.0 + 1e-9))
        .collect();
    // The outer radius is drawn as the frame, whether or not it is a ring (fixed scales).
    let inner = rings.iter().filter(|&&r| (r - r_max).abs() > 1e-9 * r_max);
    let circles = inner.map(|&r| (r, ring_style)).chain([(r_max, frame_style)]);
    let circle =
        |(r, style): (f64, ShapeStyle)| Circle::new((0.0, 0.0), (r * unit).round() as i32, style);
    chart.draw_series(circles.map(circle)).map_err(msg)?;

    // Curves of two pixels at least (one-pixel bitmap lines come out dotted); a lone point dot.
    let stroke = (1.6 * s).round().max(2.0) as u32;
    for (curve, color) in p.curves.iter().zip(ramp_colors(p.curves.len())) {
        let closed: Vec<Option<(f64, f64)>> =
            curve.iter().chain(curve.first()).copied().map(Some).collect();
        for piece in clip_polyline(&closed, (-lim, lim), (-lim, lim)) {
            chart.draw_series(LineSeries::new(piece, color.stroke_width(stroke))).map_err(msg)?;
        }
        let dot =
            (curve.len() == 1).then(|| Circle::new(curve[0], stroke as i32 + 1, color.filled()));
        chart.draw_series(dot).map_err(msg)?;
    }

    // Ring values at 20°, where "8"-shaped fields leave room; every second one when many.
    let label_font = font((11.5 * s).max(10.0))
        .color(&RGBColor(90, 90, 90))
        .pos(Pos::new(HPos::Left, VPos::Bottom));
    let label = |&r: &f64| {
        let value = Text::new(tick_label(r, p.step, r_max), (2, 0), label_font.clone());
        EmptyElement::at(cartesian(20f64.to_radians(), r)) + value
    };
    let every = if rings.len() > 4 { 2 } else { 1 };
    chart.draw_series(rings.iter().rev().step_by(every).map(label)).map_err(msg)?;
    for (deg, anchor) in [
        (0, (HPos::Left, VPos::Center)),
        (90, (HPos::Center, VPos::Bottom)),
        (180, (HPos::Right, VPos::Center)),
        (270, (HPos::Center, VPos::Top)),
    ] {
        let (dx, dy) = cartesian(f64::from(deg).to_radians(), radius_px + off);
        text(area, &format!("{deg}°"), &angle_font, anchor, (cx + dx, cy - dy))?;
    }
    if key_h > 0.0 {
        draw_key(area, p, s, (w, full_h - key_h + 6.0 * s))?;
    }
    Ok(())
}

/// The key of a panel's labelled curves: a stroke in each curve's colour and its label, on
/// one line centred at `(w / 2, y)` (the first and the last two when there are more than six).
fn draw_key<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &PreparedPolar,
    s: f64,
    (w, y): (f64, f64),
) -> Result<(), String> {
    let colors = ramp_colors(p.curves.len());
    let all: Vec<(usize, &str)> = p
        .panel
        .labels
        .iter()
        .enumerate()
        .filter_map(|(i, l)| l.as_deref().map(|l| (i, l)))
        .collect();
    let shown: Vec<Option<(usize, &str)>> = if all.len() > 6 {
        vec![Some(all[0]), None, Some(all[all.len() - 2]), Some(all[all.len() - 1])]
    } else {
        all.iter().copied().map(Some).collect()
    };
    let key_font = font((11.5 * s).max(10.0));
    let (seg, gap) = (16.0 * s, 10.0 * s);
    let widths: Vec<f64> = shown
        .iter()
        .map(|e| {
            let t = e.map_or("…", |(_, l)| l);
            let tw = f64::from(area.estimate_text_size(t, &key_font).map_err(msg)?.0);
            Ok(if e.is_some() { seg + 4.0 * s + tw } else { tw })
        })
        .collect::<Result<_, String>>()?;
    let total = widths.iter().sum::<f64>() + gap * (widths.len().saturating_sub(1)) as f64;
    // A key wider than the panel is drawn smaller.
    let k = if total > w - 8.0 * s { (w - 8.0 * s) / total } else { 1.0 };
    let key_font = font(((11.5 * s).max(10.0) * k).max(7.0));
    let mut x = (w - total * k) / 2.0;
    let stroke = (1.6 * s).round().max(2.0) as u32;
    for (e, width) in shown.iter().zip(&widths) {
        match e {
            Some((i, label)) => {
                let y = y.round() as i32;
                let line = [(x as i32, y), ((x + seg * k) as i32, y)];
                area.draw(&PathElement::new(line, colors[*i].stroke_width(stroke))).map_err(msg)?;
                let at = (x + (seg + 4.0 * s) * k, f64::from(y));
                text(area, label, &key_font, (HPos::Left, VPos::Center), at)?;
            }
            None => text(area, "…", &key_font, (HPos::Left, VPos::Center), (x, y))?,
        }
        x += (width + gap) * k;
    }
    Ok(())
}
