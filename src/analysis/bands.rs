//! Plausible confidence bands for the printed whole-run curve of a gyro.
//!
//! The curve's noise type at each tau comes from the data (lag-1
//! autocorrelation, or the B1 ratio with fewer than 30 averaged points,
//! as Stable32 does it). At the longest taus a handful of points can pass
//! for flicker or white phase noise, whose EDF is ten times that of the
//! gyro noise actually there: the band at tau = 502 s of a 30 min run
//! shrank to +/-8 %. Where there are too few points for the lag-1 method
//! ([`MIN_LAG1_POINTS`]) and the B1 ratio names a phase noise (white or
//! flicker PM, alpha 2 or 1), the type is kept only when the fitted IEEE
//! 952 model gives it a real share ([`PLAUSIBLE_SHARE`]) of the AVAR at
//! that tau (only Q is white PM; no gyro term is flicker PM); otherwise
//! the model's dominant term sets the type, and with it the EDF and the
//! band. The frequency-noise types (alpha 0, -1, -2: N, B, K and R) the
//! B1 ratio may name stand, as do all types with enough points for the
//! lag-1 method: they are what Stable32 reports, and the CLI reproduces
//! its tables (tests/cli.rs).

use crate::allan::{AllanCurve, CONFIDENCE_68, MIN_LAG1_POINTS, chi2_bounds, greenhall_edf};
use crate::fit::weighting::alpha;
use crate::fit::{Term, model};

/// Share of the model AVAR at a tau that makes a noise type plausible
/// there.
pub const PLAUSIBLE_SHARE: f64 = 0.2;

/// Re-derives the noise type, EDF and bounds at each tau where too few
/// points named a phase noise that the fitted model `x` (squared internal
/// coefficients) does not support. Returns how many taus changed.
pub(super) fn restrict_to_model(curve: &mut AllanCurve, x: &[f64; 5]) -> usize {
    let mut changed = 0;
    for i in 0..curve.tau_s.len() {
        let enough_points = curve.n_phase.saturating_sub(1) / curve.m[i].max(1) >= MIN_LAG1_POINTS;
        if enough_points || curve.alpha[i] <= 0 {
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
        let edf_fpm = greenhall_edf(alpha_fpm, 2, m, n_phase, true, false);
        let (lo, hi) = chi2_bounds(dev, edf_fpm, CONFIDENCE_68);
        let mut curve = AllanCurve {
            tau_s: vec![tau],
            m: vec![m],
            adev: vec![dev],
            adev_lo: vec![lo],
            adev_hi: vec![hi],
            n_terms: vec![1],
            alpha: vec![alpha_fpm],
            edf: vec![edf_fpm],
            n_phase,
        };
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
}
