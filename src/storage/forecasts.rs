//! Cached forecasts per (serial, axis, coefficient, model), refreshed after
//! every job, so the fleet view reads one small table; and the gyro list.

use sqlx::Row;
use sqlx::any::AnyRow;

use super::PrecomputedForecast;
use super::records::GyroRecord;
use super::{Store, StoreError, now_us};
use crate::fit::Term;
use crate::grey::{Concrete, Model};
use sqlx::AssertSqlSafe;

/// A forecast as cached: its summary and the forecast path.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredForecast {
    pub serial: String,
    pub axis: String,
    pub coefficient: Term,
    pub model: Model,
    /// The latest measured value of the series.
    pub latest: f64,
    /// The forecast `grey::DEFAULT_HORIZON` steps ahead.
    pub at_horizon: Option<f64>,
    /// Development coefficient of the GM(1,1) (negative: growing).
    pub a: Option<f64>,
    pub grade: Option<i64>,
    /// Steps in `path`.
    pub horizon: i64,
    /// The forecast, one value per step ahead.
    pub path: Vec<f64>,
    /// Its standard deviation at each step (the prediction intervals'
    /// basis); `None` for rows cached before it was kept.
    pub path_sd: Option<Vec<f64>>,
    /// The model that made `path` (for `model=auto`, the one it chose);
    /// `None` for rows cached before it was kept.
    pub chosen_model: Option<Concrete>,
}

/// One gyro's row of the fleet view, before ranking.
pub type FleetRow = StoredForecast;

impl Store {
    /// Replaces every cached forecast of a serial in one transaction, and
    /// removes its precomputed reports.
    pub async fn replace_forecasts(
        &self,
        serial: &str,
        forecasts: &[StoredForecast],
    ) -> Result<(), StoreError> {
        self.replace_cached(serial, forecasts, &[]).await
    }

    /// Replaces every cached forecast and precomputed report of a serial
    /// in one transaction.
    pub async fn replace_cached(
        &self,
        serial: &str,
        forecasts: &[StoredForecast],
        reports: &[PrecomputedForecast],
    ) -> Result<(), StoreError> {
        let mut tx = self.pool.begin().await?;
        Store::insert_reports_in(&mut tx, serial, reports).await?;
        sqlx::query("DELETE FROM forecasts WHERE serial = $1")
            .bind(serial)
            .execute(&mut *tx)
            .await?;
        let now = now_us();
        for f in forecasts {
            sqlx::query(
                "INSERT INTO forecasts (serial, axis, coefficient, model, latest, at_horizon, a, grade, horizon, \
                 path, updated_us, path_sd, chosen_model) \
                 VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13)",
            )
            .bind(&f.serial)
            .bind(&f.axis)
            .bind(f.coefficient.name())
            .bind(f.model.to_string())
            .bind(f.latest)
            .bind(f.at_horizon)
            .bind(f.a)
            .bind(f.grade)
            .bind(f.horizon)
            .bind(le_bytes(&f.path))
            .bind(now)
            .bind(f.path_sd.as_deref().map(le_bytes))
            .bind(f.chosen_model.map(|m| m.to_string()))
            .execute(&mut *tx)
            .await?;
        }
        // The fleet view's copies and `/v1/gyros` read these rows: they go
        // stale with the serial's generation.
        self.bump_generation_in(&mut tx, serial).await?;
        tx.commit().await?;
        self.bump_generation(serial);
        Ok(())
    }

    /// Cached forecasts of one coefficient and model across the fleet.
    pub async fn fleet(
        &self,
        coefficient: Term,
        model: Model,
    ) -> Result<Vec<FleetRow>, StoreError> {
        let rows = sqlx::query(AssertSqlSafe(format!(
            "SELECT {FLEET_COLUMNS} FROM forecasts \
             WHERE coefficient = $1 AND model = $2"
        )))
        .bind(coefficient.name())
        .bind(model.to_string())
        .fetch_all(&self.reads)
        .await?;
        rows.iter().map(forecast_from_row).collect()
    }

    /// The cached forecasts of one coefficient and model of just these
    /// serials (every axis): what the fleet view's copy reloads after they
    /// changed.
    pub async fn fleet_of_serials(
        &self,
        coefficient: Term,
        model: Model,
        serials: &[String],
    ) -> Result<Vec<FleetRow>, StoreError> {
        let list =
            serde_json::to_string(serials).map_err(|e| StoreError::Corrupt(e.to_string()))?;
        let rows = sqlx::query(AssertSqlSafe(format!(
            // `coefficient || ''` keeps SQLite's planner on the primary key
            // (serial first): the fleet index on (coefficient, model) would
            // read every row of the coefficient to find a few serials.
            "SELECT {FLEET_COLUMNS} FROM forecasts \
             WHERE serial IN ({}) AND coefficient || '' = $1 AND model = $2",
            self.backend.json_strings("$3")
        )))
        .bind(coefficient.name())
        .bind(model.to_string())
        .bind(list)
        .fetch_all(&self.reads)
        .await?;
        rows.iter().map(forecast_from_row).collect()
    }

    /// Every gyro with its run count and latest run start.
    pub async fn gyros(&self) -> Result<Vec<GyroRecord>, StoreError> {
        self.gyros_matching(None).await
    }

    pub async fn gyro(&self, serial: &str) -> Result<Option<GyroRecord>, StoreError> {
        Ok(self.gyros_matching(Some(serial)).await?.into_iter().next())
    }

    async fn gyros_matching(&self, serial: Option<&str>) -> Result<Vec<GyroRecord>, StoreError> {
        let rows = sqlx::query(
            "SELECT g.serial, g.created_us, COUNT(r.id) AS runs, MAX(r.started_us) AS last_started_us \
             FROM gyros g LEFT JOIN runs r ON r.serial = g.serial WHERE ($1 IS NULL OR g.serial = $1) \
             GROUP BY g.serial ORDER BY g.serial",
        )
        .bind(serial)
        .fetch_all(&self.reads)
        .await?;
        rows.iter()
            .map(|r| {
                Ok(GyroRecord {
                    serial: r.try_get("serial")?,
                    created_us: r.try_get("created_us")?,
                    runs: r.try_get("runs")?,
                    last_started_us: r.try_get("last_started_us")?,
                })
            })
            .collect()
    }

    /// Cached forecasts of one serial (every axis, coefficient and model).
    pub async fn forecasts_of(&self, serial: &str) -> Result<Vec<FleetRow>, StoreError> {
        let rows = sqlx::query(AssertSqlSafe(format!(
            "SELECT {FLEET_COLUMNS} FROM forecasts WHERE serial = $1 ORDER BY axis, coefficient, model"
        )))
        .bind(serial)
        .fetch_all(&self.reads)
        .await?;
        rows.iter().map(forecast_from_row).collect()
    }
}

const FLEET_COLUMNS: &str = "serial, axis, coefficient, model, latest, at_horizon, a, grade, horizon, path, path_sd, \
     chosen_model";

fn le_bytes(values: &[f64]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

fn from_le_bytes(bytes: &[u8]) -> Vec<f64> {
    bytes
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]))
        .collect()
}

/// A text column of `forecasts` read back as the type it was written from.
fn parsed<T: std::str::FromStr>(r: &AnyRow, column: &str) -> Result<T, StoreError> {
    let text: String = r.try_get(column)?;
    text.parse()
        .map_err(|_| StoreError::Corrupt(format!("forecasts.{column} {text:?}")))
}

fn forecast_from_row(r: &AnyRow) -> Result<FleetRow, StoreError> {
    let chosen: Option<String> = r.try_get("chosen_model")?;
    let chosen_model = chosen
        .map(|text| {
            text.parse::<Model>()
                .ok()
                .and_then(Model::concrete)
                .ok_or_else(|| StoreError::Corrupt(format!("forecasts.chosen_model {text:?}")))
        })
        .transpose()?;
    let path: Vec<u8> = r.try_get("path")?;
    let path_sd: Option<Vec<u8>> = r.try_get("path_sd")?;
    Ok(FleetRow {
        serial: r.try_get("serial")?,
        axis: r.try_get("axis")?,
        coefficient: parsed(r, "coefficient")?,
        model: parsed(r, "model")?,
        latest: r.try_get("latest")?,
        at_horizon: r.try_get("at_horizon")?,
        a: r.try_get("a")?,
        grade: r.try_get("grade")?,
        horizon: r.try_get("horizon")?,
        path: from_le_bytes(&path),
        path_sd: path_sd.as_deref().map(from_le_bytes),
        chosen_model,
    })
}
