//! The short table `gyrocast analyze` prints on a terminal: per axis the
//! whole-run coefficients with their 68.3 % intervals and units, the
//! spread of per-frame N, and the warnings. The full report is the JSON of
//! `--json` (or of any pipe).

use std::fmt::Write;

use crate::analysis::AnalysisReport;
use crate::fit::Term;

/// Warnings shown before the rest is left to the JSON.
const MAX_WARNINGS: usize = 8;

/// The summary of `report`, read from `file`.
pub fn summary(file: &str, report: &AnalysisReport) -> String {
    let mut out = String::new();
    let frames = report.axes.first().map_or(0, |a| a.frames.len());
    let _ = writeln!(
        out,
        "{file}: {} at {} Hz, {} samples ({} s); {}",
        count(report.axes.len(), "axis", "axes"),
        report.sample_rate_hz,
        report.n_samples,
        significant(report.duration_s),
        if frames == 0 {
            "no frames".to_string()
        } else {
            format!(
                "{} of {} s",
                count(frames, "frame", "frames"),
                report.frame_s
            )
        }
    );
    if let Some(t) = &report.timing {
        let _ = writeln!(
            out,
            "time column: {}, steps jitter {} s RMS (worst {} s), {}",
            match t.rate_source {
                crate::recording::RateSource::TimeColumn => "gives the rate",
                crate::recording::RateSource::Declared => "agrees with the rate given",
            },
            significant(t.jitter_rms_s),
            significant(t.jitter_max_s),
            count(t.gaps.len(), "gap", "gaps")
        );
    }
    let mut rows = vec![
        std::iter::once("axis".to_string())
            .chain(
                Term::ALL
                    .iter()
                    .map(|t| format!("{} ({})", t.name(), t.unit())),
            )
            .collect::<Vec<_>>(),
    ];
    for axis in &report.axes {
        let mut row = vec![axis.name.clone()];
        for t in Term::ALL {
            let value = axis.fit.coefficients.get(t);
            row.push(if value.is_finite() {
                match axis.fit.interval_68.get(&t) {
                    Some([lo, hi]) => format!(
                        "{} [{}, {}]",
                        significant(value),
                        significant(*lo),
                        significant(*hi)
                    ),
                    None => significant(value),
                }
            } else {
                "-".to_string()
            });
        }
        rows.push(row);
    }
    out.push_str("whole run, 68.3 % intervals in brackets; - = not resolved (see warnings)\n");
    out.push_str(&aligned(&rows));
    for axis in &report.axes {
        let mut n: Vec<f64> = axis
            .frames
            .iter()
            .map(|f| f.coefficients.get(Term::N))
            .filter(|v| v.is_finite())
            .collect();
        if n.is_empty() {
            continue;
        }
        n.sort_by(f64::total_cmp);
        let _ = writeln!(
            out,
            "axis {}: per-frame N {} to {} deg/sqrt(h), median {}, resolved in {} of {}",
            axis.name,
            significant(n[0]),
            significant(n[n.len() - 1]),
            significant(n[n.len() / 2]),
            n.len(),
            count(axis.frames.len(), "frame", "frames")
        );
    }
    for axis in &report.axes {
        let Some(d) = &axis.deviation else { continue };
        let c = &d.curve;
        let lowest = (0..c.dev.len()).min_by(|&a, &b| c.dev[a].total_cmp(&c.dev[b]));
        if let Some(i) = lowest {
            let _ = writeln!(
                out,
                "axis {}: {} over {} from {} to {} s, lowest {} {} [{}, {}] at {} s",
                axis.name,
                c.deviation,
                count(c.tau_s.len(), "tau", "taus"),
                significant(c.tau_s[0]),
                significant(c.tau_s[c.tau_s.len() - 1]),
                significant(c.dev[i]),
                d.unit,
                significant(c.lo[i]),
                significant(c.hi[i]),
                significant(c.tau_s[i])
            );
        }
    }
    if !report.warnings.is_empty() {
        let _ = writeln!(out, "warnings:");
        for w in report.warnings.iter().take(MAX_WARNINGS) {
            let _ = writeln!(out, "  - {w}");
        }
        if report.warnings.len() > MAX_WARNINGS {
            let _ = writeln!(
                out,
                "  ... and {} more",
                report.warnings.len() - MAX_WARNINGS
            );
        }
    }
    out.push_str("the full report (curves, frames, standard errors): --json, or pipe the output\n");
    out
}

/// Four significant digits, without an exponent in the usual range.
fn significant(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let magnitude = v.abs().log10().floor() as i32;
    if !(-4..6).contains(&magnitude) {
        return format!("{v:.3e}");
    }
    let decimals = (3 - magnitude).max(0) as usize;
    format!("{v:.decimals$}")
}

fn count(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// Columns padded to their widest cell, two spaces apart.
fn aligned(rows: &[Vec<String>]) -> String {
    let columns = rows.iter().map(Vec::len).max().unwrap_or(0);
    let widths: Vec<usize> = (0..columns)
        .map(|c| {
            rows.iter()
                .filter_map(|r| r.get(c))
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut out = String::new();
    for row in rows {
        let line: Vec<String> = row
            .iter()
            .enumerate()
            .map(|(c, cell)| format!("{cell:<width$}", width = widths[c]))
            .collect();
        out.push_str(line.join("  ").trim_end());
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::{AnalysisParams, analyze};
    use crate::recording::{Axis, InputKind, Recording, Signal, Unit};

    #[test]
    fn the_table_has_every_term_with_its_unit_and_dashes_for_unresolved() {
        // White rate noise: N resolved, the others not.
        let mut state = 7u64;
        let values: Vec<f64> = (0..6000)
            .map(|_| {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect();
        let rec = Recording {
            sample_rate_hz: 100.0,
            kind: InputKind::Rate,
            unit: Unit::DegPerH,
            signal: Signal::RateDph,
            axes: vec![Axis {
                name: "gx".into(),
                values,
            }],
            timing: None,
        };
        let params = AnalysisParams {
            frame_s: 10.0,
            ..AnalysisParams::default()
        };
        let report = analyze(&rec, &params, &|_| {}).unwrap();
        let text = summary("log.csv", &report);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines[0],
            "log.csv: 1 axis at 100 Hz, 6000 samples (60.00 s); 6 frames of 10 s"
        );
        for header in ["Q (arcsec)", "N (deg/sqrt(h))", "B (deg/h)", "R (deg/h^2)"] {
            assert!(lines[2].contains(header), "{}", lines[2]);
        }
        let row = lines[3];
        assert!(row.starts_with("gx  "), "{row}");
        let n = report.axes[0].fit.coefficients.get(Term::N);
        let [lo, hi] = report.axes[0].fit.interval_68[&Term::N];
        assert!(
            row.contains(&format!(
                "{} [{}, {}]",
                significant(n),
                significant(lo),
                significant(hi)
            )),
            "{row}"
        );
        assert!(row.trim_end().ends_with('-'), "{row}");
        assert!(text.contains("axis gx: per-frame N"), "{text}");
        assert!(
            text.contains("warnings:\n  - axis gx, whole run: "),
            "{text}"
        );
        assert!(text.ends_with("--json, or pipe the output\n"));
    }

    #[test]
    fn numbers_keep_four_significant_digits() {
        assert_eq!(significant(0.006523), "0.006523");
        assert_eq!(significant(35.37), "35.37");
        assert_eq!(significant(12345.6), "12346");
        assert_eq!(significant(0.00001234), "1.234e-5");
        assert_eq!(significant(f64::NAN), "NaN");
    }
}
