//! The `gyrocast` command line: argument definitions and dispatch. Each
//! subcommand reads its input, calls the pure library once (or, for
//! `upload`, a running server), and prints JSON.

mod analyze;
mod backup;
mod error;
mod export;
mod forecast;
mod input;
mod keys;
mod migrate_db;
mod progress;
mod serve;
mod simulate;
mod summary;
mod upload;
mod webhook_secret;
mod worker;

use clap::{Parser, Subcommand};

pub use error::CliError;

#[derive(Debug, Parser)]
#[command(
    name = "gyrocast",
    version,
    about = "Dynamic Allan variance, IEEE Std 952 fits and grey forecasts for gyroscopes",
    long_about = None
)]
pub struct Cli {
    /// With no subcommand, gyrocast serves HTTP with the defaults of `serve`.
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Serve the HTTP API with its durable job queue (the default).
    Serve(serve::ServeArgs),
    /// Allan deviation, IEEE 952 coefficients and per-frame coefficients of a recording.
    Analyze(analyze::AnalyzeArgs),
    /// Grey GM(1,1) forecast of a coefficient series.
    Forecast(forecast::ForecastArgs),
    /// Write a simulated IEEE 952 gyro recording.
    Simulate(simulate::SimulateArgs),
    /// Consistent online copy of the database (VACUUM INTO).
    Backup(backup::BackupArgs),
    /// Create, list and revoke API keys.
    Keys(keys::KeysArgs),
    /// Upload a recording to a running server; --wait follows its job.
    Upload(upload::UploadArgs),
    /// Print the webhook signing secret kept in the database (generating it if absent).
    WebhookSecret(webhook_secret::WebhookSecretArgs),
    /// Analyse queued jobs of a PostgreSQL database shared with API nodes (no HTTP).
    Worker(worker::WorkerArgs),
    /// Copy a SQLite database into an empty PostgreSQL one, then verify counts and a frames checksum.
    MigrateDb(migrate_db::MigrateDbArgs),
    /// Write a run's noise terms for another tool (Kalibr's imu.yaml).
    Export(export::ExportArgs),
}

/// Runs one parsed command line, writing its result to stdout.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        None => serve::run(&serve::ServeArgs::default()),
        Some(Command::Serve(args)) => serve::run(&args),
        Some(Command::Analyze(args)) => analyze::run(&args),
        Some(Command::Forecast(args)) => forecast::run(&args),
        Some(Command::Simulate(args)) => simulate::run(&args),
        Some(Command::Backup(args)) => backup::run(&args),
        Some(Command::Keys(args)) => keys::run(&args),
        Some(Command::Upload(args)) => upload::run(&args),
        Some(Command::WebhookSecret(args)) => webhook_secret::run(&args),
        Some(Command::MigrateDb(args)) => migrate_db::run(&args),
        Some(Command::Worker(args)) => worker::run(&args),
        Some(Command::Export(args)) => export::run(&args),
    }
}

/// Prints a value as pretty JSON on stdout.
fn print_json<T: serde::Serialize>(value: &T) -> Result<(), CliError> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    serde_json::to_writer_pretty(&mut out, value).map_err(|e| CliError::Output(e.to_string()))?;
    writeln!(out).map_err(|e| CliError::Output(e.to_string()))
}
