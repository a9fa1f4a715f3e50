//! `gyrocast serve` (also what `gyrocast` with no arguments does): the HTTP
//! service with its job workers, configured by flags or `GYROCAST_*`
//! environment variables.

use std::path::PathBuf;
use std::time::Duration;

use clap::Args;

use super::CliError;
use crate::server::{Application, ServeConfig, shutdown_signal};

#[derive(Debug, Args, Clone)]
pub struct ServeArgs {
    /// Address to listen on.
    #[arg(long, env = "GYROCAST_ADDR", default_value = "127.0.0.1:8080")]
    pub addr: String,
    /// Database URL: a SQLite file (created if missing), or
    /// postgres://... shared with other API nodes and `gyrocast worker`s.
    #[arg(long, env = "GYROCAST_DB", default_value = "sqlite://gyrocast.db")]
    pub db: String,
    /// Analysis threads (and jobs run at once) [default: all cores]; 0 runs
    /// the API only and leaves jobs in the queue.
    #[arg(long, env = "GYROCAST_WORKERS")]
    pub workers: Option<usize>,
    /// Largest accepted upload, MiB.
    #[arg(long, env = "GYROCAST_MAX_BODY_MIB", default_value_t = 256)]
    pub max_body_mib: u64,
    /// Job lease, s: a job whose worker stops heartbeating this long is retried.
    #[arg(long, env = "GYROCAST_LEASE_S", default_value_t = 10.0)]
    pub lease_s: f64,
    /// Attempts before a job fails for good.
    #[arg(long, env = "GYROCAST_MAX_ATTEMPTS", default_value_t = 3)]
    pub max_attempts: i64,
    /// Uploads are refused with 503 and Retry-After while this many jobs
    /// are queued or running.
    #[arg(long, env = "GYROCAST_MAX_QUEUE", default_value_t = 1000)]
    pub max_queue: i64,
    /// Longest time a request (other than an upload) may take, s; 408 above.
    #[arg(long, env = "GYROCAST_REQUEST_TIMEOUT_S", default_value_t = 30.0)]
    pub request_timeout_s: f64,
    /// Longest pause between two pieces of an upload's body, s; 408 above.
    #[arg(long, env = "GYROCAST_BODY_IDLE_TIMEOUT_S", default_value_t = 30.0)]
    pub body_idle_timeout_s: f64,
    /// Connections open at once; more are closed at once.
    #[arg(long, env = "GYROCAST_MAX_CONNECTIONS", default_value_t = 1024)]
    pub max_connections: usize,
    /// Cap on the database file, MiB: past it uploads get 507 and nothing
    /// is stored, as on a full disk [default: no cap].
    #[arg(long, env = "GYROCAST_MAX_DB_MIB")]
    pub max_db_mib: Option<u64>,
    /// On SIGTERM/SIGINT: how long running jobs and open requests get to
    /// finish before jobs go back to the queue and connections close, s.
    #[arg(long, env = "GYROCAST_SHUTDOWN_GRACE_S", default_value_t = 20.0)]
    pub shutdown_grace_s: f64,
    /// HMAC-SHA256 key of webhook signatures (`X-Gyrocast-Signature`)
    /// [default: a secret generated at first start and kept in the
    /// database; print it with `gyrocast webhook-secret`].
    #[arg(long, env = "GYROCAST_WEBHOOK_SECRET", hide_env_values = true)]
    pub webhook_secret: Option<String>,
    /// Longest time one webhook POST may take, s.
    #[arg(long, env = "GYROCAST_WEBHOOK_TIMEOUT_S", default_value_t = 10.0)]
    pub webhook_timeout_s: f64,
    /// First webhook retry delay, ms (doubles per attempt, capped at 5 min).
    #[arg(
        long,
        env = "GYROCAST_WEBHOOK_BACKOFF_MS",
        default_value_t = 1000,
        hide = true
    )]
    pub webhook_backoff_ms: u64,
    /// Webhook attempts before a delivery fails for good.
    #[arg(
        long,
        env = "GYROCAST_WEBHOOK_MAX_ATTEMPTS",
        default_value_t = 10,
        hide = true
    )]
    pub webhook_max_attempts: u32,
    /// Host names this server answers to besides loopback ones, when it
    /// listens on loopback (e.g. the name a local reverse proxy forwards);
    /// comma-separated. Other `Host` headers get 421, which stops DNS
    /// rebinding.
    #[arg(long, env = "GYROCAST_ALLOW_HOST", value_delimiter = ',')]
    pub allow_host: Vec<String>,
    /// Webhook targets to let through that are refused by default
    /// (loopback, private, CGNAT, link-local, multicast ... addresses and
    /// `localhost`): a host name (trusted whatever it resolves to), an
    /// address, host:port, [v6]:port, or a CIDR network such as 10.0.0.0/8
    /// or fd00::/8. Comma-separated; may be repeated; empty entries (an
    /// empty variable) are ignored.
    #[arg(
        long,
        env = "GYROCAST_WEBHOOK_ALLOW",
        value_delimiter = ',',
        value_name = "HOST|HOST:PORT|CIDR"
    )]
    pub webhook_allow: Vec<String>,
    /// PEM file of CA certificates to trust for https webhooks, besides
    /// the public roots (a lab's private CA).
    #[arg(long, env = "GYROCAST_WEBHOOK_CA", value_name = "FILE")]
    pub webhook_ca: Option<PathBuf>,
    /// Log as JSON lines instead of text.
    #[arg(long, env = "GYROCAST_LOG_JSON")]
    pub log_json: bool,
}

impl Default for ServeArgs {
    fn default() -> Self {
        use clap::Parser;
        #[derive(Parser)]
        struct Wrapper {
            #[command(flatten)]
            args: ServeArgs,
        }
        Wrapper::parse_from(["gyrocast"]).args
    }
}

impl ServeArgs {
    pub fn config(&self) -> Result<ServeConfig, CliError> {
        let lease = lease(self.lease_s)?;
        if self.max_attempts < 1 {
            return Err(CliError::Flag {
                flag: "max-attempts",
                message: "must be at least 1".into(),
            });
        }
        if self.max_connections == 0 {
            return Err(CliError::Flag {
                flag: "max-connections",
                message: "must be at least 1".into(),
            });
        }
        if self.webhook_secret.as_deref() == Some("") {
            return Err(CliError::Flag {
                flag: "webhook-secret",
                message: "must not be empty".into(),
            });
        }
        if self.webhook_backoff_ms == 0 || self.webhook_max_attempts == 0 {
            return Err(CliError::Flag {
                flag: "webhook-backoff-ms",
                message: "the backoff and the attempts must be at least 1".into(),
            });
        }
        let mut allowed_hosts = Vec::with_capacity(self.allow_host.len());
        for h in &self.allow_host {
            let h = h.trim().trim_end_matches('.').to_ascii_lowercase();
            let valid = !h.is_empty()
                && h.len() <= 253
                && h.chars()
                    .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '-'));
            if !valid {
                return Err(CliError::Flag {
                    flag: "allow-host",
                    message: format!(
                        "{h:?} is not a host name (letters, digits, dots and dashes, no port)"
                    ),
                });
            }
            allowed_hosts.push(h);
        }
        let webhook_allow = self
            .webhook_allow
            .iter()
            .filter(|entry| !entry.trim().is_empty())
            .map(|entry| {
                entry
                    .parse()
                    .map_err(|e: crate::webhook::AllowEntryError| CliError::Flag {
                        flag: "webhook-allow",
                        message: e.to_string(),
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let defaults = ServeConfig::default();
        Ok(ServeConfig {
            addr: self.addr.clone(),
            db: self.db.clone(),
            workers: self.workers.unwrap_or(defaults.workers),
            max_body_bytes: self.max_body_mib.saturating_mul(1024 * 1024),
            lease,
            max_attempts: self.max_attempts,
            max_queue: self.max_queue,
            shutdown_grace: seconds("shutdown-grace-s", self.shutdown_grace_s)?,
            request_timeout: seconds("request-timeout-s", self.request_timeout_s)?,
            upload_timeout: defaults.upload_timeout,
            body_idle_timeout: seconds("body-idle-timeout-s", self.body_idle_timeout_s)?,
            connections: crate::server::ConnectionLimits {
                max_connections: self.max_connections,
                ..defaults.connections
            },
            max_db_bytes: self.max_db_mib.map(|m| m.saturating_mul(1024 * 1024)),
            webhook_secret: self.webhook_secret.clone(),
            webhook_backoff: crate::webhook::Backoff {
                base: Duration::from_millis(self.webhook_backoff_ms),
                max_attempts: self.webhook_max_attempts,
                ..defaults.webhook_backoff
            },
            webhook_timeout: seconds("webhook-timeout-s", self.webhook_timeout_s)?,
            allowed_hosts,
            webhook_allow,
            webhook_ca: self.webhook_ca.clone(),
        })
    }
}

/// A duration flag of at least 0.1 s.
pub(super) fn seconds(flag: &'static str, v: f64) -> Result<Duration, CliError> {
    if v.is_finite() && v >= 0.1 {
        Ok(Duration::from_secs_f64(v))
    } else {
        Err(CliError::Flag {
            flag,
            message: format!("must be at least 0.1 s, got {v}"),
        })
    }
}

/// `--lease-s`: at least 0.5 s, so that three heartbeats fit in a lease.
pub(super) fn lease(v: f64) -> Result<Duration, CliError> {
    if v.is_finite() && v >= 0.5 {
        Ok(Duration::from_secs_f64(v))
    } else {
        Err(CliError::Flag {
            flag: "lease-s",
            message: format!("must be at least 0.5 s, got {v}"),
        })
    }
}

pub fn run(args: &ServeArgs) -> Result<(), CliError> {
    init_logging(args.log_json);
    let config = args.config()?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| CliError::Output(e.to_string()))?;
    runtime.block_on(async {
        let app = Application::build(config.clone()).await?;
        let addr = app
            .local_addr()
            .map_err(|e| CliError::Output(e.to_string()))?;
        tracing::info!(%addr, db = %config.db, workers = config.workers, "gyrocast listening");
        eprintln!(
            "gyrocast listening on http://{addr} (database {})",
            config.db
        );
        app.run_until(shutdown_signal()).await?;
        Ok(())
    })
}

pub(super) fn init_logging(json: bool) {
    use tracing_subscriber::EnvFilter;
    let filter = EnvFilter::try_from_env("GYROCAST_LOG")
        .unwrap_or_else(|_| EnvFilter::new("info,sqlx=warn"));
    // Colours only on a terminal: logs sent to a file or a collector stay
    // plain text.
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(ansi);
    let _ = if json {
        builder.json().try_init()
    } else {
        builder.try_init()
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str]) -> ServeArgs {
        use clap::Parser;
        #[derive(Parser)]
        struct Wrapper {
            #[command(flatten)]
            args: ServeArgs,
        }
        Wrapper::parse_from(std::iter::once("gyrocast").chain(args.iter().copied())).args
    }

    #[test]
    fn webhook_allow_takes_commas_and_repeats() {
        let config = parse(&[
            "--webhook-allow",
            "10.0.0.5,lims.lab:8443",
            "--webhook-allow",
            "fd00::/8",
            "--webhook-ca",
            "/etc/lab-ca.pem",
        ])
        .config()
        .unwrap();
        let entries: Vec<String> = config.webhook_allow.iter().map(|e| e.to_string()).collect();
        assert_eq!(entries, ["10.0.0.5", "lims.lab:8443", "fd00::/8"]);
        assert_eq!(config.webhook_ca, Some(PathBuf::from("/etc/lab-ca.pem")));
        assert!(
            ServeArgs::default()
                .config()
                .unwrap()
                .webhook_allow
                .is_empty()
        );
        let empty = parse(&["--webhook-allow", "", "--webhook-allow", "lims,"]);
        assert_eq!(empty.config().unwrap().webhook_allow.len(), 1);
    }

    #[test]
    fn a_bad_allow_entry_names_the_flag_and_the_entry() {
        let err = parse(&["--webhook-allow", "10.0.0.5,10.0.0.0/40"])
            .config()
            .unwrap_err();
        assert!(matches!(
            err,
            CliError::Flag {
                flag: "webhook-allow",
                ..
            }
        ));
        let text = err.to_string();
        assert!(text.starts_with("--webhook-allow: "), "{text}");
        assert!(text.contains("10.0.0.0/40"), "{text}");
    }
}
