//! The HTTP API (v1, JSON): routes, middleware and the mapping of errors to
//! RFC 9457 problems. Handlers are thin: they parse their typed query
//! ([`query`]), call a use case of [`crate::service`] or the store, and
//! shape JSON. No handler imports another, and none imports the worker.

mod auth;
mod batches;
mod body;
mod cache;
mod callback_guard;
mod caller;
mod charts;
mod dashboard;
pub mod edge;
mod fleet;
mod gyros;
mod jobs;
mod negotiate;
pub mod ops;
pub mod params;
pub mod problem;
mod query;
mod routes;
mod runs;
pub mod state;
mod uploads;
mod views;

use axum::Router;
use axum::extract::{DefaultBodyLimit, MatchedPath, Request};
use axum::http::{HeaderName, StatusCode};
use axum::response::Response;
use tower_http::decompression::RequestDecompressionLayer;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::timeout::{RequestBodyTimeoutLayer, TimeoutLayer};
use tower_http::trace::{DefaultOnResponse, TraceLayer};

pub use caller::{AuthPolicy, Caller};
pub use routes::{Access, BodyKind, Endpoint, route_table};
pub use state::{AppState, Limits};

const REQUEST_ID: HeaderName = HeaderName::from_static("x-request-id");

pub fn router(state: AppState) -> Router {
    let limits = state.limits.clone();
    let edge = state.edge.clone();
    // Uploads stream large bodies: they get a long overall deadline and a
    // short one between body chunks (a stalled client); everything else
    // gets the short request deadline.
    let (mut small, mut uploads) = (Router::new(), Router::new());
    for e in routes::route_table() {
        match e.body {
            routes::BodyKind::Small => small = small.route(e.path, e.handler),
            routes::BodyKind::Upload => uploads = uploads.route(e.path, e.handler),
        }
    }
    let uploads = uploads
        .layer(DefaultBodyLimit::disable())
        .layer(RequestBodyTimeoutLayer::new(limits.body_idle_timeout))
        .layer(TimeoutLayer::with_status_code(
            StatusCode::REQUEST_TIMEOUT,
            limits.upload_timeout,
        ));
    small
        .layer(TimeoutLayer::with_status_code(
            StatusCode::REQUEST_TIMEOUT,
            limits.request_timeout,
        ))
        .merge(uploads)
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            auth::require_key,
        ))
        .with_state(state)
        // Bodies are decoded before any handler reads them, so size limits
        // count decoded bytes (a zip bomb gets 413).
        .layer(RequestDecompressionLayer::new().gzip(true).zstd(true))
        .layer(axum::middleware::from_fn_with_state(edge, edge::guard))
        .layer(axum::middleware::map_response(problem::problemize))
        .layer(axum::middleware::map_response(edge::nosniff))
        .layer(
            TraceLayer::new_for_http()
                .make_span_with(|req: &Request| {
                    let route = req
                        .extensions()
                        .get::<MatchedPath>()
                        .map(MatchedPath::as_str)
                        .unwrap_or("unmatched");
                    let id = req
                        .headers()
                        .get(&REQUEST_ID)
                        .and_then(|v| v.to_str().ok())
                        .unwrap_or("-");
                    tracing::info_span!("request", method = %req.method(), route, request_id = id)
                })
                .on_response(DefaultOnResponse::new().level(tracing::Level::INFO))
                .on_failure(log_failure),
        )
        .layer(PropagateRequestIdLayer::new(REQUEST_ID))
        .layer(SetRequestIdLayer::new(REQUEST_ID, MakeRequestUuid))
        .layer(axum::middleware::map_request(edge::sanitize_request_id))
}

/// 503s are expected (a full queue, a read-only database): WARN. Other
/// server errors and failures: ERROR.
fn log_failure(
    class: tower_http::classify::ServerErrorsFailureClass,
    latency: std::time::Duration,
    _span: &tracing::Span,
) {
    use tower_http::classify::ServerErrorsFailureClass as F;
    let ms = latency.as_millis() as u64;
    match class {
        F::StatusCode(s) if s == StatusCode::SERVICE_UNAVAILABLE => {
            tracing::warn!(
                status = s.as_u16(),
                latency_ms = ms,
                "request refused: unavailable"
            )
        }
        F::StatusCode(s) => {
            tracing::error!(status = s.as_u16(), latency_ms = ms, "request failed")
        }
        F::Error(e) => tracing::error!(error = %e, latency_ms = ms, "request failed"),
    }
}

async fn not_found() -> Response {
    problem::problem_response(
        StatusCode::NOT_FOUND,
        "not-found",
        "Not found",
        "no such endpoint",
    )
}

async fn method_not_allowed() -> Response {
    problem::problem_response(
        StatusCode::METHOD_NOT_ALLOWED,
        "method-not-allowed",
        "Method not allowed",
        "this endpoint does not take that method",
    )
}
