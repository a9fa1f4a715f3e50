//! What an analysis job is, apart from where it is kept: the parameters
//! it carries ([`JobParams`]), where it stands ([`JobStatus`]) and why it
//! failed ([`JobError`]). Storage
//! keeps them as JSON and hands them back typed; the worker, the HTTP
//! views and the webhook payload read the types, never the JSON.

use serde::{Deserialize, Serialize};

use crate::allan::TauText;
use crate::analysis::AnalysisParams;

/// The analysis parameters of one job, validated where the request
/// entered (upload or reanalysis).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JobParams {
    /// Frame length, s.
    pub frame_s: f64,
    /// Frame step, s; `None` for back-to-back frames.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_s: Option<f64>,
    /// Tau grid of the whole-run curve, as the client wrote it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub taus: Option<TauText>,
}

impl JobParams {
    /// Back-to-back frames of `frame_s` on the default tau grid.
    pub fn frames_of(frame_s: f64) -> Self {
        JobParams {
            frame_s,
            step_s: None,
            taus: None,
        }
    }

    /// The parameters of the analysis this job runs.
    pub fn analysis_params(&self) -> AnalysisParams {
        AnalysisParams {
            frame_s: self.frame_s,
            step_s: self.step_s,
            taus: self
                .taus
                .as_ref()
                .map(|t| t.spec().clone())
                .unwrap_or_default(),
            ..AnalysisParams::default()
        }
    }
}

/// Where a job stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum JobStatus {
    Queued,
    Running,
    Succeeded,
    Failed,
    Canceled,
}

impl JobStatus {
    pub const ALL: [JobStatus; 5] = [
        JobStatus::Queued,
        JobStatus::Running,
        JobStatus::Succeeded,
        JobStatus::Failed,
        JobStatus::Canceled,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            JobStatus::Queued => "queued",
            JobStatus::Running => "running",
            JobStatus::Succeeded => "succeeded",
            JobStatus::Failed => "failed",
            JobStatus::Canceled => "canceled",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|j| j.as_str() == s)
    }

    pub fn is_final(self) -> bool {
        matches!(
            self,
            JobStatus::Succeeded | JobStatus::Failed | JobStatus::Canceled
        )
    }
}

/// Why a job attempt ended without a result.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JobErrorKind {
    /// The run (or its samples) was deleted before the job ran.
    RunMissing,
    /// The stored run cannot be read back.
    Corrupt,
    /// The recording cannot be analysed with these parameters.
    Analysis,
    /// The analysis failed unexpectedly (a panic, a lost thread).
    Internal,
    /// The database failed while the job ran.
    Storage,
    /// The worker stopped heartbeating on every attempt.
    LeaseExpired,
    /// The server stopped while running the job, too many times.
    Interrupted,
}

/// A job's error as stored and served: `{"type", "title", "detail"}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JobError {
    #[serde(rename = "type")]
    pub kind: JobErrorKind,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub title: Option<String>,
    pub detail: String,
}

impl JobError {
    /// An error of the analysis itself (titled "analysis failed").
    pub fn analysis(kind: JobErrorKind, detail: impl Into<String>) -> Self {
        JobError {
            kind,
            title: Some("analysis failed".into()),
            detail: detail.into(),
        }
    }

    /// The database failed during the attempt.
    pub fn storage(detail: impl Into<String>) -> Self {
        JobError {
            kind: JobErrorKind::Storage,
            title: Some("storage error".into()),
            detail: detail.into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_keep_the_client_text_of_taus_and_round_trip() {
        let p = JobParams {
            frame_s: 30.0,
            step_s: Some(10.0),
            taus: Some("0.1, 1,10".parse().unwrap()),
        };
        let text = serde_json::to_string(&p).unwrap();
        assert_eq!(text, r#"{"frame_s":30.0,"step_s":10.0,"taus":"0.1, 1,10"}"#);
        let back: JobParams = serde_json::from_str(&text).unwrap();
        assert_eq!(back, p);
        let a = back.analysis_params();
        assert_eq!(a.frame_s, 30.0);
        assert_eq!(a.taus, crate::allan::TauSpec::Seconds(vec![0.1, 1.0, 10.0]));
        assert_eq!(
            serde_json::to_string(&JobParams::frames_of(20.0)).unwrap(),
            r#"{"frame_s":20.0}"#
        );
    }

    #[test]
    fn stored_params_with_a_bad_tau_grid_do_not_parse() {
        let e = serde_json::from_str::<JobParams>(r#"{"frame_s":20.0,"taus":"log:0"}"#);
        assert!(e.is_err());
    }

    #[test]
    fn errors_read_what_sql_writes() {
        let e: JobError =
            serde_json::from_str(r#"{"type":"lease_expired","detail":"stopped"}"#).unwrap();
        assert_eq!(e.kind, JobErrorKind::LeaseExpired);
        assert_eq!(e.title, None);
        let a = JobError::analysis(JobErrorKind::Analysis, "too short");
        assert_eq!(
            serde_json::to_string(&a).unwrap(),
            r#"{"type":"analysis","title":"analysis failed","detail":"too short"}"#
        );
    }
}
