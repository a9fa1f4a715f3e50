//! Rows as the service sees them, read back from the database.

use sqlx::Row;
use sqlx::any::AnyRow;

use super::StoreError;
use crate::job::{JobError, JobParams, JobStatus};
use crate::recording::{Format, InputKind, Signal, Unit};

#[derive(Debug, Clone, PartialEq)]
pub struct GyroRecord {
    pub serial: String,
    pub created_us: i64,
    pub runs: i64,
    pub last_started_us: Option<i64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    pub id: i64,
    pub serial: String,
    pub sha256: String,
    pub label: Option<String>,
    pub sample_rate_hz: f64,
    pub n_samples: i64,
    pub axes: Vec<String>,
    pub input_kind: InputKind,
    pub unit: Unit,
    pub format: Format,
    pub scale: f64,
    /// The frame length of the stored analysis (before the first one, the
    /// one the upload asked for), s.
    pub frame_s: f64,
    pub signal: Signal,
    pub body_bytes: i64,
    pub started_us: i64,
    pub created_us: i64,
    pub analysed: bool,
    /// The method version of the stored analysis; `None` before the first.
    pub method_version: Option<u32>,
}

pub(super) const RUN_COLUMNS: &str = "id, serial, sha256, label, sample_rate_hz, n_samples, axes_json, \
     input_kind, unit, format, scale, frame_s, signal, body_bytes, started_us, created_us, \
     CASE WHEN analysis_json IS NULL THEN 0 ELSE 1 END AS analysed, method_version";

impl RunRecord {
    pub(super) fn from_row(row: &AnyRow) -> Result<Self, StoreError> {
        let axes_json: String = row.try_get("axes_json")?;
        let axes = serde_json::from_str(&axes_json)
            .map_err(|e| StoreError::Corrupt(format!("runs.axes_json: {e}")))?;
        Ok(RunRecord {
            id: row.try_get("id")?,
            serial: row.try_get("serial")?,
            sha256: row.try_get("sha256")?,
            label: row.try_get("label")?,
            sample_rate_hz: row.try_get("sample_rate_hz")?,
            n_samples: row.try_get("n_samples")?,
            axes,
            input_kind: stored(row, "input_kind", |s| s.parse().ok())?,
            unit: stored(row, "unit", |s| s.parse().ok())?,
            format: stored(row, "format", |s| s.parse().ok())?,
            scale: row.try_get("scale")?,
            frame_s: row.try_get("frame_s")?,
            signal: stored(row, "signal", Signal::parse)?,
            body_bytes: row.try_get("body_bytes")?,
            started_us: row.try_get("started_us")?,
            created_us: row.try_get("created_us")?,
            analysed: row.try_get::<i64, _>("analysed")? != 0,
            method_version: row
                .try_get::<Option<i64>, _>("method_version")?
                .map(|v| {
                    u32::try_from(v)
                        .map_err(|_| StoreError::Corrupt(format!("runs.method_version {v}")))
                })
                .transpose()?,
        })
    }
}

/// A text column of `runs` read back as the type it was written from.
fn stored<T>(
    row: &AnyRow,
    column: &str,
    parse: impl Fn(&str) -> Option<T>,
) -> Result<T, StoreError> {
    let text: String = row.try_get(column)?;
    parse(&text).ok_or_else(|| StoreError::Corrupt(format!("runs.{column} {text:?}")))
}

#[derive(Debug, Clone, PartialEq)]
pub struct JobRecord {
    pub id: i64,
    pub run_id: i64,
    pub serial: String,
    pub batch_id: Option<i64>,
    pub status: JobStatus,
    pub params: JobParams,
    pub progress: f64,
    pub attempts: i64,
    pub max_attempts: i64,
    pub error: Option<JobError>,
    pub created_us: i64,
    pub started_us: Option<i64>,
    pub finished_us: Option<i64>,
}

pub(super) const JOB_COLUMNS: &str = "j.id, j.run_id, r.serial, j.batch_id, j.status, j.params_json, \
     j.progress, j.attempts, j.max_attempts, j.error_json, j.created_us, j.started_us, j.finished_us";

impl JobRecord {
    pub(super) fn from_row(row: &AnyRow) -> Result<Self, StoreError> {
        let status: String = row.try_get("status")?;
        Ok(JobRecord {
            id: row.try_get("id")?,
            run_id: row.try_get("run_id")?,
            serial: row.try_get("serial")?,
            batch_id: row.try_get("batch_id")?,
            status: JobStatus::parse(&status)
                .ok_or_else(|| StoreError::Corrupt(format!("jobs.status {status:?}")))?,
            params: params_of(&row.try_get::<String, _>("params_json")?)?,
            progress: row.try_get("progress")?,
            attempts: row.try_get("attempts")?,
            max_attempts: row.try_get("max_attempts")?,
            error: row
                .try_get::<Option<String>, _>("error_json")?
                .map(|e| error_of(&e))
                .transpose()?,
            created_us: row.try_get("created_us")?,
            started_us: row.try_get("started_us")?,
            finished_us: row.try_get("finished_us")?,
        })
    }
}

/// The JSON of `jobs.params_json`.
pub(super) fn params_text(params: &JobParams) -> Result<String, StoreError> {
    serde_json::to_string(params).map_err(|e| StoreError::Corrupt(format!("job parameters: {e}")))
}

/// Reads `jobs.params_json` back.
pub(super) fn params_of(text: &str) -> Result<JobParams, StoreError> {
    serde_json::from_str(text).map_err(|e| StoreError::Corrupt(format!("jobs.params_json: {e}")))
}

/// Reads `jobs.error_json` back.
pub(super) fn error_of(text: &str) -> Result<JobError, StoreError> {
    serde_json::from_str(text).map_err(|e| StoreError::Corrupt(format!("jobs.error_json: {e}")))
}

#[derive(Debug, Clone, PartialEq)]
pub struct BatchRecord {
    pub id: i64,
    pub created_us: i64,
    pub jobs: Vec<JobRecord>,
}
