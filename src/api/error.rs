//! The one error type of the HTTP API and its JSON form.
//!
//! Every error response is `{"error": {"code", "message", "field", "row", "details"}}`:
//! `code` is a stable machine-readable word, `message` a sentence for people, `field`
//! and `row` locate the first offending value (`row` is 1-based: the first record of an
//! import is row 1, for CSV the header does not count), and `details` lists every
//! offending value of a bulk request. 5xx bodies stay generic; the cause is logged.

use axum::Json;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

use crate::store::StoreError;

/// One offending value of a request (the one type of [`crate::input`]).
pub use crate::input::FieldError;

/// The body of every error response.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ErrorBody {
    /// The error.
    pub error: ErrorDetail,
}

/// The error inside an error body (`{"error": {...}}`).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ErrorDetail {
    /// Stable machine-readable code, e.g. `validation_failed`, `not_found`, `conflict`.
    pub code: &'static str,
    /// Human-readable explanation.
    pub message: String,
    /// The first offending field, when there is one.
    pub field: Option<String>,
    /// The first offending 1-based row, when there is one.
    pub row: Option<u64>,
    /// The offending values (bulk requests list their bad rows here, the first 100 of
    /// them; `super::validate::MAX_ERROR_DETAILS`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub details: Vec<FieldError>,
    /// How many offending values there were in all (present when `details` was cut).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub total_errors: Option<u32>,
}

/// An API error: status, code and the JSON body.
#[derive(Debug, Clone)]
pub struct ApiError {
    /// HTTP status.
    pub status: StatusCode,
    /// The error.
    pub detail: ErrorDetail,
}

impl ApiError {
    /// An error with a status, code and message.
    pub fn new(status: StatusCode, code: &'static str, message: impl Into<String>) -> Self {
        ApiError {
            status,
            detail: ErrorDetail {
                code,
                message: message.into(),
                field: None,
                row: None,
                details: Vec::new(),
                total_errors: None,
            },
        }
    }

    /// Names the field at fault.
    pub fn with_field(mut self, field: impl Into<String>) -> Self {
        self.detail.field = Some(field.into());
        self
    }

    /// 400: a malformed request (query string, path, syntax).
    pub fn bad_request(code: &'static str, message: impl Into<String>) -> Self {
        Self::new(StatusCode::BAD_REQUEST, code, message)
    }

    /// 422 for one field.
    pub fn invalid_field(field: impl Into<String>, message: impl Into<String>) -> Self {
        let field = field.into();
        let message = message.into();
        Self::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "validation_failed",
            format!("{field}: {message}"),
        )
        .with_field(field)
    }

    /// 422 listing the offending values (at most
    /// [`super::validate::MAX_ERROR_DETAILS`], with `total_errors` when there were more);
    /// `field` and `row` are those of the first.
    pub fn validation(mut errors: Vec<FieldError>) -> Self {
        let first = errors.first().cloned();
        let rows: std::collections::BTreeSet<u64> = errors.iter().filter_map(|e| e.row).collect();
        let message = match (&first, rows.len()) {
            (Some(f), 0) => f.message.clone(),
            (_, n) => {
                let list: Vec<String> = rows.iter().take(20).map(u64::to_string).collect();
                let more = if n > 20 { ", …" } else { "" };
                format!(
                    "{} invalid value(s) in {n} row(s) ({}{more}); nothing was written",
                    errors.len(),
                    list.join(", ")
                )
            }
        };
        let total = super::validate::cap_details(&mut errors);
        ApiError {
            status: StatusCode::UNPROCESSABLE_ENTITY,
            detail: ErrorDetail {
                code: "validation_failed",
                message,
                field: first.as_ref().and_then(|f| f.field.clone()),
                row: first.as_ref().and_then(|f| f.row),
                details: errors,
                total_errors: (total > super::validate::MAX_ERROR_DETAILS)
                    .then_some(u32::try_from(total).unwrap_or(u32::MAX)),
            },
        }
    }

    /// 404.
    pub fn not_found(message: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, "not_found", message)
    }

    /// 401 (with `WWW-Authenticate: Bearer` added when rendered).
    pub fn unauthorized(message: impl Into<String>) -> Self {
        Self::new(StatusCode::UNAUTHORIZED, "unauthorized", message)
    }

    /// 403.
    pub fn forbidden(message: impl Into<String>) -> Self {
        Self::new(StatusCode::FORBIDDEN, "forbidden", message)
    }

    /// 412 naming the precondition's header.
    pub fn precondition_failed(header: &str, message: impl Into<String>) -> Self {
        Self::new(
            StatusCode::PRECONDITION_FAILED,
            "precondition_failed",
            message,
        )
        .with_field(header)
    }

    /// 413.
    pub fn payload_too_large(limit_bytes: usize) -> Self {
        Self::new(
            StatusCode::PAYLOAD_TOO_LARGE,
            "payload_too_large",
            format!("request body exceeds the limit of {limit_bytes} bytes"),
        )
    }

    /// 415, naming `Content-Type` as the field (a refusal of another header names it
    /// with [`ApiError::with_field`]).
    pub fn unsupported_media_type(message: impl Into<String>) -> Self {
        Self::new(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "unsupported_media_type",
            message,
        )
        .with_field("Content-Type")
    }

    /// 503: the database's single writer stayed busy past the store's busy timeout; the
    /// response carries `Retry-After: ` [`RETRY_AFTER_S`]. Nothing was written.
    pub fn store_busy() -> Self {
        Self::new(
            StatusCode::SERVICE_UNAVAILABLE,
            STORE_BUSY,
            format!(
                "the store is busy with other writes; nothing was written, retry in {RETRY_AFTER_S} s"
            ),
        )
    }

    /// 500 with a generic message; `cause` is logged, never sent.
    pub fn internal(cause: &dyn std::fmt::Display) -> Self {
        tracing::error!(error = %cause, "internal error");
        Self::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            "internal",
            "internal server error",
        )
    }
}

/// `key` as an error message echoes it ([`crate::domain::shown`]).
pub(crate) fn shown_key(key: &str) -> String {
    crate::domain::shown(key)
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> Self {
        match e {
            StoreError::NotFound { entity, key } => {
                ApiError::not_found(format!("{entity} '{}' not found", shown_key(&key)))
            }
            StoreError::RecordsStored { clashes } => {
                // Rows are 1-based like the 422s of bad rows: the import's first record is
                // row 1 (a CSV's header and comment lines do not count).
                let row = |c: &crate::store::RecordClash| c.index as u64 + 1;
                let shown: Vec<String> = clashes
                    .iter()
                    .take(20)
                    .map(|c| format!("{} (row {})", c.date, row(c)))
                    .collect();
                let more = if clashes.len() > shown.len() {
                    ", …"
                } else {
                    ""
                };
                let mut err = ApiError::new(
                    StatusCode::CONFLICT,
                    "conflict",
                    format!(
                        "{} record(s) already stored: {}{more}; nothing was written \
                         (use ?on_conflict=replace to replace them)",
                        clashes.len(),
                        shown.join(", ")
                    ),
                )
                .with_field("date");
                err.detail.row = clashes.first().map(row);
                err.detail.details = clashes
                    .iter()
                    .take(super::validate::MAX_ERROR_DETAILS)
                    .map(|c| FieldError {
                        row: Some(row(c)),
                        field: Some("date".into()),
                        message: format!("{} already stored", c.date),
                    })
                    .collect();
                if clashes.len() > super::validate::MAX_ERROR_DETAILS {
                    err.detail.total_errors =
                        Some(u32::try_from(clashes.len()).unwrap_or(u32::MAX));
                }
                err
            }
            StoreError::Conflict { entity, key } => ApiError::new(
                StatusCode::CONFLICT,
                "conflict",
                format!("{entity} '{key}' already exists"),
            ),
            StoreError::ElementSetOfAnotherObject {
                set,
                set_norad_id,
                satellite_norad_id,
            } => {
                let mut err = ApiError::new(
                    StatusCode::UNPROCESSABLE_ENTITY,
                    "validation_failed",
                    format!(
                        "element set {set} is of NORAD id {set_norad_id}, not the satellite's \
                         {satellite_norad_id}; nothing was written"
                    ),
                )
                .with_field("norad_id");
                err.detail.row = Some(set as u64);
                err
            }
            e @ StoreError::ElementSetEpochTwice { set, .. } => {
                let mut err = ApiError::new(
                    StatusCode::UNPROCESSABLE_ENTITY,
                    "validation_failed",
                    format!("{e}; nothing was written"),
                )
                .with_field("epoch");
                err.detail.row = Some(set as u64);
                err
            }
            e @ StoreError::ElementSetsOfSeveralObjects { set, stored, .. } => {
                let mut err = ApiError::new(
                    StatusCode::UNPROCESSABLE_ENTITY,
                    "validation_failed",
                    format!(
                        "{e}; nothing was written: {}",
                        if stored {
                            "upload that object's sets only (or delete the stored sets of it first)"
                        } else {
                            "upload one object's sets, or give the satellite its norad_id"
                        }
                    ),
                )
                .with_field("norad_id");
                err.detail.row = Some(set as u64);
                err
            }
            StoreError::ElementSetOfAnotherDesignator {
                set,
                set_designator,
                satellite_designator,
            } => {
                let mut err = ApiError::new(
                    StatusCode::UNPROCESSABLE_ENTITY,
                    "validation_failed",
                    format!(
                        "element set {set} is of international designator {set_designator}, not \
                         the satellite's {satellite_designator}; nothing was written"
                    ),
                )
                .with_field("international_designator");
                err.detail.row = Some(set as u64);
                err
            }
            StoreError::NoradIdTaken { norad_id, holder } => ApiError::new(
                StatusCode::CONFLICT,
                "conflict",
                format!(
                    "NORAD id {norad_id} is already held by satellite '{}'; nothing was written",
                    shown_key(&holder)
                ),
            )
            .with_field("norad_id"),
            StoreError::InternationalDesignatorTaken { designator, holder } => ApiError::new(
                StatusCode::CONFLICT,
                "conflict",
                format!(
                    "international designator {designator} is already held by satellite '{}'; nothing was written",
                    shown_key(&holder)
                ),
            )
            .with_field("international_designator"),
            StoreError::StoredElementSetsOfAnotherObject(sets) => ApiError::new(
                StatusCode::CONFLICT,
                "conflict",
                format!(
                    "{sets}; nothing was written: delete them first \
                     (DELETE /api/v1/satellites/{{name}}/elements/{{epoch}}) or upload the \
                     satellite's own sets of the same epochs"
                ),
            )
            .with_field(sets.field),
            e @ StoreError::AlertResolved { .. } => {
                ApiError::new(StatusCode::CONFLICT, "alert_resolved", e.to_string())
            }
            e @ StoreError::LastAdminToken { .. } => {
                ApiError::new(StatusCode::CONFLICT, "last_admin_token", e.to_string())
            }
            StoreError::HasRecords { name, records } => ApiError::new(
                StatusCode::CONFLICT,
                "conflict",
                format!(
                    "satellite '{name}' still has {records} records; pass ?cascade=true to delete them too"
                ),
            ),
            StoreError::Busy(cause) => {
                tracing::warn!(cause = %cause, "store busy: answered 503");
                ApiError::store_busy()
            }
            StoreError::Invalid(message) => ApiError::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "validation_failed",
                message,
            )
            .with_field("body"),
            other => ApiError::internal(&other),
        }
    }
}

/// Code of the 503 answered when the store is busy.
pub const STORE_BUSY: &str = "store_busy";
/// Code of the 503 answered when a computation was cancelled (by a client, the request
/// time limit or a shutdown); asking again starts it anew.
pub const CANCELLED: &str = "cancelled";
/// Code of the 503 of a job that a stop of the service interrupted (its input is not
/// kept: the client submits it again).
pub const INTERRUPTED: &str = "interrupted";
/// Code of the 409 of a nightly runner job whose night ran and failed (the night, with
/// every satellite's outcome, is the stored nightly job it names).
pub const NIGHT_FAILED: &str = "night_failed";
/// Seconds a client is asked to wait (`Retry-After`) after a 503 `store_busy`,
/// `cancelled` or `interrupted`.
pub const RETRY_AFTER_S: u64 = 2;
/// Code of the 503 answered when too many long computations are queued or running.
pub const JOBS_BUSY: &str = "jobs_busy";
/// Seconds a client is asked to wait (`Retry-After`) after a 503 `jobs_busy`.
pub const JOBS_BUSY_RETRY_AFTER_S: u64 = 5;

/// Seconds a client is asked to wait (`Retry-After`) after an error of `code`; `None`
/// for an error that carries no `Retry-After`. The one rule of the header, for a live
/// error and for a work job's error replayed at its `/result`.
pub fn retry_after_s(code: &str) -> Option<u64> {
    match code {
        STORE_BUSY | CANCELLED | INTERRUPTED => Some(RETRY_AFTER_S),
        JOBS_BUSY => Some(JOBS_BUSY_RETRY_AFTER_S),
        _ => None,
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let unauthorized = self.status == StatusCode::UNAUTHORIZED;
        let retry_after = retry_after_s(self.detail.code);
        let mut response = (self.status, Json(ErrorBody { error: self.detail })).into_response();
        if let Some(wait_s) = retry_after {
            response
                .headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(wait_s));
        }
        if unauthorized {
            response
                .headers_mut()
                .insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
        }
        response
    }
}

/// Result alias of handlers.
pub type ApiResult<T> = Result<T, ApiError>;

/// A refused input in the API's words: a CSV header or JSON syntax error is 400
/// (`invalid_csv`, `invalid_json` naming `body`), a repeated JSON key 422 `duplicate_key`,
/// every other refusal 422 `validation_failed` naming the field (and row).
impl From<crate::input::InputError> for ApiError {
    fn from(e: crate::input::InputError) -> Self {
        use crate::input::InputError;
        match e {
            InputError::CsvHeader(_) => ApiError::bad_request("invalid_csv", e.to_string()),
            InputError::JsonSyntax(message) => {
                ApiError::bad_request("invalid_json", message).with_field("body")
            }
            InputError::DuplicateKey {
                row,
                field,
                message,
            } => {
                let mut err =
                    ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, "duplicate_key", message)
                        .with_field(field.clone());
                err.detail.row = row;
                err.detail.details = vec![FieldError {
                    row,
                    field: Some(field),
                    message: "appears twice in one object".into(),
                }];
                err
            }
            InputError::JsonField { field, message } => ApiError::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "validation_failed",
                message,
            )
            .with_field(field),
            InputError::JsonShape { field, message } => ApiError::invalid_field(field, message),
            InputError::Invalid(errors) => ApiError::validation(errors),
        }
    }
}

/// A refused records import: the input's refusal or the store's, each in its own words.
impl From<crate::store::RecordsImportError> for ApiError {
    fn from(e: crate::store::RecordsImportError) -> Self {
        match e {
            crate::store::RecordsImportError::Refused(e) => e.into(),
            crate::store::RecordsImportError::Store(e) => e.into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The one rule of `Retry-After`: each 503 code asks for its wait, in the header
    /// the response carries.
    #[test]
    fn every_503_code_carries_its_retry_after() {
        for (code, wait_s) in [
            (STORE_BUSY, RETRY_AFTER_S),
            (CANCELLED, RETRY_AFTER_S),
            (INTERRUPTED, RETRY_AFTER_S),
            (JOBS_BUSY, JOBS_BUSY_RETRY_AFTER_S),
        ] {
            let r = ApiError::new(StatusCode::SERVICE_UNAVAILABLE, code, "busy").into_response();
            assert_eq!(
                r.headers()[header::RETRY_AFTER],
                wait_s.to_string(),
                "{code}"
            );
        }
        let r = ApiError::not_found("x").into_response();
        assert!(r.headers().get(header::RETRY_AFTER).is_none());
    }

    #[test]
    fn a_long_key_is_echoed_shortened_with_its_length() {
        let long = "N".repeat(5000);
        let e = ApiError::from(StoreError::NotFound {
            entity: "satellite",
            key: long,
        });
        assert_eq!(e.status, StatusCode::NOT_FOUND);
        assert!(e.detail.message.len() < 120, "{}", e.detail.message);
        assert!(
            e.detail.message.contains("(5000 characters)"),
            "{}",
            e.detail.message
        );
        let e = ApiError::from(StoreError::NotFound {
            entity: "satellite",
            key: "SCD9".into(),
        });
        assert_eq!(e.detail.message, "satellite 'SCD9' not found");
    }
}
