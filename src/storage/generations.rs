//! Data generations: counters that change whenever the runs, frames or
//! cached forecasts a GET could show change, so the HTTP layer can keep
//! answers until then.
//! One counter covers the whole store; each serial also remembers the
//! counter's value at its own last change, so an upload for one gyro does
//! not throw away the cached answers about every other gyro.
//!
//! On SQLite one process writes, and its counters live in memory
//! ([`Generations`], bumped after each commit). On PostgreSQL every node
//! writes, so the counters are rows of the `generations` table, bumped in
//! the transaction of the change ([`bump_shared`]) and read per request
//! ([`shared_of`]): a node's cached answer about a gyro goes stale on the
//! first request after another node changed that gyro.

use std::collections::HashMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use sqlx::{Any, AnyPool, Transaction};

use super::{Backend, StoreError};

/// A value read with the generation of its serial's data, taken in the
/// same statement on PostgreSQL (one snapshot) and just before the
/// statement on SQLite (only this process writes, and it bumps after
/// commit): the value shows every change up to that generation. A cache
/// may then file the value under it without a separate generation read.
#[derive(Debug, Clone, PartialEq)]
pub struct AtGeneration<T> {
    pub generation: u64,
    pub value: T,
}

/// The SQL expression of the shared generation of the serial bound as
/// `param`, for a statement that reads it with its data: NULL on SQLite,
/// whose generations are counted in memory ([`Generations`]).
pub(super) fn shared_sql(backend: Backend, param: &str) -> String {
    match backend {
        Backend::Sqlite => "CAST(NULL AS BIGINT)".into(),
        Backend::Postgres => {
            format!("COALESCE((SELECT gen FROM generations WHERE serial = {param}), 0)")
        }
    }
}

/// The shared generation of `serial` (`""`: the whole store's).
pub(super) async fn shared_of(reads: &AnyPool, serial: &str) -> Result<u64, StoreError> {
    let current: Option<i64> = sqlx::query_scalar("SELECT gen FROM generations WHERE serial = $1")
        .bind(serial)
        .fetch_optional(reads)
        .await?;
    Ok(current.map_or(0, |g| g.unsigned_abs()))
}

/// The serials whose shared generation is above `since`.
pub(super) async fn shared_changed_since(
    reads: &AnyPool,
    since: u64,
) -> Result<Vec<String>, StoreError> {
    let since = i64::try_from(since).unwrap_or(i64::MAX);
    Ok(
        sqlx::query_scalar("SELECT serial FROM generations WHERE gen > $1 AND serial <> ''")
            .bind(since)
            .fetch_all(reads)
            .await?,
    )
}

/// Moves the store's counter and gives `serial` its new value, inside the
/// transaction of the change. The store's row is locked until commit, so
/// concurrent changes take distinct values; a reader sees them only with
/// the change itself.
pub(super) async fn bump_shared(
    tx: &mut Transaction<'_, Any>,
    serial: &str,
) -> Result<(), StoreError> {
    let bumped: i64 =
        sqlx::query_scalar("UPDATE generations SET gen = gen + 1 WHERE serial = '' RETURNING gen")
            .fetch_one(&mut **tx)
            .await?;
    sqlx::query(
        "INSERT INTO generations (serial, gen) VALUES ($1, $2) \
         ON CONFLICT (serial) DO UPDATE SET gen = excluded.gen",
    )
    .bind(serial)
    .bind(bumped)
    .execute(&mut **tx)
    .await?;
    Ok(())
}

#[derive(Debug, Default)]
pub(super) struct Generations {
    global: AtomicU64,
    serials: Mutex<HashMap<String, u64>>,
}

impl Generations {
    pub(super) fn global(&self) -> u64 {
        self.global.load(Ordering::Acquire)
    }

    /// The generation of one serial's data (0 until it first changes).
    pub(super) fn of(&self, serial: &str) -> u64 {
        self.lock().get(serial).copied().unwrap_or(0)
    }

    /// The serials changed after the global counter was `since`.
    pub(super) fn changed_since(&self, since: u64) -> Vec<String> {
        self.lock()
            .iter()
            .filter(|(_, g)| **g > since)
            .map(|(s, _)| s.clone())
            .collect()
    }

    /// Marks a committed change to `serial`'s data. Call it after
    /// the commit: a reader that saw the old generation then keeps an
    /// answer that is merely stale, never one filed under the new one.
    pub(super) fn bump(&self, serial: &str) {
        let mut serials = self.lock();
        let g = self.global.fetch_add(1, Ordering::AcqRel) + 1;
        serials.insert(serial.to_string(), g);
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<String, u64>> {
        // A panic elsewhere cannot leave the map half-written.
        self.serials.lock().unwrap_or_else(|p| p.into_inner())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_change_moves_its_serial_and_the_whole_store_but_no_other_serial() {
        let g = Generations::default();
        let (a0, b0, all0) = (g.of("A"), g.of("B"), g.global());
        g.bump("A");
        assert_ne!(g.of("A"), a0);
        assert_eq!(g.of("B"), b0);
        assert_ne!(g.global(), all0);
        let a1 = g.of("A");
        g.bump("B");
        assert_eq!(g.of("A"), a1);
        g.bump("A");
        assert_ne!(g.of("A"), a1, "every change moves it again");
        let since = g.global();
        assert!(g.changed_since(since).is_empty());
        g.bump("B");
        assert_eq!(g.changed_since(since), ["B"]);
        assert_eq!(g.changed_since(0).len(), 2);
    }
}
