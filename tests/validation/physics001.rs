//! Validation of the physics core against seed 001 (Motta, Kuga & Zanardi, INPE 2011)
//! and against independent numerical computations.
//!
//! - `val_sun_against_appendix_b`: our Sun vs seed 001 Appendix B (Tables B1, B2);
//! - `val_sun_aspect_of_scd2_recorded_axis_against_table2`: θ' of Table 2's axis with our
//!   Sun vs Table 2's θ';
//! - `val_mean_drag_closed_form_against_numerical_orbit_average`: ERRATA 12;
//! - `val_analytic_solution_against_numerical_integration`: eqs. (55)–(60) (corrected)
//!   vs RK4 integration of the averaged equations (52)–(54);
//! - `val_as_published_eq42_reproduces_table3_and_table5_right_ascension_increments`:
//!   ERRATA 16 (eq. 42 as printed with an effective ρS reproduces the report);
//! - `val_table4_sun_aspect_difference_is_recorded_axis_minus_model`: ERRATA 18 (Table 4's
//!   Δθ' is θ' of the recorded axis minus the model's, not θ'_INPE − θ');
//! - `val_table6_sun_aspect_difference_is_recorded_minus_model_as_captioned`: Table 6's Δθ'
//!   is θ'_INPE − θ' as its caption says.

use nalgebra::Vector3;
use spinaxis::physics::frames::wrap_pi;
use spinaxis::physics::geometry::{sun_aspect_angle_at_rad, sun_aspect_angle_rad};
use spinaxis::physics::orbit::KeplerElements;
use spinaxis::physics::spin_analytic::{SpinState, propagate, spin_rates};
use spinaxis::physics::sun::sun_position;
use spinaxis::physics::time::Epoch;
use spinaxis::physics::torques::TorqueModel;
use spinaxis::physics::torques::aerodynamic::{
    AerodynamicTorque, DragDensity, MeanDragForm, perigee_velocity_direction_eq,
};
use spinaxis::units::rad_s_from_rpm;
use std::collections::HashMap;

const APPENDIX_B: &str = include_str!("../../data/validation/seed001_appendix_b.csv");

fn parse_date(s: &str) -> (i32, u32, u32) {
    let mut it = s.split('-');
    let y = it.next().and_then(|x| x.parse().ok()).expect("year");
    let m = it.next().and_then(|x| x.parse().ok()).expect("month");
    let d = it.next().and_then(|x| x.parse().ok()).expect("day");
    (y, m, d)
}

/// 0 h UTC of the day after `date` — where Appendix B's row for `date` sits (ERRATA 17).
fn next_midnight(date: (i32, u32, u32)) -> Epoch {
    Epoch::from_gregorian_utc(date.0, date.1, date.2, 0, 0, 0.0).plus_seconds(86_400.0)
}

/// Seed 000 Table 01 reference orbit of `name` (SCD1 1993-08-31, SCD2 2002-03-12), M = 0:
/// the bundled satellite's reference elements, the project's one transcription of the
/// table (data/SOURCES.md).
fn table01_elements(name: &str) -> KeplerElements {
    spinaxis::bundled::satellite(name)
        .expect("bundled satellite")
        .reference_elements
        .to_kepler()
}

fn scd1_elements() -> KeplerElements {
    table01_elements("SCD1")
}

fn scd2_elements() -> KeplerElements {
    table01_elements("SCD2")
}

#[test]
fn val_sun_against_appendix_b() {
    // Source: seed 001 Appendix B, Tables B1 (SCD1, 1993-07-24..08-31) and B2 (SCD2,
    // 2002-02-01..03-12), data/validation/seed001_appendix_b.csv. Each row is the Sun at
    // ~24 h UT of its date (ERRATA 17), so we evaluate at 0 h UTC of the next day.
    // Tolerance: 0.03° in α, 0.02° in δ = the Almanac low-precision formula's stated
    // 0.01° (×1.1 for α, which is measured along the equator) + the table's 0.01°
    // rounding (±0.005°) + the unstated exact tabulation time (the Sun moves 0.04°/h).
    const SUN_ALPHA_TOL_DEG: f64 = 0.03;
    const SUN_DELTA_TOL_DEG: f64 = 0.02;
    // The 2002-02-16 typo (−12.00° for ≈ −12.12°) must stand out by more than this.
    const TYPO_MIN_GAP_DEG: f64 = 0.1;
    // A day of solar motion in α (≈ 1°), which evaluating at the stated date would show.
    const ONE_DAY_MIN_ALPHA_GAP_DEG: f64 = 0.9;
    let mut rows = 0;
    let (mut max_da, mut max_dd) = (0.0_f64, 0.0_f64);
    let mut max_da_same_day = 0.0_f64;
    for line in APPENDIX_B.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 5, "{line}");
        let date = parse_date(f[1]);
        let ra_deg: f64 = f[2].parse().expect("ra");
        let dec_deg: f64 = f[3].parse().expect("dec");
        let typo = f[4] == "true";
        let s = sun_position(next_midnight(date));
        let da = wrap_pi((s.ra_rad.to_degrees() - ra_deg).to_radians()).to_degrees();
        let dd = s.dec_rad.to_degrees() - dec_deg;
        assert!(da.abs() < SUN_ALPHA_TOL_DEG, "{line}: Δα = {da}°");
        if typo {
            // ERRATA 17: B2 2002-02-16 prints −12.00°; the Sun was at ≈ −12.12°.
            assert!(
                (s.dec_rad.to_degrees() + 12.12).abs() < SUN_DELTA_TOL_DEG,
                "{line}: δ = {}",
                s.dec_rad.to_degrees()
            );
            assert!(dd.abs() > TYPO_MIN_GAP_DEG, "the typo should show: {dd}");
        } else {
            assert!(dd.abs() < SUN_DELTA_TOL_DEG, "{line}: Δδ = {dd}°");
            max_dd = max_dd.max(dd.abs());
        }
        max_da = max_da.max(da.abs());
        // At 0 h of the stated date the table would be a day (≈ 1° in α) off.
        let s0 = sun_position(Epoch::from_gregorian_utc(date.0, date.1, date.2, 0, 0, 0.0));
        max_da_same_day =
            max_da_same_day.max(wrap_pi(s0.ra_rad - ra_deg.to_radians()).to_degrees().abs());
        rows += 1;
    }
    assert_eq!(rows, 79, "39 rows in B1 + 40 in B2");
    assert!(
        max_da_same_day > ONE_DAY_MIN_ALPHA_GAP_DEG,
        "the one-day offset is real: {max_da_same_day}"
    );
    println!(
        "Sun vs Appendix B (79 rows, next-day 0 h UTC): max |Δα| = {max_da:.4}°, max |Δδ| = {max_dd:.4}° (2002-02-16 typo excluded); at the stated day's 0 h max |Δα| = {max_da_same_day:.3}°"
    );
}

/// Seed 001 Table 2 (SCD2, CCS/INPE records): date, α (deg), δ (deg), θ' (deg).
const TABLE2: [(u32, u32, f64, f64, f64); 40] = [
    (2, 1, 281.72, 62.74, 83.9311),
    (2, 2, 281.53, 62.9499, 84.1472),
    (2, 3, 281.38, 63.2019, 84.3397),
    (2, 4, 281.28, 63.4429, 84.5228),
    (2, 5, 280.05, 63.39, 84.8004),
    (2, 6, 280.06, 63.4747, 84.8429),
    (2, 7, 280.09, 63.5517, 84.8752),
    (2, 8, 280.13, 63.6142, 84.8847),
    (2, 9, 280.18, 63.678, 84.8778),
    (2, 10, 280.25, 63.7348, 84.8806),
    (2, 11, 280.31, 63.7863, 84.8683),
    (2, 12, 278.71, 63.47, 85.2011),
    (2, 13, 278.73, 63.5146, 85.1854),
    (2, 14, 278.74, 63.4636, 85.1569),
    (2, 15, 278.74, 63.409, 85.1537),
    (2, 16, 278.72, 63.357, 85.0362),
    (2, 17, 278.68, 63.316, 85.1465),
    (2, 18, 278.63, 63.2964, 85.1678),
    (2, 19, 278.57, 63.2926, 85.1732),
    (2, 20, 278.5, 63.3014, 85.2182),
    (2, 21, 278.42, 63.317, 85.2437),
    (2, 22, 278.33, 63.3421, 85.2939),
    (2, 23, 278.23, 63.359, 85.3446),
    (2, 24, 276.6, 61.22, 85.0065),
    (2, 25, 276.42, 61.1443, 85.0664),
    (2, 26, 276.2, 60.9304, 85.125),
    (2, 27, 275.94, 60.7028, 85.2245),
    (2, 28, 275.64, 60.4678, 85.3469),
    (3, 1, 273.75, 59.4002, 85.8989),
    (3, 2, 273.39, 59.1207, 86.0924),
    (3, 3, 272.97, 58.8507, 86.3097),
    (3, 4, 272.52, 58.573, 86.574),
    (3, 5, 271.63, 58.25, 87.0599),
    (3, 6, 271.14, 57.995, 87.3923),
    (3, 7, 270.63, 57.7446, 87.7339),
    (3, 8, 270.07, 57.5159, 88.1348),
    (3, 9, 269.49, 57.3094, 88.5385),
    (3, 10, 268.87, 57.1157, 89.0128),
    (3, 11, 268.24, 56.9538, 89.4883),
    (3, 12, 267.84, 56.7966, 89.8643),
];

#[test]
fn val_sun_aspect_of_scd2_recorded_axis_against_table2() {
    // Source: seed 001 Table 2 (α, δ, θ' columns, all 40 rows). θ' of the recorded axis
    // with our Sun at 0 h UTC of the next day (the epoch of Appendix B's Sun that the
    // report used, ERRATA 17). Tolerance: max 0.12°, RMS 0.05°. The residual comes from
    // (a) Table 2's δ differing from the δ the report computed with (two-decimal values,
    // up to 0.129° apart, ERRATA 17) and (b) B2's −12.00° typo on 2002-02-16 (the largest
    // residual, ≈ 0.10°). A day's offset in the Sun would give an RMS of ≈ 0.085°.
    const SUN_ASPECT_MAX_TOL_DEG: f64 = 0.12;
    const SUN_ASPECT_RMS_TOL_DEG: f64 = 0.05;
    let mut max_err = 0.0_f64;
    let mut sum_sq = 0.0;
    let mut sum_sq_same_day = 0.0;
    for &(m, d, a, dec, theta_rec) in &TABLE2 {
        let th = sun_aspect_angle_at_rad(
            a.to_radians(),
            dec.to_radians(),
            next_midnight((2002, m, d)),
        )
        .to_degrees();
        let err = th - theta_rec;
        assert!(
            err.abs() < SUN_ASPECT_MAX_TOL_DEG,
            "2002-{m:02}-{d:02}: θ' = {th:.4}° vs Table 2 {theta_rec}° (Δ = {err:.4}°)"
        );
        max_err = max_err.max(err.abs());
        sum_sq += err * err;
        let th0 = sun_aspect_angle_at_rad(
            a.to_radians(),
            dec.to_radians(),
            Epoch::from_gregorian_utc(2002, m, d, 0, 0, 0.0),
        );
        sum_sq_same_day += (th0.to_degrees() - theta_rec).powi(2);
    }
    let rms = (sum_sq / 40.0_f64).sqrt();
    let rms_same_day = (sum_sq_same_day / 40.0_f64).sqrt();
    assert!(rms < SUN_ASPECT_RMS_TOL_DEG, "RMS {rms}");
    assert!(
        rms_same_day > rms,
        "next-day Sun fits better: {rms_same_day} vs {rms}"
    );
    println!(
        "θ' of Table 2's axis vs Table 2: max |Δ| = {max_err:.4}°, RMS = {rms:.4}° (Sun at 0 h of the stated day: RMS {rms_same_day:.4}°)"
    );
}

#[test]
fn val_mean_drag_closed_form_against_numerical_orbit_average() {
    // ERRATA 12. Average the instantaneous drag −½ρSC_D|V|V over one orbit numerically
    // (1440 points uniform in time, constant density) for the SCD1 and SCD2 reference
    // orbits (seed 000 Table 01), and compare in the satellite frame of the Table 1/2
    // first-day axes with (a) the corrected D̄ = K Q̂ and (b) eq. (42) as printed.
    // Tolerance for (a): 1e-3 relative (the closed form is first order in e; the
    // O(e²) remainder is ≈ 1e-5). (b) must be off by more than 30 %.
    const CORRECTED_REL_TOL: f64 = 1e-3;
    const PRINTED_MIN_REL_ERROR: f64 = 0.3;
    const ANTI_PARALLEL_MIN_COSINE: f64 = 0.999_999;
    let cases = [
        (
            "SCD1",
            scd1_elements(),
            234.1_f64,
            77.3_f64,
            Epoch::from_gregorian_utc(1993, 7, 24, 0, 0, 0.0),
        ),
        (
            "SCD2",
            scd2_elements(),
            281.72,
            62.74,
            Epoch::from_gregorian_utc(2002, 2, 1, 0, 0, 0.0),
        ),
    ];
    for (name, el, a_deg, d_deg, epoch) in cases {
        let model = |form| AerodynamicTorque {
            static_margin_sat_m: Vector3::new(0.0, 0.0, 0.1),
            area_m2: 1.5,
            drag_coefficient: 2.2,
            density: DragDensity::Constant { rho_kg_m3: 3e-14 },
            mean_form: form,
        };
        let spin = SpinState {
            alpha_rad: a_deg.to_radians(),
            delta_rad: d_deg.to_radians(),
            spin_rate_rad_s: 1.0,
        };
        let r1 = spin.dcm_sat_from_equatorial();
        let num = r1
            * model(MeanDragForm::NumericalAverage {
                samples_per_orbit: 1440,
            })
            .mean_drag_eq_n(&el, epoch)
            .unwrap();
        let corrected = r1
            * model(MeanDragForm::PerigeeVelocity)
                .mean_drag_eq_n(&el, epoch)
                .unwrap();
        let printed = r1
            * model(MeanDragForm::AsPublishedEq42)
                .mean_drag_eq_n(&el, epoch)
                .unwrap();
        let rel_c = (corrected - num).norm() / num.norm();
        let rel_p = (printed - num).norm() / num.norm();
        let angle_p = printed.angle(&num).to_degrees();
        assert!(
            rel_c < CORRECTED_REL_TOL,
            "{name}: corrected form off by {rel_c}"
        );
        assert!(
            rel_p > PRINTED_MIN_REL_ERROR,
            "{name}: printed form off by only {rel_p}"
        );
        // And the torques follow: me × D̄.
        let me = Vector3::new(0.0, 0.0, 0.1);
        assert!(
            (me.cross(&corrected) - me.cross(&num)).norm()
                < CORRECTED_REL_TOL * me.cross(&num).norm()
        );
        // The numerical mean drag points against the perigee velocity (cosine).
        assert!(
            num.normalize()
                .dot(&(r1 * perigee_velocity_direction_eq(&el)))
                < -ANTI_PARALLEL_MIN_COSINE
        );
        println!(
            "{name}: |D̄_num| = {:.4e} N; corrected K·Q̂ rel. error {rel_c:.2e}; printed eq. 42 rel. error {rel_p:.3} (direction {angle_p:.1}° off)",
            num.norm()
        );
    }
}

/// RK4 integration of the averaged equations (52)–(54), dα/dt = N_x/(I_z W cos δ),
/// dδ/dt = N_y/(I_z W), dW/dt = N_z/I_z, with the orbit-mean torque of `model` for the
/// elements returned by `elements_at(t)`.
fn rk4_averaged(
    model: &dyn TorqueModel,
    i_z: f64,
    spin0: SpinState,
    epoch: Epoch,
    duration_s: f64,
    step_s: f64,
    elements_at: &dyn Fn(f64) -> (KeplerElements, Epoch),
) -> SpinState {
    let f = |t: f64, y: [f64; 3]| -> [f64; 3] {
        let s = SpinState {
            alpha_rad: y[0],
            delta_rad: y[1],
            spin_rate_rad_s: y[2],
        };
        let (el, ep) = elements_at(t);
        let n = model
            .orbit_mean_torque_sat_n_m(&s, &el, ep)
            .expect("torque");
        let r = spin_rates(&n, &s, i_z);
        [r.alpha_rad_s, r.delta_rad_s, r.spin_rate_rad_s2]
    };
    let _ = epoch;
    let n = (duration_s / step_s).round() as usize;
    let h = duration_s / n as f64;
    let mut y = [spin0.alpha_rad, spin0.delta_rad, spin0.spin_rate_rad_s];
    let add =
        |y: [f64; 3], k: [f64; 3], c: f64| [y[0] + c * k[0], y[1] + c * k[1], y[2] + c * k[2]];
    for i in 0..n {
        let t = i as f64 * h;
        let k1 = f(t, y);
        let k2 = f(t + h / 2.0, add(y, k1, h / 2.0));
        let k3 = f(t + h / 2.0, add(y, k2, h / 2.0));
        let k4 = f(t + h, add(y, k3, h));
        for j in 0..3 {
            y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
    }
    SpinState {
        alpha_rad: y[0],
        delta_rad: y[1],
        spin_rate_rad_s: y[2],
    }
}

#[test]
fn val_analytic_solution_against_numerical_integration() {
    // The per-orbit analytic solution (eqs. 55–59 with ERRATA 10, 13, 14 fixed) vs an RK4
    // integration (60 s steps) of the averaged equations (52)–(54), over one day of SCD1
    // from Table 1's first record, with the as-published drag strength (ρS = 1.42e-10 kg/m,
    // ERRATA 16, so that the axis moves measurably) and a static margin with x/y
    // components (0.03, −0.02, 0.1) m so that W changes too.
    let me = Vector3::new(0.03, -0.02, 0.1);
    let model = AerodynamicTorque {
        mean_form: MeanDragForm::PerigeeVelocity,
        ..AerodynamicTorque::seed001_as_published(me, 1.42e-10, 2.2)
    };
    let i_z = 13.0; // SCD1, seed 000 Table 01
    let spin0 = SpinState {
        alpha_rad: 234.1_f64.to_radians(),
        delta_rad: 77.3_f64.to_radians(),
        spin_rate_rad_s: rad_s_from_rpm(90.81),
    };
    let el0 = scd1_elements();
    let epoch = Epoch::from_gregorian_utc(1993, 7, 24, 0, 0, 0.0);
    let analytic = propagate(&model, i_z, spin0, el0, epoch, 86_400.0, true).expect("propagate");

    // (a) Same orbit freezing as the analytic solution (elements at each orbit start):
    // the only difference left is the first-order truncation (the torque's dependence
    // on α, δ is held at the orbit start), of relative size ~ ½ × the axis motion per
    // orbit (4e-4 rad) ≈ 2e-4. Compared as the angle between the two predicted axes
    // relative to the axis motion over the day, and as ΔW: tolerance 5e-4.
    const FROZEN_ORBIT_REL_TOL: f64 = 5e-4;
    let starts: Vec<(f64, KeplerElements, Epoch)> = analytic
        .steps
        .iter()
        .map(|s| (s.epoch.seconds_since(epoch), s.elements, s.epoch))
        .collect();
    let frozen = |t: f64| {
        let k = starts.iter().rposition(|s| s.0 <= t + 1e-6).unwrap_or(0);
        (starts[k].1, starts[k].2)
    };
    let numeric_frozen = rk4_averaged(&model, i_z, spin0, epoch, 86_400.0, 60.0, &frozen);
    // (b) Elements drifting continuously by J2 inside each orbit: the analytic solution
    // freezes Ω, ω for a whole orbit (ω moves 0.72°/orbit), a phase lag of the torque's
    // orbit dependence. Tolerance 1e-2 (axis) and 1e-2 (ΔW).
    const DRIFTING_ORBIT_REL_TOL: f64 = 1e-2;
    // The case must change the spin rate measurably for the ΔW comparison to mean anything.
    const MIN_SPIN_RATE_CHANGE_RAD_S: f64 = 1e-4;
    let drifting = |t: f64| (el0.propagated_j2(t), epoch.plus_seconds(t));
    let numeric_drift = rk4_averaged(&model, i_z, spin0, epoch, 86_400.0, 60.0, &drifting);
    let axis = |st: &SpinState| st.spin_axis_equatorial();
    let moved = axis(&spin0).angle(&axis(&numeric_drift));
    let dw = |st: &SpinState| st.spin_rate_rad_s - spin0.spin_rate_rad_s;
    let axis_f = axis(&analytic.spin).angle(&axis(&numeric_frozen)) / moved;
    let axis_d = axis(&analytic.spin).angle(&axis(&numeric_drift)) / moved;
    let w_f = ((dw(&analytic.spin) - dw(&numeric_frozen)) / dw(&numeric_frozen)).abs();
    let w_d = ((dw(&analytic.spin) - dw(&numeric_drift)) / dw(&numeric_drift)).abs();
    let deg = |x: f64| x.to_degrees();
    println!(
        "one day SCD1 (ρS = 1.42e-10 kg/m, me = (0.03, −0.02, 0.1) m): axis moved {:.5}°, ΔW = {:.4e} rad/s; \
         analytic vs RK4 frozen-orbit: axis {:.2e} of the motion, ΔW rel {w_f:.2e}; \
         vs RK4 J2-drifting: axis {:.2e}, ΔW rel {w_d:.2e}; analytic Δα = {:.5}°, Δδ = {:.6}°",
        deg(moved),
        dw(&analytic.spin),
        axis_f,
        axis_d,
        deg(wrap_pi(analytic.spin.alpha_rad - spin0.alpha_rad)),
        deg(analytic.spin.delta_rad - spin0.delta_rad),
    );
    assert!(
        dw(&analytic.spin).abs() > MIN_SPIN_RATE_CHANGE_RAD_S,
        "the test needs a spin-rate change"
    );
    assert!(
        axis_f < FROZEN_ORBIT_REL_TOL && w_f < FROZEN_ORBIT_REL_TOL,
        "frozen-orbit: axis {axis_f}, W {w_f}"
    );
    assert!(
        axis_d < DRIFTING_ORBIT_REL_TOL && w_d < DRIFTING_ORBIT_REL_TOL,
        "drifting-orbit: axis {axis_d}, W {w_d}"
    );
}

const SCD1_RECORDS: &str = include_str!("../../data/scd1_records.csv");
const SCD2_RECORDS: &str = include_str!("../../data/scd2_records.csv");
const TABLE3: &str = include_str!("../../data/validation/table03_scd1_daily_update.csv");
const TABLE5: &str = include_str!("../../data/validation/table05_scd2_daily_update.csv");

/// (date, α deg, δ deg, W rpm or the printed column, manoeuvre flag).
type DailyRow = ((i32, u32, u32), f64, f64, f64, bool);

/// The rows of a CSV whose
/// first non-comment line is a header with `date`/`row`, `alpha_deg`, `delta_deg`, then W.
fn rows(csv: &str) -> Vec<DailyRow> {
    csv.lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let num = |i: usize| f[i].parse::<f64>().expect("number");
            (
                parse_date(f[0]),
                num(1),
                num(2),
                num(3),
                f.last() == Some(&"true"),
            )
        })
        .collect()
}

#[test]
fn val_as_published_eq42_reproduces_table3_and_table5_right_ascension_increments() {
    // ERRATA 16: seed 001's daily-update increments (Table 3 for SCD1, Table 5 for SCD2,
    // predicted day k+1 minus the record of day k) follow eq. (42) as printed with an
    // effective ρS ≈ 1.42e-10 kg/m (SCD1) and 2.33e-11 kg/m (SCD2). We propagate each
    // day from the record (Tables 1, 2) with `AerodynamicTorque::seed001_as_published`,
    // the day's Ω, ω from the seed 000 Table 01 elements by J2 (the report used the CCS's
    // daily elements, which are not published), and fit ρS by least squares to the α
    // increments (δ is left out: the report started from δ values that differ from
    // Table 2's by up to 0.129°, ERRATA 17). Tolerances: the fitted ρS within 15 % of
    // ERRATA 16's value; the relative residual below 0.3 (SCD1) / 0.45 (SCD2) — the
    // remaining scatter is the J2-derived vs real daily elements.
    const RHO_S_REL_TOL: f64 = 0.15;
    // The corrected K·Q̂ form must fit the report's increments clearly worse.
    const CORRECTED_MIN_EXTRA_RESIDUAL: f64 = 0.2;
    let cases = [
        (
            "SCD1",
            SCD1_RECORDS,
            TABLE3,
            scd1_elements(),
            (1993, 8, 31),
            13.0,
            1.42e-10,
            0.3,
        ),
        (
            "SCD2",
            SCD2_RECORDS,
            TABLE5,
            scd2_elements(),
            (2002, 3, 12),
            14.5,
            2.33e-11,
            0.45,
        ),
    ];
    for (name, records, table, reference, ref_date, i_z, rho_s_errata, max_resid) in cases {
        let rec = rows(records);
        let model_rows = rows(table);
        let ref_epoch = Epoch::from_gregorian_utc(ref_date.0, ref_date.1, ref_date.2, 0, 0, 0.0);
        let base = 1e-10;
        let as_published =
            AerodynamicTorque::seed001_as_published(Vector3::new(0.0, 0.0, 0.1), base, 2.2);
        let corrected = AerodynamicTorque {
            mean_form: MeanDragForm::PerigeeVelocity,
            ..as_published
        };
        let fit = |model: &AerodynamicTorque| {
            let (mut xx, mut xy, mut yy) = (0.0, 0.0, 0.0);
            let mut pairs = Vec::new();
            for k in 0..rec.len() - 1 {
                let (date, a, d, w, _) = rec[k];
                if rec[k + 1].4 {
                    continue; // the next day follows a manoeuvre: the report restarts there
                }
                assert_eq!(
                    model_rows[k + 1].0,
                    rec[k + 1].0,
                    "{name}: table rows aligned"
                );
                let epoch = Epoch::from_gregorian_utc(date.0, date.1, date.2, 0, 0, 0.0);
                let el = reference.propagated_j2(epoch.seconds_since(ref_epoch));
                let spin = SpinState {
                    alpha_rad: a.to_radians(),
                    delta_rad: d.to_radians(),
                    spin_rate_rad_s: rad_s_from_rpm(w),
                };
                let day =
                    spinaxis::physics::spin_analytic::propagate_day(&spin, &el, epoch, model, i_z)
                        .expect("day");
                let x = wrap_pi(day.spin.alpha_rad - spin.alpha_rad).to_degrees();
                let y = model_rows[k + 1].1 - a;
                xx += x * x;
                xy += x * y;
                yy += y * y;
                pairs.push((x, y));
            }
            let scale = xy / xx;
            let resid = pairs
                .iter()
                .map(|(x, y)| (y - scale * x).powi(2))
                .sum::<f64>()
                .sqrt()
                / yy.sqrt();
            let max_abs = pairs
                .iter()
                .map(|(x, y)| (y - scale * x).abs())
                .fold(0.0, f64::max);
            (base * scale, resid, max_abs, pairs.len())
        };
        let (rho_s_fit, resid, max_abs, n) = fit(&as_published);
        let (rho_c, resid_c, _, _) = fit(&corrected);
        println!(
            "{name}: {n} days, fitted ρS = {rho_s_fit:.3e} kg/m (ERRATA 16: {rho_s_errata:.2e}), relative residual {resid:.3}, max |Δα residual| {max_abs:.3}°; corrected K·Q̂ form fits with ρS = {rho_c:.2e}, residual {resid_c:.3}"
        );
        // The report's numbers come from the printed eq. (42), not from the correct mean drag.
        assert!(
            resid_c > resid + CORRECTED_MIN_EXTRA_RESIDUAL,
            "{name}: corrected form fits too well ({resid_c})"
        );
        assert!(
            (rho_s_fit / rho_s_errata - 1.0).abs() < RHO_S_REL_TOL,
            "{name}: ρS {rho_s_fit:e}"
        );
        assert!(resid < max_resid, "{name}: residual {resid}");
    }
}

const TABLE4: &str =
    include_str!("../../data/validation/table04_scd1_daily_update_differences.csv");
const TABLE6: &str =
    include_str!("../../data/validation/table06_scd2_daily_update_differences.csv");

/// Column of the Δθ' tables (4, 6), named after their caption: θ'_INPE − θ'.
const SUN_ASPECT_DIFFERENCE_COLUMN: &str = "d_sun_aspect_inpe_minus_model_deg";

/// The first cell (`date`, `row` or `table`) and the cells of the columns `names` of each
/// row of a seed 001 table CSV (`None` where the report prints nothing).
fn named_columns(csv: &str, names: &[&str]) -> Vec<(String, Vec<Option<f64>>)> {
    let mut lines = csv.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let index: Vec<usize> = names
        .iter()
        .map(|n| header.iter().position(|h| h == n).expect("named column"))
        .collect();
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let cells = index
                .iter()
                .map(|&i| (!f[i].is_empty()).then(|| f[i].parse().expect("number")))
                .collect();
            (f[0].to_string(), cells)
        })
        .collect()
}

/// The named columns of the dated rows, by date (the report's `mean`/`std` rows left out).
fn dated_columns(csv: &str, names: &[&str]) -> HashMap<String, Vec<Option<f64>>> {
    named_columns(csv, names)
        .into_iter()
        .filter(|(row, _)| row.starts_with(|c: char| c.is_ascii_digit()))
        .collect()
}

/// The report's statistic `row` (`mean` or `std`) of a Δθ' column, as printed.
fn printed_statistic(differences: &str, row: &str) -> f64 {
    named_columns(differences, &[SUN_ASPECT_DIFFERENCE_COLUMN])
        .into_iter()
        .find(|(r, _)| r == row)
        .and_then(|(_, c)| c[0])
        .expect("printed statistic")
}

/// Appendix B's printed Sun (α☉, δ☉ in deg) of table `sun_table` (`B1` or `B2`), by date.
fn appendix_b_sun(sun_table: &str) -> HashMap<String, (f64, f64)> {
    APPENDIX_B
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|f| f[0] == sun_table)
        .map(|f| {
            let ra: f64 = f[2].parse().expect("α☉");
            let dec: f64 = f[3].parse().expect("δ☉");
            (f[1].to_string(), (ra, dec))
        })
        .collect()
}

/// One row of a seed 001 Δθ' column (deg), beside the two readings of it.
struct SunAspectDifference {
    date: String,
    /// As printed.
    printed: f64,
    /// The caption's reading: the record's θ' column (θ'_INPE) minus the model's θ'.
    captioned: f64,
    /// θ' of the recorded axis (the record's α, δ) with Appendix B's printed Sun
    /// (eqs. 68–74) minus the model's θ'.
    recorded_axis: f64,
}

/// Every row of `differences` that prints a Δθ', in date order, with both readings
/// recomputed from the records (Table 1 or 2), the model's θ' (Table 3 or 5) and the Sun
/// of Appendix B table `sun_table`.
fn sun_aspect_differences(
    records: &str,
    model: &str,
    differences: &str,
    sun_table: &str,
) -> Vec<SunAspectDifference> {
    let records = dated_columns(records, &["alpha_deg", "delta_deg", "sun_aspect_deg"]);
    let model = dated_columns(model, &["sun_aspect_deg"]);
    let sun = appendix_b_sun(sun_table);
    let mut rows: Vec<SunAspectDifference> =
        dated_columns(differences, &[SUN_ASPECT_DIFFERENCE_COLUMN])
            .into_iter()
            .filter_map(|(date, c)| Some((date, c[0]?)))
            .map(|(date, printed)| {
                let rec = &records[&date];
                let (alpha, delta) = (rec[0].expect("α"), rec[1].expect("δ"));
                let theta_inpe = rec[2].expect("θ'_INPE");
                let theta_model = model[&date][0].expect("model θ'");
                let (sun_ra, sun_dec) = sun[&date];
                let theta_recorded_axis = sun_aspect_angle_rad(
                    alpha.to_radians(),
                    delta.to_radians(),
                    sun_ra.to_radians(),
                    sun_dec.to_radians(),
                )
                .to_degrees();
                SunAspectDifference {
                    date,
                    printed,
                    captioned: theta_inpe - theta_model,
                    recorded_axis: theta_recorded_axis - theta_model,
                }
            })
            .collect();
    rows.sort_by(|a, b| a.date.cmp(&b.date));
    rows
}

/// Prints each row's printed Δθ' beside both readings and their differences from it.
fn print_readings(rows: &[SunAspectDifference]) {
    for r in rows {
        println!(
            "{}: printed {:+.7}°, θ'(recorded axis) − θ' {:+.7}° (Δ {:+.1e}), θ'_INPE − θ' {:+.7}° (Δ {:+.1e})",
            r.date,
            r.printed,
            r.recorded_axis,
            r.recorded_axis - r.printed,
            r.captioned,
            r.captioned - r.printed
        );
    }
}

/// Largest |reading − printed| over `rows` (deg), with its date.
fn worst_reading(
    rows: &[SunAspectDifference],
    reading: fn(&SunAspectDifference) -> f64,
) -> (f64, &str) {
    rows.iter()
        .map(|r| ((reading(r) - r.printed).abs(), r.date.as_str()))
        .fold((0.0, ""), |m, x| if x.0 > m.0 { x } else { m })
}

/// Half a unit of the 7th decimal, the rounding of the model θ' (Tables 3, 5) and of the
/// Δθ' columns (Tables 4, 6), deg.
const SEVENTH_DECIMAL_ROUNDING_DEG: f64 = 0.5e-7;
/// Half a unit of the 4th decimal, the rounding of the records' θ' (Tables 1, 2), deg.
const FOURTH_DECIMAL_ROUNDING_DEG: f64 = 0.5e-4;
/// Room for floating-point arithmetic (ours and the report's) in a recomputed θ', deg.
const ARITHMETIC_ROOM_DEG: f64 = 1e-9;

#[test]
fn val_table4_sun_aspect_difference_is_recorded_axis_minus_model() {
    // Source: seed 001 Table 4 (p. 56), the Δθ' column, all 39 rows 24/07..31/08/1993,
    // with Table 1 (p. 20: the CCS/INPE record's α, δ and θ'), Table 3 (p. 55: the model's
    // θ') and Appendix B Table B1 (p. 87: the Sun); θ' by eqs. (68)–(74), §3.6. ERRATA 18.
    // The caption and §3.7.2.1.2 call the column θ'_INPE − θ'; the printed values are θ'
    // of the *recorded axis* with Appendix B's Sun minus the model's θ'.
    // Tolerance: the recomputation takes its inputs as printed (α, δ and the Sun are what
    // the report computed with), so it meets the printed Δθ' to the rounding of the two
    // 7-decimal columns, Δθ' and Table 3's θ'.
    const RECOMPUTED_TOL_DEG: f64 = 2.0 * SEVENTH_DECIMAL_ROUNDING_DEG + ARITHMETIC_ROOM_DEG;
    // The caption's reading misses every row but the first by more than this (3.8e-3° on
    // 25/07, growing with Table 1's θ' drift of ERRATA 17 to 4.06° on 31/08).
    const CAPTION_MIN_MISS_DEG: f64 = 3e-3;
    const CAPTION_LAST_DAY_MIN_MISS_DEG: f64 = 4.0;
    // The printed statistics 0.199623 ± 0.203073° (6 decimals): their rounding plus the
    // recomputed column's own 1e-7°, rounded up.
    const STATS_TOL_DEG: f64 = 1e-6;

    let rows = sun_aspect_differences(SCD1_RECORDS, TABLE3, TABLE4, "B1");
    assert_eq!(rows.len(), 39, "24/07..31/08; 01/09 prints no Δθ'");
    print_readings(&rows);
    let (e, d) = worst_reading(&rows, |r| r.recorded_axis);
    assert!(
        e < RECOMPUTED_TOL_DEG,
        "θ'(recorded axis) − θ' misses Table 4 by {e:e}° on {d}"
    );
    for r in &rows[1..] {
        assert!(
            (r.captioned - r.printed).abs() > CAPTION_MIN_MISS_DEG,
            "θ'_INPE − θ' would fit Table 4 on {}",
            r.date
        );
    }
    let last = rows.last().expect("rows");
    assert!((last.captioned - last.printed).abs() > CAPTION_LAST_DAY_MIN_MISS_DEG);

    // The statistics follow the recorded-axis column too, over the 38 days 25/07..31/08
    // without the first-day zero (as Table 4's θ statistics; with it: 0.1945 ± 0.2029).
    let values: Vec<f64> = rows[1..].iter().map(|r| r.recorded_axis).collect();
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let std = (values.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let (printed_mean, printed_std) = (
        printed_statistic(TABLE4, "mean"),
        printed_statistic(TABLE4, "std"),
    );
    assert!(
        (mean - printed_mean).abs() < STATS_TOL_DEG && (std - printed_std).abs() < STATS_TOL_DEG,
        "Δθ' = {mean} ± {std}° vs Table 4 {printed_mean} ± {printed_std}°"
    );
}

#[test]
fn val_table6_sun_aspect_difference_is_recorded_minus_model_as_captioned() {
    // Source: seed 001 Table 6 (p. 65), the Δθ' column, all 39 rows (SCD2, 2002-02-01..
    // 03-11 after the re-dating of ERRATA 17), with Table 2 (p. 21: the record's α, δ,
    // θ'), Table 5 (p. 64: the model's θ') and Appendix B Table B2 (p. 88). Unlike Table 4
    // (ERRATA 18), this column is θ'_INPE − θ' as captioned, restart rows included.
    // Tolerance: the rounding of Table 2's 4-decimal θ' and of the two 7-decimal columns.
    const CAPTIONED_TOL_DEG: f64 =
        FOURTH_DECIMAL_ROUNDING_DEG + 2.0 * SEVENTH_DECIMAL_ROUNDING_DEG + ARITHMETIC_ROOM_DEG;
    // Table 4's reading misses Table 6 by more than this somewhere (0.069° on 2002-02-23):
    // Table 2's θ' is close to, but not, θ' of its own axis (ERRATA 17).
    const RECORDED_AXIS_MIN_WORST_MISS_DEG: f64 = 0.05;

    let rows = sun_aspect_differences(SCD2_RECORDS, TABLE5, TABLE6, "B2");
    assert_eq!(rows.len(), 39, "02-01..03-11; 03-12 prints no Δθ'");
    print_readings(&rows);
    let (e, d) = worst_reading(&rows, |r| r.captioned);
    assert!(
        e < CAPTIONED_TOL_DEG,
        "θ'_INPE − θ' misses Table 6 by {e:e}° on {d}"
    );
    let (e, d) = worst_reading(&rows, |r| r.recorded_axis);
    assert!(
        e > RECORDED_AXIS_MIN_WORST_MISS_DEG,
        "θ'(recorded axis) − θ' fits Table 6 too (worst {e}° on {d})"
    );
}
