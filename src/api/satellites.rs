//! `/api/v1/satellites`: list, create (admin), read, replace (admin), delete (admin).

use std::path::PathBuf;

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
use crate::products::files::remove_satellite_products;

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
        (status = 201, description = "Created (`Location: /api/v1/satellites/{name}`)", body = SatelliteDto,
            headers(("Location" = String, description = "The satellite"))),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody),
        (status = 409, description = "Name taken, NORAD id or international designator held by another satellite (`field`: `norad_id`, `international_designator`), or (`conflict` too) jobs of a deleted satellite of that name are still stopping in this server (retry in a moment)", body = ErrorBody),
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
    // A name no satellite holds may still be that of a deleted one whose jobs are
    // stopping: the new satellite waits until they have ended, so that no run computed
    // from the deleted one's records is stored into it.
    match state.store.get_satellite(&sat.name).await {
        Err(crate::store::StoreError::NotFound { .. }) => {
            if !state
                .work_jobs
                .end_jobs_of_deleted_satellite(&sat.name, DELETED_JOBS_WAIT)
                .await
            {
                return Err(ApiError::new(
                    StatusCode::CONFLICT,
                    "conflict",
                    format!(
                        "jobs of the deleted satellite '{}' are still stopping; nothing was written, retry in a moment",
                        sat.name
                    ),
                ));
            }
        }
        Err(e) => return Err(e.into()),
        // taken: the store's conflict below says so
        Ok(_) => {}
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
/// Setting `active` false also resolves the satellite's open alerts (a satellite out of
/// service has none to act on; a night after it is active again raises what still holds).
#[utoipa::path(put, path = "/api/v1/satellites/{name}", tag = "satellites", request_body = SatelliteDto,
    params(("name" = String, Path, description = "Satellite name")),
    security(("bearer" = [])),
    responses(
        (status = 200, body = SatelliteDto),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody),
        (status = 404, body = ErrorBody),
        (status = 409, description = "NORAD id or international designator held by another satellite (`field`: `norad_id`, `international_designator`)", body = ErrorBody),
        (status = 422, body = ErrorBody)))]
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

/// How long creating a satellite waits for the jobs of a deleted satellite of the same
/// name to stop (a cancelled computation stops within a second).
const DELETED_JOBS_WAIT: std::time::Duration = std::time::Duration::from_secs(10);

/// Deletes a satellite and its runs (admin); with records only when `cascade=true`.
///
/// Once the delete has committed, the satellite's product files are removed from the
/// server's products folder and from every other folder its stored nights were written to
/// (a `spinaxis nightly --products-dir` of its own): `<folder>/<name>/latest.*` and its
/// dated `<name>_<date>.aem|csv|acm`; other files there stay. The store no longer holds any of
/// its nights, so no file may still offer one as current, nor as the history of a
/// satellite created again under the name. Files that cannot be removed answer 500
/// `product_files_not_removed` (the satellite is deleted all the same; the log names the
/// file).
///
/// Once the delete has committed, every queued or running job of the satellite in this
/// server (a prediction run, an evaluation, a simulation) is cancelled: it stops at its
/// next check and ends `cancelled`, its error `satellite_deleted` saying that the
/// satellite was deleted (`GET /api/v1/jobs/{id}`; its `/result` is 409 `job_cancelled`
/// with that reason), and nothing is stored for the satellite, also by a job that was
/// already storing. A nightly job running over every satellite goes on with the others;
/// the deleted satellite's outcome in its summary is `deleted`.
#[utoipa::path(delete, path = "/api/v1/satellites/{name}", tag = "satellites",
    params(("name" = String, Path, description = "Satellite name"), DeleteQuery),
    security(("bearer" = [])),
    responses(
        (status = 204, description = "Deleted; its product files are removed from the products folders its nights were written to, and its queued and running jobs in this server are cancelled (they end `cancelled`, error `satellite_deleted`)"),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody),
        (status = 404, body = ErrorBody),
        (status = 409, description = "Has records and cascade not set", body = ErrorBody),
        (status = 500, description = "(`product_files_not_removed`) deleted, but some of its product files could not be removed from the products folder", body = ErrorBody)))]
pub async fn delete_satellite(
    State(state): State<AppState>,
    _admin: AdminAuth,
    ApiPath(name): ApiPath<String>,
    ApiQuery(q): ApiQuery<DeleteQuery>,
) -> ApiResult<StatusCode> {
    // The delete and the cancel of its jobs run to their end even when the request is
    // dropped (a client gone, the request time limit) once the delete has begun.
    let jobs = state.work_jobs.clone();
    let store = state.store.clone();
    let products_dir = state.settings.jobs.config.products_dir.clone();
    let deleted = name.clone();
    let (cancelled, files) = tokio::spawn(async move {
        let deletion = jobs.satellite_deletion(&deleted);
        let written_to = store.delete_satellite(&deleted, q.cascade).await?;
        let cancelled = deletion.committed();
        // after the commit: a refused delete leaves the files of the satellite it keeps
        let files = tokio::task::spawn_blocking(move || {
            let mut removed = Vec::new();
            let mut first_error = None;
            for dir in product_folders(products_dir, written_to) {
                match remove_satellite_products(&dir, &deleted) {
                    Ok(names) => {
                        removed.extend(names.into_iter().map(|n| dir.join(&deleted).join(n)))
                    }
                    Err(e) => {
                        first_error.get_or_insert(e);
                    }
                }
            }
            first_error.map_or(Ok(removed), Err)
        })
        .await;
        Ok::<_, crate::store::StoreError>((cancelled, files))
    })
    .await
    .map_err(|e| ApiError::internal(&e))??;
    if !cancelled.is_empty() {
        tracing::info!(satellite = %name, jobs = ?cancelled, "satellite deleted: its jobs were cancelled");
    }
    state.invalidate_predictions(&name);
    match files.map_err(|e| ApiError::internal(&e))? {
        Ok(removed) => {
            if !removed.is_empty() {
                tracing::info!(satellite = %name, files = ?removed, "satellite deleted: its product files were removed");
            }
            Ok(StatusCode::NO_CONTENT)
        }
        Err(e) => {
            tracing::error!(satellite = %name, error = %e, "satellite deleted, but its product files were not removed");
            Err(ApiError::new(
                StatusCode::INTERNAL_SERVER_ERROR,
                "product_files_not_removed",
                format!(
                    "satellite '{name}' was deleted, but its product files could not be removed from the products folder (the server's log names the file)"
                ),
            ))
        }
    }
}

/// The products folders a deleted satellite's files may be in: the server's own, then
/// each other folder its stored nights were written to (a `spinaxis nightly
/// --products-dir` of its own), each once.
fn product_folders(server: Option<PathBuf>, written_to: Vec<PathBuf>) -> Vec<PathBuf> {
    let server_real = server.as_deref().and_then(|d| d.canonicalize().ok());
    let mut folders: Vec<PathBuf> = server.into_iter().collect();
    for dir in written_to {
        let real = dir.canonicalize().ok();
        if real.is_some() && real == server_real {
            continue;
        }
        if !folders.contains(&dir) {
            folders.push(dir);
        }
    }
    folders
}
