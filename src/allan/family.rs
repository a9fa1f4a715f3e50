//! The deviations a user can print beside the fit's overlapping ADEV, named
//! as allantools names them (`oadev`, `mdev`, `hdev`, `ohdev`, `tdev`,
//! `totdev`), each with allantools' estimator and term count, Stable32's
//! per-tau noise identification and the EDF that NIST SP 1065 gives for it:
//!
//! | deviation | estimator (SP 1065) | EDF |
//! |---|---|---|
//! | oadev | eq. 11 | Greenhall & Riley, d = 2, overlapping |
//! | mdev | eq. 14 | Greenhall & Riley, d = 2, modified |
//! | tdev | eq. 15: tau MDEV / sqrt 3 | as mdev |
//! | hdev | eq. 17 | Greenhall & Riley, d = 3, non-overlapping |
//! | ohdev | eq. 18 | Greenhall & Riley, d = 3, overlapping |
//! | totdev | eq. 25 | table 7: b N/m - c for FM noise; table 5 for PM noise |
//!
//! The Hadamard deviations take three differences, so a linear drift of the
//! rate (a ramp) cancels in them: they are the ones to read on a gyro whose
//! bias still warms up. TDEV has the unit of the phase (arcsec for a gyro),
//! every other deviation that of the rate.

use std::fmt;
use std::str::FromStr;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::AllanError;
use super::confidence::{CONFIDENCE_68, chi2_bounds};
use super::deviation::{
    Series, adev_unchecked, hdev_unchecked, mdev_unchecked, oadev_unchecked, totdev_unchecked,
};
use super::edf::greenhall_edf;
use super::noise_id::identify_from_phase;

/// One of the deviations of allantools' API.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Deviation {
    Oadev,
    Mdev,
    Hdev,
    Ohdev,
    Tdev,
    Totdev,
}

/// A deviation name that is none of [`Deviation::ALL`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown deviation {given:?}; expected one of oadev, mdev, hdev, ohdev, tdev, totdev")]
pub struct UnknownDeviation {
    pub given: String,
}

impl Deviation {
    pub const ALL: [Deviation; 6] = [
        Deviation::Oadev,
        Deviation::Mdev,
        Deviation::Hdev,
        Deviation::Ohdev,
        Deviation::Tdev,
        Deviation::Totdev,
    ];

    /// allantools' name of the deviation.
    pub fn as_str(self) -> &'static str {
        match self {
            Deviation::Oadev => "oadev",
            Deviation::Mdev => "mdev",
            Deviation::Hdev => "hdev",
            Deviation::Ohdev => "ohdev",
            Deviation::Tdev => "tdev",
            Deviation::Totdev => "totdev",
        }
    }

    /// Whether the deviation is of the phase (TDEV) rather than the rate.
    pub fn is_of_phase(self) -> bool {
        self == Deviation::Tdev
    }

    /// Number of terms the deviation averages at `m` over `n_phase` phase
    /// points (allantools keeps a tau with two or more: `remove_small_ns`).
    fn terms(self, m: usize, n_phase: usize) -> usize {
        let n = n_phase;
        match self {
            Deviation::Oadev => n.saturating_sub(2 * m),
            Deviation::Mdev | Deviation::Tdev => (n + 1).saturating_sub(3 * m),
            Deviation::Ohdev => n.saturating_sub(3 * m),
            Deviation::Hdev if n > 3 * m => (n - 1 - 3 * m) / m + 1,
            Deviation::Hdev => 0,
            Deviation::Totdev if m < n => n.saturating_sub(2),
            Deviation::Totdev => 0,
        }
    }

    /// The deviation at `m` on validated phase with at least two terms.
    fn value(self, phase: &[f64], tau0_s: f64, m: usize) -> (f64, usize) {
        match self {
            Deviation::Oadev => oadev_unchecked(phase, tau0_s, m),
            Deviation::Mdev => mdev_unchecked(phase, tau0_s, m),
            Deviation::Tdev => {
                // SP 1065 eq. 15.
                let (mdev, n) = mdev_unchecked(phase, tau0_s, m);
                (m as f64 * tau0_s * mdev / 3f64.sqrt(), n)
            }
            Deviation::Hdev => hdev_unchecked(phase, tau0_s, m, m),
            Deviation::Ohdev => hdev_unchecked(phase, tau0_s, m, 1),
            Deviation::Totdev => totdev_unchecked(phase, tau0_s, m),
        }
    }

    /// Equivalent degrees of freedom at `m` of a record of `n_phase` phase
    /// points for noise exponent `alpha`; NaN where undefined.
    pub fn edf(self, alpha: i32, m: usize, n_phase: usize) -> f64 {
        match self {
            Deviation::Oadev => greenhall_edf(alpha, 2, m, n_phase, true, false),
            Deviation::Mdev | Deviation::Tdev => greenhall_edf(alpha, 2, m, n_phase, true, true),
            Deviation::Hdev => greenhall_edf(alpha, 3, m, n_phase, false, false),
            Deviation::Ohdev => greenhall_edf(alpha, 3, m, n_phase, true, false),
            Deviation::Totdev => totdev_edf(alpha, m, n_phase),
        }
    }
}

impl fmt::Display for Deviation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Deviation {
    type Err = UnknownDeviation;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Deviation::ALL
            .into_iter()
            .find(|d| d.as_str() == s.trim().to_ascii_lowercase())
            .ok_or_else(|| UnknownDeviation {
                given: s.to_string(),
            })
    }
}

/// EDF of the total variance. FM noise: NIST SP 1065 table 7,
/// edf = b (T / tau) - c with T / tau = N / m. PM noise, for which the table
/// has no row (TOTVAR then behaves as AVAR): the simple AVAR EDF of table 5,
/// as allantools' `edf_totdev` falls back to.
fn totdev_edf(alpha: i32, m: usize, n_phase: usize) -> f64 {
    let (n, mf) = (n_phase as f64, m as f64);
    match alpha {
        0 => 1.50 * n / mf,
        -1 => 1.17 * n / mf - 0.22,
        -2 => 0.93 * n / mf - 0.36,
        2 => (n + 1.0) * (n - 2.0 * mf) / (2.0 * (n - mf)),
        1 => {
            let a = (n - 1.0) / (2.0 * mf);
            let b = (2.0 * mf + 1.0) * (n - 1.0) / 4.0;
            (a.ln() * b.ln()).sqrt().exp()
        }
        _ => f64::NAN,
    }
}

/// A deviation curve with 68.3 % chi-square bounds, one entry per kept
/// averaging factor in every vector. `dev`, `lo` and `hi` are in the rate
/// unit of the input, or for TDEV in the rate unit times seconds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeviationCurve {
    pub deviation: Deviation,
    pub tau_s: Vec<f64>,
    pub m: Vec<usize>,
    /// Number of terms averaged (allantools' `ns`).
    pub n_terms: Vec<usize>,
    /// Identified power-law noise exponent (Stable32's procedure).
    pub alpha: Vec<i32>,
    pub edf: Vec<f64>,
    pub dev: Vec<f64>,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    /// Number of phase points the curve was computed from.
    pub n_phase: usize,
}

/// Phase points from which a curve's taus are computed in parallel (as
/// for the Allan curve: whole runs, not frames).
const PARALLEL_FROM_PHASE: usize = 1 << 17;

/// The `deviation` of `series` at averaging factors `ms`. Factors with
/// fewer than two terms, or too long for the noise identification
/// (N < 2m + 1), are left out, as allantools leaves out the first.
pub fn deviation_curve(
    series: Series,
    tau0_s: f64,
    ms: &[usize],
    deviation: Deviation,
) -> Result<DeviationCurve, AllanError> {
    let phase = series.to_phase(tau0_s)?;
    let n = phase.len();
    let kept: Vec<usize> = ms
        .iter()
        .copied()
        .filter(|&m| m >= 1 && 2 * m < n && deviation.terms(m, n) >= 2)
        .collect();
    let overlapping = deviation != Deviation::Hdev;
    let point = |&m: &usize| {
        let (dev, n_terms) = deviation.value(&phase, tau0_s, m);
        // The noise identification reads the Allan deviation of the same
        // overlap, as the Allan curve passes it (curve.rs).
        let allan = match deviation {
            Deviation::Oadev => dev,
            Deviation::Hdev => adev_unchecked(&phase, tau0_s, m).0,
            _ => oadev_unchecked(&phase, tau0_s, m).0,
        };
        let alpha = identify_from_phase(&phase, m, overlapping, allan * tau0_s).alpha;
        let edf = deviation.edf(alpha, m, n);
        let (lo, hi) = chi2_bounds(dev, edf, CONFIDENCE_68);
        (dev, n_terms, alpha, edf, lo, hi)
    };
    let points: Vec<_> = if n >= PARALLEL_FROM_PHASE {
        kept.par_iter().map(point).collect()
    } else {
        kept.iter().map(point).collect()
    };
    Ok(DeviationCurve {
        deviation,
        tau_s: kept.iter().map(|&m| m as f64 * tau0_s).collect(),
        n_terms: points.iter().map(|p| p.1).collect(),
        alpha: points.iter().map(|p| p.2).collect(),
        edf: points.iter().map(|p| p.3).collect(),
        dev: points.iter().map(|p| p.0).collect(),
        lo: points.iter().map(|p| p.4).collect(),
        hi: points.iter().map(|p| p.5).collect(),
        m: kept,
        n_phase: n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_an_unknown_one_is_named() {
        for d in Deviation::ALL {
            assert_eq!(d.as_str().parse::<Deviation>(), Ok(d));
        }
        assert_eq!("HDEV".parse::<Deviation>(), Ok(Deviation::Hdev));
        let err = "theo1".parse::<Deviation>().unwrap_err();
        assert!(err.to_string().contains("\"theo1\""), "{err}");
    }

    #[test]
    fn term_counts_follow_allantools() {
        // 101 phase points, m = 10: oadev 81, mdev 72, ohdev 71, hdev
        // len(x[30::10]) = 8, totdev N - 2 = 99.
        let n = 101;
        let got: Vec<usize> = Deviation::ALL.iter().map(|d| d.terms(10, n)).collect();
        assert_eq!(got, vec![81, 72, 8, 71, 72, 99]);
        assert_eq!(Deviation::Hdev.terms(34, n), 0);
        assert_eq!(Deviation::Hdev.terms(25, n), 2);
        assert_eq!(Deviation::Hdev.terms(26, n), 1);
    }

    #[test]
    fn hadamard_ignores_a_rate_ramp_that_allan_does_not() {
        // A pure linear rate drift: phase quadratic in time. The third
        // difference of a quadratic is zero; the second is not.
        let rate: Vec<f64> = (0..2000).map(|i| 0.01 * i as f64).collect();
        let ms = [1, 10, 100];
        let h = deviation_curve(Series::Rate(&rate), 1.0, &ms, Deviation::Ohdev).unwrap();
        let a = deviation_curve(Series::Rate(&rate), 1.0, &ms, Deviation::Oadev).unwrap();
        for (k, &m) in ms.iter().enumerate() {
            assert!(h.dev[k] < 1e-9, "ohdev {}", h.dev[k]);
            // ADEV of a drift D is D tau / sqrt 2 (SP 1065 section 5.2.2).
            let expected = 0.01 * m as f64 / 2f64.sqrt();
            assert!(
                (a.dev[k] / expected - 1.0).abs() < 1e-9,
                "oadev {}",
                a.dev[k]
            );
        }
    }

    #[test]
    fn taus_without_two_terms_are_left_out() {
        let rate: Vec<f64> = (0..100).map(|i| ((i * 7919) % 13) as f64).collect();
        let c =
            deviation_curve(Series::Rate(&rate), 1.0, &[1, 10, 30, 40], Deviation::Hdev).unwrap();
        // 101 phase points: hdev at m = 30 has len(x[90::30]) = 1 term.
        assert_eq!(c.m, vec![1, 10]);
        assert!(c.lo.iter().zip(&c.dev).all(|(lo, d)| lo < d));
    }
}
