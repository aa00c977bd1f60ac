//! Attitude quaternions (seed 000 §2.1).
//!
//! **The one quaternion convention of spinaxis** (stated here only; everything else calls
//! into this module):
//!
//! - **Scalar last**, as seed 000 eq. (01): `q = [q1, q2, q3, q4] = [n̂ sin(Φ/2), cos(Φ/2)]`,
//!   with `n̂` the Euler axis and `Φ` the rotation angle (eq. 02). Fields are named
//!   `q1..q4`; `q4` is the scalar part.
//! - The quaternion represents the attitude of the **body (satellite principal-axis) frame
//!   relative to the equatorial frame** of [`crate::physics::frames`]: its attitude matrix
//!   [`AttitudeQuaternion::dcm_body_from_equatorial`] (seed 000 eq. 04, Shuster 1993) maps
//!   equatorial components to body components, `v_body = A(q) · v_eq`. In the naming of
//!   `frames` this is `q_body_from_equatorial`.
//! - `q` and `−q` are the same attitude; [`AttitudeQuaternion::from_dcm_body_from_equatorial`]
//!   returns the representative with `q4 ≥ 0`.
//!
//! ERRATA 2: seed 000 eq. (03) with its printed skew matrix `[[q]]` gives the transpose of
//! eq. (04). Eq. (04) is the standard (Shuster 1993) matrix and eq. (05) inverts it; both
//! are implemented here, eq. (03) is not used.
//!
//! Scalar-first libraries and formats (nalgebra's `Quaternion::new(w, i, j, k)`, JSON
//! `{"w","x","y","z"}`) are reached only through [`AttitudeQuaternion::from_scalar_first`] /
//! [`AttitudeQuaternion::to_scalar_first`] at the edges.

use nalgebra::{Matrix3, Vector3, Vector4};
use thiserror::Error;

/// Errors from quaternion construction.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum QuaternionError {
    /// The quaternion has zero or non-finite norm and cannot be normalised.
    #[error("quaternion norm {norm} cannot be normalised")]
    DegenerateNorm {
        /// |q| (dimensionless).
        norm: f64,
    },
    /// The matrix is not a proper rotation (orthonormal with determinant +1).
    #[error("not a rotation matrix: ‖AAᵀ − I‖ = {orthogonality_error:e}, det = {determinant}")]
    NotARotation {
        /// Frobenius norm of A·Aᵀ − I (dimensionless).
        orthogonality_error: f64,
        /// det A (dimensionless).
        determinant: f64,
    },
}

/// An attitude quaternion, scalar last (seed 000 eq. 01): `[q1, q2, q3] = n̂ sin(Φ/2)`,
/// `q4 = cos(Φ/2)`, representing the body frame relative to the equatorial frame
/// (see the module documentation for the full convention).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeQuaternion {
    /// First vector component q1 (dimensionless).
    pub q1: f64,
    /// Second vector component q2 (dimensionless).
    pub q2: f64,
    /// Third vector component q3 (dimensionless).
    pub q3: f64,
    /// Scalar component q4 = cos(Φ/2) (dimensionless).
    pub q4: f64,
}

impl AttitudeQuaternion {
    /// The identity attitude (body axes along the equatorial axes): `[0, 0, 0, 1]`.
    pub const IDENTITY: Self = Self {
        q1: 0.0,
        q2: 0.0,
        q3: 0.0,
        q4: 1.0,
    };

    /// A quaternion from its scalar-last components `[q1, q2, q3, q4]` (not normalised).
    pub fn new(q1: f64, q2: f64, q3: f64, q4: f64) -> Self {
        Self { q1, q2, q3, q4 }
    }

    /// A quaternion from scalar-first components `(w, x, y, z)` — the edge conversion for
    /// libraries and formats that put the scalar first: `q4 = w`, `[q1, q2, q3] = [x, y, z]`.
    pub fn from_scalar_first(w: f64, x: f64, y: f64, z: f64) -> Self {
        Self {
            q1: x,
            q2: y,
            q3: z,
            q4: w,
        }
    }

    /// The scalar-first components `(w, x, y, z) = (q4, q1, q2, q3)`.
    pub fn to_scalar_first(self) -> [f64; 4] {
        [self.q4, self.q1, self.q2, self.q3]
    }

    /// The scalar-last components `[q1, q2, q3, q4]`.
    pub fn to_array(self) -> [f64; 4] {
        [self.q1, self.q2, self.q3, self.q4]
    }

    /// The scalar-last components as a nalgebra vector `[q1, q2, q3, q4]`.
    pub fn to_vector(self) -> Vector4<f64> {
        Vector4::new(self.q1, self.q2, self.q3, self.q4)
    }

    /// The quaternion of a rotation by `angle_rad` (Φ) about the unit axis `axis` (n̂),
    /// seed 000 eq. (02): `[n̂ sin(Φ/2), cos(Φ/2)]`. The axis is normalised here.
    ///
    /// Under this module's convention the result is the attitude whose body frame is the
    /// equatorial frame rotated by Φ about n̂ (its matrix is the passive rotation
    /// `A = cos Φ I + (1 − cos Φ) n̂n̂ᵀ − sin Φ [n̂×]`).
    pub fn from_axis_angle(axis: &Vector3<f64>, angle_rad: f64) -> Result<Self, QuaternionError> {
        let n = axis.norm();
        if !(n.is_finite() && n > 0.0) {
            return Err(QuaternionError::DegenerateNorm { norm: n });
        }
        let (s, c) = (angle_rad / 2.0).sin_cos();
        let u = axis / n * s;
        Ok(Self {
            q1: u.x,
            q2: u.y,
            q3: u.z,
            q4: c,
        })
    }

    /// The vector part `[q1, q2, q3]`.
    pub fn vector_part(self) -> Vector3<f64> {
        Vector3::new(self.q1, self.q2, self.q3)
    }

    /// |q| = √(q1² + q2² + q3² + q4²) (dimensionless; 1 for an attitude).
    pub fn norm(self) -> f64 {
        (self.q1 * self.q1 + self.q2 * self.q2 + self.q3 * self.q3 + self.q4 * self.q4).sqrt()
    }

    /// q / |q|; an error for a zero or non-finite quaternion.
    pub fn normalized(self) -> Result<Self, QuaternionError> {
        let n = self.norm();
        if !(n.is_finite() && n > 0.0) {
            return Err(QuaternionError::DegenerateNorm { norm: n });
        }
        Ok(Self {
            q1: self.q1 / n,
            q2: self.q2 / n,
            q3: self.q3 / n,
            q4: self.q4 / n,
        })
    }

    /// The attitude matrix A(q) of seed 000 eq. (04) (Shuster 1993, eq. 161), which maps
    /// equatorial components to body components (`v_body = A · v_eq`; its rows are the
    /// body axes î, ĵ, k̂ in equatorial components):
    ///
    /// ```text
    /// ⎡ q1²−q2²−q3²+q4²   2(q1q2+q3q4)      2(q1q3−q2q4)     ⎤
    /// ⎢ 2(q1q2−q3q4)      −q1²+q2²−q3²+q4²  2(q2q3+q1q4)     ⎥
    /// ⎣ 2(q1q3+q2q4)      2(q2q3−q1q4)      −q1²−q2²+q3²+q4² ⎦
    /// ```
    ///
    /// The entries are divided by |q|², so the result is an exact rotation even when an
    /// integrated quaternion has drifted slightly off the unit sphere (for |q| = 1 this is
    /// eq. 04 verbatim). Not eq. (03) as printed (ERRATA 2).
    pub fn dcm_body_from_equatorial(self) -> Matrix3<f64> {
        let Self { q1, q2, q3, q4 } = self;
        let n2 = q1 * q1 + q2 * q2 + q3 * q3 + q4 * q4;
        let k = 1.0 / n2;
        let (a, b, c, d) = (q1 * q1 * k, q2 * q2 * k, q3 * q3 * k, q4 * q4 * k);
        let (q12, q13, q14) = (2.0 * q1 * q2 * k, 2.0 * q1 * q3 * k, 2.0 * q1 * q4 * k);
        let (q23, q24, q34) = (2.0 * q2 * q3 * k, 2.0 * q2 * q4 * k, 2.0 * q3 * q4 * k);
        Matrix3::new(
            a - b - c + d,
            q12 + q34,
            q13 - q24,
            q12 - q34,
            -a + b - c + d,
            q23 + q14,
            q13 + q24,
            q23 - q14,
            -a - b + c + d,
        )
    }

    /// `A(q) · v_eq`: equatorial components of a vector to body components without forming
    /// the matrix, from eq. (03) with the standard skew matrix (ERRATA 2):
    /// `A v = [(q4² − |q⃗|²) v + 2 (q⃗·v) q⃗ − 2 q4 (q⃗ × v)] / |q|²` (the division by |q|², as in
    /// [`Self::dcm_body_from_equatorial`], keeps it a rotation for a slightly non-unit q).
    /// About half the operations of building A and multiplying.
    pub fn rotate_equatorial_to_body(self, v_eq: &Vector3<f64>) -> Vector3<f64> {
        let qv = self.vector_part();
        let n2 = qv.norm_squared() + self.q4 * self.q4;
        let c = self.q4 * self.q4 - qv.norm_squared();
        let inv = 1.0 / n2;
        (v_eq * c + qv * (2.0 * qv.dot(v_eq)) - qv.cross(v_eq) * (2.0 * self.q4)) * inv
    }

    /// The quaternion (with q4 ≥ 0) of an attitude matrix A = `dcm_body_from_equatorial`,
    /// inverting seed 000 eq. (04).
    ///
    /// Seed 000 eq. (05) — `q4 = ½√(1 + tr A)`, `q1 = (A23 − A32)/(4q4)`,
    /// `q2 = (A31 − A13)/(4q4)`, `q3 = (A12 − A21)/(4q4)` — divides by q4 and loses all
    /// precision when q4 ≈ 0 (rotations near 180°), which the report leaves open ("caso
    /// q4 = 0 ... de outras maneiras"). This uses Shepperd's method (Shepperd 1978,
    /// J. Guidance Control 1(3); Markley & Crassidis 2014 §2.9.3): of tr A, A11, A22, A33
    /// take the largest, compute the corresponding component from the square root and the
    /// other three from sums/differences of off-diagonal pairs. Where tr A is the largest
    /// this is exactly eq. (05). The component under the square root is always ≥ ½, so the
    /// result is accurate to machine precision for every rotation.
    ///
    /// Errors when `A` is not a proper rotation to 1e-9 (orthogonality or determinant).
    pub fn from_dcm_body_from_equatorial(a: &Matrix3<f64>) -> Result<Self, QuaternionError> {
        let orthogonality_error = (a * a.transpose() - Matrix3::identity()).norm();
        let determinant = a.determinant();
        if !(orthogonality_error < 1e-9 && (determinant - 1.0).abs() < 1e-9) {
            return Err(QuaternionError::NotARotation {
                orthogonality_error,
                determinant,
            });
        }
        // 1-based names as in eq. (05): aij = A(i, j).
        let (a11, a12, a13) = (a[(0, 0)], a[(0, 1)], a[(0, 2)]);
        let (a21, a22, a23) = (a[(1, 0)], a[(1, 1)], a[(1, 2)]);
        let (a31, a32, a33) = (a[(2, 0)], a[(2, 1)], a[(2, 2)]);
        let tr = a11 + a22 + a33;
        let q = if tr >= a11 && tr >= a22 && tr >= a33 {
            // Seed 000 eq. (05).
            let q4 = 0.5 * (1.0 + tr).sqrt();
            let f = 0.25 / q4;
            Self::new((a23 - a32) * f, (a31 - a13) * f, (a12 - a21) * f, q4)
        } else if a11 >= a22 && a11 >= a33 {
            let q1 = 0.5 * (1.0 + 2.0 * a11 - tr).sqrt();
            let f = 0.25 / q1;
            Self::new(q1, (a12 + a21) * f, (a13 + a31) * f, (a23 - a32) * f)
        } else if a22 >= a33 {
            let q2 = 0.5 * (1.0 + 2.0 * a22 - tr).sqrt();
            let f = 0.25 / q2;
            Self::new((a12 + a21) * f, q2, (a23 + a32) * f, (a31 - a13) * f)
        } else {
            let q3 = 0.5 * (1.0 + 2.0 * a33 - tr).sqrt();
            let f = 0.25 / q3;
            Self::new((a13 + a31) * f, (a23 + a32) * f, q3, (a12 - a21) * f)
        };
        let q = if q.q4 < 0.0 {
            Self::new(-q.q1, -q.q2, -q.q3, -q.q4)
        } else {
            q
        };
        q.normalized()
    }

    /// Time derivative of the quaternion for body rates ω = (p, q, r) (rad/s, body frame):
    /// seed 000 eq. (07) (Moore & Pisacane 1994; Shuster 1993 eq. 305, q̇ = ½ Ω(ω) q):
    ///
    /// ```text
    /// q̇1 =  ½ ( p q4 − q q3 + r q2)
    /// q̇2 =  ½ ( q q4 − r q1 + p q3)
    /// q̇3 =  ½ ( r q4 − p q2 + q q1)
    /// q̇4 = −½ ( p q1 + q q2 + r q3)
    /// ```
    ///
    /// ERRATA 1: the report's (07d) has lost its minus sign; with the printed sign |q| grows.
    /// With the corrected sign d|q|²/dt = 0 identically. Returned as `[q̇1, q̇2, q̇3, q̇4]` (1/s).
    pub fn kinematics_derivative(self, omega_body_rad_s: &Vector3<f64>) -> [f64; 4] {
        let (p, q, r) = (omega_body_rad_s.x, omega_body_rad_s.y, omega_body_rad_s.z);
        let Self { q1, q2, q3, q4 } = self;
        [
            0.5 * (p * q4 - q * q3 + r * q2),
            0.5 * (q * q4 - r * q1 + p * q3),
            0.5 * (r * q4 - p * q2 + q * q1),
            -0.5 * (p * q1 + q * q2 + r * q3),
        ]
    }

    /// The equatorial components of the body z axis (the spin axis k̂), unit vector: the
    /// third row of A(q) (eq. 04).
    pub fn body_z_equatorial(self) -> Vector3<f64> {
        self.dcm_body_from_equatorial().row(2).transpose()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::frames::{
        dcm_sat_from_equatorial, ra_dec_from_vector, unit_vector_from_ra_dec,
    };
    use proptest::prelude::*;

    fn skew(w: &Vector3<f64>) -> Matrix3<f64> {
        Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
    }

    #[test]
    fn convention_is_scalar_last_and_passive_body_from_equatorial() {
        // Pins the convention: a body frame turned by +90° about the equatorial Z axis.
        // q = [0, 0, sin 45°, cos 45°]; the body x axis is then the equatorial +Y axis, so
        // A maps the equatorial Ĵ to body î: A·(0,1,0) = (1,0,0).
        let q = AttitudeQuaternion::from_axis_angle(&Vector3::z(), std::f64::consts::FRAC_PI_2)
            .unwrap();
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!(q.q1 == 0.0 && q.q2 == 0.0, "vector part first");
        assert!(
            (q.q4 - h).abs() < 1e-15 && (q.q3 - h).abs() < 1e-15,
            "scalar is last"
        );
        let a = q.dcm_body_from_equatorial();
        assert!((a * Vector3::y() - Vector3::x()).norm() < 1e-15);
        assert!((a * Vector3::x() + Vector3::y()).norm() < 1e-15);
        // Independent check against nalgebra (scalar-first constructor, active rotation):
        // A(q) = R(q)ᵀ.
        let [w, x, y, z] = q.to_scalar_first();
        let na = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
        assert!((a - na.to_rotation_matrix().matrix().transpose()).norm() < 1e-15);
    }

    #[test]
    fn eq04_matches_nalgebra_for_arbitrary_quaternions() {
        for &(w, x, y, z) in &[
            (0.9, 0.1, -0.3, 0.2),
            (0.0, 1.0, 0.0, 0.0),
            (0.01, -0.5, 0.6, 0.62),
            (-0.3, 0.4, 0.5, -0.7),
        ] {
            let q = AttitudeQuaternion::from_scalar_first(w, x, y, z)
                .normalized()
                .unwrap();
            let na =
                nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
            let a = q.dcm_body_from_equatorial();
            assert!((a - na.to_rotation_matrix().matrix().transpose()).norm() < 1e-14);
        }
    }

    #[test]
    fn errata2_eq03_as_printed_gives_the_transpose() {
        // Eq. (03): A = (q4² − |q⃗|²) I + 2 q⃗q⃗ᵀ − 2 q4 [[q]], with the printed
        // [[q]] = [[0, q3, −q2], [−q3, 0, q1], [q2, −q1, 0]] — that is −[q⃗×] — so the
        // printed form equals A(q)ᵀ of eq. (04).
        let q = AttitudeQuaternion::new(0.3, -0.2, 0.5, 0.7874)
            .normalized()
            .unwrap();
        let v = q.vector_part();
        let printed_skew = Matrix3::new(0.0, q.q3, -q.q2, -q.q3, 0.0, q.q1, q.q2, -q.q1, 0.0);
        let eq03 = (q.q4 * q.q4 - v.norm_squared()) * Matrix3::identity() + 2.0 * v * v.transpose()
            - 2.0 * q.q4 * printed_skew;
        let a = q.dcm_body_from_equatorial();
        assert!((eq03 - a.transpose()).norm() < 1e-15);
        assert!(
            (eq03 - a).norm() > 0.1,
            "the printed eq. (03) is not eq. (04)"
        );
        // With the standard skew matrix [q⃗×] in place of [[q]], eq. (03) is eq. (04).
        let eq03_fixed = (q.q4 * q.q4 - v.norm_squared()) * Matrix3::identity()
            + 2.0 * v * v.transpose()
            - 2.0 * q.q4 * skew(&v);
        assert!((eq03_fixed - a).norm() < 1e-15);
    }

    #[test]
    fn inversion_is_exact_near_180_degrees() {
        // q4 ≈ 0: eq. (05) alone divides by ~0; Shepperd's branches keep full precision.
        for &(axis, angle) in &[
            (Vector3::new(1.0, 0.0, 0.0), std::f64::consts::PI),
            (Vector3::new(0.0, 1.0, 0.0), std::f64::consts::PI),
            (Vector3::new(0.0, 0.0, 1.0), std::f64::consts::PI),
            (Vector3::new(1.0, 2.0, -3.0), std::f64::consts::PI - 1e-9),
            (Vector3::new(-1.0, 0.5, 0.2), 1e-12),
            (Vector3::new(0.3, 0.3, 0.9), 2.0),
        ] {
            let q = AttitudeQuaternion::from_axis_angle(&axis, angle).unwrap();
            let q = if q.q4 < 0.0 {
                AttitudeQuaternion::new(-q.q1, -q.q2, -q.q3, -q.q4)
            } else {
                q
            };
            let back =
                AttitudeQuaternion::from_dcm_body_from_equatorial(&q.dcm_body_from_equatorial())
                    .unwrap();
            // Same attitude (q or −q); at exactly 180° both signs are valid representatives.
            let d = (back.to_vector() - q.to_vector())
                .norm()
                .min((back.to_vector() + q.to_vector()).norm());
            assert!(d < 1e-15 * 4.0, "axis {axis:?} angle {angle}: {d:e}");
        }
    }

    #[test]
    fn vector_rotation_equals_the_attitude_matrix() {
        let v = Vector3::new(1.5e-5, -2.5e-5, 3.0e-5);
        for q in [
            AttitudeQuaternion::new(0.22689, 0.016542, 0.070809, 0.97119),
            AttitudeQuaternion::new(0.7, -0.1, 0.7, 0.02),
            AttitudeQuaternion::new(0.0, 0.0, 0.0, 2.0),
        ] {
            let a = q.dcm_body_from_equatorial() * v;
            assert!(
                (q.rotate_equatorial_to_body(&v) - a).norm() < 1e-15 * v.norm(),
                "{q:?}"
            );
        }
    }

    #[test]
    fn rejects_non_rotations() {
        let reflect = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
        assert!(matches!(
            AttitudeQuaternion::from_dcm_body_from_equatorial(&reflect),
            Err(QuaternionError::NotARotation { .. })
        ));
        assert!(
            AttitudeQuaternion::from_dcm_body_from_equatorial(&(Matrix3::identity() * 1.01))
                .is_err()
        );
        assert!(
            AttitudeQuaternion::new(0.0, 0.0, 0.0, 0.0)
                .normalized()
                .is_err()
        );
    }

    #[test]
    fn errata7_seed000_initial_quaternions_decode_to_the_stated_axes() {
        // Seed 000 Table 03 (t = 0, SCD1) and Table 05 (t = 0, SCD2), decoded through A(q)
        // of eq. (04) compared to seed 001 eq. (3): the third row is the spin axis.
        // ERRATA 7: (α, δ) = (278.34°, 63.70°) and (270.63°, 57.75°); the printed values
        // carry 4–5 digits, so 0.01° is the tolerance.
        for &(q, alpha_deg, delta_deg) in &[
            (
                AttitudeQuaternion::new(0.22689, 0.016542, 0.070809, 0.97119),
                278.34,
                63.70,
            ),
            (
                AttitudeQuaternion::new(0.27773, 0.0015269, 0.0052815, 0.96064),
                270.63,
                57.75,
            ),
        ] {
            let q = q.normalized().unwrap();
            let (a, d) = ra_dec_from_vector(&q.body_z_equatorial());
            assert!(
                (a.to_degrees() - alpha_deg).abs() < 0.01,
                "{}",
                a.to_degrees()
            );
            assert!(
                (d.to_degrees() - delta_deg).abs() < 0.01,
                "{}",
                d.to_degrees()
            );
            // And the whole matrix is seed 001 eq. (3) for that axis.
            let r1 = dcm_sat_from_equatorial(alpha_deg.to_radians(), delta_deg.to_radians());
            assert!((q.dcm_body_from_equatorial() - r1).norm() < 5e-4);
        }
    }

    #[test]
    fn errata1_kinematics_preserve_norm_and_match_dcm_derivative() {
        let q = AttitudeQuaternion::new(0.2, -0.4, 0.1, 0.8)
            .normalized()
            .unwrap();
        let w = Vector3::new(0.3, -0.7, 2.0);
        let dq = q.kinematics_derivative(&w);
        // d|q|²/dt = 2 q·q̇ = 0 with the corrected (07d).
        let qd: f64 = q.to_array().iter().zip(dq.iter()).map(|(a, b)| a * b).sum();
        assert!(qd.abs() < 1e-16);
        // The printed (07d) (no minus sign) makes |q| change.
        let printed_q4_dot = -dq[3];
        let qd_printed = q.q1 * dq[0] + q.q2 * dq[1] + q.q3 * dq[2] + q.q4 * printed_q4_dot;
        assert!(qd_printed.abs() > 0.1);
        // Kinematics of the attitude matrix: dA/dt = −[ω×] A (body rates in body frame).
        let h = 1e-6;
        let step = |s: f64| {
            AttitudeQuaternion::new(
                q.q1 + s * dq[0],
                q.q2 + s * dq[1],
                q.q3 + s * dq[2],
                q.q4 + s * dq[3],
            )
            .dcm_body_from_equatorial()
        };
        let da = (step(h) - step(-h)) / (2.0 * h);
        let expected = -skew(&w) * q.dcm_body_from_equatorial();
        assert!((da - expected).norm() < 1e-8, "{}", (da - expected).norm());
    }

    #[test]
    fn spin_axis_of_seed001_frame() {
        let (alpha, delta) = (278.34_f64.to_radians(), 63.70_f64.to_radians());
        let q = AttitudeQuaternion::from_dcm_body_from_equatorial(&dcm_sat_from_equatorial(
            alpha, delta,
        ))
        .unwrap();
        assert!((q.body_z_equatorial() - unit_vector_from_ra_dec(alpha, delta)).norm() < 1e-15);
        assert!((q.norm() - 1.0).abs() < 1e-15);
    }

    proptest! {
        #[test]
        fn dcm_round_trip_and_orthonormality(w in -1.0..1.0f64, x in -1.0..1.0f64, y in -1.0..1.0f64, z in -1.0..1.0f64) {
            let q0 = AttitudeQuaternion::from_scalar_first(w, x, y, z);
            prop_assume!(q0.norm() > 1e-3);
            let q = q0.normalized().unwrap();
            let a = q.dcm_body_from_equatorial();
            prop_assert!((a * a.transpose() - Matrix3::identity()).norm() < 1e-14);
            prop_assert!((a.determinant() - 1.0).abs() < 1e-14);
            let back = AttitudeQuaternion::from_dcm_body_from_equatorial(&a).unwrap();
            let d = (back.to_vector() - q.to_vector()).norm().min((back.to_vector() + q.to_vector()).norm());
            prop_assert!(d < 1e-14);
            prop_assert!((back.norm() - 1.0).abs() < 1e-15);
        }
    }
}
