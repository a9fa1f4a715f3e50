//! `gyrocast forecast`: a grey forecast of a series read from a file (a
//! JSON array of numbers, or one number per line).

use std::path::PathBuf;

use clap::Args;

use super::{CliError, print_json};
use crate::grey::{self, ForecastRequest, ImprovedParams, Model};

#[derive(Debug, Args)]
pub struct ForecastArgs {
    /// Series: a JSON array of numbers, or one number per line ('#' starts a comment).
    pub file: PathBuf,
    /// classic: GM(1,1) per paper eqs. 1-9; improved: paper section 3.2.
    #[arg(long, default_value = "classic", value_parser = parse_model)]
    pub model: Model,
    /// Steps to forecast past the training part.
    #[arg(long, default_value_t = crate::grey::DEFAULT_HORIZON)]
    pub horizon: usize,
    /// Train on all but the last K values and validate on them.
    #[arg(long, default_value_t = 0)]
    pub holdout: usize,
}

fn parse_model(s: &str) -> Result<Model, String> {
    s.parse().map_err(|e: grey::GreyError| e.to_string())
}

pub fn run(args: &ForecastArgs) -> Result<(), CliError> {
    let text = std::fs::read_to_string(&args.file).map_err(|source| CliError::Io {
        path: args.file.clone(),
        source,
    })?;
    let series = parse_series(&text).map_err(|message| CliError::Series {
        path: args.file.clone(),
        message,
    })?;
    let request = ForecastRequest {
        model: args.model,
        horizon: args.horizon,
        holdout: args.holdout,
        improved: ImprovedParams::default(),
    };
    let report = grey::forecast(&series, &request)?;
    print_json(&report)
}

/// Reads a JSON array of numbers, or one number per line.
pub fn parse_series(text: &str) -> Result<Vec<f64>, String> {
    let trimmed = text.trim_start();
    if trimmed.starts_with('[') {
        let values: Vec<serde_json::Value> = serde_json::from_str(trimmed)
            .map_err(|e| format!("not a JSON array of numbers: {e}"))?;
        return values
            .iter()
            .enumerate()
            .map(|(i, v)| {
                v.as_f64()
                    .ok_or_else(|| format!("element {i} ({v}) is not a number"))
            })
            .collect();
    }
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        match line.parse::<f64>() {
            Ok(v) if v.is_finite() => out.push(v),
            Ok(_) => return Err(format!("line {}: {line:?} is not finite", i + 1)),
            Err(_) => return Err(format!("line {}: {line:?} is not a number", i + 1)),
        }
    }
    Ok(out)
}
