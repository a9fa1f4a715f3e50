//! Bad uploads: each is refused with a 4xx RFC 9457 problem whose detail
//! names the parameter, line or column at fault, and none leaves anything
//! behind (no gyro, no run, no job).

mod common;

use common::api::{get_checked, post_csv};
use reqwest::StatusCode;
use serde_json::Value;

const OK_Q: &str = "sample_rate_hz=100&input=increment&unit=arcsec&frame_s=1";

/// A valid CSV of two axes at 100 Hz, `rows` long.
fn csv(rows: usize) -> Vec<u8> {
    let mut s = String::from("x,y\n");
    for i in 0..rows {
        let v = ((i * 7919) % 1000) as f64 / 1000.0 - 0.5;
        s.push_str(&format!("{v},{}\n", -v * 0.5 + 0.01));
    }
    s.into_bytes()
}

/// `rows` rows of 3 axes of f64le.
fn f64le(rows: usize) -> Vec<u8> {
    (0..rows * 3)
        .flat_map(|i| (((i * 31) % 17) as f64 * 0.01 - 0.08).to_le_bytes())
        .collect()
}

struct Case {
    what: &'static str,
    /// Raw (already percent-encoded) path segment.
    serial: String,
    query: String,
    content_type: Option<&'static str>,
    body: Vec<u8>,
    status: StatusCode,
    /// Every one of these must appear in the detail.
    detail: Vec<&'static str>,
}

fn case(
    what: &'static str,
    query: &str,
    content_type: &'static str,
    body: Vec<u8>,
    status: StatusCode,
    detail: &[&'static str],
) -> Case {
    Case {
        what,
        serial: "GYRO-1".into(),
        query: query.into(),
        content_type: Some(content_type),
        body,
        status,
        detail: detail.to_vec(),
    }
}

fn cases() -> Vec<Case> {
    let bad = StatusCode::BAD_REQUEST;
    let data = StatusCode::UNPROCESSABLE_ENTITY;
    let with_rate =
        |rate: &str| format!("sample_rate_hz={rate}&input=increment&unit=arcsec&frame_s=1");
    let mut cases = vec![
        case("empty body", OK_Q, "text/csv", Vec::new(), data, &["empty"]),
        case(
            "text in numbers",
            OK_Q,
            "text/csv",
            b"x,y\n1,2\n3,abc\n".to_vec(),
            data,
            &["line 3", "column \"y\"", "abc"],
        ),
        case(
            "NaN",
            OK_Q,
            "text/csv",
            b"x,y\n1,2\nNaN,3\n".to_vec(),
            data,
            &["line 3", "column \"x\"", "not finite"],
        ),
        case(
            "infinity",
            OK_Q,
            "text/csv",
            b"x,y\n1,2\n4,5\n6,inf\n".to_vec(),
            data,
            &["line 4", "column \"y\"", "not finite"],
        ),
        case(
            "a chosen column the header lacks",
            &format!("{OK_Q}&columns=x,q"),
            "text/csv",
            csv(300),
            data,
            &["parameter columns", "no column \"q\"", "\"x\", \"y\""],
        ),
        case(
            "an empty name in columns",
            &format!("{OK_Q}&columns=x,,y"),
            "text/csv",
            csv(300),
            bad,
            &["columns", "empty name"],
        ),
        case(
            "a time column in a unit not understood",
            OK_Q,
            "text/csv",
            b"Time (fortnights),x\n0,1\n1,2\n".to_vec(),
            data,
            &["line 1", "\"Time (fortnights)\"", "\"fortnights\""],
        ),
        case(
            "no sample rate and no time column",
            "input=increment&unit=arcsec&frame_s=1",
            "text/csv",
            csv(300),
            bad,
            &["sample_rate_hz", "required", "time column"],
        ),
        case(
            "columns for a binary body",
            "sample_rate_hz=100&input=increment&unit=arcsec&frame_s=1&format=f64le&axes=3&columns=x",
            "application/octet-stream",
            f64le(300),
            bad,
            &["columns", "f64le"],
        ),
        case(
            "a binary body without a sample rate",
            "input=increment&unit=arcsec&frame_s=1&format=f64le&axes=3",
            "application/octet-stream",
            f64le(300),
            bad,
            &["sample_rate_hz", "required", "f64le"],
        ),
        case(
            "ragged rows",
            OK_Q,
            "text/csv",
            b"x,y\n1,2\n3\n".to_vec(),
            data,
            &["line 3", "fields"],
        ),
        case(
            "header only",
            OK_Q,
            "text/csv",
            b"x,y\n".to_vec(),
            data,
            &["empty"],
        ),
        case(
            "zero sample_rate_hz",
            &with_rate("0"),
            "text/csv",
            csv(300),
            bad,
            &["sample_rate_hz", "positive"],
        ),
        case(
            "negative sample_rate_hz",
            &with_rate("-100"),
            "text/csv",
            csv(300),
            bad,
            &["sample_rate_hz", "positive"],
        ),
        case(
            "non-numeric sample_rate_hz",
            &with_rate("fast"),
            "text/csv",
            csv(300),
            bad,
            &["sample_rate_hz", "fast"],
        ),
        case(
            "infinite sample_rate_hz",
            &with_rate("inf"),
            "text/csv",
            csv(300),
            bad,
            &["sample_rate_hz", "finite"],
        ),
        case(
            "unknown input kind",
            "sample_rate_hz=100&input=velocity&unit=arcsec",
            "text/csv",
            csv(300),
            bad,
            &["parameter input", "velocity"],
        ),
        case(
            "unknown unit",
            "sample_rate_hz=100&input=increment&unit=furlong",
            "text/csv",
            csv(300),
            bad,
            &["parameter unit", "furlong"],
        ),
        case(
            "unit not fitting the kind",
            "sample_rate_hz=100&input=rate&unit=arcsec",
            "text/csv",
            csv(300),
            // Valid on their own, not together: 422.
            data,
            &["parameter unit", "rate"],
        ),
        case(
            "too short for one frame",
            "sample_rate_hz=100&input=increment&unit=arcsec&frame_s=20",
            "text/csv",
            csv(300),
            data,
            &["frame", "20"],
        ),
        case(
            "zero frame_s",
            "sample_rate_hz=100&input=increment&unit=arcsec&frame_s=0",
            "text/csv",
            csv(300),
            bad,
            &["frame_s"],
        ),
        case(
            "truncated binary",
            "sample_rate_hz=100&input=increment&unit=arcsec&frame_s=1&format=f64le&axes=3",
            "application/octet-stream",
            {
                let mut b = f64le(300);
                b.truncate(b.len() - 5);
                b
            },
            data,
            &["truncated", "24", "3 axes"],
        ),
        case(
            "unknown binary format",
            "sample_rate_hz=100&input=increment&unit=arcsec&format=f16be&axes=3",
            "application/octet-stream",
            f64le(300),
            bad,
            &["parameter format", "f16be"],
        ),
        case(
            "octet-stream without format",
            "sample_rate_hz=100&input=increment&unit=arcsec&axes=3",
            "application/octet-stream",
            f64le(300),
            // Valid on their own, not together: 422.
            data,
            &["parameter format", "required"],
        ),
        case(
            "binary format with a CSV content type",
            "sample_rate_hz=100&input=increment&unit=arcsec&format=f64le",
            "text/csv",
            csv(300),
            // Valid on their own, not together: 422.
            data,
            &["parameter format", "text/csv"],
        ),
        case(
            "zero axes",
            "sample_rate_hz=100&input=increment&unit=arcsec&format=f64le&axes=0",
            "application/octet-stream",
            f64le(300),
            bad,
            &["parameter axes"],
        ),
        case(
            "zero scale",
            "sample_rate_hz=100&input=increment&unit=arcsec&scale=0",
            "text/csv",
            csv(300),
            bad,
            &["parameter scale"],
        ),
        case(
            "bad started_at",
            "sample_rate_hz=100&input=increment&unit=arcsec&started_at=yesterday",
            "text/csv",
            csv(300),
            bad,
            &["parameter started_at", "yesterday"],
        ),
        case(
            "control characters in label",
            "sample_rate_hz=100&input=increment&unit=arcsec&label=a%0Ab",
            "text/csv",
            csv(300),
            bad,
            &["parameter label"],
        ),
        case(
            "wrong content type",
            OK_Q,
            "application/json",
            b"[1, 2, 3]".to_vec(),
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            &["application/json"],
        ),
        case(
            "unknown query parameter",
            "sample_rate_hz=100&input=increment&unit=arcsec&frmae_s=20",
            "text/csv",
            csv(300),
            bad,
            &["parameter frmae_s", "unknown"],
        ),
        case(
            "parameter given twice",
            "sample_rate_hz=100&sample_rate_hz=200&input=increment&unit=arcsec",
            "text/csv",
            csv(300),
            bad,
            &["parameter sample_rate_hz", "more than once"],
        ),
    ];
    cases.push(Case {
        what: "no content type",
        content_type: None,
        ..case(
            "",
            OK_Q,
            "text/csv",
            csv(300),
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            &["content type"],
        )
    });
    for (what, serial) in [
        ("serial with a path", "..%2Fetc"),
        ("serial with a space", "a%20b"),
        ("serial of 65 characters", &"a".repeat(65)),
        ("serial with SQL", "%27%3B%20DROP%20TABLE%20gyros%3B--"),
        ("serial with a dot first", ".hidden"),
    ] {
        cases.push(Case {
            what,
            serial: serial.to_string(),
            ..case("", OK_Q, "text/csv", csv(300), bad, &["parameter serial"])
        });
    }
    cases
}

/// Checks a problem answer: status, content type, the RFC 9457 members and
/// the words the detail must contain.
async fn assert_problem(
    resp: reqwest::Response,
    route: &str,
    status: StatusCode,
    words: &[&str],
    what: &str,
) -> Value {
    assert_eq!(resp.status(), status, "{what}");
    let ct = resp
        .headers()
        .get("content-type")
        .map(|v| v.to_str().unwrap().to_string());
    assert_eq!(ct.as_deref(), Some("application/problem+json"), "{what}");
    let body: Value = resp.json().await.expect("problem JSON");
    common::openapi::check_response("POST", route, status.as_u16(), &body);
    assert_eq!(body["status"], status.as_u16(), "{what}: {body}");
    assert!(
        body["type"]
            .as_str()
            .is_some_and(|t| t.starts_with("/problems/")),
        "{what}: {body}"
    );
    assert!(body["title"].is_string(), "{what}: {body}");
    let detail = body["detail"]
        .as_str()
        .unwrap_or_else(|| panic!("{what}: no detail in {body}"));
    for w in words {
        assert!(detail.contains(w), "{what}: detail {detail:?} lacks {w:?}");
    }
    // Nothing internal leaks.
    for leak in ["sqlite", "SELECT", "/tmp", "panicked"] {
        assert!(
            !detail.contains(leak),
            "{what}: detail leaks {leak:?}: {detail}"
        );
    }
    body
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_uploads_are_problems_and_store_nothing() {
    let app = common::spawn_app().await;
    let cases = cases();
    assert!(cases.len() >= 20);
    for c in cases {
        let mut req = app
            .client
            .post(app.url(&format!("/v1/gyros/{}/runs?{}", c.serial, c.query)))
            .body(c.body);
        if let Some(ct) = c.content_type {
            req = req.header("content-type", ct);
        }
        let resp = req.send().await.expect("request");
        assert_problem(resp, "/v1/gyros/{serial}/runs", c.status, &c.detail, c.what).await;
    }

    // Multipart: no parts, and a bad second part named by its index.
    let boundary = "XyZ";
    let empty = format!("--{boundary}--\r\n");
    let resp = app
        .client
        .post(app.url(&format!("/v1/gyros/GYRO-1/runs?{OK_Q}")))
        .header(
            "content-type",
            format!("multipart/form-data; boundary={boundary}"),
        )
        .body(empty)
        .send()
        .await
        .unwrap();
    assert_problem(
        resp,
        "/v1/gyros/{serial}/runs",
        StatusCode::UNPROCESSABLE_ENTITY,
        &["no parts"],
        "empty multipart",
    )
    .await;
    let part = |b: Vec<u8>| {
        reqwest::multipart::Part::bytes(b)
            .mime_str("text/csv")
            .unwrap()
    };
    let form = reqwest::multipart::Form::new()
        .part("a", part(csv(300)))
        .part("b", part(b"x,y\n1,2\n3,oops\n".to_vec()));
    let resp = app
        .client
        .post(app.url(&format!("/v1/gyros/GYRO-1/runs?{OK_Q}")))
        .multipart(form)
        .send()
        .await
        .unwrap();
    assert_problem(
        resp,
        "/v1/gyros/{serial}/runs",
        StatusCode::UNPROCESSABLE_ENTITY,
        &["part 2", "line 3", "oops"],
        "bad multipart part",
    )
    .await;

    // Hostile serials and ids on the read side too.
    for (path, route) in [
        ("/v1/gyros/..%2Fetc", "/v1/gyros/{serial}"),
        (
            "/v1/gyros/a%20b/coefficients",
            "/v1/gyros/{serial}/coefficients",
        ),
        ("/v1/runs/abc", "/v1/runs/{id}"),
        ("/v1/jobs/-1", "/v1/jobs/{id}"),
    ] {
        let (status, body) = get_checked(&app, route, path).await;
        assert_eq!(status, StatusCode::BAD_REQUEST, "{path}: {body}");
        let detail = body["detail"].as_str().unwrap();
        assert!(detail.starts_with("parameter "), "{path}: {detail}");
    }
    let (status, body) = get_checked(&app, "/v1/jobs", "/v1/jobs?staus=queued").await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    assert!(body["detail"].as_str().unwrap().contains("staus"), "{body}");

    // Nothing was stored.
    let (_, gyros) = get_checked(&app, "/v1/gyros", "/v1/gyros").await;
    assert_eq!(gyros["gyros"], serde_json::json!([]), "{gyros}");
    let (_, jobs) = get_checked(&app, "/v1/jobs", "/v1/jobs").await;
    assert_eq!(jobs["jobs"], serde_json::json!([]), "{jobs}");
    let (status, health) = get_checked(&app, "/healthz", "/healthz").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(health["status"], "ok");

    // And a valid upload still works.
    let created = common::api::upload_and_wait(&app, "GYRO-1", OK_Q, "text/csv", csv(300)).await;
    common::openapi::check_response("POST", "/v1/gyros/{serial}/runs", 202, &created);
    let (_, gyros) = get_checked(&app, "/v1/gyros", "/v1/gyros").await;
    assert_eq!(gyros["gyros"].as_array().unwrap().len(), 1);
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bodies_over_the_limit_are_413() {
    let app = common::spawn_app_in(tempfile::tempdir().unwrap(), |c| {
        c.max_body_bytes = 16 * 1024
    })
    .await;
    let big = csv(4000); // ~ 100 KB
    assert!(big.len() > 16 * 1024);
    let resp = app
        .client
        .post(app.url(&format!("/v1/gyros/GYRO-1/runs?{OK_Q}")))
        .header("content-type", "text/csv")
        .body(big.clone())
        .send()
        .await
        .expect("the server answers before reading everything");
    assert_problem(
        resp,
        "/v1/gyros/{serial}/runs",
        StatusCode::PAYLOAD_TOO_LARGE,
        &["16384"],
        "body over the limit",
    )
    .await;
    // The same limit holds for the parts of a multipart body together.
    let part = |b: Vec<u8>| {
        reqwest::multipart::Part::bytes(b)
            .mime_str("text/csv")
            .unwrap()
    };
    let form = reqwest::multipart::Form::new()
        .part("a", part(csv(400)))
        .part("b", part(big));
    let resp = app
        .client
        .post(app.url(&format!("/v1/gyros/GYRO-1/runs?{OK_Q}")))
        .multipart(form)
        .send()
        .await
        .expect("answer");
    assert_problem(
        resp,
        "/v1/gyros/{serial}/runs",
        StatusCode::PAYLOAD_TOO_LARGE,
        &["16384"],
        "multipart over the limit",
    )
    .await;
    // A body under the limit is fine.
    let resp = post_csv(&app, "GYRO-1", OK_Q, csv(400)).await;
    assert_eq!(resp.status(), StatusCode::ACCEPTED);
    let created: Value = resp.json().await.unwrap();
    common::openapi::check_response("POST", "/v1/gyros/{serial}/runs", 202, &created);
    let (_, jobs) = get_checked(&app, "/v1/jobs", "/v1/jobs").await;
    assert_eq!(
        jobs["jobs"].as_array().unwrap().len(),
        1,
        "only the valid upload made a job"
    );
    app.stop().await;
}
