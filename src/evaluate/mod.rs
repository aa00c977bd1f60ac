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
//! A prediction that a model cannot make (its error) or that stops before its last day
//! leaves those days unscored for every model, and the evaluation lists it: the models
//! compared are always scored on the same days. A model that can predict none of the days
//! (say `seed001` without space weather for them) is listed as unscored instead.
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
use std::collections::{BTreeMap, BTreeSet};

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
    /// The predictions some model could not make (or stopped early): their days are
    /// scored for no model (empty when every model predicted every day).
    pub left_out: Vec<LeftOutPrediction>,
    /// The models compared that could predict none of the days (not in `models`; empty
    /// when every model was scored).
    pub unscored: Vec<UnscoredModel>,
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

/// A prediction of the evaluation that a model could not make, or made for fewer days
/// than asked. Its days are scored for no model, so that every model compared is scored
/// on the same days.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct LeftOutPrediction {
    /// The model whose prediction failed.
    pub model: String,
    /// The prediction's start record.
    pub start: NaiveDate,
    /// The first day it did not predict.
    pub first_day: NaiveDate,
    /// Days from `first_day` on that the prediction was to be scored on and that no model
    /// is scored on.
    pub days: usize,
    /// Why: the model's error, or why its prediction stops early.
    pub reason: String,
}

/// A model compared that could predict none of the days: it is not scored, and its
/// failures take no day out of the other models' scores.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct UnscoredModel {
    /// The model.
    pub model: String,
    /// Its predictions that failed (every one it was asked for).
    pub predictions: usize,
    /// The first one's error.
    pub reason: String,
}

/// One model's predictions over the tasks of a mode, before the days some model could
/// not predict are taken out.
struct ModelPredictions {
    arcs: Vec<ArcResult>,
    parameters: BTreeMap<String, serde_json::Value>,
    left_out: Vec<LeftOutPrediction>,
    /// The first prediction's error, when one failed.
    first_error: Option<ModelError>,
}

impl ModelPredictions {
    /// It was asked for predictions and made none.
    fn predicted_nothing(&self) -> bool {
        self.arcs.is_empty() && !self.left_out.is_empty()
    }
}

/// Predicts the tasks of a mode with one model. A prediction that fails, or stops before
/// its last day, leaves its remaining days out ([`LeftOutPrediction`]); only a
/// cancellation ends the evaluation. `work` gets the fraction of the start days
/// predicted and cancels it ([`ModelError::Cancelled`]).
fn predict_tasks(
    predictor: &dyn Predictor,
    records: &[DailyRecord],
    tasks: &[(usize, Vec<usize>)],
    work: &Work,
) -> Result<ModelPredictions, ModelError> {
    let mut arcs = Vec::new();
    let mut parameters = BTreeMap::new();
    let mut left_out = Vec::new();
    let mut first_error = None;
    let n_tasks = tasks.len();
    let model = predictor.kind().as_str();
    for (k, (start, scored)) in tasks.iter().enumerate() {
        let start = *start;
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
        let prediction = match predictor.predict(&history, &dates, &part) {
            Ok(p) => p,
            Err(ModelError::Cancelled(c)) => return Err(ModelError::Cancelled(c)),
            Err(e) => {
                left_out.push(LeftOutPrediction {
                    model: model.to_owned(),
                    start: records[start].date,
                    first_day: first_scored,
                    days: scored.len(),
                    reason: e.to_string(),
                });
                first_error.get_or_insert(e);
                continue;
            }
        };
        let predicted = prediction.states.len().min(scored.len());
        if predicted < scored.len() {
            left_out.push(LeftOutPrediction {
                model: model.to_owned(),
                start: records[start].date,
                first_day: dates[predicted],
                days: scored.len() - predicted,
                reason: prediction.cut_reason.clone().unwrap_or_else(|| {
                    format!(
                        "it predicted {predicted} of the {} days asked for",
                        scored.len()
                    )
                }),
            });
        }
        let days = prediction
            .states
            .iter()
            .zip(scored)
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
    Ok(ModelPredictions {
        arcs,
        parameters,
        left_out,
        first_error,
    })
}

/// The (start, scored day) pairs that `left_out` takes out of the evaluation: from each
/// left-out prediction's first day on, the days of its task.
pub fn left_out_days(
    records: &[DailyRecord],
    tasks: &[(usize, Vec<usize>)],
    left_out: &[LeftOutPrediction],
) -> BTreeSet<(NaiveDate, NaiveDate)> {
    let mut out = BTreeSet::new();
    for l in left_out {
        for (start, scored) in tasks.iter().filter(|(s, _)| records[*s].date == l.start) {
            for &i in scored.iter().filter(|&&i| records[i].date >= l.first_day) {
                out.insert((records[*start].date, records[i].date));
            }
        }
    }
    out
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
/// (added when not among `predictors`). A prediction one model cannot make, or that stops
/// early, takes its days out of every model's scores and is listed in
/// [`Evaluation::left_out`]. A model that can predict none of the days is listed in
/// [`Evaluation::unscored`] and takes no day from the others, except that the first of
/// `predictors` (the model under evaluation) predicting none is the evaluation's error;
/// otherwise only a cancellation ends the evaluation. `work` gets one
/// equal part per model compared and cancels the evaluation ([`ModelError::Cancelled`]).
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
    let baselines: [&dyn Predictor; 2] = [&Persistence, &Trend];
    let mut compared: Vec<&dyn Predictor> = Vec::new();
    for p in predictors.iter().copied().chain(baselines) {
        if !compared.iter().any(|c| c.kind() == p.kind()) {
            compared.push(p);
        }
    }
    let tasks = tasks(records, mode, horizon_days, from, to);
    let n_models = compared.len();
    let mut predicted = Vec::with_capacity(n_models);
    for (k, p) in compared.into_iter().enumerate() {
        let part = work.part(k as f64 / n_models as f64, 1.0 / n_models as f64);
        predicted.push((
            p.kind().as_str().to_string(),
            predict_tasks(p, records, &tasks, &part)?,
        ));
    }
    // A model that predicted none of the days is not scored, and takes no day out of the
    // others' scores; the model under evaluation (the first) predicting none is the
    // evaluation's error.
    let mut unscored = Vec::new();
    let mut scored = Vec::with_capacity(predicted.len());
    for (k, (name, p)) in predicted.into_iter().enumerate() {
        if !p.predicted_nothing() {
            scored.push((name, p));
            continue;
        }
        if k == 0
            && !predictors.is_empty()
            && let Some(e) = p.first_error
        {
            return Err(e);
        }
        unscored.push(UnscoredModel {
            predictions: p.left_out.len(),
            reason: p.left_out[0].reason.clone(),
            model: name,
        });
    }
    let left_out: Vec<LeftOutPrediction> = scored
        .iter_mut()
        .flat_map(|(_, p)| std::mem::take(&mut p.left_out))
        .collect();
    let out = left_out_days(records, &tasks, &left_out);
    let mut models = BTreeMap::new();
    for (name, p) in scored {
        let arcs = p
            .arcs
            .into_iter()
            .map(|mut a| {
                a.days.retain(|d| !out.contains(&(a.start, d.date)));
                a
            })
            .filter(|a| !a.days.is_empty())
            .collect();
        models.insert(name, summarise(arcs, p.parameters));
    }
    Ok(Evaluation {
        satellite: satellite.to_string(),
        mode,
        from,
        to,
        models,
        left_out,
        unscored,
    })
}

pub mod report;
#[cfg(test)]
mod tests;
pub mod uncertainty;
