//! `seed001` and `seed001-as-published`: seed 001's per-orbit analytic solution of the
//! aerodynamic torque (seed 001 §3.7.1, ERRATA 14), day by day from the start record.
//!
//! A day is propagated from 00:00 UTC to 00:00 UTC of the next by
//! [`crate::physics::spin_analytic::propagate`]: the coefficients η_α, η_δ, ΔW are
//! recomputed at the start of every orbital period from the current α, δ, W, Ω, ω, and Ω,
//! ω advance by their J2 secular rates. The orbit starts from the start record's elements
//! or, where it carries none, from the satellite's reference elements propagated by J2 to
//! its date. Where a record the model was built with carries elements for a predicted
//! date, its a, e, I replace the propagated ones from that date on (Ω, ω and the attitude
//! stay propagated; seed 001 step 11b).
//!
//! - `seed001`: mean drag along the perigee velocity direction (ERRATA 12), TD88 density in
//!   its corrected form (ERRATA 15) from the space weather, the satellite's own S and C_D.
//! - `seed001-as-published`: eq. (42) as printed with the effective drag strength ρS that
//!   reproduces the report's daily increments (ERRATA 16).

use super::{ModelError, ModelKind, ModelPrediction, PredictedState, Predictor};
use crate::domain::{DailyRecord, OrbitalElementsDeg, Satellite, SpaceWeatherPeriod};
use crate::estimate::History;
use crate::physics::atmosphere::SpaceWeather;
use crate::physics::orbit::KeplerElements;
use crate::physics::spin_analytic;
use crate::physics::time::{Epoch, SECONDS_PER_DAY};
use crate::physics::torques::SpinState;
use crate::physics::torques::aerodynamic::{
    AerodynamicTorque, DEFAULT_SAMPLES_PER_ORBIT, DragDensity,
};
use crate::units::{epoch_of_date, rad_s_from_rpm};
use crate::work::Work;
use chrono::{Days, NaiveDate, Timelike};
use nalgebra::Vector3;
use std::collections::BTreeMap;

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

/// Epoch of a satellite's reference elements.
pub fn reference_epoch(satellite: &Satellite) -> Epoch {
    let t = satellite.reference_epoch.time();
    let secs = f64::from(t.num_seconds_from_midnight()) + f64::from(t.nanosecond()) * 1e-9;
    epoch_of_date(satellite.reference_epoch.date()).plus_seconds(secs)
}

/// Elements at 00:00 UTC of `date` from the satellite's reference elements by J2 secular
/// propagation (forwards or backwards).
pub fn derived_elements(satellite: &Satellite, date: NaiveDate) -> KeplerElements {
    satellite
        .reference_elements
        .to_kepler()
        .propagated_j2(epoch_of_date(date).seconds_since(reference_epoch(satellite)))
}

/// The drag model of a [`Seed001`] model.
#[derive(Debug, Clone, PartialEq)]
enum Drag {
    /// TD88 density from the space weather (table or override).
    Td88 {
        table: Vec<SpaceWeatherPeriod>,
        override_weather: Option<SpaceWeather>,
    },
    /// Eq. (42) as printed with an effective ρS (kg/m).
    AsPublished { rho_s_kg_m: f64 },
}

/// `seed001` / `seed001-as-published` (see the module docs).
#[derive(Debug, Clone)]
pub struct Seed001 {
    satellite: Satellite,
    drag: Drag,
    /// Elements the model's records carry, by date (a, e, I refresh the orbit).
    orbit_updates: BTreeMap<NaiveDate, OrbitalElementsDeg>,
    /// `false` (the default): TD88's orbit-mean density is evaluated once per day, over
    /// the day's first orbit, and held for the day's 14 orbits and remainder. `true`:
    /// re-evaluated at every orbit (~15× the work). The orbit-mean density changes by a
    /// few per cent over a day and the aerodynamic drift is ~10⁻⁴ °/day (ERRATA 16), so
    /// the difference is ~10⁻⁶ ° per day (< 10⁻⁵ ° over a 12-day arc). Per day keeps a
    /// 40-day run under 1 ms (see `benches/predict.rs`).
    density_per_orbit: bool,
}

impl Seed001 {
    /// The corrected model: TD88 density from `space_weather` (or `override_weather` on
    /// every day); `orbit_records` supply the elements they carry.
    pub fn corrected(
        satellite: &Satellite,
        space_weather: &[SpaceWeatherPeriod],
        override_weather: Option<SpaceWeather>,
        orbit_records: &[DailyRecord],
    ) -> Self {
        Self::new(
            satellite,
            Drag::Td88 {
                table: space_weather.to_vec(),
                override_weather,
            },
            orbit_records,
        )
    }

    /// Eq. (42) as printed with the report's effective ρS (SCD1 and SCD2 only).
    pub fn as_published(
        satellite: &Satellite,
        orbit_records: &[DailyRecord],
    ) -> Result<Self, ModelError> {
        let rho_s_kg_m = as_published_rho_s_kg_m(&satellite.name).ok_or_else(|| {
            ModelError::NoPublishedCalibration {
                satellite: satellite.name.clone(),
            }
        })?;
        Ok(Self::new(
            satellite,
            Drag::AsPublished { rho_s_kg_m },
            orbit_records,
        ))
    }

    fn new(satellite: &Satellite, drag: Drag, orbit_records: &[DailyRecord]) -> Self {
        Self {
            satellite: satellite.clone(),
            drag,
            orbit_updates: orbit_records
                .iter()
                .filter_map(|r| r.elements.map(|e| (r.date, e)))
                .collect(),
            density_per_orbit: false,
        }
    }

    /// Re-evaluates TD88 at every orbit instead of once per day (see the field's docs).
    pub fn with_density_per_orbit(mut self, per_orbit: bool) -> Self {
        self.density_per_orbit = per_orbit;
        self
    }

    /// The effective ρS of the as-published model (kg/m).
    pub fn rho_s_kg_m(&self) -> Option<f64> {
        match self.drag {
            Drag::AsPublished { rho_s_kg_m } => Some(rho_s_kg_m),
            Drag::Td88 { .. } => None,
        }
    }

    fn weather_on(
        table: &[SpaceWeatherPeriod],
        override_weather: Option<SpaceWeather>,
        date: NaiveDate,
    ) -> Result<SpaceWeather, ModelError> {
        if let Some(w) = override_weather {
            return Ok(w);
        }
        table
            .iter()
            .find(|p| p.from <= date && date <= p.to)
            .map(|p| SpaceWeather {
                f107_sfu: p.f107_sfu,
                f107_81day_sfu: p.f107_81d_sfu,
                kp: p.kp,
            })
            .ok_or(ModelError::MissingSpaceWeather { date })
    }

    /// The torque model of one day; sets `extrapolated` when TD88 left its fit range.
    fn torque_for(
        &self,
        date: NaiveDate,
        elements: &KeplerElements,
        extrapolated: &mut bool,
    ) -> Result<AerodynamicTorque, ModelError> {
        let sat = &self.satellite;
        let static_margin_m = Vector3::from(sat.static_margin_m);
        match &self.drag {
            Drag::AsPublished { rho_s_kg_m } => Ok(AerodynamicTorque::seed001_as_published(
                static_margin_m,
                *rho_s_kg_m,
                sat.drag_coefficient,
            )),
            Drag::Td88 {
                table,
                override_weather,
            } => {
                let density = DragDensity::Td88 {
                    weather: Self::weather_on(table, *override_weather, date)?,
                    max_alt_m: TD88_EXTRAPOLATION_LIMIT_M,
                    samples_per_orbit: DEFAULT_SAMPLES_PER_ORBIT,
                };
                let torque = AerodynamicTorque::seed001(
                    static_margin_m,
                    sat.cross_section_m2,
                    sat.drag_coefficient,
                    density,
                );
                let mean = torque
                    .orbit_mean_density(elements, epoch_of_date(date))
                    .map_err(|e| ModelError::Physics {
                        date,
                        message: e.to_string(),
                    })?;
                *extrapolated |= mean.extrapolated;
                if self.density_per_orbit {
                    return Ok(torque);
                }
                // The day's orbit-mean TD88 density, held over its 15 segments.
                Ok(AerodynamicTorque {
                    density: DragDensity::Constant {
                        rho_kg_m3: mean.rho_kg_m3,
                    },
                    ..torque
                })
            }
        }
    }

    /// Propagates by whole days from 00:00 UTC of `date` to 00:00 UTC of `to`.
    fn advance(
        &self,
        mut date: NaiveDate,
        mut spin: SpinState,
        mut elements: KeplerElements,
        to: NaiveDate,
        extrapolated: &mut bool,
    ) -> Result<(SpinState, KeplerElements), ModelError> {
        while date < to {
            let torque = self.torque_for(date, &elements, extrapolated)?;
            let day = spin_analytic::propagate(
                &torque,
                self.satellite.inertia_kg_m2[2],
                spin,
                elements,
                epoch_of_date(date),
                SECONDS_PER_DAY,
                false,
            )
            .map_err(|e| ModelError::Physics {
                date,
                message: e.to_string(),
            })?;
            spin = day.spin;
            elements = day.elements;
            date = date
                .checked_add_days(Days::new(1))
                .ok_or_else(|| ModelError::Physics {
                    date,
                    message: "date overflow".into(),
                })?;
        }
        Ok((spin, elements))
    }
}

impl Predictor for Seed001 {
    fn kind(&self) -> ModelKind {
        match self.drag {
            Drag::Td88 { .. } => ModelKind::Seed001,
            Drag::AsPublished { .. } => ModelKind::Seed001AsPublished,
        }
    }

    fn predict(
        &self,
        history: &History,
        dates: &[NaiveDate],
        work: &Work,
    ) -> Result<ModelPrediction, ModelError> {
        let last = super::start_record(history, dates)?;
        let mut date = last.date;
        let mut spin = SpinState {
            alpha_rad: last.alpha_deg.to_radians(),
            delta_rad: last.delta_deg.to_radians(),
            spin_rate_rad_s: rad_s_from_rpm(last.w_rpm),
        };
        let mut elements = match &last.elements {
            Some(el) => el.to_kepler(),
            None => derived_elements(&self.satellite, last.date),
        };
        let mut extrapolated = false;
        let mut states = Vec::with_capacity(dates.len());
        for &to in dates {
            work.check()?;
            (spin, elements) = self.advance(date, spin, elements, to, &mut extrapolated)?;
            date = to;
            states.push(PredictedState::from_propagated(
                to,
                spin.alpha_rad,
                spin.delta_rad,
                spin.spin_rate_rad_s,
            ));
            if to > last.date
                && let Some(el) = self.orbit_updates.get(&to)
            {
                // a, e, I from the record; Ω, ω (and α, δ, W) stay propagated.
                elements.a_m = el.a_m;
                elements.e = el.e;
                elements.i_rad = el.i_deg.to_radians();
            }
        }
        Ok(ModelPrediction {
            states,
            td88_extrapolated: extrapolated,
            ..ModelPrediction::default()
        })
    }
}
