//! `model=auto`: the model with the smallest rolling-origin forecast error.
//!
//! A grey model earns its place only where it forecasts better than a
//! naive one: on a flat history the training mean beats GM(1,1), on a
//! steady drift the line does. Each candidate is fitted to the first t
//! points for up to [`ORIGINS`] origins t spread over the second half of
//! the series and forecasts the next min(horizon, n - t) points; its score
//! is the mean absolute error over them (Tashman, Int. J. Forecast. 16,
//! 2000). The simplest candidate whose errors are within one standard
//! error of the best one's is chosen (simplest first: mean, last value,
//! line, classic, improved). A candidate that cannot be fitted at some
//! origin (too few points for its window, say) is not chosen.

use serde::Serialize;

use super::improved::ImprovedParams;
use super::models::{Concrete, predict};
use super::{GreyError, MIN_POINTS};

/// Most forecast origins scored per candidate.
pub const ORIGINS: usize = 10;

/// One candidate's rolling-origin score.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Score {
    pub model: Concrete,
    /// Mean absolute error over the origins' forecasts (the series'
    /// unit); `None` when the model could not be fitted at every origin.
    pub mae: Option<f64>,
}

/// The chosen model and every candidate's score.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Choice {
    pub chosen: Concrete,
    pub scores: Vec<Score>,
    /// The training lengths the candidates were scored from.
    pub origins: Vec<usize>,
}

/// Chooses among [`Concrete::ALL`] for forecasting `x` `horizon` steps.
pub fn choose(x: &[f64], horizon: usize, improved: &ImprovedParams) -> Result<Choice, GreyError> {
    let n = x.len();
    let first = (n / 2).max(MIN_POINTS);
    if first >= n {
        return Err(GreyError::TooFewPoints {
            parameter: "series",
            min: 2 * MIN_POINTS,
            got: n,
        });
    }
    let span = n - first;
    let count = span.min(ORIGINS);
    let origins: Vec<usize> = (0..count).map(|i| first + i * span / count).collect();
    let horizon = horizon.max(1);
    // Per candidate, the mean absolute error at each origin.
    let per_origin: Vec<Option<Vec<f64>>> = Concrete::ALL
        .iter()
        .map(|&model| {
            origins
                .iter()
                .map(|&t| {
                    let h = horizon.min(n - t);
                    let p = predict(model, &x[..t], h, improved).ok()?;
                    let e = x[t..t + h]
                        .iter()
                        .zip(&p.forecast)
                        .map(|(a, f)| (a - f).abs())
                        .sum::<f64>()
                        / h as f64;
                    e.is_finite().then_some(e)
                })
                .collect()
        })
        .collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let scores: Vec<Score> = Concrete::ALL
        .iter()
        .zip(&per_origin)
        .map(|(&model, e)| Score {
            model,
            mae: e.as_deref().map(mean),
        })
        .collect();
    let best = per_origin
        .iter()
        .enumerate()
        .filter_map(|(i, e)| e.as_deref().map(|e| (i, mean(e))))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    let chosen = match best {
        None => Concrete::Mean,
        Some((b, _)) => {
            let best_errors = per_origin[b].as_deref().unwrap_or_default();
            // The simplest candidate within one standard error of the best
            // (the one-standard-error rule: Breiman et al., Classification
            // and Regression Trees, 1984, section 3.4.3): the scores are
            // noisy, and a needlessly flexible model extrapolates its
            // noise.
            Concrete::ALL
                .iter()
                .zip(&per_origin)
                .find(|(_, e)| e.as_deref().is_some_and(|e| within_one_se(e, best_errors)))
                .map_or(Concrete::ALL[b], |(m, _)| *m)
        }
    };
    Ok(Choice {
        chosen,
        scores,
        origins,
    })
}

/// Whether the paired differences `e - best` have a mean no larger than
/// their standard error.
fn within_one_se(e: &[f64], best: &[f64]) -> bool {
    let d: Vec<f64> = e.iter().zip(best).map(|(a, b)| a - b).collect();
    let k = d.len() as f64;
    let m = d.iter().sum::<f64>() / k;
    if d.len() < 2 {
        return m <= 0.0;
    }
    let var = d.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (k - 1.0);
    m <= (var / k).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    fn noisy(f: impl Fn(usize) -> f64, n: usize, seed: u64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let noise = Normal::new(0.0, 0.1).unwrap();
        (0..n).map(|i| f(i) + noise.sample(&mut rng)).collect()
    }

    #[test]
    fn a_steep_line_is_not_forecast_by_the_mean() {
        let x = noisy(|i| 1.0 + 0.05 * i as f64, 80, 1);
        let c = choose(&x, 20, &ImprovedParams::default()).unwrap();
        assert_ne!(c.chosen, Concrete::Mean, "{c:?}");
        assert_eq!(c.origins.len(), ORIGINS);
    }

    #[test]
    fn a_flat_series_is_forecast_by_a_flat_model() {
        let mut mean_wins = 0;
        for seed in 0..20 {
            let x = noisy(|_| 5.0, 80, seed);
            let c = choose(&x, 20, &ImprovedParams::default()).unwrap();
            mean_wins += (c.chosen == Concrete::Mean) as usize;
        }
        assert!(mean_wins >= 15, "mean chosen {mean_wins} of 20");
    }
}
