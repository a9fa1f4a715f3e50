//! A small cache of rendered GET answers (histories, forecasts, charts),
//! keyed by the request's path and query and tagged with a data generation
//! of the store: a gyro's histories and forecasts go stale when that gyro
//! gets a new run, result or deletion, a run's charts on any change.
//! Dashboards and LIMS polls ask the same questions again and again;
//! this answers them without SQLite or a model fit.
//!
//! Concurrent misses of one key wait for a single computation instead of
//! each doing it (a dashboard opened by a whole lab at once). An answer
//! never held before need not wait for a generation read: its data reads
//! say which generation they show ([`cached_fresh`]).

use std::collections::HashMap;
use std::sync::{Arc, Mutex, MutexGuard};

use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use bytes::Bytes;
use tokio::sync::{OnceCell, watch};

use super::problem::ApiError;

/// Entries kept before the cache is emptied and starts over.
const MAX_ENTRIES: usize = 4096;

#[derive(Debug, Default)]
pub struct ResponseCache {
    entries: Mutex<HashMap<String, Entry>>,
}

#[derive(Debug, Clone)]
enum Entry {
    /// The answer at one generation, or its computation under way.
    At {
        generation: u64,
        body: Arc<OnceCell<Bytes>>,
    },
    /// The first computation of a key, which reads its generation with
    /// its data: `None` while it runs, then `Some(None)` when it failed or
    /// could not say its generation.
    First(Flight),
}

/// A rendered answer and the generation of the data it shows (`None`: its
/// reads saw different ones, so it must not be kept).
pub struct Fresh {
    pub generation: Option<u64>,
    pub body: Bytes,
}

impl ResponseCache {
    fn lock(&self) -> MutexGuard<'_, HashMap<String, Entry>> {
        // A panic elsewhere cannot leave the map half-written.
        self.entries.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The slot for `key` at `generation`, made empty if missing or stale.
    fn slot(&self, key: String, generation: u64) -> Arc<OnceCell<Bytes>> {
        let mut entries = self.lock();
        if let Some(Entry::At {
            generation: g,
            body,
        }) = entries.get(&key)
            && *g == generation
        {
            return body.clone();
        }
        if entries.len() >= MAX_ENTRIES {
            entries.clear();
        }
        let body = Arc::new(OnceCell::new());
        entries.insert(
            key,
            Entry::At {
                generation,
                body: body.clone(),
            },
        );
        body
    }
}

fn respond(body: Bytes, content_type: &'static str) -> Response {
    let mut resp = body.into_response();
    resp.headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    resp
}

/// Answers from the cache when it can, else runs `make` once for all
/// concurrent askers and keeps its answer. Errors are not kept.
///
/// `generation` must be read before `make` reads any data, so that a write
/// racing the computation leaves the entry stale rather than wrong.
pub async fn cached<F, Fut>(
    cache: &ResponseCache,
    key: String,
    generation: u64,
    content_type: &'static str,
    make: F,
) -> Result<Response, ApiError>
where
    F: FnOnce() -> Fut,
    Fut: std::future::Future<Output = Result<Bytes, ApiError>>,
{
    let slot = cache.slot(key, generation);
    let body = slot.get_or_try_init(make).await?.clone();
    Ok(respond(body, content_type))
}

/// [`cached`] for answers whose `make` reads their generation with their
/// data ([`Fresh`]), so that the first request for a key waits for one
/// read rather than two: the generation, then the data.
///
/// The first asker of a key computes it at once; its reads start after it
/// arrived, so the answer is fresh. Askers arriving while it runs read
/// the generation (`generation`, a read that starts after they arrived)
/// meanwhile, and take its answer only if that answer shows the same
/// generation. Every later asker reads the generation first, as with
/// [`cached`].
pub async fn cached_fresh<G, F, Fut>(
    cache: &ResponseCache,
    key: String,
    content_type: &'static str,
    generation: G,
    make: F,
) -> Result<Response, ApiError>
where
    G: std::future::Future<Output = Result<u64, ApiError>>,
    F: FnOnce() -> Fut,
    Fut: std::future::Future<Output = Result<Fresh, ApiError>>,
{
    let role = {
        let mut entries = cache.lock();
        match entries.get(&key) {
            Some(Entry::At { .. }) => Role::Later,
            Some(Entry::First(flight)) => Role::During(flight.subscribe()),
            None => {
                if entries.len() >= MAX_ENTRIES {
                    entries.clear();
                }
                let flight = Arc::new(watch::channel(None).0);
                entries.insert(key.clone(), Entry::First(flight.clone()));
                Role::First(flight)
            }
        }
    };
    let generation = match role {
        Role::First(flight) => {
            let lead = FirstLead {
                cache,
                key: &key,
                flight,
            };
            let fresh = make().await?;
            lead.finish(fresh.generation, &fresh.body);
            return Ok(respond(fresh.body, content_type));
        }
        Role::During(mut first) => {
            let outcome = async {
                // The watch's borrow is not Send: cloned out at once.
                let seen = first.wait_for(|o| o.is_some()).await.ok()?;
                seen.clone().flatten()
            };
            let (generation, outcome) = tokio::join!(generation, outcome);
            let generation = generation?;
            if let Some((g, body)) = outcome
                && g == generation
            {
                return Ok(respond(body, content_type));
            }
            generation
        }
        Role::Later => generation.await?,
    };
    cached(cache, key, generation, content_type, || async move {
        Ok(make().await?.body)
    })
    .await
}

/// Where an asker of [`cached_fresh`] stands to the first computation of
/// its key.
enum Role {
    /// It makes that computation.
    First(Flight),
    /// It arrived while that ran.
    During(watch::Receiver<Option<Option<(u64, Bytes)>>>),
    /// It arrived after.
    Later,
}

type Flight = Arc<watch::Sender<Option<Option<(u64, Bytes)>>>>;

/// The first computation of a key: files its answer under its generation
/// when it ends, and sends waiting askers off on their own should it fail
/// or be dropped first.
struct FirstLead<'a> {
    cache: &'a ResponseCache,
    key: &'a str,
    flight: Flight,
}

impl FirstLead<'_> {
    fn finish(self, generation: Option<u64>, body: &Bytes) {
        let outcome = generation.map(|g| (g, body.clone()));
        self.settle(outcome);
    }

    fn settle(&self, outcome: Option<(u64, Bytes)>) {
        {
            let mut entries = self.cache.lock();
            let ours = matches!(entries.get(self.key), Some(Entry::First(f)) if Arc::ptr_eq(f, &self.flight));
            if ours {
                match &outcome {
                    Some((generation, body)) => {
                        entries.insert(
                            self.key.to_string(),
                            Entry::At {
                                generation: *generation,
                                body: Arc::new(OnceCell::new_with(Some(body.clone()))),
                            },
                        );
                    }
                    None => {
                        entries.remove(self.key);
                    }
                }
            }
        }
        self.flight.send_if_modified(|o| {
            if o.is_none() {
                *o = Some(outcome);
                true
            } else {
                false
            }
        });
    }
}

impl Drop for FirstLead<'_> {
    fn drop(&mut self) {
        // After `finish` the flight has its outcome and this does nothing.
        if self.flight.borrow().is_none() {
            self.settle(None);
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::{AtomicUsize, Ordering};

    use super::*;

    async fn ask(cache: Arc<ResponseCache>, runs: Arc<AtomicUsize>, generation: u64) -> Bytes {
        let resp = cached(
            &cache,
            "k".into(),
            generation,
            "text/plain",
            || async move {
                runs.fetch_add(1, Ordering::SeqCst);
                tokio::time::sleep(std::time::Duration::from_millis(20)).await;
                Ok(Bytes::from(format!("g{generation}")))
            },
        )
        .await
        .unwrap();
        axum::body::to_bytes(resp.into_body(), 100).await.unwrap()
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn concurrent_misses_compute_once_and_a_new_generation_recomputes() {
        let cache = Arc::new(ResponseCache::default());
        let runs = Arc::new(AtomicUsize::new(0));
        let tasks: Vec<_> = (0..8)
            .map(|_| tokio::spawn(ask(cache.clone(), runs.clone(), 1)))
            .collect();
        for t in tasks {
            assert_eq!(&t.await.unwrap()[..], b"g1");
        }
        assert_eq!(runs.load(Ordering::SeqCst), 1);
        assert_eq!(&ask(cache.clone(), runs.clone(), 1).await[..], b"g1");
        assert_eq!(runs.load(Ordering::SeqCst), 1);
        assert_eq!(&ask(cache.clone(), runs.clone(), 2).await[..], b"g2");
        assert_eq!(runs.load(Ordering::SeqCst), 2);
    }

    #[tokio::test]
    async fn errors_are_not_kept() {
        let cache = ResponseCache::default();
        let fail = cached(&cache, "k".into(), 1, "text/plain", || async {
            Err(ApiError::NotFound("x".into()))
        })
        .await;
        assert!(fail.is_err());
        let ok = cached(&cache, "k".into(), 1, "text/plain", || async {
            Ok(Bytes::from_static(b"ok"))
        })
        .await;
        assert!(ok.is_ok());
    }

    /// A store's generation and a gate that holds the computations made
    /// for `cached_fresh` until the test opens it.
    struct Db {
        generation: std::sync::atomic::AtomicU64,
        gate: tokio::sync::Semaphore,
        runs: AtomicUsize,
    }

    impl Default for Db {
        fn default() -> Self {
            Db {
                generation: Default::default(),
                gate: tokio::sync::Semaphore::new(0),
                runs: Default::default(),
            }
        }
    }

    async fn ask_fresh(
        cache: Arc<ResponseCache>,
        db: Arc<Db>,
        known: bool,
    ) -> Result<Bytes, ApiError> {
        let read = db.clone();
        let generation = async move { Ok(read.generation.load(Ordering::SeqCst)) };
        let resp = cached_fresh(
            &cache,
            "k".into(),
            "text/plain",
            generation,
            || async move {
                // The data and its generation, read in one go when the
                // computation starts.
                let g = db.generation.load(Ordering::SeqCst);
                db.runs.fetch_add(1, Ordering::SeqCst);
                let _pass = db.gate.acquire().await.unwrap();
                if g == 99 {
                    return Err(ApiError::NotFound("x".into()));
                }
                Ok(Fresh {
                    generation: known.then_some(g),
                    body: Bytes::from(format!("g{g}")),
                })
            },
        )
        .await?;
        Ok(axum::body::to_bytes(resp.into_body(), 100).await.unwrap())
    }

    /// The first asker of "k", once its computation has begun.
    async fn start_first(
        cache: &Arc<ResponseCache>,
        db: &Arc<Db>,
    ) -> tokio::task::JoinHandle<Result<Bytes, ApiError>> {
        let first = tokio::spawn(ask_fresh(cache.clone(), db.clone(), true));
        while db.runs.load(Ordering::SeqCst) == 0 {
            tokio::task::yield_now().await;
        }
        first
    }

    /// Waits until `n` askers wait for the first computation of "k".
    async fn waiting(cache: &ResponseCache, n: usize) {
        loop {
            if let Some(Entry::First(f)) = cache.lock().get("k")
                && f.receiver_count() >= n
            {
                return;
            }
            tokio::task::yield_now().await;
        }
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_first_answer_is_shared_with_askers_of_its_generation_and_kept() {
        let cache = Arc::new(ResponseCache::default());
        let db = Arc::new(Db::default());
        db.generation.store(1, Ordering::SeqCst);
        let first = start_first(&cache, &db).await;
        let during: Vec<_> = (0..7)
            .map(|_| tokio::spawn(ask_fresh(cache.clone(), db.clone(), true)))
            .collect();
        waiting(&cache, 7).await;
        db.gate.add_permits(100);
        assert_eq!(&first.await.unwrap().unwrap()[..], b"g1");
        for t in during {
            assert_eq!(&t.await.unwrap().unwrap()[..], b"g1");
        }
        assert_eq!(
            &ask_fresh(cache.clone(), db.clone(), true).await.unwrap()[..],
            b"g1"
        );
        assert_eq!(
            db.runs.load(Ordering::SeqCst),
            1,
            "computed once, then kept"
        );
        db.generation.store(2, Ordering::SeqCst);
        assert_eq!(
            &ask_fresh(cache.clone(), db.clone(), true).await.unwrap()[..],
            b"g2"
        );
        assert_eq!(db.runs.load(Ordering::SeqCst), 2);
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn an_asker_after_a_change_never_takes_the_first_answer_from_before_it() {
        let cache = Arc::new(ResponseCache::default());
        let db = Arc::new(Db::default());
        db.generation.store(1, Ordering::SeqCst);
        let first = start_first(&cache, &db).await;
        // A change commits while the first computation runs; an asker
        // arriving after it must see it.
        db.generation.store(2, Ordering::SeqCst);
        let after = tokio::spawn(ask_fresh(cache.clone(), db.clone(), true));
        waiting(&cache, 1).await;
        db.gate.add_permits(100);
        assert_eq!(&first.await.unwrap().unwrap()[..], b"g1");
        assert_eq!(&after.await.unwrap().unwrap()[..], b"g2");
        assert_eq!(
            &ask_fresh(cache.clone(), db.clone(), true).await.unwrap()[..],
            b"g2"
        );
        assert_eq!(db.runs.load(Ordering::SeqCst), 2);
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_first_answer_of_unknown_generation_or_a_failed_one_is_not_kept() {
        let cache = Arc::new(ResponseCache::default());
        let db = Arc::new(Db::default());
        db.gate.add_permits(100);
        db.generation.store(1, Ordering::SeqCst);
        for _ in 0..2 {
            assert_eq!(
                &ask_fresh(cache.clone(), db.clone(), false).await.unwrap()[..],
                b"g1"
            );
        }
        assert_eq!(
            db.runs.load(Ordering::SeqCst),
            2,
            "not kept without a generation"
        );

        let cache = Arc::new(ResponseCache::default());
        let db = Arc::new(Db::default());
        db.generation.store(99, Ordering::SeqCst);
        let first = start_first(&cache, &db).await;
        let during = tokio::spawn(ask_fresh(cache.clone(), db.clone(), true));
        waiting(&cache, 1).await;
        db.gate.add_permits(100);
        assert!(first.await.unwrap().is_err());
        assert!(during.await.unwrap().is_err(), "it tried on its own");
        assert_eq!(db.runs.load(Ordering::SeqCst), 2);
        db.generation.store(3, Ordering::SeqCst);
        assert_eq!(
            &ask_fresh(cache.clone(), db.clone(), true).await.unwrap()[..],
            b"g3"
        );
    }
}
