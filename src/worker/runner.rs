//! The worker loop and the execution of one job.

use std::panic::AssertUnwindSafe;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use tokio::sync::{Notify, watch};

use super::results::frame_rows;
use crate::analysis;
use crate::job::{JobError, JobErrorKind};
use crate::metrics::Metrics;
use crate::recording::Recording;
use crate::service::forecast::refresh_forecasts;
use crate::storage::{ClaimedJob, Store, StoreError, decode_samples, now_us};

/// How the workers run.
#[derive(Debug, Clone)]
pub struct WorkerConfig {
    /// Jobs run at once (each also uses the whole CPU pool).
    pub concurrency: usize,
    /// Lease length; the heartbeat renews it three times per lease.
    pub lease: Duration,
    /// This process's name on the leases it holds.
    pub owner: String,
}

/// Runs `config.concurrency` workers until `shutdown` turns true; then
/// stops claiming, lets running jobs finish for up to `grace`, and hands
/// back to the queue what is still held.
pub async fn run_workers(
    store: Store,
    pool: Arc<rayon::ThreadPool>,
    config: WorkerConfig,
    wake: Arc<Notify>,
    metrics: Arc<Metrics>,
    mut shutdown: watch::Receiver<bool>,
    grace: Duration,
) {
    let mut handles = Vec::new();
    let listener = spawn_wakeup_listener(&store, wake.clone(), shutdown.clone()).await;
    let idle_poll = store.idle_poll();
    for _ in 0..config.concurrency.max(1) {
        let ctx = Ctx {
            store: store.clone(),
            pool: pool.clone(),
            config: config.clone(),
            metrics: metrics.clone(),
        };
        let wake = wake.clone();
        let mut stop = shutdown.clone();
        handles.push(tokio::spawn(async move {
            loop {
                if *stop.borrow() {
                    break;
                }
                // Registered before the claim, so a wake-up sent while the
                // queue is being read is not missed.
                let notified = wake.notified();
                tokio::pin!(notified);
                notified.as_mut().enable();
                let pause = match ctx.next().await {
                    Ok(Turn::Worked) => continue,
                    Ok(Turn::Idle) => idle_poll,
                    Ok(Turn::StorageDown) => STORAGE_BACKOFF,
                    Err(e) => {
                        tracing::warn!(error = %e, "worker could not claim a job");
                        if e.is_storage_unavailable() {
                            STORAGE_BACKOFF
                        } else {
                            Duration::from_millis(500)
                        }
                    }
                };
                tokio::select! {
                    _ = &mut notified, if pause < STORAGE_BACKOFF => {}
                    _ = tokio::time::sleep(pause) => {}
                    _ = stop.changed() => {}
                }
            }
        }));
    }
    // Expired leases (a worker of another process died) go back to the queue.
    let sweeper = {
        let store = store.clone();
        let every = config.lease / 2;
        let mut stop = shutdown.clone();
        tokio::spawn(async move {
            loop {
                tokio::select! {
                    _ = tokio::time::sleep(every) => {}
                    _ = stop.changed() => break,
                }
                if let Err(e) = store.requeue_expired().await {
                    tracing::warn!(error = %e, "could not requeue expired leases");
                }
            }
        })
    };
    let _ = shutdown.wait_for(|s| *s).await;
    let all = futures_join(handles);
    if tokio::time::timeout(grace, all).await.is_err() {
        tracing::warn!("jobs still running after the grace period; handing them back to the queue");
    }
    sweeper.abort();
    if let Some(listener) = listener {
        listener.abort();
    }
    match store.release(&config.owner).await {
        Ok(n) if n > 0 => tracing::info!(jobs = n, "released held jobs to the queue"),
        Ok(_) => {}
        Err(e) => tracing::warn!(error = %e, "could not release held jobs"),
    }
}

/// On PostgreSQL, a task that wakes this process's idle workers whenever
/// any node queues jobs; `None` on SQLite (the HTTP layer wakes them).
async fn spawn_wakeup_listener(
    store: &Store,
    wake: Arc<Notify>,
    mut stop: watch::Receiver<bool>,
) -> Option<tokio::task::JoinHandle<()>> {
    let mut wakeups = match store.job_wakeups().await {
        Ok(w) => w?,
        Err(e) => {
            tracing::warn!(error = %e, "cannot listen for queued jobs; workers poll instead");
            return None;
        }
    };
    Some(tokio::spawn(async move {
        loop {
            tokio::select! {
                got = wakeups.next() => match got {
                    Ok(()) => wake.notify_waiters(),
                    Err(e) => {
                        tracing::warn!(error = %e, "job wake-ups interrupted");
                        tokio::time::sleep(Duration::from_secs(1)).await;
                    }
                },
                _ = stop.changed() => break,
            }
        }
    }))
}

async fn futures_join(handles: Vec<tokio::task::JoinHandle<()>>) {
    for h in handles {
        let _ = h.await;
    }
}

/// How long a worker waits after the database refused a write (full disk,
/// read-only) before it claims again.
const STORAGE_BACKOFF: Duration = Duration::from_secs(10);

/// What one turn of a worker's loop did.
enum Turn {
    Worked,
    Idle,
    /// The database could not take the result; the job went back to the
    /// queue with its attempt returned.
    StorageDown,
}

struct Ctx {
    store: Store,
    pool: Arc<rayon::ThreadPool>,
    config: WorkerConfig,
    metrics: Arc<Metrics>,
}

/// Why one attempt at a job ended without a result.
enum Failure {
    /// The input or parameters cannot be analysed: retrying cannot help.
    Permanent(JobError),
    /// The database failed: try again later.
    Transient(StoreError),
}

impl Ctx {
    /// Claims and runs one job.
    async fn next(&self) -> Result<Turn, StoreError> {
        let lease_until = now_us() + self.config.lease.as_micros() as i64;
        let Some(job) = self.store.claim(&self.config.owner, lease_until).await? else {
            return Ok(Turn::Idle);
        };
        let started = Instant::now();
        tracing::info!(
            job = job.id,
            run = job.run_id,
            attempt = job.attempts,
            "job started"
        );
        match self.execute(&job).await {
            Ok(true) => {
                self.metrics.job_finished("succeeded", started.elapsed());
                tracing::info!(
                    job = job.id,
                    seconds = started.elapsed().as_secs_f64(),
                    "job succeeded"
                );
            }
            Ok(false) => {
                self.metrics.job_finished("canceled", started.elapsed());
                tracing::info!(
                    job = job.id,
                    "job was canceled or lost its lease; result discarded"
                );
            }
            Err(Failure::Permanent(error)) => {
                self.metrics.job_finished("failed", started.elapsed());
                tracing::warn!(job = job.id, error = %error.detail, "job failed");
                self.store
                    .fail(job.id, &self.config.owner, &error, false)
                    .await?;
            }
            Err(Failure::Transient(e)) if e.is_storage_unavailable() => {
                // Not the job's fault: give the attempt back and wait.
                tracing::warn!(job = job.id, error = %e, "the database refused the result; the job goes back to the queue");
                self.store.defer(job.id, &self.config.owner).await?;
                return Ok(Turn::StorageDown);
            }
            Err(Failure::Transient(e)) => {
                tracing::warn!(job = job.id, error = %e, "job attempt failed; will retry");
                let error = JobError::storage(e.to_string());
                self.store
                    .fail(job.id, &self.config.owner, &error, true)
                    .await?;
            }
        }
        Ok(Turn::Worked)
    }

    /// Awaits `work` while renewing the job's lease every third of it with
    /// the latest `progress`; `None` when the lease was lost (the job was
    /// canceled or taken over), and `work` is then dropped.
    async fn with_heartbeat<T>(
        &self,
        job: &ClaimedJob,
        progress: &AtomicU64,
        work: impl std::future::Future<Output = T>,
    ) -> Option<T> {
        let heartbeat_every = self.config.lease / 3;
        let mut work = std::pin::pin!(work);
        loop {
            tokio::select! {
                r = &mut work => return Some(r),
                _ = tokio::time::sleep(heartbeat_every) => {
                    let p = f64::from_bits(progress.load(Ordering::Relaxed)).min(0.99);
                    let until = now_us() + self.config.lease.as_micros() as i64;
                    match self.store.heartbeat(job.id, &self.config.owner, until, p).await {
                        Ok(true) => {}
                        Ok(false) => return None,
                        Err(e) => tracing::warn!(job = job.id, error = %e, "heartbeat failed"),
                    }
                }
            }
        }
    }

    async fn execute(&self, job: &ClaimedJob) -> Result<bool, Failure> {
        let store = &self.store;
        let run = store
            .run(job.run_id)
            .await
            .map_err(Failure::of_store)?
            .ok_or_else(|| {
                Failure::permanent(JobErrorKind::RunMissing, "the job's run no longer exists")
            })?;
        let bytes = store
            .samples(run.id)
            .await
            .map_err(Failure::Transient)?
            .ok_or_else(|| {
                Failure::permanent(JobErrorKind::RunMissing, "the run's samples are gone")
            })?;
        let axes = decode_samples(&bytes, &run.axes)
            .map_err(|e| Failure::permanent(JobErrorKind::Corrupt, e.to_string()))?;
        drop(bytes);
        let rec = Recording {
            sample_rate_hz: run.sample_rate_hz,
            kind: run.input_kind,
            unit: run.unit,
            signal: run.signal,
            axes,
            timing: None,
        };
        let analysis_params = job.params.analysis_params();

        let progress = Arc::new(AtomicU64::new(0f64.to_bits()));
        let (tx, rx) = tokio::sync::oneshot::channel();
        {
            let progress = progress.clone();
            self.pool.spawn(move || {
                let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| {
                    analysis::analyze(&rec, &analysis_params, &|f| {
                        progress.store(f.to_bits(), Ordering::Relaxed);
                    })
                }));
                let _ = tx.send(outcome);
            });
        }
        let Some(outcome) = self.with_heartbeat(job, &progress, rx).await else {
            return Ok(false);
        };
        let report = match outcome {
            Err(_) => {
                return Err(Failure::permanent(
                    JobErrorKind::Internal,
                    "the analysis failed unexpectedly",
                ));
            }
            Ok(Err(_)) => {
                return Err(Failure::permanent(
                    JobErrorKind::Internal,
                    "the analysis panicked",
                ));
            }
            Ok(Ok(Err(e))) => {
                return Err(Failure::permanent(JobErrorKind::Analysis, e.to_string()));
            }
            Ok(Ok(Ok(report))) => report,
        };
        let rows = frame_rows(&report, run.started_us);
        let json = serde_json::to_string(&report)
            .map_err(|e| Failure::permanent(JobErrorKind::Internal, e.to_string()))?;
        let owner = &self.config.owner;
        let recorded = store
            .record_result(job, owner, &rows, &json, report.method.version)
            .await
            .map_err(Failure::Transient)?;
        if !recorded {
            return Ok(false);
        }
        // The forecast cache (which the fleet reads) is refreshed before the
        // job is marked succeeded: a client that sees "succeeded" sees its
        // run in the fleet too. A crash in between leaves the job running;
        // its lease expires and the analysis runs again.
        // It can take seconds for long histories: the lease is kept meanwhile.
        let refresh = refresh_forecasts(store, &run.serial, Some(&*self.pool));
        match self.with_heartbeat(job, &progress, refresh).await {
            None => return Ok(false),
            Some(Err(e)) => {
                tracing::warn!(serial = %run.serial, error = %e, "could not refresh forecasts");
            }
            Some(Ok(())) => {}
        }
        store
            .complete(job.id, owner)
            .await
            .map_err(Failure::Transient)
    }
}

impl Failure {
    fn permanent(kind: JobErrorKind, detail: impl Into<String>) -> Self {
        Failure::Permanent(JobError::analysis(kind, detail))
    }

    /// A run that cannot be read back fails the job; a database that
    /// cannot be read is retried.
    fn of_store(e: StoreError) -> Self {
        match e {
            StoreError::Corrupt(detail) => Failure::permanent(JobErrorKind::Corrupt, detail),
            other => Failure::Transient(other),
        }
    }
}
