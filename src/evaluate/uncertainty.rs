//! Scores of a model's predicted uncertainty: the fraction of scored days whose record
//! lies inside the predicted 68 % and 90 % regions, and the log predictive density (a
//! proper score), by lead day.

use super::tasks;
use crate::domain::DailyRecord;
use crate::estimate::filter::FilterPredictor;
use crate::estimate::filter::uncertainty::{cone_half_angle_rad, covariance_eigenvalues};
use crate::estimate::{EstimateError, History};
use crate::physics::frames::{angle_between_rad, unit_vector_from_ra_dec};
use crate::predict::Mode;
use crate::units::rpm_from_rad_s;
use crate::work::Work;
use chrono::NaiveDate;
use nalgebra::Vector3;
use serde::Serialize;
use std::collections::BTreeSet;

/// The uncertainty scores of one lead.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LeadUncertaintyScore {
    /// Lead (days).
    pub lead_days: i64,
    /// Days scored.
    pub n: usize,
    /// Fraction of days whose recorded axis lies inside the 68 % cone.
    pub axis_inside_68: f64,
    /// … inside the 90 % cone.
    pub axis_inside_90: f64,
    /// Fraction with |ΔW| ≤ 0.994 σ_W (68 %).
    pub w_inside_68: f64,
    /// Fraction with |ΔW| ≤ 1.645 σ_W (90 %).
    pub w_inside_90: f64,
    /// Mean log predictive density of the record (east, north, W in rad, rad, rpm; nats).
    pub mean_log_density: f64,
    /// Mean 90 % cone half-angle (deg).
    pub mean_cone_90_deg: f64,
    /// Mean σ_W (rpm).
    pub mean_sigma_w_rpm: f64,
}

/// Scores the filter's predicted uncertainty over the tasks of an evaluation mode: every
/// prediction made from `History::strictly_before` its first scored day, as
/// [`super::evaluate`] does, on the days it scores: the (start, day) pairs in `left_out`
/// (see [`super::left_out_days`]) are not scored, and a forecast that fails is one of
/// them. The predictive distribution of a record is the predicted state's plus the
/// record's noise (R).
// The evaluation's inputs plus the one progress/cancellation handle every long
// computation takes last.
#[allow(clippy::too_many_arguments)]
pub fn score_uncertainty(
    predictor: &FilterPredictor,
    records: &[DailyRecord],
    mode: Mode,
    horizon_days: u32,
    from: NaiveDate,
    to: NaiveDate,
    left_out: &BTreeSet<(NaiveDate, NaiveDate)>,
    work: &Work,
) -> Result<Vec<LeadUncertaintyScore>, EstimateError> {
    struct Day {
        lead: i64,
        in68: bool,
        in90: bool,
        w68: bool,
        w90: bool,
        log_density: f64,
        cone90_rad: f64,
        sigma_w_rpm: f64,
    }
    let mut days = Vec::new();
    let tasks = tasks(records, mode, horizon_days, from, to);
    let n_tasks = tasks.len();
    for (k, (start, scored)) in tasks.into_iter().enumerate() {
        work.check()?;
        work.report(
            k as f64 / n_tasks as f64,
            &format!(
                "filter uncertainty: predicting from {}",
                records[start].date
            ),
        );
        let first = records[scored[0]].date;
        let history = History::strictly_before(records, first);
        let dates: Vec<NaiveDate> = scored.iter().map(|&i| records[i].date).collect();
        let part = work.part(k as f64 / n_tasks as f64, 1.0 / n_tasks as f64);
        let start_date = records[start].date;
        let p = match predictor.forecast(&history, &dates, &part) {
            Ok(p) => p,
            Err(EstimateError::Cancelled(c)) => return Err(EstimateError::Cancelled(c)),
            // The evaluation left this forecast's days out: it failed there too.
            Err(_) if dates.iter().all(|d| left_out.contains(&(start_date, *d))) => continue,
            Err(e) => return Err(e),
        };
        for (s, &i) in p.states.iter().zip(&scored) {
            let rec = &records[i];
            if left_out.contains(&(start_date, rec.date)) {
                continue;
            }
            let r = predictor.record_noise(p.selection.hyperparameters, s.delta_rad);
            let axis_cov = [
                [s.axis_cov_rad2[0][0] + r[(0, 0)], s.axis_cov_rad2[0][1]],
                [s.axis_cov_rad2[1][0], s.axis_cov_rad2[1][1] + r[(1, 1)]],
            ];
            let w_var = s.w_var_rpm2 + rpm_from_rad_s(rpm_from_rad_s(r[(2, 2)]));
            let kp = unit_vector_from_ra_dec(s.alpha_rad, s.delta_rad);
            let kr =
                unit_vector_from_ra_dec(rec.alpha_deg.to_radians(), rec.delta_deg.to_radians());
            let theta = angle_between_rad(&kp, &kr);
            let cone90 = cone_half_angle_rad(&axis_cov, 0.9);
            let cone68 = cone_half_angle_rad(&axis_cov, 0.68);
            let dw = rec.w_rpm - rpm_from_rad_s(s.w_rad_s);
            let sw = w_var.sqrt();
            // Log density of (east, north, W) under the predictive Gaussian (W in rpm).
            let east = Vector3::new(-s.alpha_rad.sin(), s.alpha_rad.cos(), 0.0);
            let north = kp.cross(&east);
            let x = [(kr - kp).dot(&east), (kr - kp).dot(&north)];
            let det = axis_cov[0][0] * axis_cov[1][1] - axis_cov[0][1] * axis_cov[1][0];
            let (l1, _) = covariance_eigenvalues(&axis_cov);
            let log_density = if det > 0.0 && l1 > 0.0 && w_var > 0.0 {
                let q = (axis_cov[1][1] * x[0] * x[0] - 2.0 * axis_cov[0][1] * x[0] * x[1]
                    + axis_cov[0][0] * x[1] * x[1])
                    / det;
                -0.5 * (q + det.ln() + 2.0 * std::f64::consts::TAU.ln())
                    - 0.5 * (dw * dw / w_var + (std::f64::consts::TAU * w_var).ln())
            } else {
                f64::NAN
            };
            days.push(Day {
                lead: (rec.date - records[start].date).num_days(),
                in68: theta <= cone68,
                in90: theta <= cone90,
                w68: dw.abs() <= 0.994_457_883 * sw,
                w90: dw.abs() <= 1.644_853_627 * sw,
                log_density,
                cone90_rad: cone90,
                sigma_w_rpm: sw,
            });
        }
    }
    let mut leads: Vec<i64> = days.iter().map(|d| d.lead).collect();
    leads.sort_unstable();
    leads.dedup();
    Ok(leads
        .into_iter()
        .map(|lead| {
            let v: Vec<&Day> = days.iter().filter(|d| d.lead == lead).collect();
            let n = v.len() as f64;
            let frac = |f: &dyn Fn(&Day) -> bool| v.iter().filter(|d| f(d)).count() as f64 / n;
            let mean = |f: &dyn Fn(&Day) -> f64| v.iter().map(|d| f(d)).sum::<f64>() / n;
            LeadUncertaintyScore {
                lead_days: lead,
                n: v.len(),
                axis_inside_68: frac(&|d| d.in68),
                axis_inside_90: frac(&|d| d.in90),
                w_inside_68: frac(&|d| d.w68),
                w_inside_90: frac(&|d| d.w90),
                mean_log_density: mean(&|d| d.log_density),
                mean_cone_90_deg: mean(&|d| d.cone90_rad.to_degrees()),
                mean_sigma_w_rpm: mean(&|d| d.sigma_w_rpm),
            }
        })
        .collect())
}
