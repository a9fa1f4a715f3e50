//! Fresh reads, shared: concurrent requests for the same small value (a
//! gyro's generation, an API key) share one database query, and every
//! request still sees all that was committed before it arrived.
//!
//! A request joins a query only while that query has not yet started;
//! otherwise it waits for the running query to end and starts the next
//! one, which the requests arriving meanwhile join. A query that starts
//! after a request arrived sees every commit made before that (PostgreSQL
//! and SQLite read committed data as of the statement's start), so
//! sharing never serves an answer older than the request. Under a burst of
//! N requests for one value the database answers about two queries
//! instead of N; a lone request runs its query at once, as before.
//!
//! A shared query that fails, or whose requester gave up before it ran,
//! leaves its joiners to run the query themselves, so each gets its own
//! typed error.

use std::collections::HashMap;
use std::future::Future;
use std::hash::Hash;
use std::sync::{Arc, Mutex};

use tokio::sync::watch;

use super::StoreError;

/// Shared fresh reads of values keyed by `K`.
pub(super) struct FreshReads<K, V> {
    slots: Mutex<HashMap<K, Slot<V>>>,
}

struct Slot<V> {
    running: Option<Arc<Flight<V>>>,
    pending: Option<Arc<Flight<V>>>,
}

/// One query's outcome: `None` until it ends, then `Some(Some(v))`, or
/// `Some(None)` when it failed or was abandoned.
struct Flight<V> {
    outcome: watch::Sender<Option<Option<V>>>,
}

impl<V: Clone> Flight<V> {
    fn new() -> Arc<Self> {
        Arc::new(Flight {
            outcome: watch::channel(None).0,
        })
    }

    /// Waits for the outcome; `None` if the query did not give a value.
    async fn wait(&self) -> Option<V> {
        let mut rx = self.outcome.subscribe();
        let seen = rx.wait_for(|o| o.is_some()).await.ok()?;
        seen.clone().flatten()
    }

    fn finish(&self, value: Option<V>) {
        self.outcome.send_if_modified(|o| {
            if o.is_none() {
                *o = Some(value);
                true
            } else {
                false
            }
        });
    }
}

impl<K, V> Default for FreshReads<K, V> {
    fn default() -> Self {
        FreshReads {
            slots: Mutex::default(),
        }
    }
}

impl<K: Eq + Hash + Clone, V: Clone> FreshReads<K, V> {
    /// The value of `key` as the database holds it now: from a query that
    /// starts after this call, shared with concurrent callers.
    pub(super) async fn read<F, Fut>(&self, key: &K, query: F) -> Result<V, StoreError>
    where
        F: Fn() -> Fut,
        Fut: Future<Output = Result<V, StoreError>>,
    {
        let (flight, after) = {
            let mut slots = self.lock();
            let slot = slots.entry(key.clone()).or_insert(Slot {
                running: None,
                pending: None,
            });
            match &slot.pending {
                Some(pending) => (pending.clone(), None),
                None => {
                    let f = Flight::new();
                    slot.pending = Some(f.clone());
                    (f, Some(slot.running.clone()))
                }
            }
        };
        let Some(running) = after else {
            // Joined a query that has not started: its answer is fresh.
            return match flight.wait().await {
                Some(v) => Ok(v),
                None => query().await,
            };
        };
        // This call leads `flight`. Should it be dropped before finishing,
        // the guard frees the slot and sends the joiners off on their own.
        let guard = Lead {
            reads: self,
            key,
            flight: flight.clone(),
        };
        if let Some(running) = running {
            running.wait().await;
        }
        {
            let mut slots = self.lock();
            if let Some(slot) = slots.get_mut(key) {
                if slot
                    .pending
                    .as_ref()
                    .is_some_and(|p| Arc::ptr_eq(p, &flight))
                {
                    slot.pending = None;
                }
                slot.running = Some(flight.clone());
            }
        }
        let result = query().await;
        flight.finish(result.as_ref().ok().cloned());
        drop(guard);
        result
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<K, Slot<V>>> {
        self.slots.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// The leader's hold on its flight: on drop the flight ends (as failed if
/// it gave no value) and leaves the slot.
struct Lead<'a, K: Eq + Hash + Clone, V: Clone> {
    reads: &'a FreshReads<K, V>,
    key: &'a K,
    flight: Arc<Flight<V>>,
}

impl<K: Eq + Hash + Clone, V: Clone> Drop for Lead<'_, K, V> {
    fn drop(&mut self) {
        self.flight.finish(None);
        let mut slots = self.reads.lock();
        if let Some(slot) = slots.get_mut(self.key) {
            let ours = |f: &Option<Arc<Flight<V>>>| {
                f.as_ref().is_some_and(|f| Arc::ptr_eq(f, &self.flight))
            };
            if ours(&slot.running) {
                slot.running = None;
            }
            if ours(&slot.pending) {
                slot.pending = None;
            }
            if slot.running.is_none() && slot.pending.is_none() {
                slots.remove(self.key);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
    use std::time::Duration;

    use super::*;

    /// A "database" whose value moves on every write; each query takes a
    /// while and answers the value as of its start.
    #[derive(Default)]
    struct Db {
        value: AtomicU64,
        queries: AtomicUsize,
    }

    impl Db {
        async fn query(&self) -> Result<u64, StoreError> {
            self.queries.fetch_add(1, Ordering::SeqCst);
            let v = self.value.load(Ordering::SeqCst);
            tokio::time::sleep(Duration::from_millis(50)).await;
            Ok(v)
        }
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_burst_shares_queries_and_no_answer_predates_its_request() {
        let db = Arc::new(Db::default());
        let reads: Arc<FreshReads<&'static str, u64>> = Arc::default();
        let mut tasks = Vec::new();
        for i in 0..200u64 {
            let (db, reads) = (db.clone(), reads.clone());
            tasks.push(tokio::spawn(async move {
                if i % 50 == 0 {
                    db.value.fetch_add(1, Ordering::SeqCst);
                }
                let at_arrival = db.value.load(Ordering::SeqCst);
                let got = reads.read(&"g", || db.query()).await.unwrap();
                assert!(got >= at_arrival, "{got} older than {at_arrival}");
            }));
        }
        for t in tasks {
            t.await.unwrap();
        }
        let queries = db.queries.load(Ordering::SeqCst);
        assert!(queries < 50, "{queries} queries for 200 reads");
        assert!(reads.lock().is_empty(), "slots are freed");
    }

    #[tokio::test]
    async fn a_lone_read_queries_at_once_and_a_failure_is_each_callers_own() {
        let reads: FreshReads<u8, u64> = FreshReads::default();
        assert_eq!(reads.read(&1, || async { Ok(7) }).await.unwrap(), 7);
        let err = reads
            .read(&1, || async { Err(StoreError::Corrupt("x".into())) })
            .await;
        assert!(matches!(err, Err(StoreError::Corrupt(_))));
        assert!(reads.lock().is_empty());
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn an_abandoned_leader_leaves_its_joiners_to_read_themselves() {
        let reads: Arc<FreshReads<u8, u64>> = Arc::default();
        // A slow read runs; a second caller leads the next and is dropped
        // while it waits; a third joined it and must still get an answer.
        let slow = {
            let reads = reads.clone();
            tokio::spawn(async move {
                reads
                    .read(&1, || async {
                        tokio::time::sleep(Duration::from_millis(100)).await;
                        Ok(1)
                    })
                    .await
            })
        };
        tokio::time::sleep(Duration::from_millis(10)).await;
        let leader = {
            let reads = reads.clone();
            tokio::spawn(async move { reads.read(&1, || async { Ok(2) }).await })
        };
        tokio::time::sleep(Duration::from_millis(10)).await;
        let joiner = {
            let reads = reads.clone();
            tokio::spawn(async move { reads.read(&1, || async { Ok(3) }).await })
        };
        tokio::time::sleep(Duration::from_millis(10)).await;
        leader.abort();
        assert_eq!(joiner.await.unwrap().unwrap(), 3);
        assert_eq!(slow.await.unwrap().unwrap(), 1);
        assert!(reads.lock().is_empty());
    }
}
