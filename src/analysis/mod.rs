//! The paper's time-frame dynamic Allan analysis (§2.1) of a whole
//! recording: for every axis, an overlapping Allan deviation curve with
//! 68.3 % bounds and an IEEE Std 952 fit for the whole run, and the same fit
//! for every rectangular frame. Axes and frames run in parallel on rayon.
//!
//! Pure: a [`Recording`] goes in, an [`AnalysisReport`] comes out.

mod bands;
mod frames;
pub mod method;
mod report;
mod time_like;

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use thiserror::Error;

use crate::allan::{self, AllanCurve, AllanError, Deviation, DeviationCurve, Series, TauSpec};
use crate::fit::{self, FitError, FitInput, FitParams, FitReport};
use crate::recording::{Recording, Signal};

pub use bands::{NoiseTypes, UnknownNoiseTypes};
pub use frames::{
    Frame, FrameLayout, MAX_FRAMES, MAX_JOB_FRAMES, MIN_FRAME_SAMPLES, StepBelowSample,
    TooManyFrames, frames, layout,
};
pub use report::{
    AnalysisReport, AxisChoiceError, AxisReport, DeviationReport, FrameReport, InputSummary,
    StoredAxis, StoredCoefficients, StoredCurve, StoredFrame, StoredReport, UNITS,
};

/// Parameters of one analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisParams {
    /// Frame length, s (paper: 20 s).
    pub frame_s: f64,
    /// Frame step, s; `None` for back-to-back frames.
    pub step_s: Option<f64>,
    /// Tau grid of the printed whole-run curve (fits use the default grid).
    pub taus: TauSpec,
    pub fit: FitParams,
    /// Where the noise type, and so the band, of each printed tau comes
    /// from.
    pub noise_types: NoiseTypes,
    /// Whether frames that cannot be laid (a frame too short for the
    /// sample rate, or longer than the recording) are an error. When not,
    /// the report has no frames and says why in `warnings`.
    pub require_frames: bool,
    /// A deviation to print beside the fit's OADEV, on the grid of `taus`.
    pub deviation: Option<Deviation>,
}

/// The paper's frame length, s: the default of every upload and analysis.
pub const DEFAULT_FRAME_S: f64 = 20.0;

impl Default for AnalysisParams {
    fn default() -> Self {
        Self {
            frame_s: DEFAULT_FRAME_S,
            step_s: None,
            taus: TauSpec::default(),
            fit: FitParams::default(),
            noise_types: NoiseTypes::default(),
            require_frames: true,
            deviation: None,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum AnalysisError {
    #[error("{name}: {message}")]
    BadParameter { name: &'static str, message: String },
    #[error(
        "the recording is {duration_s} s long ({n_samples} samples), shorter than one frame of {frame_s} s"
    )]
    TooShortForFrame {
        n_samples: usize,
        duration_s: f64,
        frame_s: f64,
    },
    #[error("step_s: {0}")]
    StepBelowSample(#[from] StepBelowSample),
    #[error("{name}: {0}", name = .0.name)]
    TooManyFrames(#[from] TooManyFrames),
    #[error("axis {axis}, {span}: {source}")]
    Allan {
        axis: String,
        span: String,
        source: AllanError,
    },
    #[error("axis {axis}, {span}: {source}")]
    Fit {
        axis: String,
        span: String,
        source: FitError,
    },
}

/// One unit of parallel work: the whole run or one frame of one axis.
#[derive(Debug, Clone, Copy)]
struct Task {
    axis: usize,
    frame: Option<Frame>,
}

enum Outcome {
    Whole(Box<(AllanCurve, FitReport, Option<DeviationCurve>)>),
    Frame(FrameReport),
}

/// Analyses every axis of `rec`. `progress` is called with the fraction of
/// work done (0..=1) as curves finish, from rayon's threads.
pub fn analyze(
    rec: &Recording,
    params: &AnalysisParams,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<AnalysisReport, AnalysisError> {
    let fs = rec.sample_rate_hz;
    let mut warnings = time_like::warnings(rec);
    warnings.extend(rec.timing.as_ref().and_then(|t| t.jitter_warning()));
    let frames = match frames(
        rec.n_samples(),
        fs,
        rec.axes.len(),
        params.frame_s,
        params.step_s,
    ) {
        Ok(f) => f,
        Err(e) if !params.require_frames => {
            warnings.push(format!("no frames: {e}"));
            Vec::new()
        }
        Err(e) => return Err(e),
    };
    let tasks: Vec<Task> = (0..rec.axes.len())
        .flat_map(|axis| {
            std::iter::once(Task { axis, frame: None }).chain(frames.iter().map(move |f| Task {
                axis,
                frame: Some(*f),
            }))
        })
        .collect();
    // Every frame has the same length, and so has every axis's whole run:
    // one fit grid and model for each, built side by side.
    let (whole_fit, frame_fit) = rayon::join(
        || SharedGrid::new(rec, rec.n_samples()),
        || frames.first().map(|f| SharedGrid::new(rec, f.len)),
    );
    let done = AtomicUsize::new(0);
    let outcomes: Vec<Outcome> = tasks
        .par_iter()
        .map(|task| {
            let outcome = run_task(rec, params, *task, &whole_fit, frame_fit.as_ref());
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress(n as f64 / tasks.len() as f64);
            outcome
        })
        .collect::<Result<_, _>>()?;

    let mut axes: Vec<AxisReport> = Vec::with_capacity(rec.axes.len());
    for (task, outcome) in tasks.iter().zip(outcomes) {
        match outcome {
            Outcome::Whole(whole) => {
                let (allan, fit, deviation) = *whole;
                axes.push(AxisReport {
                    name: rec.axes[task.axis].name.clone(),
                    coefficients: fit.coefficients,
                    allan,
                    fit,
                    deviation: deviation.map(DeviationReport::new),
                    frames: Vec::with_capacity(frames.len()),
                });
            }
            Outcome::Frame(f) => {
                // Tasks are ordered axis by axis, whole run first.
                if let Some(axis) = axes.last_mut() {
                    axis.frames.push(f);
                }
            }
        }
    }
    warnings.extend(report::unresolved_warnings(&axes));
    Ok(AnalysisReport::new(rec, params, axes, warnings))
}

/// The fit's tau grid (the dense default) and its fit model, shared by all
/// curves of one length.
struct SharedGrid {
    ms: Result<Vec<usize>, AllanError>,
    grid: fit::GridModel,
}

impl SharedGrid {
    fn new(rec: &Recording, len: usize) -> Self {
        let n_phase = phase_len(rec.signal, len);
        let ms = allan::averaging_factors(&TauSpec::default(), n_phase, 1.0 / rec.sample_rate_hz);
        let grid = fit::GridModel::new(
            ms.as_deref().unwrap_or_default(),
            n_phase,
            1.0 / rec.sample_rate_hz,
        );
        SharedGrid { ms, grid }
    }
}

/// Phase points of `n` samples: a rate integrates to n + 1 of them.
fn phase_len(signal: Signal, n: usize) -> usize {
    match signal {
        Signal::RateDph => n + 1,
        Signal::AngleArcsec => n,
    }
}

fn run_task(
    rec: &Recording,
    params: &AnalysisParams,
    task: Task,
    whole_fit: &SharedGrid,
    frame_fit: Option<&SharedGrid>,
) -> Result<Outcome, AnalysisError> {
    let axis = &rec.axes[task.axis];
    let (values, span) = match task.frame {
        None => (&axis.values[..], "whole run".to_string()),
        Some(f) => (
            &axis.values[f.start..f.start + f.len],
            format!("frame {}", f.index),
        ),
    };
    let allan_err = |source| AnalysisError::Allan {
        axis: axis.name.clone(),
        span: span.clone(),
        source,
    };
    let tau0 = 1.0 / rec.sample_rate_hz;
    let series = match rec.signal {
        Signal::RateDph => Series::Rate(values),
        Signal::AngleArcsec => Series::Phase(values),
    };
    let n_phase = phase_len(rec.signal, values.len());
    // The fit always uses the dense default grid, so coefficients do not
    // depend on the grid chosen for the printed curve.
    let fit_grid = TauSpec::default();
    let fit_err = |source| AnalysisError::Fit {
        axis: axis.name.clone(),
        span: span.clone(),
        source,
    };
    Ok(match task.frame {
        Some(f) => {
            let shared = frame_fit.ok_or_else(|| allan_err(AllanError::InvalidTau0(tau0)))?;
            let fit_ms = shared.ms.clone().map_err(allan_err)?;
            let points = fit_points(series, tau0, &fit_ms).map_err(allan_err)?;
            let input = FitInput {
                tau_s: &points.tau_s,
                adev: &points.adev,
                edf: &points.edf,
                n_phase,
                m: &fit_ms,
            };
            // A frame is too short to tell a correlated hump from the
            // flicker floor (fit::gauss_markov); the output filter is
            // left to the whole run for now (fit::output_filter).
            let frame_params = FitParams {
                model_uncertainty: false,
                output_filter: false,
                ..params.fit
            };
            let fit =
                fit::fit_ieee952_on_grid(&input, &frame_params, &shared.grid).map_err(fit_err)?;
            Outcome::Frame(FrameReport::new(&f, fit))
        }
        None => {
            let fit_ms = whole_fit.ms.clone().map_err(allan_err)?;
            let fit_curve = allan::oadev_curve(series, tau0, &fit_ms).map_err(allan_err)?;
            let fit = fit::fit_ieee952_on_grid(
                &FitInput::from_curve(&fit_curve),
                &params.fit,
                &whole_fit.grid,
            )
            .map_err(fit_err)?;
            let printed_ms = || {
                allan::averaging_factors(&taus_within(&params.taus, n_phase, tau0), n_phase, tau0)
                    .map_err(allan_err)
            };
            let deviation = params
                .deviation
                .map(|d| {
                    let ms = printed_ms()?;
                    allan::deviation_curve(series, tau0, &ms, d).map_err(allan_err)
                })
                .transpose()?;
            let mut curve = if params.taus == fit_grid {
                fit_curve
            } else {
                allan::oadev_curve(series, tau0, &printed_ms()?).map_err(allan_err)?
            };
            if params.noise_types == NoiseTypes::Model {
                bands::restrict_to_model(&mut curve, &fit.model_x);
            }
            Outcome::Whole(Box::new((curve, fit, deviation)))
        }
    })
}

/// What a frame's fit needs and no more: OADEV on the grid, with white-FM
/// Greenhall EDFs as first-pass weights. The fit re-derives every EDF from
/// its own model as it iterates, so the per-tau noise identification and
/// bounds of a printed curve would be work thrown away, 279 times over for
/// the paper's workload.
fn fit_points(series: Series, tau0: f64, ms: &[usize]) -> Result<FitPoints, AllanError> {
    let phase = series.to_phase(tau0)?;
    let n_phase = phase.len();
    let mut tau_s = Vec::with_capacity(ms.len());
    let mut adev = Vec::with_capacity(ms.len());
    let mut edf = Vec::with_capacity(ms.len());
    for &m in ms {
        let (dev, _) = allan::oadev(&phase, tau0, m)?;
        tau_s.push(m as f64 * tau0);
        adev.push(dev);
        edf.push(allan::greenhall_edf(0, 2, m, n_phase, true, false));
    }
    Ok(FitPoints { tau_s, adev, edf })
}

/// Per-tau inputs of a frame's fit.
struct FitPoints {
    tau_s: Vec<f64>,
    adev: Vec<f64>,
    edf: Vec<f64>,
}

/// An explicit tau list keeps, for a short frame, only the taus that fit in
/// it; grids adapt to the length by themselves.
fn taus_within(spec: &TauSpec, n_phase: usize, tau0: f64) -> TauSpec {
    match spec {
        TauSpec::Seconds(list) => {
            let max_m = (n_phase.saturating_sub(1) / 2) as f64;
            TauSpec::Seconds(
                list.iter()
                    .copied()
                    .filter(|t| (t / tau0).round() <= max_m)
                    .collect(),
            )
        }
        other => other.clone(),
    }
}
