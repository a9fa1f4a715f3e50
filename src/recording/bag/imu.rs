//! The IMU messages of one topic, gathered as a bag streams past: which
//! topic is read (the one asked for, or the bag's only IMU topic), every IMU
//! topic seen (for the error that lists them), and the samples, turned into
//! a [`Table`] at the end.
//!
//! The time column is the messages' header stamps; a driver that leaves
//! them unset (all zero) gets the time each message was recorded instead.
//!
//! A bag is read once, front to back, so the topic is settled as the
//! channels appear: without `--topic`, the first IMU topic is read until a
//! second one shows up, which drops what was gathered (the bag must then
//! say which) and leaves only the listing of topics to do.

use std::collections::BTreeSet;

use super::super::{RecordingError, Table};

/// The axes of a table read from IMU messages: `angular_velocity` x, y, z.
pub const IMU_AXES: [&str; 3] = ["gx", "gy", "gz"];

/// One IMU message: its header stamp and its angular velocity, rad/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample {
    pub stamp_ns: i64,
    pub angular_velocity: [f64; 3],
}

/// An IMU message as a bag holds it: the sample, and when the recorder
/// wrote it (ns since the Unix epoch).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Recorded {
    pub sample: ImuSample,
    pub recorded_ns: i64,
}

/// The topic choice and the samples of the chosen topic.
#[derive(Debug, Default)]
pub struct ImuTopics {
    wanted: Option<String>,
    /// Every IMU topic announced so far.
    seen: BTreeSet<String>,
    /// The topic whose messages are kept.
    reading: Option<String>,
    /// Without `wanted`: a second IMU topic appeared.
    several: bool,
    stamps_ns: Vec<i64>,
    recorded_ns: Vec<i64>,
    columns: [Vec<f64>; 3],
}

impl ImuTopics {
    pub fn new(wanted: Option<String>) -> Self {
        ImuTopics {
            reading: wanted.clone(),
            wanted,
            ..ImuTopics::default()
        }
    }

    /// An IMU channel (ROS 2) or connection (ROS 1) of `topic` appeared;
    /// returns whether its messages are to be read.
    pub fn admit(&mut self, topic: &str) -> bool {
        self.seen.insert(topic.to_string());
        if self.wanted.is_none() && !self.several {
            match &self.reading {
                None => self.reading = Some(topic.to_string()),
                Some(t) if t != topic => {
                    self.several = true;
                    self.reading = None;
                    self.stamps_ns = Vec::new();
                    self.recorded_ns = Vec::new();
                    self.columns = Default::default();
                }
                Some(_) => {}
            }
        }
        self.reading.as_deref() == Some(topic)
    }

    /// Messages read so far, for error messages.
    pub fn count(&self) -> usize {
        self.stamps_ns.len()
    }

    /// Keeps a message of the topic read (none once the choice is open).
    pub fn push(
        &mut self,
        Recorded {
            sample,
            recorded_ns,
        }: Recorded,
    ) {
        if self.reading.is_none() {
            return;
        }
        self.stamps_ns.push(sample.stamp_ns);
        self.recorded_ns.push(recorded_ns);
        for (column, value) in self.columns.iter_mut().zip(sample.angular_velocity) {
            column.push(value);
        }
    }

    /// The samples of the chosen topic, with the header stamps as the time
    /// column (differences of integer nanoseconds, as a CSV time column in
    /// ns) and the first stamp as its origin.
    pub fn finish(self) -> Result<Table, RecordingError> {
        let choose = |given: Option<String>, seen: BTreeSet<String>| {
            if seen.is_empty() {
                RecordingError::NoImuTopic
            } else {
                RecordingError::ChooseTopic {
                    given,
                    topics: seen.into_iter().collect(),
                }
            }
        };
        match (&self.wanted, &self.reading) {
            (_, None) => return Err(choose(None, self.seen)),
            (Some(t), _) if !self.seen.contains(t) => {
                return Err(choose(self.wanted.clone(), self.seen));
            }
            _ => {}
        }
        let unstamped = self.stamps_ns.iter().all(|&ns| ns == 0);
        let stamps = if unstamped {
            self.recorded_ns
        } else {
            self.stamps_ns
        };
        let first = stamps.first().copied().unwrap_or(0);
        let time = stamps
            .iter()
            .map(|&ns| (i128::from(ns) - i128::from(first)) as f64 * 1e-9)
            .collect();
        Ok(Table {
            names: IMU_AXES.iter().map(|s| s.to_string()).collect(),
            columns: self.columns.into(),
            time: Some(time),
            time_origin_s: (!stamps.is_empty()).then_some(first as f64 * 1e-9),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(stamp_ns: i64) -> Recorded {
        Recorded {
            sample: ImuSample {
                stamp_ns,
                angular_velocity: [1.0, 2.0, 3.0],
            },
            recorded_ns: stamp_ns + 5_000_000,
        }
    }

    #[test]
    fn the_only_imu_topic_is_read() {
        let mut t = ImuTopics::new(None);
        assert!(t.admit("/imu"));
        t.push(sample(1_000_000_000));
        t.push(sample(1_020_000_000));
        assert!(t.admit("/imu"), "a second connection of the same topic");
        let table = t.finish().unwrap();
        assert_eq!(table.time, Some(vec![0.0, 0.02]));
        assert_eq!(table.time_origin_s, Some(1.0));
        assert_eq!(table.columns[2], vec![3.0, 3.0]);
    }

    #[test]
    fn unset_stamps_give_way_to_the_recording_times() {
        let mut t = ImuTopics::new(None);
        assert!(t.admit("/imu"));
        for recorded_ns in [7_000_000_000, 7_010_000_000, 7_020_000_000] {
            t.push(Recorded {
                sample: ImuSample {
                    stamp_ns: 0,
                    angular_velocity: [0.0; 3],
                },
                recorded_ns,
            });
        }
        let table = t.finish().unwrap();
        assert_eq!(table.time, Some(vec![0.0, 0.01, 0.02]));
        assert_eq!(table.time_origin_s, Some(7.0));
    }

    #[test]
    fn a_second_topic_without_a_choice_lists_both() {
        let mut t = ImuTopics::new(None);
        assert!(t.admit("/b"));
        t.push(sample(0));
        assert!(!t.admit("/a"));
        assert!(!t.admit("/b"), "nothing is read once the choice is open");
        assert_eq!(
            t.finish().unwrap_err(),
            RecordingError::ChooseTopic {
                given: None,
                topics: vec!["/a".into(), "/b".into()]
            }
        );
    }

    #[test]
    fn a_wanted_topic_absent_is_named_and_none_at_all_is_said() {
        let mut t = ImuTopics::new(Some("/x".into()));
        assert!(!t.admit("/imu"));
        assert_eq!(
            t.finish().unwrap_err(),
            RecordingError::ChooseTopic {
                given: Some("/x".into()),
                topics: vec!["/imu".into()]
            }
        );
        assert_eq!(
            ImuTopics::new(None).finish().unwrap_err(),
            RecordingError::NoImuTopic
        );
    }
}
