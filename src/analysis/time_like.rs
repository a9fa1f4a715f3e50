//! A warning for an axis that reads like time: strictly increasing in
//! near-equal steps, which no gyro's rate or increments do. It most often
//! means a time column under a name the CSV parser does not recognise
//! ([`crate::recording::ColumnChoice`]), whose "coefficients" would mean
//! nothing.

use crate::recording::{Recording, Signal};

/// Fewest samples for the test to say anything.
const MIN_SAMPLES: usize = 3;

/// How far a step may stray from the first one, as a fraction of it
/// (loggers' time stamps jitter).
const STEP_TOLERANCE: f64 = 0.5;

/// One warning per axis of `rec` that looks like time. Accumulated angle
/// input is left out: a gyro's angle does grow steadily under a bias.
pub fn warnings(rec: &Recording) -> Vec<String> {
    if rec.signal != Signal::RateDph {
        return Vec::new();
    }
    rec.axes
        .iter()
        .filter(|a| looks_like_time(&a.values))
        .map(|a| {
            format!(
                "axis {:?} rises in steady steps, as a time column does: if it is time, \
                 name it with time_column (--time-column), or choose the gyro axes with \
                 columns (--columns); its coefficients mean nothing",
                a.name
            )
        })
        .collect()
}

fn looks_like_time(values: &[f64]) -> bool {
    if values.len() < MIN_SAMPLES {
        return false;
    }
    let first = values[1] - values[0];
    first > 0.0
        && values.windows(2).all(|w| {
            let step = w[1] - w[0];
            step > 0.0 && (step - first).abs() <= STEP_TOLERANCE * first
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::{Axis, InputKind, Unit};

    fn rec(signal: Signal, columns: &[(&str, Vec<f64>)]) -> Recording {
        Recording {
            sample_rate_hz: 100.0,
            kind: InputKind::Rate,
            unit: Unit::DegPerS,
            signal,
            axes: columns
                .iter()
                .map(|(n, v)| Axis {
                    name: n.to_string(),
                    values: v.clone(),
                })
                .collect(),
            timing: None,
        }
    }

    #[test]
    fn a_steady_ramp_is_flagged_and_noise_is_not() {
        let ramp: Vec<f64> = (0..500)
            .map(|i| 1000.0 + f64::from(i) * 0.01 + if i % 2 == 0 { 0.001 } else { 0.0 })
            .collect();
        let noise: Vec<f64> = (0..500).map(|i| f64::from((i * 37) % 11) - 5.0).collect();
        let r = rec(
            Signal::RateDph,
            &[("time_stamp", ramp.clone()), ("gx", noise)],
        );
        let w = warnings(&r);
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].starts_with("axis \"time_stamp\" rises"), "{}", w[0]);
        // An accumulated angle may rise steadily: not flagged.
        assert!(warnings(&rec(Signal::AngleArcsec, &[("angle", ramp)])).is_empty());
        // A ramp with one step back is not time.
        let mut back: Vec<f64> = (0..100).map(f64::from).collect();
        back[50] = 48.0;
        assert!(!looks_like_time(&back));
        assert!(!looks_like_time(&[1.0, 2.0]));
    }
}
