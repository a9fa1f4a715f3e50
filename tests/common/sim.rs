//! Recordings to upload: simulated with the real binary, or white noise
//! made here.

use std::path::Path;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The upload parameters of a [`rate_csv`] recording, 20 s frames.
pub const RATE_Q: &str = "sample_rate_hz=100&input=rate&unit=deg/s&frame_s=20";

/// The upload parameters of 500 Hz angle increments in arcsec, 20 s frames.
pub const INCREMENT_Q: &str = "sample_rate_hz=500&input=increment&unit=arcsec&frame_s=20";

/// [`super::simulate`] with `args`, the file read back.
pub fn simulated(dir: &Path, name: &str, args: &[&str]) -> Vec<u8> {
    let path = super::simulate(dir, name, args);
    std::fs::read(path).expect("read recording")
}

/// A CSV of white rate noise (N = 0.1) at 100 Hz on `axes` ("x" or
/// "x,y", ...) for `seconds`, to upload with [`RATE_Q`]. Without a seed,
/// the simulator's default one.
pub fn rate_csv(dir: &Path, name: &str, axes: &str, seconds: u32, seed: Option<u32>) -> Vec<u8> {
    let seconds = seconds.to_string();
    let seed = seed.map(|s| s.to_string());
    let mut args = vec![
        "--rate",
        "100",
        "--duration-s",
        &seconds,
        "--axes",
        axes,
        "--n",
        "0.1",
    ];
    if let Some(seed) = &seed {
        args.extend(["--seed", seed]);
    }
    simulated(dir, name, &args)
}

/// `n` values uniform in [-amplitude, amplitude) as f64le, from `seed`.
pub fn white_f64le(seed: u64, n: usize, amplitude: f64) -> Vec<u8> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(n * 8);
    for _ in 0..n {
        let v: f64 = rng.random_range(-amplitude..amplitude);
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}
