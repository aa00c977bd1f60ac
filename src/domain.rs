//! Domain types shared by the engine, the store, the API and the jobs.
//!
//! These are the values operators see: angles in degrees, spin rates in rpm, dates as
//! calendar days (UTC). The physics core works in SI; conversion happens once, in the
//! engine, when a record enters a computation.

use chrono::NaiveDate;
use serde::{Deserialize, Serialize};

pub use crate::units::OrbitalElementsDeg;

/// A spin-stabilized satellite's physical and operational parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Satellite {
    /// Unique name, e.g. "SCD1".
    pub name: String,
    /// NORAD catalogue number, when known.
    pub norad_id: Option<u32>,
    /// Principal moments of inertia I_x, I_y, I_z (kg·m²); z is the spin axis.
    pub inertia_kg_m2: [f64; 3],
    /// Mass (kg), when known.
    pub mass_kg: Option<f64>,
    /// Static margin vector me (m) in the satellite frame: centre of pressure minus centre
    /// of mass (seed 001 §2.2).
    pub static_margin_m: [f64; 3],
    /// Drag reference cross-section S (m²).
    pub cross_section_m2: f64,
    /// Drag coefficient C_D.
    pub drag_coefficient: f64,
    /// Eddy-current (Foucault) coefficient P (m⁴/Ω), seed 000 eq. (09).
    pub eddy_coefficient_m4_ohm: f64,
    /// Lower edge of the allowed solar-aspect band θ' (deg).
    pub sun_aspect_min_deg: f64,
    /// Upper edge of the allowed solar-aspect band θ' (deg).
    pub sun_aspect_max_deg: f64,
    /// Pointing-error tolerance on θ (deg); CCS/INPE requirement 0.5°.
    pub pointing_tolerance_deg: f64,
    /// Spin-rate tolerance on |ΔW| (rpm); CCS/INPE requirement 0.5 rpm.
    pub spin_rate_tolerance_rpm: f64,
    /// Reference orbital elements (used where a record carries none).
    pub reference_elements: OrbitalElementsDeg,
    /// Epoch of the reference elements (UTC, ISO 8601 date-time: "1993-08-31T00:00:00").
    pub reference_epoch: chrono::NaiveDateTime,
    /// Whether nightly jobs predict for this satellite.
    pub active: bool,
}

/// One daily attitude determination from the control centre.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DailyRecord {
    /// Day of the determination (UTC); the record's epoch is 00:00 UTC of this day.
    pub date: NaiveDate,
    /// Spin-axis right ascension α (deg, [0, 360)).
    pub alpha_deg: f64,
    /// Spin-axis declination δ (deg, [−90, 90]).
    pub delta_deg: f64,
    /// Spin rate W (rpm, > 0).
    pub w_rpm: f64,
    /// Solar aspect angle θ' as determined by the control centre (deg), when given.
    pub sun_aspect_deg: Option<f64>,
    /// Orbital elements of the day, when the record carries them.
    pub elements: Option<OrbitalElementsDeg>,
    /// The record follows an attitude manoeuvre (a new arc starts here).
    pub attitude_manoeuvre: bool,
}

/// Space-weather inputs of the TD88 density model (seed 001 §2.6, eqs. 44–46), constant
/// over the inclusive date span `from..=to`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpaceWeatherPeriod {
    /// First day the values apply to (UTC).
    pub from: NaiveDate,
    /// Last day the values apply to (UTC, inclusive).
    pub to: NaiveDate,
    /// Daily 10.7 cm solar flux F10.7 (sfu = 10⁻²² W m⁻² Hz⁻¹).
    pub f107_sfu: f64,
    /// 81-day centred mean of F10.7 (sfu).
    pub f107_81d_sfu: f64,
    /// Geomagnetic planetary index Kp (0–9).
    pub kp: f64,
}
