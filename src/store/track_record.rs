//! The track record of the prediction models: the nightly job's scored daily-update
//! forecasts (`forecast_scores`) by the model that made them — the night's model and every
//! candidate model scored beside it, from the same latest record.

use std::collections::BTreeMap;

use chrono::NaiveDate;
use serde::Serialize;

use super::{DATE_FMT, Store, StoreResult, parse_date, satellite_id};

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
    /// Every scored forecast day, by base and target date: two models are compared on
    /// the forecast days both scored.
    #[serde(skip)]
    pub days: Vec<ScoredDay>,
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

/// One scored forecast day of a model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScoredDay {
    /// The record the forecast started from.
    pub base_date: NaiveDate,
    /// The day scored.
    pub target_date: NaiveDate,
    /// target − base (days).
    pub lead_days: i64,
    /// Pointing error θ (deg).
    pub pointing_error_deg: f64,
    /// |ΔW| (rpm).
    pub abs_d_w_rpm: f64,
}

impl ModelTrackRecord {
    /// The model's record from its scored days (any order): the totals are the means over
    /// every scored day, `by_lead` the means at each lead.
    pub fn from_days(model: impl Into<String>, mut days: Vec<ScoredDay>) -> Self {
        days.sort_by_key(|d| (d.base_date, d.target_date));
        let mut leads: BTreeMap<i64, (i64, f64, f64)> = BTreeMap::new();
        for d in &days {
            let l = leads.entry(d.lead_days).or_default();
            l.0 += 1;
            l.1 += d.pointing_error_deg;
            l.2 += d.abs_d_w_rpm;
        }
        let by_lead = leads
            .into_iter()
            .map(|(lead_days, (n, theta, dw))| LeadScores {
                lead_days,
                scored_days: n,
                mean_pointing_error_deg: theta / n as f64,
                mean_abs_d_w_rpm: dw / n as f64,
            })
            .collect();
        let n = days.len();
        let mean = |f: fn(&ScoredDay) -> f64| {
            if n == 0 {
                f64::NAN
            } else {
                days.iter().map(f).sum::<f64>() / n as f64
            }
        };
        ModelTrackRecord {
            model: model.into(),
            scored_days: n as i64,
            mean_pointing_error_deg: mean(|d| d.pointing_error_deg),
            mean_abs_d_w_rpm: mean(|d| d.abs_d_w_rpm),
            by_lead,
            days,
        }
    }

    /// The model's scores at `lead_days`, if it has any.
    pub fn at_lead(&self, lead_days: i64) -> Option<&LeadScores> {
        self.by_lead.iter().find(|l| l.lead_days == lead_days)
    }
}

impl Store {
    /// The track record of every model that made daily-update forecasts of `satellite`
    /// scored on a record before `latest` (nothing from `latest` on is seen), by model
    /// name, each with its scored days and by lead. A night scores the forecasts of its
    /// own latest record only after it has chosen its model, so the scores on `latest`
    /// are left out: a night run again later (a replay, or one forced after later nights
    /// stored those scores) chooses from what the night itself saw.
    pub async fn model_track_records(
        &self,
        satellite: &str,
        latest: NaiveDate,
    ) -> StoreResult<Vec<ModelTrackRecord>> {
        let sat = satellite_id(&self.pool, satellite).await?;
        let latest = latest.format(DATE_FMT).to_string();
        let rows: Vec<(String, String, String, i64, f64, f64)> = sqlx::query_as(
            "SELECT model, base_date, target_date, lead_days, pointing_error_deg, ABS(d_w_rpm) \
             FROM forecast_scores \
             WHERE satellite_id = ? AND mode = 'daily_update' AND base_date < ? AND target_date < ? \
             ORDER BY model, base_date, target_date",
        )
        .bind(sat)
        .bind(latest.clone())
        .bind(latest)
        .fetch_all(&self.pool)
        .await?;
        let mut out: Vec<(String, Vec<ScoredDay>)> = Vec::new();
        for (model, base, target, lead_days, theta, dw) in rows {
            let day = ScoredDay {
                base_date: parse_date(&base)?,
                target_date: parse_date(&target)?,
                lead_days,
                pointing_error_deg: theta,
                abs_d_w_rpm: dw,
            };
            match out.last_mut() {
                Some((m, days)) if *m == model => days.push(day),
                _ => out.push((model, vec![day])),
            }
        }
        Ok(out
            .into_iter()
            .map(|(model, days)| ModelTrackRecord::from_days(model, days))
            .collect())
    }
}
