//! Numerical rigid-body attitude propagation (seed 000 §2.2 and §4): the quaternion
//! kinematics (eq. 07, ERRATA 1) and Euler's equations (eq. 06) integrated together with
//! an adaptive embedded 8th-order Runge–Kutta method, torque-free or with the eddy-current
//! torque in the tilted-dipole field.
//!
//! State vector (7 components, the order of seed 000's tables):
//! `y = [q1, q2, q3, q4, p, q, r]` — the attitude quaternion (scalar last, body relative
//! to equatorial, see [`crate::physics::quaternion`]) and the body rates ω = (p, q, r)
//! (rad/s) about the principal axes x, y, z (z = spin axis).
//!
//! Integrator: DOP853 (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.10: 8th order with
//! 5th- and 3rd-order error estimators and a 7th-order dense output) from the
//! `differential-equations` crate. Output is produced exactly at the requested times by the
//! dense output. Tolerances `rtol`/`atol` are settable; the number of right-hand-side
//! evaluations is reported.
//!
//! **Quaternion normalisation**: the quaternion is *not* renormalised (no projection,
//! neither during the integration nor at output). The corrected kinematics (ERRATA 1)
//! conserve |q| exactly, but DOP853's truncation error makes |q| drift (measured: 1.8e-10
//! over 6000 s of SCD1 spin at rtol 1e-12). The integrated equations therefore carry the
//! constraint-stabilising term k(1 − |q|²)q, k = [`IntegratorSettings::quaternion_norm_gain_per_s`]
//! (1/s by default), which vanishes on |q| = 1 and so leaves the exact solution unchanged;
//! with it |q| stays within 1e-12 of 1 (measured 3e-13 over the same run). The raw norm is
//! reported ([`AttitudeSample::quaternion_norm`]). The attitude matrix inside the
//! right-hand side divides by |q|² ([`AttitudeQuaternion::dcm_body_from_equatorial`]), so
//! the field is always rotated by a proper rotation.

use crate::physics::frames::{dcm_sat_from_equatorial, ra_dec_from_vector, wrap_pi};
use crate::physics::geomag::{EquatorialField, OrbitDipoleField};
use crate::physics::quaternion::{AttitudeQuaternion, QuaternionError};
use crate::physics::torques::eddy::EddyCurrentTorque;
use differential_equations::control::ControlFlag;
use differential_equations::interpolate::Interpolation;
use differential_equations::prelude::{ExplicitRungeKutta, IVP, ODE};
use differential_equations::solout::Solout;
use differential_equations::solution::Solution;
use nalgebra::{Matrix3, SVector, Vector3};
use thiserror::Error;

/// The integrator's state vector `[q1, q2, q3, q4, p, q, r]`.
pub type StateVector = SVector<f64, 7>;

/// Errors from the rigid-body propagator.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RigidBodyError {
    /// Principal moments of inertia that no rigid body has.
    #[error(
        "invalid principal inertia (Ix, Iy, Iz) = ({ix_kg_m2}, {iy_kg_m2}, {iz_kg_m2}) kg·m²: {reason}"
    )]
    InvalidInertia {
        /// I_x (kg·m²).
        ix_kg_m2: f64,
        /// I_y (kg·m²).
        iy_kg_m2: f64,
        /// I_z (kg·m²).
        iz_kg_m2: f64,
        /// What is wrong.
        reason: String,
    },
    /// Invalid initial state.
    #[error("invalid initial state: {0}")]
    InvalidState(String),
    /// The quaternion could not be built.
    #[error(transparent)]
    Quaternion(#[from] QuaternionError),
    /// Invalid integrator settings.
    #[error("invalid integrator settings: {0}")]
    InvalidSettings(String),
    /// Invalid output times.
    #[error("invalid output times: {0}")]
    InvalidOutputTimes(String),
    /// The integrator stopped.
    #[error("integration failed: {0}")]
    Integration(String),
}

/// Principal moments of inertia (kg·m²); z is the spin axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrincipalInertia {
    /// I_x (kg·m²).
    pub ix_kg_m2: f64,
    /// I_y (kg·m²).
    pub iy_kg_m2: f64,
    /// I_z (kg·m²).
    pub iz_kg_m2: f64,
}

impl PrincipalInertia {
    /// Principal inertias, checked: finite, positive and satisfying the triangle
    /// inequalities I_a + I_b ≥ I_c of a real mass distribution.
    pub fn new(ix_kg_m2: f64, iy_kg_m2: f64, iz_kg_m2: f64) -> Result<Self, RigidBodyError> {
        let bad = |reason: &str| {
            Err(RigidBodyError::InvalidInertia {
                ix_kg_m2,
                iy_kg_m2,
                iz_kg_m2,
                reason: reason.to_string(),
            })
        };
        let v = [ix_kg_m2, iy_kg_m2, iz_kg_m2];
        if v.iter().any(|x| !x.is_finite() || *x <= 0.0) {
            return bad("moments must be finite and positive");
        }
        let tol = 1e-12 * (ix_kg_m2 + iy_kg_m2 + iz_kg_m2);
        if ix_kg_m2 + iy_kg_m2 + tol < iz_kg_m2
            || iy_kg_m2 + iz_kg_m2 + tol < ix_kg_m2
            || iz_kg_m2 + ix_kg_m2 + tol < iy_kg_m2
        {
            return bad("triangle inequality violated");
        }
        Ok(Self {
            ix_kg_m2,
            iy_kg_m2,
            iz_kg_m2,
        })
    }

    /// The inertia tensor diag(I_x, I_y, I_z) (kg·m²).
    pub fn matrix(&self) -> Matrix3<f64> {
        Matrix3::from_diagonal(&Vector3::new(self.ix_kg_m2, self.iy_kg_m2, self.iz_kg_m2))
    }
}

/// Euler's equations for a rigid body in principal axes, seed 000 eq. (06)
/// (Wertz 1978 eq. 16-49):
///
/// ```text
/// ṗ = M_x/I_x + (I_y − I_z)/I_x · q r
/// q̇ = M_y/I_y + (I_z − I_x)/I_y · p r
/// ṙ = M_z/I_z + (I_x − I_y)/I_z · p q
/// ```
/// `omega_body_rad_s` = (p, q, r) (rad/s), `torque_body_n_m` = (M_x, M_y, M_z) (N·m);
/// returns (ṗ, q̇, ṙ) (rad/s²).
pub fn euler_derivative(
    inertia: &PrincipalInertia,
    omega_body_rad_s: &Vector3<f64>,
    torque_body_n_m: &Vector3<f64>,
) -> Vector3<f64> {
    let (p, q, r) = (omega_body_rad_s.x, omega_body_rad_s.y, omega_body_rad_s.z);
    let PrincipalInertia {
        ix_kg_m2: ix,
        iy_kg_m2: iy,
        iz_kg_m2: iz,
    } = *inertia;
    Vector3::new(
        torque_body_n_m.x / ix + (iy - iz) / ix * q * r,
        torque_body_n_m.y / iy + (iz - ix) / iy * p * r,
        torque_body_n_m.z / iz + (ix - iy) / iz * p * q,
    )
}

/// Attitude and body rates at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidBodyState {
    /// Attitude quaternion (body relative to equatorial, scalar last).
    pub attitude: AttitudeQuaternion,
    /// Body rates ω = (p, q, r) about the principal axes (rad/s).
    pub omega_body_rad_s: Vector3<f64>,
}

impl RigidBodyState {
    /// The initial state of seed 000 §4: the spin axis (body z) at right ascension
    /// `alpha_rad` and declination `delta_rad`, spinning at `spin_rate_rad_s` about it
    /// (p = q = 0, r = W).
    ///
    /// The attitude matrix is seed 001 eq. (3) (x axis in the equator,
    /// [`crate::physics::frames::dcm_sat_from_equatorial`]) and the quaternion comes from
    /// it by eq. (05) with Shepperd's fallback (robust when q4 ≈ 0). ERRATA 7 establishes
    /// that seed 000's printed initial quaternions were built this way.
    pub fn from_spin_axis(
        alpha_rad: f64,
        delta_rad: f64,
        spin_rate_rad_s: f64,
    ) -> Result<Self, RigidBodyError> {
        if !(alpha_rad.is_finite() && delta_rad.is_finite() && spin_rate_rad_s.is_finite()) {
            return Err(RigidBodyError::InvalidState("non-finite α, δ or W".into()));
        }
        if delta_rad.abs() > std::f64::consts::FRAC_PI_2 {
            return Err(RigidBodyError::InvalidState(format!(
                "declination {delta_rad} rad outside [−π/2, π/2]"
            )));
        }
        let attitude = AttitudeQuaternion::from_dcm_body_from_equatorial(
            &dcm_sat_from_equatorial(alpha_rad, delta_rad),
        )?;
        Ok(Self {
            attitude,
            omega_body_rad_s: Vector3::new(0.0, 0.0, spin_rate_rad_s),
        })
    }

    /// A state from an explicit quaternion (normalised here; an error if it is degenerate or
    /// more than 1e-6 away from unit norm, which signals a units or typing slip) and body
    /// rates (rad/s).
    pub fn from_quaternion_and_rates(
        attitude: AttitudeQuaternion,
        omega_body_rad_s: Vector3<f64>,
    ) -> Result<Self, RigidBodyError> {
        let n = attitude.norm();
        if !(n.is_finite() && (n - 1.0).abs() <= 1e-6) {
            return Err(RigidBodyError::InvalidState(format!(
                "quaternion norm {n} is not 1 (±1e-6)"
            )));
        }
        if !omega_body_rad_s.iter().all(|x| x.is_finite()) {
            return Err(RigidBodyError::InvalidState("non-finite body rates".into()));
        }
        Ok(Self {
            attitude: attitude.normalized()?,
            omega_body_rad_s,
        })
    }

    /// The integrator state `[q1, q2, q3, q4, p, q, r]`.
    pub fn to_vector(&self) -> StateVector {
        let q = self.attitude;
        let w = self.omega_body_rad_s;
        StateVector::from([q.q1, q.q2, q.q3, q.q4, w.x, w.y, w.z])
    }

    /// The state of an integrator vector `[q1, q2, q3, q4, p, q, r]` (not renormalised).
    pub fn from_vector(y: &StateVector) -> Self {
        Self {
            attitude: AttitudeQuaternion::new(y[0], y[1], y[2], y[3]),
            omega_body_rad_s: Vector3::new(y[4], y[5], y[6]),
        }
    }

    /// Angular momentum H = I ω in the body frame (kg·m²/s).
    pub fn angular_momentum_body(&self, inertia: &PrincipalInertia) -> Vector3<f64> {
        inertia.matrix() * self.omega_body_rad_s
    }

    /// Angular momentum in the equatorial frame, Aᵀ I ω (kg·m²/s) — constant when no torque
    /// acts.
    pub fn angular_momentum_equatorial(&self, inertia: &PrincipalInertia) -> Vector3<f64> {
        self.attitude.dcm_body_from_equatorial().transpose() * self.angular_momentum_body(inertia)
    }

    /// Rotational kinetic energy T = ½ ωᵀ I ω (J).
    pub fn kinetic_energy_j(&self, inertia: &PrincipalInertia) -> f64 {
        0.5 * self
            .omega_body_rad_s
            .dot(&self.angular_momentum_body(inertia))
    }

    /// Right ascension and declination (rad) of the spin axis — the body z axis, third row
    /// of A(q) (seed 001's k̂, the axis the control-centre records give).
    pub fn spin_axis_ra_dec_rad(&self) -> (f64, f64) {
        ra_dec_from_vector(&self.attitude.body_z_equatorial())
    }
}

/// An external torque acting on the body.
pub trait BodyTorque {
    /// The torque (N·m, body frame) at `t_s` seconds after the start, for the attitude
    /// `attitude` (its matrix is eq. 04; it may be off unit norm by the integration error,
    /// see [`AttitudeQuaternion::dcm_body_from_equatorial`]) and body rates `omega_body_rad_s`.
    fn torque_body_n_m(
        &self,
        t_s: f64,
        attitude: &AttitudeQuaternion,
        omega_body_rad_s: &Vector3<f64>,
    ) -> Vector3<f64>;
}

/// No external torque: seed 000's "movimento livre de torques externos".
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TorqueFree;

impl BodyTorque for TorqueFree {
    fn torque_body_n_m(
        &self,
        _t_s: f64,
        _attitude: &AttitudeQuaternion,
        _omega: &Vector3<f64>,
    ) -> Vector3<f64> {
        Vector3::zeros()
    }
}

/// The eddy-current torque of seed 000 eq. (09) in the tilted-dipole field along the
/// orbit: N = P · B_b × (B_b × ω) with B_b = A(q) · B_eq(t) (eqs. 35–39).
///
/// `F` is the field source: the exact [`OrbitDipoleField`] or its Chebyshev table
/// [`crate::physics::geomag::TabulatedOrbitField`] (what [`simulate`] uses; same field to < 1e-13 relative).
#[derive(Debug, Clone, PartialEq)]
pub struct EddyCurrentInDipoleField<F: EquatorialField = OrbitDipoleField> {
    /// The field along the orbit.
    pub field: F,
    /// The eddy-current model (coefficient P).
    pub eddy: EddyCurrentTorque,
}

impl<F: EquatorialField> BodyTorque for EddyCurrentInDipoleField<F> {
    fn torque_body_n_m(
        &self,
        t_s: f64,
        attitude: &AttitudeQuaternion,
        omega_body_rad_s: &Vector3<f64>,
    ) -> Vector3<f64> {
        // Eq. (39), B_body = A(q)·B_eq (`geomag::field_body_t`), evaluated without forming A.
        let b_body = attitude.rotate_equatorial_to_body(&self.field.field_equatorial_t(t_s));
        self.eddy.torque_body_n_m(&b_body, omega_body_rad_s)
    }
}

/// The equations of motion: kinematics (07) + Euler (06) under a torque model.
#[derive(Debug, Clone)]
pub struct AttitudeDynamics<M: BodyTorque> {
    /// Principal inertias.
    pub inertia: PrincipalInertia,
    /// The torque model.
    pub torque: M,
}

impl<M: BodyTorque> AttitudeDynamics<M> {
    /// dy/dt for the state `y = [q1..q4, p, q, r]` at `t_s`: eq. (07) with ERRATA 1, eq. (06).
    pub fn derivative(&self, t_s: f64, y: &StateVector) -> StateVector {
        let q = AttitudeQuaternion::new(y[0], y[1], y[2], y[3]);
        let w = Vector3::new(y[4], y[5], y[6]);
        let torque = self.torque.torque_body_n_m(t_s, &q, &w);
        let dq = q.kinematics_derivative(&w);
        let dw = euler_derivative(&self.inertia, &w, &torque);
        StateVector::from([dq[0], dq[1], dq[2], dq[3], dw.x, dw.y, dw.z])
    }
}

impl<M: BodyTorque> ODE<f64, StateVector> for AttitudeDynamics<M> {
    fn diff(&self, t: f64, y: &StateVector, dydt: &mut StateVector) {
        *dydt = self.derivative(t, y);
    }
}

/// Settings of the adaptive DOP853 integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegratorSettings {
    /// Relative tolerance (per component, of max(|y_old|, |y_new|)).
    pub rtol: f64,
    /// Absolute tolerance (per component; quaternion components are O(1), rates in rad/s).
    pub atol: f64,
    /// Maximum number of steps per output interval before giving up.
    pub max_steps: usize,
    /// Gain k (1/s) of the quaternion-norm stabilisation term k(1 − |q|²)q added to the
    /// kinematics (0 disables it; see [`propagate`]).
    pub quaternion_norm_gain_per_s: f64,
}

impl Default for IntegratorSettings {
    /// rtol = 1e-12 (the validation's reference setting), atol = 1e-14, at most 10⁷ steps
    /// per output interval, norm-stabilisation gain 1/s.
    fn default() -> Self {
        Self {
            rtol: 1e-12,
            atol: 1e-14,
            max_steps: 10_000_000,
            quaternion_norm_gain_per_s: 1.0,
        }
    }
}

impl IntegratorSettings {
    fn validate(&self) -> Result<(), RigidBodyError> {
        if !(self.rtol.is_finite() && self.rtol > 0.0 && self.rtol < 1.0) {
            return Err(RigidBodyError::InvalidSettings(format!(
                "rtol {} outside (0, 1)",
                self.rtol
            )));
        }
        if self.rtol < 1e-15 {
            return Err(RigidBodyError::InvalidSettings(format!(
                "rtol {} below 1e-15 (below double-precision resolution)",
                self.rtol
            )));
        }
        if !(self.atol.is_finite() && self.atol > 0.0) {
            return Err(RigidBodyError::InvalidSettings(format!(
                "atol {} must be positive",
                self.atol
            )));
        }
        if !(self.quaternion_norm_gain_per_s.is_finite()
            && (0.0..=100.0).contains(&self.quaternion_norm_gain_per_s))
        {
            return Err(RigidBodyError::InvalidSettings(format!(
                "quaternion norm gain {} 1/s outside [0, 100]",
                self.quaternion_norm_gain_per_s
            )));
        }
        if self.max_steps == 0 {
            return Err(RigidBodyError::InvalidSettings(
                "max_steps must be positive".into(),
            ));
        }
        Ok(())
    }
}

/// Counters of one integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct IntegrationStats {
    /// Right-hand-side evaluations (including those for the dense output and the initial
    /// step-size estimate).
    pub rhs_evaluations: usize,
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected steps.
    pub rejected_steps: usize,
}

/// The state at one output time, with derived quantities (seed 000 Tables 02–07 columns).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeSample {
    /// Time since the start (s).
    pub t_s: f64,
    /// Attitude and rates as integrated (the quaternion is not renormalised).
    pub state: RigidBodyState,
    /// |ω| (rad/s): seed 000's "módulo da velocidade de rotação".
    pub spin_rate_rad_s: f64,
    /// Spin-axis (body z) right ascension α (rad, [0, 2π)).
    pub spin_axis_alpha_rad: f64,
    /// Spin-axis (body z) declination δ (rad).
    pub spin_axis_delta_rad: f64,
}

impl AttitudeSample {
    /// The sample of a state at `t_s`.
    pub fn from_state(t_s: f64, state: RigidBodyState) -> Self {
        let (a, d) = state.spin_axis_ra_dec_rad();
        Self {
            t_s,
            state,
            spin_rate_rad_s: state.omega_body_rad_s.norm(),
            spin_axis_alpha_rad: a,
            spin_axis_delta_rad: d,
        }
    }

    /// |q| of the integrated quaternion (1 up to the integration error).
    pub fn quaternion_norm(&self) -> f64 {
        self.state.attitude.norm()
    }

    /// The sample's columns `[q1, q2, q3, q4, p, q, r, |ω|, α, δ]` (quaternion
    /// dimensionless, rates rad/s, angles rad).
    pub fn columns(&self) -> [f64; 10] {
        let q = self.state.attitude;
        let w = self.state.omega_body_rad_s;
        [
            q.q1,
            q.q2,
            q.q3,
            q.q4,
            w.x,
            w.y,
            w.z,
            self.spin_rate_rad_s,
            self.spin_axis_alpha_rad,
            self.spin_axis_delta_rad,
        ]
    }
}

/// The column-wise difference torqued − torque-free at one time (seed 000 Tables 04 and 07,
/// whose r column is negative as the torque slows the spin).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleDifference {
    /// Time since the start (s).
    pub t_s: f64,
    /// `[Δq1, Δq2, Δq3, Δq4, Δp, Δq, Δr, Δ|ω|, Δα, Δδ]`; Δα is wrapped into (−π, π].
    pub columns: [f64; 10],
}

impl SampleDifference {
    /// `torqued − free`, column by column (both at the same time).
    pub fn between(torqued: &AttitudeSample, free: &AttitudeSample) -> Self {
        let (a, b) = (torqued.columns(), free.columns());
        let mut c = [0.0; 10];
        for k in 0..10 {
            c[k] = a[k] - b[k];
        }
        c[8] = wrap_pi(c[8]);
        Self {
            t_s: torqued.t_s,
            columns: c,
        }
    }
}

/// The output of one integration: samples at the requested times plus counters.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// One sample per requested output time, in order.
    pub samples: Vec<AttitudeSample>,
    /// Integrator counters.
    pub stats: IntegrationStats,
}

/// The equations actually integrated: [`AttitudeDynamics::derivative`] plus the
/// constraint-stabilising term `k (1 − |q|²) q` on the quaternion rate (Baumgarte-type
/// stabilisation of the invariant |q| = 1; e.g. Markley & Crassidis 2014 §3.3.5). On the
/// unit sphere the term vanishes, so the exact solution is unchanged; off it, |q|² − 1
/// decays at the rate 2k instead of drifting with the integration error.
struct Integrated<'a, M: BodyTorque> {
    dynamics: &'a AttitudeDynamics<M>,
    norm_gain_per_s: f64,
}

impl<M: BodyTorque> ODE<f64, StateVector> for Integrated<'_, M> {
    fn diff(&self, t: f64, y: &StateVector, dydt: &mut StateVector) {
        *dydt = self.dynamics.derivative(t, y);
        if self.norm_gain_per_s != 0.0 {
            let n2 = y[0] * y[0] + y[1] * y[1] + y[2] * y[2] + y[3] * y[3];
            let c = self.norm_gain_per_s * (1.0 - n2);
            for k in 0..4 {
                dydt[k] += c * y[k];
            }
        }
    }
}

/// Keeps only the last accepted state of an integration (the state at its end time).
struct EndState<'a> {
    last: &'a mut (f64, StateVector),
}

impl Solout<f64, StateVector> for EndState<'_> {
    fn solout<I>(
        &mut self,
        t_curr: f64,
        _t_prev: f64,
        y_curr: &StateVector,
        _y_prev: &StateVector,
        _interpolator: &mut I,
        _solution: &mut Solution<f64, StateVector>,
    ) -> ControlFlag<f64, StateVector>
    where
        I: Interpolation<f64, StateVector> + ?Sized,
    {
        *self.last = (t_curr, *y_curr);
        ControlFlag::Continue
    }
}

/// Integrates `dynamics` from `initial` at t = 0 and returns the state exactly at each of
/// `output_times_s` (s, non-decreasing, ≥ 0).
///
/// Exact output times by step control: the integration runs segment by segment between
/// consecutive output times and the last step of each segment is shortened to land on the
/// output time, so every output is an integrator step end (no interpolation). The next
/// segment starts with the previous segment's mean step. (DOP853's dense output in
/// `differential-equations` 0.7 is not used: its higher-order interpolation terms have
/// s and 1 − s swapped relative to Hairer's CONTD8, which we measured as a 1e-9 error at
/// rtol = 1e-12 between steps, 700 times the error at step ends.)
pub fn propagate<M: BodyTorque>(
    dynamics: &AttitudeDynamics<M>,
    initial: &RigidBodyState,
    output_times_s: &[f64],
    settings: &IntegratorSettings,
) -> Result<Trajectory, RigidBodyError> {
    settings.validate()?;
    if output_times_s.is_empty() {
        return Err(RigidBodyError::InvalidOutputTimes("no output times".into()));
    }
    if output_times_s.iter().any(|t| !t.is_finite() || *t < 0.0)
        || output_times_s.windows(2).any(|w| w[1] < w[0])
    {
        return Err(RigidBodyError::InvalidOutputTimes(
            "times must be finite, ≥ 0 and non-decreasing".into(),
        ));
    }
    let ode = Integrated {
        dynamics,
        norm_gain_per_s: settings.quaternion_norm_gain_per_s,
    };
    let mut stats = IntegrationStats::default();
    let mut samples = Vec::with_capacity(output_times_s.len());
    let (mut t, mut y) = (0.0, initial.to_vector());
    let mut h0 = 0.0;
    for &t_out in output_times_s {
        if t_out > t {
            let method = ExplicitRungeKutta::dop853()
                .rtol(settings.rtol)
                .atol(settings.atol)
                .max_steps(settings.max_steps)
                .h0(h0);
            let mut end = (t, y);
            let solution = IVP::ode(&ode, t, t_out, y)
                .solout(EndState { last: &mut end })
                .method(method)
                .solve()
                .map_err(|e| {
                    RigidBodyError::Integration(format!("{e:?}").chars().take(300).collect())
                })?;
            stats.rhs_evaluations += solution.evals.function;
            stats.accepted_steps += solution.steps.accepted;
            stats.rejected_steps += solution.steps.rejected;
            if (end.0 - t_out).abs() > 1e-9 * t_out.max(1.0) {
                return Err(RigidBodyError::Integration(format!(
                    "segment ended at {} s instead of {t_out} s",
                    end.0
                )));
            }
            if solution.steps.accepted > 0 {
                h0 = (t_out - t) / solution.steps.accepted as f64;
            }
            (t, y) = (t_out, end.1);
        }
        samples.push(AttitudeSample::from_state(
            t_out,
            RigidBodyState::from_vector(&y),
        ));
    }
    Ok(Trajectory { samples, stats })
}

/// Which runs a simulation makes (seed 000 compares the torque-free and torqued runs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TorqueSelection {
    /// Torque-free run only.
    None,
    /// Eddy-current run only.
    Eddy,
    /// Both runs and their difference (seed 000 Tables 02–04, 05–07).
    Both,
}

/// Everything one simulation needs, in SI units: the inputs of seed 000 §4.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationConfig {
    /// Principal inertias.
    pub inertia: PrincipalInertia,
    /// Initial attitude and rates.
    pub initial: RigidBodyState,
    /// The field along the orbit (dipole, orbit, epoch already folded in).
    pub field: OrbitDipoleField,
    /// The eddy-current model.
    pub eddy: EddyCurrentTorque,
    /// Which runs to make.
    pub torque: TorqueSelection,
    /// Output times (s after the start).
    pub output_times_s: Vec<f64>,
    /// Integrator settings.
    pub settings: IntegratorSettings,
}

/// One output row: the samples of the runs made and, for [`TorqueSelection::Both`], their
/// difference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationRow {
    /// Time since the start (s).
    pub t_s: f64,
    /// Torque-free sample.
    pub free: Option<AttitudeSample>,
    /// Eddy-current sample.
    pub eddy: Option<AttitudeSample>,
    /// Eddy − free.
    pub diff: Option<SampleDifference>,
}

/// The result of [`simulate`].
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationResult {
    /// One row per output time.
    pub rows: Vec<SimulationRow>,
    /// Counters of the torque-free run, when made.
    pub free_stats: Option<IntegrationStats>,
    /// Counters of the eddy-current run, when made.
    pub eddy_stats: Option<IntegrationStats>,
}

/// Runs the torque-free and/or torqued integrations of `config` and lines them up.
pub fn simulate(config: &SimulationConfig) -> Result<SimulationResult, RigidBodyError> {
    let run_free = matches!(config.torque, TorqueSelection::None | TorqueSelection::Both);
    let run_eddy = matches!(config.torque, TorqueSelection::Eddy | TorqueSelection::Both);
    let free = if run_free {
        let dynamics = AttitudeDynamics {
            inertia: config.inertia,
            torque: TorqueFree,
        };
        Some(propagate(
            &dynamics,
            &config.initial,
            &config.output_times_s,
            &config.settings,
        )?)
    } else {
        None
    };
    let eddy = if run_eddy {
        let t_end = config.output_times_s.last().copied().unwrap_or(0.0);
        let dynamics = AttitudeDynamics {
            inertia: config.inertia,
            torque: EddyCurrentInDipoleField {
                field: config.field.tabulated(t_end),
                eddy: config.eddy,
            },
        };
        Some(propagate(
            &dynamics,
            &config.initial,
            &config.output_times_s,
            &config.settings,
        )?)
    } else {
        None
    };
    let rows = config
        .output_times_s
        .iter()
        .enumerate()
        .map(|(k, &t_s)| {
            let f = free.as_ref().map(|tr| tr.samples[k]);
            let e = eddy.as_ref().map(|tr| tr.samples[k]);
            let diff = match (&f, &e) {
                (Some(f), Some(e)) => Some(SampleDifference::between(e, f)),
                _ => None,
            };
            SimulationRow {
                t_s,
                free: f,
                eddy: e,
                diff,
            }
        })
        .collect();
    Ok(SimulationResult {
        rows,
        free_stats: free.map(|t| t.stats),
        eddy_stats: eddy.map(|t| t.stats),
    })
}

/// Output times 0, Δ, 2Δ, … up to and including `duration_s` (the last time is
/// `duration_s` itself even when it is not a multiple of Δ).
pub fn output_grid_s(duration_s: f64, step_s: f64) -> Result<Vec<f64>, RigidBodyError> {
    if !(duration_s.is_finite() && duration_s > 0.0) {
        return Err(RigidBodyError::InvalidOutputTimes(format!(
            "duration {duration_s} s must be positive"
        )));
    }
    if !(step_s.is_finite() && step_s > 0.0) {
        return Err(RigidBodyError::InvalidOutputTimes(format!(
            "output step {step_s} s must be positive"
        )));
    }
    let n = (duration_s / step_s * (1.0 + 1e-12)).floor();
    if n > 1e6 {
        return Err(RigidBodyError::InvalidOutputTimes(format!(
            "{n} output times is more than 10⁶"
        )));
    }
    let n = n as usize;
    let mut t: Vec<f64> = (0..=n).map(|k| k as f64 * step_s).collect();
    if let Some(last) = t.last_mut()
        && (duration_s - *last).abs() <= 1e-9 * duration_s
    {
        *last = duration_s;
    }
    if t.last().is_some_and(|&l| l < duration_s) {
        t.push(duration_s);
    }
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn scd1_inertia() -> PrincipalInertia {
        // Seed 000 Table 01, SCD1.
        PrincipalInertia::new(11.06, 10.67, 13.00).unwrap()
    }

    #[test]
    fn euler_equations_match_eq06_and_gyroscopic_term_is_omega_cross_h() {
        let i = scd1_inertia();
        let w = Vector3::new(0.1, -0.2, 8.9);
        let m = Vector3::new(1e-6, -2e-6, 3e-6);
        let d = euler_derivative(&i, &w, &m);
        // I ω̇ = M − ω × (I ω).
        let expected = i.matrix().try_inverse().unwrap() * (m - w.cross(&(i.matrix() * w)));
        assert!((d - expected).norm() < 1e-14 * expected.norm());
        assert!((d.x - (m.x / 11.06 + (10.67 - 13.0) / 11.06 * w.y * w.z)).abs() < 1e-15);
    }

    #[test]
    fn inertia_validation() {
        assert!(PrincipalInertia::new(1.0, 1.0, 2.5).is_err());
        assert!(PrincipalInertia::new(-1.0, 1.0, 1.0).is_err());
        assert!(PrincipalInertia::new(1.0, 1.0, 2.0).is_ok());
    }

    #[test]
    fn pure_spin_about_z_is_a_rotation_about_the_body_axis() {
        // Torque-free spin about a principal axis: ω constant, the quaternion turns at r/2 in
        // the (q1, q2) and (q3, q4) planes; compare with the exact solution over 100 s.
        let i = scd1_inertia();
        let s0 = RigidBodyState::from_spin_axis(1.2, 0.7, 8.93992).unwrap();
        let dyn_free = AttitudeDynamics {
            inertia: i,
            torque: TorqueFree,
        };
        let times = [0.0, 10.0, 55.5, 100.0];
        let tr = propagate(&dyn_free, &s0, &times, &IntegratorSettings::default()).unwrap();
        assert_eq!(tr.samples.len(), 4);
        for s in &tr.samples {
            let phi = 8.93992 * s.t_s / 2.0;
            let (sn, c) = phi.sin_cos();
            let q0 = s0.attitude;
            let exact = [
                q0.q1 * c + q0.q2 * sn,
                q0.q2 * c - q0.q1 * sn,
                q0.q3 * c + q0.q4 * sn,
                q0.q4 * c - q0.q3 * sn,
            ];
            let got = s.state.attitude.to_array();
            for k in 0..4 {
                assert!(
                    (got[k] - exact[k]).abs() < 1e-10,
                    "t={} k={k}: {} vs {}",
                    s.t_s,
                    got[k],
                    exact[k]
                );
            }
            assert_eq!(s.state.omega_body_rad_s, Vector3::new(0.0, 0.0, 8.93992));
            assert!((s.spin_axis_delta_rad - 0.7).abs() < 1e-12);
        }
        assert!(tr.stats.rhs_evaluations > 0 && tr.stats.accepted_steps > 0);
        // Output exactly at the requested times.
        assert_eq!(
            tr.samples.iter().map(|s| s.t_s).collect::<Vec<_>>(),
            times.to_vec()
        );
    }

    #[test]
    fn initial_state_and_validation() {
        let s = RigidBodyState::from_spin_axis(
            278.34_f64.to_radians(),
            63.70_f64.to_radians(),
            8.93992,
        )
        .unwrap();
        let (a, d) = s.spin_axis_ra_dec_rad();
        assert!((a.to_degrees() - 278.34).abs() < 1e-12 && (d.to_degrees() - 63.70).abs() < 1e-12);
        assert!(RigidBodyState::from_spin_axis(0.0, 2.0, 1.0).is_err());
        let q = AttitudeQuaternion::new(0.0, 0.0, 1.0, 0.0);
        let s2 = RigidBodyState::from_quaternion_and_rates(q, Vector3::new(0.0, 0.1, 3.0)).unwrap();
        assert_eq!(s2.to_vector()[2], 1.0);
        assert!(
            RigidBodyState::from_quaternion_and_rates(
                AttitudeQuaternion::new(0.0, 0.0, 0.5, 0.0),
                Vector3::zeros()
            )
            .is_err()
        );
        let dyn_free = AttitudeDynamics {
            inertia: scd1_inertia(),
            torque: TorqueFree,
        };
        let bad = IntegratorSettings {
            rtol: 0.0,
            ..IntegratorSettings::default()
        };
        assert!(propagate(&dyn_free, &s, &[0.0, 1.0], &bad).is_err());
        assert!(propagate(&dyn_free, &s, &[1.0, 0.5], &IntegratorSettings::default()).is_err());
        assert!(propagate(&dyn_free, &s, &[], &IntegratorSettings::default()).is_err());
    }

    #[test]
    fn output_grid() {
        assert_eq!(output_grid_s(3000.0, 300.0).unwrap().len(), 11);
        assert_eq!(
            *output_grid_s(3000.0, 300.0).unwrap().last().unwrap(),
            3000.0
        );
        assert_eq!(
            output_grid_s(1000.0, 300.0).unwrap(),
            vec![0.0, 300.0, 600.0, 900.0, 1000.0]
        );
        assert!(output_grid_s(0.0, 1.0).is_err());
        assert!(output_grid_s(10.0, -1.0).is_err());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(12))]
        #[test]
        fn torque_free_invariants(p in -0.5..0.5f64, q in -0.5..0.5f64, r in -9.0..9.0f64,
                                  w in -1.0..1.0f64, x in -1.0..1.0f64, y in -1.0..1.0f64, z in -1.0..1.0f64) {
            // Any torque-free motion of an asymmetric body (SCD1 inertias): |q| = 1, T and
            // H (equatorial) conserved to 1e-10 relative over 200 s at rtol 1e-12.
            let q0 = AttitudeQuaternion::from_scalar_first(w, x, y, z);
            prop_assume!(q0.norm() > 0.1);
            let i = scd1_inertia();
            let s0 = RigidBodyState::from_quaternion_and_rates(q0.normalized().unwrap(), Vector3::new(p, q, r)).unwrap();
            prop_assume!(s0.omega_body_rad_s.norm() > 1e-3);
            let tr = propagate(&AttitudeDynamics { inertia: i, torque: TorqueFree }, &s0, &[200.0], &IntegratorSettings::default()).unwrap();
            let s = tr.samples[0].state;
            let h0 = s0.angular_momentum_equatorial(&i);
            prop_assert!((s.attitude.norm() - 1.0).abs() < 1e-12);
            prop_assert!((s.kinetic_energy_j(&i) / s0.kinetic_energy_j(&i) - 1.0).abs() < 1e-10);
            prop_assert!((s.angular_momentum_equatorial(&i) - h0).norm() / h0.norm() < 1e-10);
        }
    }
}
