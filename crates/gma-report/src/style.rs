//! Colours (plotters' `RGBColor`, re-exported as [`Rgb`]), line and marker styles of the
//! figures, and the registration of the embedded font.

use std::sync::OnceLock;

use plotters::element::ComposedElement;
use plotters::prelude::*;
pub use plotters::style::RGBColor as Rgb;

/// The colours of the series of line figures: Okabe and Ito's colour-blind-safe set without
/// its yellow (invisible on paper), black fourth so that the paper's three specimens are coloured.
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

const RAMP: [Rgb; 5] =
    [Rgb(161, 218, 180), Rgb(65, 182, 196), Rgb(44, 127, 184), Rgb(37, 52, 148), Rgb(8, 29, 88)];

/// `n` colours from light to dark (also in greyscale) along a yellow-green-blue ramp without its
/// palest yellow, by plotters' `DerivedColorMap`; a single colour is the darkest.
pub(crate) fn ramp_colors(n: usize) -> Vec<Rgb> {
    let map = DerivedColorMap::new(&RAMP);
    (0..n).map(|i| map.get_color(if n == 1 { 1.0 } else { i as f64 / (n - 1) as f64 })).collect()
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

type Px = (i32, i32);

/// The plotters element that [`marker_element`] composes.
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

/// The marker of radius `r` px at `at` (in a chart, or offset in a legend): plotters' `Circle`,
/// open `Rectangle` (it has no square marker), `TriangleMarker` and `Cross`, transparent (so
/// skipped by the backends) but the one shown, so that every kind has the same type.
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

/// The family name under which the embedded DejaVu Sans is registered.
pub(crate) const FONT_FAMILY: &str = "sans-serif";

/// Registers the embedded DejaVu Sans with plotters once, for machines without system fonts.
pub(crate) fn ensure_font() -> Result<(), String> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let font = dejavu::sans::regular();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, font).is_ok()
    });
    ok.then_some(()).ok_or_else(|| "the embedded DejaVu Sans font could not be parsed".into())
}
