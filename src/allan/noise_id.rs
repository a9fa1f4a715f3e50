//! Per-tau power-law noise identification (alpha in S_y(f) ~ f^alpha:
//! 2 white PM, 1 flicker PM, 0 white FM / angle random walk, -1 flicker FM /
//! bias instability, -2 random-walk FM / rate random walk), as Stable32 does
//! it for its confidence intervals (NIST SP 1065 section 5.6 and 5.2.x):
//!
//! * with at least 30 averaged points, the lag-1 autocorrelation method of
//!   Riley & Greenhall, "Power law noise identification using the lag 1
//!   autocorrelation", Proc. 18th EFTF, 2004 (eq. 2 for r1, delta =
//!   r1 / (1 + r1), p = -2 (delta + d));
//! * otherwise the B1 bias ratio (Barnes 1969; Howe, Beard, Greenhall,
//!   Riley 2000 table 3), standard variance over Allan variance, compared with
//!   B1(N, mu) = N (1 - N^mu) / (2 (N - 1) (1 - 2^mu)) at geometric-mean
//!   boundaries, and the R(n) = Mod AVAR / AVAR ratio to split phase
//!   noise (where B1 gives mu = -2).
//!
//! Matching Stable32 1.60's Alpha column (see tests/allan_stable32.rs): for
//! the overlapping estimator its B1 uses the overlapping tau-averages and
//! their count; white FM is kept as a candidate in the R(n) step, which
//! otherwise would call short-record white FM phase noise.

use serde::{Deserialize, Serialize};

use super::AllanError;
use super::deviation::{Series, adev_unchecked, mdev_unchecked, oadev_unchecked};

/// Averaged points needed for the lag-1 autocorrelation method (Stable32).
pub const MIN_LAG1_POINTS: usize = 30;

/// Which method decided the noise type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum NoiseIdMethod {
    Lag1Acf,
    B1Ratio,
    B1RatioRn,
}

/// Result of the noise identification at one averaging factor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseEstimate {
    /// Integer alpha in -2..=2.
    pub alpha: i32,
    pub method: NoiseIdMethod,
    /// The statistic used: the non-integer alpha estimate p (lag-1 ACF) or
    /// the measured B1 ratio.
    pub statistic: f64,
}

/// Dominant power-law noise exponent alpha at averaging factor `m`, for the
/// overlapping (`true`) or non-overlapping Allan variance.
pub fn identify_noise(series: Series, m: usize, overlapping: bool) -> Result<i32, AllanError> {
    identify_noise_detailed(series, m, overlapping).map(|e| e.alpha)
}

/// As [`identify_noise`], with the method and statistic used.
pub fn identify_noise_detailed(
    series: Series,
    m: usize,
    overlapping: bool,
) -> Result<NoiseEstimate, AllanError> {
    // Ratios are scale free: the sample interval does not matter.
    let phase = series.to_phase(1.0)?;
    let n = phase.len();
    if m == 0 || n < 2 * m + 1 {
        return Err(AllanError::InvalidAveragingFactor { m, n_phase: n });
    }
    let (dev, _) = if overlapping {
        oadev_unchecked(&phase, 1.0, m)
    } else {
        adev_unchecked(&phase, 1.0, m)
    };
    Ok(identify_from_phase(&phase, m, overlapping, dev))
}

/// Noise identification on validated phase (m >= 1, N >= 2m + 1), given the
/// Allan deviation `dev_tau0_1` of the same estimator computed with tau0 = 1.
pub(crate) fn identify_from_phase(
    phase: &[f64],
    m: usize,
    overlapping: bool,
    dev_tau0_1: f64,
) -> NoiseEstimate {
    let averages = tau_averages(phase, m, m);
    if averages.len() >= MIN_LAG1_POINTS {
        let p = lag1_alpha(averages);
        NoiseEstimate {
            alpha: (p.round() as i32).clamp(-2, 2),
            method: NoiseIdMethod::Lag1Acf,
            statistic: p,
        }
    } else {
        let mf = m as f64;
        b1_alpha(phase, m, overlapping, (dev_tau0_1 * mf).powi(2))
    }
}

/// Non-integer alpha from the lag-1 autocorrelation of the tau-averaged
/// frequency (Riley & Greenhall 2004) after removing a linear drift. One
/// difference at most: on frequency data that is the paper's dmax = 2 on
/// phase, enough for alpha >= -2.
fn lag1_alpha(mut y: Vec<f64>) -> f64 {
    remove_linear_trend(&mut y);
    let delta = lag1_delta(&y);
    if delta < 0.25 {
        return -2.0 * delta;
    }
    let dy: Vec<f64> = y.windows(2).map(|w| w[1] - w[0]).collect();
    -2.0 * (lag1_delta(&dy) + 1.0)
}

/// delta = r1 / (1 + r1) with r1 the lag-1 autocorrelation (paper eq. 2).
fn lag1_delta(z: &[f64]) -> f64 {
    let n = z.len() as f64;
    let mean = z.iter().sum::<f64>() / n;
    let den: f64 = z.iter().map(|v| (v - mean).powi(2)).sum();
    let num: f64 = z.windows(2).map(|w| (w[0] - mean) * (w[1] - mean)).sum();
    let r1 = if den > 0.0 { num / den } else { 0.0 };
    r1 / (1.0 + r1)
}

/// Least-squares straight-line removal, O(n).
fn remove_linear_trend(y: &mut [f64]) {
    let n = y.len() as f64;
    if y.len() < 2 {
        return;
    }
    let t_mean = (n - 1.0) / 2.0;
    let y_mean = y.iter().sum::<f64>() / n;
    let (mut sty, mut stt) = (0.0, 0.0);
    for (i, v) in y.iter().enumerate() {
        let t = i as f64 - t_mean;
        sty += t * (v - y_mean);
        stt += t * t;
    }
    let slope = sty / stt;
    for (i, v) in y.iter_mut().enumerate() {
        *v -= y_mean + slope * (i as f64 - t_mean);
    }
}

/// B1 ratio identification (with R(n) for phase noise); `avar` is the Allan
/// variance in units of phase^2 (tau = 1).
fn b1_alpha(phase: &[f64], m: usize, overlapping: bool, avar: f64) -> NoiseEstimate {
    let n = phase.len();
    let stride = if overlapping { 1 } else { m };
    let (count, variance) = tau_average_variance(phase, m, stride);
    let ratio = variance / avar;
    let mu = [-2, -1, 0, 1]
        .windows(2)
        .filter(|w| ratio > (b1_theory(count, w[0]) * b1_theory(count, w[1])).sqrt())
        .map(|w| w[1])
        .next_back()
        .unwrap_or(-2);
    if mu > -2 {
        return NoiseEstimate {
            alpha: -1 - mu,
            method: NoiseIdMethod::B1Ratio,
            statistic: ratio,
        };
    }
    // mu = -2: white or flicker PM per B1; R(n) decides, white FM kept.
    let alpha = if n >= 3 * m {
        let (md, _) = mdev_unchecked(phase, 1.0, m);
        let mvar = md * md * (m * m) as f64;
        let rn = mvar / avar;
        nearest_in_log(rn, &rn_theory(m))
    } else {
        1
    };
    NoiseEstimate {
        alpha,
        method: NoiseIdMethod::B1RatioRn,
        statistic: ratio,
    }
}

/// Expected B1 = standard variance / Allan variance for `n` samples and
/// Allan-variance tau exponent mu (Barnes 1969; mu = 0 is the limit).
fn b1_theory(n: usize, mu: i32) -> f64 {
    let nf = n as f64;
    if mu == 0 {
        nf * nf.ln() / (2.0 * (nf - 1.0) * std::f64::consts::LN_2)
    } else {
        let muf = f64::from(mu);
        nf * (1.0 - nf.powf(muf)) / (2.0 * (nf - 1.0) * (1.0 - 2f64.powf(muf)))
    }
}

/// Expected Mod AVAR / AVAR at averaging factor m for (alpha, ratio):
/// white PM 1/m; flicker PM 3 ln(256/27) / (2 (1.038 + 3 ln(pi m))) with the
/// bandwidth f_h = 1/(2 tau0); white FM 1/2 (NIST SP 1065 tables 3 and 5).
fn rn_theory(m: usize) -> [(i32, f64); 3] {
    let mf = m as f64;
    let fpm =
        3.0 * (256.0f64 / 27.0).ln() / (2.0 * (1.038 + 3.0 * (std::f64::consts::PI * mf).ln()));
    [(2, 1.0 / mf), (1, fpm), (0, 0.5)]
}

fn nearest_in_log(value: f64, candidates: &[(i32, f64)]) -> i32 {
    candidates
        .iter()
        .map(|&(alpha, expected)| (alpha, (value / expected).ln().abs()))
        .fold(
            (1, f64::INFINITY),
            |best, c| if c.1 < best.1 { c } else { best },
        )
        .0
}

/// Phase increments over m samples, `x[i+m] - x[i]` for i = 0, stride, ...
/// (tau-averaged frequency times m tau0).
fn tau_averages(phase: &[f64], m: usize, stride: usize) -> Vec<f64> {
    let count = (phase.len() - 1 - m) / stride + 1;
    (0..count)
        .map(|k| phase[k * stride + m] - phase[k * stride])
        .collect()
}

/// Count and sample variance (n - 1 divisor) of the phase increments
/// `x[i+m] - x[i]`, i = 0, stride, ..., in one pass without materialising them
/// (sums shifted by the first increment for numerical stability).
fn tau_average_variance(phase: &[f64], m: usize, stride: usize) -> (usize, f64) {
    let increments = phase
        .iter()
        .zip(phase.iter().skip(m))
        .map(|(a, b)| b - a)
        .step_by(stride);
    let shift = phase[m] - phase[0];
    let (count, sum, sum_sq) = increments.fold((0usize, 0.0, 0.0), |(n, s, ss), d| {
        let v = d - shift;
        (n + 1, s + v, ss + v * v)
    });
    let n = count as f64;
    (count, (sum_sq - sum * sum / n) / (n - 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn b1_theory_special_cases() {
        // White FM (mu = -1): the standard and Allan variances agree.
        assert!((b1_theory(10, -1) - 1.0).abs() < 1e-12);
        // Random-walk FM (mu = 1): N / 2.
        assert!((b1_theory(10, 1) - 5.0).abs() < 1e-12);
        // Phase noise (mu = -2): (N + 1) / (1.5 N).
        assert!((b1_theory(10, -2) - 11.0 / 15.0).abs() < 1e-12);
    }

    #[test]
    fn deterministic_sequences() {
        // Alternating phase +-1: pure white-PM-like, r1 of the averages = -1/2
        // at m = 1 (differences of an alternating sequence alternate).
        let x: Vec<f64> = (0..200)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let est = identify_noise_detailed(Series::Phase(&x), 1, true);
        assert_eq!(est.map(|e| e.alpha), Ok(2));
    }
}
