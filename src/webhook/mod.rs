//! LIMS webhooks, the pure parts: validation of a callback URL, the HMAC
//! signature of a delivery, the retry schedule and the JSON payload of a
//! finished job. No I/O here: storage keeps deliveries durable
//! (`storage::deliveries`) and the worker sends them (`worker::deliveries`).

mod backoff;
mod payload;
mod signature;

use thiserror::Error;

pub use backoff::Backoff;
pub use payload::{JobOutcome, build_payload};
pub use signature::{SIGNATURE_PREFIX, generate_secret, sign, verify};

/// The only event sent so far, in `X-Gyrocast-Event`.
pub const EVENT_JOB_FINISHED: &str = "job.finished";

/// Longest accepted callback URL, characters.
pub const MAX_URL_CHARS: usize = 2000;

/// Why a callback URL was refused.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CallbackUrlError {
    #[error("at most {MAX_URL_CHARS} characters")]
    TooLong,
    #[error("must not contain control characters")]
    ControlCharacter,
    #[error("must be an absolute http:// URL: {0}")]
    NotAbsolute(String),
    #[error(
        "https is not supported directly (this gyrocast sends plain HTTP only); \
         point it at a TLS-terminating proxy with an http:// URL"
    )]
    Https,
    #[error("scheme {0:?} is not supported; use http://")]
    Scheme(String),
    #[error("must name a host")]
    NoHost,
}

/// Checks a callback URL: absolute `http://` with a host, at most
/// [`MAX_URL_CHARS`] characters, no control characters. `https://` is
/// refused with a message that says how to get TLS (a proxy).
pub fn validate_callback_url(text: &str) -> Result<url::Url, CallbackUrlError> {
    if text.chars().count() > MAX_URL_CHARS {
        return Err(CallbackUrlError::TooLong);
    }
    if text.chars().any(char::is_control) {
        return Err(CallbackUrlError::ControlCharacter);
    }
    let parsed = url::Url::parse(text).map_err(|e| CallbackUrlError::NotAbsolute(e.to_string()))?;
    match parsed.scheme() {
        "http" => {}
        "https" => return Err(CallbackUrlError::Https),
        other => return Err(CallbackUrlError::Scheme(other.to_string())),
    }
    if parsed.host_str().is_none_or(str::is_empty) {
        return Err(CallbackUrlError::NoHost);
    }
    Ok(parsed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_plain_http() {
        assert!(validate_callback_url("http://lims.lab:8000/hooks/gyro?x=1").is_ok());
        assert!(validate_callback_url("http://127.0.0.1:9/").is_ok());
    }

    #[test]
    fn refuses_the_rest() {
        assert_eq!(
            validate_callback_url("https://lims/"),
            Err(CallbackUrlError::Https)
        );
        assert!(matches!(
            validate_callback_url("ftp://lims/"),
            Err(CallbackUrlError::Scheme(_))
        ));
        assert!(matches!(
            validate_callback_url("/relative"),
            Err(CallbackUrlError::NotAbsolute(_))
        ));
        assert_eq!(
            validate_callback_url("http://lims/\n"),
            Err(CallbackUrlError::ControlCharacter)
        );
        let long = format!("http://lims/{}", "a".repeat(MAX_URL_CHARS));
        assert_eq!(validate_callback_url(&long), Err(CallbackUrlError::TooLong));
        assert!(validate_callback_url("mailto:x@y").is_err());
    }
}
