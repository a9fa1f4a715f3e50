//! LIMS webhooks end to end: a receiver on loopback that refuses the first
//! deliveries, signature checked with an independent HMAC, attempts shown
//! on the job; a delivery pending across a `kill -9` of the real binary,
//! sent after the restart; and the hardening of issue 9: the webhook
//! policy refusing loopback, private and other internal targets in every
//! spelling at upload (400, nothing stored) and at send time, credentials
//! in URLs refused, what keys without the admin role see of a callback,
//! and https to a receiver whose certificate comes from a private CA
//! trusted with `--webhook-ca`.

mod common;

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use axum::body::Bytes;
use axum::http::{HeaderMap, StatusCode};
use common::ServerProcess;
use hmac::{Hmac, KeyInit, Mac};
use serde_json::Value;
use sha2::Sha256;

/// What the receiver saw: headers and body of each request.
type Seen = Arc<Mutex<Vec<(HeaderMap, Bytes)>>>;

/// A webhook receiver on `listener`: answers `statuses[i]` to the i-th
/// request (200 past the end).
async fn receiver(listener: tokio::net::TcpListener, statuses: Vec<u16>) -> Seen {
    let seen: Seen = Arc::default();
    let app = {
        let seen = seen.clone();
        axum::Router::new().route(
            "/hook",
            axum::routing::post(move |headers: HeaderMap, body: Bytes| {
                let seen = seen.clone();
                let statuses = statuses.clone();
                async move {
                    let mut s = seen.lock().unwrap();
                    let status = statuses.get(s.len()).copied().unwrap_or(200);
                    s.push((headers, body));
                    StatusCode::from_u16(status).unwrap()
                }
            }),
        )
    };
    tokio::spawn(async move {
        axum::serve(listener, app).await.unwrap();
    });
    seen
}

/// HMAC-SHA256 computed here, independently of gyrocast's code.
fn expected_signature(secret: &str, body: &[u8]) -> String {
    let mut mac = Hmac::<Sha256>::new_from_slice(secret.as_bytes()).unwrap();
    mac.update(body);
    let hex: String = mac
        .finalize()
        .into_bytes()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    format!("sha256={hex}")
}

/// A short 1-axis recording of angle increments, f64le, 100 Hz.
fn recording(dir: &std::path::Path, seed: u32) -> Vec<u8> {
    let seed = seed.to_string();
    common::sim::simulated(
        dir,
        &format!("r{seed}.f64le"),
        &[
            "--rate",
            "100",
            "--duration-s",
            "200",
            "--axes",
            "x",
            "--format",
            "f64le",
            "--input",
            "increment",
            "--unit",
            "arcsec",
            "--n",
            "0.01",
            "--b",
            "0.005",
            "--seed",
            &seed,
        ],
    )
}

const QUERY: &str = "sample_rate_hz=100&input=increment&unit=arcsec&format=f64le&axes=1&frame_s=20";

async fn upload(client: &reqwest::Client, base: &str, body: Vec<u8>, callback: &str) -> i64 {
    let callback: String = form_urlencoded::byte_serialize(callback.as_bytes()).collect();
    let resp = client
        .post(format!(
            "{base}/v1/gyros/SN-HOOK/runs?{QUERY}&callback_url={callback}"
        ))
        .header("content-type", "application/octet-stream")
        .body(body)
        .send()
        .await
        .unwrap();
    let status = resp.status().as_u16();
    let created: Value = resp.json().await.unwrap();
    common::openapi::check_response("POST", "/v1/gyros/{serial}/runs", status, &created);
    assert_eq!(status, 202, "{created}");
    created["job"]["id"].as_i64().unwrap()
}

async fn get_job(client: &reqwest::Client, base: &str, id: i64) -> Value {
    let resp = client
        .get(format!("{base}/v1/jobs/{id}"))
        .send()
        .await
        .unwrap();
    let status = resp.status().as_u16();
    let job: Value = resp.json().await.unwrap();
    common::openapi::check_response("GET", "/v1/jobs/{id}", status, &job);
    assert_eq!(status, 200, "{job}");
    job
}

/// Polls the job until `done` holds of it.
async fn wait_for(
    client: &reqwest::Client,
    base: &str,
    id: i64,
    limit: Duration,
    what: &str,
    done: impl Fn(&Value) -> bool,
) -> Value {
    let deadline = Instant::now() + limit;
    loop {
        let job = get_job(client, base, id).await;
        if done(&job) {
            return job;
        }
        assert!(Instant::now() < deadline, "{what}: {job}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

fn statuses(job: &Value) -> Vec<Value> {
    job["callback"]["attempts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["status"].clone())
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn retried_until_2xx_signed_and_visible_on_the_job() {
    const SECRET: &str = "lab-secret-1";
    let hook = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let hook_url = format!("http://{}/hook", hook.local_addr().unwrap());
    let seen = receiver(hook, vec![500, 500, 200]).await;
    let app = common::spawn_app_in(tempfile::tempdir().unwrap(), |c| {
        c.webhook_secret = Some(SECRET.into());
        c.webhook_backoff.base = Duration::from_millis(100);
        c.webhook_allow = vec!["127.0.0.1".parse().unwrap()];
    })
    .await;
    let body = recording(app.dir.path(), 1);
    let id = upload(&app.client, &app.base, body, &hook_url).await;

    let job = wait_for(
        &app.client,
        &app.base,
        id,
        Duration::from_secs(60),
        "delivered",
        |j| j["callback"]["state"] == "delivered",
    )
    .await;
    assert_eq!(job["status"], "succeeded");
    assert_eq!(job["callback"]["url"], hook_url.as_str());
    assert_eq!(statuses(&job), [500, 500, 200]);
    assert_eq!(job["callback"]["attempt_count"], 3);
    assert_eq!(job["callback"]["detail"], "full");
    let attempts = job["callback"]["attempts"].as_array().unwrap();
    let classes: Vec<&str> = attempts
        .iter()
        .map(|a| a["class"].as_str().unwrap())
        .collect();
    assert_eq!(classes, ["5xx", "5xx", "2xx"]);
    assert!(attempts[0]["error"].as_str().unwrap().contains("500"));
    assert_eq!(attempts[2]["error"], Value::Null);

    let seen = seen.lock().unwrap().clone();
    assert_eq!(seen.len(), 3, "exactly three deliveries");
    let delivery = job["callback"]["delivery_id"].as_str().unwrap();
    for (headers, body) in &seen {
        assert_eq!(headers["x-gyrocast-event"], "job.finished");
        assert_eq!(headers["x-gyrocast-delivery"], delivery);
        assert_eq!(headers["content-type"], "application/json");
        assert_eq!(
            headers["x-gyrocast-signature"].to_str().unwrap(),
            expected_signature(SECRET, body),
        );
        assert_eq!(body, &seen[0].1, "every retry sends the same bytes");
    }
    assert_ne!(
        seen[2].0["x-gyrocast-signature"].to_str().unwrap(),
        expected_signature("another secret", &seen[2].1)
    );
    let payload: Value = serde_json::from_slice(&seen[2].1).unwrap();
    assert_eq!(payload["job_id"], id);
    assert_eq!(payload["run_id"], job["run_id"]);
    assert_eq!(payload["serial"], "SN-HOOK");
    assert_eq!(payload["status"], "succeeded");
    assert_eq!(payload["attempts"], 1);
    assert_eq!(payload["finished_at"], job["finished_at"]);
    let x = &payload["summary"]["axes"][0];
    assert_eq!(x["axis"], "x");
    assert!(x["N"].as_f64().unwrap() > 0.0, "{payload}");
    assert_eq!(payload["summary"]["units"]["N"], "deg/sqrt(h)");
    assert_eq!(
        payload["summary"]["method_version"],
        gyrocast::analysis::method::METHOD_VERSION
    );
    // A term is a number or, when the run does not resolve it, null with
    // the reason: never a 0 a LIMS would store as a measurement.
    for term in ["Q", "N", "B", "K", "R"] {
        match x[term].as_f64() {
            Some(v) => assert!(v > 0.0, "{term}: {payload}"),
            None => {
                let reason = x["unresolved"][term].as_str().unwrap_or_default();
                assert!(
                    reason.starts_with(&format!("{term} not resolved")),
                    "{payload}"
                );
            }
        }
    }

    // A job without a callback shows null.
    let other = recording(app.dir.path(), 2);
    let resp = app
        .client
        .post(app.url(&format!("/v1/gyros/SN-HOOK/runs?{QUERY}")))
        .header("content-type", "application/octet-stream")
        .body(other)
        .send()
        .await
        .unwrap();
    let created: Value = resp.json().await.unwrap();
    let plain = get_job(
        &app.client,
        &app.base,
        created["job"]["id"].as_i64().unwrap(),
    )
    .await;
    assert_eq!(plain["callback"], Value::Null);
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_callback_urls_are_400_naming_the_parameter() {
    let app = common::spawn_app().await;
    let long = format!("http://lims/{}", "a".repeat(2000));
    for (url, says) in [
        ("ftp://lims.lab/hook", "scheme"),
        ("http://user:pw@lims.lab/hook", "credentials"),
        ("https://token@lims.lab/hook", "credentials"),
        ("/hook", "absolute"),
        ("http://lims.lab/\u{7}hook", "control"),
        (long.as_str(), "2000"),
    ] {
        let q: String = form_urlencoded::byte_serialize(url.as_bytes()).collect();
        let resp = app
            .client
            .post(app.url(&format!("/v1/gyros/SN-HOOK/runs?{QUERY}&callback_url={q}")))
            .header("content-type", "application/octet-stream")
            .body(vec![0u8; 64])
            .send()
            .await
            .unwrap();
        let status = resp.status().as_u16();
        let problem: Value = resp.json().await.unwrap();
        common::openapi::check_response("POST", "/v1/gyros/{serial}/runs", status, &problem);
        assert_eq!(status, 400, "{url}: {problem}");
        let detail = problem["detail"].as_str().unwrap();
        assert!(detail.contains("callback_url"), "{detail}");
        assert!(detail.contains(says), "{url}: {detail}");
    }
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn pending_delivery_survives_kill_9() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("hooks.db");
    // A port with nobody listening yet: deliveries are refused.
    let port = {
        let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        l.local_addr().unwrap().port()
    };
    let hook_url = format!("http://127.0.0.1:{port}/hook");
    let client = reqwest::Client::new();
    let flags = [
        "--workers",
        "2",
        "--webhook-backoff-ms",
        "200",
        "--webhook-allow",
        "127.0.0.1",
    ];

    let server = ServerProcess::start(&db, &flags);
    let id = upload(&client, &server.base, recording(dir.path(), 3), &hook_url).await;
    let job = wait_for(
        &client,
        &server.base,
        id,
        Duration::from_secs(60),
        "a refused attempt",
        |j| {
            j["callback"]["attempts"]
                .as_array()
                .is_some_and(|a| !a.is_empty())
        },
    )
    .await;
    assert_eq!(job["status"], "succeeded");
    assert_eq!(job["callback"]["state"], "pending");
    let first = &job["callback"]["attempts"][0];
    assert_eq!(first["status"], Value::Null);
    assert_eq!(first["class"], "connect", "{job}");
    assert!(
        first["error"].as_str().is_some_and(|e| !e.is_empty()),
        "{job}"
    );
    server.kill9();

    // The secret was generated at first start and kept in the database.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_gyrocast"))
        .args(["webhook-secret", "--db"])
        .arg(format!("sqlite://{}", db.display()))
        .output()
        .unwrap();
    assert!(out.status.success());
    let secret = String::from_utf8(out.stdout).unwrap().trim().to_string();
    assert_eq!(secret.len(), 64);

    let hook = tokio::net::TcpListener::bind(("127.0.0.1", port))
        .await
        .unwrap();
    let seen = receiver(hook, vec![]).await;
    let server = ServerProcess::start(&db, &flags);
    let job = wait_for(
        &client,
        &server.base,
        id,
        Duration::from_secs(30),
        "delivered after restart",
        |j| j["callback"]["state"] == "delivered",
    )
    .await;
    let attempts = job["callback"]["attempts"].as_array().unwrap();
    assert!(attempts.len() >= 2, "{job}");
    assert_eq!(attempts.last().unwrap()["status"], 200);
    let seen = seen.lock().unwrap().clone();
    assert_eq!(seen.len(), 1, "delivered once");
    let (headers, body) = &seen[0];
    assert_eq!(
        headers["x-gyrocast-signature"].to_str().unwrap(),
        expected_signature(&secret, body)
    );
    let payload: Value = serde_json::from_slice(body).unwrap();
    assert_eq!(payload["job_id"], id);
    assert_eq!(payload["status"], "succeeded");
    drop(server);
}

/// An upload of `body` with `callback` as is (not checked here).
async fn try_upload(
    client: &reqwest::Client,
    base: &str,
    key: Option<&str>,
    serial: &str,
    body: Vec<u8>,
    callback: &str,
) -> (u16, Value) {
    let callback: String = form_urlencoded::byte_serialize(callback.as_bytes()).collect();
    let mut req = client
        .post(format!(
            "{base}/v1/gyros/{serial}/runs?{QUERY}&callback_url={callback}"
        ))
        .header("content-type", "application/octet-stream")
        .body(body);
    if let Some(key) = key {
        req = req.bearer_auth(key);
    }
    let resp = req.send().await.unwrap();
    let status = resp.status().as_u16();
    let body: Value = resp.json().await.unwrap();
    common::openapi::check_response("POST", "/v1/gyros/{serial}/runs", status, &body);
    (status, body)
}

/// Issue 9, finding 1: internal targets in every spelling, and URLs with
/// credentials (finding 7), are a 400 naming `callback_url` and the rule;
/// nothing is stored and the receiver on loopback hears nothing. The one
/// host:port on the allow list goes through.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn internal_targets_are_refused_at_upload_in_every_spelling() {
    let hook = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let port = hook.local_addr().unwrap().port();
    let seen = receiver(hook, vec![]).await;
    let app = common::spawn_app_in(tempfile::tempdir().unwrap(), |c| {
        c.webhook_allow = vec![format!("127.0.0.1:{port}").parse().unwrap()];
    })
    .await;
    let body = recording(app.dir.path(), 4);
    let other = if port == 65535 { port - 1 } else { port + 1 };
    let loopback = "127.0.0.1 is a loopback address; allow it with --webhook-allow";
    let mut cases: Vec<(String, &str)> = vec![
        (
            format!("http://127.0.0.1:{other}/admin/shutdown?confirm=yes"),
            loopback,
        ),
        ("http://127.0.0.1/hook".into(), loopback),
        (format!("http://2130706433:{other}/hook"), loopback),
        (format!("http://0177.0.0.1:{other}/hook"), loopback),
        (format!("http://0x7f.0.0.1:{other}/hook"), loopback),
        (format!("http://0x7f000001:{other}/hook"), loopback),
        (format!("http://127.1:{other}/hook"), loopback),
        (format!("https://127.0.0.1:{other}/hook"), loopback),
        (
            format!("http://[::ffff:127.0.0.1]:{other}/hook"),
            "stands for 127.0.0.1, a loopback address",
        ),
        (
            format!("http://[::127.0.0.1]:{other}/hook"),
            "stands for 127.0.0.1, a loopback address",
        ),
        (
            format!("http://[::1]:{port}/hook"),
            "::1 is a loopback address",
        ),
        (
            format!("http://localhost:{port}/hook"),
            "localhost is a loopback name",
        ),
        (
            format!("http://LOCALHOST.:{port}/hook"),
            "localhost is a loopback name",
        ),
        (
            format!("http://api.localhost:{port}/hook"),
            "api.localhost is a loopback name",
        ),
        (
            "http://10.0.0.5/hook".into(),
            "10.0.0.5 is a private address",
        ),
        ("http://172.16.3.4/hook".into(), "private address"),
        ("http://192.168.1.10/hook".into(), "private address"),
        ("http://[fd00::1]/hook".into(), "private address"),
        (
            "http://169.254.169.254/latest/meta-data/".into(),
            "link-local address",
        ),
        ("http://[fe80::1]/hook".into(), "link-local address"),
        ("http://100.64.0.1/hook".into(), "carrier-grade NAT"),
        (format!("http://0.0.0.0:{port}/hook"), "unspecified address"),
        (format!("http://0:{port}/hook"), "unspecified address"),
        ("http://[::]/hook".into(), "unspecified address"),
        ("http://224.0.0.1/hook".into(), "multicast address"),
        ("http://255.255.255.255/hook".into(), "broadcast address"),
        (
            format!("http://user:pw@127.0.0.1:{port}/hook"),
            "must not carry credentials",
        ),
        (
            "http://lims:secret@lims.example/hook".into(),
            "must not carry credentials",
        ),
    ];
    // A name that resolves to loopback is refused too, when the system
    // resolves it now (its own host name often does, in /etc/hosts).
    let own = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_ascii_lowercase())
        .unwrap_or_default();
    let own_is_loopback = !own.is_empty()
        && !own.ends_with("localhost")
        && tokio::net::lookup_host((own.as_str(), 80))
            .await
            .is_ok_and(|a| {
                let a: Vec<_> = a.collect();
                !a.is_empty() && a.iter().all(|a| a.ip().is_loopback())
            });
    let own_says = format!("{own} resolves to");
    if own_is_loopback {
        cases.push((format!("http://{own}:{port}/hook"), own_says.as_str()));
    } else {
        eprintln!("host name {own:?} does not resolve to loopback only: not tried");
    }
    for (url, says) in &cases {
        let (status, problem) =
            try_upload(&app.client, &app.base, None, "SN-SSRF", body.clone(), url).await;
        assert_eq!(status, 400, "{url}: {problem}");
        let detail = problem["detail"].as_str().unwrap();
        assert!(detail.contains("callback_url"), "{url}: {detail}");
        assert!(detail.contains(says), "{url}: {detail}");
    }
    // Nothing was stored, nothing was sent.
    let gyros: Value = app
        .client
        .get(app.url("/v1/gyros"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(gyros["gyros"], serde_json::json!([]), "{gyros}");
    let jobs: Value = app
        .client
        .get(app.url("/v1/jobs"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(jobs["jobs"], serde_json::json!([]), "{jobs}");
    assert!(seen.lock().unwrap().is_empty());

    // The allowed host:port, in another spelling too, goes through.
    for (serial, url) in [
        ("SN-OK1", format!("http://127.0.0.1:{port}/hook")),
        ("SN-OK2", format!("http://2130706433:{port}/hook")),
    ] {
        let (status, created) =
            try_upload(&app.client, &app.base, None, serial, body.clone(), &url).await;
        assert_eq!(status, 202, "{url}: {created}");
        let id = created["job"]["id"].as_i64().unwrap();
        wait_for(
            &app.client,
            &app.base,
            id,
            Duration::from_secs(60),
            "delivered to the allowed target",
            |j| j["callback"]["state"] == "delivered",
        )
        .await;
    }
    assert_eq!(seen.lock().unwrap().len(), 2);
    app.stop().await;
}

/// A delivery stored while its target was allowed, sent after a restart
/// without the allow entry: refused at send time, recorded as a failed
/// attempt naming the rule, and not retried.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_target_refused_at_send_time_fails_without_retries() {
    let port = {
        let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        l.local_addr().unwrap().port()
    };
    let hook_url = format!("http://127.0.0.1:{port}/hook");
    let app = common::spawn_app_in(tempfile::tempdir().unwrap(), |c| {
        c.webhook_allow = vec!["127.0.0.0/8".parse().unwrap()];
        c.webhook_backoff.base = Duration::from_millis(1500);
    })
    .await;
    let id = upload(
        &app.client,
        &app.base,
        recording(app.dir.path(), 5),
        &hook_url,
    )
    .await;
    wait_for(
        &app.client,
        &app.base,
        id,
        Duration::from_secs(60),
        "a refused connection",
        |j| j["callback"]["attempt_count"].as_u64() >= Some(1),
    )
    .await;
    let dir = app.stop().await;

    let app = common::spawn_app_in(dir, |c| {
        c.webhook_backoff.base = Duration::from_millis(1500);
    })
    .await;
    let job = wait_for(
        &app.client,
        &app.base,
        id,
        Duration::from_secs(30),
        "failed by the policy",
        |j| j["callback"]["state"] == "failed",
    )
    .await;
    let attempts = job["callback"]["attempts"].as_array().unwrap().clone();
    let last = attempts.last().unwrap();
    assert_eq!(last["class"], "refused-by-policy", "{job}");
    assert_eq!(
        last["error"],
        "refused by webhook policy: 127.0.0.1 is a loopback address; allow it with --webhook-allow"
    );
    assert!(
        attempts[..attempts.len() - 1]
            .iter()
            .all(|a| a["class"] == "connect"),
        "{job}"
    );
    tokio::time::sleep(Duration::from_secs(3)).await;
    let later = get_job(&app.client, &app.base, id).await;
    assert_eq!(
        later["callback"]["attempt_count"].as_u64(),
        Some(attempts.len() as u64),
        "no retry after a refusal: {later}"
    );
    app.stop().await;
}

/// Finding 7 and the port-scanner part of finding 1: keys without the
/// admin role see a callback's origin, state and per attempt its time and
/// class; the admin sees the URL, statuses, errors and durations.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn only_the_admin_sees_a_callbacks_detail() {
    let hook = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let port = hook.local_addr().unwrap().port();
    let seen = receiver(hook, vec![500]).await;
    let hook_url = format!("http://127.0.0.1:{port}/hook?token=s3cret-token");
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("test.db");
    let read = common::create_key(&db, "read", "hooks");
    let write = common::create_key(&db, "write", "hooks");
    let admin = common::create_key(&db, "admin", "hooks");
    let body = recording(dir.path(), 6);
    let app = common::spawn_app_in(dir, |c| {
        c.webhook_allow = vec!["127.0.0.1".parse().unwrap()];
        c.webhook_backoff.base = Duration::from_millis(100);
    })
    .await;
    let (status, created) = try_upload(
        &app.client,
        &app.base,
        Some(&write),
        "SN-KEYS",
        body,
        &hook_url,
    )
    .await;
    assert_eq!(status, 202, "{created}");
    let id = created["job"]["id"].as_i64().unwrap();
    let job_as = |key: String| {
        let client = app.client.clone();
        let url = app.url(&format!("/v1/jobs/{id}"));
        async move {
            let resp = client.get(url).bearer_auth(key).send().await.unwrap();
            let status = resp.status().as_u16();
            let job: Value = resp.json().await.unwrap();
            common::openapi::check_response("GET", "/v1/jobs/{id}", status, &job);
            assert_eq!(status, 200, "{job}");
            job
        }
    };
    let deadline = Instant::now() + Duration::from_secs(60);
    let full = loop {
        let job = job_as(admin.clone()).await;
        if job["callback"]["state"] == "delivered" {
            break job;
        }
        assert!(Instant::now() < deadline, "not delivered: {job}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    assert_eq!(seen.lock().unwrap().len(), 2);

    let cb = &full["callback"];
    assert_eq!(cb["detail"], "full");
    assert_eq!(cb["url"], hook_url.as_str());
    assert_eq!(cb["origin"], format!("http://127.0.0.1:{port}"));
    assert_eq!(cb["attempt_count"], 2);
    assert_eq!(cb["attempts"][0]["status"], 500);
    assert_eq!(cb["attempts"][0]["class"], "5xx");
    assert!(
        cb["attempts"][0]["error"]
            .as_str()
            .unwrap()
            .contains("500 Internal Server Error")
    );
    assert!(cb["attempts"][0]["duration_ms"].is_u64());

    for key in [&read, &write] {
        let job = job_as(key.clone()).await;
        let cb = &job["callback"];
        assert_eq!(cb["detail"], "summary", "{job}");
        assert_eq!(cb["state"], "delivered");
        assert_eq!(cb["delivery_id"], full["callback"]["delivery_id"]);
        assert_eq!(cb["origin"], format!("http://127.0.0.1:{port}"));
        assert_eq!(cb["attempt_count"], 2);
        assert!(cb.get("url").is_none(), "{job}");
        let attempts = cb["attempts"].as_array().unwrap();
        for (a, class) in attempts.iter().zip(["5xx", "2xx"]) {
            let mut fields: Vec<&str> = a.as_object().unwrap().keys().map(String::as_str).collect();
            fields.sort();
            assert_eq!(fields, ["at", "class"], "{job}");
            assert_eq!(a["class"], class);
        }
        let text = job.to_string();
        for leak in [
            "s3cret-token",
            "/hook",
            "Internal Server Error",
            "duration_ms",
        ] {
            assert!(
                !text.contains(leak),
                "{leak} shown to a non-admin key: {text}"
            );
        }
    }
    app.stop().await;
}

/// A TLS receiver on 127.0.0.1 with a certificate from a private CA made
/// here; returns its port, the CA's PEM and what it received.
async fn tls_receiver() -> (u16, String, Seen) {
    use rcgen::{BasicConstraints, CertificateParams, DnType, IsCa, Issuer, KeyPair};
    use tokio_rustls::rustls;

    let ca_key = KeyPair::generate().unwrap();
    let mut ca_params = CertificateParams::new(Vec::<String>::new()).unwrap();
    ca_params.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    ca_params
        .distinguished_name
        .push(DnType::CommonName, "gyrocast test lab CA");
    let ca_cert = ca_params.self_signed(&ca_key).unwrap();
    let ca = Issuer::new(ca_params, ca_key);
    let leaf_key = KeyPair::generate().unwrap();
    let leaf = CertificateParams::new(vec!["127.0.0.1".to_string()])
        .unwrap()
        .signed_by(&leaf_key, &ca)
        .unwrap();

    // ring, the provider of gyrocast's client; rustls deprecates it for
    // want of post-quantum key exchange, which a test receiver can do without.
    #[allow(deprecated)]
    let provider = Arc::new(rustls::crypto::ring::default_provider());
    let config = rustls::ServerConfig::builder_with_provider(provider)
        .with_safe_default_protocol_versions()
        .unwrap()
        .with_no_client_auth()
        .with_single_cert(
            vec![leaf.der().clone()],
            rustls::pki_types::PrivateKeyDer::Pkcs8(leaf_key.serialize_der().into()),
        )
        .unwrap();
    let acceptor = tokio_rustls::TlsAcceptor::from(Arc::new(config));
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let port = listener.local_addr().unwrap().port();
    let seen: Seen = Arc::default();
    let record = seen.clone();
    tokio::spawn(async move {
        while let Ok((tcp, _)) = listener.accept().await {
            let acceptor = acceptor.clone();
            let record = record.clone();
            tokio::spawn(async move {
                // A client that does not trust the CA breaks off here.
                let Ok(tls) = acceptor.accept(tcp).await else {
                    return;
                };
                let service = hyper::service::service_fn(
                    move |req: hyper::Request<hyper::body::Incoming>| {
                        let record = record.clone();
                        async move {
                            use http_body_util::BodyExt;
                            let (parts, body) = req.into_parts();
                            let bytes = body.collect().await?.to_bytes();
                            record.lock().unwrap().push((parts.headers, bytes));
                            Ok::<_, hyper::Error>(hyper::Response::new(http_body_util::Full::new(
                                Bytes::from_static(b"ok"),
                            )))
                        }
                    },
                );
                let _ = hyper::server::conn::http1::Builder::new()
                    .serve_connection(hyper_util::rt::TokioIo::new(tls), service)
                    .await;
            });
        }
    });
    (port, ca_cert.pem(), seen)
}

/// https callbacks: gyrocast (the real binary) trusts the lab's CA given
/// with `--webhook-ca`; the delivery arrives over TLS, signed. Without
/// the CA the certificate is refused (class "connect"), and a CA file
/// without certificates stops the start naming the flag.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn https_delivery_to_a_private_ca() {
    const SECRET: &str = "tls-secret";
    let (port, ca_pem, seen) = tls_receiver().await;
    let dir = tempfile::tempdir().unwrap();
    let ca_path = dir.path().join("lab-ca.pem");
    std::fs::write(&ca_path, &ca_pem).unwrap();
    let hook_url = format!("https://127.0.0.1:{port}/hook");
    let client = reqwest::Client::new();

    let db = dir.path().join("tls.db");
    let server = ServerProcess::start(
        &db,
        &[
            "--workers",
            "2",
            "--webhook-secret",
            SECRET,
            "--webhook-allow",
            "127.0.0.1",
            "--webhook-ca",
            ca_path.to_str().unwrap(),
        ],
    );
    let id = upload(&client, &server.base, recording(dir.path(), 7), &hook_url).await;
    let job = wait_for(
        &client,
        &server.base,
        id,
        Duration::from_secs(60),
        "delivered over https",
        |j| j["callback"]["state"] == "delivered",
    )
    .await;
    assert_eq!(statuses(&job), [200]);
    let seen_now = seen.lock().unwrap().clone();
    assert_eq!(seen_now.len(), 1);
    let (headers, body) = &seen_now[0];
    assert_eq!(
        headers["x-gyrocast-signature"].to_str().unwrap(),
        expected_signature(SECRET, body)
    );
    let payload: Value = serde_json::from_slice(body).unwrap();
    assert_eq!(payload["job_id"], id);
    drop(server);

    // Without the CA: the certificate is not trusted, and nothing is sent.
    let app = common::spawn_app_in(tempfile::tempdir().unwrap(), |c| {
        c.webhook_allow = vec!["127.0.0.1".parse().unwrap()];
        c.webhook_backoff.base = Duration::from_secs(60);
    })
    .await;
    let id = upload(
        &app.client,
        &app.base,
        recording(app.dir.path(), 8),
        &hook_url,
    )
    .await;
    let job = wait_for(
        &app.client,
        &app.base,
        id,
        Duration::from_secs(60),
        "an untrusted certificate",
        |j| j["callback"]["attempt_count"].as_u64() >= Some(1),
    )
    .await;
    let first = &job["callback"]["attempts"][0];
    assert_eq!(first["class"], "connect", "{job}");
    assert!(
        first["error"].as_str().unwrap().contains("certificate"),
        "{job}"
    );
    assert_eq!(seen.lock().unwrap().len(), 1);
    app.stop().await;

    // A CA file that holds no certificate stops the start.
    let bad = dir.path().join("not-a-ca.pem");
    std::fs::write(&bad, "hello").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_gyrocast"))
        .args(["serve", "--addr", "127.0.0.1:0", "--db"])
        .arg(format!("sqlite://{}", dir.path().join("bad.db").display()))
        .arg("--webhook-ca")
        .arg(&bad)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("--webhook-ca") && stderr.contains("not-a-ca.pem"),
        "{stderr}"
    );
}

/// A bad allow entry stops `gyrocast serve` with an error naming the flag
/// and the entry, from the flag and from the environment.
#[test]
fn bad_allow_entries_name_the_flag() {
    for (args, env, says) in [
        (
            vec!["--webhook-allow", "10.0.0.5,10.0.0.0/33"],
            None,
            "10.0.0.0/33",
        ),
        (vec![], Some("lims.lab:99999"), "lims.lab:99999"),
        (vec!["--webhook-allow", "lims.lab,li ms"], None, "li ms"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_gyrocast"));
        cmd.args(["serve", "--addr", "127.0.0.1:0", "--db"])
            .arg(format!("sqlite://{}", dir.path().join("x.db").display()))
            .args(&args)
            .env_remove("GYROCAST_WEBHOOK_ALLOW");
        if let Some(v) = env {
            cmd.env("GYROCAST_WEBHOOK_ALLOW", v);
        }
        let out = cmd.output().unwrap();
        assert!(!out.status.success(), "{args:?} {env:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains("--webhook-allow") && stderr.contains(says),
            "{args:?} {env:?}: {stderr}"
        );
    }
}

/// Two API nodes on one PostgreSQL database both send webhooks: each
/// delivery is claimed by one of them, so the receiver sees every attempt
/// exactly once, and as many attempts as the job records.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_nodes_on_postgres_send_each_attempt_once() {
    const JOBS: usize = 8;
    let Some(pg) = common::postgres::server() else {
        return;
    };
    let db = pg.fresh_database();
    let hook = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let hook_url = format!("http://{}/hook", hook.local_addr().unwrap());
    // The first two requests fail, so retries are claimed too.
    let seen = receiver(hook, vec![500, 500]).await;
    let tweak = |c: &mut gyrocast::server::ServeConfig| {
        c.webhook_secret = Some("two-nodes".into());
        c.webhook_backoff.base = Duration::from_millis(100);
        c.webhook_allow = vec!["127.0.0.1".parse().unwrap()];
        c.workers = 1;
    };
    let a = common::spawn_app_on(tempfile::tempdir().unwrap(), db.clone(), tweak).await;
    let b = common::spawn_app_on(tempfile::tempdir().unwrap(), db, tweak).await;
    let mut ids = Vec::new();
    for i in 0..JOBS {
        let node = if i % 2 == 0 { &a } else { &b };
        let body = recording(node.dir.path(), 100 + i as u32);
        ids.push(upload(&node.client, &node.base, body, &hook_url).await);
    }
    let mut recorded = 0;
    for id in &ids {
        let job = wait_for(
            &a.client,
            &a.base,
            *id,
            Duration::from_secs(120),
            "delivered",
            |j| j["callback"]["state"] == "delivered",
        )
        .await;
        recorded += job["callback"]["attempt_count"].as_u64().unwrap();
    }
    let seen = seen.lock().unwrap().clone();
    let mut per_delivery = std::collections::BTreeMap::<String, usize>::new();
    for (headers, _) in &seen {
        let id = headers["x-gyrocast-delivery"].to_str().unwrap().to_string();
        *per_delivery.entry(id).or_default() += 1;
    }
    assert_eq!(
        per_delivery.len(),
        JOBS,
        "one delivery per job: {per_delivery:?}"
    );
    assert_eq!(
        seen.len() as u64,
        recorded,
        "every attempt sent once and recorded once"
    );
    assert_eq!(
        seen.len(),
        JOBS + 2,
        "two refused attempts, then one success each"
    );
    a.stop().await;
    b.stop().await;
}
