//! Benchmark: `GET /v1/fleet` over 1000 and then 10 000 gyros x 3 axes of
//! cached forecasts, through a real server on loopback, on SQLite and on
//! PostgreSQL (`cargo bench --bench fleet`). Target: every answer in
//! under 100 ms with 10 000 gyros, on each backend.
//!
//! Each gyro gets what the cache holds for coefficient N: one row per axis
//! and model (auto, classic, improved), with a 120-step path and its
//! standard deviations. The fleet view asks for N, model=auto (the
//! default), horizon 30 and a threshold, so every row of the answer has a
//! crossing probability. The cache of a real gyro also holds the other
//! four coefficients; the query reads N by its index and never sees them.
//!
//! Three figures per size: requests to a node whose fleet copy is current
//! (the dashboard polling a quiet fleet), requests each after one gyro's
//! forecasts were rewritten (a busy fleet: the node reads that gyro
//! again), and the node's first request after its start, which reads the
//! whole cache.
//!
//! PostgreSQL: a throwaway server (tests/common/postgres.rs), or the one
//! `GYROCAST_TEST_POSTGRES_URL` names; when none can be had, a notice is
//! printed and only SQLite is measured.

#[allow(dead_code)]
#[path = "../tests/common/postgres.rs"]
mod postgres;

use std::time::{Duration, Instant};

use gyrocast::fit::Term;
use gyrocast::grey::Model;
use gyrocast::server::{Application, ServeConfig};
use gyrocast::storage::Store;

/// Fleet sizes measured in turn, on one growing database, and the
/// requests timed at each (fewer of the slow ones, to keep the run short).
const SIZES: [(usize, usize); 2] = [(1000, 100), (10_000, 50)];
const BREAKDOWN_ROUNDS: usize = 5;
const AXES: [&str; 3] = ["x", "y", "z"];
const MODELS: [Model; 3] = [Model::Auto, Model::Classic, Model::Improved];
/// Gyros per INSERT statement (x 9 rows x 13 values).
const GYROS_PER_INSERT: usize = 50;

/// A realistic cached forecast: classic GM(1,1) of a 90-frame history.
struct Cached {
    latest: f64,
    at_horizon: f64,
    path: Vec<u8>,
    path_sd: Vec<u8>,
}

fn cached() -> Cached {
    let history: Vec<f64> = (0..90)
        .map(|k| 0.004 * (1.0 + 0.002 * k as f64 + 0.01 * ((k * 37 % 11) as f64 - 5.0) / 5.0))
        .collect();
    let request = gyrocast::grey::ForecastRequest {
        horizon: 120,
        ..Default::default()
    };
    let report = gyrocast::grey::forecast(&history, None, &request).expect("forecast");
    let le = |v: &[f64]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    Cached {
        latest: history[89],
        at_horizon: report.forecast[29],
        path: le(&report.forecast),
        path_sd: le(&report.forecast_sd),
    }
}

/// Adds gyros `from..to` with their 9 forecast rows each, in one
/// transaction of multi-row INSERTs (the layout `Store::replace_forecasts`
/// writes: paths as f64 little-endian).
async fn seed(store: &Store, from: usize, to: usize, c: &Cached) {
    let mut tx = store.pool().begin().await.expect("begin");
    let mut g0 = from;
    while g0 < to {
        let g1 = (g0 + GYROS_PER_INSERT).min(to);
        let n = g1 - g0;
        let gyro_sql = format!(
            "INSERT INTO gyros (serial, created_us) VALUES {}",
            (0..n)
                .map(|i| format!("(${}, 0)", i + 1))
                .collect::<Vec<_>>()
                .join(", ")
        );
        let mut q = sqlx::query(sqlx::AssertSqlSafe(gyro_sql));
        for g in g0..g1 {
            q = q.bind(format!("SN-{g:05}"));
        }
        q.execute(&mut *tx).await.expect("gyros");

        let rows = n * AXES.len() * MODELS.len();
        let forecast_sql = format!(
            "INSERT INTO forecasts (serial, axis, coefficient, model, latest, at_horizon, a, grade, \
             horizon, path, updated_us, path_sd, chosen_model) VALUES {}",
            (0..rows)
                .map(|r| {
                    let p: Vec<String> = (1..=13).map(|k| format!("${}", 13 * r + k)).collect();
                    format!("({})", p.join(", "))
                })
                .collect::<Vec<_>>()
                .join(", ")
        );
        let mut q = sqlx::query(sqlx::AssertSqlSafe(forecast_sql));
        for g in g0..g1 {
            for axis in AXES {
                for model in MODELS {
                    q = q
                        .bind(format!("SN-{g:05}"))
                        .bind(axis)
                        .bind("N")
                        .bind(model.to_string())
                        .bind(c.latest + g as f64 * 1e-8)
                        .bind(Some(c.at_horizon))
                        .bind(Some(-0.001))
                        .bind(Some(2_i64))
                        .bind(120_i64)
                        .bind(c.path.clone())
                        .bind(0_i64)
                        .bind(Some(c.path_sd.clone()))
                        .bind(Some("classic"));
                }
            }
        }
        q.execute(&mut *tx).await.expect("forecasts");
        g0 = g1;
    }
    tx.commit().await.expect("commit");
}

/// The 1-minute load average (from /proc/loadavg), to tell a quiet run
/// from one that shared the cores with other programs.
fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(str::to_string))
        .unwrap_or_else(|| "unknown".into())
}

/// Nearest rank: the smallest value with at least `p` of them at or below.
fn percentile(sorted: &[Duration], p: f64) -> Duration {
    let rank = (p * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

/// The fleet query of `Store::fleet`, run through sqlx's own driver of the
/// backend instead of its `Any` driver, the rows' columns read as the
/// store reads them: how much of the query time is the database's.
async fn native_fetch(db: &str) -> Duration {
    use sqlx::Row;
    const SQL: &str = "SELECT serial, axis, coefficient, model, latest, at_horizon, a, grade, horizon, \
         path, path_sd, chosen_model FROM forecasts \
         WHERE coefficient = $1 AND model = $2";
    macro_rules! read_all {
        ($rows:expr) => {{
            let mut bytes = 0;
            for r in &$rows {
                let _: String = r.get("serial");
                let _: String = r.get("axis");
                let _: String = r.get("coefficient");
                let _: String = r.get("model");
                let _: f64 = r.get("latest");
                let _: Option<f64> = r.get("at_horizon");
                let _: Option<f64> = r.get("a");
                let _: Option<i64> = r.get("grade");
                let _: i64 = r.get("horizon");
                let path: Vec<u8> = r.get("path");
                let sd: Option<Vec<u8>> = r.get("path_sd");
                let _: Option<String> = r.get("chosen_model");
                bytes += path.len() + sd.map_or(0, |s| s.len());
            }
            assert!(bytes > 0);
        }};
    }
    // The same rounds on either driver's pool (their types differ).
    macro_rules! timed_rounds {
        ($pool:expr) => {{
            let pool = $pool
                .max_connections(1)
                .connect(db)
                .await
                .expect("native pool");
            let mut times = Vec::new();
            for _ in 0..BREAKDOWN_ROUNDS {
                let t = Instant::now();
                let rows = sqlx::query(SQL)
                    .bind("N")
                    .bind("auto")
                    .fetch_all(&pool)
                    .await
                    .expect("native fetch");
                read_all!(rows);
                times.push(t.elapsed());
            }
            pool.close().await;
            times
        }};
    }
    let mut times = if db.starts_with("sqlite:") {
        timed_rounds!(sqlx::sqlite::SqlitePoolOptions::new())
    } else {
        timed_rounds!(sqlx::postgres::PgPoolOptions::new())
    };
    times.sort();
    percentile(&times, 0.5)
}

/// A served node on `db`, with its address and a way to stop it.
struct Node {
    store: Store,
    base: String,
    stop: tokio::sync::oneshot::Sender<()>,
    server: tokio::task::JoinHandle<Result<(), gyrocast::server::ServerError>>,
}

async fn start_node(db: &str) -> Node {
    let config = ServeConfig {
        addr: "127.0.0.1:0".into(),
        db: db.to_string(),
        workers: 1,
        ..ServeConfig::default()
    };
    let app = Application::build(config).await.expect("server");
    let store = app.store().clone();
    let base = format!("http://{}", app.local_addr().expect("addr"));
    let (stop, rx) = tokio::sync::oneshot::channel::<()>();
    let server = tokio::spawn(app.run_until(async {
        let _ = rx.await;
    }));
    Node {
        store,
        base,
        stop,
        server,
    }
}

/// Times `rounds` GETs of `url`, each answer checked to be a full one.
async fn time_gets(
    client: &reqwest::Client,
    url: &str,
    rounds: usize,
    rows: usize,
    before_each: impl AsyncFn(usize),
) -> (Vec<Duration>, usize) {
    let mut times: Vec<Duration> = Vec::with_capacity(rounds);
    let mut answer_bytes = 0;
    for i in 0..rounds {
        before_each(i).await;
        let t0 = Instant::now();
        let resp = client.get(url).send().await.expect("GET");
        assert!(resp.status().is_success(), "{}", resp.status());
        let bytes = resp.bytes().await.expect("body");
        times.push(t0.elapsed());
        assert!(bytes.len() > 100 * rows, "a full answer");
        answer_bytes = bytes.len();
    }
    times.sort();
    (times, answer_bytes)
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// Seeds and measures every size on the database `db`. Each size is
/// served by a node started after the seeding (the seed writes SQL
/// directly, which no node's fleet copy would see), so its first request
/// reads the whole cache, as the first one after a start does.
async fn measure(backend: &str, db: String) {
    let client = reqwest::Client::new();
    let c = cached();
    let mut seeded = 0;
    println!(
        "{backend}: load average (1 min) {} at the start",
        load_average()
    );
    for (gyros, rounds) in SIZES {
        let t = Instant::now();
        let seeder = Store::open(&db).await.expect("seed store");
        seed(&seeder, seeded, gyros, &c).await;
        seeder.pool().close().await;
        let seed_s = t.elapsed().as_secs_f64();
        seeded = gyros;
        let node = start_node(&db).await;
        let store = node.store.clone();
        let url = format!("{}/v1/fleet?coef=N&horizon=30&threshold=0.0041", node.base);
        // The first request reads the whole forecast cache into the node's
        // copy; it is reported on its own.
        let first = Instant::now();
        let body: serde_json::Value = client
            .get(&url)
            .send()
            .await
            .expect("GET")
            .json()
            .await
            .expect("JSON");
        let first = first.elapsed();
        let rows = body["rows"].as_array().map_or(0, Vec::len);
        assert_eq!(rows, gyros * AXES.len(), "one row per gyro and axis");
        assert!(
            body["rows"][0]["p_exceed"].is_number(),
            "rows carry a crossing probability: {}",
            body["rows"][0]
        );
        let (times, answer_bytes) = time_gets(&client, &url, rounds, rows, async |_| {}).await;
        // The fleet while it changes: before each request one gyro's nine
        // forecasts are rewritten, as a finished job does, so the request
        // reads that gyro again.
        let refreshed = store
            .forecasts_of("SN-00000")
            .await
            .expect("one gyro's forecasts");
        let (changing, _) = time_gets(&client, &url, rounds, rows, async |i| {
            let serial = format!("SN-{:05}", (i * 7919) % gyros);
            let rewritten: Vec<_> = refreshed
                .iter()
                .cloned()
                .map(|mut f| {
                    f.serial = serial.clone();
                    f
                })
                .collect();
            store
                .replace_forecasts(&serial, &rewritten)
                .await
                .expect("rewrite");
        })
        .await;
        // Where a whole read goes, in this process: the query with its
        // rows decoded (`Store::fleet`), then the ranking.
        let (mut fetch, mut rank) = (Vec::new(), Vec::new());
        for _ in 0..BREAKDOWN_ROUNDS {
            let t = Instant::now();
            let fleet_rows = store.fleet(Term::N, Model::Auto).await.expect("fleet rows");
            fetch.push(t.elapsed());
            let t = Instant::now();
            let ranked = gyrocast::service::fleet::rank(
                fleet_rows.into_iter().map(std::sync::Arc::new),
                None,
                30,
                Some(0.0041),
            );
            rank.push(t.elapsed());
            assert_eq!(ranked.len(), rows);
        }
        fetch.sort();
        rank.sort();
        let native = native_fetch(&db).await;
        let verdict = |times: &[Duration]| {
            if gyros < 10_000 {
                ""
            } else if ms(times[times.len() - 1]) < 100.0 {
                "; target (every answer < 100 ms): met"
            } else {
                "; target (every answer < 100 ms): NOT met"
            }
        };
        println!(
            "GET /v1/fleet on {backend}, {gyros} gyros x 3 axes = {rows} rows, {rounds} requests: \
             p50 {:.1} ms, p99 {:.1} ms, max {:.1} ms{} \
             (the first after the node's start, which reads the whole cache: {:.1} ms; seeded in {seed_s:.1} s)",
            ms(percentile(&times, 0.50)),
            ms(percentile(&times, 0.99)),
            ms(times[rounds - 1]),
            verdict(&times),
            ms(first),
        );
        println!(
            "  with one gyro's forecasts rewritten before each request: p50 {:.1} ms, p99 {:.1} ms, max {:.1} ms{}",
            ms(percentile(&changing, 0.50)),
            ms(percentile(&changing, 0.99)),
            ms(changing[rounds - 1]),
            verdict(&changing),
        );
        println!(
            "  a whole read, medians of {BREAKDOWN_ROUNDS} in-process calls: query + decode {:.1} ms \
             (the same query through sqlx's native driver, not Any: {:.1} ms), ranking {:.1} ms; answer {:.0} KiB",
            ms(percentile(&fetch, 0.5)),
            ms(native),
            ms(percentile(&rank, 0.5)),
            answer_bytes as f64 / 1024.0
        );
        let _ = node.stop.send(());
        let _ = node.server.await;
    }
    println!(
        "{backend}: load average (1 min) {} at the end",
        load_average()
    );
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    println!(
        "fleet benchmark: {} cores; 9 cached forecast rows per gyro (N x 3 axes x auto, classic, improved)",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    let dir = tempfile::tempdir().expect("temp dir");
    measure(
        "SQLite",
        format!("sqlite://{}", dir.path().join("fleet.db").display()),
    )
    .await;
    match postgres::server() {
        Some(pg) => measure("PostgreSQL", pg.fresh_database()).await,
        None => println!(
            "PostgreSQL skipped: no server could be started (the reason is printed above); \
             set GYROCAST_TEST_POSTGRES_URL to measure one"
        ),
    }
}
