//! `POST /api/v1/satellites/{name}/simulations`: the numerical attitude propagator of
//! seed 000 (quaternion + Euler equations, eddy-current torque, DOP853) through
//! [`crate::simulation`], the request mapped onto a [`SimulationSpec`], run on the
//! blocking thread pool (at most
//! [`MAX_CONCURRENT_SIMULATIONS`] at once) so it never stalls other requests. The
//! simulated duration is bounded by `--max-simulation-s` (422 beyond).

use axum::body::Bytes;
use axum::extract::State;
use axum::http::StatusCode;
use axum::response::Response;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::AppState;
use super::auth::OperatorAuth;
use super::error::{ApiError, ApiResult, ErrorBody};
use super::extract::{ApiJson, ApiPath};
use super::work_jobs::{JobOutput, WorkJob, blocking, cancelled_error};
use crate::domain::ShownNumber;
use crate::simulation::{
    DEFAULT_ATOL, DEFAULT_RTOL, DipoleStrength, InitialPreset, SimulationError, SimulationSpec,
    TorqueSelection, initial_attitude_preset, parse_epoch,
};

/// Long computations (simulations, `combined` prediction runs) running at once; more wait
/// for a slot (one per core of the target host).
pub const MAX_CONCURRENT_SIMULATIONS: usize = 2;
/// Most output rows one simulation may produce.
pub const MAX_OUTPUT_ROWS: f64 = crate::simulation::MAX_OUTPUT_ROWS;

/// Which runs to make.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum TorqueDto {
    /// Torque-free and eddy-current runs and their difference.
    #[default]
    Both,
    /// Eddy-current run only.
    Eddy,
    /// Torque-free run only.
    None,
}

/// Initial-attitude preset.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum InitialDto {
    /// Seed 000 Table 01 as printed.
    #[default]
    Table01,
    /// What seed 000's Tables 02–07 really started from (ERRATA 7).
    SeedTables,
}

/// Dipole strength.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum DipoleDto {
    /// K = R³|g| from the IGRF coefficients of the epoch.
    #[default]
    Igrf,
    /// Wertz's R³H₀ = 7.943e15 Wb·m (seed 000, ERRATA 3).
    Wertz,
}

/// A quaternion, scalar last (seed 000 eq. 04): body relative to equatorial.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct QuaternionDto {
    /// Vector part x.
    pub q1: f64,
    /// Vector part y.
    pub q2: f64,
    /// Vector part z.
    pub q3: f64,
    /// Scalar part.
    pub q4: f64,
}

fn default_duration_s() -> f64 {
    3000.0
}
fn default_output_step_s() -> f64 {
    300.0
}

/// A simulation request, in SI or edge units as named.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SimulationRequest {
    /// Simulated duration (s), default 3000, at most the server's `--max-simulation-s`.
    #[serde(default = "default_duration_s")]
    pub duration_s: f64,
    /// Output interval (s), default 300, at most the server's `--max-simulation-s`; the
    /// last row is at the duration.
    #[serde(default = "default_output_step_s")]
    pub output_step_s: f64,
    /// `both` (default), `eddy` or `none`.
    #[serde(default)]
    pub torque: TorqueDto,
    /// Relative tolerance of DOP853 (default 1e-12, in [1e-14, 1e-3]).
    #[serde(default)]
    pub rtol: Option<f64>,
    /// Absolute tolerance (default 1e-14, in (0, 1e-3]).
    #[serde(default)]
    pub atol: Option<f64>,
    /// Initial-attitude preset of seed 000 (SCD1, SCD2). Default: `table01` for a
    /// satellite that has it; for another, the latest stored record's α, δ and W at
    /// 00:00 UTC of its date (the epoch unless `epoch` is given). Named for a satellite
    /// without that preset: 422.
    #[serde(default)]
    pub initial: Option<InitialDto>,
    /// Eddy-current coefficient P (m⁴/Ω), |P| at most 1e5 (the bound of a satellite's own
    /// coefficient); default: the stored satellite's.
    #[serde(default)]
    pub eddy_coefficient_m4_ohm: Option<f64>,
    /// Accept a negative P (it spins the satellite up; ERRATA 6).
    #[serde(default)]
    pub allow_negative_eddy: bool,
    /// Initial spin rate (rpm).
    #[serde(default)]
    pub spin_rate_rpm: Option<f64>,
    /// Initial spin-axis right ascension α (deg).
    #[serde(default)]
    pub alpha_deg: Option<f64>,
    /// Initial spin-axis declination δ (deg).
    #[serde(default)]
    pub delta_deg: Option<f64>,
    /// Explicit initial quaternion (replaces α, δ).
    #[serde(default)]
    pub quaternion: Option<QuaternionDto>,
    /// Explicit initial body rates p, q, r (rad/s; replaces the spin rate).
    #[serde(default)]
    pub body_rates_rad_s: Option<[f64; 3]>,
    /// Start epoch: `YYYY-MM-DD` (00:00 UTC), `YYYY-MM-DDTHH:MM:SS` (UTC) or RFC 3339 with
    /// `Z` or an offset (`1993-08-31T02:00:00+02:00`); default the reference epoch.
    #[serde(default)]
    pub epoch: Option<String>,
    /// True anomaly at the start (deg).
    #[serde(default)]
    pub true_anomaly_deg: Option<f64>,
    /// Dipole strength (default `igrf`).
    #[serde(default)]
    pub dipole_strength: DipoleDto,
}

fn check(ok: bool, field: &str, message: String) -> Result<(), ApiError> {
    if ok {
        Ok(())
    } else {
        Err(ApiError::invalid_field(field, message))
    }
}

/// An invalid simulation input as a 422 naming the field (also a run the integrator
/// cannot start, named by the input that made it so); any other failure as a 500
/// (generic body, detail logged).
fn simulation_error(e: SimulationError) -> ApiError {
    match e {
        SimulationError::Invalid { field, message } => ApiError::invalid_field(field, message),
        SimulationError::Cancelled(_) => cancelled_error(),
        other => ApiError::internal(&other),
    }
}

/// Validates a request against the server's bound and maps it onto a simulation spec
/// (the satellite's own parameters fill what the request leaves out).
pub fn simulation_spec(req: &SimulationRequest, max_s: f64) -> Result<SimulationSpec, ApiError> {
    if req.duration_s.is_finite() && req.duration_s > max_s {
        return Err(ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "simulation_too_long",
            format!(
                "duration_s = {} s is more than this server's limit of {max_s} s",
                req.duration_s
            ),
        )
        .with_field("duration_s"));
    }
    check(
        req.duration_s.is_finite() && req.duration_s > 0.0,
        "duration_s",
        format!("{} must be > 0 s", ShownNumber(req.duration_s)),
    )?;
    check(
        req.output_step_s.is_finite() && req.output_step_s > 0.0,
        "output_step_s",
        format!("{} must be > 0 s", ShownNumber(req.output_step_s)),
    )?;
    check(
        req.output_step_s <= max_s,
        "output_step_s",
        format!(
            "{} s is more than this server's limit of {max_s} s",
            ShownNumber(req.output_step_s)
        ),
    )?;
    check(
        req.duration_s / req.output_step_s <= MAX_OUTPUT_ROWS,
        "output_step_s",
        format!(
            "{} s over {} s gives more than {MAX_OUTPUT_ROWS} rows",
            ShownNumber(req.output_step_s),
            ShownNumber(req.duration_s)
        ),
    )?;
    let rtol = req.rtol.unwrap_or(DEFAULT_RTOL);
    check(
        (1e-14..=1e-3).contains(&rtol),
        "rtol",
        format!("{} is outside [1e-14, 1e-3]", ShownNumber(rtol)),
    )?;
    let atol = req.atol.unwrap_or(DEFAULT_ATOL);
    check(
        atol > 0.0 && atol <= 1e-3,
        "atol",
        format!("{} is outside (0, 1e-3]", ShownNumber(atol)),
    )?;
    let finite = |field: &str, v: Option<f64>| {
        check(
            v.is_none_or(f64::is_finite),
            field,
            "must be a finite number".into(),
        )
    };
    finite("eddy_coefficient_m4_ohm", req.eddy_coefficient_m4_ohm)?;
    finite("spin_rate_rpm", req.spin_rate_rpm)?;
    finite("alpha_deg", req.alpha_deg)?;
    finite("delta_deg", req.delta_deg)?;
    finite("true_anomaly_deg", req.true_anomaly_deg)?;
    if let Some(w) = req.spin_rate_rpm {
        let slowest = crate::input::limits::MIN_SPIN_RATE_RPM;
        check(
            w >= slowest,
            "spin_rate_rpm",
            format!(
                "{} is below {slowest} rpm, the slowest spin the models carry",
                ShownNumber(w)
            ),
        )?;
    }
    if let Some(d) = req.delta_deg {
        check(
            (-90.0..=90.0).contains(&d),
            "delta_deg",
            format!("{} is outside [-90, 90] deg", ShownNumber(d)),
        )?;
    }
    let epoch = req
        .epoch
        .as_deref()
        .map(parse_epoch)
        .transpose()
        .map_err(simulation_error)?;
    let spec = SimulationSpec {
        duration_s: req.duration_s,
        output_step_s: req.output_step_s,
        torque: match req.torque {
            TorqueDto::Both => TorqueSelection::Both,
            TorqueDto::Eddy => TorqueSelection::Eddy,
            TorqueDto::None => TorqueSelection::None,
        },
        rtol,
        atol,
        initial: match req.initial.unwrap_or_default() {
            InitialDto::Table01 => InitialPreset::Table01,
            InitialDto::SeedTables => InitialPreset::SeedTables,
        },
        eddy_coefficient_m4_ohm: req.eddy_coefficient_m4_ohm,
        allow_negative_eddy: req.allow_negative_eddy,
        spin_rate_rpm: req.spin_rate_rpm,
        alpha_deg: req.alpha_deg,
        delta_deg: req.delta_deg,
        quaternion: req.quaternion.map(|q| [q.q1, q.q2, q.q3, q.q4]),
        body_rates_rad_s: req.body_rates_rad_s,
        epoch,
        true_anomaly_deg: req.true_anomaly_deg,
        dipole_strength: match req.dipole_strength {
            DipoleDto::Igrf => DipoleStrength::Igrf,
            DipoleDto::Wertz => DipoleStrength::Wertz,
        },
    };
    spec.check_bounds(None).map_err(simulation_error)?;
    Ok(spec)
}

/// Runs the numerical propagator for a satellite (seed 000) and returns the time series:
/// `inputs`, `stats` (RHS evaluations, steps) and `rows` with `t_s` and, per run made,
/// `free`/`eddy`/`diff` objects of `q1..q4, p_rad_s, q_rad_s, r_rad_s, w_rad_s,
/// alpha_deg, delta_deg`. The physical parameters are the bundled satellite's, with the
/// stored eddy coefficient unless the request gives one.
#[utoipa::path(post, path = "/api/v1/satellites/{name}/simulations", tag = "simulations",
    params(("name" = String, Path, description = "Satellite name (SCD1 or SCD2)")),
    request_body = SimulationRequest, security(("bearer" = [])),
    responses((status = 200, description = "The simulated time series", content_type = "application/json", body = Object),
        (status = 202, description = "Still running after `--sync-wait-ms`: the job (`Location: /api/v1/jobs/{id}`); its result is at `/api/v1/jobs/{id}/result`", body = WorkJob,
            headers(("Location" = String, description = "The job resource"))),
        (status = 503, description = "Cancelled (request time limit, shutdown), past `--job-time-limit-s` within the sync wait (`time_limit_reached`, no `Retry-After`: ask for less or raise the limit) or too many jobs queued (`jobs_busy`, with `Retry-After`)", body = ErrorBody),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody), (status = 404, body = ErrorBody),
        (status = 415, body = ErrorBody),
        (status = 422, description = "Invalid parameter, duration beyond the server's limit, or a run the integrator cannot start from these inputs (the field names the input)", body = ErrorBody),
        (status = 500, description = "The integrator failed", body = ErrorBody)))]
pub async fn post_simulation(
    State(state): State<AppState>,
    _op: OperatorAuth,
    ApiPath(name): ApiPath<String>,
    ApiJson(req): ApiJson<SimulationRequest>,
) -> ApiResult<Response> {
    let satellite = state.store.get_satellite(&name).await?;
    let mut spec = simulation_spec(&req, state.settings.max_simulation_s)?;
    // A preset named for a satellite that has none of that name is refused; without one,
    // a satellite without a seed 000 preset starts, where the request does not say, from
    // its latest stored record's spin axis and rate, at that record's epoch.
    if req.initial.is_some() && !spec.has_explicit_attitude() {
        initial_attitude_preset(&satellite.name, spec.initial).map_err(simulation_error)?;
    }
    if !spec.has_explicit_attitude()
        && initial_attitude_preset(&satellite.name, spec.initial).is_err()
    {
        let latest = state
            .store
            .list_records(&satellite.name, None, None)
            .await?
            .pop();
        let Some(latest) = latest else {
            return Err(ApiError::invalid_field(
                "alpha_deg",
                format!(
                    "{} has no stored record and no preset: give alpha_deg, delta_deg and spin_rate_rpm",
                    satellite.name
                ),
            ));
        };
        spec.alpha_deg = spec.alpha_deg.or(Some(latest.alpha_deg));
        spec.delta_deg = spec.delta_deg.or(Some(latest.delta_deg));
        spec.spin_rate_rpm = spec.spin_rate_rpm.or(Some(latest.w_rpm));
        // The record's axis belongs to its date (records are taken at 00:00 UTC): the
        // field, orbit and Sun of another epoch would propagate it wrongly.
        spec.epoch = spec.epoch.or(latest.date.and_hms_opt(0, 0, 0));
    }
    // Refused on its inputs before it becomes a job: the configuration (an epoch outside
    // the IGRF table, say) is checked here, a 422 at once rather than a job queued
    // behind the long computations that fails once it gets a slot.
    crate::simulation::build_config(&satellite, &spec).map_err(simulation_error)?;
    let name = satellite.name.clone();
    state
        .work_jobs
        .run("simulation", Some(name), true, move |work| async move {
            let output = blocking(work, move |w| crate::simulation::run(&satellite, &spec, w))
                .await?
                .map_err(simulation_error)?;
            let body =
                serde_json::to_vec_pretty(&output.report()).map_err(|e| ApiError::internal(&e))?;
            Ok(JobOutput {
                status: StatusCode::OK,
                body: Bytes::from(body),
                location: None,
                failure: None,
            })
        })
        .await
}
