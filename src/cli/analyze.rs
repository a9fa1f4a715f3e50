//! `gyrocast analyze`: the whole-run and per-frame analysis of one file.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use clap::Args;

use super::{CliError, input, print_json, progress, summary};
use crate::allan::{Deviation, TauSpec};
use crate::analysis::{self, AnalysisParams, AnalysisReport, NoiseTypes};
use crate::chart;
use crate::export::csv;
use crate::recording::{
    ColumnChoice, Format, GapPolicy, InputKind, Recording, RecordingOptions, Unit, split_at_gaps,
};

#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    /// Recording: CSV with a header row, raw little-endian binary, or a ROS
    /// bag of IMU messages (ROS 2 .mcap, ROS 1 .bag).
    pub file: PathBuf,
    /// Sample rate, Hz [default: measured from the CSV's time column].
    #[arg(long)]
    pub rate: Option<f64>,
    /// What each sample is: rate, increment (angle per sample) or angle
    /// (accumulated) [required but for a bag, whose messages are rates].
    #[arg(long = "input", value_parser = parse_kind)]
    pub kind: Option<InputKind>,
    /// Unit of the samples: deg/s, deg/h, rad/s (rate); arcsec, deg, rad,
    /// urad (increment); arcsec, deg, rad (angle) [required but for a bag,
    /// whose messages are in rad/s].
    #[arg(long, value_parser = parse_unit)]
    pub unit: Option<Unit>,
    /// File format: csv, f64le, f32le, i32le, mcap (a ROS 2 bag) or bag (a
    /// ROS 1 bag) [default: from the extension, else csv].
    #[arg(long, value_parser = parse_format)]
    pub format: Option<Format>,
    /// The IMU topic of a bag (sensor_msgs/Imu messages) [default: its only
    /// IMU topic; with several, the error lists them].
    #[arg(long)]
    pub topic: Option<String>,
    /// Interleaved axes in a binary file.
    #[arg(long, default_value_t = 1)]
    pub axes: usize,
    /// Multiplies every sample, e.g. arcsec per pulse for pulse counts.
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    /// The CSV column that holds time [default: one named t, time or
    /// timestamp, with a unit such as time_s, "Time (s)" or timestamp_ns].
    #[arg(long)]
    pub time_column: Option<String>,
    /// The CSV columns that are gyro axes, e.g. gx,gy,gz [default: every
    /// column that is not time].
    #[arg(long)]
    pub columns: Option<String>,
    /// Frame length of the dynamic Allan variance, s [default: 20; when not
    /// given and 20 s frames do not fit the recording, frames are skipped
    /// with a warning instead of failing].
    #[arg(long)]
    pub frame_s: Option<f64>,
    /// Frame step, s [default: the frame length, i.e. back-to-back frames].
    #[arg(long)]
    pub step_s: Option<f64>,
    /// Tau grid: octave, decade, log:N (N points per decade) or a comma-separated list of seconds [default: log:10].
    #[arg(long, value_parser = parse_taus)]
    pub taus: Option<TauSpec>,
    /// Noise type of each tau's 68.3 % band: model (the data's where at
    /// least 30 averages identify it, else one the fitted model supports) or
    /// data (the data's at every tau, as Stable32 does).
    #[arg(long, value_parser = parse_noise_types, default_value = "model")]
    pub noise_types: NoiseTypes,
    /// Also write the whole-run Allan chart (SVG) of one axis to this file.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// The axis charted by --plot [default: the first].
    #[arg(long, requires = "plot")]
    pub plot_axis: Option<String>,
    /// Also write the whole-run Allan table of every axis (tau, m, n,
    /// alpha, edf, adev and its 68.3 % bounds) to this CSV file; with
    /// --deviation, that deviation's table.
    #[arg(long)]
    pub curve_csv: Option<PathBuf>,
    /// Also compute this deviation of the whole run on the --taus grid,
    /// with its 68.3 % bounds, as allantools defines it: oadev, mdev,
    /// hdev, ohdev (Hadamard: blind to a rate ramp), tdev (arcsec) or
    /// totdev. The fit always uses oadev.
    #[arg(long, value_parser = parse_deviation)]
    pub deviation: Option<Deviation>,
    /// A time column with gaps (steps over 1.5 sample periods): refuse the
    /// file, or split it and analyse each gap-free stretch as a recording
    /// of its own (stretches shorter than one frame are left out). With
    /// split, the JSON is {"stretches": [{"offset_s", "report"}],
    /// "dropped": [...]}, and --plot and --curve-csv write one file per
    /// stretch, numbered FILE-1, FILE-2, ...
    #[arg(long, value_parser = parse_gaps, default_value = "refuse")]
    pub gaps: GapPolicy,
    /// Print the full report as JSON, also on a terminal (a pipe always
    /// gets JSON; a terminal otherwise gets a short table).
    #[arg(long)]
    pub json: bool,
}

fn parse_noise_types(s: &str) -> Result<NoiseTypes, String> {
    s.parse()
        .map_err(|e: analysis::UnknownNoiseTypes| e.to_string())
}

fn parse_deviation(s: &str) -> Result<Deviation, String> {
    s.parse()
        .map_err(|e: crate::allan::UnknownDeviation| e.to_string())
}

fn parse_gaps(s: &str) -> Result<GapPolicy, String> {
    s.parse()
        .map_err(|e: crate::recording::RecordingError| e.to_string())
}

fn parse_kind(s: &str) -> Result<InputKind, String> {
    s.parse()
        .map_err(|e: crate::recording::RecordingError| e.to_string())
}

fn parse_unit(s: &str) -> Result<Unit, String> {
    s.parse()
        .map_err(|e: crate::recording::RecordingError| e.to_string())
}

fn parse_format(s: &str) -> Result<Format, String> {
    s.parse()
        .map_err(|e: crate::recording::RecordingError| e.to_string())
}

fn parse_taus(s: &str) -> Result<TauSpec, String> {
    s.parse()
        .map_err(|e: crate::allan::AllanError| e.to_string())
}

pub fn run(args: &AnalyzeArgs) -> Result<(), CliError> {
    let format = args
        .format
        .unwrap_or_else(|| input::format_from_extension(&args.file));
    let (kind, unit) = kind_and_unit(args, format)?;
    let opts = RecordingOptions {
        sample_rate_hz: args
            .rate
            .map(crate::recording::check_sample_rate)
            .transpose()
            .map_err(|e| CliError::Flag {
                flag: "rate",
                message: e.to_string(),
            })?,
        kind,
        unit,
        min_samples: 0,
        gaps: args.gaps,
    };
    crate::recording::units::check_unit_for_kind(kind, unit)?;
    let columns = ColumnChoice {
        time: args.time_column.clone(),
        axes: args
            .columns
            .as_deref()
            .map(ColumnChoice::parse_axes)
            .transpose()
            .map_err(|message| CliError::Flag {
                flag: "columns",
                message,
            })?,
    };
    let table = input::read_table(
        &args.file,
        format,
        args.axes,
        args.scale,
        &columns,
        args.topic.as_deref(),
    )?;
    let rec = Recording::from_table(table, &opts).map_err(|source| CliError::Recording {
        path: args.file.clone(),
        source,
    })?;
    let params = AnalysisParams {
        frame_s: args.frame_s.unwrap_or(analysis::DEFAULT_FRAME_S),
        step_s: args.step_s,
        taus: args.taus.clone().unwrap_or_default(),
        noise_types: args.noise_types,
        require_frames: args.frame_s.is_some(),
        deviation: args.deviation,
        ..AnalysisParams::default()
    };
    let json = args.json || !std::io::stdout().is_terminal();
    if args.gaps == GapPolicy::Refuse {
        let report = analyze_one(&rec, &params)?;
        write_outputs(args, &report, None)?;
        return if json {
            print_json(&report)
        } else {
            print!(
                "{}",
                summary::summary(&args.file.display().to_string(), &report)
            );
            Ok(())
        };
    }
    // One frame is the shortest stretch worth analysing.
    let frame_samples = (params.frame_s * rec.sample_rate_hz).ceil() as usize;
    let (stretches, dropped) = split_at_gaps(rec, frame_samples);
    if stretches.is_empty() {
        return Err(CliError::Flag {
            flag: "gaps",
            message: format!(
                "no gap-free stretch of {} is as long as one {} s frame",
                args.file.display(),
                params.frame_s
            ),
        });
    }
    let several = stretches.len() > 1;
    let mut reports = Vec::with_capacity(stretches.len());
    for (k, stretch) in stretches.iter().enumerate() {
        let report = analyze_one(&stretch.rec, &params)?;
        write_outputs(args, &report, several.then_some(k + 1))?;
        reports.push(serde_json::json!({"offset_s": stretch.offset_s, "report": report}));
        if !json {
            let name = format!(
                "{} (stretch {} of {}, from {} s)",
                args.file.display(),
                k + 1,
                stretches.len(),
                stretch.offset_s
            );
            print!("{}", summary::summary(&name, &report));
        }
    }
    if json {
        return print_json(&serde_json::json!({"stretches": reports, "dropped": dropped}));
    }
    for d in &dropped {
        println!(
            "left out: a stretch of {} samples from {} s, shorter than one frame",
            d.n_samples, d.offset_s
        );
    }
    Ok(())
}

/// `--input` and `--unit`: required for samples; for a bag's IMU messages
/// rate in rad/s, which the flags may only repeat.
fn kind_and_unit(args: &AnalyzeArgs, format: Format) -> Result<(InputKind, Unit), CliError> {
    match format.bag() {
        None => {
            let required = |flag: &'static str| CliError::Flag {
                flag,
                message: "is required for CSV and binary files (see --help)".into(),
            };
            Ok((
                args.kind.ok_or_else(|| required("input"))?,
                args.unit.ok_or_else(|| required("unit"))?,
            ))
        }
        Some(_) => {
            let kind = args.kind.unwrap_or(InputKind::Rate);
            let unit = args.unit.unwrap_or(Unit::RadPerS);
            if (kind, unit) != (InputKind::Rate, Unit::RadPerS) {
                return Err(CliError::Flag {
                    flag: "unit",
                    message: "a bag's sensor_msgs/Imu angular_velocity is a rate in rad/s: leave --input and --unit out for a bag".into(),
                });
            }
            Ok((kind, unit))
        }
    }
}

fn analyze_one(rec: &Recording, params: &AnalysisParams) -> Result<AnalysisReport, CliError> {
    let bar = progress::bar(progress::FRACTION_STEPS, "analyzing");
    let report = analysis::analyze(rec, params, &|f| progress::set_fraction(&bar, f));
    bar.finish_and_clear();
    Ok(report?)
}

/// The files of `--plot` and `--curve-csv`, numbered `-k` for stretch k
/// of a split recording.
fn write_outputs(
    args: &AnalyzeArgs,
    report: &AnalysisReport,
    stretch: Option<usize>,
) -> Result<(), CliError> {
    if let Some(out) = &args.plot {
        write_plot(
            &numbered(out, stretch),
            args.plot_axis.as_deref(),
            &args.file,
            report,
        )?;
    }
    if let Some(out) = &args.curve_csv {
        let tables: Vec<csv::AllanTable> = report
            .axes
            .iter()
            .map(|a| match &a.deviation {
                Some(d) => csv::AllanTable::of_deviation(&a.name, d),
                None => csv::AllanTable::of_curve(&a.name, &a.allan),
            })
            .collect();
        write_file(&numbered(out, stretch), csv::allan_csv(&tables))?;
    }
    Ok(())
}

/// `dir/name.ext` as `dir/name-k.ext` for stretch k.
fn numbered(path: &Path, stretch: Option<usize>) -> PathBuf {
    let Some(k) = stretch else {
        return path.to_path_buf();
    };
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match path.extension() {
        Some(ext) => format!("{stem}-{k}.{}", ext.to_string_lossy()),
        None => format!("{stem}-{k}"),
    };
    path.with_file_name(name)
}

fn write_file(out: &Path, text: String) -> Result<(), CliError> {
    std::fs::write(out, text).map_err(|source| CliError::Io {
        path: out.to_path_buf(),
        source,
    })
}

/// Writes the Allan chart of the named axis (or the first) to `out`.
fn write_plot(
    out: &Path,
    axis: Option<&str>,
    file: &Path,
    report: &AnalysisReport,
) -> Result<(), CliError> {
    let chosen = match axis {
        Some(name) => report.axes.iter().find(|a| a.name == name),
        None => report.axes.first(),
    }
    .ok_or_else(|| CliError::Flag {
        flag: "plot-axis",
        message: format!(
            "no axis {:?}; the axes are {}",
            axis.unwrap_or(""),
            report
                .axes
                .iter()
                .map(|a| a.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    })?;
    let name = file
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let title = format!("{name}: axis {}, whole run", chosen.name);
    let svg = chart::AllanChart::from_axis(title, chosen).render(chart::Size::DEFAULT);
    write_file(out, svg)
}
