//! Axes in data space: linear and log10 scales mapping data to pixels
//! (refusing what they cannot place: non-finite values, and non-positive
//! ones on a log axis), data extents, decade-snapped log domains with their
//! decade ticks, and "nice" 1-2-5 linear ticks.

use super::format::{decade_label, tick_label};

/// How an axis maps data to position.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScaleKind {
    Linear,
    Log10,
}

/// A map from the data interval `domain` onto the pixel interval `range`
/// (range may run backwards, as a y axis does).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    pub kind: ScaleKind,
    pub domain: (f64, f64),
    pub range: (f64, f64),
}

impl Scale {
    pub fn new(kind: ScaleKind, domain: (f64, f64), range: (f64, f64)) -> Self {
        Scale {
            kind,
            domain,
            range,
        }
    }

    /// Whether `v` can be placed at all on this kind of axis.
    pub fn accepts(kind: ScaleKind, v: f64) -> bool {
        v.is_finite() && (kind == ScaleKind::Linear || v > 0.0)
    }

    fn transform(&self, v: f64) -> f64 {
        match self.kind {
            ScaleKind::Linear => v,
            ScaleKind::Log10 => v.log10(),
        }
    }

    /// Pixel position of `v`, `None` if the axis cannot place it. Values
    /// outside the domain map outside the range (callers clip).
    pub fn map(&self, v: f64) -> Option<f64> {
        if !Self::accepts(self.kind, v) {
            return None;
        }
        let (t0, t1) = (self.transform(self.domain.0), self.transform(self.domain.1));
        let f = if t1 > t0 {
            (self.transform(v) - t0) / (t1 - t0)
        } else {
            0.5
        };
        let p = self.range.0 + f * (self.range.1 - self.range.0);
        p.is_finite().then_some(p)
    }

    /// Whether `v` lies in the domain (inclusive, with rounding slack).
    pub fn contains(&self, v: f64) -> bool {
        if !Self::accepts(self.kind, v) {
            return false;
        }
        let (t0, t1) = (self.transform(self.domain.0), self.transform(self.domain.1));
        let t = self.transform(v);
        let slack = 1e-9 * (t1 - t0).abs().max(f64::MIN_POSITIVE);
        t >= t0.min(t1) - slack && t <= t0.max(t1) + slack
    }

    /// The data value at pixel `p` (inverse of [`Scale::map`]); the tests'
    /// round trip.
    #[cfg(test)]
    pub fn invert(&self, p: f64) -> f64 {
        let (t0, t1) = (self.transform(self.domain.0), self.transform(self.domain.1));
        let span = self.range.1 - self.range.0;
        let f = if span != 0.0 {
            (p - self.range.0) / span
        } else {
            0.5
        };
        let t = t0 + f * (t1 - t0);
        match self.kind {
            ScaleKind::Linear => t,
            ScaleKind::Log10 => 10f64.powf(t),
        }
    }
}

/// A tick: where, and its label (empty for minor ticks).
#[derive(Debug, Clone, PartialEq)]
pub struct Tick {
    pub value: f64,
    pub label: String,
    pub major: bool,
}

/// (min, max) of the values a `kind` axis can place; `None` if there are none.
pub fn extent<'a>(
    kind: ScaleKind,
    values: impl IntoIterator<Item = &'a f64>,
) -> Option<(f64, f64)> {
    values
        .into_iter()
        .copied()
        .filter(|&v| Scale::accepts(kind, v))
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Merges two optional extents.
pub fn union(a: Option<(f64, f64)>, b: Option<(f64, f64)>) -> Option<(f64, f64)> {
    match (a, b) {
        (Some(a), Some(b)) => Some((a.0.min(b.0), a.1.max(b.1))),
        (a, None) => a,
        (None, b) => b,
    }
}

/// log10 of `v` snapped to an integer when within rounding of one.
fn log10_snapped(v: f64) -> f64 {
    let l = v.log10();
    if (l - l.round()).abs() < 1e-9 {
        l.round()
    } else {
        l
    }
}

/// The whole decades (as exponents) enclosing positive `min..=max`: at
/// least one decade wide.
pub fn log_decades(min: f64, max: f64) -> (i32, i32) {
    let lo = log10_snapped(min).floor().clamp(-300.0, 300.0) as i32;
    let hi = log10_snapped(max).ceil().clamp(-300.0, 300.0) as i32;
    if hi > lo { (lo, hi) } else { (lo, lo + 1) }
}

/// Ticks of the log axis over decades `lo..=hi`: a labelled major tick at
/// every `k`-th decade (k chosen for at most `max_labels` labels), the other
/// decades unlabelled, and minor ticks at 2..9 times each decade when the
/// axis spans at most six decades. Labels are plain decimals when every
/// labelled decade lies in 10⁻³..10⁴, else powers of ten.
pub fn log_ticks(lo: i32, hi: i32, max_labels: usize) -> Vec<Tick> {
    let span = (hi - lo).max(1) as usize;
    let k = span.div_ceil(max_labels.max(2) - 1).max(1) as i32;
    let labelled = |e: i32| (e - lo) % k == 0;
    let plain = (lo..=hi)
        .filter(|&e| labelled(e))
        .all(|e| (-3..=4).contains(&e));
    let mut ticks = Vec::new();
    for e in lo..=hi {
        let decade = 10f64.powi(e);
        ticks.push(Tick {
            value: decade,
            label: if labelled(e) {
                decade_label(e, plain)
            } else {
                String::new()
            },
            major: true,
        });
        if span <= 6 && e < hi {
            for m in 2..=9 {
                ticks.push(Tick {
                    value: m as f64 * decade,
                    label: String::new(),
                    major: false,
                });
            }
        }
    }
    ticks
}

/// The smallest "nice" step (1, 2 or 5 times a power of ten) that cuts
/// `span` into at most `target + 1` parts.
pub fn nice_step(span: f64, target: usize) -> f64 {
    let target = target.max(1) as f64;
    if !(span.is_finite() && span > 0.0) {
        return 1.0;
    }
    let mag = 10f64.powf((span / target).log10().floor());
    [1.0, 2.0, 5.0, 10.0, 20.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|&step| span / step <= target + 1.0)
        .unwrap_or(20.0 * mag)
}

/// A linear axis over `min..=max`: a domain padded by 4 % (not below zero
/// when all data are non-negative) and about `target` labelled ticks at the
/// multiples of a nice step inside it. A degenerate range (one value) is
/// widened around the value.
pub fn linear_axis(min: f64, max: f64, target: usize) -> ((f64, f64), Vec<Tick>) {
    // Clamped so that the span and the padding stay finite.
    const LIMIT: f64 = 1e300;
    let (mut lo, mut hi) = if min.is_finite() && max.is_finite() && min <= max {
        (min.clamp(-LIMIT, LIMIT), max.clamp(-LIMIT, LIMIT))
    } else {
        (0.0, 1.0)
    };
    if hi - lo <= 1e-12 * hi.abs().max(lo.abs()) {
        let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        let non_negative = lo >= 0.0;
        lo -= d;
        hi += d;
        if non_negative {
            lo = lo.max(0.0);
        }
    } else {
        let pad = 0.04 * (hi - lo);
        let non_negative = lo >= 0.0;
        lo -= pad;
        hi += pad;
        if non_negative {
            lo = lo.max(0.0);
        }
    }
    let step = nice_step(hi - lo, target.max(2));
    let (k0, k1) = ((lo / step - 1e-9).ceil(), (hi / step + 1e-9).floor());
    let domain = (lo, hi);
    let max_abs = domain.0.abs().max(domain.1.abs());
    if !(k1 - k0).is_finite() || k1 - k0 > 1000.0 {
        // Cannot happen for a nice step; never loop for long if it does.
        return (domain, Vec::new());
    }
    let ticks = (k0 as i64..=k1 as i64)
        .map(|k| {
            let value = k as f64 * step;
            Tick {
                value,
                label: tick_label(value, step, max_abs),
                major: true,
            }
        })
        .collect();
    (domain, ticks)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(ticks: &[Tick]) -> Vec<&str> {
        ticks
            .iter()
            .filter(|t| !t.label.is_empty())
            .map(|t| t.label.as_str())
            .collect()
    }

    #[test]
    fn log_decades_enclose_the_data() {
        assert_eq!(log_decades(0.013, 870.0), (-2, 3));
        assert_eq!(log_decades(0.01, 1000.0), (-2, 3));
        assert_eq!(log_decades(5.0, 5.0), (0, 1));
        assert_eq!(log_decades(1e-7, 3e-6), (-7, -5));
    }

    #[test]
    fn log_ticks_for_a_known_range() {
        let t = log_ticks(-2, 3, 8);
        assert_eq!(labels(&t), ["0.01", "0.1", "1", "10", "100", "1000"]);
        assert_eq!(t.iter().filter(|t| t.major).count(), 6);
        assert_eq!(t.iter().filter(|t| !t.major).count(), 5 * 8);
        assert!(t.iter().any(|t| (t.value - 0.02).abs() < 1e-15));
        let t = log_ticks(-7, -3, 8);
        assert_eq!(labels(&t), ["10⁻⁷", "10⁻⁶", "10⁻⁵", "10⁻⁴", "10⁻³"]);
    }

    #[test]
    fn wide_log_ranges_thin_their_labels() {
        let t = log_ticks(-12, 4, 6);
        assert_eq!(labels(&t), ["10⁻¹²", "10⁻⁸", "10⁻⁴", "10⁰", "10⁴"]);
        assert_eq!(t.iter().filter(|t| t.major).count(), 17);
        assert!(t.iter().all(|t| t.major), "no minor ticks over 16 decades");
    }

    #[test]
    fn linear_ticks_are_nice() {
        let (d, t) = linear_axis(0.0, 97.0, 5);
        assert_eq!(d.0, 0.0);
        assert!((d.1 - 100.88).abs() < 1e-9);
        assert_eq!(labels(&t), ["0", "20", "40", "60", "80", "100"]);
        let (d, t) = linear_axis(0.0049, 0.0052, 5);
        assert!(d.0 <= 0.0049 && d.1 >= 0.0052);
        assert_eq!(labels(&t), ["0.0049", "0.0050", "0.0051", "0.0052"]);
        let (d, t) = linear_axis(-3.0, 2.0, 5);
        assert!((d.0 + 3.2).abs() < 1e-12 && (d.1 - 2.2).abs() < 1e-12);
        assert_eq!(labels(&t), ["−3", "−2", "−1", "0", "1", "2"]);
    }

    #[test]
    fn nice_steps_keep_to_the_target() {
        assert_eq!(nice_step(100.0, 5), 20.0);
        assert_eq!(nice_step(0.00313, 10), 5e-4);
        assert_eq!(nice_step(7.0, 10), 1.0);
        assert_eq!(nice_step(0.0, 5), 1.0);
        for span in [0.013, 1.7, 33.0, 999.0, 4.2e7] {
            for target in 2..10 {
                let n = span / nice_step(span, target);
                assert!(
                    n <= target as f64 + 1.0 && n >= target as f64 / 5.0,
                    "{span} {target}: {n}"
                );
            }
        }
    }

    #[test]
    fn degenerate_linear_ranges_widen() {
        let (d, _) = linear_axis(5.0, 5.0, 5);
        assert!(d.0 < 5.0 && d.1 > 5.0 && d.0 >= 0.0);
        let (d, _) = linear_axis(0.0, 0.0, 5);
        assert!(d.0 == 0.0 && d.1 >= 1.0);
        let (d, t) = linear_axis(-f64::MAX, f64::MAX, 5);
        assert!(d.0.is_finite() && d.1.is_finite() && !t.is_empty() && t.len() <= 7);
        let (d, _) = linear_axis(f64::NAN, 1.0, 5);
        assert!(d.0 == 0.0 && (d.1 - 1.04).abs() < 1e-12);
    }

    #[test]
    fn scales_refuse_what_they_cannot_place() {
        let s = Scale::new(ScaleKind::Log10, (0.01, 1000.0), (0.0, 500.0));
        assert_eq!(s.map(0.01), Some(0.0));
        assert_eq!(s.map(1000.0), Some(500.0));
        assert!((s.map(1.0).unwrap() - 200.0).abs() < 1e-9);
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert_eq!(s.map(bad), None);
            assert!(!s.contains(bad));
        }
        assert!((s.invert(200.0) - 1.0).abs() < 1e-12);
        let y = Scale::new(ScaleKind::Linear, (0.0, 10.0), (400.0, 0.0));
        assert_eq!(y.map(-5.0), Some(600.0));
        assert!(!y.contains(-5.0) && y.contains(10.0));
        assert_eq!(y.map(f64::NEG_INFINITY), None);
    }

    #[test]
    fn extents_skip_unplaceable_values() {
        let v = [f64::NAN, -2.0, 0.0, 3.0, f64::INFINITY, 0.5];
        assert_eq!(extent(ScaleKind::Log10, &v), Some((0.5, 3.0)));
        assert_eq!(extent(ScaleKind::Linear, &v), Some((-2.0, 3.0)));
        assert_eq!(extent(ScaleKind::Log10, &[0.0, -1.0]), None);
        assert_eq!(union(None, Some((1.0, 2.0))), Some((1.0, 2.0)));
    }
}
