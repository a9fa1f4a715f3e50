//! The use cases of the service, one home each, called by the HTTP
//! handlers, the worker and the CLI alike:
//!
//! - [`ingest`]: an upload's validated spec, its parsing off the async
//!   threads, deduplication and batch chaining, and storing it with its job;
//! - [`forecast`]: a forecast of a gyro's history on demand, the forecast
//!   cache that every job refreshes, and the horizon defaults;
//! - [`precomputed`]: the reports of default forecast requests, computed
//!   with that cache and read back when the history is unchanged;
//! - [`fleet`]: the fleet ranking read from that cache, through
//!   [`fleet_copy`], each node's copy of it kept current by generation;
//! - [`reanalysis`]: re-running every run of a gyro with new parameters.
//!
//! Nothing here knows HTTP: errors are [`ServiceError`]s, which the HTTP
//! layer maps once to problem answers.

pub mod fleet;
pub mod fleet_copy;
pub mod forecast;
pub mod ingest;
pub mod precomputed;
pub mod reanalysis;

use thiserror::Error;

use crate::analysis::AnalysisError;
use crate::grey::GreyError;
use crate::recording::RecordingError;
use crate::storage::{QueueFull, StoreError};

/// How many jobs the queue may take, and how often each is tried.
#[derive(Debug, Clone, Copy)]
pub struct QueueLimits {
    pub max_attempts: i64,
    pub max_queue: i64,
}

/// Why a use case could not be carried out.
#[derive(Debug, Error)]
pub enum ServiceError {
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error("no gyro {serial}")]
    UnknownGyro { serial: String },
    #[error("gyro {serial} has no axis {axis:?}; its axes are {available}")]
    UnknownAxis {
        serial: String,
        axis: String,
        available: String,
    },
    #[error("gyro {serial} has no analysed frames yet")]
    NoFrames { serial: String },
    #[error("gyro {serial} has no runs")]
    NoRuns { serial: String },
    /// The request's parameters or the stored series cannot be forecast.
    #[error(transparent)]
    Forecast(#[from] GreyError),
    /// A run cannot be framed with the reanalysis parameters.
    #[error("run {run_id}: {source}")]
    RunFrames {
        run_id: i64,
        #[source]
        source: AnalysisError,
    },
    /// The recording cannot be framed with the upload's parameters.
    #[error(transparent)]
    Frames(#[from] AnalysisError),
    /// The body is not a recording the parser accepts.
    #[error(transparent)]
    Recording(#[from] RecordingError),
    /// The upload's body holds no bytes.
    #[error("the body is empty")]
    EmptyBody,
    /// `gaps=split` left no stretch long enough for one frame.
    #[error(
        "parameter gaps: no gap-free stretch of the recording is as long as one {frame_s} s frame"
    )]
    NoStretch { frame_s: f64 },
    #[error(
        "the queue holds {} jobs (limit {}) and the request would add {}",
        .0.depth, .0.limit, .0.adding
    )]
    QueueFull(QueueFull),
    /// A task of the CPU pool ended without an answer.
    #[error("a background task failed")]
    TaskFailed,
    /// A result could not be encoded as JSON.
    #[error("the result could not be encoded: {detail}")]
    Encoding { detail: String },
}
