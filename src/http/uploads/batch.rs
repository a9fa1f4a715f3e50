//! A multipart batch: every part is a recording with the query's
//! parameters, parsed as it streams, stored together in one transaction
//! as one batch. Parts follow each other in time
//! ([`ingest::PartClock`]); an `Idempotency-Key` applies to each part as
//! `KEY#k`.

use axum::extract::Multipart;
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde_json::json;

use super::super::body::{body_error, drain_multipart};
use super::super::problem::ApiError;
use super::super::state::AppState;
use super::super::views;
use super::refusal;
use super::spec::format_for;
use super::stream::parse_stream;
use crate::recording::{Dropped, Format, GapPolicy};
use crate::serial::Serial;
use crate::service::ingest::{self, PartClock, UploadSpec};
use crate::storage::{NewRun, UploadOutcome, now_us};

pub async fn upload_batch(
    state: AppState,
    serial: Serial,
    spec: UploadSpec,
    mut multipart: Multipart,
    idempotency_key: Option<String>,
) -> Result<Response, ApiError> {
    let limit = state.limits.max_body_bytes;
    let mut runs: Vec<NewRun> = Vec::new();
    let mut dropped = Vec::new();
    let mut total = 0u64;
    let mut index = 0usize;
    let mut clock = PartClock::new(spec.started_us, now_us());
    loop {
        let field = multipart
            .next_field()
            .await
            .map_err(|e| body_error("multipart body", &e))?;
        let Some(mut field) = field else { break };
        index += 1;
        let media = field
            .content_type()
            .map(str::to_ascii_lowercase)
            .unwrap_or_else(|| {
                if spec.format.is_some_and(|f| f != Format::Csv) {
                    "application/octet-stream".into()
                } else {
                    "text/csv".into()
                }
            });
        let format = match format_for(&spec, &media) {
            Ok(f) => f,
            Err(e) => {
                drop(field);
                drain_multipart(&mut multipart).await;
                return Err(e);
            }
        };
        let parsed = parse_stream(&mut field, &spec, format, &mut total, limit).await;
        drop(field);
        let parsed = match parsed {
            Ok(p) => p,
            Err(e) => {
                drain_multipart(&mut multipart).await;
                return Err(match e {
                    ApiError::BadData(d) => ApiError::BadData(format!("part {index}: {d}")),
                    other => other,
                });
            }
        };
        let key = ingest::part_key(idempotency_key.as_deref(), index);
        let (part_runs, part_dropped) = parsed
            .into_new_runs(&serial, &spec, format, &mut clock, key)
            .map_err(|e| ApiError::BadData(format!("part {index}: {e}")))?;
        runs.extend(part_runs);
        dropped.extend(part_dropped.into_iter().map(|d| (Some(index), d)));
    }
    if runs.is_empty() {
        return Err(ApiError::BadData("the multipart body has no parts".into()));
    }
    store_as_batch(state, runs, dropped, &spec).await
}

/// Stores `runs` as one batch and answers with it, and with the stretches
/// `gaps=split` left out (`part` is the multipart part, if any).
pub(super) async fn store_as_batch(
    state: AppState,
    runs: Vec<NewRun>,
    dropped: Vec<(Option<usize>, Dropped)>,
    spec: &UploadSpec,
) -> Result<Response, ApiError> {
    let (batch_id, outcomes) = ingest::store_batch(
        &state.store,
        &runs,
        &spec.job_params(),
        state.limits.queue(),
    )
    .await?;
    let mut out_runs = Vec::new();
    let mut out_jobs = Vec::new();
    for (o, r) in outcomes.iter().zip(&runs) {
        match o {
            refused @ (UploadOutcome::KeyReused { .. }
            | UploadOutcome::LabelDiffers { .. }
            | UploadOutcome::QueueFull(_)) => return Err(refusal(refused.clone())),
            UploadOutcome::Created { run, job } => {
                state.metrics.upload(r.body_bytes as u64);
                out_runs.push(views::run(run));
                out_jobs.push(views::job(job));
            }
            UploadOutcome::Existing { run, job } => {
                out_runs.push(views::run(run));
                if let Some(j) = job {
                    out_jobs.push(views::job(j));
                }
            }
        }
    }
    state.wake.notify_waiters();
    let mut body = json!({"batch": {"id": batch_id}, "runs": out_runs, "jobs": out_jobs});
    if spec.gaps == GapPolicy::Split {
        body["dropped"] = dropped
            .iter()
            .map(
                |(part, d)| json!({"part": part, "offset_s": d.offset_s, "n_samples": d.n_samples}),
            )
            .collect();
    }
    let body = axum::Json(body);
    // Every part stored already: no new batch, so nothing to point at.
    Ok(match batch_id {
        Some(b) => (
            StatusCode::ACCEPTED,
            [(header::LOCATION, format!("/v1/batches/{b}"))],
            body,
        )
            .into_response(),
        None => (StatusCode::ACCEPTED, body).into_response(),
    })
}
