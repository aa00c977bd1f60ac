//! Model tests: the baselines against states computed independently of the models.

use super::*;
use crate::physics::frames::{angle_between_rad, ra_dec_from_vector, unit_vector_from_ra_dec};
use nalgebra::{Rotation3, Unit, Vector3};

/// Agreement of the trend model with an exactly known turn (deg): rounding only.
const TREND_EXACT_TOL_DEG: f64 = 1e-9;
/// Agreement of the extrapolated spin rate with an exactly linear W (rpm).
const TREND_EXACT_TOL_RPM: f64 = 1e-9;

fn date(y: i32, m: u32, d: u32) -> NaiveDate {
    NaiveDate::from_ymd_opt(y, m, d).unwrap()
}

fn record(date: NaiveDate, axis: &Vector3<f64>, w_rpm: f64, manoeuvre: bool) -> DailyRecord {
    let (a, d) = ra_dec_from_vector(axis);
    DailyRecord {
        attitude_manoeuvre: manoeuvre,
        ..DailyRecord::axis_and_spin(date, a.to_degrees(), d.to_degrees(), w_rpm)
    }
}

/// An axis turning at `rate_deg_per_day` about a fixed pole on the great circle
/// perpendicular to it, with W falling linearly: the truth at day `t` (days from `t0`).
struct Turn {
    pole: Unit<Vector3<f64>>,
    start: Vector3<f64>,
    rate_deg_per_day: f64,
    w0_rpm: f64,
    w_rate_rpm_per_day: f64,
    t0: NaiveDate,
}

impl Turn {
    fn new() -> Self {
        let pole = Unit::new_normalize(unit_vector_from_ra_dec(
            30f64.to_radians(),
            40f64.to_radians(),
        ));
        // A direction perpendicular to the pole.
        let start = pole.cross(&Vector3::z()).normalize();
        Self {
            pole,
            start,
            rate_deg_per_day: 0.37,
            w0_rpm: 90.0,
            w_rate_rpm_per_day: -0.12,
            t0: date(1993, 8, 1),
        }
    }
    fn axis(&self, d: NaiveDate) -> Vector3<f64> {
        let t = (d - self.t0).num_days() as f64;
        Rotation3::from_axis_angle(&self.pole, (self.rate_deg_per_day * t).to_radians())
            * self.start
    }
    fn w_rpm(&self, d: NaiveDate) -> f64 {
        self.w0_rpm + self.w_rate_rpm_per_day * (d - self.t0).num_days() as f64
    }
    fn record(&self, d: NaiveDate, manoeuvre: bool) -> DailyRecord {
        record(d, &self.axis(d), self.w_rpm(d), manoeuvre)
    }
}

fn pointing_deg(s: &PredictedState, truth: &Vector3<f64>) -> f64 {
    let k = unit_vector_from_ra_dec(s.alpha_deg.to_radians(), s.delta_deg.to_radians());
    angle_between_rad(&k, truth).to_degrees()
}

// Independent value: a rotation at constant angular velocity about a fixed pole, the
// axis on the great circle perpendicular to it, computed directly by Rodrigues'
// rotation (nalgebra) from the pole and the rate, never from the records.
#[test]
fn val_trend_predicts_a_constant_turn_about_a_fixed_pole_exactly() {
    let turn = Turn::new();
    // Records on days 0, 1, 2 and 4 (a two-day gap before the last one).
    let recs: Vec<DailyRecord> = [0, 1, 2, 4]
        .iter()
        .map(|&k| turn.record(turn.t0 + chrono::Duration::days(k), false))
        .collect();
    let history = History::strictly_before(&recs, date(1993, 8, 6));
    let dates: Vec<NaiveDate> = [5, 7, 11, 30]
        .iter()
        .map(|&k| turn.t0 + chrono::Duration::days(k))
        .collect();
    let p = Trend
        .predict(&history, &dates, &crate::work::Work::new())
        .unwrap();
    assert_eq!(p.states.len(), dates.len());
    for s in &p.states {
        let theta = pointing_deg(s, &turn.axis(s.date));
        assert!(theta < TREND_EXACT_TOL_DEG, "{}: θ = {theta}°", s.date);
        let dw = s.w_rpm - turn.w_rpm(s.date);
        assert!(dw.abs() < TREND_EXACT_TOL_RPM, "{}: ΔW = {dw} rpm", s.date);
        assert!(s.uncertainty.is_none());
    }
    // Persistence misses the same turn by the angle turned since the last record.
    let q = Persistence
        .predict(&history, &dates[..1], &crate::work::Work::new())
        .unwrap();
    let theta = pointing_deg(&q.states[0], &turn.axis(dates[0]));
    assert!((theta - turn.rate_deg_per_day).abs() < 1e-9, "{theta}");
}

#[test]
fn regress_trend_on_an_arcs_first_record_is_persistence() {
    let turn = Turn::new();
    let ahead = [date(1993, 8, 2), date(1993, 8, 9)];
    // The history's only record.
    let one = vec![turn.record(turn.t0, false)];
    let h = History::strictly_before(&one, ahead[0]);
    assert_eq!(
        Trend
            .predict(&h, &ahead, &crate::work::Work::new())
            .unwrap(),
        Persistence
            .predict(&h, &ahead, &crate::work::Work::new())
            .unwrap()
    );
    // An empty history cannot be predicted from.
    let empty = History::strictly_before(&one, turn.t0);
    assert!(matches!(
        Trend.predict(&empty, &ahead, &crate::work::Work::new()),
        Err(ModelError::EmptyHistory { .. })
    ));
    // A date before the start record is refused.
    assert!(matches!(
        Trend.predict(&h, &[date(1993, 7, 30)], &crate::work::Work::new()),
        Err(ModelError::DateBeforeStart { .. })
    ));
}

#[test]
fn regress_trend_restarts_at_a_manoeuvre() {
    let turn = Turn::new();
    let d = |k: i64| turn.t0 + chrono::Duration::days(k);
    // Days 0–2 turn one way; the record of day 3 follows a manoeuvre that moved the axis
    // by 5° about another axis; day 4 goes on turning from there at the old rate.
    let kick = Rotation3::from_axis_angle(&Vector3::x_axis(), 5f64.to_radians());
    let mut recs: Vec<DailyRecord> = (0..3).map(|k| turn.record(d(k), false)).collect();
    recs.push(record(
        d(3),
        &(kick * turn.axis(d(3))),
        turn.w_rpm(d(3)) + 1.0,
        true,
    ));
    recs.push(record(
        d(4),
        &(kick * turn.axis(d(4))),
        turn.w_rpm(d(4)) + 1.0,
        false,
    ));
    // From the manoeuvre record: persistence (the jump to it is not a trend).
    let h3 = History::strictly_before(&recs, d(4));
    assert_eq!(
        Trend
            .predict(&h3, &[d(5)], &crate::work::Work::new())
            .unwrap(),
        Persistence
            .predict(&h3, &[d(5)], &crate::work::Work::new())
            .unwrap()
    );
    // From the next record: the turn from day 3 to day 4 only, which is the old rate
    // about the kicked pole, so the kicked truth is met exactly.
    let h4 = History::strictly_before(&recs, d(5));
    let s = Trend
        .predict(&h4, &[d(6)], &crate::work::Work::new())
        .unwrap()
        .states[0];
    let theta = pointing_deg(&s, &(kick * turn.axis(d(6))));
    assert!(theta < TREND_EXACT_TOL_DEG, "θ = {theta}°");
    assert!((s.w_rpm - (turn.w_rpm(d(6)) + 1.0)).abs() < TREND_EXACT_TOL_RPM);
}

#[test]
fn regress_persistence_repeats_the_start_record_exactly() {
    let turn = Turn::new();
    let recs = vec![
        turn.record(turn.t0, false),
        turn.record(date(1993, 8, 2), false),
    ];
    let h = History::strictly_before(&recs, date(1993, 8, 3));
    let p = Persistence
        .predict(&h, &[date(1993, 8, 3)], &crate::work::Work::new())
        .unwrap();
    let last = &recs[1];
    assert_eq!(
        (
            p.states[0].alpha_deg,
            p.states[0].delta_deg,
            p.states[0].w_rpm
        ),
        (last.alpha_deg, last.delta_deg, last.w_rpm)
    );
}

#[test]
fn model_kinds_have_one_spelling_each() {
    for k in ModelKind::ALL {
        assert_eq!(k.as_str().parse::<ModelKind>().unwrap(), k);
        assert_eq!(
            serde_json::to_value(k).unwrap(),
            serde_json::Value::String(k.as_str().into())
        );
    }
    assert!("tomorrow".parse::<ModelKind>().is_err());
}

#[test]
fn build_gives_each_kind_its_model() {
    let sat = crate::bundled::satellite("SCD1").unwrap();
    let ctx = ModelContext::new(&sat);
    for k in ModelKind::ALL {
        assert_eq!(build(k, &ctx).unwrap().kind(), k);
    }
}

#[test]
fn the_shared_filter_predicts_a_short_history_as_a_fresh_one_after_seeing_a_longer() {
    // The process keeps one filter per satellite with the passes of the longest history
    // it has seen; a prediction from an earlier cutoff must still use only the records
    // before it: the same states and the same hyperparameter choice as a fresh filter.
    let sat = crate::bundled::satellite("SCD2").unwrap();
    let records = crate::bundled::records("SCD2").unwrap();
    let context = ModelContext {
        field_degree: 4,
        ..ModelContext::new(&sat)
    };
    let shared = build(ModelKind::Filter, &context).unwrap();
    let long = History::strictly_before(&records, date(2002, 2, 10));
    let short = History::strictly_before(&records, date(2002, 2, 6));
    let dates = [date(2002, 2, 6), date(2002, 2, 8)];
    shared
        .predict(&long, &[date(2002, 2, 10)], &Work::new())
        .unwrap();
    let from_shared = shared.predict(&short, &dates, &Work::new()).unwrap();
    let fresh = crate::estimate::filter::FilterPredictor::new(
        SatelliteModel::from_satellite(&sat, IgrfModel::bundled().unwrap(), 4).unwrap(),
    );
    let from_fresh = Predictor::predict(&fresh, &short, &dates, &Work::new()).unwrap();
    assert_eq!(from_shared.states, from_fresh.states);
    assert_eq!(from_shared.fit, from_fresh.fit);
    // The same satellite again: the same filter, not a new one.
    let again = build(ModelKind::Filter, &context).unwrap();
    assert_eq!(
        again.predict(&short, &dates, &Work::new()).unwrap().states,
        from_fresh.states
    );
}

#[test]
fn trend_refuses_a_spin_rate_run_down_through_zero() {
    // 3.0 then 2.0 rpm a day apart: continued, W is 1.0 rpm a day later and 0 the day
    // after, where the satellite no longer spins.
    let axis = Vector3::new(0.2, 0.3, 0.9).normalize();
    let recs = vec![
        record(date(1993, 8, 1), &axis, 3.0, false),
        record(date(1993, 8, 2), &axis, 2.0, false),
    ];
    let h = History::strictly_before(&recs, date(1993, 8, 3));
    let work = crate::work::Work::new();
    let one_day = Trend.predict(&h, &[date(1993, 8, 3)], &work).unwrap();
    assert!((one_day.states[0].w_rpm - 1.0).abs() < 1e-12);
    match Trend.predict(
        &h,
        &[date(1993, 8, 3), date(1993, 8, 4), date(1993, 8, 5)],
        &work,
    ) {
        Err(ModelError::Physics { date: d, message }) => {
            assert_eq!(d, date(1993, 8, 4));
            assert!(message.contains("stopped spinning"), "{message}");
        }
        other => panic!("expected the spin to stop on 4 Aug: {other:?}"),
    }
}
