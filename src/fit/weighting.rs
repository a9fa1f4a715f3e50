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
/// pure-term EDFs `edfs` (see [`term_edfs`]) and the correlation `r`
/// between the terms' estimation errors at the point
/// ([`super::CorrelationBasis::term_correlation`]).
///
/// Term t alone has relative spread s_t = share_t sqrt(2 / nu_t); the
/// mixture's is sqrt(sum_kl r_kl s_k s_l), since the estimator is one
/// quadratic form of the summed noise. With r = 1 this is the linear sum
/// of spreads, an upper bound (Cauchy-Schwarz) that overstated the
/// variance where two terms cross, e.g. N in a quantization-dominated
/// laser gyro. Returns `None` when a contributing term has no finite EDF.
pub fn mixture_edf(parts: &[f64; 5], edfs: &[f64; 5], r: &[[f64; 5]; 5]) -> Option<f64> {
    let total: f64 = parts.iter().sum();
    if total.is_nan() || total <= 0.0 {
        return None;
    }
    let mut spread = [0.0; 5];
    for t in Term::ALL {
        let share = parts[t.index()] / total;
        if share <= 0.0 {
            continue;
        }
        let nu = edfs[t.index()];
        if !(nu.is_finite() && nu > 0.0) {
            return None;
        }
        spread[t.index()] = share / nu.sqrt();
    }
    let mut variance = 0.0;
    for (k, row) in r.iter().enumerate() {
        for (l, r_kl) in row.iter().enumerate() {
            variance += r_kl * spread[k] * spread[l];
        }
    }
    (variance > 0.0).then(|| 1.0 / variance)
}

/// EDF per fitted point for the model `x` (squared internal coefficients);
/// falls back to the caller's EDF where the mixture EDF is undefined.
pub fn model_edf(
    x: &[f64; 5],
    tau: &[f64],
    edfs: &[[f64; 5]],
    term_correlation: &[[[f64; 5]; 5]],
    input_edf: &[f64],
) -> Vec<f64> {
    tau.iter()
        .zip(edfs)
        .zip(term_correlation)
        .zip(input_edf)
        .map(|(((&t, e), r), &fallback)| {
            mixture_edf(&model::contributions(x, t), e, r).unwrap_or(fallback)
        })
        .collect()
}
