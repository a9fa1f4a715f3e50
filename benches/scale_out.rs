//! Benchmark: analysed runs per minute, one process against several
//! (`cargo bench --bench scale_out`). The same 40 recordings (3 axes at
//! 100 Hz, 10 min each, simulated once) are uploaded all at once to
//!
//! - (a) one SQLite `gyrocast serve` with its default workers (one per core);
//! - (b) one PostgreSQL `gyrocast serve` with its default workers, the
//!   same single process on the other backend;
//! - (c) PostgreSQL, an API node (`serve --workers 0`) and one
//!   `gyrocast worker --threads T`;
//! - (d) PostgreSQL, an API node and two `gyrocast worker --threads T/2`;
//! - (e) PostgreSQL, an API node and two `gyrocast worker --threads T`,
//!   twice the threads of the others (oversubscribed when T is the core count);
//!
//! where T is the number of cores, so (a)-(d) all have T analysis threads.
//! Each setup gets a new database and is timed from the first upload to the
//! moment `GET /v1/jobs` shows the last job succeeded. All processes share
//! this machine's cores (and the PostgreSQL server's), so worker processes
//! add no CPU: on one host they can only show the cost of the split, not a
//! speed-up; on separate hosts each worker brings its own cores.
//!
//! PostgreSQL: a throwaway server (tests/common/postgres.rs), or the one
//! `GYROCAST_TEST_POSTGRES_URL` names; without one, a notice is printed and
//! only (a) runs.

#[allow(dead_code)]
#[path = "../tests/common/postgres.rs"]
mod postgres;

use std::collections::HashSet;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;

const BIN: &str = env!("CARGO_BIN_EXE_gyrocast");
/// Recordings timed per setup.
const RUNS: usize = 40;
/// Gyros they belong to (RUNS / GYROS runs of history each).
const GYROS: usize = 10;
/// Length of each recording, s at 100 Hz.
const DURATION_S: &str = "600";
/// Longest a setup may take before the benchmark gives up.
const LIMIT: Duration = Duration::from_secs(600);

/// A child process, killed when dropped.
struct Proc(Child);

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `gyrocast serve` on `db` with `extra` flags; its base URL.
fn serve(db: &str, extra: &[&str]) -> (Proc, String) {
    let mut child = Command::new(BIN)
        .args(["serve", "--addr", "127.0.0.1:0", "--db", db])
        .args(extra)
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
    (Proc(child), base)
}

/// `gyrocast worker --db db --threads threads`.
fn worker(db: &str, threads: usize) -> Proc {
    let child = Command::new(BIN)
        .args(["worker", "--db", db, "--threads", &threads.to_string()])
        .env("GYROCAST_LOG", "warn")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("worker starts");
    Proc(child)
}

/// Connections of the database at `db` that sent LISTEN: one per process
/// whose workers are waiting for wake-ups.
fn listeners(pg: &postgres::PgServer, db: &str) -> usize {
    pg.psql(
        db,
        "SELECT count(*) FROM pg_stat_activity \
         WHERE datname = current_database() AND query ILIKE 'LISTEN%'",
    )
    .parse()
    .expect("a count")
}

/// The recordings: 3 axes of rate at 100 Hz, f64le, a different seed each.
fn recordings(dir: &Path) -> Vec<Vec<u8>> {
    (0..RUNS + 1)
        .map(|i| {
            let out = dir.join("r.f64le");
            let seed = (7000 + i).to_string();
            let ok = Command::new(BIN)
                .arg("simulate")
                .arg("--out")
                .arg(&out)
                .args([
                    "--rate",
                    "100",
                    "--duration-s",
                    DURATION_S,
                    "--axes",
                    "x,y,z",
                    "--n",
                    "0.05",
                    "--b",
                    "10",
                    "--seed",
                    &seed,
                ])
                .stdout(Stdio::null())
                .status()
                .expect("simulate")
                .success();
            assert!(ok, "simulate");
            std::fs::read(out).unwrap()
        })
        .collect()
}

async fn upload(
    client: &reqwest::Client,
    base: &str,
    serial: &str,
    hour: usize,
    body: Vec<u8>,
) -> i64 {
    let url = format!(
        "{base}/v1/gyros/{serial}/runs?sample_rate_hz=100&input=rate&unit=deg/s&format=f64le&axes=3\
         &started_at=2026-02-01T{hour:02}:00:00Z"
    );
    let resp = client
        .post(url)
        .header("content-type", "application/octet-stream")
        .body(body)
        .send()
        .await
        .expect("POST");
    let status = resp.status().as_u16();
    let v: Value = resp.json().await.unwrap_or(Value::Null);
    assert_eq!(status, 202, "upload of {serial}: {v}");
    v["job"]["id"].as_i64().expect("job id")
}

/// The jobs among `ids` in GET /v1/jobs, when all are final.
async fn final_jobs(
    client: &reqwest::Client,
    base: &str,
    ids: &HashSet<i64>,
) -> Option<Vec<Value>> {
    let v: Value = client
        .get(format!("{base}/v1/jobs?limit=1000"))
        .send()
        .await
        .expect("GET jobs")
        .json()
        .await
        .expect("jobs JSON");
    let jobs: Vec<Value> = v["jobs"]
        .as_array()
        .expect("jobs")
        .iter()
        .filter(|j| j["id"].as_i64().is_some_and(|id| ids.contains(&id)))
        .cloned()
        .collect();
    let done = jobs.len() == ids.len()
        && jobs.iter().all(|j| {
            matches!(
                j["status"].as_str(),
                Some("succeeded" | "failed" | "canceled")
            )
        });
    done.then_some(jobs)
}

fn seconds_between(from: &Value, to: &Value) -> Option<f64> {
    let t = |v: &Value| OffsetDateTime::parse(v.as_str()?, &Rfc3339).ok();
    Some((t(to)? - t(from)?).as_seconds_f64())
}

/// The 1-minute load average (from /proc/loadavg), to tell a quiet run
/// from one that shared the cores with other programs.
fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(str::to_string))
        .unwrap_or_else(|| "unknown".into())
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// One warm-up job (not timed: the processes are up and have analysed
/// once), then the RUNS uploads at once; prints the figures, returns runs/min.
async fn measure(label: &str, base: &str, recordings: &[Vec<u8>]) -> f64 {
    let client = reqwest::Client::builder()
        .pool_max_idle_per_host(64)
        .build()
        .unwrap();
    let warm = upload(&client, base, "WARM-UP", 0, recordings[RUNS].clone()).await;
    let warm_ids = HashSet::from([warm]);
    let deadline = Instant::now() + LIMIT;
    while final_jobs(&client, base, &warm_ids).await.is_none() {
        assert!(
            Instant::now() < deadline,
            "{label}: the warm-up job never ended"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }

    let t0 = Instant::now();
    let mut posts = Vec::new();
    for (i, body) in recordings[..RUNS].iter().enumerate() {
        let client = client.clone();
        let base = base.to_string();
        let body = body.clone();
        posts.push(tokio::spawn(async move {
            let serial = format!("SO-{:02}", i % GYROS);
            upload(&client, &base, &serial, 1 + i / GYROS, body).await
        }));
    }
    let mut ids = HashSet::new();
    for p in posts {
        ids.insert(p.await.unwrap());
    }
    let acked = t0.elapsed();
    let jobs = loop {
        if let Some(jobs) = final_jobs(&client, base, &ids).await {
            break jobs;
        }
        assert!(
            Instant::now() < t0 + LIMIT,
            "{label}: jobs not final after {LIMIT:?}"
        );
        tokio::time::sleep(Duration::from_millis(25)).await;
    };
    let elapsed = t0.elapsed();
    let failed: Vec<&Value> = jobs.iter().filter(|j| j["status"] != "succeeded").collect();
    assert!(failed.is_empty(), "{label}: jobs not succeeded: {failed:?}");
    let run_s: Vec<f64> = jobs
        .iter()
        .filter_map(|j| seconds_between(&j["started_at"], &j["finished_at"]))
        .collect();
    let per_min = RUNS as f64 / elapsed.as_secs_f64() * 60.0;
    println!(
        "  {label}: {RUNS} runs in {:.2} s = {per_min:.0} runs/min (all uploads acknowledged after {:.2} s; \
         one job, started to finished: median {:.2} s; load average {})",
        elapsed.as_secs_f64(),
        acked.as_secs_f64(),
        median(run_s),
        load_average()
    );
    per_min
}

/// Starts `workers` worker processes of `threads` each on `db` and waits
/// until each listens for wake-ups.
fn start_workers(pg: &postgres::PgServer, db: &str, workers: usize, threads: usize) -> Vec<Proc> {
    let before = listeners(pg, db);
    let procs: Vec<Proc> = (0..workers).map(|_| worker(db, threads)).collect();
    let deadline = Instant::now() + Duration::from_secs(60);
    while listeners(pg, db) < before + workers {
        assert!(Instant::now() < deadline, "the workers never listened");
        std::thread::sleep(Duration::from_millis(50));
    }
    procs
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = cores;
    let half = threads.div_ceil(2);
    let dir = tempfile::tempdir().unwrap();
    let recordings = recordings(dir.path());
    println!(
        "scale-out benchmark: {cores} cores; {RUNS} uploads at once of 3 axes x 100 Hz x {DURATION_S} s \
         ({:.1} MB f64le each) on {GYROS} gyros, timed from the first upload to the last job succeeded",
        recordings[0].len() as f64 / 1e6
    );
    let mut figures = Vec::new();

    let sqlite = format!("sqlite://{}", dir.path().join("scale.db").display());
    {
        let (_server, base) = serve(&sqlite, &[]);
        let label = format!("(a) SQLite, one `serve` (default workers: {cores})");
        figures.push((label.clone(), measure(&label, &base, &recordings).await));
    }

    match postgres::server() {
        None => println!(
            "PostgreSQL skipped: no server could be started (the reason is printed above); \
             set GYROCAST_TEST_POSTGRES_URL to measure one"
        ),
        Some(pg) => {
            {
                let db = pg.fresh_database();
                let (_server, base) = serve(&db, &[]);
                let label = format!("(b) PostgreSQL, one `serve` (default workers: {cores})");
                figures.push((label.clone(), measure(&label, &base, &recordings).await));
            }
            for (key, workers, per) in [("c", 1, threads), ("d", 2, half), ("e", 2, threads)] {
                let db = pg.fresh_database();
                let (_api, base) = serve(&db, &["--workers", "0"]);
                let _workers = start_workers(pg, &db, workers, per);
                let label = format!(
                    "({key}) PostgreSQL, `serve --workers 0` + {workers} x `worker --threads {per}` \
                     ({} analysis threads)",
                    workers * per
                );
                figures.push((label.clone(), measure(&label, &base, &recordings).await));
            }
        }
    }

    let reference = figures[0].1;
    println!("runs per minute, against (a):");
    for (label, per_min) in &figures {
        println!("  {per_min:6.0}  {:.2}x  {label}", per_min / reference);
    }
    println!(
        "all processes, and the PostgreSQL server, share these {cores} cores: more worker processes \
         add no CPU here, so no 2x is to be expected from (d) or (e); on separate hosts each worker \
         brings its own cores"
    );
}
