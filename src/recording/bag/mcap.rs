//! ROS 2 bags in MCAP storage, read push-style through the `mcap` crate's
//! sans-io [`LinearReader`]: bytes go in as they arrive (a file's chunks, an
//! HTTP body), records come out, and compressed chunks (zstd, lz4) are
//! decompressed one at a time. Memory holds one chunk, never the bag.
//!
//! The channels of `sensor_msgs/msg/Imu` (CDR) and of ROS 1's
//! `sensor_msgs/Imu` (an MCAP file may carry either) are read, in file
//! order; their topics go to [`ImuTopics`].

use std::collections::HashMap;

use mcap::records::Record;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader};

use super::super::RecordingError;
use super::imu::{ImuTopics, Recorded};
use super::messages::Encoding;

/// A channel whose messages are read, with their encoding.
type Reading = HashMap<u16, (String, Encoding)>;

pub struct McapDecoder {
    reader: LinearReader,
    /// The bytes the reader asked for and did not get yet.
    wants: Option<usize>,
    /// Schema names by id.
    schemas: HashMap<u16, String>,
    reading: Reading,
    /// The footer and end magic were read.
    done: bool,
}

impl McapDecoder {
    pub fn new() -> Self {
        McapDecoder {
            reader: LinearReader::new(),
            wants: None,
            schemas: HashMap::new(),
            reading: HashMap::new(),
            done: false,
        }
    }

    pub fn feed(&mut self, mut bytes: &[u8], imu: &mut ImuTopics) -> Result<(), RecordingError> {
        loop {
            if self.done {
                return Ok(());
            }
            if let Some(need) = self.wants {
                if bytes.is_empty() {
                    return Ok(());
                }
                let n = need.min(bytes.len());
                self.reader.insert(n).copy_from_slice(&bytes[..n]);
                self.reader.notify_read(n);
                bytes = &bytes[n..];
                self.wants = None;
            }
            self.step(imu)?;
        }
    }

    /// Reads the records the bytes given so far complete.
    fn step(&mut self, imu: &mut ImuTopics) -> Result<(), RecordingError> {
        match self.reader.next_event() {
            None => self.done = true,
            Some(Err(e)) => return Err(mcap_error(e)),
            Some(Ok(LinearReadEvent::ReadRequest(need))) => self.wants = Some(need),
            Some(Ok(LinearReadEvent::Record { opcode, data })) => {
                let record = mcap::parse_record(opcode, data).map_err(mcap_error)?;
                on_record(record, &mut self.schemas, &mut self.reading, imu)?;
            }
        }
        Ok(())
    }

    /// The end of the bytes: the reader must have seen the footer.
    pub fn finish(mut self, imu: &mut ImuTopics) -> Result<(), RecordingError> {
        while !self.done {
            if self.wants.take().is_some() {
                // Nothing more will come: end of file.
                self.reader.notify_read(0);
            }
            self.step(imu).map_err(|e| match e {
                RecordingError::Bag(why) => RecordingError::Bag(format!(
                    "{why} (the bag ends before its footer; if the recorder was stopped \
                     abruptly, `ros2 bag reindex` repairs it)"
                )),
                other => other,
            })?;
        }
        Ok(())
    }
}

fn mcap_error(e: mcap::McapError) -> RecordingError {
    RecordingError::Bag(format!("MCAP: {e}"))
}

fn on_record(
    record: Record<'_>,
    schemas: &mut HashMap<u16, String>,
    reading: &mut Reading,
    imu: &mut ImuTopics,
) -> Result<(), RecordingError> {
    match record {
        Record::Schema { header, .. } => {
            schemas.insert(header.id, header.name);
        }
        Record::Channel(c) => {
            let schema = schemas.get(&c.schema_id).map_or("", String::as_str);
            if let Some(encoding) = Encoding::of_imu(schema, &c.message_encoding)
                && imu.admit(&c.topic)
            {
                reading.insert(c.id, (c.topic, encoding));
            } else {
                reading.remove(&c.id);
            }
        }
        Record::Message { header, data } => {
            if let Some((topic, encoding)) = reading.get(&header.channel_id) {
                let sample = encoding.decode(&data).map_err(|why| {
                    RecordingError::Bag(format!(
                        "message {} of topic {topic} is not an IMU message: {why}",
                        imu.count() + 1
                    ))
                })?;
                imu.push(Recorded {
                    sample,
                    recorded_ns: i64::try_from(header.log_time).unwrap_or(i64::MAX),
                });
            }
        }
        _ => {}
    }
    Ok(())
}
