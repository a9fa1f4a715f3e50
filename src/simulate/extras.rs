//! What real gyros have beyond the five IEEE 952 terms, to test a fit on:
//! first-order Gauss-Markov (exponentially correlated) rate noise, a
//! sinusoid, a first-order low-pass filter on the output and coarse
//! quantization of the output. Applied in that order to a rate series in
//! deg/h, as a sensor's electronics would: the noises add to the rate, the
//! filter smooths their sum, the converter rounds the filtered value.
//!
//! Their Allan variances, for tests:
//! - Gauss-Markov of std `sigma` and correlation time `Tc` (IEEE Std 952
//!   Annex C, exponentially correlated noise):
//!   AVAR(tau) = (2 sigma^2 Tc / tau) [1 - Tc/(2 tau) (3 - 4 e^(-tau/Tc) + e^(-2 tau/Tc))],
//!   which rises like 2 sigma^2 tau / (3 Tc) for tau << Tc and falls like
//!   2 sigma^2 Tc / tau for tau >> Tc;
//! - a sinusoid of amplitude `A` and frequency `f0`:
//!   AVAR(tau) = A^2 sin^4(pi f0 tau) / (pi f0 tau)^2.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use super::spec::SimulateError;

/// The ChaCha8 stream of the Gauss-Markov noise (0-4 are the five terms).
const GAUSS_MARKOV_STREAM: u64 = 5;

/// Exponentially correlated rate noise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GaussMarkov {
    /// Standard deviation of the process, deg/h.
    pub sigma_dph: f64,
    /// Correlation time, s.
    pub tau_c_s: f64,
}

/// A sinusoidal rate (a vibrating stand, a thermal cycle).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sine {
    /// Amplitude, deg/h.
    pub amplitude_dph: f64,
    /// Period, s.
    pub period_s: f64,
}

/// Everything added to or done with the five-term rate.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Extras {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gauss_markov: Option<GaussMarkov>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sine: Option<Sine>,
    /// Cut-off of a first-order low-pass filter on the output, Hz.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lowpass_hz: Option<f64>,
    /// Step of the output's quantizer, deg/h.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quantize_dph: Option<f64>,
}

fn positive(name: &'static str, value: f64) -> Result<(), SimulateError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(SimulateError::InvalidExtra { name, value })
    }
}

impl Extras {
    pub fn is_none(&self) -> bool {
        *self == Extras::default()
    }

    /// Checks every parameter (all must be finite and positive).
    pub fn validate(&self) -> Result<(), SimulateError> {
        if let Some(g) = self.gauss_markov {
            positive("gauss_markov.sigma_dph", g.sigma_dph)?;
            positive("gauss_markov.tau_c_s", g.tau_c_s)?;
        }
        if let Some(s) = self.sine {
            positive("sine.amplitude_dph", s.amplitude_dph)?;
            positive("sine.period_s", s.period_s)?;
        }
        if let Some(f) = self.lowpass_hz {
            positive("lowpass_hz", f)?;
        }
        if let Some(q) = self.quantize_dph {
            positive("quantize_dph", q)?;
        }
        Ok(())
    }

    /// Applies the extras to `rate` (deg/h) sampled at `sample_rate_hz`;
    /// the Gauss-Markov noise draws from its own stream of `seed`.
    pub fn apply(
        &self,
        rate: &mut [f64],
        sample_rate_hz: f64,
        seed: u64,
    ) -> Result<(), SimulateError> {
        self.validate()?;
        let dt = 1.0 / sample_rate_hz;
        if let Some(g) = self.gauss_markov {
            // Exact discretisation of dx = -x/Tc dt + q dW: an AR(1) with
            // phi = e^(-dt/Tc) and innovations keeping the variance sigma^2.
            let phi = (-dt / g.tau_c_s).exp();
            let innovation = g.sigma_dph * (1.0 - phi * phi).sqrt();
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(GAUSS_MARKOV_STREAM);
            let mut x: f64 = g.sigma_dph * normal(&mut rng);
            for r in rate.iter_mut() {
                *r += x;
                x = phi * x + innovation * normal(&mut rng);
            }
        }
        if let Some(s) = self.sine {
            let w = std::f64::consts::TAU / s.period_s;
            for (i, r) in rate.iter_mut().enumerate() {
                *r += s.amplitude_dph * (w * i as f64 * dt).sin();
            }
        }
        if let Some(fc) = self.lowpass_hz {
            // y_k = y_(k-1) + a (x_k - y_(k-1)): the step-invariant first
            // order filter of time constant 1 / (2 pi fc).
            let a = 1.0 - (-std::f64::consts::TAU * fc * dt).exp();
            let mut y = rate.first().copied().unwrap_or(0.0);
            for r in rate.iter_mut() {
                y += a * (*r - y);
                *r = y;
            }
        }
        if let Some(step) = self.quantize_dph {
            for r in rate.iter_mut() {
                *r = (*r / step).round() * step;
            }
        }
        Ok(())
    }
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// The Allan variance of Gauss-Markov noise, (deg/h)^2 (module docs).
pub fn gauss_markov_avar(g: &GaussMarkov, tau_s: f64) -> f64 {
    g.sigma_dph * g.sigma_dph * crate::fit::gauss_markov::unit_avar(g.tau_c_s, tau_s)
}

/// The Allan variance of a sinusoid, (deg/h)^2 (module docs).
pub fn sine_avar(s: &Sine, tau_s: f64) -> f64 {
    let u = std::f64::consts::PI * tau_s / s.period_s;
    s.amplitude_dph * s.amplitude_dph * u.sin().powi(4) / (u * u)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gauss_markov_avar_has_both_limits() {
        let g = GaussMarkov {
            sigma_dph: 2.0,
            tau_c_s: 100.0,
        };
        // tau << Tc: 2 sigma^2 tau / (3 Tc); tau >> Tc: 2 sigma^2 Tc / tau.
        let short = gauss_markov_avar(&g, 0.01);
        assert!((short / (2.0 * 4.0 * 0.01 / 300.0) - 1.0).abs() < 1e-3);
        let long = gauss_markov_avar(&g, 1e6);
        assert!((long / (2.0 * 4.0 * 100.0 / 1e6) - 1.0).abs() < 1e-3);
        // Continuous across the switch to the series.
        let (a, b) = (gauss_markov_avar(&g, 0.0999), gauss_markov_avar(&g, 0.1001));
        assert!((a / b - 0.0999 / 0.1001).abs() < 1e-3);
    }

    #[test]
    fn the_process_has_the_stated_variance_and_correlation() {
        let g = GaussMarkov {
            sigma_dph: 3.0,
            tau_c_s: 0.5,
        };
        let fs = 100.0;
        let mut rate = vec![0.0; 400_000];
        Extras {
            gauss_markov: Some(g),
            ..Extras::default()
        }
        .apply(&mut rate, fs, 7)
        .unwrap();
        let n = rate.len() as f64;
        let mean = rate.iter().sum::<f64>() / n;
        let var = rate.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        let lag = 10; // 0.1 s: correlation e^(-0.2)
        let cov = rate
            .windows(lag + 1)
            .map(|w| (w[0] - mean) * (w[lag] - mean))
            .sum::<f64>()
            / (n - lag as f64);
        // 4000 correlation times: a few per cent of sampling error.
        assert!((var / 9.0 - 1.0).abs() < 0.06, "variance {var}");
        assert!(
            (cov / var - (-0.2f64).exp()).abs() < 0.03,
            "rho {}",
            cov / var
        );
    }

    #[test]
    fn the_output_is_filtered_then_quantized() {
        let mut rate: Vec<f64> = (0..1000)
            .map(|i| if i < 500 { 0.0 } else { 100.0 })
            .collect();
        Extras {
            lowpass_hz: Some(1.0),
            quantize_dph: Some(7.0),
            ..Extras::default()
        }
        .apply(&mut rate, 100.0, 1)
        .unwrap();
        assert!(
            rate.iter()
                .all(|v| (v / 7.0 - (v / 7.0).round()).abs() < 1e-12)
        );
        // One time constant (0.159 s, 16 samples) after the step: 63 %.
        let at = rate[500 + 16];
        assert!((56.0..=70.0).contains(&at), "{at}");
        assert_eq!(rate[999], 98.0);
        assert_eq!(rate[499], 0.0);
    }

    #[test]
    fn bad_parameters_are_named() {
        let e = Extras {
            sine: Some(Sine {
                amplitude_dph: 1.0,
                period_s: 0.0,
            }),
            ..Extras::default()
        }
        .validate()
        .unwrap_err();
        assert!(e.to_string().contains("sine.period_s"), "{e}");
    }
}
