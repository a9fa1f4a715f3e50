//! The exponentially correlated alternative: how much the five-term
//! coefficients would move if the gyro also had first-order Gauss-Markov
//! (exponentially correlated) rate noise, and how likely the data say that
//! is. The fit keeps its five-term estimates and adds that model
//! uncertainty to their variances ([`ModelUncertainty`]).
//!
//! Real MEMS gyros often carry a correlated-noise hump (thermal or
//! electronic) between the white and flicker regions. Five terms absorb a
//! modest hump into B and K: on simulated MEMS gyros with a hump at 0.3-0.6
//! of the flicker floor, B came out 1-9 % high with standard errors of 1-2
//! %, and the 68.3 % intervals covered the truth in about a quarter of the
//! runs. The hump is often too weak to be told from the flicker floor (the
//! likelihood gain of the extra term overlaps that of gyros without one),
//! so selecting the term would be a coin toss; averaging over both models
//! is the honest answer (Buckland, Burnham & Augustin, *Biometrics* 53,
//! 1997; Burnham & Anderson, *Model Selection and Multimodel Inference*,
//! 2002, §4.3).
//!
//! The alternative adds to the fitted terms one column, the Allan variance
//! of a Gauss-Markov process of unit variance and correlation time Tc
//! (IEEE Std 952-1997 Annex C):
//!
//!   AVAR(tau) = (2 Tc / tau) [1 - Tc / (2 tau) (3 - 4 e^(-tau/Tc) + e^(-2 tau/Tc))],
//!
//! linear in sigma^2, with Tc chosen by profile likelihood on a log grid.
//! Tc is kept above ten times the shortest tau and below a twentieth of
//! the record, so that the hump is neither a filter on the white noise nor
//! a stand-in for rate random walk (at two taus the alternative took the
//! real ADIS16405's output filter for a hump and quadrupled N's standard
//! error). An alternative that drops a five-term term, or more than
//! doubles a standard error, is one the data cannot tell from the five
//! terms, and is skipped ([`identifiable`]).
//!
//! The alternative's Akaike weight w = 1 / (1 + exp(dAIC / 2)) comes from
//! its likelihood gain over the five-term fit, with the Gamma
//! log-likelihood divided by the grid's dispersion (correlated points
//! count less) and two extra parameters (sigma and Tc). The variance of
//! each squared coefficient then grows by w (dx^2 - (V_alt - V_five)):
//! the expected squared shift dx to the alternative, as in Buckland et
//! al.'s unconditional variance with the five-term estimate kept as the
//! centre, less the part of the shift that is noise under the five-term
//! model (Hausman, *Econometrica* 46, 1978), which the five-term standard
//! error already holds. V_alt uses the five-term fit's cross-tau
//! correlation and EDFs (the hump's own spectrum is left out of both), an
//! approximation that only sizes that noise part.
//!
//! The five-term estimate stays the centre because it is the more
//! repeatable one: centring on the averaged model halved the hump's bias
//! in simulation, but made B noisier on gyros without a hump and moved the
//! real ADIS16405's mean B by 3-9 %.

use nalgebra::DMatrix;
use serde::Serialize;

use super::coefficients::Term;
use super::irls::{IrlsFit, Problem, neg2_log_likelihood};
use super::{FitError, squared_standard_errors};

/// Correlation times tried on the profile.
const GRID_POINTS: usize = 20;
/// The shortest correlation time, in units of the shortest tau.
const MIN_TC_TAUS: f64 = 10.0;
/// The longest correlation time, as a fraction of the record.
const MAX_TC_RECORD: f64 = 1.0 / 20.0;
/// How many times a term's standard error may grow under an alternative
/// that still counts as identifiable ([`identifiable`]).
const MAX_SD_GROWTH: f64 = 2.0;
/// Parameters the alternative adds: sigma and Tc.
const EXTRA_PARAMETERS: f64 = 2.0;

/// One correlation time's fit and the standard errors of its squared
/// coefficients.
struct Candidate {
    tc: f64,
    sd: [f64; 5],
    fit: IrlsFit,
}

/// Whether an alternative adds to the five terms rather than stands in for
/// them: it keeps every term of the five-term fit, and none of their
/// standard errors grows past [`MAX_SD_GROWTH`] times. A Gauss-Markov term
/// nearly collinear with a power-law term (Tc near the shortest tau is
/// white noise, near the record rate random walk) is one the data cannot
/// tell apart, and its shifts are noise.
fn identifiable(
    terms: &[Term],
    base: &IrlsFit,
    base_sd: &[f64; 5],
    alternative: &IrlsFit,
    sd: &[f64; 5],
) -> bool {
    terms.iter().all(|t| {
        let i = t.index();
        base.x[i] <= 0.0
            || (alternative.x[i] > 0.0 && sd[i].is_finite() && sd[i] <= MAX_SD_GROWTH * base_sd[i])
    })
}

/// The Allan variance (units of sigma^2) of Gauss-Markov noise of unit
/// variance and correlation time `tc_s` at averaging time `tau_s` (module
/// docs).
pub fn unit_avar(tc_s: f64, tau_s: f64) -> f64 {
    let x = tau_s / tc_s;
    let bracket = if x < 1e-3 {
        // The closed form cancels badly for tau << Tc: its series.
        x * x / 3.0 - x * x * x / 12.0
    } else {
        1.0 - (3.0 - 4.0 * (-x).exp() + (-2.0 * x).exp()) / (2.0 * x)
    };
    2.0 * tc_s / tau_s * bracket
}

/// The Gauss-Markov alternative the data favour most, as the report shows
/// it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GaussMarkovAlternative {
    /// Standard deviation of the process, deg/h.
    pub sigma: f64,
    /// Correlation time, s.
    pub correlation_time_s: f64,
    /// Akaike weight of the alternative against the five-term fit (0-1):
    /// the share of the squared shift added to each coefficient's variance.
    pub akaike_weight: f64,
}

/// What the alternative adds to the five-term fit's uncertainty.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ModelUncertainty {
    pub alternative: GaussMarkovAlternative,
    /// Variance to add to each squared internal coefficient (Q, N, B, K, R).
    pub extra_variance: [f64; 5],
}

/// The alternative to `base`, the five-term fit of `terms` on `problem`
/// over a record of `span_s` seconds, whose squared coefficients have
/// standard errors `base_sd` under the points' correlation `rho`. `None` when no correlation time fits
/// the grid or the Gauss-Markov term vanishes at every one.
pub(crate) fn model_uncertainty(
    problem: &Problem,
    terms: &[Term],
    base: &IrlsFit,
    base_sd: &[f64; 5],
    rho: &DMatrix<f64>,
    span_s: f64,
) -> Result<Option<ModelUncertainty>, FitError> {
    let (Some(&tau_min), true) = (problem.tau.first(), span_s > 0.0) else {
        return Ok(None);
    };
    let (lo, hi) = (MIN_TC_TAUS * tau_min, MAX_TC_RECORD * span_s);
    if hi <= lo {
        return Ok(None);
    }
    // Both models are scored with the five-term fit's EDFs, so that the
    // comparison is of the models and not of their weights.
    let base_score = neg2_log_likelihood(problem.avar, &base.mu, &base.edf);
    let mut best: Option<(f64, Candidate)> = None;
    for k in 0..GRID_POINTS {
        let tc = lo * (hi / lo).powf(k as f64 / (GRID_POINTS - 1) as f64);
        let column: Vec<f64> = problem.tau.iter().map(|&t| unit_avar(tc, t)).collect();
        let alternative = problem.with_extra(&column);
        let fit = alternative.fit(terms)?;
        if fit.extra <= 0.0 {
            continue;
        }
        let sd = squared_standard_errors(&alternative, &fit, rho);
        if !identifiable(terms, base, base_sd, &fit, &sd) {
            continue;
        }
        let gain = base_score - neg2_log_likelihood(problem.avar, &fit.mu, &base.edf);
        if best.as_ref().is_none_or(|(g, _)| gain > *g) {
            best = Some((gain, Candidate { tc, sd, fit }));
        }
    }
    let Some((gain, alternative)) = best else {
        return Ok(None);
    };
    let delta_aic = 2.0 * EXTRA_PARAMETERS - gain / problem.dispersion.max(1.0);
    let weight = 1.0 / (1.0 + (0.5 * delta_aic).min(700.0).exp());
    // Under the five-term model the shift is noise, with variance
    // V_alt - V_five (Hausman, Econometrica 46, 1978: the five-term
    // estimate is the efficient one there); that part is already in the
    // five-term standard error, so only the excess counts.
    let mut extra_variance = [0.0; 5];
    for t in terms {
        let i = t.index();
        if base.x[i] <= 0.0 {
            continue;
        }
        let noise = (alternative.sd[i].powi(2) - base_sd[i].powi(2)).max(0.0);
        let shift = alternative.fit.x[i] - base.x[i];
        extra_variance[i] = weight * (shift * shift - noise).max(0.0);
    }
    Ok(Some(ModelUncertainty {
        alternative: GaussMarkovAlternative {
            sigma: alternative.fit.extra.sqrt(),
            correlation_time_s: alternative.tc,
            akaike_weight: weight,
        },
        extra_variance,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_unit_avar_has_both_limits_and_its_peak_where_annex_c_puts_it() {
        let tc = 10.0;
        // tau << Tc: 2 tau / (3 Tc); tau >> Tc: 2 Tc / tau.
        let short = unit_avar(tc, 0.001);
        assert!(
            (short / (2.0 * 0.001 / (3.0 * tc)) - 1.0).abs() < 1e-3,
            "{short}"
        );
        let long = unit_avar(tc, 1e5);
        assert!((long / (2.0 * tc / 1e5) - 1.0).abs() < 1e-3, "{long}");
        // The series and the closed form meet at x = 1e-3.
        let (a, b) = (unit_avar(tc, 0.00999), unit_avar(tc, 0.01001));
        assert!((b / a - 1.0).abs() < 0.01, "{a} {b}");
        // The ADEV peaks at about 1.89 Tc with about 0.618 sigma.
        let (tau, peak) = (1..4000)
            .map(|i| {
                let tau = tc * i as f64 / 1000.0;
                (tau, unit_avar(tc, tau).sqrt())
            })
            .fold((0.0, 0.0), |b, p| if p.1 > b.1 { p } else { b });
        assert!((tau / tc - 1.89).abs() < 0.02, "{tau}");
        assert!((peak - 0.618).abs() < 0.002, "{peak}");
    }
}
