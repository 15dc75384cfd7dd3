//! Colours, line and marker styles shared by the figures, and the registration of the embedded font.
//!
//! The palette and the ramp are chosen to stay readable when printed, including in greyscale:
//! the palette is Okabe and Ito's colour-blind-safe set without its yellow (invisible on white
//! paper), and the ramp's lightness decreases monotonically from its first to its last colour.

use std::sync::OnceLock;

use plotters::style::{FontStyle, RGBColor};

/// An opaque colour in 8-bit sRGB.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// Relative luminance in [0, 1] (Rec. 709 weights on linearised sRGB), used to check that a
    /// ramp really goes from light to dark.
    pub fn luminance(self) -> f64 {
        fn linear(c: u8) -> f64 {
            let c = f64::from(c) / 255.0;
            if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
        }
        0.2126 * linear(self.0) + 0.7152 * linear(self.1) + 0.0722 * linear(self.2)
    }

    /// The colour as a lowercase `#rrggbb` string.
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }

    pub(crate) fn to_plotters(self) -> RGBColor {
        RGBColor(self.0, self.1, self.2)
    }
}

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

/// The sequential colour ramp at `t` in [0, 1]: `ramp(0.0)` is the lightest colour and
/// `ramp(1.0)` the darkest; values outside [0, 1] (and NaN, taken as 0) are clamped.
pub fn ramp(t: f64) -> Rgb {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let scaled = t * (RAMP.len() - 1) as f64;
    // The last anchor is reached exactly at t = 1 and not extrapolated past.
    let i = (scaled.floor() as usize).min(RAMP.len() - 2);
    let f = scaled - i as f64;
    let (a, b) = (RAMP[i], RAMP[i + 1]);
    let mix = |x: u8, y: u8| (f64::from(x) + f * (f64::from(y) - f64::from(x))).round() as u8;
    Rgb(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// `n` colours spread evenly along [`ramp`], light to dark; a single colour is the darkest.
pub fn ramp_colors(n: usize) -> Vec<Rgb> {
    match n {
        0 => Vec::new(),
        1 => vec![ramp(1.0)],
        _ => (0..n).map(|i| ramp(i as f64 / (n - 1) as f64)).collect(),
    }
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
    /// An open upward triangle.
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

    #[test]
    fn ramp_endpoints_are_the_first_and_last_anchor() {
        assert_eq!(ramp(0.0), RAMP[0]);
        assert_eq!(ramp(1.0), RAMP[RAMP.len() - 1]);
        assert_eq!(ramp(-3.0), RAMP[0]);
        assert_eq!(ramp(7.0), RAMP[RAMP.len() - 1]);
        assert_eq!(ramp(f64::NAN), RAMP[0]);
    }

    #[test]
    fn ramp_goes_from_light_to_dark() {
        let colors = ramp_colors(10);
        assert_eq!(colors.len(), 10);
        assert_eq!(colors[0], ramp(0.0));
        assert_eq!(colors[9], ramp(1.0));
        for pair in colors.windows(2) {
            assert!(pair[0].luminance() > pair[1].luminance(), "{pair:?}");
        }
        assert!(colors[0].luminance() > 0.5 && colors[9].luminance() < 0.05);
        assert_eq!(ramp_colors(1), vec![ramp(1.0)]);
        assert!(ramp_colors(0).is_empty());
    }

    #[test]
    fn palette_cycles_and_has_no_pale_colour() {
        assert_eq!(palette(0), palette(PALETTE.len()));
        for c in PALETTE {
            // Every series colour must contrast with white paper.
            assert!(c.luminance() < 0.5, "{}", c.hex());
        }
    }

    #[test]
    fn hex_is_lowercase_rrggbb() {
        assert_eq!(Rgb(0, 114, 178).hex(), "#0072b2");
    }
}
