//! gyrocast: random-error analysis and forecasting for gyroscope test labs.
//!
//! Data flows one way through the library:
//!
//! 1. [`recording`] parses CSV or raw binary bytes into per-axis series in
//!    one internal scale (rate in deg/h or angle in arcsec);
//! 2. [`analysis`] runs the paper's time-frame dynamic Allan variance: an
//!    overlapping Allan deviation curve with confidence bounds ([`allan`])
//!    and an IEEE Std 952 five-term fit ([`fit`]) for the whole run and for
//!    every frame, in parallel on rayon;
//! 3. [`grey`] forecasts a coefficient series with the classic GM(1,1) or
//!    the paper's improved model, which uses [`wavelet`] detection and
//!    smoothing;
//! 4. [`simulate`] generates IEEE 952 noise for tests and walkthroughs.
//!
//! Those modules are pure and synchronous: no I/O, no async runtime, no
//! database. The service is a thin layer around them:
//!
//! - [`storage`] keeps gyros, runs (with raw samples), the job queue,
//!   per-frame coefficients and cached forecasts in SQLite;
//! - [`worker`] claims jobs, runs analyses on a rayon pool and writes
//!   results; [`http`] serves the v1 JSON API; [`server`] starts and stops
//!   them; [`metrics`] counts what `/metrics` reports; [`thread_priority`]
//!   puts analyses and upload parsing behind the HTTP handlers;
//! - [`cli`] is the `gyrocast` command line.
//!
//! [`chart`] renders the Allan, per-frame and forecast charts as SVG
//! strings and [`export`] writes CSV downloads; both are pure like the
//! analysis modules.
//! [`webhook`] holds the pure parts of LIMS webhooks (signature, retry
//! schedule, payload); storage and the worker make them durable and send
//! them. [`safe_text`] says which characters user names and labels may
//! hold. [`auth`] holds API keys and roles without I/O; the store keeps the
//! keys' digests and the HTTP layer checks each request against them.

pub mod allan;
pub mod analysis;
pub mod auth;
pub mod chart;
pub mod cli;
pub mod export;
pub mod fit;
pub mod grey;
pub mod http;
pub mod job;
pub mod metrics;
pub mod recording;
pub mod safe_text;
pub mod serial;
pub mod server;
pub mod service;
pub mod simulate;
pub mod storage;
pub mod thread_priority;
pub mod wavelet;
pub mod webhook;
pub mod worker;
