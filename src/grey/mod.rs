//! Grey GM(1,1) forecasting of coefficient series (Li, Wang, Shen 2020,
//! "Prediction of the random error of a laser gyroscope using the modified
//! GM(1,1) model", Acta Optica Sinica 40(12) 1204001; "the paper" below).
//!
//! - [`gm11`]: the classic model, eqs. 1-9, solved by QR with an
//!   `expm1`-stable time response.
//! - [`accuracy`]: posterior variance ratio C and small-error probability P,
//!   eqs. 10-15 and Table 2.
//! - [`level_ratio`]: the level-ratio (class-ratio) admissibility test and the
//!   minimal shift that makes a series pass (section 3.2 step 1).
//! - [`preprocess`]: repair of detected outliers and breakpoints.
//! - [`residual`]: residual-correction GM(1,1), eqs. 16-18.
//! - [`rolling`]: the rolling ("metabolic") GM of section 3.2 step 3.
//! - [`improved`]: the whole improved pipeline of section 3.2.
//! - [`baseline`]: the naive forecasts (mean, last value, line) and MAE.
//! - [`shift`]: the level-shift model (one change point).
//! - [`models`]: every forecasting model behind one call.
//! - [`auto`]: the choice of `model=auto` by a noise-aware criterion.
//! - [`interval`]: bootstrap prediction intervals and threshold crossing.
//! - [`signal`]: C, P and grade against the signal (errors in variables).
//! - [`mod@forecast`]: the one-call API, [`forecast()`], and its report.

pub mod accuracy;
pub mod auto;
pub mod baseline;
pub mod forecast;
pub mod gm11;
pub mod improved;
pub mod interval;
pub mod level_ratio;
pub mod models;
pub mod preprocess;
pub mod residual;
pub mod rolling;
pub mod selection;
pub mod shift;
pub mod signal;

pub use accuracy::{Accuracy, grade_from_c, grade_from_p, posterior_check};
pub use forecast::{
    Against, DEFAULT_HORIZON, FitAccuracy, ForecastReport, ForecastRequest, MAX_HORIZON, Model,
    Validation, forecast,
};
pub use gm11::{Gm11, MAX_ABS_A, MIN_POINTS};
pub use improved::{ImprovedFit, ImprovedParams, Processed};
pub use interval::{Band, Crossing, FirstCrossing, IntervalParams, Intervals};
pub use level_ratio::{
    LevelRatioShift, LevelRatioTest, level_ratio_test, minimal_level_ratio_shift,
};
pub use models::Concrete;
pub use preprocess::BreakpointPolicy;
pub use residual::{CorrectedGm, ResidualCorrection, ResidualSkip};
pub use signal::{SignalAccuracy, grade_label};

use crate::wavelet::WaveletError;

/// Version of the forecasting method: part of the digest of every
/// precomputed forecast report's inputs, so that reports computed before
/// a change are computed again rather than served. Bump it with any change
/// that alters a forecast of the same history.
pub const METHOD_VERSION: u32 = 1;

/// Everything that can go wrong in the grey module. Each variant names the
/// offending parameter.
#[derive(Debug, Clone, thiserror::Error)]
pub enum GreyError {
    #[error("{parameter}: GM(1,1) needs at least {min} points, got {got}")]
    TooFewPoints {
        parameter: &'static str,
        min: usize,
        got: usize,
    },
    #[error("{parameter}: value {value} at index {index} is not finite")]
    NonFinite {
        parameter: &'static str,
        index: usize,
        value: f64,
    },
    #[error("{parameter}: value {value} at index {index} is not positive (GM(1,1) needs x > 0)")]
    NonPositive {
        parameter: &'static str,
        index: usize,
        value: f64,
    },
    /// The request's own parameters cannot be met, whatever the series.
    #[error("{parameter}: {0}", parameter = .0.parameter())]
    Request(RequestError),
    #[error("{parameter}: development coefficient a = {a} has |a| >= 2, GM(1,1) is not meaningful")]
    DevelopmentCoefficient { parameter: &'static str, a: f64 },
    #[error("{parameter}: least-squares system is rank deficient or non-finite ({reason})")]
    Degenerate {
        parameter: &'static str,
        reason: String,
    },
    #[error("horizon: forecast overflows (non-finite) at step {step}")]
    Overflow { step: usize },
    #[error("{parameter}: {reason}")]
    InvalidParameter {
        parameter: &'static str,
        reason: String,
    },
    #[error("{parameter}: lengths differ ({left} vs {right})")]
    LengthMismatch {
        parameter: &'static str,
        left: usize,
        right: usize,
    },
    #[error("wavelet: {0}")]
    Wavelet(#[from] WaveletError),
}

/// A forecast request that cannot be met: its parameter is a field, so
/// callers name it without reading the message.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RequestError {
    #[error("{holdout} must be smaller than the series length {len}")]
    HoldoutTooLarge { holdout: usize, len: usize },
    #[error("must be 0 or at least 2 (C needs the spread of the held-out values), got 1")]
    HoldoutOfOne,
    #[error("{horizon} exceeds the maximum {max}")]
    HorizonTooLarge { horizon: usize, max: usize },
}

impl RequestError {
    /// The request parameter at fault.
    pub fn parameter(&self) -> &'static str {
        match self {
            RequestError::HoldoutTooLarge { .. } | RequestError::HoldoutOfOne => "holdout",
            RequestError::HorizonTooLarge { .. } => "horizon",
        }
    }
}

/// First non-finite value of `x`, as an error naming `parameter`.
pub(crate) fn check_finite(parameter: &'static str, x: &[f64]) -> Result<(), GreyError> {
    match x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((index, &value)) => Err(GreyError::NonFinite {
            parameter,
            index,
            value,
        }),
        None => Ok(()),
    }
}
