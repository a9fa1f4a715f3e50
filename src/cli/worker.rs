//! `gyrocast worker`: an analysis-only process on a PostgreSQL database
//! shared with API nodes (`gyrocast serve --workers 0`) and other workers.

use clap::Args;

use super::CliError;
use super::serve::{init_logging, lease, seconds};
use crate::server::{WorkerNodeConfig, run_worker_node, shutdown_signal};

#[derive(Debug, Args, Clone)]
pub struct WorkerArgs {
    /// PostgreSQL URL of the shared database, e.g. postgres://gyrocast@db/gyrocast.
    #[arg(long, env = "GYROCAST_DB")]
    pub db: String,
    /// Analysis threads (and jobs run at once) [default: all cores].
    #[arg(long, env = "GYROCAST_WORKERS")]
    pub threads: Option<usize>,
    /// Job lease, s: a job whose worker stops heartbeating this long is
    /// retried by another worker.
    #[arg(long, env = "GYROCAST_LEASE_S", default_value_t = 10.0)]
    pub lease_s: f64,
    /// On SIGTERM/SIGINT: how long running jobs get to finish before they
    /// go back to the queue, s.
    #[arg(long, env = "GYROCAST_SHUTDOWN_GRACE_S", default_value_t = 20.0)]
    pub shutdown_grace_s: f64,
    /// Log as JSON lines.
    #[arg(long, env = "GYROCAST_LOG_JSON")]
    pub log_json: bool,
}

pub fn run(args: &WorkerArgs) -> Result<(), CliError> {
    init_logging(args.log_json);
    let threads = args.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    if threads == 0 {
        return Err(CliError::Flag {
            flag: "threads",
            message: "a worker needs at least one thread".into(),
        });
    }
    let config = WorkerNodeConfig {
        db: args.db.clone(),
        threads,
        lease: lease(args.lease_s)?,
        shutdown_grace: seconds("shutdown-grace-s", args.shutdown_grace_s)?,
    };
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| CliError::Output(e.to_string()))?;
    runtime.block_on(async {
        eprintln!("gyrocast worker on {} with {threads} threads", config.db);
        run_worker_node(config, shutdown_signal()).await?;
        Ok(())
    })
}
