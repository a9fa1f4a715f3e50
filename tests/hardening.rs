//! The hostile-user audit's findings (issue 9), each reproduced against a
//! real server as the auditor did, and each now refused or bounded with
//! nothing stored. Webhook targets have their own file (`webhooks.rs`).

mod common;

use std::io::Write;
use std::time::Duration;

use common::TestApp;
use common::api::{get_json, post_csv};
use common::sim::RATE_Q;
use reqwest::StatusCode;
use serde_json::Value;
use tokio::io::{AsyncReadExt, AsyncWriteExt};

/// A simulated recording of `axes` at 100 Hz, as CSV text.
fn recording(app: &TestApp, name: &str, axes: &str, seconds: u32, seed: u32) -> String {
    String::from_utf8(common::sim::rate_csv(
        app.dir.path(),
        name,
        axes,
        seconds,
        Some(seed),
    ))
    .unwrap()
}

async fn json(resp: reqwest::Response) -> Value {
    resp.json().await.expect("JSON body")
}

/// Every job the server holds, of any status.
async fn job_count(app: &TestApp) -> usize {
    get_json(app, "/v1/jobs?limit=500").await["jobs"]
        .as_array()
        .unwrap()
        .len()
}

async fn run_count(app: &TestApp) -> usize {
    get_json(app, "/v1/gyros").await["gyros"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["runs"].as_u64().unwrap() as usize)
        .sum()
}

fn assert_problem(status: StatusCode, body: &Value, want: u16, words: &[&str]) {
    assert_eq!(status.as_u16(), want, "{body}");
    let detail = body["detail"].as_str().unwrap_or_default();
    for w in words {
        assert!(detail.contains(w), "{w:?} not in {detail:?}");
    }
}

async fn problem(resp: reqwest::Response) -> (StatusCode, Value) {
    let status = resp.status();
    assert_eq!(
        resp.headers()["content-type"],
        "application/problem+json",
        "{status}"
    );
    (status, resp.json().await.unwrap())
}

// ---- 2. CSV formula injection ---------------------------------------------

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn formula_axis_names_come_back_as_text_in_every_csv() {
    let app = common::spawn_app().await;
    let header = "=HYPERLINK(\"http://evil.example\"),=cmd|' /C calc'!A0,+SUM(1+1),@SUM(1)";
    let csv = recording(&app, "f.csv", "a,b,c,d", 120, 1);
    let body = format!("{header}\n{}", csv.split_once('\n').unwrap().1);
    let resp = post_csv(&app, "SN-F", RATE_Q, body).await;
    assert_eq!(resp.status(), 202);
    let job = json(resp).await["job"]["id"].as_i64().unwrap();
    common::api::wait_succeeded(&app, job).await;

    let analysis = get_csv(&app, "/v1/runs/1/analysis").await;
    let fleet = get_csv(&app, "/v1/fleet?coef=N").await;
    for (what, text) in [("analysis", &analysis), ("fleet", &fleet)] {
        let mut rows = 0;
        for line in text.lines().skip(1) {
            let cells = split_csv(line);
            let axis = if what == "analysis" {
                &cells[0]
            } else {
                &cells[1]
            };
            assert!(axis.starts_with('\''), "{what}: {axis:?} in {line:?}");
            // No cell of any row starts a formula, but numbers stay numbers.
            for c in &cells {
                let formula = c.starts_with(['=', '+', '@', '\t', '\r'])
                    || (c.starts_with('-') && c.parse::<f64>().is_err());
                assert!(!formula, "{what}: {c:?}");
            }
            rows += 1;
        }
        assert!(rows >= 4, "{what}: {text}");
    }
    // JSON keeps the names as given: it is not read by spreadsheets.
    let axes = get_json(&app, "/v1/runs/1/analysis").await["axes"].clone();
    assert_eq!(axes[0]["name"], "=HYPERLINK(\"http://evil.example\")");
}

async fn get_csv(app: &TestApp, path: &str) -> String {
    let resp = app
        .client
        .get(app.url(path))
        .header("accept", "text/csv")
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), 200, "{path}");
    resp.text().await.unwrap()
}

/// RFC 4180 fields of one line (quoted fields may hold commas and quotes).
fn split_csv(line: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                out.last_mut().unwrap().push('"');
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(String::new()),
            (c, _) => out.last_mut().unwrap().push(c),
        }
    }
    out
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bidi_and_invalid_utf8_are_refused_in_names_and_labels() {
    let app = common::spawn_app().await;
    let csv = recording(&app, "b.csv", "x", 30, 2);
    let spoofed = format!("g\u{202E}x\n{}", csv.split_once('\n').unwrap().1);
    let (status, body) = problem(post_csv(&app, "SN-L", RATE_Q, spoofed).await).await;
    assert_problem(status, &body, 422, &["U+202E"]);
    for label in ["ok%FF", "a%E2%80%AEb", "tab%09"] {
        let (status, body) = problem(
            post_csv(
                &app,
                "SN-L",
                &format!("{RATE_Q}&label={label}"),
                csv.clone(),
            )
            .await,
        )
        .await;
        assert_problem(status, &body, 400, &["label"]);
    }
    assert_eq!(run_count(&app).await, 0);
}

// ---- 3. bounded work per request ------------------------------------------

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn reanalysis_steps_are_bounded_and_name_the_frame_count() {
    let app = common::spawn_app().await;
    // 120 s at 1 kHz, one axis: one-sample steps would make 100 001 frames.
    let body = common::sim::simulated(
        app.dir.path(),
        "k.csv",
        &[
            "--rate",
            "1000",
            "--duration-s",
            "120",
            "--axes",
            "x",
            "--n",
            "0.1",
        ],
    );
    let q = "sample_rate_hz=1000&input=rate&unit=deg/s&frame_s=20";
    let resp = post_csv(&app, "SN-R", q, body).await;
    assert_eq!(resp.status(), 202);
    let job = json(resp).await["job"]["id"].as_i64().unwrap();
    common::wait_job(&app, job, Duration::from_secs(120)).await;
    let jobs_before = job_count(&app).await;

    for (step, words) in [
        ("0.001", &["step_s", "100001 frames per axis", "100000"][..]),
        ("0.0001", &["step_s", "shorter than one sample"][..]),
        ("1e-300", &["step_s", "shorter than one sample"][..]),
    ] {
        let resp = app
            .client
            .post(app.url(&format!("/v1/gyros/SN-R/reanalyze?step_s={step}")))
            .send()
            .await
            .unwrap();
        let (status, body) = problem(resp).await;
        assert_problem(status, &body, 400, words);
    }
    assert_eq!(job_count(&app).await, jobs_before, "nothing was queued");
    // Two-sample steps fit: 50 001 frames.
    let resp = app
        .client
        .post(app.url("/v1/gyros/SN-R/reanalyze?step_s=0.002"))
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), 202);
}

// ---- 4. the queue limit is atomic -----------------------------------------

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn the_queue_limit_holds_under_concurrent_uploads_batches_and_reanalysis() {
    // No workers: nothing leaves the queue, so every accepted job stays.
    let app = common::spawn_app_in(tempfile::tempdir().unwrap(), |c| {
        c.max_queue = 3;
        c.workers = 0;
    })
    .await;
    let base = recording(&app, "q.csv", "x", 25, 3);
    // Distinct bodies (a comment line each), so none is a duplicate.
    let body = |k: usize| format!("# copy {k}\n{base}");

    // A 300-part batch can never fit a queue of 3: refused whole.
    let mut form = reqwest::multipart::Form::new();
    for k in 0..300 {
        form = form.part(
            format!("p{k}"),
            reqwest::multipart::Part::text(body(1000 + k))
                .mime_str("text/csv")
                .unwrap(),
        );
    }
    let resp = app
        .client
        .post(app.url(&format!("/v1/gyros/SN-Q/runs?{RATE_Q}")))
        .multipart(form)
        .send()
        .await
        .unwrap();
    let (status, detail) = problem(resp).await;
    assert_problem(status, &detail, 422, &["300 jobs", "queue limit of 3"]);
    assert_eq!(job_count(&app).await, 0);

    // 50 uploads at once: exactly 3 are accepted.
    let mut tasks = Vec::new();
    for k in 0..50 {
        let client = app.client.clone();
        let url = app.url(&format!("/v1/gyros/SN-Q/runs?{RATE_Q}"));
        let b = body(k);
        tasks.push(tokio::spawn(async move {
            client
                .post(url)
                .header("content-type", "text/csv")
                .body(b)
                .send()
                .await
                .unwrap()
                .status()
                .as_u16()
        }));
    }
    let mut statuses = Vec::new();
    for t in tasks {
        statuses.push(t.await.unwrap());
    }
    let accepted = statuses.iter().filter(|s| **s == 202).count();
    let busy = statuses.iter().filter(|s| **s == 503).count();
    assert_eq!((accepted, busy), (3, 47), "{statuses:?}");
    assert_eq!(job_count(&app).await, 3);

    // Reanalysis counts too: 3 more jobs do not fit now.
    let resp = app
        .client
        .post(app.url("/v1/gyros/SN-Q/reanalyze"))
        .send()
        .await
        .unwrap();
    assert!(resp.headers().contains_key("retry-after"));
    let (status, body) = problem(resp).await;
    assert_problem(status, &body, 503, &["limit 3", "would add 3"]);
    assert_eq!(job_count(&app).await, 3);
}

// ---- 6. cross-site requests and DNS rebinding -------------------------------

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn foreign_hosts_origins_and_bare_forms_are_refused() {
    let app = common::spawn_app().await;
    let bare = reqwest::Client::new();
    let csv = recording(&app, "x.csv", "x", 30, 4);
    let port = app.base.rsplit(':').next().unwrap().to_string();

    // DNS rebinding: the attacker's name resolves to 127.0.0.1.
    for host in ["attacker.example", "attacker.example:80", "10.1.2.3"] {
        let resp = bare
            .get(app.url("/v1/gyros"))
            .header("host", host)
            .send()
            .await
            .unwrap();
        let (status, body) = problem(resp).await;
        assert_problem(status, &body, 421, &["--allow-host"]);
    }
    for host in [format!("localhost:{port}"), format!("127.0.0.1:{port}")] {
        let resp = bare
            .get(app.url("/v1/gyros"))
            .header("host", host)
            .send()
            .await
            .unwrap();
        assert_eq!(resp.status(), 200);
    }

    // A page on another site posting an upload.
    let resp = bare
        .post(app.url(&format!("/v1/gyros/SN-X/runs?{RATE_Q}")))
        .header("content-type", "text/csv")
        .header("origin", "http://attacker.example")
        .body(csv.clone())
        .send()
        .await
        .unwrap();
    let (status, body) = problem(resp).await;
    assert_problem(status, &body, 403, &["Origin", "attacker.example"]);

    // A cross-site HTML form: multipart, no key, no custom header.
    let form = reqwest::multipart::Form::new().part(
        "f",
        reqwest::multipart::Part::text(csv.clone())
            .mime_str("text/csv")
            .unwrap(),
    );
    let resp = bare
        .post(app.url(&format!("/v1/gyros/SN-X/runs?{RATE_Q}")))
        .multipart(form)
        .send()
        .await
        .unwrap();
    let (status, body) = problem(resp).await;
    assert_problem(status, &body, 403, &["X-Gyrocast-Client"]);
    let resp = bare
        .post(app.url("/v1/gyros/SN-X/reanalyze"))
        .header("content-type", "application/x-www-form-urlencoded")
        .body("")
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), 403);
    assert_eq!(run_count(&app).await, 0, "nothing was stored");

    // The server's own page and programs still work.
    let resp = bare
        .post(app.url(&format!("/v1/gyros/SN-X/runs?{RATE_Q}")))
        .header("content-type", "text/csv")
        .header("origin", app.base.clone())
        .body(csv.clone())
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), 202);
    let form = reqwest::multipart::Form::new().part(
        "f",
        reqwest::multipart::Part::text(format!("# 2\n{csv}"))
            .mime_str("text/csv")
            .unwrap(),
    );
    let resp = bare
        .post(app.url(&format!("/v1/gyros/SN-X/runs?{RATE_Q}")))
        .header("x-gyrocast-client", "lims-script")
        .multipart(form)
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), 202);
    let page = bare.get(app.url("/")).send().await.unwrap();
    assert_eq!(page.status(), 200);
}

// ---- 7. input edges ---------------------------------------------------------

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn compressed_bodies_are_decoded_and_bombs_are_413() {
    let app = common::spawn_app_in(tempfile::tempdir().unwrap(), |c| {
        c.max_body_bytes = 1024 * 1024;
    })
    .await;
    let csv = recording(&app, "z.csv", "x", 30, 5);
    let plain = json(post_csv(&app, "SN-P", RATE_Q, csv.clone()).await).await;
    let n = plain["run"]["n_samples"].as_i64().unwrap();
    assert_eq!(n, 3000);

    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(format!("# gzip\n{csv}").as_bytes()).unwrap();
    let zs = zstd::encode_all(format!("# zstd\n{csv}").as_bytes(), 1).unwrap();
    for (coding, body) in [("gzip", gz.finish().unwrap()), ("zstd", zs)] {
        let resp = app
            .client
            .post(app.url(&format!("/v1/gyros/SN-Z/runs?{RATE_Q}")))
            .header("content-type", "text/csv")
            .header("content-encoding", coding)
            .body(body)
            .send()
            .await
            .unwrap();
        assert_eq!(resp.status(), 202, "{coding}");
        let run = json(resp).await;
        assert_eq!(run["run"]["n_samples"].as_i64(), Some(n), "{coding}: {run}");
    }

    // 64 MiB of samples in ~64 KiB of gzip against a 1 MiB limit.
    let mut bomb = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    bomb.write_all(b"x\n").unwrap();
    let line = b"0.5\n".repeat(16 * 1024);
    for _ in 0..1024 {
        bomb.write_all(&line).unwrap();
    }
    let bomb = bomb.finish().unwrap();
    assert!(bomb.len() < 1024 * 1024);
    let resp = app
        .client
        .post(app.url(&format!("/v1/gyros/SN-B/runs?{RATE_Q}")))
        .header("content-type", "text/csv")
        .header("content-encoding", "gzip")
        .body(bomb)
        .send()
        .await
        .unwrap();
    let (status, body) = problem(resp).await;
    assert_problem(status, &body, 413, &["1048576 bytes"]);

    for coding in ["foo", "br", "gzip, zstd"] {
        let resp = app
            .client
            .post(app.url(&format!("/v1/gyros/SN-B/runs?{RATE_Q}")))
            .header("content-type", "text/csv")
            .header("content-encoding", coding)
            .body(csv.clone())
            .send()
            .await
            .unwrap();
        let (status, body) = problem(resp).await;
        assert_problem(status, &body, 415, &["Content-Encoding"]);
    }
    let gyros = get_json(&app, "/v1/gyros").await;
    let serials: Vec<&str> = gyros["gyros"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["serial"].as_str().unwrap())
        .collect();
    assert_eq!(serials, ["SN-P", "SN-Z"], "nothing stored for the refusals");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn times_headers_ids_and_labels_at_their_edges() {
    let app = common::spawn_app().await;
    let csv = recording(&app, "e.csv", "x", 30, 6);
    for t in [
        "9999-12-31T23:59:59Z",
        "0000-01-01T00:00:00Z",
        "1969-12-31T23:59:59Z",
    ] {
        let (status, body) = problem(
            post_csv(
                &app,
                "SN-E",
                &format!("{RATE_Q}&started_at={t}"),
                csv.clone(),
            )
            .await,
        )
        .await;
        assert_problem(status, &body, 400, &["started_at", "2200"]);
    }

    let resp = app
        .client
        .get(app.url("/v1/gyros"))
        .header("authorization", "Bearer a")
        .header("authorization", "Bearer b")
        .send()
        .await
        .unwrap();
    let (status, body) = problem(resp).await;
    assert_problem(status, &body, 400, &["Authorization", "more than once"]);

    for planted in ["x".repeat(31 * 1024), "a status=500 b".to_string()] {
        let resp = app
            .client
            .get(app.url("/healthz"))
            .header("x-request-id", planted.clone())
            .send()
            .await
            .unwrap();
        let id = resp.headers()["x-request-id"].to_str().unwrap().to_string();
        assert_ne!(id, planted);
        assert!(id.len() <= 128 && !id.contains(' '), "{id}");
    }
    let resp = app
        .client
        .get(app.url("/healthz"))
        .header("x-request-id", "lims-7.run_2:retry-1")
        .send()
        .await
        .unwrap();
    assert_eq!(resp.headers()["x-request-id"], "lims-7.run_2:retry-1");

    // A label is set once: a new label on the same body is a conflict.
    let first = post_csv(&app, "SN-E", &format!("{RATE_Q}&label=first"), csv.clone()).await;
    assert_eq!(first.status(), 202);
    let (status, body) =
        problem(post_csv(&app, "SN-E", &format!("{RATE_Q}&label=second"), csv.clone()).await).await;
    assert_problem(status, &body, 409, &["run 1", "\"first\""]);
    for same in [format!("{RATE_Q}&label=first"), RATE_Q.to_string()] {
        let again = post_csv(&app, "SN-E", &same, csv.clone()).await;
        assert_eq!(again.status(), 200);
        assert_eq!(json(again).await["run"]["label"], "first");
    }

    // Every answer says nosniff: JSON, problems, the page, an SVG.
    for path in ["/v1/gyros", "/nope", "/", "/v1/runs/1/allan.svg"] {
        let resp = app.client.get(app.url(path)).send().await.unwrap();
        assert_eq!(
            resp.headers()["x-content-type-options"],
            "nosniff",
            "{path}"
        );
    }

    // Too many headers: 431 as problem+json.
    let mut req = app.client.get(app.url("/v1/gyros"));
    for k in 0..80 {
        req = req.header(format!("x-pad-{k}"), "1");
    }
    let (status, body) = problem(req.send().await.unwrap()).await;
    assert_problem(status, &body, 431, &["header fields"]);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_huge_content_length_is_413_before_the_body_is_read() {
    let app = common::spawn_app().await;
    let addr = app.base.trim_start_matches("http://").to_string();
    let mut tcp = tokio::net::TcpStream::connect(&addr).await.unwrap();
    let head = format!(
        "POST /v1/gyros/SN-H/runs?{RATE_Q} HTTP/1.1\r\nHost: {addr}\r\n\
         Content-Type: text/csv\r\nContent-Length: 10737418240\r\n\r\nx\n1\n"
    );
    tcp.write_all(head.as_bytes()).await.unwrap();
    // Far below the 30 s body deadline that answered 408 before.
    let mut got = Vec::new();
    let read = tokio::time::timeout(Duration::from_secs(10), async {
        let mut buf = [0u8; 4096];
        loop {
            match tcp.read(&mut buf).await {
                Ok(0) | Err(_) => break,
                Ok(n) => {
                    got.extend_from_slice(&buf[..n]);
                    if got.windows(4).any(|w| w == b"\r\n\r\n") && got.ends_with(b"}") {
                        break;
                    }
                }
            }
        }
    })
    .await;
    assert!(read.is_ok(), "no answer within 10 s");
    let text = String::from_utf8_lossy(&got);
    assert!(text.starts_with("HTTP/1.1 413"), "{text}");
    assert!(text.contains("application/problem+json"), "{text}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_expected_503_is_logged_as_a_warning_not_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let server = common::ServerProcess::start(&dir.path().join("w.db"), &["--max-queue", "0"]);
    let csv = "x\n".to_string() + &"0.5\n".repeat(3000);
    let resp = reqwest::Client::new()
        .post(format!("{}/v1/gyros/SN-W/runs?{RATE_Q}", server.base))
        .header("content-type", "text/csv")
        .body(csv)
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), 503);
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    let line = loop {
        let found = server
            .log
            .lock()
            .unwrap()
            .iter()
            .find(|l| l.contains("status=503"))
            .cloned();
        if let Some(l) = found {
            break l;
        }
        assert!(std::time::Instant::now() < deadline, "no 503 logged");
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    assert!(line.contains("WARN") && !line.contains("ERROR"), "{line}");
}
