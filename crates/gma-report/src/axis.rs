//! Axes of line figures: linear or log10 scales, automatic ranges, tick labels, and the one
//! clipper of lines to a frame.
//!
//! Ranges are worked out in *scaled* coordinates — the value itself on a linear axis, its log10
//! on a log axis — so that margins and clipping work the same way on both scales. Tick
//! positions are plotters' key points; only the labels are formatted here, with plotters'
//! `FloatPrettyPrinter`.

use plotters::data::float::FloatPrettyPrinter;

/// Relative margin added on each side of the data by automatic ranges (5 % of the span, in
/// data units on linear axes and in decades on log axes).
const MARGIN: f64 = 0.05;

/// The scale of an axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    /// Values are placed proportionally to themselves.
    #[default]
    Linear,
    /// Values are placed proportionally to their base-10 logarithm; non-positive values cannot
    /// be shown and are skipped.
    Log10,
}

impl Scale {
    /// Maps a data value to the drawing coordinate of this scale: itself, or its log10.
    /// Returns `None` for values the scale cannot show (non-finite, or non-positive on log).
    pub fn to_scaled(self, v: f64) -> Option<f64> {
        match self {
            Scale::Linear if v.is_finite() => Some(v),
            Scale::Log10 if v.is_finite() && v > 0.0 => Some(v.log10()),
            _ => None,
        }
    }

    /// Maps a drawing coordinate back to a data value (the inverse of [`Scale::to_scaled`]).
    pub fn from_scaled(self, s: f64) -> f64 {
        match self {
            Scale::Linear => s,
            Scale::Log10 => 10f64.powf(s),
        }
    }
}

/// One axis of a line panel: its label (which should carry the unit), scale and range.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Axis {
    /// The axis label, e.g. `"σ22 (MPa)"`.
    pub label: String,
    /// Linear or log10.
    pub scale: Scale,
    /// A fixed range `(min, max)` in data units; `None` fits the data with a small margin.
    /// Curves are clipped to a fixed range.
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

    /// The scaled range of the axis: the fixed one, or `values` (already scaled) with the
    /// automatic margin. All-equal values are widened to half a decade on each side (log) or
    /// 5 % of the value (linear; ±1 around zero), so that the axis is never degenerate.
    ///
    /// # Errors
    /// The reason when a fixed range is empty, reversed or not showable on the scale, or when
    /// the range is too wide or too narrow for plotters to place ticks in.
    pub(crate) fn scaled_range(
        &self,
        values: impl Iterator<Item = f64>,
    ) -> Result<(f64, f64), String> {
        let (lo, hi) = match self.range {
            Some((a, b)) => {
                let (sa, sb) = self.fixed_scaled().ok_or_else(|| {
                    format!("axis range ({a}, {b}) cannot be shown on this scale")
                })?;
                if sa >= sb {
                    return Err(format!("axis range ({a}, {b}) is empty or reversed"));
                }
                (sa, sb)
            }
            None => {
                let (lo, hi) = values
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
                let (lo, hi) = if lo <= hi { (lo, hi) } else { (0.0, 1.0) };
                let span = hi - lo;
                if span > 1e-12 * lo.abs().max(hi.abs()) {
                    (lo - MARGIN * span, hi + MARGIN * span)
                } else if self.scale == Scale::Log10 {
                    (lo - 0.5, hi + 0.5)
                } else if lo == 0.0 {
                    (-1.0, 1.0)
                } else {
                    (lo - MARGIN * lo.abs(), hi + MARGIN * hi.abs())
                }
            }
        };
        // plotters' key-point search needs a finite span of normal floats on either scale.
        let (a, b) = (self.scale.from_scaled(lo), self.scale.from_scaled(hi));
        let showable = |v: f64| v.is_finite() && (v == 0.0 || v.abs() >= f64::MIN_POSITIVE);
        if !((hi - lo).is_normal() && showable(a) && showable(b) && (b - a).is_normal()) {
            return Err(format!("axis range ({a}, {b}) is too wide or too narrow to draw"));
        }
        Ok((lo, hi))
    }
}

/// Labels tick `v` of ticks `step` apart on an axis whose largest magnitude is `largest`:
/// plain decimals with as many digits as the step needs, or `1.5e6` style when the values are
/// very large or very small. A log axis labels each tick as its own step: `tick_label(v, v, v)`.
pub(crate) fn tick_label(v: f64, step: f64, largest: f64) -> String {
    // Decimals needed by `x`; the nudge keeps 0.00999… (a rounded 0.01) at two.
    let digits = |x: f64| (-(x.abs() * (1.0 + 1e-9)).log10().floor()).clamp(0.0, 16.0) as i32;
    // One spare decimal: the printer takes the first representation within 10^-max_decimal,
    // which for a value below that would be 0.
    let fixed = |v: f64, max: i32, min: i32| {
        let max_decimal = max + 1;
        FloatPrettyPrinter { allow_scientific: false, min_decimal: min, max_decimal }.print(v)
    };
    if (1e-3..1e5).contains(&largest) {
        return fixed(v, digits(step), digits(step));
    }
    if v == 0.0 {
        return "0".to_owned();
    }
    let exp = (v.abs() * (1.0 + 1e-9)).log10().floor();
    let scale = 10f64.powf(exp);
    format!("{}e{exp}", fixed(v / scale, digits(step / scale), 0))
}

/// Splits a polyline at its missing points (`None`) and clips it to the rectangle `xr × yr`,
/// returning the visible pieces of two points or more.
///
/// plotters does not clip: it clamps every coordinate into the plotting area, which would run a
/// line that leaves a fixed range along the frame. Segments are clipped by Liang–Barsky; an
/// endpoint that is not cut is kept bit for bit, so that consecutive segments still meet and
/// are drawn as one line.
pub(crate) fn clip_polyline(
    points: &[Option<(f64, f64)>],
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Vec<Vec<(f64, f64)>> {
    let clip = |a: (f64, f64), b: (f64, f64)| {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (p, q) in [(-dx, a.0 - x0), (dx, x1 - a.0), (-dy, a.1 - y0), (dy, y1 - a.1)] {
            if p == 0.0 && q < 0.0 {
                return None;
            } else if p < 0.0 {
                t0 = t0.max(q / p);
            } else if p > 0.0 {
                t1 = t1.min(q / p);
            }
        }
        let at = |t: f64| (a.0 + t * dx, a.1 + t * dy);
        (t0 < t1).then(|| (if t0 == 0.0 { a } else { at(t0) }, if t1 == 1.0 { b } else { at(t1) }))
    };
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let mut flush = |current: &mut Vec<(f64, f64)>| {
        if current.len() >= 2 {
            out.push(std::mem::take(current));
        }
        current.clear();
    };
    for pair in points.windows(2) {
        match pair[0].zip(pair[1]).and_then(|(a, b)| clip(a, b)) {
            Some((a, b)) => {
                // A segment continues the current piece only if it starts where that ended.
                if current.last() != Some(&a) {
                    flush(&mut current);
                    current.push(a);
                }
                current.push(b);
            }
            None => flush(&mut current),
        }
    }
    flush(&mut current);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
    }

    fn auto(axis: Axis, data: &[f64]) -> Result<(f64, f64), String> {
        axis.scaled_range(data.iter().filter_map(|&v| axis.scale.to_scaled(v)))
    }

    #[test]
    fn log_range_uses_positive_data_only_with_a_margin_in_decades() {
        let data = [-5.0, 0.0, 0.01, f64::NAN, 10.0, f64::INFINITY, 1.0];
        // Data span three decades (0.01 to 10), so the margin is 0.15 decade on each side.
        let (lo, hi) = auto(Axis::log10("s"), &data).unwrap();
        assert!(close(lo, -2.15) && close(hi, 1.15), "{lo} {hi}");
        let (lo, hi) = auto(Axis::log10("s"), &[3.0, 3.0]).unwrap();
        assert!(close(hi - lo, 1.0) && close(lo, 3f64.log10() - 0.5));
    }

    #[test]
    fn linear_range_has_five_percent_margin_and_never_collapses() {
        let (lo, hi) = auto(Axis::linear("G"), &[0.0, 10.0, -f64::INFINITY]).unwrap();
        assert!(close(lo, -0.5) && close(hi, 10.5));
        assert_eq!(auto(Axis::linear("G"), &[0.0, 0.0]), Ok((-1.0, 1.0)));
        let (lo, hi) = auto(Axis::linear("G"), &[-2.0]).unwrap();
        assert!(close(lo, -2.1) && close(hi, -1.9));
    }

    #[test]
    fn unusable_ranges_are_errors_not_hangs() {
        let fixed = |a, b| Axis::linear("x").with_range(a, b).scaled_range(std::iter::empty());
        assert!(fixed(1.0, 1.0).unwrap_err().contains("empty or reversed"));
        assert!(Axis::log10("x").with_range(0.0, 1.0).scaled_range([].into_iter()).is_err());
        assert!(auto(Axis::linear("x"), &[-1e308, 1e308]).is_err());
        assert!(auto(Axis::linear("x"), &[5e-324, 1e-323]).is_err());
        assert!(auto(Axis::log10("x"), &[1e-300, 1e300]).is_err());
    }

    #[test]
    fn tick_labels_have_the_digits_of_the_step() {
        let labels: Vec<String> =
            [0.0, 0.02, 0.1].iter().map(|&v| tick_label(v, 0.02, 0.1)).collect();
        assert_eq!(labels, ["0.00", "0.02", "0.10"]);
        assert_eq!(tick_label(-0.2, 0.2, 1.0), "-0.2");
        assert_eq!(tick_label(20.0, 5.0, 22.5), "20");
        assert_eq!(tick_label(5e5, 5e5, 2e6), "5e5");
        assert_eq!(tick_label(1.5e-4, 5e-5, 2e-4), "1.5e-4");
        assert_eq!(tick_label(5e-5, 5e-5, 2e-4), "5e-5");
        let log = [1e-4, 0.001, 0.010000000000000002, 0.009999999999999998, 20.0, 1e4, 3e5, 1e-16];
        let labels: Vec<String> = log.map(|v| tick_label(v, v, v)).to_vec();
        assert_eq!(labels, ["1e-4", "0.001", "0.01", "0.01", "20", "10000", "3e5", "1e-16"]);
    }

    #[test]
    fn lines_break_at_skipped_points_and_are_clipped() {
        let pts = [Some((0.0, 0.0)), Some((2.0, 0.0)), None, Some((0.5, 0.5)), Some((0.6, 0.6))];
        let lines = clip_polyline(&pts, (0.0, 1.0), (0.0, 1.0));
        assert_eq!(lines, vec![vec![(0.0, 0.0), (1.0, 0.0)], vec![(0.5, 0.5), (0.6, 0.6)]]);
        let across = [Some((-1.0, 0.5)), Some((2.0, 0.5)), Some((3.0, 3.0))];
        assert_eq!(
            clip_polyline(&across, (0.0, 1.0), (0.0, 1.0)),
            vec![vec![(0.0, 0.5), (1.0, 0.5)]]
        );
        // A closed curve leaving the frame on one side comes back as one piece per visit.
        let closed = [(-2.0, 0.0), (0.0, 0.5), (2.0, 0.0), (0.0, -0.5), (-2.0, 0.0)].map(Some);
        assert_eq!(clip_polyline(&closed, (-1.0, 1.0), (-1.0, 1.0)).len(), 2);
    }
}
