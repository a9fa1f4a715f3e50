//! Properties of the IEEE 952 noise simulator: reproducibility, stream
//! independence, each term's Allan deviation slope and level (IEEE Std 952
//! Annex C), drift profiles and input validation.

use gyrocast::allan::{Series, TauSpec, averaging_factors, oadev_curve};
use gyrocast::fit::Coefficients;
use gyrocast::simulate::{
    Drift, DriftSpec, NoiseSpec, SimulateError, simulate_axes_rate_dph, simulate_rate_dph,
};

fn spec(q: f64, n: f64, b: f64, k: f64, r: f64) -> NoiseSpec {
    NoiseSpec {
        coefficients: Coefficients { q, n, b, k, r },
        drift: DriftSpec::default(),
    }
}

/// OADEV (deg/h) of the simulated rate at the given taus (multiples of tau0).
fn adev_at(rate: &[f64], fs: f64, taus: &[f64]) -> Vec<f64> {
    let ms: Vec<usize> = taus.iter().map(|t| (t * fs).round() as usize).collect();
    oadev_curve(Series::Rate(rate), 1.0 / fs, &ms)
        .expect("curve")
        .adev
}

fn loglog_slope(t0: f64, s0: f64, t1: f64, s1: f64) -> f64 {
    (s1 / s0).ln() / (t1 / t0).ln()
}

#[test]
fn same_seed_same_series_other_seed_differs() {
    let s = spec(0.5, 0.2, 3.0, 1.0, 10.0);
    let a = simulate_rate_dph(&s, 100.0, 5000, 7).unwrap();
    let b = simulate_rate_dph(&s, 100.0, 5000, 7).unwrap();
    let c = simulate_rate_dph(&s, 100.0, 5000, 8).unwrap();
    assert_eq!(a, b);
    assert!(a.iter().zip(&c).any(|(x, y)| x != y));
}

#[test]
fn multi_axis_equals_single_axis() {
    // Three axes share the flicker FFT two at a time; each must equal its
    // own single-axis simulation.
    let specs = [
        spec(0.2, 0.1, 2.0, 1.0, 0.0),
        spec(0.0, 0.3, 5.0, 0.0, 4.0),
        spec(0.1, 0.2, 1.0, 3.0, 0.0),
    ];
    let axes: Vec<(NoiseSpec, u64)> = specs.iter().copied().zip([5, 6, 7]).collect();
    let all = simulate_axes_rate_dph(&axes, 200.0, 4000).unwrap();
    assert_eq!(all.len(), 3);
    for ((s, seed), got) in axes.iter().zip(&all) {
        let single = simulate_rate_dph(s, 200.0, 4000, *seed).unwrap();
        for (a, b) in got.iter().zip(&single) {
            assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()));
        }
    }
}

#[test]
fn terms_use_independent_streams() {
    // Adding a ramp adds exactly the ramp; the noise terms are unchanged.
    let fs = 50.0;
    let noisy = simulate_rate_dph(&spec(0.3, 0.1, 2.0, 0.5, 0.0), fs, 2000, 3).unwrap();
    let with_ramp = simulate_rate_dph(&spec(0.3, 0.1, 2.0, 0.5, 36.0), fs, 2000, 3).unwrap();
    for (i, (a, b)) in noisy.iter().zip(&with_ramp).enumerate() {
        let ramp = 36.0 / 3600.0 * i as f64 / fs;
        assert!((b - a - ramp).abs() < 1e-9, "sample {i}");
    }
}

#[test]
fn white_rate_gives_n_over_sqrt_tau() {
    // N = 0.1 deg/sqrt(h) -> 6 (deg/h) sqrt(s): sigma(tau) = 6 / sqrt(tau).
    let fs = 100.0;
    let rate = simulate_rate_dph(&spec(0.0, 0.1, 0.0, 0.0, 0.0), fs, 400_000, 1).unwrap();
    let s = adev_at(&rate, fs, &[0.1, 1.0, 10.0]);
    assert!((s[1] / 6.0 - 1.0).abs() < 0.02, "sigma(1 s) = {}", s[1]);
    assert!((loglog_slope(0.1, s[0], 10.0, s[2]) + 0.5).abs() < 0.03);
}

#[test]
fn quantization_gives_sqrt3_q_over_tau() {
    let fs = 100.0;
    let q = 2.0;
    let rate = simulate_rate_dph(&spec(q, 0.0, 0.0, 0.0, 0.0), fs, 200_000, 2).unwrap();
    let s = adev_at(&rate, fs, &[0.1, 1.0, 10.0]);
    let want = 3f64.sqrt() * q;
    assert!(
        (s[1] / want - 1.0).abs() < 0.03,
        "sigma(1 s) = {} want {want}",
        s[1]
    );
    assert!((loglog_slope(0.1, s[0], 10.0, s[2]) + 1.0).abs() < 0.03);
}

#[test]
fn unit_flicker_plateau_is_0_664() {
    // Averaged over seeds and the flat part of the curve (tau0 << tau << T).
    let fs = 100.0;
    let mut levels = Vec::new();
    for seed in 0..6 {
        let rate = simulate_rate_dph(&spec(0.0, 0.0, 1.0, 0.0, 0.0), fs, 200_000, seed).unwrap();
        levels.extend(adev_at(&rate, fs, &[0.1, 1.0, 10.0, 50.0]));
    }
    let mean = levels.iter().sum::<f64>() / levels.len() as f64;
    let plateau = (2.0 * std::f64::consts::LN_2 / std::f64::consts::PI).sqrt();
    assert!(
        (mean / plateau - 1.0).abs() < 0.04,
        "plateau {mean} vs {plateau}"
    );
    assert!(levels.iter().all(|l| (l / plateau - 1.0).abs() < 0.2));
}

#[test]
fn rate_random_walk_gives_k_sqrt_tau_over_3() {
    // K = 6 deg/h/sqrt(h) -> 0.1 (deg/h)/sqrt(s): sigma(tau) = 0.1 sqrt(tau/3).
    let fs = 10.0;
    let mut ratio = Vec::new();
    let mut slopes = Vec::new();
    for seed in 0..6 {
        let rate = simulate_rate_dph(&spec(0.0, 0.0, 0.0, 6.0, 0.0), fs, 100_000, seed).unwrap();
        let s = adev_at(&rate, fs, &[1.0, 10.0, 100.0]);
        ratio.push(s[1] / (0.1 * (10.0f64 / 3.0).sqrt()));
        slopes.push(loglog_slope(1.0, s[0], 100.0, s[2]));
    }
    let mean_ratio = ratio.iter().sum::<f64>() / ratio.len() as f64;
    let mean_slope = slopes.iter().sum::<f64>() / slopes.len() as f64;
    assert!((mean_ratio - 1.0).abs() < 0.06, "level ratio {mean_ratio}");
    assert!((mean_slope - 0.5).abs() < 0.05, "slope {mean_slope}");
}

#[test]
fn ramp_gives_r_tau_over_sqrt2_exactly() {
    // R = 36 deg/h^2 -> 0.01 (deg/h)/s; a pure ramp has no randomness.
    let fs = 10.0;
    let rate = simulate_rate_dph(&spec(0.0, 0.0, 0.0, 0.0, 36.0), fs, 10_000, 0).unwrap();
    for (tau, s) in [1.0, 10.0, 100.0]
        .iter()
        .zip(adev_at(&rate, fs, &[1.0, 10.0, 100.0]))
    {
        let want = 0.01 * tau / 2f64.sqrt();
        assert!((s / want - 1.0).abs() < 1e-6, "tau {tau}: {s} vs {want}");
    }
}

#[test]
fn linear_and_step_drift_change_the_level() {
    let fs = 100.0;
    let n = 200_000;
    let mut s = spec(0.0, 0.1, 0.0, 0.0, 0.0);
    s.drift.n = Some(Drift::Steps {
        every_s: 1000.0,
        factor: 3.0,
    });
    let rate = simulate_rate_dph(&s, fs, n, 4).unwrap();
    let first = adev_at(&rate[..n / 2], fs, &[1.0])[0];
    let second = adev_at(&rate[n / 2..], fs, &[1.0])[0];
    assert!((first / 6.0 - 1.0).abs() < 0.03);
    assert!((second / first / 3.0 - 1.0).abs() < 0.04);

    s.drift.n = Some(Drift::Linear { to: 0.3 });
    let rate = simulate_rate_dph(&s, fs, n, 5).unwrap();
    let head = adev_at(&rate[..n / 20], fs, &[0.1])[0] * 0.1f64.sqrt() / 60.0;
    let tail = adev_at(&rate[n - n / 20..], fs, &[0.1])[0] * 0.1f64.sqrt() / 60.0;
    assert!((head / 0.105 - 1.0).abs() < 0.05, "head N {head}");
    assert!((tail / 0.295 - 1.0).abs() < 0.05, "tail N {tail}");
}

#[test]
fn mixture_fits_the_five_term_model() {
    // Whole-curve check of levels: the simulated OADEV of a mixture stays
    // within sampling noise of the model on the log:10 grid below T/10.
    let fs = 100.0;
    let c = Coefficients {
        q: 0.5,
        n: 0.2,
        b: 2.0,
        k: 3.0,
        r: 0.0,
    };
    let s = NoiseSpec {
        coefficients: c,
        drift: DriftSpec::default(),
    };
    let rate = simulate_rate_dph(&s, fs, 300_000, 11).unwrap();
    let grid: Vec<usize> = averaging_factors(&TauSpec::PerDecade(10), rate.len() + 1, 1.0)
        .expect("grid")
        .into_iter()
        .filter(|m| *m <= rate.len() / 10)
        .collect();
    let curve = oadev_curve(Series::Rate(&rate), 1.0 / fs, &grid).expect("curve");
    for (tau, got) in curve.tau_s.iter().zip(&curve.adev) {
        let want = gyrocast::fit::model::adev(&c, *tau);
        assert!((got / want - 1.0).abs() < 0.3, "tau {tau}: {got} vs {want}");
    }
}

#[test]
fn rejects_bad_specs() {
    let good = spec(0.0, 0.1, 0.0, 0.0, 0.0);
    assert_eq!(
        simulate_rate_dph(&spec(0.0, -1.0, 0.0, 0.0, 0.0), 100.0, 10, 0).unwrap_err(),
        SimulateError::InvalidCoefficient {
            name: "N",
            value: -1.0
        }
    );
    assert!(matches!(
        simulate_rate_dph(&spec(f64::NAN, 0.0, 0.0, 0.0, 0.0), 100.0, 10, 0),
        Err(SimulateError::InvalidCoefficient { name: "Q", .. })
    ));
    assert_eq!(
        simulate_rate_dph(&good, 0.0, 10, 0).unwrap_err(),
        SimulateError::InvalidSampleRate(0.0)
    );
    assert_eq!(
        simulate_rate_dph(&good, 100.0, 1, 0).unwrap_err(),
        SimulateError::TooFewSamples(1)
    );
    let mut drifting = good;
    drifting.drift.k = Some(Drift::Steps {
        every_s: 0.0,
        factor: 2.0,
    });
    assert!(matches!(
        simulate_rate_dph(&drifting, 100.0, 10, 0),
        Err(SimulateError::InvalidDrift { name: "K", .. })
    ));
    drifting.drift.k = Some(Drift::Linear { to: f64::INFINITY });
    assert!(matches!(
        simulate_rate_dph(&drifting, 100.0, 10, 0),
        Err(SimulateError::InvalidDrift { name: "K", .. })
    ));
}

#[test]
fn spec_round_trips_through_json() {
    let mut s = spec(0.1, 0.2, 0.3, 0.4, 0.5);
    s.drift.b = Some(Drift::Linear { to: 1.0 });
    s.drift.r = Some(Drift::Steps {
        every_s: 20.0,
        factor: 1.1,
    });
    let text = serde_json::to_string(&s).unwrap();
    assert!(text.contains("\"N\":0.2") && text.contains("\"kind\":\"steps\""));
    let back: NoiseSpec = serde_json::from_str(&text).unwrap();
    assert_eq!(back, s);
}

/// Beyond the five terms: the simulated Gauss-Markov noise and sinusoid
/// have the Allan variance their closed forms give (IEEE Std 952 Annex C
/// for exponentially correlated noise), within the estimate's own spread.
#[test]
fn gauss_markov_and_sine_follow_their_closed_form_allan_variance() {
    use gyrocast::simulate::Extras;
    use gyrocast::simulate::extras::{GaussMarkov, Sine, gauss_markov_avar, sine_avar};
    let fs = 50.0;
    let n = 1_000_000; // 20 000 s
    let silent = spec(0.0, 0.0, 0.0, 0.0, 0.0);
    let g = GaussMarkov {
        sigma_dph: 4.0,
        tau_c_s: 20.0,
    };
    let s = Sine {
        amplitude_dph: 2.0,
        period_s: 37.0,
    };
    let taus = [0.2, 1.0, 5.0, 20.0, 60.0, 200.0];
    for (extras, theory) in [
        (
            Extras {
                gauss_markov: Some(g),
                ..Extras::default()
            },
            Box::new(move |t: f64| gauss_markov_avar(&g, t)) as Box<dyn Fn(f64) -> f64>,
        ),
        (
            Extras {
                sine: Some(s),
                ..Extras::default()
            },
            Box::new(move |t: f64| sine_avar(&s, t)),
        ),
    ] {
        let mut rate = simulate_rate_dph(&silent, fs, n, 11).unwrap();
        extras.apply(&mut rate, fs, 11).unwrap();
        let ms: Vec<usize> = taus.iter().map(|t| (t * fs).round() as usize).collect();
        let curve = oadev_curve(Series::Rate(&rate), 1.0 / fs, &ms).unwrap();
        for (i, &tau) in taus.iter().enumerate() {
            let measured = curve.adev[i] * curve.adev[i];
            let expected = theory(tau);
            // The sinusoid is deterministic; the correlated noise's AVAR
            // estimate has a relative spread of about sqrt(2 / edf).
            let tol = 0.02 + 3.0 * (2.0 / curve.edf[i]).sqrt();
            assert!(
                (measured / expected - 1.0).abs() < tol,
                "{extras:?} tau {tau}: AVAR {measured} vs {expected} (tol {tol})"
            );
        }
    }
}

/// Coarse output quantization (an ADIS-like 0.05 deg/s step) leaves every
/// sample on the grid and adds white noise of about step^2 / 12 per sample.
#[test]
fn output_quantization_puts_samples_on_the_step_grid() {
    use gyrocast::simulate::Extras;
    let fs = 100.0;
    let step = 0.05 * 3600.0; // deg/h
    let mut rate = simulate_rate_dph(&spec(0.0, 0.3, 0.0, 0.0, 0.0), fs, 200_000, 5).unwrap();
    let before = rate.clone();
    Extras {
        quantize_dph: Some(step),
        ..Extras::default()
    }
    .apply(&mut rate, fs, 5)
    .unwrap();
    assert!(
        rate.iter()
            .all(|v| ((v / step) - (v / step).round()).abs() < 1e-9)
    );
    let err_var = rate
        .iter()
        .zip(&before)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / rate.len() as f64;
    assert!(
        (err_var / (step * step / 12.0) - 1.0).abs() < 0.05,
        "rounding error variance {err_var}"
    );
}
