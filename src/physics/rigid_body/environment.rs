//! The torques of the estimated model acting on the spinning body itself, for the
//! rigid-body propagator: the residual dipole, the eddy currents, the gravity gradient, the
//! solar-radiation pressure and a torque fixed in the satellite frame (î, ĵ, k̂) of seed 001
//! eq. (3), each evaluated at the body's instantaneous attitude and rates (not averaged
//! over the spin), in an environment (position, geomagnetic field, Sun) tabulated along
//! the orbit.
//!
//! These are the instantaneous forms of the spin-averaged torques of
//! [`crate::physics::torques::spin_averaged`]: integrated by the quaternion kinematics and
//! Euler's equations (seed 000 eqs. 06–07), they give the motion that the spin-averaged
//! propagator ([`crate::physics::spin_averaged`]) approximates, with the nutation, the
//! spin-frequency terms and the on/off Earth shadow resolved.

use super::{BodyTorque, PrincipalInertia};
use crate::physics::chebyshev::ChebyshevTable;
use crate::physics::quaternion::AttitudeQuaternion;
use crate::physics::torques::eddy::EddyCurrentTorque;
use crate::physics::torques::gravity_gradient::gravity_gradient_torque_n_m;
use crate::physics::torques::residual_magnetic::residual_magnetic_torque_n_m;
use crate::physics::torques::solar_radiation::{
    in_cylindrical_shadow, spin_averaged_solar_radiation_torque_n_m,
};
use nalgebra::Vector3;

/// The environment at one instant, equatorial frame, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvironmentSample {
    /// Geocentric position r (m).
    pub position_m: Vector3<f64>,
    /// Geomagnetic field B (T) at r.
    pub field_t: Vector3<f64>,
    /// Unit vector ŝ towards the Sun.
    pub sun_unit: Vector3<f64>,
}

/// Segment length of [`TabulatedEnvironment`] (s), as [`crate::physics::geomag::TABLE_SEGMENT_S`].
pub const ENVIRONMENT_SEGMENT_S: f64 = 20.0;
/// Coefficients (degree + 1) per segment and component of [`TabulatedEnvironment`].
pub const ENVIRONMENT_DEGREE_PLUS_ONE: usize = 8;

/// An [`EnvironmentSample`] source represented by polynomials of degree 7 on 20-s
/// segments: the Chebyshev interpolant at the 8 Chebyshev points of the first kind of each
/// segment (Press et al., *Numerical Recipes* 3rd ed. §5.8), in the power basis.
///
/// Position, field and Sun depend on time only. Their fastest harmonics along a low orbit
/// are those of the field's degree-n terms, ≈ n times the orbital rate (n ≤ 13: 1.4e-2
/// rad/s, 0.14 rad over half a segment), so the interpolation error is below
/// (0.14)⁸/8! ≈ 4e-12 of those terms' amplitude, far below every other error here; the
/// integrator evaluates the environment ~10⁷ times a day, the table replaces a Kepler
/// solve, an IGRF synthesis and the Sun's series at each.
#[derive(Debug, Clone, PartialEq)]
pub struct TabulatedEnvironment {
    /// Components (r, B, ŝ).
    table: ChebyshevTable<9, ENVIRONMENT_DEGREE_PLUS_ONE>,
}

impl TabulatedEnvironment {
    /// Tabulates `source` (the environment at `t_s` seconds after the start) over
    /// [0, `t_end_s`]; the last segment's polynomial extends past `t_end_s`.
    pub fn new(source: impl Fn(f64) -> EnvironmentSample, t_end_s: f64) -> Self {
        let table = ChebyshevTable::new(
            |t| {
                let e = source(t);
                let mut v = [0.0; 9];
                for d in 0..3 {
                    v[d] = e.position_m[d];
                    v[3 + d] = e.field_t[d];
                    v[6 + d] = e.sun_unit[d];
                }
                v
            },
            ENVIRONMENT_SEGMENT_S,
            t_end_s,
        );
        Self { table }
    }

    /// The tabulated span (s).
    pub fn t_end_s(&self) -> f64 {
        self.table.t_end_s()
    }

    /// The environment at `t_s` (s after the start; clamped to the first and last segment).
    pub fn at(&self, t_s: f64) -> EnvironmentSample {
        let v = self.table.at(t_s);
        EnvironmentSample {
            position_m: Vector3::new(v[0], v[1], v[2]),
            field_t: Vector3::new(v[3], v[4], v[5]),
            sun_unit: Vector3::new(v[6], v[7], v[8]),
        }
    }
}

/// The estimated model's torques on the body at its instantaneous attitude (N·m, body
/// frame), summed:
///
/// ```text
/// N = m_z ẑ × B_b                               residual dipole along the spin axis (seed 000 eq. 08)
///   + P B_b × (B_b × ω)                         eddy currents (seed 000 eq. 09, ERRATA 5)
///   + (3μ/r³) r̂_b × (I r̂_b)                     gravity gradient (Wertz 1978 eq. 17-45)
///   + κ (ŝ_b × ẑ) in sunlight, 0 in shadow      solar radiation, centre of pressure on the axis
///   + A (b_x î + b_y ĵ + b_z k̂)                 a torque fixed in the satellite frame
/// ```
/// with B_b = A B, r̂_b = A r̂, ŝ_b = A ŝ (A the attitude matrix, seed 000 eq. 04), ẑ the
/// body spin axis, k̂ = Aᵀ ẑ, î = (ẑ_eq × k̂)/|ẑ_eq × k̂| (east, along the equator) and
/// ĵ = k̂ × î (seed 001 eq. 3 for the body's instantaneous axis), and the Earth's
/// cylindrical shadow ([`in_cylindrical_shadow`]). For a centre of pressure d ẑ on the
/// axis the cannonball force −P☉ C_R A ŝ gives d ẑ × F = κ (ŝ × ẑ) at every spin phase,
/// so the instantaneous solar-radiation torque has the spin-averaged form
/// ([`spin_averaged_solar_radiation_torque_n_m`]). The spin averages of these terms are
/// the torques of [`crate::physics::torques::spin_averaged`].
#[derive(Debug, Clone)]
pub struct SpinnerTorques<'a> {
    /// The environment along the orbit, t = 0 at the integration's start.
    pub environment: &'a TabulatedEnvironment,
    /// Offset (s) of the integration's t = 0 from the environment table's start.
    pub environment_offset_s: f64,
    /// Principal inertias (for the gravity gradient).
    pub inertia: PrincipalInertia,
    /// Residual dipole along the body spin axis m_z (A·m²).
    pub dipole_z_a_m2: f64,
    /// Eddy-current model (coefficient P).
    pub eddy: EddyCurrentTorque,
    /// Whether the gravity-gradient torque acts.
    pub gravity_gradient: bool,
    /// Solar-radiation coefficient κ = P☉ C_R A d (N·m).
    pub solar_radiation_n_m: f64,
    /// Torque (b_x, b_y, b_z) (N·m) in the satellite frame (î, ĵ, k̂) of the body's axis.
    pub satellite_frame_n_m: Vector3<f64>,
}

impl BodyTorque for SpinnerTorques<'_> {
    fn torque_body_n_m(
        &self,
        t_s: f64,
        attitude: &AttitudeQuaternion,
        omega_body_rad_s: &Vector3<f64>,
    ) -> Vector3<f64> {
        let env = self.environment.at(self.environment_offset_s + t_s);
        let a = attitude.dcm_body_from_equatorial();
        let b_body = a * env.field_t;
        let z = Vector3::z();
        let mut n = residual_magnetic_torque_n_m(&(self.dipole_z_a_m2 * z), &b_body)
            + self.eddy.torque_body_n_m(&b_body, omega_body_rad_s);
        if self.gravity_gradient {
            n += gravity_gradient_torque_n_m(&(a * env.position_m), &self.inertia.matrix());
        }
        if self.solar_radiation_n_m != 0.0 {
            let lit = !in_cylindrical_shadow(&env.position_m, &env.sun_unit);
            n += spin_averaged_solar_radiation_torque_n_m(
                self.solar_radiation_n_m,
                &z,
                &(a * env.sun_unit),
                !lit,
            );
        }
        if self.satellite_frame_n_m != Vector3::zeros() {
            // k̂ in the equatorial frame is the third row of A; east î = ẑ_eq × k̂ normalised.
            let k = Vector3::new(a[(2, 0)], a[(2, 1)], a[(2, 2)]);
            let k = k / k.norm();
            let i = Vector3::new(-k.y, k.x, 0.0).normalize();
            let j = k.cross(&i);
            let b = self.satellite_frame_n_m;
            n += a * (b.x * i + b.y * j + b.z * k);
        }
        n
    }
}
