//! A first-order low-pass filter on the gyro's output, as most MEMS
//! gyros and many FOG electronics have: the shape it gives the white-noise
//! part of the Allan variance at the shortest taus.
//!
//! A filter of time constant T sampled every tau0 turns white rate noise
//! into an AR(1) sequence with pole a = e^(-tau0 / T) and the same
//! low-frequency level, so N is unchanged at long taus but the AVAR falls
//! below N^2 / tau at averaging factors of a few T / tau0. Fitted without
//! it, the short taus pull N low and the misfit is paid at 0.2-5 s: on
//! simulated ADIS16405-like gyros with a 10 Hz output filter N came out at
//! 0.88-0.90 of its truth and the fit sat inside the measured band at only
//! 20-49 % of the taus in 0.1-1000 s. The real ADIS16405 shows the same
//! shape.
//!
//! The exact AVAR of the filtered white noise at averaging factor m, as a
//! fraction of the unfiltered N^2 / tau (block means y_k of m samples;
//! AVAR = Var(y_k) - Cov(y_k, y_(k+1)), with the AR(1) autocovariance
//! s^2 a^|d| and s^2 = (1 - a) / (1 + a) of the input's variance, e.g.
//! Box, Jenkins & Reinsel, *Time Series Analysis*, §3.2):
//!
//!   r(m) = (1 - a) / (1 + a) (V - C) / m,
//!   V = m + 2 sum_(k=1..m-1) (m - k) a^k,
//!   C = sum_(d=1..2m-1) (m - |d - m|) a^d,
//!
//! which tends to 1 as m grows. The fit multiplies the N column by r(m)
//! and chooses T by profile likelihood, only when the curve fails the
//! goodness-of-fit test (ideal data keep the plain model), and keeps the
//! filter only when its likelihood gain beats one parameter's Akaike
//! penalty with correlated points counted by the grid's dispersion.

use serde::Serialize;

use super::FitError;
use super::coefficients::Term;
use super::irls::{IrlsFit, Problem, neg2_log_likelihood};

/// Time constants tried, as powers 2^(k / 4) of the sample interval.
const STEPS_PER_OCTAVE: i32 = 4;
/// The shortest time constant tried: one sample. A shorter one bends only
/// the first one or two averaging factors, where a filter cannot be told
/// from other short-tau departures. On the real ADIS16405, whose curve
/// departs only there, half-sample time constants fitted the first points,
/// moved N between replicate runs by 3-5 times its standard error and let
/// the curve stray 67 % from the measured one at 1000 s.
const LOWEST_STEP: i32 = 0;
/// Golden-section steps that refine the best time constant between its
/// grid neighbours.
const REFINE_STEPS: usize = 12;
/// The longest (sixteen samples).
const HIGHEST_STEP: i32 = 16;
/// Akaike penalty of the one parameter the filter adds (T).
const PENALTY: f64 = 2.0;
/// Terms below this share of the leading one are left out of the sums.
const NEGLIGIBLE: f64 = 1e-17;

/// The output filter the fit found.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OutputFilter {
    /// Time constant, s.
    pub time_constant_s: f64,
    /// Cut-off frequency 1 / (2 pi T), Hz.
    pub cutoff_hz: f64,
}

impl OutputFilter {
    pub fn from_time_constant(time_constant_s: f64) -> Self {
        OutputFilter {
            time_constant_s,
            cutoff_hz: 1.0 / (std::f64::consts::TAU * time_constant_s),
        }
    }
}

/// The time constants (s) the profile tries for sample interval `tau0`.
pub fn time_constants(tau0: f64) -> impl Iterator<Item = f64> {
    (LOWEST_STEP..=HIGHEST_STEP).map(move |k| tau0 * 2f64.powf(k as f64 / STEPS_PER_OCTAVE as f64))
}

/// r(m) of the module docs for pole `a` (0 <= a < 1).
pub fn white_ratio(m: usize, a: f64) -> f64 {
    if a <= 0.0 {
        return 1.0;
    }
    let mf = m as f64;
    let mut v = mf;
    let mut power = 1.0;
    for k in 1..m {
        power *= a;
        if power < NEGLIGIBLE {
            break;
        }
        v += 2.0 * (mf - k as f64) * power;
    }
    let mut c = 0.0;
    let mut power = 1.0;
    for d in 1..2 * m {
        power *= a;
        if power < NEGLIGIBLE {
            break;
        }
        c += (mf - (d as f64 - mf).abs()) * power;
    }
    (1.0 - a) / (1.0 + a) * (v - c) / mf
}

/// r(m) for every averaging factor of `m` under time constant `tc_s` at
/// sample interval `tau0`.
pub fn shape(m: &[usize], tau0: f64, tc_s: f64) -> Vec<f64> {
    let a = (-tau0 / tc_s).exp();
    m.iter().map(|&m| white_ratio(m, a)).collect()
}

/// The output filter that `problem`'s curve supports, with its shape on
/// the grid of averaging factors `m` (sample interval `tau0`), when `base`
/// (the fit of `terms`) failed the goodness-of-fit test; `None` when the
/// curve passes the test, has no N, or gains too little from a filter.
pub(crate) fn choose(
    problem: &Problem,
    terms: &[Term],
    base: &IrlsFit,
    m: &[usize],
    tau0: f64,
) -> Result<Option<(OutputFilter, Vec<f64>)>, FitError> {
    if base.delta2 <= 0.0 || base.x[Term::N.index()] <= 0.0 || !terms.contains(&Term::N) {
        return Ok(None);
    }
    // Every candidate is scored with the unfiltered fit's EDFs, so that
    // the comparison is of the models and not of their weights.
    let base_score = neg2_log_likelihood(problem.avar, &base.mu, &base.edf);
    let gain = |tc: f64| -> Result<f64, FitError> {
        let fit = problem.with_n_shape(&shape(m, tau0, tc)).fit(terms)?;
        Ok(base_score - neg2_log_likelihood(problem.avar, &fit.mu, &base.edf))
    };
    let grid: Vec<f64> = time_constants(tau0).collect();
    let gains = grid
        .iter()
        .map(|&tc| gain(tc))
        .collect::<Result<Vec<_>, _>>()?;
    let Some(k) = (0..grid.len()).max_by(|&i, &j| gains[i].total_cmp(&gains[j])) else {
        return Ok(None);
    };
    let (mut tc, mut best) = (grid[k], gains[k]);
    if k > 0 && k + 1 < grid.len() {
        // Golden section on ln T between the neighbours.
        let r = (5f64.sqrt() - 1.0) / 2.0;
        let (mut lo, mut hi) = (grid[k - 1].ln(), grid[k + 1].ln());
        for _ in 0..REFINE_STEPS {
            let (a, b) = (hi - r * (hi - lo), lo + r * (hi - lo));
            let (ga, gb) = (gain(a.exp())?, gain(b.exp())?);
            for (g, t) in [(ga, a), (gb, b)] {
                if g > best {
                    (best, tc) = (g, t.exp());
                }
            }
            if ga > gb {
                hi = b;
            } else {
                lo = a;
            }
        }
    }
    if best / problem.dispersion.max(1.0) <= PENALTY {
        return Ok(None);
    }
    Ok(Some((
        OutputFilter::from_time_constant(tc),
        shape(m, tau0, tc),
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The AVAR of an AR(1) series by brute force over its autocovariance.
    fn brute(m: usize, a: f64) -> f64 {
        let acov = |d: i64| a.powi(d.unsigned_abs() as i32) * (1.0 - a) / (1.0 + a);
        let mut var = 0.0;
        let mut cov = 0.0;
        for i in 0..m as i64 {
            for j in 0..m as i64 {
                var += acov(i - j);
                cov += acov(i - j - m as i64);
            }
        }
        (var - cov) / (m * m) as f64 * m as f64
    }

    #[test]
    fn the_ratio_matches_the_autocovariance_sum_and_tends_to_one() {
        for a in [0.1, 0.5, 0.9] {
            for m in [1, 2, 3, 7, 20] {
                let (got, want) = (white_ratio(m, a), brute(m, a));
                assert!((got - want).abs() < 1e-12, "a {a} m {m}: {got} vs {want}");
            }
        }
        // Long averages see the unfiltered level; m = 1 sees the variance.
        assert!((white_ratio(100_000, 0.9) - 1.0).abs() < 1e-3);
        assert!((white_ratio(1, 0.5) - 0.25 / 1.5).abs() < 1e-12);
        assert_eq!(white_ratio(5, 0.0), 1.0);
    }
}
