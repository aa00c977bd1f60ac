//! Torques already averaged over one spin period, evaluated at an instant along the orbit
//! as functions of the environment and the spin state: what the spin-averaged propagator
//! ([`crate::physics::spin_averaged`]) integrates and what
//! [`super::orbit_averaged::OrbitAveragedTorques`] averages over each orbit.

use crate::physics::sun::sun_unit_vector;
use crate::physics::time::Epoch;
use crate::physics::torques::gravity_gradient::spin_averaged_gravity_gradient_torque_n_m;
use crate::physics::torques::residual_magnetic::spin_averaged_residual_torque_n_m;
use crate::physics::torques::solar_radiation::{
    spin_averaged_solar_radiation_torque_n_m, sunlit_fraction_circular,
};
use nalgebra::{Matrix3, Vector3};
use std::fmt::Debug;

/// Everything a spin-averaged torque may depend on at one instant (celestial frame, SI).
#[derive(Debug, Clone, Copy)]
pub struct TorqueContext {
    /// The instant.
    pub epoch: Epoch,
    /// Geocentric position r (m).
    pub position_m: Vector3<f64>,
    /// Unit orbit normal ĥ = (r × v)/|r × v| (the osculating orbit's angular momentum).
    pub orbit_normal: Vector3<f64>,
    /// Geomagnetic field B (T) at r.
    pub field_t: Vector3<f64>,
    /// Spin axis k̂ (unit).
    pub spin_axis: Vector3<f64>,
    /// Spin rate W (rad/s).
    pub w_rad_s: f64,
    /// Celestial → satellite-frame rotation R₁(α, δ) (seed 001 eq. 3).
    pub dcm_sat_from_eci: Matrix3<f64>,
}

/// A torque, already averaged over one spin period, as a function of the instantaneous
/// environment and spin state. Returns N (N·m) in the celestial frame.
///
/// To add a model: implement this trait and push it into
/// [`SpinAveragedPropagator::torques`].
pub trait SpinAveragedTorque: Debug + Send + Sync {
    /// A short stable name for logs and metadata.
    fn name(&self) -> &str;
    /// Spin-averaged torque N (N·m, celestial frame).
    fn torque_eci_n_m(&self, ctx: &TorqueContext) -> Vector3<f64>;
}

/// Spin-averaged eddy-current torque (N·m), from seed 000 eq. (09) with ERRATA 5:
///
/// ```text
/// N = P B × (B × ω) = P [(B·ω) B − B² ω],   ⟨ω⟩ = W k̂ over a spin period
/// ⟨N⟩ = P W [(B·k̂) B − B² k̂]
///     = −P W B⊥² k̂ + P W (B·k̂) B⊥,        B⊥ = B − (B·k̂) k̂
/// ```
/// The expression is linear in ω and isotropic in P, so averaging over the spin only
/// replaces ω by its mean W k̂ (the transverse rates of nutation average to zero). The
/// axial part −P W B⊥² gives dW/dt = −(P/I_z) B⊥² W, the exponential spin decay of
/// seed 000; the transverse part P W (B·k̂) B⊥ turns the axis towards the field line.
///
/// `coefficient_m4_ohm` = P (m⁴/Ω), `w_rad_s` = W, `spin_axis` = k̂ (unit), `field_t` = B.
pub fn eddy_torque_spin_averaged_n_m(
    coefficient_m4_ohm: f64,
    w_rad_s: f64,
    spin_axis: &Vector3<f64>,
    field_t: &Vector3<f64>,
) -> Vector3<f64> {
    coefficient_m4_ohm
        * w_rad_s
        * (field_t.dot(spin_axis) * field_t - field_t.norm_squared() * spin_axis)
}

/// Residual dipole along the spin axis: ⟨N⟩ = m_z k̂ × B.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResidualDipoleTorque {
    /// m_z (A·m²), signed along +k̂.
    pub dipole_along_axis_a_m2: f64,
}

impl SpinAveragedTorque for ResidualDipoleTorque {
    fn name(&self) -> &str {
        "residual_magnetic"
    }
    fn torque_eci_n_m(&self, ctx: &TorqueContext) -> Vector3<f64> {
        spin_averaged_residual_torque_n_m(self.dipole_along_axis_a_m2, &ctx.spin_axis, &ctx.field_t)
    }
}

/// Spin-averaged eddy-current torque ([`eddy_torque_spin_averaged_n_m`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EddyTorque {
    /// P (m⁴/Ω). Negative values spin the satellite up (ERRATA 6); the estimator may
    /// return them and says so.
    pub coefficient_m4_ohm: f64,
}

impl SpinAveragedTorque for EddyTorque {
    fn name(&self) -> &str {
        "eddy_current"
    }
    fn torque_eci_n_m(&self, ctx: &TorqueContext) -> Vector3<f64> {
        eddy_torque_spin_averaged_n_m(
            self.coefficient_m4_ohm,
            ctx.w_rad_s,
            &ctx.spin_axis,
            &ctx.field_t,
        )
    }
}

/// Spin-averaged gravity-gradient torque with I_t = (I_x + I_y)/2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GravityGradientTorque {
    /// I_t (kg·m²).
    pub transverse_inertia_kg_m2: f64,
    /// I_z (kg·m²).
    pub axial_inertia_kg_m2: f64,
}

impl SpinAveragedTorque for GravityGradientTorque {
    fn name(&self) -> &str {
        "gravity_gradient"
    }
    fn torque_eci_n_m(&self, ctx: &TorqueContext) -> Vector3<f64> {
        spin_averaged_gravity_gradient_torque_n_m(
            &ctx.position_m,
            &ctx.spin_axis,
            self.transverse_inertia_kg_m2,
            self.axial_inertia_kg_m2,
        )
    }
}

/// Spin-averaged solar-radiation torque f_sun κ (ŝ × k̂): the cylindrical shadow enters as
/// the orbit's sunlit fraction f_sun(|r|, β), sin β = ĥ·ŝ
/// ([`crate::physics::torques::solar_radiation`], where the approximation is bounded); ŝ
/// from the low-precision Sun ([`crate::physics::sun`]) at each instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolarRadiationTorque {
    /// κ = P☉ C_R A d (N·m); its sign is the sign of the centre-of-pressure offset d.
    pub coefficient_n_m: f64,
}

impl SpinAveragedTorque for SolarRadiationTorque {
    fn name(&self) -> &str {
        "solar_radiation"
    }
    fn torque_eci_n_m(&self, ctx: &TorqueContext) -> Vector3<f64> {
        let s = sun_unit_vector(ctx.epoch);
        let beta_rad = ctx.orbit_normal.dot(&s).clamp(-1.0, 1.0).asin();
        sunlit_fraction_circular(ctx.position_m.norm(), beta_rad)
            * spin_averaged_solar_radiation_torque_n_m(
                self.coefficient_n_m,
                &ctx.spin_axis,
                &s,
                false,
            )
    }
}

/// A constant torque (N·m) in the satellite frame (î, ĵ, k̂) of seed 001 eq. (3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SatelliteFrameBiasTorque {
    /// (N_x, N_y, N_z) (N·m).
    pub torque_sat_n_m: Vector3<f64>,
}

impl SpinAveragedTorque for SatelliteFrameBiasTorque {
    fn name(&self) -> &str {
        "bias"
    }
    fn torque_eci_n_m(&self, ctx: &TorqueContext) -> Vector3<f64> {
        ctx.dcm_sat_from_eci.transpose() * self.torque_sat_n_m
    }
}
