//! `gyrocast export kalibr RUN`: a stored run's noise terms as Kalibr's
//! `imu.yaml`, on stdout or into `--out`. RUN is the JSON file of
//! `gyrocast analyze --json`, or a run id of the database `--db`.

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};

use super::CliError;
use crate::analysis::StoredReport;
use crate::export::kalibr::{self, RosTopic};
use crate::storage::Store;

#[derive(Debug, Args)]
pub struct ExportArgs {
    #[command(subcommand)]
    pub format: ExportFormat,
}

#[derive(Debug, Subcommand)]
pub enum ExportFormat {
    /// Kalibr's imu.yaml: noise density and random walk in Kalibr's units,
    /// with a comment on which IEEE Std 952 term each is.
    Kalibr {
        /// The JSON of `gyrocast analyze --json` (a file), or a run id of --db.
        run: String,
        /// The IMU topic written as `rostopic`.
        #[arg(long, default_value = "/imu0", value_parser = parse_topic)]
        topic: RosTopic,
        /// Database of a run id.
        #[arg(long, env = "GYROCAST_DB", default_value = "sqlite://gyrocast.db")]
        db: String,
        /// Write the file here rather than to stdout.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

fn parse_topic(s: &str) -> Result<RosTopic, String> {
    RosTopic::parse(s).map_err(|e| e.to_string())
}

pub fn run(args: &ExportArgs) -> Result<(), CliError> {
    let ExportFormat::Kalibr {
        run,
        topic,
        db,
        out,
    } = &args.format;
    let path = Path::new(run);
    let (report, source) = match run.parse::<i64>() {
        Ok(id) if !path.exists() => (stored(db, id)?, format!("run {id}")),
        _ => (from_file(path)?, format!("file {}", path.display())),
    };
    let yaml = kalibr::kalibr_yaml(&report, &source, topic).map_err(|e| CliError::Series {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    match out {
        Some(out) => std::fs::write(out, yaml).map_err(|source| CliError::Io {
            path: out.clone(),
            source,
        }),
        None => {
            print!("{yaml}");
            Ok(())
        }
    }
}

fn from_file(path: &Path) -> Result<StoredReport, CliError> {
    let bytes = std::fs::read(path).map_err(|source| CliError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    serde_json::from_slice(&bytes).map_err(|e| CliError::Series {
        path: path.to_path_buf(),
        message: format!("not the JSON of `gyrocast analyze --json`: {e}"),
    })
}

fn stored(db: &str, id: i64) -> Result<StoredReport, CliError> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| CliError::Output(e.to_string()))?;
    // Reading a run must not leave an empty database behind a typo.
    if let Some(path) = crate::storage::database_path(db)
        && !Path::new(&path).exists()
    {
        return Err(CliError::Flag {
            flag: "db",
            message: format!("there is no database at {path}"),
        });
    }
    runtime.block_on(async {
        let store = Store::open(db)
            .await
            .map_err(crate::server::ServerError::from)?;
        let db_err = |e| CliError::Server(crate::server::ServerError::from(e));
        let report = store.analysis(id).await.map_err(db_err);
        store.close().await;
        report?.ok_or_else(|| CliError::Flag {
            flag: "db",
            message: format!("{db} has no analysed run {id}"),
        })
    })
}
