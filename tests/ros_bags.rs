//! ROS 2 bags (MCAP storage) against the CSV of the same recording, both
//! written by scripts/reference/ros_fixtures.py with the Python rosbags
//! package: the same samples, time column and coefficients.

use std::process::Command;

use gyrocast::recording::{Format, RecordingError, parse_bytes, ros};
use serde_json::Value;

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/ros");

fn bag() -> Vec<u8> {
    std::fs::read(format!("{FIXTURES}/imu.mcap")).expect("fixture present")
}

#[test]
fn an_mcap_topic_reads_as_the_csv_of_its_messages() {
    let from_bag = ros::mcap_imu_table(&bag(), Some("/imu/data")).unwrap();
    let csv = std::fs::read(format!("{FIXTURES}/imu.csv")).unwrap();
    let from_csv = parse_bytes(Format::Csv, 1, 1.0, &csv).unwrap();
    assert_eq!(from_bag.names, from_csv.names);
    assert_eq!(from_bag.columns.len(), 3);
    assert_eq!(from_bag.columns[0].len(), 1200);
    // Every sample bit for bit, the stamps as exactly as the CSV's ns.
    assert_eq!(from_bag.columns, from_csv.columns);
    assert_eq!(from_bag.time, from_csv.time);
    assert_eq!(from_bag.time_origin_s, Some(1_767_225_600.0));
    assert_eq!(from_bag.time_origin_s, from_csv.time_origin_s);
}

#[test]
fn several_imu_topics_are_listed_and_an_unknown_one_is_named() {
    let bytes = bag();
    let all = ["/imu/data".to_string(), "/imu/raw".to_string()];
    assert_eq!(
        ros::mcap_imu_table(&bytes, None).unwrap_err(),
        RecordingError::ChooseTopic {
            given: None,
            topics: all.to_vec()
        }
    );
    let err = ros::mcap_imu_table(&bytes, Some("/status")).unwrap_err();
    assert!(
        err.to_string().contains("no IMU topic \"/status\""),
        "{err}"
    );
    assert!(err.to_string().contains("\"/imu/raw\""), "{err}");
    let raw = ros::mcap_imu_table(&bytes, Some("/imu/raw")).unwrap();
    assert_eq!(raw.columns[0].len(), 100);
    assert!(ros::mcap_imu_table(b"not a bag", None).is_err());
}

fn analyze(args: &[&str]) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_gyrocast"))
        .arg("analyze")
        .args(args)
        .args(["--frame-s", "10", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn the_bag_gives_the_coefficients_of_the_csv() {
    let bag = format!("{FIXTURES}/imu.mcap");
    let csv = format!("{FIXTURES}/imu.csv");
    let from_bag = analyze(&[&bag, "--topic", "/imu/data"]);
    let from_csv = analyze(&[&csv, "--input", "rate", "--unit", "rad/s"]);
    assert_eq!(from_bag["sample_rate_hz"], 50.0);
    assert_eq!(from_bag["timing"]["rate_source"], "time_column");
    assert_eq!(from_bag["timing"]["starts_at_unix_s"], 1_767_225_600.0);
    for (b, c) in from_bag["axes"]
        .as_array()
        .unwrap()
        .iter()
        .zip(from_csv["axes"].as_array().unwrap())
    {
        assert_eq!(b["name"], c["name"]);
        for term in ["Q", "N", "B", "K", "R"] {
            let (x, y) = (&b["coefficients"][term], &c["coefficients"][term]);
            match (x.as_f64(), y.as_f64()) {
                (Some(x), Some(y)) => assert!((x - y).abs() <= 1e-12 * y.abs(), "{term}"),
                _ => assert_eq!(x, y, "{term}"),
            }
        }
        assert_eq!(b["frames"], c["frames"]);
    }
    assert!(from_bag["axes"][0]["coefficients"]["N"].as_f64().unwrap() > 0.0);
}
