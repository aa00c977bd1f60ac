//! `/api/v1/satellites`: list, create (admin), read, replace (admin), delete (admin).

use axum::Json;
use axum::extract::State;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use serde::Deserialize;

use super::AppState;
use super::auth::AdminAuth;
use super::dto::{SatelliteDto, validate_satellite};
use super::error::{ApiError, ApiResult, ErrorBody};
use super::extract::{ApiJson, ApiPath, ApiQuery};
use crate::domain::Satellite;

/// Every satellite, by name.
#[utoipa::path(get, path = "/api/v1/satellites", tag = "satellites",
    responses((status = 200, description = "All satellites", body = Vec<SatelliteDto>)))]
pub async fn list_satellites(State(state): State<AppState>) -> ApiResult<Json<Vec<SatelliteDto>>> {
    let sats = state.store.list_satellites().await?;
    Ok(Json(sats.into_iter().map(SatelliteDto::from).collect()))
}

/// Adds a satellite (admin).
#[utoipa::path(post, path = "/api/v1/satellites", tag = "satellites", request_body = SatelliteDto,
    security(("bearer" = [])),
    responses(
        (status = 201, description = "Created", body = SatelliteDto),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody),
        (status = 409, description = "Name taken", body = ErrorBody),
        (status = 422, description = "Invalid field", body = ErrorBody)))]
pub async fn create_satellite(
    State(state): State<AppState>,
    _admin: AdminAuth,
    ApiJson(body): ApiJson<SatelliteDto>,
) -> ApiResult<(StatusCode, HeaderMap, Json<SatelliteDto>)> {
    let sat = Satellite::from(body);
    let errors = validate_satellite(&sat);
    if !errors.is_empty() {
        return Err(ApiError::validation(errors));
    }
    state.store.create_satellite(&sat).await?;
    let mut headers = HeaderMap::new();
    if let Ok(v) = HeaderValue::from_str(&format!("/api/v1/satellites/{}", sat.name)) {
        headers.insert(header::LOCATION, v);
    }
    Ok((StatusCode::CREATED, headers, Json(sat.into())))
}

/// One satellite.
#[utoipa::path(get, path = "/api/v1/satellites/{name}", tag = "satellites",
    params(("name" = String, Path, description = "Satellite name, e.g. SCD1")),
    responses((status = 200, body = SatelliteDto), (status = 404, body = ErrorBody)))]
pub async fn get_satellite(
    State(state): State<AppState>,
    ApiPath(name): ApiPath<String>,
) -> ApiResult<Json<SatelliteDto>> {
    Ok(Json(state.store.get_satellite(&name).await?.into()))
}

/// Replaces a satellite's parameters (admin). The body's `name` must be the path's.
#[utoipa::path(put, path = "/api/v1/satellites/{name}", tag = "satellites", request_body = SatelliteDto,
    params(("name" = String, Path, description = "Satellite name")),
    security(("bearer" = [])),
    responses(
        (status = 200, body = SatelliteDto),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody),
        (status = 404, body = ErrorBody), (status = 422, body = ErrorBody)))]
pub async fn put_satellite(
    State(state): State<AppState>,
    _admin: AdminAuth,
    ApiPath(name): ApiPath<String>,
    ApiJson(body): ApiJson<SatelliteDto>,
) -> ApiResult<Json<SatelliteDto>> {
    if body.name != name {
        return Err(ApiError::invalid_field(
            "name",
            format!(
                "'{}' differs from the path's '{name}' (renaming is not supported)",
                body.name
            ),
        ));
    }
    let sat = Satellite::from(body);
    let errors = validate_satellite(&sat);
    if !errors.is_empty() {
        return Err(ApiError::validation(errors));
    }
    state.store.update_satellite(&name, &sat).await?;
    Ok(Json(sat.into()))
}

/// Query of `DELETE /satellites/{name}`.
#[derive(Debug, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct DeleteQuery {
    /// Also delete the satellite's records (default false: 409 while it has any).
    #[serde(default)]
    pub cascade: bool,
}

/// Deletes a satellite and its runs (admin); with records only when `cascade=true`.
#[utoipa::path(delete, path = "/api/v1/satellites/{name}", tag = "satellites",
    params(("name" = String, Path, description = "Satellite name"), DeleteQuery),
    security(("bearer" = [])),
    responses(
        (status = 204, description = "Deleted"),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody),
        (status = 404, body = ErrorBody),
        (status = 409, description = "Has records and cascade not set", body = ErrorBody)))]
pub async fn delete_satellite(
    State(state): State<AppState>,
    _admin: AdminAuth,
    ApiPath(name): ApiPath<String>,
    ApiQuery(q): ApiQuery<DeleteQuery>,
) -> ApiResult<StatusCode> {
    state.store.delete_satellite(&name, q.cascade).await?;
    state.invalidate_predictions(&name);
    Ok(StatusCode::NO_CONTENT)
}
