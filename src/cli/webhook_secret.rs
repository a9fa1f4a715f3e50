//! `gyrocast webhook-secret`: prints the HMAC key that signs the LIMS
//! webhooks of a database (generated and kept there at first use), so a
//! receiver can verify `X-Gyrocast-Signature`. A server started with
//! `--webhook-secret` / `GYROCAST_WEBHOOK_SECRET` signs with that instead.

use clap::Args;

use super::CliError;
use crate::server::ServerError;
use crate::storage::Store;

#[derive(Debug, Args)]
pub struct WebhookSecretArgs {
    /// Database whose secret to print.
    #[arg(long, env = "GYROCAST_DB", default_value = "sqlite://gyrocast.db")]
    pub db: String,
}

pub fn run(args: &WebhookSecretArgs) -> Result<(), CliError> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| CliError::Output(e.to_string()))?;
    runtime.block_on(async {
        let store = Store::open(&args.db).await.map_err(ServerError::from)?;
        let secret = store.webhook_secret().await.map_err(ServerError::from);
        store.close().await;
        println!("{}", secret?);
        Ok(())
    })
}
