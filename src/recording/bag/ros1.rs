//! ROS 1 bags (format 2.0), read push-style: bytes go in as they arrive,
//! whole records come out, and each chunk (uncompressed, bz2 or lz4) is
//! decompressed on its own. Memory holds one record, never the bag.
//!
//! The `rosbag` crate reads only from a memory map of a file, which keeps
//! every page of the bag resident as it goes and cannot read an HTTP body;
//! the format is small enough to read here. Its layout
//! (<http://wiki.ros.org/Bags/Format/2.0>): the line `#ROSBAG V2.0`, then
//! records of `header_len: u32, header, data_len: u32, data`, where a
//! header is fields `len: u32, name=value` and the field `op` says what the
//! record is. Connections and messages sit in chunk records; the index
//! records after the chunks repeat the connections and are not needed.

use std::collections::HashMap;
use std::io::Read;

use super::super::RecordingError;
use super::imu::{ImuTopics, Recorded};
use super::messages::{Encoding, ROS1_IMU};

const MAGIC: &[u8] = b"#ROSBAG V2.0\n";

/// The largest header or data of one record: a chunk is 768 KiB by
/// default, and a larger one is a corrupt length, not a bag.
const MAX_RECORD_BYTES: usize = 1 << 30;

mod op {
    pub const MESSAGE: u8 = 0x02;
    pub const CHUNK: u8 = 0x05;
    pub const CONNECTION: u8 = 0x07;
}

pub struct Ros1Decoder {
    /// Bytes not yet read as a whole record.
    pending: Vec<u8>,
    /// Offset in the bag of `pending[0]`.
    offset: u64,
    magic_read: bool,
    /// The topic of each connection whose messages are read.
    reading: HashMap<u32, String>,
    /// A chunk's records, decompressed.
    scratch: Vec<u8>,
}

/// A header field: its name and value.
type Field<'a> = (&'a [u8], &'a [u8]);

/// A record's header fields and its data.
struct Raw<'a> {
    fields: Vec<Field<'a>>,
    data: &'a [u8],
}

impl Raw<'_> {
    fn field(&self, name: &str) -> Option<&[u8]> {
        self.fields
            .iter()
            .find(|(n, _)| *n == name.as_bytes())
            .map(|(_, v)| *v)
    }
}

impl Ros1Decoder {
    pub fn new() -> Self {
        Ros1Decoder {
            pending: Vec::new(),
            offset: 0,
            magic_read: false,
            reading: HashMap::new(),
            scratch: Vec::new(),
        }
    }

    pub fn feed(&mut self, bytes: &[u8], imu: &mut ImuTopics) -> Result<(), RecordingError> {
        self.pending.extend_from_slice(bytes);
        let mut at = 0;
        if !self.magic_read {
            if self.pending.len() < MAGIC.len() {
                return self.not_a_bag_yet();
            }
            if !self.pending.starts_with(MAGIC) {
                return Err(not_a_bag());
            }
            self.magic_read = true;
            at = MAGIC.len();
        }
        let mut pending = std::mem::take(&mut self.pending);
        let result = loop {
            match record_at(&pending, at) {
                Ok(None) => break Ok(()),
                Err(why) => break Err(self.error_at(at, &why)),
                Ok(Some((raw, len))) => {
                    if let Err(why) = self.on_record(&raw, imu) {
                        break Err(self.error_at(at, &why));
                    }
                    at += len;
                }
            }
        };
        pending.drain(..at);
        self.offset += at as u64;
        self.pending = pending;
        result
    }

    /// Too few bytes to tell: only what is there must match.
    fn not_a_bag_yet(&self) -> Result<(), RecordingError> {
        if MAGIC.starts_with(&self.pending) {
            Ok(())
        } else {
            Err(not_a_bag())
        }
    }

    pub fn finish(self) -> Result<(), RecordingError> {
        if !self.magic_read {
            return Err(not_a_bag());
        }
        if !self.pending.is_empty() {
            return Err(RecordingError::Bag(format!(
                "ROS 1 bag: the last record, at byte {}, is cut short ({} bytes of it)",
                self.offset,
                self.pending.len()
            )));
        }
        Ok(())
    }

    fn error_at(&self, at: usize, why: &str) -> RecordingError {
        RecordingError::Bag(format!(
            "ROS 1 bag: record at byte {}: {why}",
            self.offset + at as u64
        ))
    }

    fn on_record(&mut self, raw: &Raw<'_>, imu: &mut ImuTopics) -> Result<(), String> {
        if op_of(raw)? != op::CHUNK {
            return on_chunk_record(raw, &mut self.reading, imu);
        }
        let compression = raw
            .field("compression")
            .ok_or("a chunk without compression")?;
        let size = u32_field(raw, "size")? as usize;
        let records: &[u8] = match compression {
            b"none" => raw.data,
            b"bz2" | b"lz4" => {
                self.scratch.clear();
                self.scratch.reserve(size);
                let read = if compression == b"bz2" {
                    bzip2::read::BzDecoder::new(raw.data).read_to_end(&mut self.scratch)
                } else {
                    lz4::Decoder::new(raw.data).and_then(|mut d| d.read_to_end(&mut self.scratch))
                };
                read.map_err(|e| {
                    format!(
                        "its {} chunk does not decompress: {e}",
                        String::from_utf8_lossy(compression)
                    )
                })?;
                &self.scratch
            }
            other => {
                return Err(format!(
                    "chunk compression {:?} is not none, bz2 or lz4",
                    String::from_utf8_lossy(other)
                ));
            }
        };
        let mut at = 0;
        while at < records.len() {
            let (inner, len) = record_at(records, at)?
                .ok_or_else(|| format!("the chunk's record at byte {at} is cut short"))?;
            on_chunk_record(&inner, &mut self.reading, imu)
                .map_err(|why| format!("the chunk's record at byte {at}: {why}"))?;
            at += len;
        }
        Ok(())
    }
}

/// A connection or message record (in a chunk or, in old bags, outside);
/// anything else is skipped.
fn on_chunk_record(
    raw: &Raw<'_>,
    reading: &mut HashMap<u32, String>,
    imu: &mut ImuTopics,
) -> Result<(), String> {
    match op_of(raw)? {
        op::CONNECTION => {
            let conn = u32_field(raw, "conn")?;
            let topic = String::from_utf8_lossy(raw.field("topic").ok_or("no topic field")?);
            // The connection header, in the data, has the type.
            let header = Raw {
                fields: fields(raw.data)?,
                data: &[],
            };
            if header.field("type") == Some(ROS1_IMU.as_bytes()) && imu.admit(&topic) {
                reading.insert(conn, topic.into_owned());
            }
        }
        op::MESSAGE => {
            let conn = u32_field(raw, "conn")?;
            if let Some(topic) = reading.get(&conn) {
                let sample = Encoding::Ros1.decode(raw.data).map_err(|why| {
                    format!(
                        "message {} of topic {topic} is not a {ROS1_IMU}: {why}",
                        imu.count() + 1
                    )
                })?;
                let time = raw
                    .field("time")
                    .filter(|v| v.len() == 8)
                    .ok_or("no 8-byte time field")?;
                let (sec, nsec) = (u32_le(time, 0), u32_le(time, 4));
                imu.push(Recorded {
                    sample,
                    recorded_ns: i64::from(sec.unwrap_or(0)) * 1_000_000_000
                        + i64::from(nsec.unwrap_or(0)),
                });
            }
        }
        _ => {}
    }
    Ok(())
}

fn not_a_bag() -> RecordingError {
    RecordingError::Bag("not a ROS 1 bag: it does not start with \"#ROSBAG V2.0\"".into())
}

fn u32_le(b: &[u8], at: usize) -> Option<u32> {
    b.get(at..at.checked_add(4)?)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// The record starting at `at`, with its length; `None` when the bytes do
/// not hold all of it yet.
fn record_at(b: &[u8], at: usize) -> Result<Option<(Raw<'_>, usize)>, String> {
    let Some(header_len) = u32_le(b, at) else {
        return Ok(None);
    };
    let header_len = checked_len(header_len, "header")?;
    let data_len_at = at + 4 + header_len;
    let Some(data_len) = u32_le(b, data_len_at) else {
        return Ok(None);
    };
    let data_len = checked_len(data_len, "data")?;
    let end = data_len_at + 4 + data_len;
    if b.len() < end {
        return Ok(None);
    }
    let raw = Raw {
        fields: fields(&b[at + 4..data_len_at])?,
        data: &b[data_len_at + 4..end],
    };
    Ok(Some((raw, end - at)))
}

fn checked_len(len: u32, what: &str) -> Result<usize, String> {
    let len = len as usize;
    if len > MAX_RECORD_BYTES {
        return Err(format!(
            "its {what} length {len} is over {MAX_RECORD_BYTES} bytes: not a bag, or a corrupt one"
        ));
    }
    Ok(len)
}

/// The `name=value` fields of a record header.
fn fields(mut b: &[u8]) -> Result<Vec<Field<'_>>, String> {
    let mut out = Vec::new();
    while !b.is_empty() {
        let len = u32_le(b, 0).ok_or("a header field's length is cut short")? as usize;
        let field = b
            .get(4..4 + len)
            .ok_or("a header field runs past its header")?;
        let eq = field
            .iter()
            .position(|&c| c == b'=')
            .ok_or("a header field has no '='")?;
        out.push((&field[..eq], &field[eq + 1..]));
        b = &b[4 + len..];
    }
    Ok(out)
}

fn op_of(raw: &Raw<'_>) -> Result<u8, String> {
    match raw.field("op") {
        Some([op]) => Ok(*op),
        _ => Err("no one-byte op field".into()),
    }
}

fn u32_field(raw: &Raw<'_>, name: &str) -> Result<u32, String> {
    raw.field(name)
        .filter(|v| v.len() == 4)
        .and_then(|v| u32_le(v, 0))
        .ok_or_else(|| format!("no 4-byte {name} field"))
}
