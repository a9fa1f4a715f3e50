//! Benchmark: `GET /v1/fleet` over 1000 gyros x 3 axes of cached forecasts,
//! through a real server on loopback (`cargo bench --bench fleet`).
//! Target: every answer in under 100 ms.

use std::time::{Duration, Instant};

use gyrocast::fit::Term;
use gyrocast::grey::Model;
use gyrocast::server::{Application, ServeConfig};
use gyrocast::storage::StoredForecast;

const GYROS: usize = 1000;
const ROUNDS: usize = 30;

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    let dir = tempfile::tempdir().expect("temp dir");
    let config = ServeConfig {
        addr: "127.0.0.1:0".into(),
        db: format!("sqlite://{}", dir.path().join("fleet.db").display()),
        workers: 1,
        ..ServeConfig::default()
    };
    let app = Application::build(config).await.expect("server");
    let store = app.store().clone();
    // A realistic cached forecast: classic GM(1,1) of a 90-frame history.
    let history: Vec<f64> = (0..90)
        .map(|k| 0.004 * (1.0 + 0.002 * k as f64 + 0.01 * ((k * 37 % 11) as f64 - 5.0) / 5.0))
        .collect();
    let request = gyrocast::grey::ForecastRequest {
        horizon: 120,
        ..Default::default()
    };
    let report = gyrocast::grey::forecast(&history, None, &request).expect("forecast");
    let path = report.forecast.clone();
    for g in 0..GYROS {
        let serial = format!("SN-{g:05}");
        sqlx::query("INSERT INTO gyros (serial, created_us) VALUES (?1, 0)")
            .bind(&serial)
            .execute(store.pool())
            .await
            .expect("gyro");
        let rows: Vec<StoredForecast> = ["x", "y", "z"]
            .iter()
            .flat_map(|axis| {
                [Model::Classic, Model::Improved].map(|model| StoredForecast {
                    serial: serial.clone(),
                    axis: axis.to_string(),
                    coefficient: Term::N,
                    model,
                    latest: history[89] + g as f64 * 1e-7,
                    at_horizon: Some(path[29]),
                    a: Some(-0.001),
                    grade: Some(2),
                    horizon: 120,
                    path: path.clone(),
                    path_sd: Some(report.forecast_sd.clone()),
                    chosen_model: model.concrete(),
                })
            })
            .collect();
        store
            .replace_forecasts(&serial, &rows)
            .await
            .expect("forecasts");
    }
    let base = format!("http://{}", app.local_addr().expect("addr"));
    let (tx, rx) = tokio::sync::oneshot::channel::<()>();
    let server = tokio::spawn(app.run_until(async {
        let _ = rx.await;
    }));
    let client = reqwest::Client::new();
    let url = format!("{base}/v1/fleet?coef=N&horizon=30&threshold=0.0041");
    let mut times: Vec<Duration> = Vec::with_capacity(ROUNDS);
    let mut rows = 0;
    for _ in 0..ROUNDS {
        let t0 = Instant::now();
        let body: serde_json::Value = client
            .get(&url)
            .send()
            .await
            .expect("GET")
            .json()
            .await
            .expect("JSON");
        times.push(t0.elapsed());
        rows = body["rows"].as_array().map_or(0, Vec::len);
    }
    times.sort();
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    println!(
        "GET /v1/fleet, {GYROS} gyros x 3 axes = {rows} rows, {ROUNDS} requests: median {:.1} ms, p95 {:.1} ms, max {:.1} ms",
        ms(times[ROUNDS / 2]),
        ms(times[ROUNDS * 95 / 100]),
        ms(times[ROUNDS - 1])
    );
    let _ = tx.send(());
    let _ = server.await;
}
