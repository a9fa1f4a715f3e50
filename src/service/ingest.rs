//! Ingest: a recording's validated upload spec, its parsing and hashing
//! off the async threads, deduplication, the chaining of a batch's parts in
//! time, and storing runs with their jobs. The HTTP layer streams bodies
//! into [`parse`]; nothing is stored before a recording is complete and
//! valid.

use bytes::Bytes;
use sha2::{Digest, Sha256};
use tokio::sync::mpsc;

use crate::analysis;
use crate::job::JobParams;
use crate::recording::{
    ColumnChoice, Dropped, Format, GapPolicy, InputKind, Parser, Recording, RecordingOptions, Unit,
    split_at_gaps,
};
use crate::serial::Serial;
use crate::storage::{NewRun, Store, UploadOutcome, encode_samples};

use super::{QueueLimits, ServiceError};

/// Everything an upload says about its recording, validated.
#[derive(Debug, Clone, PartialEq)]
pub struct UploadSpec {
    /// `None`: measured from the CSV's time column.
    pub sample_rate_hz: Option<f64>,
    pub kind: InputKind,
    pub unit: Unit,
    /// The body's layout when the client named it.
    pub format: Option<Format>,
    pub axes: usize,
    pub scale: f64,
    /// The CSV columns read as time and axes.
    pub columns: ColumnChoice,
    /// The IMU topic of a bag; `None` reads its only one.
    pub topic: Option<String>,
    /// Whether a time column with gaps is refused or split into runs.
    pub gaps: GapPolicy,
    pub frame_s: f64,
    /// The run's start as the caller gave it; `None` takes it from an
    /// absolute time column, else the time of the upload.
    pub started_us: Option<i64>,
    pub label: Option<String>,
    /// LIMS webhook: where the job's result is POSTed when it ends.
    pub callback_url: Option<String>,
}

impl UploadSpec {
    /// The parameters of the upload's analysis job.
    pub fn job_params(&self) -> JobParams {
        JobParams::frames_of(self.frame_s)
    }

    /// The canonical text of the parameters that change what is stored,
    /// hashed together with the body for deduplication.
    fn canonical(&self, format: Format) -> String {
        let rate = self
            .sample_rate_hz
            .map_or_else(|| "time column".to_string(), |hz| hz.to_string());
        let mut text = format!(
            "sample_rate_hz={rate};input={};unit={};format={format};axes={};scale={};frame_s={}",
            self.kind, self.unit, self.axes, self.scale, self.frame_s
        );
        // Only when chosen, so that the hashes of earlier uploads hold.
        if let Some(t) = &self.columns.time {
            text.push_str(&format!(";time_column={t:?}"));
        }
        if let Some(axes) = &self.columns.axes {
            text.push_str(&format!(";columns={axes:?}"));
        }
        if self.gaps != GapPolicy::default() {
            text.push_str(&format!(";gaps={}", self.gaps.as_str()));
        }
        if let Some(topic) = &self.topic {
            text.push_str(&format!(";topic={topic:?}"));
        }
        text
    }
}

/// A validated recording, parsed and hashed.
#[derive(Debug)]
pub struct Parsed {
    pub rec: Recording,
    /// SHA-256 of the body and the canonical parameters: equal uploads of
    /// a serial are stored once.
    pub sha256: String,
    pub body_bytes: u64,
}

impl Parsed {
    /// The runs to store: the recording, or with `gaps=split` each of its
    /// gap-free stretches at least one frame long, starting where its
    /// samples did (the stretches of the recording placed by `clock`).
    /// Returns the stretches left out with them.
    pub fn into_new_runs(
        self,
        serial: &Serial,
        spec: &UploadSpec,
        format: Format,
        clock: &mut PartClock,
        idempotency_key: Option<String>,
    ) -> Result<(Vec<NewRun>, Vec<Dropped>), ServiceError> {
        let start = clock.place(&self.rec);
        let has_gaps = self.rec.timing.as_ref().is_some_and(|t| !t.gaps.is_empty());
        if !has_gaps {
            let run = new_run(&self.rec, serial, spec, format, start, idempotency_key);
            return Ok((
                vec![NewRun {
                    sha256: self.sha256,
                    body_bytes: self.body_bytes as i64,
                    ..run
                }],
                Vec::new(),
            ));
        }
        let n_total = self.rec.n_samples().max(1);
        let frame_samples = (spec.frame_s * self.rec.sample_rate_hz).ceil() as usize;
        let (stretches, dropped) = split_at_gaps(self.rec, frame_samples);
        if stretches.is_empty() {
            return Err(ServiceError::NoStretch {
                frame_s: spec.frame_s,
            });
        }
        let runs = stretches
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let key = part_key(idempotency_key.as_deref(), k + 1);
                let offset_us = (s.offset_s * 1e6).round() as i64;
                let run = new_run(&s.rec, serial, spec, format, start + offset_us, key);
                let share = self.body_bytes * s.rec.n_samples() as u64 / n_total as u64;
                NewRun {
                    sha256: hex(&Sha256::digest(format!("{}#stretch{}", self.sha256, k + 1))),
                    body_bytes: share as i64,
                    ..run
                }
            })
            .collect();
        Ok((runs, dropped))
    }
}

/// The run of `rec`, without its hash and size.
fn new_run(
    rec: &Recording,
    serial: &Serial,
    spec: &UploadSpec,
    format: Format,
    started_us: i64,
    idempotency_key: Option<String>,
) -> NewRun {
    NewRun {
        serial: serial.to_string(),
        sha256: String::new(),
        idempotency_key,
        label: spec.label.clone(),
        sample_rate_hz: rec.sample_rate_hz,
        n_samples: rec.n_samples() as i64,
        axes: rec.axes.iter().map(|a| a.name.clone()).collect(),
        input_kind: spec.kind,
        unit: spec.unit,
        format,
        scale: spec.scale,
        signal: rec.signal,
        samples: encode_samples(&rec.axes),
        body_bytes: 0,
        started_us,
        callback_url: spec.callback_url.clone(),
    }
}

/// A digest as lower-case hex.
fn hex(digest: &[u8]) -> String {
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// When uploaded recordings started. A `started_at` the caller gave wins:
/// the parts of a batch then follow each other from it, part k starting
/// where part k-1 ended, so their frames never share times. Without one,
/// a recording whose time column holds absolute times starts at its first
/// time, and any other follows the one before (the first at the upload).
#[derive(Debug, Clone, Copy)]
pub struct PartClock {
    next_us: i64,
    given: bool,
}

impl PartClock {
    /// `started_us` as the caller gave it; `now_us` is the upload's time.
    pub fn new(started_us: Option<i64>, now_us: i64) -> Self {
        PartClock {
            next_us: started_us.unwrap_or(now_us),
            given: started_us.is_some(),
        }
    }

    /// The start of the next recording, which lasts `rec`'s duration.
    pub fn place(&mut self, rec: &Recording) -> i64 {
        let start = match rec.recorded_start_us() {
            Some(t) if !self.given => t,
            _ => self.next_us,
        };
        self.next_us = start + (rec.span_s() * 1e6).round() as i64;
        start
    }
}

/// The idempotency key of part `index` (1-based) of a batch: `KEY#index`.
pub fn part_key(key: Option<&str>, index: usize) -> Option<String> {
    key.map(|k| format!("{k}#{index}"))
}

/// Parses the chunks of one recording as they arrive, hashing them as they
/// pass; then validates the whole recording and its frames. After a parse
/// error the remaining chunks are read and dropped, so that the sender can
/// still report a size limit, which wins.
///
/// Parsing is bulk CPU work: each upload gets a thread of its own at
/// [`background`](crate::thread_priority::background) priority, so that a
/// burst of uploads yields the cores to the GETs arriving with it (a
/// thread per upload, not a shared pool: a slow client streaming a large
/// body must not hold up the others).
pub async fn parse(
    rx: mpsc::Receiver<Bytes>,
    spec: UploadSpec,
    format: Format,
) -> Result<Parsed, ServiceError> {
    let (tx, done) = tokio::sync::oneshot::channel();
    std::thread::Builder::new()
        .name("gyrocast-ingest".into())
        .spawn(move || {
            crate::thread_priority::background();
            let _ = tx.send(parse_blocking(rx, &spec, format));
        })
        .map_err(|_| ServiceError::TaskFailed)?;
    done.await.map_err(|_| ServiceError::TaskFailed)?
}

fn parse_blocking(
    mut rx: mpsc::Receiver<Bytes>,
    spec: &UploadSpec,
    format: Format,
) -> Result<Parsed, ServiceError> {
    let mut parser = Parser::new(
        format,
        spec.axes,
        spec.scale,
        &spec.columns,
        spec.topic.as_deref(),
    )?;
    let mut hasher = Sha256::new();
    let mut bytes = 0u64;
    let mut failed = None;
    while let Some(chunk) = rx.blocking_recv() {
        if failed.is_some() {
            continue;
        }
        bytes += chunk.len() as u64;
        hasher.update(&chunk);
        if let Err(e) = parser.feed(&chunk) {
            failed = Some(e);
        }
    }
    if let Some(e) = failed {
        return Err(e.into());
    }
    if bytes == 0 {
        return Err(ServiceError::EmptyBody);
    }
    let table = parser.finish()?;
    let rec = Recording::from_table(
        table,
        &RecordingOptions {
            sample_rate_hz: spec.sample_rate_hz,
            kind: spec.kind,
            unit: spec.unit,
            min_samples: 0,
            gaps: spec.gaps,
        },
    )?;
    analysis::layout(
        rec.n_samples(),
        rec.sample_rate_hz,
        rec.axes.len(),
        spec.frame_s,
        None,
    )?;
    hasher.update(spec.canonical(format).as_bytes());
    let sha256 = hex(&hasher.finalize());
    Ok(Parsed {
        rec,
        sha256,
        body_bytes: bytes,
    })
}

/// Stores one run with its job, or finds it stored already.
pub async fn store_run(
    store: &Store,
    run: &NewRun,
    params: &JobParams,
    limits: QueueLimits,
) -> Result<UploadOutcome, ServiceError> {
    Ok(store
        .insert_upload(run, params, limits.max_attempts, limits.max_queue)
        .await?)
}

/// Stores a batch's runs with their jobs in one transaction; returns the
/// new batch's id (none when every part was stored before).
pub async fn store_batch(
    store: &Store,
    runs: &[NewRun],
    params: &JobParams,
    limits: QueueLimits,
) -> Result<(Option<i64>, Vec<UploadOutcome>), ServiceError> {
    Ok(store
        .insert_uploads(runs, params, limits.max_attempts, limits.max_queue, true)
        .await?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::RecordingError;

    fn spec() -> UploadSpec {
        UploadSpec {
            sample_rate_hz: Some(100.0),
            kind: InputKind::Rate,
            unit: Unit::DegPerH,
            format: None,
            axes: 1,
            scale: 1.0,
            columns: ColumnChoice::default(),
            topic: None,
            gaps: GapPolicy::Refuse,
            frame_s: 1.0,
            started_us: Some(0),
            label: None,
            callback_url: None,
        }
    }

    #[tokio::test]
    async fn gaps_are_refused_by_default_and_split_into_runs_on_request() {
        // 100 Hz, 300 samples, then 2 s missing, 500 samples, 0.5 s
        // missing, 50 samples (under one 1 s frame).
        let mut text = String::from("t,x\n");
        let mut t = 0.0;
        for i in 0..850 {
            if i == 300 {
                t += 2.0;
            }
            if i == 800 {
                t += 0.5;
            }
            text.push_str(&format!("{t:.2},{}\n", (i % 7) as f64));
            t += 0.01;
        }
        let refused = parse_text(&spec(), &[&text]).await.unwrap_err();
        assert!(
            matches!(
                refused,
                ServiceError::Recording(RecordingError::Gaps {
                    count: 2,
                    after_sample: 299,
                    ..
                })
            ),
            "{refused}"
        );
        let split = UploadSpec {
            gaps: GapPolicy::Split,
            ..spec()
        };
        let parsed = parse_text(&split, &[&text]).await.unwrap();
        let sha = parsed.sha256.clone();
        assert_ne!(sha, parse_text(&spec(), &[&csv(850)]).await.unwrap().sha256);
        let serial: Serial = "SN-1".parse().unwrap();
        let mut clock = PartClock::new(Some(1_000_000), 0);
        let (runs, dropped) = parsed
            .into_new_runs(&serial, &split, Format::Csv, &mut clock, Some("k".into()))
            .unwrap();
        let starts: Vec<i64> = runs.iter().map(|r| r.started_us).collect();
        assert_eq!(starts, [1_000_000, 6_000_000]);
        let lens: Vec<i64> = runs.iter().map(|r| r.n_samples).collect();
        assert_eq!(lens, [300, 500]);
        let keys: Vec<Option<String>> = runs.iter().map(|r| r.idempotency_key.clone()).collect();
        assert_eq!(keys, [Some("k#1".to_string()), Some("k#2".to_string())]);
        assert_ne!(runs[0].sha256, runs[1].sha256);
        assert!(runs.iter().all(|r| r.sha256 != sha && r.sha256.len() == 64));
        assert_eq!(dropped.len(), 1);
        assert_eq!(dropped[0].n_samples, 50);
        assert!(
            (dropped[0].offset_s - 10.5).abs() < 1e-9,
            "{:?}",
            dropped[0]
        );
    }

    async fn parse_text(spec: &UploadSpec, chunks: &[&str]) -> Result<Parsed, ServiceError> {
        let (tx, rx) = mpsc::channel(8);
        for c in chunks {
            tx.send(Bytes::from(c.to_string())).await.unwrap();
        }
        drop(tx);
        parse(rx, spec.clone(), Format::Csv).await
    }

    fn csv(n: usize) -> String {
        let mut s = String::from("x\n");
        for i in 0..n {
            s.push_str(&format!("{}\n", (i % 7) as f64 * 0.1));
        }
        s
    }

    #[tokio::test]
    async fn the_hash_covers_the_body_and_the_parameters_not_the_chunking() {
        let body = csv(300);
        let (a, b) = body.split_at(101);
        let whole = parse_text(&spec(), &[&body]).await.unwrap();
        let split = parse_text(&spec(), &[a, b]).await.unwrap();
        assert_eq!(whole.sha256, split.sha256);
        assert_eq!(whole.body_bytes, body.len() as u64);
        let other = UploadSpec {
            frame_s: 2.0,
            ..spec()
        };
        assert_ne!(
            parse_text(&other, &[&body]).await.unwrap().sha256,
            whole.sha256
        );
    }

    #[tokio::test]
    async fn chosen_columns_are_the_axes_and_change_the_hash() {
        let mut body = String::from("Time (s),gx,temp,gy\n");
        for i in 0..300 {
            body.push_str(&format!("{},{},21.5,{}\n", i as f64 * 0.01, i % 5, i % 3));
        }
        let all = parse_text(&spec(), &[&body]).await.unwrap();
        let names =
            |p: &Parsed| -> Vec<String> { p.rec.axes.iter().map(|a| a.name.clone()).collect() };
        assert_eq!(names(&all), ["gx", "temp", "gy"]);
        let chosen = UploadSpec {
            columns: ColumnChoice {
                time: None,
                axes: Some(vec!["gy".into(), "gx".into()]),
            },
            ..spec()
        };
        let picked = parse_text(&chosen, &[&body]).await.unwrap();
        assert_eq!(names(&picked), ["gy", "gx"]);
        assert_eq!(picked.rec.axes[1].values, all.rec.axes[0].values);
        assert_ne!(picked.sha256, all.sha256);
        let timing = picked.rec.timing.as_ref().unwrap();
        assert!((timing.measured_rate_hz - 100.0).abs() < 1e-6);
    }

    #[tokio::test]
    async fn a_time_column_gives_the_rate_and_an_absolute_start() {
        // 200 Hz, Unix times in nanoseconds as rostopic writes them.
        let t0_ns: i64 = 1_765_000_000_123_000_000;
        let mut body = String::from("%time,gx\n");
        for i in 0..400 {
            body.push_str(&format!("{},{}\n", t0_ns + i * 5_000_000, i % 4));
        }
        let spec = UploadSpec {
            sample_rate_hz: None,
            started_us: None,
            ..spec()
        };
        let parsed = parse_text(&spec, &[&body]).await.unwrap();
        assert_eq!(parsed.rec.sample_rate_hz, 200.0);
        let t0_us = t0_ns / 1000;
        // f64 holds the nanoseconds to 256 ns.
        let start = PartClock::new(None, 0).place(&parsed.rec);
        assert!((start - t0_us).abs() <= 1, "{start} vs {t0_us}");
        // A started_at the caller gives wins; the next part follows on.
        let mut clock = PartClock::new(Some(5), 0);
        assert_eq!(clock.place(&parsed.rec), 5);
        assert_eq!(clock.place(&parsed.rec), 5 + 2_000_000);
        // Declared rates still have to agree with the column.
        let wrong = UploadSpec {
            sample_rate_hz: Some(100.0),
            ..spec
        };
        assert!(parse_text(&wrong, &[&body]).await.is_err());
    }

    #[tokio::test]
    async fn empty_short_and_bad_bodies_are_refused() {
        assert!(matches!(
            parse_text(&spec(), &[]).await,
            Err(ServiceError::EmptyBody)
        ));
        assert!(matches!(
            parse_text(&spec(), &[&csv(50)]).await,
            Err(ServiceError::Frames(_))
        ));
        assert!(matches!(
            parse_text(&spec(), &["x\n1\nnope\n"]).await,
            Err(ServiceError::Recording(_))
        ));
    }

    #[test]
    fn batch_parts_follow_each_other() {
        let rec = |n: usize| Recording {
            sample_rate_hz: 100.0,
            kind: InputKind::Rate,
            unit: Unit::DegPerH,
            signal: crate::recording::Signal::RateDph,
            axes: vec![crate::recording::Axis {
                name: "x".into(),
                values: vec![0.0; n],
            }],
            timing: None,
        };
        let mut clock = PartClock::new(Some(1_000), 0);
        assert_eq!(clock.place(&rec(200)), 1_000);
        assert_eq!(clock.place(&rec(50)), 2_001_000);
        assert_eq!(clock.place(&rec(10)), 2_501_000);
        assert_eq!(part_key(Some("k"), 2).as_deref(), Some("k#2"));
        assert_eq!(part_key(None, 2), None);
    }
}
