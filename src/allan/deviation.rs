//! Allan-family deviations from phase (accumulated angle) data, O(N) per
//! averaging factor: overlapping ADEV (NIST SP 1065 eq. 11), non-overlapping
//! ADEV (eq. 7 written on phase, Stable32's "Allan"), modified ADEV
//! (eq. 14, used by noise identification), the Hadamard deviation in both
//! forms (eqs. 17-18) and the total deviation (eq. 25), plus the rate ->
//! phase integration they all start from.

use std::borrow::Cow;

use super::AllanError;

/// A uniformly sampled record, either rate ("frequency data", e.g. deg/h) or
/// phase (its time integral, e.g. deg; NIST SP 1065 x(t)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Series<'a> {
    Rate(&'a [f64]),
    Phase(&'a [f64]),
}

impl<'a> Series<'a> {
    /// Phase points of the series (rate is integrated by [`phase_from_rate`]).
    /// Checks that every value is finite.
    pub fn to_phase(&self, tau0_s: f64) -> Result<Cow<'a, [f64]>, AllanError> {
        check_tau0(tau0_s)?;
        let data = match self {
            Series::Rate(r) | Series::Phase(r) => *r,
        };
        if let Some((index, &value)) = data.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(AllanError::NonFinite { index, value });
        }
        Ok(match self {
            Series::Rate(r) => Cow::Owned(phase_from_rate(r, tau0_s)),
            Series::Phase(x) => Cow::Borrowed(*x),
        })
    }

    /// Number of phase points the series corresponds to.
    pub fn n_phase(&self) -> usize {
        match self {
            Series::Rate(r) => r.len() + 1,
            Series::Phase(x) => x.len(),
        }
    }
}

/// Phase x(0) = 0, x(k) = tau0 * sum_{i<k} (rate(i) - mean), length n + 1
/// (NIST SP 1065 eq. 4 with the mean removed first, which keeps full
/// precision under a large offset such as a 10 MHz carrier or an Earth-rate
/// bias; the mean cancels in every second difference). Neumaier-compensated
/// sums for both the mean and the running total.
pub fn phase_from_rate(rate: &[f64], tau0_s: f64) -> Vec<f64> {
    let mut phase = Vec::with_capacity(rate.len() + 1);
    phase.push(0.0);
    if rate.is_empty() {
        return phase;
    }
    let mut total = Neumaier::default();
    rate.iter().for_each(|&r| total.add(r));
    let mean = total.value() / rate.len() as f64;
    let mut running = Neumaier::default();
    for &r in rate {
        running.add(r - mean);
        phase.push(running.value() * tau0_s);
    }
    phase
}

/// Overlapping Allan deviation at tau = m tau0, NIST SP 1065 eq. 11:
/// `sigma^2 = sum_{i=0}^{N-2m-1} (x[i+2m] - 2x[i+m] + x[i])^2 / (2 (N-2m) tau^2)`.
/// Returns (deviation, number of terms N - 2m).
pub fn oadev(phase: &[f64], tau0_s: f64, m: usize) -> Result<(f64, usize), AllanError> {
    check(phase, tau0_s, m)?;
    Ok(oadev_unchecked(phase, tau0_s, m))
}

/// Non-overlapping Allan deviation (second differences at stride m, as
/// Stable32's "Allan"), NIST SP 1065 eq. 7 on phase. Returns (deviation,
/// number of terms floor((N-1)/m) - 1).
pub fn adev(phase: &[f64], tau0_s: f64, m: usize) -> Result<(f64, usize), AllanError> {
    check(phase, tau0_s, m)?;
    Ok(adev_unchecked(phase, tau0_s, m))
}

/// Modified Allan deviation, NIST SP 1065 eq. 14; needs N - 3m + 1 >= 1.
/// Returns (deviation, number of terms N - 3m + 1).
pub fn mdev(phase: &[f64], tau0_s: f64, m: usize) -> Result<(f64, usize), AllanError> {
    check_tau0(tau0_s)?;
    let n = phase.len();
    if m == 0 || n < 3 * m {
        return Err(AllanError::InvalidAveragingFactor { m, n_phase: n });
    }
    Ok(mdev_unchecked(phase, tau0_s, m))
}

pub(crate) fn oadev_unchecked(phase: &[f64], tau0_s: f64, m: usize) -> (f64, usize) {
    let terms = phase.len() - 2 * m;
    let sum = sum_sq_second_diff(phase, m);
    let tau = m as f64 * tau0_s;
    ((sum / (2.0 * terms as f64)).sqrt() / tau, terms)
}

pub(crate) fn adev_unchecked(phase: &[f64], tau0_s: f64, m: usize) -> (f64, usize) {
    let terms = (phase.len() - 1) / m - 1;
    let sum: f64 = (0..terms)
        .map(|k| {
            let i = k * m;
            let d = phase[i + 2 * m] - 2.0 * phase[i + m] + phase[i];
            d * d
        })
        .sum();
    let tau = m as f64 * tau0_s;
    ((sum / (2.0 * terms as f64)).sqrt() / tau, terms)
}

pub(crate) fn mdev_unchecked(phase: &[f64], tau0_s: f64, m: usize) -> (f64, usize) {
    let n = phase.len();
    let terms = n - 3 * m + 1;
    let second = |i: usize| phase[i + 2 * m] - 2.0 * phase[i + m] + phase[i];
    // Running sum of m consecutive second differences.
    let mut window: f64 = (0..m).map(second).sum();
    let mut sum = window * window;
    for j in 1..terms {
        window += second(j + m - 1) - second(j - 1);
        sum += window * window;
    }
    let tau = m as f64 * tau0_s;
    let mf = m as f64;
    ((sum / (2.0 * terms as f64 * mf * mf)).sqrt() / tau, terms)
}

/// Hadamard deviation at stride `stride` (1: overlapping, NIST SP 1065
/// eq. 18; `m`: non-overlapping, eq. 17 written on phase, as allantools'
/// `calc_hdev_phase`): `sigma^2 = sum (x[i+3m] - 3x[i+2m] + 3x[i+m] - x[i])^2
/// / (6 n tau^2)` over the n starts i = 0, stride, 2 stride, ... with
/// i + 3m < N. Needs N >= 3m + 1. Returns (deviation, n).
pub(crate) fn hdev_unchecked(phase: &[f64], tau0_s: f64, m: usize, stride: usize) -> (f64, usize) {
    let terms = (phase.len() - 3 * m - 1) / stride + 1;
    let sum: f64 = (0..terms)
        .map(|k| {
            let i = k * stride;
            let d = phase[i + 3 * m] - 3.0 * phase[i + 2 * m] + 3.0 * phase[i + m] - phase[i];
            d * d
        })
        .sum();
    let tau = m as f64 * tau0_s;
    ((sum / (6.0 * terms as f64)).sqrt() / tau, terms)
}

/// Total deviation, NIST SP 1065 eq. 25: the overlapping second differences
/// centred on every interior point i = 1 .. N-2 of a series extended at
/// both ends by reflection, x*(-j) = 2x(0) - x(j) and
/// x*(N-1+j) = 2x(N-1) - x(N-1-j), divided by 2 tau^2 (N - 2). Needs
/// 1 <= m <= N - 1 and N >= 3. Returns (deviation, N - 2).
pub(crate) fn totdev_unchecked(phase: &[f64], tau0_s: f64, m: usize) -> (f64, usize) {
    let n = phase.len() as isize;
    let last = phase[phase.len() - 1];
    let extended = |j: isize| -> f64 {
        if j < 0 {
            2.0 * phase[0] - phase[(-j) as usize]
        } else if j >= n {
            2.0 * last - phase[(2 * (n - 1) - j) as usize]
        } else {
            phase[j as usize]
        }
    };
    let mi = m as isize;
    let sum: f64 = (1..n - 1)
        .map(|i| {
            let d = extended(i - mi) - 2.0 * phase[i as usize] + extended(i + mi);
            d * d
        })
        .sum();
    let terms = phase.len() - 2;
    let tau = m as f64 * tau0_s;
    ((sum / (2.0 * terms as f64)).sqrt() / tau, terms)
}

/// Sum of squared overlapping second differences; fixed-width lanes over
/// zipped chunks so the loop has no bounds checks and vectorises.
fn sum_sq_second_diff(x: &[f64], m: usize) -> f64 {
    const LANES: usize = 8;
    let terms = x.len() - 2 * m;
    let (a, b, c) = (&x[..terms], &x[m..m + terms], &x[2 * m..]);
    let mut acc = [0.0f64; LANES];
    let (ca, cb, cc) = (
        a.chunks_exact(LANES),
        b.chunks_exact(LANES),
        c.chunks_exact(LANES),
    );
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .zip(cc.remainder())
        .map(|((a, b), c)| (c - 2.0 * b + a).powi(2))
        .sum();
    for ((a, b), c) in ca.zip(cb).zip(cc) {
        for lane in 0..LANES {
            let d = c[lane] - 2.0 * b[lane] + a[lane];
            acc[lane] += d * d;
        }
    }
    acc.iter().sum::<f64>() + tail
}

pub(crate) fn check_tau0(tau0_s: f64) -> Result<(), AllanError> {
    if tau0_s.is_finite() && tau0_s > 0.0 {
        Ok(())
    } else {
        Err(AllanError::InvalidTau0(tau0_s))
    }
}

fn check(phase: &[f64], tau0_s: f64, m: usize) -> Result<(), AllanError> {
    check_tau0(tau0_s)?;
    let n = phase.len();
    if m == 0 || n < 2 * m + 1 {
        return Err(AllanError::InvalidAveragingFactor { m, n_phase: n });
    }
    Ok(())
}

/// Neumaier's compensated summation (improved Kahan).
#[derive(Default)]
struct Neumaier {
    sum: f64,
    compensation: f64,
}

impl Neumaier {
    fn add(&mut self, v: f64) {
        let t = self.sum + v;
        if self.sum.abs() >= v.abs() {
            self.compensation += (self.sum - t) + v;
        } else {
            self.compensation += (v - t) + self.sum;
        }
        self.sum = t;
    }

    fn value(&self) -> f64 {
        self.sum + self.compensation
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phase_of_constant_rate_is_flat() {
        let x = phase_from_rate(&[1e7; 5], 0.5);
        assert_eq!(x, vec![0.0; 6]);
    }

    #[test]
    fn linear_phase_has_zero_allan_deviation() {
        let x: Vec<f64> = (0..50).map(|i| 3.0 * i as f64).collect();
        assert_eq!(oadev(&x, 1.0, 4).map(|r| r.0), Ok(0.0));
        assert_eq!(adev(&x, 1.0, 4).map(|r| r.0), Ok(0.0));
        assert_eq!(mdev(&x, 1.0, 4).map(|r| r.0), Ok(0.0));
    }

    #[test]
    fn term_counts() {
        let x = vec![0.0; 101];
        assert_eq!(oadev(&x, 1.0, 10).map(|r| r.1), Ok(81));
        assert_eq!(adev(&x, 1.0, 10).map(|r| r.1), Ok(9));
        assert_eq!(mdev(&x, 1.0, 10).map(|r| r.1), Ok(72));
        assert!(oadev(&x, 1.0, 51).is_err());
        assert!(oadev(&x, 0.0, 1).is_err());
    }
}
