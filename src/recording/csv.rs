//! Streaming CSV parser for recordings.
//!
//! The first line that is neither blank nor a `#` comment is the header; it
//! names the columns. Time columns are recognised by name and unit, or
//! chosen, and the axes are every other column or the chosen ones
//! ([`super::columns`]); columns that are neither are not read. The
//! delimiter is taken from the header: comma, else tab, else semicolon (a
//! single column needs none). A file whose first line is all numbers has
//! no header (as Stable32's and many loggers' files): its columns are the
//! axes x, y, z, ...

use super::RecordingError;
use super::columns::{ColumnChoice, Layout, layout};
use super::signal::Table;

/// Longest line accepted; a longer one is almost surely not a CSV row.
const MAX_LINE_BYTES: usize = 64 * 1024;
/// Longest column name accepted in the header.
const MAX_NAME_CHARS: usize = 64;
/// Most axis columns accepted.
pub const MAX_COLUMNS: usize = 64;

/// Push-based CSV parser: [`CsvParser::feed`] bytes as they arrive, then
/// [`CsvParser::finish`].
#[derive(Debug)]
pub struct CsvParser {
    pending: Vec<u8>,
    line: usize,
    header: Option<Header>,
    columns: Vec<Vec<f64>>,
    /// Seconds since the first time, which is `time_origin`.
    time: Vec<f64>,
    time_origin: Option<TimeField>,
    scale: f64,
    choice: ColumnChoice,
}

/// A time field split so that differences keep every digit: a Unix time
/// in nanoseconds, or in seconds to the microsecond, has more digits than
/// an f64 holds, and a rate measured from a short record needs them.
#[derive(Debug, Clone, Copy, PartialEq)]
struct TimeField {
    /// The integer part, exact.
    whole: i128,
    /// The fraction (or, for a field in exponent form, all of it).
    rest: f64,
}

impl TimeField {
    fn parse(field: &str, value: f64) -> Self {
        let plain = field.trim_matches('"');
        let (int, frac) = plain.split_once('.').unwrap_or((plain, ""));
        let digits = |s: &str| s.bytes().all(|b| b.is_ascii_digit());
        let unsigned = int.strip_prefix(['-', '+']).unwrap_or(int);
        if !digits(unsigned) || !digits(frac) || unsigned.len() > 30 || int.len() + frac.len() == 0
        {
            return TimeField {
                whole: 0,
                rest: value,
            };
        }
        let negative = int.starts_with('-');
        let whole = if unsigned.is_empty() {
            0
        } else {
            unsigned.parse::<i128>().unwrap_or(0)
        };
        let fraction = if frac.is_empty() {
            0.0
        } else {
            format!("0.{frac}").parse::<f64>().unwrap_or(0.0)
        };
        if negative {
            TimeField {
                whole: -whole,
                rest: -fraction,
            }
        } else {
            TimeField {
                whole,
                rest: fraction,
            }
        }
    }

    /// `self - origin`, to the precision of the difference.
    fn since(self, origin: TimeField) -> f64 {
        (self.whole - origin.whole) as f64 + (self.rest - origin.rest)
    }

    fn approx(self) -> f64 {
        self.whole as f64 + self.rest
    }
}

#[derive(Debug)]
struct Header {
    /// The file has no header line; `names` are x, y, z, ...
    headerless: bool,
    delimiter: Option<char>,
    /// Names of all columns, in file order.
    names: Vec<String>,
    layout: Layout,
}

impl Default for CsvParser {
    fn default() -> Self {
        Self::with_scale(1.0)
    }
}

impl CsvParser {
    pub fn new() -> Self {
        Self::default()
    }

    /// A parser that multiplies every axis value (not time) by `scale`.
    pub fn with_scale(scale: f64) -> Self {
        Self::with_columns(scale, ColumnChoice::default())
    }

    /// [`CsvParser::with_scale`], reading the columns `choice` names.
    pub fn with_columns(scale: f64, choice: ColumnChoice) -> Self {
        Self {
            pending: Vec::new(),
            line: 0,
            header: None,
            columns: Vec::new(),
            time: Vec::new(),
            time_origin: None,
            scale,
            choice,
        }
    }

    /// Parses every complete line in `chunk`; a trailing partial line is
    /// kept until the next call.
    pub fn feed(&mut self, chunk: &[u8]) -> Result<(), RecordingError> {
        let mut rest = chunk;
        while let Some(pos) = rest.iter().position(|&b| b == b'\n') {
            let (head, tail) = rest.split_at(pos);
            rest = &tail[1..];
            if self.pending.is_empty() {
                self.take_line(head)?;
            } else {
                let mut line = std::mem::take(&mut self.pending);
                line.extend_from_slice(head);
                self.take_line(&line)?;
            }
        }
        if self.pending.len() + rest.len() > MAX_LINE_BYTES {
            return Err(RecordingError::LineTooLong {
                line: self.line + 1,
                max: MAX_LINE_BYTES,
            });
        }
        self.pending.extend_from_slice(rest);
        Ok(())
    }

    /// Parses the last line and returns the columns.
    pub fn finish(mut self) -> Result<Table, RecordingError> {
        if !self.pending.is_empty() {
            let line = std::mem::take(&mut self.pending);
            self.take_line(&line)?;
        }
        let header = self.header.ok_or(RecordingError::Empty)?;
        if self.columns.first().is_none_or(|c| c.is_empty()) {
            return Err(RecordingError::Empty);
        }
        let seconds = header.layout.time.map_or(1.0, |(_, s)| s);
        Ok(Table {
            names: header.layout.axis_names,
            columns: self.columns,
            time: header.layout.time.map(|_| self.time),
            time_origin_s: self.time_origin.map(|o| o.approx() * seconds),
        })
    }

    fn take_line(&mut self, raw: &[u8]) -> Result<(), RecordingError> {
        self.line += 1;
        if raw.len() > MAX_LINE_BYTES {
            return Err(RecordingError::LineTooLong {
                line: self.line,
                max: MAX_LINE_BYTES,
            });
        }
        let text =
            std::str::from_utf8(raw).map_err(|_| RecordingError::NotUtf8 { line: self.line })?;
        let text = text.strip_suffix('\r').unwrap_or(text);
        let text = if self.line == 1 {
            text.strip_prefix('\u{feff}').unwrap_or(text)
        } else {
            text
        };
        let trimmed = text.trim();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            return Ok(());
        }
        match &self.header {
            None => {
                let headerless = headerless_header(trimmed, self.line, &self.choice)?;
                let header = match headerless {
                    Some(h) => h,
                    None => parse_header(trimmed, self.line, &self.choice)?,
                };
                self.columns = vec![Vec::new(); header.layout.axis_names.len()];
                self.header = Some(header);
                if self.header.as_ref().is_some_and(|h| h.headerless) {
                    return self.take_row(trimmed);
                }
                Ok(())
            }
            Some(_) => self.take_row(trimmed),
        }
    }

    fn take_row(&mut self, text: &str) -> Result<(), RecordingError> {
        let Some(header) = &self.header else {
            return Ok(());
        };
        let line = self.line;
        let expected = header.names.len();
        let mut found = 0;
        for (i, field) in split(text, header.delimiter).enumerate() {
            found += 1;
            if i >= expected {
                continue;
            }
            let axis = header.layout.axis_of[i];
            let time = header.layout.time.filter(|(t, _)| *t == i);
            if axis.is_none() && time.is_none() {
                continue;
            }
            let value = parse_number(field, line, &header.names[i])?;
            if let Some((_, seconds)) = time {
                let stamp = TimeField::parse(field, value);
                let origin = *self.time_origin.get_or_insert(stamp);
                let value = stamp.since(origin) * seconds;
                if let Some(&prev) = self.time.last()
                    && value <= prev
                {
                    return Err(RecordingError::TimeNotIncreasing {
                        column: header.names[i].clone(),
                        line,
                        prev,
                        now: value,
                    });
                }
                self.time.push(value);
            } else if let Some(axis) = axis {
                let scaled = value * self.scale;
                if !scaled.is_finite() {
                    return Err(RecordingError::NotFinite {
                        line,
                        column: header.names[i].clone(),
                        text: format!("{field} x scale {}", self.scale),
                    });
                }
                self.columns[axis].push(scaled);
            }
        }
        if found != expected {
            return Err(RecordingError::Ragged {
                line,
                expected,
                found,
            });
        }
        Ok(())
    }
}

fn split(text: &str, delimiter: Option<char>) -> impl Iterator<Item = &str> {
    let (text, delimiter) = match delimiter {
        Some(d) => (text, d),
        // A single-column file: the whole line is the one field. '\u{0}'
        // never appears in valid text we accept, so split yields it once.
        None => (text, '\u{0}'),
    };
    text.split(delimiter).map(str::trim)
}

fn parse_header(text: &str, line: usize, choice: &ColumnChoice) -> Result<Header, RecordingError> {
    let delimiter = detect_delimiter(text);
    let mut names: Vec<String> = Vec::new();
    for (i, raw) in split(text, delimiter).enumerate() {
        let name = raw.trim_matches('"').trim();
        let bad = |message: String| RecordingError::BadHeader { line, message };
        if name.is_empty() {
            return Err(bad(format!("column {} has an empty name", i + 1)));
        }
        if name.chars().count() > MAX_NAME_CHARS {
            return Err(bad(format!(
                "column {} has a name longer than {MAX_NAME_CHARS} characters",
                i + 1
            )));
        }
        if let Some(c) = crate::safe_text::first_forbidden(name) {
            return Err(bad(format!(
                "column {} name contains {}, a control or bidirectional character; names must be printable text",
                i + 1,
                crate::safe_text::describe(c)
            )));
        }
        if name.parse::<f64>().is_ok() {
            return Err(bad(format!(
                "the header mixes names and numbers: column {} is the number {name:?}",
                i + 1
            )));
        }
        if names.iter().any(|n| n == name) {
            return Err(bad(format!("column name {name:?} appears twice")));
        }
        names.push(name.to_string());
    }
    let layout = layout(&names, choice, true, line)?;
    let axes = layout.axis_names.len();
    if axes > MAX_COLUMNS {
        return Err(RecordingError::BadHeader {
            line,
            message: format!("{axes} axis columns; at most {MAX_COLUMNS} are supported"),
        });
    }
    Ok(Header {
        headerless: false,
        delimiter,
        names,
        layout,
    })
}

fn detect_delimiter(text: &str) -> Option<char> {
    [',', '\t', ';'].into_iter().find(|d| text.contains(*d))
}

/// The header of a file without one: `Some` when every field of the first
/// line is a number.
fn headerless_header(
    text: &str,
    line: usize,
    choice: &ColumnChoice,
) -> Result<Option<Header>, RecordingError> {
    let delimiter = detect_delimiter(text);
    let fields: Vec<&str> = split(text, delimiter).collect();
    if !fields
        .iter()
        .all(|f| f.trim_matches('"').parse::<f64>().is_ok())
    {
        return Ok(None);
    }
    if fields.len() > MAX_COLUMNS {
        return Err(RecordingError::BadHeader {
            line,
            message: format!(
                "no header and {} numeric columns; at most {MAX_COLUMNS} axis columns are supported",
                fields.len()
            ),
        });
    }
    let names: Vec<String> = (0..fields.len()).map(super::binary::axis_name).collect();
    let layout = layout(&names, choice, false, line)?;
    Ok(Some(Header {
        headerless: true,
        delimiter,
        names,
        layout,
    }))
}

fn parse_number(field: &str, line: usize, column: &str) -> Result<f64, RecordingError> {
    let field = field.trim_matches('"');
    match field.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(RecordingError::NotFinite {
            line,
            column: column.to_string(),
            text: field.to_string(),
        }),
        Err(_) => Err(RecordingError::NotANumber {
            line,
            column: column.to_string(),
            text: field.chars().take(40).collect(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_in_chunks(text: &str, chunk: usize) -> Result<Table, RecordingError> {
        let mut p = CsvParser::new();
        for c in text.as_bytes().chunks(chunk.max(1)) {
            p.feed(c)?;
        }
        p.finish()
    }

    #[test]
    fn header_time_column_comments_and_chunking() {
        let text = "\u{feff}# a comment\r\nt,x,y\r\n0,1,2\r\n\r\n# mid\r\n0.5,3,4.5e-1";
        for chunk in [1, 2, 3, 7, 1000] {
            let t = parse_in_chunks(text, chunk).unwrap();
            assert_eq!(t.names, vec!["x", "y"]);
            assert_eq!(t.columns, vec![vec![1.0, 3.0], vec![2.0, 0.45]]);
            assert_eq!(t.time, Some(vec![0.0, 0.5]));
        }
    }

    #[test]
    fn errors_name_line_and_column() {
        let err = parse_in_chunks("x,y\n1,2\n3,abc\n", 4).unwrap_err();
        assert_eq!(
            err.to_string(),
            "line 3, column \"y\": \"abc\" is not a number"
        );
        let err = parse_in_chunks("x,y\n1,2\n3\n", 4).unwrap_err();
        assert_eq!(err.to_string(), "line 3: 1 fields, but the header has 2");
        let err = parse_in_chunks("x\nNaN\n", 4).unwrap_err();
        assert!(
            matches!(err, RecordingError::NotFinite { line: 2, .. }),
            "{err}"
        );
        let err = parse_in_chunks("x\n1\ninf\n", 4).unwrap_err();
        assert!(
            matches!(err, RecordingError::NotFinite { line: 3, .. }),
            "{err}"
        );
        let err = parse_in_chunks("time\n1\n", 4).unwrap_err();
        assert!(matches!(err, RecordingError::NoAxisColumn { line: 1 }));
        let err = parse_in_chunks("x,2\n3,4\n", 4).unwrap_err();
        assert!(matches!(err, RecordingError::BadHeader { line: 1, .. }));
        let wide = vec!["1"; MAX_COLUMNS + 1].join(",");
        let err = parse_in_chunks(&format!("{wide}\n{wide}\n"), 64).unwrap_err();
        assert!(
            err.to_string().contains("no header and 65 numeric columns"),
            "{err}"
        );
        let err = parse_in_chunks("gx,g\u{202E}y\n1,2\n", 64).unwrap_err();
        assert!(err.to_string().contains("U+202E"), "{err}");
        assert_eq!(
            parse_in_chunks("# only\n", 4).unwrap_err(),
            RecordingError::Empty
        );
        assert_eq!(
            parse_in_chunks("x\n", 4).unwrap_err(),
            RecordingError::Empty
        );
        let err = parse_in_chunks("t,x\n1,1\n1,2\n", 4).unwrap_err();
        assert!(matches!(
            err,
            RecordingError::TimeNotIncreasing { line: 3, .. }
        ));
    }

    #[test]
    fn chosen_columns_and_a_time_column_with_its_unit() {
        let text = "Time (s),gx,gy,gz,temp,status\n0,1,2,3,21.5,OK\n0.01,4,5,6,21.6,OK\n";
        let choice = ColumnChoice {
            time: None,
            axes: Some(vec!["gx".into(), "gy".into(), "gz".into()]),
        };
        let mut p = CsvParser::with_columns(1.0, choice);
        p.feed(text.as_bytes()).unwrap();
        let t = p.finish().unwrap();
        assert_eq!(t.names, vec!["gx", "gy", "gz"]);
        assert_eq!(
            t.columns,
            vec![vec![1.0, 4.0], vec![2.0, 5.0], vec![3.0, 6.0]]
        );
        assert_eq!(t.time, Some(vec![0.0, 0.01]));
        assert_eq!(t.time_origin_s, Some(0.0));
        // Without a choice, the text column is read as an axis and refused
        // by name.
        let err = parse_in_chunks(text, 16).unwrap_err();
        assert_eq!(
            err.to_string(),
            "line 2, column \"status\": \"OK\" is not a number"
        );
        // Nanosecond stamps become seconds from the first, every digit kept.
        let t = parse_in_chunks(
            "timestamp_ns,x\n1765000000123000001,1\n1765000000128000001,2\n",
            8,
        )
        .unwrap();
        assert_eq!(t.time, Some(vec![0.0, 0.005]));
        assert!((t.time_origin_s.unwrap() - 1_765_000_000.123).abs() < 1e-6);
        assert_eq!(t.names, vec!["x"]);
        // Seconds to the microsecond, a negative start, an exponent.
        let t = parse_in_chunks("t,x\n1765000000.000001,1\n1765000000.004001,2\n", 8).unwrap();
        assert_eq!(t.time, Some(vec![0.0, 0.004]));
        let t = parse_in_chunks("t,x\n-0.5,1\n0.25,2\n1e0,3\n", 8).unwrap();
        assert_eq!(t.time, Some(vec![0.0, 0.75, 1.5]));
    }

    #[test]
    fn a_first_line_of_numbers_means_no_header() {
        let t = parse_in_chunks("# Stable32 style\n1.5, 2\n3,4e1\n", 3).unwrap();
        assert_eq!(t.names, vec!["x", "y"]);
        assert_eq!(t.columns, vec![vec![1.5, 3.0], vec![2.0, 40.0]]);
        let t = parse_in_chunks("10000000.126856699585915\n-2.2e-1\n", 5).unwrap();
        let raw: f64 = "10000000.126856699585915".parse().unwrap();
        assert_eq!(t.columns, vec![vec![raw, -0.22]]);
    }

    #[test]
    fn tab_and_semicolon_delimiters() {
        let t = parse_in_chunks("x\ty\n1\t2\n", 64).unwrap();
        assert_eq!(t.columns, vec![vec![1.0], vec![2.0]]);
        let t = parse_in_chunks("x;y\n1;2\n", 64).unwrap();
        assert_eq!(t.columns, vec![vec![1.0], vec![2.0]]);
    }
}
