//! Correlation between the overlapping Allan variance estimates of one
//! curve at different taus, for a given mixture of IEEE 952 noise terms.
//!
//! Estimates at tau and 2 tau share half their data, so a curve of 10
//! points per decade holds far less information than its point count
//! suggests; a fit that treats the points as independent reports standard
//! errors that are several times too small. This module gives the
//! large-sample correlation matrix that the fit's sandwich covariance
//! ([`super::covariance`]) needs.
//!
//! The Allan filter output at averaging factor m is a linear filter of the
//! rate samples with |H_m(f)|^2 = 2 sin^4(pi m f) / (m^2 sin^2(pi f)) (f in
//! cycles per sample). For a Gaussian process with two-sided rate PSD S(f),
//! the covariance of two overlapping AVAR estimates, each an average of M
//! squared filter outputs, is for long records (the large-sample result
//! for quadratic forms of a Gaussian process; Percival & Walden, *Wavelet
//! Methods for Time Series Analysis*, 2000, ch. 8, use it for wavelet
//! variances, of which the Allan variance is the Haar case)
//!
//!   Cov(a_i, a_j) = 2 / max(M_i, M_j) * integral over |f| < 1/2 of
//!                   |H_i(f)|^2 |H_j(f)|^2 S(f)^2 df.
//!
//! S(f) is the sum of the IEEE Std 952-1997 Annex C spectra of the fitted
//! terms, per unit squared internal coefficient and with tau0 = 1:
//! Q 4 sin^2(pi f), N 1, B 1 / (2 pi f), K 1 / (2 pi f)^2, with 2 pi f read
//! as 2 sin(pi f), the form of sampled power-law noise. The rate ramp R is
//! deterministic and has no spectrum; its points keep the correlation of the
//! noise beneath.
//!
//! S^2 is a quadratic form in the coefficients, so the integral splits
//! into ten coefficient-free parts per pair of points (one per pair of
//! terms). They depend only on the averaging factors and the record
//! length, and frames of equal length share them.
//!
//! At long taus the filter outputs are correlated over a good part of the
//! record, and the large-sample formula undercounts the correlation (by up
//! to 0.1 at a quarter of the record). Each correlation is therefore scaled
//! by the finite-record factor of white noise, exact for that spectrum
//! ([`finite_record_factor`]), in place of sqrt(min(M) / max(M)).
//!
//! The integral runs over log-spaced cells. Within a cell the smooth
//! factors (envelopes and spectra) are taken at its centre, and the
//! oscillating factors sin^4(pi m_i f) sin^4(pi m_j f) are averaged exactly
//! through their cosine expansion, so the rule stays accurate whether a
//! cell holds a small fraction of a period or thousands of them.

use nalgebra::DMatrix;
use rayon::prelude::*;

/// Pairs (k, l), k <= l, of the noise terms with a spectrum (Q, N, B, K
/// as 0-3).
const PAIRS: [(usize, usize); 10] = [
    (0, 0),
    (0, 1),
    (0, 2),
    (0, 3),
    (1, 1),
    (1, 2),
    (1, 3),
    (2, 2),
    (2, 3),
    (3, 3),
];
/// Cells per decade of frequency.
const CELLS_PER_DECADE: f64 = 160.0;
/// The lowest cell edge, as a fraction of 1 / m_max.
const LOWEST: f64 = 1e-4;
/// Below this many periods per cell, an oscillating factor is taken at the
/// cell centre (the expansion would cancel catastrophically there).
const SLOW: f64 = 0.01;
/// A cosine with more periods than this in a cell averages to ~0 there.
const FAST: f64 = 60.0;
/// Coefficients of sin^4 x = 3/8 - cos(2x)/2 + cos(4x)/8.
const SIN4: [f64; 3] = [0.375, -0.5, 0.125];

/// The coefficient-free parts of the cross-tau covariance of one grid.
#[derive(Debug, Clone)]
pub struct CorrelationBasis {
    /// Sample interval (s): converts the fit's coefficients to tau0 = 1.
    tau0: f64,
    /// One symmetric matrix per entry of [`PAIRS`].
    parts: Vec<DMatrix<f64>>,
    /// What the record's finite length does to each correlation
    /// ([`finite_record_factor`]); sqrt(min(M_i, M_j) / max(M_i, M_j)) in
    /// the large-sample limit, M the number of overlapping terms.
    overlap: DMatrix<f64>,
}

impl CorrelationBasis {
    /// The basis for averaging factors `m` (increasing) of a curve of
    /// `n_phase` phase points sampled every `tau0` seconds.
    pub fn new(m: &[usize], n_phase: usize, tau0: f64) -> Self {
        let n = m.len();
        let m_max = m.iter().copied().max().unwrap_or(1).max(1) as f64;
        let lowest = LOWEST / m_max;
        let decades = (0.5 / lowest).log10();
        let cells = (decades * CELLS_PER_DECADE).ceil().max(1.0) as usize;
        let step = (0.5 / lowest).ln() / cells as f64;
        let mf: Vec<f64> = m.iter().map(|&v| v as f64).collect();
        // The slab [0, lowest] at its midpoint: only K x K is not
        // negligible there, and it is flat.
        let edges: Vec<(f64, f64)> = std::iter::once((0.0, lowest))
            .chain((0..cells).map(|c| {
                (
                    lowest * (step * c as f64).exp(),
                    lowest * (step * (c + 1) as f64).exp(),
                )
            }))
            .collect();
        // A whole run's basis (some 1500 cells x 60 points) was the one
        // long single-threaded step of an analysis. The cells' factors are
        // computed in parallel, then each row of the upper triangle adds
        // up its cells in order on whichever thread takes it: every entry
        // is the same sum, in the same order, as one thread would make.
        let cell_factors: Vec<Cell> = edges
            .par_iter()
            .map(|&(a, b)| Cell::at(&mf, a, b))
            .collect();
        let rows: Vec<Vec<[f64; PAIRS.len()]>> = (0..n)
            .into_par_iter()
            .map(|i| {
                let mut row = vec![[0.0; PAIRS.len()]; n - i];
                for cell in &cell_factors {
                    cell.add_to_row(&mf, i, &mut row);
                }
                row
            })
            .collect();
        let mut parts = vec![DMatrix::zeros(n, n); PAIRS.len()];
        for (i, row) in rows.iter().enumerate() {
            for (offset, sums) in row.iter().enumerate() {
                for (part, &v) in parts.iter_mut().zip(sums) {
                    part[(i, i + offset)] = v;
                }
            }
        }
        for p in &mut parts {
            p.fill_lower_triangle_with_upper_triangle();
        }
        let count: Vec<f64> = m
            .iter()
            .map(|&v| n_phase.saturating_sub(2 * v).max(1) as f64)
            .collect();
        let overlap = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                1.0
            } else {
                finite_record_factor(mf[i], mf[j], count[i], count[j])
            }
        });
        CorrelationBasis {
            tau0,
            parts,
            overlap,
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.overlap.nrows()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// For every point, the correlation between the estimation errors that
    /// each pair of terms contributes to it: r_kl = P_kl / sqrt(P_kk P_ll)
    /// with P_kl the (k, l) part of the point's variance. The variance of a
    /// mixture is then sum_kl r_kl sd_k sd_l with sd_t the spread of term t
    /// alone ([`super::weighting::mixture_edf`]). Indexed Q, N, B, K, R;
    /// the ramp R takes the correlations of K, whose EDF it uses.
    pub fn term_correlation(&self) -> Vec<[[f64; 5]; 5]> {
        // Term index (Q, N, B, K, R) to spectral index (Q, N, B, K).
        let spectral = |t: usize| t.min(3);
        let part = |k: usize, l: usize, i: usize| {
            let pair = (spectral(k).min(spectral(l)), spectral(k).max(spectral(l)));
            let index = PAIRS.iter().position(|&p| p == pair);
            self.parts[index.expect("pair of spectral terms")][(i, i)]
        };
        (0..self.len())
            .map(|i| {
                let mut r = [[1.0; 5]; 5];
                for (k, row) in r.iter_mut().enumerate() {
                    for (l, value) in row.iter_mut().enumerate() {
                        let (pk, pl) = (part(k, k, i), part(l, l, i));
                        if spectral(k) != spectral(l) && pk > 0.0 && pl > 0.0 {
                            *value = (part(k, l, i) / (pk * pl).sqrt()).clamp(0.0, 1.0);
                        }
                    }
                }
                r
            })
            .collect()
    }

    /// The correlation matrix of the estimates under the model `x`
    /// (squared internal coefficients Q, N, B, K, R, tau in s). Points the
    /// model gives no noise at are uncorrelated with the rest.
    pub fn correlation(&self, x: &[f64; 5]) -> DMatrix<f64> {
        let n = self.len();
        // Coefficients with tau0 = 1: AVAR Q^2 3 / tau^2, N^2 / tau, B, K^2 tau.
        let t0 = self.tau0;
        let xs = [
            x[0].max(0.0) / (t0 * t0),
            x[1].max(0.0) / t0,
            x[2].max(0.0),
            x[3].max(0.0) * t0,
        ];
        let mut cov = DMatrix::zeros(n, n);
        for (part, &(k, l)) in self.parts.iter().zip(PAIRS.iter()) {
            let w = xs[k] * xs[l] * if k == l { 1.0 } else { 2.0 };
            if w > 0.0 {
                cov += part * w;
            }
        }
        let sd: Vec<f64> = (0..n).map(|i| cov[(i, i)].max(0.0).sqrt()).collect();
        DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                1.0
            } else if sd[i] > 0.0 && sd[j] > 0.0 {
                (cov[(i, j)] / (sd[i] * sd[j])).clamp(-1.0, 1.0) * self.overlap[(i, j)]
            } else {
                0.0
            }
        })
    }
}

/// The factors of one cell [a, b] of the integral: the smooth ones at its
/// centre, and each point's oscillating factor with the sines and cosines
/// at the cell edges that its cell mean needs.
struct Cell {
    /// Width b - a.
    w: f64,
    /// The spectra's products for each entry of [`PAIRS`].
    products: [f64; PAIRS.len()],
    /// 2 / (m^2 sin^2(pi f)) at the centre, per point.
    envelope: Vec<f64>,
    point: Vec<f64>,
    mean: Vec<f64>,
    /// sin and cos of 2 pi m f and 4 pi m f at the edges a and b (zero
    /// for points slow in this cell, whose `point` stands for the mean).
    trig: Vec<[[f64; 4]; 2]>,
}

impl Cell {
    fn at(m: &[f64], a: f64, b: f64) -> Self {
        use std::f64::consts::PI;
        let n = m.len();
        let w = b - a;
        let c = 0.5 * (a + b);
        // Discrete-time forms, 2 sin(pi f) in place of 2 pi f: sampled
        // flicker (Kasdin, Proc. IEEE 83, 1995) and a sampled random walk.
        let d = 2.0 * (PI * c).sin();
        let spectra = [d * d, 1.0, 1.0 / d, 1.0 / (d * d)];
        let products = PAIRS.map(|(k, l)| spectra[k] * spectra[l]);
        let s2 = (PI * c).sin().powi(2);
        let mut cell = Cell {
            w,
            products,
            envelope: m.iter().map(|&mi| 2.0 / (mi * mi * s2)).collect(),
            point: vec![0.0; n],
            mean: vec![0.0; n],
            trig: vec![[[0.0; 4]; 2]; n],
        };
        for (i, &mi) in m.iter().enumerate() {
            cell.point[i] = (PI * mi * c).sin().powi(4);
            if mi * w < SLOW {
                cell.mean[i] = cell.point[i];
                continue;
            }
            for (e, f) in [a, b].into_iter().enumerate() {
                let (s1, c1) = (2.0 * PI * mi * f).sin_cos();
                cell.trig[i][e] = [s1, c1, 2.0 * s1 * c1, c1 * c1 - s1 * s1];
            }
            cell.mean[i] = SIN4[0]
                + SIN4[1] * cos_mean(cell.trig[i], 0, mi, w)
                + SIN4[2] * cos_mean(cell.trig[i], 2, 2.0 * mi, w);
        }
        cell
    }

    /// Adds this cell to row `i` of every part: `row[j - i]` holds the
    /// parts' entries (i, j), j >= i.
    fn add_to_row(&self, m: &[f64], i: usize, row: &mut [[f64; PAIRS.len()]]) {
        let w = self.w;
        let slow_i = m[i] * w < SLOW;
        for (j, sums) in (i..m.len()).zip(row.iter_mut()) {
            let slow_j = m[j] * w < SLOW;
            let osc = match (slow_i, slow_j) {
                (true, true) => self.point[i] * self.point[j],
                (true, false) => self.point[i] * self.mean[j],
                (false, true) => self.mean[i] * self.point[j],
                (false, false) => self.pair_mean(i, j, m, w),
            };
            let g = w * osc * self.envelope[i] * self.envelope[j];
            if g == 0.0 {
                continue;
            }
            for (sum, p) in sums.iter_mut().zip(&self.products) {
                *sum += g * p;
            }
        }
    }

    /// Cell mean of sin^4(pi m_i f) sin^4(pi m_j f): the product of the
    /// two cosine expansions, each product of cosines split into the sum
    /// and difference frequencies.
    fn pair_mean(&self, i: usize, j: usize, m: &[f64], w: f64) -> f64 {
        let mut total = 0.0;
        for (p, a_p) in SIN4.iter().enumerate() {
            for (q, a_q) in SIN4.iter().enumerate() {
                let coef = a_p * a_q;
                if p == 0 && q == 0 {
                    total += coef;
                    continue;
                }
                let k_i = p as f64 * m[i];
                let k_j = q as f64 * m[j];
                // cos(x) cos(y) = (cos(x + y) + cos(x - y)) / 2.
                for sign in [1.0, -1.0] {
                    let k = k_i + sign * k_j;
                    total += 0.5 * coef * self.combined_mean(i, p, j, q, sign, k, w);
                }
            }
        }
        total
    }

    /// Cell mean of cos(2 pi (p m_i + sign q m_j) f), from the edge sines
    /// and cosines by angle addition.
    #[allow(clippy::too_many_arguments)]
    fn combined_mean(
        &self,
        i: usize,
        p: usize,
        j: usize,
        q: usize,
        sign: f64,
        k: f64,
        w: f64,
    ) -> f64 {
        if (k * w).abs() > FAST {
            return 0.0;
        }
        let edge = |e: usize| -> (f64, f64) {
            let (si, ci) = harmonic(self.trig[i][e], p);
            let (sj, cj) = harmonic(self.trig[j][e], q);
            // sin and cos of (x + sign y).
            (si * cj + sign * ci * sj, ci * cj - sign * si * sj)
        };
        let (sa, ca) = edge(0);
        let (sb, cb) = edge(1);
        if (k * w).abs() < 1e-3 {
            0.5 * (ca + cb)
        } else {
            (sb - sa) / (2.0 * std::f64::consts::PI * k * w)
        }
    }
}

/// sin and cos of p times the base angle (p = 0, 1, 2).
fn harmonic(t: [f64; 4], p: usize) -> (f64, f64) {
    match p {
        0 => (0.0, 1.0),
        1 => (t[0], t[1]),
        _ => (t[2], t[3]),
    }
}

/// Cell mean of cos(2 pi k f) for k = m (offset 0) or 2 m (offset 2).
fn cos_mean(t: [[f64; 4]; 2], offset: usize, k: f64, w: f64) -> f64 {
    if k * w > FAST {
        return 0.0;
    }
    (t[1][offset] - t[0][offset]) / (2.0 * std::f64::consts::PI * k * w)
}

/// The factor that turns the spectral correlation shape of two estimates
/// (a property of the two filters and the spectrum alone) into their
/// correlation in a record of finite length, computed exactly for white
/// rate noise and applied to every spectrum.
///
/// Estimate i averages M_i squared filter outputs y_i(s), s = 0..M_i, and
/// Cov(a_i, a_j) = 2 / (M_i M_j) sum_(s, t) R_ij(t - s)^2 for Gaussian noise,
/// with R_ij(l) = Cov(y_i(s), y_j(s + l)). Grouping the pairs by lag,
/// sum_(s, t) = sum_l c_ij(l) R_ij(l)^2 with c_ij(l) the number of pairs at
/// lag l. The large-sample formula takes c = min(M_i, M_j) at every lag;
/// at long taus R spans a good part of the record and c falls off at the
/// edges, more for a variance (no window of full count) than for a
/// covariance, so the true correlation is higher. Here, for white noise,
/// R_ij is the overlap of the two filters' +-1 boxes, piecewise linear in
/// l, and c_ij(l) = min(M_i, M_j - l) - max(0, -l) is piecewise linear too:
/// their product c R^2 is a cubic between breakpoints, which Simpson's
/// rule integrates exactly (l taken as continuous, which is exact to
/// O(1 / m)). The factor is rho_exact / rho_shape, with rho_shape the
/// correlation of the two filters' outputs alone.
fn finite_record_factor(m_i: f64, m_j: f64, count_i: f64, count_j: f64) -> f64 {
    let exact = lag_sum(m_i, m_j, Counts::Exact(count_i, count_j))
        / (lag_sum(m_i, m_i, Counts::Exact(count_i, count_i))
            * lag_sum(m_j, m_j, Counts::Exact(count_j, count_j)))
        .sqrt();
    let shape = lag_sum(m_i, m_j, Counts::Flat)
        / (lag_sum(m_i, m_i, Counts::Flat) * lag_sum(m_j, m_j, Counts::Flat)).sqrt();
    if exact.is_finite() && shape > 0.0 {
        exact / shape
    } else {
        (count_i.min(count_j) / count_i.max(count_j)).sqrt()
    }
}

/// How the pairs of a lag are counted in [`lag_sum`].
#[derive(Clone, Copy)]
enum Counts {
    /// The numbers of terms of the two estimates.
    Exact(f64, f64),
    /// One per lag: the filters' own correlation.
    Flat,
}

/// Integral over the lag l of c(l) g(l)^2, g the overlap of the Allan
/// filters of factors m_i and m_j (boxes -1 on [0, m) and +1 on [m, 2m))
/// with the second shifted by l.
fn lag_sum(m_i: f64, m_j: f64, counts: Counts) -> f64 {
    let overlap = |a0: f64, a1: f64, b0: f64, b1: f64| (a1.min(b1) - a0.max(b0)).max(0.0);
    let g = |l: f64| {
        let (a, b) = ([0.0, m_i, 2.0 * m_i], [l, l + m_j, l + 2.0 * m_j]);
        overlap(a[0], a[1], b[0], b[1])
            - overlap(a[0], a[1], b[1], b[2])
            - overlap(a[1], a[2], b[0], b[1])
            + overlap(a[1], a[2], b[1], b[2])
    };
    let c = |l: f64| match counts {
        Counts::Exact(ci, cj) => (ci.min(cj - l) - (-l).max(0.0)).max(0.0),
        Counts::Flat => 1.0,
    };
    let mut breaks: Vec<f64> = Vec::with_capacity(13);
    for a in [0.0, m_i, 2.0 * m_i] {
        for b in [0.0, m_j, 2.0 * m_j] {
            breaks.push(a - b);
        }
    }
    if let Counts::Exact(ci, cj) = counts {
        breaks.extend([0.0, cj - ci, cj, -ci]);
    }
    let (lo, hi) = (-2.0 * m_j, 2.0 * m_i);
    breaks.retain(|b| (lo..=hi).contains(b));
    breaks.extend([lo, hi]);
    breaks.sort_by(f64::total_cmp);
    breaks.dedup();
    let f = |l: f64| c(l) * g(l).powi(2);
    breaks
        .windows(2)
        .map(|w| (w[1] - w[0]) / 6.0 * (f(w[0]) + 4.0 * f(0.5 * (w[0] + w[1])) + f(w[1])))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_finite_record_factor_has_the_large_sample_limit_and_exceeds_it_at_long_taus() {
        // A long record: the counts' square-root ratio.
        let (ci, cj) = (1e8 - 20.0, 1e8 - 40.0);
        let f = finite_record_factor(10.0, 20.0, ci, cj);
        assert!((f - (cj / ci).sqrt()).abs() < 1e-6, "{f}");
        // m = 724 and 1024 of 4097 phase points: counts 2649 and 2049.
        let f = finite_record_factor(724.0, 1024.0, 2649.0, 2049.0);
        let limit = (2049.0_f64 / 2649.0).sqrt();
        assert!(f > limit + 0.05 && f <= 1.2, "{f} vs {limit}");
    }

    #[test]
    fn a_single_point_is_correlated_only_with_itself() {
        let basis = CorrelationBasis::new(&[10], 10_000, 0.01);
        let rho = basis.correlation(&[0.0, 1.0, 0.0, 0.0, 0.0]);
        assert_eq!(rho.shape(), (1, 1));
        assert_eq!(rho[(0, 0)], 1.0);
    }

    #[test]
    fn the_basis_is_the_same_bit_for_bit_on_one_thread_or_many() {
        // A whole run's grid: 25 taus over 5 decades of a 10^6-point record.
        let m: Vec<usize> = (0..25)
            .map(|k| 10f64.powf(k as f64 / 5.0).round() as usize)
            .collect();
        let build = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| CorrelationBasis::new(&m, 1_000_000, 0.002))
        };
        let (one, many) = (build(1), build(4));
        for (a, b) in one.parts.iter().zip(&many.parts) {
            let (a, b): (Vec<u64>, Vec<u64>) = (
                a.iter().map(|v| v.to_bits()).collect(),
                b.iter().map(|v| v.to_bits()).collect(),
            );
            assert_eq!(a, b);
        }
        // And the parts are symmetric, with some weight off the diagonal.
        let nn = &one.parts[PAIRS.iter().position(|&p| p == (1, 1)).unwrap()];
        assert_eq!(nn.transpose(), *nn);
        assert!(nn[(3, 4)] > 0.0);
    }
}
