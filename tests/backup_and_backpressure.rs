//! Backups restore every run and history; a full queue refuses uploads
//! with 503 + Retry-After and stores nothing.

mod common;

use std::process::Command;

use common::api::get_json;
use common::sim::{RATE_Q, rate_csv};
use serde_json::Value;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_queue_answers_503_and_stores_nothing() {
    let app = common::spawn_app_in(tempfile::tempdir().unwrap(), |c| c.max_queue = 0).await;
    let csv = rate_csv(app.dir.path(), "run.csv", "x", 60, None);
    let resp = common::api::post_csv(&app, "SN-B1", RATE_Q, csv).await;
    assert_eq!(resp.status(), 503);
    assert_eq!(resp.headers()["retry-after"], "30");
    assert_eq!(resp.headers()["content-type"], "application/problem+json");
    let body: Value = resp.json().await.unwrap();
    common::openapi::check_response("POST", "/v1/gyros/{serial}/runs", 503, &body);
    assert!(
        body["detail"].as_str().unwrap().contains("limit 0"),
        "{body}"
    );
    assert_eq!(
        get_json(&app, "/v1/gyros").await["gyros"],
        serde_json::json!([])
    );
    assert_eq!(
        get_json(&app, "/v1/jobs").await["jobs"],
        serde_json::json!([])
    );
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_backup_taken_while_serving_restores_every_run_and_history() {
    let app = common::spawn_app().await;
    let csv = rate_csv(app.dir.path(), "run.csv", "x,y", 120, None);
    let created = common::api::upload_and_wait(&app, "SN-B1", RATE_Q, "text/csv", csv).await;
    let history = "/v1/gyros/SN-B1/coefficients?axis=y&coef=N";
    let before = get_json(&app, history).await;
    assert_eq!(before["points"].as_array().unwrap().len(), 6);

    let copy = app.dir.path().join("backup.db");
    let out = Command::new(env!("CARGO_BIN_EXE_gyrocast"))
        .args(["backup", "--db"])
        .arg(format!("sqlite://{}", app.db_path().display()))
        .arg("--to")
        .arg(&copy)
        .output()
        .expect("backup runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // A second backup to the same file is refused, naming the flag.
    let again = Command::new(env!("CARGO_BIN_EXE_gyrocast"))
        .args(["backup", "--to"])
        .arg(&copy)
        .output()
        .unwrap();
    assert_eq!(again.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&again.stderr).contains("--to"));
    let run = format!("/v1/runs/{}", created["run"]["id"]);
    let run_before = get_json(&app, &run).await;
    let dir = app.stop().await;

    // Restore: a server started on the copy serves the same run and history.
    let restored_dir = tempfile::tempdir().unwrap();
    std::fs::copy(&copy, restored_dir.path().join("test.db")).unwrap();
    drop(dir);
    let restored = common::spawn_app_in(restored_dir, |_| {}).await;
    assert_eq!(get_json(&restored, history).await, before);
    assert_eq!(get_json(&restored, &run).await, run_before);
    restored.stop().await;
}
