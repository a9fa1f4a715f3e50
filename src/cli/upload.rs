//! `gyrocast upload`: sends a recording to a running server (the file is
//! streamed, never read whole), prints the server's JSON answer and, with
//! `--wait`, follows the job to its end. Server errors are RFC 9457
//! problems; their `detail` is what the user sees.

use std::path::PathBuf;
use std::time::Duration;

use clap::Args;
use reqwest::header::{AUTHORIZATION, CONTENT_LENGTH, CONTENT_TYPE};
use serde_json::Value;

use super::{CliError, input, print_json, progress};
use crate::recording::Format;

/// Time between two polls of a job.
const POLL_EVERY: Duration = Duration::from_millis(200);

#[derive(Debug, Args)]
pub struct UploadArgs {
    /// Recording to upload: CSV with a header row, raw little-endian binary,
    /// or a ROS bag of IMU messages (ROS 2 .mcap, ROS 1 .bag).
    pub file: PathBuf,
    /// Serial number of the gyro.
    #[arg(long)]
    pub serial: String,
    /// Base URL of the server.
    #[arg(long, env = "GYROCAST_SERVER", default_value = "http://127.0.0.1:8080")]
    pub server: String,
    /// API key, sent as `Authorization: Bearer`.
    #[arg(long, env = "GYROCAST_KEY", hide_env_values = true)]
    pub key: Option<String>,
    /// Wait for the analysis job to finish; exit non-zero if it fails.
    #[arg(long)]
    pub wait: bool,
    /// Sample rate, Hz [default: measured from the CSV's time column].
    #[arg(long)]
    pub rate: Option<String>,
    /// What each sample is: rate, increment or angle [required but for a
    /// bag].
    #[arg(long = "input")]
    pub kind: Option<String>,
    /// Unit of the samples (see `gyrocast analyze --help`) [required but
    /// for a bag].
    #[arg(long)]
    pub unit: Option<String>,
    /// File format: csv, f64le, f32le, i32le, mcap or bag [default: from
    /// the extension, else csv].
    #[arg(long)]
    pub format: Option<String>,
    /// The IMU topic of a bag [default: its only IMU topic].
    #[arg(long)]
    pub topic: Option<String>,
    /// Interleaved axes in a binary file.
    #[arg(long)]
    pub axes: Option<String>,
    /// Multiplies every sample.
    #[arg(long)]
    pub scale: Option<String>,
    /// The CSV column that holds time (see `gyrocast analyze --help`).
    #[arg(long)]
    pub time_column: Option<String>,
    /// The CSV columns that are gyro axes, e.g. gx,gy,gz.
    #[arg(long)]
    pub columns: Option<String>,
    /// refuse (the default) or split a time column with gaps; split
    /// stores each gap-free stretch as a run of its own, as a batch.
    #[arg(long)]
    pub gaps: Option<String>,
    /// Frame length of the dynamic Allan variance, s.
    #[arg(long)]
    pub frame_s: Option<String>,
    /// A label stored with the run.
    #[arg(long)]
    pub label: Option<String>,
}

impl UploadArgs {
    /// The format sent: the flag, else the file's extension.
    fn format(&self) -> Result<Format, CliError> {
        match &self.format {
            Some(f) => f
                .parse()
                .map_err(|e: crate::recording::RecordingError| CliError::Flag {
                    flag: "format",
                    message: e.to_string(),
                }),
            None => Ok(input::format_from_extension(&self.file)),
        }
    }

    /// The upload's query parameters.
    fn query(&self, format: Format) -> Vec<(&'static str, String)> {
        let mut q = vec![("format", format.to_string())];
        for (name, value) in [
            ("input", &self.kind),
            ("unit", &self.unit),
            ("topic", &self.topic),
            ("sample_rate_hz", &self.rate),
            ("axes", &self.axes),
            ("scale", &self.scale),
            ("time_column", &self.time_column),
            ("columns", &self.columns),
            ("gaps", &self.gaps),
            ("frame_s", &self.frame_s),
            ("label", &self.label),
        ] {
            if let Some(v) = value {
                q.push((name, v.clone()));
            }
        }
        q
    }
}

pub fn run(args: &UploadArgs) -> Result<(), CliError> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| CliError::Output(e.to_string()))?;
    runtime.block_on(upload(args))
}

async fn upload(args: &UploadArgs) -> Result<(), CliError> {
    let format = args.format()?;
    let content_type = match format {
        Format::Csv => "text/csv",
        _ => "application/octet-stream",
    };
    let base = args.server.trim_end_matches('/').to_string();
    let io_err = |source| CliError::Io {
        path: args.file.clone(),
        source,
    };
    let file = tokio::fs::File::open(&args.file).await.map_err(io_err)?;
    let len = file.metadata().await.map_err(io_err)?.len();
    let client = reqwest::Client::new();
    let serial = form_urlencoded::byte_serialize(args.serial.as_bytes()).collect::<String>();
    let mut req = client
        .post(format!("{base}/v1/gyros/{serial}/runs"))
        .query(&args.query(format))
        .header(CONTENT_TYPE, content_type)
        .header(CONTENT_LENGTH, len)
        .header(
            "X-Gyrocast-Client",
            concat!("gyrocast-cli/", env!("CARGO_PKG_VERSION")),
        )
        .body(reqwest::Body::from(file));
    if let Some(key) = &args.key {
        req = req.header(AUTHORIZATION, format!("Bearer {key}"));
    }
    let mut answer = json_answer(req.send().await).await?;
    if !args.wait {
        return print_json(&answer);
    }
    // One job, or with --gaps split a batch's jobs, one per stretch.
    let batch = answer["job"].is_null() && answer["jobs"].is_array();
    let ids: Vec<i64> = if batch {
        answer["jobs"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|j| j["id"].as_i64())
            .collect()
    } else {
        answer["job"]["id"].as_i64().into_iter().collect()
    };
    if ids.is_empty() {
        return Err(CliError::Remote(
            "the server's answer names no job to wait for".into(),
        ));
    }
    let mut jobs = Vec::with_capacity(ids.len());
    for &id in &ids {
        jobs.push(wait_job(&client, &base, args.key.as_deref(), id).await?);
    }
    let failed = ids
        .iter()
        .zip(&jobs)
        .find(|(_, j)| j["status"].as_str() != Some("succeeded"))
        .map(|(&id, j)| CliError::JobFailed {
            id,
            status: j["status"].as_str().unwrap_or("unknown").to_string(),
            detail: j["error"]["detail"]
                .as_str()
                .map(|d| format!(": {d}"))
                .unwrap_or_default(),
        });
    // One document: the upload's answer with its jobs as they ended and
    // its runs as they are now (analysed, where the job succeeded).
    let key = args.key.as_deref();
    if batch {
        answer["jobs"] = Value::Array(jobs);
        if let Some(runs) = answer["runs"].as_array_mut() {
            for run in runs {
                if let Some(id) = run["id"].as_i64() {
                    *run = get_json(&client, &base, key, &format!("/v1/runs/{id}")).await?;
                }
            }
        }
    } else if let Some(job) = jobs.pop() {
        answer["job"] = job;
        if let Some(id) = answer["run"]["id"].as_i64() {
            answer["run"] = get_json(&client, &base, key, &format!("/v1/runs/{id}")).await?;
        }
    }
    print_json(&answer)?;
    failed.map_or(Ok(()), Err)
}

/// `GET path` of the server, as JSON.
async fn get_json(
    client: &reqwest::Client,
    base: &str,
    key: Option<&str>,
    path: &str,
) -> Result<Value, CliError> {
    let mut req = client.get(format!("{base}{path}"));
    if let Some(key) = key {
        req = req.header(AUTHORIZATION, format!("Bearer {key}"));
    }
    json_answer(req.send().await).await
}

/// Polls `GET /v1/jobs/{id}` until the job is final, showing its progress.
async fn wait_job(
    client: &reqwest::Client,
    base: &str,
    key: Option<&str>,
    id: i64,
) -> Result<Value, CliError> {
    let bar = progress::bar(progress::FRACTION_STEPS, &format!("job {id}"));
    let result = loop {
        let job = match get_json(client, base, key, &format!("/v1/jobs/{id}")).await {
            Ok(job) => job,
            Err(e) => break Err(e),
        };
        if let Some(p) = job["progress"].as_f64() {
            progress::set_fraction(&bar, p);
        }
        if matches!(
            job["status"].as_str(),
            Some("succeeded" | "failed" | "canceled")
        ) {
            break Ok(job);
        }
        tokio::time::sleep(POLL_EVERY).await;
    };
    bar.finish_and_clear();
    result
}

/// The JSON of a successful answer; a problem's `detail` otherwise.
async fn json_answer(sent: Result<reqwest::Response, reqwest::Error>) -> Result<Value, CliError> {
    let resp = sent.map_err(|e| CliError::Remote(transport_message(&e)))?;
    let status = resp.status();
    let text = resp
        .text()
        .await
        .map_err(|e| CliError::Remote(transport_message(&e)))?;
    let body: Option<Value> = serde_json::from_str(&text).ok();
    if status.is_success() {
        return body
            .ok_or_else(|| CliError::Remote(format!("the server answered {status} with no JSON")));
    }
    let detail = body
        .as_ref()
        .and_then(|b| b["detail"].as_str())
        .map(str::to_string)
        .unwrap_or_else(|| text.chars().take(200).collect());
    Err(CliError::Api {
        status: status.as_u16(),
        detail,
    })
}

/// A transport error with its causes (connection refused, ...).
fn transport_message(e: &reqwest::Error) -> String {
    let mut message = e.to_string();
    let mut source = std::error::Error::source(e);
    while let Some(s) = source {
        message.push_str(": ");
        message.push_str(&s.to_string());
        source = s.source();
    }
    message
}
