//! The chart routes: `GET /v1/runs/{id}/allan.svg`, `GET
//! /v1/runs/{id}/frames.svg` and `GET /v1/gyros/{serial}/forecast.svg`.
//! They read what the JSON routes read and hand it to the pure
//! [`crate::chart`] renderers; answers are cached like the JSON ones.

use axum::extract::{Path, RawQuery, State};
use axum::response::Response;
use bytes::Bytes;

use super::cache::cached;
use super::params::{PathSerial, parse_id};
use super::problem::ApiError;
use super::query::{AllanChartQuery, EndpointQuery, ForecastChartQuery, FramesChartQuery};
use super::state::AppState;
use crate::analysis::StoredReport;
use crate::chart::{self, ForecastChart, StoredChartError, allan_of_report, frames_of_report};
use crate::service::forecast;

fn chart_error(e: StoredChartError) -> ApiError {
    match e {
        StoredChartError::UnknownAxis { .. } | StoredChartError::NoAxes => {
            ApiError::NotFound(e.to_string())
        }
    }
}

/// The serial and analysis of run `id`, or a 404 saying why there is
/// none.
pub(super) async fn analysis_of(
    state: &AppState,
    id: i64,
) -> Result<(String, StoredReport), ApiError> {
    let run = state
        .store
        .run(id)
        .await?
        .ok_or_else(|| ApiError::NotFound(format!("no run {id}")))?;
    let report = state.store.analysis(id).await?.ok_or_else(|| {
        ApiError::NotFound(format!(
            "run {id} has no analysis yet: its job has not succeeded"
        ))
    })?;
    Ok((run.serial, report))
}

/// A chart of run `id`'s stored analysis: parses the id and the query,
/// reads the analysis and renders it off the async threads with
/// `render(report, query, title)`; cached under `kind`.
async fn run_chart<Q, F>(
    state: AppState,
    kind: &'static str,
    id: String,
    raw: Option<String>,
    render: F,
) -> Result<Response, ApiError>
where
    Q: EndpointQuery + Send + 'static,
    F: FnOnce(&StoredReport, &Q, &str) -> Result<String, ApiError> + Send + 'static,
{
    let id = parse_id("id", &id)?;
    let query = Q::parse(raw.as_deref())?;
    let key = format!("{kind}/{id}?{}", raw.as_deref().unwrap_or(""));
    let generation = state.store.generation().await?;
    let cache = state.cache.clone();
    cached(
        &cache,
        key,
        generation,
        chart::CONTENT_TYPE,
        || async move {
            let (serial, report) = analysis_of(&state, id).await?;
            let title = format!("{serial} · run {id}");
            let svg = tokio::task::spawn_blocking(move || render(&report, &query, &title))
                .await
                .map_err(|_| ApiError::Internal)??;
            Ok(Bytes::from(svg))
        },
    )
    .await
}

pub async fn allan(
    State(state): State<AppState>,
    Path(id): Path<String>,
    RawQuery(raw): RawQuery,
) -> Result<Response, ApiError> {
    run_chart(
        state,
        "allan.svg",
        id,
        raw,
        |report, q: &AllanChartQuery, title| {
            let axis = q.axis.as_deref();
            let title = format!("{title} · axis {}", axis.unwrap_or("(first)"));
            allan_of_report(report, axis, &title)
                .map(|c| c.render(q.size))
                .map_err(chart_error)
        },
    )
    .await
}

pub async fn frames(
    State(state): State<AppState>,
    Path(id): Path<String>,
    RawQuery(raw): RawQuery,
) -> Result<Response, ApiError> {
    run_chart(
        state,
        "frames.svg",
        id,
        raw,
        |report, q: &FramesChartQuery, title| {
            let title = format!("{title} · {} per frame", q.term.name());
            frames_of_report(report, q.term, q.axis.as_deref(), &title)
                .map(|c| c.render(q.size))
                .map_err(chart_error)
        },
    )
    .await
}

pub async fn forecast(
    State(state): State<AppState>,
    PathSerial(serial): PathSerial,
    RawQuery(raw): RawQuery,
) -> Result<Response, ApiError> {
    let query = ForecastChartQuery::parse(raw.as_deref())?;
    let key = format!("forecast.svg/{serial}?{}", raw.as_deref().unwrap_or(""));
    let generation = state.store.serial_generation(&serial).await?;
    let cache = state.cache.clone();
    cached(
        &cache,
        key,
        generation,
        chart::CONTENT_TYPE,
        || async move {
            let f = forecast::forecast(&state.store, &serial, &query.forecast).await?;
            let title = format!("{serial} · axis {} · {} forecast", f.axis, f.term.name());
            let series = f.series();
            let svg = tokio::task::spawn_blocking(move || {
                ForecastChart::from_report(title, f.term, &series, &f.report).render(query.size)
            })
            .await
            .map_err(|_| ApiError::Internal)?;
            Ok(Bytes::from(svg))
        },
    )
    .await
}
