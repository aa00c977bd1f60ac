//! The `api_tokens` table: the writers' tokens (their SHA-256 only) and roles.

use std::str::FromStr;

use serde::{Deserialize, Serialize};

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

impl Store {
    /// Stores a new token's SHA-256 (hex) under `name`; [`StoreError::Conflict`] when a
    /// token in force already has that name.
    pub async fn create_token(
        &self,
        name: &str,
        role: Role,
        token_sha256_hex: &str,
    ) -> StoreResult<()> {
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

    /// Revokes the token in force called `name`.
    pub async fn revoke_token(&self, name: &str) -> StoreResult<()> {
        let result = sqlx::query(
            "UPDATE api_tokens SET revoked_at = strftime('%Y-%m-%dT%H:%M:%SZ', 'now') \
             WHERE name = ? AND revoked_at IS NULL",
        )
        .bind(name.to_owned())
        .execute(&self.pool)
        .await?;
        if result.rows_affected() == 0 {
            return Err(StoreError::NotFound {
                entity: "token",
                key: name.to_owned(),
            });
        }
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
