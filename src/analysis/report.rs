//! The JSON shape of an analysis, as `gyrocast analyze` prints it and
//! `GET /v1/runs/{id}/analysis` serves it ([`AnalysisReport`]), and the one
//! view that reads it back ([`StoredReport`]) for the charts, the CSV
//! exports and the webhook payloads.

use std::collections::BTreeMap;

use serde::{Deserialize, Deserializer, Serialize};

use super::AnalysisParams;
use crate::allan::{AllanCurve, DeviationCurve};
use crate::fit::{Coefficients, FitReport, Term};
use crate::recording::{InputKind, Recording, TimingReport, Unit};

/// The unit of every number in a report, printed alongside it.
pub const UNITS: [(&str, &str); 33] = [
    ("sample_rate_hz", "Hz"),
    ("duration_s", "s"),
    ("tau_s", "s"),
    ("adev", "deg/h"),
    ("adev_lo", "deg/h"),
    ("adev_hi", "deg/h"),
    ("Q", "arcsec"),
    ("N", "deg/sqrt(h)"),
    ("B", "deg/h"),
    ("K", "deg/h/sqrt(h)"),
    ("R", "deg/h^2"),
    ("start_s", "s"),
    ("end_s", "s"),
    ("centre_s", "s"),
    ("frame_s", "s"),
    ("readoff.n_at_1s", "deg/sqrt(h)"),
    ("readoff.n_tangent", "deg/sqrt(h)"),
    ("readoff.k_at_3s", "deg/h/sqrt(h)"),
    ("readoff.k_tangent", "deg/h/sqrt(h)"),
    ("readoff.b_flat_min", "deg/h"),
    ("readoff.tau_at_min_s", "s"),
    ("discrepancy", "1 (relative)"),
    ("gauss_markov.sigma", "deg/h"),
    ("gauss_markov.correlation_time_s", "s"),
    ("gauss_markov.akaike_weight", "1"),
    ("output_filter.time_constant_s", "s"),
    ("output_filter.cutoff_hz", "Hz"),
    ("timing.measured_rate_hz", "Hz"),
    ("timing.starts_at_unix_s", "s (Unix time)"),
    ("timing.gaps.after_s", "s"),
    ("timing.gaps.length_s", "s"),
    ("timing.jitter_rms_s", "s"),
    ("timing.jitter_max_s", "s"),
];

/// What each of the N values a report holds is, so that an engineer knows
/// which to quote.
pub const LABELS: [(&str, &str); 3] = [
    (
        "fit.coefficients.N",
        "angle random walk from the weighted IEEE 952 fit over all taus, with std_error and interval_68: the value to quote",
    ),
    (
        "fit.readoff.n_at_1s",
        "classic read-off sigma(1 s) / 60: a cross-check, biased by every other term that is not negligible at 1 s",
    ),
    (
        "fit.readoff.n_tangent",
        "classic read-off on the slope -1/2 tangent line at 1 s: a cross-check",
    ),
];

#[derive(Debug, Clone, Serialize)]
pub struct InputSummary {
    pub kind: InputKind,
    pub unit: Unit,
}

#[derive(Debug, Clone, Serialize)]
pub struct AnalysisReport {
    /// The method that produced every number below.
    pub method: super::method::Method,
    pub sample_rate_hz: f64,
    pub n_samples: usize,
    pub duration_s: f64,
    pub input: InputSummary,
    pub units: serde_json::Map<String, serde_json::Value>,
    /// Which number to quote: see [`LABELS`].
    pub labels: serde_json::Map<String, serde_json::Value>,
    pub frame_s: f64,
    pub step_s: f64,
    /// Where the noise type of each band of `allan` came from.
    pub noise_types: super::NoiseTypes,
    pub axes: Vec<AxisReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub timing: Option<TimingReport>,
    /// What the analysis could not do and why (e.g. no frames).
    pub warnings: Vec<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct AxisReport {
    pub name: String,
    /// Whole-run overlapping Allan deviation.
    pub allan: AllanCurve,
    /// Whole-run IEEE 952 coefficients.
    pub coefficients: Coefficients,
    /// Details of the whole-run fit: standard errors, slope read-off.
    pub fit: FitReport,
    /// The whole-run deviation asked for with `--deviation`, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub deviation: Option<DeviationReport>,
    pub frames: Vec<FrameReport>,
}

/// A deviation curve of the whole run with the unit of its values.
#[derive(Debug, Clone, Serialize)]
pub struct DeviationReport {
    #[serde(flatten)]
    pub curve: DeviationCurve,
    /// Unit of `dev`, `lo` and `hi`: deg/h, or arcsec for TDEV (tau times
    /// a deviation in deg/h).
    pub unit: &'static str,
}

impl DeviationReport {
    pub fn new(curve: DeviationCurve) -> Self {
        let unit = if curve.deviation.is_of_phase() {
            "arcsec"
        } else {
            "deg/h"
        };
        DeviationReport { curve, unit }
    }
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct FrameReport {
    pub index: usize,
    pub start_s: f64,
    pub end_s: f64,
    pub centre_s: f64,
    /// The frame's coefficients; null for a term it does not resolve.
    pub coefficients: Coefficients,
    /// One-sigma standard errors (null where unresolved).
    pub std_error: Option<Coefficients>,
    /// 68.3 % intervals of the resolved terms.
    pub interval_68: BTreeMap<Term, [f64; 2]>,
    /// Terms the frame's fit kept.
    pub selected_terms: Vec<Term>,
    /// Why each unresolved term is not resolved.
    pub unresolved: BTreeMap<Term, String>,
}

impl FrameReport {
    /// The report of `frame` from its fit.
    pub fn new(frame: &super::Frame, fit: FitReport) -> Self {
        FrameReport {
            index: frame.index,
            start_s: frame.start_s,
            end_s: frame.end_s,
            centre_s: frame.centre_s(),
            coefficients: fit.coefficients,
            std_error: fit.std_error,
            interval_68: fit.interval_68,
            selected_terms: fit.selected_terms,
            unresolved: fit.unresolved,
        }
    }
}

/// One warning per axis and unresolved term: the whole run's reason, and
/// how many frames did not resolve it (with the first such frame's reason).
pub(super) fn unresolved_warnings(axes: &[AxisReport]) -> Vec<String> {
    let mut out = Vec::new();
    for axis in axes {
        for reason in axis.fit.unresolved.values() {
            out.push(format!("axis {}, whole run: {reason}", axis.name));
        }
        for term in Term::ALL {
            let mut missing = axis.frames.iter().filter_map(|f| f.unresolved.get(&term));
            let Some(first) = missing.next() else {
                continue;
            };
            let count = 1 + missing.count();
            out.push(format!(
                "axis {}: {} of {} frames do not resolve {}, e.g. {first}",
                axis.name,
                count,
                axis.frames.len(),
                term.name()
            ));
        }
    }
    out
}

impl AnalysisReport {
    pub(super) fn new(
        rec: &Recording,
        params: &AnalysisParams,
        axes: Vec<AxisReport>,
        warnings: Vec<String>,
    ) -> Self {
        AnalysisReport {
            method: super::method::CURRENT,
            sample_rate_hz: rec.sample_rate_hz,
            n_samples: rec.n_samples(),
            duration_s: rec.duration_s(),
            input: InputSummary {
                kind: rec.kind,
                unit: rec.unit,
            },
            units: UNITS
                .iter()
                .map(|(k, v)| (k.to_string(), serde_json::Value::from(*v)))
                .collect(),
            labels: LABELS
                .iter()
                .map(|(k, v)| (k.to_string(), serde_json::Value::from(*v)))
                .collect(),
            frame_s: params.frame_s,
            step_s: params.step_s.unwrap_or(params.frame_s),
            noise_types: params.noise_types,
            axes,
            timing: rec.timing.clone(),
            warnings,
        }
    }
}

/// A stored analysis read back: what the charts, exports and webhooks use
/// of an [`AnalysisReport`]'s JSON. Fields the readers do not need are
/// skipped. serde_json writes a non-finite number as `null`; it reads back
/// as NaN (or `None` for a coefficient), which every reader skips.
#[derive(Debug, Clone, Deserialize)]
pub struct StoredReport {
    /// The method that made it; absent before methods were versioned.
    #[serde(default)]
    pub method: Option<StoredMethod>,
    #[serde(default)]
    pub sample_rate_hz: Option<f64>,
    #[serde(default)]
    pub n_samples: Option<u64>,
    #[serde(default)]
    pub duration_s: Option<f64>,
    #[serde(default)]
    pub frame_s: Option<f64>,
    #[serde(default)]
    pub axes: Vec<StoredAxis>,
}

#[derive(Debug, Clone, Deserialize)]
pub struct StoredAxis {
    pub name: String,
    #[serde(default)]
    pub allan: StoredCurve,
    /// Whole-run coefficients; absent in documents without a fit.
    #[serde(default)]
    pub coefficients: Option<StoredCoefficients>,
    #[serde(default)]
    pub fit: StoredFit,
    #[serde(default)]
    pub frames: Vec<StoredFrame>,
}

#[derive(Debug, Clone, Copy, Deserialize)]
pub struct StoredMethod {
    pub version: u32,
}

impl StoredReport {
    /// The version of the method that made the report.
    pub fn method_version(&self) -> u32 {
        self.method
            .map_or(super::method::UNVERSIONED, |m| m.version)
    }
}

/// What the readers use of the whole-run fit.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct StoredFit {
    /// Term letter to the reason it is not resolved.
    pub unresolved: BTreeMap<String, String>,
    /// One-sigma standard errors of the whole-run coefficients.
    pub std_error: Option<StoredCoefficients>,
}

/// The whole-run Allan deviation curve, deg/h against s.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct StoredCurve {
    #[serde(deserialize_with = "numbers")]
    pub tau_s: Vec<f64>,
    #[serde(default)]
    pub m: Vec<usize>,
    #[serde(default)]
    pub n_terms: Vec<usize>,
    #[serde(default)]
    pub alpha: Vec<i32>,
    #[serde(default, deserialize_with = "numbers")]
    pub edf: Vec<f64>,
    #[serde(deserialize_with = "numbers")]
    pub adev: Vec<f64>,
    #[serde(deserialize_with = "numbers")]
    pub adev_lo: Vec<f64>,
    #[serde(deserialize_with = "numbers")]
    pub adev_hi: Vec<f64>,
}

#[derive(Debug, Clone, Deserialize)]
pub struct StoredFrame {
    #[serde(default)]
    pub index: i64,
    #[serde(default = "nan", deserialize_with = "number")]
    pub start_s: f64,
    #[serde(default = "nan", deserialize_with = "number")]
    pub end_s: f64,
    #[serde(default = "nan", deserialize_with = "number")]
    pub centre_s: f64,
    #[serde(default)]
    pub coefficients: StoredCoefficients,
}

/// Coefficients as stored, in practical units; `None` where the stored
/// value is `null` (not finite) or absent.
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize)]
#[serde(default)]
pub struct StoredCoefficients {
    #[serde(rename = "Q")]
    pub q: Option<f64>,
    #[serde(rename = "N")]
    pub n: Option<f64>,
    #[serde(rename = "B")]
    pub b: Option<f64>,
    #[serde(rename = "K")]
    pub k: Option<f64>,
    #[serde(rename = "R")]
    pub r: Option<f64>,
}

impl StoredCoefficients {
    pub fn get(&self, term: Term) -> Option<f64> {
        match term {
            Term::Q => self.q,
            Term::N => self.n,
            Term::B => self.b,
            Term::K => self.k,
            Term::R => self.r,
        }
    }

    /// As [`Coefficients`], NaN where a value is missing.
    pub fn to_coefficients(&self) -> Coefficients {
        let v = |x: Option<f64>| x.unwrap_or(f64::NAN);
        Coefficients {
            q: v(self.q),
            n: v(self.n),
            b: v(self.b),
            k: v(self.k),
            r: v(self.r),
        }
    }
}

impl StoredReport {
    /// Reads an analysis document.
    pub fn from_json(text: &str) -> Result<Self, serde_json::Error> {
        serde_json::from_str(text)
    }

    /// The axis named `axis`, or all of them.
    pub fn axes_named(&self, axis: Option<&str>) -> Result<Vec<&StoredAxis>, AxisChoiceError> {
        if self.axes.is_empty() {
            return Err(AxisChoiceError::NoAxes);
        }
        match axis {
            None => Ok(self.axes.iter().collect()),
            Some(name) => self
                .axes
                .iter()
                .find(|a| a.name == name)
                .map(|a| vec![a])
                .ok_or_else(|| AxisChoiceError::UnknownAxis {
                    axis: name.to_string(),
                    available: self
                        .axes
                        .iter()
                        .map(|a| a.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                }),
        }
    }
}

/// Why no axis of a stored analysis matches the one asked for.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AxisChoiceError {
    /// The analysis has no axis of that name.
    #[error("no axis {axis:?} in the analysis (axes: {available})")]
    UnknownAxis { axis: String, available: String },
    /// The analysis has no axes at all.
    #[error("the analysis has no axes")]
    NoAxes,
}

fn nan() -> f64 {
    f64::NAN
}

fn number<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

fn numbers<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    Ok(Vec::<Option<f64>>::deserialize(d)?
        .into_iter()
        .map(|v| v.unwrap_or(f64::NAN))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::{AnalysisParams, analyze};
    use crate::recording::{InputKind, Recording, Signal, Unit};

    #[test]
    fn a_report_reads_back_through_its_stored_view() {
        let rate: Vec<f64> = (0..4000)
            .map(|i| 0.1 * ((i * 7919) % 101) as f64 - 5.0)
            .collect();
        let rec = Recording {
            sample_rate_hz: 100.0,
            kind: InputKind::Rate,
            unit: Unit::DegPerH,
            signal: Signal::RateDph,
            axes: vec![crate::recording::Axis {
                name: "x".into(),
                values: rate,
            }],
            timing: None,
        };
        let params = AnalysisParams {
            frame_s: 10.0,
            ..AnalysisParams::default()
        };
        let report = analyze(&rec, &params, &|_| {}).unwrap();
        let json = serde_json::to_string(&report).unwrap();
        let back = StoredReport::from_json(&json).unwrap();
        assert_eq!(back.n_samples, Some(4000));
        assert_eq!(back.frame_s, Some(10.0));
        let (a, b) = (&report.axes[0], &back.axes[0]);
        assert_eq!(b.name, "x");
        assert_eq!(b.allan.tau_s, a.allan.tau_s);
        assert_eq!(b.allan.adev, a.allan.adev);
        assert_eq!(b.frames.len(), a.frames.len());
        for (f, g) in a.frames.iter().zip(&b.frames) {
            assert_eq!(g.index, f.index as i64);
            assert_eq!(g.centre_s, f.centre_s);
            for t in Term::ALL {
                let v = f.coefficients.get(t);
                assert_eq!(g.coefficients.get(t), v.is_finite().then_some(v));
            }
        }
    }

    #[test]
    fn nulls_read_back_as_missing() {
        let json = r#"{"axes":[{"name":"y","allan":{"tau_s":[1.0,null]},
            "coefficients":{"N":0.5,"B":null},
            "frames":[{"index":0,"start_s":0.0,"end_s":20.0,"centre_s":null}]}]}"#;
        let r = StoredReport::from_json(json).unwrap();
        let a = &r.axes[0];
        assert!(a.allan.tau_s[1].is_nan());
        assert!(a.allan.adev.is_empty());
        let c = a.coefficients.unwrap();
        assert_eq!((c.n, c.b, c.q), (Some(0.5), None, None));
        assert!(c.to_coefficients().b.is_nan());
        assert!(a.frames[0].centre_s.is_nan());
        assert_eq!(a.frames[0].coefficients, StoredCoefficients::default());
    }
}
