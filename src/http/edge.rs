//! Checks at the edge, before a request reaches authentication or a
//! handler: what a browser on another site, a DNS-rebinding page or a
//! malformed client could otherwise slip in.
//!
//! - On a loopback bind, the `Host` must be a loopback name or address (or
//!   one the operator allowed): a rebinding page's `Host: attacker.example`
//!   is refused, so it cannot read answers through the victim's browser.
//! - A state-changing request whose `Origin` is not the server's own is
//!   refused; so is a form-like post (urlencoded, multipart, text/plain:
//!   the types a cross-site form can send without a CORS preflight) that
//!   carries neither an API key nor the custom `X-Gyrocast-Client` header.
//! - Header count and size over the documented limits: 431 problem+json.
//! - A `Content-Length` over the body limit: 413 before anything is read.
//! - `Content-Encoding` other than gzip, zstd or identity: 415.
//! - Two `Authorization` headers: 400 (which one would count is a guess).
//!
//! [`sanitize_request_id`] replaces a client's `x-request-id` that is too
//! long or holds unsafe characters, so logs stay one short line each.

use axum::extract::{Request, State};
use axum::http::{HeaderMap, HeaderValue, Method, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::problem::{ApiError, problem_response};

/// The custom header that marks a request as sent by a program rather
/// than by a cross-site form; any value.
pub const CLIENT_HEADER: &str = "x-gyrocast-client";
/// Also accepted as the custom header (the widespread convention).
const REQUESTED_WITH: &str = "x-requested-with";

/// Longest request id kept from a client.
pub const MAX_REQUEST_ID: usize = 128;

/// What the edge checks need to know about the server.
#[derive(Debug, Clone)]
pub struct EdgePolicy {
    /// The server listens on loopback only: check `Host`.
    pub loopback_only: bool,
    /// Host names (lower case, no port) accepted besides loopback ones,
    /// e.g. the name a local reverse proxy forwards.
    pub allowed_hosts: Vec<String>,
    /// Request line and headers, bytes (431 above).
    pub max_header_bytes: usize,
    /// Header fields (431 above).
    pub max_headers: usize,
    /// Largest body, bytes (413 above).
    pub max_body_bytes: u64,
}

/// The edge checks; see the module doc.
pub async fn guard(
    State(policy): State<std::sync::Arc<EdgePolicy>>,
    mut req: Request,
    next: Next,
) -> Response {
    match check(&policy, &mut req) {
        Ok(()) => next.run(req).await,
        // A body over the limit is never read: the answer closes the
        // connection.
        Err(resp) if resp.status() == StatusCode::PAYLOAD_TOO_LARGE => *resp,
        Err(resp) => {
            super::body::drain_for(req.into_body(), super::body::DRAIN_TIME).await;
            *resp
        }
    }
}

fn check(policy: &EdgePolicy, req: &mut Request) -> Result<(), Box<Response>> {
    let headers = req.headers();
    header_limits(policy, req).map_err(Box::new)?;
    let host = request_host(req);
    if policy.loopback_only
        && let Some(host) = &host
        && !host_allowed(policy, host)
    {
        return Err(Box::new(refuse(
            StatusCode::MISDIRECTED_REQUEST,
            "host-not-allowed",
            "Host not allowed",
            &format!(
                "this server listens on loopback and answers only to loopback host names; \
                 Host {:?} is not one (a DNS-rebinding page would send such a Host). \
                 An operator can allow a name with --allow-host",
                clip(host)
            ),
        )));
    }
    if headers.get_all(header::AUTHORIZATION).iter().count() > 1 {
        return Err(Box::new(
            ApiError::param(
                "Authorization",
                "given more than once; send one Authorization: Bearer <key>",
            )
            .into_response(),
        ));
    }
    if !is_safe_method(req.method()) {
        same_origin(headers, host.as_deref()).map_err(Box::new)?;
        not_a_bare_form(headers).map_err(Box::new)?;
    }
    content_length(policy, headers).map_err(Box::new)?;
    content_encoding(req.headers_mut()).map_err(Box::new)?;
    Ok(())
}

fn is_safe_method(m: &Method) -> bool {
    matches!(*m, Method::GET | Method::HEAD | Method::OPTIONS)
}

fn refuse(status: StatusCode, slug: &str, title: &str, detail: &str) -> Response {
    problem_response(status, slug, title, detail)
}

/// Header count and size, as the connection layer would count them; the
/// connection layer's own limits sit higher, so these answers can be
/// problem+json.
fn header_limits(policy: &EdgePolicy, req: &Request) -> Result<(), Response> {
    let headers = req.headers();
    let count = headers.len();
    let bytes: usize = req.method().as_str().len()
        + req.uri().to_string().len()
        + headers
            .iter()
            .map(|(k, v)| k.as_str().len() + v.len() + 4)
            .sum::<usize>();
    if count > policy.max_headers || bytes > policy.max_header_bytes {
        return Err(refuse(
            StatusCode::REQUEST_HEADER_FIELDS_TOO_LARGE,
            "headers-too-large",
            "Request headers too large",
            &format!(
                "the request has {count} header fields and {bytes} bytes of request line and headers; \
                 at most {} fields and {} bytes are accepted",
                policy.max_headers, policy.max_header_bytes
            ),
        ));
    }
    Ok(())
}

/// The host the client addressed (lower case, without port): the
/// absolute URI's authority, else the `Host` header.
fn request_host(req: &Request) -> Option<String> {
    let authority = req
        .uri()
        .authority()
        .map(|a| a.as_str().to_string())
        .or_else(|| {
            req.headers()
                .get(header::HOST)
                .map(|h| String::from_utf8_lossy(h.as_bytes()).into_owned())
        })?;
    Some(authority.to_ascii_lowercase())
}

/// `host[:port]` without the port; IPv6 literals keep their brackets off.
fn host_without_port(authority: &str) -> &str {
    if let Some(rest) = authority.strip_prefix('[') {
        return rest.split(']').next().unwrap_or(rest);
    }
    match authority.rsplit_once(':') {
        Some((h, port)) if port.chars().all(|c| c.is_ascii_digit()) => h,
        _ => authority,
    }
}

fn host_allowed(policy: &EdgePolicy, authority: &str) -> bool {
    let host = host_without_port(authority).trim_end_matches('.');
    if host == "localhost" || host.ends_with(".localhost") {
        return true;
    }
    if let Ok(ip) = host.parse::<std::net::IpAddr>() {
        return ip.is_loopback();
    }
    policy.allowed_hosts.iter().any(|h| h == host)
}

/// A state-changing request from a page: its `Origin` (and, where sent,
/// `Sec-Fetch-Site`) must say it is the server's own.
fn same_origin(headers: &HeaderMap, host: Option<&str>) -> Result<(), Response> {
    if let Some(site) = headers.get("sec-fetch-site")
        && !matches!(site.as_bytes(), b"same-origin" | b"none")
    {
        return Err(cross_site(&format!(
            "Sec-Fetch-Site is {:?}",
            String::from_utf8_lossy(site.as_bytes())
        )));
    }
    let Some(origin) = headers.get(header::ORIGIN) else {
        return Ok(());
    };
    let origin = String::from_utf8_lossy(origin.as_bytes()).to_ascii_lowercase();
    // https too: the page may come through a TLS proxy on the same host.
    let own = host.map(|h| format!("http://{h}"));
    let same = host.is_some_and(|h| {
        origin.strip_prefix("http://") == Some(h) || origin.strip_prefix("https://") == Some(h)
    });
    if same {
        return Ok(());
    }
    Err(cross_site(&format!(
        "Origin {:?} is not this server's ({})",
        clip(&origin),
        own.as_deref().unwrap_or("unknown")
    )))
}

fn cross_site(why: &str) -> Response {
    refuse(
        StatusCode::FORBIDDEN,
        "cross-site",
        "Cross-site request refused",
        &format!("{why}: a page on another site cannot change data here; nothing was stored"),
    )
}

/// Form-like posts need a key or the custom header: a cross-site HTML form
/// can send these media types without the browser asking the server first,
/// but it can add neither header.
fn not_a_bare_form(headers: &HeaderMap) -> Result<(), Response> {
    let media = super::body::media_type(headers);
    let form_like = matches!(
        media.as_deref(),
        Some("application/x-www-form-urlencoded" | "multipart/form-data" | "text/plain")
    );
    let vouched = headers.contains_key(header::AUTHORIZATION)
        || headers.contains_key(CLIENT_HEADER)
        || headers.contains_key(REQUESTED_WITH);
    if form_like && !vouched {
        return Err(refuse(
            StatusCode::FORBIDDEN,
            "cross-site",
            "Cross-site request refused",
            &format!(
                "a {} post needs an API key or the header X-Gyrocast-Client (any value), \
                 which a cross-site form cannot send; nothing was stored",
                media.unwrap_or_default()
            ),
        ));
    }
    Ok(())
}

fn content_length(policy: &EdgePolicy, headers: &HeaderMap) -> Result<(), Response> {
    let Some(value) = headers.get(header::CONTENT_LENGTH) else {
        return Ok(());
    };
    let length = value
        .to_str()
        .ok()
        .and_then(|v| v.trim().parse::<u64>().ok());
    match length {
        Some(n) if n > policy.max_body_bytes => {
            let mut resp = ApiError::PayloadTooLarge {
                limit_bytes: policy.max_body_bytes,
            }
            .into_response();
            // The body is not read: the connection cannot be reused.
            resp.headers_mut()
                .insert(header::CONNECTION, HeaderValue::from_static("close"));
            Err(resp)
        }
        _ => Ok(()),
    }
}

/// Normalises `Content-Encoding` for the decompression layer behind:
/// gzip and zstd are decoded there, identity is dropped, anything else
/// (other codings, or a list of several) is 415.
fn content_encoding(headers: &mut HeaderMap) -> Result<(), Response> {
    let values: Vec<String> = headers
        .get_all(header::CONTENT_ENCODING)
        .iter()
        .flat_map(|v| {
            String::from_utf8_lossy(v.as_bytes())
                .split(',')
                .map(|s| s.trim().to_ascii_lowercase())
                .filter(|s| !s.is_empty() && s != "identity")
                .collect::<Vec<_>>()
        })
        .collect();
    headers.remove(header::CONTENT_ENCODING);
    match values.as_slice() {
        [] => Ok(()),
        [one] if one == "gzip" || one == "zstd" => {
            headers.insert(
                header::CONTENT_ENCODING,
                HeaderValue::from_str(one).map_err(|_| ApiError::Internal.into_response())?,
            );
            Ok(())
        }
        _ => Err(refuse(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "unsupported-encoding",
            "Unsupported content encoding",
            &format!(
                "Content-Encoding {:?} is not supported: send gzip, zstd or an uncompressed body",
                clip(&values.join(", "))
            ),
        )),
    }
}

/// Keeps a client's `x-request-id` only when it is 1 to
/// [`MAX_REQUEST_ID`] characters of `A-Z a-z 0-9 . _ : -`; otherwise it is
/// dropped, and the next layer gives the request a fresh id.
pub async fn sanitize_request_id(mut req: Request) -> Request {
    let headers = req.headers_mut();
    let ids = headers.get_all("x-request-id").iter().count();
    let ok = ids == 1
        && headers.get("x-request-id").is_some_and(|v| {
            let b = v.as_bytes();
            !b.is_empty()
                && b.len() <= MAX_REQUEST_ID
                && b.iter()
                    .all(|c| c.is_ascii_alphanumeric() || matches!(c, b'.' | b'_' | b':' | b'-'))
        });
    if !ok {
        headers.remove("x-request-id");
    }
    req
}

/// `X-Content-Type-Options: nosniff` on every answer, so a browser never
/// runs an SVG chart or a CSV export as something else.
pub async fn nosniff(mut resp: Response) -> Response {
    resp.headers_mut().insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    resp
}

/// Echoed client text, short and printable.
fn clip(s: &str) -> String {
    s.chars().filter(|c| !c.is_control()).take(64).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn policy() -> EdgePolicy {
        EdgePolicy {
            loopback_only: true,
            allowed_hosts: vec!["gyro.lab".into()],
            max_header_bytes: 32 * 1024,
            max_headers: 64,
            max_body_bytes: 1024,
        }
    }

    #[test]
    fn loopback_hosts_only() {
        let p = policy();
        for ok in [
            "127.0.0.1:8080",
            "127.3.2.1",
            "localhost:8080",
            "LOCALHOST",
            "app.localhost",
            "[::1]:8080",
            "gyro.lab:80",
            "localhost.",
        ] {
            assert!(host_allowed(&p, &ok.to_ascii_lowercase()), "{ok}");
        }
        for bad in [
            "attacker.example",
            "attacker.example:8080",
            "10.0.0.1:8080",
            "[::ffff:8.8.8.8]",
            "localhost.attacker.example",
            "127.0.0.1.nip.io",
            "gyro.lab.evil",
        ] {
            assert!(!host_allowed(&p, bad), "{bad}");
        }
    }

    fn headers(pairs: &[(&str, &str)]) -> HeaderMap {
        let mut h = HeaderMap::new();
        for (k, v) in pairs {
            h.append(
                axum::http::HeaderName::from_bytes(k.as_bytes()).unwrap(),
                HeaderValue::from_str(v).unwrap(),
            );
        }
        h
    }

    #[test]
    fn origins() {
        let own = Some("127.0.0.1:8080");
        assert!(same_origin(&headers(&[]), own).is_ok());
        assert!(same_origin(&headers(&[("origin", "http://127.0.0.1:8080")]), own).is_ok());
        assert!(same_origin(&headers(&[("origin", "https://127.0.0.1:8080")]), own).is_ok());
        for bad in [
            "http://attacker.example",
            "null",
            "http://127.0.0.1:9999",
            "http://127.0.0.1",
        ] {
            let resp = same_origin(&headers(&[("origin", bad)]), own).unwrap_err();
            assert_eq!(resp.status(), StatusCode::FORBIDDEN, "{bad}");
        }
        assert!(same_origin(&headers(&[("sec-fetch-site", "cross-site")]), own).is_err());
        assert!(same_origin(&headers(&[("sec-fetch-site", "same-origin")]), own).is_ok());
    }

    #[test]
    fn bare_forms_need_a_key_or_the_header() {
        for media in [
            "multipart/form-data; boundary=x",
            "application/x-www-form-urlencoded",
            "text/plain",
        ] {
            assert!(
                not_a_bare_form(&headers(&[("content-type", media)])).is_err(),
                "{media}"
            );
            assert!(
                not_a_bare_form(&headers(&[
                    ("content-type", media),
                    ("x-gyrocast-client", "1")
                ]))
                .is_ok()
            );
            assert!(
                not_a_bare_form(&headers(&[
                    ("content-type", media),
                    ("authorization", "Bearer k")
                ]))
                .is_ok()
            );
        }
        assert!(not_a_bare_form(&headers(&[("content-type", "text/csv")])).is_ok());
        assert!(not_a_bare_form(&headers(&[])).is_ok());
    }

    #[test]
    fn encodings() {
        let mut h = headers(&[("content-encoding", "GZIP")]);
        assert!(content_encoding(&mut h).is_ok());
        assert_eq!(h.get("content-encoding").unwrap(), "gzip");
        let mut h = headers(&[("content-encoding", "identity")]);
        assert!(content_encoding(&mut h).is_ok());
        assert!(h.get("content-encoding").is_none());
        for bad in ["foo", "br", "gzip, zstd", "deflate"] {
            let mut h = headers(&[("content-encoding", bad)]);
            let resp = content_encoding(&mut h).unwrap_err();
            assert_eq!(resp.status(), StatusCode::UNSUPPORTED_MEDIA_TYPE, "{bad}");
        }
    }

    #[test]
    fn oversized_content_length_is_413_at_once() {
        let p = policy();
        assert!(content_length(&p, &headers(&[("content-length", "1024")])).is_ok());
        let resp = content_length(&p, &headers(&[("content-length", "10737418240")])).unwrap_err();
        assert_eq!(resp.status(), StatusCode::PAYLOAD_TOO_LARGE);
        assert_eq!(resp.headers()["connection"], "close");
    }
}
