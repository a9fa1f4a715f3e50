//! Classic vs improved GM(1,1) out-of-sample C against the raw series, on
//! simulated noisy trending coefficient series: 90 points (60 train + 30
//! holdout), slow exponential drift, 3 % Gaussian noise, one spike and one
//! level step inside the training part. Prints one line per seed and medians.
//!
//! Run: cargo run --release --example grey_drift_comparison

use gyrocast::grey::{ForecastRequest, Model, forecast};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

fn series(seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, 0.03).expect("valid normal");
    (0..90)
        .map(|k| {
            let drift = 1.0 * (0.004 * k as f64).exp();
            let step = if k >= 40 { 0.05 } else { 0.0 };
            let spike = if k == 25 { 0.5 } else { 0.0 };
            (drift + step) * (1.0 + noise.sample(&mut rng)) + spike
        })
        .collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len().is_multiple_of(2) {
        (v[m - 1] + v[m]) / 2.0
    } else {
        v[m]
    }
}

fn main() {
    let (mut classic, mut improved, mut improved_smoothed) = (Vec::new(), Vec::new(), Vec::new());
    println!(
        "seed  classic_C_raw  improved_C_raw  improved_C_smoothed  improved_fit_C_excl_first  residual_i"
    );
    for seed in 0..20u64 {
        let x = series(seed);
        let run = |model| {
            forecast(
                &x,
                None,
                &ForecastRequest {
                    model,
                    horizon: 0,
                    holdout: 30,
                    ..Default::default()
                },
            )
            .expect("forecast")
        };
        let c = run(Model::Classic);
        let i = run(Model::Improved);
        let cv = c.validation.expect("validation").c_ratio;
        let iv = i.validation.expect("validation").c_ratio;
        let is = i.validation_smoothed.expect("validation").c_ratio;
        let start = i
            .improved
            .as_ref()
            .and_then(|d| d.residual.as_ref())
            .map(|r| r.start_index);
        println!(
            "{seed:4}  {cv:13.4}  {iv:14.4}  {is:19.4}  {:25.4}  {start:?}",
            i.accuracy.c_ratio_excl_first
        );
        classic.push(cv);
        improved.push(iv);
        improved_smoothed.push(is);
    }
    println!(
        "median: classic {:.4}  improved (raw) {:.4}  improved (smoothed target) {:.4}",
        median(classic),
        median(improved),
        median(improved_smoothed)
    );
}
