//! Every stored result says which analysis method produced it: runs and
//! history points carry a method version, results of an older method are
//! flagged (on the run and in the history's warnings), and one call
//! analyses every outdated run again.

mod common;

use common::api::{get_checked, get_json, upload_and_wait, wait_ok};
use common::sim::{RATE_Q, rate_csv};
use gyrocast::analysis::method::METHOD_VERSION;
use reqwest::StatusCode;
use serde_json::Value;

async fn post(app: &common::TestApp, path: &str) -> (StatusCode, Value) {
    let resp = app.client.post(app.url(path)).send().await.unwrap();
    let status = resp.status();
    (status, resp.json().await.unwrap())
}

/// Marks every stored result as made by method 1, as a database written
/// before the current method holds them.
async fn age_results(db: &std::path::Path) {
    use sqlx::ConnectOptions;
    let mut conn = sqlx::sqlite::SqliteConnectOptions::new()
        .filename(db)
        .connect()
        .await
        .unwrap();
    for sql in [
        "UPDATE runs SET method_version = 1, analysis_json = json_remove(analysis_json, '$.method')",
        "UPDATE frames SET method_version = 1",
    ] {
        sqlx::query(sql).execute(&mut conn).await.unwrap();
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn outdated_runs_are_flagged_and_reanalysed_in_one_call() {
    let app = common::spawn_app().await;
    let files = tempfile::tempdir().unwrap();
    let mut runs = Vec::new();
    for (serial, seed) in [("SN-OLD-1", 1), ("SN-OLD-2", 2)] {
        let body = rate_csv(files.path(), &format!("{serial}.csv"), "x", 60, Some(seed));
        let created = upload_and_wait(&app, serial, RATE_Q, "text/csv", body).await;
        runs.push(created["run"]["id"].as_i64().unwrap());
    }
    // Fresh results are current.
    let run = get_json(&app, &format!("/v1/runs/{}", runs[0])).await;
    assert_eq!(run["method_version"], METHOD_VERSION, "{run}");
    assert_eq!(run["outdated"], false);
    let analysis = get_json(&app, &format!("/v1/runs/{}/analysis", runs[0])).await;
    assert_eq!(analysis["method"]["version"], METHOD_VERSION);
    let (status, nothing) = post(&app, "/v1/reanalyze-outdated").await;
    assert_eq!(status, StatusCode::OK, "{nothing}");
    assert_eq!(nothing["batch"], Value::Null);

    let dir = app.stop().await;
    age_results(&dir.path().join("test.db")).await;
    let app = common::spawn_app_in(dir, |_| {}).await;

    for r in &runs {
        let (status, run) = get_checked(&app, "/v1/runs/{id}", &format!("/v1/runs/{r}")).await;
        assert_eq!(status, StatusCode::OK);
        assert_eq!(run["method_version"], 1, "{run}");
        assert_eq!(run["outdated"], true, "{run}");
    }
    let (_, history) = get_checked(
        &app,
        "/v1/gyros/{serial}/coefficients",
        "/v1/gyros/SN-OLD-1/coefficients?coef=N",
    )
    .await;
    let points = history["points"].as_array().unwrap();
    assert_eq!(points.len(), 3, "{history}");
    assert!(points.iter().all(|p| p["method_version"] == 1), "{history}");
    let warning = history["warnings"][0].as_str().unwrap();
    assert!(
        warning.contains(&format!("run {}", runs[0])) && warning.contains("reanalyze-outdated"),
        "{warning}"
    );

    // One call, one batch, one job per outdated run of every gyro.
    let (status, batch) = post(&app, "/v1/reanalyze-outdated").await;
    assert_eq!(status, StatusCode::ACCEPTED, "{batch}");
    let jobs = batch["jobs"].as_array().unwrap();
    let mut queued: Vec<i64> = jobs.iter().map(|j| j["run_id"].as_i64().unwrap()).collect();
    queued.sort();
    assert_eq!(queued, runs);
    // A run is queued again only once: while its job is queued or running
    // it is skipped, and once the job has written its result it is current.
    let (status, again) = post(&app, "/v1/reanalyze-outdated").await;
    assert_eq!(status, StatusCode::OK, "{again}");
    assert_eq!(again["batch"], Value::Null);
    for j in jobs {
        wait_ok(&app, j["id"].as_i64().unwrap()).await;
    }
    for r in &runs {
        let run = get_json(&app, &format!("/v1/runs/{r}")).await;
        assert_eq!(run["method_version"], METHOD_VERSION, "{run}");
        assert_eq!(run["outdated"], false);
    }
    let history = get_json(&app, "/v1/gyros/SN-OLD-1/coefficients?coef=N").await;
    let points = history["points"].as_array().unwrap();
    assert_eq!(points.len(), 3, "not duplicated: {history}");
    assert!(points.iter().all(|p| p["method_version"] == METHOD_VERSION));
    assert_eq!(history["warnings"], serde_json::json!([]));
    let (status, nothing) = post(&app, "/v1/gyros/SN-OLD-2/reanalyze?outdated=true").await;
    assert_eq!(status, StatusCode::OK, "{nothing}");
    assert_eq!(nothing["jobs"], serde_json::json!([]));
    app.stop().await;
}
