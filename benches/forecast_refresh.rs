//! Benchmark: the forecast cache refresh after a job, the forecasts of
//! every cached series of one gyro (3 axes x 5 coefficients x the auto,
//! classic and improved models, 120 steps, 50-replicate bootstrap each) on
//! 36 000-frame histories, as `refresh_forecasts` runs them after reading
//! them (`cargo bench --bench forecast_refresh`). Target: under 1 s.
//! Then the same on 120-frame histories and on the longest histories
//! whose default reports are precomputed too (3 models x 15 histories,
//! 200-replicate bootstrap each): the CPU and the JSON a job's refresh
//! adds.

use std::time::Instant;

use gyrocast::fit::Term;
use gyrocast::service::forecast::{History, cache_forecasts};
use gyrocast::service::precomputed::MAX_POINTS;
use gyrocast::storage::FramePoint;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const FRAMES: usize = 36_000;
const ROUNDS: usize = 5;

/// A drifting coefficient history of 20 s frames with 11 % estimation
/// noise and its standard errors, as a job stores it.
fn history(seed: u64, level: f64, frames: usize) -> Vec<FramePoint> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, 1.0).unwrap();
    (0..frames)
        .map(|k| {
            let truth = level * (1.0 + 0.3 * k as f64 / frames as f64);
            let se = 0.11 * truth;
            FramePoint {
                t_us: k as i64 * 20_000_000,
                value: truth + se * noise.sample(&mut rng),
                run_id: 1 + (k / 90) as i64,
                frame: (k % 90) as i64,
                method_version: gyrocast::analysis::method::METHOD_VERSION,
                std_error: Some(se),
                frame_us: 20_000_000,
            }
        })
        .collect()
}

fn main() {
    for (frames, target) in [
        (FRAMES, "target < 1 s"),
        (120, "no target"),
        (MAX_POINTS, "no target"),
    ] {
        let series: Vec<History> = ["x", "y", "z"]
            .iter()
            .enumerate()
            .flat_map(|(a, axis)| {
                Term::ALL.iter().enumerate().map(move |(t, &term)| {
                    let level = 10f64.powi(-(t as i32)) * (1.0 + a as f64 * 0.1);
                    let points = history((a * 5 + t) as u64, level, frames);
                    (axis.to_string(), term, points)
                })
            })
            .collect();
        let mut times = Vec::new();
        let (mut forecasts, mut reports, mut bytes) = (0, 0, 0);
        for _ in 0..ROUNDS {
            let start = Instant::now();
            let cached = cache_forecasts("SN-BENCH", &series);
            times.push(start.elapsed().as_secs_f64());
            (forecasts, reports) = (cached.forecasts.len(), cached.reports.len());
            bytes = cached
                .reports
                .iter()
                .map(|r| r.report.to_string().len())
                .sum::<usize>();
        }
        times.sort_by(f64::total_cmp);
        println!(
            "forecast cache refresh: {} histories of {frames} frames, {forecasts} forecasts and {reports} precomputed reports ({:.0} kB of JSON): median {:.3} s, min {:.3} s, max {:.3} s ({ROUNDS} rounds; {target})",
            series.len(),
            bytes as f64 / 1e3,
            times[ROUNDS / 2],
            times[0],
            times[ROUNDS - 1]
        );
    }
}
