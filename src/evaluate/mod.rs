//! Honest evaluation of any set of prediction models ([`crate::model`]) against the
//! records: every prediction is made from a [`History`] cut strictly before the first day
//! it is scored on. The two baselines, `persistence` and `trend`, are always scored beside
//! the models asked for, on the same days.
//!
//! Modes ([`Mode`]):
//! - `daily-update`: each record day d in (from, to] that is not a manoeuvre day is
//!   predicted from the record of the day before (lead 1 day), with parameters fitted on
//!   `History::strictly_before(d)`;
//! - `no-update`: from the record at `from`, propagate to every record day up to `to`
//!   (lead = days since the arc's start); a manoeuvre record in between starts a new arc
//!   from that record, re-fitted on the records before the arc's first scored day. Arc
//!   starts (the restart rows) are not scored;
//! - `forecast` (rolling origin): from every record in [from, to), propagate to each
//!   record of the next `horizon_days` days within the same arc (a manoeuvre ends the
//!   forecast), fitted on the records strictly before the first forecast day — what the
//!   nightly job's forecast product delivers, scored at leads 1 … horizon.
//!
//! Statistics are means over the scored days of the pointing error θ (the angle between
//! predicted and recorded axes, seed 001 eqs. 61–62 computed robustly), |Δα|, |Δδ| and
//! |ΔW| (predicted − recorded), by lead day and overall.

use crate::domain::DailyRecord;
use crate::estimate::History;
use crate::model::{ModelError, Persistence, PredictedState, Predictor, Trend};
use crate::physics::frames::{angle_between_rad, unit_vector_from_ra_dec, wrap_pi};
use crate::predict::Mode;
use crate::work::Work;
use chrono::NaiveDate;
use serde::Serialize;
use std::collections::BTreeMap;

/// One scored day.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct ScoredDay {
    /// Record date.
    pub date: NaiveDate,
    /// Lead (days since the prediction's start record).
    pub lead_days: i64,
    /// Pointing error θ (deg).
    pub pointing_error_deg: f64,
    /// Δα predicted − recorded (deg, wrapped to (−180, 180]).
    pub d_alpha_deg: f64,
    /// Δδ (deg).
    pub d_delta_deg: f64,
    /// ΔW (rpm).
    pub d_w_rpm: f64,
}

/// Statistics for one lead.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct LeadStats {
    /// Lead (days).
    pub lead_days: i64,
    /// Days scored.
    pub n: usize,
    /// Mean θ (deg).
    pub pointing_error_deg: f64,
    /// Mean |Δα| (deg): of the absolute values (a day's `d_alpha_deg` is signed).
    pub mean_abs_d_alpha_deg: f64,
    /// Mean |Δδ| (deg): of the absolute values (a day's `d_delta_deg` is signed).
    pub mean_abs_d_delta_deg: f64,
    /// Mean |ΔW| (rpm): of the absolute values (a day's `d_w_rpm` is signed).
    pub mean_abs_d_w_rpm: f64,
}

/// One prediction arc (a start record and the days scored from it).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct ArcResult {
    /// The start record's date.
    pub start: NaiveDate,
    /// Days scored.
    pub days: Vec<ScoredDay>,
    /// The fit used, if any.
    #[schema(value_type = Option<Object>)]
    pub fit: Option<serde_json::Value>,
}

/// The evaluation of one model.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct ModelEvaluation {
    /// Mean θ over all scored days (deg).
    pub mean_pointing_error_deg: f64,
    /// Mean |ΔW| over all scored days (rpm).
    pub mean_abs_d_w_rpm: f64,
    /// By lead day.
    pub by_lead_day: Vec<LeadStats>,
    /// The fits (one per arc/prediction), keyed by the prediction's start date.
    #[schema(value_type = Object)]
    pub parameters: BTreeMap<String, serde_json::Value>,
    /// The arcs with their scored days.
    pub arcs: Vec<ArcResult>,
}

/// The full evaluation report (the `spinaxis evaluate --format json` shape).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Evaluation {
    /// Satellite name.
    pub satellite: String,
    /// Mode (`daily-update`, `no-update`, `forecast`).
    #[schema(value_type = String, example = "daily-update")]
    pub mode: Mode,
    /// First date (prediction start / exclusive scoring bound).
    pub from: NaiveDate,
    /// Last scored date.
    pub to: NaiveDate,
    /// One entry per model compared.
    pub models: BTreeMap<String, ModelEvaluation>,
}

/// The prediction tasks of a mode over [from, to]: (start record index, scored record
/// indices). Manoeuvre days are never scored; in no-update mode they start a new arc.
///
/// `horizon_days` is used by [`Mode::Forecast`] only.
pub fn tasks(
    records: &[DailyRecord],
    mode: Mode,
    horizon_days: u32,
    from: NaiveDate,
    to: NaiveDate,
) -> Vec<(usize, Vec<usize>)> {
    let idx: Vec<usize> = (0..records.len())
        .filter(|&i| records[i].date >= from && records[i].date <= to)
        .collect();
    let mut out = Vec::new();
    match mode {
        Mode::DailyUpdate => {
            for &i in &idx {
                if i > 0 && records[i].date > from && !records[i].attitude_manoeuvre {
                    out.push((i - 1, vec![i]));
                }
            }
        }
        Mode::NoUpdate => {
            let mut start: Option<usize> = None;
            let mut scored = Vec::new();
            for &i in &idx {
                if start.is_none() || records[i].attitude_manoeuvre {
                    if let Some(s) = start.take() {
                        out.push((s, std::mem::take(&mut scored)));
                    }
                    start = Some(i);
                } else {
                    scored.push(i);
                }
            }
            if let Some(s) = start {
                out.push((s, scored));
            }
            out.retain(|(_, s)| !s.is_empty());
        }
        Mode::Forecast => {
            for (k, &i) in idx.iter().enumerate() {
                let last = records[i].date + chrono::Duration::days(i64::from(horizon_days));
                let scored: Vec<usize> = idx[k + 1..]
                    .iter()
                    .copied()
                    .take_while(|&j| records[j].date <= last && !records[j].attitude_manoeuvre)
                    .collect();
                if !scored.is_empty() {
                    out.push((i, scored));
                }
            }
        }
    }
    out
}

fn score(pred: &PredictedState, rec: &DailyRecord, lead_days: i64) -> ScoredDay {
    let kp = unit_vector_from_ra_dec(pred.alpha_deg.to_radians(), pred.delta_deg.to_radians());
    let kr = unit_vector_from_ra_dec(rec.alpha_deg.to_radians(), rec.delta_deg.to_radians());
    ScoredDay {
        date: rec.date,
        lead_days,
        pointing_error_deg: angle_between_rad(&kp, &kr).to_degrees(),
        d_alpha_deg: wrap_pi((pred.alpha_deg - rec.alpha_deg).to_radians()).to_degrees(),
        d_delta_deg: pred.delta_deg - rec.delta_deg,
        d_w_rpm: pred.w_rpm - rec.w_rpm,
    }
}

/// Evaluates one model over the tasks of a mode. `work` gets the fraction of the start
/// days predicted and cancels the evaluation ([`ModelError::Cancelled`]).
pub fn evaluate_model(
    predictor: &dyn Predictor,
    records: &[DailyRecord],
    mode: Mode,
    horizon_days: u32,
    from: NaiveDate,
    to: NaiveDate,
    work: &Work,
) -> Result<ModelEvaluation, ModelError> {
    let mut arcs = Vec::new();
    let mut parameters = BTreeMap::new();
    let tasks = tasks(records, mode, horizon_days, from, to);
    let n_tasks = tasks.len();
    let model = predictor.kind().as_str();
    for (k, (start, scored)) in tasks.into_iter().enumerate() {
        work.check()?;
        let part = work.part(k as f64 / n_tasks as f64, 1.0 / n_tasks as f64);
        part.report(
            0.0,
            &format!("{model}: predicting from {}", records[start].date),
        );
        // The history ends with the start record: cutoff = the first scored day.
        let first_scored = records[scored[0]].date;
        let history = History::strictly_before(records, first_scored);
        debug_assert_eq!(history.last().map(|r| r.date), Some(records[start].date));
        let dates: Vec<NaiveDate> = scored.iter().map(|&i| records[i].date).collect();
        let prediction = predictor.predict(&history, &dates, &part)?;
        let days = prediction
            .states
            .iter()
            .zip(&scored)
            .map(|(p, &i)| {
                score(
                    p,
                    &records[i],
                    (records[i].date - records[start].date).num_days(),
                )
            })
            .collect();
        if let Some(f) = &prediction.fit {
            parameters.insert(records[start].date.to_string(), f.clone());
        }
        arcs.push(ArcResult {
            start: records[start].date,
            days,
            fit: prediction.fit,
        });
    }
    Ok(summarise(arcs, parameters))
}

fn summarise(
    arcs: Vec<ArcResult>,
    parameters: BTreeMap<String, serde_json::Value>,
) -> ModelEvaluation {
    let all: Vec<&ScoredDay> = arcs.iter().flat_map(|a| a.days.iter()).collect();
    let mean = |f: &dyn Fn(&ScoredDay) -> f64, v: &[&ScoredDay]| {
        if v.is_empty() {
            f64::NAN
        } else {
            v.iter().map(|d| f(d)).sum::<f64>() / v.len() as f64
        }
    };
    let mut leads: Vec<i64> = all.iter().map(|d| d.lead_days).collect();
    leads.sort_unstable();
    leads.dedup();
    let by_lead_day = leads
        .iter()
        .map(|&l| {
            let v: Vec<&ScoredDay> = all.iter().copied().filter(|d| d.lead_days == l).collect();
            LeadStats {
                lead_days: l,
                n: v.len(),
                pointing_error_deg: mean(&|d| d.pointing_error_deg, &v),
                mean_abs_d_alpha_deg: mean(&|d| d.d_alpha_deg.abs(), &v),
                mean_abs_d_delta_deg: mean(&|d| d.d_delta_deg.abs(), &v),
                mean_abs_d_w_rpm: mean(&|d| d.d_w_rpm.abs(), &v),
            }
        })
        .collect();
    ModelEvaluation {
        mean_pointing_error_deg: mean(&|d| d.pointing_error_deg, &all),
        mean_abs_d_w_rpm: mean(&|d| d.d_w_rpm.abs(), &all),
        by_lead_day,
        parameters,
        arcs,
    }
}

/// Evaluates several models on the same days, with `persistence` and `trend` beside them
/// (added when not among `predictors`). `work` gets one equal part per model compared
/// and cancels the evaluation ([`ModelError::Cancelled`]).
// The evaluation's inputs plus the one progress/cancellation handle every long
// computation takes last.
#[allow(clippy::too_many_arguments)]
pub fn evaluate(
    satellite: &str,
    predictors: &[&dyn Predictor],
    records: &[DailyRecord],
    mode: Mode,
    horizon_days: u32,
    from: NaiveDate,
    to: NaiveDate,
    work: &Work,
) -> Result<Evaluation, ModelError> {
    let mut models = BTreeMap::new();
    let baselines: [&dyn Predictor; 2] = [&Persistence, &Trend];
    let mut compared: Vec<&dyn Predictor> = Vec::new();
    for p in predictors.iter().copied().chain(baselines) {
        if !compared.iter().any(|c| c.kind() == p.kind()) {
            compared.push(p);
        }
    }
    let n_models = compared.len();
    for (k, p) in compared.into_iter().enumerate() {
        let part = work.part(k as f64 / n_models as f64, 1.0 / n_models as f64);
        models.insert(
            p.kind().as_str().to_string(),
            evaluate_model(p, records, mode, horizon_days, from, to, &part)?,
        );
    }
    Ok(Evaluation {
        satellite: satellite.to_string(),
        mode,
        from,
        to,
        models,
    })
}

pub mod report;
#[cfg(test)]
mod tests;
pub mod uncertainty;
