//! Eddy-current ("Foucault") magnetic torque, seed 000 §3 eq. (09) and (42).
//!
//! `N = P · B × (B × ω)` (Wertz 1978 §17.2), with B the geomagnetic field and ω the
//! angular velocity, both in the body frame, and P the eddy-current coefficient, which
//! depends on the satellite's geometry and the conductivity of its skin.
//!
//! Units: P in m⁴/Ω, B in T, ω in rad/s give N in N·m (T²·m⁴·s⁻¹/Ω = V²·s/Ω = J).
//!
//! ERRATA 5: the report's component form (42) omits the coefficient P; it is restored here.
//! Its symbols p (body rate) and p (coefficient) are named apart: `coefficient_m4_ohm` vs
//! the body rates `omega_body_rad_s`.
//!
//! ERRATA 6: seed 000 Table 01 prints SCD2's P as −326.68 m⁴/Ω. A negative coefficient
//! pumps energy in (the satellite spins up), while the report's own tables show decay, so
//! |P| was used. A negative P is therefore rejected ([`EddyError::NegativeCoefficient`])
//! unless the caller asks for it explicitly ([`EddyCurrentTorque::new_allow_negative`]).
//!
//! Because B × (B × ω) = B (B·ω) − ω |B|², the torque has no component along B and its
//! component along ω is −P |B⊥|² |ω| with B⊥ the part of B perpendicular to ω: it only ever
//! removes rotational energy when P > 0 (dT/dt = ω·N = −P |B × ω|² ≤ 0).

use nalgebra::Vector3;
use thiserror::Error;

/// Errors building an eddy-current torque model.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EddyError {
    /// P < 0 spins the satellite up (seed 000 Table 01's SCD2 sign slip, ERRATA 6).
    #[error(
        "eddy-current coefficient P = {coefficient_m4_ohm} m⁴/Ω is negative: a negative P spins the satellite up \
         (seed 000 Table 01 prints SCD2's P as −326.68 but its tables use |P|, ERRATA 6); \
         pass the magnitude, or allow negative values explicitly"
    )]
    NegativeCoefficient {
        /// The rejected coefficient P (m⁴/Ω).
        coefficient_m4_ohm: f64,
    },
    /// P is NaN or infinite.
    #[error("eddy-current coefficient P = {coefficient_m4_ohm} m⁴/Ω is not finite")]
    NonFiniteCoefficient {
        /// The rejected coefficient P (m⁴/Ω).
        coefficient_m4_ohm: f64,
    },
}

/// The eddy-current torque model N = P·B×(B×ω) (seed 000 eq. 09, ERRATA 5–6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EddyCurrentTorque {
    coefficient_m4_ohm: f64,
}

impl EddyCurrentTorque {
    /// A model with eddy-current coefficient `coefficient_m4_ohm` = P (m⁴/Ω, ≥ 0).
    ///
    /// Rejects negative P (ERRATA 6) and non-finite values.
    pub fn new(coefficient_m4_ohm: f64) -> Result<Self, EddyError> {
        if !coefficient_m4_ohm.is_finite() {
            return Err(EddyError::NonFiniteCoefficient { coefficient_m4_ohm });
        }
        if coefficient_m4_ohm < 0.0 {
            return Err(EddyError::NegativeCoefficient { coefficient_m4_ohm });
        }
        Ok(Self { coefficient_m4_ohm })
    }

    /// A model that also accepts a negative P (m⁴/Ω) — an explicit choice, e.g. to
    /// reproduce seed 000 Table 01 literally and show that it spins the satellite up.
    /// Non-finite values are still rejected.
    pub fn new_allow_negative(coefficient_m4_ohm: f64) -> Result<Self, EddyError> {
        if !coefficient_m4_ohm.is_finite() {
            return Err(EddyError::NonFiniteCoefficient { coefficient_m4_ohm });
        }
        Ok(Self { coefficient_m4_ohm })
    }

    /// The coefficient P (m⁴/Ω).
    pub fn coefficient_m4_ohm(&self) -> f64 {
        self.coefficient_m4_ohm
    }

    /// The torque N = P · B × (B × ω) (N·m, body frame) for the field `b_body_t` (T, body
    /// frame) and body rates `omega_body_rad_s` (rad/s) — seed 000 eq. (09); in components
    /// eq. (42) multiplied by P (ERRATA 5).
    pub fn torque_body_n_m(
        &self,
        b_body_t: &Vector3<f64>,
        omega_body_rad_s: &Vector3<f64>,
    ) -> Vector3<f64> {
        // B × (B × ω) = B (B·ω) − ω |B|²: fewer operations than two cross products.
        let b = b_body_t;
        (b * b.dot(omega_body_rad_s) - omega_body_rad_s * b.norm_squared())
            * self.coefficient_m4_ohm
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_eq42_components_times_p() {
        // Seed 000 eq. (42), with the coefficient P restored (ERRATA 5).
        let p_coef = 217.8;
        let model = EddyCurrentTorque::new(p_coef).unwrap();
        let (bx, by, bz) = (2.1e-5, -1.3e-5, 3.7e-5);
        let (p, q, r) = (1e-3, -2e-3, 8.94);
        let n = model.torque_body_n_m(&Vector3::new(bx, by, bz), &Vector3::new(p, q, r));
        let mx = by * (bx * q - by * p) - bz * (bz * p - bx * r);
        let my = bz * (by * r - bz * q) - bx * (bx * q - by * p);
        let mz = bx * (bz * p - bx * r) - by * (by * r - bz * q);
        let expected = Vector3::new(mx, my, mz) * p_coef;
        assert!(
            (n - expected).norm() <= 1e-15 * expected.norm(),
            "{n:?} vs {expected:?}"
        );
        // And it is the double cross product of eq. (09).
        let b = Vector3::new(bx, by, bz);
        let w = Vector3::new(p, q, r);
        assert!((n - p_coef * b.cross(&b.cross(&w))).norm() <= 1e-15 * expected.norm());
    }

    #[test]
    fn dissipates_and_is_perpendicular_to_b() {
        let model = EddyCurrentTorque::new(326.68).unwrap();
        let b = Vector3::new(1e-5, 2e-5, -3e-5);
        let w = Vector3::new(0.01, 0.02, 3.49);
        let n = model.torque_body_n_m(&b, &w);
        assert!(n.dot(&b).abs() < 1e-12 * n.norm() * b.norm());
        // Power ω·N = −P |B × ω|².
        let power = w.dot(&n);
        assert!(power < 0.0);
        assert!((power + 326.68 * b.cross(&w).norm_squared()).abs() < 1e-12 * power.abs());
        // Spin-axis component: −P |B⊥|² ω_z for ω along z.
        let wz = Vector3::new(0.0, 0.0, 3.0);
        let nz = model.torque_body_n_m(&b, &wz).z;
        assert!((nz + 326.68 * (b.x * b.x + b.y * b.y) * 3.0).abs() < 1e-12 * nz.abs());
    }

    #[test]
    fn errata6_negative_coefficient_is_rejected_unless_allowed() {
        let err = EddyCurrentTorque::new(-326.68).unwrap_err();
        assert_eq!(
            err,
            EddyError::NegativeCoefficient {
                coefficient_m4_ohm: -326.68
            }
        );
        assert!(err.to_string().contains("ERRATA 6"));
        let allowed = EddyCurrentTorque::new_allow_negative(-326.68).unwrap();
        // A negative P puts energy in: ω·N > 0.
        let w = Vector3::new(0.0, 0.0, 3.49);
        assert!(w.dot(&allowed.torque_body_n_m(&Vector3::new(2e-5, 0.0, 1e-5), &w)) > 0.0);
        assert!(EddyCurrentTorque::new(f64::NAN).is_err());
        assert!(EddyCurrentTorque::new_allow_negative(f64::INFINITY).is_err());
        assert!(EddyCurrentTorque::new(0.0).is_ok());
    }
}
