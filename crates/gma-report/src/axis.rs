//! Axes of line figures: linear or log10 scales, automatic ranges, tick positions and labels.
//!
//! Everything here is pure arithmetic, kept apart from the drawing so that it can be tested.
//! Figures are drawn in *scaled* coordinates — the value itself on a linear axis, its log10 on
//! a log axis — so that clipping, margins and ticks work the same way on both scales.

/// Relative margin added on each side of the data by automatic ranges (5 % of the span, in
/// data units on linear axes and in decades on log axes).
pub const AUTO_MARGIN: f64 = 0.05;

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
}

/// The automatic range of `values` on `scale`, in data units, with [`AUTO_MARGIN`] on each side.
///
/// Values the scale cannot show (non-finite; non-positive on a log axis) are ignored, and
/// `None` is returned when none is left. On a log axis the margin is measured in decades, so
/// the result is `(min / 10^m, max · 10^m)` with `m = AUTO_MARGIN · log10(max / min)`. When all
/// values are equal the range is widened to half a decade on each side (log) or to 5 % of the
/// value (linear; ±1 around zero), so that the axis is never degenerate.
pub fn auto_range(scale: Scale, values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = scaled_extent(scale, values)?;
    let (lo, hi) = pad_scaled(scale, lo, hi);
    Some((scale.from_scaled(lo), scale.from_scaled(hi)))
}

/// The smallest and largest scaled coordinate of the values the scale can show.
pub(crate) fn scaled_extent(
    scale: Scale,
    values: impl IntoIterator<Item = f64>,
) -> Option<(f64, f64)> {
    values.into_iter().filter_map(|v| scale.to_scaled(v)).fold(None, |acc, s| match acc {
        None => Some((s, s)),
        Some((lo, hi)) => Some((lo.min(s), hi.max(s))),
    })
}

/// Adds the automatic margin to a scaled extent, widening degenerate extents.
pub(crate) fn pad_scaled(scale: Scale, lo: f64, hi: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > 0.0 {
        let pad = AUTO_MARGIN * span;
        return (lo - pad, hi + pad);
    }
    match scale {
        Scale::Log10 => (lo - 0.5, hi + 0.5),
        Scale::Linear if lo == 0.0 => (-1.0, 1.0),
        Scale::Linear => {
            let pad = AUTO_MARGIN * lo.abs();
            (lo - pad, hi + pad)
        }
    }
}

/// Tick marks of an axis, in scaled coordinates.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Ticks {
    /// Labelled ticks: scaled position and label.
    pub major: Vec<(f64, String)>,
    /// Unlabelled ticks (the 2…9 multiples between decades on a log axis), scaled positions.
    pub minor: Vec<f64>,
}

/// Ticks for the scaled range `[lo, hi]` of an axis.
///
/// Linear axes get "nice" steps (1, 2 or 5 times a power of ten) giving about five to eight
/// labels. Log axes get a label at every decade (every second or third one when the range spans
/// many decades) and minor ticks at 2…9 times each decade; a range narrower than two decades
/// also labels the 2 and 5 multiples so that it never ends up with a single label.
pub fn ticks(scale: Scale, lo: f64, hi: f64) -> Ticks {
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    if !(lo.is_finite() && hi.is_finite()) || hi == lo {
        return Ticks::default();
    }
    match scale {
        Scale::Linear => linear_ticks(lo, hi),
        Scale::Log10 => log_ticks(lo, hi),
    }
}

/// A "nice" step (1, 2 or 5 times a power of ten) close to `span / target`.
pub fn nice_step(span: f64, target: usize) -> f64 {
    let raw = span / target.max(1) as f64;
    let magnitude = 10f64.powf(raw.log10().floor());
    let f = raw / magnitude;
    let nice = if f < 1.5 {
        1.0
    } else if f < 3.0 {
        2.0
    } else if f < 7.0 {
        5.0
    } else {
        10.0
    };
    nice * magnitude
}

fn linear_ticks(lo: f64, hi: f64) -> Ticks {
    let step = nice_step(hi - lo, 6);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    let largest = lo.abs().max(hi.abs());
    let major = (first..=last)
        .map(|k| {
            // Multiplying rather than accumulating keeps 0.1·3 from drifting to 0.30000000000000004.
            let v = k as f64 * step;
            let v = if v.abs() < step * 1e-9 { 0.0 } else { v };
            (v, format_tick(v, step, largest))
        })
        .collect();
    Ticks { major, minor: Vec::new() }
}

fn log_ticks(lo: f64, hi: f64) -> Ticks {
    let first = lo.ceil() as i64;
    let last = hi.floor() as i64;
    let decades = hi - lo;
    let every = if decades > 16.0 {
        4
    } else if decades > 10.0 {
        3
    } else if decades > 7.0 {
        2
    } else {
        1
    };
    let mut major: Vec<(f64, String)> = (first..=last)
        .filter(|k| k.rem_euclid(every) == 0)
        .map(|k| (k as f64, format_power_of_ten(k)))
        .collect();
    let mut minor = Vec::new();
    for k in (lo.floor() as i64)..=(hi.ceil() as i64) {
        for m in 2..=9 {
            let s = (f64::from(m) * 10f64.powi(k as i32)).log10();
            if s < lo || s > hi {
                continue;
            }
            if decades < 2.0 && (m == 2 || m == 5) {
                let v = f64::from(m) * 10f64.powi(k as i32);
                major.push((s, format_log_value(v, k)));
            } else if decades <= 10.0 {
                minor.push(s);
            }
        }
    }
    major.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ticks { major, minor }
}

/// Labels a linear tick `v` of a scale with step `step` whose largest magnitude is `largest`:
/// plain decimals with as many digits as the step needs, or `m.mme±x` when the values are very
/// large or very small.
pub(crate) fn format_tick(v: f64, step: f64, largest: f64) -> String {
    if !(1e-3..1e5).contains(&largest) {
        if v == 0.0 {
            return "0".to_owned();
        }
        let exp = v.abs().log10().floor();
        // Digits of the mantissa needed to tell neighbouring ticks apart.
        let digits = ((exp - step.log10().floor()).max(0.0) as usize).min(6);
        return trim_exponent(&format!("{v:.digits$e}"));
    }
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    format!("{v:.decimals$}")
}

/// Labels the decade 10^k: plain decimals from 0.001 to 10000, scientific beyond.
fn format_power_of_ten(k: i64) -> String {
    format_log_value(10f64.powi(k as i32), k)
}

/// Labels a log-axis value `v` lying in the decade 10^k.
fn format_log_value(v: f64, k: i64) -> String {
    if (-3..=4).contains(&k) {
        let decimals = (-k).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        trim_exponent(&format!("{v:e}"))
    }
}

/// Rust writes `1.5e6` and `2e-7` already; this only removes a mantissa's trailing `.0`.
fn trim_exponent(s: &str) -> String {
    match s.split_once('e') {
        Some((m, e)) if m.contains('.') => {
            let m = m.trim_end_matches('0').trim_end_matches('.');
            format!("{m}e{e}")
        }
        _ => s.to_owned(),
    }
}

/// Clips the segment `a`–`b` to the rectangle `[x0, x1] × [y0, y1]` (Liang–Barsky), returning
/// the visible part or `None` when the segment lies outside.
pub(crate) fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (p, q) in [(-dx, a.0 - x0), (dx, x1 - a.0), (-dy, a.1 - y0), (dy, y1 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    // Endpoints that are not cut are returned as given, bit for bit, so that consecutive
    // segments of a polyline still meet exactly and are drawn as one line.
    let at = |t: f64| (a.0 + t * dx, a.1 + t * dy);
    let start = if t0 == 0.0 { a } else { at(t0) };
    let end = if t1 == 1.0 { b } else { at(t1) };
    Some((start, end))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
    }

    #[test]
    fn log_range_uses_positive_data_only_with_a_margin_in_decades() {
        let data = [-5.0, 0.0, 0.01, f64::NAN, 10.0, f64::INFINITY, 1.0];
        let (lo, hi) = auto_range(Scale::Log10, data).unwrap();
        // Data span three decades (0.01 to 10), so the margin is 0.15 decade on each side.
        assert!(close(lo.log10(), -2.15), "{lo}");
        assert!(close(hi.log10(), 1.15), "{hi}");
    }

    #[test]
    fn log_range_of_a_single_value_is_one_decade_wide() {
        let (lo, hi) = auto_range(Scale::Log10, [3.0, 3.0]).unwrap();
        assert!(close(lo, 3.0 / 10f64.sqrt()) && close(hi, 3.0 * 10f64.sqrt()));
    }

    #[test]
    fn log_range_without_positive_data_is_none() {
        assert_eq!(auto_range(Scale::Log10, [0.0, -1.0, f64::NAN]), None);
        assert_eq!(auto_range(Scale::Linear, [f64::NAN]), None);
        assert_eq!(auto_range(Scale::Linear, []), None);
    }

    #[test]
    fn linear_range_has_five_percent_margin_and_never_collapses() {
        let (lo, hi) = auto_range(Scale::Linear, [0.0, 10.0, -f64::INFINITY]).unwrap();
        assert!(close(lo, -0.5) && close(hi, 10.5));
        assert_eq!(auto_range(Scale::Linear, [0.0, 0.0]), Some((-1.0, 1.0)));
        let (lo, hi) = auto_range(Scale::Linear, [-2.0]).unwrap();
        assert!(close(lo, -2.1) && close(hi, -1.9));
    }

    #[test]
    fn nice_steps_are_one_two_or_five_times_a_power_of_ten() {
        assert!(close(nice_step(0.1, 6), 0.02));
        assert!(close(nice_step(22.5, 6), 5.0));
        assert!(close(nice_step(1.0, 6), 0.2));
        assert!(close(nice_step(700.0, 6), 100.0));
    }

    #[test]
    fn linear_ticks_are_labelled_with_the_digits_of_the_step() {
        let t = ticks(Scale::Linear, -0.005, 0.105);
        let labels: Vec<&str> = t.major.iter().map(|(_, l)| l.as_str()).collect();
        assert_eq!(labels, ["0.00", "0.02", "0.04", "0.06", "0.08", "0.10"]);
        assert_eq!(t.major[0].0, 0.0);
        let t = ticks(Scale::Linear, 0.0, 2.0e6);
        assert_eq!(t.major[1].1, "5e5");
        assert_eq!(t.major.last().unwrap().1, "2e6");
        assert_eq!(ticks(Scale::Linear, 1.0, 1.0), Ticks::default());
    }

    #[test]
    fn log_ticks_label_decades_and_mark_multiples() {
        let t = ticks(Scale::Log10, -2.15, 1.15);
        let labels: Vec<&str> = t.major.iter().map(|(_, l)| l.as_str()).collect();
        assert_eq!(labels, ["0.01", "0.1", "1", "10"]);
        // Eight multiples in each of the three full decades, plus 8e-3 and 9e-3 above
        // 10^-2.15 ≈ 7.08e-3; 20 is beyond 10^1.15 ≈ 14.1.
        assert_eq!(t.minor.len(), 26);
        let t = ticks(Scale::Log10, 0.2, 1.2);
        let labels: Vec<&str> = t.major.iter().map(|(_, l)| l.as_str()).collect();
        assert_eq!(labels, ["2", "5", "10"]);
        let t = ticks(Scale::Log10, -9.0, 9.0);
        assert_eq!(t.major.first().unwrap().1, "1e-8");
        assert!(t.minor.is_empty());
    }

    #[test]
    fn clipping_keeps_the_visible_part_of_a_segment() {
        let r = clip_segment((-1.0, 0.5), (2.0, 0.5), (0.0, 1.0), (0.0, 1.0)).unwrap();
        assert_eq!(r, ((0.0, 0.5), (1.0, 0.5)));
        assert_eq!(clip_segment((2.0, 2.0), (3.0, 3.0), (0.0, 1.0), (0.0, 1.0)), None);
        let inside = ((0.2, 0.2), (0.8, 0.9));
        assert_eq!(clip_segment(inside.0, inside.1, (0.0, 1.0), (0.0, 1.0)), Some(inside));
    }
}
