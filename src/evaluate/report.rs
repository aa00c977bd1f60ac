//! One evaluation request on one satellite's data, computed the same way wherever it is
//! asked for (`spinaxis evaluate`, `GET /api/v1/satellites/{name}/evaluation`, a job):
//! the model under evaluation beside `seed001` (and `combined` for `filter`), with the
//! baselines `persistence` and `trend` that [`super::evaluate`] adds, on the same days.
//! The [`EvaluationReport`] it returns is serialised as it is by every caller.

use crate::domain::{DailyRecord, Satellite, SpaceWeatherPeriod};
use crate::estimate::filter::FilterPredictor;
use crate::estimate::{EstimateError, FitConfig, SatelliteModel};
use crate::model::{ModelContext, ModelError, ModelKind, Predictor, build};
use crate::physics::igrf::{IGRF_MAX_DEGREE, IgrfModel};
use crate::predict::Mode;
use crate::work::{Cancelled, Work};
use chrono::NaiveDate;
use serde::Serialize;
use thiserror::Error;

use super::uncertainty::{LeadUncertaintyScore, score_uncertainty};
use super::{Evaluation, evaluate, left_out_days, tasks};

/// Default forecast lead scored from each start record in [`Mode::Forecast`] (days).
pub const DEFAULT_EVALUATION_HORIZON_DAYS: u32 = 7;
/// Default length of the record window each fit uses (days before the prediction).
pub const DEFAULT_FIT_WINDOW_DAYS: i64 = 14;
/// Longest record window a fit may use (days): ten years, beyond which the torques a fit
/// holds constant are not (the geomagnetic field's secular variation, the orbit's decay)
/// and the window's date arithmetic would leave the calendar.
pub const MAX_FIT_WINDOW_DAYS: i64 = 3653;

/// What to evaluate (the command line's flags and the API's query parameters).
#[derive(Debug, Clone, PartialEq)]
pub struct EvaluationRequest {
    /// The model under evaluation.
    pub model: ModelKind,
    /// Daily-update, no-update or forecast (rolling origin).
    pub mode: Mode,
    /// The first prediction starts from the record of this date.
    pub from: NaiveDate,
    /// Last scored date.
    pub to: NaiveDate,
    /// Forecast mode: days ahead scored from each start record, in [1, 366].
    pub horizon_days: u32,
    /// Days of records before each prediction that the fit uses (≥ 1).
    pub fit_window_days: i64,
    /// Also fit a constant torque bias.
    pub fit_bias: bool,
    /// Also fit the solar-radiation torque coefficient κ.
    pub fit_srp: bool,
    /// Apply the short-memory axial-torque correction from recent spin-rate residuals.
    pub spin_rate_memory: bool,
    /// Degree of the IGRF field (1 = tilted dipole … 13).
    pub field_degree: usize,
}

impl EvaluationRequest {
    /// `model` in `mode` over [`from`, `to`] with every other setting at its default.
    pub fn new(model: ModelKind, mode: Mode, from: NaiveDate, to: NaiveDate) -> Self {
        Self {
            model,
            mode,
            from,
            to,
            horizon_days: DEFAULT_EVALUATION_HORIZON_DAYS,
            fit_window_days: DEFAULT_FIT_WINDOW_DAYS,
            fit_bias: false,
            fit_srp: false,
            spin_rate_memory: true,
            field_degree: IGRF_MAX_DEGREE,
        }
    }
}

/// The report: the evaluation of every model compared and, for `filter`, the scores of
/// its uncertainty by lead (the fraction of scored days inside its 68 % and 90 %
/// regions, the log predictive density). `spinaxis evaluate --format json` prints it and
/// the API returns it.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct EvaluationReport {
    /// `{"satellite", "mode", "from", "to", "models"}`.
    #[serde(flatten)]
    pub evaluation: Evaluation,
    /// The filter's uncertainty scores by lead (only when `filter` is evaluated): per
    /// lead, the fractions of scored days inside its 68 % and 90 % regions and the mean
    /// log predictive density.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Vec<Object>>)]
    pub filter_uncertainty: Option<Vec<LeadUncertaintyScore>>,
}

/// Why an evaluation cannot be made.
#[derive(Debug, Error)]
pub enum EvaluationError {
    /// A setting is out of range or the dates do not fit the records.
    #[error("{field}: {message}")]
    Invalid {
        /// The setting (`from`, `to`, `horizon_days`, `fit_window_days`, `field_degree`).
        field: &'static str,
        /// What is wrong, with the value.
        message: String,
    },
    /// The satellite has no records.
    #[error("no records for {satellite}")]
    NoRecords {
        /// Its name.
        satellite: String,
    },
    /// A model failed.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The evaluation was cancelled.
    #[error(transparent)]
    Cancelled(#[from] Cancelled),
}

/// A cancelled model is a cancelled evaluation, not a model's failure.
fn cancelled_or_model(e: ModelError) -> EvaluationError {
    match e {
        ModelError::Cancelled(c) => EvaluationError::Cancelled(c),
        other => EvaluationError::Model(other),
    }
}

fn invalid(field: &'static str, message: String) -> EvaluationError {
    EvaluationError::Invalid { field, message }
}

/// Checks the request against the records: `from < to`, the horizon and the fit window
/// in range, `from` a record date and the range overlapping the records.
pub fn check_request(
    satellite: &Satellite,
    records: &[DailyRecord],
    request: &EvaluationRequest,
) -> Result<(), EvaluationError> {
    if request.from >= request.to {
        return Err(invalid(
            "to",
            format!("from {} must be before to {}", request.from, request.to),
        ));
    }
    if !(1..=crate::predict::MAX_HORIZON_DAYS).contains(&request.horizon_days) {
        return Err(invalid(
            "horizon_days",
            format!(
                "{} must be in [1, {}]",
                request.horizon_days,
                crate::predict::MAX_HORIZON_DAYS
            ),
        ));
    }
    if !(1..=MAX_FIT_WINDOW_DAYS).contains(&request.fit_window_days) {
        return Err(invalid(
            "fit_window_days",
            format!(
                "{} must be in [1, {MAX_FIT_WINDOW_DAYS}]",
                request.fit_window_days
            ),
        ));
    }
    if !(1..=IGRF_MAX_DEGREE).contains(&request.field_degree) {
        return Err(invalid(
            "field_degree",
            format!("{} must be in [1, {IGRF_MAX_DEGREE}]", request.field_degree),
        ));
    }
    let (first, last) = match (records.first(), records.last()) {
        (Some(f), Some(l)) => (f.date, l.date),
        _ => {
            return Err(EvaluationError::NoRecords {
                satellite: satellite.name.clone(),
            });
        }
    };
    if request.to < first || request.from > last {
        return Err(invalid(
            "from",
            format!(
                "the range {} to {} does not overlap the records ({first} to {last})",
                request.from, request.to
            ),
        ));
    }
    if !records.iter().any(|r| r.date == request.from) {
        // An evaluation starts from a record: name the nearest ones.
        let before = records.iter().rev().find(|r| r.date < request.from);
        let after = records.iter().find(|r| r.date > request.from);
        let nearest = [before, after]
            .into_iter()
            .flatten()
            .map(|r| r.date.to_string())
            .collect::<Vec<_>>()
            .join(" or ");
        return Err(invalid(
            "from",
            format!(
                "{} has no record: an evaluation starts from a record date (the nearest: {nearest})",
                request.from
            ),
        ));
    }
    Ok(())
}

/// Evaluates `request.model` on `records` (chronological) of `satellite` with the
/// space weather `space_weather`, beside `seed001`, `persistence` and `trend` (and
/// `combined` for `filter`); every fit sees only the records strictly before the days it
/// is scored on. `work` sees every model's progress and may cancel it.
pub fn run_evaluation(
    satellite: &Satellite,
    records: &[DailyRecord],
    space_weather: &[SpaceWeatherPeriod],
    request: &EvaluationRequest,
    work: &Work,
) -> Result<EvaluationReport, EvaluationError> {
    check_request(satellite, records, request)?;
    work.check()?;
    let context = ModelContext {
        space_weather,
        orbit_records: records,
        fit: FitConfig {
            bias: request.fit_bias,
            solar_radiation: request.fit_srp,
            window_days: request.fit_window_days,
            spin_rate_memory: request.spin_rate_memory,
            ..FitConfig::default()
        },
        field_degree: request.field_degree,
        ..ModelContext::new(satellite)
    };
    // The filter is kept as itself so that its uncertainty can be scored on the same
    // passes (they are cached inside it).
    let filter = if request.model == ModelKind::Filter {
        let igrf = IgrfModel::bundled()
            .map_err(EstimateError::from)
            .map_err(ModelError::from)?;
        Some(FilterPredictor::new(
            SatelliteModel::from_satellite(satellite, igrf, request.field_degree)
                .and_then(|m| m.with_orbit_records(records))
                .map_err(ModelError::from)?,
        ))
    } else {
        None
    };
    // The model asked for, beside seed001 (`evaluate` adds persistence and trend), and
    // beside combined for the filter.
    let mut kinds = Vec::new();
    if filter.is_none() {
        kinds.push(request.model);
    } else {
        kinds.push(ModelKind::Combined);
    }
    if request.model != ModelKind::Seed001 {
        kinds.push(ModelKind::Seed001);
    }
    let models = kinds
        .into_iter()
        .map(|k| build(k, &context))
        .collect::<Result<Vec<_>, _>>()?;
    let mut predictors: Vec<&dyn Predictor> = Vec::new();
    if let Some(f) = &filter {
        predictors.push(f);
    }
    predictors.extend(models.iter().map(|m| m.as_ref()));
    // The filter's uncertainty is scored after the models: the last tenth of the work.
    let models_share = if filter.is_some() { 0.9 } else { 1.0 };
    let evaluation = evaluate(
        &satellite.name,
        &predictors,
        records,
        request.mode,
        request.horizon_days,
        request.from,
        request.to,
        &work.part(0.0, models_share),
    )
    .map_err(cancelled_or_model)?;
    let filter_uncertainty = match &filter {
        Some(f) => Some(
            score_uncertainty(
                f,
                records,
                request.mode,
                request.horizon_days,
                request.from,
                request.to,
                &left_out_days(
                    records,
                    &tasks(
                        records,
                        request.mode,
                        request.horizon_days,
                        request.from,
                        request.to,
                    ),
                    &evaluation.left_out,
                ),
                &work.part(models_share, 1.0 - models_share),
            )
            .map_err(ModelError::from)
            .map_err(cancelled_or_model)?,
        ),
        None => None,
    };
    work.report(1.0, &format!("{}: evaluated", satellite.name));
    Ok(EvaluationReport {
        evaluation,
        filter_uncertainty,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn date(s: &str) -> NaiveDate {
        s.parse().unwrap()
    }

    /// A start that is no record date is refused naming the records on either side of
    /// it; a range outside the records says so.
    #[test]
    fn a_start_without_a_record_names_the_nearest_record_dates() {
        let sat = crate::bundled::satellite("SCD1").unwrap();
        let mut records = crate::bundled::records("SCD1").unwrap();
        records.retain(|r| r.date != date("1993-08-10"));
        let check = |from: &str, to: &str| {
            let request =
                EvaluationRequest::new(ModelKind::Seed001, Mode::NoUpdate, date(from), date(to));
            match check_request(&sat, &records, &request) {
                Err(EvaluationError::Invalid { field, message }) => (field, message),
                other => panic!("{from}..{to}: {other:?}"),
            }
        };
        let (field, message) = check("1993-08-10", "1993-08-20");
        assert_eq!(field, "from");
        assert!(
            message.contains("1993-08-10 has no record")
                && message.contains("the nearest: 1993-08-09 or 1993-08-11"),
            "{message}"
        );
        let (field, message) = check("2001-01-01", "2001-01-03");
        assert_eq!(field, "from");
        assert!(
            message.contains("does not overlap the records (1993-07-24 to 1993-09-01)"),
            "{message}"
        );
        let request = EvaluationRequest::new(
            ModelKind::Seed001,
            Mode::NoUpdate,
            date("1993-08-11"),
            date("1993-08-20"),
        );
        assert!(check_request(&sat, &records, &request).is_ok());
    }

    /// A fit window outside [1, MAX_FIT_WINDOW_DAYS] days is refused naming the field,
    /// before any fit's date arithmetic could leave the calendar.
    #[test]
    fn a_fit_window_beyond_ten_years_is_refused_naming_the_field() {
        let sat = crate::bundled::satellite("SCD1").unwrap();
        let records = crate::bundled::records("SCD1").unwrap();
        let mut request = EvaluationRequest::new(
            ModelKind::Combined,
            Mode::DailyUpdate,
            date("1993-08-11"),
            date("1993-08-20"),
        );
        for days in [0, MAX_FIT_WINDOW_DAYS + 1, 1_000_000_000] {
            request.fit_window_days = days;
            match check_request(&sat, &records, &request) {
                Err(EvaluationError::Invalid { field, .. }) => assert_eq!(field, "fit_window_days"),
                other => panic!("{days} days: {other:?}"),
            }
        }
        request.fit_window_days = MAX_FIT_WINDOW_DAYS;
        assert!(check_request(&sat, &records, &request).is_ok());
    }
}
