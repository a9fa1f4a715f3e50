//! Encoding of rate series (deg/h) into a recording file of any supported
//! format, kind and unit: the inverse of parsing, used by the simulator.

use std::fmt::Write as _;

use super::units::{InputKind, Unit, check_unit_for_kind};
use super::{Format, RecordingError};

/// How to write a recording.
#[derive(Debug, Clone, PartialEq)]
pub struct EncodeOptions {
    pub format: Format,
    pub kind: InputKind,
    pub unit: Unit,
    /// Values are written divided by `scale`, so that parsing with the same
    /// scale gives them back (for i32le: physical units per count).
    pub scale: f64,
    /// Write a `t` column (seconds) first; CSV only.
    pub time_column: bool,
}

/// Encodes `axes` (named rate series in deg/h sampled at `sample_rate_hz`).
///
/// Increments are the rate times the sample period; angles accumulate them
/// with compensated summation. For `i32le` the accumulated angle is rounded
/// to counts and increments are differences of rounded angles, as a pulse
/// counter does, so quantization never accumulates.
pub fn encode(
    axes: &[(String, Vec<f64>)],
    sample_rate_hz: f64,
    opts: &EncodeOptions,
) -> Result<Vec<u8>, RecordingError> {
    super::check_sample_rate(sample_rate_hz)?;
    check_unit_for_kind(opts.kind, opts.unit)?;
    if !opts.scale.is_finite() || opts.scale == 0.0 {
        return Err(RecordingError::BadScale(opts.scale));
    }
    let columns: Vec<Vec<f64>> = axes
        .iter()
        .map(|(_, rate)| to_kind(rate, sample_rate_hz, opts))
        .collect();
    let n = columns.first().map_or(0, Vec::len);
    if opts.format.bag().is_some() {
        return Err(RecordingError::NotWritable {
            format: opts.format,
        });
    }
    match opts.format.binary() {
        None => Ok(write_csv(
            axes,
            &columns,
            n,
            sample_rate_hz,
            opts.time_column,
        )),
        Some(b) => {
            let mut out = Vec::with_capacity(n * columns.len() * b.value_bytes());
            for i in 0..n {
                for c in &columns {
                    match opts.format {
                        Format::F64le => out.extend_from_slice(&c[i].to_le_bytes()),
                        Format::F32le => out.extend_from_slice(&(c[i] as f32).to_le_bytes()),
                        _ => out.extend_from_slice(&(c[i] as i32).to_le_bytes()),
                    }
                }
            }
            Ok(out)
        }
    }
}

/// Converts one rate series (deg/h) into the requested kind, unit and scale.
fn to_kind(rate_dph: &[f64], fs: f64, opts: &EncodeOptions) -> Vec<f64> {
    // deg/h times seconds is arcsec; divide by the unit's factor to leave it.
    let per_unit = 1.0 / (opts.unit.to_internal() * opts.scale);
    let counts = opts.format == Format::I32le;
    match opts.kind {
        InputKind::Rate => rate_dph
            .iter()
            .map(|r| quantize(r * per_unit, counts))
            .collect(),
        InputKind::Increment | InputKind::Angle => {
            let angle = accumulate(rate_dph, 1.0 / fs, per_unit);
            if opts.kind == InputKind::Angle {
                return angle.into_iter().map(|a| quantize(a, counts)).collect();
            }
            let mut prev = 0.0;
            angle
                .into_iter()
                .map(|a| {
                    let a = quantize(a, counts);
                    let inc = a - prev;
                    prev = a;
                    inc
                })
                .collect()
        }
    }
}

fn quantize(v: f64, counts: bool) -> f64 {
    if counts { v.round() } else { v }
}

/// Running sum of `rate * dt * factor` (Neumaier-compensated).
fn accumulate(rate: &[f64], dt: f64, factor: f64) -> Vec<f64> {
    let mut sum = 0.0f64;
    let mut comp = 0.0f64;
    rate.iter()
        .map(|r| {
            let x = r * dt * factor;
            let t = sum + x;
            if sum.abs() >= x.abs() {
                comp += (sum - t) + x;
            } else {
                comp += (x - t) + sum;
            }
            sum = t;
            sum + comp
        })
        .collect()
}

fn write_csv(
    axes: &[(String, Vec<f64>)],
    columns: &[Vec<f64>],
    n: usize,
    fs: f64,
    time_column: bool,
) -> Vec<u8> {
    let mut s = String::with_capacity(n * columns.len() * 24 + 64);
    let mut names: Vec<&str> = axes.iter().map(|(name, _)| name.as_str()).collect();
    if time_column {
        names.insert(0, "t");
    }
    s.push_str(&names.join(","));
    s.push('\n');
    for i in 0..n {
        if time_column {
            let _ = write!(s, "{},", i as f64 / fs);
        }
        for (j, c) in columns.iter().enumerate() {
            if j > 0 {
                s.push(',');
            }
            let _ = write!(s, "{}", c[i]);
        }
        s.push('\n');
    }
    s.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::super::{Recording, RecordingOptions, Signal, parse_bytes};
    use super::*;

    fn round_trip(
        format: Format,
        kind: InputKind,
        unit: Unit,
        scale: f64,
    ) -> (Vec<f64>, Recording) {
        let rate: Vec<f64> = (0..64)
            .map(|i| 100.0 + (i as f64 * 0.7).sin() * 5.0)
            .collect();
        let opts = EncodeOptions {
            format,
            kind,
            unit,
            scale,
            time_column: true,
        };
        let bytes = encode(&[("x".into(), rate.clone())], 200.0, &opts).unwrap();
        let table = parse_bytes(format, 1, scale, &bytes).unwrap();
        let rec = Recording::from_table(
            table,
            &RecordingOptions {
                sample_rate_hz: Some(200.0),
                kind,
                unit,
                min_samples: 0,
                gaps: crate::recording::GapPolicy::Refuse,
            },
        )
        .unwrap();
        (rate, rec)
    }

    #[test]
    fn rate_and_increment_round_trip_exactly_enough() {
        for (kind, unit) in [
            (InputKind::Rate, Unit::DegPerS),
            (InputKind::Rate, Unit::RadPerS),
            (InputKind::Increment, Unit::Arcsec),
            (InputKind::Increment, Unit::Microrad),
        ] {
            for format in [Format::Csv, Format::F64le] {
                let (rate, rec) = round_trip(format, kind, unit, 1.0);
                assert_eq!(rec.signal, Signal::RateDph);
                for (a, b) in rate.iter().zip(&rec.axes[0].values) {
                    assert!(
                        (a - b).abs() < 1e-9 * a.abs(),
                        "{kind} {unit} {format}: {a} vs {b}"
                    );
                }
            }
        }
    }

    #[test]
    fn angle_accumulates_and_counts_do_not_drift() {
        let (rate, rec) = round_trip(Format::F64le, InputKind::Angle, Unit::Arcsec, 1.0);
        assert_eq!(rec.signal, Signal::AngleArcsec);
        let total: f64 = rate.iter().map(|r| r / 200.0).sum();
        assert!((rec.axes[0].values[63] - total).abs() < 1e-9);
        // 0.01 arcsec per count: each increment is a whole number of counts
        // and their sum stays within one count of the true angle.
        let (_, rec) = round_trip(Format::I32le, InputKind::Increment, Unit::Arcsec, 0.01);
        let sum: f64 = rec.axes[0].values.iter().sum::<f64>() / 200.0;
        assert!((sum - total).abs() <= 0.01, "{sum} vs {total}");
    }
}
