//! Euler's equations, the torques acting on the body and the equations of motion.

use super::{PrincipalInertia, StateVector};
use crate::physics::geomag::{EquatorialField, OrbitDipoleField};
use crate::physics::quaternion::AttitudeQuaternion;
use crate::physics::torques::eddy::EddyCurrentTorque;
use differential_equations::prelude::ODE;
use nalgebra::Vector3;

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
