//! What to simulate: coefficients (practical units), their drift over the
//! recording, and the simulator's validation errors.

use serde::{Deserialize, Serialize};

use crate::fit::coefficients::{Coefficients, Term};

/// How one coefficient changes over the recording.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Drift {
    /// Linearly from the start value (first sample) to `to` (last sample).
    Linear { to: f64 },
    /// Multiplied by `factor` every `every_s` seconds.
    Steps { every_s: f64, factor: f64 },
}

/// Drift of each coefficient (`None`: constant).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct DriftSpec {
    #[serde(rename = "Q", default, skip_serializing_if = "Option::is_none")]
    pub q: Option<Drift>,
    #[serde(rename = "N", default, skip_serializing_if = "Option::is_none")]
    pub n: Option<Drift>,
    #[serde(rename = "B", default, skip_serializing_if = "Option::is_none")]
    pub b: Option<Drift>,
    #[serde(rename = "K", default, skip_serializing_if = "Option::is_none")]
    pub k: Option<Drift>,
    #[serde(rename = "R", default, skip_serializing_if = "Option::is_none")]
    pub r: Option<Drift>,
}

impl DriftSpec {
    /// The drift of `term`.
    pub fn get(&self, term: Term) -> Option<Drift> {
        match term {
            Term::Q => self.q,
            Term::N => self.n,
            Term::B => self.b,
            Term::K => self.k,
            Term::R => self.r,
        }
    }
}

/// Coefficients at the start of the recording and their drift.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct NoiseSpec {
    pub coefficients: Coefficients,
    #[serde(default)]
    pub drift: DriftSpec,
}

/// Why a simulation could not be run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimulateError {
    #[error("coefficient {name} must be finite and >= 0, got {value}")]
    InvalidCoefficient { name: &'static str, value: f64 },
    #[error("drift of {name}: {reason}")]
    InvalidDrift {
        name: &'static str,
        reason: &'static str,
    },
    #[error("{name} must be finite and > 0, got {value}")]
    InvalidExtra { name: &'static str, value: f64 },
    #[error("sample_rate_hz must be finite and > 0, got {0}")]
    InvalidSampleRate(f64),
    #[error("n_samples must be >= 2, got {0}")]
    TooFewSamples(usize),
    #[error("n_samples = {0} is too large to simulate")]
    TooManySamples(usize),
}

impl NoiseSpec {
    /// Checks every coefficient and drift.
    pub fn validate(&self) -> Result<(), SimulateError> {
        for t in Term::ALL {
            let value = self.coefficients.get(t);
            if !(value.is_finite() && value >= 0.0) {
                return Err(SimulateError::InvalidCoefficient {
                    name: t.name(),
                    value,
                });
            }
            let bad = |reason| SimulateError::InvalidDrift {
                name: t.name(),
                reason,
            };
            match self.drift.get(t) {
                Some(Drift::Linear { to }) if !(to.is_finite() && to >= 0.0) => {
                    return Err(bad("linear `to` must be finite and >= 0"));
                }
                Some(Drift::Steps { every_s, .. }) if !(every_s.is_finite() && every_s > 0.0) => {
                    return Err(bad("steps `every_s` must be finite and > 0"));
                }
                Some(Drift::Steps { factor, .. }) if !(factor.is_finite() && factor >= 0.0) => {
                    return Err(bad("steps `factor` must be finite and >= 0"));
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// Value of the coefficient of `term` at sample `i` of `n` sampled at
    /// `sample_rate_hz`.
    pub fn coefficient_at(&self, term: Term, i: usize, n: usize, sample_rate_hz: f64) -> f64 {
        let start = self.coefficients.get(term);
        match self.drift.get(term) {
            None => start,
            Some(Drift::Linear { to }) => {
                let f = if n > 1 {
                    i as f64 / (n - 1) as f64
                } else {
                    0.0
                };
                start + (to - start) * f
            }
            Some(Drift::Steps { every_s, factor }) => {
                let steps = (i as f64 / sample_rate_hz / every_s).floor();
                start * factor.powf(steps)
            }
        }
    }

    /// True when the coefficient of `term` is zero for the whole recording.
    pub fn is_silent(&self, term: Term) -> bool {
        let start = self.coefficients.get(term);
        match self.drift.get(term) {
            Some(Drift::Linear { to }) => start == 0.0 && to == 0.0,
            _ => start == 0.0,
        }
    }
}
