//! Durable webhook deliveries: a delivery is created in the transaction
//! that makes its job final ([`enqueue_delivery`]), picked when due (the
//! sender says which deliveries and targets it is busy with, so those are
//! passed over), and every attempt is recorded with its outcome, its class
//! and the next retry. Also the deployment's webhook secret, kept in
//! `settings`.

use sqlx::{Any, Row, Transaction};

use super::records::error_of;
use super::{Backend, Store, StoreError, now_us};
use crate::analysis::StoredReport;
use crate::job::JobStatus;
use crate::webhook::{self, JobOutcome};
use sqlx::AssertSqlSafe;

/// A delivery waiting to be sent.
#[derive(Debug, Clone)]
pub struct DueDelivery {
    pub id: i64,
    pub delivery_id: String,
    pub url: String,
    /// `host:port` of the URL ([`webhook::target_of`]).
    pub target: String,
    pub event: String,
    pub body: String,
    /// Attempts made so far.
    pub attempts: i64,
}

/// One attempt at a delivery.
#[derive(Debug, Clone, PartialEq)]
pub struct DeliveryAttempt {
    pub at_us: i64,
    pub http_status: Option<i64>,
    /// `webhook::class`: "2xx" ... "5xx", "timeout", "connect", ...
    pub class: String,
    pub error: Option<String>,
    pub duration_ms: i64,
}

/// A job's callback as `GET /v1/jobs/{id}` shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct CallbackRecord {
    pub url: String,
    /// pending, delivered or failed (pending also before the job ends).
    pub state: String,
    pub delivery_id: Option<String>,
    pub attempts: Vec<DeliveryAttempt>,
}

/// How an attempt ended, to be recorded.
#[derive(Debug, Clone)]
pub struct AttemptOutcome {
    pub at_us: i64,
    pub http_status: Option<u16>,
    /// `webhook::class` of the outcome.
    pub class: &'static str,
    pub error: Option<String>,
    pub duration_ms: i64,
    /// The receiver took it (any 2xx).
    pub delivered: bool,
    /// When to try again; `None` with `delivered` false gives up.
    pub retry_at_us: Option<i64>,
}

const SECRET_SETTING: &str = "webhook_secret";

/// `at_us, http_status, error, duration_ms, class` of `delivery_attempts`.
type AttemptRow = (i64, Option<i64>, Option<String>, i64, Option<String>);

/// Creates the `job.finished` delivery of `job_id` if the job is final and
/// has a callback URL (once per job). Call inside the transaction that
/// made the job final.
pub(super) async fn enqueue_delivery(
    tx: &mut Transaction<'_, Any>,
    job_id: i64,
) -> Result<(), StoreError> {
    let row = sqlx::query(
        "SELECT j.id, j.run_id, r.serial, j.status, j.attempts, j.error_json, j.finished_us, \
         j.callback_url, r.analysis_json FROM jobs j JOIN runs r ON r.id = j.run_id WHERE j.id = $1",
    )
    .bind(job_id)
    .fetch_optional(&mut **tx)
    .await?;
    let Some(row) = row else { return Ok(()) };
    let Some(url) = row.try_get::<Option<String>, _>("callback_url")? else {
        return Ok(());
    };
    let status: String = row.try_get("status")?;
    let status = JobStatus::parse(&status)
        .ok_or_else(|| StoreError::Corrupt(format!("jobs.status {status:?}")))?;
    if !status.is_final() {
        return Ok(());
    }
    let serial: String = row.try_get("serial")?;
    let error = row
        .try_get::<Option<String>, _>("error_json")?
        .map(|e| error_of(&e))
        .transpose()?;
    // A stored analysis always reads back; if it did not, the delivery
    // still goes out, without its summary.
    let analysis = row
        .try_get::<Option<String>, _>("analysis_json")?
        .and_then(|a| StoredReport::from_json(&a).ok());
    let body = webhook::build_payload(&JobOutcome {
        job_id,
        run_id: row.try_get("run_id")?,
        serial: &serial,
        status,
        attempts: row.try_get("attempts")?,
        error: error.as_ref(),
        finished_us: row.try_get("finished_us")?,
        analysis: analysis.as_ref(),
    });
    let now = now_us();
    let delivery_id = new_delivery_id(job_id, now);
    let target = target_of_text(&url);
    sqlx::query(
        "INSERT INTO deliveries (delivery_id, job_id, url, event, body, state, next_attempt_us, created_us, target) \
         VALUES ($1, $2, $3, $4, $5, 'pending', $6, $6, $7) ON CONFLICT(job_id, event) DO NOTHING",
    )
    .bind(delivery_id)
    .bind(job_id)
    .bind(url)
    .bind(webhook::EVENT_JOB_FINISHED)
    .bind(body)
    .bind(now)
    .bind(target)
    .execute(&mut **tx)
    .await?;
    Ok(())
}

/// The target of a stored URL; a URL that does not parse (it was checked
/// at upload) gets its own text, so it still has a target of its own.
fn target_of_text(url: &str) -> String {
    url::Url::parse(url)
        .map(|u| webhook::target_of(&u))
        .unwrap_or_else(|_| url.to_string())
}

/// The class of an attempt recorded before classes were kept.
fn legacy_class(http_status: Option<i64>) -> String {
    match http_status.and_then(|s| u16::try_from(s).ok()) {
        Some(s) => webhook::class::of_status(s).to_string(),
        None => webhook::class::ERROR.to_string(),
    }
}

/// Which pending deliveries [`Store::due_deliveries`] and
/// [`Store::next_due_us`] pass over: those being sent, and those to
/// targets that have as many in flight as they may.
#[derive(Debug, Clone, Default)]
pub struct BusyDeliveries {
    pub ids: Vec<i64>,
    pub targets: Vec<String>,
}

impl BusyDeliveries {
    fn json(&self) -> (String, String) {
        (
            serde_json::to_string(&self.ids).unwrap_or_else(|_| "[]".into()),
            serde_json::to_string(&self.targets).unwrap_or_else(|_| "[]".into()),
        )
    }
}

/// The condition "pending and not busy", with the ids and targets of
/// [`BusyDeliveries`] bound as two JSON arrays (so the statement is the
/// same whatever their size) at the placeholders `ids` and `targets`.
fn pending_not_busy(backend: Backend, ids: &str, targets: &str) -> String {
    format!(
        "state = 'pending' AND id NOT IN ({}) AND (target IS NULL OR target NOT IN ({}))",
        backend.json_integers(ids),
        backend.json_strings(targets)
    )
}

/// `d<job>-<random hex>`: unique, and the same on every retry.
fn new_delivery_id(job_id: i64, now: i64) -> String {
    use rand::TryRng;
    let mut bytes = [0u8; 8];
    let random = match rand::rngs::SysRng.try_fill_bytes(&mut bytes) {
        Ok(()) => bytes.iter().map(|b| format!("{b:02x}")).collect::<String>(),
        Err(_) => format!("{now:x}"),
    };
    format!("d{job_id}-{random}")
}

impl Store {
    /// Claims up to `limit` pending deliveries due by `now_us` for `owner`
    /// until `lease_until_us`, oldest due first, passing over the `busy`
    /// ones and those another node holds. Several nodes may send
    /// deliveries at once (PostgreSQL); each attempt is then made by the
    /// one that claimed it. A lease that runs out (its node died before
    /// recording the attempt) frees the delivery again.
    pub async fn claim_deliveries(
        &self,
        owner: &str,
        now_us: i64,
        lease_until_us: i64,
        limit: i64,
        busy: &BusyDeliveries,
    ) -> Result<Vec<DueDelivery>, StoreError> {
        let (ids, targets) = busy.json();
        let skip_locked = match self.backend {
            Backend::Sqlite => "",
            Backend::Postgres => " FOR UPDATE SKIP LOCKED",
        };
        let rows = sqlx::query(AssertSqlSafe(format!(
            "UPDATE deliveries SET lease_owner = $5, lease_until_us = $6 WHERE id IN ( \
               SELECT id FROM deliveries WHERE {} AND next_attempt_us <= $1 \
               AND (lease_until_us IS NULL OR lease_until_us < $1) \
               ORDER BY next_attempt_us, id LIMIT $4{skip_locked}) \
             RETURNING id, delivery_id, url, target, event, body, attempts, next_attempt_us",
            pending_not_busy(self.backend, "$2", "$3")
        )))
        .bind(now_us)
        .bind(ids)
        .bind(targets)
        .bind(limit)
        .bind(owner)
        .bind(lease_until_us)
        .fetch_all(&self.pool)
        .await?;
        let mut due = rows
            .iter()
            .map(|r| {
                let url: String = r.try_get("url")?;
                let target = r
                    .try_get::<Option<String>, _>("target")?
                    .unwrap_or_else(|| target_of_text(&url));
                let next: i64 = r.try_get("next_attempt_us")?;
                Ok((
                    next,
                    DueDelivery {
                        id: r.try_get("id")?,
                        delivery_id: r.try_get("delivery_id")?,
                        url,
                        target,
                        event: r.try_get("event")?,
                        body: r.try_get("body")?,
                        attempts: r.try_get("attempts")?,
                    },
                ))
            })
            .collect::<Result<Vec<_>, StoreError>>()?;
        // RETURNING keeps no order.
        due.sort_by_key(|(next, d)| (*next, d.id));
        Ok(due.into_iter().map(|(_, d)| d).collect())
    }

    /// Hands back `owner`'s claimed deliveries unsent: all of them
    /// (shutdown), or the one `only` (claimed, then passed over).
    pub async fn release_deliveries(
        &self,
        owner: &str,
        only: Option<i64>,
    ) -> Result<u64, StoreError> {
        let done = sqlx::query(
            "UPDATE deliveries SET lease_owner = NULL, lease_until_us = NULL \
             WHERE lease_owner = $1 AND state = 'pending' AND ($2 IS NULL OR id = $2)",
        )
        .bind(owner)
        .bind(only)
        .execute(&self.pool)
        .await?;
        Ok(done.rows_affected())
    }

    /// When the next pending delivery not `busy` is due, microseconds.
    pub async fn next_due_us(&self, busy: &BusyDeliveries) -> Result<Option<i64>, StoreError> {
        let (ids, targets) = busy.json();
        Ok(sqlx::query_scalar(AssertSqlSafe(format!(
            "SELECT MIN(CASE WHEN lease_until_us > next_attempt_us THEN lease_until_us \
             ELSE next_attempt_us END) FROM deliveries WHERE {}",
            pending_not_busy(self.backend, "$1", "$2")
        )))
        .bind(ids)
        .bind(targets)
        .fetch_one(&self.reads)
        .await?)
    }

    /// Fills in the target of pending deliveries stored before targets
    /// were kept; returns how many.
    pub async fn fill_delivery_targets(&self) -> Result<u64, StoreError> {
        let rows: Vec<(i64, String)> = sqlx::query_as(
            "SELECT id, url FROM deliveries WHERE state = 'pending' AND target IS NULL",
        )
        .fetch_all(&self.pool)
        .await?;
        let mut tx = self.pool.begin().await?;
        for (id, url) in &rows {
            sqlx::query("UPDATE deliveries SET target = $1 WHERE id = $2")
                .bind(target_of_text(url))
                .bind(id)
                .execute(&mut *tx)
                .await?;
        }
        tx.commit().await?;
        Ok(rows.len() as u64)
    }

    /// Records one attempt and the delivery's new state, in one transaction.
    pub async fn record_attempt(
        &self,
        delivery: i64,
        outcome: &AttemptOutcome,
    ) -> Result<(), StoreError> {
        let mut tx = self.pool.begin().await?;
        let attempt: i64 = sqlx::query_scalar(
            "UPDATE deliveries SET attempts = attempts + 1 WHERE id = $1 RETURNING attempts",
        )
        .bind(delivery)
        .fetch_one(&mut *tx)
        .await?;
        sqlx::query(
            "INSERT INTO delivery_attempts (delivery_id, attempt, at_us, http_status, error, duration_ms, class) \
             VALUES ($1, $2, $3, $4, $5, $6, $7)",
        )
        .bind(delivery)
        .bind(attempt)
        .bind(outcome.at_us)
        .bind(outcome.http_status.map(i64::from))
        .bind(&outcome.error)
        .bind(outcome.duration_ms)
        .bind(outcome.class)
        .execute(&mut *tx)
        .await?;
        let (state, next, finished) = match (outcome.delivered, outcome.retry_at_us) {
            (true, _) => ("delivered", None, Some(now_us())),
            (false, Some(at)) => ("pending", Some(at), None),
            (false, None) => ("failed", None, Some(now_us())),
        };
        sqlx::query(
            "UPDATE deliveries SET state = $1, next_attempt_us = COALESCE($2, next_attempt_us), \
             finished_us = $3, lease_owner = NULL, lease_until_us = NULL WHERE id = $4",
        )
        .bind(state)
        .bind(next)
        .bind(finished)
        .bind(delivery)
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(())
    }

    /// The callback of a job: `None` when it has no URL.
    pub async fn job_callback(&self, job_id: i64) -> Result<Option<CallbackRecord>, StoreError> {
        let url: Option<Option<String>> =
            sqlx::query_scalar("SELECT callback_url FROM jobs WHERE id = $1")
                .bind(job_id)
                .fetch_optional(&self.reads)
                .await?;
        let Some(url) = url.flatten() else {
            return Ok(None);
        };
        let delivery: Option<(i64, String, String)> = sqlx::query_as(
            "SELECT id, delivery_id, state FROM deliveries WHERE job_id = $1 ORDER BY id DESC LIMIT 1",
        )
        .bind(job_id)
        .fetch_optional(&self.reads)
        .await?;
        let Some((id, delivery_id, state)) = delivery else {
            return Ok(Some(CallbackRecord {
                url,
                state: "pending".into(),
                delivery_id: None,
                attempts: Vec::new(),
            }));
        };
        let attempts: Vec<AttemptRow> = sqlx::query_as(
            "SELECT at_us, http_status, error, duration_ms, class FROM delivery_attempts \
             WHERE delivery_id = $1 ORDER BY attempt",
        )
        .bind(id)
        .fetch_all(&self.reads)
        .await?;
        Ok(Some(CallbackRecord {
            url,
            state,
            delivery_id: Some(delivery_id),
            attempts: attempts
                .into_iter()
                .map(
                    |(at_us, http_status, error, duration_ms, class)| DeliveryAttempt {
                        at_us,
                        http_status,
                        class: class.unwrap_or_else(|| legacy_class(http_status)),
                        error,
                        duration_ms,
                    },
                )
                .collect(),
        }))
    }

    /// The stored webhook secret, generated and kept on first use so it
    /// survives restarts.
    pub async fn webhook_secret(&self) -> Result<String, StoreError> {
        if let Some(s) = self.stored_webhook_secret().await? {
            return Ok(s);
        }
        let fresh = webhook::generate_secret(|b| {
            use rand::TryRng;
            rand::rngs::SysRng.try_fill_bytes(b).is_ok()
        })
        .ok_or_else(|| StoreError::Corrupt("no randomness for a webhook secret".into()))?;
        sqlx::query(
            "INSERT INTO settings (name, value) VALUES ($1, $2) ON CONFLICT(name) DO NOTHING",
        )
        .bind(SECRET_SETTING)
        .bind(&fresh)
        .execute(&self.pool)
        .await?;
        self.stored_webhook_secret()
            .await?
            .ok_or_else(|| StoreError::Corrupt("webhook secret vanished".into()))
    }

    /// The stored webhook secret, if one was generated.
    pub async fn stored_webhook_secret(&self) -> Result<Option<String>, StoreError> {
        Ok(
            sqlx::query_scalar("SELECT value FROM settings WHERE name = $1")
                .bind(SECRET_SETTING)
                .fetch_optional(&self.reads)
                .await?,
        )
    }
}
