//! Reanalysis: runs analysed again, as one batch, with new frame
//! parameters or the ones each run was last analysed with. Either every
//! run of a gyro, or only the runs an older analysis method produced (of
//! one gyro or of the whole fleet), so that a history can be brought to
//! one method in one call.

use crate::allan::TauText;
use crate::analysis::{self, method};
use crate::job::JobParams;
use crate::serial::Serial;
use crate::storage::{JobRecord, RunRecord, Store};

use super::{QueueLimits, ServiceError};

/// What a reanalysis asks for; `None` keeps each run's own value.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Reanalysis {
    pub frame_s: Option<f64>,
    pub step_s: Option<f64>,
    pub taus: Option<TauText>,
    /// Only runs whose analysis is older than [`method::METHOD_VERSION`].
    pub outdated_only: bool,
}

/// Enqueues one job per run of `serial` (per outdated run with
/// [`Reanalysis::outdated_only`]), after checking that every run can be
/// framed with the parameters (nothing is queued otherwise). Returns the
/// batch id and its jobs; no batch when no run needs it.
pub async fn reanalyze(
    store: &Store,
    serial: &Serial,
    request: &Reanalysis,
    limits: QueueLimits,
) -> Result<Option<(i64, Vec<JobRecord>)>, ServiceError> {
    if store.gyro(serial).await?.is_none() {
        return Err(ServiceError::UnknownGyro {
            serial: serial.to_string(),
        });
    }
    let runs = if request.outdated_only {
        store
            .outdated_runs(method::METHOD_VERSION, Some(serial))
            .await?
    } else {
        let runs = store.runs_of(serial).await?;
        if runs.is_empty() {
            return Err(ServiceError::NoRuns {
                serial: serial.to_string(),
            });
        }
        runs
    };
    enqueue(store, &runs, request, limits).await
}

/// Enqueues one job per run of any gyro whose analysis an older method
/// produced, as one batch; no batch when every run is current.
pub async fn reanalyze_outdated(
    store: &Store,
    request: &Reanalysis,
    limits: QueueLimits,
) -> Result<Option<(i64, Vec<JobRecord>)>, ServiceError> {
    let runs = store.outdated_runs(method::METHOD_VERSION, None).await?;
    enqueue(store, &runs, request, limits).await
}

async fn enqueue(
    store: &Store,
    runs: &[RunRecord],
    request: &Reanalysis,
    limits: QueueLimits,
) -> Result<Option<(i64, Vec<JobRecord>)>, ServiceError> {
    if runs.is_empty() {
        return Ok(None);
    }
    let mut jobs = Vec::with_capacity(runs.len());
    for r in runs {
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
    Ok(Some((batch, out)))
}
