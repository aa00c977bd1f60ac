//! Bearer-token authentication for writes.
//!
//! Reads are open. A write handler takes [`OperatorAuth`] (records, runs, simulations) or
//! [`AdminAuth`] (satellites, tokens) as an argument; the extractor reads
//! `Authorization: Bearer <token>`, hashes the token with SHA-256 and looks the hash up
//! among the tokens in force. No or a malformed header, or an unknown or revoked token →
//! 401; a valid token with too small a role → 403. Tokens are only ever stored hashed.

use axum::extract::FromRequestParts;
use axum::http::header;
use axum::http::request::Parts;

use super::AppState;
use super::error::ApiError;
use crate::store::Role;

pub use crate::store::tokens::{
    TOKEN_NAME_PATTERN, TOKEN_PREFIX, create_token, generate_token, token_sha256_hex,
    valid_token_name,
};

/// Who made an authenticated request.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Caller {
    /// The token's name.
    pub name: String,
    /// The token's role.
    pub role: Role,
}

/// A caller allowed to write records and start runs (operator or admin).
#[derive(Debug, Clone)]
pub struct OperatorAuth(pub Caller);

/// A caller allowed to manage satellites and tokens (admin).
#[derive(Debug, Clone)]
pub struct AdminAuth(pub Caller);

async fn authenticate(parts: &Parts, state: &AppState) -> Result<Caller, ApiError> {
    let value = parts.headers.get(header::AUTHORIZATION).ok_or_else(|| {
        ApiError::unauthorized("this request needs an Authorization: Bearer <token> header")
    })?;
    let value = value
        .to_str()
        .map_err(|_| ApiError::unauthorized("malformed Authorization header"))?;
    let (scheme, token) = value.split_once(' ').ok_or_else(|| {
        ApiError::unauthorized("malformed Authorization header: expected 'Bearer <token>'")
    })?;
    if !scheme.eq_ignore_ascii_case("bearer") || token.trim().is_empty() {
        return Err(ApiError::unauthorized(
            "malformed Authorization header: expected 'Bearer <token>'",
        ));
    }
    let hash = token_sha256_hex(token.trim());
    match state.store.find_token(&hash).await? {
        Some((name, role)) => {
            // Who wrote: the token's name (never the token) on the request's log lines.
            tracing::Span::current().record("token", tracing::field::display(&name));
            Ok(Caller { name, role })
        }
        None => Err(ApiError::unauthorized("invalid or revoked token")),
    }
}

/// The caller of an open read: `None` without an `Authorization` header, else the
/// token's caller (an invalid or revoked token is a 401, as for a write). Long work an
/// open read starts is bounded apart when there is no caller
/// ([`super::work_jobs::Lane::Tokenless`]).
#[derive(Debug, Clone)]
pub struct OptionalCaller(pub Option<Caller>);

impl FromRequestParts<AppState> for OptionalCaller {
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut Parts,
        state: &AppState,
    ) -> Result<Self, Self::Rejection> {
        if parts.headers.get(header::AUTHORIZATION).is_none() {
            return Ok(OptionalCaller(None));
        }
        authenticate(parts, state)
            .await
            .map(|c| OptionalCaller(Some(c)))
    }
}

impl FromRequestParts<AppState> for OperatorAuth {
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut Parts,
        state: &AppState,
    ) -> Result<Self, Self::Rejection> {
        // Both roles may do what an operator does.
        authenticate(parts, state).await.map(OperatorAuth)
    }
}

impl FromRequestParts<AppState> for AdminAuth {
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut Parts,
        state: &AppState,
    ) -> Result<Self, Self::Rejection> {
        let caller = authenticate(parts, state).await?;
        if caller.role != Role::Admin {
            return Err(ApiError::forbidden(format!(
                "token '{}' has role {}; this request needs admin",
                caller.name,
                caller.role.as_str()
            )));
        }
        Ok(AdminAuth(caller))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// SHA-256 of "abc" (FIPS 180-2, appendix B.1).
    #[test]
    fn sha256_hex_matches_fips_180_2_example() {
        assert_eq!(
            token_sha256_hex("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn generated_tokens_are_prefixed_distinct_and_64_hex_digits() {
        let a = generate_token().unwrap();
        let b = generate_token().unwrap();
        assert_ne!(a, b);
        let hex = a.strip_prefix(TOKEN_PREFIX).unwrap();
        assert_eq!(hex.len(), 64);
        assert!(hex.chars().all(|c| c.is_ascii_hexdigit()));
    }

    #[test]
    fn token_names_are_restricted() {
        assert!(valid_token_name("ops-1.night_shift"));
        assert!(!valid_token_name(""));
        assert!(!valid_token_name("."));
        assert!(!valid_token_name(".."));
        assert!(!valid_token_name(".hidden"));
        assert!(valid_token_name("a..b"));
        assert!(!valid_token_name("a b"));
        assert!(!valid_token_name(&"x".repeat(65)));
    }
}
