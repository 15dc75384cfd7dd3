//! Axes of line figures, tick labels, and the one clipper of lines to a frame. Ranges are in
//! *scaled* coordinates (the value, or its log10), so that margins and clipping work alike on
//! both scales; ticks are plotters' key points, labelled by plotters' `FloatPrettyPrinter`.

use std::cmp::Ordering;

use plotters::data::float::FloatPrettyPrinter;

type Range = (f64, f64);

/// The scale of an axis: values placed proportionally to themselves or to their log10.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) enum Scale {
    #[default]
    Linear,
    Log10,
}

impl Scale {
    /// The drawing coordinate of `v`, or `None` where the scale cannot show it.
    pub(crate) fn scaled(self, v: f64) -> Option<f64> {
        match self {
            Scale::Linear => v.is_finite().then_some(v),
            Scale::Log10 => (v.is_finite() && v > 0.0).then(|| v.log10()),
        }
    }

    /// The data value of the drawing coordinate `s`.
    pub(crate) fn unscaled(self, s: f64) -> f64 {
        if self == Scale::Log10 { 10f64.powf(s) } else { s }
    }
}

/// One axis of a line panel: its label, which should carry the unit (e.g. `"σ22 (MPa)"`),
/// scale and range. An automatic range fits the data with a margin of 5 % of its span (in
/// decades on a log axis) on each side; non-positive values cannot be shown on a log axis.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Axis {
    pub(crate) label: String,
    pub(crate) scale: Scale,
    range: Option<(f64, f64)>,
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

    /// Fixes the range to `[min, max]` (positive on a log axis); curves are clipped to it.
    pub fn with_range(self, min: f64, max: f64) -> Self {
        Self { range: Some((min, max)), ..self }
    }

    pub(crate) fn fixed_scaled(&self) -> Option<(f64, f64)> {
        let (a, b) = self.range?;
        Some((self.scale.scaled(a)?, self.scale.scaled(b)?))
    }

    /// The scaled range: the fixed one, or `values` (scaled) with the margin, all-equal values
    /// widened by half a decade (log) or 5 % (linear; ±1 at zero). Errors give the reason: a
    /// fixed range empty, reversed or not showable, or a range plotters cannot place ticks in.
    pub(crate) fn scaled_range(&self, values: impl Iterator<Item = f64>) -> Result<Range, String> {
        let (lo, hi) = if let Some((a, b)) = self.range {
            let what = format!("axis range ({a}, {b})");
            let (lo, hi) =
                self.fixed_scaled().ok_or(format!("{what} cannot be shown on this scale"))?;
            if lo >= hi {
                return Err(format!("{what} is empty or reversed"));
            }
            (lo, hi)
        } else {
            let (lo, hi) = values.fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(v), h.max(v)));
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
        // plotters' key-point search needs a finite span of normal numbers.
        let (a, b) = (self.scale.unscaled(lo), self.scale.unscaled(hi));
        let normal = |v: f64| v.is_finite() && (v == 0.0 || v.abs() >= f64::MIN_POSITIVE);
        if (hi - lo).is_normal() && normal(a) && normal(b) && (b - a).is_normal() {
            Ok((lo, hi))
        } else {
            Err(format!("axis range ({a}, {b}) is too wide or too narrow to draw"))
        }
    }
}

/// Labels tick `v`, `step` from the next, on an axis reaching `largest`: with the decimals of
/// the step, or as `1.5e6` when very large or small. A log tick is its own step (`v, v, v`).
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

/// Splits a polyline at its missing points and clips it to `xr × yr` (Liang–Barsky), returning
/// the visible pieces. plotters does not clip: it clamps each point into the plotting area,
/// which would run a line that leaves a fixed range along the frame.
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
        // 0 · dx leaves `a` as it is; `b` is kept exactly rather than recomputed.
        let at = |t: f64| if t == 1.0 { b } else { (a.0 + t * dx, a.1 + t * dy) };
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

    fn auto(axis: Axis, data: &[f64]) -> Result<Range, String> {
        axis.scaled_range(data.iter().filter_map(|&v| axis.scale.scaled(v)))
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
        let g = Axis::linear("G");
        assert!(close(auto(g.clone(), &[0.0, 10.0, -f64::INFINITY]).unwrap(), (-0.5, 10.5)));
        assert_eq!(auto(g.clone(), &[0.0, 0.0]), Ok((-1.0, 1.0)));
        assert!(close(auto(g, &[-2.0]).unwrap(), (-2.1, -1.9)));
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
        let pts = [Some((0.0, 0.0)), Some((2.0, 0.0)), None, Some((0.5, 0.5)), Some((0.6, 0.6))];
        let unit = (0.0, 1.0);
        let lines = clip_polyline(&pts, unit, unit);
        assert_eq!(lines, vec![vec![(0.0, 0.0), (1.0, 0.0)], vec![(0.5, 0.5), (0.6, 0.6)]]);
        let across = [Some((-1.0, 0.5)), Some((2.0, 0.5)), Some((3.0, 3.0))];
        assert_eq!(clip_polyline(&across, unit, unit), vec![vec![(0.0, 0.5), (1.0, 0.5)]]);
        // A closed curve leaving the frame on both sides comes back as one piece per visit.
        let closed = [(-2.0, 0.0), (0.0, 0.5), (2.0, 0.0), (0.0, -0.5), (-2.0, 0.0)].map(Some);
        assert_eq!(clip_polyline(&closed, (-1.0, 1.0), (-1.0, 1.0)).len(), 2);
    }
}
