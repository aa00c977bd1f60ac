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
    /// Mean pointing error θ over them (deg), all leads together.
    pub mean_pointing_error_deg: f64,
    /// Mean |ΔW| over them (rpm), all leads together.
    pub mean_abs_d_w_rpm: f64,
    /// The same by lead (days from the forecast's base record to the scored day),
    /// increasing: short leads score lower, so models are compared lead by lead.
    pub by_lead: Vec<LeadScores>,
}

/// A model's scored forecasts at one lead.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LeadScores {
    /// Lead (days).
    pub lead_days: i64,
    /// Forecast days scored at this lead.
    pub scored_days: i64,
    /// Mean pointing error θ over them (deg).
    pub mean_pointing_error_deg: f64,
    /// Mean |ΔW| over them (rpm).
    pub mean_abs_d_w_rpm: f64,
}

impl ModelTrackRecord {
    /// The model's record from its scores by lead (any order): the totals are the means
    /// over every scored day.
    pub fn from_leads(model: impl Into<String>, mut by_lead: Vec<LeadScores>) -> Self {
        by_lead.sort_by_key(|l| l.lead_days);
        let scored_days: i64 = by_lead.iter().map(|l| l.scored_days).sum();
        let weighted = |f: fn(&LeadScores) -> f64| {
            if scored_days == 0 {
                f64::NAN
            } else {
                by_lead
                    .iter()
                    .map(|l| f(l) * l.scored_days as f64)
                    .sum::<f64>()
                    / scored_days as f64
            }
        };
        ModelTrackRecord {
            model: model.into(),
            scored_days,
            mean_pointing_error_deg: weighted(|l| l.mean_pointing_error_deg),
            mean_abs_d_w_rpm: weighted(|l| l.mean_abs_d_w_rpm),
            by_lead,
        }
    }

    /// The model's scores at `lead_days`, if it has any.
    pub fn at_lead(&self, lead_days: i64) -> Option<&LeadScores> {
        self.by_lead.iter().find(|l| l.lead_days == lead_days)
    }
}

impl Store {
    /// The track record of every model that made daily-update forecasts of `satellite`
    /// from a record before `latest` and scored on a record up to `latest` (nothing after
    /// `latest` is seen), by model name, each by lead.
    pub async fn model_track_records(
        &self,
        satellite: &str,
        latest: NaiveDate,
    ) -> StoreResult<Vec<ModelTrackRecord>> {
        let sat = satellite_id(&self.pool, satellite).await?;
        let latest = latest.format(DATE_FMT).to_string();
        let rows: Vec<(String, i64, i64, f64, f64)> = sqlx::query_as(
            "SELECT r.model, s.lead_days, COUNT(*), AVG(s.pointing_error_deg), \
                    AVG(ABS(s.d_w_rpm)) \
             FROM forecast_scores s \
             JOIN forecast_points p ON p.satellite_id = s.satellite_id AND p.mode = s.mode \
                  AND p.base_date = s.base_date AND p.target_date = s.target_date \
             JOIN job_runs jr ON jr.job_id = p.job_id AND jr.satellite_id = p.satellite_id \
                  AND jr.mode = p.mode \
             JOIN prediction_runs r ON r.id = jr.run_id \
             WHERE s.satellite_id = ? AND s.mode = 'daily_update' AND s.base_date < ? \
                   AND s.target_date <= ? \
             GROUP BY r.model, s.lead_days ORDER BY r.model, s.lead_days",
        )
        .bind(sat)
        .bind(latest.clone())
        .bind(latest)
        .fetch_all(&self.pool)
        .await?;
        let mut out: Vec<(String, Vec<LeadScores>)> = Vec::new();
        for (model, lead_days, n, theta, dw) in rows {
            let lead = LeadScores {
                lead_days,
                scored_days: n,
                mean_pointing_error_deg: theta,
                mean_abs_d_w_rpm: dw,
            };
            match out.last_mut() {
                Some((m, leads)) if *m == model => leads.push(lead),
                _ => out.push((model, vec![lead])),
            }
        }
        Ok(out
            .into_iter()
            .map(|(model, leads)| ModelTrackRecord::from_leads(model, leads))
            .collect())
    }
}
