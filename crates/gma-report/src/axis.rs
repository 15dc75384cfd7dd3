//! Axes of line figures (linear or log10 scale, fixed or automatic range), tick labels, and the
//! one clipper of lines to a frame.
//!
//! Ranges are worked out in *scaled* coordinates (the value itself, or its log10) so that
//! margins and clipping work alike on both scales. Tick positions are plotters' key points;
//! only their labels are formatted here, by plotters' `FloatPrettyPrinter`.

use std::cmp::Ordering;

use plotters::data::float::FloatPrettyPrinter;

/// The scale of an axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    /// Values are placed proportionally to themselves.
    #[default]
    Linear,
    /// Values are placed proportionally to their log10; non-positive values are skipped.
    Log10,
}

impl Scale {
    /// The drawing coordinate of `v`: itself, or its log10; `None` where the scale cannot show
    /// it (non-finite, or non-positive on log).
    pub fn to_scaled(self, v: f64) -> Option<f64> {
        match self {
            Scale::Linear => v.is_finite().then_some(v),
            Scale::Log10 => (v.is_finite() && v > 0.0).then(|| v.log10()),
        }
    }

    /// The data value of the drawing coordinate `s` (the inverse of [`Scale::to_scaled`]).
    pub fn from_scaled(self, s: f64) -> f64 {
        if self == Scale::Log10 { 10f64.powf(s) } else { s }
    }
}

/// One axis of a line panel: its label (which should carry the unit), scale and range.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Axis {
    /// The axis label, e.g. `"σ22 (MPa)"`.
    pub label: String,
    /// Linear or log10.
    pub scale: Scale,
    /// A fixed range `(min, max)` in data units, to which curves are clipped; `None` fits the
    /// data with a margin of 5 % of its span (in decades on a log axis) on each side.
    pub range: Option<(f64, f64)>,
}

impl Axis {
    /// A linear axis with an automatic range.
    pub fn linear(label: impl Into<String>) -> Self {
        Self { label: label.into(), scale: Scale::Linear, range: None }
    }

    /// A log10 axis with an automatic range.
    pub fn log10(label: impl Into<String>) -> Self {
        Self { label: label.into(), scale: Scale::Log10, range: None }
    }

    /// Fixes the range to `[min, max]` in data units (both positive on a log axis).
    pub fn with_range(mut self, min: f64, max: f64) -> Self {
        self.range = Some((min, max));
        self
    }

    /// The fixed range in scaled coordinates, if it has one that the scale can show.
    pub(crate) fn fixed_scaled(&self) -> Option<(f64, f64)> {
        let (a, b) = self.range?;
        Some((self.scale.to_scaled(a)?, self.scale.to_scaled(b)?))
    }

    /// The scaled range: the fixed one, or `values` (scaled) with the margin. All-equal values
    /// are widened by half a decade (log) or 5 % of the value (linear; ±1 around zero).
    ///
    /// # Errors
    /// The reason, when a fixed range is empty, reversed or not showable on the scale, or the
    /// range is too wide or too narrow for plotters to place key points in.
    pub(crate) fn scaled_range(
        &self,
        values: impl Iterator<Item = f64>,
    ) -> Result<(f64, f64), String> {
        let (lo, hi) = if let Some((a, b)) = self.range {
            let what = format!("axis range ({a}, {b})");
            let (lo, hi) =
                self.fixed_scaled().ok_or(format!("{what} cannot be shown on this scale"))?;
            if lo >= hi {
                return Err(format!("{what} is empty or reversed"));
            }
            (lo, hi)
        } else {
            let (lo, hi) =
                values.fold((f64::INFINITY, -f64::INFINITY), |(l, h), v| (l.min(v), h.max(v)));
            let (lo, hi) = if lo <= hi { (lo, hi) } else { (0.0, 1.0) };
            let pad = if hi - lo > 1e-12 * lo.abs().max(hi.abs()) {
                0.05 * (hi - lo)
            } else if self.scale == Scale::Log10 {
                0.5
            } else if lo == 0.0 {
                1.0
            } else {
                0.05 * lo.abs()
            };
            (lo - pad, hi + pad)
        };
        // plotters' key-point search needs a finite span of normal floats.
        let (a, b) = (self.scale.from_scaled(lo), self.scale.from_scaled(hi));
        let normal = |v: f64| v.is_finite() && (v == 0.0 || v.abs() >= f64::MIN_POSITIVE);
        if (hi - lo).is_normal() && normal(a) && normal(b) && (b - a).is_normal() {
            Ok((lo, hi))
        } else {
            Err(format!("axis range ({a}, {b}) is too wide or too narrow to draw"))
        }
    }
}

/// Labels tick `v` of ticks `step` apart on an axis reaching `largest` in magnitude: decimals as
/// the step needs them, or `1.5e6` style for very large or small values. A tick of a log axis
/// is its own step: `tick_label(v, v, v)`.
pub(crate) fn tick_label(v: f64, step: f64, largest: f64) -> String {
    // Decimals needed by `x`; the nudge keeps 0.00999… (a rounded 0.01) at two.
    let digits = |x: f64| (-(x.abs() * (1.0 + 1e-9)).log10().floor()).clamp(0.0, 16.0) as i32;
    // One spare decimal, because the printer takes the first representation within
    // 10^-max_decimal, which for a value below that would be 0.
    let fixed = |v: f64, max: i32, min_decimal: i32| {
        FloatPrettyPrinter { allow_scientific: false, min_decimal, max_decimal: max + 1 }.print(v)
    };
    if (1e-3..1e5).contains(&largest) {
        fixed(v, digits(step), digits(step))
    } else if v == 0.0 {
        "0".to_owned()
    } else {
        let exp = (v.abs() * (1.0 + 1e-9)).log10().floor();
        let unit = 10f64.powf(exp);
        format!("{}e{exp}", fixed(v / unit, digits(step / unit), 0))
    }
}

/// Splits a polyline at its missing points and clips it to `xr × yr`, returning the visible
/// pieces of two points or more.
///
/// plotters does not clip: it clamps every point into the plotting area, which would run a
/// line leaving a fixed range along the frame. Segments are clipped by Liang–Barsky; an end
/// that is not cut is kept bit for bit, so that consecutive segments meet and make one piece.
pub(crate) fn clip_polyline(
    points: &[Option<(f64, f64)>],
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Vec<Vec<(f64, f64)>> {
    let clip = |a: (f64, f64), b: (f64, f64)| {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (p, q) in [(-dx, a.0 - x0), (dx, x1 - a.0), (-dy, a.1 - y0), (dy, y1 - a.1)] {
            match p.partial_cmp(&0.0) {
                Some(Ordering::Less) => t0 = t0.max(q / p),
                Some(Ordering::Greater) => t1 = t1.min(q / p),
                _ if q < 0.0 => return None,
                _ => {}
            }
        }
        let at = |t: f64| {
            if t == 0.0 {
                a
            } else if t == 1.0 {
                b
            } else {
                (a.0 + t * dx, a.1 + t * dy)
            }
        };
        (t0 < t1).then(|| (at(t0), at(t1)))
    };
    let mut pieces: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for pair in points.windows(2) {
        let current = pieces.last_mut().expect("never empty");
        match pair[0].zip(pair[1]).and_then(|(a, b)| clip(a, b)) {
            // A segment continues the current piece only if it starts where that one ended.
            Some((a, b)) if current.last() == Some(&a) => current.push(b),
            Some((a, b)) => pieces.push(vec![a, b]),
            None => pieces.push(Vec::new()),
        }
    }
    pieces.retain(|p| p.len() >= 2);
    pieces
}

#[cfg(test)]
mod tests {
    use super::*;

    fn auto(axis: Axis, data: &[f64]) -> Result<(f64, f64), String> {
        axis.scaled_range(data.iter().filter_map(|&v| axis.scale.to_scaled(v)))
    }

    fn close((a, b): (f64, f64), (c, d): (f64, f64)) -> bool {
        (a - c).abs() < 1e-12 && (b - d).abs() < 1e-12
    }

    #[test]
    fn automatic_ranges_have_a_margin_and_never_collapse() {
        // On a log axis only positive data count, with 5 % of the three decades on each side.
        let data = [-5.0, 0.0, 0.01, f64::NAN, 10.0, f64::INFINITY, 1.0];
        assert!(close(auto(Axis::log10("s"), &data).unwrap(), (-2.15, 1.15)));
        let one = 3f64.log10();
        assert!(close(auto(Axis::log10("s"), &[3.0, 3.0]).unwrap(), (one - 0.5, one + 0.5)));
        assert!(close(
            auto(Axis::linear("G"), &[0.0, 10.0, -f64::INFINITY]).unwrap(),
            (-0.5, 10.5)
        ));
        assert_eq!(auto(Axis::linear("G"), &[0.0, 0.0]), Ok((-1.0, 1.0)));
        assert!(close(auto(Axis::linear("G"), &[-2.0]).unwrap(), (-2.1, -1.9)));
    }

    #[test]
    fn unusable_ranges_are_errors_not_hangs() {
        let fixed = |a, b| Axis::linear("x").with_range(a, b).scaled_range(std::iter::empty());
        assert!(fixed(1.0, 1.0).unwrap_err().contains("empty or reversed"));
        assert!(Axis::log10("x").with_range(0.0, 1.0).scaled_range(std::iter::empty()).is_err());
        assert!(auto(Axis::linear("x"), &[-1e308, 1e308]).is_err());
        assert!(auto(Axis::linear("x"), &[5e-324, 1e-323]).is_err());
        assert!(auto(Axis::log10("x"), &[1e-300, 1e300]).is_err());
    }

    #[test]
    fn tick_labels_round_key_points_to_the_digits_of_the_step() {
        let labels = [0.0, 0.1, -0.2].map(|v| tick_label(v, 0.02, 0.2));
        assert_eq!(labels, ["0.00", "0.10", "-0.20"]);
        assert_eq!(tick_label(1.5e-4, 5e-5, 2e-4), "1.5e-4");
        // Log ticks come out of repeated products, a little off their round values.
        let log =
            [0.010000000000000002, 0.009999999999999998, 1e4, 1e-16].map(|v| tick_label(v, v, v));
        assert_eq!(log, ["0.01", "0.01", "10000", "1e-16"]);
    }

    #[test]
    fn lines_break_at_skipped_points_and_are_clipped() {
        let square = ((0.0, 1.0), (0.0, 1.0));
        let pts = [Some((0.0, 0.0)), Some((2.0, 0.0)), None, Some((0.5, 0.5)), Some((0.6, 0.6))];
        let lines = clip_polyline(&pts, square.0, square.1);
        assert_eq!(lines, vec![vec![(0.0, 0.0), (1.0, 0.0)], vec![(0.5, 0.5), (0.6, 0.6)]]);
        let across = [Some((-1.0, 0.5)), Some((2.0, 0.5)), Some((3.0, 3.0))];
        assert_eq!(clip_polyline(&across, square.0, square.1), vec![vec![(0.0, 0.5), (1.0, 0.5)]]);
        // A closed curve leaving the frame on both sides comes back as one piece per visit.
        let closed = [(-2.0, 0.0), (0.0, 0.5), (2.0, 0.0), (0.0, -0.5), (-2.0, 0.0)].map(Some);
        assert_eq!(clip_polyline(&closed, (-1.0, 1.0), (-1.0, 1.0)).len(), 2);
    }
}
