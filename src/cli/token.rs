//! `spinaxis token create --name NAME --role operator|admin [--db PATH]` prints a new API
//! token once (only its SHA-256 is stored); `spinaxis token revoke NAME [--db PATH]`
//! revokes it; `spinaxis token list [--db PATH]` lists the tokens in force.

use std::path::PathBuf;

use clap::{Args, Subcommand, ValueEnum};

use super::Access;
use crate::store::tokens::create_token;
use crate::store::{LastAdmin, Role, StoreError};

/// Role of a new token.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RoleArg {
    /// May write records and start runs and simulations.
    Operator,
    /// May also manage satellites and tokens.
    Admin,
}

impl From<RoleArg> for Role {
    fn from(r: RoleArg) -> Self {
        match r {
            RoleArg::Operator => Role::Operator,
            RoleArg::Admin => Role::Admin,
        }
    }
}

/// `spinaxis token …`.
#[derive(Debug, Clone, Args)]
pub struct TokenArgs {
    /// What to do.
    #[command(subcommand)]
    pub action: TokenAction,
    /// SQLite database file (created and migrated if missing).
    #[arg(
        long,
        global = true,
        env = "SPINAXIS_DB",
        default_value = "spinaxis.db"
    )]
    pub db: PathBuf,
}

/// Token actions.
#[derive(Debug, Clone, Subcommand)]
pub enum TokenAction {
    /// Create a token and print it once.
    Create {
        /// Unique name (1–64 letters, digits, '-', '_' or '.').
        #[arg(long)]
        name: String,
        /// Its role.
        #[arg(long, value_enum)]
        role: RoleArg,
    },
    /// Revoke the token called NAME.
    Revoke {
        /// The token's name.
        name: String,
    },
    /// List the tokens in force (names and roles, never secrets).
    List,
}

/// Errors of `spinaxis token`.
#[derive(Debug, thiserror::Error)]
pub enum TokenError {
    /// Database failure, unknown or duplicate name.
    #[error("{0}")]
    Store(#[from] StoreError),
    /// Bad name or no randomness.
    #[error("{0}")]
    Invalid(String),
    /// The runtime could not start.
    #[error("starting the runtime: {0}")]
    Runtime(std::io::Error),
}

/// Runs a token action; returns what to print on stdout.
pub async fn run_async(args: TokenArgs) -> Result<String, TokenError> {
    let TokenArgs { action, db } = args;
    super::with_store::<_, TokenError>(&db, Access::Migrated, async |store| {
        Ok(match action {
            TokenAction::Create { name, role } => create_token(store, &name, role.into())
                .await?
                .map_err(TokenError::Invalid)?,
            TokenAction::Revoke { name } => {
                store.revoke_token(&name, LastAdmin::MayGo).await?;
                format!("revoked token '{name}'")
            }
            TokenAction::List => store
                .list_tokens()
                .await?
                .iter()
                .map(|t| format!("{}\t{}\t{}", t.name, t.role.as_str(), t.created_at))
                .collect::<Vec<_>>()
                .join("\n"),
        })
    })
    .await
}

/// Runs a token action and prints its result (blocking; builds a small runtime).
pub fn run(args: &TokenArgs) -> Result<(), TokenError> {
    let runtime = super::runtime().map_err(TokenError::Runtime)?;
    let out = runtime.block_on(run_async(args.clone()))?;
    if !out.is_empty() {
        outln!("{out}");
    }
    Ok(())
}
