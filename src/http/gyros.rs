//! The gyro resources: the list, one gyro's latest state, its coefficient
//! history, an on-demand forecast, and reanalysis of all its runs.

use axum::Json;
use axum::extract::{Path, RawQuery, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde_json::{Value, json};

use super::cache::{Fresh, cached_fresh};
use super::negotiate::{self, Representation};
use super::params::{PathSerial, rfc3339};
use super::problem::ApiError;
use super::query::{EndpointQuery, HistoryQuery, NoQuery, OutdatedReanalysis};
use super::state::AppState;
use super::views::{self, JSON, json_bytes};
use crate::analysis::method;
use crate::export::csv;
use crate::fit::Term;
use crate::grey::DEFAULT_HORIZON;
use crate::serial::Serial;
use crate::service::forecast::{self, ForecastQuery};
use crate::service::reanalysis::{self, Reanalysis};
use crate::storage::{FramePoint, JobRecord};

pub async fn list(
    State(state): State<AppState>,
    RawQuery(raw): RawQuery,
) -> Result<Json<Value>, ApiError> {
    NoQuery::parse(raw.as_deref())?;
    let gyros = state.store.gyros().await?;
    Ok(Json(json!({
        "gyros": gyros.iter().map(|g| json!({
            "serial": g.serial,
            "runs": g.runs,
            "created_at": rfc3339(g.created_us),
            "last_run_started_at": g.last_started_us.map(rfc3339),
        })).collect::<Vec<_>>(),
    })))
}

pub async fn get(
    State(state): State<AppState>,
    PathSerial(serial): PathSerial,
) -> Result<Json<Value>, ApiError> {
    let gyro = state
        .store
        .gyro(&serial)
        .await?
        .ok_or_else(|| ApiError::NotFound(format!("no gyro {serial}")))?;
    let latest = state.store.latest_frames(&serial).await?;
    let forecasts = state.store.forecasts_of(&serial).await?;
    let axes: Vec<Value> = latest
        .iter()
        .map(|f| {
            let mut coefficients = serde_json::Map::new();
            let mut grades = serde_json::Map::new();
            for term in Term::ALL {
                coefficients.insert(term.name().into(), json!(f.values[term.index()]));
                let mut by_model = serde_json::Map::new();
                for fc in forecasts.iter().filter(|c| c.axis == f.axis && c.coefficient == term) {
                    by_model.insert(
                        fc.model.to_string(),
                        json!({"grade": fc.grade, "a": fc.a, "at_horizon": fc.at_horizon, "horizon": DEFAULT_HORIZON}),
                    );
                }
                grades.insert(term.name().into(), Value::Object(by_model));
            }
            json!({
                "axis": f.axis,
                "t": rfc3339(f.t_us),
                "run_frame": f.frame_index,
                "coefficients": coefficients,
                "forecasts": grades,
            })
        })
        .collect();
    Ok(Json(json!({
        "serial": gyro.serial,
        "runs": gyro.runs,
        "created_at": rfc3339(gyro.created_us),
        "last_run_started_at": gyro.last_started_us.map(rfc3339),
        "axes": axes,
        "units": views::term_units(),
    })))
}

fn points_json(points: &[FramePoint]) -> Vec<Value> {
    points
        .iter()
        .map(|p| json!({"t": rfc3339(p.t_us), "value": p.value, "std_error": p.std_error, "run_id": p.run_id, "frame": p.frame, "method_version": p.method_version}))
        .collect()
}

pub async fn coefficients(
    State(state): State<AppState>,
    PathSerial(serial): PathSerial,
    RawQuery(raw): RawQuery,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let rep = Representation::of(&headers);
    let query = HistoryQuery::parse(raw.as_deref())?;
    let key = format!(
        "coefficients/{serial}.{}?{}",
        rep.tag(),
        raw.as_deref().unwrap_or("")
    );
    let filename = history_filename(&serial, &query);
    let cache = state.cache.clone();
    let content_type = match rep {
        Representation::Json => JSON,
        Representation::Csv => csv::CONTENT_TYPE,
    };
    let generation = serial_generation(state.clone(), serial.clone());
    let resp = cached_fresh(&cache, key, content_type, generation, || async move {
        let history = forecast::axis_history(
            &state.store,
            &serial,
            query.axis.as_deref(),
            query.term,
            query.from_us,
            query.to_us,
        )
        .await?;
        let points = &history.points;
        let body = match rep {
            Representation::Json => json_bytes(&json!({
                "serial": serial,
                "axis": history.axis,
                "coefficient": query.term.name(),
                "unit": query.term.unit(),
                "points": points_json(points),
                "method_version": method::METHOD_VERSION,
                "warnings": history_warnings(points),
            }))?,
            Representation::Csv => {
                bytes::Bytes::from(csv::history_csv(query.term, &history_points(points)))
            }
        };
        Ok(Fresh {
            generation: history.generation,
            body,
        })
    })
    .await?;
    Ok(negotiate::finish(resp, rep, &filename))
}

/// Says when a history holds frames of an older analysis method, so that
/// a series never mixes methods silently.
fn history_warnings(points: &[FramePoint]) -> Vec<String> {
    let mut old: Vec<i64> = points
        .iter()
        .filter(|p| method::is_outdated(p.method_version))
        .map(|p| p.run_id)
        .collect();
    old.sort_unstable();
    old.dedup();
    if old.is_empty() {
        return Vec::new();
    }
    let runs: Vec<String> = old.iter().map(i64::to_string).collect();
    let (noun, verb) = if runs.len() == 1 {
        ("run", "was")
    } else {
        ("runs", "were")
    };
    vec![format!(
        "{noun} {} {verb} analysed by an older method than version {}: \
         POST /v1/reanalyze-outdated analyses them again",
        runs.join(", "),
        method::METHOD_VERSION
    )]
}

/// `SERIAL_coefficients[_AXIS]_COEF.csv`.
fn history_filename(serial: &Serial, q: &HistoryQuery) -> String {
    let coef = q.term.name();
    let stem = match &q.axis {
        Some(a) => format!("{serial}_coefficients_{a}_{coef}"),
        None => format!("{serial}_coefficients_{coef}"),
    };
    csv::safe_filename(&stem)
}

fn history_points(points: &[FramePoint]) -> Vec<csv::HistoryPoint> {
    points
        .iter()
        .map(|p| csv::HistoryPoint {
            t: rfc3339(p.t_us),
            value: p.value,
            std_error: p.std_error,
            run_id: p.run_id,
            frame: p.frame,
        })
        .collect()
}

pub async fn forecast(
    State(state): State<AppState>,
    PathSerial(serial): PathSerial,
    RawQuery(raw): RawQuery,
) -> Result<Response, ApiError> {
    let query = ForecastQuery::parse(raw.as_deref())?;
    let key = format!("forecast/{serial}?{}", raw.as_deref().unwrap_or(""));
    let cache = state.cache.clone();
    let generation = serial_generation(state.clone(), serial.clone());
    cached_fresh(&cache, key, JSON, generation, || async move {
        let f = forecast::forecast_document(&state.store, &serial, &query).await?;
        let times = f.forecast_times_us();
        let step_s = f.step_us().map(|s| s as f64 / 1e6);
        let mut v = f.report;
        v["serial"] = json!(serial);
        v["axis"] = json!(f.axis);
        v["coefficient"] = json!(f.term.name());
        v["unit"] = json!(f.term.unit());
        v["series"] = json!(points_json(&f.points));
        // The first crossing's index counts points of the history, whose
        // forecast steps start at its length.
        if let Some(crossing) = v
            .get_mut("threshold")
            .and_then(|t| t.get_mut("first_crossing"))
        {
            for (index, time) in [("index", "t"), ("lo", "t_lo"), ("hi", "t_hi")] {
                let at = crossing[index]
                    .as_u64()
                    .and_then(|i| times.get((i as usize).checked_sub(f.points.len())?));
                crossing[time] = json!(at.copied().map(rfc3339));
            }
        }
        v["forecast_t"] = json!(times.into_iter().map(rfc3339).collect::<Vec<_>>());
        v["step_s"] = json!(step_s);
        Ok(Fresh {
            generation: f.generation,
            body: json_bytes(&v)?,
        })
    })
    .await
}

/// The generation of `serial`'s data, read when awaited (for
/// [`cached_fresh`]).
async fn serial_generation(state: AppState, serial: Serial) -> Result<u64, ApiError> {
    Ok(state.store.serial_generation(&serial).await?)
}

pub async fn reanalyze(
    State(state): State<AppState>,
    Path(serial): Path<String>,
    RawQuery(raw): RawQuery,
) -> Result<Response, ApiError> {
    let serial: Serial = serial.parse()?;
    let request = Reanalysis::parse(raw.as_deref())?;
    let batch =
        reanalysis::reanalyze(&state.store, &serial, &request, state.limits.queue()).await?;
    Ok(batch_response(&state, batch))
}

/// `POST /v1/reanalyze-outdated`: every run of any gyro that an older
/// analysis method produced, analysed again as one batch.
pub async fn reanalyze_outdated(
    State(state): State<AppState>,
    RawQuery(raw): RawQuery,
) -> Result<Response, ApiError> {
    let OutdatedReanalysis(request) = OutdatedReanalysis::parse(raw.as_deref())?;
    let batch =
        reanalysis::reanalyze_outdated(&state.store, &request, state.limits.queue()).await?;
    Ok(batch_response(&state, batch))
}

/// 202 with the batch and its jobs, or 200 with none when no run needed
/// analysing again.
fn batch_response(state: &AppState, batch: Option<(i64, Vec<JobRecord>)>) -> Response {
    let Some((batch, jobs)) = batch else {
        return Json(json!({"batch": null, "jobs": []})).into_response();
    };
    state.wake.notify_waiters();
    (
        StatusCode::ACCEPTED,
        [(header::LOCATION, format!("/v1/batches/{batch}"))],
        Json(json!({"batch": {"id": batch}, "jobs": jobs.iter().map(views::job).collect::<Vec<_>>()})),
    )
        .into_response()
}
