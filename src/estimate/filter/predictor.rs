//! The filter as a prediction model: hyperparameters chosen by the predictive likelihood
//! of the history, passes kept and extended as histories grow, forecasts with their
//! uncertainty, and the scoring of that uncertainty against later records.

use super::uncertainty::{cone_half_angle_rad, covariance_eigenvalues};
use super::{
    Filter, FilterPrior, FilterState, ForecastState, HyperparameterGrid, Hyperparameters,
    parameter_estimates,
};
use crate::domain::DailyRecord;
use crate::estimate::evaluate::{EvalMode, ModelPrediction, PredictedState, Predictor, tasks};
use crate::estimate::{EstimateError, History, RPM_TO_RAD_S, SatelliteModel};
use crate::physics::frames::{angle_between_rad, unit_vector_from_ra_dec};
use chrono::NaiveDate;
use nalgebra::{Matrix3, Vector3};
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
    fn states_at_end(&self, history: &History) -> Result<Vec<FilterState>, EstimateError> {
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
    /// over the history.
    pub fn forecast(
        &self,
        history: &History,
        dates: &[NaiveDate],
    ) -> Result<FilterPrediction, EstimateError> {
        if history.records().is_empty() {
            return Err(EstimateError::TooFewObservations {
                pairs: 0,
                needed: 1,
                parameters: 0,
            });
        }
        let candidates = self.grid.candidates();
        let ends = self.states_at_end(history)?;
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

impl Predictor for FilterPredictor {
    fn name(&self) -> &str {
        "filter"
    }

    fn predict(
        &self,
        history: &History,
        dates: &[NaiveDate],
    ) -> Result<ModelPrediction, EstimateError> {
        let p = self.forecast(history, dates)?;
        let states = p
            .states
            .iter()
            .map(|s| PredictedState {
                date: s.date,
                alpha_deg: s.alpha_rad.to_degrees(),
                delta_deg: s.delta_rad.to_degrees(),
                w_rpm: s.w_rad_s / RPM_TO_RAD_S,
            })
            .collect();
        let estimates = parameter_estimates(&p.start);
        let h = p.selection.hyperparameters;
        let summary = format!(
            "filter τ = {} d, σ⊥ = {}°/d, σ_z = {} rpm/d, noise × {} ({}, log L = {:.1} over {} updates of {} candidates); {}",
            h.correlation_time_days,
            h.transverse_sigma_deg_per_day,
            h.axial_sigma_rpm_per_day,
            h.measurement_noise_scale,
            p.selection.reason,
            p.selection.log_likelihood,
            p.selection.scored_updates,
            p.selection.candidates,
            estimates
                .iter()
                .map(|e| format!("{} = {:.3e} ± {:.1e}", e.name, e.value, e.sigma))
                .collect::<Vec<_>>()
                .join(", ")
        );
        let fit = serde_json::json!({
            "selection": p.selection,
            "estimates": estimates,
            "last_date": p.start.date,
            "summary": summary,
        });
        Ok(ModelPrediction {
            states,
            fit: Some(fit),
        })
    }
}

/// The uncertainty scores of one lead.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LeadUncertaintyScore {
    /// Lead (days).
    pub lead_days: i64,
    /// Days scored.
    pub n: usize,
    /// Fraction of days whose recorded axis lies inside the 68 % cone.
    pub axis_inside_68: f64,
    /// … inside the 90 % cone.
    pub axis_inside_90: f64,
    /// Fraction with |ΔW| ≤ 0.994 σ_W (68 %).
    pub w_inside_68: f64,
    /// Fraction with |ΔW| ≤ 1.645 σ_W (90 %).
    pub w_inside_90: f64,
    /// Mean log predictive density of the record (east, north, W in rad, rad, rpm; nats).
    pub mean_log_density: f64,
    /// Mean 90 % cone half-angle (deg).
    pub mean_cone_90_deg: f64,
    /// Mean σ_W (rpm).
    pub mean_sigma_w_rpm: f64,
}

/// Scores the filter's predicted uncertainty over the tasks of an evaluation mode: every
/// prediction made from `History::strictly_before` its first scored day, as
/// [`crate::estimate::evaluate::evaluate_model`] does. The predictive distribution of a
/// record is the predicted state's plus the record's noise (R).
pub fn score_uncertainty(
    predictor: &FilterPredictor,
    records: &[DailyRecord],
    mode: EvalMode,
    from: NaiveDate,
    to: NaiveDate,
) -> Result<Vec<LeadUncertaintyScore>, EstimateError> {
    struct Day {
        lead: i64,
        in68: bool,
        in90: bool,
        w68: bool,
        w90: bool,
        log_density: f64,
        cone90_rad: f64,
        sigma_w_rpm: f64,
    }
    let mut days = Vec::new();
    for (start, scored) in tasks(records, mode, from, to) {
        let first = records[scored[0]].date;
        let history = History::strictly_before(records, first);
        let dates: Vec<NaiveDate> = scored.iter().map(|&i| records[i].date).collect();
        let p = predictor.forecast(&history, &dates)?;
        for (s, &i) in p.states.iter().zip(&scored) {
            let rec = &records[i];
            let r = predictor.record_noise(p.selection.hyperparameters, s.delta_rad);
            let axis_cov = [
                [s.axis_cov_rad2[0][0] + r[(0, 0)], s.axis_cov_rad2[0][1]],
                [s.axis_cov_rad2[1][0], s.axis_cov_rad2[1][1] + r[(1, 1)]],
            ];
            let w_var = s.w_var_rpm2 + r[(2, 2)] / (RPM_TO_RAD_S * RPM_TO_RAD_S);
            let kp = unit_vector_from_ra_dec(s.alpha_rad, s.delta_rad);
            let kr =
                unit_vector_from_ra_dec(rec.alpha_deg.to_radians(), rec.delta_deg.to_radians());
            let theta = angle_between_rad(&kp, &kr);
            let cone90 = cone_half_angle_rad(&axis_cov, 0.9);
            let cone68 = cone_half_angle_rad(&axis_cov, 0.68);
            let dw = rec.w_rpm - s.w_rad_s / RPM_TO_RAD_S;
            let sw = w_var.sqrt();
            // Log density of (east, north, W) under the predictive Gaussian (W in rpm).
            let east = Vector3::new(-s.alpha_rad.sin(), s.alpha_rad.cos(), 0.0);
            let north = kp.cross(&east);
            let x = [(kr - kp).dot(&east), (kr - kp).dot(&north)];
            let det = axis_cov[0][0] * axis_cov[1][1] - axis_cov[0][1] * axis_cov[1][0];
            let (l1, _) = covariance_eigenvalues(&axis_cov);
            let log_density = if det > 0.0 && l1 > 0.0 && w_var > 0.0 {
                let q = (axis_cov[1][1] * x[0] * x[0] - 2.0 * axis_cov[0][1] * x[0] * x[1]
                    + axis_cov[0][0] * x[1] * x[1])
                    / det;
                -0.5 * (q + det.ln() + 2.0 * std::f64::consts::TAU.ln())
                    - 0.5 * (dw * dw / w_var + (std::f64::consts::TAU * w_var).ln())
            } else {
                f64::NAN
            };
            days.push(Day {
                lead: (rec.date - records[start].date).num_days(),
                in68: theta <= cone68,
                in90: theta <= cone90,
                w68: dw.abs() <= 0.994_457_883 * sw,
                w90: dw.abs() <= 1.644_853_627 * sw,
                log_density,
                cone90_rad: cone90,
                sigma_w_rpm: sw,
            });
        }
    }
    let mut leads: Vec<i64> = days.iter().map(|d| d.lead).collect();
    leads.sort_unstable();
    leads.dedup();
    Ok(leads
        .into_iter()
        .map(|lead| {
            let v: Vec<&Day> = days.iter().filter(|d| d.lead == lead).collect();
            let n = v.len() as f64;
            let frac = |f: &dyn Fn(&Day) -> bool| v.iter().filter(|d| f(d)).count() as f64 / n;
            let mean = |f: &dyn Fn(&Day) -> f64| v.iter().map(|d| f(d)).sum::<f64>() / n;
            LeadUncertaintyScore {
                lead_days: lead,
                n: v.len(),
                axis_inside_68: frac(&|d| d.in68),
                axis_inside_90: frac(&|d| d.in90),
                w_inside_68: frac(&|d| d.w68),
                w_inside_90: frac(&|d| d.w90),
                mean_log_density: mean(&|d| d.log_density),
                mean_cone_90_deg: mean(&|d| d.cone90_rad.to_degrees()),
                mean_sigma_w_rpm: mean(&|d| d.sigma_w_rpm),
            }
        })
        .collect())
}
