//! Classic GM(1,1) against the plain numpy reference of
//! scripts/reference/grey_fixtures.py (textbook normal equations, eqs. 1-15).

use gyrocast::grey::{ForecastRequest, Model, forecast};
use serde::Deserialize;

#[derive(Deserialize)]
struct Fixtures {
    cases: Vec<Case>,
}

#[derive(Deserialize)]
struct Case {
    name: String,
    series: Vec<f64>,
    holdout: usize,
    horizon: usize,
    a: f64,
    b: f64,
    fitted: Vec<f64>,
    forecast: Vec<f64>,
    c_ratio: f64,
    c_ratio_excl_first: f64,
    p_small_error: f64,
    mape: f64,
    validation: Option<RefValidation>,
}

#[derive(Deserialize)]
struct RefValidation {
    c_ratio: f64,
    p_small_error: f64,
    mape: f64,
}

fn close(got: f64, want: f64, what: &str, case: &str) {
    let tol = 1e-9 * want.abs().max(1.0);
    assert!(
        (got - want).abs() <= tol,
        "{case}: {what}: got {got}, want {want}"
    );
}

fn close_all(got: &[f64], want: &[f64], what: &str, case: &str) {
    assert_eq!(got.len(), want.len(), "{case}: {what} length");
    for (g, w) in got.iter().zip(want) {
        close(*g, *w, what, case);
    }
}

#[test]
fn classic_matches_numpy_reference() {
    let text = include_str!("fixtures/grey/classic.json");
    let fx: Fixtures = serde_json::from_str(text).unwrap();
    assert!(fx.cases.len() >= 30);
    for c in &fx.cases {
        // The fixture fits the training part; the report fits the whole
        // series it is given and validates with a fit to the training part.
        let train = &c.series[..c.series.len() - c.holdout];
        let req = ForecastRequest {
            model: Model::Classic,
            horizon: c.horizon,
            ..Default::default()
        };
        let r = forecast(train, None, &req).unwrap();
        let n = &c.name;
        close(r.a.unwrap(), c.a, "a", n);
        close(r.b.unwrap(), c.b, "b", n);
        close_all(&r.fitted, &c.fitted, "fitted", n);
        close_all(&r.forecast, &c.forecast, "forecast", n);
        close(r.accuracy.c_ratio, c.c_ratio, "C", n);
        close(
            r.accuracy.c_ratio_excl_first,
            c.c_ratio_excl_first,
            "C excl first",
            n,
        );
        close(r.accuracy.p_small_error, c.p_small_error, "P", n);
        close(r.accuracy.mape.unwrap(), c.mape, "MAPE", n);
        let held = forecast(
            &c.series,
            None,
            &ForecastRequest {
                holdout: c.holdout,
                ..req.clone()
            },
        )
        .unwrap();
        match (&held.validation, &c.validation) {
            (None, None) => {}
            (Some(v), Some(w)) => {
                close(v.c_ratio, w.c_ratio, "validation C", n);
                close(v.p_small_error, w.p_small_error, "validation P", n);
                close(v.mape.unwrap(), w.mape, "validation MAPE", n);
                assert_eq!(v.actual, c.series[c.series.len() - c.holdout..]);
            }
            _ => panic!("{n}: validation presence differs"),
        }
    }
}
