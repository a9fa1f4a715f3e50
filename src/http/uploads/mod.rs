//! `POST /v1/gyros/{serial}/runs`: a recording (CSV, raw binary, or a
//! multipart batch of them) is streamed through the parser off the async
//! threads, validated completely, and only then stored with its job in one
//! transaction. A rejected upload leaves nothing behind. An optional
//! `callback_url` is kept with every new job of the upload (LIMS webhook).
//!
//! [`spec`] checks the request before its body is read, [`stream`] parses
//! one body as it arrives, [`batch`] handles multipart batches.

mod batch;
mod spec;
mod stream;

use axum::extract::{FromRequest, Multipart, Path, RawQuery, Request, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde_json::json;

use super::body::{DRAIN_TIME, drain, drain_for};
use super::callback_guard;
use super::problem::ApiError;
use super::state::AppState;
use super::views;
use crate::service::ingest::{self, PartClock};
use crate::storage::{UploadOutcome, now_us};
use spec::{Prepared, format_for, prepare};

pub async fn upload(
    State(state): State<AppState>,
    Path(serial): Path<String>,
    RawQuery(raw): RawQuery,
    req: Request,
) -> Result<Response, ApiError> {
    let (parts, body) = req.into_parts();
    let prepared = match prepare(&serial, raw.as_deref(), &parts.headers) {
        Ok(p) => p,
        Err(e) => {
            drain(body).await;
            return Err(e);
        }
    };
    if let Some(url) = &prepared.spec.callback_url
        && let Err(why) = callback_guard::admit(&state.limits.webhook_policy, url).await
    {
        // Let an uploading client finish sending, so it reads the 400.
        drain_for(body, DRAIN_TIME).await;
        return Err(ApiError::param("callback_url", why));
    }
    if state.store.is_read_only() {
        drain(body).await;
        return Err(ApiError::Unavailable {
            detail: "the database is open read-only; nothing was stored".into(),
            retry_after_s: 300,
        });
    }
    // Backpressure: nothing is read or stored while the queue is full.
    let depth = state.store.queue_depth().await?;
    if depth >= state.limits.max_queue {
        drain(body).await;
        return Err(ApiError::Unavailable {
            detail: format!(
                "the queue holds {depth} jobs (limit {}); nothing was stored, retry later",
                state.limits.max_queue
            ),
            retry_after_s: 30,
        });
    }
    let req = Request::from_parts(parts, body);
    let Prepared {
        serial,
        media,
        idempotency_key,
        spec,
    } = prepared;
    let limit = state.limits.max_body_bytes;

    if media == "multipart/form-data" {
        let multipart = Multipart::from_request(req, &state).await.map_err(|e| {
            ApiError::param("Content-Type", format!("multipart body: {}", e.body_text()))
        })?;
        return batch::upload_batch(state, serial, spec, multipart, idempotency_key).await;
    }

    let format = match format_for(&spec, &media) {
        Ok(f) => f,
        Err(e) => {
            drain(req.into_body()).await;
            return Err(e);
        }
    };
    let mut body = req.into_body();
    let mut seen = 0u64;
    let parsed = stream::parse_stream(&mut body, &spec, format, &mut seen, limit).await?;
    let mut clock = PartClock::new(spec.started_us, now_us());
    let (mut runs, dropped) =
        parsed.into_new_runs(&serial, &spec, format, &mut clock, idempotency_key)?;
    if runs.len() > 1 || !dropped.is_empty() {
        // gaps=split cut the recording: its stretches are a batch.
        let dropped = dropped.into_iter().map(|d| (None, d)).collect();
        return batch::store_as_batch(state, runs, dropped, &spec).await;
    }
    let new_run = runs.pop().ok_or(ApiError::Internal)?;
    let outcome = ingest::store_run(
        &state.store,
        &new_run,
        &spec.job_params(),
        state.limits.queue(),
    )
    .await?;
    Ok(match outcome {
        UploadOutcome::Created { run, job } => {
            state.metrics.upload(new_run.body_bytes as u64);
            state.wake.notify_waiters();
            let location = format!("/v1/jobs/{}", job.id);
            (
                StatusCode::ACCEPTED,
                [(header::LOCATION, location)],
                axum::Json(json!({"run": views::run(&run), "job": views::job(&job)})),
            )
                .into_response()
        }
        UploadOutcome::Existing { run, job } => (
            StatusCode::OK,
            axum::Json(json!({"run": views::run(&run), "job": job.as_ref().map(views::job)})),
        )
            .into_response(),
        refused => return Err(refusal(refused)),
    })
}

/// The answer to an upload the store refused to write.
fn refusal(outcome: UploadOutcome) -> ApiError {
    match outcome {
        UploadOutcome::KeyReused { run_id } => key_reused(run_id),
        UploadOutcome::LabelDiffers { run_id, stored } => ApiError::Conflict(format!(
            "run {run_id} already holds this recording with {}; a label is set once, \
             nothing was stored (re-send without label, or delete the run first)",
            match stored {
                Some(l) => format!("label {l:?}"),
                None => "no label".to_string(),
            }
        )),
        UploadOutcome::QueueFull(q) => q.into(),
        UploadOutcome::Created { .. } | UploadOutcome::Existing { .. } => ApiError::Internal,
    }
}

fn key_reused(run_id: i64) -> ApiError {
    ApiError::BadData(format!(
        "Idempotency-Key was already used for run {run_id} with a different body or parameters; nothing was stored"
    ))
}
