//! Classic GM(1,1), paper eqs. 1-9: 1-AGO, background values, least squares
//! for (a, b) and the restored time response.
//!
//! Two numerical choices differ from the printed formulas but not in value:
//! the least-squares problem of eq. 6 is solved from centred sums (the
//! intercept column of B separates out; not by inverting B^T B, which loses
//! half the digits for long series), and the responses of eqs. 8-9 are
//! written with `expm1` so that they stay exact as a -> 0 (where b/a blows
//! up).

use serde::{Deserialize, Serialize};

use super::{GreyError, check_finite};

/// Eq. 1: GM(1,1) needs n >= 4 points.
pub const MIN_POINTS: usize = 4;
/// |a| >= 2 makes the grey differential equation meaningless (Liu Sifeng,
/// Grey Systems Theory and Applications: GM(1,1) is unusable for -a >= 2).
pub const MAX_ABS_A: f64 = 2.0;

/// A fitted GM(1,1): development coefficient `a`, grey input `b`, the first
/// value x0(1) that anchors the response, and the length `n` fitted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gm11 {
    pub a: f64,
    pub b: f64,
    pub x0_first: f64,
    pub n: usize,
}

/// What eq. 6 needs of the m = n - 1 pairs (z(k), x0(k)), k = 2..n: the
/// means, the centred sums Szz = sum (z - mean z)^2 and Szy = sum (z -
/// mean z)(x0 - mean x0), and the uncentred sum of z^2 (for the rank test).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct BackgroundSums {
    pub m: f64,
    pub mean_z: f64,
    pub mean_y: f64,
    pub szz: f64,
    pub szy: f64,
    pub zz: f64,
}

/// (e^t - 1)/t, continuous at t = 0.
fn expm1_over(t: f64) -> f64 {
    if t == 0.0 { 1.0 } else { t.exp_m1() / t }
}

impl Gm11 {
    /// Fits eqs. 2-6 to `x0` (strictly positive, finite, n >= 4).
    pub fn fit(x0: &[f64]) -> Result<Self, GreyError> {
        Self::fit_named("series", x0)
    }

    /// As [`Gm11::fit`], naming `parameter` in errors.
    pub fn fit_named(parameter: &'static str, x0: &[f64]) -> Result<Self, GreyError> {
        let n = x0.len();
        if n < MIN_POINTS {
            return Err(GreyError::TooFewPoints {
                parameter,
                min: MIN_POINTS,
                got: n,
            });
        }
        // One pass over valid input (bootstraps and rolling forecasts refit
        // long series many times); invalid input gets the first
        // non-finite value reported before the first non-positive one.
        if !x0.iter().all(|v| v.is_finite() && *v > 0.0) {
            check_finite(parameter, x0)?;
            if let Some((index, &value)) = x0.iter().enumerate().find(|(_, v)| **v <= 0.0) {
                return Err(GreyError::NonPositive {
                    parameter,
                    index,
                    value,
                });
            }
        }
        // Eq. 2 (1-AGO) and eq. 3 (background values z(k), k = 2..n), one
        // pass at a time: the running sum x1 is recomputed, not stored.
        let background = || {
            let mut x1 = x0[0];
            x0[1..].iter().map(move |&v| {
                let z = x1 + v / 2.0;
                x1 += v;
                (z, v)
            })
        };
        // Eq. 6: least squares of x0(k) = -a z(k) + b. With an intercept
        // column the problem separates: centred z and x0 give the slope,
        // the means give b. Two passes (means, then centred sums) keep it
        // as accurate as a QR of B, without forming B.
        let m = (n - 1) as f64;
        let (sum_z, sum_y) = background().fold((0.0, 0.0), |(sz, sy), (z, y)| (sz + z, sy + y));
        let (mean_z, mean_y) = (sum_z / m, sum_y / m);
        let (szz, szy, zz) = background().fold((0.0, 0.0, 0.0), |(szz, szy, zz), (z, y)| {
            let dz = z - mean_z;
            (szz + dz * dz, szy + dz * (y - mean_y), zz + z * z)
        });
        Self::from_sums(
            parameter,
            &BackgroundSums {
                m,
                mean_z,
                mean_y,
                szz,
                szy,
                zz,
            },
            x0[0],
            n,
        )
    }

    /// Eq. 6 solved from the sums of the background values z(k) and the
    /// values x0(k), k = 2..n, of a series of `n` points starting at
    /// `x0_first` (input already checked).
    pub(super) fn from_sums(
        parameter: &'static str,
        s: &BackgroundSums,
        x0_first: f64,
        n: usize,
    ) -> Result<Self, GreyError> {
        let BackgroundSums {
            m,
            mean_z,
            mean_y,
            szz,
            szy,
            zz,
        } = *s;
        // The rank test of a QR of B = [-z, 1]: |R11| = |z|, and |R22|, the
        // part of the ones column orthogonal to z, is sqrt(m Szz) / |z|.
        let r00 = zz.sqrt();
        let r11 = (m * szz).sqrt() / r00;
        let full_rank = r00.is_finite() && r11.is_finite() && r11 > 16.0 * f64::EPSILON * r00;
        if !full_rank {
            return Err(GreyError::Degenerate {
                parameter,
                reason: format!("|R22| = {r11:e} relative to |R11| = {r00:e}"),
            });
        }
        let a = -szy / szz;
        let b = mean_y + a * mean_z;
        if !a.is_finite() || !b.is_finite() {
            return Err(GreyError::Degenerate {
                parameter,
                reason: format!("a = {a}, b = {b}"),
            });
        }
        if a.abs() >= MAX_ABS_A {
            return Err(GreyError::DevelopmentCoefficient { parameter, a });
        }
        Ok(Self { a, b, x0_first, n })
    }

    /// Eqs. 7-8: x̂(1)(k) for 1-based k, written as
    /// x0(1) e^{-a(k-1)} + b (1 - e^{-a(k-1)})/a.
    pub fn cumulative(&self, k: usize) -> f64 {
        let t = k.saturating_sub(1) as f64;
        // One expm1 serves both terms: e^{-at} = 1 + m and
        // t (e^{-at} - 1)/(-at) = m / (-a), both exact as a -> 0.
        let u = -self.a * t;
        if u == 0.0 {
            return self.x0_first + self.b * t;
        }
        let m = u.exp_m1();
        self.x0_first * (1.0 + m) + self.b * t * (m / u)
    }

    /// Eq. 9: restored x̂(0)(k) for 1-based k; x̂(0)(1) = x0(1), and for
    /// k >= 2, (x0(1) - b/a)(1 - e^a) e^{-a(k-1)} = (b - a x0(1)) (e^a - 1)/a e^{-a(k-1)}.
    pub fn value(&self, k: usize) -> f64 {
        if k <= 1 {
            return self.x0_first;
        }
        let t = (k - 1) as f64;
        (self.b - self.a * self.x0_first) * expm1_over(self.a) * (-self.a * t).exp()
    }

    /// x̂(0)(k), k = 1..n.
    pub fn fitted(&self) -> Vec<f64> {
        (1..=self.n).map(|k| self.value(k)).collect()
    }

    /// x̂(0)(k), k = n+1..n+horizon; an error if a value overflows.
    pub fn forecast(&self, horizon: usize) -> Result<Vec<f64>, GreyError> {
        (1..=horizon)
            .map(|step| {
                let v = self.value(self.n + step);
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(GreyError::Overflow { step })
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cumulative_response_is_eq_8_and_its_limit_at_a_zero() {
        let gm = Gm11 {
            a: -0.03,
            b: 2.0,
            x0_first: 5.0,
            n: 10,
        };
        for k in 1..40 {
            let t = (k - 1) as f64;
            let eq8 = (gm.x0_first - gm.b / gm.a) * (-gm.a * t).exp() + gm.b / gm.a;
            assert!((gm.cumulative(k) - eq8).abs() <= 1e-12 * eq8.abs(), "k {k}");
        }
        // a -> 0: x1(k) -> x0(1) + b (k - 1), with no 0/0.
        let flat = Gm11 { a: 1e-300, ..gm };
        assert!((flat.cumulative(11) - (5.0 + 2.0 * 10.0)).abs() < 1e-12);
        let zero = Gm11 { a: 0.0, ..gm };
        assert_eq!(zero.cumulative(11), 25.0);
    }

    #[test]
    fn centred_sums_recover_an_exact_exponential() {
        // x0(k) = c e^{-a (k-1)} is an exact GM(1,1) series only in the
        // limit; its least-squares a is close to the generating one.
        let x: Vec<f64> = (0..200).map(|k| 3.0 * (0.01 * k as f64).exp()).collect();
        let gm = Gm11::fit(&x).unwrap();
        assert!((gm.a + 0.01).abs() < 1e-5, "a = {}", gm.a);
        let constant = vec![2.0; 30];
        let gm = Gm11::fit(&constant).unwrap();
        assert!(gm.a.abs() < 1e-12 && (gm.b - 2.0).abs() < 1e-9, "{gm:?}");
    }
}
