//! Copying a whole database into an empty one (`gyrocast migrate-db`),
//! e.g. a lab's SQLite file into the PostgreSQL database its nodes will
//! share, then proving the copy: per-table row counts and a SHA-256 of
//! every frame must be equal on both sides.
//!
//! [`TABLES`] is the one description of what is copied: every table in
//! foreign-key order, its columns with their declared types and the
//! primary key it is paged by. Before copying, both databases' schemas
//! are checked against it, so a column or table added by a later
//! migration but not listed here stops the copy instead of being left
//! behind. `_sqlx_migrations` (each database migrates itself),
//! `sqlite_sequence` and PostgreSQL's `generations` (node caches, set
//! afresh below) are not copied.
//!
//! The source is read in one read transaction (one snapshot) and written
//! into the target in one transaction, page by page, so neither side is
//! ever held in memory whole (runs, with their samples, 16 at a time).

use std::time::Instant;

use serde::Serialize;
use sha2::{Digest, Sha256};
use sqlx::any::{AnyArguments, AnyRow};
use sqlx::{Any, AnyConnection, AssertSqlSafe, Row};
use thiserror::Error;

use super::{Backend, Store, StoreError};

/// Why a copy was refused or failed. Nothing is committed to the target
/// unless every table was copied; a verification error comes after the
/// commit and means the target must not be used.
#[derive(Debug, Error)]
pub enum CopyError {
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error(
        "the target database is not empty: table {table} has {rows} rows \
         (migrate-db copies into an empty database only)"
    )]
    TargetNotEmpty { table: &'static str, rows: u64 },
    #[error("the source and the target are the same database ({url})")]
    SameDatabase { url: String },
    #[error(
        "the {side} database's schema is not the one migrate-db copies: table {table} {detail}"
    )]
    Schema {
        side: &'static str,
        table: String,
        detail: String,
    },
    #[error("reading {table}.{column} from the source: {source}")]
    Decode {
        table: &'static str,
        column: &'static str,
        source: sqlx::Error,
    },
    #[error("copying table {table}: {source}")]
    Write {
        table: &'static str,
        source: sqlx::Error,
    },
    #[error(
        "verification failed: table {table} has {source_rows} rows in the source \
         and {target_rows} in the target"
    )]
    CountMismatch {
        table: &'static str,
        source_rows: u64,
        target_rows: u64,
    },
    #[error(
        "verification failed: the checksum of table frames differs \
         (source {source_sha256}, target {target_sha256})"
    )]
    ChecksumMismatch {
        source_sha256: String,
        target_sha256: String,
    },
}

impl From<sqlx::Error> for CopyError {
    fn from(e: sqlx::Error) -> Self {
        CopyError::Store(StoreError::Database(e))
    }
}

/// The rows of one table, the same on both sides.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct TableCount {
    pub table: &'static str,
    pub rows: u64,
}

/// What [`copy_database`] copied and verified.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CopyReport {
    /// Every copied table, in the order copied.
    pub tables: Vec<TableCount>,
    /// SHA-256 (hex) of every frame, equal on both sides; see
    /// [`frames_checksum`].
    pub frames_sha256: String,
    /// Wall time of the copy and its verification.
    pub seconds: f64,
}

/// A column's declared type, which is the type its values are moved as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// INTEGER / BIGINT: `i64`.
    Int,
    /// REAL / DOUBLE PRECISION: `f64`.
    Real,
    /// TEXT: `String`.
    Text,
    /// BLOB / BYTEA: `Vec<u8>`.
    Blob,
}

use Kind::{Blob, Int, Real, Text};

/// One copied table.
#[derive(Debug)]
struct Table {
    name: &'static str,
    /// Every column, with its declared type.
    columns: &'static [(&'static str, Kind)],
    /// The primary key: the order rows are read and paged in.
    key: &'static [&'static str],
    /// Rows read from the source at a time.
    page: usize,
    /// One row per INSERT, for tables of large blobs, so that a page is
    /// not copied once more into one statement's arguments; otherwise
    /// [`Table::insert_rows`].
    one_row_inserts: bool,
    /// `id` is an identity / AUTOINCREMENT column whose sequence must be
    /// moved past the copied ids.
    identity: bool,
}

impl Table {
    /// Rows per INSERT: about [`PARAMS_PER_INSERT`] values (SQLite binds a
    /// statement's parameters in time quadratic in their number).
    fn insert_rows(&self) -> usize {
        if self.one_row_inserts {
            1
        } else {
            (PARAMS_PER_INSERT / self.columns.len()).max(1)
        }
    }
}

/// Every copied table, parents before children.
const TABLES: &[Table] = &[
    Table {
        name: "gyros",
        columns: &[("serial", Text), ("created_us", Int)],
        key: &["serial"],
        page: 2000,
        one_row_inserts: false,
        identity: false,
    },
    Table {
        name: "batches",
        columns: &[("id", Int), ("created_us", Int)],
        key: &["id"],
        page: 2000,
        one_row_inserts: false,
        identity: true,
    },
    Table {
        name: "runs",
        columns: &[
            ("id", Int),
            ("serial", Text),
            ("sha256", Text),
            ("idempotency_key", Text),
            ("label", Text),
            ("sample_rate_hz", Real),
            ("n_samples", Int),
            ("axes_json", Text),
            ("input_kind", Text),
            ("unit", Text),
            ("format", Text),
            ("scale", Real),
            ("frame_s", Real),
            ("signal", Text),
            ("samples", Blob),
            ("body_bytes", Int),
            ("started_us", Int),
            ("created_us", Int),
            ("analysis_json", Text),
            ("method_version", Int),
        ],
        key: &["id"],
        page: 16,
        one_row_inserts: true,
        identity: true,
    },
    Table {
        name: "jobs",
        columns: &[
            ("id", Int),
            ("run_id", Int),
            ("batch_id", Int),
            ("status", Text),
            ("params_json", Text),
            ("progress", Real),
            ("attempts", Int),
            ("max_attempts", Int),
            ("interruptions", Int),
            ("error_json", Text),
            ("lease_owner", Text),
            ("lease_until_us", Int),
            ("created_us", Int),
            ("started_us", Int),
            ("finished_us", Int),
            ("callback_url", Text),
        ],
        key: &["id"],
        page: 2000,
        one_row_inserts: false,
        identity: true,
    },
    Table {
        name: "frames",
        columns: &[
            ("run_id", Int),
            ("axis", Text),
            ("frame_index", Int),
            ("start_s", Real),
            ("end_s", Real),
            ("t_us", Int),
            ("q", Real),
            ("n", Real),
            ("b", Real),
            ("k", Real),
            ("r", Real),
            ("method_version", Int),
            ("q_se", Real),
            ("n_se", Real),
            ("b_se", Real),
            ("k_se", Real),
            ("r_se", Real),
        ],
        key: &["run_id", "axis", "frame_index"],
        page: 4000,
        one_row_inserts: false,
        identity: false,
    },
    Table {
        name: "forecasts",
        columns: &[
            ("serial", Text),
            ("axis", Text),
            ("coefficient", Text),
            ("model", Text),
            ("latest", Real),
            ("at_horizon", Real),
            ("a", Real),
            ("grade", Int),
            ("horizon", Int),
            ("path", Blob),
            ("updated_us", Int),
            ("path_sd", Blob),
            ("chosen_model", Text),
        ],
        key: &["serial", "axis", "coefficient", "model"],
        page: 1000,
        one_row_inserts: false,
        identity: false,
    },
    Table {
        // Each report is a JSON document of tens of kB: small pages, one
        // row per INSERT.
        name: "forecast_reports",
        columns: &[
            ("serial", Text),
            ("axis", Text),
            ("coefficient", Text),
            ("model", Text),
            ("inputs", Text),
            ("report", Text),
        ],
        key: &["serial", "axis", "coefficient", "model"],
        page: 100,
        one_row_inserts: true,
        identity: false,
    },
    Table {
        name: "api_keys",
        columns: &[
            ("id", Int),
            ("role", Text),
            ("label", Text),
            ("sha256", Blob),
            ("created_us", Int),
            ("revoked_us", Int),
        ],
        key: &["id"],
        page: 2000,
        one_row_inserts: false,
        identity: true,
    },
    Table {
        name: "settings",
        columns: &[("name", Text), ("value", Text)],
        key: &["name"],
        page: 2000,
        one_row_inserts: false,
        identity: false,
    },
    Table {
        name: "deliveries",
        columns: &[
            ("id", Int),
            ("delivery_id", Text),
            ("job_id", Int),
            ("url", Text),
            ("event", Text),
            ("body", Text),
            ("state", Text),
            ("attempts", Int),
            ("next_attempt_us", Int),
            ("created_us", Int),
            ("finished_us", Int),
            ("target", Text),
            ("lease_owner", Text),
            ("lease_until_us", Int),
        ],
        key: &["id"],
        page: 1000,
        one_row_inserts: false,
        identity: true,
    },
    Table {
        name: "delivery_attempts",
        columns: &[
            ("delivery_id", Int),
            ("attempt", Int),
            ("at_us", Int),
            ("http_status", Int),
            ("error", Text),
            ("duration_ms", Int),
            ("class", Text),
        ],
        key: &["delivery_id", "attempt"],
        page: 2000,
        one_row_inserts: false,
        identity: false,
    },
];

/// Tables that exist but are deliberately not copied (besides SQLite's
/// own `sqlite_*`).
const NOT_COPIED: &[&str] = &["_sqlx_migrations", "generations"];

/// Bound values per multi-row INSERT, roughly.
const PARAMS_PER_INSERT: usize = 400;

/// Runs with frames whose checksums are read at a time.
const CHECKSUM_RUNS: usize = 256;

/// One value, as the type its column declares; `None` is NULL.
#[derive(Debug, Clone, PartialEq)]
enum Value {
    Int(Option<i64>),
    Real(Option<f64>),
    Text(Option<String>),
    Blob(Option<Vec<u8>>),
}

type AnyQuery = sqlx::query::Query<'static, Any, AnyArguments>;

impl Value {
    fn bind(self, query: AnyQuery) -> AnyQuery {
        match self {
            Value::Int(v) => query.bind(v),
            Value::Real(v) => query.bind(v),
            Value::Text(v) => query.bind(v),
            Value::Blob(v) => query.bind(v),
        }
    }

    /// Appends the canonical form of the value to `out`: `n` for NULL,
    /// `i<decimal>`, `f<16 hex digits of the IEEE bits>` (so every float,
    /// including -0 and NaN, is exact), `t<byte length>:<text>`,
    /// `b<byte length>:<bytes>`; then a 0x1f separator.
    fn canonical(&self, out: &mut Vec<u8>) {
        use std::io::Write;
        // Writing to a Vec cannot fail.
        let _ = match self {
            Value::Int(None) | Value::Real(None) | Value::Text(None) | Value::Blob(None) => {
                write!(out, "n")
            }
            Value::Int(Some(v)) => write!(out, "i{v}"),
            Value::Real(Some(v)) => write!(out, "f{:016x}", v.to_bits()),
            Value::Text(Some(s)) => write!(out, "t{}:{s}", s.len()),
            Value::Blob(Some(b)) => write!(out, "b{}:", b.len()).and_then(|()| out.write_all(b)),
        };
        out.push(0x1f);
    }
}

fn column_list(table: &Table) -> String {
    let names: Vec<&str> = table.columns.iter().map(|(name, _)| *name).collect();
    names.join(", ")
}

/// `$first, $first+1, ...`, `n` of them.
fn placeholders(first: usize, n: usize) -> String {
    (first..first + n)
        .map(|i| format!("${i}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Decodes a row of `table`'s columns, each by its declared type.
fn decode(table: &'static Table, row: &AnyRow) -> Result<Vec<Value>, CopyError> {
    table
        .columns
        .iter()
        .enumerate()
        .map(|(i, (column, kind))| {
            let value = match kind {
                Int => row.try_get::<Option<i64>, _>(i).map(Value::Int),
                Real => row.try_get::<Option<f64>, _>(i).map(Value::Real),
                Text => row.try_get::<Option<String>, _>(i).map(Value::Text),
                Blob => row.try_get::<Option<Vec<u8>>, _>(i).map(Value::Blob),
            };
            value.map_err(|source| CopyError::Decode {
                table: table.name,
                column,
                source,
            })
        })
        .collect()
}

/// True when `from` and `to` name the same database: the same URL, or two
/// SQLite URLs of one existing file. Cheap, and not exhaustive (two
/// spellings of one PostgreSQL server are not recognised); a non-empty
/// target is refused anyway.
pub fn same_database(from: &str, to: &str) -> bool {
    if from.trim() == to.trim() {
        return !from.contains(":memory:") && !from.contains("mode=memory");
    }
    let file = |url: &str| super::database_path(url).and_then(|p| std::fs::canonicalize(p).ok());
    matches!((file(from), file(to)), (Some(a), Some(b)) if a == b)
}

/// Copies every table of `from` into the empty database `to` (any pair of
/// backends), then verifies the copy. `progress(table, rows)` is called
/// after each page with the rows of `table` copied so far.
///
/// The target is written in one transaction: on any error before the
/// commit it is left as empty as it was. Refused with
/// [`CopyError::TargetNotEmpty`] when any copied table of the target has
/// a row. After the commit, per-table counts and [`frames_checksum`] are
/// compared ([`CopyError::CountMismatch`], [`CopyError::ChecksumMismatch`]).
pub async fn copy_database(
    from: &Store,
    to: &Store,
    mut progress: impl FnMut(&str, u64),
) -> Result<CopyReport, CopyError> {
    let started = Instant::now();
    // One snapshot of the source for the whole copy and its verification.
    let mut src = match from.backend() {
        Backend::Sqlite => from.pool().begin().await?,
        Backend::Postgres => {
            from.pool()
                .begin_with("BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY")
                .await?
        }
    };
    check_schema(&mut src, from.backend(), "source").await?;

    let mut dst = match to.backend() {
        // The write lock at once: no other writer between the emptiness
        // check and the commit.
        Backend::Sqlite => to.pool().begin_with("BEGIN IMMEDIATE").await?,
        Backend::Postgres => {
            let mut tx = to.pool().begin().await?;
            // The lock every node's multi-statement writes take, then the
            // tables themselves: a node already running on the target waits
            // until the copy is committed instead of writing into it.
            sqlx::query("SELECT pg_advisory_xact_lock($1)")
                .bind(super::backend::WRITE_LOCK)
                .execute(&mut *tx)
                .await?;
            let names: Vec<&str> = TABLES.iter().map(|t| t.name).collect();
            let lock = format!("LOCK TABLE {} IN EXCLUSIVE MODE", names.join(", "));
            // Table names from TABLES only, never input.
            sqlx::query(AssertSqlSafe(lock)).execute(&mut *tx).await?;
            tx
        }
    };
    check_schema(&mut dst, to.backend(), "target").await?;
    for table in TABLES {
        let rows = count(&mut dst, table).await?;
        if rows > 0 {
            return Err(CopyError::TargetNotEmpty {
                table: table.name,
                rows,
            });
        }
    }

    for table in TABLES {
        copy_table(&mut src, &mut dst, table, &mut progress).await?;
    }
    for table in TABLES.iter().filter(|t| t.identity) {
        let last = last_id(&mut src, from.backend(), table).await?;
        move_sequence(&mut dst, to.backend(), table, last)
            .await
            .map_err(|source| CopyError::Write {
                table: table.name,
                source,
            })?;
    }
    if to.backend() == Backend::Postgres {
        set_generations(&mut dst)
            .await
            .map_err(|source| CopyError::Write {
                table: "generations",
                source,
            })?;
    }
    dst.commit().await?;

    // Verification: the source in its snapshot, the target as committed.
    let (source_counts, source_sha256) = census(&mut src).await?;
    src.rollback().await?;
    let mut check = to.pool().begin().await?;
    let (target_counts, target_sha256) = census(&mut check).await?;
    check.rollback().await?;
    for ((table, source_rows), target_rows) in TABLES.iter().zip(&source_counts).zip(&target_counts)
    {
        if source_rows != target_rows {
            return Err(CopyError::CountMismatch {
                table: table.name,
                source_rows: *source_rows,
                target_rows: *target_rows,
            });
        }
    }
    if source_sha256 != target_sha256 {
        return Err(CopyError::ChecksumMismatch {
            source_sha256,
            target_sha256,
        });
    }
    Ok(CopyReport {
        tables: TABLES
            .iter()
            .zip(target_counts)
            .map(|(t, rows)| TableCount {
                table: t.name,
                rows,
            })
            .collect(),
        frames_sha256: target_sha256,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// Refuses a database whose tables or columns are not exactly [`TABLES`]
/// (plus [`NOT_COPIED`]).
async fn check_schema(
    conn: &mut AnyConnection,
    backend: Backend,
    side: &'static str,
) -> Result<(), CopyError> {
    let (tables_sql, columns_sql) = match backend {
        Backend::Sqlite => (
            "SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name",
            "SELECT name FROM pragma_table_info($1)",
        ),
        Backend::Postgres => (
            "SELECT CAST(table_name AS TEXT) FROM information_schema.tables \
             WHERE table_schema = current_schema() AND table_type = 'BASE TABLE' \
             ORDER BY table_name",
            "SELECT CAST(column_name AS TEXT) FROM information_schema.columns \
             WHERE table_schema = current_schema() AND table_name = $1",
        ),
    };
    let schema_error = |table: &str, detail: String| CopyError::Schema {
        side,
        table: table.to_string(),
        detail,
    };
    let present: Vec<String> = sqlx::query_scalar(tables_sql).fetch_all(&mut *conn).await?;
    if let Some(extra) = present
        .iter()
        .filter(|name| !name.starts_with("sqlite_"))
        .find(|name| {
            !NOT_COPIED.contains(&name.as_str()) && !TABLES.iter().any(|t| t.name == *name)
        })
    {
        return Err(schema_error(extra, "is not known to migrate-db".into()));
    }
    for table in TABLES {
        let columns: Vec<String> = sqlx::query_scalar(columns_sql)
            .bind(table.name)
            .fetch_all(&mut *conn)
            .await?;
        if columns.is_empty() {
            return Err(schema_error(table.name, "is missing".into()));
        }
        if let Some(extra) = columns
            .iter()
            .find(|c| !table.columns.iter().any(|(name, _)| name == c))
        {
            return Err(schema_error(
                table.name,
                format!("has a column {extra} that migrate-db does not copy"),
            ));
        }
        if let Some((missing, _)) = table
            .columns
            .iter()
            .find(|(name, _)| !columns.iter().any(|c| c == name))
        {
            return Err(schema_error(table.name, format!("has no column {missing}")));
        }
    }
    Ok(())
}

async fn count(conn: &mut AnyConnection, table: &Table) -> Result<u64, CopyError> {
    // Table names from TABLES only, never input.
    let sql = format!("SELECT COUNT(*) FROM {}", table.name);
    let n: i64 = sqlx::query_scalar(AssertSqlSafe(sql))
        .fetch_one(&mut *conn)
        .await?;
    Ok(u64::try_from(n).unwrap_or(0))
}

/// Copies one table page by page, in primary-key order (keyset paging: the
/// next page starts after the last key read).
async fn copy_table(
    src: &mut AnyConnection,
    dst: &mut AnyConnection,
    table: &'static Table,
    progress: &mut impl FnMut(&str, u64),
) -> Result<u64, CopyError> {
    let columns = column_list(table);
    let key = table.key.join(", ");
    let first_page = format!(
        "SELECT {columns} FROM {} ORDER BY {key} LIMIT {}",
        table.name, table.page
    );
    let next_page = format!(
        "SELECT {columns} FROM {} WHERE ({key}) > ({}) ORDER BY {key} LIMIT {}",
        table.name,
        placeholders(1, table.key.len()),
        table.page
    );
    let key_at: Vec<usize> = table
        .key
        .iter()
        .map(|k| {
            table
                .columns
                .iter()
                .position(|(name, _)| name == k)
                .expect("every key column is a column")
        })
        .collect();
    let insert = |rows: usize| {
        let n = table.columns.len();
        let tuples: Vec<String> = (0..rows)
            .map(|r| format!("({})", placeholders(1 + r * n, n)))
            .collect();
        format!(
            "INSERT INTO {} ({columns}) VALUES {}",
            table.name,
            tuples.join(", ")
        )
    };
    let full_insert = insert(table.insert_rows());

    let mut copied = 0u64;
    let mut after: Option<Vec<Value>> = None;
    loop {
        // Identifiers from TABLES only; every value is bound.
        let query = match &after {
            None => sqlx::query(AssertSqlSafe(first_page.clone())),
            Some(last) => last
                .iter()
                .cloned()
                .fold(sqlx::query(AssertSqlSafe(next_page.clone())), |q, v| {
                    v.bind(q)
                }),
        };
        let rows = query.fetch_all(&mut *src).await?;
        let read = rows.len();
        // Decoded one at a time, each source row dropped once decoded.
        let mut page = Vec::with_capacity(read);
        for row in rows {
            page.push(decode(table, &row)?);
        }
        if let Some(last) = page.last() {
            after = Some(key_at.iter().map(|&i| last[i].clone()).collect());
        }
        let mut page = page.into_iter().peekable();
        while page.peek().is_some() {
            let chunk: Vec<Vec<Value>> = page.by_ref().take(table.insert_rows()).collect();
            let sql = if chunk.len() == table.insert_rows() {
                full_insert.clone()
            } else {
                insert(chunk.len())
            };
            let query = chunk
                .into_iter()
                .flatten()
                .fold(sqlx::query(AssertSqlSafe(sql)), |q, v| v.bind(q));
            query
                .execute(&mut *dst)
                .await
                .map_err(|source| CopyError::Write {
                    table: table.name,
                    source,
                })?;
        }
        copied += read as u64;
        progress(table.name, copied);
        if read < table.page {
            return Ok(copied);
        }
    }
}

/// The highest id `table` of the source ever handed out: its largest id,
/// or more when the newest rows were deleted (SQLite's AUTOINCREMENT and
/// PostgreSQL's sequences never hand an id out twice, nor should the
/// copy: a LIMS may still hold the id of a deleted run or job).
async fn last_id(
    src: &mut AnyConnection,
    backend: Backend,
    table: &Table,
) -> Result<i64, CopyError> {
    // Table names from TABLES only, never input.
    let max: Option<i64> =
        sqlx::query_scalar(AssertSqlSafe(format!("SELECT MAX(id) FROM {}", table.name)))
            .fetch_one(&mut *src)
            .await?;
    let handed_out: Option<i64> = match backend {
        Backend::Sqlite => sqlx::query_scalar("SELECT seq FROM sqlite_sequence WHERE name = $1")
            .bind(table.name)
            .fetch_optional(&mut *src)
            .await?
            .flatten(),
        Backend::Postgres => {
            sqlx::query_scalar(
                "SELECT pg_sequence_last_value(CAST(pg_get_serial_sequence($1, 'id') AS regclass))",
            )
            .bind(table.name)
            .fetch_one(&mut *src)
            .await?
        }
    };
    Ok(max.unwrap_or(0).max(handed_out.unwrap_or(0)))
}

/// Makes the next id the target hands out for `table` follow both the
/// copied ids and `last` (the source's [`last_id`]).
async fn move_sequence(
    dst: &mut AnyConnection,
    backend: Backend,
    table: &Table,
    last: i64,
) -> Result<(), sqlx::Error> {
    // Table names from TABLES only, never input.
    let max: Option<i64> =
        sqlx::query_scalar(AssertSqlSafe(format!("SELECT MAX(id) FROM {}", table.name)))
            .fetch_one(&mut *dst)
            .await?;
    let last = last.max(max.unwrap_or(0));
    match backend {
        Backend::Postgres => {
            // GENERATED BY DEFAULT AS IDENTITY took the explicit ids without
            // moving its sequence.
            sqlx::query("SELECT setval(pg_get_serial_sequence($1, 'id'), $2, false)")
                .bind(table.name)
                .bind(last + 1)
                .execute(&mut *dst)
                .await?;
        }
        Backend::Sqlite if last > 0 => {
            // AUTOINCREMENT keeps its high-water mark in sqlite_sequence
            // (already at the largest inserted id).
            let moved = sqlx::query("UPDATE sqlite_sequence SET seq = $1 WHERE name = $2")
                .bind(last)
                .bind(table.name)
                .execute(&mut *dst)
                .await?;
            if moved.rows_affected() == 0 {
                sqlx::query("INSERT INTO sqlite_sequence (name, seq) VALUES ($1, $2)")
                    .bind(table.name)
                    .bind(last)
                    .execute(&mut *dst)
                    .await?;
            }
        }
        Backend::Sqlite => {}
    }
    Ok(())
}

/// PostgreSQL's shared data generations after a copy: one bump of the
/// whole store's counter (the '' row) that every copied serial took part
/// in, so that a node started on the target later caches nothing under a
/// generation another node could have seen with different data.
async fn set_generations(dst: &mut AnyConnection) -> Result<(), sqlx::Error> {
    sqlx::query(
        "INSERT INTO generations (serial, gen) VALUES ('', 1) \
         ON CONFLICT (serial) DO UPDATE SET gen = generations.gen + 1",
    )
    .execute(&mut *dst)
    .await?;
    sqlx::query(
        "INSERT INTO generations (serial, gen) \
         SELECT serial, (SELECT gen FROM generations WHERE serial = '') FROM gyros \
         ON CONFLICT (serial) DO UPDATE SET gen = EXCLUDED.gen",
    )
    .execute(&mut *dst)
    .await?;
    Ok(())
}

/// The row count of every table in [`TABLES`] order, and the frames
/// checksum, as `conn` sees them.
async fn census(conn: &mut AnyConnection) -> Result<(Vec<u64>, String), CopyError> {
    let mut counts = Vec::with_capacity(TABLES.len());
    for table in TABLES {
        counts.push(count(conn, table).await?);
    }
    let sha = frames_checksum(conn).await?;
    Ok((counts, sha))
}

fn frames_table() -> &'static Table {
    TABLES
        .iter()
        .find(|t| t.name == "frames")
        .expect("frames is copied")
}

/// SHA-256 (lower-case hex) of every row of `frames` in the order
/// (run_id, axis, frame_index), each row its columns' canonical forms in
/// [`TABLES`] order (see `Value::canonical`) followed by 0x1e. Axis names
/// are ordered by their bytes, whatever the database's collation, so that
/// both engines give the same checksum for the same frames. Read one run
/// at a time.
async fn frames_checksum(conn: &mut AnyConnection) -> Result<String, CopyError> {
    let table = frames_table();
    let columns = column_list(table);
    let of_run = format!("SELECT {columns} FROM frames WHERE run_id = $1");
    let axis_at = table
        .columns
        .iter()
        .position(|(name, _)| *name == "axis")
        .expect("frames has an axis");
    let index_at = table
        .columns
        .iter()
        .position(|(name, _)| *name == "frame_index")
        .expect("frames has a frame_index");
    let mut hasher = Sha256::new();
    let mut buf = Vec::new();
    let mut after = i64::MIN;
    loop {
        let runs: Vec<i64> = sqlx::query_scalar(AssertSqlSafe(format!(
            "SELECT DISTINCT run_id FROM frames WHERE run_id > $1 ORDER BY run_id LIMIT {CHECKSUM_RUNS}"
        )))
        .bind(after)
        .fetch_all(&mut *conn)
        .await?;
        for &run in &runs {
            // Identifiers from TABLES only; the run id is bound.
            let rows = sqlx::query(AssertSqlSafe(of_run.clone()))
                .bind(run)
                .fetch_all(&mut *conn)
                .await?;
            let mut frames = rows
                .iter()
                .map(|row| decode(table, row))
                .collect::<Result<Vec<_>, _>>()?;
            let sort_key = |f: &Vec<Value>| {
                let axis = match &f[axis_at] {
                    Value::Text(Some(a)) => a.as_bytes().to_vec(),
                    _ => Vec::new(),
                };
                let index = match f[index_at] {
                    Value::Int(Some(i)) => i,
                    _ => i64::MIN,
                };
                (axis, index)
            };
            frames.sort_by_cached_key(sort_key);
            for frame in &frames {
                buf.clear();
                for value in frame {
                    value.canonical(&mut buf);
                }
                buf.push(0x1e);
                hasher.update(&buf);
            }
        }
        match runs.last() {
            Some(&last) if runs.len() == CHECKSUM_RUNS => after = last,
            _ => break,
        }
    }
    Ok(hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_have_one_unambiguous_canonical_form() {
        let form = |v: Value| {
            let mut out = Vec::new();
            v.canonical(&mut out);
            String::from_utf8(out).unwrap()
        };
        assert_eq!(form(Value::Int(Some(-42))), "i-42\u{1f}");
        assert_eq!(form(Value::Real(Some(1.0))), "f3ff0000000000000\u{1f}");
        assert_eq!(form(Value::Real(Some(-0.0))), "f8000000000000000\u{1f}");
        assert_eq!(form(Value::Real(None)), "n\u{1f}");
        assert_eq!(form(Value::Text(Some("n".into()))), "t1:n\u{1f}");
        assert_eq!(form(Value::Blob(Some(vec![0x1f]))), "b1:\u{1f}\u{1f}");
    }

    #[test]
    fn every_key_column_is_a_column_and_tables_are_unique() {
        for (i, table) in TABLES.iter().enumerate() {
            for key in table.key {
                assert!(
                    table.columns.iter().any(|(c, _)| c == key),
                    "{}.{key}",
                    table.name
                );
            }
            assert!(table.insert_rows() >= 1 && table.page >= table.insert_rows());
            assert!(TABLES[..i].iter().all(|t| t.name != table.name));
            if table.identity {
                assert_eq!(table.columns[0], ("id", Int), "{}", table.name);
            }
        }
    }

    #[test]
    fn the_same_url_or_file_is_the_same_database() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("lab.db");
        std::fs::write(&file, b"").unwrap();
        let url = format!("sqlite://{}", file.display());
        assert!(same_database(&url, &url));
        assert!(same_database(&url, &format!("{url}?mode=rwc")));
        assert!(same_database(&url, &format!("sqlite:{}", file.display())));
        assert!(!same_database(
            &url,
            &format!("sqlite://{}", dir.path().join("new.db").display())
        ));
        assert!(same_database("postgres://h/db", "postgres://h/db"));
        assert!(!same_database("postgres://h/a", "postgres://h/b"));
        assert!(!same_database("sqlite::memory:", "sqlite::memory:"));
    }

    /// The description matches the SQLite migrations, and an empty
    /// database copies to an empty one with the checksum of no frames.
    #[tokio::test]
    async fn an_empty_database_copies_and_a_copied_one_is_refused_as_a_target() {
        let from = Store::open("sqlite::memory:").await.unwrap();
        let to = Store::open("sqlite::memory:").await.unwrap();
        from.create_key(crate::auth::Role::Read, Some("t"))
            .await
            .unwrap();
        let report = copy_database(&from, &to, |_, _| {}).await.unwrap();
        let keys = report
            .tables
            .iter()
            .find(|t| t.table == "api_keys")
            .unwrap();
        assert_eq!(keys.rows, 1);
        assert_eq!(
            report.frames_sha256,
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
        match copy_database(&from, &to, |_, _| {}).await {
            Err(CopyError::TargetNotEmpty { table, rows }) => {
                assert_eq!((table, rows), ("api_keys", 1));
            }
            other => panic!("a non-empty target was not refused: {other:?}"),
        }
        // The next key of the copy gets the next id, not a copied one.
        let (record, _) = to.create_key(crate::auth::Role::Read, None).await.unwrap();
        assert_eq!(record.id, 2);
    }

    /// A column that [`TABLES`] does not list stops the copy before any
    /// row is written, naming its table and column.
    #[tokio::test]
    async fn a_column_the_copy_does_not_know_is_refused() {
        let from = Store::open("sqlite::memory:").await.unwrap();
        let to = Store::open("sqlite::memory:").await.unwrap();
        sqlx::query("ALTER TABLE frames ADD COLUMN extra REAL")
            .execute(from.pool())
            .await
            .unwrap();
        let err = copy_database(&from, &to, |_, _| {}).await.unwrap_err();
        assert!(
            matches!(&err, CopyError::Schema { side: "source", table, .. } if table == "frames"),
            "{err}"
        );
        assert!(err.to_string().contains("column extra"), "{err}");
    }
}
