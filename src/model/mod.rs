//! The one prediction interface and every prediction model.
//!
//! A model predicts the spin-axis state (α, δ, W) at 00:00 UTC of given dates from the
//! last record of a [`History`], seeing nothing but that history and the context it was
//! built with (the satellite, the space weather, the orbital elements the records carry).
//! The daily engine ([`crate::predict`]), the evaluation ([`crate::evaluate`]), the API,
//! the nightly jobs and the dashboard all run a model through [`Predictor`], built once
//! by [`build`] from its [`ModelKind`].
//!
//! Models:
//! - [`ModelKind::Persistence`]: tomorrow = today, the start record repeated;
//! - [`ModelKind::Trend`]: the axis keeps turning as it turned between the arc's previous
//!   record and the start record (constant angular velocity on the sphere), W keeps
//!   changing by the same amount per day;
//! - [`ModelKind::Seed001`] / [`ModelKind::Seed001AsPublished`]: seed 001's per-orbit
//!   analytic solution of the aerodynamic torque, corrected (ERRATA 12, 15) or as printed
//!   with the report's effective drag strength (ERRATA 16);
//! - [`ModelKind::Combined`]: residual dipole + eddy currents + gravity gradient in
//!   IGRF-14, spin-averaged, parameters fitted on the history ([`crate::estimate`]).

use crate::domain::{DailyRecord, Satellite, SpaceWeatherPeriod};
use crate::estimate::{EstimateError, FitConfig, History, SatelliteModel};
use crate::physics::atmosphere::SpaceWeather;
use crate::physics::igrf::{IGRF_MAX_DEGREE, IgrfModel};
use crate::work::{Cancelled, Work};
use chrono::NaiveDate;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The one list of prediction models, each with its one wire spelling (CLI `--model`,
/// API `model`, nightly `--nightly-model`, the dashboard, stored runs, evaluation
/// reports). Parsed by `FromStr` and printed by `ModelKind::as_str`.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, utoipa::ToSchema,
)]
pub enum ModelKind {
    /// Corrected seed 001 physics (ERRATA 12, 15): the engine's default.
    #[default]
    #[serde(rename = "seed001")]
    Seed001,
    /// Seed 001 eq. (42) as printed with the report's effective ρS (ERRATA 16).
    #[serde(rename = "seed001-as-published")]
    Seed001AsPublished,
    /// Tomorrow = today: the start record repeated (the baseline every model must beat).
    #[serde(rename = "persistence")]
    Persistence,
    /// The axis keeps turning at the arc's last daily angular velocity, W keeps its last
    /// daily change (the second baseline).
    #[serde(rename = "trend")]
    Trend,
    /// Residual dipole + eddy currents + gravity gradient in IGRF-14 with m_z and P fitted
    /// on the records before each prediction ([`crate::estimate`]).
    #[serde(rename = "combined")]
    Combined,
    /// The sequential estimator (extended Kalman filter over the spin-averaged model) of
    /// the axis, W, the torque parameters and the unmodelled torques (transverse
    /// Gauss–Markov, an axial random-walk level with gated steps); every prediction carries its covariance ([`crate::estimate::filter`]).
    #[serde(rename = "filter")]
    Filter,
}

impl ModelKind {
    /// Every model, in the order interfaces list them.
    pub const ALL: [ModelKind; 6] = [
        ModelKind::Seed001,
        ModelKind::Seed001AsPublished,
        ModelKind::Persistence,
        ModelKind::Trend,
        ModelKind::Combined,
        ModelKind::Filter,
    ];

    /// The models a night scores beside its own by default (`--nightly-candidate-models`):
    /// every model but `seed001-as-published`, the report's formula as printed, which is
    /// kept for validation and cannot predict every satellite.
    pub const NIGHTLY_CANDIDATES: [ModelKind; 5] = [
        ModelKind::Seed001,
        ModelKind::Persistence,
        ModelKind::Trend,
        ModelKind::Combined,
        ModelKind::Filter,
    ];

    /// The wire name.
    pub fn as_str(self) -> &'static str {
        match self {
            ModelKind::Seed001 => "seed001",
            ModelKind::Seed001AsPublished => "seed001-as-published",
            ModelKind::Persistence => "persistence",
            ModelKind::Trend => "trend",
            ModelKind::Combined => "combined",
            ModelKind::Filter => "filter",
        }
    }

    /// One line describing the model (help texts, the API's model list, the dashboard).
    pub fn description(self) -> &'static str {
        match self {
            ModelKind::Seed001 => "corrected seed 001 aerodynamic torque (TD88 density)",
            ModelKind::Seed001AsPublished => {
                "seed 001 eq. (42) as printed, effective drag strength (validation)"
            }
            ModelKind::Persistence => "tomorrow = today (the start record repeated)",
            ModelKind::Trend => {
                "the axis keeps its last daily turn, W its last daily change (baseline)"
            }
            ModelKind::Combined => {
                "magnetic + gravity-gradient torques, parameters fitted on earlier records"
            }
            ModelKind::Filter => {
                "sequential estimator of axis, W and torques, with uncertainty (Kalman filter)"
            }
        }
    }

    /// Whether a prediction costs seconds of CPU (it fits parameters): such runs take one
    /// of the bounded slots for long computations.
    pub fn is_expensive(self) -> bool {
        matches!(self, ModelKind::Combined | ModelKind::Filter)
    }

    /// Whether the model uses the space-weather table (TD88 density).
    pub fn uses_space_weather(self) -> bool {
        matches!(self, ModelKind::Seed001)
    }
}

impl std::fmt::Display for ModelKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for ModelKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        ModelKind::ALL
            .into_iter()
            .find(|k| k.as_str() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = ModelKind::ALL.iter().map(|k| k.as_str()).collect();
                format!("unknown model {s:?} (expected {})", names.join(", "))
            })
    }
}

/// The uncertainty of a predicted state, from models that can give one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct StateUncertainty {
    /// Covariance of the spin-axis error in the local tangent plane at the predicted
    /// axis, components (east = direction of increasing α, north = increasing δ), rad².
    pub axis_cov_rad2: [[f64; 2]; 2],
    /// Variance of the spin rate W, rpm².
    pub w_var_rpm2: f64,
}

/// A predicted state at 00:00 UTC of a date (edge units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PredictedState {
    /// Date (00:00 UTC).
    pub date: NaiveDate,
    /// Spin-axis right ascension α (deg).
    pub alpha_deg: f64,
    /// Spin-axis declination δ (deg).
    pub delta_deg: f64,
    /// Spin rate W (rpm).
    pub w_rpm: f64,
    /// The state's uncertainty; `None` for models that give none.
    pub uncertainty: Option<StateUncertainty>,
}

impl PredictedState {
    /// The state at 00:00 UTC of `date` from a propagated spin state (α, δ in rad, W in
    /// rad/s): α wrapped into [0°, 360°), δ in degrees, W in rpm, without uncertainty.
    pub fn from_propagated(date: NaiveDate, alpha_rad: f64, delta_rad: f64, w_rad_s: f64) -> Self {
        PredictedState {
            date,
            alpha_deg: crate::units::wrap_360_deg(alpha_rad.to_degrees()),
            delta_deg: delta_rad.to_degrees(),
            w_rpm: crate::units::rpm_from_rad_s(w_rad_s),
            uncertainty: None,
        }
    }
}

/// What one prediction returns: the states at the dates asked, and what the model fitted.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelPrediction {
    /// States at the requested dates, in order.
    pub states: Vec<PredictedState>,
    /// The fit as JSON for the evaluation report (with its one-line `summary`), if the
    /// model fits anything.
    pub fit: Option<serde_json::Value>,
    /// The fitted parameters in the run-metadata shape, if the model fits anything.
    pub parameters: Option<ParameterEstimate>,
    /// Notes on this prediction (e.g. the parameters it used), for the run's notes.
    pub notes: Vec<String>,
    /// TD88 was extrapolated above its 750 km fit limit along part of the orbit.
    pub td88_extrapolated: bool,
    /// Why `states` stops before the last requested date, when it does (a day step that
    /// failed); `None` when every requested date is predicted.
    pub cut_reason: Option<String>,
}

/// The torque parameters one `combined` or `filter` prediction used (edge units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct ParameterEstimate {
    /// Fitted on records strictly before this date (the first day it predicts).
    pub cutoff: NaiveDate,
    /// Record pairs fitted (`combined`; 0: the fit was refused), or steps from one record
    /// to the next that the filter's pass scored (`filter`).
    pub pairs: usize,
    /// The estimated parameters with standard errors (empty when refused).
    pub estimates: Vec<NamedEstimate>,
    /// Residual dipole along the spin axis used (A·m²; a priori 0 when refused).
    pub dipole_z_a_m2: f64,
    /// Eddy-current coefficient used (m⁴/Ω).
    pub eddy_m4_ohm: f64,
    /// Spin-rate correction from the current arc's recent residuals (rpm/day; 0 = none;
    /// the filter carries its spin-rate torque in its state instead).
    pub spin_rate_correction_rpm_per_day: f64,
    /// RMS of the fit's axis residuals (deg), if fitted by least squares.
    pub rms_angle_deg: Option<f64>,
    /// Why the fit was refused, if it was.
    pub refused: Option<String>,
    /// Warnings of the fit (poorly determined or unphysical parameters).
    pub warnings: Vec<String>,
}

/// One estimated parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct NamedEstimate {
    /// Name with unit suffix (`dipole_z_a_m2`, `eddy_m4_ohm`, …).
    pub name: String,
    /// Value.
    pub value: f64,
    /// Standard error.
    pub standard_error: f64,
}

impl From<&crate::estimate::Estimate> for NamedEstimate {
    fn from(e: &crate::estimate::Estimate) -> Self {
        NamedEstimate {
            name: e.name.to_owned(),
            value: e.value,
            standard_error: e.standard_error,
        }
    }
}

/// Errors of a model.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// The history holds no record to start from.
    #[error("no record before {cutoff} to predict from")]
    EmptyHistory {
        /// The history's cutoff.
        cutoff: NaiveDate,
    },
    /// A requested date is before the start record.
    #[error("cannot predict {date}: it is before the start record of {start}")]
    DateBeforeStart {
        /// The requested date.
        date: NaiveDate,
        /// The start record's date.
        start: NaiveDate,
    },
    /// The `seed001` model needs space weather for a date and none is given.
    #[error(
        "no space weather for {date}: import a table covering it (`spinaxis space-weather import FILE`, `POST /api/v1/space-weather`), give one to this run (`--space-weather FILE`), or override it (the request's `space_weather_override`)"
    )]
    MissingSpaceWeather {
        /// The day lacking space weather.
        date: NaiveDate,
    },
    /// The `seed001-as-published` model has no published calibration for this satellite.
    #[error(
        "model seed001-as-published has no published drag strength for {satellite} (only SCD1 and SCD2)"
    )]
    NoPublishedCalibration {
        /// Satellite name.
        satellite: String,
    },
    /// The physics failed on a day (e.g. the orbit left TD88's range).
    #[error("propagation of {date} failed: {message}")]
    Physics {
        /// The day being propagated.
        date: NaiveDate,
        /// The physics error.
        message: String,
    },
    /// The estimation layer failed (field model, propagation, satellite data).
    #[error(transparent)]
    Estimate(EstimateError),
    /// The prediction was cancelled through its [`Work`] handle.
    #[error(transparent)]
    Cancelled(#[from] Cancelled),
}

impl From<EstimateError> for ModelError {
    /// A cancelled estimation is a cancelled prediction; every other estimation error is
    /// [`ModelError::Estimate`].
    fn from(e: EstimateError) -> Self {
        match e {
            EstimateError::Cancelled(c) => ModelError::Cancelled(c),
            other => ModelError::Estimate(other),
        }
    }
}

/// A prediction model: predicts from the last record of `history` to each of `dates`
/// (increasing, none before that record), seeing nothing but `history` and the context
/// it was built with.
pub trait Predictor: Send + Sync {
    /// Which model this is.
    fn kind(&self) -> ModelKind;
    /// The prediction. A model whose prediction takes more than a moment checks `work`
    /// inside its loops and returns [`ModelError::Cancelled`] once it is cancelled.
    fn predict(
        &self,
        history: &History,
        dates: &[NaiveDate],
        work: &Work,
    ) -> Result<ModelPrediction, ModelError>;
}

/// The record a prediction of `dates` starts from: the history's last one, provided no
/// requested date is before it.
pub fn start_record<'h>(
    history: &'h History,
    dates: &[NaiveDate],
) -> Result<&'h DailyRecord, ModelError> {
    let start = history.last().ok_or(ModelError::EmptyHistory {
        cutoff: history.cutoff(),
    })?;
    match dates.iter().find(|d| **d < start.date) {
        Some(&date) => Err(ModelError::DateBeforeStart {
            date,
            start: start.date,
        }),
        None => Ok(start),
    }
}

/// What a model is built with besides its kind: the satellite, the space weather, the
/// records whose orbital elements it may use, and the `combined` fit's settings.
#[derive(Debug, Clone, Copy)]
pub struct ModelContext<'a> {
    /// The satellite.
    pub satellite: &'a Satellite,
    /// Space weather by date (TD88, `seed001` only).
    pub space_weather: &'a [SpaceWeatherPeriod],
    /// Space weather for every day instead of the table.
    pub space_weather_override: Option<SpaceWeather>,
    /// Records whose orbital elements (where they carry any) give the orbit of their
    /// days: `seed001`'s a, e, I from them on, and the orbit the spin-averaged
    /// propagation of `combined` and `filter` starts from
    /// ([`SatelliteModel::with_orbit_records`]).
    pub orbit_records: &'a [DailyRecord],
    /// What `combined` fits.
    pub fit: FitConfig,
    /// Degree of the IGRF field of `combined` (1 = tilted dipole … 13).
    pub field_degree: usize,
}

impl<'a> ModelContext<'a> {
    /// A context with no space weather, no orbit records and the default fit.
    pub fn new(satellite: &'a Satellite) -> Self {
        Self {
            satellite,
            space_weather: &[],
            space_weather_override: None,
            orbit_records: &[],
            fit: FitConfig::default(),
            field_degree: IGRF_MAX_DEGREE,
        }
    }
}

/// Builds the model `kind` in `context`.
pub fn build(kind: ModelKind, context: &ModelContext) -> Result<Box<dyn Predictor>, ModelError> {
    Ok(match kind {
        ModelKind::Persistence => Box::new(Persistence),
        ModelKind::Trend => Box::new(Trend),
        ModelKind::Seed001 => Box::new(Seed001::corrected(
            context.satellite,
            context.space_weather,
            context.space_weather_override,
            context.orbit_records,
        )),
        ModelKind::Seed001AsPublished => Box::new(Seed001::as_published(
            context.satellite,
            context.orbit_records,
        )?),
        ModelKind::Combined => Box::new(Combined {
            model: SatelliteModel::from_satellite(
                context.satellite,
                IgrfModel::bundled().map_err(EstimateError::from)?,
                context.field_degree,
            )?
            .with_orbit_records(context.orbit_records)?,
            config: context.fit,
        }),
        ModelKind::Filter => Box::new(filter::shared_filter(context)?),
    })
}

mod combined;
mod filter;
mod persistence;
pub mod seed001;
mod trend;

pub use combined::Combined;
pub use filter::{set_compute_threads, shared_filter};
pub use persistence::Persistence;
pub use seed001::Seed001;
pub use trend::Trend;

#[cfg(test)]
mod tests;
