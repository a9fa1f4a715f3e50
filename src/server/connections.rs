//! The accept loop: HTTP/1.1 connections with hard limits, so that slow,
//! stalled or hostile clients cost a bounded amount and never reach the
//! analysis workers. Headers must arrive within a deadline (slowloris) and
//! fit a size and count limit (431 above); the number of open connections
//! is capped; on shutdown, open connections get a bounded time to finish.

use std::sync::Arc;
use std::time::Duration;

use axum::Router;
use hyper::server::conn::http1;
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::server::graceful::GracefulShutdown;
use hyper_util::service::TowerToHyperService;
use tokio::net::TcpListener;
use tokio::sync::{Semaphore, watch};

/// Per-connection limits.
#[derive(Debug, Clone)]
pub struct ConnectionLimits {
    /// A request's headers must be complete this long after its first byte.
    pub header_timeout: Duration,
    /// The request line and headers together, bytes (431 above).
    pub max_header_bytes: usize,
    pub max_headers: usize,
    /// Connections open at once; beyond it new ones are closed at once.
    pub max_connections: usize,
}

impl Default for ConnectionLimits {
    fn default() -> Self {
        ConnectionLimits {
            header_timeout: Duration::from_secs(10),
            max_header_bytes: 32 * 1024,
            max_headers: 64,
            max_connections: 1024,
        }
    }
}

/// Serves `app` on `listener` until `stop` turns true, then waits at most
/// `drain` for open connections to finish their requests.
pub async fn serve(
    listener: TcpListener,
    app: Router,
    limits: ConnectionLimits,
    mut stop: watch::Receiver<bool>,
    drain: Duration,
) {
    let graceful = GracefulShutdown::new();
    let slots = Arc::new(Semaphore::new(limits.max_connections));
    let mut builder = http1::Builder::new();
    builder
        .timer(TokioTimer::new())
        .header_read_timeout(limits.header_timeout)
        // The documented limits are enforced by the HTTP layer, which can
        // answer them with problem+json; hyper's own (bare 431) sit 4x
        // higher as the hard bound on a connection's buffer.
        .max_header_size(4 * limits.max_header_bytes)
        .max_headers(4 * limits.max_headers)
        .keep_alive(true);
    let stopped = async move {
        let _ = stop.wait_for(|s| *s).await;
    };
    tokio::pin!(stopped);
    loop {
        let (stream, peer) = tokio::select! {
            accepted = listener.accept() => match accepted {
                Ok(pair) => pair,
                Err(e) => {
                    // Out of file descriptors and the like: back off a
                    // little instead of spinning.
                    tracing::warn!(error = %e, "accept failed");
                    tokio::time::sleep(Duration::from_millis(100)).await;
                    continue;
                }
            },
            () = &mut stopped => break,
        };
        let Ok(slot) = slots.clone().try_acquire_owned() else {
            tracing::warn!(%peer, limit = limits.max_connections, "too many connections; closing a new one");
            continue;
        };
        let _ = stream.set_nodelay(true);
        let service = TowerToHyperService::new(app.clone());
        let connection = graceful.watch(builder.serve_connection(TokioIo::new(stream), service));
        tokio::spawn(async move {
            if let Err(e) = connection.await {
                tracing::debug!(%peer, error = %e, "connection ended with an error");
            }
            drop(slot);
        });
    }
    drop(listener);
    tokio::select! {
        _ = graceful.shutdown() => {}
        _ = tokio::time::sleep(drain) => {
            tracing::warn!(
                drain_s = drain.as_secs_f64(),
                "connections still open after the drain time; closing them"
            );
        }
    }
}
