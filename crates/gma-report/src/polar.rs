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

use std::f64::consts::PI;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::axis::{clip_segment, format_tick, nice_step};
use crate::error::{ReportError, Result};
use crate::files::FigureFiles;
use crate::render::{self, Drawing, font, msg, text_size};
use crate::style::ramp_colors;

/// Maps the polar point (θ in radians, r) to Cartesian coordinates (r cos θ, r sin θ).
pub fn polar_to_cartesian(theta: f64, r: f64) -> (f64, f64) {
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
#[derive(Debug, Clone, PartialEq)]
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
        Self {
            title: title.into(),
            rows,
            cols,
            panels: Vec::new(),
            radial_scale: RadialScale::Common,
            radial_label: String::new(),
            ramp_label: String::new(),
            size: None,
        }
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
    /// As [`PolarGrid::write`].
    pub fn write_svg(&self, path: impl AsRef<Path>) -> Result<()> {
        render::write_svg(&self.prepare()?, path.as_ref())
    }

    /// Writes the PNG image only.
    ///
    /// # Errors
    /// As [`PolarGrid::write`].
    pub fn write_png(&self, path: impl AsRef<Path>) -> Result<()> {
        render::write_png(&self.prepare()?, path.as_ref())
    }

    /// The SVG document as a string.
    ///
    /// # Errors
    /// As [`PolarGrid::write`].
    pub fn to_svg_string(&self) -> Result<String> {
        render::svg_string(&self.prepare()?, Path::new("<memory>"))
    }

    fn prepare(&self) -> Result<PreparedGrid> {
        let what = || format!("figure \"{}\"", self.title);
        if self.rows == 0 || self.cols == 0 {
            return Err(ReportError::invalid(
                what(),
                format!("a {}×{} grid has no cell", self.rows, self.cols),
            ));
        }
        if self.panels.is_empty() {
            return Err(ReportError::EmptyFigure {
                figure: self.title.clone(),
                reason: "it has no panel".into(),
            });
        }
        if self.panels.len() > self.rows * self.cols {
            return Err(ReportError::invalid(
                what(),
                format!(
                    "{} panels do not fit a {}×{} grid",
                    self.panels.len(),
                    self.rows,
                    self.cols
                ),
            ));
        }
        if let RadialScale::Fixed(r) = self.radial_scale {
            if !(r.is_finite() && r > 0.0) {
                return Err(ReportError::invalid(
                    what(),
                    format!("fixed radial scale {r} is not a positive number"),
                ));
            }
        }
        let mut panels = Vec::with_capacity(self.panels.len());
        for (i, p) in self.panels.iter().enumerate() {
            let name = if p.title.is_empty() {
                format!("{}, panel {}", self.title, i + 1)
            } else {
                format!("{}, panel {}", self.title, p.title)
            };
            if p.curves.is_empty() {
                if let Some(note) = &p.note {
                    panels.push(PreparedPolar {
                        title: p.title.clone(),
                        curves: Vec::new(),
                        r_max: 0.0,
                        note: Some(note.clone()),
                    });
                    continue;
                }
                return Err(ReportError::EmptyFigure {
                    figure: name,
                    reason: "the panel has no curve".into(),
                });
            }
            let mut curves = Vec::with_capacity(p.curves.len());
            for (j, c) in p.curves.iter().enumerate() {
                if c.is_empty() {
                    return Err(ReportError::invalid(
                        format!("figure \"{name}\", curve {}", j + 1),
                        "the curve has no point",
                    ));
                }
                let pts: Vec<(f64, f64)> = c
                    .iter()
                    .filter(|(t, r)| t.is_finite() && r.is_finite())
                    .map(|&(t, r)| polar_to_cartesian(t, r))
                    .collect();
                curves.push(pts);
            }
            if curves.iter().all(Vec::is_empty) {
                return Err(ReportError::EmptyFigure {
                    figure: name,
                    reason: "every point is non-finite".into(),
                });
            }
            let r_max = p
                .curves
                .iter()
                .flatten()
                .filter(|(t, r)| t.is_finite() && r.is_finite())
                .fold(0.0f64, |m, (_, r)| m.max(r.abs()));
            panels.push(PreparedPolar { title: p.title.clone(), curves, r_max, note: None });
        }
        if panels.iter().all(|p| p.note.is_some()) {
            return Err(ReportError::EmptyFigure {
                figure: self.title.clone(),
                reason: "every panel is a note without curves".into(),
            });
        }
        let common = panels.iter().fold(0.0f64, |m, p| m.max(p.r_max));
        for p in &mut panels {
            p.r_max = match self.radial_scale {
                RadialScale::Common => round_up_to_ring(common),
                RadialScale::PerPanel => round_up_to_ring(p.r_max),
                RadialScale::Fixed(r) => r,
            };
        }
        let scale_note = match self.radial_scale {
            RadialScale::Common => "same radial scale in all panels",
            RadialScale::PerPanel => "radial scale fitted to each panel",
            RadialScale::Fixed(_) => "fixed radial scale",
        };
        let subtitle = if self.radial_label.is_empty() {
            scale_note.to_owned()
        } else {
            format!("radius: {} — {scale_note}", self.radial_label)
        };
        let key_h = if self.ramp_label.is_empty() { 0 } else { 44 };
        let size = self.size.unwrap_or((
            360 * self.cols as u32,
            360 * self.rows as u32 + HEADER_HEIGHT as u32 + key_h,
        ));
        Ok(PreparedGrid {
            title: self.title.clone(),
            subtitle,
            ramp_label: self.ramp_label.clone(),
            rows: self.rows,
            cols: self.cols,
            panels,
            size,
        })
    }
}

/// Rings are drawn at multiples of this step, about four of them inside `r_max`.
fn ring_step(r_max: f64) -> f64 {
    nice_step(r_max, 4)
}

/// The outer radius for data reaching `r`: the next ring, so that the outermost ring is a
/// labelled round value. A field that is zero everywhere gets a unit scale; its curves then
/// sit at the centre, which is what the data says.
fn round_up_to_ring(r: f64) -> f64 {
    if !(r > 0.0 && r.is_finite()) {
        return 1.0;
    }
    let step = ring_step(r);
    // The tolerance keeps data that sits exactly on a ring from adding a ring beyond it.
    (r / step * (1.0 - 1e-12)).ceil().max(1.0) * step
}

/// Height of the title and subtitle band at a panel size of 360 pixels.
const HEADER_HEIGHT: f64 = 76.0;

struct PreparedPolar {
    title: String,
    /// Curves already mapped to Cartesian coordinates.
    curves: Vec<Vec<(f64, f64)>>,
    /// Outer radius of the panel.
    r_max: f64,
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
        root.draw_text(
            &self.title,
            &font((24.0 * s).max(16.0)).pos(centered),
            (w as i32 / 2, (10.0 * s) as i32),
        )
        .map_err(msg)?;
        root.draw_text(
            &self.subtitle,
            &font((15.0 * s).max(12.0)).color(&RGBColor(70, 70, 70)).pos(centered),
            (w as i32 / 2, (46.0 * s) as i32),
        )
        .map_err(msg)?;
        let (_, rest) = root.split_vertically(header);
        let (body, footer) = rest.split_vertically(h.saturating_sub(header + key));
        let cells = body.split_evenly((self.rows, self.cols));
        for (panel, area) in self.panels.iter().zip(&cells) {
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
    let title_font = font((14.0 * s).max(12.0));
    let title_h = f64::from(text_size(area, "Gg", &title_font)?.1) + 10.0 * s;
    area.draw_text(
        &p.title,
        &title_font.pos(Pos::new(HPos::Center, VPos::Top)),
        (w as i32 / 2, (4.0 * s) as i32),
    )
    .map_err(msg)?;
    if let Some(note) = &p.note {
        let note_font = font((13.0 * s).max(11.0)).color(&RGBColor(110, 110, 110));
        area.draw_text(
            note,
            &note_font.pos(Pos::new(HPos::Center, VPos::Center)),
            (w as i32 / 2, h as i32 / 2),
        )
        .map_err(msg)?;
        return Ok(());
    }
    // The plot is the largest centred square below the title that leaves room for the angle
    // labels around the outer ring, so that they never spill into the next panel.
    let angle_font = font((11.0 * s).max(10.0)).color(&RGBColor(110, 110, 110));
    let off = 4.0 * s;
    let (label_w, label_h) = text_size(area, "180°", &angle_font)?;
    let pad_x = f64::from(label_w) + off + 2.0;
    let pad_y = f64::from(label_h) + off + 2.0;
    let side = (f64::from(w) - 2.0 * pad_x).min(f64::from(h) - title_h - 2.0 * pad_y).max(10.0);
    let radius_px = side / 2.0;
    let cx = f64::from(w) / 2.0;
    let cy = title_h + pad_y + radius_px;
    let r_max = p.r_max;
    let to_px = |(x, y): (f64, f64)| {
        ((cx + x / r_max * radius_px).round() as i32, (cy - y / r_max * radius_px).round() as i32)
    };

    let grid_color = RGBColor(205, 205, 205);
    let ring_style = grid_color.stroke_width(1);
    let frame_style = RGBColor(150, 150, 150).stroke_width(1);
    // Spokes every 45° give the eye the principal (0°, 90°) and diagonal directions.
    for k in 0..8 {
        let end = polar_to_cartesian(f64::from(k) * PI / 4.0, r_max);
        area.draw(&PathElement::new(vec![to_px((0.0, 0.0)), to_px(end)], ring_style))
            .map_err(msg)?;
    }
    let step = ring_step(r_max);
    let rings: Vec<f64> =
        (1..).map(|k| f64::from(k) * step).take_while(|&r| r <= r_max * (1.0 + 1e-9)).collect();
    let centre_px = to_px((0.0, 0.0));
    for &r in &rings {
        let style = if (r - r_max).abs() <= 1e-9 * r_max { frame_style } else { ring_style };
        area.draw(&Circle::new(centre_px, (r / r_max * radius_px).round() as i32, style))
            .map_err(msg)?;
    }
    // The frame ring at r_max shows the panel's extent when it is not itself a ring (fixed
    // scales).
    if rings.last().is_none_or(|&r| (r - r_max).abs() > 1e-9 * r_max) {
        area.draw(&Circle::new(centre_px, radius_px.round() as i32, frame_style)).map_err(msg)?;
    }

    // Curves: clipped to the square of the panel (only a fixed scale can exceed it), closed,
    // and coloured light to dark in order.
    let colors = ramp_colors(p.curves.len());
    // Two pixels at least: plotters' one-pixel bitmap lines come out dotted.
    let stroke = (1.6 * s).round().max(2.0) as u32;
    let lim = (-r_max * 1.04, r_max * 1.04);
    for (curve, color) in p.curves.iter().zip(&colors) {
        if curve.is_empty() {
            continue;
        }
        let style = color.to_plotters().stroke_width(stroke);
        let mut closed = curve.clone();
        closed.push(curve[0]);
        for piece in clip_closed(&closed, lim) {
            let px: Vec<(i32, i32)> = piece.into_iter().map(to_px).collect();
            area.draw(&PathElement::new(px, style)).map_err(msg)?;
        }
        if curve.len() == 1 {
            // A single point would otherwise be invisible.
            area.draw(&Circle::new(
                to_px(curve[0]),
                stroke as i32 + 1,
                color.to_plotters().filled(),
            ))
            .map_err(msg)?;
        }
    }

    // Ring values along the 20° direction, where "8"-shaped fields along 90° leave room.
    let label_font = font((11.5 * s).max(10.0)).color(&RGBColor(90, 90, 90));
    // Every ring is labelled when there are few; otherwise every second one from the outside,
    // so that labels never crowd near the centre.
    let every = if rings.len() > 4 { 2 } else { 1 };
    for &r in rings.iter().rev().step_by(every) {
        let (x, y) = to_px(polar_to_cartesian(20f64.to_radians(), r));
        let text = format_tick(r, step, r_max);
        area.draw_text(&text, &label_font.pos(Pos::new(HPos::Left, VPos::Bottom)), (x + 2, y))
            .map_err(msg)?;
    }
    for (deg, hpos, vpos) in [
        (0, HPos::Left, VPos::Center),
        (90, HPos::Center, VPos::Bottom),
        (180, HPos::Right, VPos::Center),
        (270, HPos::Center, VPos::Top),
    ] {
        let (dx, dy) = polar_to_cartesian(f64::from(deg).to_radians(), 1.0);
        let pos = ((cx + dx * (radius_px + off)) as i32, (cy - dy * (radius_px + off)) as i32);
        area.draw_text(&format!("{deg}°"), &angle_font.pos(Pos::new(hpos, vpos)), pos)
            .map_err(msg)?;
    }
    Ok(())
}

/// Clips a polyline to the square `lim × lim`, returning its visible pieces.
fn clip_closed(points: &[(f64, f64)], lim: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for pair in points.windows(2) {
        match clip_segment(pair[0], pair[1], lim, lim) {
            Some((a, b)) => {
                if current.last() != Some(&a) {
                    if current.len() >= 2 {
                        out.push(std::mem::take(&mut current));
                    }
                    current.clear();
                    current.push(a);
                }
                current.push(b);
            }
            None => {
                if current.len() >= 2 {
                    out.push(std::mem::take(&mut current));
                }
                current.clear();
            }
        }
    }
    if current.len() >= 2 {
        out.push(current);
    }
    out
}

/// The colour key: a row of short strokes from the lightest to the darkest curve colour,
/// followed by what the ramp means.
fn draw_ramp_key<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    label: &str,
    s: f64,
) -> Result<(), String> {
    let (w, h) = area.dim_in_pixel();
    let n = 10;
    let seg = (22.0 * s) as i32;
    let gap = (3.0 * s) as i32;
    let key_w = n * seg + (n - 1) * gap;
    let text = format!("light → dark: {label}");
    let text_font = font((14.0 * s).max(12.0));
    let (tw, _) = text_size(area, &text, &text_font)?;
    let total = key_w + (12.0 * s) as i32 + tw as i32;
    let x0 = (w as i32 - total) / 2;
    let y = h as i32 / 2;
    let stroke = (4.0 * s).round().max(2.0) as u32;
    for (i, c) in ramp_colors(n as usize).iter().enumerate() {
        let x = x0 + i as i32 * (seg + gap);
        area.draw(&PathElement::new(
            vec![(x, y), (x + seg, y)],
            c.to_plotters().stroke_width(stroke),
        ))
        .map_err(msg)?;
    }
    area.draw_text(
        &text,
        &text_font.pos(Pos::new(HPos::Left, VPos::Center)),
        (x0 + key_w + (12.0 * s) as i32, y),
    )
    .map_err(msg)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: (f64, f64), b: (f64, f64)) -> bool {
        (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12
    }

    #[test]
    fn polar_points_map_to_cartesian() {
        assert!(close(polar_to_cartesian(0.0, 2.0), (2.0, 0.0)));
        assert!(close(polar_to_cartesian(PI / 2.0, 2.0), (0.0, 2.0)));
        assert!(close(polar_to_cartesian(PI, 1.0), (-1.0, 0.0)));
        assert!(close(polar_to_cartesian(3.0 * PI / 2.0, 3.0), (0.0, -3.0)));
        assert!(close(polar_to_cartesian(PI / 4.0, 2f64.sqrt()), (1.0, 1.0)));
        // A negative radius points the other way.
        assert!(close(polar_to_cartesian(0.0, -1.0), (-1.0, 0.0)));
    }

    fn eight(n: usize, a: f64, b: f64) -> Vec<(f64, f64)> {
        (0..n)
            .map(|k| {
                let t = 2.0 * PI * k as f64 / n as f64;
                (t, a + b * t.sin().powi(2))
            })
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
    }

    #[test]
    fn closed_curves_are_clipped_to_the_panel() {
        let square = [(-2.0, 0.0), (0.0, 0.5), (2.0, 0.0)];
        let pieces = clip_closed(&square, (-1.0, 1.0));
        assert_eq!(pieces.len(), 1);
        assert_eq!(pieces[0].first().unwrap().0, -1.0);
        assert_eq!(pieces[0].last().unwrap().0, 1.0);
    }

    #[test]
    fn ring_labels_use_the_digits_of_the_step() {
        assert_eq!(format_tick(0.5, 0.5, 1.5), "0.5");
        assert_eq!(format_tick(20.0, 10.0, 30.0), "20");
        assert_eq!(format_tick(2e5, 1e5, 3e5), "2e5");
    }

    #[test]
    fn outer_radius_is_rounded_up_to_a_ring() {
        assert_eq!(round_up_to_ring(1.0), 1.0);
        assert!((round_up_to_ring(1.44) - 1.5).abs() < 1e-12);
        assert!((round_up_to_ring(3.3e5) - 4e5).abs() < 1e-6);
        assert_eq!(round_up_to_ring(0.0), 1.0);
    }
}
