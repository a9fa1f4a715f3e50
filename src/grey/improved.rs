//! The improved GM(1,1) of paper section 3.2, as one pipeline on a measured
//! series:
//! 1. wavelet detection of outliers and breakpoints, repaired by
//!    [`preprocess::repair`](super::preprocess::repair);
//! 2. adaptive wavelet smoothing;
//! 3. level-ratio test on the smoothed series and the minimal shift that
//!    makes it pass (also guarantees positivity); the shift is removed again
//!    from every output;
//! 4. rolling (metabolic) GM(1,1) with residual correction (eqs. 16-18) in
//!    each window.

use serde::{Deserialize, Serialize};

use super::preprocess::{BreakpointPolicy, repair, repair_outliers};
use super::residual::MIN_TAIL;
use super::rolling::{last_window_model, one_step, rolling_forecast};
use super::{CorrectedGm, GreyError, LevelRatioShift, MIN_POINTS, minimal_level_ratio_shift};
use crate::wavelet::{
    Anomalies, DetectParams, SmoothParams, Smoothed, detect_anomalies, smooth_adaptive,
};

/// Parameters of the improved model.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default)]
pub struct ImprovedParams {
    /// Wavelet anomaly detection (default: the wavelet module's default).
    pub detect: DetectParams,
    /// Adaptive wavelet smoothing (default: the wavelet module's default).
    pub smooth: SmoothParams,
    /// Rolling window length w, 4 <= w <= training length. Default `None`:
    /// the training length (after a truncation: the modelled length).
    pub window: Option<usize>,
    /// Minimum length of the same-sign residual tail (default 4, Liu
    /// Sifeng's rule; values below 4 are rejected).
    pub residual_min_tail: usize,
    /// Breakpoint handling (default [`BreakpointPolicy::Align`]).
    pub breakpoints: BreakpointPolicy,
    /// Apply the residual correction of eqs. 16-18 (default true).
    pub residual_correction: bool,
}

impl Default for ImprovedParams {
    fn default() -> Self {
        Self {
            detect: DetectParams::default(),
            smooth: SmoothParams::default(),
            window: None,
            residual_min_tail: MIN_TAIL,
            breakpoints: BreakpointPolicy::Align,
            residual_correction: true,
        }
    }
}

impl ImprovedParams {
    fn min_tail(&self) -> Result<Option<usize>, GreyError> {
        if self.residual_min_tail < MIN_TAIL {
            return Err(GreyError::InvalidParameter {
                parameter: "residual_min_tail",
                reason: format!(
                    "must be at least {MIN_TAIL}, got {}",
                    self.residual_min_tail
                ),
            });
        }
        Ok(self.residual_correction.then_some(self.residual_min_tail))
    }

    /// The window for a training part of `n_train` points.
    pub fn resolve_window(&self, n_train: usize) -> Result<usize, GreyError> {
        let w = self.window.unwrap_or(n_train);
        if w < MIN_POINTS || w > n_train {
            return Err(GreyError::InvalidParameter {
                parameter: "window",
                reason: format!(
                    "must be in {MIN_POINTS}..={n_train} (the training length), got {w}"
                ),
            });
        }
        Ok(w)
    }
}

/// Steps 1-3 of the pipeline on one measured series.
#[derive(Debug, Clone, Serialize)]
pub struct Processed {
    pub anomalies: Anomalies,
    pub breakpoint_policy: BreakpointPolicy,
    /// First index of the input that is modelled (> 0 only under Truncate).
    pub modelled_from: usize,
    /// Input from `modelled_from` on, outliers and breakpoints repaired.
    pub repaired: Vec<f64>,
    /// Wavelet smoothing of `repaired`.
    pub smoothed: Smoothed,
    /// Level-ratio test of the smoothed series and the shift that makes it pass.
    pub level_ratio: LevelRatioShift,
}

impl Processed {
    /// The shift constant c added before modelling.
    pub fn shift(&self) -> f64 {
        self.level_ratio.shift
    }

    /// The series the GM sees: smoothed + c.
    pub fn modelled(&self) -> Vec<f64> {
        self.smoothed
            .series
            .iter()
            .map(|v| v + self.shift())
            .collect()
    }
}

/// Steps 1-3 on `x`.
pub fn preprocess(x: &[f64], p: &ImprovedParams) -> Result<Processed, GreyError> {
    let anomalies = detect_anomalies(x, &p.detect)?;
    let rep = repair(x, &anomalies, p.breakpoints);
    if rep.series.len() < MIN_POINTS {
        return Err(GreyError::TooFewPoints {
            parameter: "breakpoints",
            min: MIN_POINTS,
            got: rep.series.len(),
        });
    }
    let smoothed = smooth_adaptive(&rep.series, &p.smooth)?;
    if smoothed.series.len() != rep.series.len() {
        return Err(GreyError::LengthMismatch {
            parameter: "smooth",
            left: rep.series.len(),
            right: smoothed.series.len(),
        });
    }
    super::check_finite("smooth", &smoothed.series)?;
    let level_ratio = minimal_level_ratio_shift(&smoothed.series)?;
    Ok(Processed {
        anomalies,
        breakpoint_policy: p.breakpoints,
        modelled_from: rep.start,
        repaired: rep.series,
        smoothed,
        level_ratio,
    })
}

/// The improved model fitted on a training series of n points with window w.
#[derive(Debug, Clone, Serialize)]
pub struct ImprovedFit {
    /// Steps 1-3 on the last training window, x[n-w..n] (the whole training
    /// part by default); it makes the forecast.
    pub processed: Processed,
    /// Window w.
    pub window: usize,
    /// n values in the input's units. The first w are the in-sample values of
    /// the model on the first window x[0..w] (points it cut off under
    /// Truncate repeat the input); each later point j is a one-step
    /// prediction from the window x[j-w..j].
    pub fitted: Vec<f64>,
    /// First index of `fitted` that is modelled (> 0 only under Truncate).
    pub fitted_from: usize,
    /// Metabolic forecast after the last window: predict, append, drop, refit.
    pub forecast: Vec<f64>,
    /// The model of the last training window (it makes the first forecast).
    pub model: CorrectedGm,
}

/// In-sample values of the model on one raw window, in the input's units,
/// and the window's steps 1-3.
fn in_sample(x: &[f64], p: &ImprovedParams) -> Result<(Vec<f64>, usize, Processed), GreyError> {
    let processed = preprocess(x, p)?;
    let y = processed.modelled();
    let model = CorrectedGm::fit(&y, p.min_tail()?)?;
    let from = processed.modelled_from;
    let mut out = x[..from].to_vec();
    out.extend((1..=y.len()).map(|k| model.value(k) - processed.shift()));
    Ok((out, from, processed))
}

/// Runs the whole pipeline on the training part `x`.
pub fn fit_improved(
    x: &[f64],
    p: &ImprovedParams,
    horizon: usize,
) -> Result<ImprovedFit, GreyError> {
    let min_tail = p.min_tail()?;
    let n = x.len();
    let w = p.resolve_window(n)?;
    let (mut fitted, fitted_from, first) = in_sample(&x[..w], p)?;
    for j in w..n {
        fitted.push(one_step_prediction(&x[..j], p, w)?);
    }
    // With the default window (the whole series) the first window is the
    // last one: its steps 1-3 are not run twice.
    let processed = if w == n {
        first
    } else {
        preprocess(&x[n - w..], p)?
    };
    let forecast = window_forecast(&processed, horizon, min_tail)?;
    let model = last_window_model(&processed.modelled(), w, min_tail)?;
    Ok(ImprovedFit {
        processed,
        window: w,
        fitted,
        fitted_from,
        forecast,
        model,
    })
}

/// The improved model's forecast of `horizon` values after `x` without its
/// in-sample values: the forecast reads only the last window (steps 1-3 on
/// it, then the rolling GM), so a bootstrap that needs only forecasts skips
/// the n one-step predictions.
pub fn improved_forecast(
    x: &[f64],
    p: &ImprovedParams,
    horizon: usize,
) -> Result<Vec<f64>, GreyError> {
    let min_tail = p.min_tail()?;
    let w = p.resolve_window(x.len())?;
    window_forecast(&preprocess(&x[x.len() - w..], p)?, horizon, min_tail)
}

/// The rolling forecast from a window's steps 1-3, in the series' own
/// values.
fn window_forecast(
    processed: &Processed,
    horizon: usize,
    min_tail: Option<usize>,
) -> Result<Vec<f64>, GreyError> {
    let y = processed.modelled();
    let c = processed.shift();
    Ok(rolling_forecast(&y, y.len(), horizon, min_tail)?
        .into_iter()
        .map(|v| v - c)
        .collect())
}

/// Prediction of the point after `history` from data before it only: steps
/// 1-3 run on the raw window `history[len-window..]`, then the corrected GM
/// of that window predicts one step.
pub fn one_step_prediction(
    history: &[f64],
    p: &ImprovedParams,
    window: usize,
) -> Result<f64, GreyError> {
    let min_tail = p.min_tail()?;
    if window < MIN_POINTS || window > history.len() {
        return Err(GreyError::InvalidParameter {
            parameter: "window",
            reason: format!("must be in {MIN_POINTS}..={}, got {window}", history.len()),
        });
    }
    let processed = preprocess(&history[history.len() - window..], p)?;
    let y = processed.modelled();
    Ok(one_step(&y, y.len(), min_tail)? - processed.shift())
}

/// The smoothed measured series, the target of the `*_smoothed` accuracy
/// figures: outliers repaired, the whole series wavelet-smoothed, breakpoints
/// kept (the target follows the real level).
pub fn smoothed_target(x: &[f64], p: &ImprovedParams) -> Result<Vec<f64>, GreyError> {
    let anomalies = detect_anomalies(x, &p.detect)?;
    smoothed_target_with(x, &anomalies, p)
}

/// [`smoothed_target`] of the series `x` that `fit` was fitted to. A fit
/// whose window is the whole series has detected its anomalies already,
/// and detection is the costliest step on long histories.
pub fn smoothed_target_of(
    fit: &ImprovedFit,
    x: &[f64],
    p: &ImprovedParams,
) -> Result<Vec<f64>, GreyError> {
    if fit.window == x.len() {
        smoothed_target_with(x, &fit.processed.anomalies, p)
    } else {
        smoothed_target(x, p)
    }
}

fn smoothed_target_with(
    x: &[f64],
    anomalies: &Anomalies,
    p: &ImprovedParams,
) -> Result<Vec<f64>, GreyError> {
    let cleaned = repair_outliers(x, &anomalies.outliers);
    Ok(smooth_adaptive(&cleaned, &p.smooth)?.series)
}
