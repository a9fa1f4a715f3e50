//! A throwaway PostgreSQL server for the integration tests.
//!
//! [`server`] hands every test of one test binary the same server, made on
//! the first call:
//!
//! 1. `GYROCAST_TEST_POSTGRES_URL` set (a superuser URL without a database,
//!    e.g. `postgres://postgres@127.0.0.1:5433`; CI sets it in
//!    `scripts/ci/postgres.sh`): that server is used and nothing is started.
//! 2. Otherwise this module owns a server: the binaries are taken from
//!    `GYROCAST_PG_BIN` (a directory), else the newest
//!    `/usr/lib/postgresql/<version>/bin` (Debian's layout), else `initdb` on
//!    `PATH`; `initdb` (trust auth, user `postgres`, UTF8, no fsync) fills a
//!    new directory `gyrocast-pg-XXXXXX` under the temp dir (`/tmp` when
//!    running as root, since the `postgres` user must reach it), and
//!    `pg_ctl` starts it on a free port of 127.0.0.1. When running as root
//!    both run as the `postgres` user (`runuser`), as `initdb` refuses root.
//!    An `atexit` handler stops the server (`pg_ctl -m immediate stop`) and
//!    removes the directory when the test process exits; test binaries end
//!    through `exit`, also when a test failed.
//! 3. Neither possible: [`server`] prints one notice,
//!    `postgres tests skipped: <reason>`, and returns `None` for every call,
//!    so PostgreSQL tests return early. With `GYROCAST_REQUIRE_POSTGRES=1`
//!    (CI) it panics with the reason instead: CI must never skip.
//!
//! A test process that is killed (SIGKILL, a Ctrl-C, a timeout of the
//! runner) runs no `atexit` handler and leaves its server running in
//! `/tmp/gyrocast-pg-*`; find it with `pgrep -af gyrocast-pg-` and end it
//! with `pg_ctl -D /tmp/gyrocast-pg-XXXXXX/data -m immediate stop` (as the
//! `postgres` user when it was started by root), then remove the directory.
//!
//! [`PgServer::fresh_database`] makes a new empty database per call, so
//! tests sharing the server never see each other's tables. Databases are not
//! dropped: an owned server goes away with its directory; on a server given
//! by URL they stay until that server is discarded.

use std::ffi::CString;
use std::io::Write;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// A running PostgreSQL server the tests may create databases on.
#[derive(Debug)]
pub struct PgServer {
    /// `postgres://user@host:port`, no database and no query.
    base: String,
    /// `""` or `?...` of the URL given in the environment.
    query: String,
    /// `psql`, or why none was found (reported by [`PgServer::fresh_database`]).
    psql: Result<PathBuf, String>,
    /// The data directory when this process started the server.
    data_dir: Option<PathBuf>,
}

/// Why there is no server.
#[derive(Debug)]
enum Unavailable {
    /// Nothing to start it with: skip (or panic with `GYROCAST_REQUIRE_POSTGRES=1`).
    Skip(String),
    /// The environment asks for something impossible: always panic.
    Misconfigured(String),
}

static SERVER: OnceLock<Result<PgServer, Unavailable>> = OnceLock::new();
/// The server this process started, for the `atexit` handler.
static OWNED: OnceLock<Owned> = OnceLock::new();
static STOPPED: AtomicBool = AtomicBool::new(false);
static NEXT_DB: AtomicU64 = AtomicU64::new(0);

/// The test process's PostgreSQL server (started on the first call), or
/// `None` when PostgreSQL is not available here (a notice was printed).
///
/// # Panics
/// When `GYROCAST_REQUIRE_POSTGRES=1` and there is no server, or when
/// `GYROCAST_TEST_POSTGRES_URL` is not a usable URL.
pub fn server() -> Option<&'static PgServer> {
    let state = SERVER.get_or_init(|| {
        let state = resolve();
        if let Err(Unavailable::Skip(reason)) = &state
            && !required()
        {
            // Straight to stderr: the test harness captures `eprintln!`.
            let _ = writeln!(std::io::stderr(), "postgres tests skipped: {reason}");
        }
        state
    });
    match state {
        Ok(server) => Some(server),
        Err(Unavailable::Skip(reason)) if required() => {
            panic!("GYROCAST_REQUIRE_POSTGRES is set but there is no PostgreSQL server: {reason}")
        }
        Err(Unavailable::Skip(_)) => None,
        Err(Unavailable::Misconfigured(reason)) => panic!("{reason}"),
    }
}

impl PgServer {
    /// `postgres://postgres@127.0.0.1:PORT`: the superuser, no database.
    pub fn base_url(&self) -> &str {
        &self.base
    }

    /// The URL of the database `name` on this server.
    pub fn url_of(&self, name: &str) -> String {
        format!("{}/{name}{}", self.base, self.query)
    }

    /// The data directory, when this process started the server.
    pub fn data_dir(&self) -> Option<&Path> {
        self.data_dir.as_deref()
    }

    /// Creates a new empty database `t_<pid>_<n>` and returns its URL,
    /// `postgres://postgres@127.0.0.1:PORT/t_<pid>_<n>`. Safe to call from
    /// many threads at once.
    ///
    /// # Panics
    /// When `psql` cannot be found or `CREATE DATABASE` fails.
    pub fn fresh_database(&self) -> String {
        let psql = self.psql_path();
        // A server given by URL may keep databases of an earlier process
        // with the same pid: take the next number then.
        for _ in 0..1000 {
            let name = format!(
                "t_{}_{}",
                std::process::id(),
                NEXT_DB.fetch_add(1, Ordering::Relaxed)
            );
            // template0: nobody can be connected to it, which would make a
            // CREATE DATABASE from template1 fail.
            let sql = format!("CREATE DATABASE \"{name}\" TEMPLATE template0");
            let mut cmd = self.psql_command(psql, &self.url_of("postgres"), &sql);
            cmd.args(["-v", "VERBOSITY=verbose"]);
            let out = cmd
                .output()
                .unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
            if out.status.success() {
                return self.url_of(&name);
            }
            let stderr = String::from_utf8_lossy(&out.stderr);
            // 42P04: duplicate_database.
            if !stderr.contains("42P04") {
                panic!("{cmd:?} failed ({}): {}", out.status, stderr.trim());
            }
        }
        panic!(
            "fresh_database: 1000 database names t_{}_* taken",
            std::process::id()
        )
    }

    /// Runs `sql` with `psql -tA` on the database at `url`; returns its
    /// output, trimmed.
    ///
    /// # Panics
    /// When `psql` cannot be found or the statement fails.
    pub fn psql(&self, url: &str, sql: &str) -> String {
        let mut cmd = self.psql_command(self.psql_path(), url, sql);
        cmd.arg("-tA");
        let out = cmd
            .output()
            .unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
        assert!(
            out.status.success(),
            "{cmd:?} failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        );
        String::from_utf8_lossy(&out.stdout).trim().to_string()
    }

    fn psql_path(&self) -> &Path {
        match &self.psql {
            Ok(path) => path,
            Err(reason) => panic!("the PostgreSQL tests need psql: {reason}"),
        }
    }

    fn psql_command(&self, psql: &Path, url: &str, sql: &str) -> Command {
        let mut cmd = Command::new(psql);
        cmd.args([
            "-X",
            "-w",
            "-q",
            "-v",
            "ON_ERROR_STOP=1",
            "-d",
            url,
            "-c",
            sql,
        ])
        .env("PGCONNECT_TIMEOUT", "10")
        .stdin(Stdio::null());
        cmd
    }
}

fn required() -> bool {
    matches!(
        std::env::var("GYROCAST_REQUIRE_POSTGRES")
            .as_deref()
            .map(str::trim),
        Ok("1" | "true" | "yes")
    )
}

fn resolve() -> Result<PgServer, Unavailable> {
    if let Some(raw) = std::env::var_os("GYROCAST_TEST_POSTGRES_URL") {
        let raw = raw.to_string_lossy().trim().to_string();
        if !raw.is_empty() {
            let (base, query) = split_url(&raw).map_err(Unavailable::Misconfigured)?;
            return Ok(PgServer {
                base,
                query,
                psql: find_psql(None),
                data_dir: None,
            });
        }
    }
    start_owned().map_err(Unavailable::Skip)
}

/// `postgres://u@h:p[/ | /postgres][?q]` to (`postgres://u@h:p`, `?q`).
fn split_url(raw: &str) -> Result<(String, String), String> {
    let bad = |why: &str| {
        format!(
            "GYROCAST_TEST_POSTGRES_URL={raw:?} {why}; expected a superuser URL without a \
             database, such as postgres://postgres@127.0.0.1:5433"
        )
    };
    let (main, query) = match raw.find('?') {
        Some(i) => (&raw[..i], raw[i..].to_string()),
        None => (raw, String::new()),
    };
    let rest = main
        .strip_prefix("postgres://")
        .or_else(|| main.strip_prefix("postgresql://"))
        .ok_or_else(|| bad("is not a postgres:// URL"))?;
    let (authority, path) = rest.split_once('/').unwrap_or((rest, ""));
    if authority.is_empty() {
        return Err(bad("has no host"));
    }
    if !matches!(path.trim_end_matches('/'), "" | "postgres") {
        return Err(bad("names a database"));
    }
    let scheme_len = main.len() - rest.len();
    Ok((format!("{}{authority}", &main[..scheme_len]), query))
}

// ---- binaries ----

/// Where to look for PostgreSQL programs, best first.
fn candidate_dirs() -> Vec<PathBuf> {
    if let Some(dir) = std::env::var_os("GYROCAST_PG_BIN").filter(|d| !d.is_empty()) {
        return vec![PathBuf::from(dir)];
    }
    let mut versioned: Vec<(Vec<u64>, PathBuf)> = std::fs::read_dir("/usr/lib/postgresql")
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|entry| {
            let name = entry.file_name().to_string_lossy().into_owned();
            let version: Option<Vec<u64>> = name.split('.').map(|p| p.parse().ok()).collect();
            Some((version?, entry.path().join("bin")))
        })
        .collect();
    versioned.sort();
    let mut dirs: Vec<PathBuf> = versioned.into_iter().rev().map(|(_, d)| d).collect();
    if let Some(path) = std::env::var_os("PATH") {
        dirs.extend(std::env::split_paths(&path));
    }
    dirs
}

fn executable(path: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(path).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

/// The real directory of `dir/name` (through symlinks such as
/// /usr/local/bin/initdb), where its sibling programs are.
fn real_dir(dir: &Path, name: &str) -> PathBuf {
    std::fs::canonicalize(dir.join(name))
        .ok()
        .and_then(|p| p.parent().map(Path::to_path_buf))
        .unwrap_or_else(|| dir.to_path_buf())
}

/// `psql`, next to the server programs in `near` if given, else in the
/// usual places.
fn find_psql(near: Option<&Path>) -> Result<PathBuf, String> {
    let mut dirs: Vec<PathBuf> = near.map(Path::to_path_buf).into_iter().collect();
    dirs.extend(candidate_dirs());
    dirs.iter()
        .map(|d| d.join("psql"))
        .find(|p| executable(p))
        .ok_or_else(|| {
            "no psql found next to the server programs, in GYROCAST_PG_BIN, \
             /usr/lib/postgresql/*/bin or PATH (Debian: apt-get install postgresql-client)"
                .to_string()
        })
}

struct Bins {
    initdb: PathBuf,
    pg_ctl: PathBuf,
    psql: Result<PathBuf, String>,
}

fn server_bins() -> Result<Bins, String> {
    for dir in candidate_dirs() {
        if !executable(&dir.join("initdb")) {
            continue;
        }
        let real = real_dir(&dir, "initdb");
        for d in [&real, &dir] {
            if executable(&d.join("initdb")) && executable(&d.join("pg_ctl")) {
                return Ok(Bins {
                    initdb: d.join("initdb"),
                    pg_ctl: d.join("pg_ctl"),
                    psql: find_psql(Some(d)),
                });
            }
        }
    }
    Err(match std::env::var_os("GYROCAST_PG_BIN") {
        Some(dir) if !dir.is_empty() => {
            format!(
                "no initdb and pg_ctl in GYROCAST_PG_BIN={}",
                dir.to_string_lossy()
            )
        }
        _ => "no PostgreSQL server programs (initdb, pg_ctl) in /usr/lib/postgresql/*/bin or \
              PATH; install them (Debian: apt-get install postgresql), set GYROCAST_PG_BIN, \
              or point GYROCAST_TEST_POSTGRES_URL at a server"
            .to_string(),
    })
}

// ---- the owned server ----

/// The server this process started: what the `atexit` handler needs.
struct Owned {
    pg_ctl: PathBuf,
    /// The temp dir: data/, server.log, the Unix socket.
    root: PathBuf,
    /// `runuser` when running as root.
    runuser: Option<PathBuf>,
}

impl Owned {
    fn data(&self) -> PathBuf {
        self.root.join("data")
    }

    /// `program args...`, as the `postgres` user when running as root, in
    /// the temp dir (the `postgres` user may not reach our working dir).
    fn command(&self, program: &Path) -> Command {
        let mut cmd = match &self.runuser {
            Some(runuser) => {
                let mut cmd = Command::new(runuser);
                cmd.args(["-u", "postgres", "--"]).arg(program);
                cmd
            }
            None => Command::new(program),
        };
        cmd.current_dir(&self.root)
            .env_remove("PGDATA")
            .stdin(Stdio::null());
        cmd
    }

    fn stop(&self, mode: &str) -> Result<(), String> {
        let mut cmd = self.command(&self.pg_ctl);
        cmd.arg("-D")
            .arg(self.data())
            .args(["-m", mode, "-w", "stop"]);
        run(&mut cmd).map(drop)
    }

    /// Stops the server if it runs and removes the temp dir.
    fn stop_and_remove(&self) {
        if self.data().join("postmaster.pid").exists()
            && let Err(e) = self.stop("immediate")
        {
            let _ = writeln!(std::io::stderr(), "stopping the test PostgreSQL: {e}");
        }
        if let Err(e) = std::fs::remove_dir_all(&self.root) {
            let _ = writeln!(std::io::stderr(), "removing {}: {e}", self.root.display());
        }
    }
}

/// Runs `cmd`; on failure the error names it and carries its output.
fn run(cmd: &mut Command) -> Result<String, String> {
    let out = cmd
        .output()
        .map_err(|e| format!("cannot run {cmd:?}: {e}"))?;
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    if out.status.success() {
        return Ok(stdout);
    }
    Err(format!(
        "{cmd:?} failed ({}): {} {}",
        out.status,
        String::from_utf8_lossy(&out.stderr).trim(),
        stdout.trim()
    ))
}

extern "C" fn stop_at_exit() {
    if STOPPED.swap(true, Ordering::SeqCst) {
        return;
    }
    if let Some(owned) = OWNED.get() {
        // No unwinding out of an extern "C" function.
        let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| owned.stop_and_remove()));
    }
}

/// (uid, gid) of the user `name`.
fn user_ids(name: &str) -> Option<(u32, u32)> {
    let name = CString::new(name).ok()?;
    // SAFETY: getpwnam_r writes only into `pwd` and `buf`, whose sizes we pass.
    unsafe {
        let mut pwd: libc::passwd = std::mem::zeroed();
        let mut buf = vec![0 as libc::c_char; 16 * 1024];
        let mut found: *mut libc::passwd = std::ptr::null_mut();
        let rc = libc::getpwnam_r(
            name.as_ptr(),
            &mut pwd,
            buf.as_mut_ptr(),
            buf.len(),
            &mut found,
        );
        (rc == 0 && !found.is_null()).then_some((pwd.pw_uid, pwd.pw_gid))
    }
}

fn find_on_path(name: &str, fallbacks: &[&str]) -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .chain(fallbacks.iter().map(PathBuf::from))
        .map(|d| d.join(name))
        .find(|p| executable(p))
}

fn start_owned() -> Result<PgServer, String> {
    let bins = server_bins()?;
    // SAFETY: geteuid has no preconditions.
    let root_user = unsafe { libc::geteuid() } == 0;
    let (runuser, ids, parent) = if root_user {
        let ids = user_ids("postgres")
            .ok_or("running as root (initdb refuses root) and there is no `postgres` user")?;
        let runuser = find_on_path("runuser", &["/usr/sbin", "/sbin", "/usr/bin", "/bin"])
            .ok_or("running as root (initdb refuses root) and runuser is not installed")?;
        (Some(runuser), Some(ids), PathBuf::from("/tmp"))
    } else {
        (None, None, std::env::temp_dir())
    };
    let root = tempfile::Builder::new()
        .prefix("gyrocast-pg-")
        .tempdir_in(&parent)
        .map_err(|e| format!("cannot make a temp dir in {}: {e}", parent.display()))?
        .keep();
    let owned = Owned {
        pg_ctl: bins.pg_ctl.clone(),
        root,
        runuser,
    };
    match init_and_start(&owned, &bins, ids) {
        Ok(port) => {
            let data_dir = owned.data();
            if OWNED.set(owned).is_err() {
                unreachable!("the server is started once");
            }
            // SAFETY: registers a plain extern "C" fn taking no arguments.
            if unsafe { libc::atexit(stop_at_exit) } != 0 {
                stop_at_exit();
                return Err("atexit failed: the server could not be stopped at exit".into());
            }
            Ok(PgServer {
                base: format!("postgres://postgres@127.0.0.1:{port}"),
                query: String::new(),
                psql: bins.psql,
                data_dir: Some(data_dir),
            })
        }
        Err(e) => {
            owned.stop_and_remove();
            Err(e)
        }
    }
}

/// initdb, then pg_ctl start on a free port (three tries: another process
/// may take the port between our probe and the server's bind).
fn init_and_start(owned: &Owned, bins: &Bins, ids: Option<(u32, u32)>) -> Result<u16, String> {
    if let Some((uid, gid)) = ids {
        std::os::unix::fs::chown(&owned.root, Some(uid), Some(gid))
            .map_err(|e| format!("chown postgres {}: {e}", owned.root.display()))?;
    }
    let mut initdb = owned.command(&bins.initdb);
    initdb
        .arg("-D")
        .arg(owned.data())
        .args(["-U", "postgres", "--auth=trust", "--no-sync"])
        .args(["--encoding=UTF8", "--no-locale"]);
    run(&mut initdb)?;

    let log = owned.root.join("server.log");
    let mut last = String::new();
    for _ in 0..3 {
        let port = free_port()?;
        let options = format!(
            "-p {port} -k {} -c listen_addresses=127.0.0.1 -c fsync=off -c max_connections=500",
            owned.root.display()
        );
        let mut start = owned.command(&owned.pg_ctl);
        start
            .arg("-D")
            .arg(owned.data())
            .arg("-l")
            .arg(&log)
            .args(["-o", &options, "-w", "-t", "60", "start"]);
        match run(&mut start) {
            Ok(_) => return Ok(port),
            Err(e) => {
                let tail = std::fs::read_to_string(&log).unwrap_or_default();
                let tail: Vec<&str> = tail.lines().rev().take(10).collect();
                let tail: Vec<&str> = tail.into_iter().rev().collect();
                last = format!("{e}\nserver log:\n{}", tail.join("\n"));
                if owned.data().join("postmaster.pid").exists() {
                    let _ = owned.stop("immediate");
                }
            }
        }
    }
    Err(last)
}

fn free_port() -> Result<u16, String> {
    let listener = TcpListener::bind("127.0.0.1:0")
        .map_err(|e| format!("cannot bind 127.0.0.1:0 to find a free port: {e}"))?;
    listener
        .local_addr()
        .map(|a| a.port())
        .map_err(|e| format!("local_addr of the port probe: {e}"))
}
