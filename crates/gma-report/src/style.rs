//! Colours, line and marker styles shared by the figures, and the registration of the embedded font.
//!
//! The palette and the ramp are chosen to stay readable when printed, including in greyscale:
//! the palette is Okabe and Ito's colour-blind-safe set without its yellow (invisible on white
//! paper), and the ramp's lightness decreases monotonically from its first to its last colour.
//! Colours are plotters' [`RGBColor`](plotters::style::RGBColor), re-exported as [`Rgb`], and
//! the ramp is interpolated by plotters' `DerivedColorMap`.

use std::sync::OnceLock;

use plotters::element::ComposedElement;
use plotters::prelude::*;
pub use plotters::style::RGBColor as Rgb;

/// The categorical palette used for the series of line figures, in order.
///
/// Okabe–Ito colours without yellow; black comes fourth so that the first three series (the
/// paper's three specimens) are all coloured.
pub const PALETTE: [Rgb; 7] = [
    Rgb(0, 114, 178),   // Blue.
    Rgb(213, 94, 0),    // Vermillion.
    Rgb(0, 158, 115),   // Bluish green.
    Rgb(0, 0, 0),       // Black.
    Rgb(204, 121, 167), // Reddish purple.
    Rgb(230, 159, 0),   // Orange.
    Rgb(86, 180, 233),  // Sky blue.
];

/// The `i`-th colour of [`PALETTE`], cycling when there are more series than colours.
pub fn palette(i: usize) -> Rgb {
    PALETTE[i % PALETTE.len()]
}

/// Anchor colours of the sequential ramp, light to dark (a yellow-green-blue ramp whose
/// palest yellow is left out so that the lightest curve still shows on white).
const RAMP: [Rgb; 5] =
    [Rgb(161, 218, 180), Rgb(65, 182, 196), Rgb(44, 127, 184), Rgb(37, 52, 148), Rgb(8, 29, 88)];

/// `n` colours spread evenly along the ramp, light to dark; a single colour is the darkest.
pub(crate) fn ramp_colors(n: usize) -> Vec<Rgb> {
    let map = DerivedColorMap::new(&RAMP);
    let last = n.saturating_sub(1).max(1) as f64;
    (0..n).map(|i| map.get_color(if n == 1 { 1.0 } else { i as f64 / last })).collect()
}

/// How the points of a series are joined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LineKind {
    /// A continuous line.
    #[default]
    Solid,
    /// A dashed line.
    Dashed,
    /// No line: the points are only shown by their markers (e.g. experimental data).
    None,
}

/// The symbol drawn at each point of a series.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Marker {
    /// No symbol.
    #[default]
    None,
    /// A filled circle.
    Circle,
    /// An open square.
    Square,
    /// A filled upward triangle.
    Triangle,
    /// A diagonal cross.
    Cross,
}

/// How one series of a line figure is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SeriesStyle {
    /// How the points are joined.
    pub line: LineKind,
    /// The symbol at each point.
    pub marker: Marker,
    /// The colour; `None` takes the next colour of [`PALETTE`].
    pub color: Option<Rgb>,
}

/// A pixel offset, plotters' backend coordinate.
type Px = (i32, i32);

/// The composed plotters element that draws a marker; see [`marker_element`].
pub(crate) type MarkerElement<C, DB> = ComposedElement<
    C,
    DB,
    Circle<Px, i32>,
    ComposedElement<
        Px,
        DB,
        ComposedElement<Px, DB, Rectangle<Px>, TriangleMarker<Px, i32>>,
        Cross<Px, i32>,
    >,
>;

/// The plotters element of `marker` of radius `r` pixels at `at` (data coordinates on a chart,
/// a pixel offset in a legend sample).
///
/// Every marker is the same composition of plotters' `Circle`, open `Rectangle` (plotters has
/// no square marker), `TriangleMarker` and `Cross`, all transparent but the one shown (the
/// backends skip transparent shapes), so that markers and legend samples of every kind have
/// one type.
pub(crate) fn marker_element<C, DB: DrawingBackend>(
    marker: Marker,
    at: C,
    r: i32,
    color: Rgb,
) -> MarkerElement<C, DB> {
    let pick = |kind, style: ShapeStyle| if marker == kind { style } else { TRANSPARENT.into() };
    let open = color.stroke_width(2);
    EmptyElement::at(at)
        + Circle::new((0, 0), r, pick(Marker::Circle, color.filled()))
        + Rectangle::new([(-r, -r), (r, r)], pick(Marker::Square, open))
        + TriangleMarker::new((0, 0), (3 * r + 1) / 2, pick(Marker::Triangle, color.filled()))
        + Cross::new((0, 0), r, pick(Marker::Cross, open))
}

/// The font family name under which the embedded DejaVu Sans is registered.
pub(crate) const FONT_FAMILY: &str = "sans-serif";

/// Registers DejaVu Sans (embedded in the binary) as plotters' `sans-serif` font, once per
/// process, so that text renders on a machine without fontconfig or system fonts.
pub(crate) fn ensure_font() -> Result<(), String> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, dejavu::sans::regular())
            .is_ok()
    });
    if ok { Ok(()) } else { Err("the embedded DejaVu Sans font could not be parsed".to_owned()) }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Relative luminance (Rec. 709 weights on linearised sRGB).
    fn luminance(c: Rgb) -> f64 {
        let lin = |c: u8| {
            let c = f64::from(c) / 255.0;
            if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
        };
        0.2126 * lin(c.0) + 0.7152 * lin(c.1) + 0.0722 * lin(c.2)
    }

    #[test]
    fn ramp_goes_from_light_to_dark_between_its_anchors() {
        let colors = ramp_colors(10);
        assert_eq!(colors.len(), 10);
        assert_eq!((colors[0], colors[9]), (RAMP[0], RAMP[4]));
        for pair in colors.windows(2) {
            assert!(luminance(pair[0]) > luminance(pair[1]), "{pair:?}");
        }
        assert!(luminance(colors[0]) > 0.5 && luminance(colors[9]) < 0.05);
        assert_eq!(ramp_colors(5), RAMP.to_vec());
        assert_eq!(ramp_colors(1), vec![RAMP[4]]);
        assert!(ramp_colors(0).is_empty());
    }

    #[test]
    fn palette_cycles_and_has_no_pale_colour() {
        assert_eq!(palette(0), palette(PALETTE.len()));
        for c in PALETTE {
            // Every series colour must contrast with white paper.
            assert!(luminance(c) < 0.5, "{c:?}");
        }
    }
}
