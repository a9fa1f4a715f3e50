//! Crash recovery of the real binary: SIGKILL while jobs are queued and
//! running, restart on the same database, and every job still succeeds
//! exactly once with no frame lost or duplicated.

mod common;

use std::path::Path;
use std::time::{Duration, Instant};

use common::ServerProcess;
use serde_json::Value;

const SERIALS: [&str; 2] = ["GYRO-K1", "GYRO-K2"];
const RUNS_PER_SERIAL: usize = 3;
const DURATION_S: usize = 1800;
const FRAME_S: usize = 2;
const FRAMES_PER_RUN: usize = DURATION_S / FRAME_S;

async fn get_json(client: &reqwest::Client, base: &str, route: &str, path: &str) -> Value {
    let resp = client
        .get(format!("{base}{path}"))
        .send()
        .await
        .unwrap_or_else(|e| panic!("GET {path}: {e}"));
    let status = resp.status();
    let body: Value = resp.json().await.expect("JSON");
    common::openapi::check_response("GET", route, status.as_u16(), &body);
    assert_eq!(status, 200, "GET {path}: {body}");
    body
}

async fn jobs(client: &reqwest::Client, base: &str) -> Vec<Value> {
    get_json(client, base, "/v1/jobs", "/v1/jobs?limit=1000").await["jobs"]
        .as_array()
        .unwrap()
        .clone()
}

/// A 3-axis recording of angle increments, f64le, 500 Hz.
fn recording(dir: &Path, i: usize) -> Vec<u8> {
    let dur = DURATION_S.to_string();
    let seed = (100 + i).to_string();
    common::sim::simulated(
        dir,
        &format!("r{i}.f64le"),
        &[
            "--rate",
            "500",
            "--duration-s",
            &dur,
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
            "--k",
            "0.02",
            "--seed",
            &seed,
        ],
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigkill_mid_queue_loses_and_duplicates_nothing() {
    let started = Instant::now();
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("crash.db");
    let recordings: Vec<Vec<u8>> = (0..SERIALS.len() * RUNS_PER_SERIAL)
        .map(|i| recording(dir.path(), i))
        .collect();
    let client = reqwest::Client::new();

    let server = ServerProcess::start(&db, &["--workers", "2", "--lease-s", "2"]);
    let mut run_ids = Vec::new();
    for (i, body) in recordings.into_iter().enumerate() {
        let serial = SERIALS[i % SERIALS.len()];
        let query = format!(
            "sample_rate_hz=500&input=increment&unit=arcsec&format=f64le&axes=3&frame_s={FRAME_S}\
             &started_at=2026-03-0{}T00:00:00Z",
            1 + i / SERIALS.len()
        );
        let resp = client
            .post(format!("{}/v1/gyros/{serial}/runs?{query}", server.base))
            .header("content-type", "application/octet-stream")
            .body(body)
            .send()
            .await
            .expect("upload");
        let status = resp.status();
        let created: Value = resp.json().await.expect("JSON");
        common::openapi::check_response(
            "POST",
            "/v1/gyros/{serial}/runs",
            status.as_u16(),
            &created,
        );
        assert_eq!(status, 202, "{created}");
        run_ids.push(created["run"]["id"].as_i64().unwrap());
    }

    // Kill while work is in flight: some job running, some still queued.
    let deadline = Instant::now() + Duration::from_secs(20);
    let before = loop {
        let js = jobs(&client, &server.base).await;
        let running = js.iter().filter(|j| j["status"] == "running").count();
        let queued = js.iter().filter(|j| j["status"] == "queued").count();
        if running > 0 && queued > 0 {
            break js;
        }
        assert!(
            running + queued > 0,
            "every job finished before the kill: make the recordings longer"
        );
        assert!(Instant::now() < deadline, "no job started running");
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    assert_eq!(before.len(), run_ids.len());
    server.kill9();
    let states: Vec<&str> = before
        .iter()
        .map(|j| j["status"].as_str().unwrap())
        .collect();
    eprintln!("killed with jobs {states:?}");

    let server = ServerProcess::start(&db, &["--workers", "2", "--lease-s", "2"]);
    let deadline = Instant::now() + Duration::from_secs(60);
    let after = loop {
        let js = jobs(&client, &server.base).await;
        if js.iter().all(|j| {
            matches!(
                j["status"].as_str(),
                Some("succeeded" | "failed" | "canceled")
            )
        }) {
            break js;
        }
        assert!(Instant::now() < deadline, "jobs did not finish: {js:?}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    };

    // Exactly one job per run, each succeeded, with sane attempt counts.
    assert_eq!(after.len(), run_ids.len(), "no duplicate jobs: {after:?}");
    let mut job_runs: Vec<i64> = after
        .iter()
        .map(|j| j["run_id"].as_i64().unwrap())
        .collect();
    job_runs.sort();
    let mut expected = run_ids.clone();
    expected.sort();
    assert_eq!(job_runs, expected);
    let attempts: Vec<i64> = after
        .iter()
        .map(|j| j["attempts"].as_i64().unwrap())
        .collect();
    eprintln!("after the restart: attempts {attempts:?}");
    for j in &after {
        assert_eq!(j["status"], "succeeded", "{j}");
        let attempts = j["attempts"].as_i64().unwrap();
        assert!(
            (1..=j["max_attempts"].as_i64().unwrap()).contains(&attempts),
            "attempts {attempts}: {j}"
        );
        assert!(j["error"].is_null(), "{j}");
        assert_eq!(j["progress"], 1.0);
    }
    for id in &run_ids {
        let run = get_json(
            &client,
            &server.base,
            "/v1/runs/{id}",
            &format!("/v1/runs/{id}"),
        )
        .await;
        assert_eq!(run["analysed"], true, "{run}");
    }

    // Each serial's history holds every frame of its three runs, once.
    for serial in SERIALS {
        let gyro = get_json(
            &client,
            &server.base,
            "/v1/gyros/{serial}",
            &format!("/v1/gyros/{serial}"),
        )
        .await;
        assert_eq!(gyro["runs"], RUNS_PER_SERIAL);
        for axis in ["x", "y", "z"] {
            let h = get_json(
                &client,
                &server.base,
                "/v1/gyros/{serial}/coefficients",
                &format!("/v1/gyros/{serial}/coefficients?axis={axis}&coef=N"),
            )
            .await;
            let points = h["points"].as_array().unwrap();
            assert_eq!(
                points.len(),
                RUNS_PER_SERIAL * FRAMES_PER_RUN,
                "{serial} {axis}"
            );
            let mut keys: Vec<(i64, i64)> = points
                .iter()
                .map(|p| (p["run_id"].as_i64().unwrap(), p["frame"].as_i64().unwrap()))
                .collect();
            keys.sort();
            keys.dedup();
            assert_eq!(keys.len(), points.len(), "no duplicated frame");
        }
    }
    let metrics = client
        .get(format!("{}/metrics", server.base))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert!(metrics.contains("gyrocast_queue_depth"), "{metrics}");
    server.kill9();

    // The database file is sound.
    let pool = sqlx::sqlite::SqlitePoolOptions::new()
        .max_connections(1)
        .connect(&format!("sqlite://{}", db.display()))
        .await
        .expect("open the database");
    let check: Vec<String> = sqlx::query_scalar("PRAGMA integrity_check")
        .fetch_all(&pool)
        .await
        .unwrap();
    assert_eq!(check, ["ok"]);
    let frames: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM frames")
        .fetch_one(&pool)
        .await
        .unwrap();
    assert_eq!(
        frames as usize,
        SERIALS.len() * RUNS_PER_SERIAL * FRAMES_PER_RUN * 3
    );
    let leased: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM jobs WHERE lease_owner IS NOT NULL")
        .fetch_one(&pool)
        .await
        .unwrap();
    assert_eq!(leased, 0);
    pool.close().await;
    eprintln!("crash test took {:.1} s", started.elapsed().as_secs_f64());
}
