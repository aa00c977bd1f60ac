//! Prediction runs: `POST /satellites/{name}/predictions` runs the engine on the stored
//! records and stores the run; `GET /runs/{id}`, `GET /satellites/{name}/runs` and
//! `GET /satellites/{name}/predictions?mode=` read them back.

use std::time::{Duration, Instant};

use axum::Json;
use axum::body::Bytes;
use axum::extract::{OriginalUri, State};
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use axum::http::StatusCode;

use super::AppState;
use super::auth::OperatorAuth;
use super::dto::PredictionRequest;
use super::error::{ApiError, ApiResult, ErrorBody};
use super::extract::{ApiJson, ApiPath, ApiQuery};
use super::paging;
use super::records::check_range;
use super::work_jobs::{JobOutput, WorkJob, blocking, cancelled_error};
use crate::model::{ModelError, ModelKind};
use crate::predict::PredictionRow;
use crate::predict::{self, Mode, PredictError, PredictOptions};
use crate::store::{NewRun, RunHeader, StoredRun};

/// Why a run's mode is not `forecast`, on every route that reads a run's mode.
const FORECAST_IS_NO_RUN_MODE: &str = "forecast is an evaluation mode (GET …/evaluation?mode=forecast); a run is daily_update or no_update";

/// A run's header (as listed).
#[derive(Debug, Serialize, ToSchema)]
pub struct RunSummaryDto {
    /// Run id.
    pub id: i64,
    /// Satellite name.
    pub satellite: String,
    /// `daily_update` or `no_update`.
    #[schema(value_type = String)]
    #[serde(with = "crate::predict::mode::stored")]
    pub mode: Mode,
    /// Model variant.
    pub model: String,
    /// The request and the engine's options: `mode`, `model`, `from`, `to`,
    /// `horizon_days`, `space_weather_override`, and `records_used`, the satellite's stored
    /// records the engine was given — the history before `from` included, which the
    /// fitted models learn from (each prediction sees only the records strictly before
    /// its first day).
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
    #[schema(value_type = Option<crate::predict::Summary>)]
    pub summary: Option<serde_json::Value>,
    /// The engine's metadata (e.g. where orbital elements came from).
    #[schema(value_type = Option<crate::predict::RunMetadata>)]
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
    pub rows: Vec<PredictionRow>,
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

/// Query of `GET /satellites/{name}/runs` (the bounds and descriptions of `limit` and
/// `before` in the document: `openapi_truth::document_paging`).
#[derive(Debug, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct RunsQuery {
    /// Only the runs of this mode: `daily_update` or `no_update` (`daily-update` and
    /// `no-update`, as the CLI and the evaluation report spell them, are read alike).
    #[param(schema_with = super::openapi_truth::mode_schema, required = false)]
    #[serde(default, with = "crate::predict::mode::stored_opt")]
    pub mode: Option<Mode>,
    /// At most this many runs ([`paging::RUNS_DEFAULT_LIMIT`] when not given).
    #[param(minimum = 1)]
    pub limit: Option<i64>,
    /// Only the runs older than the run of this id (the last id of the page before).
    #[param(minimum = 1)]
    pub before: Option<i64>,
}

/// A satellite's runs (of one mode when given), newest first (without rows), a page at a
/// time: a `Link` header names the next page when more runs follow.
#[utoipa::path(get, path = "/api/v1/satellites/{name}/runs", tag = "predictions",
    params(("name" = String, Path, description = "Satellite name"), RunsQuery),
    responses((status = 200, body = Vec<RunSummaryDto>,
            headers(("Link" = String, description = "The next page (`rel=\"next\"`, RFC 8288, with the same mode), when more runs follow"))),
        (status = 400, body = ErrorBody), (status = 404, body = ErrorBody), (status = 422, body = ErrorBody)))]
pub async fn list_runs(
    State(state): State<AppState>,
    ApiPath(name): ApiPath<String>,
    ApiQuery(q): ApiQuery<RunsQuery>,
    OriginalUri(uri): OriginalUri,
) -> ApiResult<Response> {
    let request = paging::page_request(q.limit, q.before, paging::RUNS_DEFAULT_LIMIT)?;
    if q.mode == Some(Mode::Forecast) {
        return Err(ApiError::invalid_field("mode", FORECAST_IS_NO_RUN_MODE));
    }
    let page = state.store.runs_page(&name, q.mode, request).await?;
    Ok(paging::page_response(
        &uri,
        request,
        page.map(RunSummaryDto::from),
    ))
}

/// One prediction model the engine runs (from the one list of models, `ModelKind`).
#[derive(Debug, Serialize, ToSchema)]
pub struct ModelDto {
    /// The model's name, as `model` of a prediction request takes it.
    pub name: &'static str,
    /// What the model is.
    pub description: &'static str,
    /// Whether a request without `model` runs it.
    pub default: bool,
}

/// The prediction models (the dashboard's run form lists these).
#[utoipa::path(get, path = "/api/v1/models", tag = "predictions",
    responses((status = 200, body = [ModelDto])))]
pub async fn list_models() -> Json<Vec<ModelDto>> {
    Json(
        ModelKind::ALL
            .iter()
            .map(|k| ModelDto {
                name: k.as_str(),
                description: k.description(),
                default: *k == ModelKind::default(),
            })
            .collect(),
    )
}

/// Query of `GET /predictions`.
#[derive(Debug, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct PredictionsQuery {
    /// `daily_update` (default) or `no_update` (`daily-update` and `no-update`, as the
    /// CLI and the evaluation report spell them, are read alike).
    #[param(schema_with = super::openapi_truth::mode_schema, required = false)]
    #[serde(default, with = "crate::predict::mode::stored_opt")]
    pub mode: Option<Mode>,
}

/// The rows of the satellite's latest run in `mode` (default `daily_update`: the run
/// computed from the latest record; of those, the one whose predictions reach the latest
/// day, then the last stored), with the run's header.
#[utoipa::path(get, path = "/api/v1/satellites/{name}/predictions", tag = "predictions",
    params(("name" = String, Path, description = "Satellite name"), PredictionsQuery),
    responses((status = 200, body = RunDto), (status = 400, body = ErrorBody),
        (status = 404, description = "Unknown satellite, or no run in this mode yet", body = ErrorBody),
        (status = 422, description = "`mode=forecast`: an evaluation mode, of which no run is stored", body = ErrorBody)))]
pub async fn latest_predictions(
    State(state): State<AppState>,
    ApiPath(name): ApiPath<String>,
    ApiQuery(q): ApiQuery<PredictionsQuery>,
) -> ApiResult<Response> {
    let mode = q.mode.unwrap_or(Mode::DailyUpdate);
    // As POST …/predictions and GET …/runs: no run is ever stored in forecast mode, so
    // "none yet" would promise one.
    if mode == Mode::Forecast {
        return Err(ApiError::invalid_field("mode", FORECAST_IS_NO_RUN_MODE));
    }
    let key = (name.clone(), mode);
    let cached = state
        .predictions_cache
        .lock()
        .ok()
        .and_then(|c| c.get(&key).cloned());
    let generation = state.store.runs_generation();
    if let Some((_, body, checked, seen)) = &cached
        && *seen == generation
        && checked.elapsed() < CACHE_REVALIDATE
    {
        return Ok(json_bytes(body.clone()));
    }
    let Some(run_id) = state.store.latest_run_id(&name, mode).await? else {
        return Err(ApiError::not_found(format!(
            "satellite '{name}' has no {} run yet (POST /api/v1/satellites/{name}/predictions)",
            mode.stored_name()
        )));
    };
    let body = match cached {
        Some((id, body, _, _)) if id == run_id => body,
        _ => {
            let run = state.store.get_run(run_id).await?;
            Bytes::from(serde_json::to_vec(&RunDto::from(run)).map_err(|e| ApiError::internal(&e))?)
        }
    };
    if let Ok(mut c) = state.predictions_cache.lock() {
        c.insert(key, (run_id, body.clone(), Instant::now(), generation));
    }
    Ok(json_bytes(body))
}

/// How long a cached latest run is served before its id is checked against the
/// database again (bounds how late a run stored by another process shows up).
pub const CACHE_REVALIDATE: Duration = Duration::from_secs(1);

fn json_bytes(body: Bytes) -> Response {
    (
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/json"),
        )],
        body,
    )
        .into_response()
}

/// Maps an engine error to the API: the request was understood but cannot be run.
fn predict_error(e: PredictError) -> ApiError {
    let message = e.to_string();
    match e {
        PredictError::UnknownSatellite { .. } => ApiError::not_found(message),
        PredictError::InvalidRange { .. } => ApiError::invalid_field("to", message),
        PredictError::EmptyRange { .. } => ApiError::invalid_field("from", message),
        PredictError::InvalidOption { name, .. } => ApiError::invalid_field(name, message),
        PredictError::Model {
            error: ModelError::NoPublishedCalibration { .. },
            ..
        } => ApiError::invalid_field("model", message),
        PredictError::Model {
            error: ModelError::MissingSpaceWeather { .. },
            ..
        } => ApiError::invalid_field("space_weather_override", message),
        PredictError::NotChronological { .. } | PredictError::InvalidRecord { .. } => {
            ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, "invalid_records", message)
        }
        PredictError::Model { .. } => ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "prediction_failed",
            message,
        ),
        PredictError::Cancelled(_) => cancelled_error(),
    }
}

/// Runs the prediction engine (seed 001 §3.7.1) on the satellite's stored records and
/// space weather, stores the run and returns it with its rows, summary and flags.
#[utoipa::path(post, path = "/api/v1/satellites/{name}/predictions", tag = "predictions",
    params(("name" = String, Path, description = "Satellite name")),
    request_body = PredictionRequest, security(("bearer" = [])),
    responses((status = 201, description = "The stored run (`Location: /api/v1/runs/{id}`)", body = RunDto,
            headers(("Location" = String, description = "The stored run"))),
        (status = 202, description = "Still running after `--sync-wait-ms`: the job (`Location: /api/v1/jobs/{id}`); the stored run is its result at `/api/v1/jobs/{id}/result`", body = WorkJob,
            headers(("Location" = String, description = "The job resource"))),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody),
        (status = 404, body = ErrorBody), (status = 415, body = ErrorBody), (status = 422, body = ErrorBody),
        (status = 503, description = "Cancelled (request time limit, shutdown), past `--job-time-limit-s` within the sync wait (`time_limit_reached`, no `Retry-After`: ask for less or raise the limit) or too many jobs queued (`jobs_busy`, with `Retry-After`)", body = ErrorBody)))]
pub async fn post_prediction(
    State(state): State<AppState>,
    _op: OperatorAuth,
    ApiPath(name): ApiPath<String>,
    ApiJson(req): ApiJson<PredictionRequest>,
) -> ApiResult<Response> {
    let model: ModelKind = match &req.model {
        None => ModelKind::default(),
        Some(m) => m
            .parse()
            .map_err(|e: String| ApiError::invalid_field("model", e))?,
    };
    check_range(req.from, req.to, state.settings.max_range_days)?;
    super::validate::check_space_weather_override(req.space_weather_override.as_ref())?;
    let horizon_days = req.horizon_days.unwrap_or(predict::DEFAULT_HORIZON_DAYS);
    if horizon_days > predict::MAX_HORIZON_DAYS {
        return Err(ApiError::invalid_field(
            "horizon_days",
            format!(
                "{horizon_days} is more than {} days",
                predict::MAX_HORIZON_DAYS
            ),
        ));
    }
    if req.mode == Mode::Forecast {
        return Err(ApiError::invalid_field("mode", FORECAST_IS_NO_RUN_MODE));
    }
    // The satellite's row as its inputs are read: the run is stored into that row only,
    // never into a satellite deleted and created again under the name meanwhile.
    let satellite_row = state.store.satellite_row_id(&name).await?;
    let satellite = state.store.get_satellite(&name).await?;
    let crate::store::RunRecords {
        records,
        element_sets,
    } = state.store.run_records(&name, None).await?;
    // Refused on its inputs before it becomes a job: a range without records is a 422 at
    // once, not a job queued behind the long computations that fails once it gets a slot.
    let in_range =
        |d: chrono::NaiveDate| req.from.is_none_or(|f| d >= f) && req.to.is_none_or(|t| d <= t);
    if !records.iter().any(|r| in_range(r.date)) {
        return Err(predict_error(PredictError::EmptyRange {
            satellite: satellite.name.clone(),
            from: req.from,
            to: req.to,
            first: records.first().map(|r| r.date),
            last: records.last().map(|r| r.date),
        }));
    }
    super::validate::check_defaulted_range(
        req.from,
        req.to,
        records.first().map(|r| r.date),
        records.last().map(|r| r.date),
        state.settings.max_range_days,
    )?;
    let weather = state.store.space_weather_periods().await?;
    let options = PredictOptions {
        mode: req.mode,
        model,
        from: req.from,
        to: req.to,
        horizon_days,
        space_weather_override: req.space_weather_override,
    };
    let parameters = serde_json::json!({
        "mode": req.mode.stored_name(),
        "model": model.as_str(),
        "from": req.from,
        "to": req.to,
        "horizon_days": horizon_days,
        "space_weather_override": req.space_weather_override,
        "records_used": records.len(),
    });
    let engine_options = options.clone();
    // A `combined` or `filter` run refits for every predicted day (seconds of CPU): it
    // takes one of the slots bounded for long computations, like a simulation.
    let jobs = state.work_jobs.clone();
    jobs.run_with_id(
        super::work_jobs::PREDICTION,
        Some(name.clone()),
        model.is_expensive(),
        move |work, job_id| async move {
            let cancel = work.clone();
            let mut run = blocking(work, move |w| {
                predict::predict(&satellite, &records, &weather, &engine_options, w)
            })
            .await?
            .map_err(predict_error)?;
            // Cancelled while the last prediction ended: nothing is stored.
            cancel.check().map_err(|_| cancelled_error())?;
            run.metadata.record_element_sets(&element_sets);
            let stored = store_run(
                &state,
                (name, satellite_row),
                (req, job_id),
                model,
                parameters,
                horizon_days,
                run,
            )
            .await?;
            Ok(JobOutput::json(StatusCode::CREATED, &stored)?
                .with_location(super::work_jobs::run_path(stored.run.id)))
        },
    )
    .await
}

/// Stores a finished run of job `job_id` into the satellite's row as its inputs were read
/// (404 when the name now names another row) and returns it as the API shows it.
async fn store_run(
    state: &AppState,
    (name, satellite_row): (String, i64),
    (req, job_id): (PredictionRequest, String),
    model: ModelKind,
    parameters: serde_json::Value,
    horizon_days: u32,
    run: predict::PredictionRun,
) -> ApiResult<RunDto> {
    let new_run = NewRun {
        satellite: name.clone(),
        satellite_row: Some(satellite_row),
        mode: req.mode,
        model: model.as_str().to_owned(),
        parameters,
        from_date: req.from,
        to_date: req.to,
        horizon_days,
        summary: serde_json::to_value(&run.summary).map_err(|e| ApiError::internal(&e))?,
        metadata: serde_json::to_value(&run.metadata).map_err(|e| ApiError::internal(&e))?,
        rows: run.rows.clone(),
        work_job_id: Some(job_id),
    };
    let id = state.store.insert_run(&new_run).await?;
    let stored = state.store.get_run(id).await?;
    Ok(stored.into())
}
