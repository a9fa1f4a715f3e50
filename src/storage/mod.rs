//! Durable state in one SQLite file: gyros, runs with their raw samples,
//! the job queue, per-frame coefficients, cached forecasts and the digests
//! of API keys.
//!
//! [`Store`] is the only way the service touches the database. Every write
//! that must be atomic (an upload and its job; a result and its job's
//! success) is one transaction here, so callers cannot get it half right.
//! Queries are runtime-checked and every value is bound, never interpolated.

mod forecasts;
mod frames;
mod jobs;
mod keys;
mod records;
mod runs;
mod samples;

use std::str::FromStr;
use std::time::Duration;

use sqlx::sqlite::{
    SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions, SqliteSynchronous,
};
use thiserror::Error;

pub use forecasts::{FleetRow, StoredForecast};
pub use frames::{FramePoint, FrameRow};
pub use jobs::{ClaimedJob, JobFilter, JobParams};
pub use keys::{KeyRecord, StoredKey};
pub use records::{BatchRecord, GyroRecord, JobRecord, JobStatus, RunRecord};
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
    pool: SqlitePool,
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
        let pool = SqlitePoolOptions::new()
            .max_connections(8)
            .connect_with(options)
            .await?;
        sqlx::migrate!("./migrations").run(&pool).await?;
        Ok(Store { pool })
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
        self.pool.close().await;
    }
}
