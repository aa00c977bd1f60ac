//! The spin-averaged propagation of the filter's mean together with its state-transition
//! matrix (variational equations).
//!
//! **Mean.** The spin-averaged equations of [`crate::physics::spin_averaged`] (seed 001
//! eqs. (48)–(50) with ERRATA 10), y = (α, δ, W):
//!
//! ```text
//! dy/dt = f(y, t; p) = M(y) R₁(α, δ) [N_gg(y, t) + m_z n_m(y, t) + P n_P(y, t) + κ n_κ(y, t)]
//!                      + M(y) (b_x e^{−t/τ_x}, b_y e^{−t/τ_y}, b_z e^{−t/τ_z})
//! M(y) = diag(1/(I_z W cos δ), 1/(I_z W), 1/I_z)
//! ```
//! with the residual dipole n_m = k̂ × B, the spin-averaged eddy term n_P = W[(B·k̂)B − B²k̂],
//! the solar-radiation term n_κ = f_sun (ŝ × k̂), the gravity gradient N_gg (no free
//! parameter) and the unmodelled torque b (satellite frame î, ĵ, k̂ of seed 001 eq. (3)),
//! whose mean decays as a first-order Gauss–Markov process with a correlation time per
//! component (∞: a random walk, whose mean stays constant).
//! The torques are linear in the parameters p = (m_z, P, κ, b), so ∂f/∂p_j is the rate of
//! the j-th term alone, evaluated with the field, position and Sun computed once per
//! right-hand-side call.
//!
//! **Variational equations** (e.g. Montenbruck & Gill 2000 §7.1):
//!
//! ```text
//! dΦ/dt = A Φ,        Φ(0) = I,   A = ∂f/∂y
//! dS/dt = A S + G,    S(0) = 0,   G = ∂f/∂p
//! ```
//! Φ = ∂y(t)/∂y(0), S = ∂y(t)/∂p. A is taken by central differences of f in y with the
//! environment of that call held fixed (the environment does not depend on y), so each
//! column costs two evaluations of the torque formulas and no field synthesis.
//!
//! **Integrator**: DOP853 ([`super::dop853`]: `differential_equations`' DOP853 term for term,
//! without its dense-output stages) on the 30-component system (3 + 3×3 + 3×6), with the
//! model's tolerances on y and looser ones on the sensitivities so that they do not drive
//! the step size.

use super::dop853::Dop853;
use crate::estimate::{EstimateError, SatelliteModel, TorqueParameters};
use crate::physics::frames::dcm_sat_from_equatorial;
use crate::physics::spin_averaged::{
    IntegratorSettings, SpinAveragedError, SpinAveragedPropagator,
};
use crate::physics::sun::sun_unit_vector;
use crate::physics::time::{Epoch, gmst_rad};
use crate::physics::torques::SpinState;
use crate::physics::torques::gravity_gradient::spin_averaged_gravity_gradient_torque_n_m;
use crate::physics::torques::residual_magnetic::spin_averaged_residual_torque_n_m;
use crate::physics::torques::solar_radiation::{
    spin_averaged_solar_radiation_torque_n_m, sunlit_fraction_circular,
};
use crate::physics::torques::spin_averaged::eddy_torque_spin_averaged_n_m;
use crate::units::epoch_of_date;
use chrono::NaiveDate;
#[cfg(not(test))]
use differential_equations::prelude::ODE;
#[cfg(test)]
use differential_equations::prelude::*;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// Number of parameters carried by the propagation: m_z, P, κ, b_x, b_y, b_z.
pub const PARAMETER_COUNT: usize = 6;

/// Physical value of one unit of each scaled parameter: m_z in A·m², P in 100 m⁴/Ω, κ and
/// the unmodelled torque components in µN·m (so that every state component is O(1)).
pub const PARAMETER_SCALES: [f64; PARAMETER_COUNT] = [1.0, 100.0, 1e-6, 1e-6, 1e-6, 1e-6];

/// Relative step of the central differences of f in α, δ (rad) and W (relative).
const FD_STEP: f64 = 1e-6;

/// Scaled parameters of a propagation (see [`PARAMETER_SCALES`]).
pub type ScaledParameters = [f64; PARAMETER_COUNT];

/// The end state of a propagation with its sensitivities.
#[derive(Debug, Clone, PartialEq)]
pub struct SensitivityPropagation {
    /// The propagated mean state (α wrapped to [0, 2π)).
    pub state: SpinState,
    /// Φ = ∂(α, δ, W)(t)/∂(α, δ, W)(0) (rad, rad, rad/s).
    pub phi: Matrix3<f64>,
    /// S = ∂(α, δ, W)(t)/∂p for the scaled parameters p (unmodelled torque at the start).
    pub sensitivity: SMatrix<f64, 3, PARAMETER_COUNT>,
    /// Right-hand-side evaluations used.
    pub rhs_evaluations: usize,
}

/// The position-dependent environment of one instant: position, field, Sun direction and
/// sunlit fraction (independent of the spin state).
#[derive(Debug, Clone, Copy)]
struct Environment {
    position_m: Vector3<f64>,
    field_t: Vector3<f64>,
    sun_unit: Vector3<f64>,
    sunlit_fraction: f64,
}

struct VariationalOde<'a> {
    propagator: &'a SpinAveragedPropagator,
    start: Epoch,
    transverse_inertia_kg_m2: f64,
    axial_inertia_kg_m2: f64,
    parameters: ScaledParameters,
    correlation_times_s: [f64; 3],
}

impl VariationalOde<'_> {
    fn environment(&self, epoch: Epoch) -> Environment {
        let (position_m, velocity_m_s) = self.propagator.position_velocity(epoch);
        let field_t = match &self.propagator.field {
            Some(c) => c.field_eci_t(&position_m, gmst_rad(epoch)),
            None => Vector3::zeros(),
        };
        let sun_unit = sun_unit_vector(epoch);
        let normal = position_m.cross(&velocity_m_s).normalize();
        let beta_rad = normal.dot(&sun_unit).clamp(-1.0, 1.0).asin();
        Environment {
            position_m,
            field_t,
            sun_unit,
            sunlit_fraction: sunlit_fraction_circular(position_m.norm(), beta_rad),
        }
    }

    /// The rate of the gravity gradient (column 0) and of one unit of each scaled
    /// parameter (columns 1…6), (rad/s, rad/s, rad/s²).
    fn rate_terms(&self, env: &Environment, y: &Vector3<f64>) -> SMatrix<f64, 3, 7> {
        let (alpha, delta, w) = (y[0], y[1], y[2]);
        let dcm = dcm_sat_from_equatorial(alpha, delta);
        let k = dcm.row(2).transpose();
        let iz = self.axial_inertia_kg_m2;
        let m = Vector3::new(1.0 / (iz * w * delta.cos()), 1.0 / (iz * w), 1.0 / iz);
        let to_rate = |n_eci: Vector3<f64>| (dcm * n_eci).component_mul(&m);
        let mut out = SMatrix::<f64, 3, 7>::zeros();
        out.set_column(
            0,
            &to_rate(spin_averaged_gravity_gradient_torque_n_m(
                &env.position_m,
                &k,
                self.transverse_inertia_kg_m2,
                iz,
            )),
        );
        out.set_column(
            1,
            &to_rate(
                spin_averaged_residual_torque_n_m(1.0, &k, &env.field_t) * PARAMETER_SCALES[0],
            ),
        );
        out.set_column(
            2,
            &to_rate(eddy_torque_spin_averaged_n_m(1.0, w, &k, &env.field_t) * PARAMETER_SCALES[1]),
        );
        out.set_column(
            3,
            &to_rate(
                spin_averaged_solar_radiation_torque_n_m(1.0, &k, &env.sun_unit, false)
                    * (env.sunlit_fraction * PARAMETER_SCALES[2]),
            ),
        );
        for j in 0..3 {
            let mut e = Vector3::zeros();
            e[j] = PARAMETER_SCALES[3 + j];
            out.set_column(4 + j, &e.component_mul(&m));
        }
        out
    }

    /// e^{−t/τ_j} of each unmodelled torque component (1 for τ_j = ∞).
    fn bias_decays(&self, t: f64) -> [f64; 3] {
        self.correlation_times_s.map(|tau| {
            if tau.is_finite() {
                (-t / tau).exp()
            } else {
                1.0
            }
        })
    }

    fn effective_parameters(&self, t: f64) -> SVector<f64, 6> {
        let d = self.bias_decays(t);
        let p = self.parameters;
        SVector::<f64, 6>::new(p[0], p[1], p[2], p[3] * d[0], p[4] * d[1], p[5] * d[2])
    }

    fn rate(&self, env: &Environment, y: &Vector3<f64>, p: &SVector<f64, 6>) -> Vector3<f64> {
        let terms = self.rate_terms(env, y);
        terms.column(0) + terms.fixed_columns::<6>(1) * p
    }
}

impl ODE<f64, SVector<f64, 30>> for VariationalOde<'_> {
    fn diff(&self, t: f64, x: &SVector<f64, 30>, dxdt: &mut SVector<f64, 30>) {
        let env = self.environment(self.start.plus_seconds(t));
        let p = self.effective_parameters(t);
        let y = Vector3::new(x[0], x[1], x[2]);
        let terms = self.rate_terms(&env, &y);
        let f = terms.column(0) + terms.fixed_columns::<6>(1) * p;
        let mut a = Matrix3::zeros();
        for i in 0..3 {
            let h = if i == 2 { FD_STEP * y[2] } else { FD_STEP };
            let (mut yp, mut ym) = (y, y);
            yp[i] += h;
            ym[i] -= h;
            a.set_column(
                i,
                &((self.rate(&env, &yp, &p) - self.rate(&env, &ym, &p)) / (2.0 * h)),
            );
        }
        let phi = Matrix3::from_column_slice(&x.as_slice()[3..12]);
        let s = SMatrix::<f64, 3, 6>::from_column_slice(&x.as_slice()[12..30]);
        let mut g = terms.fixed_columns::<6>(1).into_owned();
        let bias_decay = self.bias_decays(t);
        for j in 3..6 {
            let c = g.column(j) * bias_decay[j - 3];
            g.set_column(j, &c);
        }
        let dphi = a * phi;
        let ds = a * s + g;
        dxdt.fixed_rows_mut::<3>(0).copy_from(&f);
        dxdt.as_mut_slice()[3..12].copy_from_slice(dphi.as_slice());
        dxdt.as_mut_slice()[12..30].copy_from_slice(ds.as_slice());
    }
}

/// The integrator's settings for the 30-component system: the model's tolerances on y,
/// rtol 1e-6 and atol 1e-9 on the sensitivities, the model's largest step, a first step of
/// a tenth of it, room for 100 steps per largest step.
fn dop853_settings(s: &IntegratorSettings, duration_s: f64) -> Dop853<30> {
    let mut rtol = [1e-6; 30];
    let mut atol = [1e-9; 30];
    for i in 0..3 {
        rtol[i] = s.rtol;
        atol[i] = s.atol;
    }
    Dop853 {
        rtol,
        atol,
        h_max: s.max_step_s,
        h0: s.max_step_s.min(duration_s) / 10.0,
        max_steps: (100.0 * duration_s / s.max_step_s).ceil() as usize + 10_000,
    }
}

/// Integrates the variational system over `duration_s` (s): the end state and the
/// right-hand-side evaluations.
fn integrate(
    ode: &VariationalOde<'_>,
    settings: &IntegratorSettings,
    duration_s: f64,
    x0: SVector<f64, 30>,
) -> Result<(SVector<f64, 30>, usize), SpinAveragedError> {
    dop853_settings(settings, duration_s)
        .integrate(|t, x, dx| ode.diff(t, x, dx), duration_s, x0)
        .map_err(|e| SpinAveragedError::Integrator(format!("{e:?}")))
}

/// The same integration by `differential_equations`' DOP853 (with its dense output), as
/// the filter integrated before [`super::dop853`].
#[cfg(test)]
fn integrate_with_dense_output(
    ode: &VariationalOde<'_>,
    settings: &IntegratorSettings,
    duration_s: f64,
    x0: SVector<f64, 30>,
) -> (SVector<f64, 30>, usize) {
    let d = dop853_settings(settings, duration_s);
    let method = ExplicitRungeKutta::dop853()
        .rtol(d.rtol.to_vec())
        .atol(d.atol.to_vec())
        .h_max(d.h_max)
        .h0(d.h0)
        .max_steps(d.max_steps);
    let solution = IVP::ode(ode, 0.0, duration_s, x0)
        .t_eval([duration_s])
        .method(method)
        .solve()
        .expect("integration");
    let x = *solution.iter().next_back().expect("output").1;
    (x, solution.evals.function)
}

/// Propagates `state` from 00:00 UTC of `start` by `duration_s` (s, > 0) under the
/// scaled parameters `parameters` (each unmodelled torque component b_x, b_y, b_z decaying
/// with its correlation time in `correlation_times_s`; `f64::INFINITY` = constant) and
/// returns the end state with Φ = ∂y/∂y₀ and S = ∂y/∂p.
pub fn propagate_with_sensitivities(
    model: &SatelliteModel,
    parameters: &ScaledParameters,
    correlation_times_s: [f64; 3],
    start: NaiveDate,
    state: SpinState,
    duration_s: f64,
) -> Result<SensitivityPropagation, EstimateError> {
    if !(state.spin_rate_rad_s.is_finite()
        && state.spin_rate_rad_s > 0.0
        && state.delta_rad.abs() < std::f64::consts::FRAC_PI_2 - 1e-6
        && state.alpha_rad.is_finite())
    {
        return Err(SpinAveragedError::InvalidState {
            alpha_rad: state.alpha_rad,
            delta_rad: state.delta_rad,
            w_rad_s: state.spin_rate_rad_s,
        }
        .into());
    }
    if !(duration_s.is_finite() && duration_s > 0.0) {
        return Err(SpinAveragedError::BadOutputTimes.into());
    }
    let t0 = epoch_of_date(start);
    let nominal = TorqueParameters {
        dipole_z_a_m2: 0.0,
        eddy_m4_ohm: 0.0,
        bias_sat_n_m: [0.0; 3],
        solar_radiation_n_m: 0.0,
    };
    let propagator = model.propagator(&nominal, t0)?;
    let [ix, iy, iz] = model.inertia_kg_m2;
    let ode = VariationalOde {
        propagator: &propagator,
        start: t0,
        transverse_inertia_kg_m2: 0.5 * (ix + iy),
        axial_inertia_kg_m2: iz,
        parameters: *parameters,
        correlation_times_s,
    };
    let mut x0 = SVector::<f64, 30>::zeros();
    x0[0] = state.alpha_rad;
    x0[1] = state.delta_rad;
    x0[2] = state.spin_rate_rad_s;
    for i in 0..3 {
        x0[3 + 4 * i] = 1.0;
    }
    let (x, rhs_evaluations) = integrate(&ode, &model.settings, duration_s, x0)?;
    Ok(SensitivityPropagation {
        state: SpinState {
            alpha_rad: crate::physics::frames::wrap_two_pi(x[0]),
            delta_rad: x[1],
            spin_rate_rad_s: x[2],
        },
        phi: Matrix3::from_column_slice(&x.as_slice()[3..12]),
        sensitivity: SMatrix::<f64, 3, 6>::from_column_slice(&x.as_slice()[12..30]),
        rhs_evaluations,
    })
}

#[cfg(test)]
mod integrator_tests {
    use super::*;
    use crate::physics::igrf::IgrfModel;

    /// The day step without the dense-output stages gives the state of the integration
    /// with them (same steps, same formulas) with 3 evaluations fewer per step.
    #[test]
    fn regress_day_step_equals_the_dense_output_integration() {
        let sat = crate::bundled::satellite("SCD1").unwrap();
        let model = SatelliteModel::from_satellite(&sat, IgrfModel::bundled().unwrap(), 4).unwrap();
        let start = NaiveDate::from_ymd_opt(1993, 8, 1).unwrap();
        let t0 = epoch_of_date(start);
        let nominal = TorqueParameters {
            dipole_z_a_m2: 0.0,
            eddy_m4_ohm: 0.0,
            bias_sat_n_m: [0.0; 3],
            solar_radiation_n_m: 0.0,
        };
        let propagator = model.propagator(&nominal, t0).unwrap();
        let [ix, iy, iz] = model.inertia_kg_m2;
        let ode = VariationalOde {
            propagator: &propagator,
            start: t0,
            transverse_inertia_kg_m2: 0.5 * (ix + iy),
            axial_inertia_kg_m2: iz,
            parameters: [-0.9, 4.0, 0.05, -0.1, 0.02, 0.001],
            correlation_times_s: [10.0 * 86_400.0; 3],
        };
        let mut x0 = SVector::<f64, 30>::zeros();
        x0[0] = 238.7_f64.to_radians();
        x0[1] = 81.0_f64.to_radians();
        x0[2] = crate::units::rad_s_from_rpm(89.9);
        for i in 0..3 {
            x0[3 + 4 * i] = 1.0;
        }
        let (a, evals_a) = integrate(&ode, &model.settings, 86_400.0, x0).unwrap();
        let (b, evals_b) = integrate_with_dense_output(&ode, &model.settings, 86_400.0, x0);
        for i in 0..30 {
            assert!(
                (a[i] - b[i]).abs() <= 1e-14 * b[i].abs().max(1e-12),
                "component {i}: {:e} vs {:e}",
                a[i],
                b[i]
            );
        }
        // The same steps: an accepted step costs 12 evaluations against 15, a rejected one
        // 11 in both (after the first evaluation).
        assert!(evals_b > evals_a && (evals_b - evals_a) % 3 == 0);
        let accepted = (evals_b - evals_a) / 3;
        let rest = evals_a - 1 - 12 * accepted;
        assert_eq!(rest % 11, 0, "{evals_a} and {evals_b} evaluations");
        assert!(accepted > 70, "{accepted} accepted steps");
    }
}
