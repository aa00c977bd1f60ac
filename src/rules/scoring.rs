//! Scoring earlier forecasts against the records that arrived since.
//!
//! Every nightly job keeps its forecast (the rows after the last record, per mode) as a
//! snapshot, and the daily-update forecast of every candidate model beside it: model, base
//! date (the last record the forecast starts from), target date, predicted α, δ, W. When a
//! later record exists for a target date the forecast is scored:
//!
//! - pointing error θ = angle between predicted and recorded spin axes (seed 001 eqs.
//!   61–67, computed with the robust [`angle_between_rad`]);
//! - Δα = α_pred − α_rec wrapped into (−180°, 180°], Δδ = δ_pred − δ_rec,
//!   ΔW = W_pred − W_rec (rpm);
//! - lead time = target − base (days): 1 day, 2 days, ….
//!
//! A target whose record follows a manoeuvre, or any forecast across a manoeuvre (a
//! manoeuvre record in (base, target]), is not scored: no attitude model predicts a
//! commanded manoeuvre, just as the engine leaves such rows out of its statistics.

use std::collections::BTreeMap;

use chrono::NaiveDate;
use serde::{Deserialize, Serialize};

use crate::domain::DailyRecord;
use crate::physics::frames::{angle_between_rad, unit_vector_from_ra_dec, wrap_pi};

/// One forecast day as kept for scoring.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ForecastPoint {
    /// The model that made the forecast (its wire name, [`crate::model::ModelKind::as_str`]).
    pub model: String,
    /// Prediction mode (`daily_update` / `no_update`).
    pub mode: String,
    /// Date of the last record the forecast started from.
    pub base_date: NaiveDate,
    /// Predicted day (00:00 UTC).
    pub target_date: NaiveDate,
    /// Predicted α (deg).
    pub alpha_deg: f64,
    /// Predicted δ (deg).
    pub delta_deg: f64,
    /// Predicted W (rpm).
    pub w_rpm: f64,
}

/// The score of one forecast day against its record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct ForecastScore {
    /// The model that made the forecast.
    pub model: String,
    /// Prediction mode.
    pub mode: String,
    /// Date of the last record the forecast started from.
    #[schema(value_type = String, format = Date)]
    pub base_date: NaiveDate,
    /// Predicted day.
    #[schema(value_type = String, format = Date)]
    pub target_date: NaiveDate,
    /// target − base (days).
    pub lead_days: i64,
    /// Pointing error θ (deg).
    pub pointing_error_deg: f64,
    /// Δα, wrapped into (−180°, 180°] (deg).
    pub d_alpha_deg: f64,
    /// Δδ (deg).
    pub d_delta_deg: f64,
    /// ΔW (rpm).
    pub d_w_rpm: f64,
}

/// Scores every forecast point whose target has a record (see the module docs for what
/// is left out). `records` in any order.
pub fn score_forecasts(points: &[ForecastPoint], records: &[DailyRecord]) -> Vec<ForecastScore> {
    let by_date: BTreeMap<NaiveDate, &DailyRecord> = records.iter().map(|r| (r.date, r)).collect();
    let mut out = Vec::new();
    for p in points {
        let Some(rec) = by_date.get(&p.target_date) else {
            continue;
        };
        if p.target_date <= p.base_date {
            continue;
        }
        let crosses_manoeuvre = by_date
            .range((
                std::ops::Bound::Excluded(p.base_date),
                std::ops::Bound::Included(p.target_date),
            ))
            .any(|(_, r)| r.attitude_manoeuvre);
        if crosses_manoeuvre {
            continue;
        }
        let predicted = unit_vector_from_ra_dec(p.alpha_deg.to_radians(), p.delta_deg.to_radians());
        let recorded =
            unit_vector_from_ra_dec(rec.alpha_deg.to_radians(), rec.delta_deg.to_radians());
        out.push(ForecastScore {
            model: p.model.clone(),
            mode: p.mode.clone(),
            base_date: p.base_date,
            target_date: p.target_date,
            lead_days: (p.target_date - p.base_date).num_days(),
            pointing_error_deg: angle_between_rad(&predicted, &recorded).to_degrees(),
            d_alpha_deg: wrap_pi((p.alpha_deg - rec.alpha_deg).to_radians()).to_degrees(),
            d_delta_deg: p.delta_deg - rec.delta_deg,
            d_w_rpm: p.w_rpm - rec.w_rpm,
        });
    }
    out
}

/// Count, mean, sample standard deviation, RMS and largest magnitude of a set of errors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct ErrorStats {
    /// Number of values.
    pub count: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (n − 1); `None` with fewer than two values.
    pub std: Option<f64>,
    /// Root mean square.
    pub rms: f64,
    /// Largest |value|.
    pub max_abs: f64,
}

impl ErrorStats {
    /// Statistics of `values`; `None` when empty.
    pub fn of(values: &[f64]) -> Option<ErrorStats> {
        if values.is_empty() {
            return None;
        }
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let std = (values.len() > 1)
            .then(|| (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt());
        let rms = (values.iter().map(|v| v * v).sum::<f64>() / n).sqrt();
        let max_abs = values.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        Some(ErrorStats {
            count: values.len(),
            mean,
            std,
            rms,
            max_abs,
        })
    }
}

/// Forecast accuracy of one mode at one lead time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct LeadAccuracy {
    /// Prediction mode.
    pub mode: String,
    /// Lead time (days).
    pub lead_days: i64,
    /// Number of scored forecast days.
    pub count: usize,
    /// Pointing error θ (deg).
    pub pointing_error_deg: ErrorStats,
    /// Δα (deg).
    pub d_alpha_deg: ErrorStats,
    /// Δδ (deg).
    pub d_delta_deg: ErrorStats,
    /// ΔW (rpm).
    pub d_w_rpm: ErrorStats,
}

/// Groups scores by (mode, lead time) and summarises each group, ordered by mode then lead.
pub fn accuracy_by_lead(scores: &[ForecastScore]) -> Vec<LeadAccuracy> {
    let mut groups: BTreeMap<(String, i64), Vec<&ForecastScore>> = BTreeMap::new();
    for s in scores {
        groups
            .entry((s.mode.clone(), s.lead_days))
            .or_default()
            .push(s);
    }
    groups
        .into_iter()
        .filter_map(|((mode, lead_days), g)| {
            let col = |f: fn(&ForecastScore) -> f64| g.iter().map(|s| f(s)).collect::<Vec<f64>>();
            Some(LeadAccuracy {
                mode,
                lead_days,
                count: g.len(),
                pointing_error_deg: ErrorStats::of(&col(|s| s.pointing_error_deg))?,
                d_alpha_deg: ErrorStats::of(&col(|s| s.d_alpha_deg))?,
                d_delta_deg: ErrorStats::of(&col(|s| s.d_delta_deg))?,
                d_w_rpm: ErrorStats::of(&col(|s| s.d_w_rpm))?,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn d(s: &str) -> NaiveDate {
        s.parse().unwrap()
    }

    fn rec(date: &str, alpha_deg: f64, delta_deg: f64, w_rpm: f64, manoeuvre: bool) -> DailyRecord {
        DailyRecord {
            attitude_manoeuvre: manoeuvre,
            ..DailyRecord::axis_and_spin(d(date), alpha_deg, delta_deg, w_rpm)
        }
    }

    fn point(
        base: &str,
        target: &str,
        alpha_deg: f64,
        delta_deg: f64,
        w_rpm: f64,
    ) -> ForecastPoint {
        ForecastPoint {
            model: "trend".into(),
            mode: "daily_update".into(),
            base_date: d(base),
            target_date: d(target),
            alpha_deg,
            delta_deg,
            w_rpm,
        }
    }

    #[test]
    fn scores_by_lead_time_with_wrapped_alpha() {
        // axis on the equator: 0.3° in α is a 0.3° pointing error
        let records = [
            rec("2002-03-13", 359.9, 0.0, 33.5, false),
            rec("2002-03-14", 0.1, 0.2, 33.4, false),
        ];
        let points = [
            point("2002-03-12", "2002-03-13", 0.2, 0.0, 33.6),
            point("2002-03-12", "2002-03-14", 0.1, 0.0, 33.5),
            point("2002-03-12", "2002-03-15", 0.1, 0.0, 33.5), // no record yet
        ];
        let s = score_forecasts(&points, &records);
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].lead_days, 1);
        assert!(s.iter().all(|s| s.model == "trend"), "{s:?}");
        assert!(
            (s[0].d_alpha_deg - 0.3).abs() < 1e-9,
            "{}",
            s[0].d_alpha_deg
        );
        assert!((s[0].pointing_error_deg - 0.3).abs() < 1e-9);
        assert!((s[0].d_w_rpm - 0.1).abs() < 1e-9);
        assert_eq!(s[1].lead_days, 2);
        assert!((s[1].d_delta_deg + 0.2).abs() < 1e-12);
        assert!((s[1].pointing_error_deg - 0.2).abs() < 1e-9);
        let acc = accuracy_by_lead(&s);
        assert_eq!(acc.len(), 2);
        assert_eq!((acc[0].lead_days, acc[0].count), (1, 1));
        assert_eq!(acc[0].pointing_error_deg.std, None);
    }

    #[test]
    fn forecasts_across_a_manoeuvre_are_not_scored() {
        let records = [
            rec("2002-02-04", 281.28, 63.44, 34.63, false),
            rec("2002-02-05", 280.05, 63.39, 34.63, true),
            rec("2002-02-06", 280.06, 63.47, 34.62, false),
        ];
        let points = [
            point("2002-02-04", "2002-02-05", 281.2, 63.6, 34.6),
            point("2002-02-04", "2002-02-06", 281.1, 63.7, 34.6),
            point("2002-02-05", "2002-02-06", 280.06, 63.47, 34.62),
        ];
        let s = score_forecasts(&points, &records);
        assert_eq!(s.len(), 1);
        assert_eq!(s[0].base_date, d("2002-02-05"));
        assert!(s[0].pointing_error_deg < 1e-9);
    }

    #[test]
    fn error_stats() {
        let st = ErrorStats::of(&[1.0, -3.0]).unwrap();
        assert_eq!(st.mean, -1.0);
        assert!((st.std.unwrap() - 8f64.sqrt()).abs() < 1e-12);
        assert!((st.rms - 5f64.sqrt()).abs() < 1e-12);
        assert_eq!(st.max_abs, 3.0);
        assert!(ErrorStats::of(&[]).is_none());
    }
}
