//! `/api/v1/space-weather`: the daily TD88 inputs (F10.7, its 81-day mean, Kp) the
//! `seed001` model reads for each day of a run. Reads are open; an operator may write
//! (upsert, all or nothing).

use axum::Json;
use axum::body::Bytes;
use axum::extract::State;
use chrono::NaiveDate;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::AppState;
use super::auth::OperatorAuth;
use super::error::{ApiError, ApiResult, ErrorBody, FieldError};
use super::extract::{ApiQuery, parse_json, row_from_value};
use super::records::RecordsQuery;
use crate::store::SpaceWeatherDay;

/// One day of space weather.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SpaceWeatherDto {
    /// The day (UTC), `YYYY-MM-DD`, years 1900–2100.
    #[schema(value_type = String, format = Date, example = "1993-08-01", pattern = "^(19[0-9]{2}|20[0-9]{2}|2100)-(0[1-9]|1[0-2])-(0[1-9]|[12][0-9]|3[01])$")]
    #[serde(deserialize_with = "crate::domain::strict_serde::date")]
    pub date: NaiveDate,
    /// Daily F10.7 (sfu = 10⁻²² W m⁻² Hz⁻¹), in (0, 1000).
    #[schema(exclusive_minimum = 0.0, exclusive_maximum = 1000.0)]
    pub f107_sfu: f64,
    /// 81-day centred mean of F10.7 (sfu), in (0, 1000).
    #[schema(exclusive_minimum = 0.0, exclusive_maximum = 1000.0)]
    pub f107_81d_sfu: f64,
    /// Planetary geomagnetic index Kp, in [0, 9].
    #[schema(minimum = 0.0, maximum = 9.0)]
    pub kp: f64,
}

/// What a space-weather write did.
#[derive(Debug, Serialize, ToSchema)]
pub struct SpaceWeatherWritten {
    /// Days written (inserted or replaced).
    pub written: usize,
    /// CSV only: predicted rows (`PRD`, `PRM`) skipped for a missing value.
    pub skipped_predicted: usize,
}

/// The stored space weather, by date, optionally within `from`–`to`.
#[utoipa::path(get, path = "/api/v1/space-weather", tag = "space weather", params(RecordsQuery),
    responses((status = 200, body = Vec<SpaceWeatherDto>), (status = 400, body = ErrorBody), (status = 422, body = ErrorBody)))]
pub async fn list_space_weather(
    State(state): State<AppState>,
    ApiQuery(q): ApiQuery<RecordsQuery>,
) -> ApiResult<Json<Vec<SpaceWeatherDto>>> {
    let (from, to) = q.dates(state.settings.max_range_days)?;
    let days = state.store.list_space_weather().await?;
    Ok(Json(
        days.into_iter()
            .filter(|d| from.is_none_or(|f| d.date >= f) && to.is_none_or(|t| d.date <= t))
            .map(|d| SpaceWeatherDto {
                date: d.date,
                f107_sfu: d.f107_sfu,
                f107_81d_sfu: d.f107_81d_sfu,
                kp: d.kp,
            })
            .collect(),
    ))
}

/// Inserts or replaces space-weather days (operator): a JSON array, or `text/csv` in
/// the CelesTrak space-weather layout (`DATE, …, KP1..KP8, …, F10.7_OBS, …,
/// F10.7_OBS_CENTER81, …`: F10.7 = `F10.7_OBS`, the 81-day mean = `F10.7_OBS_CENTER81`,
/// Kp = the mean of KP1..KP8 / 10; predicted rows without values skipped). Any bad row
/// → 422 naming it (JSON: every bad row; CSV: the first, with its column), nothing
/// written.
#[utoipa::path(post, path = "/api/v1/space-weather", tag = "space weather",
    request_body(content(
        (Vec<SpaceWeatherDto> = "application/json"),
        (String = "text/csv", example = "DATE,BSRT,ND,KP1,KP2,KP3,KP4,KP5,KP6,KP7,KP8,KP_SUM,AP1,AP2,AP3,AP4,AP5,AP6,AP7,AP8,AP_AVG,CP,C9,ISN,F10.7_OBS,F10.7_ADJ,F10.7_DATA_TYPE,F10.7_OBS_CENTER81,F10.7_OBS_LAST81,F10.7_ADJ_CENTER81,F10.7_ADJ_LAST81\n1993-08-01,2179,1,27,30,23,20,17,20,23,30,190,12,15,9,7,6,7,9,15,10,0.5,2,40,95.2,92.1,OBS,101.3,103.0,98.0,99.7\n"))),
    security(("bearer" = [])),
    responses((status = 200, body = SpaceWeatherWritten), (status = 400, body = ErrorBody),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody), (status = 413, body = ErrorBody),
        (status = 415, body = ErrorBody), (status = 422, body = ErrorBody)))]
pub async fn post_space_weather(
    State(state): State<AppState>,
    OperatorAuth(caller): OperatorAuth,
    headers: axum::http::HeaderMap,
    body: Result<Bytes, axum::extract::rejection::BytesRejection>,
) -> ApiResult<Json<SpaceWeatherWritten>> {
    let kind = super::extract::body_kind(&headers).ok_or_else(|| {
        ApiError::unsupported_media_type("expected Content-Type: application/json or text/csv")
    })?;
    let bytes =
        body.map_err(|r| super::extract::bytes_rejection(r, state.settings.body_limit_bytes))?;
    if kind == super::extract::BodyKind::Csv {
        return post_space_weather_csv(&state, &caller.name, &bytes).await;
    }
    let values: Vec<serde_json::Value> = parse_json(&bytes)?;
    let mut days = Vec::with_capacity(values.len());
    let mut errors = Vec::new();
    let mut seen = std::collections::HashMap::new();
    for (i, v) in values.into_iter().enumerate() {
        let row = Some(i as u64 + 1);
        let mut fail = |field: &str, message: String| {
            errors.push(FieldError {
                row,
                field: Some(field.into()),
                message,
            });
        };
        match row_from_value::<SpaceWeatherDto>(v) {
            Err((field, message)) => errors.push(FieldError {
                row,
                field,
                message,
            }),
            Ok(d) => {
                for (field, why) in
                    crate::space_weather::check_day(d.f107_sfu, d.f107_81d_sfu, d.kp)
                {
                    fail(field, why);
                }
                if let Some(first) = seen.insert(d.date, i + 1) {
                    fail(
                        "date",
                        format!("{} appears twice (also row {first})", d.date),
                    );
                }
                days.push(SpaceWeatherDay {
                    date: d.date,
                    f107_sfu: d.f107_sfu,
                    f107_81d_sfu: d.f107_81d_sfu,
                    kp: d.kp,
                });
            }
        }
    }
    if !errors.is_empty() {
        return Err(ApiError::validation(errors));
    }
    state
        .store
        .put_space_weather(&days, &format!("api:{}", caller.name))
        .await?;
    Ok(Json(SpaceWeatherWritten {
        written: days.len(),
        skipped_predicted: 0,
    }))
}

/// The `text/csv` body: the CelesTrak space-weather layout
/// ([`crate::space_weather::parse_celestrak_csv`]); the first bad value → 422 naming
/// its row and column, nothing written.
async fn post_space_weather_csv(
    state: &AppState,
    caller: &str,
    bytes: &[u8],
) -> ApiResult<Json<SpaceWeatherWritten>> {
    use crate::space_weather::SpaceWeatherCsvError as E;
    let text = std::str::from_utf8(bytes)
        .map_err(|_| ApiError::invalid_field("body", "the body is not UTF-8 text"))?;
    let file = crate::space_weather::parse_celestrak_csv(text).map_err(|e| {
        let (row, field) = match &e {
            E::MissingColumn { column } => (None, Some((*column).to_owned())),
            E::Value { row, column, .. } => (Some(*row as u64), Some(column.clone())),
            E::Csv { row, .. } => (Some(*row as u64), None),
            E::Empty => (None, None),
        };
        ApiError::validation(vec![FieldError {
            row,
            field,
            message: e.to_string(),
        }])
    })?;
    let days = SpaceWeatherDay::each_day_of(&file.days);
    state
        .store
        .put_space_weather(&days, &format!("api:{caller}:celestrak-csv"))
        .await?;
    Ok(Json(SpaceWeatherWritten {
        written: days.len(),
        skipped_predicted: file.skipped_predicted,
    }))
}
