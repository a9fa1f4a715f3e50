//! One-call API: [`forecast()`] fits a model (classic or improved GM(1,1),
//! the line, the mean, a level shift, or the best of them by a noise-aware
//! information criterion) to the whole
//! series and forecasts `horizon` values past its end with prediction
//! intervals ([`super::interval`], widened for `auto` by its runners-up:
//! [`super::selection`]) and, given a threshold, the probability
//! of crossing it. Accuracy (eqs. 10-15, Table 2) is measured in sample
//! and, with a holdout, out of sample: a model fitted to all but the last
//! `holdout` values forecasts them, next to the naive baselines and, given
//! the points' standard errors, against the signal ([`super::signal`]).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::accuracy::posterior_check;
use super::auto::{self, Choice};
use super::baseline::{self, Baseline};
use super::improved::{ImprovedParams, Processed, fit_improved, smoothed_target_of};
use super::interval::{self, Crossing, IntervalParams, Intervals};
use super::models::{
    Concrete, classic_prediction, fit_shifted, forecast_only, improved_prediction, predict,
};
use super::selection;
use super::signal::{SignalAccuracy, against_signal, grade_label};
use super::{
    Accuracy, GreyError, LevelRatioTest, MIN_POINTS, RequestError, ResidualCorrection,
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
    /// The least-squares line.
    Linear,
    /// The training mean.
    Mean,
    /// The last value, held.
    Last,
    /// One change in level, the mean after it held ([`super::shift`]).
    Shift,
    /// The candidate the series' own fit supports best
    /// ([`super::auto`]).
    Auto,
}

impl Model {
    /// The concrete model, or `None` for [`Model::Auto`].
    pub fn concrete(self) -> Option<Concrete> {
        match self {
            Model::Classic => Some(Concrete::Classic),
            Model::Improved => Some(Concrete::Improved),
            Model::Linear => Some(Concrete::Linear),
            Model::Mean => Some(Concrete::Mean),
            Model::Last => Some(Concrete::Last),
            Model::Shift => Some(Concrete::Shift),
            Model::Auto => None,
        }
    }
}

impl From<Concrete> for Model {
    fn from(c: Concrete) -> Self {
        match c {
            Concrete::Classic => Model::Classic,
            Concrete::Improved => Model::Improved,
            Concrete::Linear => Model::Linear,
            Concrete::Mean => Model::Mean,
            Concrete::Last => Model::Last,
            Concrete::Shift => Model::Shift,
        }
    }
}

impl FromStr for Model {
    type Err = GreyError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "classic" => Ok(Self::Classic),
            "improved" => Ok(Self::Improved),
            "linear" => Ok(Self::Linear),
            "mean" => Ok(Self::Mean),
            "last" => Ok(Self::Last),
            "shift" => Ok(Self::Shift),
            "auto" => Ok(Self::Auto),
            other => Err(GreyError::InvalidParameter {
                parameter: "model",
                reason: format!(
                    "expected \"classic\", \"improved\", \"linear\", \"mean\", \"last\", \"shift\" or \"auto\", got {other:?}"
                ),
            }),
        }
    }
}

impl fmt::Display for Model {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.concrete() {
            Some(c) => c.fmt(f),
            None => f.write_str("auto"),
        }
    }
}

/// What to run.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct ForecastRequest {
    pub model: Model,
    /// Values to forecast after the last one (<= [`MAX_HORIZON`]).
    pub horizon: usize,
    /// Last values held out for validation (0, or 2..len-4).
    pub holdout: usize,
    /// Used by [`Model::Improved`] only.
    pub improved: ImprovedParams,
    /// The bootstrap behind the intervals.
    pub intervals: IntervalParams,
    /// Report the probability of exceeding this value within the horizon.
    pub threshold: Option<f64>,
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
    pub grade_label: &'static str,
    pub grade_p: u8,
    pub mape: Option<f64>,
}

/// Every `block`-th value of `v` from the first, or all of them when that
/// would leave fewer than [`MIN_POINTS`]. Overlapping frames (`block` =
/// frame_s / step_s) share samples, so neighbours' errors are correlated;
/// C and P of correlated points are flattered (a smooth fit follows the
/// shared noise), of points a whole frame apart they are not.
fn thin(v: &[f64], block: usize) -> Vec<f64> {
    let block = block.max(1);
    if v.len().div_ceil(block) < MIN_POINTS {
        return v.to_vec();
    }
    v.iter().step_by(block).copied().collect()
}

impl FitAccuracy {
    fn of(actual: &[f64], fitted: &[f64], block: usize) -> Result<Self, GreyError> {
        let (actual, fitted) = (&thin(actual, block), &thin(fitted, block));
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
            grade_label: grade_label(all.grade),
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

/// A naive forecast's error over the holdout.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BaselineError {
    /// Mean absolute error against the held-out values (the series' unit).
    pub mae: f64,
}

/// The naive forecasts of the holdout, made from the training part.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Baselines {
    pub mean: BaselineError,
    pub last: BaselineError,
    pub linear: BaselineError,
}

/// Out-of-sample accuracy over the held-out points, predicted from the
/// training part alone.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Validation {
    pub against: Against,
    /// Population std of e over the K points / population std of the K
    /// targets (the paper's C, against the raw values).
    pub c_ratio: f64,
    pub p_small_error: f64,
    pub grade: u8,
    pub grade_label: &'static str,
    pub grade_p: u8,
    pub mape: Option<f64>,
    pub s1: f64,
    pub s2: f64,
    pub actual: Vec<f64>,
    /// Held-out points C, P and the grades were computed from: every
    /// `interval_basis.block`-th, so that overlapping frames' shared noise
    /// does not flatter them.
    pub graded_points: usize,
    /// The K-step forecast of the holdout from the training part.
    pub predicted: Vec<f64>,
    /// Intervals of `predicted` (the training part's bootstrap).
    pub intervals: Option<Intervals>,
    /// Mean absolute error of `predicted` (the series' unit).
    pub mae: f64,
    /// The naive forecasts' errors; only against the raw values.
    pub baselines: Option<Baselines>,
    /// 1 - mae / (the smallest baseline mae): > 0 when the model beats
    /// every naive forecast.
    pub skill: Option<f64>,
    /// C, P and grade against the signal under the held-out values, with
    /// their standard errors removed ([`super::signal`]); `None` without
    /// standard errors.
    pub signal: Option<SignalAccuracy>,
}

impl Validation {
    /// C, P and the grades come from every `block`-th point ([`thin`]);
    /// the errors and the baselines from all.
    fn of(
        against: Against,
        actual: &[f64],
        predicted: Vec<f64>,
        block: usize,
    ) -> Result<Self, GreyError> {
        let Accuracy {
            s1,
            s2,
            c_ratio,
            p_small_error,
            grade,
            grade_p,
            mape,
        } = posterior_check(&thin(actual, block), &thin(&predicted, block))?;
        Ok(Self {
            against,
            c_ratio,
            p_small_error,
            grade,
            grade_label: grade_label(grade),
            grade_p,
            mape,
            s1,
            s2,
            actual: actual.to_vec(),
            graded_points: thin(actual, block).len(),
            mae: baseline::mae(actual, &predicted),
            predicted,
            intervals: None,
            baselines: None,
            skill: None,
            signal: None,
        })
    }

    /// Adds the baselines from `train`, the skill and, given the held-out
    /// points' standard errors, the accuracy against the signal.
    fn with_baselines(mut self, train: &[f64], se: Option<&[f64]>, block: usize) -> Self {
        let k = self.actual.len();
        let error = |b: Baseline| BaselineError {
            mae: baseline::mae(&self.actual, &b.forecast(train, k)),
        };
        let baselines = Baselines {
            mean: error(Baseline::Mean),
            last: error(Baseline::Last),
            linear: error(Baseline::Linear),
        };
        let best = [&baselines.mean, &baselines.last, &baselines.linear]
            .iter()
            .map(|b| b.mae)
            .fold(f64::INFINITY, f64::min);
        self.skill = (best > 0.0 && best.is_finite()).then(|| 1.0 - self.mae / best);
        self.baselines = Some(baselines);
        self.signal = se.map(|se| {
            against_signal(
                &thin(&self.actual, block),
                &thin(&self.predicted, block),
                &thin(se, block),
            )
        });
        self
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
    /// Residual model of the last window (eqs. 16-18), if applied.
    pub residual: Option<ResidualCorrection>,
    pub residual_skipped: Option<ResidualSkip>,
    /// In-sample accuracy against the smoothed measured series (outliers
    /// repaired, smoothed, breakpoints kept) instead of the raw one.
    pub fit_vs_smoothed: FitAccuracy,
}

/// What went into the forecast's intervals ([`super::interval`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IntervalBasis {
    /// Standard deviation of the model's structural misfit (the series'
    /// unit).
    pub structural_sd: f64,
    /// RMS of the points' standard errors; `None` when none were given
    /// (the intervals are then those of a future measured value).
    pub point_se_rms: Option<f64>,
    /// Bootstrap replicates that refitted.
    pub replicates: usize,
    /// Length of the resampled residual blocks.
    pub block: usize,
}

/// Everything a forecast reports: the CLI prints it, the HTTP API serves it.
#[derive(Debug, Clone, Serialize)]
pub struct ForecastReport {
    /// The model asked for.
    pub model: Model,
    /// The model that made the forecast (differs from `model` for `auto`).
    pub chosen_model: Concrete,
    /// `auto` only: every candidate's score on the training part.
    pub auto: Option<Choice>,
    /// Series length (training part and holdout).
    pub n: usize,
    /// Training length of the validation, n - holdout.
    pub n_train: usize,
    pub holdout: usize,
    pub horizon: usize,
    /// Development coefficient of the model fitted to the whole series
    /// (classic: of the positivity-shifted series; improved: of the last
    /// window's modelled series); `None` for the line and the mean.
    pub a: Option<f64>,
    /// Grey input, same series as `a`.
    pub b: Option<f64>,
    /// n in-sample values of the model fitted to the whole series.
    pub fitted: Vec<f64>,
    /// `horizon` values after the last one, from the model fitted to the
    /// whole series.
    pub forecast: Vec<f64>,
    /// 80 % and 95 % prediction intervals of the true coefficient, aligned
    /// with `forecast`.
    pub intervals: Intervals,
    /// Standard deviation of the forecast at each step, the intervals'
    /// basis (the series' unit).
    pub forecast_sd: Vec<f64>,
    pub interval_basis: IntervalBasis,
    /// Given a threshold: the probability of exceeding it within the
    /// horizon and the first crossing.
    pub threshold: Option<Crossing>,
    /// In-sample accuracy against the raw series (improved under
    /// Truncate: over the modelled points only).
    #[serde(flatten)]
    pub accuracy: FitAccuracy,
    /// Level-ratio test of the raw series (diagnostic only).
    pub level_ratio: LevelRatioTest,
    /// Classic only: constant added so that all values are positive (0 if
    /// they already are); a and b refer to the shifted series.
    pub positivity_shift: f64,
    /// The holdout forecast from the training part, against the raw
    /// held-out values.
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

fn check_request(
    series: &[f64],
    se: Option<&[f64]>,
    req: &ForecastRequest,
) -> Result<usize, GreyError> {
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
    if let Some(se) = se {
        if se.len() != series.len() {
            return Err(GreyError::LengthMismatch {
                parameter: "std_error",
                left: se.len(),
                right: series.len(),
            });
        }
        if let Some((index, &value)) = se
            .iter()
            .enumerate()
            .find(|(_, s)| !(s.is_finite() && **s >= 0.0))
        {
            return Err(GreyError::InvalidParameter {
                parameter: "std_error",
                reason: format!("value {value} at index {index} is not finite and >= 0"),
            });
        }
    }
    if let Some(t) = req.threshold
        && !t.is_finite()
    {
        return Err(GreyError::InvalidParameter {
            parameter: "threshold",
            reason: format!("{t} is not finite"),
        });
    }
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

/// [`selection::widen`] with the forecasts of `runners_up` fitted to `x`
/// (a runner-up that cannot forecast `x` is left out).
fn widen_by_runners_up(
    u: &mut interval::Uncertainty,
    centre: &[f64],
    runners_up: &[(Concrete, f64)],
    x: &[f64],
    p: &ImprovedParams,
) {
    let others: Vec<(f64, Vec<f64>)> = runners_up
        .iter()
        .filter_map(|&(m, w)| Some((w, forecast_only(m, x, centre.len(), p).ok()?)))
        .collect();
    selection::widen(u, centre, &others);
}

/// Fits `req.model` to `series` (whose points have standard errors `se`,
/// when known), forecasts `req.horizon` values past its end with
/// intervals, and validates on the last `req.holdout` values with a model
/// fitted to the rest.
pub fn forecast(
    series: &[f64],
    se: Option<&[f64]>,
    req: &ForecastRequest,
) -> Result<ForecastReport, GreyError> {
    let n_train = check_request(series, se, req)?;
    let (train, test) = series.split_at(n_train);
    let p = &req.improved;
    let (chosen, auto) = match req.model.concrete() {
        Some(c) => (c, None),
        None => {
            let se_train = se.map(|s| &s[..n_train]);
            let choice = auto::choose(train, se_train, req.intervals.block, p)?;
            (choice.chosen, Some(choice))
        }
    };
    // The whole-series model, fitted once: its prediction and what the
    // report says of it. The improved model's smoothed target serves its
    // diagnostics and the smoothed validation alike.
    let mut target = None;
    let (whole, a, b, positivity_shift, improved) = match chosen {
        Concrete::Classic => {
            let (gm, c) = fit_shifted(series)?;
            let prediction = classic_prediction(&gm, c, req.horizon)?;
            (prediction, Some(gm.a), Some(gm.b), c, None)
        }
        Concrete::Improved => {
            let fit = fit_improved(series, p, req.horizon)?;
            let smoothed = target.insert(smoothed_target_of(&fit, series, p)?);
            let fit_vs_smoothed = FitAccuracy::of(
                smoothed.get(fit.fitted_from..).unwrap_or_default(),
                fit.fitted.get(fit.fitted_from..).unwrap_or_default(),
                req.intervals.block,
            )?;
            (
                improved_prediction(&fit),
                Some(fit.model.gm.a),
                Some(fit.model.gm.b),
                0.0,
                Some(ImprovedDiagnostics {
                    shift_constant: fit.processed.shift(),
                    window: fit.window,
                    residual: fit.model.correction.clone(),
                    residual_skipped: fit.model.skipped.clone(),
                    fit_vs_smoothed,
                    processed: fit.processed,
                }),
            )
        }
        Concrete::Linear | Concrete::Mean | Concrete::Last | Concrete::Shift => (
            predict(chosen, series, req.horizon, p)?,
            None,
            None,
            0.0,
            None,
        ),
    };
    let runners_up = auto.as_ref().map(selection::runners_up).unwrap_or_default();
    let mut uncertainty = interval::bootstrap(chosen, series, se, &whole, p, &req.intervals)?;
    widen_by_runners_up(&mut uncertainty, &whole.forecast, &runners_up, series, p);
    let threshold = req
        .threshold
        .map(|t| interval::crossing(&uncertainty, &whole.forecast, series.len(), t));
    let from = whole.fitted_from;
    let block = req.intervals.block;
    let accuracy = FitAccuracy::of(&series[from..], &whole.fitted[from..], block)?;

    let (validation, validation_smoothed) = if test.is_empty() {
        (None, None)
    } else {
        let part = predict(chosen, train, test.len(), p)?;
        let train_se = se.map(|s| &s[..n_train]);
        let test_se = se.map(|s| &s[n_train..]);
        let mut part_u = interval::bootstrap(chosen, train, train_se, &part, p, &req.intervals)?;
        widen_by_runners_up(&mut part_u, &part.forecast, &runners_up, train, p);
        let mut raw = Validation::of(Against::Raw, test, part.forecast.clone(), block)?
            .with_baselines(train, test_se, block);
        raw.intervals = Some(part_u.intervals);
        let smoothed = target
            .as_deref()
            .map(|target| {
                Validation::of(
                    Against::Smoothed,
                    target.get(n_train..).unwrap_or_default(),
                    part.forecast,
                    block,
                )
            })
            .transpose()?;
        (Some(raw), smoothed)
    };

    Ok(ForecastReport {
        model: req.model,
        chosen_model: chosen,
        auto,
        n: series.len(),
        n_train,
        holdout: test.len(),
        horizon: req.horizon,
        a,
        b,
        fitted: whole.fitted,
        forecast: whole.forecast,
        intervals: uncertainty.intervals,
        forecast_sd: uncertainty.sd,
        interval_basis: IntervalBasis {
            structural_sd: uncertainty.structural_sd,
            point_se_rms: uncertainty.point_se_rms,
            replicates: uncertainty.replicates,
            block: req.intervals.block,
        },
        threshold,
        accuracy,
        level_ratio: level_ratio_test(series),
        positivity_shift,
        validation,
        validation_smoothed,
        improved,
    })
}
