//! `GET /v1/fleet`: the fleet ranking of [`crate::service::fleet`], as
//! JSON or CSV.

use axum::Json;
use axum::extract::{RawQuery, State};
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};
use serde::Serialize;

use super::negotiate::{self, Representation};
use super::problem::ApiError;
use super::query::EndpointQuery;
use super::state::AppState;
use crate::export::csv;
use crate::grey::Concrete;
use crate::service::fleet::{self, FleetQuery, Ranked};

pub async fn fleet(
    State(state): State<AppState>,
    RawQuery(raw): RawQuery,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let rep = Representation::of(&headers);
    let q = FleetQuery::parse(raw.as_deref())?;
    let ranked = fleet::fleet(&state.store, &state.fleet, &q).await?;
    let (term, model) = (q.term, q.model);
    let resp = match rep {
        Representation::Csv => {
            let lines: Vec<csv::FleetLine> = ranked.iter().map(line).collect();
            csv::fleet_csv(term, &lines).into_response()
        }
        Representation::Json => Json(Answer {
            coefficient: term.name(),
            unit: term.unit(),
            model: model.to_string(),
            horizon: q.horizon,
            threshold: q.threshold,
            rows: ranked.iter().map(RowJson::of).collect(),
        })
        .into_response(),
    };
    let filename = csv::safe_filename(&format!("fleet_{}_{model}", term.name()));
    Ok(negotiate::finish(resp, rep, &filename))
}

fn line(r: &Ranked) -> csv::FleetLine {
    csv::FleetLine {
        serial: r.row.serial.clone(),
        axis: r.row.axis.clone(),
        latest: r.row.latest,
        forecast_at_horizon: r.at_horizon,
        grade: r.row.grade,
        trend_a: r.row.a,
        first_step_over_threshold: r.first_crossing.map(|i| i as i64),
        risk: r.risk,
        p_exceed: r.p_exceed,
        chosen_model: r.row.chosen_model.map(|m| m.to_string()),
    }
}

/// The JSON answer, serialised straight from the ranking (a fleet answer
/// has one row per gyro axis, 30 000 at 10 000 gyros).
#[derive(Serialize)]
struct Answer<'a> {
    coefficient: &'static str,
    unit: &'static str,
    model: String,
    horizon: usize,
    threshold: Option<f64>,
    rows: Vec<RowJson<'a>>,
}

#[derive(Serialize)]
struct RowJson<'a> {
    serial: &'a str,
    axis: &'a str,
    latest: f64,
    forecast_at_horizon: f64,
    grade: Option<i64>,
    trend_a: Option<f64>,
    first_step_over_threshold: Option<usize>,
    risk: f64,
    p_exceed: Option<f64>,
    chosen_model: Option<Concrete>,
}

impl<'a> RowJson<'a> {
    fn of(r: &'a Ranked) -> Self {
        RowJson {
            serial: &r.row.serial,
            axis: &r.row.axis,
            latest: r.row.latest,
            forecast_at_horizon: r.at_horizon,
            grade: r.row.grade,
            trend_a: r.row.a,
            first_step_over_threshold: r.first_crossing,
            risk: r.risk,
            p_exceed: r.p_exceed,
            chosen_model: r.row.chosen_model,
        }
    }
}
