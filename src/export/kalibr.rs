//! Kalibr's IMU noise file (`imu.yaml`) from a stored analysis: the IEEE
//! Std 952 terms Kalibr's continuous-time noise model takes, converted to
//! its SI units, with a comment that says which term each value is and how
//! it was converted.
//!
//! | Kalibr key | IEEE Std 952 term | conversion |
//! |---|---|---|
//! | `gyroscope_noise_density` (rad/s/sqrt(Hz)) | angle random walk N (deg/sqrt(h)) | N x (pi/180) / 60 |
//! | `gyroscope_random_walk` (rad/s^2/sqrt(Hz)) | rate random walk K (deg/h/sqrt(h)) | K x (pi/180) / 3600^1.5 |
//!
//! Kalibr's "random walk" is the bias random walk K, not the bias
//! instability B (the floor of the Allan curve), which Kalibr's model has
//! no term for. Where a run does not resolve a term, the file carries the
//! upper bound the measured curve allows instead, and says so: every term
//! adds to the Allan variance, so N <= sigma_hi(tau) sqrt(tau) / 60 and
//! K <= sigma_hi(tau) sqrt(3 x 3600 / tau) at every tau, with sigma_hi the
//! upper 68.3 % bound (deg/h, tau in s). Kalibr takes one value per sensor:
//! the largest of the axes, each axis's own in a comment.

use std::f64::consts::PI;
use std::fmt::Write;

use crate::analysis::{StoredAxis, StoredReport};
use crate::fit::Term;

/// The media type of YAML (RFC 9512).
pub const CONTENT_TYPE: &str = "application/yaml";

/// deg/sqrt(h) to rad/s/sqrt(Hz) (= rad/sqrt(s)).
pub const N_TO_KALIBR: f64 = PI / 180.0 / 60.0;
/// deg/h/sqrt(h) to rad/s^2/sqrt(Hz) (= rad/s^1.5).
pub const K_TO_KALIBR: f64 = PI / 180.0 / 216_000.0;

/// A ROS topic name as Kalibr's `rostopic` takes it: `/` and `~`
/// separated words of ASCII letters, digits and `_`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RosTopic(String);

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KalibrError {
    #[error(
        "{given:?} is not a ROS topic name (letters, digits, '_' and '/', starting with a letter, '/' or '~')"
    )]
    BadTopic { given: String },
    #[error("the analysis has no axes")]
    NoAxes,
    #[error("the analysis does not record its sample rate (analysed before it did): re-analyse it")]
    NoSampleRate,
}

impl RosTopic {
    /// Kalibr's example topic, used when none is given.
    pub fn default_imu() -> Self {
        RosTopic("/imu0".to_string())
    }

    pub fn parse(s: &str) -> Result<Self, KalibrError> {
        let valid = s.len() <= 256
            && s.starts_with(|c: char| c.is_ascii_alphabetic() || c == '/' || c == '~')
            && s.chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '/' | '~'));
        if valid {
            Ok(RosTopic(s.to_string()))
        } else {
            Err(KalibrError::BadTopic {
                given: s.to_string(),
            })
        }
    }

    pub fn as_str(&self) -> &str {
        &self.0
    }
}

/// One axis's value of a term for Kalibr, in the IEEE unit.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Value {
    /// Fitted, with its one-sigma standard error if known.
    Fitted(f64, Option<f64>),
    /// Not resolved: the upper bound of the measured curve, at this tau (s).
    Bound(f64, f64),
    /// Neither fitted nor bounded (no curve stored).
    Missing,
}

impl Value {
    fn ieee(self) -> Option<f64> {
        match self {
            Value::Fitted(v, _) | Value::Bound(v, _) => Some(v),
            Value::Missing => None,
        }
    }
}

fn value_of(axis: &StoredAxis, term: Term) -> Value {
    let fitted = axis
        .coefficients
        .and_then(|c| c.get(term))
        .filter(|v| v.is_finite() && *v > 0.0);
    if let Some(v) = fitted {
        let se = axis.fit.std_error.and_then(|s| s.get(term));
        return Value::Fitted(v, se.filter(|s| s.is_finite()));
    }
    let c = &axis.allan;
    let bound_at = |tau: f64, hi: f64| match term {
        Term::N => hi * tau.sqrt() / 60.0,
        _ => hi * (3.0 * 3600.0 / tau).sqrt(),
    };
    c.tau_s
        .iter()
        .zip(&c.adev_hi)
        .filter(|(t, h)| t.is_finite() && **t > 0.0 && h.is_finite() && **h > 0.0)
        .map(|(&t, &h)| (bound_at(t, h), t))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map_or(Value::Missing, |(v, t)| Value::Bound(v, t))
}

/// `x` in scientific notation with a signed exponent (`1.5e+0`, not
/// `1.5e0`): YAML 1.1, which Kalibr's PyYAML reads, takes a float only with
/// a sign in the exponent.
fn yaml_float(x: f64) -> String {
    let text = format!("{x:.6e}");
    match text.split_once('e') {
        Some((mantissa, exp)) if !exp.starts_with('-') => format!("{mantissa}e+{exp}"),
        _ => text,
    }
}

/// `x` to `digits` significant digits for a comment: plain where that
/// reads well (`2.343463`), else in scientific notation (`7.239332e-4`).
fn comment_number(x: f64, digits: usize) -> String {
    let magnitude = if x == 0.0 {
        0
    } else {
        x.abs().log10().floor() as i32
    };
    let after_first = digits.saturating_sub(1);
    if (-3..5).contains(&magnitude) {
        let decimals = (after_first as i32 - magnitude).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.after_first$e}")
    }
}

/// Kalibr's `imu.yaml` for the gyros of `report`. `source` names the run
/// in the header comment, e.g. `run 42 of gyro SN-0042`.
pub fn kalibr_yaml(
    report: &StoredReport,
    source: &str,
    topic: &RosTopic,
) -> Result<String, KalibrError> {
    if report.axes.is_empty() {
        return Err(KalibrError::NoAxes);
    }
    let rate = report
        .sample_rate_hz
        .filter(|r| r.is_finite() && *r > 0.0)
        .ok_or(KalibrError::NoSampleRate)?;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Kalibr IMU noise model of {source}, written by gyrocast {} (analysis method {}).",
        env!("CARGO_PKG_VERSION"),
        report.method_version()
    );
    out.push_str(
        "# Continuous-time densities, as Kalibr takes them; Kalibr discretises them\n\
         # with update_rate. Each value is the largest of the gyro axes (conservative).\n",
    );
    let mut lines = Vec::new();
    for (key, term, unit, factor, what) in [
        (
            "gyroscope_noise_density",
            Term::N,
            "deg/sqrt(h)",
            N_TO_KALIBR,
            "IEEE Std 952 angle random walk N: N [deg/sqrt(h)] * (pi/180) / 60 = rad/s/sqrt(Hz)",
        ),
        (
            "gyroscope_random_walk",
            Term::K,
            "deg/h/sqrt(h)",
            K_TO_KALIBR,
            "IEEE Std 952 rate random walk K (not the bias instability B): K [deg/h/sqrt(h)] * (pi/180) / 3600^1.5 = rad/s^2/sqrt(Hz)",
        ),
    ] {
        let _ = writeln!(out, "#\n# {key} = {what}");
        let mut largest: Option<f64> = None;
        for axis in &report.axes {
            let v = value_of(axis, term);
            let text = match v {
                Value::Fitted(x, Some(se)) => format!(
                    "{} = {} +/- {} {unit} (fitted, one sigma)",
                    term.name(),
                    comment_number(x, 7),
                    comment_number(se, 3)
                ),
                Value::Fitted(x, None) => {
                    format!("{} = {} {unit} (fitted)", term.name(), comment_number(x, 7))
                }
                Value::Bound(x, tau) => format!(
                    "{} not resolved by this run; at most {} {unit}, the upper 68.3 % bound of the Allan curve at tau = {} s",
                    term.name(),
                    comment_number(x, 7),
                    comment_number(tau, 4)
                ),
                Value::Missing => format!("{} not resolved, and no curve to bound it", term.name()),
            };
            let _ = writeln!(out, "#   axis {}: {text}", axis.name);
            if let Some(x) = v.ieee() {
                largest = Some(largest.map_or(x, |l: f64| l.max(x)));
            }
        }
        match largest {
            Some(x) => lines.push(format!("{key}: {}", yaml_float(x * factor))),
            None => lines.push(format!("# {key}: not known from this run")),
        }
    }
    out.push_str(
        "#\n# Kalibr also needs accelerometer_noise_density (m/s^2/sqrt(Hz)) and\n\
         # accelerometer_random_walk (m/s^3/sqrt(Hz)); this run has no accelerometer\n\
         # axes, so add them from an accelerometer analysis.\n\n",
    );
    for line in lines {
        out.push_str(&line);
        out.push('\n');
    }
    let _ = writeln!(out, "rostopic: {}", topic.as_str());
    let _ = writeln!(out, "update_rate: {rate:?}  # Hz");
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions_by_hand() {
        // 1 deg/sqrt(h) = (pi/180) rad / sqrt(3600 s) = 0.0174533 / 60.
        assert!((N_TO_KALIBR - 2.908_882_086_657_216e-4).abs() < 1e-18);
        // 1 deg/h/sqrt(h) = (pi/180) rad / (3600 s)^1.5 = 0.0174533 / 216000.
        assert!((K_TO_KALIBR - 8.080_228_018_492_267e-8).abs() < 1e-20);
    }

    fn report(json: serde_json::Value) -> StoredReport {
        serde_json::from_value(json).unwrap()
    }

    fn key(yaml: &str, key: &str) -> f64 {
        let line = yaml
            .lines()
            .find(|l| l.starts_with(&format!("{key}:")))
            .unwrap_or_else(|| panic!("no {key} in {yaml}"));
        line[key.len() + 1..]
            .split('#')
            .next()
            .unwrap()
            .trim()
            .parse()
            .unwrap()
    }

    #[test]
    fn the_largest_axis_converted_by_hand_and_a_bound_where_k_is_not_resolved() {
        let r = report(serde_json::json!({
            "method": {"version": 9},
            "sample_rate_hz": 200.0,
            "axes": [
                {"name": "x", "coefficients": {"N": 0.005, "K": 0.02},
                 "fit": {"std_error": {"N": 0.0001, "K": 0.004}},
                 "allan": {"tau_s": [1.0], "adev": [0.3], "adev_lo": [0.29], "adev_hi": [0.31]}},
                {"name": "y", "coefficients": {"N": 0.007, "K": null},
                 "fit": {"unresolved": {"K": "too short"}},
                 "allan": {"tau_s": [10.0, 1000.0], "adev": [0.1, 0.004],
                           "adev_lo": [0.09, 0.003], "adev_hi": [0.11, 0.005]}}
            ]
        }));
        let yaml = kalibr_yaml(&r, "run 7", &RosTopic::parse("/imu/data").unwrap()).unwrap();
        // Hand conversions: 0.007 deg/sqrt(h) = 0.007 x 0.0174533 rad / 60 s^0.5.
        let n = key(&yaml, "gyroscope_noise_density");
        assert!((n / 2.036_217_460_660_051e-6 - 1.0).abs() < 1e-6, "{n}");
        // y's K bound: 0.005 deg/h x sqrt(3 x 3600 / 1000) = 0.016432
        // deg/h/sqrt(h), below x's fitted 0.02 = 1.6160456e-9 rad/s^1.5.
        let k = key(&yaml, "gyroscope_random_walk");
        assert!((k / 1.616_045_603_698_453_4e-9 - 1.0).abs() < 1e-6, "{k}");
        assert_eq!(key(&yaml, "update_rate"), 200.0);
        assert!(yaml.contains("rostopic: /imu/data\n"), "{yaml}");
        assert!(
            yaml.contains("axis y: K not resolved by this run; at most 0.01643168"),
            "{yaml}"
        );
        assert!(
            yaml.contains("axis x: N = 0.005000000 +/- 1.00e-4 deg/sqrt(h)"),
            "{yaml}"
        );
        assert!(yaml.contains("not the bias instability B"), "{yaml}");
        assert!(!yaml.contains("accelerometer_noise_density:"), "{yaml}");

        // When the bound is the largest, it is the value written.
        let mut r = r;
        r.axes[0].coefficients = None;
        r.axes[0].allan.adev_hi = vec![0.5];
        let yaml = kalibr_yaml(&r, "run 7", &RosTopic::default_imu()).unwrap();
        // x: N <= 0.5 x sqrt(1) / 60; K <= 0.5 x sqrt(10800).
        let n = key(&yaml, "gyroscope_noise_density");
        assert!((n / (0.5 / 60.0 * N_TO_KALIBR) - 1.0).abs() < 1e-6, "{n}");
        let k = key(&yaml, "gyroscope_random_walk");
        assert!((k / (0.5 * 10800f64.sqrt() * K_TO_KALIBR) - 1.0).abs() < 1e-6);
        assert!(yaml.contains("rostopic: /imu0\n"));
    }

    #[test]
    fn no_rate_or_no_axes_is_an_error() {
        let no_rate = report(serde_json::json!({"axes": [{"name": "x"}]}));
        assert_eq!(
            kalibr_yaml(&no_rate, "f", &RosTopic::default_imu()),
            Err(KalibrError::NoSampleRate)
        );
        let none = report(serde_json::json!({"sample_rate_hz": 100.0}));
        assert_eq!(
            kalibr_yaml(&none, "f", &RosTopic::default_imu()),
            Err(KalibrError::NoAxes)
        );
    }

    #[test]
    fn comment_numbers_are_plain_where_they_read_well() {
        assert_eq!(comment_number(2.343_463_21, 7), "2.343463");
        assert_eq!(comment_number(1234.5678, 7), "1234.568");
        assert_eq!(comment_number(0.012_345_678, 7), "0.01234568");
        assert_eq!(comment_number(7.239_332e-4, 7), "7.239332e-4");
        assert_eq!(comment_number(123_456.0, 7), "1.234560e5");
        assert_eq!(comment_number(1e-4, 3), "1.00e-4");
        assert_eq!(comment_number(0.0123, 3), "0.0123");
    }

    #[test]
    fn floats_have_a_signed_exponent() {
        assert_eq!(yaml_float(1.5), "1.500000e+0");
        assert_eq!(yaml_float(2.5e-6), "2.500000e-6");
        assert_eq!(yaml_float(3e12), "3.000000e+12");
    }

    #[test]
    fn topics() {
        for ok in ["/imu0", "imu", "/vehicle/imu_raw", "~imu"] {
            assert_eq!(RosTopic::parse(ok).map(|t| t.0), Ok(ok.to_string()));
        }
        for bad in ["", "/imu 0", "imu\nrostopic: x", "0imu", "/imu:0", "/ü"] {
            assert!(RosTopic::parse(bad).is_err(), "{bad:?}");
        }
    }
}
