//! One-call API: [`forecast()`] fits the classic or the improved GM(1,1) to the
//! training part of a series (all but the last `holdout` values), forecasts
//! `horizon` values after it, measures accuracy (eqs. 10-15, Table 2) in
//! sample and, with a holdout, out of sample.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::accuracy::posterior_check;
use super::improved::{
    ImprovedParams, Processed, fit_improved, one_step_prediction, smoothed_target,
};
use super::{
    Accuracy, Gm11, GreyError, LevelRatioTest, MIN_POINTS, RequestError, ResidualCorrection,
    ResidualSkip, check_finite, level_ratio_test,
};

/// Largest accepted forecast horizon.
pub const MAX_HORIZON: usize = 10_000;

/// Steps forecast when a request does not say: the fleet question's "within
/// 30 frames". The HTTP API, the CLI and the forecast cache use it.
pub const DEFAULT_HORIZON: usize = 30;

/// Which model to run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Model {
    /// Plain GM(1,1), eqs. 1-9, on the given numbers.
    #[default]
    Classic,
    /// The improved model of section 3.2.
    Improved,
}

impl FromStr for Model {
    type Err = GreyError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "classic" => Ok(Self::Classic),
            "improved" => Ok(Self::Improved),
            other => Err(GreyError::InvalidParameter {
                parameter: "model",
                reason: format!("expected \"classic\" or \"improved\", got {other:?}"),
            }),
        }
    }
}

impl fmt::Display for Model {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Classic => "classic",
            Self::Improved => "improved",
        })
    }
}

/// What to run.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct ForecastRequest {
    pub model: Model,
    /// Values to forecast after the training part (<= [`MAX_HORIZON`]).
    pub horizon: usize,
    /// Last values held out for validation (0, or 2..len-4).
    pub holdout: usize,
    /// Used by [`Model::Improved`] only.
    pub improved: ImprovedParams,
}

/// In-sample accuracy of a fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitAccuracy {
    /// C over k = 1..n.
    pub c_ratio: f64,
    /// C with S1 and S2 both over k = 2..n (the paper's improved-model C).
    pub c_ratio_excl_first: f64,
    pub p_small_error: f64,
    pub grade: u8,
    pub grade_p: u8,
    pub mape: Option<f64>,
}

impl FitAccuracy {
    fn of(actual: &[f64], fitted: &[f64]) -> Result<Self, GreyError> {
        let all = posterior_check(actual, fitted)?;
        let rest = posterior_check(
            actual.get(1..).unwrap_or_default(),
            fitted.get(1..).unwrap_or_default(),
        )?;
        Ok(Self {
            c_ratio: all.c_ratio,
            c_ratio_excl_first: rest.c_ratio,
            p_small_error: all.p_small_error,
            grade: all.grade,
            grade_p: all.grade_p,
            mape: all.mape,
        })
    }
}

/// What validation predictions are compared with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Against {
    /// The measured held-out values.
    Raw,
    /// The smoothed series (outliers repaired, wavelet-smoothed over the whole
    /// series, breakpoints left in place): the paper's likely convention,
    /// flattering because the noise is removed from the target.
    Smoothed,
}

/// Out-of-sample accuracy over the held-out points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Validation {
    pub against: Against,
    /// Population std of e over the K points / population std of the K targets.
    pub c_ratio: f64,
    pub p_small_error: f64,
    pub grade: u8,
    pub grade_p: u8,
    pub mape: Option<f64>,
    pub s1: f64,
    pub s2: f64,
    pub actual: Vec<f64>,
    pub predicted: Vec<f64>,
}

impl Validation {
    fn of(against: Against, actual: &[f64], predicted: Vec<f64>) -> Result<Self, GreyError> {
        let Accuracy {
            s1,
            s2,
            c_ratio,
            p_small_error,
            grade,
            grade_p,
            mape,
        } = posterior_check(actual, &predicted)?;
        Ok(Self {
            against,
            c_ratio,
            p_small_error,
            grade,
            grade_p,
            mape,
            s1,
            s2,
            actual: actual.to_vec(),
            predicted,
        })
    }
}

/// Diagnostics of the improved model.
#[derive(Debug, Clone, Serialize)]
pub struct ImprovedDiagnostics {
    /// Anomalies, repaired and smoothed series, level-ratio test and shift.
    #[serde(flatten)]
    pub processed: Processed,
    /// The level-ratio shift constant c (also in `level_ratio.shift`).
    pub shift_constant: f64,
    pub window: usize,
    /// Residual model of the last training window (eqs. 16-18), if applied.
    pub residual: Option<ResidualCorrection>,
    pub residual_skipped: Option<ResidualSkip>,
    /// In-sample accuracy against the smoothed measured training series
    /// (outliers repaired, smoothed, breakpoints kept) instead of the raw one.
    pub fit_vs_smoothed: FitAccuracy,
}

/// Everything the CLI prints for one forecast.
#[derive(Debug, Clone, Serialize)]
pub struct ForecastReport {
    pub model: Model,
    /// Training length n = len - holdout.
    pub n_train: usize,
    pub holdout: usize,
    pub horizon: usize,
    /// Development coefficient. Classic: of the (positivity-shifted) training
    /// series; improved: of the last training window's modelled series
    /// (smoothed + level-ratio shift).
    pub a: f64,
    /// Grey input, same series as `a`.
    pub b: f64,
    /// n in-sample values.
    pub fitted: Vec<f64>,
    /// `horizon` values after the training part.
    pub forecast: Vec<f64>,
    /// In-sample accuracy against the raw training series (improved under
    /// Truncate: over the modelled points only).
    #[serde(flatten)]
    pub accuracy: FitAccuracy,
    /// Level-ratio test of the raw training series (diagnostic only).
    pub level_ratio: LevelRatioTest,
    /// Classic only: constant added so that all values are positive (0 if
    /// they already are); a and b refer to the shifted series.
    pub positivity_shift: f64,
    /// Classic: K-step forecast vs the raw held-out values. Improved: rolling
    /// one-step forecasts from the data before each point, vs the raw values.
    pub validation: Option<Validation>,
    /// Improved only: the same predictions against the smoothed series.
    pub validation_smoothed: Option<Validation>,
    pub improved: Option<ImprovedDiagnostics>,
}

/// Constant making every value positive: 0 if all are; otherwise the shifted
/// minimum equals the range (|min| for a constant series, 1 for all zeros).
pub fn positivity_shift(x: &[f64]) -> f64 {
    let min = x.iter().copied().fold(f64::INFINITY, f64::min);
    let max = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if min > 0.0 {
        return 0.0;
    }
    let range = max - min;
    let floor = if range > 0.0 {
        range
    } else if min != 0.0 {
        min.abs()
    } else {
        1.0
    };
    floor - min
}

fn check_request(series: &[f64], req: &ForecastRequest) -> Result<usize, GreyError> {
    if req.horizon > MAX_HORIZON {
        return Err(GreyError::Request(RequestError::HorizonTooLarge {
            horizon: req.horizon,
            max: MAX_HORIZON,
        }));
    }
    if series.len() < MIN_POINTS {
        return Err(GreyError::TooFewPoints {
            parameter: "series",
            min: MIN_POINTS,
            got: series.len(),
        });
    }
    check_finite("series", series)?;
    if req.holdout >= series.len() {
        return Err(GreyError::Request(RequestError::HoldoutTooLarge {
            holdout: req.holdout,
            len: series.len(),
        }));
    }
    if req.holdout == 1 {
        return Err(GreyError::Request(RequestError::HoldoutOfOne));
    }
    let n = series.len() - req.holdout;
    if n < MIN_POINTS {
        return Err(GreyError::TooFewPoints {
            parameter: "holdout",
            min: MIN_POINTS,
            got: n,
        });
    }
    Ok(n)
}

/// Fits `req.model` to `series` and reports fit, forecast and validation.
pub fn forecast(series: &[f64], req: &ForecastRequest) -> Result<ForecastReport, GreyError> {
    let n = check_request(series, req)?;
    let (train, test) = series.split_at(n);
    match req.model {
        Model::Classic => classic(train, test, req),
        Model::Improved => improved(series, train, test, req),
    }
}

fn classic(
    train: &[f64],
    test: &[f64],
    req: &ForecastRequest,
) -> Result<ForecastReport, GreyError> {
    let c = positivity_shift(train);
    let shifted: Vec<f64> = train.iter().map(|v| v + c).collect();
    let gm = Gm11::fit(&shifted)?;
    let unshift = |v: Vec<f64>| -> Vec<f64> { v.into_iter().map(|x| x - c).collect() };
    let fitted = unshift(gm.fitted());
    let forecast = unshift(gm.forecast(req.horizon)?);
    let validation = if test.is_empty() {
        None
    } else {
        Some(Validation::of(
            Against::Raw,
            test,
            unshift(gm.forecast(test.len())?),
        )?)
    };
    Ok(ForecastReport {
        model: Model::Classic,
        n_train: train.len(),
        holdout: test.len(),
        horizon: req.horizon,
        a: gm.a,
        b: gm.b,
        accuracy: FitAccuracy::of(train, &fitted)?,
        fitted,
        forecast,
        level_ratio: level_ratio_test(train),
        positivity_shift: c,
        validation,
        validation_smoothed: None,
        improved: None,
    })
}

fn improved(
    series: &[f64],
    train: &[f64],
    test: &[f64],
    req: &ForecastRequest,
) -> Result<ForecastReport, GreyError> {
    let p = &req.improved;
    let n = train.len();
    let fit = fit_improved(train, p, req.horizon)?;
    let window = fit.window;
    let from = fit.fitted_from;
    let modelled_fit = fit.fitted.get(from..).unwrap_or_default();
    let accuracy = FitAccuracy::of(train.get(from..).unwrap_or_default(), modelled_fit)?;
    let train_target = smoothed_target(train, p)?;
    let fit_vs_smoothed =
        FitAccuracy::of(train_target.get(from..).unwrap_or_default(), modelled_fit)?;
    let (validation, validation_smoothed) = if test.is_empty() {
        (None, None)
    } else {
        let predicted = (n..series.len())
            .map(|j| one_step_prediction(&series[..j], p, window))
            .collect::<Result<Vec<f64>, GreyError>>()?;
        let target = smoothed_target(series, p)?;
        let smoothed_test = target.get(n..).unwrap_or_default();
        (
            Some(Validation::of(Against::Raw, test, predicted.clone())?),
            Some(Validation::of(Against::Smoothed, smoothed_test, predicted)?),
        )
    };
    Ok(ForecastReport {
        model: Model::Improved,
        n_train: n,
        holdout: test.len(),
        horizon: req.horizon,
        a: fit.model.gm.a,
        b: fit.model.gm.b,
        fitted: fit.fitted,
        forecast: fit.forecast,
        accuracy,
        level_ratio: level_ratio_test(train),
        positivity_shift: 0.0,
        validation,
        validation_smoothed,
        improved: Some(ImprovedDiagnostics {
            shift_constant: fit.processed.shift(),
            window: fit.window,
            residual: fit.model.correction.clone(),
            residual_skipped: fit.model.skipped.clone(),
            fit_vs_smoothed,
            processed: fit.processed,
        }),
    })
}
