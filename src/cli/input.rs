//! Reading files for the CLI: recordings (samples and bags alike) are
//! streamed through the push-based parsers in fixed-size chunks, never read
//! whole.

use std::fs::File;
use std::io::Read;
use std::path::Path;

use super::CliError;
use crate::recording::{ColumnChoice, Format, Parser, Table};

const CHUNK_BYTES: usize = 1 << 20;

/// The format a file's extension suggests: `.f64le`/`.f64`, `.f32le`/`.f32`,
/// `.i32le`/`.i32`, `.mcap` (a ROS 2 bag), `.bag` (a ROS 1 bag), else CSV.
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
        Some("mcap") => Format::Mcap,
        Some("bag") => Format::Bag,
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
    topic: Option<&str>,
) -> Result<Table, CliError> {
    let io_err = |source| CliError::Io {
        path: path.to_path_buf(),
        source,
    };
    let rec_err = |source| CliError::Recording {
        path: path.to_path_buf(),
        source,
    };
    let mut parser = Parser::new(format, axes, scale, columns, topic).map_err(rec_err)?;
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
