//! Which model a satellite's nightly runs use: the one whose stored daily-update
//! forecasts scored best over the satellite's history (the track record the nightly job
//! itself keeps, strictly from before the job's latest record), unless a model is given
//! explicitly.
//!
//! Short leads always score lower than long ones, so models are compared like with like,
//! lead by lead ([`compare`]): over the leads both models have scores at, each model's θ̄ is
//! the mean over those leads of its mean θ at the lead (every lead weighs the same,
//! whatever its number of scores). The store keeps one forecast per base record and
//! scored day, made by whichever model ran that night, so two models never share a
//! scored day at a lead: their scores at a lead come from different nights, and a
//! comparison is only as good as its *matched scores* (per common lead, the fewer of the
//! two models' scores there, summed over the common leads).
//!
//! Rule: only models with at least [`MIN_TRACK_RECORD_DAYS`] scored forecast days take
//! part. The incumbent is the one with the most scored days (ties: the configured
//! default, then the name). Every other model in turn (by name) challenges the model
//! leading so far: it takes the lead when it has at least [`MIN_MATCHED_SCORES`] matched
//! scores against it and a strictly lower θ̄ over their common leads; an equal θ̄ gives
//! the lead to the configured default when it is one of the two, else keeps the leader.
//! With no model taking part, the default model (`combined`, the model that beats
//! persistence at every lead on the bundled records) is used and the choice says so. A
//! model only has a track record after nightly jobs have run it; the job's summary lists
//! every model's record and every comparison made.

use serde::Serialize;

use crate::model::ModelKind;
use crate::store::track_record::ModelTrackRecord;

/// Scored forecast days a model needs before its track record counts.
pub const MIN_TRACK_RECORD_DAYS: i64 = 10;

/// Matched scores (per common lead the fewer of the two models' scores, summed) a
/// challenger needs against the leading model to take the lead from it.
pub const MIN_MATCHED_SCORES: i64 = 10;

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

/// Two models' track records on like scores: the leads both have scores at.
#[derive(Debug, Clone, PartialEq)]
pub struct LeadComparison {
    /// The leads (days) both models have scores at, increasing.
    pub leads: Vec<i64>,
    /// Per common lead the fewer of the two models' scores, summed.
    pub matched_scores: i64,
    /// The first model's mean over the common leads of its mean θ at each (deg).
    pub a_deg: f64,
    /// The second model's, likewise (deg).
    pub b_deg: f64,
}

impl LeadComparison {
    /// "leads 1–5, 15 matched scores: filter θ̄ 0.143°, trend θ̄ 0.217°".
    fn describe(&self, a: &str, b: &str) -> String {
        let leads = match (self.leads.first(), self.leads.last()) {
            (None, _) | (_, None) => "no common lead".to_owned(),
            (Some(f), Some(l)) if f == l => format!("lead {f}"),
            (Some(f), Some(l)) if l - f + 1 == self.leads.len() as i64 => {
                format!("leads {f}–{l}")
            }
            _ => format!(
                "leads {}",
                self.leads
                    .iter()
                    .map(i64::to_string)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        format!(
            "{leads}, {} matched scores: {a} θ̄ {:.3}°, {b} θ̄ {:.3}°",
            self.matched_scores, self.a_deg, self.b_deg
        )
    }
}

/// `a` and `b` on the leads both have scores at: each one's θ̄ is the mean over those
/// leads of its mean θ at the lead (NaN without a common lead).
pub fn compare(a: &ModelTrackRecord, b: &ModelTrackRecord) -> LeadComparison {
    let mut leads = Vec::new();
    let mut matched_scores = 0;
    let (mut sum_a, mut sum_b) = (0.0, 0.0);
    for la in &a.by_lead {
        let Some(lb) = b.at_lead(la.lead_days) else {
            continue;
        };
        if la.scored_days < 1 || lb.scored_days < 1 {
            continue;
        }
        leads.push(la.lead_days);
        matched_scores += la.scored_days.min(lb.scored_days);
        sum_a += la.mean_pointing_error_deg;
        sum_b += lb.mean_pointing_error_deg;
    }
    let n = leads.len() as f64;
    let mean = |sum: f64| if leads.is_empty() { f64::NAN } else { sum / n };
    LeadComparison {
        a_deg: mean(sum_a),
        b_deg: mean(sum_b),
        leads,
        matched_scores,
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

/// The model by track record, `default` when no model has enough scored days.
pub fn by_track_record(default: ModelKind, records: &[ModelTrackRecord]) -> ModelChoice {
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
    let incumbent = taking_part.iter().copied().max_by(|a, b| {
        a.1.scored_days
            .cmp(&b.1.scored_days)
            .then((a.0 == default).cmp(&(b.0 == default)))
            .then(b.1.model.cmp(&a.1.model))
    });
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
        let takes_lead = if c.matched_scores < MIN_MATCHED_SCORES {
            steps.push(format!(
                "{} against {}: {line}, fewer than {MIN_MATCHED_SCORES} matched scores, {} kept",
                challenger.1.model, leader.1.model, leader.1.model
            ));
            false
        } else if c.b_deg < c.a_deg {
            steps.push(format!(
                "{} against {}: {line}, {} lower",
                challenger.1.model, leader.1.model, challenger.1.model
            ));
            true
        } else if c.b_deg == c.a_deg {
            steps.push(format!(
                "{} against {}: {line}, a tie",
                challenger.1.model, leader.1.model
            ));
            challenger.0 == default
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
        // A model has a track record only after nights have run it: say which have none.
        let unscored: Vec<&str> = ModelKind::ALL
            .iter()
            .filter(|k| !taking_part.iter().any(|(taken, _)| taken == *k))
            .map(|k| k.as_str())
            .collect();
        format!(
            "no other model to compare: only nights that run a model score it, and {} {} fewer than {MIN_TRACK_RECORD_DAYS} scored forecasts (run one with --nightly-model to build its track record)",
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
            "{model}: the lowest mean pointing error θ̄ at the leads both models of each comparison were scored at (every lead weighs the same), among the models with ≥ {MIN_TRACK_RECORD_DAYS} scored forecasts, starting from {} (the most scored forecasts): {comparisons}; track records: {all}",
            incumbent.1.model
        ),
        compared: records.to_vec(),
        failed: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::track_record::LeadScores;

    /// A record with `n` scores of θ at each of leads 1, 2, …
    fn rec_at_leads(model: &str, leads: &[(i64, f64)]) -> ModelTrackRecord {
        ModelTrackRecord::from_leads(
            model,
            leads
                .iter()
                .enumerate()
                .map(|(i, &(n, theta))| LeadScores {
                    lead_days: i as i64 + 1,
                    scored_days: n,
                    mean_pointing_error_deg: theta,
                    mean_abs_d_w_rpm: 0.02,
                })
                .collect(),
        )
    }

    /// `n` scores of θ at lead 1 only.
    fn rec(model: &str, n: i64, theta: f64) -> ModelTrackRecord {
        rec_at_leads(model, &[(n, theta)])
    }

    /// SCD1: `filter` given explicitly on the nights of 1993-08-05…18 (14 scores at each
    /// lead 1–7), then `trend` on 08-26…30 (5, 4, 3, 2, 1 scores at leads 1–5).
    fn scd1_filter_then_trend() -> [ModelTrackRecord; 2] {
        let filter = [0.044, 0.084, 0.133, 0.193, 0.259, 0.351, 0.446].map(|t| (14, t));
        let trend = [(5, 0.034), (4, 0.093), (3, 0.182), (2, 0.299), (1, 0.477)];
        [
            rec_at_leads("filter", &filter),
            rec_at_leads("trend", &trend),
        ]
    }

    /// The mean θ of the reproduction's leads 1–5, filter and trend (deg).
    const FILTER_LEADS_1_TO_5_DEG: f64 = (0.044 + 0.084 + 0.133 + 0.193 + 0.259) / 5.0;
    const TREND_LEADS_1_TO_5_DEG: f64 = (0.034 + 0.093 + 0.182 + 0.299 + 0.477) / 5.0;
    /// Rounding of the means compared.
    const THETA_TOLERANCE_DEG: f64 = 1e-12;

    #[test]
    fn a_model_scored_mostly_at_short_leads_does_not_beat_one_better_at_the_same_leads() {
        let [filter, trend] = scd1_filter_then_trend();
        // Over all leads together trend looks better: its scores are mostly short leads.
        assert!(trend.mean_pointing_error_deg < filter.mean_pointing_error_deg);
        let c = by_track_record(ModelKind::Combined, &[filter.clone(), trend.clone()]);
        assert_eq!(
            (c.model, c.basis),
            (ModelKind::Filter, "track_record"),
            "{}",
            c.reason
        );
        let cmp = compare(&filter, &trend);
        assert_eq!(cmp.leads, [1, 2, 3, 4, 5]);
        assert_eq!(cmp.matched_scores, 15);
        assert!((cmp.a_deg - FILTER_LEADS_1_TO_5_DEG).abs() < THETA_TOLERANCE_DEG);
        assert!((cmp.b_deg - TREND_LEADS_1_TO_5_DEG).abs() < THETA_TOLERANCE_DEG);
        for said in [
            "trend against filter: leads 1–5, 15 matched scores",
            &format!("filter θ̄ {FILTER_LEADS_1_TO_5_DEG:.3}°"),
            &format!("trend θ̄ {TREND_LEADS_1_TO_5_DEG:.3}°"),
            "filter lower",
        ] {
            assert!(c.reason.contains(said), "{said:?} in {}", c.reason);
        }
        assert_eq!(c.compared, [filter, trend]);
    }

    #[test]
    fn a_challenger_better_at_every_common_lead_takes_over() {
        let [filter, _] = scd1_filter_then_trend();
        let better = rec_at_leads("trend", &[(5, 0.03), (4, 0.06), (3, 0.1), (2, 0.15)]);
        let c = by_track_record(ModelKind::Combined, &[filter, better]);
        assert_eq!(c.model, ModelKind::Trend, "{}", c.reason);
        assert!(
            c.reason.contains("leads 1–4, 14 matched scores"),
            "{}",
            c.reason
        );
    }

    #[test]
    fn a_challenger_with_too_few_matched_scores_does_not_win_on_them() {
        let [filter, _] = scd1_filter_then_trend();
        // Better at leads 1–2, but 3 + 3 scores there; the rest at a lead filter lacks.
        let mut few = rec_at_leads("trend", &[(3, 0.01), (3, 0.02)]);
        few.by_lead.push(LeadScores {
            lead_days: 9,
            scored_days: 20,
            mean_pointing_error_deg: 0.05,
            mean_abs_d_w_rpm: 0.02,
        });
        let few = ModelTrackRecord::from_leads("trend", few.by_lead);
        assert!(few.scored_days >= MIN_TRACK_RECORD_DAYS);
        assert!(compare(&filter, &few).matched_scores < MIN_MATCHED_SCORES);
        let c = by_track_record(ModelKind::Combined, &[filter, few]);
        assert_eq!(c.model, ModelKind::Filter, "{}", c.reason);
        assert!(
            c.reason.contains(&format!(
                "fewer than {MIN_MATCHED_SCORES} matched scores, filter kept"
            )),
            "{}",
            c.reason
        );
    }

    #[test]
    fn a_tie_goes_to_the_configured_default() {
        let a = rec_at_leads("filter", &[(12, 0.1), (12, 0.2)]);
        let b = rec_at_leads("combined", &[(11, 0.1), (11, 0.2)]);
        let c = by_track_record(ModelKind::Combined, &[a.clone(), b.clone()]);
        assert_eq!(c.model, ModelKind::Combined, "{}", c.reason);
        assert!(c.reason.contains("a tie"), "{}", c.reason);
        // Neither is the default: the incumbent (most scored days) stays.
        let c = by_track_record(ModelKind::Trend, &[a, b]);
        assert_eq!(c.model, ModelKind::Filter, "{}", c.reason);
    }

    #[test]
    fn the_only_model_with_enough_days_is_used() {
        let c = by_track_record(
            ModelKind::Combined,
            &[rec("combined", 8, 0.05), rec("filter", 12, 0.18)],
        );
        assert_eq!((c.model, c.basis), (ModelKind::Filter, "track_record"));
        assert!(
            c.reason.contains("no other model to compare")
                && c.reason.contains("seed001, seed001-as-published, persistence, trend, combined have fewer than 10 scored forecasts (run one with --nightly-model"),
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
        let c = by_track_record(ModelKind::Combined, &[rec("filter", 3, 0.1)]);
        assert_eq!((c.model, c.basis), (ModelKind::Combined, "default"));
        assert!(c.reason.contains("no model has ≥ 10"), "{}", c.reason);
        let c = by_track_record(ModelKind::Combined, &[]);
        assert_eq!(c.model, ModelKind::Combined);
        // Unknown model names (e.g. from an older version) are never chosen.
        let c = by_track_record(ModelKind::Combined, &[rec("retired-model", 50, 0.0)]);
        assert_eq!(c.model, ModelKind::Combined);
        let e = explicit(ModelKind::Trend);
        assert_eq!((e.model, e.basis), (ModelKind::Trend, "explicit"));
    }

    #[test]
    fn only_a_model_chosen_by_track_record_falls_back_to_the_default_saying_why() {
        let chosen = by_track_record(ModelKind::Combined, &[rec("filter", 12, 0.18)]);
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
        let default = by_track_record(ModelKind::Combined, &[rec("combined", 12, 0.1)]);
        assert!(!default.falls_back_to(ModelKind::Combined));
        assert!(!explicit(ModelKind::Filter).falls_back_to(ModelKind::Combined));
        assert!(!by_track_record(ModelKind::Combined, &[]).falls_back_to(ModelKind::Combined));
    }
}
