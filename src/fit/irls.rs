//! Iteratively reweighted NNLS of the IEEE 952 model on one set of terms
//! (weights from [`super::weighting`]), and the Gamma log-likelihood used to
//! compare fits.

use nalgebra::{DMatrix, DVector};

use super::FitError;
use super::coefficients::Term;
use super::discrepancy::{Residuals, relative_variance};
use super::flicker_shape::FlickerShape;
use super::model;
use super::nnls::nnls;
use super::weighting::{self, Weighting};

/// A measured AVAR curve with everything the weights need.
pub(crate) struct Problem<'a> {
    pub tau: &'a [f64],
    pub avar: &'a [f64],
    pub input_edf: &'a [f64],
    /// Pure-term EDF per point ([`weighting::term_edfs`]).
    pub term_edfs: &'a [[f64; 5]],
    /// Correlation between the terms' estimation errors per point
    /// ([`super::CorrelationBasis::term_correlation`]).
    pub term_correlation: &'a [[[f64; 5]; 5]],
    pub weighting: Weighting,
    pub max_iterations: usize,
    pub tolerance: f64,
    /// Whether a failed goodness-of-fit test adds a model discrepancy to
    /// every point's variance ([`super::discrepancy`]).
    pub discrepancy: bool,
    /// Inflation of independent-point statistics on this grid.
    pub dispersion: f64,
    /// The B basis at small averaging factors and its uncertainty.
    pub flicker: &'a FlickerShape,
    /// A column fitted after the terms' (the Gauss-Markov alternative,
    /// [`super::gauss_markov`]); its share of the model is left out of the
    /// EDF, which stays the terms' mixture.
    pub extra: Option<&'a [f64]>,
    /// Factor on the N column per point: the output filter's shape
    /// ([`super::output_filter`]); `None` for an unfiltered output.
    pub n_shape: Option<&'a [f64]>,
}

/// Converged state of one IRLS fit.
#[derive(Debug, Clone)]
pub(crate) struct IrlsFit {
    /// Squared internal coefficients of all five terms (0 if not fitted).
    pub x: [f64; 5],
    /// Coefficient of the extra column (0 without one).
    pub extra: f64,
    /// Model AVAR per point.
    pub mu: Vec<f64>,
    /// Row scale of the last pass: 1 / sd of the point, 1 / (mu sqrt(v))
    /// with v = 2 / nu + delta^2 its relative variance.
    pub scale: Vec<f64>,
    /// Effective EDF per point of the last pass, 2 / v: the EDF with the
    /// discrepancy folded in.
    pub edf: Vec<f64>,
    /// Squared relative model discrepancy of the last pass (0: none).
    pub delta2: f64,
    pub iterations: usize,
    pub converged: bool,
}

impl<'a> Problem<'a> {
    /// The same problem with `column` fitted after the terms.
    pub fn with_extra<'b>(&self, column: &'b [f64]) -> Problem<'b>
    where
        'a: 'b,
    {
        Problem {
            extra: Some(column),
            ..*self
        }
    }

    /// The same problem with the N column shaped by `shape`.
    pub fn with_n_shape<'b>(&self, shape: &'b [f64]) -> Problem<'b>
    where
        'a: 'b,
    {
        Problem {
            n_shape: Some(shape),
            ..*self
        }
    }

    /// Design matrix columns for `terms`, then the extra column if any.
    pub fn design(&self, terms: &[Term]) -> DMatrix<f64> {
        let extra = self.extra.map_or(0, |_| 1);
        DMatrix::from_fn(self.tau.len(), terms.len() + extra, |i, j| {
            if j == terms.len() {
                return self.extra.map_or(0.0, |c| c[i]);
            }
            let flat = model::basis(terms[j], self.tau[i]);
            match terms[j] {
                Term::B => flat * self.flicker.factor(i),
                Term::N => flat * self.n_shape.map_or(1.0, |s| s[i]),
                _ => flat,
            }
        })
    }

    /// Fits `terms` (the others held at zero).
    pub fn fit(&self, terms: &[Term]) -> Result<IrlsFit, FitError> {
        let design = self.design(terms);
        // First pass: the measurement stands in for the model.
        let (first_scale, first_edf): (Vec<f64>, Vec<f64>) = match self.weighting {
            Weighting::Measured => (
                self.avar.iter().map(|a| 1.0 / a).collect(),
                vec![1.0; self.avar.len()],
            ),
            _ => (
                self.avar
                    .iter()
                    .zip(self.input_edf)
                    .map(|(a, e)| 1.0 / (a * relative_variance(*e, 0.0).sqrt()))
                    .collect(),
                self.input_edf.to_vec(),
            ),
        };
        let mut x = solve_weighted(&design, self.avar, &first_scale, self.max_iterations)?;
        let mut mu = predict(&design, &x);
        let mut scale = first_scale;
        let mut edf = first_edf;
        let mut delta2 = 0.0;
        let mut misfit = false;
        let mut iterations = 1;
        let mut converged = self.weighting == Weighting::Measured;
        while !converged && iterations < self.max_iterations {
            let full = expand(terms, &x);
            let nu = match self.weighting {
                Weighting::ModelEdf => weighting::model_edf(
                    &full,
                    self.tau,
                    self.term_edfs,
                    self.term_correlation,
                    self.input_edf,
                ),
                _ => self.input_edf.to_vec(),
            };
            let nu = self.with_flicker_shape(&nu, &full, &mu);
            // Once the test has failed the discrepancy stays on, so that
            // the weights cannot flip between passes.
            if self.discrepancy {
                let params = terms.len() + usize::from(self.extra.is_some());
                let residuals = Residuals::new(self.avar, &mu, &nu, params);
                misfit = misfit || residuals.misfit(self.dispersion);
                if misfit {
                    delta2 = residuals.delta_squared();
                }
            }
            edf = nu
                .iter()
                .map(|&e| 2.0 / relative_variance(e, delta2))
                .collect();
            scale = mu
                .iter()
                .zip(self.avar)
                .zip(&nu)
                .map(|((&m, &a), &e)| {
                    1.0 / (m.max(a * 1e-12) * relative_variance(e, delta2).sqrt())
                })
                .collect();
            x = solve_weighted(&design, self.avar, &scale, self.max_iterations)?;
            let next = predict(&design, &x);
            let change = next
                .iter()
                .zip(&mu)
                .map(|(n, o)| ((n - o) / o.max(f64::MIN_POSITIVE)).abs())
                .fold(0.0, f64::max);
            mu = next;
            iterations += 1;
            converged = change < self.tolerance;
        }
        Ok(IrlsFit {
            x: expand(terms, &x),
            extra: x.get(terms.len()).copied().unwrap_or(0.0),
            mu,
            scale,
            edf,
            delta2,
            iterations,
            converged,
        })
    }

    /// EDFs with the uncertainty of the B basis at small m folded in: a
    /// relative variance u^2 with u the B share of the model times its
    /// shape uncertainty ([`FlickerShape`]).
    fn with_flicker_shape(&self, nu: &[f64], x: &[f64; 5], mu: &[f64]) -> Vec<f64> {
        let b = x[Term::B.index()] * model::basis(Term::B, 1.0);
        nu.iter()
            .zip(mu)
            .enumerate()
            .map(|(i, (&e, &m))| {
                if b <= 0.0 || m <= 0.0 {
                    return e;
                }
                let u = b * self.flicker.factor(i) / m * self.flicker.uncertainty(i);
                2.0 / (2.0 / e + u * u)
            })
            .collect()
    }
}

/// -2 log-likelihood (up to a constant) of the points under the model `mu`
/// with `edf` degrees of freedom: a ~ mu chi^2_nu / nu, a Gamma law of shape
/// nu/2, gives -2 ln L = sum nu (ln mu + a / mu).
pub(crate) fn neg2_log_likelihood(avar: &[f64], mu: &[f64], edf: &[f64]) -> f64 {
    avar.iter()
        .zip(mu)
        .zip(edf)
        .map(|((a, m), e)| {
            let m = m.max(a * 1e-12);
            e * (m.ln() + a / m)
        })
        .sum()
}

/// NNLS of diag(scale) (A x - a) with columns normalised for conditioning;
/// returns x in the original column units.
fn solve_weighted(
    design: &DMatrix<f64>,
    avar: &[f64],
    scale: &[f64],
    max_iterations: usize,
) -> Result<Vec<f64>, FitError> {
    let mut a = design.clone();
    for (i, s) in scale.iter().enumerate() {
        a.row_mut(i).scale_mut(*s);
    }
    let norms: Vec<f64> = (0..a.ncols()).map(|j| a.column(j).norm()).collect();
    for (j, n) in norms.iter().enumerate() {
        if *n > 0.0 {
            a.column_mut(j).unscale_mut(*n);
        }
    }
    let b = DVector::from_iterator(avar.len(), avar.iter().zip(scale).map(|(a, s)| a * s));
    let sol = nnls(&a, &b, 3 * a.ncols().max(1) + max_iterations)?;
    Ok(sol
        .x
        .iter()
        .zip(&norms)
        .map(|(x, n)| if *n > 0.0 { x / n } else { 0.0 })
        .collect())
}

fn predict(design: &DMatrix<f64>, x: &[f64]) -> Vec<f64> {
    (design * DVector::from_column_slice(x))
        .iter()
        .copied()
        .collect()
}

/// Squared internal coefficients of all five terms from those of `terms`.
fn expand(terms: &[Term], x: &[f64]) -> [f64; 5] {
    let mut full = [0.0; 5];
    for (t, v) in terms.iter().zip(x) {
        full[t.index()] = *v;
    }
    full
}
