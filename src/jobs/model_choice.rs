//! Which model a satellite's nightly runs use: the one whose stored daily-update
//! forecasts scored best over the satellite's history (the track record the nightly job
//! itself keeps, strictly from before the job's latest record), unless a model is given
//! explicitly.
//!
//! Each night keeps the daily-update forecast of every candidate model from the same
//! latest record beside its own model's (`NightlyConfig::candidate_models`), so models are
//! compared on the same forecast days ([`compare`]): over the forecast days both models
//! scored (the same base record and scored day, its *matched scores*), lead by lead, each
//! model's θ̄ is the mean over the common leads of its mean θ there (short leads always
//! score lower than long ones, so every lead weighs the same, whatever its number of
//! scores). Forecasts made on different nights are never compared with each other.
//!
//! Rule: only models with at least [`MIN_TRACK_RECORD_DAYS`] scored forecast days take
//! part. The incumbent is the model of the satellite's latest night when it takes part
//! (the products keep their model from night to night unless another is clearly better),
//! else the one with the most scored days (ties: the configured default, then the name).
//! Every other model in turn (by name) challenges the model leading so far: it takes the
//! lead when it has at least [`MIN_MATCHED_SCORES`] matched scores with it and a θ̄ over
//! them lower by more than [`SWITCH_MARGIN`] of the leader's; otherwise the leader stays.
//! With no model taking part, the default model (`combined`, the model that beats
//! persistence at every lead on the bundled records) is used and the choice says so. The
//! job's summary lists every model's record and every comparison made.

use std::collections::{BTreeMap, HashMap};

use chrono::NaiveDate;
use serde::Serialize;

use crate::model::ModelKind;
use crate::store::track_record::ModelTrackRecord;

/// Scored forecast days a model needs before its track record counts.
pub const MIN_TRACK_RECORD_DAYS: i64 = 10;

/// Matched scores (forecast days both models scored: the same base record and scored day)
/// a challenger needs with the leading model to take the lead from it.
pub const MIN_MATCHED_SCORES: i64 = 10;

/// How much lower (a fraction of the leader's) a challenger's θ̄ must be to take the lead:
/// two models within it are not told apart by a few weeks of scores, and the products'
/// model does not change on such a difference.
pub const SWITCH_MARGIN: f64 = 0.05;

/// The model of one satellite's nightly runs and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelChoice {
    /// The model used.
    pub model: ModelKind,
    /// `explicit`, `track_record`, `default`, or `fallback` (the model chosen by track
    /// record failed and the default was used).
    pub basis: &'static str,
    /// One line for people: the comparisons made and their scores.
    pub reason: String,
    /// Every model's track record that was compared (empty when given explicitly).
    pub compared: Vec<ModelTrackRecord>,
    /// The model chosen by track record and why it failed, when the default replaced it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failed: Option<FailedChoice>,
}

/// A model chosen by track record whose runs failed on the night.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FailedChoice {
    /// The model chosen.
    pub model: ModelKind,
    /// Its error.
    pub error: String,
}

impl ModelChoice {
    /// Whether the night falls back to `default` when this choice's runs fail: only a model
    /// chosen by track record that is not the default is replaced. A model given
    /// explicitly is the operator's, and its failure is the night's.
    pub fn falls_back_to(&self, default: ModelKind) -> bool {
        self.basis == "track_record" && self.model != default
    }

    /// The choice after its model failed with `error`: `default`, saying which model
    /// failed, how, and why it had been chosen.
    pub fn fell_back(self, default: ModelKind, error: String) -> ModelChoice {
        ModelChoice {
            model: default,
            basis: "fallback",
            reason: format!(
                "{default} (default): the model chosen by track record, {}, failed ({error}); it was chosen as {}",
                self.model, self.reason
            ),
            compared: self.compared,
            failed: Some(FailedChoice {
                model: self.model,
                error,
            }),
        }
    }
}

/// Two models' track records on the forecast days both scored.
#[derive(Debug, Clone, PartialEq)]
pub struct LeadComparison {
    /// The leads (days) of the forecast days both scored, increasing.
    pub lead_days: Vec<i64>,
    /// The forecast days both scored (same base record, same scored day).
    pub matched_scores: i64,
    /// The first model's mean over the common leads of its mean θ at each, over the
    /// matched days (deg).
    pub a_deg: f64,
    /// The second model's, likewise (deg).
    pub b_deg: f64,
}

impl LeadComparison {
    /// "leads 1–5, 15 forecast days scored by both: filter θ̄ 0.143°, trend θ̄ 0.217°".
    fn describe(&self, a: &str, b: &str) -> String {
        let leads = match (self.lead_days.first(), self.lead_days.last()) {
            (None, _) | (_, None) => return "no forecast day scored by both".to_owned(),
            (Some(f), Some(l)) if f == l => format!("lead {f}"),
            (Some(f), Some(l)) if l - f + 1 == self.lead_days.len() as i64 => {
                format!("leads {f}–{l}")
            }
            _ => format!(
                "leads {}",
                self.lead_days
                    .iter()
                    .map(i64::to_string)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        format!(
            "{leads}, {} forecast days scored by both: {a} θ̄ {:.3}°, {b} θ̄ {:.3}°",
            self.matched_scores, self.a_deg, self.b_deg
        )
    }
}

/// `a` and `b` on the forecast days both scored: each one's θ̄ is the mean over the
/// common leads of its mean θ at the lead on those days (NaN without a common day).
pub fn compare(a: &ModelTrackRecord, b: &ModelTrackRecord) -> LeadComparison {
    let b_days: HashMap<(NaiveDate, NaiveDate), f64> = b
        .days
        .iter()
        .map(|d| ((d.base_date, d.target_date), d.pointing_error_deg))
        .collect();
    // lead → (matched days, Σθ of a, Σθ of b)
    let mut by_lead: BTreeMap<i64, (i64, f64, f64)> = BTreeMap::new();
    for d in &a.days {
        if let Some(theta_b) = b_days.get(&(d.base_date, d.target_date)) {
            let l = by_lead.entry(d.lead_days).or_default();
            l.0 += 1;
            l.1 += d.pointing_error_deg;
            l.2 += theta_b;
        }
    }
    let n = by_lead.len() as f64;
    let mean_of = |f: fn(&(i64, f64, f64)) -> f64| {
        if by_lead.is_empty() {
            f64::NAN
        } else {
            by_lead.values().map(f).sum::<f64>() / n
        }
    };
    LeadComparison {
        a_deg: mean_of(|l| l.1 / l.0 as f64),
        b_deg: mean_of(|l| l.2 / l.0 as f64),
        matched_scores: by_lead.values().map(|l| l.0).sum(),
        lead_days: by_lead.into_keys().collect(),
    }
}

/// The model given explicitly (`--nightly-model`): no comparison.
pub fn explicit(model: ModelKind) -> ModelChoice {
    ModelChoice {
        model,
        basis: "explicit",
        reason: format!("{model} given explicitly (--nightly-model)"),
        compared: Vec::new(),
        failed: None,
    }
}

/// The model by track record, `default` when no model has enough scored days; `latest` is
/// the model of the satellite's latest night, if any.
pub fn by_track_record(
    default: ModelKind,
    latest: Option<ModelKind>,
    records: &[ModelTrackRecord],
) -> ModelChoice {
    let describe = |r: &ModelTrackRecord| {
        format!(
            "{} θ̄ {:.3}° |ΔW| {:.3} rpm over {} scored forecasts (all leads)",
            r.model, r.mean_pointing_error_deg, r.mean_abs_d_w_rpm, r.scored_days
        )
    };
    let all = records.iter().map(describe).collect::<Vec<_>>().join("; ");
    let mut taking_part: Vec<(ModelKind, &ModelTrackRecord)> = records
        .iter()
        .filter(|r| r.scored_days >= MIN_TRACK_RECORD_DAYS)
        .filter_map(|r| r.model.parse::<ModelKind>().ok().map(|k| (k, r)))
        .collect();
    taking_part.sort_by(|a, b| a.1.model.cmp(&b.1.model));
    let latest_night = taking_part
        .iter()
        .copied()
        .find(|(k, _)| Some(*k) == latest);
    let incumbent = latest_night.or_else(|| {
        taking_part.iter().copied().max_by(|a, b| {
            a.1.scored_days
                .cmp(&b.1.scored_days)
                .then((a.0 == default).cmp(&(b.0 == default)))
                .then(b.1.model.cmp(&a.1.model))
        })
    });
    let why_incumbent = if latest_night.is_some() {
        "the model of the latest night"
    } else {
        "the most scored forecasts"
    };
    let Some(incumbent) = incumbent else {
        return ModelChoice {
            model: default,
            basis: "default",
            reason: format!(
                "{default} (default): no model has ≥ {MIN_TRACK_RECORD_DAYS} scored forecasts yet{}",
                if all.is_empty() {
                    String::new()
                } else {
                    format!(" ({all})")
                }
            ),
            compared: records.to_vec(),
            failed: None,
        };
    };
    let mut leader = incumbent;
    let mut steps = Vec::new();
    for challenger in taking_part.iter().copied() {
        if challenger.1.model == leader.1.model || challenger.1.model == incumbent.1.model {
            continue;
        }
        let c = compare(leader.1, challenger.1);
        let line = c.describe(&leader.1.model, &challenger.1.model);
        let takes_lead = if c.matched_scores == 0 {
            steps.push(format!(
                "{} against {}: {line}, {} kept",
                challenger.1.model, leader.1.model, leader.1.model
            ));
            false
        } else if c.matched_scores < MIN_MATCHED_SCORES {
            steps.push(format!(
                "{} against {}: {line}, fewer than {MIN_MATCHED_SCORES} forecast days scored by both, {} kept",
                challenger.1.model, leader.1.model, leader.1.model
            ));
            false
        } else if c.b_deg < c.a_deg * (1.0 - SWITCH_MARGIN) {
            steps.push(format!(
                "{} against {}: {line}, {} lower by more than {:.0} %",
                challenger.1.model,
                leader.1.model,
                challenger.1.model,
                100.0 * SWITCH_MARGIN
            ));
            true
        } else if c.b_deg < c.a_deg {
            steps.push(format!(
                "{} against {}: {line}, {} lower by less than {:.0} %, {} kept",
                challenger.1.model,
                leader.1.model,
                challenger.1.model,
                100.0 * SWITCH_MARGIN,
                leader.1.model
            ));
            false
        } else {
            steps.push(format!(
                "{} against {}: {line}, {} lower",
                challenger.1.model, leader.1.model, leader.1.model
            ));
            false
        };
        if takes_lead {
            leader = challenger;
        }
    }
    let (model, _) = leader;
    let comparisons = if steps.is_empty() {
        // A model has a track record only after nights have scored it: say which have none.
        let unscored: Vec<&str> = ModelKind::ALL
            .iter()
            .filter(|k| !taking_part.iter().any(|(taken, _)| taken == *k))
            .map(|k| k.as_str())
            .collect();
        format!(
            "no other model to compare: {} {} fewer than {MIN_TRACK_RECORD_DAYS} scored forecasts (a night scores its own model and the candidate models of --nightly-candidate-models)",
            unscored.join(", "),
            if unscored.len() == 1 { "has" } else { "have" }
        )
    } else {
        steps.join("; ")
    };
    ModelChoice {
        model,
        basis: "track_record",
        reason: format!(
            "{model}: the lowest mean pointing error θ̄ on the forecast days both models of each comparison scored (lead by lead, every lead weighing the same; a challenger must be lower by more than {:.0} % to take over), among the models with ≥ {MIN_TRACK_RECORD_DAYS} scored forecasts, starting from {} ({why_incumbent}): {comparisons}; track records: {all}",
            100.0 * SWITCH_MARGIN,
            incumbent.1.model
        ),
        compared: records.to_vec(),
        failed: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::track_record::ScoredDay;

    fn d(s: &str) -> NaiveDate {
        s.parse().unwrap()
    }

    /// The forecasts of `nights` nights from `first` on (one base record a day), each
    /// scored at leads 1, 2, … with θ `theta_by_lead[lead − 1]` (deg).
    fn nights(first: &str, nights: u64, theta_by_lead: &[f64]) -> Vec<ScoredDay> {
        let first = d(first);
        (0..nights)
            .flat_map(|k| {
                let base = first + chrono::Days::new(k);
                theta_by_lead
                    .iter()
                    .enumerate()
                    .map(move |(i, &theta)| ScoredDay {
                        base_date: base,
                        target_date: base + chrono::Days::new(i as u64 + 1),
                        lead_days: i as i64 + 1,
                        pointing_error_deg: theta,
                        abs_d_w_rpm: 0.02,
                    })
            })
            .collect()
    }

    fn rec(model: &str, days: Vec<ScoredDay>) -> ModelTrackRecord {
        ModelTrackRecord::from_days(model, days)
    }

    /// Rounding of the means compared (deg).
    const THETA_TOLERANCE_DEG: f64 = 1e-12;

    /// SCD1-like leads 1–7 (deg): the physics of `filter` wins at long leads, the
    /// kinematics of `trend` at the first.
    const FILTER_BY_LEAD_DEG: [f64; 7] = [0.044, 0.084, 0.133, 0.193, 0.259, 0.351, 0.446];
    const TREND_BY_LEAD_DEG: [f64; 7] = [0.034, 0.093, 0.182, 0.299, 0.477, 0.700, 0.950];

    #[test]
    fn models_are_compared_on_the_forecast_days_both_scored_lead_by_lead() {
        // 14 nights of both from 5 Aug; trend also alone on 20 earlier nights with small
        // errors (a quiet stretch filter was not scored over).
        let filter = rec("filter", nights("1993-08-05", 14, &FILTER_BY_LEAD_DEG));
        let mut trend_days = nights("1993-07-10", 20, &[0.001; 7]);
        trend_days.extend(nights("1993-08-05", 14, &TREND_BY_LEAD_DEG));
        let trend = rec("trend", trend_days);
        // Over all its days trend looks better: its own quiet nights pull it down.
        assert!(trend.mean_pointing_error_deg < filter.mean_pointing_error_deg);
        let cmp = compare(&filter, &trend);
        assert_eq!(cmp.lead_days, [1, 2, 3, 4, 5, 6, 7]);
        assert_eq!(cmp.matched_scores, 14 * 7);
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        assert!((cmp.a_deg - mean(&FILTER_BY_LEAD_DEG)).abs() < THETA_TOLERANCE_DEG);
        assert!((cmp.b_deg - mean(&TREND_BY_LEAD_DEG)).abs() < THETA_TOLERANCE_DEG);
        let c = by_track_record(ModelKind::Combined, None, &[filter.clone(), trend.clone()]);
        assert_eq!(
            (c.model, c.basis),
            (ModelKind::Filter, "track_record"),
            "{}",
            c.reason
        );
        for said in [
            "filter against trend: leads 1–7, 98 forecast days scored by both",
            &format!("trend θ̄ {:.3}°", mean(&TREND_BY_LEAD_DEG)),
            &format!("filter θ̄ {:.3}°", mean(&FILTER_BY_LEAD_DEG)),
            "filter lower",
        ] {
            assert!(c.reason.contains(said), "{said:?} in {}", c.reason);
        }
        assert_eq!(c.compared, [filter, trend]);
    }

    #[test]
    fn a_lead_with_fewer_scores_weighs_as_much_as_the_others() {
        // The last nights' long leads are not scored yet: 10 scores at lead 1, 4 at lead 2.
        let mut a = nights("2002-02-03", 4, &[0.10, 0.20]);
        a.extend(nights("2002-02-07", 6, &[0.10]));
        let mut b = nights("2002-02-03", 4, &[0.12, 0.15]);
        b.extend(nights("2002-02-07", 6, &[0.12]));
        let cmp = compare(&rec("combined", a), &rec("trend", b));
        assert_eq!(
            (cmp.lead_days.clone(), cmp.matched_scores),
            (vec![1, 2], 14)
        );
        // by day both means are 1.8°/14 (lead 1 has most of the days); lead by lead
        // trend's is the lower: (0.12 + 0.15)/2 < (0.10 + 0.20)/2
        assert!((cmp.a_deg - 0.15).abs() < THETA_TOLERANCE_DEG, "{cmp:?}");
        assert!((cmp.b_deg - 0.135).abs() < THETA_TOLERANCE_DEG, "{cmp:?}");
    }

    #[test]
    fn forecasts_made_on_different_nights_are_not_compared() {
        // filter's nights and trend's nights never share a forecast day
        let filter = rec("filter", nights("1993-08-05", 14, &FILTER_BY_LEAD_DEG));
        let trend = rec("trend", nights("1993-08-26", 5, &[0.001; 5]));
        let cmp = compare(&filter, &trend);
        assert_eq!(cmp.matched_scores, 0);
        assert!(cmp.lead_days.is_empty() && cmp.a_deg.is_nan(), "{cmp:?}");
        let c = by_track_record(ModelKind::Combined, None, &[filter, trend]);
        assert_eq!(c.model, ModelKind::Filter, "{}", c.reason);
        assert!(
            c.reason
                .contains("trend against filter: no forecast day scored by both, filter kept"),
            "{}",
            c.reason
        );
    }

    #[test]
    fn a_challenger_with_too_few_shared_days_does_not_win_on_them() {
        let filter = rec("filter", nights("1993-08-05", 14, &FILTER_BY_LEAD_DEG));
        // better, but on 3 of filter's nights only (9 days < 10), the rest on nights of its own
        let mut few = nights("1993-08-16", 3, &[0.01, 0.02, 0.03]);
        few.extend(nights("1993-09-01", 5, &[0.05; 3]));
        let few = rec("trend", few);
        assert!(few.scored_days >= MIN_TRACK_RECORD_DAYS);
        assert_eq!(compare(&filter, &few).matched_scores, 9);
        let c = by_track_record(ModelKind::Combined, None, &[filter, few]);
        assert_eq!(c.model, ModelKind::Filter, "{}", c.reason);
        assert!(
            c.reason.contains(&format!(
                "fewer than {MIN_MATCHED_SCORES} forecast days scored by both, filter kept"
            )),
            "{}",
            c.reason
        );
    }

    #[test]
    fn the_latest_nights_model_stays_unless_another_is_lower_by_more_than_the_margin() {
        let trend = rec("trend", nights("2002-02-03", 12, &[0.100, 0.200]));
        let within = rec("filter", nights("2002-02-03", 12, &[0.097, 0.194]));
        let c = by_track_record(
            ModelKind::Combined,
            Some(ModelKind::Trend),
            &[trend.clone(), within],
        );
        assert_eq!(c.model, ModelKind::Trend, "{}", c.reason);
        for said in [
            "starting from trend (the model of the latest night)",
            "filter lower by less than 5 %, trend kept",
        ] {
            assert!(c.reason.contains(said), "{said:?} in {}", c.reason);
        }
        let clearly = rec("filter", nights("2002-02-03", 12, &[0.090, 0.180]));
        let c = by_track_record(
            ModelKind::Combined,
            Some(ModelKind::Trend),
            &[trend.clone(), clearly.clone()],
        );
        assert_eq!(c.model, ModelKind::Filter, "{}", c.reason);
        assert!(
            c.reason.contains("filter lower by more than 5 %"),
            "{}",
            c.reason
        );
        // Without a latest night among them: the most scored days, ties to the default.
        let combined = rec("combined", nights("2002-02-03", 12, &[0.100, 0.200]));
        let c = by_track_record(ModelKind::Combined, None, &[combined, trend]);
        assert_eq!(c.model, ModelKind::Combined, "{}", c.reason);
        assert!(
            c.reason
                .contains("starting from combined (the most scored forecasts)"),
            "{}",
            c.reason
        );
    }

    #[test]
    fn the_only_model_with_enough_days_is_used() {
        let c = by_track_record(
            ModelKind::Combined,
            None,
            &[
                rec("combined", nights("2002-02-03", 8, &[0.05])),
                rec("filter", nights("2002-02-03", 12, &[0.18])),
            ],
        );
        assert_eq!((c.model, c.basis), (ModelKind::Filter, "track_record"));
        assert!(
            c.reason.contains("no other model to compare")
                && c.reason.contains("seed001, seed001-as-published, persistence, trend, combined have fewer than 10 scored forecasts (a night scores its own model and the candidate models of --nightly-candidate-models)"),
            "{}",
            c.reason
        );
        for m in ["combined θ̄ 0.050°", "filter θ̄ 0.180°"] {
            assert!(c.reason.contains(m), "{}", c.reason);
        }
        assert_eq!(c.compared.len(), 2);
    }

    #[test]
    fn without_a_track_record_the_default_is_used_and_said() {
        let c = by_track_record(
            ModelKind::Combined,
            None,
            &[rec("filter", nights("2002-02-03", 3, &[0.1]))],
        );
        assert_eq!((c.model, c.basis), (ModelKind::Combined, "default"));
        assert!(c.reason.contains("no model has ≥ 10"), "{}", c.reason);
        let c = by_track_record(ModelKind::Combined, None, &[]);
        assert_eq!(c.model, ModelKind::Combined);
        // Unknown model names (e.g. from an older version) are never chosen.
        let c = by_track_record(
            ModelKind::Combined,
            None,
            &[rec("retired-model", nights("2002-02-03", 50, &[0.0]))],
        );
        assert_eq!(c.model, ModelKind::Combined);
        let e = explicit(ModelKind::Trend);
        assert_eq!((e.model, e.basis), (ModelKind::Trend, "explicit"));
    }

    #[test]
    fn only_a_model_chosen_by_track_record_falls_back_to_the_default_saying_why() {
        let filter_only = || [rec("filter", nights("2002-02-03", 12, &[0.18]))];
        let chosen = by_track_record(ModelKind::Combined, None, &filter_only());
        assert!(chosen.falls_back_to(ModelKind::Combined));
        let after = chosen
            .clone()
            .fell_back(ModelKind::Combined, "the spin rate ran down to zero".into());
        assert_eq!(
            (after.model, after.basis),
            (ModelKind::Combined, "fallback")
        );
        assert_eq!(
            after.failed,
            Some(FailedChoice {
                model: ModelKind::Filter,
                error: "the spin rate ran down to zero".into()
            })
        );
        assert!(
            after
                .reason
                .contains("filter, failed (the spin rate ran down to zero)")
                && after.reason.contains(&chosen.reason),
            "{}",
            after.reason
        );
        assert_eq!(after.compared, chosen.compared);
        // The default itself, a model given explicitly and the default by lack of a
        // track record have nothing to fall back to.
        let default = by_track_record(
            ModelKind::Combined,
            None,
            &[rec("combined", nights("2002-02-03", 12, &[0.1]))],
        );
        assert!(!default.falls_back_to(ModelKind::Combined));
        assert!(!explicit(ModelKind::Filter).falls_back_to(ModelKind::Combined));
        assert!(
            !by_track_record(ModelKind::Combined, None, &[]).falls_back_to(ModelKind::Combined)
        );
    }
}
