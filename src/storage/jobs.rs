//! The durable job queue: atomic claims with leases kept alive by a
//! heartbeat, retries up to a maximum number of attempts, cancellation,
//! and batches. Every path that makes a job final also creates its webhook
//! delivery (when it has a callback URL) in the same transaction.

use sqlx::{Any, Transaction};

use super::deliveries::enqueue_delivery;
use super::frames::FrameRow;
use super::records::{BatchRecord, JOB_COLUMNS, JobRecord, params_of, params_text};
use super::{Store, StoreError, now_us};
use crate::job::JobStatus;
use crate::job::{JobError, JobParams};
use crate::serial::Serial;
use sqlx::AssertSqlSafe;

/// A job taken from the queue by one worker.
#[derive(Debug, Clone)]
pub struct ClaimedJob {
    pub id: i64,
    pub run_id: i64,
    pub params: JobParams,
    pub attempts: i64,
    pub max_attempts: i64,
}

/// Filter of `GET /v1/jobs`.
#[derive(Debug, Clone, Default)]
pub struct JobFilter {
    pub status: Option<JobStatus>,
    pub serial: Option<Serial>,
    /// Only jobs with an id below this (the cursor of the previous page).
    pub before_id: Option<i64>,
    pub limit: i64,
}

/// A refusal to enqueue: `depth` jobs are queued or running, and `adding`
/// more would pass `limit`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QueueFull {
    pub depth: i64,
    pub adding: i64,
    pub limit: i64,
}

impl QueueFull {
    /// A request that adds more jobs than the limit can never succeed;
    /// retrying later helps only the others.
    pub fn is_permanent(&self) -> bool {
        self.adding > self.limit
    }
}

/// Jobs queued or running, read inside a write transaction so that the
/// count and the inserts that follow it are one atomic step.
pub(super) async fn queue_depth_in(
    tx: &mut sqlx::Transaction<'_, sqlx::Any>,
) -> Result<i64, StoreError> {
    Ok(
        sqlx::query_scalar("SELECT COUNT(*) FROM jobs WHERE status IN ('queued', 'running')")
            .fetch_one(&mut **tx)
            .await?,
    )
}

pub(super) async fn insert_job(
    tx: &mut Transaction<'_, Any>,
    run_id: i64,
    batch_id: Option<i64>,
    params: &JobParams,
    max_attempts: i64,
    now: i64,
    callback_url: Option<&str>,
) -> Result<i64, StoreError> {
    Ok(sqlx::query_scalar(
        "INSERT INTO jobs (run_id, batch_id, status, params_json, max_attempts, created_us, callback_url) \
         VALUES ($1, $2, 'queued', $3, $4, $5, $6) RETURNING id",
    )
    .bind(run_id)
    .bind(batch_id)
    .bind(params_text(params)?)
    .bind(max_attempts)
    .bind(now)
    .bind(callback_url)
    .fetch_one(&mut **tx)
    .await?)
}

impl Store {
    pub async fn job(&self, id: i64) -> Result<Option<JobRecord>, StoreError> {
        let row = sqlx::query(AssertSqlSafe(format!(
            "SELECT {JOB_COLUMNS} FROM jobs j JOIN runs r ON r.id = j.run_id WHERE j.id = $1"
        )))
        .bind(id)
        .fetch_optional(&self.reads)
        .await?;
        row.as_ref().map(JobRecord::from_row).transpose()
    }

    /// Newest first, filtered, at most `filter.limit`.
    pub async fn jobs(&self, filter: &JobFilter) -> Result<Vec<JobRecord>, StoreError> {
        let rows = sqlx::query(AssertSqlSafe(format!(
            "SELECT {JOB_COLUMNS} FROM jobs j JOIN runs r ON r.id = j.run_id \
             WHERE ($1 IS NULL OR j.status = $1) AND ($2 IS NULL OR r.serial = $2) AND ($3 IS NULL OR j.id < $3) \
             ORDER BY j.id DESC LIMIT $4"
        )))
        .bind(filter.status.map(JobStatus::as_str))
        .bind(filter.serial.as_ref().map(Serial::as_str))
        .bind(filter.before_id)
        .bind(filter.limit)
        .fetch_all(&self.reads)
        .await?;
        rows.iter().map(JobRecord::from_row).collect()
    }

    /// Jobs waiting or running.
    pub async fn queue_depth(&self) -> Result<i64, StoreError> {
        let (queued, running) = self.queue_counts().await?;
        Ok(queued + running)
    }

    /// (queued, running) job counts.
    pub async fn queue_counts(&self) -> Result<(i64, i64), StoreError> {
        Ok(sqlx::query_as(
            "SELECT COUNT(*) FILTER (WHERE status = 'queued'), COUNT(*) FILTER (WHERE status = 'running') FROM jobs",
        )
        .fetch_one(&self.reads)
        .await?)
    }

    /// Enqueues one job per (run, params) as a new batch, in one
    /// transaction; returns the batch id and the job ids, or the refusal
    /// when the jobs would take the queue past `max_queue` (counted in the
    /// same transaction as the inserts).
    pub async fn enqueue_batch(
        &self,
        jobs: &[(i64, JobParams)],
        max_attempts: i64,
        max_queue: i64,
    ) -> Result<Result<(i64, Vec<i64>), QueueFull>, StoreError> {
        let now = now_us();
        // A write transaction: the count must see every other writer's jobs.
        let (_turn, mut tx) = self.begin_write().await?;
        let depth = queue_depth_in(&mut tx).await?;
        let adding = jobs.len() as i64;
        if depth + adding > max_queue {
            tx.rollback().await?;
            return Ok(Err(QueueFull {
                depth,
                adding,
                limit: max_queue,
            }));
        }
        let batch: i64 =
            sqlx::query_scalar("INSERT INTO batches (created_us) VALUES ($1) RETURNING id")
                .bind(now)
                .fetch_one(&mut *tx)
                .await?;
        let mut ids = Vec::with_capacity(jobs.len());
        for (run_id, params) in jobs {
            ids.push(
                insert_job(
                    &mut tx,
                    *run_id,
                    Some(batch),
                    params,
                    max_attempts,
                    now,
                    None,
                )
                .await?,
            );
        }
        self.announce_jobs_in(&mut tx).await?;
        tx.commit().await?;
        Ok(Ok((batch, ids)))
    }

    pub async fn batch(&self, id: i64) -> Result<Option<BatchRecord>, StoreError> {
        let created: Option<i64> =
            sqlx::query_scalar("SELECT created_us FROM batches WHERE id = $1")
                .bind(id)
                .fetch_optional(&self.reads)
                .await?;
        let Some(created_us) = created else {
            return Ok(None);
        };
        let rows = sqlx::query(AssertSqlSafe(format!(
            "SELECT {JOB_COLUMNS} FROM jobs j JOIN runs r ON r.id = j.run_id WHERE j.batch_id = $1 ORDER BY j.id"
        )))
        .bind(id)
        .fetch_all(&self.reads)
        .await?;
        let jobs = rows
            .iter()
            .map(JobRecord::from_row)
            .collect::<Result<_, _>>()?;
        Ok(Some(BatchRecord {
            id,
            created_us,
            jobs,
        }))
    }

    /// Atomically takes the oldest queued job and leases it to `owner`
    /// until `lease_until_us`.
    pub async fn claim(
        &self,
        owner: &str,
        lease_until_us: i64,
    ) -> Result<Option<ClaimedJob>, StoreError> {
        let row: Option<(i64, i64, String, i64, i64)> = sqlx::query_as(AssertSqlSafe(format!(
            "UPDATE jobs SET status = 'running', attempts = attempts + 1, lease_owner = $1, \
             lease_until_us = $2, started_us = COALESCE(started_us, $3), progress = 0 \
             WHERE id = ({}) \
             RETURNING id, run_id, params_json, attempts, max_attempts",
            self.backend.oldest_queued_job()
        )))
        .bind(owner)
        .bind(lease_until_us)
        .bind(now_us())
        .fetch_optional(&self.pool)
        .await?;
        row.map(
            |(id, run_id, params_json, attempts, max_attempts)| -> Result<_, StoreError> {
                Ok(ClaimedJob {
                    id,
                    run_id,
                    params: params_of(&params_json)?,
                    attempts,
                    max_attempts,
                })
            },
        )
        .transpose()
    }

    /// Extends the lease and records progress. `false` means the job is no
    /// longer this owner's (canceled, or the lease was lost): stop working.
    pub async fn heartbeat(
        &self,
        job_id: i64,
        owner: &str,
        lease_until_us: i64,
        progress: f64,
    ) -> Result<bool, StoreError> {
        let done = sqlx::query(
            "UPDATE jobs SET lease_until_us = $1, progress = CASE WHEN progress > $2 THEN progress ELSE $2 END \
             WHERE id = $3 AND status = 'running' AND lease_owner = $4",
        )
        .bind(lease_until_us)
        .bind(progress)
        .bind(job_id)
        .bind(owner)
        .execute(&self.pool)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    /// Writes a job's result, in one transaction: the run's frames are
    /// replaced, never duplicated, and the run's `frame_s` becomes the one
    /// this analysis used (a reanalysis may have changed it). The job stays
    /// running until [`Store::complete`], so that the caller can refresh
    /// what is derived from the history first. Returns `false` (and writes
    /// nothing) if the job is no longer this owner's.
    pub async fn record_result(
        &self,
        job: &ClaimedJob,
        owner: &str,
        frames: &[FrameRow],
        analysis_json: &str,
        method_version: u32,
    ) -> Result<bool, StoreError> {
        let mut tx = self.pool.begin().await?;
        let mine = sqlx::query(
            "UPDATE jobs SET progress = 1 WHERE id = $1 AND status = 'running' AND lease_owner = $2",
        )
        .bind(job.id)
        .bind(owner)
        .execute(&mut *tx)
        .await?;
        if mine.rows_affected() != 1 {
            tx.rollback().await?;
            return Ok(false);
        }
        sqlx::query("DELETE FROM frames WHERE run_id = $1")
            .bind(job.run_id)
            .execute(&mut *tx)
            .await?;
        super::frames::insert_frames(&mut tx, job.run_id, frames, method_version).await?;
        let serial: String = sqlx::query_scalar(
            "UPDATE runs SET analysis_json = $1, frame_s = $2, method_version = $3 WHERE id = $4 RETURNING serial",
        )
        .bind(analysis_json)
        .bind(job.params.frame_s)
        .bind(i64::from(method_version))
        .bind(job.run_id)
        .fetch_one(&mut *tx)
        .await?;
        self.bump_generation_in(&mut tx, &serial).await?;
        tx.commit().await?;
        self.bump_generation(&serial);
        Ok(true)
    }

    /// Marks a job whose result is recorded as succeeded and queues its
    /// webhook, in one transaction. Returns `false` if the job is no
    /// longer this owner's.
    pub async fn complete(&self, job_id: i64, owner: &str) -> Result<bool, StoreError> {
        let mut tx = self.pool.begin().await?;
        let mine = sqlx::query(
            "UPDATE jobs SET status = 'succeeded', progress = 1, finished_us = $1, error_json = NULL, \
             lease_owner = NULL, lease_until_us = NULL WHERE id = $2 AND status = 'running' AND lease_owner = $3",
        )
        .bind(now_us())
        .bind(job_id)
        .bind(owner)
        .execute(&mut *tx)
        .await?;
        if mine.rows_affected() != 1 {
            tx.rollback().await?;
            return Ok(false);
        }
        enqueue_delivery(&mut tx, job_id).await?;
        tx.commit().await?;
        Ok(true)
    }

    /// Records a failed attempt: back to the queue while attempts remain
    /// and `retry` is true, else failed for good with `error`.
    pub async fn fail(
        &self,
        job_id: i64,
        owner: &str,
        error: &JobError,
        retry: bool,
    ) -> Result<(), StoreError> {
        let mut tx = self.pool.begin().await?;
        let done = sqlx::query(
            "UPDATE jobs SET status = CASE WHEN $1 AND attempts < max_attempts THEN 'queued' ELSE 'failed' END, \
             finished_us = CASE WHEN $1 AND attempts < max_attempts THEN NULL ELSE $2 END, \
             error_json = $3, lease_owner = NULL, lease_until_us = NULL \
             WHERE id = $4 AND status = 'running' AND lease_owner = $5",
        )
        .bind(retry)
        .bind(now_us())
        .bind(serde_json::to_string(error).map_err(|e| StoreError::Corrupt(e.to_string()))?)
        .bind(job_id)
        .bind(owner)
        .execute(&mut *tx)
        .await?;
        if done.rows_affected() == 1 {
            enqueue_delivery(&mut tx, job_id).await?;
        }
        tx.commit().await?;
        Ok(())
    }

    /// Puts a running job back in the queue and returns its attempt: the
    /// database, not the job, failed (full disk, read-only file).
    pub async fn defer(&self, job_id: i64, owner: &str) -> Result<(), StoreError> {
        sqlx::query(
            "UPDATE jobs SET status = 'queued', attempts = CASE WHEN attempts > 0 THEN attempts - 1 ELSE 0 END, \
             lease_owner = NULL, lease_until_us = NULL, progress = 0 \
             WHERE id = $1 AND status = 'running' AND lease_owner = $2",
        )
        .bind(job_id)
        .bind(owner)
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    /// Returns jobs whose lease ran out (their worker died) to the queue,
    /// or fails them when they have used every attempt. Returns how many.
    pub async fn requeue_expired(&self) -> Result<u64, StoreError> {
        let now = now_us();
        let mut tx = self.pool.begin().await?;
        let failed: Vec<i64> = sqlx::query_scalar(AssertSqlSafe(format!(
            "UPDATE jobs SET status = 'failed', finished_us = $1, lease_owner = NULL, lease_until_us = NULL, \
             error_json = CAST({}('type', 'lease_expired', 'detail', \
               'the worker stopped heartbeating on every attempt (' || attempts || ' of ' || max_attempts || ')') AS TEXT) \
             WHERE status = 'running' AND lease_until_us < $1 AND attempts >= max_attempts RETURNING id",
            self.backend.json_object()
        )))
        .bind(now)
        .fetch_all(&mut *tx)
        .await?;
        for id in &failed {
            enqueue_delivery(&mut tx, *id).await?;
        }
        let requeued = sqlx::query(
            "UPDATE jobs SET status = 'queued', lease_owner = NULL, lease_until_us = NULL \
             WHERE status = 'running' AND lease_until_us < $1",
        )
        .bind(now)
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(failed.len() as u64 + requeued.rows_affected())
    }

    /// At start-up, when this process holds the instance lock and so no
    /// other worker can be alive: every running job was cut short by a
    /// crash. They go back to the queue at once without counting the
    /// attempt; a job interrupted `max_interruptions` times fails instead.
    pub async fn recover_orphans(&self, max_interruptions: i64) -> Result<u64, StoreError> {
        let mut tx = self.pool.begin().await?;
        let failed: Vec<i64> = sqlx::query_scalar(AssertSqlSafe(format!(
            "UPDATE jobs SET status = 'failed', finished_us = $1, lease_owner = NULL, lease_until_us = NULL, \
             interruptions = interruptions + 1, error_json = CAST({}('type', 'interrupted', 'detail', \
               'the server stopped while running this job ' || (interruptions + 1) || ' times') AS TEXT) \
             WHERE status = 'running' AND interruptions + 1 >= $2 RETURNING id",
            self.backend.json_object()
        )))
        .bind(now_us())
        .bind(max_interruptions)
        .fetch_all(&mut *tx)
        .await?;
        for id in &failed {
            enqueue_delivery(&mut tx, *id).await?;
        }
        let requeued = sqlx::query(
            "UPDATE jobs SET status = 'queued', attempts = CASE WHEN attempts > 0 THEN attempts - 1 ELSE 0 END, interruptions = interruptions + 1, \
             lease_owner = NULL, lease_until_us = NULL WHERE status = 'running'",
        )
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(failed.len() as u64 + requeued.rows_affected())
    }

    /// On graceful shutdown: hands this owner's running jobs back to the
    /// queue without counting the interrupted attempt.
    pub async fn release(&self, owner: &str) -> Result<u64, StoreError> {
        let done = sqlx::query(
            "UPDATE jobs SET status = 'queued', attempts = CASE WHEN attempts > 0 THEN attempts - 1 ELSE 0 END, lease_owner = NULL, \
             lease_until_us = NULL WHERE status = 'running' AND lease_owner = $1",
        )
        .bind(owner)
        .execute(&self.pool)
        .await?;
        Ok(done.rows_affected())
    }

    /// Cancels a queued or running job; returns the job as it now is.
    pub async fn cancel(&self, job_id: i64) -> Result<Option<JobRecord>, StoreError> {
        let mut tx = self.pool.begin().await?;
        let done = sqlx::query(
            "UPDATE jobs SET status = 'canceled', finished_us = $1, lease_owner = NULL, lease_until_us = NULL \
             WHERE id = $2 AND status IN ('queued', 'running')",
        )
        .bind(now_us())
        .bind(job_id)
        .execute(&mut *tx)
        .await?;
        if done.rows_affected() == 1 {
            enqueue_delivery(&mut tx, job_id).await?;
        }
        tx.commit().await?;
        self.job(job_id).await
    }
}
