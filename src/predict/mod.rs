//! The daily spin-axis prediction engine of seed 001 §3.7.1, over a satellite's
//! chronological daily records.
//!
//! [`predict`] is a pure function of (satellite, records, space weather, options) → a
//! [`PredictionRun`]: no IO, no clock. The CLI, the REST service and the nightly jobs all
//! call it and serialise its input ([`PredictOptions`]) and output ([`PredictionRun`])
//! verbatim.
//!
//! # Algorithm (seed 001 §3.7.1, ERRATA 14)
//! A day is propagated from 00:00 UTC to 00:00 UTC of the next day by the per-orbit
//! analytic solution ([`crate::physics::spin_analytic`]): the coefficients η_α, η_δ, ΔW are
//! recomputed at the start of every orbital period T from the current α, δ, W, Ω, ω, the
//! state advances by one period (α_n = α_(n−1) + η_α,n T, likewise δ and W — ERRATA 14:
//! the report's steps (80)–(88) add α_i, δ_i, W_i again, which is a slip), Ω and ω advance
//! by their J2 secular rates, and after the last whole period the remainder of the day
//! (86400 s − 14 T ≈ 2347 s) is propagated the same way. Records further apart than one
//! day are bridged day by day.
//!
//! # Modes
//! - [`Mode::DailyUpdate`]: the prediction for each record date starts from the previous
//!   record (its α, δ, W and its orbit) — seed 001 step 11a.
//! - [`Mode::NoUpdate`]: an *arc* starts at the first selected record and propagates on
//!   (α, δ, W, Ω, ω carried by the model; a, e, I refreshed from the records that carry
//!   elements) — seed 001 §3.7.3 and step 11b. A record marked as following an attitude
//!   manoeuvre starts a new arc from itself.
//!
//! Both modes end with `horizon_days` forecast rows: the days after the last selected
//! record, propagated day by day from that record (daily-update) or from the current arc's
//! state (no-update); their recorded fields are empty. `from`/`to` select records only: the
//! forecast always follows the last selected record.
//!
//! # Orbital elements
//! Where a record carries elements they are used (daily-update: all six at the record's
//! epoch; no-update: a, e, I). Where it carries none — the bundled seed 001 Tables 1–2
//! carry none — the elements at the record's 00:00 UTC are derived from the satellite's
//! reference elements by J2 secular propagation (Ω̇ ≈ −6.1 °/day, ω̇ ≈ +10.4 °/day for
//! SCD1/SCD2), and [`RunMetadata`] says how many records this was done for.
//!
//! # Restart rows (first day, manoeuvres) and the statistics
//! The run's first record is the starting point, not a prediction: it has no row. A
//! manoeuvre record *has* a row holding the prediction carried from before the manoeuvre
//! (it shows how far the manoeuvre moved the axis), with `manoeuvre = true`; it is left out
//! of every statistic and flag count, and the summary says how many rows were left out.
//! Seed 001's Tables 4 and 6 differ: they print a zero row for the first day and for each
//! manoeuvre day (Table 5 shows the record itself as the "prediction" there) and count
//! those zeros in their means and sample standard deviations (ERRATA 17), which pulls the
//! published means towards zero (Table 6's θ: 6 zeros in 39 rows). One exception, found by
//! recomputing the table: Table 4's θ statistic (0.3965 ± 0.1256°) is over the 38 days
//! 25/07–31/08 *without* its first-day zero. The validation tests recompute the report's
//! statistics its way from our rows when they compare with those tables.
//!
//! # Models
//! The states come from the run's model ([`crate::model`], one implementation each):
//! each prediction is made from [`crate::estimate::History::strictly_before`] its first
//! predicted day — one per record in daily-update, one per arc in no-update.
//! - `seed001` (default): the corrected physics — mean drag along the perigee velocity
//!   direction (ERRATA 12), TD88 density in its corrected form (ERRATA 15) from the
//!   space-weather inputs, the satellite's own cross-section S and C_D.
//! - `seed001-as-published`: eq. (42) as printed, with the effective drag strength ρS that
//!   reproduces the report's daily increments (ERRATA 16: 1.42×10⁻¹⁰ kg/m for SCD1,
//!   2.33×10⁻¹¹ kg/m for SCD2). It exists to validate the engine's machinery against the
//!   report's tables; its ρS is unphysical (cross-sections of hundreds to thousands of m²).
//! - `persistence`, `trend`, `combined`: see [`crate::model`].

mod engine;
pub mod mode;
pub mod stats;
pub mod uncertainty;

pub use engine::{
    RecordSunAspect, no_update_arc_start, predict, predict_bundled, predict_with_model,
};
pub use mode::Mode;
pub use stats::{FlagSummary, Stats};
pub use uncertainty::{RowUncertainty, row_uncertainty};

use crate::model::{ModelKind, ParameterEstimate};

use chrono::NaiveDate;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Default number of forecast days after the last record.
pub const DEFAULT_HORIZON_DAYS: u32 = 7;
/// Longest forecast accepted (days).
pub const MAX_HORIZON_DAYS: u32 = 366;
/// Largest allowed gap between recorded θ' and θ' of the recorded axis with our Sun
/// before `record_sun_aspect_inconsistent` is raised (deg).
pub const RECORD_SUN_ASPECT_CONSISTENCY_DEG: f64 = 0.5;

/// Space weather applied to every day of a run, replacing the per-date table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SpaceWeatherOverride {
    /// Daily F10.7 (sfu).
    pub f107_sfu: f64,
    /// 81-day mean F10.7 (sfu).
    pub f107_81d_sfu: f64,
    /// Kp (0–9).
    pub kp: f64,
}

/// What to predict.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PredictOptions {
    /// `daily-update` or `no-update`.
    #[schema(value_type = String, example = "daily-update")]
    pub mode: Mode,
    /// Model (default `seed001`).
    #[serde(default)]
    pub model: ModelKind,
    /// First record date used (inclusive; default: the first record). The first selected
    /// record is the starting point and gets no row.
    #[serde(default)]
    pub from: Option<NaiveDate>,
    /// Last record date used (inclusive; default: the last record).
    #[serde(default)]
    pub to: Option<NaiveDate>,
    /// Forecast days after the last selected record (default 7, at most 366).
    #[serde(default = "default_horizon_days")]
    pub horizon_days: u32,
    /// Space weather for every day, instead of the table passed to [`predict`].
    #[serde(default)]
    pub space_weather_override: Option<SpaceWeatherOverride>,
}

fn default_horizon_days() -> u32 {
    DEFAULT_HORIZON_DAYS
}

impl PredictOptions {
    /// Options for `mode` with every other field at its default.
    pub fn new(mode: Mode) -> Self {
        Self {
            mode,
            model: ModelKind::default(),
            from: None,
            to: None,
            horizon_days: DEFAULT_HORIZON_DAYS,
            space_weather_override: None,
        }
    }
}

/// One day of a run: the prediction, the record (when there is one) and the comparison.
///
/// Differences are predicted − recorded; `d_alpha_deg` is wrapped into (−180°, 180°].
/// Forecast rows (after the last record) have every `rec_*` and `d_*` field empty.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct PredictionRow {
    /// Day (UTC); the values are at 00:00 UTC.
    pub date: NaiveDate,
    /// Predicted spin-axis right ascension α (deg, [0, 360)).
    pub alpha_deg: f64,
    /// Predicted declination δ (deg).
    pub delta_deg: f64,
    /// Predicted spin rate W (rpm).
    pub w_rpm: f64,
    /// Solar aspect angle θ' of the predicted axis (deg), seed 001 eqs. (68)–(74).
    pub sun_aspect_deg: f64,
    /// Recorded α (deg).
    pub rec_alpha_deg: Option<f64>,
    /// Recorded δ (deg).
    pub rec_delta_deg: Option<f64>,
    /// Recorded W (rpm).
    pub rec_w_rpm: Option<f64>,
    /// θ' as recorded by the control centre (deg).
    pub rec_sun_aspect_deg: Option<f64>,
    /// θ' of the recorded axis with our Sun (deg).
    pub rec_axis_sun_aspect_deg: Option<f64>,
    /// α predicted − recorded (deg, wrapped into (−180, 180]).
    pub d_alpha_deg: Option<f64>,
    /// δ predicted − recorded (deg).
    pub d_delta_deg: Option<f64>,
    /// W predicted − recorded (rpm).
    pub d_w_rpm: Option<f64>,
    /// θ' predicted − θ' recorded by the control centre (deg).
    pub d_sun_aspect_deg: Option<f64>,
    /// Pointing error θ: angle between the predicted and the recorded axis (deg), seed 001
    /// eqs. (61)–(67).
    pub pointing_error_deg: Option<f64>,
    /// The record follows an attitude manoeuvre: the row is kept but left out of the
    /// statistics and flag counts.
    pub manoeuvre: bool,
    /// Predicted θ' outside the satellite's band.
    pub sun_aspect_out_of_band: bool,
    /// θ above the satellite's angular tolerance.
    pub pointing_error_exceeded: bool,
    /// |ΔW| above the satellite's spin-rate tolerance.
    pub spin_rate_error_exceeded: bool,
    /// Recorded θ' more than 0.5° (`RECORD_SUN_ASPECT_CONSISTENCY_DEG`) from
    /// `rec_axis_sun_aspect_deg`.
    pub record_sun_aspect_inconsistent: bool,
    /// Half-angle of the cone about the predicted axis holding 90 % of its error
    /// distribution (deg); empty for models that give no uncertainty.
    #[serde(default)]
    pub axis_cone_90_deg: Option<f64>,
    /// σ of the predicted spin rate W (rpm); empty for models that give no uncertainty.
    #[serde(default)]
    pub w_sigma_rpm: Option<f64>,
    /// σ of the predicted solar aspect θ' (deg), linearised from the axis covariance and
    /// the day's Sun direction; empty for models that give no uncertainty.
    #[serde(default)]
    pub sun_aspect_sigma_deg: Option<f64>,
    /// Probability (0–1) that θ' lies outside the satellite's band that day (θ' Gaussian
    /// with the predicted mean and σ); empty for models that give no uncertainty.
    #[serde(default)]
    pub sun_aspect_out_of_band_probability: Option<f64>,
    /// Axis error covariance in the local tangent plane, east–east component (east =
    /// increasing α; rad²); empty for models that give no uncertainty.
    #[serde(default)]
    pub axis_cov_east_rad2: Option<f64>,
    /// Axis error covariance, east–north component (north = increasing δ; rad²).
    #[serde(default)]
    pub axis_cov_east_north_rad2: Option<f64>,
    /// Axis error covariance, north–north component (rad²).
    #[serde(default)]
    pub axis_cov_north_rad2: Option<f64>,
}

impl PredictionRow {
    /// True for forecast rows (no record on that date).
    pub fn is_forecast(&self) -> bool {
        self.rec_alpha_deg.is_none()
    }

    /// Sets the row's uncertainty fields from `u`.
    pub fn set_uncertainty(&mut self, u: &RowUncertainty) {
        self.axis_cone_90_deg = Some(u.axis_cone_90_deg);
        self.w_sigma_rpm = Some(u.w_sigma_rpm);
        self.sun_aspect_sigma_deg = Some(u.sun_aspect_sigma_deg);
        self.sun_aspect_out_of_band_probability = Some(u.sun_aspect_out_of_band_probability);
        self.axis_cov_east_rad2 = Some(u.axis_cov_rad2[0][0]);
        self.axis_cov_east_north_rad2 = Some(u.axis_cov_rad2[0][1]);
        self.axis_cov_north_rad2 = Some(u.axis_cov_rad2[1][1]);
    }

    /// The axis covariance (east, north; rad²), when the row carries one.
    pub fn axis_cov_rad2(&self) -> Option<[[f64; 2]; 2]> {
        let (ee, en, nn) = (
            self.axis_cov_east_rad2?,
            self.axis_cov_east_north_rad2?,
            self.axis_cov_north_rad2?,
        );
        Some([[ee, en], [en, nn]])
    }
}

/// Flagged-day counts of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, utoipa::ToSchema)]
pub struct FlagCounts {
    /// Rows with `sun_aspect_out_of_band`.
    pub sun_aspect_out_of_band: FlagSummary,
    /// Rows with `pointing_error_exceeded`.
    pub pointing_error_exceeded: FlagSummary,
    /// Rows with `spin_rate_error_exceeded`.
    pub spin_rate_error_exceeded: FlagSummary,
    /// Rows with `record_sun_aspect_inconsistent`.
    pub record_sun_aspect_inconsistent: FlagSummary,
}

/// Statistics of a run over its record rows that do not follow a manoeuvre (forecast rows
/// count only towards `flags.sun_aspect_out_of_band`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Summary {
    /// Rows compared with a record (manoeuvre rows included).
    pub record_rows: usize,
    /// Forecast rows.
    pub forecast_rows: usize,
    /// Manoeuvre rows left out of the statistics and flag counts.
    pub manoeuvre_rows_excluded: usize,
    /// Δα (deg).
    pub d_alpha_deg: Stats,
    /// Δδ (deg).
    pub d_delta_deg: Stats,
    /// ΔW (rpm).
    pub d_w_rpm: Stats,
    /// Δθ' predicted − recorded (deg); rows whose record has no θ' are skipped.
    pub d_sun_aspect_deg: Stats,
    /// Pointing error θ (deg).
    pub pointing_error_deg: Stats,
    /// Flagged days.
    pub flags: FlagCounts,
}

/// How the run was computed (what was assumed or derived).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, utoipa::ToSchema)]
pub struct RunMetadata {
    /// First and last selected record dates.
    pub first_record: Option<NaiveDate>,
    /// Last selected record date.
    pub last_record: Option<NaiveDate>,
    /// Records whose own orbital elements were used.
    pub records_with_elements: usize,
    /// Records whose elements were derived from the reference elements by J2 secular
    /// propagation.
    pub records_with_derived_elements: usize,
    /// Epoch of the reference elements used for the derivation (ISO 8601, UTC).
    pub reference_epoch: String,
    /// Where the space weather came from: "table" or "override".
    pub space_weather_source: String,
    /// Effective drag strength ρS of the `seed001-as-published` model (kg/m), if used.
    pub as_published_rho_s_kg_m: Option<f64>,
    /// Human-readable notes: derived elements, assumptions, approximations.
    pub notes: Vec<String>,
    /// `combined` only: the parameters of every prediction, each fitted on the records
    /// strictly before its `cutoff`, with standard errors. Empty for the other
    /// models and in runs stored before this field existed.
    #[serde(default)]
    pub parameter_estimates: Vec<ParameterEstimate>,
    /// The days whose orbital elements were propagated by SGP4 from an imported element
    /// set (TLE or OMM), each with the set's epoch and source; they count among
    /// `records_with_elements`. Empty when no set was used.
    #[serde(default)]
    pub element_sets: Vec<crate::elements::ElementSetUse>,
}

impl RunMetadata {
    /// Records which element set gave each selected day's elements (the uses of
    /// [`crate::elements::fill_records`] within the run's records), with a note.
    pub fn record_element_sets(&mut self, uses: &[crate::elements::ElementSetUse]) {
        let used: Vec<_> = uses
            .iter()
            .filter(|u| {
                self.first_record.is_none_or(|f| u.date >= f)
                    && self.last_record.is_none_or(|l| u.date <= l)
            })
            .cloned()
            .collect();
        if let (Some(first), Some(last)) = (used.first(), used.last()) {
            let mut epochs: Vec<&str> = used.iter().map(|u| u.epoch.as_str()).collect();
            epochs.sort_unstable();
            epochs.dedup();
            self.notes.push(format!(
                "orbital elements of {} records ({} – {}) propagated by SGP4 to 00:00 UTC from the nearest of {} imported element sets (osculating elements of the TEME state)",
                used.len(),
                first.date,
                last.date,
                epochs.len()
            ));
        }
        self.element_sets = used;
    }
}

/// The result of one prediction run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct PredictionRun {
    /// Satellite name.
    pub satellite: String,
    /// Mode used (`daily-update` or `no-update`).
    #[schema(value_type = String, example = "daily-update")]
    pub mode: Mode,
    /// Model used.
    pub model: ModelKind,
    /// One row per record date after the start, then the forecast rows.
    pub rows: Vec<PredictionRow>,
    /// Statistics and flag counts.
    pub summary: Summary,
    /// Assumptions and derivations.
    pub metadata: RunMetadata,
}

/// Errors of a prediction run.
#[derive(Debug, Error)]
pub enum PredictError {
    /// No satellite of that name.
    #[error("unknown satellite {name:?}")]
    UnknownSatellite {
        /// The name asked for.
        name: String,
    },
    /// `from` is after `to`.
    #[error("invalid date range: from {from} is after to {to}")]
    InvalidRange {
        /// Requested first date.
        from: NaiveDate,
        /// Requested last date.
        to: NaiveDate,
    },
    /// No record in the requested range.
    #[error("{}", empty_range(.satellite, *.from, *.to, *.first, *.last))]
    EmptyRange {
        /// Satellite name.
        satellite: String,
        /// Requested first date.
        from: Option<NaiveDate>,
        /// Requested last date.
        to: Option<NaiveDate>,
        /// First available record.
        first: Option<NaiveDate>,
        /// Last available record.
        last: Option<NaiveDate>,
    },
    /// Records are not strictly chronological.
    #[error("records not in chronological order: {date} follows {previous}")]
    NotChronological {
        /// The offending record's date.
        date: NaiveDate,
        /// The previous record's date.
        previous: NaiveDate,
    },
    /// A record cannot be used.
    #[error("record {date}: {reason}")]
    InvalidRecord {
        /// The record's date.
        date: NaiveDate,
        /// What is wrong, with the value and its unit.
        reason: String,
    },
    /// An option is out of range.
    #[error("invalid option {name}: {reason}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The model failed on the prediction that starts from `date` (missing space weather,
    /// no published calibration, a propagation failure, …).
    #[error("{error}")]
    Model {
        /// First day of the failed prediction.
        date: NaiveDate,
        /// The model's error.
        #[source]
        error: crate::model::ModelError,
    },
    /// The run was cancelled through its [`crate::work::Work`] handle.
    #[error(transparent)]
    Cancelled(#[from] crate::work::Cancelled),
}

/// The message of [`PredictError::EmptyRange`]: a satellite without records says so; one
/// whose records lie outside the range asked for names both.
fn empty_range(
    satellite: &str,
    from: Option<NaiveDate>,
    to: Option<NaiveDate>,
    first: Option<NaiveDate>,
    last: Option<NaiveDate>,
) -> String {
    if first.is_none() && last.is_none() {
        return format!("{satellite} has no records");
    }
    format!(
        "no records for {satellite} between {} and {} (records span {}..{})",
        fmt_opt(&from),
        fmt_opt(&to),
        fmt_opt(&first),
        fmt_opt(&last)
    )
}

fn fmt_opt(d: &Option<NaiveDate>) -> String {
    d.map_or_else(|| "-".to_string(), |d| d.to_string())
}

#[cfg(test)]
mod tests;
