//! Model discrepancy: how far a measured Allan curve departs from the
//! five-term model beyond the scatter of its estimates, and the variance
//! term that stands for it in the fit's weights.
//!
//! The AVAR estimate at tau scatters about the model by a relative
//! variance of 2 / nu (NIST SP 1065 §5.5), a few 1e-4 at short tau where
//! nu is in the thousands. A real sensor departs from the ideal terms
//! (quantization shape, output filtering, correlated noise) by far more
//! than that at short tau, so with weights from nu alone the short taus
//! dictate the fit and the misfit is paid at long tau, where B and K live.
//!
//! When a goodness-of-fit test fails, every point's relative variance
//! becomes 2 / nu + delta^2, with one delta for the whole curve chosen so
//! that the reduced chi-square is 1: the standard way to absorb an
//! unmodelled discrepancy (e.g. Birge ratio scaling, or the "model
//! inadequacy" term of Kennedy & O'Hagan, 2001). No tau region then holds
//! more weight than its share of the misfit allows, and the standard
//! errors grow with the misfit.

/// Relative variance of the estimates at which the test starts failing,
/// in standard deviations of the chi-square statistic.
const TEST_SIGMAS: f64 = 2.0;

/// The points of a fit as the test and the solve see them: squared
/// relative residual and relative variance 2 / nu of each.
pub struct Residuals {
    points: Vec<(f64, f64)>,
    dof: f64,
}

impl Residuals {
    /// `avar` is the measurement, `mu` the model and `edf` the EDF of each
    /// point; `params` is the number of fitted terms. Points without a
    /// positive model or a finite EDF are left out.
    pub fn new(avar: &[f64], mu: &[f64], edf: &[f64], params: usize) -> Self {
        let points: Vec<(f64, f64)> = avar
            .iter()
            .zip(mu)
            .zip(edf)
            .filter(|((_, m), e)| **m > 0.0 && e.is_finite() && **e > 0.0)
            .map(|((a, m), e)| ((a / m - 1.0).powi(2), 2.0 / e))
            .collect();
        let dof = points.len().saturating_sub(params) as f64;
        Residuals { points, dof }
    }

    /// The chi-square statistic under discrepancy `delta2`.
    fn statistic(&self, delta2: f64) -> f64 {
        self.points.iter().map(|(r2, v)| r2 / (v + delta2)).sum()
    }

    /// Whether the curve departs from the model beyond its scatter. The
    /// statistic X = sum (a / mu - 1)^2 nu / 2 has mean n - p and, with
    /// correlated points, a variance of about 2 (n - p) `dispersion`
    /// ([`super::selection::dispersion`]); the test fails above
    /// (n - p) + 2 sd.
    pub fn misfit(&self, dispersion: f64) -> bool {
        self.dof > 0.0
            && self.statistic(0.0)
                > self.dof + TEST_SIGMAS * (2.0 * self.dof * dispersion.max(1.0)).sqrt()
    }

    /// The squared relative discrepancy delta^2 that makes the reduced
    /// chi-square 1 (0 when it is at most 1 already).
    pub fn delta_squared(&self) -> f64 {
        if self.dof <= 0.0 || self.statistic(0.0) <= self.dof {
            return 0.0;
        }
        // statistic() falls monotonically in delta2: bracket the root by
        // doubling from the largest squared residual, then bisect.
        let mut hi = self
            .points
            .iter()
            .map(|(r2, _)| *r2)
            .fold(0.0, f64::max)
            .max(1e-12);
        while self.statistic(hi) > self.dof {
            hi *= 2.0;
        }
        let mut lo = 0.0;
        while hi - lo > 1e-12 * hi {
            let mid = 0.5 * (lo + hi);
            if self.statistic(mid) > self.dof {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
}

/// The relative variance of a point with EDF `edf` under discrepancy
/// `delta2`.
pub fn relative_variance(edf: f64, delta2: f64) -> f64 {
    2.0 / edf + delta2
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_consistent_curve_has_no_discrepancy() {
        // Residuals of exactly one standard deviation: X = n, within n - p
        // + 2 sd.
        let edf = vec![200.0; 30];
        let mu = vec![1.0; 30];
        let avar: Vec<f64> = (0..30)
            .map(|i| 1.0 + if i % 2 == 0 { 0.1 } else { -0.1 })
            .collect();
        let r = Residuals::new(&avar, &mu, &edf, 3);
        assert!(!r.misfit(2.0));
        // X = 30 > 27 = n - p: a delta exists, but the test does not ask for it.
        assert!(r.delta_squared() > 0.0);
    }

    #[test]
    fn a_misfit_curve_gets_the_delta_that_makes_chi_square_one() {
        // 20 % relative misfit everywhere, with EDFs of 1e4 (0.014 scatter).
        let n = 40;
        let edf = vec![1e4; n];
        let mu = vec![1.0; n];
        let avar: Vec<f64> = (0..n).map(|i| if i % 2 == 0 { 1.2 } else { 0.8 }).collect();
        let r = Residuals::new(&avar, &mu, &edf, 3);
        assert!(r.misfit(2.0));
        let d2 = r.delta_squared();
        let x: f64 = avar
            .iter()
            .map(|a| (a - 1.0_f64).powi(2) / relative_variance(1e4, d2))
            .sum();
        assert!((x - (n - 3) as f64).abs() < 1e-6, "{x}");
        // delta^2 + 2/nu = 0.04 n / (n - 3).
        let expected = 0.04 * n as f64 / (n - 3) as f64 - 2e-4;
        assert!((d2 - expected).abs() < 1e-9, "{d2} vs {expected}");
    }
}
