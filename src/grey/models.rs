//! The forecasting models behind one call, [`predict`]: the classic GM(1,1)
//! (eqs. 1-9), the improved model of section 3.2, the level shift of
//! [`super::shift`], and the least-squares line, training mean and last
//! value of [`super::baseline`]. The bootstrap of [`super::interval`]
//! refits a model through it many times; [`super::auto`] scores each
//! candidate's fit through it.

use std::fmt;

use serde::{Deserialize, Serialize};

use super::baseline::Baseline;
use super::forecast::positivity_shift;
use super::improved::{ImprovedFit, ImprovedParams, fit_improved, improved_forecast};
use super::shift::{LevelShift, MIN_SEGMENT};
use super::{Gm11, GreyError};

/// A model that makes a forecast (`auto` resolves to one of these).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Concrete {
    Classic,
    Improved,
    Linear,
    Mean,
    /// The last value, held.
    Last,
    /// One change in level; the mean after it, held.
    Shift,
}

impl Concrete {
    /// The candidates of [`super::auto`], simplest first (the order it
    /// prefers on a tie). The last value is not one: it has no in-sample
    /// fit to score, and it forecasts with a whole point's noise.
    pub const CANDIDATES: [Concrete; 5] = [
        Concrete::Mean,
        Concrete::Linear,
        Concrete::Shift,
        Concrete::Classic,
        Concrete::Improved,
    ];

    /// Parameters the model fits to the series (for the residuals'
    /// degrees of freedom): GM(1,1) also matches its first point exactly,
    /// a level shift also chooses where it happens.
    pub fn parameters(self) -> usize {
        match self {
            Concrete::Mean | Concrete::Last => 1,
            Concrete::Linear => 2,
            Concrete::Classic | Concrete::Improved | Concrete::Shift => 3,
        }
    }
}

impl fmt::Display for Concrete {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Concrete::Classic => "classic",
            Concrete::Improved => "improved",
            Concrete::Linear => "linear",
            Concrete::Mean => "mean",
            Concrete::Last => "last",
            Concrete::Shift => "shift",
        })
    }
}

/// A model's in-sample values and forecast.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// One value per input point (the improved model: in-sample on its
    /// first window, one-step predictions after it).
    pub fitted: Vec<f64>,
    /// First index of `fitted` the model made (later than 0 only when the
    /// improved model cut off leading points).
    pub fitted_from: usize,
    /// `horizon` values after the last input point.
    pub forecast: Vec<f64>,
}

/// Fits `model` to `x` and forecasts `horizon` values after it.
pub fn predict(
    model: Concrete,
    x: &[f64],
    horizon: usize,
    improved: &ImprovedParams,
) -> Result<Prediction, GreyError> {
    match model {
        Concrete::Classic => {
            let (gm, c) = fit_shifted(x)?;
            classic_prediction(&gm, c, horizon)
        }
        Concrete::Improved => Ok(improved_prediction(&fit_improved(x, improved, horizon)?)),
        Concrete::Linear => Ok(baseline(Baseline::Linear, x, horizon)),
        Concrete::Mean => Ok(baseline(Baseline::Mean, x, horizon)),
        Concrete::Last => Ok(baseline(Baseline::Last, x, horizon)),
        Concrete::Shift => {
            let s = LevelShift::fit(x).ok_or(GreyError::TooFewPoints {
                parameter: "series",
                min: 2 * MIN_SEGMENT,
                got: x.len(),
            })?;
            Ok(Prediction {
                fitted: s.fitted(x.len()),
                fitted_from: 0,
                forecast: vec![s.after; horizon],
            })
        }
    }
}

/// Only the forecast of [`predict`], skipping the in-sample values where
/// they cost (a GM(1,1)'s n exponentials, the improved model's n one-step
/// predictions): what a bootstrap replicate needs.
pub fn forecast_only(
    model: Concrete,
    x: &[f64],
    horizon: usize,
    improved: &ImprovedParams,
) -> Result<Vec<f64>, GreyError> {
    match model {
        Concrete::Classic => {
            let (gm, c) = fit_shifted(x)?;
            Ok(gm.forecast(horizon)?.into_iter().map(|v| v - c).collect())
        }
        Concrete::Improved => improved_forecast(x, improved, horizon),
        Concrete::Linear => Ok(Baseline::Linear.forecast(x, horizon)),
        Concrete::Mean => Ok(Baseline::Mean.forecast(x, horizon)),
        Concrete::Last => Ok(Baseline::Last.forecast(x, horizon)),
        Concrete::Shift => Ok(predict(model, x, horizon, improved)?.forecast),
    }
}

/// GM(1,1) fitted to `x` shifted by [`positivity_shift`], and the shift.
pub fn fit_shifted(x: &[f64]) -> Result<(Gm11, f64), GreyError> {
    let c = positivity_shift(x);
    let shifted: Vec<f64> = x.iter().map(|v| v + c).collect();
    Ok((Gm11::fit(&shifted)?, c))
}

/// The prediction of a GM(1,1) fitted to a series shifted by `shift`
/// ([`positivity_shift`]), in the series' own values.
pub fn classic_prediction(gm: &Gm11, shift: f64, horizon: usize) -> Result<Prediction, GreyError> {
    Ok(Prediction {
        fitted: gm.fitted().into_iter().map(|v| v - shift).collect(),
        fitted_from: 0,
        forecast: gm
            .forecast(horizon)?
            .into_iter()
            .map(|v| v - shift)
            .collect(),
    })
}

/// The prediction of a fitted improved model.
pub fn improved_prediction(fit: &ImprovedFit) -> Prediction {
    Prediction {
        fitted: fit.fitted.clone(),
        fitted_from: fit.fitted_from,
        forecast: fit.forecast.clone(),
    }
}

fn baseline(b: Baseline, x: &[f64], horizon: usize) -> Prediction {
    Prediction {
        fitted: b.fitted(x),
        fitted_from: 0,
        forecast: b.forecast(x, horizon),
    }
}
