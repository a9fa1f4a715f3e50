//! Runs: storing an upload together with its first job, deduplication by
//! content hash and idempotency key, reading and deleting runs.

use sqlx::Row;

use super::jobs::{QueueFull, queue_depth_in};
use super::records::{JOB_COLUMNS, JobRecord, RUN_COLUMNS, RunRecord};
use super::{Store, StoreError, now_us};
use crate::analysis::StoredReport;
use crate::job::JobParams;
use crate::recording::{Format, InputKind, Signal, Unit};
use sqlx::AssertSqlSafe;

/// A validated upload, ready to be stored.
#[derive(Debug, Clone)]
pub struct NewRun {
    pub serial: String,
    pub sha256: String,
    pub idempotency_key: Option<String>,
    pub label: Option<String>,
    pub sample_rate_hz: f64,
    pub n_samples: i64,
    pub axes: Vec<String>,
    pub input_kind: InputKind,
    pub unit: Unit,
    pub format: Format,
    pub scale: f64,
    pub signal: Signal,
    /// Samples in the internal scale, f64 little-endian, axis after axis.
    pub samples: Vec<u8>,
    pub body_bytes: i64,
    pub started_us: i64,
    /// Where to POST the job's result when it ends (LIMS webhook).
    pub callback_url: Option<String>,
}

/// What storing an upload did.
#[derive(Debug, Clone)]
pub enum UploadOutcome {
    Created {
        run: RunRecord,
        job: JobRecord,
    },
    /// The same body and parameters (or the same idempotency key) were
    /// stored before: nothing new was written.
    Existing {
        run: RunRecord,
        job: Option<JobRecord>,
    },
    /// The idempotency key was used before for a different body or
    /// parameters: nothing was written.
    KeyReused {
        run_id: i64,
    },
    /// The same body and parameters were stored before under another
    /// label: nothing was written (a label is not changed by re-sending).
    LabelDiffers {
        run_id: i64,
        stored: Option<String>,
    },
    /// The new jobs would take the queue past its limit: nothing was
    /// written.
    QueueFull(QueueFull),
}

impl Store {
    /// Stores the run and enqueues its analysis job in one transaction, or
    /// returns the run already stored under the same hash or key.
    pub async fn insert_upload(
        &self,
        run: &NewRun,
        params: &JobParams,
        max_attempts: i64,
        max_queue: i64,
    ) -> Result<UploadOutcome, StoreError> {
        let (_, mut outcomes) = self
            .insert_uploads(
                std::slice::from_ref(run),
                params,
                max_attempts,
                max_queue,
                false,
            )
            .await?;
        outcomes
            .pop()
            .ok_or_else(|| StoreError::Corrupt("no upload outcome".into()))
    }

    /// Stores several runs, each with its job, in one transaction; with
    /// `batch` the new jobs share a new batch, whose id is returned. The
    /// new jobs are counted against `max_queue` inside the transaction,
    /// so concurrent uploads can never take the queue past it.
    pub async fn insert_uploads(
        &self,
        runs: &[NewRun],
        params: &JobParams,
        max_attempts: i64,
        max_queue: i64,
        batch: bool,
    ) -> Result<(Option<i64>, Vec<UploadOutcome>), StoreError> {
        let now = now_us();
        // IMMEDIATE: the dedupe SELECT comes before the INSERTs; a deferred
        // transaction that reads, then writes, fails at once with SQLITE_BUSY
        // in WAL mode when another connection writes meanwhile (concurrent
        // uploads answered 500). Taking the write lock first waits instead.
        let (_turn, mut tx) = self.begin_write().await?;
        let depth = queue_depth_in(&mut tx).await?;
        let mut adding = 0i64;
        // Created with the first new run, so a batch is never empty.
        let mut batch_id: Option<i64> = None;
        // (run id, new job id or None when the run existed already)
        let mut stored: Vec<(i64, Option<i64>)> = Vec::with_capacity(runs.len());
        for run in runs {
            let existing: Option<(i64, String, Option<String>)> = sqlx::query_as(
                "SELECT id, sha256, label FROM runs WHERE serial = $1 AND (sha256 = $2 OR idempotency_key = $3) \
                 ORDER BY sha256 = $2 DESC LIMIT 1",
            )
            .bind(&run.serial)
            .bind(&run.sha256)
            .bind(&run.idempotency_key)
            .fetch_optional(&mut *tx)
            .await?;
            match existing {
                // Re-sent without a label, or with the same one: the same run.
                Some((id, sha, label)) if sha == run.sha256 => {
                    if run.label.is_some() && run.label != label {
                        tx.rollback().await?;
                        return Ok((
                            None,
                            vec![UploadOutcome::LabelDiffers {
                                run_id: id,
                                stored: label,
                            }],
                        ));
                    }
                    stored.push((id, None));
                    continue;
                }
                Some((run_id, _, _)) => {
                    tx.rollback().await?;
                    return Ok((None, vec![UploadOutcome::KeyReused { run_id }]));
                }
                None => {}
            }
            adding += 1;
            if depth + adding > max_queue {
                tx.rollback().await?;
                let adding = runs.len() as i64;
                return Ok((
                    None,
                    vec![UploadOutcome::QueueFull(QueueFull {
                        depth,
                        adding,
                        limit: max_queue,
                    })],
                ));
            }
            if batch && batch_id.is_none() {
                batch_id = Some(
                    sqlx::query_scalar("INSERT INTO batches (created_us) VALUES ($1) RETURNING id")
                        .bind(now)
                        .fetch_one(&mut *tx)
                        .await?,
                );
            }
            sqlx::query("INSERT INTO gyros (serial, created_us) VALUES ($1, $2) ON CONFLICT(serial) DO NOTHING")
                .bind(&run.serial)
                .bind(now)
                .execute(&mut *tx)
                .await?;
            let axes_json =
                serde_json::to_string(&run.axes).map_err(|e| StoreError::Corrupt(e.to_string()))?;
            let run_id: i64 = sqlx::query_scalar(
                "INSERT INTO runs (serial, sha256, idempotency_key, label, sample_rate_hz, n_samples, axes_json, \
                 input_kind, unit, format, scale, frame_s, signal, samples, body_bytes, started_us, created_us) \
                 VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, $16, $17) RETURNING id",
            )
            .bind(&run.serial)
            .bind(&run.sha256)
            .bind(&run.idempotency_key)
            .bind(&run.label)
            .bind(run.sample_rate_hz)
            .bind(run.n_samples)
            .bind(axes_json)
            .bind(run.input_kind.as_str())
            .bind(run.unit.as_str())
            .bind(run.format.as_str())
            .bind(run.scale)
            // Until its first analysis, a run's frame length is its job's.
            .bind(params.frame_s)
            .bind(run.signal.as_str())
            .bind(&run.samples)
            .bind(run.body_bytes)
            .bind(run.started_us)
            .bind(now)
            .fetch_one(&mut *tx)
            .await?;
            let job_id = super::jobs::insert_job(
                &mut tx,
                run_id,
                batch_id,
                params,
                max_attempts,
                now,
                run.callback_url.as_deref(),
            )
            .await?;
            stored.push((run_id, Some(job_id)));
            self.bump_generation_in(&mut tx, &run.serial).await?;
        }
        if adding > 0 {
            self.announce_jobs_in(&mut tx).await?;
        }
        tx.commit().await?;
        for run in runs {
            self.bump_generation(&run.serial);
        }
        let mut outcomes = Vec::with_capacity(stored.len());
        for (run_id, job_id) in stored {
            let run = self
                .run(run_id)
                .await?
                .ok_or_else(|| StoreError::Corrupt(format!("run {run_id} not found")))?;
            outcomes.push(match job_id {
                Some(id) => UploadOutcome::Created {
                    run,
                    job: self
                        .job(id)
                        .await?
                        .ok_or_else(|| StoreError::Corrupt(format!("job {id} not found")))?,
                },
                None => UploadOutcome::Existing {
                    job: self.latest_job_for_run(run_id).await?,
                    run,
                },
            });
        }
        Ok((batch_id, outcomes))
    }

    pub async fn run(&self, id: i64) -> Result<Option<RunRecord>, StoreError> {
        let row = sqlx::query(AssertSqlSafe(format!(
            "SELECT {RUN_COLUMNS} FROM runs WHERE id = $1"
        )))
        .bind(id)
        .fetch_optional(&self.reads)
        .await?;
        row.as_ref().map(RunRecord::from_row).transpose()
    }

    /// Runs of a serial, oldest first.
    pub async fn runs_of(&self, serial: &str) -> Result<Vec<RunRecord>, StoreError> {
        let rows = sqlx::query(AssertSqlSafe(format!(
            "SELECT {RUN_COLUMNS} FROM runs WHERE serial = $1 ORDER BY started_us, id"
        )))
        .bind(serial)
        .fetch_all(&self.reads)
        .await?;
        rows.iter().map(RunRecord::from_row).collect()
    }

    /// Analysed runs whose stored analysis came from a method older than
    /// `current` and that no queued or running job is analysing again,
    /// oldest first; of one serial, or of every gyro.
    pub async fn outdated_runs(
        &self,
        current: u32,
        serial: Option<&str>,
    ) -> Result<Vec<RunRecord>, StoreError> {
        let rows = sqlx::query(AssertSqlSafe(format!(
            "SELECT {RUN_COLUMNS} FROM runs WHERE method_version < $1 AND ($2 IS NULL OR serial = $2) \
             AND NOT EXISTS (SELECT 1 FROM jobs j WHERE j.run_id = runs.id AND j.status IN ('queued', 'running')) \
             ORDER BY serial, started_us, id"
        )))
        .bind(i64::from(current))
        .bind(serial)
        .fetch_all(&self.reads)
        .await?;
        rows.iter().map(RunRecord::from_row).collect()
    }

    /// The stored samples of a run (internal scale, axis after axis).
    pub async fn samples(&self, run_id: i64) -> Result<Option<Vec<u8>>, StoreError> {
        Ok(sqlx::query_scalar("SELECT samples FROM runs WHERE id = $1")
            .bind(run_id)
            .fetch_optional(&self.reads)
            .await?)
    }

    /// The analysis JSON of the run's last successful job.
    pub async fn analysis_json(&self, run_id: i64) -> Result<Option<String>, StoreError> {
        let v: Option<Option<String>> =
            sqlx::query_scalar("SELECT analysis_json FROM runs WHERE id = $1")
                .bind(run_id)
                .fetch_optional(&self.reads)
                .await?;
        Ok(v.flatten())
    }

    /// The run's last successful analysis, read back for charts and exports.
    pub async fn analysis(&self, run_id: i64) -> Result<Option<StoredReport>, StoreError> {
        self.analysis_json(run_id)
            .await?
            .map(|text| {
                StoredReport::from_json(&text)
                    .map_err(|e| StoreError::Corrupt(format!("runs.analysis_json: {e}")))
            })
            .transpose()
    }

    /// Deletes a run with its frames and jobs; returns its serial if it existed.
    pub async fn delete_run(&self, run_id: i64) -> Result<Option<String>, StoreError> {
        let mut tx = self.pool.begin().await?;
        let serial: Option<String> =
            sqlx::query_scalar("DELETE FROM runs WHERE id = $1 RETURNING serial")
                .bind(run_id)
                .fetch_optional(&mut *tx)
                .await?;
        if let Some(serial) = &serial {
            self.bump_generation_in(&mut tx, serial).await?;
        }
        tx.commit().await?;
        if let Some(serial) = &serial {
            self.bump_generation(serial);
        }
        Ok(serial)
    }

    pub async fn latest_job_for_run(&self, run_id: i64) -> Result<Option<JobRecord>, StoreError> {
        let row = sqlx::query(AssertSqlSafe(format!(
            "SELECT {JOB_COLUMNS} FROM jobs j JOIN runs r ON r.id = j.run_id WHERE j.run_id = $1 ORDER BY j.id DESC LIMIT 1"
        )))
        .bind(run_id)
        .fetch_optional(&self.reads)
        .await?;
        row.as_ref().map(JobRecord::from_row).transpose()
    }

    /// Ids of a serial's runs, oldest first.
    pub async fn run_ids_of(&self, serial: &str) -> Result<Vec<i64>, StoreError> {
        let rows = sqlx::query("SELECT id FROM runs WHERE serial = $1 ORDER BY started_us, id")
            .bind(serial)
            .fetch_all(&self.reads)
            .await?;
        rows.iter()
            .map(|r| r.try_get("id").map_err(StoreError::from))
            .collect()
    }
}
