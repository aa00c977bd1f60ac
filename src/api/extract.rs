//! Request extractors whose rejections are [`ApiError`]s (JSON bodies, query strings,
//! path segments), so every failure speaks the API's error format.

use std::collections::HashMap;
use std::sync::Arc;

use axum::body::Bytes;
use axum::extract::rejection::{BytesRejection, PathRejection};
use axum::extract::{FromRequest, FromRequestParts, MatchedPath, Request, State};
use axum::http::request::Parts;
use axum::http::{Method, StatusCode, Uri, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use serde::de::DeserializeOwned;
use utoipa::openapi::RefOr;
use utoipa::openapi::path::{Parameter, ParameterIn};

use super::AppState;
use super::error::{ApiError, shown_key};

/// The media type of a request body, as far as the API cares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodyKind {
    /// `application/json` (or `application/*+json`).
    Json,
    /// `text/csv`.
    Csv,
}

/// The request's `Content-Type`: its media type (lower case, without parameters) and its
/// `charset` parameter (lower case, unquoted), when it declares one; `None` when absent
/// or not text.
pub fn content_type(headers: &axum::http::HeaderMap) -> Option<(String, Option<String>)> {
    let value = headers.get(header::CONTENT_TYPE)?.to_str().ok()?;
    let mut parts = value.split(';');
    let essence = parts.next()?.trim().to_ascii_lowercase();
    let charset = parts.find_map(|param| {
        let (name, value) = param.split_once('=')?;
        name.trim()
            .eq_ignore_ascii_case("charset")
            .then(|| value.trim().trim_matches('"').to_ascii_lowercase())
    });
    Some((essence, charset))
}

/// Classifies the request's `Content-Type`; `None` when absent or unsupported.
pub fn body_kind(headers: &axum::http::HeaderMap) -> Option<BodyKind> {
    let (essence, _) = content_type(headers)?;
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

pub use crate::input::json::row_from_value;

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

/// A query string; a malformed one is 400 `invalid_query` naming the parameter (`field`)
/// and what is wrong with its value.
#[derive(Debug)]
pub struct ApiQuery<T>(pub T);

impl<T: DeserializeOwned + Send> FromRequestParts<AppState> for ApiQuery<T> {
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut Parts,
        _state: &AppState,
    ) -> Result<Self, Self::Rejection> {
        parse_query(parts.uri.query().unwrap_or_default()).map(ApiQuery)
    }
}

/// Reads a query string into `T` (form encoding, as axum's `Query`), naming the parameter
/// whose value does not fit.
pub fn parse_query<T: DeserializeOwned>(query: &str) -> Result<T, ApiError> {
    let de = serde_urlencoded::Deserializer::new(form_urlencoded::parse(query.as_bytes()));
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        if path == "." {
            // A duplicated or missing parameter is reported at the top of the query; its
            // message names it.
            let field = named_in_message(&inner.to_string()).unwrap_or_else(|| "query".to_owned());
            ApiError::bad_request("invalid_query", format!("query string: {inner}"))
                .with_field(field)
        } else {
            let field = shown_key(&path);
            ApiError::bad_request(
                "invalid_query",
                format!("query parameter `{field}`: {inner}"),
            )
            .with_field(field)
        }
    })
}

/// The parameter a query error at the top of the query names: serde's "duplicate field
/// `from`", "missing field `mode`".
fn named_in_message(message: &str) -> Option<String> {
    ["duplicate field `", "missing field `"]
        .iter()
        .find_map(|lead| {
            let rest = &message[message.find(lead)? + lead.len()..];
            Some(rest[..rest.find('`')?].to_owned())
        })
}

/// Path parameters; a malformed one is 400 `invalid_path` naming it (`field`).
#[derive(Debug)]
pub struct ApiPath<T>(pub T);

impl<T: DeserializeOwned + Send> FromRequestParts<AppState> for ApiPath<T> {
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut Parts,
        state: &AppState,
    ) -> Result<Self, Self::Rejection> {
        let template = parts
            .extensions
            .get::<MatchedPath>()
            .map(|m| m.as_str().to_owned());
        axum::extract::Path::<T>::from_request_parts(parts, state)
            .await
            .map(|p| ApiPath(p.0))
            .map_err(|e: PathRejection| path_error(&e, template.as_deref()))
    }
}

/// The names of the parameters of a path template (`/api/v1/runs/{id}` → `id`), in order.
fn template_parameters(template: &str) -> Vec<&str> {
    template
        .split('/')
        .filter_map(|seg| seg.strip_prefix('{')?.strip_suffix('}'))
        .map(|name| name.trim_start_matches('*'))
        .collect()
}

/// A path rejection as the API's 400, naming the parameter when it is known: by its key,
/// by its index in `template`, or the template's only parameter.
fn path_error(rejection: &PathRejection, template: Option<&str>) -> ApiError {
    use axum::extract::path::ErrorKind;
    let error = ApiError::bad_request("invalid_path", rejection.body_text());
    let PathRejection::FailedToDeserializePathParams(inner) = rejection else {
        return error;
    };
    let names = template.map(template_parameters).unwrap_or_default();
    let field = match inner.kind() {
        ErrorKind::ParseErrorAtKey { key, .. }
        | ErrorKind::InvalidUtf8InPathParam { key }
        | ErrorKind::DeserializeError { key, .. } => Some(key.clone()),
        ErrorKind::ParseErrorAtIndex { index, .. } => names.get(*index).map(|n| (*n).to_owned()),
        ErrorKind::ParseError { .. } if names.len() == 1 => Some(names[0].to_owned()),
        _ => None,
    };
    match field {
        Some(f) => error.with_field(f),
        None => error,
    }
}

/// Where the API's operations live; the probes outside it (`/health`, `/metrics`) take
/// no query parameters but ignore any, so that a monitor's cache-buster cannot make a
/// healthy server look down.
pub const API_PREFIX: &str = "/api/v1/";

/// The query parameters that each operation of the OpenAPI document under [`API_PREFIX`]
/// declares, by method and path template (`/api/v1/satellites/{name}/records`): the one list of what an
/// operation takes, so that a parameter the document does not name is refused instead of
/// being ignored (`?lead=3` on an operation that takes no lead would otherwise answer as
/// if it had been honoured).
#[derive(Debug, Default)]
pub struct DeclaredQueries {
    by_operation: HashMap<(Method, String), Vec<String>>,
}

impl DeclaredQueries {
    /// Reads every operation's query parameters (its own and its path item's) from `doc`.
    pub fn from_openapi(doc: &utoipa::openapi::OpenApi) -> DeclaredQueries {
        fn query_names(params: Option<&Vec<RefOr<Parameter>>>) -> impl Iterator<Item = String> {
            params.into_iter().flatten().filter_map(|p| match p {
                RefOr::T(p) if p.parameter_in == ParameterIn::Query => Some(p.name.clone()),
                _ => None,
            })
        }
        let mut by_operation = HashMap::new();
        for (path, item) in doc
            .paths
            .paths
            .iter()
            .filter(|(p, _)| p.starts_with(API_PREFIX))
        {
            let operations = [
                (Method::GET, &item.get),
                (Method::PUT, &item.put),
                (Method::POST, &item.post),
                (Method::DELETE, &item.delete),
                (Method::PATCH, &item.patch),
                (Method::OPTIONS, &item.options),
                (Method::HEAD, &item.head),
            ];
            for (method, op) in operations {
                let Some(op) = op else { continue };
                let mut names: Vec<String> = query_names(item.parameters.as_ref())
                    .chain(query_names(op.parameters.as_ref()))
                    .collect();
                names.sort();
                names.dedup();
                by_operation.insert((method, path.clone()), names);
            }
        }
        DeclaredQueries { by_operation }
    }

    /// The query parameters of the operation `method path`; `None` when the document has
    /// no such operation under [`API_PREFIX`] (the probes, the docs page, the dashboard's
    /// files). A HEAD request is its GET's.
    pub fn of(&self, method: &Method, path: &str) -> Option<&[String]> {
        let method = if method == Method::HEAD
            && !self
                .by_operation
                .contains_key(&(Method::HEAD, path.to_owned()))
        {
            &Method::GET
        } else {
            method
        };
        self.by_operation
            .get(&(method.clone(), path.to_owned()))
            .map(Vec::as_slice)
    }

    /// The first parameter of `uri`'s query string (form-encoded names, compared decoded)
    /// that the operation does not declare, with the error that refuses it: 400
    /// `invalid_query` naming the parameter and listing the declared ones.
    pub fn refusal(&self, method: &Method, path: &str, uri: &Uri) -> Option<ApiError> {
        let declared = self.of(method, path)?;
        let (unknown, _) = form_urlencoded::parse(uri.query()?.as_bytes())
            .find(|(k, _)| !declared.iter().any(|d| d == k))?;
        let takes = if declared.is_empty() {
            "this operation takes no query parameters".to_owned()
        } else {
            format!("this operation takes: {}", declared.join(", "))
        };
        Some(
            ApiError::bad_request(
                "invalid_query",
                format!("unknown query parameter `{}`; {takes}", shown_key(&unknown)),
            )
            .with_field(shown_key(&unknown)),
        )
    }
}

/// Middleware (a route layer, so that the matched path template is known): refuses a
/// request whose query string holds a parameter its operation does not declare
/// ([`DeclaredQueries::refusal`]).
pub async fn refuse_undeclared_query(
    State(declared): State<Arc<DeclaredQueries>>,
    req: Request,
    next: Next,
) -> Response {
    let refusal = match (req.uri().query(), req.extensions().get::<MatchedPath>()) {
        (Some(query), Some(path)) if !query.is_empty() => {
            declared.refusal(req.method(), path.as_str(), req.uri())
        }
        _ => None,
    };
    match refusal {
        Some(err) => err.into_response(),
        None => next.run(req).await,
    }
}

#[cfg(test)]
mod declared_queries_tests {
    use super::*;

    #[test]
    fn a_query_error_at_its_top_names_the_parameter() {
        #[derive(Debug, serde::Deserialize)]
        #[allow(dead_code)]
        struct Range {
            from: Option<String>,
            mode: String,
        }
        let field = |q: &str| parse_query::<Range>(q).unwrap_err().detail.field;
        assert_eq!(field("mode=a&from=x&from=y").as_deref(), Some("from"));
        assert_eq!(field("from=x").as_deref(), Some("mode"));
    }

    #[test]
    fn a_path_template_names_its_parameters_in_order() {
        assert_eq!(template_parameters("/api/v1/runs/{id}"), ["id"]);
        assert_eq!(
            template_parameters("/api/v1/satellites/{name}/records/{date}"),
            ["name", "date"]
        );
        assert_eq!(template_parameters("/api/v1/{*rest}"), ["rest"]);
        assert!(template_parameters("/health").is_empty());
    }

    #[test]
    fn the_document_declares_each_operations_query_parameters() {
        let declared = DeclaredQueries::from_openapi(&crate::api::openapi());
        let records = "/api/v1/satellites/{name}/records";
        assert_eq!(
            declared.of(&Method::GET, records),
            Some(&["from".to_owned(), "to".to_owned()][..])
        );
        assert_eq!(
            declared.of(&Method::HEAD, records),
            declared.of(&Method::GET, records)
        );
        assert_eq!(
            declared.of(&Method::GET, "/api/v1/satellites"),
            Some(&[][..])
        );
        assert_eq!(
            declared.of(&Method::GET, "/health"),
            None,
            "a probe is not refused"
        );
        assert_eq!(declared.of(&Method::GET, "/api/v1/no/such/operation"), None);
    }

    #[test]
    fn only_an_undeclared_parameter_is_refused() {
        let declared = DeclaredQueries::from_openapi(&crate::api::openapi());
        let records = "/api/v1/satellites/{name}/records";
        let uri = |q: &str| format!("{records}?{q}").parse::<Uri>().unwrap();
        assert!(
            declared
                .refusal(&Method::GET, records, &uri("from=1993-08-05&to=1993-08-06"))
                .is_none()
        );
        let err = declared
            .refusal(&Method::GET, records, &uri("from=1993-08-05&lead=3"))
            .expect("lead is refused");
        assert_eq!(err.status, StatusCode::BAD_REQUEST);
        assert_eq!(err.detail.field.as_deref(), Some("lead"));
        assert!(
            err.detail.message.contains("takes: from, to"),
            "{}",
            err.detail.message
        );
        // Percent-encoded names are compared decoded.
        assert!(
            declared
                .refusal(&Method::GET, records, &uri("%66rom=1993-08-05"))
                .is_none()
        );
    }
}
