//! Chart inputs taken from a stored analysis ([`StoredReport`], the view
//! of the document that `gyrocast analyze` prints and `GET
//! /v1/runs/{id}/analysis` serves). Missing values are NaN, which the
//! charts skip.

use super::allan::AllanChart;
use super::series::{SeriesChart, SeriesLine};
use crate::analysis::{AxisChoiceError, StoredReport};
use crate::fit::Term;

/// Why chart inputs could not be read from an analysis.
pub type StoredChartError = AxisChoiceError;

/// The whole-run Allan chart of `axis` (the first axis if `None`) of an
/// analysis.
pub fn allan_of_report(
    report: &StoredReport,
    axis: Option<&str>,
    title: &str,
) -> Result<AllanChart, StoredChartError> {
    let a = report.axes_named(axis)?[0];
    Ok(AllanChart {
        title: title.to_string(),
        tau_s: a.allan.tau_s.clone(),
        adev: a.allan.adev.clone(),
        adev_lo: a.allan.adev_lo.clone(),
        adev_hi: a.allan.adev_hi.clone(),
        coefficients: a.coefficients.as_ref().map(|c| c.to_coefficients()),
        ..AllanChart::default()
    })
}

/// The per-frame chart of coefficient `term` of an analysis: one line for
/// `axis`, or one per axis if `None`.
pub fn frames_of_report(
    report: &StoredReport,
    term: Term,
    axis: Option<&str>,
    title: &str,
) -> Result<SeriesChart, StoredChartError> {
    let mut chart = SeriesChart::for_term(title, term);
    for a in report.axes_named(axis)? {
        chart.lines.push(SeriesLine {
            name: a.name.clone(),
            x: a.frames.iter().map(|f| f.centre_s).collect(),
            y: a.frames
                .iter()
                .map(|f| f.coefficients.get(term).unwrap_or(f64::NAN))
                .collect(),
        });
    }
    Ok(chart)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::allan::AllanCurve;
    use crate::analysis::FrameReport;
    use crate::chart::Size;
    use crate::chart::test_support::*;
    use crate::fit::Coefficients;
    use serde_json::json;

    fn analysis() -> StoredReport {
        StoredReport::from_json(&analysis_json()).unwrap()
    }

    fn analysis_json() -> String {
        let curve = AllanCurve {
            tau_s: vec![0.01, 0.1, 1.0, 10.0, 100.0],
            m: vec![1, 10, 100, 1000, 10000],
            adev: vec![30.0, 3.0, 0.35, 0.1, 0.08],
            adev_lo: vec![29.0, 2.9, 0.33, 0.09, 0.06],
            adev_hi: vec![31.0, 3.1, 0.37, 0.11, f64::INFINITY],
            n_terms: vec![1; 5],
            alpha: vec![0; 5],
            edf: vec![1.0; 5],
            n_phase: 100_001,
        };
        let coefs = Coefficients {
            q: 0.1,
            n: 0.005,
            b: 0.1,
            ..Coefficients::default()
        };
        let frames: Vec<FrameReport> = (0..5)
            .map(|i| FrameReport {
                index: i,
                start_s: 20.0 * i as f64,
                end_s: 20.0 * i as f64 + 20.0,
                centre_s: 20.0 * i as f64 + 10.0,
                coefficients: Coefficients {
                    n: if i == 2 { f64::NAN } else { 0.005 },
                    ..coefs
                },
                ..FrameReport::default()
            })
            .collect();
        // The report's own serialisation of its parts, as stored.
        json!({
            "sample_rate_hz": 100.0,
            "axes": [
                {"name": "x", "allan": curve, "coefficients": coefs, "fit": {}, "frames": frames},
                {"name": "y", "allan": curve, "coefficients": coefs, "fit": {}, "frames": frames},
            ],
            "warnings": [],
        })
        .to_string()
    }

    #[test]
    fn reads_the_allan_chart_of_an_axis() {
        let json = analysis_json();
        assert!(json.contains("null"), "infinite bound stored as null");
        let c = allan_of_report(&analysis(), Some("y"), "SN-1 run 3 y").unwrap();
        assert_eq!(c.tau_s.len(), 5);
        assert!(c.adev_hi[4].is_nan());
        assert_eq!(c.coefficients.unwrap().n, 0.005);
        let svg = c.render(Size::DEFAULT);
        let doc = parse(&svg);
        assert_eq!(by_class(&doc, "gc-point").count(), 5);
        assert!(all_text(&doc).iter().any(|t| t == "N = 0.00500 deg/√h"));
        let first = allan_of_report(&analysis(), None, "").unwrap();
        assert_eq!(first.adev, c.adev);
    }

    #[test]
    fn reads_the_frames_of_one_or_all_axes() {
        let report = analysis();
        let c = frames_of_report(&report, Term::N, None, "").unwrap();
        assert_eq!(c.lines.len(), 2);
        assert_eq!(c.lines[0].x, [10.0, 30.0, 50.0, 70.0, 90.0]);
        assert!(c.lines[0].y[2].is_nan());
        assert_eq!(c.y_unit, "deg/sqrt(h)");
        let one = frames_of_report(&report, Term::B, Some("x"), "").unwrap();
        assert_eq!(one.lines.len(), 1);
        assert_eq!(one.lines[0].y, [0.1; 5]);
        let doc_text = one.render(Size::DEFAULT);
        assert!(all_text(&parse(&doc_text)).iter().any(|t| t == "B (deg/h)"));
    }

    #[test]
    fn errors_name_the_problem() {
        let e = allan_of_report(&analysis(), Some("z"), "").unwrap_err();
        assert_eq!(
            e,
            StoredChartError::UnknownAxis {
                axis: "z".into(),
                available: "x, y".into()
            }
        );
        assert!(e.to_string().contains("x, y"));
        let empty = StoredReport::from_json(r#"{"axes": []}"#).unwrap();
        assert_eq!(
            allan_of_report(&empty, None, "").unwrap_err(),
            StoredChartError::NoAxes
        );
    }
}
