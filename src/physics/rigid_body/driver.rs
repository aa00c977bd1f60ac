//! The integration driver: settings, propagation to exact output times and the
//! simulation of seed 000 §4 (torque-free and eddy-current runs side by side).

use super::{
    AttitudeDynamics, AttitudeSample, BodyTorque, EddyCurrentInDipoleField, PrincipalInertia,
    RigidBodyError, RigidBodyState, SampleDifference, StateVector, TorqueFree,
};
use crate::physics::geomag::OrbitDipoleField;
use crate::physics::torques::eddy::EddyCurrentTorque;
use crate::work::Work;
use differential_equations::control::ControlFlag;
use differential_equations::interpolate::Interpolation;
use differential_equations::prelude::{ExplicitRungeKutta, IVP, ODE};
use differential_equations::solout::Solout;
use differential_equations::solution::Solution;

/// Settings of the adaptive DOP853 integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegratorSettings {
    /// Relative tolerance (per component, of max(|y_old|, |y_new|)).
    pub rtol: f64,
    /// Absolute tolerance (per component; quaternion components are O(1), rates in rad/s).
    pub atol: f64,
    /// Maximum number of steps per output interval before giving up.
    pub max_steps: usize,
    /// Gain k (1/s) of the quaternion-norm stabilisation term k(1 − |q|²)q added to the
    /// kinematics (0 disables it; see [`propagate`]).
    pub quaternion_norm_gain_per_s: f64,
}

impl Default for IntegratorSettings {
    /// rtol = 1e-12 (the validation's reference setting), atol = 1e-14, at most 10⁷ steps
    /// per output interval, norm-stabilisation gain 1/s.
    fn default() -> Self {
        Self {
            rtol: 1e-12,
            atol: 1e-14,
            max_steps: 10_000_000,
            quaternion_norm_gain_per_s: 1.0,
        }
    }
}

impl IntegratorSettings {
    /// Checks the settings: rtol in [1e-15, 1), atol > 0, the quaternion norm gain in
    /// [0, 100] 1/s and a positive step budget.
    pub fn validate(&self) -> Result<(), RigidBodyError> {
        if !(self.rtol.is_finite() && self.rtol > 0.0 && self.rtol < 1.0) {
            return Err(RigidBodyError::InvalidSettings(format!(
                "rtol {} outside (0, 1)",
                self.rtol
            )));
        }
        if self.rtol < 1e-15 {
            return Err(RigidBodyError::InvalidSettings(format!(
                "rtol {} below 1e-15 (below double-precision resolution)",
                self.rtol
            )));
        }
        if !(self.atol.is_finite() && self.atol > 0.0) {
            return Err(RigidBodyError::InvalidSettings(format!(
                "atol {} must be positive",
                self.atol
            )));
        }
        if !(self.quaternion_norm_gain_per_s.is_finite()
            && (0.0..=100.0).contains(&self.quaternion_norm_gain_per_s))
        {
            return Err(RigidBodyError::InvalidSettings(format!(
                "quaternion norm gain {} 1/s outside [0, 100]",
                self.quaternion_norm_gain_per_s
            )));
        }
        if self.max_steps == 0 {
            return Err(RigidBodyError::InvalidSettings(
                "max_steps must be positive".into(),
            ));
        }
        Ok(())
    }
}

/// Counters of one integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct IntegrationStats {
    /// Right-hand-side evaluations (including those for the dense output and the initial
    /// step-size estimate).
    pub rhs_evaluations: usize,
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected steps.
    pub rejected_steps: usize,
}

/// The output of one integration: samples at the requested times plus counters.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// One sample per requested output time, in order.
    pub samples: Vec<AttitudeSample>,
    /// Integrator counters.
    pub stats: IntegrationStats,
}

/// The equations actually integrated: [`AttitudeDynamics::derivative`] plus the
/// constraint-stabilising term `k (1 − |q|²) q` on the quaternion rate (Baumgarte-type
/// stabilisation of the invariant |q| = 1; e.g. Markley & Crassidis 2014 §3.3.5). On the
/// unit sphere the term vanishes, so the exact solution is unchanged; off it, |q|² − 1
/// decays at the rate 2k instead of drifting with the integration error.
struct Integrated<'a, M: BodyTorque> {
    dynamics: &'a AttitudeDynamics<M>,
    norm_gain_per_s: f64,
}

impl<M: BodyTorque> ODE<f64, StateVector> for Integrated<'_, M> {
    fn diff(&self, t: f64, y: &StateVector, dydt: &mut StateVector) {
        *dydt = self.dynamics.derivative(t, y);
        if self.norm_gain_per_s != 0.0 {
            let n2 = y[0] * y[0] + y[1] * y[1] + y[2] * y[2] + y[3] * y[3];
            let c = self.norm_gain_per_s * (1.0 - n2);
            for k in 0..4 {
                dydt[k] += c * y[k];
            }
        }
    }
}

/// Accepted steps between two progress reports of an integration (an atomic store; the
/// cancellation is checked at every step).
const STEPS_PER_REPORT: usize = 256;

/// Keeps only the last accepted state of an integration (the state at its end time),
/// stops the integrator at the first accepted step after `work` is cancelled and reports
/// t / t_end of the whole run.
struct EndState<'a> {
    last: &'a mut (f64, StateVector),
    work: &'a Work,
    t_end_s: f64,
    steps: usize,
    cancelled: &'a mut bool,
}

impl Solout<f64, StateVector> for EndState<'_> {
    fn solout<I>(
        &mut self,
        t_curr: f64,
        _t_prev: f64,
        y_curr: &StateVector,
        _y_prev: &StateVector,
        _interpolator: &mut I,
        _solution: &mut Solution<f64, StateVector>,
    ) -> ControlFlag<f64, StateVector>
    where
        I: Interpolation<f64, StateVector> + ?Sized,
    {
        *self.last = (t_curr, *y_curr);
        if self.work.is_cancelled() {
            *self.cancelled = true;
            return ControlFlag::Terminate;
        }
        self.steps += 1;
        if self.steps.is_multiple_of(STEPS_PER_REPORT) && self.t_end_s > 0.0 {
            self.work.set_fraction(t_curr / self.t_end_s);
        }
        ControlFlag::Continue
    }
}

/// Integrates `dynamics` from `initial` at t = 0 and returns the state exactly at each of
/// `output_times_s` (s, non-decreasing, ≥ 0).
///
/// Exact output times by step control: the integration runs segment by segment between
/// consecutive output times and the last step of each segment is shortened to land on the
/// output time, so every output is an integrator step end (no interpolation). The next
/// segment starts with the previous segment's mean step. (DOP853's dense output in
/// `differential-equations` 0.7 is not used: its higher-order interpolation terms have
/// s and 1 − s swapped relative to Hairer's CONTD8, which we measured as a 1e-9 error at
/// rtol = 1e-12 between steps, 700 times the error at step ends.)
///
/// `work` is checked at every accepted step: once it is cancelled the integration stops
/// with [`RigidBodyError::Cancelled`]; its fraction is t / t_end (stage unchanged).
pub fn propagate<M: BodyTorque>(
    dynamics: &AttitudeDynamics<M>,
    initial: &RigidBodyState,
    output_times_s: &[f64],
    settings: &IntegratorSettings,
    work: &Work,
) -> Result<Trajectory, RigidBodyError> {
    settings.validate()?;
    work.check()?;
    if output_times_s.is_empty() {
        return Err(RigidBodyError::InvalidOutputTimes("no output times".into()));
    }
    if output_times_s.iter().any(|t| !t.is_finite() || *t < 0.0)
        || output_times_s.windows(2).any(|w| w[1] < w[0])
    {
        return Err(RigidBodyError::InvalidOutputTimes(
            "times must be finite, ≥ 0 and non-decreasing".into(),
        ));
    }
    let ode = Integrated {
        dynamics,
        norm_gain_per_s: settings.quaternion_norm_gain_per_s,
    };
    let mut stats = IntegrationStats::default();
    let mut samples = Vec::with_capacity(output_times_s.len());
    let (mut t, mut y) = (0.0, initial.to_vector());
    let mut h0 = 0.0;
    let t_end_s = output_times_s.last().copied().unwrap_or(0.0);
    for &t_out in output_times_s {
        if t_out > t {
            let method = ExplicitRungeKutta::dop853()
                .rtol(settings.rtol)
                .atol(settings.atol)
                .max_steps(settings.max_steps)
                .h0(h0);
            let mut end = (t, y);
            let mut cancelled = false;
            let solout = EndState {
                last: &mut end,
                work,
                t_end_s,
                steps: 0,
                cancelled: &mut cancelled,
            };
            let solution = IVP::ode(&ode, t, t_out, y)
                .solout(solout)
                .method(method)
                .solve();
            if cancelled {
                return Err(RigidBodyError::Cancelled(crate::work::Cancelled));
            }
            let solution = solution.map_err(|e| {
                let message: String = format!("{e:?}").chars().take(300).collect();
                match e {
                    // At t = 0 the one input of the solver is the initial state (h0 = 0
                    // asks it to choose the first step).
                    differential_equations::error::Error::BadInput { .. } if t == 0.0 => {
                        RigidBodyError::NoFirstStep {
                            torque: TorqueSelection::None,
                            message,
                        }
                    }
                    _ => RigidBodyError::Integration(message),
                }
            })?;
            stats.rhs_evaluations += solution.evals.function;
            stats.accepted_steps += solution.steps.accepted;
            stats.rejected_steps += solution.steps.rejected;
            if (end.0 - t_out).abs() > 1e-9 * t_out.max(1.0) {
                return Err(RigidBodyError::Integration(format!(
                    "segment ended at {} s instead of {t_out} s",
                    end.0
                )));
            }
            if solution.steps.accepted > 0 {
                h0 = (t_out - t) / solution.steps.accepted as f64;
            }
            (t, y) = (t_out, end.1);
            if t_end_s > 0.0 {
                work.set_fraction(t_out / t_end_s);
            }
        }
        samples.push(AttitudeSample::from_state(
            t_out,
            RigidBodyState::from_vector(&y),
        ));
    }
    Ok(Trajectory { samples, stats })
}

/// Which runs a simulation makes (seed 000 compares the torque-free and torqued runs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TorqueSelection {
    /// Torque-free run only.
    None,
    /// Eddy-current run only.
    Eddy,
    /// Both runs and their difference (seed 000 Tables 02–04, 05–07).
    Both,
}

/// Everything one simulation needs, in SI units: the inputs of seed 000 §4.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationConfig {
    /// Principal inertias.
    pub inertia: PrincipalInertia,
    /// Initial attitude and rates.
    pub initial: RigidBodyState,
    /// The field along the orbit (dipole, orbit, epoch already folded in).
    pub field: OrbitDipoleField,
    /// The eddy-current model.
    pub eddy: EddyCurrentTorque,
    /// Which runs to make.
    pub torque: TorqueSelection,
    /// Output times (s after the start).
    pub output_times_s: Vec<f64>,
    /// Integrator settings.
    pub settings: IntegratorSettings,
}

/// One output row: the samples of the runs made and, for [`TorqueSelection::Both`], their
/// difference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationRow {
    /// Time since the start (s).
    pub t_s: f64,
    /// Torque-free sample.
    pub free: Option<AttitudeSample>,
    /// Eddy-current sample.
    pub eddy: Option<AttitudeSample>,
    /// Eddy − free.
    pub diff: Option<SampleDifference>,
}

/// The result of [`simulate`].
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationResult {
    /// One row per output time.
    pub rows: Vec<SimulationRow>,
    /// Counters of the torque-free run, when made.
    pub free_stats: Option<IntegrationStats>,
    /// Counters of the eddy-current run, when made.
    pub eddy_stats: Option<IntegrationStats>,
}

/// Runs the torque-free and/or torqued integrations of `config` and lines them up.
///
/// Progress: with both runs, the torque-free run is the first half of `work` and the
/// eddy-current run the second; stages "torque-free run" and "eddy-current run".
pub fn simulate(
    config: &SimulationConfig,
    work: &Work,
) -> Result<SimulationResult, RigidBodyError> {
    let run_free = matches!(config.torque, TorqueSelection::None | TorqueSelection::Both);
    let run_eddy = matches!(config.torque, TorqueSelection::Eddy | TorqueSelection::Both);
    let (free_part, eddy_part) = if run_free && run_eddy {
        (work.part(0.0, 0.5), work.part(0.5, 0.5))
    } else {
        (work.clone(), work.clone())
    };
    let free = if run_free {
        free_part.report(0.0, "torque-free run");
        let dynamics = AttitudeDynamics {
            inertia: config.inertia,
            torque: TorqueFree,
        };
        Some(propagate(
            &dynamics,
            &config.initial,
            &config.output_times_s,
            &config.settings,
            &free_part,
        )?)
    } else {
        None
    };
    let eddy = if run_eddy {
        eddy_part.report(0.0, "eddy-current run");
        let t_end = config.output_times_s.last().copied().unwrap_or(0.0);
        let dynamics = AttitudeDynamics {
            inertia: config.inertia,
            torque: EddyCurrentInDipoleField {
                field: config.field.tabulated(t_end),
                eddy: config.eddy,
            },
        };
        Some(
            propagate(
                &dynamics,
                &config.initial,
                &config.output_times_s,
                &config.settings,
                &eddy_part,
            )
            .map_err(|e| match e {
                RigidBodyError::NoFirstStep { message, .. } => RigidBodyError::NoFirstStep {
                    torque: TorqueSelection::Eddy,
                    message,
                },
                other => other,
            })?,
        )
    } else {
        None
    };
    let rows = config
        .output_times_s
        .iter()
        .enumerate()
        .map(|(k, &t_s)| {
            let f = free.as_ref().map(|tr| tr.samples[k]);
            let e = eddy.as_ref().map(|tr| tr.samples[k]);
            let diff = match (&f, &e) {
                (Some(f), Some(e)) => Some(SampleDifference::between(e, f)),
                _ => None,
            };
            SimulationRow {
                t_s,
                free: f,
                eddy: e,
                diff,
            }
        })
        .collect();
    Ok(SimulationResult {
        rows,
        free_stats: free.map(|t| t.stats),
        eddy_stats: eddy.map(|t| t.stats),
    })
}

/// Output times 0, Δ, 2Δ, … up to and including `duration_s` (the last time is
/// `duration_s` itself even when it is not a multiple of Δ).
pub fn output_grid_s(duration_s: f64, step_s: f64) -> Result<Vec<f64>, RigidBodyError> {
    if !(duration_s.is_finite() && duration_s > 0.0) {
        return Err(RigidBodyError::InvalidOutputTimes(format!(
            "duration {duration_s} s must be positive"
        )));
    }
    if !(step_s.is_finite() && step_s > 0.0) {
        return Err(RigidBodyError::InvalidOutputTimes(format!(
            "output step {step_s} s must be positive"
        )));
    }
    let n = (duration_s / step_s * (1.0 + 1e-12)).floor();
    if n > 1e6 {
        return Err(RigidBodyError::InvalidOutputTimes(format!(
            "{n} output times is more than 10⁶"
        )));
    }
    let n = n as usize;
    let mut t: Vec<f64> = (0..=n).map(|k| k as f64 * step_s).collect();
    if let Some(last) = t.last_mut()
        && (duration_s - *last).abs() <= 1e-9 * duration_s
    {
        *last = duration_s;
    }
    if t.last().is_some_and(|&l| l < duration_s) {
        t.push(duration_s);
    }
    Ok(t)
}
