//! A full disk and a read-only database: clear 507/503 problems, nothing
//! acknowledged that is not on disk, nothing stored half, every earlier
//! run intact, and the database healthy afterwards.

mod common;

use std::time::Duration;

use common::api::get_json;
use common::sim::RATE_Q;
use serde_json::Value;

/// 100 Hz rate noise on one axis for `seconds`, as CSV.
fn recording(dir: &std::path::Path, name: &str, seconds: u32) -> Vec<u8> {
    common::sim::rate_csv(dir, name, "x", seconds, None)
}

async fn upload(app: &common::TestApp, body: Vec<u8>) -> reqwest::Response {
    common::api::post_csv(app, "SN-F1", RATE_Q, body).await
}

async fn runs_of(app: &common::TestApp) -> i64 {
    get_json(app, "/v1/gyros/SN-F1").await["runs"]
        .as_i64()
        .unwrap_or(0)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_disk_answers_507_and_keeps_what_it_had() {
    let dir = tempfile::tempdir().unwrap();
    let small = recording(dir.path(), "small.csv", 60);
    let big = recording(dir.path(), "big.csv", 6000);
    let app = common::spawn_app_in(dir, |c| c.max_db_bytes = Some(2 * 1024 * 1024)).await;

    common::api::upload_and_wait(&app, "SN-F1", RATE_Q, "text/csv", small).await;

    // 600 000 samples, 4.8 MB as stored: past the 2 MiB cap.
    let resp = upload(&app, big.clone()).await;
    assert_eq!(resp.status(), 507);
    assert_eq!(resp.headers()["content-type"], "application/problem+json");
    let body: Value = resp.json().await.unwrap();
    common::openapi::check_response("POST", "/v1/gyros/{serial}/runs", 507, &body);
    let detail = body["detail"].as_str().unwrap();
    assert!(detail.contains("nothing was stored"), "{detail}");
    assert!(
        !detail.to_lowercase().contains("sqlite") && !detail.contains("INSERT"),
        "{detail}"
    );

    // Reads go on, the first run and its history are intact, nothing half-stored.
    assert_eq!(runs_of(&app).await, 1);
    let history = get_json(&app, "/v1/gyros/SN-F1/coefficients?axis=x&coef=N").await;
    assert_eq!(history["points"].as_array().unwrap().len(), 3, "{history}");

    // With room again (the cap lifted), the same upload goes through.
    let dir = app.stop().await;
    assert_eq!(
        common::integrity_check(&dir.path().join("test.db")).await,
        "ok"
    );
    let app = common::spawn_app_in(dir, |_| {}).await;
    let resp = upload(&app, big).await;
    assert_eq!(resp.status(), 202);
    assert_eq!(runs_of(&app).await, 2);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_read_only_database_serves_reads_and_refuses_writes_with_503() {
    let dir = tempfile::tempdir().unwrap();
    let body = recording(dir.path(), "r.csv", 60);
    let app = common::spawn_app_in(dir, |_| {}).await;
    let created: Value = upload(&app, body.clone()).await.json().await.unwrap();
    let job_id = created["job"]["id"].as_i64().unwrap();
    common::wait_job(&app, job_id, Duration::from_secs(60)).await;
    let run_id = created["run"]["id"].as_i64().unwrap();
    let dir = app.stop().await;

    let db = dir.path().join("test.db");
    let app = common::spawn_app_in(dir, |c| {
        c.db = format!("sqlite://{}?mode=ro", db.display());
    })
    .await;
    assert_eq!(runs_of(&app).await, 1);
    let resp = app
        .client
        .get(app.url("/v1/gyros/SN-F1/forecast?axis=x&coef=N&horizon=2"))
        .send()
        .await
        .unwrap();
    assert!(
        resp.status() == 200 || resp.status() == 422,
        "{}",
        resp.status()
    );

    let resp = upload(&app, recording(app.dir.path(), "r2.csv", 40)).await;
    assert_eq!(resp.status(), 503);
    assert!(resp.headers().contains_key("retry-after"));
    let p: Value = resp.json().await.unwrap();
    common::openapi::check_response("POST", "/v1/gyros/{serial}/runs", 503, &p);
    assert!(p["detail"].as_str().unwrap().contains("read-only"), "{p}");

    // Other writes fail the same way, as documented problems.
    let resp = app
        .client
        .delete(app.url(&format!("/v1/runs/{run_id}")))
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), 503);
    let p: Value = resp.json().await.unwrap();
    common::openapi::check_response("DELETE", "/v1/runs/{id}", 503, &p);
    let resp = app
        .client
        .post(app.url("/v1/gyros/SN-F1/reanalyze"))
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), 503);
    let dir = app.stop().await;
    assert_eq!(
        common::integrity_check(&dir.path().join("test.db")).await,
        "ok"
    );
}
