//! Per-frame coefficients: written with a job's result, read back as the
//! coefficient history of a serial across all its runs.

use sqlx::{Any, Row, Transaction};

use super::generations::{self, AtGeneration};
use super::{Store, StoreError};
use crate::fit::Term;
use sqlx::AssertSqlSafe;

/// One frame's coefficients on one axis, as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameRow {
    pub axis: String,
    pub frame_index: i64,
    pub start_s: f64,
    pub end_s: f64,
    /// Absolute time of the frame's centre.
    pub t_us: i64,
    /// Q, N, B, K, R in practical units; NaN (stored as NULL) for a term
    /// the frame did not resolve.
    pub values: [f64; 5],
    /// Their standard errors, same units; NaN (NULL) where there is none.
    pub std_errors: [f64; 5],
}

/// One point of a coefficient history.
#[derive(Debug, Clone, PartialEq)]
pub struct FramePoint {
    pub t_us: i64,
    pub value: f64,
    pub run_id: i64,
    pub frame: i64,
    /// The analysis method that produced the frame.
    pub method_version: u32,
    /// Standard error of `value`; `None` for frames stored without one.
    pub std_error: Option<f64>,
    /// Length of the frame, µs (its run's `frame_s`).
    pub frame_us: i64,
}

/// One history point as the query packs it: t_us, value and std_error
/// as exact text, run_id, frame index, method version, frame_us.
type HistoryRow = (i64, String, i64, i64, u32, Option<String>, i64);

/// The column holding `term`; a closed set, so never user text in SQL.
fn column(term: Term) -> &'static str {
    match term {
        Term::Q => "q",
        Term::N => "n",
        Term::B => "b",
        Term::K => "k",
        Term::R => "r",
    }
}

pub(super) async fn insert_frames(
    tx: &mut Transaction<'_, Any>,
    run_id: i64,
    frames: &[FrameRow],
    method_version: u32,
) -> Result<(), StoreError> {
    let stored = |v: f64| v.is_finite().then_some(v);
    for f in frames {
        sqlx::query(
            "INSERT INTO frames (run_id, axis, frame_index, start_s, end_s, t_us, q, n, b, k, r, method_version, \
                                 q_se, n_se, b_se, k_se, r_se) \
             VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, $16, $17)",
        )
        .bind(run_id)
        .bind(&f.axis)
        .bind(f.frame_index)
        .bind(f.start_s)
        .bind(f.end_s)
        .bind(f.t_us)
        .bind(stored(f.values[0]))
        .bind(stored(f.values[1]))
        .bind(stored(f.values[2]))
        .bind(stored(f.values[3]))
        .bind(stored(f.values[4]))
        .bind(i64::from(method_version))
        .bind(stored(f.std_errors[0]))
        .bind(stored(f.std_errors[1]))
        .bind(stored(f.std_errors[2]))
        .bind(stored(f.std_errors[3]))
        .bind(stored(f.std_errors[4]))
        .execute(&mut **tx)
        .await?;
    }
    Ok(())
}

impl Store {
    /// The history of one coefficient of one axis of a serial, from all its
    /// runs, ordered by time; `from_us`/`to_us` bound it inclusively.
    /// Frames that did not resolve the term are not points of it. Concurrent
    /// reads of one whole history share a query (the first reads after an
    /// upload: its history GET and its forecasts' at once). It comes with
    /// the generation of the serial's data it shows.
    pub async fn history(
        &self,
        serial: &str,
        axis: &str,
        term: Term,
        from_us: Option<i64>,
        to_us: Option<i64>,
    ) -> Result<AtGeneration<Vec<FramePoint>>, StoreError> {
        if from_us.is_some() || to_us.is_some() {
            return self.read_history(serial, axis, term, from_us, to_us).await;
        }
        let key = (serial.to_string(), axis.to_string(), term);
        (self.shared.histories)
            .read(&key, || self.read_history(serial, axis, term, None, None))
            .await
    }

    async fn read_history(
        &self,
        serial: &str,
        axis: &str,
        term: Term,
        from_us: Option<i64>,
        to_us: Option<i64>,
    ) -> Result<AtGeneration<Vec<FramePoint>>, StoreError> {
        let col = column(term);
        let db = self.backend;
        // One row holding the whole series: sqlx hands rows over one by one
        // between threads, which cost more than the query itself for long
        // histories. Values travel as exact text, so they round-trip.
        let point = db.json_array(&format!(
            "f.t_us, {}, f.run_id, f.frame_index, f.method_version, \
             CASE WHEN f.{col}_se IS NULL THEN NULL ELSE {} END, \
             CAST(round(r.frame_s * 1e6) AS BIGINT)",
            db.exact_real_text(&format!("f.{col}")),
            db.exact_real_text(&format!("f.{col}_se")),
        ));
        let before = self.generations.of(serial);
        let (packed, generation): (Option<String>, Option<i64>) =
            sqlx::query_as(AssertSqlSafe(format!(
                "SELECT {}, {} \
                 FROM frames f JOIN runs r ON r.id = f.run_id \
                 WHERE r.serial = $1 AND f.axis = $2 AND f.{col} IS NOT NULL AND ($3 IS NULL OR f.t_us >= $3) AND ($4 IS NULL OR f.t_us <= $4)",
                db.json_agg(&point, "f.t_us, f.run_id, f.frame_index"),
                generations::shared_sql(db, "$1")
            )))
            .bind(serial)
            .bind(axis)
            .bind(from_us)
            .bind(to_us)
            .fetch_one(&self.reads)
            .await?;
        let generation = self.read_generation(before, generation);
        let rows: Vec<HistoryRow> = serde_json::from_str(packed.as_deref().unwrap_or("[]"))
            .map_err(|e| StoreError::Corrupt(format!("history of {serial}/{axis}: {e}")))?;
        rows.into_iter()
            .map(
                |(t_us, value, run_id, frame, method_version, std_error, frame_us)| {
                    let number = |text: &str| {
                        text.parse::<f64>().map_err(|e| {
                            StoreError::Corrupt(format!(
                                "history of {serial}/{axis}: {text:?}: {e}"
                            ))
                        })
                    };
                    let value = number(&value)?;
                    let std_error = std_error.as_deref().map(number).transpose()?;
                    Ok(FramePoint {
                        t_us,
                        value,
                        run_id,
                        frame,
                        method_version,
                        std_error,
                        frame_us,
                    })
                },
            )
            .collect::<Result<_, _>>()
            .map(|value| AtGeneration { generation, value })
    }

    /// Axes that have frames for a serial: those of its analysed runs
    /// (a run's frames and its analysis are written in one transaction),
    /// read from the runs rather than from every frame.
    pub async fn axes_of(&self, serial: &str) -> Result<Vec<String>, StoreError> {
        Ok(sqlx::query_scalar(AssertSqlSafe(format!(
            "SELECT DISTINCT a.value FROM {} \
             WHERE r.serial = $1 AND r.analysis_json IS NOT NULL ORDER BY a.value",
            self.backend.run_axes()
        )))
        .bind(serial)
        .fetch_all(&self.reads)
        .await?)
    }

    /// `None` for an unknown serial, else the axes that have frames: the
    /// two lookups every history and forecast starts with, in one query,
    /// shared by concurrent readers of one serial; with the generation of
    /// the serial's data they show.
    pub async fn gyro_axes(
        &self,
        serial: &str,
    ) -> Result<AtGeneration<Option<Vec<String>>>, StoreError> {
        (self.shared.axes)
            .read(&serial.to_string(), || self.read_gyro_axes(serial))
            .await
    }

    async fn read_gyro_axes(
        &self,
        serial: &str,
    ) -> Result<AtGeneration<Option<Vec<String>>>, StoreError> {
        let before = self.generations.of(serial);
        let (known, packed, generation): (i64, Option<String>, Option<i64>) =
            sqlx::query_as(AssertSqlSafe(format!(
                "SELECT CAST(CASE WHEN EXISTS (SELECT 1 FROM gyros WHERE serial = $1) THEN 1 ELSE 0 END AS BIGINT), \
                   (SELECT {} FROM ( \
                     SELECT DISTINCT a.value FROM {} \
                     WHERE r.serial = $1 AND r.analysis_json IS NOT NULL) AS axes), \
                   {}",
                self.backend.json_agg("axes.value", "axes.value"),
                self.backend.run_axes(),
                generations::shared_sql(self.backend, "$1")
            )))
            .bind(serial)
            .fetch_one(&self.reads)
            .await?;
        let axes = (known != 0)
            .then(|| {
                serde_json::from_str(packed.as_deref().unwrap_or("[]"))
                    .map_err(|e| StoreError::Corrupt(format!("axes of {serial}: {e}")))
            })
            .transpose()?;
        Ok(AtGeneration {
            generation: self.read_generation(before, generation),
            value: axes,
        })
    }

    /// The latest frame of each axis of a serial.
    pub async fn latest_frames(&self, serial: &str) -> Result<Vec<FrameRow>, StoreError> {
        let rows = sqlx::query(
            "SELECT axis, frame_index, start_s, end_s, t_us, q, n, b, k, r, q_se, n_se, b_se, k_se, r_se FROM ( \
               SELECT f.*, ROW_NUMBER() OVER ( \
                 PARTITION BY f.axis ORDER BY f.t_us DESC, f.run_id DESC, f.frame_index DESC) AS pos \
               FROM frames f JOIN runs r ON r.id = f.run_id WHERE r.serial = $1) AS latest \
             WHERE pos = 1 ORDER BY axis",
        )
        .bind(serial)
        .fetch_all(&self.reads)
        .await?;
        rows.iter()
            .map(|r| {
                Ok(FrameRow {
                    axis: r.try_get("axis")?,
                    frame_index: r.try_get("frame_index")?,
                    start_s: r.try_get("start_s")?,
                    end_s: r.try_get("end_s")?,
                    t_us: r.try_get("t_us")?,
                    values: coefficient_columns(r, "")?,
                    std_errors: coefficient_columns(r, "_se")?,
                })
            })
            .collect()
    }
}

/// The five coefficient columns of a row (`suffix` "" for the values,
/// "_se" for their standard errors), NULL as NaN.
fn coefficient_columns(row: &sqlx::any::AnyRow, suffix: &str) -> Result<[f64; 5], StoreError> {
    let mut out = [f64::NAN; 5];
    for (v, term) in out.iter_mut().zip(Term::ALL) {
        let stored: Option<f64> = row.try_get(format!("{}{suffix}", column(term)).as_str())?;
        *v = stored.unwrap_or(f64::NAN);
    }
    Ok(out)
}
