//! The Gauss-Markov alternative (`fit::gauss_markov`): on a simulated MEMS
//! gyro with a correlated-noise hump it finds the hump near its correlation
//! time and widens the B interval that the hump biases; on the same gyro
//! without a hump it leaves the standard errors nearly as they were.

use gyrocast::allan::{Series, TauSpec, averaging_factors, oadev_curve};
use gyrocast::fit::{Coefficients, FitInput, FitParams, FitReport, Term, fit_ieee952};
use gyrocast::simulate::{DriftSpec, Extras, GaussMarkov, NoiseSpec, simulate_rate_dph};

const FS: f64 = 100.0;
const N_SAMPLES: usize = 720_000; // 2 h
const B: f64 = 20.0;
const TAU_C: f64 = 15.0;

fn mems(seed: u64, hump: bool) -> Vec<f64> {
    let spec = NoiseSpec {
        coefficients: Coefficients {
            q: 0.0,
            n: 0.2,
            b: B,
            k: 3.0 * B,
            r: 0.0,
        },
        drift: DriftSpec::default(),
    };
    let mut rate = simulate_rate_dph(&spec, FS, N_SAMPLES, seed).unwrap();
    if hump {
        let extras = Extras {
            gauss_markov: Some(GaussMarkov {
                sigma_dph: 0.6 * B,
                tau_c_s: TAU_C,
            }),
            ..Extras::default()
        };
        extras.apply(&mut rate, FS, seed).unwrap();
    }
    rate
}

/// The whole-run fit with and without the model uncertainty.
fn fits(rate: &[f64]) -> (FitReport, FitReport) {
    let n_phase = rate.len() + 1;
    let m = averaging_factors(&TauSpec::default(), n_phase, 1.0 / FS).unwrap();
    let curve = oadev_curve(Series::Rate(rate), 1.0 / FS, &m).unwrap();
    let input = FitInput::from_curve(&curve);
    let with = fit_ieee952(&input, &FitParams::default()).unwrap();
    let without = fit_ieee952(
        &input,
        &FitParams {
            model_uncertainty: false,
            ..FitParams::default()
        },
    )
    .unwrap();
    (with, without)
}

fn se(report: &FitReport, t: Term) -> f64 {
    report.std_error.as_ref().unwrap().get(t)
}

#[test]
fn a_correlated_hump_is_found_and_widens_the_b_interval_it_biases() {
    for seed in [3, 17] {
        let (with, without) = fits(&mems(seed, true));
        let alt = with.gauss_markov.expect("an alternative");
        let tc = alt.correlation_time_s;
        assert!(
            tc > TAU_C / 3.0 && tc < TAU_C * 3.0,
            "seed {seed}: Tc {tc} s"
        );
        assert!(alt.akaike_weight > 0.5, "seed {seed}: weight {alt:?}");
        // The centre is the five-term fit's; only the uncertainty grows.
        assert_eq!(
            with.coefficients.get(Term::B),
            without.coefficients.get(Term::B)
        );
        let (b, b0) = (se(&with, Term::B), se(&without, Term::B));
        assert!(b > 1.3 * b0, "seed {seed}: B std_error {b} vs {b0}");
        let [lo, hi] = with.interval_68[&Term::B];
        let [lo0, hi0] = without.interval_68[&Term::B];
        assert!(
            lo < lo0 && hi > hi0,
            "seed {seed}: [{lo}, {hi}] vs [{lo0}, {hi0}]"
        );
    }
}

#[test]
fn without_a_hump_the_standard_errors_barely_move() {
    let mut ratios = Vec::new();
    for seed in [5, 23, 41] {
        let (with, without) = fits(&mems(seed, false));
        for t in [Term::N, Term::B] {
            ratios.push((seed, t, se(&with, t) / se(&without, t)));
        }
    }
    let mut r: Vec<f64> = ratios.iter().map(|(_, _, r)| *r).collect();
    r.sort_by(f64::total_cmp);
    let median = r[r.len() / 2];
    assert!(median < 1.1, "median std_error ratio {median}: {ratios:?}");
    assert!(r.iter().all(|&x| x >= 1.0), "{ratios:?}");
}
