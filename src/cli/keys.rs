//! `gyrocast keys create|list|revoke`: API keys of a database. `create`
//! prints the key once on stdout; only its SHA-256 digest is stored. The
//! commands work while the server runs: a new key takes effect on the next
//! request, a revoked one is refused from the next request on.

use clap::{Args, Subcommand};
use serde_json::json;

use super::{CliError, print_json};
use crate::auth::Role;
use crate::http::params::rfc3339;
use crate::storage::{KeyRecord, Store};

#[derive(Debug, Args)]
pub struct KeysArgs {
    /// Database whose keys to manage.
    #[arg(
        long,
        env = "GYROCAST_DB",
        default_value = "sqlite://gyrocast.db",
        global = true
    )]
    pub db: String,
    #[command(subcommand)]
    pub action: KeysAction,
}

#[derive(Debug, Subcommand)]
pub enum KeysAction {
    /// Make a key and print it (shown this once only).
    Create {
        /// read: GET only; write: also uploads, cancel, reanalyze; admin: also deletes.
        #[arg(long, value_parser = parse_role)]
        role: Role,
        /// Free text to tell keys apart, e.g. "LIMS" or "bench 3".
        #[arg(long)]
        label: Option<String>,
    },
    /// List keys (never their text) as JSON.
    List,
    /// Revoke a key by id; requests with it get 401 from then on.
    Revoke {
        /// The id shown by `keys list` (also the number after `gyc_`).
        id: i64,
    },
}

fn parse_role(s: &str) -> Result<Role, String> {
    s.parse()
}

fn view(k: &KeyRecord) -> serde_json::Value {
    json!({
        "id": k.id,
        "role": k.role.as_str(),
        "label": k.label,
        "created_at": rfc3339(k.created_us),
        "revoked_at": k.revoked_us.map(rfc3339),
    })
}

pub fn run(args: &KeysArgs) -> Result<(), CliError> {
    if let KeysAction::Create {
        label: Some(label), ..
    } = &args.action
        && (label.chars().count() > 200 || label.chars().any(char::is_control))
    {
        return Err(CliError::Flag {
            flag: "label",
            message: "at most 200 characters, no control characters".into(),
        });
    }
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| CliError::Output(e.to_string()))?;
    runtime.block_on(async {
        let store = Store::open(&args.db)
            .await
            .map_err(crate::server::ServerError::from)?;
        let result = act(&store, &args.action).await;
        store.close().await;
        result
    })
}

async fn act(store: &Store, action: &KeysAction) -> Result<(), CliError> {
    let db_err = |e| CliError::Server(crate::server::ServerError::from(e));
    match action {
        KeysAction::Create { role, label } => {
            let (record, key) = store
                .create_key(*role, label.as_deref())
                .await
                .map_err(db_err)?;
            println!("{}", key.text());
            eprintln!(
                "created key {} with role {}; it is shown only now, store it safely. \
                 Send it as `Authorization: Bearer <key>`.",
                record.id, record.role
            );
        }
        KeysAction::List => {
            let keys = store.list_keys().await.map_err(db_err)?;
            print_json(&keys.iter().map(view).collect::<Vec<_>>())?;
        }
        KeysAction::Revoke { id } => match store.revoke_key(*id).await.map_err(db_err)? {
            Some(record) => {
                eprintln!("revoked key {} ({})", record.id, record.role);
                print_json(&view(&record))?;
            }
            None => {
                return Err(CliError::Flag {
                    flag: "id",
                    message: format!("there is no key {id} (see `gyrocast keys list`)"),
                });
            }
        },
    }
    Ok(())
}
