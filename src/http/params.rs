//! Query-string and path parameters, parsed by hand so that every error is
//! a problem answer naming the parameter, and unknown parameters (usually
//! typos) are refused rather than silently ignored.

use std::collections::HashMap;
use std::str::FromStr;

use axum::extract::{FromRequestParts, Path};
use axum::http::request::Parts;
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;

use super::problem::ApiError;
use crate::serial::Serial;

/// A numeric id from the path.
pub fn parse_id(name: &str, text: &str) -> Result<i64, ApiError> {
    text.parse::<i64>().ok().filter(|v| *v > 0).ok_or_else(|| {
        ApiError::param(
            name,
            format!("{:?} is not a positive integer id", clip(text)),
        )
    })
}

/// The `{id}` of routes such as `/v1/jobs/{id}`, which take no query
/// string: a positive integer, else a problem naming `id`.
pub struct PathId(pub i64);

impl<S: Send + Sync> FromRequestParts<S> for PathId {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Self, ApiError> {
        let Path(text) = Path::<String>::from_request_parts(parts, state)
            .await
            .map_err(|e| ApiError::param("id", e.body_text()))?;
        Query::parse(parts.uri.query(), &[])?;
        Ok(PathId(parse_id("id", &text)?))
    }
}

/// The `{serial}` of a gyro route, checked.
pub struct PathSerial(pub Serial);

impl<S: Send + Sync> FromRequestParts<S> for PathSerial {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Self, ApiError> {
        let Path(text) = Path::<String>::from_request_parts(parts, state)
            .await
            .map_err(|e| ApiError::param("serial", e.body_text()))?;
        Ok(PathSerial(text.parse()?))
    }
}

/// The parameters of one request's query string.
#[derive(Debug, Default)]
pub struct Query {
    values: HashMap<String, String>,
}

impl Query {
    /// Parses `raw`, accepting only the names in `allowed`.
    pub fn parse(raw: Option<&str>, allowed: &[&str]) -> Result<Self, ApiError> {
        let mut values = HashMap::new();
        for (k, v) in decode_pairs(raw.unwrap_or(""))? {
            if !allowed.contains(&k.as_ref()) {
                let takes = if allowed.is_empty() {
                    "this endpoint takes no query parameters".to_string()
                } else {
                    format!("this endpoint takes {}", allowed.join(", "))
                };
                return Err(ApiError::param(
                    clip(&k),
                    format!("unknown parameter; {takes}"),
                ));
            }
            if v.is_empty() {
                return Err(ApiError::param(
                    clip(&k),
                    "is empty; give a value or leave the parameter out",
                ));
            }
            if values.contains_key(&k) {
                return Err(ApiError::param(clip(&k), "given more than once"));
            }
            values.insert(k, v);
        }
        Ok(Query { values })
    }

    /// The raw text of a parameter; an empty value counts as absent.
    pub fn text(&self, name: &str) -> Option<&str> {
        self.values
            .get(name)
            .map(String::as_str)
            .filter(|s| !s.is_empty())
    }

    pub fn required(&self, name: &str) -> Result<&str, ApiError> {
        self.text(name)
            .ok_or_else(|| ApiError::param(name, "is required"))
    }

    /// Parses a parameter with `FromStr`, naming it in the error.
    pub fn parsed<T: FromStr>(&self, name: &str, what: &str) -> Result<Option<T>, ApiError> {
        self.text(name)
            .map(|t| {
                t.parse::<T>()
                    .map_err(|_| ApiError::param(name, format!("{:?} is not {what}", clip(t))))
            })
            .transpose()
    }

    /// A finite number.
    pub fn number(&self, name: &str) -> Result<Option<f64>, ApiError> {
        match self.parsed::<f64>(name, "a number")? {
            Some(v) if !v.is_finite() => Err(ApiError::param(name, "must be finite")),
            other => Ok(other),
        }
    }

    /// A positive, finite number.
    pub fn positive(&self, name: &str) -> Result<Option<f64>, ApiError> {
        match self.number(name)? {
            Some(v) if v <= 0.0 => Err(ApiError::param(name, format!("must be positive, got {v}"))),
            other => Ok(other),
        }
    }

    /// A whole number in `lo..=hi`.
    pub fn integer(&self, name: &str, lo: i64, hi: i64) -> Result<Option<i64>, ApiError> {
        match self.parsed::<i64>(name, "an integer")? {
            Some(v) if v < lo || v > hi => Err(ApiError::param(
                name,
                format!("must be between {lo} and {hi}, got {v}"),
            )),
            other => Ok(other),
        }
    }

    /// An RFC 3339 time, as microseconds since the epoch.
    pub fn time_us(&self, name: &str) -> Result<Option<i64>, ApiError> {
        self.text(name)
            .map(|t| {
                parse_rfc3339(t).ok_or_else(|| {
                    ApiError::param(
                        name,
                        format!(
                            "{:?} is not an RFC 3339 time between 1970-01-01 and 2200-12-31",
                            clip(t)
                        ),
                    )
                })
            })
            .transpose()
    }
}

/// `application/x-www-form-urlencoded` pairs, strictly: a name or value
/// whose percent-decoded bytes are not UTF-8 is refused by name, where a
/// lenient decoder would store U+FFFD in its place.
fn decode_pairs(raw: &str) -> Result<Vec<(String, String)>, ApiError> {
    let decode = |text: &str| -> Option<String> {
        let plus = text.replace('+', " ");
        percent_encoding::percent_decode_str(&plus)
            .decode_utf8()
            .ok()
            .map(|c| c.into_owned())
    };
    raw.split('&')
        .filter(|pair| !pair.is_empty())
        .map(|pair| {
            let (k, v) = pair.split_once('=').unwrap_or((pair, ""));
            let name = decode(k)
                .ok_or_else(|| ApiError::param("query", "a parameter name is not valid UTF-8"))?;
            let value =
                decode(v).ok_or_else(|| ApiError::param(clip(&name), "is not valid UTF-8"))?;
            Ok((name, value))
        })
        .collect()
}

/// Earliest and latest accepted times: 1970-01-01 and 2200-12-31 (UTC).
/// Beyond them a recording's date is a typo, and some clients cannot
/// print the time back.
pub const EARLIEST_US: i64 = 0;
pub const LATEST_US: i64 = 7_289_654_399_999_999;

/// Parses RFC 3339 into microseconds since the epoch, within
/// [`EARLIEST_US`]..=[`LATEST_US`].
pub fn parse_rfc3339(text: &str) -> Option<i64> {
    let t = OffsetDateTime::parse(text, &Rfc3339).ok()?;
    i64::try_from(t.unix_timestamp_nanos() / 1000)
        .ok()
        .filter(|us| (EARLIEST_US..=LATEST_US).contains(us))
}

/// Formats microseconds since the epoch as RFC 3339 (UTC).
pub fn rfc3339(us: i64) -> String {
    OffsetDateTime::from_unix_timestamp_nanos(i128::from(us) * 1000)
        .ok()
        .and_then(|t| t.format(&Rfc3339).ok())
        .unwrap_or_default()
}

/// Keeps echoed user text short in error messages.
fn clip(s: &str) -> String {
    s.chars().filter(|c| !c.is_control()).take(64).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serials() {
        for ok in ["GYRO-1", "a", "SN.2024_07-x", &"a".repeat(64)] {
            assert!(ok.parse::<Serial>().is_ok(), "{ok}");
        }
        for bad in [
            "",
            "-a",
            ".hidden",
            "a/b",
            "a b",
            "ü",
            "'; DROP TABLE gyros;--",
            &"a".repeat(65),
            "../etc",
        ] {
            let e: ApiError = bad.parse::<Serial>().unwrap_err().into();
            assert!(
                matches!(&e, ApiError::BadParameter { name, .. } if name == "serial"),
                "{bad}"
            );
        }
    }

    #[test]
    fn query_errors_name_the_parameter() {
        let q = Query::parse(Some("a=1&b=x&d=-2"), &["a", "b", "c", "d"]).unwrap();
        assert_eq!(q.number("a").unwrap(), Some(1.0));
        assert!(matches!(q.number("b"), Err(ApiError::BadParameter { name, .. }) if name == "b"));
        assert_eq!(q.number("c").unwrap(), None);
        // An empty value is refused by name, not read as absent.
        assert!(matches!(
            Query::parse(Some("a=1&c="), &["a", "c"]),
            Err(ApiError::BadParameter { name, .. }) if name == "c"
        ));
        assert!(q.positive("d").is_err());
        assert!(Query::parse(Some("zz=1"), &["a"]).is_err());
        assert!(Query::parse(Some("a=1&a=2"), &["a"]).is_err());
        assert_eq!(
            parse_rfc3339("2026-01-02T03:04:05.5Z"),
            Some(1_767_323_045_500_000)
        );
        assert_eq!(rfc3339(1_767_323_045_500_000), "2026-01-02T03:04:05.5Z");
    }

    #[test]
    fn times_stay_within_1970_to_2200() {
        assert_eq!(parse_rfc3339("1970-01-01T00:00:00Z"), Some(0));
        assert_eq!(
            parse_rfc3339("2200-12-31T23:59:59.999999Z"),
            Some(LATEST_US)
        );
        assert!(!rfc3339(LATEST_US).is_empty());
        for bad in [
            "9999-12-31T23:59:59Z",
            "0000-01-01T00:00:00Z",
            "1969-12-31T23:59:59Z",
            "2201-01-01T00:00:00Z",
        ] {
            assert_eq!(parse_rfc3339(bad), None, "{bad}");
        }
    }

    #[test]
    fn invalid_utf8_is_refused_by_name() {
        let err = Query::parse(Some("label=ok%FF"), &["label"]).unwrap_err();
        assert!(
            matches!(&err, ApiError::BadParameter { name, .. } if name == "label"),
            "{err:?}"
        );
        let q = Query::parse(Some("label=caf%C3%A9+1&a=%2B"), &["label", "a"]).unwrap();
        assert_eq!(q.text("label"), Some("café 1"));
        assert_eq!(q.text("a"), Some("+"));
    }
}
