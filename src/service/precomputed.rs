//! Forecast reports computed ahead, whenever a gyro's history changes, for
//! the requests most GETs make: no holdout, no trimming, no threshold, the
//! default horizon, with each of the auto, classic and improved models. A
//! GET of such a forecast reads one row instead of fitting a model and
//! bootstrapping its intervals (about 9 ms of CPU for an improved forecast
//! of 120 points), work that a burst of first reads after an upload would
//! otherwise queue for on the API node.
//!
//! Each report is stored with a digest of everything it was computed from:
//! the history's values and standard errors, the request (the bootstrap's
//! block length included), the forecast method's version and the build. A
//! reader digests the history it has just read and uses the stored report
//! only when the digests agree; otherwise it computes the forecast itself.
//! So a report is never served for another history, whatever the order of
//! uploads, deletions and refreshes, and whichever node wrote it.

use sha2::{Digest, Sha256};

use crate::fit::Term;
use crate::grey::{self, DEFAULT_HORIZON, ForecastRequest, Model};
use crate::storage::{FramePoint, PrecomputedForecast};

use super::forecast::{ForecastQuery, request_for};

/// The models whose default forecast is precomputed.
pub const PRECOMPUTED_MODELS: [Model; 3] = [Model::Auto, Model::Classic, Model::Improved];

/// Histories longer than this many points are not precomputed: a report
/// holds several values per point (fitted, repaired and smoothed series),
/// so it grows with the history, and such a history's forecast is asked
/// for rarely.
pub const MAX_POINTS: usize = 1024;

/// Whether `q` is a request whose report is precomputed.
pub fn is_precomputed(q: &ForecastQuery) -> bool {
    q.holdout == 0
        && q.last.is_none()
        && q.threshold.is_none()
        && q.horizon == DEFAULT_HORIZON
        && PRECOMPUTED_MODELS.contains(&q.model)
}

/// The digest of a forecast's inputs: the points' values and standard
/// errors, the request, the forecast method's version and the build (a
/// new build may compute differently without a new method version), as
/// 32 hex digits of SHA-256.
pub fn inputs_digest(points: &[FramePoint], request: &ForecastRequest) -> String {
    let mut h = Sha256::new();
    h.update(env!("CARGO_PKG_VERSION").as_bytes());
    h.update(grey::METHOD_VERSION.to_le_bytes());
    h.update(format!("{request:?}").as_bytes());
    h.update((points.len() as u64).to_le_bytes());
    for p in points {
        h.update(p.value.to_bits().to_le_bytes());
        match p.std_error {
            Some(se) => {
                h.update([1]);
                h.update(se.to_bits().to_le_bytes());
            }
            None => h.update([0]),
        }
    }
    h.finalize()[..16]
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The precomputed reports of one history: one per model in
/// [`PRECOMPUTED_MODELS`] that can forecast it; none for a history longer
/// than [`MAX_POINTS`].
pub fn reports_for(axis: &str, term: Term, points: &[FramePoint]) -> Vec<PrecomputedForecast> {
    if points.len() > MAX_POINTS {
        return Vec::new();
    }
    let series: Vec<f64> = points.iter().map(|p| p.value).collect();
    let std_error: Option<Vec<f64>> = points.iter().map(|p| p.std_error).collect();
    PRECOMPUTED_MODELS
        .into_iter()
        .filter_map(|model| {
            let q = ForecastQuery {
                axis: Some(axis.to_string()),
                term,
                model,
                ..ForecastQuery::default()
            };
            let request = request_for(&q, points);
            let report = grey::forecast(&series, std_error.as_deref(), &request).ok()?;
            Some(PrecomputedForecast {
                axis: axis.to_string(),
                coefficient: term,
                model,
                inputs: inputs_digest(points, &request),
                report: serde_json::to_value(&report).ok()?,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points(values: &[f64]) -> Vec<FramePoint> {
        values
            .iter()
            .enumerate()
            .map(|(i, &value)| FramePoint {
                t_us: i as i64 * 20_000_000,
                value,
                run_id: 1,
                frame: i as i64,
                method_version: crate::analysis::method::METHOD_VERSION,
                std_error: Some(0.1 * value),
                frame_us: 20_000_000,
            })
            .collect()
    }

    #[test]
    fn only_default_requests_of_the_three_models_are_precomputed() {
        let default = ForecastQuery::default();
        assert!(is_precomputed(&default));
        for model in PRECOMPUTED_MODELS {
            assert!(is_precomputed(&ForecastQuery {
                model,
                axis: Some("y".into()),
                term: Term::B,
                ..ForecastQuery::default()
            }));
        }
        let off_default = [
            ForecastQuery {
                holdout: 5,
                ..ForecastQuery::default()
            },
            ForecastQuery {
                last: Some(10),
                ..ForecastQuery::default()
            },
            ForecastQuery {
                threshold: Some(1.0),
                ..ForecastQuery::default()
            },
            ForecastQuery {
                horizon: DEFAULT_HORIZON + 1,
                ..ForecastQuery::default()
            },
            ForecastQuery {
                model: Model::Linear,
                ..ForecastQuery::default()
            },
        ];
        for q in off_default {
            assert!(!is_precomputed(&q), "{q:?}");
        }
    }

    #[test]
    fn the_digest_changes_with_any_value_standard_error_or_request() {
        let base = points(&[1.0, 1.1, 1.2, 1.3, 1.4]);
        let request = ForecastRequest::default();
        let digest = inputs_digest(&base, &request);
        assert_eq!(digest.len(), 32);
        assert_eq!(digest, inputs_digest(&base.clone(), &request));

        let mut nudged = base.clone();
        nudged[2].value = f64::from_bits(nudged[2].value.to_bits() + 1);
        let mut no_se = base.clone();
        no_se[4].std_error = None;
        let shorter = base[..4].to_vec();
        let mut blocked = request.clone();
        blocked.intervals.block = 2;
        for other in [
            inputs_digest(&nudged, &request),
            inputs_digest(&no_se, &request),
            inputs_digest(&shorter, &request),
            inputs_digest(&base, &blocked),
        ] {
            assert_ne!(other, digest);
        }
    }

    #[test]
    fn a_history_gets_one_report_per_model_unless_it_is_too_long() {
        let values: Vec<f64> = (0..12).map(|i| 1.0 + 0.02 * i as f64).collect();
        let reports = reports_for("x", Term::N, &points(&values));
        let models: Vec<Model> = reports.iter().map(|r| r.model).collect();
        assert_eq!(models, PRECOMPUTED_MODELS);
        for r in &reports {
            assert_eq!(r.report["n"], 12);
            assert_eq!(r.report["horizon"], DEFAULT_HORIZON);
        }
        let long: Vec<f64> = (0..=MAX_POINTS).map(|i| 1.0 + 1e-4 * i as f64).collect();
        assert!(reports_for("x", Term::N, &points(&long)).is_empty());
    }
}
