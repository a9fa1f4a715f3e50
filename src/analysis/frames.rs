//! The rectangular time frames of the dynamic Allan variance (paper §2.1):
//! frames of `frame_s` seconds, back to back unless a step is given, each
//! analysed as if static and labelled with its centre time.

use serde::Serialize;
use thiserror::Error;

use super::AnalysisError;

/// Fewest samples a frame may hold: below this the Allan curve has too few
/// taus for a five-term fit to mean anything.
pub const MIN_FRAME_SAMPLES: usize = 64;

/// One frame: samples `start .. start + len` of the recording.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Frame {
    pub index: usize,
    pub start: usize,
    pub len: usize,
    pub start_s: f64,
    pub end_s: f64,
}

impl Frame {
    /// The frame's centre, s: the time its coefficients are reported at.
    pub fn centre_s(&self) -> f64 {
        0.5 * (self.start_s + self.end_s)
    }
}

/// Most frames per axis one analysis may have: beyond it the per-frame
/// series is finer than any forecast needs and the job's time and the
/// history's size grow without bound.
pub const MAX_FRAMES: usize = 100_000;

/// Most frames one analysis may have over all its axes: the bound on a
/// job's memory, run time and stored rows (three axes at [`MAX_FRAMES`]).
pub const MAX_JOB_FRAMES: usize = 3 * MAX_FRAMES;

/// A frame layout over the bound on one job's work.
#[derive(Debug, Clone, PartialEq, Error)]
#[error(
    "{step_s} s steps make {per_axis} frames per axis, {total} over {axes} axes; \
     at most {MAX_FRAMES} per axis and {MAX_JOB_FRAMES} per job are analysed: use a longer step"
)]
pub struct TooManyFrames {
    /// The parameter that set the step: `step_s`, or `frame_s` when
    /// frames are back to back.
    pub name: &'static str,
    pub step_s: f64,
    pub per_axis: usize,
    pub axes: usize,
    pub total: usize,
}

/// A step between frames shorter than one sample.
#[derive(Debug, Clone, PartialEq, Error)]
#[error(
    "{step_s} s is shorter than one sample at {fs} Hz; frames step by whole samples, at least {} s",
    1.0 / fs
)]
pub struct StepBelowSample {
    pub step_s: f64,
    pub fs: f64,
}

/// A checked layout of frames: how many, how long and how far apart, in
/// samples. Checking a request needs only this; the frames themselves are
/// laid once, by the analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameLayout {
    /// Frames per axis.
    pub count: usize,
    /// Samples per frame.
    pub len: usize,
    /// Samples from one frame's start to the next.
    pub step: usize,
    pub fs: f64,
}

impl FrameLayout {
    /// The frames, in order.
    pub fn frames(&self) -> impl Iterator<Item = Frame> + '_ {
        (0..self.count).map(|index| {
            let start = index * self.step;
            Frame {
                index,
                start,
                len: self.len,
                start_s: start as f64 / self.fs,
                end_s: (start + self.len) as f64 / self.fs,
            }
        })
    }
}

/// Lays whole frames over `n_samples` samples at `fs` Hz, for a recording
/// of `axes` axes. A partial frame at the end is dropped. Frames start at
/// whole samples, so a step shorter than one sample is refused, and so is
/// a layout over [`MAX_FRAMES`] per axis or [`MAX_JOB_FRAMES`] in all.
pub fn frames(
    n_samples: usize,
    fs: f64,
    axes: usize,
    frame_s: f64,
    step_s: Option<f64>,
) -> Result<Vec<Frame>, AnalysisError> {
    Ok(layout(n_samples, fs, axes, frame_s, step_s)?
        .frames()
        .collect())
}

/// Checks the frames [`frames`] would lay, without laying them.
pub fn layout(
    n_samples: usize,
    fs: f64,
    axes: usize,
    frame_s: f64,
    step_s: Option<f64>,
) -> Result<FrameLayout, AnalysisError> {
    if !(frame_s.is_finite() && frame_s > 0.0) {
        return Err(AnalysisError::BadParameter {
            name: "frame_s",
            message: format!("must be a positive number of seconds, got {frame_s}"),
        });
    }
    let step_name = if step_s.is_some() {
        "step_s"
    } else {
        "frame_s"
    };
    let step_s = step_s.unwrap_or(frame_s);
    if !(step_s.is_finite() && step_s > 0.0) {
        return Err(AnalysisError::BadParameter {
            name: "step_s",
            message: format!("must be a positive number of seconds, got {step_s}"),
        });
    }
    let len = (frame_s * fs).round();
    if len < MIN_FRAME_SAMPLES as f64 {
        return Err(AnalysisError::BadParameter {
            name: "frame_s",
            message: format!(
                "{frame_s} s at {fs} Hz is {len} samples; a frame needs at least {MIN_FRAME_SAMPLES}"
            ),
        });
    }
    if len > n_samples as f64 {
        return Err(AnalysisError::TooShortForFrame {
            n_samples,
            duration_s: n_samples as f64 / fs,
            frame_s,
        });
    }
    // A relative slack for decimal steps: 0.002 s at 500 Hz is one sample
    // even when the product rounds just below 1.
    if step_s * fs < 1.0 - 1e-9 {
        return Err(StepBelowSample { step_s, fs }.into());
    }
    let len = len as usize;
    let step = ((step_s * fs).round() as usize).max(1);
    let count = (n_samples - len) / step + 1;
    let total = count.saturating_mul(axes.max(1));
    if count > MAX_FRAMES || total > MAX_JOB_FRAMES {
        return Err(TooManyFrames {
            name: step_name,
            step_s,
            per_axis: count,
            axes: axes.max(1),
            total,
        }
        .into());
    }
    Ok(FrameLayout {
        count,
        len,
        step,
        fs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_layout_gives_back_to_back_frames() {
        // 930 000 samples at 500 Hz in 20 s frames (paper §4): 93 whole frames.
        let f = frames(930_000, 500.0, 3, 20.0, None).unwrap();
        assert_eq!(f.len(), 93);
        assert_eq!(f[1].start, 10_000);
        assert_eq!((f[2].start_s, f[2].end_s), (40.0, 60.0));
        assert_eq!(f[0].centre_s(), 10.0);
    }

    #[test]
    fn overlapping_frames_and_bad_parameters() {
        let f = frames(1000, 10.0, 1, 20.0, Some(5.0)).unwrap();
        assert_eq!(f.len(), (1000 - 200) / 50 + 1);
        assert!(frames(100, 10.0, 1, 20.0, None).is_err());
        assert!(frames(1000, 10.0, 1, 0.0, None).is_err());
        assert!(frames(1000, 10.0, 1, 20.0, Some(-1.0)).is_err());
        assert!(frames(1000, 10.0, 1, 1.0, None).is_err());
    }

    #[test]
    fn work_per_job_is_bounded() {
        // The audit's request: 120 s at 500 Hz, 3 axes, step 0.001 s.
        let n = 60_000;
        for tiny in [0.001, 1e-300, 5e-324] {
            match frames(n, 500.0, 3, 20.0, Some(tiny)) {
                Err(AnalysisError::StepBelowSample(_)) => {}
                other => panic!("step {tiny}: {other:?}"),
            }
        }
        // One sample is the finest step: 50 001 frames per axis, 150 003
        // over three axes, within both caps.
        assert_eq!(
            frames(n, 500.0, 3, 20.0, Some(0.002)).unwrap().len(),
            50_001
        );
        // 1 kHz for 200 s in one-sample steps: 180 001 frames per axis.
        let err = frames(200_000, 1000.0, 1, 20.0, Some(0.001)).unwrap_err();
        assert!(
            matches!(
                &err,
                AnalysisError::TooManyFrames(TooManyFrames {
                    name: "step_s",
                    per_axis: 180_001,
                    axes: 1,
                    ..
                })
            ),
            "{err:?}"
        );
        assert!(err.to_string().contains("180001 frames per axis"), "{err}");
        // Under the per-axis cap but over the per-job one: 8 axes x 50 001.
        let err = frames(n, 500.0, 8, 20.0, Some(0.002)).unwrap_err();
        assert!(
            matches!(&err, AnalysisError::TooManyFrames(t) if t.total == 400_008),
            "{err:?}"
        );
        // Without a step, frame_s sets the count and is the parameter named.
        let err = frames(100_000_000, 1000.0, 1, 0.064, None).unwrap_err();
        assert!(
            matches!(&err, AnalysisError::TooManyFrames(t) if t.name == "frame_s"),
            "{err:?}"
        );
    }
}
