//! Aerodynamic (drag) torque with a static-margin vector — seed 001 §2.2–2.5.
//!
//! Model (seed 001 eqs. 1, 18, 18a, 31): only the drag force acts, opposite to the
//! velocity relative to a non-rotating atmosphere (V′ = V), at the centre of pressure
//! displaced from the centre of mass by the static margin **me** (fixed in the satellite
//! frame):
//!
//! ```text
//! D = −½ ρ S C_D |V| V,      N_A = me × D        (satellite frame î, ĵ, k̂ of eq. 3)
//! N_AX = me_Y D_Z − me_Z D_Y,  N_AY = me_Z D_X − me_X D_Z,  N_AZ = me_X D_Y − me_Y D_X
//! ```
//! (eq. 43; eq. 32's N_AY is misprinted — ERRATA 9.) The satellite frame is the
//! spin-axis frame of eq. (3), not the spinning body: with **me** along k̂ (the reports'
//! case) the spin averages nothing away; x/y components of **me** are taken as given in
//! that frame.
//!
//! **Orbit mean (ERRATA 12).** At constant density, to first order in e, the drag
//! averaged over one orbit is
//!
//! ```text
//! D̄ = K · Q̂,   K = −(e / (4 a^{3/2})) ρ S C_D μ p^{1/2}   (eq. 42a),
//! Q̂ = −sin ω N̂ + cos ω M̂
//! ```
//! Q̂ the direction of the velocity at perigee, N̂ = (cos Ω, sin Ω, 0) the line of nodes,
//! M̂ = (−sin Ω cos I, cos Ω cos I, sin I) its in-plane normal (K < 0: the mean drag
//! opposes the perigee velocity, where the speed is highest). The report's eq. (42) as
//! printed equals K cos ω (N̂ + M̂), which is wrong in direction; it is kept as
//! [`MeanDragForm::AsPublishedEq42`] for the `seed001-as-published` model (ERRATA 16).
//! The test `mean_drag_closed_form_matches_numerical_orbit_average` averages the
//! instantaneous drag numerically and shows which form is right.
//!
//! The instantaneous drag uses the exact Keplerian velocity
//! ([`KeplerElements::position_velocity_at`]), not the report's series in e (eqs. 34–37,
//! whose labels (35)/(36) are swapped and whose (37c) has a sign slip — ERRATA 11; see the
//! test `flight_direction_series_errata11`).
//!
//! Every mean drag here is a fixed equatorial vector D̄_eq for the orbit; in the
//! satellite frame D̄_sat = R₁(α, δ) D̄_eq, so the attitude enters only through R₁.

use super::{OrbitTorque, SpinState, TorqueError, TorqueModel};
use crate::physics::atmosphere::{
    G2Form, SpaceWeather, Td88Day, day_of_year, td88_density_extrapolated, td88_input_at_position,
};
use crate::physics::frames::dcm_sat_from_equatorial;
use crate::physics::orbit::{KeplerElements, MU_EARTH_M3_S2};
use crate::physics::sun::sun_position;
use crate::physics::time::Epoch;
use nalgebra::Vector3;
use std::f64::consts::TAU;

/// Number of points per orbit used for orbit averages of the density and of the drag
/// (equally spaced in true anomaly with time weights; the rectangle rule is spectrally
/// accurate for these periodic integrands). For the SCD1 orbit the TD88 orbit-mean
/// density with 8 points agrees with 16 and 32 points to 6e-9 relative.
pub const DEFAULT_SAMPLES_PER_ORBIT: usize = 8;

/// Which orbit-mean drag the model uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MeanDragForm {
    /// D̄ = K Q̂ (ERRATA 12, the corrected closed form) with the orbit-mean density. Default.
    #[default]
    PerigeeVelocity,
    /// D̄ = K cos ω (N̂ + M̂): seed 001 eq. (42) as printed (wrong direction; kept for
    /// reproducing the report).
    AsPublishedEq42,
    /// The numerical time average of the instantaneous drag over the orbit, with the
    /// density evaluated at every sample (captures the along-orbit density variation
    /// that the closed forms, which assume a constant density, leave out).
    NumericalAverage {
        /// Samples per orbit (≥ 4).
        samples_per_orbit: usize,
    },
}

/// Where the density comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DragDensity {
    /// A constant density ρ (kg/m³).
    Constant {
        /// ρ (kg/m³).
        rho_kg_m3: f64,
    },
    /// TD88 ([`crate::physics::atmosphere`]) along the orbit. Above 750 km TD88 is
    /// extrapolated up to `max_alt_m` (explicit opt-in; see
    /// [`AerodynamicTorque::orbit_mean_density`] for the flag); beyond it the torque
    /// evaluation fails.
    Td88 {
        /// Solar and geomagnetic activity.
        weather: SpaceWeather,
        /// Highest altitude (m) accepted by extrapolation (≤ 1000 km).
        max_alt_m: f64,
        /// Samples per orbit for the orbit-mean density.
        samples_per_orbit: usize,
    },
}

/// A density with the flag telling whether any sample was extrapolated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitMeanDensity {
    /// Time-averaged density over the orbit (kg/m³).
    pub rho_kg_m3: f64,
    /// True when some sample lay above TD88's 750 km limit.
    pub extrapolated: bool,
}

/// The aerodynamic torque model of seed 001.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AerodynamicTorque {
    /// Static margin **me** (m): centre of pressure minus centre of mass, satellite frame.
    pub static_margin_sat_m: Vector3<f64>,
    /// Cross-section S (m²).
    pub area_m2: f64,
    /// Drag coefficient C_D (dimensionless; seed 001 uses 2.2).
    pub drag_coefficient: f64,
    /// Density source.
    pub density: DragDensity,
    /// Orbit-mean drag form.
    pub mean_form: MeanDragForm,
}

impl AerodynamicTorque {
    /// The corrected seed 001 model: D̄ = K Q̂ (ERRATA 12) with the given density.
    pub fn seed001(
        static_margin_sat_m: Vector3<f64>,
        area_m2: f64,
        drag_coefficient: f64,
        density: DragDensity,
    ) -> Self {
        Self {
            static_margin_sat_m,
            area_m2,
            drag_coefficient,
            density,
            mean_form: MeanDragForm::PerigeeVelocity,
        }
    }

    /// Seed 001 "as published": eq. (42) as printed with an effective drag strength ρS
    /// (kg/m) — only the product ρ·S enters. ERRATA 16: ρS ≈ 1.42×10⁻¹⁰ kg/m (SCD1),
    /// 2.33×10⁻¹¹ kg/m (SCD2) reproduce the report's tables (with C_D = 2.2).
    pub fn seed001_as_published(
        static_margin_sat_m: Vector3<f64>,
        rho_s_kg_m: f64,
        drag_coefficient: f64,
    ) -> Self {
        Self {
            static_margin_sat_m,
            area_m2: 1.0,
            drag_coefficient,
            density: DragDensity::Constant {
                rho_kg_m3: rho_s_kg_m,
            },
            mean_form: MeanDragForm::AsPublishedEq42,
        }
    }

    fn validate(&self) -> Result<(), TorqueError> {
        let bad = |name, value, reason| {
            Err(TorqueError::InvalidParameter {
                name,
                value,
                reason,
            })
        };
        if !self.static_margin_sat_m.iter().all(|c| c.is_finite()) {
            return bad(
                "static_margin_sat_m",
                self.static_margin_sat_m.norm(),
                "must be finite",
            );
        }
        if !(self.area_m2.is_finite() && self.area_m2 > 0.0) {
            return bad("area_m2", self.area_m2, "must be positive");
        }
        if !(self.drag_coefficient.is_finite() && self.drag_coefficient > 0.0) {
            return bad(
                "drag_coefficient",
                self.drag_coefficient,
                "must be positive",
            );
        }
        match self.density {
            DragDensity::Constant { rho_kg_m3 } if !(rho_kg_m3.is_finite() && rho_kg_m3 >= 0.0) => {
                bad("rho_kg_m3", rho_kg_m3, "must be non-negative")
            }
            DragDensity::Td88 {
                samples_per_orbit, ..
            } if samples_per_orbit < 4 => bad(
                "samples_per_orbit",
                samples_per_orbit as f64,
                "must be at least 4",
            ),
            _ => match self.mean_form {
                MeanDragForm::NumericalAverage { samples_per_orbit } if samples_per_orbit < 4 => {
                    bad(
                        "samples_per_orbit",
                        samples_per_orbit as f64,
                        "must be at least 4",
                    )
                }
                _ => Ok(()),
            },
        }
    }

    /// The density model frozen for the orbit starting at `epoch`: TD88 with the Sun's
    /// right ascension and the day of the year taken at mid-orbit (over one orbit they
    /// change by < 0.07° and < 0.07 day).
    fn orbit_density(
        &self,
        elements: &KeplerElements,
        epoch: Epoch,
    ) -> Result<OrbitDensity, TorqueError> {
        match self.density {
            DragDensity::Constant { rho_kg_m3 } => Ok(OrbitDensity::Constant(rho_kg_m3)),
            DragDensity::Td88 {
                weather, max_alt_m, ..
            } => {
                let mid = epoch.plus_seconds(0.5 * elements.period_s());
                Ok(OrbitDensity::Td88 {
                    day: Td88Day::new(&weather, day_of_year(mid), G2Form::default())?,
                    sun_ra_rad: sun_position(mid).ra_rad,
                    max_alt_m,
                })
            }
        }
    }

    /// Time-averaged density over the orbit starting at `epoch` with `elements`
    /// (constant density: that value). The `extrapolated` flag is what a caller should
    /// report in its metadata.
    pub fn orbit_mean_density(
        &self,
        elements: &KeplerElements,
        epoch: Epoch,
    ) -> Result<OrbitMeanDensity, TorqueError> {
        let samples_per_orbit = match self.density {
            DragDensity::Constant { rho_kg_m3 } => {
                return Ok(OrbitMeanDensity {
                    rho_kg_m3,
                    extrapolated: false,
                });
            }
            DragDensity::Td88 {
                samples_per_orbit, ..
            } => samples_per_orbit,
        };
        let density = self.orbit_density(elements, epoch)?;
        let mut sum = 0.0;
        let mut extrapolated = false;
        for (r, _v, w) in orbit_samples(elements, samples_per_orbit) {
            let (rho, x) = density.at(&r)?;
            sum += w * rho;
            extrapolated |= x;
        }
        Ok(OrbitMeanDensity {
            rho_kg_m3: sum,
            extrapolated,
        })
    }

    /// The orbit-mean drag D̄_eq (N) in the equatorial frame for the orbit starting at
    /// `epoch`, in the model's [`MeanDragForm`].
    pub fn mean_drag_eq_n(
        &self,
        elements: &KeplerElements,
        epoch: Epoch,
    ) -> Result<Vector3<f64>, TorqueError> {
        self.validate()?;
        elements.validate()?;
        match self.mean_form {
            MeanDragForm::PerigeeVelocity => {
                let rho = self.orbit_mean_density(elements, epoch)?.rho_kg_m3;
                Ok(
                    mean_drag_constant_k_n(elements, rho, self.area_m2, self.drag_coefficient)
                        * perigee_velocity_direction_eq(elements),
                )
            }
            MeanDragForm::AsPublishedEq42 => {
                let rho = self.orbit_mean_density(elements, epoch)?.rho_kg_m3;
                Ok(
                    mean_drag_constant_k_n(elements, rho, self.area_m2, self.drag_coefficient)
                        * eq42_as_published_direction_eq(elements),
                )
            }
            MeanDragForm::NumericalAverage { samples_per_orbit } => {
                let density = self.orbit_density(elements, epoch)?;
                let mut sum = Vector3::zeros();
                for (r, v, w) in orbit_samples(elements, samples_per_orbit) {
                    let (rho, _) = density.at(&r)?;
                    sum += w * drag_force_eq_n(&v, rho, self.area_m2, self.drag_coefficient);
                }
                Ok(sum)
            }
        }
    }

    /// Instantaneous drag torque (N·m, satellite frame) at true anomaly `nu_rad` of the
    /// orbit, for the spin axis (α, δ), with the model's density at that point
    /// (`epoch` is the time of that point, for TD88).
    pub fn instantaneous_torque_sat_n_m(
        &self,
        alpha_rad: f64,
        delta_rad: f64,
        elements: &KeplerElements,
        nu_rad: f64,
        epoch: Epoch,
    ) -> Result<Vector3<f64>, TorqueError> {
        self.validate()?;
        let (r, v) = elements.position_velocity_at(nu_rad);
        let rho = match self.density {
            DragDensity::Constant { rho_kg_m3 } => rho_kg_m3,
            DragDensity::Td88 {
                weather, max_alt_m, ..
            } => {
                let input = td88_input_at_position(&r, epoch, weather);
                td88_density_extrapolated(&input, max_alt_m)?.rho_kg_m3
            }
        };
        let d_sat = dcm_sat_from_equatorial(alpha_rad, delta_rad)
            * drag_force_eq_n(&v, rho, self.area_m2, self.drag_coefficient);
        Ok(drag_torque_sat_n_m(&self.static_margin_sat_m, &d_sat))
    }
}

/// The per-orbit stage of [`AerodynamicTorque`]: N̄ = me × (R₁(α, δ) D̄_eq).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AerodynamicOrbitTorque {
    /// Orbit-mean drag in the equatorial frame (N).
    pub mean_drag_eq_n: Vector3<f64>,
    /// Static margin in the satellite frame (m).
    pub static_margin_sat_m: Vector3<f64>,
}

impl OrbitTorque for AerodynamicOrbitTorque {
    fn mean_torque_sat_n_m(&self, spin: &SpinState) -> Vector3<f64> {
        let d_sat = spin.dcm_sat_from_equatorial() * self.mean_drag_eq_n;
        drag_torque_sat_n_m(&self.static_margin_sat_m, &d_sat)
    }
}

impl TorqueModel for AerodynamicTorque {
    fn name(&self) -> &str {
        "aerodynamic"
    }

    fn for_orbit<'a>(
        &'a self,
        elements: &KeplerElements,
        epoch: Epoch,
    ) -> Result<Box<dyn OrbitTorque + 'a>, TorqueError> {
        Ok(Box::new(AerodynamicOrbitTorque {
            mean_drag_eq_n: self.mean_drag_eq_n(elements, epoch)?,
            static_margin_sat_m: self.static_margin_sat_m,
        }))
    }
}

/// The density source frozen for one orbit.
#[derive(Debug, Clone, Copy)]
enum OrbitDensity {
    Constant(f64),
    Td88 {
        day: Td88Day,
        sun_ra_rad: f64,
        max_alt_m: f64,
    },
}

impl OrbitDensity {
    /// ρ (kg/m³) at `r_eq_m` and whether it was extrapolated above 750 km.
    fn at(&self, r_eq_m: &Vector3<f64>) -> Result<(f64, bool), TorqueError> {
        match *self {
            OrbitDensity::Constant(rho) => Ok((rho, false)),
            OrbitDensity::Td88 {
                day,
                sun_ra_rad,
                max_alt_m,
            } => {
                let est = day.density_at_position(r_eq_m, sun_ra_rad, max_alt_m)?;
                Ok((est.rho_kg_m3, est.extrapolated))
            }
        }
    }
}

/// `n` points of one orbit equally spaced in true anomaly ν (mid-point rule), each with
/// its time weight w ∝ dt/dν = r²/h ∝ (1 + e cos ν)⁻², normalised to Σw = 1, so that
/// Σ w f is the time average of f over the orbit (spectrally accurate for smooth periodic
/// f; no Kepler equation to solve). Yields (position (m), velocity (m/s), weight).
fn orbit_samples(
    elements: &KeplerElements,
    n: usize,
) -> impl Iterator<Item = (Vector3<f64>, Vector3<f64>, f64)> {
    let m = elements.dcm_equatorial_from_perifocal();
    let (p_hat, q_hat) = (m.column(0).into_owned(), m.column(1).into_owned());
    let p = elements.semi_latus_rectum_m();
    let e = elements.e;
    let vs = (MU_EARTH_M3_S2 / p).sqrt();
    let nu = move |k: usize| TAU * (k as f64 + 0.5) / n as f64;
    let weight = move |k: usize| (1.0 + e * nu(k).cos()).powi(-2);
    let total: f64 = (0..n).map(weight).sum();
    (0..n).map(move |k| {
        let (sn, cn) = nu(k).sin_cos();
        let r = p / (1.0 + e * cn);
        (
            r * (cn * p_hat + sn * q_hat),
            vs * (-sn * p_hat + (e + cn) * q_hat),
            weight(k) / total,
        )
    })
}

/// Drag force D = −½ ρ S C_D |V| V (N), in the frame of the velocity `v_m_s` — seed 001
/// eqs. (18)–(18a) with V′ = V (non-rotating atmosphere).
pub fn drag_force_eq_n(
    v_m_s: &Vector3<f64>,
    rho_kg_m3: f64,
    area_m2: f64,
    drag_coefficient: f64,
) -> Vector3<f64> {
    -0.5 * rho_kg_m3 * area_m2 * drag_coefficient * v_m_s.norm() * v_m_s
}

/// Aerodynamic torque N_A = me × D (N·m) — seed 001 eq. (31), components eq. (43)
/// (ERRATA 9: N_AY = D_X me_Z − D_Z me_X).
pub fn drag_torque_sat_n_m(
    static_margin_sat_m: &Vector3<f64>,
    drag_sat_n: &Vector3<f64>,
) -> Vector3<f64> {
    static_margin_sat_m.cross(drag_sat_n)
}

/// K of seed 001 eq. (42a) (N): K = −(e/(4 a^{3/2})) ρ S C_D μ p^{1/2}. Negative; zero
/// for a circular orbit (at constant density the drag then averages to zero).
pub fn mean_drag_constant_k_n(
    elements: &KeplerElements,
    rho_kg_m3: f64,
    area_m2: f64,
    drag_coefficient: f64,
) -> f64 {
    -(elements.e / (4.0 * elements.a_m.powf(1.5)))
        * rho_kg_m3
        * area_m2
        * drag_coefficient
        * MU_EARTH_M3_S2
        * elements.semi_latus_rectum_m().sqrt()
}

/// Q̂ = −sin ω N̂ + cos ω M̂: direction of the velocity at perigee, equatorial frame
/// (the perifocal Q̂ axis; ERRATA 12).
pub fn perigee_velocity_direction_eq(elements: &KeplerElements) -> Vector3<f64> {
    elements
        .dcm_equatorial_from_perifocal()
        .column(1)
        .into_owned()
}

/// cos ω (N̂ + M̂), equatorial frame: the direction factor of seed 001 eq. (42) as
/// printed (D̄ = K cos ω (N̂ + M̂)); see [`mean_drag_eq42_printed_sat_n`] for the
/// printed components.
pub fn eq42_as_published_direction_eq(elements: &KeplerElements) -> Vector3<f64> {
    let (so, co) = elements.raan_rad.sin_cos();
    let (si, ci) = elements.i_rad.sin_cos();
    let n_hat = Vector3::new(co, so, 0.0);
    let m_hat = Vector3::new(-so * ci, co * ci, si);
    elements.argp_rad.cos() * (n_hat + m_hat)
}

/// Seed 001 eq. (42) exactly as printed, satellite-frame components (N), with Ψ = K:
///
/// ```text
/// D_Xm = K cos ω [cos I cos(Ω − α) + sin(Ω − α)]
/// D_Ym = K cos ω [−sin δ cos(Ω − α) + cos I sin δ sin(Ω − α) + sin I cos δ]
/// D_Zm = K cos ω [cos δ cos(Ω − α) + cos I cos δ sin(α − Ω) + sin I sin δ]
/// ```
/// Equal to R₁ · K cos ω (N̂ + M̂) (checked in the tests). Wrong in direction (ERRATA 12).
pub fn mean_drag_eq42_printed_sat_n(
    k_n: f64,
    alpha_rad: f64,
    delta_rad: f64,
    elements: &KeplerElements,
) -> Vector3<f64> {
    let (sd, cd) = delta_rad.sin_cos();
    let (si, ci) = elements.i_rad.sin_cos();
    let (s, c) = (elements.raan_rad - alpha_rad).sin_cos();
    let f = k_n * elements.argp_rad.cos();
    Vector3::new(
        f * (ci * c + s),
        f * (-sd * c + ci * sd * s + si * cd),
        f * (cd * c - ci * cd * s + si * sd),
    )
}

/// sin(x)/x, accurate also for tiny x.
fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        1.0 - x * x / 6.0
    } else {
        x.sin() / x
    }
}

/// ∫₀ᵗ sin(c + k s) ds = t · sinc(kt/2) · sin(c + kt/2): well conditioned as k → 0.
fn int_sin(c: f64, k: f64, t: f64) -> f64 {
    t * sinc(0.5 * k * t) * (c + 0.5 * k * t).sin()
}

/// ∫₀ᵗ cos(c + k s) ds = t · sinc(kt/2) · cos(c + kt/2).
fn int_cos(c: f64, k: f64, t: f64) -> f64 {
    t * sinc(0.5 * k * t) * (c + 0.5 * k * t).cos()
}

/// Spin-rate change ΔW (rad/s) over [0, t] — the correct integral of seed 001 eq. (52)
/// along the first-order solution α = α₀ + η_α s, δ = δ₀ + η_δ s (eqs. 55–56), for a
/// mean drag D̄_sat = R₁(α, δ) G with G = `mean_drag_eq_n` fixed over the orbit
/// (replaces eq. 60, ERRATA 13).
///
/// With G = (q cos β, q sin β, G_z): D_x = q sin(β − α), D_y = −q sin δ cos(α − β) + G_z cos δ,
/// and I_z dW/dt = me_x D_y − me_y D_x, so
///
/// ```text
/// I_z ΔW = me_x [ −(q/2)(S(δ₀+α₀−β, η_δ+η_α) + S(δ₀−α₀+β, η_δ−η_α)) + G_z C(δ₀, η_δ) ]
///          − me_y q S(β−α₀, −η_α)
/// S(c, k) = ∫₀ᵗ sin(c + k s) ds = t sinc(kt/2) sin(c + kt/2),  C likewise with cos
/// ```
/// No division by η: as η → 0 it tends to t·N_z(α₀, δ₀)/I_z. With me_x = me_y = 0 it is
/// exactly 0 (the reports' case).
#[allow(clippy::too_many_arguments)]
pub fn spin_rate_change_closed_form_rad_s(
    mean_drag_eq_n: &Vector3<f64>,
    static_margin_sat_m: &Vector3<f64>,
    alpha0_rad: f64,
    delta0_rad: f64,
    eta_alpha_rad_s: f64,
    eta_delta_rad_s: f64,
    t_s: f64,
    i_z_kg_m2: f64,
) -> f64 {
    let g = mean_drag_eq_n;
    let q = g.x.hypot(g.y);
    let beta = g.y.atan2(g.x);
    let (mx, my) = (static_margin_sat_m.x, static_margin_sat_m.y);
    let dy = -0.5
        * q
        * (int_sin(
            delta0_rad + alpha0_rad - beta,
            eta_delta_rad_s + eta_alpha_rad_s,
            t_s,
        ) + int_sin(
            delta0_rad - alpha0_rad + beta,
            eta_delta_rad_s - eta_alpha_rad_s,
            t_s,
        ))
        + g.z * int_cos(delta0_rad, eta_delta_rad_s, t_s);
    let dx = q * int_sin(beta - alpha0_rad, -eta_alpha_rad_s, t_s);
    (mx * dy - my * dx) / i_z_kg_m2
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::frames::unit_vector_from_ra_dec;

    use crate::physics::orbit::scd1_table01_elements as scd1;

    fn epoch() -> Epoch {
        Epoch::from_gregorian_utc(1993, 8, 31, 0, 0, 0.0)
    }

    #[test]
    fn mean_drag_closed_form_matches_numerical_orbit_average() {
        // ERRATA 12: average the instantaneous drag numerically over one orbit at
        // constant density and compare with (a) the corrected D̄ = K Q̂ and (b) eq. (42)
        // as printed, K cos ω (N̂ + M̂). Tolerance for (a): 1e-3 relative — the closed form
        // is first order in e, the neglected terms are O(e²) ≈ 2e-5 relative (measured
        // ≈ 1e-5); 720 samples make the quadrature error negligible.
        let rho = 1e-13;
        for &(raan, argp, e) in &[
            (27.85, 299.48, 0.00453),
            (120.0, 45.0, 0.0018),
            (300.0, 180.0, 0.01),
            (10.0, 90.0, 0.00453),
        ] {
            let el = KeplerElements {
                raan_rad: f64::to_radians(raan),
                argp_rad: f64::to_radians(argp),
                e,
                ..scd1()
            };
            let model = |form| AerodynamicTorque {
                static_margin_sat_m: Vector3::new(0.0, 0.0, 0.1),
                area_m2: 1.0,
                drag_coefficient: 2.2,
                density: DragDensity::Constant { rho_kg_m3: rho },
                mean_form: form,
            };
            let numerical = model(MeanDragForm::NumericalAverage {
                samples_per_orbit: 720,
            })
            .mean_drag_eq_n(&el, epoch())
            .unwrap();
            let corrected = model(MeanDragForm::PerigeeVelocity)
                .mean_drag_eq_n(&el, epoch())
                .unwrap();
            let printed = model(MeanDragForm::AsPublishedEq42)
                .mean_drag_eq_n(&el, epoch())
                .unwrap();
            let rel = |x: Vector3<f64>| (x - numerical).norm() / numerical.norm();
            assert!(
                rel(corrected) < 1e-3,
                "Ω={raan} ω={argp}: corrected off by {}",
                rel(corrected)
            );
            // The printed form is wrong by O(1) (its direction and magnitude differ).
            assert!(
                rel(printed) > 0.3,
                "Ω={raan} ω={argp}: printed off by only {}",
                rel(printed)
            );
            // The mean drag points against the perigee velocity.
            assert!(
                numerical
                    .normalize()
                    .dot(&perigee_velocity_direction_eq(&el))
                    < -0.999_999
            );
        }
    }

    #[test]
    fn orbit_samples_give_time_averages() {
        // Exact time averages over a Kepler orbit: ⟨1/r⟩ = 1/a, ⟨r⟩ = a(1 + e²/2),
        // ⟨v⟩_vector = 0 (Vallado 4th ed. §2.2 / Battin 1999 §4.3).
        for &e in &[0.0, 0.00453, 0.1] {
            let el = KeplerElements { e, ..scd1() };
            let s: Vec<_> = orbit_samples(&el, 32).collect();
            assert!((s.iter().map(|x| x.2).sum::<f64>() - 1.0).abs() < 1e-14);
            let inv_r: f64 = s.iter().map(|x| x.2 / x.0.norm()).sum();
            let r: f64 = s.iter().map(|x| x.2 * x.0.norm()).sum();
            let v: Vector3<f64> = s.iter().map(|x| x.2 * x.1).sum();
            assert!((inv_r * el.a_m - 1.0).abs() < 1e-12, "e={e}");
            assert!(
                (r / (el.a_m * (1.0 + e * e / 2.0)) - 1.0).abs() < 1e-12,
                "e={e}"
            );
            assert!(v.norm() < 1e-9, "e={e}: {v}");
        }
    }

    #[test]
    fn printed_eq42_components_equal_k_cos_omega_n_plus_m() {
        let el = scd1();
        let k = -2e-5;
        for &(a, d) in &[(234.1_f64, 77.3_f64), (281.72, 62.74), (10.0, -30.0)] {
            let (a, d) = (a.to_radians(), d.to_radians());
            let printed = mean_drag_eq42_printed_sat_n(k, a, d, &el);
            let via_vectors =
                dcm_sat_from_equatorial(a, d) * (k * eq42_as_published_direction_eq(&el));
            assert!(
                (printed - via_vectors).norm() < 1e-18,
                "{printed} vs {via_vectors}"
            );
        }
    }

    #[test]
    fn flight_direction_series_errata11() {
        // ERRATA 11: with γ_s the angle between the radius and the velocity, the exact
        // cos γ_s = e sin ν/√(1 + 2e cos ν + e²) (eq. 30) expands to e sin ν (1 − e cos ν)
        // — printed as eq. (35) under the label "sin γ_s" — and sin γ_s (eq. 29) to
        // 1 − (e²/2) sin² ν (eq. 36, and eq. 37c with its sign fixed). Our drag uses the
        // exact velocity, so these slips cannot enter; the test pins the statement.
        use crate::physics::frames::dcm_orbital_from_equatorial;
        for &e in &[0.00453, 0.05] {
            let el = KeplerElements { e, ..scd1() };
            for k in 0..24 {
                let nu = f64::from(k) * 15_f64.to_radians();
                let (_, v) = el.position_velocity_at(nu);
                let r2 = dcm_orbital_from_equatorial(el.raan_rad, el.i_rad, el.argp_rad + nu);
                let v_orb = r2 * v.normalize();
                let (cos_g, sin_g) = (v_orb.x, v_orb.y);
                let q = (1.0 + 2.0 * e * nu.cos() + e * e).sqrt();
                assert!((cos_g - e * nu.sin() / q).abs() < 1e-14);
                assert!((sin_g - (1.0 + e * nu.cos()) / q).abs() < 1e-14);
                let tol = 2.0 * e.powi(3);
                assert!(
                    (cos_g - e * nu.sin() * (1.0 - e * nu.cos())).abs() < tol,
                    "e={e} ν={nu}"
                );
                assert!(
                    (sin_g - (1.0 - 0.5 * e * e * nu.sin().powi(2))).abs() < tol,
                    "e={e} ν={nu}"
                );
                assert!(v_orb.z.abs() < 1e-14);
            }
        }
    }

    #[test]
    fn torque_components_follow_eq43_with_errata9() {
        let me = Vector3::new(0.01, -0.02, 0.1);
        let d = Vector3::new(1.0, 2.0, 3.0);
        let n = drag_torque_sat_n_m(&me, &d);
        assert_eq!(n.x, d.z * me.y - d.y * me.z);
        assert_eq!(n.y, d.x * me.z - d.z * me.x);
        assert_eq!(n.z, d.y * me.x - d.x * me.y);
    }

    #[test]
    fn instantaneous_torque_is_perpendicular_to_margin_and_drag_opposes_velocity() {
        let model = AerodynamicTorque::seed001(
            Vector3::new(0.0, 0.0, 0.1),
            1.3,
            2.2,
            DragDensity::Constant { rho_kg_m3: 3e-14 },
        );
        let el = scd1();
        let (a, d) = (234.1_f64.to_radians(), 77.3_f64.to_radians());
        for k in 0..12 {
            let nu = f64::from(k) * 0.5;
            let n = model
                .instantaneous_torque_sat_n_m(a, d, &el, nu, epoch())
                .unwrap();
            assert!(n.dot(&model.static_margin_sat_m).abs() < 1e-25);
            assert!(n.z.abs() < 1e-25, "margin along k̂: no spin-axis torque");
            let (_, v) = el.position_velocity_at(nu);
            let drag = drag_force_eq_n(&v, 3e-14, 1.3, 2.2);
            assert!((drag.normalize() + v.normalize()).norm() < 1e-15);
            // |D| = ½ ρ S C_D V².
            assert!(
                (drag.norm() / (0.5 * 3e-14 * 1.3 * 2.2 * v.norm_squared()) - 1.0).abs() < 1e-12
            );
        }
    }

    #[test]
    fn td88_density_along_scd_orbit_is_flagged_as_extrapolated() {
        let w = SpaceWeather {
            f107_sfu: 110.0,
            f107_81day_sfu: 110.0,
            kp: 3.0,
        };
        let model = AerodynamicTorque::seed001(
            Vector3::new(0.0, 0.0, 0.1),
            1.3,
            2.2,
            DragDensity::Td88 {
                weather: w,
                max_alt_m: 1_000_000.0,
                samples_per_orbit: DEFAULT_SAMPLES_PER_ORBIT,
            },
        );
        let m = model.orbit_mean_density(&scd1(), epoch()).unwrap();
        assert!(m.extrapolated, "SCD1 flies 729–794 km");
        assert!(
            m.rho_kg_m3 > 1e-15 && m.rho_kg_m3 < 1e-12,
            "{}",
            m.rho_kg_m3
        );
        // Without the opt-in ceiling above the orbit, the evaluation is an error.
        let strict = AerodynamicTorque {
            density: DragDensity::Td88 {
                weather: w,
                max_alt_m: 750_000.0,
                samples_per_orbit: 16,
            },
            ..model
        };
        assert!(matches!(
            strict.mean_drag_eq_n(&scd1(), epoch()),
            Err(TorqueError::Atmosphere(_))
        ));
    }

    #[test]
    fn closed_form_spin_rate_change_is_the_integral_of_eq52() {
        // ΔW closed form vs a fine trapezoid integral of N_z(α(s), δ(s))/I_z, including
        // η → 0 (where eq. 60 divides by zero) and large η.
        let g = Vector3::new(-1.2e-5, 0.7e-5, 0.4e-5);
        let me = Vector3::new(0.02, -0.015, 0.1);
        let i_z = 10.0;
        let (a0, d0) = (4.0, 1.2);
        let t = 6000.0;
        for &(ea, ed) in &[(0.0, 0.0), (1e-12, -1e-12), (3e-8, 2e-8), (-4e-5, 1e-4)] {
            let closed = spin_rate_change_closed_form_rad_s(&g, &me, a0, d0, ea, ed, t, i_z);
            let n = 20_000;
            let f = |s: f64| {
                let d_sat = dcm_sat_from_equatorial(a0 + ea * s, d0 + ed * s) * g;
                drag_torque_sat_n_m(&me, &d_sat).z / i_z
            };
            let h = t / f64::from(n);
            let numeric =
                h * (0.5 * (f(0.0) + f(t)) + (1..n).map(|k| f(f64::from(k) * h)).sum::<f64>());
            assert!(
                (closed - numeric).abs() <= 1e-9 * numeric.abs().max(1e-30),
                "η=({ea},{ed}): {closed} vs {numeric}"
            );
        }
        // Margin along the spin axis only: ΔW ≡ 0 (ERRATA 13).
        let dw = spin_rate_change_closed_form_rad_s(
            &g,
            &Vector3::new(0.0, 0.0, 0.1),
            a0,
            d0,
            1e-8,
            1e-8,
            t,
            i_z,
        );
        assert_eq!(dw, 0.0);
        // The spin axis direction is irrelevant to that: sanity on the frame helper.
        assert!((unit_vector_from_ra_dec(a0, d0).norm() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn as_published_constructor_uses_rho_s() {
        let m = AerodynamicTorque::seed001_as_published(Vector3::new(0.0, 0.0, 0.1), 1.42e-10, 2.2);
        let el = scd1();
        let d = m.mean_drag_eq_n(&el, epoch()).unwrap();
        let k = mean_drag_constant_k_n(&el, 1.42e-10, 1.0, 2.2);
        assert!((d - k * eq42_as_published_direction_eq(&el)).norm() < 1e-20);
        // |K| ≈ 2e-5 N for SCD1: torque ~2e-6 N·m, the order of seed 001 Table C1.
        assert!((1.5e-5..2.5e-5).contains(&(-k)), "{k}");
        assert!(m.validate().is_ok());
        let bad = AerodynamicTorque { area_m2: -1.0, ..m };
        assert!(bad.mean_drag_eq_n(&el, epoch()).is_err());
    }
}
