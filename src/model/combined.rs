//! `combined`: residual dipole + eddy currents + gravity gradient (+ optional bias and
//! solar-radiation torque) in IGRF, spin-averaged; the parameters are fitted on the
//! history ([`crate::estimate::prepare`]; a-priori parameters, with the reason, when the
//! history cannot determine them), plus the spin-rate memory.
//!
//! One prediction is one continuous integration of the spin-averaged equations from the
//! start record to the last requested date, the states sampled at each requested date.

use super::{
    ModelError, ModelKind, ModelPrediction, NamedEstimate, ParameterEstimate, PredictedState,
    Predictor,
};
use crate::estimate::{
    FitConfig, History, PreparedParameters, SatelliteModel, prepare, record_state,
};
use crate::work::Work;
use chrono::NaiveDate;

/// `combined` (see the module docs).
#[derive(Debug, Clone)]
pub struct Combined {
    /// The satellite's physical model.
    pub model: SatelliteModel,
    /// What to fit.
    pub config: FitConfig,
}

/// The run-metadata form of the parameters prepared for a prediction from `cutoff` on.
fn parameter_estimate(cutoff: NaiveDate, prepared: &PreparedParameters) -> ParameterEstimate {
    ParameterEstimate {
        cutoff,
        pairs: prepared.fit.as_ref().map_or(0, |f| f.pairs),
        estimates: prepared
            .fit
            .as_ref()
            .map(|f| f.estimates.iter().map(NamedEstimate::from).collect())
            .unwrap_or_default(),
        dipole_z_a_m2: prepared.parameters.dipole_z_a_m2,
        eddy_m4_ohm: prepared.parameters.eddy_m4_ohm,
        spin_rate_correction_rpm_per_day: prepared
            .spin_rate
            .as_ref()
            .map_or(0.0, |c| c.rate_rpm_per_day),
        rms_angle_deg: prepared.fit.as_ref().map(|f| f.rms_angle_deg),
        refused: prepared.refused.clone(),
        warnings: prepared
            .fit
            .as_ref()
            .map(|f| f.warnings.clone())
            .unwrap_or_default(),
    }
}

impl Predictor for Combined {
    fn kind(&self) -> ModelKind {
        ModelKind::Combined
    }

    fn predict(
        &self,
        history: &History,
        dates: &[NaiveDate],
        work: &Work,
    ) -> Result<ModelPrediction, ModelError> {
        let last = super::start_record(history, dates)?;
        let prepared = prepare(&self.model, history, &self.config, work)?;
        // The JSON of the prepared parameters, with their one-line summary (what the run
        // notes and the table format print).
        let summary = prepared.summary();
        let mut fit_json = serde_json::to_value(&prepared).unwrap_or(serde_json::Value::Null);
        if let Some(o) = fit_json.as_object_mut() {
            o.insert("summary".into(), summary.clone().into());
        }
        // The start date itself is the start record (no propagation).
        let ahead: Vec<NaiveDate> = dates.iter().copied().filter(|d| *d > last.date).collect();
        let mut propagated = if ahead.is_empty() {
            Vec::new()
        } else {
            self.model
                .predict(&prepared.parameters, last.date, record_state(last), &ahead)?
        }
        .into_iter();
        let start = record_state(last);
        let states = dates
            .iter()
            .map(|d| {
                let s = if *d > last.date {
                    propagated.next().unwrap_or(start)
                } else {
                    start
                };
                PredictedState::from_propagated(*d, s.alpha_rad, s.delta_rad, s.spin_rate_rad_s)
            })
            .collect();
        let cutoff = history.cutoff();
        Ok(ModelPrediction {
            states,
            fit: Some(fit_json),
            parameters: Some(parameter_estimate(cutoff, &prepared)),
            notes: vec![format!("combined parameters before {cutoff}: {summary}")],
            td88_extrapolated: false,
            cut_reason: None,
        })
    }
}
