//! How sure a forecast is: prediction intervals for the underlying
//! coefficient, and the probability that it crosses a threshold.
//!
//! A coefficient history is the true coefficient plus each frame's
//! estimation error, whose standard error the analysis reports. A forecast
//! of the true coefficient is wrong for two reasons:
//! - the model's parameters come from noisy data (parameter uncertainty);
//! - the model does not describe the signal exactly (structural misfit).
//!
//! The first comes from a residual bootstrap: the model's fitted values
//! plus residuals resampled in moving blocks (Künsch, Ann. Stat. 17, 1989;
//! blocks of `block` points keep the correlation of overlapping frames),
//! refitted and forecast `replicates` times. The second is the residual
//! variance left after removing the points' known estimation variance
//! (errors in variables): s^2 = max(0, mean(r^2) m / (m - k) - mean(se^2)
//! (1 + 1.645 sqrt(2 / (m - k)))), the last term the chance excess of a
//! model that fits, at a one-sided 5 % level.
//! Without standard errors the whole residual variance counts, and the
//! intervals are those of a future *measured* value.
//!
//! At step h the variance is var_boot(h) + s^2 and the intervals are
//! normal: forecast +/- z sqrt(var) with z = 1.2816 (80 %) and 1.9600
//! (95 %). Threshold crossing follows the same paths: each replicate's
//! forecast, centred on the model's, plus one N(0, s^2) misfit for the
//! whole path.

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use super::GreyError;
use super::improved::ImprovedParams;
use super::models::{Concrete, Prediction, forecast_only};

/// Normal quantiles of the two-sided 80 % and 95 % intervals.
const Z80: f64 = 1.281_551_565_545;
const Z95: f64 = 1.959_963_984_540;

/// One-sided 5 % normal quantile: the residual variance must exceed the
/// points' by this many chance standard deviations before the excess
/// counts as structural misfit.
pub(super) const MISFIT_CRITICAL: f64 = 1.644_853_626_951;

/// Fewer successful replicates than this and the intervals hold the
/// structural misfit only (and say so in `replicates`).
const MIN_REPLICATES: usize = 20;

/// How the bootstrap runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct IntervalParams {
    /// Bootstrap replicates.
    pub replicates: usize,
    /// Length of the resampled residual blocks: 1 for independent points,
    /// about frame_s / step_s for overlapping frames.
    pub block: usize,
    /// Seed of the resampling (a forecast is reproducible).
    pub seed: u64,
}

impl Default for IntervalParams {
    fn default() -> Self {
        IntervalParams {
            replicates: 200,
            block: 1,
            seed: 0x6779_726f,
        }
    }
}

/// Lower and upper bounds, one per forecast step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Band {
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

/// The 80 % and 95 % prediction intervals of a forecast.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Intervals {
    #[serde(rename = "80")]
    pub p80: Band,
    #[serde(rename = "95")]
    pub p95: Band,
}

/// The bootstrap's result: the intervals and what went into them.
#[derive(Debug, Clone, Serialize)]
pub struct Uncertainty {
    pub intervals: Intervals,
    /// Standard deviation of the model's structural misfit, s (the
    /// series' unit).
    pub structural_sd: f64,
    /// RMS of the points' standard errors; `None` when none were given.
    pub point_se_rms: Option<f64>,
    /// Replicates that refitted successfully.
    pub replicates: usize,
    /// Standard deviation of the forecast at each step.
    pub sd: Vec<f64>,
    /// Sampled paths of the true coefficient, one per replicate.
    #[serde(skip)]
    pub paths: Vec<Vec<f64>>,
}

/// Prediction intervals of `centre`, the forecast of `model` fitted to `x`.
/// `se` holds each point's standard error (or none).
pub fn bootstrap(
    model: Concrete,
    x: &[f64],
    se: Option<&[f64]>,
    centre: &Prediction,
    improved: &ImprovedParams,
    params: &IntervalParams,
) -> Result<Uncertainty, GreyError> {
    if let Some(se) = se
        && se.len() != x.len()
    {
        return Err(GreyError::LengthMismatch {
            parameter: "std_error",
            left: se.len(),
            right: x.len(),
        });
    }
    if params.block == 0 {
        return Err(GreyError::InvalidParameter {
            parameter: "block",
            reason: "must be at least 1".into(),
        });
    }
    let horizon = centre.forecast.len();
    if model == Concrete::Last {
        return Ok(last_value(x, se, horizon, params));
    }
    let from = centre.fitted_from.min(x.len());
    let residuals: Vec<f64> = x[from..]
        .iter()
        .zip(&centre.fitted[from..])
        .map(|(a, f)| a - f)
        .collect();
    let m = residuals.len();
    let k = model.parameters();
    let dof = if m > k {
        m as f64 / (m - k) as f64
    } else {
        1.0
    };
    let mean_r = residuals.iter().sum::<f64>() / m.max(1) as f64;
    let centred: Vec<f64> = residuals
        .iter()
        .map(|r| (r - mean_r) * dof.sqrt())
        .collect();
    let residual_var = residuals.iter().map(|r| r * r).sum::<f64>() / m.max(1) as f64 * dof;
    let point_var = se.map(|se| se[from..].iter().map(|s| s * s).sum::<f64>() / m.max(1) as f64);
    // With standard errors, the residual variance exceeds the points'
    // by chance about half the time, by a relative sd of sqrt(2 / (m - k));
    // only the excess beyond a one-sided 5 % test counts as misfit. That
    // chance excess is ~10 times a fitted mean's own variance (sigma^2 / m),
    // so counted from one sd up it widened the intervals of 16 % of models
    // that fit, and flat histories' 80 % intervals covered 84 % of the truth.
    let structural_var = match point_var {
        Some(v) => {
            let chance = MISFIT_CRITICAL * v * (2.0 / m.saturating_sub(k).max(1) as f64).sqrt();
            (residual_var - v - chance).max(0.0)
        }
        None => residual_var,
    };

    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let block = params.block.min(m.max(1));
    let replicates = affordable_replicates(model, x.len(), horizon, improved, params.replicates);
    let mut replicate_forecasts: Vec<Vec<f64>> = Vec::with_capacity(replicates);
    let mut y = x.to_vec();
    let span = (m - block + 1) as u64;
    for _ in 0..replicates {
        let mut i = 0;
        while i < m {
            // A block start uniform on 0..=m - block by one 32-bit multiply
            // (Lemire, ACM TOMACS 29, 2019, without the rejection step:
            // the bias, under span / 2^32, is far below a bootstrap's).
            let start = ((u64::from(rng.next_u32()) * span) >> 32) as usize;
            for j in 0..block.min(m - i) {
                y[from + i + j] = centre.fitted[from + i + j] + centred[start + j];
            }
            i += block;
        }
        if let Ok(f) = forecast_only(model, &y, horizon, improved)
            && f.iter().all(|v| v.is_finite())
        {
            replicate_forecasts.push(f);
        }
    }
    let replicates = replicate_forecasts.len();
    let mut mean = vec![0.0; horizon];
    let mut var = vec![0.0; horizon];
    if replicates >= MIN_REPLICATES {
        for f in &replicate_forecasts {
            for (h, v) in f.iter().enumerate() {
                mean[h] += v / replicates as f64;
            }
        }
        for f in &replicate_forecasts {
            for (h, v) in f.iter().enumerate() {
                var[h] += (v - mean[h]).powi(2) / (replicates - 1) as f64;
            }
        }
    } else {
        replicate_forecasts.clear();
    }
    let sd: Vec<f64> = var.iter().map(|v| (v + structural_var).sqrt()).collect();
    let band = |z: f64| Band {
        lo: centre
            .forecast
            .iter()
            .zip(&sd)
            .map(|(c, s)| c - z * s)
            .collect(),
        hi: centre
            .forecast
            .iter()
            .zip(&sd)
            .map(|(c, s)| c + z * s)
            .collect(),
    };
    let s = structural_var.sqrt();
    // The true coefficient is smooth: its misfit from the model persists
    // over the horizon rather than changing sign every step, so each path
    // carries one N(0, s^2) offset (an independent draw per step would
    // make some step exceed almost surely on a long horizon).
    let paths = replicate_forecasts
        .iter()
        .map(|f| {
            let misfit: f64 = rng.sample(StandardNormal);
            f.iter()
                .enumerate()
                .map(|(h, v)| centre.forecast[h] + (v - mean[h]) + s * misfit)
                .collect()
        })
        .collect();
    Ok(Uncertainty {
        intervals: Intervals {
            p80: band(Z80),
            p95: band(Z95),
        },
        structural_sd: s,
        point_se_rms: point_var.map(f64::sqrt),
        replicates,
        sd,
        paths,
    })
}

/// Work the bootstrap may do per forecast, in points fitted or stepped.
const BUDGET: usize = 4_000_000;

/// Replicates within [`BUDGET`]: all asked for, fewer for long series and
/// horizons, none (structural misfit only) when even [`MIN_REPLICATES`]
/// would cost more. The improved model refits a window per forecast step.
fn affordable_replicates(
    model: Concrete,
    n: usize,
    horizon: usize,
    improved: &ImprovedParams,
    asked: usize,
) -> usize {
    // A replicate resamples all n points; the improved model's rolling
    // forecast is counted as a refit of its last window per forecast step.
    // Its sliding sums cost far less now, but counting it so keeps the
    // replicates, and so every interval, what they were.
    let per_step = match model {
        Concrete::Improved => improved.resolve_window(n).unwrap_or(n).max(1),
        _ => 1,
    };
    let cost = n.saturating_add(horizon.saturating_mul(per_step)).max(1);
    let affordable = (BUDGET / cost).min(asked);
    if affordable < MIN_REPLICATES {
        0
    } else {
        affordable
    }
}

/// The last value's intervals, in closed form: its error against the
/// true coefficient h steps on is the last point's own estimation error,
/// the signal's random walk over h steps and its drift,
/// var(h) = se_n^2 + h q + (h d)^2, with d the mean step and q the steps'
/// variance beyond the two points' estimation variance (without standard
/// errors, half the steps' variance stands for se_n^2 and q is 0).
fn last_value(
    x: &[f64],
    se: Option<&[f64]>,
    horizon: usize,
    params: &IntervalParams,
) -> Uncertainty {
    let n = x.len();
    let steps: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let k = steps.len().max(1) as f64;
    let drift = steps.iter().sum::<f64>() / k;
    let step_var = steps.iter().map(|d| (d - drift).powi(2)).sum::<f64>() / (k - 1.0).max(1.0);
    let (point, walk, point_se_rms) = match se {
        Some(se) => {
            let noise = se.iter().map(|s| s * s).sum::<f64>() / n as f64;
            let chance = 2.0 * noise * (2.0 / k).sqrt();
            let last = se[n - 1].powi(2);
            (
                last,
                (step_var - 2.0 * noise - chance).max(0.0),
                Some(noise.sqrt()),
            )
        }
        None => (step_var / 2.0, 0.0, None),
    };
    let centre = x[n - 1];
    let sd: Vec<f64> = (1..=horizon)
        .map(|h| {
            let h = h as f64;
            (point + h * walk + (h * drift).powi(2)).sqrt()
        })
        .collect();
    let band = |z: f64| Band {
        lo: sd.iter().map(|s| centre - z * s).collect(),
        hi: sd.iter().map(|s| centre + z * s).collect(),
    };
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let paths = (0..params.replicates)
        .map(|_| {
            let e: f64 = rng.sample(StandardNormal);
            let mut level = centre + point.sqrt() * e;
            (0..horizon)
                .map(|_| {
                    let w: f64 = rng.sample(StandardNormal);
                    level += drift + walk.sqrt() * w;
                    level
                })
                .collect()
        })
        .collect::<Vec<Vec<f64>>>();
    Uncertainty {
        intervals: Intervals {
            p80: band(Z80),
            p95: band(Z95),
        },
        structural_sd: walk.sqrt(),
        point_se_rms,
        replicates: paths.len(),
        sd,
        paths: if params.replicates >= MIN_REPLICATES {
            paths
        } else {
            Vec::new()
        },
    }
}

/// When and how likely the true coefficient goes above a threshold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Crossing {
    /// The threshold, in the series' unit.
    pub value: f64,
    /// Probability that the coefficient exceeds `value` at some step of the
    /// horizon.
    pub p_exceed: f64,
    pub first_crossing: FirstCrossing,
}

/// The first step above the threshold: the median over the sampled paths
/// and its 80 % interval (10 % and 90 % quantiles). Indices count points
/// of the series (the first forecast step is index `len`); `None` where
/// that quantile of paths has not crossed within the horizon.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FirstCrossing {
    pub index: Option<usize>,
    /// Time of `index` (the service fills it in; the CLI has none).
    pub t: Option<f64>,
    pub lo: Option<usize>,
    pub hi: Option<usize>,
}

/// Crossing of `threshold` by the paths of `u`, forecasts of a series of
/// `len` points. Without paths (too few replicates) the forecast's own
/// normal margins stand in, step by step.
pub fn crossing(u: &Uncertainty, centre: &[f64], len: usize, threshold: f64) -> Crossing {
    let firsts: Vec<Option<usize>> = if u.paths.is_empty() {
        let p = exceed_probability(centre, &u.sd, threshold);
        let first = centre
            .iter()
            .zip(&u.sd)
            .position(|(c, s)| normal_exceed(*c, *s, threshold) >= 0.5);
        return Crossing {
            value: threshold,
            p_exceed: p,
            first_crossing: FirstCrossing {
                index: first.map(|h| len + h),
                t: None,
                lo: None,
                hi: None,
            },
        };
    } else {
        u.paths
            .iter()
            .map(|p| p.iter().position(|v| *v > threshold))
            .collect()
    };
    let crossed = firsts.iter().filter(|f| f.is_some()).count();
    let mut steps: Vec<usize> = firsts.iter().map(|f| f.unwrap_or(usize::MAX)).collect();
    steps.sort_unstable();
    let quantile = |q: f64| -> Option<usize> {
        let i = ((steps.len() - 1) as f64 * q).round() as usize;
        let s = steps[i];
        (s != usize::MAX).then(|| len + s)
    };
    Crossing {
        value: threshold,
        p_exceed: crossed as f64 / firsts.len() as f64,
        first_crossing: FirstCrossing {
            index: quantile(0.5),
            t: None,
            lo: quantile(0.1),
            hi: quantile(0.9),
        },
    }
}

/// P(exceeding `threshold` at some step) from each step's normal margin:
/// the largest single-step probability. The forecast's uncertainty is
/// mostly its parameters and a persistent misfit, which move all steps
/// together, so the steps cross nearly as one and the largest step's
/// probability is the whole path's (a lower bound otherwise).
///
/// A normal margin's probability falls as its z-score rises, so the
/// largest is that of the smallest z: one `erfc` per path, not per step
/// (the fleet view evaluates this for every gyro axis).
pub fn exceed_probability(forecast: &[f64], sd: &[f64], threshold: f64) -> f64 {
    let mut min_z = f64::INFINITY;
    let mut certain = 0.0_f64;
    for (f, s) in forecast.iter().zip(sd) {
        if *s <= 0.0 {
            certain = certain.max(normal_exceed(*f, *s, threshold));
        } else {
            let z = (threshold - f) / s;
            if z < min_z {
                min_z = z;
            }
        }
    }
    // With no step of positive spread min_z stays +inf, and erfc(+inf) = 0.
    certain.max(0.5 * statrs::function::erf::erfc(min_z / std::f64::consts::SQRT_2))
}

/// P(X > threshold) for X ~ N(mean, sd^2).
fn normal_exceed(mean: f64, sd: f64, threshold: f64) -> f64 {
    if sd <= 0.0 {
        return if mean > threshold { 1.0 } else { 0.0 };
    }
    let z = (threshold - mean) / sd;
    0.5 * statrs::function::erf::erfc(z / std::f64::consts::SQRT_2)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The one-`erfc` form equals the largest per-step probability,
    /// including steps without spread and steps that are not numbers.
    #[test]
    fn exceed_probability_is_the_largest_step_probability() {
        let cases: [(&[f64], &[f64], f64); 5] = [
            (&[1.0, 1.2, 1.1], &[0.1, 0.3, 0.05], 1.3),
            (&[1.0, 2.0], &[0.0, 0.5], 1.5),
            (&[1.0, 1.6], &[0.2, 0.0], 1.5),
            (&[f64::NAN, 1.0], &[0.1, 0.1], 1.1),
            (&[1.0, 1.0], &[0.0, 0.0], 2.0),
        ];
        for (f, sd, t) in cases {
            let per_step = f
                .iter()
                .zip(sd)
                .map(|(f, s)| normal_exceed(*f, *s, t))
                .fold(0.0, f64::max);
            assert_eq!(exceed_probability(f, sd, t), per_step, "{f:?} {sd:?} {t}");
        }
        assert!((exceed_probability(&[1.0], &[1.0], 1.0) - 0.5).abs() < 1e-15);
    }
    use crate::grey::models::predict;
    use rand_distr::{Distribution, Normal};

    /// A straight drift with known noise: the line's 80 % interval must
    /// cover the true line at about 80 % of future points over many seeds.
    #[test]
    fn linear_intervals_cover_a_true_line() {
        let (n, h, sigma) = (60, 30, 0.1);
        let (mut in80, mut in95, mut total) = (0usize, 0usize, 0usize);
        for seed in 0..100u64 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let noise = Normal::new(0.0, sigma).unwrap();
            let truth = |i: usize| 1.0 + 0.01 * i as f64;
            let x: Vec<f64> = (0..n).map(|i| truth(i) + noise.sample(&mut rng)).collect();
            let se = vec![sigma; n];
            let p = ImprovedParams::default();
            let centre = predict(Concrete::Linear, &x, h, &p).unwrap();
            let params = IntervalParams {
                seed,
                ..IntervalParams::default()
            };
            let u = bootstrap(Concrete::Linear, &x, Some(&se), &centre, &p, &params).unwrap();
            for k in 0..h {
                let t = truth(n + k);
                in80 += (u.intervals.p80.lo[k] <= t && t <= u.intervals.p80.hi[k]) as usize;
                in95 += (u.intervals.p95.lo[k] <= t && t <= u.intervals.p95.hi[k]) as usize;
                total += 1;
            }
        }
        let (c80, c95) = (in80 as f64 / total as f64, in95 as f64 / total as f64);
        eprintln!("coverage 80 % {c80}, 95 % {c95}");
        assert!((0.74..=0.86).contains(&c80), "80 % coverage {c80}");
        assert!((0.91..=0.985).contains(&c95), "95 % coverage {c95}");
    }

    #[test]
    fn crossing_is_certain_far_below_and_impossible_far_above() {
        let x: Vec<f64> = (0..40)
            .map(|i| 1.0 + 0.02 * i as f64 + 0.01 * ((i * 7) % 5) as f64)
            .collect();
        let p = ImprovedParams::default();
        let centre = predict(Concrete::Linear, &x, 20, &p).unwrap();
        let u = bootstrap(
            Concrete::Linear,
            &x,
            None,
            &centre,
            &p,
            &IntervalParams::default(),
        )
        .unwrap();
        let low = crossing(&u, &centre.forecast, x.len(), 0.5);
        assert_eq!(low.p_exceed, 1.0);
        assert_eq!(low.first_crossing.index, Some(40));
        let high = crossing(&u, &centre.forecast, x.len(), 100.0);
        assert_eq!(high.p_exceed, 0.0);
        assert_eq!(high.first_crossing.index, None);
    }
}
