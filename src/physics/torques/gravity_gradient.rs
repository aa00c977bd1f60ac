//! Gravity-gradient torque N = (3μ/r³) r̂ × (I·r̂) (Wertz 1978 §17.2.3, eq. 17-45;
//! Hughes 1986 §8.2).
//!
//! μ = GM of the Earth (m³/s²), r the geocentric position of the satellite (m), r̂ = r/r,
//! I the inertia tensor (kg·m²) in the same frame as r̂. N is in N·m.
//!
//! For a spinner with principal inertias I_x, I_y (transverse) and I_z (spin axis k̂),
//! the inertia tensor averaged over one spin period is axisymmetric,
//! ⟨I⟩ = I_t (1 − k̂k̂ᵀ) + I_z k̂k̂ᵀ with I_t = (I_x + I_y)/2, so
//! ⟨N⟩ = (3μ/r³)(I_z − I_t)(k̂·r̂)(r̂ × k̂) ([`spin_averaged_gravity_gradient_torque_n_m`]).
//! The torque is perpendicular to k̂ (W unchanged); for an oblate spinner (I_z > I_t) it
//! drives the axis towards the orbit normal's precession cone.

use crate::physics::orbit::MU_EARTH_M3_S2;
use nalgebra::{Matrix3, Vector3};

/// Gravity-gradient torque N = (3μ/r³) r̂ × (I·r̂) (N·m), Wertz 1978 eq. (17-45).
///
/// `position_m`: geocentric position r (m); `inertia_kg_m2`: inertia tensor in the same
/// frame.
pub fn gravity_gradient_torque_n_m(
    position_m: &Vector3<f64>,
    inertia_kg_m2: &Matrix3<f64>,
) -> Vector3<f64> {
    let r = position_m.norm();
    let rh = position_m / r;
    3.0 * MU_EARTH_M3_S2 / r.powi(3) * rh.cross(&(inertia_kg_m2 * rh))
}

/// Spin-averaged gravity-gradient torque
/// ⟨N⟩ = (3μ/r³)(I_z − I_t)(k̂·r̂)(r̂ × k̂) (N·m), I_t = (I_x + I_y)/2.
///
/// `position_m`: geocentric position (m); `spin_axis`: unit spin axis k̂ (same frame);
/// `transverse_inertia_kg_m2` = I_t, `axial_inertia_kg_m2` = I_z.
pub fn spin_averaged_gravity_gradient_torque_n_m(
    position_m: &Vector3<f64>,
    spin_axis: &Vector3<f64>,
    transverse_inertia_kg_m2: f64,
    axial_inertia_kg_m2: f64,
) -> Vector3<f64> {
    let r = position_m.norm();
    let rh = position_m / r;
    3.0 * MU_EARTH_M3_S2 / r.powi(3)
        * (axial_inertia_kg_m2 - transverse_inertia_kg_m2)
        * spin_axis.dot(&rh)
        * rh.cross(spin_axis)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_for_a_principal_plane_offset() {
        // Body frame = principal frame, r̂ in the x–z plane at angle θ from z:
        // N = (3μ/r³)(I_z − I_x) sin θ cos θ along −y… computed by hand:
        // r̂ = (s, 0, c), I r̂ = (I_x s, 0, I_z c), r̂ × I r̂ = (0, s I_x c − c I_z s, 0)
        //   = (0, (I_x − I_z) s c, 0).
        let (ix, iy, iz) = (11.06, 10.67, 13.0);
        let inertia = Matrix3::from_diagonal(&Vector3::new(ix, iy, iz));
        let r = 7.14e6;
        let th = 0.3_f64;
        let pos = r * Vector3::new(th.sin(), 0.0, th.cos());
        let n = gravity_gradient_torque_n_m(&pos, &inertia);
        let expect = 3.0 * MU_EARTH_M3_S2 / r.powi(3) * (ix - iz) * th.sin() * th.cos();
        assert!(
            (n - Vector3::new(0.0, expect, 0.0)).norm() < 1e-12 * expect.abs(),
            "{n} vs {expect}"
        );
        // Along a principal axis: no torque.
        assert!(gravity_gradient_torque_n_m(&Vector3::new(0.0, 0.0, r), &inertia).norm() < 1e-18);
        assert!(gravity_gradient_torque_n_m(&Vector3::new(r, 0.0, 0.0), &inertia).norm() < 1e-18);
    }

    #[test]
    fn spin_average_matches_rotating_tensor_quadrature() {
        // Independent computation: rotate the full (non-axisymmetric) tensor about k̂
        // through one turn and average the instantaneous torque.
        let (ix, iy, iz) = (11.06, 10.67, 13.0);
        let k = Vector3::new(0.1, 0.35, 0.93).normalize();
        let i0 = Vector3::z().cross(&k).normalize();
        let j0 = k.cross(&i0);
        let pos = Vector3::new(5.0e6, -4.0e6, 3.0e6);
        let nstep = 64;
        let mut avg = Vector3::zeros();
        for s in 0..nstep {
            let phi = std::f64::consts::TAU * s as f64 / nstep as f64;
            let (sp, cp) = phi.sin_cos();
            let bi = cp * i0 + sp * j0;
            let bj = -sp * i0 + cp * j0;
            let inertia =
                ix * bi * bi.transpose() + iy * bj * bj.transpose() + iz * k * k.transpose();
            avg += gravity_gradient_torque_n_m(&pos, &inertia) / nstep as f64;
        }
        let closed = spin_averaged_gravity_gradient_torque_n_m(&pos, &k, (ix + iy) / 2.0, iz);
        assert!(
            (avg - closed).norm() < 1e-12 * closed.norm(),
            "{avg} vs {closed}"
        );
        assert!(closed.dot(&k).abs() < 1e-14 * closed.norm());
    }
}
