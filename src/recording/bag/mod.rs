//! ROS bags as recordings: the `sensor_msgs/Imu` messages of one topic of a
//! ROS 1 bag or a ROS 2 bag in MCAP storage, read as a [`Table`] whose time
//! column is the header stamps (so the rate, the start, gaps and jitter
//! come from the messages, as from a CSV's time column; unset stamps give
//! way to the times the messages were recorded) and whose axes are
//! `angular_velocity` x, y, z as gx, gy, gz, in rad/s.
//!
//! [`BagParser`] is push-based like the sample parsers: the same code reads
//! a file in chunks and an HTTP body as it streams in, one record at a
//! time, so memory grows with the samples kept, not with the bag.

mod imu;
mod mcap;
mod messages;
mod ros1;

pub use imu::{IMU_AXES, ImuSample};
pub use messages::{ROS1_IMU, ROS2_IMU};

use super::{RecordingError, Table};
use imu::ImuTopics;

/// The two bag formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BagFormat {
    /// ROS 2 (or ROS 1) messages in MCAP storage.
    Mcap,
    /// A ROS 1 bag, format 2.0.
    Ros1,
}

enum Decoder {
    Mcap(Box<mcap::McapDecoder>),
    Ros1(ros1::Ros1Decoder),
}

/// Reads the IMU messages of one topic from a bag fed in chunks.
pub struct BagParser {
    decoder: Decoder,
    imu: ImuTopics,
    scale: f64,
}

impl std::fmt::Debug for BagParser {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BagParser")
            .field("messages", &self.imu.count())
            .finish_non_exhaustive()
    }
}

impl BagParser {
    /// `topic`: the IMU topic to read; `None` reads the bag's only one.
    /// The rates are multiplied by `scale`.
    pub fn new(
        format: BagFormat,
        topic: Option<String>,
        scale: f64,
    ) -> Result<Self, RecordingError> {
        if !scale.is_finite() || scale == 0.0 {
            return Err(RecordingError::BadScale(scale));
        }
        Ok(BagParser {
            decoder: match format {
                BagFormat::Mcap => Decoder::Mcap(Box::new(mcap::McapDecoder::new())),
                BagFormat::Ros1 => Decoder::Ros1(ros1::Ros1Decoder::new()),
            },
            imu: ImuTopics::new(topic),
            scale,
        })
    }

    pub fn feed(&mut self, chunk: &[u8]) -> Result<(), RecordingError> {
        match &mut self.decoder {
            Decoder::Mcap(d) => d.feed(chunk, &mut self.imu),
            Decoder::Ros1(d) => d.feed(chunk, &mut self.imu),
        }
    }

    pub fn finish(mut self) -> Result<Table, RecordingError> {
        match self.decoder {
            Decoder::Mcap(d) => d.finish(&mut self.imu)?,
            Decoder::Ros1(d) => d.finish()?,
        }
        let mut table = self.imu.finish()?;
        if self.scale != 1.0 {
            for v in table.columns.iter_mut().flatten() {
                *v *= self.scale;
            }
        }
        Ok(table)
    }
}
