//! `trend`: the spin axis keeps turning as it turned over the arc's last record interval.
//!
//! With the arc's previous record (axis û₀, rate W₀ at day t₀) and the start record
//! (û₁, W₁ at t₁), the axis turns about n̂ = û₀ × û₁ / |û₀ × û₁| at the constant angular
//! rate ω = ∠(û₀, û₁) / (t₁ − t₀) (rad/day) — a constant angular velocity on the sphere —
//! and W changes by (W₁ − W₀) / (t₁ − t₀) per day:
//!
//! û(t) = R(n̂, ω (t − t₁)) û₁,   W(t) = W₁ + (W₁ − W₀) (t − t₁) / (t₁ − t₀).
//!
//! On an arc's first record (the history's only record, or a record that follows an
//! attitude manoeuvre) there is no interval to extrapolate: the model is persistence.

use super::{ModelError, ModelKind, ModelPrediction, PredictedState, Predictor};
use crate::domain::DailyRecord;
use crate::estimate::History;
use crate::physics::frames::{ra_dec_from_vector, unit_vector_from_ra_dec};
use crate::units::wrap_360_deg;
use crate::work::Work;
use chrono::NaiveDate;
use nalgebra::{Rotation3, Unit};

/// `trend`: constant angular velocity of the axis on the sphere and constant dW/dt,
/// both from the arc's last record interval.
#[derive(Debug, Clone, Copy, Default)]
pub struct Trend;

/// The arc's previous record before `last`, if `last` does not start an arc.
fn previous_in_arc<'a>(history: &'a History, last: &DailyRecord) -> Option<&'a DailyRecord> {
    if last.attitude_manoeuvre {
        return None;
    }
    let recs = history.records();
    recs.len().checked_sub(2).map(|i| &recs[i])
}

impl Predictor for Trend {
    fn kind(&self) -> ModelKind {
        ModelKind::Trend
    }

    fn predict(
        &self,
        history: &History,
        dates: &[NaiveDate],
        _work: &Work,
    ) -> Result<ModelPrediction, ModelError> {
        let last = super::start_record(history, dates)?;
        let u1 = unit_vector_from_ra_dec(last.alpha_deg.to_radians(), last.delta_deg.to_radians());
        // (rotation axis, rad/day, rpm/day); none on an arc's first record.
        let motion = previous_in_arc(history, last).map(|prev| {
            let interval_days = (last.date - prev.date).num_days() as f64;
            let u0 =
                unit_vector_from_ra_dec(prev.alpha_deg.to_radians(), prev.delta_deg.to_radians());
            let cross = u0.cross(&u1);
            let angle_rad = cross.norm().atan2(u0.dot(&u1));
            let axis = Unit::try_new(cross, f64::EPSILON);
            (
                axis,
                angle_rad / interval_days,
                (last.w_rpm - prev.w_rpm) / interval_days,
            )
        });
        let states: Vec<PredictedState> = dates
            .iter()
            .map(|d| {
                let lead_days = (*d - last.date).num_days() as f64;
                let (alpha_deg, delta_deg, w_rpm) = match &motion {
                    None => (last.alpha_deg, last.delta_deg, last.w_rpm),
                    Some((axis, rate_rad_per_day, w_rate_rpm_per_day)) => {
                        let u = match axis {
                            Some(n) => {
                                Rotation3::from_axis_angle(n, rate_rad_per_day * lead_days) * u1
                            }
                            None => u1,
                        };
                        let (a, dl) = ra_dec_from_vector(&u);
                        (
                            wrap_360_deg(a.to_degrees()),
                            dl.to_degrees(),
                            last.w_rpm + w_rate_rpm_per_day * lead_days,
                        )
                    }
                };
                PredictedState {
                    date: *d,
                    alpha_deg,
                    delta_deg,
                    w_rpm,
                    uncertainty: None,
                }
            })
            .collect();
        // W continued at the last interval's rate runs down through zero: past that day
        // there is no spin, and no attitude to extrapolate.
        if let Some(stopped) = states.iter().find(|s| s.w_rpm.is_nan() || s.w_rpm <= 0.0) {
            return Err(ModelError::Physics {
                date: stopped.date,
                message: format!(
                    "the spin rate extrapolated from the records ({:+.3} rpm/day from {}) \
                     runs down to W = {:.3} rpm: the satellite would have stopped spinning",
                    motion.as_ref().map_or(0.0, |m| m.2),
                    last.date,
                    stopped.w_rpm
                ),
            });
        }
        Ok(ModelPrediction {
            states,
            ..ModelPrediction::default()
        })
    }
}
