//! `gyrocast worker`: a process that only analyses. It claims jobs from a
//! PostgreSQL queue shared with any number of API nodes and other workers
//! (`FOR UPDATE SKIP LOCKED`), is woken by their NOTIFY, heartbeats its
//! leases, and on SIGTERM hands back what it still holds. A worker that is
//! killed loses its leases when they run out, and another finishes its
//! jobs; no job's result is written twice (a result is recorded only under
//! a lease its writer still holds).

use std::sync::Arc;
use std::time::Duration;

use tokio::sync::{Notify, watch};

use super::{ServerError, owner_name};
use crate::metrics::Metrics;
use crate::storage::{Backend, Store};
use crate::worker::{self, WorkerConfig};

/// How a worker process runs.
#[derive(Debug, Clone)]
pub struct WorkerNodeConfig {
    /// `postgres://...`: the database every node shares.
    pub db: String,
    /// Analysis threads, and jobs run at once.
    pub threads: usize,
    /// Job lease; the heartbeat renews it three times per lease.
    pub lease: Duration,
    /// On shutdown: how long running jobs get to finish.
    pub shutdown_grace: Duration,
}

/// Runs workers on `config.db` until `shutdown` resolves, then drains.
pub async fn run_worker_node<F>(config: WorkerNodeConfig, shutdown: F) -> Result<(), ServerError>
where
    F: std::future::Future<Output = ()> + Send + 'static,
{
    if Backend::of_url(&config.db) != Backend::Postgres {
        return Err(ServerError::Config(format!(
            "gyrocast worker needs a PostgreSQL database (--db postgres://...), not {}: \
             on SQLite, `gyrocast serve` runs the workers itself",
            config.db
        )));
    }
    let store = Store::open(&config.db).await?;
    let threads = config.threads.max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("gyrocast-analysis-{i}"))
        .start_handler(|_| crate::thread_priority::idle())
        .build()
        .map_err(|e| ServerError::Pool(e.to_string()))?;
    let worker_config = WorkerConfig {
        concurrency: threads,
        lease: config.lease,
        owner: owner_name(),
    };
    tracing::info!(owner = %worker_config.owner, threads, "gyrocast worker started");
    let (stop_tx, stop_rx) = watch::channel(false);
    tokio::spawn(async move {
        shutdown.await;
        tracing::info!("shutting down: no new jobs are claimed; running ones finish or go back");
        let _ = stop_tx.send(true);
    });
    worker::run_workers(
        store.clone(),
        Arc::new(pool),
        worker_config,
        Arc::new(Notify::new()),
        Arc::new(Metrics::default()),
        stop_rx,
        config.shutdown_grace,
    )
    .await;
    store.close().await;
    Ok(())
}
