//! The rigid body's inertia and state, and the samples a propagation outputs.

use super::{RigidBodyError, StateVector};
use crate::physics::frames::{dcm_sat_from_equatorial, ra_dec_from_vector, wrap_pi};
use crate::physics::quaternion::AttitudeQuaternion;
use nalgebra::{Matrix3, Vector3};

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

    /// The sample's columns (seed 000 Tables 02–07): quaternion, body rates, |ω|, α, δ.
    pub fn columns(&self) -> SampleColumns {
        let q = self.state.attitude;
        let w = self.state.omega_body_rad_s;
        SampleColumns {
            q1: q.q1,
            q2: q.q2,
            q3: q.q3,
            q4: q.q4,
            p_rad_s: w.x,
            q_rad_s: w.y,
            r_rad_s: w.z,
            spin_rate_rad_s: self.spin_rate_rad_s,
            alpha_rad: self.spin_axis_alpha_rad,
            delta_rad: self.spin_axis_delta_rad,
        }
    }
}

/// The columns of seed 000 Tables 02–07 at one time: the quaternion (dimensionless,
/// scalar last), the body rates (rad/s), |ω| (rad/s) and the spin axis α, δ (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleColumns {
    /// q1.
    pub q1: f64,
    /// q2.
    pub q2: f64,
    /// q3.
    pub q3: f64,
    /// q4 (scalar part).
    pub q4: f64,
    /// Body rate p about x (rad/s).
    pub p_rad_s: f64,
    /// Body rate q about y (rad/s).
    pub q_rad_s: f64,
    /// Body rate r about z, the spin axis (rad/s).
    pub r_rad_s: f64,
    /// |ω| (rad/s).
    pub spin_rate_rad_s: f64,
    /// Spin-axis right ascension α (rad).
    pub alpha_rad: f64,
    /// Spin-axis declination δ (rad).
    pub delta_rad: f64,
}

impl SampleColumns {
    /// `self − other`, column by column; Δα is wrapped into (−π, π].
    pub fn minus(&self, other: &Self) -> Self {
        Self {
            q1: self.q1 - other.q1,
            q2: self.q2 - other.q2,
            q3: self.q3 - other.q3,
            q4: self.q4 - other.q4,
            p_rad_s: self.p_rad_s - other.p_rad_s,
            q_rad_s: self.q_rad_s - other.q_rad_s,
            r_rad_s: self.r_rad_s - other.r_rad_s,
            spin_rate_rad_s: self.spin_rate_rad_s - other.spin_rate_rad_s,
            alpha_rad: wrap_pi(self.alpha_rad - other.alpha_rad),
            delta_rad: self.delta_rad - other.delta_rad,
        }
    }
}

/// The column-wise difference torqued − torque-free at one time (seed 000 Tables 04 and 07,
/// whose r column is negative as the torque slows the spin).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleDifference {
    /// Time since the start (s).
    pub t_s: f64,
    /// Δq1…Δq4, Δp, Δq, Δr, Δ|ω|, Δα, Δδ; Δα is wrapped into (−π, π].
    pub columns: SampleColumns,
}

impl SampleDifference {
    /// `torqued − free`, column by column (both at the same time).
    pub fn between(torqued: &AttitudeSample, free: &AttitudeSample) -> Self {
        Self {
            t_s: torqued.t_s,
            columns: torqued.columns().minus(&free.columns()),
        }
    }
}
