//! The `api_tokens` table: the writers' tokens (their SHA-256 only) and roles, and the
//! making of a token (the API's `POST /tokens` and `spinaxis token create` alike).

use std::str::FromStr;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::{Store, StoreError, StoreResult, is_unique_violation};

/// A writer's role. `operator` may write records and start runs; `admin` may also
/// manage satellites and tokens.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize, utoipa::ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// Records and runs.
    Operator,
    /// Everything an operator may do, plus satellites and tokens.
    Admin,
}

impl Role {
    /// The stored spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Role::Operator => "operator",
            Role::Admin => "admin",
        }
    }
}

impl FromStr for Role {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "operator" => Ok(Role::Operator),
            "admin" => Ok(Role::Admin),
            other => Err(format!(
                "unknown role '{other}' (expected operator or admin)"
            )),
        }
    }
}

/// An API token as listed (never with its secret or hash).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct TokenInfo {
    /// The token's unique name.
    pub name: String,
    /// Its role.
    pub role: Role,
    /// When it was created (UTC).
    pub created_at: String,
}

/// Whether a revocation may take the last admin token in force.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LastAdmin {
    /// Refuse it (the API: its admin must keep a way in).
    Keep,
    /// Allow it (the command line, which works on the database file itself).
    MayGo,
}

impl Store {
    /// Stores a new token's SHA-256 (hex) under `name`; [`StoreError::Conflict`] when a
    /// token in force already has that name.
    pub async fn create_token(
        &self,
        name: &str,
        role: Role,
        token_sha256_hex: &str,
    ) -> StoreResult<()> {
        let _write = self.write_permit().await?;
        sqlx::query("INSERT INTO api_tokens (name, role, token_sha256) VALUES (?, ?, ?)")
            .bind(name.to_owned())
            .bind(role.as_str())
            .bind(token_sha256_hex.to_owned())
            .execute(&self.pool)
            .await
            .map_err(|e| {
                if is_unique_violation(&e) {
                    StoreError::Conflict {
                        entity: "token",
                        key: name.to_owned(),
                    }
                } else {
                    e.into()
                }
            })?;
        Ok(())
    }

    /// Revokes the token in force called `name`. With [`LastAdmin::Keep`] the last admin
    /// token in force is not revoked ([`StoreError::LastAdminToken`], nothing written):
    /// over the API that would leave no one able to manage tokens until someone with the
    /// database file makes one (`spinaxis token create`), which is what the command line
    /// itself may do ([`LastAdmin::MayGo`]).
    pub async fn revoke_token(&self, name: &str, last_admin: LastAdmin) -> StoreResult<()> {
        let (_write, mut tx) = self.begin_write().await?;
        let role: Option<String> =
            sqlx::query_scalar("SELECT role FROM api_tokens WHERE name = ? AND revoked_at IS NULL")
                .bind(name.to_owned())
                .fetch_optional(&mut *tx)
                .await?;
        let Some(role) = role else {
            return Err(StoreError::NotFound {
                entity: "token",
                key: name.to_owned(),
            });
        };
        if last_admin == LastAdmin::Keep && role == Role::Admin.as_str() {
            let admins: i64 = sqlx::query_scalar(
                "SELECT COUNT(*) FROM api_tokens WHERE role = ? AND revoked_at IS NULL",
            )
            .bind(Role::Admin.as_str())
            .fetch_one(&mut *tx)
            .await?;
            if admins <= 1 {
                return Err(StoreError::LastAdminToken {
                    name: name.to_owned(),
                });
            }
        }
        sqlx::query(
            "UPDATE api_tokens SET revoked_at = strftime('%Y-%m-%dT%H:%M:%SZ', 'now') \
             WHERE name = ? AND revoked_at IS NULL",
        )
        .bind(name.to_owned())
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(())
    }

    /// The name and role of the token in force whose SHA-256 (hex) is given.
    pub async fn find_token(&self, token_sha256_hex: &str) -> StoreResult<Option<(String, Role)>> {
        let row: Option<(String, String)> = sqlx::query_as(
            "SELECT name, role FROM api_tokens WHERE token_sha256 = ? AND revoked_at IS NULL",
        )
        .bind(token_sha256_hex.to_owned())
        .fetch_optional(&self.pool)
        .await?;
        row.map(|(name, role)| Ok((name, role.parse().map_err(StoreError::Corrupt)?)))
            .transpose()
    }

    /// The tokens in force, by name.
    pub async fn list_tokens(&self) -> StoreResult<Vec<TokenInfo>> {
        let rows: Vec<(String, String, String)> = sqlx::query_as(
            "SELECT name, role, created_at FROM api_tokens WHERE revoked_at IS NULL ORDER BY name",
        )
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter()
            .map(|(name, role, created_at)| {
                Ok(TokenInfo {
                    name,
                    role: role.parse().map_err(StoreError::Corrupt)?,
                    created_at,
                })
            })
            .collect()
    }
}

/// Prefix of every token, so a leaked one is recognisable.
pub const TOKEN_PREFIX: &str = "spx_";

/// Lower-case hex SHA-256 of a token, the form stored in `api_tokens`.
pub fn token_sha256_hex(token: &str) -> String {
    let digest = Sha256::digest(token.as_bytes());
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// A fresh random token: [`TOKEN_PREFIX`] + 64 hex digits (256 bits from the OS).
pub fn generate_token() -> Result<String, getrandom::Error> {
    let mut bytes = [0u8; 32];
    getrandom::fill(&mut bytes)?;
    let hex: String = bytes.iter().map(|b| format!("{b:02x}")).collect();
    Ok(format!("{TOKEN_PREFIX}{hex}"))
}

/// Creates a token called `name` with `role`; returns the secret (shown once).
pub async fn create_token(
    store: &Store,
    name: &str,
    role: Role,
) -> StoreResult<Result<String, String>> {
    if !valid_token_name(name) {
        return Ok(Err(format!(
            "invalid token name '{}': use 1–64 letters, digits, '-', '_' or '.', not starting with '.' (pattern {TOKEN_NAME_PATTERN})",
            crate::domain::shown(name)
        )));
    }
    let token = match generate_token() {
        Ok(t) => t,
        Err(e) => return Ok(Err(format!("no randomness from the OS: {e}"))),
    };
    store
        .create_token(name, role, &token_sha256_hex(&token))
        .await?;
    Ok(Ok(token))
}

/// The token names accepted (the OpenAPI schema states the same pattern): a dot may
/// stand inside a name (`ops.night`) but not first, so that a name is never `.` or `..`,
/// which clients resolve away as a segment of `DELETE /tokens/{name}`.
pub const TOKEN_NAME_PATTERN: &str = "^[A-Za-z0-9_-][A-Za-z0-9._-]{0,63}$";

/// Whether `name` matches [`TOKEN_NAME_PATTERN`].
pub fn valid_token_name(name: &str) -> bool {
    (1..=64).contains(&name.len())
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
}
