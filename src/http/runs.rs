//! `GET /v1/runs/{id}`, `GET /v1/runs/{id}/analysis`, `DELETE /v1/runs/{id}`.

use axum::Json;
use axum::extract::State;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde_json::{Value, json};

use super::negotiate::{self, Representation};
use super::params::{PathId, rfc3339};
use super::problem::ApiError;
use super::state::AppState;
use super::views;
use crate::export::csv;
use crate::service::forecast::refresh_forecasts;

pub async fn get(
    State(state): State<AppState>,
    PathId(id): PathId,
) -> Result<Json<Value>, ApiError> {
    let run = state
        .store
        .run(id)
        .await?
        .ok_or_else(|| ApiError::NotFound(format!("no run {id}")))?;
    let job = state.store.latest_job_for_run(id).await?;
    let mut v = views::run(&run);
    v["job"] = job.as_ref().map(views::job).unwrap_or(Value::Null);
    Ok(Json(v))
}

/// The analysis JSON exactly as `gyrocast analyze` prints it, or (for
/// `Accept: text/csv`) its frames as CSV, timed like the coefficient
/// history.
pub async fn analysis(
    State(state): State<AppState>,
    PathId(id): PathId,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let rep = Representation::of(&headers);
    let run = state
        .store
        .run(id)
        .await?
        .ok_or_else(|| ApiError::NotFound(format!("no run {id}")))?;
    let missing = || {
        ApiError::NotFound(format!(
            "run {id} has no analysis yet: its job has not succeeded"
        ))
    };
    let resp = match rep {
        // The document exactly as stored.
        Representation::Json => {
            let json = state.store.analysis_json(id).await?.ok_or_else(missing)?;
            let mut resp = json.into_response();
            resp.headers_mut().insert(
                header::CONTENT_TYPE,
                HeaderValue::from_static("application/json"),
            );
            resp
        }
        Representation::Csv => {
            let frames = state.store.analysis(id).await?.ok_or_else(missing)?;
            let started_us = run.started_us;
            csv::analysis_csv(&frames, |centre_s| {
                rfc3339(started_us + (centre_s * 1e6).round() as i64)
            })
            .into_response()
        }
    };
    let filename = csv::safe_filename(&format!("run-{id}-analysis"));
    Ok(negotiate::finish(resp, rep, &filename))
}

pub async fn delete(
    State(state): State<AppState>,
    PathId(id): PathId,
) -> Result<Response, ApiError> {
    let serial = state
        .store
        .delete_run(id)
        .await?
        .ok_or_else(|| ApiError::NotFound(format!("no run {id}")))?;
    // The run is gone either way; a failed refresh leaves stale forecasts
    // that the next job of this serial replaces, so it is no error here.
    if let Err(e) = refresh_forecasts(&state.store, &serial, None).await {
        tracing::warn!(serial = %serial, error = %e, "forecasts not refreshed after delete");
    }
    Ok((
        StatusCode::OK,
        Json(json!({"deleted": {"run_id": id, "serial": serial}})),
    )
        .into_response())
}
