//! Noise scale, threshold selection and shrinkage of wavelet coefficients
//! (Donoho & Johnstone 1994, *Ideal spatial adaptation by wavelet
//! shrinkage*, Biometrika 81; 1995, *Adapting to unknown smoothness via
//! wavelet shrinkage*, JASA 90).

use serde::{Deserialize, Serialize};

/// Gaussian consistency constant of the median absolute value,
/// Phi^-1(3/4) to four digits as in Donoho & Johnstone (1994), sec. 4.2.
pub const MAD_CONSISTENCY: f64 = 0.6745;

/// How the per-level threshold is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ThresholdRule {
    /// VisuShrink: `sigma sqrt(2 ln N)` with N the series length, every level.
    Universal,
    /// SureShrink: hybrid SURE threshold per level ([`sure_threshold`]).
    Sure,
}

/// How coefficients are shrunk once the threshold is known.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ThresholdMode {
    /// `sign(x) max(|x| - t, 0)` (D&J 1994 eq. 7): continuous, smoother.
    Soft,
    /// `x` if `|x| >= t`, else 0 (PyWavelets' `pywt.threshold(mode='hard')`).
    Hard,
}

/// Median of a slice (NaN-safe order); `None` for an empty slice.
pub(crate) fn median(values: &[f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    // Selection, not a sort: linear time, and the detector asks for many
    // medians of long coefficient series.
    let mut v = values.to_vec();
    let mid = v.len() / 2;
    let (below, &mut upper, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    Some(if values.len() % 2 == 1 {
        upper
    } else {
        let lower = below
            .iter()
            .copied()
            .max_by(f64::total_cmp)
            .unwrap_or(upper);
        0.5 * (lower + upper)
    })
}

/// Robust noise scale `median(|d|) / 0.6745` of the finest detail
/// coefficients (D&J 1994, sec. 4.2). Returns 0 for an empty slice.
pub fn mad_sigma(finest_detail: &[f64]) -> f64 {
    let abs: Vec<f64> = finest_detail.iter().map(|d| d.abs()).collect();
    median(&abs).map_or(0.0, |m| m / MAD_CONSISTENCY)
}

/// Universal threshold `sigma sqrt(2 ln n)` (D&J 1994, eq. 9). Returns 0
/// for `n <= 1` or a non-positive / non-finite `sigma`.
pub fn universal_threshold(sigma: f64, n: usize) -> f64 {
    if n <= 1 || !(sigma.is_finite() && sigma > 0.0) {
        return 0.0;
    }
    sigma * (2.0 * (n as f64).ln()).sqrt()
}

/// Stein's unbiased risk estimate of soft thresholding at `t` for
/// coefficients with noise scale `sigma`, in units of `sigma^2`
/// (D&J 1995, eq. 11): with `z = coeffs / sigma`, `s = t / sigma`,
/// `SURE = d - 2 #{|z_i| <= s} + sum min(|z_i|, s)^2`.
/// Returns NaN for a non-positive or non-finite `sigma`.
pub fn sure_risk(coeffs: &[f64], sigma: f64, t: f64) -> f64 {
    if !(sigma.is_finite() && sigma > 0.0) {
        return f64::NAN;
    }
    let s = t / sigma;
    let d = coeffs.len() as f64;
    coeffs.iter().fold(d, |acc, c| {
        let a = (c / sigma).abs();
        acc - if a <= s { 2.0 } else { 0.0 } + a.min(s).powi(2)
    })
}

/// Threshold minimising [`sure_risk`] (D&J 1995, eq. 12), without the
/// hybrid rule or the universal cap. SURE grows between consecutive sorted
/// `|z|`, so the minimum is at 0 or at one of the `|z_i|`; the scan is
/// O(d log d). Ties go to the smaller threshold. Returns 0 for empty input
/// or a non-positive / non-finite `sigma`.
pub fn sure_min_threshold(coeffs: &[f64], sigma: f64) -> f64 {
    if coeffs.is_empty() || !(sigma.is_finite() && sigma > 0.0) {
        return 0.0;
    }
    let mut a: Vec<f64> = coeffs.iter().map(|c| (c / sigma).abs()).collect();
    a.sort_by(f64::total_cmp);
    let d = a.len() as f64;
    let (mut best_t, mut best_risk) = (0.0, d);
    let mut sum_sq = 0.0;
    for (k, &t) in a.iter().enumerate() {
        sum_sq += t * t;
        let below = (k + 1) as f64;
        let risk = d - 2.0 * below + sum_sq + (d - below) * t * t;
        if risk < best_risk {
            best_risk = risk;
            best_t = t;
        }
    }
    best_t * sigma
}

/// SureShrink threshold for one level with the hybrid rule (D&J 1995,
/// sec. 2.3): with `z = coeffs / sigma`, `d = len`,
/// `s2 = (sum z^2 - d) / d` and `gamma = log2(d)^1.5 / sqrt(d)`, sparse
/// levels (`s2 <= gamma`) get the universal threshold `sigma sqrt(2 ln d)`,
/// others `min(SURE minimiser, universal)`. Returns 0 for empty input or a
/// non-positive / non-finite `sigma`.
pub fn sure_threshold(coeffs: &[f64], sigma: f64) -> f64 {
    if coeffs.is_empty() || !(sigma.is_finite() && sigma > 0.0) {
        return 0.0;
    }
    let d = coeffs.len() as f64;
    let univ = universal_threshold(sigma, coeffs.len());
    let energy: f64 = coeffs.iter().map(|c| (c / sigma).powi(2)).sum();
    let s2 = (energy - d) / d;
    let gamma = d.log2().powf(1.5) / d.sqrt();
    if s2 <= gamma {
        univ
    } else {
        sure_min_threshold(coeffs, sigma).min(univ)
    }
}

/// Shrinks `coeffs` in place at threshold `t` (a negative or NaN `t`
/// acts as 0, i.e. leaves the coefficients unchanged).
pub fn shrink(coeffs: &mut [f64], t: f64, mode: ThresholdMode) {
    let t = if t > 0.0 { t } else { 0.0 };
    for c in coeffs.iter_mut() {
        *c = match mode {
            ThresholdMode::Soft => c.signum() * (c.abs() - t).max(0.0),
            ThresholdMode::Hard if c.abs() < t => 0.0,
            ThresholdMode::Hard => *c,
        };
    }
}
