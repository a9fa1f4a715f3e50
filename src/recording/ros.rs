//! Gyro samples out of ROS 2 bags in MCAP storage: the `sensor_msgs/msg/Imu`
//! messages of one topic, CDR-encoded (OMG CDR, little or big endian), read
//! as a [`Table`] with the header stamps as its time column (so the rate,
//! the start and any gaps come from the messages, as from a CSV's time
//! column) and `angular_velocity` x, y, z as axes gx, gy, gz, in rad/s as
//! REP 103 and the message definition fix them.
//!
//! The bag is read from a byte slice (a memory map, for the caller), one
//! message at a time: memory grows with the samples kept, not with the bag.

use std::collections::BTreeSet;

use serde::Deserialize;

use super::{RecordingError, Table};

/// The ROS 2 message type read.
pub const IMU_SCHEMA: &str = "sensor_msgs/msg/Imu";

/// The axes of a table read from IMU messages.
pub const IMU_AXES: [&str; 3] = ["gx", "gy", "gz"];

#[derive(Deserialize)]
struct Time {
    sec: i32,
    nanosec: u32,
}

#[derive(Deserialize)]
struct Header {
    stamp: Time,
    _frame_id: String,
}

#[derive(Deserialize)]
struct Vector3 {
    x: f64,
    y: f64,
    z: f64,
}

/// `sensor_msgs/msg/Imu` up to the field read (CDR is sequential, so the
/// rest of the message need not be decoded).
#[derive(Deserialize)]
struct ImuPrefix {
    header: Header,
    _orientation: [f64; 4],
    _orientation_covariance: [f64; 9],
    angular_velocity: Vector3,
}

/// The IMU topics of an MCAP file, from its summary or, without one, from
/// its channel records.
fn imu_topics(bytes: &[u8]) -> Result<BTreeSet<String>, RecordingError> {
    let mcap_err = |e: mcap::McapError| RecordingError::Bag(e.to_string());
    let is_imu = |c: &mcap::Channel| c.schema.as_ref().is_some_and(|s| s.name == IMU_SCHEMA);
    if let Some(summary) = mcap::Summary::read(bytes).map_err(mcap_err)? {
        return Ok(summary
            .channels
            .values()
            .filter(|c| is_imu(c))
            .map(|c| c.topic.clone())
            .collect());
    }
    let mut topics = BTreeSet::new();
    for message in mcap::MessageStream::new(bytes).map_err(mcap_err)? {
        let message = message.map_err(mcap_err)?;
        if is_imu(&message.channel) {
            topics.insert(message.channel.topic.clone());
        }
    }
    Ok(topics)
}

/// The `sensor_msgs/msg/Imu` messages of `topic` (or of the only IMU topic)
/// in an MCAP file, in file order.
pub fn mcap_imu_table(bytes: &[u8], topic: Option<&str>) -> Result<Table, RecordingError> {
    let topics = imu_topics(bytes)?;
    let chosen = match topic {
        Some(t) if topics.contains(t) => t.to_string(),
        _ if topics.is_empty() => return Err(RecordingError::NoImuTopic),
        None if topics.len() == 1 => topics.iter().next().cloned().unwrap_or_default(),
        given => {
            return Err(RecordingError::ChooseTopic {
                given: given.map(str::to_string),
                topics: topics.into_iter().collect(),
            });
        }
    };
    let mcap_err = |e: mcap::McapError| RecordingError::Bag(e.to_string());
    let mut stamps_ns: Vec<i128> = Vec::new();
    let mut columns: [Vec<f64>; 3] = Default::default();
    for message in mcap::MessageStream::new(bytes).map_err(mcap_err)? {
        let message = message.map_err(mcap_err)?;
        if message.channel.topic != chosen {
            continue;
        }
        if message.channel.message_encoding != "cdr" {
            return Err(RecordingError::Bag(format!(
                "topic {chosen} is encoded as {:?}, not cdr",
                message.channel.message_encoding
            )));
        }
        let imu: ImuPrefix = cdr::deserialize(&message.data).map_err(|e| {
            RecordingError::Bag(format!(
                "message {} of topic {chosen} is not a {IMU_SCHEMA}: {e}",
                stamps_ns.len() + 1
            ))
        })?;
        let stamp = imu.header.stamp;
        stamps_ns.push(i128::from(stamp.sec) * 1_000_000_000 + i128::from(stamp.nanosec));
        let w = imu.angular_velocity;
        for (column, value) in columns.iter_mut().zip([w.x, w.y, w.z]) {
            column.push(value);
        }
    }
    let first = stamps_ns.first().copied().unwrap_or(0);
    Ok(Table {
        names: IMU_AXES.iter().map(|s| s.to_string()).collect(),
        columns: columns.into(),
        // Differences of integer nanoseconds, as a CSV time column in ns.
        time: Some(
            stamps_ns
                .iter()
                .map(|&ns| (ns - first) as f64 * 1e-9)
                .collect(),
        ),
        time_origin_s: (!stamps_ns.is_empty()).then_some(first as f64 * 1e-9),
    })
}
