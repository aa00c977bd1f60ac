//! The filter as a forecaster: hyperparameters chosen by the predictive likelihood of the
//! history, passes kept and extended as histories grow, forecasts with their uncertainty
//! (the `filter` model of [`crate::model`] wraps it; [`crate::evaluate`] scores it).

use super::calibration::{
    AxisErrorSample, CALIBRATION_HORIZON_DAYS, CovarianceCalibration, PastForecastErrors,
    SpinRateErrorSample,
};
use super::{
    Filter, FilterPrior, FilterState, ForecastState, HyperparameterGrid, Hyperparameters,
    axis_offset_rad,
};
use crate::domain::DailyRecord;
use crate::estimate::{EstimateError, History, SatelliteModel};
use crate::units::rpm_from_rad_s;
use crate::work::Work;
use chrono::NaiveDate;
use nalgebra::Matrix3;
use serde::Serialize;
use std::sync::Mutex;

/// The passes of every candidate over the records seen so far: `states[c][i]` is
/// candidate c's state after record i; `forecasts[c][i]`, once computed, candidate c's
/// forecast from that state for each of the [`CALIBRATION_HORIZON_DAYS`] days after record
/// i (it depends on the records up to i only).
#[derive(Debug, Default)]
struct Passes {
    records: Vec<DailyRecord>,
    states: Vec<Vec<FilterState>>,
    forecasts: Vec<Vec<Option<Vec<ForecastState>>>>,
}

/// How the hyperparameters of one prediction were chosen.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Selection {
    /// The chosen candidate.
    pub hyperparameters: Hyperparameters,
    /// Its cumulative one-step predictive log-likelihood over the history (nats).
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

/// `filter`: the sequential estimator of [`super`] as a prediction model.
#[derive(Debug)]
pub struct FilterPredictor {
    /// The satellite's physical model.
    pub model: SatelliteModel,
    /// The parameters' prior.
    pub prior: FilterPrior,
    /// The hyperparameter candidates.
    pub grid: HyperparameterGrid,
    passes: Mutex<Passes>,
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
            passes: Mutex::new(Passes::default()),
        }
    }

    fn filter(&self, hyper: Hyperparameters) -> Filter<'_> {
        Filter {
            model: &self.model,
            prior: self.prior,
            hyper,
        }
    }

    /// Every candidate's state after the history's last record. A pass is extended (never
    /// recomputed) when the history continues the records already processed; a history
    /// that differs in an earlier record restarts from the last common record.
    /// `work` is checked before every candidate's pass.
    fn states_at_end(
        &self,
        history: &History,
        work: &Work,
    ) -> Result<Vec<FilterState>, EstimateError> {
        let recs = history.records();
        let candidates = self.grid.candidates();
        let mut guard = self
            .passes
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let passes = &mut *guard;
        if passes.states.len() != candidates.len() {
            passes.states = vec![Vec::new(); candidates.len()];
            passes.forecasts = vec![Vec::new(); candidates.len()];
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
            // record by record with every candidate in turn (each candidate's pass is the
            // same as if it ran alone).
            passes.records.truncate(common);
            let filters: Vec<Filter<'_>> = candidates.iter().map(|h| self.filter(*h)).collect();
            for forecasts in &mut passes.forecasts {
                forecasts.truncate(common);
            }
            for states in &mut passes.states {
                states.truncate(common);
            }
            // The candidates are independent: split over the available cores, each share
            // in turn record by record.
            let threads = std::thread::available_parallelism()
                .map_or(1, |n| n.get())
                .clamp(1, filters.len().max(1));
            let share = filters.len().div_ceil(threads).max(1);
            let extend = &|filters: &[Filter<'_>],
                           states: &mut [Vec<FilterState>]|
             -> Result<(), EstimateError> {
                for i in common..recs.len() {
                    work.check()?;
                    for (f, states) in filters.iter().zip(states.iter_mut()) {
                        let new = match states.last() {
                            None => f.run(&recs[..=i])?,
                            Some(last) => f.run_from(last.clone(), &recs[i..=i])?,
                        };
                        states.extend(new.into_iter().map(|(s, _)| s));
                    }
                }
                Ok(())
            };
            let outcomes: Vec<Result<(), EstimateError>> = std::thread::scope(|scope| {
                let handles: Vec<_> = filters
                    .chunks(share)
                    .zip(passes.states.chunks_mut(share))
                    .map(|(f, s)| scope.spawn(move || extend(f, s)))
                    .collect();
                handles
                    .into_iter()
                    .map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
                    .collect()
            });
            for outcome in outcomes {
                outcome?;
            }
            passes.records = recs.to_vec();
        }
        Ok(passes
            .states
            .iter()
            .map(|s| s[recs.len() - 1].clone())
            .collect())
    }

    /// The forecast from the last record of `history` to each of `dates` (increasing, all
    /// after the last record), with the hyperparameters of the best predictive likelihood
    /// over the history. `work` cancels the candidates' passes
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
        let ends = self.states_at_end(history, work)?;
        let (best, reason) = self.select_candidate(&ends);
        let hyper = candidates[best];
        let start = ends[best].clone();
        let calibration = self
            .past_errors(best, history.records().len(), work)?
            .calibration();
        let mut states = self.filter(hyper).forecast(&start, dates)?;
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
            },
            start,
        })
    }

    /// The selection criterion: the index of the candidate whose pass gave the largest
    /// cumulative one-step predictive log-likelihood of the history's records (`ends`:
    /// every candidate's state after the history's last record), or the grid's default
    /// while fewer than [`HyperparameterGrid::min_scored_updates`] updates are scored; with
    /// the reason.
    fn select_candidate(&self, ends: &[FilterState]) -> (usize, String) {
        let scored = ends.first().map_or(0, |e| e.scored_updates);
        if scored < self.grid.min_scored_updates {
            return (
                0,
                format!(
                    "default ({scored} scored updates, fewer than {})",
                    self.grid.min_scored_updates
                ),
            );
        }
        let best = ends
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.log_likelihood.total_cmp(&b.1.log_likelihood))
            .map(|(i, _)| i)
            .unwrap_or(0);
        (best, "largest one-step predictive likelihood".to_string())
    }

    /// The past forecast errors the covariance of a forecast from the last record of
    /// `history` is calibrated with ([`super::calibration`]): those of the candidate the
    /// forecast uses.
    pub fn past_forecast_errors(
        &self,
        history: &History,
        work: &Work,
    ) -> Result<PastForecastErrors, EstimateError> {
        if history.records().is_empty() {
            return Ok(PastForecastErrors::default());
        }
        let ends = self.states_at_end(history, work)?;
        let (best, _) = self.select_candidate(&ends);
        self.past_errors(best, history.records().len(), work)
    }

    /// Candidate `c`'s forecast errors from each of the first `n` records seen (the
    /// history's) to the later ones among them, up to [`CALIBRATION_HORIZON_DAYS`] ahead
    /// and not across a manoeuvre: errors of records strictly before the prediction's
    /// start only. The passes must cover those records ([`Self::states_at_end`] of the
    /// same history).
    fn past_errors(
        &self,
        c: usize,
        n: usize,
        work: &Work,
    ) -> Result<PastForecastErrors, EstimateError> {
        let hyper = self.grid.candidates()[c];
        let f = self.filter(hyper);
        let mut guard = self
            .passes
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let passes = &mut *guard;
        let n = n.min(passes.records.len()).min(passes.states[c].len());
        let mut axis = Vec::new();
        let mut spin_rate = Vec::new();
        for i in 0..n.saturating_sub(1) {
            let ri = &passes.records[i];
            let targets: Vec<usize> = (i + 1..n)
                .take_while(|&j| {
                    let r = &passes.records[j];
                    (r.date - ri.date).num_days() <= CALIBRATION_HORIZON_DAYS
                        && !r.attitude_manoeuvre
                })
                .filter(|&j| passes.records[j].date > ri.date)
                .collect();
            if targets.is_empty() {
                continue;
            }
            if passes.forecasts[c].len() <= i {
                passes.forecasts[c].resize(i + 1, None);
            }
            if passes.forecasts[c][i].is_none() {
                work.check()?;
                let start = &passes.states[c][i];
                passes.forecasts[c][i] = Some(f.forecast(start, &calibration_dates(start.date))?);
            }
            let Some(fc) = &passes.forecasts[c][i] else {
                continue;
            };
            for j in targets {
                let r = &passes.records[j];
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
        Ok(PastForecastErrors { axis, spin_rate })
    }

    /// The measurement-noise covariance of a record at declination `delta_rad` under
    /// `hyper` (rad², rad², (rad/s)²).
    pub fn record_noise(&self, hyper: Hyperparameters, delta_rad: f64) -> Matrix3<f64> {
        self.filter(hyper).measurement_covariance(delta_rad)
    }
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
    /// Each candidate's forecast from each record over the calibration horizon, where
    /// one was computed (the samples of the forecast covariance's calibration); at most
    /// one entry per record.
    pub forecasts: Vec<Vec<Option<Vec<ForecastState>>>>,
}

/// The days of a calibration forecast from a record on `start`: each day up to
/// [`CALIBRATION_HORIZON_DAYS`] after it.
fn calibration_dates(start: NaiveDate) -> Vec<NaiveDate> {
    (1..=CALIBRATION_HORIZON_DAYS)
        .map(|d| start + chrono::Duration::days(d))
        .collect()
}

/// Why a [`PassSnapshot`] was not taken up.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SnapshotRefusal {
    /// Its shape does not fit the grid (candidate count, one state per record).
    Shape,
    /// The passes already kept cover at least as many records.
    NotLonger,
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
}

impl FilterPredictor {
    /// Everything the passes are computed from besides the records: the version of the
    /// filter's equations ([`super::FILTER_ALGORITHM_VERSION`]), the satellite model (name,
    /// inertia, orbit and its epoch, field degree, integrator settings, a-priori eddy
    /// coefficient), the prior and the candidate grid, every number written exactly
    /// (shortest round-trip form).
    pub fn fingerprint(&self) -> String {
        let m = &self.model;
        format!(
            "v{}|{:?}|{:?}|{:?}|{:?}|{}|{:?}|{:?}|{:?}|{:?}",
            super::FILTER_ALGORITHM_VERSION,
            m.name,
            m.inertia_kg_m2,
            m.orbit,
            m.orbit_epoch,
            m.field_degree,
            m.settings,
            m.prior_eddy_m4_ohm,
            self.prior,
            self.grid
        )
    }

    /// A copy of the passes kept (`None` while none is complete).
    pub fn snapshot(&self) -> Option<PassSnapshot> {
        let guard = self
            .passes
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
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
        })
    }

    /// Takes up `snapshot` as the kept passes when it covers more records than those kept
    /// and passes the recomputation check: for the first and the last candidate, the
    /// states after the first two records, after the first manoeuvre record and after the
    /// last record are computed again from their predecessors and must equal the
    /// snapshot's bit for bit (a pass is a deterministic function of the model, prior,
    /// hyperparameters and records, so a snapshot of another filter fails). Later
    /// histories then extend it as they would extend passes computed in this process.
    pub fn restore(&self, snapshot: PassSnapshot) -> Result<(), SnapshotRefusal> {
        let candidates = self.grid.candidates();
        let n = snapshot.records.len();
        if n == 0
            || snapshot.states.len() != candidates.len()
            || snapshot.states.iter().any(|s| s.len() != n)
            || snapshot.forecasts.len() != candidates.len()
            || snapshot.forecasts.iter().any(|f| f.len() > n)
        {
            return Err(SnapshotRefusal::Shape);
        }
        {
            let guard = self
                .passes
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            if guard.records.len() >= n {
                return Err(SnapshotRefusal::NotLonger);
            }
        }
        let recs = &snapshot.records;
        let mut checked: Vec<usize> = vec![0, 1.min(n - 1), n - 1];
        if let Some(m) = recs.iter().skip(1).position(|r| r.attitude_manoeuvre) {
            checked.push(m + 1);
        }
        checked.sort_unstable();
        checked.dedup();
        for c in [0, candidates.len() - 1] {
            let f = self.filter(candidates[c]);
            let states = &snapshot.states[c];
            for &i in &checked {
                let again = if i == 0 {
                    f.run(&recs[..1]).ok().map(|v| v[0].0.clone())
                } else {
                    f.run_from(states[i - 1].clone(), &recs[i..=i])
                        .ok()
                        .and_then(|v| v.into_iter().next().map(|(s, _)| s))
                };
                if again.as_ref() != Some(&states[i]) {
                    return Err(SnapshotRefusal::Recomputed {
                        candidate: c,
                        record: i,
                    });
                }
            }
        }
        // The first and the last kept forecast are computed again from their states too
        // (a forecast is a deterministic function of its start state and the filter).
        let kept: Vec<(usize, usize)> = snapshot
            .forecasts
            .iter()
            .enumerate()
            .flat_map(|(c, f)| {
                f.iter()
                    .enumerate()
                    .filter(|(_, x)| x.is_some())
                    .map(move |(i, _)| (c, i))
            })
            .collect();
        for &(c, i) in kept.first().into_iter().chain(kept.last()) {
            let start = &snapshot.states[c][i];
            let again = self
                .filter(candidates[c])
                .forecast(start, &calibration_dates(start.date))
                .ok();
            if again.as_ref() != snapshot.forecasts[c][i].as_ref() {
                return Err(SnapshotRefusal::RecomputedForecast {
                    candidate: c,
                    record: i,
                });
            }
        }
        let mut guard = self
            .passes
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if guard.records.len() >= n {
            return Err(SnapshotRefusal::NotLonger);
        }
        guard.records = snapshot.records;
        guard.forecasts = snapshot.forecasts;
        guard.states = snapshot.states;
        Ok(())
    }
}
