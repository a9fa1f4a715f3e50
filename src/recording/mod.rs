//! Gyro recordings: parsing CSV, raw binary and ROS bags into per-axis
//! sample series, converting their kind and unit to the internal scale, and
//! encoding simulated series back into any supported format.
//!
//! The parsers are push-based (`feed` chunks, then `finish`), so the same
//! code reads a file from disk and an HTTP body as it streams in, without
//! holding the raw bytes. Nothing here does I/O.
//!
//! Every error names the line, column, row or parameter at fault.

pub mod bag;
mod binary;
mod columns;
mod csv;
mod encode;
mod gaps;
mod parser;
mod signal;
pub mod units;

use thiserror::Error;

pub use bag::{BagFormat, BagParser};
pub use binary::{BinaryFormat, BinaryParser};
pub use columns::ColumnChoice;
pub use csv::CsvParser;
pub use encode::{EncodeOptions, encode};
pub use gaps::{Dropped, GapPolicy, Stretch, split_at_gaps};
pub use parser::{Parser, parse_bytes};
pub use signal::{
    Axis, Gap, MIN_SAMPLES, RateSource, Recording, RecordingOptions, Signal, Table, TimingReport,
    check_sample_rate,
};
pub use units::{InputKind, Unit};

/// A time in seconds to 6 significant digits, without float noise
/// (3.0000000000000018 reads 3).
fn seconds(s: f64) -> String {
    if s == 0.0 || !s.is_finite() {
        return s.to_string();
    }
    let digits = (5 - s.abs().log10().floor() as i32).max(0) as usize;
    let text = format!("{s:.digits$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

fn quoted_list(names: &[String]) -> String {
    names
        .iter()
        .map(|n| format!("{n:?}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The file layout of a recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    Csv,
    F64le,
    F32le,
    I32le,
    /// A ROS 2 bag in MCAP storage.
    Mcap,
    /// A ROS 1 bag.
    Bag,
}

impl Format {
    pub fn as_str(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::F64le => "f64le",
            Format::F32le => "f32le",
            Format::I32le => "i32le",
            Format::Mcap => "mcap",
            Format::Bag => "bag",
        }
    }

    /// The binary layout, or `None` for CSV and bags.
    pub fn binary(self) -> Option<BinaryFormat> {
        match self {
            Format::F64le => Some(BinaryFormat::F64le),
            Format::F32le => Some(BinaryFormat::F32le),
            Format::I32le => Some(BinaryFormat::I32le),
            Format::Csv | Format::Mcap | Format::Bag => None,
        }
    }

    /// The bag format, or `None` for samples.
    pub fn bag(self) -> Option<BagFormat> {
        match self {
            Format::Mcap => Some(BagFormat::Mcap),
            Format::Bag => Some(BagFormat::Ros1),
            _ => None,
        }
    }
}

impl std::fmt::Display for Format {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for Format {
    type Err = RecordingError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "csv" => Ok(Format::Csv),
            "f64le" => Ok(Format::F64le),
            "f32le" => Ok(Format::F32le),
            "i32le" => Ok(Format::I32le),
            "mcap" => Ok(Format::Mcap),
            "bag" | "rosbag" => Ok(Format::Bag),
            _ => Err(RecordingError::UnknownFormat(s.to_string())),
        }
    }
}

/// Everything that can be wrong with a recording or its parameters.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RecordingError {
    #[error("unknown input kind {0:?}: expected rate, increment or angle")]
    UnknownKind(String),
    #[error("unknown unit {0:?}: expected one of deg/s, deg/h, rad/s, arcsec, deg, rad, urad")]
    UnknownUnit(String),
    #[error("unit {unit} does not fit input kind {kind}: use one of {allowed}")]
    UnitNotForKind {
        kind: InputKind,
        unit: Unit,
        allowed: String,
    },
    #[error(
        "unknown format {0:?}: expected csv, f64le, f32le, i32le, mcap (a ROS 2 bag) or bag (a ROS 1 bag)"
    )]
    UnknownFormat(String),
    #[error("a {format} recording cannot be written: write csv, f64le, f32le or i32le")]
    NotWritable { format: Format },
    #[error("topic chooses the IMU topic of a bag; a {format} recording has none")]
    TopicNeedsBag { format: Format },
    #[error(
        "columns and time_column choose CSV columns; a bag's axes are its IMU messages' angular_velocity x, y, z (gx, gy, gz) and its time their header stamps"
    )]
    ColumnsOfBag,
    #[error("sample rate must be a positive, finite number of Hz, got {0}")]
    BadSampleRate(f64),
    #[error("scale must be a non-zero, finite number, got {0}")]
    BadScale(f64),
    #[error("axes must be between 1 and {max}, got {got}")]
    BadAxisCount { got: usize, max: usize },
    #[error("the recording is empty")]
    Empty,
    #[error("line {line}: {message}")]
    BadHeader { line: usize, message: String },
    #[error("line {line}: the header names no axis column (only a time column)")]
    NoAxisColumn { line: usize },
    #[error(
        "{parameter}: there is no column {name:?}; the header has {}",
        quoted_list(available)
    )]
    UnknownColumn {
        /// `columns` or `time_column`.
        parameter: &'static str,
        name: String,
        available: Vec<String>,
    },
    #[error("columns and time_column choose CSV columns by name; a {format} body has none")]
    ColumnsNeedCsv { format: Format },
    #[error("line {line}, column {column:?}: {text:?} is not a number")]
    NotANumber {
        line: usize,
        column: String,
        text: String,
    },
    #[error(
        "line {line}, column {column:?}: {text:?} is not finite (NaN and infinity are not allowed)"
    )]
    NotFinite {
        line: usize,
        column: String,
        text: String,
    },
    #[error("line {line}: {found} fields, but the header has {expected}")]
    Ragged {
        line: usize,
        expected: usize,
        found: usize,
    },
    #[error("line {line} is longer than {max} bytes")]
    LineTooLong { line: usize, max: usize },
    #[error("line {line}: the text is not valid UTF-8")]
    NotUtf8 { line: usize },
    #[error("row {row}, axis {axis}: the value is not finite (NaN or infinity)")]
    BinaryNotFinite { row: usize, axis: String },
    #[error(
        "truncated binary: {bytes} bytes is not a whole number of rows of {row_bytes} bytes ({axes} axes of {format})"
    )]
    Truncated {
        bytes: u64,
        row_bytes: usize,
        axes: usize,
        format: &'static str,
    },
    #[error("too few samples: {got}, at least {min} are needed{why}")]
    TooFewSamples {
        got: usize,
        min: usize,
        why: &'static str,
    },
    #[error(
        "column {column:?}, line {line}: time goes backwards or stands still ({prev} s then {now} s)"
    )]
    TimeNotIncreasing {
        column: String,
        line: usize,
        prev: f64,
        now: f64,
    },
    #[error(
        "the time column gives {measured_hz:.6} Hz, but sample_rate_hz is {declared_hz} Hz (they differ by more than 1 %)"
    )]
    RateMismatch { declared_hz: f64, measured_hz: f64 },
    #[error(
        "no sample rate: give it (--rate, or sample_rate_hz in an upload), or send a CSV with a time column to measure it from"
    )]
    NoSampleRate,
    #[error("bag: {0}")]
    Bag(String),
    #[error("the bag has no IMU topic (sensor_msgs/msg/Imu in ROS 2, sensor_msgs/Imu in ROS 1)")]
    NoImuTopic,
    #[error(
        "topic: {}; the bag's IMU topics are {}: choose one with --topic (topic= in an upload)",
        given.as_ref().map_or("the bag has several IMU topics".to_string(), |t| format!("there is no IMU topic {t:?}")),
        quoted_list(topics)
    )]
    ChooseTopic {
        given: Option<String>,
        topics: Vec<String>,
    },
    #[error("unknown gap policy {0:?}; expected refuse or split")]
    UnknownGapPolicy(String),
    #[error(
        "the time column has {count} gap(s) longer than 1.5 sample periods, the first {length} s long after sample {after_sample} (at {at} s); an Allan variance across a gap mixes samples that are not one period apart. Give --gaps split (gaps=split in an upload) to analyse each gap-free stretch as a run of its own",
        length = seconds(*.length_s),
        at = seconds(*.after_s)
    )]
    Gaps {
        count: usize,
        after_sample: usize,
        after_s: f64,
        length_s: f64,
    },
}
