//! One streaming entry point over both parsers, chosen by [`Format`].

use super::binary::BinaryParser;
use super::columns::ColumnChoice;
use super::csv::CsvParser;
use super::signal::Table;
use super::{Format, RecordingError};

/// A CSV or binary parser behind one `feed`/`finish` interface.
#[derive(Debug)]
pub enum Parser {
    /// Boxed: the CSV parser carries its header and column choice.
    Csv(Box<CsvParser>),
    Binary(BinaryParser),
}

impl Parser {
    /// `axes` applies to binary formats and `columns` to CSV, which takes
    /// its axes from the header; both are multiplied by `scale`.
    pub fn new(
        format: Format,
        axes: usize,
        scale: f64,
        columns: &ColumnChoice,
    ) -> Result<Self, RecordingError> {
        match format.binary() {
            Some(_) if !columns.is_default() => Err(RecordingError::ColumnsNeedCsv { format }),
            Some(b) => Ok(Parser::Binary(BinaryParser::new(b, axes, scale)?)),
            None => {
                if !scale.is_finite() || scale == 0.0 {
                    return Err(RecordingError::BadScale(scale));
                }
                Ok(Parser::Csv(Box::new(CsvParser::with_columns(
                    scale,
                    columns.clone(),
                ))))
            }
        }
    }

    pub fn feed(&mut self, chunk: &[u8]) -> Result<(), RecordingError> {
        match self {
            Parser::Csv(p) => p.feed(chunk),
            Parser::Binary(p) => p.feed(chunk),
        }
    }

    pub fn finish(self) -> Result<Table, RecordingError> {
        match self {
            Parser::Csv(p) => (*p).finish(),
            Parser::Binary(p) => p.finish(),
        }
    }
}

/// Parses a whole in-memory body.
pub fn parse_bytes(
    format: Format,
    axes: usize,
    scale: f64,
    bytes: &[u8],
) -> Result<Table, RecordingError> {
    let mut p = Parser::new(format, axes, scale, &ColumnChoice::default())?;
    p.feed(bytes)?;
    p.finish()
}
