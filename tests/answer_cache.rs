//! The answer cache never serves a stale history, forecast or chart: a new
//! run, a reanalysis or a deletion for one gyro changes that gyro's answers at once,
//! while another gyro's answers stay exactly as they were.

mod common;

use common::TestApp;
use reqwest::StatusCode;
use serde_json::Value;

/// Uploads 100 s of white rate noise at 100 Hz, f64le, one axis (five
/// 20 s frames), and waits for its job; returns the run's id.
async fn upload(app: &TestApp, serial: &str, seed: u64, day: u32) -> i64 {
    let query = format!(
        "sample_rate_hz=100&input=rate&unit=deg/s&format=f64le&started_at=2026-03-{day:02}T08:00:00Z"
    );
    let body = common::sim::white_f64le(seed, 10_000, 0.5);
    let created =
        common::api::upload_and_wait(app, serial, &query, "application/octet-stream", body).await;
    created["run"]["id"].as_i64().unwrap()
}

async fn body(app: &TestApp, path: &str) -> (StatusCode, String) {
    let resp = app.client.get(app.url(path)).send().await.unwrap();
    (resp.status(), resp.text().await.unwrap())
}

async fn delete_run(app: &TestApp, run: i64) {
    let resp = app
        .client
        .delete(app.url(&format!("/v1/runs/{run}")))
        .send()
        .await
        .unwrap();
    assert!(
        resp.status().is_success(),
        "DELETE run {run}: {}",
        resp.status()
    );
}

fn points(history: &str) -> usize {
    let v: Value = serde_json::from_str(history).unwrap();
    v["points"].as_array().unwrap().len()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn new_runs_and_deletions_refresh_only_their_gyro() {
    let app = common::spawn_app().await;
    let a_run = upload(&app, "SN-A", 1, 1).await;
    let b_run = upload(&app, "SN-B", 2, 1).await;

    let a_hist = "/v1/gyros/SN-A/coefficients?coef=N";
    let a_fc = "/v1/gyros/SN-A/forecast?coef=N&model=classic&horizon=3";
    let a_svg = "/v1/gyros/SN-A/forecast.svg?coef=N&model=classic&horizon=3";
    let b_hist = "/v1/gyros/SN-B/coefficients?coef=N";
    let b_fc = "/v1/gyros/SN-B/forecast?coef=N&model=classic&horizon=3";
    let mut before = Vec::new();
    for path in [a_hist, a_fc, a_svg, b_hist, b_fc] {
        let (status, text) = body(&app, path).await;
        assert_eq!(status, StatusCode::OK, "{path}: {text}");
        // Asked twice, so the answer is certainly cached.
        assert_eq!(body(&app, path).await.1, text, "{path} is not stable");
        before.push(text);
    }
    assert_eq!(points(&before[0]), 5);

    // A second run of SN-A: its answers change, SN-B's do not.
    upload(&app, "SN-A", 3, 2).await;
    let (_, a_hist_now) = body(&app, a_hist).await;
    assert_eq!(points(&a_hist_now), 10, "SN-A's history is stale");
    assert_ne!(
        body(&app, a_fc).await.1,
        before[1],
        "SN-A's forecast is stale"
    );
    assert_ne!(
        body(&app, a_svg).await.1,
        before[2],
        "SN-A's chart is stale"
    );
    assert_eq!(body(&app, b_hist).await.1, before[3]);
    assert_eq!(body(&app, b_fc).await.1, before[4]);

    // A reanalysis with 10 s frames changes SN-A's history through job
    // results alone, with no upload in between.
    let resp = app
        .client
        .post(app.url("/v1/gyros/SN-A/reanalyze?frame_s=10"))
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), StatusCode::ACCEPTED);
    let v: Value = resp.json().await.unwrap();
    for job in v["jobs"].as_array().unwrap() {
        let id = job["id"].as_i64().unwrap();
        common::api::wait_succeeded(&app, id).await;
    }
    let (_, a_hist_now) = body(&app, a_hist).await;
    assert_eq!(
        points(&a_hist_now),
        20,
        "SN-A's history missed the reanalysis"
    );
    assert_eq!(body(&app, b_hist).await.1, before[3]);

    // Deleting SN-B's only run empties its history at once.
    delete_run(&app, b_run).await;
    let (status, text) = body(&app, b_hist).await;
    assert!(
        status == StatusCode::NOT_FOUND || (status == StatusCode::OK && points(&text) == 0),
        "SN-B's history survived its run's deletion: {status} {text}"
    );
    assert_eq!(body(&app, a_hist).await.1, a_hist_now);

    // And a deleted run of SN-A takes its ten frames out of SN-A's history.
    delete_run(&app, a_run).await;
    assert_eq!(points(&body(&app, a_hist).await.1), 10);
}
