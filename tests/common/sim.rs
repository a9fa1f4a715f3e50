//! Recordings to upload: simulated with the real binary, or white noise
//! made here.

use std::path::Path;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The upload parameters of a [`rate_csv`] recording, 20 s frames.
pub const RATE_Q: &str = "sample_rate_hz=100&input=rate&unit=deg/s&frame_s=20";

/// The upload parameters of 500 Hz angle increments in arcsec, 20 s frames.
pub const INCREMENT_Q: &str = "sample_rate_hz=500&input=increment&unit=arcsec&frame_s=20";

/// A 3-axis recording of angle increments in arcsec at 500 Hz, to upload
/// with [`INCREMENT_Q`]: Q 0.5 arcsec, N 0.01 deg/sqrt(h) drifting up 3 %
/// over the run (so forecasts have something to follow), B 0.005 deg/h,
/// K 0.02 deg/h/sqrt(h).
pub fn drifting_increments(dir: &Path, name: &str, duration_s: u32, seed: u32) -> Vec<u8> {
    let dur = duration_s.to_string();
    let seed = seed.to_string();
    simulated(
        dir,
        name,
        &[
            "--rate",
            "500",
            "--duration-s",
            &dur,
            "--input",
            "increment",
            "--unit",
            "arcsec",
            "--q",
            "0.5",
            "--n",
            "0.01",
            "--b",
            "0.005",
            "--k",
            "0.02",
            "--drift",
            "N=linear:0.03",
            "--seed",
            &seed,
        ],
    )
}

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
