//! IEEE Std 952 five-term fit of an Allan variance curve:
//! sigma^2(tau) = 3Q^2/tau^2 + N^2/tau + (2 ln2/pi)B^2 + K^2 tau/3 + R^2 tau^2/2
//! (IEEE Std 952-1997 Annex C), linear in the squared coefficients and solved
//! by non-negative least squares. The default weighting iterates: each pass
//! weights the residual at tau by sqrt(nu) / mu with mu the current model AVAR
//! and nu the Greenhall EDF of the model's noise mixture there
//! (see [`weighting`]); the fixed point solves the Gamma-likelihood score
//! equations subject to non-negativity. A curve that fails the
//! goodness-of-fit test gets a model discrepancy in its weights
//! ([`discrepancy`]) and may have its white-noise term shaped by a
//! first-order output filter ([`output_filter`]); the standard errors hold
//! the cross-tau correlation ([`correlation`]) and the model uncertainty of
//! a Gauss-Markov alternative ([`gauss_markov`]). Also reports the classic
//! slope read-off ([`readoff`]).

pub mod coefficients;
pub mod correlation;
pub mod discrepancy;
pub mod flicker_shape;
pub mod gauss_markov;
mod irls;
pub mod model;
pub mod nnls;
pub mod output_filter;
pub mod readoff;
mod resolution;
mod selection;
pub mod weighting;

use std::collections::BTreeMap;

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

pub use coefficients::{Coefficients, DEFAULT_TERM, Term};
pub use correlation::CorrelationBasis;
pub use gauss_markov::GaussMarkovAlternative;
pub use nnls::{NnlsError, NnlsSolution, nnls};
pub use output_filter::OutputFilter;
pub use readoff::{ReadOff, read_off};
pub use weighting::Weighting;

use irls::{IrlsFit, Problem};

/// A measured overlapping Allan deviation curve.
#[derive(Debug, Clone, Copy)]
pub struct FitInput<'a> {
    /// Averaging times (s), increasing.
    pub tau_s: &'a [f64],
    /// Allan deviation (deg/h).
    pub adev: &'a [f64],
    /// EDF of each point as computed by the caller (used for the first pass
    /// and where the model EDF is undefined).
    pub edf: &'a [f64],
    /// Number of phase points the curve was computed from.
    pub n_phase: usize,
    /// Averaging factor of each point (tau = m tau0).
    pub m: &'a [usize],
}

impl<'a> FitInput<'a> {
    /// The input for a curve computed by [`crate::allan::oadev_curve`].
    pub fn from_curve(curve: &'a crate::allan::AllanCurve) -> Self {
        FitInput {
            tau_s: &curve.tau_s,
            adev: &curve.adev,
            edf: &curve.edf,
            n_phase: curve.n_phase,
            m: &curve.m,
        }
    }
}

/// What the fit needs to know about a tau grid besides the curve: the
/// pure-term EDFs of every point ([`weighting::term_edfs`]), the
/// cross-tau correlation basis ([`correlation`]) and the B basis at small
/// averaging factors ([`flicker_shape`]). All depend only on the
/// averaging factors, the record length and the sample interval, so frames
/// of equal length share one.
#[derive(Debug, Clone)]
pub struct GridModel {
    term_edfs: Vec<[f64; 5]>,
    term_correlation: Vec<[[f64; 5]; 5]>,
    correlation: CorrelationBasis,
    flicker: flicker_shape::FlickerShape,
}

impl GridModel {
    /// The model of averaging factors `m` over `n_phase` phase points
    /// sampled every `tau0` seconds.
    pub fn new(m: &[usize], n_phase: usize, tau0: f64) -> Self {
        let correlation = CorrelationBasis::new(m, n_phase, tau0);
        GridModel {
            term_edfs: m
                .iter()
                .map(|&m| weighting::term_edfs(m, n_phase))
                .collect(),
            term_correlation: correlation.term_correlation(),
            correlation,
            flicker: flicker_shape::FlickerShape::new(m),
        }
    }

    /// Number of points of the grid (every part is built from the same
    /// averaging factors, so all have this length).
    pub fn len(&self) -> usize {
        self.term_edfs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.term_edfs.is_empty()
    }

    /// The model of the grid of `input`.
    pub fn of(input: &FitInput) -> Self {
        let tau0 = input
            .tau_s
            .first()
            .zip(input.m.first())
            .map_or(1.0, |(t, &m)| t / m as f64);
        GridModel::new(input.m, input.n_phase, tau0)
    }
}

/// Fit options.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FitParams {
    pub weighting: Weighting,
    /// Which terms to fit, in model order Q, N, B, K, R (others are held at 0).
    pub terms: [bool; 5],
    /// Maximum reweighting passes.
    pub max_iterations: usize,
    /// Stop when the model AVAR changes by less than this fraction.
    pub tolerance: f64,
    /// Drop terms the curve does not support (the `selection` step); not applied
    /// with [`Weighting::Measured`].
    pub select_terms: bool,
    /// Chi-square(1) critical value a term must beat to stay (3.84: 95 %).
    pub selection_critical: f64,
    /// Add a model discrepancy to every point's variance when the curve
    /// fails the goodness-of-fit test ([`discrepancy`]).
    pub discrepancy: bool,
    /// Add to every coefficient's variance how far it would move under the
    /// Gauss-Markov alternative, weighted by how likely the data make that
    /// alternative ([`gauss_markov`]). The analysis applies it to whole
    /// runs; a frame is too short to tell a hump from the flicker floor.
    pub model_uncertainty: bool,
    /// Try a first-order low-pass filter on the output when the curve fails
    /// the goodness-of-fit test ([`output_filter`]). The analysis applies
    /// it to whole runs.
    pub output_filter: bool,
}

impl Default for FitParams {
    fn default() -> Self {
        Self {
            weighting: Weighting::ModelEdf,
            terms: [true; 5],
            max_iterations: 100,
            tolerance: 1e-9,
            select_terms: true,
            selection_critical: 3.841,
            discrepancy: true,
            model_uncertainty: true,
            output_filter: true,
        }
    }
}

/// Result of [`fit_ieee952`].
#[derive(Debug, Clone, Serialize)]
pub struct FitReport {
    /// Fitted coefficients, practical units; NaN (JSON null) for a term
    /// the data do not resolve (see `unresolved`).
    pub coefficients: Coefficients,
    /// One-sigma standard errors, practical units: the sandwich covariance
    /// of the weighted fit with the points' cross-tau correlation
    /// ([`correlation`]) and the model discrepancy in every point's
    /// variance; NaN (JSON null) for unresolved terms; `None` for
    /// [`Weighting::Measured`].
    pub std_error: Option<Coefficients>,
    /// 68.3 % intervals of the resolved terms, practical units: the
    /// one-sigma interval of the squared coefficient, mapped through the
    /// square root (so never below zero).
    pub interval_68: BTreeMap<Term, [f64; 2]>,
    /// Why each requested term that is not in `coefficients` was not
    /// resolved.
    pub unresolved: BTreeMap<Term, String>,
    /// Terms kept by the fit (selection may drop unsupported ones); a kept
    /// term may still be unresolved.
    pub selected_terms: Vec<Term>,
    /// Inflation of independent-point statistics on this grid (1 + points
    /// per octave), used by term selection and the goodness-of-fit test.
    pub dispersion: f64,
    /// Relative model discrepancy delta (0 when the curve passes the
    /// goodness-of-fit test): the relative misfit, beyond the estimates'
    /// scatter, that the weights and standard errors account for.
    pub discrepancy: f64,
    /// The Gauss-Markov alternative behind the model uncertainty in
    /// `std_error` ([`gauss_markov`]); `None` when not tried or when no
    /// correlation time gives it a positive amplitude.
    pub gauss_markov: Option<GaussMarkovAlternative>,
    /// The output low-pass filter the fit found and shaped N with
    /// ([`output_filter`]); `None` when not tried or not supported.
    pub output_filter: Option<OutputFilter>,
    pub readoff: ReadOff,
    /// Reweighting passes made (1 for [`Weighting::Measured`]).
    pub iterations: usize,
    pub converged: bool,
    pub weighting: Weighting,
    /// Model Allan deviation (deg/h) at each input tau, all kept terms.
    pub fitted_adev: Vec<f64>,
    /// RMS of (measured / model AVAR - 1) over the points.
    pub relative_residual_rms: f64,
    /// Squared internal coefficients of the fitted model, every kept term
    /// (resolved or not): the model behind `fitted_adev`, for callers that
    /// evaluate it at other taus.
    #[serde(skip)]
    pub model_x: [f64; 5],
}

/// Why a fit could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    #[error("fit input: {name} has {got} entries, tau_s has {expected}")]
    LengthMismatch {
        name: &'static str,
        got: usize,
        expected: usize,
    },
    #[error("fit input: {name}[{index}] = {value} is not finite and positive")]
    InvalidValue {
        name: &'static str,
        index: usize,
        value: f64,
    },
    #[error("fit input: tau_s must be strictly increasing (index {0})")]
    TauNotIncreasing(usize),
    #[error("fit input: {points} points cannot determine {terms} terms")]
    TooFewPoints { points: usize, terms: usize },
    #[error("fit params: {0}")]
    InvalidParams(&'static str),
    #[error(transparent)]
    Nnls(#[from] NnlsError),
}

/// Fits the IEEE Std 952 model to a measured Allan deviation curve.
pub fn fit_ieee952(input: &FitInput, params: &FitParams) -> Result<FitReport, FitError> {
    validate(input, params)?;
    fit_ieee952_on_grid(input, params, &GridModel::of(input))
}

/// [`fit_ieee952`] with the grid's model given ([`GridModel`]), so that
/// frames of equal length share it.
pub fn fit_ieee952_on_grid(
    input: &FitInput,
    params: &FitParams,
    grid: &GridModel,
) -> Result<FitReport, FitError> {
    validate(input, params)?;
    if grid.len() != input.tau_s.len() {
        return Err(FitError::LengthMismatch {
            name: "grid model",
            got: grid.len(),
            expected: input.tau_s.len(),
        });
    }
    let avar: Vec<f64> = input.adev.iter().map(|s| s * s).collect();
    let problem = Problem {
        tau: input.tau_s,
        avar: &avar,
        input_edf: input.edf,
        term_edfs: &grid.term_edfs,
        term_correlation: &grid.term_correlation,
        weighting: params.weighting,
        max_iterations: params.max_iterations,
        tolerance: params.tolerance,
        discrepancy: params.discrepancy && params.weighting != Weighting::Measured,
        dispersion: selection::dispersion(input.tau_s),
        flicker: &grid.flicker,
        extra: None,
        n_shape: None,
    };
    let requested: Vec<Term> = Term::ALL
        .into_iter()
        .filter(|t| params.terms[t.index()])
        .collect();
    let select = |problem: &Problem| -> Result<(Vec<Term>, IrlsFit), FitError> {
        if params.select_terms && params.weighting != Weighting::Measured {
            selection::select_terms(problem, &requested, params.selection_critical)
        } else {
            let fit = problem.fit(&requested)?;
            let kept = requested
                .iter()
                .copied()
                .filter(|t| fit.x[t.index()] > 0.0)
                .collect();
            Ok((kept, fit))
        }
    };
    let (mut selected_terms, mut fit) = select(&problem)?;
    let measured = params.weighting == Weighting::Measured;
    let tau0 = input.tau_s[0] / input.m[0] as f64;
    let filter = if params.output_filter && !measured {
        output_filter::choose(&problem, &selected_terms, &fit, input.m, tau0)?
    } else {
        None
    };
    let (output_filter, n_shape) = filter.unzip();
    let filtered;
    let problem = match &n_shape {
        Some(shape) => {
            filtered = problem.with_n_shape(shape);
            (selected_terms, fit) = select(&filtered)?;
            &filtered
        }
        None => &problem,
    };
    let dispersion = problem.dispersion;
    let span_s = input.n_phase.saturating_sub(1) as f64 * tau0;
    let mut rho = grid.correlation.correlation(&fit.x);
    let sd_stat = if measured {
        [f64::NAN; 5]
    } else {
        let mut sd = squared_standard_errors(problem, &fit, &rho);
        // Terms whose bases are nearly collinear over the fitted taus (Q
        // and N at the short taus of a short frame of white noise) can each
        // fall inside their inflated errors while together they are plainly
        // needed, and the resolution test would leave nothing resolved.
        // Then, backward elimination by that same test: drop the least
        // significant kept term and refit, until a term passes or one is
        // left. A fit with any significant term is left as it is.
        while let Some(weakest) = weakest_when_none_significant(&selected_terms, &fit.x, &sd) {
            selected_terms.retain(|&t| t != weakest);
            fit = problem.fit(&selected_terms)?;
            rho = grid.correlation.correlation(&fit.x);
            sd = squared_standard_errors(problem, &fit, &rho);
        }
        sd
    };
    let model_uncertainty = if params.model_uncertainty && !measured {
        gauss_markov::model_uncertainty(problem, &selected_terms, &fit, &sd_stat, &rho, span_s)?
    } else {
        None
    };
    // Whether a term is resolved is a question of the five-term fit's
    // statistics (does the curve need it at all); the model uncertainty
    // only widens the value's interval.
    let mut sd_x = sd_stat;
    if let Some(u) = &model_uncertainty {
        for (sd, extra) in sd_x.iter_mut().zip(u.extra_variance) {
            *sd = (*sd * *sd + extra).sqrt();
        }
    }
    let unresolved = if measured {
        BTreeMap::new()
    } else {
        resolution::Resolved {
            tau: input.tau_s,
            x: &fit.x,
            sd_x: &sd_stat,
            requested: &requested,
            span_s,
        }
        .unresolved()
    };
    let mut coefficients = model::from_squared_internal(&fit.x);
    let mut std_error = Coefficients::from_array([f64::NAN; 5]);
    let mut interval_68 = BTreeMap::new();
    for t in Term::ALL {
        let (x, sd) = (fit.x[t.index()], sd_x[t.index()]);
        if unresolved.contains_key(&t) || (!measured && x <= 0.0) {
            coefficients.set(t, f64::NAN);
            continue;
        }
        if measured || !sd.is_finite() {
            continue;
        }
        let f = model::to_internal_factor(t);
        // Delta method: d sqrt(x) = dx / (2 sqrt x).
        std_error.set(t, sd / (2.0 * x.sqrt()) / f);
        interval_68.insert(t, [(x - sd).max(0.0).sqrt() / f, (x + sd).sqrt() / f]);
    }
    let relative_residual_rms = (problem
        .avar
        .iter()
        .zip(&fit.mu)
        .map(|(a, m)| (a / m - 1.0).powi(2))
        .sum::<f64>()
        / problem.avar.len() as f64)
        .sqrt();
    Ok(FitReport {
        coefficients,
        std_error: (!measured).then_some(std_error),
        interval_68,
        unresolved,
        selected_terms,
        dispersion,
        discrepancy: fit.delta2.sqrt(),
        gauss_markov: model_uncertainty.map(|u| u.alternative),
        output_filter,
        readoff: read_off(input.tau_s, input.adev),
        iterations: fit.iterations,
        converged: fit.converged,
        weighting: params.weighting,
        fitted_adev: fit.mu.iter().map(|m| m.max(0.0).sqrt()).collect(),
        relative_residual_rms,
        model_x: fit.x,
    })
}

fn validate(input: &FitInput, params: &FitParams) -> Result<(), FitError> {
    let expected = input.tau_s.len();
    for (name, got) in [
        ("adev", input.adev.len()),
        ("edf", input.edf.len()),
        ("m", input.m.len()),
    ] {
        if got != expected {
            return Err(FitError::LengthMismatch {
                name,
                got,
                expected,
            });
        }
    }
    for (name, values) in [
        ("tau_s", input.tau_s),
        ("adev", input.adev),
        ("edf", input.edf),
    ] {
        if let Some((index, &value)) = values
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && **v > 0.0))
        {
            return Err(FitError::InvalidValue { name, index, value });
        }
    }
    if let Some(index) = input.m.iter().position(|&m| m == 0) {
        return Err(FitError::InvalidValue {
            name: "m",
            index,
            value: 0.0,
        });
    }
    if let Some(i) = input.tau_s.windows(2).position(|w| w[1] <= w[0]) {
        return Err(FitError::TauNotIncreasing(i + 1));
    }
    let terms = params.terms.iter().filter(|&&t| t).count();
    if terms == 0 {
        return Err(FitError::InvalidParams("no term selected"));
    }
    if params.max_iterations == 0 {
        return Err(FitError::InvalidParams("max_iterations must be >= 1"));
    }
    if !(params.tolerance.is_finite() && params.tolerance > 0.0) {
        return Err(FitError::InvalidParams("tolerance must be finite and > 0"));
    }
    if expected < terms {
        return Err(FitError::TooFewPoints {
            points: expected,
            terms,
        });
    }
    Ok(())
}

/// Standard errors of the squared internal coefficients of the positive
/// terms (NaN for the others). The weighted fit solves A' W (a - A x) = 0
/// with W = diag(scale^2), scale = 1 / sd of each point (its relative
/// variance 2 / nu + delta^2 times mu^2). With the points' covariance
/// Sigma = D rho D, D = diag(1 / scale), its sandwich covariance is
/// (A'WA)^-1 A'W Sigma W A (A'WA)^-1 = B^-1 (S' rho S) B^-1 with S = scaled A
/// and B = S'S (White, Econometrica 48, 1980; the GMWM of Guerrier et al.,
/// JASA 108, 2013, uses the same form for wavelet variances).
/// Of two or more kept terms none of which is significant (the threshold
/// of [`resolution`]), the one whose squared value is the fewest standard
/// errors from zero; `None` when a kept term passes, or one is left.
fn weakest_when_none_significant(kept: &[Term], x: &[f64; 5], sd: &[f64; 5]) -> Option<Term> {
    if kept.len() < 2 {
        return None;
    }
    let z = |t: &Term| x[t.index()] / sd[t.index()];
    if kept
        .iter()
        .any(|t| !sd[t.index()].is_finite() || z(t) > resolution::SIGNIFICANCE)
    {
        return None;
    }
    kept.iter().copied().min_by(|a, b| z(a).total_cmp(&z(b)))
}

fn squared_standard_errors(problem: &Problem, fit: &IrlsFit, rho: &DMatrix<f64>) -> [f64; 5] {
    let mut out = [f64::NAN; 5];
    let positive: Vec<Term> = Term::ALL
        .into_iter()
        .filter(|t| fit.x[t.index()] > 0.0)
        .collect();
    let mut a = problem.design(&positive);
    for (i, s) in fit.scale.iter().enumerate() {
        a.row_mut(i).scale_mut(*s);
    }
    // Normalise columns so the inverse is well conditioned.
    let norms: Vec<f64> = (0..a.ncols()).map(|j| a.column(j).norm()).collect();
    for (j, n) in norms.iter().enumerate() {
        a.column_mut(j).unscale_mut(*n);
    }
    let Some(bread) = (a.transpose() * &a).try_inverse() else {
        return out;
    };
    let meat = a.transpose() * rho * &a;
    let cov = &bread * meat * &bread;
    for (k, &t) in positive.iter().enumerate() {
        let var_x = cov[(k, k)] / (norms[k] * norms[k]);
        out[t.index()] = var_x.max(0.0).sqrt();
    }
    out
}
