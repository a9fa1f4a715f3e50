//! `GET /v1/fleet`: one row per gyro and axis from the forecast cache,
//! ranked by risk: first the gyros whose forecast crosses the threshold
//! soonest, then by how far the forecast rises relative to the limit (or,
//! without a threshold, to the latest value).

use std::cmp::Ordering;

use axum::Json;
use axum::extract::{RawQuery, State};
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};
use serde_json::{Value, json};

use super::negotiate::{self, Representation};
use super::params::Query;
use super::problem::ApiError;
use super::state::AppState;
use crate::export::csv;
use crate::storage::FleetRow;
use crate::worker::CACHED_HORIZON;

pub async fn fleet(
    State(state): State<AppState>,
    RawQuery(raw): RawQuery,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let rep = Representation::of(&headers);
    let q = Query::parse(
        raw.as_deref(),
        &["coef", "axis", "horizon", "threshold", "model"],
    )?;
    let term = q.term()?;
    let horizon = q
        .integer("horizon", 1, CACHED_HORIZON as i64)?
        .unwrap_or(30) as usize;
    let threshold = q.number("threshold")?;
    let model = q.model()?;
    let rows = state
        .store
        .fleet(term.name(), &model.to_string(), q.text("axis"))
        .await?;
    let mut ranked: Vec<Ranked> = rows
        .into_iter()
        .filter_map(|r| Ranked::new(r, horizon, threshold))
        .collect();
    ranked.sort_by(Ranked::riskier_first);
    let resp = match rep {
        Representation::Csv => {
            let lines: Vec<csv::FleetLine> = ranked.iter().map(Ranked::line).collect();
            csv::fleet_csv(term, &lines).into_response()
        }
        Representation::Json => Json(json!({
        "coefficient": term.name(),
        "unit": term.unit(),
        "model": model.to_string(),
        "horizon": horizon,
        "threshold": threshold,
        "rows": ranked.iter().map(Ranked::json).collect::<Vec<_>>(),
        }))
        .into_response(),
    };
    let filename = csv::safe_filename(&format!("fleet_{}_{model}", term.name()));
    Ok(negotiate::finish(resp, rep, &filename))
}

struct Ranked {
    row: FleetRow,
    at_horizon: f64,
    first_crossing: Option<usize>,
    risk: f64,
}

impl Ranked {
    fn new(row: FleetRow, horizon: usize, threshold: Option<f64>) -> Option<Self> {
        let at_horizon = *row.path.get(horizon - 1)?;
        let first_crossing =
            threshold.and_then(|t| row.path.iter().position(|v| *v >= t).map(|i| i + 1));
        let reference = threshold.unwrap_or(row.latest);
        let risk = if reference.abs() > 0.0 {
            at_horizon / reference
        } else {
            0.0
        };
        Some(Ranked {
            row,
            at_horizon,
            first_crossing,
            risk,
        })
    }

    fn riskier_first(a: &Ranked, b: &Ranked) -> Ordering {
        let crossing = |r: &Ranked| r.first_crossing.unwrap_or(usize::MAX);
        crossing(a)
            .cmp(&crossing(b))
            .then_with(|| b.risk.total_cmp(&a.risk))
            .then_with(|| a.row.serial.cmp(&b.row.serial))
    }

    fn line(&self) -> csv::FleetLine {
        csv::FleetLine {
            serial: self.row.serial.clone(),
            axis: self.row.axis.clone(),
            latest: self.row.latest,
            forecast_at_horizon: self.at_horizon,
            grade: self.row.grade,
            trend_a: self.row.a,
            first_step_over_threshold: self.first_crossing.map(|i| i as i64),
            risk: self.risk,
        }
    }

    fn json(&self) -> Value {
        json!({
            "serial": self.row.serial,
            "axis": self.row.axis,
            "latest": self.row.latest,
            "forecast_at_horizon": self.at_horizon,
            "grade": self.row.grade,
            "trend_a": self.row.a,
            "first_step_over_threshold": self.first_crossing,
            "risk": self.risk,
        })
    }
}
