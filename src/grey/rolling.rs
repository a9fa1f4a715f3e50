//! Rolling ("metabolic") GM(1,1), paper section 3.2 step 3: a window of fixed
//! length w; to predict point j the model is fitted on exactly the w points
//! before j (drop the oldest, add the newest) and predicts one step.

use super::gm11::BackgroundSums;
use super::residual::{ResidualSkip, residual_of_tail, same_sign_run};
use super::{CorrectedGm, Gm11, GreyError, MIN_POINTS};

fn check_window(window: usize, len: usize) -> Result<(), GreyError> {
    if window < MIN_POINTS || window > len {
        return Err(GreyError::InvalidParameter {
            parameter: "window",
            reason: format!("must be in {MIN_POINTS}..={len}, got {window}"),
        });
    }
    Ok(())
}

/// One-step prediction of the point after `y` from its last `window` points.
pub fn one_step(y: &[f64], window: usize, min_tail: Option<usize>) -> Result<f64, GreyError> {
    check_window(window, y.len())?;
    let model = CorrectedGm::fit(&y[y.len() - window..], min_tail)?;
    Ok(model.value(window + 1))
}

/// The model fitted on the last `window` points of `y`.
pub fn last_window_model(
    y: &[f64],
    window: usize,
    min_tail: Option<usize>,
) -> Result<CorrectedGm, GreyError> {
    check_window(window, y.len())?;
    CorrectedGm::fit(&y[y.len() - window..], min_tail)
}

/// `horizon` values after `y`: predict one step, append the prediction,
/// drop the oldest point, refit, repeat.
///
/// The first model is the plain refit of the last `window` points. Each
/// later one comes from a [`SlidingWindow`]: a slide changes one pair of
/// eq. 6 at each end, so the refit costs O(1) (plus the residual tail)
/// instead of O(window); a window of 36 000 frames refitted 120 times was
/// most of a forecast's time. At each slide the two give a and b within
/// 1e-9 (the tests below). Not always the same residual tail: where a
/// residual at the tail's edge is zero to rounding, as the residuals of a
/// window full of predictions come to be, its sign is rounding's choice
/// in a refit too, and a forecast can then move by more (1.4e-4 in one
/// 7-step case).
pub fn rolling_forecast(
    y: &[f64],
    window: usize,
    horizon: usize,
    min_tail: Option<usize>,
) -> Result<Vec<f64>, GreyError> {
    check_window(window, y.len())?;
    let first = &y[y.len() - window..];
    let mut out = Vec::with_capacity(horizon);
    if horizon == 0 {
        return Ok(out);
    }
    let mut model = CorrectedGm::fit(first, min_tail)?;
    let mut sliding = SlidingWindow::new(first, horizon);
    for step in 1..=horizon {
        if step > 1 {
            if sliding.drifted() {
                sliding = SlidingWindow::new(sliding.current(), horizon - step + 1);
            }
            model = sliding.model(min_tail)?;
        }
        let v = model.value(window + 1);
        if !v.is_finite() {
            return Err(GreyError::Overflow { step });
        }
        out.push(v);
        if step < horizon {
            sliding.slide(v);
        }
    }
    Ok(out)
}

/// A GM(1,1) window sliding along a growing series. The pairs (z(k),
/// x0(k)) of eq. 6 are kept as sums about fixed references, with z in
/// absolute terms (the background value of the series since the window
/// was made; a window's own z differ by the sum before the window, a
/// constant that centred sums do not see). [`SlidingWindow::drifted`]
/// says when to make it again from the current window.
struct SlidingWindow {
    /// Every value: the first window, then each appended prediction.
    values: Vec<f64>,
    /// `prefix[i]` = values[0] + ... + values[i - 1], summed in order.
    prefix: Vec<f64>,
    /// Index in `values` of the window's first point.
    start: usize,
    window: usize,
    /// References of the sums: the first window's mean z and mean x0.
    ref_z: f64,
    ref_y: f64,
    /// Sums over the window's pairs of dz = z - ref_z and dy = x0 - ref_y.
    dz: f64,
    dzz: f64,
    dy: f64,
    dyy: f64,
    dzy: f64,
}

impl SlidingWindow {
    /// The window `first` (checked by its first refit), with room for
    /// `horizon` more values.
    fn new(first: &[f64], horizon: usize) -> Self {
        let mut values = Vec::with_capacity(first.len() + horizon);
        values.extend_from_slice(first);
        let mut prefix = Vec::with_capacity(values.capacity() + 1);
        prefix.push(0.0);
        for v in first {
            prefix.push(prefix[prefix.len() - 1] + v);
        }
        let mut s = SlidingWindow {
            values,
            prefix,
            start: 0,
            window: first.len(),
            ref_z: 0.0,
            ref_y: 0.0,
            dz: 0.0,
            dzz: 0.0,
            dy: 0.0,
            dyy: 0.0,
            dzy: 0.0,
        };
        let m = (s.window - 1) as f64;
        let (sum_z, sum_y) = (1..s.window).fold((0.0, 0.0), |(sz, sy), i| {
            let (z, y) = s.pair(i);
            (sz + z, sy + y)
        });
        s.ref_z = sum_z / m;
        s.ref_y = sum_y / m;
        for i in 1..s.window {
            s.add(i, 1.0);
        }
        s
    }

    /// The background value (eq. 3, on the whole series so far) and the
    /// value of point `i`.
    fn pair(&self, i: usize) -> (f64, f64) {
        (self.prefix[i] + self.values[i] / 2.0, self.values[i])
    }

    /// Adds (`sign` 1) or removes (-1) the pair of point `i`.
    fn add(&mut self, i: usize, sign: f64) {
        let (z, y) = self.pair(i);
        let (dz, dy) = (z - self.ref_z, y - self.ref_y);
        self.dz += sign * dz;
        self.dzz += sign * dz * dz;
        self.dy += sign * dy;
        self.dyy += sign * dy * dy;
        self.dzy += sign * dz * dy;
    }

    /// The window's values.
    fn current(&self) -> &[f64] {
        &self.values[self.start..self.start + self.window]
    }

    /// Whether the window moved so far from the references that the sums
    /// would cancel: a mean offset beyond one standard deviation, in z or
    /// in x0, or a sum before the window above the window's own (each
    /// loses at most a bit or two to cancellation until then). A steep
    /// forecast drifts at every step, and is refitted from scratch.
    fn drifted(&self) -> bool {
        let m = (self.window - 1) as f64;
        let szz = self.dzz - self.dz * self.dz / m;
        let syy = self.dyy - self.dy * self.dy / m;
        let before = self.prefix[self.start];
        let inside = self.prefix[self.start + self.window] - before;
        self.dz * self.dz > m * szz || self.dy * self.dy > m * syy || before > inside
    }

    /// Appends `v` and drops the oldest point.
    fn slide(&mut self, v: f64) {
        self.add(self.start + 1, -1.0);
        self.start += 1;
        self.values.push(v);
        self.prefix.push(self.prefix[self.prefix.len() - 1] + v);
        self.add(self.values.len() - 1, 1.0);
    }

    /// The corrected GM(1,1) of the current window: eq. 6 from the sums,
    /// then the residual model of its same-sign tail.
    fn model(&self, min_tail: Option<usize>) -> Result<CorrectedGm, GreyError> {
        let w = self.window;
        let newest = self.values[self.values.len() - 1];
        // The first window passed the checks of its refit, and every later
        // value is a finite prediction; only its sign is left to check.
        if newest <= 0.0 {
            return Err(GreyError::NonPositive {
                parameter: "window",
                index: w - 1,
                value: newest,
            });
        }
        let m = (w - 1) as f64;
        let before = self.prefix[self.start];
        let mean_z = self.ref_z + self.dz / m - before;
        let szz = self.dzz - self.dz * self.dz / m;
        let sums = BackgroundSums {
            m,
            mean_z,
            mean_y: self.ref_y + self.dy / m,
            szz,
            szy: self.dzy - self.dz * self.dy / m,
            zz: szz + m * mean_z * mean_z,
        };
        let gm = Gm11::from_sums("window", &sums, self.values[self.start], w)?;
        let (correction, skipped) = match min_tail {
            None => (None, Some(ResidualSkip::Disabled)),
            Some(t) => {
                // Eq. 16 from the end of the window back, as far as the
                // residuals keep one sign. The first point's residual is 0
                // exactly, as in a refit (x1(1) = x0(1) = x̂1(1)): a
                // difference of sums would leave rounding there, and a
                // tail could run through it.
                let residuals = (0..w).rev().map(|j| {
                    let x1 = if j == 0 {
                        self.values[self.start]
                    } else {
                        self.prefix[self.start + j + 1] - before
                    };
                    x1 - gm.cumulative(j + 1)
                });
                let mut tail = same_sign_run(residuals);
                tail.reverse();
                match residual_of_tail(&tail, w, t) {
                    Ok(c) => (Some(c), None),
                    Err(s) => (None, Some(s)),
                }
            }
        };
        Ok(CorrectedGm {
            gm,
            correction,
            skipped,
        })
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;

    /// The rolling forecast as the paper states it: a full refit of the
    /// window at every step.
    fn refit_every_step(
        y: &[f64],
        window: usize,
        horizon: usize,
        min_tail: Option<usize>,
    ) -> Result<Vec<f64>, GreyError> {
        let mut buf: Vec<f64> = y[y.len() - window..].to_vec();
        let mut out = Vec::new();
        for step in 1..=horizon {
            let v = CorrectedGm::fit(&buf, min_tail)?.value(window + 1);
            if !v.is_finite() {
                return Err(GreyError::Overflow { step });
            }
            out.push(v);
            buf.remove(0);
            buf.push(v);
        }
        Ok(out)
    }

    /// A drifting positive series: `level` (1 + drift i) (1 + spread e_i).
    fn series(noise: &[f64], level: f64, drift: f64, spread: f64) -> Vec<f64> {
        noise
            .iter()
            .enumerate()
            .map(|(i, e)| level * (1.0 + drift * i as f64).max(0.05) * (1.0 + spread * e))
            .collect()
    }

    fn window_of(len: usize, frac: f64) -> usize {
        MIN_POINTS + ((len - MIN_POINTS) as f64 * frac) as usize
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        /// At every slide, on the same window, the sums give the refit's
        /// a and b within 1e-9 and the same residual tail, except where a
        /// residual at the tail's edge is zero to rounding (exact lines and
        /// windows full of predictions do that): which side of zero it
        /// falls then is rounding's choice, for the refit as much as for
        /// the sums.
        #[test]
        fn each_slide_fits_what_a_refit_of_the_window_does(
            noise in prop::collection::vec(-1.0f64..1.0, 8..300),
            level in 0.01f64..1e3,
            drift in -0.004f64..0.004,
            spread in prop_oneof![Just(0.0), 0.0f64..0.3],
            window_frac in 0.0f64..1.0,
            horizon in 1usize..150,
        ) {
            let y = series(&noise, level, drift, spread);
            let window = window_of(y.len(), window_frac);
            let mut buf: Vec<f64> = y[y.len() - window..].to_vec();
            let mut sliding = SlidingWindow::new(&buf, horizon);
            for step in 2..=horizon {
                let Ok(slow) = CorrectedGm::fit(&buf, Some(4)) else { break };
                let v = slow.value(window + 1);
                if !(v.is_finite() && v > 0.0) {
                    break;
                }
                buf.remove(0);
                buf.push(v);
                sliding.slide(v);
                if sliding.drifted() {
                    sliding = SlidingWindow::new(sliding.current(), horizon - step + 1);
                }
                let (Ok(slow), Ok(fast)) = (CorrectedGm::fit(&buf, Some(4)), sliding.model(Some(4)))
                else {
                    prop_assert_eq!(
                        CorrectedGm::fit(&buf, Some(4)).is_ok(),
                        sliding.model(Some(4)).is_ok()
                    );
                    break;
                };
                let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-9 * scale;
                prop_assert!(close(fast.gm.a, slow.gm.a, slow.gm.a.abs().max(1e-6)), "step {}: a {} against {}", step, fast.gm.a, slow.gm.a);
                prop_assert!(close(fast.gm.b, slow.gm.b, slow.gm.b.abs()), "step {}: b {} against {}", step, fast.gm.b, slow.gm.b);
                let tail = |m: &CorrectedGm| m.correction.as_ref().map_or(0, |c| c.tail_len);
                let (tf, ts) = (tail(&fast), tail(&slow));
                if tf == ts {
                    prop_assert!(close(fast.value(window + 1), slow.value(window + 1), slow.value(window + 1).abs()));
                } else {
                    // Some residual where the tails part is zero to
                    // rounding, against the cumulative sum it is the
                    // difference of.
                    let q = super::super::residual::ago_residuals(&buf, &slow.gm);
                    let mut x1 = 0.0;
                    let relative: Vec<f64> = buf.iter().zip(&q).map(|(v, q)| { x1 += v; (q / x1).abs() }).collect();
                    let parting = &relative[window - tf.max(ts)..];
                    let least = parting.iter().copied().fold(f64::INFINITY, f64::min);
                    prop_assert!(least <= 1e-9, "step {}: tails {} against {}, least residual {:e} of x1", step, tf, ts, least);
                }
            }
        }

        /// Noisy drifting series of any length, window and horizon,
        /// without the residual correction: the whole forecast is the
        /// refit's within 1e-9. With it, the test above is the check at
        /// each slide: as the window fills with predictions, their
        /// residuals come near zero, where the tail's edge is rounding's
        /// choice, and one such choice moved a 7-step forecast by 1.4e-4
        /// (for the refit, a change of its input in the last bit does the
        /// same). The noise comes from a seed, so that shrinking cannot
        /// make it an exact line.
        #[test]
        fn sliding_sums_forecast_what_a_refit_does(
            seed in any::<u64>(),
            len in 8usize..300,
            level in 0.01f64..1e3,
            drift in -0.004f64..0.004,
            spread in 0.01f64..0.3,
            window_frac in 0.0f64..1.0,
            horizon in 1usize..150,
        ) {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let noise: Vec<f64> = (0..len).map(|_| rng.random_range(-1.0..1.0)).collect();
            let y = series(&noise, level, drift, spread);
            let window = window_of(y.len(), window_frac);
            let fast = rolling_forecast(&y, window, horizon, None);
            let slow = refit_every_step(&y, window, horizon, None);
            match (fast, slow) {
                (Ok(f), Ok(s)) => {
                    for (h, (a, b)) in f.iter().zip(&s).enumerate() {
                        prop_assert!((a - b).abs() <= 1e-9 * b.abs(), "step {}: {} against {}", h + 1, a, b);
                    }
                }
                // The same refusal; a value in it may differ in its last
                // digits.
                (Err(a), Err(b)) => prop_assert_eq!(std::mem::discriminant(&a), std::mem::discriminant(&b)),
                (f, s) => prop_assert!(false, "{:?} against {:?}", f, s),
            }
        }
    }
}
