//! LIMS webhooks, the pure parts: validation of a callback URL, the
//! policy of which targets may be reached (`policy`), the HMAC signature
//! of a delivery, the retry schedule, the JSON payload of a finished job
//! and the class an attempt's outcome is shown as. No I/O here: storage
//! keeps deliveries durable (`storage::deliveries`) and the worker sends
//! them (`worker::deliveries`).

mod backoff;
mod payload;
pub mod policy;
mod signature;

use thiserror::Error;

pub use backoff::Backoff;
pub use payload::{JobOutcome, build_payload};
pub use policy::{AllowEntry, AllowEntryError, Refusal, Route, WebhookPolicy};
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
    #[error("must be an absolute http:// or https:// URL: {0}")]
    NotAbsolute(String),
    #[error("scheme {0:?} is not supported; use http:// or https://")]
    Scheme(String),
    #[error("must name a host")]
    NoHost,
    #[error(
        "must not carry credentials (user or password before the host): they would be \
         shown with the job; authenticate the delivery by its X-Gyrocast-Signature"
    )]
    Credentials,
}

/// Checks a callback URL's form: absolute `http://` or `https://` with a
/// host and no user or password, at most [`MAX_URL_CHARS`] characters, no
/// control characters. Where it may go is [`WebhookPolicy`]'s business.
pub fn validate_callback_url(text: &str) -> Result<url::Url, CallbackUrlError> {
    if text.chars().count() > MAX_URL_CHARS {
        return Err(CallbackUrlError::TooLong);
    }
    if text.chars().any(char::is_control) {
        return Err(CallbackUrlError::ControlCharacter);
    }
    let parsed = url::Url::parse(text).map_err(|e| CallbackUrlError::NotAbsolute(e.to_string()))?;
    match parsed.scheme() {
        "http" | "https" => {}
        other => return Err(CallbackUrlError::Scheme(other.to_string())),
    }
    if parsed.host_str().is_none_or(str::is_empty) {
        return Err(CallbackUrlError::NoHost);
    }
    if !parsed.username().is_empty() || parsed.password().is_some() {
        return Err(CallbackUrlError::Credentials);
    }
    Ok(parsed)
}

/// The `host:port` a URL connects to (the port made explicit), which
/// concurrency is capped by; empty for a URL without a host.
pub fn target_of(url: &url::Url) -> String {
    match (url.host_str(), url.port_or_known_default()) {
        (Some(host), Some(port)) => format!("{host}:{port}"),
        (Some(host), None) => host.to_string(),
        _ => String::new(),
    }
}

/// `scheme://host[:port]` of a URL: what a non-admin key is shown of a
/// callback (a path or query may hold a receiver's token).
pub fn origin_of(url: &str) -> String {
    url::Url::parse(url)
        .map(|u| u.origin().ascii_serialization())
        .unwrap_or_default()
}

/// How an attempt ended, as shown to every key: an HTTP status class or
/// what kept an answer from coming.
pub mod class {
    /// No answer within the timeout.
    pub const TIMEOUT: &str = "timeout";
    /// No connection (refused, unreachable, name not resolved, TLS failed).
    pub const CONNECT: &str = "connect";
    /// The webhook policy refused the target; not retried.
    pub const REFUSED_BY_POLICY: &str = "refused-by-policy";
    /// Anything else (e.g. the connection broke mid-answer).
    pub const ERROR: &str = "error";

    /// "2xx" ... "5xx" for an HTTP status.
    pub fn of_status(status: u16) -> &'static str {
        match status {
            100..=199 => "1xx",
            200..=299 => "2xx",
            300..=399 => "3xx",
            400..=499 => "4xx",
            500..=599 => "5xx",
            _ => ERROR,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_http_and_https() {
        assert!(validate_callback_url("http://lims.lab:8000/hooks/gyro?x=1").is_ok());
        assert!(validate_callback_url("https://lims.lab/hooks").is_ok());
        assert!(validate_callback_url("HTTPS://LIMS.lab/").is_ok());
    }

    #[test]
    fn refuses_the_rest() {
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

    #[test]
    fn refuses_credentials() {
        for url in [
            "http://user:pw@lims.lab/hook",
            "http://user@lims.lab/hook",
            "http://:pw@lims.lab/hook",
            "https://a%40b:c@lims.lab/",
        ] {
            assert_eq!(
                validate_callback_url(url),
                Err(CallbackUrlError::Credentials),
                "{url}"
            );
        }
        // An @ in the path or query is not a credential.
        assert!(validate_callback_url("http://lims.lab/a@b?c=d@e").is_ok());
    }

    #[test]
    fn targets_and_origins() {
        let url = |s: &str| url::Url::parse(s).unwrap();
        assert_eq!(target_of(&url("http://LIMS.lab/x")), "lims.lab:80");
        assert_eq!(target_of(&url("https://lims.lab/x")), "lims.lab:443");
        assert_eq!(target_of(&url("http://[::1]:9000/")), "[::1]:9000");
        assert_eq!(target_of(&url("http://2130706433:9/")), "127.0.0.1:9");
        assert_eq!(
            origin_of("https://lims.lab:8443/hooks/T0/secret?token=x"),
            "https://lims.lab:8443"
        );
        assert_eq!(origin_of("http://lims.lab:80/h"), "http://lims.lab");
        assert_eq!(origin_of("not a url"), "");
    }

    #[test]
    fn status_classes() {
        assert_eq!(class::of_status(204), "2xx");
        assert_eq!(class::of_status(302), "3xx");
        assert_eq!(class::of_status(404), "4xx");
        assert_eq!(class::of_status(503), "5xx");
        assert_eq!(class::of_status(99), class::ERROR);
    }
}
