//! The chart routes: `GET /v1/runs/{id}/allan.svg`, `GET
//! /v1/runs/{id}/frames.svg` and `GET /v1/gyros/{serial}/forecast.svg`.
//! They read what the JSON routes read and hand it to the pure
//! [`crate::chart`] renderers; answers are cached like the JSON ones.

use axum::extract::{Path, RawQuery, State};
use axum::response::Response;
use bytes::Bytes;

use super::cache::cached;
use super::gyros::{Forecasted, run_forecast};
use super::params::{Query, check_serial, parse_id};
use super::problem::ApiError;
use super::state::AppState;
use crate::analysis::StoredReport;
use crate::chart::{
    self, ForecastChart, Size, StoredChartError, allan_of_report, frames_of_report,
};

const SIZE_PARAMS: [&str; 2] = ["width", "height"];

fn size(q: &Query) -> Result<Size, ApiError> {
    let w = q.integer("width", 400, 4000)?.map(|v| v as u32);
    let h = q.integer("height", 300, 4000)?.map(|v| v as u32);
    Ok(Size::or_default(w, h))
}

fn chart_error(e: StoredChartError) -> ApiError {
    match e {
        StoredChartError::UnknownAxis { .. } | StoredChartError::NoAxes => {
            ApiError::NotFound(e.to_string())
        }
    }
}

/// The analysis of run `id`, or a 404 saying why there is none.
async fn analysis_of(state: &AppState, id: i64) -> Result<(String, StoredReport), ApiError> {
    let run = state
        .store
        .run(id)
        .await?
        .ok_or_else(|| ApiError::NotFound(format!("no run {id}")))?;
    let json = state.store.analysis(id).await?.ok_or_else(|| {
        ApiError::NotFound(format!(
            "run {id} has no analysis yet: its job has not succeeded"
        ))
    })?;
    Ok((run.serial, json))
}

/// A chart of run `id`'s stored analysis: parses the query (`names` plus
/// width and height), reads the analysis and renders it off the async
/// threads with `render(json, query, size, serial)`; cached under `kind`.
async fn run_chart<F>(
    state: AppState,
    kind: &'static str,
    id: String,
    raw: Option<String>,
    names: &'static [&'static str],
    render: F,
) -> Result<Response, ApiError>
where
    F: FnOnce(&StoredReport, &Query, Size, &str) -> Result<String, ApiError> + Send + 'static,
{
    let key = format!("{kind}/{id}?{}", raw.as_deref().unwrap_or(""));
    let generation = state.store.generation();
    let cache = state.cache.clone();
    cached(
        &cache,
        key,
        generation,
        chart::CONTENT_TYPE,
        || async move {
            let id = parse_id("id", &id)?;
            let allowed: Vec<&str> = names.iter().chain(&SIZE_PARAMS).copied().collect();
            let q = Query::parse(raw.as_deref(), &allowed)?;
            let size = size(&q)?;
            let (serial, json) = analysis_of(&state, id).await?;
            let title = format!("{serial} · run {id}");
            let svg = tokio::task::spawn_blocking(move || render(&json, &q, size, &title))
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
        &["axis"],
        |json, q, size, title| {
            let axis = q.text("axis");
            let title = format!("{title} · axis {}", axis.unwrap_or("(first)"));
            allan_of_report(json, axis, &title)
                .map(|c| c.render(size))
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
        &["axis", "coef"],
        |json, q, size, title| {
            let term = q.term()?;
            let title = format!("{title} · {} per frame", term.name());
            frames_of_report(json, term, q.text("axis"), &title)
                .map(|c| c.render(size))
                .map_err(chart_error)
        },
    )
    .await
}

pub async fn forecast(
    State(state): State<AppState>,
    Path(serial): Path<String>,
    RawQuery(raw): RawQuery,
) -> Result<Response, ApiError> {
    let key = format!("forecast.svg/{serial}?{}", raw.as_deref().unwrap_or(""));
    let generation = state.store.serial_generation(&serial);
    let cache = state.cache.clone();
    cached(
        &cache,
        key,
        generation,
        chart::CONTENT_TYPE,
        || async move {
            let serial = check_serial(&serial)?;
            let q = Query::parse(
                raw.as_deref(),
                &[
                    "axis", "coef", "model", "horizon", "holdout", "last", "width", "height",
                ],
            )?;
            let size = size(&q)?;
            let Forecasted {
                axis,
                term,
                points,
                report,
                ..
            } = run_forecast(&state, serial, raw.as_deref(), &SIZE_PARAMS).await?;
            let title = format!("{serial} · axis {axis} · {} forecast", term.name());
            let series: Vec<f64> = points.iter().map(|p| p.value).collect();
            let svg = tokio::task::spawn_blocking(move || {
                ForecastChart::from_report(title, term, &series, &report).render(size)
            })
            .await
            .map_err(|_| ApiError::Internal)?;
            Ok(Bytes::from(svg))
        },
    )
    .await
}
