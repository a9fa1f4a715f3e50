//! `sensor_msgs/Imu` decoded from its two wire formats up to the field read:
//! the header stamp and `angular_velocity`, in rad/s as REP 103 and the
//! message definition fix them. Both encodings are sequential, so the rest
//! of a message need not be decoded.
//!
//! - ROS 2 (`sensor_msgs/msg/Imu`) is OMG CDR, little or big endian, with
//!   its encapsulation header; `builtin_interfaces/Time` has an `int32`
//!   second.
//! - ROS 1 (`sensor_msgs/Imu`) is the ROS 1 serialization: little endian,
//!   packed, a `uint32 seq` first in the header and a `uint32` second.

use serde::Deserialize;

use super::imu::ImuSample;

/// The ROS 2 message type read.
pub const ROS2_IMU: &str = "sensor_msgs/msg/Imu";
/// The ROS 1 message type read.
pub const ROS1_IMU: &str = "sensor_msgs/Imu";

/// How a channel's messages are encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    Cdr,
    Ros1,
}

impl Encoding {
    /// The encoding of an IMU channel with this schema name and message
    /// encoding (an MCAP channel may carry either); `None` for anything
    /// else.
    pub fn of_imu(schema: &str, message_encoding: &str) -> Option<Encoding> {
        match (schema, message_encoding) {
            (ROS2_IMU, "cdr") => Some(Encoding::Cdr),
            (ROS1_IMU, "ros1") => Some(Encoding::Ros1),
            _ => None,
        }
    }

    pub fn decode(self, data: &[u8]) -> Result<ImuSample, String> {
        match self {
            Encoding::Cdr => cdr_imu(data),
            Encoding::Ros1 => ros1_imu(data),
        }
    }
}

#[derive(Deserialize)]
struct Time {
    sec: i32,
    nanosec: u32,
}

#[derive(Deserialize)]
struct Header {
    stamp: Time,
    /// A CDR string is a length and bytes, as a byte sequence is: read so,
    /// a frame id that is not UTF-8 does not matter.
    _frame_id: Vec<u8>,
}

#[derive(Deserialize)]
struct Vector3 {
    x: f64,
    y: f64,
    z: f64,
}

#[derive(Deserialize)]
struct ImuPrefix {
    header: Header,
    _orientation: [f64; 4],
    _orientation_covariance: [f64; 9],
    angular_velocity: Vector3,
}

fn cdr_imu(data: &[u8]) -> Result<ImuSample, String> {
    let imu: ImuPrefix = cdr::deserialize(data).map_err(|e| e.to_string())?;
    let s = imu.header.stamp;
    let w = imu.angular_velocity;
    Ok(ImuSample {
        stamp_ns: i64::from(s.sec) * 1_000_000_000 + i64::from(s.nanosec),
        angular_velocity: [w.x, w.y, w.z],
    })
}

/// Bytes of `orientation` and `orientation_covariance`: 13 float64.
const ORIENTATION_BYTES: usize = 13 * 8;

fn ros1_imu(data: &[u8]) -> Result<ImuSample, String> {
    let short = || format!("{} bytes is too short for a {ROS1_IMU}", data.len());
    let u32_at = |at: usize| {
        data.get(at..at + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .ok_or_else(short)
    };
    // header: seq, stamp.secs, stamp.nsecs, frame_id (length, bytes)
    let (sec, nsec, frame_len) = (u32_at(4)?, u32_at(8)?, u32_at(12)? as usize);
    let w_at = 16usize
        .checked_add(frame_len)
        .and_then(|n| n.checked_add(ORIENTATION_BYTES))
        .ok_or_else(short)?;
    let f64_at = |at: usize| {
        data.get(at..at + 8)
            .map(|b| f64::from_le_bytes(b.try_into().unwrap_or_default()))
            .ok_or_else(short)
    };
    Ok(ImuSample {
        stamp_ns: i64::from(sec) * 1_000_000_000 + i64::from(nsec),
        angular_velocity: [f64_at(w_at)?, f64_at(w_at + 8)?, f64_at(w_at + 16)?],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ROS 1 `sensor_msgs/Imu` serialized by hand, field by field.
    fn ros1_message(sec: u32, nsec: u32, frame: &str, w: [f64; 3]) -> Vec<u8> {
        let mut m = Vec::new();
        m.extend_from_slice(&7u32.to_le_bytes());
        m.extend_from_slice(&sec.to_le_bytes());
        m.extend_from_slice(&nsec.to_le_bytes());
        m.extend_from_slice(&(frame.len() as u32).to_le_bytes());
        m.extend_from_slice(frame.as_bytes());
        for v in [0.0, 0.0, 0.0, 1.0].iter().chain(&[0.5; 9]) {
            m.extend_from_slice(&f64::to_le_bytes(*v));
        }
        for v in w.iter().chain(&[0.0; 9 + 3 + 9]) {
            m.extend_from_slice(&v.to_le_bytes());
        }
        m
    }

    #[test]
    fn a_ros1_message_gives_its_stamp_and_rate() {
        let m = ros1_message(1_767_225_600, 20_000_000, "imu_link", [0.1, -0.2, 0.3]);
        assert_eq!(
            Encoding::Ros1.decode(&m).unwrap(),
            ImuSample {
                stamp_ns: 1_767_225_600_020_000_000,
                angular_velocity: [0.1, -0.2, 0.3]
            }
        );
        let err = Encoding::Ros1.decode(&m[..150]).unwrap_err();
        assert!(err.contains("150 bytes is too short"), "{err}");
    }

    #[test]
    fn only_imu_schemas_in_their_own_encoding_are_read() {
        assert_eq!(Encoding::of_imu(ROS2_IMU, "cdr"), Some(Encoding::Cdr));
        assert_eq!(Encoding::of_imu(ROS1_IMU, "ros1"), Some(Encoding::Ros1));
        assert_eq!(Encoding::of_imu(ROS2_IMU, "json"), None);
        assert_eq!(Encoding::of_imu("std_msgs/msg/String", "cdr"), None);
    }
}
