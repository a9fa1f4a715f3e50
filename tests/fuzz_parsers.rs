//! Property and fuzz tests of the recording parsers: arbitrary bytes,
//! arbitrary chunk boundaries, hostile headers (unicode, control
//! characters, CSV metacharacters) and oversized numbers never panic; every
//! failure is a one-line error that names its line, column or row; and the
//! chunking of a body never changes what it parses to.

use gyrocast::recording::{
    ColumnChoice, Format, InputKind, Parser, Recording, RecordingError, RecordingOptions, Table,
    Unit, parse_bytes,
};
use proptest::prelude::*;

const FORMATS: [Format; 4] = [Format::Csv, Format::F64le, Format::F32le, Format::I32le];

/// Feeds `bytes` split at `cuts` (positions modulo the length).
fn parse_chunked(
    format: Format,
    axes: usize,
    bytes: &[u8],
    cuts: &[usize],
) -> Result<Table, RecordingError> {
    let mut parser = Parser::new(format, axes, 1.0, &ColumnChoice::default(), None)?;
    let mut points: Vec<usize> = cuts
        .iter()
        .map(|c| if bytes.is_empty() { 0 } else { c % bytes.len() })
        .collect();
    points.sort_unstable();
    let mut start = 0;
    for p in points {
        parser.feed(&bytes[start..p])?;
        start = p;
    }
    parser.feed(&bytes[start..])?;
    parser.finish()
}

fn assert_clear(e: &RecordingError) {
    let text = e.to_string();
    assert!(!text.is_empty());
    assert!(
        !text.contains('\n') && !text.contains('\r'),
        "multi-line error: {text:?}"
    );
    assert!(text.len() < 600, "error too long: {} bytes", text.len());
}

/// A CSV cell: numbers of every kind, and text that is not a number.
fn cell() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| v.to_string()),
        (-1e6f64..1e6).prop_map(|v| format!("{v:e}")),
        "[0-9]{1,400}".prop_map(|s| s),
        Just("1e999".to_string()),
        Just("-1e-999".to_string()),
        Just("NaN".to_string()),
        Just("inf".to_string()),
        Just("\"1.5\"".to_string()),
        Just(String::new()),
        "\\PC{0,12}",
        "[ ,;\"'\\t\\\\\u{0}\u{7}\u{1b}\u{feff}\u{202e}]{1,6}",
    ]
}

/// A header name: plain, unicode, control characters, SQL, quotes.
fn header_name() -> impl Strategy<Value = String> {
    prop_oneof![
        "[a-z]{1,8}",
        "\\PC{1,16}",
        "[\u{0}-\u{1f}\u{7f}]{1,4}",
        Just("x'); DROP TABLE runs;--".to_string()),
        Just("\"quoted, name\"".to_string()),
        Just("time".to_string()),
        Just("Time (s)".to_string()),
        Just("t [fortnights]".to_string()),
        Just("gyro_x".to_string()),
        Just("\u{202e}x\u{200b}".to_string()),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(
        bytes in proptest::collection::vec(any::<u8>(), 0..2048),
        format in 0usize..4,
        axes in 1usize..5,
        cuts in proptest::collection::vec(any::<usize>(), 0..6),
    ) {
        match parse_chunked(FORMATS[format], axes, &bytes, &cuts) {
            Ok(table) => {
                prop_assert!(!table.names.is_empty());
                for c in &table.columns {
                    prop_assert!(c.iter().all(|v| v.is_finite()));
                }
            }
            Err(e) => assert_clear(&e),
        }
    }

    #[test]
    fn hostile_csv_headers_and_cells_never_panic(
        names in proptest::collection::vec(header_name(), 1..4),
        rows in proptest::collection::vec(proptest::collection::vec(cell(), 1..4), 0..20),
        sep in prop_oneof![Just(","), Just(";"), Just("\t")],
        crlf in any::<bool>(),
        cuts in proptest::collection::vec(any::<usize>(), 0..6),
    ) {
        let eol = if crlf { "\r\n" } else { "\n" };
        let mut text = names.join(sep);
        text.push_str(eol);
        for r in &rows {
            text.push_str(&r.join(sep));
            text.push_str(eol);
        }
        match parse_chunked(Format::Csv, 1, text.as_bytes(), &cuts) {
            Ok(table) => {
                for c in &table.columns {
                    prop_assert!(c.iter().all(|v| v.is_finite()));
                }
                // Parsed tables go on to a recording without panicking either.
                let rec = Recording::from_table(table, &RecordingOptions {
                    sample_rate_hz: Some(100.0),
                    kind: InputKind::Rate,
                    unit: Unit::DegPerS,
                    min_samples: 0,
                    gaps: gyrocast::recording::GapPolicy::Refuse,
                });
                if let Err(e) = rec { assert_clear(&e); }
            }
            Err(e) => {
                assert_clear(&e);
                let t = e.to_string();
                // "line N: ..." or, for a cell, `column "C", line N: ...`.
                prop_assert!(
                    t.starts_with("line ")
                        || t.contains(", line ")
                        || t.contains("empty")
                        || t.contains("header"),
                    "an error that names no line: {t}"
                );
            }
        }
    }

    #[test]
    fn chunking_never_changes_a_valid_csv(
        values in proptest::collection::vec((-1e3f64..1e3, -1e3f64..1e3), 1..200),
        cuts in proptest::collection::vec(any::<usize>(), 0..12),
    ) {
        let mut text = "time,gyro_x,gyro_y\n".to_string();
        for (i, (a, b)) in values.iter().enumerate() {
            text.push_str(&format!("{},{a},{b}\n", i as f64 * 0.01));
        }
        let whole = parse_bytes(Format::Csv, 1, 1.0, text.as_bytes()).unwrap();
        let chunked = parse_chunked(Format::Csv, 1, text.as_bytes(), &cuts).unwrap();
        prop_assert_eq!(&whole.columns, &chunked.columns);
        prop_assert_eq!(&whole.names, &chunked.names);
        // Values round-trip exactly through their shortest decimal form.
        for (i, (a, b)) in values.iter().enumerate() {
            prop_assert_eq!(whole.columns[0][i], *a);
            prop_assert_eq!(whole.columns[1][i], *b);
        }
    }

    /// The fixture bags with bytes overwritten at random: read or refused
    /// with a one-line error, never a panic or an unbounded allocation.
    #[test]
    fn corrupted_bags_never_panic(
        bag in 0usize..3,
        hits in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..8),
        truncate in any::<Option<usize>>(),
        cuts in proptest::collection::vec(any::<usize>(), 0..6),
    ) {
        let (format, name) = [
            (Format::Mcap, "imu.mcap"),
            (Format::Bag, "imu.bag"),
            (Format::Bag, "imu_lz4.bag"),
        ][bag];
        let mut bytes = std::fs::read(format!(
            "{}/tests/fixtures/ros/{name}",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap();
        for (at, value) in hits {
            let n = bytes.len();
            bytes[at % n] = value;
        }
        if let Some(len) = truncate {
            bytes.truncate(len % (bytes.len() + 1));
        }
        match parse_chunked(format, 1, &bytes, &cuts) {
            Ok(table) => {
                prop_assert_eq!(table.names.len(), 3);
            }
            Err(e) => assert_clear(&e),
        }
    }

    #[test]
    fn binary_rows_round_trip_in_any_chunking(
        values in proptest::collection::vec(-1e9f64..1e9, 0..300),
        axes in 1usize..4,
        cuts in proptest::collection::vec(any::<usize>(), 0..8),
    ) {
        let rows = values.len() / axes;
        let used = &values[..rows * axes];
        let bytes: Vec<u8> = used.iter().flat_map(|v| v.to_le_bytes()).collect();
        match parse_chunked(Format::F64le, axes, &bytes, &cuts) {
            Ok(table) => {
                prop_assert_eq!(table.columns.len(), axes);
                for (r, row) in used.chunks(axes).enumerate() {
                    for (a, v) in row.iter().enumerate() {
                        prop_assert_eq!(table.columns[a][r], *v);
                    }
                }
            }
            Err(e) => {
                prop_assert!(rows == 0, "{e}");
                assert_clear(&e);
            }
        }
        // A trailing partial row is always refused, naming the sizes.
        let mut cut = bytes.clone();
        cut.extend_from_slice(&[1, 2, 3]);
        let e = parse_chunked(Format::F64le, axes, &cut, &cuts).unwrap_err();
        assert_clear(&e);
    }
}

#[test]
fn non_finite_binary_values_name_their_row() {
    let mut bytes = Vec::new();
    for v in [1.0f64, 2.0, f64::NAN, 4.0] {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    let e = parse_bytes(Format::F64le, 2, 1.0, &bytes)
        .unwrap_err()
        .to_string();
    assert!(e.contains("row 2") || e.contains("row 1"), "{e}");
    assert!(e.contains("not finite"), "{e}");
}

#[test]
fn an_oversized_number_is_refused_by_name() {
    let text = format!("rate\n1.0\n{}\n", "9".repeat(400));
    let e = parse_bytes(Format::Csv, 1, 1.0, text.as_bytes())
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("line 3"), "{e}");
    assert!(e.contains("not finite"), "{e}");
}
