//! Start-up and shutdown of the service: open the database (applying
//! migrations), take the instance lock, recover jobs a crash left behind,
//! bind the listener (port 0 for tests), then serve HTTP and run the
//! workers (and the webhook sender) side by side until shutdown, draining
//! within a bounded time.

mod connections;
mod worker_node;

use std::fs::File;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use thiserror::Error;
use tokio::net::TcpListener;
use tokio::sync::{Notify, watch};

use crate::http::edge::EdgePolicy;
use crate::http::{self, AppState, AuthPolicy, Limits};
use crate::metrics::Metrics;
use crate::storage::{Store, StoreError};
use crate::webhook::{AllowEntry, Backoff, WebhookPolicy};
use crate::worker::{self, DeliveryConfig, Senders, WorkerConfig};

pub use crate::storage::database_path;
pub use connections::ConnectionLimits;
pub use worker_node::{WorkerNodeConfig, run_worker_node};

/// Everything `gyrocast serve` can be told.
#[derive(Debug, Clone)]
pub struct ServeConfig {
    pub addr: String,
    /// SQLite URL, e.g. `sqlite://gyrocast.db`.
    pub db: String,
    /// CPU threads for analyses (and jobs run at once); 0 serves the API
    /// only, leaving jobs queued for another process.
    pub workers: usize,
    pub max_body_bytes: u64,
    pub lease: Duration,
    pub max_attempts: i64,
    /// Uploads get 503 while this many jobs are queued or running.
    pub max_queue: i64,
    /// How long shutdown waits for running jobs and open requests before
    /// handing the jobs back and closing the connections.
    pub shutdown_grace: Duration,
    /// Longest time any request but an upload may take (408 above).
    pub request_timeout: Duration,
    /// Longest time an upload may take in all.
    pub upload_timeout: Duration,
    /// Longest pause between two pieces of a request body (408 above).
    pub body_idle_timeout: Duration,
    pub connections: ConnectionLimits,
    /// Cap on the database size, bytes (writes past it fail as on a full
    /// disk).
    pub max_db_bytes: Option<u64>,
    /// HMAC key of webhook signatures; `None` uses the one kept in the
    /// database (generated at first start).
    pub webhook_secret: Option<String>,
    /// Retry schedule of webhook deliveries.
    pub webhook_backoff: Backoff,
    /// Longest time one webhook POST may take.
    pub webhook_timeout: Duration,
    /// Host names accepted in `Host` on a loopback bind besides loopback
    /// names and addresses (lower case, without port).
    pub allowed_hosts: Vec<String>,
    /// Webhook targets let through that the default policy refuses
    /// (loopback, private, link-local ... addresses).
    pub webhook_allow: Vec<AllowEntry>,
    /// PEM file of extra CA certificates trusted for https webhooks.
    pub webhook_ca: Option<PathBuf>,
}

impl Default for ServeConfig {
    fn default() -> Self {
        ServeConfig {
            addr: "127.0.0.1:8080".into(),
            db: "sqlite://gyrocast.db".into(),
            workers: std::thread::available_parallelism().map_or(2, usize::from),
            max_body_bytes: 256 * 1024 * 1024,
            lease: Duration::from_secs(10),
            max_attempts: 3,
            max_queue: 1000,
            shutdown_grace: Duration::from_secs(20),
            request_timeout: Duration::from_secs(30),
            upload_timeout: Duration::from_secs(600),
            body_idle_timeout: Duration::from_secs(30),
            connections: ConnectionLimits::default(),
            max_db_bytes: None,
            webhook_secret: None,
            webhook_backoff: Backoff::default(),
            webhook_timeout: Duration::from_secs(10),
            allowed_hosts: Vec::new(),
            webhook_allow: Vec::new(),
            webhook_ca: None,
        }
    }
}

#[derive(Debug, Error)]
pub enum ServerError {
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error("cannot listen on {addr}: {source}")]
    Bind {
        addr: String,
        source: std::io::Error,
    },
    #[error("lock file {path}: {source}")]
    Lock {
        path: String,
        source: std::io::Error,
    },
    #[error(
        "database {path} is in use by another gyrocast process (lock file {path}.lock is held)"
    )]
    Locked { path: String },
    #[error("cannot start the analysis thread pool: {0}")]
    Pool(String),
    #[error("configuration: {0}")]
    Config(String),
    #[error("--webhook-ca {}: {reason}", .path.display())]
    WebhookCa { path: PathBuf, reason: String },
    #[error(transparent)]
    Webhooks(#[from] worker::DeliveryError),
}

/// Webhook deliveries in flight at once, in all and to one `host:port`.
const WEBHOOK_CONCURRENCY: usize = 64;
const WEBHOOK_PER_TARGET: usize = 4;

/// The certificates of the `--webhook-ca` file.
fn webhook_roots(path: &Path) -> Result<Vec<reqwest::Certificate>, ServerError> {
    let error = |reason: String| ServerError::WebhookCa {
        path: path.to_path_buf(),
        reason,
    };
    let pem = std::fs::read(path).map_err(|e| error(e.to_string()))?;
    let roots = reqwest::Certificate::from_pem_bundle(&pem).map_err(|e| error(e.to_string()))?;
    if roots.is_empty() {
        return Err(error(
            "no PEM certificate (-----BEGIN CERTIFICATE-----) in it".into(),
        ));
    }
    Ok(roots)
}

/// A job whose run was cut short by the death of the whole process this
/// many times fails instead of being retried again: it may be what kills
/// the process. Killing gyrocast from outside (deploys, OOM kills of other
/// processes, tests) also counts, so the bound is generous.
const MAX_INTERRUPTIONS: i64 = 50;

/// A built, bound, not yet running service.
pub struct Application {
    listener: TcpListener,
    state: AppState,
    pool: Arc<rayon::ThreadPool>,
    worker: WorkerConfig,
    grace: Duration,
    connections: ConnectionLimits,
    /// `None` on a read-only database (nothing can be recorded).
    deliveries: Option<DeliveryConfig>,
    _lock: Option<File>,
}

/// Owner name on this process's leases: unique per start.
pub(crate) fn owner_name() -> String {
    format!("{}-{}", std::process::id(), crate::storage::now_us())
}

impl Application {
    pub async fn build(config: ServeConfig) -> Result<Self, ServerError> {
        let owner = owner_name();
        let lock = match database_path(&config.db) {
            Some(path) => Some(take_lock(&path)?),
            None => None,
        };
        let store = Store::open_capped(&config.db, config.max_db_bytes).await?;
        // Holding the lock, no other worker can be alive: whatever was
        // running was cut short by a crash and can be retried at once.
        if store.is_read_only() {
            tracing::warn!("the database is read-only: reads work, uploads and jobs answer 503");
        } else if store.backend() == crate::storage::Backend::Sqlite {
            // On PostgreSQL other nodes' workers may be running jobs right
            // now; a job whose worker died comes back when its lease ends.
            let recovered = store.recover_orphans(MAX_INTERRUPTIONS).await?;
            if recovered > 0 {
                tracing::info!(jobs = recovered, "recovered jobs interrupted by a crash");
            }
        }
        let listener =
            TcpListener::bind(&config.addr)
                .await
                .map_err(|source| ServerError::Bind {
                    addr: config.addr.clone(),
                    source,
                })?;
        let beyond_loopback = listener
            .local_addr()
            .map(|a| !a.ip().is_loopback())
            .unwrap_or(true);
        if beyond_loopback && store.active_key_count().await? == 0 {
            return Err(ServerError::Config(format!(
                "refusing to listen on {} without an API key: anyone on the network could                  upload and delete. Make a key first (`gyrocast keys create --role admin --db {}`),                  or listen on 127.0.0.1",
                config.addr, config.db
            )));
        }
        let webhook_policy = Arc::new(WebhookPolicy::new(config.webhook_allow.clone()));
        if !config.webhook_allow.is_empty() {
            let allowed: Vec<String> = config.webhook_allow.iter().map(|e| e.to_string()).collect();
            tracing::info!(allow = %allowed.join(","), "webhook targets allowed beyond the default policy");
        }
        let deliveries = if store.is_read_only() {
            None
        } else {
            let roots = match &config.webhook_ca {
                Some(path) => webhook_roots(path)?,
                None => Vec::new(),
            };
            // Built here, so a CA file rustls refuses stops the start.
            let senders = Senders::build(webhook_policy.clone(), config.webhook_timeout, &roots)
                .map_err(|e| match &config.webhook_ca {
                    Some(path) => ServerError::WebhookCa {
                        path: path.clone(),
                        reason: e.to_string(),
                    },
                    None => ServerError::Webhooks(e),
                })?;
            let secret = match &config.webhook_secret {
                Some(s) if s.is_empty() => {
                    return Err(ServerError::Config("the webhook secret is empty".into()));
                }
                Some(s) => s.clone(),
                None => store.webhook_secret().await?,
            };
            Some(DeliveryConfig {
                secret: Arc::new(secret),
                backoff: config.webhook_backoff,
                poll: config
                    .webhook_backoff
                    .base
                    .clamp(Duration::from_millis(20), Duration::from_millis(250)),
                concurrency: WEBHOOK_CONCURRENCY,
                per_target: WEBHOOK_PER_TARGET,
                senders,
                owner: owner.clone(),
                lease: config.webhook_timeout * 2 + Duration::from_secs(30),
            })
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(config.workers.max(1))
            .thread_name(|i| format!("gyrocast-analysis-{i}"))
            .start_handler(|_| crate::thread_priority::idle())
            .build()
            .map_err(|e| ServerError::Pool(e.to_string()))?;
        let state = AppState {
            store,
            limits: Arc::new(Limits {
                max_body_bytes: config.max_body_bytes,
                max_attempts: config.max_attempts,
                max_queue: config.max_queue,
                request_timeout: config.request_timeout,
                upload_timeout: config.upload_timeout,
                body_idle_timeout: config.body_idle_timeout,
                webhook_policy,
            }),
            metrics: Arc::new(Metrics::default()),
            wake: Arc::new(Notify::new()),
            auth: Arc::new(AuthPolicy::new(beyond_loopback)),
            cache: Arc::default(),
            fleet: Arc::default(),
            edge: Arc::new(EdgePolicy {
                loopback_only: !beyond_loopback,
                allowed_hosts: config.allowed_hosts.clone(),
                max_header_bytes: config.connections.max_header_bytes,
                max_headers: config.connections.max_headers,
                max_body_bytes: config.max_body_bytes,
            }),
        };
        Ok(Application {
            listener,
            state,
            pool: Arc::new(pool),
            worker: WorkerConfig {
                concurrency: config.workers,
                lease: config.lease,
                owner,
            },
            grace: config.shutdown_grace,
            connections: config.connections,
            deliveries,
            _lock: lock,
        })
    }

    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.listener.local_addr()
    }

    pub fn store(&self) -> &Store {
        &self.state.store
    }

    /// Serves until `shutdown` resolves, then stops taking requests and
    /// jobs, and drains.
    pub async fn run_until<F>(self, shutdown: F) -> Result<(), ServerError>
    where
        F: std::future::Future<Output = ()> + Send + 'static,
    {
        let (stop_tx, stop_rx) = watch::channel(false);
        // A read-only database cannot take results: no workers then; nor
        // with `--workers 0` (an API node only: jobs wait in the queue).
        let workers =
            (!self.state.store.is_read_only() && self.worker.concurrency > 0).then(|| {
                tokio::spawn(worker::run_workers(
                    self.state.store.clone(),
                    self.pool.clone(),
                    self.worker.clone(),
                    self.state.wake.clone(),
                    self.state.metrics.clone(),
                    stop_rx.clone(),
                    self.grace,
                ))
            });
        // Webhooks: a task of their own with their own client, so a slow
        // receiver never holds up an analysis.
        let deliveries = self.deliveries.clone().map(|config| {
            tokio::spawn(worker::run_deliveries(
                self.state.store.clone(),
                config,
                stop_rx.clone(),
            ))
        });
        let store = self.state.store.clone();
        let app = http::router(self.state);
        let serve = connections::serve(
            self.listener,
            app,
            self.connections,
            stop_rx.clone(),
            self.grace,
        );
        tokio::spawn(async move {
            shutdown.await;
            tracing::info!(
                "shutting down: no new jobs are claimed; running ones finish or go back to the queue"
            );
            let _ = stop_tx.send(true);
        });
        serve.await;
        if let Some(workers) = workers {
            let _ = workers.await;
        }
        if let Some(deliveries) = deliveries
            && let Ok(Err(e)) = deliveries.await
        {
            tracing::warn!(error = %e, "webhook deliveries did not run");
        }
        store.close().await;
        Ok(())
    }
}

/// Takes the instance lock of the SQLite file `db_path` (`<db>.lock`),
/// which one gyrocast process at a time may hold.
pub fn take_lock(db_path: &str) -> Result<File, ServerError> {
    let path = format!("{db_path}.lock");
    let file = File::options()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|source| ServerError::Lock {
            path: path.clone(),
            source,
        })?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => Err(ServerError::Locked {
            path: db_path.to_string(),
        }),
        Err(std::fs::TryLockError::Error(source)) => Err(ServerError::Lock { path, source }),
    }
}

/// Resolves on SIGINT or SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {}
        _ = term => {}
    }
}
