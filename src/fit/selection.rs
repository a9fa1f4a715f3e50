//! Which terms the curve supports: backward elimination by a likelihood-ratio
//! test corrected for the correlation of overlapping Allan estimates.
//!
//! A term the data do not need still soaks up noise: at the long-tau end,
//! where the EDF is a handful, an upward fluctuation passes for a rate ramp
//! and pulls K down. Each fitted edge term (Q, R) is dropped in turn; the least
//! significant goes while its likelihood-ratio statistic, divided by the
//! dispersion `phi`, is below the chi-square(1) critical value. Overlapping
//! estimates at tau and 2 tau share half their data, so points closer than
//! an octave are far from independent; `phi = 1 + points per octave` is the
//! inflation the independent-points statistic suffers (checked by
//! simulation: scripts/reference/fit_eval.py prints the RMS z-score of the
//! resulting standard errors).

use super::FitError;
use super::coefficients::Term;
use super::irls::{IrlsFit, Problem, neg2_log_likelihood};

/// Terms that may be dropped: the two edge terms, each confounded with its
/// neighbour (Q with N over the first few taus, R with K over the last,
/// low-EDF ones). N, B and K are never dropped for an edge term.
const OPTIONAL: [Term; 2] = [Term::Q, Term::R];

/// Dispersion of independent-point statistics on the grid `tau`.
pub(crate) fn dispersion(tau: &[f64]) -> f64 {
    let (Some(first), Some(last)) = (tau.first(), tau.last()) else {
        return 1.0;
    };
    let octaves = (last / first).log2();
    if octaves > 0.0 {
        1.0 + (tau.len() as f64 - 1.0) / octaves
    } else {
        1.0
    }
}

/// Backward elimination from the fit of `terms`; returns the retained terms
/// and their fit. `critical` is the chi-square(1) value a term must beat.
pub(crate) fn select_terms(
    problem: &Problem,
    terms: &[Term],
    critical: f64,
) -> Result<(Vec<Term>, IrlsFit), FitError> {
    let phi = dispersion(problem.tau);
    let mut kept: Vec<Term> = terms.to_vec();
    let mut fit = problem.fit(&kept)?;
    loop {
        kept.retain(|t| fit.x[t.index()] > 0.0);
        if kept.len() <= 1 {
            return Ok((kept, fit));
        }
        // Both fits are scored with the EDF of the larger model.
        let base = neg2_log_likelihood(problem.avar, &fit.mu, &fit.edf);
        let mut weakest: Option<(f64, Term, IrlsFit)> = None;
        for &t in kept.iter().filter(|t| OPTIONAL.contains(t)) {
            let reduced: Vec<Term> = kept.iter().copied().filter(|&u| u != t).collect();
            let candidate = problem.fit(&reduced)?;
            let stat = (neg2_log_likelihood(problem.avar, &candidate.mu, &fit.edf) - base) / phi;
            if weakest.as_ref().is_none_or(|(s, _, _)| stat < *s) {
                weakest = Some((stat, t, candidate));
            }
        }
        match weakest {
            Some((stat, t, candidate)) if stat < critical => {
                kept.retain(|&u| u != t);
                fit = candidate;
            }
            _ => return Ok((kept, fit)),
        }
    }
}
