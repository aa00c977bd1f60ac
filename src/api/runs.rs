//! Prediction runs: `POST /satellites/{name}/predictions` runs the engine on the stored
//! records and stores the run; `GET /runs/{id}`, `GET /satellites/{name}/runs` and
//! `GET /satellites/{name}/predictions?mode=` read them back.

use axum::Json;
use axum::body::Bytes;
use axum::extract::State;
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::AppState;
use super::error::{ApiError, ApiResult, ErrorBody};
use super::extract::{ApiPath, ApiQuery};
use crate::store::{RunHeader, RunMode, StoredPredictionRow, StoredRun};

/// A run's header (as listed).
#[derive(Debug, Serialize, ToSchema)]
pub struct RunSummaryDto {
    /// Run id.
    pub id: i64,
    /// Satellite name.
    pub satellite: String,
    /// `daily_update` or `no_update`.
    #[schema(value_type = String)]
    pub mode: RunMode,
    /// Model variant.
    pub model: String,
    /// The request and the engine's options.
    #[schema(value_type = Object)]
    pub parameters: serde_json::Value,
    /// First record date used, if limited.
    #[schema(value_type = Option<String>, format = Date)]
    pub from_date: Option<chrono::NaiveDate>,
    /// Last record date used, if limited.
    #[schema(value_type = Option<String>, format = Date)]
    pub to_date: Option<chrono::NaiveDate>,
    /// Forecast days past the last record.
    pub horizon_days: u32,
    /// `running`, `succeeded` or `failed`.
    pub status: String,
    /// The engine's summary: counts, mean and standard deviation of each difference and
    /// of θ, flagged days per flag and the first date of each.
    #[schema(value_type = Option<Object>)]
    pub summary: Option<serde_json::Value>,
    /// The engine's metadata (e.g. where orbital elements came from).
    #[schema(value_type = Option<Object>)]
    pub metadata: Option<serde_json::Value>,
    /// When the run was stored (UTC).
    pub created_at: String,
    /// Number of rows.
    pub row_count: i64,
}

impl From<RunHeader> for RunSummaryDto {
    fn from(h: RunHeader) -> Self {
        RunSummaryDto {
            id: h.id,
            satellite: h.satellite,
            mode: h.mode,
            model: h.model,
            parameters: h.parameters,
            from_date: h.from_date,
            to_date: h.to_date,
            horizon_days: h.horizon_days,
            status: h.status,
            summary: h.summary,
            metadata: h.metadata,
            created_at: h.created_at,
            row_count: h.row_count,
        }
    }
}

/// A run with its rows.
#[derive(Debug, Serialize, ToSchema)]
pub struct RunDto {
    /// The run's header.
    #[serde(flatten)]
    pub run: RunSummaryDto,
    /// The rows, by date: every record date after the start, then the forecast.
    pub rows: Vec<StoredPredictionRow>,
}

impl From<StoredRun> for RunDto {
    fn from(r: StoredRun) -> Self {
        RunDto {
            run: r.header.into(),
            rows: r.rows,
        }
    }
}

/// One run with its rows.
#[utoipa::path(get, path = "/api/v1/runs/{id}", tag = "predictions",
    params(("id" = i64, Path, description = "Run id")),
    responses((status = 200, body = RunDto), (status = 400, body = ErrorBody), (status = 404, body = ErrorBody)))]
pub async fn get_run(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<i64>,
) -> ApiResult<Json<RunDto>> {
    Ok(Json(state.store.get_run(id).await?.into()))
}

/// A satellite's runs, newest first (without rows).
#[utoipa::path(get, path = "/api/v1/satellites/{name}/runs", tag = "predictions",
    params(("name" = String, Path, description = "Satellite name")),
    responses((status = 200, body = Vec<RunSummaryDto>), (status = 404, body = ErrorBody)))]
pub async fn list_runs(
    State(state): State<AppState>,
    ApiPath(name): ApiPath<String>,
) -> ApiResult<Json<Vec<RunSummaryDto>>> {
    Ok(Json(
        state
            .store
            .list_runs(&name)
            .await?
            .into_iter()
            .map(RunSummaryDto::from)
            .collect(),
    ))
}

/// Query of `GET /predictions`.
#[derive(Debug, Deserialize, utoipa::IntoParams)]
#[serde(deny_unknown_fields)]
pub struct PredictionsQuery {
    /// `daily_update` (default) or `no_update`.
    #[param(value_type = Option<String>)]
    pub mode: Option<RunMode>,
}

/// The rows of the satellite's latest run in `mode` (default `daily_update`), with the
/// run's header.
#[utoipa::path(get, path = "/api/v1/satellites/{name}/predictions", tag = "predictions",
    params(("name" = String, Path, description = "Satellite name"), PredictionsQuery),
    responses((status = 200, body = RunDto), (status = 400, body = ErrorBody),
        (status = 404, description = "Unknown satellite, or no run in this mode yet", body = ErrorBody)))]
pub async fn latest_predictions(
    State(state): State<AppState>,
    ApiPath(name): ApiPath<String>,
    ApiQuery(q): ApiQuery<PredictionsQuery>,
) -> ApiResult<Response> {
    let mode = q.mode.unwrap_or(RunMode::DailyUpdate);
    let Some(run_id) = state.store.latest_run_id(&name, mode).await? else {
        return Err(ApiError::not_found(format!(
            "satellite '{name}' has no {} run yet (POST /api/v1/satellites/{name}/predictions)",
            mode.as_str()
        )));
    };
    let key = (name.clone(), mode);
    let cached = state.predictions_cache.lock().ok().and_then(|c| {
        c.get(&key)
            .filter(|(id, _)| *id == run_id)
            .map(|(_, b)| b.clone())
    });
    let body = match cached {
        Some(body) => body,
        None => {
            let run = state.store.get_run(run_id).await?;
            let body = Bytes::from(
                serde_json::to_vec(&RunDto::from(run)).map_err(|e| ApiError::internal(&e))?,
            );
            if let Ok(mut c) = state.predictions_cache.lock() {
                c.insert(key, (run_id, body.clone()));
            }
            body
        }
    };
    Ok((
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/json"),
        )],
        body,
    )
        .into_response())
}
