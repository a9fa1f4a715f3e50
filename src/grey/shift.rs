//! The level-shift model: a coefficient that was constant, changed once
//! (a repair, a new mounting, a laser-mode hop) and stays at its new
//! level. The change point is the split that minimises the squared error
//! of the two segment means (the least-squares single change point:
//! Hinkley, Biometrika 57, 1970); the forecast holds the mean after it.
//! Each segment keeps at least [`MIN_SEGMENT`] points, so a lone outlier
//! at either end is not a "shift".

/// Fewest points on either side of the change.
pub const MIN_SEGMENT: usize = 5;

/// A fitted single change in level.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelShift {
    /// Index of the first point at the new level.
    pub at: usize,
    pub before: f64,
    pub after: f64,
}

impl LevelShift {
    /// The best single shift of `x`, or `None` when `x` has fewer than
    /// 2 [`MIN_SEGMENT`] points.
    pub fn fit(x: &[f64]) -> Option<LevelShift> {
        let n = x.len();
        if n < 2 * MIN_SEGMENT {
            return None;
        }
        // Prefix sums give each split's segment sums in O(1); the squared
        // error of a split is sum(x^2) - S1^2/k - S2^2/(n-k), so the best
        // split maximises S1^2/k + S2^2/(n-k).
        let total: f64 = x.iter().sum();
        let mut prefix = 0.0;
        let mut best: Option<(usize, f64)> = None;
        for (k, v) in x.iter().enumerate().take(n - MIN_SEGMENT) {
            prefix += v;
            let k = k + 1;
            if k < MIN_SEGMENT {
                continue;
            }
            let rest = total - prefix;
            let gain = prefix * prefix / k as f64 + rest * rest / (n - k) as f64;
            if best.is_none_or(|(_, g)| gain > g) {
                best = Some((k, gain));
            }
        }
        let (at, _) = best?;
        let before = x[..at].iter().sum::<f64>() / at as f64;
        let after = x[at..].iter().sum::<f64>() / (n - at) as f64;
        Some(LevelShift { at, before, after })
    }

    /// In-sample values at indices 0..n.
    pub fn fitted(&self, n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| if i < self.at { self.before } else { self.after })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_step_of_a_noiseless_series() {
        let x: Vec<f64> = (0..30).map(|i| if i < 18 { 1.0 } else { 1.4 }).collect();
        let s = LevelShift::fit(&x).unwrap();
        assert_eq!(s.at, 18);
        assert!((s.before - 1.0).abs() < 1e-12 && (s.after - 1.4).abs() < 1e-12);
        let worst = s
            .fitted(30)
            .iter()
            .zip(&x)
            .map(|(f, v)| (f - v).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "{worst}");
    }

    #[test]
    fn the_prefix_sums_find_the_split_a_brute_force_search_finds() {
        let x: Vec<f64> = (0..40)
            .map(|i| ((i * 7919) % 13) as f64 + if i > 23 { 6.0 } else { 0.0 })
            .collect();
        let sse = |k: usize| {
            let m1 = x[..k].iter().sum::<f64>() / k as f64;
            let m2 = x[k..].iter().sum::<f64>() / (40 - k) as f64;
            x[..k].iter().map(|v| (v - m1).powi(2)).sum::<f64>()
                + x[k..].iter().map(|v| (v - m2).powi(2)).sum::<f64>()
        };
        let brute = (MIN_SEGMENT..=40 - MIN_SEGMENT)
            .min_by(|a, b| sse(*a).total_cmp(&sse(*b)))
            .unwrap();
        assert_eq!(LevelShift::fit(&x).unwrap().at, brute);
    }

    #[test]
    fn a_lone_end_point_is_not_a_shift() {
        let mut x = vec![2.0; 20];
        x[19] = 9.0;
        let s = LevelShift::fit(&x).unwrap();
        assert!(s.at <= 20 - MIN_SEGMENT, "{s:?}");
        assert!(LevelShift::fit(&x[..9]).is_none());
    }
}
