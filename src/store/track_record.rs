//! The track record of the prediction models: the nightly job's scored forecasts
//! (`forecast_scores`) by the model of the run that made them (the forecast point's job →
//! `job_runs` → `prediction_runs.model`).

use chrono::NaiveDate;
use serde::Serialize;

use super::{DATE_FMT, Store, StoreResult, satellite_id};

/// The scored daily-update forecasts of one model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelTrackRecord {
    /// The model's wire name.
    pub model: String,
    /// Forecast days scored.
    pub scored_days: i64,
    /// Mean pointing error θ over them (deg).
    pub mean_pointing_error_deg: f64,
    /// Mean |ΔW| over them (rpm).
    pub mean_abs_d_w_rpm: f64,
}

impl Store {
    /// The track record of every model that made daily-update forecasts of `satellite`
    /// from a record before `latest` and scored on a record up to `latest` (nothing after
    /// `latest` is seen), by model name.
    pub async fn model_track_records(
        &self,
        satellite: &str,
        latest: NaiveDate,
    ) -> StoreResult<Vec<ModelTrackRecord>> {
        let sat = satellite_id(&self.pool, satellite).await?;
        let latest = latest.format(DATE_FMT).to_string();
        let rows: Vec<(String, i64, f64, f64)> = sqlx::query_as(
            "SELECT r.model, COUNT(*), AVG(s.pointing_error_deg), AVG(ABS(s.d_w_rpm)) \
             FROM forecast_scores s \
             JOIN forecast_points p ON p.satellite_id = s.satellite_id AND p.mode = s.mode \
                  AND p.base_date = s.base_date AND p.target_date = s.target_date \
             JOIN job_runs jr ON jr.job_id = p.job_id AND jr.satellite_id = p.satellite_id \
                  AND jr.mode = p.mode \
             JOIN prediction_runs r ON r.id = jr.run_id \
             WHERE s.satellite_id = ? AND s.mode = 'daily_update' AND s.base_date < ? \
                   AND s.target_date <= ? \
             GROUP BY r.model ORDER BY r.model",
        )
        .bind(sat)
        .bind(latest.clone())
        .bind(latest)
        .fetch_all(&self.pool)
        .await?;
        Ok(rows
            .into_iter()
            .map(|(model, n, theta, dw)| ModelTrackRecord {
                model,
                scored_days: n,
                mean_pointing_error_deg: theta,
                mean_abs_d_w_rpm: dw,
            })
            .collect())
    }
}
