//! Benchmark: peak memory and speed of `gyrocast analyze` on large ROS bags
//! (`cargo bench --bench bag_memory`). Target (#15): memory does not grow
//! with the bag beyond the samples themselves.
//!
//! One IMU recording, 1 h of sensor_msgs/Imu at 200 Hz (720 000 messages,
//! 3 axes), is written four ways into `bench-data/`:
//!
//! - the CSV of its stamps and rates: the samples themselves, the baseline;
//! - a ROS 1 bag of 1 GB, the IMU topic among a camera topic
//!   (sensor_msgs/Image) that makes up the rest;
//! - the same as a ROS 1 bag of 0.4 GB (smaller images);
//! - a ROS 2 bag (MCAP, uncompressed chunks) of 1 GB.
//!
//! Each is analysed by the release binary as a whole process, once, and
//! its peak resident memory read from `wait4`. When the bags stream, all
//! four peaks are about equal; a reader that held (or mapped) the bag
//! would add the bag's size. The ROS 1 bags are chunks of connection and
//! message records without the index records a reader does not need.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

const RATE_HZ: u64 = 200;
const SECONDS: u64 = 3600;
const START_S: u64 = 1_767_225_600;
const CAMERA_HZ: u64 = 10;
const CHUNK_BYTES: usize = 768 * 1024;

/// White noise of 1e-3 rad/s from a hash of the index: the same bits in
/// every file.
fn rate(i: u64, axis: u64) -> f64 {
    let mut z = (i * 3 + axis).wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    ((z >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 1e-3
}

fn stamp(i: u64) -> (u32, u32) {
    let ns = i * (1_000_000_000 / RATE_HZ);
    (
        (START_S + ns / 1_000_000_000) as u32,
        (ns % 1_000_000_000) as u32,
    )
}

/// The float64 fields of IMU message `i`, in order: at rest (orientation
/// w = 1, 1 g up), rotating at `rate`, covariances zero.
fn imu_floats(i: u64) -> Vec<f64> {
    let mut floats = vec![0.0, 0.0, 0.0, 1.0];
    floats.extend([0.0; 9]);
    floats.extend((0..3).map(|a| rate(i, a)));
    floats.extend([0.0; 9]);
    floats.extend([0.0, 0.0, 9.81]);
    floats.extend([0.0; 9]);
    floats
}

/// The serialized messages of the recording, in time order: `Imu(i)` at
/// every IMU stamp, `Image` at the camera's.
enum Event {
    Imu(u64),
    Image(u64),
}

fn events() -> impl Iterator<Item = Event> {
    let per_image = RATE_HZ / CAMERA_HZ;
    (0..RATE_HZ * SECONDS).flat_map(move |i| {
        let image = (i % per_image == 0).then_some(Event::Image(i));
        std::iter::once(Event::Imu(i)).chain(image)
    })
}

/// Image bytes: a fixed pattern (the reader never looks at them).
fn pixels(len: usize) -> Vec<u8> {
    (0..len).map(|k| (k * 31 % 251) as u8).collect()
}

// ---- ROS 1 --------------------------------------------------------------

fn field(out: &mut Vec<u8>, name: &str, value: &[u8]) {
    out.extend_from_slice(&((name.len() + 1 + value.len()) as u32).to_le_bytes());
    out.extend_from_slice(name.as_bytes());
    out.push(b'=');
    out.extend_from_slice(value);
}

fn record(out: &mut Vec<u8>, header: &[u8], data: &[u8]) {
    out.extend_from_slice(&(header.len() as u32).to_le_bytes());
    out.extend_from_slice(header);
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
}

fn ros1_header(seq: u32, (sec, nsec): (u32, u32), frame: &str, out: &mut Vec<u8>) {
    for v in [seq, sec, nsec, frame.len() as u32] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(frame.as_bytes());
}

fn ros1_imu(i: u64) -> Vec<u8> {
    let mut m = Vec::with_capacity(320);
    ros1_header(i as u32, stamp(i), "imu_link", &mut m);
    for v in imu_floats(i) {
        m.extend_from_slice(&v.to_le_bytes());
    }
    m
}

fn ros1_image(i: u64, pixels: &[u8]) -> Vec<u8> {
    let mut m = Vec::with_capacity(pixels.len() + 64);
    ros1_header(i as u32, stamp(i), "camera", &mut m);
    let width = 640u32;
    let height = (pixels.len() as u32).div_ceil(width);
    for v in [height, width, 4] {
        m.extend_from_slice(&v.to_le_bytes());
    }
    m.extend_from_slice(b"mono");
    m.push(0);
    m.extend_from_slice(&width.to_le_bytes());
    m.extend_from_slice(&(pixels.len() as u32).to_le_bytes());
    m.extend_from_slice(pixels);
    m
}

fn write_ros1(path: &Path, image_bytes: usize) -> std::io::Result<()> {
    let mut out = BufWriter::new(File::create(path)?);
    out.write_all(b"#ROSBAG V2.0\n")?;
    let mut bag_header = Vec::new();
    field(&mut bag_header, "op", &[0x03]);
    field(&mut bag_header, "index_pos", &0u64.to_le_bytes());
    field(&mut bag_header, "conn_count", &2u32.to_le_bytes());
    field(&mut bag_header, "chunk_count", &0u32.to_le_bytes());
    let mut rec = Vec::new();
    record(
        &mut rec,
        &bag_header,
        &vec![b' '; 4096 - 8 - bag_header.len()],
    );
    out.write_all(&rec)?;

    let mut chunk = Vec::with_capacity(CHUNK_BYTES + (1 << 20));
    for (conn, topic, ty) in [
        (0u32, "/imu", "sensor_msgs/Imu"),
        (1, "/camera", "sensor_msgs/Image"),
    ] {
        let mut h = Vec::new();
        field(&mut h, "op", &[0x07]);
        field(&mut h, "conn", &conn.to_le_bytes());
        field(&mut h, "topic", topic.as_bytes());
        let mut d = Vec::new();
        field(&mut d, "topic", topic.as_bytes());
        field(&mut d, "type", ty.as_bytes());
        field(&mut d, "md5sum", b"*");
        field(&mut d, "message_definition", b"");
        record(&mut chunk, &h, &d);
    }
    let image = pixels(image_bytes);
    let flush = |chunk: &mut Vec<u8>, out: &mut BufWriter<File>| -> std::io::Result<()> {
        let mut h = Vec::new();
        field(&mut h, "op", &[0x05]);
        field(&mut h, "compression", b"none");
        field(&mut h, "size", &(chunk.len() as u32).to_le_bytes());
        let mut rec = Vec::with_capacity(chunk.len() + 64);
        record(&mut rec, &h, chunk);
        chunk.clear();
        out.write_all(&rec)
    };
    for event in events() {
        let (conn, i, data) = match event {
            Event::Imu(i) => (0u32, i, ros1_imu(i)),
            Event::Image(i) => (1, i, ros1_image(i, &image)),
        };
        let (sec, nsec) = stamp(i);
        let mut h = Vec::new();
        field(&mut h, "op", &[0x02]);
        field(&mut h, "conn", &conn.to_le_bytes());
        let mut time = sec.to_le_bytes().to_vec();
        time.extend_from_slice(&nsec.to_le_bytes());
        field(&mut h, "time", &time);
        record(&mut chunk, &h, &data);
        if chunk.len() >= CHUNK_BYTES {
            flush(&mut chunk, &mut out)?;
        }
    }
    if !chunk.is_empty() {
        flush(&mut chunk, &mut out)?;
    }
    out.flush()
}

// ---- ROS 2, MCAP --------------------------------------------------------

/// CDR (little endian) of a ROS 2 header; `m` starts with the 4-byte
/// encapsulation, and alignment counts from after it.
fn cdr_header(m: &mut Vec<u8>, (sec, nsec): (u32, u32), frame: &str) {
    m.extend_from_slice(&[0, 1, 0, 0]);
    m.extend_from_slice(&(sec as i32).to_le_bytes());
    m.extend_from_slice(&nsec.to_le_bytes());
    m.extend_from_slice(&((frame.len() + 1) as u32).to_le_bytes());
    m.extend_from_slice(frame.as_bytes());
    m.push(0);
}

fn align(m: &mut Vec<u8>, to: usize) {
    while !(m.len() - 4).is_multiple_of(to) {
        m.push(0);
    }
}

fn cdr_imu(i: u64) -> Vec<u8> {
    let mut m = Vec::with_capacity(340);
    cdr_header(&mut m, stamp(i), "imu_link");
    align(&mut m, 8);
    for v in imu_floats(i) {
        m.extend_from_slice(&v.to_le_bytes());
    }
    m
}

fn cdr_image(i: u64, pixels: &[u8]) -> Vec<u8> {
    let mut m = Vec::with_capacity(pixels.len() + 64);
    cdr_header(&mut m, stamp(i), "camera");
    align(&mut m, 4);
    let width = 640u32;
    for v in [(pixels.len() as u32).div_ceil(width), width, 5] {
        m.extend_from_slice(&v.to_le_bytes());
    }
    m.extend_from_slice(b"mono\0");
    m.push(0);
    align(&mut m, 4);
    m.extend_from_slice(&width.to_le_bytes());
    m.extend_from_slice(&(pixels.len() as u32).to_le_bytes());
    m.extend_from_slice(pixels);
    m
}

fn write_mcap(path: &Path, image_bytes: usize) -> mcap::McapResult<()> {
    let out = BufWriter::new(File::create(path)?);
    let mut w = mcap::WriteOptions::new()
        .compression(None)
        .chunk_size(Some(CHUNK_BYTES as u64))
        .profile("ros2")
        .create(out)?;
    let imu_schema = w.add_schema("sensor_msgs/msg/Imu", "ros2msg", b"")?;
    let image_schema = w.add_schema("sensor_msgs/msg/Image", "ros2msg", b"")?;
    let none = BTreeMap::new();
    let imu = w.add_channel(imu_schema, "/imu", "cdr", &none)?;
    let camera = w.add_channel(image_schema, "/camera", "cdr", &none)?;
    let image = pixels(image_bytes);
    for (sequence, event) in events().enumerate() {
        let (channel_id, i, data) = match event {
            Event::Imu(i) => (imu, i, cdr_imu(i)),
            Event::Image(i) => (camera, i, cdr_image(i, &image)),
        };
        let (sec, nsec) = stamp(i);
        let t = u64::from(sec) * 1_000_000_000 + u64::from(nsec);
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: sequence as u32,
            log_time: t,
            publish_time: t,
        };
        w.write_to_known_channel(&header, &data)?;
    }
    w.finish()?;
    Ok(())
}

fn write_csv(path: &Path) -> std::io::Result<()> {
    let mut out = BufWriter::new(File::create(path)?);
    writeln!(out, "timestamp_ns,gx,gy,gz")?;
    for i in 0..RATE_HZ * SECONDS {
        let (sec, nsec) = stamp(i);
        let ns = u64::from(sec) * 1_000_000_000 + u64::from(nsec);
        writeln!(
            out,
            "{ns},{:?},{:?},{:?}",
            rate(i, 0),
            rate(i, 1),
            rate(i, 2)
        )?;
    }
    out.flush()
}

/// Image bytes per camera message for a bag of about `target` bytes.
fn image_bytes_for(target: u64) -> usize {
    let imu_bytes = RATE_HZ * SECONDS * 366;
    let images = CAMERA_HZ * SECONDS;
    ((target - imu_bytes) / images) as usize
}

/// Runs `gyrocast analyze` on `file`; returns its peak RSS (bytes), wall
/// time (s) and JSON report.
// The child is reaped by wait4, which std's wait does not expose, for its
// own rusage (RUSAGE_CHILDREN would be the peak of every child so far).
#[allow(clippy::zombie_processes)]
fn analyze(file: &Path, extra: &[&str]) -> (u64, f64, serde_json::Value) {
    let start = Instant::now();
    let child = Command::new(env!("CARGO_BIN_EXE_gyrocast"))
        .arg("analyze")
        .arg(file)
        .args(extra)
        .args(["--json"])
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("gyrocast runs");
    let pid = child.id() as libc::pid_t;
    let output = std::thread::spawn(move || {
        let mut stdout = child.stdout.expect("piped");
        let mut text = Vec::new();
        std::io::Read::read_to_end(&mut stdout, &mut text).expect("report");
        text
    });
    let mut status = 0;
    // SAFETY: a zeroed rusage is a valid out-parameter; `pid` is our child,
    // waited for once (the Child handle is never waited on).
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let waited = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(waited, pid, "wait4");
    let wall = start.elapsed().as_secs_f64();
    assert!(
        libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
        "analyze {} failed",
        file.display()
    );
    let report = serde_json::from_slice(&output.join().expect("reader")).expect("JSON report");
    // ru_maxrss is in KiB on Linux.
    (usage.ru_maxrss as u64 * 1024, wall, report)
}

fn ensure(path: &Path, write: impl FnOnce(&Path) -> Result<(), String>) -> u64 {
    if !path.exists() {
        let started = Instant::now();
        let partial = path.with_extension("partial");
        write(&partial).unwrap_or_else(|e| panic!("writing {}: {e}", path.display()));
        std::fs::rename(&partial, path).expect("rename");
        eprintln!(
            "wrote {} in {:.1} s",
            path.display(),
            started.elapsed().as_secs_f64()
        );
    }
    std::fs::metadata(path).expect("written").len()
}

fn main() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("bench-data");
    std::fs::create_dir_all(&dir).expect("bench-data");
    let io = |e: std::io::Error| e.to_string();
    let cases: Vec<(&str, PathBuf, u64)> = vec![
        ("CSV of the samples", dir.join("bag_bench.csv"), {
            let p = dir.join("bag_bench.csv");
            ensure(&p, |p| write_csv(p).map_err(io))
        }),
        ("ROS 1 bag, 0.4 GB", dir.join("bag_bench_small.bag"), {
            let p = dir.join("bag_bench_small.bag");
            ensure(&p, |p| {
                write_ros1(p, image_bytes_for(400_000_000)).map_err(io)
            })
        }),
        ("ROS 1 bag, 1 GB", dir.join("bag_bench.bag"), {
            let p = dir.join("bag_bench.bag");
            ensure(&p, |p| {
                write_ros1(p, image_bytes_for(1_000_000_000)).map_err(io)
            })
        }),
        ("ROS 2 bag (MCAP), 1 GB", dir.join("bag_bench.mcap"), {
            let p = dir.join("bag_bench.mcap");
            ensure(&p, |p| {
                write_mcap(p, image_bytes_for(1_000_000_000)).map_err(|e| e.to_string())
            })
        }),
    ];
    let samples = RATE_HZ * SECONDS * 3;
    println!(
        "analyze, 1 h of IMU messages at {RATE_HZ} Hz ({} samples x 3 axes), whole process:",
        RATE_HZ * SECONDS
    );
    println!(
        "{:<24} {:>10} {:>14} {:>10} {:>10}",
        "input", "size MB", "peak RSS MiB", "B/sample", "wall s"
    );
    let mut reference: Option<serde_json::Value> = None;
    for (name, path, size) in &cases {
        let extra: &[&str] = if name.starts_with("CSV") {
            &["--input", "rate", "--unit", "rad/s"]
        } else {
            &["--topic", "/imu"]
        };
        let (rss, wall, report) = analyze(path, extra);
        let coefficients: Vec<_> = report["axes"]
            .as_array()
            .expect("axes")
            .iter()
            .map(|a| a["coefficients"].clone())
            .collect();
        let coefficients = serde_json::Value::Array(coefficients);
        match &reference {
            None => reference = Some(coefficients),
            Some(r) => assert_eq!(r, &coefficients, "{name}: not the CSV's coefficients"),
        }
        println!(
            "{name:<24} {:>10.1} {:>14.1} {:>10.1} {:>10.2}",
            *size as f64 / 1e6,
            rss as f64 / (1024.0 * 1024.0),
            rss as f64 / samples as f64,
            wall
        );
    }
    println!("every input gave the CSV's coefficients, bit for bit");
}
