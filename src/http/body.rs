//! What every handler needs of a request body: its media type; one
//! size-limited way to read it chunk by chunk ([`forward`]), for a whole
//! body or one part of a multipart body; and, after the server has decided
//! to refuse it, a bounded drain, so that a client still sending its body
//! reads the answer instead of a broken connection.

use axum::body::Body;
use axum::extract::multipart::{Field, Multipart};
use axum::http::{HeaderMap, header};
use bytes::Bytes;
use http_body_util::BodyExt;
use tokio::sync::mpsc;

use super::problem::ApiError;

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

/// Longest a refused request's body is read and discarded.
pub const DRAIN_TIME: std::time::Duration = std::time::Duration::from_secs(5);

/// A source of body chunks: a whole body, or one part of a multipart body.
pub trait Chunks {
    /// The next chunk of data, `None` at the end.
    async fn next_chunk(&mut self) -> Option<Result<Bytes, ApiError>>;
}

impl Chunks for Body {
    async fn next_chunk(&mut self) -> Option<Result<Bytes, ApiError>> {
        loop {
            match self.frame().await? {
                Err(e) => return Some(Err(body_error("reading the body", &e))),
                Ok(frame) => {
                    if let Ok(chunk) = frame.into_data() {
                        return Some(Ok(chunk));
                    }
                }
            }
        }
    }
}

impl Chunks for Field<'_> {
    async fn next_chunk(&mut self) -> Option<Result<Bytes, ApiError>> {
        self.chunk()
            .await
            .map_err(|e| body_error("multipart body", &e))
            .transpose()
    }
}

/// Sends `source`'s chunks to `tx` while `seen` (counted across calls, so
/// across a batch's parts) stays within `limit` bytes. On the limit or a
/// broken body it stops, drains what the client still sends within
/// [`DRAIN_BYTES`], and returns the error, which then wins over whatever
/// the consumer made of the chunks it got.
pub async fn forward(
    source: &mut impl Chunks,
    tx: mpsc::Sender<Bytes>,
    seen: &mut u64,
    limit: u64,
) -> Result<(), ApiError> {
    while let Some(chunk) = source.next_chunk().await {
        let chunk = chunk?;
        *seen += chunk.len() as u64;
        if *seen > limit {
            drain_chunks(source).await;
            return Err(ApiError::PayloadTooLarge { limit_bytes: limit });
        }
        if tx.send(chunk).await.is_err() {
            // The consumer is gone (it failed); let the client finish.
            drain_chunks(source).await;
            break;
        }
    }
    Ok(())
}

/// Reads and discards up to [`DRAIN_BYTES`] of a chunk source.
async fn drain_chunks(source: &mut impl Chunks) {
    let mut seen = 0u64;
    while let Some(Ok(chunk)) = source.next_chunk().await {
        seen += chunk.len() as u64;
        if seen > DRAIN_BYTES {
            break;
        }
    }
}

/// Reads and discards up to [`DRAIN_BYTES`] of a body.
pub async fn drain(mut body: Body) {
    drain_chunks(&mut body).await;
}

/// [`drain`], for at most `limit` of time.
pub async fn drain_for(body: Body, limit: std::time::Duration) {
    let _ = tokio::time::timeout(limit, drain(body)).await;
}

/// Reads and discards the rest of a multipart body, within [`DRAIN_BYTES`].
pub async fn drain_multipart(multipart: &mut Multipart) {
    let mut seen = 0u64;
    while let Ok(Some(mut field)) = multipart.next_field().await {
        while let Some(Ok(chunk)) = field.next_chunk().await {
            seen += chunk.len() as u64;
            if seen > DRAIN_BYTES {
                return;
            }
        }
    }
}

/// The answer to a body that failed while being read: 408 when the client
/// paused longer than the idle limit, else a 422 naming what was read.
pub fn body_error(context: &str, e: &(dyn std::error::Error + 'static)) -> ApiError {
    let mut cause = Some(e);
    while let Some(c) = cause {
        if c.is::<tower_http::timeout::TimeoutError>() {
            return ApiError::RequestTimeout(format!(
                "the client paused sending the body for too long ({context}); nothing was stored"
            ));
        }
        cause = c.source();
    }
    ApiError::BadData(format!("{context}: {e}"))
}
