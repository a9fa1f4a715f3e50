//! `gyrocast forecast`: a forecast of a coefficient series read from a
//! file, with prediction intervals and, given `--threshold`, the
//! probability of crossing it. The file holds plain values or values with
//! their standard errors:
//! - a JSON array of numbers, or of `{"value": v, "std_error": s}` objects;
//! - one value per line, or `value,std_error` per line ('#' starts a
//!   comment).

use std::path::PathBuf;

use clap::Args;

use super::{CliError, print_json};
use crate::grey::{self, ForecastRequest, ImprovedParams, IntervalParams, Model};

#[derive(Debug, Args)]
pub struct ForecastArgs {
    /// Series: values, or values with standard errors (see `gyrocast forecast --help`).
    pub file: PathBuf,
    /// classic: GM(1,1), paper eqs. 1-9; improved: paper section 3.2;
    /// linear; mean; last; shift: one change in level, the mean after it;
    /// auto: the one of mean, linear, shift, classic and improved with the
    /// smallest information criterion (the points' standard errors known).
    #[arg(long, default_value = "classic", value_parser = parse_model)]
    pub model: Model,
    /// Steps to forecast past the last value.
    #[arg(long, default_value_t = crate::grey::DEFAULT_HORIZON)]
    pub horizon: usize,
    /// Also fit to all but the last K values and validate on them.
    #[arg(long, default_value_t = 0)]
    pub holdout: usize,
    /// Report the probability of exceeding this value within the horizon,
    /// and the first crossing.
    #[arg(long, allow_hyphen_values = true)]
    pub threshold: Option<f64>,
    /// Consecutive points that share data (overlapping frames: about
    /// frame_s / step_s); the bootstrap resamples blocks of this length.
    #[arg(long, default_value_t = 1)]
    pub block: usize,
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
        intervals: IntervalParams {
            block: args.block,
            ..IntervalParams::default()
        },
        threshold: args.threshold,
    };
    let report = grey::forecast(&series.values, series.std_error.as_deref(), &request)?;
    print_json(&report)
}

/// A series as read: values and, when every point has one, their
/// standard errors.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub values: Vec<f64>,
    pub std_error: Option<Vec<f64>>,
}

/// Reads a JSON array (of numbers or of `{"value", "std_error"}`
/// objects), or one `value` or `value,std_error` per line. Either every
/// point has a standard error or none has.
pub fn parse_series(text: &str) -> Result<Series, String> {
    let trimmed = text.trim_start();
    let mut points: Vec<(f64, Option<f64>)> = Vec::new();
    if trimmed.starts_with('[') {
        let values: Vec<serde_json::Value> = serde_json::from_str(trimmed)
            .map_err(|e| format!("not a JSON array of numbers or objects: {e}"))?;
        for (i, v) in values.iter().enumerate() {
            points.push(json_point(i, v)?);
        }
    } else {
        for (i, line) in text.lines().enumerate() {
            let line = line.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let mut fields = line.split(',').map(str::trim);
            let value = number(fields.next().unwrap_or(""), || format!("line {}", i + 1))?;
            let se = fields
                .next()
                .map(|f| std_error(f, || format!("line {}", i + 1)))
                .transpose()?;
            if fields.next().is_some() {
                return Err(format!(
                    "line {}: {line:?} has more than two fields (value,std_error)",
                    i + 1
                ));
            }
            points.push((value, se));
        }
    }
    let with_se = points.iter().filter(|p| p.1.is_some()).count();
    if with_se != 0 && with_se != points.len() {
        let missing = points.iter().position(|p| p.1.is_none()).unwrap_or(0);
        return Err(format!(
            "point {} has no standard error, but {with_se} others have one: give all or none",
            missing + 1
        ));
    }
    Ok(Series {
        values: points.iter().map(|p| p.0).collect(),
        std_error: (with_se > 0).then(|| points.iter().filter_map(|p| p.1).collect()),
    })
}

fn json_point(i: usize, v: &serde_json::Value) -> Result<(f64, Option<f64>), String> {
    let finite = |x: f64, what: &str| {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(format!("element {i}: {what} {x} is not finite"))
        }
    };
    match v {
        serde_json::Value::Number(n) => {
            let x = n
                .as_f64()
                .ok_or_else(|| format!("element {i} ({v}) is not a number"))?;
            Ok((finite(x, "value")?, None))
        }
        serde_json::Value::Object(o) => {
            let field = |name: &str| -> Result<Option<f64>, String> {
                match o.get(name) {
                    None | Some(serde_json::Value::Null) => Ok(None),
                    Some(x) => x
                        .as_f64()
                        .map(Some)
                        .ok_or_else(|| format!("element {i}: {name} ({x}) is not a number")),
                }
            };
            let value = field("value")?.ok_or_else(|| format!("element {i}: no \"value\""))?;
            let se = field("std_error")?;
            if let Some(s) = se
                && !(s.is_finite() && s >= 0.0)
            {
                return Err(format!("element {i}: std_error {s} is not finite and >= 0"));
            }
            Ok((finite(value, "value")?, se))
        }
        _ => Err(format!(
            "element {i} ({v}) is neither a number nor a {{\"value\", \"std_error\"}} object"
        )),
    }
}

fn number(field: &str, at: impl Fn() -> String) -> Result<f64, String> {
    match field.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("{}: {field:?} is not finite", at())),
        Err(_) => Err(format!("{}: {field:?} is not a number", at())),
    }
}

fn std_error(field: &str, at: impl Fn() -> String) -> Result<f64, String> {
    let v = number(field, &at)?;
    if v < 0.0 {
        return Err(format!("{}: std_error {field:?} is negative", at()));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_and_paired_series_parse() {
        let plain = parse_series("1.0\n# note\n2.5 # trailing\n").unwrap();
        assert_eq!(plain.values, vec![1.0, 2.5]);
        assert_eq!(plain.std_error, None);
        let pairs = parse_series("1.0,0.1\n2.0, 0.2\n").unwrap();
        assert_eq!(pairs.values, vec![1.0, 2.0]);
        assert_eq!(pairs.std_error, Some(vec![0.1, 0.2]));
        let json =
            parse_series(r#"[{"value": 1, "std_error": 0.5}, {"value": 2, "std_error": 0}]"#)
                .unwrap();
        assert_eq!(json.std_error, Some(vec![0.5, 0.0]));
        assert_eq!(parse_series("[1, 2.5]").unwrap().values, vec![1.0, 2.5]);
    }

    #[test]
    fn bad_series_name_the_line_or_element() {
        let mixed = parse_series("1.0,0.1\n2.0\n").unwrap_err();
        assert!(mixed.contains("point 2 has no standard error"), "{mixed}");
        assert!(
            parse_series("1,-0.1")
                .unwrap_err()
                .contains("line 1: std_error")
        );
        assert!(
            parse_series("1,2,3")
                .unwrap_err()
                .contains("more than two fields")
        );
        assert!(parse_series("x").unwrap_err().contains("line 1"));
        let e = parse_series(r#"[{"std_error": 1}]"#).unwrap_err();
        assert!(e.contains("element 0: no \"value\""), "{e}");
    }
}
