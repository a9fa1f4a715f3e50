//! A small cache of rendered GET answers (histories, forecasts, charts),
//! keyed by the request's path and query and tagged with a data generation
//! of the store: a gyro's histories and forecasts go stale when that gyro
//! gets a new run, result or deletion, a run's charts on any change.
//! Dashboards and LIMS polls ask the same questions again and again;
//! this answers them without SQLite or a model fit.
//!
//! Concurrent misses of one key wait for a single computation instead of
//! each doing it (a dashboard opened by a whole lab at once).

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use bytes::Bytes;
use tokio::sync::OnceCell;

use super::problem::ApiError;

/// Entries kept before the cache is emptied and starts over.
const MAX_ENTRIES: usize = 4096;

#[derive(Debug, Default)]
pub struct ResponseCache {
    entries: Mutex<HashMap<String, Slot>>,
}

#[derive(Debug, Clone)]
struct Slot {
    generation: u64,
    body: Arc<OnceCell<Bytes>>,
}

impl ResponseCache {
    /// The slot for `key` at `generation`, made empty if missing or stale.
    fn slot(&self, key: String, generation: u64) -> Arc<OnceCell<Bytes>> {
        let mut entries = match self.entries.lock() {
            Ok(e) => e,
            Err(poisoned) => poisoned.into_inner(),
        };
        if let Some(s) = entries.get(&key)
            && s.generation == generation
        {
            return s.body.clone();
        }
        if entries.len() >= MAX_ENTRIES {
            entries.clear();
        }
        let body = Arc::new(OnceCell::new());
        entries.insert(
            key,
            Slot {
                generation,
                body: body.clone(),
            },
        );
        body
    }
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
    let mut resp = body.into_response();
    resp.headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    Ok(resp)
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
}
