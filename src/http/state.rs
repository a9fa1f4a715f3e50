//! What every handler shares: the store, the limits, the metrics, the
//! authentication policy and the bell that wakes idle workers when a job
//! is queued.

use std::sync::Arc;

use tokio::sync::Notify;

use super::cache::ResponseCache;
use super::caller::AuthPolicy;
use super::edge::EdgePolicy;
use crate::metrics::Metrics;
use crate::service::QueueLimits;
use crate::service::fleet_copy::FleetCopies;
use crate::storage::Store;
use crate::webhook::WebhookPolicy;

/// Limits and policies of the HTTP side.
#[derive(Debug, Clone)]
pub struct Limits {
    /// Largest request body accepted, bytes (413 above).
    pub max_body_bytes: u64,
    /// Attempts before a job fails for good.
    pub max_attempts: i64,
    /// Uploads are refused (503) while this many jobs are queued or running.
    pub max_queue: i64,
    /// Longest time any request but an upload may take (408 above).
    pub request_timeout: std::time::Duration,
    /// Longest time an upload may take in all (408 above).
    pub upload_timeout: std::time::Duration,
    /// Longest pause between two pieces of a request body (408 above).
    pub body_idle_timeout: std::time::Duration,
    /// Where LIMS webhooks may go: a `callback_url` it refuses is a 400.
    pub webhook_policy: Arc<WebhookPolicy>,
}

impl Limits {
    /// What the queue may take from one request.
    pub fn queue(&self) -> QueueLimits {
        QueueLimits {
            max_attempts: self.max_attempts,
            max_queue: self.max_queue,
        }
    }
}

#[derive(Clone)]
pub struct AppState {
    pub store: Store,
    pub limits: Arc<Limits>,
    pub metrics: Arc<Metrics>,
    pub wake: Arc<Notify>,
    pub auth: Arc<AuthPolicy>,
    pub cache: Arc<ResponseCache>,
    /// This node's copies of the forecast cache that `/v1/fleet` ranks.
    pub fleet: Arc<FleetCopies>,
    /// Host, Origin and header checks before any route.
    pub edge: Arc<EdgePolicy>,
}
