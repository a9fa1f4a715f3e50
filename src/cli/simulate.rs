//! `gyrocast simulate`: writes a recording of simulated IEEE Std 952 noise
//! and prints the true coefficients as JSON; flags add what real gyros
//! have beyond the five terms (correlated noise, a sinusoid, filtering,
//! coarse quantization).

use std::path::PathBuf;

use clap::Args;
use rayon::prelude::*;
use serde::Serialize;

use super::{CliError, input, print_json, progress};
use crate::fit::Coefficients;
use crate::recording::{EncodeOptions, Format, InputKind, Unit, encode};
use crate::simulate::{Drift, DriftSpec, Extras, GaussMarkov, NoiseSpec, Sine, simulate_rate_dph};

#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// File to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Sample rate, Hz.
    #[arg(long)]
    pub rate: f64,
    /// Length of the recording, s.
    #[arg(long)]
    pub duration_s: f64,
    /// Axis names, comma-separated (binary files keep only their count).
    #[arg(long, default_value = "x,y,z", value_delimiter = ',')]
    pub axes: Vec<String>,
    /// Quantization noise Q, arcsec.
    #[arg(long = "q", default_value_t = 0.0)]
    pub q: f64,
    /// Angle random walk N, deg/sqrt(h).
    #[arg(long = "n", default_value_t = 0.0)]
    pub n: f64,
    /// Bias instability B, deg/h.
    #[arg(long = "b", default_value_t = 0.0)]
    pub b: f64,
    /// Rate random walk K, deg/h/sqrt(h).
    #[arg(long = "k", default_value_t = 0.0)]
    pub k: f64,
    /// Rate ramp R, deg/h^2.
    #[arg(long = "r", default_value_t = 0.0)]
    pub r: f64,
    /// Drift of a coefficient: COEF=linear:END (linearly to END by the last
    /// sample) or COEF=steps:EVERY_S:FACTOR (times FACTOR every EVERY_S s). Repeatable.
    #[arg(long)]
    pub drift: Vec<String>,
    /// Seed of the random generator; axis i uses seed + i.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// csv, f64le, f32le or i32le [default: from the extension, else csv].
    #[arg(long)]
    pub format: Option<String>,
    /// rate, increment or angle.
    #[arg(long = "input", default_value = "rate")]
    pub kind: String,
    /// Unit of the written samples [default: deg/s for rate, arcsec otherwise].
    #[arg(long)]
    pub unit: Option<String>,
    /// Values are written divided by this (e.g. arcsec per count for i32le).
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    /// Write a time column `t` (s) first (CSV only).
    #[arg(long)]
    pub time_column: bool,
    /// Add exponentially correlated (first-order Gauss-Markov) rate noise:
    /// SIGMA:TAU_C, its standard deviation in deg/h and correlation time in s.
    #[arg(long, value_name = "SIGMA:TAU_C")]
    pub gauss_markov: Option<String>,
    /// Add a sinusoidal rate: AMPLITUDE:PERIOD, in deg/h and s.
    #[arg(long, value_name = "AMPLITUDE:PERIOD")]
    pub sine: Option<String>,
    /// Pass the output through a first-order low-pass filter with this
    /// cut-off, Hz.
    #[arg(long, value_name = "HZ")]
    pub lowpass_hz: Option<f64>,
    /// Round the output rate to steps of this size, in the written unit
    /// (e.g. 0.05 for 0.05 deg/s steps; --input rate only).
    #[arg(long, value_name = "STEP")]
    pub quantize: Option<f64>,
}

#[derive(Serialize)]
struct Summary<'a> {
    out: &'a PathBuf,
    format: Format,
    input: InputKind,
    unit: Unit,
    scale: f64,
    sample_rate_hz: f64,
    n_samples: usize,
    duration_s: f64,
    axes: &'a [String],
    seed: u64,
    truth: &'a NoiseSpec,
    /// What was added beyond the five terms (absent when nothing was).
    #[serde(skip_serializing_if = "Extras::is_none")]
    beyond_ieee952: Extras,
    /// The unit of each coefficient of `truth`, as an object like every
    /// other `units` gyrocast prints.
    units: std::collections::BTreeMap<&'static str, &'static str>,
}

pub fn run(args: &SimulateArgs) -> Result<(), CliError> {
    let format = match &args.format {
        Some(f) => f.parse()?,
        None => input::format_from_extension(&args.out),
    };
    let kind: InputKind = args.kind.parse()?;
    let unit: Unit = match &args.unit {
        Some(u) => u.parse()?,
        None if kind == InputKind::Rate => Unit::DegPerS,
        None => Unit::Arcsec,
    };
    if !(args.duration_s.is_finite() && args.duration_s > 0.0) {
        return Err(CliError::Flag {
            flag: "duration-s",
            message: format!(
                "must be a positive number of seconds, got {}",
                args.duration_s
            ),
        });
    }
    let rate = crate::recording::check_sample_rate(args.rate).map_err(|e| CliError::Flag {
        flag: "rate",
        message: e.to_string(),
    })?;
    let n_samples = (args.duration_s * rate).round() as usize;
    let mut spec = NoiseSpec {
        coefficients: Coefficients {
            q: args.q,
            n: args.n,
            b: args.b,
            k: args.k,
            r: args.r,
        },
        drift: DriftSpec::default(),
    };
    for d in &args.drift {
        parse_drift(d, &mut spec.drift)?;
    }
    let extras = extras(args, kind, unit)?;
    // One step per axis simulated, one for encoding, one for writing.
    let bar = progress::bar(args.axes.len() as u64 + 2, "simulating");
    let axes: Vec<(String, Vec<f64>)> = args
        .axes
        .par_iter()
        .enumerate()
        .map(|(i, name)| {
            let seed = args.seed.wrapping_add(i as u64);
            let axis = simulate_rate_dph(&spec, rate, n_samples, seed)
                .and_then(|mut v| extras.apply(&mut v, rate, seed).map(|()| v))
                .map(|v| (name.clone(), v));
            bar.inc(1);
            axis
        })
        .collect::<Result<_, _>>()
        .inspect_err(|_| bar.finish_and_clear())?;
    let bytes = encode(
        &axes,
        rate,
        &EncodeOptions {
            format,
            kind,
            unit,
            scale: args.scale,
            time_column: args.time_column,
        },
    )
    .inspect_err(|_| bar.finish_and_clear())?;
    bar.inc(1);
    let written = std::fs::write(&args.out, bytes).map_err(|source| CliError::Io {
        path: args.out.clone(),
        source,
    });
    bar.finish_and_clear();
    written?;
    print_json(&Summary {
        out: &args.out,
        format,
        input: kind,
        unit,
        scale: args.scale,
        sample_rate_hz: rate,
        n_samples,
        duration_s: n_samples as f64 / rate,
        axes: &args.axes,
        seed: args.seed,
        truth: &spec,
        beyond_ieee952: extras,
        units: crate::fit::Term::ALL
            .into_iter()
            .map(|t| (t.name(), t.unit()))
            .collect(),
    })
}

/// The effects beyond the five terms the flags ask for.
fn extras(args: &SimulateArgs, kind: InputKind, unit: Unit) -> Result<Extras, CliError> {
    let pair = |flag: &'static str, text: &str| -> Result<(f64, f64), CliError> {
        let bad = || CliError::Flag {
            flag,
            message: format!("{text:?}: expected two numbers as A:B"),
        };
        let (a, b) = text.split_once(':').ok_or_else(bad)?;
        Ok((
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
        ))
    };
    let quantize_dph = match args.quantize {
        None => None,
        Some(step) if kind == InputKind::Rate => Some(step * unit.to_internal()),
        Some(_) => {
            return Err(CliError::Flag {
                flag: "quantize",
                message: "quantizes a rate output: use it with --input rate".into(),
            });
        }
    };
    let extras = Extras {
        gauss_markov: args
            .gauss_markov
            .as_deref()
            .map(|t| pair("gauss-markov", t))
            .transpose()?
            .map(|(sigma_dph, tau_c_s)| GaussMarkov { sigma_dph, tau_c_s }),
        sine: args
            .sine
            .as_deref()
            .map(|t| pair("sine", t))
            .transpose()?
            .map(|(amplitude_dph, period_s)| Sine {
                amplitude_dph,
                period_s,
            }),
        lowpass_hz: args.lowpass_hz,
        quantize_dph,
    };
    extras.validate()?;
    Ok(extras)
}

/// Parses `COEF=linear:END` or `COEF=steps:EVERY_S:FACTOR` into `drift`.
fn parse_drift(text: &str, drift: &mut DriftSpec) -> Result<(), CliError> {
    let bad = |message: String| CliError::Flag {
        flag: "drift",
        message,
    };
    let (coef, rule) = text.split_once('=').ok_or_else(|| {
        bad(format!(
            "{text:?}: expected COEF=linear:END or COEF=steps:EVERY_S:FACTOR"
        ))
    })?;
    let number = |s: &str| -> Result<f64, CliError> {
        s.trim()
            .parse::<f64>()
            .map_err(|_| bad(format!("{text:?}: {s:?} is not a number")))
    };
    let parts: Vec<&str> = rule.split(':').collect();
    let d = match parts.as_slice() {
        ["linear", to] => Drift::Linear { to: number(to)? },
        ["steps", every, factor] => Drift::Steps {
            every_s: number(every)?,
            factor: number(factor)?,
        },
        _ => {
            return Err(bad(format!(
                "{text:?}: expected linear:END or steps:EVERY_S:FACTOR after '='"
            )));
        }
    };
    let slot = match coef.trim().to_ascii_uppercase().as_str() {
        "Q" => &mut drift.q,
        "N" => &mut drift.n,
        "B" => &mut drift.b,
        "K" => &mut drift.k,
        "R" => &mut drift.r,
        other => {
            return Err(bad(format!(
                "unknown coefficient {other:?}: expected Q, N, B, K or R"
            )));
        }
    };
    *slot = Some(d);
    Ok(())
}
