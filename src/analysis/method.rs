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
pub const METHOD_VERSION: u32 = 2;

/// The method as an analysis report names it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Method {
    pub version: u32,
    pub name: &'static str,
}

/// This build's method.
pub const CURRENT: Method = Method {
    version: METHOD_VERSION,
    name: "tfdav-ieee952-discrepancy-weighted",
};

/// The version a stored analysis without a `method` field was made by:
/// those predate versioning.
pub const UNVERSIONED: u32 = 1;

/// Whether a result of `version` is older than this build's method.
pub fn is_outdated(version: u32) -> bool {
    version < METHOD_VERSION
}
