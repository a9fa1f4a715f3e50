//! A job's analysis as the store keeps it: per-frame rows with absolute
//! times.

use crate::analysis::AnalysisReport;
use crate::storage::FrameRow;

/// The rows of every frame of every axis, timed from the run's start.
pub fn frame_rows(report: &AnalysisReport, started_us: i64) -> Vec<FrameRow> {
    report
        .axes
        .iter()
        .flat_map(|axis| {
            axis.frames.iter().map(move |f| FrameRow {
                axis: axis.name.clone(),
                frame_index: f.index as i64,
                start_s: f.start_s,
                end_s: f.end_s,
                t_us: started_us + (f.centre_s * 1e6).round() as i64,
                values: f.coefficients.to_array(),
                std_errors: f
                    .std_error
                    .as_ref()
                    .map_or([f64::NAN; 5], |se| se.to_array()),
            })
        })
        .collect()
}
