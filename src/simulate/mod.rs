//! IEEE Std 952 gyro noise simulator: per-axis rate output (deg/h) from a
//! seed, as the sum of quantization, angle random walk, bias instability
//! (Kasdin 1/f filter), rate random walk and rate ramp, each coefficient
//! optionally drifting over the recording; and, beyond the five terms,
//! what real gyros add ([`extras`]: Gauss-Markov noise, a sinusoid, output
//! filtering and coarse quantization).

pub mod extras;
pub mod flicker;
pub mod generator;
pub mod spec;

pub use extras::{Extras, GaussMarkov, Sine};
pub use generator::{simulate_axes_rate_dph, simulate_rate_dph};
pub use spec::{Drift, DriftSpec, NoiseSpec, SimulateError};
