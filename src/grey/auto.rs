//! `model=auto`: the candidate the series' own fit supports best, by the
//! Bayesian information criterion (Schwarz, Ann. Stat. 6, 1978) with each
//! point's known standard error.
//!
//! A grey model earns its place only where it forecasts better than a
//! naive one: on a flat history the training mean beats GM(1,1), on a
//! steady drift the line does, after a step the mean since the step does.
//! For each candidate m of [`Concrete::CANDIDATES`], fitted to the n
//! points x_i with standard errors s_i:
//!
//! - chi2_m = sum ((x_i - fit_i) / s_i)^2, over the points the model
//!   fitted, scaled to n;
//! - dispersion phi = max(1, min_m chi2_m / (n - k_m)): variance beyond
//!   the standard errors (structure no candidate describes, or errors
//!   understated) inflates every chi2 alike, so the best fit's excess is
//!   divided out;
//! - overlapping frames (`block` = frame_s / step_s > 1) have correlated
//!   errors, worth about n / block independent points: chi2 is divided by
//!   `block` and n_eff = n / block;
//! - criterion_m = chi2_m / (phi block) + λ p_m ln(n_eff), the smallest
//!   wins; a tie goes to the simpler model.
//!
//! BIC itself has λ = 1. Here λ = [`PENALTY_SCALE`] = 1.5, because the
//! aim is a forecast, not the model that generated the data: a spurious
//! slope costs little in-sample but grows with the horizon. On flat
//! histories BIC (|t| of a spurious slope > 2.0) picked a line 4 % of
//! the time and those picks made auto's error 1.33 times the training
//! mean's; λ = 1.5 (|t| > 2.5) cuts that to 1.16, and on linear drifts
//! of 4 or more standard errors it still finds the trend (1.07 times the
//! line's error). No threshold serves both: a slope of 2-3 standard errors
//! costs whichever model is not picked (measured in the README).
//!
//! p_m counts the fitted parameters of [`Concrete::parameters`], and a
//! curved model (level shift, classic or improved GM(1,1)) is charged one
//! more: a level shift's location is the best of n (as one, flat histories
//! picked spurious shifts); a GM(1,1)'s curvature, which 60 noisy points
//! hardly resolve, is what carries its forecast away from a line's 30
//! steps out (charged as 3, it took 3 % of linear drifts, and those
//! forecasts were far off). Without standard errors, s
//! is one robust estimate from the first differences, 1.4826 MAD(dx) /
//! sqrt(2), which a trend or a single step hardly moves.
//!
//! Why not rolling-origin validation: with per-point errors of about 11 %
//! (per-frame N of a laser gyro in 20 s frames), the errors of a few
//! held-out forecasts against noisy values are themselves mostly noise,
//! and on simulated flat, drifting and stepped histories they picked the
//! wrong model in 5-17 of 40 cases, 1.3 to 1.9 times the error of the best
//! naive baseline. The in-sample chi2 with known errors uses every point.

use serde::Serialize;

use super::GreyError;
use super::improved::ImprovedParams;
use super::models::{Concrete, predict};

/// One candidate's score.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Score {
    pub model: Concrete,
    /// Sum of squared standardised residuals, scaled to all n points;
    /// `None` when the model could not be fitted.
    pub chi2: Option<f64>,
    /// Parameters charged by the criterion.
    pub parameters: usize,
    /// chi2 / (dispersion block) + λ parameters ln(n / block); smallest
    /// wins.
    pub criterion: Option<f64>,
}

/// The chosen model and every candidate's score.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Choice {
    pub chosen: Concrete,
    pub scores: Vec<Score>,
    /// phi: the best fit's chi2 per degree of freedom, at least 1.
    pub dispersion: f64,
    /// The per-point error estimated from the data (series unit), when
    /// no standard errors were given.
    pub estimated_sd: Option<f64>,
}

/// Chooses among [`Concrete::CANDIDATES`] for forecasting `x`, whose points
/// have standard errors `se` when known, from frames overlapping `block`
/// to one.
pub fn choose(
    x: &[f64],
    se: Option<&[f64]>,
    block: usize,
    improved: &ImprovedParams,
) -> Result<Choice, GreyError> {
    let n = x.len();
    if let Some(se) = se
        && se.len() != n
    {
        return Err(GreyError::LengthMismatch {
            parameter: "std_error",
            left: se.len(),
            right: n,
        });
    }
    let floor = 1e-9 * (x.iter().map(|v| v * v).sum::<f64>() / n.max(1) as f64).sqrt();
    let estimated_sd = match se {
        Some(se) if se.iter().any(|s| *s > 0.0) => None,
        _ => Some(difference_sd(x)),
    };
    let sigma = |i: usize| -> f64 {
        let s = estimated_sd.or_else(|| se.map(|se| se[i])).unwrap_or(0.0);
        s.max(floor).max(f64::MIN_POSITIVE)
    };
    let chi2: Vec<Option<f64>> = Concrete::CANDIDATES
        .iter()
        .map(|&model| {
            let p = predict(model, x, 1, improved).ok()?;
            let from = p.fitted_from.min(n);
            let m = n - from;
            if m == 0 {
                return None;
            }
            let sum: f64 = (from..n)
                .map(|i| ((x[i] - p.fitted[i]) / sigma(i)).powi(2))
                .sum();
            let c = sum * n as f64 / m as f64;
            c.is_finite().then_some(c)
        })
        .collect();
    let dispersion = Concrete::CANDIDATES
        .iter()
        .zip(&chi2)
        .filter_map(|(m, c)| {
            let dof = n.checked_sub(m.parameters()).filter(|d| *d > 0)?;
            c.map(|c| c / dof as f64)
        })
        .fold(f64::INFINITY, f64::min);
    let dispersion = if dispersion.is_finite() {
        dispersion.max(1.0)
    } else {
        1.0
    };
    let block = block.max(1) as f64;
    let log_n = (n as f64 / block).max(1.0).ln();
    let per_parameter = PENALTY_SCALE * log_n;
    let scores: Vec<Score> = Concrete::CANDIDATES
        .iter()
        .zip(&chi2)
        .map(|(&model, &chi2)| {
            let parameters = charged_parameters(model);
            Score {
                model,
                chi2,
                parameters,
                criterion: chi2
                    .map(|c| c / (dispersion * block) + parameters as f64 * per_parameter),
            }
        })
        .collect();
    // Strictly smaller only: candidates run simplest first.
    let chosen = scores
        .iter()
        .filter_map(|s| s.criterion.map(|c| (s.model, c)))
        .fold(None, |best: Option<(Concrete, f64)>, (m, c)| match best {
            Some((_, b)) if b <= c => best,
            _ => Some((m, c)),
        })
        .map_or(Concrete::Mean, |(m, _)| m);
    Ok(Choice {
        chosen,
        scores,
        dispersion,
        estimated_sd,
    })
}

/// λ: the criterion's penalty per parameter in units of BIC's ln(n).
pub const PENALTY_SCALE: f64 = 1.5;

fn charged_parameters(model: Concrete) -> usize {
    match model {
        Concrete::Shift | Concrete::Classic | Concrete::Improved => model.parameters() + 1,
        Concrete::Mean | Concrete::Linear | Concrete::Last => model.parameters(),
    }
}

/// The per-point noise of `x` from its first differences: 1.4826 times
/// their median absolute deviation, over sqrt(2). 0 for fewer than 3
/// points.
fn difference_sd(x: &[f64]) -> f64 {
    if x.len() < 3 {
        return 0.0;
    }
    let mut d: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let med = median(&mut d);
    let mut dev: Vec<f64> = d.iter().map(|v| (v - med).abs()).collect();
    1.4826 * median(&mut dev) / std::f64::consts::SQRT_2
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    const SD: f64 = 0.1;

    fn noisy(f: impl Fn(usize) -> f64, n: usize, seed: u64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let noise = Normal::new(0.0, SD).unwrap();
        (0..n).map(|i| f(i) + noise.sample(&mut rng)).collect()
    }

    fn picks(f: impl Fn(usize) -> f64 + Copy, with_se: bool) -> Vec<Concrete> {
        (0..40)
            .map(|seed| {
                let x = noisy(f, 60, seed);
                let se = vec![SD; x.len()];
                let se = with_se.then_some(se.as_slice());
                choose(&x, se, 1, &ImprovedParams::default())
                    .unwrap()
                    .chosen
            })
            .collect()
    }

    fn count(p: &[Concrete], m: Concrete) -> usize {
        p.iter().filter(|c| **c == m).count()
    }

    #[test]
    fn a_flat_series_is_forecast_by_its_mean() {
        for with_se in [true, false] {
            let p = picks(|_| 5.0, with_se);
            // The chance of a spurious slope beyond 2.5 of its standard
            // errors is about 1.3 %.
            assert!(count(&p, Concrete::Mean) >= 35, "with_se {with_se}: {p:?}");
        }
    }

    #[test]
    fn a_drift_of_four_standard_errors_is_forecast_by_a_trend() {
        // 0.2 over 60 points: the slope is about 4.5 of its standard
        // errors, 0.1 sqrt(12 / 60^3).
        let p = picks(|i| 5.0 + 0.2 * i as f64 / 60.0, true);
        let trends = count(&p, Concrete::Linear) + count(&p, Concrete::Classic);
        assert!(trends >= 36, "{p:?}");
    }

    #[test]
    fn a_step_is_forecast_by_the_level_after_it() {
        for with_se in [true, false] {
            let p = picks(|i| if i < 40 { 5.0 } else { 5.3 }, with_se);
            assert!(count(&p, Concrete::Shift) >= 36, "with_se {with_se}: {p:?}");
        }
    }

    #[test]
    fn overlapping_frames_need_more_evidence() {
        // The same weak drift, twice as long a block: fewer trend picks.
        let f = |i: usize| 5.0 + 0.25 * i as f64 / 60.0;
        let trend_picks = |block| {
            (0..40)
                .filter(|&seed| {
                    let x = noisy(f, 60, seed);
                    let c = choose(&x, Some(&[SD; 60]), block, &ImprovedParams::default());
                    c.unwrap().chosen != Concrete::Mean
                })
                .count()
        };
        assert!(trend_picks(4) < trend_picks(1));
    }

    #[test]
    fn the_difference_estimate_ignores_a_trend_and_a_step() {
        let x = noisy(
            |i| i as f64 * 0.01 + if i > 300 { 2.0 } else { 0.0 },
            600,
            9,
        );
        let s = difference_sd(&x);
        assert!((s / SD - 1.0).abs() < 0.1, "{s}");
    }

    #[test]
    fn a_noiseless_series_gets_its_own_shape() {
        let line: Vec<f64> = (0..30).map(|i| 1.0 + 0.1 * i as f64).collect();
        let c = choose(&line, None, 1, &ImprovedParams::default()).unwrap();
        assert_eq!(c.chosen, Concrete::Linear, "{c:?}");
        let flat = vec![2.0; 30];
        let c = choose(&flat, None, 1, &ImprovedParams::default()).unwrap();
        assert_eq!(c.chosen, Concrete::Mean, "{c:?}");
    }
}
