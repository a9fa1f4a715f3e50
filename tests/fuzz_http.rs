//! Property tests over every route's path and query parameters against a
//! live server with data: hostile values (SQL and CSV metacharacters, path
//! traversal, unicode and control characters, oversized and non-finite
//! numbers, broken percent-encoding) never give a 5xx. Every refusal is a
//! documented problem+json that names its parameter, and no answer leaks
//! SQL, file paths or stack traces.

mod common;

use std::sync::OnceLock;
use std::time::Duration;

use proptest::prelude::*;
use serde_json::Value;

struct Live {
    rt: tokio::runtime::Runtime,
    app: common::TestApp,
}

/// One server with one analysed run, shared by every case.
fn live() -> &'static Live {
    static LIVE: OnceLock<Live> = OnceLock::new();
    LIVE.get_or_init(|| {
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_all()
            .build()
            .unwrap();
        let app = rt.block_on(async {
            let app = common::spawn_app().await;
            let csv = common::sim::rate_csv(app.dir.path(), "seed.csv", "x", 200, None);
            let resp = common::api::post_csv(&app, "SN-1", common::sim::RATE_Q, csv).await;
            let v: Value = resp.json().await.unwrap();
            common::wait_job(
                &app,
                v["job"]["id"].as_i64().unwrap(),
                Duration::from_secs(60),
            )
            .await;
            app
        });
        Live { rt, app }
    })
}

/// Percent-encodes every byte that is not unreserved (RFC 3986).
fn encode(s: &str) -> String {
    s.bytes()
        .map(|b| {
            if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
                (b as char).to_string()
            } else {
                format!("%{b:02X}")
            }
        })
        .collect()
}

fn hostile() -> impl Strategy<Value = String> {
    prop_oneof![
        Just(String::new()),
        Just("x".to_string()),
        Just("N".to_string()),
        Just("improved".to_string()),
        Just("' OR 1=1 --".to_string()),
        Just("1; DROP TABLE runs".to_string()),
        Just("\"),(1,2);--".to_string()),
        Just("../../../../etc/passwd".to_string()),
        Just("%00".to_string()),
        Just("1e999".to_string()),
        Just("-0".to_string()),
        Just("NaN".to_string()),
        Just("99999999999999999999999999".to_string()),
        Just("-9223372036854775808".to_string()),
        Just("2026-13-45T99:99:99Z".to_string()),
        Just("2026-01-01T00:00:00Z".to_string()),
        any::<i64>().prop_map(|v| v.to_string()),
        any::<f64>().prop_map(|v| v.to_string()),
        "[0-9]{1,3}",
        "\\PC{0,20}",
        "[\u{0}-\u{1f}\u{7f}\u{202e}\u{feff}]{1,5}",
        "[a-zA-Z0-9._-]{1,80}",
    ]
}

/// A hostile value for a path segment. "." and ".." are left out: URL
/// clients resolve dot segments before sending (RFC 3986 section 5.2.4),
/// so such a request reaches another route than the one under test.
fn hostile_segment() -> impl Strategy<Value = String> {
    hostile().prop_filter("a dot segment is resolved by the client", |s| {
        s != "." && s != ".."
    })
}

/// (route template, concrete path, query parameter names it takes)
fn route() -> impl Strategy<Value = (&'static str, String, &'static [&'static str])> {
    let serial = prop_oneof![Just("SN-1".to_string()), hostile_segment()];
    let id = prop_oneof![Just("1".to_string()), hostile_segment()];
    (0usize..9, serial, id).prop_map(|(r, serial, id)| {
        let s = encode(&serial);
        let i = encode(&id);
        match r {
            0 => ("/v1/gyros/{serial}", format!("/v1/gyros/{s}"), &[][..]),
            1 => (
                "/v1/gyros/{serial}/coefficients",
                format!("/v1/gyros/{s}/coefficients"),
                &["axis", "coef", "from", "to"][..],
            ),
            2 => (
                "/v1/gyros/{serial}/forecast",
                format!("/v1/gyros/{s}/forecast"),
                &["axis", "coef", "model", "horizon", "holdout", "last"][..],
            ),
            3 => (
                "/v1/fleet",
                "/v1/fleet".to_string(),
                &["coef", "axis", "horizon", "threshold", "model"][..],
            ),
            4 => (
                "/v1/jobs",
                "/v1/jobs".to_string(),
                &["status", "serial", "limit", "cursor"][..],
            ),
            5 => ("/v1/runs/{id}", format!("/v1/runs/{i}"), &[][..]),
            6 => (
                "/v1/runs/{id}/analysis",
                format!("/v1/runs/{i}/analysis"),
                &[][..],
            ),
            7 => ("/v1/jobs/{id}", format!("/v1/jobs/{i}"), &[][..]),
            _ => ("/v1/batches/{id}", format!("/v1/batches/{i}"), &[][..]),
        }
    })
}

const LEAKS: &[&str] = &[
    "sqlx",
    "sqlite",
    "SELECT ",
    "INSERT ",
    "UPDATE ",
    "/tmp/",
    "/root",
    "panicked",
    ".rs:",
    "backtrace",
    "src/",
];

fn check(method: &str, route: &str, status: u16, headers: &reqwest::header::HeaderMap, text: &str) {
    assert!(status < 500, "{method} {route}: {status} {text}");
    for leak in LEAKS {
        assert!(
            !text.to_lowercase().contains(&leak.to_lowercase()),
            "{method} {route}: the answer leaks {leak:?}: {text}"
        );
    }
    let body: Value = serde_json::from_str(text).unwrap_or_else(|_| panic!("not JSON: {text}"));
    if status >= 400 {
        assert_eq!(headers["content-type"], "application/problem+json");
        assert!(!body["detail"].as_str().unwrap_or("").is_empty(), "{body}");
    }
    common::openapi::check_response(method, route, status, &body);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn hostile_paths_and_queries_get_documented_answers(
        (template, path, names) in route(),
        values in proptest::collection::vec(hostile(), 0..5),
        extra in proptest::option::of(("[a-z_]{1,10}", hostile())),
        broken in proptest::option::of(prop_oneof![
            Just("%zz"), Just("%"), Just("&&&"), Just("="), Just("coef=N&coef=B"), Just("axis=%C0%AF")
        ]),
    ) {
        let live = live();
        let mut pairs: Vec<String> = names
            .iter()
            .zip(&values)
            .map(|(n, v)| format!("{n}={}", encode(v)))
            .collect();
        if let Some((k, v)) = &extra {
            pairs.push(format!("{k}={}", encode(v)));
        }
        if let Some(b) = broken {
            pairs.push(b.to_string());
        }
        let url = if pairs.is_empty() {
            live.app.url(&path)
        } else {
            live.app.url(&format!("{path}?{}", pairs.join("&")))
        };
        let (status, headers, text) = live.rt.block_on(async {
            let resp = live.app.client.get(&url).send().await.unwrap();
            let status = resp.status().as_u16();
            let headers = resp.headers().clone();
            (status, headers, resp.text().await.unwrap())
        });
        check("GET", template, status, &headers, &text);
    }

    #[test]
    fn hostile_upload_parameters_get_documented_answers(
        serial in prop_oneof![Just("SN-2".to_string()), hostile_segment()],
        values in proptest::collection::vec(hostile(), 0..9),
        content_type in prop_oneof![
            Just("text/csv"), Just("application/octet-stream"), Just("application/json"), Just("text/csv; charset=latin-1"), Just("multipart/form-data; boundary=x")
        ],
        body in prop_oneof![
            Just(b"rate\n0.1\n0.2\n".to_vec()),
            proptest::collection::vec(any::<u8>(), 0..256),
        ],
    ) {
        const NAMES: [&str; 9] = [
            "sample_rate_hz", "input", "unit", "format", "axes", "scale", "frame_s", "started_at", "label",
        ];
        let live = live();
        let query: Vec<String> = NAMES
            .iter()
            .zip(&values)
            .map(|(n, v)| format!("{n}={}", encode(v)))
            .collect();
        let url = live
            .app
            .url(&format!("/v1/gyros/{}/runs?{}", encode(&serial), query.join("&")));
        let (status, headers, text) = live.rt.block_on(async {
            let resp = live
                .app
                .client
                .post(&url)
                .header("content-type", content_type)
                .body(body)
                .send()
                .await
                .unwrap();
            let status = resp.status().as_u16();
            let headers = resp.headers().clone();
            (status, headers, resp.text().await.unwrap())
        });
        check("POST", "/v1/gyros/{serial}/runs", status, &headers, &text);
    }

    #[test]
    fn hostile_reanalyze_parameters_get_documented_answers(
        values in proptest::collection::vec(hostile(), 0..3),
    ) {
        let live = live();
        let query: Vec<String> = ["frame_s", "step_s", "taus"]
            .iter()
            .zip(&values)
            .map(|(n, v)| format!("{n}={}", encode(v)))
            .collect();
        let url = live.app.url(&format!("/v1/gyros/SN-1/reanalyze?{}", query.join("&")));
        let (status, headers, text) = live.rt.block_on(async {
            let resp = live.app.client.post(&url).send().await.unwrap();
            let status = resp.status().as_u16();
            let headers = resp.headers().clone();
            (status, headers, resp.text().await.unwrap())
        });
        check("POST", "/v1/gyros/{serial}/reanalyze", status, &headers, &text);
    }
}
