//! `filter`: the sequential estimator of [`crate::estimate::filter`] (an extended Kalman
//! filter over the spin-averaged model, docs/filter.md) as a prediction model. Every
//! predicted state carries its covariance ([`StateUncertainty`]).

use super::{ModelError, ModelKind, ModelPrediction, PredictedState, Predictor, StateUncertainty};
use crate::estimate::History;
use crate::estimate::filter::{FilterPredictor, parameter_estimates};
use crate::units::rpm_from_rad_s;
use crate::work::Work;
use chrono::NaiveDate;

impl Predictor for FilterPredictor {
    fn kind(&self) -> ModelKind {
        ModelKind::Filter
    }

    fn predict(
        &self,
        history: &History,
        dates: &[NaiveDate],
        work: &Work,
    ) -> Result<ModelPrediction, ModelError> {
        let last = super::start_record(history)?;
        super::check_dates(last.date, dates)?;
        let p = self.forecast(history, dates, work)?;
        let states = p
            .states
            .iter()
            .map(|s| PredictedState {
                date: s.date,
                alpha_deg: s.alpha_rad.to_degrees(),
                delta_deg: s.delta_rad.to_degrees(),
                w_rpm: rpm_from_rad_s(s.w_rad_s),
                uncertainty: Some(StateUncertainty {
                    axis_cov_rad2: s.axis_cov_rad2,
                    w_var_rpm2: s.w_var_rpm2,
                }),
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
            notes: vec![summary],
            ..ModelPrediction::default()
        })
    }
}
