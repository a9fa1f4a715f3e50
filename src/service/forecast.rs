//! Forecasts of a gyro's coefficient history: on demand (with holdout,
//! a trimmed history and the times of the forecast steps), and the cache
//! that every finished job, deletion and reanalysis refreshes: the auto,
//! classic and improved forecasts per axis and coefficient for the fleet
//! view, and the [`precomputed`](super::precomputed) reports of default
//! requests.

use crate::fit::{DEFAULT_TERM, Term};
use crate::grey::{self, DEFAULT_HORIZON, ForecastReport, ForecastRequest, IntervalParams, Model};
use crate::serial::Serial;
use crate::storage::{
    AtGeneration, FramePoint, PrecomputedForecast, Store, StoreError, StoredForecast,
};

use super::ServiceError;
use super::precomputed::{inputs_digest, is_precomputed, reports_for};

/// Steps ahead every cached forecast holds; the fleet view reads any
/// horizon up to this from the cache.
pub const CACHED_HORIZON: usize = 120;

/// Bootstrap replicates behind each cached forecast's standard deviations.
const CACHED_REPLICATES: usize = 50;

/// What a forecast request asks for; `None` fields take their defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct ForecastQuery {
    /// The axis (default: the gyro's first).
    pub axis: Option<String>,
    pub term: Term,
    pub model: Model,
    /// Steps forecast past the training part (default [`DEFAULT_HORIZON`]).
    pub horizon: usize,
    /// Last values held out for validation.
    pub holdout: usize,
    /// Forecast from the last this many values only.
    pub last: Option<usize>,
    /// Report the probability of exceeding this value within the horizon.
    pub threshold: Option<f64>,
}

impl Default for ForecastQuery {
    fn default() -> Self {
        ForecastQuery {
            axis: None,
            term: DEFAULT_TERM,
            model: Model::default(),
            horizon: DEFAULT_HORIZON,
            holdout: 0,
            last: None,
            threshold: None,
        }
    }
}

/// A forecast with the history it was made from: its report typed, or
/// (`R = serde_json::Value`) as the JSON document [`forecast_document`]
/// gives.
#[derive(Debug, Clone)]
pub struct Forecasted<R = ForecastReport> {
    pub axis: String,
    pub term: Term,
    pub horizon: usize,
    pub holdout: usize,
    pub points: Vec<FramePoint>,
    pub report: R,
    /// The generation of the gyro's data the forecast shows
    /// ([`AxisHistory::generation`]).
    pub generation: Option<u64>,
}

impl<R> Forecasted<R> {
    fn of(q: &ForecastQuery, history: AxisHistory, report: R) -> Self {
        Forecasted {
            axis: history.axis,
            term: q.term,
            horizon: q.horizon,
            holdout: q.holdout,
            points: history.points,
            report,
            generation: history.generation,
        }
    }

    /// The typical time between consecutive points, µs: the median step,
    /// or `None` with fewer than two distinct times.
    pub fn step_us(&self) -> Option<i64> {
        frame_spacing_us(&self.points)
    }

    /// The times of the forecast steps, µs: one step apart after the last
    /// point (the forecast continues past the whole history).
    pub fn forecast_times_us(&self) -> Vec<i64> {
        match (self.points.last(), self.step_us()) {
            (Some(last), Some(step)) => (1..=self.horizon as i64)
                .map(|k| last.t_us + k * step)
                .collect(),
            _ => Vec::new(),
        }
    }

    /// The history's values.
    pub fn series(&self) -> Vec<f64> {
        self.points.iter().map(|p| p.value).collect()
    }
}

/// A history with its axis, and the generation of the gyro's data it
/// shows: `None` when its reads saw different ones (a change landed
/// between them), so that it must not be cached under either.
#[derive(Debug, Clone)]
pub struct AxisHistory {
    pub axis: String,
    pub points: Vec<FramePoint>,
    pub generation: Option<u64>,
}

impl AxisHistory {
    /// The history of `axis`, picked from axes read at `axes_generation`.
    fn of(axis: String, axes_generation: u64, points: AtGeneration<Vec<FramePoint>>) -> Self {
        AxisHistory {
            axis,
            generation: (axes_generation == points.generation).then_some(points.generation),
            points: points.value,
        }
    }

    /// The history of the axis `asked`, from reads of the gyro's axes and
    /// of that history made at once.
    fn asked(
        serial: &Serial,
        asked: &str,
        axes: Result<AtGeneration<Option<Vec<String>>>, StoreError>,
        points: Result<AtGeneration<Vec<FramePoint>>, StoreError>,
    ) -> Result<Self, ServiceError> {
        let axes = axes?;
        let axis = pick_axis(serial, axes.value, Some(asked))?;
        Ok(AxisHistory::of(axis, axes.generation, points?))
    }
}

/// The history a request is about, with its axis: the one asked for, or
/// the gyro's first. An axis asked for is read with the gyro's axes at
/// once (the history of an axis it lacks is empty), so that a first GET
/// after an upload waits for one round trip to the database rather than
/// two.
pub async fn axis_history(
    store: &Store,
    serial: &Serial,
    axis: Option<&str>,
    term: Term,
    from_us: Option<i64>,
    to_us: Option<i64>,
) -> Result<AxisHistory, ServiceError> {
    match axis {
        Some(asked) => {
            let (axes, points) = tokio::join!(
                store.gyro_axes(serial),
                store.history(serial, asked, term, from_us, to_us)
            );
            AxisHistory::asked(serial, asked, axes, points)
        }
        None => {
            let axes = store.gyro_axes(serial).await?;
            let axis = pick_axis(serial, axes.value, None)?;
            let points = store.history(serial, &axis, term, from_us, to_us).await?;
            Ok(AxisHistory::of(axis, axes.generation, points))
        }
    }
}

/// The axis `axis` names among a gyro's `axes` (`None`: an unknown gyro),
/// or its first.
fn pick_axis(
    serial: &Serial,
    axes: Option<Vec<String>>,
    axis: Option<&str>,
) -> Result<String, ServiceError> {
    let axes = axes.ok_or_else(|| ServiceError::UnknownGyro {
        serial: serial.to_string(),
    })?;
    match axis {
        Some(a) if axes.iter().any(|x| x == a) => Ok(a.to_string()),
        Some(a) => Err(ServiceError::UnknownAxis {
            serial: serial.to_string(),
            axis: a.to_string(),
            available: axes.join(", "),
        }),
        None => axes
            .into_iter()
            .next()
            .ok_or_else(|| ServiceError::NoFrames {
                serial: serial.to_string(),
            }),
    }
}

/// Reads the history `q` names and forecasts it off the async threads.
pub async fn forecast(
    store: &Store,
    serial: &Serial,
    q: &ForecastQuery,
) -> Result<Forecasted, ServiceError> {
    let mut history = axis_history(store, serial, q.axis.as_deref(), q.term, None, None).await?;
    history.points = trimmed(history.points, q);
    let request = request_for(q, &history.points);
    let report = compute(&history.points, request).await?;
    Ok(Forecasted::of(q, history, report))
}

/// The forecast [`forecast`] makes, as a JSON document: read from the
/// [`precomputed`](super::precomputed) reports when `q` is a default request and the history
/// is the one the report was computed from, else computed.
pub async fn forecast_document(
    store: &Store,
    serial: &Serial,
    q: &ForecastQuery,
) -> Result<Forecasted<serde_json::Value>, ServiceError> {
    let (mut history, stored) = match (q.axis.as_deref(), is_precomputed(q)) {
        // Every read at once, as in [`axis_history`].
        (Some(asked), true) => {
            let (axes, points, stored) = tokio::join!(
                store.gyro_axes(serial),
                store.history(serial, asked, q.term, None, None),
                store.forecast_report(serial, asked, q.term, q.model)
            );
            (AxisHistory::asked(serial, asked, axes, points)?, stored)
        }
        (axis, precomputed) => {
            let history = axis_history(store, serial, axis, q.term, None, None).await?;
            let stored = if precomputed {
                store
                    .forecast_report(serial, &history.axis, q.term, q.model)
                    .await
            } else {
                Ok(None)
            };
            (history, stored)
        }
    };
    // An unreadable report is computed again rather than failing the
    // request.
    let stored = stored.unwrap_or_else(|e| {
        tracing::warn!(serial = %serial, axis = history.axis, error = %e, "precomputed forecast unreadable");
        None
    });
    history.points = trimmed(history.points, q);
    let request = request_for(q, &history.points);
    let report = match stored {
        Some((inputs, report))
            if report.is_object() && inputs == inputs_digest(&history.points, &request) =>
        {
            report
        }
        _ => serde_json::to_value(compute(&history.points, request).await?).map_err(|e| {
            ServiceError::Encoding {
                detail: e.to_string(),
            }
        })?,
    };
    Ok(Forecasted::of(q, history, report))
}

/// The last `q.last` points of a history (all without it).
fn trimmed(mut points: Vec<FramePoint>, q: &ForecastQuery) -> Vec<FramePoint> {
    if let Some(last) = q.last {
        let keep = last.min(points.len());
        points.drain(..points.len() - keep);
    }
    points
}

/// The model request of `q` on a (trimmed) history: its bootstrap resamples
/// blocks of the history's [`overlap_block`].
pub fn request_for(q: &ForecastQuery, points: &[FramePoint]) -> ForecastRequest {
    ForecastRequest {
        model: q.model,
        horizon: q.horizon,
        holdout: q.holdout,
        threshold: q.threshold,
        intervals: IntervalParams {
            block: overlap_block(points),
            ..IntervalParams::default()
        },
        ..ForecastRequest::default()
    }
}

/// Forecasts `points` off the async threads. The points' standard errors
/// are used when every frame has one (frames stored before they were kept
/// have none).
async fn compute(
    points: &[FramePoint],
    request: ForecastRequest,
) -> Result<ForecastReport, ServiceError> {
    let series: Vec<f64> = points.iter().map(|p| p.value).collect();
    let std_error: Option<Vec<f64>> = points.iter().map(|p| p.std_error).collect();
    let report = tokio::task::spawn_blocking(move || {
        grey::forecast(&series, std_error.as_deref(), &request)
    })
    .await
    .map_err(|_| ServiceError::TaskFailed)??;
    Ok(report)
}

/// The typical time between consecutive points: the median step.
fn frame_spacing_us(points: &[FramePoint]) -> Option<i64> {
    let mut steps: Vec<i64> = points
        .windows(2)
        .map(|w| w[1].t_us - w[0].t_us)
        .filter(|d| *d > 0)
        .collect();
    if steps.is_empty() {
        return None;
    }
    let mid = steps.len() / 2;
    Some(*steps.select_nth_unstable(mid).1)
}

/// Points per frame length: ceil(frame_s / step) for the run whose frames
/// overlap most, the step being the median spacing of a run's frames; 1
/// when no frames overlap. Neighbours within it share samples, so their
/// errors are correlated (the forecast's bootstrap resamples blocks this
/// long and grades every this-many-th point).
pub fn overlap_block(points: &[FramePoint]) -> usize {
    let mut block = 1;
    for run in points.chunk_by(|a, b| a.run_id == b.run_id) {
        if let Some(step) = frame_spacing_us(run) {
            let frame = run[0].frame_us.max(0) as u64;
            let per_frame = frame.div_ceil(step as u64).min(u32::MAX as u64) as usize;
            block = block.max(per_frame);
        }
    }
    block
}

/// Forecasts of one history for the cache: `auto` (the fleet's default),
/// the classic and the improved model. A history a model cannot take
/// (fewer than 4 points, non-finite) gives none for it.
pub fn forecasts_for(
    serial: &str,
    axis: &str,
    term: Term,
    points: &[FramePoint],
) -> Vec<StoredForecast> {
    let series: Vec<f64> = points.iter().map(|p| p.value).collect();
    let std_error: Option<Vec<f64>> = points.iter().map(|p| p.std_error).collect();
    let Some(&latest) = series.last() else {
        return Vec::new();
    };
    let block = overlap_block(points);
    [Model::Auto, Model::Classic, Model::Improved]
        .into_iter()
        .filter_map(|model| {
            // The fleet view ranks by the probability of exceeding a
            // threshold, from each step's standard deviation: a smaller
            // bootstrap than on demand, since every job refreshes them all.
            let request = ForecastRequest {
                model,
                horizon: CACHED_HORIZON,
                holdout: 0,
                intervals: IntervalParams {
                    replicates: CACHED_REPLICATES,
                    block,
                    ..IntervalParams::default()
                },
                ..ForecastRequest::default()
            };
            let report = grey::forecast(&series, std_error.as_deref(), &request).ok()?;
            Some(StoredForecast {
                serial: serial.to_string(),
                axis: axis.to_string(),
                coefficient: term,
                model,
                latest,
                at_horizon: report.forecast.get(DEFAULT_HORIZON - 1).copied(),
                a: report.a,
                grade: Some(i64::from(report.accuracy.grade)),
                horizon: CACHED_HORIZON as i64,
                chosen_model: Some(report.chosen_model),
                path: report.forecast,
                path_sd: Some(report.forecast_sd),
            })
        })
        .collect()
}

/// One history of a serial: its axis, coefficient and points.
pub type History = (String, Term, Vec<FramePoint>);

/// Everything cached for a serial: the fleet's forecasts and the
/// precomputed reports.
#[derive(Debug, Default)]
pub struct Cached {
    pub forecasts: Vec<StoredForecast>,
    pub reports: Vec<PrecomputedForecast>,
}

/// The cached forecasts and precomputed reports of every history of
/// `serial`, the histories forecast in parallel (each is independent, and
/// a job's refresh is otherwise one core's work on 30 long series).
pub fn cache_forecasts(serial: &str, histories: &[History]) -> Cached {
    use rayon::prelude::*;
    let (forecasts, reports): (Vec<_>, Vec<_>) = histories
        .par_iter()
        .map(|(axis, term, points)| {
            (
                forecasts_for(serial, axis, *term, points),
                reports_for(axis, *term, points),
            )
        })
        .unzip();
    Cached {
        forecasts: forecasts.into_iter().flatten().collect(),
        reports: reports.into_iter().flatten().collect(),
    }
}

/// Recomputes and caches every forecast of a serial (each axis, each
/// coefficient, each cached model) and its precomputed reports. With a
/// `pool` (a worker's analysis pool, at low priority) the models run
/// there, so that a job's refresh does not take the CPU from GETs;
/// without, on tokio's blocking threads.
pub async fn refresh_forecasts(
    store: &Store,
    serial: &str,
    pool: Option<&rayon::ThreadPool>,
) -> Result<(), StoreError> {
    let mut histories: Vec<History> = Vec::new();
    for axis in store.axes_of(serial).await? {
        for term in Term::ALL {
            let points = store.history(serial, &axis, term, None, None).await?.value;
            histories.push((axis.clone(), term, points));
        }
    }
    let owned = serial.to_string();
    let work = move || cache_forecasts(&owned, &histories);
    let cached = match pool {
        Some(pool) => {
            let (tx, rx) = tokio::sync::oneshot::channel();
            pool.spawn(move || {
                let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work));
                let _ = tx.send(outcome);
            });
            rx.await.ok().and_then(Result::ok)
        }
        None => tokio::task::spawn_blocking(work).await.ok(),
    }
    .unwrap_or_default();
    store
        .replace_cached(serial, &cached.forecasts, &cached.reports)
        .await
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(t_us: i64, value: f64) -> FramePoint {
        FramePoint {
            t_us,
            value,
            run_id: 1,
            frame: 0,
            method_version: crate::analysis::method::METHOD_VERSION,
            std_error: None,
            frame_us: 20_000_000,
        }
    }

    #[test]
    fn the_block_is_the_frame_over_the_step_of_the_most_overlapping_run() {
        let run = |id: i64, step_s: i64, frame_s: i64| {
            (0..6).map(move |i| FramePoint {
                run_id: id,
                frame_us: frame_s * 1_000_000,
                ..point(id * 1_000_000_000 + i * step_s * 1_000_000, 1.0)
            })
        };
        let disjoint: Vec<FramePoint> = run(1, 20, 20).collect();
        assert_eq!(overlap_block(&disjoint), 1);
        let mixed: Vec<FramePoint> = run(1, 20, 20).chain(run(2, 5, 20)).collect();
        assert_eq!(overlap_block(&mixed), 4);
        // 20 s frames every 6 s: 4 frames share a sample with each one.
        let uneven: Vec<FramePoint> = run(3, 6, 20).collect();
        assert_eq!(overlap_block(&uneven), 4);
        assert_eq!(overlap_block(&[]), 1);
    }

    #[test]
    fn forecast_steps_follow_the_median_spacing_after_the_last_point() {
        let points: Vec<FramePoint> = [0, 20, 40, 100, 120, 140, 1000]
            .iter()
            .map(|&s| point(s * 1_000_000, 1.0))
            .collect();
        let report = grey::forecast(
            &[1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6],
            None,
            &ForecastRequest {
                horizon: 2,
                holdout: 2,
                ..ForecastRequest::default()
            },
        )
        .unwrap();
        let f = Forecasted {
            axis: "x".into(),
            term: Term::N,
            horizon: 2,
            holdout: 2,
            points,
            report,
            generation: None,
        };
        // Steps 20, 20, 60, 20, 20, 860 s -> median 20 s, after 1000 s.
        assert_eq!(f.step_us(), Some(20_000_000));
        assert_eq!(f.forecast_times_us(), [1_020_000_000, 1_040_000_000]);
    }

    #[test]
    fn cached_forecasts_hold_every_cached_model_and_the_default_horizon_value() {
        let points: Vec<FramePoint> = (0..12)
            .map(|i| point(i * 20_000_000, 1.0 + 0.01 * i as f64))
            .collect();
        let f = forecasts_for("SN-1", "x", Term::N, &points);
        let models: Vec<Model> = f.iter().map(|c| c.model).collect();
        assert_eq!(models, [Model::Auto, Model::Classic, Model::Improved]);
        for c in &f {
            assert_eq!(c.path.len(), CACHED_HORIZON);
            assert_eq!(c.at_horizon, Some(c.path[DEFAULT_HORIZON - 1]));
            assert_eq!(c.latest, points[11].value);
        }
        assert!(forecasts_for("SN-1", "x", Term::N, &points[..2]).is_empty());
    }
}
