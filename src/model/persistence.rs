//! `persistence`: tomorrow = today — the start record repeated at every date.

use super::{ModelError, ModelKind, ModelPrediction, PredictedState, Predictor};
use crate::estimate::History;
use crate::work::Work;
use chrono::NaiveDate;

/// `persistence`: every prediction repeats its start record (the baseline every model
/// must beat).
#[derive(Debug, Clone, Copy, Default)]
pub struct Persistence;

impl Predictor for Persistence {
    fn kind(&self) -> ModelKind {
        ModelKind::Persistence
    }

    fn predict(
        &self,
        history: &History,
        dates: &[NaiveDate],
        _work: &Work,
    ) -> Result<ModelPrediction, ModelError> {
        let last = super::start_record(history, dates)?;
        let states = dates
            .iter()
            .map(|d| PredictedState {
                date: *d,
                alpha_deg: last.alpha_deg,
                delta_deg: last.delta_deg,
                w_rpm: last.w_rpm,
                uncertainty: None,
            })
            .collect();
        Ok(ModelPrediction {
            states,
            ..ModelPrediction::default()
        })
    }
}
