//! Which model a satellite's nightly runs use: the one whose stored daily-update
//! forecasts scored best over the satellite's history (the track record the nightly job
//! itself keeps, strictly from before the job's latest record), unless a model is given
//! explicitly.
//!
//! Rule: among the models with at least [`MIN_TRACK_RECORD_DAYS`] scored forecast days,
//! the lowest mean pointing error θ̄ wins (ties: the lower mean |ΔW|, then the name).
//! With none, the default model (`combined`, the model that beats persistence at every
//! lead on the bundled records) is used and the choice says so. A model only has a track
//! record after nightly jobs have run it; the job's summary lists every model compared.

use serde::Serialize;

use crate::model::ModelKind;
use crate::store::track_record::ModelTrackRecord;

/// Scored forecast days a model needs before its track record counts.
pub const MIN_TRACK_RECORD_DAYS: i64 = 10;

/// The model of one satellite's nightly runs and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelChoice {
    /// The model used.
    pub model: ModelKind,
    /// `explicit`, `track_record` or `default`.
    pub basis: &'static str,
    /// One line for people: the scores compared.
    pub reason: String,
    /// Every model's track record that was compared (empty when given explicitly).
    pub compared: Vec<ModelTrackRecord>,
}

/// The model given explicitly (`--nightly-model`): no comparison.
pub fn explicit(model: ModelKind) -> ModelChoice {
    ModelChoice {
        model,
        basis: "explicit",
        reason: format!("{model} given explicitly (--nightly-model)"),
        compared: Vec::new(),
    }
}

/// The model by track record, `default` when no model has enough scored days.
pub fn by_track_record(default: ModelKind, records: &[ModelTrackRecord]) -> ModelChoice {
    let describe = |r: &ModelTrackRecord| {
        format!(
            "{} θ̄ {:.3}° |ΔW| {:.3} rpm over {} days",
            r.model, r.mean_pointing_error_deg, r.mean_abs_d_w_rpm, r.scored_days
        )
    };
    let all = records.iter().map(describe).collect::<Vec<_>>().join("; ");
    let best = records
        .iter()
        .filter(|r| r.scored_days >= MIN_TRACK_RECORD_DAYS && r.mean_pointing_error_deg.is_finite())
        .filter_map(|r| r.model.parse::<ModelKind>().ok().map(|k| (k, r)))
        .min_by(|a, b| {
            a.1.mean_pointing_error_deg
                .total_cmp(&b.1.mean_pointing_error_deg)
                .then(a.1.mean_abs_d_w_rpm.total_cmp(&b.1.mean_abs_d_w_rpm))
                .then(a.1.model.cmp(&b.1.model))
        });
    match best {
        Some((model, r)) => ModelChoice {
            model,
            basis: "track_record",
            reason: format!(
                "{model}: lowest mean pointing error of the stored daily-update forecasts ({}) among the models with ≥ {MIN_TRACK_RECORD_DAYS} scored days; compared: {all}",
                describe(r)
            ),
            compared: records.to_vec(),
        },
        None => ModelChoice {
            model: default,
            basis: "default",
            reason: format!(
                "{default} (default): no model has ≥ {MIN_TRACK_RECORD_DAYS} scored forecast days yet{}",
                if all.is_empty() {
                    String::new()
                } else {
                    format!(" ({all})")
                }
            ),
            compared: records.to_vec(),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(model: &str, n: i64, theta: f64) -> ModelTrackRecord {
        ModelTrackRecord {
            model: model.into(),
            scored_days: n,
            mean_pointing_error_deg: theta,
            mean_abs_d_w_rpm: 0.02,
        }
    }

    #[test]
    fn the_best_scored_model_with_enough_days_wins() {
        let c = by_track_record(
            ModelKind::Combined,
            &[
                rec("combined", 40, 0.27),
                rec("filter", 12, 0.18),
                rec("trend", 9, 0.01),
            ],
        );
        assert_eq!(c.model, ModelKind::Filter);
        assert_eq!(c.basis, "track_record");
        // trend scores lower but on too few days; every model is listed.
        for m in ["combined θ̄ 0.270°", "filter θ̄ 0.180°", "trend θ̄ 0.010°"] {
            assert!(c.reason.contains(m), "{}", c.reason);
        }
        assert_eq!(c.compared.len(), 3);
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
}
