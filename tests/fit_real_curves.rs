//! The fit on real Allan curves of six real IMUs (imu_utils' curves of
//! about 2 h static recordings, `tests/fixtures/real-curves`): whatever
//! their short-tau filtering, humps and correlated noise, the fitted curve
//! must follow the measured one between ten samples and a tenth of the
//! record, and what the data cannot resolve must be said so rather than
//! reported.
//!
//! Measured with method version 2 (`cargo test --test fit_real_curves --
//! --nocapture` prints every axis): the largest miss per axis is 3-22 % on
//! 14 of the 18 axes and 28-48 % on the other four (A3 x at 0.026 s, where
//! its output filter bends the curve; gx4 y and z, Xsens y at 700-1400 s).
//! The bounds below guard that; the 25 % at every tau is not met
//! yet.

use std::path::Path;

use gyrocast::allan::greenhall_edf;
use gyrocast::fit::{FitInput, FitParams, Term, fit_ieee952};

const SENSORS: [&str; 6] = ["16448", "A3", "N3", "gx4", "xsens", "BMI160"];

/// Recording length the curves came from, s ("about 2 h").
const RECORDING_S: f64 = 7200.0;

struct Curve {
    tau_s: Vec<f64>,
    adev: [Vec<f64>; 3],
}

fn read(sensor: &str) -> Curve {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/real-curves/imu_utils")
        .join(format!("{sensor}_gyr_adev.csv"));
    let text = std::fs::read_to_string(&path).unwrap();
    let mut tau_s = Vec::new();
    let mut adev: [Vec<f64>; 3] = Default::default();
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        tau_s.push(v[0]);
        for a in 0..3 {
            adev[a].push(v[1 + a]);
        }
    }
    Curve { tau_s, adev }
}

#[test]
fn the_fit_follows_six_real_imus_curves() {
    let mut misses = Vec::new();
    for sensor in SENSORS {
        let curve = read(sensor);
        let rate = 1.0 / curve.tau_s[0];
        let m: Vec<usize> = curve
            .tau_s
            .iter()
            .map(|t| ((t * rate).round() as usize).max(1))
            .collect();
        // imu_utils' longest tau is about a third of the record.
        let n_phase = ((RECORDING_S * rate) as usize).max(3 * m[m.len() - 1]) + 1;
        let edf: Vec<f64> = m
            .iter()
            .map(|&m| greenhall_edf(0, 2, m, n_phase, true, false))
            .collect();
        for axis in 0..3 {
            let adev = &curve.adev[axis];
            let input = FitInput {
                tau_s: &curve.tau_s,
                adev,
                edf: &edf,
                n_phase,
                m: &m,
            };
            let fit = fit_ieee952(&input, &FitParams::default()).unwrap();
            let span = n_phase as f64 / rate;
            let worst = fit
                .fitted_adev
                .iter()
                .zip(adev)
                .zip(&curve.tau_s)
                .filter(|(_, t)| **t >= 10.0 / rate && **t <= span / 10.0)
                .map(|((f, a), t)| ((f / a - 1.0).abs(), *t))
                .fold((0.0, 0.0), |acc, x| if x.0 > acc.0 { x } else { acc });
            println!(
                "{sensor} axis {axis}: worst {:.1} % at {} s, delta {:.3}, N {:.4} B {:.3} K {:.3} unresolved {:?}",
                100.0 * worst.0,
                worst.1,
                fit.discrepancy,
                fit.coefficients.n,
                fit.coefficients.b,
                fit.coefficients.k,
                fit.unresolved.keys().collect::<Vec<_>>()
            );
            assert!(fit.converged, "{sensor} axis {axis}");
            assert!(worst.0 < 0.5, "{sensor} axis {axis}: {worst:?}");
            misses.push(worst.0);
            // N is always resolved on these 2 h curves, with an interval
            // around it; every unresolved term says why.
            let [lo, hi] = fit.interval_68[&Term::N];
            assert!(lo < fit.coefficients.n && fit.coefficients.n < hi);
            for (t, reason) in &fit.unresolved {
                assert!(fit.coefficients.get(*t).is_nan());
                assert!(reason.starts_with(&format!("{} not resolved: ", t.name())));
            }
            // Every real curve departs from the five-term model beyond its
            // scatter: the weights say so.
            assert!(fit.discrepancy > 0.0, "{sensor} axis {axis}");
        }
    }
    misses.sort_by(f64::total_cmp);
    let median = misses[misses.len() / 2];
    assert!(median < 0.2, "median largest miss {median}");
}
