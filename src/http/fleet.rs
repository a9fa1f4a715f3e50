//! `GET /v1/fleet`: the fleet ranking of [`crate::service::fleet`], as
//! JSON or CSV.

use axum::Json;
use axum::extract::{RawQuery, State};
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};
use serde_json::{Value, json};

use super::negotiate::{self, Representation};
use super::problem::ApiError;
use super::query::EndpointQuery;
use super::state::AppState;
use crate::export::csv;
use crate::service::fleet::{self, FleetQuery, Ranked};

pub async fn fleet(
    State(state): State<AppState>,
    RawQuery(raw): RawQuery,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let rep = Representation::of(&headers);
    let q = FleetQuery::parse(raw.as_deref())?;
    let ranked = fleet::fleet(&state.store, &q).await?;
    let (term, model) = (q.term, q.model);
    let resp = match rep {
        Representation::Csv => {
            let lines: Vec<csv::FleetLine> = ranked.iter().map(line).collect();
            csv::fleet_csv(term, &lines).into_response()
        }
        Representation::Json => Json(json!({
        "coefficient": term.name(),
        "unit": term.unit(),
        "model": model.to_string(),
        "horizon": q.horizon,
        "threshold": q.threshold,
        "rows": ranked.iter().map(row_json).collect::<Vec<_>>(),
        }))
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

fn row_json(r: &Ranked) -> Value {
    json!({
        "serial": r.row.serial,
        "axis": r.row.axis,
        "latest": r.row.latest,
        "forecast_at_horizon": r.at_horizon,
        "grade": r.row.grade,
        "trend_a": r.row.a,
        "first_step_over_threshold": r.first_crossing,
        "risk": r.risk,
        "p_exceed": r.p_exceed,
        "chosen_model": r.row.chosen_model,
    })
}
