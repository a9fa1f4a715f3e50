//! Model-selection uncertainty in `model=auto`'s intervals.
//!
//! [`super::auto`] picks one candidate, but when a runner-up's criterion is
//! close the data do not say which is right, and a band around the chosen
//! forecast alone is too sure: a level shift mistaken for a drift, or a
//! drift too weak to tell from a flat history, falls outside it. Each
//! candidate m gets the weight of its criterion,
//!
//!   w_m = exp(-(criterion_m - criterion_min) / 2) / sum over candidates,
//!
//! the posterior model probability that BIC approximates (Kass & Raftery,
//! JASA 90, 1995, section 4.1.3; here with auto's stricter penalty). The
//! forecast stays the chosen model's; the predictive distribution at step
//! h is the mixture sum_m w_m N(mu_m(h), sd(h)^2), with sd(h) the chosen
//! model's (bootstrap and structural misfit) for every component. The 80 %
//! and 95 % bounds are the mixture's quantiles, `sd` becomes its spread
//! about the chosen forecast, and the bootstrap paths are shared out among
//! the components in proportion to their weights, each shifted by its
//! component's offset, so the crossing probability carries the same
//! uncertainty.

use super::auto::Choice;
use super::interval::Uncertainty;
use super::models::Concrete;

/// Candidates below this weight are left out (their forecasts are not even
/// computed).
pub const MIN_WEIGHT: f64 = 1e-3;

/// The runners-up of `choice` worth mixing in, with their weights (the
/// chosen model's weight is 1 minus their sum).
pub fn runners_up(choice: &Choice) -> Vec<(Concrete, f64)> {
    let scored: Vec<(Concrete, f64)> = choice
        .scores
        .iter()
        .filter_map(|s| s.criterion.map(|c| (s.model, c)))
        .filter(|(_, c)| c.is_finite())
        .collect();
    let Some(best) = scored.iter().map(|(_, c)| *c).reduce(f64::min) else {
        return Vec::new();
    };
    let raw: Vec<(Concrete, f64)> = scored
        .iter()
        .map(|&(m, c)| (m, (-(c - best) / 2.0).exp()))
        .collect();
    let total: f64 = raw.iter().map(|(_, w)| w).sum();
    raw.into_iter()
        .map(|(m, w)| (m, w / total))
        .filter(|&(m, w)| m != choice.chosen && w >= MIN_WEIGHT)
        .collect()
}

/// Widens `u`, the intervals of the chosen forecast `centre`, by the
/// runners-up `others`: (weight, forecast) pairs aligned with `centre`.
pub fn widen(u: &mut Uncertainty, centre: &[f64], others: &[(f64, Vec<f64>)]) {
    let others: Vec<&(f64, Vec<f64>)> = others
        .iter()
        .filter(|(w, f)| *w > 0.0 && f.len() == centre.len())
        .collect();
    if others.is_empty() {
        return;
    }
    let w_chosen = (1.0 - others.iter().map(|(w, _)| w).sum::<f64>()).max(0.0);
    for h in 0..centre.len() {
        let sd = u.sd[h];
        let mut parts = vec![(w_chosen, centre[h])];
        parts.extend(others.iter().map(|(w, f)| (*w, f[h])));
        if !(sd > 0.0 && sd.is_finite()) || parts.iter().any(|(_, m)| !m.is_finite()) {
            continue;
        }
        let bounds = [
            (&mut u.intervals.p80.lo[h], 0.10),
            (&mut u.intervals.p80.hi[h], 0.90),
            (&mut u.intervals.p95.lo[h], 0.025),
            (&mut u.intervals.p95.hi[h], 0.975),
        ];
        for (bound, q) in bounds {
            *bound = mixture_quantile(&parts, sd, q);
        }
        let spread: f64 = parts
            .iter()
            .map(|(w, m)| w * (sd * sd + (m - centre[h]).powi(2)))
            .sum();
        u.sd[h] = spread.sqrt();
    }
    // Stratified shares: path i of R goes to the component whose
    // cumulative weight first exceeds (i + 0.5) / R.
    let r = u.paths.len();
    for (i, path) in u.paths.iter_mut().enumerate() {
        let at = (i as f64 + 0.5) / r as f64;
        let mut cumulative = w_chosen;
        for (w, f) in &others {
            if at < cumulative {
                break;
            }
            cumulative += w;
            if at < cumulative {
                for ((v, m), c) in path.iter_mut().zip(f).zip(centre) {
                    *v += m - c;
                }
                break;
            }
        }
    }
}

/// The q-quantile of sum_k w_k N(m_k, sd^2), by bisection on its CDF.
fn mixture_quantile(parts: &[(f64, f64)], sd: f64, q: f64) -> f64 {
    let total: f64 = parts.iter().map(|(w, _)| w).sum();
    let cdf = |x: f64| -> f64 {
        parts
            .iter()
            .map(|(w, m)| {
                w * 0.5 * statrs::function::erf::erfc((m - x) / (sd * std::f64::consts::SQRT_2))
            })
            .sum::<f64>()
            / total
    };
    let lo_m = parts.iter().map(|(_, m)| *m).fold(f64::INFINITY, f64::min);
    let hi_m = parts
        .iter()
        .map(|(_, m)| *m)
        .fold(f64::NEG_INFINITY, f64::max);
    let (mut lo, mut hi) = (lo_m - 10.0 * sd, hi_m + 10.0 * sd);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if cdf(mid) < q {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * sd {
            break;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grey::auto::Score;
    use crate::grey::interval::{Band, Intervals};

    fn uncertainty(centre: &[f64], sd: f64, paths: usize) -> Uncertainty {
        let band = |z: f64| Band {
            lo: centre.iter().map(|c| c - z * sd).collect(),
            hi: centre.iter().map(|c| c + z * sd).collect(),
        };
        Uncertainty {
            intervals: Intervals {
                p80: band(1.281_551_565_545),
                p95: band(1.959_963_984_540),
            },
            structural_sd: 0.0,
            point_se_rms: None,
            replicates: paths,
            sd: vec![sd; centre.len()],
            paths: vec![centre.to_vec(); paths],
        }
    }

    #[test]
    fn a_single_component_keeps_the_normal_bounds() {
        // The bisection reproduces z = 1.2816 and 1.9600 when the runner-up
        // sits on the chosen forecast.
        let centre = [1.0, 2.0];
        let mut u = uncertainty(&centre, 0.5, 0);
        let before = u.intervals.clone();
        widen(&mut u, &centre, &[(0.3, centre.to_vec())]);
        for (a, b) in before.p95.hi.iter().zip(&u.intervals.p95.hi) {
            assert!((a - b).abs() < 1e-9, "{a} {b}");
        }
        for (a, b) in before.p80.lo.iter().zip(&u.intervals.p80.lo) {
            assert!((a - b).abs() < 1e-9, "{a} {b}");
        }
    }

    #[test]
    fn an_equal_runner_up_far_away_moves_the_bounds_to_it() {
        // Two equal components 10 sd apart: the 80 % interval's upper bound
        // is the upper component's 80 % quantile (mu + 0.8416 sd).
        let centre = [0.0];
        let mut u = uncertainty(&centre, 1.0, 4);
        widen(&mut u, &centre, &[(0.5, vec![10.0])]);
        assert!((u.intervals.p80.hi[0] - 10.841_621).abs() < 1e-5);
        assert!((u.intervals.p80.lo[0] + 0.841_621).abs() < 1e-5);
        // Spread about the chosen forecast: sqrt(1 + 0.5 100).
        assert!((u.sd[0] - 51f64.sqrt()).abs() < 1e-12);
        // Half the paths moved to the runner-up.
        let moved = u.paths.iter().filter(|p| p[0] == 10.0).count();
        assert_eq!(moved, 2);
    }

    #[test]
    fn weights_follow_the_criterion_differences() {
        let score = |model, criterion| Score {
            model,
            chi2: Some(0.0),
            parameters: 1,
            criterion: Some(criterion),
        };
        let choice = Choice {
            chosen: Concrete::Mean,
            scores: vec![
                score(Concrete::Mean, 10.0),
                score(Concrete::Linear, 10.0 + 2.0 * 3f64.ln()),
                score(Concrete::Shift, 40.0),
            ],
            dispersion: 1.0,
            estimated_sd: None,
        };
        // exp(-ln 3) = 1/3 against 1: weight 1/4; the shift is negligible.
        let r = runners_up(&choice);
        assert_eq!(r.len(), 1);
        assert_eq!(r[0].0, Concrete::Linear);
        assert!((r[0].1 - 0.25).abs() < 1e-6, "{r:?}");
    }
}
