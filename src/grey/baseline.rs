//! Naive forecasts a model has to beat: the training mean, the last value
//! and the least-squares line. A grey model that loses to them on a series
//! should not be the one a fleet view trusts (see [`super::auto`]).

use serde::{Deserialize, Serialize};

/// A naive forecaster.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Baseline {
    /// Every future value is the mean of the training values.
    Mean,
    /// Every future value is the last training value.
    Last,
    /// The ordinary least-squares line through the training values,
    /// extended.
    Linear,
}

impl Baseline {
    pub const ALL: [Baseline; 3] = [Baseline::Mean, Baseline::Last, Baseline::Linear];

    /// In-sample values at indices 0..n of `x` (for `Last`, the previous
    /// value, the first repeating itself).
    pub fn fitted(self, x: &[f64]) -> Vec<f64> {
        match self {
            Baseline::Mean => vec![mean(x); x.len()],
            Baseline::Last => {
                let mut out = Vec::with_capacity(x.len());
                out.extend(x.first().copied());
                out.extend(x.iter().take(x.len().saturating_sub(1)).copied());
                out
            }
            Baseline::Linear => {
                let (level, slope) = line(x);
                (0..x.len()).map(|i| level + slope * i as f64).collect()
            }
        }
    }

    /// Values at indices n..n+horizon after the training series `x`.
    pub fn forecast(self, x: &[f64], horizon: usize) -> Vec<f64> {
        let n = x.len();
        match self {
            Baseline::Mean => vec![mean(x); horizon],
            Baseline::Last => vec![x.last().copied().unwrap_or(f64::NAN); horizon],
            Baseline::Linear => {
                let (level, slope) = line(x);
                (n..n + horizon).map(|i| level + slope * i as f64).collect()
            }
        }
    }
}

fn mean(x: &[f64]) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    x.iter().sum::<f64>() / x.len() as f64
}

/// Intercept (at index 0) and slope per index of the least-squares line.
fn line(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    if x.len() < 2 {
        return (mean(x), 0.0);
    }
    let t_mean = (n - 1.0) / 2.0;
    let y_mean = mean(x);
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, y) in x.iter().enumerate() {
        let dt = i as f64 - t_mean;
        sxy += dt * (y - y_mean);
        sxx += dt * dt;
    }
    let slope = sxy / sxx;
    (y_mean - slope * t_mean, slope)
}

/// Mean absolute error of `predicted` against `actual`.
pub fn mae(actual: &[f64], predicted: &[f64]) -> f64 {
    if actual.is_empty() {
        return f64::NAN;
    }
    actual
        .iter()
        .zip(predicted)
        .map(|(a, p)| (a - p).abs())
        .sum::<f64>()
        / actual.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_recovers_an_exact_line_and_extends_it() {
        let x: Vec<f64> = (0..10).map(|i| 2.0 + 0.5 * i as f64).collect();
        let f = Baseline::Linear.forecast(&x, 3);
        for (k, v) in f.iter().enumerate() {
            assert!((v - (2.0 + 0.5 * (10 + k) as f64)).abs() < 1e-12, "{f:?}");
        }
        let fitted = Baseline::Linear.fitted(&x);
        assert!(fitted.iter().zip(&x).all(|(a, b)| (a - b).abs() < 1e-12));
    }

    #[test]
    fn mean_and_last_hold_their_level() {
        let x = [1.0, 3.0, 2.0, 6.0];
        assert_eq!(Baseline::Mean.forecast(&x, 2), vec![3.0, 3.0]);
        assert_eq!(Baseline::Last.forecast(&x, 2), vec![6.0, 6.0]);
        assert_eq!(Baseline::Last.fitted(&x), vec![1.0, 1.0, 3.0, 2.0]);
        assert!((mae(&[1.0, 2.0], &[2.0, 0.0]) - 1.5).abs() < 1e-15);
    }
}
