//! What the headers and query string of an upload say, checked before any
//! of the body is read: the serial, the media type, an idempotency key and
//! the [`UploadSpec`].

use axum::http::HeaderMap;

use super::super::body::media_type;
use super::super::params::Query;
use super::super::problem::ApiError;
use super::super::query::EndpointQuery;
use crate::analysis;
use crate::recording::{ColumnChoice, Format, GapPolicy, InputKind, RecordingError, Unit};
use crate::serial::Serial;
use crate::service::ingest::UploadSpec;

const MAX_LABEL_CHARS: usize = 200;

impl EndpointQuery for UploadSpec {
    const NAMES: &'static [&'static str] = &[
        "sample_rate_hz",
        "input",
        "unit",
        "format",
        "axes",
        "scale",
        "time_column",
        "columns",
        "topic",
        "gaps",
        "frame_s",
        "started_at",
        "label",
        "callback_url",
    ];

    fn read(q: &Query) -> Result<Self, ApiError> {
        // Without it, the CSV's time column gives the rate.
        let sample_rate_hz = q.positive("sample_rate_hz")?;
        let format = q.text("format").map(str::parse::<Format>).transpose()?;
        let (kind, unit) = if format.and_then(Format::bag).is_some() {
            bag_kind_and_unit(q)?
        } else {
            let kind: InputKind = q.required("input")?.parse()?;
            (kind, q.required("unit")?.parse()?)
        };
        crate::recording::units::check_unit_for_kind(kind, unit)?;
        let topic = q.text("topic").map(str::to_string);
        let axes = q.integer("axes", 1, 64)?.unwrap_or(1) as usize;
        let scale = q.number("scale")?.unwrap_or(1.0);
        if scale == 0.0 {
            return Err(ApiError::param("scale", "must not be zero"));
        }
        let columns = ColumnChoice {
            time: q.text("time_column").map(str::to_string),
            axes: q
                .text("columns")
                .map(|list| {
                    ColumnChoice::parse_axes(list).map_err(|e| ApiError::param("columns", e))
                })
                .transpose()?,
        };
        let gaps = q
            .text("gaps")
            .map(str::parse::<GapPolicy>)
            .transpose()?
            .unwrap_or_default();
        let frame_s = q.positive("frame_s")?.unwrap_or(analysis::DEFAULT_FRAME_S);
        let started_us = q.time_us("started_at")?;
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
            columns,
            topic,
            gaps,
            frame_s,
            started_us,
            label,
        })
    }
}

/// A bag's IMU messages are a rate in rad/s: `input` and `unit` may only
/// say so.
fn bag_kind_and_unit(q: &Query) -> Result<(InputKind, Unit), ApiError> {
    let kind = q.text("input").map(str::parse::<InputKind>).transpose()?;
    let unit = q.text("unit").map(str::parse::<Unit>).transpose()?;
    if kind.is_some_and(|k| k != InputKind::Rate) || unit.is_some_and(|u| u != Unit::RadPerS) {
        return Err(ApiError::param(
            if unit.is_some_and(|u| u != Unit::RadPerS) {
                "unit"
            } else {
                "input"
            },
            "a bag's sensor_msgs/Imu angular_velocity is a rate in rad/s: leave input and unit out",
        ));
    }
    Ok((InputKind::Rate, Unit::RadPerS))
}

/// The format of a body (or a batch part), reconciled with its content
/// type, and what a binary body cannot do without (a rate, since it has no
/// time column) or with (column names).
pub fn format_for(spec: &UploadSpec, content_type: &str) -> Result<Format, ApiError> {
    let format = reconciled(spec, content_type)?;
    if format.binary().is_some() {
        if spec.sample_rate_hz.is_none() {
            return Err(ApiError::param(
                "sample_rate_hz",
                format!("is required (Hz) for a {format} body, which has no time column"),
            ));
        }
        if !spec.columns.is_default() {
            return Err(RecordingError::ColumnsNeedCsv { format }.into());
        }
    }
    Ok(format)
}

fn reconciled(spec: &UploadSpec, content_type: &str) -> Result<Format, ApiError> {
    match (content_type, spec.format) {
        ("text/csv", None | Some(Format::Csv)) => Ok(Format::Csv),
        ("text/csv", Some(other)) => Err(ApiError::BadData(format!(
            "parameter format: {other} does not fit content type text/csv; send binary as application/octet-stream"
        ))),
        ("application/octet-stream", Some(f)) => Ok(f),
        ("application/octet-stream", None) => Err(ApiError::BadData(
            "parameter format: is required for application/octet-stream: f64le, f32le, i32le, mcap or bag"
                .into(),
        )),
        (other, _) => Err(ApiError::UnsupportedMediaType(other.to_string())),
    }
}

/// An upload's request, checked.
pub struct Prepared {
    pub serial: Serial,
    pub media: String,
    pub idempotency_key: Option<String>,
    pub spec: UploadSpec,
}

pub fn prepare(serial: &str, raw: Option<&str>, headers: &HeaderMap) -> Result<Prepared, ApiError> {
    let serial: Serial = serial.parse()?;
    let query = Query::parse(raw, UploadSpec::NAMES)?;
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
    let spec = UploadSpec::read(&query)?;
    Ok(Prepared {
        serial,
        media,
        idempotency_key,
        spec,
    })
}
