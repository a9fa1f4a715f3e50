//! `gyrocast migrate-db --from URL --to URL`: copies a whole database into
//! an empty one (typically a lab's SQLite file into the PostgreSQL
//! database its nodes will share), then verifies per-table row counts and
//! a checksum of the frames, and prints that report as JSON. Progress goes
//! to stderr. Stop the server on the source first: a SQLite database in
//! use (its lock file held) is refused, as is a non-empty target.

use std::fs::File;

use clap::Args;

use super::{CliError, print_json};
use crate::server::{database_path, take_lock};
use crate::storage::{CopyError, Store, copy_database, same_database};

#[derive(Debug, Args)]
pub struct MigrateDbArgs {
    /// Database to copy, e.g. sqlite://lab.db (migrated to this version's
    /// schema first, as `serve` would; otherwise only read).
    #[arg(long)]
    pub from: String,
    /// Empty database to copy into, e.g. postgres://user@host/gyrocast
    /// (an existing, empty PostgreSQL database, or a new SQLite file;
    /// migrated first).
    #[arg(long)]
    pub to: String,
}

pub fn run(args: &MigrateDbArgs) -> Result<(), CliError> {
    if same_database(&args.from, &args.to) {
        return Err(CopyError::SameDatabase {
            url: args.to.clone(),
        }
        .into());
    }
    if let Some(path) = database_path(&args.from)
        && !std::path::Path::new(&path).exists()
    {
        return Err(CliError::Flag {
            flag: "from",
            message: format!("{path} does not exist"),
        });
    }
    // A server writing to either side while the copy runs would lose its
    // writes (source) or mix them in (target): take the lock `serve` takes.
    let _locks = [&args.from, &args.to]
        .into_iter()
        .filter_map(|url| database_path(url))
        .map(|path| take_lock(&path))
        .collect::<Result<Vec<File>, _>>()?;
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| CliError::Output(e.to_string()))?;
    let report = runtime.block_on(async {
        let from = Store::open(&args.from).await.map_err(|e| CliError::Flag {
            flag: "from",
            message: e.to_string(),
        })?;
        let to = match Store::open(&args.to).await {
            Ok(to) => to,
            Err(e) => {
                from.close().await;
                return Err(CliError::Flag {
                    flag: "to",
                    message: e.to_string(),
                });
            }
        };
        let report = copy_database(&from, &to, |table, rows| {
            eprintln!("copying {table}: {rows} rows");
        })
        .await;
        from.close().await;
        to.close().await;
        Ok::<_, CliError>(report?)
    })?;
    eprintln!(
        "copied and verified {} tables in {:.1} s",
        report.tables.len(),
        report.seconds
    );
    print_json(&report)
}
