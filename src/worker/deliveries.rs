//! The webhook sender: a task of its own, next to the job workers, with
//! its own HTTP client, so a slow or dead receiver never holds up an
//! analysis. It picks due deliveries from the database, POSTs each signed
//! body with a timeout, records every attempt, and schedules retries with
//! exponential backoff until a 2xx answer or the last attempt.

use std::sync::Arc;
use std::time::{Duration, Instant};

use thiserror::Error;
use tokio::sync::watch;
use tokio::task::JoinSet;

use crate::storage::{AttemptOutcome, DueDelivery, Store, now_us};
use crate::webhook::{self, Backoff};

/// How deliveries are sent.
#[derive(Debug, Clone)]
pub struct DeliveryConfig {
    /// The HMAC key of `X-Gyrocast-Signature`.
    pub secret: Arc<String>,
    pub backoff: Backoff,
    /// Longest time one POST may take.
    pub timeout: Duration,
    /// How often the database is asked for due deliveries.
    pub poll: Duration,
    /// Deliveries sent at once.
    pub concurrency: usize,
}

#[derive(Debug, Error)]
pub enum DeliveryError {
    #[error("cannot build the webhook HTTP client: {0}")]
    Client(String),
}

/// Sends deliveries until `shutdown` turns true. A delivery cut short by
/// shutdown is not recorded and goes out again after the restart (at
/// least once).
pub async fn run_deliveries(
    store: Store,
    config: DeliveryConfig,
    mut shutdown: watch::Receiver<bool>,
) -> Result<(), DeliveryError> {
    let client = reqwest::Client::builder()
        .timeout(config.timeout)
        .redirect(reqwest::redirect::Policy::none())
        .user_agent(concat!("gyrocast/", env!("CARGO_PKG_VERSION")))
        .build()
        .map_err(|e| DeliveryError::Client(e.to_string()))?;
    loop {
        if *shutdown.borrow() {
            break;
        }
        match store
            .due_deliveries(now_us(), config.concurrency.max(1) as i64)
            .await
        {
            Ok(due) if !due.is_empty() => {
                let mut set = JoinSet::new();
                for d in due {
                    set.spawn(attempt(client.clone(), store.clone(), config.clone(), d));
                }
                let all = async { while set.join_next().await.is_some() {} };
                tokio::select! {
                    _ = all => continue,
                    _ = shutdown.wait_for(|s| *s) => {
                        set.abort_all();
                        break;
                    }
                }
            }
            Ok(_) => {}
            Err(e) => tracing::warn!(error = %e, "could not read due webhook deliveries"),
        }
        tokio::select! {
            _ = tokio::time::sleep(config.poll) => {}
            _ = shutdown.changed() => {}
        }
    }
    Ok(())
}

/// One POST of one delivery, and its record.
async fn attempt(client: reqwest::Client, store: Store, config: DeliveryConfig, d: DueDelivery) {
    let at_us = now_us();
    let started = Instant::now();
    let signature = webhook::sign(config.secret.as_bytes(), d.body.as_bytes());
    let sent = client
        .post(&d.url)
        .header(reqwest::header::CONTENT_TYPE, "application/json")
        .header("X-Gyrocast-Signature", signature)
        .header("X-Gyrocast-Delivery", &d.delivery_id)
        .header("X-Gyrocast-Event", &d.event)
        .body(d.body.clone())
        .send()
        .await;
    let duration_ms = started.elapsed().as_millis() as i64;
    let (http_status, error) = match sent {
        Ok(resp) => {
            let status = resp.status();
            let error = (!status.is_success()).then(|| format!("HTTP {status}"));
            (Some(status.as_u16()), error)
        }
        Err(e) => (None, Some(error_text(&e))),
    };
    let delivered = http_status.is_some_and(|s| (200..300).contains(&s));
    let failed = u32::try_from(d.attempts + 1).unwrap_or(u32::MAX);
    let retry_at_us = if delivered {
        None
    } else {
        config
            .backoff
            .after(failed)
            .map(|wait| now_us() + wait.as_micros() as i64)
    };
    match (delivered, retry_at_us) {
        (true, _) => {
            tracing::info!(delivery = %d.delivery_id, attempt = failed, "webhook delivered")
        }
        (false, Some(_)) => {
            tracing::warn!(delivery = %d.delivery_id, attempt = failed, error = ?error, "webhook attempt failed; will retry")
        }
        (false, None) => {
            tracing::warn!(delivery = %d.delivery_id, attempt = failed, error = ?error, "webhook failed for good")
        }
    }
    let outcome = AttemptOutcome {
        at_us,
        http_status,
        error,
        duration_ms,
        delivered,
        retry_at_us,
    };
    if let Err(e) = store.record_attempt(d.id, &outcome).await {
        // Unrecorded, the delivery stays due and is sent again.
        tracing::warn!(delivery = %d.delivery_id, error = %e, "could not record a webhook attempt");
    }
}

/// An error with its causes, e.g. "error sending request: connection refused".
fn error_text(e: &(dyn std::error::Error + 'static)) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let s = c.to_string();
        if !text.contains(&s) {
            text.push_str(": ");
            text.push_str(&s);
        }
        cause = c.source();
    }
    text.chars().take(500).collect()
}
