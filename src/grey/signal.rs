//! Accuracy against the underlying signal rather than the noisy values
//! (errors in variables).
//!
//! The paper's C = S2 / S1 (eqs. 13-15) compares the spread of the errors
//! with the spread of the values. When each value carries an estimation
//! error of known standard error se_k, both spreads hold that noise: a
//! forecast that follows the true coefficient exactly still has
//! S2 ~ rms(se) and C near 1 when the noise dominates the drift. With the
//! noise independent of the signal and of the prediction, and population
//! variances (1/n) holding (n - 1)/n of it,
//!   S1_signal^2 = S1^2 - v,  S2_signal^2 = S2^2 - v,  v = mean(se^2) (n - 1) / n,
//! and C_signal = S2_signal / S1_signal. P is the share of points whose
//! error lies within 0.6745 S1; for the signal's errors, taken as normal
//! with the errors' mean and spread S2_signal, it is
//!   P_signal = 2 Phi(0.6745 S1_signal / S2_signal) - 1.

use serde::{Deserialize, Serialize};

use super::accuracy::{grade_from_c, population_std};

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
    // Population variances (1/n, eqs. 13-14) hold (n - 1)/n of the noise.
    let noise = se[..n].iter().map(|s| s * s).sum::<f64>() / n.max(1) as f64
        * (n.saturating_sub(1) as f64 / n.max(1) as f64);
    let errors: Vec<f64> = actual[..n]
        .iter()
        .zip(&predicted[..n])
        .map(|(a, p)| a - p)
        .collect();
    let s1 = population_std(&actual[..n]).powi(2) - noise;
    let s2 = (population_std(&errors).powi(2) - noise).max(0.0);
    let (c, p) = if n >= 2 && s1 > 0.0 {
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    /// A drift with 12 % noise and a prediction 3 % off the truth: C
    /// against the raw values is near 1, C against the signal tracks C
    /// against the truth.
    #[test]
    fn signal_c_tracks_the_truth_where_raw_c_does_not() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let n = 400;
        let truth: Vec<f64> = (0..n).map(|i| 1.0 + 0.001 * i as f64).collect();
        let noise = Normal::new(0.0, 0.12).unwrap();
        let wobble = Normal::new(0.0, 0.03).unwrap();
        let actual: Vec<f64> = truth.iter().map(|t| t + noise.sample(&mut rng)).collect();
        let predicted: Vec<f64> = truth.iter().map(|t| t + wobble.sample(&mut rng)).collect();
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
}
