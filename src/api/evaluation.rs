//! `GET /api/v1/satellites/{name}/evaluation`: the honest evaluation of a model on the
//! satellite's stored records and space weather — the computation and the JSON of
//! `spinaxis evaluate --db … --format json` ([`crate::evaluate::report`]).

use axum::http::{HeaderValue, Method, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;

use super::AppState;
use super::auth::OptionalCaller;
use super::error::{ApiError, ApiResult, ErrorBody};
use super::extract::{ApiPath, ApiQuery};
use super::records::{check_range, parse_date_param};
use super::work_jobs::{JobOutput, Lane, WorkJob, blocking, cancelled_error};
use crate::evaluate::report::{
    DEFAULT_EVALUATION_HORIZON_DAYS, EvaluationError, EvaluationReport, EvaluationRequest,
    check_request, run_evaluation,
};
use crate::model::{ModelError, ModelKind};
use crate::predict::Mode;
use axum::extract::State;

/// Query of `GET /evaluation`.
#[derive(Debug, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct EvaluationQuery {
    /// The model under evaluation (default `combined`), scored beside `seed001`,
    /// `persistence` and `trend` (and `combined` for `filter`); `GET /api/v1/models`
    /// lists them.
    pub model: Option<String>,
    /// `daily_update` (each day from the previous record, lead 1; the default),
    /// `no_update` (arcs from the record at `from`) or `forecast` (from every record,
    /// `horizon_days` ahead); `daily-update` and `no-update`, as the report and the CLI
    /// spell them, are read alike.
    #[param(schema_with = super::openapi_truth::evaluation_mode_schema, required = false)]
    pub mode: Option<String>,
    /// Start record date (YYYY-MM-DD); default the first stored record.
    #[param(pattern = "^(19[0-9]{2}|20[0-9]{2}|2100)-(0[1-9]|1[0-2])-(0[1-9]|[12][0-9]|3[01])$")]
    pub from: Option<String>,
    /// Last scored date (YYYY-MM-DD); default the last stored record.
    #[param(pattern = "^(19[0-9]{2}|20[0-9]{2}|2100)-(0[1-9]|1[0-2])-(0[1-9]|[12][0-9]|3[01])$")]
    pub to: Option<String>,
    /// Forecast mode: days ahead scored from each start record (default 7, 1–366: the
    /// `maximum`, which the document takes from `predict::MAX_HORIZON_DAYS`).
    #[param(minimum = 1)]
    pub horizon_days: Option<u32>,
}

/// Maps an evaluation's refusal to the API.
fn evaluation_error(e: EvaluationError) -> ApiError {
    let message = e.to_string();
    match e {
        EvaluationError::Invalid { field, message } => ApiError::invalid_field(field, message),
        EvaluationError::NoRecords { .. } => ApiError::invalid_field("from", message),
        EvaluationError::Model(ModelError::NoPublishedCalibration { .. }) => {
            ApiError::invalid_field("model", message)
        }
        EvaluationError::Model(_) => ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "evaluation_failed",
            message,
        ),
        EvaluationError::Cancelled(_) => cancelled_error(),
    }
}

/// Evaluates a model on the satellite's stored records and space weather, beside
/// `seed001`, `persistence` and `trend` on the same days; every fit sees only the records
/// strictly before the days it is scored on. The body is what `spinaxis evaluate --db …
/// --format json` prints with the same settings: by model, the mean pointing error θ and
/// |ΔW|, the statistics by lead day, the fits and every scored day. `from`–`to` spans at
/// most `--max-range-days`; the computation (seconds of CPU for `combined` and `filter`)
/// runs as a job in one of the slots of the long computations (202 + `Location` when it
/// outlasts `--sync-wait-ms`) and is cancelled past `--job-time-limit-s` (default
/// 1800 s; the job ends `cancelled` with the error `time_limit_reached`). The read is
/// open; without a token its job is one of at most four such jobs at once, in one slot
/// only (a fifth is a 503 `jobs_busy`), so that the operators' work always finds a slot
/// (the nightly runs have a slot of their own) — send an operator's token to evaluate in
/// the operators' share. Every prediction sees the stored records before it (`combined`
/// fits its last `fit_window_days`; the filter's passes, likelihood and calibration run
/// from the first stored record), so a `filter` evaluation's cost grows with the history
/// before `from`, not only with `from`–`to`.
#[utoipa::path(get, path = "/api/v1/satellites/{name}/evaluation", tag = "predictions",
    params(("name" = String, Path, description = "Satellite name"), EvaluationQuery),
    security((), ("bearer" = [])),
    responses(
        (status = 200, description = "The evaluation report", body = EvaluationReport),
        (status = 202, description = "Still running after `--sync-wait-ms`: the job (`Location: /api/v1/jobs/{id}`); the report is its result at `/api/v1/jobs/{id}/result`", body = WorkJob,
            headers(("Location" = String, description = "The job resource"))),
        (status = 400, body = ErrorBody),
        (status = 401, description = "An Authorization header with an invalid or revoked token", body = ErrorBody),
        (status = 404, body = ErrorBody),
        (status = 422, body = ErrorBody), (status = 503, body = ErrorBody)))]
pub async fn get_evaluation(
    method: Method,
    State(state): State<AppState>,
    caller: OptionalCaller,
    ApiPath(name): ApiPath<String>,
    ApiQuery(q): ApiQuery<EvaluationQuery>,
) -> ApiResult<Response> {
    // HEAD is safe (RFC 9110 §9.2.1): answered as GET it would start the evaluation, a
    // long computation holding one of the slots, for an answer without a body.
    if method == Method::HEAD {
        let mut refused = ApiError::new(
            StatusCode::METHOD_NOT_ALLOWED,
            "method_not_allowed",
            "HEAD would start the evaluation without showing it: use GET",
        )
        .into_response();
        refused
            .headers_mut()
            .insert(header::ALLOW, HeaderValue::from_static("GET"));
        return Ok(refused);
    }
    let model: ModelKind = match &q.model {
        None => ModelKind::Combined,
        Some(m) => m
            .parse()
            .map_err(|e: String| ApiError::invalid_field("model", e))?,
    };
    let mode = match q.mode.as_deref() {
        None => Mode::DailyUpdate,
        Some(m) => Mode::from_api(m).map_err(|e| ApiError::invalid_field("mode", e))?,
    };
    let from = q
        .from
        .as_deref()
        .map(|s| parse_date_param("from", s))
        .transpose()?;
    let to =
        q.to.as_deref()
            .map(|s| parse_date_param("to", s))
            .transpose()?;
    let satellite = state.store.get_satellite(&name).await?;
    // The days without elements are filled from the stored element sets, as for a run.
    let records = state.store.run_records(&name, None).await?.records;
    let (Some(first), Some(last)) = (records.first(), records.last()) else {
        return Err(ApiError::invalid_field(
            "from",
            format!("{name} has no records"),
        ));
    };
    let (from, to) = (from.unwrap_or(first.date), to.unwrap_or(last.date));
    check_range(Some(from), Some(to), state.settings.max_range_days)?;
    let weather = state.store.space_weather_periods().await?;
    let request = EvaluationRequest {
        horizon_days: q.horizon_days.unwrap_or(DEFAULT_EVALUATION_HORIZON_DAYS),
        ..EvaluationRequest::new(model, mode, from, to)
    };
    // Refused on its inputs before it becomes a job: a bad horizon or range is a 422 at
    // once, never a job queued behind the long computations to fail later.
    check_request(&satellite, &records, &request).map_err(evaluation_error)?;
    let compute = move |work| async move {
        let report = blocking(work, move |w| {
            run_evaluation(&satellite, &records, &weather, &request, w)
        })
        .await?
        .map_err(evaluation_error)?;
        JobOutput::json(StatusCode::OK, &report)
    };
    let lane = match caller {
        OptionalCaller(Some(_)) => Lane::Token,
        OptionalCaller(None) => Lane::Tokenless,
    };
    state
        .work_jobs
        .run_in(lane, "evaluation", Some(name), true, compute)
        .await
}
