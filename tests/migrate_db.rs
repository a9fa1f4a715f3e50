//! `gyrocast migrate-db` with the real binary: a lab's SQLite database
//! (two gyros uploaded and analysed, a webhook delivered after a retry, an
//! API key, the webhook secret) copied into a fresh PostgreSQL database,
//! after which a server on the copy answers exactly as the original did;
//! a non-empty target, the same database twice and a database in use are
//! refused, naming why; and a SQLite-to-SQLite copy (no PostgreSQL
//! needed) whose every row is compared with the original's.

mod common;

use std::path::PathBuf;
use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use common::TestApp;
use common::api::{get_json, wait_succeeded};
use common::sim::INCREMENT_Q;
use gyrocast::storage::Store;
use reqwest::StatusCode;
use serde_json::Value;

/// Every copied table, in copy order (as the report lists them).
const TABLES: [&str; 11] = [
    "gyros",
    "batches",
    "runs",
    "jobs",
    "frames",
    "forecasts",
    "forecast_reports",
    "api_keys",
    "settings",
    "deliveries",
    "delivery_attempts",
];

/// Uploads a CSV recording for `serial` (optionally with a key and a
/// callback URL); asserts 202 and returns the job id.
async fn upload(
    app: &TestApp,
    serial: &str,
    started: &str,
    body: Vec<u8>,
    key: Option<&str>,
    callback: Option<&str>,
) -> i64 {
    let mut query = format!("{INCREMENT_Q}&started_at={started}");
    if let Some(url) = callback {
        let url: String = form_urlencoded::byte_serialize(url.as_bytes()).collect();
        query.push_str(&format!("&callback_url={url}"));
    }
    let mut req = app
        .client
        .post(app.url(&format!("/v1/gyros/{serial}/runs?{query}")))
        .header("content-type", "text/csv")
        .body(body);
    if let Some(key) = key {
        req = req.bearer_auth(key);
    }
    let resp = req.send().await.expect("upload answered");
    let status = resp.status();
    let created: Value = resp.json().await.expect("upload JSON");
    assert_eq!(status, StatusCode::ACCEPTED, "{created}");
    created["job"]["id"].as_i64().expect("job id")
}

/// GET `path` with an optional bearer key: (status, JSON).
async fn get(app: &TestApp, path: &str, key: Option<&str>) -> (StatusCode, Value) {
    let mut req = app.client.get(app.url(path));
    if let Some(key) = key {
        req = req.bearer_auth(key);
    }
    let resp = req.send().await.expect("GET answered");
    let status = resp.status();
    let text = resp.text().await.expect("body");
    let body = serde_json::from_str(&text)
        .unwrap_or_else(|e| panic!("GET {path}: {status} is not JSON ({e}): {text}"));
    (status, body)
}

/// A webhook receiver on loopback answering 500 to the first request and
/// 200 to the rest; returns its URL and how many requests it had.
async fn receiver() -> (String, Arc<AtomicUsize>) {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let url = format!("http://{}/hook", listener.local_addr().unwrap());
    let seen = Arc::new(AtomicUsize::new(0));
    let app = {
        let seen = seen.clone();
        axum::Router::new().route(
            "/hook",
            axum::routing::post(move || {
                let seen = seen.clone();
                async move {
                    if seen.fetch_add(1, Ordering::SeqCst) == 0 {
                        axum::http::StatusCode::INTERNAL_SERVER_ERROR
                    } else {
                        axum::http::StatusCode::OK
                    }
                }
            }),
        )
    };
    tokio::spawn(async move {
        axum::serve(listener, app).await.unwrap();
    });
    (url, seen)
}

/// The source database of a lab, stopped, and what its server answered.
struct Lab {
    /// Holds `test.db`.
    dir: tempfile::TempDir,
    /// (path, answer) of every GET compared after the copy.
    answers: Vec<(String, Value)>,
    /// An admin key, made after the answers were taken.
    key: String,
    secret: String,
    /// Row counts of the source, in [`TABLES`] order.
    counts: Vec<u64>,
}

impl Lab {
    fn db_path(&self) -> PathBuf {
        self.dir.path().join("test.db")
    }

    fn url(&self) -> String {
        format!("sqlite://{}", self.db_path().display())
    }
}

/// The GETs whose answers must survive the copy.
fn compared_paths(callback_job: i64) -> Vec<String> {
    let mut paths = vec![
        "/v1/gyros".to_string(),
        "/v1/fleet".to_string(),
        "/v1/jobs?limit=1000".to_string(),
        format!("/v1/jobs/{callback_job}"),
    ];
    for serial in ["GYRO-A", "GYRO-B"] {
        paths.push(format!("/v1/gyros/{serial}"));
        for axis in ["x", "y", "z"] {
            for coef in ["N", "B", "K"] {
                paths.push(format!(
                    "/v1/gyros/{serial}/coefficients?axis={axis}&coef={coef}"
                ));
            }
        }
        paths.push(format!("/v1/gyros/{serial}/forecast"));
        paths.push(format!(
            "/v1/gyros/{serial}/forecast?axis=x&coef=N&model=classic&horizon=5"
        ));
    }
    paths
}

/// A SQLite server with two analysed gyros (three runs), one job whose
/// webhook was delivered at the second attempt, the webhook secret kept
/// in the database, then stopped and given an admin key.
async fn lab() -> Lab {
    let (hook, hook_requests) = receiver().await;
    let app = common::spawn_app_in(tempfile::tempdir().unwrap(), |c| {
        c.webhook_allow = vec!["127.0.0.1".parse().unwrap()];
        c.webhook_backoff.base = Duration::from_millis(100);
    })
    .await;
    let files = tempfile::tempdir().unwrap();
    let a = common::sim::drifting_increments(files.path(), "a.csv", 120, 11);
    let b1 = common::sim::drifting_increments(files.path(), "b1.csv", 60, 12);
    let b2 = common::sim::drifting_increments(files.path(), "b2.csv", 60, 13);
    let callback_job = upload(&app, "GYRO-A", "2026-01-01T00:00:00Z", a, None, Some(&hook)).await;
    let b_jobs = [
        upload(&app, "GYRO-B", "2026-01-02T00:00:00Z", b1, None, None).await,
        upload(&app, "GYRO-B", "2026-01-03T00:00:00Z", b2, None, None).await,
    ];
    for job in [callback_job].into_iter().chain(b_jobs) {
        wait_succeeded(&app, job).await;
    }
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        let job = get_json(&app, &format!("/v1/jobs/{callback_job}")).await;
        if job["callback"]["state"] == "delivered" {
            assert_eq!(job["callback"]["attempt_count"], 2, "{job}");
            break;
        }
        assert!(Instant::now() < deadline, "webhook not delivered: {job}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    assert_eq!(hook_requests.load(Ordering::SeqCst), 2);

    // Taken before any key exists, when no request needs one: once a key
    // is made every request must carry one, and the copy is read with the
    // copied admin key, which also proves the key was copied.
    let mut answers = Vec::new();
    for path in compared_paths(callback_job) {
        let (status, body) = get(&app, &path, None).await;
        assert_eq!(status, StatusCode::OK, "GET {path}: {body}");
        answers.push((path, body));
    }
    let dir = app.stop().await;
    let db = dir.path().join("test.db");
    let key = common::create_key(&db, "admin", "t");
    let store = Store::open(&format!("sqlite://{}", db.display()))
        .await
        .unwrap();
    let secret = store
        .stored_webhook_secret()
        .await
        .unwrap()
        .expect("the delivery's signature stored the webhook secret");
    let counts = counts(&store).await;
    store.close().await;
    let lab = Lab {
        dir,
        answers,
        key,
        secret,
        counts,
    };
    // Every table has rows except batches (no multipart upload).
    for (table, rows) in TABLES.iter().zip(&lab.counts) {
        assert_eq!(*rows == 0, *table == "batches", "{table}: {rows} rows");
    }
    lab
}

async fn counts(store: &Store) -> Vec<u64> {
    let mut counts = Vec::new();
    for table in TABLES {
        let n: i64 =
            sqlx::query_scalar(sqlx::AssertSqlSafe(format!("SELECT COUNT(*) FROM {table}")))
                .fetch_one(store.pool())
                .await
                .unwrap();
        counts.push(n as u64);
    }
    counts
}

/// `gyrocast migrate-db --from FROM --to TO`: (success, stdout, stderr).
fn migrate(from: &str, to: &str) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gyrocast"))
        .args(["migrate-db", "--from", from, "--to", to])
        .output()
        .expect("gyrocast migrate-db runs");
    (
        out.status.success(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

/// Runs a successful migration and checks its report against the source's
/// counts; returns the report.
fn migrate_ok(lab: &Lab, to: &str) -> Value {
    let started = Instant::now();
    let (ok, stdout, stderr) = migrate(&lab.url(), to);
    assert!(ok, "migrate-db failed: {stderr}");
    eprintln!("migrate-db took {:.2} s", started.elapsed().as_secs_f64());
    let report: Value = serde_json::from_str(&stdout).expect("the report is JSON");
    let tables: Vec<(&str, u64)> = report["tables"]
        .as_array()
        .expect("tables")
        .iter()
        .map(|t| (t["table"].as_str().unwrap(), t["rows"].as_u64().unwrap()))
        .collect();
    let expected: Vec<(&str, u64)> = TABLES.iter().copied().zip(lab.counts.clone()).collect();
    assert_eq!(tables, expected, "{report}");
    let sha = report["frames_sha256"].as_str().expect("frames_sha256");
    assert!(
        sha.len() == 64 && sha.bytes().all(|b| b.is_ascii_hexdigit()),
        "{sha}"
    );
    assert!(report["seconds"].as_f64().is_some_and(|s| s >= 0.0));
    let runs = lab.counts[2];
    assert!(
        stderr.contains(&format!("copying runs: {runs} rows")),
        "{stderr}"
    );
    report
}

/// A server on the copy answers every compared GET as the original did
/// (with the copied key), its webhook secret is the original's, and a new
/// upload gets ids after the copied ones.
async fn the_copy_answers_as_the_original(lab: &Lab, to: String) {
    let app = common::spawn_app_on(tempfile::tempdir().unwrap(), to, |_| {}).await;
    let key = Some(lab.key.as_str());
    assert_eq!(
        get(&app, "/v1/gyros", None).await.0,
        StatusCode::UNAUTHORIZED
    );
    for (path, was) in &lab.answers {
        let (status, now) = get(&app, path, key).await;
        assert_eq!(status, StatusCode::OK, "GET {path}: {now}");
        assert_eq!(&now, was, "GET {path} differs on the copy");
    }
    let files = tempfile::tempdir().unwrap();
    let body = common::sim::drifting_increments(files.path(), "c.csv", 40, 14);
    let job = upload(&app, "GYRO-C", "2026-01-04T00:00:00Z", body, key, None).await;
    assert_eq!(
        job,
        lab.counts[3] as i64 + 1,
        "the next job id follows the copied ones"
    );
    let done = common::wait_job_with_key(&app, job, &lab.key).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    assert_eq!(done["run_id"], lab.counts[2] as i64 + 1, "{done}");
    let db = app.db.clone();
    app.stop().await;

    let out = Command::new(env!("CARGO_BIN_EXE_gyrocast"))
        .args(["webhook-secret", "--db", &db])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(String::from_utf8(out.stdout).unwrap().trim(), lab.secret);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sqlite_to_postgres_copies_everything_and_the_copy_answers_the_same() {
    let Some(pg) = common::postgres::server() else {
        return;
    };
    let lab = lab().await;
    let to = pg.fresh_database();
    let report = migrate_ok(&lab, &to);

    // And back (PostgreSQL to SQLite): the same rows and frames.
    let back = tempfile::tempdir().unwrap();
    let back_url = format!("sqlite://{}", back.path().join("back.db").display());
    let (ok, stdout, stderr) = migrate(&to, &back_url);
    assert!(ok, "{stderr}");
    let back_report: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(back_report["tables"], report["tables"]);
    assert_eq!(back_report["frames_sha256"], report["frames_sha256"]);

    // Every copied gyro has a generation, and so has the whole store.
    let store = Store::open(&to).await.unwrap();
    let gens: Vec<(String, i64)> =
        sqlx::query_as("SELECT serial, gen FROM generations ORDER BY serial")
            .fetch_all(store.pool())
            .await
            .unwrap();
    store.close().await;
    let serials: Vec<&str> = gens.iter().map(|(s, _)| s.as_str()).collect();
    assert_eq!(serials, ["", "GYRO-A", "GYRO-B"], "{gens:?}");
    assert!(gens.iter().all(|(_, g)| *g >= 1), "{gens:?}");

    the_copy_answers_as_the_original(&lab, to).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_non_empty_target_is_refused_naming_its_table() {
    // The smallest source: a database with one key (`keys create` makes it).
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("keys.db");
    common::create_key(&db, "read", "t");
    let from = format!("sqlite://{}", db.display());

    let mut targets = vec![format!("sqlite://{}", dir.path().join("copy.db").display())];
    if let Some(pg) = common::postgres::server() {
        targets.push(pg.fresh_database());
    }
    for to in &targets {
        let (ok, _, stderr) = migrate(&from, to);
        assert!(ok, "first copy into {to}: {stderr}");
        let (ok, stdout, stderr) = migrate(&from, to);
        assert!(!ok, "a second copy into {to} succeeded: {stdout}");
        assert!(stdout.is_empty(), "{stdout}");
        assert!(
            stderr.contains("not empty") && stderr.contains("table api_keys has 1 rows"),
            "{stderr}"
        );
    }

    // The same database twice, and a database a server holds.
    let (ok, _, stderr) = migrate(&from, &from);
    assert!(!ok && stderr.contains("same database"), "{stderr}");
    let app = common::spawn_app().await;
    let (ok, _, stderr) = migrate(&app.db, &targets[0]);
    assert!(!ok && stderr.contains("in use"), "{stderr}");
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sqlite_to_sqlite_copies_every_row_exactly() {
    let lab = lab().await;
    let out = tempfile::tempdir().unwrap();
    let copy = out.path().join("copy.db");
    let to = format!("sqlite://{}", copy.display());
    let report = migrate_ok(&lab, &to);

    // Every row equal, value for value: the copy attached to the source.
    let store = Store::open(&lab.url()).await.unwrap();
    let mut conn = store.pool().acquire().await.unwrap();
    sqlx::query("ATTACH DATABASE $1 AS copy")
        .bind(copy.display().to_string())
        .execute(&mut *conn)
        .await
        .unwrap();
    for table in TABLES {
        for (a, b) in [("main", "copy"), ("copy", "main")] {
            let sql = format!(
                "SELECT COUNT(*) FROM (SELECT * FROM {a}.{table} EXCEPT SELECT * FROM {b}.{table})"
            );
            let differing: i64 = sqlx::query_scalar(sqlx::AssertSqlSafe(sql))
                .fetch_one(&mut *conn)
                .await
                .unwrap();
            assert_eq!(differing, 0, "{table}: rows of {a} missing from {b}");
        }
    }
    sqlx::query("DETACH DATABASE copy")
        .execute(&mut *conn)
        .await
        .unwrap();
    drop(conn);
    store.close().await;

    // Copying the copy gives the same frames checksum.
    let again = format!("sqlite://{}", out.path().join("again.db").display());
    let (ok, stdout, stderr) = migrate(&to, &again);
    assert!(ok, "{stderr}");
    let second: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(second["frames_sha256"], report["frames_sha256"]);
    assert_eq!(second["tables"], report["tables"]);

    the_copy_answers_as_the_original(&lab, to).await;
}
