//! Sequential estimation of the spin axis, the spin rate, the torque parameters and the
//! unmodelled torques from the daily records: an extended Kalman filter over the
//! spin-averaged model, with its hyperparameters chosen from the records strictly before
//! each prediction.
//!
//! **State** (9 components, scaled so that each is O(1); [`propagation::PARAMETER_SCALES`]):
//!
//! | index | component | unit |
//! |---|---|---|
//! | 0, 1 | axis error along east ê = (−sin α, cos α, 0) and north n̂ = k̂ × ê | rad |
//! | 2 | W | rad/s |
//! | 3 | residual dipole m_z | A·m² |
//! | 4 | eddy coefficient P | 100 m⁴/Ω |
//! | 5 | solar-radiation coefficient κ | µN·m |
//! | 6, 7, 8 | unmodelled torque (b_x, b_y, b_z) in the satellite frame î, ĵ, k̂ of seed 001 eq. (3) | µN·m |
//!
//! The axis is a local error state: the mean axis is carried as (α, δ), the covariance in
//! the tangent plane at it, and after each update the correction is applied to the mean
//! axis (k̂ ← (k̂ + x₀ ê + x₁ n̂)/|·|) and the error state returns to zero. The unmodelled
//! torque is expressed in the satellite frame because the torques the models miss are tied
//! to the spinning body and its axis (a transverse residual dipole component, a centre of
//! pressure off the axis, the active coil's residual), not to inertial space: î, ĵ turn with
//! the axis, and the axial component is the spin-rate torque directly. Each transverse
//! component is a first-order Gauss–Markov process db = −b/τ dt + q dw with steady-state σ
//! (Maybeck 1979 §4.11); the axial component is a random walk db_z = q_z dw (a level with
//! memory: the forecast keeps the current spin-down rate, as a two-record extrapolation
//! does), and a record whose spin rate falls outside the 99 % gate of its prediction is
//! taken as an unflagged step of that level ([`STEP_GATE_CHI2`]); m_z, P and κ are
//! constant between manoeuvres.
//!
//! **Propagation** day to day through the spin-averaged model, with the state-transition
//! matrix from the variational equations ([`propagation`]):
//!
//! ```text
//! F = ⎡ T₁ Φ T₀⁻¹   T₁ S ⎤     T = diag(cos δ, 1, 1) maps (Δα, Δδ, ΔW) to (east, north, ΔW)
//!     ⎣ 0           D    ⎦     D = diag(1, 1, 1, e^{−Δt/τ}, e^{−Δt/τ}, 1)
//! P⁺ = F P Fᵀ + Q
//! ```
//! Q holds the increments of b over the step — q_j = σ_j² (1 − e^{−2Δt/τ}) for the transverse
//! Gauss–Markov components, q_z = σ_z² Δt/day for the axial random walk — and their effect
//! on the axis and W accumulated during the step, as for an integrated random walk:
//! Q_yy = Σ q_j s_j s_jᵀ/3, Q_yb_j = q_j s_j/2 with s_j = T₁ S_{·,b_j}.
//!
//! **Update** at each record with the measured (east, north, W) offsets of the record from
//! the predicted state, H = [I₃ 0], R = diag(σ_α² cos²δ, σ_δ², σ_W²) × s² with σ the
//! standard deviation of the records' rounding (resolution/√12) and s a hyperparameter;
//! Joseph-form covariance update.
//!
//! **Unflagged steps of the axial torque** (the detection and noise-level adjustment of
//! manoeuvring-target tracking, Bar-Shalom, Li & Kirubarajan 2001 §11.2): when the spin
//! rate's normalised innovation ν_W²/S_WW exceeds the χ²₁ 99 % point, the day is taken as
//! a step of the axial level at the start of the gap since the previous record (the day
//! before the record, when the records are daily): the prediction's covariance gets the
//! step's Q_WW = q s², Q_Wb_z = q s, Q_b_zb_z = q (s = ∂W/∂b_z over the gap), with q ≥ 0 the maximum-likelihood step variance from the record itself (S_WW + q s²
//! = ν_W²), and the update is made again with it. The one-step log-likelihood of such a
//! record is that of the two-mode predictive mixture (quiet with probability 0.99, a step
//! with probability [`STEP_PRIOR_PROBABILITY`]).
//!
//! **Manoeuvres** (records flagged as following an attitude manoeuvre): the axis and W
//! restart from the record (covariance R), the unmodelled torques restart at zero with
//! their steady-state σ, and the parameters' covariance is widened by D_i = the mean
//! squared change of parameter i across the earlier manoeuvres of the same pass (the
//! estimate just before one manoeuvre against the estimate just before the next), never
//! below [`MANOEUVRE_WIDENING_FLOOR`] of the a-priori variance; with no earlier manoeuvre
//! the a-priori variance itself is added (a manoeuvre may change the parameters as much as
//! the prior allows).
//!
//! **Failures** (a bad record, a spin the model cannot carry): a pass whose day steps to a
//! record fail (the spin-averaged equations cannot be integrated, or give a state that is
//! not finite) or whose update there is not finite restarts from that record as at a
//! manoeuvre ([`Filter::restart_after_failure`], [`FilterState::restarts`]); the predictor
//! leaves such candidates out of its choice, cuts a forecast at a failed day step and
//! leaves failed past forecasts out of the calibration ([`predictor`]).
//!
//! **Hyperparameters** (correlation time τ, the transverse and axial torque σ, the
//! measurement-noise scale s) are chosen among a small grid ([`HyperparameterGrid`]) by the
//! cumulative one-step-ahead predictive log-likelihood of the records of the history
//! (Harvey 1989 §3.4: prediction-error decomposition); the forecast's covariance is then
//! scaled, lead by lead, so that the 90 % regions of the filter's own past forecasts would
//! have held 90 % of the records ([`calibration`]). Each candidate's pass is causal, so
//! a pass over the records up to day d gives both the filter state at d and the
//! likelihood of everything before d; one pass per candidate serves every prediction
//! start ([`FilterPredictor`] extends its passes as histories grow).
//!
//! Pure: no IO, no async.

pub mod calibration;
pub mod dop853;
pub mod predictor;
pub mod propagation;
pub mod uncertainty;

#[cfg(test)]
pub(crate) mod tests;

use crate::domain::DailyRecord;
use crate::estimate::{Estimate, EstimateError, SatelliteModel, record_state};
use crate::physics::frames::{ra_dec_from_vector, unit_vector_from_ra_dec};
use crate::physics::torques::SpinState;
use crate::units::RAD_S_PER_RPM as RPM_TO_RAD_S;
use crate::work::Cancelled;
use chrono::NaiveDate;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use propagation::{PARAMETER_SCALES, propagate_with_sensitivities};
use serde::Serialize;

pub use predictor::FilterPredictor;

/// Version of the filter's equations (process, update, step detection), part of
/// [`FilterPredictor::fingerprint`]: passes kept by another version are never taken up.
/// 2: the axial unmodelled torque a random-walk level with gated steps (1: a Gauss–Markov
/// process with the transverse correlation time). 3: the day steps' integration steps on
/// the grid of h_max/2^k (results within the integration tolerances of version 2's).
/// 4: a gated step of the axial level acts over the whole gap since the previous record
/// (3: over one day); a pass that cannot be followed to a record restarts from it.
pub const FILTER_ALGORITHM_VERSION: u32 = 4;

/// Dimension of the error state.
pub const STATE_DIM: usize = 9;
/// The error state vector.
pub type StateVector = SVector<f64, STATE_DIM>;
/// The error state covariance.
pub type StateCovariance = SMatrix<f64, STATE_DIM, STATE_DIM>;

// One day (s).
use crate::physics::time::SECONDS_PER_DAY as DAY_S;

/// The manoeuvre widening of a parameter's variance is at least this fraction of its
/// a-priori variance (changes learned from one or two manoeuvres are themselves noisy).
pub const MANOEUVRE_WIDENING_FLOOR: f64 = 0.01;

/// χ²₁ 99 % point: a spin-rate innovation with ν_W²/S_WW above it is taken as an unflagged
/// step of the axial torque (the gate of manoeuvre detection, Bar-Shalom, Li &
/// Kirubarajan 2001 §11.2; false-alarm probability 1 % on quiet days).
pub const STEP_GATE_CHI2: f64 = 6.634_896_601_021_214;

/// Prior probability that a day carries a step of the axial torque, in the predictive
/// mixture of a gated record's likelihood: the gate's false-alarm probability, so that a
/// detection is charged ln(0.01) ≈ −4.6 nats.
pub const STEP_PRIOR_PROBABILITY: f64 = 0.01;

/// σ of the axial unmodelled torque's level at a (re)start, as the spin-rate change it
/// causes (rpm/day): the order of the eddy-current spin-down at the a-priori P (seed 000
/// Table 01: ≈ 0.1–0.2 rpm/day for SCD1 at 90 rpm), i.e. an unmodelled axial torque as
/// large as the modelled one.
pub const AXIAL_LEVEL_PRIOR_RPM_PER_DAY: f64 = 0.1;

/// Resolution of the records: α and δ are given to 0.01°, W to 0.01 rpm (seed 001
/// Tables 1–2).
pub const RECORD_RESOLUTION_DEG: f64 = 0.01;
/// Resolution of W in the records (rpm).
pub const RECORD_RESOLUTION_RPM: f64 = 0.01;

/// The a-priori distribution of the parameters and the filter's fixed settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FilterPrior {
    /// σ of m_z about 0 (A·m²): the order of the residual dipoles of small satellites
    /// (SCD1's fitted m_z is ≈ −1 A·m², docs/torques-estimation.md).
    pub dipole_sigma_a_m2: f64,
    /// Mean of P (m⁴/Ω): seed 000 Table 01 (|P|, ERRATA 6).
    pub eddy_mean_m4_ohm: f64,
    /// σ of P (m⁴/Ω): the a-priori value itself (100 %).
    pub eddy_sigma_m4_ohm: f64,
    /// σ of κ about 0 (N·m): twice the geometric a-priori ≈ 8.9e-7 N·m
    /// (docs/torques-estimation.md).
    pub solar_radiation_sigma_n_m: f64,
}

impl FilterPrior {
    /// The prior of a satellite model (P from the model's a-priori eddy coefficient).
    pub fn for_model(model: &SatelliteModel) -> Self {
        Self {
            dipole_sigma_a_m2: 1.0,
            eddy_mean_m4_ohm: model.prior_eddy_m4_ohm,
            eddy_sigma_m4_ohm: model.prior_eddy_m4_ohm.max(1.0),
            solar_radiation_sigma_n_m: 2.0e-6,
        }
    }

    fn mean_scaled(&self) -> [f64; 3] {
        [0.0, self.eddy_mean_m4_ohm / PARAMETER_SCALES[1], 0.0]
    }

    fn variance_scaled(&self) -> [f64; 3] {
        [
            (self.dipole_sigma_a_m2 / PARAMETER_SCALES[0]).powi(2),
            (self.eddy_sigma_m4_ohm / PARAMETER_SCALES[1]).powi(2),
            (self.solar_radiation_sigma_n_m / PARAMETER_SCALES[2]).powi(2),
        ]
    }
}

/// One set of hyperparameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Hyperparameters {
    /// Correlation time τ of the transverse unmodelled torques (days).
    pub correlation_time_days: f64,
    /// Steady-state σ of each transverse unmodelled torque, expressed as the axis drift it
    /// causes, N/(I_z W) (deg/day).
    pub transverse_sigma_deg_per_day: f64,
    /// σ of the one-day increment of the axial unmodelled torque's random walk, expressed
    /// as the change of the spin-rate change it causes, ΔN/I_z (rpm/day per √day).
    pub axial_sigma_rpm_per_day: f64,
    /// Factor on the σ of the records' rounding.
    pub measurement_noise_scale: f64,
}

impl Hyperparameters {
    /// Steady-state σ of b_x, b_y and the one-day increment σ of b_z (scaled units, µN·m)
    /// at spin rate `w_rad_s`.
    fn torque_sigmas_scaled(&self, axial_inertia_kg_m2: f64, w_rad_s: f64) -> [f64; 3] {
        let h = axial_inertia_kg_m2 * w_rad_s;
        let t = h * self.transverse_sigma_deg_per_day.to_radians() / DAY_S / PARAMETER_SCALES[3];
        let a = axial_inertia_kg_m2 * self.axial_sigma_rpm_per_day * RPM_TO_RAD_S
            / DAY_S
            / PARAMETER_SCALES[5];
        [t, t, a]
    }
}

/// The candidate hyperparameters: every combination of the listed values.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HyperparameterGrid {
    /// τ candidates (days).
    pub correlation_time_days: Vec<f64>,
    /// Transverse σ candidates (deg/day).
    pub transverse_sigma_deg_per_day: Vec<f64>,
    /// Axial σ candidates (rpm/day).
    pub axial_sigma_rpm_per_day: Vec<f64>,
    /// Measurement-noise scale candidates.
    pub measurement_noise_scale: Vec<f64>,
    /// The candidate used while the history holds fewer than
    /// [`Self::min_scored_updates`] scored updates.
    pub default: Hyperparameters,
    /// Scored one-step predictions needed before the likelihood chooses.
    pub min_scored_updates: usize,
}

impl Default for HyperparameterGrid {
    /// Values a factor ≈ 3 apart spanning the physically plausible range, fixed before
    /// any evaluation: τ from a few days (the records' spin-rate steps last 1–3 weeks) to a
    /// month; transverse σ from 0.01°/day (the records' resolution per day) to 0.1°/day
    /// (the size of `combined`'s one-day errors); the axial random walk's daily increment
    /// from 0.003 rpm/day (below the σ of a rate taken from two rounded records,
    /// 0.01 × √(2/12) ≈ 0.004 rpm/day: a level the records cannot tell from constant) to
    /// 0.03 rpm/day (three resolutions a day; larger changes are the gated steps); the
    /// measurement noise at the rounding σ or four times it. The default (used before 3
    /// scored days) is the grid's middle.
    fn default() -> Self {
        Self {
            correlation_time_days: vec![3.0, 10.0, 30.0],
            transverse_sigma_deg_per_day: vec![0.01, 0.03, 0.1],
            axial_sigma_rpm_per_day: vec![0.003, 0.01, 0.03],
            measurement_noise_scale: vec![1.0, 4.0],
            default: Hyperparameters {
                correlation_time_days: 10.0,
                transverse_sigma_deg_per_day: 0.03,
                axial_sigma_rpm_per_day: 0.01,
                measurement_noise_scale: 1.0,
            },
            min_scored_updates: 3,
        }
    }
}

impl HyperparameterGrid {
    /// Every candidate, the default first.
    pub fn candidates(&self) -> Vec<Hyperparameters> {
        let mut out = vec![self.default];
        for &t in &self.correlation_time_days {
            for &tr in &self.transverse_sigma_deg_per_day {
                for &ax in &self.axial_sigma_rpm_per_day {
                    for &s in &self.measurement_noise_scale {
                        let h = Hyperparameters {
                            correlation_time_days: t,
                            transverse_sigma_deg_per_day: tr,
                            axial_sigma_rpm_per_day: ax,
                            measurement_noise_scale: s,
                        };
                        if h != self.default {
                            out.push(h);
                        }
                    }
                }
            }
        }
        out
    }

    /// A grid of one candidate (fixed hyperparameters).
    pub fn fixed(h: Hyperparameters) -> Self {
        Self {
            correlation_time_days: vec![h.correlation_time_days],
            transverse_sigma_deg_per_day: vec![h.transverse_sigma_deg_per_day],
            axial_sigma_rpm_per_day: vec![h.axial_sigma_rpm_per_day],
            measurement_noise_scale: vec![h.measurement_noise_scale],
            default: h,
            min_scored_updates: 0,
        }
    }
}

/// The filter's state after processing a record (or after a prediction step).
#[derive(Debug, Clone, PartialEq)]
pub struct FilterState {
    /// Date of the state (00:00 UTC).
    pub date: NaiveDate,
    /// Mean axis and spin rate.
    pub spin: SpinState,
    /// Mean of the scaled parameters (m_z, P, κ, b_x, b_y, b_z).
    pub parameters: [f64; 6],
    /// Error-state covariance (scaled units, see the module table).
    pub covariance: StateCovariance,
    /// Cumulative one-step predictive log-likelihood of the updates so far (nats).
    pub log_likelihood: f64,
    /// Updates scored in `log_likelihood`.
    pub scored_updates: usize,
    /// Parameter means (m_z, P, κ; scaled) just before each manoeuvre met so far.
    pub pre_manoeuvre_parameters: Vec<[f64; 3]>,
    /// The records the pass could not be followed to and restarted from, as at a
    /// manoeuvre, so far ([`Filter::run_from`]).
    pub restarts: Vec<PassRestart>,
}

impl FilterState {
    /// Whether the mean, the covariance and the likelihood are all finite.
    pub fn is_finite(&self) -> bool {
        self.spin.alpha_rad.is_finite()
            && self.spin.delta_rad.is_finite()
            && self.spin.spin_rate_rad_s.is_finite()
            && self.parameters.iter().all(|p| p.is_finite())
            && self.covariance.iter().all(|c| c.is_finite())
            && self.log_likelihood.is_finite()
    }
}

/// A record a filter pass could not be followed to — the day steps from the previous
/// record failed (the spin-averaged equations could not be integrated, or gave a state
/// that is not finite) or the update at it did — and restarted from, as at a manoeuvre.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PassRestart {
    /// The record's date.
    pub date: NaiveDate,
    /// Why the pass could not be followed to it.
    pub reason: String,
}

/// What a filter pass learned from one record.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Innovation {
    /// Record date.
    pub date: NaiveDate,
    /// Predicted − recorded axis offset along east and north (rad), ΔW (rad/s); zero at
    /// restarts.
    pub residual: [f64; 3],
    /// Log predictive density of the record (nats), `None` at restarts.
    pub log_density: Option<f64>,
    /// Whether the record's spin rate fell outside the gate and was taken as a step of the
    /// axial torque ([`STEP_GATE_CHI2`]).
    pub axial_step: bool,
}

/// A zero-mean trivariate Gaussian of the innovations: the inverse and log-determinant of
/// its covariance.
#[derive(Debug, Clone, Copy)]
struct Gaussian3 {
    inverse: Matrix3<f64>,
    log_det: f64,
}

impl Gaussian3 {
    /// From a covariance (symmetrised); `None` when it is not positive definite.
    fn of(cov: &Matrix3<f64>) -> Option<Self> {
        let chol = (0.5 * (cov + cov.transpose())).cholesky()?;
        Some(Self {
            log_det: 2.0 * chol.l().diagonal().iter().map(|d| d.ln()).sum::<f64>(),
            inverse: chol.inverse(),
        })
    }

    /// ln N(ν; 0, Σ) (nats).
    fn log_density(&self, nu: &Vector3<f64>) -> f64 {
        -0.5 * ((nu.transpose() * self.inverse * nu)[(0, 0)]
            + self.log_det
            + 3.0 * (std::f64::consts::TAU).ln())
    }
}

/// A predicted state with its uncertainty (the filter's forecast product).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ForecastState {
    /// Date (00:00 UTC).
    pub date: NaiveDate,
    /// Mean state.
    pub alpha_rad: f64,
    /// δ (rad).
    pub delta_rad: f64,
    /// W (rad/s).
    pub w_rad_s: f64,
    /// Covariance of the axis error in the tangent plane at the predicted axis (east,
    /// north), rad².
    pub axis_cov_rad2: [[f64; 2]; 2],
    /// Variance of W (rpm²).
    pub w_var_rpm2: f64,
}

/// The sequential estimator of one satellite with fixed hyperparameters.
#[derive(Debug, Clone)]
pub struct Filter<'a> {
    /// The satellite's physical model.
    pub model: &'a SatelliteModel,
    /// The parameters' prior.
    pub prior: FilterPrior,
    /// The hyperparameters.
    pub hyper: Hyperparameters,
}

fn tangent_basis(alpha_rad: f64, delta_rad: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let k = unit_vector_from_ra_dec(alpha_rad, delta_rad);
    let east = Vector3::new(-alpha_rad.sin(), alpha_rad.cos(), 0.0);
    let north = k.cross(&east);
    (k, east, north)
}

impl Filter<'_> {
    /// Correlation times of (b_x, b_y, b_z) (s): τ for the transverse components, ∞ for
    /// the axial random walk.
    fn correlation_times_s(&self) -> [f64; 3] {
        let tau = self.hyper.correlation_time_days * DAY_S;
        [tau, tau, f64::INFINITY]
    }

    /// Variance of the axial level b_z at a (re)start (scaled units²).
    fn axial_level_prior_variance_scaled(&self) -> f64 {
        let s = self.model.inertia_kg_m2[2] * AXIAL_LEVEL_PRIOR_RPM_PER_DAY * RPM_TO_RAD_S
            / DAY_S
            / PARAMETER_SCALES[5];
        s * s
    }

    /// ∂W/∂b_z over `days` days (rad/s per scaled unit of b_z): a constant axial torque
    /// changes W by N Δt / I_z.
    fn spin_rate_per_axial_level(&self, days: i64) -> f64 {
        PARAMETER_SCALES[5] * (days.max(1) as f64 * DAY_S) / self.model.inertia_kg_m2[2]
    }

    /// Measurement-noise covariance of a record at declination `delta_rad` (rad², rad²,
    /// (rad/s)²).
    pub fn measurement_covariance(&self, delta_rad: f64) -> Matrix3<f64> {
        let s = self.hyper.measurement_noise_scale;
        let sa = s * RECORD_RESOLUTION_DEG.to_radians() / 12f64.sqrt();
        let sw = s * RECORD_RESOLUTION_RPM * RPM_TO_RAD_S / 12f64.sqrt();
        Matrix3::from_diagonal(&Vector3::new(
            (sa * delta_rad.cos()).powi(2),
            sa * sa,
            sw * sw,
        ))
    }

    /// The filter's state at a (re)start from `record`: axis and W from the record,
    /// unmodelled torques zero, the transverse ones at their steady-state σ, the axial
    /// level at [`AXIAL_LEVEL_PRIOR_RPM_PER_DAY`]; parameters as given.
    fn restart(
        &self,
        record: &DailyRecord,
        parameters: [f64; 3],
        parameter_cov: Matrix3<f64>,
    ) -> (SpinState, [f64; 6], StateCovariance) {
        let spin = record_state(record);
        let mut cov = StateCovariance::zeros();
        cov.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&self.measurement_covariance(spin.delta_rad));
        cov.fixed_view_mut::<3, 3>(3, 3).copy_from(&parameter_cov);
        let sig = self
            .hyper
            .torque_sigmas_scaled(self.model.inertia_kg_m2[2], spin.spin_rate_rad_s);
        for j in 0..2 {
            cov[(6 + j, 6 + j)] = sig[j] * sig[j];
        }
        cov[(8, 8)] = self.axial_level_prior_variance_scaled();
        (
            spin,
            [parameters[0], parameters[1], parameters[2], 0.0, 0.0, 0.0],
            cov,
        )
    }

    /// The state at the first record of a pass.
    pub fn initial(&self, record: &DailyRecord) -> FilterState {
        let v = self.prior.variance_scaled();
        let (spin, parameters, covariance) = self.restart(
            record,
            self.prior.mean_scaled(),
            Matrix3::from_diagonal(&Vector3::from(v)),
        );
        FilterState {
            date: record.date,
            spin,
            parameters,
            covariance,
            log_likelihood: 0.0,
            scored_updates: 0,
            pre_manoeuvre_parameters: Vec::new(),
            restarts: Vec::new(),
        }
    }

    /// Propagates mean and covariance by one step of `days` days (≥ 1).
    pub fn predict_step(
        &self,
        state: &FilterState,
        days: i64,
    ) -> Result<FilterState, EstimateError> {
        let dt = days as f64 * DAY_S;
        let taus = self.correlation_times_s();
        let prop = propagate_with_sensitivities(
            self.model,
            &state.parameters,
            taus,
            state.date,
            state.spin,
            dt,
        )?;
        let t1 = Matrix3::from_diagonal(&Vector3::new(prop.state.delta_rad.cos(), 1.0, 1.0));
        let t0_inv =
            Matrix3::from_diagonal(&Vector3::new(1.0 / state.spin.delta_rad.cos(), 1.0, 1.0));
        let decay = taus.map(|tau| (-dt / tau).exp());
        let mut f = StateCovariance::identity();
        f.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(t1 * prop.phi * t0_inv));
        f.fixed_view_mut::<3, 6>(0, 3)
            .copy_from(&(t1 * prop.sensitivity));
        for j in 0..3 {
            f[(6 + j, 6 + j)] = decay[j];
        }
        let sig = self
            .hyper
            .torque_sigmas_scaled(self.model.inertia_kg_m2[2], prop.state.spin_rate_rad_s);
        let mut q = StateCovariance::zeros();
        for j in 0..3 {
            let qj = if j < 2 {
                sig[j] * sig[j] * (1.0 - decay[j] * decay[j])
            } else {
                sig[j] * sig[j] * dt / DAY_S
            };
            let s = t1 * prop.sensitivity.column(3 + j);
            let yy = s * s.transpose() * (qj / 3.0);
            let mut block = q.fixed_view_mut::<3, 3>(0, 0);
            block += yy;
            for i in 0..3 {
                q[(i, 6 + j)] += qj * s[i] / 2.0;
                q[(6 + j, i)] += qj * s[i] / 2.0;
            }
            q[(6 + j, 6 + j)] += qj;
        }
        let cov = f * state.covariance * f.transpose() + q;
        let cov = 0.5 * (cov + cov.transpose());
        let mut parameters = state.parameters;
        for j in 0..3 {
            parameters[3 + j] *= decay[j];
        }
        let next = FilterState {
            date: state.date + chrono::Duration::days(days),
            spin: prop.state,
            parameters,
            covariance: cov,
            log_likelihood: state.log_likelihood,
            scored_updates: state.scored_updates,
            pre_manoeuvre_parameters: state.pre_manoeuvre_parameters.clone(),
            restarts: state.restarts.clone(),
        };
        if !next.is_finite() {
            return Err(EstimateError::NonFinite {
                what: "predicted state or covariance",
                date: next.date,
            });
        }
        Ok(next)
    }

    /// Propagates day by day to `date` (≥ the state's date).
    pub fn predict_to(
        &self,
        state: &FilterState,
        date: NaiveDate,
    ) -> Result<FilterState, EstimateError> {
        self.predict_to_checked(state, date, &|| Ok(()))
    }

    /// [`Self::predict_to`], calling `each_day` before every day propagated: its
    /// `Err(Cancelled)` stops the propagation ([`EstimateError::Cancelled`]), so a long gap
    /// in the records (one day step each) can be cancelled, and its progress reported,
    /// between any two days. The days computed are those of [`Self::predict_to`].
    pub fn predict_to_checked(
        &self,
        state: &FilterState,
        date: NaiveDate,
        each_day: &dyn Fn() -> Result<(), Cancelled>,
    ) -> Result<FilterState, EstimateError> {
        let mut s = state.clone();
        while s.date < date {
            each_day()?;
            s = self.predict_step(&s, 1)?;
        }
        Ok(s)
    }

    /// The record's offsets from the predicted state: (east, north) of the recorded axis in
    /// the tangent plane at the predicted axis (rad) and W_rec − W_pred (rad/s).
    fn innovation(state: &FilterState, record: &DailyRecord) -> Vector3<f64> {
        let [e, n] = axis_offset_rad(state.spin.alpha_rad, state.spin.delta_rad, record);
        Vector3::new(
            e,
            n,
            record.w_rpm * RPM_TO_RAD_S - state.spin.spin_rate_rad_s,
        )
    }

    /// Processes one record on a state already propagated to the record's date one day
    /// after the previous record: [`Self::process_after_gap`] of one day.
    pub fn process(
        &self,
        predicted: FilterState,
        record: &DailyRecord,
    ) -> (FilterState, Innovation) {
        self.process_after_gap(predicted, record, 1)
    }

    /// Processes one record on a state already propagated to the record's date
    /// `gap_days` days after the previous record: a measurement update, or a restart at a
    /// manoeuvre record. A step of the axial level the update detects is taken at the
    /// start of the gap (its effect on W grows over all of it).
    pub fn process_after_gap(
        &self,
        predicted: FilterState,
        record: &DailyRecord,
        gap_days: i64,
    ) -> (FilterState, Innovation) {
        if record.attitude_manoeuvre {
            return (
                self.manoeuvre(predicted, record),
                Innovation {
                    date: record.date,
                    residual: [0.0; 3],
                    log_density: None,
                    axial_step: false,
                },
            );
        }
        let nu = Self::innovation(&predicted, record);
        let r = self.measurement_covariance(predicted.spin.delta_rad);
        let Some(quiet) = Gaussian3::of(&(predicted.covariance.fixed_view::<3, 3>(0, 0) + r))
        else {
            // A singular innovation covariance cannot happen with R > 0; keep the prediction.
            return (
                predicted,
                Innovation {
                    date: record.date,
                    residual: [-nu[0], -nu[1], -nu[2]],
                    log_density: None,
                    axial_step: false,
                },
            );
        };
        let quiet_log_density = quiet.log_density(&nu);
        let mut p = predicted.covariance;
        let mut gain_from = quiet;
        let mut log_density = quiet_log_density;
        let mut axial_step = false;
        let s_ww = p[(2, 2)] + r[(2, 2)];
        if nu[2] * nu[2] > STEP_GATE_CHI2 * s_ww {
            // An unflagged step of the axial level at the start of the gap since the
            // previous record: its maximum-likelihood variance q makes S_WW + q s² = ν_W².
            let sw = self.spin_rate_per_axial_level(gap_days);
            let q = (nu[2] * nu[2] - s_ww) / (sw * sw);
            p[(2, 2)] += q * sw * sw;
            p[(2, 8)] += q * sw;
            p[(8, 2)] += q * sw;
            p[(8, 8)] += q;
            if let Some(step) = Gaussian3::of(&(p.fixed_view::<3, 3>(0, 0) + r)) {
                let step_log_density = step.log_density(&nu);
                let a = (1.0 - STEP_PRIOR_PROBABILITY).ln() + quiet_log_density;
                let b = STEP_PRIOR_PROBABILITY.ln() + step_log_density;
                let top = a.max(b);
                log_density = top + ((a - top).exp() + (b - top).exp()).ln();
                gain_from = step;
                axial_step = true;
            } else {
                p = predicted.covariance;
            }
        }
        let s_inv = gain_from.inverse;
        let pht = p.fixed_view::<9, 3>(0, 0).into_owned();
        let k = pht * s_inv;
        let dx: StateVector = k * nu;
        let mut ikh = StateCovariance::identity();
        {
            let mut left = ikh.fixed_view_mut::<9, 3>(0, 0);
            left -= k;
        }
        let cov = ikh * p * ikh.transpose() + k * r * k.transpose();
        let cov = 0.5 * (cov + cov.transpose());
        let (kk, east, north) = tangent_basis(predicted.spin.alpha_rad, predicted.spin.delta_rad);
        let axis = (kk + east * dx[0] + north * dx[1]).normalize();
        let (alpha_rad, delta_rad) = ra_dec_from_vector(&axis);
        let mut parameters = predicted.parameters;
        for (i, p) in parameters.iter_mut().enumerate() {
            *p += dx[3 + i];
        }
        let state = FilterState {
            date: predicted.date,
            spin: SpinState {
                alpha_rad,
                delta_rad,
                spin_rate_rad_s: predicted.spin.spin_rate_rad_s + dx[2],
            },
            parameters,
            covariance: cov,
            log_likelihood: predicted.log_likelihood + log_density,
            scored_updates: predicted.scored_updates + 1,
            pre_manoeuvre_parameters: predicted.pre_manoeuvre_parameters,
            restarts: predicted.restarts,
        };
        (
            state,
            Innovation {
                date: record.date,
                residual: [-nu[0], -nu[1], -nu[2]],
                log_density: Some(log_density),
                axial_step,
            },
        )
    }

    /// The widening D (scaled variances of m_z, P, κ) a manoeuvre adds, learned from the
    /// parameter means just before the earlier manoeuvres and now.
    pub fn manoeuvre_widening(&self, pre_manoeuvre: &[[f64; 3]], now: [f64; 3]) -> [f64; 3] {
        let prior = self.prior.variance_scaled();
        if pre_manoeuvre.is_empty() {
            return prior;
        }
        let mut seq: Vec<[f64; 3]> = pre_manoeuvre.to_vec();
        seq.push(now);
        let n = (seq.len() - 1) as f64;
        let mut d = [0.0; 3];
        for w in seq.windows(2) {
            for i in 0..3 {
                d[i] += (w[1][i] - w[0][i]).powi(2) / n;
            }
        }
        for i in 0..3 {
            d[i] = d[i].max(MANOEUVRE_WIDENING_FLOOR * prior[i]);
        }
        d
    }

    fn manoeuvre(&self, predicted: FilterState, record: &DailyRecord) -> FilterState {
        let now = [
            predicted.parameters[0],
            predicted.parameters[1],
            predicted.parameters[2],
        ];
        let d = self.manoeuvre_widening(&predicted.pre_manoeuvre_parameters, now);
        let mut pcov: Matrix3<f64> = predicted.covariance.fixed_view::<3, 3>(3, 3).into_owned();
        for i in 0..3 {
            pcov[(i, i)] += d[i];
        }
        let (spin, parameters, covariance) = self.restart(record, now, pcov);
        let mut pre = predicted.pre_manoeuvre_parameters;
        pre.push(now);
        FilterState {
            date: record.date,
            spin,
            parameters,
            covariance,
            log_likelihood: predicted.log_likelihood,
            scored_updates: predicted.scored_updates,
            pre_manoeuvre_parameters: pre,
            restarts: predicted.restarts,
        }
    }

    /// The state after `record` when the pass cannot be followed to it from `last` (the
    /// state after the previous record): a restart from the record as at a manoeuvre
    /// ([`Self::manoeuvre`]: axis and W from the record, the unmodelled torques reset, the
    /// parameters' covariance widened), recorded in [`FilterState::restarts`]. The
    /// likelihood carries on (the record is not scored). When `last` itself is not finite,
    /// the parameters restart from the prior.
    pub fn restart_after_failure(
        &self,
        last: &FilterState,
        record: &DailyRecord,
        reason: String,
    ) -> FilterState {
        let mut restarted = if last.is_finite() {
            let mut at = last.clone();
            at.date = record.date;
            self.manoeuvre(at, record)
        } else {
            let mut s = self.initial(record);
            s.log_likelihood = if last.log_likelihood.is_finite() {
                last.log_likelihood
            } else {
                0.0
            };
            s.scored_updates = last.scored_updates;
            s.pre_manoeuvre_parameters = last.pre_manoeuvre_parameters.clone();
            s.restarts = last.restarts.clone();
            s
        };
        restarted.restarts.push(PassRestart {
            date: record.date,
            reason,
        });
        restarted
    }

    /// Continues a pass from `state` (after its last record) over `records` (later,
    /// increasing dates), returning the state after each record and its innovation.
    /// `each_day` is called before every day the pass propagates (between records, and
    /// across a gap in them, day by day): its `Err(Cancelled)` stops the pass.
    pub fn run_from(
        &self,
        state: FilterState,
        records: &[DailyRecord],
        each_day: &dyn Fn() -> Result<(), Cancelled>,
    ) -> Result<Vec<(FilterState, Innovation)>, EstimateError> {
        let mut out = Vec::with_capacity(records.len());
        let mut s = state;
        for r in records {
            if r.date <= s.date {
                // A record not after the state (a duplicate date) keeps the state.
                out.push((
                    s.clone(),
                    Innovation {
                        date: r.date,
                        residual: [0.0; 3],
                        log_density: None,
                        axial_step: false,
                    },
                ));
                continue;
            }
            let restart = |reason: String| {
                if r.attitude_manoeuvre && s.is_finite() {
                    // The record restarts the pass anyway, from parameters that the day
                    // steps do not change.
                    let mut at = s.clone();
                    at.date = r.date;
                    return self.process(at, r);
                }
                (
                    self.restart_after_failure(&s, r, reason),
                    Innovation {
                        date: r.date,
                        residual: [0.0; 3],
                        log_density: None,
                        axial_step: false,
                    },
                )
            };
            let (next, innovation) = match self.predict_to_checked(&s, r.date, each_day) {
                Err(EstimateError::Cancelled(c)) => return Err(c.into()),
                Err(e) => restart(format!(
                    "the day steps from {} to this record failed: {e}",
                    s.date
                )),
                Ok(predicted) => {
                    let gap_days = (r.date - s.date).num_days();
                    let (next, innovation) = self.process_after_gap(predicted, r, gap_days);
                    if next.is_finite() {
                        (next, innovation)
                    } else {
                        restart(
                            "the update at this record gave a state, covariance or likelihood that is not finite"
                                .to_string(),
                        )
                    }
                }
            };
            s = next.clone();
            out.push((next, innovation));
        }
        Ok(out)
    }

    /// A full pass over `records` (date order): the state after each record.
    pub fn run(
        &self,
        records: &[DailyRecord],
    ) -> Result<Vec<(FilterState, Innovation)>, EstimateError> {
        let Some(first) = records.first() else {
            return Ok(Vec::new());
        };
        let s0 = self.initial(first);
        let mut out = vec![(
            s0.clone(),
            Innovation {
                date: first.date,
                residual: [0.0; 3],
                log_density: None,
                axial_step: false,
            },
        )];
        out.extend(self.run_from(s0, &records[1..], &|| Ok(()))?);
        Ok(out)
    }

    /// The forecast from `state` to each of `dates` (increasing, ≥ the state's date).
    pub fn forecast(
        &self,
        state: &FilterState,
        dates: &[NaiveDate],
    ) -> Result<Vec<ForecastState>, EstimateError> {
        let mut s = state.clone();
        let mut out = Vec::with_capacity(dates.len());
        for d in dates {
            s = self.predict_to(&s, *d)?;
            out.push(forecast_state(&s));
        }
        Ok(out)
    }
}

/// The recorded axis of `record` in the tangent plane at the axis (α, δ): (east, north),
/// rad, by the exact logarithmic map (the angle to the recorded axis along the great
/// circle towards it).
pub fn axis_offset_rad(alpha_rad: f64, delta_rad: f64, record: &DailyRecord) -> [f64; 2] {
    let (k, east, north) = tangent_basis(alpha_rad, delta_rad);
    let kr = unit_vector_from_ra_dec(record.alpha_deg.to_radians(), record.delta_deg.to_radians());
    let angle = k.cross(&kr).norm().atan2(k.dot(&kr));
    let tangential = kr - k * k.dot(&kr);
    let n = tangential.norm();
    let t = if n > 0.0 {
        tangential * (angle / n)
    } else {
        Vector3::zeros()
    };
    [t.dot(&east), t.dot(&north)]
}

/// The forecast product of a filter state: mean and the (east, north) axis covariance and
/// W variance in edge-ready units.
pub fn forecast_state(s: &FilterState) -> ForecastState {
    let c = &s.covariance;
    ForecastState {
        date: s.date,
        alpha_rad: s.spin.alpha_rad,
        delta_rad: s.spin.delta_rad,
        w_rad_s: s.spin.spin_rate_rad_s,
        axis_cov_rad2: [[c[(0, 0)], c[(0, 1)]], [c[(1, 0)], c[(1, 1)]]],
        w_var_rpm2: c[(2, 2)] / (RPM_TO_RAD_S * RPM_TO_RAD_S),
    }
}

/// The parameter estimates of a state, in physical units, each with its standard error
/// σ = √P_ii from the state's covariance: m_z, P, κ, then the three unmodelled torques.
pub fn parameter_estimates(s: &FilterState) -> Vec<Estimate> {
    const NAMES: [&str; 6] = [
        "dipole_z_a_m2",
        "eddy_m4_ohm",
        "solar_radiation_n_m",
        "unmodelled_x_n_m",
        "unmodelled_y_n_m",
        "unmodelled_z_n_m",
    ];
    (0..6)
        .map(|i| Estimate {
            name: NAMES[i],
            value: s.parameters[i] * PARAMETER_SCALES[i],
            standard_error: s.covariance[(3 + i, 3 + i)].max(0.0).sqrt() * PARAMETER_SCALES[i],
        })
        .collect()
}
