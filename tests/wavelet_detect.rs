//! Bad-value and breakpoint detection (paper section 3.2, step 1):
//! false-alarm rate on noise + trend, detection rates and index accuracy
//! for injected 6-sigma spikes and steps, and degenerate inputs.
//!
//! The rates are printed (`cargo test --release --test wavelet_detect --
//! --nocapture`) and bounded by assertions.

use gyrocast::wavelet::{DetectParams, WaveletError, detect_anomalies};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

const SIGMA: f64 = 0.05; // e.g. N in deg/sqrt(h) fluctuating frame to frame
const LENGTHS: [usize; 3] = [20, 60, 200];

/// White noise of scale SIGMA around a slow trend: level 1, a random linear
/// drift of up to 3 sigma over the series and a mild curvature.
fn noisy_trend(rng: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
    let rise = rng.random_range(-3.0..3.0) * SIGMA;
    let bend = rng.random_range(-1.0..1.0) * SIGMA;
    (0..n)
        .map(|i| {
            let u = i as f64 / (n - 1) as f64;
            let e: f64 = StandardNormal.sample(rng);
            1.0 + rise * u + bend * (2.0 * u - 1.0).powi(2) + SIGMA * e
        })
        .collect()
}

fn seeds(per_length: u64) -> impl Iterator<Item = (usize, ChaCha8Rng)> {
    LENGTHS.into_iter().flat_map(move |n| {
        (0..per_length).map(move |s| (n, ChaCha8Rng::seed_from_u64(s * 7919 + n as u64)))
    })
}

#[test]
fn no_false_alarms_on_noise_plus_trend() {
    let p = DetectParams::default();
    for n in LENGTHS {
        let trials = 1000u64;
        let mut alarms = 0;
        for (_, mut rng) in seeds(trials).filter(|(m, _)| *m == n) {
            let x = noisy_trend(&mut rng, n);
            let a = detect_anomalies(&x, &p).expect("detect");
            if !a.outliers.is_empty() || !a.breakpoints.is_empty() {
                alarms += 1;
            }
        }
        let rate = alarms as f64 / trials as f64;
        eprintln!("false-alarm rate n={n}: {alarms}/{trials} = {rate:.4}");
        let bound = if n < 60 { 0.025 } else { 0.005 };
        assert!(rate <= bound, "n={n}: false-alarm rate {rate}");
    }
}

/// Detection rate of a spike of `size` sigma at a random index, and the
/// share of detections that flag only that index and nothing else.
fn spike_rates(n: usize, size: f64, trials: u64) -> (f64, f64) {
    let p = DetectParams::default();
    let (mut hit, mut exact_only) = (0, 0);
    for (_, mut rng) in seeds(trials).filter(|(m, _)| *m == n) {
        let mut x = noisy_trend(&mut rng, n);
        let at = rng.random_range(0..n);
        let sign = if rng.random_range(0..2) == 0 {
            -1.0
        } else {
            1.0
        };
        x[at] += sign * size * SIGMA;
        let a = detect_anomalies(&x, &p).expect("detect");
        if a.outliers.contains(&at) {
            hit += 1;
            if a.outliers == [at] && a.breakpoints.is_empty() {
                exact_only += 1;
            }
        }
    }
    (
        hit as f64 / trials as f64,
        exact_only as f64 / hit.max(1) as f64,
    )
}

#[test]
fn finds_spikes_at_their_exact_index() {
    for n in LENGTHS {
        let (rate6, exact6) = spike_rates(n, 6.0, 500);
        let (rate8, exact8) = spike_rates(n, 8.0, 500);
        eprintln!(
            "spike n={n}: 6 sigma detected {rate6:.3} (alone and exact {exact6:.3}), \
             8 sigma detected {rate8:.3} (alone and exact {exact8:.3})"
        );
        assert!(rate6 >= 0.55, "n={n}: 6-sigma spike detection rate {rate6}");
        assert!(rate8 >= 0.9, "n={n}: 8-sigma spike detection rate {rate8}");
        assert!(
            exact6 >= 0.97 && exact8 >= 0.97,
            "n={n}: spurious extra findings"
        );
    }
}

#[test]
fn finds_six_sigma_steps_near_their_index() {
    let p = DetectParams::default();
    for n in LENGTHS {
        let (mut hit, mut exact, mut as_outlier, trials) = (0, 0, 0, 500);
        let mut step_err = 0.0;
        for (_, mut rng) in seeds(trials).filter(|(m, _)| *m == n) {
            let mut x = noisy_trend(&mut rng, n);
            let at = rng.random_range(p.step_window..=n - p.step_window);
            let step = if rng.random_range(0..2) == 0 {
                -6.0
            } else {
                6.0
            } * SIGMA;
            x.iter_mut().skip(at).for_each(|v| *v += step);
            let a = detect_anomalies(&x, &p).expect("detect");
            if let Some(b) = a.breakpoints.iter().find(|b| b.index.abs_diff(at) <= 1) {
                hit += 1;
                if b.index == at && a.breakpoints.len() == 1 {
                    exact += 1;
                    step_err += ((b.step - step) / SIGMA).powi(2);
                }
            }
            if !a.outliers.is_empty() {
                as_outlier += 1;
            }
        }
        let rate = hit as f64 / trials as f64;
        let rms = (step_err / exact.max(1) as f64).sqrt();
        eprintln!(
            "6-sigma step n={n}: detected (+-1) {hit}/{trials} = {rate:.3}, exact index and alone \
             {exact}, any outlier flagged {as_outlier}, rms step error {rms:.2} sigma"
        );
        assert!(rate >= 0.95, "n={n}: step detection rate {rate}");
        assert!(exact as f64 >= 0.9 * hit as f64, "n={n}: index accuracy");
        assert!(rms < 1.2, "n={n}: step estimate error {rms} sigma");
    }
}

#[test]
fn spike_and_step_together_are_told_apart() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut x = noisy_trend(&mut rng, 60);
    x[12] += 10.0 * SIGMA;
    x.iter_mut().skip(35).for_each(|v| *v -= 10.0 * SIGMA);
    let a = detect_anomalies(&x, &DetectParams::default()).expect("detect");
    assert_eq!(a.outliers, vec![12]);
    assert_eq!(a.breakpoints.len(), 1);
    assert_eq!(a.breakpoints[0].index, 35);
    assert!((a.breakpoints[0].step + 10.0 * SIGMA).abs() < 2.0 * SIGMA);
}

#[test]
fn degenerate_inputs_give_errors_or_nothing() {
    let p = DetectParams::default();
    for n in 0..4 {
        assert!(matches!(
            detect_anomalies(&vec![1.0; n], &p),
            Err(WaveletError::TooShort { param: "x", .. })
        ));
    }
    let flat = detect_anomalies(&[2.5; 30], &p).expect("constant");
    assert!(flat.outliers.is_empty() && flat.breakpoints.is_empty());
    assert_eq!(flat.sigma, 0.0);
    let line: Vec<f64> = (0..30).map(|i| 0.1 * i as f64).collect();
    let a = detect_anomalies(&line, &p).expect("line");
    assert!(a.outliers.is_empty() && a.breakpoints.is_empty());
    // A single bad value in otherwise constant data is still a bad value.
    let mut spiked = vec![2.5; 30];
    spiked[17] = 3.0;
    assert_eq!(
        detect_anomalies(&spiked, &p).expect("spiked").outliers,
        vec![17]
    );
    let mut nan = vec![1.0; 10];
    nan[4] = f64::NAN;
    assert!(matches!(
        detect_anomalies(&nan, &p),
        Err(WaveletError::NonFinite {
            param: "x",
            index: 4
        })
    ));
    let bad_k = DetectParams {
        k_sigma: -1.0,
        ..DetectParams::default()
    };
    assert!(matches!(
        detect_anomalies(&[1.0; 10], &bad_k),
        Err(WaveletError::InvalidParameter {
            param: "k_sigma",
            ..
        })
    ));
    let bad_w = DetectParams {
        wavelet: "morlet".into(),
        ..DetectParams::default()
    };
    assert!(matches!(
        detect_anomalies(&[1.0; 10], &bad_w),
        Err(WaveletError::UnknownWavelet { .. })
    ));
    let long_w = DetectParams {
        wavelet: "db10".into(),
        ..DetectParams::default()
    };
    assert!(matches!(
        detect_anomalies(&[1.0; 10], &long_w),
        Err(WaveletError::TooShort {
            param: "x",
            min: 22,
            ..
        })
    ));
}

#[test]
fn clustered_noise_does_not_collapse_the_noise_scale() {
    // A drifting series whose first differences take two values (a
    // sawtooth, as quantised or pattern noise gives): the MAD of such
    // differences is nearly zero, which once flagged 4 of 10 points.
    for n in [10, 20, 40] {
        let x: Vec<f64> = (0..n)
            .map(|k| {
                2.0 * (0.01 * k as f64).exp() * (1.0 + 0.02 * ((k * 7919 % 97) as f64 / 48.0 - 1.0))
            })
            .collect();
        let a = detect_anomalies(&x, &DetectParams::default()).unwrap();
        assert!(
            a.outliers.is_empty() && a.breakpoints.is_empty(),
            "n = {n}: {a:?}"
        );
    }
}

/// Overlapping frames (20 s frames every 0.1 s) give a smooth, strongly
/// autocorrelated coefficient series: a moving average of white noise.
/// Its finest details are tiny next to its wander, so it does not fit the
/// few-bad-points model; detection must stop after a bounded number of
/// findings (the work of each is a scan of the whole series) instead of
/// flagging an eighth of 4000 points.
#[test]
fn findings_are_bounded_on_a_smooth_autocorrelated_series() {
    let mut rng = ChaCha8Rng::seed_from_u64(36_000);
    let white: Vec<f64> = (0..4200)
        .map(|_| {
            let e: f64 = StandardNormal.sample(&mut rng);
            SIGMA * e
        })
        .collect();
    let smooth: Vec<f64> = white
        .windows(200)
        .map(|w| 1.0 + w.iter().sum::<f64>() / 200.0)
        .collect();
    let found = detect_anomalies(&smooth, &DetectParams::default()).unwrap();
    let total = found.outliers.len() + found.breakpoints.len();
    println!("smooth series of {}: {total} findings", smooth.len());
    assert!(total > 0, "the test series should trip the detector");
    assert!(total <= 64, "{total} findings on one pass");
}
