//! `filter`: the sequential estimator of [`crate::estimate::filter`] (an extended Kalman
//! filter over the spin-averaged model, docs/filter.md) as a prediction model. Every
//! predicted state carries its covariance ([`StateUncertainty`]).

use super::{
    ModelContext, ModelError, ModelKind, ModelPrediction, NamedEstimate, ParameterEstimate,
    PredictedState, Predictor, StateUncertainty,
};
use crate::estimate::filter::calibration::CALIBRATION_MIN_SAMPLES;
use crate::estimate::filter::predictor::{PassWindow, Selection};
use crate::estimate::filter::{FilterPredictor, parameter_estimates};
use crate::estimate::{Estimate, EstimateError, History, SatelliteModel, estimate_warnings};
use crate::physics::igrf::IgrfModel;
use crate::work::Work;
use chrono::NaiveDate;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// Most satellites whose filter passes the process keeps (the least recently used goes).
const SHARED_FILTERS_MAX: usize = 16;

/// The filters of the process, one per satellite physical model: each keeps the passes of
/// every hyperparameter candidate over the records it has seen and extends them when a
/// later history continues those records ([`FilterPredictor`]), so that repeated
/// predictions — the runs of one nightly job, the next night's job, API runs — do not
/// re-run the candidate grid over the whole history. A history that differs from the one
/// seen restarts the passes from the last common record; every selection still uses only
/// the records of the history it is given (strictly before the prediction's start).
type SharedFilters = Mutex<(u64, HashMap<String, (u64, Arc<FilterPredictor>)>)>;

fn shared_filters() -> &'static SharedFilters {
    static FILTERS: OnceLock<SharedFilters> = OnceLock::new();
    FILTERS.get_or_init(|| Mutex::new((0, HashMap::new())))
}

/// Sets the thread budget of one long computation ([`crate::work::set_compute_threads`])
/// and applies it to the process's filters.
pub fn set_compute_threads(threads: usize) {
    crate::work::set_compute_threads(threads);
    let guard = shared_filters()
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    for (_, f) in guard.1.values() {
        f.set_threads(threads);
    }
}

/// The process's filter for the satellite of `context` (built on first use); the one that
/// [`super::build`] gives for [`ModelKind::Filter`], so that its passes can be stored and
/// restored between processes ([`FilterPredictor::snapshot`], [`FilterPredictor::restore`]).
pub fn shared_filter(context: &ModelContext) -> Result<Arc<FilterPredictor>, ModelError> {
    let sat = context.satellite;
    // Everything the satellite model and the prior are built from.
    let orbit_days: Vec<_> = context
        .orbit_records
        .iter()
        .filter_map(|r| Some((r.date, r.elements?)))
        .collect();
    let key = format!(
        "{}|{:?}|{:?}|{}|{:e}|{}|{:?}",
        sat.name,
        sat.inertia_kg_m2,
        sat.reference_elements,
        sat.reference_epoch,
        sat.eddy_coefficient_m4_ohm,
        context.field_degree,
        orbit_days
    );
    let mut guard = shared_filters()
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let (clock, map) = &mut *guard;
    *clock += 1;
    if let Some((used, f)) = map.get_mut(&key) {
        *used = *clock;
        return Ok(Arc::clone(f));
    }
    let model = SatelliteModel::from_satellite(
        sat,
        IgrfModel::bundled().map_err(EstimateError::from)?,
        context.field_degree,
    )?
    .with_orbit_records(context.orbit_records)?;
    let f = Arc::new(FilterPredictor::new(model));
    f.set_threads(crate::work::compute_threads());
    if map.len() >= SHARED_FILTERS_MAX
        && let Some(oldest) = map
            .iter()
            .min_by_key(|(_, (used, _))| *used)
            .map(|(k, _)| k.clone())
    {
        map.remove(&oldest);
    }
    map.insert(key, (*clock, Arc::clone(&f)));
    Ok(f)
}

impl Predictor for Arc<FilterPredictor> {
    fn kind(&self) -> ModelKind {
        ModelKind::Filter
    }

    fn predict(
        &self,
        history: &History,
        dates: &[NaiveDate],
        work: &Work,
    ) -> Result<ModelPrediction, ModelError> {
        self.as_ref().predict(history, dates, work)
    }
}

impl Predictor for FilterPredictor {
    fn kind(&self) -> ModelKind {
        ModelKind::Filter
    }

    fn predict(
        &self,
        history: &History,
        dates: &[NaiveDate],
        work: &Work,
    ) -> Result<ModelPrediction, ModelError> {
        super::start_record(history, dates)?;
        let p = self.forecast(history, dates, work)?;
        let states = p
            .states
            .iter()
            .map(|s| PredictedState {
                uncertainty: Some(StateUncertainty {
                    axis_cov_rad2: s.axis_cov_rad2,
                    w_var_rpm2: s.w_var_rpm2,
                }),
                ..PredictedState::from_propagated(s.date, s.alpha_rad, s.delta_rad, s.w_rad_s)
            })
            .collect();
        let estimates = parameter_estimates(&p.start);
        let h = p.selection.hyperparameters;
        let cal = &p.selection.calibration;
        let sigmas = |v: &[f64], unit: fn(f64) -> f64| {
            v.iter()
                .map(|var| format!("{:.4}", unit(var.sqrt())))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let summary = format!(
            "filter τ = {} d, σ⊥ = {}°/d, σ_z = {} rpm/d per √d, noise × {} ({}, log L = {:.1} over {} updates of {} candidates); covariance + σ² with σ = [{}]° (axis), [{}] rpm (W) at leads 1–7 d, from {} past forecast errors; {}",
            h.correlation_time_days,
            h.transverse_sigma_deg_per_day,
            h.axial_sigma_rpm_per_day,
            h.measurement_noise_scale,
            p.selection.reason,
            p.selection.log_likelihood,
            p.selection.scored_updates,
            p.selection.candidates,
            sigmas(&cal.axis.by_lead, f64::to_degrees),
            sigmas(&cal.spin_rate.by_lead, |x| x),
            cal.axis.samples,
            estimates
                .iter()
                .map(|e| format!("{} = {:.3e} ± {:.1e}", e.name, e.value, e.standard_error))
                .collect::<Vec<_>>()
                .join(", ")
        );
        let mut notes = vec![summary.clone()];
        notes.extend(window_note(&p.selection, history, &self.window));
        notes.extend(calibration_note(&p.selection, p.start.date));
        notes.extend(failure_notes(&p.selection, p.start.date));
        let cut_reason = p
            .selection
            .forecast_cut
            .as_ref()
            .map(|cut| format!("its day step to {} failed ({})", cut.date, cut.reason));
        let fit = serde_json::json!({
            "selection": p.selection,
            "estimates": estimates,
            "last_date": p.start.date,
            "summary": summary,
        });
        Ok(ModelPrediction {
            states,
            fit: Some(fit),
            parameters: Some(parameter_estimate(
                history.cutoff(),
                p.selection.scored_updates,
                &estimates,
            )),
            notes,
            cut_reason,
            ..ModelPrediction::default()
        })
    }
}

/// The physical parameters among the filter's estimates (m_z, P, κ): the operator's warnings
/// concern these; the unmodelled torques are Gauss–Markov processes about zero, not
/// constants to determine.
const PHYSICAL_PARAMETERS: usize = 3;

/// The run-metadata form of the filter's estimates at the record a prediction starts from
/// (those of [`parameter_estimates`]), for the prediction of `cutoff` on.
fn parameter_estimate(
    cutoff: NaiveDate,
    steps: usize,
    estimates: &[Estimate],
) -> ParameterEstimate {
    let value = |name: &str| {
        estimates
            .iter()
            .find(|e| e.name == name)
            .map_or(0.0, |e| e.value)
    };
    let eddy_m4_ohm = value("eddy_m4_ohm");
    ParameterEstimate {
        cutoff,
        pairs: steps,
        estimates: estimates.iter().map(NamedEstimate::from).collect(),
        dipole_z_a_m2: value("dipole_z_a_m2"),
        eddy_m4_ohm,
        spin_rate_correction_rpm_per_day: 0.0,
        rms_angle_deg: None,
        refused: None,
        warnings: estimate_warnings(
            &estimates[..PHYSICAL_PARAMETERS.min(estimates.len())],
            eddy_m4_ohm,
            "the records filtered",
        ),
    }
}

/// The run note of a prediction whose uncertainty the past cannot calibrate yet (no
/// lead has [`CALIBRATION_MIN_SAMPLES`] past forecast errors, as on a satellite's first
/// records): its regions are the filter's covariance alone.
fn calibration_note(selection: &Selection, start: NaiveDate) -> Option<String> {
    let cal = &selection.calibration;
    let n = cal.axis.samples.min(cal.spin_rate.samples);
    (cal.axis.by_lead.is_empty() || cal.spin_rate.by_lead.is_empty()).then(|| {
        format!(
            "filter uncertainty from the record of {start} not yet calibrated: {n} past forecast error{}, fewer than {CALIBRATION_MIN_SAMPLES} at every lead, so its regions are the filter's covariance alone and may hold fewer than 90 % of the records",
            if n == 1 { "" } else { "s" }
        )
    })
}

/// The run note of a prediction whose history reaches further back than the passes'
/// window ([`PassWindow`]): from which record the filter learned.
fn window_note(selection: &Selection, history: &History, w: &PassWindow) -> Option<String> {
    let k = selection.records_before_window;
    let first = history.records().get(k)?;
    (k > 0).then(|| {
        format!(
            "filter passes over the records from {} on: the {k} earlier record{} are left out (the passes reach between {} and {} days back from the last record, docs/filter.md)",
            first.date,
            if k == 1 { "" } else { "s" },
            w.days,
            w.days + w.step_days
        )
    })
}

/// The run notes on what failed in a filter prediction: candidates left out of the choice,
/// restarts of the chosen pass, past forecasts left out of the calibration, a cut forecast.
fn failure_notes(selection: &Selection, start: NaiveDate) -> Vec<String> {
    let mut notes = Vec::new();
    if selection.restarts.is_empty() {
        // One note per record the left-out candidates' passes failed at (the metadata
        // lists each candidate).
        let mut by_record: Vec<(NaiveDate, usize, &str)> = Vec::new();
        for r in selection
            .failed_candidates
            .iter()
            .filter_map(|c| c.restarts.first())
        {
            match by_record.iter_mut().find(|(d, _, _)| *d == r.date) {
                Some((_, n, _)) => *n += 1,
                None => by_record.push((r.date, 1, &r.reason)),
            }
        }
        for (date, n, reason) in by_record {
            notes.push(format!(
                "filter: {n} of {} candidates left out of the choice: their passes could not be followed to the record of {date} (first: {reason})",
                selection.candidates
            ));
        }
    }
    for r in &selection.restarts {
        notes.push(format!(
            "filter restarted from the record of {} as at a manoeuvre: no candidate's pass could be followed to it ({})",
            r.date, r.reason
        ));
    }
    if selection.calibration_forecasts_left_out > 0 {
        notes.push(format!(
            "filter calibration: {} past forecasts left out (a day step of theirs failed)",
            selection.calibration_forecasts_left_out
        ));
    }
    if let Some(cut) = &selection.forecast_cut {
        notes.push(format!(
            "filter forecast from the record of {} cut at {}: its day step failed ({}); only the days before it are predicted",
            start, cut.date, cut.reason
        ));
    }
    notes
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::filter::calibration::CovarianceCalibration;
    use crate::estimate::filter::predictor::{FailedCandidate, ForecastCut};
    use crate::estimate::filter::{HyperparameterGrid, PassRestart};

    fn day(d: u32) -> NaiveDate {
        NaiveDate::from_ymd_opt(2002, 2, d).unwrap()
    }

    #[test]
    fn the_run_notes_name_the_records_and_days_at_which_the_filter_failed() {
        let h = HyperparameterGrid::default().default;
        let restart = PassRestart {
            date: day(17),
            reason: "the day steps from 2002-02-16 to this record failed".into(),
        };
        let mut selection = Selection {
            hyperparameters: h,
            log_likelihood: -1.0,
            scored_updates: 10,
            candidates: 2,
            reason: "largest one-step predictive likelihood".into(),
            calibration: CovarianceCalibration::NONE,
            failed_candidates: vec![FailedCandidate {
                hyperparameters: h,
                restarts: vec![restart.clone()],
            }],
            restarts: Vec::new(),
            calibration_forecasts_left_out: 2,
            forecast_cut: Some(ForecastCut {
                date: day(20),
                reason: "propagation: stopped".into(),
            }),
            records_before_window: 0,
        };
        let notes = failure_notes(&selection, day(16)).join("\n");
        assert!(
            notes.contains("1 of 2 candidates left out of the choice"),
            "{notes}"
        );
        assert!(notes.contains("2002-02-17"), "{notes}");
        assert!(notes.contains("2 past forecasts left out"), "{notes}");
        assert!(
            notes.contains("from the record of 2002-02-16 cut at 2002-02-20"),
            "{notes}"
        );
        // Every candidate failed: the restart is stated.
        selection.restarts = vec![restart];
        let notes = failure_notes(&selection, day(16)).join("\n");
        assert!(
            notes.contains("restarted from the record of 2002-02-17"),
            "{notes}"
        );
        // Nothing failed: no note.
        let quiet = Selection {
            failed_candidates: Vec::new(),
            restarts: Vec::new(),
            calibration_forecasts_left_out: 0,
            forecast_cut: None,
            ..selection
        };
        assert!(failure_notes(&quiet, day(16)).is_empty());
    }

    #[test]
    fn an_uncertainty_the_past_cannot_calibrate_yet_is_said() {
        let selection = Selection {
            hyperparameters: HyperparameterGrid::default().default,
            log_likelihood: -1.0,
            scored_updates: 4,
            candidates: 2,
            reason: "largest one-step predictive likelihood".into(),
            calibration: CovarianceCalibration::NONE,
            failed_candidates: Vec::new(),
            restarts: Vec::new(),
            calibration_forecasts_left_out: 0,
            forecast_cut: None,
            records_before_window: 0,
        };
        let note = calibration_note(&selection, day(5)).expect("a note");
        assert!(
            note.contains("from the record of 2002-02-05 not yet calibrated: 0 past forecast errors, fewer than 10"),
            "{note}"
        );
        let lead_1 = crate::estimate::filter::calibration::LeadVariances {
            by_lead: vec![1e-8; 7],
            samples: 12,
        };
        let calibrated = Selection {
            calibration: CovarianceCalibration {
                axis: lead_1.clone(),
                spin_rate: lead_1,
            },
            ..selection
        };
        assert_eq!(calibration_note(&calibrated, day(5)), None);
    }
}
