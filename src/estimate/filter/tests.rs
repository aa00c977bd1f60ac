//! Filter tests: the state-transition matrix against finite differences, the mean against
//! the spin-averaged propagator, and synthetic-truth recovery.

use super::propagation::{PARAMETER_SCALES, propagate_with_sensitivities};
use super::*;
use crate::estimate::tests::model;
use crate::estimate::{History, TorqueParameters};
use crate::physics::frames::angle_between_rad;
use crate::units::RAD_S_PER_RPM as RPM_TO_RAD_S;
use crate::work::Work;

/// The filter's mean propagation against `SatelliteModel::predict` (same equations,
/// same integrator tolerances on the mean): rad.
const MEAN_AGREEMENT_TOL_RAD: f64 = 1e-8;
/// The same for W (rad/s; 1e-6 rpm, ≪ the records' 0.01 rpm): the step-size control of the
/// 30-component system differs from the 3-component one.
const MEAN_AGREEMENT_TOL_W_RAD_S: f64 = 1e-7;
/// STM columns against central finite differences, relative to the column's norm.
const STM_FD_TOL_REL: f64 = 2e-4;

fn date(y: i32, m: u32, d: u32) -> NaiveDate {
    NaiveDate::from_ymd_opt(y, m, d).unwrap()
}

fn state0() -> SpinState {
    SpinState {
        alpha_rad: 234.1_f64.to_radians(),
        delta_rad: 77.3_f64.to_radians(),
        spin_rate_rad_s: 90.81 * RPM_TO_RAD_S,
    }
}

/// m_z = −0.9 A·m², P = 300 m⁴/Ω, κ = 0.8 µN·m, unmodelled torque (0.5, −0.3, −1.0) µN·m.
const PARAMS: [f64; 6] = [-0.9, 3.0, 0.8, 0.5, -0.3, -1.0];

#[test]
fn mean_propagation_equals_the_spin_averaged_propagator() {
    let m = model(13);
    let start = date(1993, 8, 1);
    let p =
        propagate_with_sensitivities(&m, &PARAMS, [f64::INFINITY; 3], start, state0(), 86_400.0)
            .unwrap();
    let tp = TorqueParameters {
        dipole_z_a_m2: PARAMS[0] * PARAMETER_SCALES[0],
        eddy_m4_ohm: PARAMS[1] * PARAMETER_SCALES[1],
        bias_sat_n_m: [
            PARAMS[3] * PARAMETER_SCALES[3],
            PARAMS[4] * PARAMETER_SCALES[4],
            PARAMS[5] * PARAMETER_SCALES[5],
        ],
        solar_radiation_n_m: PARAMS[2] * PARAMETER_SCALES[2],
    };
    let reference = m
        .predict(&tp, start, state0(), &[date(1993, 8, 2)])
        .unwrap()[0];
    let gap = angle_between_rad(
        &p.state.spin_axis_equatorial(),
        &reference.spin_axis_equatorial(),
    );
    assert!(gap < MEAN_AGREEMENT_TOL_RAD, "axis {gap:e} rad apart");
    let dw = (p.state.spin_rate_rad_s - reference.spin_rate_rad_s).abs();
    assert!(dw < MEAN_AGREEMENT_TOL_W_RAD_S, "W {dw:e} rad/s apart");
    let moved = angle_between_rad(
        &p.state.spin_axis_equatorial(),
        &state0().spin_axis_equatorial(),
    );
    assert!(moved > 1e-3, "the torques move the axis: {moved}");
}

#[test]
fn state_transition_matrix_matches_finite_differences() {
    // Central differences of one-day propagations in each initial component and each
    // parameter, against Φ and S from the variational equations.
    let m = model(13);
    let start = date(1993, 8, 1);
    // Transverse Gauss–Markov torques and the axial random-walk level, as the filter uses.
    let tau = [5.0 * 86_400.0, 5.0 * 86_400.0, f64::INFINITY];
    let base = propagate_with_sensitivities(&m, &PARAMS, tau, start, state0(), 86_400.0).unwrap();
    let y = |s: &SpinState| Vector3::new(s.alpha_rad, s.delta_rad, s.spin_rate_rad_s);
    let steps = [1e-5, 1e-5, 1e-4 * state0().spin_rate_rad_s];
    for i in 0..3 {
        let (mut sp, mut sm) = (state0(), state0());
        match i {
            0 => {
                sp.alpha_rad += steps[0];
                sm.alpha_rad -= steps[0];
            }
            1 => {
                sp.delta_rad += steps[1];
                sm.delta_rad -= steps[1];
            }
            _ => {
                sp.spin_rate_rad_s += steps[2];
                sm.spin_rate_rad_s -= steps[2];
            }
        }
        let a = propagate_with_sensitivities(&m, &PARAMS, tau, start, sp, 86_400.0).unwrap();
        let b = propagate_with_sensitivities(&m, &PARAMS, tau, start, sm, 86_400.0).unwrap();
        let fd = (y(&a.state) - y(&b.state)) / (2.0 * steps[i]);
        let col = base.phi.column(i);
        assert!(
            (fd - col).norm() < STM_FD_TOL_REL * col.norm(),
            "Φ column {i}: {col} vs finite differences {fd}"
        );
    }
    for j in 0..6 {
        let h = 0.05;
        let (mut pp, mut pm) = (PARAMS, PARAMS);
        pp[j] += h;
        pm[j] -= h;
        let a = propagate_with_sensitivities(&m, &pp, tau, start, state0(), 86_400.0).unwrap();
        let b = propagate_with_sensitivities(&m, &pm, tau, start, state0(), 86_400.0).unwrap();
        let fd = (y(&a.state) - y(&b.state)) / (2.0 * h);
        let col = base.sensitivity.column(j);
        assert!(col.norm() > 0.0, "parameter {j} has no effect");
        assert!(
            (fd - col).norm() < STM_FD_TOL_REL * col.norm(),
            "S column {j}: {col} vs finite differences {fd}"
        );
    }
}

/// Deterministic standard normal deviates (SplitMix64 + Box–Muller).
pub(crate) struct Gauss(pub u64);
impl Gauss {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (((z ^ (z >> 31)) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    pub(crate) fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// Synthetic truth: the spin-averaged propagator with known m_z, P, κ and an unmodelled
/// torque that random-walks from day to day (constant within a day), records rounded to
/// the published resolution. Returns (records, true states at each record).
pub(crate) fn synthetic_truth(
    m: &SatelliteModel,
    truth: [f64; 3],
    walk_sigma_n_m: [f64; 3],
    days: usize,
    seed: u64,
) -> (Vec<DailyRecord>, Vec<SpinState>) {
    let mut g = Gauss(seed);
    let mut bias = [0.0; 3];
    let bias_of_day: Vec<[f64; 3]> = (0..days)
        .map(|_| {
            for (b, sig) in bias.iter_mut().zip(walk_sigma_n_m) {
                *b += sig * g.normal();
            }
            bias
        })
        .collect();
    records_with_torques(m, truth, |d| bias_of_day[d], days)
}

/// How the synthetic-truth runs choose the filter's hyperparameters.
#[derive(Clone, Copy)]
pub(crate) enum HyperChoice {
    /// One fixed candidate for every forecast.
    Fixed(Hyperparameters),
    /// As the `filter` model does: [`FilterPredictor`] over the default grid, each forecast's
    /// candidate chosen by the predictive likelihood of the records strictly before it.
    Selected,
}

/// Fraction of forecast days (leads 1…`horizon`, from every third record) whose true axis
/// lies inside the forecast's 90 % cone, and the parameter z-scores at the end, for one
/// synthetic pass.
pub(crate) fn synthetic_scores(
    m: &SatelliteModel,
    choice: HyperChoice,
    seed: u64,
    days: usize,
    horizon: usize,
) -> (usize, usize, [f64; 3]) {
    let truth = [-0.9, 300.0, 0.8e-6];
    // Random walk of 0.1 µN·m per day transverse (≈ 0.005°/day² of axis drift change) and
    // 0.05 µN·m axial.
    let (records, truth_states) = synthetic_truth(m, truth, [1e-7, 1e-7, 5e-8], days, seed);
    let history_to =
        |k: usize| History::strictly_before(&records, records[k].date + chrono::Duration::days(1));
    let work = Work::new();
    let (forecasts, end): (Vec<(usize, Vec<ForecastState>)>, FilterState) = match choice {
        HyperChoice::Fixed(hyper) => {
            let f = Filter {
                model: m,
                prior: FilterPrior::for_model(m),
                hyper,
            };
            let pass = f.run(&records).unwrap();
            let forecasts = (0..days.saturating_sub(horizon))
                .step_by(3)
                .map(|k| {
                    let dates: Vec<NaiveDate> =
                        (1..=horizon).map(|l| records[k + l].date).collect();
                    (k, f.forecast(&pass[k].0, &dates).unwrap())
                })
                .collect();
            (forecasts, pass.last().unwrap().0.clone())
        }
        HyperChoice::Selected => {
            let f = FilterPredictor::new(m.clone());
            let forecasts = (0..days.saturating_sub(horizon))
                .step_by(3)
                .map(|k| {
                    let dates: Vec<NaiveDate> =
                        (1..=horizon).map(|l| records[k + l].date).collect();
                    (k, f.forecast(&history_to(k), &dates, &work).unwrap().states)
                })
                .collect();
            let last = records.last().unwrap().date;
            let end = f
                .forecast(
                    &history_to(days - 1),
                    &[last + chrono::Duration::days(1)],
                    &work,
                )
                .unwrap()
                .start;
            (forecasts, end)
        }
    };
    let (mut inside, mut total) = (0, 0);
    for (k, fc) in forecasts {
        for (l, s) in fc.iter().enumerate() {
            let t = &truth_states[k + l + 1];
            let theta = angle_between_rad(
                &unit_vector_from_ra_dec(s.alpha_rad, s.delta_rad),
                &t.spin_axis_equatorial(),
            );
            total += 1;
            inside += usize::from(theta <= uncertainty::cone_half_angle_rad(&s.axis_cov_rad2, 0.9));
        }
    }
    let est = parameter_estimates(&end);
    let z = [0, 1, 2].map(|i| (est[i].value - truth[i]) / est[i].standard_error);
    (inside, total, z)
}

fn synthetic_hyper() -> Hyperparameters {
    Hyperparameters {
        correlation_time_days: 30.0,
        transverse_sigma_deg_per_day: 0.03,
        axial_sigma_rpm_per_day: 0.03,
        measurement_noise_scale: 1.0,
    }
}

#[test]
fn synthetic_truth_parameters_within_three_sigma_and_cones_cover() {
    // Field degree 4 keeps the suite fast; the generator and the filter share the model.
    let m = model(4);
    let (mut inside, mut total) = (0, 0);
    for seed in 1..=3 {
        let (i, t, z) = synthetic_scores(&m, HyperChoice::Fixed(synthetic_hyper()), seed, 14, 3);
        inside += i;
        total += t;
        for (k, zk) in z.iter().enumerate() {
            assert!(
                zk.abs() < 3.0,
                "seed {seed}: parameter {k} is {zk:.2} σ off"
            );
        }
    }
    let frac = inside as f64 / total as f64;
    assert!(
        frac >= 0.7,
        "90 % cones hold {frac:.2} of the truth over {total} days"
    );
}

#[test]
#[ignore = "20 seeds over 30 days with the filter's own hyperparameter selection: ~45 s in release; run with `cargo test --release --lib estimate::filter::tests::synthetic_truth_many_seeds -- --ignored --nocapture`"]
fn synthetic_truth_many_seeds() {
    let m = model(13);
    let (mut inside, mut total, mut zmax) = (0, 0, 0.0_f64);
    let seeds = 20;
    let mut beyond_3 = 0;
    for seed in 1..=seeds {
        let (i, t, z) = synthetic_scores(&m, HyperChoice::Selected, seed, 30, 7);
        inside += i;
        total += t;
        for zk in z {
            zmax = zmax.max(zk.abs());
            beyond_3 += usize::from(zk.abs() > 3.0);
        }
    }
    let frac = inside as f64 / total as f64;
    println!(
        "synthetic truth, {seeds} seeds: 90 % cones hold {frac:.3} of {total} forecast days; \
         parameters beyond 3σ: {beyond_3} of {}; max |z| = {zmax:.2}",
        3 * seeds
    );
    assert!((0.85..=0.95).contains(&frac), "{frac}");
    assert!(beyond_3 <= 1, "{beyond_3} parameter estimates beyond 3σ");
}

/// Records of the spin-averaged propagator with m_z, P, κ fixed and the unmodelled torque
/// of each day given by `bias_of_day` (constant within the day), rounded to the published
/// resolution; with the true states.
fn records_with_torques(
    m: &SatelliteModel,
    truth: [f64; 3],
    bias_of_day: impl Fn(usize) -> [f64; 3],
    days: usize,
) -> (Vec<DailyRecord>, Vec<SpinState>) {
    let start = date(1993, 7, 24);
    let mut s = state0();
    let round = |x: f64, r: f64| (x / r).round() * r;
    let mut records = Vec::new();
    let mut truth_states = Vec::new();
    for d in 0..days {
        let day = start + chrono::Duration::days(d as i64);
        records.push(DailyRecord::axis_and_spin(
            day,
            round(s.alpha_rad.to_degrees(), RECORD_RESOLUTION_DEG),
            round(s.delta_rad.to_degrees(), RECORD_RESOLUTION_DEG),
            round(s.spin_rate_rad_s / RPM_TO_RAD_S, RECORD_RESOLUTION_RPM),
        ));
        truth_states.push(s);
        let tp = TorqueParameters {
            dipole_z_a_m2: truth[0],
            eddy_m4_ohm: truth[1],
            bias_sat_n_m: bias_of_day(d),
            solar_radiation_n_m: truth[2],
        };
        s = m
            .predict(&tp, day, s, &[day + chrono::Duration::days(1)])
            .unwrap()[0];
    }
    (records, truth_states)
}

/// The hyperparameters of the step tests: the grid's middle τ and transverse σ, the
/// axial level's smallest daily increment (a quiet level), the rounding noise.
fn quiet_level_hyper() -> Hyperparameters {
    Hyperparameters {
        correlation_time_days: 10.0,
        transverse_sigma_deg_per_day: 0.03,
        axial_sigma_rpm_per_day: 0.003,
        measurement_noise_scale: 1.0,
    }
}

/// After an unflagged step of the axial torque the filter's one-day spin-rate forecast is
/// back within this of the truth (rpm): the records' resolution.
const STEP_FOLLOW_TOL_RPM: f64 = 0.01;
/// … from this many records after the first record that shows the step.
const STEP_FOLLOW_DAYS: usize = 2;

#[test]
fn unflagged_axial_torque_step_is_detected_and_followed() {
    // A spin-down torque of 0.1 rpm/day that steps to 0.25 rpm/day on day 8 (the size of
    // the spin-down-rate steps that unflagged events cause), records rounded to 0.01 rpm.
    let m = model(4);
    let iz = m.inertia_kg_m2[2];
    let torque = |rpm_per_day: f64| -iz * rpm_per_day * RPM_TO_RAD_S / DAY_S;
    let step_day = 8;
    let days = 16;
    let (records, truth) = records_with_torques(
        &m,
        [-0.9, 300.0, 0.8e-6],
        |d| {
            let level = if d < step_day { 0.1 } else { 0.25 };
            [0.0, 0.0, torque(level)]
        },
        days,
    );
    let f = Filter {
        model: &m,
        prior: FilterPrior::for_model(&m),
        hyper: quiet_level_hyper(),
    };
    let pass = f.run(&records).unwrap();
    // Record step_day + 1 is the first to show the step.
    let first = step_day + 1;
    let detected: Vec<usize> = (0..days).filter(|&i| pass[i].1.axial_step).collect();
    assert!(
        detected.contains(&first),
        "the step showing on record {first} was not detected (detections {detected:?})"
    );
    for i in first + STEP_FOLLOW_DAYS..days - 1 {
        let fc = f.forecast(&pass[i].0, &[records[i + 1].date]).unwrap()[0];
        let err_rpm = (fc.w_rad_s - truth[i + 1].spin_rate_rad_s).abs() / RPM_TO_RAD_S;
        assert!(
            err_rpm < STEP_FOLLOW_TOL_RPM,
            "one-day W forecast from record {i} is {err_rpm:.4} rpm off"
        );
    }
}

/// On records without steps the gate fires on at most this fraction of the scored records
/// (its false-alarm probability is 1 % for Gaussian innovations; the rounding is uniform).
const QUIET_DETECTION_FRACTION_MAX: f64 = 0.05;

#[test]
fn quiet_records_seldom_trigger_the_step_gate() {
    // A spin-down torque whose level random-walks by 0.003 rpm/day per day (the quiet
    // level of the hyperparameters), records rounded to 0.01 rpm.
    let m = model(4);
    let iz = m.inertia_kg_m2[2];
    let (mut detections, mut scored) = (0, 0);
    for seed in 1..=3 {
        let mut g = Gauss(seed);
        let mut level = 0.1;
        let levels: Vec<f64> = (0..20)
            .map(|_| {
                level += 0.003 * g.normal();
                level
            })
            .collect();
        let (records, _) = records_with_torques(
            &m,
            [-0.9, 300.0, 0.8e-6],
            |d| [0.0, 0.0, -iz * levels[d] * RPM_TO_RAD_S / DAY_S],
            levels.len(),
        );
        let f = Filter {
            model: &m,
            prior: FilterPrior::for_model(&m),
            hyper: quiet_level_hyper(),
        };
        for (_, innovation) in f.run(&records).unwrap().iter().skip(1) {
            scored += 1;
            detections += usize::from(innovation.axial_step);
        }
    }
    let frac = detections as f64 / scored as f64;
    assert!(
        frac <= QUIET_DETECTION_FRACTION_MAX,
        "the gate fired on {detections} of {scored} quiet records"
    );
}

/// SCD2 (the bundled satellite) with the field to degree 2: cheap enough for a debug
/// build.
fn scd2_model() -> SatelliteModel {
    let sat = crate::bundled::satellite("SCD2").unwrap();
    SatelliteModel::from_satellite(
        &sat,
        crate::physics::igrf::IgrfModel::bundled().unwrap(),
        13,
    )
    .unwrap()
}

/// `n` daily records from 2002-02-01 with the shape of SCD2's February 2002 records: the
/// axis moving −0.15°/day in α and +0.2°/day in δ from (281.7°, 62.7°), W from
/// `w0_rpm` changing by `dw_rpm_per_day` a day.
fn linear_scd2_records(n: usize, w0_rpm: f64, dw_rpm_per_day: f64) -> Vec<DailyRecord> {
    (0..n)
        .map(|k| {
            let k_f = k as f64;
            DailyRecord::axis_and_spin(
                date(2002, 2, 1) + chrono::Duration::days(k as i64),
                281.7 - 0.15 * k_f,
                62.7 + 0.2 * k_f,
                w0_rpm + dw_rpm_per_day * k_f,
            )
        })
        .collect()
}

/// The record of the bad-record tests: moved by this much in α (deg), δ (deg) and W (rpm)
/// — an axis off by 20° and a spin rate off by 5 rpm, as a mistyped record.
const BAD_RECORD_OFFSET: [f64; 3] = [20.0, -10.0, 5.0];
/// Index of the bad record among [`linear_scd2_records`].
const BAD_RECORD_INDEX: usize = 15;

fn records_with_a_bad_record(n: usize) -> Vec<DailyRecord> {
    let mut records = linear_scd2_records(n, 34.57, 0.01);
    let r = &mut records[BAD_RECORD_INDEX];
    r.alpha_deg += BAD_RECORD_OFFSET[0];
    r.delta_deg += BAD_RECORD_OFFSET[1];
    r.w_rpm += BAD_RECORD_OFFSET[2];
    records
}

/// SCD2-like records at 0.5 rpm slowing by 0.001 rpm/day: the candidate
/// [`slow_spin_failing_candidate`]'s pass cannot be followed to the record of 2002-02-09
/// (its W collapses within the day step, the spin-averaged equations stop).
fn slow_spin_records() -> Vec<DailyRecord> {
    linear_scd2_records(14, 0.5, -0.001)
}

/// The default grid's candidate whose pass over [`slow_spin_records`] fails.
fn slow_spin_failing_candidate() -> Hyperparameters {
    Hyperparameters {
        correlation_time_days: 30.0,
        transverse_sigma_deg_per_day: 0.01,
        axial_sigma_rpm_per_day: 0.03,
        measurement_noise_scale: 4.0,
    }
}

/// The date of the record [`slow_spin_failing_candidate`]'s pass fails at.
fn slow_spin_failure_date() -> NaiveDate {
    date(2002, 2, 9)
}

#[test]
fn a_pass_that_cannot_be_followed_to_a_record_restarts_from_it_as_at_a_manoeuvre() {
    let m = scd2_model();
    let records = slow_spin_records();
    let f = Filter {
        model: &m,
        prior: FilterPrior::for_model(&m),
        hyper: slow_spin_failing_candidate(),
    };
    let pass = f
        .run(&records)
        .unwrap_or_else(|e| panic!("the pass fails: {e}"));
    assert_eq!(pass.len(), records.len());
    let end = &pass.last().unwrap().0;
    assert!(end.is_finite(), "{end:?}");
    let first = end.restarts.first().expect("a restart");
    assert_eq!(first.date, slow_spin_failure_date());
    assert!(first.reason.contains("2002-02-08"), "{}", first.reason);
    for r in &end.restarts {
        let i = records.iter().position(|x| x.date == r.date).unwrap();
        let (state, innovation) = &pass[i];
        // As at a manoeuvre: axis and W from the record, the unmodelled torques reset, the
        // record not scored, the parameters' variance widened.
        assert_eq!(state.spin, record_state(&records[i]));
        assert_eq!(state.parameters[3..], [0.0; 3]);
        assert!(innovation.log_density.is_none());
        let before = &pass[i - 1].0;
        for k in 3..6 {
            assert!(state.covariance[(k, k)] > before.covariance[(k, k)]);
        }
    }
    // The records after a restart are scored again.
    assert!(end.scored_updates + end.restarts.len() == records.len() - 1);
}

/// A two-candidate grid: [`slow_spin_failing_candidate`] and the same with the rounding
/// noise, whose pass over [`slow_spin_records`] does not fail.
fn slow_spin_grid() -> HyperparameterGrid {
    let failing = slow_spin_failing_candidate();
    HyperparameterGrid {
        correlation_time_days: vec![failing.correlation_time_days],
        transverse_sigma_deg_per_day: vec![failing.transverse_sigma_deg_per_day],
        axial_sigma_rpm_per_day: vec![failing.axial_sigma_rpm_per_day],
        measurement_noise_scale: vec![1.0, failing.measurement_noise_scale],
        default: Hyperparameters {
            measurement_noise_scale: 1.0,
            ..failing
        },
        min_scored_updates: 3,
    }
}

fn days_after(d: NaiveDate, leads: std::ops::RangeInclusive<i64>) -> Vec<NaiveDate> {
    leads.map(|k| d + chrono::Duration::days(k)).collect()
}

#[test]
fn a_candidate_whose_pass_fails_leaves_the_selection_and_is_named() {
    let m = scd2_model();
    let records = slow_spin_records();
    let p = FilterPredictor::with_grid(m.clone(), FilterPrior::for_model(&m), slow_spin_grid());
    let work = Work::new();
    let last = records.last().unwrap().date;
    let history = History::strictly_before(&records, last + chrono::Duration::days(1));
    let prediction = p
        .forecast(&history, &days_after(last, 1..=3), &work)
        .unwrap_or_else(|e| panic!("the prediction fails: {e}"));
    let s = &prediction.selection;
    assert_eq!(s.hyperparameters.measurement_noise_scale, 1.0, "{s:?}");
    assert_eq!(s.failed_candidates.len(), 1, "{s:?}");
    assert_eq!(
        s.failed_candidates[0].hyperparameters,
        slow_spin_failing_candidate()
    );
    assert_eq!(
        s.failed_candidates[0].restarts[0].date,
        slow_spin_failure_date()
    );
    assert!(s.restarts.is_empty(), "the chosen pass did not restart");
    assert!(s.reason.contains("1 failed"), "{}", s.reason);
    assert_eq!(prediction.states.len(), 3);
}

#[test]
fn when_every_candidate_fails_at_a_record_the_filter_restarts_there_and_says_so() {
    let m = scd2_model();
    let records = slow_spin_records();
    let p = FilterPredictor::with_grid(
        m.clone(),
        FilterPrior::for_model(&m),
        HyperparameterGrid::fixed(slow_spin_failing_candidate()),
    );
    let work = Work::new();
    let last = records.last().unwrap().date;
    let history = History::strictly_before(&records, last + chrono::Duration::days(1));
    let prediction = p
        .forecast(&history, &days_after(last, 1..=3), &work)
        .unwrap_or_else(|e| panic!("the prediction fails: {e}"));
    let s = &prediction.selection;
    assert_eq!(s.restarts[0].date, slow_spin_failure_date(), "{s:?}");
    assert!(s.reason.contains("every candidate"), "{}", s.reason);
    let json = serde_json::to_value(s).unwrap();
    assert!(json["restarts"][0]["reason"].is_string(), "{json}");
}

/// Index of the record after the bad one among [`records_with_a_bad_record`]: the
/// default grid's chosen forecast from it fails on its third day.
const AFTER_BAD_RECORD_INDEX: usize = BAD_RECORD_INDEX + 1;

#[test]
fn a_forecast_whose_day_step_fails_is_cut_there_and_left_out_of_later_calibrations() {
    let m = scd2_model();
    let records = records_with_a_bad_record(24);
    let p = FilterPredictor::new(m);
    let work = Work::new();
    let history_to =
        |i: usize| History::strictly_before(&records, records[i].date + chrono::Duration::days(1));
    // From the record after the bad one: the days before the failed step, and the cut.
    let start = records[AFTER_BAD_RECORD_INDEX].date;
    let cut = p
        .forecast(
            &history_to(AFTER_BAD_RECORD_INDEX),
            &days_after(start, 1..=7),
            &work,
        )
        .unwrap_or_else(|e| panic!("the prediction fails: {e}"));
    let at = cut.selection.forecast_cut.as_ref().expect("a cut forecast");
    let kept = usize::try_from((at.date - start).num_days() - 1).unwrap();
    assert!(kept < 7);
    assert_eq!(cut.states.len(), kept);
    assert_eq!(
        cut.states.iter().map(|s| s.date).collect::<Vec<_>>(),
        days_after(start, 1..=i64::try_from(kept).unwrap())
    );
    assert!(at.reason.contains("propagation"), "{}", at.reason);
    // Every later prediction: whole, the failed past forecast left out of its calibration.
    for (i, r) in records.iter().enumerate().skip(AFTER_BAD_RECORD_INDEX + 1) {
        let d = r.date;
        let later = p
            .forecast(&history_to(i), &days_after(d, 1..=7), &work)
            .unwrap_or_else(|e| panic!("the prediction from {d} fails: {e}"));
        assert_eq!(later.states.len(), 7, "from {d}");
        assert!(later.selection.forecast_cut.is_none());
        assert!(
            later.selection.calibration_forecasts_left_out >= 1,
            "from {d}"
        );
    }
}

/// After a three-day gap in the records the axial level a gated step sets is within this
/// of the true level (rpm/day): a third of the step.
const GAP_STEP_LEVEL_TOL_RPM_PER_DAY: f64 = 0.05;

#[test]
fn a_spin_rate_step_after_a_gap_sets_the_level_over_the_whole_gap() {
    // The spin-down torque steps from 0.1 to 0.25 rpm/day at the start of day 8; the
    // records of days 9 and 10 are missing, so record 11 shows three days of the step.
    let m = model(4);
    let iz = m.inertia_kg_m2[2];
    let torque = |rpm_per_day: f64| -iz * rpm_per_day * RPM_TO_RAD_S / DAY_S;
    let step_day = 8;
    let (mut records, _) = records_with_torques(
        &m,
        [-0.9, 300.0, 0.8e-6],
        |d| {
            let level = if d < step_day { 0.1 } else { 0.25 };
            [0.0, 0.0, torque(level)]
        },
        14,
    );
    records.retain(|r| {
        let d = (r.date - records_first_date()).num_days();
        d != 9 && d != 10
    });
    let f = Filter {
        model: &m,
        prior: FilterPrior::for_model(&m),
        hyper: quiet_level_hyper(),
    };
    let pass = f.run(&records).unwrap();
    let i = records
        .iter()
        .position(|r| (r.date - records_first_date()).num_days() == 11)
        .unwrap();
    assert!(pass[i].1.axial_step, "the step was not detected");
    let level_rpm_per_day =
        |s: &FilterState| -s.parameters[5] * PARAMETER_SCALES[5] / iz * DAY_S / RPM_TO_RAD_S;
    let change = level_rpm_per_day(&pass[i].0) - level_rpm_per_day(&pass[i - 1].0);
    assert!(
        (change - 0.15).abs() < GAP_STEP_LEVEL_TOL_RPM_PER_DAY,
        "the level moved by {change:.3} rpm/day for a step of 0.15 rpm/day"
    );
}

fn records_first_date() -> NaiveDate {
    date(1993, 7, 24)
}
