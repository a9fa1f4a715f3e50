//! Reading files for the CLI: recordings are streamed through the
//! push-based parsers in fixed-size chunks, never read whole; a ROS 2 bag
//! is read from a memory map, message by message.

use std::fs::File;
use std::io::Read;
use std::path::Path;

use super::CliError;
use crate::recording::{ColumnChoice, Format, Parser, RecordingError, Table, ros};

const CHUNK_BYTES: usize = 1 << 20;

/// What `--format` names: a layout of samples, or a ROS 2 bag in MCAP
/// storage.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileFormat {
    Samples(Format),
    Mcap,
}

impl std::str::FromStr for FileFormat {
    type Err = RecordingError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s.trim().eq_ignore_ascii_case("mcap") {
            return Ok(FileFormat::Mcap);
        }
        s.parse().map(FileFormat::Samples)
    }
}

/// The file format an extension suggests: `.mcap` a ROS 2 bag, else as
/// [`format_from_extension`].
pub fn file_format_from_extension(path: &Path) -> FileFormat {
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("mcap") => FileFormat::Mcap,
        _ => FileFormat::Samples(format_from_extension(path)),
    }
}

/// The `sensor_msgs/msg/Imu` messages of `topic` in the ROS 2 bag `path`
/// (see [`ros::mcap_imu_table`]).
pub fn read_mcap(path: &Path, topic: Option<&str>) -> Result<Table, CliError> {
    let file = File::open(path).map_err(|source| CliError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    // SAFETY: the map is read only while this function runs; a file
    // truncated under it by another process would fault, as any reader of
    // a changing file may fail.
    let map = unsafe { memmap2::Mmap::map(&file) }.map_err(|source| CliError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    ros::mcap_imu_table(&map, topic).map_err(|source| CliError::Recording {
        path: path.to_path_buf(),
        source,
    })
}

/// The format a file's extension suggests: `.f64le`/`.f64`, `.f32le`/`.f32`,
/// `.i32le`/`.i32`, else CSV.
pub fn format_from_extension(path: &Path) -> Format {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("f64le" | "f64") => Format::F64le,
        Some("f32le" | "f32") => Format::F32le,
        Some("i32le" | "i32") => Format::I32le,
        _ => Format::Csv,
    }
}

/// Streams `path` through a parser for `format`.
pub fn read_table(
    path: &Path,
    format: Format,
    axes: usize,
    scale: f64,
    columns: &ColumnChoice,
) -> Result<Table, CliError> {
    let io_err = |source| CliError::Io {
        path: path.to_path_buf(),
        source,
    };
    let rec_err = |source| CliError::Recording {
        path: path.to_path_buf(),
        source,
    };
    let mut parser = Parser::new(format, axes, scale, columns).map_err(rec_err)?;
    let mut file = File::open(path).map_err(io_err)?;
    let mut buf = vec![0u8; CHUNK_BYTES];
    loop {
        let n = file.read(&mut buf).map_err(io_err)?;
        if n == 0 {
            break;
        }
        parser.feed(&buf[..n]).map_err(rec_err)?;
    }
    parser.finish().map_err(rec_err)
}
