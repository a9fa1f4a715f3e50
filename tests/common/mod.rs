//! Test support shared by the HTTP integration tests: a real server on
//! port 0 with a temporary SQLite file (zero2prod's `spawn_app`) or a fresh
//! database on a throwaway PostgreSQL server ([`spawn_postgres_app`],
//! [`postgres`]), and the spawned binary for crash tests. HTTP helpers on a [`TestApp`] are in
//! [`api`], recordings to upload in [`sim`].
#![allow(dead_code)]

pub mod api;
pub mod openapi;
pub mod postgres;
pub mod sim;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use gyrocast::server::{Application, ServeConfig};
use tokio::sync::oneshot;

/// A server running inside the test process.
pub struct TestApp {
    pub base: String,
    /// The database URL the server runs on.
    pub db: String,
    pub client: reqwest::Client,
    pub dir: tempfile::TempDir,
    stop: Option<oneshot::Sender<()>>,
    handle: Option<tokio::task::JoinHandle<()>>,
}

impl TestApp {
    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    pub fn db_path(&self) -> PathBuf {
        self.dir.path().join("test.db")
    }

    /// Stops the server gracefully and starts a new one on the same
    /// database (and directory).
    pub async fn restart(self) -> TestApp {
        let db = self.db.clone();
        let dir = self.stop().await;
        spawn_app_on(dir, db, |_| {}).await
    }

    /// Graceful shutdown; waits until the server has stopped and hands
    /// back the directory with its database (for restart tests).
    pub async fn stop(self) -> tempfile::TempDir {
        let TestApp {
            stop, handle, dir, ..
        } = self;
        if let Some(s) = stop {
            let _ = s.send(());
        }
        if let Some(h) = handle {
            let _ = h.await;
        }
        dir
    }
}

/// An HTTP client that says it is a program (`X-Gyrocast-Client`), as
/// the CLI does: multipart posts without a key need it (a cross-site form
/// cannot send it). Tests of that defence use a bare client.
pub fn program_client() -> reqwest::Client {
    let mut headers = reqwest::header::HeaderMap::new();
    headers.insert(
        "x-gyrocast-client",
        reqwest::header::HeaderValue::from_static("tests"),
    );
    reqwest::Client::builder()
        .default_headers(headers)
        .build()
        .expect("client")
}

/// Starts a server on 127.0.0.1:0 with a fresh database in a new temp dir.
pub async fn spawn_app() -> TestApp {
    spawn_app_in(tempfile::tempdir().expect("temp dir"), |_| {}).await
}

/// Starts a server on a fresh database of the throwaway PostgreSQL server;
/// `None` (after one printed notice) when no server can be started.
pub async fn spawn_postgres_app() -> Option<TestApp> {
    spawn_postgres_app_with(|_| {}).await
}

/// [`spawn_postgres_app`], letting `tweak` adjust the config.
pub async fn spawn_postgres_app_with(tweak: impl FnOnce(&mut ServeConfig)) -> Option<TestApp> {
    let db = postgres::server()?.fresh_database();
    let dir = tempfile::tempdir().expect("temp dir");
    Some(spawn_app_on(dir, db, tweak).await)
}

/// Starts a server on the SQLite database in `dir`, letting `tweak` adjust
/// the config.
pub async fn spawn_app_in(dir: tempfile::TempDir, tweak: impl FnOnce(&mut ServeConfig)) -> TestApp {
    let db = format!("sqlite://{}", dir.path().join("test.db").display());
    spawn_app_on(dir, db, tweak).await
}

/// Starts a server on the database `db`, with `dir` as its directory.
pub async fn spawn_app_on(
    dir: tempfile::TempDir,
    db: String,
    tweak: impl FnOnce(&mut ServeConfig),
) -> TestApp {
    let mut config = ServeConfig {
        addr: "127.0.0.1:0".into(),
        db,
        workers: 2,
        lease: Duration::from_secs(2),
        shutdown_grace: Duration::from_secs(10),
        ..ServeConfig::default()
    };
    tweak(&mut config);
    let db = config.db.clone();
    let app = Application::build(config).await.expect("server builds");
    let addr = app.local_addr().expect("bound");
    let (tx, rx) = oneshot::channel::<()>();
    let handle = tokio::spawn(async move {
        app.run_until(async {
            let _ = rx.await;
        })
        .await
        .expect("server runs");
    });
    TestApp {
        base: format!("http://{addr}"),
        db,
        client: program_client(),
        dir,
        stop: Some(tx),
        handle: Some(handle),
    }
}

/// Polls a job until it is final; returns its JSON.
pub async fn wait_job(app: &TestApp, job_id: i64, timeout: Duration) -> serde_json::Value {
    poll_job(app, job_id, timeout, None).await
}

/// [`wait_job`] on a server that requires keys.
pub async fn wait_job_with_key(app: &TestApp, job_id: i64, key: &str) -> serde_json::Value {
    poll_job(app, job_id, Duration::from_secs(60), Some(key)).await
}

async fn poll_job(
    app: &TestApp,
    job_id: i64,
    timeout: Duration,
    key: Option<&str>,
) -> serde_json::Value {
    let deadline = tokio::time::Instant::now() + timeout;
    loop {
        let mut req = app.client.get(app.url(&format!("/v1/jobs/{job_id}")));
        if let Some(key) = key {
            req = req.bearer_auth(key);
        }
        let job: serde_json::Value = req
            .send()
            .await
            .expect("job request")
            .json()
            .await
            .expect("job JSON");
        let status = job["status"].as_str().unwrap_or("").to_string();
        if matches!(status.as_str(), "succeeded" | "failed" | "canceled") {
            return job;
        }
        assert!(
            tokio::time::Instant::now() < deadline,
            "job {job_id} still {status}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// Writes a simulated recording with the real binary; returns its path.
pub fn simulate(dir: &Path, name: &str, args: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let status = Command::new(env!("CARGO_BIN_EXE_gyrocast"))
        .arg("simulate")
        .arg("--out")
        .arg(&out)
        .args(args)
        .stdout(Stdio::null())
        .status()
        .expect("simulate runs");
    assert!(status.success(), "simulate {args:?}");
    out
}

/// `gyrocast keys ARGS --db DB` with the real binary: (success, stdout, stderr).
pub fn keys(db: &Path, args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gyrocast"))
        .arg("keys")
        .args(args)
        .arg("--db")
        .arg(format!("sqlite://{}", db.display()))
        .output()
        .expect("gyrocast keys runs");
    (
        out.status.success(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

/// Makes a key of `role` in the database `db`; returns its text.
pub fn create_key(db: &Path, role: &str, label: &str) -> String {
    let (ok, stdout, stderr) = keys(db, &["create", "--role", role, "--label", label]);
    assert!(ok, "keys create: {stderr}");
    stdout.trim().to_string()
}

/// `PRAGMA integrity_check` of the database file `db` ("ok" when healthy).
pub async fn integrity_check(db: &Path) -> String {
    let store = gyrocast::storage::Store::open(&format!("sqlite://{}", db.display()))
        .await
        .expect("the database opens");
    let ok: String = sqlx::query_scalar("PRAGMA integrity_check")
        .fetch_one(store.pool())
        .await
        .unwrap();
    store.close().await;
    ok
}

/// The `gyrocast` binary serving `db` on a free port.
pub struct ServerProcess {
    pub child: Child,
    pub base: String,
    /// Every line the server logged after its address (stderr).
    pub log: std::sync::Arc<std::sync::Mutex<Vec<String>>>,
}

impl ServerProcess {
    /// Serves the SQLite file `db`.
    pub fn start(db: &Path, extra: &[&str]) -> Self {
        Self::start_on(&format!("sqlite://{}", db.display()), extra)
    }

    /// Serves the database URL `db` (SQLite or PostgreSQL).
    pub fn start_on(db: &str, extra: &[&str]) -> Self {
        let mut child = Command::new(env!("CARGO_BIN_EXE_gyrocast"))
            .args(["serve", "--addr", "127.0.0.1:0", "--db", db])
            .args(extra)
            .env("GYROCAST_LOG", "warn")
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("server starts");
        let stderr = child.stderr.take().expect("stderr");
        let mut lines = BufReader::new(stderr).lines();
        let base = loop {
            let line = lines
                .next()
                .expect("server printed its address")
                .expect("utf-8");
            if let Some(rest) = line.strip_prefix("gyrocast listening on ") {
                break rest.split_whitespace().next().unwrap_or("").to_string();
            }
        };
        // Keep draining stderr so the child never blocks on a full pipe.
        let log = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        let kept = log.clone();
        std::thread::spawn(move || {
            for line in lines.map_while(Result::ok) {
                kept.lock().unwrap().push(line);
            }
        });
        ServerProcess { child, base, log }
    }

    /// SIGTERM: the graceful stop a service manager sends.
    pub fn sigterm(&self) {
        // SAFETY: kill(2) with our own child's pid; no memory is touched.
        let rc = unsafe { libc::kill(self.child.id() as i32, libc::SIGTERM) };
        assert_eq!(rc, 0, "SIGTERM could not be sent");
    }

    /// Waits up to `limit` for the process to end.
    pub fn wait_exit(&mut self, limit: Duration) -> Option<std::process::ExitStatus> {
        let deadline = std::time::Instant::now() + limit;
        while std::time::Instant::now() < deadline {
            if let Some(status) = self.child.try_wait().expect("try_wait") {
                return Some(status);
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        None
    }

    /// SIGKILL: no cleanup of any kind.
    pub fn kill9(mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for ServerProcess {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
