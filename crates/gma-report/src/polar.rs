//! Grids of polar panels: closed curves r(θ) drawn as x = r cos θ, y = r sin θ, equal aspect.
//!
//! This is the layout of the paper's Figs. 12–16 (a 4×4 grid: loading stages in rows, strain
//! intervals in columns, about ten curves per panel coloured light to dark as the strain level
//! increases). θ is in radians, measured from the horizontal (1-) axis towards the vertical
//! (2-) axis; each curve is closed by joining its last point to its first.
//!
//! Points with a NaN or infinite θ or r are skipped and the curve is closed over the remaining
//! points. A negative r is drawn on the opposite side (x = r cos θ keeps its sign), and the
//! radial scale is set by |r|. A curve given without any point, or a panel without curves, is
//! an error; so is a panel in which filtering leaves nothing to draw.
//!
//! plotters has no polar layout, so this is the crate's one piece of custom layout: each panel
//! is a square plotters chart in Cartesian coordinates, with the rings, spokes and their labels
//! placed here; ring radii are plotters' key points.

use std::f64::consts::PI;
use std::path::Path;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::axis::{clip_polyline, tick_label};
use crate::error::{ReportError, Result};
use crate::files::FigureFiles;
use crate::render::{Drawing, check_grid, font, msg, panel_name, text_size};
use crate::style::ramp_colors;

/// Maps the polar point (θ in radians, r) to Cartesian coordinates (r cos θ, r sin θ).
fn cartesian(theta: f64, r: f64) -> (f64, f64) {
    let (sin, cos) = theta.sin_cos();
    (r * cos, r * sin)
}

/// One polar panel: a title and its curves, drawn light to dark in the given order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PolarPanel {
    /// The title above the panel, e.g. `"1st loading, G ∈ [0, 0.025]"`.
    pub title: String,
    /// The curves, each a list of (θ in radians, r) over the full circle.
    pub curves: Vec<Vec<(f64, f64)>>,
    /// Text shown in place of the plot when the panel has no curve on purpose (e.g. a strain
    /// window a stage never reaches). Without a note a panel without curves is an error.
    pub note: Option<String>,
}

impl PolarPanel {
    /// A panel without curves.
    pub fn new(title: impl Into<String>) -> Self {
        Self { title: title.into(), curves: Vec::new(), note: None }
    }

    /// Marks the panel as deliberately empty, explaining why in place of the plot.
    pub fn note(mut self, text: impl Into<String>) -> Self {
        self.note = Some(text.into());
        self
    }

    /// Adds the next curve (darker than the previous ones).
    pub fn curve(mut self, points: impl Into<Vec<(f64, f64)>>) -> Self {
        self.curves.push(points.into());
        self
    }
}

/// How the radial extent of the panels is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum RadialScale {
    /// One scale for every panel of the figure: the largest |r| of all, so that panels can be
    /// compared by eye.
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
    /// The overall title.
    pub title: String,
    /// Number of panel rows.
    pub rows: usize,
    /// Number of panel columns.
    pub cols: usize,
    /// The panels, row by row; cells beyond the last panel stay blank.
    pub panels: Vec<PolarPanel>,
    /// How the radial extent is chosen.
    pub radial_scale: RadialScale,
    /// What r is, with its unit, e.g. `"U (J/m²)"`; shown under the title.
    pub radial_label: String,
    /// What the light-to-dark ramp means, e.g. `"G increasing"`; shown with a colour key at the
    /// bottom when not empty.
    pub ramp_label: String,
    /// Image size in pixels; `None` gives 360×360 per panel plus the header and key.
    pub size: Option<(u32, u32)>,
}

impl PolarGrid {
    /// An empty grid with a common radial scale.
    pub fn new(title: impl Into<String>, rows: usize, cols: usize) -> Self {
        Self { title: title.into(), rows, cols, ..Self::default() }
    }

    /// Adds the next panel (row by row).
    pub fn panel(mut self, panel: PolarPanel) -> Self {
        self.panels.push(panel);
        self
    }

    /// Sets how the radial extent is chosen.
    pub fn radial_scale(mut self, scale: RadialScale) -> Self {
        self.radial_scale = scale;
        self
    }

    /// Sets what r is, with its unit.
    pub fn radial_label(mut self, label: impl Into<String>) -> Self {
        self.radial_label = label.into();
        self
    }

    /// Sets what the light-to-dark colour ramp means.
    pub fn ramp_label(mut self, label: impl Into<String>) -> Self {
        self.ramp_label = label.into();
        self
    }

    /// Sets the image size in pixels.
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = Some((width, height));
        self
    }

    crate::render::figure_writers!();

    fn prepare(&self) -> Result<PreparedGrid> {
        let (title, rows, cols) = (&self.title, self.rows, self.cols);
        check_grid(title, rows, cols, self.panels.len())?;
        if let RadialScale::Fixed(r) = self.radial_scale {
            if !(r.is_finite() && r > 0.0) {
                let reason = format!("fixed radial scale {r} is not a positive number");
                return Err(ReportError::invalid(format!("figure \"{title}\""), reason));
            }
        }
        let mut panels = Vec::with_capacity(self.panels.len());
        for (i, p) in self.panels.iter().enumerate() {
            let name = panel_name(title, i, &p.title);
            if let Some(j) = p.curves.iter().position(Vec::is_empty) {
                let what = format!("figure \"{name}\", curve {}", j + 1);
                return Err(ReportError::invalid(what, "the curve has no point"));
            }
            let finite = |c: &Vec<(f64, f64)>| -> Vec<(f64, f64)> {
                c.iter().copied().filter(|(t, r)| t.is_finite() && r.is_finite()).collect()
            };
            let kept: Vec<Vec<(f64, f64)>> = p.curves.iter().map(finite).collect();
            match (p.curves.is_empty(), &p.note) {
                (true, None) => return Err(ReportError::empty(name, "the panel has no curve")),
                (false, _) if kept.iter().all(Vec::is_empty) => {
                    return Err(ReportError::empty(name, "every point is non-finite"));
                }
                _ => {}
            }
            let r_max = kept.iter().flatten().fold(0.0f64, |m, (_, r)| m.max(r.abs()));
            let curves = kept.iter().map(|c| c.iter().map(|&(t, r)| cartesian(t, r)).collect());
            let note = p.note.clone().filter(|_| p.curves.is_empty());
            let (title, curves) = (p.title.clone(), curves.collect());
            panels.push(PreparedPolar { title, curves, r_max, step: 1.0, note });
        }
        if panels.iter().all(|p| p.note.is_some()) {
            return Err(ReportError::empty(title, "every panel is a note without curves"));
        }
        let common = panels.iter().fold(0.0f64, |m, p| m.max(p.r_max));
        for p in &mut panels {
            (p.r_max, p.step) = match self.radial_scale {
                RadialScale::Common => outer_radius(common),
                RadialScale::PerPanel => outer_radius(p.r_max),
                RadialScale::Fixed(r) => (r, ring_step(r)),
            };
        }
        let scale_note = match self.radial_scale {
            RadialScale::Common => "same radial scale in all panels",
            RadialScale::PerPanel => "radial scale fitted to each panel",
            RadialScale::Fixed(_) => "fixed radial scale",
        };
        let subtitle = match self.radial_label.as_str() {
            "" => scale_note.to_owned(),
            label => format!("radius: {label} — {scale_note}"),
        };
        let key_h = if self.ramp_label.is_empty() { 0 } else { 44 };
        let size = (360 * cols as u32, 360 * rows as u32 + HEADER_HEIGHT as u32 + key_h);
        let (title, ramp_label) = (title.clone(), self.ramp_label.clone());
        let size = self.size.unwrap_or(size);
        Ok(PreparedGrid { title, subtitle, ramp_label, rows, cols, panels, size })
    }
}

/// The distance between rings: the step of plotters' key points over [0, r], which gives
/// about four rings (1, 2 or 5 times a power of ten).
fn ring_step(r: f64) -> f64 {
    match RangedCoordf64::from(0.0..r).key_points(6)[..] {
        [a, b, ..] => b - a,
        _ => r,
    }
}

/// The outer radius for data reaching `r`, and its ring step: the next ring, so that the
/// outermost ring is a labelled round value. A field that is zero everywhere gets a unit
/// scale; its curves then sit at the centre, which is what the data says.
fn outer_radius(r: f64) -> (f64, f64) {
    if !(r > 0.0 && r.is_finite()) {
        return (1.0, ring_step(1.0));
    }
    let step = ring_step(r);
    // The tolerance keeps data that sits exactly on a ring from adding a ring beyond it.
    ((r / step * (1.0 - 1e-12)).ceil().max(1.0) * step, step)
}

/// Height of the title and subtitle band at a panel size of 360 pixels.
const HEADER_HEIGHT: f64 = 76.0;

struct PreparedPolar {
    title: String,
    /// Curves already mapped to Cartesian coordinates.
    curves: Vec<Vec<(f64, f64)>>,
    /// Outer radius of the panel, and the distance between its rings.
    r_max: f64,
    step: f64,
    /// The text of a deliberately empty panel.
    note: Option<String>,
}

struct PreparedGrid {
    title: String,
    subtitle: String,
    ramp_label: String,
    rows: usize,
    cols: usize,
    panels: Vec<PreparedPolar>,
    size: (u32, u32),
}

impl Drawing for PreparedGrid {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (w, h) = root.dim_in_pixel();
        // Sizes scale with the panel size so that a smaller or larger image keeps its look.
        let cell = (f64::from(w) / self.cols as f64)
            .min((f64::from(h) - HEADER_HEIGHT) / self.rows as f64)
            .max(60.0);
        let s = (cell / 360.0).clamp(0.5, 3.0);
        let header = (HEADER_HEIGHT * s) as u32;
        let key = if self.ramp_label.is_empty() { 0 } else { (44.0 * s) as u32 };
        let centered = Pos::new(HPos::Center, VPos::Top);
        let title_font = font((24.0 * s).max(16.0)).pos(centered);
        root.draw_text(&self.title, &title_font, (w as i32 / 2, (10.0 * s) as i32)).map_err(msg)?;
        let sub_font = font((15.0 * s).max(12.0)).color(&RGBColor(70, 70, 70)).pos(centered);
        root.draw_text(&self.subtitle, &sub_font, (w as i32 / 2, (46.0 * s) as i32))
            .map_err(msg)?;
        let (_, rest) = root.split_vertically(header);
        let (body, footer) = rest.split_vertically(h.saturating_sub(header + key));
        for (panel, area) in self.panels.iter().zip(&body.split_evenly((self.rows, self.cols))) {
            draw_polar_panel(area, panel, s)?;
        }
        if key > 0 {
            draw_ramp_key(&footer, &self.ramp_label, s)?;
        }
        Ok(())
    }
}

fn draw_polar_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &PreparedPolar,
    s: f64,
) -> Result<(), String> {
    let (w, h) = area.dim_in_pixel();
    let (w, h) = (f64::from(w), f64::from(h));
    let title_font = font((14.0 * s).max(12.0));
    let title_h = f64::from(text_size(area, "Gg", &title_font)?.1) + 10.0 * s;
    let top = title_font.pos(Pos::new(HPos::Center, VPos::Top));
    area.draw_text(&p.title, &top, ((w / 2.0) as i32, (4.0 * s) as i32)).map_err(msg)?;
    let grey = RGBColor(110, 110, 110);
    if let Some(note) = &p.note {
        let note_font =
            font((13.0 * s).max(11.0)).color(&grey).pos(Pos::new(HPos::Center, VPos::Center));
        return area.draw_text(note, &note_font, ((w / 2.0) as i32, (h / 2.0) as i32)).map_err(msg);
    }
    // The plot is the largest centred square below the title that leaves room for the angle
    // labels around the outer ring, so that they never spill into the next panel.
    let angle_font = font((11.0 * s).max(10.0)).color(&grey);
    let off = 4.0 * s;
    let (label_w, label_h) = text_size(area, "180°", &angle_font)?;
    let pad_x = f64::from(label_w) + off + 2.0;
    let pad_y = f64::from(label_h) + off + 2.0;
    let radius_px = (w - 2.0 * pad_x).min(h - title_h - 2.0 * pad_y).max(10.0) / 2.0;
    let (cx, cy) = (w / 2.0, title_h + pad_y + radius_px);
    // Curves are clipped a little outside the outer ring (only a fixed scale can exceed it);
    // the chart spans that square.
    let (r_max, lim) = (p.r_max, p.r_max * 1.04);
    let half = radius_px * 1.04;
    let square = area.clone().shrink(
        ((cx - half) as i32, (cy - half) as i32),
        ((2.0 * half) as u32, (2.0 * half) as u32),
    );
    let mut chart =
        ChartBuilder::on(&square).build_cartesian_2d(-lim..lim, -lim..lim).map_err(msg)?;
    // Pixels per unit of r, as plotters maps the chart.
    let unit =
        f64::from(chart.backend_coord(&(lim, 0.0)).0 - chart.backend_coord(&(0.0, 0.0)).0) / lim;
    let px = |r: f64| (r * unit).round() as i32;

    let ring_style = RGBColor(205, 205, 205).stroke_width(1);
    let frame_style = RGBColor(150, 150, 150).stroke_width(1);
    // Spokes every 45° give the eye the principal (0°, 90°) and diagonal directions.
    let spoke = |k: i32| {
        PathElement::new(vec![(0.0, 0.0), cartesian(f64::from(k) * PI / 4.0, r_max)], ring_style)
    };
    chart.draw_series((0..8).map(spoke)).map_err(msg)?;
    let rings: Vec<f64> =
        (1..).map(|k| f64::from(k) * p.step).take_while(|&r| r <= r_max * (1.0 + 1e-9)).collect();
    let on_frame = |r: f64| (r - r_max).abs() <= 1e-9 * r_max;
    let ring = |r: f64, style| Circle::new((0.0, 0.0), px(r), style);
    chart
        .draw_series(
            rings.iter().map(|&r| ring(r, if on_frame(r) { frame_style } else { ring_style })),
        )
        .map_err(msg)?;
    // The frame ring at r_max shows the panel's extent when it is not itself a ring (fixed
    // scales).
    if !rings.last().is_some_and(|&r| on_frame(r)) {
        chart.draw_series([ring(r_max, frame_style)]).map_err(msg)?;
    }

    // Curves: closed, clipped, and coloured light to dark in order. Two pixels at least:
    // plotters' one-pixel bitmap lines come out dotted.
    let stroke = (1.6 * s).round().max(2.0) as u32;
    for (curve, color) in p.curves.iter().zip(ramp_colors(p.curves.len())) {
        let closed: Vec<Option<(f64, f64)>> =
            curve.iter().chain(curve.first()).copied().map(Some).collect();
        for piece in clip_polyline(&closed, (-lim, lim), (-lim, lim)) {
            chart.draw_series(LineSeries::new(piece, color.stroke_width(stroke))).map_err(msg)?;
        }
        if let [only] = curve[..] {
            // A single point would otherwise be invisible.
            chart
                .draw_series([Circle::new(only, stroke as i32 + 1, color.filled())])
                .map_err(msg)?;
        }
    }

    // Ring values along the 20° direction, where "8"-shaped fields along 90° leave room.
    // Every ring is labelled when there are few; otherwise every second one from the outside,
    // so that labels never crowd near the centre.
    let label_font = font((11.5 * s).max(10.0))
        .color(&RGBColor(90, 90, 90))
        .pos(Pos::new(HPos::Left, VPos::Bottom));
    let every = if rings.len() > 4 { 2 } else { 1 };
    let label = |r: f64| {
        let text = tick_label(r, p.step, r_max);
        EmptyElement::at(cartesian(20f64.to_radians(), r))
            + Text::new(text, (2, 0), label_font.clone())
    };
    chart.draw_series(rings.iter().rev().step_by(every).map(|&r| label(r))).map_err(msg)?;
    for (deg, hpos, vpos) in [
        (0, HPos::Left, VPos::Center),
        (90, HPos::Center, VPos::Bottom),
        (180, HPos::Right, VPos::Center),
        (270, HPos::Center, VPos::Top),
    ] {
        let (dx, dy) = cartesian(f64::from(deg).to_radians(), radius_px + off);
        let at = ((cx + dx) as i32, (cy - dy) as i32);
        area.draw_text(&format!("{deg}°"), &angle_font.pos(Pos::new(hpos, vpos)), at)
            .map_err(msg)?;
    }
    Ok(())
}

/// The colour key: a row of short strokes from the lightest to the darkest curve colour,
/// followed by what the ramp means.
fn draw_ramp_key<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    label: &str,
    s: f64,
) -> Result<(), String> {
    let (w, h) = area.dim_in_pixel();
    let (n, seg, gap) = (10, (22.0 * s) as i32, (3.0 * s) as i32);
    let key_w = n * seg + (n - 1) * gap;
    let text = format!("light → dark: {label}");
    let text_font = font((14.0 * s).max(12.0));
    let (tw, _) = text_size(area, &text, &text_font)?;
    let x0 = (w as i32 - (key_w + (12.0 * s) as i32 + tw as i32)) / 2;
    let y = h as i32 / 2;
    let stroke = (4.0 * s).round().max(2.0) as u32;
    for (i, c) in ramp_colors(n as usize).into_iter().enumerate() {
        let x = x0 + i as i32 * (seg + gap);
        area.draw(&PathElement::new(vec![(x, y), (x + seg, y)], c.stroke_width(stroke)))
            .map_err(msg)?;
    }
    let at = (x0 + key_w + (12.0 * s) as i32, y);
    area.draw_text(&text, &text_font.pos(Pos::new(HPos::Left, VPos::Center)), at).map_err(msg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polar_points_map_to_cartesian() {
        let close =
            |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12;
        assert!(close(cartesian(0.0, 2.0), (2.0, 0.0)));
        assert!(close(cartesian(PI / 2.0, 2.0), (0.0, 2.0)));
        assert!(close(cartesian(3.0 * PI / 2.0, 3.0), (0.0, -3.0)));
        assert!(close(cartesian(PI / 4.0, 2f64.sqrt()), (1.0, 1.0)));
        // A negative radius points the other way.
        assert!(close(cartesian(0.0, -1.0), (-1.0, 0.0)));
    }

    fn eight(n: usize, a: f64, b: f64) -> Vec<(f64, f64)> {
        (0..n)
            .map(|k| 2.0 * PI * k as f64 / n as f64)
            .map(|t| (t, a + b * t.sin().powi(2)))
            .collect()
    }

    #[test]
    fn a_noted_panel_may_be_empty_but_not_every_panel() {
        let grid = PolarGrid::new("t", 1, 2)
            .panel(PolarPanel::new("a").note("not reached"))
            .panel(PolarPanel::new("b").curve(eight(72, 1.0, 1.0)));
        let p = grid.prepare().unwrap();
        assert!(p.panels[0].curves.is_empty());
        assert!((p.panels[1].r_max - 2.0).abs() < 1e-12, "the note does not set the scale");
        assert!(grid.to_svg_string().unwrap().contains("not reached"));
        let only_notes = PolarGrid::new("t", 1, 1).panel(PolarPanel::new("a").note("n"));
        assert!(matches!(only_notes.prepare().err().unwrap(), ReportError::EmptyFigure { .. }));
    }

    #[test]
    fn common_scale_is_the_largest_radius_of_all_panels() {
        let grid = PolarGrid::new("t", 1, 2)
            .panel(PolarPanel::new("a").curve(eight(72, 1.0, 1.0)))
            .panel(PolarPanel::new("b").curve(eight(72, 1.0, 4.0)));
        let p = grid.prepare().unwrap();
        assert!((p.panels[0].r_max - 5.0).abs() < 1e-12 && (p.panels[1].r_max - 5.0).abs() < 1e-12);
        let p = grid.radial_scale(RadialScale::PerPanel).prepare().unwrap();
        assert!((p.panels[0].r_max - 2.0).abs() < 1e-12);
    }

    #[test]
    fn empty_curves_panels_and_grids_are_errors() {
        let g = PolarGrid::new("Fig. 12", 1, 1).panel(PolarPanel::new("a").curve(vec![]));
        let err = g.prepare().err().unwrap();
        assert!(matches!(err, ReportError::InvalidData { .. }), "{err}");
        let g = PolarGrid::new("Fig. 12", 1, 1).panel(PolarPanel::new("a"));
        assert!(matches!(g.prepare().err().unwrap(), ReportError::EmptyFigure { .. }));
        let g = PolarGrid::new("Fig. 12", 1, 1)
            .panel(PolarPanel::new("a").curve(vec![(f64::NAN, 1.0), (0.0, f64::INFINITY)]));
        let err = g.prepare().err().unwrap();
        assert!(err.to_string().contains("Fig. 12"), "{err}");
        assert!(matches!(err, ReportError::EmptyFigure { .. }));
        assert!(PolarGrid::new("Fig. 12", 2, 2).prepare().is_err());
        let g = PolarGrid::new("Fig. 12", 1, 1).radial_scale(RadialScale::Fixed(f64::NAN));
        assert!(g.panel(PolarPanel::new("a").curve(eight(4, 1.0, 1.0))).prepare().is_err());
    }

    #[test]
    fn outer_radius_is_rounded_up_to_a_ring() {
        assert_eq!(outer_radius(1.0).0, 1.0);
        assert!((outer_radius(1.44).0 - 1.5).abs() < 1e-12);
        assert!((outer_radius(3.3e5).0 - 4e5).abs() < 1e-6);
        assert!((outer_radius(5.0).1 - 1.0).abs() < 1e-12);
        assert_eq!(outer_radius(0.0).0, 1.0);
        // Ring labels use the digits of the step.
        assert_eq!(tick_label(0.5, ring_step(1.44), 1.5), "0.5");
        assert_eq!(tick_label(2e5, ring_step(3.3e5), 4e5), "2e5");
    }
}
