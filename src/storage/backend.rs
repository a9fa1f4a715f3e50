//! The two engines a [`super::Store`] runs on, how each is opened and
//! migrated, and the few places where their SQL differs. Everything else
//! is one statement for both (`$1` placeholders, `RETURNING`,
//! `ON CONFLICT`, `COUNT(*) FILTER`), run through sqlx's `Any` driver.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use sqlx::AnyPool;
use sqlx::any::{AnyConnectOptions, AnyPoolOptions};
use sqlx::{Connection, Executor};

use super::StoreError;

/// A database engine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    /// One embedded file (or memory): the default, for one host.
    Sqlite,
    /// A server shared by API nodes and workers on many hosts.
    Postgres,
}

/// Key of the PostgreSQL advisory lock that serialises the transactions
/// SQLite runs as `BEGIN IMMEDIATE` (uploads, batches: a dedupe check and
/// a queue count followed by inserts). Any fixed number; this one spells
/// "gyro" in ASCII.
pub(super) const WRITE_LOCK: i64 = 0x6779_726f;

impl Backend {
    /// The engine a database URL names.
    pub fn of_url(url: &str) -> Backend {
        if url.starts_with("postgres://") || url.starts_with("postgresql://") {
            Backend::Postgres
        } else {
            Backend::Sqlite
        }
    }

    /// The name of SQL's function building a JSON object from key/value
    /// arguments.
    pub(super) fn json_object(self) -> &'static str {
        match self {
            Backend::Sqlite => "json_object",
            Backend::Postgres => "json_build_object",
        }
    }

    /// A subquery of the integers in the JSON array bound as `param`.
    pub(super) fn json_integers(self, param: &str) -> String {
        match self {
            Backend::Sqlite => format!("SELECT value FROM json_each({param})"),
            Backend::Postgres => format!(
                "SELECT CAST(value AS BIGINT) FROM json_array_elements_text(CAST({param} AS JSON)) AS e(value)"
            ),
        }
    }

    /// A subquery of the strings in the JSON array bound as `param`.
    pub(super) fn json_strings(self, param: &str) -> String {
        match self {
            Backend::Sqlite => format!("SELECT value FROM json_each({param})"),
            Backend::Postgres => format!(
                "SELECT value FROM json_array_elements_text(CAST({param} AS JSON)) AS e(value)"
            ),
        }
    }

    /// `FROM` items listing each axis name of a run `r` as `a.value`.
    pub(super) fn run_axes(self) -> &'static str {
        match self {
            Backend::Sqlite => "runs r, json_each(r.axes_json) a",
            Backend::Postgres => {
                "runs r, json_array_elements_text(CAST(r.axes_json AS JSON)) AS a(value)"
            }
        }
    }

    /// Aggregates the text expression `value` of every row into one JSON
    /// array (as text), in `order`; NULL or `[]` when there are no rows.
    pub(super) fn json_agg(self, value: &str, order: &str) -> String {
        match self {
            Backend::Sqlite => format!("json_group_array({value} ORDER BY {order})"),
            Backend::Postgres => format!("CAST(json_agg({value} ORDER BY {order}) AS TEXT)"),
        }
    }

    /// A JSON array of the given SQL expressions.
    pub(super) fn json_array(self, items: &str) -> String {
        match self {
            Backend::Sqlite => format!("json_array({items})"),
            Backend::Postgres => format!("json_build_array({items})"),
        }
    }

    /// A REAL column as text that parses back to the same f64: SQLite's
    /// `%!.17g` (the `!` lifts its 16-digit cap), PostgreSQL's shortest
    /// exact form (its default `extra_float_digits = 1`).
    pub(super) fn exact_real_text(self, column: &str) -> String {
        match self {
            Backend::Sqlite => format!("printf('%!.17g', {column})"),
            Backend::Postgres => format!("CAST({column} AS TEXT)"),
        }
    }

    /// The subquery, in `claim`, that picks the oldest queued job. On
    /// PostgreSQL, workers on other hosts claim at the same time: `SKIP
    /// LOCKED` lets each take a different job instead of queueing behind
    /// one row lock.
    pub(super) fn oldest_queued_job(self) -> &'static str {
        match self {
            Backend::Sqlite => "SELECT id FROM jobs WHERE status = 'queued' ORDER BY id LIMIT 1",
            Backend::Postgres => {
                "SELECT id FROM jobs WHERE status = 'queued' ORDER BY id LIMIT 1 FOR UPDATE SKIP LOCKED"
            }
        }
    }
}

/// The file behind a SQLite URL (`sqlite://PATH`, `sqlite:PATH` or a bare
/// path), or `None` for an in-memory SQLite database and for PostgreSQL.
pub fn database_path(url: &str) -> Option<String> {
    if Backend::of_url(url) != Backend::Sqlite {
        return None;
    }
    let rest = url
        .strip_prefix("sqlite://")
        .or_else(|| url.strip_prefix("sqlite:"))
        .unwrap_or(url);
    let path = rest.split('?').next().unwrap_or("");
    (!path.is_empty() && path != ":memory:").then(|| path.to_string())
}

/// The pools and facts [`connect`] hands to the store.
pub(super) struct Opened {
    pub pool: AnyPool,
    pub reads: AnyPool,
    pub backend: Backend,
    pub read_only: bool,
}

/// Opens and migrates the database at `url`.
pub(super) async fn connect(url: &str, max_bytes: Option<u64>) -> Result<Opened, StoreError> {
    sqlx::any::install_default_drivers();
    match Backend::of_url(url) {
        Backend::Postgres => {
            if max_bytes.is_some() {
                return Err(StoreError::BadUrl {
                    url: url.to_string(),
                    reason:
                        "a size cap (--max-db-mib) applies to SQLite only; use the server's quotas"
                            .into(),
                });
            }
            connect_postgres(url).await
        }
        Backend::Sqlite => connect_sqlite(url, max_bytes).await,
    }
}

async fn connect_postgres(url: &str) -> Result<Opened, StoreError> {
    // Two pools, as on SQLite. Writers that take the store's write lock
    // (`begin_write`) wait for it holding a connection: a burst of uploads
    // would otherwise hold every connection of a shared pool while plain
    // reads (every GET) queue behind them. Writes are serialised by that
    // lock, so a few connections serve them; 8 + 8 per process is what one
    // pool of 16 was.
    let pool = postgres_pool(8, 2).connect(url).await?;
    sqlx::migrate!("./migrations/postgres").run(&pool).await?;
    // Every read connection is kept open, so that a burst of requests
    // after a quiet spell does not wait for new server processes
    // (PostgreSQL forks one per connection).
    let reads = postgres_pool(8, 8).connect(url).await?;
    Ok(Opened {
        reads,
        pool,
        backend: Backend::Postgres,
        read_only: false,
    })
}

/// A PostgreSQL pool of at most `max` connections, `min` of them kept open.
fn postgres_pool(max: u32, min: u32) -> AnyPoolOptions {
    AnyPoolOptions::new()
        .max_connections(max)
        .min_connections(min)
        .acquire_timeout(Duration::from_secs(30))
        .after_connect(|conn, _| {
            Box::pin(async move {
                // Floats as text in their shortest exact form (what
                // [`Backend::exact_real_text`] relies on), whatever the
                // server's own setting.
                conn.execute("SET extra_float_digits = 1").await?;
                Ok(())
            })
        })
}

/// A SQLite URL as the `Any` driver takes it. That driver builds each
/// connection from the URL alone, so what `SqliteConnectOptions` would
/// set goes in the URL (`mode=rwc` creates a missing file) or in
/// per-connection pragmas, and `sqlite::memory:` becomes a named shared
/// in-memory database (each parse of `:memory:` would name a new one).
fn sqlite_url(url: &str) -> Result<(String, SqliteFile), StoreError> {
    static MEMORY_SEQ: AtomicU64 = AtomicU64::new(0);
    let rest = match url
        .strip_prefix("sqlite://")
        .or_else(|| url.strip_prefix("sqlite:"))
    {
        Some(rest) => rest,
        // Another scheme is a mistake; no scheme at all is a file path.
        None if url.contains("://") => {
            return Err(StoreError::BadUrl {
                url: url.to_string(),
                reason: "expected sqlite://PATH or postgres://...".into(),
            });
        }
        None => url,
    };
    let (path, query) = rest.split_once('?').unwrap_or((rest, ""));
    let params: Vec<(String, String)> = url::form_urlencoded::parse(query.as_bytes())
        .into_owned()
        .collect();
    let mode = params
        .iter()
        .find(|(k, _)| k == "mode")
        .map(|(_, v)| v.as_str());
    if path == ":memory:" || mode == Some("memory") {
        let seq = MEMORY_SEQ.fetch_add(1, Ordering::Relaxed);
        let name = format!("gyrocast-memory-{}-{seq}", std::process::id());
        return Ok((
            format!("sqlite:file:{name}?mode=memory&cache=shared"),
            SqliteFile::Memory,
        ));
    }
    if mode == Some("ro") {
        return Ok((url.to_string(), SqliteFile::ReadOnly));
    }
    let mut with_mode = format!("sqlite://{path}?");
    let mut sep = "";
    for (k, v) in &params {
        if k != "mode" {
            with_mode.push_str(&format!("{sep}{k}={v}"));
            sep = "&";
        }
    }
    with_mode.push_str(&format!("{sep}mode=rwc"));
    Ok((with_mode, SqliteFile::ReadWrite))
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SqliteFile {
    ReadWrite,
    ReadOnly,
    Memory,
}

/// Pragmas every connection of a pool runs when it opens.
fn sqlite_pool(pragmas: Vec<String>) -> AnyPoolOptions {
    AnyPoolOptions::new()
        .max_connections(8)
        .after_connect(move |conn, _| {
            let pragmas = pragmas.clone();
            Box::pin(async move {
                for pragma in &pragmas {
                    conn.execute(sqlx::AssertSqlSafe(pragma.clone())).await?;
                }
                Ok(())
            })
        })
}

async fn connect_sqlite(url: &str, max_bytes: Option<u64>) -> Result<Opened, StoreError> {
    let (any_url, file) = sqlite_url(url)?;
    let options: AnyConnectOptions = any_url.parse()?;
    let mut pragmas = vec![
        "PRAGMA busy_timeout = 10000".to_string(),
        "PRAGMA foreign_keys = ON".to_string(),
    ];
    match file {
        SqliteFile::ReadOnly => {
            let pool = sqlite_pool(pragmas).connect_with(options).await?;
            check_read_only_schema(&pool).await?;
            return Ok(Opened {
                reads: pool.clone(),
                pool,
                backend: Backend::Sqlite,
                read_only: true,
            });
        }
        SqliteFile::ReadWrite => {
            // WAL is a property of the file: set once, on a connection of
            // its own, before the pools open.
            let mut conn = sqlx::AnyConnection::connect_with(&options).await?;
            conn.execute("PRAGMA journal_mode = WAL").await?;
            conn.close().await?;
            pragmas.push("PRAGMA synchronous = FULL".to_string());
        }
        SqliteFile::Memory => {}
    }
    if let Some(bytes) = max_bytes {
        // max_page_count is per connection, so every pooled one gets it.
        let pages = (bytes / 4096).max(1);
        pragmas.push("PRAGMA page_size = 4096".to_string());
        pragmas.push(format!("PRAGMA max_page_count = {pages}"));
    }
    let mut read_pragmas = pragmas.clone();
    let mut writes = sqlite_pool(pragmas);
    if file == SqliteFile::Memory {
        // The shared in-memory database lives while one connection is open.
        writes = writes
            .min_connections(1)
            .idle_timeout(None)
            .max_lifetime(None);
    }
    let pool = writes.connect_with(options.clone()).await?;
    sqlx::migrate!("./migrations/sqlite").run(&pool).await?;
    // An in-memory database has a shared cache and no WAL, where readers
    // can fail with SQLITE_LOCKED against the writer (busy_timeout does
    // not retry that): one pool serves both.
    let reads = if file == SqliteFile::Memory {
        pool.clone()
    } else {
        // The file exists and is migrated now; query_only makes a write
        // sent here by mistake an error instead of a second writer.
        read_pragmas.push("PRAGMA query_only = ON".to_string());
        sqlite_pool(read_pragmas).connect_with(options).await?
    };
    Ok(Opened {
        pool,
        reads,
        backend: Backend::Sqlite,
        read_only: false,
    })
}

/// A read-only database cannot be migrated, so its schema must be current.
async fn check_read_only_schema(pool: &AnyPool) -> Result<(), StoreError> {
    let migrator = sqlx::migrate!("./migrations/sqlite");
    let latest = migrator.iter().map(|m| m.version).max().unwrap_or(0);
    let applied: Option<i64> =
        sqlx::query_scalar("SELECT MAX(version) FROM _sqlx_migrations WHERE success")
            .fetch_one(pool)
            .await
            .unwrap_or(None);
    if applied != Some(latest) {
        return Err(StoreError::Corrupt(format!(
            "the read-only database has schema version {applied:?}, this gyrocast needs \
             {latest}: open it read-write once to migrate it"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls_name_their_backend() {
        assert_eq!(Backend::of_url("postgres://u@h/db"), Backend::Postgres);
        assert_eq!(Backend::of_url("postgresql://h/db"), Backend::Postgres);
        assert_eq!(Backend::of_url("sqlite://lab.db"), Backend::Sqlite);
        assert_eq!(Backend::of_url("sqlite::memory:"), Backend::Sqlite);
    }

    #[test]
    fn a_sqlite_file_url_creates_the_file_and_keeps_its_other_parameters() {
        let (url, file) = sqlite_url("sqlite://lab.db").unwrap();
        assert_eq!(
            (url.as_str(), file),
            ("sqlite://lab.db?mode=rwc", SqliteFile::ReadWrite)
        );
        let (url, _) = sqlite_url("sqlite://lab.db?cache=private&mode=rw").unwrap();
        assert_eq!(url, "sqlite://lab.db?cache=private&mode=rwc");
        let (_, file) = sqlite_url("sqlite://lab.db?mode=ro").unwrap();
        assert_eq!(file, SqliteFile::ReadOnly);
    }

    #[test]
    fn each_in_memory_url_names_its_own_shared_database() {
        let (a, file) = sqlite_url("sqlite::memory:").unwrap();
        let (b, _) = sqlite_url("sqlite::memory:").unwrap();
        assert_eq!(file, SqliteFile::Memory);
        assert_ne!(a, b);
        assert!(a.ends_with("?mode=memory&cache=shared"), "{a}");
    }

    #[test]
    fn a_bare_path_is_a_sqlite_file() {
        let (url, file) = sqlite_url("lab.db").unwrap();
        assert_eq!(
            (url.as_str(), file),
            ("sqlite://lab.db?mode=rwc", SqliteFile::ReadWrite)
        );
    }

    #[test]
    fn a_url_of_no_known_engine_is_refused_by_name() {
        let err = sqlite_url("mysql://h/db").unwrap_err();
        assert!(err.to_string().contains("mysql://h/db"), "{err}");
    }
}
