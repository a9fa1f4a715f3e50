//! The output low-pass filter (`fit::output_filter`): on a simulated
//! ADIS16405-like MEMS gyro whose output passes a 10 Hz first-order
//! filter, the whole-run fit finds the cut-off and N comes back to its
//! truth, where the unfiltered model pulls it about a tenth low; on the
//! same gyro without a filter the curve passes the goodness-of-fit test
//! and no filter is fitted.

use gyrocast::allan::{Series, TauSpec, averaging_factors, oadev_curve};
use gyrocast::fit::{Coefficients, FitInput, FitParams, FitReport, fit_ieee952};
use gyrocast::simulate::{DriftSpec, Extras, NoiseSpec, simulate_rate_dph};

const FS: f64 = 100.0;
const N_SAMPLES: usize = 720_000; // 2 h
const N: f64 = 2.4;

/// The whole-run fits with and without the filter, and the largest
/// relative miss of each below 1 s.
fn fits(seed: u64, cutoff_hz: Option<f64>) -> (FitReport, FitReport, [f64; 2]) {
    let spec = NoiseSpec {
        coefficients: Coefficients {
            q: 0.0,
            n: N,
            b: 35.0,
            k: 90.0,
            r: 0.0,
        },
        drift: DriftSpec::default(),
    };
    let mut rate = simulate_rate_dph(&spec, FS, N_SAMPLES, seed).unwrap();
    let extras = Extras {
        lowpass_hz: cutoff_hz,
        ..Extras::default()
    };
    extras.apply(&mut rate, FS, seed).unwrap();
    let n_phase = rate.len() + 1;
    let m = averaging_factors(&TauSpec::default(), n_phase, 1.0 / FS).unwrap();
    let curve = oadev_curve(Series::Rate(&rate), 1.0 / FS, &m).unwrap();
    let input = FitInput::from_curve(&curve);
    let with = fit_ieee952(&input, &FitParams::default()).unwrap();
    let without = fit_ieee952(
        &input,
        &FitParams {
            output_filter: false,
            ..FitParams::default()
        },
    )
    .unwrap();
    let miss = |fit: &FitReport| {
        curve
            .tau_s
            .iter()
            .zip(&curve.adev)
            .zip(&fit.fitted_adev)
            .filter(|((t, _), _)| **t <= 1.0)
            .map(|((_, a), f)| (f / a - 1.0).abs())
            .fold(0.0, f64::max)
    };
    let misses = [miss(&with), miss(&without)];
    (with, without, misses)
}

#[test]
fn a_filtered_output_is_found_and_n_comes_back_to_its_truth() {
    for seed in [7, 21] {
        let (with, without, [miss, miss0]) = fits(seed, Some(10.0));
        let filter = with.output_filter.expect("a filter");
        assert!(
            (filter.cutoff_hz / 10.0 - 1.0).abs() < 0.1,
            "seed {seed}: {filter:?}"
        );
        let (n, n0) = (with.coefficients.n, without.coefficients.n);
        assert!((n / N - 1.0).abs() < 0.03, "seed {seed}: N {n}");
        assert!(n0 / N < 0.95, "seed {seed}: unfiltered N {n0}");
        // Below 1 s the filtered model follows the curve; the unfiltered
        // one misses it by more than half at the first taus.
        assert!(miss < 0.05 && miss0 > 0.5, "seed {seed}: {miss} vs {miss0}");
    }
}

#[test]
fn an_unfiltered_output_gets_no_filter() {
    for seed in [7, 21] {
        let (with, without, _) = fits(seed, None);
        assert_eq!(with.output_filter, None, "seed {seed}");
        assert_eq!(with.coefficients.n, without.coefficients.n);
    }
}
