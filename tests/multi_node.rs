//! Scale-out on one PostgreSQL database: two API nodes (`serve --workers
//! 0`) and three `gyrocast worker` processes, while workers are killed
//! with SIGKILL at random and started again. Every acknowledged upload
//! must be analysed exactly once, and each gyro's history must equal that
//! of a single SQLite server given the same uploads. Skipped, with a
//! printed notice, when no PostgreSQL server can be started (CI never
//! skips: `GYROCAST_REQUIRE_POSTGRES=1`).

mod common;

use std::process::{Child, Command, Stdio};
use std::time::Duration;

use common::ServerProcess;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use reqwest::StatusCode;
use serde_json::Value;

const SERIALS: usize = 6;
const RUNS_PER_SERIAL: usize = 10;
const MIN_KILLS: usize = 5;
/// Generous, for a slow, busy machine: nothing here waits on a timer
/// except this bound.
const ALL_DONE_WITHIN: Duration = Duration::from_secs(600);

/// One `gyrocast worker` process.
struct Worker(Child);

impl Worker {
    fn start(db: &str) -> Worker {
        let child = Command::new(env!("CARGO_BIN_EXE_gyrocast"))
            .args(["worker", "--db", db, "--threads", "1", "--lease-s", "2"])
            .env("GYROCAST_LOG", "warn")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("worker starts");
        Worker(child)
    }

    fn kill9(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        self.kill9();
    }
}

/// The i-th upload: its serial, CSV body and start time. Each body is a
/// different recording, so no upload is a duplicate of another.
fn uploads(dir: &std::path::Path) -> Vec<(String, Vec<u8>, String)> {
    (0..SERIALS * RUNS_PER_SERIAL)
        .map(|i| {
            let serial = format!("MN-{}", i % SERIALS);
            let body =
                common::sim::rate_csv(dir, &format!("u{i}.csv"), "x,y", 120, Some(1000 + i as u32));
            let started = format!("2026-01-01T{:02}:{:02}:00Z", i / 60, i % 60);
            (serial, body, started)
        })
        .collect()
}

async fn post(
    client: &reqwest::Client,
    base: &str,
    serial: &str,
    body: Vec<u8>,
    started: &str,
) -> Value {
    let resp = client
        .post(format!(
            "{base}/v1/gyros/{serial}/runs?{}&started_at={started}",
            common::sim::RATE_Q
        ))
        .header("content-type", "text/csv")
        .body(body)
        .send()
        .await
        .expect("upload answered");
    assert_eq!(resp.status(), StatusCode::ACCEPTED, "upload of {serial}");
    resp.json().await.expect("upload JSON")
}

async fn get(client: &reqwest::Client, base: &str, path: &str) -> Value {
    let resp = client
        .get(format!("{base}{path}"))
        .send()
        .await
        .expect("GET answered");
    assert_eq!(resp.status(), StatusCode::OK, "GET {path}");
    resp.json().await.expect("JSON")
}

/// Every job of the database, through an API node.
async fn jobs(client: &reqwest::Client, base: &str) -> Vec<Value> {
    get(client, base, "/v1/jobs?limit=1000").await["jobs"]
        .as_array()
        .expect("jobs")
        .clone()
}

/// The coefficient histories of every serial and axis, N and B.
async fn histories(client: &reqwest::Client, base: &str) -> Vec<Value> {
    let mut out = Vec::new();
    for s in 0..SERIALS {
        for axis in ["x", "y"] {
            for coef in ["N", "B"] {
                out.push(
                    get(
                        client,
                        base,
                        &format!("/v1/gyros/MN-{s}/coefficients?axis={axis}&coef={coef}"),
                    )
                    .await,
                );
            }
        }
    }
    out
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn killed_workers_lose_no_job_and_analyse_none_twice() {
    let Some(pg) = common::postgres::server() else {
        return;
    };
    let db = pg.fresh_database();
    let files = tempfile::tempdir().unwrap();
    let uploads = uploads(files.path());
    let client = common::program_client();

    // The nodes. Jobs get enough attempts that repeated kills of the same
    // job cannot fail it; a lease of 2 s returns a killed worker's job soon.
    let api = [
        ServerProcess::start_on(&db, &["--workers", "0", "--max-attempts", "20"]),
        ServerProcess::start_on(&db, &["--workers", "0", "--max-attempts", "20"]),
    ];
    let mut workers: Vec<Worker> = (0..3).map(|_| Worker::start(&db)).collect();

    let mut job_ids = Vec::new();
    for (i, (serial, body, started)) in uploads.iter().enumerate() {
        let created = post(&client, &api[i % 2].base, serial, body.clone(), started).await;
        job_ids.push(created["job"]["id"].as_i64().expect("job id"));
    }

    // Kill a random worker every 0.2-0.6 s (and start a new one in its
    // place) until every job is final and at least MIN_KILLS were made.
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let mut kills = 0;
    let deadline = std::time::Instant::now() + ALL_DONE_WITHIN;
    let final_jobs = loop {
        let all = jobs(&client, &api[kills % 2].base).await;
        let done = all.iter().all(|j| {
            matches!(
                j["status"].as_str(),
                Some("succeeded" | "failed" | "canceled")
            )
        });
        if done && all.len() == job_ids.len() && kills >= MIN_KILLS {
            break all;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "jobs not final: {all:?}"
        );
        tokio::time::sleep(Duration::from_millis(rng.random_range(200..600))).await;
        let victim = rng.random_range(0..workers.len());
        workers[victim].kill9();
        workers[victim] = Worker::start(&db);
        kills += 1;
    };
    assert!(kills >= MIN_KILLS);

    // Exactly once: one job per upload, each succeeded, none failed over
    // the kills; every run analysed, with its frames written once.
    assert_eq!(final_jobs.len(), uploads.len(), "one job per upload");
    let mut ids: Vec<i64> = final_jobs
        .iter()
        .map(|j| j["id"].as_i64().unwrap())
        .collect();
    ids.sort_unstable();
    job_ids.sort_unstable();
    assert_eq!(ids, job_ids);
    let retried = final_jobs
        .iter()
        .filter(|j| j["attempts"].as_i64().unwrap_or(0) > 1)
        .count();
    for j in &final_jobs {
        assert_eq!(j["status"], "succeeded", "{j}");
        let attempts = j["attempts"].as_i64().expect("attempts");
        assert!((1..=20).contains(&attempts), "{j}");
    }
    eprintln!("{kills} kills, {retried} jobs needed more than one attempt");

    // The same uploads on one SQLite server give the same histories.
    let reference = common::spawn_app().await;
    for (serial, body, started) in &uploads {
        post(
            &reference.client,
            &reference.base,
            serial,
            body.clone(),
            started,
        )
        .await;
    }
    for j in jobs(&reference.client, &reference.base).await {
        common::wait_job(&reference, j["id"].as_i64().unwrap(), common::api::JOB_WAIT).await;
    }
    let expected = histories(&reference.client, &reference.base).await;
    for node in &api {
        assert_eq!(
            histories(&client, &node.base).await,
            expected,
            "histories on {}",
            node.base
        );
    }

    // Caches across nodes: node B answers a history, node A takes a new
    // run of that gyro; B's very next answer has it.
    let path = "/v1/gyros/MN-0/coefficients?axis=x&coef=N";
    let before = get(&client, &api[1].base, path).await;
    // So does its fleet view, which it keeps as a copy of the forecast
    // cache once read.
    let fleet = "/v1/fleet?coef=N&threshold=0.01";
    let fleet_before = get(&client, &api[1].base, fleet).await;
    let extra = common::sim::rate_csv(files.path(), "extra.csv", "x,y", 120, Some(99));
    let created = post(&client, &api[0].base, "MN-0", extra, "2026-02-01T00:00:00Z").await;
    let job = created["job"]["id"].as_i64().unwrap();
    let deadline = std::time::Instant::now() + ALL_DONE_WITHIN;
    loop {
        let j = get(&client, &api[0].base, &format!("/v1/jobs/{job}")).await;
        if j["status"] == "succeeded" {
            break;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "extra job not done: {j}"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let after = get(&client, &api[1].base, path).await;
    assert_ne!(after, before, "node B served a stale cached history");
    let fleet_after = get(&client, &api[1].base, fleet).await;
    let mn0 = |answer: &Value| -> Vec<Value> {
        let rows = answer["rows"].as_array().expect("fleet rows");
        rows.iter()
            .filter(|r| r["serial"] == "MN-0")
            .cloned()
            .collect()
    };
    assert_eq!(mn0(&fleet_after).len(), 2, "axes x and y: {fleet_after}");
    assert_ne!(
        mn0(&fleet_after),
        mn0(&fleet_before),
        "node B ranked a stale copy of MN-0's forecasts"
    );
    assert_eq!(
        fleet_after,
        get(&client, &api[0].base, fleet).await,
        "both nodes rank the same fleet"
    );
    reference.stop().await;
}
