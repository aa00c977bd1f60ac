//! Residual magnetic torque N = m × B (seed 000 eq. (08); Wertz 1978 §17.2.1).
//!
//! m is the satellite's residual magnetic dipole moment (A·m²), B the geomagnetic field
//! (T); N comes out in N·m (A·m²·T = N·m). Both vectors must be in the same frame; the
//! torque is then in that frame.
//!
//! For a fast spinner the dipole is fixed in the body, so its components transverse to
//! the spin axis rotate at the spin rate W (≈ 9 rad/s for SCD1) while B changes on the
//! orbital time scale (≈ 1000 s): over one spin period they average to zero and only the
//! component m_z along the spin axis k̂ acts on the spin-averaged motion,
//! ⟨N⟩ = m_z k̂ × B ([`spin_averaged_residual_torque_n_m`]). That torque is perpendicular
//! to k̂: it precesses the spin axis about B and never changes W.

use nalgebra::Vector3;

/// Residual magnetic torque N = m × B (N·m) — seed 000 eq. (08).
///
/// `dipole_a_m2`: residual dipole m (A·m²); `field_t`: geomagnetic field B (T), same frame.
pub fn residual_magnetic_torque_n_m(
    dipole_a_m2: &Vector3<f64>,
    field_t: &Vector3<f64>,
) -> Vector3<f64> {
    dipole_a_m2.cross(field_t)
}

/// Spin-averaged residual magnetic torque ⟨N⟩ = m_z k̂ × B (N·m): the mean over one spin
/// period of m(t) × B for a body-fixed dipole whose transverse part rotates about the
/// spin axis `spin_axis` (unit vector, same frame as `field_t`).
///
/// `dipole_along_axis_a_m2` = m_z (A·m²), signed along +k̂.
pub fn spin_averaged_residual_torque_n_m(
    dipole_along_axis_a_m2: f64,
    spin_axis: &Vector3<f64>,
    field_t: &Vector3<f64>,
) -> Vector3<f64> {
    dipole_along_axis_a_m2 * spin_axis.cross(field_t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cross_product_closed_form() {
        // m = 1 A·m² along x, B = 30 µT along y → N = 30 µN·m along z (right-hand rule).
        let n = residual_magnetic_torque_n_m(
            &Vector3::new(1.0, 0.0, 0.0),
            &Vector3::new(0.0, 3e-5, 0.0),
        );
        assert!((n - Vector3::new(0.0, 0.0, 3e-5)).norm() < 1e-20);
        // Parallel dipole and field: no torque; the torque is perpendicular to both.
        let m = Vector3::new(0.3, -0.2, 0.9);
        let b = Vector3::new(1e-5, 2e-5, -3e-5);
        assert!(residual_magnetic_torque_n_m(&m, &(m * 1e-5)).norm() < 1e-20);
        let n = residual_magnetic_torque_n_m(&m, &b);
        assert!(n.dot(&m).abs() < 1e-20 && n.dot(&b).abs() < 1e-25);
        // |N| = |m||B| sin(angle).
        let ang = crate::physics::frames::angle_between_rad(&m, &b);
        assert!((n.norm() - m.norm() * b.norm() * ang.sin()).abs() < 1e-18);
    }

    #[test]
    fn spin_average_of_body_fixed_dipole_keeps_only_the_axial_component() {
        // Independent computation: rotate a body-fixed dipole (m_x, m_y, m_z) about the
        // spin axis k̂ through one full turn (uniform quadrature, exact for the first
        // harmonic) and average m(φ) × B.
        let k = Vector3::new(0.2, -0.3, 0.9).normalize();
        let i = Vector3::z().cross(&k).normalize();
        let j = k.cross(&i);
        let (mx, my, mz) = (0.4, -0.7, 1.3);
        let b = Vector3::new(2e-5, -1e-5, 2.5e-5);
        let nstep = 64;
        let mut avg = Vector3::zeros();
        for s in 0..nstep {
            let phi = std::f64::consts::TAU * s as f64 / nstep as f64;
            let (sp, cp) = phi.sin_cos();
            let m = mx * (cp * i + sp * j) + my * (-sp * i + cp * j) + mz * k;
            avg += residual_magnetic_torque_n_m(&m, &b) / nstep as f64;
        }
        let closed = spin_averaged_residual_torque_n_m(mz, &k, &b);
        assert!(
            (avg - closed).norm() < 1e-12 * closed.norm(),
            "{avg} vs {closed}"
        );
        assert!(
            closed.dot(&k).abs() < 1e-20,
            "no component along the spin axis: W unchanged"
        );
    }
}
