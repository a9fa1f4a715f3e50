//! The cross-tau correlation of overlapping Allan variance estimates
//! (`fit::CorrelationBasis`) against Monte Carlo: many simulated records of
//! one noise mixture, the sample correlation of their AVAR estimates at
//! each pair of averaging factors, and the variance of a mixture of terms
//! at one averaging factor (`fit::weighting::mixture_edf`).

use gyrocast::allan::{Series, oadev_curve};
use gyrocast::fit::{Coefficients, CorrelationBasis, model, weighting};
use gyrocast::simulate::{DriftSpec, NoiseSpec, simulate_rate_dph};

const RATE_HZ: f64 = 100.0;
const SAMPLES: usize = 4096;
const RECORDS: u64 = 1500;
const M: [usize; 9] = [1, 2, 3, 5, 8, 16, 32, 64, 128];
/// Long taus, up to a quarter of the record: few overlapping terms.
const M_LONG: [usize; 6] = [128, 256, 362, 512, 724, 1024];

/// The AVAR estimates at `ms` of `RECORDS` simulated records.
fn simulated_avars(c: Coefficients, ms: &[usize]) -> Vec<Vec<f64>> {
    let spec = NoiseSpec {
        coefficients: c,
        drift: DriftSpec::default(),
    };
    let tau0 = 1.0 / RATE_HZ;
    (0..RECORDS)
        .map(|seed| {
            let rate = simulate_rate_dph(&spec, RATE_HZ, SAMPLES, 7 + seed).unwrap();
            let curve = oadev_curve(Series::Rate(&rate), tau0, ms).unwrap();
            curve.adev.iter().map(|d| d * d).collect()
        })
        .collect()
}

/// Sample correlation matrix of the AVAR estimates over `RECORDS` records.
fn monte_carlo(c: Coefficients, ms: &[usize]) -> Vec<Vec<f64>> {
    let runs = simulated_avars(c, ms);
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
    check_on(name, c, &M, 0.1);
}

/// Fails when any predicted correlation is `tolerance` or more from the
/// simulated one.
fn check_on(name: &str, c: Coefficients, ms: &[usize], tolerance: f64) {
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
        d < tolerance,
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
    // Correlations here are 0.3-0.95, with sample standard errors of
    // 0.003-0.023. The large-sample formula alone fell 0.08-0.1 short at
    // m = 724-1024 of 4096 samples; the finite-record factor must close
    // most of that gap.
    check_on("K long", coefficients(0.0, 0.0, 0.0, 200.0), &M_LONG, 0.07);
    check_on("N long", coefficients(0.0, 0.5, 0.0, 0.0), &M_LONG, 0.07);
    check_on("B long", coefficients(0.0, 0.0, 20.0, 0.0), &M_LONG, 0.07);
}

/// Relative variance Var(a) / E(a)^2 of the simulated AVAR estimates
/// against the mixture EDF's 2 / nu, at every m of a mixture whose two
/// terms cross inside the grid; also against the linear sum of the terms'
/// spreads (r = 1), the rule it replaced.
fn check_mixture_variance(name: &str, c: Coefficients) {
    let basis = CorrelationBasis::new(&M, SAMPLES + 1, 1.0 / RATE_HZ);
    let r = basis.term_correlation();
    let x = model::squared_internal(&c);
    let runs = simulated_avars(c, &M);
    let mut worst: f64 = 0.0;
    let (mut total, mut total_linear) = (0.0, 0.0);
    for (i, &m) in M.iter().enumerate() {
        let tau = m as f64 / RATE_HZ;
        let parts = model::contributions(&x, tau);
        let edfs = weighting::term_edfs(m, SAMPLES + 1);
        let nu = weighting::mixture_edf(&parts, &edfs, &r[i]).unwrap();
        let nu_linear = weighting::mixture_edf(&parts, &edfs, &[[1.0; 5]; 5]).unwrap();
        let mean = runs.iter().map(|a| a[i]).sum::<f64>() / RECORDS as f64;
        let var = runs.iter().map(|a| (a[i] - mean).powi(2)).sum::<f64>() / (RECORDS - 1) as f64;
        let simulated = var / (mean * mean);
        let ratio = (2.0 / nu) / simulated;
        let ratio_linear = (2.0 / nu_linear) / simulated;
        println!("{name} m {m}: predicted / simulated {ratio:.3}, linear rule {ratio_linear:.3}");
        worst = worst.max(ratio.ln().abs());
        total += ratio.ln().abs();
        total_linear += ratio_linear.ln().abs();
    }
    // 1500 records estimate a variance to about 4-8 % (heavier tails at
    // large m); 20 % is well outside that.
    assert!(
        worst < 0.2_f64.ln_1p(),
        "{name}: worst ratio exp({worst:.3})"
    );
    assert!(
        total < total_linear,
        "{name}: mean |log ratio| {total:.3} vs linear rule {total_linear:.3} (sums)"
    );
}

#[test]
fn variance_of_a_mixture_where_two_terms_cross() {
    // Quantization and white noise cross at tau = sqrt(3) Q / N (about
    // 0.1 s here); white noise and flicker at N^2 / (0.44 B^2) (0.1 s);
    // flicker and random walk near 0.5 s.
    check_mixture_variance("Q+N", coefficients(3.0, 0.5, 0.0, 0.0));
    check_mixture_variance("N+B", coefficients(0.0, 0.5, 90.0, 0.0));
    check_mixture_variance("B+K", coefficients(0.0, 0.0, 30.0, 6000.0));
}
