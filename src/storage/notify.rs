//! Wake-ups between nodes on PostgreSQL: a transaction that queues jobs
//! sends `NOTIFY gyrocast_jobs` (delivered when it commits), and each
//! worker process holds one `LISTEN` connection, so idle workers start
//! at once instead of polling the queue hard.

use sqlx::postgres::PgListener;
use sqlx::{Any, Transaction};

use super::StoreError;

/// The channel of job wake-ups.
const CHANNEL: &str = "gyrocast_jobs";

/// Queues the wake-up; PostgreSQL sends it when `tx` commits, and folds
/// repeats within one transaction into one.
pub(super) async fn announce_jobs(tx: &mut Transaction<'_, Any>) -> Result<(), StoreError> {
    sqlx::query("SELECT pg_notify($1, '')")
        .bind(CHANNEL)
        .execute(&mut **tx)
        .await?;
    Ok(())
}

/// A listening connection for job wake-ups.
pub struct JobWakeups {
    listener: PgListener,
}

impl std::fmt::Debug for JobWakeups {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("JobWakeups").finish_non_exhaustive()
    }
}

impl JobWakeups {
    pub(super) async fn listen(url: &str) -> Result<Self, StoreError> {
        let mut listener = PgListener::connect(url).await?;
        listener.listen(CHANNEL).await?;
        Ok(JobWakeups { listener })
    }

    /// Waits for the next wake-up. A lost connection is re-established
    /// (and `LISTEN` sent again) by the listener; wake-ups sent meanwhile
    /// are lost, which the workers' idle poll covers.
    pub async fn next(&mut self) -> Result<(), StoreError> {
        self.listener.recv().await?;
        Ok(())
    }
}
