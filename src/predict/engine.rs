//! The engine proper: arcs, day stepping, comparison rows and the summary.

use super::{
    FlagCounts, MAX_HORIZON_DAYS, Mode, Model, PredictError, PredictOptions, PredictionRow,
    PredictionRun, RECORD_SUN_ASPECT_CONSISTENCY_DEG, RunMetadata, Stats, Summary,
};
use crate::domain::{DailyRecord, Satellite, SpaceWeatherPeriod};
use crate::physics::atmosphere::SpaceWeather;
use crate::physics::frames::wrap_pi;
use crate::physics::geometry::{pointing_error_rad, sun_aspect_angle_rad};
use crate::physics::orbit::KeplerElements;
use crate::physics::spin_analytic;
use crate::physics::sun::sun_position;
use crate::physics::time::{Epoch, SECONDS_PER_DAY};
use crate::physics::torques::SpinState;
use crate::physics::torques::aerodynamic::{
    AerodynamicTorque, DEFAULT_SAMPLES_PER_ORBIT, DragDensity,
};
use crate::units::{epoch_of_date, rpm_from_rad_s};
use chrono::{Days, NaiveDate, Timelike};
use nalgebra::Vector3;

/// Highest altitude (m) at which TD88 is extrapolated for the `seed001` model. SCD1/SCD2
/// fly at 729–794 km, partly above TD88's 750 km fit limit; the extrapolation is stated
/// in the run's metadata.
const TD88_EXTRAPOLATION_LIMIT_M: f64 = 1_000_000.0;

/// The effective drag strength ρS (kg/m) with which seed 001's eq. (42) as printed
/// reproduces the report's daily increments (ERRATA 16), by satellite name.
pub fn as_published_rho_s_kg_m(satellite: &str) -> Option<f64> {
    match satellite.to_ascii_uppercase().as_str() {
        "SCD1" => Some(1.42e-10),
        "SCD2" => Some(2.33e-11),
        _ => None,
    }
}

/// The propagated state at 00:00 UTC of `date`.
#[derive(Debug, Clone, Copy)]
struct State {
    date: NaiveDate,
    spin: SpinState,
    elements: KeplerElements,
}

/// Everything fixed for a run.
struct Context<'a> {
    satellite: &'a Satellite,
    model: Model,
    reference: KeplerElements,
    reference_epoch: Epoch,
    space_weather: &'a [SpaceWeatherPeriod],
    override_weather: Option<SpaceWeather>,
    rho_s_kg_m: Option<f64>,
    static_margin_m: Vector3<f64>,
    td88_extrapolated: bool,
    /// `false` (the engine's choice): TD88's orbit-mean density is evaluated once per day,
    /// over the day's first orbit, and held for the day's 14 orbits and remainder. `true`:
    /// re-evaluated at every orbit (one TD88 orbit average per segment, ~15× the work). The orbit-mean
    /// density changes by a few per cent over a day and the aerodynamic drift is ~10⁻⁴ °/day
    /// (ERRATA 16), so the difference is ~10⁻⁶ ° per day (< 10⁻⁵ ° over a 12-day arc) — pinned by
    /// `tests::density_once_per_day_matches_per_orbit`. Per day keeps a 40-day run under
    /// 1 ms (see `benches/predict.rs`).
    density_per_orbit: bool,
    /// `combined` only: the model, its current parameters and one note per fit.
    estimated: Option<Estimated<'a>>,
}

/// State of the `combined` model (issue 7): parameters are refitted on
/// `History::strictly_before(first scored day)` before each prediction.
struct Estimated<'a> {
    records: &'a [DailyRecord],
    model: crate::estimate::SatelliteModel,
    params: crate::estimate::TorqueParameters,
    notes: Vec<String>,
    estimates: Vec<super::ParameterEstimate>,
}

impl Context<'_> {
    /// Elements at 00:00 UTC of `date` from the reference elements by J2 secular
    /// propagation (forwards or backwards).
    fn derived_elements(&self, date: NaiveDate) -> KeplerElements {
        self.reference
            .propagated_j2(epoch_of_date(date).seconds_since(self.reference_epoch))
    }

    fn weather_on(&self, date: NaiveDate) -> Result<SpaceWeather, PredictError> {
        if let Some(w) = self.override_weather {
            return Ok(w);
        }
        self.space_weather
            .iter()
            .find(|p| p.from <= date && date <= p.to)
            .map(|p| SpaceWeather {
                f107_sfu: p.f107_sfu,
                f107_81day_sfu: p.f107_81d_sfu,
                kp: p.kp,
            })
            .ok_or(PredictError::MissingSpaceWeather { date })
    }

    /// The torque model of one day.
    fn torque_for(
        &mut self,
        date: NaiveDate,
        elements: &KeplerElements,
    ) -> Result<AerodynamicTorque, PredictError> {
        let sat = self.satellite;
        match self.model {
            Model::Seed001AsPublished => {
                let rho_s =
                    self.rho_s_kg_m
                        .ok_or_else(|| PredictError::NoPublishedCalibration {
                            satellite: sat.name.clone(),
                        })?;
                Ok(AerodynamicTorque::seed001_as_published(
                    self.static_margin_m,
                    rho_s,
                    sat.drag_coefficient,
                ))
            }
            Model::Seed001 => {
                let density = DragDensity::Td88 {
                    weather: self.weather_on(date)?,
                    max_alt_m: TD88_EXTRAPOLATION_LIMIT_M,
                    samples_per_orbit: DEFAULT_SAMPLES_PER_ORBIT,
                };
                let torque = AerodynamicTorque::seed001(
                    self.static_margin_m,
                    sat.cross_section_m2,
                    sat.drag_coefficient,
                    density,
                );
                let mean = torque
                    .orbit_mean_density(elements, epoch_of_date(date))
                    .map_err(|e| PredictError::Physics {
                        date,
                        message: e.to_string(),
                    })?;
                self.td88_extrapolated |= mean.extrapolated;
                if self.density_per_orbit {
                    return Ok(torque);
                }
                // The day's orbit-mean TD88 density, held over its 15 segments (see
                // `density_per_orbit`).
                Ok(AerodynamicTorque {
                    density: DragDensity::Constant {
                        rho_kg_m3: mean.rho_kg_m3,
                    },
                    ..torque
                })
            }
            Model::Persistence | Model::Combined => Err(PredictError::Physics {
                date,
                message: format!("model {} has no aerodynamic torque", self.model),
            }),
        }
    }

    /// `combined`: refits the parameters on the records strictly before `cutoff` (the
    /// first day the next prediction is scored on); a-priori parameters when the history
    /// cannot determine them. No-op for the other models.
    fn refit(&mut self, cutoff: NaiveDate) -> Result<(), PredictError> {
        let Some(est) = self.estimated.as_mut() else {
            return Ok(());
        };
        let history = crate::estimate::History::strictly_before(est.records, cutoff);
        let prepared =
            crate::estimate::prepare(&est.model, &history, &crate::estimate::FitConfig::default())
                .map_err(|e| PredictError::Physics {
                    date: cutoff,
                    message: e.to_string(),
                })?;
        est.params = prepared.parameters;
        est.estimates.push(super::ParameterEstimate {
            cutoff,
            pairs: prepared.fit.as_ref().map_or(0, |f| f.pairs),
            estimates: prepared
                .fit
                .as_ref()
                .map(|f| {
                    f.estimates
                        .iter()
                        .map(|e| super::NamedEstimate {
                            name: e.name.to_owned(),
                            value: e.value,
                            standard_error: e.standard_error,
                        })
                        .collect()
                })
                .unwrap_or_default(),
            dipole_z_a_m2: prepared.parameters.dipole_z_a_m2,
            eddy_m4_ohm: prepared.parameters.eddy_m4_ohm,
            spin_rate_correction_rpm_per_day: prepared
                .spin_rate
                .as_ref()
                .map_or(0.0, |c| c.rate_rpm_per_day),
            rms_angle_deg: prepared.fit.as_ref().map(|f| f.rms_angle_deg),
            refused: prepared.refused.clone(),
            warnings: prepared
                .fit
                .as_ref()
                .map(|f| f.warnings.clone())
                .unwrap_or_default(),
        });
        est.notes.push(format!(
            "combined parameters before {cutoff}: {}",
            prepared.summary()
        ));
        Ok(())
    }

    /// `persistence` and `combined`: the spin state at 00:00 UTC of `to` (elements by J2).
    fn advance_estimated(&mut self, state: State, to: NaiveDate) -> Result<State, PredictError> {
        let dt_s = (to - state.date).num_days() as f64 * SECONDS_PER_DAY;
        let elements = state.elements.propagated_j2(dt_s);
        let spin = match (&self.estimated, self.model) {
            (Some(est), Model::Combined) if to > state.date => est
                .model
                .predict(&est.params, state.date, state.spin, &[to])
                .map_err(|e| PredictError::Physics {
                    date: state.date,
                    message: e.to_string(),
                })?[0],
            _ => state.spin,
        };
        Ok(State {
            date: to,
            spin,
            elements,
        })
    }

    /// Propagates `state` by whole days up to 00:00 UTC of `to` (seed 001 §3.7.1, one
    /// call of the per-orbit analytic solution per day).
    fn advance(&mut self, mut state: State, to: NaiveDate) -> Result<State, PredictError> {
        if matches!(self.model, Model::Persistence | Model::Combined) {
            return self.advance_estimated(state, to);
        }
        while state.date < to {
            let date = state.date;
            let torque = self.torque_for(date, &state.elements)?;
            let day = spin_analytic::propagate(
                &torque,
                self.satellite.inertia_kg_m2[2],
                state.spin,
                state.elements,
                epoch_of_date(date),
                SECONDS_PER_DAY,
                false,
            )
            .map_err(|e| PredictError::Physics {
                date,
                message: e.to_string(),
            })?;
            let next =
                date.checked_add_days(Days::new(1))
                    .ok_or_else(|| PredictError::InvalidOption {
                        name: "horizon_days",
                        reason: format!("date overflow after {date}"),
                    })?;
            state = State {
                date: next,
                spin: day.spin,
                elements: day.elements,
            };
        }
        Ok(state)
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
/// model unless `options.space_weather_override` is set.
pub fn predict(
    satellite: &Satellite,
    records: &[DailyRecord],
    space_weather: &[SpaceWeatherPeriod],
    options: &PredictOptions,
) -> Result<PredictionRun, PredictError> {
    predict_with(satellite, records, space_weather, options, false)
}

/// [`predict`], choosing whether TD88 is re-evaluated at every orbit (see
/// `Context::density_per_orbit`).
pub(super) fn predict_with(
    satellite: &Satellite,
    records: &[DailyRecord],
    space_weather: &[SpaceWeatherPeriod],
    options: &PredictOptions,
    density_per_orbit: bool,
) -> Result<PredictionRun, PredictError> {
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
    let rho_s_kg_m = match options.model {
        Model::Seed001AsPublished => {
            Some(as_published_rho_s_kg_m(&satellite.name).ok_or_else(|| {
                PredictError::NoPublishedCalibration {
                    satellite: satellite.name.clone(),
                }
            })?)
        }
        Model::Seed001 | Model::Persistence | Model::Combined => None,
    };
    let estimated = match options.model {
        Model::Combined => {
            let igrf = crate::physics::igrf::IgrfModel::bundled().map_err(|e| {
                PredictError::InvalidOption {
                    name: "model",
                    reason: e.to_string(),
                }
            })?;
            let model = crate::estimate::SatelliteModel::from_satellite(
                satellite,
                igrf,
                crate::physics::igrf::IGRF_MAX_DEGREE,
            )
            .map_err(|e| PredictError::InvalidOption {
                name: "model",
                reason: e.to_string(),
            })?;
            let params = crate::estimate::prior_parameters(&model);
            Some(Estimated {
                records,
                model,
                params,
                notes: Vec::new(),
                estimates: Vec::new(),
            })
        }
        _ => None,
    };
    let mut ctx = Context {
        satellite,
        model: options.model,
        reference: satellite.reference_elements.to_kepler(),
        reference_epoch: {
            let t = satellite.reference_epoch.time();
            let secs = f64::from(t.num_seconds_from_midnight()) + f64::from(t.nanosecond()) * 1e-9;
            epoch_of_date(satellite.reference_epoch.date()).plus_seconds(secs)
        },
        space_weather,
        override_weather: options.space_weather_override.map(|w| SpaceWeather {
            f107_sfu: w.f107_sfu,
            f107_81day_sfu: w.f107_81d_sfu,
            kp: w.kp,
        }),
        rho_s_kg_m,
        static_margin_m: Vector3::from(satellite.static_margin_m),
        td88_extrapolated: false,
        density_per_orbit,
        estimated,
    };

    // Elements of each selected record: its own, or derived by J2 from the reference.
    let mut with_elements = 0;
    let record_elements: Vec<KeplerElements> = selected
        .iter()
        .map(|r| match &r.elements {
            Some(el) => {
                with_elements += 1;
                el.to_kepler()
            }
            None => ctx.derived_elements(r.date),
        })
        .collect();
    let derived = selected.len() - with_elements;

    let mut rows = Vec::with_capacity(selected.len() + options.horizon_days as usize);
    let start = |i: usize| State {
        date: selected[i].date,
        spin: crate::estimate::record_state(selected[i]),
        elements: record_elements[i],
    };
    let mut state = start(0);
    let mut arc_fitted = false; // `combined` refits before each prediction (no-op otherwise)
    for (i, rec) in selected.iter().copied().enumerate().skip(1) {
        if options.mode == Mode::DailyUpdate {
            state = start(i - 1);
            ctx.refit(rec.date)?;
        } else if !arc_fitted {
            ctx.refit(rec.date)?;
            arc_fitted = true;
        }
        let mut predicted = ctx.advance(state, rec.date)?;
        if options.mode == Mode::NoUpdate
            && let Some(el) = &rec.elements
        {
            // a, e, I refreshed from the record; Ω, ω (and α, δ, W) stay propagated.
            predicted.elements.a_m = el.a_m;
            predicted.elements.e = el.e;
            predicted.elements.i_rad = el.i_deg.to_radians();
        }
        rows.push(row_for(satellite, &predicted, Some(rec)));
        state = if options.mode == Mode::NoUpdate && rec.attitude_manoeuvre {
            arc_fitted = false;
            start(i)
        } else {
            predicted
        };
    }
    // Forecast: from the last record (daily-update) or the arc's state (no-update).
    let after_last = last
        .date
        .checked_add_days(Days::new(1))
        .unwrap_or(last.date);
    if options.mode == Mode::DailyUpdate {
        state = start(selected.len() - 1);
    }
    if options.horizon_days > 0 && (options.mode == Mode::DailyUpdate || !arc_fitted) {
        ctx.refit(after_last)?;
    }
    for k in 1..=u64::from(options.horizon_days) {
        let date = last.date.checked_add_days(Days::new(k)).ok_or_else(|| {
            PredictError::InvalidOption {
                name: "horizon_days",
                reason: format!("date overflow after {}", last.date),
            }
        })?;
        state = ctx.advance(state, date)?;
        rows.push(row_for(satellite, &state, None));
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
    match options.model {
        Model::Seed001 => {
            notes.push(format!(
                "TD88 space weather from {}",
                if options.space_weather_override.is_some() { "the run's override" } else { "the space-weather table (approximate values)" }
            ));
            if ctx.td88_extrapolated {
                notes.push("TD88 density extrapolated above its 750 km fit limit along part of the orbit".into());
            }
        }
        Model::Seed001AsPublished => notes.push(format!(
            "seed 001 eq. (42) as printed with effective rho*S = {:e} kg/m (ERRATA 16; unphysical, for validation only)",
            rho_s_kg_m.unwrap_or_default()
        )),
        Model::Persistence => notes.push("persistence: every prediction repeats its start record".into()),
        Model::Combined => {
            notes.push("combined: residual dipole + eddy currents + gravity gradient in IGRF-14, spin-averaged; m_z and P fitted on the 14 days of records strictly before each prediction's first day, plus an axial torque from the current arc's recent spin-rate residuals (issue 7)".into());
        }
    }
    let parameter_estimates = match ctx.estimated.take() {
        Some(est) => {
            notes.extend(est.notes);
            est.estimates
        }
        None => Vec::new(),
    };
    let metadata = RunMetadata {
        first_record: Some(first.date),
        last_record: Some(last.date),
        records_with_elements: with_elements,
        records_with_derived_elements: derived,
        reference_epoch: satellite
            .reference_epoch
            .format("%Y-%m-%dT%H:%M:%S")
            .to_string(),
        space_weather_source: match (options.model, options.space_weather_override.is_some()) {
            (Model::Seed001AsPublished | Model::Persistence | Model::Combined, _) => {
                "unused".into()
            }
            (Model::Seed001, true) => "override".into(),
            (Model::Seed001, false) => "table".into(),
        },
        as_published_rho_s_kg_m: rho_s_kg_m,
        notes,
        parameter_estimates,
    };
    Ok(PredictionRun {
        satellite: satellite.name.clone(),
        mode: options.mode,
        model: options.model,
        rows,
        summary,
        metadata,
    })
}

/// [`predict`] over the bundled data of a satellite (by name, case-insensitive).
pub fn predict_bundled(
    satellite_name: &str,
    options: &PredictOptions,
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
    predict(&satellite, &records, &weather, options)
}

/// One output row for the predicted `state` (at 00:00 UTC of `state.date`), compared with
/// `record` when there is one.
fn row_for(sat: &Satellite, state: &State, record: Option<&DailyRecord>) -> PredictionRow {
    let sun = sun_position(epoch_of_date(state.date));
    let (a, d) = (state.spin.alpha_rad, state.spin.delta_rad);
    let sun_aspect_deg = sun_aspect_angle_rad(a, d, sun.ra_rad, sun.dec_rad).to_degrees();
    let alpha_deg = a.to_degrees().rem_euclid(360.0);
    let delta_deg = d.to_degrees();
    let w_rpm = rpm_from_rad_s(state.spin.spin_rate_rad_s);
    let sun_aspect_out_of_band =
        sun_aspect_deg < sat.sun_aspect_min_deg || sun_aspect_deg > sat.sun_aspect_max_deg;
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
    };
    if let Some(r) = record {
        let (ra, rd) = (r.alpha_deg.to_radians(), r.delta_deg.to_radians());
        let rec_axis = sun_aspect_angle_rad(ra, rd, sun.ra_rad, sun.dec_rad).to_degrees();
        let theta = pointing_error_rad(a, d, ra, rd).to_degrees();
        let d_w = w_rpm - r.w_rpm;
        row.rec_alpha_deg = Some(r.alpha_deg);
        row.rec_delta_deg = Some(r.delta_deg);
        row.rec_w_rpm = Some(r.w_rpm);
        row.rec_sun_aspect_deg = r.sun_aspect_deg;
        row.rec_axis_sun_aspect_deg = Some(rec_axis);
        row.d_alpha_deg = Some(wrap_pi((alpha_deg - r.alpha_deg).to_radians()).to_degrees());
        row.d_delta_deg = Some(delta_deg - r.delta_deg);
        row.d_w_rpm = Some(d_w);
        row.d_sun_aspect_deg = r.sun_aspect_deg.map(|t| sun_aspect_deg - t);
        row.pointing_error_deg = Some(theta);
        row.manoeuvre = r.attitude_manoeuvre;
        row.pointing_error_exceeded = theta > sat.pointing_tolerance_deg;
        row.spin_rate_error_exceeded = d_w.abs() > sat.spin_rate_tolerance_rpm;
        row.record_sun_aspect_inconsistent = r
            .sun_aspect_deg
            .is_some_and(|t| (t - rec_axis).abs() > RECORD_SUN_ASPECT_CONSISTENCY_DEG);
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
