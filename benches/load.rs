//! Benchmark: the service under mixed load, through the real binary on
//! loopback (`cargo bench --bench load`). While two analysis jobs keep
//! every core busy, 8 clients upload 1 MB recordings at once and 200
//! clients GET histories and forecasts at once. Targets: no error but
//! documented 503s, GET p99 under 100 ms, and every acknowledged upload's
//! job succeeds. The burst runs twice: on an open loopback server, then
//! with a write key (made with the CLI while the server runs) on every
//! request, as on a lab network.
//!
//! All of it runs on SQLite (`serve --db sqlite://...`), then on
//! PostgreSQL (`serve --db postgres://...`, a fresh database on a
//! throwaway server from tests/common/postgres.rs, or on the server
//! `GYROCAST_TEST_POSTGRES_URL` names); when no PostgreSQL server can be
//! had, a notice is printed and that part is skipped.

#[allow(dead_code)]
#[path = "../tests/common/postgres.rs"]
mod postgres;

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_gyrocast");
const UPLOADERS: usize = 8;
const READERS: usize = 200;
const GETS_PER_READER: usize = 5;

struct Server {
    child: Child,
    base: String,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// `gyrocast serve` on the database URL `db`, default workers.
fn start(db: &str) -> Server {
    let mut child = Command::new(BIN)
        .args(["serve", "--addr", "127.0.0.1:0", "--db", db])
        .env("GYROCAST_LOG", "warn")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("server starts");
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let base = loop {
        let line = lines.next().expect("address line").expect("utf-8");
        if let Some(rest) = line.strip_prefix("gyrocast listening on ") {
            break rest.split_whitespace().next().unwrap().to_string();
        }
    };
    std::thread::spawn(move || for _ in lines {});
    Server { child, base }
}

fn simulate(dir: &Path, name: &str, args: &[&str]) -> Vec<u8> {
    let out = dir.join(name);
    let ok = Command::new(BIN)
        .arg("simulate")
        .arg("--out")
        .arg(&out)
        .args(args)
        .stdout(Stdio::null())
        .status()
        .expect("simulate")
        .success();
    assert!(ok, "simulate {args:?}");
    std::fs::read(out).unwrap()
}

async fn post(client: &reqwest::Client, url: String, ct: &str, body: Vec<u8>) -> (u16, Value) {
    let resp = client
        .post(url)
        .header("content-type", ct)
        .body(body)
        .send()
        .await
        .expect("POST");
    let status = resp.status().as_u16();
    (status, resp.json().await.unwrap_or(Value::Null))
}

async fn job_status(client: &reqwest::Client, base: &str, id: i64) -> String {
    let v: Value = client
        .get(format!("{base}/v1/jobs/{id}"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    v["status"].as_str().unwrap_or("").to_string()
}

async fn wait_final(client: &reqwest::Client, base: &str, id: i64) -> String {
    loop {
        let s = job_status(client, base, id).await;
        if matches!(s.as_str(), "succeeded" | "failed" | "canceled") {
            return s;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// The 1-minute load average (from /proc/loadavg), to tell a quiet run
/// from one that shared the cores with other programs.
fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(str::to_string))
        .unwrap_or_else(|| "unknown".into())
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

/// Re-analyses both heavy runs with 20 s frames every 0.1 s (36 000
/// frames per axis) and waits until both jobs run.
async fn start_heavy(client: &reqwest::Client, base: &str) -> Vec<i64> {
    let mut heavy = Vec::new();
    for h in 0..2 {
        let (status, v) = post(
            client,
            format!("{base}/v1/gyros/HEAVY-{h}/reanalyze?frame_s=20&step_s=0.1"),
            "application/json",
            Vec::new(),
        )
        .await;
        assert_eq!(status, 202, "{v}");
        heavy.push(v["jobs"][0]["id"].as_i64().expect("a reanalysis job"));
    }
    for &id in &heavy {
        loop {
            match job_status(client, base, id).await.as_str() {
                "running" => break,
                "queued" => tokio::time::sleep(Duration::from_millis(20)).await,
                other => panic!("heavy job {id} is {other} before the load began"),
            }
        }
    }

    heavy
}

/// Cancels the heavy jobs once a burst is over.
async fn stop_heavy(client: &reqwest::Client, base: &str, heavy: &[i64]) {
    for &id in heavy {
        let _ = client
            .post(format!("{base}/v1/jobs/{id}/cancel"))
            .send()
            .await;
    }
}

/// A write key for the database URL `db`, made with the CLI.
fn create_key(db: &str) -> String {
    let out = Command::new(BIN)
        .args([
            "keys",
            "create",
            "--role",
            "write",
            "--label",
            "load bench",
            "--db",
            db,
        ])
        .stderr(Stdio::null())
        .output()
        .expect("keys create");
    assert!(out.status.success(), "keys create failed");
    String::from_utf8(out.stdout).unwrap().trim().to_string()
}

/// One burst at the running server: 8 uploads and 200 readers at once,
/// while two heavy re-analyses run (canceled once the load is over, so
/// the uploads' jobs need not wait for them). Prints its figures; true
/// when the targets are met.
async fn burst(
    client: &reqwest::Client,
    base: &str,
    dir: &Path,
    round: usize,
    label: &str,
) -> bool {
    let heavy = start_heavy(client, base).await;
    // 1 MB uploads: 125 000 f64 samples (one axis, 100 Hz, 1250 s).
    let small: Vec<Vec<u8>> = (0..UPLOADERS)
        .map(|u| {
            let seed = (500 + 10 * round + u).to_string();
            simulate(
                dir,
                "u.f64le",
                &[
                    "--rate",
                    "100",
                    "--duration-s",
                    "1250",
                    "--axes",
                    "x",
                    "--n",
                    "0.05",
                    "--seed",
                    &seed,
                ],
            )
        })
        .collect();
    assert!(small.iter().all(|b| b.len() == 1_000_000));

    let t0 = Instant::now();
    let mut uploads = Vec::new();
    for (u, body) in small.into_iter().enumerate() {
        let client = client.clone();
        let url = format!(
            "{base}/v1/gyros/UP-{round}-{u}/runs?sample_rate_hz=100&input=rate&unit=deg/s&format=f64le"
        );
        uploads.push(tokio::spawn(async move {
            let t = Instant::now();
            let (status, v) = post(&client, url, "application/octet-stream", body).await;
            (status, v, t.elapsed())
        }));
    }
    let mut readers = Vec::new();
    for r in 0..READERS {
        let client = client.clone();
        let base = base.to_string();
        readers.push(tokio::spawn(async move {
            let mut out = Vec::new();
            for i in 0..GETS_PER_READER {
                let g = (r + i) % 3;
                let axis = ["x", "y", "z"][(r / 3) % 3];
                let path = match (r + i) % 4 {
                    0 => format!("/v1/gyros/LOAD-{g}/coefficients?axis={axis}&coef=N"),
                    1 => format!("/v1/gyros/LOAD-{g}/forecast?axis={axis}&coef=N&model=improved"),
                    2 => format!(
                        "/v1/gyros/LOAD-{g}/forecast?axis={axis}&coef=B&model=classic&horizon=10"
                    ),
                    _ => format!("/v1/gyros/LOAD-{g}/coefficients?axis={axis}&coef=B"),
                };
                let t = Instant::now();
                let resp = client.get(format!("{base}{path}")).send().await;
                let status = match resp {
                    Ok(r) => {
                        let s = r.status().as_u16();
                        let _ = r.bytes().await;
                        s
                    }
                    Err(_) => 0,
                };
                out.push((status, t.elapsed().as_secs_f64() * 1e3, path, i == 0));
            }
            out
        }));
    }
    let mut latencies = Vec::new();
    let mut first = Vec::new();
    let mut get_errors = Vec::new();
    for r in readers {
        for (status, ms, path, is_first) in r.await.unwrap() {
            if status != 200 {
                get_errors.push(format!("{status} {path}"));
            }
            latencies.push(ms);
            if is_first {
                first.push(ms);
            }
        }
    }
    first.sort_by(f64::total_cmp);
    let gets_done = t0.elapsed();
    let mut acked = Vec::new();
    let mut refused = 0;
    let mut upload_errors = Vec::new();
    let mut upload_ms = Vec::new();
    for u in uploads {
        let (status, v, took) = u.await.unwrap();
        upload_ms.push(took.as_secs_f64() * 1e3);
        match status {
            202 => acked.push(v["job"]["id"].as_i64().unwrap()),
            503 => refused += 1,
            other => upload_errors.push(format!("{other} {v}")),
        }
    }
    let still_heavy = {
        let mut n = 0;
        for &id in &heavy {
            if job_status(client, base, id).await == "running" {
                n += 1;
            }
        }
        n
    };
    stop_heavy(client, base, &heavy).await;
    let mut failed = Vec::new();
    for &id in &acked {
        let s = wait_final(client, base, id).await;
        if s != "succeeded" {
            failed.push(format!("job {id}: {s}"));
        }
    }

    latencies.sort_by(f64::total_cmp);
    upload_ms.sort_by(f64::total_cmp);
    let p50 = percentile(&latencies, 0.50);
    let p99 = percentile(&latencies, 0.99);
    println!("{label}:");
    println!(
        "  GETs: {} in {:.2} s; p50 {p50:.1} ms, p99 {p99:.1} ms, max {:.1} ms",
        latencies.len(),
        gets_done.as_secs_f64(),
        latencies[latencies.len() - 1]
    );
    println!(
        "  first GET of each reader (connection set-up included): p50 {:.1} ms, p99 {:.1} ms",
        percentile(&first, 0.5),
        percentile(&first, 0.99)
    );
    println!(
        "  uploads: {} acknowledged, {refused} refused with 503; slowest {:.0} ms",
        acked.len(),
        upload_ms[upload_ms.len() - 1]
    );
    println!("  heavy analyses still running when the load ended: {still_heavy} of 2");
    println!(
        "  GET errors: {}; upload errors: {}; failed jobs: {}",
        get_errors.len(),
        upload_errors.len(),
        failed.len()
    );
    for e in get_errors
        .iter()
        .chain(&upload_errors)
        .chain(&failed)
        .take(10)
    {
        println!("    {e}");
    }
    let ok = get_errors.is_empty() && upload_errors.is_empty() && failed.is_empty() && p99 < 100.0;
    println!(
        "  target (no errors but 503s, GET p99 < 100 ms, every acknowledged job succeeds): {}",
        if ok { "met" } else { "NOT met" }
    );
    ok
}

/// The whole benchmark on the database URL `db`: seeds histories and two
/// heavy recordings, then runs both bursts. True when both met the targets.
async fn run_on(backend: &str, db: &str, dir: &Path) -> bool {
    println!(
        "{backend}: load average (1 min) {} before the run (the heavy analyses add 2 once they run)",
        load_average()
    );
    let server = start(db);
    let base = server.base.clone();
    let client = reqwest::Client::builder()
        .pool_max_idle_per_host(256)
        .build()
        .unwrap();

    // History to read: three gyros with four 10-minute runs each.
    let mut seeds = Vec::new();
    for g in 0..3 {
        for r in 0..4 {
            let seed = (10 * g + r + 1).to_string();
            let body = simulate(
                dir,
                "h.f64le",
                &[
                    "--rate",
                    "100",
                    "--duration-s",
                    "600",
                    "--axes",
                    "x,y,z",
                    "--n",
                    "0.05",
                    // B large enough to be resolved in every 20 s frame,
                    // so that the B histories and forecasts read below
                    // have points (with B = 0.01 deg/h none has one: the
                    // coefficient GETs come back empty and the B forecasts
                    // are 422).
                    "--b",
                    "10",
                    "--seed",
                    &seed,
                ],
            );
            let url = format!(
                "{base}/v1/gyros/LOAD-{g}/runs?sample_rate_hz=100&input=rate&unit=deg/s&format=f64le&axes=3&started_at=2026-01-0{}T00:00:00Z",
                r + 1
            );
            let (status, v) = post(&client, url, "application/octet-stream", body).await;
            assert_eq!(status, 202, "{v}");
            seeds.push(v["job"]["id"].as_i64().unwrap());
        }
    }
    for id in seeds {
        assert_eq!(wait_final(&client, &base, id).await, "succeeded");
    }

    // Two long recordings, 1 h at 200 Hz on 3 axes; each burst runs while
    // both are being re-analysed.
    for h in 0..2 {
        let seed = (100 + h).to_string();
        let body = simulate(
            dir,
            "big.f64le",
            &[
                "--rate",
                "200",
                "--duration-s",
                "3600",
                "--axes",
                "x,y,z",
                "--n",
                "0.05",
                "--k",
                "0.02",
                "--seed",
                &seed,
            ],
        );
        let url = format!(
            "{base}/v1/gyros/HEAVY-{h}/runs?sample_rate_hz=200&input=rate&unit=deg/s&format=f64le&axes=3"
        );
        let (status, v) = post(&client, url, "application/octet-stream", body).await;
        assert_eq!(status, 202, "{v}");
        wait_final(&client, &base, v["job"]["id"].as_i64().unwrap()).await;
    }
    println!(
        "load benchmark on {backend} (2 heavy analyses running, {UPLOADERS} x 1 MB uploads, {READERS} concurrent readers x {GETS_PER_READER} GETs)"
    );
    let open = burst(
        &client,
        &base,
        dir,
        0,
        &format!("{backend}, without API keys"),
    )
    .await;

    // The same burst once keys exist: every request now has its key looked
    // up and compared (a write key made while the server runs).
    let key = create_key(db);
    let mut auth = reqwest::header::HeaderMap::new();
    auth.insert(
        reqwest::header::AUTHORIZATION,
        format!("Bearer {key}").parse().unwrap(),
    );
    let client = reqwest::Client::builder()
        .pool_max_idle_per_host(256)
        .default_headers(auth)
        .build()
        .unwrap();
    let keyed = burst(
        &client,
        &base,
        dir,
        1,
        &format!("{backend}, with a write key"),
    )
    .await;
    drop(server);
    open && keyed
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    println!(
        "load benchmark: {} cores",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    let dir = tempfile::tempdir().unwrap();
    let sqlite = format!("sqlite://{}", dir.path().join("load.db").display());
    let mut ok = run_on("SQLite", &sqlite, dir.path()).await;
    match postgres::server() {
        Some(pg) => {
            let db = pg.fresh_database();
            ok &= run_on("PostgreSQL", &db, dir.path()).await;
        }
        None => println!(
            "PostgreSQL skipped: no server could be started (the reason is printed above); \
             set GYROCAST_TEST_POSTGRES_URL to measure one"
        ),
    }
    // Every server process was stopped when its run ended (exit() skips
    // destructors); exit() still runs the atexit handler that stops the
    // throwaway PostgreSQL server.
    drop(dir);
    if !ok {
        std::process::exit(1);
    }
}
