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
//! Φ = ∂y(t)/∂y(0), S = ∂y(t)/∂p. A is analytic: with u = R₁ N + b the torque in the
//! satellite frame, N the celestial torque and f = M ⊙ u,
//!
//! ```text
//! ∂f/∂α = M ⊙ (∂R₁/∂α N + R₁ J ∂k̂/∂α)
//! ∂f/∂δ = M ⊙ (∂R₁/∂δ N + R₁ J ∂k̂/∂δ) + (M₀ tan δ u₀, 0, 0)
//! ∂f/∂W = M ⊙ (R₁ ∂N/∂W) − (M₀ u₀, M₁ u₁, 0)/W
//! ```
//! with ∂k̂/∂α = (−sin α cos δ, cos α cos δ, 0), ∂k̂/∂δ = ĵ, ∂N/∂W = P n_P/W and the
//! Jacobian J = ∂N/∂k̂ of the torque formulas (r̂ = r/|r|, [v]ₓ the cross-product matrix):
//!
//! ```text
//! N_gg = c (k̂·r̂)(r̂ × k̂), c = 3μ/r³ (I_z − I_t):  J_gg = c [(r̂ × k̂) r̂ᵀ + (k̂·r̂) [r̂]ₓ]
//! k̂ × B:                                          J = −[B]ₓ
//! W[(B·k̂)B − B²k̂]:                                 J = W (B Bᵀ − B² I)
//! f_sun (ŝ × k̂):                                   J = f_sun [ŝ]ₓ
//! ```
//! (the unit tests check A against central differences of f).
//!
//! **Integrator**: DOP853 ([`super::dop853`]: `differential_equations`' DOP853 term for term,
//! without its dense-output stages) on the 30-component system (3 + 3×3 + 3×6), with the
//! model's tolerances on y and looser ones on the sensitivities so that they do not drive
//! the step size, its steps on the grid of h_max/2^k ([`super::dop853`]).
//!
//! **Shared environment**: the environment (position, field, Sun, sunlit fraction) depends
//! on the time only, and the steps on the grid make propagations from nearby states over
//! the same interval meet the same right-hand-side times. [`EnvironmentTables`] keeps, per
//! interval (keyed by everything the environment is computed from: orbit, its epoch, the
//! field coefficients, the start, the duration and h_max), the environment at every
//! right-hand-side time met so far, computed once by the same function and shared by every
//! propagation over that interval (the hyperparameter candidates' passes, the past
//! forecasts, in every thread of the process). The result is the same bit for bit with or
//! without the tables.

use super::dop853::Dop853;
use crate::estimate::{EstimateError, SatelliteModel, TorqueParameters};
use crate::physics::frames::dcm_sat_from_equatorial;
use crate::physics::orbit::MU_EARTH_M3_S2;
use crate::physics::spin_averaged::{
    IntegratorSettings, SpinAveragedError, SpinAveragedPropagator, validate_state,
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
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::{Arc, Mutex, OnceLock, RwLock};

/// Number of parameters carried by the propagation: m_z, P, κ, b_x, b_y, b_z.
pub const PARAMETER_COUNT: usize = 6;

/// Physical value of one unit of each scaled parameter: m_z in A·m², P in 100 m⁴/Ω, κ and
/// the unmodelled torque components in µN·m (so that every state component is O(1)).
pub const PARAMETER_SCALES: [f64; PARAMETER_COUNT] = [1.0, 100.0, 1e-6, 1e-6, 1e-6, 1e-6];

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

/// Most environment tables kept (one per interval, ≈ 0.2 MB each for a day at steps of
/// h_max/2): more than the days the histories and forecasts of a bundled satellite span;
/// when full, they are dropped and rebuilt as needed.
const ENVIRONMENT_TABLES_MAX: usize = 256;

/// The environment at the right-hand-side times met so far in one interval's
/// integrations, keyed by the time's bits (s since the start).
#[derive(Debug, Default)]
struct EnvironmentTable {
    nodes: RwLock<HashMap<u64, Environment, BuildHasherDefault<NodeHasher>>>,
}

/// Hash of a node's time bits: one multiplication (Fibonacci hashing), enough for keys
/// that are distinct times.
#[derive(Debug, Default)]
struct NodeHasher(u64);

impl Hasher for NodeHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    fn write_u64(&mut self, x: u64) {
        let h = (self.0 ^ x).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        self.0 = h ^ (h >> 29);
    }
}

impl EnvironmentTable {
    /// The environment at `t_s` (s): the one kept, or `compute`d and kept.
    fn at(&self, t_s: f64, compute: impl FnOnce() -> Environment) -> Environment {
        let key = t_s.to_bits();
        let kept = self
            .nodes
            .read()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .get(&key)
            .copied();
        kept.unwrap_or_else(|| {
            let env = compute();
            self.nodes
                .write()
                .unwrap_or_else(std::sync::PoisonError::into_inner)
                .insert(key, env);
            env
        })
    }
}

/// Environment tables shared by propagations (see the module notes), keyed by everything
/// the environment of an interval is computed from; safe to share between threads.
#[derive(Debug, Default)]
pub struct EnvironmentTables {
    tables: Mutex<HashMap<Vec<u64>, Arc<EnvironmentTable>>>,
}

impl EnvironmentTables {
    /// No table yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// The tables of this process, which [`propagate_with_sensitivities`] uses.
    pub fn process() -> &'static Self {
        static TABLES: OnceLock<EnvironmentTables> = OnceLock::new();
        TABLES.get_or_init(Self::new)
    }

    /// Drops every table (a benchmark's fresh start; results do not depend on it).
    pub fn clear(&self) {
        self.tables
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .clear();
    }

    /// The table of the interval `key` (empty on first use).
    fn table(&self, key: Vec<u64>) -> Arc<EnvironmentTable> {
        let mut map = self
            .tables
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if !map.contains_key(&key) && map.len() >= ENVIRONMENT_TABLES_MAX {
            map.clear();
        }
        Arc::clone(map.entry(key).or_default())
    }
}

/// The key of an interval's table: the bits of everything its environment is computed
/// from (start, duration, h_max, the orbital elements and their epoch, the field's degree
/// and coefficients).
fn interval_key(
    propagator: &SpinAveragedPropagator,
    t0: Epoch,
    duration_s: f64,
    settings: &Dop853<30>,
) -> Vec<u64> {
    let o = &propagator.orbit;
    let mut key: Vec<u64> = [
        t0.jd_utc(),
        duration_s,
        settings.h_max_s,
        o.a_m,
        o.e,
        o.i_rad,
        o.raan_rad,
        o.argp_rad,
        o.mean_anomaly_rad,
        propagator.orbit_epoch.jd_utc(),
    ]
    .iter()
    .map(|x| x.to_bits())
    .collect();
    if let Some(field) = &propagator.field {
        let (gs, hs, degree) = field.synthesis_coefficients_nt();
        key.push(degree as u64);
        key.extend(gs.iter().chain(hs).map(|x| x.to_bits()));
    }
    key
}

struct VariationalOde<'a> {
    propagator: &'a SpinAveragedPropagator,
    /// The environment at the nodes of this interval, when shared.
    table: Option<&'a EnvironmentTable>,
    start: Epoch,
    transverse_inertia_kg_m2: f64,
    axial_inertia_kg_m2: f64,
    parameters: ScaledParameters,
    correlation_times_s: [f64; 3],
}

impl<'a> VariationalOde<'a> {
    /// The variational system of `model` along `propagator`'s orbit from `start`, with
    /// the scaled `parameters` and the unmodelled torques' correlation times (s); every
    /// environment computed by itself (no shared table).
    fn new(
        model: &SatelliteModel,
        propagator: &'a SpinAveragedPropagator,
        start: Epoch,
        parameters: ScaledParameters,
        correlation_times_s: [f64; 3],
    ) -> Self {
        let [ix, iy, iz] = model.inertia_kg_m2;
        VariationalOde {
            propagator,
            table: None,
            start,
            transverse_inertia_kg_m2: 0.5 * (ix + iy),
            axial_inertia_kg_m2: iz,
            parameters,
            correlation_times_s,
        }
    }
}

/// The 30-component initial state of the variational system: y = (α, δ, W) of `state`,
/// Φ(0) = I, S(0) = 0.
fn initial_variational_state(state: &SpinState) -> SVector<f64, 30> {
    let mut x0 = SVector::<f64, 30>::zeros();
    x0[0] = state.alpha_rad;
    x0[1] = state.delta_rad;
    x0[2] = state.spin_rate_rad_s;
    for i in 0..3 {
        x0[3 + 4 * i] = 1.0;
    }
    x0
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
    #[cfg(test)]
    fn rate_terms(&self, env: &Environment, y: &Vector3<f64>) -> SMatrix<f64, 3, 7> {
        self.rate_terms_in(env, y, &dcm_sat_from_equatorial(y[0], y[1]))
    }

    /// [`Self::rate_terms`] with R₁(α, δ) = `dcm` given.
    fn rate_terms_in(
        &self,
        env: &Environment,
        y: &Vector3<f64>,
        dcm: &Matrix3<f64>,
    ) -> SMatrix<f64, 3, 7> {
        let (delta, w) = (y[1], y[2]);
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
        let decay = |tau: f64| {
            if tau.is_finite() {
                (-t / tau).exp()
            } else {
                1.0
            }
        };
        let taus = self.correlation_times_s;
        let first = decay(taus[0]);
        // The transverse components usually share τ: one exponential for both.
        let second = if taus[1].to_bits() == taus[0].to_bits() {
            first
        } else {
            decay(taus[1])
        };
        [first, second, decay(taus[2])]
    }

    /// The scaled parameters in effect at t: the unmodelled torque decayed by `decays`.
    fn effective_parameters(&self, decays: &[f64; 3]) -> SVector<f64, 6> {
        let p = self.parameters;
        SVector::<f64, 6>::new(
            p[0],
            p[1],
            p[2],
            p[3] * decays[0],
            p[4] * decays[1],
            p[5] * decays[2],
        )
    }

    /// f(y) (rad/s, rad/s, rad/s²) under the effective parameters `p`.
    #[cfg(test)]
    fn rate(&self, env: &Environment, y: &Vector3<f64>, p: &SVector<f64, 6>) -> Vector3<f64> {
        let terms = self.rate_terms(env, y);
        terms.column(0) + terms.fixed_columns::<6>(1) * p
    }

    /// A = ∂f/∂y at `y` (the module notes' formulas) under the effective parameters `p`,
    /// with `f` = f(y) and R₁(α, δ) = `r1`: columns α, δ (rad) and W (rad/s).
    fn rate_jacobian(
        &self,
        env: &Environment,
        y: &Vector3<f64>,
        p: &SVector<f64, 6>,
        f: &Vector3<f64>,
        r1: &Matrix3<f64>,
    ) -> Matrix3<f64> {
        let w = y[2];
        // sin α, cos α, sin δ, cos δ as they stand in R₁ (seed 001 eq. (3)).
        let (sa, ca, sd, cd) = (-r1[(0, 0)], r1[(0, 1)], r1[(2, 2)], r1[(1, 2)]);
        let r1_alpha = Matrix3::new(
            -ca,
            -sa,
            0.0,
            sa * sd,
            -ca * sd,
            0.0,
            -sa * cd,
            ca * cd,
            0.0,
        );
        let r1_delta = Matrix3::new(
            0.0,
            0.0,
            0.0,
            -ca * cd,
            -sa * cd,
            -sd,
            -ca * sd,
            -sa * sd,
            cd,
        );
        let k = r1.row(2).transpose();
        let k_alpha = Vector3::new(-sa * cd, ca * cd, 0.0);
        let k_delta = r1.row(1).transpose();
        let (iz, it) = (self.axial_inertia_kg_m2, self.transverse_inertia_kg_m2);
        let b = &env.field_t;
        let r = env.position_m.norm();
        let rh = env.position_m / r;
        let c_gg = 3.0 * MU_EARTH_M3_S2 / r.powi(3) * (iz - it);
        let (s_m, s_p, s_k) = (
            p[0] * PARAMETER_SCALES[0],
            p[1] * PARAMETER_SCALES[1],
            p[2] * PARAMETER_SCALES[2] * env.sunlit_fraction,
        );
        let n_eci = spin_averaged_gravity_gradient_torque_n_m(&env.position_m, &k, it, iz)
            + spin_averaged_residual_torque_n_m(s_m, &k, b)
            + eddy_torque_spin_averaged_n_m(s_p, w, &k, b)
            + spin_averaged_solar_radiation_torque_n_m(s_k, &k, &env.sun_unit, false);
        let j = c_gg * (rh.cross(&k) * rh.transpose() + k.dot(&rh) * rh.cross_matrix())
            - s_m * b.cross_matrix()
            + (s_p * w) * (b * b.transpose() - Matrix3::identity() * b.norm_squared())
            + s_k * env.sun_unit.cross_matrix();
        let dn_dw = eddy_torque_spin_averaged_n_m(s_p, 1.0, &k, b);
        let m = Vector3::new(1.0 / (iz * w * cd), 1.0 / (iz * w), 1.0 / iz);
        let u = Vector3::new(f[0] / m[0], f[1] / m[1], f[2] / m[2]);
        let du_alpha = r1_alpha * n_eci + r1 * (j * k_alpha);
        let du_delta = r1_delta * n_eci + r1 * (j * k_delta);
        let du_w = r1 * dn_dw;
        let mut a = Matrix3::zeros();
        a.set_column(0, &du_alpha.component_mul(&m));
        a.set_column(
            1,
            &(du_delta.component_mul(&m) + Vector3::new(m[0] * (sd / cd) * u[0], 0.0, 0.0)),
        );
        a.set_column(
            2,
            &(du_w.component_mul(&m) - Vector3::new(m[0] * u[0], m[1] * u[1], 0.0) / w),
        );
        a
    }
}

impl ODE<f64, SVector<f64, 30>> for VariationalOde<'_> {
    fn diff(&self, t: f64, x: &SVector<f64, 30>, dxdt: &mut SVector<f64, 30>) {
        let env = match self.table {
            Some(table) => table.at(t, || self.environment(self.start.plus_seconds(t))),
            None => self.environment(self.start.plus_seconds(t)),
        };
        let bias_decay = self.bias_decays(t);
        let p = self.effective_parameters(&bias_decay);
        let y = Vector3::new(x[0], x[1], x[2]);
        let dcm = dcm_sat_from_equatorial(y[0], y[1]);
        let terms = self.rate_terms_in(&env, &y, &dcm);
        let f = terms.column(0) + terms.fixed_columns::<6>(1) * p;
        let a = self.rate_jacobian(&env, &y, &p, &f, &dcm);
        let phi = Matrix3::from_column_slice(&x.as_slice()[3..12]);
        let s = SMatrix::<f64, 3, 6>::from_column_slice(&x.as_slice()[12..30]);
        let mut g = terms.fixed_columns::<6>(1).into_owned();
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
/// a tenth of it, room for 100 steps per largest step, steps on the grid of h_max/2^k when
/// `grid_steps`.
fn dop853_settings(s: &IntegratorSettings, duration_s: f64, grid_steps: bool) -> Dop853<30> {
    let mut rtol = [1e-6; 30];
    let mut atol = [1e-9; 30];
    for i in 0..3 {
        rtol[i] = s.rtol;
        atol[i] = s.atol;
    }
    Dop853 {
        rtol,
        atol,
        h_max_s: s.max_step_s,
        h0_s: s.max_step_s.min(duration_s) / 10.0,
        max_steps: (100.0 * duration_s / s.max_step_s).ceil() as usize + 10_000,
        grid_steps,
    }
}

/// Integrates the variational system over `duration_s` (s) with `settings`: the end state
/// and the right-hand-side evaluations. Steps that collapse (too many, or too small to
/// advance) are [`SpinAveragedError::StepsCollapsed`] with the time and the spin rate
/// (the state's third component) reached, as the propagator without sensitivities says.
fn integrate(
    ode: &VariationalOde<'_>,
    settings: &Dop853<30>,
    duration_s: f64,
    x0: SVector<f64, 30>,
) -> Result<(SVector<f64, 30>, usize), SpinAveragedError> {
    settings
        .integrate(|t, x, dx| ode.diff(t, x, dx), duration_s, x0)
        .map_err(|e| {
            let (t_s, y) = e.reached();
            SpinAveragedError::StepsCollapsed {
                t_s,
                spin_rate_rad_s: y.get(2).copied().unwrap_or(f64::NAN),
            }
        })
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
    let d = dop853_settings(settings, duration_s, false);
    let method = ExplicitRungeKutta::dop853()
        .rtol(d.rtol.to_vec())
        .atol(d.atol.to_vec())
        .h_max(d.h_max_s)
        .h0(d.h0_s)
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
/// returns the end state with Φ = ∂y/∂y₀ and S = ∂y/∂p. The environment at the
/// integration's nodes comes from the process's [`EnvironmentTables`].
pub fn propagate_with_sensitivities(
    model: &SatelliteModel,
    parameters: &ScaledParameters,
    correlation_times_s: [f64; 3],
    start: NaiveDate,
    state: SpinState,
    duration_s: f64,
) -> Result<SensitivityPropagation, EstimateError> {
    propagate_sharing_environment(
        model,
        parameters,
        correlation_times_s,
        start,
        state,
        duration_s,
        Some(EnvironmentTables::process()),
    )
}

/// [`propagate_with_sensitivities`] taking the environment at the integration's nodes from
/// `environments` (built there on first use) when given, computing every one itself
/// otherwise: the same result bit for bit.
fn propagate_sharing_environment(
    model: &SatelliteModel,
    parameters: &ScaledParameters,
    correlation_times_s: [f64; 3],
    start: NaiveDate,
    state: SpinState,
    duration_s: f64,
    environments: Option<&EnvironmentTables>,
) -> Result<SensitivityPropagation, EstimateError> {
    validate_state(&state)?;
    if !(duration_s.is_finite() && duration_s > 0.0) {
        return Err(SpinAveragedError::BadOutputTimes.into());
    }
    let t0 = epoch_of_date(start);
    let propagator = model.propagator(&TorqueParameters::NONE, t0)?;
    let settings = dop853_settings(&model.settings, duration_s, true);
    let shared =
        environments.map(|e| e.table(interval_key(&propagator, t0, duration_s, &settings)));
    let ode = VariationalOde {
        table: shared.as_deref(),
        ..VariationalOde::new(model, &propagator, t0, *parameters, correlation_times_s)
    };
    let x0 = initial_variational_state(&state);
    let (x, rhs_evaluations) = integrate(&ode, &settings, duration_s, x0)?;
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
        let propagator = model.propagator(&TorqueParameters::NONE, t0).unwrap();
        let ode = VariationalOde::new(
            &model,
            &propagator,
            t0,
            [-0.9, 4.0, 0.05, -0.1, 0.02, 0.001],
            [10.0 * 86_400.0; 3],
        );
        let x0 = initial_variational_state(&SpinState {
            alpha_rad: 238.7_f64.to_radians(),
            delta_rad: 81.0_f64.to_radians(),
            spin_rate_rad_s: crate::units::rad_s_from_rpm(89.9),
        });
        let settings = dop853_settings(&model.settings, 86_400.0, false);
        let (a, evals_a) = integrate(&ode, &settings, 86_400.0, x0).unwrap();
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

    /// Steps that run out are said in the satellite's terms: where in the interval, and
    /// the spin rate reached there.
    #[test]
    fn collapsed_steps_name_the_time_and_the_spin_rate_reached() {
        let sat = crate::bundled::satellite("SCD1").unwrap();
        let model = SatelliteModel::from_satellite(&sat, IgrfModel::bundled().unwrap(), 4).unwrap();
        let start = NaiveDate::from_ymd_opt(1993, 8, 1).unwrap();
        let t0 = epoch_of_date(start);
        let propagator = model.propagator(&TorqueParameters::NONE, t0).unwrap();
        let ode = VariationalOde::new(&model, &propagator, t0, [0.0; 6], [f64::INFINITY; 3]);
        let w_rad_s = crate::units::rad_s_from_rpm(89.9);
        let x0 = initial_variational_state(&SpinState {
            alpha_rad: 238.7_f64.to_radians(),
            delta_rad: 81.0_f64.to_radians(),
            spin_rate_rad_s: w_rad_s,
        });
        let settings = Dop853 {
            max_steps: 3,
            ..dop853_settings(&model.settings, 86_400.0, false)
        };
        match integrate(&ode, &settings, 86_400.0, x0) {
            Err(SpinAveragedError::StepsCollapsed {
                t_s,
                spin_rate_rad_s,
            }) => {
                assert!(t_s > 0.0 && t_s < 86_400.0, "{t_s} s");
                // without torques W does not change
                assert_eq!(spin_rate_rad_s, w_rad_s);
            }
            other => panic!("expected collapsed steps, got {other:?}"),
        }
    }
}

#[cfg(test)]
mod environment_tests {
    use super::*;
    use crate::physics::igrf::IgrfModel;

    /// A day step with the environment from shared tables is the day step computing every
    /// environment itself, bit for bit, for different states and parameters over the same
    /// interval (one table); the steps on the grid of a nearby state meet only times
    /// already kept.
    #[test]
    fn regress_shared_environment_gives_the_same_day_step_bit_for_bit() {
        let sat = crate::bundled::satellite("SCD1").unwrap();
        let model =
            SatelliteModel::from_satellite(&sat, IgrfModel::bundled().unwrap(), 13).unwrap();
        let start = NaiveDate::from_ymd_opt(1993, 8, 1).unwrap();
        let tables = EnvironmentTables::new();
        let cases: [(ScaledParameters, f64, f64); 3] = [
            ([-0.9, 4.0, 0.05, -0.1, 0.02, 0.001], 238.7, 89.9),
            ([-0.91, 4.0, 0.05, -0.12, 0.02, 0.001], 238.7, 89.9),
            ([0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 100.0, 60.0),
        ];
        let mut nodes = Vec::new();
        for (parameters, alpha_deg, w_rpm) in cases {
            let state = SpinState {
                alpha_rad: alpha_deg.to_radians(),
                delta_rad: 81.0_f64.to_radians(),
                spin_rate_rad_s: crate::units::rad_s_from_rpm(w_rpm),
            };
            let taus = [10.0 * 86_400.0, 10.0 * 86_400.0, f64::INFINITY];
            let own = propagate_sharing_environment(
                &model,
                &parameters,
                taus,
                start,
                state,
                86_400.0,
                None,
            )
            .unwrap();
            let shared = propagate_sharing_environment(
                &model,
                &parameters,
                taus,
                start,
                state,
                86_400.0,
                Some(&tables),
            )
            .unwrap();
            assert_eq!(own, shared);
            let map = tables.tables.lock().unwrap();
            assert_eq!(map.len(), 1);
            nodes.push(map.values().next().unwrap().nodes.read().unwrap().len());
        }
        // The second case is the first with slightly different parameters (as two
        // hyperparameter candidates): the same times.
        assert_eq!(nodes[1], nodes[0], "nodes kept after each case: {nodes:?}");
        assert!(nodes[2] > nodes[1], "nodes kept after each case: {nodes:?}");
    }
}

#[cfg(test)]
mod jacobian_tests {
    use super::*;
    use crate::physics::igrf::IgrfModel;

    /// Relative step of the central differences of f in α, δ (rad) and W (relative).
    const FD_STEP: f64 = 1e-6;
    /// The analytic A against central differences, relative to the column's norm (the
    /// differences' truncation and rounding error is ≈ 1e-10 at this step).
    const JACOBIAN_FD_TOL_REL: f64 = 1e-7;

    /// A = ∂f/∂y of the module notes against central differences of f, at states over the
    /// sphere, spin rates and times of a day, with every torque term switched on.
    #[test]
    fn val_analytic_rate_jacobian_equals_central_differences() {
        let sat = crate::bundled::satellite("SCD2").unwrap();
        let model =
            SatelliteModel::from_satellite(&sat, IgrfModel::bundled().unwrap(), 13).unwrap();
        let start = NaiveDate::from_ymd_opt(1999, 3, 1).unwrap();
        let t0 = epoch_of_date(start);
        let propagator = model.propagator(&TorqueParameters::NONE, t0).unwrap();
        let ode = VariationalOde::new(
            &model,
            &propagator,
            t0,
            [-0.9, 4.0, 0.8, -0.1, 0.3, 0.2],
            [10.0 * 86_400.0; 3],
        );
        let mut checked = 0;
        for (alpha_deg, delta_deg, w_rpm) in [
            (238.7, 81.0, 89.9),
            (10.0, -40.0, 30.0),
            (120.0, 5.0, 60.0),
            (300.0, 60.0, 34.0),
        ] {
            for t in [0.0, 1_000.0, 20_000.0, 50_000.0, 86_000.0] {
                let env = ode.environment(t0.plus_seconds(t));
                let p = ode.effective_parameters(&ode.bias_decays(t));
                let y = Vector3::new(
                    f64::to_radians(alpha_deg),
                    f64::to_radians(delta_deg),
                    crate::units::rad_s_from_rpm(w_rpm),
                );
                let f = ode.rate(&env, &y, &p);
                let a = ode.rate_jacobian(&env, &y, &p, &f, &dcm_sat_from_equatorial(y[0], y[1]));
                for i in 0..3 {
                    let h = if i == 2 { FD_STEP * y[2] } else { FD_STEP };
                    let (mut yp, mut ym) = (y, y);
                    yp[i] += h;
                    ym[i] -= h;
                    let fd = (ode.rate(&env, &yp, &p) - ode.rate(&env, &ym, &p)) / (2.0 * h);
                    let gap = (a.column(i) - fd).norm() / fd.norm();
                    assert!(
                        gap < JACOBIAN_FD_TOL_REL,
                        "column {i} at ({alpha_deg}, {delta_deg}, {w_rpm}), t {t}: {gap:e}"
                    );
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, 60);
    }
}
