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
    let z = [0, 1, 2].map(|i| (est[i].value - truth[i]) / est[i].sigma);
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
