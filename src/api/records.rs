//! `/api/v1/satellites/{name}/records`: query, bulk import (JSON array or CSV), and
//! single-record replace and delete. Writes need an operator token.

use axum::Json;
use axum::body::Bytes;
use axum::extract::{FromRequest, Request, State};
use axum::http::StatusCode;
use chrono::{NaiveDate, Utc};
use serde::Deserialize;

use super::AppState;
use super::auth::OperatorAuth;
use super::dto::{ImportResponse, RecordDto, validate_record};
use super::error::{ApiError, ApiResult, ErrorBody};
use super::extract::{ApiJson, ApiPath, ApiQuery, BodyKind, body_kind, bytes_rejection};
use crate::domain::DailyRecord;
use crate::input::{RecordsFormat, refuse_future_records};
use crate::store::OnConflict;

/// Parses a date from a path or query exactly as JSON bodies do ([`crate::domain::parse_date`]:
/// `YYYY-MM-DD`, years 1900–2100): 422 naming the parameter otherwise.
pub fn parse_date_param(field: &str, s: &str) -> Result<NaiveDate, ApiError> {
    crate::domain::parse_date(s).map_err(|e| ApiError::invalid_field(field, e.to_string()))
}

/// Checks a date range: `from <= to` and at most `max_days` long.
pub fn check_range(
    from: Option<NaiveDate>,
    to: Option<NaiveDate>,
    max_days: u32,
) -> Result<(), ApiError> {
    if let (Some(f), Some(t)) = (from, to) {
        if f > t {
            return Err(ApiError::invalid_field(
                "to",
                format!("{t} is before from = {f}"),
            ));
        }
        let days = (t - f).num_days();
        if days > i64::from(max_days) {
            return Err(ApiError::invalid_field(
                "to",
                format!("the range {f} – {t} spans {days} days; at most {max_days}"),
            ));
        }
    }
    Ok(())
}

/// Query of `GET /records`.
#[derive(Debug, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct RecordsQuery {
    /// First date (inclusive), YYYY-MM-DD.
    #[param(pattern = "^(19[0-9]{2}|20[0-9]{2}|2100)-(0[1-9]|1[0-2])-(0[1-9]|[12][0-9]|3[01])$")]
    pub from: Option<String>,
    /// Last date (inclusive), YYYY-MM-DD.
    #[param(pattern = "^(19[0-9]{2}|20[0-9]{2}|2100)-(0[1-9]|1[0-2])-(0[1-9]|[12][0-9]|3[01])$")]
    pub to: Option<String>,
}

impl RecordsQuery {
    /// The dates `from`, `to` read strictly (422 naming the parameter) and within the
    /// longest range a request may span (`--max-range-days`).
    pub fn dates(
        &self,
        max_range_days: u32,
    ) -> Result<(Option<NaiveDate>, Option<NaiveDate>), ApiError> {
        let from = self
            .from
            .as_deref()
            .map(|s| parse_date_param("from", s))
            .transpose()?;
        let to = self
            .to
            .as_deref()
            .map(|s| parse_date_param("to", s))
            .transpose()?;
        check_range(from, to, max_range_days)?;
        Ok((from, to))
    }
}

/// A satellite's records, by date, optionally within `from`–`to`.
#[utoipa::path(get, path = "/api/v1/satellites/{name}/records", tag = "records",
    params(("name" = String, Path, description = "Satellite name"), RecordsQuery),
    responses((status = 200, body = Vec<RecordDto>), (status = 400, body = ErrorBody),
        (status = 404, body = ErrorBody), (status = 422, body = ErrorBody)))]
pub async fn list_records(
    State(state): State<AppState>,
    ApiPath(name): ApiPath<String>,
    ApiQuery(q): ApiQuery<RecordsQuery>,
) -> ApiResult<Json<Vec<RecordDto>>> {
    let (from, to) = q.dates(state.settings.max_range_days)?;
    let records = state.store.list_records(&name, from, to).await?;
    Ok(Json(records.into_iter().map(RecordDto::from).collect()))
}

/// Query of `POST /records`.
#[derive(Debug, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct ImportQuery {
    /// `error` (default: an already-stored date fails the import with 409) or `replace`.
    #[param(inline)]
    pub on_conflict: Option<OnConflict>,
}

/// Imports records: a JSON array of records, or `text/csv` with a header row
/// (`date,alpha_deg,delta_deg,w_rpm` required; `sun_aspect_deg`, `attitude_manoeuvre`
/// and the six orbital elements `a_m,e,i_deg,raan_deg,argp_deg,mean_anomaly_deg`
/// optional). All or nothing: any bad row → 422 naming every bad row and field; a
/// stored date → 409 unless `on_conflict=replace`. Records whose axis or spin rate jumps
/// from a neighbour beyond the satellite's tolerances without a manoeuvre mark are
/// stored and listed in `warnings`.
#[utoipa::path(post, path = "/api/v1/satellites/{name}/records", tag = "records",
    params(("name" = String, Path, description = "Satellite name"), ImportQuery),
    request_body(content(
        (Vec<RecordDto> = "application/json"),
        (String = "text/csv", example = "date,alpha_deg,delta_deg,w_rpm,sun_aspect_deg\n1993-07-24,289.46,-80.22,35.1,\n"))),
    security(("bearer" = [])),
    responses(
        (status = 201, body = ImportResponse),
        (status = 400, body = ErrorBody), (status = 401, body = ErrorBody), (status = 403, body = ErrorBody),
        (status = 404, body = ErrorBody), (status = 409, body = ErrorBody), (status = 413, body = ErrorBody),
        (status = 415, body = ErrorBody), (status = 422, body = ErrorBody)))]
pub async fn import_records(
    State(state): State<AppState>,
    OperatorAuth(caller): OperatorAuth,
    ApiPath(name): ApiPath<String>,
    ApiQuery(q): ApiQuery<ImportQuery>,
    req: Request,
) -> ApiResult<(StatusCode, Json<ImportResponse>)> {
    let kind = body_kind(req.headers()).ok_or_else(|| {
        ApiError::unsupported_media_type("expected Content-Type: application/json or text/csv")
    })?;
    let bytes = Bytes::from_request(req, &state)
        .await
        .map_err(|r| bytes_rejection(r, state.settings.body_limit_bytes))?;
    // Unknown satellite → 404 before looking at the rows.
    state.store.get_satellite(&name).await?;
    let format = match kind {
        BodyKind::Json => RecordsFormat::Json,
        BodyKind::Csv => RecordsFormat::Csv,
    };
    let records: Vec<DailyRecord> = format.read(&bytes)?;
    let imported = state
        .store
        .import_checked_records(
            &name,
            &records,
            &format!("api:{}", caller.name),
            q.on_conflict.unwrap_or_default(),
            Utc::now().date_naive(),
        )
        .await?;
    Ok((
        StatusCode::CREATED,
        Json(ImportResponse::new(name, imported)),
    ))
}

/// One record.
#[utoipa::path(get, path = "/api/v1/satellites/{name}/records/{date}", tag = "records",
    params(("name" = String, Path, description = "Satellite name"), ("date" = String, Path, description = "YYYY-MM-DD")),
    responses((status = 200, body = RecordDto), (status = 400, body = ErrorBody), (status = 404, body = ErrorBody)))]
pub async fn get_record(
    State(state): State<AppState>,
    ApiPath((name, date)): ApiPath<(String, String)>,
) -> ApiResult<Json<RecordDto>> {
    let date = parse_date_param("date", &date)?;
    Ok(Json(state.store.get_record(&name, date).await?.into()))
}

/// Creates or replaces the record of one day (operator). The body's `date` must be the
/// path's.
#[utoipa::path(put, path = "/api/v1/satellites/{name}/records/{date}", tag = "records", request_body = RecordDto,
    params(("name" = String, Path, description = "Satellite name"), ("date" = String, Path, description = "YYYY-MM-DD")),
    security(("bearer" = [])),
    responses((status = 200, description = "Replaced", body = RecordDto), (status = 201, description = "Created", body = RecordDto),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody), (status = 404, body = ErrorBody),
        (status = 415, body = ErrorBody), (status = 422, body = ErrorBody)))]
pub async fn put_record(
    State(state): State<AppState>,
    OperatorAuth(caller): OperatorAuth,
    ApiPath((name, date)): ApiPath<(String, String)>,
    ApiJson(body): ApiJson<RecordDto>,
) -> ApiResult<(StatusCode, Json<RecordDto>)> {
    let date = parse_date_param("date", &date)?;
    if body.date != date {
        return Err(ApiError::invalid_field(
            "date",
            format!("{} differs from the path's {date}", body.date),
        ));
    }
    let record = DailyRecord::from(body);
    let mut errors = Vec::new();
    validate_record(&record, None, &mut errors);
    refuse_future_records(
        std::slice::from_ref(&record),
        false,
        Utc::now().date_naive(),
        &mut errors,
    );
    if !errors.is_empty() {
        return Err(ApiError::validation(errors));
    }
    let created = state
        .store
        .put_record(&name, &record, &format!("api:{}", caller.name))
        .await?;
    let status = if created {
        StatusCode::CREATED
    } else {
        StatusCode::OK
    };
    Ok((status, Json(record.into())))
}

/// Deletes the record of one day (operator).
#[utoipa::path(delete, path = "/api/v1/satellites/{name}/records/{date}", tag = "records",
    params(("name" = String, Path, description = "Satellite name"), ("date" = String, Path, description = "YYYY-MM-DD")),
    security(("bearer" = [])),
    responses((status = 204, description = "Deleted"), (status = 401, body = ErrorBody),
        (status = 403, body = ErrorBody), (status = 404, body = ErrorBody)))]
pub async fn delete_record(
    State(state): State<AppState>,
    _op: OperatorAuth,
    ApiPath((name, date)): ApiPath<(String, String)>,
) -> ApiResult<StatusCode> {
    let date = parse_date_param("date", &date)?;
    state.store.delete_record(&name, date).await?;
    Ok(StatusCode::NO_CONTENT)
}
