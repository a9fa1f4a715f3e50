//! Errors of the command line, each printed as one `error: ...` line.

use std::path::PathBuf;

use thiserror::Error;

use crate::analysis::AnalysisError;
use crate::grey::GreyError;
use crate::recording::RecordingError;
use crate::simulate::SimulateError;

#[derive(Debug, Error)]
pub enum CliError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {source}")]
    Recording {
        path: PathBuf,
        source: RecordingError,
    },
    #[error("{0}")]
    Parameter(#[from] RecordingError),
    #[error("{0}")]
    Analysis(#[from] AnalysisError),
    #[error("{0}")]
    Grey(#[from] GreyError),
    #[error("{0}")]
    Simulate(#[from] SimulateError),
    #[error("{path}: {message}")]
    Series { path: PathBuf, message: String },
    #[error("--{flag}: {message}")]
    Flag { flag: &'static str, message: String },
    #[error("{0}")]
    Server(#[from] crate::server::ServerError),
    /// The server answered with a problem; `detail` is its RFC 9457 detail.
    #[error("{detail} (HTTP {status})")]
    Api { status: u16, detail: String },
    /// The server could not be reached, or answered something unreadable.
    #[error("server: {0}")]
    Remote(String),
    #[error("job {id} {status}{detail}")]
    JobFailed {
        id: i64,
        status: String,
        detail: String,
    },
    #[error("writing output: {0}")]
    Output(String),
    /// `migrate-db` refused or failed; the message names the table.
    #[error("migrate-db: {0}")]
    Copy(#[from] crate::storage::CopyError),
}
