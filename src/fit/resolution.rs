//! Which fitted terms the data resolve, and why not the others.
//!
//! A coefficient is worth reporting only when the curve determines it. A
//! term is resolved when all of these hold:
//! - the fit kept it (NNLS and the likelihood-ratio selection left it
//!   above zero);
//! - it is significant: the squared coefficient exceeds twice its standard
//!   error (the sandwich standard error, which allows for the correlation
//!   between taus). A looser test, such as one standard error or "it
//!   dominates the curve somewhere", resolves B or K in about a tenth of
//!   20 s frames whose true B or K no frame could show; those estimates sit
//!   several times their truth.
//!
//! B needs a flat region: in 20 s frames of a laser gyro, N and K cover
//! every tau and B is not resolved. The reason then says how long a
//! recording the fitted N and K would need for B to dominate somewhere.

use std::collections::BTreeMap;

use super::coefficients::Term;
use super::model;

/// Standard errors a squared coefficient must exceed to be resolved.
pub(crate) const SIGNIFICANCE: f64 = 2.0;

/// What the resolution test needs of a fit.
pub(crate) struct Resolved<'a> {
    /// Fitted taus, s.
    pub tau: &'a [f64],
    /// Squared internal coefficients (0: not fitted or dropped).
    pub x: &'a [f64; 5],
    /// Standard error of each squared internal coefficient (NaN: none).
    pub sd_x: &'a [f64; 5],
    /// Terms the caller asked for.
    pub requested: &'a [Term],
    /// Length of the recording (or frame), s.
    pub span_s: f64,
}

impl Resolved<'_> {
    /// The unresolved requested terms, each with its reason.
    pub fn unresolved(&self) -> BTreeMap<Term, String> {
        let mut out = BTreeMap::new();
        let (lo, hi) = match (self.tau.first(), self.tau.last()) {
            (Some(lo), Some(hi)) => (*lo, *hi),
            _ => return out,
        };
        let range = format!("{} to {} s", short(lo), short(hi));
        for &t in self.requested {
            let i = t.index();
            let (x, sd) = (self.x[i], self.sd_x[i]);
            let reason = if x <= 0.0 {
                Some(format!(
                    "the curve over {range} does not need it (the fit sets it to zero or the likelihood-ratio test drops it)"
                ))
            } else if !sd.is_finite() {
                Some("its standard error cannot be computed".to_string())
            } else if x <= SIGNIFICANCE * sd {
                Some(format!(
                    "it is not significant over {range} (its squared value is within two standard errors of zero)"
                ))
            } else {
                None
            };
            if let Some(reason) = reason {
                let hint = if t == Term::B {
                    self.flat_hint()
                } else {
                    String::new()
                };
                out.insert(t, format!("{} not resolved: {reason}{hint}", t.name()));
            }
        }
        out
    }

    /// How long a recording B needs: B dominates where its flat level
    /// exceeds both the N and the K part, from tau = N-part / B-part on; the
    /// fit reaches taus up to `tau.last()` in a span of `span_s`.
    fn flat_hint(&self) -> String {
        let (Some(&hi), true) = (self.tau.last(), self.span_s > 0.0) else {
            return String::new();
        };
        let b = self.x[Term::B.index()] * model::basis(Term::B, 1.0);
        let n = self.x[Term::N.index()] * model::basis(Term::N, 1.0);
        if b <= 0.0 || n <= 0.0 {
            return format!(
                "; a flat region needs a recording longer than this {} s",
                short(self.span_s)
            );
        }
        // N part n / tau falls to the B part b at tau = n / b.
        let tau_flat = n / b;
        if tau_flat <= hi {
            return String::new();
        }
        format!(
            "; a flat region needs averaging times of {} s or more, a recording of at least {} s",
            short(tau_flat),
            short(tau_flat * self.span_s / hi)
        )
    }
}

/// A number with three significant digits, for messages.
fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return v.to_string();
    }
    let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    format!("{v:.digits$}")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn x_of(c: [f64; 5]) -> [f64; 5] {
        let mut x = [0.0; 5];
        for t in Term::ALL {
            x[t.index()] = (c[t.index()] * model::to_internal_factor(t)).powi(2);
        }
        x
    }

    #[test]
    fn b_without_a_flat_region_is_unresolved_with_the_recording_it_needs() {
        // Laser-like: N 0.005 deg/sqrt(h), B 0.003 deg/h, over 0.002-10 s
        // of a 20 s frame. N^2/tau meets the B level at tau of hours.
        let tau: Vec<f64> = (0..40).map(|i| 0.002 * 1.17f64.powi(i)).collect();
        let x = x_of([0.5, 0.005, 0.003, 0.0, 0.0]);
        let mut sd = x.map(|v| v * 0.1);
        // B inside two standard errors.
        sd[Term::B.index()] = 0.6 * x[Term::B.index()];
        let r = Resolved {
            tau: &tau,
            x: &x,
            sd_x: &sd,
            requested: &Term::ALL[..4],
            span_s: 20.0,
        };
        let u = r.unresolved();
        let b = &u[&Term::B];
        assert!(
            b.starts_with("B not resolved: it is not significant"),
            "{b}"
        );
        assert!(b.contains("a recording of at least"), "{b}");
        // K was not fitted: set to zero.
        assert!(u[&Term::K].contains("does not need it"), "{u:?}");
        // Q and N are significant.
        assert!(
            !u.contains_key(&Term::Q) && !u.contains_key(&Term::N),
            "{u:?}"
        );
    }

    #[test]
    fn a_term_inside_its_error_is_unresolved() {
        let tau: Vec<f64> = (0..30).map(|i| 0.1 * 1.3f64.powi(i)).collect();
        let x = x_of([0.0, 0.1, 1.0, 0.5, 0.0]);
        let mut sd = x.map(|v| v * 0.1);
        sd[Term::K.index()] = 0.55 * x[Term::K.index()];
        let r = Resolved {
            tau: &tau,
            x: &x,
            sd_x: &sd,
            requested: &[Term::N, Term::B, Term::K],
            span_s: 3600.0,
        };
        let u = r.unresolved();
        assert_eq!(u.keys().copied().collect::<Vec<_>>(), [Term::K]);
        assert!(u[&Term::K].contains("within two standard errors"), "{u:?}");
    }
}
