//! The filter as a forecaster: hyperparameters chosen by the predictive likelihood of the
//! history, passes kept and extended as histories grow, forecasts with their uncertainty
//! (the `filter` model of [`crate::model`] wraps it; [`crate::evaluate`] scores it).

use super::calibration::{
    AxisErrorSample, CALIBRATION_HORIZON_DAYS, CovarianceCalibration, PastForecastErrors,
    SpinRateErrorSample,
};
use super::{
    Filter, FilterPrior, FilterState, ForecastState, HyperparameterGrid, Hyperparameters,
    PassRestart, axis_offset_rad, forecast_state,
};
use crate::domain::DailyRecord;
use crate::estimate::{EstimateError, History, SatelliteModel};
use crate::units::rpm_from_rad_s;
use crate::work::{Work, map_parallel};
use chrono::NaiveDate;
use nalgebra::Matrix3;
use serde::Serialize;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

/// The passes of every candidate over the records seen so far: `states[c][i]` is
/// candidate c's state after record i; `forecasts[c][i]`, once computed, candidate c's
/// forecast from that state for every day after record i, at least
/// [`CALIBRATION_HORIZON_DAYS`] (it depends on the records up to i only).
/// `calibrations[c][k]`, once computed, candidate c's calibration for the history of the
/// first k + 1 records ([`FilterPredictor::calibration`]; it depends on those records
/// only).
#[derive(Debug, Default)]
struct Passes {
    records: Vec<DailyRecord>,
    states: Vec<Vec<FilterState>>,
    forecasts: Vec<Vec<Option<KeptForecast>>>,
    calibrations: Vec<Vec<Option<CovarianceCalibration>>>,
}

/// The passes of the windows used most recently ([`PassWindow`]), by the date of the
/// window's first record: at most
/// [`WINDOWS_KEPT`], the least recently used dropped. Two, because the histories of one
/// night reach back across an anchor's move for a while after it (the daily-update runs
/// of the days before the move use the previous window, the forecast the new one): each
/// window's passes then extend as they would alone, instead of restarting at every
/// switch.
#[derive(Debug, Default)]
struct PassesByWindow {
    /// (first record date, last use, passes).
    windows: Vec<(NaiveDate, u64, Passes)>,
    uses: u64,
}

/// Windows whose passes a [`FilterPredictor`] keeps.
const WINDOWS_KEPT: usize = 2;

impl PassesByWindow {
    /// The passes of the window starting at `start` (empty when new, the least recently
    /// used window dropped to make room), marked as used now.
    fn of(&mut self, start: NaiveDate) -> &mut Passes {
        self.uses += 1;
        let now = self.uses;
        let k = match self.windows.iter().position(|(a, _, _)| *a == start) {
            Some(k) => k,
            None => {
                if self.windows.len() >= WINDOWS_KEPT
                    && let Some(oldest) = (0..self.windows.len()).min_by_key(|&k| self.windows[k].1)
                {
                    self.windows.swap_remove(oldest);
                }
                self.windows.push((start, now, Passes::default()));
                self.windows.len() - 1
            }
        };
        self.windows[k].1 = now;
        &mut self.windows[k].2
    }

    /// The passes of the window starting at `start`, if kept.
    fn get(&self, start: NaiveDate) -> Option<&Passes> {
        self.windows
            .iter()
            .find(|(a, _, _)| *a == start)
            .map(|(_, _, p)| p)
    }

    /// The passes of the latest window kept, with its first record's date.
    fn latest(&self) -> Option<(NaiveDate, &Passes)> {
        self.windows
            .iter()
            .max_by_key(|(a, _, _)| *a)
            .map(|(a, _, p)| (*a, p))
    }
}

/// A forecast kept with the passes: from a candidate's state after a record, the predicted
/// state of every day after it (`days[k]` on the record's date + k + 1 days, each one
/// prediction step of one day from the previous, as [`Filter::forecast`] steps) and the
/// filter state on the last of them, from which it is extended when a later prediction
/// reaches further. Any forecast from that state to days within `days` is therefore
/// `days` itself, bit for bit.
///
/// A forecast whose day step fails is cut there: `days` holds the days before it, `end`
/// the state on the last of them (the start when none), and `cut` says where and why; it
/// is never extended further.
#[derive(Debug, Clone, PartialEq)]
pub struct KeptForecast {
    /// The predicted state of each day after the start.
    pub days: Vec<ForecastState>,
    /// The filter state on the last day.
    pub end: FilterState,
    /// Where the forecast was cut, when a day step failed.
    pub cut: Option<ForecastCut>,
}

/// The day a forecast's day step failed on: the forecast holds the days before it only.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ForecastCut {
    /// The first day not predicted.
    pub date: NaiveDate,
    /// Why its day step failed.
    pub reason: String,
}

impl KeptForecast {
    /// The forecast from `start` (`kept`: what is kept of it, if anything) extended to
    /// cover `lead_days` days.
    fn extended(
        f: &Filter<'_>,
        start: &FilterState,
        kept: Option<KeptForecast>,
        lead_days: usize,
    ) -> Result<KeptForecast, EstimateError> {
        let (mut days, mut end, mut cut) = match kept {
            Some(k) => (k.days, k.end, k.cut),
            None => (Vec::new(), start.clone(), None),
        };
        days.reserve(lead_days.saturating_sub(days.len()));
        while days.len() < lead_days && cut.is_none() {
            match f.predict_step(&end, 1) {
                Ok(next) => {
                    end = next;
                    days.push(forecast_state(&end));
                }
                Err(EstimateError::Cancelled(c)) => return Err(c.into()),
                Err(e) => {
                    cut = Some(ForecastCut {
                        date: end.date + chrono::Duration::days(1),
                        reason: e.to_string(),
                    });
                }
            }
        }
        Ok(KeptForecast { days, end, cut })
    }
}

/// The share of a prediction's progress its candidates' passes over the records take (the
/// calibration and the forecast follow).
const PASSES_PROGRESS_SHARE: f64 = 0.9;

/// Days a kept forecast covers at least (the calibration's horizon).
const KEPT_FORECAST_MIN_DAYS: usize = CALIBRATION_HORIZON_DAYS as usize;

/// Days of records every candidate's pass crosses before any goes further
/// ([`FilterPredictor`]'s passes): well within the environment tables kept
/// ([`super::propagation`]), with room for the forecasts.
const PASS_STRETCH_DAYS: i64 = 32;

/// The end (exclusive) of the stretch of `records` from index `from` that the passes cross
/// together: the records up to [`PASS_STRETCH_DAYS`] after the day the passes stand on
/// (the previous record's, or `records[from]`'s for the first), at least one.
fn pass_stretch_end(records: &[DailyRecord], from: usize) -> usize {
    let on = records[from.saturating_sub(1)].date;
    let last = on + chrono::Duration::days(PASS_STRETCH_DAYS);
    from + 1
        + records[from + 1..]
            .iter()
            .take_while(|r| r.date <= last)
            .count()
}

/// The later records among `records` that a forecast from record `i` is scored on by
/// the calibration: up to [`CALIBRATION_HORIZON_DAYS`] after it and not across a
/// manoeuvre.
fn calibration_targets(records: &[DailyRecord], i: usize) -> Vec<usize> {
    let ri = &records[i];
    (i + 1..records.len())
        .take_while(|&j| {
            let r = &records[j];
            (r.date - ri.date).num_days() <= CALIBRATION_HORIZON_DAYS && !r.attitude_manoeuvre
        })
        .filter(|&j| records[j].date > ri.date)
        .collect()
}

/// The past forecast errors filter `f`'s calibration for the history of the first `n` of
/// `records` is learned from ([`super::calibration`]), from its kept forecasts
/// `forecasts[i]` from each record i (a record without one adds no sample), in record
/// order.
fn past_errors_from(
    f: &Filter<'_>,
    records: &[DailyRecord],
    forecasts: &[Option<KeptForecast>],
    n: usize,
) -> PastForecastErrors {
    let records = &records[..n.min(records.len())];
    let mut axis = Vec::new();
    let mut spin_rate = Vec::new();
    for i in 0..records.len().saturating_sub(1) {
        let ri = &records[i];
        let targets = calibration_targets(records, i);
        if targets.is_empty() {
            continue;
        }
        let Some(fc) = forecasts
            .get(i)
            .and_then(|k| k.as_ref())
            .filter(|k| k.cut.is_none())
            .map(|k| &k.days)
        else {
            continue;
        };
        for j in targets {
            let r = &records[j];
            let lead = (r.date - ri.date).num_days();
            let Some(s) = usize::try_from(lead - 1).ok().and_then(|k| fc.get(k)) else {
                continue;
            };
            let noise = f.measurement_covariance(s.delta_rad);
            axis.push(AxisErrorSample {
                lead_days: lead,
                target_date: r.date,
                error_rad: axis_offset_rad(s.alpha_rad, s.delta_rad, r),
                predicted_cov_rad2: s.axis_cov_rad2,
                record_cov_rad2: [
                    [noise[(0, 0)], noise[(0, 1)]],
                    [noise[(1, 0)], noise[(1, 1)]],
                ],
            });
            spin_rate.push(SpinRateErrorSample {
                lead_days: lead,
                target_date: r.date,
                error_rpm: r.w_rpm - rpm_from_rad_s(s.w_rad_s),
                predicted_var_rpm2: s.w_var_rpm2,
                record_var_rpm2: rpm_from_rad_s(rpm_from_rad_s(noise[(2, 2)])),
            });
        }
    }
    PastForecastErrors { axis, spin_rate }
}

/// The past forecasts among `forecasts` (kept from each of the first `n` of
/// `records`) that a calibration for that history would score but that were cut (a day
/// step failed): they are left out of its samples ([`past_errors_from`]).
fn cut_past_forecasts(
    records: &[DailyRecord],
    forecasts: &[Option<KeptForecast>],
    n: usize,
) -> usize {
    let records = &records[..n.min(records.len())];
    (0..records.len().saturating_sub(1))
        .filter(|&i| {
            forecasts
                .get(i)
                .and_then(|k| k.as_ref())
                .is_some_and(|k| k.cut.is_some())
                && !calibration_targets(records, i).is_empty()
        })
        .count()
}

/// A candidate left out of a prediction's selection: its pass could not be followed to
/// some record of the history and restarted there.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FailedCandidate {
    /// The candidate.
    pub hyperparameters: Hyperparameters,
    /// The records its pass restarted from, and why.
    pub restarts: Vec<PassRestart>,
}

/// How the hyperparameters of one prediction were chosen.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Selection {
    /// The chosen candidate.
    pub hyperparameters: Hyperparameters,
    /// Its cumulative one-step predictive log-likelihood over the records of the
    /// history's window (nats).
    pub log_likelihood: f64,
    /// One-step predictions scored in it.
    pub scored_updates: usize,
    /// Candidates compared.
    pub candidates: usize,
    /// Why this candidate: "likelihood" or "default (fewer than n scored updates)".
    pub reason: String,
    /// The variances added to the forecast's covariance, lead by lead, learned from the
    /// chosen candidate's past forecast errors ([`super::calibration`]).
    pub calibration: CovarianceCalibration,
    /// The candidates whose pass failed at a record of the history (left out of the
    /// choice unless every candidate's did).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub failed_candidates: Vec<FailedCandidate>,
    /// The records the chosen candidate's pass restarted from, as at a manoeuvre, because
    /// it could not be followed to them (only when every candidate's pass failed).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub restarts: Vec<PassRestart>,
    /// The chosen candidate's past forecasts left out of the calibration because a day
    /// step of theirs failed.
    #[serde(skip_serializing_if = "is_zero")]
    pub calibration_forecasts_left_out: usize,
    /// Where the forecast was cut, when one of its day steps failed (the days before it
    /// are predicted).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub forecast_cut: Option<ForecastCut>,
    /// The history's records before the passes' window ([`PassWindow`]), which the
    /// prediction does not use.
    #[serde(skip_serializing_if = "is_zero")]
    pub records_before_window: usize,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// A forecast with the state it started from and how its hyperparameters were chosen.
#[derive(Debug, Clone, PartialEq)]
pub struct FilterPrediction {
    /// The predicted states with their uncertainty.
    pub states: Vec<ForecastState>,
    /// The hyperparameter choice.
    pub selection: Selection,
    /// The filter state at the history's last record.
    pub start: FilterState,
}

/// The records a prediction's passes cover: those dated on or after the window's anchor,
/// the latest day of a fixed grid (every `step_days` from 2000-01-01) at least `days`
/// before the history's last record. The passes thus cover between `days` and
/// `days + step_days` days of records: what a prediction costs, what the passes hold in
/// memory and in the store is bounded whatever the length of the history, and while the
/// anchor stays (for `step_days` days) each history's passes extend the previous ones,
/// which is what keeps nightly predictions cheap. When it moves, the passes start afresh
/// from the new anchor, with the prior. The anchor depends on the last record's date
/// only: a prediction still uses only records strictly before its start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct PassWindow {
    /// Days before the last record the passes reach at least (d).
    pub days: i64,
    /// Days between two anchors (d).
    pub step_days: i64,
}

impl Default for PassWindow {
    /// Half a year at least (over which the Sun's geometry relative to the orbit goes
    /// through half its yearly cycle and the hyperparameters meet at least 180 records),
    /// a year at most.
    fn default() -> Self {
        Self {
            days: 180,
            step_days: 180,
        }
    }
}

impl PassWindow {
    /// The first day of the passes of a history whose last record is on `last`.
    pub fn anchor(&self, last: NaiveDate) -> NaiveDate {
        let grid_origin = NaiveDate::from_ymd_opt(2000, 1, 1).unwrap_or(NaiveDate::MIN);
        let step = self.step_days.max(1);
        let reach = (last - grid_origin).num_days() - self.days.max(0);
        grid_origin + chrono::Duration::days(reach.div_euclid(step) * step)
    }

    /// The records of `records` (date order) the passes of a history of them cover.
    pub fn records<'r>(&self, records: &'r [DailyRecord]) -> &'r [DailyRecord] {
        let Some(last) = records.last() else {
            return records;
        };
        let anchor = self.anchor(last.date);
        &records[records.partition_point(|r| r.date < anchor)..]
    }
}

/// `filter`: the sequential estimator of [`super`] as a prediction model.
#[derive(Debug)]
pub struct FilterPredictor {
    /// The satellite's physical model.
    pub model: SatelliteModel,
    /// The parameters' prior.
    pub prior: FilterPrior,
    /// The hyperparameter candidates.
    pub grid: HyperparameterGrid,
    /// The records the passes cover.
    pub window: PassWindow,
    /// The most threads one prediction uses (the candidates' passes, the past forecasts).
    threads: AtomicUsize,
    passes: Mutex<PassesByWindow>,
    /// Record steps the passes have computed (each candidate's step to each record).
    record_steps: AtomicU64,
}

impl FilterPredictor {
    /// The filter of a satellite model with the default prior and grid.
    pub fn new(model: SatelliteModel) -> Self {
        let prior = FilterPrior::for_model(&model);
        Self::with_grid(model, prior, HyperparameterGrid::default())
    }

    /// With an explicit prior and grid.
    pub fn with_grid(model: SatelliteModel, prior: FilterPrior, grid: HyperparameterGrid) -> Self {
        Self {
            model,
            prior,
            grid,
            window: PassWindow::default(),
            threads: AtomicUsize::new(crate::work::compute_threads()),
            passes: Mutex::new(PassesByWindow::default()),
            record_steps: AtomicU64::new(0),
        }
    }

    /// Sets the most threads one prediction uses (at least 1; default: the process's
    /// budget when the filter is built, [`crate::work::compute_threads`]). The results do
    /// not depend on it.
    pub fn set_threads(&self, threads: usize) {
        self.threads.store(threads.max(1), Ordering::Relaxed);
    }

    /// The most threads one prediction uses.
    pub fn threads(&self) -> usize {
        self.threads.load(Ordering::Relaxed).max(1)
    }

    /// The first record date of the window of `history`'s passes (not empty): what their
    /// passes are kept under (two anchors before a satellite's first record give the same
    /// records, so the same passes).
    fn window_start(&self, history: &History) -> NaiveDate {
        self.window
            .records(history.records())
            .first()
            .map_or(NaiveDate::MIN, |r| r.date)
    }

    /// Record steps the passes have computed so far (each candidate's step to each
    /// record; restored passes are not counted): what extending passes saves shows in it.
    pub fn record_steps_computed(&self) -> u64 {
        self.record_steps.load(Ordering::Relaxed)
    }

    fn lock_passes(&self) -> std::sync::MutexGuard<'_, PassesByWindow> {
        self.passes
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    fn filter(&self, hyper: Hyperparameters) -> Filter<'_> {
        Filter {
            model: &self.model,
            prior: self.prior,
            hyper,
        }
    }

    /// Every candidate's state after the history's last record, from a pass over the
    /// history's records in [`Self::window`]. A pass is extended (never recomputed) when
    /// those records continue the records already processed; records that differ in an
    /// earlier one restart from the last common record, a window starting elsewhere from
    /// its first. The candidates are independent: they are split over [`Self::threads`]
    /// threads, each extending one candidate's pass over a stretch of records at a time;
    /// `work` is checked before every candidate and every record.
    fn states_at_end(
        &self,
        passes: &mut Passes,
        history: &History,
        work: &Work,
    ) -> Result<Vec<FilterState>, EstimateError> {
        let recs = self.window.records(history.records());
        let candidates = self.grid.candidates();
        if passes.states.len() != candidates.len() {
            passes.states = vec![Vec::new(); candidates.len()];
            passes.forecasts = vec![Vec::new(); candidates.len()];
            passes.calibrations = vec![Vec::new(); candidates.len()];
            passes.records.clear();
        }
        let common = passes
            .records
            .iter()
            .zip(recs)
            .take_while(|(a, b)| a == b)
            .count();
        if common < recs.len() {
            // Extend (or, after a differing record, restart from the last common one),
            // record by record (each candidate's pass is the same as if it ran alone).
            passes.records.truncate(common);
            for forecasts in &mut passes.forecasts {
                forecasts.truncate(common);
            }
            for calibrations in &mut passes.calibrations {
                calibrations.truncate(common);
            }
            for states in &mut passes.states {
                states.truncate(common);
            }
            // The days the passes propagate, over all candidates: every candidate crosses
            // the same days, from the last record kept (or the first record) to the last.
            let first = match common {
                0 => recs[0].date,
                k => recs[k - 1].date,
            };
            let days_per_candidate = (recs[recs.len() - 1].date - first).num_days().max(1);
            let total_days = days_per_candidate as f64 * candidates.len() as f64;
            let days_done = AtomicU64::new(0);
            // Checked and counted before every day propagated, so that a long gap in the
            // records is cancelled within a day's step.
            let each_day = || {
                work.check()?;
                let done = days_done.fetch_add(1, Ordering::Relaxed) + 1;
                work.set_fraction(PASSES_PROGRESS_SHARE * done as f64 / total_days);
                Ok(())
            };
            // Every candidate crosses the days of one stretch of records before any
            // candidate goes on to the next: the environment tables of those days are
            // then shared by all of them ([`super::propagation`]) and stay few, where a
            // whole pass per candidate would cycle through more days than are kept.
            let mut from = common;
            while from < recs.len() {
                let to = pass_stretch_end(recs, from);
                let states = &passes.states;
                let new = map_parallel::<_, EstimateError, _>(
                    candidates.len(),
                    self.threads(),
                    work,
                    |c| {
                        let f = self.filter(candidates[c]);
                        let mut new: Vec<FilterState> = Vec::with_capacity(to - from);
                        for i in from..to {
                            work.check()?;
                            let step = match new.last().or(states[c].last()) {
                                None => f.run(&recs[..=i])?,
                                Some(last) => f.run_from(last.clone(), &recs[i..=i], &each_day)?,
                            };
                            new.extend(step.into_iter().map(|(s, _)| s));
                        }
                        Ok(new)
                    },
                )?;
                for (states, new) in passes.states.iter_mut().zip(new) {
                    self.record_steps
                        .fetch_add(new.len() as u64, Ordering::Relaxed);
                    states.extend(new);
                }
                // Kept as they are done: a cancelled prediction's passes are continued.
                passes.records.extend_from_slice(&recs[from..to]);
                from = to;
            }
        }
        Ok(passes
            .states
            .iter()
            .map(|s| s[recs.len() - 1].clone())
            .collect())
    }

    /// The forecast from the last record of `history` to each of `dates` (increasing, all
    /// after the last record), with the hyperparameters of the best predictive likelihood
    /// over the history. `work` cancels the candidates' passes and the past forecasts
    /// ([`EstimateError::Cancelled`]).
    pub fn forecast(
        &self,
        history: &History,
        dates: &[NaiveDate],
        work: &Work,
    ) -> Result<FilterPrediction, EstimateError> {
        if history.records().is_empty() {
            return Err(EstimateError::TooFewObservations {
                pairs: 0,
                needed: 1,
                parameters: 0,
            });
        }
        let candidates = self.grid.candidates();
        let n = self.window.records(history.records()).len();
        let records_before_window = history.records().len() - n;
        // One lock for the whole prediction: the passes, the past forecasts and the
        // forecast all belong to this history.
        let mut guard = self.lock_passes();
        let passes = guard.of(self.window_start(history));
        let ends = self.states_at_end(passes, history, work)?;
        let (best, reason) = self.select_candidate(&ends);
        let hyper = candidates[best];
        let start = ends[best].clone();
        let calibration = self.calibration(passes, best, n, work)?;
        let calibration_forecasts_left_out =
            cut_past_forecasts(&passes.records, &passes.forecasts[best], n);
        let (mut states, forecast_cut) = self.kept_forecast(passes, best, n - 1, dates, work)?;
        drop(guard);
        let failed_candidates = candidates
            .iter()
            .zip(&ends)
            .filter(|(_, e)| !e.restarts.is_empty())
            .map(|(h, e)| FailedCandidate {
                hyperparameters: *h,
                restarts: e.restarts.clone(),
            })
            .collect();
        for s in &mut states {
            let lead_days = (s.date - start.date).num_days();
            let v = calibration.axis.at(lead_days);
            s.axis_cov_rad2[0][0] += v;
            s.axis_cov_rad2[1][1] += v;
            s.w_var_rpm2 += calibration.spin_rate.at(lead_days);
        }
        Ok(FilterPrediction {
            states,
            selection: Selection {
                hyperparameters: hyper,
                log_likelihood: start.log_likelihood,
                scored_updates: start.scored_updates,
                candidates: candidates.len(),
                reason,
                calibration,
                failed_candidates,
                restarts: start.restarts.clone(),
                calibration_forecasts_left_out,
                forecast_cut,
                records_before_window,
            },
            start,
        })
    }

    /// Candidate `c`'s forecast from its state after record `i` to each of `dates`: the
    /// days of the forecast kept from that state (extended, or computed and kept, to
    /// reach the last date; at least [`CALIBRATION_HORIZON_DAYS`] days, which the
    /// calibration of later histories reads). Dates not after the state are predicted
    /// directly, without keeping anything. A forecast cut by a failed day step gives the
    /// dates before the cut only, with the cut.
    fn kept_forecast(
        &self,
        passes: &mut Passes,
        c: usize,
        i: usize,
        dates: &[NaiveDate],
        work: &Work,
    ) -> Result<(Vec<ForecastState>, Option<ForecastCut>), EstimateError> {
        if dates.is_empty() {
            return Ok((Vec::new(), None));
        }
        let f = self.filter(self.grid.candidates()[c]);
        let start = &passes.states[c][i];
        let leads: Vec<i64> = dates.iter().map(|d| (*d - start.date).num_days()).collect();
        if leads.iter().any(|&l| l < 1) {
            return Ok((f.forecast(start, dates)?, None));
        }
        let needed = leads
            .iter()
            .map(|&l| usize::try_from(l).unwrap_or(usize::MAX))
            .max()
            .unwrap_or(0)
            .max(KEPT_FORECAST_MIN_DAYS);
        if passes.forecasts[c].len() <= i {
            passes.forecasts[c].resize(i + 1, None);
        }
        let kept = passes.forecasts[c][i].take();
        if kept.as_ref().is_none_or(|k| k.days.len() < needed) {
            work.check()?;
        }
        let kept = KeptForecast::extended(&f, start, kept, needed)?;
        let out: Vec<ForecastState> = leads
            .iter()
            .map_while(|&l| kept.days.get((l - 1) as usize).copied())
            .collect();
        let cut = (out.len() < leads.len())
            .then(|| kept.cut.clone())
            .flatten();
        passes.forecasts[c][i] = Some(kept);
        Ok((out, cut))
    }

    /// The selection criterion: the index of the candidate whose pass gave the largest
    /// cumulative one-step predictive log-likelihood of the history's records (`ends`:
    /// every candidate's state after the history's last record), or the grid's default
    /// while fewer than [`HyperparameterGrid::min_scored_updates`] updates are scored; with
    /// the reason.
    ///
    /// A candidate whose pass restarted at a record of the history (it could not be
    /// followed to it, [`Filter::run_from`]) or whose likelihood is not finite leaves the
    /// choice, which is then among the others (the first of them while too few updates
    /// are scored); when every candidate's pass restarted, the choice is among them all.
    fn select_candidate(&self, ends: &[FilterState]) -> (usize, String) {
        let healthy = |e: &FilterState| e.restarts.is_empty() && e.log_likelihood.is_finite();
        let eligible: Vec<usize> = (0..ends.len()).filter(|&c| healthy(&ends[c])).collect();
        let failed = ends.len() - eligible.len();
        let (eligible, among) = if eligible.is_empty() {
            (
                (0..ends.len())
                    .filter(|&c| ends[c].log_likelihood.is_finite())
                    .collect::<Vec<_>>(),
                format!(
                    "; every candidate's pass restarted at a record it could not be followed to (last at {})",
                    ends.iter()
                        .filter_map(|e| e.restarts.last().map(|r| r.date))
                        .max()
                        .map_or_else(String::new, |d| d.to_string())
                ),
            )
        } else if failed > 0 {
            (
                eligible,
                format!(", among the candidates whose pass did not fail ({failed} failed)"),
            )
        } else {
            (eligible, String::new())
        };
        let first = eligible.first().copied().unwrap_or(0);
        let scored = ends.get(first).map_or(0, |e| e.scored_updates);
        if scored < self.grid.min_scored_updates {
            return (
                first,
                format!(
                    "default ({scored} scored updates, fewer than {}){among}",
                    self.grid.min_scored_updates
                ),
            );
        }
        let best = eligible
            .iter()
            .copied()
            .max_by(|&a, &b| ends[a].log_likelihood.total_cmp(&ends[b].log_likelihood))
            .unwrap_or(first);
        (
            best,
            format!("largest one-step predictive likelihood{among}"),
        )
    }

    /// The past forecast errors the covariance of a forecast from the last record of
    /// `history` is calibrated with ([`super::calibration`]): those of the candidate the
    /// forecast uses.
    pub fn past_forecast_errors(
        &self,
        history: &History,
        work: &Work,
    ) -> Result<PastForecastErrors, EstimateError> {
        let n = self.window.records(history.records()).len();
        if n == 0 {
            return Ok(PastForecastErrors::default());
        }
        let mut guard = self.lock_passes();
        let passes = guard.of(self.window_start(history));
        let ends = self.states_at_end(passes, history, work)?;
        let (best, _) = self.select_candidate(&ends);
        // Computes and keeps the past forecasts the errors are taken from.
        self.calibration(passes, best, n, work)?;
        let f = self.filter(self.grid.candidates()[best]);
        Ok(past_errors_from(
            &f,
            &passes.records,
            &passes.forecasts[best],
            n,
        ))
    }

    /// The variances added to candidate `c`'s forecast covariance, learned to its forecasts from each of the
    /// first `n` records of the window's passes (the history's in the window) to the later
    /// ones among them, up to
    /// [`CALIBRATION_HORIZON_DAYS`] ahead and not across a manoeuvre: errors of records
    /// strictly before the prediction's start only. The passes must cover those records
    /// ([`Self::states_at_end`] of the same history). The past forecasts not kept yet are
    /// independent of each other given the pass states: they are computed over
    /// [`Self::threads`] threads, then the samples are taken in record order
    /// ([`past_errors_from`]). The result is kept with the passes: a later prediction from
    /// the same history takes it as it is.
    fn calibration(
        &self,
        passes: &mut Passes,
        c: usize,
        n: usize,
        work: &Work,
    ) -> Result<CovarianceCalibration, EstimateError> {
        let f = self.filter(self.grid.candidates()[c]);
        let n = n.min(passes.records.len()).min(passes.states[c].len());
        if n == 0 {
            return Ok(
                past_errors_from(&f, &passes.records, &passes.forecasts[c], 0).calibration(),
            );
        }
        if passes.calibrations[c].len() < n {
            passes.calibrations[c].resize(n, None);
        }
        if let Some(kept) = &passes.calibrations[c][n - 1] {
            return Ok(kept.clone());
        }
        if passes.forecasts[c].len() < n {
            passes.forecasts[c].resize(n, None);
        }
        let missing: Vec<usize> = (0..n - 1)
            .filter(|&i| {
                passes.forecasts[c][i]
                    .as_ref()
                    .is_none_or(|k| k.days.len() < KEPT_FORECAST_MIN_DAYS && k.cut.is_none())
                    && !calibration_targets(&passes.records[..n], i).is_empty()
            })
            .collect();
        let computed = {
            let (states, forecasts) = (&passes.states[c], &passes.forecasts[c]);
            map_parallel(missing.len(), self.threads(), work, |k| {
                let i = missing[k];
                KeptForecast::extended(&f, &states[i], forecasts[i].clone(), KEPT_FORECAST_MIN_DAYS)
            })?
        };
        for (i, kept) in missing.iter().zip(computed) {
            passes.forecasts[c][*i] = Some(kept);
        }
        let calibration =
            past_errors_from(&f, &passes.records, &passes.forecasts[c], n).calibration();
        passes.calibrations[c][n - 1] = Some(calibration.clone());
        Ok(calibration)
    }

    /// The measurement-noise covariance of a record at declination `delta_rad` under
    /// `hyper` (rad², rad², (rad/s)²).
    pub fn record_noise(&self, hyper: Hyperparameters, delta_rad: f64) -> Matrix3<f64> {
        self.filter(hyper).measurement_covariance(delta_rad)
    }
}

/// The (candidate, record) of the first and the last entry kept in `per_candidate` (one
/// when they are the same, none when nothing is kept): what a restore computes again.
fn first_and_last_kept<T>(per_candidate: &[Vec<Option<T>>]) -> Vec<(usize, usize)> {
    let mut kept = per_candidate.iter().enumerate().flat_map(|(c, entries)| {
        entries
            .iter()
            .enumerate()
            .filter(|(_, x)| x.is_some())
            .map(move |(i, _)| (c, i))
    });
    let first = kept.next();
    let last = kept.last().or(first);
    let mut out: Vec<(usize, usize)> = first.into_iter().chain(last).collect();
    out.dedup();
    out
}

/// The passes of every candidate of a [`FilterPredictor`] over the records they cover, as
/// kept between processes: `states[c][i]` is candidate c's state after `records[i]`
/// (candidates in [`HyperparameterGrid::candidates`] order).
#[derive(Debug, Clone, PartialEq)]
pub struct PassSnapshot {
    /// The records the passes cover, in the order processed.
    pub records: Vec<DailyRecord>,
    /// Each candidate's state after each record.
    pub states: Vec<Vec<FilterState>>,
    /// Each candidate's forecast from each record, where one was computed (at least the
    /// calibration's horizon: the samples of the forecast covariance's calibration, and
    /// the predictions from that record); at most one entry per record.
    pub forecasts: Vec<Vec<Option<KeptForecast>>>,
    /// Each candidate's calibration for the history of the first k + 1 records (index k),
    /// where one was computed; at most one entry per record.
    pub calibrations: Vec<Vec<Option<CovarianceCalibration>>>,
}

/// Why a [`PassSnapshot`] was not taken up.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SnapshotRefusal {
    /// Its shape does not fit the grid (candidate count, one state per record).
    Shape,
    /// The passes already kept of its window cover at least as many records.
    NotLonger,
    /// It is of an earlier window than every window whose passes are kept.
    OlderWindow,
    /// A state recomputed from its predecessor differs from the snapshot's: the snapshot
    /// was computed by a different filter (another model, prior, grid or code).
    Recomputed {
        /// Candidate index.
        candidate: usize,
        /// Record index.
        record: usize,
    },
    /// A kept forecast recomputed from its start state differs from the snapshot's.
    RecomputedForecast {
        /// Candidate index.
        candidate: usize,
        /// Record index (the forecast's start).
        record: usize,
    },
    /// A kept calibration recomputed from the kept forecasts differs from the snapshot's.
    RecomputedCalibration {
        /// Candidate index.
        candidate: usize,
        /// Record index (the last of the calibration's history).
        record: usize,
    },
}

impl FilterPredictor {
    /// Everything the passes are computed from besides the records: the version of the
    /// filter's equations ([`super::FILTER_ALGORITHM_VERSION`]), the satellite model (name,
    /// inertia, orbit and its epoch, the orbit of the days whose records carry elements,
    /// field degree, integrator settings, a-priori eddy coefficient), the prior and the
    /// candidate grid, every number written exactly (shortest round-trip form).
    pub fn fingerprint(&self) -> String {
        let m = &self.model;
        // the days' orbits only where there are any, so that the fingerprint of a
        // satellite whose records carry no elements is the one stored before them
        let orbit_days = if m.orbit_days.is_empty() {
            String::new()
        } else {
            format!("|{:?}", m.orbit_days)
        };
        format!(
            "v{}|{:?}|{:?}|{:?}{orbit_days}|{:?}|{}|{:?}|{:?}|{:?}|{:?}|{:?}",
            super::FILTER_ALGORITHM_VERSION,
            m.name,
            m.inertia_kg_m2,
            m.orbit,
            m.orbit_epoch,
            m.field_degree,
            m.settings,
            m.prior_eddy_m4_ohm,
            self.prior,
            self.grid,
            self.window
        )
    }

    /// A copy of the passes kept of the latest window (`None` while none is complete).
    pub fn snapshot(&self) -> Option<PassSnapshot> {
        let kept = self.lock_passes();
        let (_, guard) = kept.latest()?;
        let n = guard.records.len();
        if n == 0
            || guard.states.len() != self.grid.candidates().len()
            || guard.states.iter().any(|s| s.len() < n)
        {
            return None;
        }
        Some(PassSnapshot {
            records: guard.records.clone(),
            states: guard.states.iter().map(|s| s[..n].to_vec()).collect(),
            forecasts: guard
                .forecasts
                .iter()
                .map(|f| f[..f.len().min(n)].to_vec())
                .collect(),
            calibrations: guard
                .calibrations
                .iter()
                .map(|k| k[..k.len().min(n)].to_vec())
                .collect(),
        })
    }

    /// Takes up `snapshot` as the kept passes when it covers more records than those kept
    /// and passes the recomputation check: for the first and the last candidate, the
    /// states after the first two records, after the first manoeuvre record and after the
    /// last record are computed again from their predecessors and must equal the
    /// snapshot's bit for bit (a pass is a deterministic function of the model, prior,
    /// hyperparameters and records, so a snapshot of another filter fails); so are the
    /// first and the last kept forecast (their days up to the calibration's horizon) and
    /// the first and the last kept calibration. The checks run over [`Self::threads`]
    /// threads. Later histories then extend it as they would extend passes computed in
    /// this process.
    pub fn restore(&self, snapshot: PassSnapshot) -> Result<(), SnapshotRefusal> {
        let candidates = self.grid.candidates();
        let n = snapshot.records.len();
        if n == 0
            || snapshot.states.len() != candidates.len()
            || snapshot.states.iter().any(|s| s.len() != n)
            || snapshot.forecasts.len() != candidates.len()
            || snapshot.forecasts.iter().any(|f| f.len() > n)
            || snapshot.calibrations.len() != candidates.len()
            || snapshot.calibrations.iter().any(|k| k.len() > n)
            || snapshot
                .forecasts
                .iter()
                .flatten()
                .flatten()
                .any(|k| k.days.is_empty() && k.cut.is_none())
        {
            return Err(SnapshotRefusal::Shape);
        }
        // The snapshot's passes must be those of a window: its first record in the window
        // of its last. They are kept under their first record's date.
        let start = snapshot.records[0].date;
        if start < self.window.anchor(snapshot.records[n - 1].date) {
            return Err(SnapshotRefusal::Shape);
        }
        self.refuse_restore_into(start, n)?;
        let recs = &snapshot.records;
        let mut checked: Vec<usize> = vec![0, 1.min(n - 1), n - 1];
        if let Some(m) = recs.iter().skip(1).position(|r| r.attitude_manoeuvre) {
            checked.push(m + 1);
        }
        checked.sort_unstable();
        checked.dedup();
        // The first and the last kept forecast are computed again from their states too
        // (a forecast is a deterministic function of its start state and the filter): its
        // first days up to the calibration's horizon, and its end state when it ends there.
        let forecast_checks = first_and_last_kept(&snapshot.forecasts);
        // So are the first and the last kept calibration from the kept forecasts.
        let calibration_checks = first_and_last_kept(&snapshot.calibrations);
        // The checks are independent: over the threads, each passing or naming its refusal.
        let state_checks = [0, candidates.len() - 1];
        let jobs = state_checks.len() + forecast_checks.len() + calibration_checks.len();
        let outcomes =
            map_parallel::<_, EstimateError, _>(jobs, self.threads(), &Work::new(), |k| {
                if let Some(&(c, i)) = k
                    .checked_sub(state_checks.len() + forecast_checks.len())
                    .and_then(|k| calibration_checks.get(k))
                {
                    let f = self.filter(candidates[c]);
                    let again =
                        past_errors_from(&f, recs, &snapshot.forecasts[c], i + 1).calibration();
                    return Ok(
                        (snapshot.calibrations[c][i].as_ref() != Some(&again)).then_some(
                            SnapshotRefusal::RecomputedCalibration {
                                candidate: c,
                                record: i,
                            },
                        ),
                    );
                }
                Ok(if let Some(&c) = state_checks.get(k) {
                    let f = self.filter(candidates[c]);
                    let states = &snapshot.states[c];
                    checked
                        .iter()
                        .find(|&&i| {
                            let again = if i == 0 {
                                f.run(&recs[..1]).ok().map(|v| v[0].0.clone())
                            } else {
                                f.run_from(states[i - 1].clone(), &recs[i..=i], &|| Ok(()))
                                    .ok()
                                    .and_then(|v| v.into_iter().next().map(|(s, _)| s))
                            };
                            again.as_ref() != Some(&states[i])
                        })
                        .map(|&record| SnapshotRefusal::Recomputed {
                            candidate: c,
                            record,
                        })
                } else {
                    let (c, i) = forecast_checks[k - state_checks.len()];
                    let f = self.filter(candidates[c]);
                    let stored = snapshot.forecasts[c][i].as_ref();
                    // A cut forecast is computed again up to its cut, the failed day included.
                    let days = stored.map_or(0, |k| match k.cut {
                        Some(_) => k.days.len() + 1,
                        None => k.days.len().min(KEPT_FORECAST_MIN_DAYS),
                    });
                    let again = KeptForecast::extended(&f, &snapshot.states[c][i], None, days).ok();
                    let same = match (again, stored) {
                        (Some(a), Some(s)) if s.cut.is_some() => a == *s,
                        (Some(a), Some(s)) => {
                            a.cut.is_none()
                                && a.days[..] == s.days[..days]
                                && (s.days.len() > days || a.end == s.end)
                        }
                        _ => false,
                    };
                    (!same).then_some(SnapshotRefusal::RecomputedForecast {
                        candidate: c,
                        record: i,
                    })
                })
            })
            // Not cancellable and never failing: every check gives an outcome.
            .unwrap_or_else(|_| vec![Some(SnapshotRefusal::Shape)]);
        if let Some(refusal) = outcomes.into_iter().flatten().next() {
            return Err(refusal);
        }
        self.refuse_restore_into(start, n)?;
        let mut kept = self.lock_passes();
        let guard = kept.of(start);
        guard.records = snapshot.records;
        guard.forecasts = snapshot.forecasts;
        guard.calibrations = snapshot.calibrations;
        guard.states = snapshot.states;
        Ok(())
    }
}

impl FilterPredictor {
    /// Why passes of `n` records of the window starting at `start` would not be taken up:
    /// passes of that window at least as long are kept ([`SnapshotRefusal::NotLonger`]),
    /// or every window kept starts later ([`SnapshotRefusal::OlderWindow`]: they serve
    /// the histories to come).
    fn refuse_restore_into(&self, start: NaiveDate, n: usize) -> Result<(), SnapshotRefusal> {
        let kept = self.lock_passes();
        if kept.get(start).is_some_and(|p| p.records.len() >= n) {
            return Err(SnapshotRefusal::NotLonger);
        }
        if kept.windows.len() >= WINDOWS_KEPT && kept.windows.iter().all(|(a, _, _)| *a > start) {
            return Err(SnapshotRefusal::OlderWindow);
        }
        Ok(())
    }
}

/// A small filter for the unit tests of the passes and of their storage.
#[cfg(test)]
pub(crate) mod test_fixtures {
    use super::*;
    use crate::physics::igrf::IgrfModel;

    /// A predictor over SCD2's first `n_records` bundled records with the field to degree
    /// 2 and a grid of τ = 10 days, the transverse σ of `transverse_sigma_deg_per_day` and
    /// the axial σ 0.03 and 0.1 rpm/day: cheap enough for a debug build.
    pub(crate) fn small_scd2_predictor(
        n_records: usize,
        transverse_sigma_deg_per_day: &[f64],
    ) -> (FilterPredictor, Vec<DailyRecord>) {
        let sat = crate::bundled::satellite("SCD2").unwrap();
        let mut records = crate::bundled::records("SCD2").unwrap();
        records.truncate(n_records);
        let model = SatelliteModel::from_satellite(&sat, IgrfModel::bundled().unwrap(), 2).unwrap();
        let default = Hyperparameters {
            correlation_time_days: 10.0,
            transverse_sigma_deg_per_day: 0.03,
            axial_sigma_rpm_per_day: 0.03,
            measurement_noise_scale: 1.0,
        };
        let grid = HyperparameterGrid {
            correlation_time_days: vec![10.0],
            transverse_sigma_deg_per_day: transverse_sigma_deg_per_day.to_vec(),
            axial_sigma_rpm_per_day: vec![0.03, 0.1],
            measurement_noise_scale: vec![1.0],
            default,
            min_scored_updates: 1,
        };
        let prior = FilterPrior::for_model(&model);
        (FilterPredictor::with_grid(model, prior, grid), records)
    }

    /// The history of the first `n` of `records`.
    pub(crate) fn history(records: &[DailyRecord], n: usize) -> History {
        History::strictly_before(records, records[n - 1].date + chrono::Duration::days(1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;
    use std::time::Duration;

    /// Four candidates, the field to degree 2, SCD2's first nine records (the 02-05
    /// manoeuvre among them): cheap enough for a debug build, with past forecasts to learn
    /// from.
    fn predictor(threads: usize) -> (FilterPredictor, Vec<DailyRecord>) {
        let (p, records) = small_scd2_predictor(9, &[0.03, 0.1]);
        p.set_threads(threads);
        (p, records)
    }

    use super::test_fixtures::{history, small_scd2_predictor};

    /// The one-candidate predictor over SCD2's first 12 records with a window of `days`
    /// and `step_days`.
    fn windowed_predictor(
        days: i64,
        step_days: i64,
    ) -> (FilterPredictor, Vec<DailyRecord>, PassWindow) {
        let window = PassWindow { days, step_days };
        let (mut p, records) = small_scd2_predictor(12, &[0.03]);
        p.window = window;
        (p, records, window)
    }

    fn days_after(d: NaiveDate, leads: std::ops::RangeInclusive<i64>) -> Vec<NaiveDate> {
        leads.map(|k| d + chrono::Duration::days(k)).collect()
    }

    #[test]
    fn predictions_over_threads_equal_the_sequential_ones_bit_for_bit() {
        let (one, records) = predictor(1);
        let (four, _) = predictor(4);
        let work = Work::new();
        for n in [3, 6, 9] {
            let h = history(&records, n);
            let dates = days_after(records[n - 1].date, 1..=7);
            let a = one.forecast(&h, &dates, &work).unwrap();
            let b = four.forecast(&h, &dates, &work).unwrap();
            assert_eq!(a, b, "history of {n} records");
        }
        assert!(
            one.snapshot()
                .unwrap()
                .forecasts
                .iter()
                .flatten()
                .any(Option::is_some)
        );
        assert_eq!(one.snapshot(), four.snapshot());
    }

    #[test]
    fn kept_forecasts_equal_direct_forecasts_bit_for_bit() {
        let (p, records) = predictor(2);
        let work = Work::new();
        let last = records[8].date;
        // Fourteen days (a kept forecast extended past the calibration's horizon), then
        // single days within it.
        let long = p
            .forecast(&history(&records, 9), &days_after(last, 1..=14), &work)
            .unwrap();
        let short = p
            .forecast(&history(&records, 9), &days_after(last, 3..=3), &work)
            .unwrap();
        assert_eq!(short.states[0], long.states[2]);
        let snapshot = p.snapshot().unwrap();
        let mut kept = 0;
        for (c, forecasts) in snapshot.forecasts.iter().enumerate() {
            let f = p.filter(p.grid.candidates()[c]);
            for (i, k) in forecasts.iter().enumerate() {
                let Some(k) = k else { continue };
                let start = &snapshot.states[c][i];
                let leads = 1..=i64::try_from(k.days.len()).unwrap();
                let direct = f.forecast(start, &days_after(start.date, leads)).unwrap();
                assert_eq!(direct, k.days, "candidate {c}, record {i}");
                assert_eq!(
                    f.predict_to(start, k.days.last().unwrap().date).unwrap(),
                    k.end
                );
                kept += 1;
            }
        }
        assert!(kept > 5, "{kept} kept forecasts");
        // The same forecast in a fresh filter, computed directly.
        let (fresh, _) = predictor(1);
        let again = fresh
            .forecast(&history(&records, 9), &days_after(last, 3..=3), &work)
            .unwrap();
        assert_eq!(again, short);
    }

    #[test]
    fn a_filters_thread_budget_is_at_least_one_thread() {
        let (p, _) = predictor(0);
        assert_eq!(p.threads(), 1, "a budget is at least one thread");
    }

    /// A cancelled prediction stops before its passes.
    #[test]
    fn a_cancelled_prediction_stops_before_its_passes() {
        let (p, records) = predictor(2);
        let cancelled = Work::new();
        cancelled.cancel();
        let r = p.forecast(
            &history(&records, 9),
            &days_after(records[8].date, 1..=1),
            &cancelled,
        );
        assert!(matches!(r, Err(EstimateError::Cancelled(_))));
        assert!(p.snapshot().is_none());
    }

    /// Years without records between SCD2's second and third record in the gap tests:
    /// propagated day by day, far longer than the cancellation bound.
    const GAP_YEARS: i64 = 30;

    /// How soon after a cancellation a prediction returns, generously (a day's step takes
    /// milliseconds, the whole gap far more).
    const CANCELLATION_BOUND: Duration = Duration::from_secs(3);

    /// SCD2's first six records with a gap of [`GAP_YEARS`] after the second, all within
    /// the passes' window.
    fn records_with_a_gap() -> (FilterPredictor, Vec<DailyRecord>) {
        let (mut p, mut records) = small_scd2_predictor(6, &[0.03]);
        p.set_threads(2);
        p.window = PassWindow {
            days: 366 * GAP_YEARS,
            step_days: 1,
        };
        let gap = chrono::Duration::days(365 * GAP_YEARS);
        for r in &mut records[2..] {
            r.date += gap;
        }
        (p, records)
    }

    #[test]
    fn a_pass_across_a_long_gap_in_the_records_is_cancelled_promptly_and_reports_progress() {
        let (p, records) = records_with_a_gap();
        let work = Work::new();
        let watcher = work.clone();
        let dates = days_after(records[5].date, 1..=1);
        let (outcome, after_cancel, progress_before_cancel) = std::thread::scope(|scope| {
            let run = scope.spawn(|| p.forecast(&history(&records, 6), &dates, &work));
            // Inside the gap: the passes have started and report progress.
            let started = std::time::Instant::now();
            while watcher.progress().fraction == 0.0 && started.elapsed() < CANCELLATION_BOUND {
                std::thread::sleep(Duration::from_millis(5));
            }
            std::thread::sleep(Duration::from_millis(200));
            let progress = watcher.progress().fraction;
            let cancelled_at = std::time::Instant::now();
            watcher.cancel();
            let outcome = run.join().unwrap();
            (outcome, cancelled_at.elapsed(), progress)
        });
        assert!(
            matches!(outcome, Err(EstimateError::Cancelled(_))),
            "{:?}",
            outcome.map(|p| p.start.date)
        );
        assert!(
            after_cancel < CANCELLATION_BOUND,
            "returned {after_cancel:?} after the cancellation"
        );
        assert!(
            progress_before_cancel > 0.0 && progress_before_cancel < PASSES_PROGRESS_SHARE,
            "progress {progress_before_cancel} inside the gap"
        );
    }

    /// Histories of one night reach back across an anchor's move (the daily-update runs
    /// of the days before it): the passes of both windows are kept, so a second round of
    /// the same histories computes no record step again, and gives the same forecasts.
    #[test]
    fn histories_straddling_an_anchor_move_extend_the_passes_of_both_windows() {
        let (p, records, window) = windowed_predictor(4, 3);
        let round = || -> Vec<FilterPrediction> {
            (8..=12)
                .map(|n| {
                    let dates = days_after(records[n - 1].date, 1..=1);
                    p.forecast(&history(&records, n), &dates, &Work::new())
                        .unwrap()
                })
                .collect()
        };
        let starts: HashSet<NaiveDate> = (8..=12)
            .map(|n| window.records(history(&records, n).records())[0].date)
            .collect();
        assert_eq!(
            starts.len(),
            2,
            "the histories straddle one move: {starts:?}"
        );
        let first = round();
        let steps = p.record_steps_computed();
        assert!(steps > 0);
        let again = round();
        assert_eq!(p.record_steps_computed(), steps, "nothing computed again");
        assert_eq!(first, again);
    }

    /// Two anchors before the first record give the same records: their histories share
    /// one pass, each record stepped once per candidate.
    #[test]
    fn anchors_before_the_first_record_share_the_passes() {
        let (p, records, window) = windowed_predictor(11, 2);
        let anchors: HashSet<NaiveDate> = (8..=12)
            .map(|n| window.anchor(records[n - 1].date))
            .collect();
        assert!(anchors.len() > 1, "{anchors:?}");
        assert!(anchors.iter().all(|a| *a <= records[0].date), "{anchors:?}");
        for n in 8..=12 {
            p.forecast(&history(&records, n), &[], &Work::new())
                .unwrap();
        }
        let candidates = p.grid.candidates().len() as u64;
        assert_eq!(p.record_steps_computed(), 12 * candidates);
    }

    /// A stored snapshot of an earlier window than every window held is refused, so a
    /// restore never drops passes that later histories need.
    #[test]
    fn a_snapshot_of_an_older_window_than_those_held_is_refused() {
        let (p, records, window) = windowed_predictor(2, 2);
        p.forecast(&history(&records, 6), &[], &Work::new())
            .unwrap();
        let older = p.snapshot().expect("passes");
        for n in [9, 12] {
            p.forecast(&history(&records, n), &[], &Work::new())
                .unwrap();
        }
        let (fresh, _, _) = windowed_predictor(window.days, window.step_days);
        for n in [9, 12] {
            fresh
                .forecast(&history(&records, n), &[], &Work::new())
                .unwrap();
        }
        assert_eq!(
            fresh.restore(older.clone()),
            Err(SnapshotRefusal::OlderWindow)
        );
        // into a predictor holding nothing, it is taken up
        let (empty, _, _) = windowed_predictor(window.days, window.step_days);
        assert_eq!(empty.restore(older), Ok(()));
    }

    proptest::proptest! {
        /// The anchor is a day of the grid, at least `days` and less than
        /// `days + step_days` before the last record, and moves by one step at most from
        /// one day to the next.
        #[test]
        fn the_window_anchor_is_on_its_grid_and_bounds_the_days_covered(
            offset_days in -20_000i64..20_000,
            days in 0i64..400,
            step_days in 1i64..400,
        ) {
            let origin = NaiveDate::from_ymd_opt(2000, 1, 1).unwrap();
            let w = PassWindow { days, step_days };
            let last = origin + chrono::Duration::days(offset_days);
            let anchor = w.anchor(last);
            let back = (last - anchor).num_days();
            proptest::prop_assert!(back >= days && back < days + step_days, "{back}");
            proptest::prop_assert_eq!((anchor - origin).num_days().rem_euclid(step_days), 0);
            let next = w.anchor(last + chrono::Duration::days(1));
            proptest::prop_assert!(next == anchor || next == anchor + chrono::Duration::days(step_days));
        }
    }

    /// Histories reaching further back than the window forecast exactly as the records of
    /// their window alone would, whether the passes extend (the anchor stays) or start
    /// afresh (it moves): the earlier records are not used.
    #[test]
    fn a_history_longer_than_the_window_forecasts_as_its_window_alone() {
        let (p, records, window) = windowed_predictor(4, 3);
        let mut anchors = HashSet::new();
        for n in 7..=12 {
            let h = history(&records, n);
            let used = window.records(h.records());
            anchors.insert(used[0].date);
            let (alone, _, _) = windowed_predictor(window.days, window.step_days);
            let only = History::strictly_before(used, h.cutoff());
            let dates = days_after(records[n - 1].date, 1..=3);
            let a = p.forecast(&h, &dates, &Work::new()).unwrap();
            let b = alone.forecast(&only, &dates, &Work::new()).unwrap();
            assert_eq!(a.states, b.states, "history of {n} records");
            assert_eq!(a.start, b.start, "history of {n} records");
            assert_eq!(a.selection.records_before_window, n - used.len());
            assert_eq!(b.selection.records_before_window, 0);
        }
        assert!(anchors.len() > 1, "the anchor moved: {anchors:?}");
    }

    #[test]
    fn a_candidate_with_a_nan_likelihood_is_never_chosen() {
        let (p, records) = predictor(1);
        let candidates = p.grid.candidates();
        let mut ends: Vec<FilterState> = candidates
            .iter()
            .map(|&h| p.filter(h).initial(&records[0]))
            .collect();
        for (c, e) in ends.iter_mut().enumerate() {
            e.scored_updates = p.grid.min_scored_updates + 5;
            e.log_likelihood = -(c as f64);
        }
        ends[1].log_likelihood = f64::NAN;
        ends[0].log_likelihood = -10.0;
        let (best, reason) = p.select_candidate(&ends);
        assert_eq!(best, 2, "{reason}");
        assert!(reason.contains("1 failed"), "{reason}");
    }
}
