//! Per-orbit analytic propagation of the spin axis (α, δ) and spin rate W — seed 001
//! §3.1–3.2 (eqs. 48–60) and the daily algorithm of §3.7.1, with ERRATA 10, 13, 14.
//!
//! # Running one day (what the engine calls)
//!
//! ```no_run
//! use spinaxis::physics::orbit::KeplerElements;
//! use spinaxis::physics::spin_analytic::{propagate, SpinState};
//! use spinaxis::physics::time::Epoch;
//! use spinaxis::physics::torques::{aerodynamic::AerodynamicTorque, TorqueSum};
//! use nalgebra::Vector3;
//!
//! # fn main() -> Result<(), spinaxis::physics::spin_analytic::SpinError> {
//! let torques = TorqueSum::new().with(AerodynamicTorque::seed001_as_published(
//!     Vector3::new(0.0, 0.0, 0.1), 1.42e-10, 2.2)); // model, satellite frame
//! let spin = SpinState { alpha_rad: 234.1f64.to_radians(), delta_rad: 77.3f64.to_radians(),
//!                        spin_rate_rad_s: 90.81 * std::f64::consts::TAU / 60.0 };
//! let elements = KeplerElements { a_m: 7_139_606.13, e: 0.00453, i_rad: 24.96f64.to_radians(),
//!     raan_rad: 27.85f64.to_radians(), argp_rad: 299.48f64.to_radians(), mean_anomaly_rad: 0.0 };
//! let epoch = Epoch::from_gregorian_utc(1993, 7, 24, 0, 0, 0.0);   // day start, at perigee
//! let day = propagate(&torques, 13.0, spin, elements, epoch, 86_400.0, false)?; // I_z of SCD1
//! // day.spin: α, δ, W 24 h later; day.elements: Ω, ω drifted by J2; day.epoch = epoch + 1 d.
//! # Ok(()) }
//! ```
//! `propagate` splits the duration into full orbital periods T = 2π√(a³/μ) (14 for one
//! day of SCD1/SCD2) and the remainder (86400 − 14T ≈ 2347 s). For each segment it
//! freezes the orbit and environment at the segment's start ([`TorqueModel::for_orbit`]),
//! advances the spin state with the first-order analytic solution below, and advances the
//! elements by J2 ([`KeplerElements::propagated_j2`]: Ω, ω and M drift; a, e, I fixed).
//! The recursion is α_n = α_(n−1) + η_α,n·T (likewise δ, W) — the report's steps
//! (80)–(88) add α_i again at every orbit, which is a slip (ERRATA 14). Pass
//! `keep_steps = true` to get one [`OrbitStep`] per segment (for plots and diagnostics).
//! [`propagate_day`] is the one-day shorthand (86 400 s, no steps).
//!
//! # The per-orbit solution
//!
//! Equations of motion of a spinner under an orbit-mean torque N̄ = (N_x, N_y, N_z) in the
//! satellite frame (î, ĵ, k̂) of seed 001 eq. (3):
//!
//! ```text
//! dW/dt = N_z / I_z                         (48), (52)
//! dα/dt = N_x / (I_z W cos δ)               (53)
//! dδ/dt = N_y / (I_z W)                     (54)
//! ```
//! (eqs. 49–50 of the report swap N_x and N_y; 53–54 are right for the frame of eq. 3 —
//! ERRATA 10, proved by `rates_follow_from_angular_momentum_kinematics`.)
//! First-order successive approximation over one segment of length t (eqs. 55–59):
//! α = α₀ + η_α t, δ = δ₀ + η_δ t with η_α, η_δ the right-hand sides at the segment start
//! (eqs. 57–58 for the aerodynamic torque), and
//! W = W₀ + (1/I_z) ∫₀ᵗ N_z(α₀ + η_α s, δ₀ + η_δ s) ds.
//! Eq. (60), the report's closed form of that integral, is not its integral and divides by
//! η (ERRATA 13). Here the integral is done by 2-point Gauss–Legendre quadrature of the
//! model's own N_z along the linear path: exact for any torque that is a cubic in s, and
//! for the trigonometric aerodynamic torque accurate to O((ηt)⁴) relative (η t < 10⁻³ rad
//! per orbit here, so ~10⁻¹²), with no division by η; for the aerodynamic torque it is
//! checked against the exact closed form
//! [`crate::physics::torques::aerodynamic::spin_rate_change_closed_form_rad_s`].
//! With the static margin along the spin axis ΔW ≡ 0.

use crate::physics::frames::wrap_two_pi;
use crate::physics::orbit::{KeplerElements, OrbitError};
use crate::physics::time::{Epoch, SECONDS_PER_DAY};
use crate::physics::torques::{OrbitTorque, TorqueError, TorqueModel};
use nalgebra::Vector3;
use thiserror::Error;

pub use crate::physics::torques::SpinState;

/// Errors of the analytic propagator.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SpinError {
    /// A torque model failed.
    #[error("torque: {0}")]
    Torque(#[from] TorqueError),
    /// The orbital elements are unusable.
    #[error("orbit: {0}")]
    Orbit(#[from] OrbitError),
    /// The moment of inertia about the spin axis is not positive and finite.
    #[error("invalid spin-axis moment of inertia {i_z_kg_m2} kg·m²")]
    InvalidInertia {
        /// I_z (kg·m²).
        i_z_kg_m2: f64,
    },
    /// The duration is negative or not finite.
    #[error("invalid propagation duration {duration_s} s")]
    InvalidDuration {
        /// Requested duration (s).
        duration_s: f64,
    },
}

/// Time derivatives of the spin state (eqs. 48, 53, 54 with ERRATA 10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpinRates {
    /// dα/dt (rad/s).
    pub alpha_rad_s: f64,
    /// dδ/dt (rad/s).
    pub delta_rad_s: f64,
    /// dW/dt (rad/s²).
    pub spin_rate_rad_s2: f64,
}

/// dα/dt = N_x/(I_z W cos δ), dδ/dt = N_y/(I_z W), dW/dt = N_z/I_z for a torque
/// `torque_sat_n_m` (N·m) in the satellite frame of seed 001 eq. (3) — eqs. (48), (53),
/// (54); ERRATA 10.
pub fn spin_rates(torque_sat_n_m: &Vector3<f64>, spin: &SpinState, i_z_kg_m2: f64) -> SpinRates {
    let h = i_z_kg_m2 * spin.spin_rate_rad_s;
    SpinRates {
        alpha_rad_s: torque_sat_n_m.x / (h * spin.delta_rad.cos()),
        delta_rad_s: torque_sat_n_m.y / h,
        spin_rate_rad_s2: torque_sat_n_m.z / i_z_kg_m2,
    }
}

/// One segment (a full orbit or the day's remainder) of the analytic propagation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitStep {
    /// Epoch at the segment start.
    pub epoch: Epoch,
    /// Segment length (s).
    pub duration_s: f64,
    /// Orbital elements at the segment start (frozen over the segment).
    pub elements: KeplerElements,
    /// Spin state at the segment start.
    pub start: SpinState,
    /// Spin state at the segment end.
    pub end: SpinState,
    /// Orbit-mean torque at the segment start (N·m, satellite frame).
    pub torque_sat_n_m: Vector3<f64>,
    /// η_α (rad/s), eq. (57) generalised: dα/dt at the segment start.
    pub eta_alpha_rad_s: f64,
    /// η_δ (rad/s), eq. (58) generalised: dδ/dt at the segment start.
    pub eta_delta_rad_s: f64,
}

/// Result of [`propagate`].
#[derive(Debug, Clone, PartialEq)]
pub struct Propagation {
    /// Spin state at the end.
    pub spin: SpinState,
    /// Orbital elements at the end (J2 secular drift applied).
    pub elements: KeplerElements,
    /// Epoch at the end.
    pub epoch: Epoch,
    /// The segments, when requested (empty otherwise).
    pub steps: Vec<OrbitStep>,
}

/// Gauss–Legendre 2-point nodes on [0, 1] and their (equal) weight ½.
const GL2_NODES: [f64; 2] = [0.5 - 0.288_675_134_594_812_9, 0.5 + 0.288_675_134_594_812_9];

/// Advances the spin state over one segment of `dt_s` seconds with the orbit frozen in
/// `orbit_torque` (first-order solution, eqs. 55–59 with the corrected ΔW; see the
/// module docs). Returns (end state, torque at start, η_α, η_δ).
pub fn advance_segment(
    orbit_torque: &dyn OrbitTorque,
    i_z_kg_m2: f64,
    spin: &SpinState,
    dt_s: f64,
) -> Result<(SpinState, Vector3<f64>, f64, f64), SpinError> {
    spin.validate()?;
    let n0 = orbit_torque.mean_torque_sat_n_m(spin);
    let r = spin_rates(&n0, spin, i_z_kg_m2);
    let at = |s: f64| SpinState {
        alpha_rad: spin.alpha_rad + r.alpha_rad_s * s,
        delta_rad: spin.delta_rad + r.delta_rad_s * s,
        spin_rate_rad_s: spin.spin_rate_rad_s,
    };
    let integral_nz: f64 = GL2_NODES
        .iter()
        .map(|&x| 0.5 * dt_s * orbit_torque.mean_torque_sat_n_m(&at(x * dt_s)).z)
        .sum();
    let end_axis = at(dt_s);
    let end = SpinState {
        alpha_rad: wrap_two_pi(end_axis.alpha_rad),
        delta_rad: end_axis.delta_rad,
        spin_rate_rad_s: spin.spin_rate_rad_s + integral_nz / i_z_kg_m2,
    };
    Ok((end, n0, r.alpha_rad_s, r.delta_rad_s))
}

/// Propagates the spin state and the orbit over `duration_s` (≥ 0) from `epoch`:
/// full orbital periods, then the remainder, recomputing the torque coefficients at
/// every segment start and drifting Ω, ω (and M) by J2 (seed 001 §3.7.1 steps 1–9 with
/// ERRATA 14). `i_z_kg_m2` is the moment of inertia about the spin axis. The elements are
/// taken to start the first segment (the report assumes each day starts at perigee,
/// i.e. mean anomaly 0; the orbit-mean torques of the closed forms do not depend on it).
pub fn propagate(
    model: &dyn TorqueModel,
    i_z_kg_m2: f64,
    spin: SpinState,
    elements: KeplerElements,
    epoch: Epoch,
    duration_s: f64,
    keep_steps: bool,
) -> Result<Propagation, SpinError> {
    if !(i_z_kg_m2.is_finite() && i_z_kg_m2 > 0.0) {
        return Err(SpinError::InvalidInertia { i_z_kg_m2 });
    }
    if !(duration_s.is_finite() && duration_s >= 0.0) {
        return Err(SpinError::InvalidDuration { duration_s });
    }
    elements.validate()?;
    spin.validate()?;
    let period_s = elements.period_s();
    // Full orbits, then the remainder; a remainder below 1 ms is rounding noise.
    let full = (duration_s / period_s + 1e-12).floor() as u64;
    let remainder_s = (duration_s - full as f64 * period_s).max(0.0);
    let n_segments = full + u64::from(remainder_s > 1e-3);

    let mut state = spin;
    let mut el = elements;
    let mut t = epoch;
    let mut steps = Vec::with_capacity(if keep_steps {
        n_segments.min(1 << 16) as usize
    } else {
        0
    });
    for k in 0..n_segments {
        let dt = if k < full { period_s } else { remainder_s };
        let orbit_torque = model.for_orbit(&el, t)?;
        let (end, n0, eta_a, eta_d) =
            advance_segment(orbit_torque.as_ref(), i_z_kg_m2, &state, dt)?;
        if keep_steps {
            steps.push(OrbitStep {
                epoch: t,
                duration_s: dt,
                elements: el,
                start: state,
                end,
                torque_sat_n_m: n0,
                eta_alpha_rad_s: eta_a,
                eta_delta_rad_s: eta_d,
            });
        }
        state = end;
        el = el.propagated_j2(dt);
        t = t.plus_seconds(dt);
    }
    // The final epoch is computed from the start to avoid accumulating rounding.
    Ok(Propagation {
        spin: state,
        elements: el,
        epoch: epoch.plus_seconds(duration_s),
        steps,
    })
}

/// Convenience for the daily engine: [`propagate`] over one day ([`SECONDS_PER_DAY`];
/// seed 001 §3.7.1: 14 full orbits + the remainder) from `epoch`,
/// without per-orbit samples.
pub fn propagate_day(
    spin: &SpinState,
    elements: &KeplerElements,
    epoch: Epoch,
    model: &dyn TorqueModel,
    i_z_kg_m2: f64,
) -> Result<Propagation, SpinError> {
    propagate(
        model,
        i_z_kg_m2,
        *spin,
        *elements,
        epoch,
        SECONDS_PER_DAY,
        false,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::frames::{
        dcm_sat_from_equatorial, ra_dec_from_vector, unit_vector_from_ra_dec,
    };
    use crate::physics::torques::ConstantTorque;
    use crate::physics::torques::aerodynamic::{
        AerodynamicTorque, spin_rate_change_closed_form_rad_s,
    };

    use crate::physics::orbit::scd1_table01_elements as scd1;

    #[test]
    fn rates_follow_from_angular_momentum_kinematics() {
        // ERRATA 10. H = I_z W k̂; a torque N (satellite frame) changes H by R₁ᵀN dt in
        // the equatorial frame. Recover α, δ, W of H + dH and compare the finite
        // differences with eqs. (48), (53), (54).
        let spin = SpinState {
            alpha_rad: 4.1,
            delta_rad: 1.1,
            spin_rate_rad_s: 9.5,
        };
        let i_z = 9.56;
        let n_sat = Vector3::new(2e-6, -3e-6, 1e-6);
        let dt = 1.0;
        let h =
            i_z * spin.spin_rate_rad_s * unit_vector_from_ra_dec(spin.alpha_rad, spin.delta_rad);
        let h2 =
            h + dcm_sat_from_equatorial(spin.alpha_rad, spin.delta_rad).transpose() * n_sat * dt;
        let (a2, d2) = ra_dec_from_vector(&h2);
        let w2 = h2.norm() / i_z;
        let r = spin_rates(&n_sat, &spin, i_z);
        let rel = |fd: f64, an: f64| ((fd - an) / an).abs();
        assert!(rel((a2 - spin.alpha_rad) / dt, r.alpha_rad_s) < 1e-6);
        assert!(rel((d2 - spin.delta_rad) / dt, r.delta_rad_s) < 1e-6);
        assert!(rel((w2 - spin.spin_rate_rad_s) / dt, r.spin_rate_rad_s2) < 1e-6);
        // The printed eqs. (49)–(50) (N_x ↔ N_y) would be far off.
        assert!(
            rel(
                (a2 - spin.alpha_rad) / dt,
                n_sat.y / (i_z * spin.spin_rate_rad_s * spin.delta_rad.cos())
            ) > 0.1
        );
    }

    #[test]
    fn one_day_is_fourteen_orbits_plus_remainder_and_zero_torque_changes_nothing() {
        let spin = SpinState {
            alpha_rad: 4.0,
            delta_rad: 1.3,
            spin_rate_rad_s: 9.5,
        };
        let epoch = Epoch::from_gregorian_utc(1993, 7, 24, 0, 0, 0.0);
        let p = propagate(
            &crate::physics::torques::TorqueSum::new(),
            9.56,
            spin,
            scd1(),
            epoch,
            86_400.0,
            true,
        )
        .unwrap();
        assert_eq!(p.steps.len(), 15);
        let rem = p.steps[14].duration_s;
        assert!(
            (rem - (86_400.0 - 14.0 * scd1().period_s())).abs() < 1e-6
                && (2300.0..2400.0).contains(&rem),
            "{rem}"
        );
        assert_eq!(p.spin, spin);
        // J2: Ω ≈ −6.1°/day, ω ≈ +10.4°/day (ERRATA "facts", to the one decimal given;
        // ω's rounding and its slower-converging secular rate take 0.15°).
        const J2_RAAN_RATE_TOL_DEG: f64 = 0.1;
        const J2_ARGP_RATE_TOL_DEG: f64 = 0.15;
        // The day's steps sum to 86 400 s up to rounding of the orbit periods (s).
        const DAY_SUM_TOL_S: f64 = 1e-4;
        let d_raan = (p.elements.raan_rad - scd1().raan_rad).to_degrees();
        let d_argp = (p.elements.argp_rad - scd1().argp_rad).to_degrees();
        assert!((d_raan + 6.1).abs() < J2_RAAN_RATE_TOL_DEG, "{d_raan}");
        assert!(
            ((d_argp + 360.0) % 360.0 - 10.4).abs() < J2_ARGP_RATE_TOL_DEG,
            "{d_argp}"
        );
        assert!((p.epoch.seconds_since(epoch) - SECONDS_PER_DAY).abs() < DAY_SUM_TOL_S);
    }

    #[test]
    fn recursion_accumulates_increments_not_initial_values() {
        // ERRATA 14: with a constant torque along ĵ, δ grows by η_δ T per orbit; after one
        // day δ − δ₀ = Σ η_δ,n T_n (≈ N_y/(I_z W)·86400), not 14·δ₀ + ….
        let spin = SpinState {
            alpha_rad: 4.0,
            delta_rad: 1.0,
            spin_rate_rad_s: 9.5,
        };
        let torque = ConstantTorque {
            torque_sat_n_m: Vector3::new(0.0, 1e-6, 0.0),
        };
        let epoch = Epoch::from_gregorian_utc(1993, 7, 24, 0, 0, 0.0);
        let p = propagate(&torque, 9.56, spin, scd1(), epoch, 86_400.0, true).unwrap();
        let expected = 1e-6 / (9.56 * 9.5) * 86_400.0;
        let got = p.spin.delta_rad - spin.delta_rad;
        assert!((got / expected - 1.0).abs() < 1e-9, "{got} vs {expected}");
        for w in p.steps.windows(2) {
            assert_eq!(w[0].end, w[1].start);
        }
        // A constant N_z changes W linearly.
        let torque = ConstantTorque {
            torque_sat_n_m: Vector3::new(0.0, 0.0, -1e-5),
        };
        let p = propagate(&torque, 9.56, spin, scd1(), epoch, 86_400.0, false).unwrap();
        assert!((p.spin.spin_rate_rad_s - (9.5 - 1e-5 / 9.56 * 86_400.0)).abs() < 1e-12);
    }

    #[test]
    fn quadrature_spin_rate_matches_closed_form_with_transverse_margin() {
        // ERRATA 13: with me_x, me_y ≠ 0 the W of the propagator equals the exact closed
        // form of the integral of eq. (52) (no division by η).
        let me = Vector3::new(0.03, -0.02, 0.1);
        let model = AerodynamicTorque::seed001_as_published(me, 1.42e-10, 2.2);
        let spin = SpinState {
            alpha_rad: 234.1_f64.to_radians(),
            delta_rad: 77.3_f64.to_radians(),
            spin_rate_rad_s: 9.5,
        };
        let epoch = Epoch::from_gregorian_utc(1993, 7, 24, 0, 0, 0.0);
        let el = scd1();
        let ot = model.for_orbit(&el, epoch).unwrap();
        let t = el.period_s();
        let (end, _, ea, ed) = advance_segment(ot.as_ref(), 9.56, &spin, t).unwrap();
        let g = model.mean_drag_eq_n(&el, epoch).unwrap();
        let dw = spin_rate_change_closed_form_rad_s(
            &g,
            &me,
            spin.alpha_rad,
            spin.delta_rad,
            ea,
            ed,
            t,
            9.56,
        );
        assert!(dw.abs() > 1e-9, "the test needs a non-zero ΔW: {dw}");
        assert!(
            ((end.spin_rate_rad_s - spin.spin_rate_rad_s) / dw - 1.0).abs() < 1e-9,
            "{} vs {dw}",
            end.spin_rate_rad_s - spin.spin_rate_rad_s
        );
    }

    #[test]
    fn eta_coefficients_equal_eqs_57_and_corrected_58() {
        // With eq. (42) as printed, the generic η_α = N_x/(I_z W cos δ), η_δ = N_y/(I_z W)
        // must equal seed 001 eq. (57) and eq. (58) with its missing "+" restored
        // (ERRATA 13): a check of the frame assignment of ERRATA 10 too.
        use crate::physics::torques::aerodynamic::mean_drag_constant_k_n;
        let me = Vector3::new(0.03, -0.02, 0.1);
        let model = AerodynamicTorque::seed001_as_published(me, 1.42e-10, 2.2);
        let el = KeplerElements {
            raan_rad: 1.3,
            argp_rad: 0.4,
            ..scd1()
        };
        let epoch = Epoch::from_gregorian_utc(1993, 7, 24, 0, 0, 0.0);
        let (a, d, w, i_z) = (234.1_f64.to_radians(), 77.3_f64.to_radians(), 9.5, 13.0);
        let spin = SpinState {
            alpha_rad: a,
            delta_rad: d,
            spin_rate_rad_s: w,
        };
        let ot = model.for_orbit(&el, epoch).unwrap();
        let (_, _, eta_a, eta_d) = advance_segment(ot.as_ref(), i_z, &spin, 1.0).unwrap();
        let k = mean_drag_constant_k_n(&el, 1.42e-10, 1.0, 2.2);
        let (sd, cd) = d.sin_cos();
        let (si, ci) = el.i_rad.sin_cos();
        let (s_oa, c_oa) = (el.raan_rad - a).sin_cos();
        let f = k * el.argp_rad.cos();
        let eq57 = f / (i_z * w * cd)
            * ((cd * c_oa - ci * cd * s_oa + si * sd) * me.y
                - (-sd * c_oa + ci * sd * s_oa + si * cd) * me.z);
        let eq58 = f / (i_z * w)
            * ((ci * c_oa + s_oa) * me.z - (cd * c_oa - ci * cd * s_oa + si * sd) * me.x);
        assert!((eta_a / eq57 - 1.0).abs() < 1e-12, "{eta_a} vs {eq57}");
        assert!((eta_d / eq58 - 1.0).abs() < 1e-12, "{eta_d} vs {eq58}");
    }

    #[test]
    fn summed_models_superpose_in_the_propagator() {
        // A further torque model plugs in through TorqueSum without touching the
        // propagator: the first-segment η of the sum is the sum of the η's.
        use crate::physics::torques::TorqueSum;
        let me = Vector3::new(0.0, 0.0, 0.1);
        let aero = AerodynamicTorque::seed001_as_published(me, 1.42e-10, 2.2);
        let extra = ConstantTorque {
            torque_sat_n_m: Vector3::new(-3e-7, 5e-7, -1e-8),
        };
        let spin = SpinState {
            alpha_rad: 4.0,
            delta_rad: 1.3,
            spin_rate_rad_s: 9.5,
        };
        let epoch = Epoch::from_gregorian_utc(1993, 7, 24, 0, 0, 0.0);
        let eta = |m: &dyn TorqueModel| {
            let p = propagate(m, 13.0, spin, scd1(), epoch, 86_400.0, true).unwrap();
            (
                p.steps[0].eta_alpha_rad_s,
                p.steps[0].eta_delta_rad_s,
                p.steps.len(),
            )
        };
        let sum = TorqueSum::new().with(aero).with(extra);
        let (a1, d1, _) = eta(&aero);
        let (a2, d2, _) = eta(&extra);
        let (a, d, n) = eta(&sum);
        assert_eq!(n, 15);
        assert!((a - (a1 + a2)).abs() < 1e-12 * a.abs() && (d - (d1 + d2)).abs() < 1e-12 * d.abs());
    }

    #[test]
    fn rejects_bad_inputs() {
        let spin = SpinState {
            alpha_rad: 4.0,
            delta_rad: 1.0,
            spin_rate_rad_s: 9.5,
        };
        let epoch = Epoch::from_gregorian_utc(1993, 7, 24, 0, 0, 0.0);
        let m = crate::physics::torques::TorqueSum::new();
        assert!(matches!(
            propagate(&m, 0.0, spin, scd1(), epoch, 1.0, false),
            Err(SpinError::InvalidInertia { .. })
        ));
        assert!(matches!(
            propagate(&m, 1.0, spin, scd1(), epoch, -1.0, false),
            Err(SpinError::InvalidDuration { .. })
        ));
        let bad = SpinState {
            spin_rate_rad_s: -1.0,
            ..spin
        };
        assert!(matches!(
            propagate(&m, 1.0, bad, scd1(), epoch, 1.0, false),
            Err(SpinError::Torque(_))
        ));
        let p = propagate(&m, 1.0, spin, scd1(), epoch, 0.0, true).unwrap();
        assert!(p.steps.is_empty() && p.spin == spin);
    }
}
