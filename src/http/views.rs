//! The JSON shapes of stored records, with RFC 3339 times and units.

use serde_json::{Value, json};

use super::params::rfc3339;
use super::problem::ApiError;
use crate::fit::Term;
use crate::storage::{CallbackRecord, JobRecord, RunRecord};

pub const JSON: &str = "application/json";

/// A JSON answer's bytes, for the answer cache.
pub fn json_bytes(v: &Value) -> Result<bytes::Bytes, ApiError> {
    serde_json::to_vec(v)
        .map(bytes::Bytes::from)
        .map_err(|_| ApiError::Internal)
}

/// The unit of each coefficient, by name.
pub fn term_units() -> Value {
    Value::Object(
        Term::ALL
            .iter()
            .map(|t| (t.name().to_string(), json!(t.unit())))
            .collect(),
    )
}

pub fn job(j: &JobRecord) -> Value {
    json!({
        "id": j.id,
        "run_id": j.run_id,
        "serial": j.serial,
        "batch_id": j.batch_id,
        "status": j.status,
        "progress": j.progress,
        "attempts": j.attempts,
        "max_attempts": j.max_attempts,
        "params": j.params,
        "error": j.error,
        "created_at": rfc3339(j.created_us),
        "started_at": j.started_us.map(rfc3339),
        "finished_at": j.finished_us.map(rfc3339),
    })
}

pub fn run(r: &RunRecord) -> Value {
    json!({
        "id": r.id,
        "serial": r.serial,
        "label": r.label,
        "sample_rate_hz": r.sample_rate_hz,
        "n_samples": r.n_samples,
        "duration_s": r.n_samples as f64 / r.sample_rate_hz,
        "axes": r.axes,
        "input": r.input_kind,
        "unit": r.unit,
        "format": r.format,
        "scale": r.scale,
        "frame_s": r.frame_s,
        "sha256": r.sha256,
        "body_bytes": r.body_bytes,
        "started_at": rfc3339(r.started_us),
        "created_at": rfc3339(r.created_us),
        "analysed": r.analysed,
        "method_version": r.method_version,
        "outdated": r.method_version.is_some_and(crate::analysis::method::is_outdated),
        "units": {"sample_rate_hz": "Hz", "duration_s": "s", "frame_s": "s", "body_bytes": "bytes"},
    })
}

/// The `callback` of a job: where it goes, its delivery state and every
/// attempt's time and class. `full` (the operator) adds the whole URL and
/// each attempt's HTTP status, error text and duration; other keys see
/// only the origin, so the server cannot be used to probe a network, nor
/// a receiver's token in a path or query be read.
pub fn callback(c: Option<&CallbackRecord>, full: bool) -> Value {
    let Some(c) = c else { return Value::Null };
    let attempts: Vec<Value> = c
        .attempts
        .iter()
        .map(|a| {
            let mut row = json!({"at": rfc3339(a.at_us), "class": a.class});
            if full {
                row["status"] = json!(a.http_status);
                row["error"] = json!(a.error);
                row["duration_ms"] = json!(a.duration_ms);
            }
            row
        })
        .collect();
    let mut body = json!({
        "origin": crate::webhook::origin_of(&c.url),
        "state": c.state,
        "delivery_id": c.delivery_id,
        "attempt_count": attempts.len(),
        "detail": if full { "full" } else { "summary" },
        "attempts": attempts,
    });
    if full {
        body["url"] = json!(c.url);
    }
    body
}
