//! Covariance realism learned from the past: a variance per lead added to the filter's
//! predicted covariance, chosen so that the 90 % regions of the filter's own past
//! forecasts would have held 90 % of the records.
//!
//! The hyperparameters are chosen by the one-step predictive likelihood, which sees how
//! well the filter predicts one day ahead but not how its error grows over several days:
//! an unmodelled torque that changes in steps (SCD1's spin-down rate and its unflagged
//! jumps, SCD2's coil operations) gives forecast errors with heavier tails than the
//! Gaussian of the filter's covariance — most forecasts lie well inside their regions,
//! the ones across a step far outside. Two past-only corrections were measured and
//! dropped: a Gaussian variance fitted by likelihood to such errors widens the core and
//! leaves the tail out (it added almost nothing; the 90 % regions still held ≈ 79 %), and a
//! factor on P learned from the past shrinks the later regions, because the forecasts of
//! the first records carry the prior's wide parameter covariance. What the covariance
//! misses is the torque variability, the same early and late: an added variance. It is set
//! on the region an operator reads, the 90 % one, by split conformal prediction (Vovk,
//! Gammerman & Shafer 2005; Angelopoulos & Bates 2023 §1): for each past forecast i at
//! lead k, vᵢ ≥ 0 is the variance that, added to the predicted covariance P (+ R, the
//! records' noise; isotropic in the tangent plane for the axis), puts the record exactly
//! on the 90 % region — the 90 % cone for the axis, ±1.645 σ for W — and 0 when the record
//! is inside without it; the variance of lead k is the ⌈0.9 (n + 1)⌉-th smallest vᵢ of the
//! n past forecasts of that lead. A lead with fewer than [`CALIBRATION_MIN_SAMPLES`] takes
//! the nearest shorter lead's variance × (k/k₀)³ ([`MISSED_VARIANCE_GROWTH_EXPONENT`]: a
//! torque that changes in steps at random times is a random walk, and the axis and W it
//! drives are its integral, whose variance grows as k³), and the variance never decreases
//! with the lead. With exchangeable errors the region holds ≥ 90 % of the next record. The past forecasts are those of the chosen
//! hyperparameters from every record of the passes' window to every later record of it
//! within [`CALIBRATION_HORIZON_DAYS`] that no manoeuvre separates — only records strictly
//! before the prediction's start. The covariance changes, never the mean.
//!
//! Pure: no IO, no async.

use super::uncertainty::probability_inside_circle;
use chrono::NaiveDate;
use serde::Serialize;

/// Longest lead (days) of the past forecasts the factors are learned from (the forecast
/// tables' horizon); longer leads use this lead's factor.
pub const CALIBRATION_HORIZON_DAYS: i64 = 7;

/// Past forecast errors a lead needs for a factor of its own; the pooled factor needs as
/// many, and with fewer the factor is 1.
pub const CALIBRATION_MIN_SAMPLES: usize = 10;

/// Probability of the region the factors calibrate.
pub const CALIBRATED_PROBABILITY: f64 = 0.9;

/// Exponent b of the growth (k/k₀)^b of the added variance from lead k₀ to a longer lead k
/// without past forecasts enough of its own. What the filter's covariance misses is the
/// change of the unmodelled torque beyond its Gauss–Markov model (a constant torque error
/// is in the parameters' covariance): steps at random times, a compound-Poisson random
/// walk whose variance grows as t; the axis and W errors are its integral over the lead
/// (Δα̇ ∝ N⊥/(I_z W), ΔẆ = N_z/I_z), an integrated random walk, whose variance grows as k³
/// (the law of the filter's own process noise on the axis and W, Q_yy = q s sᵀ/3).
pub const MISSED_VARIANCE_GROWTH_EXPONENT: i32 = 3;

/// Range of the bisection on an axis variance vᵢ (rad²): σ from 1e-7 to 0.3 rad.
const AXIS_VARIANCE_RANGE_RAD2: (f64, f64) = (1e-14, 0.1);

/// Bisection steps on ln v (range 30 in ln, resolution < 1e-4 relative).
const BISECTION_STEPS: usize = 50;

/// Two-sided standard-normal quantile of [`CALIBRATED_PROBABILITY`]: 1.645.
const NORMAL_QUANTILE_90: f64 = 1.644_853_627;

/// A past forecast error of the axis: the recorded axis in the tangent plane at the
/// predicted axis (east, north; rad), the predicted covariance P and the record's noise R
/// (rad²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisErrorSample {
    /// Lead (days).
    pub lead_days: i64,
    /// Date of the record forecast (the forecast's start is `lead_days` before it).
    pub target_date: NaiveDate,
    /// Recorded − predicted axis (east, north), rad.
    pub error_rad: [f64; 2],
    /// Predicted covariance P (rad²).
    pub predicted_cov_rad2: [[f64; 2]; 2],
    /// Record noise R (rad²).
    pub record_cov_rad2: [[f64; 2]; 2],
}

/// A past forecast error of W with its predicted and record variances.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpinRateErrorSample {
    /// Lead (days).
    pub lead_days: i64,
    /// Date of the record forecast.
    pub target_date: NaiveDate,
    /// Recorded − predicted W (rpm).
    pub error_rpm: f64,
    /// Predicted variance (rpm²).
    pub predicted_var_rpm2: f64,
    /// Record noise variance (rpm²).
    pub record_var_rpm2: f64,
}

impl AxisErrorSample {
    /// The variance v ≥ 0 (rad²) that, added isotropically to P + R, puts the recorded axis
    /// on the 90 % cone; 0 when it is inside without: P(|x| ≤ θ) under P + R + v I falls
    /// as v grows, so by bisection on ln v. The record lies inside the 90 % cone of
    /// P + R + a I exactly when a ≥ this v.
    pub fn added_variance(&self) -> f64 {
        let theta = self.error_rad[0].hypot(self.error_rad[1]);
        let p = &self.predicted_cov_rad2;
        let r = &self.record_cov_rad2;
        let inside = |v: f64| {
            let c = [
                [p[0][0] + r[0][0] + v, p[0][1] + r[0][1]],
                [p[1][0] + r[1][0], p[1][1] + r[1][1] + v],
            ];
            probability_inside_circle(&c, theta)
        };
        if inside(0.0) <= CALIBRATED_PROBABILITY {
            return 0.0;
        }
        let (mut lo, mut hi) = (
            AXIS_VARIANCE_RANGE_RAD2.0.ln(),
            AXIS_VARIANCE_RANGE_RAD2.1.ln(),
        );
        if inside(lo.exp()) <= CALIBRATED_PROBABILITY {
            return lo.exp();
        }
        if inside(hi.exp()) >= CALIBRATED_PROBABILITY {
            return hi.exp();
        }
        for _ in 0..BISECTION_STEPS {
            let mid = 0.5 * (lo + hi);
            if inside(mid.exp()) > CALIBRATED_PROBABILITY {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        (0.5 * (lo + hi)).exp()
    }
}

impl SpinRateErrorSample {
    /// The variance v ≥ 0 (rpm²) at which |ΔW| = 1.645 σ of P + R + v; 0 when inside.
    pub fn added_variance(&self) -> f64 {
        let needed = (self.error_rpm / NORMAL_QUANTILE_90).powi(2)
            - self.predicted_var_rpm2
            - self.record_var_rpm2;
        needed.max(0.0)
    }
}

/// The conformal value of a set of per-sample values: the ⌈p (n + 1)⌉-th smallest (the
/// largest when that exceeds n).
fn conformal_quantile(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    let rank = (CALIBRATED_PROBABILITY * (n as f64 + 1.0)).ceil() as usize;
    values[rank.clamp(1, n) - 1]
}

/// The variances of leads 1 … [`CALIBRATION_HORIZON_DAYS`] from per-sample (lead, vᵢ).
fn lead_variances(samples: &[(i64, f64)]) -> LeadVariances {
    let mut by_lead: Vec<f64> = Vec::new();
    let mut last_own: Option<(i64, f64)> = None;
    for k in 1..=CALIBRATION_HORIZON_DAYS {
        let own: Vec<f64> = samples.iter().filter(|s| s.0 == k).map(|s| s.1).collect();
        let v = if own.len() >= CALIBRATION_MIN_SAMPLES {
            let v = conformal_quantile(own);
            last_own = Some((k, v));
            v
        } else if let Some((k0, v0)) = last_own {
            v0 * (k as f64 / k0 as f64).powi(MISSED_VARIANCE_GROWTH_EXPONENT)
        } else {
            0.0
        };
        let floor = by_lead.last().copied().unwrap_or(0.0);
        by_lead.push(v.max(floor));
    }
    if last_own.is_none() {
        by_lead.clear();
    }
    LeadVariances {
        by_lead,
        samples: samples.len(),
    }
}

/// The variance added to a predicted covariance, lead by lead.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LeadVariances {
    /// Added at leads 1, 2, … [`CALIBRATION_HORIZON_DAYS`] days (rad² per tangent-plane
    /// axis for the axis, rpm² for W; empty: nothing added).
    pub by_lead: Vec<f64>,
    /// Past forecast errors learned from.
    pub samples: usize,
}

impl LeadVariances {
    /// Nothing added.
    pub const NONE: Self = Self {
        by_lead: Vec::new(),
        samples: 0,
    };

    /// The variance at a lead of `lead_days` (leads below 1 use lead 1's; beyond the
    /// horizon the horizon's × (k/horizon)³, [`MISSED_VARIANCE_GROWTH_EXPONENT`]).
    pub fn at(&self, lead_days: i64) -> f64 {
        let Some(&last) = self.by_lead.last() else {
            return 0.0;
        };
        let k = lead_days.max(1);
        match usize::try_from(k - 1)
            .ok()
            .and_then(|i| self.by_lead.get(i))
        {
            Some(&v) => v,
            None => {
                last * (k as f64 / self.by_lead.len() as f64).powi(MISSED_VARIANCE_GROWTH_EXPONENT)
            }
        }
    }
}

/// The variances added to the axis covariance, learned from past axis errors.
pub fn axis_variances(samples: &[AxisErrorSample]) -> LeadVariances {
    let v: Vec<(i64, f64)> = samples
        .iter()
        .map(|s| (s.lead_days, s.added_variance()))
        .collect();
    lead_variances(&v)
}

/// The variances added to the W variance, learned from past W errors.
pub fn spin_rate_variances(samples: &[SpinRateErrorSample]) -> LeadVariances {
    let v: Vec<(i64, f64)> = samples
        .iter()
        .map(|s| (s.lead_days, s.added_variance()))
        .collect();
    lead_variances(&v)
}

/// The past forecast errors a calibration is learned from.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PastForecastErrors {
    /// Axis errors.
    pub axis: Vec<AxisErrorSample>,
    /// W errors.
    pub spin_rate: Vec<SpinRateErrorSample>,
}

impl PastForecastErrors {
    /// The variances to add to a forecast's covariance, learned from these errors.
    pub fn calibration(&self) -> CovarianceCalibration {
        CovarianceCalibration {
            axis: axis_variances(&self.axis),
            spin_rate: spin_rate_variances(&self.spin_rate),
        }
    }
}

/// The variances added to a forecast's covariance.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CovarianceCalibration {
    /// Added to each tangent-plane axis variance (rad²).
    pub axis: LeadVariances,
    /// Added to the W variance (rpm²).
    pub spin_rate: LeadVariances,
}

impl CovarianceCalibration {
    /// Nothing added.
    pub const NONE: Self = Self {
        axis: LeadVariances::NONE,
        spin_rate: LeadVariances::NONE,
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tolerance on a recovered added variance (relative): the stratified samples'
    /// discretisation of the 80 % quantile plus the bisection.
    const VARIANCE_REL_TOL: f64 = 0.05;

    /// Tolerance on a fraction of stratified samples inside a region: the conformal rank
    /// ⌈0.9 (n + 1)⌉ of n = 200 and the stratification's 1/200 steps.
    const COVERAGE_TOL: f64 = 0.02;

    /// The `d`-th day of a sample sequence.
    fn day(d: i64) -> NaiveDate {
        NaiveDate::from_ymd_opt(2000, 1, 1).unwrap() + chrono::Duration::days(d)
    }

    /// Standard-normal quantile by bisection on [`normal_cdf`].
    fn normal_quantile(p: f64) -> f64 {
        let (mut lo, mut hi) = (-10.0, 10.0);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if super::super::uncertainty::normal_cdf(mid) < p {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    #[test]
    fn recovers_the_variance_a_forecast_misses_lead_by_lead() {
        // Errors of variance v(k) = 1e-6 k² (an unknown drift rate), stratified: the j-th
        // of n per lead at probability (j + ½)/n of their distribution (Rayleigh radius for
        // the axis, normal for W). P wide (a prior) for half of the forecasts, tiny for the
        // others; R negligible. Only the narrow half is then outside its regions.
        let n = 200;
        let mut axis = Vec::new();
        let mut w = Vec::new();
        for k in 1..=7i64 {
            let v = 1e-6 * (k * k) as f64;
            for j in 0..n {
                let u = (j as f64 + 0.5) / n as f64;
                let radius = (v * -2.0 * (1.0 - u).ln()).sqrt();
                let dw = v.sqrt() * normal_quantile(u);
                for p in [1e-3, 1e-9] {
                    axis.push(AxisErrorSample {
                        lead_days: k,
                        target_date: day(j as i64 + k),
                        error_rad: [radius, 0.0],
                        predicted_cov_rad2: [[p, 0.0], [0.0, p]],
                        record_cov_rad2: [[1e-14, 0.0], [0.0, 1e-14]],
                    });
                    w.push(SpinRateErrorSample {
                        lead_days: k,
                        target_date: day(j as i64 + k),
                        error_rpm: dw,
                        predicted_var_rpm2: p,
                        record_var_rpm2: 0.0,
                    });
                }
            }
        }
        // 90 % of all: the wide half is inside with nothing added, so the narrow half's
        // 80 % quantile is what is needed: r₈₀² = −2 ln 0.2 v on the cone of r₉₀² =
        // −2 ln 0.1 (v + added); for W |z| ≤ 1.2816 (80 % two-sided) at 1.645 σ.
        let want = |k: i64| 1e-6 * (k * k) as f64 * (0.2f64.ln() / 0.1f64.ln());
        let a = axis_variances(&axis);
        for k in 1..=7 {
            assert!(
                (a.at(k) / want(k) - 1.0).abs() < VARIANCE_REL_TOL,
                "{k}: {a:?}"
            );
        }
        let want_w = |k: i64| 1e-6 * (k * k) as f64 * (1.281_551_6f64 / NORMAL_QUANTILE_90).powi(2);
        let s = spin_rate_variances(&w);
        for k in 1..=7 {
            assert!(
                (s.at(k) / want_w(k) - 1.0).abs() < VARIANCE_REL_TOL,
                "{k}: {s:?}"
            );
        }
        assert!((a.at(14) / (8.0 * a.at(7)) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_record_inside_adds_nothing_and_few_samples_nothing() {
        let p: f64 = 1e-6;
        let r90 = (-2.0 * 0.1f64.ln()).sqrt() * p.sqrt();
        let inside = AxisErrorSample {
            lead_days: 1,
            target_date: day(1),
            error_rad: [0.9 * r90, 0.0],
            predicted_cov_rad2: [[p, 0.0], [0.0, p]],
            record_cov_rad2: [[0.0, 0.0], [0.0, 0.0]],
        };
        assert_eq!(inside.added_variance(), 0.0);
        // At 2 r₉₀ the record is on the 90 % cone of variance 4 p: v = 3 p.
        let outside = AxisErrorSample {
            error_rad: [0.0, 2.0 * r90],
            ..inside
        };
        assert!((outside.added_variance() / (3.0 * p) - 1.0).abs() < 1e-3);
        let w = SpinRateErrorSample {
            lead_days: 1,
            target_date: day(1),
            error_rpm: 2.0 * NORMAL_QUANTILE_90 * 0.01,
            predicted_var_rpm2: 1e-4,
            record_var_rpm2: 0.0,
        };
        assert!((w.added_variance() / 3e-4 - 1.0).abs() < 1e-9);
        assert_eq!(
            spin_rate_variances(&[w; 3]).at(2),
            0.0,
            "below the minimum: 0"
        );
    }

    #[test]
    fn a_lead_without_samples_of_its_own_grows_as_an_integrated_random_walk() {
        // A torque random-walking from the forecast's start: the axis error's variance is
        // v₁ k³. Only lead 1 has past forecasts enough (n = 200, stratified as above); the
        // longer leads have 3 each (below the minimum). The variance extrapolated to lead k
        // must then hold 90 % of lead k's errors of that law (stratified, n = 200).
        let v1 = 1e-6;
        let r90 = |v: f64| (-2.0 * 0.1f64.ln() * v).sqrt();
        let stratified = |k: i64, n: usize| -> Vec<AxisErrorSample> {
            let v = v1 * (k * k * k) as f64;
            (0..n)
                .map(|j| {
                    let u = (j as f64 + 0.5) / n as f64;
                    AxisErrorSample {
                        lead_days: k,
                        target_date: day(j as i64 + k),
                        error_rad: [(v * -2.0 * (1.0 - u).ln()).sqrt(), 0.0],
                        predicted_cov_rad2: [[1e-12, 0.0], [0.0, 1e-12]],
                        record_cov_rad2: [[0.0, 0.0], [0.0, 0.0]],
                    }
                })
                .collect()
        };
        let mut past = stratified(1, 200);
        for k in 2..=7 {
            past.extend(stratified(k, 3));
        }
        let a = axis_variances(&past);
        for k in 2..=7 {
            let held = stratified(k, 200)
                .iter()
                .filter(|s| s.error_rad[0] <= r90(a.at(k) + 1e-12))
                .count() as f64
                / 200.0;
            assert!(
                (held - CALIBRATED_PROBABILITY).abs() <= COVERAGE_TOL,
                "lead {k}: {held} ({a:?})"
            );
        }
    }
}
