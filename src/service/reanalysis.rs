//! Reanalysis: every run of a gyro analysed again, as one batch, with new
//! frame parameters or the ones each run was last analysed with.

use crate::allan::TauText;
use crate::analysis;
use crate::job::JobParams;
use crate::serial::Serial;
use crate::storage::{JobRecord, Store};

use super::{QueueLimits, ServiceError};

/// What a reanalysis asks for; `None` keeps each run's own value.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Reanalysis {
    pub frame_s: Option<f64>,
    pub step_s: Option<f64>,
    pub taus: Option<TauText>,
}

/// Enqueues one job per run of `serial`, after checking that every run
/// can be framed with the parameters (nothing is queued otherwise).
/// Returns the batch id and its jobs.
pub async fn reanalyze(
    store: &Store,
    serial: &Serial,
    request: &Reanalysis,
    limits: QueueLimits,
) -> Result<(i64, Vec<JobRecord>), ServiceError> {
    if store.gyro(serial).await?.is_none() {
        return Err(ServiceError::UnknownGyro {
            serial: serial.to_string(),
        });
    }
    let runs = store.runs_of(serial).await?;
    if runs.is_empty() {
        return Err(ServiceError::NoRuns {
            serial: serial.to_string(),
        });
    }
    let mut jobs = Vec::with_capacity(runs.len());
    for r in &runs {
        let params = JobParams {
            frame_s: request.frame_s.unwrap_or(r.frame_s),
            step_s: request.step_s,
            taus: request.taus.clone(),
        };
        analysis::layout(
            r.n_samples as usize,
            r.sample_rate_hz,
            r.axes.len(),
            params.frame_s,
            params.step_s,
        )
        .map_err(|source| ServiceError::RunFrames {
            run_id: r.id,
            source,
        })?;
        jobs.push((r.id, params));
    }
    let (batch, ids) = store
        .enqueue_batch(&jobs, limits.max_attempts, limits.max_queue)
        .await?
        .map_err(ServiceError::QueueFull)?;
    let mut out = Vec::with_capacity(ids.len());
    for id in ids {
        if let Some(job) = store.job(id).await? {
            out.push(job);
        }
    }
    Ok((batch, out))
}
