//! Row weights of the Allan-variance fit.
//!
//! The overlapping AVAR estimate at tau is approximately
//! mu(tau) chi^2_nu / nu (NIST SP 1065 section 5.5), so its variance is
//! 2 mu^2 / nu. Weighting the residual a - mu by sqrt(nu) / mu with mu the
//! *model* value (not the noisy measurement) and iterating (IRLS) solves the
//! score equations of that Gamma likelihood, sum nu (a - mu) / mu^2 dmu/dx = 0,
//! which are unbiased; weighting by the measurement (1/a) favours points that
//! fell low and biases every coefficient low.

use serde::{Deserialize, Serialize};

use super::coefficients::Term;
use super::model;
use crate::allan::greenhall_edf;

/// How rows of the fit are weighted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Weighting {
    /// 1 / measured AVAR, one solve (the allan-variance 1.0 convention;
    /// kept for comparison, biased low).
    Measured,
    /// IRLS with sqrt(caller's EDF) / model AVAR.
    InputEdf,
    /// IRLS with sqrt(EDF of the model's noise mixture) / model AVAR.
    #[default]
    ModelEdf,
}

/// Power-law exponent alpha (S_y ~ f^alpha) of each term for the EDF:
/// Q white PM (+2), N white FM (0), B flicker FM (-1), K random-walk FM (-2).
/// The ramp is deterministic; its interaction with the noise is treated like
/// RWFM (-2), the steepest exponent the Allan EDF supports.
pub fn alpha(term: Term) -> i32 {
    match term {
        Term::Q => 2,
        Term::N => 0,
        Term::B => -1,
        Term::K | Term::R => -2,
    }
}

/// Greenhall & Riley (2003) EDF of the overlapping AVAR at averaging factor
/// `m` for each pure term (`NaN` outside the EDF's domain).
pub fn term_edfs(m: usize, n_phase: usize) -> [f64; 5] {
    Term::ALL.map(|t| greenhall_edf(alpha(t), 2, m, n_phase, true, false))
}

/// EDF of a mixture whose per-term AVAR contributions are `parts`, from the
/// pure-term EDFs `edfs` (see [`term_edfs`]).
///
/// The estimator's standard deviation is combined linearly,
/// mu / sqrt(nu) = sum_t mu_t / sqrt(nu_t), which is exact when all parts
/// share one spectral type and otherwise lies between the independent and
/// fully correlated cases. Returns `None` when a contributing term has no
/// finite EDF.
pub fn mixture_edf(parts: &[f64; 5], edfs: &[f64; 5]) -> Option<f64> {
    let total: f64 = parts.iter().sum();
    if total.is_nan() || total <= 0.0 {
        return None;
    }
    let mut spread = 0.0;
    for t in Term::ALL {
        let share = parts[t.index()] / total;
        if share <= 0.0 {
            continue;
        }
        let nu = edfs[t.index()];
        if !(nu.is_finite() && nu > 0.0) {
            return None;
        }
        spread += share / nu.sqrt();
    }
    (spread > 0.0).then(|| spread.powi(-2))
}

/// EDF per fitted point for the model `x` (squared internal coefficients);
/// falls back to the caller's EDF where the mixture EDF is undefined.
pub fn model_edf(x: &[f64; 5], tau: &[f64], edfs: &[[f64; 5]], input_edf: &[f64]) -> Vec<f64> {
    tau.iter()
        .zip(edfs)
        .zip(input_edf)
        .map(|((&t, e), &fallback)| mixture_edf(&model::contributions(x, t), e).unwrap_or(fallback))
        .collect()
}
