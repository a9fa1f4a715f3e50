//! What to do with a recording whose time column has gaps (steps over 1.5
//! sample periods): refuse it, the default, since an Allan variance taken
//! across a gap mixes samples that are not one period apart; or split it
//! into its gap-free stretches, each analysed as a recording of its own
//! and stored as its own run.

use std::str::FromStr;

use super::{Recording, RecordingError, TimingReport};

/// `--gaps` / `gaps=`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum GapPolicy {
    /// A recording with gaps is an error that says where they are.
    #[default]
    Refuse,
    /// Each gap-free stretch is a recording of its own.
    Split,
}

impl GapPolicy {
    pub fn as_str(self) -> &'static str {
        match self {
            GapPolicy::Refuse => "refuse",
            GapPolicy::Split => "split",
        }
    }
}

impl FromStr for GapPolicy {
    type Err = RecordingError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "refuse" => Ok(GapPolicy::Refuse),
            "split" => Ok(GapPolicy::Split),
            _ => Err(RecordingError::UnknownGapPolicy(s.to_string())),
        }
    }
}

/// One gap-free stretch of a split recording.
#[derive(Debug, Clone, PartialEq)]
pub struct Stretch {
    /// Its first sample's time, s after the recording's first sample.
    pub offset_s: f64,
    pub rec: Recording,
}

/// A stretch left out for being shorter than the caller's minimum.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Dropped {
    /// Its first sample's time, s after the recording's first sample.
    pub offset_s: f64,
    pub n_samples: usize,
}

/// The gap-free stretches of `rec` with at least `min_samples` samples
/// each, and those left out; a recording without gaps is one stretch.
/// Each stretch keeps the rate and the time column's origin moved to its
/// first sample.
pub fn split_at_gaps(rec: Recording, min_samples: usize) -> (Vec<Stretch>, Vec<Dropped>) {
    let Some(timing) = rec.timing.clone().filter(|t| !t.gaps.is_empty()) else {
        return (vec![Stretch { offset_s: 0.0, rec }], Vec::new());
    };
    let n = rec.n_samples();
    // Stretch k runs from the sample after gap k-1 to the one before gap k.
    let mut bounds: Vec<(usize, f64)> = vec![(0, 0.0)];
    bounds.extend(timing.gaps.iter().map(|g| {
        (
            g.after_sample + 1,
            g.after_s + g.length_s + 1.0 / rec.sample_rate_hz,
        )
    }));
    let mut kept = Vec::new();
    let mut dropped = Vec::new();
    for (k, &(start, offset_s)) in bounds.iter().enumerate() {
        let end = bounds.get(k + 1).map_or(n, |b| b.0);
        let len = end.saturating_sub(start);
        if len < min_samples.max(1) {
            dropped.push(Dropped {
                offset_s,
                n_samples: len,
            });
            continue;
        }
        let part = Recording {
            sample_rate_hz: rec.sample_rate_hz,
            kind: rec.kind,
            unit: rec.unit,
            signal: rec.signal,
            axes: rec
                .axes
                .iter()
                .map(|a| super::Axis {
                    name: a.name.clone(),
                    values: a.values[start..end].to_vec(),
                })
                .collect(),
            timing: Some(TimingReport {
                starts_at_unix_s: timing.starts_at_unix_s.map(|t0| t0 + offset_s),
                gaps: Vec::new(),
                ..timing.clone()
            }),
        };
        kept.push(Stretch {
            offset_s,
            rec: part,
        });
    }
    (kept, dropped)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::{InputKind, RecordingOptions, Table, Unit};

    /// 100 Hz samples 0, 1, 2, ... with the time column jumping at the
    /// given sample indices by the given extra seconds.
    fn gapped(n: usize, jumps: &[(usize, f64)], origin: Option<f64>) -> Recording {
        let mut extra = 0.0;
        let time: Vec<f64> = (0..n)
            .map(|i| {
                if let Some(&(_, s)) = jumps.iter().find(|(at, _)| *at == i) {
                    extra += s;
                }
                i as f64 * 0.01 + extra
            })
            .collect();
        let table = Table {
            names: vec!["x".into()],
            columns: vec![(0..n).map(|i| i as f64).collect()],
            time: Some(time),
            time_origin_s: origin,
        };
        let opts = RecordingOptions {
            sample_rate_hz: Some(100.0),
            kind: InputKind::Rate,
            unit: Unit::DegPerH,
            min_samples: 0,
            gaps: GapPolicy::Split,
        };
        Recording::from_table(table, &opts).unwrap()
    }

    #[test]
    fn stretches_start_after_each_gap_at_their_own_time() {
        // Gaps of 2 s before sample 300 and of 0.5 s before sample 700.
        let rec = gapped(1000, &[(300, 2.0), (700, 0.5)], Some(1.7e9));
        let (parts, dropped) = split_at_gaps(rec, 50);
        assert!(dropped.is_empty());
        let firsts: Vec<f64> = parts.iter().map(|p| p.rec.axes[0].values[0]).collect();
        assert_eq!(firsts, [0.0, 300.0, 700.0]);
        let lens: Vec<usize> = parts.iter().map(|p| p.rec.n_samples()).collect();
        assert_eq!(lens, [300, 400, 300]);
        for (p, want) in parts.iter().zip([0.0, 5.0, 9.5]) {
            assert!((p.offset_s - want).abs() < 1e-9, "{} vs {want}", p.offset_s);
            let start = p.rec.timing.as_ref().unwrap().starts_at_unix_s.unwrap();
            assert!((start - 1.7e9 - want).abs() < 1e-6);
            assert!(p.rec.timing.as_ref().unwrap().gaps.is_empty());
            assert_eq!(p.rec.sample_rate_hz, 100.0);
        }
    }

    #[test]
    fn short_stretches_are_left_out_and_listed() {
        let rec = gapped(1000, &[(20, 1.0)], None);
        let (parts, dropped) = split_at_gaps(rec, 100);
        assert_eq!(parts.len(), 1);
        assert_eq!(parts[0].rec.n_samples(), 980);
        assert!((parts[0].offset_s - 1.2).abs() < 1e-9);
        assert_eq!(
            dropped,
            [Dropped {
                offset_s: 0.0,
                n_samples: 20
            }]
        );
    }

    #[test]
    fn a_recording_without_gaps_is_one_stretch() {
        let rec = gapped(500, &[], None);
        let (parts, dropped) = split_at_gaps(rec.clone(), 10);
        assert_eq!(parts, [Stretch { offset_s: 0.0, rec }]);
        assert!(dropped.is_empty());
    }

    #[test]
    fn policies_parse() {
        assert_eq!("split".parse(), Ok(GapPolicy::Split));
        assert_eq!(" Refuse".parse(), Ok(GapPolicy::Refuse));
        assert!("drop".parse::<GapPolicy>().is_err());
    }
}
