//! Bad-value (outlier) and breakpoint detection in a short coefficient
//! series (paper section 3.2, step 1).
//!
//! Multiscale view (Mallat & Hwang 1992, *Singularity detection and
//! processing with wavelets*): an isolated bad value is a finest-scale
//! event, two adjacent Haar details of opposite sign whose size halves at
//! each coarser scale; a step persists, its Haar detail (difference of
//! adjacent block means) grows with the block length. The detector
//!
//! 1. measures noise on the finest undecimated detail of the chosen
//!    wavelet, median-centred so that a linear trend does not count, with
//!    the biweight midvariance (robust like the MAD of Donoho & Johnstone
//!    1994, sec. 4.2, but far less variable on 20 points);
//! 2. scores every point as a spike, `x_i` against the mean of its nearest
//!    `2 spike_window` neighbours, and every boundary as a step, the
//!    difference of the means of up to `step_window` points on each side,
//!    with the same sign at every finer dyadic block length; each score is
//!    divided by its own noise standard deviation, sigma being re-estimated
//!    without the coefficients the candidate and earlier findings touch
//!    (externally studentised);
//! 3. greedily accepts the largest score while it reaches `k_sigma`,
//!    replacing an accepted bad value by its neighbour mean and removing an
//!    accepted step from the rest of the series before rescoring;
//! 4. repeats 2-3 on the series detrended by the common slope of the
//!    segments found (bad values left out) until the findings repeat, so a
//!    slow trend is not read as steps and steps do not bias the trend.

use serde::{Deserialize, Serialize};

use super::threshold::{MAD_CONSISTENCY, mad_sigma, median};
use super::{Wavelet, WaveletError, check_finite};

/// Shortest series [`detect_anomalies`] accepts.
pub const MIN_DETECT_LEN: usize = 4;

/// Parameters of [`detect_anomalies`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DetectParams {
    /// Wavelet whose finest-scale detail yields the noise scale.
    pub wavelet: String,
    /// Detection threshold in noise standard deviations.
    pub k_sigma: f64,
    /// Neighbours per side whose mean is the local level of a point.
    pub spike_window: usize,
    /// Largest block (points per side) compared across a boundary.
    pub step_window: usize,
    /// Fewest points a level must hold on each side of a breakpoint; a
    /// shorter run at an end is indistinguishable from bad values.
    pub min_segment: usize,
}

impl Default for DetectParams {
    /// * `wavelet = "haar"`: the shortest filter, so one bad value touches
    ///   only two finest details and the noise scale stays robust on 20
    ///   points (db10 would let one bad value touch 20 of them).
    /// * `k_sigma = 5`: a wrongly flagged bad value or breakpoint reshapes
    ///   the GM(1,1) input, so false alarms weigh more than misses. Measured
    ///   (`tests/wavelet_detect.rs`, white noise + trend + curvature): about
    ///   1.4 % of 20-point series, 0.1 % of 60-point and 0.06 % of
    ///   200-point series raise anything (10 000 seeds each); 6-sigma steps are found > 95 % of the time,
    ///   6-sigma spikes about 60-70 %, 8-sigma spikes > 90 %. Lower it
    ///   (e.g. 4.5) for more sensitivity at a few % false alarms.
    /// * `spike_window = 3`: six neighbours give the local level a variance
    ///   of sigma^2 / 6, close to the limit, while staying local.
    /// * `step_window = 4`: Haar level 3 (4-point blocks), a step scores
    ///   `sqrt(2) step / sigma`, yet 20-point series still have 13 interior
    ///   boundaries at full width.
    /// * `min_segment = 2`: the least run that is not a single bad value.
    fn default() -> Self {
        DetectParams {
            wavelet: "haar".to_string(),
            k_sigma: 5.0,
            spike_window: 3,
            step_window: 4,
            min_segment: 2,
        }
    }
}

/// A level change between `index - 1` and `index`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Breakpoint {
    /// First index of the new level.
    pub index: usize,
    /// Estimated level change (after minus before), in the input's units.
    pub step: f64,
}

/// Result of [`detect_anomalies`]; both lists are sorted by index.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Anomalies {
    /// Indices of isolated bad values.
    pub outliers: Vec<usize>,
    /// Level changes.
    pub breakpoints: Vec<Breakpoint>,
    /// Robust noise scale used, in the input's units (0 for an exactly
    /// constant or affine series, which has no anomalies).
    pub sigma: f64,
}

/// Detects bad values and breakpoints in `x` (see the module doc).
///
/// Errors: fewer than [`MIN_DETECT_LEN`] points (or than the wavelet's
/// filter length + 2), non-finite values, unknown wavelet, or invalid
/// parameters. A constant or exactly affine series gives empty lists.
pub fn detect_anomalies(x: &[f64], p: &DetectParams) -> Result<Anomalies, WaveletError> {
    validate(p)?;
    let w = Wavelet::by_name(&p.wavelet)?;
    let min = MIN_DETECT_LEN.max(w.filter_len() + 2);
    if x.len() < min {
        return Err(WaveletError::TooShort {
            param: "x",
            len: x.len(),
            min,
        });
    }
    check_finite(x, "x")?;
    // Centring makes the finest detail blind to a linear trend, so one noise
    // model serves every detrending pass.
    let noise = NoiseModel::new(x, &w);
    if noise.unmasked <= 0.0 {
        return Ok(Anomalies {
            outliers: vec![],
            breakpoints: vec![],
            sigma: 0.0,
        });
    }
    let mut slope = 0.0;
    let mut previous: Option<(Anomalies, Vec<f64>)> = None;
    for _ in 0..MAX_PASSES {
        let detrended: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, v)| v - slope * i as f64)
            .collect();
        let found = scan(&detrended, &noise, p);
        let converged = previous
            .as_ref()
            .is_some_and(|(prev, _)| same_indices(prev, &found));
        slope = common_slope(x, &found);
        previous = Some((found, detrended));
        if converged {
            break;
        }
    }
    let (mut found, detrended) = previous.unwrap_or((
        Anomalies {
            outliers: vec![],
            breakpoints: vec![],
            sigma: 0.0,
        },
        vec![],
    ));
    refine_steps(&detrended, &mut found, STEP_REFINE_FACTOR * p.step_window);
    Ok(found)
}

/// Most findings of one pass, whatever the length. Each costs a scan of
/// the whole series, so without a bound a long autocorrelated history
/// (overlapping frames: 36 000 points took minutes) costs O(n^2); a
/// series with this many bad values does not fit the few-bad-points model
/// anyway.
const MAX_FINDINGS: usize = 64;

/// Most detection passes (each detrends by the common slope of the
/// previous pass's segments); two or three suffice in practice.
const MAX_PASSES: usize = 5;

/// Reported steps average up to this many times `step_window` points per
/// side, within the neighbouring segments.
const STEP_REFINE_FACTOR: usize = 4;

/// Re-estimates each step from the (detrended) segment means on either
/// side, up to `reach` points each and bad values left out, which is less
/// noisy than the detection block.
fn refine_steps(y: &[f64], found: &mut Anomalies, reach: usize) {
    let cuts: Vec<usize> = found.breakpoints.iter().map(|b| b.index).collect();
    let mean = |lo: usize, hi: usize| {
        let v: Vec<f64> = (lo..hi)
            .filter(|i| found.outliers.binary_search(i).is_err())
            .map(|i| y[i])
            .collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let mut steps = Vec::with_capacity(cuts.len());
    for (k, &i) in cuts.iter().enumerate() {
        let prev = if k == 0 { 0 } else { cuts[k - 1] };
        let next = cuts.get(k + 1).copied().unwrap_or(y.len());
        let before = mean(prev.max(i.saturating_sub(reach)), i);
        let after = mean(i, next.min(i + reach));
        steps.push(before.zip(after).map(|(b, a)| a - b));
    }
    for (bp, s) in found.breakpoints.iter_mut().zip(steps) {
        if let Some(s) = s {
            bp.step = s;
        }
    }
}

fn same_indices(a: &Anomalies, b: &Anomalies) -> bool {
    a.outliers == b.outliers
        && a.breakpoints.len() == b.breakpoints.len()
        && a.breakpoints
            .iter()
            .zip(&b.breakpoints)
            .all(|(p, q)| p.index == q.index)
}

fn validate(p: &DetectParams) -> Result<(), WaveletError> {
    if !(p.k_sigma.is_finite() && p.k_sigma > 0.0) {
        return Err(WaveletError::InvalidParameter {
            param: "k_sigma",
            value: p.k_sigma,
            reason: "must be finite and positive",
        });
    }
    let windows = [
        ("spike_window", p.spike_window, 1, "must be at least 1"),
        ("step_window", p.step_window, 1, "must be at least 1"),
        ("min_segment", p.min_segment, 2, "must be at least 2"),
    ];
    for (param, value, least, reason) in windows {
        if value < least {
            return Err(WaveletError::InvalidParameter {
                param,
                value: value as f64,
                reason,
            });
        }
    }
    if p.min_segment > p.step_window {
        return Err(WaveletError::InvalidParameter {
            param: "min_segment",
            value: p.min_segment as f64,
            reason: "must not exceed step_window",
        });
    }
    Ok(())
}

/// Noise model: the finest undecimated ("valid") detail of the wavelet,
/// median-centred. Its unit-norm filter leaves white noise at scale sigma.
struct NoiseModel {
    centred: Vec<f64>,
    filter_len: usize,
    /// Scales at rounding level are no noise (an exact line raises nothing).
    floor: f64,
    /// The scale with nothing masked, asked for at every pass.
    unmasked: f64,
}

impl NoiseModel {
    fn new(x: &[f64], w: &Wavelet) -> NoiseModel {
        let detail: Vec<f64> = x
            .windows(w.filter_len())
            .map(|win| {
                win.iter()
                    .zip(w.dec_hi().iter().rev())
                    .map(|(v, h)| v * h)
                    .sum()
            })
            .collect();
        let centre = median(&detail).unwrap_or(0.0);
        let mut noise = NoiseModel {
            centred: detail.iter().map(|d| d - centre).collect(),
            filter_len: w.filter_len(),
            floor: 64.0 * f64::EPSILON * x.iter().fold(0.0_f64, |m, v| m.max(v.abs())),
            unmasked: 0.0,
        };
        noise.unmasked = noise.scale(&vec![false; noise.centred.len()]);
        noise
    }

    /// Marks the coefficients whose support holds point `i`.
    fn mark_point(&self, mask: &mut [bool], i: usize) {
        let first = (i + 1).saturating_sub(self.filter_len);
        mask.iter_mut()
            .take(i + 1)
            .skip(first)
            .for_each(|m| *m = true);
    }

    /// Marks the coefficients whose support straddles boundary `i`
    /// (between `i - 1` and `i`).
    fn mark_boundary(&self, mask: &mut [bool], i: usize) {
        let first = (i + 1).saturating_sub(self.filter_len);
        mask.iter_mut().take(i).skip(first).for_each(|m| *m = true);
    }

    /// Noise scale from the unmasked coefficients: the biweight midvariance
    /// (Mosteller & Tukey 1977; Beers, Flynn & Gebhardt 1990, AJ 100, eq. 9,
    /// tuning constant 9 MAD), far less variable than the MAD on 20 points.
    /// With MAD = 0 (quantised data, or constant with a few jumps) the
    /// Gaussian-consistent mean absolute value; 0 at rounding level.
    fn scale(&self, masked: &[bool]) -> f64 {
        let kept: Vec<f64> = self
            .centred
            .iter()
            .zip(masked)
            .filter(|(_, m)| !**m)
            .map(|(d, _)| *d)
            .collect();
        if kept.is_empty() {
            return 0.0;
        }
        let mad = mad_sigma(&kept) * MAD_CONSISTENCY;
        let mean_abs = kept.iter().map(|d| d.abs()).sum::<f64>() / kept.len() as f64;
        // When more than half the coefficients sit at (nearly) one value,
        // as in quantised or clustered series, the MAD collapses towards 0
        // and every other point would look like an outlier. For Gaussian
        // noise MAD / mean |d| is about 0.85, so 0.1 flags only that case.
        let s = if mad <= self.floor || mad < 0.1 * mean_abs {
            mean_abs * (std::f64::consts::PI / 2.0).sqrt()
        } else {
            let (mut num, mut den) = (0.0, 0.0);
            for d in &kept {
                let u = d / (9.0 * mad);
                if u.abs() < 1.0 {
                    let u2 = u * u;
                    num += d * d * (1.0 - u2).powi(4);
                    den += (1.0 - u2) * (1.0 - 5.0 * u2);
                }
            }
            (kept.len() as f64 * num).sqrt() / den.abs()
        };
        // Safety net for the same failure in milder form: under Gaussian
        // noise the biweight is about the standard deviation, so half of it
        // never binds, while a few outliers inflate the standard deviation
        // too little to hide themselves (a 20-sigma spike in 20 points
        // still scores above 8).
        let rms = (kept.iter().map(|d| d * d).sum::<f64>() / kept.len() as f64).sqrt();
        let s = s.max(0.5 * rms);
        if s.is_finite() && s > self.floor {
            s
        } else {
            0.0
        }
    }

    /// `value / sigma`, with a zero sigma meaning "no noise": anything above
    /// rounding level is then infinitely significant.
    fn z(&self, value: f64, sigma: f64) -> f64 {
        if sigma > 0.0 {
            value / sigma
        } else if value.abs() > self.floor {
            f64::INFINITY
        } else {
            0.0
        }
    }
}

/// One greedy detection pass on `y` (see the module doc, steps 2-3). Each
/// candidate is judged with sigma estimated without the coefficients it and
/// the earlier findings touch (an externally studentised score).
fn scan(y: &[f64], noise: &NoiseModel, p: &DetectParams) -> Anomalies {
    let n = y.len();
    let mut y = y.to_vec();
    let mut is_outlier = vec![false; n];
    let mut is_break = vec![false; n];
    let mut breakpoints = Vec::new();
    let mut masked = vec![false; noise.centred.len()];
    // The biweight barely moves when a few true outliers are masked; a
    // large drop means the masking is eating ordinary noise (correlated or
    // clustered series), which would otherwise cascade into flagging
    // everything. So sigma never falls below 0.7 of its unmasked value,
    // and a series that seems to need more than an eighth of its points
    // (or MAX_FINDINGS) flagged stops there: it does not fit the
    // few-bad-points model.
    let sigma_floor = 0.7 * noise.unmasked;
    let max_findings = (n / 8).clamp(2, MAX_FINDINGS);
    let sigma = |m: &[bool]| noise.scale(m).max(sigma_floor);
    for _ in 0..max_findings {
        let by_size =
            |a: &(f64, usize, f64), b: &(f64, usize, f64)| a.0.abs().total_cmp(&b.0.abs());
        let spike = (0..n)
            .filter(|&i| !is_outlier[i])
            .filter_map(|i| spike_score(&y, i, p.spike_window).map(|(r, lvl)| (r, i, lvl)))
            .max_by(by_size);
        let step = (1..n)
            .filter(|&i| !is_break[i])
            .filter_map(|i| step_score(&y, i, p).map(|(r, s)| (r, i, s)))
            .max_by(by_size);
        let spike_z = spike.map_or(0.0, |(r, i, _)| {
            let mut m = masked.clone();
            noise.mark_point(&mut m, i);
            noise.z(r, sigma(&m)).abs()
        });
        let step_z = step.map_or(0.0, |(r, i, _)| {
            let mut m = masked.clone();
            noise.mark_boundary(&mut m, i);
            noise.z(r, sigma(&m)).abs()
        });
        if spike_z.max(step_z) < p.k_sigma {
            break;
        }
        match (spike, step) {
            (Some((_, i, level)), _) if spike_z >= step_z => {
                is_outlier[i] = true;
                noise.mark_point(&mut masked, i);
                y[i] = level;
            }
            (_, Some((_, i, s))) => {
                is_break[i] = true;
                noise.mark_boundary(&mut masked, i);
                y.iter_mut().skip(i).for_each(|v| *v -= s);
                breakpoints.push(Breakpoint { index: i, step: s });
            }
            _ => break,
        }
    }
    breakpoints.sort_by_key(|b| b.index);
    let outliers = (0..n).filter(|&i| is_outlier[i]).collect();
    Anomalies {
        outliers,
        breakpoints,
        sigma: if masked.contains(&true) {
            sigma(&masked)
        } else {
            noise.unmasked.max(sigma_floor)
        },
    }
}

/// Spike score of point `i`: `(x_i - level) / sqrt(1 + 1/m)` and the level
/// (mean of the `m` nearest neighbours, `h` per side where possible), or
/// `None` when the finest Haar details on both sides of an interior point
/// do not flip sign as a spike's must.
fn spike_score(y: &[f64], i: usize, h: usize) -> Option<(f64, f64)> {
    let (before, after) = (i, y.len() - 1 - i);
    // h per side, the shortfall at an end borrowed from the other side.
    let left = (h + h.saturating_sub(after)).min(before);
    let right = (h + h.saturating_sub(before)).min(after);
    let m = left + right;
    if m == 0 {
        return None;
    }
    let level =
        (y[i - left..i].iter().sum::<f64>() + y[i + 1..=i + right].iter().sum::<f64>()) / m as f64;
    let r = y[i] - level;
    if before > 0 && after > 0 && !((y[i] - y[i - 1]) * r > 0.0 && (y[i] - y[i + 1]) * r > 0.0) {
        return None;
    }
    Some((r / (1.0 + 1.0 / m as f64).sqrt(), level))
}

/// Step score of boundary `i` (between `i - 1` and `i`) in noise units
/// times sigma, and the step estimate; `None` if fewer than `min_segment`
/// points fit on a side or the finer dyadic blocks disagree in sign.
fn step_score(y: &[f64], i: usize, p: &DetectParams) -> Option<(f64, f64)> {
    let b = p.step_window.min(i).min(y.len() - i);
    if b < p.min_segment {
        return None;
    }
    let diff =
        |b: usize| (y[i..i + b].iter().sum::<f64>() - y[i - b..i].iter().sum::<f64>()) / b as f64;
    let s = diff(b);
    let persistent = std::iter::successors(Some(1usize), |k| Some(k * 2))
        .take_while(|&k| k < b)
        .all(|k| diff(k).signum() == s.signum());
    if !persistent {
        return None;
    }
    // var(mean R - mean L) = 2 sigma^2 / b.
    Some((s / (2.0 / b as f64).sqrt(), s))
}

/// Least-squares slope shared by all segments between breakpoints, each
/// with its own level, bad values left out; 0 if no segment has two points.
fn common_slope(x: &[f64], a: &Anomalies) -> f64 {
    let mut cuts: Vec<usize> = a.breakpoints.iter().map(|b| b.index).collect();
    cuts.insert(0, 0);
    cuts.push(x.len());
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for seg in cuts.windows(2) {
        let idx: Vec<usize> = (seg[0]..seg[1])
            .filter(|i| a.outliers.binary_search(i).is_err())
            .collect();
        if idx.len() < 2 {
            continue;
        }
        let tm = idx.iter().sum::<usize>() as f64 / idx.len() as f64;
        let ym = idx.iter().map(|&i| x[i]).sum::<f64>() / idx.len() as f64;
        for &i in &idx {
            sxy += (i as f64 - tm) * (x[i] - ym);
            sxx += (i as f64 - tm).powi(2);
        }
    }
    if sxx > 0.0 { sxy / sxx } else { 0.0 }
}
