//! The one place where errors become HTTP answers: RFC 9457
//! `application/problem+json` with type, title, status and a detail that
//! names the offending parameter, line or column. Storage internals (SQL,
//! file paths) never reach a client; they are logged instead.

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde_json::json;

use crate::analysis::AnalysisError;
use crate::export::kalibr::KalibrError;
use crate::grey::{GreyError, RequestError};
use crate::recording::RecordingError;
use crate::serial::BadSerial;
use crate::service::ServiceError;
use crate::storage::StoreError;

pub const PROBLEM_JSON: &str = "application/problem+json";

#[derive(Debug)]
pub enum ApiError {
    /// A query or path parameter is missing or malformed.
    BadParameter {
        name: String,
        detail: String,
    },
    /// The body parsed but cannot be analysed (bad numbers, too short...).
    BadData(String),
    NotFound(String),
    /// The resource is not in a state that allows the request.
    Conflict(String),
    PayloadTooLarge {
        limit_bytes: u64,
    },
    UnsupportedMediaType(String),
    /// Busy (queue full) or storage unavailable; retry later.
    Unavailable {
        detail: String,
        retry_after_s: u64,
    },
    Unauthorized(String),
    Forbidden(String),
    /// The request took too long, or its body stalled.
    RequestTimeout(String),
    /// The database failed: 507 when its disk is full, 503 while it cannot
    /// be written, else 500. Logged when answered, never shown.
    Storage(StoreError),
    Internal,
}

impl ApiError {
    pub fn param(name: impl Into<String>, detail: impl Into<String>) -> Self {
        ApiError::BadParameter {
            name: name.into(),
            detail: detail.into(),
        }
    }

    fn parts(&self) -> (StatusCode, &'static str, &'static str, String) {
        match self {
            ApiError::BadParameter { name, detail } => (
                StatusCode::BAD_REQUEST,
                "bad-parameter",
                "Bad parameter",
                format!("parameter {name}: {detail}"),
            ),
            ApiError::BadData(d) => (
                StatusCode::UNPROCESSABLE_ENTITY,
                "bad-data",
                "Bad recording",
                d.clone(),
            ),
            ApiError::NotFound(d) => (StatusCode::NOT_FOUND, "not-found", "Not found", d.clone()),
            ApiError::Conflict(d) => (StatusCode::CONFLICT, "conflict", "Conflict", d.clone()),
            ApiError::PayloadTooLarge { limit_bytes } => (
                StatusCode::PAYLOAD_TOO_LARGE,
                "too-large",
                "Body too large",
                format!("the body exceeds the limit of {limit_bytes} bytes"),
            ),
            ApiError::UnsupportedMediaType(got) => (
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "unsupported-media-type",
                "Unsupported content type",
                format!(
                    "content type {got:?} is not supported: use text/csv, application/octet-stream or multipart/form-data"
                ),
            ),
            ApiError::Unavailable { detail, .. } => (
                StatusCode::SERVICE_UNAVAILABLE,
                "unavailable",
                "Service unavailable",
                detail.clone(),
            ),
            ApiError::Unauthorized(d) => (
                StatusCode::UNAUTHORIZED,
                "unauthorized",
                "Unauthorized",
                d.clone(),
            ),
            ApiError::Forbidden(d) => (StatusCode::FORBIDDEN, "forbidden", "Forbidden", d.clone()),
            ApiError::RequestTimeout(d) => (
                StatusCode::REQUEST_TIMEOUT,
                "request-timeout",
                "Request timeout",
                d.clone(),
            ),
            ApiError::Storage(e) if e.is_disk_full() => (
                StatusCode::INSUFFICIENT_STORAGE,
                "insufficient-storage",
                "Insufficient storage",
                "the server's disk is full; nothing was stored".to_string(),
            ),
            ApiError::Storage(e) if e.is_storage_unavailable() => (
                StatusCode::SERVICE_UNAVAILABLE,
                "unavailable",
                "Service unavailable",
                "the database cannot be written right now; nothing was stored".to_string(),
            ),
            ApiError::Storage(_) | ApiError::Internal => (
                StatusCode::INTERNAL_SERVER_ERROR,
                "internal",
                "Internal error",
                "the server failed; the error was logged".to_string(),
            ),
        }
    }
}

/// A problem answer with any status, for rejections built outside handlers.
pub fn problem_response(status: StatusCode, slug: &str, title: &str, detail: &str) -> Response {
    let body = json!({
        "type": format!("/problems/{slug}"),
        "title": title,
        "status": status.as_u16(),
        "detail": detail,
    });
    let mut resp = (status, body.to_string()).into_response();
    resp.headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
    resp
}

/// Turns any error answer that is not yet a problem (axum's own
/// rejections: undecodable paths, malformed multipart...) into one, keeping
/// its status and using its text as the detail.
pub async fn problemize(resp: Response) -> Response {
    let status = resp.status();
    let is_problem = resp
        .headers()
        .get(header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(PROBLEM_JSON.as_bytes()));
    if !(status.is_client_error() || status.is_server_error()) || is_problem {
        return resp;
    }
    let (parts, body) = resp.into_parts();
    let text = match axum::body::to_bytes(body, 4096).await {
        Ok(b) => String::from_utf8_lossy(&b)
            .chars()
            .filter(|c| !c.is_control())
            .collect::<String>(),
        Err(_) => String::new(),
    };
    let detail = if text.is_empty() {
        status.canonical_reason().unwrap_or("error").to_string()
    } else {
        text
    };
    let mut out = match status {
        // axum rejects undecodable path segments and malformed queries here.
        StatusCode::BAD_REQUEST => ApiError::param("path", detail).into_response(),
        StatusCode::NOT_FOUND => ApiError::NotFound(detail).into_response(),
        StatusCode::UNPROCESSABLE_ENTITY => ApiError::BadData(detail).into_response(),
        StatusCode::REQUEST_TIMEOUT => ApiError::RequestTimeout(
            "the request took longer than the server's limit; retry, or send it faster".into(),
        )
        .into_response(),
        StatusCode::UNSUPPORTED_MEDIA_TYPE => {
            ApiError::UnsupportedMediaType(detail).into_response()
        }
        _ => problem_response(
            status,
            "request",
            status.canonical_reason().unwrap_or("Error"),
            &detail,
        ),
    };
    for (name, value) in parts.headers.iter() {
        if name != header::CONTENT_TYPE && name != header::CONTENT_LENGTH {
            out.headers_mut().insert(name.clone(), value.clone());
        }
    }
    out
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let (status, slug, title, detail) = self.parts();
        let mut resp = problem_response(status, slug, title, &detail);
        match &self {
            ApiError::Unavailable { retry_after_s, .. } => {
                resp.headers_mut()
                    .insert(header::RETRY_AFTER, HeaderValue::from(*retry_after_s));
            }
            ApiError::Storage(e) => {
                tracing::error!(error = %e, "storage error");
                if status == StatusCode::SERVICE_UNAVAILABLE {
                    resp.headers_mut()
                        .insert(header::RETRY_AFTER, HeaderValue::from(30u64));
                }
            }
            ApiError::Unauthorized(_) => {
                resp.headers_mut().insert(
                    header::WWW_AUTHENTICATE,
                    HeaderValue::from_static("Bearer realm=\"gyrocast\""),
                );
            }
            _ => {}
        }
        resp
    }
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> Self {
        ApiError::Storage(e)
    }
}

impl From<KalibrError> for ApiError {
    fn from(e: KalibrError) -> Self {
        match e {
            KalibrError::BadTopic { .. } => ApiError::param("topic", e.to_string()),
            KalibrError::NoAxes | KalibrError::NoSampleRate => ApiError::BadData(e.to_string()),
        }
    }
}

impl From<BadSerial> for ApiError {
    fn from(e: BadSerial) -> Self {
        ApiError::param("serial", e.to_string())
    }
}

impl From<RecordingError> for ApiError {
    fn from(e: RecordingError) -> Self {
        match e {
            RecordingError::UnknownKind(_) => ApiError::param("input", e.to_string()),
            RecordingError::UnknownUnit(_) => ApiError::param("unit", e.to_string()),
            RecordingError::UnitNotForKind { .. } => {
                ApiError::BadData(format!("parameter unit: {e}"))
            }
            RecordingError::UnknownFormat(_) => ApiError::param("format", e.to_string()),
            RecordingError::BadSampleRate(_) => ApiError::param("sample_rate_hz", e.to_string()),
            RecordingError::BadScale(_) => ApiError::param("scale", e.to_string()),
            RecordingError::BadAxisCount { .. } => ApiError::param("axes", e.to_string()),
            RecordingError::UnknownColumn { .. } => ApiError::BadData(format!("parameter {e}")),
            RecordingError::ColumnsNeedCsv { .. } => ApiError::param("columns", e.to_string()),
            RecordingError::UnknownGapPolicy(_) => ApiError::param("gaps", e.to_string()),
            RecordingError::NoSampleRate => ApiError::param(
                "sample_rate_hz",
                "is required (Hz) unless the CSV has a time column to measure it from",
            ),
            other => ApiError::BadData(other.to_string()),
        }
    }
}

impl From<GreyError> for ApiError {
    /// Errors of the request's own parameters are 400s naming them (a
    /// holdout longer than the series, a 422, depends on the data too);
    /// errors of the stored series are 422s.
    fn from(e: GreyError) -> Self {
        match &e {
            GreyError::Request(r @ RequestError::HoldoutTooLarge { .. }) => {
                ApiError::BadData(format!("parameter {}: {r}", r.parameter()))
            }
            GreyError::Request(r) => ApiError::param(r.parameter(), r.to_string()),
            _ => ApiError::BadData(format!("the coefficient series cannot be forecast: {e}")),
        }
    }
}

impl From<ServiceError> for ApiError {
    fn from(e: ServiceError) -> Self {
        match e {
            ServiceError::Store(s) => s.into(),
            ServiceError::UnknownGyro { .. }
            | ServiceError::UnknownAxis { .. }
            | ServiceError::NoFrames { .. }
            | ServiceError::NoRuns { .. } => ApiError::NotFound(e.to_string()),
            ServiceError::Forecast(g) => g.into(),
            ServiceError::RunFrames { run_id, source } => match source {
                AnalysisError::BadParameter { name, message } => {
                    ApiError::BadData(format!("parameter {name}: run {run_id}: {message}"))
                }
                AnalysisError::TooManyFrames(t) => {
                    ApiError::param(t.name, format!("run {run_id}: {t}"))
                }
                AnalysisError::StepBelowSample(s) => {
                    ApiError::param("step_s", format!("run {run_id}: {s}"))
                }
                other => ApiError::BadData(format!("parameter frame_s: run {run_id}: {other}")),
            },
            ServiceError::Frames(a) => a.into(),
            ServiceError::Recording(r) => r.into(),
            ServiceError::EmptyBody | ServiceError::NoStretch { .. } => {
                ApiError::BadData(e.to_string())
            }
            ServiceError::QueueFull(q) => q.into(),
            ServiceError::TaskFailed | ServiceError::Encoding { .. } => ApiError::Internal,
        }
    }
}

impl From<crate::storage::QueueFull> for ApiError {
    /// 503 with Retry-After while the jobs would fit once the queue drains;
    /// 422 when the request alone holds more jobs than the limit.
    fn from(q: crate::storage::QueueFull) -> Self {
        if q.is_permanent() {
            ApiError::BadData(format!(
                "the request would add {} jobs, more than the queue limit of {}; \
                 nothing was stored: split the request, or raise the server's --max-queue",
                q.adding, q.limit
            ))
        } else {
            ApiError::Unavailable {
                detail: format!(
                    "the queue holds {} jobs (limit {}) and the request would add {}; \
                     nothing was stored, retry later",
                    q.depth, q.limit, q.adding
                ),
                retry_after_s: 30,
            }
        }
    }
}

impl From<AnalysisError> for ApiError {
    fn from(e: AnalysisError) -> Self {
        match e {
            AnalysisError::BadParameter { name, message } => {
                ApiError::BadData(format!("parameter {name}: {message}"))
            }
            // The request asked for more work than any job may do.
            AnalysisError::TooManyFrames(t) => ApiError::param(t.name, t.to_string()),
            AnalysisError::StepBelowSample(s) => ApiError::param("step_s", s.to_string()),
            other => ApiError::BadData(other.to_string()),
        }
    }
}
