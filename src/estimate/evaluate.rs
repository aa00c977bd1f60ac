//! Honest evaluation of prediction models against the records: every prediction is made
//! from a [`History`] cut strictly before the first day it is scored on.
//!
//! Modes:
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

use super::{EstimateError, FitConfig, History, SatelliteModel, prepare, record_state};
use crate::domain::DailyRecord;
use crate::physics::frames::{angle_between_rad, unit_vector_from_ra_dec, wrap_pi};
use crate::units::rpm_from_rad_s;
use chrono::NaiveDate;
use serde::Serialize;
use std::collections::BTreeMap;

/// Evaluation mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum EvalMode {
    /// Each day from the previous day's record.
    DailyUpdate,
    /// From an arc's first record onwards.
    NoUpdate,
    /// From every record, up to `horizon_days` ahead within its arc.
    Forecast {
        /// Days ahead scored from each start record.
        horizon_days: u32,
    },
}

impl EvalMode {
    /// The CLI/JSON spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            EvalMode::DailyUpdate => "daily-update",
            EvalMode::NoUpdate => "no-update",
            EvalMode::Forecast { .. } => "forecast",
        }
    }
}

/// A predicted state at a date (edge units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PredictedState {
    /// Date (00:00 UTC).
    pub date: NaiveDate,
    /// α (deg).
    pub alpha_deg: f64,
    /// δ (deg).
    pub delta_deg: f64,
    /// W (rpm).
    pub w_rpm: f64,
}

/// What a model returns for one prediction: states at the dates asked, and the fitted
/// parameters if any (as JSON for the report).
#[derive(Debug, Clone, PartialEq)]
pub struct ModelPrediction {
    /// States at the requested dates, in order.
    pub states: Vec<PredictedState>,
    /// Fit summary, if the model fits anything.
    pub fit: Option<serde_json::Value>,
}

/// A prediction model: predicts from the last record of `history` to each of `dates`
/// (all ≥ `history.cutoff()`), seeing nothing but `history`.
pub trait Predictor {
    /// The model name ("persistence", "combined", "seed001").
    fn name(&self) -> &str;
    /// The prediction.
    fn predict(
        &self,
        history: &History,
        dates: &[NaiveDate],
    ) -> Result<ModelPrediction, EstimateError>;
}

/// The record a prediction starts from: the history's last one (an empty history cannot
/// be predicted from).
fn start_record(history: &History) -> Result<&DailyRecord, EstimateError> {
    history.last().ok_or(EstimateError::TooFewObservations {
        pairs: 0,
        needed: 1,
        parameters: 0,
    })
}

/// `persistence`: tomorrow = today (the last record, repeated).
#[derive(Debug, Clone, Copy, Default)]
pub struct Persistence;

impl Predictor for Persistence {
    fn name(&self) -> &str {
        "persistence"
    }
    fn predict(
        &self,
        history: &History,
        dates: &[NaiveDate],
    ) -> Result<ModelPrediction, EstimateError> {
        let last = start_record(history)?;
        let states = dates
            .iter()
            .map(|d| PredictedState {
                date: *d,
                alpha_deg: last.alpha_deg,
                delta_deg: last.delta_deg,
                w_rpm: last.w_rpm,
            })
            .collect();
        Ok(ModelPrediction { states, fit: None })
    }
}

/// `combined`: residual dipole + eddy currents + gravity gradient (+ optional bias) in
/// IGRF, parameters fitted on the history; a-priori parameters (with the reason) when the
/// history cannot determine them; plus the spin-rate memory ([`super::prepare`]).
#[derive(Debug, Clone)]
pub struct Combined {
    /// The satellite's physical model.
    pub model: SatelliteModel,
    /// What to fit.
    pub config: FitConfig,
}

impl Predictor for Combined {
    fn name(&self) -> &str {
        "combined"
    }
    fn predict(
        &self,
        history: &History,
        dates: &[NaiveDate],
    ) -> Result<ModelPrediction, EstimateError> {
        let last = start_record(history)?;
        let prepared = prepare(&self.model, history, &self.config)?;
        let params = prepared.parameters;
        // The JSON of the prepared parameters, with their one-line summary (what the run
        // notes and the table format print).
        let mut fit_json = serde_json::to_value(&prepared).unwrap_or(serde_json::Value::Null);
        if let Some(o) = fit_json.as_object_mut() {
            o.insert("summary".into(), prepared.summary().into());
        }
        let fit_json = Some(fit_json);
        let states = self
            .model
            .predict(&params, last.date, record_state(last), dates)?
            .into_iter()
            .zip(dates)
            .map(|(s, d)| PredictedState {
                date: *d,
                alpha_deg: s.alpha_rad.to_degrees(),
                delta_deg: s.delta_rad.to_degrees(),
                w_rpm: rpm_from_rad_s(s.spin_rate_rad_s),
            })
            .collect();
        Ok(ModelPrediction {
            states,
            fit: fit_json,
        })
    }
}

/// One scored day.
#[derive(Debug, Clone, PartialEq, Serialize)]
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
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LeadStats {
    /// Lead (days).
    pub lead_days: i64,
    /// Days scored.
    pub n: usize,
    /// Mean θ (deg).
    pub pointing_error_deg: f64,
    /// Mean |Δα| (deg).
    pub d_alpha_deg: f64,
    /// Mean |Δδ| (deg).
    pub d_delta_deg: f64,
    /// Mean |ΔW| (rpm).
    pub d_w_rpm: f64,
}

/// One prediction arc (a start record and the days scored from it).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArcResult {
    /// The start record's date.
    pub start: NaiveDate,
    /// Days scored.
    pub days: Vec<ScoredDay>,
    /// The fit used, if any.
    pub fit: Option<serde_json::Value>,
}

/// The evaluation of one model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelEvaluation {
    /// Mean θ over all scored days (deg).
    pub mean_pointing_error_deg: f64,
    /// Mean |ΔW| over all scored days (rpm).
    pub mean_abs_d_w_rpm: f64,
    /// By lead day.
    pub by_lead_day: Vec<LeadStats>,
    /// The fits (one per arc/prediction), keyed by the prediction's start date.
    pub parameters: BTreeMap<String, serde_json::Value>,
    /// The arcs with their scored days.
    pub arcs: Vec<ArcResult>,
}

/// The full evaluation report (the `--format json` shape of issue 7).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// Satellite name.
    pub satellite: String,
    /// Mode.
    pub mode: &'static str,
    /// First date (prediction start / exclusive scoring bound).
    pub from: NaiveDate,
    /// Last scored date.
    pub to: NaiveDate,
    /// One entry per model compared.
    pub models: BTreeMap<String, ModelEvaluation>,
}

/// The prediction tasks of a mode over [from, to]: (start record index, scored record
/// indices). Manoeuvre days are never scored; in no-update mode they start a new arc.
pub fn tasks(
    records: &[DailyRecord],
    mode: EvalMode,
    from: NaiveDate,
    to: NaiveDate,
) -> Vec<(usize, Vec<usize>)> {
    let idx: Vec<usize> = (0..records.len())
        .filter(|&i| records[i].date >= from && records[i].date <= to)
        .collect();
    let mut out = Vec::new();
    match mode {
        EvalMode::DailyUpdate => {
            for &i in &idx {
                if i > 0 && records[i].date > from && !records[i].attitude_manoeuvre {
                    out.push((i - 1, vec![i]));
                }
            }
        }
        EvalMode::NoUpdate => {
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
        EvalMode::Forecast { horizon_days } => {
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

/// Evaluates one model over the tasks of a mode.
pub fn evaluate_model(
    predictor: &dyn Predictor,
    records: &[DailyRecord],
    mode: EvalMode,
    from: NaiveDate,
    to: NaiveDate,
) -> Result<ModelEvaluation, EstimateError> {
    let mut arcs = Vec::new();
    let mut parameters = BTreeMap::new();
    for (start, scored) in tasks(records, mode, from, to) {
        // The history ends with the start record: cutoff = the first scored day.
        let first_scored = records[scored[0]].date;
        let history = History::strictly_before(records, first_scored);
        debug_assert_eq!(history.last().map(|r| r.date), Some(records[start].date));
        let dates: Vec<NaiveDate> = scored.iter().map(|&i| records[i].date).collect();
        let prediction = predictor.predict(&history, &dates)?;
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
                d_alpha_deg: mean(&|d| d.d_alpha_deg.abs(), &v),
                d_delta_deg: mean(&|d| d.d_delta_deg.abs(), &v),
                d_w_rpm: mean(&|d| d.d_w_rpm.abs(), &v),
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

/// Evaluates several models on the same days.
pub fn evaluate(
    satellite: &str,
    predictors: &[&dyn Predictor],
    records: &[DailyRecord],
    mode: EvalMode,
    from: NaiveDate,
    to: NaiveDate,
) -> Result<Evaluation, EstimateError> {
    let mut models = BTreeMap::new();
    for p in predictors {
        models.insert(
            p.name().to_string(),
            evaluate_model(*p, records, mode, from, to)?,
        );
    }
    Ok(Evaluation {
        satellite: satellite.to_string(),
        mode: mode.as_str(),
        from,
        to,
        models,
    })
}

/// `seed001`: the daily engine's corrected seed 001 model ([`crate::predict`]), run in
/// no-update mode from the history's last record over a forecast horizon reaching the
/// last requested date. It sees only the history's records.
#[derive(Debug, Clone)]
pub struct Seed001 {
    /// The satellite.
    pub satellite: crate::domain::Satellite,
    /// Space weather for TD88.
    pub space_weather: Vec<crate::domain::SpaceWeatherPeriod>,
}

impl Predictor for Seed001 {
    fn name(&self) -> &str {
        "seed001"
    }
    fn predict(
        &self,
        history: &History,
        dates: &[NaiveDate],
    ) -> Result<ModelPrediction, EstimateError> {
        let last = start_record(history)?;
        let horizon = dates
            .iter()
            .map(|d| (*d - last.date).num_days())
            .max()
            .unwrap_or(0)
            .max(1);
        let mut options = crate::predict::PredictOptions::new(crate::predict::Mode::NoUpdate);
        options.from = Some(last.date);
        options.horizon_days = u32::try_from(horizon).unwrap_or(u32::MAX);
        let run = crate::predict::predict(
            &self.satellite,
            history.records(),
            &self.space_weather,
            &options,
        )
        .map_err(|e| EstimateError::Satellite {
            name: self.satellite.name.clone(),
            reason: format!("seed001 engine: {e}"),
        })?;
        let states = dates
            .iter()
            .map(|d| {
                run.rows
                    .iter()
                    .find(|r| r.date == *d)
                    .map(|r| PredictedState {
                        date: *d,
                        alpha_deg: r.alpha_deg,
                        delta_deg: r.delta_deg,
                        w_rpm: r.w_rpm,
                    })
                    .ok_or_else(|| EstimateError::Satellite {
                        name: self.satellite.name.clone(),
                        reason: format!("seed001 engine gave no row for {d}"),
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(ModelPrediction { states, fit: None })
    }
}
