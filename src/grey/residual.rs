//! Residual-correction GM(1,1), paper eqs. 16-18, with Liu Sifeng's rule for
//! the modelable residual tail: the residuals q(k) = x(1)(k) - x̂(1)(k)
//! (eq. 16, on the 1-AGO level) from some index i to n must share one sign
//! and number at least 4; a GM(1,1) is fitted to |q| on that tail and its
//! response, with the tail's sign, is added to x̂(1) for k >= i (eq. 17).
//!
//! Restoration: eq. 18 prints the derivative form of both terms. We restore
//! x̂(0) from the corrected x̂(1) by exact differencing, as in eq. 9, so the
//! base term equals the classic model and the correction for k > i is the
//! change of the fitted residual, sign * (q̂(k-i+1) - q̂(k-i)); both agree
//! with eq. 18 to first order in a and a'. The correction is anchored at i
//! (x̂(1)_corrected(i) - x̂(1)(i) = 0 offset), so no step appears at k = i.

use serde::{Deserialize, Serialize};

use super::{Gm11, GreyError, MIN_POINTS};

/// Liu Sifeng's minimum tail length.
pub const MIN_TAIL: usize = MIN_POINTS;

/// A fitted residual model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResidualCorrection {
    /// 1-based index i where the same-sign tail starts.
    pub start_index: usize,
    /// Number of tail points, n - i + 1.
    pub tail_len: usize,
    /// Sign of the tail residuals, +1 or -1.
    pub sign: f64,
    /// a' of the GM(1,1) on |q(i..n)|.
    pub a_prime: f64,
    /// b' of the GM(1,1) on |q(i..n)|.
    pub b_prime: f64,
    /// |q(i)|, the anchor of the residual response.
    pub q_first: f64,
}

/// Why no residual correction was applied.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "reason")]
pub enum ResidualSkip {
    /// Correction disabled by the caller.
    Disabled,
    /// The longest same-sign tail is shorter than required.
    NoSameSignTail { longest: usize, required: usize },
    /// The tail's GM(1,1) could not be fitted (e.g. |a'| >= 2).
    TailModelRejected { detail: String },
}

impl ResidualCorrection {
    fn tail_model(&self) -> Gm11 {
        Gm11 {
            a: self.a_prime,
            b: self.b_prime,
            x0_first: self.q_first,
            n: self.tail_len,
        }
    }

    /// Additive correction of x̂(0)(k), 1-based k (0 for k <= i).
    pub fn correction(&self, k: usize) -> f64 {
        if k <= self.start_index {
            return 0.0;
        }
        let m = k - self.start_index;
        let tail = self.tail_model();
        self.sign * (tail.value(m + 1) - tail.value(m))
    }
}

/// Eq. 16: q(k) = x(1)(k) - x̂(1)(k), k = 1..n.
pub fn ago_residuals(x0: &[f64], gm: &Gm11) -> Vec<f64> {
    let mut acc = 0.0;
    x0.iter()
        .enumerate()
        .map(|(j, v)| {
            acc += v;
            acc - gm.cumulative(j + 1)
        })
        .collect()
}

/// 0-based start of the longest tail of `q` whose values are all strictly
/// of one sign (`q.len()` if the last value is 0).
pub fn same_sign_tail_start(q: &[f64]) -> usize {
    q.len() - same_sign_run(q.iter().rev().copied()).len()
}

/// The longest same-sign tail of the eq. 16 residuals of `gm` on `x0`
/// (empty if the last residual is 0): the values of
/// `ago_residuals(x0, gm)[same_sign_tail_start(..)..]`, bit for bit, with
/// the fitted response evaluated only on the tail and the point before it.
/// A rolling forecast refits a window of tens of thousands of points at
/// every step, and the exponential of every point was most of its time.
fn same_sign_tail(x0: &[f64], gm: &Gm11) -> Vec<f64> {
    let mut acc = 0.0;
    let x1: Vec<f64> = x0
        .iter()
        .map(|v| {
            acc += v;
            acc
        })
        .collect();
    let residuals = x1
        .iter()
        .enumerate()
        .rev()
        .map(|(j, a)| a - gm.cumulative(j + 1));
    let mut tail = same_sign_run(residuals);
    tail.reverse();
    tail
}

/// The leading values of `values` that are all strictly of one sign,
/// read lazily: nothing past the first change of sign (or zero) is asked for.
pub(super) fn same_sign_run(values: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut run = Vec::new();
    let mut sign = None;
    for q in values {
        let positive = q > 0.0;
        if q == 0.0 || sign.is_some_and(|s| s != positive) {
            break;
        }
        sign = Some(positive);
        run.push(q);
    }
    run
}

/// Fits the residual model of eqs. 16-17 on the same-sign tail of the
/// residuals of `gm` on `x0`, if the tail has at least `min_tail` points.
pub fn fit_residual(
    x0: &[f64],
    gm: &Gm11,
    min_tail: usize,
) -> Result<ResidualCorrection, ResidualSkip> {
    residual_of_tail(&same_sign_tail(x0, gm), x0.len(), min_tail)
}

/// The residual model of eqs. 16-17 on `q`, the same-sign tail of the
/// residuals of a series of `n` points, if it has at least `min_tail`
/// points.
pub(super) fn residual_of_tail(
    q: &[f64],
    n: usize,
    min_tail: usize,
) -> Result<ResidualCorrection, ResidualSkip> {
    let tail_len = q.len();
    if tail_len < min_tail.max(MIN_TAIL) {
        return Err(ResidualSkip::NoSameSignTail {
            longest: tail_len,
            required: min_tail.max(MIN_TAIL),
        });
    }
    let start = n - tail_len;
    let sign = if q[tail_len - 1] > 0.0 { 1.0 } else { -1.0 };
    let magnitude: Vec<f64> = q.iter().map(|v| v.abs()).collect();
    match Gm11::fit_named("residual tail", &magnitude) {
        Ok(tail) => Ok(ResidualCorrection {
            start_index: start + 1,
            tail_len,
            sign,
            a_prime: tail.a,
            b_prime: tail.b,
            q_first: tail.x0_first,
        }),
        Err(e) => Err(ResidualSkip::TailModelRejected {
            detail: e.to_string(),
        }),
    }
}

/// GM(1,1) with optional residual correction (eq. 18 as restored above).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CorrectedGm {
    pub gm: Gm11,
    pub correction: Option<ResidualCorrection>,
    pub skipped: Option<ResidualSkip>,
}

impl CorrectedGm {
    /// Fits GM(1,1) to `x0` and, when `min_tail` is `Some`, the residual model.
    pub fn fit(x0: &[f64], min_tail: Option<usize>) -> Result<Self, GreyError> {
        let gm = Gm11::fit_named("window", x0)?;
        let (correction, skipped) = match min_tail {
            None => (None, Some(ResidualSkip::Disabled)),
            Some(t) => match fit_residual(x0, &gm, t) {
                Ok(c) => (Some(c), None),
                Err(s) => (None, Some(s)),
            },
        };
        Ok(Self {
            gm,
            correction,
            skipped,
        })
    }

    /// Corrected x̂(0)(k), 1-based k.
    pub fn value(&self, k: usize) -> f64 {
        self.gm.value(k) + self.correction.as_ref().map_or(0.0, |c| c.correction(k))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lazy_tail_is_the_tail_of_every_residual() {
        // Series whose residual tails are long, short, whole and empty.
        let series: Vec<Vec<f64>> = vec![
            (0..200)
                .map(|k| 3.0 + 0.01 * k as f64 + 0.2 * (k as f64 * 0.7).sin())
                .collect(),
            (0..60).map(|k| 2.0 * (0.02 * k as f64).exp()).collect(),
            (0..40).map(|k| 1.0 + ((k * 7919) % 13) as f64).collect(),
            vec![2.0; 12],
        ];
        for x in &series {
            let gm = Gm11::fit(x).unwrap();
            let q = ago_residuals(x, &gm);
            let expected = &q[same_sign_tail_start(&q)..];
            assert_eq!(same_sign_tail(x, &gm), expected);
        }
    }
}
