//! Request extractors whose rejections are [`ApiError`]s (JSON bodies, query strings,
//! path segments), so every failure speaks the API's error format.

use axum::body::Bytes;
use axum::extract::rejection::{BytesRejection, PathRejection, QueryRejection};
use axum::extract::{FromRequest, FromRequestParts, Request};
use axum::http::request::Parts;
use axum::http::{StatusCode, header};
use serde::de::DeserializeOwned;

use super::AppState;
use super::error::ApiError;

/// The media type of a request body, as far as the API cares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodyKind {
    /// `application/json` (or `application/*+json`).
    Json,
    /// `text/csv`.
    Csv,
}

/// Classifies the request's `Content-Type`; `None` when absent or unsupported.
pub fn body_kind(headers: &axum::http::HeaderMap) -> Option<BodyKind> {
    let value = headers.get(header::CONTENT_TYPE)?.to_str().ok()?;
    let essence = value.split(';').next()?.trim().to_ascii_lowercase();
    if essence == "application/json"
        || (essence.starts_with("application/") && essence.ends_with("+json"))
    {
        Some(BodyKind::Json)
    } else if essence == "text/csv" {
        Some(BodyKind::Csv)
    } else {
        None
    }
}

/// Maps a body-buffering failure: over the limit → 413, anything else → 400.
pub fn bytes_rejection(rejection: BytesRejection, limit_bytes: usize) -> ApiError {
    if rejection.status() == StatusCode::PAYLOAD_TOO_LARGE {
        ApiError::payload_too_large(limit_bytes)
    } else {
        ApiError::bad_request("bad_body", "the request body could not be read")
    }
}

/// Parses JSON, naming the failing field: syntax errors → 400 `invalid_json`; duplicate
/// keys, wrong types, missing or unknown fields, over-long fixed arrays → 422 with `field`
/// set (the strict JSON of [`crate::input::json`]).
pub fn parse_json<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    crate::input::json::parse_json(bytes).map_err(ApiError::from)
}

/// What a JSON value is, in an error message.
fn json_kind(v: &serde_json::Value) -> &'static str {
    match v {
        serde_json::Value::Null => "null",
        serde_json::Value::Bool(_) => "a boolean",
        serde_json::Value::Number(_) => "a number",
        serde_json::Value::String(_) => "a string",
        serde_json::Value::Array(_) => "an array",
        serde_json::Value::Object(_) => "an object",
    }
}

/// The first place in a row where an object is required but something else is given:
/// the row itself when it is not an object, else the first field (dotted path) holding
/// an array. serde's derived `Deserialize` of a struct also takes a JSON array (the
/// fields by position), so `["1993-07-24", 280.0, …]` would otherwise be read as a record;
/// the rows read here (records, space-weather days) have no array-valued field.
fn not_an_object(value: &serde_json::Value) -> Option<(String, String)> {
    fn inside(
        map: &serde_json::Map<String, serde_json::Value>,
        prefix: &str,
    ) -> Option<(String, String)> {
        for (k, v) in map {
            let path = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                serde_json::Value::Array(_) => {
                    return Some((
                        path,
                        "expected an object or a single value, found an array".into(),
                    ));
                }
                serde_json::Value::Object(inner) => {
                    if let Some(found) = inside(inner, &path) {
                        return Some(found);
                    }
                }
                _ => {}
            }
        }
        None
    }
    match value {
        serde_json::Value::Object(map) => inside(map, ""),
        other => Some((
            "body".into(),
            format!(
                "expected an object (named fields), found {}",
                json_kind(other)
            ),
        )),
    }
}

/// Deserializes one row of a JSON array of row objects (records, space-weather days):
/// a row that is not a JSON object, or holds an array, is refused naming where
/// ([`not_an_object`]); otherwise as [`from_value`].
pub fn row_from_value<T: DeserializeOwned>(
    value: serde_json::Value,
) -> Result<T, (Option<String>, String)> {
    if let Some((field, message)) = not_an_object(&value) {
        return Err((Some(field), message));
    }
    from_value(value)
}

/// A JSON body that must be one object (every [`ApiJson`] body and the nightly request
/// are structs): a body that is an array is refused (422 naming `body`) rather than read
/// as the fields in order.
pub fn refuse_array_body(bytes: &[u8]) -> Result<(), ApiError> {
    if bytes.iter().find(|b| !b.is_ascii_whitespace()) == Some(&b'[') {
        return Err(ApiError::invalid_field(
            "body",
            "expected an object (named fields), found an array",
        ));
    }
    Ok(())
}

/// Deserializes an already-parsed JSON value, naming the failing field.
pub fn from_value<T: DeserializeOwned>(
    value: serde_json::Value,
) -> Result<T, (Option<String>, String)> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let (field, message) =
            super::validate::describe_data_error(&path, &e.into_inner().to_string());
        (Some(field), message)
    })
}

/// A JSON request body (`Content-Type: application/json` required, else 415).
#[derive(Debug)]
pub struct ApiJson<T>(pub T);

impl<T: DeserializeOwned> FromRequest<AppState> for ApiJson<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &AppState) -> Result<Self, Self::Rejection> {
        if body_kind(req.headers()) != Some(BodyKind::Json) {
            return Err(ApiError::unsupported_media_type(
                "expected Content-Type: application/json",
            ));
        }
        let bytes = Bytes::from_request(req, state)
            .await
            .map_err(|r| bytes_rejection(r, state.settings.body_limit_bytes))?;
        refuse_array_body(&bytes)?;
        parse_json(&bytes).map(ApiJson)
    }
}

/// A query string; a malformed one is 400 naming the parameter when serde says which.
#[derive(Debug)]
pub struct ApiQuery<T>(pub T);

impl<T: DeserializeOwned + Send> FromRequestParts<AppState> for ApiQuery<T> {
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut Parts,
        state: &AppState,
    ) -> Result<Self, Self::Rejection> {
        axum::extract::Query::<T>::from_request_parts(parts, state)
            .await
            .map(|q| ApiQuery(q.0))
            .map_err(|e: QueryRejection| ApiError::bad_request("invalid_query", e.body_text()))
    }
}

/// Path parameters; a malformed one is 400.
#[derive(Debug)]
pub struct ApiPath<T>(pub T);

impl<T: DeserializeOwned + Send> FromRequestParts<AppState> for ApiPath<T> {
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut Parts,
        state: &AppState,
    ) -> Result<Self, Self::Rejection> {
        axum::extract::Path::<T>::from_request_parts(parts, state)
            .await
            .map(|p| ApiPath(p.0))
            .map_err(|e: PathRejection| ApiError::bad_request("invalid_path", e.body_text()))
    }
}
