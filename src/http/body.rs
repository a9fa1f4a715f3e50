//! What every handler needs of a request body: its media type, and, after
//! the server has decided to refuse it, a bounded drain, so that a client
//! still sending its body reads the answer instead of a broken connection.

use axum::body::Body;
use axum::http::{HeaderMap, header};
use http_body_util::BodyExt;

/// The media type of a request, lower-cased, without parameters.
pub fn media_type(headers: &HeaderMap) -> Option<String> {
    headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .map(|v| {
            v.split(';')
                .next()
                .unwrap_or("")
                .trim()
                .to_ascii_lowercase()
        })
}

/// Past an error (or the size limit), at most this many more body bytes
/// are read and discarded before answering. Answering while the client is
/// still sending makes many clients report a broken connection instead of
/// the problem; draining a bounded amount lets them read it.
pub const DRAIN_BYTES: u64 = 8 * 1024 * 1024;

/// Reads and discards up to [`DRAIN_BYTES`] of a body.
pub async fn drain(mut body: Body) {
    let mut seen = 0u64;
    while let Some(Ok(frame)) = body.frame().await {
        if let Ok(chunk) = frame.into_data() {
            seen += chunk.len() as u64;
            if seen > DRAIN_BYTES {
                break;
            }
        }
    }
}

/// Longest a refused request's body is read and discarded.
pub const DRAIN_TIME: std::time::Duration = std::time::Duration::from_secs(5);

/// [`drain`], for at most `limit` of time.
pub async fn drain_for(body: Body, limit: std::time::Duration) {
    let _ = tokio::time::timeout(limit, drain(body)).await;
}
