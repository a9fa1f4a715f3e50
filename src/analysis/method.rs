//! Which analysis method produced a stored result. Every run and every
//! frame row carries the version of the method that analysed it, so that a
//! coefficient history never mixes methods silently: runs analysed by an
//! older version are reported as outdated and can be analysed again in one
//! call (`POST /v1/reanalyze-outdated`).

use serde::Serialize;

/// The version of the analysis method in this build. Bump it whenever a
/// change alters any stored number (coefficients, which terms are
/// resolved, uncertainties).
///
/// - 1: Gamma-likelihood IRLS fit with model-EDF weights; a term the fit
///   dropped was stored as 0.
/// - 2: the same fit with a model-discrepancy term in every tau's variance
///   (so that no tau region dominates when the five-term model does not
///   fit), standard errors that grow with the misfit, and terms the data
///   cannot resolve stored as null with the reason.
/// - 3: standard errors from the sandwich covariance with the cross-tau
///   correlation of the Allan estimates (`fit::correlation`); a term
///   resolved only when its squared value exceeds twice its standard error;
///   the B basis at averaging factors 1-10 midway between averaged and
///   discrete-time flicker, with that ambiguity in the weights
///   (`fit::flicker_shape`).
/// - 4: the EDF of a point where several terms mix combines their spreads
///   with the spectral correlation between them (`fit::weighting::
///   mixture_edf`) instead of adding them linearly, which overstated the
///   variance where terms cross (N in laser gyros); the cross-tau
///   correlation with the finite record's exact factor for white noise
///   (`fit::correlation`), which the large-sample formula undercounted by
///   up to 0.1 at long taus.
/// - 5: whole-run standard errors and intervals also hold the model
///   uncertainty of a Gauss-Markov (exponentially correlated) alternative,
///   weighted by its Akaike weight (`fit::gauss_markov`); the alternative
///   is reported in `fit.gauss_markov`; a whole-run curve that fails the
///   goodness-of-fit test may be fitted with a first-order low-pass output
///   filter on the white-noise term (`fit::output_filter`), reported in
///   `fit.output_filter`.
/// - 6: the whole-run curve's 68.3 % bands: where fewer than 30 averages
///   named a noise type that the fitted model gives no real share of the
///   AVAR, frequency-noise types too (white FM named where rate random walk
///   dominates), the model's dominant term sets the type and the EDF
///   (`analysis::bands`); coefficients are as in 5.
/// - 7: a fit whose kept terms are all insignificant (each within two
///   standard errors, as collinear Q and N can be in a short frame) drops
///   the least significant and refits until one passes or one is left,
///   instead of leaving nothing resolved; every other fit is as in 6.
pub const METHOD_VERSION: u32 = 7;

/// The method as an analysis report names it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Method {
    pub version: u32,
    pub name: &'static str,
}

/// This build's method.
pub const CURRENT: Method = Method {
    version: METHOD_VERSION,
    name: "tfdav-ieee952-discrepancy-weighted-correlated-errors",
};

/// The version a stored analysis without a `method` field was made by:
/// those predate versioning.
pub const UNVERSIONED: u32 = 1;

/// Whether a result of `version` is older than this build's method.
pub fn is_outdated(version: u32) -> bool {
    version < METHOD_VERSION
}
