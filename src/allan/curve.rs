//! The one-call Allan curve: deviation, per-tau noise type, Greenhall EDF
//! and 68.3 % chi-square bounds at each averaging factor, as Stable32's
//! "Sigma" table (NIST SP 1065 sections 5.2 and 5.6).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::AllanError;
use super::confidence::{CONFIDENCE_68, chi2_bounds};
use super::deviation::{Series, adev_unchecked, oadev_unchecked};
use super::edf::greenhall_edf;
use super::noise_id::identify_from_phase;

/// An Allan deviation curve with Stable32-style confidence bounds. All
/// vectors have one entry per averaging factor; deviations are in the rate
/// unit of the input (rate = d phase / dt), tau in seconds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AllanCurve {
    pub tau_s: Vec<f64>,
    pub m: Vec<usize>,
    pub adev: Vec<f64>,
    /// Lower 68.3 % bound.
    pub adev_lo: Vec<f64>,
    /// Upper 68.3 % bound.
    pub adev_hi: Vec<f64>,
    /// Number of second differences averaged.
    pub n_terms: Vec<usize>,
    /// Identified power-law noise exponent alpha (S_y ~ f^alpha).
    pub alpha: Vec<i32>,
    /// Greenhall & Riley equivalent degrees of freedom.
    pub edf: Vec<f64>,
    /// Number of phase points the curve was computed from.
    pub n_phase: usize,
}

/// Overlapping Allan deviation curve (NIST SP 1065 eq. 11) at averaging
/// factors `ms`, with noise identification, EDF and 68.3 % bounds.
pub fn oadev_curve(series: Series, tau0_s: f64, ms: &[usize]) -> Result<AllanCurve, AllanError> {
    allan_curve(series, tau0_s, ms, true)
}

/// Non-overlapping Allan deviation curve (Stable32 "Allan"), otherwise as
/// [`oadev_curve`].
pub fn adev_curve(series: Series, tau0_s: f64, ms: &[usize]) -> Result<AllanCurve, AllanError> {
    allan_curve(series, tau0_s, ms, false)
}

/// Phase points from which a curve's taus are computed in parallel: a
/// whole run, well above any frame of the paper's workload (20 s at
/// 500 Hz: 10 001 points).
const PARALLEL_FROM_PHASE: usize = 1 << 17;

fn allan_curve(
    series: Series,
    tau0_s: f64,
    ms: &[usize],
    overlapping: bool,
) -> Result<AllanCurve, AllanError> {
    let phase = series.to_phase(tau0_s)?;
    let n = phase.len();
    if let Some(&m) = ms.iter().find(|&&m| m == 0 || n < 2 * m + 1) {
        return Err(AllanError::InvalidAveragingFactor { m, n_phase: n });
    }
    let point = |&m: &usize| {
        let (dev, n_terms) = if overlapping {
            oadev_unchecked(&phase, tau0_s, m)
        } else {
            adev_unchecked(&phase, tau0_s, m)
        };
        let alpha = identify_from_phase(&phase, m, overlapping, dev * tau0_s).alpha;
        let edf = greenhall_edf(alpha, 2, m, n, overlapping, false);
        let (lo, hi) = chi2_bounds(dev, edf, CONFIDENCE_68);
        Point {
            dev,
            lo,
            hi,
            n_terms,
            alpha,
            edf,
        }
    };
    // Callers run frames in parallel, so a frame's taus stay on one
    // thread. A whole run's taus are spread over the cores: otherwise the
    // whole-run curves of 3 axes on 2 cores take two rounds, one core idle
    // in the second. Each tau is computed alone either way, so the result
    // is the same bit for bit.
    let points: Vec<Point> = if n >= PARALLEL_FROM_PHASE {
        ms.par_iter().map(point).collect()
    } else {
        ms.iter().map(point).collect()
    };
    Ok(AllanCurve {
        tau_s: ms.iter().map(|&m| m as f64 * tau0_s).collect(),
        m: ms.to_vec(),
        adev: points.iter().map(|p| p.dev).collect(),
        adev_lo: points.iter().map(|p| p.lo).collect(),
        adev_hi: points.iter().map(|p| p.hi).collect(),
        n_terms: points.iter().map(|p| p.n_terms).collect(),
        alpha: points.iter().map(|p| p.alpha).collect(),
        edf: points.iter().map(|p| p.edf).collect(),
        n_phase: n,
    })
}

struct Point {
    dev: f64,
    lo: f64,
    hi: f64,
    n_terms: usize,
    alpha: i32,
    edf: f64,
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    use super::*;
    use crate::allan::deviation::oadev;

    #[test]
    fn a_long_curve_is_the_same_on_one_thread_or_many_and_matches_each_tau_alone() {
        // White rate noise, long enough for the taus to run in parallel.
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let noise = Normal::new(0.0, 1.0).unwrap();
        let rate: Vec<f64> = (0..PARALLEL_FROM_PHASE + 5000)
            .map(|_| noise.sample(&mut rng))
            .collect();
        let ms = [1, 2, 5, 10, 50, 100, 1000, 10_000, 50_000];
        let curve = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| oadev_curve(Series::Rate(&rate), 0.01, &ms).unwrap())
        };
        let one = curve(1);
        assert_eq!(one, curve(4));
        let phase = Series::Rate(&rate).to_phase(0.01).unwrap();
        for (k, &m) in ms.iter().enumerate() {
            let (dev, n) = oadev(&phase, 0.01, m).unwrap();
            assert_eq!((one.adev[k], one.n_terms[k]), (dev, n), "m = {m}");
            assert!(one.adev_lo[k] < dev && dev < one.adev_hi[k]);
        }
    }
}
