//! Runs of the numerical attitude propagator of seed 000 (quaternions + Euler equations,
//! eddy-current torque in a tilted dipole field, [`crate::physics::rigid_body`]) from a
//! plain [`SimulationSpec`] in the units operators use.
//!
//! [`build_config`] turns a spec and a satellite into the propagator's SI configuration:
//! the satellite's inertias, eddy coefficient and reference orbit/epoch are the defaults,
//! the initial attitude comes from the spec or from a bundled preset
//! ([`crate::bundled::attitude_preset`], `data/simulation_presets.json`), and degrees and
//! rpm are converted to SI here, once. [`run`] also integrates and returns a
//! [`SimulationOutput`], whose [`SimulationOutput::report`] is the serializable time series
//! (angles in degrees) that the command line and the API both write.
//!
//! Errors are typed: [`SimulationError::Invalid`] names the input at fault (a client's
//! mistake); [`SimulationError::Integration`] is a failure of the integrator itself.

use crate::domain::Satellite;
use crate::physics::geomag::{OrbitDipoleField, TiltedDipole, WERTZ_DIPOLE_STRENGTH_T_M3};
use crate::physics::orbit::{KeplerElements, mean_from_true, true_from_mean};
use crate::physics::quaternion::AttitudeQuaternion;
use crate::physics::rigid_body::{
    IntegrationStats, IntegratorSettings, PrincipalInertia, RigidBodyError, RigidBodyState,
    SampleColumns, SimulationConfig, SimulationResult, output_grid_s, simulate,
};
use crate::physics::torques::eddy::EddyCurrentTorque;
use crate::units::{epoch_of_datetime, rad_s_from_rpm, rpm_from_rad_s};
use crate::work::{Cancelled, Work};
use chrono::NaiveDateTime;
use nalgebra::Vector3;
use serde::Serialize;
use thiserror::Error;

pub use crate::physics::rigid_body::TorqueSelection;

/// Default relative tolerance of the DOP853 integrator.
pub const DEFAULT_RTOL: f64 = 1e-12;
/// Default absolute tolerance of the DOP853 integrator.
pub const DEFAULT_ATOL: f64 = 1e-14;
/// Fastest initial rotation a simulation accepts (rpm), as `spin_rate_rpm` or as the norm
/// of `body_rates_rad_s`: DOP853 takes a roughly fixed number of steps per turn, so the
/// work grows with the rate; spin-stabilised satellites turn at tens of rpm (SCD1 85.4,
/// SCD2 33.4 rpm at their seed 000 Table 01 starts).
pub const MAX_SIMULATION_SPIN_RATE_RPM: f64 = 600.0;
/// Most turns about the spin axis one simulation may integrate (duration × initial rate):
/// a day of SCD1 at 85.4 rpm is 1.2 × 10⁵ turns.
pub const MAX_SPIN_TURNS: f64 = 250_000.0;
/// Tightest relative tolerance accepted (tighter ones only add steps below the rounding of
/// the quaternion components).
pub const MIN_RTOL: f64 = 1e-14;
/// Loosest relative tolerance accepted.
pub const MAX_RTOL: f64 = 1e-3;
/// Tightest absolute tolerance accepted (components near zero would otherwise force
/// steps far below what the relative tolerance asks).
pub const MIN_ATOL: f64 = 1e-18;
/// Loosest absolute tolerance accepted.
pub const MAX_ATOL: f64 = 1e-3;
/// Most output rows (duration ÷ output step) one simulation may write.
pub const MAX_OUTPUT_ROWS: f64 = 20_000.0;
/// Largest |P| (m⁴/Ω) a simulation accepts as its eddy-current coefficient: the bound of a
/// stored satellite's own coefficient (a negative P, with `allow_negative_eddy`, down to
/// its opposite). Beyond it the eddy torque is so strong that DOP853 finds no first step.
pub const MAX_EDDY_COEFFICIENT_M4_OHM: f64 = crate::input::limits::MAX_EDDY_COEFFICIENT_M4_OHM;

/// How the quaternion columns are to be read (seed 000 eq. 04).
pub const QUATERNION_CONVENTION: &str =
    "scalar last [q1,q2,q3,q4], body relative to equatorial (seed 000 eq. 04)";

/// Errors of a simulation.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimulationError {
    /// An input is not acceptable; `field` names it in the spec's words (`alpha_deg`,
    /// `epoch`, `eddy_coefficient_m4_ohm`, …).
    #[error("{field}: {message}")]
    Invalid {
        /// The input at fault.
        field: &'static str,
        /// What is wrong, with the offending value.
        message: String,
    },
    /// The integrator failed on acceptable inputs.
    #[error("integration failed: {0}")]
    Integration(RigidBodyError),
    /// The simulation was cancelled through its [`Work`] handle.
    #[error(transparent)]
    Cancelled(#[from] Cancelled),
}

impl SimulationError {
    fn invalid(field: &'static str, message: impl std::fmt::Display) -> Self {
        SimulationError::Invalid {
            field,
            message: message.to_string(),
        }
    }
}

/// Initial-attitude preset (bundled in `data/simulation_presets.json`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InitialPreset {
    /// α, δ and r₀ as printed in seed 000 Table 01.
    #[default]
    Table01,
    /// The α, δ and spin rate seed 000's Tables 02–07 really started from (ERRATA 7).
    SeedTables,
}

impl InitialPreset {
    /// The preset's name in `data/simulation_presets.json`.
    pub fn as_str(self) -> &'static str {
        match self {
            InitialPreset::Table01 => "table01",
            InitialPreset::SeedTables => "seed_tables",
        }
    }
}

/// Which dipole strength the field uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DipoleStrength {
    /// K = R³|g| from the IGRF coefficients of the epoch.
    #[default]
    Igrf,
    /// Wertz's R³H₀ = 7.943e15 Wb·m, the value seed 000 used (ERRATA 3).
    Wertz,
}

/// What to simulate, in the units operators use. `None` fields take the satellite's
/// values or the preset's.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationSpec {
    /// Length of the simulation (s).
    pub duration_s: f64,
    /// Output interval (s); the last row is at the duration.
    pub output_step_s: f64,
    /// Which runs to make.
    pub torque: TorqueSelection,
    /// Relative tolerance of DOP853.
    pub rtol: f64,
    /// Absolute tolerance of DOP853.
    pub atol: f64,
    /// Initial-attitude preset, used where α, δ and the spin rate are not all given.
    pub initial: InitialPreset,
    /// Eddy-current coefficient P (m⁴/Ω); default the satellite's.
    pub eddy_coefficient_m4_ohm: Option<f64>,
    /// Accept a negative P (it spins the satellite up; ERRATA 6).
    pub allow_negative_eddy: bool,
    /// Initial spin rate (rpm) about the body z axis.
    pub spin_rate_rpm: Option<f64>,
    /// Initial spin-axis right ascension α (deg).
    pub alpha_deg: Option<f64>,
    /// Initial spin-axis declination δ (deg).
    pub delta_deg: Option<f64>,
    /// Explicit initial quaternion q1..q4 (scalar last); replaces α and δ.
    pub quaternion: Option<[f64; 4]>,
    /// Explicit initial body rates p, q, r (rad/s); replaces the spin rate.
    pub body_rates_rad_s: Option<[f64; 3]>,
    /// Start epoch (UTC); default the satellite's reference epoch.
    pub epoch: Option<NaiveDateTime>,
    /// True anomaly ν at the start (deg); default the reference mean anomaly.
    pub true_anomaly_deg: Option<f64>,
    /// Dipole strength.
    pub dipole_strength: DipoleStrength,
}

impl Default for SimulationSpec {
    /// 3000 s every 300 s, both runs, the Table 01 preset and the satellite's parameters.
    fn default() -> Self {
        Self {
            duration_s: 3000.0,
            output_step_s: 300.0,
            torque: TorqueSelection::Both,
            rtol: DEFAULT_RTOL,
            atol: DEFAULT_ATOL,
            initial: InitialPreset::Table01,
            eddy_coefficient_m4_ohm: None,
            allow_negative_eddy: false,
            spin_rate_rpm: None,
            alpha_deg: None,
            delta_deg: None,
            quaternion: None,
            body_rates_rad_s: None,
            epoch: None,
            true_anomaly_deg: None,
            dipole_strength: DipoleStrength::Igrf,
        }
    }
}

impl SimulationSpec {
    /// True when α, δ and the spin rate are all given (no preset is needed).
    pub fn has_explicit_attitude(&self) -> bool {
        self.alpha_deg.is_some() && self.delta_deg.is_some() && self.spin_rate_rpm.is_some()
    }

    /// Refuses, before any integration, a spec whose work would be unbounded: a spin rate
    /// or body rates faster than [`MAX_SIMULATION_SPIN_RATE_RPM`], more than [`MAX_SPIN_TURNS`] turns
    /// (duration × rate; the preset's rate when the spec gives none, `preset_rate_rpm`),
    /// tolerances outside [[`MIN_RTOL`], [`MAX_RTOL`]] and [[`MIN_ATOL`], [`MAX_ATOL`]],
    /// more than [`MAX_OUTPUT_ROWS`] output rows, an eddy coefficient |P| above
    /// [`MAX_EDDY_COEFFICIENT_M4_OHM`]; and angles outside their ranges (α in
    /// [0, 360), δ in [−90, 90], ν in [−360, 360] deg, quaternion components in [−1, 1]).
    /// The error names the input and the limit.
    pub fn check_bounds(&self, preset_rate_rpm: Option<f64>) -> Result<(), SimulationError> {
        let within = |field: &'static str, v: Option<f64>, lo: f64, hi: f64, hi_open: bool| match v
        {
            Some(x) if !(x >= lo && (x < hi || (!hi_open && x == hi))) => {
                let close = if hi_open { ")" } else { "]" };
                Err(SimulationError::invalid(
                    field,
                    format!(
                        "{} is outside [{lo}, {hi}{close} deg",
                        crate::domain::ShownNumber(x)
                    ),
                ))
            }
            _ => Ok(()),
        };
        within("alpha_deg", self.alpha_deg, 0.0, 360.0, true)?;
        within("delta_deg", self.delta_deg, -90.0, 90.0, false)?;
        within(
            "true_anomaly_deg",
            self.true_anomaly_deg,
            -360.0,
            360.0,
            false,
        )?;
        if let Some(q) = self.quaternion
            && !q.iter().all(|c| (-1.0..=1.0).contains(c))
        {
            return Err(SimulationError::invalid(
                "quaternion",
                format!("{q:?}: every component of a unit quaternion is in [-1, 1]"),
            ));
        }
        let positive = |field: &'static str, v: f64, unit: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SimulationError::invalid(
                    field,
                    format!("{v} {unit} must be a finite number > 0"),
                ))
            }
        };
        positive("duration_s", self.duration_s, "s")?;
        positive("output_step_s", self.output_step_s, "s")?;
        if let Some(p) = self.eddy_coefficient_m4_ohm
            && (!p.is_finite() || p.abs() > MAX_EDDY_COEFFICIENT_M4_OHM)
        {
            return Err(SimulationError::invalid(
                "eddy_coefficient_m4_ohm",
                format!(
                    "{p:e} m⁴/Ω is outside [-{MAX_EDDY_COEFFICIENT_M4_OHM:e}, {MAX_EDDY_COEFFICIENT_M4_OHM:e}] m⁴/Ω (a negative value only with allow_negative_eddy)"
                ),
            ));
        }
        let rows = self.duration_s / self.output_step_s;
        if rows > MAX_OUTPUT_ROWS {
            return Err(SimulationError::invalid(
                "output_step_s",
                format!(
                    "{} s over {} s gives {rows:.0} rows; at most {MAX_OUTPUT_ROWS} rows per simulation",
                    self.output_step_s, self.duration_s
                ),
            ));
        }
        if !(MIN_RTOL..=MAX_RTOL).contains(&self.rtol) {
            return Err(SimulationError::invalid(
                "rtol",
                format!(
                    "{} is outside [{MIN_RTOL:e}, {MAX_RTOL:e}]",
                    crate::domain::ShownNumber(self.rtol)
                ),
            ));
        }
        if !(MIN_ATOL..=MAX_ATOL).contains(&self.atol) {
            return Err(SimulationError::invalid(
                "atol",
                format!(
                    "{} is outside [{MIN_ATOL:e}, {MAX_ATOL:e}]",
                    crate::domain::ShownNumber(self.atol)
                ),
            ));
        }
        let rate_rpm = |field: &'static str, rpm: f64| {
            let slowest = crate::input::limits::MIN_SPIN_RATE_RPM;
            if rpm.is_finite() && rpm < slowest {
                return Err(SimulationError::invalid(
                    field,
                    format!(
                        "{} rpm is below {slowest} rpm, the slowest spin the models carry",
                        crate::domain::ShownNumber(rpm)
                    ),
                ));
            }
            if rpm.is_finite() && rpm <= MAX_SIMULATION_SPIN_RATE_RPM {
                Ok(rpm)
            } else {
                Err(SimulationError::invalid(
                    field,
                    format!(
                        "{rpm:e} rpm is faster than the {MAX_SIMULATION_SPIN_RATE_RPM} rpm a simulation accepts"
                    ),
                ))
            }
        };
        let mut rates = Vec::new();
        if let Some(w) = self.spin_rate_rpm {
            rates.push(("spin_rate_rpm", rate_rpm("spin_rate_rpm", w.abs())?));
        }
        if let Some(v) = self.body_rates_rad_s {
            if v.iter().any(|x| !x.is_finite()) {
                return Err(SimulationError::invalid(
                    "body_rates_rad_s",
                    "every body rate must be a finite number",
                ));
            }
            let norm_rad_s = Vector3::new(v[0], v[1], v[2]).norm();
            let rpm = rpm_from_rad_s(norm_rad_s);
            rates.push(("body_rates_rad_s", rate_rpm("body_rates_rad_s", rpm)?));
        }
        // Body rates replace the spin rate; without either the preset's rate holds.
        let (field, rpm) = match (rates.last(), preset_rate_rpm) {
            (Some(&(f, r)), _) => (f, r),
            (None, Some(r)) => ("duration_s", r),
            (None, None) => return Ok(()),
        };
        let turns = self.duration_s * rpm / 60.0;
        if turns > MAX_SPIN_TURNS {
            return Err(SimulationError::invalid(
                field,
                format!(
                    "{} s at {rpm} rpm is {turns:.3e} turns; at most {MAX_SPIN_TURNS:e} turns per simulation (shorten duration_s or slow the spin)",
                    self.duration_s
                ),
            ));
        }
        Ok(())
    }
}

/// What a simulation was run with (echoed in the output).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimulationInputs {
    /// Satellite name.
    pub satellite: String,
    /// Start epoch (UTC, ISO 8601).
    pub epoch_utc: String,
    /// Initial spin-axis α (deg).
    pub alpha_deg: f64,
    /// Initial spin-axis δ (deg).
    pub delta_deg: f64,
    /// Initial |ω| (rad/s).
    pub spin_rate_rad_s: f64,
    /// Initial quaternion q1..q4 (scalar last).
    pub quaternion: [f64; 4],
    /// Eddy coefficient P (m⁴/Ω).
    pub eddy_coefficient_m4_ohm: f64,
    /// Dipole strength K (T·m³).
    pub dipole_strength_t_m3: f64,
    /// Dipole tilt β (deg).
    pub dipole_tilt_deg: f64,
    /// East longitude of the northern geomagnetic pole (deg).
    pub dipole_pole_longitude_deg: f64,
    /// True anomaly at the start (deg).
    pub true_anomaly_deg: f64,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
}

/// Parses a start epoch: `YYYY-MM-DD` (00:00 UTC), `YYYY-MM-DDTHH:MM:SS[.fff]` (UTC) or
/// RFC 3339 with `Z` or an offset (`1993-08-31T02:00:00+02:00`), by the one epoch parser
/// [`crate::domain::parse_epoch`]; the result is UTC.
pub fn parse_epoch(text: &str) -> Result<NaiveDateTime, SimulationError> {
    crate::domain::parse_epoch(text.trim()).map_err(|e| {
        let message = match e {
            // The form's refusal lists the forms itself.
            crate::domain::DateError::EpochFormat { .. } => e.to_string(),
            other => format!(
                "{other}: expected YYYY-MM-DD, YYYY-MM-DDTHH:MM:SS (UTC) or RFC 3339 \
                 (1993-08-31T00:00:00Z, 1993-08-31T02:00:00+02:00)"
            ),
        };
        SimulationError::invalid("epoch", message)
    })
}

/// Initial spin axis and rate of a bundled preset: (α deg, δ deg, W rad/s).
pub fn initial_attitude_preset(
    satellite: &str,
    preset: InitialPreset,
) -> Result<(f64, f64, f64), SimulationError> {
    let p = crate::bundled::attitude_preset(satellite, preset.as_str())
        .map_err(|e| SimulationError::invalid("initial", e))?;
    Ok((p.alpha_deg, p.delta_deg, p.spin_rate_rad_s()))
}

/// Builds the propagator's configuration for `sat` from `spec` (defaults, presets and
/// overrides, converted to SI).
pub fn build_config(
    sat: &Satellite,
    spec: &SimulationSpec,
) -> Result<(SimulationConfig, SimulationInputs), SimulationError> {
    let [ix, iy, iz] = sat.inertia_kg_m2;
    let inertia =
        PrincipalInertia::new(ix, iy, iz).map_err(|e| SimulationError::invalid("satellite", e))?;
    let p = spec
        .eddy_coefficient_m4_ohm
        .unwrap_or(sat.eddy_coefficient_m4_ohm);
    let eddy = if spec.allow_negative_eddy {
        EddyCurrentTorque::new_allow_negative(p)
    } else {
        EddyCurrentTorque::new(p)
    }
    .map_err(|e| SimulationError::invalid("eddy_coefficient_m4_ohm", e))?;

    let epoch_dt = spec.epoch.unwrap_or(sat.reference_epoch);
    let epoch = epoch_of_datetime(&epoch_dt);
    let re = sat.reference_elements;
    let mean_anomaly_rad = match spec.true_anomaly_deg {
        Some(nu) if !nu.is_finite() => {
            return Err(SimulationError::invalid(
                "true_anomaly_deg",
                "must be finite",
            ));
        }
        Some(nu) => mean_from_true(nu.to_radians(), re.e),
        None => re.mean_anomaly_deg.to_radians(),
    };
    let elements = KeplerElements {
        mean_anomaly_rad,
        ..re.to_kepler()
    };
    let mut dipole =
        TiltedDipole::bundled_at(epoch).map_err(|e| SimulationError::invalid("epoch", e))?;
    if spec.dipole_strength == DipoleStrength::Wertz {
        dipole = dipole.with_strength_t_m3(WERTZ_DIPOLE_STRENGTH_T_M3);
    }
    let field = OrbitDipoleField::new(dipole, &elements, epoch)
        .map_err(|e| SimulationError::invalid("true_anomaly_deg", e))?;

    let (alpha0, delta0, w0) = match (spec.alpha_deg, spec.delta_deg, spec.spin_rate_rpm) {
        (Some(a), Some(d), Some(w)) => (a, d, rad_s_from_rpm(w)),
        _ => initial_attitude_preset(&sat.name, spec.initial)?,
    };
    spec.check_bounds(Some(rpm_from_rad_s(w0)))?;
    let alpha_deg = spec.alpha_deg.unwrap_or(alpha0);
    let delta_deg = spec.delta_deg.unwrap_or(delta0);
    let w_rad_s = match spec.spin_rate_rpm {
        Some(rpm) if !rpm.is_finite() => {
            return Err(SimulationError::invalid("spin_rate_rpm", "must be finite"));
        }
        Some(rpm) => rad_s_from_rpm(rpm),
        None => w0,
    };
    let from_axis =
        RigidBodyState::from_spin_axis(alpha_deg.to_radians(), delta_deg.to_radians(), w_rad_s)
            .map_err(|e| {
                let field = if !(-90.0..=90.0).contains(&delta_deg) {
                    "delta_deg"
                } else if !alpha_deg.is_finite() {
                    "alpha_deg"
                } else {
                    "spin_rate_rpm"
                };
                SimulationError::invalid(field, e)
            })?;
    let attitude = match &spec.quaternion {
        None => from_axis.attitude,
        Some(v) => AttitudeQuaternion::new(v[0], v[1], v[2], v[3]),
    };
    let omega = match &spec.body_rates_rad_s {
        None => from_axis.omega_body_rad_s,
        Some(v) => Vector3::new(v[0], v[1], v[2]),
    };
    let initial = RigidBodyState::from_quaternion_and_rates(attitude, omega).map_err(|e| {
        let field = if spec.quaternion.is_some() {
            "quaternion"
        } else {
            "body_rates_rad_s"
        };
        SimulationError::invalid(field, e)
    })?;
    let (alpha_rad, delta_rad) = initial.spin_axis_ra_dec_rad();

    let settings = IntegratorSettings {
        rtol: spec.rtol,
        atol: spec.atol,
        ..IntegratorSettings::default()
    };
    settings.validate().map_err(|e| {
        let field = if (1e-15..1.0).contains(&spec.rtol) {
            "atol"
        } else {
            "rtol"
        };
        SimulationError::invalid(field, e)
    })?;
    let output_times_s = output_grid_s(spec.duration_s, spec.output_step_s).map_err(|e| {
        let field = if spec.duration_s.is_finite() && spec.duration_s > 0.0 {
            "output_step_s"
        } else {
            "duration_s"
        };
        SimulationError::invalid(field, e)
    })?;
    let inputs = SimulationInputs {
        satellite: sat.name.clone(),
        epoch_utc: epoch_dt.format("%Y-%m-%dT%H:%M:%S%.3f").to_string(),
        alpha_deg: alpha_rad.to_degrees(),
        delta_deg: delta_rad.to_degrees(),
        spin_rate_rad_s: initial.omega_body_rad_s.norm(),
        quaternion: initial.attitude.to_array(),
        eddy_coefficient_m4_ohm: eddy.coefficient_m4_ohm(),
        dipole_strength_t_m3: dipole.strength_t_m3,
        dipole_tilt_deg: dipole.tilt_rad.to_degrees(),
        dipole_pole_longitude_deg: dipole.pole_east_longitude_rad.to_degrees(),
        true_anomaly_deg: true_from_mean(mean_anomaly_rad, re.e).to_degrees(),
        rtol: spec.rtol,
        atol: spec.atol,
    };
    Ok((
        SimulationConfig {
            inertia,
            initial,
            field,
            eddy,
            torque: spec.torque,
            output_times_s,
            settings,
        },
        inputs,
    ))
}

/// [`build_config`] for a bundled satellite (by name, case-insensitive).
pub fn build_config_bundled(
    satellite: &str,
    spec: &SimulationSpec,
) -> Result<(SimulationConfig, SimulationInputs), SimulationError> {
    let sat = crate::bundled::satellite(satellite)
        .map_err(|e| SimulationError::invalid("satellite", e))?;
    build_config(&sat, spec)
}

/// A finished simulation: what it was run with and the propagator's result.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationOutput {
    /// The inputs, echoed.
    pub inputs: SimulationInputs,
    /// The runs, row by row, with their counters.
    pub result: SimulationResult,
}

/// Builds the configuration of `spec` for `sat` and integrates it; `work` reports the
/// integrated fraction of the run and cancels it ([`SimulationError::Cancelled`]).
pub fn run(
    sat: &Satellite,
    spec: &SimulationSpec,
    work: &Work,
) -> Result<SimulationOutput, SimulationError> {
    let (config, inputs) = build_config(sat, spec)?;
    let result = simulate(&config, work).map_err(|e| match e {
        RigidBodyError::Cancelled(c) => SimulationError::Cancelled(c),
        RigidBodyError::NoFirstStep { torque, .. } => no_first_step(sat, spec, torque, &inputs),
        other => SimulationError::Integration(other),
    })?;
    Ok(SimulationOutput { inputs, result })
}

/// A run that DOP853 cannot start (no first step from the initial state) as the input
/// that made it so: the eddy coefficient P for the eddy-current run (its torque
/// P·B²·ω against the satellite's inertias), the initial rates for the torque-free one.
fn no_first_step(
    sat: &Satellite,
    spec: &SimulationSpec,
    torque: TorqueSelection,
    inputs: &SimulationInputs,
) -> SimulationError {
    let inertia = sat.inertia_kg_m2;
    if torque == TorqueSelection::Eddy {
        SimulationError::invalid(
            "eddy_coefficient_m4_ohm",
            format!(
                "the eddy-current run cannot start: P = {:e} m⁴/Ω against {}'s inertias                  {inertia:?} kg·m² gives a torque that leaves the integrator no first step;                  lower P",
                inputs.eddy_coefficient_m4_ohm, sat.name
            ),
        )
    } else {
        let field = if spec.body_rates_rad_s.is_some() {
            "body_rates_rad_s"
        } else {
            "spin_rate_rpm"
        };
        SimulationError::invalid(
            field,
            format!(
                "the torque-free run cannot start: |ω| = {:e} rad/s against {}'s inertias                  {inertia:?} kg·m² leaves the integrator no first step",
                inputs.spin_rate_rad_s, sat.name
            ),
        )
    }
}

/// One run's columns at one time at the edge units (angles in degrees); field order is
/// the column order of the CSV and JSON outputs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EdgeColumns {
    /// q1.
    pub q1: f64,
    /// q2.
    pub q2: f64,
    /// q3.
    pub q3: f64,
    /// q4 (scalar part).
    pub q4: f64,
    /// Body rate p (rad/s).
    pub p_rad_s: f64,
    /// Body rate q (rad/s).
    pub q_rad_s: f64,
    /// Body rate r (rad/s).
    pub r_rad_s: f64,
    /// |ω| (rad/s).
    pub w_rad_s: f64,
    /// Spin-axis α (deg).
    pub alpha_deg: f64,
    /// Spin-axis δ (deg).
    pub delta_deg: f64,
}

/// Column names of one run, in the order of [`EdgeColumns`] and [`EdgeColumns::values`].
pub const RUN_COLUMNS: [&str; 10] = [
    "q1",
    "q2",
    "q3",
    "q4",
    "p_rad_s",
    "q_rad_s",
    "r_rad_s",
    "w_rad_s",
    "alpha_deg",
    "delta_deg",
];

impl EdgeColumns {
    /// The columns of a sample (or a difference), angles converted to degrees.
    pub fn from_columns(c: &SampleColumns) -> Self {
        Self {
            q1: c.q1,
            q2: c.q2,
            q3: c.q3,
            q4: c.q4,
            p_rad_s: c.p_rad_s,
            q_rad_s: c.q_rad_s,
            r_rad_s: c.r_rad_s,
            w_rad_s: c.spin_rate_rad_s,
            alpha_deg: c.alpha_rad.to_degrees(),
            delta_deg: c.delta_rad.to_degrees(),
        }
    }

    /// The values in the order of [`RUN_COLUMNS`].
    pub fn values(&self) -> [f64; 10] {
        [
            self.q1,
            self.q2,
            self.q3,
            self.q4,
            self.p_rad_s,
            self.q_rad_s,
            self.r_rad_s,
            self.w_rad_s,
            self.alpha_deg,
            self.delta_deg,
        ]
    }
}

/// One output time of a report: the runs made and, for both, their difference.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ReportRow {
    /// Time since the start (s).
    pub t_s: f64,
    /// Torque-free run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub free: Option<EdgeColumns>,
    /// Eddy-current run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub eddy: Option<EdgeColumns>,
    /// Eddy − free.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub diff: Option<EdgeColumns>,
}

/// Integrator counters of one run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ReportStats {
    /// Right-hand-side evaluations.
    pub rhs_evaluations: usize,
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected steps.
    pub rejected_steps: usize,
}

impl From<IntegrationStats> for ReportStats {
    fn from(s: IntegrationStats) -> Self {
        Self {
            rhs_evaluations: s.rhs_evaluations,
            accepted_steps: s.accepted_steps,
            rejected_steps: s.rejected_steps,
        }
    }
}

/// Counters of the runs made (`None`: not made).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ReportRunStats {
    /// Torque-free run.
    pub free: Option<ReportStats>,
    /// Eddy-current run.
    pub eddy: Option<ReportStats>,
}

/// The serializable time series of a simulation, angles in degrees: what the command
/// line's JSON format and the API return.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimulationReport {
    /// The inputs, echoed.
    pub inputs: SimulationInputs,
    /// [`QUATERNION_CONVENTION`].
    pub quaternion_convention: &'static str,
    /// Integrator counters.
    pub stats: ReportRunStats,
    /// One row per output time.
    pub rows: Vec<ReportRow>,
}

impl SimulationOutput {
    /// The time series at the edge units.
    pub fn report(&self) -> SimulationReport {
        let edge = |s: &crate::physics::rigid_body::AttitudeSample| {
            EdgeColumns::from_columns(&s.columns())
        };
        SimulationReport {
            inputs: self.inputs.clone(),
            quaternion_convention: QUATERNION_CONVENTION,
            stats: ReportRunStats {
                free: self.result.free_stats.map(ReportStats::from),
                eddy: self.result.eddy_stats.map(ReportStats::from),
            },
            rows: self
                .result
                .rows
                .iter()
                .map(|r| ReportRow {
                    t_s: r.t_s,
                    free: r.free.as_ref().map(edge),
                    eddy: r.eddy.as_ref().map(edge),
                    diff: r
                        .diff
                        .as_ref()
                        .map(|d| EdgeColumns::from_columns(&d.columns)),
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cancelled_simulation_returns_cancelled() {
        let sat = crate::bundled::satellite("SCD1").unwrap();
        let work = Work::new();
        work.cancel();
        assert_eq!(
            run(&sat, &SimulationSpec::default(), &work).err(),
            Some(SimulationError::Cancelled(Cancelled))
        );
    }

    #[test]
    fn both_runs_are_each_half_of_the_progress() {
        let sat = crate::bundled::satellite("SCD1").unwrap();
        let spec = SimulationSpec {
            duration_s: 60.0,
            output_step_s: 30.0,
            ..SimulationSpec::default()
        };
        let work = Work::new();
        let halfway = work.part(0.0, 0.5);
        run(&sat, &spec, &halfway).unwrap();
        let p = work.progress();
        assert!((p.fraction - 0.5).abs() < 1e-12, "{p:?}");
        assert_eq!(p.stage, "eddy-current run");
    }

    #[test]
    fn presets_come_from_the_bundled_file() {
        let (a, d, w) = initial_attitude_preset("scd1", InitialPreset::Table01).unwrap();
        assert_eq!((a, d), (278.34, 77.78));
        assert!((w - rad_s_from_rpm(85.4)).abs() < 1e-15);
        let (a, d, w) = initial_attitude_preset("SCD2", InitialPreset::SeedTables).unwrap();
        assert_eq!((a, d, w), (270.63, 57.75, 3.4924));
        assert!(matches!(
            initial_attitude_preset("SCD9", InitialPreset::Table01),
            Err(SimulationError::Invalid {
                field: "initial",
                ..
            })
        ));
    }

    /// A run the integrator cannot start is refused naming the input that made it so,
    /// not with the solver's words: P at its bound against inertias of ~1e-299 kg·m² (a stored satellite may have them).
    #[test]
    fn a_run_without_a_first_step_names_the_eddy_coefficient() {
        let mut sat = crate::bundled::satellite("SCD1").unwrap();
        sat.inertia_kg_m2 = sat.inertia_kg_m2.map(|i| i * 1e-300);
        let spec = SimulationSpec {
            duration_s: 10.0,
            output_step_s: 1.0,
            torque: TorqueSelection::Eddy,
            eddy_coefficient_m4_ohm: Some(MAX_EDDY_COEFFICIENT_M4_OHM),
            ..SimulationSpec::default()
        };
        match run(&sat, &spec, &Work::new()) {
            Err(SimulationError::Invalid { field, message }) => {
                assert_eq!(field, "eddy_coefficient_m4_ohm", "{message}");
                assert!(message.contains("cannot start"), "{message}");
                assert!(!message.contains("Initial step size"), "{message}");
            }
            other => panic!("{other:?}"),
        }
    }

    /// Refusing an unbounded spec costs no integration (seconds).
    const REFUSAL_TIME_S: f64 = 0.5;

    #[test]
    fn specs_that_would_make_the_integrator_crawl_are_refused_naming_the_limit() {
        let refused = |spec: SimulationSpec, field: &str, limit: &str| {
            let started = std::time::Instant::now();
            match build_config_bundled("SCD1", &spec) {
                Err(SimulationError::Invalid { field: f, message }) => {
                    assert_eq!(f, field, "{message}");
                    assert!(message.contains(limit), "{field}: {message}");
                }
                other => panic!("{field}: {other:?}"),
            }
            assert!(started.elapsed().as_secs_f64() < REFUSAL_TIME_S);
        };
        let base = SimulationSpec::default;
        refused(
            SimulationSpec {
                spin_rate_rpm: Some(3.5e16),
                ..base()
            },
            "spin_rate_rpm",
            "600 rpm",
        );
        refused(
            SimulationSpec {
                body_rates_rad_s: Some([1e10, 0.0, 1e10]),
                ..base()
            },
            "body_rates_rad_s",
            "600 rpm",
        );
        refused(
            SimulationSpec {
                body_rates_rad_s: Some([f64::NAN, 0.0, 1.0]),
                ..base()
            },
            "body_rates_rad_s",
            "finite",
        );
        refused(
            SimulationSpec {
                rtol: 1e-15,
                ..base()
            },
            "rtol",
            "1e-14",
        );
        refused(
            SimulationSpec {
                atol: 1e-300,
                ..base()
            },
            "atol",
            "1e-18",
        );
        refused(
            SimulationSpec {
                duration_s: 86_400.0,
                output_step_s: 1.0,
                ..base()
            },
            "output_step_s",
            "20000 rows",
        );
        // 10⁶ s at the SCD1 preset's 85.4 rpm: 1.4 × 10⁶ turns.
        refused(
            SimulationSpec {
                duration_s: 1e6,
                output_step_s: 1000.0,
                ..base()
            },
            "duration_s",
            "2.5e5 turns",
        );
        refused(
            SimulationSpec {
                duration_s: 86_400.0,
                output_step_s: 100.0,
                spin_rate_rpm: Some(500.0),
                alpha_deg: Some(10.0),
                delta_deg: Some(20.0),
                ..base()
            },
            "spin_rate_rpm",
            "2.5e5 turns",
        );
        for p in [1e300, MAX_EDDY_COEFFICIENT_M4_OHM * 1.01, -1e300] {
            refused(
                SimulationSpec {
                    eddy_coefficient_m4_ohm: Some(p),
                    allow_negative_eddy: true,
                    ..base()
                },
                "eddy_coefficient_m4_ohm",
                "1e5] m⁴/Ω",
            );
        }
        for p in [MAX_EDDY_COEFFICIENT_M4_OHM, -MAX_EDDY_COEFFICIENT_M4_OHM] {
            let edge = SimulationSpec {
                eddy_coefficient_m4_ohm: Some(p),
                allow_negative_eddy: true,
                ..base()
            };
            assert!(build_config_bundled("SCD1", &edge).is_ok(), "{p}");
        }
        // A day of SCD1 at its preset rate is within every bound.
        let day = SimulationSpec {
            duration_s: 86_400.0,
            output_step_s: 60.0,
            ..base()
        };
        assert!(day.check_bounds(Some(85.4)).is_ok());
        assert!(build_config_bundled("SCD1", &day).is_ok());
    }

    #[test]
    fn invalid_inputs_name_their_field() {
        let field = |spec: SimulationSpec| match build_config_bundled("SCD1", &spec) {
            Err(SimulationError::Invalid { field, .. }) => field,
            other => panic!("expected an invalid input, got {other:?}"),
        };
        let base = SimulationSpec::default();
        assert_eq!(
            field(SimulationSpec {
                duration_s: -5.0,
                ..base.clone()
            }),
            "duration_s"
        );
        assert_eq!(
            field(SimulationSpec {
                output_step_s: 0.0,
                ..base.clone()
            }),
            "output_step_s"
        );
        assert_eq!(
            field(SimulationSpec {
                eddy_coefficient_m4_ohm: Some(-326.68),
                ..base.clone()
            }),
            "eddy_coefficient_m4_ohm"
        );
        assert_eq!(
            field(SimulationSpec {
                delta_deg: Some(95.0),
                ..base.clone()
            }),
            "delta_deg"
        );
        // An epoch outside the documented years is refused where it is read.
        assert!(matches!(
            parse_epoch("1890-01-01"),
            Err(SimulationError::Invalid { field: "epoch", .. })
        ));
        assert!(matches!(
            parse_epoch("yesterday"),
            Err(SimulationError::Invalid { field: "epoch", .. })
        ));
    }
}
