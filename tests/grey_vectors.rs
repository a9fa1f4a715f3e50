//! Published GM(1,1) test vectors (ANCHORS.md, grey-model table).

use gyrocast::grey::{ForecastRequest, Gm11, Model, forecast};

struct Vector {
    series: &'static [f64],
    a: f64,
    b: f64,
    fitted: &'static [f64],
    next: f64,
    c: f64,
    p: f64,
    c_excl_first: f64,
}

const VECTORS: [Vector; 2] = [
    // Deng / Liu textbook.
    Vector {
        series: &[2.874, 3.278, 3.337, 3.390, 3.679],
        a: -0.0372044,
        b: 3.06536,
        fitted: &[2.874, 3.23204, 3.35455, 3.48170, 3.61368],
        next: 3.75066,
        c: 0.212472,
        p: 1.0,
        c_excl_first: 0.398565,
    },
    // Si Shoukui textbook.
    Vector {
        series: &[71.1, 72.4, 72.4, 72.1, 71.4, 72.0, 71.6],
        a: 0.00234379,
        b: 72.6573,
        fitted: &[71.1, 72.4057, 72.2362, 72.0671, 71.8984, 71.7301, 71.5622],
        next: 71.3946,
        c: 0.480740,
        p: 0.857143,
        c_excl_first: 0.642895,
    },
];

/// Agreement with a value printed to 6 significant digits.
fn close(got: f64, want: f64, what: &str) {
    let tol = 2e-6 * want.abs().max(1e-300);
    assert!((got - want).abs() <= tol, "{what}: got {got}, want {want}");
}

#[test]
fn gm11_matches_textbook_vectors() {
    for v in &VECTORS {
        let gm = Gm11::fit(v.series).unwrap();
        close(gm.a, v.a, "a");
        close(gm.b, v.b, "b");
        for (g, w) in gm.fitted().iter().zip(v.fitted) {
            close(*g, *w, "fitted");
        }
        close(gm.forecast(1).unwrap()[0], v.next, "next");
    }
}

#[test]
fn report_matches_textbook_vectors() {
    for v in &VECTORS {
        let req = ForecastRequest {
            model: Model::Classic,
            horizon: 1,
            ..Default::default()
        };
        let r = forecast(v.series, None, &req).unwrap();
        close(r.a.unwrap(), v.a, "a");
        close(r.b.unwrap(), v.b, "b");
        assert_eq!(r.fitted.len(), v.series.len());
        assert_eq!(r.fitted[0], v.series[0]);
        for (g, w) in r.fitted.iter().zip(v.fitted) {
            close(*g, *w, "fitted");
        }
        close(r.forecast[0], v.next, "next");
        close(r.accuracy.c_ratio, v.c, "C");
        close(r.accuracy.p_small_error, v.p, "P");
        close(
            r.accuracy.c_ratio_excl_first,
            v.c_excl_first,
            "C over k = 2..n",
        );
        assert_eq!(r.positivity_shift, 0.0);
        assert!(r.validation.is_none());
    }
}

#[test]
fn report_json_has_the_documented_keys() {
    let req = ForecastRequest {
        model: Model::Classic,
        horizon: 2,
        holdout: 2,
        ..Default::default()
    };
    let r = forecast(VECTORS[1].series, None, &req).unwrap();
    let j = serde_json::to_value(&r).unwrap();
    for key in [
        "model",
        "a",
        "b",
        "fitted",
        "forecast",
        "c_ratio",
        "c_ratio_excl_first",
        "p_small_error",
        "grade",
        "grade_p",
        "validation",
    ] {
        assert!(j.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(j["model"], "classic");
    let val = &j["validation"];
    for key in ["c_ratio", "p_small_error", "grade", "mape", "against"] {
        assert!(val.get(key).is_some(), "missing validation key {key}");
    }
    assert_eq!(val["against"], "raw");
    assert_eq!(val["predicted"].as_array().unwrap().len(), 2);
    assert_eq!(j["fitted"].as_array().unwrap().len(), 7);
    assert_eq!(j["forecast"].as_array().unwrap().len(), 2);
}
