//! Plausible confidence bands for the printed whole-run curve of a gyro.
//!
//! The curve's noise type at each tau comes from the data (lag-1
//! autocorrelation, or the B1 ratio with fewer than 30 averaged points,
//! as Stable32 does it). At the longest taus a handful of points can pass
//! for any type, and the type sets the EDF: flicker or white phase noise
//! has ten times the EDF of the gyro noise actually there (the band at
//! tau = 502 s of a 30 min run shrank to +/-8 %), and white FM named where
//! rate random walk holds most of the AVAR has 1.7 times its EDF (8.6
//! against 5.2 at 1000 s of a 2 h, 100 Hz MEMS run;
//! scripts/reference/band_coverage.py). Where there are too few points for
//! the lag-1 method ([`MIN_LAG1_POINTS`]), the named type is kept only when
//! a term of the fitted IEEE 952 model with that type has a real share
//! ([`PLAUSIBLE_SHARE`]) of the AVAR at that tau (only Q is white PM; no
//! gyro term is flicker PM); otherwise the model's dominant term sets the
//! type, and with it the EDF and the band. Types the model supports
//! stand, as do all types with enough points for the lag-1 method: they
//! are what Stable32 reports. [`NoiseTypes::Data`] keeps every type the
//! data name, as Stable32 does; with it the CLI reproduces Stable32's
//! tables (tests/cli.rs).

use std::str::FromStr;

use serde::Serialize;

use crate::allan::{AllanCurve, CONFIDENCE_68, MIN_LAG1_POINTS, chi2_bounds, greenhall_edf};
use crate::fit::weighting::alpha;
use crate::fit::{Term, model};

/// Share of the model AVAR at a tau that makes a noise type plausible
/// there.
pub const PLAUSIBLE_SHARE: f64 = 0.2;

/// Where the noise type of each tau's band comes from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NoiseTypes {
    /// The data's type where enough points identify it, else the type the
    /// fitted model supports ([`restrict_to_model`]).
    #[default]
    Model,
    /// The data's type at every tau, as Stable32 reports it.
    Data,
}

/// A noise-type rule other than `model` or `data`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("noise types '{given}': expected 'model' or 'data'")]
pub struct UnknownNoiseTypes {
    pub given: String,
}

impl FromStr for NoiseTypes {
    type Err = UnknownNoiseTypes;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "model" => Ok(NoiseTypes::Model),
            "data" => Ok(NoiseTypes::Data),
            _ => Err(UnknownNoiseTypes {
                given: s.to_string(),
            }),
        }
    }
}

/// Re-derives the noise type, EDF and bounds at each tau where too few
/// points named a noise type that the fitted model `x` (squared internal
/// coefficients) does not support. Returns how many taus changed.
pub(super) fn restrict_to_model(curve: &mut AllanCurve, x: &[f64; 5]) -> usize {
    let mut changed = 0;
    for i in 0..curve.tau_s.len() {
        let enough_points = curve.n_phase.saturating_sub(1) / curve.m[i].max(1) >= MIN_LAG1_POINTS;
        if enough_points {
            continue;
        }
        let tau = curve.tau_s[i];
        let parts = Term::ALL.map(|t| x[t.index()] * model::basis(t, tau));
        let total: f64 = parts.iter().sum();
        if !(total.is_finite() && total > 0.0) {
            continue;
        }
        let plausible = Term::ALL
            .into_iter()
            .any(|t| alpha(t) == curve.alpha[i] && parts[t.index()] >= PLAUSIBLE_SHARE * total);
        if plausible {
            continue;
        }
        let Some(dominant) = Term::ALL
            .into_iter()
            .max_by(|a, b| parts[a.index()].total_cmp(&parts[b.index()]))
        else {
            continue;
        };
        let a = alpha(dominant);
        let edf = greenhall_edf(a, 2, curve.m[i], curve.n_phase, true, false);
        let (lo, hi) = chi2_bounds(curve.adev[i], edf, CONFIDENCE_68);
        curve.alpha[i] = a;
        curve.edf[i] = edf;
        curve.adev_lo[i] = lo;
        curve.adev_hi[i] = hi;
        changed += 1;
    }
    changed
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::Coefficients;

    /// A one-point curve whose band has the EDF of noise type `alpha`, as
    /// the data's identification would leave it.
    fn one_point(tau: f64, m: usize, n_phase: usize, dev: f64, alpha: i32) -> AllanCurve {
        let edf = greenhall_edf(alpha, 2, m, n_phase, true, false);
        let (lo, hi) = chi2_bounds(dev, edf, CONFIDENCE_68);
        AllanCurve {
            tau_s: vec![tau],
            m: vec![m],
            adev: vec![dev],
            adev_lo: vec![lo],
            adev_hi: vec![hi],
            n_terms: vec![1],
            alpha: vec![alpha],
            edf: vec![edf],
            n_phase,
        }
    }

    #[test]
    fn flicker_phase_at_long_tau_gives_way_to_the_dominant_rate_random_walk() {
        // N and K only: at 500 s of a 1800 s run K dominates.
        let n_phase = 900_001;
        let tau0 = 0.002;
        let m = 250_000;
        let mut x = [0.0; 5];
        x[Term::N.index()] = (0.005_f64 * 60.0).powi(2);
        x[Term::K.index()] = (5.0_f64 / 60.0).powi(2);
        let tau = m as f64 * tau0;
        let dev = (x[1] * model::basis(Term::N, tau) + x[3] * model::basis(Term::K, tau)).sqrt();
        let alpha_fpm = 1;
        let mut curve = one_point(tau, m, n_phase, dev, alpha_fpm);
        let (edf_fpm, lo, hi) = (curve.edf[0], curve.adev_lo[0], curve.adev_hi[0]);
        assert_eq!(restrict_to_model(&mut curve, &x), 1);
        assert_eq!(curve.alpha, [alpha(Term::K)]);
        assert!(
            curve.edf[0] < edf_fpm / 5.0,
            "{} vs {edf_fpm}",
            curve.edf[0]
        );
        assert!(curve.adev_hi[0] - curve.adev_lo[0] > 3.0 * (hi - lo));
        // A type the model supports is kept.
        assert_eq!(restrict_to_model(&mut curve, &x), 0);
    }

    #[test]
    fn white_fm_named_where_rate_random_walk_dominates_gives_way_to_it() {
        // 2 h at 100 Hz, MEMS-like N 2.4 deg/sqrt(h), B 35 deg/h and
        // K 90 deg/h/sqrt(h): at 1000 s K holds most of the AVAR, yet 7
        // averaged points may pass for white FM.
        let n_phase = 720_001;
        let m = 100_000;
        let tau = 1000.0;
        let c = Coefficients::from_array([0.0, 2.4, 35.0, 90.0, 0.0]);
        let x = model::squared_internal(&c);
        let parts = Term::ALL.map(|t| x[t.index()] * model::basis(t, tau));
        let total: f64 = parts.iter().sum();
        assert!(parts[Term::K.index()] > 0.5 * total);
        assert!(parts[Term::N.index()] < PLAUSIBLE_SHARE * total);
        let mut curve = one_point(tau, m, n_phase, total.sqrt(), 0);
        let (edf_wfm, lo, hi) = (curve.edf[0], curve.adev_lo[0], curve.adev_hi[0]);
        assert_eq!(restrict_to_model(&mut curve, &x), 1);
        assert_eq!(curve.alpha, [alpha(Term::K)]);
        let edf_rwfm = greenhall_edf(-2, 2, m, n_phase, true, false);
        assert_eq!(curve.edf, [edf_rwfm]);
        assert!(edf_rwfm < 0.75 * edf_wfm, "{edf_rwfm} vs {edf_wfm}");
        assert!(curve.adev_hi[0] - curve.adev_lo[0] > 1.2 * (hi - lo));

        // Flicker FM, which B supports at a real share, stands.
        let share_b = parts[Term::B.index()] / total;
        assert!(share_b >= PLAUSIBLE_SHARE, "{share_b}");
        curve.alpha = vec![-1];
        assert_eq!(restrict_to_model(&mut curve, &x), 0);
        assert_eq!(curve.alpha, [-1]);
    }
}
