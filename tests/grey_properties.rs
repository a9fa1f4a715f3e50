//! Properties of the grey module: closed-form behaviour on pure exponentials,
//! a -> 0 stability, scaling equivariance, Table 2 grades, the level-ratio
//! shift, residual tails, anomaly repair, rolling windows, the improved
//! model's causal validation, and no panic on hostile input.

use gyrocast::grey::accuracy::posterior_check;
use gyrocast::grey::level_ratio::level_ratio_band;
use gyrocast::grey::preprocess::{apply_breakpoints, repair_outliers};
use gyrocast::grey::residual::{ago_residuals, fit_residual, same_sign_tail_start};
use gyrocast::grey::rolling::{one_step, rolling_forecast};
use gyrocast::grey::{
    BreakpointPolicy, CorrectedGm, ForecastRequest, Gm11, GreyError, ImprovedParams, Model,
    forecast, grade_from_c, grade_from_p, level_ratio_test, minimal_level_ratio_shift,
};
use gyrocast::wavelet::Breakpoint;
use proptest::prelude::*;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// For x0(k) = c e^{-a k} the background-value relation of eq. 4 holds
/// exactly with â = 2 tanh(a/2), b̂ = â c e^{-a}/(1 - e^{-a}); the fit must
/// reproduce these, and the restored series is then exactly geometric with
/// ratio e^{-â} (GM(1,1)'s known bias â - a ≈ -a³/12, not a fitting error).
#[test]
fn pure_exponentials_give_the_closed_form_fit() {
    for &(c, a) in &[
        (3.0, 0.05),
        (120.0, -0.2),
        (0.01, 0.7),
        (7.0, -1.1),
        (2.0, 1e-4),
    ] {
        let x: Vec<f64> = (1..=12).map(|k| c * f64::exp(-a * k as f64)).collect();
        let gm = Gm11::fit(&x).unwrap();
        let r = f64::exp(-a);
        let a_hat = 2.0 * (a / 2.0).tanh();
        let b_hat = a_hat * c * r / (1.0 - r);
        assert!(rel(gm.a, a_hat) < 1e-9, "a: {} vs {a_hat}", gm.a);
        assert!(rel(gm.b, b_hat) < 1e-9, "b: {} vs {b_hat}", gm.b);
        let mut vals = gm.fitted();
        vals.extend(gm.forecast(5).unwrap());
        for w in vals[1..].windows(2) {
            assert!(rel(w[1] / w[0], (-a_hat).exp()) < 1e-12);
        }
        // Restored values in closed form from (â, b̂), eq. 9.
        let amp = (b_hat - a_hat * c * r) * a_hat.exp_m1() / a_hat;
        for (k, f) in vals.iter().enumerate().skip(1) {
            assert!(
                rel(*f, amp * (-a_hat * k as f64).exp()) < 1e-9,
                "k = {}",
                k + 1
            );
        }
    }
}

#[test]
fn constant_series_is_exact_as_a_goes_to_zero() {
    for &v in &[5.0, 1e-9, 3e7] {
        let x = [v; 4];
        let gm = Gm11::fit(&x).unwrap();
        for f in gm.fitted().iter().chain(&gm.forecast(3).unwrap()) {
            assert!(rel(*f, v) < 1e-12, "{f} vs {v}");
        }
        let r = forecast(
            &x,
            None,
            &ForecastRequest {
                horizon: 2,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(r.accuracy.c_ratio, 0.0);
        assert_eq!(r.accuracy.grade, 1);
    }
    // Nearly linear series: a is tiny, the response tends to x0(1) + b (k-1).
    let x: Vec<f64> = (0..10).map(|k| 100.0 + 1e-7 * k as f64).collect();
    let gm = Gm11::fit(&x).unwrap();
    assert!(gm.a.abs() < 1e-8);
    for (f, t) in gm.fitted().iter().zip(&x) {
        assert!((f - t).abs() < 1e-9);
    }
}

#[test]
fn table2_grade_boundaries() {
    assert_eq!(grade_from_c(0.0), 1);
    assert_eq!(grade_from_c(0.3499), 1);
    assert_eq!(grade_from_c(0.35), 2);
    assert_eq!(grade_from_c(0.4999), 2);
    assert_eq!(grade_from_c(0.5), 3);
    assert_eq!(grade_from_c(0.6499), 3);
    assert_eq!(grade_from_c(0.65), 4);
    assert_eq!(grade_from_c(f64::NAN), 4);
    assert_eq!(grade_from_p(1.0), 1);
    assert_eq!(grade_from_p(0.95), 2);
    assert_eq!(grade_from_p(0.80), 3);
    assert_eq!(grade_from_p(0.70), 4);
}

#[test]
fn posterior_check_uses_signed_errors_and_population_std() {
    // e = [1, 1, 1, 1]: constant error -> S2 = 0 (|e| or a biased mean would not give 0).
    let actual = [1.0, 2.0, 3.0, 4.0];
    let pred = [0.0, 1.0, 2.0, 3.0];
    let acc = posterior_check(&actual, &pred).unwrap();
    assert_eq!(acc.s2, 0.0);
    assert!(rel(acc.s1, 1.25f64.sqrt()) < 1e-15);
    // e = [1, -1, 1, -1]: S2 = 1 with 1/n (1/(n-1) would give 1.1547).
    let acc = posterior_check(&actual, &[0.0, 3.0, 2.0, 5.0]).unwrap();
    assert!(rel(acc.s2, 1.0) < 1e-15);
    assert!(rel(acc.c_ratio, 1.0 / 1.25f64.sqrt()) < 1e-15);
    assert!(matches!(
        posterior_check(&actual, &pred[..3]),
        Err(GreyError::LengthMismatch { .. })
    ));
}

#[test]
fn level_ratio_shift_is_minimal() {
    let x = [1.0, 3.0, 2.0, 6.0, 5.0];
    let s = minimal_level_ratio_shift(&x).unwrap();
    assert!(!s.before.passes && s.after.passes && s.shift > 0.0);
    let (lo, hi) = level_ratio_band(x.len());
    assert!(rel(lo, (-2.0f64 / 6.0).exp()) < 1e-15 && rel(hi, (2.0f64 / 6.0).exp()) < 1e-15);
    let less: Vec<f64> = x.iter().map(|v| v + s.shift * (1.0 - 1e-6)).collect();
    assert!(!level_ratio_test(&less).passes);
    // Non-positive data are made positive.
    let s = minimal_level_ratio_shift(&[-2.0, 0.0, 1.0, -1.0]).unwrap();
    assert!(s.after.passes);
    // A passing series is left alone.
    assert_eq!(
        minimal_level_ratio_shift(&[10.0, 10.5, 11.0, 11.2])
            .unwrap()
            .shift,
        0.0
    );
}

#[test]
fn classic_shifts_only_for_positivity() {
    let x = [1.0, 3.0, 2.0, 6.0, 5.0]; // fails the level-ratio test, positive
    let r = forecast(&x, None, &ForecastRequest::default()).unwrap();
    assert!(!r.level_ratio.passes);
    assert_eq!(r.positivity_shift, 0.0);
    let y = [-1.0, 0.5, 0.2, 1.5, 1.0];
    let r = forecast(
        &y,
        None,
        &ForecastRequest {
            horizon: 2,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(r.positivity_shift > 1.0);
    let shifted: Vec<f64> = y.iter().map(|v| v + r.positivity_shift).collect();
    let gm = Gm11::fit(&shifted).unwrap();
    assert!(rel(r.a.unwrap(), gm.a) < 1e-15);
    assert!(((r.forecast[1] + r.positivity_shift) - gm.forecast(2).unwrap()[1]).abs() < 1e-12);
    assert_eq!(r.fitted[0], y[0]);
}

#[test]
fn residual_tail_follows_liu_rule() {
    assert_eq!(
        same_sign_tail_start(&[0.0, 1.0, -1.0, 2.0, 3.0, 1.0, 4.0]),
        3
    );
    assert_eq!(same_sign_tail_start(&[0.0, -1.0, -2.0]), 1);
    assert_eq!(same_sign_tail_start(&[1.0, 0.0]), 2);
    let x = [2.874, 3.278, 3.337, 3.390, 3.679, 3.5, 3.9, 4.1, 4.3, 4.2];
    let gm = Gm11::fit(&x).unwrap();
    let q = ago_residuals(&x, &gm);
    assert!(q[0].abs() < 1e-12, "q(1) = x1(1) - x̂1(1) = 0");
    let start = same_sign_tail_start(&q);
    match fit_residual(&x, &gm, 4) {
        Ok(c) => {
            assert_eq!(c.start_index, start + 1);
            assert_eq!(c.tail_len, x.len() - start);
            assert!(c.tail_len >= 4);
            assert_eq!(c.sign, q[q.len() - 1].signum());
            assert_eq!(c.correction(c.start_index), 0.0);
        }
        Err(_) => assert!(x.len() - start < 4),
    }
}

#[test]
fn residual_correction_follows_the_tail_model() {
    // A pure exponential: the GM bias (â = 2 tanh(a/2)) gives one-signed AGO residuals.
    let x: Vec<f64> = (0..16).map(|k| 5.0 * (0.08 * k as f64).exp()).collect();
    let fit = CorrectedGm::fit(&x, Some(4)).unwrap();
    let c = fit
        .correction
        .clone()
        .expect("a same-sign tail of >= 4 points");
    let q = ago_residuals(&x, &fit.gm);
    let tail: Vec<f64> = q[c.start_index - 1..].iter().map(|v| v.abs()).collect();
    let tail_gm = Gm11::fit(&tail).unwrap();
    assert!(rel(c.a_prime, tail_gm.a) < 1e-15 && rel(c.b_prime, tail_gm.b) < 1e-15);
    for k in 1..=x.len() + 3 {
        let want = if k <= c.start_index {
            0.0
        } else {
            c.sign * (tail_gm.value(k - c.start_index + 1) - tail_gm.value(k - c.start_index))
        };
        assert!(
            (fit.value(k) - fit.gm.value(k) - want).abs() < 1e-12,
            "k = {k}"
        );
    }
    // Corrections telescope: x̂(1) at n moves by the fitted change of q since i.
    let total: f64 = (1..=x.len()).map(|k| fit.value(k) - fit.gm.value(k)).sum();
    let fitted_change = c.sign * (tail_gm.value(c.tail_len) - tail_gm.value(1));
    assert!((total - fitted_change).abs() < 1e-12);
    // And it follows the actual change of the residual over the tail.
    let actual_change = q[x.len() - 1] - q[c.start_index - 1];
    assert!((total - actual_change).abs() < 0.2 * actual_change.abs());
    // The correction reduces the in-sample error on the tail.
    let sse = |f: &dyn Fn(usize) -> f64| -> f64 {
        (c.start_index + 1..=x.len())
            .map(|k| (x[k - 1] - f(k)).powi(2))
            .sum()
    };
    let (with, base) = (sse(&|k| fit.value(k)), sse(&|k| fit.gm.value(k)));
    assert!(with < base, "corrected SSE {with} vs {base}");
    let without = CorrectedGm::fit(&x, None).unwrap();
    assert!(without.correction.is_none());
}

#[test]
fn outliers_are_interpolated_and_breaks_aligned() {
    let x = [1.0, 2.0, 50.0, 4.0, 5.0, -9.0];
    assert_eq!(
        repair_outliers(&x, &[2, 5, 99]),
        vec![1.0, 2.0, 3.0, 4.0, 5.0, 5.0]
    );
    let y = [1.0, 1.0, 1.0, 5.0, 5.0, 5.0];
    let bp = [Breakpoint {
        index: 3,
        step: 4.0,
    }];
    let al = apply_breakpoints(&y, &bp, BreakpointPolicy::Align);
    assert_eq!(al.series, vec![5.0; 6]);
    assert_eq!(al.start, 0);
    let tr = apply_breakpoints(&y, &bp, BreakpointPolicy::Truncate);
    assert_eq!(tr.series, vec![5.0; 3]);
    assert_eq!(tr.start, 3);
}

#[test]
fn rolling_windows_do_not_drift() {
    let y: Vec<f64> = (1..=20)
        .map(|k| 10.0 + (k as f64 * 0.7).sin() + 0.1 * k as f64)
        .collect();
    let w = 6;
    for j in w..y.len() {
        let gm = Gm11::fit(&y[j - w..j]).unwrap();
        assert!(rel(one_step(&y[..j], w, None).unwrap(), gm.value(w + 1)) < 1e-14);
    }
    // Forecast: feed predictions back, window slides by one each step.
    let fc = rolling_forecast(&y, w, 3, None).unwrap();
    let mut buf = y[y.len() - w..].to_vec();
    for v in &fc {
        let gm = Gm11::fit(&buf).unwrap();
        assert!(rel(*v, gm.value(w + 1)) < 1e-14);
        buf.remove(0);
        buf.push(*v);
    }
}

fn drift_series(n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            2.0 * (0.004 * k as f64).exp() * (1.0 + 0.03 * ((k * 7919 % 97) as f64 / 48.0 - 1.0))
        })
        .collect()
}

#[test]
fn improved_validation_is_causal_and_graded() {
    let x = drift_series(40);
    let req = ForecastRequest {
        model: Model::Improved,
        horizon: 3,
        holdout: 8,
        ..Default::default()
    };
    let r = forecast(&x, None, &req).unwrap();
    assert_eq!(r.fitted.len(), 40);
    assert_eq!(r.forecast.len(), 3);
    let v = r.validation.as_ref().unwrap();
    assert_eq!(v.grade, grade_from_c(v.c_ratio));
    assert_eq!(v.grade_p, grade_from_p(v.p_small_error));
    assert_eq!(v.actual, x[32..]);
    let vs = r.validation_smoothed.as_ref().unwrap();
    assert_eq!(vs.predicted, v.predicted);
    assert_eq!(serde_json::to_value(vs).unwrap()["against"], "smoothed");
    // The holdout predictions are the training part's forecast.
    let train = forecast(
        &x[..32],
        None,
        &ForecastRequest {
            horizon: 8,
            holdout: 0,
            ..req.clone()
        },
    )
    .unwrap();
    assert_eq!(v.predicted, train.forecast);
    // They are made without the holdout: changing a held-out value
    // changes none of them.
    let mut y = x.clone();
    y[36] *= 1.5;
    let r2 = forecast(&y, None, &req).unwrap();
    assert_eq!(v.predicted, r2.validation.unwrap().predicted);
    assert_ne!(r.forecast, r2.forecast);
    let d = r.improved.as_ref().unwrap();
    assert_eq!(d.window, 40);
    assert_eq!(d.shift_constant, d.processed.level_ratio.shift);
    assert!(d.processed.level_ratio.after.passes);
}

#[test]
fn improved_rolling_fit_uses_fixed_windows() {
    let x = drift_series(30);
    let w = 10;
    let req = ForecastRequest {
        model: Model::Improved,
        horizon: 2,
        holdout: 4,
        improved: ImprovedParams {
            window: Some(w),
            ..Default::default()
        },
        ..Default::default()
    };
    let r = forecast(&x, None, &req).unwrap();
    assert_eq!(r.fitted.len(), 30);
    assert_eq!(r.improved.as_ref().unwrap().window, w);
    // Point j >= w depends on x[j-w..j] only: changing x[0] moves the
    // first-window values but none from w + 1 on (1 %: too small to be
    // taken for an outlier and repaired away).
    let mut y = x.clone();
    y[0] *= 1.01;
    let s = forecast(&y, None, &req).unwrap();
    assert_ne!(r.fitted[1], s.fitted[1]);
    assert_eq!(r.fitted[w + 1..], s.fitted[w + 1..]);
    assert_eq!(r.forecast, s.forecast);
    assert_eq!(
        r.validation.unwrap().predicted,
        s.validation.unwrap().predicted
    );
}

#[test]
fn errors_name_the_parameter() {
    let x = drift_series(10);
    let e = |req: ForecastRequest, s: &[f64]| forecast(s, None, &req).unwrap_err().to_string();
    assert!(
        e(
            ForecastRequest {
                holdout: 10,
                ..Default::default()
            },
            &x
        )
        .starts_with("holdout")
    );
    assert!(
        e(
            ForecastRequest {
                holdout: 7,
                ..Default::default()
            },
            &x
        )
        .starts_with("holdout")
    );
    assert!(
        e(
            ForecastRequest {
                holdout: 1,
                ..Default::default()
            },
            &x
        )
        .starts_with("holdout")
    );
    assert!(
        e(
            ForecastRequest {
                horizon: 10_001,
                ..Default::default()
            },
            &x
        )
        .starts_with("horizon")
    );
    assert!(e(ForecastRequest::default(), &x[..3]).starts_with("series"));
    assert!(e(ForecastRequest::default(), &[1.0, f64::NAN, 2.0, 3.0]).starts_with("series"));
    let mut p = ImprovedParams {
        window: Some(3),
        ..Default::default()
    };
    let imp = |p: &ImprovedParams| ForecastRequest {
        model: Model::Improved,
        improved: p.clone(),
        ..Default::default()
    };
    assert!(e(imp(&p), &x).starts_with("window"));
    p.window = None;
    p.residual_min_tail = 2;
    assert!(e(imp(&p), &x).starts_with("residual_min_tail"));
    // Overflowing magnitudes give a typed error, not a panic or a NaN fit.
    assert!(matches!(
        Gm11::fit(&[1.0, 1.0, 1e150, 1e300]),
        Err(GreyError::Degenerate { .. })
    ));
    assert!("improved".parse::<Model>().is_ok() && "x".parse::<Model>().is_err());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn scaling_is_equivariant(
        x in prop::collection::vec(1.0f64..100.0, 5..20),
        lambda in 1e-3f64..1e3,
    ) {
        let req = ForecastRequest { horizon: 3, holdout: 2, ..Default::default() };
        let Ok(r) = forecast(&x, None, &req) else { return Ok(()) };
        let y: Vec<f64> = x.iter().map(|v| v * lambda).collect();
        let s = forecast(&y, None, &req).unwrap();
        let (ra, sa) = (r.a.unwrap(), s.a.unwrap());
        prop_assert!((ra - sa).abs() <= 1e-9 * ra.abs().max(1e-6));
        prop_assert!(rel(s.b.unwrap(), r.b.unwrap() * lambda) < 1e-9);
        for (p, q) in r.fitted.iter().chain(&r.forecast).zip(s.fitted.iter().chain(&s.forecast)) {
            prop_assert!(rel(*q, p * lambda) < 1e-9);
        }
        prop_assert!((r.accuracy.c_ratio - s.accuracy.c_ratio).abs() < 1e-9);
    }

    #[test]
    fn grades_follow_table2(
        x in prop::collection::vec(0.5f64..50.0, 6..25),
        improved in any::<bool>(),
    ) {
        let req = ForecastRequest {
            model: if improved { Model::Improved } else { Model::Classic },
            horizon: 2,
            holdout: 2,
            ..Default::default()
        };
        if let Ok(r) = forecast(&x, None, &req) {
            prop_assert_eq!(r.accuracy.grade, grade_from_c(r.accuracy.c_ratio));
            prop_assert_eq!(r.accuracy.grade_p, grade_from_p(r.accuracy.p_small_error));
            let v = r.validation.unwrap();
            prop_assert_eq!(v.grade, grade_from_c(v.c_ratio));
            prop_assert_eq!(r.validation_smoothed.is_some(), improved);
        }
    }

    #[test]
    fn hostile_input_never_panics(
        x in prop::collection::vec(prop_oneof![
            Just(0.0), Just(-1.0), Just(f64::NAN), Just(f64::INFINITY), Just(1e300), Just(1e-300),
            -1e6f64..1e6, 0.0f64..10.0,
        ], 0..30),
        holdout in 0usize..12,
        horizon in prop_oneof![0usize..20, Just(10_000usize), Just(20_000usize)],
        window in prop::option::of(0usize..30),
        improved in any::<bool>(),
        truncate in any::<bool>(),
    ) {
        let req = ForecastRequest {
            model: if improved { Model::Improved } else { Model::Classic },
            horizon,
            holdout,
            improved: ImprovedParams {
                window,
                breakpoints: if truncate { BreakpointPolicy::Truncate } else { BreakpointPolicy::Align },
                ..Default::default()
            },
            ..Default::default()
        };
        if let Ok(r) = forecast(&x, None, &req) {
            prop_assert_eq!(r.fitted.len(), x.len());
            prop_assert_eq!(r.forecast.len(), horizon);
            prop_assert!(r.fitted.iter().chain(&r.forecast).all(|v| v.is_finite()));
            prop_assert!(r.a.is_some_and(|a| a.abs() < 2.0));
            prop_assert!(serde_json::to_string(&r).is_ok());
        }
    }
}
