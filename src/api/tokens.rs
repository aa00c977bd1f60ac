//! `/api/v1/tokens`: list, create and revoke API tokens (admin). The secret of a new
//! token is in the creation response only; the database keeps its SHA-256.

use axum::Json;
use axum::extract::State;
use axum::http::{StatusCode, header};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::AppState;
use super::auth::{AdminAuth, create_token};
use super::error::{ApiError, ApiResult, ErrorBody};
use super::extract::{ApiJson, ApiPath};
use crate::store::{LastAdmin, Role, TokenInfo};

/// A token as listed.
#[derive(Debug, Serialize, ToSchema)]
pub struct TokenDto {
    /// Unique name.
    pub name: String,
    /// `operator` or `admin`.
    #[schema(example = "operator")]
    pub role: Role,
    /// When it was created (UTC).
    pub created_at: String,
}

impl From<TokenInfo> for TokenDto {
    fn from(t: TokenInfo) -> Self {
        TokenDto {
            name: t.name,
            role: t.role,
            created_at: t.created_at,
        }
    }
}

/// Body of `POST /tokens`.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CreateTokenRequest {
    /// Unique name: 1–64 letters, digits, '-', '_' or '.', not starting with '.'.
    #[schema(pattern = "^[A-Za-z0-9_-][A-Za-z0-9._-]{0,63}$")]
    pub name: String,
    /// `operator` or `admin`.
    #[schema(example = "operator")]
    pub role: Role,
}

/// A newly created token: `token` is shown this once.
#[derive(Debug, Serialize, ToSchema)]
pub struct CreatedToken {
    /// Unique name.
    pub name: String,
    /// Role.
    pub role: Role,
    /// The secret, for `Authorization: Bearer <token>`.
    pub token: String,
}

/// The tokens in force (admin).
#[utoipa::path(get, path = "/api/v1/tokens", tag = "tokens", security(("bearer" = [])),
    responses((status = 200, body = Vec<TokenDto>), (status = 401, body = ErrorBody), (status = 403, body = ErrorBody)))]
pub async fn list_tokens(
    State(state): State<AppState>,
    _admin: AdminAuth,
) -> ApiResult<Json<Vec<TokenDto>>> {
    Ok(Json(
        state
            .store
            .list_tokens()
            .await?
            .into_iter()
            .map(TokenDto::from)
            .collect(),
    ))
}

/// Creates a token (admin); the response holds its secret, shown once.
#[utoipa::path(post, path = "/api/v1/tokens", tag = "tokens", request_body = CreateTokenRequest,
    security(("bearer" = [])),
    responses((status = 201, description = "The token, with its secret (shown once; `Cache-Control: no-store`, so that no cache keeps it)", body = CreatedToken,
            headers(("Cache-Control" = String, description = "`no-store`"))),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody),
        (status = 409, body = ErrorBody), (status = 422, body = ErrorBody)))]
pub async fn post_token(
    State(state): State<AppState>,
    _admin: AdminAuth,
    ApiJson(body): ApiJson<CreateTokenRequest>,
) -> ApiResult<(
    StatusCode,
    [(header::HeaderName, &'static str); 1],
    Json<CreatedToken>,
)> {
    match create_token(&state.store, &body.name, body.role).await? {
        Ok(token) => Ok((
            StatusCode::CREATED,
            [(header::CACHE_CONTROL, "no-store")],
            Json(CreatedToken {
                name: body.name,
                role: body.role,
                token,
            }),
        )),
        Err(message) => Err(ApiError::invalid_field("name", message)),
    }
}

/// Revokes a token (admin).
#[utoipa::path(delete, path = "/api/v1/tokens/{name}", tag = "tokens",
    params(("name" = String, Path, description = "Token name")), security(("bearer" = [])),
    responses((status = 204, description = "Revoked"), (status = 401, body = ErrorBody),
        (status = 403, body = ErrorBody), (status = 404, body = ErrorBody),
        (status = 409, description = "The last admin token in force (`last_admin_token`): create another admin token first", body = ErrorBody)))]
pub async fn delete_token(
    State(state): State<AppState>,
    _admin: AdminAuth,
    ApiPath(name): ApiPath<String>,
) -> ApiResult<StatusCode> {
    state.store.revoke_token(&name, LastAdmin::Keep).await?;
    Ok(StatusCode::NO_CONTENT)
}
