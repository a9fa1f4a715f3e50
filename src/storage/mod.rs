//! Durable state: gyros, runs with their raw samples, the job queue,
//! per-frame coefficients, cached forecasts and the digests of API keys,
//! webhook deliveries and the webhook secret. In one SQLite file by
//! default, or in a PostgreSQL database shared by many nodes
//! (`postgres://...`).
//!
//! [`Store`] is the only way the service touches the database. Every write
//! that must be atomic (an upload and its job; a result and its job's
//! success) is one transaction here, so callers cannot get it half right.
//! Queries are runtime-checked and every value is bound, never interpolated.
//! Both backends run the same statements through sqlx's `Any` driver; the
//! few places where their SQL differs are spelt out by [`Backend`], and
//! each backend has its own migrations (`migrations/sqlite`,
//! `migrations/postgres`).

mod backend;
mod copy;
mod deliveries;
mod forecast_reports;
mod forecasts;
mod frames;
mod fresh_reads;
mod generations;
mod jobs;
mod keys;
mod notify;
mod records;
mod runs;
mod samples;

use std::sync::Arc;

use sqlx::AnyPool;
use sqlx::{Any, Transaction};
use thiserror::Error;

use crate::fit::Term;

pub use backend::{Backend, database_path};
pub use copy::{CopyError, CopyReport, TableCount, copy_database, same_database};

pub use crate::job::JobStatus;
pub use deliveries::{
    AttemptOutcome, BusyDeliveries, CallbackRecord, DeliveryAttempt, DueDelivery,
};
pub use forecast_reports::PrecomputedForecast;
pub use forecasts::{FleetRow, StoredForecast};
pub use frames::{FramePoint, FrameRow};
pub use generations::AtGeneration;
pub use jobs::{ClaimedJob, JobFilter, QueueFull};
pub use keys::{KeyRecord, StoredKey};
pub use notify::JobWakeups;
pub use records::{BatchRecord, GyroRecord, JobRecord, RunRecord};
pub use runs::{NewRun, UploadOutcome};
pub use samples::{decode_samples, encode_samples};

#[derive(Debug, Error)]
pub enum StoreError {
    #[error("database: {0}")]
    Database(#[from] sqlx::Error),
    #[error("migrations: {0}")]
    Migrate(#[from] sqlx::migrate::MigrateError),
    #[error("stored data is corrupt: {0}")]
    Corrupt(String),
    #[error("the database URL {url:?}: {reason}")]
    BadUrl { url: String, reason: String },
    #[error("not supported on this database: {0}")]
    Unsupported(&'static str),
}

impl StoreError {
    /// True when the database's disk (or its size cap) is full.
    pub fn is_disk_full(&self) -> bool {
        match self {
            StoreError::Database(sqlx::Error::Database(db)) => {
                // SQLITE_FULL, as a code; older drivers say it only in text.
                // PostgreSQL: SQLSTATE 53100 disk_full.
                matches!(db.code().as_deref(), Some("13" | "53100"))
                    || db.message().to_ascii_lowercase().contains("full")
            }
            _ => false,
        }
    }

    /// True when the disk is full or the database cannot be written: the
    /// caller should answer 503/507 and keep nothing half-done.
    pub fn is_storage_unavailable(&self) -> bool {
        match self {
            StoreError::Database(sqlx::Error::Database(db)) => {
                let msg = db.message().to_ascii_lowercase();
                // PostgreSQL: SQLSTATE class 53 (insufficient resources),
                // 25006 (read-only transaction, e.g. a standby).
                let code = db.code().unwrap_or_default();
                code.starts_with("53")
                    || code == "25006"
                    || msg.contains("full")
                    || msg.contains("readonly")
                    || msg.contains("read-only")
                    || msg.contains("disk i/o")
            }
            StoreError::Database(sqlx::Error::Io(_)) => true,
            _ => false,
        }
    }
}

/// Handle on the database; cheap to clone.
#[derive(Debug, Clone)]
pub struct Store {
    /// Writes, and reads inside write transactions. A writer waiting for
    /// SQLite's write lock holds its connection, so these can all be busy
    /// during a burst of uploads.
    pool: AnyPool,
    /// Plain reads (every GET, key checks, the workers' sample reads). WAL
    /// readers never wait for the writer, so a burst of uploads or results
    /// cannot queue a GET behind the write lock.
    reads: AnyPool,
    backend: Backend,
    /// The PostgreSQL URL, for the LISTEN connection of [`Store::job_wakeups`].
    url: Option<Arc<str>>,
    read_only: bool,
    /// Bumped after every commit that changes runs or frames. Only the
    /// process holding the instance lock writes those, so a cache keyed on
    /// them (the HTTP layer's) is never stale.
    generations: Arc<generations::Generations>,
    /// Concurrent reads of one generation, key, gyro's axes or history
    /// share a query (each still sees every commit before it arrived).
    shared: Arc<SharedReads>,
    /// Held for the whole of a [`Store::begin_write`] transaction. Writers
    /// of one process queue here rather than in the database's lock, each
    /// holding a pooled connection: a burst of uploads then needs one
    /// connection, not one each (on PostgreSQL, a server process forked for
    /// every extra one), and leaves the rest of the pool to other writes.
    write_gate: Arc<tokio::sync::Mutex<()>>,
}

/// A process's turn to run a [`Store::begin_write`] transaction: keep it
/// until the transaction has committed or rolled back.
type WriteTurn = tokio::sync::OwnedMutexGuard<()>;

#[derive(Default)]
struct SharedReads {
    generations: fresh_reads::FreshReads<String, u64>,
    keys: fresh_reads::FreshReads<i64, Option<StoredKey>>,
    key_count: fresh_reads::FreshReads<(), i64>,
    axes: fresh_reads::FreshReads<String, AtGeneration<Option<Vec<String>>>>,
    histories: fresh_reads::FreshReads<(String, String, Term), AtGeneration<Vec<FramePoint>>>,
}

impl std::fmt::Debug for SharedReads {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("SharedReads")
    }
}

/// Microseconds since the Unix epoch, the time unit of every column.
pub fn now_us() -> i64 {
    let d = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    i64::try_from(d.as_micros()).unwrap_or(i64::MAX)
}

impl Store {
    /// Opens the database at `url` and applies its backend's migrations:
    /// `sqlite://gyrocast.db` (created if needed; WAL, full fsync, a busy
    /// timeout), `sqlite://file.db?mode=ro` (read-only, never migrated),
    /// `sqlite::memory:`, or `postgres://user@host/db`.
    pub async fn open(url: &str) -> Result<Self, StoreError> {
        Self::open_capped(url, None).await
    }

    /// [`Store::open`], with a SQLite database capped at about
    /// `max_bytes`: past it SQLite answers "database or disk is full"
    /// exactly as on a full disk, and the write's transaction rolls back.
    /// PostgreSQL has no such cap; `max_bytes` must be `None` there.
    pub async fn open_capped(url: &str, max_bytes: Option<u64>) -> Result<Self, StoreError> {
        let opened = backend::connect(url, max_bytes).await?;
        Ok(Store {
            pool: opened.pool,
            reads: opened.reads,
            backend: opened.backend,
            url: (opened.backend == Backend::Postgres).then(|| Arc::from(url)),
            read_only: opened.read_only,
            generations: Arc::default(),
            shared: Arc::default(),
            write_gate: Arc::default(),
        })
    }

    /// The engine behind this store.
    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// A transaction that writes after it reads (a dedupe check, a queue
    /// count) and so must not interleave with another such writer:
    /// SQLite's `BEGIN IMMEDIATE`, or PostgreSQL's transaction-scoped
    /// advisory lock. Writers of this process take their turn first
    /// ([`Store::write_gate`]).
    async fn begin_write(&self) -> Result<(WriteTurn, Transaction<'static, Any>), StoreError> {
        let turn = self.write_gate.clone().lock_owned().await;
        let tx = match self.backend {
            Backend::Sqlite => self.pool.begin_with("BEGIN IMMEDIATE").await?,
            Backend::Postgres => {
                let mut tx = self.pool.begin().await?;
                sqlx::query("SELECT pg_advisory_xact_lock($1)")
                    .bind(backend::WRITE_LOCK)
                    .execute(&mut *tx)
                    .await?;
                tx
            }
        };
        Ok((turn, tx))
    }

    /// The data generation: it changes whenever any runs or frames change.
    /// On PostgreSQL it is read from the database, so it also moves with
    /// the changes other nodes make.
    pub async fn generation(&self) -> Result<u64, StoreError> {
        match self.backend {
            Backend::Sqlite => Ok(self.generations.global()),
            Backend::Postgres => self.shared_generation("").await,
        }
    }

    /// The generation of one serial's runs and frames.
    pub async fn serial_generation(&self, serial: &str) -> Result<u64, StoreError> {
        match self.backend {
            Backend::Sqlite => Ok(self.generations.of(serial)),
            Backend::Postgres => self.shared_generation(serial).await,
        }
    }

    /// A generation in the PostgreSQL table (`""`: the store's own), read
    /// fresh with concurrent readers of the same one.
    async fn shared_generation(&self, serial: &str) -> Result<u64, StoreError> {
        (self.shared.generations)
            .read(&serial.to_string(), || {
                generations::shared_of(&self.reads, serial)
            })
            .await
    }

    /// The generation a statement read with its data
    /// ([`generations::shared_sql`], `column`), or on SQLite the one this
    /// process counted just before the statement (`before`).
    fn read_generation(&self, before: u64, column: Option<i64>) -> u64 {
        match self.backend {
            Backend::Sqlite => before,
            Backend::Postgres => column.map_or(0, i64::unsigned_abs),
        }
    }

    /// The serials whose data changed after the store's generation was
    /// `since`: each serial's generation is the store's at its last
    /// change, so these are the ones with a larger one.
    pub async fn serials_changed_since(&self, since: u64) -> Result<Vec<String>, StoreError> {
        match self.backend {
            Backend::Sqlite => Ok(self.generations.changed_since(since)),
            Backend::Postgres => generations::shared_changed_since(&self.reads, since).await,
        }
    }

    /// Marks a committed change to `serial` in this process's counters
    /// (SQLite: one process writes, so they are the truth).
    fn bump_generation(&self, serial: &str) {
        self.generations.bump(serial);
    }

    /// Marks a change to `serial` inside the transaction that makes it
    /// (PostgreSQL: the shared counters become visible with the change).
    async fn bump_generation_in(
        &self,
        tx: &mut Transaction<'_, Any>,
        serial: &str,
    ) -> Result<(), StoreError> {
        match self.backend {
            Backend::Sqlite => Ok(()),
            Backend::Postgres => generations::bump_shared(tx, serial).await,
        }
    }

    /// Tells idle workers on every node that jobs were queued: a NOTIFY
    /// that PostgreSQL delivers when `tx` commits. SQLite's workers share
    /// the process and are woken by the HTTP layer.
    async fn announce_jobs_in(&self, tx: &mut Transaction<'_, Any>) -> Result<(), StoreError> {
        match self.backend {
            Backend::Sqlite => Ok(()),
            Backend::Postgres => notify::announce_jobs(tx).await,
        }
    }

    /// A subscription to [`Store::announce_jobs_in`]'s wake-ups from every
    /// node; `None` on SQLite.
    pub async fn job_wakeups(&self) -> Result<Option<notify::JobWakeups>, StoreError> {
        match (&self.backend, &self.url) {
            (Backend::Postgres, Some(url)) => Ok(Some(notify::JobWakeups::listen(url).await?)),
            _ => Ok(None),
        }
    }

    /// How long an idle worker sleeps before it looks at the queue again.
    /// On PostgreSQL a NOTIFY wakes it at once, so this is only a safety
    /// net, and many workers on many hosts must not poll hard.
    pub fn idle_poll(&self) -> std::time::Duration {
        match self.backend {
            Backend::Sqlite => std::time::Duration::from_millis(500),
            Backend::Postgres => std::time::Duration::from_secs(5),
        }
    }

    /// True for a database opened with `?mode=ro`.
    pub fn is_read_only(&self) -> bool {
        self.read_only
    }

    pub fn pool(&self) -> &AnyPool {
        &self.pool
    }

    /// A cheap query that proves the database answers.
    pub async fn ping(&self) -> Result<(), StoreError> {
        sqlx::query("SELECT 1").execute(&self.pool).await?;
        Ok(())
    }

    /// Consistent online copy of the whole database (`VACUUM INTO`); a
    /// SQLite database only (back PostgreSQL up with `pg_dump`).
    pub async fn backup_to(&self, path: &str) -> Result<(), StoreError> {
        if self.backend != Backend::Sqlite {
            return Err(StoreError::Unsupported(
                "backup of a PostgreSQL database: use pg_dump",
            ));
        }
        sqlx::query("VACUUM INTO $1")
            .bind(path)
            .execute(&self.pool)
            .await?;
        Ok(())
    }

    pub async fn close(&self) {
        self.reads.close().await;
        self.pool.close().await;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::auth::Role;

    /// A write on the write pool is visible at once to the read pool.
    async fn reads_see_writes(store: &Store) {
        assert_eq!(store.key_count().await.unwrap(), 0);
        store.create_key(Role::Read, Some("t")).await.unwrap();
        assert_eq!(store.key_count().await.unwrap(), 1);
        assert_eq!(store.list_keys().await.unwrap().len(), 1);
    }

    #[tokio::test]
    async fn a_file_database_reads_its_own_writes() {
        let dir = tempfile::tempdir().unwrap();
        let url = format!("sqlite://{}", dir.path().join("t.db").display());
        let store = Store::open(&url).await.unwrap();
        reads_see_writes(&store).await;
        // The read pool refuses writes.
        let refused = sqlx::query("DELETE FROM api_keys")
            .execute(&store.reads)
            .await;
        assert!(refused.is_err(), "a write went through the read pool");
        store.close().await;
    }

    #[tokio::test]
    async fn an_in_memory_database_reads_its_own_writes() {
        let store = Store::open("sqlite::memory:").await.unwrap();
        reads_see_writes(&store).await;
    }
}
