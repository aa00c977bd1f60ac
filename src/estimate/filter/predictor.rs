//! The filter as a forecaster: hyperparameters chosen by the predictive likelihood of the
//! history, passes kept and extended as histories grow, forecasts with their uncertainty
//! (the `filter` model of [`crate::model`] wraps it; [`crate::evaluate`] scores it).

use super::{Filter, FilterPrior, FilterState, ForecastState, HyperparameterGrid, Hyperparameters};
use crate::domain::DailyRecord;
use crate::estimate::{EstimateError, History, SatelliteModel};
use crate::work::Work;
use chrono::NaiveDate;
use nalgebra::Matrix3;
use serde::Serialize;
use std::sync::Mutex;

/// The passes of every candidate over the records seen so far: `states[c][i]` is
/// candidate c's state after record i.
#[derive(Debug, Default)]
struct Passes {
    records: Vec<DailyRecord>,
    states: Vec<Vec<FilterState>>,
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
            passes.records.clear();
        }
        let common = passes
            .records
            .iter()
            .zip(recs)
            .take_while(|(a, b)| a == b)
            .count();
        if common < recs.len() {
            // Extend (or, after a differing record, restart from the last common one).
            passes.records.truncate(common);
            for (c, hyper) in candidates.iter().enumerate() {
                work.check()?;
                let f = self.filter(*hyper);
                let states = &mut passes.states[c];
                states.truncate(common);
                let new = if common == 0 {
                    f.run(recs)?
                } else {
                    f.run_from(states[common - 1].clone(), &recs[common..])?
                };
                states.extend(new.into_iter().map(|(s, _)| s));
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
        let scored = ends[0].scored_updates;
        let (best, reason) = if scored < self.grid.min_scored_updates {
            (
                0,
                format!(
                    "default ({scored} scored updates, fewer than {})",
                    self.grid.min_scored_updates
                ),
            )
        } else {
            let best = ends
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.log_likelihood.total_cmp(&b.1.log_likelihood))
                .map(|(i, _)| i)
                .unwrap_or(0);
            (best, "largest one-step predictive likelihood".to_string())
        };
        let hyper = candidates[best];
        let start = ends[best].clone();
        let states = self.filter(hyper).forecast(&start, dates)?;
        Ok(FilterPrediction {
            states,
            selection: Selection {
                hyperparameters: hyper,
                log_likelihood: start.log_likelihood,
                scored_updates: start.scored_updates,
                candidates: candidates.len(),
                reason,
            },
            start,
        })
    }

    /// The measurement-noise covariance of a record at declination `delta_rad` under
    /// `hyper` (rad², rad², (rad/s)²).
    pub fn record_noise(&self, hyper: Hyperparameters, delta_rad: f64) -> Matrix3<f64> {
        self.filter(hyper).measurement_covariance(delta_rad)
    }
}
