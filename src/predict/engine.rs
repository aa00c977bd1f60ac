//! The engine proper: arcs, comparison rows and the summary. The states come from the
//! run's model ([`crate::model`]), one prediction per arc.

use super::{
    FlagCounts, MAX_HORIZON_DAYS, Mode, PredictError, PredictOptions, PredictionRow, PredictionRun,
    RECORD_SUN_ASPECT_CONSISTENCY_DEG, RunMetadata, Stats, Summary, row_uncertainty,
};
use crate::domain::{DailyRecord, Satellite, SpaceWeatherPeriod};
use crate::estimate::History;
use crate::model::seed001::as_published_rho_s_kg_m;
use crate::model::{ModelContext, ModelError, ModelKind, PredictedState, Predictor, Seed001};
use crate::physics::atmosphere::SpaceWeather;
use crate::physics::frames::wrap_pi;
use crate::physics::geometry::{pointing_error_rad, sun_aspect_angle_rad};
use crate::physics::sun::sun_position;
use crate::units::epoch_of_date;
use crate::work::Work;
use chrono::{Days, NaiveDate};

/// The engine's error for a model's failure while predicting from `date`.
fn model_error(error: ModelError, date: NaiveDate) -> PredictError {
    match error {
        ModelError::Cancelled(c) => PredictError::Cancelled(c),
        error => PredictError::Model { date, error },
    }
}

fn validate_record(r: &DailyRecord) -> Result<(), PredictError> {
    let bad = |reason: String| {
        Err(PredictError::InvalidRecord {
            date: r.date,
            reason,
        })
    };
    if !(r.alpha_deg.is_finite() && r.delta_deg.is_finite() && r.delta_deg.abs() < 90.0) {
        return bad(format!(
            "α = {} deg, δ = {} deg: δ must be inside (−90, 90) deg",
            r.alpha_deg, r.delta_deg
        ));
    }
    if !(r.w_rpm.is_finite() && r.w_rpm > 0.0) {
        return bad(format!("spin rate W = {} rpm must be > 0", r.w_rpm));
    }
    if let Some(el) = &r.elements
        && let Err(e) = el.to_kepler().validate()
    {
        return bad(e.to_string());
    }
    Ok(())
}

/// Predicts the spin axis over a satellite's records (see the [module docs](super)).
///
/// `records` must be strictly chronological. `space_weather` is used by the `seed001`
/// model unless `options.space_weather_override` is set. `work` gets the fraction of the
/// run's predictions made and cancels the run ([`PredictError::Cancelled`]).
pub fn predict(
    satellite: &Satellite,
    records: &[DailyRecord],
    space_weather: &[SpaceWeatherPeriod],
    options: &PredictOptions,
    work: &Work,
) -> Result<PredictionRun, PredictError> {
    predict_with(satellite, records, space_weather, options, false, work)
}

/// [`predict`], choosing whether TD88 is re-evaluated at every orbit (see
/// [`Seed001::with_density_per_orbit`]).
pub(super) fn predict_with(
    satellite: &Satellite,
    records: &[DailyRecord],
    space_weather: &[SpaceWeatherPeriod],
    options: &PredictOptions,
    density_per_orbit: bool,
    work: &Work,
) -> Result<PredictionRun, PredictError> {
    let override_weather = options.space_weather_override.map(|w| SpaceWeather {
        f107_sfu: w.f107_sfu,
        f107_81day_sfu: w.f107_81d_sfu,
        kp: w.kp,
    });
    let context = ModelContext {
        space_weather,
        space_weather_override: override_weather,
        orbit_records: records,
        ..ModelContext::new(satellite)
    };
    let model: Box<dyn Predictor> = match options.model {
        ModelKind::Seed001 => Box::new(
            Seed001::corrected(satellite, space_weather, override_weather, records)
                .with_density_per_orbit(density_per_orbit),
        ),
        kind => crate::model::build(kind, &context).map_err(|e| match (e, records.first()) {
            (error @ ModelError::NoPublishedCalibration { .. }, Some(first)) => {
                PredictError::Model {
                    date: first.date,
                    error,
                }
            }
            (other, _) => PredictError::InvalidOption {
                name: "model",
                reason: other.to_string(),
            },
        })?,
    };
    predict_with_model(satellite, records, options, model.as_ref(), work)
}

/// One prediction of a run: from the last record before `dates[0]`, to each of `dates`
/// (with the record of that date, if any).
struct Task<'r> {
    dates: Vec<(NaiveDate, Option<&'r DailyRecord>)>,
}

/// The run's predictions: one per record (daily-update) or one per arc (no-update), the
/// forecast days after the last selected record appended to the last one (no-update) or
/// predicted from the last record (daily-update).
fn tasks<'r>(mode: Mode, selected: &[&'r DailyRecord], forecast: &[NaiveDate]) -> Vec<Task<'r>> {
    let mut out: Vec<Task<'r>> = Vec::new();
    match mode {
        Mode::DailyUpdate | Mode::Forecast => {
            out.extend(selected.iter().skip(1).map(|r| Task {
                dates: vec![(r.date, Some(*r))],
            }));
            out.push(Task { dates: Vec::new() });
        }
        Mode::NoUpdate => {
            let mut current = Task { dates: Vec::new() };
            for r in selected.iter().skip(1) {
                current.dates.push((r.date, Some(*r)));
                if r.attitude_manoeuvre {
                    // The manoeuvre record's row holds the prediction carried from before;
                    // a new arc starts from the record itself.
                    out.push(std::mem::replace(&mut current, Task { dates: Vec::new() }));
                }
            }
            out.push(current);
        }
    }
    if let Some(last) = out.last_mut() {
        last.dates.extend(forecast.iter().map(|d| (*d, None)));
    }
    out.retain(|t| !t.dates.is_empty());
    out
}

/// The record a no-update run's last arc starts from, given the run's records in date
/// order: the last manoeuvre record (a manoeuvre starts a new arc from the record itself),
/// else the first record. Its forecast days after the last record are predicted from it,
/// so their lead is counted from its date. `None` without records.
pub fn no_update_arc_start(selected: &[DailyRecord]) -> Option<&DailyRecord> {
    selected
        .iter()
        .skip(1)
        .rev()
        .find(|r| r.attitude_manoeuvre)
        .or(selected.first())
}

/// [`predict`] with a given model (`options.model` is replaced by `model`'s kind).
///
/// Progress: the fraction of the run's predictions (one per record in daily-update, one
/// per arc in no-update) made, stage "predicting from <date>".
pub fn predict_with_model(
    satellite: &Satellite,
    records: &[DailyRecord],
    options: &PredictOptions,
    model: &dyn Predictor,
    work: &Work,
) -> Result<PredictionRun, PredictError> {
    work.check()?;
    if options.mode == Mode::Forecast {
        return Err(PredictError::InvalidOption {
            name: "mode",
            reason: "forecast is an evaluation mode; the engine runs daily-update or no-update"
                .into(),
        });
    }
    if let (Some(from), Some(to)) = (options.from, options.to)
        && from > to
    {
        return Err(PredictError::InvalidRange { from, to });
    }
    if options.horizon_days > MAX_HORIZON_DAYS {
        return Err(PredictError::InvalidOption {
            name: "horizon_days",
            reason: format!(
                "{} days is more than the maximum {MAX_HORIZON_DAYS}",
                options.horizon_days
            ),
        });
    }
    if let Some(w) = &options.space_weather_override {
        let ok = [w.f107_sfu, w.f107_81d_sfu]
            .iter()
            .all(|f| f.is_finite() && *f > 0.0 && *f < 1000.0)
            && w.kp.is_finite()
            && (0.0..=9.0).contains(&w.kp);
        if !ok {
            return Err(PredictError::InvalidOption {
                name: "space_weather_override",
                reason: format!(
                    "F10.7 {} / {} sfu must be in (0, 1000), Kp {} in [0, 9]",
                    w.f107_sfu, w.f107_81d_sfu, w.kp
                ),
            });
        }
    }
    for pair in records.windows(2) {
        if pair[1].date <= pair[0].date {
            return Err(PredictError::NotChronological {
                date: pair[1].date,
                previous: pair[0].date,
            });
        }
    }
    let selected: Vec<&DailyRecord> = records
        .iter()
        .filter(|r| {
            options.from.is_none_or(|f| r.date >= f) && options.to.is_none_or(|t| r.date <= t)
        })
        .collect();
    let (Some(first), Some(last)) = (selected.first().copied(), selected.last().copied()) else {
        return Err(PredictError::EmptyRange {
            satellite: satellite.name.clone(),
            from: options.from,
            to: options.to,
            first: records.first().map(|r| r.date),
            last: records.last().map(|r| r.date),
        });
    };
    for r in &selected {
        validate_record(r)?;
    }
    let kind = model.kind();
    let with_elements = selected.iter().filter(|r| r.elements.is_some()).count();
    let derived = selected.len() - with_elements;

    // Forecast: the days after the last selected record.
    let forecast = (1..=u64::from(options.horizon_days))
        .map(|k| {
            last.date
                .checked_add_days(Days::new(k))
                .ok_or_else(|| PredictError::InvalidOption {
                    name: "horizon_days",
                    reason: format!("date overflow after {}", last.date),
                })
        })
        .collect::<Result<Vec<_>, _>>()?;

    let mut rows = Vec::with_capacity(selected.len() + forecast.len());
    let mut fit_notes = Vec::new();
    let mut parameter_estimates = Vec::new();
    let mut td88_extrapolated = false;
    let tasks = tasks(options.mode, &selected, &forecast);
    let n_tasks = tasks.len();
    for (k, task) in tasks.into_iter().enumerate() {
        work.check()?;
        // The history ends with the task's start record: nothing on or after the first
        // predicted day is seen.
        let first_date = task.dates[0].0;
        let history = History::strictly_before(records, first_date);
        let part = work.part(k as f64 / n_tasks as f64, 1.0 / n_tasks as f64);
        let start_date = history.last().map_or(first_date, |r| r.date);
        part.report(0.0, &format!("predicting from {start_date}"));
        let dates: Vec<NaiveDate> = task.dates.iter().map(|(d, _)| *d).collect();
        let prediction = model
            .predict(&history, &dates, &part)
            .map_err(|e| model_error(e, first_date))?;
        part.set_fraction(1.0);
        td88_extrapolated |= prediction.td88_extrapolated;
        fit_notes.extend(prediction.notes);
        parameter_estimates.extend(prediction.parameters);
        for (state, (_, record)) in prediction.states.iter().zip(&task.dates) {
            rows.push(row_for(satellite, state, *record));
        }
    }

    let summary = summarise(&rows);
    let mut notes = Vec::new();
    if derived > 0 {
        notes.push(format!(
            "orbital elements of {derived} of {} records derived from the reference elements ({} UTC) by J2 secular propagation",
            selected.len(),
            satellite.reference_epoch
        ));
    }
    notes.push("record epochs taken at 00:00 UTC of their dates; reference mean anomaly as bundled (0 = perigee, an assumption)".into());
    let rho_s_kg_m = match kind {
        ModelKind::Seed001AsPublished => as_published_rho_s_kg_m(&satellite.name),
        _ => None,
    };
    match kind {
        ModelKind::Seed001 => {
            notes.push(format!(
                "TD88 space weather from {}",
                if options.space_weather_override.is_some() { "the run's override" } else { "the space-weather table (approximate values)" }
            ));
            if td88_extrapolated {
                notes.push("TD88 density extrapolated above its 750 km fit limit along part of the orbit".into());
            }
        }
        ModelKind::Seed001AsPublished => notes.push(format!(
            "seed 001 eq. (42) as printed with effective rho*S = {:e} kg/m (ERRATA 16; unphysical, for validation only)",
            rho_s_kg_m.unwrap_or_default()
        )),
        ModelKind::Persistence => notes.push("persistence: every prediction repeats its start record".into()),
        ModelKind::Trend => notes.push("trend: the axis keeps turning at the angular velocity of the arc's last record interval and W keeps its daily change; persistence from an arc's first record".into()),
        ModelKind::Combined => {
            notes.push("combined: residual dipole + eddy currents + gravity gradient in IGRF-14, spin-averaged; m_z and P fitted on the 14 days of records strictly before each prediction's first day, plus an axial torque from the current arc's recent spin-rate residuals".into());
        }
        ModelKind::Filter => notes.push("filter: extended Kalman filter over the spin-averaged model (axis, W, m_z, P, κ, two transverse Gauss–Markov unmodelled torques and an axial random-walk level with gated steps); hyperparameters chosen by the one-step predictive likelihood of the records strictly before each prediction; every row carries its covariance (docs/filter.md)".into()),
    }
    notes.extend(fit_notes);
    let metadata = RunMetadata {
        first_record: Some(first.date),
        last_record: Some(last.date),
        records_with_elements: with_elements,
        records_with_derived_elements: derived,
        reference_epoch: satellite
            .reference_epoch
            .format("%Y-%m-%dT%H:%M:%S")
            .to_string(),
        space_weather_source: match (kind, options.space_weather_override.is_some()) {
            (ModelKind::Seed001, true) => "override".into(),
            (ModelKind::Seed001, false) => "table".into(),
            _ => "unused".into(),
        },
        as_published_rho_s_kg_m: rho_s_kg_m,
        notes,
        parameter_estimates,
        element_sets: Vec::new(),
    };
    Ok(PredictionRun {
        satellite: satellite.name.clone(),
        mode: options.mode,
        model: kind,
        rows,
        summary,
        metadata,
    })
}

/// [`predict`] over the bundled data of a satellite (by name, case-insensitive).
pub fn predict_bundled(
    satellite_name: &str,
    options: &PredictOptions,
    work: &Work,
) -> Result<PredictionRun, PredictError> {
    let unknown = || PredictError::UnknownSatellite {
        name: satellite_name.to_string(),
    };
    let satellite = crate::bundled::satellite(satellite_name).map_err(|_| unknown())?;
    let records = crate::bundled::records(&satellite.name).map_err(|_| unknown())?;
    let weather = crate::bundled::space_weather().map_err(|e| PredictError::InvalidOption {
        name: "space_weather",
        reason: e.to_string(),
    })?;
    predict(&satellite, &records, &weather, options, work)
}

/// What a record says of the Sun by itself: θ' of the recorded axis with our Sun at
/// 00:00 UTC of its date (cos θ' = ŝ·â, seed 001 §3.6; deg), and whether the record's own
/// θ' differs from it by more than [`RECORD_SUN_ASPECT_CONSISTENCY_DEG`] — the values of a
/// row's `rec_axis_sun_aspect_deg` and `record_sun_aspect_inconsistent`, also for a
/// record a run starts from and has no row of.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordSunAspect {
    /// θ' of the recorded axis (deg).
    pub axis_sun_aspect_deg: f64,
    /// The record's θ' differs from `axis_sun_aspect_deg` by more than the limit.
    pub inconsistent: bool,
}

impl RecordSunAspect {
    /// [`RecordSunAspect`] of `record`.
    pub fn of(record: &DailyRecord) -> RecordSunAspect {
        let sun = sun_position(epoch_of_date(record.date));
        let axis_sun_aspect_deg = sun_aspect_angle_rad(
            record.alpha_deg.to_radians(),
            record.delta_deg.to_radians(),
            sun.ra_rad,
            sun.dec_rad,
        )
        .to_degrees();
        RecordSunAspect {
            axis_sun_aspect_deg,
            inconsistent: record.sun_aspect_deg.is_some_and(|t| {
                (t - axis_sun_aspect_deg).abs() > RECORD_SUN_ASPECT_CONSISTENCY_DEG
            }),
        }
    }
}

/// One output row for the predicted `state` (at 00:00 UTC of `state.date`), compared with
/// `record` when there is one.
fn row_for(sat: &Satellite, state: &PredictedState, record: Option<&DailyRecord>) -> PredictionRow {
    let sun = sun_position(epoch_of_date(state.date));
    let (a, d) = (state.alpha_deg.to_radians(), state.delta_deg.to_radians());
    let sun_aspect_deg = sun_aspect_angle_rad(a, d, sun.ra_rad, sun.dec_rad).to_degrees();
    let alpha_deg = crate::units::wrap_360_deg(state.alpha_deg);
    let delta_deg = state.delta_deg;
    let w_rpm = state.w_rpm;
    let sun_aspect_out_of_band = sat.sun_aspect_outside_band_deg(sun_aspect_deg) > 0.0;
    let mut row = PredictionRow {
        date: state.date,
        alpha_deg,
        delta_deg,
        w_rpm,
        sun_aspect_deg,
        rec_alpha_deg: None,
        rec_delta_deg: None,
        rec_w_rpm: None,
        rec_sun_aspect_deg: None,
        rec_axis_sun_aspect_deg: None,
        d_alpha_deg: None,
        d_delta_deg: None,
        d_w_rpm: None,
        d_sun_aspect_deg: None,
        pointing_error_deg: None,
        manoeuvre: false,
        sun_aspect_out_of_band,
        pointing_error_exceeded: false,
        spin_rate_error_exceeded: false,
        record_sun_aspect_inconsistent: false,
        axis_cone_90_deg: None,
        w_sigma_rpm: None,
        sun_aspect_sigma_deg: None,
        sun_aspect_out_of_band_probability: None,
        axis_cov_east_rad2: None,
        axis_cov_east_north_rad2: None,
        axis_cov_north_rad2: None,
    };
    if let Some(u) = &state.uncertainty {
        row.set_uncertainty(&row_uncertainty(
            u,
            a,
            d,
            sun_aspect_deg.to_radians(),
            &sun.unit_vector(),
            sat.sun_aspect_min_deg.to_radians(),
            sat.sun_aspect_max_deg.to_radians(),
        ));
    }
    if let Some(r) = record {
        let (ra, rd) = (r.alpha_deg.to_radians(), r.delta_deg.to_radians());
        let recorded = RecordSunAspect::of(r);
        let theta = pointing_error_rad(a, d, ra, rd).to_degrees();
        let d_w = w_rpm - r.w_rpm;
        row.rec_alpha_deg = Some(r.alpha_deg);
        row.rec_delta_deg = Some(r.delta_deg);
        row.rec_w_rpm = Some(r.w_rpm);
        row.rec_sun_aspect_deg = r.sun_aspect_deg;
        row.rec_axis_sun_aspect_deg = Some(recorded.axis_sun_aspect_deg);
        row.d_alpha_deg = Some(wrap_pi((alpha_deg - r.alpha_deg).to_radians()).to_degrees());
        row.d_delta_deg = Some(delta_deg - r.delta_deg);
        row.d_w_rpm = Some(d_w);
        row.d_sun_aspect_deg = r.sun_aspect_deg.map(|t| sun_aspect_deg - t);
        row.pointing_error_deg = Some(theta);
        row.manoeuvre = r.attitude_manoeuvre;
        row.pointing_error_exceeded = sat.pointing_exceeded(theta);
        row.spin_rate_error_exceeded = sat.spin_rate_exceeded(d_w);
        row.record_sun_aspect_inconsistent = recorded.inconsistent;
    }
    row
}

/// The run's statistics over its non-manoeuvre rows.
fn summarise(rows: &[PredictionRow]) -> Summary {
    let counted: Vec<&PredictionRow> = rows.iter().filter(|r| !r.manoeuvre).collect();
    let stats = |f: fn(&PredictionRow) -> Option<f64>| {
        Stats::of(&counted.iter().filter_map(|r| f(r)).collect::<Vec<_>>())
    };
    let mut flags = FlagCounts::default();
    for r in &counted {
        flags
            .sun_aspect_out_of_band
            .add(r.date, r.sun_aspect_out_of_band);
        flags
            .pointing_error_exceeded
            .add(r.date, r.pointing_error_exceeded);
        flags
            .spin_rate_error_exceeded
            .add(r.date, r.spin_rate_error_exceeded);
        flags
            .record_sun_aspect_inconsistent
            .add(r.date, r.record_sun_aspect_inconsistent);
    }
    Summary {
        record_rows: rows.iter().filter(|r| !r.is_forecast()).count(),
        forecast_rows: rows.iter().filter(|r| r.is_forecast()).count(),
        manoeuvre_rows_excluded: rows.len() - counted.len(),
        d_alpha_deg: stats(|r| r.d_alpha_deg),
        d_delta_deg: stats(|r| r.d_delta_deg),
        d_w_rpm: stats(|r| r.d_w_rpm),
        d_sun_aspect_deg: stats(|r| r.d_sun_aspect_deg),
        pointing_error_deg: stats(|r| r.pointing_error_deg),
        flags,
    }
}
