//! Streaming parser for raw little-endian binary recordings: rows of `axes`
//! interleaved values, each `f64le`, `f32le` or `i32le`, multiplied by a
//! scale (e.g. arcsec per pulse for pulse counts).

use super::RecordingError;
use super::signal::Table;

/// Most interleaved axes accepted.
pub const MAX_AXES: usize = 64;

/// The layout of one value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BinaryFormat {
    F64le,
    F32le,
    I32le,
}

impl BinaryFormat {
    pub fn value_bytes(self) -> usize {
        match self {
            BinaryFormat::F64le => 8,
            BinaryFormat::F32le | BinaryFormat::I32le => 4,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            BinaryFormat::F64le => "f64le",
            BinaryFormat::F32le => "f32le",
            BinaryFormat::I32le => "i32le",
        }
    }

    fn decode(self, b: &[u8]) -> f64 {
        match self {
            BinaryFormat::F64le => {
                f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]])
            }
            BinaryFormat::F32le => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            BinaryFormat::I32le => f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        }
    }
}

/// Axis names for binary input: x, y, z, then w, then axis5, axis6, ...
pub fn axis_name(i: usize) -> String {
    match i {
        0 => "x".into(),
        1 => "y".into(),
        2 => "z".into(),
        3 => "w".into(),
        _ => format!("axis{}", i + 1),
    }
}

/// Push-based binary parser.
#[derive(Debug)]
pub struct BinaryParser {
    format: BinaryFormat,
    scale: f64,
    pending: Vec<u8>,
    columns: Vec<Vec<f64>>,
    rows: usize,
    bytes: u64,
}

impl BinaryParser {
    pub fn new(format: BinaryFormat, axes: usize, scale: f64) -> Result<Self, RecordingError> {
        if axes == 0 || axes > MAX_AXES {
            return Err(RecordingError::BadAxisCount {
                got: axes,
                max: MAX_AXES,
            });
        }
        if !scale.is_finite() || scale == 0.0 {
            return Err(RecordingError::BadScale(scale));
        }
        Ok(Self {
            format,
            scale,
            pending: Vec::new(),
            columns: vec![Vec::new(); axes],
            rows: 0,
            bytes: 0,
        })
    }

    fn row_bytes(&self) -> usize {
        self.format.value_bytes() * self.columns.len()
    }

    /// Decodes every complete row; a partial row waits for the next chunk.
    pub fn feed(&mut self, mut chunk: &[u8]) -> Result<(), RecordingError> {
        self.bytes += chunk.len() as u64;
        let row_bytes = self.row_bytes();
        if !self.pending.is_empty() {
            let need = row_bytes - self.pending.len();
            let take = need.min(chunk.len());
            self.pending.extend_from_slice(&chunk[..take]);
            chunk = &chunk[take..];
            if self.pending.len() < row_bytes {
                return Ok(());
            }
            let row = std::mem::take(&mut self.pending);
            self.take_row(&row)?;
        }
        let whole = chunk.len() / row_bytes * row_bytes;
        for row in chunk[..whole].chunks_exact(row_bytes) {
            self.take_row(row)?;
        }
        self.pending.extend_from_slice(&chunk[whole..]);
        Ok(())
    }

    fn take_row(&mut self, row: &[u8]) -> Result<(), RecordingError> {
        let width = self.format.value_bytes();
        for (axis, bytes) in row.chunks_exact(width).enumerate() {
            let value = self.format.decode(bytes) * self.scale;
            if !value.is_finite() {
                return Err(RecordingError::BinaryNotFinite {
                    row: self.rows + 1,
                    axis: axis_name(axis),
                });
            }
            self.columns[axis].push(value);
        }
        self.rows += 1;
        Ok(())
    }

    pub fn finish(self) -> Result<Table, RecordingError> {
        if !self.pending.is_empty() {
            return Err(RecordingError::Truncated {
                bytes: self.bytes,
                row_bytes: self.row_bytes(),
                axes: self.columns.len(),
                format: self.format.as_str(),
            });
        }
        if self.rows == 0 {
            return Err(RecordingError::Empty);
        }
        Ok(Table {
            names: (0..self.columns.len()).map(axis_name).collect(),
            columns: self.columns,
            time: None,
            time_origin_s: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_split_across_chunks() {
        let values: Vec<f64> = (0..12).map(|i| i as f64 * 0.25 - 1.0).collect();
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        for chunk in [1, 5, 8, 24, 1000] {
            let mut p = BinaryParser::new(BinaryFormat::F64le, 3, 2.0).unwrap();
            for c in bytes.chunks(chunk) {
                p.feed(c).unwrap();
            }
            let t = p.finish().unwrap();
            assert_eq!(t.names, vec!["x", "y", "z"]);
            assert_eq!(t.columns[1], vec![-1.5, 0.0, 1.5, 3.0]);
        }
    }

    #[test]
    fn truncation_nan_and_bad_parameters() {
        let mut p = BinaryParser::new(BinaryFormat::I32le, 2, 1.0).unwrap();
        p.feed(&[0u8; 12]).unwrap();
        let err = p.finish().unwrap_err();
        assert!(err.to_string().contains("12 bytes"), "{err}");
        let mut p = BinaryParser::new(BinaryFormat::F32le, 1, 1.0).unwrap();
        let err = p.feed(&f32::NAN.to_le_bytes()).unwrap_err();
        assert_eq!(
            err.to_string(),
            "row 1, axis x: the value is not finite (NaN or infinity)"
        );
        assert!(BinaryParser::new(BinaryFormat::F64le, 0, 1.0).is_err());
        assert!(BinaryParser::new(BinaryFormat::F64le, 1, 0.0).is_err());
        assert!(BinaryParser::new(BinaryFormat::F64le, 1, f64::NAN).is_err());
    }
}
