//! ROS bags against the CSV of the same recording, all written by
//! scripts/reference/ros_fixtures.py with the Python rosbags package: a
//! ROS 2 bag (MCAP), a ROS 1 bag (uncompressed, bz2 and lz4 chunks) and the
//! CSV must give the same samples, time column and coefficients.

use std::process::Command;

use gyrocast::recording::{ColumnChoice, Format, Parser, RecordingError, Table, parse_bytes};
use serde_json::Value;

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/ros");

fn fixture(name: &str) -> Vec<u8> {
    std::fs::read(format!("{FIXTURES}/{name}")).expect("fixture present")
}

/// The IMU table of `topic` in a bag fed in pieces of `piece` bytes.
fn read_bag(
    format: Format,
    bytes: &[u8],
    topic: Option<&str>,
    piece: usize,
) -> Result<Table, RecordingError> {
    let mut p = Parser::new(format, 1, 1.0, &ColumnChoice::default(), topic)?;
    for chunk in bytes.chunks(piece) {
        p.feed(chunk)?;
    }
    p.finish()
}

fn csv_table() -> Table {
    parse_bytes(Format::Csv, 1, 1.0, &fixture("imu.csv")).unwrap()
}

#[test]
fn a_bag_topic_reads_as_the_csv_of_its_messages() {
    let from_csv = csv_table();
    for (format, name) in [(Format::Mcap, "imu.mcap"), (Format::Bag, "imu.bag")] {
        let bytes = fixture(name);
        // Whole, and in pieces that cut every record somewhere.
        for piece in [bytes.len(), 1 << 16, 4093, 7] {
            let from_bag = read_bag(format, &bytes, Some("/imu/data"), piece).unwrap();
            assert_eq!(from_bag.names, from_csv.names, "{name}");
            assert_eq!(from_bag.columns[0].len(), 1200, "{name}");
            // Every sample bit for bit, the stamps as exactly as the CSV's ns.
            assert_eq!(from_bag.columns, from_csv.columns, "{name} in {piece}");
            assert_eq!(from_bag.time, from_csv.time, "{name}");
            assert_eq!(from_bag.time_origin_s, Some(1_767_225_600.0), "{name}");
        }
    }
}

/// The fixture's messages rewritten by the mcap crate's writer in the
/// layouts MCAP allows: chunks uncompressed, zstd or lz4, large or small;
/// no chunks; no summary or indexes. Every layout reads as the CSV.
#[test]
fn every_mcap_layout_reads_the_same() {
    let original = fixture("imu.mcap");
    let messages: Vec<mcap::Message> = mcap::MessageStream::new(&original)
        .unwrap()
        .map(Result::unwrap)
        .collect();
    let plain = mcap::WriteOptions::new().compression(None);
    let layouts = [
        ("zstd chunks", mcap::WriteOptions::new()),
        (
            "lz4 chunks of 4 KiB",
            mcap::WriteOptions::new()
                .compression(Some(mcap::Compression::Lz4))
                .chunk_size(Some(4096)),
        ),
        ("uncompressed chunks", plain.clone()),
        ("no chunks", plain.clone().use_chunks(false)),
        (
            "no summary, no indexes",
            plain
                .emit_summary_records(false)
                .emit_message_indexes(false)
                .emit_chunk_indexes(false)
                .emit_statistics(false),
        ),
    ];
    let from_csv = csv_table();
    for (name, options) in layouts {
        let mut w = options.create(std::io::Cursor::new(Vec::new())).unwrap();
        for m in &messages {
            w.write(m).unwrap();
        }
        w.finish().unwrap();
        let bytes = w.into_inner().into_inner();
        for piece in [bytes.len(), 1000] {
            let t = read_bag(Format::Mcap, &bytes, Some("/imu/data"), piece).unwrap();
            assert_eq!(t.columns, from_csv.columns, "{name}");
            assert_eq!(t.time, from_csv.time, "{name}");
        }
    }
}

#[test]
fn compressed_ros1_chunks_read_as_uncompressed_ones() {
    let plain = read_bag(Format::Bag, &fixture("imu.bag"), Some("/imu/raw"), 1 << 20).unwrap();
    assert_eq!(plain.columns[0].len(), 100);
    for name in ["imu_bz2.bag", "imu_lz4.bag"] {
        // The only IMU topic is read without --topic.
        let t = read_bag(Format::Bag, &fixture(name), None, 1000).unwrap();
        assert_eq!(t.columns, plain.columns, "{name}");
        assert_eq!(t.time, plain.time, "{name}");
    }
}

#[test]
fn unset_stamps_give_way_to_the_times_the_messages_were_recorded() {
    let stamped = read_bag(Format::Bag, &fixture("imu.bag"), Some("/imu/raw"), 1 << 20).unwrap();
    for (format, name) in [
        (Format::Bag, "unstamped.bag"),
        (Format::Mcap, "unstamped.mcap"),
    ] {
        let t = read_bag(format, &fixture(name), None, 1 << 12).unwrap();
        assert_eq!(t.columns, stamped.columns, "{name}");
        assert_eq!(t.time, stamped.time, "{name}");
        assert_eq!(t.time_origin_s, Some(1_767_225_600.0), "{name}");
    }
}

#[test]
fn several_imu_topics_are_listed_and_an_unknown_one_is_named() {
    let all = vec!["/imu/data".to_string(), "/imu/raw".to_string()];
    for (format, name) in [(Format::Mcap, "imu.mcap"), (Format::Bag, "imu.bag")] {
        let bytes = fixture(name);
        assert_eq!(
            read_bag(format, &bytes, None, 1 << 16).unwrap_err(),
            RecordingError::ChooseTopic {
                given: None,
                topics: all.clone()
            },
            "{name}"
        );
        let err = read_bag(format, &bytes, Some("/status"), 1 << 16).unwrap_err();
        let text = err.to_string();
        assert!(text.contains("no IMU topic \"/status\""), "{text}");
        assert!(text.contains("\"/imu/raw\""), "{text}");
        assert!(text.contains("--topic"), "{text}");
        let raw = read_bag(format, &bytes, Some("/imu/raw"), 1 << 16).unwrap();
        assert_eq!(raw.columns[0].len(), 100);
    }
}

#[test]
fn broken_bags_are_refused_with_where_and_why() {
    for format in [Format::Mcap, Format::Bag] {
        let err = read_bag(format, b"not a bag at all, just text", None, 5).unwrap_err();
        assert!(matches!(err, RecordingError::Bag(_)), "{err}");
    }
    let ros1 = fixture("imu.bag");
    let err = read_bag(Format::Bag, &ros1[..ros1.len() - 100], None, 1 << 16)
        .unwrap_err()
        .to_string();
    assert!(err.contains("cut short"), "{err}");
    let mcap = fixture("imu.mcap");
    let err = read_bag(Format::Mcap, &mcap[..mcap.len() / 2], None, 1 << 16)
        .unwrap_err()
        .to_string();
    assert!(err.contains("ends before its footer"), "{err}");
    // A chunk whose compression is unknown names it and its byte.
    let mut bad = ros1.clone();
    let at = find(&bad, b"compression=none").unwrap();
    bad[at + 12..at + 16].copy_from_slice(b"zzzz");
    let err = read_bag(Format::Bag, &bad, Some("/imu/data"), 1 << 16)
        .unwrap_err()
        .to_string();
    assert!(err.contains("\"zzzz\" is not none, bz2 or lz4"), "{err}");
    assert!(
        err.contains(&format!("record at byte {}", at - 4 - 4 - 8)),
        "{err}"
    );
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

#[test]
fn columns_and_topics_are_refused_where_they_mean_nothing() {
    let columns = ColumnChoice {
        time: None,
        axes: Some(vec!["gx".into()]),
    };
    assert_eq!(
        Parser::new(Format::Bag, 1, 1.0, &columns, None).unwrap_err(),
        RecordingError::ColumnsOfBag
    );
    assert_eq!(
        Parser::new(Format::Csv, 1, 1.0, &ColumnChoice::default(), Some("/imu")).unwrap_err(),
        RecordingError::TopicNeedsBag {
            format: Format::Csv
        }
    );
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
fn both_bags_give_the_coefficients_of_the_csv() {
    let csv = format!("{FIXTURES}/imu.csv");
    let from_csv = analyze(&[&csv, "--input", "rate", "--unit", "rad/s"]);
    for name in ["imu.mcap", "imu.bag"] {
        let bag = format!("{FIXTURES}/{name}");
        let from_bag = analyze(&[&bag, "--topic", "/imu/data"]);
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
                    (Some(x), Some(y)) => {
                        assert!((x - y).abs() <= 1e-12 * y.abs(), "{name} {term}")
                    }
                    _ => assert_eq!(x, y, "{name} {term}"),
                }
            }
            assert_eq!(b["frames"], c["frames"], "{name}");
        }
        assert!(from_bag["axes"][0]["coefficients"]["N"].as_f64().unwrap() > 0.0);
    }
}
