//! `GET /v1/jobs`, `GET /v1/jobs/{id}` (with its webhook `callback`, in
//! full for the operator, as states and classes for other keys),
//! `POST /v1/jobs/{id}/cancel`.

use axum::extract::{RawQuery, State};
use axum::{Extension, Json};
use serde_json::{Value, json};

use super::caller::Caller;
use super::params::PathId;
use super::problem::ApiError;
use super::query::EndpointQuery;
use super::state::AppState;
use super::views;
use crate::storage::JobFilter;

pub async fn get(
    State(state): State<AppState>,
    caller: Option<Extension<Caller>>,
    PathId(id): PathId,
) -> Result<Json<Value>, ApiError> {
    let job = state
        .store
        .job(id)
        .await?
        .ok_or_else(|| ApiError::NotFound(format!("no job {id}")))?;
    let callback = state.store.job_callback(id).await?;
    let mut body = views::job(&job);
    // Without a caller (cannot happen behind `require_key`) the least is shown.
    let full = caller.is_some_and(|Extension(c)| c.is_operator());
    body["callback"] = views::callback(callback.as_ref(), full);
    Ok(Json(body))
}

pub async fn list(
    State(state): State<AppState>,
    RawQuery(raw): RawQuery,
) -> Result<Json<Value>, ApiError> {
    let filter = JobFilter::parse(raw.as_deref())?;
    let limit = filter.limit;
    let jobs = state.store.jobs(&filter).await?;
    let next_cursor = if jobs.len() as i64 == limit {
        jobs.last().map(|j| j.id)
    } else {
        None
    };
    Ok(Json(json!({
        "jobs": jobs.iter().map(views::job).collect::<Vec<_>>(),
        "next_cursor": next_cursor,
    })))
}

/// Cancels a queued or running job; a job already finished is a 409.
pub async fn cancel(
    State(state): State<AppState>,
    PathId(id): PathId,
) -> Result<Json<Value>, ApiError> {
    let before = state
        .store
        .job(id)
        .await?
        .ok_or_else(|| ApiError::NotFound(format!("no job {id}")))?;
    if before.status.is_final() {
        return Err(ApiError::Conflict(format!(
            "job {id} has already finished ({}); only queued or running jobs can be canceled",
            before.status.as_str()
        )));
    }
    let job = state
        .store
        .cancel(id)
        .await?
        .ok_or_else(|| ApiError::NotFound(format!("no job {id}")))?;
    Ok(Json(views::job(&job)))
}
