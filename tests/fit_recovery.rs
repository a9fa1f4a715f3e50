//! The IEEE 952 fit recovers known coefficients: exactly from noise-free
//! model curves, within sampling error from simulated data, and more
//! accurately than the allan-variance 1.0 anchor on curves made by an
//! independent generator and OADEV (allantools; fixture from
//! scripts/reference/fit_fixtures.py).

use gyrocast::allan::{Series, TauSpec, averaging_factors, greenhall_edf, oadev_curve};
use gyrocast::fit::flicker_shape::FlickerShape;
use gyrocast::fit::{
    Coefficients, FitError, FitInput, FitParams, Term, Weighting, fit_ieee952, model, read_off,
};
use gyrocast::simulate::{DriftSpec, NoiseSpec, simulate_rate_dph};
use serde::Deserialize;

fn white_fm_edf(m: &[usize], n_phase: usize) -> Vec<f64> {
    m.iter()
        .map(|&m| greenhall_edf(0, 2, m, n_phase, true, false))
        .collect()
}

/// A noise-free curve of the model the fit uses: IEEE 952 with the B
/// part at m <= 10 as `fit::flicker_shape` defines it.
fn exact_curve(c: &Coefficients, fs: f64, n_phase: usize) -> (Vec<usize>, Vec<f64>, Vec<f64>) {
    let m = averaging_factors(&TauSpec::PerDecade(10), n_phase, 1.0).expect("grid");
    let tau: Vec<f64> = m.iter().map(|&m| m as f64 / fs).collect();
    let shape = FlickerShape::new(&m);
    let x = model::squared_internal(c);
    let adev = tau
        .iter()
        .enumerate()
        .map(|(i, &t)| {
            let mut parts = model::contributions(&x, t);
            parts[Term::B.index()] *= shape.factor(i);
            parts.iter().sum::<f64>().sqrt()
        })
        .collect();
    (m, tau, adev)
}

#[test]
fn noise_free_curve_is_recovered_exactly() {
    let c = Coefficients {
        q: 0.3,
        n: 0.15,
        b: 2.5,
        k: 4.0,
        r: 100.0,
    };
    let n_phase = 500_001;
    let (m, tau, adev) = exact_curve(&c, 100.0, n_phase);
    let edf = white_fm_edf(&m, n_phase);
    let input = FitInput {
        tau_s: &tau,
        adev: &adev,
        edf: &edf,
        n_phase,
        m: &m,
    };
    for weighting in [
        Weighting::Measured,
        Weighting::InputEdf,
        Weighting::ModelEdf,
    ] {
        let params = FitParams {
            weighting,
            ..FitParams::default()
        };
        let report = fit_ieee952(&input, &params).unwrap();
        assert!(report.converged, "{weighting:?}");
        // The fitted model is exact in every term ...
        let model = gyrocast::fit::model::from_squared_internal(&report.model_x);
        for t in Term::ALL {
            let (got, want) = (model.get(t), c.get(t));
            assert!(
                (got / want - 1.0).abs() < 1e-6,
                "{weighting:?} {}: {got} vs {want}",
                t.name()
            );
            // ... and a reported coefficient is either that value or, when
            // the stated scatter does not resolve it, null with a reason.
            let reported = report.coefficients.get(t);
            if reported.is_nan() {
                assert!(
                    report.unresolved.contains_key(&t),
                    "{weighting:?} {t:?}: {:?}",
                    report.unresolved
                );
            } else {
                assert!((reported / want - 1.0).abs() < 1e-6);
            }
        }
        assert!(report.relative_residual_rms < 1e-9);
    }
}

#[test]
fn absent_terms_come_out_zero_and_masked_terms_stay_zero() {
    let c = Coefficients {
        q: 0.0,
        n: 0.2,
        b: 1.0,
        k: 0.0,
        r: 0.0,
    };
    let n_phase = 100_001;
    let (m, tau, adev) = exact_curve(&c, 50.0, n_phase);
    let edf = white_fm_edf(&m, n_phase);
    let input = FitInput {
        tau_s: &tau,
        adev: &adev,
        edf: &edf,
        n_phase,
        m: &m,
    };
    let report = fit_ieee952(&input, &FitParams::default()).unwrap();
    assert!((report.coefficients.n / 0.2 - 1.0).abs() < 1e-6);
    // Absent terms are not resolved: null (NaN), with the reason, never 0.
    assert!(report.coefficients.q.is_nan() && report.coefficients.k.is_nan());
    for t in [Term::Q, Term::K] {
        let reason = &report.unresolved[&t];
        assert!(
            reason.starts_with(&format!("{} not resolved: ", t.name())),
            "{reason}"
        );
    }
    assert!(!report.unresolved.contains_key(&Term::N));
    let se = report.std_error.unwrap();
    assert!(se.n > 0.0 && se.n.is_finite());
    assert!(se.q.is_nan() && se.k.is_nan());
    let [lo, hi] = report.interval_68[&Term::N];
    assert!(lo < 0.2 && 0.2 < hi, "{lo} {hi}");
    let params = FitParams {
        terms: [false, true, false, false, false],
        ..FitParams::default()
    };
    let only_n = fit_ieee952(&input, &params).unwrap();
    // A term not asked for is not reported, and needs no reason.
    assert!(only_n.coefficients.b.is_nan());
    assert!(only_n.unresolved.is_empty(), "{:?}", only_n.unresolved);
    assert!(only_n.coefficients.n > 0.2);
}

#[test]
fn simulated_gyro_is_recovered() {
    // 1 h at 100 Hz of a MEMS-like gyro: N, B and K all visible.
    let truth = Coefficients {
        q: 0.0,
        n: 0.1,
        b: 2.0,
        k: 8.0,
        r: 0.0,
    };
    let spec = NoiseSpec {
        coefficients: truth,
        drift: DriftSpec::default(),
    };
    let fs = 100.0;
    let mut err = [0.0f64; 3];
    let seeds = 3;
    for seed in 0..seeds {
        let rate = simulate_rate_dph(&spec, fs, 360_000, seed).unwrap();
        let grid = averaging_factors(&TauSpec::PerDecade(10), rate.len() + 1, 1.0).expect("grid");
        let curve = oadev_curve(Series::Rate(&rate), 1.0 / fs, &grid).expect("curve");
        let input = FitInput {
            tau_s: &curve.tau_s,
            adev: &curve.adev,
            edf: &curve.edf,
            n_phase: curve.n_phase,
            m: &curve.m,
        };
        let fit = fit_ieee952(&input, &FitParams::default())
            .unwrap()
            .coefficients;
        for (e, t) in err.iter_mut().zip([Term::N, Term::B, Term::K]) {
            *e = e.max((fit.get(t) / truth.get(t) - 1.0).abs());
        }
    }
    assert!(err[0] < 0.02, "N error {}", err[0]);
    assert!(err[1] < 0.3, "B error {}", err[1]);
    assert!(err[2] < 0.6, "K error {}", err[2]);
}

#[derive(Deserialize)]
struct Case {
    n_phase: usize,
    m: Vec<usize>,
    tau_s: Vec<f64>,
    adev: Vec<f64>,
    truth: Coefficients,
    anchor: AnchorEstimate,
}

#[derive(Deserialize)]
#[allow(non_snake_case)]
struct AnchorEstimate {
    N: f64,
    B: f64,
    K: f64,
}

#[derive(Deserialize)]
struct Fixture {
    cases: Vec<Case>,
}

#[test]
fn beats_the_anchor_on_independent_curves() {
    let fixture: Fixture =
        serde_json::from_str(include_str!("fixtures/fit/recovery.json")).expect("fixture parses");
    assert!(fixture.cases.len() >= 10);
    // Over the cases where gyrocast resolves the term (an unresolved term is
    // null, not a number to score), against the anchor on the same cases;
    // most cases must be resolved.
    let mut ours = [0.0f64; 3];
    let mut anchor = [0.0f64; 3];
    let mut resolved = [0usize; 3];
    for case in &fixture.cases {
        let edf = white_fm_edf(&case.m, case.n_phase);
        let input = FitInput {
            tau_s: &case.tau_s,
            adev: &case.adev,
            edf: &edf,
            n_phase: case.n_phase,
            m: &case.m,
        };
        let fit = fit_ieee952(&input, &FitParams::default())
            .unwrap()
            .coefficients;
        let a = [case.anchor.N, case.anchor.B, case.anchor.K];
        for (k, t) in [Term::N, Term::B, Term::K].into_iter().enumerate() {
            let truth = case.truth.get(t);
            if fit.get(t).is_nan() {
                continue;
            }
            resolved[k] += 1;
            ours[k] += (fit.get(t) / truth - 1.0).powi(2);
            anchor[k] += (a[k] / truth - 1.0).powi(2);
        }
    }
    // The acceptance ratios of RMS relative error (N 0.5, B 0.8, K 1.1).
    for (k, limit) in [0.5, 0.8, 1.1].into_iter().enumerate() {
        assert!(
            2 * resolved[k] >= fixture.cases.len(),
            "term {k}: resolved in {} of {} cases",
            resolved[k],
            fixture.cases.len()
        );
        let ratio = (ours[k] / anchor[k]).sqrt();
        println!(
            "term {k}: RMS error ratio to the anchor {ratio:.3} over {} of {} cases",
            resolved[k],
            fixture.cases.len()
        );
        assert!(ratio <= limit, "term {k}: ratio {ratio} > {limit}");
    }
}

#[test]
fn read_off_of_model_curves() {
    let n_only = Coefficients {
        n: 0.1,
        ..Coefficients::default()
    };
    let tau: Vec<f64> = (0..40)
        .map(|k| 10f64.powf(-1.0 + k as f64 / 10.0))
        .collect();
    let adev: Vec<f64> = tau.iter().map(|&t| model::adev(&n_only, t)).collect();
    let r = read_off(&tau, &adev);
    assert!((r.n_at_1s.unwrap() - 0.1).abs() < 1e-12);
    assert!((r.n_tangent.unwrap() - 0.1).abs() < 1e-12);
    assert!(r.k_tangent.is_none(), "a falling curve has no +1/2 part");
    // N + B + K: tangent lines touch from below, so they bound the truth.
    let c = Coefficients {
        q: 0.0,
        n: 0.1,
        b: 1.0,
        k: 5.0,
        r: 0.0,
    };
    let adev: Vec<f64> = tau.iter().map(|&t| model::adev(&c, t)).collect();
    let r = read_off(&tau, &adev);
    let (n, k) = (r.n_tangent.unwrap(), r.k_tangent.unwrap());
    assert!((0.1..0.11).contains(&n), "N tangent {n}");
    assert!((5.0..7.0).contains(&k), "K tangent {k}");
    let b = r.b_flat_min.unwrap();
    assert!(b > 1.0 && b < 2.0, "B read-off {b}");
    // The curve does not reach tau = 3 s when it stops at 2 s.
    let short: Vec<f64> = tau.iter().copied().filter(|&t| t <= 2.0).collect();
    assert!(read_off(&short, &adev[..short.len()]).k_at_3s.is_none());
}

#[test]
fn rejects_bad_input() {
    let tau = [1.0, 2.0, 4.0, 8.0, 16.0];
    let adev = [1.0, 0.8, 0.7, 0.8, 1.0];
    let edf = [100.0, 50.0, 20.0, 8.0, 3.0];
    let m = [1, 2, 4, 8, 16];
    let params = FitParams::default();
    let err = fit_ieee952(
        &FitInput {
            tau_s: &tau,
            adev: &adev[..4],
            edf: &edf,
            n_phase: 40,
            m: &m,
        },
        &params,
    )
    .unwrap_err();
    assert_eq!(
        err,
        FitError::LengthMismatch {
            name: "adev",
            got: 4,
            expected: 5
        }
    );
    let bad = [1.0, 0.8, f64::NAN, 0.8, 1.0];
    assert!(matches!(
        fit_ieee952(
            &FitInput {
                tau_s: &tau,
                adev: &bad,
                edf: &edf,
                n_phase: 40,
                m: &m
            },
            &params
        ),
        Err(FitError::InvalidValue {
            name: "adev",
            index: 2,
            ..
        })
    ));
    let unsorted = [1.0, 2.0, 2.0, 8.0, 16.0];
    assert_eq!(
        fit_ieee952(
            &FitInput {
                tau_s: &unsorted,
                adev: &adev,
                edf: &edf,
                n_phase: 40,
                m: &m
            },
            &params
        )
        .unwrap_err(),
        FitError::TauNotIncreasing(2)
    );
    let input = FitInput {
        tau_s: &tau[..3],
        adev: &adev[..3],
        edf: &edf[..3],
        n_phase: 40,
        m: &m[..3],
    };
    assert_eq!(
        fit_ieee952(&input, &params).unwrap_err(),
        FitError::TooFewPoints {
            points: 3,
            terms: 5
        }
    );
    let none = FitParams {
        terms: [false; 5],
        ..params
    };
    assert!(matches!(
        fit_ieee952(
            &FitInput {
                tau_s: &tau,
                adev: &adev,
                edf: &edf,
                n_phase: 40,
                m: &m
            },
            &none
        ),
        Err(FitError::InvalidParams(_))
    ));
}
