//! The parsed recording: named axes of samples in the internal scale (rate
//! in deg/h, or accumulated angle in arcsec), with the sample rate and what
//! the time column, if any, said about it.

use serde::Serialize;

use super::RecordingError;
use super::gaps::GapPolicy;
use super::units::{InputKind, Unit, check_unit_for_kind};

/// Columns as parsed, in the file's units, before any conversion.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Axis names, one per column of `columns`.
    pub names: Vec<String>,
    pub columns: Vec<Vec<f64>>,
    /// The time column in seconds since its first value, if the CSV had
    /// one.
    pub time: Option<Vec<f64>>,
    /// The time column's first value, s (its own origin: Unix time or
    /// not).
    pub time_origin_s: Option<f64>,
}

/// How the samples of a [`Recording`] are held.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Signal {
    /// Angular rate in deg/h (from rate or increment input).
    RateDph,
    /// Accumulated angle in arcsec (from angle input).
    AngleArcsec,
}

impl Signal {
    /// The stored name (also the serialised form).
    pub fn as_str(self) -> &'static str {
        match self {
            Signal::RateDph => "rate_dph",
            Signal::AngleArcsec => "angle_arcsec",
        }
    }

    /// The inverse of [`Signal::as_str`].
    pub fn parse(s: &str) -> Option<Self> {
        [Signal::RateDph, Signal::AngleArcsec]
            .into_iter()
            .find(|x| x.as_str() == s)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub name: String,
    pub values: Vec<f64>,
}

/// What the declared sample rate and a CSV time column agree on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimingReport {
    /// Sample rate measured from the median time step, Hz.
    pub measured_rate_hz: f64,
    /// Where the recording's sample rate came from.
    pub rate_source: RateSource,
    /// The first time of the column as a Unix time, s, when it reads as
    /// one (between 1973 and 2286); `None` for a time that starts near 0.
    pub starts_at_unix_s: Option<f64>,
    /// Places where the time step exceeds 1.5 sample periods.
    pub gaps: Vec<Gap>,
    /// RMS of the time steps' departures from the sample period, over
    /// the steps that are not gaps, s.
    pub jitter_rms_s: f64,
    /// The largest such departure, s.
    pub jitter_max_s: f64,
}

/// Jitter RMS, as a fraction of the period, above which a report warns.
const JITTER_WARN_FRACTION: f64 = 0.05;

impl TimingReport {
    /// A warning when the time steps jitter by more than 5 % of the period
    /// RMS: the Allan variance takes the samples as evenly spaced.
    pub fn jitter_warning(&self) -> Option<String> {
        let period = 1.0 / self.measured_rate_hz;
        (self.jitter_rms_s > JITTER_WARN_FRACTION * period).then(|| {
            format!(
                "the time steps jitter by {} s RMS ({:.1} % of the {} s period; the worst by {} s): \
                 the Allan variance takes the samples as evenly spaced, so its shortest taus \
                 are the least trustworthy",
                super::seconds(self.jitter_rms_s),
                100.0 * self.jitter_rms_s / period,
                super::seconds(period),
                super::seconds(self.jitter_max_s)
            )
        })
    }
}

/// Where a recording's sample rate came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RateSource {
    /// Given by the caller (and checked against the time column, if any).
    Declared,
    /// Measured from the time column: the mean step over a record without
    /// gaps, else the median step, to 9 significant digits.
    TimeColumn,
}

/// Unix times (s) a time column's first value may take to be read as
/// absolute: 1973-03-03 to 2286-11-20. A relative time starts near 0, and
/// an uptime clock stays well below 1e8 s (three years).
const UNIX_TIME_RANGE_S: std::ops::Range<f64> = 1e8..1e10;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Gap {
    /// Index of the last sample before the gap (0 is the first).
    pub after_sample: usize,
    /// Time of the last sample before the gap, s after the first sample.
    pub after_s: f64,
    /// Length of the gap, s.
    pub length_s: f64,
}

/// How to read a parsed [`Table`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordingOptions {
    /// The sample rate, Hz; `None` measures it from the time column.
    pub sample_rate_hz: Option<f64>,
    pub kind: InputKind,
    pub unit: Unit,
    /// Fewest samples per axis accepted.
    pub min_samples: usize,
    /// Whether a time column with gaps is refused, or the recording kept
    /// for [`split_at_gaps`](super::gaps::split_at_gaps).
    pub gaps: GapPolicy,
}

/// A validated recording in the internal scale.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    pub sample_rate_hz: f64,
    pub kind: InputKind,
    pub unit: Unit,
    pub signal: Signal,
    pub axes: Vec<Axis>,
    pub timing: Option<TimingReport>,
}

/// Fewest samples any recording may have: a few Allan taus need this many.
pub const MIN_SAMPLES: usize = 16;

/// Checks the sample rate parameter.
pub fn check_sample_rate(hz: f64) -> Result<f64, RecordingError> {
    if hz.is_finite() && hz > 0.0 {
        Ok(hz)
    } else {
        Err(RecordingError::BadSampleRate(hz))
    }
}

impl Recording {
    /// Converts a parsed table into the internal scale after checking the
    /// options against it.
    pub fn from_table(table: Table, opts: &RecordingOptions) -> Result<Self, RecordingError> {
        let declared = opts.sample_rate_hz.map(check_sample_rate).transpose()?;
        check_unit_for_kind(opts.kind, opts.unit)?;
        let n = table.columns.first().map_or(0, Vec::len);
        let min = opts.min_samples.max(MIN_SAMPLES);
        if n < min {
            return Err(RecordingError::TooFewSamples {
                got: n,
                min,
                why: "",
            });
        }
        let timing = table
            .time
            .as_deref()
            .map(|t| check_timing(t, table.time_origin_s, declared))
            .transpose()?;
        if let Some(t) = &timing
            && opts.gaps == GapPolicy::Refuse
            && let Some(first) = t.gaps.first()
        {
            return Err(RecordingError::Gaps {
                count: t.gaps.len(),
                after_sample: first.after_sample,
                after_s: first.after_s,
                length_s: first.length_s,
            });
        }
        let fs = declared
            .or(timing.as_ref().map(|t| t.measured_rate_hz))
            .ok_or(RecordingError::NoSampleRate)?;
        let factor = opts.unit.to_internal();
        let (signal, factor) = match opts.kind {
            InputKind::Rate => (Signal::RateDph, factor),
            // arcsec per sample times samples per second is arcsec/s = deg/h.
            InputKind::Increment => (Signal::RateDph, factor * fs),
            InputKind::Angle => (Signal::AngleArcsec, factor),
        };
        let axes = table
            .names
            .into_iter()
            .zip(table.columns)
            .map(|(name, mut values)| {
                if factor != 1.0 {
                    values.iter_mut().for_each(|v| *v *= factor);
                }
                Axis { name, values }
            })
            .collect();
        Ok(Recording {
            sample_rate_hz: fs,
            kind: opts.kind,
            unit: opts.unit,
            signal,
            axes,
            timing,
        })
    }

    pub fn n_samples(&self) -> usize {
        self.axes.first().map_or(0, |a| a.values.len())
    }

    pub fn duration_s(&self) -> f64 {
        self.n_samples() as f64 / self.sample_rate_hz
    }

    /// Time from the first sample to the end of the last, s: the duration
    /// plus the time column's gaps.
    pub fn span_s(&self) -> f64 {
        let gaps: f64 = self
            .timing
            .as_ref()
            .map_or(0.0, |t| t.gaps.iter().map(|g| g.length_s).sum());
        self.duration_s() + gaps
    }

    /// When the recording started, as its time column says (Unix time,
    /// microseconds); `None` without an absolute time.
    pub fn recorded_start_us(&self) -> Option<i64> {
        self.timing
            .as_ref()
            .and_then(|t| t.starts_at_unix_s)
            .map(|s| (s * 1e6).round() as i64)
    }
}

/// Checks a time column (s, increasing) against the declared rate, or
/// measures the rate from it when none is declared.
fn check_timing(
    t: &[f64],
    origin_s: Option<f64>,
    declared_hz: Option<f64>,
) -> Result<TimingReport, RecordingError> {
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let starts_at_unix_s = origin_s.filter(|t0| UNIX_TIME_RANGE_S.contains(t0));
    if steps.is_empty() {
        let measured_rate_hz = declared_hz.ok_or(RecordingError::NoSampleRate)?;
        return Ok(TimingReport {
            measured_rate_hz,
            rate_source: RateSource::Declared,
            starts_at_unix_s,
            gaps: Vec::new(),
            jitter_rms_s: 0.0,
            jitter_max_s: 0.0,
        });
    }
    let mid = steps.len() / 2;
    let (_, median, _) = steps.select_nth_unstable_by(mid, f64::total_cmp);
    let median_step = *median;
    let median_rate_hz = 1.0 / median_step;
    let (rate_source, period) = match declared_hz {
        Some(declared_hz) => {
            if (median_rate_hz - declared_hz).abs() > 0.01 * declared_hz {
                return Err(RecordingError::RateMismatch {
                    declared_hz,
                    measured_hz: median_rate_hz,
                });
            }
            (RateSource::Declared, 1.0 / declared_hz)
        }
        None => (RateSource::TimeColumn, median_step),
    };
    let gaps: Vec<Gap> = t
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[1] - w[0] > 1.5 * period)
        .map(|(i, w)| Gap {
            after_sample: i,
            after_s: w[0],
            length_s: w[1] - w[0] - period,
        })
        .collect();
    let measured_rate_hz = match rate_source {
        RateSource::Declared => median_rate_hz,
        // Over a record without gaps the mean step is the precise one (a
        // printed time column rounds every step; the ends carry the whole
        // span). Nine digits keep a rate such as 100 Hz exact.
        RateSource::TimeColumn => {
            let span = t[t.len() - 1] - t[0];
            let hz = if gaps.is_empty() {
                (t.len() - 1) as f64 / span
            } else {
                median_rate_hz
            };
            round_significant(hz, 9)
        }
    };
    let (jitter_rms_s, jitter_max_s) = jitter(t, 1.0 / measured_rate_hz, 1.5 * period);
    Ok(TimingReport {
        measured_rate_hz,
        rate_source,
        starts_at_unix_s,
        gaps,
        jitter_rms_s,
        jitter_max_s,
    })
}

/// RMS and largest departure of the steps of `t` from `period`, over the
/// steps no longer than `gap_step` (gaps are reported on their own).
fn jitter(t: &[f64], period: f64, gap_step: f64) -> (f64, f64) {
    let (mut sum_sq, mut max, mut n) = (0.0f64, 0.0f64, 0usize);
    for w in t.windows(2) {
        let step = w[1] - w[0];
        if step > gap_step {
            continue;
        }
        let d = (step - period).abs();
        sum_sq += d * d;
        max = max.max(d);
        n += 1;
    }
    if n == 0 {
        return (0.0, 0.0);
    }
    ((sum_sq / n as f64).sqrt(), max)
}

fn round_significant(x: f64, digits: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(digits - 1 - x.abs().log10().floor() as i32);
    (x * scale).round() / scale
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(values: Vec<f64>, time: Option<Vec<f64>>) -> Table {
        Table {
            names: vec!["x".into()],
            columns: vec![values],
            time_origin_s: time.as_ref().map(|_| 0.0),
            time,
        }
    }

    fn opts(kind: InputKind, unit: Unit) -> RecordingOptions {
        RecordingOptions {
            sample_rate_hz: Some(100.0),
            kind,
            unit,
            min_samples: 0,
            gaps: crate::recording::GapPolicy::Refuse,
        }
    }

    #[test]
    fn increments_become_rates_in_deg_per_hour() {
        let r = Recording::from_table(
            table(vec![0.01; 20], None),
            &opts(InputKind::Increment, Unit::Arcsec),
        )
        .unwrap();
        assert_eq!(r.signal, Signal::RateDph);
        // 0.01 arcsec every 10 ms = 1 arcsec/s = 1 deg/h.
        assert!(r.axes[0].values.iter().all(|v| (v - 1.0).abs() < 1e-12));
    }

    #[test]
    fn jitter_is_the_steps_departure_from_the_period_without_gaps() {
        // 100 Hz, every fourth stamp 2 ms late, one 1 s gap.
        let mut t: Vec<f64> = (0..400)
            .map(|i| i as f64 * 0.01 + if i % 4 == 1 { 0.002 } else { 0.0 })
            .collect();
        for v in t.iter_mut().skip(200) {
            *v += 1.0;
        }
        let mut o = opts(InputKind::Rate, Unit::DegPerS);
        o.gaps = GapPolicy::Split;
        o.sample_rate_hz = Some(100.0);
        let timing = Recording::from_table(table(vec![1.0; 400], Some(t)), &o)
            .unwrap()
            .timing
            .unwrap();
        // Of the 398 steps besides the gap, the 200 into and out of the 100
        // late stamps are 2 ms off.
        assert!((timing.jitter_max_s - 0.002).abs() < 1e-12);
        let expected = (0.002f64 * 0.002 * 200.0 / 398.0).sqrt();
        assert!((timing.jitter_rms_s - expected).abs() < 1e-6 * expected);
        let warning = timing.jitter_warning().unwrap();
        assert!(warning.contains("14.2 % of the 0.01 s period"), "{warning}");
        // Steady stamps: no jitter, no warning.
        let steady: Vec<f64> = (0..50).map(|i| i as f64 * 0.01).collect();
        let timing = Recording::from_table(table(vec![1.0; 50], Some(steady)), &o)
            .unwrap()
            .timing
            .unwrap();
        assert!(timing.jitter_rms_s < 1e-15 && timing.jitter_warning().is_none());
    }

    #[test]
    fn time_column_checks_rate_and_reports_gaps() {
        let mut t: Vec<f64> = (0..20).map(|i| i as f64 * 0.01).collect();
        for v in t.iter_mut().skip(10) {
            *v += 0.05;
        }
        // Refused by default, with where the gap is.
        let err = Recording::from_table(
            table(vec![1.0; 20], Some(t.clone())),
            &opts(InputKind::Rate, Unit::DegPerS),
        )
        .unwrap_err();
        assert!(
            matches!(
                err,
                RecordingError::Gaps {
                    count: 1,
                    after_sample: 9,
                    ..
                }
            ),
            "{err}"
        );
        assert!(err.to_string().contains("--gaps split"), "{err}");
        let mut split = opts(InputKind::Rate, Unit::DegPerS);
        split.gaps = GapPolicy::Split;
        let r = Recording::from_table(table(vec![1.0; 20], Some(t.clone())), &split).unwrap();
        let timing = r.timing.unwrap();
        assert_eq!(timing.gaps.len(), 1);
        assert_eq!(timing.gaps[0].after_sample, 9);
        assert!((timing.gaps[0].length_s - 0.05).abs() < 1e-9);
        let mut o = split;
        o.sample_rate_hz = Some(200.0);
        let err = Recording::from_table(table(vec![1.0; 20], Some(t)), &o).unwrap_err();
        assert!(matches!(err, RecordingError::RateMismatch { .. }), "{err}");
    }

    #[test]
    fn without_a_declared_rate_the_time_column_gives_it() {
        let mut o = opts(InputKind::Increment, Unit::Arcsec);
        o.sample_rate_hz = None;
        o.gaps = GapPolicy::Split;
        // A column printed to the microsecond at 250 Hz, from a Unix time:
        // every step rounds, the mean over the record does not.
        let t: Vec<f64> = (0..1000)
            .map(|i| f64::from(i) * 0.004 + if i % 3 == 1 { 1e-6 } else { 0.0 })
            .collect();
        let mut tab = table(vec![0.004; 1000], Some(t));
        tab.time_origin_s = Some(1.7e9);
        let r = Recording::from_table(tab, &o).unwrap();
        assert_eq!(r.sample_rate_hz, 250.0);
        let timing = r.timing.unwrap();
        assert_eq!(timing.rate_source, RateSource::TimeColumn);
        assert_eq!(timing.starts_at_unix_s, Some(1.7e9));
        // 0.004 arcsec per 4 ms sample is 1 deg/h.
        assert!((r.axes[0].values[0] - 1.0).abs() < 1e-9);
        // A gap: the median step, and the gap is reported.
        let mut t: Vec<f64> = (0..100).map(|i| f64::from(i) * 0.01).collect();
        t.iter_mut().skip(50).for_each(|v| *v += 1.0);
        let r = Recording::from_table(table(vec![1.0; 100], Some(t)), &o).unwrap();
        assert!(
            (r.sample_rate_hz - 100.0).abs() < 1e-6,
            "{}",
            r.sample_rate_hz
        );
        let timing = r.timing.unwrap();
        assert_eq!(timing.starts_at_unix_s, None);
        assert_eq!(timing.gaps.len(), 1);
        // No rate and no time column: the error says what to give.
        let err = Recording::from_table(table(vec![1.0; 20], None), &o).unwrap_err();
        assert_eq!(err, RecordingError::NoSampleRate);
        assert!(err.to_string().contains("time column"), "{err}");
    }

    #[test]
    fn rejects_bad_rate_unit_and_short_input() {
        let mut o = opts(InputKind::Rate, Unit::DegPerS);
        for bad in [0.0, -5.0, f64::NAN, f64::INFINITY] {
            o.sample_rate_hz = Some(bad);
            assert!(matches!(
                Recording::from_table(table(vec![1.0; 20], None), &o),
                Err(RecordingError::BadSampleRate(_))
            ));
        }
        let err = Recording::from_table(
            table(vec![1.0; 20], None),
            &opts(InputKind::Rate, Unit::Arcsec),
        )
        .unwrap_err();
        assert!(matches!(err, RecordingError::UnitNotForKind { .. }));
        let err = Recording::from_table(
            table(vec![1.0; 5], None),
            &opts(InputKind::Rate, Unit::DegPerS),
        )
        .unwrap_err();
        assert!(matches!(err, RecordingError::TooFewSamples { got: 5, .. }));
    }
}
