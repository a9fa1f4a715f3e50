//! A single recording's body, streamed through the parser as it arrives:
//! the chunks go to [`ingest::parse`] on a blocking thread while this side
//! enforces the size limit. A size-limit or body error wins over whatever
//! the parser made of the chunks it got.

use bytes::Bytes;
use tokio::sync::mpsc;

use super::super::body::{Chunks, forward};
use super::super::problem::ApiError;
use crate::recording::Format;
use crate::service::ingest::{self, Parsed, UploadSpec};

/// Parses one recording from `source`, counting its bytes into `seen`
/// against `limit`.
pub async fn parse_stream(
    source: &mut impl Chunks,
    spec: &UploadSpec,
    format: Format,
    seen: &mut u64,
    limit: u64,
) -> Result<Parsed, ApiError> {
    let (tx, rx) = mpsc::channel::<Bytes>(8);
    let parse = tokio::spawn(ingest::parse(rx, spec.clone(), format));
    let streamed = forward(source, tx, seen, limit).await;
    let parsed = parse.await.map_err(|_| ApiError::Internal)?;
    streamed?;
    Ok(parsed?)
}
