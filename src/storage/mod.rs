//! Durable state in one SQLite file: gyros, runs with their raw samples,
//! the job queue, per-frame coefficients, cached forecasts and the digests
//! of API keys, webhook deliveries and the webhook secret.
//!
//! [`Store`] is the only way the service touches the database. Every write
//! that must be atomic (an upload and its job; a result and its job's
//! success) is one transaction here, so callers cannot get it half right.
//! Queries are runtime-checked and every value is bound, never interpolated.

mod deliveries;
mod forecasts;
mod frames;
mod generations;
mod jobs;
mod keys;
mod records;
mod runs;
mod samples;

use std::str::FromStr;
use std::sync::Arc;
use std::time::Duration;

use sqlx::sqlite::{
    SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions, SqliteSynchronous,
};
use thiserror::Error;

pub use crate::job::JobStatus;
pub use deliveries::{
    AttemptOutcome, BusyDeliveries, CallbackRecord, DeliveryAttempt, DueDelivery,
};
pub use forecasts::{FleetRow, StoredForecast};
pub use frames::{FramePoint, FrameRow};
pub use jobs::{ClaimedJob, JobFilter, QueueFull};
pub use keys::{KeyRecord, StoredKey};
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
}

impl StoreError {
    /// True when the database's disk (or its size cap) is full.
    pub fn is_disk_full(&self) -> bool {
        match self {
            StoreError::Database(sqlx::Error::Database(db)) => {
                // SQLITE_FULL, as a code; older drivers say it only in text.
                db.code().as_deref() == Some("13")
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
                msg.contains("full")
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
    pool: SqlitePool,
    /// Plain reads (every GET, key checks, the workers' sample reads). WAL
    /// readers never wait for the writer, so a burst of uploads or results
    /// cannot queue a GET behind the write lock.
    reads: SqlitePool,
    read_only: bool,
    /// Bumped after every commit that changes runs or frames. Only the
    /// process holding the instance lock writes those, so a cache keyed on
    /// them (the HTTP layer's) is never stale.
    generations: Arc<generations::Generations>,
}

/// True when a SQLite URL asks for read-only access (`?mode=ro`).
pub fn is_read_only_url(url: &str) -> bool {
    url.split_once('?')
        .is_some_and(|(_, query)| query.split('&').any(|kv| kv == "mode=ro"))
}

/// True for SQLite's in-memory databases (`sqlite::memory:`,
/// `mode=memory`).
fn is_in_memory_url(url: &str) -> bool {
    url.contains(":memory:") || url.contains("mode=memory")
}

/// Microseconds since the Unix epoch, the time unit of every column.
pub fn now_us() -> i64 {
    let d = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    i64::try_from(d.as_micros()).unwrap_or(i64::MAX)
}

impl Store {
    /// Opens (creating if needed) the database at `url`, e.g.
    /// `sqlite://gyrocast.db`, in WAL mode with full fsync and a busy
    /// timeout, and applies `migrations/`.
    pub async fn open(url: &str) -> Result<Self, StoreError> {
        Self::open_capped(url, None).await
    }

    /// [`Store::open`], with the database capped at about `max_bytes`:
    /// past it SQLite answers "database or disk is full" exactly as on a
    /// full disk, and the write's transaction rolls back.
    pub async fn open_capped(url: &str, max_bytes: Option<u64>) -> Result<Self, StoreError> {
        if is_read_only_url(url) {
            return Self::open_read_only(url).await;
        }
        let mut options = SqliteConnectOptions::from_str(url)?
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Wal)
            .synchronous(SqliteSynchronous::Full)
            .busy_timeout(Duration::from_secs(10))
            .foreign_keys(true);
        if let Some(bytes) = max_bytes {
            // max_page_count is per connection, so every pooled one gets it.
            let pages = (bytes / 4096).max(1);
            options = options
                .pragma("page_size", "4096")
                .pragma("max_page_count", pages.to_string());
        }
        let read_options = options.clone().pragma("query_only", "ON");
        let pool = SqlitePoolOptions::new()
            .max_connections(8)
            .connect_with(options)
            .await?;
        sqlx::migrate!("./migrations").run(&pool).await?;
        // The read options are a clone, so an in-memory database is the
        // same one (its name is drawn per parse). It has a shared cache
        // and no WAL, where readers can fail with SQLITE_LOCKED against the
        // writer (busy_timeout does not retry that): one pool serves both.
        let reads = if is_in_memory_url(url) {
            pool.clone()
        } else {
            // The file exists and is migrated now; query_only makes a write
            // sent here by mistake an error instead of a second writer.
            SqlitePoolOptions::new()
                .max_connections(8)
                .connect_with(read_options)
                .await?
        };
        Ok(Store {
            pool,
            reads,
            read_only: false,
            generations: Arc::default(),
        })
    }

    /// A database opened with `?mode=ro` (a backup being browsed, a
    /// read-only mount): every read works, every write fails with
    /// SQLite's read-only error. Its schema must be current, since
    /// migrating would write.
    async fn open_read_only(url: &str) -> Result<Self, StoreError> {
        let options = SqliteConnectOptions::from_str(url)?
            .read_only(true)
            .busy_timeout(Duration::from_secs(10));
        let pool = SqlitePoolOptions::new()
            .max_connections(8)
            .connect_with(options)
            .await?;
        let migrator = sqlx::migrate!("./migrations");
        let latest = migrator.iter().map(|m| m.version).max().unwrap_or(0);
        let applied: Option<i64> =
            sqlx::query_scalar("SELECT MAX(version) FROM _sqlx_migrations WHERE success")
                .fetch_one(&pool)
                .await
                .unwrap_or(None);
        if applied != Some(latest) {
            return Err(StoreError::Corrupt(format!(
                "the read-only database has schema version {applied:?}, this gyrocast needs \
                 {latest}: open it read-write once to migrate it"
            )));
        }
        Ok(Store {
            reads: pool.clone(),
            pool,
            read_only: true,
            generations: Arc::default(),
        })
    }

    /// The data generation: it changes whenever any runs or frames change.
    pub fn generation(&self) -> u64 {
        self.generations.global()
    }

    /// The generation of one serial's runs and frames.
    pub fn serial_generation(&self, serial: &str) -> u64 {
        self.generations.of(serial)
    }

    fn bump_generation(&self, serial: &str) {
        self.generations.bump(serial);
    }

    /// True for a database opened with `?mode=ro`.
    pub fn is_read_only(&self) -> bool {
        self.read_only
    }

    pub fn pool(&self) -> &SqlitePool {
        &self.pool
    }

    /// A cheap query that proves the database answers.
    pub async fn ping(&self) -> Result<(), StoreError> {
        sqlx::query("SELECT 1").execute(&self.pool).await?;
        Ok(())
    }

    /// Consistent online copy of the whole database (`VACUUM INTO`).
    pub async fn backup_to(&self, path: &str) -> Result<(), StoreError> {
        sqlx::query("VACUUM INTO ?")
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
