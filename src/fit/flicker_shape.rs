//! The flicker (B) term's Allan variance at small averaging factors.
//!
//! IEEE 952's flat level (2 ln 2 / pi) B^2 is exact at every averaging
//! factor m for continuous flicker FM averaged over each sample (angle
//! increments). Other sampling gives more at small m:
//! - discrete-time flicker with PSD 1 / (2 sin(pi f)) (Kasdin, Proc. IEEE
//!   83, 1995: the usual generator, also this crate's simulator) has 1.44x
//!   the flat level at m = 1, 1.15x at m = 2, 1.05x at m = 4, 1.01x at
//!   m = 10;
//! - point-sampled continuous flicker lies between (1.19x at m = 1).
//!
//! Which applies depends on the sensor's output stage, which the data do
//! not say, and where B holds a real share of the AVAR at m = 1-4 the
//! difference moves N by several standard errors (simulated MEMS gyros:
//! RMS z-score of N 1.9). The fit therefore takes the middle, half the
//! discrete-time excess, and carries the other half as a one-sigma
//! uncertainty of the B part at that point ([`FlickerShape::uncertainty`]).

/// Half the discrete-time excess of each point of a grid.
#[derive(Debug, Clone)]
pub struct FlickerShape {
    half_excess: Vec<f64>,
}

/// Above this m the excess is extrapolated as 1 / m^2.
const EXACT_UP_TO: usize = 64;

impl FlickerShape {
    pub fn new(m: &[usize]) -> Self {
        let at_limit = discrete_excess(EXACT_UP_TO);
        FlickerShape {
            half_excess: m
                .iter()
                .map(|&m| {
                    let e = if m <= EXACT_UP_TO {
                        discrete_excess(m)
                    } else {
                        at_limit * (EXACT_UP_TO as f64 / m as f64).powi(2)
                    };
                    0.5 * e
                })
                .collect(),
        }
    }

    pub fn len(&self) -> usize {
        self.half_excess.len()
    }

    pub fn is_empty(&self) -> bool {
        self.half_excess.is_empty()
    }

    /// Factor on the flat B basis at point `i`.
    pub fn factor(&self, i: usize) -> f64 {
        1.0 + self.half_excess[i]
    }

    /// One-sigma relative uncertainty of the B part at point `i`.
    pub fn uncertainty(&self, i: usize) -> f64 {
        self.half_excess[i] / self.factor(i)
    }
}

/// AVAR of discrete-time flicker FM at averaging factor `m` over the flat
/// level, minus 1: 2 / FF times the integral over 0 < f < 1/2 of
/// |H_m(f)|^2 / (2 sin(pi f)), |H_m|^2 = 2 sin^4(pi m f) / (m^2 sin^2(pi f)),
/// by Simpson's rule over 64 intervals per period of sin^4(pi m f).
pub fn discrete_excess(m: usize) -> f64 {
    use std::f64::consts::PI;
    let m = m.max(1) as f64;
    let intervals = (64.0 * m).max(64.0) as usize;
    let h = 0.5 / intervals as f64;
    let g = |f: f64| -> f64 {
        if f <= 0.0 {
            return 0.0;
        }
        let s = (PI * f).sin();
        2.0 * (PI * m * f).sin().powi(4) / (m * m * s * s) / (2.0 * s)
    };
    let mut sum = g(0.0) + g(0.5);
    for k in 1..intervals {
        sum += g(k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
    }
    let integral = sum * h / 3.0;
    2.0 * integral / super::model::FLICKER_FACTOR - 1.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_discrete_excess_matches_quadrature_and_vanishes_at_long_tau() {
        // Reference values from scipy.integrate.quad of the same integral.
        for (m, expected) in [(1, 0.4427), (2, 0.1542), (4, 0.0500), (10, 0.0105)] {
            let e = discrete_excess(m);
            assert!((e - expected).abs() < 2e-4, "m = {m}: {e}");
        }
        let shape = FlickerShape::new(&[1, 1000]);
        assert!((shape.factor(0) - 1.2214).abs() < 1e-3);
        assert!(shape.factor(1) - 1.0 < 1e-5);
        assert!((shape.uncertainty(0) - 0.2214 / 1.2214).abs() < 1e-3);
    }
}
