//! The cross-tau correlation of overlapping Allan variance estimates
//! (`fit::CorrelationBasis`) against Monte Carlo: many simulated records of
//! one noise mixture, the sample correlation of their AVAR estimates at
//! each pair of averaging factors.

use gyrocast::allan::{Series, oadev_curve};
use gyrocast::fit::{Coefficients, CorrelationBasis, model};
use gyrocast::simulate::{DriftSpec, NoiseSpec, simulate_rate_dph};

const RATE_HZ: f64 = 100.0;
const SAMPLES: usize = 4096;
const RECORDS: u64 = 1500;
const M: [usize; 9] = [1, 2, 3, 5, 8, 16, 32, 64, 128];
/// Long taus, up to a quarter of the record: few overlapping terms.
const M_LONG: [usize; 6] = [128, 256, 362, 512, 724, 1024];

/// Sample correlation matrix of the AVAR estimates over `RECORDS` records.
fn monte_carlo(c: Coefficients, ms: &[usize]) -> Vec<Vec<f64>> {
    let spec = NoiseSpec {
        coefficients: c,
        drift: DriftSpec::default(),
    };
    let tau0 = 1.0 / RATE_HZ;
    let runs: Vec<Vec<f64>> = (0..RECORDS)
        .map(|seed| {
            let rate = simulate_rate_dph(&spec, RATE_HZ, SAMPLES, 7 + seed).unwrap();
            let curve = oadev_curve(Series::Rate(&rate), tau0, ms).unwrap();
            curve.adev.iter().map(|d| d * d).collect()
        })
        .collect();
    let n = ms.len();
    let mean: Vec<f64> = (0..n)
        .map(|i| runs.iter().map(|r| r[i]).sum::<f64>() / RECORDS as f64)
        .collect();
    let cov = |i: usize, j: usize| {
        runs.iter()
            .map(|r| (r[i] - mean[i]) * (r[j] - mean[j]))
            .sum::<f64>()
            / (RECORDS - 1) as f64
    };
    (0..n)
        .map(|i| {
            (0..n)
                .map(|j| cov(i, j) / (cov(i, i) * cov(j, j)).sqrt())
                .collect()
        })
        .collect()
}

fn check(name: &str, c: Coefficients) {
    check_on(name, c, &M);
}

fn check_on(name: &str, c: Coefficients, ms: &[usize]) {
    let basis = CorrelationBasis::new(ms, SAMPLES + 1, 1.0 / RATE_HZ);
    let rho = basis.correlation(&model::squared_internal(&c));
    let mc = monte_carlo(c, ms);
    let mut worst = (0.0, 0, 0);
    for i in 0..ms.len() {
        for j in (i + 1)..ms.len() {
            let d = (rho[(i, j)] - mc[i][j]).abs();
            if d > worst.0 {
                worst = (d, i, j);
            }
        }
    }
    // A sample correlation of 1500 records has a standard error of
    // (1 - rho^2) / sqrt(1500) <= 0.026; 0.1 is nearly 4 of them.
    let (d, i, j) = worst;
    println!(
        "{name}: worst |predicted - simulated| {d:.3} at m = {} and {}",
        ms[i], ms[j]
    );
    for i in 0..ms.len() - 1 {
        let far = (i + 3).min(ms.len() - 1);
        println!(
            "  m {} vs {}: predicted {:.3} simulated {:.3}; vs {}: {:.3} {:.3}",
            ms[i],
            ms[i + 1],
            rho[(i, i + 1)],
            mc[i][i + 1],
            ms[far],
            rho[(i, far)],
            mc[i][far]
        );
    }
    assert!(
        d < 0.1,
        "{name}: m = {} and {}: predicted {:.3}, simulated {:.3}",
        ms[i],
        ms[j],
        rho[(i, j)],
        mc[i][j]
    );
    // Neighbours really are strongly correlated, and the prediction says
    // so (a test that an identity matrix would fail).
    assert!(
        rho[(0, 1)] > 0.3 && mc[0][1] > 0.3,
        "{name}: {}",
        rho[(0, 1)]
    );
}

fn coefficients(q: f64, n: f64, b: f64, k: f64) -> Coefficients {
    Coefficients { q, n, b, k, r: 0.0 }
}

#[test]
fn white_rate_noise() {
    check("N", coefficients(0.0, 0.5, 0.0, 0.0));
}

#[test]
fn quantization_noise() {
    check("Q", coefficients(20.0, 0.0, 0.0, 0.0));
}

#[test]
fn flicker_rate_noise() {
    check("B", coefficients(0.0, 0.0, 20.0, 0.0));
}

#[test]
fn rate_random_walk() {
    check("K", coefficients(0.0, 0.0, 0.0, 200.0));
}

#[test]
fn a_mixture_of_all_four() {
    // Each term dominates part of 0.01-1.3 s.
    check("Q+N+B+K", coefficients(5.0, 0.5, 30.0, 3000.0));
}

#[test]
fn long_taus_with_few_overlapping_terms() {
    check_on("K long", coefficients(0.0, 0.0, 0.0, 200.0), &M_LONG);
    check_on("N long", coefficients(0.0, 0.5, 0.0, 0.0), &M_LONG);
    check_on("B long", coefficients(0.0, 0.0, 20.0, 0.0), &M_LONG);
}
