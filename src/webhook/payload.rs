//! The JSON body of a `job.finished` delivery: who the job was, how it
//! ended, and for a success a short summary of the whole-run fit per axis
//! (the five IEEE 952 coefficients with their units). The full analysis
//! stays at `GET /v1/runs/{id}/analysis`.

use serde_json::{Value, json};
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;

use super::EVENT_JOB_FINISHED;
use crate::analysis::StoredReport;
use crate::fit::Term;
use crate::job::{JobError, JobStatus};

/// A job that has just become final, as storage reads it back.
#[derive(Debug, Clone)]
pub struct JobOutcome<'a> {
    pub job_id: i64,
    pub run_id: i64,
    pub serial: &'a str,
    /// Succeeded, failed or canceled.
    pub status: JobStatus,
    pub attempts: i64,
    /// The job's error (failed jobs).
    pub error: Option<&'a JobError>,
    pub finished_us: Option<i64>,
    /// The run's analysis (succeeded jobs).
    pub analysis: Option<&'a StoredReport>,
}

fn rfc3339(us: i64) -> Option<String> {
    OffsetDateTime::from_unix_timestamp_nanos(i128::from(us) * 1000)
        .ok()
        .and_then(|t| t.format(&Rfc3339).ok())
}

fn summary(a: &StoredReport) -> Value {
    let axes: Vec<Value> = a
        .axes
        .iter()
        .map(|axis| {
            let mut row = serde_json::Map::new();
            row.insert("axis".into(), json!(axis.name));
            for term in Term::ALL {
                let value = axis.coefficients.and_then(|c| c.get(term));
                row.insert(term.name().into(), json!(value));
            }
            row.insert("unresolved".into(), json!(axis.fit.unresolved));
            row.insert("frames".into(), json!(axis.frames.len()));
            Value::Object(row)
        })
        .collect();
    let mut units: serde_json::Map<String, Value> = Term::ALL
        .iter()
        .map(|t| (t.name().to_string(), json!(t.unit())))
        .collect();
    units.insert("duration_s".into(), json!("s"));
    units.insert("frame_s".into(), json!("s"));
    json!({
        "method_version": a.method_version(),
        "n_samples": a.n_samples,
        "duration_s": a.duration_s,
        "frame_s": a.frame_s,
        "axes": axes,
        "units": units,
    })
}

/// The body of a `job.finished` delivery, serialized once: these exact
/// bytes are stored, signed and sent on every attempt.
pub fn build_payload(job: &JobOutcome<'_>) -> String {
    let summary = match (job.status, job.analysis) {
        (JobStatus::Succeeded, Some(a)) => summary(a),
        _ => Value::Null,
    };
    json!({
        "event": EVENT_JOB_FINISHED,
        "job_id": job.job_id,
        "run_id": job.run_id,
        "serial": job.serial,
        "status": job.status,
        "attempts": job.attempts,
        "error": job.error,
        "finished_at": job.finished_us.and_then(rfc3339),
        "summary": summary,
        "links": {
            "job": format!("/v1/jobs/{}", job.job_id),
            "analysis": format!("/v1/runs/{}/analysis", job.run_id),
        },
    })
    .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outcome<'a>(
        status: JobStatus,
        error: Option<&'a JobError>,
        analysis: Option<&'a StoredReport>,
    ) -> JobOutcome<'a> {
        JobOutcome {
            job_id: 7,
            run_id: 3,
            serial: "SN-1",
            status,
            attempts: 1,
            error,
            finished_us: Some(1_700_000_000_000_000),
            analysis,
        }
    }

    #[test]
    fn success_carries_the_whole_run_fit() {
        let analysis = r#"{"n_samples":1000,"duration_s":2.0,"frame_s":1.0,"allan":{},
            "axes":[{"name":"x","allan":{"tau_s":[1,2]},"coefficients":{"Q":0.1,"N":0.01,"B":0.002,"K":0.3,"R":0.0},
            "frames":[{"index":0},{"index":1}]}]}"#;
        let analysis = StoredReport::from_json(analysis).unwrap();
        let body: Value = serde_json::from_str(&build_payload(&outcome(
            JobStatus::Succeeded,
            None,
            Some(&analysis),
        )))
        .unwrap();
        assert_eq!(body["event"], "job.finished");
        assert_eq!(body["job_id"], 7);
        assert_eq!(body["finished_at"], "2023-11-14T22:13:20Z");
        assert_eq!(body["error"], Value::Null);
        let x = &body["summary"]["axes"][0];
        assert_eq!(x["axis"], "x");
        assert_eq!(x["N"], 0.01);
        assert_eq!(x["frames"], 2);
        assert_eq!(body["summary"]["units"]["K"], "deg/h/sqrt(h)");
        assert!(body["summary"]["axes"][0].get("allan").is_none());
    }

    #[test]
    fn failure_carries_the_error() {
        let error: JobError =
            serde_json::from_str(r#"{"type":"analysis","detail":"too short"}"#).unwrap();
        let body: Value = serde_json::from_str(&build_payload(&outcome(
            JobStatus::Failed,
            Some(&error),
            None,
        )))
        .unwrap();
        assert_eq!(body["status"], "failed");
        assert_eq!(body["error"]["type"], "analysis");
        assert_eq!(body["error"]["detail"], "too short");
        assert_eq!(body["summary"], Value::Null);
        let canceled: Value =
            serde_json::from_str(&build_payload(&outcome(JobStatus::Canceled, None, None)))
                .unwrap();
        assert_eq!(canceled["error"], Value::Null);
    }
}
