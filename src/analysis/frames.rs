//! The rectangular time frames of the dynamic Allan variance (paper §2.1):
//! frames of `frame_s` seconds, back to back unless a step is given, each
//! analysed as if static and labelled with its centre time.

use serde::Serialize;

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

/// Lays whole frames over `n_samples` samples at `fs` Hz. A partial frame
/// at the end is dropped.
/// Most frames per axis one analysis may have: beyond it the per-frame
/// series is finer than any forecast needs and the job's time and the
/// history's size grow without bound.
pub const MAX_FRAMES: usize = 100_000;

pub fn frames(
    n_samples: usize,
    fs: f64,
    frame_s: f64,
    step_s: Option<f64>,
) -> Result<Vec<Frame>, AnalysisError> {
    if !(frame_s.is_finite() && frame_s > 0.0) {
        return Err(AnalysisError::BadParameter {
            name: "frame_s",
            message: format!("must be a positive number of seconds, got {frame_s}"),
        });
    }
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
    let len = len as usize;
    let step = ((step_s * fs).round() as usize).max(1);
    let count = (n_samples - len) / step + 1;
    if count > MAX_FRAMES {
        return Err(AnalysisError::BadParameter {
            name: "step_s",
            message: format!(
                "{step_s} s steps make {count} frames per axis; at most {MAX_FRAMES} are analysed, \
                 use a longer step"
            ),
        });
    }
    Ok((0..count)
        .map(|index| {
            let start = index * step;
            Frame {
                index,
                start,
                len,
                start_s: start as f64 / fs,
                end_s: (start + len) as f64 / fs,
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_layout_gives_back_to_back_frames() {
        // 930 000 samples at 500 Hz in 20 s frames (paper §4): 93 whole frames.
        let f = frames(930_000, 500.0, 20.0, None).unwrap();
        assert_eq!(f.len(), 93);
        assert_eq!(f[1].start, 10_000);
        assert_eq!((f[2].start_s, f[2].end_s), (40.0, 60.0));
        assert_eq!(f[0].centre_s(), 10.0);
    }

    #[test]
    fn overlapping_frames_and_bad_parameters() {
        let f = frames(1000, 10.0, 20.0, Some(5.0)).unwrap();
        assert_eq!(f.len(), (1000 - 200) / 50 + 1);
        assert!(frames(100, 10.0, 20.0, None).is_err());
        assert!(frames(1000, 10.0, 0.0, None).is_err());
        assert!(frames(1000, 10.0, 20.0, Some(-1.0)).is_err());
        assert!(frames(1000, 10.0, 1.0, None).is_err());
    }
}
