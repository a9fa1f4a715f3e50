//! The job runner: claims jobs from the durable queue, runs each analysis
//! on the CPU pool (never on the async runtime's threads), keeps the lease
//! alive with a heartbeat that also records progress, and writes the result
//! and the job's success in one transaction. Panics become failed jobs.
//! [`run_deliveries`] sends the LIMS webhooks of finished jobs.

mod deliveries;
mod results;
mod runner;

pub use deliveries::{DeliveryConfig, DeliveryError, PolicyResolver, Senders, run_deliveries};
pub use results::frame_rows;
pub use runner::{WorkerConfig, run_workers};
