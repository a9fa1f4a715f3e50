//! `GET /v1/runs/{id}`, `GET /v1/runs/{id}/analysis`, `GET
//! /v1/runs/{id}/allan.csv`, `GET /v1/runs/{id}/imu.yaml`, `DELETE
//! /v1/runs/{id}`.

use axum::Json;
use axum::extract::{Path, RawQuery, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde_json::{Value, json};

use super::charts;
use super::negotiate::{self, Representation};
use super::params::{PathId, parse_id, rfc3339};
use super::problem::ApiError;
use super::query::{AllanTableQuery, EndpointQuery, KalibrQuery};
use super::state::AppState;
use super::views;
use crate::export::{csv, kalibr};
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

/// The whole-run Allan table of every axis of run `id` (or of `axis`) as
/// CSV, the same table as `gyrocast analyze --curve-csv`.
pub async fn allan_table(
    State(state): State<AppState>,
    Path(id): Path<String>,
    RawQuery(raw): RawQuery,
) -> Result<Response, ApiError> {
    let id = parse_id("id", &id)?;
    let query = AllanTableQuery::parse(raw.as_deref())?;
    let (_, report) = charts::analysis_of(&state, id).await?;
    let axes = report
        .axes_named(query.axis.as_deref())
        .map_err(|e| ApiError::NotFound(e.to_string()))?;
    let tables: Vec<csv::AllanTable> = axes
        .iter()
        .map(|a| csv::AllanTable::of_stored(&a.name, &a.allan))
        .collect();
    let resp = csv::allan_csv(&tables).into_response();
    let filename = csv::safe_filename(&format!("run-{id}-allan"));
    Ok(negotiate::finish(resp, Representation::Csv, &filename))
}

/// Kalibr's `imu.yaml` of run `id`: the same file as `gyrocast export
/// kalibr`.
pub async fn kalibr_yaml(
    State(state): State<AppState>,
    Path(id): Path<String>,
    RawQuery(raw): RawQuery,
) -> Result<Response, ApiError> {
    let id = parse_id("id", &id)?;
    let query = KalibrQuery::parse(raw.as_deref())?;
    let (serial, report) = charts::analysis_of(&state, id).await?;
    let source = format!("run {id} of gyro {serial}");
    let yaml = kalibr::kalibr_yaml(&report, &source, &query.topic)?;
    let disposition = format!("attachment; filename=\"run-{id}-imu.yaml\"");
    Ok((
        [
            (
                header::CONTENT_TYPE,
                HeaderValue::from_static(kalibr::CONTENT_TYPE),
            ),
            (
                header::CONTENT_DISPOSITION,
                HeaderValue::from_str(&disposition).map_err(|_| ApiError::Internal)?,
            ),
        ],
        yaml,
    )
        .into_response())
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
