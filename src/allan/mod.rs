//! Allan deviation of a rate (or accumulated-angle) record per NIST SP 1065
//! (W. J. Riley, *Handbook of Frequency Stability Analysis*, 2008), with
//! Stable32-equivalent 68.3 % confidence bounds: per-tau power-law noise
//! identification, Greenhall & Riley (2003) equivalent degrees of freedom and
//! chi-square quantiles (SP 1065 section 5.6). Units are the caller's: rate
//! in any unit (deg/h for gyros), tau in seconds.
//!
//! `curve::oadev_curve` is the one-call entry point; the pieces are public
//! for callers that need them separately (e.g. the IEEE 952 fit uses the EDF).

pub mod confidence;
pub mod curve;
pub mod deviation;
pub mod edf;
pub mod family;
pub mod noise_id;
pub mod taus;

pub use confidence::{CONFIDENCE_68, chi2_bounds};
pub use curve::{AllanCurve, adev_curve, oadev_curve};
pub use deviation::{Series, adev, mdev, oadev, phase_from_rate};
pub use edf::greenhall_edf;
pub use family::{Deviation, DeviationCurve, UnknownDeviation, deviation_curve};
pub use noise_id::{
    MIN_LAG1_POINTS, NoiseEstimate, NoiseIdMethod, identify_noise, identify_noise_detailed,
};
pub use taus::{TauSpec, TauText, averaging_factors};

/// Errors of the Allan-deviation module; each names the offending parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AllanError {
    #[error("sample interval tau0_s must be positive and finite, got {0}")]
    InvalidTau0(f64),
    #[error("series too short: {what} needs at least {needed} points, got {got}")]
    TooShort {
        what: &'static str,
        needed: usize,
        got: usize,
    },
    #[error("series value at index {index} is not finite ({value})")]
    NonFinite { index: usize, value: f64 },
    #[error(
        "averaging factor m = {m} is invalid for {n_phase} phase points (need 1 <= m and N - 2m >= 1)"
    )]
    InvalidAveragingFactor { m: usize, n_phase: usize },
    #[error("tau = {tau_s} s is not usable: {reason}")]
    InvalidTau { tau_s: f64, reason: String },
    #[error("invalid tau specification {spec:?}: {reason}")]
    InvalidTauSpec { spec: String, reason: String },
}
