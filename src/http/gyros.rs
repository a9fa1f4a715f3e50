//! The gyro resources: the list, one gyro's latest state, its coefficient
//! history, an on-demand forecast, and reanalysis of all its runs.

use axum::Json;
use axum::extract::{Path, RawQuery, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde_json::{Value, json};

use super::cache::cached;
use super::negotiate::{self, Representation};
use super::params::{Query, check_serial, rfc3339};
use super::problem::ApiError;
use super::state::AppState;
use super::views;
use crate::export::csv;
use crate::fit::Term;
use crate::grey::{self, ForecastRequest};
use crate::job::JobParams;
use crate::storage::{FramePoint, Store};

pub async fn list(
    State(state): State<AppState>,
    RawQuery(raw): RawQuery,
) -> Result<Json<Value>, ApiError> {
    Query::parse(raw.as_deref(), &[])?;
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
    Path(serial): Path<String>,
) -> Result<Json<Value>, ApiError> {
    let serial = check_serial(&serial)?;
    let gyro = state
        .store
        .gyro(serial)
        .await?
        .ok_or_else(|| ApiError::NotFound(format!("no gyro {serial}")))?;
    let latest = state.store.latest_frames(serial).await?;
    let forecasts = state.store.forecasts_of(serial).await?;
    let axes: Vec<Value> = latest
        .iter()
        .map(|f| {
            let mut coefficients = serde_json::Map::new();
            let mut grades = serde_json::Map::new();
            for term in Term::ALL {
                coefficients.insert(term.name().into(), json!(f.values[term.index()]));
                let mut by_model = serde_json::Map::new();
                for fc in forecasts.iter().filter(|c| c.axis == f.axis && c.coefficient == term.name()) {
                    by_model.insert(
                        fc.model.clone(),
                        json!({"grade": fc.grade, "a": fc.a, "at_horizon": fc.at_horizon, "horizon": crate::worker::DEFAULT_HORIZON}),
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
        "units": units_json(),
    })))
}

fn units_json() -> Value {
    Value::Object(
        Term::ALL
            .iter()
            .map(|t| (t.name().to_string(), json!(t.unit())))
            .collect(),
    )
}

/// The axis named in the query, or the gyro's first axis.
/// The axis a history or forecast request is about: the `axis` parameter,
/// or the gyro's first axis; 404 for an unknown gyro or axis.
async fn resolve_axis(store: &Store, serial: &str, q: &Query) -> Result<String, ApiError> {
    let axes = store
        .gyro_axes(serial)
        .await?
        .ok_or_else(|| ApiError::NotFound(format!("no gyro {serial}")))?;
    match q.text("axis") {
        Some(a) if axes.iter().any(|x| x == a) => Ok(a.to_string()),
        Some(a) => Err(ApiError::NotFound(format!(
            "gyro {serial} has no axis {a:?}; its axes are {}",
            axes.join(", ")
        ))),
        None => axes
            .into_iter()
            .next()
            .ok_or_else(|| ApiError::NotFound(format!("gyro {serial} has no analysed frames yet"))),
    }
}

async fn known_gyro(store: &Store, serial: &str) -> Result<(), ApiError> {
    match store.gyro(serial).await? {
        Some(_) => Ok(()),
        None => Err(ApiError::NotFound(format!("no gyro {serial}"))),
    }
}

fn points_json(points: &[FramePoint]) -> Vec<Value> {
    points
        .iter()
        .map(|p| json!({"t": rfc3339(p.t_us), "value": p.value, "run_id": p.run_id, "frame": p.frame}))
        .collect()
}

pub async fn coefficients(
    State(state): State<AppState>,
    Path(serial): Path<String>,
    RawQuery(raw): RawQuery,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let rep = Representation::of(&headers);
    let key = format!(
        "coefficients/{serial}.{}?{}",
        rep.tag(),
        raw.as_deref().unwrap_or("")
    );
    let filename = history_filename(&serial, raw.as_deref());
    let generation = state.store.serial_generation(&serial);
    let cache = state.cache.clone();
    let content_type = match rep {
        Representation::Json => JSON,
        Representation::Csv => csv::CONTENT_TYPE,
    };
    let resp = cached(&cache, key, generation, content_type, || async move {
        let (term, points, body) = coefficients_data(&state, &serial, raw.as_deref()).await?;
        match rep {
            Representation::Json => json_bytes(&body),
            Representation::Csv => Ok(bytes::Bytes::from(csv::history_csv(
                term,
                &history_points(&points),
            ))),
        }
    })
    .await?;
    Ok(negotiate::finish(resp, rep, &filename))
}

/// `SERIAL_coefficients[_AXIS]_COEF.csv`, from the query as given.
fn history_filename(serial: &str, raw: Option<&str>) -> String {
    let mut axis = None;
    let mut coef = "N".to_string();
    for (k, v) in form_urlencoded::parse(raw.unwrap_or("").as_bytes()) {
        match k.as_ref() {
            "axis" => axis = Some(v.to_string()),
            "coef" => coef = v.to_string(),
            _ => {}
        }
    }
    let stem = match axis {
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
            run_id: p.run_id,
            frame: p.frame,
        })
        .collect()
}

/// The history's coefficient, points, and JSON answer.
async fn coefficients_data(
    state: &AppState,
    serial: &str,
    raw: Option<&str>,
) -> Result<(Term, Vec<FramePoint>, Value), ApiError> {
    let serial = check_serial(serial)?;
    let q = Query::parse(raw, &["axis", "coef", "from", "to"])?;
    let term = q.term()?;
    let from = q.time_us("from")?;
    let to = q.time_us("to")?;
    let axis = resolve_axis(&state.store, serial, &q).await?;
    let points = state.store.history(serial, &axis, term, from, to).await?;
    let body = json!({
        "serial": serial,
        "axis": axis,
        "coefficient": term.name(),
        "unit": term.unit(),
        "points": points_json(&points),
    });
    Ok((term, points, body))
}

pub(super) const JSON: &str = "application/json";

pub(super) fn json_bytes(v: &Value) -> Result<bytes::Bytes, ApiError> {
    serde_json::to_vec(v)
        .map(bytes::Bytes::from)
        .map_err(|_| ApiError::Internal)
}

pub async fn forecast(
    State(state): State<AppState>,
    Path(serial): Path<String>,
    RawQuery(raw): RawQuery,
) -> Result<Response, ApiError> {
    let key = format!("forecast/{serial}?{}", raw.as_deref().unwrap_or(""));
    let generation = state.store.serial_generation(&serial);
    let cache = state.cache.clone();
    cached(&cache, key, generation, JSON, || async move {
        json_bytes(&forecast_json(&state, &serial, raw.as_deref()).await?)
    })
    .await
}

/// A forecast request's parameters, its stored history and the report.
pub(super) struct Forecasted {
    pub axis: String,
    pub term: Term,
    pub horizon: usize,
    pub holdout: usize,
    pub points: Vec<FramePoint>,
    pub report: grey::ForecastReport,
}

/// Parses a forecast query (plus `extra` names the caller handles), reads
/// the history and runs the model off the async threads.
pub(super) async fn run_forecast(
    state: &AppState,
    serial: &str,
    raw: Option<&str>,
    extra: &[&str],
) -> Result<Forecasted, ApiError> {
    let mut allowed = vec!["axis", "coef", "model", "horizon", "holdout", "last"];
    allowed.extend_from_slice(extra);
    let q = Query::parse(raw, &allowed)?;
    let term = q.term()?;
    let model = q.model()?;
    let horizon = q.integer("horizon", 0, 1000)?.unwrap_or(30) as usize;
    let holdout = q.integer("holdout", 0, 100_000)?.unwrap_or(0) as usize;
    let last = q.integer("last", 4, 1_000_000)?;
    let axis = resolve_axis(&state.store, serial, &q).await?;
    let mut points = state.store.history(serial, &axis, term, None, None).await?;
    if let Some(last) = last {
        let keep = (last as usize).min(points.len());
        points.drain(..points.len() - keep);
    }
    let series: Vec<f64> = points.iter().map(|p| p.value).collect();
    let request = ForecastRequest {
        model,
        horizon,
        holdout,
        ..ForecastRequest::default()
    };
    let report = tokio::task::spawn_blocking(move || grey::forecast(&series, &request))
        .await
        .map_err(|_| ApiError::Internal)?
        .map_err(ApiError::from)?;
    Ok(Forecasted {
        axis,
        term,
        horizon,
        holdout,
        points,
        report,
    })
}

async fn forecast_json(
    state: &AppState,
    serial: &str,
    raw: Option<&str>,
) -> Result<Value, ApiError> {
    let serial = check_serial(serial)?;
    let Forecasted {
        axis,
        term,
        horizon,
        holdout,
        points,
        report,
    } = run_forecast(state, serial, raw, &[]).await?;
    let train = points.len() - holdout.min(points.len());
    let step_us = frame_spacing_us(&points[..train]);
    let last_t = train
        .checked_sub(1)
        .and_then(|i| points.get(i))
        .map(|p| p.t_us);
    let forecast_t: Vec<Value> = match (last_t, step_us) {
        (Some(t0), Some(step)) => (1..=horizon as i64)
            .map(|k| json!(rfc3339(t0 + k * step)))
            .collect(),
        _ => Vec::new(),
    };
    let mut v = serde_json::to_value(&report).map_err(|_| ApiError::Internal)?;
    v["serial"] = json!(serial);
    v["axis"] = json!(axis);
    v["coefficient"] = json!(term.name());
    v["unit"] = json!(term.unit());
    v["series"] = json!(points_json(&points));
    v["forecast_t"] = json!(forecast_t);
    v["step_s"] = json!(step_us.map(|s| s as f64 / 1e6));
    Ok(v)
}

/// The typical time between consecutive points: the median step.
fn frame_spacing_us(points: &[FramePoint]) -> Option<i64> {
    let mut steps: Vec<i64> = points
        .windows(2)
        .map(|w| w[1].t_us - w[0].t_us)
        .filter(|d| *d > 0)
        .collect();
    if steps.is_empty() {
        return None;
    }
    let mid = steps.len() / 2;
    Some(*steps.select_nth_unstable(mid).1)
}

pub async fn reanalyze(
    State(state): State<AppState>,
    Path(serial): Path<String>,
    RawQuery(raw): RawQuery,
) -> Result<Response, ApiError> {
    let serial = check_serial(&serial)?;
    let q = Query::parse(raw.as_deref(), &["frame_s", "step_s", "taus"])?;
    let frame_s = q.positive("frame_s")?;
    let step_s = q.positive("step_s")?;
    let taus = q
        .text("taus")
        .map(str::parse::<crate::allan::TauText>)
        .transpose()
        .map_err(|e| ApiError::param("taus", e.to_string()))?;
    known_gyro(&state.store, serial).await?;
    let runs = state.store.runs_of(serial).await?;
    if runs.is_empty() {
        return Err(ApiError::NotFound(format!("gyro {serial} has no runs")));
    }
    let mut jobs_params = Vec::with_capacity(runs.len());
    for r in &runs {
        let f = frame_s.unwrap_or(r.frame_s);
        crate::analysis::layout(
            r.n_samples as usize,
            r.sample_rate_hz,
            r.axes.len(),
            f,
            step_s,
        )
        .map_err(|e| match e {
            crate::analysis::AnalysisError::BadParameter { name, message } => {
                ApiError::BadData(format!("parameter {name}: run {}: {message}", r.id))
            }
            crate::analysis::AnalysisError::TooManyFrames(t) => {
                ApiError::param(t.name, format!("run {}: {t}", r.id))
            }
            crate::analysis::AnalysisError::StepBelowSample(s) => {
                ApiError::param("step_s", format!("run {}: {s}", r.id))
            }
            other => ApiError::BadData(format!("parameter frame_s: run {}: {other}", r.id)),
        })?;
        let params = JobParams {
            frame_s: f,
            step_s,
            taus: taus.clone(),
        };
        jobs_params.push((r.id, params));
    }
    let (batch, ids) = state
        .store
        .enqueue_batch(
            &jobs_params,
            state.limits.max_attempts,
            state.limits.max_queue,
        )
        .await??;
    let mut jobs = Vec::with_capacity(ids.len());
    for id in ids {
        if let Some(job) = state.store.job(id).await? {
            jobs.push(views::job(&job));
        }
    }
    state.wake.notify_waiters();
    Ok((
        StatusCode::ACCEPTED,
        [(header::LOCATION, format!("/v1/batches/{batch}"))],
        Json(json!({"batch": {"id": batch}, "jobs": jobs})),
    )
        .into_response())
}
