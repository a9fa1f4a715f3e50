//! One streaming entry point over the CSV, binary and bag parsers, chosen
//! by [`Format`].

use super::bag::BagParser;
use super::binary::BinaryParser;
use super::columns::ColumnChoice;
use super::csv::CsvParser;
use super::signal::Table;
use super::{Format, RecordingError};

/// A CSV, binary or bag parser behind one `feed`/`finish` interface.
#[derive(Debug)]
pub enum Parser {
    /// Boxed: the CSV parser carries its header and column choice.
    Csv(Box<CsvParser>),
    Binary(BinaryParser),
    Bag(Box<BagParser>),
}

impl Parser {
    /// `axes` applies to binary formats, `columns` to CSV, which takes its
    /// axes from the header, and `topic` to bags. Samples are multiplied by
    /// `scale`.
    pub fn new(
        format: Format,
        axes: usize,
        scale: f64,
        columns: &ColumnChoice,
        topic: Option<&str>,
    ) -> Result<Self, RecordingError> {
        if let Some(bag) = format.bag() {
            if !columns.is_default() {
                return Err(RecordingError::ColumnsOfBag);
            }
            return Ok(Parser::Bag(Box::new(BagParser::new(
                bag,
                topic.map(str::to_string),
                scale,
            )?)));
        }
        if topic.is_some() {
            return Err(RecordingError::TopicNeedsBag { format });
        }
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
            Parser::Bag(p) => p.feed(chunk),
        }
    }

    pub fn finish(self) -> Result<Table, RecordingError> {
        match self {
            Parser::Csv(p) => (*p).finish(),
            Parser::Binary(p) => p.finish(),
            Parser::Bag(p) => (*p).finish(),
        }
    }
}

/// Parses a whole in-memory body (a bag: its only IMU topic).
pub fn parse_bytes(
    format: Format,
    axes: usize,
    scale: f64,
    bytes: &[u8],
) -> Result<Table, RecordingError> {
    let mut p = Parser::new(format, axes, scale, &ColumnChoice::default(), None)?;
    p.feed(bytes)?;
    p.finish()
}
