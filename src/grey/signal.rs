//! Accuracy against the underlying signal rather than the noisy values
//! (errors in variables).
//!
//! The paper's C = S2 / S1 (eqs. 13-15) compares the spread of the errors
//! with the spread of the values. When each value carries an estimation
//! error of known standard error se_k, both spreads hold that noise: a
//! forecast that follows the true coefficient exactly still has
//! S2 ~ rms(se) and C near 1 when the noise dominates the drift.
//!
//! Subtracting the noise, S^2 - mean(se^2) (n - 1)/n, is unbiased but has
//! the noise's own sampling error, sqrt(2/n) of it, which swamps the small
//! spread of a good forecast's errors. Over a holdout both the signal and
//! a forecast's errors are smooth, so each spread is split along the
//! holdout's least-squares line (orthonormal q_k, centred time over its
//! norm) into the line's part and the rest:
//! - the line's part, (q . y)^2 / n, holds only sum(se_k^2 q_k^2) / n of
//!   the noise (about 1/n of it), which is subtracted;
//! - the rest, mean(r^2), holds sum(se_k^2 (1 - 1/n - q_k^2)) / n; only
//!   its excess beyond a one-sided 5 % test of that chance value (1.645
//!   of its relative sd, sqrt(2 / (n - 2))) counts, as for the structural
//!   misfit of [`super::interval`]. Counted in full once past one sd, the
//!   chance excess biased C_signal up: on simulated linear drifts its
//!   mean was 0.29 against 0.12 for C against the truth (now 0.23).
//!
//! S1_signal^2 and S2_signal^2 are these of the values and of the errors,
//! and C_signal = S2_signal / S1_signal. P is the share of points whose
//! error lies within 0.6745 S1; for the signal's errors, taken as normal
//! with the errors' mean and spread S2_signal, it is
//!   P_signal = 2 Phi(0.6745 S1_signal / S2_signal) - 1.

use serde::{Deserialize, Serialize};

use super::accuracy::grade_from_c;
use super::interval::MISFIT_CRITICAL;

/// The label of a precision grade (the paper's Table 2 wording).
pub fn grade_label(grade: u8) -> &'static str {
    match grade {
        1 => "good",
        2 => "qualified",
        3 => "barely qualified",
        _ => "unqualified",
    }
}

/// C, P and the grade of predictions against the underlying signal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SignalAccuracy {
    /// C against the signal; `None` when the values' spread is no more
    /// than their noise (the signal has no measurable spread).
    pub c_ratio: Option<f64>,
    pub p_small_error: Option<f64>,
    /// Table 2 grade from `c_ratio` (4 when it is `None`).
    pub grade: u8,
    pub grade_label: &'static str,
}

/// Accuracy of `predicted` against the signal under `actual`, whose
/// points have standard errors `se`.
pub fn against_signal(actual: &[f64], predicted: &[f64], se: &[f64]) -> SignalAccuracy {
    let n = actual.len().min(predicted.len()).min(se.len());
    let errors: Vec<f64> = actual[..n]
        .iter()
        .zip(&predicted[..n])
        .map(|(a, p)| a - p)
        .collect();
    let s1 = signal_variance(&actual[..n], &se[..n]);
    let s2 = signal_variance(&errors, &se[..n]).max(0.0);
    let (c, p) = if n >= 3 && s1 > 0.0 {
        let (s1, s2) = (s1.sqrt(), s2.sqrt());
        let p = if s2 > 0.0 {
            statrs::function::erf::erf(0.6745 * s1 / s2 / std::f64::consts::SQRT_2)
        } else {
            1.0
        };
        (Some(s2 / s1), Some(p))
    } else {
        (None, None)
    };
    let grade = c.map_or(4, grade_from_c);
    SignalAccuracy {
        c_ratio: c,
        p_small_error: p,
        grade,
        grade_label: grade_label(grade),
    }
}

/// The population variance of the signal under `y`, whose points carry
/// noise of standard errors `se` (the module doc's split along the line).
fn signal_variance(y: &[f64], se: &[f64]) -> f64 {
    let n = y.len();
    if n < 3 {
        return f64::NAN;
    }
    let nf = n as f64;
    let mid = (nf - 1.0) / 2.0;
    let norm = (0..n).map(|k| (k as f64 - mid).powi(2)).sum::<f64>().sqrt();
    let q = |k: usize| (k as f64 - mid) / norm;
    let mean = y.iter().sum::<f64>() / nf;
    let along = y.iter().enumerate().map(|(k, v)| q(k) * v).sum::<f64>();
    let line_noise = se
        .iter()
        .enumerate()
        .map(|(k, s)| (s * q(k)).powi(2))
        .sum::<f64>()
        / nf;
    let rest = y
        .iter()
        .enumerate()
        .map(|(k, v)| (v - mean - along * q(k)).powi(2))
        .sum::<f64>()
        / nf;
    let rest_noise = se
        .iter()
        .enumerate()
        .map(|(k, s)| s * s * (1.0 - 1.0 / nf - q(k).powi(2)))
        .sum::<f64>()
        / nf;
    let excess = rest - rest_noise;
    let chance = MISFIT_CRITICAL * rest_noise * (2.0 / (nf - 2.0)).sqrt();
    along * along / nf - line_noise + (excess - chance).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grey::accuracy::population_std;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    /// A drift with 12 % noise and a prediction 3 % off the truth with a
    /// wrong slope: C against the raw values is near 1, C against the
    /// signal tracks C against the truth.
    #[test]
    fn signal_c_tracks_the_truth_where_raw_c_does_not() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let n = 400;
        let truth: Vec<f64> = (0..n).map(|i| 1.0 + 0.001 * i as f64).collect();
        let noise = Normal::new(0.0, 0.12).unwrap();
        let actual: Vec<f64> = truth.iter().map(|t| t + noise.sample(&mut rng)).collect();
        let predicted: Vec<f64> = truth
            .iter()
            .enumerate()
            .map(|(i, t)| t + 0.03 - 0.0002 * i as f64)
            .collect();
        let se = vec![0.12; n];
        let raw = super::super::posterior_check(&actual, &predicted).unwrap();
        let errors: Vec<f64> = truth.iter().zip(&predicted).map(|(t, p)| t - p).collect();
        let c_truth = population_std(&errors) / population_std(&truth);
        let signal = against_signal(&actual, &predicted, &se);
        let c = signal.c_ratio.unwrap();
        assert!(raw.c_ratio > 0.65, "raw C {}", raw.c_ratio);
        assert!(
            (c - c_truth).abs() < 0.05,
            "signal C {c} vs truth {c_truth}"
        );
        assert_eq!(signal.grade, grade_from_c(c));
        assert_eq!(grade_label(1), "good");
    }

    /// Errors that are not smooth count when they stand out of the noise:
    /// a prediction with a 0.1 wobble under 0.12 noise.
    #[test]
    fn a_rough_misfit_beyond_the_noise_counts() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let n = 400;
        let truth: Vec<f64> = (0..n).map(|i| 1.0 + 0.002 * i as f64).collect();
        let noise = Normal::new(0.0, 0.12).unwrap();
        let wobble = Normal::new(0.0, 0.1).unwrap();
        let actual: Vec<f64> = truth.iter().map(|t| t + noise.sample(&mut rng)).collect();
        let predicted: Vec<f64> = truth.iter().map(|t| t + wobble.sample(&mut rng)).collect();
        let errors: Vec<f64> = truth.iter().zip(&predicted).map(|(t, p)| t - p).collect();
        let c_truth = population_std(&errors) / population_std(&truth);
        let c = against_signal(&actual, &predicted, &vec![0.12; n])
            .c_ratio
            .unwrap();
        assert!(
            (c / c_truth - 1.0).abs() < 0.15,
            "signal C {c} vs truth {c_truth}"
        );
    }
}
