//! The PNG backend: plotters' `BitMapBackend` with two of plotters' default routines rewritten
//! without the work that changes no pixel, making the same calls on the bitmap in the same
//! order, so that the pixels are plotters' (tested against plotters).
//!
//! - The polygon fill, through which every line wider than a pixel is drawn: plotters' scanline
//!   fill allocates a vector per scanline and sorts the edges that cross it by a position it
//!   recomputes, with a division, at every comparison, after sorting all edges by where they
//!   start; this one buckets the edges by their starting scanline (the same order), keeps the
//!   crossing edges in place and sorts them by their position computed once per scanline.
//! - Text: plotters rasterises every glyph of every label from its outline each time; here the
//!   pixels of a label (its text, font, size and colour) are rasterised once per process and
//!   then placed, anchored and rotated as plotters does.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock, PoisonError};

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};

/// A `BitMapBackend` whose `fill_polygon` (and so `draw_path` of strokes wider than a pixel)
/// is [`fill_polygon`] and whose `draw_text` reuses the pixels of labels drawn before;
/// everything else is the bitmap's own.
pub(crate) struct Raster<'a>(pub(crate) BitMapBackend<'a>);

type Error<'a> = DrawingErrorKind<<BitMapBackend<'a> as DrawingBackend>::ErrorType>;

impl<'a> DrawingBackend for Raster<'a> {
    type ErrorType = <BitMapBackend<'a> as DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), Error<'a>> {
        self.0.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), Error<'a>> {
        self.0.present()
    }

    fn draw_pixel(&mut self, point: BackendCoord, color: BackendColor) -> Result<(), Error<'a>> {
        self.0.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), Error<'a>> {
        self.0.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), Error<'a>> {
        self.0.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), Error<'a>> {
        let vertices: Vec<BackendCoord> = vert.into_iter().collect();
        fill_polygon(&mut self.0, &vertices, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), Error<'a>> {
        self.0.blit_bitmap(pos, size, src)
    }

    /// plotters' `draw_text`, with the label's pixels from [`label_pixels`].
    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), Error<'a>> {
        if style.color().alpha == 0.0 {
            return Ok(());
        }
        let font_error = |e| DrawingErrorKind::FontError(Box::new(e));
        let ((min_x, min_y), (max_x, max_y)) = style.layout_box(text).map_err(font_error)?;
        let (width, height) = (max_x - min_x, max_y - min_y);
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -width,
            HPos::Center => -width / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let trans = style.transform();
        let (w, h) = self.get_size();
        for &(x, y, color) in label_pixels(text, style).map_err(font_error)?.iter() {
            let (x, y) = trans.transform(x + dx - min_x, y + dy - min_y);
            let (x, y) = (pos.0 + x, pos.1 + y);
            if x >= 0 && x < w as i32 && y >= 0 && y < h as i32 {
                self.0.draw_pixel((x, y), color)?;
            }
        }
        Ok(())
    }
}

/// The pixels of a label as plotters' text style draws it at (0, 0): position and colour
/// (the style's, with the glyph's coverage as opacity).
type LabelPixels = Arc<Vec<(i32, i32, BackendColor)>>;

/// What decides a label's pixels: text, font family and style, size and colour (bits).
type LabelKey = (String, String, String, u64, (u8, u8, u8), u64);

/// The pixels of `text` in `style`, rasterised by plotters the first time they are asked for.
fn label_pixels<S: BackendTextStyle>(text: &str, style: &S) -> Result<LabelPixels, S::FontError> {
    static LABELS: OnceLock<Mutex<HashMap<LabelKey, LabelPixels>>> = OnceLock::new();
    let color = style.color();
    let key: LabelKey = (
        text.to_owned(),
        style.family().as_str().to_owned(),
        style.style().as_str().to_owned(),
        style.size().to_bits(),
        color.rgb,
        color.alpha.to_bits(),
    );
    let labels = LABELS.get_or_init(Mutex::default);
    if let Some(pixels) = labels.lock().unwrap_or_else(PoisonError::into_inner).get(&key) {
        return Ok(Arc::clone(pixels));
    }
    let mut pixels = Vec::new();
    style
        .draw(text, (0, 0), |x, y, c| {
            pixels.push((x, y, c));
            Ok::<(), ()>(())
        })?
        .ok();
    let pixels = Arc::new(pixels);
    labels.lock().unwrap_or_else(PoisonError::into_inner).insert(key, Arc::clone(&pixels));
    Ok(pixels)
}

/// An edge crossing the scanlines, in sweep coordinates: it spans `total` scanlines from
/// `begin` to `end` across them and has passed `epoch` of them; `pos` is where it crosses the
/// current one (plotters' `Edge`, with its position kept).
#[derive(Clone, Copy)]
struct Edge {
    epoch: u32,
    total: u32,
    begin: i32,
    end: i32,
    pos: f64,
}

impl Edge {
    /// The edge from `from` to `to` (sweep coordinate first), if it crosses a scanline.
    fn new(mut from: BackendCoord, mut to: BackendCoord) -> Option<Edge> {
        if from.0 == to.0 {
            return None;
        }
        if from.0 > to.0 {
            std::mem::swap(&mut from, &mut to);
        }
        let total = (to.0 - from.0) as u32;
        Some(Edge { epoch: 0, total, begin: from.1, end: to.1, pos: 0.0 })
    }

    /// The scanlines left.
    fn left(&self) -> i32 {
        (self.total - self.epoch) as i32
    }

    /// Where it crosses the current scanline (as plotters computes it).
    fn position(&self) -> f64 {
        f64::from(self.begin)
            + (i64::from(self.end - self.begin) * i64::from(self.epoch)) as f64
                / f64::from(self.total)
    }
}

/// plotters' scanline fill of the polygon `vertices` (`plotters_backend::rasterizer::
/// fill_polygon`): the same calls of `back` in the same order.
pub(crate) fn fill_polygon<DB: DrawingBackend, S: BackendStyle>(
    back: &mut DB,
    vertices: &[BackendCoord],
    style: &S,
) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
    let Some(&(x, y)) = vertices.first() else {
        return Ok(());
    };
    let (mut x_span, mut y_span) = ((x, x), (y, y));
    for &(x, y) in vertices {
        x_span = (x_span.0.min(x), x_span.1.max(x));
        y_span = (y_span.0.min(y), y_span.1.max(y));
    }
    // All the points on one vertical or horizontal line.
    if x_span.0 == x_span.1 || y_span.0 == y_span.1 {
        return back.draw_line((x_span.0, y_span.0), (x_span.1, y_span.1), style);
    }
    // Sweep along the longer side: swap to (sweep, across) coordinates.
    let horizontal = x_span.1 - x_span.0 > y_span.1 - y_span.0;
    let sweep = |p: BackendCoord| if horizontal { p } else { (p.1, p.0) };
    let edges =
        vertices.iter().zip(vertices.iter().skip(1).chain(&vertices[..1])).map(|(&a, &b)| {
            let (a, b) = (sweep(a), sweep(b));
            if a.0 > b.0 { (b, a) } else { (a, b) }
        });
    let (low, high) = if horizontal { x_span } else { y_span };
    // The edges by the scanline they start on, in polygon order on each (the order of
    // plotters' stable sort by start), by counting: `starts[k]..starts[k + 1]` start on
    // scanline `low + k`.
    let line_of = |e: &(BackendCoord, BackendCoord)| (e.0.0 - low) as usize;
    let mut starts = vec![0; (high - low) as usize + 2];
    for e in edges.clone() {
        starts[line_of(&e) + 1] += 1;
    }
    for k in 1..starts.len() {
        starts[k] += starts[k - 1];
    }
    let mut by_line = vec![((0, 0), (0, 0)); vertices.len()];
    let mut next = starts.clone();
    for e in edges {
        by_line[next[line_of(&e)]] = e;
        next[line_of(&e)] += 1;
    }
    let color = style.color();
    let mut active: Vec<Edge> = Vec::new();
    for (k, line) in (low..=high).enumerate() {
        active.retain_mut(|e| {
            let crosses = e.left() > 0;
            e.epoch += u32::from(crosses);
            crosses
        });
        let starting = &by_line[starts[k]..starts[k + 1]];
        active.extend(starting.iter().filter_map(|&(from, to)| Edge::new(from, to)));
        for e in &mut active {
            e.pos = e.position();
        }
        // Stable, as plotters' `sort`, on the same positions: the same order.
        active.sort_by(|a, b| a.pos.partial_cmp(&b.pos).expect("finite positions"));
        let (mut first, mut second): (Option<Edge>, Option<Edge>) = (None, None);
        for &edge in &active {
            if first.is_none() {
                first = Some(edge);
            } else if second.is_none() {
                second = Some(edge);
            }
            let (Some(a), Some(b)) = (first, second) else {
                continue;
            };
            if a.left() == 0 && b.left() != 0 {
                (first, second) = (Some(b), None);
                continue;
            }
            if a.left() != 0 && b.left() == 0 {
                (first, second) = (Some(a), None);
                continue;
            }
            let (from, to) = (a.pos, b.pos);
            if a.left() == 0 && b.left() == 0 && to - from > 1.0 {
                (first, second) = (None, None);
                continue;
            }
            if horizontal {
                back.draw_line((line, from.ceil() as i32), (line, to.floor() as i32), &color)?;
                back.draw_pixel((line, from.floor() as i32), color.mix(from.ceil() - from))?;
                back.draw_pixel((line, to.ceil() as i32), color.mix(to - to.floor()))?;
            } else {
                back.draw_line((from.ceil() as i32, line), (to.floor() as i32, line), &color)?;
                back.draw_pixel((from.floor() as i32, line), color.mix(from.ceil() - from))?;
                // plotters' sign, kept: a negative opacity, which blends nothing.
                back.draw_pixel((to.ceil() as i32, line), color.mix(to.floor() - to))?;
            }
            (first, second) = (None, None);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::style::text_anchor::Pos;

    /// Seeded coordinates in `lo..hi`.
    struct Seeded(u64);

    impl Seeded {
        fn next(&mut self, lo: i32, hi: i32) -> i32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            lo + (self.0 % (hi - lo) as u64) as i32
        }
    }

    const SIZE: (u32, u32) = (120, 90);

    /// A polygon (width 0) or a path of that stroke width.
    type Shape = (Vec<BackendCoord>, u32);

    fn draw_all<DB: DrawingBackend>(back: &mut DB, shapes: &[Shape]) {
        let color = RGBColor(0, 114, 178).mix(0.8);
        for (path, width) in shapes {
            let style = ShapeStyle::from(color).stroke_width((*width).max(1));
            let points = path.iter().copied();
            let drawn = if *width == 0 {
                back.fill_polygon(points, &style)
            } else {
                back.draw_path(points, &style)
            };
            drawn.unwrap();
        }
    }

    /// The pixels of `shapes` drawn through plotters' fill or through ours.
    fn pixels(ours: bool, shapes: &[Shape]) -> Vec<u8> {
        let mut buf = vec![255u8; (SIZE.0 * SIZE.1 * 3) as usize];
        let bitmap = BitMapBackend::with_buffer(&mut buf, SIZE);
        if ours {
            draw_all(&mut Raster(bitmap), shapes);
        } else {
            draw_all(&mut { bitmap }, shapes);
        }
        buf
    }

    #[test]
    fn polygons_and_wide_strokes_have_plotters_pixels() {
        let mut seed = Seeded(0x9E37_79B9_7F4A_7C15);
        for case in 0..400 {
            let n = seed.next(2, 40) as usize;
            let (small, wide) = (case % 3 == 0, case % 2 == 0);
            // Some vertices beyond the bitmap; some polygons flat or tiny.
            let mut path: Vec<BackendCoord> = (0..n)
                .map(|_| {
                    if small {
                        (seed.next(40, 46), seed.next(30, 33))
                    } else {
                        (seed.next(-20, 140), seed.next(-20, 110))
                    }
                })
                .collect();
            if case % 7 == 0 {
                path.iter_mut().for_each(|p| p.1 = 50);
            }
            if case % 5 == 0 && n > 3 {
                path[2] = path[1];
            }
            let shapes = [(path, if wide { seed.next(2, 5) as u32 } else { 0 })];
            assert!(pixels(false, &shapes) == pixels(true, &shapes), "case {case}: {shapes:?}");
        }
    }

    /// The pixels of `labels` (text, size, anchor, rotation) drawn by plotters or by us.
    fn text_pixels(
        ours: bool,
        labels: &[(&str, f64, Pos, FontTransform, BackendCoord)],
    ) -> Vec<u8> {
        crate::style::ensure_font().unwrap();
        let mut buf = vec![255u8; (SIZE.0 * SIZE.1 * 3) as usize];
        let bitmap = BitMapBackend::with_buffer(&mut buf, SIZE);
        fn draw<DB: DrawingBackend>(
            back: &mut DB,
            labels: &[(&str, f64, Pos, FontTransform, BackendCoord)],
        ) {
            for (i, (text, size, pos, rotation, at)) in labels.iter().enumerate() {
                let font =
                    (crate::style::FONT_FAMILY, *size).into_font().transform(rotation.clone());
                let color = if i % 2 == 0 { BLACK.mix(1.0) } else { RGBColor(90, 90, 90).mix(0.7) };
                let style = TextStyle::from(font).color(&color).pos(*pos);
                back.draw_text(text, &style, *at).unwrap();
            }
        }
        if ours {
            draw(&mut Raster(bitmap), labels);
        } else {
            draw(&mut { bitmap }, labels);
        }
        buf
    }

    #[test]
    fn labels_have_plotters_pixels_also_when_drawn_again() {
        let pos = |h, v| Pos::new(h, v);
        let labels = [
            ("180°", 11.0, pos(HPos::Left, VPos::Top), FontTransform::None, (3, 4)),
            (
                "σ22 (MPa)",
                17.0,
                pos(HPos::Center, VPos::Center),
                FontTransform::Rotate270,
                (20, 45),
            ),
            ("180°", 11.0, pos(HPos::Right, VPos::Bottom), FontTransform::None, (118, 88)),
            ("1.5e-4", 15.0, pos(HPos::Center, VPos::Bottom), FontTransform::Rotate90, (60, 30)),
            ("Fig. 3 — G (–)", 21.0, pos(HPos::Left, VPos::Center), FontTransform::None, (-10, 60)),
            ("180°", 11.0, pos(HPos::Left, VPos::Top), FontTransform::Rotate180, (100, 20)),
            ("180°", 11.0, pos(HPos::Left, VPos::Top), FontTransform::None, (3, 4)),
        ];
        // Twice over: the second time every label's pixels come from the first.
        for _ in 0..2 {
            assert!(text_pixels(false, &labels) == text_pixels(true, &labels));
        }
    }

    #[test]
    fn closed_curves_drawn_over_each_other_have_plotters_pixels() {
        // Polar-panel-like rings of 361 points, overlapping and blending.
        let ring = |k: u32| {
            let r = 12.0 + 5.0 * f64::from(k);
            let points = (0..=360).map(|d| {
                let t = f64::from(d).to_radians();
                let rr = r * (1.0 + 0.3 * (2.0 * t).cos());
                ((60.0 + rr * t.cos()) as i32, (45.0 - rr * t.sin()) as i32)
            });
            (points.collect(), 2 + k % 2)
        };
        let shapes: Vec<Shape> = (0..6).map(ring).collect();
        assert!(pixels(false, &shapes) == pixels(true, &shapes));
    }
}
