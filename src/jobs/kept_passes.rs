//! The `filter` model's passes kept in the store between nightly jobs (table
//! `filter_passes`): before a satellite's runs the stored passes are restored into the
//! process's filter of that satellite (when they cover more records than it has and pass
//! its recomputation check, [`FilterPredictor::restore`]); after the runs the passes, now
//! extended by the new records, are stored again. A cron `spinaxis nightly` therefore
//! extends yesterday's passes by one record instead of running every hyperparameter
//! candidate over the whole history. Failing to read or write them never fails a job: the
//! passes are then computed as without a store.

use std::sync::Arc;

use crate::domain::Satellite;
use crate::estimate::filter::FilterPredictor;
use crate::estimate::filter::predictor::PassSnapshot;
use crate::model::{ModelContext, shared_filter};
use crate::store::Store;
use crate::store::filter_passes::passes_fingerprint;

/// The passes read for one satellite's runs.
#[derive(Debug)]
pub struct KeptPasses {
    filter: Arc<FilterPredictor>,
    fingerprint: String,
    stored: Option<PassSnapshot>,
}

/// Reads the stored passes of `satellite`'s filter (the process's, built for `context`).
pub async fn load(store: &Store, context: &ModelContext<'_>) -> Option<KeptPasses> {
    let sat = context.satellite;
    let filter = match shared_filter(context) {
        Ok(f) => f,
        Err(e) => {
            tracing::warn!(satellite = %sat.name, error = %e, "filter passes not read");
            return None;
        }
    };
    let fingerprint = passes_fingerprint(&filter.fingerprint());
    let stored = match store.load_filter_passes(&sat.name, &fingerprint).await {
        Ok(s) => s,
        Err(e) => {
            tracing::warn!(satellite = %sat.name, error = %e, "stored filter passes not read");
            None
        }
    };
    Some(KeptPasses {
        filter,
        fingerprint,
        stored,
    })
}

impl KeptPasses {
    /// Restores the stored passes into the filter (blocking: the check recomputes a few
    /// filter steps).
    pub fn restore(&mut self, satellite: &Satellite) {
        if let Some(s) = self.stored.clone() {
            let records = s.records.len();
            match self.filter.restore(s) {
                Ok(()) => {
                    tracing::info!(satellite = %satellite.name, records, "filter passes restored")
                }
                Err(reason) => {
                    tracing::info!(satellite = %satellite.name, records, ?reason, "stored filter passes not used")
                }
            }
        }
    }

    /// Stores the filter's passes when they differ from those read (new records, or
    /// forecasts computed or extended from their states).
    pub async fn save(self, store: &Store, satellite: &Satellite) {
        let Some(now) = self.filter.snapshot() else {
            return;
        };
        if self.stored.as_ref() == Some(&now) {
            return;
        }
        if let Err(e) = store
            .save_filter_passes(&satellite.name, &self.fingerprint, &now)
            .await
        {
            tracing::warn!(satellite = %satellite.name, error = %e, "filter passes not stored");
        }
    }
}
