//! Alert rules of the nightly job (pure: rows and records in, alert candidates out).
//!
//! **Constraint violations** (category `constraint`), from the rows of the daily-update
//! run (the operational forecast: it starts from the latest record):
//! - `sun_aspect_out_of_band`: θ' is outside the satellite's band
//!   [`sun_aspect_min_deg`, `sun_aspect_max_deg`] on a forecast day, or already on the
//!   latest record's day (θ' of the recorded axis: "outside since …", from the first of the
//!   records outside that run up to it). The alert names the constraint, the first date,
//!   θ' on that date, and the margin: how far beyond the band edge θ' goes at its worst
//!   (deg, > 0). Key `forecast`: one such alert per satellite, updated nightly and
//!   resolved when the latest record and a later forecast are in the band.
//! - `sun_aspect_may_leave_band`: the probability that θ' lies outside the band (from
//!   the predicted uncertainty, models that give one) exceeds
//!   [`BAND_EXIT_PROBABILITY_LIMIT`] on a forecast day: "θ' may leave its band on D with
//!   probability p", D the first such day, value = p ("θ' is outside its band (recorded
//!   since …) and is still outside on D with probability p" when the records are already
//!   outside). Key `forecast`, like the above. A night whose runs carry no uncertainty
//!   (a model that gives none) does not evaluate it: an open one stays as the last night
//!   that could left it.
//! - `prediction_error_exceeded` ([`prediction_error_alerts`]): on record days of the
//!   recent-history window, the daily-update prediction missed the record by more than the
//!   precision required of it (θ or |ΔW| above the satellite's tolerances), the record not
//!   marked as following a manoeuvre. Consecutive days make one alert (key = its first
//!   day).
//!
//! **Data problems** (category `data`), over the recent-history window of records:
//! - `missing_record`: calendar days without a record between two records, and the days
//!   after the latest record up to the day before the job's date. One alert per gap
//!   (first and last missing day), key = first missing day.
//! - `record_sun_aspect_inconsistent`: the recorded θ' differs from θ' of the recorded
//!   axis with our Sun by more than the engine's consistency limit (0.5°, the engine's
//!   `record_sun_aspect_inconsistent` flag). Consecutive flagged days make one alert
//!   (key = its first day; a later night whose window starts inside the run continues
//!   the same stored alert, [`AlertKind::spans_days`]); margin = how far beyond the limit
//!   on the worst day.
//! - `unmarked_jump`: between consecutive records the spin axis moved by more than the
//!   satellite's pointing tolerance per day (angle between the recorded axes divided by
//!   the days between them), or W changed by more than the rate tolerance per day, and the
//!   later record is not marked as following a manoeuvre. Key = the later record's date;
//!   margin = excess over the tolerance. SCD1's natural torque-driven drift is 0.2–0.5°/day
//!   (seed 001 Table 1), below the 0.5° tolerance, so the rule catches steps the
//!   dynamics do not explain.
//! - `missing_space_weather` ([`fill_space_weather`]): a run whose model uses TD88 needs
//!   a space-weather day the table lacks; the nearest earlier day's values (else the
//!   nearest later day's, within one solar rotation) are used instead, and the alert
//!   says which. Consecutive days with the same stand-in make one alert (key = the
//!   first missing day).

use chrono::NaiveDate;
use serde::{Deserialize, Serialize};

use crate::domain::{DailyRecord, Satellite, SpaceWeatherPeriod};
use crate::physics::frames::{angle_between_rad, unit_vector_from_ra_dec};

/// Probability of θ' outside the band above which a forecast day raises
/// `sun_aspect_may_leave_band` (5 %).
pub const BAND_EXIT_PROBABILITY_LIMIT: f64 = 0.05;

/// Growth of the probability of θ' outside the band within which a night's revised
/// forecast of an acknowledged `sun_aspect_may_leave_band` counts as the same (5 points,
/// the probability that raises the alert): every new record revises the forecast.
pub const BAND_EXIT_PROBABILITY_REVISION: f64 = BAND_EXIT_PROBABILITY_LIMIT;

/// What an alert is about.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    Serialize,
    Deserialize,
    utoipa::ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum AlertKind {
    /// Predicted θ' outside the band.
    SunAspectOutOfBand,
    /// Days without a record.
    MissingRecord,
    /// Recorded θ' inconsistent with the recorded axis.
    RecordSunAspectInconsistent,
    /// A day-to-day jump above tolerance not marked as a manoeuvre.
    UnmarkedJump,
    /// The predicted probability of θ' outside the band exceeds 5 % on a forecast day.
    SunAspectMayLeaveBand,
    /// Days a run needs space weather for are not in the table; another day's values
    /// were used.
    MissingSpaceWeather,
    /// The daily-update prediction missed a record by more than the precision required
    /// of it (θ above the pointing tolerance or |ΔW| above the spin-rate tolerance).
    PredictionErrorExceeded,
}

impl AlertKind {
    /// Every kind.
    pub const ALL: [AlertKind; 7] = [
        AlertKind::SunAspectOutOfBand,
        AlertKind::MissingRecord,
        AlertKind::RecordSunAspectInconsistent,
        AlertKind::UnmarkedJump,
        AlertKind::SunAspectMayLeaveBand,
        AlertKind::MissingSpaceWeather,
        AlertKind::PredictionErrorExceeded,
    ];

    /// The stored and wire spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            AlertKind::SunAspectOutOfBand => "sun_aspect_out_of_band",
            AlertKind::MissingRecord => "missing_record",
            AlertKind::RecordSunAspectInconsistent => "record_sun_aspect_inconsistent",
            AlertKind::UnmarkedJump => "unmarked_jump",
            AlertKind::SunAspectMayLeaveBand => "sun_aspect_may_leave_band",
            AlertKind::MissingSpaceWeather => "missing_space_weather",
            AlertKind::PredictionErrorExceeded => "prediction_error_exceeded",
        }
    }

    /// `constraint` (a broken constraint: θ' outside the band, predicted or recorded, or
    /// a prediction that missed its record beyond the required precision) or `data` (a
    /// problem with the records).
    pub fn category(self) -> &'static str {
        match self {
            AlertKind::SunAspectOutOfBand
            | AlertKind::SunAspectMayLeaveBand
            | AlertKind::PredictionErrorExceeded => "constraint",
            _ => "data",
        }
    }

    /// Whether its alerts are found on the days of the job's window of records (every
    /// data alert, and a prediction's misses of the records), so that a job whose window
    /// no longer reaches an alert's first day cannot tell that it is over; the forecast's
    /// alerts are found again, or not, by every job.
    pub fn found_in_records_window(self) -> bool {
        self.category() == "data" || self == AlertKind::PredictionErrorExceeded
    }

    /// Whether an alert of this kind is a run of consecutive days (a gap in the records,
    /// inconsistent records, days without space weather), which a later job may see only
    /// in part (its data window's start cuts the run) and which then stays the same alert.
    pub fn spans_days(self) -> bool {
        matches!(
            self,
            AlertKind::MissingRecord
                | AlertKind::RecordSunAspectInconsistent
                | AlertKind::MissingSpaceWeather
                | AlertKind::PredictionErrorExceeded
        )
    }

    /// Parses [`AlertKind::as_str`]'s spelling.
    pub fn parse(s: &str) -> Option<AlertKind> {
        AlertKind::ALL.into_iter().find(|k| k.as_str() == s)
    }
}

/// A day of a prediction run, as the alert rules read it (a view of the engine's row).
#[derive(Debug, Clone, PartialEq)]
pub struct DayView {
    /// Day (00:00 UTC).
    pub date: NaiveDate,
    /// Predicted θ' (deg).
    pub sun_aspect_deg: f64,
    /// A forecast row (no record that day).
    pub is_forecast: bool,
    /// Recorded θ' (deg), if any.
    pub rec_sun_aspect_deg: Option<f64>,
    /// θ' of the recorded axis with our Sun (deg), if any.
    pub rec_axis_sun_aspect_deg: Option<f64>,
    /// The engine's `record_sun_aspect_inconsistent` flag.
    pub record_sun_aspect_inconsistent: bool,
    /// σ of the predicted θ' (deg), for models that give an uncertainty.
    pub sun_aspect_sigma_deg: Option<f64>,
    /// Probability that θ' lies outside the band, for models that give an uncertainty.
    pub sun_aspect_out_of_band_probability: Option<f64>,
    /// Pointing error θ against the record (deg), on a record's day.
    pub pointing_error_deg: Option<f64>,
    /// W predicted − recorded (rpm), on a record's day.
    pub d_w_rpm: Option<f64>,
    /// The record follows an attitude manoeuvre (the prediction could not know of it).
    pub manoeuvre: bool,
    /// The engine's `pointing_error_exceeded` flag.
    pub pointing_error_exceeded: bool,
    /// The engine's `spin_rate_error_exceeded` flag.
    pub spin_rate_error_exceeded: bool,
}

/// An alert the rules raise (before it is stored and de-duplicated).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AlertCandidate {
    /// What it is about.
    pub kind: AlertKind,
    /// De-duplication key within (satellite, kind).
    pub key: String,
    /// First date concerned.
    pub first_date: NaiveDate,
    /// Last date concerned.
    pub last_date: NaiveDate,
    /// The constraint or rule, e.g. "sun_aspect_deg in [60, 90]".
    pub constraint: String,
    /// How far beyond the limit (deg, > 0), for angle rules.
    pub margin_deg: Option<f64>,
    /// How far beyond the limit (rpm, > 0), for spin-rate rules.
    pub margin_rpm: Option<f64>,
    /// The offending value (θ' on the first date, the jump …).
    pub value: Option<f64>,
    /// One line for people.
    pub message: String,
    /// For a forecast's alert, how much its measure must grow beyond the acknowledged one
    /// to count as worse (the measure's unit): a forecast is revised every night by a new
    /// record, and the horizon reaches a day further, and a change within the attitude's
    /// required precision tells nothing new. Its first date, interpolated to within a day,
    /// then counts as earlier only by more than [`FORECAST_FIRST_DATE_SLACK_DAYS`].
    /// `None`: any growth beyond rounding ([`MEASURE_RELATIVE_TOLERANCE`]) and any earlier
    /// day, for alerts computed from the records themselves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub worse_beyond: Option<f64>,
}

impl AlertCandidate {
    /// How bad the alert is beyond an angle limit, or by its value: its angle margin when
    /// it has one (`sun_aspect_out_of_band`: depth outside the band; the data rules'
    /// excess over an angle tolerance), none when its only margin is a spin rate's (that
    /// one is compared apart, in rpm: [`AlertStanding::margin_rpm`]), else its value
    /// (`sun_aspect_may_leave_band`: the probability). A `missing_record` gap has none:
    /// the days it counts grow by the calendar while it goes on, which tells an operator
    /// who acknowledged it nothing new (a gap that starts earlier still does, by its first
    /// date). [`alert_measure`] is the same rule for a stored alert.
    pub fn measure(&self) -> Option<f64> {
        alert_measure(self.kind, self.margin_deg, self.margin_rpm, self.value)
    }

    /// Its first date and measure, as an acknowledgement covers them.
    pub fn standing(&self) -> AlertStanding {
        AlertStanding {
            first_date: self.first_date,
            measure: self.measure(),
            margin_rpm: self.margin_rpm,
        }
    }

    /// Worse than `acknowledged`: its first date came earlier (the violation or the gap
    /// begins sooner; for a forecast's alert by more than
    /// [`FORECAST_FIRST_DATE_SLACK_DAYS`]), or its measure grew beyond the acknowledged
    /// one by more than [`worse_beyond`] (else beyond rounding,
    /// [`MEASURE_RELATIVE_TOLERANCE`]), or it has a measure where the acknowledged one had
    /// none. A band exit acknowledged at 0.9° beyond the band comes back once the forecast
    /// says more than 1.4° (SCD1's 0.5° precision), whether a revision or the days the
    /// horizon adds take it there: the night's new day alone does not. The same or better
    /// (a later first date, a smaller measure) is not worse. An alert's kind, and so its
    /// category, never changes for a stored alert; there is no other severity to compare.
    ///
    /// [`worse_beyond`]: AlertCandidate::worse_beyond
    pub fn is_worse_than(&self, acknowledged: &AlertStanding) -> bool {
        let date_slack_days = if self.worse_beyond.is_some() {
            FORECAST_FIRST_DATE_SLACK_DAYS
        } else {
            0
        };
        if (acknowledged.first_date - self.first_date).num_days() > date_slack_days {
            return true;
        }
        let grew = |now: Option<f64>, then: Option<f64>, tolerance: Option<f64>| match (now, then) {
            (Some(now), Some(then)) => {
                let tolerance = tolerance.unwrap_or_else(|| {
                    MEASURE_RELATIVE_TOLERANCE * then.abs().max(f64::MIN_POSITIVE)
                });
                now - then > tolerance
            }
            (Some(_), None) => true,
            (None, _) => false,
        };
        grew(self.measure(), acknowledged.measure, self.worse_beyond)
            || grew(self.margin_rpm, acknowledged.margin_rpm, None)
    }
}

/// Days by which a forecast alert's first date may move earlier and still count as the
/// acknowledged finding: the band crossing is interpolated between daily predictions,
/// and a revision within the required precision moves a crossing near midnight to the
/// day before.
pub const FORECAST_FIRST_DATE_SLACK_DAYS: i64 = 1;

/// How bad an alert of `kind` with `margin_deg` (beyond an angle limit), `margin_rpm`
/// (beyond a spin-rate limit) and `value` is: [`AlertCandidate::measure`]'s rule, for a
/// candidate and a stored alert alike.
pub fn alert_measure(
    kind: AlertKind,
    margin_deg: Option<f64>,
    margin_rpm: Option<f64>,
    value: Option<f64>,
) -> Option<f64> {
    if kind == AlertKind::MissingRecord {
        return None;
    }
    match (margin_deg, margin_rpm) {
        (Some(deg), _) => Some(deg),
        (None, Some(_)) => None,
        (None, None) => value,
    }
}

/// The unit of an alert's `value`, by its kind and whether it broke an angle limit (has a
/// `margin_deg`): θ' or a recorded inconsistency in `deg`; the worst pointing error θ in
/// `deg`, else the worst |ΔW| in `rpm` (`prediction_error_exceeded`); the axis's change in
/// `deg/day`, else W's in `rpm/day` (`unmarked_jump`); the days without a record in `days`;
/// a probability in `probability` (0–1, `sun_aspect_may_leave_band`). `None` for a kind
/// without a value (`missing_space_weather`).
pub fn value_unit(kind: AlertKind, broke_angle_limit: bool) -> Option<&'static str> {
    match kind {
        AlertKind::SunAspectOutOfBand | AlertKind::RecordSunAspectInconsistent => Some("deg"),
        AlertKind::PredictionErrorExceeded => Some(if broke_angle_limit { "deg" } else { "rpm" }),
        AlertKind::UnmarkedJump => Some(if broke_angle_limit {
            "deg/day"
        } else {
            "rpm/day"
        }),
        AlertKind::MissingRecord => Some("days"),
        AlertKind::SunAspectMayLeaveBand => Some("probability"),
        AlertKind::MissingSpaceWeather => None,
    }
}

/// Relative change of an alert's measure below which a later finding counts as the same
/// (a night computed again gives the same numbers up to rounding).
pub const MEASURE_RELATIVE_TOLERANCE: f64 = 1e-9;

/// What an operator acknowledged of an alert: its first date, its measure
/// ([`AlertCandidate::measure`]) and its spin-rate margin at that time.
/// [`AlertCandidate::is_worse_than`] decides whether the acknowledgement still covers a
/// later finding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlertStanding {
    /// First date concerned.
    pub first_date: NaiveDate,
    /// How bad ([`AlertCandidate::measure`]).
    pub measure: Option<f64>,
    /// How far beyond a spin-rate limit (rpm), compared apart from the measure: an
    /// `unmarked_jump` or a `prediction_error_exceeded` may break the angle tolerance,
    /// the spin-rate one, or both, from one night to the next.
    pub margin_rpm: Option<f64>,
}

/// A day of the band rule: θ' at 00:00 UTC of `date` — of the recorded axis on a
/// record's day (what was determined, with our Sun; the forecast starts from it), else the
/// prediction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandDay {
    /// Day (00:00 UTC).
    pub date: NaiveDate,
    /// θ' (deg).
    pub sun_aspect_deg: f64,
    /// From a record (θ' of the recorded axis), not a prediction.
    pub recorded: bool,
}

impl BandDay {
    /// The band rule's day of a run's row: θ' of the recorded axis on a record's day (the
    /// prediction's θ' when the row has none), else the predicted θ'.
    pub fn of(row: &DayView) -> BandDay {
        let recorded = !row.is_forecast;
        BandDay {
            date: row.date,
            sun_aspect_deg: if recorded {
                row.rec_axis_sun_aspect_deg.unwrap_or(row.sun_aspect_deg)
            } else {
                row.sun_aspect_deg
            },
            recorded,
        }
    }
}

/// Constraint violations of a run's rows: `sun_aspect_out_of_band` when θ' is outside
/// the band on the latest record's day (and the days of records before it that are
/// outside too: "outside since …") or on a forecast day after it, and
/// `sun_aspect_may_leave_band` ([`band_exit_probability_alert`]).
///
/// The alert's days are the run of record days outside the band that ends on the latest
/// record, then the forecast days outside. Its first date is the day θ' crosses the edge:
/// interpolated ([`band_edge_crossing`]) when the day before the first day outside is
/// inside the band, else the first day outside. Its value is θ' on that first day outside,
/// its margin the worst excess over its days. A satellite
/// measured outside the band stays in the same alert from the day it left, however the
/// forecast moves.
pub fn constraint_alerts(satellite: &Satellite, rows: &[DayView]) -> Vec<AlertCandidate> {
    let (lo, hi) = (satellite.sun_aspect_min_deg, satellite.sun_aspect_max_deg);
    let excess = |t: f64| satellite.sun_aspect_outside_band_deg(t);
    let days: Vec<BandDay> = rows.iter().map(BandDay::of).collect();
    let is_out = |d: &BandDay| excess(d.sun_aspect_deg) > 0.0;
    let latest_record = days.iter().rposition(|d| d.recorded);
    // the records outside the band that run back from the latest record's day, to the
    // latest record inside it: a day without a record (a gap, or a prediction between
    // records) neither ends nor extends the run — what was measured decides
    let mut since = None;
    if let Some(latest) = latest_record {
        for i in (0..=latest).rev().filter(|&i| days[i].recorded) {
            if !is_out(&days[i]) {
                break;
            }
            since = Some(i);
        }
    }
    let after_records = latest_record.map_or(0, |i| i + 1);
    let forecast_out: Vec<&BandDay> = days[after_records..]
        .iter()
        .filter(|d| !d.recorded && is_out(d))
        .collect();
    let measured_out: Vec<&BandDay> = match (since, latest_record) {
        (Some(first), Some(latest)) => days[first..=latest].iter().filter(|d| d.recorded).collect(),
        _ => Vec::new(),
    };
    let outside: Vec<&BandDay> = measured_out.iter().copied().chain(forecast_out).collect();
    let recorded_outside_since = since.map(|i| days[i].date);
    let mut out = band_exit_probability_alert(satellite, rows, recorded_outside_since);
    let (Some(&first), Some(&last)) = (outside.first(), outside.last()) else {
        return out;
    };
    let worst = outside
        .iter()
        .map(|d| excess(d.sun_aspect_deg))
        .fold(0.0_f64, f64::max);
    let side = if first.sun_aspect_deg > hi {
        "above the maximum"
    } else {
        "below the minimum"
    };
    let first_index = since.unwrap_or_else(|| {
        days.iter()
            .position(|d| d == first)
            .unwrap_or(after_records)
    });
    // The day before the first one outside, when it is inside: θ' crosses the edge
    // during that day, not at 00:00 of the next.
    let day_before = first_index
        .checked_sub(1)
        .map(|i| &days[i])
        .filter(|d| d.date.succ_opt() == Some(first.date) && !is_out(d));
    let crossing = day_before.and_then(|inside| band_edge_crossing(satellite, inside, first));
    let what = if first.recorded {
        "θ' of the recorded axis"
    } else {
        "θ'"
    };
    let between = match (day_before.map(|d| d.recorded), first.recorded) {
        (Some(true), true) => "the records",
        (Some(true), false) => "the latest record and the forecast",
        (Some(false), true) => "the prediction and the record",
        _ => "the daily predictions",
    };
    let (first_date, when) = match crossing {
        Some(t) => (
            t.date(),
            format!(
                "on {} near {} UTC (interpolated between {between}; {what} = {:.3}° at 00:00 UTC of {}, {side})",
                t.date(),
                t.format("%H:%M"),
                first.sun_aspect_deg,
                first.date
            ),
        ),
        None => (
            first.date,
            format!(
                "by 00:00 UTC of {} ({what} = {:.3}°, {side})",
                first.date, first.sun_aspect_deg
            ),
        ),
    };
    let forecast_days = outside.iter().filter(|d| !d.recorded).count();
    let message = match measured_out.last() {
        Some(latest) => format!(
            "{}: the solar aspect is outside the {lo}°–{hi}° band: it left it {when}; θ' of the \
             recorded axis = {:.3}° on {}, the latest record ({} record day(s) outside); \
             {forecast_days} forecast day(s) outside, worst {worst:.3}° beyond the band",
            satellite.name,
            latest.sun_aspect_deg,
            latest.date,
            measured_out.len(),
        ),
        None => format!(
            "{}: predicted solar aspect leaves the {lo}°–{hi}° band {when}; \
             {forecast_days} forecast day(s) outside, worst {worst:.3}° beyond the band",
            satellite.name,
        ),
    };
    out.insert(
        0,
        AlertCandidate {
            kind: AlertKind::SunAspectOutOfBand,
            key: "forecast".into(),
            first_date,
            last_date: last.date,
            constraint: format!("sun_aspect_deg in [{lo}, {hi}]"),
            margin_deg: Some(worst),
            margin_rpm: None,
            value: Some(first.sun_aspect_deg),
            message,
            worse_beyond: Some(satellite.pointing_tolerance_deg),
        },
    );
    out
}

/// When θ' reaches the band's edge between `inside` (00:00 UTC of its day, θ' in the
/// band) and `outside` (00:00 UTC of the next day, beyond the edge): θ' is taken linear
/// over the day, t = t_in + (edge − θ'_in) / (θ'_out − θ'_in) · 1 day, to the minute. θ'
/// moves by at most about a degree a day (the Sun's motion and the axis's drift), so the
/// chord is within minutes of the true crossing. `None` when the two days are not one day
/// apart or `outside` is not beyond the edge.
pub fn band_edge_crossing(
    satellite: &Satellite,
    inside: &BandDay,
    outside: &BandDay,
) -> Option<chrono::NaiveDateTime> {
    if inside.date.succ_opt() != Some(outside.date) {
        return None;
    }
    let edge_deg = if outside.sun_aspect_deg > satellite.sun_aspect_max_deg {
        satellite.sun_aspect_max_deg
    } else if outside.sun_aspect_deg < satellite.sun_aspect_min_deg {
        satellite.sun_aspect_min_deg
    } else {
        return None;
    };
    let fraction = ((edge_deg - inside.sun_aspect_deg)
        / (outside.sun_aspect_deg - inside.sun_aspect_deg))
        .clamp(0.0, 1.0);
    let minutes = (fraction * 1440.0).round() as i64;
    Some(inside.date.and_time(chrono::NaiveTime::MIN) + chrono::Duration::minutes(minutes))
}

/// `sun_aspect_may_leave_band`: the first forecast day whose probability of θ' outside
/// the band exceeds [`BAND_EXIT_PROBABILITY_LIMIT`] (none when no row carries one). When
/// the records are already outside the band (`recorded_outside_since`, the first of the
/// run of record days outside that ends on the latest), θ' has left it: the message says
/// so and gives the probability that it is still outside on that forecast day.
fn band_exit_probability_alert(
    satellite: &Satellite,
    rows: &[DayView],
    recorded_outside_since: Option<NaiveDate>,
) -> Vec<AlertCandidate> {
    let (lo, hi) = (satellite.sun_aspect_min_deg, satellite.sun_aspect_max_deg);
    let above: Vec<(&DayView, f64)> = rows
        .iter()
        .filter(|r| r.is_forecast)
        .filter_map(|r| Some((r, r.sun_aspect_out_of_band_probability?)))
        .filter(|(_, p)| *p > BAND_EXIT_PROBABILITY_LIMIT)
        .collect();
    let (Some(&(first, p)), Some(&(last, _))) = (above.first(), above.last()) else {
        return Vec::new();
    };
    let worst = above.iter().map(|(_, p)| *p).fold(0.0_f64, f64::max);
    let sigma = first
        .sun_aspect_sigma_deg
        .map_or_else(String::new, |s| format!(" ± {s:.3}° (1σ)"));
    vec![AlertCandidate {
        kind: AlertKind::SunAspectMayLeaveBand,
        key: "forecast".into(),
        first_date: first.date,
        last_date: last.date,
        constraint: format!(
            "P(sun_aspect_deg outside [{lo}, {hi}]) <= {BAND_EXIT_PROBABILITY_LIMIT}"
        ),
        margin_deg: None,
        margin_rpm: None,
        value: Some(p),
        message: format!(
            "{}: {} (predicted θ' = {:.3}°{sigma}); {} forecast day(s) above {:.0} %, at most {:.2}",
            satellite.name,
            match recorded_outside_since {
                Some(since) => format!(
                    "θ' is outside its {lo}°–{hi}° band (recorded since {since}) and is still outside on {} with probability {p:.2}",
                    first.date
                ),
                None => format!(
                    "θ' may leave its {lo}°–{hi}° band on {} with probability {p:.2}",
                    first.date
                ),
            },
            first.sun_aspect_deg,
            above.len(),
            BAND_EXIT_PROBABILITY_LIMIT * 100.0,
            worst
        ),
        worse_beyond: Some(BAND_EXIT_PROBABILITY_REVISION),
    }]
}

/// `prediction_error_exceeded`: record days from `first_day` on where the daily-update
/// prediction (from the record before: the day before, or the latest record before a gap,
/// which the message names) missed the record beyond the precision
/// required of it — the engine's flags: the pointing error θ above the satellite's
/// pointing tolerance, or |ΔW| above its spin-rate tolerance (0.5° and 0.5 rpm for SCD1
/// and SCD2, seed 001 §3.7). A record marked as following a manoeuvre is left out: the
/// prediction could not know of the manoeuvre. Consecutive days make one alert (key = its
/// first day, [`AlertKind::spans_days`]); its margins are the worst excesses of θ (deg)
/// and of |ΔW| (rpm) over the tolerances, its value the worst θ (else the worst |ΔW|) —
/// so that an operator sees at once when the forecast has stopped holding to the
/// required precision.
pub fn prediction_error_alerts(
    satellite: &Satellite,
    rows: &[DayView],
    first_day: NaiveDate,
) -> Vec<AlertCandidate> {
    let missed: Vec<&DayView> = rows
        .iter()
        .filter(|r| !r.is_forecast && !r.manoeuvre && r.date >= first_day)
        .filter(|r| r.pointing_error_exceeded || r.spin_rate_error_exceeded)
        .collect();
    // the record each day's prediction started from (the run's record before it)
    let previous_record = |date: NaiveDate| {
        rows.iter()
            .filter(|r| !r.is_forecast && r.date < date)
            .map(|r| r.date)
            .next_back()
    };
    let mut out = Vec::new();
    let mut start = 0;
    while start < missed.len() {
        let mut end = start;
        while end + 1 < missed.len() && missed[end].date.succ_opt() == Some(missed[end + 1].date) {
            end += 1;
        }
        let group = &missed[start..=end];
        out.push(prediction_error_alert(satellite, group, &previous_record));
        start = end + 1;
    }
    out
}

/// One `prediction_error_exceeded` alert over consecutive missed days (not empty).
fn prediction_error_alert(
    satellite: &Satellite,
    group: &[&DayView],
    previous_record: &dyn Fn(NaiveDate) -> Option<NaiveDate>,
) -> AlertCandidate {
    let worst = |value: fn(&DayView) -> Option<f64>, flagged: fn(&DayView) -> bool| {
        group
            .iter()
            .filter(|r| flagged(r))
            .filter_map(|r| Some((r.date, value(r)?)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
    };
    let theta = worst(|r| r.pointing_error_deg, |r| r.pointing_error_exceeded);
    let dw = worst(|r| r.d_w_rpm.map(f64::abs), |r| r.spin_rate_error_exceeded);
    let (tol_deg, tol_rpm) = (
        satellite.pointing_tolerance_deg,
        satellite.spin_rate_tolerance_rpm,
    );
    let (first, last) = (group[0].date, group[group.len() - 1].date);
    let days = if first == last {
        format!("the record of {first}")
    } else {
        format!("{} records, {first} to {last}", group.len())
    };
    // a prediction over more than a day, after days without a record, says so
    let lead = |date: NaiveDate| match previous_record(date) {
        Some(from) if (date - from).num_days() > 1 => format!(
            ", a {}-day prediction from the record of {from}",
            (date - from).num_days()
        ),
        _ => String::new(),
    };
    let mut worst_text = Vec::new();
    if let Some((date, t)) = theta {
        worst_text.push(format!(
            "θ = {t:.3}° on {date} (tolerance {tol_deg}°{})",
            lead(date)
        ));
    }
    if let Some((date, w)) = dw {
        worst_text.push(format!(
            "|ΔW| = {w:.3} rpm on {date} (tolerance {tol_rpm} rpm{})",
            lead(date)
        ));
    }
    AlertCandidate {
        kind: AlertKind::PredictionErrorExceeded,
        key: first.to_string(),
        first_date: first,
        last_date: last,
        constraint: format!(
            "pointing error θ <= {tol_deg}° and |ΔW| <= {tol_rpm} rpm of the daily-update \
             prediction against the record"
        ),
        margin_deg: theta.map(|(_, t)| t - tol_deg),
        margin_rpm: dw.map(|(_, w)| w - tol_rpm),
        value: theta.or(dw).map(|(_, v)| v),
        message: format!(
            "{}: the daily-update prediction missed {days} beyond the required precision; \
             worst {}; the records are not marked as following a manoeuvre",
            satellite.name,
            worst_text.join(", ")
        ),
        worse_beyond: None,
    }
}

/// Data problems in the records of `window` (chronological, all of one satellite) and
/// the rows of a run over them; `as_of` is the job's date.
pub fn data_alerts(
    satellite: &Satellite,
    window: &[DailyRecord],
    rows: &[DayView],
    as_of: NaiveDate,
) -> Vec<AlertCandidate> {
    let mut out = Vec::new();
    // missing days between records
    for pair in window.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        if (b.date - a.date).num_days() > 1 {
            out.push(missing(
                satellite,
                a.date.succ_opt().unwrap_or(a.date),
                b.date.pred_opt().unwrap_or(b.date),
            ));
        }
    }
    // missing days after the latest record, up to the day before the job's date
    if let Some(last) = window.last()
        && let Some(yesterday) = as_of.pred_opt()
        && yesterday > last.date
    {
        out.push(missing(
            satellite,
            last.date.succ_opt().unwrap_or(last.date),
            yesterday,
        ));
    }
    // recorded θ' inconsistent with the recorded axis (the engine's flag); consecutive
    // flagged days make one alert
    let first_day = window.first().map(|r| r.date);
    let flagged: Vec<(NaiveDate, f64, f64)> = rows
        .iter()
        .filter(|r| r.record_sun_aspect_inconsistent && Some(r.date) >= first_day)
        .filter_map(|r| Some((r.date, r.rec_sun_aspect_deg?, r.rec_axis_sun_aspect_deg?)))
        .collect();
    let mut start = 0;
    while start < flagged.len() {
        let mut end = start;
        while end + 1 < flagged.len() && (flagged[end + 1].0 - flagged[end].0).num_days() == 1 {
            end += 1;
        }
        let group = &flagged[start..=end];
        let (worst_date, rec, axis) = group
            .iter()
            .copied()
            .max_by(|a, b| (a.1 - a.2).abs().total_cmp(&(b.1 - b.2).abs()))
            .unwrap_or(group[0]);
        let diff = (rec - axis).abs();
        let (first, last) = (group[0].0, group[group.len() - 1].0);
        let days = if first == last {
            format!("the record of {first}")
        } else {
            format!("{} records, {first} to {last}", group.len())
        };
        out.push(AlertCandidate {
            kind: AlertKind::RecordSunAspectInconsistent,
            key: first.to_string(),
            first_date: first,
            last_date: last,
            constraint: format!(
                "|recorded θ' − θ' of the recorded axis| <= {RECORD_SUN_ASPECT_LIMIT_DEG}°"
            ),
            margin_deg: Some(diff - RECORD_SUN_ASPECT_LIMIT_DEG),
            margin_rpm: None,
            value: Some(diff),
            message: format!(
                "{}: recorded θ' inconsistent with the recorded axis in {days}; worst on {worst_date}: \
                 recorded {rec:.4}°, {axis:.4}° from the axis with our Sun ({diff:.3}° apart)",
                satellite.name
            ),
            worse_beyond: None,
        });
        start = end + 1;
    }
    // day-to-day jumps not marked as manoeuvres
    for pair in window.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        let Some(jump) = unmarked_jump(satellite, a, b) else {
            continue;
        };
        let axis_per_day_deg = jump.axis_per_day_deg;
        let w_per_day_rpm = jump.w_per_day_rpm;
        let (axis_exceeded, w_exceeded) = (jump.axis_exceeded, jump.w_exceeded);
        let axis_limit = format!("axis change <= {}°/day", satellite.pointing_tolerance_deg);
        let w_limit = format!("|ΔW| <= {} rpm/day", satellite.spin_rate_tolerance_rpm);
        // Both excesses when both are broken: the measure is the axis's, the spin rate's
        // margin is kept beside it.
        let (value, constraint) = match (axis_exceeded, w_exceeded) {
            (true, true) => (axis_per_day_deg, format!("{axis_limit} and {w_limit}")),
            (true, false) => (axis_per_day_deg, axis_limit),
            _ => (w_per_day_rpm, w_limit),
        };
        out.push(AlertCandidate {
            kind: AlertKind::UnmarkedJump,
            key: b.date.to_string(),
            first_date: b.date,
            last_date: b.date,
            constraint,
            margin_deg: axis_exceeded
                .then_some(axis_per_day_deg - satellite.pointing_tolerance_deg),
            margin_rpm: w_exceeded.then_some(w_per_day_rpm - satellite.spin_rate_tolerance_rpm),
            value: Some(value),
            message: format!(
                "{}: from {} to {} {}, and the record is not marked as a manoeuvre",
                satellite.name,
                a.date,
                b.date,
                jump.what(satellite)
            ),
            worse_beyond: None,
        });
    }
    out
}

/// A step between two records of a satellite that its dynamics do not explain: the
/// `unmarked_jump` rule ([`unmarked_jump`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jump {
    /// The earlier record's date.
    pub from: NaiveDate,
    /// The later record's date (the one not marked as following a manoeuvre).
    pub to: NaiveDate,
    /// The angle between the two recorded spin axes per day between them (deg/day).
    pub axis_per_day_deg: f64,
    /// |ΔW| per day between them (rpm/day).
    pub w_per_day_rpm: f64,
    /// Whether the axis change breaks the pointing tolerance.
    pub axis_exceeded: bool,
    /// Whether the spin-rate change breaks the spin-rate tolerance.
    pub w_exceeded: bool,
}

impl Jump {
    /// What jumped and by how much, against the satellite's tolerances: "the spin axis
    /// changed by 0.694°/day (tolerance 0.5°)", "… and the spin rate changed by …".
    pub fn what(&self, satellite: &Satellite) -> String {
        let axis = format!(
            "the spin axis changed by {:.3}°/day (tolerance {}°)",
            self.axis_per_day_deg, satellite.pointing_tolerance_deg
        );
        let w = format!(
            "the spin rate changed by {:.3} rpm/day (tolerance {} rpm)",
            self.w_per_day_rpm, satellite.spin_rate_tolerance_rpm
        );
        match (self.axis_exceeded, self.w_exceeded) {
            (true, true) => format!("{axis} and {w}"),
            (true, false) => axis,
            _ => w,
        }
    }
}

/// The `unmarked_jump` rule between the records `a` and `b` (`a` earlier): the spin
/// axis moved by more than the satellite's pointing tolerance per day (the angle between
/// the recorded axes divided by the days between them), or W changed by more than the
/// rate tolerance per day, and `b` is not marked as following an attitude manoeuvre.
/// `None` when the step is within the tolerances or `b` is so marked.
pub fn unmarked_jump(satellite: &Satellite, a: &DailyRecord, b: &DailyRecord) -> Option<Jump> {
    if b.attitude_manoeuvre {
        return None;
    }
    let days = (b.date - a.date).num_days().max(1) as f64;
    let va = unit_vector_from_ra_dec(a.alpha_deg.to_radians(), a.delta_deg.to_radians());
    let vb = unit_vector_from_ra_dec(b.alpha_deg.to_radians(), b.delta_deg.to_radians());
    let axis_per_day_deg = angle_between_rad(&va, &vb).to_degrees() / days;
    let w_per_day_rpm = (b.w_rpm - a.w_rpm).abs() / days;
    let axis_exceeded = satellite.pointing_exceeded(axis_per_day_deg);
    let w_exceeded = satellite.spin_rate_exceeded(w_per_day_rpm);
    (axis_exceeded || w_exceeded).then_some(Jump {
        from: a.date,
        to: b.date,
        axis_per_day_deg,
        w_per_day_rpm,
        axis_exceeded,
        w_exceeded,
    })
}

/// A record of an import that its satellite's dynamics cannot explain beside a
/// neighbouring record: the nightly `unmarked_jump` rule (`rules::alerts::unmarked_jump`), said at the
/// import. The record is kept (a real unmarked step happens); typical causes of a false
/// one are α/δ in radians, δ with its sign swapped, W in rad/s.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct RecordJumpWarning {
    /// The imported record's date.
    #[schema(value_type = String, format = Date, example = "1993-09-03")]
    pub date: NaiveDate,
    /// The neighbouring record it was compared with: the stored record just before or
    /// just after it, or another record of the same import.
    #[schema(value_type = String, format = Date, example = "1993-09-02")]
    pub neighbour: NaiveDate,
    /// The spin axis moved by more than the pointing tolerance per day.
    pub axis_jumped: bool,
    /// The spin rate changed by more than the spin-rate tolerance per day.
    pub spin_rate_jumped: bool,
    /// The angle between the two recorded spin axes per day between them (deg/day).
    pub axis_change_deg_per_day: f64,
    /// The satellite's pointing tolerance (deg/day here).
    pub pointing_tolerance_deg: f64,
    /// |ΔW| per day between the two records (rpm/day).
    pub spin_rate_change_rpm_per_day: f64,
    /// The satellite's spin-rate tolerance (rpm/day here).
    pub spin_rate_tolerance_rpm: f64,
    /// What jumped, by how much, against which neighbour.
    pub message: String,
    /// Whether the later record should be marked as following an attitude manoeuvre, and
    /// what else to check.
    pub hint: String,
}

/// The [`RecordJumpWarning`]s of an import: `window` is the satellite's stored records
/// after the import, by date, from the record just before the first imported date to the
/// record just after the last; `imported` the dates of the import. Every pair of
/// consecutive records of which one is imported goes through [`unmarked_jump`]; the
/// warning is on the imported record (the later one when both are).
pub fn import_jump_warnings(
    satellite: &Satellite,
    window: &[DailyRecord],
    imported: &std::collections::BTreeSet<NaiveDate>,
) -> Vec<RecordJumpWarning> {
    let mut out = Vec::new();
    for pair in window.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        let (b_imported, a_imported) = (imported.contains(&b.date), imported.contains(&a.date));
        if !a_imported && !b_imported {
            continue;
        }
        let Some(jump) = unmarked_jump(satellite, a, b) else {
            continue;
        };
        let (date, neighbour, side) = if b_imported {
            (b.date, a.date, "the record before it")
        } else {
            (a.date, b.date, "the record after it")
        };
        out.push(RecordJumpWarning {
            date,
            neighbour,
            axis_jumped: jump.axis_exceeded,
            spin_rate_jumped: jump.w_exceeded,
            axis_change_deg_per_day: jump.axis_per_day_deg,
            pointing_tolerance_deg: satellite.pointing_tolerance_deg,
            spin_rate_change_rpm_per_day: jump.w_per_day_rpm,
            spin_rate_tolerance_rpm: satellite.spin_rate_tolerance_rpm,
            message: format!(
                "{date}: from {} to {} {} against {side}, {neighbour}",
                a.date,
                b.date,
                jump.what(satellite)
            ),
            hint: format!(
                "the record of {b} is not marked as following an attitude manoeuvre: if one \
                 happened between {a} and {b}, mark it (attitude_manoeuvre = true); if not, \
                 check both records: α and δ in degrees (not radians), the sign of δ, W in rpm \
                 (not rad/s)",
                a = a.date,
                b = b.date
            ),
        });
    }
    out
}

/// The limit of the engine's `record_sun_aspect_inconsistent` flag (deg).
pub const RECORD_SUN_ASPECT_LIMIT_DEG: f64 = crate::predict::RECORD_SUN_ASPECT_CONSISTENCY_DEG;

fn missing(satellite: &Satellite, first: NaiveDate, last: NaiveDate) -> AlertCandidate {
    let days = (last - first).num_days() + 1;
    AlertCandidate {
        kind: AlertKind::MissingRecord,
        key: first.to_string(),
        first_date: first,
        last_date: last,
        constraint: "one record per day".into(),
        margin_deg: None,
        margin_rpm: None,
        value: Some(days as f64),
        message: if days == 1 {
            format!("{}: no record for {first}", satellite.name)
        } else {
            format!(
                "{}: no record for {days} days, {first} to {last}",
                satellite.name
            )
        },
        worse_beyond: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::OrbitalElementsDeg;

    pub(crate) fn satellite(lo: f64, hi: f64) -> Satellite {
        Satellite {
            name: "TEST".into(),
            norad_id: None,
            international_designator: None,
            inertia_kg_m2: [9.0, 9.0, 12.0],
            mass_kg: None,
            static_margin_m: [0.0, 0.0, 0.1],
            cross_section_m2: 1.0,
            drag_coefficient: 2.2,
            eddy_coefficient_m4_ohm: 0.0,
            sun_aspect_min_deg: lo,
            sun_aspect_max_deg: hi,
            pointing_tolerance_deg: 0.5,
            spin_rate_tolerance_rpm: 0.5,
            reference_elements: OrbitalElementsDeg {
                a_m: 7.1e6,
                e: 0.001,
                i_deg: 25.0,
                raan_deg: 0.0,
                argp_deg: 0.0,
                mean_anomaly_deg: 0.0,
            },
            reference_epoch: "1993-08-31T00:00:00".parse().unwrap(),
            active: true,
        }
    }

    fn d(s: &str) -> NaiveDate {
        s.parse().unwrap()
    }

    fn rec(date: &str, alpha_deg: f64, delta_deg: f64, w_rpm: f64, manoeuvre: bool) -> DailyRecord {
        DailyRecord {
            attitude_manoeuvre: manoeuvre,
            ..DailyRecord::axis_and_spin(d(date), alpha_deg, delta_deg, w_rpm)
        }
    }

    fn forecast_day(date: &str, sun_aspect_deg: f64) -> DayView {
        DayView {
            date: d(date),
            sun_aspect_deg,
            is_forecast: true,
            rec_sun_aspect_deg: None,
            rec_axis_sun_aspect_deg: None,
            record_sun_aspect_inconsistent: false,
            sun_aspect_sigma_deg: None,
            sun_aspect_out_of_band_probability: None,
            pointing_error_deg: None,
            d_w_rpm: None,
            manoeuvre: false,
            pointing_error_exceeded: false,
            spin_rate_error_exceeded: false,
        }
    }

    /// A `record_sun_aspect_inconsistent` finding from `first` with margin `margin` (deg;
    /// none: a finding without a measure).
    fn records_finding(first: &str, margin: Option<f64>) -> AlertCandidate {
        AlertCandidate {
            kind: AlertKind::RecordSunAspectInconsistent,
            key: first.into(),
            first_date: d(first),
            last_date: d("2002-01-05"),
            constraint: "|recorded θ' − θ' of the recorded axis| <= 0.5°".into(),
            margin_deg: margin,
            margin_rpm: None,
            value: None,
            message: String::new(),
            worse_beyond: None,
        }
    }

    #[test]
    fn a_finding_is_worse_than_acknowledged_when_it_starts_earlier_or_its_measure_grows() {
        let acked = records_finding("2002-01-01", Some(0.086)).standing();
        let at = records_finding;
        // the same finding again, and a better one, stay covered
        assert!(!at("2002-01-01", Some(0.086)).is_worse_than(&acked));
        assert!(!at("2002-01-01", Some(0.086 * (1.0 + 1e-12))).is_worse_than(&acked));
        assert!(!at("2002-01-02", Some(0.05)).is_worse_than(&acked));
        assert!(!at("2002-01-01", None).is_worse_than(&acked));
        // an earlier first day, a larger measure, or a measure where there was none
        assert!(at("2001-12-30", Some(0.086)).is_worse_than(&acked));
        assert!(at("2001-12-30", Some(0.723)).is_worse_than(&acked));
        assert!(at("2002-01-01", Some(0.723)).is_worse_than(&acked));
        assert!(at("2002-01-03", Some(0.723)).is_worse_than(&acked));
        let without = at("2002-01-01", None).standing();
        assert!(at("2002-01-01", Some(0.1)).is_worse_than(&without));
    }

    /// The band exit a night's seven-day forecast from `first` (a day of March 2002) finds
    /// with θ' = `theta_deg(day)`.
    fn band_exit(first: u32, theta_deg: impl Fn(u32) -> f64) -> AlertCandidate {
        let rows: Vec<DayView> = (first..first + 7)
            .map(|day| forecast_day(&format!("2002-03-{day:02}"), theta_deg(day)))
            .collect();
        // SCD1's band, 60°–90°; the test satellite's angles are required to 0.5°.
        let out = constraint_alerts(&satellite(60.0, 90.0), &rows);
        assert_eq!(out.len(), 1, "{out:?}");
        out.into_iter().next().unwrap()
    }

    #[test]
    fn a_finding_that_breaks_the_other_tolerance_is_compared_in_its_own_unit() {
        let jump = |deg: Option<f64>, rpm: Option<f64>| AlertCandidate {
            kind: AlertKind::UnmarkedJump,
            margin_deg: deg,
            margin_rpm: rpm,
            value: Some(0.5 + deg.unwrap_or(0.0)),
            ..records_finding("2002-01-01", None)
        };
        // acknowledged for W alone (0.8 rpm beyond): an angle margin of 0.1° later is a
        // margin where there was none, not 0.1 against 0.8
        let w_only = jump(None, Some(0.8)).standing();
        assert_eq!(w_only.measure, None);
        assert!(jump(Some(0.1), None).is_worse_than(&w_only));
        assert!(!jump(None, Some(0.8)).is_worse_than(&w_only));
        // acknowledged for both: W growing is worse, the axis alone the same is not
        let both = jump(Some(0.136), Some(0.01)).standing();
        assert!(jump(Some(0.136), Some(1.8)).is_worse_than(&both));
        assert!(!jump(Some(0.136), Some(0.01)).is_worse_than(&both));
        assert!(!jump(Some(0.1), None).is_worse_than(&both));
    }

    #[test]
    fn an_acknowledged_band_exit_comes_back_once_deeper_by_the_precision_or_days_sooner() {
        // θ' leaves the band on 9 March and goes on rising 0.2° a day.
        let rising = |day: u32| 89.9 + 0.2 * (f64::from(day) - 9.0);
        let night1 = band_exit(8, rising);
        assert_eq!(night1.first_date, d("2002-03-09"));
        assert_eq!(night1.last_date, d("2002-03-14"));
        let acked = night1.standing();
        // The next nights' horizons reach deeper days, and a revision adds 0.15°: within
        // the 0.5° precision of what was acknowledged (0.9° beyond the band) …
        let night2 = band_exit(9, |day| rising(day) + 0.15);
        assert!(night2.measure() > acked.measure);
        assert!(!night2.is_worse_than(&acked), "{night2:?}");
        assert!(!band_exit(10, rising).is_worse_than(&acked));
        // … until the exit is deeper by more than it: 1.5° beyond on 17 March.
        assert!(band_exit(11, rising).is_worse_than(&acked));
        assert!(band_exit(9, |day| rising(day) + 0.6).is_worse_than(&acked));
        // Leaving the band a day sooner is within the interpolation; two days sooner is
        // worse.
        let a_day_sooner = band_exit(8, |day| rising(day + 1));
        assert_eq!(a_day_sooner.first_date, d("2002-03-08"));
        assert!(!a_day_sooner.is_worse_than(&acked));
        let two_days_sooner = band_exit(6, |day| rising(day + 2));
        assert_eq!(two_days_sooner.first_date, d("2002-03-07"));
        assert!(two_days_sooner.is_worse_than(&acked));
    }

    #[test]
    fn an_acknowledged_band_exit_probability_is_worse_only_beyond_its_revision() {
        let sat = satellite(80.0, 100.0);
        let night = |p: f64| {
            let row = DayView {
                sun_aspect_sigma_deg: Some(0.4),
                sun_aspect_out_of_band_probability: Some(p),
                ..forecast_day("2002-03-15", 99.4)
            };
            constraint_alerts(&sat, &[row]).remove(0)
        };
        let acked = night(0.07).standing();
        assert!(!night(0.07 + BAND_EXIT_PROBABILITY_REVISION * 0.9).is_worse_than(&acked));
        assert!(night(0.07 + BAND_EXIT_PROBABILITY_REVISION * 1.1).is_worse_than(&acked));
    }

    #[test]
    fn an_alerts_measure_is_its_margin_else_its_value() {
        let sat = satellite(80.0, 100.0);
        let out = constraint_alerts(
            &sat,
            &[
                forecast_day("2002-03-14", 100.2),
                forecast_day("2002-03-15", 100.9),
            ],
        );
        let band = &out[0];
        assert_eq!(band.kind, AlertKind::SunAspectOutOfBand);
        assert_eq!(band.measure(), band.margin_deg);
        // a gap that goes on is no worse for one more day missing
        let gap = missing(&sat, d("2002-03-01"), d("2002-03-03"));
        assert_eq!(gap.measure(), None);
        let longer = missing(&sat, d("2002-03-01"), d("2002-03-04"));
        assert!(!longer.is_worse_than(&gap.standing()));
    }

    #[test]
    fn band_exit_probability_raises_on_the_first_day_above_five_percent() {
        let sat = satellite(80.0, 100.0);
        let day = |date: &str, t: f64, p: Option<f64>| DayView {
            sun_aspect_sigma_deg: p.map(|_| 0.4),
            sun_aspect_out_of_band_probability: p,
            ..forecast_day(date, t)
        };
        let rows = [
            day("2002-03-13", 99.0, Some(0.01)),
            day("2002-03-14", 99.2, Some(0.05)),
            day("2002-03-15", 99.4, Some(0.07)),
            day("2002-03-16", 99.6, Some(0.16)),
        ];
        let a = constraint_alerts(&sat, &rows);
        assert_eq!(a.len(), 1, "{a:?}");
        assert_eq!(a[0].kind, AlertKind::SunAspectMayLeaveBand);
        assert_eq!(a[0].kind.category(), "constraint");
        // 5 % exactly does not raise; the first day above does.
        assert_eq!(a[0].first_date, d("2002-03-15"));
        assert_eq!(a[0].last_date, d("2002-03-16"));
        assert_eq!(a[0].value, Some(0.07));
        assert!(
            a[0].message
                .contains("θ' may leave its 80°–100° band on 2002-03-15 with probability 0.07"),
            "{}",
            a[0].message
        );
        // Recorded rows and rows without uncertainty raise nothing.
        let mut recorded = rows.clone();
        for r in &mut recorded {
            r.is_forecast = false;
        }
        assert!(constraint_alerts(&sat, &recorded).is_empty());
        let plain: Vec<DayView> = rows
            .iter()
            .map(|r| day(&r.date.to_string(), r.sun_aspect_deg, None))
            .collect();
        assert!(constraint_alerts(&sat, &plain).is_empty());
        // Out of the band and probably so: both alerts, the band alert first.
        let both = [day("2002-03-13", 100.5, Some(0.8))];
        let a = constraint_alerts(&sat, &both);
        assert_eq!(
            a.iter().map(|c| c.kind).collect::<Vec<_>>(),
            [
                AlertKind::SunAspectOutOfBand,
                AlertKind::SunAspectMayLeaveBand
            ]
        );
        assert!(a[1].message.contains("may leave"), "{}", a[1].message);
        // Recorded outside the band already: θ' has left it, and the probability is of
        // its still being outside on the forecast day.
        let mut left = vec![
            day("2002-03-10", 100.3, None),
            day("2002-03-11", 100.6, None),
        ];
        for r in &mut left {
            r.is_forecast = false;
        }
        left.push(day("2002-03-12", 100.8, Some(0.97)));
        let a = constraint_alerts(&sat, &left);
        let may = a
            .iter()
            .find(|c| c.kind == AlertKind::SunAspectMayLeaveBand)
            .unwrap();
        assert!(
            may.message.contains(
                "θ' is outside its 80°–100° band (recorded since 2002-03-10) and is still outside on 2002-03-12 with probability 0.97"
            ),
            "{}",
            may.message
        );
    }

    #[test]
    fn sun_aspect_leaving_the_band_gives_first_date_and_margin() {
        let sat = satellite(80.0, 100.0);
        let rows = [
            forecast_day("2002-03-13", 99.5),
            forecast_day("2002-03-14", 100.2),
            forecast_day("2002-03-15", 100.9),
            forecast_day("2002-03-16", 99.9),
        ];
        let a = constraint_alerts(&sat, &rows);
        assert_eq!(a.len(), 1);
        assert_eq!(a[0].kind, AlertKind::SunAspectOutOfBand);
        // 99.5° at 00:00 of 13 March, 100.2° at 00:00 of 14 March: the edge is crossed
        // 0.5 / 0.7 of a day after the first, at 17:09 on 13 March, which is the first date.
        assert_eq!(a[0].first_date, d("2002-03-13"));
        assert_eq!(a[0].last_date, d("2002-03-15"));
        assert!((a[0].margin_deg.unwrap() - 0.9).abs() < 1e-9);
        assert!((a[0].value.unwrap() - 100.2).abs() < 1e-12);
        assert!(
            a[0].message.contains(
                "leaves the 80°–100° band on 2002-03-13 near 17:09 UTC (interpolated between \
                 the daily predictions; θ' = 100.200° at 00:00 UTC of 2002-03-14, above the maximum)"
            ),
            "{}",
            a[0].message
        );
        // The first forecast day already outside, with no day before it: that day.
        let a = constraint_alerts(&sat, &rows[1..]);
        assert_eq!(a[0].first_date, d("2002-03-14"));
        assert!(
            a[0].message.contains("band by 00:00 UTC of 2002-03-14"),
            "{}",
            a[0].message
        );
        // Below the minimum, the day before a recorded one inside the band.
        let mut recorded_before = [
            forecast_day("2002-03-13", 80.6),
            forecast_day("2002-03-14", 79.8),
        ];
        recorded_before[0].is_forecast = false;
        let a = constraint_alerts(&sat, &recorded_before);
        assert_eq!(a[0].first_date, d("2002-03-13"));
        assert!(
            a[0].message.contains("near 18:00 UTC") && a[0].message.contains("below the minimum"),
            "{}",
            a[0].message
        );
        // inside the band: nothing (a record outside before the latest one: see
        // `a_satellite_recorded_outside_the_band_is_outside_since_the_day_it_left`)
        let in_band = [rows[0].clone(), rows[3].clone()];
        assert!(constraint_alerts(&sat, &in_band).is_empty());
    }

    #[test]
    fn missing_days_between_and_after_records() {
        let sat = satellite(60.0, 90.0);
        let w = [
            rec("1993-07-24", 234.1, 77.3, 90.81, false),
            rec("1993-07-27", 233.53, 78.5, 90.52, false),
            rec("1993-07-28", 233.73, 78.93, 90.42, false),
        ];
        let a = data_alerts(&sat, &w, &[], d("1993-07-30"));
        let missing: Vec<&AlertCandidate> = a
            .iter()
            .filter(|x| x.kind == AlertKind::MissingRecord)
            .collect();
        assert_eq!(missing.len(), 2);
        assert_eq!(
            (missing[0].first_date, missing[0].last_date),
            (d("1993-07-25"), d("1993-07-26"))
        );
        assert_eq!(
            (missing[1].first_date, missing[1].last_date),
            (d("1993-07-29"), d("1993-07-29"))
        );
        // the record of the day before the job is there: no trailing gap
        assert_eq!(
            data_alerts(&sat, &w, &[], d("1993-07-29"))
                .iter()
                .filter(|x| x.kind == AlertKind::MissingRecord)
                .count(),
            1
        );
    }

    /// The band's edges are inside it (SCD1: 60°–90°); beyond them the excess is the
    /// distance to the nearer edge.
    /// A record's row of a daily-update run: θ' of the recorded axis `axis_deg`, the
    /// prediction for that day `predicted_deg`.
    fn record_day(date: &str, predicted_deg: f64, axis_deg: f64) -> DayView {
        DayView {
            is_forecast: false,
            rec_sun_aspect_deg: Some(axis_deg),
            rec_axis_sun_aspect_deg: Some(axis_deg),
            ..forecast_day(date, predicted_deg)
        }
    }

    #[test]
    fn a_satellite_recorded_outside_the_band_is_outside_since_the_day_it_left() {
        // SCD2's band 80°–100°. Night of 15 March: the records of 13 (inside) and 14 March
        // (outside, 100.4°), the forecast from 15 March on, outside.
        let sat = satellite(80.0, 100.0);
        let rows = [
            record_day("2002-03-13", 99.7, 99.6),
            record_day("2002-03-14", 99.9, 100.4),
            forecast_day("2002-03-15", 100.9),
            forecast_day("2002-03-16", 101.3),
        ];
        let a = constraint_alerts(&sat, &rows);
        assert_eq!(a.len(), 1, "{a:?}");
        let band = &a[0];
        // 99.6° → 100.4°: the edge 0.4 / 0.8 of a day after 00:00 of 13 March.
        assert_eq!(band.first_date, d("2002-03-13"));
        assert_eq!(band.last_date, d("2002-03-16"));
        assert_eq!(band.value, Some(100.4));
        assert!((band.margin_deg.unwrap() - 1.3).abs() < 1e-9);
        assert!(
            band.message.contains(
                "outside the 80°–100° band: it left it on 2002-03-13 near 12:00 UTC \
                 (interpolated between the records; θ' of the recorded axis = 100.400° at \
                 00:00 UTC of 2002-03-14, above the maximum)"
            ) && band
                .message
                .contains("100.400° on 2002-03-14, the latest record (1 record day(s) outside)"),
            "{}",
            band.message
        );
        // The night before, the forecast from the record of 13 March: it leaves the band
        // the same day; the record that confirms it keeps the alert's first date …
        let before = constraint_alerts(
            &sat,
            &[
                record_day("2002-03-13", 99.7, 99.6),
                forecast_day("2002-03-14", 100.3),
                forecast_day("2002-03-15", 100.8),
                forecast_day("2002-03-16", 101.1),
            ],
        );
        assert_eq!(before[0].first_date, band.first_date);
        // … nor takes back its acknowledgement (1.1° → 1.3° beyond at worst).
        assert!(!band.is_worse_than(&before[0].standing()));
        // Recorded outside, the forecast back inside: still outside now.
        let back = constraint_alerts(
            &sat,
            &[
                record_day("2002-03-13", 99.7, 100.2),
                record_day("2002-03-14", 100.1, 100.3),
                forecast_day("2002-03-15", 99.8),
            ],
        );
        assert_eq!(back.len(), 1, "{back:?}");
        assert_eq!(
            (back[0].first_date, back[0].last_date),
            (d("2002-03-13"), d("2002-03-14"))
        );
        assert!(
            back[0]
                .message
                .contains("(2 record day(s) outside); 0 forecast day(s)")
        );
        // Outside on an earlier record only, inside on the latest and the forecast: no alert.
        let past = constraint_alerts(
            &sat,
            &[
                record_day("2002-03-13", 99.7, 100.2),
                record_day("2002-03-14", 99.9, 99.8),
                forecast_day("2002-03-15", 99.7),
            ],
        );
        assert!(past.is_empty(), "{past:?}");
    }

    /// A day without a record among records outside the band neither ends nor moves the
    /// run of records outside: the satellite left the band when the records first showed
    /// it, and the alert keeps that first date on every later night.
    #[test]
    fn a_missing_record_among_records_outside_the_band_keeps_the_day_it_left() {
        // SCD1's band 60°–90°: inside on 4 August, outside from 5 August, no record of 7
        // August.
        let sat = satellite(60.0, 90.0);
        let night_of_the_8th = [
            record_day("1993-08-04", 89.8, 89.9),
            record_day("1993-08-05", 90.0, 90.01),
            record_day("1993-08-06", 90.3, 90.96),
            record_day("1993-08-08", 91.1, 91.2),
            forecast_day("1993-08-09", 91.5),
        ];
        let first_night = constraint_alerts(&sat, &night_of_the_8th[..3]);
        let later_night = constraint_alerts(&sat, &night_of_the_8th);
        assert_eq!(first_night.len(), 1, "{first_night:?}");
        assert_eq!(later_night.len(), 1, "{later_night:?}");
        assert_eq!(first_night[0].first_date, d("1993-08-04"));
        assert_eq!(later_night[0].first_date, first_night[0].first_date);
        assert!(
            later_night[0].message.contains("(3 record day(s) outside)"),
            "{}",
            later_night[0].message
        );
        // A prediction between the records (a day without one) inside the band changes
        // nothing either: only records end the run.
        let with_prediction_between = [
            record_day("1993-08-05", 90.0, 90.01),
            forecast_day("1993-08-06", 89.9),
            record_day("1993-08-07", 91.1, 91.2),
        ];
        let a = constraint_alerts(&sat, &with_prediction_between);
        assert_eq!(a[0].first_date, d("1993-08-05"), "{a:?}");
    }

    /// A record's row whose daily-update prediction missed it by θ = `theta_deg` and
    /// ΔW = `dw_rpm`, flagged against 0.5° and 0.5 rpm as the engine does.
    fn missed_day(date: &str, theta_deg: f64, dw_rpm: f64, manoeuvre: bool) -> DayView {
        DayView {
            pointing_error_deg: Some(theta_deg),
            d_w_rpm: Some(dw_rpm),
            manoeuvre,
            pointing_error_exceeded: theta_deg > 0.5,
            spin_rate_error_exceeded: dw_rpm.abs() > 0.5,
            ..record_day(date, 85.0, 85.0)
        }
    }

    #[test]
    fn a_prediction_that_missed_its_records_beyond_the_precision_is_an_alert() {
        let sat = satellite(80.0, 100.0);
        let rows = [
            missed_day("2002-03-09", 0.2, 0.1, false),
            missed_day("2002-03-10", 0.636, 0.51, false),
            missed_day("2002-03-11", 0.58, -0.2, false),
            missed_day("2002-03-12", 0.3, 0.0, false),
            missed_day("2002-03-13", 0.685, 0.0, false),
            // a manoeuvre explains its miss
            missed_day("2002-03-14", 0.9, 0.0, true),
            forecast_day("2002-03-15", 85.0),
        ];
        let a = prediction_error_alerts(&sat, &rows, d("2002-03-09"));
        assert_eq!(a.len(), 2, "{a:?}");
        assert_eq!(a[0].kind, AlertKind::PredictionErrorExceeded);
        assert_eq!(a[0].kind.category(), "constraint");
        assert_eq!(
            (a[0].key.as_str(), a[0].first_date, a[0].last_date),
            ("2002-03-10", d("2002-03-10"), d("2002-03-11"))
        );
        assert!((a[0].margin_deg.unwrap() - 0.136).abs() < 1e-9);
        assert!((a[0].margin_rpm.unwrap() - 0.01).abs() < 1e-9);
        assert_eq!(a[0].value, Some(0.636));
        assert!(
            a[0].message
                .contains("missed 2 records, 2002-03-10 to 2002-03-11")
                && a[0]
                    .message
                    .contains("θ = 0.636° on 2002-03-10 (tolerance 0.5°)")
                && a[0]
                    .message
                    .contains("|ΔW| = 0.510 rpm on 2002-03-10 (tolerance 0.5 rpm)"),
            "{}",
            a[0].message
        );
        assert_eq!((a[1].first_date, a[1].margin_rpm), (d("2002-03-13"), None));
        // days before the window's first are not this job's to judge
        assert_eq!(
            prediction_error_alerts(&sat, &rows, d("2002-03-12")).len(),
            1
        );
    }

    #[test]
    fn a_solar_aspect_on_the_bands_edge_is_inside_it() {
        let scd1 = satellite(60.0, 90.0);
        assert_eq!(scd1.sun_aspect_outside_band_deg(60.0), 0.0);
        assert_eq!(scd1.sun_aspect_outside_band_deg(90.0), 0.0);
        assert_eq!(scd1.sun_aspect_outside_band_deg(75.0), 0.0);
        assert!((scd1.sun_aspect_outside_band_deg(90.25) - 0.25).abs() < 1e-12);
        assert!((scd1.sun_aspect_outside_band_deg(59.5) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn unmarked_jumps() {
        let sat = satellite(60.0, 90.0);
        // seed 001 Table 1, 3→4 Aug 1993: α 240.89→244.04°, δ 81.34→81.86°: 0.69° in a day
        let w = [
            rec("1993-08-02", 238.82, 80.99, 89.91, false),
            rec("1993-08-03", 240.89, 81.34, 89.81, false),
            rec("1993-08-04", 244.04, 81.86, 89.54, false),
        ];
        let a = data_alerts(&sat, &w, &[], d("1993-08-05"));
        let jumps: Vec<&AlertCandidate> = a
            .iter()
            .filter(|x| x.kind == AlertKind::UnmarkedJump)
            .collect();
        assert_eq!(jumps.len(), 1, "{a:?}");
        assert_eq!(jumps[0].first_date, d("1993-08-04"));
        assert!(
            (jumps[0].value.unwrap() - 0.694).abs() < 0.002,
            "{:?}",
            jumps[0].value
        );
        // the same step marked as a manoeuvre is not an alert
        let mut marked = w.clone();
        marked[2].attitude_manoeuvre = true;
        assert!(
            data_alerts(&sat, &marked, &[], d("1993-08-05"))
                .iter()
                .all(|x| x.kind != AlertKind::UnmarkedJump)
        );
        // a spin-rate step
        let w2 = [
            rec("1993-08-02", 238.82, 80.99, 89.91, false),
            rec("1993-08-03", 238.9, 81.0, 89.2, false),
        ];
        let a2 = data_alerts(&sat, &w2, &[], d("1993-08-04"));
        assert!(
            a2.iter()
                .any(|x| x.kind == AlertKind::UnmarkedJump && x.constraint.contains("rpm"))
        );
        // the axis and the spin rate together: one alert naming both excesses
        let w3 = [
            rec("1993-08-03", 240.89, 81.34, 89.81, false),
            rec("1993-08-04", 244.04, 81.86, 89.21, false),
        ];
        let a3 = data_alerts(&sat, &w3, &[], d("1993-08-05"));
        let both: Vec<&AlertCandidate> = a3
            .iter()
            .filter(|x| x.kind == AlertKind::UnmarkedJump)
            .collect();
        assert_eq!(both.len(), 1, "{a3:?}");
        let j = both[0];
        assert!(
            (j.margin_deg.unwrap() - (0.694 - 0.5)).abs() < 0.002,
            "{j:?}"
        );
        assert!((j.margin_rpm.unwrap() - 0.1).abs() < 1e-9, "{j:?}");
        assert!(
            j.constraint.contains("°/day") && j.constraint.contains("rpm/day"),
            "{}",
            j.constraint
        );
        assert!(
            j.message.contains("spin axis changed by 0.69")
                && j.message.contains("spin rate changed by 0.600 rpm/day"),
            "{}",
            j.message
        );
        assert_eq!(
            j.measure(),
            j.margin_deg,
            "the axis's excess is the measure"
        );
    }

    /// SCD1 early in September 1993 (its drift continued from seed 001 Table 1): about
    /// 0.24°/day of axis and 0.06 rpm/day, inside the 0.5° and 0.5 rpm tolerances.
    fn scd1_september() -> [DailyRecord; 3] {
        [
            rec("1993-09-01", 277.36, 77.67, 85.31, false),
            rec("1993-09-02", 276.38, 77.56, 85.25, false),
            rec("1993-09-03", 275.40, 77.45, 85.19, false),
        ]
    }

    fn dates(ds: &[&str]) -> std::collections::BTreeSet<NaiveDate> {
        ds.iter().map(|s| d(s)).collect()
    }

    #[test]
    fn an_imported_record_in_radians_is_warned_against_both_neighbours() {
        let sat = satellite(60.0, 90.0);
        let mut w = scd1_september();
        assert!(
            import_jump_warnings(&sat, &w, &dates(&["1993-09-02"])).is_empty(),
            "the natural drift is no jump"
        );
        w[1].alpha_deg = w[1].alpha_deg.to_radians();
        w[1].delta_deg = w[1].delta_deg.to_radians();
        let warnings = import_jump_warnings(&sat, &w, &dates(&["1993-09-02"]));
        let pairs: Vec<(NaiveDate, NaiveDate)> =
            warnings.iter().map(|x| (x.date, x.neighbour)).collect();
        assert_eq!(
            pairs,
            vec![
                (d("1993-09-02"), d("1993-09-01")),
                (d("1993-09-02"), d("1993-09-03"))
            ]
        );
        let first = &warnings[0];
        assert!(first.axis_jumped && !first.spin_rate_jumped, "{first:?}");
        assert!(first.axis_change_deg_per_day > 10.0, "{first:?}");
        assert!(
            first.message.contains("spin axis changed by")
                && first.message.contains("the record before it, 1993-09-01"),
            "{}",
            first.message
        );
        assert!(
            first.hint.contains("1993-09-02 is not marked")
                && first.hint.contains("between 1993-09-01 and 1993-09-02")
                && first.hint.contains("radians"),
            "{}",
            first.hint
        );
        // After it, the mark belongs to the later, stored record.
        assert!(
            warnings[1].hint.contains("1993-09-03 is not marked"),
            "{}",
            warnings[1].hint
        );
    }

    #[test]
    fn a_spin_rate_in_rad_per_s_is_a_spin_rate_jump() {
        let sat = satellite(60.0, 90.0);
        let mut w = scd1_september();
        w[2].w_rpm *= std::f64::consts::TAU / 60.0;
        let warnings = import_jump_warnings(&sat, &w, &dates(&["1993-09-03"]));
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        let x = &warnings[0];
        assert_eq!((x.date, x.neighbour), (d("1993-09-03"), d("1993-09-02")));
        assert!(x.spin_rate_jumped && !x.axis_jumped, "{x:?}");
        assert!((x.spin_rate_change_rpm_per_day - (85.25 - 85.19 * 0.104_719_755)).abs() < 1e-6);
    }

    #[test]
    fn import_warnings_and_the_nightly_alert_are_one_rule() {
        let sat = satellite(60.0, 90.0);
        // seed 001 Table 1, 3→4 Aug 1993: 0.69° in a day, unmarked.
        let w = [
            rec("1993-08-03", 240.89, 81.34, 89.81, false),
            rec("1993-08-04", 244.04, 81.86, 89.54, false),
        ];
        let alert = data_alerts(&sat, &w, &[], d("1993-08-05"))
            .into_iter()
            .find(|x| x.kind == AlertKind::UnmarkedJump)
            .expect("the nightly alert");
        let warnings = import_jump_warnings(&sat, &w, &dates(&["1993-08-04"]));
        assert_eq!(warnings.len(), 1);
        assert_eq!(warnings[0].date, alert.first_date);
        assert_eq!(Some(warnings[0].axis_change_deg_per_day), alert.value);
        // Marked as a manoeuvre: neither.
        let mut marked = w.clone();
        marked[1].attitude_manoeuvre = true;
        assert!(import_jump_warnings(&sat, &marked, &dates(&["1993-08-04"])).is_empty());
        // Neither record imported: nothing to say at an import.
        assert!(import_jump_warnings(&sat, &w, &dates(&["1993-08-05"])).is_empty());
    }

    /// A step of exactly the tolerance (0.50 rpm between records written to 0.01 rpm) is
    /// within it, whichever two values make it: 32.02 − 31.52 is 0.500000000000004 in
    /// binary, 33.02 − 32.52 is 0.5.
    #[test]
    fn a_spin_rate_step_of_exactly_the_tolerance_is_no_jump() {
        let sat = satellite(60.0, 90.0);
        for (w0, w1) in [(32.02, 31.52), (33.02, 32.52), (31.52, 32.02)] {
            let w = [
                rec("2002-02-01", 238.82, 80.99, w0, false),
                rec("2002-02-02", 238.82, 80.99, w1, false),
            ];
            let a = data_alerts(&sat, &w, &[], d("2002-02-03"));
            assert!(
                a.iter().all(|x| x.kind != AlertKind::UnmarkedJump),
                "{w0} → {w1}: {a:?}"
            );
        }
        let w = [
            rec("2002-02-01", 238.82, 80.99, 32.02, false),
            rec("2002-02-02", 238.82, 80.99, 31.51, false),
        ];
        assert!(
            data_alerts(&sat, &w, &[], d("2002-02-03"))
                .iter()
                .any(|x| x.kind == AlertKind::UnmarkedJump),
            "0.51 rpm is beyond the tolerance"
        );
    }

    #[test]
    fn inconsistent_recorded_sun_aspect() {
        let sat = satellite(80.0, 100.0);
        let w = [rec("2002-02-01", 281.72, 62.74, 34.57, false)];
        let rows = [DayView {
            date: d("2002-02-01"),
            sun_aspect_deg: 83.9,
            is_forecast: false,
            rec_sun_aspect_deg: Some(83.9311),
            rec_axis_sun_aspect_deg: Some(84.6),
            record_sun_aspect_inconsistent: true,
            sun_aspect_sigma_deg: None,
            sun_aspect_out_of_band_probability: None,
            pointing_error_deg: None,
            d_w_rpm: None,
            manoeuvre: false,
            pointing_error_exceeded: false,
            spin_rate_error_exceeded: false,
        }];
        let a = data_alerts(&sat, &w, &rows, d("2002-02-02"));
        assert_eq!(a.len(), 1);
        assert_eq!(a[0].kind, AlertKind::RecordSunAspectInconsistent);
        assert!((a[0].margin_deg.unwrap() - 0.1689).abs() < 1e-9);
        // consecutive flagged days make one alert with the worst margin; a gap starts another
        let day = |date: &str, rec: f64, axis: f64| DayView {
            date: d(date),
            sun_aspect_deg: rec,
            is_forecast: false,
            rec_sun_aspect_deg: Some(rec),
            rec_axis_sun_aspect_deg: Some(axis),
            record_sun_aspect_inconsistent: true,
            sun_aspect_sigma_deg: None,
            sun_aspect_out_of_band_probability: None,
            pointing_error_deg: None,
            d_w_rpm: None,
            manoeuvre: false,
            pointing_error_exceeded: false,
            spin_rate_error_exceeded: false,
        };
        let rows = [
            day("1993-08-07", 76.33, 76.90),
            day("1993-08-08", 76.76, 77.41),
            day("1993-08-10", 77.73, 78.55),
        ];
        let w = [rec("1993-08-07", 252.74, 82.48, 88.97, false)];
        let a = data_alerts(&sat, &w, &rows, d("1993-08-08"));
        assert_eq!(a.len(), 2, "{a:?}");
        assert_eq!(
            (a[0].first_date, a[0].last_date),
            (d("1993-08-07"), d("1993-08-08"))
        );
        assert!((a[0].value.unwrap() - 0.65).abs() < 1e-9);
        assert_eq!(
            (a[1].first_date, a[1].last_date),
            (d("1993-08-10"), d("1993-08-10"))
        );
    }
}

/// How far (days) a known space-weather day may stand in for a missing one: one
/// synodic solar rotation (≈ 27 days), beyond which the daily F10.7 no longer follows
/// from the last observed value (the flux recurs with the rotation of its active regions).
pub const SPACE_WEATHER_STAND_IN_MAX_DAYS: i64 = 27;

/// The space-weather table completed over `days` (a run's days, in order): every day
/// the table lacks takes the values of the nearest earlier day it has (else the nearest
/// later one) within [`SPACE_WEATHER_STAND_IN_MAX_DAYS`], and each run of consecutive
/// such days with the same stand-in raises one `missing_space_weather` alert naming the
/// values used. A day nothing can stand in for stays missing (a TD88 run then fails on
/// it), with one alert over those days.
pub fn fill_space_weather(
    table: &[SpaceWeatherPeriod],
    days: &[NaiveDate],
) -> (Vec<SpaceWeatherPeriod>, Vec<AlertCandidate>) {
    let covers = |d: NaiveDate| table.iter().any(|p| p.from <= d && d <= p.to);
    let missing: Vec<NaiveDate> = days.iter().copied().filter(|&d| !covers(d)).collect();
    if missing.is_empty() {
        return (table.to_vec(), Vec::new());
    }
    let alert = |from: NaiveDate, to: NaiveDate, used: Option<&SpaceWeatherPeriod>| {
        let instead = used.map_or_else(
            || format!("no known day within {SPACE_WEATHER_STAND_IN_MAX_DAYS} days could stand in"),
            |p| {
                format!(
                    "used F10.7 = {} sfu, 81-day mean = {} sfu, Kp = {:.2} of {} instead",
                    p.f107_sfu, p.f107_81d_sfu, p.kp, p.to
                )
            },
        );
        AlertCandidate {
            kind: AlertKind::MissingSpaceWeather,
            key: from.to_string(),
            first_date: from,
            last_date: to,
            constraint: "space weather (F10.7, 81-day mean, Kp) for every day of the run".into(),
            margin_deg: None,
            margin_rpm: None,
            value: None,
            message: format!("no space weather for {from} – {to}; {instead}"),
            worse_beyond: None,
        }
    };
    let stand_in = |d: NaiveDate| -> Option<SpaceWeatherPeriod> {
        let near = |gap: i64| gap <= SPACE_WEATHER_STAND_IN_MAX_DAYS;
        let earlier = table
            .iter()
            .filter(|p| p.to < d && near((d - p.to).num_days()))
            .max_by_key(|p| p.to);
        let later = table
            .iter()
            .filter(|p| p.from > d && near((p.from - d).num_days()))
            .min_by_key(|p| p.from);
        earlier.or(later).copied()
    };
    let mut filled = table.to_vec();
    let mut alerts: Vec<AlertCandidate> = Vec::new();
    let mut open: Option<(NaiveDate, NaiveDate, Option<SpaceWeatherPeriod>)> = None;
    for d in missing {
        let used = stand_in(d);
        if let Some(u) = used {
            filled.push(SpaceWeatherPeriod {
                from: d,
                to: d,
                ..u
            });
        }
        match &mut open {
            Some((_, to, u)) if *u == used && to.succ_opt() == Some(d) => *to = d,
            _ => {
                if let Some((a, b, u)) = open.take() {
                    alerts.push(alert(a, b, u.as_ref()));
                }
                open = Some((d, d, used));
            }
        }
    }
    if let Some((a, b, u)) = open {
        alerts.push(alert(a, b, u.as_ref()));
    }
    filled.sort_by_key(|p| p.from);
    (filled, alerts)
}

#[cfg(test)]
mod space_weather_tests {
    use super::*;

    fn day(s: &str) -> NaiveDate {
        crate::domain::parse_date(s).unwrap()
    }

    #[test]
    fn missing_days_take_the_last_known_values_and_say_so() {
        let known = SpaceWeatherPeriod {
            from: day("1993-08-01"),
            to: day("1993-08-02"),
            f107_sfu: 95.0,
            f107_81d_sfu: 101.0,
            kp: 2.0,
        };
        let days: Vec<NaiveDate> = ["1993-08-02", "1993-08-03", "1993-08-04"].map(day).to_vec();
        let (filled, alerts) = fill_space_weather(&[known], &days);
        assert_eq!(alerts.len(), 1);
        let a = &alerts[0];
        assert_eq!(a.kind, AlertKind::MissingSpaceWeather);
        assert_eq!(
            (a.first_date, a.last_date),
            (day("1993-08-03"), day("1993-08-04"))
        );
        assert!(
            a.message.contains("F10.7 = 95 sfu") && a.message.contains("of 1993-08-02"),
            "{}",
            a.message
        );
        for d in &days {
            let p = filled.iter().find(|p| p.from <= *d && *d <= p.to).unwrap();
            assert_eq!(p.f107_sfu, 95.0);
        }
        let (same, none) = fill_space_weather(&[known], &days[..1]);
        assert_eq!((same, none), (vec![known], vec![]));
        let (empty, alerts) = fill_space_weather(&[], &days);
        assert!(
            empty.is_empty() && alerts.len() == 1 && alerts[0].message.contains("no known day")
        );
        // Beyond one solar rotation nothing stands in: the day stays missing.
        let far = [day("1993-09-10")];
        let (kept, alerts) = fill_space_weather(&[known], &far);
        assert_eq!(kept, vec![known]);
        assert!(
            alerts[0].message.contains("within 27 days"),
            "{}",
            alerts[0].message
        );
    }
}
