//! Forecast reports computed when a gyro's history changes, one row per
//! (serial, axis, coefficient, model): the JSON document of the report and
//! the digest of the inputs it was computed from. The forecast service
//! writes them with the fleet's cached forecasts and reads one back for a
//! GET of a default forecast; it owns what the digest covers.

use sqlx::Row;

use super::{Store, StoreError};
use crate::fit::Term;
use crate::grey::Model;

/// A precomputed forecast report of one history.
#[derive(Debug, Clone, PartialEq)]
pub struct PrecomputedForecast {
    pub axis: String,
    pub coefficient: Term,
    pub model: Model,
    /// Digest of the history, request and method the report came from.
    pub inputs: String,
    /// The report as the forecast service serialised it.
    pub report: serde_json::Value,
}

impl Store {
    /// The precomputed report of one history and model, with the digest of
    /// its inputs; `None` when there is none.
    pub async fn forecast_report(
        &self,
        serial: &str,
        axis: &str,
        coefficient: Term,
        model: Model,
    ) -> Result<Option<(String, serde_json::Value)>, StoreError> {
        let row = sqlx::query(
            "SELECT inputs, report FROM forecast_reports \
             WHERE serial = $1 AND axis = $2 AND coefficient = $3 AND model = $4",
        )
        .bind(serial)
        .bind(axis)
        .bind(coefficient.name())
        .bind(model.to_string())
        .fetch_optional(&self.reads)
        .await?;
        let Some(row) = row else {
            return Ok(None);
        };
        let inputs: String = row.try_get("inputs")?;
        let text: String = row.try_get("report")?;
        let report = serde_json::from_str(&text)
            .map_err(|e| StoreError::Corrupt(format!("forecast_reports.report: {e}")))?;
        Ok(Some((inputs, report)))
    }

    /// Inserts `reports` of `serial` inside a transaction that has just
    /// deleted its old ones.
    pub(super) async fn insert_reports_in(
        tx: &mut sqlx::Transaction<'_, sqlx::Any>,
        serial: &str,
        reports: &[PrecomputedForecast],
    ) -> Result<(), StoreError> {
        sqlx::query("DELETE FROM forecast_reports WHERE serial = $1")
            .bind(serial)
            .execute(&mut **tx)
            .await?;
        for r in reports {
            let text = serde_json::to_string(&r.report)
                .map_err(|e| StoreError::Corrupt(format!("forecast report: {e}")))?;
            sqlx::query(
                "INSERT INTO forecast_reports (serial, axis, coefficient, model, inputs, report) \
                 VALUES ($1, $2, $3, $4, $5, $6)",
            )
            .bind(serial)
            .bind(&r.axis)
            .bind(r.coefficient.name())
            .bind(r.model.to_string())
            .bind(&r.inputs)
            .bind(text)
            .execute(&mut **tx)
            .await?;
        }
        Ok(())
    }
}
