//! `POST /v1/gyros/{serial}/runs`: a recording (CSV, raw binary, or a
//! multipart batch of them) is streamed through the parser off the async
//! threads, validated completely, and only then stored with its job in one
//! transaction. A rejected upload leaves nothing behind. An optional
//! `callback_url` is kept with every new job of the upload (LIMS webhook).

use axum::body::Body;
use axum::extract::{FromRequest, Multipart, Path, RawQuery, Request, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use bytes::Bytes;
use http_body_util::BodyExt;
use serde_json::json;
use sha2::{Digest, Sha256};
use tokio::sync::mpsc;

use super::body::{DRAIN_BYTES, drain, media_type};
use super::params::{Query, check_serial};
use super::problem::ApiError;
use super::state::AppState;
use super::views;
use crate::analysis;
use crate::job::JobParams;
use crate::recording::{Format, InputKind, Parser, Recording, RecordingOptions, Unit};
use crate::storage::{NewRun, UploadOutcome, encode_samples, now_us};

const PARAMS: &[&str] = &[
    "sample_rate_hz",
    "input",
    "unit",
    "format",
    "axes",
    "scale",
    "frame_s",
    "started_at",
    "label",
    "callback_url",
];
const MAX_LABEL_CHARS: usize = 200;

/// Everything the query string says about an upload.
#[derive(Debug, Clone)]
struct UploadSpec {
    sample_rate_hz: f64,
    kind: InputKind,
    unit: Unit,
    format: Option<Format>,
    axes: usize,
    scale: f64,
    frame_s: f64,
    started_us: i64,
    label: Option<String>,
    /// LIMS webhook: where the job's result is POSTed when it ends.
    callback_url: Option<String>,
}

impl UploadSpec {
    fn from_query(q: &Query) -> Result<Self, ApiError> {
        let sample_rate_hz = q
            .positive("sample_rate_hz")?
            .ok_or_else(|| ApiError::param("sample_rate_hz", "is required (Hz)"))?;
        let kind: InputKind = q.required("input")?.parse()?;
        let unit: Unit = q.required("unit")?.parse()?;
        crate::recording::units::check_unit_for_kind(kind, unit)?;
        let format = q.text("format").map(str::parse::<Format>).transpose()?;
        let axes = q.integer("axes", 1, 64)?.unwrap_or(1) as usize;
        let scale = q.number("scale")?.unwrap_or(1.0);
        if scale == 0.0 {
            return Err(ApiError::param("scale", "must not be zero"));
        }
        let frame_s = q.positive("frame_s")?.unwrap_or(analysis::DEFAULT_FRAME_S);
        let started_us = q.time_us("started_at")?.unwrap_or_else(now_us);
        let label = q.text("label").map(str::to_string);
        if let Some(l) = &label
            && (l.chars().count() > MAX_LABEL_CHARS
                || crate::safe_text::first_forbidden(l).is_some())
        {
            return Err(ApiError::param(
                "label",
                format!(
                    "at most {MAX_LABEL_CHARS} characters of printable text \
                     (no control or bidirectional characters)"
                ),
            ));
        }
        let callback_url = q
            .text("callback_url")
            .map(|u| {
                crate::webhook::validate_callback_url(u)
                    .map(|_| u.to_string())
                    .map_err(|e| ApiError::param("callback_url", e.to_string()))
            })
            .transpose()?;
        Ok(UploadSpec {
            callback_url,
            sample_rate_hz,
            kind,
            unit,
            format,
            axes,
            scale,
            frame_s,
            started_us,
            label,
        })
    }

    /// The format, reconciled with the body's content type.
    fn format_for(&self, content_type: &str) -> Result<Format, ApiError> {
        match (content_type, self.format) {
            ("text/csv", None | Some(Format::Csv)) => Ok(Format::Csv),
            ("text/csv", Some(other)) => Err(ApiError::BadData(format!(
                "parameter format: {other} does not fit content type text/csv; send binary as application/octet-stream"
            ))),
            ("application/octet-stream", Some(f)) => Ok(f),
            ("application/octet-stream", None) => Err(ApiError::BadData(
                "parameter format: is required for application/octet-stream: f64le, f32le or i32le"
                    .into(),
            )),
            (other, _) => Err(ApiError::UnsupportedMediaType(other.to_string())),
        }
    }

    /// The canonical text of the parameters that change what is stored,
    /// hashed together with the body for deduplication.
    fn canonical(&self, format: Format) -> String {
        format!(
            "sample_rate_hz={};input={};unit={};format={};axes={};scale={};frame_s={}",
            self.sample_rate_hz, self.kind, self.unit, format, self.axes, self.scale, self.frame_s
        )
    }

    fn job_params(&self) -> JobParams {
        JobParams::frames_of(self.frame_s)
    }
}

/// The answer to a body that failed while being read: 408 when the client
/// paused longer than the idle limit, else a 422 naming what was read.
fn body_error(context: &str, e: &(dyn std::error::Error + 'static)) -> ApiError {
    let mut cause = Some(e);
    while let Some(c) = cause {
        if c.is::<tower_http::timeout::TimeoutError>() {
            return ApiError::RequestTimeout(format!(
                "the client paused sending the body for too long ({context}); nothing was stored"
            ));
        }
        cause = c.source();
    }
    ApiError::BadData(format!("{context}: {e}"))
}

/// Reads and discards the rest of a multipart body, within [`DRAIN_BYTES`].
async fn drain_multipart(multipart: &mut Multipart) {
    let mut seen = 0u64;
    while let Ok(Some(mut field)) = multipart.next_field().await {
        while let Ok(Some(chunk)) = field.chunk().await {
            seen += chunk.len() as u64;
            if seen > DRAIN_BYTES {
                return;
            }
        }
    }
}

/// What the headers and query string of an upload say, checked before
/// any of the body is read.
struct Prepared {
    serial: String,
    media: String,
    idempotency_key: Option<String>,
    spec: UploadSpec,
}

fn prepare(serial: &str, raw: Option<&str>, headers: &HeaderMap) -> Result<Prepared, ApiError> {
    let serial = check_serial(serial)?.to_string();
    let query = Query::parse(raw, PARAMS)?;
    let media =
        media_type(headers).ok_or_else(|| ApiError::UnsupportedMediaType("(none)".into()))?;
    let idempotency_key = headers
        .get("idempotency-key")
        .map(|v| {
            v.to_str()
                .ok()
                .filter(|k| !k.is_empty() && k.len() <= 200)
                .map(str::to_string)
                .ok_or_else(|| {
                    ApiError::param(
                        "Idempotency-Key",
                        "must be 1 to 200 visible ASCII characters",
                    )
                })
        })
        .transpose()?;
    if media != "multipart/form-data"
        && !matches!(media.as_str(), "text/csv" | "application/octet-stream")
    {
        return Err(ApiError::UnsupportedMediaType(media));
    }
    let spec = UploadSpec::from_query(&query)?;
    Ok(Prepared {
        serial,
        media,
        idempotency_key,
        spec,
    })
}

pub async fn upload(
    State(state): State<AppState>,
    Path(serial): Path<String>,
    RawQuery(raw): RawQuery,
    req: Request,
) -> Result<Response, ApiError> {
    let (parts, body) = req.into_parts();
    let prepared = match prepare(&serial, raw.as_deref(), &parts.headers) {
        Ok(p) => p,
        Err(e) => {
            drain(body).await;
            return Err(e);
        }
    };
    if state.store.is_read_only() {
        drain(body).await;
        return Err(ApiError::Unavailable {
            detail: "the database is open read-only; nothing was stored".into(),
            retry_after_s: 300,
        });
    }
    // Backpressure: nothing is read or stored while the queue is full.
    let depth = state.store.queue_depth().await?;
    if depth >= state.limits.max_queue {
        drain(body).await;
        return Err(ApiError::Unavailable {
            detail: format!(
                "the queue holds {depth} jobs (limit {}); nothing was stored, retry later",
                state.limits.max_queue
            ),
            retry_after_s: 30,
        });
    }
    let req = Request::from_parts(parts, body);
    let Prepared {
        serial,
        media,
        idempotency_key,
        spec,
    } = prepared;
    let limit = state.limits.max_body_bytes;

    if media == "multipart/form-data" {
        let multipart = Multipart::from_request(req, &state).await.map_err(|e| {
            ApiError::param("Content-Type", format!("multipart body: {}", e.body_text()))
        })?;
        return upload_batch(state, serial, spec, multipart, idempotency_key).await;
    }

    let format = match spec.format_for(&media) {
        Ok(f) => f,
        Err(e) => {
            drain(req.into_body()).await;
            return Err(e);
        }
    };
    let parsed = parse_stream(body_chunks(req.into_body(), limit), spec.clone(), format).await?;
    let new_run = parsed.into_new_run(&serial, &spec, format, idempotency_key);
    let outcome = state
        .store
        .insert_upload(
            &new_run,
            &spec.job_params(),
            state.limits.max_attempts,
            state.limits.max_queue,
        )
        .await?;
    Ok(match outcome {
        UploadOutcome::Created { run, job } => {
            state.metrics.upload(new_run.body_bytes as u64);
            state.wake.notify_waiters();
            let location = format!("/v1/jobs/{}", job.id);
            (
                StatusCode::ACCEPTED,
                [(header::LOCATION, location)],
                axum::Json(json!({"run": views::run(&run), "job": views::job(&job)})),
            )
                .into_response()
        }
        UploadOutcome::Existing { run, job } => (
            StatusCode::OK,
            axum::Json(json!({"run": views::run(&run), "job": job.as_ref().map(views::job)})),
        )
            .into_response(),
        refused => return Err(refusal(refused)),
    })
}

/// The answer to an upload the store refused to write.
fn refusal(outcome: UploadOutcome) -> ApiError {
    match outcome {
        UploadOutcome::KeyReused { run_id } => key_reused(run_id),
        UploadOutcome::LabelDiffers { run_id, stored } => ApiError::Conflict(format!(
            "run {run_id} already holds this recording with {}; a label is set once, \
             nothing was stored (re-send without label, or delete the run first)",
            match stored {
                Some(l) => format!("label {l:?}"),
                None => "no label".to_string(),
            }
        )),
        UploadOutcome::QueueFull(q) => q.into(),
        UploadOutcome::Created { .. } | UploadOutcome::Existing { .. } => ApiError::Internal,
    }
}

fn key_reused(run_id: i64) -> ApiError {
    ApiError::BadData(format!(
        "Idempotency-Key was already used for run {run_id} with a different body or parameters; nothing was stored"
    ))
}

/// A multipart batch: every part is a recording with the query's
/// parameters. Parts are taken to follow each other: part k starts where
/// part k-1 ended (from `started_at`, or now), so their frames never share
/// times. An `Idempotency-Key` applies to each part as `KEY#k`.
async fn upload_batch(
    state: AppState,
    serial: String,
    spec: UploadSpec,
    mut multipart: Multipart,
    idempotency_key: Option<String>,
) -> Result<Response, ApiError> {
    let limit = state.limits.max_body_bytes;
    let mut runs: Vec<NewRun> = Vec::new();
    let mut total = 0u64;
    let mut index = 0usize;
    let mut next_start_us = spec.started_us;
    loop {
        let field = multipart
            .next_field()
            .await
            .map_err(|e| body_error("multipart body", &e))?;
        let Some(mut field) = field else { break };
        index += 1;
        let media = field
            .content_type()
            .map(str::to_ascii_lowercase)
            .unwrap_or_else(|| {
                if spec.format.is_some_and(|f| f != Format::Csv) {
                    "application/octet-stream".into()
                } else {
                    "text/csv".into()
                }
            });
        let format = match spec.format_for(&media) {
            Ok(f) => f,
            Err(e) => {
                drop(field);
                drain_multipart(&mut multipart).await;
                return Err(e);
            }
        };
        let (tx, rx) = mpsc::channel::<Result<Bytes, ApiError>>(8);
        let parse = tokio::spawn(parse_chunks(rx, spec.clone(), format));
        let mut stopped = false;
        loop {
            match field.chunk().await {
                Ok(Some(chunk)) => {
                    total += chunk.len() as u64;
                    if total > limit {
                        let _ = tx
                            .send(Err(ApiError::PayloadTooLarge { limit_bytes: limit }))
                            .await;
                        stopped = true;
                        break;
                    }
                    if tx.send(Ok(chunk)).await.is_err() {
                        // The parser stopped; its error is on its way.
                        stopped = true;
                        break;
                    }
                }
                Ok(None) => break,
                Err(e) => {
                    let _ = tx.send(Err(body_error("multipart body", &e))).await;
                    break;
                }
            }
        }
        drop(tx);
        if stopped {
            let mut seen = 0u64;
            while let Ok(Some(chunk)) = field.chunk().await {
                seen += chunk.len() as u64;
                if seen > DRAIN_BYTES {
                    break;
                }
            }
            drop(field);
            drain_multipart(&mut multipart).await;
        }
        let parsed = parse
            .await
            .map_err(|_| ApiError::Internal)?
            .map_err(|e| match e {
                ApiError::BadData(d) => ApiError::BadData(format!("part {index}: {d}")),
                other => other,
            })?;
        let part_spec = UploadSpec {
            started_us: next_start_us,
            ..spec.clone()
        };
        next_start_us += (parsed.rec.duration_s() * 1e6).round() as i64;
        let key = idempotency_key.as_ref().map(|k| format!("{k}#{index}"));
        runs.push(parsed.into_new_run(&serial, &part_spec, format, key));
    }
    if runs.is_empty() {
        return Err(ApiError::BadData("the multipart body has no parts".into()));
    }
    let (batch_id, outcomes) = state
        .store
        .insert_uploads(
            &runs,
            &spec.job_params(),
            state.limits.max_attempts,
            state.limits.max_queue,
            true,
        )
        .await?;
    let mut out_runs = Vec::new();
    let mut out_jobs = Vec::new();
    for (o, r) in outcomes.iter().zip(&runs) {
        match o {
            refused @ (UploadOutcome::KeyReused { .. }
            | UploadOutcome::LabelDiffers { .. }
            | UploadOutcome::QueueFull(_)) => return Err(refusal(refused.clone())),
            UploadOutcome::Created { run, job } => {
                state.metrics.upload(r.body_bytes as u64);
                out_runs.push(views::run(run));
                out_jobs.push(views::job(job));
            }
            UploadOutcome::Existing { run, job } => {
                out_runs.push(views::run(run));
                if let Some(j) = job {
                    out_jobs.push(views::job(j));
                }
            }
        }
    }
    state.wake.notify_waiters();
    let body = axum::Json(json!({"batch": {"id": batch_id}, "runs": out_runs, "jobs": out_jobs}));
    // Every part stored already: no new batch, so nothing to point at.
    Ok(match batch_id {
        Some(b) => (
            StatusCode::ACCEPTED,
            [(header::LOCATION, format!("/v1/batches/{b}"))],
            body,
        )
            .into_response(),
        None => (StatusCode::ACCEPTED, body).into_response(),
    })
}

/// A validated upload, parsed and hashed.
struct Parsed {
    rec: Recording,
    sha256: String,
    body_bytes: u64,
}

impl Parsed {
    fn into_new_run(
        self,
        serial: &str,
        spec: &UploadSpec,
        format: Format,
        idempotency_key: Option<String>,
    ) -> NewRun {
        NewRun {
            serial: serial.to_string(),
            sha256: self.sha256,
            idempotency_key,
            label: spec.label.clone(),
            sample_rate_hz: spec.sample_rate_hz,
            n_samples: self.rec.n_samples() as i64,
            axes: self.rec.axes.iter().map(|a| a.name.clone()).collect(),
            input_kind: spec.kind,
            unit: spec.unit,
            format,
            scale: spec.scale,
            signal: self.rec.signal,
            samples: encode_samples(&self.rec.axes),
            body_bytes: self.body_bytes as i64,
            started_us: spec.started_us,
            callback_url: spec.callback_url.clone(),
        }
    }
}

/// Forwards a body's chunks, enforcing the size limit.
fn body_chunks(body: Body, limit: u64) -> mpsc::Receiver<Result<Bytes, ApiError>> {
    let (tx, rx) = mpsc::channel(8);
    tokio::spawn(async move {
        let mut body = body;
        let mut total = 0u64;
        loop {
            match body.frame().await {
                None => break,
                Some(Err(e)) => {
                    let _ = tx.send(Err(body_error("reading the body", &e))).await;
                    break;
                }
                Some(Ok(frame)) => {
                    let Ok(chunk) = frame.into_data() else {
                        continue;
                    };
                    total += chunk.len() as u64;
                    if total > limit {
                        let _ = tx
                            .send(Err(ApiError::PayloadTooLarge { limit_bytes: limit }))
                            .await;
                        drain(body).await;
                        break;
                    }
                    if tx.send(Ok(chunk)).await.is_err() {
                        // The parser stopped (its error is on its way):
                        // let the client finish sending, within bounds.
                        drain(body).await;
                        break;
                    }
                }
            }
        }
    });
    rx
}

async fn parse_stream(
    rx: mpsc::Receiver<Result<Bytes, ApiError>>,
    spec: UploadSpec,
    format: Format,
) -> Result<Parsed, ApiError> {
    tokio::spawn(parse_chunks(rx, spec, format))
        .await
        .map_err(|_| ApiError::Internal)?
}

/// Feeds chunks to the parser on a blocking thread (parsing is CPU work),
/// hashing them as they pass, then validates the whole recording.
async fn parse_chunks(
    mut rx: mpsc::Receiver<Result<Bytes, ApiError>>,
    spec: UploadSpec,
    format: Format,
) -> Result<Parsed, ApiError> {
    tokio::task::spawn_blocking(move || {
        let mut parser = Parser::new(format, spec.axes, spec.scale)?;
        let mut hasher = Sha256::new();
        let mut bytes = 0u64;
        let mut failed: Option<ApiError> = None;
        while let Some(chunk) = rx.blocking_recv() {
            let chunk = chunk?;
            if failed.is_some() {
                continue;
            }
            bytes += chunk.len() as u64;
            hasher.update(&chunk);
            if let Err(e) = parser.feed(&chunk) {
                // Keep draining so a size-limit error still wins, then report.
                failed = Some(e.into());
            }
        }
        if let Some(e) = failed {
            return Err(e);
        }
        if bytes == 0 {
            return Err(ApiError::BadData("the body is empty".into()));
        }
        let table = parser.finish()?;
        let rec = Recording::from_table(
            table,
            &RecordingOptions {
                sample_rate_hz: spec.sample_rate_hz,
                kind: spec.kind,
                unit: spec.unit,
                min_samples: 0,
            },
        )?;
        analysis::layout(
            rec.n_samples(),
            rec.sample_rate_hz,
            rec.axes.len(),
            spec.frame_s,
            None,
        )?;
        hasher.update(spec.canonical(format).as_bytes());
        let sha256 = hasher
            .finalize()
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        Ok(Parsed {
            rec,
            sha256,
            body_bytes: bytes,
        })
    })
    .await
    .map_err(|_| ApiError::Internal)?
}
