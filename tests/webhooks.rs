//! LIMS webhooks end to end: a receiver on loopback that refuses the first
//! deliveries, signature checked with an independent HMAC, attempts shown
//! on the job; and a delivery pending across a `kill -9` of the real
//! binary, sent after the restart.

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
    let path = common::simulate(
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
    );
    std::fs::read(path).unwrap()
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
    let attempts = job["callback"]["attempts"].as_array().unwrap();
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
        ("https://lims.lab/hook", "TLS-terminating proxy"),
        ("ftp://lims.lab/hook", "scheme"),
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
    let flags = ["--workers", "2", "--webhook-backoff-ms", "200"];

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
