//! End-to-end tests of the HTTP API, used as a lab would use it: simulate
//! recordings, upload them, wait for the jobs, read histories, analyses,
//! forecasts and the fleet view, reanalyse, delete, restart. One test per
//! feature, each on its own server; a feature that needs earlier steps
//! (a batch to reanalyse, a reanalysis to delete from) sets them up with
//! the helpers below.

mod common;

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use common::TestApp;
use common::api::{JOB_WAIT, answer, get_checked, get_ok, wait_ok};
use common::sim::INCREMENT_Q as UPLOAD_Q;
use reqwest::StatusCode;
use reqwest::header::{HeaderMap, LOCATION};
use serde_json::Value;

/// Makes each named test `async fn NAME(app: TestApp)` two tests,
/// `NAME::sqlite` and `NAME::postgres`: the same steps on a server over a
/// SQLite file and over a fresh PostgreSQL database. The PostgreSQL one
/// returns at once, after one printed notice, when no server can be
/// started (CI sets `GYROCAST_REQUIRE_POSTGRES=1`, which fails instead).
/// `NAME with TWEAK` adjusts both servers' config.
macro_rules! on_both_backends {
    ($($name:ident $(with $tweak:expr)?),* $(,)?) => {$(
        mod $name {
            use super::*;

            #[allow(unused_variables)]
            fn tweak(config: &mut gyrocast::server::ServeConfig) {
                $(($tweak)(config);)?
            }

            #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
            async fn sqlite() {
                super::$name(common::spawn_app_in(tempfile::tempdir().unwrap(), tweak).await).await;
            }

            #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
            async fn postgres() {
                if let Some(app) = common::spawn_postgres_app_with(tweak).await {
                    super::$name(app).await;
                }
            }
        }
    )*};
}

on_both_backends!(
    upload_answers_202_with_the_stored_run_and_its_queued_job,
    a_finished_job_shows_its_attempt_and_the_run_is_analysed,
    reposting_the_same_upload_is_200_with_the_same_run_and_no_job,
    idempotency_key_replays_the_run_and_refuses_another_body,
    history_equals_the_cli_frame_coefficients,
    stored_analysis_is_the_cli_json,
    classic_forecast_with_a_holdout_equals_a_plain_gm11,
    overlapping_frames_are_graded_a_frame_apart,
    improved_forecast_grade_follows_its_c_ratio,
    a_default_forecast_is_read_precomputed_and_equals_one_computed,
    a_precomputed_forecast_is_never_served_for_another_history,
    fleet_and_gyro_list_show_the_uploaded_gyro,
    gyro_view_shows_the_latest_frame_and_an_unknown_serial_is_404,
    a_multipart_upload_of_two_recordings_is_one_batch,
    reanalysis_makes_one_job_per_run_and_replaces_the_history,
    deleting_a_run_removes_its_frames_and_refreshes_the_forecasts,
    health_readiness_and_metrics_answer_after_a_job,
    a_graceful_restart_on_the_same_database_changes_no_answer,
    concurrent_uploads_are_all_accepted,
    a_queued_job_can_be_canceled with |c: &mut gyrocast::server::ServeConfig| c.workers = 1,
    a_time_column_gives_the_rate_and_the_start_and_columns_choose_the_axes,
    gaps_are_refused_by_default_and_split_into_runs_on_request,
    ros_bags_upload_as_the_csv_of_their_messages,
);

const AXES: [&str; 3] = ["x", "y", "z"];
const COEFS: [&str; 5] = ["Q", "N", "B", "K", "R"];

async fn upload(
    app: &TestApp,
    serial: &str,
    query: &str,
    body: Vec<u8>,
    key: Option<&str>,
) -> (StatusCode, HeaderMap, Value) {
    let mut req = app
        .client
        .post(app.url(&format!("/v1/gyros/{serial}/runs?{query}")))
        .header("content-type", "text/csv")
        .body(body);
    if let Some(k) = key {
        req = req.header("idempotency-key", k);
    }
    answer(
        req.send().await.expect("upload"),
        "POST",
        "/v1/gyros/{serial}/runs",
    )
    .await
}

/// A logger's CSV: Unix times in a `Time (s)` column, three gyro axes and a
/// temperature. Without `sample_rate_hz` or `started_at`, the time column
/// gives both; `columns` leaves the temperature out.
async fn a_time_column_gives_the_rate_and_the_start_and_columns_choose_the_axes(app: TestApp) {
    // 2026-01-01T00:00:00.5Z, 100 Hz, printed to the microsecond.
    let t0 = 1_767_225_600.5;
    let mut body = String::from("Time (s),gx,gy,gz,temp\n");
    for i in 0..3000 {
        let v = hashed_noise(i as u64);
        body.push_str(&format!(
            "{:.6},{v},{},{},21.{}\n",
            t0 + f64::from(i) * 0.01,
            -v * 0.5,
            v * 0.25 + 0.01,
            i % 10
        ));
    }
    let query = "input=rate&unit=deg/s&frame_s=10&columns=gx,gy,gz";
    let (status, _, created) = upload(&app, "LOGGER-1", query, body.into_bytes(), None).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{created}");
    let run = &created["run"];
    assert_eq!(run["sample_rate_hz"], 100.0);
    assert_eq!(run["n_samples"], 3000);
    assert_eq!(run["axes"], serde_json::json!(["gx", "gy", "gz"]));
    assert_eq!(run["started_at"], "2026-01-01T00:00:00.5Z");
    app.stop().await;
}

/// The ROS fixtures (tests/ros_bags.rs): a ROS 2 bag and a ROS 1 bag of
/// one recording, sent as they are, store and analyse as its CSV does,
/// with the stamps' start; a bag with two IMU topics is refused naming
/// them until `topic` picks one, and `topic` means nothing to a CSV.
async fn ros_bags_upload_as_the_csv_of_their_messages(app: TestApp) {
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/ros");
    let post = |serial: &'static str, query: String, media: &'static str, file: &'static str| {
        let body = std::fs::read(fixtures.join(file)).unwrap();
        let req = app
            .client
            .post(app.url(&format!("/v1/gyros/{serial}/runs?{query}")))
            .header("content-type", media)
            .body(body);
        async move { answer(req.send().await.unwrap(), "POST", "/v1/gyros/{serial}/runs").await }
    };
    let (status, _, refused) = post(
        "BAG-1",
        "format=bag&frame_s=10".into(),
        "application/octet-stream",
        "imu.bag",
    )
    .await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{refused}");
    let detail = refused["detail"].as_str().unwrap();
    assert!(detail.contains("\"/imu/data\", \"/imu/raw\""), "{detail}");
    let (status, _, refused) = post(
        "CSV-1",
        "input=rate&unit=rad/s&topic=/imu/data".into(),
        "text/csv",
        "imu.csv",
    )
    .await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{refused}");

    let mut analyses = Vec::new();
    for (serial, query, media, file) in [
        ("CSV-1", "input=rate&unit=rad/s", "text/csv", "imu.csv"),
        (
            "BAG-1",
            "format=bag&topic=/imu/data",
            "application/octet-stream",
            "imu.bag",
        ),
        (
            "BAG-2",
            "format=mcap&topic=/imu/data",
            "application/octet-stream",
            "imu.mcap",
        ),
    ] {
        let (status, _, created) = post(serial, format!("{query}&frame_s=10"), media, file).await;
        assert_eq!(status, StatusCode::ACCEPTED, "{file}: {created}");
        assert_eq!(created["run"]["sample_rate_hz"], 50.0, "{file}");
        assert_eq!(created["run"]["n_samples"], 1200, "{file}");
        assert_eq!(
            created["run"]["started_at"], "2026-01-01T00:00:00Z",
            "{file}"
        );
        assert_eq!(
            created["run"]["axes"],
            serde_json::json!(["gx", "gy", "gz"])
        );
        wait_ok(&app, created["job"]["id"].as_i64().unwrap()).await;
        let run_id = created["run"]["id"].as_i64().unwrap();
        let path = format!("/v1/runs/{run_id}/analysis");
        analyses.push(get_ok(&app, "/v1/runs/{id}/analysis", &path).await);
    }
    for other in &analyses[1..] {
        assert_json_close(&other["axes"], &analyses[0]["axes"], 1e-12, "axes");
        assert_eq!(other["timing"], analyses[0]["timing"]);
    }
    app.stop().await;
}

/// A logger's CSV with two dropouts: refused by default (422 naming the
/// gap), and with `gaps=split` stored as a batch of one run per gap-free
/// stretch, each at its own start, the short tail left out and listed.
async fn gaps_are_refused_by_default_and_split_into_runs_on_request(app: TestApp) {
    // 2026-01-01T00:00:00Z, 100 Hz: 2000 samples, 5 s missing, 1500
    // samples, 1 s missing, 300 samples (under one 10 s frame).
    let t0 = 1_767_225_600.0;
    let mut body = String::from("time_s,x\n");
    let mut t = t0;
    for i in 0..3800u32 {
        if i == 2000 {
            t += 5.0;
        }
        if i == 3500 {
            t += 1.0;
        }
        let v = hashed_noise(u64::from(i));
        body.push_str(&format!("{t:.3},{v}\n"));
        t += 0.01;
    }
    let query = "input=rate&unit=deg/s&frame_s=10";
    let (status, _, refused) =
        upload(&app, "GAPPY-1", query, body.clone().into_bytes(), None).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{refused}");
    let detail = refused["detail"].as_str().unwrap();
    assert!(
        detail.contains("2 gap(s)") && detail.contains("after sample 1999"),
        "{detail}"
    );
    assert!(detail.contains("gaps=split"), "{detail}");

    let split = format!("{query}&gaps=split");
    let (status, headers, created) = upload(&app, "GAPPY-1", &split, body.into_bytes(), None).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{created}");
    assert!(
        headers[LOCATION]
            .to_str()
            .unwrap()
            .starts_with("/v1/batches/")
    );
    let runs = created["runs"].as_array().unwrap();
    let starts: Vec<&str> = runs
        .iter()
        .map(|r| r["started_at"].as_str().unwrap())
        .collect();
    assert_eq!(starts, ["2026-01-01T00:00:00Z", "2026-01-01T00:00:25Z"]);
    let lens: Vec<i64> = runs
        .iter()
        .map(|r| r["n_samples"].as_i64().unwrap())
        .collect();
    assert_eq!(lens, [2000, 1500]);
    let dropped = created["dropped"].as_array().unwrap();
    assert_eq!(dropped.len(), 1, "{created}");
    assert_eq!(dropped[0]["n_samples"], 300);
    assert!((dropped[0]["offset_s"].as_f64().unwrap() - 41.0).abs() < 1e-6);
    wait_batch(&app, created["batch"]["id"].as_i64().unwrap()).await;
    // Frames of 10 s: 2 in the first run, 1 in the second, and the
    // history's points at the stretches' own times (none inside a gap).
    for (run, frames) in runs.iter().zip([2, 1]) {
        let id = run["id"].as_i64().unwrap();
        let a = get_ok(
            &app,
            "/v1/runs/{id}/analysis",
            &format!("/v1/runs/{id}/analysis"),
        )
        .await;
        assert_eq!(a["axes"][0]["frames"].as_array().unwrap().len(), frames);
    }
    let h = history(&app, "GAPPY-1", "x", "N").await;
    let times: Vec<&str> = h["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["t"].as_str().unwrap())
        .collect();
    let frame_centres = [
        "2026-01-01T00:00:05Z",
        "2026-01-01T00:00:15Z",
        "2026-01-01T00:00:30Z",
    ];
    assert!(times.iter().all(|t| frame_centres.contains(t)), "{times:?}");
    assert!(times.contains(&"2026-01-01T00:00:30Z"), "{times:?}");
    app.stop().await;
}

/// `gyrocast analyze` on the same file with the same flags.
fn cli_analysis(path: &Path, frame_s: &str) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_gyrocast"))
        .args([
            "analyze",
            "--rate",
            "500",
            "--input",
            "increment",
            "--unit",
            "arcsec",
            "--frame-s",
            frame_s,
        ])
        .arg(path)
        .output()
        .expect("analyze runs");
    assert!(
        out.status.success(),
        "analyze: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("analyze prints JSON")
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    a == b || (a - b).abs() <= rel * a.abs().max(b.abs())
}

/// Equal JSON, numbers to `rel` relative.
fn assert_json_close(a: &Value, b: &Value, rel: f64, at: &str) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(close(x, y, rel), "{at}: {x} vs {y}");
        }
        (Value::Object(x), Value::Object(y)) => {
            let mut kx: Vec<_> = x.keys().collect();
            let mut ky: Vec<_> = y.keys().collect();
            kx.sort();
            ky.sort();
            assert_eq!(kx, ky, "{at}: keys differ");
            for (k, v) in x {
                assert_json_close(v, &y[k], rel, &format!("{at}.{k}"));
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}: lengths differ");
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                assert_json_close(u, v, rel, &format!("{at}[{i}]"));
            }
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

/// Plain GM(1,1) from the paper's formulas: 1-AGO, neighbour means, least
/// squares for (a, b), then x̂(k+1) = (x0(1) - b/a)(1 - e^a) e^{-ak}.
/// Returns (a, b, x̂0(n+1..=n+h)).
fn gm11(x0: &[f64], h: usize) -> (f64, f64, Vec<f64>) {
    let n = x0.len();
    let x1: Vec<f64> = x0
        .iter()
        .scan(0.0, |s, v| {
            *s += v;
            Some(*s)
        })
        .collect();
    let z: Vec<f64> = (1..n).map(|k| 0.5 * (x1[k] + x1[k - 1])).collect();
    let y = &x0[1..];
    // y = -a z + b by least squares (centred sums).
    let m = z.len() as f64;
    let (zm, ym) = (z.iter().sum::<f64>() / m, y.iter().sum::<f64>() / m);
    let szz: f64 = z.iter().map(|v| (v - zm) * (v - zm)).sum();
    let szy: f64 = z.iter().zip(y).map(|(u, v)| (u - zm) * (v - ym)).sum();
    let a = -szy / szz;
    let b = ym + a * zm;
    let value = |k: usize| (x0[0] - b / a) * (1.0 - a.exp()) * (-a * k as f64).exp();
    (a, b, (n..n + h).map(value).collect())
}

fn pop_std(x: &[f64]) -> f64 {
    let m = x.iter().sum::<f64>() / x.len() as f64;
    (x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / x.len() as f64).sqrt()
}

fn grade(c: f64) -> u64 {
    if c < 0.35 {
        1
    } else if c < 0.5 {
        2
    } else if c < 0.65 {
        3
    } else {
        4
    }
}

fn history_values(h: &Value) -> Vec<f64> {
    h["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["value"].as_f64().unwrap())
        .collect()
}

async fn history(app: &TestApp, serial: &str, axis: &str, coef: &str) -> Value {
    get_ok(
        app,
        "/v1/gyros/{serial}/coefficients",
        &format!("/v1/gyros/{serial}/coefficients?axis={axis}&coef={coef}"),
    )
    .await
}

async fn job_count(app: &TestApp) -> usize {
    get_ok(app, "/v1/jobs", "/v1/jobs?limit=1000").await["jobs"]
        .as_array()
        .unwrap()
        .len()
}

// ---- Shared setup: the runs the features below are checked on. ----------

/// GYRO-A's upload parameters: started 2026-01-01, labelled "shift 1".
fn q_a() -> String {
    format!("{UPLOAD_Q}&started_at=2026-01-01T00:00:00Z&label=shift%201")
}

/// GYRO-A's recording, written to `files`/a.csv: 240 s, 12 frames of 20 s.
fn body_a(files: &Path) -> Vec<u8> {
    common::sim::drifting_increments(files, "a.csv", 240, 1)
}

/// GYRO-A's run uploaded and its job succeeded: (run id, job id).
async fn analysed_run_a(app: &TestApp, files: &Path) -> (i64, i64) {
    let (status, _, created) = upload(app, "GYRO-A", &q_a(), body_a(files), None).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{created}");
    let job_id = created["job"]["id"].as_i64().unwrap();
    wait_ok(app, job_id).await;
    (created["run"]["id"].as_i64().unwrap(), job_id)
}

/// GYRO-I's two 40 s recordings (2 frames each) and their queries,
/// started on 2026-01-02 and 2026-01-03.
fn runs_i(files: &Path) -> [(String, Vec<u8>); 2] {
    [
        (
            format!("{UPLOAD_Q}&started_at=2026-01-02T00:00:00Z"),
            common::sim::drifting_increments(files, "i1.csv", 40, 7),
        ),
        (
            format!("{UPLOAD_Q}&started_at=2026-01-03T00:00:00Z"),
            common::sim::drifting_increments(files, "i2.csv", 40, 8),
        ),
    ]
}

/// GYRO-I's two runs uploaded with Idempotency-Keys and analysed.
async fn analysed_runs_i(app: &TestApp, files: &Path) {
    for ((query, body), key) in runs_i(files).into_iter().zip(["lab-42-a", "lab-42-b"]) {
        let (status, _, created) = upload(app, "GYRO-I", &query, body, Some(key)).await;
        assert_eq!(status, StatusCode::ACCEPTED, "{created}");
        wait_ok(app, created["job"]["id"].as_i64().unwrap()).await;
    }
}

/// GYRO-B's two 120 s recordings (6 frames of 20 s each) as one multipart
/// upload started 2026-02-01.
async fn post_batch_b(app: &TestApp, files: &Path) -> (StatusCode, HeaderMap, Value) {
    let b1 = common::sim::drifting_increments(files, "b1.csv", 120, 3);
    let b2 = common::sim::drifting_increments(files, "b2.csv", 120, 4);
    let part = |bytes: Vec<u8>, name: &str| {
        reqwest::multipart::Part::bytes(bytes)
            .file_name(name.to_string())
            .mime_str("text/csv")
            .unwrap()
    };
    let form = reqwest::multipart::Form::new()
        .part("run1", part(b1, "b1.csv"))
        .part("run2", part(b2, "b2.csv"));
    let resp = app
        .client
        .post(app.url(&format!(
            "/v1/gyros/GYRO-B/runs?{UPLOAD_Q}&started_at=2026-02-01T00:00:00Z"
        )))
        .multipart(form)
        .send()
        .await
        .unwrap();
    answer(resp, "POST", "/v1/gyros/{serial}/runs").await
}

/// Polls a batch until it succeeded (never finished with errors).
async fn wait_batch(app: &TestApp, batch_id: i64) -> Value {
    let deadline = tokio::time::Instant::now() + JOB_WAIT;
    loop {
        let b = get_ok(app, "/v1/batches/{id}", &format!("/v1/batches/{batch_id}")).await;
        if b["status"] == "succeeded" {
            return b;
        }
        assert_ne!(b["status"], "finished_with_errors", "{b}");
        assert!(
            tokio::time::Instant::now() < deadline,
            "batch still {}",
            b["status"]
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

fn run_ids(runs: &Value) -> Vec<i64> {
    runs.as_array()
        .unwrap()
        .iter()
        .map(|r| r["id"].as_i64().unwrap())
        .collect()
}

/// GYRO-B's batch uploaded and analysed: (batch id, its run ids).
async fn analysed_batch_b(app: &TestApp, files: &Path) -> (i64, Vec<i64>) {
    let (status, _, batch) = post_batch_b(app, files).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{batch}");
    let batch_id = batch["batch"]["id"].as_i64().unwrap();
    wait_batch(app, batch_id).await;
    (batch_id, run_ids(&batch["runs"]))
}

/// Asks for GYRO-B's reanalysis with 10 s frames.
async fn post_reanalyze_b(app: &TestApp) -> (StatusCode, HeaderMap, Value) {
    let resp = app
        .client
        .post(app.url("/v1/gyros/GYRO-B/reanalyze?frame_s=10"))
        .send()
        .await
        .unwrap();
    answer(resp, "POST", "/v1/gyros/{serial}/reanalyze").await
}

/// GYRO-B reanalysed with 10 s frames (12 frames per run), every job
/// succeeded: the reanalysis batch's id.
async fn reanalysed_b(app: &TestApp) -> i64 {
    let (status, _, re) = post_reanalyze_b(app).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{re}");
    for j in re["jobs"].as_array().unwrap() {
        wait_ok(app, j["id"].as_i64().unwrap()).await;
    }
    re["batch"]["id"].as_i64().unwrap()
}

async fn delete_run(app: &TestApp, run_id: i64) -> (StatusCode, Value) {
    let resp = app
        .client
        .delete(app.url(&format!("/v1/runs/{run_id}")))
        .send()
        .await
        .unwrap();
    let (status, _, body) = answer(resp, "DELETE", "/v1/runs/{id}").await;
    (status, body)
}

// ---- Uploads, jobs and their deduplication ---------------------------------

async fn upload_answers_202_with_the_stored_run_and_its_queued_job(app: TestApp) {
    let files = tempfile::tempdir().unwrap();
    let body_a = body_a(files.path());
    let (status, headers, created) = upload(&app, "GYRO-A", &q_a(), body_a.clone(), None).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{created}");
    let run = &created["run"];
    let job = &created["job"];
    let run_id = run["id"].as_i64().unwrap();
    let job_id = job["id"].as_i64().unwrap();
    assert_eq!(
        headers["location"].to_str().unwrap(),
        format!("/v1/jobs/{job_id}")
    );
    assert_eq!(run["serial"], "GYRO-A");
    assert_eq!(run["label"], "shift 1");
    assert_eq!(run["sample_rate_hz"], 500.0);
    assert_eq!(run["n_samples"], 120_000);
    assert_eq!(run["duration_s"], 240.0);
    assert_eq!(run["axes"], serde_json::json!(AXES));
    assert_eq!(run["input"], "increment");
    assert_eq!(run["unit"], "arcsec");
    assert_eq!(run["format"], "csv");
    assert_eq!(run["frame_s"], 20.0);
    assert_eq!(run["body_bytes"], body_a.len());
    assert_eq!(run["started_at"], "2026-01-01T00:00:00Z");
    assert_eq!(run["sha256"].as_str().unwrap().len(), 64);
    assert_eq!(run["analysed"], false);
    assert_eq!(job["run_id"], run_id);
    assert_eq!(job["serial"], "GYRO-A");
    assert!(job["batch_id"].is_null());
    assert!(
        matches!(job["status"].as_str(), Some("queued" | "running")),
        "{job}"
    );
    assert_eq!(job["params"]["frame_s"], 20.0);
    assert!(job["error"].is_null());
    assert!(job["created_at"].is_string());
    app.stop().await;
}

async fn a_finished_job_shows_its_attempt_and_the_run_is_analysed(app: TestApp) {
    let files = tempfile::tempdir().unwrap();
    let (status, _, created) = upload(&app, "GYRO-A", &q_a(), body_a(files.path()), None).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{created}");
    let run_id = created["run"]["id"].as_i64().unwrap();
    let job_id = created["job"]["id"].as_i64().unwrap();

    let done = wait_ok(&app, job_id).await;
    assert_eq!(done["attempts"], 1);
    assert_eq!(done["progress"], 1.0);
    assert!(done["started_at"].is_string() && done["finished_at"].is_string());
    let run_now = get_ok(&app, "/v1/runs/{id}", &format!("/v1/runs/{run_id}")).await;
    assert_eq!(run_now["analysed"], true);
    assert_eq!(run_now["job"]["id"], job_id);
    app.stop().await;
}

async fn reposting_the_same_upload_is_200_with_the_same_run_and_no_job(app: TestApp) {
    let files = tempfile::tempdir().unwrap();
    let (run_id, job_id) = analysed_run_a(&app, files.path()).await;

    let jobs_before = job_count(&app).await;
    let (status, headers, again) = upload(&app, "GYRO-A", &q_a(), body_a(files.path()), None).await;
    assert_eq!(status, StatusCode::OK, "{again}");
    assert!(headers.get("location").is_none());
    assert_eq!(again["run"]["id"], run_id);
    assert_eq!(again["job"]["id"], job_id);
    assert_eq!(job_count(&app).await, jobs_before);
    app.stop().await;
}

async fn idempotency_key_replays_the_run_and_refuses_another_body(app: TestApp) {
    // A retried upload with the key is the same run; the key reused for
    // another body is refused and stores nothing.
    let files = tempfile::tempdir().unwrap();
    let [(q_i1, body_i1), (q_i2, body_i2)] = runs_i(files.path());
    let jobs_before = job_count(&app).await;
    let (status, _, first) = upload(&app, "GYRO-I", &q_i1, body_i1.clone(), Some("lab-42-a")).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{first}");
    let (status, _, retried) =
        upload(&app, "GYRO-I", &q_i1, body_i1.clone(), Some("lab-42-a")).await;
    assert_eq!(status, StatusCode::OK, "same key: {retried}");
    assert_eq!(retried["run"]["id"], first["run"]["id"]);
    assert_eq!(retried["job"]["id"], first["job"]["id"]);
    let (status, headers, reused) =
        upload(&app, "GYRO-I", &q_i2, body_i2.clone(), Some("lab-42-a")).await;
    assert!(
        status.is_client_error(),
        "key reused for another body: {status} {reused}"
    );
    assert_eq!(headers["content-type"], "application/problem+json");
    assert!(
        reused["detail"]
            .as_str()
            .unwrap()
            .contains("Idempotency-Key"),
        "{reused}"
    );
    assert_eq!(job_count(&app).await, jobs_before + 1);
    let (status, _, second) = upload(&app, "GYRO-I", &q_i2, body_i2, Some("lab-42-b")).await;
    assert_eq!(status, StatusCode::ACCEPTED, "new key: {second}");
    assert_ne!(second["run"]["id"], first["run"]["id"]);
    assert_eq!(job_count(&app).await, jobs_before + 2);
    wait_ok(&app, first["job"]["id"].as_i64().unwrap()).await;
    wait_ok(&app, second["job"]["id"].as_i64().unwrap()).await;
    let h = history(&app, "GYRO-I", "x", "N").await;
    let runs_in_order: Vec<&Value> = h["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| &p["run_id"])
        .collect();
    assert_eq!(
        runs_in_order,
        [
            &first["run"]["id"],
            &first["run"]["id"],
            &second["run"]["id"],
            &second["run"]["id"]
        ]
    );
    app.stop().await;
}

// ---- Histories and the stored analysis -------------------------------------

async fn history_equals_the_cli_frame_coefficients(app: TestApp) {
    let files = tempfile::tempdir().unwrap();
    let (run_id, _) = analysed_run_a(&app, files.path()).await;
    let cli = cli_analysis(&files.path().join("a.csv"), "20");
    let t0 = 1_767_225_600.0; // 2026-01-01T00:00:00Z
    for (ai, axis) in AXES.iter().enumerate() {
        let cli_axis = &cli["axes"][ai];
        assert_eq!(cli_axis["name"], *axis);
        let frames = cli_axis["frames"].as_array().unwrap();
        assert_eq!(frames.len(), 12);
        for coef in COEFS {
            let h = history(&app, "GYRO-A", axis, coef).await;
            assert_eq!(h["axis"], *axis);
            assert_eq!(h["coefficient"], coef);
            let points = h["points"].as_array().unwrap();
            // The history holds the frames that resolve the coefficient:
            // an unresolved one is null in the analysis, not a 0 point.
            let resolved: Vec<&Value> = frames
                .iter()
                .filter(|f| !f["coefficients"][coef].is_null())
                .collect();
            assert_eq!(points.len(), resolved.len(), "{axis} {coef}");
            if coef == "N" {
                assert!(
                    points.len() >= 10,
                    "{axis} N: {} of 12 frames",
                    points.len()
                );
            }
            let mut last_t = f64::NEG_INFINITY;
            for (p, f) in points.iter().zip(resolved) {
                let t = time::OffsetDateTime::parse(
                    p["t"].as_str().unwrap(),
                    &time::format_description::well_known::Rfc3339,
                )
                .unwrap()
                .unix_timestamp_nanos() as f64
                    / 1e9;
                assert!(t > last_t, "points ordered by time");
                last_t = t;
                assert!((t - t0 - f["centre_s"].as_f64().unwrap()).abs() < 1e-5);
                assert_eq!(p["run_id"], run_id);
                assert_eq!(p["frame"], f["index"]);
                let (got, want) = (
                    p["value"].as_f64().unwrap(),
                    f["coefficients"][coef].as_f64().unwrap(),
                );
                assert!(
                    close(got, want, 1e-9),
                    "{axis} {coef} frame {}: {got} vs {want}",
                    f["index"]
                );
            }
        }
    }
    app.stop().await;
}

async fn stored_analysis_is_the_cli_json(app: TestApp) {
    let files = tempfile::tempdir().unwrap();
    let (run_id, _) = analysed_run_a(&app, files.path()).await;
    let cli = cli_analysis(&files.path().join("a.csv"), "20");
    let resp = app
        .client
        .get(app.url(&format!("/v1/runs/{run_id}/analysis")))
        .send()
        .await
        .unwrap();
    assert_eq!(resp.headers()["content-type"], "application/json");
    let (status, _, analysis) = answer(resp, "GET", "/v1/runs/{id}/analysis").await;
    assert_eq!(status, StatusCode::OK);
    assert_json_close(&analysis, &cli, 1e-9, "analysis");
    app.stop().await;
}

// ---- Forecasts --------------------------------------------------------------

/// GET of a forecast, the answer as JSON.
async fn forecast_answer(app: &TestApp, query: &str) -> Value {
    get_ok(
        app,
        "/v1/gyros/{serial}/forecast",
        &format!("/v1/gyros/GYRO-A/forecast?{query}"),
    )
    .await
}

/// A connection to the test server's database, for reading and altering
/// rows behind the server's back.
async fn raw_db(app: &TestApp) -> sqlx::AnyPool {
    sqlx::any::install_default_drivers();
    sqlx::AnyPool::connect(&app.db)
        .await
        .expect("database opens")
}

async fn a_default_forecast_is_read_precomputed_and_equals_one_computed(app: TestApp) {
    let files = tempfile::tempdir().unwrap();
    analysed_run_a(&app, files.path()).await;
    let db = raw_db(&app).await;
    let stored: i64 = sqlx::query_scalar(
        "SELECT COUNT(*) FROM forecast_reports WHERE serial = 'GYRO-A' AND axis = 'x' AND coefficient = 'N'",
    )
    .fetch_one(&db)
    .await
    .unwrap();
    assert_eq!(stored, 3, "auto, classic and improved are precomputed");
    for model in ["auto", "classic", "improved"] {
        // `last` beyond the history's length keeps every point but is not
        // a default request, so the server computes this one.
        let precomputed = forecast_answer(&app, &format!("axis=x&coef=N&model={model}")).await;
        let computed =
            forecast_answer(&app, &format!("axis=x&coef=N&model={model}&last=100000")).await;
        assert_eq!(precomputed["n"], 12, "{precomputed}");
        assert_eq!(precomputed, computed, "{model}");
    }
}

async fn a_precomputed_forecast_is_never_served_for_another_history(app: TestApp) {
    let files = tempfile::tempdir().unwrap();
    analysed_run_a(&app, files.path()).await;
    let db = raw_db(&app).await;
    let report = |axis: &'static str| {
        let db = db.clone();
        async move {
            let text: String = sqlx::query_scalar(
                "SELECT report FROM forecast_reports WHERE serial = 'GYRO-A' AND axis = $1 \
                 AND coefficient = 'N' AND model = 'improved'",
            )
            .bind(axis)
            .fetch_one(&db)
            .await
            .unwrap();
            serde_json::from_str::<Value>(&text).unwrap()
        }
    };
    // x's report is replaced by a marked one with the same inputs: the
    // server serves what is stored for its history.
    let mut marked = report("x").await;
    marked["marker"] = Value::from("stored");
    sqlx::query(
        "UPDATE forecast_reports SET report = $1 WHERE serial = 'GYRO-A' AND axis = 'x' \
         AND coefficient = 'N' AND model = 'improved'",
    )
    .bind(marked.to_string())
    .execute(&db)
    .await
    .unwrap();
    // y's frames change without a refresh (as between a write and the
    // refresh after it): its stored report is of another history.
    let stale = report("y").await;
    sqlx::query("UPDATE frames SET n = n * 2 WHERE axis = 'y'")
        .execute(&db)
        .await
        .unwrap();

    let n = forecast_answer(&app, "axis=x&coef=N&model=improved").await;
    assert_eq!(n["marker"], "stored");
    let y = forecast_answer(&app, "axis=y&coef=N&model=improved").await;
    let computed = forecast_answer(&app, "axis=y&coef=N&model=improved&last=100000").await;
    assert!(y.get("marker").is_none());
    assert_eq!(y, computed);
    assert_eq!(y["n"], stale["n"]);
    assert_ne!(f64s(&y["fitted"]), f64s(&stale["fitted"]));
}

async fn classic_forecast_with_a_holdout_equals_a_plain_gm11(app: TestApp) {
    let files = tempfile::tempdir().unwrap();
    analysed_run_a(&app, files.path()).await;
    let holdout = 3;
    let mut positive_series = 0;
    for axis in AXES {
        for coef in COEFS {
            let series = history_values(&history(&app, "GYRO-A", axis, coef).await);
            if series.iter().any(|v| *v <= 0.0) {
                continue; // the service shifts such series to positive values first
            }
            if series.len() < holdout + 4 {
                continue; // too few frames resolve the term for a GM(1,1)
            }
            positive_series += 1;
            let fc = get_ok(
                &app,
                "/v1/gyros/{serial}/forecast",
                &format!("/v1/gyros/GYRO-A/forecast?axis={axis}&coef={coef}&model=classic&holdout={holdout}&horizon=5"),
            )
            .await;
            let n = series.len() - holdout;
            // a and b are of the whole history (it makes the forecast); the
            // holdout is predicted by a fit to the training part.
            let (a, b, _) = gm11(&series, 1);
            let (_, _, predicted) = gm11(&series[..n], holdout);
            assert_eq!(fc["n_train"], n);
            assert_eq!(fc["n"], series.len());
            assert_eq!(fc["positivity_shift"], 0.0);
            assert!(
                close(fc["a"].as_f64().unwrap(), a, 1e-9),
                "{axis} {coef}: a {} vs {a}",
                fc["a"]
            );
            assert!(
                close(fc["b"].as_f64().unwrap(), b, 1e-9),
                "{axis} {coef}: b {} vs {b}",
                fc["b"]
            );
            let v = &fc["validation"];
            let got_pred = f64s(&v["predicted"]);
            for (g, w) in got_pred.iter().zip(&predicted) {
                assert!(close(*g, *w, 1e-9), "{axis} {coef}: predicted {g} vs {w}");
            }
            let actual = &series[n..];
            assert_eq!(f64s(&v["actual"]), actual);
            let errors: Vec<f64> = actual.iter().zip(&predicted).map(|(x, p)| x - p).collect();
            let c = pop_std(&errors) / pop_std(actual);
            let got_c = v["c_ratio"].as_f64().unwrap();
            assert!(close(got_c, c, 1e-9), "{axis} {coef}: C {got_c} vs {c}");
            assert_eq!(v["grade"], grade(got_c));
            assert_eq!(fc["forecast"].as_array().unwrap().len(), 5);
            assert_eq!(fc["forecast_t"].as_array().unwrap().len(), 5);
            // The frames' standard errors reach the forecast: intervals for
            // the true coefficient and C against the signal.
            let points = fc["series"].as_array().unwrap();
            assert!(
                points
                    .iter()
                    .all(|p| p["std_error"].as_f64().is_some_and(|s| s > 0.0))
            );
            assert!(fc["interval_basis"]["point_se_rms"].as_f64().unwrap() > 0.0);
            assert!(v["signal"]["grade_label"].is_string(), "{}", v["signal"]);
            for (k, f) in f64s(&fc["forecast"]).iter().enumerate() {
                let (lo, hi) = (
                    &fc["intervals"]["95"]["lo"][k],
                    &fc["intervals"]["95"]["hi"][k],
                );
                assert!(lo.as_f64().unwrap() < *f && *f < hi.as_f64().unwrap());
            }
            assert_eq!(fc["series"].as_array().unwrap().len(), series.len());
        }
    }
    assert!(positive_series >= 3, "at least N on every axis is positive");
    app.stop().await;
}

async fn overlapping_frames_are_graded_a_frame_apart(app: TestApp) {
    // 20 s frames every 5 s share samples with three neighbours: the
    // forecast resamples blocks of 4 and grades every 4th held-out point.
    let files = tempfile::tempdir().unwrap();
    analysed_run_a(&app, files.path()).await;
    let resp = app
        .client
        .post(app.url("/v1/gyros/GYRO-A/reanalyze?step_s=5"))
        .send()
        .await
        .unwrap();
    let (status, _, re) = answer(resp, "POST", "/v1/gyros/{serial}/reanalyze").await;
    assert_eq!(status, StatusCode::ACCEPTED, "{re}");
    wait_ok(&app, re["jobs"][0]["id"].as_i64().unwrap()).await;
    let series = history_values(&history(&app, "GYRO-A", "x", "N").await);
    assert!(series.len() >= 40, "{} frames", series.len());
    let holdout = 16;
    let fc = get_ok(
        &app,
        "/v1/gyros/{serial}/forecast",
        &format!("/v1/gyros/GYRO-A/forecast?axis=x&coef=N&model=classic&holdout={holdout}"),
    )
    .await;
    assert_eq!(fc["interval_basis"]["block"], 4, "{}", fc["interval_basis"]);
    let v = &fc["validation"];
    assert_eq!(v["graded_points"], 4);
    assert_eq!(v["actual"].as_array().unwrap().len(), holdout);
    let every_4th = |v: &Value| f64s(v).into_iter().step_by(4).collect::<Vec<f64>>();
    let (actual, predicted) = (every_4th(&v["actual"]), every_4th(&v["predicted"]));
    let errors: Vec<f64> = actual.iter().zip(&predicted).map(|(x, p)| x - p).collect();
    let c = pop_std(&errors) / pop_std(&actual);
    let got = v["c_ratio"].as_f64().unwrap();
    assert!(close(got, c, 1e-9), "C {got} vs {c} from every 4th point");
    app.stop().await;
}

async fn improved_forecast_grade_follows_its_c_ratio(app: TestApp) {
    // The validation grade follows its C (Table 2).
    let files = tempfile::tempdir().unwrap();
    analysed_run_a(&app, files.path()).await;
    let holdout = 3;
    for axis in AXES {
        let fc = get_ok(
            &app,
            "/v1/gyros/{serial}/forecast",
            &format!(
                "/v1/gyros/GYRO-A/forecast?axis={axis}&coef=N&model=improved&holdout={holdout}"
            ),
        )
        .await;
        assert_eq!(fc["model"], "improved");
        let v = &fc["validation"];
        let c = v["c_ratio"].as_f64().expect("finite C");
        assert_eq!(v["grade"], grade(c), "{axis}: {v}");
        assert_eq!(v["predicted"].as_array().unwrap().len(), holdout);
    }
    app.stop().await;
}

// ---- Fleet and gyro views ---------------------------------------------------

async fn fleet_and_gyro_list_show_the_uploaded_gyro(app: TestApp) {
    let files = tempfile::tempdir().unwrap();
    analysed_run_a(&app, files.path()).await;
    let fleet = get_ok(&app, "/v1/fleet", "/v1/fleet").await;
    let rows = fleet["rows"].as_array().unwrap();
    for axis in AXES {
        assert!(
            rows.iter()
                .any(|r| r["serial"] == "GYRO-A" && r["axis"] == axis),
            "{fleet}"
        );
    }
    let gyros = get_ok(&app, "/v1/gyros", "/v1/gyros").await;
    assert_eq!(gyros["gyros"].as_array().unwrap().len(), 1);
    assert_eq!(gyros["gyros"][0]["serial"], "GYRO-A");
    assert_eq!(gyros["gyros"][0]["runs"], 1);
    assert_eq!(
        gyros["gyros"][0]["last_run_started_at"],
        "2026-01-01T00:00:00Z"
    );
    app.stop().await;
}

async fn gyro_view_shows_the_latest_frame_and_an_unknown_serial_is_404(app: TestApp) {
    let files = tempfile::tempdir().unwrap();
    analysed_run_a(&app, files.path()).await;
    let cli = cli_analysis(&files.path().join("a.csv"), "20");
    let gyro = get_ok(&app, "/v1/gyros/{serial}", "/v1/gyros/GYRO-A").await;
    assert_eq!(gyro["serial"], "GYRO-A");
    assert_eq!(gyro["runs"], 1);
    let axes = gyro["axes"].as_array().unwrap();
    assert_eq!(axes.len(), 3);
    for (ai, ax) in axes.iter().enumerate() {
        assert_eq!(ax["axis"], AXES[ai]);
        assert_eq!(ax["run_frame"], 11);
        let last = &cli["axes"][ai]["frames"][11]["coefficients"];
        for coef in COEFS {
            match last[coef].as_f64() {
                Some(want) => assert!(close(
                    ax["coefficients"][coef].as_f64().unwrap(),
                    want,
                    1e-9
                )),
                None => assert!(ax["coefficients"][coef].is_null(), "{ax}"),
            }
        }
    }
    let (status, missing) = get_checked(&app, "/v1/gyros/{serial}", "/v1/gyros/NOPE").await;
    assert_eq!(status, StatusCode::NOT_FOUND, "{missing}");
    app.stop().await;
}

// ---- Batches, reanalysis, deletion ------------------------------------------

async fn a_multipart_upload_of_two_recordings_is_one_batch(app: TestApp) {
    let files = tempfile::tempdir().unwrap();
    let (status, headers, batch) = post_batch_b(&app, files.path()).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{batch}");
    let batch_id = batch["batch"]["id"].as_i64().unwrap();
    assert_eq!(
        headers["location"].to_str().unwrap(),
        format!("/v1/batches/{batch_id}")
    );
    assert_eq!(batch["runs"].as_array().unwrap().len(), 2);
    assert_eq!(batch["jobs"].as_array().unwrap().len(), 2);
    let final_batch = wait_batch(&app, batch_id).await;
    assert_eq!(final_batch["progress"], 1.0);
    assert_eq!(final_batch["counts"]["succeeded"], 2);
    for axis in AXES {
        assert_eq!(
            history(&app, "GYRO-B", axis, "N").await["points"]
                .as_array()
                .unwrap()
                .len(),
            12
        );
    }
    app.stop().await;
}

async fn reanalysis_makes_one_job_per_run_and_replaces_the_history(app: TestApp) {
    // 10 s frames instead of 20 s.
    let files = tempfile::tempdir().unwrap();
    let (_, b_runs) = analysed_batch_b(&app, files.path()).await;
    let jobs_before = job_count(&app).await;
    let (status, headers, re) = post_reanalyze_b(&app).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{re}");
    let re_batch = re["batch"]["id"].as_i64().unwrap();
    assert_eq!(
        headers["location"].to_str().unwrap(),
        format!("/v1/batches/{re_batch}")
    );
    let re_jobs = re["jobs"].as_array().unwrap();
    assert_eq!(re_jobs.len(), 2);
    let mut re_runs: Vec<i64> = re_jobs
        .iter()
        .map(|j| j["run_id"].as_i64().unwrap())
        .collect();
    re_runs.sort();
    assert_eq!(re_runs, b_runs);
    for j in re_jobs {
        assert_eq!(j["params"]["frame_s"], 10.0);
        wait_ok(&app, j["id"].as_i64().unwrap()).await;
    }
    assert_eq!(job_count(&app).await, jobs_before + 2);
    // Each run now reports the frame length its stored analysis used.
    for r in &b_runs {
        let (status, run) = get_checked(&app, "/v1/runs/{id}", &format!("/v1/runs/{r}")).await;
        assert_eq!(status, StatusCode::OK, "{run}");
        assert_eq!(run["frame_s"], 10.0, "{run}");
        let analysis = common::api::get_json(&app, &format!("/v1/runs/{r}/analysis")).await;
        assert_eq!(analysis["frame_s"], 10.0);
    }
    for (ai, axis) in AXES.iter().enumerate() {
        let h = history(&app, "GYRO-B", axis, "N").await;
        let points = h["points"].as_array().unwrap();
        // 2 runs x 12 frames of 10 s, not duplicated: exactly the frames
        // of the new analyses that resolve N.
        for r in &b_runs {
            let analysis = common::api::get_json(&app, &format!("/v1/runs/{r}/analysis")).await;
            let stored = analysis["axes"][ai]["frames"].as_array().unwrap();
            assert_eq!(stored.len(), 12);
            let want: Vec<i64> = stored
                .iter()
                .filter(|f| !f["coefficients"]["N"].is_null())
                .map(|f| f["index"].as_i64().unwrap())
                .collect();
            assert!(want.len() >= 10, "{axis}: N resolved in {want:?}");
            let mut frames: Vec<i64> = points
                .iter()
                .filter(|p| p["run_id"] == *r)
                .map(|p| p["frame"].as_i64().unwrap())
                .collect();
            frames.sort();
            assert_eq!(frames, want, "{axis}");
        }
    }
    app.stop().await;
}

async fn deleting_a_run_removes_its_frames_and_refreshes_the_forecasts(app: TestApp) {
    // On GYRO-B's batch reanalysed with 10 s frames: 12 frames per run.
    let files = tempfile::tempdir().unwrap();
    let (_, b_runs) = analysed_batch_b(&app, files.path()).await;
    reanalysed_b(&app).await;
    // Read once before the delete: the node keeps a copy of what the fleet
    // ranks, which the delete must not leave stale.
    let before = fleet_row(&app, "/v1/fleet?axis=x&coef=N&model=classic", "GYRO-B").await;

    let (status, deleted) = delete_run(&app, b_runs[0]).await;
    assert_eq!(status, StatusCode::OK, "{deleted}");
    assert_eq!(deleted["deleted"]["run_id"], b_runs[0]);
    assert_eq!(deleted["deleted"]["serial"], "GYRO-B");
    let (status, _) = get_checked(&app, "/v1/runs/{id}", &format!("/v1/runs/{}", b_runs[0])).await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    let h = history(&app, "GYRO-B", "x", "N").await;
    let points = h["points"].as_array().unwrap();
    // The remaining run's 12 frames, less any that do not resolve N.
    assert!((10..=12).contains(&points.len()), "{h}");
    assert!(points.iter().all(|p| p["run_id"] == b_runs[1]));
    let series = history_values(&h);
    let (a, _, _) = gm11(&series, 0);
    let row = fleet_row(&app, "/v1/fleet?axis=x&coef=N&model=classic", "GYRO-B").await;
    assert_ne!(row["trend_a"], before["trend_a"], "a stale fleet copy");
    assert_eq!(row["latest"].as_f64().unwrap(), *series.last().unwrap());
    assert!(
        close(row["trend_a"].as_f64().unwrap(), a, 1e-9),
        "forecast refreshed: {} vs {a}",
        row["trend_a"]
    );
    // With a threshold every refreshed row has its crossing probability:
    // certain below the history, impossible far above it.
    let latest = *series.last().unwrap();
    for (threshold, p) in [(0.5 * latest, 1.0), (100.0 * latest, 0.0)] {
        let q = format!("/v1/fleet?axis=x&coef=N&model=classic&threshold={threshold}");
        let row = fleet_row(&app, &q, "GYRO-B").await;
        let got = row["p_exceed"].as_f64().unwrap();
        assert!(
            (got - p).abs() < 1e-6,
            "threshold {threshold}: p_exceed {got}"
        );
    }
    // Without a model the fleet ranks the cached auto forecast: the one a
    // forecast with model=auto makes.
    let row = fleet_row(&app, "/v1/fleet?axis=x&coef=N&horizon=30", "GYRO-B").await;
    let auto = get_ok(
        &app,
        "/v1/gyros/{serial}/forecast",
        "/v1/gyros/GYRO-B/forecast?axis=x&coef=N&model=auto&horizon=30",
    )
    .await;
    let want = f64s(&auto["forecast"])[29];
    let got = row["forecast_at_horizon"].as_f64().unwrap();
    assert!(
        close(got, want, 1e-9),
        "fleet {got} vs auto {want} ({})",
        auto["chosen_model"]
    );
    assert_eq!(row["chosen_model"], auto["chosen_model"], "{row}");
    let gyro_b = get_ok(&app, "/v1/gyros/{serial}", "/v1/gyros/GYRO-B").await;
    assert_eq!(gyro_b["runs"], 1);
    let b_jobs = get_ok(&app, "/v1/jobs", "/v1/jobs?serial=GYRO-B").await;
    assert!(
        b_jobs["jobs"]
            .as_array()
            .unwrap()
            .iter()
            .all(|j| j["run_id"] == b_runs[1])
    );
    app.stop().await;
}

/// The row of `serial` in the fleet answer to `query`.
async fn fleet_row(app: &TestApp, query: &str, serial: &str) -> Value {
    let fleet = get_ok(app, "/v1/fleet", query).await;
    fleet["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["serial"] == serial)
        .unwrap_or_else(|| panic!("{serial} in fleet"))
        .clone()
}

// ---- Operations and restarts ------------------------------------------------

async fn health_readiness_and_metrics_answer_after_a_job(app: TestApp) {
    let files = tempfile::tempdir().unwrap();
    analysed_run_a(&app, files.path()).await;
    assert_eq!(get_ok(&app, "/healthz", "/healthz").await["status"], "ok");
    assert_eq!(get_ok(&app, "/readyz", "/readyz").await["status"], "ready");
    let resp = app.client.get(app.url("/metrics")).send().await.unwrap();
    assert_eq!(resp.status(), StatusCode::OK);
    let metrics = resp.text().await.unwrap();
    for name in [
        "gyrocast_queue_depth",
        "gyrocast_upload_bytes_total",
        "gyrocast_job_duration_seconds",
    ] {
        assert!(metrics.contains(name), "metrics lack {name}:\n{metrics}");
    }
    app.stop().await;
}

async fn a_graceful_restart_on_the_same_database_changes_no_answer(app: TestApp) {
    // Every kind of state: an analysed run, runs with Idempotency-Keys, a
    // batch, its reanalysis and a deleted run.
    let files = tempfile::tempdir().unwrap();
    let (run_id, _) = analysed_run_a(&app, files.path()).await;
    analysed_runs_i(&app, files.path()).await;
    let (batch_id, b_runs) = analysed_batch_b(&app, files.path()).await;
    let re_batch = reanalysed_b(&app).await;
    let (status, deleted) = delete_run(&app, b_runs[0]).await;
    assert_eq!(status, StatusCode::OK, "{deleted}");

    let snapshot_paths: Vec<(&str, String)> = {
        let mut v = vec![
            ("/v1/gyros", "/v1/gyros".to_string()),
            ("/v1/jobs", "/v1/jobs?limit=1000".to_string()),
            ("/v1/fleet", "/v1/fleet".to_string()),
            ("/v1/fleet", "/v1/fleet?coef=B&model=improved".to_string()),
            ("/v1/runs/{id}", format!("/v1/runs/{run_id}")),
            (
                "/v1/runs/{id}/analysis",
                format!("/v1/runs/{run_id}/analysis"),
            ),
            ("/v1/batches/{id}", format!("/v1/batches/{batch_id}")),
            ("/v1/batches/{id}", format!("/v1/batches/{re_batch}")),
        ];
        for serial in ["GYRO-A", "GYRO-B", "GYRO-I"] {
            v.push(("/v1/gyros/{serial}", format!("/v1/gyros/{serial}")));
            for axis in AXES {
                for coef in COEFS {
                    v.push((
                        "/v1/gyros/{serial}/coefficients",
                        format!("/v1/gyros/{serial}/coefficients?axis={axis}&coef={coef}"),
                    ));
                }
            }
        }
        v.push((
            "/v1/gyros/{serial}/forecast",
            "/v1/gyros/GYRO-A/forecast?holdout=3".to_string(),
        ));
        v
    };
    let mut before = Vec::new();
    for (route, path) in &snapshot_paths {
        before.push(get_ok(&app, route, path).await);
    }
    let app = app.restart().await;
    for ((route, path), was) in snapshot_paths.iter().zip(&before) {
        let now = get_ok(&app, route, path).await;
        assert_eq!(&now, was, "GET {path} changed across the restart");
    }
    assert_eq!(get_ok(&app, "/readyz", "/readyz").await["status"], "ready");
    app.stop().await;
}

/// One worker: while it reanalyses the first run with heavily overlapping
/// frames (seconds of work), the next upload waits.
async fn a_queued_job_can_be_canceled(app: TestApp) {
    let files = tempfile::tempdir().unwrap();
    let (status, _, first) = upload(
        &app,
        "GYRO-C",
        UPLOAD_Q,
        common::sim::drifting_increments(files.path(), "c1.csv", 60, 11),
        None,
    )
    .await;
    assert_eq!(status, StatusCode::ACCEPTED, "{first}");
    wait_ok(&app, first["job"]["id"].as_i64().unwrap()).await;
    let resp = app
        .client
        .post(app.url("/v1/gyros/GYRO-C/reanalyze?step_s=0.02"))
        .send()
        .await
        .unwrap();
    let (status, _, re) = answer(resp, "POST", "/v1/gyros/{serial}/reanalyze").await;
    assert_eq!(status, StatusCode::ACCEPTED, "{re}");
    let long_id = re["jobs"][0]["id"].as_i64().unwrap();
    let (status, _, second) = upload(
        &app,
        "GYRO-C",
        UPLOAD_Q,
        common::sim::drifting_increments(files.path(), "c2.csv", 40, 12),
        None,
    )
    .await;
    assert_eq!(status, StatusCode::ACCEPTED, "{second}");
    let queued_id = second["job"]["id"].as_i64().unwrap();

    let resp = app
        .client
        .post(app.url(&format!("/v1/jobs/{queued_id}/cancel")))
        .send()
        .await
        .unwrap();
    let (status, _, canceled) = answer(resp, "POST", "/v1/jobs/{id}/cancel").await;
    assert_eq!(status, StatusCode::OK, "{canceled}");
    assert_eq!(canceled["status"], "canceled");
    assert_eq!(canceled["attempts"], 0, "it was still queued: {canceled}");
    assert!(canceled["started_at"].is_null());
    assert!(canceled["finished_at"].is_string());

    let long = wait_ok(&app, long_id).await;
    assert_eq!(long["params"]["step_s"], 0.02);
    let job = get_ok(&app, "/v1/jobs/{id}", &format!("/v1/jobs/{queued_id}")).await;
    assert_eq!(
        job["status"], "canceled",
        "a canceled job is never run: {job}"
    );
    let run = get_ok(
        &app,
        "/v1/runs/{id}",
        &format!("/v1/runs/{}", second["run"]["id"]),
    )
    .await;
    assert_eq!(run["analysed"], false);
    let canceled_list = get_ok(&app, "/v1/jobs", "/v1/jobs?status=canceled").await;
    assert_eq!(canceled_list["jobs"].as_array().unwrap().len(), 1);

    // Canceling a finished job is a conflict and changes nothing; an
    // unknown job is 404.
    let first_id = first["job"]["id"].as_i64().unwrap();
    let resp = app
        .client
        .post(app.url(&format!("/v1/jobs/{first_id}/cancel")))
        .send()
        .await
        .unwrap();
    let (status, headers, refused) = answer(resp, "POST", "/v1/jobs/{id}/cancel").await;
    assert_eq!(status, StatusCode::CONFLICT, "{refused}");
    assert_eq!(headers["content-type"], "application/problem+json");
    let still = get_ok(&app, "/v1/jobs/{id}", &format!("/v1/jobs/{first_id}")).await;
    assert_eq!(still["status"], "succeeded");
    let resp = app
        .client
        .post(app.url("/v1/jobs/99999/cancel"))
        .send()
        .await
        .unwrap();
    let (status, _, _) = answer(resp, "POST", "/v1/jobs/{id}/cancel").await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    app.stop().await;
}

async fn concurrent_uploads_are_all_accepted(app: TestApp) {
    // Many rigs uploading at once while the workers write results: every
    // upload is stored (none answered 500 "database is locked").
    let app = std::sync::Arc::new(app);
    let files = tempfile::tempdir().unwrap();
    let bodies: Vec<Vec<u8>> = (0..16)
        .map(|i| common::sim::drifting_increments(files.path(), &format!("s{i}.csv"), 40, 100 + i))
        .collect();
    let mut tasks = Vec::new();
    for (i, body) in bodies.into_iter().enumerate() {
        let app = app.clone();
        tasks.push(tokio::spawn(async move {
            upload(&app, &format!("RIG-{}", i % 4), UPLOAD_Q, body, None).await
        }));
    }
    let mut job_ids = Vec::new();
    for t in tasks {
        let (status, _, body) = t.await.unwrap();
        assert_eq!(status, StatusCode::ACCEPTED, "{body}");
        job_ids.push(body["job"]["id"].as_i64().unwrap());
    }
    for id in job_ids {
        wait_ok(&app, id).await;
    }
    let gyros = get_ok(&app, "/v1/gyros", "/v1/gyros").await;
    let runs: Vec<i64> = gyros["gyros"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["runs"].as_i64().unwrap())
        .collect();
    assert_eq!(runs, [4, 4, 4, 4]);
    for i in 0..4 {
        let h = history(&app, &format!("RIG-{i}"), "x", "N").await;
        assert_eq!(
            h["points"].as_array().unwrap().len(),
            8,
            "4 runs of 2 frames"
        );
    }
    std::sync::Arc::into_inner(app)
        .expect("sole owner")
        .stop()
        .await;
}

/// A hash of `i` in [-0.5, 0.5): noise without a period, the same in
/// every run.
fn hashed_noise(i: u64) -> f64 {
    let h = (i ^ 0x9e37_79b9_7f4a_7c15).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    (h >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}
