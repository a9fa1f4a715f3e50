//! Twenty kill -9 of the real binary at random moments of mixed load
//! (uploads of several sizes, GETs, running jobs). After every kill the
//! database passes `PRAGMA integrity_check`; at the end every upload that
//! was acknowledged is present and its job succeeded. The queue is
//! bounded, so some uploads are refused with 503 and retried.

mod common;

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use common::ServerProcess;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::Value;

const KILLS: usize = 20;

/// The server's `--max-queue`. Backpressure bounds the backlog the kills
/// leave behind, so the final drain takes about the same time on any
/// machine instead of growing with how fast the uploads happened to be.
const MAX_QUEUE: &str = "40";

/// The final drain fails only when no job finishes for this long.
const STALL: Duration = Duration::from_secs(120);

const SERVE_ARGS: [&str; 6] = ["--workers", "2", "--lease-s", "2", "--max-queue", MAX_QUEUE];

/// A distinct f64le rate recording: `seconds` at 200 Hz on `axes` axes.
fn recording(seed: u64, seconds: usize, axes: usize) -> Vec<u8> {
    common::sim::white_f64le(seed, seconds * 200 * axes, 1.0)
}

/// Uploads until the server dies; records every acknowledged (run, job).
async fn uploader(base: String, first_seed: u64, acked: Arc<Mutex<BTreeMap<i64, i64>>>) {
    let client = reqwest::Client::new();
    let mut seed = first_seed;
    loop {
        // Mostly small runs, now and then one that keeps a worker busy.
        let (seconds, axes) = if seed.is_multiple_of(4) {
            (600, 3)
        } else {
            (40, 1)
        };
        let body = recording(seed, seconds, axes);
        seed += 1;
        let url = format!(
            "{base}/v1/gyros/SN-C{}/runs?sample_rate_hz=200&input=rate&unit=deg/s&format=f64le&axes={axes}",
            seed % 3
        );
        let Ok(resp) = client
            .post(url)
            .header("content-type", "application/octet-stream")
            .body(body)
            .send()
            .await
        else {
            return;
        };
        let status = resp.status().as_u16();
        let Ok(v) = resp.json::<Value>().await else {
            return;
        };
        if status == 202 || status == 200 {
            let run = v["run"]["id"].as_i64().unwrap();
            let job = v["job"]["id"].as_i64().unwrap();
            acked.lock().unwrap().insert(run, job);
        } else {
            assert_eq!(status, 503, "only documented 503s are expected: {v}");
            // The queue is full (MAX_QUEUE): back off briefly, as a client would.
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }
}

async fn reader(base: String) {
    let client = reqwest::Client::new();
    for i in 0.. {
        let path = match i % 3 {
            0 => "/v1/fleet".to_string(),
            1 => "/v1/jobs?limit=50".to_string(),
            _ => "/v1/gyros/SN-C1/coefficients?coef=N".to_string(),
        };
        match client.get(format!("{base}{path}")).send().await {
            Ok(r) => assert!(
                r.status().as_u16() < 500 || r.status() == 503,
                "{path}: {}",
                r.status()
            ),
            Err(_) => return,
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn twenty_kills_lose_no_acknowledged_upload_and_corrupt_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("kills.db");
    let acked = Arc::new(Mutex::new(BTreeMap::new()));
    let mut rng = ChaCha8Rng::seed_from_u64(20);
    for kill in 0..KILLS {
        let server = ServerProcess::start(&db, &SERVE_ARGS);
        let mut tasks = Vec::new();
        for u in 0..3 {
            let seed = (kill * 1000 + u * 100) as u64;
            tasks.push(tokio::spawn(uploader(
                server.base.clone(),
                seed,
                acked.clone(),
            )));
        }
        tasks.push(tokio::spawn(reader(server.base.clone())));
        let wait = Duration::from_millis(rng.random_range(150..900));
        tokio::time::sleep(wait).await;
        server.kill9();
        for t in tasks {
            t.await.expect("load task");
        }
        assert_eq!(
            common::integrity_check(&db).await,
            "ok",
            "after kill {}",
            kill + 1
        );
    }

    // Restart once more and let the queue drain.
    let server = ServerProcess::start(&db, &SERVE_ARGS);
    let client = reqwest::Client::new();
    let mut last_busy = usize::MAX;
    let mut last_progress = Instant::now();
    loop {
        let v: Value = client
            .get(format!("{}/v1/jobs?limit=1000", server.base))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        let busy = v["jobs"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|j| j["status"] == "queued" || j["status"] == "running")
            .count();
        if busy == 0 {
            break;
        }
        if busy < last_busy {
            last_busy = busy;
            last_progress = Instant::now();
        }
        assert!(
            last_progress.elapsed() < STALL,
            "{busy} jobs still busy and none finished for {STALL:?}"
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    let acked = acked.lock().unwrap().clone();
    assert!(
        acked.len() >= KILLS,
        "too little load reached the server: {}",
        acked.len()
    );
    for (run, job) in &acked {
        let r = client
            .get(format!("{}/v1/runs/{run}", server.base))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200, "acknowledged run {run} is gone");
        let j: Value = client
            .get(format!("{}/v1/jobs/{job}", server.base))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        assert_eq!(j["status"], "succeeded", "job {job} of run {run}: {j}");
    }
    server.kill9();
    assert_eq!(common::integrity_check(&db).await, "ok");
    eprintln!(
        "{} acknowledged uploads survived {KILLS} kills",
        acked.len()
    );
}
